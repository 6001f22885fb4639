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
from numba import njit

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
    Cells listing more than ``dense_threshold`` segments (e.g. an angled wall
    drawn as a pixel staircase) are *dense*: the laser walks them on a finer
    grid, ``fine`` times smaller, whose cells are in ``fine_start``/``fine_items``
    (same origin; fine cell (fi, fj) lies in coarse cell (fi // fine, fj // fine)).
    """

    segments: np.ndarray  # (N, 4) float64
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    cell_start: np.ndarray  # (nx * ny + 1,) int64, index into cell_items
    cell_items: np.ndarray  # (M,) int64 segment indices
    dense: np.ndarray  # (nx * ny,) bool: walk this cell on the fine grid
    fine: int  # fine cells per coarse cell side (1 when no cell is dense)
    fine_start: np.ndarray  # (nx * fine * ny * fine + 1,) int64
    fine_items: np.ndarray  # int64 segment indices of the fine cells

    @classmethod
    def build(
        cls, segments: np.ndarray, cell: float, fine: int = 6, dense_threshold: int = 8
    ) -> SegmentGrid:
        """Index ``segments`` on cells of ``cell`` m; ``fine=1`` disables the fine level."""
        if len(segments) == 0:
            raise ValueError("no wall segments to index")
        if fine < 1:
            raise ValueError(f"fine must be >= 1, got {fine}")
        lo = np.minimum(segments[:, :2], segments[:, 2:]).min(axis=0)
        hi = np.maximum(segments[:, :2], segments[:, 2:]).max(axis=0)
        x0, y0 = lo - cell  # one cell of slack on every side
        nx = int(np.ceil((hi[0] - x0) / cell)) + 2
        ny = int(np.ceil((hi[1] - y0) / cell)) + 2
        cell_start, cell_items = _bucket(segments, x0, y0, cell, nx, ny)
        counts = np.diff(cell_start)
        dense = (counts > dense_threshold) if fine > 1 else np.zeros(nx * ny, dtype=bool)
        if not dense.any():
            fine = 1
            fine_start, fine_items = np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64)
        else:
            fine_start, fine_items = _bucket(segments, x0, y0, cell / fine, nx * fine, ny * fine)
        return cls(
            segments=np.ascontiguousarray(segments, dtype=np.float64),
            x0=float(x0),
            y0=float(y0),
            cell=float(cell),
            nx=nx,
            ny=ny,
            cell_start=cell_start,
            cell_items=cell_items,
            dense=dense,
            fine=int(fine),
            fine_start=fine_start,
            fine_items=fine_items,
        )


def _bucket(
    segments: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of the segments whose bounding box (grown by 1e-9 m) overlaps each cell."""
    seg = np.ascontiguousarray(segments, dtype=np.float64)
    eps = 1e-9
    lo = np.minimum(seg[:, :2], seg[:, 2:]) - eps
    hi = np.maximum(seg[:, :2], seg[:, 2:]) + eps
    i0 = np.floor((lo[:, 0] - x0) / cell).astype(np.int64)
    i1 = np.floor((hi[:, 0] - x0) / cell).astype(np.int64)
    j0 = np.floor((lo[:, 1] - y0) / cell).astype(np.int64)
    j1 = np.floor((hi[:, 1] - y0) / cell).astype(np.int64)
    return _bucket_csr(i0, i1, j0, j1, nx, ny)


@njit(cache=True)
def _bucket_csr(i0, i1, j0, j1, nx, ny):  # pragma: no cover - compiled
    counts = np.zeros(nx * ny, dtype=np.int64)
    for k in range(i0.shape[0]):
        for j in range(j0[k], j1[k] + 1):
            for i in range(i0[k], i1[k] + 1):
                counts[j * nx + i] += 1
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for c in range(nx * ny):
        start[c + 1] = start[c] + counts[c]
    items = np.empty(start[nx * ny], dtype=np.int64)
    fill = start[:-1].copy()
    for k in range(i0.shape[0]):  # segment order within a cell, as listed
        for j in range(j0[k], j1[k] + 1):
            for i in range(i0[k], i1[k] + 1):
                c = j * nx + i
                items[fill[c]] = k
                fill[c] += 1
    return start, items
