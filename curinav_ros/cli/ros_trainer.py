"""`ros2 run curinav_ros trainer ...` = `curinav train ...` (the A3C + ICM workers).

Training needs no ROS graph: the workers run the simulator core directly. ROS
arguments (``--ros-args ...``), if any, are dropped.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in args:
        from rclpy.utilities import remove_ros_args

        args = remove_ros_args(["trainer", *args])[1:]
    from curinav_ros.cli.main import main as curinav_main

    return curinav_main(["train", *args])


if __name__ == "__main__":
    raise SystemExit(main())
