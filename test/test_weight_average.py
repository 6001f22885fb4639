"""The moving average of weights used for evaluation (weight_average.py), and a
short run that evaluates it."""

import csv
from dataclasses import replace

import pytest
import torch
from test_training import small_config, write_box_map

from curinav_ros.learning.train.trainer import Trainer
from curinav_ros.learning.train.weight_average import WeightAverage
from curinav_ros.model.checkpoint import build_models, load_checkpoint


class Tiny(torch.nn.Module):
    def __init__(self, value: float) -> None:
        super().__init__()
        self.w = torch.nn.Parameter(torch.full((3,), value))
        self.register_buffer("count", torch.tensor(0, dtype=torch.long))


def test_first_sample_copies_then_halfway_after_one_halflife():
    live, avg = Tiny(4.0), Tiny(-1.0)
    average = WeightAverage(avg, halflife_updates=100)
    average.sample(live, updates=50)
    assert torch.equal(avg.w, live.w)
    with torch.no_grad():
        live.w.fill_(8.0)
        live.count.fill_(7)
    average.sample(live, updates=150)  # one half-life later: halfway from 4 to 8
    assert torch.allclose(avg.w, torch.full((3,), 6.0))
    assert int(avg.count) == 7  # integer buffers are copied, not averaged
    average.sample(live, updates=150)  # no new updates: no change
    assert torch.allclose(avg.w, torch.full((3,), 6.0))
    average.sample(live, updates=350)  # two more half-lives: 8 - 2 / 4
    assert torch.allclose(avg.w, torch.full((3,), 7.5))
    assert torch.equal(live.w, torch.full((3,), 8.0))  # the live model is never touched


def test_halflife_must_be_positive():
    with pytest.raises(ValueError, match="halflife_updates"):
        WeightAverage(Tiny(0.0), halflife_updates=0)


def test_evaluator_scores_the_average_not_the_live_weights(tmp_path):
    """With a half-life far beyond the run, the average never leaves its first
    sample: every evaluation scores the same weights, so every progress row has
    the same validation numbers (live weights would change between rows), and
    best.pt holds those weights, not the trained ones of checkpoint.pt."""
    box = write_box_map(tmp_path)
    cfg = small_config(box, steps=30_000, eval_interval_env_steps=5_000, eval_episodes=4)
    cfg = replace(cfg, run=replace(cfg.run, eval_average_halflife_updates=1e12))
    out = tmp_path / "run"
    assert Trainer(cfg, out).run(progress=False) == 0
    with (out / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 2
    assert len({(r["avg_reward"], r["avg_steps"]) for r in rows}) == 1
    assert len({r["updates"] for r in rows}) > 1  # training did go on meanwhile
    best, _ = build_models(load_checkpoint(out / "best.pt"))
    last, _ = build_models(load_checkpoint(out / "checkpoint.pt"))
    pairs = zip(best.state_dict().values(), last.state_dict().values(), strict=True)
    assert any(not torch.equal(a, b) for a, b in pairs)


def test_best_pt_holds_the_weights_that_were_evaluated(tmp_path):
    """An evaluation of weights other than the live ones (the average) that is a
    new best writes exactly those weights to best.pt; the live model is untouched."""
    cfg = small_config(write_box_map(tmp_path), steps=1_000)
    trainer = Trainer(cfg, tmp_path / "run")
    (tmp_path / "run").mkdir()
    live = {k: v.clone() for k, v in trainer.shared.actor_critic.state_dict().items()}
    evaluated = {k: v + 0.5 if v.is_floating_point() else v for k, v in live.items()}
    summary = {"reward_mean": 0.0, "steps_mean": 10.0, "success_pct": 50.0, "spl_pct": 25.0}
    assert trainer.on_evaluation(1_000, 10, summary, evaluated, False) is False
    saved = load_checkpoint(tmp_path / "run" / "best.pt")["actor_critic"]
    assert list(saved) == list(evaluated)
    assert all(torch.equal(saved[k], evaluated[k]) for k in evaluated)
    assert all(torch.equal(v, live[k]) for k, v in trainer.shared.actor_critic.state_dict().items())
