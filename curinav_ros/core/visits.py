"""The visit memory: where a robot has been in this episode, as a few numbers of its input.

A policy that only sees the present scan and a small recurrent state re-enters rooms and
dead ends it has already searched. The visit memory tells it, in the robot's own frame,
in which directions around it the episode's path has already run:

- a *trail* of crumbs, one dropped each time the robot has driven ``visit_spacing_m`` from
  the last one (the first where the episode starts), at most ``visit_capacity`` of them
  (the oldest are overwritten);
- ``visit_sectors`` equal sectors around the robot, sector 0 centred straight ahead and
  counted counter-clockwise (REP 103); a sector's value is the number of crumbs within
  ``visit_radius_m`` in it, divided by ``visit_saturation`` and clipped to 1. Crumbs
  closer than ``visit_spacing_m`` (where the robot stands) count in no sector.

It is still mapless: nothing is known before the episode, and the trail comes from the
robot's own poses only. On a robot those are its odometry (``nav_msgs/Odometry`` in the
odom frame, the frame the goal is given in): odometry drifts slowly, and the memory only
asks where the robot was a few metres from here. The settings live in
``ObservationConfig`` (``visit_*``, 0 sectors = off), which every checkpoint stores
with the rest of its simulator config, so a policy always gets the memory it was trained
with. The simulator (one memory per robot) and ``runtime.Navigator`` (policy_node,
replay, the library) both feed it through ``VisitMemory.observe``, once per observation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from curinav_ros.core.config import ObservationConfig


class VisitMemory:
    """The trails of ``robots`` robots and the sector values they give."""

    def __init__(self, config: ObservationConfig, robots: int = 1) -> None:
        if config.visit_sectors < 1:
            raise ValueError(f"visit_sectors must be >= 1 for a visit memory, got {config.visit_sectors}")
        self.config = config
        self.sectors = int(config.visit_sectors)
        self.crumbs = np.zeros((robots, int(config.visit_capacity), 2), dtype=np.float64)
        self.count = np.zeros(robots, dtype=np.int64)  # crumbs dropped this episode (may exceed capacity)

    def reset(self, robots: np.ndarray | list[int] | None = None) -> None:
        """Forget the trail of ``robots`` (all by default): a new episode starts."""
        if robots is None:
            self.count[:] = 0
        else:
            self.count[np.asarray(robots, dtype=np.int64)] = 0

    def observe(self, pose: np.ndarray, robots: np.ndarray | None = None) -> np.ndarray:
        """Drop a crumb where a robot has driven far enough, then its sector values:
        ``pose`` (n, 3) x, y, yaw of ``robots`` (n indices; None: all, in order).
        Returns float32 (n, visit_sectors)."""
        idx = np.arange(self.count.shape[0]) if robots is None else np.asarray(robots, dtype=np.int64)
        pose = np.ascontiguousarray(pose, dtype=np.float64).reshape(-1, 3)
        if pose.shape[0] != idx.shape[0]:
            raise ValueError(f"got {pose.shape[0]} poses for {idx.shape[0]} robots")
        c = self.config
        out = np.empty((idx.shape[0], self.sectors), dtype=np.float32)
        _observe_kernel(
            self.crumbs, self.count, idx, pose, float(c.visit_spacing_m), float(c.visit_radius_m),
            float(c.visit_saturation), out,
        )  # fmt: skip
        return out


def visit_memory(config: ObservationConfig, robots: int = 1) -> VisitMemory | None:
    """The visit memory an observation config asks for: None with visit_sectors 0 (off)."""
    return VisitMemory(config, robots) if config.visit_sectors > 0 else None


@njit(
    "void(float64[:, :, ::1], int64[::1], int64[::1], float64[:, ::1], float64, float64, float64, "
    "float32[:, ::1])",
    cache=True,
)
def _observe_kernel(crumbs, count, robots, pose, spacing, radius, saturation, out):  # pragma: no cover
    capacity = crumbs.shape[1]
    sectors = out.shape[1]
    width = 2.0 * np.pi / sectors
    for n in range(robots.shape[0]):
        i = robots[n]
        x, y, yaw = pose[n, 0], pose[n, 1], pose[n, 2]
        k = count[i]
        if k == 0:
            drop = True
        else:
            last = (k - 1) % capacity
            drop = np.hypot(x - crumbs[i, last, 0], y - crumbs[i, last, 1]) >= spacing
        if drop:
            crumbs[i, k % capacity, 0] = x
            crumbs[i, k % capacity, 1] = y
            count[i] = k + 1
        for s in range(sectors):
            out[n, s] = 0.0
        for j in range(min(count[i], capacity)):
            dx = crumbs[i, j, 0] - x
            dy = crumbs[i, j, 1] - y
            d = np.hypot(dx, dy)
            if d < spacing or d > radius:
                continue
            bearing = np.arctan2(dy, dx) - yaw
            s = int(np.floor(bearing / width + 0.5)) % sectors
            out[n, s] += 1.0
        for s in range(sectors):
            v = out[n, s] / saturation
            out[n, s] = 1.0 if v > 1.0 else v
