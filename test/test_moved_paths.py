"""The modules that moved into the layered learning/ (and processes, demo, the
ros2 trainer entry) keep their old import paths for one release: the old path
warns with a DeprecationWarning and gives the very module at the new path."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings

import pytest

from curinav_ros._moved import MOVED


def _forget(old: str) -> None:
    """As if the old path had never been imported in this process."""
    sys.modules.pop(old, None)
    parent, _, name = old.rpartition(".")
    if hasattr(sys.modules[parent], name):
        delattr(sys.modules[parent], name)


@pytest.mark.parametrize("old,new", sorted(MOVED.items()))
def test_old_and_new_import_paths_give_the_same_module(old: str, new: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        module = importlib.import_module(new)  # the new path: no warning
    _forget(old)
    with pytest.warns(DeprecationWarning, match=rf"{old} moved to {new}"):
        aliased = importlib.import_module(old)
    assert aliased is module
    parent, _, name = old.rpartition(".")
    assert getattr(importlib.import_module(parent), name) is module


def test_from_import_and_patching_through_an_old_path() -> None:
    from unittest import mock

    from curinav_ros.learning.train import trainer

    _forget("curinav_ros.learning.trainer")
    with pytest.warns(DeprecationWarning):
        from curinav_ros.learning import trainer as old  # noqa: F401
    assert old is trainer
    with mock.patch("curinav_ros.learning.trainer.CHECKPOINT", "other.pt"):
        assert trainer.CHECKPOINT == "other.pt"
    assert trainer.CHECKPOINT == "checkpoint.pt"


def test_public_names_stay_without_a_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        from curinav_ros.learning.policy import Policy

    assert Policy.__module__ == "curinav_ros.learning.policy"


@pytest.mark.parametrize(
    "old,new,option",
    [
        ("curinav_ros.demo", "curinav_ros.ros.demo", "--episodes"),
        ("curinav_ros.learning.torchrun", "curinav_ros.learning.train.torchrun", "--local-addr"),
    ],
)
def test_python_dash_m_on_an_old_path_runs_the_new_module(old: str, new: str, option: str) -> None:
    res = subprocess.run(
        [sys.executable, "-W", "always::DeprecationWarning", "-m", old, "--help"],
        capture_output=True, text=True, timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert option in res.stdout
    assert f"{old} moved to {new}" in res.stderr
