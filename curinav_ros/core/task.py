"""The navigation task: start/goal sampling and the paper's extrinsic reward.

Sampling works on the occupancy grid inflated by the robot radius: a cell is
*clear* when the disc centred anywhere in it cannot touch a wall. Start and
goal are drawn from the same 4-connected component of clear cells, so a
collision-free path between them always exists (SPEC: Task).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from curinav_ros.core.config import RewardConfig, RobotConfig, TaskConfig
from curinav_ros.core.maps import MapError, OccupancyMap
from curinav_ros.core.world import wrap_angle, wrap_scalar


def clear_cells(grid: OccupancyMap, clearance: float) -> np.ndarray:
    """Bool grid: True where every point of the cell is > ``clearance`` from any wall.

    Walls are the occupied cells' squares, so the distance from a cell centre
    to an occupied cell at offset (di, dj) is known in closed form; a cell is
    clear when no occupied cell lies within ``clearance`` + half a cell diagonal.
    """
    res = grid.resolution
    reach = clearance + res * math.sqrt(0.5)  # whole cell, not only its centre
    n = int(math.ceil(reach / res)) + 1
    occ = np.pad(grid.occupied, n, constant_values=True)
    h, w = grid.occupied.shape
    blocked = np.zeros((h, w), dtype=bool)
    for di in range(-n, n + 1):
        gap_i = max(abs(di) - 0.5, 0.0)
        for dj in range(-n, n + 1):
            gap_j = max(abs(dj) - 0.5, 0.0)
            if math.hypot(gap_i, gap_j) * res <= reach:
                blocked |= occ[n + di : n + di + h, n + dj : n + dj + w]
    return ~blocked


@njit(cache=True)
def _label_components(mask):  # pragma: no cover - compiled
    """4-connected component labels of a bool grid (-1 for False cells)."""
    h, w = mask.shape
    labels = np.full((h, w), -1, dtype=np.int64)
    queue = np.empty(h * w, dtype=np.int64)
    count = 0
    for r0 in range(h):
        for c0 in range(w):
            if not mask[r0, c0] or labels[r0, c0] >= 0:
                continue
            labels[r0, c0] = count
            head = 0
            tail = 0
            queue[tail] = r0 * w + c0
            tail += 1
            while head < tail:
                cur = queue[head]
                head += 1
                r = cur // w
                c = cur % w
                for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    rr = r + dr
                    cc = c + dc
                    if 0 <= rr < h and 0 <= cc < w and mask[rr, cc] and labels[rr, cc] < 0:
                        labels[rr, cc] = count
                        queue[tail] = rr * w + cc
                        tail += 1
            count += 1
    return labels, count


@dataclass(frozen=True)
class Episode:
    x: float
    y: float
    heading: float
    goal_x: float
    goal_y: float


class EpisodeSampler:
    """Draws start poses and goals with a guaranteed collision-free path."""

    def __init__(self, grid: OccupancyMap, robot: RobotConfig, task: TaskConfig) -> None:
        self.map = grid
        self.task = task
        clear = clear_cells(grid, robot.radius + task.sample_margin)
        if not clear.any():
            raise MapError(
                f"{grid.source}: no free space wide enough for a robot of radius "
                f"{robot.radius} m (+{task.sample_margin} m margin)"
            )
        labels, _ = _label_components(clear)
        rows, cols = np.nonzero(clear)
        comp = labels[rows, cols]
        order = np.argsort(comp, kind="stable")
        self._rows = rows[order]
        self._cols = cols[order]
        self._comp = comp[order]
        # Cells of component k are _rows/_cols[_comp_start[k]:_comp_start[k+1]].
        self._comp_start = np.searchsorted(self._comp, np.arange(labels.max() + 2))
        self.labels = labels

    @property
    def num_clear_cells(self) -> int:
        return int(self._rows.shape[0])

    def _cell_point(self, rng: np.random.Generator, k: int) -> tuple[float, float]:
        # Uniform within the cell: every point of a clear cell is clear.
        jitter = rng.uniform(-0.5, 0.5, size=2)
        x, y = self.map.cell_centres(self._rows[k] + jitter[1], self._cols[k] + jitter[0])
        return float(x), float(y)

    def sample(self, rng: np.random.Generator) -> Episode:
        task = self.task
        for _ in range(task.max_sample_tries):
            k = int(rng.integers(self.num_clear_cells))
            sx, sy = self._cell_point(rng, k)
            c = self._comp[k]
            lo, hi = int(self._comp_start[c]), int(self._comp_start[c + 1])
            gx, gy = self._cell_point(rng, int(rng.integers(lo, hi)))
            if math.hypot(gx - sx, gy - sy) >= max(task.min_start_goal_distance, task.goal_radius):
                heading = float(rng.uniform(-math.pi, math.pi))
                return Episode(sx, sy, heading, gx, gy)
        raise MapError(
            f"{self.map.source}: no start/goal pair at least "
            f"{task.min_start_goal_distance} m apart found in {task.max_sample_tries} tries "
            "(the free space is too small)"
        )


@dataclass
class Reward:
    """Per-robot reward terms (SPEC: Extrinsic reward), arrays of shape (B,)."""

    total: np.ndarray  # R_e = r + lambda_p r_p + lambda_w r_w
    main: np.ndarray  # r: reach / collision / lambda_g * progress
    position: np.ndarray  # r_p (unweighted)
    orientation: np.ndarray  # r_w (unweighted), in [-pi, 0]
    reached: np.ndarray  # bool
    collided: np.ndarray  # bool


def compute_reward(
    cfg: RewardConfig,
    goal_radius: float,
    prev_xy: np.ndarray,
    new_xy: np.ndarray,
    heading: np.ndarray,
    goal_xy: np.ndarray,
    collided: np.ndarray,
) -> Reward:
    """Extrinsic reward of a step from ``prev_xy`` to ``new_xy`` (arrays (B, 2)).

    One compiled loop over the robots: at B = 1 a chain of ~20 numpy calls on
    1-element arrays cost more than the rest of a simulator step.
    """
    n = prev_xy.shape[0]
    total = np.empty(n)
    main = np.empty(n)
    position = np.empty(n)
    orientation = np.empty(n)
    reached = np.empty(n, dtype=np.bool_)
    _reward_kernel(
        np.asarray(prev_xy, dtype=np.float64),
        np.asarray(new_xy, dtype=np.float64),
        np.asarray(heading, dtype=np.float64),
        np.asarray(goal_xy, dtype=np.float64),
        np.asarray(collided, dtype=np.bool_),
        np.array([
            goal_radius, cfg.r_collision, cfg.r_reach, cfg.lambda_g,
            cfg.r_position, cfg.lambda_p, cfg.lambda_w,
        ]),
        total, main, position, orientation, reached,
    )
    return Reward(total, main, position, orientation, reached, np.asarray(collided, dtype=bool))


@njit(cache=True)
def _reward_kernel(
    prev_xy, new_xy, heading, goal_xy, collided, params, total, main, position, orientation, reached
):  # pragma: no cover - compiled
    goal_radius, r_collision, r_reach, lambda_g, r_position, lambda_p, lambda_w = (
        params[0], params[1], params[2], params[3], params[4], params[5], params[6],
    )
    for b in range(prev_xy.shape[0]):
        gx = goal_xy[b, 0]
        gy = goal_xy[b, 1]
        px = prev_xy[b, 0]
        py = prev_xy[b, 1]
        nx = new_xy[b, 0]
        ny = new_xy[b, 1]
        d_prev = np.hypot(gx - px, gy - py)
        d_new = np.hypot(gx - nx, gy - ny)
        hit = collided[b]
        reach = (d_new <= goal_radius) and not hit  # a collision ends the episode first
        if hit:
            m = r_collision
        elif reach:
            m = r_reach
        else:
            m = lambda_g * (d_prev - d_new)
        p = r_position if (nx == px and ny == py) else 0.0
        bearing = np.arctan2(gy - ny, gx - nx)
        o = -abs(wrap_scalar(bearing - heading[b]))
        reached[b] = reach
        main[b] = m
        position[b] = p
        orientation[b] = o
        total[b] = m + lambda_p * p + lambda_w * o


def compute_reward_numpy(
    cfg: RewardConfig,
    goal_radius: float,
    prev_xy: np.ndarray,
    new_xy: np.ndarray,
    heading: np.ndarray,
    goal_xy: np.ndarray,
    collided: np.ndarray,
) -> Reward:
    """Plain-numpy statement of ``compute_reward`` (the reference the tests compare to)."""
    d_prev = np.hypot(goal_xy[:, 0] - prev_xy[:, 0], goal_xy[:, 1] - prev_xy[:, 1])
    d_new = np.hypot(goal_xy[:, 0] - new_xy[:, 0], goal_xy[:, 1] - new_xy[:, 1])
    reached = (d_new <= goal_radius) & ~collided  # a collision ends the episode first
    main = np.where(
        collided, cfg.r_collision, np.where(reached, cfg.r_reach, cfg.lambda_g * (d_prev - d_new))
    )
    still = np.all(new_xy == prev_xy, axis=1)
    position = np.where(still, cfg.r_position, 0.0)
    bearing = np.arctan2(goal_xy[:, 1] - new_xy[:, 1], goal_xy[:, 0] - new_xy[:, 0])
    orientation = -np.abs(wrap_angle(bearing - heading))
    total = main + cfg.lambda_p * position + cfg.lambda_w * orientation
    return Reward(total, main, position, orientation, reached, collided)
