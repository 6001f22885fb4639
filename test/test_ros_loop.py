"""The full loop: sim_node + policy_node (the bundled Map1 policy) as separate processes reach goals."""

from __future__ import annotations

from pathlib import Path

from curinav_ros.demo import record
from curinav_ros.learning.policy import default_model_path
from curinav_ros.ros.harness import NodeProcess

DOMAIN_ID = 56
EPISODES = 6


def test_bundled_policy_reaches_goals_on_map1_through_ros(tmp_path: Path) -> None:
    assert default_model_path().is_file(), f"the bundled policy {default_model_path()} is missing"
    sim = NodeProcess(
        "sim_node", {"map": "map1", "mode": "lockstep", "seed": 7}, DOMAIN_ID, tmp_path / "sim.log"
    )
    # No `model` parameter: the node must find the bundled checkpoint by itself.
    policy = NodeProcess(
        "policy_node", {"trigger": "scan", "use_sim_time": True}, DOMAIN_ID, tmp_path / "policy.log"
    )
    try:
        rec = record(DOMAIN_ID, EPISODES, 150.0, alive=lambda: sim.alive() and policy.alive())
    finally:
        codes = (policy.stop(), sim.stop())
    logs = f"\n{sim.log()[-2000:]}\n{policy.log()[-2000:]}"
    assert codes == (0, 0), logs
    assert len(rec.episodes) == EPISODES, logs
    assert default_model_path().name in policy.log()
    outcomes = [e["outcome"] for e in rec.episodes]
    assert set(outcomes) <= {"goal", "collision", "timeout"}
    assert outcomes.count("goal") >= EPISODES // 2, outcomes
    # The recorded odometry has every step (the first episode may start before the monitor matched).
    for e in rec.episodes[1:]:
        if e["outcome"] == "goal":
            path = rec.trajectory(e)
            assert len(path) == e["steps"] + 1
