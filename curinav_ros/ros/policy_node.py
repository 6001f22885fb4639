"""policy_node: a trained policy driving a (real or simulated) laser robot to a goal.

Messages in (LaserScan of any shape, Odometry, a goal PoseStamped in the
odometry frame, or in any frame TF links to it when tf2_ros is importable), the
core's plain types in between (runtime.Navigator: ScanAdapter -> make_observation -> act),
one of the three discrete commands out as a Twist (or TwistStamped): forward =
forward_step x rate_hz m/s, turns = +-turn_step x rate_hz rad/s, so each
command moves the robot one paper step per period. A zero Twist goes out when
there is no goal, the goal is reached, the scan or odometry is older than
``scan_timeout``, or an input is malformed. Each command the policy chose is
followed by its action probabilities and value estimate on ``policy_state``
(std_msgs/Float32MultiArray: p_forward, p_left, p_right, value).

The callbacks (``_on_goal``, ``_on_odom``, ``_on_scan``, ``step``) need no
running graph: ``curinav replay`` calls them on the messages of a bag, with
``_now`` replaced by the bag's clock.

``trigger``: ``timer`` (default; a real robot) acts at ``rate_hz`` on the
latest scan; ``scan`` acts once per new scan as soon as the odometry with the
same (or a newer) stamp is in, which is what the lockstep simulator needs
(there, until the first goal arrives, scans are not answered at all: each
command would be a simulator step).
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float32MultiArray, String

from curinav_ros.core.config import ConfigError, RobotConfig, TaskConfig
from curinav_ros.core.control import Command, MotionController
from curinav_ros.core.frames import FrameError, goal_in_frame, lookup_stamp
from curinav_ros.core.motion import VelocityRamp
from curinav_ros.core.robots import (
    LaserMount,
    RobotProfile,
    check_laser_mount,
    load_profile,
    parse_laser_mount,
)
from curinav_ros.core.scan_adapter import ScanAdapterConfig, ScanError, ScanGeometry
from curinav_ros.core.shield import SafetyShield, ShieldResult
from curinav_ros.core.world import FORWARD, TURN_LEFT
from curinav_ros.ros import diagnostics, navigate_action, qos
from curinav_ros.ros import messages as m
from curinav_ros.ros.lifecycle_node import ManagedNode, lifecycle_requested
from curinav_ros.ros.params import (
    DECISION_RATE_HZ,
    ParamSpec,
    StartupError,
    declare_parameters,
    given_parameters,
    run_node,
)
from curinav_ros.ros.transforms import TransformSource, make_transform_source
from curinav_ros.runtime.models import is_onnx
from curinav_ros.runtime.navigator import Navigator

NAME = "policy_node"
TRIGGERS = ("timer", "scan")
WARN_EVERY = 5.0  # s between repeats of one throttled warning
QUIET_REASONS = ("no goal yet", "goal reached")  # zero commands that are not a fault
MIN_RATE_HZ = 0.1  # slower than this, a decision's step would take over 10 s

PARAMS = [
    ParamSpec(
        "model",
        "",
        "policy checkpoint (.pt), or an ONNX export (.onnx: curinav export; runs with onnxruntime, "
        "without torch); empty = the bundled generalist policy",
    ),
    ParamSpec("scan_topic", "scan", "LaserScan input (any beam count and field of view)"),
    ParamSpec("odom_topic", "odom", "Odometry input (pose in odom_frame)"),
    ParamSpec("goal_topic", "goal_pose", "goal input, PoseStamped in odom_frame or a frame TF links to it"),
    ParamSpec("cmd_topic", "cmd_vel", "velocity command output"),
    ParamSpec("stamped", False, "publish geometry_msgs/TwistStamped instead of Twist"),
    ParamSpec(
        "robot",
        "",
        "robot profile (config/robots: turtlebot3_burger, turtlebot3_waffle_pi, generic; or a YAML "
        "path): its velocity limits bound rate_hz; empty = none",
    ),
    ParamSpec(
        "rate_hz",
        0.0,
        f"commands per second; sets the velocities (one step per period); 0 = the robot profile's "
        f"highest rate within its limits, or {DECISION_RATE_HZ:g} without a profile",
        0.0,
        1000.0,
    ),
    ParamSpec(
        "control_rate_hz",
        20.0,
        "with a robot profile and the timer trigger: cmd_vel goes out at this rate, ramped toward each "
        "decision's velocity within the profile's acceleration limits; 0 = one command per decision",
        0.0,
        1000.0,
    ),
    ParamSpec(
        "safety",
        True,
        "with a robot profile: the safety shield slows forward commands near readings ahead and cuts "
        "those it could not stop in time, and turns that would sweep the body into a reading; false "
        "turns it off (a warning at start)",
    ),
    ParamSpec(
        "trigger",
        "timer",
        "timer: act at rate_hz; scan: act once per new scan (lockstep sim)",
        choices=TRIGGERS,
    ),
    ParamSpec("goal_tolerance", TaskConfig().goal_radius, "stop when this close (m) to the goal", 0.0, 100.0),
    ParamSpec(
        "scan_timeout", 0.5, "a scan or odometry older than this (s) gives a zero Twist", 0.001, 3600.0
    ),
    ParamSpec("odom_frame", "odom", "frame of odometry; goals in other frames are moved into it by TF"),
    ParamSpec("tf_timeout", 0.1, "longest wait (s) for the TF of a goal in another frame", 0.0, 10.0),
    ParamSpec(
        "tf_stale_timeout",
        1.0,
        "a goal in another frame is re-transformed at every decision; without a transform for longer "
        "than this (s), zero commands until TF is back",
        0.0,
        3600.0,
    ),
    ParamSpec(
        "base_frame", "base_link", "the robot's base frame: TwistStamped commands' frame id; laser_mount's"
    ),
    ParamSpec(
        "laser_mount",
        "",
        "the laser's pose in base_frame, its scans re-projected to the centre: '' = the robot profile's "
        "(the centre without one); 'x, y, yaw' (m, m, rad) = this one; 'tf' = TF's base_frame -> the "
        "scan's frame_id, looked up at the first scan (needs tf2_ros)",
    ),
    ParamSpec(
        "below_min_is_obstacle",
        ScanAdapterConfig().below_min_is_obstacle,
        "a reading below range_min is an obstacle at 0 m (REP 117); false: unknown (drivers reporting 0); "
        "not given: the robot profile's scanner.below_min_is_obstacle",
    ),
    ParamSpec(
        "range_max_is_no_return",
        ScanAdapterConfig().range_max_is_no_return,
        "a reading at range_max is 'no return' (nothing in range), as +inf (REP 117 names reporting no "
        "return as exactly range_max the common practice); false: a hit at range_max",
    ),
    ParamSpec(
        "max_hold_scans",
        ScanAdapterConfig().max_hold_scans,
        "scans an invalid (NaN) beam keeps its last valid value before neighbours fill it",
        0,
        1000,
    ),
    *navigate_action.PARAMS,  # the navigate_to_pose action's
    *diagnostics.PARAMS,
    ParamSpec(
        "lifecycle",
        False,
        "run as a managed (lifecycle) node: configure loads the model and parameters, activate starts "
        "commanding, deactivate sends one zero command and stops",
    ),
]
TOPICS = [
    ("sub", "scan", "sensor_msgs/LaserScan", qos.DESCRIPTIONS["SENSOR_READER"]),
    ("sub", "odom", "nav_msgs/Odometry", qos.DESCRIPTIONS["SENSOR_READER"]),
    ("sub", "goal_pose", "geometry_msgs/PoseStamped", "two readers: transient local + volatile (RViz)"),
    ("pub", "cmd_vel", "geometry_msgs/Twist[Stamped]", qos.DESCRIPTIONS["COMMAND"]),
    ("pub", "policy_state", "std_msgs/Float32MultiArray", qos.DESCRIPTIONS["POLICY_STATE"]),
    ("pub", "safety", "std_msgs/String (JSON)", qos.DESCRIPTIONS["POLICY_STATE"] + " (interventions)"),
    *navigate_action.TOPICS,
    *diagnostics.TOPICS,
]


def robot_profile(robot: str) -> RobotProfile | None:
    """The ``robot`` parameter's profile, None for none; a StartupError names what is wrong."""
    if not robot:
        return None
    try:
        return load_profile(robot)
    except ConfigError as exc:
        raise StartupError(f"robot: {exc}") from None


def decision_rate(profile: RobotProfile | None, rate_hz: float, steps: RobotConfig) -> float:
    """``rate_hz`` checked against the profile's limits, or with 0 the profile's
    highest rate within them (DECISION_RATE_HZ without a profile)."""
    if 0.0 < rate_hz < MIN_RATE_HZ:
        raise StartupError(f"parameter 'rate_hz' = {rate_hz:g} is below {MIN_RATE_HZ:g} (or 0: derived)")
    if profile is None:
        return rate_hz or DECISION_RATE_HZ
    if rate_hz == 0.0:
        return profile.max_decision_rate(steps)
    try:
        profile.check_rate(rate_hz, steps)
    except ConfigError as exc:
        raise StartupError(f"robot: {exc}") from None
    return rate_hz


def load_navigator(model: str, mount: LaserMount | None, **options: Any) -> Navigator:
    """The node's Navigator, warmed up: a torch model on one thread (the network is tiny,
    more threads only add hand-off latency and contend) and its first, slow forward pass
    kept out of the first command. An ONNX model runs without torch."""
    if not is_onnx(model or "x.pt"):
        import torch

        torch.set_num_threads(1)
    navigator = Navigator.load(model or None, laser_mount=mount, reset_on_new_goal=False, **options)
    navigator.policy.act(np.zeros(navigator.policy.obs_size, dtype=np.float32))
    navigator.reset()
    return navigator


class PolicyNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (e.g. context, parameter_overrides: the benchmark)."""
        super().__init__(NAME, **node_kwargs)
        self.setup()

    def setup(self) -> None:
        """Parameters, model, subscriptions, publishers, timers (a lifecycle node: at configure)."""
        p = declare_parameters(self, PARAMS)
        self.p = p
        self.profile = robot_profile(p["robot"])  # a bad profile fails before torch loads
        mount = self._given_mount()
        self.mount_frame: str | None = None  # laser_mount:=tf: the scan frame looked up, once known
        self.mount_error = "no scan yet"
        try:
            self.navigator = load_navigator(
                p["model"],
                mount,
                below_min_is_obstacle=self._below_min_is_obstacle(),
                max_hold_scans=p["max_hold_scans"],
                range_max_is_no_return=p["range_max_is_no_return"],
                goal_tolerance=p["goal_tolerance"],
            )
        except ValueError as exc:  # CheckpointError and the ONNX runtime's errors name the file
            raise StartupError(f"cannot load model: {exc}") from None
        nav = self.navigator
        self.policy, self.adapter, self.laser = nav.policy, nav.adapter, nav.laser
        rate = decision_rate(self.profile, p["rate_hz"], nav.sim_config.robot)
        self.rate_hz = rate
        self.velocities = nav.velocities(rate)
        self.goal: tuple[float, float] | None = None  # in odom_frame
        self.goal_source: tuple[tuple[float, float], str] | None = None  # as given, in another frame
        self.goal_tf_time = -math.inf  # node clock (s) of its last successful transform
        self.goal_reached = False
        self.scan: LaserScan | None = None
        self.scan_rx = -math.inf  # node-clock receipt times (s): robust to robot/PC clock offsets
        self.pose: np.ndarray | None = None
        self.odom_error = ""
        self.odom_stamp = -math.inf
        self.odom_rx = -math.inf
        self.last_acted_stamp = -math.inf
        self.geometry: ScanGeometry | None = None
        self.last_command: tuple[float, float] = (0.0, 0.0)
        self.last_reason = ""
        self.transforms: TransformSource | None
        self.transforms, self.no_tf_reason = make_transform_source(
            self, p["tf_timeout"], max_age=p["tf_stale_timeout"]
        )
        if self.mount_from_tf and self.transforms is None:
            raise StartupError(f"parameter 'laser_mount' = 'tf' needs TF, and {self.no_tf_reason}")

        # Goal readers first: the executor then serves a goal before a scan that arrived with it.
        self.create_subscription(PoseStamped, p["goal_topic"], self._on_goal, qos.LATCHED)
        self.create_subscription(PoseStamped, p["goal_topic"], self._on_goal, qos.GOAL_LIVE)
        self.create_subscription(Odometry, p["odom_topic"], self._on_odom, qos.SENSOR_READER)
        self.create_subscription(LaserScan, p["scan_topic"], self._on_scan, qos.SENSOR_READER)
        self.cmd_pub = self.create_publisher(
            TwistStamped if p["stamped"] else Twist, p["cmd_topic"], qos.COMMAND
        )
        self.state_pub = self.create_publisher(Float32MultiArray, "policy_state", qos.POLICY_STATE)
        # The shield needs the robot's body and its deceleration: a profile.
        shield: SafetyShield | None = None
        if self.profile is not None and p["safety"]:
            shield = SafetyShield(self.profile.footprint, self.profile.limits)
            self.safety_pub = self.create_publisher(String, "safety", qos.POLICY_STATE)
            self.safety_logged = -math.inf  # time.monotonic() of the last intervention log line
        elif self.profile is not None:
            self.get_logger().warning(
                "safety:=false: no shield between the policy and the base; it will drive into what "
                "it does not avoid"
            )
        # Smoothing: decisions set the target, a faster timer ramps the command toward it
        # (core/control.py, the control loop the continuous-time evaluator runs too).
        smoothed = self.profile is not None and p["trigger"] == "timer" and p["control_rate_hz"] > 0.0
        if smoothed and p["control_rate_hz"] < rate:
            raise StartupError(
                f"parameter 'control_rate_hz' = {p['control_rate_hz']:g} is below the decision rate "
                f"{rate:.4g} Hz"
            )
        self.controller = MotionController(
            self.profile.limits if smoothed else None, p["control_rate_hz"] if smoothed else 0.0, shield
        )
        if self.ramp is not None:
            self.create_timer(1.0 / p["control_rate_hz"], self._on_control)
        if p["trigger"] == "timer":
            self.create_timer(1.0 / rate, self.step)
        self.nav_action = navigate_action.NavigateAction(self, p)
        self.diagnostics = diagnostics.Diagnostics(self, p)
        self.get_logger().info(
            f"model {self.policy.source} ({self.laser.num_beams} beams over {self.laser.fov_deg:g} deg, "
            f"max range {self.laser.max_range:g} m); {p['trigger']} trigger at {rate:.4g} Hz"
            + (f" (robot {self.profile.name})" if self.profile is not None else "")
            + (f", commands ramped at {p['control_rate_hz']:g} Hz" if self.ramp is not None else "")
            + ": forward "
            f"{self.velocities[FORWARD][0]:.3g} m/s, turns {self.velocities[TURN_LEFT][1]:.3g} rad/s"
            + (
                f"; scans re-projected from the laser at ({self.mount.x:g}, {self.mount.y:g}) m, "
                f"{self.mount.yaw:g} rad in {p['base_frame']}"
                if self.mount is not None
                else f"; the laser's mount from TF ({p['base_frame']} -> the scan's frame)"
                if self.mount_from_tf
                else ""
            )
        )

    @property
    def mount(self) -> LaserMount | None:
        """The laser's pose in base_frame the scans are re-projected from (None: the centre)."""
        return self.navigator.mount

    @property
    def mount_from_tf(self) -> bool:
        return self.p["laser_mount"].strip().lower() == "tf"

    def _given_mount(self) -> LaserMount | None:
        """The laser_mount parameter's mount, else the profile's; None for TF (known at the
        first scan) and without either."""
        text = self.p["laser_mount"].strip()
        if self.mount_from_tf:
            return None  # looked up at the first scan (_mount_from_tf)
        if text:
            try:
                return parse_laser_mount(text, "parameter 'laser_mount'")
            except ConfigError as exc:
                raise StartupError(str(exc)) from None
        return self.profile.laser_mount if self.profile is not None else None

    def _mount_from_tf(self, frame: str) -> None:
        """laser_mount:=tf: the mount of the laser whose scans come in ``frame``, looked up
        once per frame (a mount does not move); until then decide() gives zero commands."""
        if frame == self.mount_frame:
            return
        base = self.p["base_frame"]
        try:
            assert self.transforms is not None
            pose = self.transforms.lookup(base, frame, None)
            mount = LaserMount(pose.x, pose.y, pose.yaw)
            check_laser_mount(mount, f"the transform {base} -> {frame}")
        except (FrameError, ConfigError) as exc:
            self.mount_frame, self.mount_error = None, str(exc)
            return
        self.navigator.set_laser_mount(mount)
        self.mount_frame = frame
        self.get_logger().info(
            f"laser mount from TF: {frame} at ({mount.x:.4g}, {mount.y:.4g}) m, {mount.yaw:.4g} rad in {base}"
        )

    # the control loop's state, as attributes of the node
    @property
    def shield(self) -> SafetyShield | None:
        return self.controller.shield

    @property
    def ramp(self) -> VelocityRamp | None:
        return self.controller.ramp

    @property
    def target(self) -> tuple[float, float]:
        return self.controller.target

    @target.setter
    def target(self, value: tuple[float, float]) -> None:
        self.controller.target = value

    @property
    def interventions(self) -> int:
        return self.controller.interventions

    @property
    def last_sent(self) -> tuple[float, float]:
        return self.controller.last_sent

    @property
    def shield_points(self) -> np.ndarray:
        return self.controller.points

    def _below_min_is_obstacle(self) -> bool:
        """The parameter when given, else the robot profile's scanner convention."""
        if self.profile is None or "below_min_is_obstacle" in given_parameters(self):
            return bool(self.p["below_min_is_obstacle"])
        return self.profile.scanner.below_min_is_obstacle

    # -- inputs -----------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_goal(self, msg: PoseStamped) -> None:
        frame = msg.header.frame_id
        odom = self.p["odom_frame"]
        try:
            given = m.goal_xy(msg)
        except m.MessageError as exc:
            self.get_logger().error(f"goal rejected: {exc}")
            return
        if frame == odom:
            xy = given
        elif self.transforms is None:
            self.get_logger().error(
                f"goal rejected: it is in frame '{frame}', but this node has no TF ({self.no_tf_reason}) "
                f"and needs goals in the odometry frame '{odom}'"
            )
            return
        else:
            try:
                stamp = lookup_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec)
                xy = goal_in_frame(given, frame, odom, self.transforms.lookup(odom, frame, stamp))
            except FrameError as exc:
                self.get_logger().error(f"goal rejected: it is in frame '{frame}': {exc}")
                return
        if self.set_goal(given, frame, xy):
            self.nav_action.on_topic_goal()  # a goal from the topic ends the action's

    def set_goal(
        self, given: tuple[float, float], frame: str, xy: tuple[float, float], source: str = ""
    ) -> bool:
        """Drive to ``xy`` (odom_frame), given as ``given`` in ``frame``; False when it is
        the goal already being driven to."""
        odom = self.p["odom_frame"]
        x, y = xy
        same_source = frame != odom and self.goal_source == (given, frame)
        if same_source or (
            self.goal is not None and abs(x - self.goal[0]) < 1e-6 and abs(y - self.goal[1]) < 1e-6
        ):
            return False  # the same goal again (both goal readers, or a republish)
        self.goal = (x, y)
        # a goal in map (say) stays where it is in map as localization corrects the odometry
        self.goal_source = None if frame == odom else (given, frame)
        self.goal_tf_time = self._now()
        self.goal_reached = False
        self.navigator.reset()  # the LSTM state, the held beams and the visit trail
        via = "" if frame == odom else f" (({given[0]:.2f}, {given[1]:.2f}) in {frame}, by TF)"
        self.get_logger().info(f"new goal ({x:.2f}, {y:.2f}) in {odom}{via}{source and ' from ' + source}")
        if self.p["trigger"] == "scan" and self._scan_pending():
            self.step()  # the scan that was waiting for a goal
        return True

    def drop_goal(self) -> None:
        """No goal any more: a zero command now (not at the next decision or control period)."""
        self.goal, self.goal_source, self.goal_reached = None, None, False
        self.halt()

    def halt(self) -> None:
        """A zero command now, with the ramp at rest and no target left to ramp toward."""
        self.target = (0.0, 0.0)
        if self.ramp is not None:
            self.ramp.reset()
        self._publish_command(self.controller.send(0.0, 0.0))

    def _track_goal(self, now: float) -> bool:
        """Move the goal given in another frame into odom_frame with the latest transform;
        False once none has come for longer than tf_stale_timeout (the last one is kept
        until then)."""
        assert self.goal_source is not None and self.transforms is not None
        given, frame = self.goal_source
        odom = self.p["odom_frame"]
        try:
            self.goal = goal_in_frame(given, frame, odom, self.transforms.lookup(odom, frame, None))
        except FrameError as exc:
            stale = now - self.goal_tf_time > self.p["tf_stale_timeout"]
            if stale:
                self.get_logger().warning(f"goal: {exc}", throttle_duration_sec=WARN_EVERY)
            return not stale
        self.goal_tf_time = now
        return True

    def _on_odom(self, msg: Odometry) -> None:
        self.odom_rx = self._now()
        self.odom_stamp = m.from_stamp(msg.header.stamp)
        try:
            self.pose = m.pose_from_odom(msg)
            self.odom_error = ""
        except m.MessageError as exc:
            self.pose = None
            self.odom_error = str(exc)
        if self.p["trigger"] == "scan" and self._scan_pending():
            self.step()

    def _on_scan(self, msg: LaserScan) -> None:
        self.scan = msg
        self.scan_rx = self._now()
        self.diagnostics.on_scan()
        self._check_geometry(msg)
        if self.mount_from_tf:
            self._mount_from_tf(msg.header.frame_id)
        if self.shield is not None:  # once per scan, for every command until the next
            ranges, amin, _, inc, rmin, rmax = m.scan_fields(msg)
            no_return = self.p["range_max_is_no_return"]
            self.controller.set_scan(ranges, amin, inc, rmin, rmax, self.mount, no_return)
        if self.p["trigger"] == "scan" and self._scan_pending():
            self.step()

    def _scan_pending(self) -> bool:
        """trigger=scan: a scan not acted on yet, its odometry in, and a goal.

        Without a goal the scan is not answered: in lockstep every command is a step, so a
        zero Twist would run the episode down while the (transient-local) goal is on its way.
        """
        if self.scan is None or self.goal is None:
            return False
        stamp = m.from_stamp(self.scan.header.stamp)
        return stamp > self.last_acted_stamp and self.odom_stamp >= stamp

    def _check_geometry(self, msg: LaserScan) -> None:
        geometry = ScanGeometry(len(msg.ranges), msg.angle_min, msg.angle_max, msg.angle_increment)
        if geometry == self.geometry:
            return
        self.geometry = geometry
        try:
            covered, field = self.adapter.coverage(geometry)
        except ScanError:
            return  # reported (throttled) when the scan is used
        n = self.laser.num_beams
        if covered < n:
            self.get_logger().warning(
                f"the scanner's field ({field:.0f} deg) covers only {covered} of the model's {n} beams "
                f"(+-{self.laser.fov_deg / 2:g} deg); the missing sector is treated as unknown "
                "(filled from the nearest measured beams)"
            )
        else:
            self.get_logger().info(
                f"scan: {geometry.num_readings} readings over {field:.0f} deg -> {n} beams by min-pooling"
            )

    # -- deciding ---------------------------------------------------------------
    def decide(self, now: float) -> tuple[float, float, str]:
        """(linear, angular, reason): the command for the current inputs; reason "" = policy."""
        timeout = self.p["scan_timeout"]
        if self.goal is None:
            return 0.0, 0.0, "no goal yet"
        if self.goal_source is not None and not self._track_goal(now):
            given, frame = self.goal_source
            return (
                0.0,
                0.0,
                (
                    f"no transform {frame} -> {self.p['odom_frame']} for the goal for more than "
                    f"{self.p['tf_stale_timeout']:g} s"
                ),
            )
        if self.scan is None or now - self.scan_rx > timeout:
            return 0.0, 0.0, f"no scan for more than {timeout:g} s"
        if self.mount_from_tf and self.mount_frame is None:
            return 0.0, 0.0, f"the laser's mount is not known yet: {self.mount_error}"
        if self.odom_error:
            return 0.0, 0.0, f"bad odometry: {self.odom_error}"
        if self.pose is None or now - self.odom_rx > timeout:
            return 0.0, 0.0, f"no odometry for more than {timeout:g} s"
        if self.navigator.reached(self.pose, self.goal):
            distance = self.navigator.distance(self.pose, self.goal)
            if not self.goal_reached:
                self.goal_reached = True
                self.get_logger().info(f"goal reached ({distance:.2f} m away); stopping")
            return 0.0, 0.0, "goal reached"
        if self.goal_reached:
            return 0.0, 0.0, "goal reached"
        ranges, amin, amax, inc, rmin, rmax = m.scan_fields(self.scan)
        try:
            action = self.navigator.step(ranges, amin, inc, rmin, rmax, self.pose, self.goal, angle_max=amax)
        except ScanError as exc:
            return 0.0, 0.0, f"bad scan: {exc}"
        linear, angular = self.velocities[action]
        return linear, angular, ""

    def step(self) -> None:
        """Decide and publish one command."""
        if self.scan is not None:
            self.last_acted_stamp = m.from_stamp(self.scan.header.stamp)
        started = time.perf_counter()
        linear, angular, reason = self.decide(self._now())
        self.diagnostics.on_decision(time.perf_counter() - started)
        self.nav_action.on_decision(reason)
        if reason and reason not in QUIET_REASONS:
            if reason != self.last_reason:
                self.get_logger().warning(f"zero command: {reason}")
            else:
                self.get_logger().warning(f"zero command: {reason}", throttle_duration_sec=WARN_EVERY)
        self.last_command, self.last_reason = (linear, angular), reason
        command = self.controller.decide(linear, angular)  # with a ramp: _on_control sends it
        if command is not None:
            self._publish_command(command)
        if not reason:
            self.state_pub.publish(m.make_policy_state(self.policy.last_probs, self.policy.last_value))

    def _on_control(self) -> None:
        """One control period: the command ramped toward the latest decision."""
        self._publish_command(self.controller.tick())

    def _publish_command(self, command: Command) -> None:
        if command.shield is not None and command.shield.intervention:
            self._on_intervention(command.shield, command.wanted)
        linear, angular = command.linear, command.angular
        stamp = self.get_clock().now().to_msg()
        self.cmd_pub.publish(m.make_twist(linear, angular, self.p["stamped"], stamp, self.p["base_frame"]))

    def _on_intervention(self, result: ShieldResult, wanted: tuple[float, float]) -> None:
        if result.intervention == "stop":
            self.nav_action.on_shield_stop()
        record = {"intervention": result.intervention, "count": self.interventions,
                  "clearance": round(result.clearance, 3) if math.isfinite(result.clearance) else None,
                  "wanted": [round(v, 4) for v in wanted], "sent": [round(result.linear, 4),
                  round(result.angular, 4)]}  # fmt: skip
        self.safety_pub.publish(String(data=json.dumps(record)))
        # throttled here, not by the logger: rclpy's throttle inspects the caller's frames on every
        # call (about 2 ms, on the control loop's path at every intervention)
        now = time.monotonic()
        if now - self.safety_logged >= WARN_EVERY:
            self.safety_logged = now
            self.get_logger().warning(
                f"safety: {result.intervention} ({self.interventions} interventions so far; "
                f"{result.clearance:.2f} m free ahead)"
            )


class LifecyclePolicyNode(PolicyNode, ManagedNode):
    """policy_node as a managed node (``lifecycle:=true``; the transitions: lifecycle_node.py):
    configure does what a plain policy_node does at start, and commands and the policy state
    go out only while active."""

    GATED = ("cmd_pub", "state_pub")

    def __init__(self, **node_kwargs: Any) -> None:
        ManagedNode.__init__(self, NAME, **node_kwargs)

    def deactivating(self) -> None:
        self.nav_action._end(
            navigate_action.Outcome("aborted", navigate_action.UNKNOWN, "the node was deactivated"),
            halt=False,
        )

    def release(self) -> None:
        listener = getattr(getattr(self, "transforms", None), "listener", None)
        if listener is not None:
            listener.unregister()
        server = getattr(getattr(self, "nav_action", None), "server", None)
        if server is not None:  # the action server, a waitable of its own (destroy removes it)
            server.destroy()
            self.nav_action.server = None


def make_node() -> Node:
    """A PolicyNode, or with lifecycle:=true a LifecyclePolicyNode (still unconfigured)."""
    return LifecyclePolicyNode() if lifecycle_requested(NAME) else PolicyNode()


def main(argv: list[str] | None = None) -> int:
    return run_node(
        NAME,
        "Drives a laser robot to a goal with a trained policy; see docs/ros_nodes.md and docs/deployment.md.",
        PARAMS,
        TOPICS,
        make_node,
        argv,
    )


if __name__ == "__main__":
    raise SystemExit(main())
