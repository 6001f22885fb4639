"""The safety shield (core/shield.py) against hand-computed stopping distances and sweeps."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from curinav_ros.core.motion import VelocityRamp
from curinav_ros.core.robots import Footprint, LaserMount, Limits, load_profile
from curinav_ros.core.shield import SafetyShield, ShieldConfig, blind_beams, blind_points, scan_points

BOX = Footprint(polygon=((0.1, 0.1), (-0.1, 0.1), (-0.1, -0.1), (0.1, -0.1)))
LIM = Limits(max_linear_velocity=0.3, max_linear_deceleration=1.0)
CFG = ShieldConfig(latency_s=0.1, margin_m=0.02, slowdown_m=0.2)


def wall_at(x: float) -> np.ndarray:
    """Points of a wall across the robot's path at distance ``x`` ahead of base_link."""
    return np.column_stack([np.full(41, x), np.linspace(-0.5, 0.5, 41)])


def test_the_stopping_distance_is_latency_plus_braking_plus_margin():
    shield = SafetyShield(BOX, LIM, CFG)
    assert shield.stopping_distance(0.3) == pytest.approx(0.3 * 0.1 + 0.09 / 2.0 + 0.02)
    assert shield.stopping_distance(0.0) == pytest.approx(0.02)


@pytest.mark.parametrize(
    "wall, linear, intervention",
    [
        (0.1 + 0.094, 0.0, "stop"),  # clearance 0.094 <= stop 0.095
        (0.1 + 0.1, 0.3 * (0.1 - 0.095) / 0.2, "slow"),  # 0.005 m into the 0.2 m slowdown
        (0.1 + 0.095 + 0.2, 0.3, ""),  # at the slowdown's end: full speed
        (5.0, 0.3, ""),
    ],
)
def test_forward_is_cut_inside_the_stopping_distance_and_slowed_beyond_it(wall, linear, intervention):
    result = SafetyShield(BOX, LIM, CFG).filter(wall_at(wall), 0.3, 0.0)
    assert result.intervention == intervention
    assert result.linear == pytest.approx(linear)
    assert result.clearance == pytest.approx(wall - 0.1)


def test_only_readings_in_the_bodys_path_count():
    shield = SafetyShield(BOX, LIM, CFG)
    beside = np.array([[0.12, 0.15], [0.5, -0.11], [-0.3, 0.0]])  # off the corridor, or behind
    assert shield.filter(beside, 0.3, 0.0).intervention == ""
    own_mast = np.array([[0.0, 0.05]])  # inside the footprint: the robot itself
    assert shield.filter(own_mast, 0.3, 0.0).intervention == ""
    touching_side = np.array([[0.05, 0.1 - 1e-3]])  # just inside the body's width... inside the body
    assert shield.filter(touching_side, 0.3, 0.0).linear == 0.3  # ignored as the body
    at_the_front_corner = np.array([[0.105, 0.099]])
    assert shield.filter(at_the_front_corner, 0.3, 0.0).intervention == "stop"


def test_turning_in_place_is_cut_only_when_the_polygon_would_sweep_a_reading():
    shield = SafetyShield(BOX, LIM, CFG)
    corner_sweep = math.hypot(0.1, 0.1)
    near = np.array([[0.0, 0.13]])  # outside the box, inside its sweep (0.141 m)
    assert 0.13 < corner_sweep
    assert shield.filter(near, 0.0, 1.0).intervention == "stop"
    assert shield.filter(near, 0.0, 1.0).angular == 0.0
    far = np.array([[0.0, 0.15]])
    assert shield.filter(far, 0.0, 1.0).angular == 1.0
    disc = SafetyShield(Footprint(radius=0.1), LIM, CFG)  # a disc sweeps nothing new
    assert disc.filter(np.array([[0.0, 0.101]]), 0.0, 1.0).angular == 1.0


def test_scan_points_take_the_mount_and_drop_non_measurements():
    ranges = np.array([1.0, np.inf, np.nan, 0.05, 2.0])
    pts = scan_points(ranges, -math.pi / 2, math.pi / 4, 0.12, 3.5, LaserMount(x=-0.032, yaw=0.0))
    np.testing.assert_allclose(pts, [[-0.032, -1.0], [-0.032, 2.0]], atol=1e-12)  # -90 and +90 deg
    ranges[4] = 3.5  # at range_max: no return, unless the scanner reports hits there
    assert len(scan_points(ranges, -math.pi / 2, math.pi / 4, 0.12, 3.5)) == 1
    assert len(scan_points(ranges, -math.pi / 2, math.pi / 4, 0.12, 3.5, range_max_is_no_return=False)) == 2


def test_a_burger_driving_at_a_wall_stops_before_its_front_touches_it():
    """The Burger profile at top speed, a wall ahead: the shield's command through the velocity
    ramp (core/motion.py) at 20 Hz, held each period; the body never reaches the wall."""
    burger = load_profile("turtlebot3_burger")
    shield = SafetyShield(burger.footprint, burger.limits)
    ramp = VelocityRamp(burger.limits)
    dt, x = 0.05, 0.0
    wall = 1.0
    for _ in range(400):
        result = shield.filter(wall_at(wall - x), burger.limits.max_linear_velocity, 0.0, ramp.linear)
        v, _ = ramp.step(result.linear, 0.0, dt)
        x += v * dt
    front = max(p[0] for p in burger.footprint.polygon)
    assert x + front < wall  # never touched
    assert wall - (x + front) < 0.1  # and it did drive up to it


def test_a_run_below_range_min_is_blind_only_next_to_a_near_reading():
    """0.0 is both "no return" and "too close" for the LDS-01: a run of them is the blind zone
    when a measured neighbour is within 2 cm beyond range_min, "no return" beside far ones (a
    wall's end 0.16 m away beside an opening included)."""
    r = np.array([0.0, 0.0, 0.13, 1.0, 0.0, 0.0, 3.0, 0.135, 0.0, -np.inf, 0.5, np.nan, 0.0, 0.16, 0.0])
    blind = blind_beams(r, 0.12, ShieldConfig.blind_neighbour_m, circular=False)
    np.testing.assert_array_equal(np.flatnonzero(blind), [0, 1, 8, 9])
    # a full circle: the run at the end continues into the one at the start
    ring = np.array([0.0, 0.0, 2.0, 2.0, 0.13, 0.0])
    np.testing.assert_array_equal(np.flatnonzero(blind_beams(ring, 0.12, 0.02, circular=True)), [0, 1, 5])
    assert not blind_beams(ring, 0.12, 0.02, circular=False)[:2].any()  # no neighbour before beam 0
    assert not blind_beams(np.zeros(8), 0.12, 0.02, circular=True).any()  # nothing measured: unknown


def test_blind_points_run_along_the_beam_from_the_laser_to_range_min():
    r = np.full(4, 2.0)
    r[2], r[3] = 0.125, 0.0  # beam 3 (backward from a laser 3.2 cm behind the centre) is blind
    pts = blind_points(r, -np.pi / 2, np.pi / 2, 0.12, LaserMount(x=-0.032), 0.02, 0.01)
    np.testing.assert_allclose(pts[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(pts[:, 0], -0.032 - np.arange(1, 13) * 0.01, atol=1e-12)


def test_a_turn_cut_only_by_readings_behind_becomes_a_forward_creep():
    shield = SafetyShield(BOX, LIM, CFG)
    behind = np.array([[-0.12, 0.03]])  # outside the box, inside its sweep, behind the centre
    result = shield.filter(behind, 0.0, 1.0)
    assert (result.linear, result.angular, result.intervention) == (CFG.escape_speed, 0.0, "escape")
    in_front_too = np.vstack([behind, [[0.05, 0.12]]])  # swept too, in front of the centre: no creep
    assert shield.filter(in_front_too, 0.0, 1.0).intervention == "stop"
    # a wall out of the sweep but within the stopping distance at the speed the base still has
    blocked_ahead = np.vstack([behind, wall_at(0.1 + 0.09)])
    assert shield.stopping_distance(0.3) > 0.09 and 0.19 > shield.sweep_radius
    result = shield.filter(blocked_ahead, 0.0, 1.0, current_linear=0.3)
    assert (result.linear, result.angular, result.intervention) == (0.0, 0.0, "stop")


def test_the_corridor_ahead_is_wider_than_the_body_by_the_side_margin():
    """A wall's corner sampled by 1-degree beams can stand just beside the body's width
    while the wall reaches into the path: within the side margin of the width it counts."""
    shield = SafetyShield(BOX, LIM, replace(CFG, side_margin_m=0.03))
    near_side = np.array([[0.15, 0.1 + 0.029]])
    assert shield.filter(near_side, 0.3, 0.0).clearance == pytest.approx(0.05)
    assert shield.filter(near_side, 0.3, 0.0).intervention == "stop"
    assert shield.filter(np.array([[0.15, 0.1 + 0.031]]), 0.3, 0.0).clearance == math.inf
    bare = SafetyShield(BOX, LIM, replace(CFG, side_margin_m=0.0))  # the body's own width only
    assert bare.filter(near_side, 0.3, 0.0).clearance == math.inf


def test_each_scan_widens_the_corridor_by_its_beam_spacing_where_the_slow_down_zone_ends():
    """1-degree beams from a laser 0.05 m behind the centre: the slow-down zone's far corner is
    at (0.1 + 0.095 + 0.2 + 0.05, 0.1) from the laser, and neighbouring beams' hit points are
    that distance x 1 degree apart there; a 0.5-degree scan halves it."""
    shield = SafetyShield(BOX, LIM, CFG)
    mount = LaserMount(x=-0.05)
    reach = math.hypot(0.1 + shield.stopping_distance(0.3) + 0.2 + 0.05, 0.1)
    for beams in (360, 720):
        inc = 2 * math.pi / beams
        shield.scan_obstacles(np.full(beams, 3.0), -math.pi, inc, 0.12, 3.5, mount)
        assert shield.side_margin == pytest.approx(reach * inc)
    assert 0.0035 < shield.side_margin < 0.0045  # 720 beams: 0.4 cm
    beside = np.array([[0.18, 0.1 + 0.8 * reach * inc]])  # 0.08 m ahead, within the 0.095 m stop
    assert shield.filter(beside, 0.3, 0.0).intervention == "stop"
    assert SafetyShield(BOX, LIM, CFG).filter(beside, 0.3, 0.0).intervention == ""  # no scan: no spacing
    # the slow-down zone keeps to the body's width: beside it, 0.2 m ahead, full speed
    assert shield.filter(np.array([[0.3, 0.1 + 0.8 * reach * inc]]), 0.3, 0.0).intervention == ""


def test_the_distance_driven_since_the_scan_comes_off_the_clearance():
    shield = SafetyShield(BOX, LIM, CFG)
    wall = wall_at(0.1 + 0.3)  # 0.3 m ahead of the body: full speed on this scan alone
    assert shield.filter(wall, 0.3, 0.0).intervention == ""
    later = shield.filter(wall, 0.3, 0.0, travelled_m=0.21)  # 0.09 m left: within the 0.095 m stop
    assert later.clearance == pytest.approx(0.09) and later.intervention == "stop"
    assert shield.filter(wall, 0.3, 0.0, travelled_m=1.0).clearance == 0.0
