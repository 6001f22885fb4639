"""policy_node over real DDS (localhost): any scan shape in, valid discrete commands out, bad input."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import torch
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from curinav_ros.core.config import SimConfig
from curinav_ros.learning.checkpoint import save_random_policy
from curinav_ros.ros import messages as m
from curinav_ros.ros import qos
from curinav_ros.ros.harness import Listener, NodeProcess

DOMAIN_ID = 54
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
    """A fake laser robot in the test process: publishes scans and odometry on a timer."""

    def __init__(self, lis: Listener) -> None:
        self.lis = lis
        self.scan_pub = lis.node.create_publisher(LaserScan, "scan", qos.SCAN)
        self.odom_pub = lis.node.create_publisher(Odometry, "odom", qos.ODOM)
        self.goal_pub = lis.node.create_publisher(PoseStamped, "goal_pose", qos.LATCHED)
        self.cmds = lis.record(Twist, "cmd_vel", qos.COMMAND)
        self.make_scan = lambda t: scan_msg(360, 360.0, t)
        self.pose = np.array([0.0, 0.0, 0.0])
        self.odom_ok = True
        self.scanning = True
        self.t = 1.0
        lis.node.create_timer(1.0 / RATE, self.tick)

    def tick(self) -> None:
        self.t += 1.0 / RATE
        stamp = m.to_stamp(self.t)
        odom = m.make_odom(self.pose, 0.0, 0.0, stamp, "odom", "base_link")
        if not self.odom_ok:
            odom.pose.pose.position.x = float("nan")
        self.odom_pub.publish(odom)
        if self.scanning:
            self.scan_pub.publish(self.make_scan(self.t))

    def last(self) -> tuple[float, float] | None:
        return command(self.cmds[-1]) if self.cmds else None

    def commands_for(self, seconds: float) -> list[tuple[float, float]]:
        n = len(self.cmds)
        self.lis.spin_for(seconds)
        return [command(c) for c in self.cmds[n:]]


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("model") / "random.pt"
    save_random_policy(path, seed=1)
    return path


@pytest.fixture(scope="module")
def setup(
    tmp_path_factory: pytest.TempPathFactory, model: Path
) -> Iterator[tuple[Listener, Robot, NodeProcess]]:
    lis = Listener("fake_robot", DOMAIN_ID)
    robot = Robot(lis)
    params = {"model": str(model), "rate_hz": RATE, "scan_timeout": TIMEOUT}
    proc = NodeProcess("policy_node", params, DOMAIN_ID, tmp_path_factory.mktemp("pn") / "policy.log")
    assert proc.wait_log("timer trigger", 60.0), proc.log()
    yield lis, robot, proc
    code = proc.stop()
    lis.close()
    assert code == 0, proc.log()


def test_no_goal_gives_zero_commands(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    assert lis.spin_until(lambda: len(robot.cmds) >= 5, 20.0), proc.log()
    cmds = robot.commands_for(0.5)
    assert cmds and all(c == (0.0, 0.0) for c in cmds)


def test_360_beam_scans_with_inf_and_nan_give_valid_commands(
    setup: tuple[Listener, Robot, NodeProcess],
) -> None:
    lis, robot, proc = setup
    robot.goal_pub.publish(m.make_goal(*GOAL, m.to_stamp(robot.t), "odom"))
    assert proc.wait_log("new goal (2.00, 1.00)", 10.0), proc.log()
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 10.0), proc.log()
    cmds = robot.commands_for(1.5)
    assert len(cmds) >= 10
    assert all(is_valid(c) for c in cmds), cmds
    assert sum(c != (0.0, 0.0) for c in cmds) >= len(cmds) - 2  # the policy drives
    assert "scan: 360 readings over 360 deg -> 72 beams" in proc.log()


def test_720_beam_270_deg_scanner_gives_valid_commands(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    robot.make_scan = lambda t: scan_msg(720, 270.0, t)
    cmds = robot.commands_for(1.0)
    assert proc.wait_log("scan: 720 readings over 270 deg", 5.0), proc.log()
    assert all(is_valid(c) for c in cmds) and sum(c != (0.0, 0.0) for c in cmds[-5:]) == 5


def test_narrow_scanner_warns_and_still_drives(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    robot.make_scan = lambda t: scan_msg(241, 120.0, t)
    cmds = robot.commands_for(1.0)
    assert proc.wait_log("covers only", 5.0), proc.log()
    assert "the missing sector is treated as unknown" in proc.log()
    assert all(is_valid(c) for c in cmds) and sum(c != (0.0, 0.0) for c in cmds[-5:]) == 5
    robot.make_scan = lambda t: scan_msg(360, 360.0, t)


def test_stale_scan_gives_zero_within_scan_timeout(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    assert robot.commands_for(0.3)[-1] != (0.0, 0.0)
    robot.scanning = False
    stopped = lis.node.get_clock().now().nanoseconds * 1e-9
    zero_at = None

    def zero_seen() -> bool:
        nonlocal zero_at
        if robot.cmds and robot.last() == (0.0, 0.0):
            zero_at = lis.node.get_clock().now().nanoseconds * 1e-9
            return True
        return False

    assert lis.spin_until(zero_seen, 5.0), proc.log()
    # within scan_timeout plus one command period and DDS slack
    assert zero_at - stopped <= TIMEOUT + 2.0 / RATE + 0.3
    assert all(c == (0.0, 0.0) for c in robot.commands_for(0.4))
    assert proc.wait_log("zero command: no scan for more than 0.3 s", 5.0)
    robot.scanning = True
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 5.0)


@pytest.mark.parametrize(
    ("make", "log"),
    [
        (lambda t: scan_msg(360, 360.0, t, ranges=np.zeros(0)), "bad scan: ranges is empty"),
        (lambda t: scan_msg(360, 360.0, t, angle_increment=0.0), "bad scan: angle_increment is 0"),
        (lambda t: scan_msg(360, 360.0, t, ranges=np.ones(100)), "bad scan: ranges has 100 values"),
    ],
    ids=["empty", "zero-increment", "length-mismatch"],
)
def test_malformed_scan_gives_zero_and_a_warning(
    setup: tuple[Listener, Robot, NodeProcess], make, log: str
) -> None:
    lis, robot, proc = setup
    robot.make_scan = make
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 5.0)
    assert all(c == (0.0, 0.0) for c in robot.commands_for(0.3))
    assert proc.wait_log(log, 5.0), proc.log()
    assert proc.alive()
    robot.make_scan = lambda t: scan_msg(360, 360.0, t)
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 5.0)


def test_nan_odometry_gives_zero_and_a_warning(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    robot.odom_ok = False
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 5.0)
    assert all(c == (0.0, 0.0) for c in robot.commands_for(0.3))
    assert proc.wait_log("zero command: bad odometry: odometry pose has non-finite values", 5.0)
    robot.odom_ok = True
    assert lis.spin_until(lambda: robot.last() not in (None, (0.0, 0.0)), 5.0)


def test_goal_in_another_frame_is_rejected(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    robot.goal_pub.publish(m.make_goal(5.0, 5.0, m.to_stamp(robot.t), "map"))
    assert proc.wait_log("goal rejected: it is in frame 'map'", 5.0), proc.log()
    assert "new goal (5.00, 5.00)" not in proc.log()
    assert robot.commands_for(0.3)[-1] != (0.0, 0.0)  # still driving to the previous goal


def test_reaching_the_goal_stops_and_says_so(setup: tuple[Listener, Robot, NodeProcess]) -> None:
    lis, robot, proc = setup
    robot.pose = np.array([GOAL[0] - 0.05, GOAL[1], 0.0])
    assert lis.spin_until(lambda: robot.last() == (0.0, 0.0), 5.0)
    assert all(c == (0.0, 0.0) for c in robot.commands_for(0.3))
    assert proc.wait_log("goal reached", 5.0)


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


def test_unreadable_model_exits_non_zero_with_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "garbage.pt"
    bad.write_bytes(b"this is not a checkpoint" * 10)
    code, lines = run_to_exit(tmp_path, {"model": str(bad)})
    assert code == 1 and len(lines) == 1 and "garbage.pt: not a readable checkpoint" in lines[0], lines


def test_other_architecture_and_beam_count_exit_non_zero(tmp_path: Path, model: Path) -> None:
    data = torch.load(model, weights_only=True)
    key = next(iter(data["actor_critic"]))
    data["actor_critic"][key] = torch.zeros(3, 3)
    torch.save(data, tmp_path / "arch.pt")
    code, lines = run_to_exit(tmp_path, {"model": str(tmp_path / "arch.pt")})
    assert code == 1 and len(lines) == 1 and "architecture mismatch" in lines[0], lines
    data = torch.load(model, weights_only=True)
    data["obs_size"] = 39  # a 36-beam observation with 72-beam weights
    torch.save(data, tmp_path / "beams.pt")
    code, lines = run_to_exit(tmp_path, {"model": str(tmp_path / "beams.pt")})
    assert code == 1 and len(lines) == 1 and "observation size mismatch" in lines[0], lines


def test_bad_parameter_exits_non_zero_with_one_line(tmp_path: Path, model: Path) -> None:
    code, lines = run_to_exit(tmp_path, {"model": str(model), "trigger": "sometimes"})
    assert code == 1 and len(lines) == 1 and "'trigger' = 'sometimes' is not one of timer, scan" in lines[0]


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


def test_lstm_state_resets_on_each_new_goal_only(model: Path) -> None:
    """In-process: the node's goal callback resets the policy for a new goal, not for a repeat."""
    import rclpy
    from rclpy.parameter import Parameter

    from curinav_ros.ros.policy_node import PolicyNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=55)
    try:
        node = PolicyNode(context=context, parameter_overrides=[Parameter("model", value=str(model))])
        resets = []
        original = node.policy.reset
        node.policy.reset = lambda: (resets.append(1), original())[1]
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(1.0), "odom"))
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(2.0), "odom"))  # the same goal again
        assert len(resets) == 1
        node._on_goal(m.make_goal(3.0, 2.0, m.to_stamp(3.0), "odom"))
        node._on_goal(m.make_goal(1.0, 2.0, m.to_stamp(4.0), "map"))  # rejected: no reset
        assert len(resets) == 2 and node.goal == (3.0, 2.0)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
