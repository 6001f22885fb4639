"""The A3C coordinator: shared models and optimizers, N worker processes, an
evaluator process, progress.csv, checkpoints and resume.

Process layout (like the paper's): workers only train; the evaluator only
evaluates snapshots of the shared model at a fixed interval; this process
watches both, writes progress and checkpoints (one writer), and stops the run
on budget, Ctrl-C or a dead worker.
"""

from __future__ import annotations

import math
import os
import queue
import signal
import sys
import time
import traceback
from dataclasses import replace
from pathlib import Path

import torch
import torch.multiprocessing as mp
import yaml

from curinav_ros.learning.checkpoint import (
    atomic_write_bytes,
    build_models,
    load_checkpoint,
    save_checkpoint,
)
from curinav_ros.learning.config import TrainConfig
from curinav_ros.learning.evaluation import VALIDATION_SEED, evaluate, generate_episodes
from curinav_ros.learning.networks import ICM, ActorCritic, IcmSpec, NetworkSpec
from curinav_ros.learning.shared_optim import SharedAdam
from curinav_ros.learning.worker import STATS, SharedTraining, worker_process

PROGRESS_FIELDS = [
    "env_steps",
    "updates",
    "wall_seconds",
    "avg_reward",
    "avg_steps",
    "success_ratio",
    "policy_entropy",
    "mean_intrinsic_reward",
    # outcomes of the training episodes (stochastic policy) since the last row
    "train_success_ratio",
    "train_collision_ratio",
]
CHECKPOINT = "checkpoint.pt"
BEST = "best.pt"


class TrainingError(RuntimeError):
    """The run cannot continue (a worker died, bad resume state ...)."""


def build_shared(config: TrainConfig) -> SharedTraining:
    ctx = mp.get_context("spawn")
    torch.manual_seed(config.run.seed)  # reproducible initial weights
    beams = config.sim.laser.num_beams
    net = config.network
    actor_critic = ActorCritic(NetworkSpec(num_beams=beams, use_lstm=net.use_lstm, laser_gain=net.laser_gain))
    actor_critic.share_memory()
    a3c = config.a3c
    optim_ac = SharedAdam(actor_critic.parameters(), lr=a3c.lr, betas=a3c.betas, eps=a3c.eps)
    icm = optim_icm = None
    if config.icm.enabled:
        icm = ICM(IcmSpec(num_beams=beams, laser_gain=net.laser_gain))
        icm.share_memory()
        optim_icm = SharedAdam(icm.parameters(), lr=config.icm.lr, betas=a3c.betas, eps=a3c.eps)
    return SharedTraining(
        actor_critic=actor_critic,
        icm=icm,
        optim_ac=optim_ac,
        optim_icm=optim_icm,
        env_steps=ctx.Value("q", 0),
        updates=ctx.Value("q", 0),
        episodes=ctx.Value("q", 0),
        stats=ctx.Array("d", len(STATS)),
        stop=ctx.Event(),
    )


def evaluator_process(
    config: TrainConfig, shared: SharedTraining, results: mp.Queue, interval: float
) -> None:
    """Every ``interval`` s: snapshot the shared model and evaluate it greedily."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch.set_num_threads(1)
    try:
        episodes = generate_episodes(config.run.map, config.run.eval_episodes, VALIDATION_SEED, config.sim)
        model = ActorCritic(shared.actor_critic.spec)
        parent = os.getppid()
        while not shared.stop.wait(interval) and os.getppid() == parent:
            env_steps, updates = shared.env_steps.value, shared.updates.value
            model.load_state_dict(shared.actor_critic.state_dict())
            summary = evaluate(model, config.run.map, episodes, config.sim).summary()
            results.put((env_steps, updates, summary, model.state_dict()))
    except Exception:
        traceback.print_exc()
        raise SystemExit(1) from None


class Trainer:
    def __init__(
        self, config: TrainConfig, out_dir: Path, resume: bool = False, total_env_steps: int | None = None
    ) -> None:
        """A new run of ``config``, or with ``resume`` the run saved in ``out_dir``
        (its own config; ``total_env_steps`` may extend its budget)."""
        self.out = Path(out_dir)
        self.counters = {"env_steps": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0, "starts": 0}
        self.best_success = -1.0
        saved = None
        if resume:
            path = self.out / CHECKPOINT
            if not path.is_file():
                raise TrainingError(f"--resume: no checkpoint at {path}")
            saved = load_checkpoint(path)
            config = saved["train_config_obj"]
            self.counters.update({k: v for k, v in saved["counters"].items() if k in self.counters})
            self.best_success = float(saved["counters"].get("best_success", -1.0))
        if total_env_steps is not None:
            config = replace(config, run=replace(config.run, total_env_steps=int(total_env_steps)))
        self.config = config
        self.shared = build_shared(config)
        if saved is not None:
            actor_critic, icm = build_models(saved)
            self.shared.actor_critic.load_state_dict(actor_critic.state_dict())
            if self.shared.icm is not None and icm is not None:
                self.shared.icm.load_state_dict(icm.state_dict())
            if saved.get("optim_actor_critic"):
                self.shared.optim_ac.load_shared_state(saved["optim_actor_critic"])
            if self.shared.optim_icm is not None and saved.get("optim_icm"):
                self.shared.optim_icm.load_shared_state(saved["optim_icm"])
        self.shared.env_steps.value = int(self.counters["env_steps"])
        self.shared.updates.value = int(self.counters["updates"])
        self.shared.episodes.value = int(self.counters["episodes"])

    # -- files -----------------------------------------------------------------
    def _save(self, name: str = CHECKPOINT, actor_critic: ActorCritic | None = None) -> Path:
        sh = self.shared
        counters = dict(self.counters, best_success=self.best_success)
        path = self.out / name
        save_checkpoint(
            path,
            actor_critic=actor_critic or sh.actor_critic,
            icm=sh.icm,
            config=self.config,
            counters=counters,
            optim_ac=sh.optim_ac.state_dict(),
            optim_icm=sh.optim_icm.state_dict() if sh.optim_icm is not None else None,
        )
        return path

    def _append_progress(self, row: dict[str, float]) -> None:
        path = self.out / "progress.csv"
        text = path.read_text() if path.is_file() else ",".join(PROGRESS_FIELDS) + "\n"
        line = ",".join(_fmt(row[k]) for k in PROGRESS_FIELDS) + "\n"
        atomic_write_bytes(path, lambda f: f.write((text + line).encode()))

    # -- the run -----------------------------------------------------------------
    def run(self, progress: bool = True) -> int:
        cfg, sh = self.config, self.shared
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(
            self.out / "config.yaml", lambda f: f.write(yaml.safe_dump(cfg.to_dict()).encode())
        )
        ctx = mp.get_context("spawn")
        results: mp.Queue = ctx.Queue()
        start_index = int(self.counters["starts"])
        self.counters["starts"] = start_index + 1
        procs = []
        for rank in range(cfg.run.workers):
            seed = (cfg.run.seed * 1_000_003 + start_index * 10_007 + rank) % (2**31)
            procs.append(ctx.Process(target=worker_process, args=(rank, cfg, sh, seed), daemon=True))
        evaluator = ctx.Process(
            target=evaluator_process, args=(cfg, sh, results, cfg.run.eval_interval_s), daemon=True
        )
        wall0 = self.counters["wall_seconds"]
        t0 = time.monotonic()
        last_ckpt = t0
        status, message = 0, "budget reached"
        for p in [*procs, evaluator]:
            p.start()
        # Ctrl-C and `kill` both end the run cleanly (checkpoint, then exit), also
        # when a shell started it in the background with SIGINT ignored (nohup ... &).
        previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            while True:
                self.counters["wall_seconds"] = wall0 + time.monotonic() - t0
                self.counters["env_steps"] = sh.env_steps.value
                self.counters["updates"] = sh.updates.value
                self.counters["episodes"] = sh.episodes.value
                dead = [i for i, p in enumerate(procs) if p.exitcode is not None]
                if dead or evaluator.exitcode is not None:
                    who = f"worker {dead[0]}" if dead else "evaluator"
                    code = procs[dead[0]].exitcode if dead else evaluator.exitcode
                    status, message = 1, f"{who} died (exit code {code}); its traceback is above"
                    break
                if sh.env_steps.value >= cfg.run.total_env_steps:
                    break
                if 0 < cfg.run.max_wall_s <= self.counters["wall_seconds"]:
                    message = f"wall-time budget of {cfg.run.max_wall_s:.0f} s reached"
                    break
                try:
                    env_steps, updates, summary, weights = results.get(timeout=1.0)
                except queue.Empty:
                    pass
                else:
                    if self._on_evaluation(env_steps, updates, summary, weights, progress):
                        message = f"success {summary['success_pct']:.1f}% reached the stop threshold"
                        break
                if time.monotonic() - last_ckpt >= cfg.run.checkpoint_interval_s:
                    self._save()
                    last_ckpt = time.monotonic()
        except KeyboardInterrupt:
            status, message = 130, "interrupted"
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            sh.stop.set()
            for p in [*procs, evaluator]:
                p.join(timeout=10)
                if p.is_alive():
                    p.terminate()
                    p.join(timeout=5)
        self.counters["wall_seconds"] = wall0 + time.monotonic() - t0
        self.counters["env_steps"] = sh.env_steps.value
        self.counters["updates"] = sh.updates.value
        path = self._save()
        print(
            f"\n{message}: {self.counters['env_steps']:,} env steps, {self.counters['updates']:,} updates, "
            f"{self.counters['wall_seconds']:.0f} s; checkpoint {path}"
            + ("; continue with --resume" if status else ""),
            file=sys.stderr if status else sys.stdout,
            flush=True,
        )
        return status

    def _on_evaluation(
        self, env_steps: int, updates: int, summary: dict, weights: dict, progress: bool
    ) -> bool:
        """Record one evaluation; True when the run should stop early."""
        with self.shared.stats.get_lock():
            st = dict(zip(STATS, self.shared.stats, strict=True))
            for i in range(len(STATS)):
                self.shared.stats[i] = 0.0
        ent_sum, ent_n = st["entropy_sum"], st["entropy_steps"]
        ri_sum, ri_n = st["intrinsic_sum"], st["intrinsic_steps"]
        ended = st["episodes_ended"]
        row = {
            "env_steps": env_steps,
            "updates": updates,
            "wall_seconds": self.counters["wall_seconds"],
            "avg_reward": summary["reward_mean"],
            "avg_steps": summary["steps_mean"],
            "success_ratio": summary["success_pct"] / 100.0,
            "policy_entropy": ent_sum / ent_n if ent_n else math.nan,
            "mean_intrinsic_reward": ri_sum / ri_n if ri_n else math.nan,
            "train_success_ratio": st["episodes_reached"] / ended if ended else math.nan,
            "train_collision_ratio": st["episodes_collided"] / ended if ended else math.nan,
        }
        self._append_progress(row)
        success = row["success_ratio"]
        if success > self.best_success:
            self.best_success = success
            snapshot = ActorCritic(self.shared.actor_critic.spec)
            snapshot.load_state_dict(weights)
            self._save(BEST, actor_critic=snapshot)
        if progress:
            rate = env_steps / max(self.counters["wall_seconds"], 1e-9)
            print(
                f"[{env_steps / 1e6:7.2f}M steps | {updates:8,d} upd | {row['wall_seconds']:6.0f} s | "
                f"{rate:6.0f} st/s] success {100 * success:5.1f}% (best {100 * self.best_success:5.1f}%) "
                f"reward {row['avg_reward']:7.3f} steps {row['avg_steps']:6.1f} "
                f"entropy {row['policy_entropy']:.3f} r_i {row['mean_intrinsic_reward']:.4f} "
                f"train success {100 * row['train_success_ratio']:5.1f}%",
                flush=True,
            )
        return success >= self.config.run.stop_at_success


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _fmt(v: float) -> str:
    return str(int(v)) if isinstance(v, int) else f"{v:.6g}"


def train(
    config: TrainConfig,
    out_dir: str | Path,
    resume: bool = False,
    total_env_steps: int | None = None,
    progress: bool = True,
) -> int:
    trainer = Trainer(config, Path(out_dir), resume=resume, total_env_steps=total_env_steps)
    return trainer.run(progress=progress)
