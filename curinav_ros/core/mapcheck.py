"""Map checks: the properties every bundled floor plan has, for any map.

These are the checks of ``test/test_maps.py`` (which keeps its own numpy-only
copy for the committed maps), stated for any resolution and made fast enough
for 40 m x 30 m maps at 0.01 m per cell (an exact Euclidean distance
transform and the 4-connected labelling the episode sampler uses):

- *closed*: the outermost ring of cells is occupied (no free cell on the map edge);
- *robot reaches everything*: the centres where the robot disc (radius + 0.01 m
  margin) fits form one 4-connected region, and every free cell deeper than
  that from the walls is swept by the disc from some reachable centre;
- *openings*: free space eroded by half the minimum opening (0.45 m) is one
  4-connected region, so no opening narrower than 0.45 m is the only way in.

Distances are between cell centres, in whole cells, as in ``test_maps.py``:
at 0.01 m per cell the robot erosion is 11 cells, the deep-pocket distance 12,
the opening erosion 22 (the constants there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.task import _label_components

ROBOT_RADIUS = 0.10  # m, RobotConfig's default
ROBOT_MARGIN = 0.01  # m, test_maps.ROBOT_PX = 11 at 0.01 m per cell
MIN_OPENING = 0.45  # m, test_maps.DOOR_PX = 22 at 0.01 m per cell


def robot_cells(resolution: float, radius: float = ROBOT_RADIUS, margin: float = ROBOT_MARGIN) -> int:
    """Erosion of the robot disc (+ margin) in whole cells, rounded up (conservative)."""
    return max(1, math.ceil((radius + margin) / resolution - 1e-9))


def opening_cells(resolution: float, min_opening: float = MIN_OPENING) -> int:
    """Erosion radius, in cells, that removes every gap narrower than ``min_opening``.

    A gap of G free cells keeps a cell farther than d from both sides iff
    floor((G + 1) / 2) > d, so d = floor((G_min + 1) / 2) - 1.
    """
    g_min = math.ceil(min_opening / resolution - 1e-9)
    return max(0, (g_min + 1) // 2 - 1)


@njit(cache=True)
def _dt1d(f, n, d, v, z):  # pragma: no cover - compiled
    # Felzenszwalb & Huttenlocher: lower envelope of parabolas, squared distances.
    k = 0
    v[0] = 0
    z[0] = -1e30
    z[1] = 1e30
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = 1e30
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d[q] = (q - v[k]) * (q - v[k]) + f[v[k]]


@njit(cache=True)
def _edt_sq(mask):  # pragma: no cover - compiled
    h, w = mask.shape
    big = 1e20
    out = np.empty((h, w), dtype=np.float64)
    n = max(h, w)
    f = np.empty(n)
    d = np.empty(n)
    v = np.empty(n, dtype=np.int64)
    z = np.empty(n + 1)
    for c in range(w):
        for r in range(h):
            f[r] = 0.0 if mask[r, c] else big
        _dt1d(f, h, d, v, z)
        for r in range(h):
            out[r, c] = d[r]
    for r in range(h):
        for c in range(w):
            f[c] = out[r, c]
        _dt1d(f, w, d, v, z)
        for c in range(w):
            out[r, c] = d[c]
    return out


def distance_sq(mask: np.ndarray, outside: bool = True) -> np.ndarray:
    """Squared Euclidean distance, in cells, from each cell centre to the nearest True
    cell; ``outside`` says whether the cells beyond the grid count as True."""
    mask = np.asarray(mask, dtype=np.bool_)
    if outside:
        return _edt_sq(np.pad(mask, 1, constant_values=True))[1:-1, 1:-1]
    return _edt_sq(np.ascontiguousarray(mask))


def within(mask: np.ndarray, r: int, outside: bool = True) -> np.ndarray:
    """Cells whose distance to the nearest True cell is <= r cells (``test_maps.within``)."""
    return distance_sq(mask, outside) <= r * r


def components(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """4-connected labels (-1 outside ``mask``) and the size of each component."""
    labels, count = _label_components(np.ascontiguousarray(mask, dtype=np.bool_))
    sizes = np.bincount(labels[labels >= 0], minlength=count)
    return labels, sizes


@dataclass
class MapCheck:
    """Result of ``check_map``: ``ok`` when ``problems`` is empty."""

    problems: list[str] = field(default_factory=list)
    robot_components: int = 0
    opening_components: int = 0
    pocket_cells: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems


def check_map(
    grid: OccupancyMap,
    radius: float = ROBOT_RADIUS,
    margin: float = ROBOT_MARGIN,
    min_opening: float = MIN_OPENING,
) -> MapCheck:
    """Run the bundled maps' checks (module docstring) on ``grid``."""
    occ = np.asarray(grid.occupied, dtype=bool)
    res = grid.resolution
    out = MapCheck()
    edge = np.concatenate([occ[0], occ[-1], occ[:, 0], occ[:, -1]])
    if not edge.all():
        out.problems.append(f"outer walls not closed: {int((~edge).sum())} free cells on the map edge")
    d2 = distance_sq(occ)
    rp = robot_cells(res, radius, margin)
    ok = d2 > rp * rp
    _, sizes = components(ok)
    out.robot_components = int(sizes.size)
    if sizes.size != 1:
        out.problems.append(
            f"the robot's free space (disc {radius + margin:g} m) splits into {sizes.size} regions "
            f"(cells: {sorted(sizes.tolist(), reverse=True)[:5]})"
        )
    if sizes.size:
        covered = within(ok, rp, outside=False)
        deep = d2 > (rp + 1) ** 2
        out.pocket_cells = int((~occ & deep & ~covered).sum())
        if out.pocket_cells:
            out.problems.append(f"{out.pocket_cells} free cells the robot cannot reach")
    dp = opening_cells(res, min_opening)
    _, dsizes = components(d2 > dp * dp)
    out.opening_components = int(dsizes.size)
    if dsizes.size != 1:
        out.problems.append(
            f"an opening narrower than {min_opening:g} m splits the map into {dsizes.size} regions"
        )
    return out
