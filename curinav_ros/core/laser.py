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


@njit(cache=True, fastmath=False, inline="always")
def _nearest_in(seg, start, items, c, px, py, dx, dy, best):  # pragma: no cover - compiled
    """Nearest hit t < best among the segments listed in cell ``c`` (else best)."""
    for m in range(start[c], start[c + 1]):
        s = items[m]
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
    return best


@njit(cache=True, fastmath=False, inline="always")
def _dda_init(p, d, i, cell, origin):  # pragma: no cover - compiled
    """Grid walk along one axis from cell i: (step, t of the next boundary, t per cell)."""
    if d > 0.0:
        return 1, ((i + 1) * cell + origin - p) / d, cell / d
    if d < 0.0:
        return -1, (i * cell + origin - p) / d, -cell / d
    return 0, np.inf, np.inf


@njit(cache=True, fastmath=False)
def _cast(
    xs, ys, headings, beam_cos, beam_sin, max_range,
    seg, x0, y0, cell, nx, ny, cell_start, cell_items,
    dense, fine, fine_start, fine_items, out,
):  # pragma: no cover - compiled
    fcell = cell / fine
    fnx = nx * fine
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
            step_x, t_max_x, t_dx = _dda_init(px, dx, ix, cell, x0)
            step_y, t_max_y, t_dy = _dda_init(py, dy, iy, cell, y0)
            t_enter = 0.0
            while 0 <= ix < nx and 0 <= iy < ny:
                c = iy * nx + ix
                t_exit = min(t_max_x, t_max_y)
                if not dense[c]:
                    best = _nearest_in(seg, cell_start, cell_items, c, px, py, dx, dy, best)
                else:
                    # Walk the fine cells of this coarse cell from where the ray
                    # entered it (clamped: the entry point lies on its border).
                    lo_x = ix * fine
                    lo_y = iy * fine
                    fx = int(np.floor((px + t_enter * dx - x0) / fcell))
                    fy = int(np.floor((py + t_enter * dy - y0) / fcell))
                    fx = min(max(fx, lo_x), lo_x + fine - 1)
                    fy = min(max(fy, lo_y), lo_y + fine - 1)
                    fstep_x, ft_max_x, ft_dx = _dda_init(px, dx, fx, fcell, x0)
                    fstep_y, ft_max_y, ft_dy = _dda_init(py, dy, fy, fcell, y0)
                    while lo_x <= fx < lo_x + fine and lo_y <= fy < lo_y + fine:
                        best = _nearest_in(seg, fine_start, fine_items, fy * fnx + fx, px, py, dx, dy, best)
                        if best <= min(ft_max_x, ft_max_y):
                            break
                        if ft_max_x < ft_max_y:
                            fx += fstep_x
                            ft_max_x += ft_dx
                        else:
                            fy += fstep_y
                            ft_max_y += ft_dy
                if best <= t_exit:
                    break  # nothing in a later cell can be nearer
                t_enter = t_exit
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
        grid.cell_start, grid.cell_items,
        grid.dense, grid.fine, grid.fine_start, grid.fine_items, out,
    )
    return out
