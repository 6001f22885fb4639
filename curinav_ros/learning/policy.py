"""A trained policy for deployment: load a checkpoint, act greedily.

Used by ``curinav evaluate`` and the ROS ``policy_node``; it holds the LSTM
state between calls, and ``reset()`` starts a new episode (a new goal).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from curinav_ros.core.config import SimConfig
from curinav_ros.learning.checkpoint import CheckpointError, build_models, load_checkpoint
from curinav_ros.learning.model.networks import ActorCritic

__all__ = ["CheckpointError", "Policy", "bundled_model_path", "default_model_path", "map1_model_path"]

# The bundled policies (curinav_ros/models/; README "Which model to use"):
# the generalist, trained on generated floor plans with sensor and body
# randomization (config/train/generalist_icm_entropy.yaml), for buildings it
# has never seen; the Map1 policy, trained on map1 alone, for the paper's protocol.
GENERALIST_MODEL = "generalist_icm_entropy.pt"
MAP1_MODEL = "map1_icm_entropy.pt"
DEFAULT_MODEL = GENERALIST_MODEL


def bundled_model_path(name: str = DEFAULT_MODEL) -> Path:
    """A policy shipped inside the package, by file name."""
    return Path(__file__).resolve().parent.parent / "models" / name


def default_model_path() -> Path:
    """The policy policy_node and the demo use when given no model: the generalist."""
    return bundled_model_path(DEFAULT_MODEL)


def map1_model_path() -> Path:
    """The bundled Map1 policy (the paper's protocol: trained and tested on map1)."""
    return bundled_model_path(MAP1_MODEL)


class Policy:
    def __init__(self, model: ActorCritic, sim_config: SimConfig, source: str = "") -> None:
        self.model = model.eval()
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
        return self.model.spec.num_beams + 3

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
