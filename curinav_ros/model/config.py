"""Training configuration: every hyperparameter of SPEC.md with the paper's value
as the default. ``config/train/*.yaml`` set the variant-specific ones."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from curinav_ros.core.config import ConfigError, SimConfig, build_dataclass, read_yaml
from curinav_ros.core.maps import MapError, resolve_map_path
from curinav_ros.core.mapstream import MapEntry, parse_map_list
from curinav_ros.model.normalization import zscore_stats_for
from curinav_ros.model.specs import INIT_SCHEMES, NetworkSpec
from curinav_ros.resources import config_dir


def parse_name_list(value: Any, where: str) -> tuple[str, ...]:
    """A list of map names or YAML paths (``where`` names it in errors)."""
    if value is None:
        return ()
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) and v for v in value):
        raise ConfigError(f"{where}: expected a list of map names or YAML paths, got {value!r}")
    return tuple(value)


@dataclass(frozen=True)
class A3CConfig:
    lr: float = 1e-4
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8
    rollout_steps: int = 50  # K
    gamma: float = 0.99
    # GAE lambda of the advantages and value targets; 1.0 = the paper's n-step returns
    gae_lambda: float = 1.0
    # Scale each update's advantages to zero mean and unit std over its T x B
    # steps (the policy-gradient step then no longer grows with the reward scale
    # or shrinks as the critic improves); False = the paper's raw advantages.
    normalize_advantages: bool = False
    beta: float = 0.01  # entropy coefficient (0 for A3C- and ICM)
    value_coef: float = 0.5  # total = policy + value_coef * value
    grad_clip: float = 40.0  # max grad norm, actor-critic
    # Linear learning-rate decay of both optimizers, from lr (and icm.lr) down to
    # lr_final_fraction x lr at this many env steps, constant after; 0 = a constant
    # rate, the paper's setting.
    lr_anneal_env_steps: int = 0
    lr_final_fraction: float = 0.1
    # A one-time drop of both learning rates to lr_drop_factor x once a
    # validation evaluation reaches this success ratio (0 = never, the paper's
    # setting): large steps to learn fast, small ones to settle.
    lr_drop_at_success: float = 0.0
    lr_drop_factor: float = 0.3

    def lr_factor(self, env_steps: float) -> float:
        """The factor on the configured learning rates after ``env_steps`` env steps."""
        if self.lr_anneal_env_steps <= 0:
            return 1.0
        done = min(1.0, env_steps / self.lr_anneal_env_steps)
        return 1.0 - done * (1.0 - self.lr_final_fraction)


@dataclass(frozen=True)
class IcmConfig:
    enabled: bool = True
    lambda_f: float = 0.2  # forward-loss weight in the ICM loss
    intrinsic_clip: float = 0.045  # R_i clipped at this (authors' code)
    lambda_i: float = 1.0  # R = R_e + lambda_i * R_i
    lr: float = 1e-4  # own shared Adam, same betas/eps as the actor-critic


@dataclass(frozen=True)
class NetworkConfig:
    use_lstm: bool = True
    laser_gain: float = 1.0  # see model/specs.py NetworkSpec.laser_gain
    # Initial weights of the actor-critic: "torch" (PyTorch's layer defaults) or
    # "a3c" (the compact PyTorch A3C's: near-zero policy head, so the first
    # policy is uniform for every seed); model/specs.py INIT_SCHEMES.
    init: str = "torch"
    # LayerNorm on the trunk's features before the LSTM (model/specs.py NetworkSpec.feature_norm);
    # False = the paper's network.
    feature_norm: bool = False
    # The LSTM's cells (with use_lstm): the policy's only memory within an episode;
    # SPEC.md's network has 16.
    lstm_cells: int = NetworkSpec.lstm_cells
    # "scale" (the observation as is, SPEC.md) or "zscore" (the authors' z-scores
    # with statistics of the training map, read from zscore_stats: a bundled name,
    # "map1" = config/normalization/map1_zscore.yaml, or a .yaml path); model/normalization.py.
    input_normalization: str = "scale"
    zscore_stats: str = "map1"


@dataclass(frozen=True)
class RunConfig:
    map: str = "map1"
    workers: int = 2
    robots_per_worker: int = 1  # B; 1 is the paper's setting
    total_env_steps: int = 20_000_000  # budget; the paper's is 3M updates
    seed: int = 1
    eval_interval_s: float = 60.0  # the evaluator's period
    # > 0: evaluate each time the run's env steps pass another multiple of this
    # instead of every eval_interval_s (a pace that holds on a loaded machine);
    # 0 = by wall clock, as the bundled configs.
    eval_interval_env_steps: int = 0
    eval_episodes: int = 100  # of the fixed, seeded training-map set
    # > 0: evaluate (and keep as best.pt) the moving average of the weights with
    # this half-life in updates instead of the live weights (weight_average.py);
    # 0 = the live weights, as the paper. Training always uses the live weights.
    eval_average_halflife_updates: float = 0.0
    checkpoint_interval_s: float = 300.0
    stop_at_success: float = 1.01  # stop early when an evaluation reaches this (>1 = never)
    max_wall_s: float = 0.0  # stop after this much wall time over all resumes (0 = no limit)
    tensorboard: bool = False  # also write progress and losses as TensorBoard scalars under tb/
    # Training on a stream of maps (core/mapstream.py): a list mixing bundled map
    # names, map_server YAML paths and generator specs ({family, width: [lo, hi],
    # height: [lo, hi], resolution, seeds: [lo, hi], clutter: [lo, hi], slam}).
    # Empty = train on run.map alone, the paper's setting. The evaluator always
    # validates on run.map.
    maps: tuple[MapEntry, ...] = field(default=(), metadata={"parse": parse_map_list})
    # Each worker moves to its next map after this many of its training episodes
    # (over all its robots); the map sequence is drawn from the worker's seed.
    map_switch_episodes: int = 200
    # Build the next map in a background thread while the current one trains.
    map_prefetch: bool = True
    # Maps the evaluator validates on (bundled names such as map1 or
    # validation/hall, or map_server YAML paths), run.eval_episodes split evenly
    # over them, the summary over all their episodes; empty = run.map alone.
    validation_maps: tuple[str, ...] = field(default=(), metadata={"parse": parse_name_list})
    # Fine-tuning: a checkpoint (a .pt path, or a bundled model's name such as
    # generalist_icm_entropy) whose weights a new run starts from, e.g. the generalist
    # on one's own floor plan. Its network and observation must be the ones this
    # config builds; the ICM's weights are taken where both have the same ICM. The
    # optimizer, counters and curriculum start afresh. Empty = random initial
    # weights (network.init), as the paper. A resumed run ignores it.
    init_from: str = ""


@dataclass(frozen=True)
class CurriculumConfig:
    """Widens the geodesic goal range (sim.task.goal_distance_min..max) as training
    success rises; each worker keeps its own, from its own episodes."""

    enabled: bool = False  # off: episodes use the whole configured range (the paper: no range)
    start_max: float = 2.0  # m, the range's upper end at the start
    step: float = 1.0  # m added to the upper end at each widening
    success: float = 0.8  # training success ratio over a window that widens the range
    window_episodes: int = 200  # episodes per window (a worker's, over all its robots)


@dataclass(frozen=True)
class TrainConfig:
    variant: str = "icm_entropy"
    network: NetworkConfig = field(default_factory=NetworkConfig)
    a3c: A3CConfig = field(default_factory=A3CConfig)
    icm: IcmConfig = field(default_factory=IcmConfig)
    run: RunConfig = field(default_factory=RunConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "config") -> TrainConfig:
        return build_dataclass(cls, data or {}, source)

    @classmethod
    def from_yaml(cls, path: str | Path) -> TrainConfig:
        cfg = cls.from_dict(read_yaml(path), str(path))
        cfg.validate(str(path))
        return cfg

    def validate(self, where: str = "config") -> None:
        checks = [
            (self.a3c.lr > 0, "a3c.lr", self.a3c.lr),
            (self.a3c.rollout_steps >= 1, "a3c.rollout_steps", self.a3c.rollout_steps),
            (0 < self.a3c.gamma <= 1, "a3c.gamma", self.a3c.gamma),
            (0 <= self.a3c.gae_lambda <= 1, "a3c.gae_lambda", self.a3c.gae_lambda),
            (self.a3c.lr_anneal_env_steps >= 0, "a3c.lr_anneal_env_steps", self.a3c.lr_anneal_env_steps),
            (0 < self.a3c.lr_final_fraction <= 1, "a3c.lr_final_fraction", self.a3c.lr_final_fraction),
            (0 <= self.a3c.lr_drop_at_success <= 1, "a3c.lr_drop_at_success", self.a3c.lr_drop_at_success),
            (0 < self.a3c.lr_drop_factor <= 1, "a3c.lr_drop_factor", self.a3c.lr_drop_factor),
            (self.a3c.beta >= 0, "a3c.beta", self.a3c.beta),
            (self.network.init in INIT_SCHEMES, f"network.init (one of {', '.join(INIT_SCHEMES)})",
             self.network.init),
            (0 <= self.icm.lambda_f <= 1, "icm.lambda_f", self.icm.lambda_f),
            (self.network.lstm_cells >= 1, "network.lstm_cells", self.network.lstm_cells),
            (self.run.workers >= 1, "run.workers", self.run.workers),
            (self.run.total_env_steps >= 1, "run.total_env_steps", self.run.total_env_steps),
            (self.run.robots_per_worker >= 1, "run.robots_per_worker", self.run.robots_per_worker),
            (self.run.eval_episodes >= 1, "run.eval_episodes", self.run.eval_episodes),
            (self.run.eval_interval_env_steps >= 0, "run.eval_interval_env_steps",
             self.run.eval_interval_env_steps),
            (
                self.run.eval_average_halflife_updates >= 0,
                "run.eval_average_halflife_updates",
                self.run.eval_average_halflife_updates,
            ),
            (self.run.map_switch_episodes >= 1, "run.map_switch_episodes", self.run.map_switch_episodes),
            (
                self.run.eval_episodes >= len(self.run.validation_maps),
                f"run.eval_episodes (at least one per validation map, {len(self.run.validation_maps)})",
                self.run.eval_episodes,
            ),
        ]
        cur = self.curriculum
        if cur.enabled:
            task = self.sim.task
            checks += [
                (task.goal_distance_max > 0, "sim.task.goal_distance_max (curriculum.enabled needs a range)",
                 task.goal_distance_max),
                (cur.start_max > task.goal_distance_min, "curriculum.start_max (must exceed "
                 f"sim.task.goal_distance_min {task.goal_distance_min!r})", cur.start_max),
                (cur.step > 0, "curriculum.step", cur.step),
                (0 < cur.success <= 1, "curriculum.success", cur.success),
                (cur.window_episodes >= 1, "curriculum.window_episodes", cur.window_episodes),
            ]
        for ok, name, value in checks:
            if not ok:
                raise ConfigError(f"{where}: {name} has an invalid value {value!r}")
        self.sim.validate(f"{where}: sim")
        if self.network.input_normalization == "zscore" and self.sim.observation.visit_sectors > 0:
            raise ConfigError(
                f"{where}: network.input_normalization 'zscore' has statistics for the laser and the goal "
                f"only, not for the visit memory (sim.observation.visit_sectors "
                f"{self.sim.observation.visit_sectors}); use 'scale'"
            )
        zscore_stats_for(self.network, self.sim, where)  # a bad statistics file fails here
        # map names and paths (generator specs were checked when parsed)
        named = [("run.maps", i, e) for i, e in enumerate(self.run.maps) if isinstance(e, str)]
        named += [("run.validation_maps", i, e) for i, e in enumerate(self.run.validation_maps)]
        for key, i, entry in named:
            try:
                resolve_map_path(entry)
            except MapError as exc:
                raise ConfigError(f"{where}: {key}[{i}]: {exc}") from None


def resolve_train_config(name_or_path: str) -> Path:
    """A bundled variant name (``icm_entropy``) or a path to a YAML file."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = config_dir() / "train" / f"{name_or_path}.yaml"
    if bundled.is_file():
        return bundled
    names = sorted(p.stem for p in (config_dir() / "train").glob("*.yaml"))
    raise ConfigError(f"no training config '{name_or_path}': not a file, nor one of {', '.join(names)}")


def load_train_config(name_or_path: str) -> TrainConfig:
    """The training config a command names: a bundled variant or a YAML file, validated."""
    path = resolve_train_config(name_or_path)
    return TrainConfig.from_yaml(path)
