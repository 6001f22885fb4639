"""The policy input, computed the same way in the simulator and on a robot.

``make_observation`` maps (laser ranges, robot pose, goal) to the vector the
networks read. It holds no simulator state: the ROS policy node calls it on
real LaserScans (after adapting them to the model's beams).

Layout (SPEC: Observation, with map-independent scaling):
``[ranges / max_range (num_beams), goal_distance / max_range, sin(theta), cos(theta)]``
where theta is the goal bearing in the robot frame.
"""

from __future__ import annotations

import numpy as np

from curinav_ros.core.world import wrap_angle

GOAL_FEATURES = 3  # distance, sin(bearing), cos(bearing)


def observation_size(num_beams: int) -> int:
    return num_beams + GOAL_FEATURES


def make_observation(
    ranges: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    max_range: float,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Observation(s) from ranges (..., beams), pose (..., 3: x, y, yaw), goal (..., 2).

    Returns float32 (..., beams + 3).
    """
    ranges = np.asarray(ranges, dtype=np.float64)
    pose = np.asarray(pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    dx = goal[..., 0] - pose[..., 0]
    dy = goal[..., 1] - pose[..., 1]
    bearing = wrap_angle(np.arctan2(dy, dx) - pose[..., 2])
    beams = ranges.shape[-1]
    if out is None:
        out = np.empty(ranges.shape[:-1] + (beams + GOAL_FEATURES,), dtype=np.float32)
    out[..., :beams] = np.clip(ranges, 0.0, max_range) / max_range
    out[..., beams] = np.hypot(dx, dy) / max_range
    out[..., beams + 1] = np.sin(bearing)
    out[..., beams + 2] = np.cos(bearing)
    return out
