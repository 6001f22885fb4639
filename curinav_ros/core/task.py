"""The navigation task: start/goal sampling and the paper's extrinsic reward.

Sampling works on the occupancy grid inflated by the robot radius: a cell is
*clear* when the disc centred anywhere in it cannot touch a wall. Start and
goal are drawn from the same 4-connected component of clear cells, so a
collision-free path between them always exists (SPEC: Task).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from curinav_ros.core.config import RewardConfig, RobotConfig, TaskConfig
from curinav_ros.core.maps import MapError, OccupancyMap
from curinav_ros.core.world import wrap_angle, wrap_scalar

# Cell size (m) of the distance fields of the geodesic-range draw: a speed knob, not a
# method parameter. At <= 0.12 m two cells that touch cannot hold clear cells on both
# sides of a wall (those are >= 2 x (radius + margin) apart), so no field leaks through one.
GOAL_FIELD_CELL = 0.1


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
    # Geodesic start-goal distance (m) when known (drawn by geodesic range, or
    # computed for a distance-scaled step cap); not part of equality.
    geodesic: float | None = field(default=None, compare=False)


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
        self.clear = clear
        # The geodesic range (m) episodes are drawn in; (0, 0) = no range (the paper's
        # draw). A training curriculum narrows and widens it with ``set_goal_distance_range``.
        self.goal_distance_range = (task.goal_distance_min, task.goal_distance_max)
        self.range_misses = 0  # draws that found no pair in range and took the nearest
        # Goal sources of the range draw: clear cells drawn once per map from a fixed seed.
        n_src = min(task.goal_sources, self.num_clear_cells)
        self._source_cells = np.random.default_rng(0).choice(self.num_clear_cells, n_src, replace=False)
        self._fields: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._coarse_grid: tuple[int, np.ndarray] | None = None

    def set_goal_distance_range(self, lo: float, hi: float) -> None:
        """Draw later episodes with a geodesic start-goal distance in [lo, hi] m (hi 0: no range)."""
        if not (0.0 <= lo and (hi == 0.0 and lo == 0.0 or hi > lo)):
            raise ValueError(f"goal distance range [{lo!r}, {hi!r}] m: need 0 <= lo < hi, or (0, 0)")
        self.goal_distance_range = (float(lo), float(hi))

    def geodesic_distance(self, x0: float, y0: float, x1: float, y1: float) -> float:
        """Shortest collision-free path length (m) from (x0, y0) to (x1, y1) on this
        sampler's grid (the clear cells it draws episodes from); see ``geodesic_distance``."""
        return geodesic_distance(self.clear, self.map, x0, y0, x1, y1)

    @property
    def num_goal_sources(self) -> int:
        """Fixed clear cells of the geodesic-range draw (``goal_field(j)``, j below this)."""
        return int(self._source_cells.shape[0])

    @property
    def num_clear_cells(self) -> int:
        return int(self._rows.shape[0])

    def _cell_point(self, rng: np.random.Generator, k: int) -> tuple[float, float]:
        # Uniform within the cell: every point of a clear cell is clear.
        jitter = rng.uniform(-0.5, 0.5, size=2)
        x, y = self.map.cell_centres(self._rows[k] + jitter[1], self._cols[k] + jitter[0])
        return float(x), float(y)

    def sample(self, rng: np.random.Generator) -> Episode:
        """A start pose and goal in one free region; by geodesic distance when a range is set."""
        if self.goal_distance_range[1] > 0.0:
            return self._sample_in_range(rng, *self.goal_distance_range)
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

    def _coarse(self) -> tuple[int, np.ndarray]:
        """The clear cells pooled into cells of about ``GOAL_FIELD_CELL`` m (a coarse cell is
        clear when any of its cells is): (pooling factor, coarse grid)."""
        if self._coarse_grid is None:
            f = max(1, int(round(GOAL_FIELD_CELL / self.map.resolution)))
            h, w = self.clear.shape
            hp, wp = -(-h // f) * f, -(-w // f) * f
            padded = np.zeros((hp, wp), dtype=bool)
            padded[:h, :w] = self.clear
            self._coarse_grid = (f, padded.reshape(hp // f, f, wp // f, f).any(axis=(1, 3)))
        return self._coarse_grid

    def goal_field(self, j: int) -> tuple[int, np.ndarray, np.ndarray]:
        """Goal source j (a clear cell, the same for every run on this map), the clear cells
        its distance field reaches within ``task.goal_distance_max`` (all when that is 0;
        indices, int32) sorted by their distance from it, and those distances (m, float32,
        ascending); computed on first use, and ``prepare_goal_fields`` computes them all ahead."""
        if j not in self._fields:
            f, coarse = self._coarse()
            k = int(self._source_cells[j])
            cell = f * self.map.resolution
            # The field reaches as far as task.goal_distance_max (no draw asks for more;
            # on a 100 m map it keeps both the time and the memory of a field small).
            limit = self.task.goal_distance_max / cell + 2.0 if self.task.goal_distance_max > 0 else np.inf
            d = _distance_field(coarse, int(self._rows[k]) // f, int(self._cols[k]) // f, _MOVES, limit)
            per_cell = d[self._rows // f, self._cols // f] * np.float32(cell)
            reached = np.flatnonzero(np.isfinite(per_cell) & (self._comp == self._comp[k]))
            order = reached[np.argsort(per_cell[reached], kind="stable")].astype(np.int32)
            self._fields[j] = (order, per_cell[order])
        order, dists = self._fields[j]
        return int(self._source_cells[j]), order, dists

    def prepare_goal_fields(self) -> None:
        """Compute every goal source's distance field now (off the training hot path)."""
        for j in range(self._source_cells.shape[0]):
            self.goal_field(j)

    def _sample_in_range(self, rng: np.random.Generator, lo: float, hi: float) -> Episode:
        """One end is one of ``task.goal_sources`` fixed clear cells of the map (drawn once
        per map), the other uniform over the clear cells whose distance to it is in
        [lo, hi]; which end is the goal is drawn too. The distance is the straight line
        when the segment is clear, else the source's distance field (16 directions over
        cells of about 0.1 m: a few % above the true geodesic). After ``max_sample_tries``
        misses the pair nearest to the range is taken (``range_misses`` counts those), so a
        map smaller than the range still trains."""
        task = self.task
        sep = max(task.min_start_goal_distance, task.goal_radius)
        best: Episode | None = None
        best_gap = math.inf
        for _ in range(task.max_sample_tries):
            j = int(rng.integers(self._source_cells.shape[0]))
            src, order, dists = self.goal_field(j)
            if order.size == 0:
                continue
            a = int(np.searchsorted(dists, lo, side="left"))
            b = int(np.searchsorted(dists, hi, side="right"))
            i = int(rng.integers(a, b)) if b > a else int(rng.integers(order.size))
            k, d = int(order[i]), float(dists[i])
            ax, ay = self._cell_point(rng, src)
            bx, by = self._cell_point(rng, k)
            euclid = math.hypot(bx - ax, by - ay)
            if euclid < sep:
                continue
            if segment_is_clear(self.clear, self.map, ax, ay, bx, by):
                d = euclid
            d = max(d, euclid)
            heading = float(rng.uniform(-math.pi, math.pi))
            if rng.random() < 0.5:
                ep = Episode(ax, ay, heading, bx, by, d)
            else:
                ep = Episode(bx, by, heading, ax, ay, d)
            if lo <= d <= hi:
                return ep
            gap = lo - d if d < lo else d - hi
            if gap < best_gap:
                best, best_gap = ep, gap
        if best is None:
            raise MapError(
                f"{self.map.source}: no start/goal pair found in {task.max_sample_tries} tries "
                f"for the goal distance range {lo:g}-{hi:g} m"
            )
        self.range_misses += 1
        return best


# Moves of the geodesic grid search: 8 neighbours plus the 8 knight moves (16 directions:
# a grid path close to the true one, which pulling it tight then straightens).
_MOVES = np.array(
    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
     (2, 1), (2, -1), (-2, 1), (-2, -1), (1, 2), (1, -2), (-1, 2), (-1, -2)],
    dtype=np.int64,
)


def _point_cell(grid: OccupancyMap, x: float, y: float) -> tuple[int, int]:
    col = int(math.floor((x - grid.origin[0]) / grid.resolution))
    row = int(math.floor((y - grid.origin[1]) / grid.resolution))
    return row, col


def _nearest_clear(clear: np.ndarray, row: int, col: int, reach: int) -> tuple[int, int] | None:
    """The clear cell nearest to (row, col) within ``reach`` cells (itself if clear)."""
    h, w = clear.shape
    if 0 <= row < h and 0 <= col < w and clear[row, col]:
        return row, col
    r0, r1 = max(row - reach, 0), min(row + reach + 1, h)
    c0, c1 = max(col - reach, 0), min(col + reach + 1, w)
    if r0 >= r1 or c0 >= c1:
        return None
    rr, cc = np.nonzero(clear[r0:r1, c0:c1])
    if rr.size == 0:
        return None
    k = int(np.argmin((rr + r0 - row) ** 2 + (cc + c0 - col) ** 2))
    return int(rr[k] + r0), int(cc[k] + c0)


def segment_is_clear(
    clear: np.ndarray, grid: OccupancyMap, x0: float, y0: float, x1: float, y1: float
) -> bool:
    """True when every cell the segment passes through (sampled at 1/4 cell) is clear."""
    c0 = (x0 - grid.origin[0]) / grid.resolution
    r0 = (y0 - grid.origin[1]) / grid.resolution
    c1 = (x1 - grid.origin[0]) / grid.resolution
    r1 = (y1 - grid.origin[1]) / grid.resolution
    return bool(_visible(clear, r0, c0, r1, c1))


def geodesic_distance(
    clear: np.ndarray, grid: OccupancyMap, x0: float, y0: float, x1: float, y1: float
) -> float:
    """Geodesic distance (m) between two points over the ``clear`` cells of ``grid``
    (the grid ``EpisodeSampler`` draws from: cells where the robot disc touches no wall).

    - the straight line when the segment crosses clear cells only (exact);
    - else an A* search over the clear cells (16 directions, no corner cutting) from the
      start's cell to the goal's, its path then pulled tight (each vertex joined to the
      farthest later one in straight sight), so the result is the length of a real
      collision-free polyline from start to goal: close above the true geodesic, never
      below the straight line;
    - an end point outside the clear cells is moved to the nearest clear cell within
      0.1 m; ``nan`` when there is none or the goal cannot be reached.
    """
    euclid = math.hypot(x1 - x0, y1 - y0)
    if segment_is_clear(clear, grid, x0, y0, x1, y1):
        return euclid
    reach = int(math.ceil(0.1 / grid.resolution))
    a = _nearest_clear(clear, *_point_cell(grid, x0, y0), reach)
    b = _nearest_clear(clear, *_point_cell(grid, x1, y1), reach)
    if a is None or b is None:
        return math.nan
    res = grid.resolution
    start = ((x0 - grid.origin[0]) / res, (y0 - grid.origin[1]) / res)  # (col, row) in cells
    goal = ((x1 - grid.origin[0]) / res, (y1 - grid.origin[1]) / res)
    cells = _astar_pulled(clear, a[0], a[1], b[0], b[1], start[1], start[0], goal[1], goal[0], _MOVES)
    if not math.isfinite(cells):
        return math.nan
    return max(cells * res, euclid)


@njit(cache=True)
def _visible(clear, r0, c0, r1, c1):  # pragma: no cover - compiled
    """Segment between (row, col) points in cell units (cell k spans [k, k+1)) crosses
    clear cells only, sampled at 1/4 cell."""
    h, w = clear.shape
    n = max(int(np.ceil(4.0 * np.hypot(r1 - r0, c1 - c0))), 1)
    for k in range(n + 1):
        t = k / n
        r = int(np.floor(r0 + t * (r1 - r0)))
        c = int(np.floor(c0 + t * (c1 - c0)))
        if r < 0 or r >= h or c < 0 or c >= w or not clear[r, c]:
            return False
    return True


@njit(cache=True, nogil=True)
def _move_ok(clear, r, c, dr, dc):  # pragma: no cover - compiled
    """A grid move of the path searches from (r, c) by (dr, dc): it lands on a clear
    cell of the grid and cuts no corner (the cells it passes through are clear too)."""
    h, w = clear.shape
    rr = r + dr
    cc = c + dc
    if rr < 0 or rr >= h or cc < 0 or cc >= w or not clear[rr, cc]:
        return False
    if abs(dr) + abs(dc) == 2 and not (clear[r + dr, c] and clear[r, c + dc]):
        return False
    if abs(dr) == 2 and not (clear[r + dr // 2, c] and clear[r + dr // 2, c + dc]):
        return False
    if abs(dc) == 2 and not (clear[r, c + dc // 2] and clear[r + dr, c + dc // 2]):
        return False
    return True


@njit(cache=True)
def _astar_pulled(clear, r0, c0, r1, c1, pr0, pc0, pr1, pc1, moves):  # pragma: no cover - compiled
    """Length in cells of the pulled-tight A* path from point (pr0, pc0) via cells
    (r0, c0) ... (r1, c1) to point (pr1, pc1); inf if unreachable."""
    h, w = clear.shape
    inf = np.inf
    dist = np.full(h * w, inf)
    parent = np.full(h * w, -1, dtype=np.int64)
    done = np.zeros(h * w, dtype=np.bool_)
    step = np.empty(moves.shape[0])
    for k in range(moves.shape[0]):
        step[k] = np.hypot(moves[k, 0], moves[k, 1])
    start = r0 * w + c0
    goal = r1 * w + c1
    dist[start] = 0.0
    heap = [(np.hypot(r1 - r0, c1 - c0), start)]
    found = False
    while heap:
        _, cur = heapq.heappop(heap)
        if done[cur]:
            continue
        if cur == goal:
            found = True
            break
        done[cur] = True
        r = cur // w
        c = cur % w
        for k in range(moves.shape[0]):
            dr = moves[k, 0]
            dc = moves[k, 1]
            if not _move_ok(clear, r, c, dr, dc):
                continue
            rr = r + dr
            cc = c + dc
            nxt = rr * w + cc
            if done[nxt]:
                continue
            d = dist[cur] + step[k]
            if d < dist[nxt]:
                dist[nxt] = d
                parent[nxt] = cur
                heapq.heappush(heap, (d + np.hypot(r1 - rr, c1 - cc), nxt))
    if not found:
        return inf
    # The polyline: start point, the path's cell centres, goal point (row, col in cell units).
    count = 1
    cur = goal
    while cur != start:
        cur = parent[cur]
        count += 1
    pts = np.empty((count + 2, 2))
    pts[0, 0] = pr0
    pts[0, 1] = pc0
    pts[count + 1, 0] = pr1
    pts[count + 1, 1] = pc1
    cur = goal
    for k in range(count, 0, -1):
        pts[k, 0] = cur // w + 0.5
        pts[k, 1] = cur % w + 0.5
        cur = parent[cur]
    # Pull tight: from each anchor jump to the farthest later point still in straight sight
    # (consecutive points always are: the search moved between clear cells).
    n = pts.shape[0]
    length = 0.0
    i = 0
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not _visible(clear, pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1]):
            j -= 1
        length += np.hypot(pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1])
        i = j
    return length


@njit(cache=True, nogil=True)
def _distance_field(clear, r0, c0, moves, limit):  # pragma: no cover - compiled
    """Grid path length (cells) from cell (r0, c0) to every clear cell (16 directions, no
    corner cutting, as ``_astar_pulled``), float32, inf where unreached or beyond ``limit``.
    Dijkstra with a binary heap in flat arrays (lazy deletion)."""
    h, w = clear.shape
    dist = np.full(h * w, np.inf, dtype=np.float32)
    done = np.zeros(h * w, dtype=np.bool_)
    nm = moves.shape[0]
    step = np.empty(nm)
    for k in range(nm):
        step[k] = np.hypot(moves[k, 0], moves[k, 1])
    cap = 1024
    hkey = np.empty(cap)
    hval = np.empty(cap, dtype=np.int64)
    size = 0
    start = r0 * w + c0
    dist[start] = 0.0
    hkey[0] = 0.0
    hval[0] = start
    size = 1
    while size > 0:
        d0 = hkey[0]
        cur = hval[0]
        size -= 1
        if size > 0:  # move the last item to the root and sift it down
            key = hkey[size]
            val = hval[size]
            i = 0
            while True:
                child = 2 * i + 1
                if child >= size:
                    break
                if child + 1 < size and hkey[child + 1] < hkey[child]:
                    child += 1
                if hkey[child] >= key:
                    break
                hkey[i] = hkey[child]
                hval[i] = hval[child]
                i = child
            hkey[i] = key
            hval[i] = val
        if done[cur]:
            continue
        done[cur] = True
        r = cur // w
        c = cur % w
        for k in range(nm):
            dr = moves[k, 0]
            dc = moves[k, 1]
            if not _move_ok(clear, r, c, dr, dc):
                continue
            rr = r + dr
            cc = c + dc
            nxt = rr * w + cc
            if done[nxt]:
                continue
            d = d0 + step[k]
            if d < dist[nxt] and d <= limit:
                dist[nxt] = d
                if size == cap:  # grow the heap
                    cap *= 2
                    nk = np.empty(cap)
                    nv = np.empty(cap, dtype=np.int64)
                    nk[:size] = hkey[:size]
                    nv[:size] = hval[:size]
                    hkey = nk
                    hval = nv
                i = size  # sift up
                size += 1
                while i > 0:
                    parent = (i - 1) // 2
                    if hkey[parent] <= d:
                        break
                    hkey[i] = hkey[parent]
                    hval[i] = hval[parent]
                    i = parent
                hkey[i] = d
                hval[i] = nxt
    return dist.reshape(h, w)


def path_length(xy: np.ndarray) -> float:
    """Length (m) of a polyline of (x, y) points (extra columns such as heading ignored)."""
    xy = np.asarray(xy, dtype=np.float64)
    if xy.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy[:, :2], axis=0).T).sum())


def spl(success: np.ndarray, geodesic: np.ndarray, driven: np.ndarray) -> float:
    """Success weighted by path length (Anderson et al. 2018), a fraction in [0, 1]:
    the mean over episodes of S_i l_i / max(p_i, l_i), with S_i success (0/1), l_i the
    geodesic start-goal distance and p_i the driven path length (``nan`` for an empty
    set). A term whose l_i is not a positive number counts 0."""
    s = np.asarray(success, dtype=bool)
    if s.size == 0:
        return math.nan
    l_ = np.asarray(geodesic, dtype=np.float64)
    p = np.asarray(driven, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        terms = np.where(s & np.isfinite(l_) & (l_ > 0), l_ / np.maximum(p, l_), 0.0)
    return float(terms.mean())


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
