"""The import paths of modules that moved, kept working for one release.

``import curinav_ros.learning.trainer`` (and ``from curinav_ros.learning import
trainer``, ``mock.patch("curinav_ros.learning.trainer.X")``,
``python -m curinav_ros.demo``) still works: it warns with a
DeprecationWarning naming the new path and gives the module at that path, the
same object, so that patching the old name patches the new module. No file
remains at an old path (one home per module); the finder below is installed by
``curinav_ros/__init__.py``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
import warnings

# old module path -> new module path; to be removed in the release after next.
MOVED: dict[str, str] = {
    "curinav_ros.learning.processes": "curinav_ros.processes",
    "curinav_ros.learning.networks": "curinav_ros.model.networks",
    "curinav_ros.learning.losses": "curinav_ros.learning.train.losses",
    "curinav_ros.learning.normalization": "curinav_ros.model.normalization",
    # the model out of learning/, below the runtime that loads it
    "curinav_ros.learning.model": "curinav_ros.model",
    "curinav_ros.learning.model.networks": "curinav_ros.model.networks",
    "curinav_ros.learning.model.specs": "curinav_ros.model.specs",
    "curinav_ros.learning.model.normalization": "curinav_ros.model.normalization",
    "curinav_ros.learning.model.losses": "curinav_ros.learning.train.losses",
    "curinav_ros.learning.config": "curinav_ros.model.config",
    "curinav_ros.learning.checkpoint": "curinav_ros.model.checkpoint",
    "curinav_ros.learning.policy": "curinav_ros.runtime.torch_policy",
    "curinav_ros.learning.trainer": "curinav_ros.learning.train.trainer",
    "curinav_ros.learning.worker": "curinav_ros.learning.train.worker",
    "curinav_ros.learning.shared_optim": "curinav_ros.learning.train.shared",
    # the shared state out of worker.py and trainer.py, with the shared Adam
    "curinav_ros.learning.train.shared_optim": "curinav_ros.learning.train.shared",
    "curinav_ros.learning.weight_average": "curinav_ros.learning.train.weight_average",
    "curinav_ros.learning.distributed": "curinav_ros.learning.train.distributed",
    "curinav_ros.learning.torchrun": "curinav_ros.learning.train.torchrun",
    "curinav_ros.learning.heldout": "curinav_ros.learning.eval.heldout",
    "curinav_ros.learning.evaluation": "curinav_ros.learning.eval.evaluation",
    "curinav_ros.learning.report": "curinav_ros.learning.eval.report",
    "curinav_ros.learning.diagnostics": "curinav_ros.learning.eval.diagnostics",
    "curinav_ros.learning.reproduce": "curinav_ros.learning.experiments.reproduce",
    "curinav_ros.learning.plots": "curinav_ros.learning.experiments.plots",
    "curinav_ros.learning.stats": "curinav_ros.learning.experiments.stats",
    "curinav_ros.demo": "curinav_ros.ros.demo",
    "curinav_ros.ros.trainer": "curinav_ros.cli.ros_trainer",
}


def _warn(old: str, new: str) -> None:
    warnings.warn(
        f"{old} moved to {new}; the old import path goes in the next release",
        DeprecationWarning,
        stacklevel=3,
    )


class _Alias(importlib.abc.Loader):
    """Loads an old path as the module at its new path (the same object)."""

    def __init__(self, old: str, new: str) -> None:
        self.old, self.new = old, new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        _warn(self.old, self.new)
        return importlib.import_module(self.new)

    def exec_module(self, module: types.ModuleType) -> None:
        """Nothing to run: the module ran when imported under its new path."""

    def get_code(self, fullname: str) -> types.CodeType | None:
        """For ``python -m OLD``: the code of the new module (runpy runs it as __main__)."""
        _warn(self.old, self.new)
        spec = importlib.util.find_spec(self.new)
        return spec.loader.get_code(self.new)  # type: ignore[union-attr]

    def is_package(self, fullname: str) -> bool:
        return False


class _MovedFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: object = None, target: object = None):
        new = MOVED.get(fullname)
        if new is None:
            return None
        # The new module's file as origin: `python -m OLD` takes sys.argv[0] and __file__ from it.
        target = importlib.util.find_spec(new)
        origin = target.origin if target is not None else None
        return importlib.machinery.ModuleSpec(fullname, _Alias(fullname, new), origin=origin)


def install() -> None:
    """Put the finder on sys.meta_path (once)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
