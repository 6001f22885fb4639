"""The navigate_to_pose action of policy_node, end to end: an interface package ``nav2_msgs`` with
NavigateToPose is built here (colcon, ament_cmake, rosidl), policy_node serves the action
with it, and a real rclpy ActionClient drives the simulated robot of sim_node over DDS.

The action's definition below is written from nav2_msgs' published field list for Jazzy
(docs.ros.org/en/jazzy/p/nav2_msgs/action/NavigateToPose.html): the same fields in the same
order, so the wire type matches a real nav2_msgs install.

One workspace build, one sim_node and one policy_node for the whole module; each case
computes its goals from where the robot stands then.
"""

from __future__ import annotations

import ctypes
import math
import os
import select
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import box, ros_domain, write_map
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from curinav_ros.core.config import SimConfig
from curinav_ros.core.mapcheck import distance_sq
from curinav_ros.core.maps import load_map
from curinav_ros.ros import messages as m
from curinav_ros.ros import navigate_action as na
from curinav_ros.ros import qos
from curinav_ros.ros.harness import Listener, NodeProcess, ros_env

REPO = Path(__file__).resolve().parent.parent
TF2_STANDIN = REPO / "test" / "tf2_standin"
sys.path.insert(0, str(REPO / "tools"))
from rosidl_wheels import fix_exports  # noqa: E402

DOMAIN_ID = ros_domain()
NS = "/nav"
RATE = 20.0  # decisions and simulator steps per second: 1.2 m/s forward
SPEED = SimConfig().robot.forward_step * RATE
GOAL_TOPIC = "test_goal_pose"  # not sim_node's goal_pose: its episode goals would preempt every action goal
PARAMS = {
    "rate_hz": RATE,
    "goal_topic": GOAL_TOPIC,
    "goal_timeout_min": 6.0,
    "goal_timeout_factor": 0.5,
    "action_stale_timeout": 1.0,
    "max_goal_distance": 12.0,
    "feedback_rate_hz": 5.0,
    "laser_mount": "tf",  # from sim_node's /tf_static, through Tf2TransformSource
}
ROOM = (5.0, 4.0)  # an empty room (m): every goal in it is in the open, as the policy is reliable there

PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>nav2_msgs</name>
  <version>0.0.0</version>
  <description>The NavigateToPose action alone, for curinav_ros' tests</description>
  <maintainer email="dev@curinav.local">curinav_ros developers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
"""
CMAKELISTS = """cmake_minimum_required(VERSION 3.8)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME} "action/NavigateToPose.action"
  DEPENDENCIES action_msgs builtin_interfaces geometry_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
"""
# goal --- result (Jazzy defines the one constant NONE) --- feedback
ACTION = """geometry_msgs/PoseStamped pose
string behavior_tree
---
uint16 NONE=0
uint16 error_code
string error_msg
---
geometry_msgs/PoseStamped current_pose
builtin_interfaces/Duration navigation_time
builtin_interfaces/Duration estimated_time_remaining
int16 number_of_recoveries
float32 distance_remaining
"""


# tf2_msgs' TFMessage alone, for sim_node's /tf and /tf_static (README), built in the same workspace
TF2_PACKAGE_XML = PACKAGE_XML.replace("nav2_msgs", "tf2_msgs").replace(
    "The NavigateToPose action alone", "The TFMessage message alone"
).replace("  <depend>action_msgs</depend>\n  <depend>builtin_interfaces</depend>\n", "")
TF2_CMAKELISTS = """cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME} "msg/TFMessage.msg" DEPENDENCIES geometry_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
"""
TF_MESSAGE = "geometry_msgs/TransformStamped[] transforms\n"


def build_interface_package(root: Path) -> Path:
    """colcon-build ``nav2_msgs`` (and ``tf2_msgs``) in ``root``; returns the install prefix."""
    pkg = root / "src" / "nav2_msgs"
    (pkg / "action").mkdir(parents=True)
    (pkg / "package.xml").write_text(PACKAGE_XML)
    (pkg / "CMakeLists.txt").write_text(CMAKELISTS)
    (pkg / "action" / "NavigateToPose.action").write_text(ACTION)
    tf2 = root / "src" / "tf2_msgs"
    (tf2 / "msg").mkdir(parents=True)
    (tf2 / "package.xml").write_text(TF2_PACKAGE_XML)
    (tf2 / "CMakeLists.txt").write_text(TF2_CMAKELISTS)
    (tf2 / "msg" / "TFMessage.msg").write_text(TF_MESSAGE)
    fix_exports(sys.prefix)  # the wheels' CMake exports name their build machine's include dirs
    venv_bin = str(Path(sys.prefix) / "bin")
    colcon = shutil.which("colcon", path=venv_bin)
    assert colcon, "colcon is not installed (the test extra)"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env.update(AMENT_PREFIX_PATH=sys.prefix, CMAKE_PREFIX_PATH=sys.prefix)
    env["PATH"] = f"{venv_bin}{os.pathsep}{env['PATH']}"
    res = subprocess.run(
        [colcon, "--log-base", str(root / "log"), "build", "--base-paths", str(root / "src"),
         "--build-base", str(root / "build"), "--install-base", str(root / "install"), "--merge-install"],
        cwd=root, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    return root / "install"


def package_env(prefix: Path) -> dict[str, str]:
    """What ``source install/setup.bash`` would add for the package's Python and libraries."""
    site = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"

    def extend(name: str, value: str) -> str:
        old = os.environ.get(name, "")
        return value + (os.pathsep + old if old else "")

    return {
        "AMENT_PREFIX_PATH": extend("AMENT_PREFIX_PATH", str(prefix)),
        "PYTHONPATH": extend("PYTHONPATH", str(site)),
        "LD_LIBRARY_PATH": extend("LD_LIBRARY_PATH", str(prefix / "lib")),
    }


def import_action(prefix: Path) -> Any:
    """NavigateToPose in this (already running) process: the package's libraries loaded by hand,
    as the dynamic loader read LD_LIBRARY_PATH at start."""
    env = package_env(prefix)
    sys.path.insert(0, env["PYTHONPATH"].split(os.pathsep)[0])
    os.environ.update(env)
    for lib in sorted((prefix / "lib").glob("lib*_msgs__*.so")):  # nav2_msgs and tf2_msgs
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    from nav2_msgs.action import NavigateToPose

    return NavigateToPose


@dataclass
class Stack:
    sim: NodeProcess
    policy: NodeProcess
    lis: Listener
    client: Any
    action: Any
    scans: list[LaserScan] = field(default_factory=list)
    odoms: list[Odometry] = field(default_factory=list)
    cmds: list[tuple[float, Twist]] = field(default_factory=list)  # (receipt time, command)
    goal_pub: Any = None
    env: dict[str, str] = field(default_factory=dict)  # the interface package's, for processes

    def pose(self) -> tuple[float, float, float]:
        assert self.lis.spin_until(lambda: bool(self.odoms), 10.0)
        x, y, yaw = m.pose_from_odom(self.odoms[-1])
        return float(x), float(y), float(yaw)

    def clear_goal(self, distance: float = 0.8) -> tuple[float, float]:
        """A point ``distance`` from the robot with free space around the straight line to it (the
        map's walls 0.25 m away at least), in the direction closest to the robot's heading."""
        x, y, yaw = self.pose()
        for turn in sorted(range(-180, 180, 10), key=abs):
            bearing = yaw + math.radians(turn)
            steps = np.linspace(0.2, distance, 7)
            line = [(x + d * math.cos(bearing), y + d * math.sin(bearing)) for d in steps]
            if all(clearance(px, py) >= 0.25 for px, py in line):
                return line[-1]
        raise AssertionError(f"no free direction from ({x:.2f}, {y:.2f})")

    def unreachable_goal(self) -> tuple[float, float]:
        """A point outside the room (1.5 m past its left wall), level with the robot."""
        _, y, _ = self.pose()
        return -1.5, y

    def send(self, x: float, y: float, frame: str = "odom") -> Any:
        goal = self.action.Goal()
        goal.pose = m.make_goal(x, y, m.to_stamp(0.0), frame)
        feedback: list[Any] = []
        future = self.client.send_goal_async(goal, feedback_callback=lambda f: feedback.append(f.feedback))
        assert self.lis.spin_until(future.done, 10.0), "no goal response"
        handle = future.result()
        assert handle.accepted
        handle.feedback = feedback
        handle.result_future = handle.get_result_async()
        return handle

    def result(self, handle: Any, timeout: float) -> tuple[int, int, str]:
        """(status, error_code, error_msg) of a goal."""
        assert self.lis.spin_until(handle.result_future.done, timeout), self.policy.log()[-3000:]
        res = handle.result_future.result()
        return res.status, res.result.error_code, res.result.error_msg

    def wait_feedback(self, handle: Any, count: int = 2, timeout: float = 10.0) -> None:
        assert self.lis.spin_until(lambda: len(handle.feedback) >= count, timeout), self.policy.log()[-3000:]


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    from action_msgs.msg import GoalStatus  # noqa: F401 - fails early if action_msgs is missing
    from rclpy.action import ActionClient

    root = tmp_path_factory.mktemp("nav2_ws")
    prefix = build_interface_package(root)
    saved = {k: os.environ.get(k) for k in ("AMENT_PREFIX_PATH", "PYTHONPATH", "LD_LIBRARY_PATH")}
    action = import_action(prefix)
    room = write_map(root, box(*ROOM, resolution=0.05), resolution=0.05, name="room")
    MAP["grid"] = load_map(room)
    MAP["wall_distance"] = np.sqrt(distance_sq(MAP["grid"].occupied))
    ns = ["-r", f"__ns:={NS}"]
    sim = NodeProcess(
        "sim_node",
        {"map": str(room), "rate_hz": RATE, "decision_rate_hz": RATE, "max_steps": 10_000_000, "seed": 3},
        DOMAIN_ID, root / "sim.log", ns, env=package_env(prefix),  # with tf2_msgs: /tf and /tf_static
    )  # fmt: skip
    # policy_node with TF: tf2_msgs from the workspace, and a stand-in for tf2_ros (test/tf2_standin)
    policy_env = package_env(prefix)
    policy_env["PYTHONPATH"] = f"{TF2_STANDIN}{os.pathsep}{policy_env['PYTHONPATH']}"
    policy = NodeProcess("policy_node", PARAMS, DOMAIN_ID, root / "policy.log", ns, env=policy_env)
    lis = Listener("action_test", DOMAIN_ID, namespace=NS)
    st = Stack(sim, policy, lis, ActionClient(lis.node, action, "navigate_to_pose"), action)
    st.env = package_env(prefix)
    lis.node.create_subscription(LaserScan, "scan", st.scans.append, qos.SENSOR_READER)
    lis.node.create_subscription(Odometry, "odom", st.odoms.append, qos.SENSOR_READER)
    lis.node.create_subscription(
        Twist, "cmd_vel", lambda c: st.cmds.append((time.monotonic(), c)), qos.COMMAND
    )
    st.goal_pub = lis.node.create_publisher(PoseStamped, GOAL_TOPIC, qos.GOAL_LIVE)
    try:
        assert policy.wait_log("navigate_to_pose action on", 90.0), policy.log()
        assert st.client.wait_for_server(timeout_sec=30.0), policy.log()
        # the simulator steady (its first steps load the numba kernels): 2 s of scans at RATE
        assert lis.spin_until(lambda: len(st.scans) >= 2 * RATE, 60.0), sim.log()
        n = len(st.scans)
        assert lis.spin_until(lambda: len(st.scans) >= n + 2 * RATE, 60.0), sim.log()
        yield st
    finally:
        codes = (policy.stop(), sim.stop())
        lis.close()
        for name, value in saved.items():  # the package stays out of later tests' processes
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    assert codes == (0, 0), policy.log()[-3000:] + sim.log()[-3000:]


MAP: dict[str, Any] = {}  # the room's OccupancyMap and wall distances (cells), set by the fixture


def clearance(x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest wall of the room (0 outside the map)."""
    grid = MAP["grid"]
    col, row = int((x - grid.origin[0]) / grid.resolution), int((y - grid.origin[1]) / grid.resolution)
    if not (0 <= row < grid.height and 0 <= col < grid.width):
        return 0.0
    return float(MAP["wall_distance"][row, col]) * grid.resolution


def succeeded(status: int) -> bool:
    from action_msgs.msg import GoalStatus

    return status == GoalStatus.STATUS_SUCCEEDED


def status_name(status: int) -> str:
    from action_msgs.msg import GoalStatus

    return {v: k for k, v in vars(GoalStatus).items() if k.startswith("STATUS_")}.get(status, str(status))


def test_sim_node_publishes_tf_and_tf_static_where_tf2_msgs_is_installed(stack: Stack) -> None:
    """With tf2_msgs (any ROS install; built here from TFMessage's field list) sim_node puts
    odom -> base_link on /tf, equal to the odometry of the same stamp, and map -> odom and
    base_link -> base_scan on /tf_static, latched for a reader that comes late."""
    from tf2_msgs.msg import TFMessage

    static = stack.lis.record(TFMessage, "/tf_static", qos.LATCHED, key="tf_static")
    moving = stack.lis.record(TFMessage, "/tf", qos.ODOM, key="tf")
    odoms = stack.lis.record(Odometry, "odom", qos.ODOM, key="odom_for_tf")
    enough = lambda: bool(static) and len(moving) >= 20 and len(odoms) >= 20  # noqa: E731
    assert stack.lis.spin_until(enough, 30.0), stack.sim.log()
    pairs = {(t.header.frame_id, t.child_frame_id): t.transform for t in static[-1].transforms}
    assert set(pairs) == {("map", "odom"), ("base_link", "base_scan")}
    for t in pairs.values():  # the simulator's odometry is its map pose; the laser sits at the centre
        assert (t.translation.x, t.translation.y, t.translation.z, t.rotation.w) == (0.0, 0.0, 0.0, 1.0)
    by_stamp = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose for o in odoms}
    matched = 0
    for msg in moving:
        (t,) = msg.transforms
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        pose = by_stamp.get((t.header.stamp.sec, t.header.stamp.nanosec))
        if pose is None:
            continue
        matched += 1
        tr, q = t.transform.translation, t.transform.rotation
        assert (tr.x, tr.y) == (pose.position.x, pose.position.y)
        assert (q.z, q.w) == (pose.orientation.z, pose.orientation.w)
    assert matched >= 10, (matched, len(moving), len(odoms))


def test_the_laser_mount_comes_from_tf(stack: Stack) -> None:
    """laser_mount:=tf: policy_node looks base_link -> the scan's frame up in TF once, here
    sim_node's /tf_static (the step-mode laser sits at the centre), and drives on it."""
    line = "laser mount from TF: base_scan at (0, 0) m, 0 rad in base_link"
    assert stack.policy.wait_log(line, 10.0), stack.policy.log()[-3000:]
    assert stack.policy.log().count("laser mount from TF") == 1


def test_goal_is_reached_with_feedback(stack: Stack) -> None:
    gx, gy = stack.clear_goal()
    handle = stack.send(gx, gy)
    status, code, msg = stack.result(handle, 30.0)
    assert (status_name(status), code, msg) == ("STATUS_SUCCEEDED", na.NONE, "goal reached"), msg
    x, y, _ = stack.pose()
    assert math.hypot(gx - x, gy - y) <= 0.2 + 0.07  # goal_tolerance + one step
    fb = handle.feedback
    assert len(fb) >= 2, fb
    times = [f.navigation_time.sec + f.navigation_time.nanosec * 1e-9 for f in fb]
    assert times == sorted(times) and times[-1] > 0.0
    assert all(f.current_pose.header.frame_id == "odom" for f in fb)
    first = fb[0]
    at = first.current_pose.pose.position
    start_distance = math.hypot(gx - at.x, gy - at.y)
    assert abs(first.distance_remaining - start_distance) < 1e-3
    eta = first.estimated_time_remaining.sec + first.estimated_time_remaining.nanosec * 1e-9
    assert abs(eta - first.distance_remaining / SPEED) < 1e-3
    assert fb[-1].distance_remaining < first.distance_remaining
    assert all(f.number_of_recoveries == 0 for f in fb)


def test_refused_goals_get_a_reason(stack: Stack) -> None:
    x, y, _ = stack.pose()
    cases = [
        ((math.nan, y, "odom"), "not finite"),
        ((x + 1.0, y, "nowhere"), "the goal is in frame 'nowhere'"),  # no TF, or none for that frame
        ((x + 13.0, y, "odom"), "beyond max_goal_distance 12 m"),
    ]
    for (gx, gy, frame), why in cases:
        status, code, msg = stack.result(stack.send(gx, gy, frame), 10.0)
        assert (status_name(status), code) == ("STATUS_ABORTED", na.INVALID_GOAL), (frame, msg)
        assert why in msg, msg


def test_cancel_stops_the_robot_and_reports_canceled(stack: Stack) -> None:
    handle = stack.send(*stack.unreachable_goal())
    stack.wait_feedback(handle)
    assert stack.lis.spin_until(lambda: stack.cmds and stack.cmds[-1][1].linear.x > 0.0, 10.0)
    cancel = handle.cancel_goal_async()
    assert stack.lis.spin_until(cancel.done, 10.0)
    canceled_at = time.monotonic()
    assert len(cancel.result().goals_canceling) == 1
    status, code, msg = stack.result(handle, 10.0)
    assert (status_name(status), code, msg) == ("STATUS_CANCELED", na.NONE, "canceled by the client")
    stack.lis.spin_for(1.0)
    # one control period (1/RATE) plus DDS delivery: every later command is zero
    later = [c for t, c in stack.cmds if t > canceled_at + 1.0 / RATE + 0.1]
    assert later and all((c.linear.x, c.angular.z) == (0.0, 0.0) for c in later)
    assert "goal canceled: canceled by the client" in stack.policy.log()


def test_new_goals_preempt_the_running_one(stack: Stack) -> None:
    first = stack.send(*stack.unreachable_goal())
    stack.wait_feedback(first)
    second = stack.send(*stack.clear_goal())
    status, code, msg = stack.result(first, 10.0)
    assert (status_name(status), code) == ("STATUS_ABORTED", na.PREEMPTED), msg
    assert msg == "preempted by a newer navigate_to_pose goal"
    status, code, msg = stack.result(second, 30.0)
    assert succeeded(status), (status_name(status), code, msg)
    # a goal on the goal topic preempts the action's too
    third = stack.send(*stack.unreachable_goal())
    stack.wait_feedback(third)
    stack.goal_pub.publish(m.make_goal(*stack.clear_goal(), m.to_stamp(0.0), "odom"))
    status, code, msg = stack.result(third, 10.0)
    assert (status_name(status), code, msg) == (
        "STATUS_ABORTED", na.PREEMPTED, "preempted by a goal on the goal topic"
    )  # fmt: skip


def test_goal_times_out_after_its_budget(stack: Stack) -> None:
    gx, gy = stack.unreachable_goal()
    x, y, _ = stack.pose()
    budget = PARAMS["goal_timeout_min"] + PARAMS["goal_timeout_factor"] * math.hypot(gx - x, gy - y) / SPEED
    start = time.monotonic()
    handle = stack.send(gx, gy)
    status, code, msg = stack.result(handle, budget + 15.0)
    took = time.monotonic() - start
    assert (status_name(status), code) == ("STATUS_ABORTED", na.TIMEOUT), msg
    assert msg.startswith("not reached within its budget of ")
    assert abs(float(msg.split()[-2]) - budget) < 0.3, (msg, budget)
    assert took >= budget - 0.5, (took, budget)
    # feedback at feedback_rate_hz, not at every decision (RATE)
    expected = PARAMS["feedback_rate_hz"] * budget
    assert 0.6 * expected <= len(handle.feedback) <= 1.2 * expected + 2, (len(handle.feedback), expected)
    n = len(stack.cmds)
    stack.lis.spin_for(0.5)
    assert all((c.linear.x, c.angular.z) == (0.0, 0.0) for _, c in stack.cmds[n + 2 :])  # the robot stopped


def test_stale_scan_aborts_the_goal(stack: Stack) -> None:
    handle = stack.send(*stack.unreachable_goal())
    stack.wait_feedback(handle)
    stack.sim.proc.send_signal(signal.SIGSTOP)  # the robot's driver hangs: no scan, no odometry
    try:
        status, code, msg = stack.result(handle, 10.0)
    finally:
        stack.sim.proc.send_signal(signal.SIGCONT)
    assert (status_name(status), code) == ("STATUS_ABORTED", na.STALE_INPUTS), msg
    assert msg.startswith("no scan for more than 0.5 s for "), msg
    # driving again afterwards: the inputs are back
    stack.lis.spin_for(0.5)
    status, code, msg = stack.result(stack.send(*stack.clear_goal()), 30.0)
    assert succeeded(status), (status_name(status), code, msg)


def navigate(stack: Stack, *args: str, action: bool = True) -> subprocess.Popen[str]:
    """`curinav navigate ...` on the stack's namespace; without ``action``, nav2_msgs is not on its path."""
    env = ros_env(DOMAIN_ID)
    for name, value in stack.env.items():
        added = value.split(os.pathsep)[0]
        kept = [p for p in env.get(name, "").split(os.pathsep) if p and p != added]
        env[name] = os.pathsep.join(([added] if action else []) + kept)
    cmd = [sys.executable, "-m", "curinav_ros.cli.main", "navigate", "--namespace", NS, *args]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(stack: Stack, proc: subprocess.Popen[str], timeout: float = 90.0) -> tuple[int, str, str]:
    deadline = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < deadline:
        stack.lis.spin_for(0.1)  # keeps the stack's odometry and scans current
    if proc.poll() is None:
        proc.kill()
    out, err = proc.communicate()
    return proc.returncode, getattr(proc, "seen", "") + out, err


def wait_output(stack: Stack, proc: subprocess.Popen[str], text: str, timeout: float = 30.0) -> bool:
    """Read ``proc``'s stdout as it comes (kept for ``finish``) until ``text`` is in it."""
    seen = getattr(proc, "seen", "")
    deadline = time.monotonic() + timeout
    while text not in seen and proc.poll() is None and time.monotonic() < deadline:
        stack.lis.spin_for(0.05)
        if select.select([proc.stdout], [], [], 0.05)[0]:
            seen += os.read(proc.stdout.fileno(), 65536).decode()
    proc.seen = seen  # type: ignore[attr-defined]
    return text in seen


def test_a_hold_and_driving_on_counts_as_one_recovery(stack: Stack) -> None:
    """number_of_recoveries: the robot held (here: no scan for longer than scan_timeout, 0.5 s,
    but less than action_stale_timeout, 1 s, which would abort) and then driving again is one."""
    handle = stack.send(*stack.unreachable_goal())  # runs until its budget or the cancel below
    stack.wait_feedback(handle)
    assert all(f.number_of_recoveries == 0 for f in handle.feedback)
    stack.sim.proc.send_signal(signal.SIGSTOP)  # the driver hangs for 0.8 s
    try:
        stack.lis.spin_for(0.8)
    finally:
        stack.sim.proc.send_signal(signal.SIGCONT)
    assert stack.lis.spin_until(lambda: handle.feedback[-1].number_of_recoveries == 1, 5.0), (
        [f.number_of_recoveries for f in handle.feedback], stack.policy.log()[-2000:]
    )
    stack.lis.spin_for(0.5)
    assert handle.feedback[-1].number_of_recoveries == 1  # one hold, one recovery
    future = handle.cancel_goal_async()
    assert stack.lis.spin_until(future.done, 10.0)
    status, _, msg = stack.result(handle, 10.0)
    assert status_name(status) == "STATUS_CANCELED", msg


def test_a_goal_in_the_map_frame_is_reached_through_tf(stack: Stack) -> None:
    """sim_node's /tf_static map -> odom (identity in simulation) moves the goal into odom."""
    gx, gy = stack.clear_goal()
    status, code, msg = stack.result(stack.send(gx, gy, "map"), 30.0)
    assert (status_name(status), code, msg) == ("STATUS_SUCCEEDED", na.NONE, "goal reached"), msg
    assert "in map, by TF)" in stack.policy.log()


def test_tf_that_goes_stale_aborts_the_goal_with_tf_error(stack: Stack) -> None:
    """A goal in a frame whose transform stops coming: once it is older than tf_stale_timeout
    (and action_stale_timeout), the goal ends with TF_ERROR and the robot is stopped."""
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    pub = stack.lis.node.create_publisher(TFMessage, "/tf", qos.ODOM)
    sending = {"on": True}

    def send_tf() -> None:
        if sending["on"]:
            t = TransformStamped()
            t.header.stamp = stack.lis.node.get_clock().now().to_msg()
            t.header.frame_id, t.child_frame_id = "world", "odom"
            t.transform.rotation.w = 1.0
            pub.publish(TFMessage(transforms=[t]))

    timer = stack.lis.node.create_timer(0.1, send_tf)
    try:
        assert stack.lis.spin_until(lambda: pub.get_subscription_count() >= 1, 10.0)
        stack.lis.spin_for(0.5)
        x, y = stack.unreachable_goal()
        handle = stack.send(x, y, "world")
        stack.wait_feedback(handle)
        sending["on"] = False  # the localization stops
        stopped = time.monotonic()
        status, code, msg = stack.result(handle, 15.0)
        took = time.monotonic() - stopped
    finally:
        stack.lis.node.destroy_timer(timer)
        stack.lis.node.destroy_publisher(pub)
    assert (status_name(status), code) == ("STATUS_ABORTED", na.TF_ERROR), msg
    assert msg.startswith("no transform world -> odom for "), msg
    assert took >= 1.0, took  # not before the transform was older than the timeouts (1 s)
    stack.lis.spin_for(0.5)
    assert (stack.cmds[-1][1].linear.x, stack.cmds[-1][1].angular.z) == (0.0, 0.0)


def test_navigate_command_through_the_action(stack: Stack) -> None:
    gx, gy = stack.clear_goal()
    # at once (each start is slow): a refused goal leaves the running one alone
    reached = navigate(stack, "--goal", f"{gx}", f"{gy}", "0.5")
    refused = navigate(stack, "--goal", "40", "0")
    code, out, err = finish(stack, reached)
    assert code == 0 and "reached: goal reached" in out, (code, out, err)
    code, out, err = finish(stack, refused)
    assert code == 1 and "aborted (INVALID_GOAL): the goal is " in err and "max_goal_distance" in err, err
    n = stack.policy.log().count("goal canceled: canceled by the client")
    # a goal that runs until Ctrl-C: its feedback line (which a short goal can finish before
    # the server's feedback publisher has discovered the new client, on a loaded machine)
    proc = navigate(stack, "--goal", *map(str, stack.unreachable_goal()))
    assert wait_output(stack, proc, " m to go"), (proc.poll(), getattr(proc, "seen", ""))
    proc.send_signal(signal.SIGINT)
    code, out, err = finish(stack, proc)
    assert code == 130 and "goal canceled" in err, (code, out, err)
    assert stack.policy.log().count("goal canceled: canceled by the client") == n + 1


def test_navigate_command_on_the_goal_topic_without_nav2_msgs(stack: Stack) -> None:
    gx, gy = stack.clear_goal()
    code, out, err = finish(
        stack, navigate(stack, "--goal", f"{gx}", f"{gy}", "--goal-topic", GOAL_TOPIC, action=False)
    )
    assert "nav2_msgs is not importable" in err and f"sending the goal on {GOAL_TOPIC}" in err, err
    assert code == 0 and "reached: " in out, (code, out, err)
