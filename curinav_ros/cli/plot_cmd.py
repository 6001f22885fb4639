"""`curinav plot` (training curves, the paper's Fig. 4) and `curinav plot-episodes`
(evaluation trajectories on a map)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plot",
        help="training curves of runs (validation success, average reward and steps vs env steps)",
        description="Read each run's progress.csv and config.yaml, group the runs by variant and plot "
        "validation success, average reward and average steps of the periodic evaluations against env "
        "steps: the mean over the runs of a variant on a common env-steps grid, with a band of the 95 % "
        "Student-t interval of the mean (>= 3 runs) or min–max (2 runs); a variant of one run through "
        "its own evaluations, each a marker.",
    )
    p.add_argument("runs", nargs="+", type=Path, help="run directories written by `curinav train`")
    p.add_argument("-o", "--output", required=True, type=Path, help="image file (.png, .pdf, ...)")
    p.add_argument("--dpi", type=int, default=150, help="image resolution (default %(default)s)")
    p.add_argument(
        "--columns",
        nargs="+",
        default=None,
        metavar="COLUMN",
        help="progress.csv columns to plot, one panel each (default: success_ratio avg_reward avg_steps; "
        "avg_reward avg_steps is the paper's Fig. 4; e.g. turn_ratio intrinsic_clip_ratio "
        "mean_intrinsic_reward policy_entropy)",
    )
    p.set_defaults(func=run_plot)

    e = subparsers.add_parser(
        "plot-episodes",
        help="draw a checkpoint's evaluation trajectories on a map",
        description="Run the first N episodes of the map's fixed test set greedily and draw the "
        "paths on the floor plan, coloured by outcome (success / collision / timeout). With "
        "--solved-by: draw, side by side, episodes that --model fails and the other model solves.",
    )
    e.add_argument("--model", required=True, type=Path, help="checkpoint (.pt)")
    e.add_argument("--map", default="map1", help="map name or map_server YAML (default %(default)s)")
    e.add_argument(
        "--episodes", type=int, default=20,
        help="episodes to draw, or with --solved-by to search (default %(default)s)",
    )  # fmt: skip
    e.add_argument(
        "--solved-by", metavar="MODEL", type=Path,
        help="a second checkpoint: draw the first --show episodes that --model fails and this one "
        "solves, both models' paths side by side",
    )  # fmt: skip
    e.add_argument(
        "--show", type=int, default=2, help="with --solved-by: episodes to draw (default %(default)s)"
    )
    e.add_argument("-o", "--output", required=True, type=Path, help="image file (.png, .pdf, ...)")
    e.add_argument("--dpi", type=int, default=150, help="image resolution (default %(default)s)")
    e.add_argument("--goal-distance", metavar="MIN:MAX", help="as `curinav evaluate --goal-distance`")
    e.add_argument("--max-steps", metavar="N|auto", help="as `curinav evaluate --max-steps`")
    e.add_argument("--sensor", metavar="PRESET", help="as `curinav evaluate --sensor`")
    e.set_defaults(func=run_plot_episodes)


def run_plot(args: argparse.Namespace) -> int:
    from curinav_ros.learning.experiments.plots import PLOT_COLUMNS, plot_curves

    columns = tuple(args.columns) if args.columns else PLOT_COLUMNS
    print(f"wrote {plot_curves(args.runs, args.output, dpi=args.dpi, columns=columns)}")
    return 0


def run_plot_episodes(args: argparse.Namespace) -> int:
    from curinav_ros.learning.eval.report import parse_goal_distance, parse_max_steps
    from curinav_ros.learning.experiments.plots import plot_episode_pairs, plot_episodes

    options = {
        "dpi": args.dpi,
        "goal_distance": None if args.goal_distance is None else parse_goal_distance(args.goal_distance),
        "max_steps": None if args.max_steps is None else parse_max_steps(args.max_steps),
        "sensor": args.sensor,
    }
    if args.solved_by is not None:
        path, picked = plot_episode_pairs(
            args.model, args.solved_by, args.map, args.output,
            episodes=args.episodes, show=args.show, **options,
        )  # fmt: skip
        shown = ", ".join(f"episode {i} ({a} / {b})" for i, a, b in picked)
        print(f"wrote {path}: {shown}")
        return 0
    path, counts = plot_episodes(args.model, args.map, args.output, episodes=args.episodes, **options)
    print(f"wrote {path}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0
