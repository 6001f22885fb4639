"""`curinav evaluate`: a checkpoint on the fixed test sets of maps (the paper's Tables I/II)."""

from __future__ import annotations

import argparse
from pathlib import Path

from curinav_ros.cli.episodes_cmd import BUNDLED_MAPS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="evaluate a checkpoint on the fixed test episodes of maps",
        description="Greedy policy, the fixed seeded episode set of each map (maps/episodes/<map>.json), "
        "the checkpoint's evaluation step cap (400). Prints a Markdown table (success %%, SPL %%, steps "
        "mean ± std over all and over successful episodes, collision %%, timeout %%) and writes it "
        "as <ckpt stem>_eval.md/.csv/.json.",
    )
    p.add_argument("--model", required=True, type=Path, help="checkpoint (.pt) written by `curinav train`")
    p.add_argument("--maps", nargs="+", default=BUNDLED_MAPS, help="maps to test on (default: %(default)s)")
    p.add_argument("--episodes", type=int, default=300, help="episodes per map (default: %(default)s)")
    p.add_argument(
        "--out", type=Path, default=None, help="directory for the tables (default: next to the checkpoint)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from curinav_ros.learning.report import evaluate_checkpoint

    report = evaluate_checkpoint(args.model, args.maps, episodes=args.episodes)
    print(report.markdown())
    out = args.out if args.out is not None else args.model.parent
    for path in report.write(out, args.model.stem):
        print(f"wrote {path}")
    return 0
