"""`curinav evaluate` for generalization: the held-out suite (stored maps reproduce from the
manifest, seeds reserved), --maps heldout, --goal-distance (and its error), --max-steps N|auto,
--sensor lds01, success by distance band, progress on stderr."""

from __future__ import annotations

import json
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from curinav_ros.cli.main import main
from curinav_ros.core.config import SENSOR_PRESETS, ConfigError, RandomizationConfig, SimConfig
from curinav_ros.core.floorplan import generate_floorplan
from curinav_ros.core.maps import load_map, save_map
from curinav_ros.core.mapstream import HELDOUT_SEED_MIN, parse_map_entry
from curinav_ros.core.task import EpisodeSampler, geodesic_distance
from curinav_ros.learning.eval import heldout
from curinav_ros.learning.eval.report import evaluate_checkpoint, evaluation_config
from curinav_ros.model.checkpoint import save_random_policy
from curinav_ros.runtime.torch_policy import default_model_path

FAMILIES = heldout.SUITE_FAMILIES  # the suite's generator families


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    """Batches of a few robots: one thread is faster, and immune to a busy machine's contention."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("ckpt") / "random.pt"
    save_random_policy(path, seed=3)
    return path


def test_suite_layout_and_reserved_seeds() -> None:
    doc = heldout.read_manifest()
    maps = doc["maps"]
    assert len(maps) == 30
    assert sorted({m["family"] for m in maps}) == sorted(FAMILIES)
    for family in FAMILIES:
        assert sum(m["family"] == family for m in maps) == 10
    for m in maps:
        assert m["seed"] >= HELDOUT_SEED_MIN
        assert 8.0 <= m["width"] <= 20.0 and 8.0 <= m["height"] <= 20.0
        episodes = heldout.read_episodes(m["name"])
        assert len(episodes) == m["episodes"] == 100
    # the manifest is what the suite config draws (the suite is not hand-edited)
    assert [m["name"] for m in maps] == [s.name for s in heldout.suite_maps()]


def test_training_specs_cannot_draw_heldout_seeds() -> None:
    spec = {"family": "rooms", "width": 10, "height": 8}
    parse_map_entry({**spec, "seeds": [0, HELDOUT_SEED_MIN - 1]}, "run.maps[0]")
    with pytest.raises(ConfigError, match=r"run.maps\[0\].seeds: .*reserved for the held-out"):
        parse_map_entry({**spec, "seeds": [0, HELDOUT_SEED_MIN]}, "run.maps[0]")


@pytest.mark.parametrize("family", FAMILIES)
def test_stored_maps_regenerate_from_the_manifest(family: str) -> None:
    """Generator drift is caught: the family's first stored map is what its manifest entry
    generates, cell for cell, with the recorded digest. All 30: `make heldout-check`
    (`curinav map heldout --check`), or CURINAV_FULL_HELDOUT=1 here."""
    entries = [e for e in heldout.read_manifest()["maps"] if e["family"] == family]
    assert len(entries) == 10, family
    for entry in entries if os.environ.get("CURINAV_FULL_HELDOUT") == "1" else entries[:1]:
        spec = heldout.HeldoutMap(**{k: entry[k] for k in heldout.HeldoutMap.__dataclass_fields__})
        fresh = spec.generate()
        stored = load_map(heldout.map_path(spec.name))
        assert np.array_equal(fresh.occupied, stored.occupied), spec.name
        assert heldout.grid_digest(fresh) == entry["digest"], spec.name


def test_map_heldout_check_command_passes_a_true_suite_and_names_a_changed_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`curinav map heldout --check` (README) on a copy of the suite cut to one map per family:
    exit 0; one stored cell changed: exit 1, naming that map."""
    import shutil

    doc = heldout.read_manifest()
    first = {}
    for entry in doc["maps"]:
        first.setdefault(entry["family"], entry)
    suite = tmp_path / "heldout"
    suite.mkdir()
    (suite / "manifest.json").write_text(json.dumps({**doc, "maps": list(first.values())}))
    for entry in first.values():
        for ext in (".yaml", ".pgm"):
            shutil.copy(heldout.suite_dir() / f"{entry['name']}{ext}", suite)
    assert main(["map", "heldout", "--check", "--out-dir", str(suite)]) == 0
    assert "every map regenerates bit for bit from the manifest" in capsys.readouterr().out
    victim = first[FAMILIES[1]]["name"]
    pgm = suite / f"{victim}.pgm"
    data = bytearray(pgm.read_bytes())
    data[-1] = 0 if data[-1] else 254  # one cell: free <-> occupied
    pgm.write_bytes(bytes(data))
    assert main(["map", "heldout", "--check", "--out-dir", str(suite)]) == 1
    assert f"regenerated maps differ from the stored ones: {victim}" in capsys.readouterr().out


def test_stored_episodes_are_the_seeded_draw_with_their_geodesics() -> None:
    sim = SimConfig()
    for name in ("rooms_00", "hall_05", "angled_09"):
        grid = load_map(heldout.map_path(name))
        sampler = EpisodeSampler(grid, sim.robot, sim.task)
        rng = np.random.default_rng(heldout.read_manifest()["episode_seed"])
        stored = heldout.read_episodes(name)
        for ep in stored[:5]:
            drawn = sampler.sample(rng)
            assert (drawn.x, drawn.y, drawn.goal_x, drawn.goal_y) == (ep.x, ep.y, ep.goal_x, ep.goal_y)
            geo = geodesic_distance(sampler.clear, grid, ep.x, ep.y, ep.goal_x, ep.goal_y)
            assert geo == ep.geodesic


def run_eval(checkpoint: Path, tmp_path: Path, *args: str) -> dict:
    assert main(["evaluate", "--model", str(checkpoint), "--out", str(tmp_path), *args]) == 0
    return json.loads((tmp_path / "random_eval.json").read_text())


def test_maps_heldout_evaluates_the_whole_suite_with_summaries_and_bands(checkpoint, tmp_path, capsys):
    doc = run_eval(checkpoint, tmp_path, "--maps", "heldout", "--episodes", "1", "--max-steps", "5")
    names = [row["map"] for row in doc["maps"]]
    assert names[:30] == [f"heldout/{m.name}" for m in heldout.suite_maps()]
    assert names[30:] == [f"heldout/{f}* (10 maps)" for f in FAMILIES] + ["heldout (30 maps)"]
    assert doc["maps"][-1]["episodes"] == 30
    bands = [b for b in doc["distance_bands"] if b["map"] == "heldout (30 maps)"]
    assert [b["band"] for b in bands] == ["0-3", "3-7", "7-15", ">= 15"]
    assert sum(b["episodes"] for b in bands) == 30
    err = capsys.readouterr().err
    assert "evaluate: map 30/30 heldout/angled_09: 1/1 episodes ended" in err


def test_goal_distance_draws_episodes_in_the_range(checkpoint, tmp_path):
    doc = run_eval(checkpoint, tmp_path, "--maps", "map1", "--episodes", "6", "--goal-distance", "2:4")
    assert doc["goal_distance_m"] == [2.0, 4.0]
    report = evaluate_checkpoint(checkpoint, ["map1"], episodes=6, goal_distance=(2.0, 4.0))
    geo = report.results[0].geodesic
    assert ((geo > 1.8) & (geo < 4.2)).all(), geo  # the exact A* distance of a range draw
    assert report.rows[0]["episodes"] == 6


def test_goal_distance_the_map_cannot_hold_fails_at_once_naming_map_and_range(checkpoint, tmp_path, capsys):
    args = ["--maps", "map2", "map1", "--episodes", "300", "--goal-distance", "30:40"]
    assert main(["evaluate", "--model", str(checkpoint), "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err  # no map was evaluated first (no progress lines)
    assert "--goal-distance 30:40" in err[0] and "map 'map2'" in err[0] and "[30, 40] m" in err[0]
    assert not list(tmp_path.glob("*_eval.*"))


@pytest.mark.parametrize("text", ["5", "4:2", "a:b", "-1:3"])
def test_bad_goal_distance_is_named(checkpoint, tmp_path, capsys, text):
    assert main(["evaluate", "--model", str(checkpoint), "--maps", "map1", f"--goal-distance={text}"]) == 2
    assert "--goal-distance" in capsys.readouterr().err


def test_max_steps_n_caps_every_episode(checkpoint, tmp_path):
    doc = run_eval(checkpoint, tmp_path, "--maps", "map3", "--episodes", "8", "--max-steps", "25")
    assert doc["max_steps"] == 25 and "step_cap_per_geodesic" not in doc
    report = evaluate_checkpoint(checkpoint, ["map3"], episodes=8, max_steps=25)
    res = report.results[0]
    assert res.steps.max() <= 25 and (res.steps[res.timeout] == 25).all()


def test_max_steps_auto_scales_with_the_geodesic(checkpoint):
    name = "heldout/hall_02"  # 18.5 x 15.5 m
    report = evaluate_checkpoint(checkpoint, [name], episodes=4, goal_distance=(9.0, 12.0), max_steps="auto")
    assert report.step_cap_per_geodesic == 3.0 and "ceil(3 x geodesic" in report.markdown()
    res = report.results[0]
    caps = np.maximum(400, np.ceil(3.0 * res.geodesic / 0.06))
    assert (caps > 400).all()
    assert (res.steps <= caps).all() and (res.steps[res.timeout] == caps[res.timeout]).all()
    assert res.timeout.any()  # a random policy does not reach 9-12 m goals


@pytest.mark.parametrize("text", ["0", "-3", "many"])
def test_bad_max_steps_is_named(checkpoint, capsys, text):
    assert main(["evaluate", "--model", str(checkpoint), "--maps", "map1", f"--max-steps={text}"]) == 2
    assert "--max-steps" in capsys.readouterr().err


def test_sensor_lds01_runs_the_scanner_through_the_adapter(checkpoint, tmp_path):
    sim = evaluation_config(SimConfig(), sensor="lds01")
    assert sim.randomization == SENSOR_PRESETS["lds01"] and sim.laser == SimConfig().laser
    doc = run_eval(checkpoint, tmp_path, "--maps", "map1", "--episodes", "5", "--sensor", "lds01")
    assert doc["sensor"] == "lds01"
    a = evaluate_checkpoint(checkpoint, ["map1"], episodes=5, sensor="lds01")
    b = evaluate_checkpoint(checkpoint, ["map1"], episodes=5, sensor="lds01")
    ra, rb = a.results[0], b.results[0]  # the scanner's noise is seeded: the same run every time
    assert np.array_equal(ra.steps, rb.steps) and np.array_equal(ra.total_reward, rb.total_reward)
    # the bundled policy acts on what it sees: the scanner changes its paths
    bundled = default_model_path()
    nominal = evaluate_checkpoint(bundled, ["map1"], episodes=3).results[0]
    lds01 = evaluate_checkpoint(bundled, ["map1"], episodes=3, sensor="lds01").results[0]
    assert not np.array_equal(nominal.path_length, lds01.path_length)
    assert "simulated scanner `lds01`" in a.markdown()


def test_a_scanner_of_the_callers_own_is_evaluated_under_its_label(checkpoint):
    """What tools/lds01_ablation.py does: a RandomizationConfig that is no preset, named in the report,
    and the presets left as they were."""
    own = replace(SENSOR_PRESETS["lds01"], drop_rate=(0.0, 0.0))
    assert evaluation_config(SimConfig(), sensor="mine", sensor_config=own).randomization == own
    presets = dict(SENSOR_PRESETS)
    rep = evaluate_checkpoint(checkpoint, ["map1"], episodes=3, sensor="mine", sensor_config=own)
    assert rep.sensor == "mine" and "simulated scanner `mine`" in rep.markdown()
    assert SENSOR_PRESETS == presets
    with pytest.raises(ValueError, match="label"):
        evaluate_checkpoint(checkpoint, ["map1"], episodes=3, sensor_config=own)


def test_unknown_sensor_is_named(checkpoint, capsys):
    # refused by the argument parser (exit status 2), before a model or map is read
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--model", str(checkpoint), "--maps", "map1", "--sensor", "lds99"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "--sensor" in err and "lds99" in err and "lds01" in err


def test_defaults_keep_the_papers_protocol() -> None:
    """No option: the checkpoint's config (training randomization off) and no extra report keys."""
    assert evaluation_config(SimConfig()) == SimConfig()
    trained = replace(SimConfig(), randomization=RandomizationConfig(enabled=True))
    assert evaluation_config(trained) == SimConfig()


def test_large_map_reports_success_by_distance_band(checkpoint, tmp_path):
    path, _ = save_map(generate_floorplan("hall", 12.0, 8.0, 0.05, seed=5), tmp_path / "hall12.yaml")
    report = evaluate_checkpoint(checkpoint, [str(path)], episodes=12)
    assert [b["band"] for b in report.bands] == ["0-3", "3-7", "7-15", ">= 15"]
    assert sum(b["episodes"] for b in report.bands) == 12
    ok = report.results[0].success
    total = sum(b["success_pct"] * b["episodes"] / 100 for b in report.bands if b["episodes"])
    assert math.isclose(total, ok.sum())
    assert "Success by geodesic start-goal distance" in report.markdown()
    small = evaluate_checkpoint(checkpoint, ["map1"], episodes=2)
    assert small.bands == [] and "distance_bands" not in small.to_dict()


def test_report_names_a_stream_of_training_maps() -> None:
    from curinav_ros.learning.eval.report import training_maps
    from curinav_ros.model.config import TrainConfig
    from curinav_ros.resources import config_dir

    generalist = TrainConfig.from_yaml(config_dir() / "train" / "generalist_icm_entropy.yaml")
    label = training_maps(generalist, "map1")
    assert label == "a stream of maps (map1, generated rooms, generated hall, generated angled)"
    assert training_maps(TrainConfig(), "map1") == "map1"


@pytest.mark.parametrize(
    "name, family, size, seed, clutter, slam",
    [
        ("halls/hall_30x15", "hall", (30, 15), 1000500, 0.1, False),
        ("halls/hall_40x30", "hall", (40, 30), 1000501, 0.1, True),
        ("validation/rooms", "rooms", (16, 12), 900000, 0.05, False),
        ("validation/hall", "hall", (25, 15), 900001, 0.1, False),
        ("validation/angled", "angled", (16, 12), 900002, 0.05, False),
    ],
)
def test_bundled_halls_and_validation_maps_are_what_the_readme_commands_generate(
    name: str, family: str, size: tuple[int, int], seed: int, clutter: float, slam: bool
) -> None:
    from curinav_ros.core.floorplan import generate_floorplan

    fresh = generate_floorplan(family, *size, seed=seed, clutter=clutter, slam=slam)
    stored = load_map(name)
    assert np.array_equal(fresh.occupied, stored.occupied), name
    assert (stored.resolution, stored.size_m) == (0.05, size)
