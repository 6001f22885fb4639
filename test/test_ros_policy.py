"""policy_node over real DDS (localhost): any scan shape in, valid discrete commands out, bad input."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np
import pytest
import torch
from conftest import ros_domain
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import LaserScan

from curinav_ros.core import world
from curinav_ros.core.config import SimConfig
from curinav_ros.core.frames import FrameError, Pose2D, planar_transform
from curinav_ros.core.observation import make_observation
from curinav_ros.core.robots import LaserMount
from curinav_ros.core.scan_adapter import ScanAdapter
from curinav_ros.core.visits import visit_memory
from curinav_ros.model.checkpoint import save_random_policy
from curinav_ros.resources import default_model_path
from curinav_ros.ros import messages as m
from curinav_ros.ros import qos
from curinav_ros.ros.harness import Listener, NodeProcess, ParamValue
from curinav_ros.runtime.torch_policy import Policy

DOMAIN_ID = ros_domain()  # the run's own (conftest)
RATE = 20.0
TIMEOUT = 0.3
ROBOT = SimConfig().robot
FORWARD = (ROBOT.forward_step * RATE, 0.0)
LEFT = (0.0, ROBOT.turn_step * RATE)
RIGHT = (0.0, -ROBOT.turn_step * RATE)
GOAL = (2.0, 1.0)


def scan_msg(
    n: int, fov_deg: float, stamp: float, ranges: np.ndarray | None = None, **fields: float
) -> LaserScan:
    fov = math.radians(fov_deg)
    inc = fov / n if fov_deg >= 360 else fov / (n - 1)
    msg = LaserScan()
    msg.header.stamp = m.to_stamp(stamp)
    msg.header.frame_id = "laser"
    msg.angle_min = -fov / 2
    msg.angle_max = -fov / 2 + inc * (n - 1)
    msg.angle_increment = inc
    msg.range_min, msg.range_max = 0.12, 12.0
    if ranges is None:
        rng = np.random.default_rng(int(stamp * 1000))
        ranges = rng.uniform(0.5, 4.0, n).astype(np.float32)
        ranges[rng.integers(0, n, n // 10)] = np.inf  # nothing in range
        ranges[rng.integers(0, n, n // 10)] = np.nan  # invalid
    msg.ranges = [float(r) for r in ranges]
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def command(msg: Twist | TwistStamped) -> tuple[float, float]:
    t = msg.twist if isinstance(msg, TwistStamped) else msg
    assert (t.linear.y, t.linear.z, t.angular.x, t.angular.y) == (0.0, 0.0, 0.0, 0.0)
    return t.linear.x, t.angular.z


def is_valid(cmd: tuple[float, float]) -> bool:
    return any(np.allclose(cmd, c, atol=1e-9) for c in (FORWARD, LEFT, RIGHT, (0.0, 0.0)))


class Robot:
    """A fake laser robot in the test process: publishes scans and odometry on a timer (or by hand)."""

    def __init__(self, lis: Listener, timer: bool = True) -> None:
        self.lis = lis
        self.scan_pub = lis.node.create_publisher(LaserScan, "scan", qos.SCAN)
        self.odom_pub = lis.node.create_publisher(Odometry, "odom", qos.ODOM)
        self.goal_pub = lis.node.create_publisher(PoseStamped, "goal_pose", qos.LATCHED)
        self.cmds = lis.record(Twist, "cmd_vel", qos.COMMAND)
        self.make_scan = lambda t: scan_msg(360, 360.0, t)
        self.pose = np.array([0.0, 0.0, 0.0])
        self.odom_ok = True
        self.odometry = True
        self.scanning = True
        self.t = 1.0
        if timer:
            lis.node.create_timer(1.0 / RATE, self.tick)

    def tick(self) -> None:
        self.t += 1.0 / RATE
        stamp = m.to_stamp(self.t)
        odom = m.make_odom(self.pose, 0.0, 0.0, stamp, "odom", "base_link")
        if not self.odom_ok:
            odom.pose.pose.position.x = float("nan")
        if self.odometry:
            self.odom_pub.publish(odom)
        if self.scanning:
            self.scan_pub.publish(self.make_scan(self.t))

    def last(self) -> tuple[float, float] | None:
        return command(self.cmds[-1]) if self.cmds else None

    def next_commands(self, count: int, timeout: float = 30.0) -> list[tuple[float, float]]:
        """The next ``count`` commands (by number, not by a time window: the machine may be loaded)."""
        n = len(self.cmds)
        assert self.lis.spin_until(lambda: len(self.cmds) >= n + count, timeout), f"{len(self.cmds) - n} cmds"
        return [command(c) for c in self.cmds[n : n + count]]

    def give_goal(self, proc: NodeProcess, goal: tuple[float, float] = GOAL) -> None:
        """Publish a goal and wait until the node drives (a non-zero command)."""
        self.goal_pub.publish(m.make_goal(*goal, m.to_stamp(self.t), "odom"))
        assert proc.wait_log(f"new goal ({goal[0]:.2f}, {goal[1]:.2f})", 20.0), proc.log()
        assert self.lis.spin_until(lambda: self.last() not in (None, (0.0, 0.0)), 20.0), proc.log()


Started = tuple[Listener, Robot, NodeProcess]
_NAMESPACES = itertools.count()


def next_namespace() -> str:
    """A namespace no other test of this run uses (``/pol<k>``)."""
    return f"/pol{next(_NAMESPACES)}"


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("model") / "random.pt"
    save_random_policy(path, seed=1)
    return path


@pytest.fixture
def start(tmp_path: Path, model: Path) -> Iterator[Callable[..., Started]]:
    """Factory: a fresh policy_node (and fake robot) per test, so no test depends on another's state."""
    made: list[Started] = []

    def factory(timer: bool = True, **params: ParamValue) -> Started:
        ns = next_namespace()  # its topics are its own: nothing left of another test can match them
        lis = Listener(f"fake_robot_{len(made)}", DOMAIN_ID, namespace=ns)
        robot = Robot(lis, timer)
        params = {"model": str(model), "rate_hz": RATE, "scan_timeout": TIMEOUT, **params}
        proc = NodeProcess(
            "policy_node", params, DOMAIN_ID, tmp_path / f"policy{len(made)}.log", ["-r", f"__ns:={ns}"]
        )
        made.append((lis, robot, proc))
        assert proc.wait_log(" trigger at ", 60.0), proc.log()
        return lis, robot, proc

    yield factory
    codes = []
    for lis, _, proc in made:
        codes.append((proc.stop(), proc.log()))
        lis.close()
    for code, log in codes:
        assert code == 0, log


def test_no_goal_gives_zero_commands(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    cmds = robot.next_commands(10)
    assert all(c == (0.0, 0.0) for c in cmds), cmds
    # no nav2_msgs on this path: the node runs on the goal topic and says once why the action is off
    log = proc.log()
    assert log.count("navigate_to_pose action off: nav2_msgs is not importable") == 1, log
    assert "goals come on the goal topic only" in log


def policy_commands(
    model: Path, scan: LaserScan, pose: np.ndarray, goal: tuple[float, float], n: int
) -> list[tuple[float, float]]:
    """The first ``n`` commands the policy gives for one scan and pose held still, computed
    here (ScanAdapter -> make_observation -> Policy.act, LSTM state carried from a new goal)."""
    ref = Policy.load(model)
    ref.reset()
    robot_cfg = ref.sim_config.robot
    velocity = {0: (robot_cfg.forward_step * RATE, 0.0), 1: (0.0, robot_cfg.turn_step * RATE),
                2: (0.0, -robot_cfg.turn_step * RATE)}
    adapter = ScanAdapter(ref.sim_config.laser)
    # A model with the visit memory: its trail from the goal on; the pose held still gives the same
    # values every period.
    trail = visit_memory(ref.sim_config.observation)
    visits = None if trail is None else trail.observe(pose)[0]
    obs = make_observation(adapter.adapt(*m.scan_fields(as_received(scan))).ranges, pose, np.asarray(goal),
                           ref.sim_config.laser.max_range, encoding=ref.sim_config.observation, visits=visits)
    return [velocity[ref.act(obs)] for _ in range(n)]


def driven_like_the_policy(robot: Robot, proc: NodeProcess, model: Path, scan: LaserScan) -> None:
    """Timer trigger, the scan and the pose held still: from the goal on, the commands are
    exactly the policy's sequence for that observation (not merely some valid non-zero ones).
    With the bundled policy that sequence turns and drives (the random one only drives), so a
    node that sends one fixed action fails it."""
    fixed = np.array(scan.ranges, dtype=np.float32)
    fields = {k: getattr(scan, k) for k in ("angle_min", "angle_max", "angle_increment")}
    n_beams = len(fixed)
    # the same readings every period, stamped now
    robot.make_scan = lambda t: scan_msg(n_beams, 360.0, t, ranges=fixed, **fields)
    n = len(robot.cmds)
    robot.give_goal(proc)
    cmds = [command(c) for c in robot.cmds[n:]]
    first = next(i for i, c in enumerate(cmds) if c != (0.0, 0.0))  # zeros until the goal came
    cmds = cmds[first:] + robot.next_commands(12)
    expected = policy_commands(model, scan, robot.pose, GOAL, len(cmds))
    assert len(set(expected)) >= 2, expected  # the sequence tells the actions apart
    np.testing.assert_allclose(cmds, expected, rtol=0, atol=1e-9)


def test_timer_trigger_drives_on_360_beam_scans_with_inf_and_nan(start: Callable[..., Started]) -> None:
    lis, robot, proc = start(scan_timeout=60.0, model="")  # on a loaded machine no scan goes stale
    driven_like_the_policy(robot, proc, default_model_path(), scan_msg(360, 360.0, 1.0))  # 10 % inf, NaN
    assert "scan: 360 readings over 360 deg -> 72 beams" in proc.log()


def as_received(msg: LaserScan) -> LaserScan:
    """The scan as the node gets it over DDS (float32 angles and ranges)."""
    return deserialize_message(serialize_message(msg), LaserScan)


@pytest.mark.parametrize(("beams", "fov_deg"), [(360, 360.0), (720, 270.0)], ids=["360x360", "720x270"])
def test_command_is_the_policy_action_on_the_adapted_scan(
    start: Callable[..., Started], beams: int, fov_deg: float
) -> None:
    """trigger=scan, one scan at a time: each command equals Policy.act(make_observation(adapt(scan)))
    computed here with the same checkpoint, LSTM state carried over the same sequence of scans."""
    lis, robot, proc = start(timer=False, model="", trigger="scan", scan_timeout=60.0)  # bundled policy
    ref = Policy.load(None)
    ref.reset()
    laser = ref.sim_config.laser
    adapter = ScanAdapter(laser)
    trail = visit_memory(ref.sim_config.observation)  # the trail of the poses the node is sent
    robot_cfg = ref.sim_config.robot
    velocity = {
        0: (robot_cfg.forward_step * RATE, 0.0),
        1: (0.0, robot_cfg.turn_step * RATE),
        2: (0.0, -robot_cfg.turn_step * RATE),
    }
    goal = (3.0, 2.0)
    robot.goal_pub.publish(m.make_goal(*goal, m.to_stamp(0.5), "odom"))
    assert proc.wait_log("new goal (3.00, 2.00)", 20.0), proc.log()
    got, expected = [], []
    for k in range(12):
        t = 1.0 + k / RATE
        pose = np.array([0.5 + 0.05 * k, 0.4, 0.3 * k - 1.0])
        odom = m.make_odom(pose, 0.0, 0.0, m.to_stamp(t), "odom", "base_link")
        scan = scan_msg(beams, fov_deg, t)
        n = len(robot.cmds)
        for _ in range(10):  # best-effort readers: resend the same stamp until it is answered
            robot.odom_pub.publish(odom)
            robot.scan_pub.publish(scan)
            if lis.spin_until(lambda n=n: len(robot.cmds) > n, 3.0):
                break
        assert len(robot.cmds) == n + 1, proc.log()
        got.append(command(robot.cmds[n]))
        adapted = adapter.adapt(*m.scan_fields(as_received(scan)))
        visits = None if trail is None else trail.observe(m.pose_from_odom(odom))[0]
        obs = make_observation(
            adapted.ranges, m.pose_from_odom(odom), np.asarray(goal), laser.max_range,
            encoding=ref.sim_config.observation, visits=visits,
        )
        expected.append(velocity[ref.act(obs)])
    lis.spin_for(0.3)
    assert len(robot.cmds) == 12  # exactly one command per scan
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert len(set(expected)) >= 2  # the sequence tells the actions apart
    assert f"scan: {beams} readings over {fov_deg:.0f} deg" in proc.log()


def test_narrow_scanner_warns_and_still_drives(start: Callable[..., Started]) -> None:
    lis, robot, proc = start(scan_timeout=60.0, model="")
    # readings (seeded by the stamp) on which the bundled policy's sequence has more than one action
    driven_like_the_policy(robot, proc, default_model_path(), scan_msg(241, 120.0, 1.5))
    assert proc.wait_log("covers only", 10.0), proc.log()
    assert "the missing sector is treated as unknown" in proc.log()


# Scheduling slack for the bounds below: the machine may be loaded, so generous.
SLACK_S = 2.0


def stops_then_zero(cmds: list[tuple[float, float]]) -> int:
    """Commands after an input went stale: some non-zero, then only zeros. Returns the non-zero count."""
    first_zero = cmds.index((0.0, 0.0))
    assert all(c == (0.0, 0.0) for c in cmds[first_zero:]), cmds  # once stopped, it stays stopped
    assert all(is_valid(c) and c != (0.0, 0.0) for c in cmds[:first_zero]), cmds
    return first_zero


def test_stale_scan_gives_zero_and_commands_keep_coming(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.scanning = False
    n = len(robot.cmds)
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), TIMEOUT + 10.0), proc.log()
    robot.next_commands(5)  # the node keeps publishing (zero) commands at its rate
    after = [command(c) for c in robot.cmds[n:]]
    # at most scan_timeout (plus generous slack) worth of commands went out on the old scan
    assert stops_then_zero(after) <= (TIMEOUT + SLACK_S) * RATE, after
    assert proc.wait_log("zero command: no scan for more than 0.3 s", 5.0), proc.log()
    robot.scanning = True
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()


def test_stale_odometry_gives_zero_and_commands_keep_coming(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.odometry = False  # scans keep coming
    n = len(robot.cmds)
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), TIMEOUT + 10.0), proc.log()
    robot.next_commands(5)
    after = [command(c) for c in robot.cmds[n:]]
    assert stops_then_zero(after) <= (TIMEOUT + SLACK_S) * RATE, after
    assert proc.wait_log("zero command: no odometry for more than 0.3 s", 5.0), proc.log()
    robot.odometry = True
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()


@pytest.mark.parametrize(
    ("make", "log"),
    [
        (lambda t: scan_msg(360, 360.0, t, ranges=np.zeros(0)), "bad scan: ranges is empty"),
        (lambda t: scan_msg(360, 360.0, t, angle_increment=0.0), "bad scan: angle_increment is 0"),
        (lambda t: scan_msg(360, 360.0, t, ranges=np.ones(100)), "bad scan: ranges has 100 values"),
    ],
    ids=["empty", "zero-increment", "length-mismatch"],
)
def test_malformed_scan_gives_zero_and_a_warning(start: Callable[..., Started], make, log: str) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.make_scan = make
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 10.0), proc.log()
    assert all(c == (0.0, 0.0) for c in robot.next_commands(5))
    assert proc.wait_log(log, 5.0), proc.log()
    assert proc.alive()
    robot.make_scan = lambda t: scan_msg(360, 360.0, t)
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()


def test_nan_odometry_gives_zero_and_a_warning(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.odom_ok = False
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 10.0), proc.log()
    assert all(c == (0.0, 0.0) for c in robot.next_commands(5))
    assert proc.wait_log("zero command: bad odometry: odometry pose has non-finite values", 5.0)
    robot.odom_ok = True
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()


def test_goal_in_another_frame_is_rejected(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.goal_pub.publish(m.make_goal(5.0, 5.0, m.to_stamp(robot.t), "map"))
    assert proc.wait_log("goal rejected: it is in frame 'map'", 10.0), proc.log()
    assert "new goal (5.00, 5.00)" not in proc.log()
    cmds = robot.next_commands(5)
    assert all(c != (0.0, 0.0) for c in cmds), cmds  # still driving to the previous goal


def test_volatile_goal_reader_takes_an_rviz_goal(start: Callable[..., Started]) -> None:
    """RViz's 2D Goal Pose publishes volatile, which only the node's volatile reader matches."""
    lis, robot, proc = start()
    rviz = lis.node.create_publisher(PoseStamped, "goal_pose", qos.GOAL_LIVE)
    assert lis.spin_until(lambda: rviz.get_subscription_count() > 0, 20.0), proc.log()
    assert all(c == (0.0, 0.0) for c in robot.next_commands(3))  # no goal yet
    rviz.publish(m.make_goal(1.5, -0.5, m.to_stamp(robot.t), "odom"))
    assert proc.wait_log("new goal (1.50, -0.50) in odom", 10.0), proc.log()
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()
    # a transient-local reader does not match a volatile writer: counted once the graph has
    # settled (both of the node's goal readers discovered here), and it stays one
    topic = rviz.topic_name
    readers = lambda: lis.node.get_subscriptions_info_by_topic(topic)  # noqa: E731
    assert lis.spin_until(lambda: len(readers()) == 2, 20.0), [r.qos_profile for r in readers()]
    assert not lis.spin_until(lambda: rviz.get_subscription_count() != 1, 2.0), rviz.get_subscription_count()


def test_reaching_the_goal_stops_and_says_so(start: Callable[..., Started]) -> None:
    lis, robot, proc = start()
    robot.give_goal(proc)
    robot.pose = np.array([GOAL[0] - 0.05, GOAL[1], 0.0])
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 10.0), proc.log()
    assert all(c == (0.0, 0.0) for c in robot.next_commands(5))
    assert proc.wait_log("goal reached", 5.0)


def test_goal_tolerance_parameter_at_its_boundary(start: Callable[..., Started]) -> None:
    """`goal_tolerance:=0.5`: 0.501 m away drives, exactly 0.5 m away stops (distance <= tolerance)."""
    lis, robot, proc = start(goal_tolerance=0.5)
    robot.pose = np.array([GOAL[0] - 0.501, GOAL[1], 0.0])
    robot.give_goal(proc)
    assert all(c != (0.0, 0.0) for c in robot.next_commands(5))
    assert "goal reached" not in proc.log()
    robot.pose = np.array([GOAL[0] - 0.5, GOAL[1], 0.0])  # 2.0 - 1.5: exactly 0.5 in floating point
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 10.0), proc.log()
    assert all(c == (0.0, 0.0) for c in robot.next_commands(5))
    assert proc.wait_log("goal reached (0.50 m away)", 5.0), proc.log()


# -- start-up errors and the stamped variant ----------------------------------------------------


def run_to_exit(tmp_path: Path, params: dict) -> tuple[int, list[str]]:
    proc = NodeProcess("policy_node", params, DOMAIN_ID, tmp_path / "policy.log")
    code = proc.proc.wait(timeout=90)
    proc.stop()
    return code, [line for line in proc.log().splitlines() if line.strip()]


def test_missing_model_exits_non_zero_with_one_line(tmp_path: Path) -> None:
    code, lines = run_to_exit(tmp_path, {"model": str(tmp_path / "nope.pt")})
    assert code == 1 and len(lines) == 1, lines
    assert "cannot load model" in lines[0] and "nope.pt: no such checkpoint file" in lines[0]


def startup_error(**params: ParamValue) -> str:
    """The StartupError of a PolicyNode built in this process (the line run_node logs before
    exiting 1, as test_missing_model_exits_non_zero_with_one_line checks for real)."""
    from curinav_ros.ros.params import StartupError

    with pytest.raises(StartupError) as exc, in_process_node(**params):
        pass
    text = str(exc.value)
    assert "\n" not in text, text  # one line
    return text


def test_unreadable_model_is_a_startup_error(tmp_path: Path) -> None:
    bad = tmp_path / "garbage.pt"
    bad.write_bytes(b"this is not a checkpoint" * 10)
    assert "garbage.pt: not a readable checkpoint" in startup_error(model=str(bad))


def test_other_architecture_and_beam_count_are_startup_errors(tmp_path: Path, model: Path) -> None:
    data = torch.load(model, weights_only=True)
    key = next(iter(data["actor_critic"]))
    data["actor_critic"][key] = torch.zeros(3, 3)
    torch.save(data, tmp_path / "arch.pt")
    assert "architecture mismatch" in startup_error(model=str(tmp_path / "arch.pt"))
    data = torch.load(model, weights_only=True)
    data["obs_size"] = 39  # a 36-beam observation with 72-beam weights
    torch.save(data, tmp_path / "beams.pt")
    assert "observation size mismatch" in startup_error(model=str(tmp_path / "beams.pt"))


def test_bad_parameter_is_a_startup_error(model: Path) -> None:
    text = startup_error(model=str(model), trigger="sometimes")
    assert "'trigger' = 'sometimes' is not one of timer, scan" in text, text


def test_missing_model_in_process_says_the_same(tmp_path: Path) -> None:
    text = startup_error(model=str(tmp_path / "nope.pt"))
    assert "cannot load model" in text and "nope.pt: no such checkpoint file" in text


def test_stamped_commands(tmp_path: Path, model: Path) -> None:
    lis = Listener("stamped_robot", DOMAIN_ID)
    try:
        cmds = lis.record(TwistStamped, "/stamped/cmd_vel", qos.COMMAND)
        params = {"model": str(model), "rate_hz": RATE, "stamped": True, "base_frame": "base_footprint"}
        proc = NodeProcess(
            "policy_node", params, DOMAIN_ID, tmp_path / "stamped.log", ["-r", "__ns:=/stamped"]
        )
        assert lis.spin_until(lambda: len(cmds) >= 3, 60.0), proc.log()
        assert all(c.header.frame_id == "base_footprint" and command(c) == (0.0, 0.0) for c in cmds)
        assert proc.stop() == 0
    finally:
        lis.close()


@contextmanager
def in_process_node(**params: ParamValue) -> Iterator[Any]:
    """A PolicyNode in this process (no spinning): its callbacks are called directly."""
    import rclpy
    from rclpy.parameter import Parameter

    from curinav_ros.ros.policy_node import PolicyNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain(1))  # never spun: a domain of its own
    node = None
    try:
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        node = PolicyNode(context=context, parameter_overrides=overrides)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def lstm_state(node: Any) -> list[torch.Tensor]:
    return [s.clone() for s in node.policy._state]


def test_lstm_state_resets_on_each_new_goal_only(model: Path) -> None:
    """The goal callback zeroes the LSTM state and forgets the held beams for a new goal, not for
    a repeat or a rejected one."""
    with in_process_node(model=str(model)) as node:
        laser = node.laser
        node.adapter.adapt(np.full(laser.num_beams, 2.0), laser.angle_min,
                           laser.angle_min + laser.angle_increment * (laser.num_beams - 1),
                           laser.angle_increment, 0.1, 7.0)  # fmt: skip
        assert not np.isnan(node.adapter.memory.last).any()
        rng = np.random.default_rng(0)
        for _ in range(3):
            node.policy.act(rng.uniform(0, 1, node.policy.obs_size).astype(np.float32))
        used = lstm_state(node)
        assert all(s.abs().sum() > 0 for s in used)
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(1.0), "odom"))
        assert all(torch.count_nonzero(s) == 0 for s in node.policy._state)  # a new goal: zero state
        assert np.isnan(node.adapter.memory.last).all()  # and no held beams
        node.policy.act(rng.uniform(0, 1, node.policy.obs_size).astype(np.float32))
        used = lstm_state(node)
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(2.0), "odom"))  # the same goal again
        assert all(torch.equal(a, b) for a, b in zip(used, node.policy._state, strict=True))
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(4.0), "map"))  # rejected: state kept
        assert all(torch.equal(a, b) for a, b in zip(used, node.policy._state, strict=True))
        node._on_goal(m.make_goal(3.0, 2.0, m.to_stamp(3.0), "odom"))
        assert all(torch.count_nonzero(s) == 0 for s in node.policy._state)
        assert node.goal == (3.0, 2.0)


class FakeTransforms:
    """Stands in for tf2_ros behind ros.transforms.TransformSource: T(target <- source) per
    frame pair, and the lookups asked for."""

    def __init__(self, table: dict[tuple[str, str], Pose2D]) -> None:
        self.table = table
        self.asked: list[tuple[str, str, tuple[int, int] | None]] = []

    def lookup(self, target_frame: str, source_frame: str, stamp: tuple[int, int] | None) -> Pose2D:
        self.asked.append((target_frame, source_frame, stamp))
        if (target_frame, source_frame) not in self.table:
            raise FrameError(f"TF has no transform {source_frame} -> {target_frame} (fake)")
        return self.table[(target_frame, source_frame)]


class LogRecorder:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, text: str, **_: Any) -> None:
        self.lines.append(("info", text))

    def error(self, text: str, **_: Any) -> None:
        self.lines.append(("error", text))

    warning = warn = info


def test_without_tf2_ros_a_goal_in_another_frame_is_refused_with_the_reason(model: Path) -> None:
    """Here tf2_ros is not importable (pip wheels): the node says so when it refuses."""
    with in_process_node(model=str(model)) as node:
        if node.transforms is not None:
            pytest.skip("tf2_ros is importable here")
        log = LogRecorder()
        node.get_logger = lambda: log
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(1.0), "map"))
        assert node.goal is None
        ((level, text),) = log.lines
        assert level == "error"
        assert text.startswith("goal rejected: it is in frame 'map', but this node has no TF"), text
        assert "tf2_ros is not importable" in text and "odometry frame 'odom'" in text


def test_goal_in_map_frame_is_moved_into_odom_by_the_transform_source(model: Path) -> None:
    """odom at (2, 1) in map turned +90 deg: map (3, 1) is odom (0, -1); looked up at the goal's
    stamp, the latest transform for a zero stamp; a failed lookup refuses the goal with TF's reason."""
    odom_from_map = Pose2D(2.0, 1.0, math.pi / 2).inverse()
    fake = FakeTransforms({("odom", "map"): odom_from_map})
    with in_process_node(model=str(model)) as node:
        node.transforms = fake
        log = LogRecorder()
        node.get_logger = lambda: log
        node._on_goal(m.make_goal(3.0, 1.0, m.to_stamp(7.25), "map"))
        assert node.goal == pytest.approx((0.0, -1.0))
        assert fake.asked == [("odom", "map", (7, 250_000_000))]
        assert log.lines[-1] == ("info", "new goal (0.00, -1.00) in odom ((3.00, 1.00) in map, by TF)")
        node._on_goal(m.make_goal(2.0, 3.0, m.to_stamp(0.0), "map"))  # zero stamp: latest
        assert fake.asked[-1] == ("odom", "map", None) and node.goal == pytest.approx((2.0, 0.0))
        node._on_goal(m.make_goal(1.0, 1.0, m.to_stamp(8.0), "odom"))  # odom: no lookup
        assert len(fake.asked) == 2 and node.goal == (1.0, 1.0)
        node._on_goal(m.make_goal(5.0, 5.0, m.to_stamp(9.0), "earth"))  # no such transform
        assert node.goal == (1.0, 1.0)  # refused: the previous goal stays
        assert log.lines[-1] == (
            "error", "goal rejected: it is in frame 'earth': TF has no transform earth -> odom (fake)"
        )
        # a tilted transform is refused by the frame arithmetic, with its reason
        node.transforms = type("Tilted", (), {"lookup": lambda self, *a: planar_transform(
            (0.0, 0.0, 0.0), (math.sin(0.1), 0.0, 0.0, math.cos(0.1))
        )})()
        node._on_goal(m.make_goal(5.0, 5.0, m.to_stamp(9.0), "tilted"))
        assert node.goal == (1.0, 1.0) and "tilted by 11.5 deg" in log.lines[-1][1]


def observations_of(node: Any, scans: list[LaserScan]) -> list[np.ndarray]:
    """The observations the node's policy receives for ``scans`` (goal ahead, fresh odometry)."""
    seen: list[np.ndarray] = []
    act = node.policy.act
    node.policy.act = lambda obs: (seen.append(np.array(obs)), act(obs))[1]
    node._on_goal(m.make_goal(3.0, 0.0, m.to_stamp(0.0), "odom"))
    for k, scan in enumerate(scans):
        node._on_odom(m.make_odom(np.zeros(3), 0.0, 0.0, m.to_stamp(1.0 + k), "odom", "base_link"))
        node._on_scan(as_received(scan))
        linear, angular, reason = node.decide(node._now())
        assert reason == "" and (linear, angular) in node.velocities.values(), reason
    assert len(seen) == len(scans)
    return [obs[: node.laser.num_beams] * node.laser.max_range for obs in seen]  # ranges in metres


def sim_scan(ranges: np.ndarray, stamp: float) -> LaserScan:
    """A 72-beam 180-degree scan like the simulator's, range_min 0.12 m."""
    return scan_msg(72, 180.0, stamp, ranges=ranges.astype(np.float32))


@pytest.mark.parametrize("below_min_is_obstacle", [True, False])
def test_below_min_is_obstacle_parameter(model: Path, below_min_is_obstacle: bool) -> None:
    """Readings of 0.0 (below range_min): an obstacle at 0 m (REP 117), or unknown (neighbours fill it)."""
    ranges = np.full(72, 2.0)
    ranges[30:40] = 0.0
    with in_process_node(model=str(model), below_min_is_obstacle=below_min_is_obstacle) as node:
        (obs,) = observations_of(node, [sim_scan(ranges, 1.0)])
    expected = np.full(72, 2.0)
    if below_min_is_obstacle:
        expected[30:40] = 0.0
    np.testing.assert_allclose(obs, expected, atol=1e-5)


def test_max_hold_scans_parameter(model: Path) -> None:
    """`max_hold_scans:=2`: a NaN sector keeps its last value for 2 scans, then neighbours fill it
    (the default, 5, would still hold it)."""
    known = np.full(72, 1.0)
    gap = np.full(72, 3.0)
    gap[30:40] = np.nan
    scans = [sim_scan(known, 1.0)] + [sim_scan(gap, 2.0 + k) for k in range(3)]
    with in_process_node(model=str(model), max_hold_scans=2) as node:
        obs = observations_of(node, scans)
    sector = [o[30:40] for o in obs]
    np.testing.assert_allclose(sector[0], 1.0, atol=1e-5)
    np.testing.assert_allclose(sector[1], 1.0, atol=1e-5)  # held, 1 scan old
    np.testing.assert_allclose(sector[2], 1.0, atol=1e-5)  # held, 2 scans old
    np.testing.assert_allclose(sector[3], 3.0, atol=1e-5)  # 3 scans old: filled from the neighbours
    np.testing.assert_allclose(obs[3][:30], 3.0, atol=1e-5)


def test_an_undeclared_parameter_is_named_in_a_warning(model: Path, capfd: pytest.CaptureFixture) -> None:
    """rclpy ignores a -p override the node does not declare; the node says so, with the close name."""
    with in_process_node(model=str(model), scan_topc="/scan", goal_tolerance=0.3, zzz_unrelated=1) as node:
        assert node.p["scan_topic"] == "scan"  # the typo did not reach the real parameter
        assert node.p["goal_tolerance"] == 0.3  # a declared one still works, without a warning
    err = capfd.readouterr().err
    ignored = "is not declared by policy_node and is ignored"
    assert f"parameter 'scan_topc' {ignored} (did you mean 'scan_topic'?" in err
    assert f"parameter 'zzz_unrelated' {ignored} (--help" in err
    assert "'goal_tolerance' is not declared" not in err


def test_a_robot_profile_derives_the_decision_rate_from_its_limits(model: Path) -> None:
    """robot:=turtlebot3_burger with rate_hz 0: the fastest rate at which a trained step stays within
    0.22 m/s, so forward is exactly the Burger's top speed; without a profile the old 10 Hz."""
    with in_process_node(model=str(model), robot="turtlebot3_burger") as node:
        assert node.rate_hz == pytest.approx(0.22 / 0.06)
        assert node.velocities[world.FORWARD] == pytest.approx((0.22, 0.0))
        assert node.velocities[world.TURN_LEFT][1] <= 2.84
    with in_process_node(model=str(model), robot="turtlebot3_burger", rate_hz=3.0) as node:
        assert node.rate_hz == 3.0 and node.velocities[world.FORWARD][0] == pytest.approx(0.18)
    with in_process_node(model=str(model)) as node:
        assert node.rate_hz == 10.0 and node.profile is None


@pytest.mark.parametrize(
    "params, message",
    [
        ({"robot": "turtlebot3_burger", "rate_hz": 10.0}, "limits.max_linear_velocity 0.22 m/s"),
        ({"robot": "turtlebot9"}, "unknown robot profile 'turtlebot9'"),
        ({"rate_hz": 0.05}, "parameter 'rate_hz' = 0.05 is below 0.1"),
    ],
)
def test_a_rate_the_robot_cannot_follow_or_an_unknown_profile_stops_the_start(
    model: Path, params: dict[str, ParamValue], message: str
) -> None:
    from curinav_ros.ros.params import StartupError

    with pytest.raises(StartupError, match=message):
        with in_process_node(model=str(model), **params):
            pass


def test_a_bad_profile_file_is_a_one_line_startup_error_naming_file_field_and_value(
    tmp_path: Path, model: Path
) -> None:
    """In this process: the StartupError, which a real start logs as its one line before
    exiting 1 (test_missing_model_exits_non_zero_with_one_line starts one)."""
    from curinav_ros.resources import config_dir

    text = (config_dir() / "robots" / "turtlebot3_burger.yaml").read_text()
    bad = tmp_path / "my_robot.yaml"
    bad.write_text(text.replace("max_linear_velocity: 0.22", "max_linear_velocity: -0.22"))
    line = startup_error(model=str(model), robot=str(bad))
    assert str(bad) in line and "limits.max_linear_velocity" in line and "-0.22" in line, line


@pytest.mark.parametrize("profile", ["turtlebot3_burger", "turtlebot3_waffle_pi"])
def test_the_published_command_stream_respects_the_profiles_limits(
    start: Callable[..., Started], profile: str
) -> None:
    """robot:=PROFILE: cmd_vel at control_rate_hz, ramped; checked on the messages received: speeds
    within the limits, each change within (acceleration or deceleration) / control rate."""
    from curinav_ros.core.robots import load_profile

    control = 40.0
    lim = load_profile(profile).limits
    lis, robot, proc = start(robot=profile, rate_hz=0.0, control_rate_hz=control)
    assert f"(robot {profile}), commands ramped at 40 Hz" in proc.log(), proc.log()
    robot.give_goal(proc)
    cmds = robot.next_commands(120)
    eps = 1e-9
    assert all(abs(v) <= lim.max_linear_velocity + eps and abs(w) <= lim.max_angular_velocity + eps
               for v, w in cmds), cmds  # fmt: skip
    for (v0, w0), (v1, w1) in zip(cmds, cmds[1:], strict=False):
        assert abs(v1 - v0) <= max(lim.max_linear_acceleration, lim.max_linear_deceleration) / control + eps
        assert abs(w1 - w0) <= max(lim.max_angular_acceleration, lim.max_angular_deceleration) / control + eps
    # ramped, not bang-bang: values between zero and a decision's full speed occur
    forward = load_profile(profile).max_decision_rate(ROBOT) * ROBOT.forward_step
    assert any(0.0 < v < forward - 1e-6 for v, _ in cmds), cmds


def test_a_turtlebot3_profile_carries_its_drivers_no_return_convention(model: Path) -> None:
    """The stock LDS-01 driver reports no return as 0.0: with a TurtleBot3 profile a 0.0 reading is
    unknown (filled from its neighbours), not an obstacle at 0 m; a given parameter still wins."""
    ranges = np.full(72, 2.0)
    ranges[30:40] = 0.0
    cases = [({"robot": "turtlebot3_burger"}, False), ({"robot": "turtlebot3_waffle_pi"}, False),
             ({"robot": "turtlebot3_burger", "below_min_is_obstacle": True}, True),
             ({"robot": "generic"}, True), ({}, True)]  # fmt: skip
    for params, obstacle in cases:
        with in_process_node(model=str(model), **params) as node:
            assert node.adapter.config.below_min_is_obstacle is obstacle, params
            (obs,) = observations_of(node, [sim_scan(ranges, 1.0)])
        # (a TurtleBot3's scan is re-projected from its laser 3-6 cm behind the centre: 2 m +- 7 cm)
        if obstacle:
            assert np.all(obs[32:38] < 0.1), (params, obs)
        else:  # unknown: filled from the measured neighbours
            assert np.all(np.abs(obs[30:40] - 2.0) < 0.07), (params, obs)
        assert np.all(np.abs(obs[:28] - 2.0) < 0.07) and np.all(np.abs(obs[42:] - 2.0) < 0.07), params


def test_a_scan_from_a_laser_off_the_centre_reaches_the_policy_as_seen_from_the_centre(
    model: Path, tmp_path: Path
) -> None:
    """A profile's laser_mount: the node re-projects the scan (core/scan_mount.py) before the
    adapter; fed the simulator's scan taken at the mount, the policy sees what a centre laser sees."""
    from conftest import box

    from curinav_ros.core.laser import cast_rays
    from curinav_ros.core.maps import OccupancyMap
    from curinav_ros.core.world import World
    from curinav_ros.resources import config_dir

    text = (config_dir() / "robots" / "turtlebot3_waffle_pi.yaml").read_text()
    profile = tmp_path / "offset_laser.yaml"
    profile.write_text(text.replace("laser_mount: {x: -0.064, y: 0.0, yaw: 0.0}",
                                    "laser_mount: {x: -0.15, y: 0.05, yaw: 0.1}"))  # fmt: skip
    world = World(OccupancyMap("room", box(3.0, 2.0), 0.01, (0.0, 0.0), "room.yaml"))
    n, x, y = 1440, 1.3, 0.9  # the robot at (x, y) facing +x, as observations_of's odometry says
    inc = 2 * math.pi / n
    angles = -math.pi + inc * np.arange(n)
    at_mount = cast_rays(world.index, np.array([x - 0.15]), np.array([y + 0.05]), np.array([0.1]), angles,
                         6.0)[0]  # fmt: skip
    at_centre = cast_rays(world.index, np.array([x]), np.array([y]), np.array([0.0]), angles, 6.0)[0]

    def scan(ranges: np.ndarray) -> LaserScan:
        return scan_msg(n, 360.0, 1.0, ranges=ranges.astype(np.float32), range_max=6.0, range_min=0.05)

    with in_process_node(model=str(model), robot=str(profile)) as node:
        assert node.mount is not None and node.mount.x == -0.15
        (seen,) = observations_of(node, [scan(at_mount)])
    with in_process_node(model=str(model)) as node:  # no profile: a centre laser, no re-projection
        (truth,) = observations_of(node, [scan(at_centre)])
        (naive,) = observations_of(node, [scan(at_mount)])
    np.testing.assert_allclose(seen, truth, atol=0.015)  # float32 ranges and 0.25-degree bins
    assert np.abs(naive - truth).mean() > 0.05

    # the same mount from the laser_mount parameter (it overrides the profile's) ...
    with in_process_node(model=str(model), robot=str(profile), laser_mount="[-0.15, 0.05, 0.1]") as node:
        (given,) = observations_of(node, [scan(at_mount)])
    np.testing.assert_array_equal(given, seen)
    # ... and from TF, base_link -> the scan's frame ("laser"), looked up at the first scan
    fake = FakeTransforms({})
    with mock.patch("curinav_ros.ros.policy_node.make_transform_source", lambda *a, **k: (fake, "")):
        with in_process_node(model=str(model), laser_mount="tf") as node:
            assert node.mount is None
            node._on_goal(m.make_goal(3.0, 0.0, m.to_stamp(0.0), "odom"))
            node._on_odom(m.make_odom(np.zeros(3), 0.0, 0.0, m.to_stamp(1.0), "odom", "base_link"))
            node._on_scan(as_received(scan(at_mount)))  # no such transform yet: no command
            linear, angular, reason = node.decide(node._now())
            assert (linear, angular) == (0.0, 0.0) and fake.asked == [("base_link", "laser", None)]
            assert reason == (
                "the laser's mount is not known yet: TF has no transform laser -> base_link (fake)"
            ), reason
            fake.table[("base_link", "laser")] = Pose2D(-0.15, 0.05, 0.1)
            (from_tf,) = observations_of(node, [scan(at_mount), scan(at_mount)])[1:]
            assert node.mount == LaserMount(-0.15, 0.05, 0.1)
            assert len(fake.asked) == 2  # once known, not looked up again
    np.testing.assert_allclose(from_tf, seen, atol=1e-6)


@pytest.mark.parametrize(
    "value, why",
    [
        ("1.0, 2.0", "'1.0, 2.0' (three numbers: x, y, yaw)"),
        ("a, b, c", "(three numbers: x, y, yaw)"),
        ("2.0, 0, 0", "(2.0, 0.0) (more than 1 m from base_link)"),
        ("0, 0, 4", "parameter 'laser_mount'.yaw has an invalid value 4.0"),
        ("nan, 0, 0", "(finite numbers)"),
    ],
)
def test_a_bad_laser_mount_parameter_is_a_startup_error(model: Path, value: str, why: str) -> None:
    text = startup_error(model=str(model), laser_mount=value)
    assert text.startswith("parameter 'laser_mount'") and why in text, text


def test_a_laser_mount_from_tf_without_tf_is_a_startup_error(model: Path) -> None:
    no_tf = lambda *a, **k: (None, "tf2_ros is not importable")  # noqa: E731
    with mock.patch("curinav_ros.ros.policy_node.make_transform_source", no_tf):
        text = startup_error(model=str(model), laser_mount="tf")
    assert text == "parameter 'laser_mount' = 'tf' needs TF, and tf2_ros is not importable", text


def test_a_goal_in_map_is_re_transformed_at_every_decision_and_stale_tf_stops_the_robot(model: Path) -> None:
    """Localization moves map -> odom after the goal arrived: the goal keeps its map position (the
    robot arrives where the goal is in map, not where it was in odom at arrival); with no transform
    for longer than tf_stale_timeout the commands are zero, and they resume when TF is back."""
    drifted = {"odom": Pose2D(0.0, 0.0, 0.0)}

    class MovingTransforms:
        available = True

        def lookup(self, target: str, source: str, stamp: tuple[int, int] | None) -> Pose2D:
            if not self.available:
                raise FrameError(f"TF has no transform {source} -> {target} (fake, gone)")
            return drifted["odom"]

    tf = MovingTransforms()
    clock = [10.0]
    with in_process_node(model=str(model), tf_stale_timeout=0.5, goal_tolerance=0.2) as node:
        node.transforms = tf
        node._now = lambda: clock[0]
        log = LogRecorder()
        node.get_logger = lambda: log
        node._on_goal(m.make_goal(2.0, 0.0, m.to_stamp(0.0), "map"))
        assert node.goal == pytest.approx((2.0, 0.0))

        def decide_at(pose: tuple[float, float, float]) -> str:
            node._on_odom(m.make_odom(np.array(pose), 0.0, 0.0, m.to_stamp(clock[0]), "odom", "base_link"))
            node._on_scan(as_received(sim_scan(np.full(72, 3.0), clock[0])))
            return node.decide(clock[0])[2]

        assert decide_at((0.0, 0.0, 0.0)) == ""
        # the localizer corrects drift: odom now sits 0.5 m further along x in map, so the map goal
        # (2, 0) is odom (1.5, 0), and the old odom position (2, 0) is no longer the goal
        drifted["odom"] = Pose2D(0.5, 0.0, 0.0).inverse()
        assert decide_at((1.0, 0.0, 0.0)) == ""
        assert node.goal == pytest.approx((1.5, 0.0))
        assert decide_at((1.5, 0.05, 0.0)) == "goal reached"  # at the goal's map position
        # a new goal, then TF goes away: the last transform holds for tf_stale_timeout, then zero
        node._on_goal(m.make_goal(4.0, 0.0, m.to_stamp(0.0), "map"))
        assert node.goal == pytest.approx((3.5, 0.0)) and not node.goal_reached
        tf.available = False
        clock[0] += 0.3
        assert decide_at((1.5, 0.0, 0.0)) == ""  # within 0.5 s: still driving to the last goal
        clock[0] += 0.4
        reason = decide_at((1.5, 0.0, 0.0))
        assert reason == "no transform map -> odom for the goal for more than 0.5 s", reason
        assert any("TF has no transform map -> odom (fake, gone)" in text for _, text in log.lines)
        tf.available = True  # back: drives again
        clock[0] += 0.1
        assert decide_at((1.5, 0.0, 0.0)) == ""


class Capture:
    """Stands in for a publisher: keeps what is published."""

    def __init__(self) -> None:
        self.msgs: list[Any] = []

    def publish(self, msg: Any) -> None:
        self.msgs.append(msg)


def test_the_safety_shield_cuts_a_forward_command_at_a_wall_and_says_so(model: Path) -> None:
    """robot:=turtlebot3_burger (shield on by default): at full speed, a wall 5.5 cm ahead of the
    body (within the 6.2 cm it needs to stop from 0.22 m/s; beyond the LDS-01's 0.12 m range_min)
    cuts the command to zero, then lets it creep at a few mm/s; the interventions are published.
    Far from walls it drives; with safety:=false it drives into the wall, after a warning."""
    import json

    def control_ticks(node: Any, wall_m: float, ticks: int = 6) -> list[float]:
        ranges = np.full(360, np.inf)
        ranges[175:186] = wall_m  # around 0 rad of a 360-degree scan starting at -pi: ahead
        node._on_scan(as_received(scan_msg(360, 360.0, 1.0, ranges=ranges.astype(np.float32), range_max=3.5)))
        node.cmd_pub = Capture()
        node.target = (0.22, 0.0)  # a forward decision at the Burger's speed
        node.ramp.linear = 0.22  # and already driving at it
        for _ in range(ticks):
            node._on_control()
        return [command(msg)[0] for msg in node.cmd_pub.msgs]

    front = 0.037 + 0.032  # the Burger's front edge ahead of its laser (profile: x = 0.037, laser -0.032)
    with in_process_node(model=str(model), robot="turtlebot3_burger") as node:
        node.safety_pub = Capture()
        sent = control_ticks(node, front + 0.055)
        assert sent[0] == 0.0 and all(0.0 <= v < 0.01 for v in sent[1:]), sent
        records = [json.loads(msg.data) for msg in node.safety_pub.msgs]
        assert [r["intervention"] for r in records] == ["stop"] + ["slow"] * 5
        assert records[-1]["count"] == 6 and records[0]["wanted"][0] == pytest.approx(0.22)
        assert records[0]["clearance"] == pytest.approx(0.055, abs=0.002)
        far = control_ticks(node, 3.0)
        assert far == pytest.approx([0.22] * 6)
    with in_process_node(model=str(model), robot="turtlebot3_burger", safety=False) as node:
        assert node.shield is None
        assert control_ticks(node, front + 0.055) == pytest.approx([0.22] * 6)


def test_a_shield_stop_then_driving_on_counts_as_a_recovery_of_the_action_goal(model: Path) -> None:
    """number_of_recoveries counts the shield's stops as holds: policy_node's published command
    carries the shield's "stop", the running action goal is held, and the next decision the
    policy drives ends the hold as one recovery ("slow" is no hold)."""
    from curinav_ros.core.control import Command
    from curinav_ros.core.shield import ShieldResult
    from curinav_ros.ros.navigate_action import _Goal

    with in_process_node(model=str(model), robot="turtlebot3_burger") as node:
        action = node.nav_action
        action.active = _Goal(None, None, 0.0, "odom")  # as a goal the server accepted
        action._check = lambda now: None  # no result or feedback machinery without nav2_msgs
        slow = ShieldResult(0.05, 0.0, "slow", 0.3)
        node._publish_command(Command(0.05, 0.0, (0.2, 0.0), slow))
        action.on_decision("")
        assert action.active.recoveries == 0
        stop = ShieldResult(0.0, 0.0, "stop", 0.04)
        node._publish_command(Command(0.0, 0.0, (0.2, 0.0), stop))
        node._publish_command(Command(0.0, 0.0, (0.2, 0.0), stop))
        action.on_decision("")  # the policy drives again
        assert action.active.recoveries == 1
        action.on_decision("no scan for more than 0.5 s")
        action.on_decision("")
        assert action.active.recoveries == 2
        action.active = None
