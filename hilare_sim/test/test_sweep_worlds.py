"""The sweep's random worlds (hilare_sim.sweep_worlds), without ROS."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from hilare.models.collision import clearance
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare_sim.sweep_worlds import (
    CORNER_CLEARANCE,
    DOOR_WIDTH,
    END_CLEARANCE,
    PATH_CLEARANCE,
    SweepWorld,
    generate,
    path_clearances,
    path_is_clear,
    problems,
)

ROBOT = load_profile("hilare2")
SEEDS = range(30)


@pytest.fixture(scope="module")
def worlds() -> dict[tuple[str, int], SweepWorld]:
    return {(preset, seed): generate(seed, preset) for preset in ("full", "short")
            for seed in SEEDS}


@pytest.mark.parametrize("preset", ["full", "short"])
def test_the_same_seed_gives_the_same_world(preset: str) -> None:
    for seed in (0, 7, 123456):
        a, b = generate(seed, preset), generate(seed, preset)
        assert a == b
        assert a.world_dict() == b.world_dict()


def test_different_seeds_give_different_worlds(worlds: dict[tuple[str, int], SweepWorld]
                                               ) -> None:
    for preset in ("full", "short"):
        dicts = [worlds[preset, s].world_dict()["obstacles"] for s in SEEDS]
        starts = {worlds[preset, s].start for s in SEEDS}
        assert len(starts) == len(SEEDS)
        assert all(dicts[i] != dicts[j] for i in range(len(dicts)) for j in range(i))


def test_start_goal_and_path_are_clear(worlds: dict[tuple[str, int], SweepWorld]) -> None:
    for (preset, seed), w in worlds.items():
        assert problems(w, ROBOT) == [], (preset, seed)
        known = shapely.union_all(w.world(known_only=True).polygons())
        every = shapely.union_all(w.world().polygons())
        c = path_clearances(ROBOT, w.path, known)
        assert c["legs"] >= PATH_CLEARANCE and c["blended"] >= PATH_CLEARANCE, (seed, c)
        assert c["corners"] >= CORNER_CLEARANCE, (seed, c)
        gap = ROBOT.footprint_radius() + END_CLEARANCE
        assert Point(w.start[:2]).distance(every) >= gap - 1e-6
        assert Point(w.goal).distance(every) >= gap - 1e-6
        # the simulator accepts the start (every obstacle, the start heading)
        world = World.from_dict(w.world_dict())
        assert clearance(ROBOT, Pose2D(*w.start), world) >= END_CLEARANCE
        first = np.subtract(w.path[1], w.path[0])
        assert math.isclose(w.start[2], math.atan2(first[1], first[0]), abs_tol=1e-3)
        assert w.path[0] == w.start[:2] and w.path[-1] == w.goal


def test_doors_unknown_boxes_and_every_kind_of_plan_occur(
        worlds: dict[tuple[str, int], SweepWorld]) -> None:
    full = [worlds["full", s] for s in SEEDS]
    doors = [w.door for w in full if w.door is not None]
    assert 5 <= len(doors) <= 25
    assert all(DOOR_WIDTH[0] <= d.width <= DOOR_WIDTH[1] for d in doors)
    assert {w.plan for w in full} >= {"straight", "door", "waypoint"}
    assert all(any(not b.known for b in w.boxes) for w in full)
    # the door worlds put the start and the goal on either side of the wall
    for w in full:
        if w.door is not None:
            assert (w.start[0] - w.door.x) * (w.goal[0] - w.door.x) < 0
    # some unknown box lies across the planned path's swept width (what Avoid / Band are for)
    crossed = 0
    for w in full:
        swept = shapely.LineString(w.path).buffer(0.375)
        crossed += any(not b.known and b.polygon().intersects(swept) for b in w.boxes)
    assert crossed >= 5


def test_a_path_through_a_known_box_is_refused() -> None:
    box = shapely.box(2.0, -0.3, 2.6, 0.3)
    assert not path_is_clear(ROBOT, [(0.0, 0.0), (5.0, 0.0)], box)
    assert path_is_clear(ROBOT, [(0.0, 0.0), (5.0, 0.0)], shapely.box(2.0, 1.0, 2.6, 1.6))
    # a 1.00 m door: the 0.75 m robot passes with 0.125 m each side, only straight through
    jambs = shapely.union_all([shapely.LineString([(3, -3), (3, -0.5)]),
                               shapely.LineString([(3, 0.5), (3, 3)])])
    assert path_is_clear(ROBOT, [(0.0, 0.0), (6.0, 0.0)], jambs)
    assert not path_is_clear(ROBOT, [(0.0, 0.0), (6.0, 0.6)], jambs)
    # turning on the spot next to the jamb sweeps the footprint's corners into it
    assert not path_is_clear(ROBOT, [(0.0, 0.0), (2.9, 0.0), (2.9, -2.0)], jambs)


def test_the_world_file_round_trips(tmp_path: Path) -> None:
    w = generate(3, "full")
    path = w.write(tmp_path / "w.yaml")
    loaded = World.from_yaml(path)
    direct = World.from_dict(w.world_dict())
    assert [o.name for o in loaded.obstacles] == [o.name for o in direct.obstacles]
    for a, b in zip(loaded.obstacles, direct.obstacles, strict=True):
        assert a.known == b.known and np.allclose(a.points, b.points)
    assert len(loaded.subset(True)) == len(loaded) - sum(not b.known for b in w.boxes)
    assert w.summary()["path_length"] == pytest.approx(w.path_length)
