"""Extrinsic reward terms (SPEC: Extrinsic reward) and episode ends on hand-built cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import box

from curinav_ros.core import Episode, NavSim, RewardConfig, compute_reward

CFG = RewardConfig()
GOAL_RADIUS = 0.20
FORWARD, LEFT, RIGHT = 0, 1, 2
LAMBDA_W = 1.0 / (200.0 * math.pi)


def reward(prev, new, heading, goal, collided=False):
    return compute_reward(
        CFG,
        GOAL_RADIUS,
        np.array([prev], dtype=float),
        np.array([new], dtype=float),
        np.array([heading], dtype=float),
        np.array([goal], dtype=float),
        np.array([collided]),
    )


# ------------------------------------------------------------ compute_reward
def test_paper_constants():
    assert (CFG.r_reach, CFG.r_collision, CFG.r_position) == (1.0, -5.0, -0.05)
    assert CFG.lambda_g == 0.15 and CFG.lambda_p == 1.0
    assert CFG.lambda_w == pytest.approx(LAMBDA_W, rel=1e-15)


def test_turn_in_place_costs_position_penalty():
    r = reward((1.0, 1.0), (1.0, 1.0), math.radians(8), (2.0, 1.0))
    assert r.position[0] == -0.05
    assert r.main[0] == 0.0  # no progress
    assert r.orientation[0] == pytest.approx(-math.radians(8), abs=1e-12)
    assert r.total[0] == pytest.approx(-0.05 - LAMBDA_W * math.radians(8), abs=1e-12)


def test_moving_straight_at_goal_earns_progress_and_no_orientation_penalty():
    r = reward((1.0, 1.0), (1.06, 1.0), 0.0, (2.0, 1.0))
    assert r.main[0] == pytest.approx(0.15 * 0.06, abs=1e-12)
    assert r.position[0] == 0.0
    assert r.orientation[0] == 0.0  # facing the goal
    assert r.total[0] == pytest.approx(0.15 * 0.06, abs=1e-12)
    assert not r.reached[0] and not r.collided[0]


def test_moving_away_loses_progress():
    r = reward((1.0, 1.0), (0.94, 1.0), math.pi, (2.0, 1.0))
    assert r.main[0] == pytest.approx(-0.15 * 0.06, abs=1e-12)


def test_facing_away_costs_one_two_hundredth():
    # Facing exactly away from the goal: r_w = -pi, weighted -(1/(200 pi)) * pi = -0.005
    r = reward((1.0, 1.0), (1.0, 1.0), math.pi, (2.0, 1.0))
    assert r.orientation[0] == pytest.approx(-math.pi, abs=1e-12)
    contribution = r.total[0] - r.main[0] - CFG.lambda_p * r.position[0]
    assert contribution == pytest.approx(-LAMBDA_W * math.pi, abs=1e-12)
    assert contribution == pytest.approx(-0.005, abs=1e-12)


def test_orientation_is_symmetric_and_wrapped():
    # goal to the north-east; headings equally far left and right give the same penalty
    a = reward((0, 0), (0, 0), math.pi / 4 + 0.3, (1, 1)).orientation[0]
    b = reward((0, 0), (0, 0), math.pi / 4 - 0.3, (1, 1)).orientation[0]
    c = reward((0, 0), (0, 0), math.pi / 4 + 0.3 - 4 * math.pi, (1, 1)).orientation[0]
    assert a == pytest.approx(-0.3, abs=1e-12) and b == pytest.approx(a, abs=1e-12)
    assert c == pytest.approx(a, abs=1e-9)


def test_collision_and_reach_main_terms():
    coll = reward((1.0, 1.0), (1.03, 1.0), 0.0, (2.0, 1.0), collided=True)
    assert coll.main[0] == -5.0 and coll.collided[0] and not coll.reached[0]
    reach = reward((1.0, 1.0), (1.06, 1.0), 0.0, (1.25, 1.0))
    assert reach.main[0] == 1.0 and reach.reached[0]
    # a collision ends the episode first even inside the goal radius
    both = reward((1.0, 1.0), (1.06, 1.0), 0.0, (1.25, 1.0), collided=True)
    assert both.main[0] == -5.0 and not both.reached[0]


def test_reward_is_per_robot():
    r = compute_reward(
        CFG,
        GOAL_RADIUS,
        np.array([[1.0, 1.0], [1.0, 1.0]]),
        np.array([[1.06, 1.0], [1.0, 1.0]]),
        np.array([0.0, math.pi]),
        np.array([[2.0, 1.0], [2.0, 1.0]]),
        np.array([False, False]),
    )
    np.testing.assert_allclose(r.position, [0.0, -0.05])
    np.testing.assert_allclose(r.main, [0.009, 0.0], atol=1e-12)


# ------------------------------------------------------------ through NavSim
@pytest.fixture
def open_sim(make_map):
    # free space x in [0.1, 3.1], y in [0.1, 2.1]
    return NavSim(str(make_map(box(3.0, 2.0))), num_robots=1)


def check_total(r):
    i = r.info
    total = i["r_main"] + CFG.lambda_p * i["r_position"] + CFG.lambda_w * i["r_orientation"]
    np.testing.assert_allclose(r.reward, total, rtol=0, atol=1e-15)


def test_sim_forward_at_goal(open_sim):
    open_sim.set_episode(0, Episode(1.0, 1.0, 0.0, 2.0, 1.0))
    r = open_sim.step([FORWARD])
    assert r.info["r_main"][0] == pytest.approx(0.15 * 0.06, abs=1e-12)
    assert r.info["r_position"][0] == 0.0
    assert r.info["r_orientation"][0] == 0.0
    assert not r.terminated[0] and not r.truncated[0]
    np.testing.assert_allclose(open_sim.pose[0], [1.06, 1.0, 0.0], atol=1e-12)
    check_total(r)


def test_sim_turns(open_sim):
    open_sim.set_episode(0, Episode(1.0, 1.0, 0.0, 2.0, 1.0))
    r = open_sim.step([LEFT])
    assert r.info["r_position"][0] == -0.05
    assert r.info["r_main"][0] == 0.0
    assert r.info["r_orientation"][0] == pytest.approx(-math.radians(8), abs=1e-12)
    assert open_sim.pose[0, 2] == pytest.approx(math.radians(8), abs=1e-12)  # left = CCW
    check_total(r)
    r = open_sim.step([RIGHT])
    r = open_sim.step([RIGHT])
    assert open_sim.pose[0, 2] == pytest.approx(-math.radians(8), abs=1e-12)
    np.testing.assert_array_equal(open_sim.pose[0, :2], [1.0, 1.0])  # never moved
    check_total(r)


def test_sim_facing_away(open_sim):
    open_sim.set_episode(0, Episode(1.0, 1.0, 0.0, 0.5, 1.0))  # goal behind the robot
    r = open_sim.step([LEFT])  # a turn towards it: still almost facing away
    assert r.info["r_orientation"][0] == pytest.approx(-(math.pi - math.radians(8)), abs=1e-12)
    check_total(r)


def test_sim_collision_terminates(open_sim):
    # wall at x = 0.1; the robot at x = 0.25 facing it touches after 0.05 of the 0.06 m step
    open_sim.set_episode(0, Episode(0.25, 1.0, math.pi, 2.0, 1.0))
    r = open_sim.step([FORWARD])
    assert r.terminated[0] and not r.truncated[0]
    assert r.info["collided"][0] and not r.info["reached"][0]
    assert r.info["r_main"][0] == -5.0
    check_total(r)
    # the robot stops at the contact point, not inside the wall
    assert open_sim.pose[0, 0] == pytest.approx(0.2, abs=1e-6)
    assert open_sim.pose[0, 0] >= 0.2 - 1e-9
    with pytest.raises(RuntimeError, match="no running episode"):
        open_sim.step([FORWARD])


def test_sim_reach_terminates(open_sim):
    open_sim.set_episode(0, Episode(1.0, 1.0, 0.0, 1.25, 1.0))
    r = open_sim.step([FORWARD])  # 0.25 -> 0.19 m, inside the 0.20 m radius
    assert r.terminated[0] and not r.truncated[0]
    assert r.info["reached"][0] and not r.info["collided"][0]
    assert r.info["r_main"][0] == 1.0
    check_total(r)


def test_step_cap_truncates(make_map):
    sim = NavSim(str(make_map(box(3.0, 2.0))), num_robots=1, max_steps=3)
    sim.set_episode(0, Episode(1.0, 1.0, 0.0, 2.0, 1.0))
    for k in (1, 2):
        r = sim.step([LEFT])
        assert not r.terminated[0] and not r.truncated[0] and r.info["steps"][0] == k
    r = sim.step([LEFT])
    assert not r.terminated[0] and r.truncated[0] and r.info["steps"][0] == 3
    assert sim.done[0]
    sim.reset(seed=0)
    assert not sim.done[0] and sim.steps[0] == 0


def test_default_step_caps(open_sim):
    assert open_sim.max_steps == 7000


# ------------------------------------------------------------ no tunnelling
@pytest.fixture
def thin_wall_map(make_map):
    occ = box(2.0, 1.0)
    occ[:, 110] = True  # a 1-cell (0.01 m) wall at x in [1.10, 1.11] splitting the room
    return str(make_map(occ))


def test_forward_into_thin_wall_collides(thin_wall_map):
    sim = NavSim(thin_wall_map)
    x0 = 1.10 - 0.10 - 0.005  # 5 mm short of touching
    assert not sim.world.in_collision(x0, 0.6)
    sim.set_episode(0, Episode(x0, 0.6, 0.0, 0.5, 0.6))
    r = sim.step_motion(np.array([0.06]), np.zeros(1))
    assert r.info["collided"][0] and r.terminated[0]
    assert sim.pose[0, 0] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("heading", [0.0, 0.3, -0.7])
def test_long_jump_cannot_tunnel(thin_wall_map, heading):
    # a 0.5 m jump would land well clear on the other side if only the end pose were tested
    sim = NavSim(thin_wall_map)
    sim.set_episode(0, Episode(0.95, 0.6, heading, 0.5, 0.6))
    end_x = 0.95 + 0.5 * math.cos(heading)
    assert end_x - 0.1 > 1.11  # the end pose alone would be collision-free
    r = sim.step_motion(np.array([0.5]), np.zeros(1))
    assert r.info["collided"][0]
    assert sim.pose[0, 0] <= 1.0 + 1e-6


def test_random_driving_never_crosses_thin_wall(thin_wall_map):
    sim = NavSim(thin_wall_map, num_robots=8)
    sim.reset(seed=7)
    rng = np.random.default_rng(7)
    side = sim.pose[:, 0] > 1.105
    ends = 0
    for _ in range(400):
        r = sim.step(rng.choice(3, size=8, p=[0.8, 0.1, 0.1]))
        np.testing.assert_array_equal(sim.pose[:, 0] > 1.105, side)
        ends += int(r.info["collided"].sum())
        sim.reset_done()
        side = sim.pose[:, 0] > 1.105
        # a new goal is always on the robot's own side (each side is its own component)
        np.testing.assert_array_equal(sim.goal[:, 0] > 1.105, side)
    assert ends > 0  # the robots did run into walls


def test_compiled_reward_matches_numpy_statement():
    from curinav_ros.core.task import compute_reward_numpy

    rng = np.random.default_rng(0)
    for b in (1, 5, 200):
        prev = rng.uniform(0, 5, (b, 2))
        new = prev + rng.choice([0, 1], (b, 1)) * rng.normal(0, 0.06, (b, 2))
        heading = rng.uniform(-10, 10, b)
        goal = prev + rng.normal(0, 0.3, (b, 2))
        collided = rng.random(b) < 0.2
        fast = compute_reward(CFG, GOAL_RADIUS, prev, new, heading, goal, collided)
        ref = compute_reward_numpy(CFG, GOAL_RADIUS, prev, new, heading, goal, collided)
        for name in ("main", "position", "reached", "collided"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name), err_msg=name)
        # arctan2 may differ in the last bit between numpy's SIMD code and libm
        np.testing.assert_allclose(fast.orientation, ref.orientation, rtol=0, atol=1e-14)
        np.testing.assert_allclose(fast.total, ref.total, rtol=0, atol=1e-15)
