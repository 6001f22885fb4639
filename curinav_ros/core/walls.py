"""Wall geometry from an occupancy grid, and a uniform-grid index over it.

Walls are the exact boundaries between occupied and free cells: every edge
between an occupied (or out-of-map) cell and a free cell is a wall, and
collinear neighbouring edges are merged into one segment. The laser, the
collision test and the reference raycaster in the tests all use the same
segments, so they agree to floating-point precision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curinav_ros.core.maps import OccupancyMap


def wall_segments(grid: OccupancyMap) -> np.ndarray:
    """All wall segments of a map as an array (N, 4) of x0, y0, x1, y1 in metres."""
    occ = np.pad(grid.occupied, 1, constant_values=True)  # outside the map is wall
    res = grid.resolution
    ox, oy = grid.origin
    segments = []
    # Horizontal edges: between padded rows r and r+1, i.e. at y = oy + r * res.
    horizontal = occ[:-1, 1:-1] != occ[1:, 1:-1]  # (H+1, W)
    for row, c0, c1 in _runs(horizontal):
        y = oy + row * res
        segments.append((ox + c0 * res, y, ox + c1 * res, y))
    # Vertical edges: between padded cols c and c+1, i.e. at x = ox + c * res.
    vertical = occ[1:-1, :-1] != occ[1:-1, 1:]  # (H, W+1)
    for col, r0, r1 in _runs(vertical.T):
        x = ox + col * res
        segments.append((x, oy + r0 * res, x, oy + r1 * res))
    return np.asarray(segments, dtype=np.float64).reshape(-1, 4)


def _runs(mask: np.ndarray) -> list[tuple[int, int, int]]:
    """Runs of True along each row of ``mask``: (row, start, end) with end exclusive."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    change = np.diff(padded, axis=1)
    rows_s, starts = np.nonzero(change == 1)
    _, ends = np.nonzero(change == -1)  # same row order, one end per start
    return list(zip(rows_s.tolist(), starts.tolist(), ends.tolist(), strict=True))


@dataclass(frozen=True)
class SegmentGrid:
    """Uniform grid over the map; each cell lists the segments whose box overlaps it.

    Stored CSR-style (``cell_start``/``cell_items``) so numba kernels can walk it.
    """

    segments: np.ndarray  # (N, 4) float64
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    cell_start: np.ndarray  # (nx * ny + 1,) int64, index into cell_items
    cell_items: np.ndarray  # (M,) int64 segment indices

    @classmethod
    def build(cls, segments: np.ndarray, cell: float) -> SegmentGrid:
        if len(segments) == 0:
            raise ValueError("no wall segments to index")
        lo = np.minimum(segments[:, :2], segments[:, 2:]).min(axis=0)
        hi = np.maximum(segments[:, :2], segments[:, 2:]).max(axis=0)
        x0, y0 = lo - cell  # one cell of slack on every side
        nx = int(np.ceil((hi[0] - x0) / cell)) + 2
        ny = int(np.ceil((hi[1] - y0) / cell)) + 2
        eps = 1e-9
        buckets: list[list[int]] = [[] for _ in range(nx * ny)]
        for k, (ax, ay, bx, by) in enumerate(segments):
            i0 = int((min(ax, bx) - eps - x0) // cell)
            i1 = int((max(ax, bx) + eps - x0) // cell)
            j0 = int((min(ay, by) - eps - y0) // cell)
            j1 = int((max(ay, by) + eps - y0) // cell)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    buckets[j * nx + i].append(k)
        counts = np.array([len(b) for b in buckets], dtype=np.int64)
        cell_start = np.zeros(nx * ny + 1, dtype=np.int64)
        np.cumsum(counts, out=cell_start[1:])
        items = [k for b in buckets for k in b]
        return cls(
            segments=np.ascontiguousarray(segments, dtype=np.float64),
            x0=float(x0),
            y0=float(y0),
            cell=float(cell),
            nx=nx,
            ny=ny,
            cell_start=cell_start,
            cell_items=np.asarray(items, dtype=np.int64),
        )
