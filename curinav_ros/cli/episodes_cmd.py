"""`curinav episodes generate`: the fixed, seeded test episode sets (maps/episodes/<map>.json)."""

from __future__ import annotations

import argparse
from pathlib import Path

BUNDLED_MAPS = ["map1", "map2", "map3", "map4"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("episodes", help="fixed evaluation episode sets")
    sub = parser.add_subparsers(dest="episodes_command", required=True, metavar="ACTION")
    gen = sub.add_parser(
        "generate",
        help="write the seeded test set of each map to maps/episodes/<map>.json",
        description="Draw COUNT start/goal pairs per map from the fixed evaluation seed "
        "(episodes.EVAL_SEED) with the default simulator config and write them as JSON. "
        "`curinav evaluate` reads these files, so every policy sees the same episodes.",
    )
    gen.add_argument("--maps", nargs="+", default=BUNDLED_MAPS, help="map names (default: %(default)s)")
    gen.add_argument("--count", type=int, default=300, help="episodes per map (default: %(default)s)")
    gen.add_argument(
        "--out-dir",
        type=Path,
        default=None,
        help="directory for <map>.json (default: the package's maps/episodes)",
    )
    gen.set_defaults(func=run_generate)


def run_generate(args: argparse.Namespace) -> int:
    from curinav_ros.core.config import SimConfig
    from curinav_ros.learning.eval.episodes import (
        EVAL_SEED,
        episodes_file,
        generate_episodes,
        write_episode_set,
    )

    if args.count < 1:
        raise ValueError(f"--count must be >= 1, got {args.count}")
    sim = SimConfig()
    for name in args.maps:
        episodes = generate_episodes(name, args.count, EVAL_SEED, sim)
        stem = Path(name).stem
        path = (args.out_dir / f"{stem}.json") if args.out_dir else episodes_file(stem)
        write_episode_set(path, stem, episodes, EVAL_SEED)
        print(f"wrote {path}: {len(episodes)} episodes (seed {EVAL_SEED})")
    return 0
