"""The authors' z-score input normalization (network.input_normalization: zscore):
the statistics procedure and file, the model's input, checkpoints, configs.
The bundled (scale) model's exact evaluation: test_bundled_model.py."""

from __future__ import annotations

import math
import shlex
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from curinav_ros.cli.main import main
from curinav_ros.core.config import ConfigError, SimConfig
from curinav_ros.learning.train.shared import build_shared
from curinav_ros.learning.train.trainer import Trainer, TrainingError
from curinav_ros.model.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ICM, ActorCritic, IcmSpec, NetworkSpec
from curinav_ros.model.normalization import (
    ZScoreMeasureConfig,
    ZScoreStats,
    load_zscore_stats,
    measure_zscore_stats,
    network_normalization,
    write_zscore_stats,
)
from curinav_ros.resources import config_dir
from curinav_ros.runtime.torch_policy import Policy, map1_model_path

BUNDLED_STATS = config_dir() / "normalization" / "map1_zscore.yaml"
SMALL = ZScoreMeasureConfig(samples=500, seed=11)


def random_stats(seed: int = 0, beams: int = 72) -> ZScoreStats:
    rng = np.random.default_rng(seed)
    return ZScoreStats(
        mean=tuple(rng.uniform(0.0, 0.5, beams + 3).tolist()),
        std=tuple(rng.uniform(0.05, 1.0, beams + 3).tolist()),
        map="map1",
        samples=10,
        seed=seed,
        num_beams=beams,
        fov_deg=180.0,
        max_range=7.0,
        goal_encoding="linear",
        goal_distance_scale=1.0,
    )


def test_statistics_are_deterministic_and_within_the_input_range():
    stats = measure_zscore_stats("map1", SimConfig(), SMALL)
    assert stats == measure_zscore_stats("map1", SimConfig(), SMALL)
    assert stats != measure_zscore_stats("map1", SimConfig(), replace(SMALL, seed=12))
    mean, std = np.array(stats.mean), np.array(stats.std)
    assert mean.shape == std.shape == (75,)
    assert (std > 0).all()
    laser, dist, sin_cos = slice(0, 72), 72, slice(73, 75)
    # ranges / max range lie in [0, 1]: so do their means, and a std is at most 0.5
    assert ((mean[laser] > 0) & (mean[laser] < 1)).all() and (std[laser] <= 0.5).all()
    # map1 is about 4 m across: goals within its diagonal (< 1 x 7 m)
    assert 0 < mean[dist] < 1 and std[dist] < 0.5
    # uniform headings: the bearing's sin and cos average near 0 with std near 1/sqrt(2)
    assert (np.abs(mean[sin_cos]) < 0.15).all()
    assert std[sin_cos] == pytest.approx([1 / math.sqrt(2)] * 2, abs=0.08)


def test_committed_map1_statistics_are_what_the_command_in_their_header_makes(tmp_path):
    header = [line for line in BUNDLED_STATS.read_text().splitlines() if line.startswith("# Made by: ")]
    (line,) = header
    words = shlex.split(line.removeprefix("# Made by: "))
    assert words[:3] == ["curinav", "normalization", "measure"] and "--out" not in words
    out = tmp_path / "again.yaml"
    assert main([*words[1:], "--out", str(out)]) == 0
    committed, again = load_zscore_stats(BUNDLED_STATS, SimConfig()), load_zscore_stats(out)
    assert committed == again and committed.map == "map1" and committed.samples >= 10_000


def test_stats_file_round_trip_is_exact(tmp_path):
    stats = random_stats(3)
    write_zscore_stats(tmp_path / "s.yaml", stats, "curinav normalization measure --map map1")
    assert load_zscore_stats(tmp_path / "s.yaml", SimConfig()) == stats
    assert "# Made by: curinav normalization measure --map map1\n" in (tmp_path / "s.yaml").read_text()


def _bad_stats(tmp_path: Path, **edit) -> Path:
    path = tmp_path / "bad.yaml"
    write_zscore_stats(path, random_stats(), "test")
    doc = yaml.safe_load(path.read_text())
    for key, value in edit.items():
        if key.startswith("sim_"):
            doc["sim"][key[4:]] = value
        else:
            doc[key] = value
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"format": "other"}, r"bad\.yaml: not a z-score statistics file"),
        ({"std": [0.1] * 74}, r"bad\.yaml: z-score std has 74 values, the input has 75"),
        ({"std": [0.1] * 10 + [0.0] + [0.1] * 64}, r"bad\.yaml: z-score std\[10\] is 0\.0; a std must be"),
        ({"mean": [0.1] * 5 + [math.nan] + [0.1] * 69}, r"bad\.yaml: mean\[5\]: expected a finite number"),
        ({"sim_max_range": 5.0}, r"bad\.yaml: z-score statistics measured with max_range = 5\.0, .* 7\.0"),
    ],
)
def test_a_bad_statistics_file_is_a_clear_error(tmp_path, edit, message):
    with pytest.raises(ConfigError, match=message):
        load_zscore_stats(_bad_stats(tmp_path, **edit), SimConfig())


def test_a_training_config_names_a_missing_or_bad_statistics_file(tmp_path):
    zscore = TrainConfig.from_dict({"network": {"input_normalization": "zscore"}})
    missing = replace(zscore, network=replace(zscore.network, zscore_stats=str(tmp_path / "none.yaml")))
    with pytest.raises(ConfigError, match=r"t\.yaml: network\.zscore_stats: .*none\.yaml: no such z-score"):
        missing.validate("t.yaml")
    bad = replace(zscore, network=replace(zscore.network, zscore_stats=str(_bad_stats(tmp_path, std=[1.0]))))
    with pytest.raises(ConfigError, match=r"network\.zscore_stats: .*bad\.yaml: z-score std has 1 values"):
        bad.validate("t.yaml")
    with pytest.raises(ConfigError, match=r"input_normalization 'whiten' is not one of scale, zscore"):
        TrainConfig.from_dict({"network": {"input_normalization": "whiten"}}).validate("t.yaml")
    zscore.validate("t.yaml")  # the bundled map1 statistics


def test_paper_zscore_config_is_the_paper_config_plus_the_option():
    paper = TrainConfig.from_yaml(config_dir() / "train" / "icm_entropy.yaml")
    zscore = TrainConfig.from_yaml(config_dir() / "train" / "icm_entropy_paper_zscore.yaml")
    assert paper.network.input_normalization == "scale"
    assert (zscore.network.input_normalization, zscore.network.zscore_stats) == ("zscore", "map1")
    expected = replace(paper, variant="icm_entropy_paper_zscore",
                       network=replace(paper.network, input_normalization="zscore"))
    assert zscore == expected


def _pair(stats: ZScoreStats, use_lstm: bool) -> tuple[ActorCritic, ActorCritic]:
    torch.manual_seed(0)
    plain = ActorCritic(NetworkSpec(use_lstm=use_lstm))
    zscored = ActorCritic(NetworkSpec(use_lstm=use_lstm, **network_normalization(stats)))
    zscored.load_state_dict(plain.state_dict())  # the statistics are not in the state_dict
    return plain, zscored


@pytest.mark.parametrize("use_lstm", [True, False])
def test_zscore_network_reads_obs_minus_mean_over_std(use_lstm):
    """The z-scored network on obs is the same weights on (obs - mean) / std, laser and goal
    inputs alike (the heads' goal too), in forward and in unroll."""
    stats = random_stats(1)
    plain, zscored = _pair(stats, use_lstm)
    mean, std = torch.tensor(stats.mean, dtype=torch.float32), torch.tensor(stats.std, dtype=torch.float32)
    obs = torch.rand(6, 5, 75)
    starts = torch.zeros(6, 5)
    starts[3, 1] = 1.0
    state = plain.initial_state(5)
    got = zscored.unroll(obs, state, starts)
    want = plain.unroll((obs - mean) / std, state, starts)
    assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])
    got1, want1 = zscored(obs[0], state), plain((obs[0] - mean) / std, state)
    assert torch.equal(got1[0], want1[0]) and torch.equal(got1[1], want1[1])
    assert not torch.allclose(zscored(obs[0], state)[0], plain(obs[0], state)[0])  # it does change the input


def test_zscore_icm_reads_the_normalized_laser():
    stats = random_stats(2)
    torch.manual_seed(0)
    plain = ICM(IcmSpec())
    zscored = ICM(IcmSpec(input_normalization="zscore", laser_mean=stats.mean[:72], laser_std=stats.std[:72]))
    zscored.load_state_dict(plain.state_dict())
    mean, std = torch.tensor(stats.mean[:72]), torch.tensor(stats.std[:72])
    laser, nxt, actions = torch.rand(8, 72), torch.rand(8, 72), torch.tensor([0, 1, 2, 0, 1, 2, 0, 1])
    got = zscored(laser, nxt, actions)
    want = plain((laser - mean) / std, (nxt - mean) / std, actions)
    assert torch.equal(got[0], want[0]) and torch.equal(got[1], want[1])


def test_specs_reject_unusable_statistics():
    with pytest.raises(ConfigError, match=r"network: z-score mean has 3 values, the input has 75"):
        ActorCritic(NetworkSpec(input_normalization="zscore", input_mean=(0.0,) * 3, input_std=(1.0,) * 3))
    with pytest.raises(ConfigError, match=r"input_normalization 'scale' takes no mean/std"):
        ActorCritic(NetworkSpec(input_mean=(0.0,) * 75, input_std=(1.0,) * 75))
    with pytest.raises(ConfigError, match=r"icm_network: z-score std\[0\] is -1\.0"):
        ICM(IcmSpec(input_normalization="zscore", laser_mean=(0.0,) * 72, laser_std=(-1.0,) + (1.0,) * 71))


def test_a_checkpoint_with_unusable_statistics_is_refused_naming_the_file(tmp_path):
    """The spec's own check, raised while the loader builds it, names the file and the part."""
    from curinav_ros.model.checkpoint import save_random_policy

    path = tmp_path / "bad_stats.pt"
    save_random_policy(path, seed=0)
    data = torch.load(path, weights_only=True)
    data["network"].update(input_normalization="zscore", input_mean=[0.0] * 75, input_std=[1.0] * 74 + [0.0])
    torch.save(data, path)
    want = rf"^{path}: network: z-score std\[74\] is 0\.0; a std must be > 0$"
    with pytest.raises(CheckpointError, match=want):
        load_checkpoint(path)


def _zscore_config() -> TrainConfig:
    return TrainConfig.from_dict({"network": {"input_normalization": "zscore"}})


def test_checkpoint_carries_the_statistics_to_the_deployed_policy(tmp_path):
    config = _zscore_config()
    shared = build_shared(config)
    committed = load_zscore_stats(BUNDLED_STATS)
    assert shared.actor_critic.spec.input_mean == committed.mean
    assert shared.icm.spec.laser_std == committed.std[:72]
    path = tmp_path / "z.pt"
    save_checkpoint(path, actor_critic=shared.actor_critic, icm=shared.icm, config=config,
                    counters={"env_steps": 0, "updates": 0})
    data = load_checkpoint(path)
    assert data["network_spec"] == shared.actor_critic.spec and data["icm_spec"] == shared.icm.spec
    policy = Policy.load(path)  # as curinav evaluate, policy_node and replay load it
    assert policy.model.zscore
    obs = np.random.default_rng(0).random(75).astype(np.float32)
    action = policy.act(obs)
    model = shared.actor_critic
    with torch.no_grad():
        logits, _, _ = model(torch.from_numpy(obs).unsqueeze(0), model.initial_state(1))
    assert action == int(logits.argmax())
    assert np.array_equal(policy.last_probs, torch.softmax(logits[0], 0).numpy())


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("input_std", [1.0] * 40 + [0.0] + [1.0] * 34, r"z\.pt: network: z-score std\[40\] is 0\.0"),
        ("input_mean", [0.0] * 74, r"z\.pt: network: z-score mean has 74 values"),
        ("input_mean", [0.0] * 74 + [float("inf")], r"z\.pt: network\.input_mean\[74\]: expected a finite"),
    ],
)
def test_a_checkpoint_with_bad_statistics_is_refused(tmp_path, key, value, message):
    config = _zscore_config()
    shared = build_shared(config)
    path = tmp_path / "z.pt"
    save_checkpoint(path, actor_critic=shared.actor_critic, icm=None, config=config,
                    counters={"env_steps": 0, "updates": 0})
    data = torch.load(path, weights_only=True)
    data["network"][key] = value
    torch.save(data, path)
    with pytest.raises(CheckpointError, match=message):
        load_checkpoint(path)


def test_resume_refuses_a_checkpoint_whose_statistics_differ_from_the_file(tmp_path):
    config = _zscore_config()
    shared = build_shared(config)
    spec = replace(shared.actor_critic.spec, input_mean=(0.0,) * 75)
    save_checkpoint(tmp_path / "checkpoint.pt", actor_critic=ActorCritic(spec), icm=shared.icm, config=config,
                    counters={"env_steps": 0, "updates": 0})
    with pytest.raises(TrainingError, match=r"config builds now; differing: input_mean$"):
        Trainer.resume(tmp_path)


def test_old_checkpoints_load_as_scale_without_statistics():
    """The bundled model predates the option: it loads as "scale" with no z-score buffers;
    its exact evaluation is test_bundled_model.py's."""
    data = load_checkpoint(map1_model_path())
    assert "input_normalization" not in data["network"]
    assert data["network_spec"].input_normalization == "scale" and data["network_spec"].input_mean == ()
    policy = Policy.load()
    assert not policy.model.zscore and dict(policy.model.named_buffers()) == {}
