"""From decisions to a smooth velocity stream: what nav2's velocity_smoother does
(open loop), for users without Nav2.

The policy decides at the decision rate; the command goes out at a higher
control rate and ramps toward each decision's velocity within the robot
profile's acceleration and deceleration limits, so the base never gets a step
it cannot follow. The price is that a decision no longer covers exactly the
trained 0.06 m or 8 degrees: ``covered_per_decision`` says how much it does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from curinav_ros.core.config import RobotConfig
from curinav_ros.core.robots import Limits


def ramp_toward(
    current: np.ndarray | float,
    target: np.ndarray | float,
    accel: np.ndarray | float,
    decel: np.ndarray | float,
    limit: float,
    dt: float,
) -> np.ndarray:
    """One control period of one axis, elementwise: toward ``target`` (clamped to +-limit) by
    at most accel x dt when speeding up, decel x dt when slowing down or reversing."""
    current = np.asarray(current, dtype=np.float64)
    target = np.clip(np.asarray(target, dtype=np.float64), -limit, limit)
    speeding_up = (np.abs(target) > np.abs(current)) & (current * target >= 0.0)
    step = np.where(speeding_up, accel, decel) * dt
    return np.where(np.abs(target - current) <= step, target, current + np.copysign(step, target - current))


def _ramp(current: float, target: float, accel: float, decel: float, limit: float, dt: float) -> float:
    """``ramp_toward`` for one float (plain Python: a control period costs microseconds;
    test_motion.py checks that both agree)."""
    target = max(-limit, min(limit, target))
    speeding_up = abs(target) > abs(current) and current * target >= 0.0
    step = (accel if speeding_up else decel) * dt
    if abs(target - current) <= step:
        return target
    return current + math.copysign(step, target - current)


@dataclass
class VelocityRamp:
    """The command actually sent: (linear, angular), ramped toward the latest decision."""

    limits: Limits
    linear: float = 0.0
    angular: float = 0.0

    def step(self, target_linear: float, target_angular: float, dt: float) -> tuple[float, float]:
        lim = self.limits
        self.linear = _ramp(self.linear, target_linear, lim.max_linear_acceleration,
                            lim.max_linear_deceleration, lim.max_linear_velocity, dt)  # fmt: skip
        self.angular = _ramp(self.angular, target_angular, lim.max_angular_acceleration,
                             lim.max_angular_deceleration, lim.max_angular_velocity, dt)  # fmt: skip
        return self.linear, self.angular

    def reset(self) -> None:
        self.linear = self.angular = 0.0


def covered_per_decision(
    limits: Limits,
    decisions: Sequence[tuple[float, float]],
    decision_rate_hz: float,
    control_rate_hz: float,
) -> list[tuple[float, float]]:
    """(distance m, angle rad) the base covers during each decision of ``decisions``
    (target (linear, angular) velocities, one per 1 / decision_rate_hz s), starting at
    rest, when the ramped command of each control tick is held until the next one (a
    base that follows its command exactly)."""
    ramp = VelocityRamp(limits)
    dt, period = 1.0 / control_rate_hz, 1.0 / decision_rate_hz
    covered = [[0.0, 0.0] for _ in decisions]
    end = len(decisions) * period
    k = 0
    while k * dt < end - 1e-12:
        t0, t1 = k * dt, min((k + 1) * dt, end)
        j = min(int(t0 / period + 1e-9), len(decisions) - 1)  # the decision in force at the tick
        v, w = ramp.step(*decisions[j], dt)
        while t0 < t1 - 1e-12:  # the held command, split at decision boundaries
            i = min(int(t0 / period + 1e-9), len(decisions) - 1)
            t_split = min(t1, (i + 1) * period)
            covered[i][0] += v * (t_split - t0)
            covered[i][1] += w * (t_split - t0)
            t0 = t_split
        k += 1
    return [(d, a) for d, a in covered]


def ramp_fractions(limits: Limits, robot: RobotConfig, rate_hz: float) -> tuple[float, float]:
    """(linear, angular) time a base with ``limits`` takes to reach one decision's speed from
    rest at ``rate_hz`` decisions per second, as a fraction of the decision period: what
    ``RandomizationConfig.linear_ramp`` / ``angular_ramp`` stand for (speeding up; a slower
    deceleration is not modelled)."""
    period = 1.0 / rate_hz
    linear_s = robot.forward_step * rate_hz / limits.max_linear_acceleration  # time to the speed
    angular_s = robot.turn_step * rate_hz / limits.max_angular_acceleration
    return linear_s / period, angular_s / period
