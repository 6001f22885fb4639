"""`curinav <command>`: map, bench (and, from the learning work, train/evaluate/plot).

Each subcommand lives in its own module exposing ``add_parser(subparsers)``,
which registers the command and sets ``func`` to a handler returning an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from curinav_ros.core import ConfigError, MapError

# Subcommand modules, in help order.
COMMAND_MODULES = [
    "curinav_ros.cli.map_cmd",
    "curinav_ros.cli.bench_cmd",
    "curinav_ros.cli.train_cmd",
    "curinav_ros.cli.episodes_cmd",
    "curinav_ros.cli.evaluate_cmd",
    "curinav_ros.cli.plot_cmd",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="curinav", description="Curiosity-driven mapless navigation: simulator, trainer, tools."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (MapError, ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"curinav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
