"""Episode sampling: reachable, non-terminal, deterministic; B robots = B single runs."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest

from curinav_ros.core import EpisodeSampler, NavSim, RobotConfig, TaskConfig, World, load_map
from curinav_ros.core.task import clear_cells

MAPS = ["map1", "map2", "map3", "map4"]
EPISODES_PER_MAP = 1000


def bfs_components(mask: np.ndarray) -> np.ndarray:
    """Plain-Python 4-connected labelling (independent of the sampler's numba one)."""
    h, w = mask.shape
    labels = np.full((h, w), -1, dtype=np.int64)
    free = mask.tolist()
    lab = labels.tolist()
    count = 0
    for r0 in range(h):
        for c0 in range(w):
            if not free[r0][c0] or lab[r0][c0] >= 0:
                continue
            lab[r0][c0] = count
            queue = deque([(r0, c0)])
            while queue:
                r, c = queue.popleft()
                for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                    if 0 <= rr < h and 0 <= cc < w and free[rr][cc] and lab[rr][cc] < 0:
                        lab[rr][cc] = count
                        queue.append((rr, cc))
            count += 1
    return np.asarray(lab, dtype=np.int64)


@pytest.mark.parametrize("name", MAPS)
def test_sampled_episodes_are_reachable_and_not_terminal(name):
    grid = load_map(name)
    robot, task = RobotConfig(), TaskConfig()
    world = World(grid, robot)
    clear = clear_cells(grid, robot.radius + task.sample_margin)
    labels = bfs_components(clear)
    sampler = EpisodeSampler(grid, robot, task)
    rng = np.random.default_rng(2024)
    res, (ox, oy) = grid.resolution, grid.origin
    width, height = grid.size_m
    for _ in range(EPISODES_PER_MAP):
        ep = sampler.sample(rng)
        cells = []
        for x, y in ((ep.x, ep.y), (ep.goal_x, ep.goal_y)):
            assert ox <= x < ox + width and oy <= y < oy + height
            r, c = int((y - oy) // res), int((x - ox) // res)
            assert clear[r, c], f"{name}: {(x, y)} is not in a clear cell"
            assert not world.in_collision(x, y), f"{name}: {(x, y)} touches a wall"
            cells.append((r, c))
        (rs, cs), (rg, cg) = cells
        assert labels[rs, cs] == labels[rg, cg], f"{name}: no path from start to goal in {ep}"
        assert math.hypot(ep.goal_x - ep.x, ep.goal_y - ep.y) > task.goal_radius
        assert -math.pi <= ep.heading <= math.pi


def test_clear_cells_keep_the_robot_off_walls():
    # every point (here: the four corners) of a clear cell is farther than the clearance from walls
    grid = load_map("map1")
    world = World(grid, RobotConfig(radius=0.12))  # disc of radius = clearance 0.10 + 0.02
    clear = clear_cells(grid, 0.12)
    rows, cols = np.nonzero(clear)
    pick = np.random.default_rng(0).choice(rows.size, 300, replace=False)
    for r, c in zip(rows[pick].tolist(), cols[pick].tolist(), strict=True):
        for dr in (0.0, 1.0):
            for dc in (0.0, 1.0):
                x = grid.origin[0] + (c + dc) * grid.resolution
                y = grid.origin[1] + (r + dr) * grid.resolution
                assert not world.in_collision(x, y)


def run(sim: NavSim, seed: int, steps: int, action_seed: int):
    """Random-action rollout with resets; every array it produces, in order."""
    rng = np.random.default_rng(action_seed)
    out = [sim.reset(seed=seed), sim.pose.copy(), sim.goal.copy()]
    ends = 0
    for _ in range(steps):
        r = sim.step(rng.choice(3, size=sim.num_robots, p=[0.8, 0.1, 0.1]))
        out += [r.obs, r.reward, r.terminated, r.truncated, *r.info.values()]
        out += [sim.reset_done(), sim.pose.copy(), sim.goal.copy()]
        ends += int(r.terminated.sum() + r.truncated.sum())
    return out, ends


def assert_bitwise_equal(a, b):
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), f"array {k} differs"


def test_same_seed_same_episodes():
    sampler = EpisodeSampler(load_map("map3"), RobotConfig(), TaskConfig())
    a = [sampler.sample(np.random.default_rng(5)) for _ in range(3)]
    b = [sampler.sample(np.random.default_rng(5)) for _ in range(3)]
    assert a == b
    rng1, rng2 = np.random.default_rng(5), np.random.default_rng(6)
    assert [sampler.sample(rng1) for _ in range(20)] != [sampler.sample(rng2) for _ in range(20)]


def test_same_seed_same_trajectory_bit_for_bit():
    sim_a, sim_b = NavSim("map1", max_steps=150), NavSim("map1", max_steps=150)
    a, ends = run(sim_a, seed=11, steps=500, action_seed=3)
    b, _ = run(sim_b, seed=11, steps=500, action_seed=3)
    assert_bitwise_equal(a, b)
    assert ends >= 4, "the rollout should include resets"
    # and reusing one simulator gives the same again
    assert_bitwise_equal(run(sim_a, seed=11, steps=500, action_seed=3)[0], a)
    # a different seed gives different episodes
    c, _ = run(NavSim("map1", max_steps=150), seed=12, steps=50, action_seed=3)
    assert c[1].tobytes() != a[1].tobytes()


def test_b_robots_equal_b_single_runs():
    b, seed, steps = 4, 100, 300
    rng = np.random.default_rng(9)
    actions = rng.choice(3, size=(steps, b), p=[0.8, 0.1, 0.1])
    multi = NavSim("map2", num_robots=b, max_steps=120)
    singles = [NavSim("map2", num_robots=1, max_steps=120) for _ in range(b)]
    obs = multi.reset(seed=seed)
    for i, s in enumerate(singles):
        assert obs[i].tobytes() == s.reset(seed=seed + i)[0].tobytes()
    ends = 0
    for t in range(steps):
        r = multi.step(actions[t])
        for i, s in enumerate(singles):
            ri = s.step(actions[t, i : i + 1])
            assert r.obs[i].tobytes() == ri.obs[0].tobytes(), (t, i)
            assert r.reward[i] == ri.reward[0], (t, i)
            assert r.terminated[i] == ri.terminated[0] and r.truncated[i] == ri.truncated[0], (t, i)
            for key, value in r.info.items():
                assert value[i] == ri.info[key][0], (t, i, key)
        ends += int(r.terminated.sum() + r.truncated.sum())
        obs = multi.reset_done()
        for i, s in enumerate(singles):
            assert obs[i].tobytes() == s.reset_done()[0].tobytes(), (t, i)
            assert multi.pose[i].tobytes() == s.pose[0].tobytes()
            assert multi.goal[i].tobytes() == s.goal[0].tobytes()
    assert ends >= b  # episodes did end and restart


def test_reset_seed_list():
    sim = NavSim("map1", num_robots=3)
    sim.reset(seed=[7, 8, 9])
    pose = sim.pose.copy()
    sim.reset(seed=7)
    np.testing.assert_array_equal(sim.pose, pose)
    with pytest.raises(ValueError, match="2 seeds for 3 robots"):
        sim.reset(seed=[1, 2])
