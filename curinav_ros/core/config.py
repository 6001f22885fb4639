"""The simulator's numbers, with the paper's values as defaults (SPEC.md).

Every number of the method lives here or in ``config/sim.yaml``; code reads
it from these dataclasses and never repeats it as a literal.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message names which."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """safe_load that refuses a key given twice in one mapping: plain YAML keeps the
    last one silently, so a stray line would override a setting unseen."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # `<<: *anchor` may be overridden by the mapping's own keys, as YAML intends
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):
                continue  # the SafeLoader refuses it below, with its own message
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice in one mapping", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path, error: type[ValueError] = ConfigError) -> Any:
    """The parsed YAML file, or ``error`` naming the file and what is wrong."""
    try:
        return yaml.load(Path(path).read_text(), Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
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
    # The visit memory (visits.py): where the robot has been in this episode, from its own
    # odometry, as visit_sectors egocentric values between the laser and the goal in the
    # observation. 0 = off, the paper's observation (not in the paper: ours).
    visit_sectors: int = 0
    visit_radius_m: float = 2.0  # m: the trail within this distance of the robot counts
    visit_spacing_m: float = 0.25  # m driven between two crumbs of the trail
    visit_saturation: float = 4.0  # crumbs in one sector for the value 1.0
    visit_capacity: int = 512  # crumbs kept per episode (128 m of trail); the oldest go first


# How a simulated scanner reports a reading (scan_adapter.py reads them back):
# "inf" (REP 117: nothing within range_max), "nan" (invalid) or "zero" (what some
# drivers, e.g. the LDS-01's, publish for "no return").
READING_CODES = ("inf", "nan", "zero")


@dataclass(frozen=True)
class ScannerConfig:
    """The scanner whose LaserScan a randomized simulator makes (``core/sensor.py``); the
    scan then goes through ``ScanAdapter`` to the model's beams, as in policy_node."""

    # Readings per scan and the field they cover, centred on the heading; 0 = the
    # model's own beams (laser.num_beams over laser.fov_deg). 360 deg = a full circle
    # (num_readings beams at 360 / num_readings deg, the last one short of the first).
    num_readings: int = 0
    fov_deg: float = 0.0
    range_min: float = 0.0  # m, the LaserScan's range_min
    no_return: str = "inf"  # how a beam that hits nothing within the range is reported
    dropout: str = "nan"  # how a dropped reading is reported
    # The ScanAdapter settings policy_node is run with for this scanner.
    below_min_is_obstacle: bool = True
    max_hold_scans: int = 5


@dataclass(frozen=True)
class RandomizationConfig:
    """Sensor and body randomization per episode (SPEC_NOTES.md). Off by
    default and for the paper's variants. Each (lo, hi) pair is drawn uniformly per
    robot and episode from the robot's own noise generator (seeded with the robot's
    episode seed, so a worker's runs are a function of its seed)."""

    enabled: bool = False
    scanner: ScannerConfig = field(default_factory=ScannerConfig)
    laser_max_range: tuple[float, float] = (3.5, 12.0)  # m, the scanner's range_max
    # Range noise of a hit at r m: Gaussian, std max(range_noise, range_noise_rel x r).
    range_noise: tuple[float, float] = (0.0, 0.015)  # m
    range_noise_rel: tuple[float, float] = (0.0, 0.02)
    drop_rate: tuple[float, float] = (0.0, 0.05)  # fraction of readings dropped
    angle_offset_deg: tuple[float, float] = (-2.0, 2.0)  # scanner yaw against the heading
    robot_radius: tuple[float, float] = (0.09, 0.12)  # m, the disc that collides
    # Executed step of a discrete action: nominal x (1 + std x N(0, 1)) per step,
    # the std drawn per episode in these ranges.
    forward_noise: tuple[float, float] = (0.0, 0.1)
    turn_noise: tuple[float, float] = (0.0, 0.1)
    # Ramped motion, the step mode's stand-in for continuous time: the time a base takes
    # to reach a decision's speed from rest, as a fraction of the decision period, linear
    # and angular, drawn per episode; a step then covers what such a base covers in one
    # period (core/motion.py's ramp, ramp_ticks control ticks per decision), the speed
    # carried from step to step. (0, 0): the exact steps (the paper's, and the default).
    # The TurtleBot3 Burger at policy_node's derived 3.67 Hz: 0.32 and 0.59 (0.22 m/s at
    # 2.5 m/s^2, 0.51 rad/s at 3.2 rad/s^2; config/robots/turtlebot3_burger.yaml).
    linear_ramp: tuple[float, float] = (0.0, 0.0)
    angular_ramp: tuple[float, float] = (0.0, 0.0)
    ramp_ticks: int = 5

    @property
    def ramped(self) -> bool:
        """Whether a step is ramped (either ramp range above 0)."""
        return self.linear_ramp[1] > 0.0 or self.angular_ramp[1] > 0.0

    def ranges(self) -> dict[str, tuple[float, float]]:
        """The drawn (lo, hi) pairs by field name."""
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if isinstance(getattr(self, f.name), tuple)
        }


# Named sensors of `curinav evaluate --sensor` (SPEC_NOTES.md "Sensor presets").
# lds01: the TurtleBot3's ROBOTIS LDS-01 (datasheet: 0.12-3.5 m, 1 deg over 360 deg,
# precision +-10 mm below 0.5 m and +-3.5 % above, taken as one standard deviation),
# published the REP 117 way (+inf beyond range, NaN for a lost reading); 1 % of the
# readings lost. The body stays nominal: the preset changes only the sensor.
# lds01_zero: the same scanner as its stock driver publishes it (0.0 for "no return"
# and for a lost reading), adapted with below_min_is_obstacle false (0.0 = unknown).
_LDS01 = RandomizationConfig(
    enabled=True,
    scanner=ScannerConfig(num_readings=360, fov_deg=360.0, range_min=0.12),
    laser_max_range=(3.5, 3.5),
    range_noise=(0.01, 0.01),
    range_noise_rel=(0.035, 0.035),
    drop_rate=(0.01, 0.01),
    angle_offset_deg=(0.0, 0.0),
    robot_radius=(0.0, 0.0),  # 0: the robot config's radius
    forward_noise=(0.0, 0.0),
    turn_noise=(0.0, 0.0),
)
SENSOR_PRESETS: dict[str, RandomizationConfig] = {
    "lds01": _LDS01,
    "lds01_zero": replace(
        _LDS01,
        scanner=replace(_LDS01.scanner, no_return="zero", dropout="zero", below_min_is_obstacle=False),
    ),
}


@dataclass(frozen=True)
class SimConfig:
    robot: RobotConfig = field(default_factory=RobotConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)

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
        visit_checks = (
            ("visit_sectors", o.visit_sectors >= 0, ">= 0 (0: off)"),
            ("visit_radius_m", o.visit_radius_m > 0.0, "> 0 m"),
            ("visit_spacing_m", 0.0 < o.visit_spacing_m < o.visit_radius_m, "> 0 m and below visit_radius_m"),
            ("visit_saturation", o.visit_saturation > 0.0, "> 0"),
            ("visit_capacity", o.visit_capacity >= 1, ">= 1"),
        )
        for name, ok, need in visit_checks:
            if not ok:
                raise ConfigError(f"{where}: observation.{name} must be {need}, got {getattr(o, name)!r}")

        self._validate_randomization(where)

    def _validate_randomization(self, where: str) -> None:
        rz, sc = self.randomization, self.randomization.scanner
        name = f"{where}: randomization"
        for field_name, (lo, hi) in rz.ranges().items():
            if field_name != "angle_offset_deg" and not 0.0 <= lo <= hi:
                raise ConfigError(f"{name}.{field_name}: need 0 <= lo <= hi, got [{lo!r}, {hi!r}]")
        lo, hi = rz.angle_offset_deg
        if not lo <= hi:
            raise ConfigError(f"{name}.angle_offset_deg: need lo <= hi, got [{lo!r}, {hi!r}]")
        if rz.laser_max_range[0] <= 0.0:
            raise ConfigError(f"{name}.laser_max_range: must be > 0 m, got {list(rz.laser_max_range)}")
        if rz.robot_radius[0] == 0.0 and rz.robot_radius[1] != 0.0:
            raise ConfigError(
                f"{name}.robot_radius: [0, 0] keeps the robot's radius; a range needs lo > 0, "
                f"got {list(rz.robot_radius)}"
            )
        if rz.drop_rate[1] >= 1.0:
            raise ConfigError(f"{name}.drop_rate: must stay below 1, got {list(rz.drop_rate)}")
        if sc.num_readings < 0 or (sc.num_readings > 0) != (sc.fov_deg > 0.0) or sc.fov_deg > 360.0:
            raise ConfigError(
                f"{name}.scanner: num_readings {sc.num_readings!r} and fov_deg {sc.fov_deg!r} must both "
                "be 0 (the model's beams) or both positive, fov_deg at most 360"
            )
        if sc.num_readings == 1:
            raise ConfigError(f"{name}.scanner.num_readings: need at least 2 readings, got 1")
        if not 0.0 <= sc.range_min < rz.laser_max_range[0]:
            raise ConfigError(
                f"{name}.scanner.range_min {sc.range_min!r} must be in [0, laser_max_range lo "
                f"{rz.laser_max_range[0]!r})"
            )
        for field_name in ("no_return", "dropout"):
            if getattr(sc, field_name) not in READING_CODES:
                raise ConfigError(
                    f"{name}.scanner.{field_name}: {getattr(sc, field_name)!r} is not one of "
                    f"{', '.join(READING_CODES)}"
                )
        if sc.max_hold_scans < 0:
            raise ConfigError(f"{name}.scanner.max_hold_scans: must be >= 0, got {sc.max_hold_scans!r}")
        if rz.ramp_ticks < 1:
            raise ConfigError(f"{name}.ramp_ticks: must be >= 1, got {rz.ramp_ticks!r}")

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
