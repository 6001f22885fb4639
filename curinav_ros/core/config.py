"""The simulator's numbers, with the paper's values as defaults (SPEC.md).

Every number of the method lives here or in ``config/sim.yaml``; code reads
it from these dataclasses and never repeats it as a literal.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message names which."""


def read_yaml(path: Path, error: type[ValueError] = ConfigError) -> Any:
    """The parsed YAML file, or ``error`` naming the file and what is wrong."""
    try:
        return yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML: {exc}") from None


@dataclass(frozen=True)
class RobotConfig:
    radius: float = 0.10  # m, disc robot (SPEC: Task)
    forward_step: float = 0.06  # m per "forward" action (SPEC: Actions)
    turn_step_deg: float = 8.0  # degrees per "turn" action (SPEC: Actions)

    @property
    def turn_step(self) -> float:
        return math.radians(self.turn_step_deg)


@dataclass(frozen=True)
class LaserConfig:
    num_beams: int = 72  # SPEC: Observation
    fov_deg: float = 180.0  # centred on the heading
    max_range: float = 7.0  # m

    @property
    def angle_min(self) -> float:
        return -math.radians(self.fov_deg) / 2.0

    @property
    def angle_increment(self) -> float:
        return math.radians(self.fov_deg) / (self.num_beams - 1)

    def beam_angles(self) -> list[float]:
        """Beam angles in the robot frame, right-most first (ROS LaserScan order)."""
        return [self.angle_min + i * self.angle_increment for i in range(self.num_beams)]


@dataclass(frozen=True)
class RewardConfig:
    r_reach: float = 1.0
    r_collision: float = -5.0
    r_position: float = -0.05
    lambda_g: float = 0.15
    lambda_p: float = 1.0
    lambda_w: float = 1.0 / (200.0 * math.pi)


@dataclass(frozen=True)
class TaskConfig:
    goal_radius: float = 0.20  # m, reached when the centre is this close
    max_steps_train: int = 7000  # step cap (truncation) in training
    max_steps_eval: int = 400  # step cap in evaluation
    # Extra clearance (m) over the robot radius when sampling start/goal cells,
    # so a sampled pose is never touching a wall.
    sample_margin: float = 0.02
    min_start_goal_distance: float = 0.30  # m, start must not be already terminal
    max_sample_tries: int = 1000
    # Long goals (SPEC "Beyond the paper"): draw start-goal pairs whose geodesic
    # distance (shortest collision-free path of the robot disc) lies in
    # [goal_distance_min, goal_distance_max] m. goal_distance_max 0 = no range:
    # the paper's uniform draw over the start's free region.
    goal_distance_min: float = 0.0
    goal_distance_max: float = 0.0
    # The range draw pairs one of this many fixed clear cells of a map (each with a
    # precomputed distance field) with a uniform clear cell (task.py).
    goal_sources: int = 16
    # Step cap scaled by the geodesic distance: an episode's cap is
    # max(max_steps_train or max_steps_eval, ceil(step_cap_per_geodesic x geodesic
    # / robot.forward_step)). 0 = the fixed caps, the paper's setting.
    step_cap_per_geodesic: float = 0.0


# Goal-distance encodings of the observation (observation.py).
GOAL_ENCODINGS = ("linear", "log")


@dataclass(frozen=True)
class ObservationConfig:
    # How the goal distance d enters the observation (observation.py):
    # "linear": d / laser.max_range, the paper's scaling (saturates in meaning
    #   beyond the 7 m the laser sees, and grows without bound);
    # "log": log(1 + d / goal_distance_scale) / log(1 + laser.max_range /
    #   goal_distance_scale), 1 at the laser range like "linear", finer near the
    #   goal, and still rising (slowly) at 50 m.
    goal_encoding: str = "linear"
    goal_distance_scale: float = 1.0  # m, the knee of the "log" encoding


@dataclass(frozen=True)
class SimConfig:
    robot: RobotConfig = field(default_factory=RobotConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, source: str = "config") -> SimConfig:
        cfg = build_dataclass(cls, data or {}, source)
        cfg.validate(source)
        return cfg

    def validate(self, where: str = "config") -> None:
        """Raise ``ConfigError`` naming the first field of the long-goal and
        observation settings whose value is out of range."""
        t, o = self.task, self.observation
        if not t.goal_distance_min >= 0.0:
            raise ConfigError(f"{where}: task.goal_distance_min must be >= 0 m, got {t.goal_distance_min!r}")
        if not t.goal_distance_max >= 0.0:
            raise ConfigError(f"{where}: task.goal_distance_max must be >= 0 m, got {t.goal_distance_max!r}")
        if t.goal_distance_max > 0.0 and t.goal_distance_max <= t.goal_distance_min:
            raise ConfigError(
                f"{where}: task.goal_distance_max {t.goal_distance_max!r} must exceed "
                f"task.goal_distance_min {t.goal_distance_min!r} (or be 0: no range)"
            )
        if t.goal_distance_max == 0.0 and t.goal_distance_min > 0.0:
            raise ConfigError(
                f"{where}: task.goal_distance_min {t.goal_distance_min!r} needs a "
                "task.goal_distance_max above it"
            )
        if t.goal_sources < 1:
            raise ConfigError(f"{where}: task.goal_sources must be >= 1, got {t.goal_sources!r}")
        if not t.step_cap_per_geodesic >= 0.0:
            raise ConfigError(
                f"{where}: task.step_cap_per_geodesic must be >= 0, got {t.step_cap_per_geodesic!r}"
            )
        if o.goal_encoding not in GOAL_ENCODINGS:
            raise ConfigError(
                f"{where}: observation.goal_encoding {o.goal_encoding!r} is not one of "
                f"{', '.join(GOAL_ENCODINGS)}"
            )
        if not o.goal_distance_scale > 0.0:
            raise ConfigError(
                f"{where}: observation.goal_distance_scale must be > 0 m, got {o.goal_distance_scale!r}"
            )

    @classmethod
    def from_yaml(cls, path: str | Path) -> SimConfig:
        return cls.from_dict(read_yaml(path), str(path))


def build_dataclass(cls: type, data: Any, where: str) -> Any:
    """Build dataclass ``cls`` from a dict, naming the offending field on error.

    Missing fields keep their defaults; nested dataclasses are built recursively.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(
            f"{where}: unknown field(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}"
        )
    defaults = cls()
    parsers = {f.name: f.metadata.get("parse") for f in fields(cls)}
    kwargs = {}
    for name, value in data.items():
        parse = parsers[name]  # a field with its own reader, e.g. a list of mixed entries
        if parse is not None:
            kwargs[name] = parse(value, f"{where}.{name}")
        else:
            kwargs[name] = _convert(getattr(defaults, name), value, f"{where}.{name}")
    return cls(**kwargs)


def _convert(default: Any, value: Any, where: str) -> Any:
    if is_dataclass(default):
        return build_dataclass(type(default), value, where)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ConfigError(f"{where}: expected a list of {len(default)}, got {value!r}")
        return tuple(
            _convert(d, v, f"{where}[{i}]") for i, (d, v) in enumerate(zip(default, value, strict=True))
        )
    if default is None or isinstance(default, str):
        if value is not None and not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    raise ConfigError(f"{where}: unsupported field type {type(default).__name__}")
