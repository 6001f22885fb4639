"""Figures: training curves over runs (the paper's Fig. 4) and evaluation
trajectories drawn on a map. Matplotlib with the Agg backend; images are
written atomically."""

from __future__ import annotations

import csv
import math
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from curinav_ros.learning.experiments.stats import ci_half_width
from curinav_ros.viz import draw_map, frame_map, pyplot, save_figure

GRID_POINTS = 200
OUTCOME_COLOURS = {"success": "tab:green", "collision": "tab:red", "timeout": "tab:orange"}


FIG4_COLUMNS = ("avg_reward", "avg_steps")  # the paper's Fig. 4
# `curinav plot`'s default: did it learn to reach the goal, then the paper's two curves
PLOT_COLUMNS = ("success_ratio", *FIG4_COLUMNS)
# axis labels of the progress.csv columns most often plotted; others are labelled by name
COLUMN_LABELS = {
    "avg_reward": "average reward",
    "avg_steps": "average steps",
    "success_ratio": "validation success",
    "turn_ratio": "turn actions / all (training)",
    "intrinsic_clip_ratio": "clipped R_i / all (training)",
    "mean_intrinsic_reward": "mean intrinsic reward",
    "train_success_ratio": "training-episode success",
    "policy_entropy": "policy entropy",
}


@dataclass
class RunCurve:
    path: Path
    variant: str
    env_steps: np.ndarray
    columns: dict[str, np.ndarray]  # progress.csv column -> values, in env-steps order


def read_run(run_dir: str | Path, columns: tuple[str, ...] = FIG4_COLUMNS) -> RunCurve:
    """``columns`` of a run directory's progress.csv (and the variant name from its config.yaml)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run directory")
    progress = run_dir / "progress.csv"
    if not progress.is_file():
        raise FileNotFoundError(f"{run_dir}: no progress.csv (not a `curinav train` run directory?)")
    with progress.open(newline="") as f:
        rows = list(csv.DictReader(f))
    needed = ("env_steps", *columns)
    if not rows:
        raise ValueError(f"{progress}: no evaluations recorded yet (header only or empty)")
    missing = [k for k in needed if k not in rows[0]]
    if missing:
        raise ValueError(f"{progress}: missing column(s) {', '.join(missing)}")
    try:
        cols = {k: np.array([float(r[k]) for r in rows]) for k in needed}
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{progress}: non-numeric value ({exc})") from None
    order = np.argsort(cols["env_steps"], kind="stable")
    variant = run_dir.name
    config = run_dir / "config.yaml"
    if config.is_file():
        try:
            doc = yaml.safe_load(config.read_text())
        except yaml.YAMLError as exc:
            raise ValueError(f"{config}: not valid YAML: {exc}") from None
        if isinstance(doc, dict) and doc.get("variant"):
            variant = str(doc["variant"])
    return RunCurve(run_dir, variant, cols["env_steps"][order], {k: cols[k][order] for k in columns})


def group_runs(runs: list[RunCurve]) -> OrderedDict[str, list[RunCurve]]:
    groups: OrderedDict[str, list[RunCurve]] = OrderedDict()
    for run in runs:
        groups.setdefault(run.variant, []).append(run)
    return groups


def aggregate(runs: list[RunCurve], key: str, points: int = GRID_POINTS) -> tuple[np.ndarray, ...]:
    """(grid, mean, low, high, band name) of ``key`` over ``runs``, each run linearly
    interpolated on a common env-steps grid spanning the range all runs cover.

    Band: the 95 % Student-t interval of the mean (t_{0.975}·SEM) with >= 3 runs,
    min–max with 2, none (low = high = mean) with 1.
    """
    lo = max(float(r.env_steps[0]) for r in runs)
    hi = min(float(r.env_steps[-1]) for r in runs)
    if hi < lo:  # runs that do not overlap: fall back to the union, clamped at the ends
        lo = min(float(r.env_steps[0]) for r in runs)
        hi = max(float(r.env_steps[-1]) for r in runs)
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([lo])
    ys = np.stack([np.interp(grid, r.env_steps, r.columns[key]) for r in runs])
    mean = ys.mean(axis=0)
    n = len(runs)
    if n >= 3:
        half = ci_half_width(ys.std(axis=0, ddof=1), n)
        return grid, mean, mean - half, mean + half, "mean ± t·SEM"
    if n == 2:
        return grid, mean, ys.min(axis=0), ys.max(axis=0), "mean, min–max"
    return grid, mean, mean, mean, "single run"


# Every figure of this file is written through this name (a test can wrap it to keep the figure).
_save = save_figure

def plot_curves(
    run_dirs: list[str | Path], output: str | Path, dpi: int = 150, columns: tuple[str, ...] = FIG4_COLUMNS
) -> Path:
    """``columns`` of the periodic evaluations (default: average reward and average
    steps, the paper's Fig. 4) against env steps, one panel per column and one line
    and band per variant (runs grouped by config.yaml's variant). A variant of one
    run is drawn through its own evaluations, each a marker: two evaluations are
    two points, not a trend."""
    if not run_dirs:
        raise ValueError("no run directories given")
    if not columns:
        raise ValueError("no columns to plot")
    groups = group_runs([read_run(d, columns) for d in run_dirs])
    plt = pyplot()
    rows = math.ceil(len(columns) / 2)
    fig, axes = plt.subplots(rows, min(2, len(columns)), figsize=(11.0, 4.2 * rows), squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(columns) :]:
        ax.set_visible(False)
    colours = plt.get_cmap("tab10")
    for k, (variant, runs) in enumerate(groups.items()):
        c = colours(k % 10)
        for ax, key in zip(axes, columns, strict=False):
            if len(runs) == 1:
                (run,) = runs
                label = f"{variant} (n=1; {len(run.env_steps)} evaluations)"
                ax.plot(run.env_steps, run.columns[key], color=c, lw=1.2, marker="o", ms=3.5, label=label)
                continue
            grid, mean, low, high, band = aggregate(runs, key)
            ax.plot(grid, mean, color=c, lw=1.6, label=f"{variant} (n={len(runs)}; {band})")
            ax.fill_between(grid, low, high, color=c, alpha=0.2, lw=0)
    for ax, key in zip(axes, columns, strict=False):
        ax.set_xlabel("environment steps")
        ax.set_ylabel(COLUMN_LABELS.get(key, key))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    what = "Periodic greedy evaluations during training" if columns == FIG4_COLUMNS else "progress.csv"
    sizes = {len(runs) for runs in groups.values()}
    shaded = []
    if any(n >= 3 for n in sizes):
        shaded.append("95% CI of the mean (Student t, ≥3 runs)")
    if 2 in sizes:
        shaded.append("min–max (2 runs)")
    notes = ["shaded: " + " or ".join(shaded)] if shaded else []
    if 1 in sizes:
        notes.append("markers: the evaluations of a single run")
    fig.suptitle("; ".join([what, *notes]), fontsize=9)
    fig.tight_layout()
    path = _save(fig, output, dpi)
    return path


def outcome(result, i: int) -> str:
    if result.success[i]:
        return "success"
    if result.collision[i]:
        return "collision"
    return "timeout"


def _greedy_paths(
    checkpoint: str | Path,
    map_name: str,
    episodes: int,
    goal_distance: tuple[float, float] | None,
    max_steps: int | str | None,
    sensor: str | None,
) -> tuple[list, object, object]:
    """(episodes, the evaluation with its paths, the simulator config) of ``checkpoint`` on
    the first ``episodes`` of ``map_name``'s fixed test set, as `curinav evaluate` runs them
    with the same options (report.evaluation_config)."""
    from curinav_ros.learning.eval.episodes import stored_geodesics
    from curinav_ros.learning.eval.evaluation import evaluate
    from curinav_ros.learning.eval.report import evaluation_config, evaluation_episodes
    from curinav_ros.model.checkpoint import build_models, load_checkpoint

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    data = load_checkpoint(checkpoint)
    model, _ = build_models(data)
    model.eval()
    sim = evaluation_config(data["train_config_obj"].sim, max_steps, sensor)
    eps = evaluation_episodes(map_name, episodes, goal_distance)
    result = evaluate(model, map_name, eps, sim, record_paths=True, geodesic=stored_geodesics(map_name, eps))
    return eps, result, sim


def _draw_episode(ax, ep, path: np.ndarray, kind: str) -> None:
    c = OUTCOME_COLOURS[kind]
    ax.plot([ep.x, ep.goal_x], [ep.y, ep.goal_y], color=c, lw=0.5, ls=":", alpha=0.6)
    ax.plot(path[:, 0], path[:, 1], color=c, lw=1.2, alpha=0.9)
    ax.plot([ep.x], [ep.y], marker="o", ms=4, color=c, mec="black", mew=0.5)
    ax.plot([ep.goal_x], [ep.goal_y], marker="*", ms=9, color=c, mec="black", mew=0.5)
    if kind == "collision":
        ax.plot([path[-1, 0]], [path[-1, 1]], marker="x", ms=6, color="black")


def _map_grid(map_name: str):
    from curinav_ros.core.maps import load_map
    from curinav_ros.learning.eval.episodes import map_source

    return load_map(map_source(map_name))


def plot_episodes(
    checkpoint: str | Path,
    map_name: str,
    output: str | Path,
    episodes: int = 20,
    dpi: int = 150,
    goal_distance: tuple[float, float] | None = None,
    max_steps: int | str | None = None,
    sensor: str | None = None,
) -> tuple[Path, dict[str, int]]:
    """Greedy evaluation trajectories of ``checkpoint`` on the first ``episodes``
    of ``map_name``'s fixed test set, coloured by outcome; returns (path, counts).
    The episodes and the simulator are `curinav evaluate`'s with the same options
    (``goal_distance``, ``max_steps``, ``sensor``; report.evaluation_config)."""
    from curinav_ros.learning.eval.report import step_cap_text

    eps, result, sim = _greedy_paths(checkpoint, map_name, episodes, goal_distance, max_steps, sensor)
    plt = pyplot()
    grid = _map_grid(map_name)
    width, height = grid.size_m
    fig, ax = plt.subplots(figsize=(8.6, 6.4 * height / width + 0.8))
    draw_map(ax, grid)
    counts = {k: 0 for k in OUTCOME_COLOURS}
    for i, (ep, path) in enumerate(zip(eps, result.paths, strict=True)):
        kind = outcome(result, i)
        counts[kind] += 1
        _draw_episode(ax, ep, path, kind)
    handles = [
        plt.Line2D([], [], color=OUTCOME_COLOURS[k], lw=2, label=f"{k}: {counts[k]}") for k in OUTCOME_COLOURS
    ]
    handles += [
        plt.Line2D([], [], ls="", marker="o", color="grey", mec="black", label="start"),
        plt.Line2D([], [], ls="", marker="*", ms=9, color="grey", mec="black", label="goal"),
        plt.Line2D([], [], ls="", marker="x", color="black", label="collision point"),
        plt.Line2D([], [], ls=":", color="grey", label="start–goal pair"),
    ]
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    frame_map(ax, grid)
    cap = step_cap_text(sim.task.max_steps_eval, sim.task.step_cap_per_geodesic)
    goals = "" if goal_distance is None else f", goals {goal_distance[0]:g}-{goal_distance[1]:g} m"
    ax.set_title(
        f"{Path(checkpoint).name} on {grid.name}: {len(eps)} test episodes{goals}\ngreedy, {cap}"
        + (f", sensor {sensor}" if sensor else ""),
        fontsize=10,
    )
    fig.tight_layout()
    out = _save(fig, output, dpi)
    return out, counts


def plot_episode_pairs(
    checkpoint: str | Path,
    solver: str | Path,
    map_name: str,
    output: str | Path,
    episodes: int = 100,
    show: int = 2,
    dpi: int = 150,
    goal_distance: tuple[float, float] | None = None,
    max_steps: int | str | None = None,
    sensor: str | None = None,
) -> tuple[Path, list[tuple[int, str, str]]]:
    """The first ``show`` of ``map_name``'s first ``episodes`` test episodes that
    ``checkpoint`` fails and ``solver`` solves, each a row of two panels (the same
    episode, either model's greedy path). Returns (path, [(episode index, outcome of
    checkpoint, outcome of solver), ...]); ValueError when there is no such episode."""
    if show < 1:
        raise ValueError(f"--show must be >= 1, got {show}")
    eps, failed, _ = _greedy_paths(checkpoint, map_name, episodes, goal_distance, max_steps, sensor)
    _, solved, _ = _greedy_paths(solver, map_name, episodes, goal_distance, max_steps, sensor)
    picked = [(i, outcome(failed, i), outcome(solved, i)) for i in range(len(eps))
              if outcome(failed, i) != "success" and outcome(solved, i) == "success"][:show]  # fmt: skip
    if not picked:
        raise ValueError(
            f"none of the first {len(eps)} episodes on {map_name} is failed by {Path(checkpoint).name} "
            f"and solved by {Path(solver).name}"
        )
    plt = pyplot()
    grid = _map_grid(map_name)
    width, height = grid.size_m
    fig, axes = plt.subplots(len(picked), 2, figsize=(9.0, len(picked) * (4.2 * height / width + 0.6)),
                             squeeze=False)  # fmt: skip
    for row, (i, kind_a, kind_b) in enumerate(picked):
        for col, (model, result, kind) in enumerate(((checkpoint, failed, kind_a), (solver, solved, kind_b))):
            ax = axes[row][col]
            draw_map(ax, grid)
            _draw_episode(ax, eps[i], result.paths[i], kind)
            frame_map(ax, grid)
            ax.set_title(f"{Path(model).name}, episode {i} ({result.geodesic[i]:.1f} m): {kind}, "
                         f"{int(result.steps[i])} steps", fontsize=8)  # fmt: skip
    fig.tight_layout()
    out = _save(fig, output, dpi)
    return out, picked
