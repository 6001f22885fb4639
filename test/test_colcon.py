"""`ros2 run curinav_ros <exe>` finds every executable after a colcon build and after a pip install.

ros2run resolves ``get_package_prefix('curinav_ros')`` through the ament index
and runs ``<prefix>/lib/curinav_ros/<exe>``, which must be an executable file;
these tests resolve the executables exactly that way and start them.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ros_domain

REPO = Path(__file__).resolve().parent.parent
VENV_PREFIX = Path(sys.prefix)
EXECUTABLES = ("sim_node", "policy_node", "trainer")
DOMAIN_ID = str(ros_domain())  # the run's own (conftest)
PY = f"python{sys.version_info.major}.{sys.version_info.minor}"

RESOLVE = """
import os, sys
from ament_index_python.packages import get_package_prefix
prefix = get_package_prefix("curinav_ros")
for exe in sys.argv[1:]:
    path = os.path.join(prefix, "lib", "curinav_ros", exe)
    assert os.path.isfile(path) and os.access(path, os.X_OK), path
    print(path)
"""


def copy_source(dest: Path) -> Path:
    """The working tree's files (tracked + untracked, not ignored) copied to ``dest``."""
    files = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=REPO, check=True, capture_output=True
    ).stdout.split(b"\0")
    for name in files:
        rel = name.decode()
        if rel and (REPO / rel).is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / rel, dest / rel)
    return dest


def ros_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH")}
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=DOMAIN_ID, PYTHONUNBUFFERED="1")
    env.update(extra)
    return env


def start_and_stop(cmd: list[str], env: dict[str, str], ready: str, timeout: float = 60.0) -> str:
    """Run ``cmd`` until it logs ``ready``, then SIGINT it; returns its output (asserts exit 0)."""
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    try:
        assert proc.stdout is not None
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if ready in line:
                proc.send_signal(signal.SIGINT)
                break
        out, _ = proc.communicate(timeout=30)
        lines.append(out)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = "".join(lines)
    assert ready in text, text
    assert proc.returncode == 0, text
    return text


def check_prefix(env: dict[str, str], expected_prefix: Path, shell_prefix: str = "") -> list[str]:
    """Resolve the executables like ros2run; run each with --help; returns their paths."""
    cmd = f"{shell_prefix}{sys.executable} -c '{RESOLVE}' {' '.join(EXECUTABLES)}"
    res = subprocess.run(["bash", "-c", cmd], env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    paths = res.stdout.split()
    assert paths == [str(expected_prefix / "lib" / "curinav_ros" / exe) for exe in EXECUTABLES]
    for exe, path in zip(EXECUTABLES, paths, strict=True):
        res = subprocess.run(
            ["bash", "-c", f"{shell_prefix}{path} --help"],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert res.returncode == 0, res.stderr
        assert_own_help(exe, res.stdout)
    return paths


def assert_own_help(exe: str, text: str) -> None:
    """``--help`` of ``exe`` is its own: every parameter (nodes) or option (trainer) it takes."""
    if exe == "trainer":
        assert "usage: curinav train" in text, text
        for flag in ("--config", "--workers", "--robots-per-worker", "--steps", "--map", "--seed", "--out"):
            assert flag in text, (flag, text)
        assert "--resume" in text, text
        return
    import importlib

    node = importlib.import_module(f"curinav_ros.ros.{exe}")
    assert f"usage: {exe}" in text, text
    for spec in node.PARAMS:
        assert f"  {spec.name} ({spec.type_name}, default {spec.default!r}" in text, (spec.name, text)
    for _, name, type_, _ in node.TOPICS:
        assert f"{name:<14} {type_}" in text, (name, text)


# What an install's share/curinav_ros must hold (README "Installing"): every such file of the
# source tree, byte for byte.
SHARED = (
    "package.xml", "launch/*.launch.py", "rviz/*.rviz", "config/*.yaml", "maps/*.yaml", "maps/*.pgm",
    "maps/episodes/*.json", "maps/heldout/*.yaml", "maps/heldout/*.pgm", "maps/heldout/episodes/*.json",
    "maps/halls/*.yaml", "maps/halls/*.pgm", "maps/validation/*.yaml", "maps/validation/*.pgm",
)  # fmt: skip


def check_share(src: Path, share: Path) -> None:
    """``share`` has every SHARED file of ``src``, identical; each pattern matches something."""
    for pattern in SHARED:
        files = sorted(src.glob(pattern))
        assert files, pattern
        for f in files:
            rel = f.relative_to(src)
            assert (share / rel).is_file(), f"{rel} is not installed in {share}"
            assert (share / rel).read_bytes() == f.read_bytes(), rel
    for name in ("heldout", "halls", "validation"):
        assert len(list((share / "maps" / name).glob("*.yaml"))) >= 2, name


def test_colcon_build_installs_ros2_run_executables(tmp_path: Path) -> None:
    colcon = shutil.which("colcon", path=str(VENV_PREFIX / "bin")) or shutil.which("colcon")
    assert colcon, "colcon (colcon-common-extensions) is not installed"
    src = copy_source(tmp_path / "src" / "curinav_ros")
    env = ros_env(AMENT_PREFIX_PATH=str(VENV_PREFIX))
    res = subprocess.run(
        [
            colcon,
            "--log-base",
            str(tmp_path / "log"),
            "build",
            "--base-paths",
            str(src),
            "--build-base",
            str(tmp_path / "build"),
            "--install-base",
            str(tmp_path / "install"),
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    install = tmp_path / "install"
    source = f"source {install}/setup.bash && "
    paths = check_prefix(env, install / "curinav_ros", source)
    # colcon's layout: the console scripts themselves (setup.cfg install_scripts), no pip launchers.
    for path in paths:
        assert 'exec "$(dirname' not in Path(path).read_text()
    # The code and data come from the install space, not the source tree or the venv.
    probe = (
        "import curinav_ros, curinav_ros.resources as r; print(curinav_ros.__file__); print(r.share_dir())"
    )
    res = subprocess.run(
        ["bash", "-c", f"{source}{sys.executable} -c '{probe}'"],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,  # not the repo: `python -c` would import the source tree from the cwd
    )
    module_file, share = res.stdout.split()
    assert module_file.startswith(str(install / "curinav_ros" / "lib")), res.stdout
    assert share == str(install / "curinav_ros" / "share" / "curinav_ros")
    check_share(src, Path(share))  # launch, rviz, config and every map family, installed
    # It starts: sim_node loads a bundled map from the install space and publishes.
    start_and_stop(["bash", "-c", f"{source}exec {paths[0]} --ros-args -p map:=map2"], env, "map2: realtime")


def test_pip_install_puts_launchers_where_ros2_run_looks(tmp_path: Path) -> None:
    src = copy_source(tmp_path / "src")
    wheels = tmp_path / "wheels"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input"]
    res = subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels), str(src)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    (wheel,) = wheels.glob("curinav_ros-*.whl")
    prefix = tmp_path / "prefix"
    res = subprocess.run(
        # --ignore-installed: never uninstall the venv's own (editable) curinav_ros
        [*pip, "install", "--no-deps", "--ignore-installed", "-q", "--prefix", str(prefix), str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    for exe in EXECUTABLES:
        assert os.access(prefix / "bin" / exe, os.X_OK)  # pip's console scripts
    site = prefix / "lib" / PY / "site-packages"
    env = ros_env(AMENT_PREFIX_PATH=f"{prefix}{os.pathsep}{VENV_PREFIX}", PYTHONPATH=str(site))
    paths = check_prefix(env, prefix)
    for path in paths:
        assert 'exec "$(dirname' in Path(path).read_text()  # the launcher, exec'ing <prefix>/bin/<exe>
    check_share(src, prefix / "share" / "curinav_ros")
    start_and_stop([paths[0], "--ros-args", "-p", "map:=map3"], env, "map3: realtime")


def test_make_venv_editable_install_has_the_launchers() -> None:
    """The `make venv` editable install (pip install -e) gets the same launchers and index marker."""
    editable = list((VENV_PREFIX / "lib" / PY / "site-packages").glob("__editable__.curinav_ros-*.pth"))
    if not editable:
        pytest.fail(f"curinav_ros is not pip-installed editable in {VENV_PREFIX}; run `make venv`")
    env = ros_env(AMENT_PREFIX_PATH=str(VENV_PREFIX))
    check_prefix(env, VENV_PREFIX)
    # Data (maps, config, launch) still comes from the source tree, so edits need no reinstall.
    probe = "import curinav_ros.resources as r; print(r.share_dir())"
    res = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, cwd="/")
    assert res.stdout.strip() == str(REPO), res.stderr
