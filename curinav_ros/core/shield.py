"""A safety shield between the policy and the base: from the latest scan, in
base_link, it slows a forward command down near an obstacle ahead and cuts it
where the robot could not stop before touching it, and it cuts a turn in place
that would sweep the body into a reading.

The policy knows nothing of the robot's real body or of how long the base
takes to stop; the shield does, from the robot profile:

- forward: the free distance is how far the footprint's bounding box, widened
  on each side by the beams' spacing where the slow-down zone ends (and
  ``side_margin_m``), can move straight ahead before a reading is in it, less
  the distance driven since the scan (``travelled_m``: the scan is up to one
  scanner period old). The slow-down zone below uses the body's own width. The stopping distance is the
  distance covered during the control ``latency_s`` plus the braking distance
  v^2 / (2 x max deceleration), plus ``margin_m``. Free distance within it:
  the forward command is cut ("stop"). Within ``slowdown_m`` beyond it: the
  speed is scaled down linearly toward zero ("slow").
- turning in place: a polygon body sweeps the disc of its farthest vertex. A
  reading in that disc and outside the body cuts the turn ("stop"); a circular
  body sweeps nothing new and may always turn. When every such reading is
  behind the centre and the way ahead is free, the turn becomes a forward
  creep at ``escape_speed`` instead ("escape"): driving forward moves the body
  away from them, and the turn is allowed again once they are out of the
  sweep (a robot that starts with its back to a wall can still get away).
- the laser's blind zone: a laser sees nothing within range_min of itself.
  The TurtleBot3 Burger's LDS-01 (range_min 0.12 m, 3.2 cm behind the centre)
  has all four corners of the body inside that disc, so a wall a corner
  touches is never measured: the LDS-01 driver reports it as 0.0, the same as
  "no return". A run of beams below range_min (or -inf) next to a measured
  reading within ``blind_neighbour_m`` beyond range_min is taken for an
  obstacle closer than range_min (a wall that runs on into the blind zone;
  "no return" lies beside far readings): points along those beams, from the
  laser to range_min every ``blind_step_m``, count as readings
  (``blind_points``), those inside the body dropped as any other.

Readings inside the footprint itself (the robot's own mast, a cable) are
ignored; so are readings that are not measurements (NaN, +inf, below
range_min, apart from the blind zone's): the shield acts only on points it has
seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from curinav_ros.core.robots import Footprint, LaserMount, Limits, points_in_polygon
from curinav_ros.core.scan_mount import measured_below_max, reading_points


@dataclass(frozen=True)
class ShieldConfig:
    latency_s: float = 0.1  # command to motion: the base keeps its speed this long
    margin_m: float = 0.03  # clearance kept beyond the stopping distance
    # the corridor ahead is this much wider than the body on each side, beyond the beam spacing
    # that scan_obstacles adds (see SafetyShield.side_margin)
    side_margin_m: float = 0.0
    slowdown_m: float = 0.3  # beyond the stop zone, forward speed falls linearly over this distance
    escape_speed: float = 0.05  # m/s forward instead of a turn in place cut only by readings behind
    # readings below range_min next to one within this beyond it: blind. A wall that runs into the blind
    # zone reads within 0.5 cm of range_min at the run's ends (1-degree beams); a wall's end beside
    # "no return" can be a few centimetres beyond it (0.155-0.166 m at map2's episode 166)
    blind_neighbour_m: float = 0.02
    blind_step_m: float = 0.01  # spacing of the points assumed along a blind beam


@dataclass(frozen=True)
class ShieldResult:
    linear: float
    angular: float
    intervention: str  # "", "slow", "stop" or "escape"
    clearance: float  # free distance ahead of the body (m), inf when nothing is ahead


class SafetyShield:
    def __init__(self, footprint: Footprint, limits: Limits, config: ShieldConfig | None = None) -> None:
        self.footprint = footprint
        self.limits = limits
        self.config = config or ShieldConfig()
        # How much wider than the body the corridor ahead is on each side: the config's margin,
        # and from each scan the gap between two beams' hit points where the slow-down zone ends
        # (1-degree beams: about 0.8 cm on a TurtleBot3): a wall's corner the beams see just
        # beside the corridor can reach into it by that much, and drop out of the next scan.
        self.side_margin = self.config.side_margin_m
        if footprint.polygon:
            xs = [p[0] for p in footprint.polygon]
            ys = [abs(p[1]) for p in footprint.polygon]
            self.front, self.back, self.half_width = max(xs), min(xs), max(ys)
            self.sweep_radius = max(math.hypot(*p) for p in footprint.polygon)
        else:
            r = footprint.radius
            self.front, self.back, self.half_width, self.sweep_radius = r, -r, r, r

    def stopping_distance(self, speed: float) -> float:
        """Distance (m) from a command to standing still, at ``speed`` m/s, with the margin."""
        v = max(speed, 0.0)
        braking = v * v / (2.0 * self.limits.max_linear_deceleration)
        return v * self.config.latency_s + braking + self.config.margin_m

    def inside_body(self, points: np.ndarray) -> np.ndarray:
        if self.footprint.polygon:
            return points_in_polygon(points[:, 0], points[:, 1], self.footprint.polygon)
        return np.hypot(points[:, 0], points[:, 1]) < self.footprint.radius

    def clearance_ahead(self, points: np.ndarray, side: float | None = None) -> float:
        """How far the body's bounding box, ``side`` wider on each side (default: the
        ``side_margin``), can move straight ahead before a point is in it."""
        if points.size == 0:
            return math.inf
        side = self.side_margin if side is None else side
        x, y = points[:, 0], points[:, 1]
        in_corridor = (np.abs(y) <= self.half_width + side) & (x >= self.back)
        if not in_corridor.any():
            return math.inf
        return float(max(np.min(x[in_corridor]) - self.front, 0.0))

    def outside_body(self, points: np.ndarray) -> np.ndarray:
        """The readings ``points`` (N x 2, base_link) that are not inside the footprint."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return points[~self.inside_body(points)] if points.size else points

    def filter(
        self,
        points: np.ndarray,
        linear: float,
        angular: float,
        current_linear: float = 0.0,
        outside_body: bool = False,
        travelled_m: float = 0.0,
    ) -> ShieldResult:
        """The command made safe for the readings ``points`` (N x 2, base_link, metres);
        ``current_linear`` is the speed the base is commanded now (the ramp's).
        ``outside_body``: the points are already ``outside_body``'s (once per scan).
        ``travelled_m``: how far the robot has driven forward since the scan the points
        come from; it comes off the clearance ahead."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if points.size and not outside_body:
            points = points[~self.inside_body(points)]
        # the stop looks at the corridor with its side margin, the slow-down at the body's own
        # width: a corner just beside the body is not driven into, and does not brake every door
        clearance = max(self.clearance_ahead(points) - travelled_m, 0.0)
        intervention = ""
        if linear > 0.0:
            stop = self.stopping_distance(max(linear, current_linear))
            body_clearance = max(self.clearance_ahead(points, 0.0) - travelled_m, 0.0)
            if clearance <= stop:
                linear, intervention = 0.0, "stop"
            elif body_clearance < stop + self.config.slowdown_m:
                linear *= (body_clearance - stop) / self.config.slowdown_m
                intervention = "slow"
        if angular != 0.0 and linear == 0.0 and self.footprint.polygon and points.size:
            swept = np.hypot(points[:, 0], points[:, 1]) < self.sweep_radius
            if swept.any():
                escape = self.config.escape_speed
                if (escape > 0.0 and bool(np.all(points[swept, 0] < 0.0))
                        and clearance > self.stopping_distance(max(escape, current_linear))):  # fmt: skip
                    linear, angular, intervention = escape, 0.0, "escape"
                else:
                    angular, intervention = 0.0, "stop"
        return ShieldResult(linear, angular, intervention, clearance)

    def scan_obstacles(
        self,
        ranges: np.ndarray,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        mount: LaserMount | None = None,
        range_max_is_no_return: bool = True,
    ) -> np.ndarray:
        """What the shield judges commands by from one scan (once per scan): its measured
        readings (``scan_points``) and the blind zone's assumed points (``blind_points``), in
        base_link, outside the body."""
        c = self.config
        mx, my = (mount.x, mount.y) if mount is not None else (0.0, 0.0)
        far = self.front + self.stopping_distance(self.limits.max_linear_velocity) + c.slowdown_m
        reach = math.hypot(far - mx, self.half_width + abs(my))  # laser to the slow-down zone's far corner
        self.side_margin = c.side_margin_m + reach * abs(angle_increment)
        measured = scan_points(ranges, angle_min, angle_increment, range_min, range_max, mount,
                               range_max_is_no_return)  # fmt: skip
        blind = blind_points(ranges, angle_min, angle_increment, range_min, mount, c.blind_neighbour_m,
                             c.blind_step_m)  # fmt: skip
        return self.outside_body(np.concatenate([measured, blind]) if blind.size else measured)


def scan_points(
    ranges: np.ndarray,
    angle_min: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    mount: LaserMount | None = None,
    range_max_is_no_return: bool = True,
) -> np.ndarray:
    """The measured readings of a scan as points (N x 2) in base_link (a reading at
    range_max is no return, unless ``range_max_is_no_return`` is false: the scan adapter's rule)."""
    r = np.asarray(ranges, dtype=np.float64)
    px, py = reading_points(r, angle_min, angle_increment, mount or LaserMount())
    measured = np.isfinite(r) & (r >= range_min) & measured_below_max(r, range_max, range_max_is_no_return)
    return np.column_stack([px[measured], py[measured]])


def blind_beams(ranges: np.ndarray, range_min: float, neighbour_m: float, circular: bool) -> np.ndarray:
    """Which beams read an obstacle in the laser's blind zone: a run of readings below
    ``range_min`` (0.0, -inf, any finite value below it; not NaN) with a measured reading
    below range_min + ``neighbour_m`` at one of its ends (at both ends of the array too when
    the scan is a full circle, ``circular``)."""
    r = np.asarray(ranges, dtype=np.float64)
    low = r < range_min  # NaN: False
    out = np.zeros(r.shape[0], dtype=bool)
    if not low.any():
        return out
    near = np.isfinite(r) & (r >= range_min) & (r < range_min + neighbour_m)
    if low.all() or not near.any():
        return out
    n = r.shape[0]
    shift = int(np.flatnonzero(~low)[0]) if circular else 0  # start the walk outside a run
    order = (np.arange(n) + shift) % n
    run: list[int] = []
    before = near[order[0]] if not low[order[0]] else False
    for k in order.tolist() + [-1]:
        if k >= 0 and low[k]:
            run.append(k)
            continue
        if run:
            after = bool(near[k]) if k >= 0 else (bool(near[order[0]]) if circular else False)
            if before or after:
                out[run] = True
            run = []
        if k >= 0:
            before = bool(near[k])
    return out


def blind_points(
    ranges: np.ndarray,
    angle_min: float,
    angle_increment: float,
    range_min: float,
    mount: LaserMount | None = None,
    neighbour_m: float = ShieldConfig.blind_neighbour_m,
    step_m: float = ShieldConfig.blind_step_m,
) -> np.ndarray:
    """Points (N x 2, base_link) along each ``blind_beams`` beam from the laser to range_min, every
    ``step_m``: where the obstacle it did not measure may be."""
    r = np.asarray(ranges, dtype=np.float64)
    circular = abs(angle_increment) * r.shape[0] >= 2.0 * math.pi - 1e-6
    beams = np.flatnonzero(blind_beams(r, range_min, neighbour_m, circular))
    if beams.size == 0:
        return np.zeros((0, 2))
    m = mount or LaserMount()
    theta = angle_min + angle_increment * beams + m.yaw
    d = np.arange(step_m, range_min + 1e-9, step_m)
    px = m.x + np.outer(np.cos(theta), d)
    py = m.y + np.outer(np.sin(theta), d)
    return np.column_stack([px.ravel(), py.ravel()])
