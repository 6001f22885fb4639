"""Where the package's installed data (maps, config) lives.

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
