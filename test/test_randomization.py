"""Sensor and body randomization (sim.randomization, core/sensor.py): each draw within its
range, deterministic by seed, off = the paper's simulator bit for bit, and what the policy
sees in training equals what policy_node makes of the same LaserScan."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import LaserScan

from curinav_ros.core.config import (
    SENSOR_PRESETS,
    ConfigError,
    RandomizationConfig,
    ScannerConfig,
    SimConfig,
)
from curinav_ros.core.laser import cast_rays
from curinav_ros.core.motion import covered_per_decision
from curinav_ros.core.observation import make_observation
from curinav_ros.core.robots import Limits
from curinav_ros.core.scan_adapter import ScanAdapter, ScanAdapterConfig
from curinav_ros.core.sensor import DRAWN_FIELDS, scanner_geometry
from curinav_ros.core.sim import NavSim
from curinav_ros.core.task import Episode
from curinav_ros.ros import messages as m

ON = RandomizationConfig(enabled=True)


def randomized(**fields: object) -> SimConfig:
    return replace(SimConfig(), randomization=replace(ON, **fields))


def fixed(**fields: object) -> SimConfig:
    """Randomization on, every range collapsed to 'nothing changes' except ``fields``."""
    quiet = dict(
        laser_max_range=(7.0, 7.0), range_noise=(0.0, 0.0), range_noise_rel=(0.0, 0.0),
        drop_rate=(0.0, 0.0), angle_offset_deg=(0.0, 0.0), robot_radius=(0.0, 0.0),
        forward_noise=(0.0, 0.0), turn_noise=(0.0, 0.0),
    )
    quiet.update(fields)
    return randomized(**quiet)


def run(sim: NavSim, steps: int, seed: int = 3) -> list[np.ndarray]:
    """Observations of ``steps`` steps of a fixed action pattern, new episodes as they end."""
    obs = [sim.reset(seed=seed)]
    for k in range(steps):
        r = sim.step(np.full(sim.num_robots, (0, 0, 1, 0, 2)[k % 5]))
        obs.append(r.obs.copy())
        sim.reset_done()
    return obs


def test_off_is_the_paper_simulator_bit_for_bit() -> None:
    """Disabled (whatever its ranges say): no randomizer, the same observations and poses as the
    default config, and each observation is the ray cast's ranges through make_observation."""
    off = replace(SimConfig(), randomization=replace(ON, enabled=False, laser_max_range=(3.5, 3.5)))
    a, b = NavSim("map2", 3, SimConfig()), NavSim("map2", 3, off)
    assert b.randomized is None
    for oa, ob in zip(run(a, 60), run(b, 60), strict=True):
        assert np.array_equal(oa, ob)
    assert np.array_equal(a.pose, b.pose)
    ranges = a.world.scan(a.pose[:, 0], a.pose[:, 1], a.pose[:, 2])
    expected = make_observation(ranges, a.pose, a.goal, a.config.laser.max_range)
    assert np.array_equal(a.obs, expected)


def test_episode_draws_lie_in_their_ranges_and_cover_them() -> None:
    sim = NavSim("map1", 1, randomized())
    sim.reset(seed=11)
    draws = []
    for _ in range(400):
        sim.set_episode(0, sim.sampler.sample(sim._rngs[0]))
        draws.append(sim.randomized.draws[0].copy())
    draws = np.array(draws)
    for k, name in enumerate(DRAWN_FIELDS):
        lo, hi = getattr(ON, name)
        assert draws[:, k].min() >= lo and draws[:, k].max() <= hi, name
        # uniform: 400 draws come within 3 % of the range's ends and spread over it
        assert draws[:, k].min() - lo < 0.03 * (hi - lo) and hi - draws[:, k].max() < 0.03 * (hi - lo), name
        assert abs(draws[:, k].mean() - (lo + hi) / 2) < 0.05 * (hi - lo), name
    assert sim.randomized.radius.shape == (1,)


def test_laser_range_is_the_drawn_range_and_beyond_it_is_inf_then_the_model_max() -> None:
    sim = NavSim("map3", 8, fixed(laser_max_range=(3.5, 5.0)))  # map3 is 5.3 x 3.8 m
    sim.reset(seed=5)
    rz = sim.randomized
    raw = rz.raw
    rmax = rz.range_max
    assert ((rmax >= np.float32(3.5)) & (rmax <= np.float32(5.0))).all() and np.unique(rmax).size == 8
    finite = np.isfinite(raw)
    limit = np.broadcast_to(rmax[:, None], raw.shape)
    assert (raw[finite] <= limit[finite]).all()
    assert np.isinf(raw).any() and finite.any()
    # +inf reads as the model's 7 m; a finite reading is itself, clipped to 7 m
    model = sim.ranges
    assert np.array_equal(model[np.isinf(raw)], np.full(np.isinf(raw).sum(), 7.0))
    assert np.allclose(model[finite], np.minimum(raw[finite], 7.0), rtol=0, atol=1e-6)
    # the true distance of a beam read as +inf is at least the robot's range
    pose = sim.pose
    truth = cast_rays(sim.world.index, pose[:, 0], pose[:, 1], pose[:, 2], rz.beam_angles, 20.0)
    assert (truth[np.isinf(raw)] >= limit[np.isinf(raw)] - 1e-6).all()


def scan_truth(sim: NavSim, heading: np.ndarray, cap: float) -> np.ndarray:
    """Exact distances along the randomized scanner's beams from the robots' positions."""
    pose = sim.pose
    return cast_rays(sim.world.index, pose[:, 0], pose[:, 1], heading, sim.randomized.beam_angles, cap)


def test_range_noise_has_the_drawn_standard_deviation() -> None:
    sim = NavSim("map1", 16, fixed(range_noise=(0.02, 0.02), laser_max_range=(12.0, 12.0)))
    sim.reset(seed=2)
    rz = sim.randomized
    errors = []
    for _ in range(20):
        truth = scan_truth(sim, sim.pose[:, 2], 12.0)
        sim._observe()
        errors.append((rz.raw.astype(np.float64) - truth)[truth < 11.0])
    err = np.concatenate(errors)
    assert abs(err.mean()) < 0.002
    assert err.std() == pytest.approx(0.02, rel=0.05)


def test_dropped_readings_are_nan_at_the_drawn_rate_and_held_or_filled() -> None:
    sim = NavSim("map1", 16, fixed(drop_rate=(0.1, 0.1)))
    sim.reset(seed=4)
    lost = []
    for _ in range(10):
        sim._observe()
        lost.append(np.isnan(sim.randomized.raw))
        assert np.isfinite(sim.ranges).all()  # the adapter holds or fills every lost beam
    assert np.mean(lost) == pytest.approx(0.1, abs=0.01)


def test_angle_offset_turns_the_scanner() -> None:
    sim = NavSim("map2", 4, fixed(angle_offset_deg=(5.0, 5.0), laser_max_range=(12.0, 12.0)))
    sim.reset(seed=6)
    rz = sim.randomized
    turned = sim.pose[:, 2] + math.radians(5.0)
    truth = cast_rays(sim.world.index, sim.pose[:, 0], sim.pose[:, 1], turned, rz.beam_angles, 12.0)
    hit = truth < 12.0
    np.testing.assert_allclose(rz.raw[hit], truth[hit].astype(np.float32), rtol=1e-6)
    straight = scan_truth(sim, sim.pose[:, 2], 12.0)
    assert not np.allclose(straight, truth)


def wall_distance(sim: NavSim, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest wall segment."""
    seg = sim.world.segments
    a, d = seg[:, :2], seg[:, 2:] - seg[:, :2]
    t = np.clip(((np.array([x, y]) - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-18), 0.0, 1.0)
    return float(np.hypot(*(a + t[:, None] * d - np.array([x, y])).T).min())


@pytest.mark.parametrize("radius", [0.09, 0.12])
def test_robot_radius_is_the_disc_that_collides(radius: float) -> None:
    """Driving straight on until the collision stops the disc touching a wall: its centre is then
    the drawn radius from the nearest wall."""
    sim = NavSim("map1", 1, fixed(robot_radius=(radius, radius)))
    sim.reset(seed=1)
    assert sim.randomized.radius[0] == pytest.approx(radius)
    free = sim.sampler.sample(np.random.default_rng(8))
    assert wall_distance(sim, free.x, free.y) > radius
    sim.set_episode(0, Episode(free.x, free.y, 0.0, free.x + 50.0, free.y))
    for _ in range(2000):
        r = sim.step(0)
        if r.terminated[0]:
            break
    assert r.info["collided"][0]
    assert wall_distance(sim, sim.pose[0, 0], sim.pose[0, 1]) == pytest.approx(radius, abs=1e-4)


def test_executed_steps_scatter_around_the_commanded_ones() -> None:
    sim = NavSim("map1", 32, fixed(forward_noise=(0.1, 0.1), turn_noise=(0.2, 0.2)))
    sim.reset(seed=7)
    moved, turned = [], []
    for k in range(30):
        before = sim.pose.copy()
        action = 0 if k % 2 == 0 else 1
        r = sim.step(np.full(32, action))
        ok = ~r.terminated & ~r.truncated
        if action == 0:
            moved.append(np.hypot(*(sim.pose[ok, :2] - before[ok, :2]).T))
        else:
            turned.append((sim.pose[ok, 2] - before[ok, 2] + math.pi) % (2 * math.pi) - math.pi)
        sim.reset_done()
    moved, turned = np.concatenate(moved), np.concatenate(turned)
    step, turn = sim.config.robot.forward_step, sim.config.robot.turn_step
    assert moved.mean() == pytest.approx(step, rel=0.03)
    assert moved.std() == pytest.approx(0.1 * step, rel=0.2)
    assert turned.mean() == pytest.approx(turn, rel=0.05)
    assert turned.std() == pytest.approx(0.2 * turn, rel=0.2)


@pytest.mark.parametrize(("linear", "angular"), [(0.32, 0.59), (1.5, 0.0)], ids=["burger", "slow-linear"])
def test_ramped_steps_cover_what_a_ramping_base_covers_in_a_decision(linear: float, angular: float) -> None:
    """Each step covers what core/motion's VelocityRamp, run at ramp_ticks control ticks per
    decision from rest, covers in that decision (covered_per_decision, an independent plain-
    Python integration): the speed carries over from step to step, into a turn as well."""
    ticks = 5
    cfg = fixed(linear_ramp=(linear, linear), angular_ramp=(angular, angular), ramp_ticks=ticks)
    sim = NavSim("halls/hall_30x15", 1, cfg)
    actions = [0, 0, 0, 1, 1, 0, 2, 0, 0, 1, 0, 0]
    rate = 4.0  # any rate: the ramp is a fraction of the period
    step, turn = sim.config.robot.forward_step, sim.config.robot.turn_step
    period = 1.0 / rate
    limits = Limits(
        max_linear_velocity=step * rate, max_angular_velocity=turn * rate,
        max_linear_acceleration=step * rate / (linear * period) if linear else 1e12,
        max_linear_deceleration=step * rate / (linear * period) if linear else 1e12,
        max_angular_acceleration=turn * rate / (angular * period) if angular else 1e12,
        max_angular_deceleration=turn * rate / (angular * period) if angular else 1e12,
    )  # fmt: skip
    command = {0: (step * rate, 0.0), 1: (0.0, turn * rate), 2: (0.0, -turn * rate)}
    expected = covered_per_decision(limits, [command[a] for a in actions], rate, rate * ticks)
    sim.reset(seed=5)  # a start in the open hall, from which these 12 steps hit nothing
    for action, (distance, angle) in zip(actions, expected, strict=True):
        before = sim.pose[0].copy()
        r = sim.step([action])
        assert not (r.terminated[0] or r.truncated[0])
        turned = (sim.pose[0, 2] - before[2] + math.pi) % (2 * math.pi) - math.pi
        assert turned == pytest.approx(angle, abs=1e-9)
        assert np.hypot(*(sim.pose[0, :2] - before[:2])) == pytest.approx(distance, abs=1e-9)
    first, _ = expected[0]
    assert first < step if linear else first == pytest.approx(step)  # from rest: short of a full step
    assert expected[3][0] > 0.0  # a turn right after driving still drives on


def test_ramps_off_draw_nothing_and_new_episodes_start_at_rest() -> None:
    cfg = randomized()
    assert not cfg.randomization.ramped
    ramped = randomized(linear_ramp=(0.2, 0.4), angular_ramp=(0.3, 0.6))
    sim = NavSim("map3", 4, ramped)
    sim.reset(seed=9)
    ramp = sim.randomized.ramp
    assert ((ramp[:, 0] >= 0.2) & (ramp[:, 0] <= 0.4)).all()
    assert ((ramp[:, 1] >= 0.3) & (ramp[:, 1] <= 0.6)).all()
    assert (sim.randomized.speed == 0.0).all()
    # The draws of everything else are those of the same config without ramps.
    plain = NavSim("map3", 4, cfg)
    plain.reset(seed=9)
    np.testing.assert_array_equal(plain.randomized.draws, sim.randomized.draws)
    sim.step(np.zeros(4, dtype=np.int64))
    assert (sim.randomized.speed[:, 0] > 0.0).all()
    sim.randomized.start(1)
    assert (sim.randomized.speed[1] == 0.0).all() and sim.randomized.speed[0, 0] > 0.0


def test_deterministic_by_seed_and_robot_i_is_a_one_robot_sim_seeded_s_plus_i() -> None:
    cfg = randomized()
    a, b = run(NavSim("map3", 3, cfg), 40, seed=9), run(NavSim("map3", 3, cfg), 40, seed=9)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    other = run(NavSim("map3", 3, cfg), 40, seed=10)
    assert not np.array_equal(a[-1], other[-1])
    single = run(NavSim("map3", 1, cfg), 40, seed=9 + 2)
    assert all(np.array_equal(x[2], y[0]) for x, y in zip(a, single, strict=True))


def laserscan(sim: NavSim, i: int) -> LaserScan:
    """Robot i's last scan as a LaserScan, as policy_node receives it over DDS."""
    n, amin, amax, inc = scanner_geometry(sim.config)
    msg = LaserScan()
    msg.header.frame_id = "laser"
    msg.angle_min, msg.angle_max, msg.angle_increment = amin, amax, inc
    msg.range_min = sim.config.randomization.scanner.range_min
    msg.range_max = float(sim.randomized.range_max[i])
    msg.ranges = [float(r) for r in sim.randomized.raw[i]]
    assert len(msg.ranges) == n
    return deserialize_message(serialize_message(msg), LaserScan)


@pytest.mark.parametrize(
    "config",
    [
        fixed(laser_max_range=(3.5, 3.5), drop_rate=(0.05, 0.05), range_noise=(0.01, 0.01)),
        replace(SimConfig(), randomization=SENSOR_PRESETS["lds01"]),
        replace(SimConfig(), randomization=SENSOR_PRESETS["lds01_zero"]),
        randomized(),
    ],
    ids=["3.5m-model-beams", "lds01-360x1deg", "lds01-zero-codes", "full-randomization"],
)
def test_training_observation_is_what_policy_node_makes_of_the_scan(config: SimConfig) -> None:
    """Over whole episodes (held beams carry over scans): each simulator observation equals
    make_observation(ScanAdapter.adapt(scan_fields(LaserScan))) -- policy_node's code path
    (test_ros_policy checks the node's commands are that) -- bit for bit."""
    sim = NavSim("map2", 2, config)
    sim.reset(seed=21)
    sc = config.randomization.scanner
    adapters = [
        ScanAdapter(config.laser, ScanAdapterConfig(sc.max_hold_scans, sc.below_min_is_obstacle))
        for _ in range(2)
    ]
    compared = held = 0
    for k in range(120):
        for i in range(2):
            adapted = adapters[i].adapt(*m.scan_fields(laserscan(sim, i)))
            obs = make_observation(
                adapted.ranges, sim.pose[i], sim.goal[i], config.laser.max_range, encoding=config.observation
            )
            assert np.array_equal(obs, sim.obs[i]), (k, i)
            compared += 1
            held += int(adapted.held.sum())
        r = sim.step(np.array([(0, 1, 0, 2)[(k + i) % 4] for i in range(2)]))
        for i in np.flatnonzero(r.terminated | r.truncated).tolist():
            adapters[i].reset_memory()  # a new episode: the robot was moved by hand
        sim.reset_done()
    assert compared == 240
    if sc.num_readings == 0 and config.randomization.drop_rate[1] > 0:
        assert held > 0  # one reading per beam: lost readings made held beams, compared too


def test_lds01_preset_is_the_datasheet_scanner() -> None:
    sim = NavSim("map1", 1, replace(SimConfig(), randomization=SENSOR_PRESETS["lds01"]))
    sim.reset(seed=0)
    n, amin, amax, inc = scanner_geometry(sim.config)
    assert n == 360 and inc == pytest.approx(math.radians(1.0))
    assert amax - amin == pytest.approx(math.radians(359.0))
    assert sim.randomized.range_max[0] == np.float32(3.5)
    assert sim.randomized.radius[0] == sim.config.robot.radius  # the body stays nominal
    assert sim.randomized.field("forward_noise")[0] == 0.0


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"laser_max_range": [5.0, 4.0]}, "laser_max_range"),
        ({"drop_rate": [0.0, 1.0]}, "drop_rate"),
        ({"robot_radius": [0.0, 0.1]}, "robot_radius"),
        ({"scanner": {"num_readings": 360}}, "scanner"),
        ({"scanner": {"no_return": "max"}}, "no_return"),
        ({"scanner": {"range_min": 4.0}}, "range_min"),
        ({"linear_ramp": [0.5, 0.2]}, "linear_ramp"),
        ({"angular_ramp": [-0.1, 0.2]}, "angular_ramp"),
        ({"ramp_ticks": 0}, "ramp_ticks"),
    ],
)
def test_bad_randomization_fields_are_named(fields: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        SimConfig.from_dict({"randomization": {"enabled": True, **fields}}, "sim.yaml")


def test_scanner_config_defaults_are_the_models_beams() -> None:
    assert scanner_geometry(SimConfig())[0] == SimConfig().laser.num_beams
    assert ScannerConfig().no_return == "inf"
