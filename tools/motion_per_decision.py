"""How far a decision moves the base when policy_node ramps its commands (robot:=PROFILE):
distance and angle covered per decision against the trained 0.06 m / 8 degrees, for each
bundled robot profile at its derived decision rate and a control rate of 20 Hz.

    python tools/motion_per_decision.py [--control-rate-hz 20]
"""

from __future__ import annotations

import argparse
import math

from curinav_ros.core.config import RobotConfig
from curinav_ros.core.motion import covered_per_decision
from curinav_ros.core.robots import bundled_profile_names, load_profile

# Decision sequences that show the ramp: from rest, at speed, and each change of action.
SEQUENCE = ["forward", "forward", "forward", "left", "left", "forward", "right", "left"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--control-rate-hz", type=float, default=20.0)
    args = parser.parse_args()
    steps = RobotConfig()
    print(f"trained step: {steps.forward_step:g} m forward, {math.degrees(steps.turn_step):g} deg turn; "
          f"control rate {args.control_rate_hz:g} Hz")  # fmt: skip
    print("| profile | rate (Hz) | " + " | ".join(f"{i + 1}: {a}" for i, a in enumerate(SEQUENCE)) + " |")
    print("|---|---:|" + "---:|" * len(SEQUENCE))
    for name in bundled_profile_names():
        profile = load_profile(name)
        rate = profile.max_decision_rate(steps)
        v, w = steps.forward_step * rate, steps.turn_step * rate
        targets = {"forward": (v, 0.0), "left": (0.0, w), "right": (0.0, -w)}
        decisions = [targets[a] for a in SEQUENCE]
        covered = covered_per_decision(profile.limits, decisions, rate, args.control_rate_hz)
        cells = [f"{d * 100:.1f} cm, {math.degrees(a):+.1f}°" for d, a in covered]
        print(f"| {name} | {rate:.2f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
