"""The bundled Map1 policy: a cheap lower bound through `curinav evaluate`, and the committed
docs/results/*_eval.{json,md,csv} agree with a re-evaluation of the same episodes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from curinav_ros.cli.main import main
from curinav_ros.learning.policy import default_model_path
from curinav_ros.learning.report import EvalReport, evaluate_checkpoint

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "docs" / "results"
COMMITTED = RESULTS / "map1_icm_entropy_eval.json"


def test_bundled_policy_reaches_most_goals_on_the_first_map1_test_episodes(tmp_path: Path) -> None:
    model = str(default_model_path())
    args = ["--model", model, "--maps", "map1", "--episodes", "20", "--out", str(tmp_path)]
    assert main(["evaluate", *args]) == 0
    (row,) = json.loads((tmp_path / "map1_icm_entropy_eval.json").read_text())["maps"]
    # 98.7 % on all 300; 85 % leaves room for an unlucky first 20 but not for a broken policy
    assert row["episodes"] == 20 and row["success_pct"] >= 85.0, row
    assert row["collision_pct"] <= 10.0 and row["steps_success_mean"] < 200, row


def test_committed_tables_are_what_the_report_renders_from_the_json() -> None:
    """The .md and .csv next to the .json are the same evaluation (not edited or stale)."""
    doc = json.loads(COMMITTED.read_text())
    report = EvalReport(
        checkpoint=doc["checkpoint"],
        variant=doc["variant"],
        train_map=doc["train_map"],
        env_steps=doc["env_steps"],
        updates=doc["updates"],
        max_steps=doc["max_steps"],
        rows=[{k: (float("nan") if v is None else v) for k, v in row.items()} for row in doc["maps"]],
    )
    assert (RESULTS / "map1_icm_entropy_eval.md").read_text() == report.markdown()
    assert (RESULTS / "map1_icm_entropy_eval.csv").read_text() == report.csv()
    assert json.loads(json.dumps(report.to_dict())) == doc


def test_committed_map1_result_equals_a_re_evaluation_of_all_300_episodes() -> None:
    """The full map1 row (300 episodes, about 20 s) re-evaluated from the bundled checkpoint: equal
    to the last digit. (Maps 2-4 would take minutes; their rows are checked against .md/.csv above.)"""
    doc = json.loads(COMMITTED.read_text())
    assert Path(doc["checkpoint"]) == default_model_path().relative_to(REPO)
    committed = next(row for row in doc["maps"] if row["map"] == "map1")
    report = evaluate_checkpoint(default_model_path(), ["map1"], episodes=committed["episodes"])
    fresh = report.to_dict()
    for key in ("variant", "train_map", "env_steps", "updates", "max_steps", "episode_seed"):
        assert fresh[key] == doc[key], key
    (row,) = fresh["maps"]
    assert row.keys() == committed.keys()
    for key, value in committed.items():
        assert row[key] == (value if isinstance(value, str) else pytest.approx(value, rel=1e-12)), key
