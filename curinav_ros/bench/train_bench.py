"""Training throughput: env steps/s and updates/s of the A3C workers.

Each setting builds the shared models and optimizers with the trainer's own
``build_shared`` and spawns ``worker_process`` exactly as ``Trainer.run`` does
(the fork-server context, one torch thread per worker), but without the evaluator,
checkpoints or progress files, so nothing else competes for the cores. After a
warm-up (process start, numba cache load, every worker's first update) the
shared counters are read twice, ``seconds`` apart.

``env_steps`` counts robot-steps (K x B per update), as in progress.csv.

``bench_startup`` times the other end: how long W workers take from their
start to their first update, started by the trainer's fork server and by
plain spawn, alternating.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.forkserver
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import torch

from curinav_ros.learning.train.shared import COUNTS, SharedTraining, build_shared
from curinav_ros.learning.train.trainer import worker_processes
from curinav_ros.learning.train.worker import PHASES, Worker
from curinav_ros.model.config import TrainConfig
from curinav_ros.processes import child_context, describe_exit, start_children, stop_children

# (workers, robots per worker B): the settings `curinav bench train` measures.
DEFAULT_SETTINGS = [(1, 1), (2, 1), (2, 16), (2, 64)]


class BenchError(RuntimeError):
    """A worker died or never finished its first update."""


@dataclass
class TrainRate:
    workers: int
    robots_per_worker: int
    seconds: float  # measured wall time
    env_steps: int  # robot-steps done in that time
    updates: int
    env_steps_per_s: float
    updates_per_s: float


def bench_setting(
    config: TrainConfig,
    workers: int,
    robots_per_worker: int,
    seconds: float = 15.0,
    warmup_s: float = 5.0,
    start_timeout_s: float = 300.0,
) -> TrainRate:
    """Run ``workers`` worker processes on ``config`` for ``warmup_s + seconds``."""
    config = replace(config, run=replace(config.run, workers=workers, robots_per_worker=robots_per_worker))
    config.validate("bench train")
    shared = build_shared(config)
    procs = worker_processes(child_context(), config, shared)
    try:
        start_children(procs)
        _wait_for_first_updates(procs, shared, start_timeout_s)
        _sleep_watching(procs, warmup_s)
        s0, u0, t0 = shared.total("env_steps"), shared.total("updates"), time.perf_counter()
        _sleep_watching(procs, seconds)
        s1, u1, t1 = shared.total("env_steps"), shared.total("updates"), time.perf_counter()
    finally:
        shared.request_stop()
        stop_children(procs)
    dt = t1 - t0
    return TrainRate(workers, robots_per_worker, dt, s1 - s0, u1 - u0, (s1 - s0) / dt, (u1 - u0) / dt)


@dataclass
class TrainBreakdown:
    robots_per_worker: int
    rollout_steps: int
    updates: int
    env_steps: int
    seconds: float  # wall time of the measured updates
    phases: dict[str, float]  # seconds per PHASES entry, plus "other"

    def us_per_step(self, phase: str) -> float:
        return 1e6 * self.phases[phase] / self.env_steps


def bench_breakdown(
    config: TrainConfig, robots_per_worker: int, updates: int = 200, warmup_updates: int = 20
) -> TrainBreakdown:
    """Where one worker's time goes: a single worker in this process (one torch
    thread, nothing else running), timed per phase over ``updates`` updates."""
    config = replace(config, run=replace(config.run, workers=1, robots_per_worker=robots_per_worker))
    config.validate("bench train")
    torch.set_num_threads(1)
    shared = build_shared(config)
    worker = Worker(0, config, shared, seed=config.run.seed)
    for _ in range(warmup_updates):
        worker.train_once()
    worker.timings = dict.fromkeys(PHASES, 0.0)
    steps0 = shared.total("env_steps")
    t0 = time.perf_counter()
    for _ in range(updates):
        worker.train_once()
    seconds = time.perf_counter() - t0
    phases = dict(worker.timings)
    phases["other"] = max(0.0, seconds - sum(phases.values()))
    env_steps = shared.total("env_steps") - steps0
    return TrainBreakdown(robots_per_worker, config.a3c.rollout_steps, updates, env_steps, seconds, phases)


def _wait_for_first_updates(procs: list, shared: SharedTraining, timeout_s: float) -> None:
    """Until every worker has done its first update (process start, imports,
    numba cache load); BenchError if one dies or ``timeout_s`` passes."""
    updates = shared.counts[: len(procs), COUNTS.index("updates")]
    deadline = time.monotonic() + timeout_s
    while int((updates > 0).sum()) < len(procs):
        _check_alive(procs)
        if time.monotonic() > deadline:
            raise BenchError(f"workers did not finish a first update within {timeout_s:g} s")
        time.sleep(0.01)


def _check_alive(procs: list) -> None:
    for rank, p in enumerate(procs):
        if p.exitcode is not None:
            raise BenchError(f"worker {rank} died ({describe_exit(p.exitcode)}); any traceback is above")


def _sleep_watching(procs: list, seconds: float) -> None:
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        time.sleep(min(0.2, left))
        _check_alive(procs)


def bench_train(
    config_path: str | Path,
    settings: list[tuple[int, int]] | None = None,
    seconds: float = 15.0,
    warmup_s: float = 5.0,
    map_name: str | None = None,
) -> list[TrainRate]:
    config = TrainConfig.from_yaml(config_path)
    if map_name is not None:
        config = replace(config, run=replace(config.run, map=map_name))
    return [
        bench_setting(config, w, b, seconds=seconds, warmup_s=warmup_s)
        for w, b in (settings or DEFAULT_SETTINGS)
    ]


START_METHODS = ("forkserver", "spawn")


def startup_seconds(config: TrainConfig, workers: int, start_method: str, timeout_s: float = 300.0) -> float:
    """Seconds from choosing the start method to every one of ``workers`` workers
    having done its first update. "forkserver" is the trainer's child_context
    (a new fork server each time, so its own start and imports are counted);
    "spawn" starts each worker as a fresh interpreter."""
    if start_method not in START_METHODS:
        raise ValueError(f"start method must be one of {', '.join(START_METHODS)}, got {start_method!r}")
    config = replace(config, run=replace(config.run, workers=workers))
    shared = build_shared(config)
    t0 = time.perf_counter()
    ctx = child_context() if start_method == "forkserver" else multiprocessing.get_context("spawn")
    procs = worker_processes(ctx, config, shared)
    try:
        start_children(procs)
        _wait_for_first_updates(procs, shared, timeout_s)
        seconds = time.perf_counter() - t0
    finally:
        shared.request_stop()
        stop_children(procs)
        if start_method == "forkserver":
            multiprocessing.forkserver._forkserver._stop()  # the next measurement starts its own
    return seconds


def bench_startup(
    config_path: str | Path, workers: int = 3, repeats: int = 3, map_name: str | None = None
) -> dict[str, list[float]]:
    """``startup_seconds`` of each start method, ``repeats`` times, alternating."""
    config = TrainConfig.from_yaml(config_path)
    if map_name is not None:
        config = replace(config, run=replace(config.run, map=map_name))
    times: dict[str, list[float]] = {m: [] for m in START_METHODS}
    for _ in range(repeats):
        for method in START_METHODS:
            times[method].append(startup_seconds(config, workers, method))
    return times


def load_note() -> str:
    """The 1/5/15-minute load averages and the core count, for the record."""
    try:
        one, five, fifteen = os.getloadavg()
    except OSError:
        return f"{os.cpu_count()} cores"
    return f"{os.cpu_count()} cores, load average {one:.2f} {five:.2f} {fifteen:.2f} before the run"
