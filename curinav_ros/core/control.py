"""The control loop between decisions and the base, without ROS: each decision
sets a target velocity; every control period the command ramps toward it within
the profile's acceleration limits (``motion.VelocityRamp``) and goes through the
safety shield (``shield.SafetyShield``) on the latest scan; interventions are
counted. The scan is up to one scanner period old when a command is judged by
it, and the robot has moved since: the distance the ramp's commands covered
since the scan is taken off the shield's clearance ahead (a 5 Hz scanner at
0.26 m/s: up to 5 cm).

policy_node publishes what ``MotionController`` returns; the continuous-time
evaluator (``curinav evaluate --dynamics``) sends it to the simulated base: one
copy of the code for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curinav_ros.core.motion import VelocityRamp
from curinav_ros.core.robots import LaserMount, Limits
from curinav_ros.core.shield import SafetyShield, ShieldResult


@dataclass(frozen=True)
class Command:
    linear: float
    angular: float
    wanted: tuple[float, float]  # before the shield
    shield: ShieldResult | None  # None: no shield


class MotionController:
    def __init__(
        self,
        limits: Limits | None = None,
        control_rate_hz: float = 0.0,
        shield: SafetyShield | None = None,
    ) -> None:
        """``limits`` and ``control_rate_hz`` > 0: commands ramp at that rate (``tick``);
        otherwise each decision is sent as it is (``decide`` returns it). ``shield``: None
        for none."""
        self.ramp = VelocityRamp(limits) if limits is not None and control_rate_hz > 0.0 else None
        self.control_dt = 1.0 / control_rate_hz if self.ramp is not None else 0.0
        self.shield = shield
        self.target: tuple[float, float] = (0.0, 0.0)
        self.points = np.zeros((0, 2))  # the latest scan's readings in base_link outside the body
        self.since_scan_m = 0.0  # forward distance commanded since that scan (with a ramp)
        self.interventions = 0
        self.last_sent: tuple[float, float] = (0.0, 0.0)

    def reset(self) -> None:
        """At rest, no target, no scan (a new episode)."""
        if self.ramp is not None:
            self.ramp.reset()
        self.target = self.last_sent = (0.0, 0.0)
        self.points = np.zeros((0, 2))
        self.since_scan_m = 0.0

    def set_scan(
        self,
        ranges: np.ndarray,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        mount: LaserMount | None,
        range_max_is_no_return: bool = True,
    ) -> None:
        """The scan the shield judges the commands by until the next one (its measured readings and
        its blind zone, ``SafetyShield.scan_obstacles``)."""
        if self.shield is not None:  # once per scan, not per control period
            self.points = self.shield.scan_obstacles(ranges, angle_min, angle_increment, range_min, range_max,
                                                     mount, range_max_is_no_return)  # fmt: skip
            self.since_scan_m = 0.0

    def decide(self, linear: float, angular: float) -> Command | None:
        """A decision's velocity: the ramp's new target (None: ``tick`` sends it), or,
        without a ramp, the command to send now."""
        if self.ramp is not None:
            self.target = (linear, angular)
            return None
        return self.send(linear, angular)

    def tick(self) -> Command:
        """One control period: the command ramped toward the target, through the shield."""
        assert self.ramp is not None
        return self.send(*self.ramp.step(*self.target, self.control_dt))

    def send(self, linear: float, angular: float) -> Command:
        """The command made safe (when there is a shield); the ramp follows what is sent."""
        result = None
        wanted = (linear, angular)
        if self.shield is not None:
            current = self.ramp.linear if self.ramp is not None else self.last_sent[0]
            result = self.shield.filter(self.points, linear, angular, current, outside_body=True,
                                        travelled_m=self.since_scan_m)  # fmt: skip
            if self.ramp is not None:
                self.ramp.linear, self.ramp.angular = result.linear, result.angular
                self.since_scan_m += max(result.linear, 0.0) * self.control_dt
            if result.intervention:
                self.interventions += 1
            linear, angular = result.linear, result.angular
        self.last_sent = (linear, angular)
        return Command(linear, angular, wanted, result)
