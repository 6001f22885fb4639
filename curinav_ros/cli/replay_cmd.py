"""`curinav replay`: a rosbag2 bag through policy_node's callbacks, offline (ros/replay.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "replay",
        help="what the policy would have commanded on a recorded bag",
        description="Reads a rosbag2 bag (a directory, or one .mcap / .db3 file; MCAP or sqlite3 "
        "storage; any LaserScan shape) and runs policy_node's own callbacks on its goal, odometry "
        "and scan messages, scan by scan (trigger scan, the bag's log time as the clock). Prints "
        "the agreement with the recorded commands (forward / left / right / stop, the first "
        "recorded command after each replayed one) and both action distributions. The replay's "
        "node joins no ROS graph: by default it is on a free DDS domain of its own with discovery "
        "off, never on domain 0 or $ROS_DOMAIN_ID, so a live robot never sees its publishers; "
        "--domain N puts it on domain N (localhost discovery).",
    )
    p.add_argument("bag", type=Path, help="rosbag2 bag directory or .mcap / .db3 file")
    p.add_argument("--model", default="", help="policy checkpoint (default: the bundled generalist policy)")
    p.add_argument("--scan-topic", default=None, help="LaserScan topic (default /scan)")
    p.add_argument("--odom-topic", default=None, help="Odometry topic (default /odom)")
    p.add_argument("--goal-topic", default=None, help="PoseStamped goal topic (default /goal_pose)")
    p.add_argument("--cmd-topic", default=None, help="recorded Twist[Stamped] commands (default /cmd_vel)")
    p.add_argument(
        "--goal", nargs=2, type=float, metavar=("X", "Y"), default=None,
        help="goal in the odometry frame, for bags without a goal topic (replaces the bag's goals)",
    )
    p.add_argument("--rate-hz", type=float, default=10.0, help="policy_node's rate_hz (default 10)")
    p.add_argument("--scan-timeout", type=float, default=0.5, help="policy_node's scan_timeout (default 0.5)")
    p.add_argument(
        "--domain", type=int, default=None, metavar="N",
        help="DDS domain (0..101) of the replay's node, discoverable on this machine (default: a "
        "private domain, discovery off: it joins nobody's graph)",
    )
    p.add_argument("-o", "--out", type=Path, default=None, help="PNG of the path and the disagreements")
    p.add_argument("--csv", type=Path, default=None, help="CSV: one row per replayed command")
    p.add_argument(
        "--verbose", action="store_true", help="also print policy_node's INFO lines (goals, arrivals)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import rclpy.logging

    from curinav_ros.ros.bag import BagError
    from curinav_ros.ros.policy_node import NAME
    from curinav_ros.ros.replay import plot_replay, replay_bag, write_csv

    level = rclpy.logging.get_logger_effective_level(NAME)
    if not args.verbose:  # the summary is the output; the node's warnings still show
        rclpy.logging.set_logger_level(NAME, rclpy.logging.LoggingSeverity.WARN)
    try:
        result = replay_bag(
            args.bag,
            model=args.model,
            scan_topic=args.scan_topic,
            odom_topic=args.odom_topic,
            goal_topic=args.goal_topic,
            cmd_topic=args.cmd_topic,
            goal=args.goal,
            params={"rate_hz": args.rate_hz, "scan_timeout": args.scan_timeout},
            domain=args.domain,
        )
    except BagError as exc:
        print(f"curinav replay: error: {exc}", file=sys.stderr)
        return 2
    finally:
        rclpy.logging.set_logger_level(NAME, level)
    print(result.summary())
    if args.out is not None:
        print(f"plot: {plot_replay(result, args.out)}")
    if args.csv is not None:
        print(f"commands: {write_csv(result, args.csv)}")
    return 0
