"""``Navigator``: scans, poses and a goal in, the policy's action and its velocities out.

The one place the observation a policy reads is made from a real (or another
simulator's) laser scan: the scan is re-projected to the robot's centre when
the laser is mounted off it (``core/scan_mount.py``), resampled to the model's
beams by the scan adapter (``core/scan_adapter.py``), and encoded with the
model's own goal encoding and maximum range (``core/observation.py``), all
taken from the model file. ``policy_node`` drives with it; so can any loop::

    nav = Navigator.load()                  # the bundled generalist
    action = nav.step(ranges, angle_min, angle_increment, range_min, range_max, pose, goal)
    linear, angular = nav.action_to_twist(action, rate_hz)

Per-episode state (the policy's LSTM state, the scan adapter's held beams and, for a
model with the visit memory, the trail of poses it has seen: ``core/visits.py``)
is cleared by ``reset()`` and, unless ``reset_on_new_goal`` is False, by a
``step`` with a goal other than the previous step's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from curinav_ros.core.config import LaserConfig, SimConfig
from curinav_ros.core.observation import make_observation
from curinav_ros.core.robots import LaserMount, RobotProfile, load_profile
from curinav_ros.core.scan_adapter import AdaptedScan, ScanAdapter, ScanAdapterConfig
from curinav_ros.core.scan_mount import reproject_scan
from curinav_ros.core.visits import visit_memory
from curinav_ros.core.world import FORWARD, TURN_LEFT, TURN_RIGHT
from curinav_ros.runtime.models import PolicyBackend, load_policy

ACTION_NAMES = {FORWARD: "forward", TURN_LEFT: "left", TURN_RIGHT: "right"}
SAME_GOAL_M = 1e-6  # goals closer than this are the same goal


class Navigator:
    """A loaded policy with its observation path, velocities and arrival check.

    ``laser_mount``: the laser's pose in base_link (None or all zero: at the centre).
    ``below_min_is_obstacle``, ``range_max_is_no_return`` and ``max_hold_scans``: the scan
    adapter's conventions (``ScanAdapterConfig``: by default REP 117's, with a reading at
    range_max "no return"). ``goal_tolerance`` (m): ``reached``'s radius, by default
    the radius the policy was trained to reach (its task.goal_radius)."""

    def __init__(
        self,
        policy: PolicyBackend,
        *,
        laser_mount: LaserMount | None = None,
        below_min_is_obstacle: bool = ScanAdapterConfig.below_min_is_obstacle,
        max_hold_scans: int = ScanAdapterConfig.max_hold_scans,
        range_max_is_no_return: bool = ScanAdapterConfig.range_max_is_no_return,
        goal_tolerance: float | None = None,
        reset_on_new_goal: bool = True,
    ) -> None:
        self.policy = policy
        sim: SimConfig = policy.sim_config
        self.adapter = ScanAdapter(
            sim.laser,
            ScanAdapterConfig(
                max_hold_scans=max_hold_scans,
                below_min_is_obstacle=below_min_is_obstacle,
                range_max_is_no_return=range_max_is_no_return,
            ),
        )
        self.mount: LaserMount | None = None
        self.set_laser_mount(laser_mount)
        self.goal_tolerance = sim.task.goal_radius if goal_tolerance is None else float(goal_tolerance)
        self.reset_on_new_goal = reset_on_new_goal
        self.last_scan: AdaptedScan | None = None  # the latest step's adapted scan
        self.visits = visit_memory(sim.observation)
        self._goal: tuple[float, float] | None = None

    @classmethod
    def load(
        cls,
        model: str | Path | None = None,
        *,
        robot: str | RobotProfile | None = None,
        **options: object,
    ) -> Navigator:
        """The policy in ``model`` (``.pt`` or ``.onnx``; None: the bundled generalist).
        ``robot``: a robot profile (name or YAML, ``config/robots``) whose laser mount and
        scanner convention apply unless ``options`` give them."""
        if robot is not None:
            profile = load_profile(robot) if isinstance(robot, str) else robot
            options.setdefault("laser_mount", profile.laser_mount)
            options.setdefault("below_min_is_obstacle", profile.scanner.below_min_is_obstacle)
        return cls(load_policy(model), **options)  # type: ignore[arg-type]

    # -- what the model needs -----------------------------------------------------
    @property
    def sim_config(self) -> SimConfig:
        return self.policy.sim_config

    @property
    def laser(self) -> LaserConfig:
        """The model's beams: count, field of view and maximum range."""
        return self.policy.sim_config.laser

    @property
    def source(self) -> str:
        return self.policy.source

    @property
    def last_probs(self) -> np.ndarray:
        """The last step's action probabilities (forward, left, right)."""
        return self.policy.last_probs

    @property
    def last_value(self) -> float:
        return self.policy.last_value

    def set_laser_mount(self, mount: LaserMount | None) -> None:
        """The laser's pose in base_link from now on (None or all zero: at the centre), for a
        mount known only once the robot runs (policy_node's ``laser_mount:=tf``)."""
        zero = mount is None or (mount.x, mount.y, mount.yaw) == (0.0, 0.0, 0.0)
        self.mount = None if zero else mount

    # -- episodes ---------------------------------------------------------------
    def reset(self) -> None:
        """Start a new episode: the policy's recurrent state, the held beams and the visit
        memory's trail are cleared."""
        self.policy.reset()
        self.adapter.reset_memory()
        if self.visits is not None:
            self.visits.reset()
        self._goal = None

    # -- deciding ---------------------------------------------------------------
    def observation(
        self,
        scan_ranges: Sequence[float] | np.ndarray,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        pose: Sequence[float] | np.ndarray,
        goal: Sequence[float] | np.ndarray,
        angle_max: float | None = None,
    ) -> np.ndarray:
        """The observation vector the policy reads for this scan (a LaserScan's fields;
        ``angle_max`` defaults to the one the readings' count implies), ``pose`` (x, y, yaw)
        and ``goal`` (x, y), both in the same (odometry) frame. Raises ``ScanError`` for a
        scan that cannot be used. It advances the held-beam memory and the visit memory (the
        pose is a crumb of the trail when it is far enough from the last): call it once per
        scan."""
        ranges = np.asarray(scan_ranges, dtype=np.float64)
        if angle_max is None:
            angle_max = angle_min + angle_increment * (ranges.shape[0] - 1)
        fields = (ranges, float(angle_min), float(angle_max), float(angle_increment),
                  float(range_min), float(range_max))  # fmt: skip
        if self.mount is not None:  # seen from the robot's centre, as in training
            cfg = self.adapter.config
            fields = reproject_scan(
                *fields, self.mount, cfg.below_min_is_obstacle,
                range_max_is_no_return=cfg.range_max_is_no_return,
            )
        self.last_scan = self.adapter.adapt(*fields)
        pose_ = np.asarray(pose, dtype=np.float64)[:3]
        goal_ = np.asarray(goal, dtype=np.float64)[:2]
        visits = None if self.visits is None else self.visits.observe(pose_)[0]
        return make_observation(
            self.last_scan.ranges, pose_, goal_, self.laser.max_range, encoding=self.sim_config.observation,
            visits=visits,
        )  # fmt: skip

    def step(
        self,
        scan_ranges: Sequence[float] | np.ndarray,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        pose: Sequence[float] | np.ndarray,
        goal: Sequence[float] | np.ndarray,
        angle_max: float | None = None,
    ) -> int:
        """The policy's action (0 forward, 1 left, 2 right) for one scan (see ``observation``)."""
        g = (float(goal[0]), float(goal[1]))
        if self.reset_on_new_goal and (
            self._goal is None or math.hypot(g[0] - self._goal[0], g[1] - self._goal[1]) > SAME_GOAL_M
        ):
            if self._goal is not None:
                self.reset()
            self._goal = g
        obs = self.observation(
            scan_ranges, angle_min, angle_increment, range_min, range_max, pose, goal, angle_max
        )
        return self.policy.act(obs)

    def velocities(self, rate: float) -> dict[int, tuple[float, float]]:
        """(linear m/s, angular rad/s) of each action at ``rate`` decisions per second:
        one trained step (robot.forward_step, robot.turn_step) per decision period."""
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f"rate is {rate}, not a positive number of decisions per second")
        robot = self.sim_config.robot
        return {
            FORWARD: (robot.forward_step * rate, 0.0),
            TURN_LEFT: (0.0, robot.turn_step * rate),
            TURN_RIGHT: (0.0, -robot.turn_step * rate),
        }

    def action_to_twist(self, action: int, rate: float) -> tuple[float, float]:
        """(linear m/s, angular rad/s) of ``action`` at ``rate`` decisions per second."""
        table = self.velocities(rate)
        if action not in table:
            raise ValueError(f"action {action!r} is not one of {sorted(table)}")
        return table[int(action)]

    def distance(self, pose: Sequence[float] | np.ndarray, goal: Sequence[float] | np.ndarray) -> float:
        return math.hypot(float(goal[0]) - float(pose[0]), float(goal[1]) - float(pose[1]))

    def reached(
        self,
        pose: Sequence[float] | np.ndarray,
        goal: Sequence[float] | np.ndarray,
        tolerance: float | None = None,
    ) -> bool:
        """True when the robot's centre is within ``tolerance`` (default ``goal_tolerance``) of the goal."""
        return self.distance(pose, goal) <= (self.goal_tolerance if tolerance is None else tolerance)
