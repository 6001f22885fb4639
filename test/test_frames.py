"""Planar frame arithmetic of goals in another frame (core.frames): pose composition, yaw from
quaternions, tilt refusal, lookup stamps; hand-computed cases."""

from __future__ import annotations

import math

import pytest

from curinav_ros.core.frames import (
    FrameError,
    Pose2D,
    goal_in_frame,
    lookup_stamp,
    planar_transform,
    tilt_of_quaternion,
    wrap,
    yaw_from_quaternion,
)


def q_yaw(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def q_roll(roll: float) -> tuple[float, float, float, float]:
    return math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)


@pytest.mark.parametrize("yaw", [0.0, 0.3, math.pi / 2, -2.0, 3.0])
def test_yaw_from_quaternion(yaw: float) -> None:
    assert yaw_from_quaternion(*q_yaw(yaw)) == pytest.approx(yaw, abs=1e-12)
    x, y, z, w = q_yaw(yaw)
    assert yaw_from_quaternion(3 * x, 3 * y, 3 * z, 3 * w) == pytest.approx(yaw, abs=1e-12)  # any norm
    assert yaw_from_quaternion(-x, -y, -z, -w) == pytest.approx(yaw, abs=1e-12)  # q and -q


def test_yaw_of_half_turn_and_identity() -> None:
    assert abs(yaw_from_quaternion(0.0, 0.0, 1.0, 0.0)) == pytest.approx(math.pi)
    assert yaw_from_quaternion(0.0, 0.0, 0.0, 1.0) == 0.0


def test_compose_by_hand() -> None:
    # the frame B sits at (1, 2) in A, turned 90 deg: B's x axis is A's y axis
    a_from_b = Pose2D(1.0, 2.0, math.pi / 2)
    assert a_from_b.apply(1.0, 0.0) == pytest.approx((1.0, 3.0))
    assert a_from_b.apply(0.0, 1.0) == pytest.approx((0.0, 2.0))
    p = a_from_b.compose(Pose2D(1.0, 0.0, math.pi / 2))
    assert (p.x, p.y, abs(p.yaw)) == pytest.approx((1.0, 3.0, math.pi))
    ident = a_from_b.compose(a_from_b.inverse())
    assert (ident.x, ident.y, ident.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # composition is associative
    c = Pose2D(-0.5, 0.25, -1.0)
    left = a_from_b.compose(c).compose(Pose2D(0.3, 0.4, 0.2))
    right = a_from_b.compose(c.compose(Pose2D(0.3, 0.4, 0.2)))
    assert (left.x, left.y, left.yaw) == pytest.approx((right.x, right.y, right.yaw), abs=1e-12)


def test_wrap() -> None:
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap(-math.pi) == pytest.approx(-math.pi)
    assert -math.pi <= wrap(math.pi) < math.pi


def test_map_goal_in_odom_by_hand() -> None:
    """odom sits at (2, 1) in map, turned +90 deg (its x axis = map's y axis). A goal at map
    (3, 1) is 1 m along map x from odom's origin, i.e. along odom's -y: odom (0, -1)."""
    map_from_odom = planar_transform((2.0, 1.0, 0.0), q_yaw(math.pi / 2))
    odom_from_map = map_from_odom.inverse()  # what TF reports for map -> odom (target odom)
    assert goal_in_frame((3.0, 1.0), "map", "odom", odom_from_map) == pytest.approx((0.0, -1.0))
    assert goal_in_frame((2.0, 3.0), "map", "odom", odom_from_map) == pytest.approx((2.0, 0.0))
    # the same frame needs no transform; another frame without one is refused
    assert goal_in_frame((3.0, 1.0), "odom", "odom", None) == (3.0, 1.0)
    with pytest.raises(FrameError, match="no transform map -> odom"):
        goal_in_frame((3.0, 1.0), "map", "odom", None)


def test_planar_transform_drops_height_and_refuses_tilt() -> None:
    t = planar_transform((1.0, -2.0, 0.4), q_yaw(0.5))
    assert (t.x, t.y, t.yaw) == pytest.approx((1.0, -2.0, 0.5))
    assert tilt_of_quaternion(*q_yaw(2.0)) == pytest.approx(0.0, abs=1e-7)
    assert tilt_of_quaternion(*q_roll(0.2)) == pytest.approx(0.2)
    planar_transform((0.0, 0.0, 0.0), q_roll(math.radians(0.5)))  # within 1 deg: accepted
    with pytest.raises(FrameError, match="tilted by 10.0 deg"):
        planar_transform((0.0, 0.0, 0.0), q_roll(math.radians(10.0)))
    with pytest.raises(FrameError, match="non-finite"):
        planar_transform((math.nan, 0.0, 0.0), q_yaw(0.0))
    with pytest.raises(FrameError, match="not a quaternion"):
        planar_transform((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))


def test_lookup_stamp() -> None:
    assert lookup_stamp(0, 0) is None  # zero stamp: the latest transform
    assert lookup_stamp(12, 500_000_000) == (12, 500_000_000)
    assert lookup_stamp(0, 1) == (0, 1)
    for bad in ((-1, 0), (3, 1_000_000_000), (3, -1)):
        with pytest.raises(FrameError, match="not a valid time"):
            lookup_stamp(*bad)
