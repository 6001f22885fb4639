"""The policy input, computed the same way in the simulator and on a robot.

``make_observation`` maps (laser ranges, robot pose, goal) to the vector the
networks read. It holds no simulator state: the ROS policy node calls it on
real LaserScans (after adapting them to the model's beams).

Layout (SPEC: Observation, with map-independent scaling):
``[ranges / max_range (num_beams), visits (visit_sectors), f(goal_distance), sin(theta), cos(theta)]``
where the visit memory's sector values (``core/visits.py``: where the robot
has been this episode, from its odometry) are there only with
``ObservationConfig.visit_sectors`` > 0 (0 by default, the paper's
observation), theta is the goal bearing in the robot frame and f the
goal-distance encoding of ``ObservationConfig.goal_encoding`` (stored in every checkpoint
with the rest of the simulator config, so a policy is always fed the encoding
it was trained with):

- ``"linear"`` (the default, the paper's scaling and that of the bundled Map1
  policy): f(d) = d / max_range. On the paper's maps every goal is within
  about 6 m; beyond the laser's 7 m range the value keeps growing linearly
  into a part of the input space a policy trained on small maps never saw.
- ``"log"`` (for long goals): f(d) = log(1 + d / s) / log(1 + max_range / s)
  with s = ``goal_distance_scale`` (1 m by default). Like "linear" it is 0 at
  the goal and 1 at the laser's range, but it stays informative beyond it
  while growing slowly (s = 1 m, 7 m range: 1.33 at 15 m, 1.65 at 30 m, 1.89
  at 50 m, so goals across a 100 m building stay within the scale the
  network's inputs have), and it resolves the last metres finer (slope 0.48
  per metre at the goal against 0.14 for "linear"), where the stop decision
  is made. Every distance maps to a different value (strictly increasing).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from curinav_ros.core.config import GOAL_ENCODINGS, ObservationConfig
from curinav_ros.core.world import wrap_angle, wrap_scalar

GOAL_FEATURES = 3  # distance, sin(bearing), cos(bearing)
_DEFAULT_ENCODING = ObservationConfig()


def _encoding_args(encoding: ObservationConfig | None) -> tuple[int, float]:
    enc = encoding or _DEFAULT_ENCODING
    if enc.goal_encoding not in GOAL_ENCODINGS:
        raise ValueError(f"goal_encoding {enc.goal_encoding!r} is not one of {', '.join(GOAL_ENCODINGS)}")
    return GOAL_ENCODINGS.index(enc.goal_encoding), float(enc.goal_distance_scale)


def encode_goal_distance(
    distance: np.ndarray | float, max_range: float, encoding: ObservationConfig | None = None
) -> np.ndarray:
    """The goal-distance feature f(d) of the observation (see the module docstring)."""
    mode, scale = _encoding_args(encoding)
    d = np.asarray(distance, dtype=np.float64)
    if mode == 0:
        return d / max_range
    return np.log1p(d / scale) / np.log1p(max_range / scale)


def observation_size(num_beams: int, visit_sectors: int = 0) -> int:
    return num_beams + visit_sectors + GOAL_FEATURES


def make_observation(
    ranges: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    max_range: float,
    out: np.ndarray | None = None,
    encoding: ObservationConfig | None = None,
    visits: np.ndarray | None = None,
) -> np.ndarray:
    """Observation(s) from ranges (..., beams), pose (..., 3: x, y, yaw), goal (..., 2)
    and, with the visit memory, its sector values ``visits`` (..., sectors).

    Returns float32 (..., beams + sectors + 3). ``pose`` and ``goal`` broadcast against
    the leading shape of ``ranges``. ``encoding`` is the policy's
    ``SimConfig.observation`` (None: the default, "linear"). One compiled loop
    does the work, for the simulator's batches and for a robot's single scan alike.
    """
    mode, scale = _encoding_args(encoding)
    ranges = np.asarray(ranges, dtype=np.float64)
    lead, beams = ranges.shape[:-1], ranges.shape[-1]
    pose = np.asarray(pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    if pose.shape[:-1] != lead:
        pose = np.broadcast_to(pose, lead + pose.shape[-1:])
    if goal.shape[:-1] != lead:
        goal = np.broadcast_to(goal, lead + goal.shape[-1:])
    sectors = 0 if visits is None else int(np.shape(visits)[-1])
    wanted = (encoding or _DEFAULT_ENCODING).visit_sectors
    if sectors != wanted:
        raise ValueError(f"the observation has visit_sectors {wanted}, got {sectors} visit values")
    size = beams + sectors + GOAL_FEATURES
    shape = lead + (size,)
    target = out
    if target is None or target.dtype != np.float32 or not target.flags.c_contiguous or target.shape != shape:
        target = np.empty(shape, dtype=np.float32)
    _observation_kernel(
        np.ascontiguousarray(ranges).reshape(-1, beams),
        np.ascontiguousarray(pose).reshape(-1, pose.shape[-1]),
        np.ascontiguousarray(goal).reshape(-1, goal.shape[-1]),
        float(max_range),
        mode,
        scale,
        beams + sectors,
        target.reshape(-1, size),
    )
    if sectors:
        target[..., beams : beams + sectors] = np.broadcast_to(visits, lead + (sectors,))
    if out is None:
        return target
    if target is not out:
        out[...] = target
    return out


# Compiled when this module is imported (explicit signature), not at the first
# call: a ROS policy node must not stall on its first scan after a goal.
@njit(
    "void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64, int64, float64, int64, "
    "float32[:, ::1])",
    cache=True,
)
def _observation_kernel(ranges, pose, goal, max_range, mode, scale, goal_at, out):  # pragma: no cover
    beams = ranges.shape[1]
    log_norm = np.log1p(max_range / scale)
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
        d = np.hypot(dx, dy)
        if mode == 0:
            out[b, goal_at] = d / max_range
        else:
            out[b, goal_at] = np.log1p(d / scale) / log_norm
        out[b, goal_at + 1] = np.sin(bearing)
        out[b, goal_at + 2] = np.cos(bearing)


def make_observation_numpy(
    ranges: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    max_range: float,
    encoding: ObservationConfig | None = None,
    visits: np.ndarray | None = None,
) -> np.ndarray:
    """Plain-numpy statement of ``make_observation`` (the reference the tests compare to)."""
    ranges = np.asarray(ranges, dtype=np.float64)
    pose = np.asarray(pose, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    dx = goal[..., 0] - pose[..., 0]
    dy = goal[..., 1] - pose[..., 1]
    bearing = wrap_angle(np.arctan2(dy, dx) - pose[..., 2])
    lead = ranges.shape[:-1]
    parts = [np.clip(ranges, 0.0, max_range) / max_range]
    if visits is not None:
        visits = np.asarray(visits, dtype=np.float64)
        parts.append(np.broadcast_to(visits, lead + visits.shape[-1:]))
    distance = encode_goal_distance(np.hypot(dx, dy), max_range, encoding)
    goal_part = np.stack([distance, np.sin(bearing), np.cos(bearing)], axis=-1)
    parts.append(np.broadcast_to(goal_part, lead + (GOAL_FEATURES,)))
    out = np.concatenate(parts, axis=-1).astype(np.float32)
    return out
