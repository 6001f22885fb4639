"""Simulator core: maps, world, laser, task, observation. Imports neither rclpy nor torch."""

from curinav_ros.core.config import (
    ConfigError,
    LaserConfig,
    RewardConfig,
    RobotConfig,
    SimConfig,
    TaskConfig,
)
from curinav_ros.core.maps import MapError, OccupancyMap, load_map, resolve_map_path
from curinav_ros.core.observation import make_observation, observation_size
from curinav_ros.core.sim import NavSim, StepResult
from curinav_ros.core.task import Episode, EpisodeSampler, compute_reward
from curinav_ros.core.world import ACTION_NAMES, FORWARD, NUM_ACTIONS, TURN_LEFT, TURN_RIGHT, World

__all__ = [
    "ACTION_NAMES",
    "FORWARD",
    "NUM_ACTIONS",
    "TURN_LEFT",
    "TURN_RIGHT",
    "ConfigError",
    "Episode",
    "EpisodeSampler",
    "LaserConfig",
    "MapError",
    "NavSim",
    "OccupancyMap",
    "RewardConfig",
    "RobotConfig",
    "SimConfig",
    "StepResult",
    "TaskConfig",
    "World",
    "compute_reward",
    "load_map",
    "make_observation",
    "observation_size",
    "resolve_map_path",
]
