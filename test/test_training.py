"""End-to-end trainer runs on a small open map: learning, checkpoints, resume.
Small budgets; no timing assertions. Stopping a run (signals, dead children):
test_shutdown.py."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from curinav_ros.core.config import SimConfig
from curinav_ros.learning.checkpoint import build_models, load_checkpoint
from curinav_ros.learning.config import TrainConfig
from curinav_ros.learning.evaluation import evaluate, generate_episodes
from curinav_ros.learning.policy import Policy
from curinav_ros.learning.trainer import Trainer, build_shared


def write_box_map(folder: Path, size_px: int = 120, res: float = 0.02) -> Path:
    """An open square room (2.4 m inside at 0.02 m/px) with a 2-cell wall."""
    img = np.full((size_px, size_px), 254, np.uint8)
    img[:2], img[-2:], img[:, :2], img[:, -2:] = 0, 0, 0, 0
    (folder / "box.pgm").write_bytes(f"P5\n{size_px} {size_px}\n255\n".encode() + img.tobytes())
    yaml = folder / "box.yaml"
    yaml.write_text(
        "image: box.pgm\nresolution: 0.02\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    return yaml


def small_config(map_path: Path, steps: int, **run) -> TrainConfig:
    cfg = TrainConfig()
    return replace(
        cfg,
        a3c=replace(cfg.a3c, lr=1e-3, rollout_steps=20),
        icm=replace(cfg.icm, lr=1e-3, intrinsic_clip=0.02),  # as config/train/icm_entropy_fast.yaml
        run=replace(
            cfg.run,
            map=str(map_path),
            workers=2,
            robots_per_worker=8,
            total_env_steps=steps,
            eval_interval_s=3600.0,
            checkpoint_interval_s=3600.0,
            seed=3,
            **run,
        ),
    )


@pytest.fixture(scope="module")
def box(tmp_path_factory) -> Path:
    return write_box_map(tmp_path_factory.mktemp("box"))


@pytest.fixture(scope="module")
def trained(box, tmp_path_factory):
    """One short run shared by the tests below."""
    out = tmp_path_factory.mktemp("run")
    cfg = small_config(box, steps=200_000)
    assert Trainer(cfg, out).run(progress=False) == 0
    return cfg, out


def test_training_improves_evaluated_reward(trained):
    cfg, out = trained
    episodes = generate_episodes(cfg.run.map, 40, seed=11, sim=cfg.sim)
    untrained = build_shared(cfg).actor_critic  # the run's initial weights (same seed)
    before = evaluate(untrained, cfg.run.map, episodes, cfg.sim).summary()
    model, _ = build_models(load_checkpoint(out / "checkpoint.pt"))
    after = evaluate(model, cfg.run.map, episodes, cfg.sim).summary()
    assert after["reward_mean"] > before["reward_mean"] + 1.0, (before, after)


def test_checkpoint_round_trip_gives_identical_actions(trained):
    cfg, out = trained
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["counters"]["env_steps"] >= 200_000
    assert data["counters"]["updates"] > 0
    a, b = Policy.load(out / "checkpoint.pt"), Policy.load(out / "checkpoint.pt")
    rng = np.random.default_rng(0)
    for _ in range(50):
        obs = rng.random(75).astype(np.float32)
        assert a.act(obs) == b.act(obs)
    # weights_only loading: the file is plain tensors and primitives
    raw = torch.load(out / "checkpoint.pt", weights_only=True)
    assert raw["format"] == "curinav-checkpoint" and raw["optim_actor_critic"]["state"]


def test_resume_continues_counters_and_optimizer(trained, tmp_path):
    cfg, out = trained
    import shutil

    run = tmp_path / "resumed"
    shutil.copytree(out, run)
    first = load_checkpoint(run / "checkpoint.pt")
    step_before = first["optim_actor_critic"]["state"][0]["step"].item()
    t = Trainer(cfg, run, resume=True, total_env_steps=first["counters"]["env_steps"] + 5_000)
    assert t.shared.total("updates") == first["counters"]["updates"]
    assert t.shared.optim_ac.state[next(t.shared.actor_critic.parameters())]["step"].item() == step_before
    assert t.run(progress=False) == 0
    second = load_checkpoint(run / "checkpoint.pt")
    assert second["counters"]["env_steps"] >= first["counters"]["env_steps"] + 5_000
    assert second["counters"]["updates"] > first["counters"]["updates"]
    assert second["counters"]["starts"] == first["counters"]["starts"] + 1
    assert second["optim_actor_critic"]["state"][0]["step"].item() > step_before


def test_sim_config_round_trips_through_checkpoint(trained):
    cfg, out = trained
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["train_config_obj"].sim == cfg.sim == SimConfig()
