"""`curinav bench sim`: the measurement function returns sane numbers (no timing claims)."""

from __future__ import annotations

import math

from curinav_ros.bench.sim_bench import bench_sim, naive_scan
from curinav_ros.cli.main import main
from curinav_ros.core import NavSim


def test_bench_sim_returns_positive_finite_numbers():
    r = bench_sim("map1", seconds=0.02, batch=4)
    expected = {
        "laser_scans_per_s", "naive_laser_scans_per_s", "laser_speedup", "env_steps_per_s_b1",
        "robot_steps_per_s_batch", "laser_scans_per_cpu_s", "env_steps_per_cpu_s_b1",
        "robot_steps_per_s_batch_visits", "visit_memory_cost", "robot_steps_per_s_batch_randomized_cast",
        "robot_steps_per_s_batch_randomized_pooled", "pooled_scanner_cost",
    }
    assert expected <= set(r)
    for key, value in r.items():
        assert isinstance(value, float) and math.isfinite(value), key
        if key not in ("laser_max_abs_diff_m", "load_1min_before"):
            assert value > 0, key
    assert r["laser_max_abs_diff_m"] < 1e-9  # naive and fast lasers agree


def test_naive_scan_agrees_with_world_scan():
    sim = NavSim("map3")
    sim.reset(seed=3)
    x, y, h = sim.pose[0]
    fast = sim.world.scan(sim.pose[:, 0], sim.pose[:, 1], sim.pose[:, 2])[0]
    assert abs(naive_scan(sim.world, x, y, h) - fast).max() < 1e-9


def test_bench_cli(capsys):
    assert main(["bench", "sim", "--seconds", "0.02", "--batch", "2", "--map", "map2"]) == 0
    out = capsys.readouterr().out
    assert "env steps/s, B=1" in out and "robot-steps/s, B=2" in out and "speed-up" in out
    assert "robot-steps/s, B=2, visit memory" in out
    assert "robot-steps/s, B=2, randomized, 185 readings pooled (v2)" in out and "pooled / cast" in out
    assert "switch B=2 robots to a prepared 40 x 30 m map" in out and "geodesic goal range" in out
    assert main(["bench", "sim", "--seconds", "0"]) == 2
