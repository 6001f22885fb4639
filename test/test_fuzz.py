"""Fuzz tests (hypothesis): random LaserScans through the scan adapter and the
observation, random map_server YAML + PGM files through the map loader. Each
input gives a valid result or the documented error (ScanError, MapError),
never another exception."""

import math
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curinav_ros.core.config import LaserConfig
from curinav_ros.core.maps import MapError, load_map
from curinav_ros.core.observation import make_observation
from curinav_ros.core.scan_adapter import ScanAdapter, ScanError

LASER = LaserConfig()
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
readings = st.one_of(
    st.floats(min_value=-1.0, max_value=40.0),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0]),
)


@st.composite
def laser_scans(draw):
    n = draw(st.integers(min_value=0, max_value=1500))
    angle_min = draw(st.one_of(st.floats(min_value=-7.0, max_value=7.0), floats))
    increment = draw(st.one_of(st.floats(min_value=-0.1, max_value=0.1), floats))
    angle_max = draw(
        st.one_of(
            st.just(angle_min + increment * max(n - 1, 0) if math.isfinite(angle_min * increment) else 0.0),
            floats,
        )
    )
    ranges = draw(st.lists(readings, min_size=n, max_size=n))
    range_min = draw(st.one_of(st.floats(min_value=0.0, max_value=1.0), floats))
    range_max = draw(st.one_of(st.floats(min_value=0.1, max_value=60.0), floats))
    return np.array(ranges, dtype=np.float64), angle_min, angle_max, increment, range_min, range_max


@FUZZ
@given(scans=st.lists(laser_scans(), min_size=1, max_size=3))
def test_random_laser_scans_give_a_valid_observation_or_a_scan_error(scans):
    adapter = ScanAdapter(LASER)  # one adapter over several scans: its held values too
    for ranges, a_min, a_max, inc, r_min, r_max in scans:
        try:
            out = adapter.adapt(ranges, a_min, a_max, inc, r_min, r_max)
        except ScanError as exc:
            assert str(exc)
            continue
        assert out.ranges.shape == (LASER.num_beams,)
        assert np.all(np.isfinite(out.ranges))
        assert np.all((out.ranges >= 0.0) & (out.ranges <= LASER.max_range))
        obs = make_observation(out.ranges, np.array([0.5, -0.2, 0.3]), np.array([2.0, 1.0]), LASER.max_range)
        assert obs.shape == (LASER.num_beams + 3,) and np.all(np.isfinite(obs))
        assert np.all((obs[: LASER.num_beams] >= 0.0) & (obs[: LASER.num_beams] <= 1.0))


yaml_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-5, max_value=5),
    floats,
    st.text(max_size=8),
    st.lists(st.one_of(floats, st.integers(-3, 3), st.text(max_size=3)), max_size=4),
)


@st.composite
def map_files(draw):
    """A valid map_server YAML + PGM with up to three fields, the image or the
    whole YAML spoiled (often none: the loader's good path is fuzzed too)."""
    doc = {
        "image": "m.pgm",
        "resolution": draw(st.floats(min_value=0.001, max_value=0.2)),
        "origin": [draw(st.floats(-50, 50)), draw(st.floats(-50, 50)), 0.0],
        "negate": draw(st.sampled_from([0, 1])),
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    if draw(st.booleans()):
        doc["mode"] = draw(st.sampled_from(["trinary", "scale", "raw"]))
    for key in draw(st.lists(st.sampled_from(sorted(doc)), max_size=3)):
        if draw(st.booleans()):
            doc.pop(key, None)  # a missing field
        else:
            doc[key] = draw(yaml_values)  # a wrong value
    w = draw(st.integers(min_value=1, max_value=40))
    h = draw(st.integers(min_value=1, max_value=40))
    pixels = draw(st.binary(min_size=w * h, max_size=w * h))
    header = f"P5\n{w} {h}\n255\n".encode()
    image = draw(
        st.sampled_from(
            [
                header + pixels,  # a valid PGM (the YAML decides what its pixels mean)
                header + pixels,
                header + pixels[: len(pixels) // 2],  # truncated
                pixels[:64],  # garbage
            ]
        )
    )
    text = yaml.safe_dump(doc) if draw(st.integers(0, 5)) else draw(st.text(max_size=40))
    return text, image


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(files=map_files())
def test_random_map_files_load_or_give_a_map_error(files):
    text, image = files
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.yaml"
        path.write_text(text)
        (Path(folder) / "m.pgm").write_bytes(image)
        try:
            grid = load_map(path)
        except MapError as exc:
            assert str(exc)
            return
        assert grid.resolution > 0 and np.isfinite(grid.resolution)
        assert grid.occupied.ndim == 2 and grid.occupied.size > 0
        assert grid.occupied.dtype == bool and not grid.occupied.all()


def test_a_subnormal_angle_increment_is_a_scan_error():
    """Found by the fuzz test: span / increment overflowed int() (OverflowError)."""
    adapter = ScanAdapter(LASER)
    try:
        adapter.adapt(np.array([0.0, 1.0]), -2.0, 0.0, 1.1125369292536007e-308, 0.0, 1.0)
    except ScanError as exc:
        assert "describe" in str(exc)
    else:
        raise AssertionError("no ScanError")


@st.composite
def valid_laser_scans(draw):
    """Scans a driver could send: consistent angles that cover the model's field of view
    (either direction), 0 <= range_min < range_max, finite readings or +inf (nothing in range)."""
    inc = draw(st.floats(min_value=0.004, max_value=0.05))
    angle_min = draw(st.floats(min_value=-math.pi, max_value=-math.pi / 2 - 0.02))
    n = int(math.ceil((math.pi / 2 + 0.02 - angle_min) / inc)) + 1 + draw(st.integers(0, 30))
    angle_max = angle_min + inc * (n - 1)
    range_min = draw(st.floats(min_value=0.0, max_value=0.3))
    range_max = draw(st.floats(min_value=1.0, max_value=40.0))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))  # the readings: cheap to draw
    ranges = rng.uniform(range_min, range_max, n)
    ranges[rng.random(n) < draw(st.floats(0.0, 0.9))] = math.inf
    ranges[rng.random(n) < 0.05] = range_min  # the edges of the valid interval too
    ranges[0] = ranges[n // 2] = ranges[-1] = range_max / 2  # some readings are in range
    if draw(st.booleans()):  # a scanner that turns the other way
        return ranges[::-1].copy(), angle_max, angle_min, -inc, range_min, range_max
    return ranges, angle_min, angle_max, inc, range_min, range_max


@FUZZ
@given(scan=valid_laser_scans())
def test_valid_laser_scans_are_accepted(scan):
    """The other side of the fuzz test above: an adapter that raised ScanError for every scan
    would pass it; every valid scan must give an observation."""
    ranges, a_min, a_max, inc, r_min, r_max = scan
    out = ScanAdapter(LASER).adapt(ranges, a_min, a_max, inc, r_min, r_max)
    assert out.ranges.shape == (LASER.num_beams,) and np.all(np.isfinite(out.ranges))
    assert np.all((out.ranges >= 0.0) & (out.ranges <= LASER.max_range))


@st.composite
def valid_map_files(draw):
    """A map_server YAML + binary PGM with every field right and some free pixels."""
    w = draw(st.integers(min_value=1, max_value=40))
    h = draw(st.integers(min_value=1, max_value=40))
    occupied = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    occupied.flat[draw(st.integers(0, w * h - 1))] = False  # at least one free cell
    doc = {
        "image": "m.pgm",
        "resolution": draw(st.floats(min_value=0.001, max_value=0.2)),
        "origin": [draw(st.floats(-50, 50)), draw(st.floats(-50, 50)), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": draw(st.sampled_from(["trinary", "scale"])),
    }
    pixels = np.where(occupied, 0, 254).astype(np.uint8)  # image row 0 is the top
    return yaml.safe_dump(doc), f"P5\n{w} {h}\n255\n".encode() + pixels.tobytes(), occupied, doc


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(files=valid_map_files())
def test_valid_map_files_load_with_their_cells(files):
    """A loader that raised MapError for everything would pass the fuzz test above: valid
    files must load, with the image's cells (flipped: row 0 of the grid is the bottom)."""
    text, image, occupied, doc = files
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.yaml"
        path.write_text(text)
        (Path(folder) / "m.pgm").write_bytes(image)
        grid = load_map(path)
    assert grid.resolution == doc["resolution"]
    np.testing.assert_array_equal(grid.occupied, occupied[::-1])
