"""curinav_ros: curiosity-driven mapless navigation (A3C + ICM) for ROS 2."""

__version__ = "0.1.0"

from curinav_ros import _moved

_moved.install()  # the old import paths of moved modules (DeprecationWarning)


def _register_gym() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:  # gymnasium is optional for the ROS nodes
        return
    if "CuriNav-v0" not in registry:
        register(id="CuriNav-v0", entry_point="curinav_ros.envs.gym_env:CuriNavEnv")


_register_gym()
