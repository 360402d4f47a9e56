"""Obstacle sets and the vectorised free distances (agreement with hilare.models.collision)."""

import math

import numpy as np
import pytest
from shapely.geometry import box

from hilare.models.collision import clearance, collides
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare_band.obstacles import (
    DiscShape,
    ObstacleSet,
    PolygonShape,
    chords_blocked,
    point_clearance,
)


def test_footprint_clearance_matches_shapely_and_its_gradient() -> None:
    world = World.from_yaml("empty_room")
    profile = load_profile("hilare2")
    obstacles = ObstacleSet.from_world(world)
    shape = PolygonShape.from_profile(profile)
    rng = np.random.default_rng(3)
    configs = np.column_stack(
        [rng.uniform(0, 6, 300), rng.uniform(0, 5, 300), rng.uniform(-math.pi, math.pi, 300)]
    )
    result = shape.clearance(configs, obstacles)
    expected = np.array([clearance(profile, Pose2D(*q), world) for q in configs])
    hit = np.array([collides(profile, Pose2D(*q), world) for q in configs])
    assert np.allclose(result.distance, expected, atol=1e-12)
    assert np.array_equal(result.colliding, hit)
    assert 0 < hit.sum() < 300
    h = 1e-6
    free = ~result.colliding
    for k in range(3):
        dv = np.zeros(3)
        dv[k] = h
        fd = (shape.clearance(configs + dv, obstacles).distance
              - shape.clearance(configs - dv, obstacles).distance) / (2 * h)
        assert np.abs(fd - result.gradient[:, k])[free].max() < 1e-6


def test_inside_a_solid_collides_and_points_out() -> None:
    obstacles = ObstacleSet.from_polygons([box(0, 0, 4, 2)])
    res = point_clearance(np.array([[2.0, 1.8], [5.0, 1.0]]), obstacles)
    assert res.colliding.tolist() == [True, False]
    assert res.gradient[0, :2] == pytest.approx([0.0, 1.0])  # nearest edge is the top one
    assert res.distance[1] == pytest.approx(1.0)
    disc = DiscShape(0.5).clearance(np.array([[5.0, 1.0, 0.0], [6.0, 1.0, 0.0]]), obstacles)
    assert disc.distance.tolist() == pytest.approx([0.5, 1.5])


def test_grown_obstacles_contain_every_point_within_the_radius() -> None:
    obstacles = ObstacleSet.from_segments([[0.0, 0.0]], [[3.0, 0.0]]).merged(
        ObstacleSet.from_points([[6.0, 0.0]])
    )
    grown = obstacles.grown(0.5)
    rng = np.random.default_rng(0)
    pts = rng.uniform([-1, -1], [7, 1], (2000, 2))
    near = point_clearance(pts, obstacles).distance <= 0.5
    assert np.all(grown.inside_solid(pts[near]))
    far = point_clearance(pts, obstacles).distance > 0.55
    assert not np.any(grown.inside_solid(pts[far]))


def test_chords_crossing_a_wall_are_found() -> None:
    wall = ObstacleSet.from_segments([[1.0, -1.0]], [[1.0, 1.0]])
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [1.5, 0.0], [1.5, 2.0]])
    assert chords_blocked(pts, wall).tolist() == [False, True, False]


def test_bad_obstacles_are_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        ObstacleSet.from_segments([[0.0, math.nan]], [[1.0, 0.0]])
    with pytest.raises(ValueError, match="shape"):
        ObstacleSet.from_segments([[0.0, 0.0]], [[1.0, 0.0], [2.0, 0.0]])
    with pytest.raises(ValueError, match="radius"):
        DiscShape(-1.0)
    with pytest.raises(ValueError, match="vertices"):
        PolygonShape(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="growth"):
        ObstacleSet.empty().grown(math.inf)


def test_no_obstacle_gives_infinite_clearance() -> None:
    res = PolygonShape.from_profile(load_profile("hilare2")).clearance(
        np.zeros((2, 3)), ObstacleSet.empty()
    )
    assert np.all(np.isinf(res.distance)) and not res.colliding.any()


def test_pruning_far_segments_changes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Per-configuration pruning of the segments (enclosing-radius bound) gives the dense
    computation's distances, gradients, collisions and witnesses exactly, ties included."""
    import hilare_band.obstacles as obstacles_module

    rng = np.random.default_rng(7)
    crates = [box(x, y, x + 0.3, y + 0.3) for x, y in rng.uniform(0.0, 20.0, (25, 2))]
    world = ObstacleSet.from_segments([[0.0, 0.0], [0.0, 3.0]], [[20.0, 0.0], [20.0, 3.0]])
    obstacles = world.merged(ObstacleSet.from_polygons(crates))
    assert len(obstacles) > 8 * obstacles_module.PRUNE_MIN_SEGMENTS
    shape = PolygonShape.from_profile(load_profile("hilare2"))
    configs = np.column_stack([rng.uniform(0.0, 20.0, 1500), rng.uniform(-0.5, 20.5, 1500),
                               rng.uniform(-math.pi, math.pi, 1500)])
    configs[:50, 1] = 1.5  # midway between the two long walls: ties between them
    configs[:50, 2] = 0.0
    pruned = shape.clearance(configs, obstacles)
    monkeypatch.setattr(obstacles_module, "PRUNE_MIN_SEGMENTS", 10**9)
    dense = shape.clearance(configs, obstacles)
    assert np.array_equal(pruned.colliding, dense.colliding)
    assert 0 < int(dense.colliding.sum()) < len(configs)
    for name in ("distance", "gradient", "witness"):
        assert np.array_equal(getattr(pruned, name), getattr(dense, name)), name
