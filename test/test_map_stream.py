"""Training on a stream of maps (issue 7, item 2): the run.maps list, the
deterministic per-worker map sequence, the background preparation, the switch in
the worker, the goal-distance curriculum, and that the default config trains on
run.map exactly as before."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import box, write_map

from curinav_ros.core import NavSim, SimConfig, TaskConfig
from curinav_ros.core.config import ConfigError
from curinav_ros.core.mapstream import (
    GeneratedMaps,
    MapPrefetcher,
    MapStream,
    map_list_to_yaml,
    parse_map_list,
)
from curinav_ros.learning.train.shared import COUNTS, build_shared
from curinav_ros.learning.train.worker import Worker
from curinav_ros.model.config import CurriculumConfig, TrainConfig

SMALL_SPEC = {"family": "rooms", "width": [5.0, 7.0], "height": [4.0, 5.0], "seeds": [0, 50]}


@pytest.fixture
def box_yaml(tmp_path: Path) -> str:
    return str(write_map(tmp_path, box(1.5, 1.2), name="box"))


def test_map_list_mixes_names_paths_and_generator_specs(box_yaml: str) -> None:
    entries = parse_map_list(["map1", box_yaml, SMALL_SPEC, {**SMALL_SPEC, "width": 6}], "run.maps")
    assert entries[:2] == ("map1", box_yaml)
    assert entries[2] == GeneratedMaps("rooms", (5.0, 7.0), (4.0, 5.0), 0.05, (0, 50), (0.0, 0.0), False)
    assert entries[3].width == (6.0, 6.0)
    assert parse_map_list(map_list_to_yaml(entries), "x") == entries
    cfg = TrainConfig.from_dict({"run": {"maps": ["map2", SMALL_SPEC]}})
    back = TrainConfig.from_dict(yaml.safe_load(yaml.safe_dump(cfg.to_dict())))
    assert back == cfg and back.run.maps[1].family == "rooms"
    assert TrainConfig().run.maps == () and TrainConfig().curriculum.enabled is False


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("map1", r"run\.maps: expected a list of maps"),
        ([3], r"run\.maps\[0\]: expected a map name"),
        ([{**SMALL_SPEC, "family": "cave"}], r"run\.maps\[0\]\.family: 'cave'"),
        ([{**SMALL_SPEC, "width": [7, 5]}], r"run\.maps\[0\]\.width: lo 7"),
        ([{**SMALL_SPEC, "width": [1, 5]}], r"run\.maps\[0\]\.width: \[1, 5\] m is outside"),
        ([{**SMALL_SPEC, "seeds": [0.5, 3]}], r"run\.maps\[0\]\.seeds: expected integers"),
        ([{**SMALL_SPEC, "clutter": [0, 9]}], r"run\.maps\[0\]\.clutter"),
        ([{**SMALL_SPEC, "resolution": 0.2}], r"maps\[0\]\.resolution: expected 0\.01-0\.05 m, got 0\.2"),
        ([{"family": "hall", "width": 6}], r"run\.maps\[0\]: a generator spec needs 'height'"),
        ([{**SMALL_SPEC, "colour": 1}], r"run\.maps\[0\]: unknown field\(s\) colour"),
    ],
)
def test_map_list_errors_name_the_field_and_value(value: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        TrainConfig.from_dict({"run": {"maps": value}}, "run.yaml")


def test_config_checks_paths_switch_count_and_curriculum(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"run\.maps\[1\]: unknown map 'nowhere\.yaml'"):
        TrainConfig.from_dict({"run": {"maps": ["map1", "nowhere.yaml"]}}).validate("t.yaml")
    with pytest.raises(ConfigError, match=r"run\.map_switch_episodes has an invalid value 0"):
        TrainConfig.from_dict({"run": {"map_switch_episodes": 0}}).validate("t.yaml")
    needs_range = r"sim\.task\.goal_distance_max \(curriculum\.enabled needs a range\)"
    with pytest.raises(ConfigError, match=needs_range):
        TrainConfig.from_dict({"curriculum": {"enabled": True}}).validate("t.yaml")
    ranged = {"sim": {"task": {"goal_distance_min": 3.0, "goal_distance_max": 9.0}}}
    with pytest.raises(ConfigError, match=r"curriculum\.start_max .* invalid value 2\.0"):
        TrainConfig.from_dict({**ranged, "curriculum": {"enabled": True}}).validate("t.yaml")
    with pytest.raises(ConfigError, match=r"t\.yaml: sim: task\.goal_distance_max"):
        TrainConfig.from_dict({"sim": {"task": {"goal_distance_max": -1.0}}}).validate("t.yaml")
    ok = {**ranged, "curriculum": {"enabled": True, "start_max": 4.0}}
    TrainConfig.from_dict(ok).validate("t.yaml")


def test_stream_is_a_pure_function_of_seed_and_index(box_yaml: str) -> None:
    entries = parse_map_list(["map1", box_yaml, SMALL_SPEC], "m")
    a, b, c = MapStream(entries, 7), MapStream(entries, 7), MapStream(entries, 8)
    seq = [a.choice(k) for k in range(30)]
    assert seq == [b.choice(k) for k in range(30)]
    assert seq != [c.choice(k) for k in range(30)]
    assert {ch.entry for ch in seq} == {0, 1, 2}  # every entry is drawn
    gen = [ch for ch in seq if ch.family is not None]
    for ch in gen:
        assert 5.0 <= ch.width <= 7.0 and 4.0 <= ch.height <= 5.0 and 0 <= ch.seed <= 50
    g = gen[0]
    m1, m2 = a.build(g.index).map, b.build(g.index).map
    np.testing.assert_array_equal(m1.occupied, m2.occupied)
    assert m1.occupied.shape == (round(g.height / 0.05), round(g.width / 0.05))


def test_prefetcher_hands_out_the_stream_in_order() -> None:
    stream = MapStream(parse_map_list([SMALL_SPEC, "map2"], "m"), 3)
    pre = MapPrefetcher(stream, first=0)
    for k in range(3):
        choice, prepared = pre.take()
        assert choice == stream.choice(k)
        np.testing.assert_array_equal(prepared.map.occupied, stream.build(k).map.occupied)
    assert pre.wait_s >= 0.0


def test_set_map_moves_every_robot_and_keeps_their_generators(box_yaml: str) -> None:
    sim = NavSim("map1", 3)
    sim.reset(seed=4)
    obs = sim.set_map(box_yaml)
    assert sim.map.name == "box" and obs.shape == (3, 75) and not sim.done.any()
    assert (sim.pose[:, 0] > 0.1).all() and (sim.pose[:, 0] < 1.6).all()
    # the generators carry on: the same as a simulator that drew one map1 episode first
    ref = NavSim("map1", 1)
    ref.reset(seed=5)
    ref.set_map(box_yaml)
    np.testing.assert_array_equal(sim.pose[1], ref.pose[0])
    sim.step([0, 1, 2])


def _config(tmp_path: Path, **run: object) -> TrainConfig:
    base = TrainConfig.from_dict(
        {
            "a3c": {"rollout_steps": 20, "lr": 1e-3},
            "run": {"workers": 1, "robots_per_worker": 4, **run},
            "sim": {"task": {"max_steps_train": 30}},
        }
    )
    base.validate()
    return base


def test_worker_switches_maps_every_n_episodes_deterministically(tmp_path: Path, box_yaml: str) -> None:
    cfg = _config(tmp_path, maps=[SMALL_SPEC, box_yaml], map_switch_episodes=4)

    def labels(seed: int) -> list[str]:
        shared = build_shared(cfg)
        worker = Worker(0, cfg, shared, seed=seed)
        seen = [worker.map_label]
        for _ in range(12):
            worker.train_once()
            if worker.map_index == len(seen):  # one switch at most per iteration
                seen.append(worker.map_label)
        row = dict(zip(COUNTS, shared.counts[0].tolist(), strict=True))
        assert row["map_switches"] == worker.map_index >= 2
        assert row["map_switch_s"] >= row["map_wait_s"] >= 0.0
        assert worker.episodes_on_map < 4 + 4 * cfg.a3c.rollout_steps
        return seen

    first = labels(11)
    stream = MapStream(cfg.run.maps, 11)
    assert first == [stream.choice(k).label for k in range(len(first))]
    assert labels(11)[:3] == first[:3]


def test_worker_without_prefetch_builds_on_the_spot(tmp_path: Path) -> None:
    cfg = _config(tmp_path, maps=["map1", "map2"], map_switch_episodes=1, map_prefetch=False)
    worker = Worker(0, cfg, build_shared(cfg), seed=2)
    assert worker.prefetch is None
    for _ in range(3):
        worker.train_once()
    assert worker.map_index >= 2 and worker.sim.map.name == MapStream(cfg.run.maps, 2).choice(
        worker.map_index
    ).label


def test_default_worker_trains_on_run_map_as_before(tmp_path: Path) -> None:
    cfg = _config(tmp_path)
    worker = Worker(0, cfg, build_shared(cfg), seed=5)
    assert worker.maps is None and worker.prefetch is None and worker.curriculum_max == 0.0
    ref = NavSim("map1", 4, cfg.sim)
    np.testing.assert_array_equal(worker.obs.numpy(), ref.reset(seed=5))
    assert worker.sim.sampler.goal_distance_range == (0.0, 0.0)
    worker.train_once()
    assert not worker.switch_map_if_due()


def test_curriculum_widens_the_goal_range_as_success_rises(tmp_path: Path) -> None:
    cfg = _config(tmp_path)
    cfg = replace(
        cfg,
        sim=replace(cfg.sim, task=replace(cfg.sim.task, goal_distance_min=0.5, goal_distance_max=4.0)),
        curriculum=CurriculumConfig(enabled=True, start_max=1.5, step=1.0, success=0.5, window_episodes=10),
    )
    cfg.validate()
    worker = Worker(0, cfg, build_shared(cfg), seed=1)
    assert worker.sim.sampler.goal_distance_range == (0.5, 1.5)
    worker._curriculum(10, 4)  # 40 % < 50 %: stays
    assert worker.curriculum_max == 1.5
    worker._curriculum(6, 6)
    worker._curriculum(4, 0)  # 60 % over the window of 10
    assert worker.curriculum_max == 2.5 and worker.sim.sampler.goal_distance_range == (0.5, 2.5)
    for _ in range(3):
        worker._curriculum(10, 10)
    assert worker.curriculum_max == 4.0  # capped at sim.task.goal_distance_max
    worker.train_once()
    assert np.nanmax(worker.sim.geodesic) <= 4.0 or np.isnan(worker.sim.geodesic).all()


def test_a_resumed_run_goes_on_from_its_curriculum(tmp_path: Path) -> None:
    """Each widening is counted; the checkpoint keeps the mean upper end of the
    workers' goal ranges; a resumed run's workers start there (not at
    curriculum.start_max), and progress.csv shows it."""
    from curinav_ros.learning.train.trainer import Trainer

    cfg = _config(tmp_path, workers=2)
    cfg = replace(
        cfg,
        sim=replace(cfg.sim, task=replace(cfg.sim.task, goal_distance_min=0.5, goal_distance_max=6.0)),
        curriculum=CurriculumConfig(enabled=True, start_max=1.5, step=1.0, success=0.5, window_episodes=10),
    )
    cfg.validate()
    trainer = Trainer(cfg, tmp_path / "run")
    assert trainer.worker_config.curriculum.start_max == 1.5
    worker = Worker(0, trainer.worker_config, trainer.shared, seed=1)
    worker._curriculum(10, 10)
    worker._curriculum(10, 10)  # worker 0 at 3.5 m
    Worker(1, trainer.worker_config, trainer.shared, seed=2)._curriculum(10, 10)  # worker 1 at 2.5 m
    trainer._update_counters(0.0, 0.0)
    assert trainer.counters["curriculum_max"] == 3.0
    trainer.out.mkdir()
    trainer._save()
    resumed = Trainer.resume(tmp_path / "run")
    assert resumed.worker_config.curriculum.start_max == 3.0
    assert resumed.config.curriculum.start_max == 1.5  # the run's own config is unchanged
    worker = Worker(0, resumed.worker_config, resumed.shared, seed=3)
    assert worker.sim.sampler.goal_distance_range == (0.5, 3.0)
    summary = {"reward_mean": 0.0, "steps_mean": 0.0, "success_pct": 0.0, "spl_pct": 0.0}
    resumed.on_evaluation(0, 0, summary, resumed.shared.actor_critic.state_dict(), progress=False)
    row = (tmp_path / "run" / "progress.csv").read_text().splitlines()
    header, values = row[0].split(","), row[1].split(",")
    assert float(values[header.index("goal_range_max")]) == 3.0


def test_a_switch_keeps_the_curriculum_range(tmp_path: Path) -> None:
    cfg = _config(tmp_path, maps=["map1", "map3"], map_switch_episodes=2)
    cfg = replace(
        cfg,
        sim=replace(
            cfg.sim, task=TaskConfig(goal_distance_min=0.5, goal_distance_max=3.0, max_steps_train=30)
        ),
        curriculum=CurriculumConfig(enabled=True, start_max=1.0),
    )
    worker = Worker(0, cfg, build_shared(cfg), seed=1)
    for _ in range(4):
        worker.train_once()
    assert worker.map_index >= 1 and worker.sim.sampler.goal_distance_range == (0.5, 1.0)
    assert SimConfig() == TrainConfig().sim


def test_validation_maps_split_the_evaluators_episodes(box_yaml: str) -> None:
    """run.validation_maps: bundled names (also FOLDER/NAME under maps/) and YAML paths,
    run.eval_episodes split over them in order; empty = run.map alone."""
    from curinav_ros.core.maps import MapError, resolve_map_path
    from curinav_ros.learning.train.trainer import validation_sets
    from curinav_ros.resources import maps_dir

    assert resolve_map_path("validation/hall") == maps_dir() / "validation" / "hall.yaml"
    for bad in ("../maps/map1", "validation/nowhere", "/validation/hall"):
        with pytest.raises(MapError, match="unknown map"):
            resolve_map_path(bad)
    cfg = TrainConfig.from_dict(
        {"run": {"eval_episodes": 7, "validation_maps": [box_yaml, "validation/rooms", "map1"]}}
    )
    cfg.validate("t.yaml")
    sets = validation_sets(cfg)
    assert [(m, len(e)) for m, e in sets] == [(box_yaml, 3), ("validation/rooms", 2), ("map1", 2)]
    box_map = NavSim(box_yaml).map
    (ox, oy), (w, h) = box_map.origin, box_map.size_m
    assert all(ox < e.x < ox + w and oy < e.y < oy + h for e in sets[0][1])  # drawn on their own map
    assert [(m, len(e)) for m, e in validation_sets(TrainConfig())] == [("map1", 100)]
    with pytest.raises(ConfigError, match=r"run\.validation_maps\[1\]: unknown map 'nowhere'"):
        TrainConfig.from_dict({"run": {"validation_maps": ["map1", "nowhere"]}}).validate("t.yaml")
    with pytest.raises(ConfigError, match=r"run\.validation_maps: expected a list of map names"):
        TrainConfig.from_dict({"run": {"validation_maps": "map1"}})
    with pytest.raises(ConfigError, match=r"run\.eval_episodes \(at least one per validation map, 2\)"):
        TrainConfig.from_dict({"run": {"eval_episodes": 1, "validation_maps": ["map1", "map2"]}}).validate()
