"""Fine-tuning: ``run.init_from`` / ``curinav train --init-from`` starts a new run from
a checkpoint's weights, refuses one whose network or observation differs, and a resumed
run keeps its own weights."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from curinav_ros.cli.main import main
from curinav_ros.learning.train.trainer import Trainer, TrainingError
from curinav_ros.model.checkpoint import load_checkpoint
from curinav_ros.model.config import TrainConfig, load_train_config
from curinav_ros.resources import default_model_path


def _generalist_config(init_from: str) -> TrainConfig:
    """The shipped fine-tuning recipe: the bundled generalist's network and observation."""
    config = load_train_config("finetune_generalist")
    return replace(config, run=replace(config.run, init_from=init_from))


def _same(model: torch.nn.Module, state: dict) -> bool:
    ours = model.state_dict()
    return set(ours) == set(state) and all(torch.equal(ours[k], state[k]) for k in ours)


def test_a_new_run_starts_from_the_bundled_generalists_weights(tmp_path):
    saved = load_checkpoint(default_model_path())
    trainer = Trainer(_generalist_config("generalist_icm_entropy"), tmp_path / "run")
    assert _same(trainer.shared.actor_critic, saved["actor_critic"])
    assert saved["icm"] is None  # the bundled models ship without their ICM
    assert "actor-critic (ICM from network.init" in trainer.initialized_from
    assert trainer.counters["env_steps"] == 0 and trainer.counters["updates"] == 0
    assert any("initial weights from" in line for line in trainer.start_banner())
    fresh = Trainer(_generalist_config(""), tmp_path / "fresh")  # no init_from: network.init
    assert not _same(fresh.shared.actor_critic, saved["actor_critic"])
    assert fresh.initialized_from == ""


def test_a_checkpoint_of_another_network_or_observation_is_refused(tmp_path):
    config = replace(TrainConfig(), run=replace(TrainConfig().run, init_from=str(default_model_path())))
    with pytest.raises(TrainingError, match=r"another network or observation.*differing: .*goal_encoding"):
        Trainer(config, tmp_path / "run")
    missing = replace(config, run=replace(config.run, init_from=str(tmp_path / "none.pt")))
    with pytest.raises(TrainingError, match=r"run.init_from .*none.pt.*no checkpoint file"):
        Trainer(missing, tmp_path / "run2")


def test_the_command_line_takes_init_from_for_new_runs_only(tmp_path, capsys):
    code = main(
        ["train", "--out", str(tmp_path / "run"), "--resume", "--init-from", "generalist_icm_entropy"]
    )
    assert code == 2
    assert "--resume keeps the run's own settings; drop --init-from" in capsys.readouterr().err
    code = main(["train", "--out", str(tmp_path / "run"), "--init-from", str(tmp_path / "nothing.pt")])
    assert code == 2
    err = capsys.readouterr().err
    assert "run.init_from" in err and "no checkpoint file" in err
