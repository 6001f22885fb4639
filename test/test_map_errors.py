"""Bad input fails early with a message naming the file, the field and the value."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import box, write_map

from curinav_ros.core import MapError, NavSim, load_map


def esc(path) -> str:
    return re.escape(str(path))


@pytest.fixture
def good(tmp_path):
    """A valid map; tests then break one thing about it."""
    return write_map(tmp_path, box(1.0, 1.0), name="good")


def test_good_map_loads(good):
    grid = load_map(good)
    assert grid.resolution == 0.01 and grid.width == 120 and grid.height == 120
    assert grid.name == "good" and grid.source == str(good)


def test_missing_yaml(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(MapError, match=rf"unknown map '{esc(missing)}'.*map1.*no such file"):
        load_map(missing)


def test_unknown_name():
    with pytest.raises(MapError, match=r"unknown map 'map9': not a bundled map \(map1, map2, map3, map4"):
        load_map("map9")


def test_yaml_missing_resolution(good):
    good.write_text(re.sub(r"resolution: .*\n", "", good.read_text()))
    with pytest.raises(MapError, match=rf"{esc(good)}: missing field 'resolution'"):
        load_map(good)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("-0.05", r"field 'resolution' must be > 0, got -0.05"),
        ("0", r"field 'resolution' must be > 0, got 0"),
        ("fine", r"field 'resolution' must be a finite number, got 'fine'"),
        (".nan", r"field 'resolution' must be a finite number, got nan"),
    ],
)
def test_bad_resolution(good, value, message):
    good.write_text(re.sub(r"resolution: .*\n", f"resolution: {value}\n", good.read_text()))
    with pytest.raises(MapError, match=rf"{esc(good)}: {message}"):
        load_map(good)


def test_bad_origin(good):
    good.write_text(re.sub(r"origin: .*\n", "origin: [1.0, 2.0]\n", good.read_text()))
    message = r"field 'origin' must be \[x, y, yaw\], got \[1.0, 2.0\]"
    with pytest.raises(MapError, match=rf"{esc(good)}: {message}"):
        load_map(good)


def test_yaml_not_a_mapping(good):
    good.write_text("- just\n- a list\n")
    with pytest.raises(MapError, match=rf"{esc(good)}: expected a map_server YAML mapping, got list"):
        load_map(good)


def test_missing_pgm(good):
    pgm = good.with_suffix(".pgm")
    pgm.unlink()
    with pytest.raises(MapError, match=rf"{esc(pgm)}: cannot read map image"):
        load_map(good)


def test_truncated_pgm(good):
    pgm = good.with_suffix(".pgm")
    pgm.write_bytes(pgm.read_bytes()[:-500])
    with pytest.raises(MapError, match=rf"{esc(pgm)}: truncated PGM: expected 120x120 pixels, got 13900"):
        load_map(good)


def test_truncated_pgm_header(good):
    pgm = good.with_suffix(".pgm")
    pgm.write_bytes(b"P5\n120 ")
    with pytest.raises(MapError, match=rf"{esc(pgm)}: truncated PGM header"):
        load_map(good)


def test_malformed_pgm_header(good):
    pgm = good.with_suffix(".pgm")
    data = pgm.read_bytes()
    pgm.write_bytes(data.replace(b"120 120", b"120 abc", 1))
    with pytest.raises(MapError, match=rf"{esc(pgm)}: malformed PGM header b'120 abc 255'"):
        load_map(good)


def test_bad_pgm_size(good):
    pgm = good.with_suffix(".pgm")
    pgm.write_bytes(pgm.read_bytes().replace(b"120 120", b"120 0", 1))
    with pytest.raises(MapError, match=rf"{esc(pgm)}: bad PGM size/maxval 120x0"):
        load_map(good)


def test_not_an_image(good):
    pgm = good.with_suffix(".pgm")
    pgm.write_bytes(b"this is not an image at all")
    with pytest.raises(MapError, match=rf"{esc(pgm)}: not a readable map image"):
        load_map(good)


def test_no_free_space(tmp_path):
    yml = write_map(tmp_path, np.ones((50, 50), dtype=bool), name="solid")
    with pytest.raises(MapError, match=r"solid\.pgm: the map has no free space"):
        load_map(yml)
    with pytest.raises(MapError, match="no free space"):
        NavSim(str(yml))


def test_free_space_narrower_than_the_robot(tmp_path):
    # a 0.2 m wide corridor: the 0.10 m disc (+0.02 m margin) fits nowhere
    yml = write_map(tmp_path, box(0.2, 2.0), name="narrow")
    with pytest.raises(MapError, match=rf"{esc(yml)}: no free space wide enough for a robot of radius 0.1 m"):
        NavSim(str(yml))


def test_free_pocket_too_small_for_start_and_goal(tmp_path):
    # a single 0.3 m x 0.3 m pocket: the robot fits, but no start/goal pair >= 0.3 m apart exists
    yml = write_map(tmp_path, box(0.3, 0.3), name="pocket")
    with pytest.raises(MapError, match=rf"{esc(yml)}: no start/goal pair at least 0.3 m apart"):
        NavSim(str(yml)).reset(seed=0)


@pytest.mark.parametrize("action", [3, -1])
def test_action_out_of_range(action):
    sim = NavSim("map1")
    sim.reset(seed=0)
    with pytest.raises(ValueError, match=rf"action {action} of robot 0 is outside 0\.\.2"):
        sim.step([action])


def test_action_wrong_count_or_type():
    sim = NavSim("map1", num_robots=2)
    sim.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected 2 actions, got shape \(3,\)"):
        sim.step([0, 1, 2])
    with pytest.raises(ValueError, match=r"actions must be integers 0\.\.2, got \[0\.5, 1\.0\]"):
        sim.step([0.5, 1.0])


@pytest.mark.parametrize("count", [0, -2])
def test_num_robots_below_one(count):
    with pytest.raises(ValueError, match=rf"num_robots must be an integer >= 1, got {count}"):
        NavSim("map1", num_robots=count)


def test_step_before_reset():
    with pytest.raises(RuntimeError, match=r"robots \[0\] have no running episode"):
        NavSim("map1").step([0])
