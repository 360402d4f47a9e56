"""ObstacleSet (NaN rows counted and dropped) and the exact body distances (against shapely)."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from hilare_avoid.obstacles import (
    BodyBox,
    ObstacleSet,
    body_distances,
    point_body_distances,
    segment_body_distances,
    segment_contact_candidates,
    segment_geometry,
)

FRONT, BACK, HALF_WIDTH = 0.45, 0.45, 0.375
BODY = Polygon(
    [[FRONT, HALF_WIDTH], [-BACK, HALF_WIDTH], [-BACK, -HALF_WIDTH], [FRONT, -HALF_WIDTH]]
)


def test_body_box_comes_from_the_profile(profile) -> None:
    box = BodyBox.from_profile(profile)
    assert (box.front, box.back, box.half_width) == (0.45, 0.45, 0.375)


def test_segment_distances_match_shapely() -> None:
    rng = np.random.default_rng(7)
    segments = rng.uniform(-2.0, 2.0, (4000, 4))
    d, normal = segment_body_distances(FRONT, BACK, HALF_WIDTH, segments)
    expected = shapely.distance(BODY, shapely.linestrings(segments.reshape(-1, 2, 2)))
    np.testing.assert_allclose(d, expected, atol=1e-9)
    assert (d == 0.0).sum() > 100           # the sample does include intersecting segments
    np.testing.assert_allclose(np.hypot(*normal.T), 1.0, atol=1e-12)


def test_point_distances_match_shapely_including_inside_points() -> None:
    rng = np.random.default_rng(8)
    points = rng.uniform(-2.0, 2.0, (4000, 2))
    d, normal = point_body_distances(FRONT, BACK, HALF_WIDTH, points)
    np.testing.assert_allclose(d, shapely.distance(BODY, shapely.points(points)), atol=1e-9)
    np.testing.assert_allclose(np.hypot(*normal.T), 1.0, atol=1e-12)


def test_normals_point_from_the_obstacle_to_the_robot() -> None:
    # translating the body a little along the normal moves it away from the obstacle
    rng = np.random.default_rng(9)
    segments = rng.uniform(-2.0, 2.0, (500, 4))
    d, normal = segment_body_distances(FRONT, BACK, HALF_WIDTH, segments)
    apart = d > 1e-3
    step = 1e-4
    moved = segments[apart] - np.tile(step * normal[apart], 2)   # obstacle moves by −n·step
    d_moved, _ = segment_body_distances(FRONT, BACK, HALF_WIDTH, moved)
    np.testing.assert_allclose(d_moved - d[apart], step, atol=1e-7)


def test_an_inside_point_is_pushed_out_through_the_nearest_face() -> None:
    d, normal = point_body_distances(FRONT, BACK, HALF_WIDTH, np.array([[0.40, 0.0], [0.0, -0.35]]))
    assert d.tolist() == [0.0, 0.0]
    np.testing.assert_array_equal(normal, [[-1.0, 0.0], [0.0, 1.0]])


def test_contact_candidates_hold_the_closest_pair() -> None:
    rng = np.random.default_rng(10)
    segments = rng.uniform(-2.0, 2.0, (300, 4))
    d, _ = segment_body_distances(FRONT, BACK, HALF_WIDTH, segments)
    gaps, normals, points = segment_contact_candidates(FRONT, BACK, HALF_WIDTH, segments)
    assert gaps.shape == (1800,) and normals.shape == points.shape == (1800, 2)
    apart = d > 0.0
    np.testing.assert_allclose(gaps.reshape(-1, 6).min(axis=1)[apart], d[apart], atol=1e-12)
    # every candidate body point of a pair apart lies on the body outline
    outside = gaps > 0.0
    assert np.all(shapely.distance(BODY.exterior, shapely.points(points[outside])) < 1e-9)


@pytest.mark.parametrize("count", [1, 3, 8, 20, 60])
def test_segment_geometry_equals_the_vectorised_reference(count: int) -> None:
    # the compiled loop gives the numbers of the vectorised reference
    rng = np.random.default_rng(11 + count)
    horizon = 0.6
    touched = 0
    for _ in range(40):
        segments = rng.uniform(-1.5, 1.5, (count, 4))
        d, normal, (gaps, normals, points) = segment_geometry(
            FRONT, BACK, HALF_WIDTH, segments, horizon
        )
        d_ref, normal_ref = segment_body_distances(FRONT, BACK, HALF_WIDTH, segments)
        gaps_ref, normals_ref, points_ref = segment_contact_candidates(
            FRONT, BACK, HALF_WIDTH, segments
        )
        near = np.repeat(d_ref < horizon, 6)
        np.testing.assert_allclose(d, d_ref, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(normal, normal_ref, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(gaps, gaps_ref[near], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(normals, normals_ref[near], rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(points, points_ref[near], rtol=0.0, atol=1e-12)
        touched += int((d == 0.0).sum())
    assert touched > 0                      # the sample does include intersecting segments


def test_body_distances_dispatches_on_the_shape_and_refuses_others() -> None:
    d_seg, _ = body_distances(FRONT, BACK, HALF_WIDTH, [[1.0, -1.0, 1.0, 1.0]])
    d_pt, _ = body_distances(FRONT, BACK, HALF_WIDTH, [[1.0, 0.0]])
    assert d_seg[0] == pytest.approx(0.55) and d_pt[0] == pytest.approx(0.55)
    with pytest.raises(ValueError, match=r"\(n, 4\) segments or \(m, 2\) points"):
        body_distances(FRONT, BACK, HALF_WIDTH, np.zeros((3, 3)))


def test_from_arrays_drops_and_counts_non_finite_rows() -> None:
    obstacles = ObstacleSet.from_arrays(
        [[1, 0, 1, 1], [math.nan, 0, 1, 1], [2, 0, 2, math.inf]],
        [[1, 1], [math.nan, 2]],
        segment_known=[True, False, True],
    )
    assert obstacles.rejected == 3
    assert obstacles.segments.tolist() == [[1.0, 0.0, 1.0, 1.0]]
    assert obstacles.segment_known.tolist() == [True]
    assert obstacles.points.tolist() == [[1.0, 1.0]]
    assert obstacles.point_known.tolist() == [False]     # unknown by default


def test_degenerate_segments_become_points() -> None:
    obstacles = ObstacleSet.from_arrays([[1, 1, 1, 1]], None, segment_known=[True])
    assert obstacles.segments.shape == (0, 4)
    assert obstacles.points.tolist() == [[1.0, 1.0]] and obstacles.point_known.tolist() == [True]


def test_concatenate_and_empty() -> None:
    a = ObstacleSet.from_arrays([[1, 0, 1, 1]], [[math.nan, 0]])
    b = ObstacleSet.from_arrays(None, [[2, 2]], point_known=[True])
    both = ObstacleSet.concatenate([a, b, ObstacleSet.empty()])
    assert len(both) == 2 and both.rejected == 1 and both.point_known.tolist() == [True]
    assert len(ObstacleSet.concatenate([])) == 0


@pytest.mark.parametrize(
    ("segments", "points", "message"),
    [
        ([[1, 2, 3]], None, "segments must have shape"),
        (None, [[1, 2, 3]], "points must have shape"),
    ],
)
def test_malformed_arrays_are_refused(segments, points, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ObstacleSet.from_arrays(segments, points)


def test_flags_of_the_wrong_length_are_refused() -> None:
    with pytest.raises(ValueError, match="segment_known must have shape"):
        ObstacleSet.from_arrays([[1, 0, 1, 1]], None, segment_known=[True, False])


def test_a_run_of_leftover_points_is_one_obstacle_at_its_nearest_point() -> None:
    # the last 10 cm of a wall 0.2 m beside the body, seen by the laser as 21 points, then an
    # isolated point ahead: two obstacles, each at its shortest distance (eqs. 1.5, 1.8)
    body = BodyBox(front=0.45, back=0.45, half_width=0.375)
    wall = np.column_stack([np.linspace(0.40, 0.50, 21), 0.575 + 0.01 * np.sin(np.arange(21))])
    pole = np.array([[1.5, 0.0]])
    obstacles = ObstacleSet.from_arrays(points=np.vstack([wall, pole]))
    reduced = obstacles.nearest_point_per_run(body, gap=0.15)
    d_all, _ = point_body_distances(body.front, body.back, body.half_width, wall)
    assert reduced.points.shape == (2, 2)
    np.testing.assert_array_equal(reduced.points[0], wall[int(np.argmin(d_all))])
    np.testing.assert_array_equal(reduced.points[1], pole[0])
    assert reduced.point_known.shape == (2,)
    # gap 0 keeps one term per measure (eq. 1.9 literally)
    assert obstacles.nearest_point_per_run(body, gap=0.0) is obstacles
