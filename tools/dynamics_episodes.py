"""Per-episode outcomes of `curinav evaluate --dynamics` (the same evaluate_dynamics): which of a
map's fixed test episodes reach the goal and which collide, as JSON on stdout, to compare two
versions of the shield episode by episode.

    .venv/bin/python tools/dynamics_episodes.py map1 [--episodes 300] [--profile turtlebot3_burger]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from curinav_ros.core.robots import load_profile
from curinav_ros.learning.eval.dynamics import LoopSettings, evaluate_dynamics
from curinav_ros.learning.eval.episodes import stored_geodesics
from curinav_ros.learning.eval.report import evaluation_config, evaluation_episodes, load_model

MODEL = "docs/results/generalization/generalist/generalist_icm_entropy.pt"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--profile", default="turtlebot3_burger")
    parser.add_argument("--model", default=MODEL)
    args = parser.parse_args()
    model, _ = load_model(args.model)
    episodes = evaluation_episodes(args.map, args.episodes)
    result = evaluate_dynamics(model, evaluation_config(model.sim_config, None), args.map, episodes,
                               load_profile(args.profile), None, LoopSettings(),
                               stored_geodesics(args.map, episodes))  # fmt: skip
    print(json.dumps({"map": args.map, **result.summary(),
                      "success": np.flatnonzero(result.success).tolist(),
                      "collision": np.flatnonzero(result.collision).tolist()}))  # fmt: skip


if __name__ == "__main__":
    main()
