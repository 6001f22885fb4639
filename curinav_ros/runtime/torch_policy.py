"""A trained torch policy: load a checkpoint, act greedily.

The torch runtime behind ``curinav_ros.runtime`` (``Navigator``, ``load_policy``;
``runtime/onnx_policy.py`` is the torch-free one with the same interface). It
holds the LSTM state between ``act`` calls, and ``reset()`` starts a new
episode (a new goal); ``forward_batch`` steps many robots with their state
passed in (the evaluators).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from curinav_ros.core.config import SimConfig
from curinav_ros.core.observation import observation_size
from curinav_ros.model.checkpoint import CheckpointError, build_models, load_checkpoint
from curinav_ros.model.networks import ActorCritic, LstmState, step_inference
from curinav_ros.resources import (  # the bundled models' names stay importable from here
    DEFAULT_MODEL,
    GENERALIST_MODEL,
    MAP1_MODEL,
    bundled_model_path,
    default_model_path,
    map1_model_path,
)

__all__ = [
    "DEFAULT_MODEL",
    "GENERALIST_MODEL",
    "MAP1_MODEL",
    "CheckpointError",
    "Policy",
    "bundled_model_path",
    "default_model_path",
    "map1_model_path",
]


class Policy:
    def __init__(
        self, model: ActorCritic, sim_config: SimConfig, source: str = "", set_eval: bool = True
    ) -> None:
        """``set_eval`` False leaves the model's train/eval mode alone (a model in training)."""
        self.model = model.eval() if set_eval else model
        self.sim_config = sim_config
        self.source = source
        self._state = model.initial_state(1)
        # The last act()'s action probabilities (softmax of the logits) and value estimate.
        self.last_probs = np.zeros(model.spec.num_actions, dtype=np.float32)
        self.last_value = 0.0

    @classmethod
    def load(cls, path: str | Path | None = None) -> Policy:
        path = Path(path) if path else default_model_path()
        data = load_checkpoint(path)
        model, _ = build_models(data)
        return cls(model, data["train_config_obj"].sim, str(path))

    @property
    def num_beams(self) -> int:
        return self.model.spec.num_beams

    @property
    def obs_size(self) -> int:
        return observation_size(self.model.spec.num_beams, self.model.spec.visit_features)

    def reset(self) -> None:
        self._state = self.model.initial_state(1)

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> int:
        """Greedy action (0 forward, 1 left, 2 right) for one observation."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.shape != (self.obs_size,):
            raise ValueError(f"observation has shape {obs.shape}, the model needs ({self.obs_size},)")
        logits, value, self._state = self.model(torch.from_numpy(obs).unsqueeze(0), self._state)
        self.last_probs = torch.softmax(logits[0], dim=0).numpy()
        self.last_value = float(value[0])
        return int(logits.argmax(dim=1).item())

    # -- many robots at once (the evaluators) ------------------------------------------
    def initial_batch_state(self, batch: int) -> LstmState | None:
        return self.model.initial_state(batch)

    def forward_batch(
        self, obs: np.ndarray, state: LstmState | None
    ) -> tuple[np.ndarray, np.ndarray, LstmState | None]:
        """Logits (B, A), values (B,) and the new state for observations (B, obs)."""
        with step_inference():
            logits, value, state = self.model(torch.from_numpy(np.ascontiguousarray(obs, np.float32)), state)
        return logits.numpy(), value.numpy(), state

    def select_state(self, state: LstmState | None, rows: np.ndarray) -> LstmState | None:
        if state is None:
            return None
        index = torch.from_numpy(rows)
        return state[0][index], state[1][index]

    def assign_state(self, state: LstmState | None, rows: np.ndarray, sub: LstmState | None) -> None:
        if state is not None and sub is not None:
            index = torch.from_numpy(rows)
            state[0][index], state[1][index] = sub
