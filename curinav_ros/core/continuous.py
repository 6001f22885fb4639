"""Continuous time: B robots driven by velocity commands, integrated at a small
physics step, as a real base moves (the step mode, ``NavSim``, moves exactly one
trained step per action and stays the paper's protocol).

Per physics step (``DynamicsConfig.physics_dt``, at most 10 ms) and robot:

- the command in force is the one given ``latency_s`` earlier (held between
  commands, any rate);
- the base's velocity ramps toward it within the profile's velocity and
  acceleration limits (``motion.ramp_toward``, the smoother's own formula; no
  limits: the base follows its command at once);
- the true pose moves along the unicycle's arc; the body (the profile's
  footprint, else the simulator's disc) is checked against the walls along the
  swept path of every physics step: a disc by a swept-disc query (stops at the
  contact), a polygon by an overlap test at the end of the step (stays at the
  last free pose; a step moves millimetres, far less than a body);
- the odometry pose integrates the same motion with its own scale errors, a
  yaw drift rate and random-walk noise, apart from the ground truth.

The laser (the profile's scanner from its mount pose, else the model's laser at
the centre) scans at the scanner's rate: all beams at once, or with
``rotating_scan`` each beam at its own time over the scan period, as a rotating
scanner does. Episodes, rewards and the laser come from the step mode's own
world, sampler and ray caster.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pymunk

from curinav_ros.core.config import ConfigError, LaserConfig, SimConfig
from curinav_ros.core.laser import cast_rays
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.motion import ramp_toward
from curinav_ros.core.robots import Limits, RobotProfile, Scanner
from curinav_ros.core.scan_adapter import ScanGeometry
from curinav_ros.core.sim import PreparedMap, prepare_map
from curinav_ros.core.task import Episode
from curinav_ros.core.world import wrap_angle

MAX_PHYSICS_DT = 0.01  # s: the bound on the integration step


@dataclass(frozen=True)
class DynamicsConfig:
    physics_dt: float = 0.01  # s, integration step (<= MAX_PHYSICS_DT)
    latency_s: float = 0.0  # command to motion (rounded to whole physics steps)
    # Odometry against the ground truth: scale errors of the distance and of the angle turned
    # (0.01 = odometry reports 1 % more), a yaw drift rate (rad/s, a gyro's bias) and random-walk
    # noise (std per sqrt(m) driven and per sqrt(rad) turned).
    odom_scale_linear: float = 0.0
    odom_scale_angular: float = 0.0
    odom_yaw_drift: float = 0.0
    odom_noise_linear: float = 0.0
    odom_noise_angular: float = 0.0
    rotating_scan: bool = False  # each beam at its own time over the scan period
    scan_rate_hz: float = 0.0  # 0: the profile's scanner rate (or default_scan_rate_hz without one)
    default_scan_rate_hz: float = 10.0  # scan rate without a profile
    # Episode time cap (s) = max_steps_eval decisions at this rate unless ``max_time_s`` is given.
    decision_rate_hz: float = 10.0

    def validate(self) -> None:
        if not (0.0 < self.physics_dt <= MAX_PHYSICS_DT):
            raise ConfigError(f"dynamics.physics_dt {self.physics_dt!r} must be in (0, {MAX_PHYSICS_DT}] s")
        for name in ("latency_s", "odom_noise_linear", "odom_noise_angular", "scan_rate_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"dynamics.{name} {value!r} must be a number >= 0")
        for name in ("default_scan_rate_hz", "decision_rate_hz"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"dynamics.{name} {getattr(self, name)!r} must be > 0")


def scanner_geometry(scanner: Scanner) -> ScanGeometry:
    """The scanner's beams (sensor_msgs/LaserScan angle fields) centred on its heading: a
    full circle of n readings from -pi in steps of 2 pi / n, a smaller field from -fov / 2
    to +fov / 2."""
    n = scanner.beams
    if scanner.fov_deg >= 360.0:
        inc = 2.0 * math.pi / n
        return ScanGeometry(n, -math.pi, -math.pi + (n - 1) * inc, inc)
    half = math.radians(scanner.fov_deg) / 2.0
    return ScanGeometry(n, -half, half, 2.0 * half / (n - 1))


def laser_geometry(laser: LaserConfig) -> ScanGeometry:
    n = laser.num_beams
    return ScanGeometry(n, laser.angle_min, laser.angle_min + (n - 1) * laser.angle_increment,
                        laser.angle_increment)  # fmt: skip


def scanner_readings(ranges: np.ndarray, scanner: Scanner) -> np.ndarray:
    """Ranges (clipped at range_max by the ray caster) as the scanner's driver reports them:
    no return (at range_max) +inf and below range_min -inf (REP 117), or 0.0 for both when
    the driver reports "no return" as 0 (``below_min_is_obstacle`` false)."""
    out = np.asarray(ranges, dtype=np.float64).copy()
    far = out >= scanner.range_max
    near = out < scanner.range_min
    if scanner.below_min_is_obstacle:
        out[far], out[near] = np.inf, -np.inf
    else:
        out[far | near] = 0.0
    return out


class ContinuousSim:
    """B robots in continuous time on one map; a shared clock ``time`` (s)."""

    def __init__(
        self,
        map_: str | OccupancyMap | PreparedMap = "map1",
        num_robots: int = 1,
        config: SimConfig | None = None,
        dynamics: DynamicsConfig | None = None,
        profile: RobotProfile | None = None,
        limits: Limits | None = None,
        max_time_s: float | None = None,
    ) -> None:
        """``profile``: the body (footprint), laser (mount, scanner) and limits of a robot;
        None: the simulator's disc, the model's laser at the centre, no limits. ``limits``
        overrides the profile's (e.g. infinite accelerations)."""
        if isinstance(num_robots, bool) or not isinstance(num_robots, (int, np.integer)) or num_robots < 1:
            raise ValueError(f"num_robots must be an integer >= 1, got {num_robots!r}")
        self.config = config or SimConfig()
        self.dynamics = dynamics or DynamicsConfig()
        self.dynamics.validate()
        self.profile = profile
        self.limits = limits if limits is not None else (profile.limits if profile is not None else None)
        prepared = prepare_map(map_, self.config)
        self.world = prepared.world
        self.sampler = prepared.sampler
        b = self.num_robots = int(num_robots)
        d = self.dynamics
        self.dt = d.physics_dt
        if max_time_s is None:
            max_time_s = self.config.task.max_steps_eval / d.decision_rate_hz
        self.max_time_s = float(max_time_s)
        # the laser: the profile's scanner at its mount, else the model's at the centre
        if profile is not None:
            self.scanner: Scanner | None = profile.scanner
            self.geometry = scanner_geometry(profile.scanner)
            self.range_max = profile.scanner.range_max
            mount = profile.laser_mount
            self.mount = (mount.x, mount.y, mount.yaw)
            rate = d.scan_rate_hz or profile.scanner.rate_hz
        else:
            self.scanner = None
            self.geometry = laser_geometry(self.config.laser)
            self.range_max = self.config.laser.max_range
            self.mount = (0.0, 0.0, 0.0)
            rate = d.scan_rate_hz or d.default_scan_rate_hz
        self.scan_period = 1.0 / rate
        g = self.geometry
        self.beam_angles = g.angle_min + g.angle_increment * np.arange(g.num_readings)
        self._beam_trig = (np.cos(self.beam_angles), np.sin(self.beam_angles))
        # the body: a disc (swept query) or a polygon (overlap query)
        self._poly_body: pymunk.Body | None = None
        if profile is not None and profile.footprint.polygon:
            self._poly_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            self._poly = pymunk.Poly(self._poly_body, list(profile.footprint.polygon))
            self.body_radius = max(math.hypot(*p) for p in profile.footprint.polygon)
        elif profile is not None:
            self.body_radius = profile.footprint.radius
        else:
            self.body_radius = self.config.robot.radius
        # state
        self.time = 0.0
        self.pose = np.zeros((b, 3))  # ground truth x, y, heading
        self.odom = np.zeros((b, 3))  # what odometry reports
        self.velocity = np.zeros((b, 2))  # the base's actual (linear, angular)
        self.commanded = np.zeros((b, 2))  # the latest command given
        self._latency_steps = int(round(d.latency_s / self.dt))
        self._queue = np.zeros((self._latency_steps + 1, b, 2))  # commands on their way
        self._qpos = 0
        self.goal = np.zeros((b, 2))
        self.start_time = np.zeros(b)
        self.time_cap = np.full(b, self.max_time_s)  # each robot's episode time cap (s)
        self.done = np.ones(b, dtype=bool)
        self.reached = np.zeros(b, dtype=bool)
        self.collided = np.zeros(b, dtype=bool)
        self.start_in_wall = np.zeros(b, dtype=bool)  # collided at the start pose, before any motion
        self.timed_out = np.zeros(b, dtype=bool)
        self.driven = np.zeros(b)  # m of true path in the current episode
        self._rngs = [np.random.default_rng() for _ in range(b)]
        # scans: the latest complete one (clipped at range_max), its stamp (time of its first
        # beam) and a counter; the one being taken
        n = self.geometry.num_readings
        self.ranges = np.full((b, n), self.range_max)
        self.scan_stamp = -math.inf
        self.scan_count = 0
        self._partial = np.full((b, n), self.range_max)
        self._scan_start = 0.0
        self._next_beam = 0

    @property
    def map(self) -> OccupancyMap:
        return self.world.map

    # -- episodes ----------------------------------------------------------------
    def seed_robots(self, seeds: Sequence[int]) -> None:
        if len(seeds) != self.num_robots:
            raise ValueError(f"got {len(seeds)} seeds for {self.num_robots} robots")
        self._rngs = [np.random.default_rng(int(s)) for s in seeds]

    def reset(self, seed: int | None = None) -> None:
        """A new sampled episode for every robot."""
        if seed is not None:
            self.seed_robots([int(seed) + i for i in range(self.num_robots)])
        for i in range(self.num_robots):
            self.set_episode(i, self.sampler.sample(self._rngs[i]))

    def reset_done(self) -> list[int]:
        """New sampled episodes for the robots whose episode ended; returns their indices."""
        ended = np.flatnonzero(self.done).tolist()
        for i in ended:
            self.set_episode(i, self.sampler.sample(self._rngs[i]))
        return ended

    def set_episode(self, i: int, ep: Episode) -> None:
        """Robot ``i`` at rest at the episode's start; odometry starts at the true pose. A
        start where the body already touches a wall counts as a collision at once (and is
        marked in ``start_in_wall``: the episode does not fit this body). Its time
        cap is ``max_time_s`` (``time_cap[i]`` may then set one of the episode's own)."""
        self.time_cap[i] = self.max_time_s
        self.pose[i] = self.odom[i] = (ep.x, ep.y, ep.heading)
        self.goal[i] = (ep.goal_x, ep.goal_y)
        self.velocity[i] = self.commanded[i] = 0.0
        self._queue[:, i] = 0.0
        self.start_time[i] = self.time
        self.driven[i] = 0.0
        self.reached[i] = self.timed_out[i] = False
        self.collided[i] = self.start_in_wall[i] = self._touches(ep.x, ep.y, ep.heading)
        self.done[i] = bool(self.collided[i])

    def set_goal(self, i: int, goal_x: float, goal_y: float) -> None:
        """A new goal from where robot ``i`` stands (a new episode)."""
        x, y, h = self.pose[i]
        self.set_episode(i, Episode(float(x), float(y), float(h), goal_x, goal_y))

    def elapsed(self) -> np.ndarray:
        """Seconds since each robot's episode started."""
        return self.time - self.start_time

    # -- commands and time ---------------------------------------------------------
    def command(
        self, linear: np.ndarray | float, angular: np.ndarray | float, robots: np.ndarray | None = None
    ) -> None:
        """Set the velocity command of all robots (or of ``robots``); held until the next."""
        idx = slice(None) if robots is None else np.asarray(robots, dtype=np.int64)
        self.commanded[idx, 0] = linear
        self.commanded[idx, 1] = angular

    def advance(self, duration: float) -> int:
        """Run physics for ``duration`` s (whole physics steps, at least one); returns the
        number of scans completed meanwhile."""
        steps = max(1, int(round(duration / self.dt)))
        count = self.scan_count
        for _ in range(steps):
            self.physics_step()
        return self.scan_count - count

    def physics_step(self) -> None:
        dt = self.dt
        # the command in force: given latency_s ago
        self._queue[self._qpos] = self.commanded
        self._qpos = (self._qpos + 1) % self._queue.shape[0]
        target = self._queue[self._qpos] if self._latency_steps else self.commanded
        running = ~self.done
        v_old = self.velocity.copy()
        lim = self.limits
        if lim is None:
            self.velocity[:] = target
        else:
            self.velocity[:, 0] = ramp_toward(
                v_old[:, 0], target[:, 0], lim.max_linear_acceleration, lim.max_linear_deceleration,
                lim.max_linear_velocity, dt,
            )
            self.velocity[:, 1] = ramp_toward(
                v_old[:, 1], target[:, 1], lim.max_angular_acceleration, lim.max_angular_deceleration,
                lim.max_angular_velocity, dt,
            )
        self.velocity[~running] = 0.0
        # the step's motion: the velocity reached in the step, held over it (as the closed-form
        # ramp, motion.covered_per_decision, counts a control period)
        ds = self.velocity[:, 0] * dt
        dh = self.velocity[:, 1] * dt
        ds[~running] = 0.0
        dh[~running] = 0.0
        x, y, h = self.pose[:, 0].copy(), self.pose[:, 1].copy(), self.pose[:, 2].copy()
        chord = np.where(np.abs(dh) > 1e-12, 2.0 * ds / np.where(dh == 0.0, 1.0, dh) * np.sin(dh / 2.0), ds)
        nx = x + chord * np.cos(h + dh / 2.0)
        ny = y + chord * np.sin(h + dh / 2.0)
        nh = wrap_angle(h + dh)
        moved = running & ((ds != 0.0) | (dh != 0.0))
        for i in np.flatnonzero(moved).tolist():
            fraction = self._free_fraction(x[i], y[i], h[i], nx[i], ny[i], nh[i])
            if fraction < 1.0:
                self.collided[i] = True
                nx[i] = x[i] + fraction * (nx[i] - x[i])
                ny[i] = y[i] + fraction * (ny[i] - y[i])
                nh[i] = h[i] if fraction == 0.0 else nh[i]
                ds[i] *= fraction
                dh[i] *= fraction
                self.velocity[i] = 0.0
        self.driven += np.abs(ds)  # arc length
        self.pose[:, 0], self.pose[:, 1], self.pose[:, 2] = nx, ny, nh
        self._odometry(ds, dh, running)
        self.time += dt
        # episode ends: goal (true centre within the goal radius), collision, time cap
        reach = np.hypot(nx - self.goal[:, 0], ny - self.goal[:, 1]) <= self.config.task.goal_radius
        self.reached |= running & reach & ~self.collided
        late = self.elapsed() >= self.time_cap - 1e-9
        self.timed_out |= running & ~self.reached & ~self.collided & late
        self.done |= self.reached | self.collided | self.timed_out
        self._scan()

    # -- body --------------------------------------------------------------------
    def _touches(self, x: float, y: float, h: float) -> bool:
        if self._poly_body is None:
            hit = self.world.space.point_query_nearest((x, y), self.body_radius, self.world._filter)
            return hit is not None
        self._poly_body.position = (x, y)
        self._poly_body.angle = h
        self._poly.cache_bb()
        return bool(self.world.space.shape_query(self._poly))

    def _free_fraction(self, x: float, y: float, h: float, nx: float, ny: float, nh: float) -> float:
        """Fraction of the step the body makes before touching a wall (1.0: free)."""
        if self._poly_body is None:
            if nx == x and ny == y:
                return 1.0  # a disc turning in place sweeps nothing new
            return self.world.sweep(x, y, nx, ny, self.body_radius)
        return 0.0 if self._touches(nx, ny, nh) else 1.0

    # -- odometry ------------------------------------------------------------------
    def _odometry(self, ds: np.ndarray, dh: np.ndarray, running: np.ndarray) -> None:
        d = self.dynamics
        ods = ds * (1.0 + d.odom_scale_linear)
        odh = dh * (1.0 + d.odom_scale_angular) + np.where(running, d.odom_yaw_drift * self.dt, 0.0)
        if d.odom_noise_linear or d.odom_noise_angular:
            for i in np.flatnonzero(running).tolist():
                z = self._rngs[i].standard_normal(2)
                ods[i] += d.odom_noise_linear * math.sqrt(abs(ds[i])) * z[0]
                odh[i] += d.odom_noise_angular * math.sqrt(abs(dh[i])) * z[1]
        mid = self.odom[:, 2] + odh / 2.0
        self.odom[:, 0] += ods * np.cos(mid)
        self.odom[:, 1] += ods * np.sin(mid)
        self.odom[:, 2] = wrap_angle(self.odom[:, 2] + odh)

    # -- laser -----------------------------------------------------------------------
    def laser_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The laser's true pose (x, y, heading) of every robot."""
        mx, my, myaw = self.mount
        c, s = np.cos(self.pose[:, 2]), np.sin(self.pose[:, 2])
        return (self.pose[:, 0] + c * mx - s * my, self.pose[:, 1] + s * mx + c * my, self.pose[:, 2] + myaw)

    def scan_now(self) -> np.ndarray:
        """All beams from the current laser poses (B, beams), clipped at the laser's range."""
        lx, ly, lh = self.laser_pose()
        return cast_rays(self.world.index, lx, ly, lh, self.beam_angles, self.range_max,
                         beam_trig=self._beam_trig)  # fmt: skip

    def _scan(self) -> None:
        """Take the beams that fall due in this physics step; complete a scan when all are in."""
        n = self.geometry.num_readings
        if not self.dynamics.rotating_scan:
            first = self.scan_count == 0
            if first or self.time + 1e-9 >= self._scan_start + self.scan_period:
                self._scan_start = self.time if first else self._scan_start + self.scan_period
                self.ranges = self.scan_now()
                self.scan_stamp = self.time
                self.scan_count += 1
            return
        # beam k is measured at scan start + k x period / n (the stamp is the first beam's time)
        due = min(n, int(math.floor((self.time - self._scan_start) / self.scan_period * n + 1e-9)) + 1)
        if due > self._next_beam:
            k = np.arange(self._next_beam, due)
            lx, ly, lh = self.laser_pose()
            self._partial[:, k] = cast_rays(
                self.world.index, lx, ly, lh, self.beam_angles[k], self.range_max
            )
            self._next_beam = due
        if self._next_beam >= n:
            self.ranges = self._partial.copy()
            self.scan_stamp = self._scan_start
            self.scan_count += 1
            self._scan_start += self.scan_period
            self._next_beam = 0

    def readings(self, i: int) -> np.ndarray:
        """Robot ``i``'s latest scan as its driver reports it (``scanner_readings``); the
        model's own laser: clipped ranges, max range = no return (+inf)."""
        if self.scanner is None:
            out = self.ranges[i].copy()
            out[out >= self.range_max] = np.inf
            return out
        return scanner_readings(self.ranges[i], self.scanner)
