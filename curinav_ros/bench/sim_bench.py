"""Simulator speed: laser scans/s, env steps/s at B=1, robot-steps/s at B=B.

Single process, single thread. Every measurement runs a warm-up first (numba
is compiled or loaded from its cache before any clock starts) and then loops
in chunks until ``seconds`` have passed. The naive laser is the obvious
alternative to ours: one pymunk ``segment_query_first`` per beam (72 per scan)
against the same wall segments, in the same pymunk space the collisions use.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pymunk

from curinav_ros.core import NavSim, SimConfig, TaskConfig, World, prepare_map
from curinav_ros.core.config import ObservationConfig, RandomizationConfig, read_yaml
from curinav_ros.core.floorplan import FAMILIES, generate_floorplan
from curinav_ros.core.task import EpisodeSampler
from curinav_ros.resources import config_dir

# The map-switch measurement: a generated map of this size, built into a simulator.
FLOORPLAN_SIZE = (40.0, 30.0)  # m
FLOORPLAN_RESOLUTION = 0.05  # m per cell, a typical SLAM map
# the families built at that size (the dense family is made for small buildings at 0.01-0.02 m)
BENCH_FAMILIES = tuple(f for f in FAMILIES if f != "dense")
BENCH_VISIT_SECTORS = 8  # the visit memory of config/train/generalist_lstm64_visits_icm_entropy.yaml
# the randomized scanner whose pooled readings the v2 generalist trains on
POOLED_SCANNER_CONFIG = "generalist_v2_icm_entropy"


def pooled_randomization() -> RandomizationConfig:
    """The sensor randomization of the v2 training config (a scanner with more readings than
    the model's beams, min-pooled to them by the scan adapter)."""
    name = POOLED_SCANNER_CONFIG
    doc = read_yaml(config_dir() / "train" / f"{name}.yaml")
    return SimConfig.from_dict(doc.get("sim"), f"config/train/{name}.yaml").randomization


def _rate(fn: Callable[[], int], seconds: float) -> tuple[float, float]:
    """Units per wall-clock second and per CPU second of this process, of ``fn``
    (which does some work and returns how many units). On a shared machine the
    CPU-time rate is the steadier of the two."""
    fn()  # warm-up
    done = 0
    start, cpu_start = time.perf_counter(), time.process_time()
    while True:
        done += fn()
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            cpu = max(time.process_time() - cpu_start, 1e-9)
            return done / elapsed, done / cpu


def naive_scan(world: World, x: float, y: float, heading: float) -> np.ndarray:
    """Reference laser: one pymunk segment query per beam."""
    max_range = world.laser.max_range
    shape_filter = pymunk.ShapeFilter()
    out = np.empty(world.beam_angles.shape[0])
    for k, a in enumerate((heading + world.beam_angles).tolist()):
        end = (x + max_range * math.cos(a), y + max_range * math.sin(a))
        hit = world.space.segment_query_first((x, y), end, 0.0, shape_filter)
        out[k] = max_range if hit is None else hit.alpha * max_range
    return out


def _poses(sim: NavSim, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    eps = [sim.sampler.sample(rng) for _ in range(n)]
    return [(np.array([e.x]), np.array([e.y]), np.array([e.heading])) for e in eps]


def _stepper(sim: NavSim, seed: int, chunk: int) -> Callable[[], int]:
    """Random actions, reset_done() on ended episodes; returns robot-steps done."""
    rng = np.random.default_rng(seed)
    sim.reset(seed=seed)
    b = sim.num_robots
    actions = rng.integers(0, 3, size=(4096, b))
    state = {"t": 0}

    def run() -> int:
        t = state["t"]
        for _ in range(chunk):
            r = sim.step(actions[t])
            t = (t + 1) % 4096
            if r.terminated.any() or r.truncated.any():
                sim.reset_done()
        state["t"] = t
        return chunk * b

    return run


def bench_floorplan(seed: int = 0, families: tuple[str, ...] = BENCH_FAMILIES) -> dict[str, float]:
    """Seconds (wall clock, and CPU time of this process: ``*_cpu_s``) to generate a
    40 x 30 m map of each family and index it for the simulator: ``World`` (wall
    segments, laser index, pymunk space) and ``EpisodeSampler`` (the robot's clear
    cells and their regions), i.e. what a worker does to switch maps."""
    generate_floorplan("rooms", 4.0, 3.0, 0.05, seed)  # warm-up: numba kernels compiled or loaded
    World(generate_floorplan("angled", 4.0, 3.0, 0.05, seed))
    out: dict[str, float] = {}
    for family in families:
        t0, c0 = time.perf_counter(), time.process_time()
        grid = generate_floorplan(family, *FLOORPLAN_SIZE, FLOORPLAN_RESOLUTION, seed)
        t1, c1 = time.perf_counter(), time.process_time()
        config = SimConfig()
        World(grid, config.robot, config.laser)
        t2, c2 = time.perf_counter(), time.process_time()
        EpisodeSampler(grid, config.robot, config.task)
        t3, c3 = time.perf_counter(), time.process_time()
        out[f"floorplan_{family}_generate_s"] = t1 - t0
        out[f"floorplan_{family}_world_s"] = t2 - t1
        out[f"floorplan_{family}_sampler_s"] = t3 - t2
        out[f"floorplan_{family}_total_s"] = t3 - t0
        out[f"floorplan_{family}_generate_cpu_s"] = c1 - c0
        out[f"floorplan_{family}_world_cpu_s"] = c2 - c1
        out[f"floorplan_{family}_sampler_cpu_s"] = c3 - c2
        out[f"floorplan_{family}_total_cpu_s"] = c3 - c0  # on a shared machine, the steadier figure
    return out


# The geodesic goal range of the switch measurement with long goals (m).
SWITCH_GOAL_RANGE = (5.0, 15.0)


def _timed(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Median wall seconds and median CPU seconds of ``repeat`` calls of ``fn``."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu))


def bench_map_switch(batch: int = 64, seed: int = 0, repeat: int = 5) -> dict[str, float]:
    """What a worker's training thread pays to move its B robots to a map prepared ahead
    (``NavSim.set_map`` of a ``PreparedMap``: swap, B new episodes, B scans), between two
    40 x 30 m rooms maps, with the paper's draw and with a geodesic goal range; and what
    the background thread pays to prepare the range draw's distance fields of one map
    (on top of the generate + index line). Seconds, wall clock and CPU (``*_cpu_s``)."""
    size, res = FLOORPLAN_SIZE, FLOORPLAN_RESOLUTION
    grids = [generate_floorplan("rooms", *size, res, seed + k) for k in range(2)]
    plain = SimConfig()
    ranged = SimConfig(task=TaskConfig(goal_distance_min=SWITCH_GOAL_RANGE[0],
                                       goal_distance_max=SWITCH_GOAL_RANGE[1]))
    out: dict[str, float] = {}
    for name, config in (("switch", plain), ("switch_range", ranged)):
        t0, c0 = time.perf_counter(), time.process_time()
        maps = [prepare_map(g, config) for g in grids]
        out[f"{name}_prepare_s"] = (time.perf_counter() - t0) / len(grids)
        out[f"{name}_prepare_cpu_s"] = (time.process_time() - c0) / len(grids)
        sim = NavSim(maps[0], num_robots=batch, config=config)
        sim.reset(seed=seed)

        def switch(sim: NavSim = sim, maps: list = maps, turn: list = [0]) -> None:  # noqa: B006
            turn[0] += 1
            sim.set_map(maps[turn[0] % 2])

        switch()  # warm-up
        out[f"{name}_s"], out[f"{name}_cpu_s"] = _timed(switch, repeat)
    out["switch_batch"] = float(batch)
    return out


def bench_sim(
    map_name: str = "map1", seconds: float = 2.0, batch: int = 64, seed: int = 0, floorplan: bool = True
) -> dict[str, float]:
    """Measure the simulator; returns a dict of rates (per second) and a sanity diff."""
    try:
        load_before = os.getloadavg()[0]
    except OSError:  # pragma: no cover - not on Linux/macOS
        load_before = math.nan
    sim1 = NavSim(map_name, num_robots=1)
    world = sim1.world
    poses = _poses(sim1, 512, seed)

    # Fast and naive lasers must agree before their speeds mean anything.
    diff = 0.0
    for x, y, h in poses[:32]:
        fast = world.scan(x, y, h)[0]
        diff = max(diff, float(np.max(np.abs(fast - naive_scan(world, x[0], y[0], h[0])))))

    def fast_scans() -> int:
        for x, y, h in poses:
            world.scan(x, y, h)
        return len(poses)

    def naive_scans() -> int:
        for x, y, h in poses[:64]:
            naive_scan(world, x[0], y[0], h[0])
        return 64

    laser, laser_cpu = _rate(fast_scans, seconds)
    naive, naive_cpu = _rate(naive_scans, seconds)
    steps1, steps1_cpu = _rate(_stepper(sim1, seed, 500), seconds)
    simb = NavSim(map_name, num_robots=batch)
    steps_b, steps_b_cpu = _rate(_stepper(simb, seed, 20), seconds)
    # the same batch with the visit memory (core/visits.py) in its observation
    visits = replace(SimConfig(), observation=replace(ObservationConfig(), visit_sectors=BENCH_VISIT_SECTORS))
    simv = NavSim(map_name, num_robots=batch, config=visits)
    steps_v, steps_v_cpu = _rate(_stepper(simv, seed, 20), seconds)
    # randomized sensors: the model's beams cast directly, against the v2 scanner's pooled readings
    pooled = pooled_randomization()
    cast = replace(pooled, scanner=replace(pooled.scanner, num_readings=0, fov_deg=0.0))
    rates = {}
    for name, randomization in (("cast", cast), ("pooled", pooled)):
        sim = NavSim(map_name, num_robots=batch, config=replace(SimConfig(), randomization=randomization))
        rates[name] = _rate(_stepper(sim, seed, 20), seconds)
    (steps_c, steps_c_cpu), (steps_p, steps_p_cpu) = rates["cast"], rates["pooled"]
    extra = {**bench_floorplan(seed), **bench_map_switch(batch, seed)} if floorplan else {}
    return {
        **extra,
        # per wall-clock second
        "laser_scans_per_s": laser,
        "naive_laser_scans_per_s": naive,
        "laser_speedup": laser / naive,
        "env_steps_per_s_b1": steps1,
        "robot_steps_per_s_batch": steps_b,
        "robot_steps_per_s_batch_visits": steps_v,
        "visit_memory_cost": steps_b / steps_v,  # time per step with the memory over without
        "robot_steps_per_s_batch_randomized_cast": steps_c,
        "robot_steps_per_s_batch_randomized_pooled": steps_p,
        "pooled_scanner_cost": steps_c / steps_p,
        # per CPU second of this process
        "laser_scans_per_cpu_s": laser_cpu,
        "naive_laser_scans_per_cpu_s": naive_cpu,
        "laser_speedup_cpu": laser_cpu / naive_cpu,
        "env_steps_per_cpu_s_b1": steps1_cpu,
        "robot_steps_per_cpu_s_batch": steps_b_cpu,
        "robot_steps_per_cpu_s_batch_visits": steps_v_cpu,
        "visit_memory_cost_cpu": steps_b_cpu / steps_v_cpu,
        "robot_steps_per_cpu_s_batch_randomized_cast": steps_c_cpu,
        "robot_steps_per_cpu_s_batch_randomized_pooled": steps_p_cpu,
        "pooled_scanner_cost_cpu": steps_c_cpu / steps_p_cpu,
        "pooled_scanner_readings": float(pooled.scanner.num_readings),
        "laser_max_abs_diff_m": diff,
        "batch": float(batch),
        "wall_segments": float(world.segments.shape[0]),
        "load_1min_before": float(load_before),
        "cpu_count": float(os.cpu_count() or 1),
    }
