"""`ros2 launch curinav_ros demo.launch.py`: what `make demo` does, for ROS installs.

sim_node (lockstep, publishes /clock) and policy_node (acts on every scan,
use_sim_time) on Map1 with the bundled policy, plus the demo recorder, which
prints each episode's outcome and a summary, writes the trajectories PNG and
then ends the launch.

Arguments: map:=map1 model:=<ckpt.pt> episodes:=20 out:=demo_trajectories.png
"""

import sys

from launch.actions import DeclareLaunchArgument, EmitEvent, ExecuteProcess, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from launch import LaunchDescription


def generate_launch_description() -> LaunchDescription:
    map_name = LaunchConfiguration("map")
    model = LaunchConfiguration("model")
    episodes = LaunchConfiguration("episodes")
    out = LaunchConfiguration("out")
    monitor = ExecuteProcess(
        cmd=[
            sys.executable,
            "-m",
            "curinav_ros.ros.demo",
            "--monitor-only",
            "--map",
            map_name,
            "--episodes",
            episodes,
            "--out",
            out,
        ],
        output="screen",
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument("map", default_value="map1", description="bundled map or map_server YAML"),
            DeclareLaunchArgument("model", default_value="", description="checkpoint; empty = bundled"),
            DeclareLaunchArgument("episodes", default_value="20", description="episodes to record"),
            DeclareLaunchArgument("out", default_value="demo_trajectories.png", description="trajectory PNG"),
            monitor,
            Node(
                package="curinav_ros",
                executable="sim_node",
                parameters=[
                    {"map": ParameterValue(map_name, value_type=str), "mode": "lockstep", "rate_hz": 10.0}
                ],
                output="screen",
            ),
            Node(
                package="curinav_ros",
                executable="policy_node",
                parameters=[
                    {
                        "model": ParameterValue(model, value_type=str),  # '' = the bundled generalist policy
                        "trigger": "scan",
                        "rate_hz": 10.0,
                        "use_sim_time": True,
                    }
                ],
                output="screen",
            ),
            RegisterEventHandler(OnProcessExit(target_action=monitor, on_exit=[EmitEvent(event=Shutdown())])),
        ]
    )
