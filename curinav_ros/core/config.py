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


@dataclass(frozen=True)
class SimConfig:
    robot: RobotConfig = field(default_factory=RobotConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    task: TaskConfig = field(default_factory=TaskConfig)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None, source: str = "config") -> SimConfig:
        return build_dataclass(cls, data or {}, source)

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
    kwargs = {}
    for name, value in data.items():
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
