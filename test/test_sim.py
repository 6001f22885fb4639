"""NavSim: shapes, observation layout, motion, resets of ended robots only."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box

from curinav_ros.core import Episode, NavSim, SimConfig, TaskConfig, load_map, make_observation


@pytest.fixture
def hall(make_map):
    # free space x in [0.1, 3.1], y in [0.1, 2.1]
    return str(make_map(box(3.0, 2.0)))


def test_shapes_and_dtypes():
    sim = NavSim("map1", num_robots=5)
    obs = sim.reset(seed=0)
    assert obs.shape == (5, 75) and obs.dtype == np.float32 and sim.obs_size == 75
    r = sim.step(np.zeros(5, dtype=np.int64))
    assert r.obs.shape == (5, 75) and r.reward.shape == (5,) and r.reward.dtype == np.float64
    assert r.terminated.dtype == bool and r.truncated.dtype == bool
    assert set(r.info) == {"r_main", "r_position", "r_orientation", "reached", "collided", "steps"}
    assert all(v.shape == (5,) for v in r.info.values())
    assert np.all((obs[:, :72] >= 0) & (obs[:, :72] <= 1))
    np.testing.assert_allclose(obs[:, 73] ** 2 + obs[:, 74] ** 2, 1.0, atol=1e-6)


def test_returned_obs_is_a_copy():
    sim = NavSim("map1")
    obs = sim.reset(seed=0)
    obs[:] = -1
    assert not np.array_equal(sim.obs, obs)


def test_goal_features_in_robot_frame(hall):
    sim = NavSim(hall)
    # goal 1 m to the robot's left (robot faces +x, goal at +y)
    obs = sim.set_episode(0, Episode(1.0, 0.8, 0.0, 1.0, 1.8))[0]
    np.testing.assert_allclose(obs[72:], [1.0 / 7.0, 1.0, 0.0], atol=1e-7)
    # the same as the shared observation function on the sim's own ranges
    ref = make_observation(sim.ranges[0], sim.pose[0], sim.goal[0], 7.0)
    np.testing.assert_array_equal(obs, ref)


def test_motion_left_is_counter_clockwise(hall):
    sim = NavSim(hall)
    sim.set_episode(0, Episode(1.0, 1.0, math.pi / 2, 2.0, 1.0))
    sim.step([0])
    np.testing.assert_allclose(sim.pose[0], [1.0, 1.06, math.pi / 2], atol=1e-12)
    for _ in range(45):  # 45 x 8 deg = 360 deg
        sim.step([1])
    assert sim.pose[0, 2] == pytest.approx(math.pi / 2, abs=1e-9)
    np.testing.assert_array_equal(sim.pose[0, :2], [1.0, 1.06])


def test_heading_stays_wrapped(hall):
    sim = NavSim(hall)
    sim.set_episode(0, Episode(1.0, 1.0, 3.1, 2.0, 1.0))
    sim.step([1])
    assert -math.pi <= sim.pose[0, 2] < math.pi
    assert sim.pose[0, 2] == pytest.approx(3.1 + math.radians(8) - 2 * math.pi, abs=1e-12)


def test_reset_done_only_restarts_ended_robots(hall):
    sim = NavSim(hall, num_robots=3)
    sim.reset(seed=1)
    sim.set_episode(1, Episode(0.25, 1.0, math.pi, 2.0, 1.0))  # about to hit the wall at x = 0.1
    sim.step([1, 0, 1])
    assert sim.done.tolist() == [False, True, False]
    before = sim.pose.copy()
    sim.reset_done()
    np.testing.assert_array_equal(sim.pose[[0, 2]], before[[0, 2]])
    assert not np.array_equal(sim.pose[1], before[1])
    assert sim.steps.tolist() == [1, 0, 1] and not sim.done.any()


def test_set_goal_keeps_pose(hall):
    sim = NavSim(hall)
    sim.set_episode(0, Episode(1.0, 1.0, 0.3, 2.0, 1.0))
    sim.step([0])
    pose = sim.pose[0].copy()
    obs = sim.set_goal(0, 2.5, 1.5)[0]
    np.testing.assert_array_equal(sim.pose[0], pose)
    assert sim.steps[0] == 0
    d = math.hypot(2.5 - pose[0], 1.5 - pose[1])
    assert obs[72] == pytest.approx(d / 7.0, rel=1e-6)


def test_step_motion_continuous(hall):
    sim = NavSim(hall)
    sim.set_episode(0, Episode(1.0, 1.0, 0.0, 2.5, 1.0))
    r = sim.step_motion(np.array([0.03]), np.array([0.1]))
    np.testing.assert_allclose(
        sim.pose[0], [1.0 + 0.03 * math.cos(0.1), 1.0 + 0.03 * math.sin(0.1), 0.1], atol=1e-12
    )
    assert not r.terminated[0] and r.info["r_position"][0] == 0.0


def test_sim_accepts_occupancy_map_and_config(hall):
    cfg = SimConfig(task=TaskConfig(goal_radius=0.5))
    sim = NavSim(load_map(hall), config=cfg)
    sim.set_episode(0, Episode(1.0, 1.0, 0.0, 1.55, 1.0))
    assert sim.step([0]).info["reached"][0]  # 0.55 -> 0.49 m < 0.5 m


def test_compiled_observation_matches_numpy_statement():
    from curinav_ros.core.observation import make_observation_numpy

    rng = np.random.default_rng(1)
    for lead in [(), (1,), (33,), (2, 3)]:
        ranges = rng.uniform(-1.0, 9.0, lead + (72,))
        ranges[..., 5] = np.inf
        pose = rng.uniform(-5.0, 5.0, lead + (3,)) * [1, 1, 3]
        goal = rng.uniform(-5.0, 5.0, lead + (2,))
        fast = make_observation(ranges, pose, goal, 7.0)
        ref = make_observation_numpy(ranges, pose, goal, 7.0)
        assert fast.shape == ref.shape == lead + (75,) and fast.dtype == np.float32
        np.testing.assert_array_equal(fast[..., :72], ref[..., :72])
        np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-7)
        assert fast[..., 5].max() == 1.0 and fast[..., :72].min() >= 0.0
    # a shared goal broadcasts; an out= array is filled in place
    ranges, pose = rng.uniform(0, 7, (4, 72)), rng.uniform(0, 5, (4, 3))
    out = np.zeros((4, 75), dtype=np.float32)
    assert make_observation(ranges, pose, np.array([1.0, 2.0]), 7.0, out=out) is out
    np.testing.assert_allclose(
        out, make_observation_numpy(ranges, pose, np.tile([1.0, 2.0], (4, 1)), 7.0), atol=1e-7
    )


def test_the_episode_cap_counts_decisions_of_steps_per_decision_steps() -> None:
    """max_steps counts decisions; with 2.5 simulator steps per decision, 4 decisions are 10 steps."""
    for per_decision, steps in ((1.0, 4), (2.5, 10), (0.5, 2)):
        sim = NavSim("map1", 1, max_steps=4, steps_per_decision=per_decision)
        sim.reset(seed=0)
        n = 0
        while True:
            n += 1
            result = sim.step([1])  # turning in place: never a collision, never the goal
            if result.truncated[0] or result.terminated[0]:
                break
        assert (n, bool(result.truncated[0])) == (steps, True), per_decision
    with pytest.raises(ValueError, match="steps_per_decision"):
        NavSim("map1", 1, steps_per_decision=0.0)
