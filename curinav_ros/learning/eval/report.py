"""`curinav evaluate`: a checkpoint on the fixed test sets of several maps, as a
table shaped like the paper's Tables I/II (Markdown, CSV and JSON)."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from curinav_ros.core.config import SENSOR_PRESETS, RandomizationConfig, SimConfig
from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.core.task import Episode
from curinav_ros.learning.eval.episodes import (
    EVAL_SEED,
    SAMPLING_CONFIG,
    expand,
    fixed_test_set,
    goal_distance_episodes,
    is_suite_name,
    map_source,
    read_episode_file,
    stored_geodesics,
    suite_rows,
)
from curinav_ros.learning.eval.evaluation import EVAL_SETTINGS, EvalResult, evaluate, merged
from curinav_ros.model.config import TrainConfig
from curinav_ros.runtime.models import PolicyBackend, is_onnx

# Columns of the CSV (and keys of each JSON row), in order.
CSV_FIELDS = [
    "map",
    "episodes",
    "success_pct",
    "spl_pct",
    "steps_mean",
    "steps_std",
    "steps_success_mean",
    "steps_success_std",
    "collision_pct",
    "timeout_pct",
    "reward_mean",
]


@dataclass
class EvalReport:
    checkpoint: str
    variant: str
    train_map: str
    env_steps: int
    updates: int
    max_steps: int
    rows: list[dict[str, Any]] = field(default_factory=list)  # one summary per map
    results: list[EvalResult] = field(default_factory=list)
    # The generalization options (empty / None: the paper's protocol, and the tables and
    # JSON keys are exactly as without them).
    step_cap_per_geodesic: float = 0.0  # k of the distance-scaled cap, 0 = fixed max_steps
    sensor: str = ""  # a SENSOR_PRESETS name
    goal_distance: tuple[float, float] | None = None  # m, the episodes' geodesic range
    episode_file: str = ""  # --episodes FILE: exactly the episodes of that file
    bands: list[dict[str, Any]] = field(default_factory=list)  # success by distance band

    def options(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.step_cap_per_geodesic > 0:
            out["step_cap_per_geodesic"] = self.step_cap_per_geodesic
        if self.sensor:
            out["sensor"] = self.sensor
        if self.goal_distance is not None:
            out["goal_distance_m"] = list(self.goal_distance)
        if self.episode_file:
            out["episode_file"] = self.episode_file
        return out

    def to_dict(self) -> dict[str, Any]:
        extra: dict[str, Any] = self.options()
        if self.bands:
            extra["distance_bands"] = [{k: _json_number(v) for k, v in b.items()} for b in self.bands]
        return {
            "checkpoint": self.checkpoint,
            "variant": self.variant,
            "train_map": self.train_map,
            "env_steps": self.env_steps,
            "updates": self.updates,
            "policy": "greedy (argmax)",
            "max_steps": self.max_steps,
            "episode_seed": None if self.episode_file else EVAL_SEED,
            "maps": [{k: _json_number(row[k]) for k in CSV_FIELDS} for row in self.rows],
            **extra,
        }

    def markdown(self) -> str:
        cap = step_cap_text(self.max_steps, self.step_cap_per_geodesic)
        episodes = "fixed episode set"
        if self.goal_distance is not None:
            lo, hi = self.goal_distance
            episodes = f"fixed episode set with geodesic start-goal distances in [{lo:g}, {hi:g}] m"
        seed = f" (seed {EVAL_SEED})"
        if self.episode_file:
            episodes, seed = f"the episodes of `{self.episode_file}`", ""
        sensor = f", simulated scanner `{self.sensor}` through the scan adapter" if self.sensor else ""
        head = (
            f"Checkpoint `{self.checkpoint}` (variant {self.variant}, trained on {self.train_map}, "
            f"{self.env_steps:,} env steps, {self.updates:,} updates); greedy policy, "
            f"{cap}, {episodes}{seed}{sensor}. SPL (success weighted "
            "by path length, Anderson et al. 2018): mean of S l / max(p, l), l the geodesic start-goal "
            "distance, p the driven path length.\n\n"
        )
        lines = [
            "| Map | Episodes | Success (%) | SPL (%) | Steps, all (mean ± std) "
            "| Steps, successful (mean ± std) | Collision (%) | Timeout (%) |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            ok = (
                f"{r['steps_success_mean']:.1f} ± {r['steps_success_std']:.1f}"
                if not math.isnan(r["steps_success_mean"])
                else "–"
            )
            lines.append(
                f"| {r['map']} | {r['episodes']} | {r['success_pct']:.1f} | {r['spl_pct']:.1f} | "
                f"{r['steps_mean']:.1f} ± {r['steps_std']:.1f} | {ok} | "
                f"{r['collision_pct']:.1f} | {r['timeout_pct']:.1f} |"
            )
        text = head + "\n".join(lines) + "\n"
        if self.bands:
            text += (
                "\nSuccess by geodesic start-goal distance (maps with a side over "
                f"{EVAL_SETTINGS.band_min_side:g} m; a held-out suite over all its maps):\n\n"
                "| Map | Distance (m) | Episodes | Success (%) | Collision (%) | Timeout (%) |\n"
                "|---|---|---:|---:|---:|---:|\n"
            )
            for b in self.bands:
                text += (
                    f"| {b['map']} | {b['band']} | {b['episodes']} | {_pct(b['success_pct'])} | "
                    f"{_pct(b['collision_pct'])} | {_pct(b['timeout_pct'])} |\n"
                )
        return text

    def csv(self) -> str:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
        writer.writeheader()
        for r in self.rows:
            writer.writerow(
                {k: (r[k] if isinstance(r[k], (int, str)) else f"{r[k]:.6g}") for k in CSV_FIELDS}
            )
        return buf.getvalue()

    def write(self, out_dir: Path, stem: str) -> list[Path]:
        """Write ``<stem>_eval.{md,csv,json}`` atomically into ``out_dir``."""
        out_dir = Path(out_dir)
        paths = []
        for ext, text in (
            ("md", self.markdown()),
            ("csv", self.csv()),
            ("json", json.dumps(self.to_dict(), indent=2) + "\n"),
        ):
            path = out_dir / f"{stem}_eval.{ext}"
            data = text.encode()
            atomic_write_bytes(path, lambda f, data=data: f.write(data))
            paths.append(path)
        return paths


def _pct(v: float) -> str:
    return "–" if math.isnan(v) else f"{v:.1f}"


def _json_number(v: Any) -> Any:
    """NaN (no successful episode) becomes null: strict JSON has no NaN."""
    if isinstance(v, float) and math.isnan(v):
        return None
    return v


def parse_goal_distance(text: str) -> tuple[float, float]:
    """``"3:15"`` -> (3.0, 15.0); ValueError naming ``--goal-distance`` otherwise."""
    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"--goal-distance: expected MIN:MAX in metres like 3:15, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ValueError(f"--goal-distance: need 0 <= MIN < MAX, got {text!r}")
    return lo, hi


def parse_max_steps(text: str) -> int | str:
    """``"auto"`` or a positive integer; ValueError naming ``--max-steps`` otherwise."""
    if str(text) == "auto":
        return "auto"
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"--max-steps: expected a positive integer or 'auto', got {text!r}") from None
    if value < 1:
        raise ValueError(f"--max-steps: expected a positive integer or 'auto', got {text!r}")
    return value


def evaluation_config(
    sim: SimConfig,
    max_steps: int | str | None = None,
    sensor: str | None = None,
    sensor_config: RandomizationConfig | None = None,
) -> SimConfig:
    """The simulator config of an evaluation: the checkpoint's, with training's sensor and
    body randomization off (nominal robot), then the options: ``max_steps`` N (a fixed
    N-step cap) or "auto" (the distance-scaled cap: the checkpoint's
    task.step_cap_per_geodesic, else ``EVAL_SETTINGS.auto_step_cap_per_geodesic``), and a
    ``sensor`` preset (``SENSOR_PRESETS``), or a scanner of the caller's own
    (``sensor_config``; ``sensor`` is then only its label)."""
    sim = replace(sim, randomization=RandomizationConfig())
    if max_steps == "auto":
        k = sim.task.step_cap_per_geodesic or EVAL_SETTINGS.auto_step_cap_per_geodesic
        sim = replace(sim, task=replace(sim.task, step_cap_per_geodesic=k))
    elif max_steps is not None:
        sim = replace(sim, task=replace(sim.task, max_steps_eval=int(max_steps), step_cap_per_geodesic=0.0))
    if sensor_config is not None:
        sim = replace(sim, randomization=sensor_config)
    elif sensor:
        if sensor not in SENSOR_PRESETS:
            raise ValueError(f"--sensor: unknown preset {sensor!r}; known: {', '.join(SENSOR_PRESETS)}")
        sim = replace(sim, randomization=SENSOR_PRESETS[sensor])
    sim.validate("evaluation")
    return sim


def band_label(lo: float, hi: float) -> str:
    return f"{lo:g}-{hi:g}" if math.isfinite(hi) else f">= {lo:g}"


def distance_bands(label: str, results: list[EvalResult]) -> list[dict[str, Any]]:
    """Success, collision and timeout % per geodesic band (``EVAL_SETTINGS.distance_bands``)
    over the episodes of ``results``."""
    geo = np.concatenate([r.geodesic for r in results])
    outcome = {
        k: np.concatenate([getattr(r, k) for r in results]) for k in ("success", "collision", "timeout")
    }
    edges = (0.0, *EVAL_SETTINGS.distance_bands, math.inf)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (geo >= lo) & (geo < hi)
        n = int(sel.sum())
        row = {"map": label, "band": band_label(lo, hi), "episodes": n}
        for k, v in outcome.items():
            row[f"{k}_pct"] = 100.0 * float(v[sel].mean()) if n else math.nan
        out.append(row)
    return out


def step_cap_text(max_steps: int, step_cap_per_geodesic: float) -> str:
    """How an evaluation caps its episodes, in words (reports and plot titles)."""
    if step_cap_per_geodesic > 0:
        return f"step cap max({max_steps}, ceil({step_cap_per_geodesic:g} x geodesic / forward step))"
    return f"{max_steps}-step cap"


def evaluation_episodes(
    map_name: str, episodes: int, goal_distance: tuple[float, float] | None = None
) -> list[Episode]:
    """The episodes `curinav evaluate` runs on ``map_name``: the first ``episodes``
    of its fixed test set, or with ``goal_distance`` (lo, hi) its fixed set of
    geodesic start-goal distances in that range (MapError if the map has none).
    A function of the map, the seed and these options only: drawn sets use
    ``episodes.SAMPLING_CONFIG``, never the checkpoint's task or robot."""
    if goal_distance is not None:
        return goal_distance_episodes(map_name, episodes, *goal_distance, SAMPLING_CONFIG)
    return fixed_test_set(map_name, episodes, SAMPLING_CONFIG)


def file_geodesics(episodes: list[Episode]) -> np.ndarray | None:
    """An episode file's stored geodesic distances when it holds one for every episode."""
    if any(e.geodesic is None for e in episodes):
        return None
    return np.array([float(e.geodesic) for e in episodes])


def evaluate_checkpoint(
    checkpoint: str | Path,
    maps: list[str],
    episodes: int = 300,
    record_paths: bool = False,
    goal_distance: tuple[float, float] | None = None,
    max_steps: int | str | None = None,
    sensor: str | None = None,
    progress: Callable[[str, int, int, int, int], None] | None = None,
    episode_file: str | Path | None = None,
    sensor_config: RandomizationConfig | None = None,
) -> EvalReport:
    """Greedy evaluation of ``checkpoint`` on the fixed test set of each map (``heldout``
    stands for every held-out suite map; the report then adds a summary row per suite
    family and one for the whole suite). Options (SPEC_NOTES.md): ``goal_distance`` (lo, hi)
    m draws each map's set in that geodesic range (every map is checked before any is
    evaluated), ``max_steps`` N or "auto", ``sensor`` a preset name (or, with
    ``sensor_config``, the report's label for that scanner). On maps with a side
    over ``EVAL_SETTINGS.band_min_side`` m the report gives success by distance band.
    ``progress(map, k, maps, done, episodes)`` is called as episodes end. ``episode_file``:
    run exactly the episodes of that JSON file (``read_episode_file``) on its map (or on
    the one map of ``maps`` when given), instead of ``episodes`` of each map's set."""
    if episode_file is not None and goal_distance is not None:
        raise ValueError("--episodes FILE and --goal-distance exclude one another")
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    if sensor_config is not None and not sensor:
        raise ValueError("sensor_config needs a sensor label for the report")
    model, facts = load_model(checkpoint)  # a ValueError naming the file and the reason
    sim = evaluation_config(model.sim_config, max_steps, sensor, sensor_config)
    report = EvalReport(
        checkpoint=str(checkpoint),
        variant=facts["variant"],
        train_map=facts["train_map"],
        env_steps=int(facts["env_steps"]),
        updates=int(facts["updates"]),
        max_steps=sim.task.max_steps_eval,
        step_cap_per_geodesic=sim.task.step_cap_per_geodesic,
        sensor=sensor or "",
        goal_distance=goal_distance,
    )
    if episode_file is not None:
        file_map, test_set = read_episode_file(episode_file)
        if maps and len(maps) != 1:
            raise ValueError(f"--episodes {episode_file}: episodes of one map, but --maps gives {maps}")
        names, sets = [maps[0] if maps else file_map], [test_set]
        report.episode_file = str(episode_file)
    else:
        names = expand(list(maps))
        # every map's goal range is checked before any evaluation runs
        sets = [evaluation_episodes(name, episodes, goal_distance) for name in names]
    for k, (name, test_set) in enumerate(zip(names, sets, strict=True)):
        def step_progress(done: int, total: int, name: str = name, k: int = k) -> None:
            if progress is not None:
                progress(name, k, len(names), done, total)

        known = stored_geodesics(name, test_set) if episode_file is None else file_geodesics(test_set)
        result = evaluate(
            model, name, test_set, sim, record_paths=record_paths, progress=step_progress, geodesic=known
        )
        report.rows.append({"map": name, **result.summary()})
        report.results.append(result)
        if not is_suite_name(name) and max(load_map_size(name)) > EVAL_SETTINGS.band_min_side:
            report.bands += distance_bands(name, [result])
    suite = [(n, r) for n, r in zip(names, report.results, strict=True) if is_suite_name(n)]
    rows = suite_rows(suite, merged)
    for label, result in rows:
        report.rows.append({"map": label, **result.summary()})
    if rows:  # the bands of the whole suite (its last row)
        report.bands += distance_bands(rows[-1][0], [r for _, r in suite])
    return report


def load_model(path: str | Path) -> tuple[PolicyBackend, dict[str, Any]]:
    """The runtime policy in ``path`` (a torch checkpoint, or an ONNX export run without
    torch) and what the report says of it: variant, training maps, env steps, updates."""
    if is_onnx(path):
        from curinav_ros.runtime.onnx_policy import OnnxPolicy

        policy = OnnxPolicy.load(path)
        meta = policy.metadata
        facts = {k: meta.get(k, "") for k in ("variant", "train_map")}
        facts.update({k: int(meta.get(k, "0") or 0) for k in ("env_steps", "updates")})
        return policy, facts
    from curinav_ros.model.checkpoint import build_models, load_checkpoint
    from curinav_ros.runtime.torch_policy import Policy

    data = load_checkpoint(path)  # CheckpointError (a ValueError) names the file and the reason
    model, _ = build_models(data)
    config = data["train_config_obj"]
    counters = data["counters"] if isinstance(data.get("counters"), dict) else {}
    facts = {
        "variant": config.variant,
        "train_map": training_maps(config, str(data.get("map", config.run.map))),
        "env_steps": int(counters.get("env_steps", 0)),
        "updates": int(counters.get("updates", 0)),
    }
    return Policy(model, config.sim, str(path)), facts


def training_maps(config: TrainConfig, run_map: str) -> str:
    """What a checkpoint was trained on, as the report says it: its run.map, or the
    run.maps stream (names and generator families)."""
    if not config.run.maps:
        return run_map
    parts = []
    for entry in config.run.maps:
        label = entry if isinstance(entry, str) else f"generated {entry.family}"
        if label not in parts:
            parts.append(label)
    return "a stream of maps (" + ", ".join(parts) + ")"


def load_map_size(name: str) -> tuple[float, float]:
    """Width and height (m) of an evaluation map."""
    from curinav_ros.core.maps import load_map

    return load_map(map_source(name)).size_m
