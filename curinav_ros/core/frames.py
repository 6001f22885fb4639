"""Planar frame arithmetic for goals given in another frame (no ROS, no TF).

policy_node drives in the odometry frame. A goal stamped in another frame
(``map`` from RViz or a localizer) is moved into it with the transform TF
reports for ``goal frame -> odom_frame``: p_odom = T(odom <- goal frame) p_goal.
The robot and both frames are planar, so a transform is a 2-D pose
(x, y, yaw); one whose rotation tilts the plane is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MAX_TILT = math.radians(1.0)  # roll or pitch beyond this: the frames are not coplanar


class FrameError(ValueError):
    """A transform or stamp that cannot be used for a planar goal (the message says why)."""


@dataclass(frozen=True)
class Pose2D:
    """A planar pose, or the transform taking coordinates in a child frame to its parent."""

    x: float
    y: float
    yaw: float

    def compose(self, other: Pose2D) -> Pose2D:
        """``self`` ∘ ``other``: ``other`` given in the frame ``self`` places in its parent."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap(self.yaw + other.yaw),
        )

    def apply(self, x: float, y: float) -> tuple[float, float]:
        """The point (x, y) of the child frame in the parent frame."""
        p = self.compose(Pose2D(x, y, 0.0))
        return p.x, p.y

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap(-self.yaw))


def wrap(angle: float) -> float:
    """Angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad) of a quaternion, REP 103 (counter-clockwise about z); any norm > 0."""
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def tilt_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Angle (rad) between the rotated z axis and z: 0 for a rotation about z only."""
    n = x * x + y * y + z * z + w * w
    if not n > 0.0 or not math.isfinite(n):
        raise FrameError(f"rotation ({x}, {y}, {z}, {w}) is not a quaternion")
    zz = 1.0 - 2.0 * (x * x + y * y) / n  # z component of the rotated unit z axis
    return math.acos(max(-1.0, min(1.0, zz)))


def planar_transform(
    translation: tuple[float, float, float], rotation: tuple[float, float, float, float]
) -> Pose2D:
    """The 2-D pose of a 3-D transform (translation x, y, z; quaternion x, y, z, w).

    The z offset is dropped (frames at different heights are still coplanar); a
    rotation tilted by more than ``MAX_TILT`` raises FrameError."""
    values = (*translation, *rotation)
    if not all(math.isfinite(v) for v in values):
        raise FrameError(f"transform has non-finite values {values}")
    tilt = tilt_of_quaternion(*rotation)
    if tilt > MAX_TILT:
        raise FrameError(
            f"transform is tilted by {math.degrees(tilt):.1f} deg (roll/pitch): the frames are not coplanar"
        )
    return Pose2D(float(translation[0]), float(translation[1]), yaw_from_quaternion(*rotation))


def lookup_stamp(sec: int, nanosec: int) -> tuple[int, int] | None:
    """The time to look a goal's transform up at: its own stamp, or ``None`` (the latest
    transform) for a zero stamp, REP 105 / tf2's convention for "no particular time"."""
    if sec < 0 or not 0 <= nanosec < 1_000_000_000:
        raise FrameError(f"goal stamp {sec} s {nanosec} ns is not a valid time")
    if sec == 0 and nanosec == 0:
        return None
    return int(sec), int(nanosec)


def goal_in_frame(
    goal: tuple[float, float], goal_frame: str, target_frame: str, transform: Pose2D | None
) -> tuple[float, float]:
    """A goal point of ``goal_frame`` in ``target_frame``; ``transform`` is T(target <- goal
    frame), unused (may be None) when the frames are the same."""
    if goal_frame == target_frame:
        return float(goal[0]), float(goal[1])
    if transform is None:
        raise FrameError(f"no transform {goal_frame} -> {target_frame}")
    return transform.apply(float(goal[0]), float(goal[1]))
