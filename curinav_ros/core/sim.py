"""B robots on one map, each in its own episode, stepped together.

``NavSim`` is the simulator core that the trainer's workers, the gymnasium
environment and the ROS ``sim_node`` all use. B = 1 is the paper's setting;
larger B amortises Python overhead over many robots.

Seeding: robot ``i`` of ``reset(seed=s)`` gets its own generator seeded with
``s + i`` and draws all its episodes from it, so robot ``i`` of a B-robot
simulator behaves exactly like a 1-robot simulator reset with seed ``s + i``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from curinav_ros.core.config import RobotConfig, SimConfig
from curinav_ros.core.maps import OccupancyMap, load_map
from curinav_ros.core.observation import make_observation, observation_size
from curinav_ros.core.sensor import RandomizedRobots
from curinav_ros.core.task import Episode, EpisodeSampler, compute_reward
from curinav_ros.core.visits import visit_memory
from curinav_ros.core.world import NUM_ACTIONS, World


@dataclass
class StepResult:
    """Arrays over the B robots."""

    obs: np.ndarray  # float32 (B, obs_size), the observation after the step
    reward: np.ndarray  # float64 (B,), the extrinsic reward R_e
    terminated: np.ndarray  # bool (B,): goal reached or collision
    truncated: np.ndarray  # bool (B,): step cap reached (not terminal)
    info: dict[str, np.ndarray]  # per-term rewards and outcome flags


@dataclass
class PreparedMap:
    """A map indexed for a simulator (walls, laser index, clear cells), built off the hot
    path (``prepare_map``, e.g. in a background thread) and swapped in by ``NavSim.set_map``."""

    map: OccupancyMap
    world: World
    sampler: EpisodeSampler


def prepare_map(map_: str | OccupancyMap | PreparedMap, config: SimConfig | None = None) -> PreparedMap:
    """Load (or take) a map and build what a ``NavSim`` needs to run on it."""
    if isinstance(map_, PreparedMap):
        return map_
    config = config or SimConfig()
    grid = map_ if isinstance(map_, OccupancyMap) else load_map(map_)
    sampler = EpisodeSampler(grid, sampling_robot(config), config.task)
    if config.task.goal_distance_max > 0.0:  # the range draw's distance fields, ahead
        sampler.prepare_goal_fields()
    return PreparedMap(grid, World(grid, config.robot, config.laser), sampler)


def sampling_robot(config: SimConfig) -> RobotConfig:
    """The robot episodes are drawn for: the configured one, or with randomized radii the
    largest radius drawn, so no robot starts touching a wall."""
    rz = config.randomization
    if rz.enabled and rz.robot_radius[1] > config.robot.radius:
        return replace(config.robot, radius=rz.robot_radius[1])
    return config.robot


def distance_scaled_cap(max_steps: int, k: float, geodesic: float, forward_step: float) -> int:
    """An episode's decision cap: ``max_steps``, raised to ceil(k x geodesic / forward_step)
    (k = ``task.step_cap_per_geodesic``; 0, or no finite geodesic: never raised)."""
    if k <= 0.0 or not math.isfinite(geodesic):
        return max_steps
    return max(max_steps, int(math.ceil(k * geodesic / forward_step)))


class NavSim:
    def __init__(
        self,
        map_: str | OccupancyMap | PreparedMap = "map1",
        num_robots: int = 1,
        config: SimConfig | None = None,
        max_steps: int | None = None,
        steps_per_decision: float = 1.0,
    ) -> None:
        """``max_steps`` and the long-goal cap count decisions of the policy;
        ``steps_per_decision`` is how many steps of this simulator one decision
        lasts (1: the paper's protocol, a step per action; sim_node in realtime
        mode steps at its own rate, a policy decides at its own)."""
        if isinstance(num_robots, bool) or not isinstance(num_robots, (int, np.integer)) or num_robots < 1:
            raise ValueError(f"num_robots must be an integer >= 1, got {num_robots!r}")
        self.config = config or SimConfig()
        prepared = prepare_map(map_, self.config)
        self.world = prepared.world
        self.sampler = prepared.sampler
        self.num_robots = int(num_robots)
        self.max_steps = self.config.task.max_steps_train if max_steps is None else int(max_steps)
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps!r}")
        if not (math.isfinite(steps_per_decision) and steps_per_decision > 0):
            raise ValueError(f"steps_per_decision must be > 0, got {steps_per_decision!r}")
        self.steps_per_decision = float(steps_per_decision)
        b = self.num_robots
        self.pose = np.zeros((b, 3))  # x, y, heading
        self.goal = np.zeros((b, 2))
        self.steps = np.zeros(b, dtype=np.int64)
        # Step cap of each robot's episode: max_steps, or more for a long goal
        # (task.step_cap_per_geodesic).
        self.cap = np.full(b, self._in_steps(self.max_steps), dtype=np.int64)
        # Geodesic start-goal distance (m) of each robot's episode where known, else nan.
        self.geodesic = np.full(b, np.nan)
        self.done = np.ones(b, dtype=bool)  # no episode until reset()
        self.ranges = np.zeros((b, self.config.laser.num_beams))
        self.obs = np.zeros((b, self.obs_size), dtype=np.float32)
        self._rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(b)]
        # Sensor and body randomization (core/sensor.py); None: the paper's exact robot.
        self.randomized = RandomizedRobots(self.config, b) if self.config.randomization.enabled else None
        # Each robot's trail this episode (core/visits.py); None: the paper's observation.
        self.visits = visit_memory(self.config.observation, b)

    @property
    def map(self) -> OccupancyMap:
        return self.world.map

    @property
    def obs_size(self) -> int:
        return observation_size(self.config.laser.num_beams, self.config.observation.visit_sectors)

    # -- episodes ------------------------------------------------------------
    def reset(self, seed: int | Sequence[int] | None = None) -> np.ndarray:
        """Start a new episode for every robot; returns observations (B, obs_size)."""
        b = self.num_robots
        if seed is not None:
            seeds = [int(seed) + i for i in range(b)] if np.isscalar(seed) else [int(s) for s in seed]
            if len(seeds) != b:
                raise ValueError(f"reset got {len(seeds)} seeds for {b} robots")
            self.seed_robots(seeds)
        for i in range(b):
            self._start(i, self.sampler.sample(self._rngs[i]))
        return self._observe(np.arange(b))

    def seed_robots(self, seeds: Sequence[int]) -> None:
        """Seed robot i's generators with ``seeds[i]`` without starting episodes (e.g. before
        ``set_episode`` of a fixed set, whose randomized sensors then draw reproducibly)."""
        if len(seeds) != self.num_robots:
            raise ValueError(f"got {len(seeds)} seeds for {self.num_robots} robots")
        self._rngs = [np.random.default_rng(int(s)) for s in seeds]
        if self.randomized is not None:
            self.randomized.seed([int(s) for s in seeds])

    def reset_done(self) -> np.ndarray:
        """Start new episodes for the robots whose episode ended; returns all observations."""
        ended = np.flatnonzero(self.done)
        for i in ended.tolist():
            self._start(i, self.sampler.sample(self._rngs[i]))
        return self._observe(ended)

    def set_episode(self, i: int, episode: Episode) -> np.ndarray:
        """Put robot ``i`` into a given episode (fixed evaluation sets, user goals)."""
        self._start(i, episode)
        return self._observe(np.array([i]))

    def set_goal(self, i: int, goal_x: float, goal_y: float) -> np.ndarray:
        """Give robot ``i`` a new goal from where it stands (e.g. from RViz)."""
        x, y, h = self.pose[i]
        return self.set_episode(i, Episode(float(x), float(y), float(h), goal_x, goal_y))

    def set_map(self, map_: str | OccupancyMap | PreparedMap) -> np.ndarray:
        """Move every robot to another map and start a new episode for each (drawn from its
        own generator, which carries on); returns observations (B, obs_size). With a
        ``PreparedMap`` this only swaps references and draws B episodes."""
        prepared = map_ if isinstance(map_, PreparedMap) else prepare_map(map_, self.config)
        lo_hi = self.sampler.goal_distance_range
        self.world = prepared.world
        self.sampler = prepared.sampler
        self.sampler.set_goal_distance_range(*lo_hi)  # a curriculum's range carries over
        for i in range(self.num_robots):
            self._start(i, self.sampler.sample(self._rngs[i]))
        return self._observe(np.arange(self.num_robots))

    def _in_steps(self, decisions: int) -> int:
        """A number of decisions in steps of this simulator."""
        if self.steps_per_decision == 1.0:
            return decisions
        return max(1, int(math.ceil(decisions * self.steps_per_decision - 1e-9)))

    def episode_cap(self, ep: Episode) -> int:
        """The decision cap of an episode (``distance_scaled_cap`` of its geodesic)."""
        k = self.config.task.step_cap_per_geodesic
        if k <= 0.0:
            return self.max_steps
        forward = self.config.robot.forward_step
        return distance_scaled_cap(self.max_steps, k, self.episode_geodesic(ep), forward)

    def episode_geodesic(self, ep: Episode) -> float:
        """The episode's geodesic start-goal distance (m): its own, else the sampler's grid
        search, else (no path found) the straight line."""
        if ep.geodesic is not None and math.isfinite(ep.geodesic):
            return float(ep.geodesic)
        geo = self.sampler.geodesic_distance(ep.x, ep.y, ep.goal_x, ep.goal_y)
        return geo if math.isfinite(geo) else math.hypot(ep.goal_x - ep.x, ep.goal_y - ep.y)

    def _start(self, i: int, ep: Episode) -> None:
        self.pose[i] = (ep.x, ep.y, ep.heading)
        self.goal[i] = (ep.goal_x, ep.goal_y)
        self.steps[i] = 0
        if self.randomized is not None:
            self.randomized.start(i)
        if self.visits is not None:
            self.visits.reset([i])
        self.cap[i] = self._in_steps(self.episode_cap(ep))
        if self.config.task.step_cap_per_geodesic > 0.0:
            self.geodesic[i] = self.episode_geodesic(ep)
        else:
            self.geodesic[i] = np.nan if ep.geodesic is None else ep.geodesic
        self.done[i] = False

    def _observe(self, robots: np.ndarray | None = None) -> np.ndarray:
        """Scan and observe all robots, or only ``robots``; returns all observations."""
        if robots is None:
            pose, goal = self.pose, self.goal
        else:
            pose, goal = self.pose[robots], self.goal[robots]
        if self.randomized is not None:  # a LaserScan through the scan adapter, as on a robot
            listed = np.arange(self.num_robots) if robots is None else robots
            ranges = self.randomized.scan(self.world, pose, listed)
        else:
            ranges = self.world.scan(pose[:, 0], pose[:, 1], pose[:, 2])
        visits = None if self.visits is None else self.visits.observe(pose, robots)
        obs = make_observation(
            ranges, pose, goal, self.config.laser.max_range, encoding=self.config.observation, visits=visits
        )
        if robots is None:
            self.ranges, self.obs = ranges, obs
        else:
            self.ranges[robots], self.obs[robots] = ranges, obs
        return self.obs.copy()

    # -- stepping ------------------------------------------------------------
    def step(
        self, actions: np.ndarray | Sequence[int] | int, robots: np.ndarray | None = None
    ) -> StepResult:
        """Apply one discrete action (0 forward, 1 left, 2 right) per robot.

        With ``robots`` (indices), only those robots step, ``actions`` has one
        entry per listed robot, and the result covers just them; the others
        keep still (e.g. finished episodes of an evaluation batch).
        """
        count = self.num_robots if robots is None else len(robots)
        actions = self._check_actions(actions, count)
        forward, turn = self.world.action_motion(actions)
        if self.randomized is not None:  # a real base never moves exactly one step
            listed = np.arange(self.num_robots) if robots is None else np.asarray(robots, dtype=np.int64)
            forward, turn = self.randomized.motion(forward, turn, listed)
        return self.step_motion(forward, turn, robots)

    def step_motion(
        self, forward: np.ndarray, turn: np.ndarray, robots: np.ndarray | None = None
    ) -> StepResult:
        """Step with a continuous motion per robot: turn (rad), then drive (m).

        ``step`` is this with the paper's discrete actions; the ROS sim_node
        uses it directly to integrate arbitrary Twists.
        """
        idx = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        if self.done[idx].any():
            ended = np.arange(self.num_robots)[idx][self.done[idx]].tolist()
            raise RuntimeError(f"robots {ended} have no running episode; call reset() or reset_done()")
        pose = self.pose[idx]
        goal = self.goal[idx]
        radius = None if self.randomized is None else self.randomized.radius[idx]
        moved = self.world.move(pose[:, 0], pose[:, 1], pose[:, 2], forward, turn, radius)
        new_xy = np.stack([moved.x, moved.y], axis=1)
        r = compute_reward(
            self.config.reward,
            self.config.task.goal_radius,
            pose[:, :2],
            new_xy,
            moved.heading,
            goal,
            moved.collided,
        )
        self.pose[idx, 0] = moved.x
        self.pose[idx, 1] = moved.y
        self.pose[idx, 2] = moved.heading
        self.steps[idx] += 1
        steps = self.steps[idx]
        terminated = r.reached | r.collided
        truncated = (steps >= self.cap[idx]) & ~terminated
        self.done[idx] = terminated | truncated
        info = {
            "r_main": r.main,
            "r_position": r.position,
            "r_orientation": r.orientation,
            "reached": r.reached,
            "collided": r.collided,
            "steps": steps.copy(),
        }
        obs = self._observe(None if robots is None else idx)
        if robots is not None:
            obs = obs[idx]
        return StepResult(obs, r.total, terminated, truncated, info)

    def _check_actions(self, actions: np.ndarray | Sequence[int] | int, count: int) -> np.ndarray:
        a = np.asarray(actions)
        if a.ndim == 0:
            a = a.reshape(1)
        if a.shape != (count,):
            raise ValueError(f"expected {count} actions, got shape {a.shape}")
        if not np.issubdtype(a.dtype, np.integer):
            if not np.all(np.equal(np.mod(a, 1), 0)):
                raise ValueError(f"actions must be integers 0..{NUM_ACTIONS - 1}, got {a.tolist()}")
            a = a.astype(np.int64)
        bad = (a < 0) | (a >= NUM_ACTIONS)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"action {a[i]} of robot {i} is outside 0..{NUM_ACTIONS - 1}")
        return a
