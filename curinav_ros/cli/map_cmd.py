"""`curinav map show MAP -o out.png`: draw a floor plan with sampled start/goal pairs."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from curinav_ros.core import EpisodeSampler, SimConfig, load_map


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("map", help="inspect floor plans")
    sub = parser.add_subparsers(dest="map_command", required=True, metavar="ACTION")
    show = sub.add_parser(
        "show",
        help="render a map with sampled start/goal pairs to an image",
        description="Render a map (bundled name or map_server YAML) with a few sampled episodes: "
        "start poses as arrows, goals as circles of the goal radius.",
    )
    show.add_argument("map", help="bundled map name (map1..map4) or path to a map_server YAML")
    show.add_argument(
        "-o", "--output", required=True, type=Path, help="image file to write (.png, .pdf, ...)"
    )
    show.add_argument("--pairs", type=int, default=6, help="number of start/goal pairs to draw (default 6)")
    show.add_argument("--seed", type=int, default=0, help="seed of the episode sampler (default 0)")
    show.add_argument("--dpi", type=int, default=150, help="image resolution (default 150)")
    show.set_defaults(func=run_show)


def run_show(args: argparse.Namespace) -> int:
    if args.pairs < 0:
        raise ValueError(f"--pairs must be >= 0, got {args.pairs}")
    path = render_map(args.map, args.output, pairs=args.pairs, seed=args.seed, dpi=args.dpi)
    print(f"wrote {path}")
    return 0


def render_map(
    map_name: str,
    output: Path,
    pairs: int = 6,
    seed: int = 0,
    dpi: int = 150,
    config: SimConfig | None = None,
) -> Path:
    """Draw ``map_name`` with ``pairs`` sampled episodes into ``output``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from curinav_ros.learning.plots import draw_map

    config = config or SimConfig()
    grid = load_map(map_name)
    width, height = grid.size_m
    ox, oy = grid.origin
    fig, ax = plt.subplots(figsize=(7.0, 7.0 * height / width + 0.6))
    draw_map(ax, grid)
    if pairs:
        sampler = EpisodeSampler(grid, config.robot, config.task)
        rng = np.random.default_rng(seed)
        colours = plt.get_cmap("tab10")
        for k in range(pairs):
            ep = sampler.sample(rng)
            c = colours(k % 10)
            ax.add_patch(Circle((ep.x, ep.y), config.robot.radius, fill=False, color=c, lw=1.2))
            arrow = 0.8 * config.robot.radius
            ax.arrow(
                ep.x, ep.y, arrow * np.cos(ep.heading), arrow * np.sin(ep.heading),
                width=0.012, head_width=0.06, head_length=0.05, length_includes_head=True, color=c,
            )
            ax.add_patch(Circle((ep.goal_x, ep.goal_y), config.task.goal_radius, color=c, alpha=0.25))
            ax.plot([ep.goal_x], [ep.goal_y], marker="*", color=c, ms=9)
            ax.plot([ep.x, ep.goal_x], [ep.y, ep.goal_y], color=c, lw=0.6, ls=":")
    ax.set_xlim(ox, ox + width)
    ax.set_ylim(oy, oy + height)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    title = f"{grid.name}: {width:.2f} m x {height:.2f} m, {grid.resolution:g} m/cell"
    if pairs:
        title += f"\n{pairs} sampled start (arrow) / goal (star, {config.task.goal_radius:g} m radius) pairs"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    output = Path(output)
    if output.parent != Path(""):
        output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(output, dpi=dpi)
    plt.close(fig)
    return output
