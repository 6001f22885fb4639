"""Batched 2-D laser: exact ray-segment intersection over a uniform grid.

numba compiles the per-beam loop: walking the grid cell by cell (Amanatides
& Woo) and testing only the segments listed in each cell makes a 72-beam scan
cost microseconds, which is what lets a Python simulator step at >10 kHz.
(A numpy version over all beams x all segments is O(beams x walls) per scan
and an order of magnitude slower on real maps.)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from curinav_ros.core.walls import SegmentGrid

_PARALLEL_EPS = 1e-15


@njit(cache=True, fastmath=False)
def _cast(
    xs, ys, headings, beam_cos, beam_sin, max_range,
    seg, x0, y0, cell, nx, ny, cell_start, cell_items, out,
):  # pragma: no cover - compiled
    for b in range(xs.shape[0]):
        px = xs[b]
        py = ys[b]
        ch = np.cos(headings[b])
        sh = np.sin(headings[b])
        for k in range(beam_cos.shape[0]):
            # direction of heading + beam angle k, by rotating the beam's unit
            # vector (two trig calls per pose instead of two per beam)
            dx = ch * beam_cos[k] - sh * beam_sin[k]
            dy = sh * beam_cos[k] + ch * beam_sin[k]
            best = max_range
            ix = int(np.floor((px - x0) / cell))
            iy = int(np.floor((py - y0) / cell))
            if dx > 0.0:
                step_x = 1
                t_max_x = ((ix + 1) * cell + x0 - px) / dx
                t_dx = cell / dx
            elif dx < 0.0:
                step_x = -1
                t_max_x = (ix * cell + x0 - px) / dx
                t_dx = -cell / dx
            else:
                step_x = 0
                t_max_x = np.inf
                t_dx = np.inf
            if dy > 0.0:
                step_y = 1
                t_max_y = ((iy + 1) * cell + y0 - py) / dy
                t_dy = cell / dy
            elif dy < 0.0:
                step_y = -1
                t_max_y = (iy * cell + y0 - py) / dy
                t_dy = -cell / dy
            else:
                step_y = 0
                t_max_y = np.inf
                t_dy = np.inf
            while 0 <= ix < nx and 0 <= iy < ny:
                c = iy * nx + ix
                for m in range(cell_start[c], cell_start[c + 1]):
                    s = cell_items[m]
                    ax = seg[s, 0]
                    ay = seg[s, 1]
                    ex = seg[s, 2] - ax
                    ey = seg[s, 3] - ay
                    denom = dx * ey - dy * ex
                    if abs(denom) < _PARALLEL_EPS:
                        continue
                    wx = ax - px
                    wy = ay - py
                    t = (wx * ey - wy * ex) / denom
                    u = (wx * dy - wy * dx) / denom
                    if t >= 0.0 and 0.0 <= u <= 1.0 and t < best:
                        best = t
                t_exit = min(t_max_x, t_max_y)
                if best <= t_exit:
                    break  # nothing in a later cell can be nearer
                if t_max_x < t_max_y:
                    ix += step_x
                    t_max_x += t_dx
                else:
                    iy += step_y
                    t_max_y += t_dy
            out[b, k] = best


def cast_rays(
    grid: SegmentGrid,
    x: np.ndarray,
    y: np.ndarray,
    heading: np.ndarray,
    beam_angles: np.ndarray,
    max_range: float,
    out: np.ndarray | None = None,
    beam_trig: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Ranges (B, beams) from B poses; beams at ``heading + beam_angles``.

    A beam that hits nothing within ``max_range`` reads ``max_range``.
    ``beam_trig`` = (cos, sin) of ``beam_angles``, if the caller keeps them.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    heading = np.ascontiguousarray(heading, dtype=np.float64)
    if out is None:
        out = np.empty((x.shape[0], beam_angles.shape[0]), dtype=np.float64)
    if beam_trig is None:
        beam_trig = (np.cos(beam_angles), np.sin(beam_angles))
    _cast(
        x, y, heading, beam_trig[0], beam_trig[1], float(max_range),
        grid.segments, grid.x0, grid.y0, grid.cell, grid.nx, grid.ny,
        grid.cell_start, grid.cell_items, out,
    )
    return out
