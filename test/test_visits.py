"""The visit memory (core/visits.py): the trail, its sectors, and its one path into the
observation of the simulator, the Navigator (policy_node, replay, the library), the
network, the checkpoint and the ONNX export."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from curinav_ros.core.config import ConfigError, ObservationConfig, SimConfig
from curinav_ros.core.observation import make_observation, make_observation_numpy, observation_size
from curinav_ros.core.sim import NavSim
from curinav_ros.core.visits import VisitMemory
from curinav_ros.model.checkpoint import CheckpointError, load_checkpoint, save_random_policy
from curinav_ros.model.config import TrainConfig
from curinav_ros.runtime import Navigator, load_policy

MEMORY = ObservationConfig(visit_sectors=8, visit_radius_m=2.0, visit_spacing_m=0.25, visit_saturation=2.0)


def walk(memory: VisitMemory, points: list[tuple[float, float, float]]) -> np.ndarray:
    out = np.zeros((0, memory.sectors), dtype=np.float32)
    for p in points:
        out = memory.observe(np.array([p]))
    return out[0]


def test_a_trail_behind_the_robot_fills_the_sector_behind() -> None:
    memory = VisitMemory(MEMORY)
    # drive 1 m along +x in 0.05 m steps: a crumb every 0.25 m (0, 0.25, ..., 1.0)
    values = walk(memory, [(0.05 * k, 0.0, 0.0) for k in range(21)])
    assert memory.count[0] == 5
    # the crumbs at 0, 0.25, 0.5 lie 1.0, 0.75, 0.5 m straight behind (sector 4 of 8); the one
    # at 0.75 too (0.25 m away is not closer than the spacing); the robot stands on the last
    assert values[4] == 1.0  # 4 crumbs / saturation 2, clipped
    assert values.sum() == 1.0
    # turned to face back along the trail: the same crumbs are now ahead (sector 0)
    ahead = memory.observe(np.array([[1.0, 0.0, math.pi]]))[0]
    assert ahead[0] == 1.0 and ahead.sum() == 1.0


def test_sectors_are_counter_clockwise_from_ahead_and_radius_and_saturation_hold() -> None:
    cfg = replace(MEMORY, visit_saturation=4.0)
    memory = VisitMemory(cfg, robots=1)
    # crumbs at 1 m to the left (+y) of where the robot will stand, and one 3 m away
    walk(memory, [(0.0, 1.0, 0.0), (0.0, -3.0, 0.0)])
    values = memory.observe(np.array([[0.0, 0.0, 0.0]]))[0]
    # left of the heading is sector 2 of 8 (90 deg); the crumb 3 m to the right is beyond the radius
    assert values[2] == pytest.approx(0.25) and values.sum() == pytest.approx(0.25)
    # facing +y, the same crumb is ahead
    assert memory.observe(np.array([[0.0, 0.0, math.pi / 2]]))[0][0] == pytest.approx(0.25)
    # facing -x, it is to the right: sector 6 (the bearing, -90 deg, wraps around)
    right = memory.observe(np.array([[0.0, 0.0, math.pi]]))[0]
    assert right[6] == pytest.approx(0.25) and right.sum() == pytest.approx(0.25)


def test_capacity_keeps_the_newest_crumbs_and_reset_forgets_one_robot() -> None:
    cfg = replace(MEMORY, visit_capacity=3)
    memory = VisitMemory(cfg, robots=2)
    for k in range(6):  # robot 0 drops 6 crumbs along +x; only the last 3 are kept
        memory.observe(np.array([[0.5 * k, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert memory.count.tolist() == [6, 1]
    kept = sorted(memory.crumbs[0, :, 0].tolist())
    assert kept == [1.5, 2.0, 2.5]
    memory.reset([0])
    assert memory.count.tolist() == [0, 1]
    values = memory.observe(np.array([[9.0, 9.0, 0.0]]), robots=np.array([0]))
    assert memory.count.tolist() == [1, 1] and values.sum() == 0.0


def test_make_observation_puts_the_visits_between_the_laser_and_the_goal() -> None:
    rng = np.random.default_rng(3)
    ranges = rng.uniform(0.0, 8.0, (4, 72))
    pose = rng.uniform(-2, 2, (4, 3))
    goal = rng.uniform(-5, 5, (4, 2))
    visits = rng.uniform(0, 1, (4, 8)).astype(np.float32)
    obs = make_observation(ranges, pose, goal, 7.0, encoding=MEMORY, visits=visits)
    assert obs.shape == (4, observation_size(72, 8)) == (4, 83)
    reference = make_observation_numpy(ranges, pose, goal, 7.0, MEMORY, visits)
    np.testing.assert_allclose(obs, reference, atol=1e-6)
    np.testing.assert_array_equal(obs[:, 72:80], visits)
    plain = make_observation(ranges, pose, goal, 7.0)
    np.testing.assert_array_equal(obs[:, :72], plain[:, :72])
    np.testing.assert_array_equal(obs[:, 80:], plain[:, 72:])
    with pytest.raises(ValueError, match="visit_sectors 8, got 0 visit values"):
        make_observation(ranges, pose, goal, 7.0, encoding=MEMORY)


def memory_sim_config() -> SimConfig:
    return replace(SimConfig(), observation=MEMORY)


def test_the_simulator_keeps_a_trail_per_robot_and_clears_it_at_an_episode_start() -> None:
    cfg = memory_sim_config()
    sim = NavSim("map1", num_robots=3, config=cfg, max_steps=200)
    obs = sim.reset(seed=4)
    assert obs.shape == (3, 83) and sim.obs_size == 83
    assert not obs[:, 72:80].any()  # a fresh trail: one crumb, where the robot stands
    for _ in range(30):
        r = sim.step(np.zeros(3, dtype=np.int64))  # forward
        if r.terminated.any() or r.truncated.any():
            sim.reset_done()
    assert sim.visits.count.max() > 1
    assert sim.obs[:, 72:80].max() > 0.0 and sim.obs[:, 72:80].max() <= 1.0
    # robot 1 of this simulator behaves as robot 0 of a one-robot simulator seeded 4 + 1
    one = NavSim("map1", num_robots=1, config=cfg, max_steps=200)
    one.reset(seed=5)
    three = NavSim("map1", num_robots=3, config=cfg, max_steps=200)
    three.reset(seed=4)
    compared = 0
    for t in range(40):
        action = 0 if t % 3 else 1  # forward twice, then a turn
        a = one.step(np.array([action]))
        b = three.step(np.array([action] * 3))
        np.testing.assert_array_equal(a.obs[0], b.obs[1])
        compared += 1
        if a.terminated[0] or a.truncated[0] or b.terminated.any() or b.truncated.any():
            break
    assert compared >= 5
    three.set_goal(1, 0.0, 0.0)
    assert three.visits.count[1] == 1 and not three.obs[1, 72:80].any()


def test_the_navigator_makes_the_simulators_observation_with_the_memory(tmp_path) -> None:
    """One path: a Navigator fed the simulator's own scans and poses reads what the
    simulator's robot reads, visit values included; a new goal clears the trail."""
    cfg = memory_sim_config()
    model = tmp_path / "memory.pt"
    save_random_policy(model, cfg)
    nav = Navigator(load_policy(model))
    assert nav.policy.obs_size == 83
    sim = NavSim("map1", num_robots=1, config=cfg, max_steps=200)
    obs = sim.reset(seed=7)
    laser = cfg.laser
    angle_min = -math.radians(laser.fov_deg) / 2
    inc = math.radians(laser.fov_deg) / (laser.num_beams - 1)
    seen_memory = False
    for t in range(40):
        got = nav.observation(sim.ranges[0], angle_min, inc, 0.0, laser.max_range, sim.pose[0], sim.goal[0])
        np.testing.assert_allclose(got, obs[0], atol=1e-6)
        seen_memory |= bool(got[72:80].any())
        nav.policy.act(got)
        r = sim.step(np.array([0 if t % 4 else 1]))  # mostly forward: a trail
        if r.terminated[0] or r.truncated[0]:
            break
        obs = r.obs
    assert seen_memory
    nav.step(sim.ranges[0], angle_min, inc, 0.0, laser.max_range, sim.pose[0], (0.0, 0.0))
    nav.step(sim.ranges[0], angle_min, inc, 0.0, laser.max_range, sim.pose[0], (1.0, 0.0))  # new goal
    assert nav.visits.count[0] == 1


def test_a_checkpoint_carries_the_memory_and_a_mismatch_is_refused(tmp_path) -> None:
    cfg = memory_sim_config()
    model = tmp_path / "memory.pt"
    save_random_policy(model, cfg)
    data = load_checkpoint(model)
    assert data["network"]["visit_features"] == 8 and data["obs_size"] == 83
    assert data["train_config_obj"].sim.observation.visit_sectors == 8
    raw = torch.load(model, weights_only=True)
    raw["network"]["visit_features"] = 0
    raw["obs_size"] = 75
    torch.save(raw, tmp_path / "bad.pt")
    with pytest.raises(CheckpointError, match="network reads 0 visit values, its simulator config has "
                       "observation.visit_sectors 8"):  # fmt: skip
        load_checkpoint(tmp_path / "bad.pt")


def test_the_onnx_export_reads_the_memory(tmp_path) -> None:
    pytest.importorskip("onnxruntime")
    from curinav_ros.learning.export import export_onnx

    cfg = memory_sim_config()
    model = tmp_path / "memory.pt"
    save_random_policy(model, cfg)
    onnx_path = tmp_path / "memory.onnx"
    export_onnx(model, onnx_path)
    torch_policy, onnx_policy = load_policy(model), load_policy(onnx_path)
    assert onnx_policy.obs_size == torch_policy.obs_size == 83
    obs = np.random.default_rng(0).uniform(0, 1, 83).astype(np.float32)
    for _ in range(3):
        torch_policy.act(obs)
        onnx_policy.act(obs)
        np.testing.assert_allclose(onnx_policy.last_probs, torch_policy.last_probs, atol=1e-5)


def test_bad_memory_settings_name_the_field() -> None:
    for field, value in (("visit_sectors", -1), ("visit_radius_m", 0.0), ("visit_spacing_m", 3.0),
                         ("visit_saturation", 0.0), ("visit_capacity", 0)):  # fmt: skip
        with pytest.raises(ConfigError, match=f"observation.{field} must be"):
            SimConfig.from_dict({"observation": {field: value}}, "cfg.yaml")
    with pytest.raises(ConfigError, match="'zscore' has statistics for the laser and the goal only"):
        TrainConfig.from_dict({"sim": {"observation": {"visit_sectors": 8}},
                               "network": {"input_normalization": "zscore"}}).validate()  # fmt: skip


def test_a_short_training_run_trains_with_the_memory_and_saves_it(tmp_path) -> None:
    from test_training import small_config, write_box_map

    from curinav_ros.learning.train.trainer import Trainer

    cfg = small_config(write_box_map(tmp_path), steps=600, eval_interval_env_steps=300, eval_episodes=2)
    cfg = replace(cfg, sim=replace(cfg.sim, observation=MEMORY), run=replace(cfg.run, workers=1))
    out = tmp_path / "run"
    assert Trainer(cfg, out).run(progress=False) == 0
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["counters"]["env_steps"] >= 600 and data["counters"]["updates"] >= 1
    assert data["network"]["visit_features"] == 8
    policy = load_policy(out / "best.pt")
    assert policy.obs_size == 83


def test_the_candidate_config_builds_a_network_that_reads_the_memory() -> None:
    from curinav_ros.model.config import load_train_config
    from curinav_ros.model.networks import ActorCritic
    from curinav_ros.model.specs import model_specs

    config = load_train_config("generalist_lstm64_visits_icm_entropy")
    config.validate("test")
    assert config.variant == "generalist_lstm64_visits_icm_entropy"
    spec, _ = model_specs(config)
    assert (spec.visit_features, spec.lstm_cells) == (8, 64)
    model = ActorCritic(spec)
    assert model.lstm.input_size == spec.fc2 + 8 + 3
    logits, value, _ = model(torch.zeros(2, observation_size(72, 8)), model.initial_state(2))
    assert logits.shape == (2, 3) and value.shape == (2,)
