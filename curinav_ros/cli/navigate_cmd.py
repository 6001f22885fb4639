"""`curinav navigate --goal X Y [YAW] --frame F`: send policy_node a goal and follow it.

Through the navigate_to_pose action when nav2_msgs is importable and the server answers
(feedback on one updating line, the result's code and message at the end; Ctrl-C cancels
the goal before exiting); otherwise on the goal topic, following the odometry until the
robot is within --tolerance (Ctrl-C then sends the robot's own position as the goal, which
stops it). Exit 0 when the goal is reached, 1 with the reason otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from curinav_ros.processes import StopRequest, exit_status


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "navigate",
        help="send policy_node a goal (navigate_to_pose action, or the goal topic) and follow it",
        description="Sends a goal to policy_node: through the navigate_to_pose action when nav2_msgs "
        "is importable and the server answers within --wait seconds, else on the goal topic. Prints "
        "the feedback on one updating line; exit 0 when the goal is reached, 1 with the reason when it "
        "is not. Ctrl-C cancels the goal (topic: sends the robot's own position as the goal) and "
        "exits. Uses $ROS_DOMAIN_ID.",
    )
    p.add_argument("--goal", nargs="+", type=float, required=True, metavar="V",
                   help="X Y [YAW]: the goal position (m) and optional heading (rad) in --frame")  # fmt: skip
    p.add_argument("--frame", default="odom", help="frame of the goal (map needs TF on the node)")
    p.add_argument("--namespace", default="", help="namespace of policy_node's topics and action")
    p.add_argument("--action-name", default="navigate_to_pose", help="the action's name")
    p.add_argument("--goal-topic", default="goal_pose", help="goal topic, without the action")
    p.add_argument("--odom-topic", default="odom", help="odometry, followed without the action")
    p.add_argument("--tolerance", type=float, default=0.2, help="without the action: reached within (m)")
    p.add_argument("--timeout", type=float, default=0.0, help="give up after this long (s; 0 = never)")
    p.add_argument("--wait", type=float, default=5.0, help="how long to look for the action server (s)")
    p.set_defaults(func=run)


def _goal_pose(args: argparse.Namespace) -> Any:
    from curinav_ros.ros import messages as m

    if len(args.goal) not in (2, 3):
        raise ValueError(f"--goal takes X Y [YAW], got {len(args.goal)} numbers")
    if not all(math.isfinite(v) for v in args.goal):
        raise ValueError(f"--goal {' '.join(map(str, args.goal))} is not finite")
    pose = m.make_goal(args.goal[0], args.goal[1], m.to_stamp(0.0), args.frame)
    if len(args.goal) == 3:
        qx, qy, qz, qw = m.quaternion_from_yaw(args.goal[2])
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = qx, qy, qz, qw
    return pose


def _line(text: str) -> None:
    sys.stdout.write("\r\033[K" + text)
    sys.stdout.flush()


def run(args: argparse.Namespace) -> int:
    from curinav_ros.ros.harness import Listener
    from curinav_ros.ros.navigate_action import CODES, load_action

    pose = _goal_pose(args)
    action, why = load_action()
    lis = Listener("curinav_navigate", namespace=args.namespace)
    try:
        if action is not None:
            from rclpy.action import ActionClient

            client = ActionClient(lis.node, action, args.action_name)
            if client.wait_for_server(timeout_sec=args.wait):
                return _by_action(lis, client, action, pose, args, CODES)
            why = f"no {args.action_name} action server answered within {args.wait:g} s"
        print(f"curinav navigate: {why}; sending the goal on {args.goal_topic}", file=sys.stderr)
        return _by_topic(lis, pose, args)
    finally:
        lis.close()


def _by_action(lis: Any, client: Any, action: Any, pose: Any, args: argparse.Namespace, codes: dict) -> int:
    from action_msgs.msg import GoalStatus

    goal = action.Goal()
    goal.pose = pose
    # A stop signal is noted and polled, not raised: raised inside rclpy's C++ (a message
    # converted on take) it came out as pybind11's "Unable to convert function return value".
    # Noted from before the goal is sent, so a Ctrl-C at any moment cancels the goal it sent.
    with StopRequest().installed() as stop:
        send = client.send_goal_async(goal, feedback_callback=lambda f: _line(_feedback_text(f.feedback)))
        if not lis.spin_until(send.done, 10.0) or not send.result().accepted:
            print("curinav navigate: the goal was not accepted", file=sys.stderr)
            return 1 if stop.signum is None else exit_status(stop.signum)
        handle = send.result()
        result = handle.get_result_async()
        deadline = time.monotonic() + args.timeout if args.timeout > 0 else math.inf
        while not result.done():
            lis.spin_until(lambda: result.done() or stop.signum is not None, 0.2)
            if stop.signum is not None:
                _cancel(lis, handle)
                print("\ncurinav navigate: goal canceled", file=sys.stderr)
                return exit_status(stop.signum)
            if time.monotonic() > deadline:
                _cancel(lis, handle)
                print(f"\ncurinav navigate: not reached within --timeout {args.timeout:g} s", file=sys.stderr)
                return 1
    res = result.result()
    print()
    code, msg = res.result.error_code, res.result.error_msg
    if res.status == GoalStatus.STATUS_SUCCEEDED:
        print(f"reached: {msg or 'goal reached'}")
        return 0
    names = {v: k for k, v in vars(GoalStatus).items() if k.startswith("STATUS_")}
    status = names.get(res.status, str(res.status)).removeprefix("STATUS_").lower()
    print(f"curinav navigate: {status} ({codes.get(code, code)}): {msg}", file=sys.stderr)
    return 1


def _cancel(lis: Any, handle: Any) -> None:
    future = handle.cancel_goal_async()
    lis.spin_until(future.done, 5.0)


def _feedback_text(fb: Any) -> str:
    t = fb.navigation_time.sec + fb.navigation_time.nanosec * 1e-9
    eta = fb.estimated_time_remaining.sec + fb.estimated_time_remaining.nanosec * 1e-9
    p = fb.current_pose.pose.position
    return (f"{t:6.1f} s  at ({p.x:.2f}, {p.y:.2f})  {fb.distance_remaining:.2f} m to go  "
            f"(>= {eta:.1f} s)  recoveries {fb.number_of_recoveries}")  # fmt: skip


def _by_topic(lis: Any, pose: Any, args: argparse.Namespace) -> int:
    from nav_msgs.msg import Odometry

    from curinav_ros.ros import messages as m
    from curinav_ros.ros import qos

    if args.frame != "odom":
        print(f"curinav navigate: without the action the arrival is checked in odom; the goal is in "
              f"{args.frame}, so only odom goals are followed", file=sys.stderr)  # fmt: skip
        return 1
    odoms = lis.record(Odometry, args.odom_topic, qos.SENSOR_READER)
    latched = lis.node.create_publisher(type(pose), args.goal_topic, qos.LATCHED)
    live = lis.node.create_publisher(type(pose), args.goal_topic, qos.GOAL_LIVE)
    if not lis.spin_until(lambda: bool(odoms), args.wait):
        print(f"curinav navigate: no odometry on {args.odom_topic} within {args.wait:g} s", file=sys.stderr)
        return 1
    lis.spin_for(0.5)  # the node's goal readers matched
    latched.publish(pose)
    live.publish(pose)
    start = time.monotonic()
    gx, gy = pose.pose.position.x, pose.pose.position.y
    with StopRequest().installed() as stop:  # polled, as in _by_action
        while stop.signum is None:
            lis.spin_until(lambda: stop.signum is not None, 0.2)
            x, y, _ = m.pose_from_odom(odoms[-1])
            distance = math.hypot(gx - x, gy - y)
            elapsed = time.monotonic() - start
            _line(f"{elapsed:6.1f} s  at ({x:.2f}, {y:.2f})  {distance:.2f} m to go")
            if distance <= args.tolerance:
                print(f"\nreached: {distance:.2f} m from the goal")
                return 0
            if args.timeout > 0 and elapsed > args.timeout:
                print(f"\ncurinav navigate: not reached within --timeout {args.timeout:g} s", file=sys.stderr)
                return 1
        x, y, _ = m.pose_from_odom(odoms[-1])
        here = m.make_goal(x, y, m.to_stamp(0.0), "odom")
        latched.publish(here)
        live.publish(here)
        lis.spin_for(0.3)
        print("\ncurinav navigate: stopped (the robot's own position sent as the goal)", file=sys.stderr)
        return exit_status(stop.signum)
