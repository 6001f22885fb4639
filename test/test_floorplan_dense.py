"""The dense family of the floor-plan generator (core/floorplan.py, DenseConfig):
small buildings of narrow doors, closets and chains of inner rooms, for training."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np
import pytest

from curinav_ros.core.config import ConfigError, SimConfig
from curinav_ros.core.floorplan import DenseConfig, FloorPlan, generate_floorplan, generate_plan
from curinav_ros.core.mapcheck import MIN_OPENING, check_map, components, distance_sq
from curinav_ros.core.mapstream import GeneratedMaps, MapStream, parse_map_entry
from curinav_ros.core.task import EpisodeSampler
from curinav_ros.model.config import TrainConfig
from curinav_ros.resources import config_dir

# (width, height, resolution, seed): both cell sizes, the family's size range
CASES = [(5.0, 4.0, 0.01, 3), (8.5, 6.2, 0.01, 11), (9.7, 7.9, 0.02, 5), (12.0, 12.0, 0.02, 8)]
MAX_RADIUS = 0.12  # m, the largest robot of the training randomization


def test_deterministic_for_a_seed():
    a = generate_plan("dense", 8, 6, 0.02, seed=4)
    b = generate_plan("dense", 8, 6, 0.02, seed=4)
    assert np.array_equal(a.map.occupied, b.map.occupied) and a.door_list == b.door_list
    assert not np.array_equal(a.map.occupied, generate_floorplan("dense", 8, 6, 0.02, seed=5).occupied)
    # its own seed stream: not the rooms family's map for the same arguments
    assert not np.array_equal(a.map.occupied, generate_floorplan("rooms", 8, 6, 0.02, seed=4).occupied)


@pytest.mark.parametrize(("w", "h", "res", "seed"), CASES)
def test_valid_for_training(w, h, res, seed):
    plan = generate_plan("dense", w, h, res, seed)
    grid = plan.map
    assert (grid.width, grid.height) == (round(w / res), round(h / res))
    assert check_map(grid).ok and plan.attempt == 0 and plan.repaired_cells == 0
    # dense: many rooms, and walls of 0.05 m (a thin wall is 5 cells at 0.01 m)
    assert plan.doors >= w * h / 8.0, plan.doors
    # the largest randomized robot (+ 0.01 m margin) reaches all of the free space
    r = math.ceil((MAX_RADIUS + 0.01) / res)
    labels, sizes = components(distance_sq(grid.occupied) > r * r)
    assert sizes.size == 1, sorted(sizes.tolist())[-5:]
    # the episode sampler draws pairs, short and, through the curriculum, long
    sim = SimConfig()
    task = replace(sim.task, goal_distance_max=30.0)
    sampler = EpisodeSampler(grid, replace(sim.robot, radius=MAX_RADIUS), task)
    rng = np.random.default_rng(0)
    episodes = [sampler.sample(rng) for _ in range(20)]
    assert all(
        labels[int(e.y / res), int(e.x / res)] == labels[int(e.goal_y / res), int(e.goal_x / res)]
        for e in episodes
    )
    assert max(e.geodesic for e in episodes) > 0.5 * max(w, h)


def _door_run(plan: FloorPlan, door) -> float:
    """The free width of a door on the grid: free cells along its wall through its centre."""
    grid, res = plan.map, plan.map.resolution
    u = np.array([door.ux, door.uy])
    free = ~grid.occupied
    n = 0
    for sign in (1, -1):
        t = 0.0 if sign == 1 else res
        while True:
            x, y = np.array([door.x, door.y]) + sign * t * u
            if not free[int(y / res), int(x / res)]:
                break
            n += 1
            t += res
    return n * res


@pytest.mark.parametrize(("res", "widths"), [(0.01, (0.45, 0.8)), (0.02, (0.45, 0.8)), (0.01, (0.6, 0.62))])
def test_door_widths_within_bounds(res, widths):
    dense = DenseConfig(door_width=widths)
    lo = max(widths[0], MIN_OPENING + res)  # the checks' narrowest opening plus one cell
    seen = []
    for seed in range(3):
        plan = generate_plan("dense", 9, 7, res, seed, dense=dense)
        assert plan.doors == len(plan.door_list) > 5
        for door in plan.door_list:
            assert lo - 1e-9 <= door.width <= widths[1] + 1e-9, door
            run = _door_run(plan, door)  # on the grid, within a cell of each side
            assert door.width - 2 * res - 1e-9 <= run <= door.width + 2 * res + 1e-9, (door, run)
            assert run >= 2 * MAX_RADIUS + 0.15  # the largest robot passes with room to spare
            seen.append(door.width)
    assert max(seen) - min(seen) > 0.5 * (widths[1] - lo)  # drawn over the range, not one value


def _room_graph_diameter(plan: FloorPlan) -> int:
    """Close every door, label the rooms, join the two rooms of each door: the most
    doors on a shortest walk between two rooms."""
    grid, res = plan.map, plan.map.resolution
    occ = grid.occupied.copy()
    ys, xs = (np.mgrid[0 : grid.height, 0 : grid.width] + 0.5) * res
    t = max(0.05, 2 * res)
    for d in plan.door_list:
        along = (xs - d.x) * d.ux + (ys - d.y) * d.uy
        perp = (xs - d.x) * -d.uy + (ys - d.y) * d.ux
        occ |= (np.abs(along) <= d.width / 2 + 2 * res) & (np.abs(perp) <= t / 2 + 2 * res)
    labels, sizes = components(~occ)
    edges: dict[int, set[int]] = {}
    for d in plan.door_list:
        side = [
            int(
                labels[
                    int((d.y + s * d.ux * (t / 2 + 4 * res)) / res),
                    int((d.x - s * d.uy * (t / 2 + 4 * res)) / res),
                ]
            )
            for s in (1, -1)
        ]
        assert min(side) >= 0 and side[0] != side[1], (d, side)  # a door joins two rooms
        edges.setdefault(side[0], set()).add(side[1])
        edges.setdefault(side[1], set()).add(side[0])
    rooms = [k for k in range(sizes.size) if sizes[k] * res * res > 0.05]
    assert set(edges) == set(rooms)  # every room has a door

    def farthest(a: int) -> int:
        dist = {a: 0}
        queue = deque([a])
        while queue:
            k = queue.popleft()
            for j in edges[k]:
                if j not in dist:
                    dist[j] = dist[k] + 1
                    queue.append(j)
        assert len(dist) == len(rooms)  # one building: every room reachable
        return max(dist.values())

    return max(farthest(a) for a in rooms)


def test_inner_room_depth_bounds_the_chains():
    """Every room is at most inner_room_depth doors from the first room or corridor,
    so no walk between two rooms needs more than twice that many doors."""
    deep = [_room_graph_diameter(generate_plan("dense", 9, 7, 0.02, s)) for s in range(4)]
    shallow = [
        _room_graph_diameter(generate_plan("dense", 9, 7, 0.02, s, dense=DenseConfig(inner_room_depth=1)))
        for s in range(4)
    ]
    assert max(shallow) <= 2, shallow
    assert max(deep) > 2 and max(deep) <= 2 * DenseConfig().inner_room_depth, deep


def test_config_spec_selects_the_family():
    cfg = TrainConfig.from_yaml(config_dir() / "train" / "generalist_v2_icm_entropy.yaml")
    dense = [e for e in cfg.run.maps if isinstance(e, GeneratedMaps) and e.family == "dense"]
    assert sorted(e.resolution for e in dense) == [0.01, 0.02]
    assert cfg.sim.task.goal_distance_max == 30.0 and cfg.curriculum.enabled
    stream = MapStream((dense[0],), seed=3)
    for k in range(2):
        choice = stream.choice(k)
        assert choice.family == "dense" and 5 <= choice.width <= 10 and 4 <= choice.height <= 8
        grid = choice.load()
        assert grid.resolution == 0.01 and (grid.width, grid.height) == (
            round(choice.width / 0.01),
            round(choice.height / 0.01),
        )
        plan = generate_plan("dense", choice.width, choice.height, 0.01, choice.seed, choice.clutter)
        assert np.array_equal(grid.occupied, plan.map.occupied)


def test_v2_configs_are_the_chosen_memory_plus_the_stream_and_differ_only_in_the_icm():
    """v2 = the visit-memory recipe + dense maps, 30 m goals and the pooled 1-deg scanner; its
    Entropy twin changes icm.enabled and the variant name, nothing else."""
    train = config_dir() / "train"
    v2 = TrainConfig.from_yaml(train / "generalist_v2_icm_entropy.yaml")
    memory = TrainConfig.from_yaml(train / "generalist_lstm64_visits_icm_entropy.yaml")
    assert v2.network == memory.network and v2.sim.observation == memory.sim.observation
    assert v2.sim.observation.visit_sectors > 0 and v2.network.lstm_cells == 64
    scanner = v2.sim.randomization.scanner
    assert (scanner.num_readings, scanner.fov_deg) == (185, 184.0)  # 1 deg, beyond the model's 180
    assert v2.run.maps[: len(memory.run.maps)] == memory.run.maps
    entropy = TrainConfig.from_yaml(train / "generalist_v2_entropy.yaml")
    a, b = v2.to_dict(), entropy.to_dict()
    assert (a.pop("variant"), b.pop("variant")) == ("generalist_v2_icm_entropy", "generalist_v2_entropy")
    assert (a["icm"].pop("enabled"), b["icm"].pop("enabled")) == (True, False)
    assert a == b


def test_map3_map4_cannot_be_drawn():
    """map3/map4 are 5.33 x 3.76 m: a side below DenseConfig.size, so no seed makes them."""
    assert DenseConfig().size[0] > 3.76
    with pytest.raises(
        ValueError, match=r"dense family's height must be 4-12 m \(DenseConfig.size\), got 3.7"
    ):
        generate_floorplan("dense", 5.33, 3.76, 0.01, seed=0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"door_width": (0.3, 0.8)}, r"DenseConfig.door_width: .* 0.45 <= lo .* got \(0.3, 0.8\)"),
        ({"door_width": (0.8, 0.5)}, r"DenseConfig.door_width: .* got \(0.8, 0.5\)"),
        ({"closet_probability": 1.5}, r"DenseConfig.closet_probability: expected 0-1, got 1.5"),
        ({"inner_room_depth": 0}, r"DenseConfig.inner_room_depth: expected an integer >= 1, got 0"),
        ({"inner_room_depth": 2.5}, r"DenseConfig.inner_room_depth: expected an integer >= 1, got 2.5"),
        ({"size": (4.0, 200.0)}, r"DenseConfig.size: .* got \(4.0, 200.0\)"),
        ({"resolution": (0.005, 0.02)}, r"DenseConfig.resolution: .* got \(0.005, 0.02\)"),
    ],
)
def test_bad_parameters_name_field_and_value(kwargs, message):
    with pytest.raises(ValueError, match=message):
        DenseConfig(**kwargs)


def test_bad_arguments_and_specs_name_field_and_value():
    with pytest.raises(ValueError, match=r"--size: the dense family's width must be 4-12 m .*got 20"):
        generate_floorplan("dense", 20, 8, 0.01)
    with pytest.raises(ValueError, match=r"--resolution: the dense family needs 0.01-0.02 m .*got 0.05"):
        generate_floorplan("dense", 8, 6, 0.05)
    spec = {"family": "dense", "width": [5, 10], "height": [4, 8], "resolution": 0.01}
    assert parse_map_entry(spec, "run.maps[5]").family == "dense"
    with pytest.raises(ConfigError, match=r"run.maps\[5\].width: \[5, 20\] m is outside the dense .* 4-12 m"):
        parse_map_entry({**spec, "width": [5, 20]}, "run.maps[5]")
    with pytest.raises(ConfigError, match=r"run.maps\[5\].resolution: the dense .* 0.01-0.02 .*got 0.05"):
        parse_map_entry({**spec, "resolution": 0.05}, "run.maps[5]")
