"""The numba laser against a slow, obviously-correct reference and known geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box

from curinav_ros.core import (
    Episode,
    EpisodeSampler,
    LaserConfig,
    NavSim,
    RobotConfig,
    TaskConfig,
    World,
    load_map,
)

MAPS = ["map1", "map2", "map3", "map4"]
POSES_PER_MAP = 50


def reference_scan(
    segments: np.ndarray, x: float, y: float, heading: float, laser: LaserConfig
) -> np.ndarray:
    """Brute force: every beam against every wall segment, exact ray-segment geometry.

    Ray p + t d (t >= 0), segment a + u (b - a) (0 <= u <= 1). Solving the 2x2
    system by Cramer's rule: with cross(v, w) = v_x w_y - v_y w_x,
    t = cross(a - p, e) / cross(d, e) and u = cross(a - p, d) / cross(d, e).
    """
    ax, ay = segments[:, 0], segments[:, 1]
    ex, ey = segments[:, 2] - ax, segments[:, 3] - ay
    out = np.empty(laser.num_beams)
    for i in range(laser.num_beams):
        angle = heading - math.pi / 2 + i * math.pi / (laser.num_beams - 1)
        dx, dy = math.cos(angle), math.sin(angle)
        denom = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((ax - x) * ey - (ay - y) * ex) / denom
            u = ((ax - x) * dy - (ay - y) * dx) / denom
        hit = (denom != 0) & (t >= 0) & (u >= 0) & (u <= 1)
        out[i] = min(laser.max_range, float(t[hit].min())) if hit.any() else laser.max_range
    return out


def test_beam_angles_follow_spec():
    angles = World(load_map("map1")).beam_angles
    assert angles.shape == (72,)
    np.testing.assert_allclose(angles, -math.pi / 2 + np.arange(72) * math.pi / 71, atol=1e-15)


@pytest.mark.parametrize("name", MAPS)
def test_laser_matches_reference_on_bundled_maps(name):
    grid = load_map(name)
    world = World(grid)
    sampler = EpisodeSampler(grid, RobotConfig(), TaskConfig())
    rng = np.random.default_rng(1234)
    episodes = [sampler.sample(rng) for _ in range(POSES_PER_MAP)]
    xs = np.array([e.x for e in episodes])
    ys = np.array([e.y for e in episodes])
    hs = np.array([e.heading for e in episodes])
    fast = world.scan(xs, ys, hs)  # one batched call
    assert fast.shape == (POSES_PER_MAP, 72)
    for b in range(POSES_PER_MAP):
        ref = reference_scan(world.segments, xs[b], ys[b], hs[b], world.laser)
        np.testing.assert_allclose(fast[b], ref, rtol=0, atol=1e-6, err_msg=f"{name} pose {b}")
        # a single-pose call gives the same answer as the batch
        single = world.scan(xs[b : b + 1], ys[b : b + 1], hs[b : b + 1])
        np.testing.assert_array_equal(single[0], fast[b])
    # Indoors every bundled map is closed and smaller than 7 m: nothing reads max range
    assert fast.max() < 7.0 and fast.min() > world.robot.radius


def analytic_box_range(x, y, angle, x0, x1, y0, y1, max_range=7.0):
    """Distance from (x, y) inside the box [x0, x1] x [y0, y1] to its boundary along ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    t = math.inf
    if c > 1e-12:
        t = min(t, (x1 - x) / c)
    elif c < -1e-12:
        t = min(t, (x0 - x) / c)
    if s > 1e-12:
        t = min(t, (y1 - y) / s)
    elif s < -1e-12:
        t = min(t, (y0 - y) / s)
    return min(t, max_range)


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, 2.5, -math.pi])
def test_laser_in_a_box_is_analytic(make_map, heading):
    # Free space x in [0.1, 1.3], y in [0.1, 0.9]; the robot is off-centre so that
    # right and left differ.
    world = World(load_map(make_map(box(1.2, 0.8))))
    x, y = 0.5, 0.3
    ranges = world.scan(np.array([x]), np.array([y]), np.array([heading]))[0]
    expected = [
        analytic_box_range(x, y, heading - math.pi / 2 + i * math.pi / 71, 0.1, 1.3, 0.1, 0.9)
        for i in range(72)
    ]
    np.testing.assert_allclose(ranges, expected, rtol=0, atol=1e-9)


def test_beam_zero_is_right_most(make_map):
    world = World(load_map(make_map(box(1.2, 0.8))))
    # heading +x: right is -y (wall at y = 0.1), left is +y (wall at y = 0.9)
    r = world.scan(np.array([0.5]), np.array([0.3]), np.array([0.0]))[0]
    assert r[0] == pytest.approx(0.2, abs=1e-9)
    assert r[71] == pytest.approx(0.6, abs=1e-9)


def test_max_range_when_nothing_is_hit(make_map):
    # A 9 m x 2 m hall at 0.05 m per cell: looking down its length from x = 0.5
    # the far wall is 8.45 m away, beyond the 7 m range.
    world = World(load_map(make_map(box(9.0, 2.0, wall_m=0.1, resolution=0.05), resolution=0.05)))
    x, y = 0.5, 1.1
    r = world.scan(np.array([x]), np.array([y]), np.array([0.0]))[0]
    assert r[35] == 7.0 and r[36] == 7.0  # the two beams closest to straight ahead
    expected = [
        analytic_box_range(x, y, -math.pi / 2 + i * math.pi / 71, 0.1, 9.1, 0.1, 2.1) for i in range(72)
    ]
    np.testing.assert_allclose(r, expected, rtol=0, atol=1e-9)
    assert r.max() == 7.0 and np.count_nonzero(r == 7.0) >= 2


def test_observation_carries_scaled_ranges(make_map):
    sim = NavSim(str(make_map(box(1.2, 0.8))), num_robots=1)
    obs = sim.set_episode(0, Episode(0.5, 0.3, 0.0, 1.0, 0.3))[0]
    assert obs.dtype == np.float32 and obs.shape == (75,)
    ranges = sim.world.scan(np.array([0.5]), np.array([0.3]), np.array([0.0]))[0]
    np.testing.assert_allclose(obs[:72], ranges / 7.0, rtol=1e-6)
    # goal 0.5 m straight ahead: distance / 7, sin(bearing) = 0, cos(bearing) = 1
    np.testing.assert_allclose(obs[72:], [0.5 / 7.0, 0.0, 1.0], atol=1e-7)


@pytest.mark.parametrize("name", ["map1", "map2"])
def test_index_layout_does_not_change_ranges(name):
    from curinav_ros.core.walls import SegmentGrid

    world = World(load_map(name))
    rng = np.random.default_rng(5)
    sampler = EpisodeSampler(world.map, RobotConfig(), TaskConfig())
    eps = [sampler.sample(rng) for _ in range(300)]
    x, y, h = (np.array([getattr(e, k) for e in eps]) for k in ("x", "y", "heading"))
    ranges = world.scan(x, y, h)
    for cell, fine, dense_threshold in [(0.05, 1, 8), (0.13, 1, 8), (0.4, 1, 8), (0.3, 4, 2), (0.5, 10, 0)]:
        world.index = SegmentGrid.build(world.segments, cell, fine=fine, dense_threshold=dense_threshold)
        if fine > 1:
            assert world.index.dense.any()
        np.testing.assert_array_equal(world.scan(x, y, h), ranges, err_msg=f"cell {cell} fine {fine}")
