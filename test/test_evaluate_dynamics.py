"""`curinav evaluate --dynamics PROFILE`: policy_node's closed loop in continuous time."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import box

from curinav_ros.core.continuous import DynamicsConfig
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.robots import load_profile
from curinav_ros.core.task import Episode
from curinav_ros.learning.eval.dynamics import LoopSettings, evaluate_dynamics
from curinav_ros.model.checkpoint import build_models, load_checkpoint, save_checkpoint, save_random_policy
from curinav_ros.runtime.torch_policy import default_model_path

PROFILE = "turtlebot3_burger"


def forward_model(path: Path):  # noqa: ANN201 - (ActorCritic, SimConfig)
    """A checkpoint whose actor always picks forward (logits 10, 0, 0), loaded."""
    save_random_policy(path, seed=0)
    data = load_checkpoint(path)
    data["actor_critic"]["policy.weight"].zero_()
    data["actor_critic"]["policy.bias"].copy_(torch.tensor([10.0, 0.0, 0.0]))
    model, _ = build_models(data)
    save_checkpoint(path, actor_critic=model, icm=None, config=data["train_config_obj"],
                    counters={"env_steps": 0, "updates": 0})  # fmt: skip
    return model.eval(), data["train_config_obj"].sim


@pytest.fixture(scope="module")
def forward(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201 - (ActorCritic, SimConfig)
    return forward_model(tmp_path_factory.mktemp("forward") / "forward.pt")


@pytest.mark.parametrize(
    ("name", "rate_factor"),
    [("turtlebot3_burger", 1.0), ("turtlebot3_burger", 0.5), ("turtlebot3_waffle_pi", 1.0), ("generic", 1.0)],
)
def test_always_forward_toward_walls_the_shield_stops_every_robot_and_without_it_all_collide(
    forward: tuple, name: str, rate_factor: float
) -> None:
    """Four robots driven straight at the walls of a room at each profile's speed (goals behind
    them), decisions at its derived rate and at half of it: with the shield none collides (they
    time out), without it every one does."""
    model, sim = forward
    room = OccupancyMap("room", box(2.0, 2.0, 0.1, 0.05), 0.05, (0.0, 0.0), "room.yaml")
    headings = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi]) + 0.1
    centre = 1.1  # 1 m from each wall
    episodes = [Episode(centre, centre, float(h), centre - 0.5 * math.cos(h), centre - 0.5 * math.sin(h))
                for h in headings]  # fmt: skip
    profile = load_profile(name)
    rate = rate_factor * profile.max_decision_rate(sim.robot)
    # 1 m to the wall: about 1 / (0.06 m x rate) s; then 3 s more standing before it
    decisions = math.ceil(rate * (1.0 / (sim.robot.forward_step * rate) + 3.0))
    short = replace(sim, task=replace(sim.task, max_steps_eval=decisions))
    results = {safety: evaluate_dynamics(model, short, room, episodes, profile,  # type: ignore[arg-type]
                                         loop=LoopSettings(safety=safety, rate_hz=rate))
               for safety in (True, False)}  # fmt: skip
    on, off = results[True], results[False]
    assert off.collision.all(), off.summary()
    assert not on.collision.any() and on.timeout.all(), on.summary()
    assert (on.interventions > 0).all()
    assert (on.path_length > 0.75).all()  # it drove most of the way to the wall


def test_cli_reports_time_to_goal_speed_and_interventions_within_the_profile_limits(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "curinav_ros.cli.main", "evaluate", "--model", str(default_model_path()),
         "--maps", "map1", "--episodes", "3", "--max-steps", "60", "--dynamics", PROFILE,
         "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "Time to goal (s)" in out.stdout and "x real time" in out.stdout
    report = json.loads((tmp_path / f"{default_model_path().stem}_dynamics_{PROFILE}.json").read_text())
    (row,) = report["maps"]
    assert row["episodes"] == 3 and report["safety"] is True and report["max_steps"] == 60
    assert report["decision_rate_hz"] == load_profile(PROFILE).max_decision_rate()
    limit = load_profile(PROFILE).limits.max_linear_velocity
    assert 0.0 < row["mean_speed_mps"] <= limit
    if row["success_pct"] > 0:
        assert row["time_to_goal_s"] > 0.3 / limit  # episodes start at least 0.3 m from the goal
    assert report["sim_seconds"] > report["wall_s"]  # faster than real time


def test_auto_step_cap_gives_each_episode_its_distance_scaled_time(forward: tuple) -> None:
    """--max-steps auto in continuous time: an episode times out after max(N, ceil(k x geodesic /
    forward step)) decisions' time, each robot its own (the step mode's cap), not N for all."""
    from curinav_ros.core.sim import distance_scaled_cap

    model, sim = forward
    room = OccupancyMap("room", box(2.0, 2.0, 0.1, 0.05), 0.05, (0.0, 0.0), "room.yaml")
    headings = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi]) + 0.1
    episodes = [Episode(1.1, 1.1, float(h), 1.1 - 0.5 * math.cos(h), 1.1 - 0.5 * math.sin(h))
                for h in headings]  # fmt: skip
    geodesic = np.array([0.5, 2.0, 4.0, 6.0])  # as if the goals were that far along the free space
    auto = replace(sim, task=replace(sim.task, max_steps_eval=20, step_cap_per_geodesic=2.5))
    profile = load_profile(PROFILE)
    rate = profile.max_decision_rate(sim.robot)
    result = evaluate_dynamics(model, auto, room, episodes, profile, geodesic=geodesic)  # type: ignore[arg-type]
    caps = [distance_scaled_cap(20, 2.5, g, sim.robot.forward_step) for g in geodesic]
    assert caps[0] == 21 and caps[-1] == 250  # the first barely raised, the last by 12x
    assert result.timeout.all() and not result.collision.any(), result.summary()
    np.testing.assert_allclose(result.time_s, np.array(caps) / rate, rtol=0, atol=0.011)  # a physics step


def test_cli_takes_auto_caps_and_goal_distances_in_continuous_time(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "curinav_ros.cli.main", "evaluate", "--model", str(default_model_path()),
         "--maps", "map1", "--episodes", "2", "--max-steps", "auto", "--goal-distance", "1:2",
         "--dynamics", PROFILE, "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "geodesic start-goal distances in [1, 2] m" in out.stdout and "ceil(2.5 x geodesic" in out.stdout
    report = json.loads((tmp_path / f"{default_model_path().stem}_dynamics_{PROFILE}.json").read_text())
    assert report["goal_distance_m"] == [1.0, 2.0] and report["step_cap_per_geodesic"] == 2.5
    assert report["maps"][0]["episodes"] == 2


def test_cli_odometry_errors_reach_the_simulated_base_and_the_report(tmp_path: Path, capsys) -> None:
    from curinav_ros.cli.main import main

    args = ["evaluate", "--model", str(default_model_path()), "--maps", "map1", "--episodes", "2",
            "--max-steps", "30", "--dynamics", PROFILE, "--odom-scale", "0.02", "-0.05",
            "--odom-drift", "0.001", "--odom-noise", "0.01", "0.02", "--goal-in-map",
            "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    report = json.loads((tmp_path / f"{default_model_path().stem}_dynamics_{PROFILE}.json").read_text())
    assert {k: report[k] for k in report if k.startswith("odom_")} == {
        "odom_scale_linear": 0.02, "odom_scale_angular": -0.05, "odom_yaw_drift": 0.001,
        "odom_noise_linear": 0.01, "odom_noise_angular": 0.02,
    }  # fmt: skip
    text = (tmp_path / f"{default_model_path().stem}_dynamics_{PROFILE}.md").read_text()
    assert "odometry errors scale_linear 0.02, scale_angular -0.05, yaw_drift 0.001" in text
    assert report["goal_in_map"] is True and "goal in a map frame kept exact" in text
    # the step mode has no base to give them to: a clear error, not a silently ignored flag
    step = ["evaluate", "--model", str(default_model_path()), "--maps", "map1", "--odom-drift", "0.001"]
    assert main(step) != 0
    assert "--odom-drift: an option of --dynamics PROFILE" in capsys.readouterr().err


def test_a_goal_in_odom_moves_with_odometry_error_and_a_goal_in_map_does_not(forward: tuple) -> None:
    """Driving straight at a goal 2 m ahead with odometry that reports 50 % more distance: given
    in odom, the goal is "reached" on odometry 1.33 m along and the robot stops short (a
    timeout); given in a map frame kept exact, it is re-expressed in odom at each decision and
    the robot arrives."""
    from curinav_ros.learning.eval.dynamics import goal_in_odom

    model, sim = forward
    hall = OccupancyMap("hall", box(12.0, 12.0, 0.1, 0.05), 0.05, (0.0, 0.0), "hall.yaml")
    episodes = [Episode(3.0, 6.0, 0.0, 5.0, 6.0)]
    short = replace(sim, task=replace(sim.task, max_steps_eval=120))
    profile = load_profile(PROFILE)
    dynamics = DynamicsConfig(odom_scale_linear=0.5)
    results = {frame: evaluate_dynamics(model, short, hall, episodes, profile, dynamics,  # type: ignore[arg-type]
                                        loop=LoopSettings(goal_in_map=frame == "map"))
               for frame in ("odom", "map")}  # fmt: skip
    assert results["odom"].timeout.all() and 1.2 < results["odom"].path_length[0] < 1.5
    assert results["map"].success.all()
    # the transform itself: the same offset from the odometry pose as from the true pose
    true, odom = np.array([1.0, 0.0, 0.5 * math.pi]), np.array([2.0, 1.0, math.pi])
    got = goal_in_odom(true, odom, np.array([1.0, 1.0]))
    np.testing.assert_allclose(got, [1.0, 1.0], atol=1e-12)  # 1 m ahead of the robot in both frames


def test_a_scan_of_only_no_returns_is_open_space_as_in_training(forward: tuple) -> None:
    """In the middle of a 12 m hall no wall is within the LDS-01's 3.5 m, and its driver reports
    "no return" as 0.0 (unknown to the adapter): every beam reads the model's max range, as
    training's sensor gives it, so the robot drives (policy_node the same: one adapter), and no
    decision is held for a bad scan."""
    model, sim = forward
    hall = OccupancyMap("hall", box(12.0, 12.0, 0.1, 0.05), 0.05, (0.0, 0.0), "hall.yaml")
    episodes = [Episode(6.0, 6.0, 0.0, 7.0, 6.0), Episode(6.0, 6.0, 1.0, 6.0, 7.0)]
    short = replace(sim, task=replace(sim.task, max_steps_eval=15))
    result = evaluate_dynamics(model, short, hall, episodes, load_profile(PROFILE))  # type: ignore[arg-type]
    assert (result.path_length > 0.3).all(), result.summary()
    assert result.bad_scans is not None and not result.bad_scans.any(), result.bad_scans


def test_held_out_maps_get_family_and_suite_rows() -> None:
    from curinav_ros.learning.eval.dynamics import evaluate_checkpoint_dynamics

    report = evaluate_checkpoint_dynamics(
        str(default_model_path()), ["heldout/rooms_00", "heldout/hall_00", "heldout/rooms_01"], PROFILE,
        episodes=2, max_steps=10,
    )  # fmt: skip
    rows = {r["map"]: r for r in report.rows}
    assert list(rows)[3:] == ["heldout/rooms* (2 maps)", "heldout/hall* (1 maps)", "heldout (3 maps)"]
    assert [rows[k]["episodes"] for k in list(rows)[3:]] == [4, 2, 6]
    maps = [rows[k] for k in ("heldout/rooms_00", "heldout/hall_00", "heldout/rooms_01")]
    for key in ("success_pct", "collision_pct", "timeout_pct", "interventions_per_episode"):
        assert rows["heldout (3 maps)"][key] == pytest.approx(sum(r[key] for r in maps) / 3)
        assert rows["heldout/rooms* (2 maps)"][key] == pytest.approx((maps[0][key] + maps[2][key]) / 2)
    assert "| heldout (3 maps) | 6 |" in report.markdown()


def test_a_start_that_puts_the_body_in_a_wall_is_not_a_collision(forward: tuple) -> None:
    """The Waffle Pi's body reaches 0.2 m behind its centre: backed 0.12 m from a wall, it starts
    in it (an episode drawn for a smaller body). That episode ends at once as a failure marked
    start_in_wall, not a collision; the robot in the open beside it drives as usual."""
    from curinav_ros.learning.eval.dynamics import DynamicsReport, DynamicsResult

    model, sim = forward
    room = OccupancyMap("room", box(3.0, 3.0, 0.1, 0.05), 0.05, (0.0, 0.0), "room.yaml")
    wall = 0.1  # the left wall's inner face (x, m)
    episodes = [Episode(wall + 0.12, 1.5, 0.0, 2.5, 1.5), Episode(1.5, 1.5, 0.0, 2.5, 1.5)]
    short = replace(sim, task=replace(sim.task, max_steps_eval=10))
    result = evaluate_dynamics(model, short, room, episodes, load_profile("turtlebot3_waffle_pi"))  # type: ignore[arg-type]
    assert result.start_in_wall is not None and result.start_in_wall.tolist() == [True, False]
    assert result.collision.tolist() == [False, False] and not result.success[0], result.summary()
    assert result.path_length[0] == 0.0 and result.path_length[1] > 0.1
    merged = DynamicsResult.merged("both", [result, result])
    assert merged.start_in_wall is not None and merged.start_in_wall.sum() == 2
    # the burger (0.1 m behind its centre) fits the same start
    burger = evaluate_dynamics(model, short, room, episodes, load_profile(PROFILE))  # type: ignore[arg-type]
    assert burger.start_in_wall is not None and not burger.start_in_wall.any()
    assert burger.path_length[0] > 0.1
    report = DynamicsReport("m.pt", "turtlebot3_waffle_pi", 4.0, LoopSettings(), DynamicsConfig(), 10,
                            start_in_wall={"room": (1, 2)})  # fmt: skip
    assert "puts this robot's body in a wall" in report.markdown() and "room: 1 of 2" in report.markdown()
    assert report.to_dict()["start_in_wall"] == {"room": [1, 2]}
