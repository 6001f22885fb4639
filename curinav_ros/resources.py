"""Where the package's installed data (maps, config, the bundled models) lives.

After ``colcon build`` or a pip install the data is in
``<prefix>/share/curinav_ros`` (found through the ament index when
``AMENT_PREFIX_PATH`` is set, else under ``sys.prefix``); in a source checkout
or an editable install it is next to the Python package.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

PACKAGE = "curinav_ros"

# The bundled policies (curinav_ros/models/, inside the Python package; README
# "Which model to use"): the generalist, trained on generated floor plans with
# sensor and body randomization, 64 LSTM cells and the visit memory
# (config/train/generalist_v2_icm_entropy.yaml), for buildings it has never
# seen; the Map1 policy, trained on map1 alone, for the paper's protocol.
GENERALIST_MODEL = "generalist_icm_entropy.pt"
MAP1_MODEL = "map1_icm_entropy.pt"
DEFAULT_MODEL = GENERALIST_MODEL


def bundled_model_path(name: str = DEFAULT_MODEL) -> Path:
    """A policy shipped inside the package, by file name."""
    return Path(__file__).resolve().parent / "models" / name


def default_model_path() -> Path:
    """The policy policy_node and the demo use when given no model: the generalist."""
    return bundled_model_path(DEFAULT_MODEL)


def map1_model_path() -> Path:
    """The bundled Map1 policy (the paper's protocol: trained and tested on map1)."""
    return bundled_model_path(MAP1_MODEL)


@functools.lru_cache(maxsize=1)
def share_dir() -> Path:
    candidates: list[Path] = []
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            candidates.append(Path(get_package_share_directory(PACKAGE)))
        except (PackageNotFoundError, ValueError, KeyError, OSError):
            pass
    except ImportError:
        pass
    candidates.append(Path(__file__).resolve().parent.parent)  # source checkout / editable
    candidates.append(Path(sys.prefix) / "share" / PACKAGE)
    for path in candidates:
        if (path / "maps").is_dir():
            return path
    raise FileNotFoundError(
        f"cannot find the {PACKAGE} data directory (maps/, config/); looked in "
        + ", ".join(str(p) for p in candidates)
    )


def maps_dir() -> Path:
    return share_dir() / "maps"


def config_dir() -> Path:
    return share_dir() / "config"


def bundled_map_names() -> list[str]:
    try:
        return sorted(p.stem for p in maps_dir().glob("*.yaml"))
    except FileNotFoundError:
        return []
