"""The physical world: a map's walls in a pymunk space, a disc robot's motion
and collisions, and the laser.

The world knows nothing about goals or rewards (that is ``task.py``), so it is
equally usable for a ROS simulator driven by arbitrary Twists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
from numba import njit

from curinav_ros.core.config import LaserConfig, RobotConfig
from curinav_ros.core.laser import cast_rays
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.walls import SegmentGrid, wall_segments

# Actions (SPEC: Actions). Left = counter-clockwise = positive yaw (REP 103).
FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2
NUM_ACTIONS = 3
ACTION_NAMES = ("forward", "left", "right")

# The laser's acceleration index: coarse cells of INDEX_CELL m, and cells
# crowded with short segments (angled walls drawn as pixel staircases) split
# INDEX_FINE x INDEX_FINE. Speed knobs, not method parameters: any values give
# bit-identical ranges.
INDEX_CELL = 0.3
INDEX_FINE = 6


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def wrap_scalar(a: float) -> float:  # pragma: no cover - compiled
    """``wrap_angle`` for one float inside compiled code (same formula, same result)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class MoveResult:
    x: np.ndarray  # new positions (B,)
    y: np.ndarray
    heading: np.ndarray
    collided: np.ndarray  # bool (B,)


class World:
    """Walls of one map plus the robot model; stateless w.r.t. robots."""

    def __init__(
        self,
        grid: OccupancyMap,
        robot: RobotConfig | None = None,
        laser: LaserConfig | None = None,
    ) -> None:
        self.map = grid
        self.robot = robot or RobotConfig()
        self.laser = laser or LaserConfig()
        self.segments = wall_segments(grid)
        self.index = SegmentGrid.build(self.segments, INDEX_CELL, fine=INDEX_FINE)
        self.beam_angles = np.asarray(self.laser.beam_angles(), dtype=np.float64)
        self._beam_trig = (np.cos(self.beam_angles), np.sin(self.beam_angles))
        self.space = pymunk.Space()
        shapes = [
            pymunk.Segment(self.space.static_body, (ax, ay), (bx, by), 0.0)
            for ax, ay, bx, by in self.segments.tolist()
        ]
        self.space.add(*shapes)
        self._filter = pymunk.ShapeFilter()
        # (forward m, turn rad) per discrete action, indexed by the action number
        self._forward_of = np.zeros(NUM_ACTIONS)
        self._forward_of[FORWARD] = self.robot.forward_step
        self._turn_of = np.zeros(NUM_ACTIONS)
        self._turn_of[TURN_LEFT] = self.robot.turn_step
        self._turn_of[TURN_RIGHT] = -self.robot.turn_step

    # -- sensing -------------------------------------------------------------
    def scan(self, x: np.ndarray, y: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """Laser ranges (B, num_beams) in metres, clipped to [0, max_range]."""
        return cast_rays(
            self.index, x, y, heading, self.beam_angles, self.laser.max_range, beam_trig=self._beam_trig
        )

    # -- collisions ----------------------------------------------------------
    def in_collision(self, x: float, y: float) -> bool:
        """True if the disc at (x, y) touches a wall."""
        hit = self.space.point_query_nearest((x, y), self.robot.radius, self._filter)
        return hit is not None

    def sweep(self, x0: float, y0: float, x1: float, y1: float, radius: float | None = None) -> float:
        """Fraction in [0, 1] of the move (x0,y0)->(x1,y1) the disc (of ``radius``, default
        the robot's) can make before touching a wall (1.0 = free). A swept-disc query, so
        a move can never tunnel through a thin wall."""
        r = self.robot.radius if radius is None else radius
        hit = self.space.segment_query_first((x0, y0), (x1, y1), r, self._filter)
        return 1.0 if hit is None else float(hit.alpha)

    # -- motion --------------------------------------------------------------
    def move(
        self,
        x: np.ndarray,
        y: np.ndarray,
        heading: np.ndarray,
        forward: np.ndarray,
        turn: np.ndarray,
        radius: np.ndarray | None = None,
    ) -> MoveResult:
        """Move B robots: first turn by ``turn`` rad, then drive ``forward`` m along
        the new heading. A robot whose drive touches a wall stops at the contact
        point and is reported as collided. ``radius``: each robot's disc (default:
        the robot config's, for all)."""
        heading = wrap_angle(heading + turn)
        nx = x + forward * np.cos(heading)
        ny = y + forward * np.sin(heading)
        collided = np.zeros(x.shape[0], dtype=bool)
        for i in np.flatnonzero(forward != 0.0).tolist():
            alpha = self.sweep(x[i], y[i], nx[i], ny[i], None if radius is None else float(radius[i]))
            if alpha < 1.0:
                collided[i] = True
                nx[i] = x[i] + alpha * (nx[i] - x[i])
                ny[i] = y[i] + alpha * (ny[i] - y[i])
        return MoveResult(nx, ny, heading, collided)

    def action_motion(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(forward m, turn rad) of each discrete action."""
        return self._forward_of[actions], self._turn_of[actions]
