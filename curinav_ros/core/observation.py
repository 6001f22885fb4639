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
from numba import njit

from curinav_ros.core.world import wrap_angle, wrap_scalar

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

    Returns float32 (..., beams + 3). ``pose`` and ``goal`` broadcast against
    the leading shape of ``ranges``. One compiled loop does the work, for the
    simulator's batches and for a robot's single scan alike.
    """
    ranges = np.asarray(ranges, dtype=np.float64)
    lead, beams = ranges.shape[:-1], ranges.shape[-1]
    pose = np.asarray(pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    if pose.shape[:-1] != lead:
        pose = np.broadcast_to(pose, lead + pose.shape[-1:])
    if goal.shape[:-1] != lead:
        goal = np.broadcast_to(goal, lead + goal.shape[-1:])
    shape = lead + (beams + GOAL_FEATURES,)
    target = out
    if target is None or target.dtype != np.float32 or not target.flags.c_contiguous or target.shape != shape:
        target = np.empty(shape, dtype=np.float32)
    _observation_kernel(
        np.ascontiguousarray(ranges).reshape(-1, beams),
        np.ascontiguousarray(pose).reshape(-1, pose.shape[-1]),
        np.ascontiguousarray(goal).reshape(-1, goal.shape[-1]),
        float(max_range),
        target.reshape(-1, beams + GOAL_FEATURES),
    )
    if out is None:
        return target
    if target is not out:
        out[...] = target
    return out


# Compiled when this module is imported (explicit signature), not at the first
# call: a ROS policy node must not stall on its first scan after a goal.
@njit("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64, float32[:, ::1])", cache=True)
def _observation_kernel(ranges, pose, goal, max_range, out):  # pragma: no cover - compiled
    beams = ranges.shape[1]
    for b in range(ranges.shape[0]):
        for k in range(beams):
            r = ranges[b, k]
            if r < 0.0:  # clip to [0, max_range]; NaN stays NaN as with np.clip
                r = 0.0
            elif r > max_range:
                r = max_range
            out[b, k] = r / max_range
        dx = goal[b, 0] - pose[b, 0]
        dy = goal[b, 1] - pose[b, 1]
        bearing = wrap_scalar(np.arctan2(dy, dx) - pose[b, 2])
        out[b, beams] = np.hypot(dx, dy) / max_range
        out[b, beams + 1] = np.sin(bearing)
        out[b, beams + 2] = np.cos(bearing)


def make_observation_numpy(
    ranges: np.ndarray, pose: np.ndarray, goal: np.ndarray, max_range: float
) -> np.ndarray:
    """Plain-numpy statement of ``make_observation`` (the reference the tests compare to)."""
    ranges = np.asarray(ranges, dtype=np.float64)
    pose = np.asarray(pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    dx = goal[..., 0] - pose[..., 0]
    dy = goal[..., 1] - pose[..., 1]
    bearing = wrap_angle(np.arctan2(dy, dx) - pose[..., 2])
    beams = ranges.shape[-1]
    out = np.empty(ranges.shape[:-1] + (beams + GOAL_FEATURES,), dtype=np.float32)
    out[..., :beams] = np.clip(ranges, 0.0, max_range) / max_range
    out[..., beams] = np.hypot(dx, dy) / max_range
    out[..., beams + 1] = np.sin(bearing)
    out[..., beams + 2] = np.cos(bearing)
    return out
