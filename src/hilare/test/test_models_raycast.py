"""The ray caster against a shapely reference, and its degenerate cases, without ROS.

Each test runs both the compiled caster (:func:`cast`) and its numpy reference
(:func:`cast_numpy`); ``test_models_range_kernels.py`` compares the two directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

from hilare.models import raycast
from hilare.models.raycast import RayHits, cast, cast_numpy
from hilare.models.world import SegmentSet

TOL = 1e-9
Caster = Callable[..., RayHits]


@pytest.fixture(params=[cast, cast_numpy], ids=["kernel", "numpy"])
def caster(request: pytest.FixtureRequest) -> Caster:
    """Each implementation in turn."""
    impl: Caster = request.param
    return impl


def reference_distances(
    origins: np.ndarray, angles: np.ndarray, segs: SegmentSet, max_range: float
) -> np.ndarray:
    """(N, M) distance from each ray origin to its intersection with each segment, by shapely."""
    n, m = len(angles), len(segs)
    ends = origins + max_range * np.stack([np.cos(angles), np.sin(angles)], 1)
    rays = np.array([LineString([o, e]) for o, e in zip(origins, ends, strict=True)])
    lines = np.array([LineString([s, e]) for s, e in zip(segs.starts, segs.ends, strict=True)])
    inter = shapely.intersection(rays[:, None], lines[None, :])
    pts = np.array([Point(o) for o in origins])
    dist = shapely.distance(np.broadcast_to(pts[:, None], (n, m)), inter)
    return np.where(shapely.is_empty(inter), np.inf, dist)


def reference(
    origins: np.ndarray, angles: np.ndarray, segs: SegmentSet, max_range: float
) -> np.ndarray:
    """Nearest intersection distance per ray (inf if none), by shapely."""
    return reference_distances(origins, angles, segs, max_range).min(axis=1)


def random_world(rng: np.random.Generator, m: int, size: float = 10.0) -> SegmentSet:
    starts = rng.uniform(-size / 2, size / 2, (m, 2))
    ends = starts + rng.uniform(-2.0, 2.0, (m, 2))
    return SegmentSet.from_arrays(starts, ends, smooth=rng.random(m) < 0.3)


def check_against_reference(hits: RayHits, origins: np.ndarray, angles: np.ndarray,
                            segs: SegmentSet, max_range: float) -> int:
    dist = reference_distances(origins, angles, segs, max_range)
    ref = dist.min(axis=1)
    finite = np.isfinite(ref)
    assert np.array_equal(np.isfinite(hits.ranges), finite)
    assert np.max(np.abs(hits.ranges[finite] - ref[finite]), initial=0.0) <= TOL
    assert np.all(hits.segment[~finite] == -1)
    # the segment reported is one at the reference distance (ties at shared points allowed)
    rows = np.flatnonzero(finite)
    assert np.all(np.abs(dist[rows, hits.segment[rows]] - ref[rows]) <= TOL)
    # incidence, from the segment normal computed independently
    e = segs.ends[hits.segment[finite]] - segs.starts[hits.segment[finite]]
    normal = np.stack([-e[:, 1], e[:, 0]], 1) / np.linalg.norm(e, axis=1)[:, None]
    d = np.stack([np.cos(angles[finite]), np.sin(angles[finite])], 1)
    expected = np.arccos(np.clip(np.abs(np.sum(d * normal, axis=1)), 0.0, 1.0))
    assert np.allclose(hits.incidence[finite], expected, atol=1e-7)
    assert np.all((hits.incidence[finite] >= 0.0) & (hits.incidence[finite] <= math.pi / 2))
    assert np.all(np.isnan(hits.incidence[~finite]))
    return int(finite.sum())


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_shared_origin_scan_matches_shapely_on_random_worlds(seed: int, caster: Caster) -> None:
    rng = np.random.default_rng(seed)
    segs = random_world(rng, 120, size=20.0)
    origin = rng.uniform(-1.0, 1.0, 2)
    angles = np.linspace(-math.pi, math.pi, 361) + rng.uniform(0, 0.01)
    hits = caster(origin, angles, segs, 6.0)
    n_hit = check_against_reference(hits, np.tile(origin, (361, 1)), angles, segs, 6.0)
    assert 50 < n_hit < 361  # a meaningful mix of hits and misses


def test_numpy_angular_pairing_and_broadcasting_give_the_same_hits(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(7)
    segs = random_world(rng, 200, size=16.0)
    angles = np.linspace(-math.pi / 2, math.pi / 2, 361)
    paired = cast_numpy(np.zeros(2), angles, segs, 8.0)
    pairs = raycast._angular_pairs(angles, segs.starts.T, (segs.ends - segs.starts).T, 0.0)
    assert pairs is not None
    monkeypatch.setattr(raycast, "FAN_MAX_FILL", 0.0)  # forces the broadcasting path
    dense = cast_numpy(np.zeros(2), angles, segs, 8.0)
    assert np.array_equal(paired.segment, dense.segment)
    assert np.allclose(paired.ranges, dense.ranges, rtol=0.0, atol=1e-12)
    assert np.isfinite(paired.ranges).sum() > 300


@pytest.mark.parametrize("seed", [20, 21])
def test_clustered_origins_like_a_sonar_ring_match_shapely(seed: int, caster: Caster) -> None:
    rng = np.random.default_rng(seed)
    segs = random_world(rng, 150, size=16.0)
    centre = rng.uniform(-1.0, 1.0, 2)
    heading = rng.uniform(-math.pi, math.pi, 32)
    mounts = centre + 0.5 * np.stack([np.cos(heading), np.sin(heading)], 1)
    origins = np.repeat(mounts, 5, axis=0)
    angles = (heading[:, None] + np.radians([-15, -7.5, 0, 7.5, 15])[None, :]).reshape(-1)
    ref_centre = 0.5 * (origins.min(axis=0) + origins.max(axis=0))
    spread = float(np.max(np.hypot(*(origins - ref_centre).T)))
    pairs = raycast._angular_pairs(angles, (segs.starts - ref_centre).T,
                                   (segs.ends - segs.starts).T, spread)
    assert pairs is not None  # the angular pairing path is the one exercised
    hits = caster(origins, angles, segs, 4.0)
    assert check_against_reference(hits, origins, angles, segs, 4.0) > 60


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_per_ray_origins_match_shapely_on_random_worlds(seed: int, caster: Caster) -> None:
    rng = np.random.default_rng(seed)
    segs = random_world(rng, 80)
    origins = rng.uniform(-3.0, 3.0, (160, 2))
    angles = rng.uniform(-math.pi, math.pi, 160)
    hits = caster(origins, angles, segs, 4.0)
    n_hit = check_against_reference(hits, origins, angles, segs, 4.0)
    assert n_hit > 30


def test_shared_and_per_ray_origins_agree_far_from_the_frame_origin(caster: Caster) -> None:
    rng = np.random.default_rng(5)
    offset = np.array([1500.0, -800.0])
    local = random_world(rng, 60)
    segs = SegmentSet.from_arrays(local.starts + offset, local.ends + offset)
    origin = offset + np.array([0.2, -0.1])
    angles = np.linspace(-math.pi / 2, math.pi / 2, 361)
    fan = caster(origin, angles, segs, 8.0)
    dense = caster(np.tile(origin, (361, 1)), angles, segs, 8.0)
    assert np.array_equal(fan.segment, dense.segment)
    finite = np.isfinite(fan.ranges)
    assert finite.sum() > 100
    assert np.max(np.abs(fan.ranges[finite] - dense.ranges[finite])) <= TOL
    check_against_reference(fan, np.tile(origin, (361, 1)), angles, segs, 8.0)


def one(starts: list[list[float]], ends: list[list[float]]) -> SegmentSet:
    return SegmentSet.from_arrays(starts, ends)


@pytest.mark.parametrize("shared", [True, False])
def test_parallel_and_collinear_rays(shared: bool, caster: Caster) -> None:
    segs = one([[1.0, 1.0], [2.0, 0.0], [-3.0, 0.0]], [[3.0, 1.0], [4.0, 0.0], [-2.0, 0.0]])
    # ray along +x: parallel to segment 0 (offset 1 m: never hit), collinear with segment 1
    # (nearest end at 2 m, grazing) and segment 2 lies behind it
    angles = np.array([0.0, math.pi])
    origin = np.zeros(2)
    hits = caster(origin if shared else np.zeros((2, 2)), angles, segs, 10.0)
    assert hits.ranges[0] == pytest.approx(2.0, abs=TOL)
    assert hits.segment[0] == 1
    assert hits.incidence[0] == pytest.approx(math.pi / 2)
    # backwards: collinear segment 2, nearest end at 2 m
    assert hits.ranges[1] == pytest.approx(2.0, abs=TOL)
    assert hits.segment[1] == 2
    # (shapely sees the backward ray 1e-16 m off the line: compare the forward one only)
    assert reference(np.zeros((1, 2)), angles[:1], segs, 10.0)[0] == pytest.approx(2.0)


@pytest.mark.parametrize("shared", [True, False])
def test_rays_starting_on_a_segment_hit_it_at_zero(shared: bool, caster: Caster) -> None:
    segs = one([[0.0, -1.0], [5.0, -1.0]], [[0.0, 1.0], [5.0, 1.0]])
    origin = np.array([0.0, 0.3])  # on segment 0
    angles = np.array([0.0, 1.0, math.pi, math.pi / 2])  # across, oblique, away, along it
    org = origin if shared else np.tile(origin, (4, 1))
    hits = caster(org, angles, segs, 10.0)
    assert np.all(hits.ranges == 0.0)
    assert np.all(hits.segment == 0)
    # from an end point, looking away from the segment's line
    hits = caster(np.array([0.0, 1.0]), np.array([0.0]), segs, 10.0)
    assert hits.ranges[0] == 0.0 and hits.segment[0] == 0


def test_ray_through_a_shared_vertex_hits_it(caster: Caster) -> None:
    segs = one([[2.0, -1.0], [2.0, 0.0]], [[2.0, 0.0], [2.0, 1.0]])
    hits = caster(np.zeros(2), np.array([0.0]), segs, 5.0)
    assert hits.ranges[0] == pytest.approx(2.0, abs=TOL)
    assert hits.segment[0] in (0, 1)
    assert hits.incidence[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("shared", [True, False])
def test_zero_length_segments_are_ignored(shared: bool, caster: Caster) -> None:
    segs = one([[1.0, 0.0], [3.0, -1.0]], [[1.0, 0.0], [3.0, 1.0]])
    org = np.zeros(2) if shared else np.zeros((1, 2))
    hits = caster(org, np.array([0.0]), segs, 10.0)
    assert hits.ranges[0] == pytest.approx(3.0)
    assert hits.segment[0] == 1
    only_point = one([[1.0, 0.0]], [[1.0, 0.0]])
    assert np.isinf(caster(org, np.array([0.0]), only_point, 10.0).ranges[0])


def test_max_range_bounds_hits_and_empty_sets_give_nothing(caster: Caster) -> None:
    segs = one([[5.0, -1.0]], [[5.0, 1.0]])
    angles = np.array([0.0])
    assert np.isinf(caster(np.zeros(2), angles, segs, 4.999).ranges[0])
    assert caster(np.zeros(2), angles, segs, 5.0).ranges[0] == pytest.approx(5.0)
    assert caster(np.zeros(2), angles, segs, math.inf).ranges[0] == pytest.approx(5.0)
    hits = caster(np.zeros(2), angles, SegmentSet.empty(), 5.0)
    assert np.isinf(hits.ranges[0]) and hits.segment[0] == -1 and np.isnan(hits.incidence[0])


def test_incidence_is_zero_head_on_and_grows_with_obliquity(caster: Caster) -> None:
    segs = one([[2.0, -10.0]], [[2.0, 10.0]])
    angles = np.radians([0.0, 30.0, -60.0])
    hits = caster(np.zeros(2), angles, segs, 10.0)
    assert np.allclose(hits.incidence, np.radians([0.0, 30.0, 60.0]))
    assert np.allclose(hits.ranges, 2.0 / np.cos(angles))
    pts = hits.points()
    assert np.allclose(pts[:, 0], 2.0)


def test_bad_inputs_are_refused(caster: Caster) -> None:
    segs = one([[1.0, 0.0]], [[1.0, 1.0]])
    with pytest.raises(ValueError, match="finite"):
        caster(np.zeros(2), np.array([math.nan]), segs, 1.0)
    with pytest.raises(ValueError, match="origins"):
        caster(np.zeros((3, 2)), np.zeros(2), segs, 1.0)
    with pytest.raises(ValueError, match="max_range"):
        caster(np.zeros(2), np.zeros(2), segs, 0.0)
