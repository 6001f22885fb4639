"""Validation of the committed floor plans maps/map{1..4}.{pgm,yaml}.

Self-contained on purpose (numpy only, no project imports): it reads the
PGM/YAML files directly.
"""

from __future__ import annotations

import math
from collections import deque
from functools import cache
from pathlib import Path

import numpy as np
import pytest

MAPS_DIR = Path(__file__).resolve().parent.parent / "maps"
NAMES = ["map1", "map2", "map3", "map4"]
W, H = 533, 376
ROBOT_PX = 11  # robot radius 0.10 m + 0.01 m margin, in px
DOOR_PX = 22  # half of the 0.45 m minimum opening, in px


# ----------------------------------------------------------------- readers
def read_pgm(path: Path) -> tuple[np.ndarray, int]:
    """Binary P5 PGM -> (uint8 array [row, col], maxval); row 0 = top."""
    data = path.read_bytes()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        start = pos
        while not data[pos : pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos])
    pos += 1  # single whitespace after maxval
    magic, w, h, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    assert magic == b"P5"
    pix = np.frombuffer(data[pos:], dtype=np.uint8)
    assert pix.size == w * h, "pixel data size mismatch"
    return pix.reshape(h, w), maxval


def read_yaml(path: Path) -> dict[str, str]:
    out = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            key, val = line.split(":", 1)
            out[key.strip()] = val.strip()
    return out


@cache
def load(name: str) -> np.ndarray:
    img, _ = read_pgm(MAPS_DIR / f"{name}.pgm")
    return img


def wall_of(name: str) -> np.ndarray:
    return load(name) == 0


# ----------------------------------------------------------------- helpers
def within(wall: np.ndarray, r: int, outside: bool = True) -> np.ndarray:
    """Pixels whose Euclidean distance to the nearest ``wall`` pixel is <= r.

    Disc dilation as a union of row-shifted horizontal run dilations (each
    done with a cumulative sum); ``outside`` is the value beyond the image.
    """
    h, w = wall.shape
    pad = np.pad(wall, r, constant_values=outside).astype(np.int32)
    cs = np.zeros((pad.shape[0], pad.shape[1] + 1), np.int32)
    cs[:, 1:] = np.cumsum(pad, axis=1)
    out = np.zeros((h, w), bool)
    for dy in range(-r, r + 1):
        hw = math.isqrt(r * r - dy * dy)
        rows = cs[r + dy : r + dy + h]
        out |= (rows[:, r + hw + 1 : r + hw + 1 + w] - rows[:, r - hw : r - hw + w]) > 0
    return out


def bfs(mask: np.ndarray, seed: int) -> np.ndarray:
    """4-connected BFS distances (in steps, -1 = unreached) from a flat index."""
    h, w = mask.shape
    ok = np.pad(mask, 1).ravel()  # padding guarantees no wrap-around
    wp = w + 2
    sy, sx = divmod(seed, w)
    s = (sy + 1) * wp + sx + 1
    dist = np.full(ok.size, -1, np.int32)
    dist[s] = 0
    okl = ok.tolist()
    dl = dist.tolist()
    q = deque([s])
    while q:
        i = q.popleft()
        d = dl[i] + 1
        for j in (i - 1, i + 1, i - wp, i + wp):
            if okl[j] and dl[j] < 0:
                dl[j] = d
                q.append(j)
    return np.asarray(dl, np.int32).reshape(h + 2, wp)[1:-1, 1:-1]


def components(mask: np.ndarray) -> list[int]:
    """Sizes of the 4-connected components of mask."""
    left = mask.copy()
    sizes = []
    while left.any():
        reached = bfs(left, int(np.flatnonzero(left)[0])) >= 0
        sizes.append(int(reached.sum()))
        left &= ~reached
    return sizes


def boundary(wall: np.ndarray) -> np.ndarray:
    """Wall pixels with at least one free 4-neighbour."""
    free = np.pad(~wall, 1)
    nb = free[:-2, 1:-1] | free[2:, 1:-1] | free[1:-1, :-2] | free[1:-1, 2:]
    return wall & nb


def in_axis_run(b: np.ndarray, k: int = 5) -> np.ndarray:
    """Pixels of b lying on a horizontal or vertical run of >= k pixels of b."""
    out = np.zeros_like(b)
    for axis in (0, 1):
        m = np.moveaxis(b, axis, -1)
        n = m.shape[-1]
        win = np.ones(m.shape[:-1] + (n - k + 1,), bool)
        for s in range(k):
            win &= m[..., s : s + n - k + 1]
        run = np.zeros_like(m)
        for s in range(k):
            run[..., s : s + n - k + 1] |= win
        out |= np.moveaxis(run, -1, axis)
    return out


def non_axis_boundary(name: str) -> np.ndarray:
    b = boundary(wall_of(name))
    return b & ~in_axis_run(b)


@cache
def reachable(name: str) -> np.ndarray:
    """Eroded free space: centres where the robot disc (+ margin) fits."""
    return ~within(wall_of(name), ROBOT_PX)


@cache
def geodesic_diameter(name: str) -> int:
    """Double-sweep estimate of the longest 4-connected path (px) in eroded free space."""
    ok = reachable(name)
    d0 = bfs(ok, int(np.flatnonzero(ok)[0]))
    d1 = bfs(ok, int(np.argmax(d0)))
    return int(d1.max())


# ------------------------------------------------------------------- tests
@pytest.mark.parametrize("name", NAMES)
def test_format(name):
    img, maxval = read_pgm(MAPS_DIR / f"{name}.pgm")
    assert maxval == 255
    assert img.shape == (H, W)  # 533 px wide x 376 px high
    assert set(np.unique(img).tolist()) == {0, 254}  # wall / free only
    meta = read_yaml(MAPS_DIR / f"{name}.yaml")
    assert meta == {
        "image": f"{name}.pgm",
        "mode": "trinary",
        "resolution": "0.01",
        "origin": "[0.0, 0.0, 0.0]",
        "negate": "0",
        "occupied_thresh": "0.65",
        "free_thresh": "0.25",
    }
    assert float(meta["resolution"]) * W == pytest.approx(5.33)
    assert float(meta["resolution"]) * H == pytest.approx(3.76)
    assert (MAPS_DIR / f"{name}.yaml").read_text().startswith("#")


@pytest.mark.parametrize("name", NAMES)
def test_outer_walls_closed(name):
    wall = wall_of(name)
    for t in range(5):  # ~0.05 m thick all around
        assert wall[t].all() and wall[-1 - t].all()
        assert wall[:, t].all() and wall[:, -1 - t].all()
    assert (~wall).sum() > 0.7 * wall.size  # mostly free space


@pytest.mark.parametrize("name", NAMES)
def test_robot_reaches_everything(name):
    ok = reachable(name)
    sizes = components(ok)
    assert len(sizes) == 1, f"eroded free space splits into {sizes}"
    covered = within(ok, ROBOT_PX, outside=False)  # sweep of the disc over reachable centres
    free = ~wall_of(name)
    deep = ~within(wall_of(name), 12)  # farther than 12 px from any wall
    pocket = free & deep & ~covered
    assert not pocket.any(), f"{int(pocket.sum())} unreachable free pixels"


@pytest.mark.parametrize("name", NAMES)
def test_openings_at_least_045m(name):
    ok = ~within(wall_of(name), DOOR_PX)
    sizes = components(ok)
    assert len(sizes) == 1, f"an opening < 0.45 m splits the map: {sizes}"


def test_map2_has_angled_walls():
    counts = {n: int(non_axis_boundary(n).sum()) for n in NAMES}
    # maps 1, 3, 4: walls are unions of axis-aligned rectangles (every
    # boundary pixel lies on a straight axis-aligned boundary run >= 5 px)
    assert counts["map1"] == counts["map3"] == counts["map4"] == 0, counts
    # map2: long staircase boundaries of slanted walls
    diag = non_axis_boundary("map2")
    assert counts["map2"] >= 500, counts
    ys, xs = np.nonzero(diag)
    assert np.unique(ys).size >= 100 and np.unique(xs).size >= 100


def test_difficulty_increases_map1_map3_map4():
    wall_len = {n: int(boundary(wall_of(n)).sum()) for n in NAMES}
    diam = {n: geodesic_diameter(n) for n in NAMES}
    assert wall_len["map1"] < wall_len["map3"] < wall_len["map4"], wall_len
    assert diam["map1"] < diam["map3"] < diam["map4"], diam
    # map2 is about as hard as map1
    assert 0.8 < diam["map2"] / diam["map1"] < 1.25, diam


@pytest.mark.parametrize("name", NAMES)
def test_worst_case_path_fits_episode(name):
    # 4-connected px overestimate Euclidean length (by up to ~41 %), so this
    # is a conservative bound: map1/map2 < ~9 m, maps 3-4 < ~14 m
    limit = 1000 if name in ("map1", "map2") else 1400
    assert geodesic_diameter(name) < limit
