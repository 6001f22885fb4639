"""Gymnasium environment ``CuriNav-v0``: one robot of the simulator core.

``gymnasium.make("CuriNav-v0", map="map1")``; ``max_episode_steps`` is not
needed, the core truncates at the step cap itself (7000 in training, pass
``max_steps=400`` for the evaluation cap).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from curinav_ros.core.config import SimConfig
from curinav_ros.core.sim import NavSim
from curinav_ros.core.world import NUM_ACTIONS


class CuriNavEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(
        self,
        map: str = "map1",  # noqa: A002 - the natural keyword for users
        config: SimConfig | None = None,
        max_steps: int | None = None,
    ) -> None:
        self.sim = NavSim(map, num_robots=1, config=config, max_steps=max_steps)
        beams = self.sim.config.laser.num_beams
        visits = self.sim.config.observation.visit_sectors  # the visit memory's values, in [0, 1]
        low = np.concatenate([np.zeros(beams + visits + 1), [-1.0, -1.0]]).astype(np.float32)
        high = np.concatenate([np.ones(beams + visits), [np.inf, 1.0, 1.0]]).astype(np.float32)
        self.observation_space = gym.spaces.Box(low=low, high=high, dtype=np.float32)
        self.action_space = gym.spaces.Discrete(NUM_ACTIONS)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None:
            # Draw the episode seed from gymnasium's np_random so seeding once
            # makes every later episode reproducible too.
            seed = int(self.np_random.integers(2**63 - 1))
        obs = self.sim.reset(seed=seed)
        return obs[0], self._info()

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is outside 0..{NUM_ACTIONS - 1}")
        r = self.sim.step(np.array([action], dtype=np.int64))
        info = {k: v[0].item() for k, v in r.info.items()}
        info.update(self._info())
        return r.obs[0], float(r.reward[0]), bool(r.terminated[0]), bool(r.truncated[0]), info

    def _info(self) -> dict[str, Any]:
        x, y, h = self.sim.pose[0]
        gx, gy = self.sim.goal[0]
        return {"pose": (float(x), float(y), float(h)), "goal": (float(gx), float(gy))}
