"""`curinav evaluate`: a checkpoint on the fixed test sets of several maps, as a
table shaped like the paper's Tables I/II (Markdown, CSV and JSON)."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from curinav_ros.learning.checkpoint import (
    atomic_write_bytes,
    build_models,
    load_checkpoint,
)
from curinav_ros.learning.evaluation import EVAL_SEED, EvalResult, evaluate, fixed_test_set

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

    def to_dict(self) -> dict[str, Any]:
        return {
            "checkpoint": self.checkpoint,
            "variant": self.variant,
            "train_map": self.train_map,
            "env_steps": self.env_steps,
            "updates": self.updates,
            "policy": "greedy (argmax)",
            "max_steps": self.max_steps,
            "episode_seed": EVAL_SEED,
            "maps": [{k: _json_number(row[k]) for k in CSV_FIELDS} for row in self.rows],
        }

    def markdown(self) -> str:
        head = (
            f"Checkpoint `{self.checkpoint}` (variant {self.variant}, trained on {self.train_map}, "
            f"{self.env_steps:,} env steps, {self.updates:,} updates); greedy policy, "
            f"{self.max_steps}-step cap, fixed episode set (seed {EVAL_SEED}). SPL (success weighted "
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
        return head + "\n".join(lines) + "\n"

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


def _json_number(v: Any) -> Any:
    """NaN (no successful episode) becomes null: strict JSON has no NaN."""
    if isinstance(v, float) and math.isnan(v):
        return None
    return v


def evaluate_checkpoint(
    checkpoint: str | Path, maps: list[str], episodes: int = 300, record_paths: bool = False
) -> EvalReport:
    """Greedy evaluation of ``checkpoint`` on the fixed test set of each map."""
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    data = load_checkpoint(checkpoint)  # CheckpointError (a ValueError) names the file and the reason
    model, _ = build_models(data)
    model.eval()
    config = data["train_config_obj"]
    sim = config.sim
    counters = data["counters"] if isinstance(data.get("counters"), dict) else {}
    report = EvalReport(
        checkpoint=str(checkpoint),
        variant=config.variant,
        train_map=str(data.get("map", config.run.map)),
        env_steps=int(counters.get("env_steps", 0)),
        updates=int(counters.get("updates", 0)),
        max_steps=sim.task.max_steps_eval,
    )
    for name in maps:
        result = evaluate(model, name, fixed_test_set(name, episodes, sim), sim, record_paths=record_paths)
        report.rows.append({"map": name, **result.summary()})
        report.results.append(result)
    return report
