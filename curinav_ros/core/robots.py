"""Robot profiles: the body, the laser's mount and the velocity limits of a real
base (config/robots/*.yaml), and the decision rate they allow the policy.

The policy was trained to move one step per decision: ``robot.forward_step``
(0.06 m) or ``robot.turn_step`` (8 degrees). On a real base a decision lasts
1 / rate_hz seconds, so the commanded speeds are step x rate_hz, and the
fastest rate a base allows is the one at which both stay within its limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from curinav_ros.core.config import ConfigError, RobotConfig, build_dataclass, read_yaml
from curinav_ros.resources import config_dir

PROFILE_DIR = "robots"  # under config/
MAX_MOUNT_OFFSET_M = 1.0  # a laser further than this from base_link is a typo, not a robot


@dataclass(frozen=True)
class Footprint:
    """The body in base_link (REP 103: x forward, y left; metres): a circle of
    ``radius`` around the origin, or a simple ``polygon`` (then radius is unused)."""

    radius: float = 0.0
    polygon: tuple[tuple[float, float], ...] = field(
        default=(), metadata={"parse": lambda value, where: _points(value, where)}
    )


@dataclass(frozen=True)
class LaserMount:
    """The scan frame's pose in base_link (metres, radians)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


@dataclass(frozen=True)
class Scanner:
    beams: int = 360
    fov_deg: float = 360.0
    range_min: float = 0.12
    range_max: float = 3.5
    rate_hz: float = 5.0
    # How its driver reports "no return": true, the REP 117 way (+inf), so a reading
    # below range_min is an obstacle at 0 m; false, as 0.0 (then such a reading is
    # unknown). policy_node's below_min_is_obstacle, unless given on its own.
    below_min_is_obstacle: bool = True


@dataclass(frozen=True)
class Limits:
    """Velocity (m/s, rad/s) and acceleration (m/s^2, rad/s^2) limits, all > 0."""

    max_linear_velocity: float = 0.22
    max_angular_velocity: float = 2.84
    max_linear_acceleration: float = 2.5
    max_linear_deceleration: float = 2.5
    max_angular_acceleration: float = 3.2
    max_angular_deceleration: float = 3.2


@dataclass(frozen=True)
class RobotProfile:
    name: str = "generic"
    footprint: Footprint = field(default_factory=Footprint)
    laser_mount: LaserMount = field(default_factory=LaserMount)
    scanner: Scanner = field(default_factory=Scanner)
    limits: Limits = field(default_factory=Limits)

    def max_decision_rate(self, robot: RobotConfig | None = None) -> float:
        """The highest decision rate (Hz) at which one trained step per decision
        stays within the velocity limits."""
        robot = robot or RobotConfig()
        lim = self.limits
        return min(lim.max_linear_velocity / robot.forward_step, lim.max_angular_velocity / robot.turn_step)

    def check_rate(self, rate_hz: float, robot: RobotConfig | None = None) -> None:
        """ConfigError when ``rate_hz`` would command more than the limits allow."""
        robot = robot or RobotConfig()
        lim = self.limits
        for what, speed, limit, unit in (
            ("linear", robot.forward_step * rate_hz, lim.max_linear_velocity, "m/s"),
            ("angular", robot.turn_step * rate_hz, lim.max_angular_velocity, "rad/s"),
        ):
            if speed > limit * (1 + 1e-9):
                raise ConfigError(
                    f"rate_hz {rate_hz:g} commands {speed:.3g} {unit}, above {self.name}'s "
                    f"limits.max_{what}_velocity {limit:g} {unit}; use rate_hz <= "
                    f"{self.max_decision_rate(robot):.3g} (or 0: derived from the profile)"
                )


def bundled_profile_names() -> list[str]:
    return sorted(p.stem for p in (config_dir() / PROFILE_DIR).glob("*.yaml"))


def load_profile(name_or_path: str) -> RobotProfile:
    """A bundled profile name (``turtlebot3_burger``) or a YAML file of the same shape."""
    path = Path(name_or_path)
    if not path.is_file():
        bundled = config_dir() / PROFILE_DIR / f"{name_or_path}.yaml"
        if not bundled.is_file():
            raise ConfigError(
                f"unknown robot profile '{name_or_path}': not a file, nor one of "
                f"{', '.join(bundled_profile_names())}"
            )
        path = bundled
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a robot profile is a mapping, got {type(data).__name__}")
    data = {"name": path.stem, **data}
    profile = build_dataclass(RobotProfile, data, str(path))
    validate_profile(profile, str(path))
    return profile


def validate_profile(profile: RobotProfile, where: str) -> None:
    """ConfigError naming ``where``, the field and the value of the first problem."""

    def bad(name: str, value: Any, why: str) -> ConfigError:
        return ConfigError(f"{where}: {name} has an invalid value {value!r} ({why})")

    for f in fields(Limits):
        value = getattr(profile.limits, f.name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise bad(f"limits.{f.name}", value, "must be a number > 0")
    sc = profile.scanner
    checks = [
        ("scanner.beams", sc.beams, sc.beams >= 2, "at least 2"),
        ("scanner.fov_deg", sc.fov_deg, 0 < sc.fov_deg <= 360, "in (0, 360]"),
        ("scanner.range_min", sc.range_min, 0 <= sc.range_min < sc.range_max, "in [0, range_max)"),
        ("scanner.range_max", sc.range_max, math.isfinite(sc.range_max), "finite"),
        ("scanner.rate_hz", sc.rate_hz, sc.rate_hz > 0, "> 0"),
    ]
    for name, value, ok, why in checks:
        if not ok:
            raise bad(name, value, why)
    fp = profile.footprint
    if fp.polygon:
        if len(fp.polygon) < 3:
            raise bad("footprint.polygon", fp.polygon, "at least 3 points")
        if not is_simple_polygon(fp.polygon):
            raise bad("footprint.polygon", fp.polygon, "not a simple polygon: its edges cross")
        if polygon_area(fp.polygon) == 0.0:
            raise bad("footprint.polygon", fp.polygon, "zero area")
        if not point_in_polygon(0.0, 0.0, fp.polygon):
            raise bad("footprint.polygon", fp.polygon, "base_link's origin must lie inside the body")
    elif not (math.isfinite(fp.radius) and fp.radius > 0):
        raise bad("footprint.radius", fp.radius, "> 0, or give footprint.polygon")
    check_laser_mount(profile.laser_mount, f"{where}: laser_mount")


def check_laser_mount(mount: LaserMount, name: str) -> None:
    """ConfigError naming ``name`` (where the mount came from) and the value when the mount
    cannot be a laser on this robot."""

    def bad(field_: str, value: Any, why: str) -> ConfigError:
        return ConfigError(f"{field_} has an invalid value {value!r} ({why})")

    if not all(math.isfinite(v) for v in (mount.x, mount.y, mount.yaw)):
        raise bad(name, (mount.x, mount.y, mount.yaw), "finite numbers")
    if math.hypot(mount.x, mount.y) > MAX_MOUNT_OFFSET_M:
        raise bad(name, (mount.x, mount.y), f"more than {MAX_MOUNT_OFFSET_M:g} m from base_link")
    if abs(mount.yaw) > math.pi:
        raise bad(f"{name}.yaw", mount.yaw, "in [-pi, pi] rad")


def parse_laser_mount(text: str, name: str) -> LaserMount:
    """``"x, y, yaw"`` (metres, radians; brackets and spaces allowed, as nav2 writes a
    footprint) as a checked LaserMount; ConfigError naming ``name`` and the text otherwise."""
    parts = text.strip().strip("[]").replace(",", " ").split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3:
        raise ConfigError(f"{name} has an invalid value {text!r} (three numbers: x, y, yaw)")
    mount = LaserMount(*values)
    check_laser_mount(mount, name)
    return mount


# -- polygon geometry ----------------------------------------------------------


def polygon_area(points: tuple[tuple[float, float], ...]) -> float:
    """Unsigned area (shoelace)."""
    n = len(points)
    twice = 0.0
    for i in range(n):
        (x1, y1), (x2, y2) = points[i], points[(i + 1) % n]
        twice += x1 * y2 - x2 * y1
    return abs(twice) / 2.0


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segments_cross(p1, p2, q1, q2) -> bool:  # noqa: ANN001 - points
    """Proper or touching intersection of two segments."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and 0 not in (d1, d2, d3, d4):
        return True

    def on(a, b, c) -> bool:  # noqa: ANN001 - c on segment ab (collinear)
        return _cross(a, b, c) == 0 and min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and (
            min(a[1], b[1]) <= c[1] <= max(a[1], b[1])
        )

    return on(q1, q2, p1) or on(q1, q2, p2) or on(p1, p2, q1) or on(p1, p2, q2)


def is_simple_polygon(points: tuple[tuple[float, float], ...]) -> bool:
    """No two non-adjacent edges meet, and no vertex repeats."""
    n = len(points)
    if len(set(points)) != n:
        return False
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # neighbours share a vertex
            if _segments_cross(*edges[i], *edges[j]):
                return False
    return True


def point_in_polygon(x: float, y: float, points: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd rule; a point on an edge counts as outside."""
    inside = False
    n = len(points)
    for i in range(n):
        (x1, y1), (x2, y2) = points[i], points[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            xs = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if xs > x:
                inside = not inside
    return inside


def points_in_polygon(x: np.ndarray, y: np.ndarray, points: tuple[tuple[float, float], ...]) -> np.ndarray:
    """``point_in_polygon`` of many points at once (the same rule, edge by edge over all points)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    inside = np.zeros(x.shape, dtype=bool)
    n = len(points)
    for i in range(n):
        (x1, y1), (x2, y2) = points[i], points[(i + 1) % n]
        if y1 == y2:
            continue  # a horizontal edge is never crossed ((y1 > y) != (y2 > y) is false)
        crosses = (y1 > y) != (y2 > y)
        xs = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (xs > x)
    return inside


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    ok = isinstance(value, (list, tuple)) and all(
        isinstance(p, (list, tuple)) and len(p) == 2 and all(isinstance(c, (int, float)) for c in p)
        for p in value
    )
    if not ok:
        raise ConfigError(f"{where} has an invalid value {value!r} (a list of [x, y] points in metres)")
    return tuple((float(p[0]), float(p[1])) for p in value)
