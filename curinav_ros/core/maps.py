"""ROS map_server maps: loading a YAML + image into an occupancy grid.

A map is given either as a bundled name (``map1`` ... ``map4``) or as a path
to any map_server YAML, e.g. a SLAM map of your own building. Unknown cells
are treated as occupied: the robot never drives where the map is unsure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from curinav_ros.core.config import read_yaml
from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.resources import bundled_map_names, maps_dir


class MapError(ValueError):
    """A map file is missing or malformed; the message names file, field and value."""


@dataclass(frozen=True)
class OccupancyMap:
    """A 2-D occupancy grid in the map frame (REP 105: x right, y up, metres).

    ``occupied[r, c]`` is True for walls and unknown cells. Row 0 is the
    *bottom* row (y = origin_y), unlike the image file where row 0 is the top.
    """

    name: str
    occupied: np.ndarray  # bool, shape (height, width), row 0 at y = origin_y
    resolution: float  # m per cell
    origin: tuple[float, float]  # world (x, y) of the lower-left corner of cell (0, 0)
    source: str  # the YAML file it came from
    # cells neither free nor occupied in the source (a subset of ``occupied``),
    # e.g. outside a SLAM map's walls; None when the source does not say
    unknown: np.ndarray | None = None

    @property
    def height(self) -> int:
        return int(self.occupied.shape[0])

    @property
    def width(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def size_m(self) -> tuple[float, float]:
        return self.width * self.resolution, self.height * self.resolution

    def cell_centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """World (x, y) of the centres of cells (rows, cols), shape (..., 2)."""
        x = self.origin[0] + (np.asarray(cols) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(rows) + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)


def resolve_map_path(name_or_path: str | Path) -> Path:
    """Bundled name (``map1``) or path to a map_server YAML -> the YAML path."""
    text = str(name_or_path)
    if text in bundled_map_names():
        return maps_dir() / f"{text}.yaml"
    path = Path(text).expanduser()
    if path.is_file():
        return path
    # A bundled map in a folder of maps/ by its relative name: validation/rooms, heldout/hall_03.
    nested = Path(text)
    if not nested.is_absolute() and ".." not in nested.parts and nested.suffix == "":
        candidate = maps_dir() / f"{text}.yaml"
        if candidate.is_file():
            return candidate
    known = ", ".join(bundled_map_names()) or "(none found)"
    raise MapError(
        f"unknown map '{text}': not a bundled map ({known}, or FOLDER/NAME under maps/) and no such file"
    )


def load_map(name_or_path: str | Path) -> OccupancyMap:
    """Load a map by bundled name or map_server YAML path."""
    yaml_path = resolve_map_path(name_or_path)
    meta = read_yaml(yaml_path, MapError)
    if not isinstance(meta, dict):
        raise MapError(f"{yaml_path}: expected a map_server YAML mapping, got {type(meta).__name__}")

    def need(field: str) -> object:
        if field not in meta:
            raise MapError(f"{yaml_path}: missing field '{field}'")
        return meta[field]

    image = need("image")
    if not isinstance(image, str) or not image:
        raise MapError(f"{yaml_path}: field 'image' must be a file name, got {image!r}")
    resolution = _number(yaml_path, "resolution", need("resolution"))
    if not resolution > 0:
        raise MapError(f"{yaml_path}: field 'resolution' must be > 0, got {resolution}")
    origin = need("origin")
    if not (isinstance(origin, list) and len(origin) == 3):
        raise MapError(f"{yaml_path}: field 'origin' must be [x, y, yaw], got {origin!r}")
    ox, oy, oyaw = (_number(yaml_path, "origin", v) for v in origin)
    if abs(oyaw) > 1e-9:
        raise MapError(f"{yaml_path}: field 'origin' yaw must be 0 (rotated maps unsupported), got {oyaw}")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"{yaml_path}: field 'negate' must be 0 or 1, got {negate!r}")
    occ_th = _number(yaml_path, "occupied_thresh", meta.get("occupied_thresh", 0.65))
    free_th = _number(yaml_path, "free_thresh", meta.get("free_thresh", 0.25))
    if not 0.0 <= free_th <= occ_th <= 1.0:
        raise MapError(
            f"{yaml_path}: need 0 <= free_thresh <= occupied_thresh <= 1, got {free_th}, {occ_th}"
        )
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapError(f"{yaml_path}: field 'mode' must be trinary, scale or raw, got {mode!r}")

    image_path = (yaml_path.parent / image) if not Path(image).is_absolute() else Path(image)
    pixels = read_image(image_path)  # uint8, row 0 = top
    if mode == "raw":
        # raw mode: values are occupancy percentages; 0 free, 100 occupied, else unknown
        free = pixels == 0
        known = free | (pixels == 100)
    else:
        p = pixels.astype(np.float64) / 255.0
        occupancy = p if negate else 1.0 - p
        free = occupancy < free_th
        known = free | (occupancy > occ_th)
    occupied = ~free[::-1].copy()  # flip so row 0 is the bottom (y up)
    if not free.any():
        raise MapError(f"{image_path}: the map has no free space (every cell is occupied or unknown)")
    stem = yaml_path.stem
    return OccupancyMap(
        name=stem,
        occupied=occupied,
        resolution=resolution,
        origin=(ox, oy),
        source=str(yaml_path),
        unknown=~known[::-1].copy(),
    )


def _number(path: Path, field: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapError(f"{path}: field '{field}' must be a finite number, got {value!r}")
    return float(value)


def read_image(path: Path) -> np.ndarray:
    """Read a map image as 8-bit greyscale, row 0 at the top.

    PGM (P2/P5) is parsed here; other formats (PNG ...) go through Pillow.
    """
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MapError(f"{path}: cannot read map image: {exc.strerror}") from None
    if data[:2] in (b"P2", b"P5"):
        return _parse_pgm(path, data)
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        raise MapError(f"{path}: not a PGM file and Pillow is not installed to read it") from None
    try:
        with Image.open(path) as img:
            return np.asarray(img.convert("L"), dtype=np.uint8)
    except (UnidentifiedImageError, OSError) as exc:
        raise MapError(f"{path}: not a readable map image: {exc}") from None


def _parse_pgm(path: Path, data: bytes) -> np.ndarray:
    magic = data[:2]
    # Header: magic, width, height, maxval, separated by whitespace; '#' starts a comment.
    tokens: list[bytes] = []
    pos = 2
    while len(tokens) < 3:
        while pos < len(data) and data[pos : pos + 1].isspace():
            pos += 1
        if pos < len(data) and data[pos : pos + 1] == b"#":
            while pos < len(data) and data[pos : pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos : pos + 1].isspace() and data[pos : pos + 1] != b"#":
            pos += 1
        if start == pos:
            raise MapError(f"{path}: truncated PGM header")
        tokens.append(data[start:pos])
    try:
        width, height, maxval = (int(t) for t in tokens)
    except ValueError:
        raise MapError(f"{path}: malformed PGM header {b' '.join(tokens)!r}") from None
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise MapError(f"{path}: bad PGM size/maxval {width}x{height} maxval {maxval}")
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte after maxval
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        count = width * height
        body = data[pos : pos + count * dtype.itemsize]
        if len(body) < count * dtype.itemsize:
            raise MapError(
                f"{path}: truncated PGM: expected {width}x{height} pixels, "
                f"got {len(body) // dtype.itemsize}"
            )
        values = np.frombuffer(body, dtype=dtype).reshape(height, width)
    else:
        try:
            values = np.array(data[pos:].split(), dtype=np.int64)
        except ValueError:
            raise MapError(f"{path}: malformed ASCII PGM pixel data") from None
        if values.size < width * height:
            raise MapError(f"{path}: truncated PGM: expected {width * height} pixels, got {values.size}")
        values = values[: width * height].reshape(height, width)
    scaled = np.rint(values.astype(np.float64) * (255.0 / maxval))
    return scaled.astype(np.uint8)


# PGM values written by ``save_map`` (those of ROS map_saver) and the free
# threshold that keeps 205 unknown: occupancy (255 - 205) / 255 = 0.196078... > 0.196.
PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN = 254, 0, 205
SAVE_FREE_THRESH = 0.196


def save_map(grid: OccupancyMap, yaml_path: str | Path, comment: str | None = None) -> tuple[Path, Path]:
    """Write ``grid`` as a map_server YAML + binary PGM (same stem), each atomically
    (temp file beside it, then rename); returns (yaml path, pgm path)."""
    yaml_path = Path(yaml_path)
    if yaml_path.suffix not in (".yaml", ".yml"):
        raise MapError(f"{yaml_path}: the map file must end in .yaml or .yml")
    pgm_path = yaml_path.with_suffix(".pgm")
    pixels = np.where(grid.occupied, PGM_OCCUPIED, PGM_FREE).astype(np.uint8)
    if grid.unknown is not None:
        pixels[grid.unknown & grid.occupied] = PGM_UNKNOWN
    pgm = f"P5\n{grid.width} {grid.height}\n255\n".encode() + pixels[::-1].tobytes()
    header = "".join(f"# {line}\n" for line in (comment or f"map {grid.name}").splitlines())
    text = (
        f"{header}image: {pgm_path.name}\nmode: trinary\nresolution: {grid.resolution:g}\n"
        f"origin: [{float(grid.origin[0])!r}, {float(grid.origin[1])!r}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: {SAVE_FREE_THRESH}\n"
    )
    atomic_write_file(pgm_path, pgm)
    atomic_write_file(yaml_path, text.encode())
    return yaml_path, pgm_path


def atomic_write_file(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (core.files)."""
    atomic_write_bytes(path, lambda f: f.write(data))
