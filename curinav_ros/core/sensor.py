"""Sensor and body randomization per episode (SPEC_NOTES.md).

With ``sim.randomization.enabled`` a ``NavSim`` does not hand its ray casts to
the policy directly. Each robot's episode draws a scanner (maximum range, range
noise, drop rate, yaw offset) and a body (radius, noise of the executed step)
from ``RandomizationConfig``'s ranges; every step the scanner makes the
LaserScan a real driver would publish (float32 readings, +inf / NaN / 0 codes,
float32 angle and range fields) and ``ScanAdapter.adapt_batch`` converts it to
the model's beams: the code ``ScanAdapter.adapt`` runs in policy_node, with the
same resampling, REP 117 rules, held and filled beams. So a policy trained
under a 3.5 m scanner sees in training what policy_node makes of a real 3.5 m
scan (+inf becomes the model's maximum range).

Randomness: robot i draws from its own generator, seeded from the robot's
episode seed (``NavSim.reset(seed=s)`` gives robot i the seed s + i), in a fixed
order (the episode's draws when it starts, then per step the motion noise and
the scan's noise and drops), so a run is a function of its seeds and robot i
of a B-robot simulator matches a 1-robot simulator seeded with s + i.

Ramped motion (``linear_ramp`` / ``angular_ramp`` above 0) stands in for continuous
time: a step no longer executes the action's exact 0.06 m or 8 degrees but what a base
ramping toward it within its acceleration covers in one decision period, from the speed
the previous step left (``core/motion.ramp_toward``). Its two draws come after the
episode's others, and only when a ramp range is above 0, so the noise streams of a
config without it are unchanged.

Imports neither rclpy nor torch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from curinav_ros.core.config import RandomizationConfig, SimConfig
from curinav_ros.core.laser import cast_rays
from curinav_ros.core.motion import ramp_toward
from curinav_ros.core.scan_adapter import ScanAdapter, ScanAdapterConfig, ScanMemory
from curinav_ros.core.world import World

# Second word of a robot's noise seed: keeps its noise stream apart from its episode stream.
NOISE_STREAM = 0x6E6F697365
_CODES = {"inf": np.inf, "nan": np.nan, "zero": 0.0}
# Order of an episode's draws (one uniform per field, from the robot's noise generator).
DRAWN_FIELDS = (
    "laser_max_range",
    "range_noise",
    "range_noise_rel",
    "drop_rate",
    "angle_offset_deg",
    "robot_radius",
    "forward_noise",
    "turn_noise",
)


def noise_generator(seed: int) -> np.random.Generator:
    """The noise generator of a robot whose episode seed is ``seed``."""
    return np.random.default_rng([int(seed) & (2**64 - 1), NOISE_STREAM])


def scanner_geometry(config: SimConfig) -> tuple[int, float, float, float]:
    """(readings, angle_min, angle_max, angle_increment) of the randomized scanner, the angle
    fields rounded to float32 as a LaserScan carries them."""
    laser, sc = config.laser, config.randomization.scanner
    if sc.num_readings == 0:
        n, amin, inc = laser.num_beams, laser.angle_min, laser.angle_increment
    else:
        n = sc.num_readings
        fov = math.radians(sc.fov_deg)
        inc = fov / n if sc.fov_deg >= 360.0 else fov / (n - 1)  # a full circle does not repeat
        amin = -fov / 2.0
    amin32, inc32 = float(np.float32(amin)), float(np.float32(inc))
    return n, amin32, float(np.float32(amin + (n - 1) * inc)), inc32


class RandomizedRobots:
    """The drawn scanner and body of each of B robots, their generators and scan memory."""

    def __init__(self, config: SimConfig, num_robots: int) -> None:
        self.config = config
        self.rz: RandomizationConfig = config.randomization
        sc = self.rz.scanner
        b = int(num_robots)
        self.geometry = scanner_geometry(config)
        n, amin, _, inc = self.geometry
        # Where the adapter takes reading k to be, so the rays go exactly there.
        self.beam_angles = amin + inc * np.arange(n)
        self.range_min = float(np.float32(sc.range_min))
        self.adapter = ScanAdapter(
            config.laser,
            ScanAdapterConfig(
                max_hold_scans=sc.max_hold_scans, below_min_is_obstacle=sc.below_min_is_obstacle
            ),
        )
        self.memory = ScanMemory(b, config.laser.num_beams)
        self.rngs = [np.random.default_rng() for _ in range(b)]
        lo = np.array([self.rz.ranges()[f][0] for f in DRAWN_FIELDS])
        hi = np.array([self.rz.ranges()[f][1] for f in DRAWN_FIELDS])
        self._lo, self._hi = lo, hi
        self.draws = np.zeros((b, len(DRAWN_FIELDS)))  # this episode's values per robot
        # Ramped motion: this episode's (linear, angular) ramp per robot, and the speed the
        # last step left, in units of the action's step per decision period (1 = nominal).
        self.ramp = np.zeros((b, 2))
        self.speed = np.zeros((b, 2))
        self._ramp_lo = np.array([self.rz.linear_ramp[0], self.rz.angular_ramp[0]])
        self._ramp_hi = np.array([self.rz.linear_ramp[1], self.rz.angular_ramp[1]])
        self.range_max = np.full(b, np.float32(lo[0]))  # float32, the LaserScan's range_max
        self.raw = np.zeros((b, n), dtype=np.float32)  # the last LaserScan readings per robot

    def seed(self, seeds: Sequence[int]) -> None:
        self.rngs = [noise_generator(s) for s in seeds]

    def field(self, name: str) -> np.ndarray:
        """This episode's drawn value of ``name`` per robot (``DRAWN_FIELDS``)."""
        return self.draws[:, DRAWN_FIELDS.index(name)]

    @property
    def radius(self) -> np.ndarray:
        """Collision radius (m) per robot; a drawn 0 (the [0, 0] range) is the robot config's."""
        r = self.field("robot_radius")
        return np.where(r > 0.0, r, self.config.robot.radius)

    def start(self, i: int) -> None:
        """Robot i starts an episode: new draws, no held scan values."""
        self.draws[i] = self.rngs[i].uniform(self._lo, self._hi)
        self.range_max[i] = np.float32(self.draws[i, 0])
        self.memory.reset(np.array([i]))
        if self.rz.ramped:  # the robot starts at rest
            self.ramp[i] = self.rngs[i].uniform(self._ramp_lo, self._ramp_hi)
            self.speed[i] = 0.0

    def motion(
        self, forward: np.ndarray, turn: np.ndarray, robots: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The executed (forward m, turn rad) of the commanded ones, per listed robot."""
        if self.rz.ramped:
            forward, turn = self._ramped(forward, turn, robots)
        eps = np.array([self.rngs[i].standard_normal(2) for i in robots.tolist()]).reshape(-1, 2)
        f_std = self.field("forward_noise")[robots]
        t_std = self.field("turn_noise")[robots]
        return forward * (1.0 + f_std * eps[:, 0]), turn * (1.0 + t_std * eps[:, 1])

    def _ramped(
        self, forward: np.ndarray, turn: np.ndarray, robots: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """What one decision period covers when each robot's speed ramps toward the command:
        ``ramp_ticks`` control ticks, each moving the speed by at most 1 / (ramp x ticks) of
        the nominal speed (a ramp of 0 reaches it at once), the speed of a tick held until
        the next; the speed at the end is the next step's start."""
        robot = self.config.robot
        unit = np.array([robot.forward_step, robot.turn_step])
        target = np.stack([forward, turn], axis=1) / unit
        ticks = int(self.rz.ramp_ticks)
        ramp = self.ramp[robots]
        accel = np.divide(1.0, ramp, out=np.full_like(ramp, np.inf), where=ramp > 0.0)
        speed = self.speed[robots]
        covered = np.zeros_like(speed)
        for _ in range(ticks):
            speed = ramp_toward(speed, target, accel, accel, np.inf, 1.0 / ticks)
            covered += speed / ticks
        self.speed[robots] = speed
        return covered[:, 0] * unit[0], covered[:, 1] * unit[1]

    def scan(self, world: World, pose: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """The model's ranges (k, num_beams) of the listed robots at ``pose`` (k, 3): each
        robot's LaserScan (kept in ``raw``) through ``adapter.adapt_batch``."""
        n = self.beam_angles.shape[0]
        rmax = self.range_max[robots].astype(np.float64)
        offset = np.radians(self.field("angle_offset_deg")[robots])
        cap = float(rmax.max()) if rmax.size else 0.0
        dist = cast_rays(world.index, pose[:, 0], pose[:, 1], pose[:, 2] + offset, self.beam_angles, cap)
        sc = self.rz.scanner
        no_return, dropout = _CODES[sc.no_return], _CODES[sc.dropout]
        noise_abs = self.field("range_noise")[robots]
        noise_rel = self.field("range_noise_rel")[robots]
        drop = self.field("drop_rate")[robots]
        # Per robot from its own generator (so robot i does not depend on the others), in a
        # fixed order: the noise of every reading, then which readings are lost.
        eps = np.empty(dist.shape)
        lost_u = np.empty(dist.shape)
        for row, i in enumerate(robots.tolist()):
            eps[row] = self.rngs[i].standard_normal(n)
            lost_u[row] = self.rngs[i].random(n)
        std = np.maximum(noise_abs[:, None], noise_rel[:, None] * dist)
        out = np.where(dist < rmax[:, None], np.maximum(dist + std * eps, 0.0), no_return)
        out[lost_u < drop[:, None]] = dropout
        raw = out.astype(np.float32)  # a LaserScan's ranges are float32
        self.raw[robots] = raw
        sub = ScanMemory(0, 0)
        sub.last, sub.age = self.memory.last[robots], self.memory.age[robots]
        _, amin, amax, inc = self.geometry
        adapted = self.adapter.adapt_batch(
            raw, amin, amax, inc, self.range_min, self.range_max[robots].astype(np.float64), sub
        )
        self.memory.last[robots], self.memory.age[robots] = sub.last, sub.age
        return adapted.ranges
