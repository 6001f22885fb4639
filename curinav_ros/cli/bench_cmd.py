"""`curinav bench <what>`: speed measurements.

Each benchmark is one entry of ``BENCHMARKS``: name -> (help text, function
that fills in its own sub-subparser and sets ``func``). Add ``train`` or
``policy`` by writing such a function and adding it to the dict.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

Registrar = Callable[[argparse.ArgumentParser], None]


def _add_sim(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--map", default="map1", help="bundled map name or map_server YAML (default map1)")
    parser.add_argument(
        "--seconds", type=float, default=2.0, help="duration of each measurement, s (default 2)"
    )
    parser.add_argument("--batch", type=int, default=64, help="robots in the batched run (default 64)")
    parser.add_argument("--seed", type=int, default=0, help="seed of poses and actions (default 0)")
    parser.set_defaults(func=_run_sim)


def _run_sim(args: argparse.Namespace) -> int:
    from curinav_ros.bench.sim_bench import bench_sim

    if not args.seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {args.seconds}")
    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1, got {args.batch}")
    r = bench_sim(args.map, seconds=args.seconds, batch=args.batch, seed=args.seed)
    batch = int(r["batch"])
    rows = [
        ("laser scans/s (World.scan, B=1 calls, 72 beams)", "laser_scans_per_s", "laser_scans_per_cpu_s"),
        ("naive laser scans/s (pymunk query x72)", "naive_laser_scans_per_s", "naive_laser_scans_per_cpu_s"),
        ("laser speed-up fast/naive", "laser_speedup", "laser_speedup_cpu"),
        ("env steps/s, B=1 (NavSim.step + reset_done)", "env_steps_per_s_b1", "env_steps_per_cpu_s_b1"),
        (f"robot-steps/s, B={batch}", "robot_steps_per_s_batch", "robot_steps_per_cpu_s_batch"),
        (f"robot-steps/s, B={batch}, visit memory", "robot_steps_per_s_batch_visits",
         "robot_steps_per_cpu_s_batch_visits"),
        ("time per step, visit memory / none", "visit_memory_cost", "visit_memory_cost_cpu"),
        (f"robot-steps/s, B={batch}, randomized, 72 beams cast", "robot_steps_per_s_batch_randomized_cast",
         "robot_steps_per_cpu_s_batch_randomized_cast"),
        (f"robot-steps/s, B={batch}, randomized, {int(r['pooled_scanner_readings'])} readings pooled (v2)",
         "robot_steps_per_s_batch_randomized_pooled", "robot_steps_per_cpu_s_batch_randomized_pooled"),
        ("time per step, pooled / cast", "pooled_scanner_cost", "pooled_scanner_cost_cpu"),
    ]
    print(
        f"curinav bench sim: map {args.map} ({int(r['wall_segments'])} wall segments), "
        f"{args.seconds:g} s per measurement, 1 process"
    )
    width = max(len(name) for name, _, _ in rows)
    print(f"  {'':<{width}}  {'per wall s':>12}  {'per CPU s':>12}")
    for name, wall, cpu in rows:
        fmt = "{:,.1f}x" if "speed-up" in name else "{:,.2f}x" if wall.endswith("_cost") else "{:,.0f}"
        print(f"  {name:<{width}}  {fmt.format(r[wall]):>12}  {fmt.format(r[cpu]):>12}")
    if "floorplan_rooms_total_s" in r:
        from curinav_ros.bench.sim_bench import BENCH_FAMILIES as FAMILIES
        from curinav_ros.bench.sim_bench import FLOORPLAN_RESOLUTION, FLOORPLAN_SIZE

        w, h = FLOORPLAN_SIZE
        print(
            f"  generate + index a {w:g} x {h:g} m map ({FLOORPLAN_RESOLUTION:g} m/cell), s: "
            + ", ".join(
                f"{f} {r[f'floorplan_{f}_total_s']:.2f} ({r[f'floorplan_{f}_total_cpu_s']:.2f} CPU s)"
                for f in FAMILIES
            )
        )
        print(
            "    (generate / World / EpisodeSampler: "
            + "; ".join(
                f"{f} {r[f'floorplan_{f}_generate_s']:.2f} / {r[f'floorplan_{f}_world_s']:.2f}"
                f" / {r[f'floorplan_{f}_sampler_s']:.2f}"
                for f in FAMILIES
            )
            + ")"
        )
    if "switch_s" in r:
        from curinav_ros.bench.sim_bench import SWITCH_GOAL_RANGE

        lo, hi = SWITCH_GOAL_RANGE
        print(
            f"  switch B={int(r['switch_batch'])} robots to a prepared {w:g} x {h:g} m map "
            f"(training thread), ms: {1e3 * r['switch_s']:.1f} ({1e3 * r['switch_cpu_s']:.1f} CPU ms); "
            f"with a {lo:g}-{hi:g} m geodesic goal range {1e3 * r['switch_range_s']:.1f} "
            f"({1e3 * r['switch_range_cpu_s']:.1f} CPU ms)"
        )
        print(
            f"    (prepared ahead in the background: {r['switch_prepare_s']:.2f} s per map, "
            f"{r['switch_range_prepare_s']:.2f} s with the goal range's distance fields)"
        )
    print(
        f"  (fast and naive laser agree to {r['laser_max_abs_diff_m']:.1e} m; "
        f"{int(r['cpu_count'])} cores, 1-min load average {r['load_1min_before']:.2f} before the run)"
    )
    return 0


def _add_dynamics(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--map", default="map1", help="bundled map name (default map1)")
    parser.add_argument(
        "--robot", default="turtlebot3_burger", help="robot profile (default turtlebot3_burger)"
    )
    parser.add_argument("--batch", type=int, default=32, help="robots in the batched runs (default 32)")
    parser.add_argument("--model", default="", help="checkpoint (default: the bundled generalist)")
    parser.set_defaults(func=_run_dynamics)


def _run_dynamics(args: argparse.Namespace) -> int:
    from curinav_ros.bench.dynamics_bench import SETTINGS, bench_dynamics

    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1, got {args.batch}")
    r = bench_dynamics(args.map, args.robot, args.batch, args.model)
    b = int(r["batch"])
    print(
        f"curinav bench dynamics: map {args.map}, robot {args.robot} (decisions at "
        f"{r['decision_rate_hz']:.3g} Hz), episodes of at most {SETTINGS.max_steps} decisions; "
        "simulated robot-seconds per wall second"
    )
    rows = [
        ("closed loop (evaluate --dynamics)", "closed_loop"),
        ("physics only (ContinuousSim, 10 ms)", "physics"),
        ("step mode (evaluate; a step = a decision period)", "step_mode"),
    ]
    width = max(len(name) for name, _ in rows)
    print(f"  {'':<{width}}  {'B=1':>10}  {f'B={b}':>10}  {'B=1 CPU':>10}  {f'B={b} CPU':>10}")
    for name, key in rows:
        cells = [r[key + suffix] for suffix in ("_b1", "_batch", "_b1_cpu", "_batch_cpu")]
        print(f"  {name:<{width}}  " + "  ".join(f"{v:>10,.0f}" for v in cells))
    print("  (per wall second; CPU: per CPU second of this process)")
    print(f"  ({int(r['cpu_count'])} cores, 1-min load average {r['load_1min_before']:.2f} before the run)")
    return 0


def _add_train(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config", default="icm_entropy", help="training variant name or YAML path (default icm_entropy)"
    )
    parser.add_argument("--map", default=None, help="training map (default: the config's run.map)")
    parser.add_argument(
        "--seconds", type=float, default=15.0, help="duration of each measurement, s (default 15)"
    )
    parser.add_argument(
        "--warmup", type=float, default=5.0, help="warm-up after every worker's first update, s (default 5)"
    )
    parser.add_argument(
        "--settings",
        nargs="+",
        default=None,
        metavar="WxB",
        help="workers x robots per worker to measure (default: 1x1 2x1 2x16 2x64)",
    )
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="instead: where one worker's time goes per robot-step (simulator / forward / ICM / "
        "backward / optimizer / sync), one worker in this process, for each B of --settings",
    )
    parser.add_argument(
        "--updates", type=int, default=200, help="--breakdown: updates timed per setting (default 200)"
    )
    parser.add_argument(
        "--startup",
        action="store_true",
        help="instead: seconds until every worker of the first --settings has done its first update, "
        "started by the trainer's fork server and by spawn, alternating --repeats times",
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="--startup: measurements per start method (default 3)"
    )
    parser.add_argument(
        "--backend",
        choices=("local", "distributed"),
        default="local",
        help="distributed: each setting on the local backend and as a one-machine torchrun job "
        "(rank 0 the parameter server), then the server's capacity with synthetic workers",
    )
    parser.add_argument(
        "--synthetic",
        type=int,
        nargs="+",
        default=[1, 2, 4],
        metavar="N",
        help="--backend distributed: synthetic workers feeding the server, per capacity measurement "
        "(default 1 2 4)",
    )
    parser.set_defaults(func=_run_train)


def _parse_setting(text: str) -> tuple[int, int]:
    try:
        w, b = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--settings: expected WORKERSxB like 2x16, got {text!r}") from None
    if w < 1 or b < 1:
        raise ValueError(f"--settings: workers and B must be >= 1, got {text!r}")
    return w, b


def _run_train(args: argparse.Namespace) -> int:
    from curinav_ros.bench.train_bench import DEFAULT_SETTINGS, bench_train, load_note
    from curinav_ros.model.config import resolve_train_config

    if not args.seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {args.seconds}")
    if args.warmup < 0:
        raise ValueError(f"--warmup must be >= 0, got {args.warmup}")
    settings = [_parse_setting(s) for s in args.settings] if args.settings else DEFAULT_SETTINGS
    path = resolve_train_config(args.config)
    if args.breakdown:
        return _run_breakdown(path, sorted({b for _, b in settings}), args)
    if args.startup:
        return _run_startup(path, settings[0][0], args)
    if args.backend == "distributed":
        return _run_train_distributed(path, settings, args)
    print(
        f"curinav bench train: {path.name}, {args.seconds:g} s per setting after a "
        f"{args.warmup:g} s warm-up, worker processes only (no evaluator); {load_note()}",
        flush=True,
    )
    print(f"  {'workers':>7}  {'B':>4}  {'env steps/s':>12}  {'updates/s':>10}", flush=True)
    for w, b in settings:
        (r,) = bench_train(path, [(w, b)], seconds=args.seconds, warmup_s=args.warmup, map_name=args.map)
        print(f"  {w:>7}  {b:>4}  {r.env_steps_per_s:>12,.0f}  {r.updates_per_s:>10,.2f}", flush=True)
    print("  (env steps = robot-steps: K x B per update, as in progress.csv)")
    return 0


def _run_startup(path: Path, workers: int, args: argparse.Namespace) -> int:
    from curinav_ros.bench.train_bench import bench_startup, load_note

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    head = f"curinav bench train --startup: {path.name}, {workers} workers, {args.repeats} x each"
    print(f"{head}; {load_note()}", flush=True)
    times = bench_startup(path, workers=workers, repeats=args.repeats, map_name=args.map)
    for method, values in times.items():
        runs = " ".join(f"{v:.2f}" for v in values)
        median = sorted(values)[len(values) // 2]
        print(f"  {method:>10}: median {median:6.2f} s to every first update  ({runs})")
    return 0


def _run_train_distributed(path: Path, settings: list[tuple[int, int]], args: argparse.Namespace) -> int:
    from curinav_ros.bench.distributed_bench import bench_distributed_setting, bench_server_capacity
    from curinav_ros.bench.train_bench import bench_train, load_note

    if any(n < 1 for n in args.synthetic):
        raise ValueError(f"--synthetic: worker counts must be >= 1, got {args.synthetic}")
    print(
        f"curinav bench train --backend distributed: {path.name}, {args.seconds:g} s per setting after a "
        f"{args.warmup:g} s warm-up, workers only (no evaluator); the distributed job is one torchrun "
        f"on loopback, W workers + the server (rank 0); {load_note()}",
        flush=True,
    )
    print(
        f"  {'workers':>7}  {'B':>4}  {'local st/s':>11}  {'distributed st/s':>16}  {'ratio':>6}", flush=True
    )
    for w, b in settings:
        (local,) = bench_train(path, [(w, b)], seconds=args.seconds, warmup_s=args.warmup, map_name=args.map)
        dist = bench_distributed_setting(
            path, w, b, seconds=args.seconds, warmup_s=args.warmup, map_name=args.map
        )
        ratio = dist.env_steps_per_s / local.env_steps_per_s
        rates = f"{local.env_steps_per_s:>11,.0f}  {dist.env_steps_per_s:>16,.0f}"
        print(f"  {w:>7}  {b:>4}  {rates}  {ratio:>6.2f}", flush=True)
    print("  server capacity (synthetic workers: ready-made gradients, no simulator):", flush=True)
    print(f"  {'synthetic workers':>17}  {'applications/s':>14}", flush=True)
    for n in args.synthetic:
        cap = bench_server_capacity(path, n, seconds=args.seconds, warmup_s=args.warmup)
        print(f"  {n:>17}  {cap.updates_per_s:>14,.1f}", flush=True)
    print("  (env steps = robot-steps: K x B per update, as in progress.csv)")
    return 0


def _run_breakdown(path: Path, batches: list[int], args: argparse.Namespace) -> int:
    from curinav_ros.bench.train_bench import bench_breakdown, load_note
    from curinav_ros.model.config import TrainConfig

    if args.updates < 1:
        raise ValueError(f"--updates must be >= 1, got {args.updates}")
    config = TrainConfig.from_yaml(path)
    if args.map is not None:
        config = replace(config, run=replace(config.run, map=args.map))
    print(
        f"curinav bench train --breakdown: {path.name} (K = {config.a3c.rollout_steps}), one worker in "
        f"this process, {args.updates} updates per B; microseconds per robot-step; {load_note()}",
        flush=True,
    )
    rows = [bench_breakdown(config, b, updates=args.updates) for b in batches]
    phases = list(rows[0].phases)
    print("  " + "  ".join([f"{'B':>4}", f"{'steps/s':>8}", *(f"{p:>9}" for p in phases), f"{'total':>7}"]))
    for r in rows:
        cells = [f"{r.robots_per_worker:>4}", f"{r.env_steps / r.seconds:>8,.0f}"]
        cells += [f"{r.us_per_step(p):>9.1f}" for p in phases]
        cells.append(f"{1e6 * r.seconds / r.env_steps:>7.1f}")
        print("  " + "  ".join(cells), flush=True)
    print("  (forward: the policy during the rollout; backward: returns, the batched re-forward and its")
    print("   backward; optimizer: the shared Adam step; sync: copying the shared weights)")
    return 0


def _add_policy(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model", default="", help="policy checkpoint or its ONNX export (default: the bundled generalist)"
    )
    parser.add_argument("--samples", type=int, default=2000, help="scans per scanner shape (default 2000)")
    parser.add_argument(
        "--domain-id", type=int, default=59, help="ROS domain id of the in-process node (default 59)"
    )
    parser.add_argument(
        "--robot", default="", help="robot profile (name or YAML): the node with smoothing and the shield "
        "on (trigger timer), and the control loop's jitter (default: none, trigger scan)",
    )  # fmt: skip
    parser.add_argument(
        "--jitter-seconds", type=float, default=10.0,
        help="with --robot: seconds the node spins to measure the control loop's jitter (default 10)",
    )  # fmt: skip
    parser.set_defaults(func=_run_policy)


def _run_policy(args: argparse.Namespace) -> int:
    from curinav_ros.bench.policy_bench import TARGET_P99_MS, bench_policy, load_note

    if args.samples < 100:
        raise ValueError(f"--samples must be >= 100, got {args.samples}")
    if args.robot and not args.jitter_seconds > 0.0:
        raise ValueError(f"--jitter-seconds must be > 0, got {args.jitter_seconds}")
    jitter: list = []
    results = bench_policy(args.model, args.samples, args.domain_id, robot=args.robot,
                           jitter_s=args.jitter_seconds, jitter=jitter)  # fmt: skip
    path = (
        f"robot {args.robot}: scan callback with the shield's points, decision, one control period "
        "(ramp, shield, publish Twist)"
        if args.robot
        else "deserialise LaserScan, adapt, observe, policy forward pass, publish Twist"
    )
    print(
        f"curinav bench policy: policy_node scan-to-command latency ({path}), {args.samples} scans per "
        f"shape; {load_note()}"
    )
    print(f"  {'scanner':<18}  {'p50 ms':>7}  {'p99 ms':>7}  {'max ms':>7}  {'p99 CPU ms':>10}")
    for r in results:
        shape = f"{r.readings} x {r.fov_deg:g} deg"
        print(f"  {shape:<18}  {r.p50_ms:>7.3f}  {r.p99_ms:>7.3f}  {r.max_ms:>7.3f}  {r.cpu_p99_ms:>10.3f}")
    worst = max(r.p99_ms for r in results)
    verdict = "meets" if worst <= TARGET_P99_MS else "misses"
    print(
        f"  worst p99 {worst:.3f} ms {verdict} the {TARGET_P99_MS:g} ms target "
        "(wall clock; 'CPU' is this thread's CPU time, i.e. without waiting for other processes)"
    )
    for j in jitter:
        print(
            f"  control loop at {j.control_rate_hz:g} Hz over {j.seconds:g} s: {j.intervals} intervals, mean "
            f"{j.mean_ms:.2f} ms, |interval - period| p99 {j.p99_dev_ms:.2f} ms, max {j.max_dev_ms:.2f} ms"
        )
    return 0


def _add_solve(parser: argparse.ArgumentParser) -> None:
    from curinav_ros.cli.train_cmd import DEFAULT_CONFIG

    parser.add_argument(
        "--config", default=DEFAULT_CONFIG, help="training variant name or YAML path (default: %(default)s)"
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="run seeds (default 1 2 3)")
    parser.add_argument(
        "--target", type=float, default=0.98, help="success ratio on validation and test (default 0.98)"
    )
    parser.add_argument(
        "--max-wall-s", type=float, default=1200.0, help="give a seed up after this many s (default 1200)"
    )
    parser.add_argument("--out", default="runs/bench_solve", help="run directories and solve.json")
    parser.add_argument("--quiet", action="store_true", help="no progress lines of the runs")
    parser.set_defaults(func=_run_solve)


def _run_solve(args: argparse.Namespace) -> int:
    from curinav_ros.bench.solve_bench import bench_solve, median_seconds
    from curinav_ros.bench.train_bench import load_note
    from curinav_ros.model.config import TrainConfig, resolve_train_config

    if not 0 < args.target <= 1:
        raise ValueError(f"--target must be a success ratio in (0, 1], got {args.target}")
    if not args.max_wall_s > 0:
        raise ValueError(f"--max-wall-s must be > 0, got {args.max_wall_s}")
    path = resolve_train_config(args.config)
    config = TrainConfig.from_yaml(path)
    print(
        f"curinav bench solve: {path.name}, seeds {' '.join(map(str, args.seeds))}, target "
        f"{100 * args.target:g} % on validation and on the {config.run.map} test set; {load_note()}",
        flush=True,
    )
    results = bench_solve(
        config, args.seeds, Path(args.out), args.target, args.max_wall_s, progress=not args.quiet
    )
    header = f"  {'seed':>4}  {'solved at s':>11}  {'env steps':>11}  {'first val. s':>12}"
    print(header + "  tested best.pt (val./test %)")
    for r in results:
        solved = f"{r.wall_seconds:11.0f}" if r.solved else f"{'never':>11}"
        first = f"{r.first_validation_s:12.0f}" if r.first_validation_s is not None else f"{'never':>12}"
        tested = ", ".join(f"{c.validation_pct:.1f}/{c.test_pct:.1f}" for c in r.candidates) or "-"
        print(f"  {r.seed:>4}  {solved}  {r.env_steps:>11,}  {first}  {tested}")
    median = median_seconds(results)
    print(f"  median time to solve: {median:.0f} s" if median != float("inf") else "  median: not solved")
    print(f"  (wrote {Path(args.out) / 'solve.json'})")
    return 0


def _add_soak(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--minutes", type=float, default=30.0, help="duration, minutes (default 30)")
    parser.add_argument("--rate", type=float, default=10.0, help="sim_node realtime rate, Hz (default 10)")
    parser.add_argument("--domain-id", type=int, default=61, help="ROS domain id of the run (default 61)")
    parser.add_argument("--log-dir", default="", help="node logs (default: a temporary directory)")
    parser.set_defaults(func=_run_soak)


def _run_soak(args: argparse.Namespace) -> int:
    from curinav_ros.bench.soak_bench import LATE_FACTOR, bench_soak
    from curinav_ros.bench.train_bench import load_note

    if not args.minutes > 0:
        raise ValueError(f"--minutes must be > 0, got {args.minutes}")
    if not 0.1 <= args.rate <= 100.0:
        raise ValueError(f"--rate must be in [0.1, 100] Hz, got {args.rate}")
    print(
        f"curinav bench soak: sim_node (realtime, {args.rate:g} Hz) + policy_node (trigger scan) over "
        f"localhost DDS, domain {args.domain_id}, {args.minutes:g} min; {load_note()}",
        flush=True,
    )
    r = bench_soak(args.minutes, args.rate, args.domain_id, log_dir=args.log_dir)
    lat = r.latency_ms
    missed = max(0, r.expected_scans - r.scans)
    print(
        f"  scans {r.scans:,} of {r.expected_scans:,} expected ({missed:,} missed); "
        f"late cycles (> {LATE_FACTOR:g} periods) {r.late_cycles}"
    )
    print(f"  commands {r.commands:,}; scans without a command before the next scan {r.unanswered_scans}")
    print(
        f"  scan-to-command latency ms: p50 {lat['p50']:.2f}  p99 {lat['p99']:.2f}  "
        f"p99.9 {lat['p999']:.2f}  max {lat['max']:.2f}"
    )
    for name, (end, growth) in r.rss_mb.items():
        print(f"  {name}: RSS {end:.1f} MB at the end, growth {growth:+.3f} MB/min")
    return 0


BENCHMARKS: dict[str, tuple[str, Registrar]] = {
    "sim": ("simulator speed: laser, env steps at B=1 and batched", _add_sim),
    "train": ("training throughput: env steps/s and updates/s of the A3C workers", _add_train),
    "policy": ("policy_node scan-to-command latency p50/p99", _add_policy),
    "dynamics": (
        "continuous-time evaluation: simulated robot-seconds per wall second, beside the step mode",
        _add_dynamics,
    ),
    "soak": ("sim_node + policy_node over DDS for minutes: late cycles, latency, RSS growth", _add_soak),
    "solve": ("wall time until a best.pt reaches the target on validation and test, per seed", _add_solve),
}


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bench", help="speed measurements")
    sub = parser.add_subparsers(dest="bench", required=True, metavar="WHAT")
    for name, (help_text, register) in BENCHMARKS.items():
        register(sub.add_parser(name, help=help_text, description=help_text))
