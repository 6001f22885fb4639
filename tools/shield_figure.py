"""Draw the safety shield's zones over a simulated scan, for the deploy docs.

    python tools/shield_figure.py -o docs/results/shield_zones.png

One pose on map2, found by a seeded search: a wall ahead inside the Burger's slow-down zone
at full speed. For each TurtleBot3 profile, in base_link (x forward, y left): its footprint,
the LDS-01's readings from its mount (the simulator's ray caster, the profile's scanner and
driver convention), the stop zone (the stopping distance at the profile's top speed ahead of
the body's bounding box) and the slow-down zone beyond it, the disc a turn in place sweeps
and the laser's blind zone; the title gives the shield's answer to a full-speed forward
command there. Everything is computed by core/shield.py, as policy_node runs it.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from curinav_ros.core.config import SimConfig
from curinav_ros.core.continuous import scanner_geometry, scanner_readings
from curinav_ros.core.laser import cast_rays
from curinav_ros.core.maps import load_map
from curinav_ros.core.robots import RobotProfile, load_profile
from curinav_ros.core.scan_adapter import ScanGeometry
from curinav_ros.core.shield import SafetyShield
from curinav_ros.core.world import World
from curinav_ros.viz import pyplot, save_figure

PROFILES = ("turtlebot3_burger", "turtlebot3_waffle_pi")
MAP = "map2"
SEED = 3


Pose = tuple[float, float, float]


def scan_at(world: World, profile: RobotProfile, pose: Pose) -> tuple[np.ndarray, ScanGeometry]:
    """The profile's scan at robot pose ``pose`` as its driver reports it, and its geometry."""
    geometry = scanner_geometry(profile.scanner)
    mount = profile.laser_mount
    x, y, yaw = pose
    lx = x + math.cos(yaw) * mount.x - math.sin(yaw) * mount.y
    ly = y + math.sin(yaw) * mount.x + math.cos(yaw) * mount.y
    angles = geometry.angle_min + geometry.angle_increment * np.arange(geometry.num_readings)
    ranges = cast_rays(world.index, np.array([lx]), np.array([ly]), np.array([yaw + mount.yaw]), angles,
                       profile.scanner.range_max)[0]  # fmt: skip
    return scanner_readings(ranges, profile.scanner), geometry


def shield_view(world: World, profile: RobotProfile, pose: tuple[float, float, float]) -> tuple:
    """(shield, its obstacle points in base_link, the full-speed forward command's result)."""
    shield = SafetyShield(profile.footprint, profile.limits)
    ranges, g = scan_at(world, profile, pose)
    s = profile.scanner
    points = shield.scan_obstacles(ranges, g.angle_min, g.angle_increment, s.range_min, s.range_max,
                                   profile.laser_mount, range_max_is_no_return=True)  # fmt: skip
    v = profile.limits.max_linear_velocity
    return shield, points, shield.filter(points, v, 0.0, current_linear=v, outside_body=True)


def find_pose(world: World, burger: RobotProfile, rng: np.random.Generator) -> tuple[float, float, float]:
    """A pose whose wall ahead is in the middle of the Burger's slow-down zone at full speed, with
    nothing within 0.15 m of the body's centre."""
    (x0, y0), (x1, y1) = world_bounds(world)
    for _ in range(200_000):
        pose = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(-math.pi, math.pi)))
        shield, points, result = shield_view(world, burger, pose)
        if points.size == 0 or np.hypot(points[:, 0], points[:, 1]).min() < 0.15:
            continue
        stop = shield.stopping_distance(burger.limits.max_linear_velocity)
        if stop + 0.1 < result.clearance < stop + 0.2:
            return pose
    raise SystemExit(f"no pose found on {MAP}")


def world_bounds(world: World) -> tuple[tuple[float, float], tuple[float, float]]:
    seg = world.segments
    xs, ys = np.concatenate([seg[:, 0], seg[:, 2]]), np.concatenate([seg[:, 1], seg[:, 3]])
    return (float(xs.min()), float(ys.min())), (float(xs.max()), float(ys.max()))


def draw(ax, profile: RobotProfile, shield: SafetyShield, points: np.ndarray, result) -> None:  # noqa: ANN001
    import matplotlib.patches as patches

    v = profile.limits.max_linear_velocity
    stop = shield.stopping_distance(v)
    slow = shield.config.slowdown_m
    half = shield.half_width + shield.side_margin  # the stop's corridor, with its side margin
    w = 2.0 * half
    # base_link drawn with x up (forward) and y to the left: plot (-y, x)
    side_cm = shield.side_margin * 100
    label = f"stop zone ({stop:.3f} m at {v:g} m/s; {side_cm:.1f} cm beside the body)"
    ax.add_patch(patches.Rectangle((-half, shield.front), w, stop, color="tab:red", alpha=0.35, label=label))
    body = shield.half_width  # the slow-down zone keeps to the body's width
    ax.add_patch(patches.Rectangle((-body, shield.front + stop), 2.0 * body, slow, color="tab:orange",
                                   alpha=0.3, label=f"slow-down zone ({slow:g} m)"))  # fmt: skip
    ax.add_patch(patches.Circle((0.0, 0.0), shield.sweep_radius, fill=False, ls="--", color="tab:purple",
                                label="swept by a turn in place"))  # fmt: skip
    mount = profile.laser_mount
    blind = profile.scanner.range_min
    ax.add_patch(patches.Circle((-mount.y, mount.x), blind, fill=False, ls=":", color="0.3",
                                label=f"laser blind zone ({blind:g} m)"))  # fmt: skip
    poly = profile.footprint.polygon
    if poly:
        body = np.array(poly + (poly[0],))
        ax.plot(-body[:, 1], body[:, 0], color="tab:blue", lw=2, label="footprint")
    else:
        ax.add_patch(patches.Circle((0, 0), profile.footprint.radius, fill=False, color="tab:blue", lw=2,
                                    label="footprint"))  # fmt: skip
    ax.plot(-points[:, 1], points[:, 0], ".", ms=3, color="k", label="scan readings")
    ax.plot([-mount.y], [mount.x], "^", color="tab:green", ms=6, label="laser")
    answer = {"": "passes", "slow": "slows", "stop": "stops", "escape": "escapes"}[result.intervention]
    sent = f"{result.linear:.3f} m/s sent; {result.clearance:.3f} m free ahead"
    ax.set_title(f"{profile.name}: a {v:g} m/s forward command {answer}\n({sent})", fontsize=9)
    ax.set_xlim(-0.8, 0.8)
    ax.set_ylim(-0.5, 1.1)
    ax.set_aspect("equal")
    ax.set_xlabel("y (m, left)")
    ax.set_ylabel("x (m, forward)")
    ax.invert_xaxis()
    ax.grid(alpha=0.3)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", default="docs/results/shield_zones.png")
    args = parser.parse_args(argv)
    config = SimConfig()
    world = World(load_map(MAP), config.robot, config.laser)
    profiles = [load_profile(name) for name in PROFILES]
    pose = find_pose(world, profiles[0], np.random.default_rng(SEED))
    plt = pyplot()
    fig, axes = plt.subplots(1, len(profiles), figsize=(5.2 * len(profiles), 5.6))
    for ax, profile in zip(axes, profiles, strict=True):
        shield, points, result = shield_view(world, profile, pose)
        draw(ax, profile, shield, points, result)
        print(f"{profile.name}: clearance {result.clearance:.3f} m, stop {shield.stopping_distance(profile.limits.max_linear_velocity):.3f} m, "  # noqa: E501
              f"forward {profile.limits.max_linear_velocity:g} -> {result.linear:.3f} m/s ({result.intervention or 'none'})")  # noqa: E501
    axes[0].legend(loc="upper right", fontsize=7)
    where = f"x {pose[0]:.2f}, y {pose[1]:.2f}, yaw {math.degrees(pose[2]):.0f} deg"
    fig.suptitle(f"The safety shield at one pose on {MAP} ({where}), LDS-01 scans from each robot's mount",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    print(save_figure(fig, Path(args.output), dpi=110))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
