"""`curinav evaluate`: a checkpoint on the fixed test sets of maps (the paper's Tables I/II),
and the generalization options (held-out suite, goal-distance range, step cap, scanner)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from curinav_ros.cli.episodes_cmd import BUNDLED_MAPS
from curinav_ros.core.config import SENSOR_PRESETS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="evaluate a checkpoint on the fixed test episodes of maps",
        description="Greedy policy, the fixed seeded episode set of each map (maps/episodes/<map>.json), "
        "the checkpoint's evaluation step cap (400). Prints a Markdown table (success %, SPL %, steps "
        "mean ± std over all and over successful episodes, collision %, timeout %) and writes it "
        "as <ckpt stem>_eval.md/.csv/.json into --out (the current directory). Progress goes to stderr.",
    )
    p.add_argument(
        "--model",
        required=True,
        type=Path,
        help="checkpoint (.pt) written by `curinav train`, or its ONNX export (.onnx: runs without torch)",
    )
    p.add_argument(
        "--maps",
        nargs="+",
        default=None,
        help="maps to test on: bundled names, map_server YAML paths, 'heldout' (the held-out suite of "
        "generated maps, maps/heldout/) or one of its maps as heldout/NAME (default: "
        + " ".join(BUNDLED_MAPS) + "; with --episodes FILE: the file's map)",
    )
    p.add_argument(
        "--episodes",
        default="300",
        metavar="N|FILE",
        help="episodes per map (default: %(default)s), or an episode set's JSON file (the format of "
        "`curinav episodes generate`: map, episodes [[x, y, heading, goal_x, goal_y], ...]): exactly "
        "those episodes on its map (or on the one map --maps gives)",
    )
    p.add_argument(
        "--goal-distance",
        default=None,
        metavar="MIN:MAX",
        help="draw each map's episodes (seeded, the same for every policy) with a geodesic start-goal "
        "distance in [MIN, MAX] m instead of its fixed set; a map without such pairs is an error",
    )
    p.add_argument(
        "--max-steps",
        default=None,
        metavar="N|auto",
        help="step cap: N steps, or auto = max(the checkpoint's cap, ceil(k x geodesic / forward step)), "
        "k the checkpoint's task.step_cap_per_geodesic or 3 (default: the checkpoint's cap)",
    )
    p.add_argument(
        "--sensor",
        default=None,
        choices=sorted(SENSOR_PRESETS),
        help="simulate a real scanner and feed its LaserScan through the scan adapter as policy_node "
        "does; lds01 = TurtleBot3 LDS-01 (3.5 m, 1 deg over 360 deg, its noise), 'no return' as +inf "
        "(REP 117); lds01_zero = the same as its stock driver publishes it, 'no return' as 0.0, adapted "
        "with below_min_is_obstacle false",
    )
    p.add_argument(
        "--dynamics",
        default=None,
        metavar="PROFILE",
        help="continuous time (learning/eval/dynamics.py): the closed loop of policy_node with "
        "robot:=PROFILE (a config/robots name or YAML path; decision rate, smoothing and safety shield "
        "as the node runs them) on a simulated base within the profile's limits, at a 10 ms physics "
        "step; reports time to goal, mean speed and shield interventions too, into "
        "<ckpt stem>_dynamics_<profile>.md/.json",
    )
    p.add_argument(
        "--no-shield", action="store_true", help="--dynamics: the safety shield off (safety:=false)"
    )
    p.add_argument(
        "--control-rate-hz", type=float, default=None,
        help="--dynamics: policy_node's control_rate_hz (default: the node's default)",
    )  # fmt: skip
    p.add_argument(
        "--rate-hz", type=float, default=None,
        help="--dynamics: decisions per second (policy_node's rate_hz; default: the profile's derived rate)",
    )  # fmt: skip
    p.add_argument(
        "--latency", type=float, default=None,
        help="--dynamics: command to motion latency of the simulated base (s; default: DynamicsConfig's)",
    )  # fmt: skip
    p.add_argument(
        "--rotating-scan", action="store_true",
        help="--dynamics: each beam at its own time over the scan period, as a rotating scanner",
    )  # fmt: skip
    p.add_argument(
        "--odom-scale", type=float, nargs=2, default=None, metavar=("LINEAR", "ANGULAR"),
        help="--dynamics: odometry scale errors of the distance driven and the angle turned "
        "(0.02 = odometry reports 2 %% more; default: exact odometry)",
    )  # fmt: skip
    p.add_argument(
        "--odom-drift", type=float, default=None, metavar="RAD_PER_S",
        help="--dynamics: odometry yaw drift while an episode runs (rad/s, a gyro's bias)",
    )  # fmt: skip
    p.add_argument(
        "--goal-in-map", action="store_true",
        help="--dynamics: the goal is given in a map frame that localization keeps exact (policy_node "
        "re-expresses it in odom through TF); default: in odom, where odometry error moves it",
    )  # fmt: skip
    p.add_argument(
        "--odom-noise", type=float, nargs=2, default=None, metavar=("LINEAR", "ANGULAR"),
        help="--dynamics: odometry random-walk noise, std per sqrt(m) driven and per sqrt(rad) turned",
    )  # fmt: skip
    p.add_argument(
        "--out",
        type=Path,
        default=Path("."),
        help="directory for the tables (default: the current directory)",
    )
    p.set_defaults(func=run)


class Progress:
    """Throttled progress lines on stderr: one per map when it ends, and every
    ``every_s`` seconds while a map runs."""

    def __init__(self, every_s: float) -> None:
        self.every_s = every_s
        self.start = time.monotonic()
        self.last = self.start

    def __call__(self, name: str, k: int, maps: int, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.last < self.every_s:
            return
        self.last = now
        print(
            f"evaluate: map {k + 1}/{maps} {name}: {done}/{total} episodes ended, {now - self.start:.0f} s",
            file=sys.stderr,
            flush=True,
        )


def parse_episodes(text: str) -> tuple[int, Path | None]:
    """``--episodes``: (count, None) for a number, (0, path) for an episode file."""
    value = str(text).strip()
    if value.lstrip("+-").isdigit():
        count = int(value)
        if count < 1:
            raise ValueError(f"--episodes must be >= 1, got {count}")
        return count, None
    path = Path(value)
    if not path.is_file():
        raise ValueError(f"--episodes {value}: neither a number of episodes nor an episode file")
    return 1, path


# Options of the continuous-time loop alone (argparse dests); the step mode refuses them.
DYNAMICS_ONLY = ("no_shield", "control_rate_hz", "rate_hz", "latency", "rotating_scan",
                 "odom_scale", "odom_drift", "odom_noise", "goal_in_map")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    if args.dynamics is not None:
        return run_dynamics(args)
    loop_only = [f"--{k.replace('_', '-')}" for k in DYNAMICS_ONLY if getattr(args, k) not in (None, False)]
    if loop_only:
        raise ValueError(f"{', '.join(loop_only)}: an option of --dynamics PROFILE (continuous time)")
    from curinav_ros.learning.eval.evaluation import EVAL_SETTINGS
    from curinav_ros.learning.eval.report import evaluate_checkpoint, parse_goal_distance, parse_max_steps

    goal_distance = None if args.goal_distance is None else parse_goal_distance(args.goal_distance)
    max_steps = None if args.max_steps is None else parse_max_steps(args.max_steps)
    count, episode_file = parse_episodes(args.episodes)
    maps = args.maps if args.maps is not None else ([] if episode_file is not None else BUNDLED_MAPS)
    report = evaluate_checkpoint(
        args.model,
        maps,
        episodes=count,
        episode_file=episode_file,
        goal_distance=goal_distance,
        max_steps=max_steps,
        sensor=args.sensor,
        progress=Progress(EVAL_SETTINGS.progress_every_s),
    )
    print(report.markdown())
    for path in report.write(args.out, args.model.stem):
        print(f"wrote {path}")
    return 0


def dynamics_options(args: argparse.Namespace) -> dict[str, float]:
    """The DynamicsConfig fields the command line sets (the others keep their defaults)."""
    given: dict[str, float | None] = {"latency_s": args.latency, "odom_yaw_drift": args.odom_drift}
    for flag, names in (("odom_scale", ("odom_scale_linear", "odom_scale_angular")),
                        ("odom_noise", ("odom_noise_linear", "odom_noise_angular"))):  # fmt: skip
        values = getattr(args, flag)
        if values is not None:
            given.update(zip(names, values, strict=True))
    return {k: float(v) for k, v in given.items() if v is not None}


def run_dynamics(args: argparse.Namespace) -> int:
    import json

    try:
        import torch
    except ImportError:  # an ONNX model runs without it
        torch = None

    from curinav_ros.core.continuous import DynamicsConfig
    from curinav_ros.core.files import atomic_write_bytes
    from curinav_ros.learning.eval.dynamics import LoopSettings, evaluate_checkpoint_dynamics
    from curinav_ros.learning.eval.evaluation import EVAL_SETTINGS
    from curinav_ros.learning.eval.report import parse_goal_distance, parse_max_steps

    if args.sensor is not None:
        raise ValueError("--sensor is not an option of --dynamics (the profile names the scanner)")
    max_steps = None if args.max_steps is None else parse_max_steps(args.max_steps)
    goal_distance = None if args.goal_distance is None else parse_goal_distance(args.goal_distance)
    if torch is not None:
        torch.set_num_threads(1)  # a batch of tiny forward passes: more threads only contend
    given = {k: v for k, v in (("control_rate_hz", args.control_rate_hz), ("rate_hz", args.rate_hz))
             if v is not None}  # fmt: skip
    loop = LoopSettings(**given, safety=not args.no_shield, goal_in_map=args.goal_in_map)
    dynamics = DynamicsConfig(rotating_scan=args.rotating_scan, **dynamics_options(args))
    dynamics.validate()
    count, episode_file = parse_episodes(args.episodes)
    if episode_file is not None:
        raise ValueError("--dynamics runs the maps' fixed test sets: --episodes takes a number with it")
    report = evaluate_checkpoint_dynamics(
        str(args.model), args.maps if args.maps is not None else BUNDLED_MAPS, args.dynamics, count,
        dynamics, loop, max_steps=max_steps, progress=Progress(EVAL_SETTINGS.progress_every_s),
        goal_distance=goal_distance,
    )  # fmt: skip
    print(report.markdown())
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{args.model.stem}_dynamics_{report.profile}" + ("" if loop.safety else "_noshield")
    texts = {".md": report.markdown() + "\n", ".json": json.dumps(report.to_dict(), indent=1) + "\n"}
    for suffix, text in texts.items():
        path = out / f"{stem}{suffix}"
        atomic_write_bytes(path, lambda f, text=text: f.write(text.encode()))
        print(f"wrote {path}")
    return 0
