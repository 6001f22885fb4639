"""Print a fingerprint of the learning code's behaviour: on a fixed seed and
fixed initial weights, the shared models a config builds, one rollout and one
A3C + ICM update of a worker (its losses, the gradients handed to each shared
model, the weights after the optimizer steps and the worker's counters; once
more with a stream of maps and the goal curriculum), a
greedy evaluation on a fixed episode set, the random-policy checkpoint and
the coordinator's handling of a sequence of evaluations.

Two runs of the same code print the same text; a change in behaviour changes
it. Compare two versions of the code with

    .venv/bin/python tools/behaviour_fingerprint.py > /tmp/before.txt
    (change the code)
    .venv/bin/python tools/behaviour_fingerprint.py > /tmp/after.txt
    cmp /tmp/before.txt /tmp/after.txt

Every float is printed exactly (``float.hex``), every tensor by the SHA-256 of
its bytes and its sum.
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from curinav_ros.learning.eval.evaluation import evaluate, generate_episodes
from curinav_ros.learning.train.shared import COUNTS, build_shared
from curinav_ros.learning.train.worker import Worker
from curinav_ros.model.checkpoint import load_checkpoint, save_random_policy
from curinav_ros.model.config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ("icm_entropy.yaml", "icm_entropy_paper_zscore.yaml", "a3c_minus_nolstm.yaml")


def tensor_line(name: str, t: torch.Tensor | None) -> str:
    if t is None:
        return f"{name}: None"
    t = t.detach().contiguous().cpu()
    digest = hashlib.sha256(t.numpy().tobytes()).hexdigest()[:20]
    return f"{name}: {tuple(t.shape)} {str(t.dtype)} sum={float(t.double().sum()).hex()} sha={digest}"


def state_lines(prefix: str, module: torch.nn.Module) -> list[str]:
    return [tensor_line(f"{prefix}.{k}", v) for k, v in module.state_dict().items()]


class Recording:
    """A ParameterStore in front of the shared models that records the gradients
    a worker hands over before passing them on."""

    def __init__(self, shared) -> None:
        self.inner = shared
        self.actor_critic = shared.actor_critic
        self.icm = shared.icm
        self.counts = shared.counts
        self.grads: list[tuple[str, list[torch.Tensor | None]]] = []

    def should_stop(self) -> bool:
        return False

    def set_learning_rates(self, config) -> None:
        self.inner.set_learning_rates(config)

    def apply_gradients(self, part, grads) -> None:
        self.grads.append((part, [None if g is None else g.clone() for g in grads]))
        self.inner.apply_gradients(part, grads)

    def pull(self, actor_critic, icm) -> None:
        self.inner.pull(actor_critic, icm)


def fingerprint(config_name: str, streamed: bool = False) -> list[str]:
    config = TrainConfig.from_yaml(ROOT / "config" / "train" / config_name)
    config = replace(config, run=replace(config.run, workers=1, seed=7))
    if streamed:  # a stream of maps switched every episode, and the goal curriculum
        run = replace(config.run, maps=("map1", "map2", "map3"), map_switch_episodes=1, map_prefetch=False)
        task = replace(config.sim.task, goal_distance_min=0.5, goal_distance_max=4.0)
        config = replace(
            config,
            run=run,
            sim=replace(config.sim, task=task),
            curriculum=replace(
                config.curriculum, enabled=True, start_max=1.0, window_episodes=1, success=0.0
            ),
        )
        config_name += " (map stream, curriculum)"
    out = [f"== {config_name}"]
    shared = build_shared(config)
    out.append(f"network_spec: {sorted(shared.actor_critic.spec.to_dict().items())}")
    out.append(f"icm_spec: {None if shared.icm is None else sorted(shared.icm.spec.to_dict().items())}")
    out += state_lines("init.actor_critic", shared.actor_critic)
    store = Recording(shared)
    torch.manual_seed(11)
    np.random.seed(11)
    worker = Worker(0, config, store, seed=12345)
    for it in range(3):
        if streamed:
            out.append(f"map {it}: switched={worker.switch_map_if_due()} label={worker.map_label}")
        worker.sync()
        rollout = worker.collect()
        out.append(f"rollout {it}: " + "; ".join(
            tensor_line(name, getattr(rollout, name))
            for name in ("obs", "next_laser", "actions", "rewards", "terminated", "truncated",
                         "truncated_values", "starts", "bootstrap")
        ))
        worker.update(rollout)
    for i, (part, grads) in enumerate(store.grads):
        for j, g in enumerate(grads):
            out.append(tensor_line(f"grad[{i}].{part}[{j}]", g))
    out += state_lines("after.actor_critic", shared.actor_critic)
    if shared.icm is not None:
        out += state_lines("after.icm", shared.icm)
    counts = shared.counts[0].tolist()
    out.append("counts: " + ", ".join(f"{n}={float(v).hex()}" for n, v in zip(COUNTS, counts, strict=True)
                                      if n not in ("map_switch_s", "map_wait_s")))
    out.append(f"goal range: {worker.sim.sampler.goal_distance_range}")
    # per-update loss sums (the worker's own record of its losses)
    episodes = generate_episodes(config.run.map, 3, 4242, config.sim)
    result = evaluate(shared.actor_critic, config.run.map, episodes, config.sim)
    out.append(f"evaluation: {sorted((k, float(v).hex()) for k, v in result.summary().items())}")
    return out


def random_policy() -> list[str]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "random.pt"
        save_random_policy(path, seed=3)
        data = load_checkpoint(path)
        return ["== random policy", f"spec: {sorted(data['network_spec'].to_dict().items())}"] + [
            tensor_line(f"random.{k}", v) for k, v in data["actor_critic"].items()
        ]


def coordinator() -> list[str]:
    """The coordinator's side of six evaluations (progress rows, run.log, the
    learning-rate drop, best.pt and the early stop), without workers."""
    from curinav_ros.learning.train.trainer import Trainer

    config = TrainConfig()
    config = replace(
        config,
        a3c=replace(config.a3c, lr_drop_at_success=0.5),
        run=replace(config.run, workers=1, stop_at_success=0.9),
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        trainer = Trainer(config, out)
        out.mkdir()
        # on_evaluation was the private _on_evaluation before the coordinator's split
        on_evaluation = getattr(trainer, "on_evaluation", None) or trainer._on_evaluation
        stops = []
        for i, success in enumerate((10, 0, 40, 60, 55, 95)):
            trainer.shared.counts[0] += 1.0  # some training statistics between evaluations
            summary = {"reward_mean": 0.1 * i, "steps_mean": 50 + i, "success_pct": success,
                       "spl_pct": success / 2}  # fmt: skip
            weights = trainer.shared.actor_critic.state_dict()
            stops.append(on_evaluation(1000 * (i + 1), 10 * (i + 1), summary, weights, False))
        columns = [line.split(",") for line in (out / "progress.csv").read_text().splitlines()]
        wall = columns[0].index("wall_seconds")
        best = torch.load(out / "best.pt", map_location="cpu", weights_only=True)
        best_lines = [f"best.pt keys: {sorted(best)} counters: {sorted(best['counters'])}"]
        best_lines += [tensor_line(f"best.pt actor_critic.{k}", v) for k, v in best["actor_critic"].items()]
        return [
            "== coordinator",
            f"stops: {stops} {trainer.stop_reason!r}",
            f"lr_scale: {trainer.counters['lr_scale']} {float(trainer.shared.lr_scale[0])} "
            f"best: {trainer.best_success}",
            *(",".join(c for j, c in enumerate(row) if j != wall) for row in columns),
            *(line.split(" ", 2)[2] for line in (out / "run.log").read_text().splitlines()),
            f"files: {sorted(p.name for p in out.iterdir())}",
            *best_lines,
        ]


def main() -> int:
    torch.set_num_threads(1)
    lines: list[str] = []
    for name in CONFIGS:
        lines += fingerprint(name)
    lines += fingerprint("icm_entropy.yaml", streamed=True)
    lines += random_policy()
    lines += coordinator()
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
