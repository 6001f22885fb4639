"""The actor-critic and the Intrinsic Curiosity Module (SPEC.md: Networks).

Observations are ``[laser (num_beams), visits (visit_features), goal (3)]`` as made by
``core.observation.make_observation`` (no visits unless the model has the visit
memory). With ``input_normalization: zscore`` both networks first z-score their
inputs with the statistics their spec holds (``model/normalization.py``); "scale"
feeds the observation as is. The specs (``NetworkSpec``, ``IcmSpec``) and their
factory are in ``model/specs.py``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
import torch.nn.functional as F
from torch import nn

from curinav_ros.core.observation import GOAL_FEATURES
from curinav_ros.model.specs import INIT_SCHEMES, IcmSpec, NetworkSpec

LstmState = tuple[torch.Tensor, torch.Tensor]


def step_inference() -> contextlib.AbstractContextManager:
    """The context for one-step forward passes (rollouts, evaluation): without
    autograd, and without oneDNN (mkldnn), whose conv1d costs several times the
    native kernel on these tiny inputs (`curinav bench train --breakdown` shows
    the rollout forward; docs/HISTORY.md has the measurement). The batched
    backward keeps oneDNN, which is faster there."""
    stack = contextlib.ExitStack()
    stack.enter_context(torch.no_grad())
    stack.enter_context(_onednn_off())
    return stack


@contextlib.contextmanager
def _onednn_off() -> Iterator[None]:
    was = torch.backends.mkldnn.enabled
    torch.backends.mkldnn.enabled = False
    try:
        yield
    finally:
        torch.backends.mkldnn.enabled = was


def _conv_out(n: int, kernel: int, stride: int) -> int:
    return (n - kernel) // stride + 1


def _register_zscore(
    module: nn.Module, mode: str, mean: tuple[float, ...], std: tuple[float, ...]
) -> bool:
    """The z-score statistics as buffers ``input_mean`` / ``input_std`` (not in the
    state_dict: the spec, saved in every checkpoint, holds them); True for "zscore"."""
    if mode != "zscore":
        return False
    module.register_buffer("input_mean", torch.tensor(mean, dtype=torch.float32), persistent=False)
    module.register_buffer("input_std", torch.tensor(std, dtype=torch.float32), persistent=False)
    return True


class ActorCritic(nn.Module):
    """laser -> conv(8,k5,s2) ELU -> conv(8,k3,s2) ELU -> FC64 ELU -> FC16 ELU;
    [., visits, goal] -> LSTM16 (optional); [., goal] -> policy logits and value."""

    def __init__(self, spec: NetworkSpec) -> None:
        super().__init__()
        self.spec = spec
        s = spec
        self.zscore = _register_zscore(self, s.input_normalization, s.input_mean, s.input_std)
        self.conv1 = nn.Conv1d(1, s.conv_channels, s.conv1_kernel, stride=s.conv_stride)
        self.conv2 = nn.Conv1d(s.conv_channels, s.conv_channels, s.conv2_kernel, stride=s.conv_stride)
        n = _conv_out(_conv_out(s.num_beams, s.conv1_kernel, s.conv_stride), s.conv2_kernel, s.conv_stride)
        self.fc1 = nn.Linear(s.conv_channels * n, s.fc1)
        self.fc2 = nn.Linear(s.fc1, s.fc2)
        self.feature_norm = nn.LayerNorm(s.fc2) if s.feature_norm else None
        core_out = s.fc2 + s.visit_features + GOAL_FEATURES
        if s.use_lstm:
            self.lstm = nn.LSTMCell(core_out, s.lstm_cells)
            core_out = s.lstm_cells
        self.policy = nn.Linear(core_out + GOAL_FEATURES, s.num_actions)
        self.value = nn.Linear(core_out + GOAL_FEATURES, 1)

    def initial_state(self, batch: int) -> LstmState | None:
        if not self.spec.use_lstm:
            return None
        zeros = torch.zeros(batch, self.spec.lstm_cells)
        return zeros, zeros.clone()

    def embed(self, obs: torch.Tensor) -> torch.Tensor:
        """Per-step features before the LSTM, for any leading batch shape (..., obs):
        [conv/FC features, visit and goal inputs], all from the normalized observation. This is
        the one place the input normalization is applied (forward and unroll both
        start here and take the heads' goal inputs from its last GOAL_FEATURES)."""
        lead = obs.shape[:-1]
        obs = obs.reshape(-1, obs.shape[-1])
        if self.zscore:
            obs = (obs - self.input_mean) / self.input_std
        laser = obs[:, : self.spec.num_beams] * self.spec.laser_gain
        context = obs[:, self.spec.num_beams :]  # the visit memory's values (if any), the goal
        x = F.elu(self.conv1(laser.unsqueeze(1)))
        x = F.elu(self.conv2(x))
        x = F.elu(self.fc1(x.flatten(1)))
        x = F.elu(self.fc2(x))
        if self.feature_norm is not None:
            x = self.feature_norm(x)
        return torch.cat([x, context], dim=1).reshape(*lead, -1)

    def heads(self, core: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = torch.cat([core, goal], dim=-1)
        return self.policy(z), self.value(z).squeeze(-1)

    def forward(
        self, obs: torch.Tensor, state: LstmState | None
    ) -> tuple[torch.Tensor, torch.Tensor, LstmState | None]:
        """One step for a batch: obs (B, obs) -> logits (B, A), value (B,), new state."""
        core = features = self.embed(obs)
        if self.spec.use_lstm:
            state = self.lstm(core, state)
            core = state[0]
        logits, value = self.heads(core, features[:, -GOAL_FEATURES:])
        return logits, value, state

    def unroll(
        self, obs: torch.Tensor, state: LstmState | None, starts: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, LstmState | None]:
        """A rollout: obs (T, B, obs); ``starts[t, b]`` is 1.0 where a new episode
        begins at step t (its LSTM state is zeroed there). Returns logits (T, B, A),
        values (T, B) and the state after the last step."""
        core = features = self.embed(obs)  # the feed-forward part batched over all T*B steps
        if self.spec.use_lstm:
            outs = []
            h, c = state
            for t in range(obs.shape[0]):
                keep = (1.0 - starts[t]).unsqueeze(1)
                h, c = self.lstm(core[t], (h * keep, c * keep))
                outs.append(h)
            core = torch.stack(outs)
            state = (h, c)
        logits, values = self.heads(core, features[..., -GOAL_FEATURES:])
        return logits, values, state


POLICY_HEAD_NORM = 0.01
VALUE_HEAD_NORM = 1.0


def _normalized_columns_(weight: torch.Tensor, norm: float) -> None:
    """Gaussian rows (one per output), each rescaled to this L2 norm."""
    with torch.no_grad():
        weight.normal_(0.0, 1.0)
        weight.mul_(norm / weight.pow(2).sum(1, keepdim=True).sqrt())


def initialize(model: ActorCritic, scheme: str) -> ActorCritic:
    """Re-initialize ``model``'s weights by ``scheme`` (see INIT_SCHEMES), in place."""
    if scheme not in INIT_SCHEMES:
        raise ValueError(f"network init {scheme!r} is not one of {', '.join(INIT_SCHEMES)}")
    if scheme == "torch":
        return model
    for layer in (model.conv1, model.conv2, model.fc1, model.fc2):
        nn.init.xavier_uniform_(layer.weight)
        nn.init.zeros_(layer.bias)
    _normalized_columns_(model.policy.weight, POLICY_HEAD_NORM)
    _normalized_columns_(model.value.weight, VALUE_HEAD_NORM)
    nn.init.zeros_(model.policy.bias)
    nn.init.zeros_(model.value.bias)
    if model.spec.use_lstm:
        nn.init.zeros_(model.lstm.bias_ih)
        nn.init.zeros_(model.lstm.bias_hh)
    return model


def _mlp(sizes: list[int], last_activation: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if last_activation or i < len(sizes) - 2:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


class ICM(nn.Module):
    """Encoder phi: laser -> 128 -> 64 -> 16 (ELU); inverse: [phi_t, phi_t1] -> 32 ELU
    -> logits; forward: [phi_t, onehot(a)] -> 64 ELU -> 32 ELU -> phi_hat_t1."""

    def __init__(self, spec: IcmSpec) -> None:
        super().__init__()
        self.spec = spec
        self.zscore = _register_zscore(self, spec.input_normalization, spec.laser_mean, spec.laser_std)
        enc = list(spec.encoder)
        self.encoder = _mlp([spec.num_beams, *enc], last_activation=True)
        self.inverse = _mlp([2 * enc[-1], spec.inverse_hidden, spec.num_actions], last_activation=False)
        self.forward_model = _mlp(
            [enc[-1] + spec.num_actions, *spec.forward_hidden, enc[-1]], last_activation=False
        )

    def forward(
        self, laser: torch.Tensor, next_laser: torch.Tensor, actions: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Batch (N, beams), (N, beams), (N,) -> inverse logits (N, A), per-transition
        forward error 0.5 * mean_d (phi_hat - phi_t1)^2, shape (N,)."""
        if self.zscore:  # the same normalization as the actor-critic's laser input
            laser = (laser - self.input_mean) / self.input_std
            next_laser = (next_laser - self.input_mean) / self.input_std
        phi = self.encoder(laser * self.spec.laser_gain)
        phi_next = self.encoder(next_laser * self.spec.laser_gain)
        inverse_logits = self.inverse(torch.cat([phi, phi_next], dim=1))
        onehot = F.one_hot(actions, self.spec.num_actions).to(phi.dtype)
        phi_hat = self.forward_model(torch.cat([phi, onehot], dim=1))
        forward_error = 0.5 * (phi_hat - phi_next).pow(2).mean(dim=1)
        return inverse_logits, forward_error
