"""Bubble band of chapter 6 (digest T6.1-T6.6): creation, internal forces, repulsion, safety."""

import math

import numpy as np
import pytest
from shapely.geometry import Point, box

from hilare.models.robot import load_profile
from hilare_band.bubble_band import (
    BubbleBand,
    BubbleBandParams,
    BubbleBandStatus,
    InfeasibleBandError,
)
from hilare_band.metrics import DiffDriveMetric, ReedsSheppMetric
from hilare_band.obstacles import ObstacleSet, PolygonShape
from hilare_band.pieces import path_length


def _room(width: float, height: float) -> ObstacleSet:
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    return ObstacleSet.from_segments(corners, corners[1:] + corners[:1])


# T6.1: room 30 × 15, two grown boxes leaving a door y ∈ [5.5, 9.5]
DOOR_WORLD = _room(30, 15).merged(
    ObstacleSet.from_polygons([box(12, 0, 18, 5.5), box(12, 9.5, 18, 15)])
)
METRIC = ReedsSheppMetric(1.0)


def _planner_path() -> np.ndarray:
    pts = np.array([(2, 7.5), (8, 4), (11, 7.5), (19, 7.5), (23, 11), (28, 7.5)], float)
    heading = np.zeros(len(pts))
    seg = np.diff(pts, axis=0)
    heading[1:-1] = np.arctan2(seg[1:, 1], seg[1:, 0])  # segment directions: infeasible corners
    return np.column_stack([pts, heading])


def _band(**changes: float) -> BubbleBand:
    params = BubbleBandParams.for_turning_radius(1.0, **changes)
    return BubbleBand.from_path(_planner_path(), METRIC, DOOR_WORLD, params)


def _path_is_free_and_feasible(band: BubbleBand) -> None:
    pieces = band.pieces()
    for pc in pieces:
        assert pc.kind.value in "SLR"
        assert abs(pc.curvature) <= 1.0 / METRIC.turning_radius + 1e-9
    samples = band.sample_path(0.05)
    assert METRIC.free_radius(samples, band.prepared).distance.min() > 0.0
    assert band.containing_bubble_excess(samples).max() <= 1e-9  # T6.5


def test_initial_band_covers_the_planner_path() -> None:
    band = _band()
    c, r = band.centres, band.radii
    # every centre after the first lies in the previous bubble; every pair is connected
    d = METRIC.distance(c[:-1], c[1:])
    assert np.all(d[:-1] < r[:-2])
    assert np.all(d <= r[:-1] + r[1:])
    assert band.is_connected()
    assert not band.movable[0] and not band.movable[-1]  # fixed start and goal bubbles
    assert np.allclose(c[-1], [28, 7.5, 0])
    assert r.min() >= METRIC.minimum_radius
    assert r.min() >= 1.9 and r.max() <= 5.7  # the digest's reference radii 2.0-5.6
    door = c[(c[:, 0] > 12) & (c[:, 0] < 18)]
    assert door.size and np.all(np.abs(door[:, 1] - 7.5) < 2.0)
    _path_is_free_and_feasible(band)


def test_internal_forces_shorten_and_thin_out_the_band_without_oscillation() -> None:
    band = _band(repulsion_gain=0.0, barrier_gain=0.0)
    length0, count0 = band.length(), band.size
    counts = []
    for _ in range(400):
        report = band.update()
        counts.append(report.bubbles)
        if report.status is BubbleBandStatus.CONVERGED:
            break
    assert report.status is BubbleBandStatus.CONVERGED
    assert report.length < length0 - 2.0  # 29.6 m → about the straight 26 m
    assert report.bubbles < count0
    assert report.connected
    d = band.adjacent_distances()
    # connected with the ε_c margin, and no bubble is redundant (hysteresis 6.6)
    assert np.all(d <= band.radii[:-1] + band.radii[1:] - band.params.connection_margin)
    skip = METRIC.distance(band.centres[:-2], band.centres[2:])
    assert np.all(skip > band.radii[:-2] + band.radii[2:] - band.params.overlap_margin)
    # no create/delete oscillation: the count settles and stays
    assert len(set(counts[-40:])) == 1
    _path_is_free_and_feasible(band)


def test_repulsion_increases_the_radii_and_keeps_the_door() -> None:
    without = _band(influence_distance=3.0, repulsion_gain=0.0)
    with_rep = _band(influence_distance=3.0, repulsion_gain=1.0)
    without.run(400)
    with_rep.run(400)
    assert with_rep.radii.mean() > without.radii.mean()
    door = with_rep.centres[(with_rep.centres[:, 0] > 12) & (with_rep.centres[:, 0] < 18)]
    assert door.size and np.all((door[:, 1] > 5.5) & (door[:, 1] < 9.5))  # homotopy kept
    # in the door the repulsion turns the bubbles along it (largest d_cs at heading 0)
    assert np.abs(door[:, 2]).max() < np.abs(
        without.centres[(without.centres[:, 0] > 12) & (without.centres[:, 0] < 18), 2]
    ).max()
    _path_is_free_and_feasible(with_rep)


def test_an_unknown_box_deforms_the_band_which_stays_connected_and_free() -> None:
    band = _band(influence_distance=3.0)
    band.run(400)
    before = band.centres.copy()
    new_box = ObstacleSet.from_polygons([box(20.0, 4.0, 23.0, 5.9)])
    band.set_obstacles(DOOR_WORLD.merged(new_box))
    assert band.status is BubbleBandStatus.DEFORMING
    report = band.run(600)
    assert report.status is not BubbleBandStatus.BLOCKED
    assert report.connected and report.min_radius >= METRIC.minimum_radius
    near_new = lambda c: c[(c[:, 0] > 19.5) & (c[:, 0] < 23.5)]  # noqa: E731
    assert near_new(band.centres)[:, 1].mean() > near_new(before)[:, 1].mean() + 0.05
    _path_is_free_and_feasible(band)


def test_a_wall_across_the_band_gives_a_valid_band_or_blocked() -> None:
    band = _band()
    band.run(300)
    wall = ObstacleSet.from_polygons([box(20.6, 4.6, 21.4, 9.2)])  # T6.4
    band.set_obstacles(DOOR_WORLD.merged(wall))
    report = band.run(300)
    if report.status is BubbleBandStatus.BLOCKED:
        assert band.update().status is BubbleBandStatus.BLOCKED
    else:
        assert report.connected and report.min_radius >= METRIC.minimum_radius
        _path_is_free_and_feasible(band)


def test_a_loop_around_a_pillar_is_detected_and_cut_only_on_request() -> None:
    world = _room(20, 20).merged(ObstacleSet.from_polygons([Point(10, 10).buffer(0.3)]))
    angles = np.linspace(-math.pi / 2, 1.5 * math.pi, 60)
    circle = np.column_stack([10 + 4 * np.cos(angles), 10 + 4 * np.sin(angles)])
    path = np.vstack([[[3.0, 6.0]], [[10.0, 6.0]], circle[1:], [[17.0, 6.0]]])
    params = BubbleBandParams.for_turning_radius(1.0, repulsion_gain=0.0)
    band = BubbleBand.from_path(path, METRIC, world, params)
    assert band.detect_loops()
    band.update()
    assert band.loops  # reported, not cut: the upper level decides (§6.5)
    i, j = band.loops[0]
    size = band.size
    removed = band.cut_loop(i, j)
    assert removed == j - i - 1 > 0
    assert band.size == size - removed
    assert band.is_connected()
    with pytest.raises(ValueError, match="not a detected loop"):
        band.cut_loop(0, 1)


def test_advancing_the_start_keeps_the_band_connected() -> None:
    band = _band()
    band.run(200)
    total = path_length(band.pieces())
    new_start = band.advance_start(3.0)
    assert not band.movable[0]
    assert np.allclose(band.centres[0], new_start)
    assert path_length(band.pieces()) == pytest.approx(total - 3.0, abs=0.05)
    assert band.is_connected()
    with pytest.raises(ValueError, match="advance length"):
        band.advance_start(1e3)


def test_diff_drive_band_for_hilare2() -> None:
    profile = load_profile("hilare2")
    metric = DiffDriveMetric.for_profile(profile)
    world = _room(12, 8).merged(ObstacleSet.from_polygons([box(5.5, 0.0, 6.5, 4.5)]))
    path = [(1.5, 2.0), (3.0, 6.0), (9.0, 6.0), (10.5, 2.0)]
    params = BubbleBandParams(influence_distance=1.0, connection_margin=0.02,
                              overlap_margin=0.1, path_spacing=0.05)
    band = BubbleBand.from_path(path, metric, world, params)
    length0 = band.length()
    report = band.run(400)
    assert report.connected and report.status is not BubbleBandStatus.BLOCKED
    assert report.length < length0
    samples = band.sample_path(0.05)
    shape = PolygonShape.from_profile(profile)
    assert not shape.clearance(samples, world).colliding.any()
    assert band.containing_bubble_excess(samples).max() <= 1e-9


def test_bad_inputs_are_refused_with_clear_messages() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        BubbleBand.from_path([(1.0, 1.0)], METRIC, DOOR_WORLD)
    with pytest.raises(ValueError, match="finite"):
        BubbleBand.from_path([(1.0, 1.0), (math.inf, 3.0)], METRIC, DOOR_WORLD)
    with pytest.raises(InfeasibleBandError, match="R_min") as info:
        BubbleBand.from_path([(2, 7.5), (28, 3)], METRIC, DOOR_WORLD)  # through a box
    assert "free radius" in str(info.value) or "too close" in str(info.value)
    with pytest.raises(ValueError, match="hysteresis"):
        BubbleBandParams(connection_margin=0.3, overlap_margin=0.2)
    with pytest.raises(ValueError, match="Annex C"):
        BubbleBandParams(dt=0.8)
    with pytest.raises(ValueError, match="must exceed R_min"):
        BubbleBand.from_path(_planner_path(), METRIC, DOOR_WORLD,
                             BubbleBandParams(influence_distance=1.0))
