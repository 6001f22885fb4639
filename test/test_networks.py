"""Architecture of SPEC.md: parameter counts (computed by hand) and shapes."""

import pytest
import torch

from curinav_ros.model.networks import ICM, ActorCritic, IcmSpec, NetworkSpec


def count(model: torch.nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def test_actor_critic_parameter_count_with_lstm():
    # conv1 1*8*5+8=48; conv2 8*8*3+8=200; 72 -> 34 -> 16 samples, so fc1 8*16*64+64=8256;
    # fc2 64*16+16=1040; LSTMCell(19->16) 4*16*(19+16)+2*4*16=2368; heads on 16+3:
    # policy 19*3+3=60, value 19+1=20.
    assert count(ActorCritic(NetworkSpec(use_lstm=True))) == 48 + 200 + 8256 + 1040 + 2368 + 60 + 20


def test_actor_critic_parameter_count_without_lstm():
    # heads on [fc2 (16), goal (3), goal (3)] = 22: policy 22*3+3=69, value 23
    assert count(ActorCritic(NetworkSpec(use_lstm=False))) == 48 + 200 + 8256 + 1040 + 69 + 23


def test_icm_parameter_count():
    encoder = (72 * 128 + 128) + (128 * 64 + 64) + (64 * 16 + 16)
    inverse = (32 * 32 + 32) + (32 * 3 + 3)
    forward = (19 * 64 + 64) + (64 * 32 + 32) + (32 * 16 + 16)
    assert count(ICM(IcmSpec())) == encoder + inverse + forward


def test_shapes_step_and_unroll_agree():
    torch.manual_seed(0)
    model = ActorCritic(NetworkSpec())
    t, b = 5, 3
    obs = torch.rand(t, b, 75)
    starts = torch.zeros(t, b)
    starts[2, 1] = 1.0  # robot 1 starts a new episode at step 2
    state = model.initial_state(b)
    logits, values, end_state = model.unroll(obs, state, starts)
    assert logits.shape == (t, b, 3) and values.shape == (t, b)
    assert end_state[0].shape == (b, 16)
    # Step by step, zeroing the state where an episode starts, gives the same outputs.
    h = model.initial_state(b)
    for k in range(t):
        keep = (1 - starts[k]).unsqueeze(1)
        lg, v, h = model(obs[k], (h[0] * keep, h[1] * keep))
        torch.testing.assert_close(lg, logits[k])
        torch.testing.assert_close(v, values[k])


def test_icm_outputs():
    icm = ICM(IcmSpec())
    inv, fwd = icm(torch.rand(4, 72), torch.rand(4, 72), torch.tensor([0, 1, 2, 0]))
    assert inv.shape == (4, 3) and fwd.shape == (4,)
    assert (fwd >= 0).all()


def test_a3c_init_gives_a_near_uniform_first_policy_for_every_seed():
    from curinav_ros.model.networks import initialize

    obs = torch.rand(256, 75)
    for seed in range(1, 6):
        torch.manual_seed(seed)
        model = initialize(ActorCritic(NetworkSpec()), "a3c")
        logits, value, _ = model(obs, model.initial_state(256))
        probs = torch.softmax(logits, -1)
        assert (probs - 1 / 3).abs().max() < 0.02, seed
        assert model.policy.weight.detach().norm(dim=1).tolist() == pytest.approx([0.01] * 3, rel=1e-4)
        assert model.value.weight.norm(dim=1).item() == pytest.approx(1.0, rel=1e-4)
        assert model.lstm.bias_ih.abs().sum() == 0 and model.policy.bias.abs().sum() == 0
    torch.manual_seed(1)
    default = ActorCritic(NetworkSpec()).state_dict()
    torch.manual_seed(1)
    unchanged = initialize(ActorCritic(NetworkSpec()), "torch").state_dict()
    assert all(torch.equal(default[k], unchanged[k]) for k in default)


def test_unknown_init_scheme_is_an_error_that_names_it():
    from curinav_ros.model.networks import initialize

    with pytest.raises(ValueError, match="'xavier'.*torch, a3c"):
        initialize(ActorCritic(NetworkSpec()), "xavier")


def test_config_rejects_an_unknown_init_scheme_by_field_and_value():
    from curinav_ros.core.config import ConfigError
    from curinav_ros.model.config import TrainConfig

    message = r"t\.yaml: network\.init \(one of torch, a3c\) has an invalid value 'zero'"
    with pytest.raises(ConfigError, match=message):
        TrainConfig.from_dict({"network": {"init": "zero"}}).validate("t.yaml")


def test_feature_norm_adds_a_layer_norm_before_the_lstm_and_round_trips(tmp_path):
    from curinav_ros.model.checkpoint import build_models, load_checkpoint, save_checkpoint
    from curinav_ros.model.config import TrainConfig

    plain = ActorCritic(NetworkSpec())
    normed = ActorCritic(NetworkSpec(feature_norm=True))
    assert count(normed) == count(plain) + 2 * 16  # the LayerNorm's gain and bias over fc2's 16
    # large inputs: the trunk features reach the LSTM with zero mean and unit std per step
    obs = torch.rand(64, 75) * 50
    features = normed.embed(obs)[:, :16].detach()
    assert features.mean(1).abs().max() < 1e-4
    assert (features.std(1, unbiased=False) - 1).abs().max() < 1e-3
    plain_std = plain.embed(obs)[:, :16].detach().std(1, unbiased=False)
    assert (plain_std - 1).abs().max() > 0.05  # without it they are not
    # a checkpoint carries the flag and the LayerNorm's weights
    with torch.no_grad():
        normed.feature_norm.weight.mul_(1.7)
    save_checkpoint(tmp_path / "c.pt", actor_critic=normed, icm=None, config=TrainConfig(), counters={})
    loaded, _ = build_models(load_checkpoint(tmp_path / "c.pt"))
    assert loaded.spec.feature_norm
    assert torch.equal(loaded.feature_norm.weight, normed.feature_norm.weight)
    logits, value, _ = normed(obs[:4], normed.initial_state(4))
    logits2, value2, _ = loaded(obs[:4], loaded.initial_state(4))
    assert torch.allclose(logits, logits2) and torch.allclose(value, value2)


def test_bundled_model_has_no_feature_norm():
    from curinav_ros.model.checkpoint import build_models, load_checkpoint
    from curinav_ros.runtime.torch_policy import map1_model_path

    model, _ = build_models(load_checkpoint(map1_model_path()))
    assert not model.spec.feature_norm and model.feature_norm is None


def test_network_lstm_cells_of_a_training_config_reach_the_model(tmp_path):
    """network.lstm_cells (default SPEC's 16) sizes the LSTM the trainer builds, and is checked."""
    from dataclasses import replace

    from curinav_ros.core.config import ConfigError
    from curinav_ros.model.config import TrainConfig, load_train_config
    from curinav_ros.model.specs import model_specs

    assert model_specs(TrainConfig())[0].lstm_cells == 16
    config = load_train_config("generalist_lstm64_icm_entropy")
    spec, _ = model_specs(config)
    assert spec.lstm_cells == 64 and ActorCritic(spec).lstm.hidden_size == 64
    bad = replace(config, network=replace(config.network, lstm_cells=0))
    with pytest.raises(ConfigError, match="network.lstm_cells"):
        bad.validate("test")
