"""The one home of figure making: matplotlib with the Agg backend (no display
needed), an occupancy grid drawn in map coordinates, and atomic saving (a
reader, or a run killed mid-write, never sees half an image). Used by the
learning curves and trajectory plots, ``curinav map show``, the bag replay and
the ROS demo. matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from curinav_ros.core.files import atomic_write_bytes


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_map(ax: Any, grid: Any, unknown_shade: float | None = None) -> None:
    """The occupancy grid (``core.maps.OccupancyMap``) as a grey image in map
    coordinates (metres): obstacles dark, free space white; with
    ``unknown_shade``, the unknown cells of a SLAM map (still obstacles) in that
    grey instead."""
    width, height = grid.size_m
    ox, oy = grid.origin
    shade = np.where(grid.occupied, 0.15, 1.0)
    if unknown_shade is not None and grid.unknown is not None:
        shade[grid.unknown & grid.occupied] = unknown_shade
    ax.imshow(
        shade,
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
        origin="lower",
        extent=(ox, ox + width, oy, oy + height),
        interpolation="nearest",
    )


def frame_map(ax: Any, grid: Any) -> None:
    """The axes at the map's extent, with equal aspect and in metres."""
    width, height = grid.size_m
    ox, oy = grid.origin
    ax.set_xlim(ox, ox + width)
    ax.set_ylim(oy, oy + height)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def save_figure(fig: Any, output: str | Path, dpi: float | str = "figure") -> Path:
    """Write ``fig`` atomically to ``output`` (format from its suffix, PNG without
    one), close it, and return the path."""
    output = Path(output)
    buf = io.BytesIO()
    fig.savefig(buf, format=output.suffix.lstrip(".") or "png", dpi=dpi)
    pyplot().close(fig)
    atomic_write_bytes(output, lambda f: f.write(buf.getvalue()))
    return output
