#!/usr/bin/env python3
"""Author the four floor plans (map1..map4) as ROS map_server maps.

Authoring tool only: the simulator reads the generated ``maps/mapN.pgm`` /
``maps/mapN.yaml`` files, never this script.

All maps are 5.33 m x 3.76 m at 0.01 m/px (533 x 376 px).  Coordinates below
are in pixels (= cm) with the origin at the bottom-left corner and y pointing
up (the map frame); the image is flipped on write so that row 0 is the top of
the map, as map_server expects.  A wall span ``a..b`` covers pixels
``a <= i < b``.  Walls are 5 px (0.05 m) thick.

Usage::

    python tools/make_maps.py             # (re)write maps/map{1..4}.{pgm,yaml}
    python tools/make_maps.py --preview   # also write /tmp/mapN_preview.png
    python tools/make_maps.py --stats     # print reachability / path stats

The output is deterministic (byte-identical on every run).
"""

from __future__ import annotations

import argparse
import heapq
import math
from pathlib import Path

import numpy as np

W, H = 533, 376  # px
RES = 0.01  # m / px
T = 5  # wall thickness, px
FREE, OCC = 254, 0

MAPS_DIR = Path(__file__).resolve().parent.parent / "maps"


class Plan:
    """Boolean wall grid indexed ``[y, x]`` with y up."""

    def __init__(self) -> None:
        self.wall = np.zeros((H, W), dtype=bool)
        yy, xx = np.mgrid[0:H, 0:W]
        self._cx = xx + 0.5  # pixel centres
        self._cy = yy + 0.5
        # closed outer walls
        self.rect(0, 0, W, T)
        self.rect(0, H - T, W, H)
        self.rect(0, 0, T, H)
        self.rect(W - T, 0, W, H)

    def rect(self, x0: int, y0: int, x1: int, y1: int) -> None:
        self.wall[y0:y1, x0:x1] = True

    @staticmethod
    def _spans(a: int, b: int, gaps) -> list[tuple[int, int]]:
        spans, cur = [], a
        for g0, g1 in sorted(gaps):
            if g0 > cur:
                spans.append((cur, g0))
            cur = max(cur, g1)
        if cur < b:
            spans.append((cur, b))
        return spans

    def hwall(self, y: int, x0: int, x1: int, gaps=()) -> None:
        """Horizontal wall occupying rows y..y+T over x0..x1, minus door gaps."""
        for a, b in self._spans(x0, x1, gaps):
            self.rect(a, y, b, y + T)

    def vwall(self, x: int, y0: int, y1: int, gaps=()) -> None:
        """Vertical wall occupying columns x..x+T over y0..y1, minus door gaps."""
        for a, b in self._spans(y0, y1, gaps):
            self.rect(x, a, x + T, b)

    def seg(self, p, q, gaps=(), cap: bool = True) -> None:
        """Thick (T px) straight wall from p to q (any angle).

        ``gaps`` are door intervals (s0, s1) measured in px along the segment
        from p; the clear opening of a gap equals its length minus T when the
        wall has round caps (``cap=True``).
        """
        px, py = p
        qx, qy = q
        dx, dy = qx - px, qy - py
        length = math.hypot(dx, dy)
        ux, uy = dx / length, dy / length
        for a, b in self._spans(0, length, gaps):
            ax, ay = px + ux * a, py + uy * a
            rx, ry = self._cx - ax, self._cy - ay
            s = rx * ux + ry * uy  # along-segment coordinate
            n = np.abs(-rx * uy + ry * ux)  # perpendicular distance
            seg_len = b - a
            if cap:
                sc = np.clip(s, 0.0, seg_len)
                d = np.hypot(rx - sc * ux, ry - sc * uy)
                self.wall |= d <= T / 2
            else:
                self.wall |= (s >= 0) & (s <= seg_len) & (n <= T / 2)


# --------------------------------------------------------------------------
# map1: training map. Long corridor across the map, 3 rooms below, 2 above
# (the right one partly split, giving a dead-end nook), a dead-end alcove in
# the bottom-left room, corridor dead-ends at both ends.
# --------------------------------------------------------------------------
def map1() -> Plan:
    p = Plan()
    # corridor: free y 160..225 (0.65 m), full width
    p.hwall(155, 0, W, gaps=[(95, 165), (250, 320), (445, 515)])
    p.hwall(225, 0, W, gaps=[(115, 185), (240, 315)])
    # bottom rooms A | B | C
    p.vwall(175, 0, 155)
    p.vwall(355, 0, 155)
    # alcove in A: wall stub from the left wall, dead-end corner below it
    p.hwall(80, 0, 95)
    # top rooms D | E, E partly split by a stub hanging from the top wall
    p.vwall(200, 225, H)
    p.vwall(410, 295, H)
    return p


# --------------------------------------------------------------------------
# map2: about as hard as map1 but with angled walls: a diagonal corridor
# (~35 deg) from the bottom-left corner to the top-right corner, a slanted
# (trapezoidal) room and a triangular room above it, and below it a
# triangular room cut off by a 60-degree wall plus two slanted rooms.
# --------------------------------------------------------------------------
DIAG = math.atan2(H, W)  # corridor direction, ~35.2 deg
HALF = 35  # corridor wall centre lines at +-35 px (clear width 0.65 m)


def _diag_y(x: float, side: int) -> float:
    """y of the corridor wall centre line at x (side +1 upper-left, -1 lower-right)."""
    return math.tan(DIAG) * x + side * HALF / math.cos(DIAG)


def _diag_wall(p: Plan, side: int, door_xs) -> None:
    ux, uy = math.cos(DIAG), math.sin(DIAG)
    ox, oy = -uy * HALF * side, ux * HALF * side  # normal offset
    t0, t1 = -100.0, math.hypot(W, H) + 100.0
    a = (ox + ux * t0, oy + uy * t0)
    b = (ox + ux * t1, oy + uy * t1)
    gaps = []
    for xc in door_xs:  # door centred where the wall crosses x = xc
        t = (xc - ox) / ux - t0
        gaps.append((t - 37.5, t + 37.5))  # 75 px gap -> 0.70 m clear
    p.seg(a, b, gaps=gaps)


def map2() -> Plan:
    p = Plan()
    _diag_wall(p, +1, door_xs=[155, 265])
    _diag_wall(p, -1, door_xs=[205, 350, 472])
    # upper-left: slanted room | triangular room
    p.vwall(200, int(_diag_y(200, +1)), H)
    # lower-right: 60-degree wall from the bottom wall up-left to the corridor
    x0 = 330.0
    c, s = math.cos(math.radians(120)), math.sin(math.radians(120))
    # intersect (x0 + c t, s t) with the lower corridor wall centre line
    t = (math.tan(DIAG) * x0 - HALF / math.cos(DIAG)) / (s - math.tan(DIAG) * c)
    p.seg((x0 - c * 10, -s * 10), (x0 + c * t, s * t))
    # vertical wall between the two slanted rooms on the right (with a door)
    p.vwall(430, 0, int(_diag_y(435, -1)) + 1, gaps=[(30, 95)])
    return p


# --------------------------------------------------------------------------
# map3: T-shaped corridor system (horizontal corridor + a vertical branch to
# the top wall), 8 rooms, a chain of two inner rooms reached only through
# another room, a dead-end nook, three corridor dead ends.
# --------------------------------------------------------------------------
def map3() -> Plan:
    p = Plan()
    # horizontal corridor: free y 150..205 (0.55 m)
    p.hwall(145, 0, W, gaps=[(40, 100), (180, 240)])
    p.hwall(205, 0, W, gaps=[(40, 100), (250, 305), (450, 510)])
    # bottom rooms B1 | B2 | B3 (inner, via B2) | B4 (inner, via B3)
    p.vwall(130, 0, 145)
    p.vwall(265, 0, 145, gaps=[(20, 80)])
    p.vwall(400, 0, 145, gaps=[(75, 135)])
    # vertical corridor: free x 250..305 from the corridor to the top wall
    p.vwall(245, 205, H, gaps=[(280, 340)])
    p.vwall(305, 205, H, gaps=[(300, 360)])
    # top rooms T1 | T2 (door to vertical corridor) || T3 | T4
    p.vwall(120, 205, H)
    p.vwall(420, 205, H)
    # nook in T4
    p.hwall(300, 480, W)
    return p


# --------------------------------------------------------------------------
# map4: comb-shaped corridor system: a main corridor with a branch down and a
# branch up (all four corridor ends are dead ends), 9 rooms including rooms
# reached only through other rooms, three closets/nooks.
# --------------------------------------------------------------------------
def map4() -> Plan:
    p = Plan()
    # main corridor: free y 160..215 (0.55 m), dead-ends at both ends
    p.hwall(155, 0, W, gaps=[(30, 90), (235, 290)])
    p.hwall(215, 0, W, gaps=[(30, 90), (120, 175)])
    # branch down: free x 235..290, y 5..155
    p.vwall(230, 0, 155, gaps=[(30, 90)])
    p.vwall(290, 0, 155, gaps=[(70, 130)])
    # bottom-left: R1 (door to main corridor, inner room R1b below it) |
    # R2 (door to branch)
    p.vwall(110, 0, 155)
    p.hwall(75, 0, 110, gaps=[(40, 100)])
    # bottom-right: R3 (door to branch) | R4 (inner, via R3; nook)
    p.vwall(410, 0, 155, gaps=[(90, 150)])
    p.hwall(80, 470, W)
    # branch up: free x 120..175 from main corridor to top wall
    p.vwall(115, 215, H)
    p.vwall(175, 215, H, gaps=[(290, 350)])
    # top: T1 | VC | T2 (door from VC) | T3 (via T2) | T4 (via T3)
    p.vwall(300, 215, H, gaps=[(230, 290)])
    p.vwall(420, 215, H, gaps=[(235, 295)])
    # T1 split into a closet
    p.hwall(300, 0, 60)
    # T3 closet
    p.hwall(300, 365, 420)
    # T4 nook
    p.vwall(480, 290, H)
    return p


MAPS = {
    "map1": (map1, "training map: long corridor, 5 rooms, doors 0.70-0.75 m, dead-end corners"),
    "map2": (map2, "angled walls: 35 deg diagonal corridor, slanted and triangular rooms, 60 deg wall"),
    "map3": (map3, "T-shaped corridors, 8 rooms, chain of inner rooms, dead ends; harder than map1"),
    "map4": (map4, "comb of corridors, 9 rooms, room chains, closets; harder than map3"),
}


def to_image(plan: Plan) -> np.ndarray:
    """uint8 image, row 0 = top of the map."""
    img = np.where(plan.wall, OCC, FREE).astype(np.uint8)
    return img[::-1].copy()


def write_map(name: str, img: np.ndarray, comment: str) -> None:
    MAPS_DIR.mkdir(parents=True, exist_ok=True)
    header = f"P5\n{W} {H}\n255\n".encode("ascii")
    (MAPS_DIR / f"{name}.pgm").write_bytes(header + img.tobytes())
    yaml = (
        f"# {name}: {comment}. 5.33 m x 3.76 m, generated by tools/make_maps.py\n"
        f"image: {name}.pgm\n"
        "mode: trinary\n"
        f"resolution: {RES}\n"
        "origin: [0.0, 0.0, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.25\n"
    )
    (MAPS_DIR / f"{name}.yaml").write_text(yaml)


# --------------------------------------------------------------------------
# stats (authoring aid): reachability for the disc robot, geodesic diameter
# --------------------------------------------------------------------------
def blocked_within(wall: np.ndarray, r: int) -> np.ndarray:
    """Pixels whose distance to the nearest wall pixel is <= r (disc dilation)."""
    h, w = wall.shape
    pad = np.pad(wall, r, constant_values=True).astype(np.int32)
    cs = np.zeros((pad.shape[0], pad.shape[1] + 1), np.int32)
    cs[:, 1:] = np.cumsum(pad, axis=1)
    out = np.zeros((h, w), bool)
    for dy in range(-r, r + 1):
        hw = int(math.isqrt(r * r - dy * dy))
        rows = cs[r + dy : r + dy + h]
        cnt = rows[:, r + hw + 1 : r + hw + 1 + w] - rows[:, r - hw : r - hw + w]
        out |= cnt > 0
    return out


def geodesic(free: np.ndarray, src: tuple[int, int], step: int = 2) -> np.ndarray:
    """8-connected Dijkstra (costs 1, sqrt 2) on a subsampled grid; px units."""
    g = free[::step, ::step]
    h, w = g.shape
    dist = np.full((h, w), np.inf)
    sy, sx = src[0] // step, src[1] // step
    dist[sy, sx] = 0.0
    pq = [(0.0, sy, sx)]
    nbr = [(dy, dx, math.hypot(dy, dx)) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]
    while pq:
        d, y, x = heapq.heappop(pq)
        if d > dist[y, x]:
            continue
        for dy, dx, c in nbr:
            ny, nx = y + dy, x + dx
            if 0 <= ny < h and 0 <= nx < w and g[ny, nx] and d + c < dist[ny, nx]:
                dist[ny, nx] = d + c
                heapq.heappush(pq, (d + c, ny, nx))
    return dist * step


def stats(name: str, plan: Plan) -> None:
    ok = ~blocked_within(plan.wall, 11)
    ys, xs = np.nonzero(ok)
    d0 = geodesic(ok, (ys[0], xs[0]))
    reach = np.isfinite(d0)
    n_ok = ok[::2, ::2].sum()
    far = np.unravel_index(np.argmax(np.where(reach, d0, -1)), d0.shape)
    d1 = geodesic(ok, (far[0] * 2, far[1] * 2))
    diam = np.max(d1[np.isfinite(d1)]) * RES
    print(
        f"{name}: reachable {reach.sum()}/{n_ok} (subsampled), "
        f"geodesic diameter ~{diam:.2f} m (+ ~0.2 m to walls)"
    )


def preview(name: str, img: np.ndarray) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.8))
    ax.imshow(img, cmap="gray", extent=(0, W * RES, 0, H * RES), vmin=0, vmax=255)
    ax.set_title(name)
    ax.set_xticks(np.arange(0, 5.4, 0.5))
    ax.set_yticks(np.arange(0, 3.8, 0.5))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(f"/tmp/{name}_preview.png", dpi=90)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preview", action="store_true", help="write /tmp/mapN_preview.png")
    ap.add_argument("--stats", action="store_true", help="print reachability/path stats")
    args = ap.parse_args()
    for name, (fn, comment) in MAPS.items():
        plan = fn()
        img = to_image(plan)
        write_map(name, img, comment)
        if args.preview:
            preview(name, img)
        if args.stats:
            stats(name, plan)


if __name__ == "__main__":
    main()
