"""`curinav evaluate`: tables written and consistent; bad checkpoints give one-line errors."""

from __future__ import annotations

import csv
import json

import pytest
import torch

from curinav_ros.cli.main import main
from curinav_ros.learning.checkpoint import save_random_policy
from curinav_ros.learning.report import CSV_FIELDS, evaluate_checkpoint

EPISODES = 4


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "random.pt"
    save_random_policy(path, seed=3)
    return path


def test_evaluate_writes_consistent_tables(checkpoint, tmp_path, capsys):
    out = tmp_path / "out"
    maps = ["--maps", "map1", "map3"]
    rc = main(["evaluate", "--model", str(checkpoint), *maps, "--episodes", str(EPISODES), "--out", str(out)])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "| Map | Episodes | Success (%)" in printed
    md, csv_path, js = (out / f"random_eval.{ext}" for ext in ("md", "csv", "json"))
    assert md.is_file() and csv_path.is_file() and js.is_file()
    assert md.read_text() in printed

    doc = json.loads(js.read_text())
    assert doc["max_steps"] == 400 and doc["policy"].startswith("greedy")
    rows = doc["maps"]
    assert [r["map"] for r in rows] == ["map1", "map3"]
    with csv_path.open() as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == CSV_FIELDS
    for row, line in zip(rows, table, strict=True):
        assert row["episodes"] == EPISODES
        assert row["success_pct"] + row["collision_pct"] + row["timeout_pct"] == pytest.approx(100.0)
        assert 1 <= row["steps_mean"] <= 400
        for key in ("success_pct", "collision_pct", "timeout_pct", "steps_mean"):
            assert float(line[key]) == pytest.approx(row[key], rel=1e-5)
        assert f"| {row['map']} | {EPISODES} | {row['success_pct']:.1f} |" in printed


def test_default_output_is_next_to_the_checkpoint(checkpoint, capsys):
    assert main(["evaluate", "--model", str(checkpoint), "--maps", "map2", "--episodes", "2"]) == 0
    for ext in ("md", "csv", "json"):
        assert (checkpoint.parent / f"random_eval.{ext}").is_file()


def test_report_matches_outcomes(checkpoint):
    report = evaluate_checkpoint(checkpoint, ["map4"], episodes=3)
    (result,) = report.results
    ends = result.success.astype(int) + result.collision.astype(int) + result.timeout.astype(int)
    assert (ends == 1).all()  # every episode ends in exactly one way
    assert (result.steps[result.timeout] == 400).all()
    assert report.rows[0]["success_pct"] == pytest.approx(100.0 * result.success.mean())


def _edited(checkpoint, path, edit):
    data = torch.load(checkpoint, weights_only=True)
    edit(data)
    torch.save(data, path)


def _other_beams_everywhere(d):
    d["network"]["num_beams"] = 36
    d["obs_size"] = 39
    d["train_config"]["sim"]["laser"]["num_beams"] = 36


def _bad_missing(ck, path):
    pass


def _bad_truncated(ck, path):
    data = ck.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _bad_foreign(ck, path):
    torch.save({"weights": torch.zeros(3)}, path)


def _bad_text(ck, path):
    path.write_text("hello, not a checkpoint\n")


def _bad_beams(ck, path):  # network says 36 beams, simulator config 72
    _edited(ck, path, lambda d: d["network"].update(num_beams=36) or d.update(obs_size=39))


def _bad_beams_weights(ck, path):  # a consistent 36-beam spec, but 72-beam weights
    _edited(ck, path, _other_beams_everywhere)


def _bad_architecture(ck, path):
    _edited(ck, path, lambda d: d["network"].update(fc1=32))


def _bad_lstm(ck, path):  # says feed-forward, carries LSTM weights
    _edited(ck, path, lambda d: d["network"].update(use_lstm=False))


@pytest.mark.parametrize(
    "make, reason",
    [
        (_bad_missing, "no such checkpoint file"),
        (_bad_truncated, "truncated or corrupt"),
        (_bad_foreign, "not a curinav checkpoint"),
        (_bad_text, "truncated or corrupt"),
        (_bad_beams, "observation size mismatch"),
        (_bad_beams_weights, "architecture mismatch"),
        (_bad_architecture, "architecture mismatch"),
        (_bad_lstm, "architecture mismatch"),
    ],
)
def test_bad_checkpoint_one_line_error(checkpoint, tmp_path, capsys, make, reason):
    path = tmp_path / "bad.pt"
    make(checkpoint, path)
    assert main(["evaluate", "--model", str(path), "--maps", "map1", "--episodes", "1"]) != 0
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("curinav evaluate: error:")
    assert str(path) in lines[0] and reason in lines[0]
    assert not list(tmp_path.glob("*_eval.*"))


def test_bad_episode_count(checkpoint, capsys):
    assert main(["evaluate", "--model", str(checkpoint), "--episodes", "0"]) == 2
    assert "--episodes" in capsys.readouterr().err
