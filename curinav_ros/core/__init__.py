"""Simulator core: maps, world, laser, task, observation. Imports neither rclpy nor torch."""

from curinav_ros.core.config import (
    ConfigError,
    LaserConfig,
    ObservationConfig,
    RewardConfig,
    RobotConfig,
    SimConfig,
    TaskConfig,
)
from curinav_ros.core.floorplan import FAMILIES as FLOORPLAN_FAMILIES
from curinav_ros.core.floorplan import generate_floorplan
from curinav_ros.core.mapcheck import check_map
from curinav_ros.core.maps import MapError, OccupancyMap, load_map, resolve_map_path, save_map
from curinav_ros.core.observation import make_observation, observation_size
from curinav_ros.core.sim import NavSim, PreparedMap, StepResult, prepare_map
from curinav_ros.core.task import Episode, EpisodeSampler, compute_reward
from curinav_ros.core.world import ACTION_NAMES, FORWARD, NUM_ACTIONS, TURN_LEFT, TURN_RIGHT, World

__all__ = [
    "ACTION_NAMES",
    "FORWARD",
    "NUM_ACTIONS",
    "TURN_LEFT",
    "TURN_RIGHT",
    "FLOORPLAN_FAMILIES",
    "ConfigError",
    "Episode",
    "EpisodeSampler",
    "LaserConfig",
    "MapError",
    "NavSim",
    "OccupancyMap",
    "ObservationConfig",
    "PreparedMap",
    "RewardConfig",
    "RobotConfig",
    "SimConfig",
    "StepResult",
    "TaskConfig",
    "World",
    "check_map",
    "compute_reward",
    "generate_floorplan",
    "load_map",
    "make_observation",
    "observation_size",
    "prepare_map",
    "resolve_map_path",
    "save_map",
]
