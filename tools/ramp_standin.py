"""Does the step mode with ramped motion stand in for continuous time? Evaluate a checkpoint
in the step mode with the stock LDS-01 driver's scans (``--sensor lds01_zero``), without and
with the ramps of a robot profile at its derived decision rate (``core/motion.ramp_fractions``;
``RandomizationConfig.linear_ramp`` / ``angular_ramp``), to set beside the same model's
``curinav evaluate --dynamics PROFILE`` rows:

    .venv/bin/python tools/ramp_standin.py MODEL.pt [--maps map3 map4] [--robot turtlebot3_burger]

Prints success % (collisions %) per map. The same fixed episode sets and 400-step cap as
`curinav evaluate --max-steps 400`.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from curinav_ros.core.config import SENSOR_PRESETS, RobotConfig
from curinav_ros.core.motion import ramp_fractions
from curinav_ros.core.robots import load_profile
from curinav_ros.learning.eval import report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model")
    ap.add_argument("--maps", nargs="+", default=["map3", "map4"])
    ap.add_argument("--robot", default="turtlebot3_burger", help="robot profile (config/robots name or YAML)")
    args = ap.parse_args()
    profile = load_profile(args.robot)
    robot = RobotConfig()
    rate = profile.max_decision_rate(robot)
    linear, angular = ramp_fractions(profile.limits, robot, rate)
    zero = SENSOR_PRESETS["lds01_zero"]
    ramped = replace(zero, linear_ramp=(linear, linear), angular_ramp=(angular, angular))
    print(f"{profile.name} at {rate:.2f} Hz: ramps {linear:.2f} linear, {angular:.2f} angular")
    print("| step mode | " + " | ".join(args.maps) + " |")
    print("|---|" + "---:|" * len(args.maps))
    for name, randomization in (("lds01_zero", zero), (f"lds01_zero, {profile.name} ramps", ramped)):
        rep = report.evaluate_checkpoint(
            args.model, args.maps, max_steps=400, sensor=f"standin:{name}", sensor_config=randomization
        )
        cells = " | ".join(f"{r['success_pct']:.1f} ({r['collision_pct']:.1f})" for r in rep.rows)
        print(f"| {name} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
