"""Arms over seeds: per-seed rows and the mean with its 95 % Student-t interval on every
evaluation set, from the committed evaluation reports (``curinav seeds-table INDEX``).

An index (YAML) names, for each arm and seed, the `curinav evaluate` JSON reports of that
run's model:

    title: ICM+Entropy against Entropy only, the generalist recipe
    arms:
      icm_entropy:
        1: {maps: docs/results/....json, heldout: ....json, halls: ....json}
      entropy:
        1: {...}

``maps`` holds map1-map4, ``heldout`` the held-out suite (its family and suite rows and its
distance bands), ``halls`` the two evaluation halls, ``lds01`` map1-map4 again with
``--sensor lds01`` (the LDS-01's LaserScan through the scan adapter); paths are relative to the repository
(the index's folder's parents are searched up to the first that holds them). The table
says, for each set, whether the two arms' intervals overlap, and which arm has the better
held-out suite mean. Torch-free: it reads JSON only.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from curinav_ros.core.config import ConfigError, read_yaml
from curinav_ros.learning.experiments.stats import mean_ci

REPORTS = ("maps", "heldout", "halls", "lds01")
SUITE_ROW = "heldout (30 maps)"
# (report, row label in its JSON, the set's name in the table); bands: the suite's distance bands
SETS: tuple[tuple[str, str, str], ...] = (
    ("maps", "map1", "map1, 400 steps"),
    ("maps", "map2", "map2, 400 steps"),
    ("maps", "map3", "map3, 400 steps"),
    ("maps", "map4", "map4, 400 steps"),
    ("heldout", "heldout/rooms* (10 maps)", "held-out rooms (10 maps)"),
    ("heldout", "heldout/hall* (10 maps)", "held-out halls (10 maps)"),
    ("heldout", "heldout/angled* (10 maps)", "held-out angled (10 maps)"),
    ("heldout", SUITE_ROW, "**held-out suite (30 maps)**"),
    ("bands", "0-3", "held-out, goals 0-3 m"),
    ("bands", "3-7", "held-out, goals 3-7 m"),
    ("bands", "7-15", "held-out, goals 7-15 m"),
    ("bands", ">= 15", "held-out, goals >= 15 m"),
    ("halls", "halls/hall_30x15", "hall 30 x 15 m, goals 0-15 m"),
    ("halls", "halls/hall_40x30", "hall 40 x 30 m (SLAM look), goals 0-15 m"),
    ("lds01", "map1", "map1, 400 steps, LDS-01"),
    ("lds01", "map2", "map2, 400 steps, LDS-01"),
    ("lds01", "map3", "map3, 400 steps, LDS-01"),
    ("lds01", "map4", "map4, 400 steps, LDS-01"),
)
HEADLINE = SUITE_ROW  # the set that picks the default model


@dataclass(frozen=True)
class Run:
    arm: str
    seed: int
    reports: dict[str, Path]  # report kind -> its JSON


def read_index(path: Path) -> tuple[str, list[Run]]:
    """The index's title and runs; ConfigError naming the file and the entry otherwise."""
    doc = read_yaml(path)
    if not isinstance(doc, dict) or not isinstance(doc.get("arms"), dict) or not doc["arms"]:
        raise ConfigError(f"{path}: expected a mapping with 'arms': {{arm: {{seed: {{report: json}}}}}}")
    root = _root(path)
    runs = []
    for arm, seeds in doc["arms"].items():
        if not isinstance(seeds, dict) or not seeds:
            raise ConfigError(f"{path}: arms.{arm}: expected a mapping of seed -> reports")
        for seed, reports in seeds.items():
            where = f"{path}: arms.{arm}.{seed}"
            if not isinstance(seed, int) or isinstance(seed, bool):
                raise ConfigError(f"{where}: a seed is an integer")
            if not isinstance(reports, dict) or not reports or set(reports) - set(REPORTS):
                raise ConfigError(f"{where}: expected a mapping of {', '.join(REPORTS)} -> JSON path")
            files = {kind: root / str(rel) for kind, rel in reports.items()}
            for kind, file in files.items():
                if not file.is_file():
                    raise ConfigError(f"{where}.{kind}: no such file {file}")
            runs.append(Run(str(arm), seed, files))
    return str(doc.get("title", "Arms over seeds")), runs


def _root(index: Path) -> Path:
    """The repository the index's paths are relative to: the nearest parent with a
    setup.py, or the index's own folder."""
    for parent in index.resolve().parents:
        if (parent / "setup.py").is_file():
            return parent
    return index.resolve().parent


def run_values(run: Run) -> dict[str, float]:
    """Set label -> success % of one run, for the sets its reports hold."""
    docs = {kind: _load(file) for kind, file in run.reports.items()}
    rows: dict[str, dict[str, float]] = {}  # report -> row label -> success %
    for kind, doc in docs.items():
        rows[kind] = {r["map"]: float(r["success_pct"]) for r in doc["maps"]}
    if "heldout" in docs:
        bands = docs["heldout"].get("distance_bands", [])
        rows["bands"] = {r["band"]: float(r["success_pct"]) for r in bands if r.get("map") == SUITE_ROW}
    return {label: rows[report][row] for report, row, label in SETS if row in rows.get(report, {})}


def _load(path: Path) -> dict[str, Any]:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not an evaluation report: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("maps"), list):
        raise ConfigError(f"{path}: not an evaluation report (no 'maps' list)")
    return doc


def _interval(values: list[float]) -> tuple[float, float]:
    mean, half = mean_ci(values)
    return mean - half, mean + half


def seed_table(index: Path) -> str:
    """The markdown table of ``index``: per set, each arm's seeds and mean ± 95 % CI."""
    title, runs = read_index(index)
    arms = list(dict.fromkeys(r.arm for r in runs))
    by_arm = {arm: sorted((r for r in runs if r.arm == arm), key=lambda r: r.seed) for arm in arms}
    values = {(r.arm, r.seed): run_values(r) for r in runs}
    head = ["set"]
    for arm in arms:
        seeds = "/".join(f"s{r.seed}" for r in by_arm[arm])
        head += [f"{arm}: {seeds}", f"{arm}: mean ± 95 % CI"]
    overlap_column = len(arms) == 2
    if overlap_column:
        head.append("intervals overlap")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" + "---:|" * (len(head) - 1)]
    means: dict[tuple[str, str], float] = {}
    for _, _, label in SETS:
        cells = [label]
        intervals = []
        for arm in arms:
            got = [values[(arm, r.seed)].get(label) for r in by_arm[arm]]
            if all(g is None for g in got):
                cells += ["", ""]
                intervals.append(None)
                continue
            success = [g for g in got if g is not None]
            cells.append(" / ".join("–" if g is None else f"{g:.1f}" for g in got))
            mean, half = mean_ci(success)
            means[(arm, label)] = mean
            cells.append(f"{mean:.1f}" + ("" if math.isnan(half) else f" ± {half:.1f}"))
            intervals.append(_interval(success) if len(success) >= 2 else None)
        if overlap_column:
            a, b = intervals
            cells.append("" if a is None or b is None else ("yes" if a[0] <= b[1] and b[0] <= a[1] else "no"))
        if any(c for c in cells[1:]):
            lines.append("| " + " | ".join(cells) + " |")
    headline = next(label for _, row, label in SETS if row == HEADLINE)
    ranked = sorted((means[(arm, headline)], arm) for arm in arms if (arm, headline) in means)
    counts = ", ".join(f"{arm} {len(by_arm[arm])}" for arm in arms)
    text = [
        f"# {title}", "",
        f"Success % of each run's model per evaluation set; seeds per arm: {counts}. The mean's "
        "interval is the 95 % Student-t interval over seeds (none with one seed).", "",
        *lines, "",
    ]  # fmt: skip
    if ranked:
        best_mean, best = ranked[-1]
        text.append(f"Better held-out suite mean: {best} ({best_mean:.1f} %).")
    try:
        shown = index.resolve().relative_to(_root(index)).as_posix()
    except ValueError:
        shown = index.name
    text.append(f"Regenerate: `curinav seeds-table {shown}`.")
    return "\n".join(text) + "\n"
