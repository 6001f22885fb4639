"""The control loop (core/control.py) that policy_node and the continuous-time evaluator share."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import box

from curinav_ros.core.config import RobotConfig
from curinav_ros.core.continuous import ContinuousSim, DynamicsConfig
from curinav_ros.core.control import MotionController
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.motion import covered_per_decision
from curinav_ros.core.robots import load_profile
from curinav_ros.core.shield import SafetyShield
from curinav_ros.core.task import Episode

CONTROL_HZ = 20.0


def test_ramped_commands_to_an_ideal_base_cover_the_closed_form_distance_per_decision() -> None:
    """Decisions at the Burger's derived rate, ramped at 20 Hz by the controller, sent to a base
    that follows its command exactly: each decision covers what covered_per_decision says."""
    profile = load_profile("turtlebot3_burger")
    steps = RobotConfig()
    control_dt = 1.0 / CONTROL_HZ
    # a decision period of whole control periods (the derived 3.67 Hz rounded to 0.25 s)
    period = round(1.0 / profile.max_decision_rate(steps) / control_dt) * control_dt
    v, w = profile.limits.max_linear_velocity, 2.0
    decisions = [(v, 0.0), (v, 0.0), (0.0, w), (0.0, w), (v, 0.0), (0.0, -w)]
    expected = covered_per_decision(profile.limits, decisions, 1.0 / period, CONTROL_HZ)
    controller = MotionController(profile.limits, CONTROL_HZ)
    occ = box(6.0, 6.0)
    sim = ContinuousSim(OccupancyMap("room", occ, 0.01, (0.0, 0.0), "r"), 1, dynamics=DynamicsConfig())
    sim.set_episode(0, Episode(1.0, 3.0, 0.0, 5.9, 5.9))
    got = []
    for target in decisions:
        assert controller.decide(*target) is None  # the ramp sends it
        driven, heading = sim.driven[0], sim.pose[0, 2]
        for _ in range(round(period / control_dt)):
            command = controller.tick()
            sim.command(command.linear, command.angular)
            sim.advance(control_dt)
        got.append((sim.driven[0] - driven, np.angle(np.exp(1j * (sim.pose[0, 2] - heading)))))
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_the_shield_in_the_loop_counts_interventions_and_the_ramp_follows_what_is_sent() -> None:
    profile = load_profile("turtlebot3_burger")
    shield = SafetyShield(profile.footprint, profile.limits)
    controller = MotionController(profile.limits, CONTROL_HZ, shield)
    ranges = np.full(360, np.inf)
    ranges[175:186] = 0.069 + 0.055  # 5.5 cm ahead of the body: within the 6.2 cm to stop from 0.22 m/s
    controller.set_scan(ranges, -np.pi, 2 * np.pi / 360, 0.12, 3.5, profile.laser_mount)
    controller.decide(0.22, 0.0)
    assert controller.ramp is not None
    controller.ramp.linear = 0.22  # driving at full speed
    sent = [controller.tick() for _ in range(3)]
    assert sent[0].linear == 0.0 and sent[0].shield is not None and sent[0].shield.intervention == "stop"
    assert sent[0].wanted[0] == 0.22 and controller.interventions == 3
    # the ramp restarts from what was sent (0), so the next ticks only creep ("slow")
    assert all(0.0 < c.linear < 0.01 and c.shield.intervention == "slow" for c in sent[1:])
    controller.set_scan(np.full(360, 3.0), -np.pi, 2 * np.pi / 360, 0.12, 3.5, profile.laser_mount)
    assert controller.tick().linear > 0.0 and controller.interventions == 3


def test_a_burger_with_its_back_to_a_wall_it_cannot_see_turns_away_without_touching_it() -> None:
    """The Burger starts 2.4 cm in front of a wall, facing away: the wall is 9.3 cm from the
    LDS-01 (range_min 12 cm), so the driver reports it as 0.0, and turning in place would swing
    a rear corner into it after about 20 degrees. The shield takes the blind run next to its
    measured neighbours for an obstacle, creeps forward ("escape") and lets the turn go on
    once the wall is out of the sweep: no collision, and the robot did turn."""
    profile = load_profile("turtlebot3_burger")
    controller = MotionController(profile.limits, CONTROL_HZ, SafetyShield(profile.footprint, profile.limits))
    occ = box(2.0, 2.0)  # free x in [0.1, 2.1]: the wall's face at x = 0.1
    sim = ContinuousSim(OccupancyMap("room", occ, 0.01, (0.0, 0.0), "r"), 1, dynamics=DynamicsConfig(),
                        profile=profile, max_time_s=100.0)  # fmt: skip
    sim.set_episode(0, Episode(0.1 + 0.125, 1.1, 0.0, 2.0, 2.0))
    g, scanner = sim.geometry, profile.scanner
    assert (sim.readings(0) == 0.0).any()  # the wall behind is in the blind zone
    controller.decide(0.0, -0.5)  # turn right in place, as the policy asked in both collisions
    seen = 0
    for _ in range(round(4.0 * CONTROL_HZ)):
        if sim.scan_count != seen:
            seen = sim.scan_count
            controller.set_scan(sim.readings(0), g.angle_min, g.angle_increment, scanner.range_min,
                                scanner.range_max, profile.laser_mount)  # fmt: skip
        command = controller.tick()
        sim.command(command.linear, command.angular)
        sim.advance(1.0 / CONTROL_HZ)
        assert not sim.collided[0]
    assert sim.pose[0, 2] < -1.0  # turned more than 57 degrees (right)
    assert sim.pose[0, 0] - 0.225 < 0.1  # after a short creep, not a drive away


def test_the_controller_counts_the_distance_commanded_since_the_scan() -> None:
    """The shield judges each control period's command by a scan up to one scanner period
    old: the distance the ramp commanded since that scan comes off its clearance, and a new
    scan starts the count again."""
    profile = load_profile("turtlebot3_burger")
    controller = MotionController(profile.limits, CONTROL_HZ, SafetyShield(profile.footprint, profile.limits))
    ranges = np.full(360, np.inf)
    ranges[175:186] = 0.069 + 0.6  # a wall 0.6 m ahead of the body
    controller.set_scan(ranges, -np.pi, 2 * np.pi / 360, 0.12, 3.5, profile.laser_mount)
    controller.decide(0.22, 0.0)
    assert controller.ramp is not None
    controller.ramp.linear = 0.22
    sent = [controller.tick() for _ in range(4)]
    assert all(c.shield is not None and c.linear == 0.22 for c in sent)  # far enough: full speed
    driven_before = np.concatenate([[0.0], np.cumsum([c.linear for c in sent])[:-1]]) / CONTROL_HZ
    clearances = np.array([c.shield.clearance for c in sent])
    np.testing.assert_allclose(clearances, clearances[0] - driven_before, atol=1e-12)
    assert controller.since_scan_m == pytest.approx(4 * 0.22 / CONTROL_HZ)
    controller.set_scan(ranges, -np.pi, 2 * np.pi / 360, 0.12, 3.5, profile.laser_mount)
    assert controller.since_scan_m == 0.0
    assert controller.tick().shield.clearance == pytest.approx(clearances[0])
