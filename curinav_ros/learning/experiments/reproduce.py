"""`curinav reproduce`: the paper's Table I / II and Fig. 4 as one resumable campaign.

Every (variant, seed) pair trains with the same fast settings and env-step
budget; only what the paper varies differs between variants (entropy beta,
ICM on/off, LSTM on/off, read from ``config/train/VARIANT.yaml``). Runs go one
at a time into ``OUT/VARIANT_sSEED``. A pair is finished when its evaluation
JSON is published; a finished pair is skipped, an interrupted one resumes from
its checkpoint (a stop signal saves one, see processes.py).

Published per pair, under the results directory (docs/results by default):
``models/VARIANT_sSEED.pt`` (best validation weights, no optimizer state),
``models/VARIANT_sSEED_eval.json`` (the test sets of map1-map4, as
``curinav evaluate`` writes it), ``paper_runs/VARIANT_sSEED/{config.yaml,
progress.csv}``. From those files alone ``write_tables`` makes table1.md,
table2.md, runs.md and fig4.png, so the tables can be regenerated from what is committed.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from curinav_ros.core.config import ConfigError, read_yaml
from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.learning.eval.report import evaluate_checkpoint
from curinav_ros.learning.experiments.plots import RunCurve, plot_curves, read_run
from curinav_ros.learning.experiments.stats import mean_ci
from curinav_ros.learning.train.trainer import BEST, CHECKPOINT, Trainer, TrainingError
from curinav_ros.model.checkpoint import load_checkpoint, save_policy_weights
from curinav_ros.model.config import TrainConfig
from curinav_ros.resources import config_dir

# Table I of the paper, in its order.
PAPER_VARIANTS = [
    "a3c_minus",
    "entropy",
    "icm",
    "icm_entropy",
    "a3c_minus_nolstm",
    "entropy_nolstm",
    "icm_nolstm",
    "icm_entropy_nolstm",
]
TEST_MAPS = ["map1", "map2", "map3", "map4"]


def variant_config(variant: str, base: TrainConfig, seed: int, budget_env_steps: int) -> TrainConfig:
    """``base`` (the fast settings) with the paper's per-variant switches of
    ``config/train/VARIANT.yaml``: entropy beta, ICM on/off, LSTM on/off."""
    path = config_dir() / "train" / f"{variant}.yaml"
    if variant not in PAPER_VARIANTS or not path.is_file():
        raise ConfigError(f"unknown variant '{variant}': expected one of {', '.join(PAPER_VARIANTS)}")
    paper = TrainConfig.from_yaml(path)
    return replace(
        base,
        variant=variant,
        network=replace(base.network, use_lstm=paper.network.use_lstm),
        a3c=replace(base.a3c, beta=paper.a3c.beta),
        icm=replace(base.icm, enabled=paper.icm.enabled),
        # one budget for all: no early stop, no wall-time limit
        run=replace(
            base.run, seed=seed, total_env_steps=budget_env_steps, stop_at_success=1.01, max_wall_s=0.0
        ),
    )


def run_name(variant: str, seed: int) -> str:
    return f"{variant}_s{seed}"


@dataclass
class Campaign:
    out: Path  # run directories
    results: Path  # published models, evaluations, run evidence, tables
    variants: list[str]
    seeds: list[int]
    budget_env_steps: int
    base: TrainConfig
    episodes: int = 300
    progress: bool = True
    say: Callable[[str], None] = print

    def run(self) -> int:
        """Train, evaluate and publish every pair not yet published, writing the
        tables after each. Returns 0, or the exit status of an interrupted run (resume by
        running the same command again)."""
        for variant in self.variants:
            for seed in self.seeds:
                name = run_name(variant, seed)
                if self.eval_json(name).is_file():
                    self.say(f"{name}: published, skipped")
                    continue
                status = self._train(variant, seed)
                if status != 0:
                    self.say(f"{name}: stopped (exit status {status}); run the same command to resume")
                    return status
                self._publish(name)
                # the tables follow every published pair, so a campaign stopped later
                # leaves them matching what it published
                self._write_tables()
        self._write_tables()
        return 0

    def _write_tables(self) -> None:
        for path in write_tables(self.results):
            self.say(f"wrote {path}")

    def eval_json(self, name: str) -> Path:
        return self.results / "models" / f"{name}_eval.json"

    def _train(self, variant: str, seed: int) -> int:
        run_dir = self.out / run_name(variant, seed)
        ckpt = run_dir / CHECKPOINT
        if ckpt.is_file():
            done = load_checkpoint(ckpt)["counters"].get("env_steps", 0)
            if done >= self.budget_env_steps:
                return 0  # trained to the budget; only the publishing was cut short
            self.say(f"{run_dir.name}: resuming at {int(done):,} env steps")
            trainer = Trainer.resume(run_dir, total_env_steps=self.budget_env_steps)
        else:
            self.say(f"{run_dir.name}: training {self.budget_env_steps:,} env steps")
            config = variant_config(variant, self.base, seed, self.budget_env_steps)
            # No checkpoint: nothing of a previous start survives (a start always ends
            # with one), so files a killed start left must not mix with the new run.
            trainer = Trainer(config, run_dir, overwrite=True)
        return trainer.run(progress=self.progress)

    def _publish(self, name: str) -> None:
        """Weights-only best model, its evaluation, the run's config and progress.
        The JSON is written last: it marks the pair as finished."""
        run_dir = self.out / name
        if not (run_dir / BEST).is_file():
            raise TrainingError(
                f"{run_dir}: the run reached its budget of {self.budget_env_steps:,} env steps before its "
                "first evaluation, so it has no best.pt to publish; give the campaign a larger budget"
            )
        model = self.results / "models" / f"{name}.pt"
        save_policy_weights(run_dir / BEST, model)
        evidence = self.results / "paper_runs" / name
        for file in ("config.yaml", "progress.csv"):
            data = (run_dir / file).read_bytes()
            atomic_write_bytes(evidence / file, lambda f, data=data: f.write(data))
        doc = evaluate_published(model, self.episodes)
        text = json.dumps(doc, indent=2) + "\n"
        atomic_write_bytes(self.eval_json(name), lambda f: f.write(text.encode()))
        self.say(f"{name}: published; map1 test success {doc['maps'][0]['success_pct']:.1f} %")


def evaluate_published(model: Path, episodes: int) -> dict:
    """The evaluation JSON of a published model: the test sets of map1-map4, as
    ``curinav evaluate`` writes it (round-tripped through JSON, so NaN is null)."""
    return json.loads(json.dumps(evaluate_checkpoint(model, TEST_MAPS, episodes=episodes).to_dict()))


def verify_published(
    results: Path, names: list[str] | None = None, say: Callable[[str], None] = print
) -> list[str]:
    """Re-evaluate published models (all, or those in ``names``) and compare with their
    committed JSON; returns the names whose evaluation differs. The ``checkpoint`` field
    is where the model was when it was evaluated and is not compared."""
    differ = []
    published = {n: p for n, p in published_evaluations(results).items() if names is None or n in names}
    if not published:
        raise FileNotFoundError(f"{results / 'models'}: no published runs to verify (*_sSEED_eval.json)")
    for name, path in published.items():
        committed = json.loads(path.read_text())
        episodes = {row["episodes"] for row in committed["maps"]}
        if len(episodes) != 1:
            raise ValueError(f"{path}: maps were evaluated on different episode counts {sorted(episodes)}")
        fresh = evaluate_published(results / "models" / f"{name}.pt", episodes.pop())
        fresh["checkpoint"] = committed.get("checkpoint")
        if fresh == committed:
            say(f"{name}: the same")
            continue
        where, rel = largest_float_difference(committed, fresh)
        if rel <= VERIFY_FLOAT_RTOL:
            say(f"{name}: the same up to float rounding (relative {rel:.1e} at {where})")
        else:
            differ.append(name)
            say(f"{name}: DIFFERS from {path} (at {where})")
    return differ


# Another CPU or numpy/numba build may round a long float sum differently in its
# last digits (seen: one reward_mean of 24 models, 4e-7 relative); every count,
# and everything that is not a float, must still match exactly.
VERIFY_FLOAT_RTOL = 1e-6


def largest_float_difference(a: object, b: object, where: str = "") -> tuple[str, float]:
    """Where two JSON documents differ most and by how much: the relative
    difference of two floats, or ``inf`` where anything else differs (a key, a
    length, a string, an int)."""
    if isinstance(a, float) and isinstance(b, float):
        if a == b or (math.isnan(a) and math.isnan(b)):
            return where, 0.0
        scale = max(abs(a), abs(b))
        return where, abs(a - b) / scale if math.isfinite(scale) else math.inf
    if type(a) is not type(b):
        return where, math.inf
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return where or "(keys)", math.inf
        parts = [largest_float_difference(a[k], b[k], f"{where}.{k}" if where else k) for k in a]
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return where, math.inf
        pairs = enumerate(zip(a, b, strict=True))
        parts = [largest_float_difference(x, y, f"{where}[{i}]") for i, (x, y) in pairs]
    else:
        return where, 0.0 if a == b else math.inf
    return max(parts, key=lambda p: p[1], default=(where, 0.0))


# -- tables and figure from the published files ----------------------------------------------
def _fmt(mean: float, half: float, digits: int = 1) -> str:
    if math.isnan(mean):
        return "–"
    return f"{mean:.{digits}f}" if math.isnan(half) else f"{mean:.{digits}f} ± {half:.{digits}f}"


def _paper(value: float | None, digits: int = 1) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def published_evaluations(results: Path) -> dict[str, Path]:
    """VARIANT_sSEED -> its evaluation JSON under models/, sorted by name."""
    suffix = "_eval.json"
    return {p.name[: -len(suffix)]: p for p in sorted((results / "models").glob(f"*_s*{suffix}"))}


def published_runs(results: Path) -> dict[str, list[dict]]:
    """variant -> the evaluation JSONs of its seeds (sorted by name), from models/."""
    groups: dict[str, list[dict]] = {}
    for name, path in published_evaluations(results).items():
        doc = json.loads(path.read_text())
        doc["_name"] = name
        groups.setdefault(name.rsplit("_s", 1)[0], []).append(doc)
    return dict(sorted(groups.items(), key=lambda kv: _order(kv[0])))


def _order(variant: str) -> int:
    return PAPER_VARIANTS.index(variant) if variant in PAPER_VARIANTS else len(PAPER_VARIANTS)


def _map_row(doc: dict, map_name: str) -> dict:
    for row in doc["maps"]:
        if row["map"] == map_name:
            return row
    raise ValueError(f"{doc['_name']}_eval.json: no row for {map_name}")


# Validation success that counts as solving map1, for the "first val. >= 98 %" cells.
SOLVED = 0.98
# What the tables read of a published run's progress.csv.
CURVE_COLUMNS = ("success_ratio", "wall_seconds", "policy_entropy")


def _curve(results: Path, doc: dict) -> RunCurve:
    return read_run(results / "paper_runs" / doc["_name"], CURVE_COLUMNS)


def first_reaching(curve: RunCurve, threshold: float) -> tuple[float, float]:
    """(env steps, wall seconds) of the first evaluation with success >= threshold."""
    hits = np.flatnonzero(curve.columns["success_ratio"] >= threshold)
    if hits.size == 0:
        return math.nan, math.nan
    return float(curve.env_steps[hits[0]]), float(curve.columns["wall_seconds"][hits[0]])


def median_first_reaching(reach: list[tuple[float, float]]) -> str:
    """The table cell for runs' (env steps, wall s) of first reaching a threshold (NaN: never):
    the median over all runs, the runs that never got there counting as later than any that did;
    with an even count the mean of the two middle runs. "never" when the median run never got there."""
    order = sorted(reach, key=lambda r: r[1] if not math.isnan(r[1]) else math.inf)
    missing = sum(math.isnan(secs) for _, secs in reach)
    if (len(reach) - missing) * 2 <= len(reach):
        return f"never, in {missing} of {len(reach)}"
    middle = order[(len(order) - 1) // 2 : len(order) // 2 + 1]  # one run, or the two middle ones
    steps_at = statistics.fmean(steps for steps, _ in middle)
    secs = statistics.fmean(secs for _, secs in middle)
    cell = f"{secs:.0f} ({steps_at / 1e6:.1f} M)"
    return cell + (f"; {missing} of {len(reach)} never" if missing else "")


def write_tables(results: Path) -> list[Path]:
    """table1.md, table2.md, runs.md and fig4.png from the published files under ``results``."""
    groups = published_runs(results)
    if not groups:
        raise FileNotFoundError(f"{results / 'models'}: no published runs (*_sSEED_eval.json)")
    paper = read_yaml(config_dir() / "paper_results.yaml")
    paths = [
        _write(results / "table1.md", _table1(groups, paper["table1"], results)),
        _write(results / "table2.md", _table2(groups, paper["table2"])),
        _write(results / "runs.md", _runs_table(groups, results)),
    ]
    run_dirs = [results / "paper_runs" / doc["_name"] for docs in groups.values() for doc in docs]
    paths.append(plot_curves([d for d in run_dirs if (d / "progress.csv").is_file()], results / "fig4.png"))
    return paths


def _write(path: Path, text: str) -> Path:
    atomic_write_bytes(path, lambda f: f.write(text.encode()))
    return path


def _table1(groups: dict[str, list[dict]], paper: dict, results: Path) -> str:
    lines = [
        "| Variant | Seeds | Success (%) | Steps, all | Steps, successful | Paper success (%) "
        "| Paper steps | First val. ≥ 98 %: median s (env steps) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for variant, docs in groups.items():
        rows = [_map_row(d, "map1") for d in docs]
        success = mean_ci([r["success_pct"] for r in rows])
        steps = mean_ci([r["steps_mean"] for r in rows])
        steps_ok = mean_ci([r["steps_success_mean"] for r in rows])
        reach = [first_reaching(_curve(results, d), SOLVED) for d in docs]
        first = median_first_reaching(reach)
        ref = paper.get(variant, {})
        paper_steps = (
            f"{ref['steps_mean']:.1f} ± {ref['steps_std']:.1f}" if ref.get("steps_mean") is not None else "–"
        )
        lines.append(
            f"| {variant} | {len(docs)} | {_fmt(*success)} | {_fmt(*steps)} | {_fmt(*steps_ok)} "
            f"| {_paper(ref.get('success'))} | {paper_steps} | {first} |"
        )
    return (
        "Map1 test set (300 fixed episodes, greedy, 400-step cap): mean ± 95 % CI "
        "(Student t) over seeds of each run's best-validation model.\n\n" + "\n".join(lines) + "\n"
    )


def _runs_table(groups: dict[str, list[dict]], results: Path) -> str:
    """One row per published run: its test results and its validation curve's landmarks."""
    head = " / ".join(TEST_MAPS[1:])
    lines = [
        f"| Run | map1 test (%) | {head} (%) | Best val. (%) at env steps | First val. ≥ 98 % "
        "| Policy entropy, last val. | env steps/s to the last val. |",
        "|---|---:|---|---:|---:|---:|---:|",
    ]
    for docs in groups.values():
        for doc in docs:
            curve = _curve(results, doc)
            success = curve.columns["success_ratio"]
            best = int(np.argmax(success))  # the first of equal ones
            steps_at, secs = first_reaching(curve, SOLVED)
            first = "never" if math.isnan(secs) else f"{secs:.0f} s ({steps_at / 1e6:.1f} M)"
            last_steps, last_secs = curve.env_steps[-1], curve.columns["wall_seconds"][-1]
            unseen = " / ".join(f"{_map_row(doc, m)['success_pct']:.1f}" for m in TEST_MAPS[1:])
            lines.append(
                f"| {doc['_name']} | {_map_row(doc, 'map1')['success_pct']:.1f} | {unseen} "
                f"| {100 * success[best]:.1f} ({curve.env_steps[best] / 1e6:.1f} M) "
                f"| {first} | {curve.columns['policy_entropy'][-1]:.2f} "
                f"| {last_steps / last_secs:,.0f} |"
            )
    return (
        "Each published run: its best-validation model on the test sets, and from its progress.csv "
        "the best validation (the evaluator's map1 validation set, disjoint from the test set), the "
        "first validation >= 98 % (wall s from the start of the run), the policy entropy (nats, of "
        "ln 3 = 1.10) and the throughput.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def _table2(groups: dict[str, list[dict]], paper: dict) -> str:
    maps = TEST_MAPS[1:]
    head = " | ".join(f"{m} success (%) | paper {m}" for m in maps)
    lines = [f"| Variant | Seeds | {head} |", "|---|---:|" + "---:|" * (2 * len(maps))]
    for variant, docs in groups.items():
        cells = []
        for m in maps:
            cells.append(_fmt(*mean_ci([_map_row(d, m)["success_pct"] for d in docs])))
            cells.append(_paper(paper.get(variant, {}).get(m)))
        lines.append(f"| {variant} | {len(docs)} | " + " | ".join(cells) + " |")
    return (
        "Trained on map1, tested on the unseen maps (300 fixed episodes each): mean ± 95 % CI "
        "(Student t) over seeds.\n\n" + "\n".join(lines) + "\n"
    )
