"""The A3C coordinator: shared models and optimizers, N worker processes, an
evaluator process, progress.csv, checkpoints and resume.

Process layout (like the paper's): workers only train; the evaluator only
evaluates snapshots of the shared model at a fixed interval; this process
watches both, writes progress and checkpoints (one writer), and stops the run
on budget, a stop signal (SIGINT, SIGTERM, SIGHUP, to it or to its whole
process group) or a dead child; processes.py has the rules that keep each of
those shutdowns bounded.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import time
import traceback
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Protocol

import torch
import torch.multiprocessing as mp
import yaml

from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.core.task import Episode
from curinav_ros.learning.eval.episodes import VALIDATION_SEED, generate_episodes
from curinav_ros.learning.eval.evaluation import evaluate, merged
from curinav_ros.learning.train.errors import TrainingError
from curinav_ros.learning.train.progress import (
    LOSS_SCALARS,
    PROGRESS,
    PROGRESS_FIELDS,  # noqa: F401 (a public name of this module)
    RUN_LOG,
    TENSORBOARD_DIR,
    ProgressLog,
)
from curinav_ros.learning.train.rules import EvaluationRules
from curinav_ros.learning.train.shared import SharedTraining, build_shared
from curinav_ros.learning.train.weight_average import WeightAverage
from curinav_ros.learning.train.worker import worker_process
from curinav_ros.model.checkpoint import (
    BEST,
    CHECKPOINT,
    CheckpointError,
    build_models,
    initial_weights,
    load_checkpoint,
    network_differences,
    save_checkpoint,
)
from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ActorCritic
from curinav_ros.processes import (
    StopRequest,
    child_context,
    describe_exit,
    exit_status,
    ignore_stop_signals,
    say,
    start_children,
    stop_children,
)

CONFIG = "config.yaml"


def worker_seed(config: TrainConfig, start_index: int, rank: int) -> int:
    """The seed of worker ``rank`` in start ``start_index`` (0 = the first) of a run."""
    return (config.run.seed * 1_000_003 + start_index * 10_007 + rank) % (2**31)


def validation_sets(config: TrainConfig) -> list[tuple[str, list[Episode]]]:
    """The evaluator's fixed episodes: run.eval_episodes split evenly over
    run.validation_maps (the first maps take one more when it does not divide),
    or all of them on run.map."""
    maps = config.run.validation_maps or (config.run.map,)
    per, extra = divmod(config.run.eval_episodes, len(maps))
    return [
        (map_, generate_episodes(map_, per + (i < extra), VALIDATION_SEED, config.sim))
        for i, map_ in enumerate(maps)
    ]


def evaluator_process(
    config: TrainConfig, shared: SharedTraining, results: Connection, interval: float
) -> None:
    """Every ``interval`` s (or, with run.eval_interval_env_steps, each time the run's
    env steps pass another multiple of it): evaluate the shared model greedily (or, with
    run.eval_average_halflife_updates, the moving average of its weights, sampled
    five times a second in between) and send (env steps, updates, summary,
    weights) to the coordinator."""
    ignore_stop_signals()
    torch.set_num_threads(1)
    try:
        validation = validation_sets(config)
        model = ActorCritic(shared.actor_critic.spec)
        halflife = config.run.eval_average_halflife_updates
        average = WeightAverage(model, halflife) if halflife > 0 else None

        def sample() -> None:
            if average is not None:
                average.sample(shared.actor_critic, shared.total("updates"))

        every_steps = config.run.eval_interval_env_steps
        next_at = (shared.total("env_steps") // every_steps + 1) * every_steps if every_steps > 0 else 0

        def wait() -> bool:
            if every_steps > 0:
                return _wait_for_env_steps(shared, next_at, every_tick=sample)
            return _sleep_unless_stopped(shared, interval, every_tick=sample)

        while wait():
            env_steps, updates = shared.total("env_steps"), shared.total("updates")
            if every_steps > 0:  # the next multiple after the steps this evaluation reports
                next_at = (env_steps // every_steps + 1) * every_steps
            if average is None:
                model.load_state_dict(shared.actor_critic.state_dict())
            results_ = [evaluate(model, map_, episodes, config.sim) for map_, episodes in validation]
            summary = merged("validation", results_).summary()
            results.send((env_steps, updates, summary, model.state_dict()))
    except BrokenPipeError:
        pass  # the coordinator is gone
    except Exception:
        traceback.print_exc()
        raise SystemExit(1) from None


def _wait_for_env_steps(
    shared: SharedTraining, env_steps: int, every_tick: Callable[[], None] | None = None
) -> bool:
    """Wait in ticks of 0.2 s until the run has ``env_steps`` env steps, calling
    ``every_tick`` after each; False as soon as the stop flag is set or the
    coordinator is gone."""
    while not shared.should_stop():
        if every_tick is not None:
            every_tick()
        if shared.total("env_steps") >= env_steps:
            return True
        time.sleep(0.2)
    return False


def _sleep_unless_stopped(
    shared: SharedTraining, seconds: float, every_tick: Callable[[], None] | None = None
) -> bool:
    """Sleep ``seconds`` in ticks of 0.2 s, calling ``every_tick`` after each;
    False as soon as the stop flag is set or the coordinator is gone (killed
    with SIGKILL, it never sets the flag)."""
    end = time.monotonic() + seconds
    while not shared.should_stop():
        if every_tick is not None:
            every_tick()
        left = end - time.monotonic()
        if left <= 0:
            return True
        time.sleep(min(0.2, left))
    return False


def worker_processes(
    ctx: mp.context.BaseContext, config: TrainConfig, shared: SharedTraining, start_index: int = 0
) -> list[mp.Process]:
    """config.run.workers worker processes (not started yet) of start
    ``start_index``, training ``shared``."""
    return [
        ctx.Process(
            target=worker_process, args=(rank, config, shared, worker_seed(config, start_index, rank)),
            daemon=True,
        )
        for rank in range(config.run.workers)
    ]


class WorkerPool(Protocol):
    """Where a Trainer's workers run: ``LocalWorkers`` (child processes of this
    one, on the shared-memory models) or ``distributed.RemoteWorkers`` (torchrun
    ranks behind a parameter server). The Trainer calls, in this order:
    ``bind`` once its shared models exist, then per start ``processes``,
    ``finished``, ``stopped``; ``saving`` is held around every checkpoint write
    and ``saved`` follows it. It mirrors ``shared.ParameterStore``, the workers'
    side of the same split."""

    files: tuple[str, ...]  # what the pool writes into the run directory

    def bind(self, trainer: Trainer) -> None: ...
    def processes(self, ctx: mp.context.BaseContext, start_index: int) -> list[mp.Process]: ...
    def finished(self, status: int) -> None: ...
    def stopped(self) -> None: ...
    def saving(self) -> AbstractContextManager: ...
    def saved(self, name: str) -> None: ...


class LocalWorkers:
    """run.workers worker processes on this machine, training the shared models."""

    files: tuple[str, ...] = ()

    def bind(self, trainer: Trainer) -> None:
        self.trainer = trainer

    def processes(self, ctx: mp.context.BaseContext, start_index: int) -> list[mp.Process]:
        t = self.trainer
        return worker_processes(ctx, t.worker_config, t.shared, start_index)

    def finished(self, status: int) -> None:
        pass

    def stopped(self) -> None:
        pass  # stop_children has joined them

    def saving(self) -> AbstractContextManager:
        return contextlib.nullcontext()

    def saved(self, name: str) -> None:
        pass


class Trainer:
    # What a run writes into its directory (a worker pool adds its own files).
    run_files: tuple[str, ...] = (CHECKPOINT, BEST, PROGRESS, CONFIG, RUN_LOG, TENSORBOARD_DIR)

    def __init__(
        self,
        config: TrainConfig,
        out_dir: Path,
        total_env_steps: int | None = None,
        on_best: Callable[[Path, dict[str, float]], bool] | None = None,
        workers: int | None = None,
        overwrite: bool = False,
        pool: WorkerPool | None = None,
        saved: dict | None = None,
    ) -> None:
        """A new run of ``config`` in ``out_dir``; ``Trainer.resume`` continues a
        saved one (it passes the run's checkpoint as ``saved``, whose config,
        counters, weights and optimizer statistics go on).
        ``total_env_steps`` overrides run.total_env_steps. ``on_best``
        is called with the path of every new best.pt and its progress row;
        returning True ends the run (`curinav bench solve` tests each one).
        ``workers`` overrides run.workers, also of a resumed run (the distributed
        backend: its workers are torchrun's ranks, however many there are now).
        ``pool`` runs the workers (``LocalWorkers`` by default).
        A new run refuses a directory that holds another run's files unless
        ``overwrite`` (then those files are deleted first)."""
        self.out = Path(out_dir)
        self.resumed = saved is not None
        self.pool = pool if pool is not None else LocalWorkers()
        self.run_files = (*type(self).run_files, *self.pool.files)
        if total_env_steps is not None and total_env_steps < 1:
            raise TrainingError(f"--steps: the env-step budget must be at least 1, got {total_env_steps}")
        if config is None:
            raise TrainingError("a new run needs a config (Trainer.resume continues a saved one)")
        if saved is None:
            self._claim_run_dir(overwrite)
        self.on_best = on_best
        self.stop_reason = ""
        self.counters = {
            "env_steps": 0,
            "updates": 0,
            "episodes": 0,
            "wall_seconds": 0.0,
            "starts": 0,
            "lr_scale": 1.0,  # a3c.lr_drop_factor once the drop happened
            "curriculum_max": 0.0,  # the goal-range curriculum's mean upper end (m); 0: not begun
        }
        best_success = -1.0
        if saved is not None:
            self.counters.update({k: v for k, v in saved["counters"].items() if k in self.counters})
            best_success = float(saved["counters"].get("best_success", -1.0))
        if total_env_steps is not None:
            config = replace(config, run=replace(config.run, total_env_steps=int(total_env_steps)))
        if workers is not None:
            config = replace(config, run=replace(config.run, workers=int(workers)))
        self.config = config
        self.log = ProgressLog(self.out, tensorboard=config.run.tensorboard)
        self.rules = EvaluationRules(config, best_success, lr_dropped=self.counters["lr_scale"] != 1.0)
        # The goal-range curriculum goes on where the saved run left it (the mean
        # of its workers' upper ends), not from curriculum.start_max again.
        self.curriculum_start = 0.0
        self.worker_config = config
        if config.curriculum.enabled:
            start = min(config.curriculum.start_max, config.sim.task.goal_distance_max)
            self.curriculum_start = max(start, float(self.counters["curriculum_max"]))
            curriculum = replace(config.curriculum, start_max=self.curriculum_start)
            self.worker_config = replace(config, curriculum=curriculum)
            self.counters["curriculum_max"] = self.curriculum_start
        self.shared = build_shared(config)
        self.initialized_from = ""
        if saved is not None:
            self._restore(saved)
        elif config.run.init_from:
            try:
                self.initialized_from = initial_weights(config, self.shared.actor_critic, self.shared.icm)
            except CheckpointError as exc:
                raise TrainingError(str(exc)) from None
        self.shared.set_carried(**{k: self.counters[k] for k in ("env_steps", "updates", "episodes")})
        self.shared.lr_scale[0] = float(self.counters["lr_scale"])
        self._seen = self.shared.totals()  # the per-row statistics are deltas since this
        self.pool.bind(self)

    @classmethod
    def resume(
        cls,
        out_dir: Path,
        total_env_steps: int | None = None,
        on_best: Callable[[Path, dict[str, float]], bool] | None = None,
        workers: int | None = None,
        pool: WorkerPool | None = None,
    ) -> Trainer:
        """The run saved in ``out_dir``, ready to go on (``run()``): its own
        config, weights, optimizer statistics, counters and curriculum;
        ``total_env_steps`` may extend its budget."""
        path = Path(out_dir) / CHECKPOINT
        if not path.is_file():
            raise TrainingError(f"--resume: no checkpoint at {path}")
        saved = load_checkpoint(path)
        return cls(
            saved["train_config_obj"], out_dir, total_env_steps=total_env_steps, on_best=on_best,
            workers=workers, pool=pool, saved=saved,
        )  # fmt: skip

    @property
    def best_success(self) -> float:
        """The best validation success so far (0-1; -1 before the first evaluation)."""
        return self.rules.best_success

    def _restore(self, saved: dict) -> None:
        """The saved weights and optimizer statistics into the shared models,
        which must be the network the run's config builds now."""
        changed = network_differences(self.shared.actor_critic.spec, saved)
        if changed:  # e.g. the z-score statistics file changed since the run started
            raise TrainingError(
                f"--resume: {self.out / CHECKPOINT} holds another network than its config builds now; "
                f"differing: {', '.join(changed)}"
            )
        actor_critic, icm = build_models(saved)
        self.shared.actor_critic.load_state_dict(actor_critic.state_dict())
        if self.shared.icm is not None and icm is not None:
            self.shared.icm.load_state_dict(icm.state_dict())
        if saved.get("optim_actor_critic"):
            self.shared.optim_ac.load_shared_state(saved["optim_actor_critic"])
        if self.shared.optim_icm is not None and saved.get("optim_icm"):
            self.shared.optim_icm.load_shared_state(saved["optim_icm"])

    def start_banner(self) -> list[str]:
        """What this start does, where it writes and how to stop and continue it:
        the first progress line comes only after the first evaluation."""
        cfg = self.config
        run = cfg.run
        if run.maps:
            named = sum(isinstance(e, str) for e in run.maps)
            maps = f"a stream of {len(run.maps)} map entries (run.maps: {named} named, "
            maps += f"{len(run.maps) - named} generated)"
        else:
            maps = run.map
        validation = ", ".join(run.validation_maps or (run.map,))
        every = run.eval_interval_env_steps
        pace = f"{every:,} env steps" if every > 0 else f"{run.eval_interval_s:g} s"
        done = int(self.counters["env_steps"])
        start = int(self.counters["starts"])
        initial = [f"  {self.initialized_from}"] if self.initialized_from and not done else []
        return [
            f"curinav train: {cfg.variant} on {maps}; "
            f"{run.workers} workers x {run.robots_per_worker} robots, seed {run.seed}",
            f"  budget {run.total_env_steps:,} env steps"
            + (f" ({done:,} done in {start - 1} earlier starts)" if done else "")
            + (f", at most {run.max_wall_s:.0f} s" if run.max_wall_s > 0 else ""),
            *initial,
            f"  validation every {pace} on {validation} ({run.eval_episodes} episodes); "
            "a progress line follows each",
            f"  run directory {self.out}: config.yaml, progress.csv, checkpoint.pt, best.pt, run.log",
            "  Ctrl-C (or SIGTERM) stops and saves a checkpoint; continue with: "
            f"curinav train --out {self.out} --resume",
        ]

    # -- files -----------------------------------------------------------------
    def _claim_run_dir(self, overwrite: bool) -> None:
        """Keep a new run from mixing with, or replacing, the run already in
        self.out: its checkpoint would be overwritten and progress.csv appended to."""
        found = [name for name in self.run_files if (self.out / name).exists()]
        if not found:
            return
        if overwrite:
            for name in found:
                path = self.out / name
                shutil.rmtree(path) if path.is_dir() else path.unlink()
            return
        how = (
            "continue it with --resume"
            if (self.out / CHECKPOINT).is_file()
            else "it has no checkpoint to resume"
        )
        raise TrainingError(
            f"{self.out} already holds a training run ({', '.join(found)}): {how}, "
            "choose another --out, or start over with --overwrite (deletes those files)"
        )

    def _save(self, name: str = CHECKPOINT, weights: dict[str, torch.Tensor] | None = None) -> Path:
        """Write ``name`` in the run directory: the shared models, or with ``weights``
        the actor-critic weights that were evaluated, beside the counters."""
        sh = self.shared
        counters = dict(self.counters, best_success=self.best_success)
        path = self.out / name
        with self.pool.saving():  # e.g. no gradient applied half way by a remote worker
            save_checkpoint(
                path,
                actor_critic=sh.actor_critic,
                actor_critic_weights=weights,
                icm=sh.icm,
                config=self.config,
                counters=counters,
                optim_ac=sh.optim_ac.state_dict(),
                optim_icm=sh.optim_icm.state_dict() if sh.optim_icm is not None else None,
            )
            self.pool.saved(name)
        return path

    def _update_counters(self, wall0: float, t0: float) -> None:
        totals = self.shared.totals()
        self.counters["wall_seconds"] = wall0 + time.monotonic() - t0
        for key in ("env_steps", "updates", "episodes"):
            self.counters[key] = int(totals[key])
        if self.curriculum_start > 0.0:
            self.counters["curriculum_max"] = self._goal_range_max(totals)

    def _goal_range_max(self, totals: dict[str, float]) -> float:
        """The curriculum's upper end of the goal range, mean over the workers of
        this start (each widens by curriculum.step, up to goal_distance_max)."""
        cfg = self.config
        widened = cfg.curriculum.step * totals["curriculum_widenings"] / cfg.run.workers
        return min(self.curriculum_start + widened, cfg.sim.task.goal_distance_max)

    # -- the run -----------------------------------------------------------------
    def run(self, progress: bool = True) -> int:
        """Train until the budget, a stop signal or a dead child; always end with a
        saved checkpoint. Returns 0, 1 (a child died) or 128 + the signal number."""
        cfg, sh = self.config, self.shared
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(
            self.out / CONFIG, lambda f: f.write(yaml.safe_dump(cfg.to_dict()).encode())
        )
        self.log.open()
        ctx = child_context()
        results, results_writer = ctx.Pipe(duplex=False)
        start_index = int(self.counters["starts"])
        self.counters["starts"] = start_index + 1
        procs = self.pool.processes(ctx, start_index)
        evaluator = ctx.Process(
            target=evaluator_process, args=(cfg, sh, results_writer, cfg.run.eval_interval_s), daemon=True
        )
        children = [*procs, evaluator]
        wall0 = self.counters["wall_seconds"]
        t0 = time.monotonic()
        self.log.event(f"start {start_index + 1}: {self.counters['env_steps']:,} env steps so far")
        if self.initialized_from and start_index == 0:
            self.log.event(self.initialized_from)
        if progress:
            for line in self.start_banner():
                say(line)
        with StopRequest().installed() as stop:
            try:
                start_children(children)
                # The evaluator is now the pipe's only writer: if it dies, even in
                # the middle of a message, recv() ends with EOFError, never blocks.
                results_writer.close()
                status, message = self._loop(stop, procs, evaluator, results, wall0, t0, progress)
                self.pool.finished(status)  # before the stop flag set below
            finally:
                # Reached on every path, with the stop signals still handled (a
                # second signal cannot cut the save short); every wait is bounded.
                sh.request_stop()
                stop_children(children)
                self.pool.stopped()
                results.close()
                self._update_counters(wall0, t0)
                path = self._save()
                self.log.close()
        line = (
            f"{message}: {self.counters['env_steps']:,} env steps, {self.counters['updates']:,} updates, "
            f"{self.counters['wall_seconds']:.0f} s; checkpoint {path}"
            + ("; continue with --resume" if status else "")
        )
        self.log.event(line)
        say(f"\n{line}", error=bool(status))
        return status

    def _loop(
        self,
        stop: StopRequest,
        procs: list,
        evaluator: mp.Process,
        results: Connection,
        wall0: float,
        t0: float,
        progress: bool,
    ) -> tuple[int, str]:
        """Watch the run until it should end; returns (exit status, reason)."""
        cfg = self.config
        last_ckpt = time.monotonic()
        while True:
            self._update_counters(wall0, t0)
            if stop.signum is not None:
                return exit_status(stop.signum), f"interrupted by {stop.name}"
            for who, child in [*((f"worker {i}", p) for i, p in enumerate(procs)), ("evaluator", evaluator)]:
                if child.exitcode is not None:
                    return 1, f"{who} died ({describe_exit(child.exitcode)}); any traceback is above"
            if self.counters["env_steps"] >= cfg.run.total_env_steps:
                return 0, "budget reached"
            if 0 < cfg.run.max_wall_s <= self.counters["wall_seconds"]:
                return 0, f"wall-time budget of {cfg.run.max_wall_s:.0f} s reached"
            evaluation = _receive(results, timeout=1.0)
            if evaluation is not None and self.on_evaluation(*evaluation, progress):
                return 0, self.stop_reason
            if time.monotonic() - last_ckpt >= cfg.run.checkpoint_interval_s:
                self._save()
                last_ckpt = time.monotonic()

    def on_evaluation(
        self, env_steps: int, updates: int, summary: dict, weights: dict, progress: bool
    ) -> bool:
        """Record one evaluation (of ``weights`` at ``env_steps``) and carry out
        what the rules decide; True when the run should stop early."""
        totals = self.shared.totals()
        st = {k: totals[k] - self._seen[k] for k in totals}  # since the last evaluation
        self._seen = totals
        row = self._progress_row(env_steps, updates, summary, st, totals)
        losses = {
            tag: st[key] / st["updates"]
            for tag, key in LOSS_SCALARS.items()
            if st["updates"] and (self.config.icm.enabled or not tag.startswith("loss/icm"))
        }
        self.log.record(row, losses)
        success = row["success_ratio"]
        verdict = self.rules.judge(success)
        if verdict.drop_lr:
            factor = self.config.a3c.lr_drop_factor
            self.counters["lr_scale"] = factor
            self.shared.lr_scale[0] = factor
            self.log.event(
                f"validation {100 * success:.1f}% at {env_steps:,} env steps: learning rates x {factor}"
            )
        if progress:
            self.log.console(row, self.best_success)
        if verdict.new_best:
            path = self._save(BEST, weights=weights)
            if self.on_best is not None and self.on_best(path, row):
                self.stop_reason = "best.pt passed the on_best check"
                return True
        if verdict.stop:
            self.stop_reason = verdict.stop
            return True
        return False

    def _progress_row(
        self, env_steps: int, updates: int, summary: dict, st: dict, totals: dict
    ) -> dict[str, float]:
        """progress.csv's row: the evaluation's summary and the training
        statistics ``st`` since the previous row."""
        ent_sum, ent_n = st["entropy_sum"], st["entropy_steps"]
        ri_sum, ri_n = st["intrinsic_sum"], st["intrinsic_steps"]
        ended = st["episodes"]
        return {
            "env_steps": env_steps,
            "updates": updates,
            "wall_seconds": self.counters["wall_seconds"],
            "avg_reward": summary["reward_mean"],
            "avg_steps": summary["steps_mean"],
            "success_ratio": summary["success_pct"] / 100.0,
            "spl": summary["spl_pct"] / 100.0,
            "policy_entropy": ent_sum / ent_n if ent_n else math.nan,
            "mean_intrinsic_reward": ri_sum / ri_n if ri_n else math.nan,
            "train_success_ratio": st["episodes_reached"] / ended if ended else math.nan,
            "train_collision_ratio": st["episodes_collided"] / ended if ended else math.nan,
            "train_episode_steps": st["episode_steps"] / ended if ended else math.nan,
            "turn_ratio": st["turns"] / ent_n if ent_n else math.nan,
            "intrinsic_clip_ratio": st["intrinsic_clipped"] / ri_n if ri_n else math.nan,
            "goal_range_max": self._goal_range_max(totals) if self.curriculum_start > 0.0 else math.nan,
        }


def _receive(results: Connection, timeout: float) -> tuple | None:
    """The evaluator's next message, or None after ``timeout`` s. A pipe that
    ended (the evaluator died, perhaps mid-message) gives None too: the run
    loop sees the dead evaluator on its next pass."""
    try:
        if results.poll(timeout):
            return results.recv()
    except (EOFError, OSError):
        time.sleep(timeout)  # the writer is gone; its exit code follows shortly
    return None


def train(
    config: TrainConfig,
    out_dir: str | Path,
    resume: bool = False,
    total_env_steps: int | None = None,
    progress: bool = True,
    overwrite: bool = False,
) -> int:
    if resume:
        trainer = Trainer.resume(Path(out_dir), total_env_steps=total_env_steps)
    else:
        trainer = Trainer(config, Path(out_dir), total_env_steps=total_env_steps, overwrite=overwrite)
    return trainer.run(progress=progress)
