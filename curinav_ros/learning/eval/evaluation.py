"""The evaluation protocol (SPEC.md): greedy policy, a fixed seeded episode set
per map, 400-step cap; all episodes of a set run as one batch of robots.

Beyond the paper (SPEC_NOTES.md "Evaluation for generalization"): the held-out
suite's maps and episodes (``learning/heldout.py``), episode sets drawn in a
geodesic range (``goal_distance_episodes``), a distance-scaled step cap and a
simulated real scanner (``SENSOR_PRESETS``) are options of ``curinav evaluate``
(``learning/report.py``); without them every number is as before."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from curinav_ros.core.config import SimConfig
from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.core.maps import MapError, OccupancyMap, load_map
from curinav_ros.core.sim import NavSim, sampling_robot
from curinav_ros.core.task import Episode, EpisodeSampler, spl
from curinav_ros.learning.model.networks import ActorCritic, step_inference
from curinav_ros.resources import maps_dir

EVAL_SEED = 20180415  # the fixed test set ("300 random episodes", paper Sec. IV)
VALIDATION_SEED = 777  # the training-time evaluator's own set, so model selection
# never looks at the test set


@dataclass(frozen=True)
class EvalSettings:
    """The numbers of ``curinav evaluate``'s generalization options."""

    # --max-steps auto with a checkpoint trained at fixed caps (task.step_cap_per_geodesic
    # 0): this k in max(max_steps_eval, ceil(k x geodesic / forward_step)).
    auto_step_cap_per_geodesic: float = 3.0
    # Success by geodesic distance band (m, band edges) on maps whose longer side is
    # above band_min_side m.
    distance_bands: tuple[float, ...] = (3.0, 7.0, 15.0)
    band_min_side: float = 10.0
    progress_every_s: float = 10.0  # stderr progress lines of a long evaluation


EVAL_SETTINGS = EvalSettings()


def map_source(map_: str | OccupancyMap) -> str | OccupancyMap:
    """What ``load_map``/``NavSim`` take for an evaluation map name: a held-out suite map
    (``heldout/rooms_03``) is its YAML under maps/heldout/, anything else itself."""
    from curinav_ros.learning.eval import heldout

    return str(heldout.map_path(map_)) if heldout.is_suite_name(map_) else map_


def episodes_file(map_name: str) -> Path:
    return maps_dir() / "episodes" / f"{map_name}.json"


def generate_episodes(map_: str, count: int, seed: int, sim: SimConfig | None = None) -> list[Episode]:
    """``count`` episodes drawn deterministically from ``seed`` (for the largest robot
    radius of a randomized config, ``sim.sampling_robot``)."""
    sim = sim or SimConfig()
    sampler = EpisodeSampler(load_map(map_source(map_)), sampling_robot(sim), sim.task)
    rng = np.random.default_rng(seed)
    return [sampler.sample(rng) for _ in range(count)]


def goal_distance_episodes(
    map_: str, count: int, lo: float, hi: float, sim: SimConfig | None = None, seed: int = EVAL_SEED
) -> list[Episode]:
    """``count`` episodes of ``map_`` whose geodesic start-goal distance lies in [lo, hi] m,
    drawn from ``seed`` by the training sampler's range draw (``EpisodeSampler``), so the
    set is the same for every policy. MapError naming the map and the range when the map
    holds no such pair (checked before any draw) or a draw found none. The episodes carry
    no geodesic: the evaluation computes the exact one of each, as for any fixed set."""
    sim = sim or SimConfig()
    task = replace(sim.task, goal_distance_min=float(lo), goal_distance_max=float(hi))
    sampler = EpisodeSampler(load_map(map_source(map_)), sampling_robot(sim), task)
    sampler.prepare_goal_fields()
    fields = [sampler.goal_field(j)[2] for j in range(sampler.num_goal_sources)]
    longest = max((float(d[-1]) for d in fields if d.size), default=0.0)
    flag = f"--goal-distance {lo:g}:{hi:g}"
    if longest < lo:
        raise MapError(
            f"{flag}: map '{map_}' has no start-goal pair with a geodesic distance in "
            f"[{lo:g}, {hi:g}] m (the longest it holds is about {longest:.1f} m)"
        )
    rng = np.random.default_rng(seed)
    episodes = [sampler.sample(rng) for _ in range(count)]
    if sampler.range_misses:
        raise MapError(
            f"{flag}: map '{map_}' holds too few start-goal pairs with a geodesic distance in "
            f"[{lo:g}, {hi:g}] m ({sampler.range_misses} of {count} draws found none)"
        )
    return [replace(ep, geodesic=None) for ep in episodes]


def write_episode_set(path: Path, map_name: str, episodes: list[Episode], seed: int) -> None:
    doc = {
        "map": map_name,
        "seed": seed,
        "episodes": [[e.x, e.y, e.heading, e.goal_x, e.goal_y] for e in episodes],
    }
    text = json.dumps(doc, indent=0).encode()
    atomic_write_bytes(path, lambda f: f.write(text))


def fixed_test_set(map_: str, count: int = 300, sim: SimConfig | None = None) -> list[Episode]:
    """The fixed test set of a map: the saved file under maps/episodes/ for a
    bundled map, the suite's stored set for a held-out map (with their geodesic
    distances), else generated from EVAL_SEED (identical for every policy)."""
    from curinav_ros.learning.eval import heldout

    if heldout.is_suite_name(map_):
        return heldout.read_episodes(map_)[:count]
    path = episodes_file(map_)
    if path.is_file():
        doc = json.loads(path.read_text())
        saved = [Episode(*map(float, row)) for row in doc["episodes"]]
        if len(saved) >= count:
            return saved[:count]
    return generate_episodes(map_, count, EVAL_SEED, sim)


@dataclass
class EvalResult:
    map: str
    success: np.ndarray  # bool per episode
    collision: np.ndarray
    timeout: np.ndarray
    steps: np.ndarray  # int per episode
    total_reward: np.ndarray  # extrinsic, per episode
    path_length: np.ndarray  # m driven per episode
    geodesic: np.ndarray  # m, shortest collision-free start-goal distance per episode
    paths: list[np.ndarray] = field(default_factory=list)  # (steps+1, 3) poses if recorded

    def summary(self) -> dict[str, float]:
        """Per-set numbers; percentages as 0-100. ``spl_pct`` is SPL (success weighted by
        path length, Anderson et al. 2018) x 100, so it reads beside ``success_pct``
        (SPL <= success)."""
        ok = self.success
        steps_ok = self.steps[ok] if ok.any() else np.array([np.nan])
        return {
            "episodes": int(ok.size),
            "success_pct": 100.0 * float(ok.mean()),
            "collision_pct": 100.0 * float(self.collision.mean()),
            "timeout_pct": 100.0 * float(self.timeout.mean()),
            "steps_mean": float(self.steps.mean()),
            "steps_std": float(self.steps.std()),
            "steps_success_mean": float(np.mean(steps_ok)),
            "steps_success_std": float(np.std(steps_ok)),
            "reward_mean": float(self.total_reward.mean()),
            "spl_pct": 100.0 * spl(ok, self.geodesic, self.path_length),
        }


def merged(name: str, results: list[EvalResult]) -> EvalResult:
    """The episodes of several results as one (a suite's summary row)."""
    return EvalResult(
        map=name,
        **{
            k: np.concatenate([getattr(r, k) for r in results])
            for k in ("success", "collision", "timeout", "steps", "total_reward", "path_length", "geodesic")
        },
    )


_GEODESIC_CACHE: dict[tuple, np.ndarray] = {}  # the evaluator reuses one validation set


def stored_geodesics(map_: str | OccupancyMap, episodes: list[Episode]) -> np.ndarray | None:
    """The held-out suite's stored geodesic distances of ``episodes`` (computed when the suite
    was built by the same search as ``geodesic_distances``), or None: compute them."""
    from curinav_ros.learning.eval import heldout

    if not heldout.is_suite_name(map_) or any(e.geodesic is None for e in episodes):
        return None
    return np.array([float(e.geodesic) for e in episodes])


def geodesic_distances(sim: NavSim, episodes: list[Episode]) -> np.ndarray:
    """Geodesic start-goal distance (m) of each episode, by the grid search of the episode
    sampler (``EpisodeSampler.geodesic_distance``); the straight-line distance where the
    search finds none. Cached per map, clearance and episode list."""
    sampler = sim.sampler
    key = (
        sim.map.source,
        sim.map.resolution,
        sim.map.origin,
        sim.map.occupied.shape,
        sim.config.robot.radius,
        sim.config.task.sample_margin,
        tuple((e.x, e.y, e.goal_x, e.goal_y) for e in episodes),
    )
    cached = _GEODESIC_CACHE.get(key)
    if cached is None:
        cached = np.array([sampler.geodesic_distance(e.x, e.y, e.goal_x, e.goal_y) for e in episodes])
        straight = np.array([np.hypot(e.goal_x - e.x, e.goal_y - e.y) for e in episodes])
        cached = np.where(np.isfinite(cached), cached, straight)
        if len(_GEODESIC_CACHE) >= 16:
            _GEODESIC_CACHE.clear()
        _GEODESIC_CACHE[key] = cached
    return cached.copy()


def evaluate(
    model: ActorCritic,
    map_: str,
    episodes: list[Episode],
    sim_config: SimConfig,
    record_paths: bool = False,
    progress: Callable[[int, int], None] | None = None,
    geodesic: np.ndarray | None = None,
) -> EvalResult:
    """Run every episode greedily to its end (goal, collision or the evaluation cap).
    ``progress(done, total)`` is called after every step of the batch. ``geodesic``: the
    episodes' geodesic distances when already known (``stored_geodesics``), else computed."""
    with step_inference():
        return _evaluate(model, map_, episodes, sim_config, record_paths, progress, geodesic)


def _evaluate(
    model: ActorCritic,
    map_: str,
    episodes: list[Episode],
    sim_config: SimConfig,
    record_paths: bool,
    progress: Callable[[int, int], None] | None = None,
    known_geodesic: np.ndarray | None = None,
) -> EvalResult:
    n = len(episodes)
    sim = NavSim(map_source(map_), num_robots=n, config=sim_config, max_steps=sim_config.task.max_steps_eval)
    if sim.randomized is not None:  # a simulated scanner's noise, the same for every policy
        sim.seed_robots([EVAL_SEED + i for i in range(n)])
    geodesic = geodesic_distances(sim, episodes) if known_geodesic is None else np.array(known_geodesic)
    if sim_config.task.step_cap_per_geodesic > 0:  # the cap scales with each episode's distance
        episodes = [replace(ep, geodesic=float(g)) for ep, g in zip(episodes, geodesic, strict=True)]
    for i, ep in enumerate(episodes):
        sim.set_episode(i, ep)
    obs = sim.obs.copy()
    state = model.initial_state(n)  # kept for all n robots; only active rows advance
    success = np.zeros(n, dtype=bool)
    collision = np.zeros(n, dtype=bool)
    timeout = np.zeros(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    total = np.zeros(n)
    driven = np.zeros(n)
    paths = [[sim.pose[i].copy()] for i in range(n)] if record_paths else []
    active = np.arange(n)
    while active.size:
        rows = torch.from_numpy(active)
        sub = None if state is None else (state[0][rows], state[1][rows])
        logits, _, sub = model(torch.from_numpy(obs[active]), sub)
        if state is not None:
            state[0][rows], state[1][rows] = sub
        actions = logits.argmax(dim=1).numpy()
        before = sim.pose[active, :2].copy()
        r = sim.step(actions, robots=active)
        driven[active] += np.hypot(*(sim.pose[active, :2] - before).T)
        obs[active] = r.obs
        total[active] += r.reward
        steps[active] = r.info["steps"]
        success[active] = r.info["reached"]
        collision[active] = r.info["collided"]
        timeout[active] = r.truncated
        if record_paths:
            for i in active.tolist():
                paths[i].append(sim.pose[i].copy())
        active = active[~(r.terminated | r.truncated)]
        if progress is not None:
            progress(n - active.size, n)
    return EvalResult(
        map=str(map_),
        success=success,
        collision=collision,
        timeout=timeout,
        steps=steps,
        total_reward=total,
        path_length=driven,
        geodesic=geodesic,
        paths=[np.asarray(p) for p in paths],
    )
