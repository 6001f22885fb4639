"""The test/demo harness builds --ros-args that rcl accepts, empty strings included."""

from rclpy.utilities import remove_ros_args

from curinav_ros.ros.harness import param_args


def test_param_args_parse_in_rcl_including_empty_string():
    args = ["node", "--ros-args", *param_args({"model": "", "rate_hz": 10.0, "stamped": True})]
    assert args[2:] == ["-p", "model:=''", "-p", "rate_hz:=10.0", "-p", "stamped:=true"]
    assert remove_ros_args(args) == ["node"]  # raises RCLInvalidROSArgsError on `model:=`
