"""curinav_ros.runtime: the Navigator (the observation path a caller cannot mix up), the README's
loop run as it is written, a new goal clearing all per-episode state."""

from __future__ import annotations

import contextlib
import io
import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from curinav_ros.core.observation import make_observation
from curinav_ros.core.robots import LaserMount
from curinav_ros.core.scan_adapter import ScanAdapter
from curinav_ros.core.visits import visit_memory
from curinav_ros.core.world import FORWARD, TURN_LEFT, TURN_RIGHT
from curinav_ros.runtime import Navigator, default_model_path

REPO = Path(__file__).resolve().parent.parent
MARKER = "<!-- navigator-example"


def readme_example() -> str:
    text = (REPO / "README.md").read_text()
    after = text[text.index(MARKER):]
    match = re.search(r"```python\n(.*?)```", after, re.S)
    assert match is not None, "the README's navigator example is missing"
    return match.group(1)


@pytest.fixture(scope="module")
def nav() -> Navigator:
    return Navigator.load()


def test_the_readme_example_drives_to_its_goal() -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(readme_example(), "README.md", "exec"), {"__name__": "readme_example"})  # noqa: S102
    assert out.getvalue().startswith("reached at"), out.getvalue()


def test_the_runtime_imports_no_rclpy() -> None:
    code = "import sys, curinav_ros.runtime; assert 'rclpy' not in sys.modules, 'rclpy imported'"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def scan_360(rng: np.random.Generator, n: int = 360) -> tuple[np.ndarray, float, float]:
    r = rng.uniform(0.3, 5.0, n)
    r[rng.integers(0, n, n // 10)] = np.inf
    return r, -math.pi, 2 * math.pi / n


def test_the_observation_uses_the_models_encoding_and_range(nav: Navigator) -> None:
    """The generalist's log goal encoding and 7 m range, not the scanner's range or "linear"."""
    assert nav.sim_config.observation.goal_encoding == "log"
    rng = np.random.default_rng(0)
    ranges, amin, inc = scan_360(rng)
    pose, goal = np.array([1.0, 2.0, 0.3]), np.array([9.0, -4.0])
    obs = nav.observation(ranges, amin, inc, 0.12, 12.0, pose, goal)
    adapter = ScanAdapter(nav.laser)
    adapted = adapter.adapt(ranges, amin, amin + inc * (len(ranges) - 1), inc, 0.12, 12.0).ranges
    encoding = nav.sim_config.observation
    memory = visit_memory(encoding)  # the visit memory's first pose, if the model has one
    trail = None if memory is None else memory.observe(pose)[0]
    want = make_observation(adapted, pose, goal, 7.0, encoding=encoding, visits=trail)
    np.testing.assert_array_equal(obs, want)
    linear = make_observation(adapted, pose, goal, 7.0, encoding=replace(encoding, goal_encoding="linear"),
                              visits=trail)  # fmt: skip
    assert obs[-3] != pytest.approx(linear[-3], abs=1e-3)
    assert nav.laser.max_range == 7.0 and float(obs[:-3].max()) <= 1.0


def test_a_new_goal_clears_the_lstm_and_the_held_beams(nav: Navigator) -> None:
    rng = np.random.default_rng(1)
    ranges, amin, inc = scan_360(rng)
    pose = (0.0, 0.0, 0.0)
    nav.reset()
    nav.step(ranges, amin, inc, 0.12, 12.0, pose, (3.0, 0.0))
    dropped = ranges.copy()
    dropped[170:190] = np.nan  # straight ahead: lost readings, held from the last scan
    nav.step(dropped, amin, inc, 0.12, 12.0, pose, (3.0, 0.0))
    assert nav.last_scan is not None and nav.last_scan.held.any()
    assert any(float(np.abs(s).sum()) > 0 for s in _state(nav))
    nav.step(dropped, amin, inc, 0.12, 12.0, pose, (-2.0, 1.0))  # a new goal
    assert not nav.last_scan.held.any() and nav.last_scan.filled.any()
    # the LSTM state after one step from zero, as a fresh navigator's
    fresh = Navigator.load()
    fresh.step(dropped, amin, inc, 0.12, 12.0, pose, (-2.0, 1.0))
    for a, b in zip(_state(nav), _state(fresh), strict=True):
        np.testing.assert_array_equal(a, b)


def _state(nav: Navigator) -> list[np.ndarray]:
    return [np.asarray(s) for s in nav.policy._state]


def test_velocities_and_arrival(nav: Navigator) -> None:
    robot = nav.sim_config.robot
    assert nav.action_to_twist(FORWARD, 5.0) == pytest.approx((robot.forward_step * 5.0, 0.0))
    assert nav.action_to_twist(TURN_LEFT, 2.0) == pytest.approx((0.0, robot.turn_step * 2.0))
    assert nav.action_to_twist(TURN_RIGHT, 2.0) == pytest.approx((0.0, -robot.turn_step * 2.0))
    with pytest.raises(ValueError, match="action 7"):
        nav.action_to_twist(7, 5.0)
    with pytest.raises(ValueError, match="rate"):
        nav.action_to_twist(FORWARD, 0.0)
    radius = nav.sim_config.task.goal_radius
    assert nav.reached((1.0, 1.0, 0.0), (1.0, 1.0 + radius * 0.99))
    assert not nav.reached((1.0, 1.0, 0.0), (1.0, 1.0 + radius * 1.01))
    assert nav.reached((0.0, 0.0, 0.0), (0.5, 0.0), tolerance=0.6)


def test_a_mounted_laser_is_reprojected() -> None:
    """A laser 0.2 m behind the centre, facing forward: the wall 1 m ahead of the centre is
    1.2 m from the laser; the observation reads it at 1 m as the centre laser's would."""
    centre = Navigator.load()
    behind = Navigator.load(laser_mount=LaserMount(x=-0.2))
    n = 1440
    angles = -math.pi + 2 * math.pi / n * np.arange(n)
    wall = 1.0  # the line x = 1 in base_link
    with np.errstate(divide="ignore"):
        from_centre = np.where(np.cos(angles) > 0, wall / np.cos(angles), np.inf)
        from_laser = np.where(np.cos(angles) > 0, (wall + 0.2) / np.cos(angles), np.inf)
    args = (-math.pi, 2 * math.pi / n, 0.05, 30.0, (0.0, 0.0, 0.0), (3.0, 0.0))
    a = centre.observation(np.minimum(from_centre, 30.0 + 1), *args)
    b = behind.observation(np.minimum(from_laser, 30.0 + 1), *args)
    beams = centre.laser.num_beams
    middle = slice(beams // 2 - 5, beams // 2 + 5)
    np.testing.assert_allclose(a[:beams][middle], b[:beams][middle], atol=0.02 / 7.0)
    later = Navigator.load()  # the same mount set after loading; an all-zero one is the centre
    later.set_laser_mount(LaserMount(x=-0.2))
    np.testing.assert_array_equal(later.observation(np.minimum(from_laser, 30.0 + 1), *args), b)
    later.set_laser_mount(LaserMount())
    assert later.mount is None


def test_load_takes_the_bundled_default_and_a_path(tmp_path: Path) -> None:
    assert Navigator.load().source == str(default_model_path())
    with pytest.raises(ValueError, match="no such checkpoint"):
        Navigator.load(tmp_path / "missing.pt")


def test_a_robot_profile_gives_the_mount_and_the_scanner_convention() -> None:
    nav = Navigator.load(robot="turtlebot3_burger")
    assert nav.mount is not None and nav.mount.x == pytest.approx(-0.032)
    assert nav.adapter.config.below_min_is_obstacle is False  # its stock driver's 0.0 = no return
    given = Navigator.load(robot="turtlebot3_burger", below_min_is_obstacle=True)
    assert given.adapter.config.below_min_is_obstacle is True
