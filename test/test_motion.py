"""The velocity ramp (core/motion.py) against hand computations and the closed-form ramp."""

from __future__ import annotations

import math

import pytest

from curinav_ros.core.config import RobotConfig
from curinav_ros.core.motion import VelocityRamp, covered_per_decision, ramp_fractions
from curinav_ros.core.robots import Limits, load_profile

LIM = Limits(
    max_linear_velocity=0.2,
    max_angular_velocity=2.0,
    max_linear_acceleration=1.0,
    max_linear_deceleration=2.0,
    max_angular_acceleration=4.0,
    max_angular_deceleration=8.0,
)


def test_the_ramp_speeds_up_by_the_acceleration_and_slows_down_by_the_deceleration():
    ramp = VelocityRamp(LIM)
    assert ramp.step(0.2, 0.0, 0.05) == pytest.approx((0.05, 0.0))  # 1.0 m/s^2 x 0.05 s
    assert ramp.step(0.2, 0.0, 0.05) == pytest.approx((0.10, 0.0))
    assert ramp.step(0.0, 0.0, 0.025) == pytest.approx((0.05, 0.0))  # 2.0 m/s^2 x 0.025 s
    assert ramp.step(0.0, 1.0, 0.05) == pytest.approx((0.0, 0.2))  # decel to 0; 4 rad/s^2 x 0.05
    assert ramp.step(0.0, -1.0, 0.05) == pytest.approx((0.0, -0.2))  # reversing: the deceleration, 8 x 0.05
    assert ramp.step(5.0, -9.0, 1.0) == pytest.approx((0.2, -2.0))  # targets clamped to the limits


def test_a_decision_from_rest_covers_the_closed_form_ramp_distance():
    """From rest toward V with acceleration a for T s (V / a < T): V T - V^2 / (2 a)."""
    v, a, rate = 0.2, 1.0, 2.0  # T = 0.5 s, V / a = 0.2 s
    (first, second) = covered_per_decision(LIM, [(v, 0.0), (v, 0.0)], rate, control_rate_hz=10_000.0)
    assert first[0] == pytest.approx(v / rate - v * v / (2 * a), abs=1e-4)
    assert second[0] == pytest.approx(v / rate, abs=1e-9)  # at speed: exactly one step
    # a turn from rest, and the linear speed it has to lose first
    _, turn = covered_per_decision(LIM, [(v, 0.0), (0.0, 1.0)], rate, control_rate_hz=10_000.0)
    w, aw = 1.0, 4.0
    assert turn[1] == pytest.approx(w / rate - w * w / (2 * aw), abs=1e-4)
    assert turn[0] == pytest.approx(v * v / (2 * 2.0), abs=1e-4)  # braking distance at 2 m/s^2


def test_a_burger_at_its_derived_rate_covers_the_trained_step_once_at_speed():
    burger = load_profile("turtlebot3_burger")
    steps = RobotConfig()
    rate = burger.max_decision_rate(steps)
    forward = (steps.forward_step * rate, 0.0)
    turn = (0.0, steps.turn_step * rate)
    covered = covered_per_decision(burger.limits, [forward] * 3 + [turn] * 2, rate, control_rate_hz=20.0)
    assert covered[0][0] < steps.forward_step  # the first decision spends time accelerating
    assert covered[2][0] == pytest.approx(steps.forward_step, rel=1e-6)
    assert covered[4][1] == pytest.approx(steps.turn_step, rel=1e-6)
    assert all(d <= steps.forward_step + 1e-12 and abs(a) <= steps.turn_step + 1e-12 for d, a in covered)
    assert math.isclose(sum(a for _, a in covered), covered[3][1] + covered[4][1])


def test_the_elementwise_ramp_is_the_scalar_ramp() -> None:
    """motion.ramp_toward (the continuous-time base, arrays) and the smoother's scalar step agree."""
    import itertools

    import numpy as np

    from curinav_ros.core.motion import _ramp, ramp_toward

    values = [-0.3, -0.22, -0.1, -0.0125, 0.0, 0.01, 0.1, 0.22, 0.3]
    pairs = list(itertools.product(values, values))
    current = np.array([c for c, _ in pairs])
    target = np.array([t for _, t in pairs])
    settings = ((2.5, 2.5, 0.22, 0.05), (1.0, 3.0, 0.26, 0.01), (np.inf, np.inf, 0.2, 0.1))
    for accel, decel, limit, dt in settings:
        got = ramp_toward(current, target, accel, decel, limit, dt)
        want = [_ramp(c, t, accel, decel, limit, dt) for c, t in pairs]
        assert got.tolist() == want


def test_ramp_fractions_are_the_time_to_a_decisions_speed_over_the_period() -> None:
    """The Burger at its derived 3.67 Hz: 0.22 m/s at 2.5 m/s^2 takes 0.088 s of the 0.273 s
    period, 0.51 rad/s at 3.2 rad/s^2 0.160 s; and the ramp simulated for that fraction
    covers, from rest, what VelocityRamp covers in the first decision."""
    profile = load_profile("turtlebot3_burger")
    robot = RobotConfig()
    rate = profile.max_decision_rate(robot)
    linear, angular = ramp_fractions(profile.limits, robot, rate)
    assert linear == pytest.approx(0.088 * rate, rel=1e-2) and linear == pytest.approx(0.32, abs=0.01)
    assert angular == pytest.approx(0.16 * rate, rel=1e-2) and angular == pytest.approx(0.59, abs=0.01)
    decision = [(robot.forward_step * rate, 0.0)]
    ((distance, _),) = covered_per_decision(profile.limits, decision, rate, 1000 * rate)
    assert distance == pytest.approx(robot.forward_step * (1 - linear / 2), rel=1e-3)  # the ramp's lost half
