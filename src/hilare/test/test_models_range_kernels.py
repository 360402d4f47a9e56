"""The compiled caster (:func:`raycast.cast`) against its numpy reference (:func:`cast_numpy`),
on random worlds and degenerate cases, and the laser's compiled REP-117 encoding; no ROS.

The kernel evaluates each (ray, segment) pair with the expressions of the numpy pair path
(``raycast._cast_pairs``), so with that path forced the ranges agree bit for bit; the numpy
broadcasting path forms the same quantities through matrix products and agrees to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from hilare.models import range_kernels, raycast
from hilare.models.geometry import Pose2D
from hilare.models.raycast import RayHits, cast, cast_numpy, cast_ranges
from hilare.models.robot import load_profile
from hilare.models.sensors import LaserModel, apply_range_limits
from hilare.models.world import SegmentSet, World

TOL = 1e-12
WORLD_KINDS = ("fan", "per_ray", "ring")


@pytest.fixture
def numpy_pair_path(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """cast_numpy through its pair list whatever the sizes (never the broadcasting path)."""
    monkeypatch.setattr(raycast, "PAIRING_MIN", 0)
    monkeypatch.setattr(raycast, "FAN_MAX_FILL", math.inf)
    yield


def random_case(seed: int, kind: str
                ) -> tuple[np.ndarray, np.ndarray, SegmentSet, float]:
    """Rays and segments: one scan origin, scattered origins, or a sonar-like ring."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 160))
    size = float(rng.uniform(4.0, 20.0))
    starts = rng.uniform(-size / 2, size / 2, (m, 2))
    segs = SegmentSet.from_arrays(starts, starts + rng.uniform(-2.0, 2.0, (m, 2)))
    n = int(rng.integers(1, 400))
    if kind == "fan":
        origins = rng.uniform(-2.0, 2.0, 2)
        angles = rng.uniform(-4.0, 4.0, n)  # beyond ±π too
    elif kind == "per_ray":
        origins = rng.uniform(-3.0, 3.0, (n, 2))
        angles = rng.uniform(-math.pi, math.pi, n)
    else:
        heading = rng.uniform(-math.pi, math.pi, max(1, n // 5))
        mounts = rng.uniform(-1.0, 1.0, 2) + 0.4 * np.stack(
            [np.cos(heading), np.sin(heading)], 1)
        origins = np.repeat(mounts, 5, axis=0)
        angles = (heading[:, None] + np.radians([-15, -7.5, 0, 7.5, 15])).reshape(-1)
    max_range = float(rng.choice([2.0, 5.0, math.inf]))
    return origins, angles, segs, max_range


def assert_same_hits(kernel: RayHits, reference: RayHits, tol: float = TOL) -> None:
    """Same rays hit, ranges within ``tol``, same segments, incidence to rounding."""
    hit = np.isfinite(reference.ranges)
    assert np.array_equal(np.isfinite(kernel.ranges), hit)
    assert np.array_equal(kernel.segment, reference.segment)
    assert np.max(np.abs(kernel.ranges[hit] - reference.ranges[hit]), initial=0.0) <= tol
    assert np.all(np.isinf(kernel.ranges[~hit]) & (kernel.ranges[~hit] > 0))
    assert np.allclose(kernel.incidence[hit], reference.incidence[hit], rtol=0.0, atol=1e-15)
    assert np.all(np.isnan(kernel.incidence[~hit]))
    assert np.array_equal(kernel.origins, reference.origins)
    assert np.array_equal(kernel.angles, reference.angles)


@pytest.mark.parametrize("kind", WORLD_KINDS)
@pytest.mark.parametrize("seed", range(12))
def test_kernel_matches_the_numpy_reference_on_random_worlds(seed: int, kind: str) -> None:
    origins, angles, segs, max_range = random_case(seed, kind)
    assert_same_hits(cast(origins, angles, segs, max_range),
                     cast_numpy(origins, angles, segs, max_range))


@pytest.mark.parametrize("kind", WORLD_KINDS)
@pytest.mark.parametrize("seed", range(12))
def test_kernel_ranges_equal_the_numpy_pair_path_bit_for_bit(
    seed: int, kind: str, numpy_pair_path: None,
) -> None:
    origins, angles, segs, max_range = random_case(seed, kind)
    kernel = cast(origins, angles, segs, max_range)
    reference = cast_numpy(origins, angles, segs, max_range)
    assert np.array_equal(kernel.ranges, reference.ranges)
    assert_same_hits(kernel, reference, tol=0.0)


def test_random_worlds_give_a_mix_of_hits_and_misses() -> None:
    # (so that the comparisons above compare something)
    shares = []
    for seed in range(12):
        for kind in WORLD_KINDS:
            origins, angles, segs, max_range = random_case(seed, kind)
            shares.append(np.isfinite(cast(origins, angles, segs, max_range).ranges).mean())
    assert 0.2 < np.mean(shares) < 0.9
    assert sum(0.0 < s < 1.0 for s in shares) > 20


def test_cast_ranges_are_the_ranges_of_cast() -> None:
    origins, angles, segs, max_range = random_case(3, "fan")
    assert np.array_equal(cast_ranges(origins, angles, segs, max_range),
                          cast(origins, angles, segs, max_range).ranges)
    origins, angles, segs, max_range = random_case(4, "ring")
    assert np.array_equal(cast_ranges(origins, angles, segs, max_range),
                          cast(origins, angles, segs, max_range).ranges)


def room(width: float, height: float) -> SegmentSet:
    corners = np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])
    return SegmentSet.from_arrays(corners, np.roll(corners, -1, axis=0))


@pytest.mark.parametrize("shared", [True, False])
def test_axis_aligned_room_beams_along_the_walls(shared: bool, numpy_pair_path: None) -> None:
    # beams at 0, ±π/2, π run parallel to two walls each; those from a corner or a wall's
    # line are collinear with it
    walls = room(6.0, 5.0)
    angles = np.linspace(-math.pi, math.pi, 361)
    for origin in ([1.5, 2.5], [0.0, 2.5], [0.0, 0.0], [6.0, 5.0], [3.0, 0.0]):
        org = np.array(origin) if shared else np.tile(origin, (angles.size, 1))
        for max_range in (8.0, 3.0, math.inf):
            kernel = cast(org, angles, walls, max_range)
            assert_same_hits(kernel, cast_numpy(org, angles, walls, max_range), tol=0.0)
    # from the corner (0, 0), on walls 0 and 3: range 0, the first wall listed; along +x
    # wall 0 is collinear (grazing), along +y its end point is met head-on
    hits = cast(np.zeros(2), np.array([0.0, math.pi / 2, math.pi / 4]), walls, 10.0)
    assert np.all(hits.ranges == 0.0) and np.all(hits.segment == 0)
    assert hits.incidence[0] == pytest.approx(math.pi / 2)
    assert hits.incidence[1] == pytest.approx(0.0)


@pytest.mark.parametrize("shared", [True, False])
def test_collinear_segments_ahead_behind_overlapping_and_beyond_range(shared: bool) -> None:
    segs = SegmentSet.from_arrays(
        [[2.0, 0.0], [-3.0, 0.0], [-1.0, 0.0], [9.0, 0.0], [1.0, 1e-12], [1.0, 1e-6]],
        [[4.0, 0.0], [-2.0, 0.0], [0.5, 0.0], [12.0, 0.0], [1.5, 1e-12], [1.5, 1e-6]],
    )
    angles = np.array([0.0, math.pi, 1e-13, -1e-13])
    org = np.zeros(2) if shared else np.zeros((4, 2))
    for max_range in (8.0, 2.0, 1.0, 0.5, math.inf):
        for order in (slice(None), slice(None, None, -1)):
            s = segs.select(np.arange(len(segs))[order])
            assert_same_hits(cast(org, angles, s, max_range),
                             cast_numpy(org, angles, s, max_range))
    hits = cast(org, angles, segs, 8.0)
    # segment 2 overlaps the origin (range 0); 4 lies 1e-12 off the line (collinear)
    assert hits.ranges[0] == 0.0 and hits.segment[0] == 2
    assert hits.ranges[1] == 0.0 and hits.segment[1] == 2
    # 1e-12 off the line: collinear (with no range bound: the exact bounding-box cut of a
    # finite range drops it, in the reference too)
    ahead = cast(org if shared else org[:1], np.array([0.0]),
                 segs.select([0, 1, 3, 4, 5]), math.inf)
    assert ahead.ranges[0] == 1.0 and ahead.segment[0] == 3
    beyond = cast(org if shared else org[:1], np.array([0.0]), segs.select([3]), 8.0)
    assert np.isinf(beyond.ranges[0]) and beyond.segment[0] == -1


@pytest.mark.parametrize("shared", [True, False])
def test_beams_through_end_points_and_shared_vertices(shared: bool,
                                                     numpy_pair_path: None) -> None:
    # a polyline with vertices on exact beam directions; beams hit each vertex from both sides
    vertices = np.array([[2.0, -2.0], [2.0, 0.0], [1.0, 1.0], [0.0, 2.0], [-2.0, 2.0]])
    segs = SegmentSet.from_arrays(vertices[:-1], vertices[1:])
    angles = np.array([-math.pi / 4, 0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4])
    org = np.zeros(2) if shared else np.zeros((5, 2))
    kernel = cast(org, angles, segs, 5.0)
    assert_same_hits(kernel, cast_numpy(org, angles, segs, 5.0), tol=0.0)
    assert np.allclose(kernel.ranges, [math.hypot(2, 2), 2.0, math.sqrt(2), 2.0,
                                       math.hypot(2, 2)], rtol=0.0, atol=1e-15)
    # exact ties at a shared vertex (beams along the axes) go to the first segment listed
    assert kernel.segment[1] == 0 and kernel.segment[3] == 2
    assert kernel.segment[2] in (1, 2)  # cos(π/4) != sin(π/4): one of them by an ulp


@pytest.mark.parametrize("seed", range(4))
def test_beams_aimed_at_end_points_hit(seed: int) -> None:
    # the direction to an end point is rounded: s lands within S_EPS of 0 or 1, the beam's
    # angle within ANGLE_EPS of the segment's interval
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-6.0, 6.0, (60, 2))
    segs = SegmentSet.from_arrays(starts, starts + rng.uniform(-2.0, 2.0, (60, 2)))
    origin = rng.uniform(-1.0, 1.0, 2)
    ends = np.concatenate([segs.starts, segs.ends])
    angles = np.arctan2(ends[:, 1] - origin[1], ends[:, 0] - origin[0])
    for n in (angles.size, 20):  # the kernel's paths: angular pairing, every pair
        kernel = cast(origin, angles[:n], segs, math.inf)
        assert_same_hits(kernel, cast_numpy(origin, angles[:n], segs, math.inf))
        distance = np.hypot(*(ends[:n] - origin).T)
        assert np.all(kernel.ranges <= distance + 1e-12)


def test_equally_near_duplicates_keep_the_first_listed() -> None:
    segs = SegmentSet.from_arrays([[3.0, -1.0], [3.0, -1.0], [3.0, -1.0]],
                                  [[3.0, 1.0], [3.0, 1.0], [3.0, 1.0]])
    for a in (np.linspace(-0.3, 0.3, 31), np.linspace(-0.3, 0.3, 2001)):  # both kernel paths
        kernel, reference = cast(np.zeros(2), a, segs, 5.0), cast_numpy(np.zeros(2), a, segs, 5.0)
        assert np.all(kernel.segment == 0)
        assert_same_hits(kernel, reference)


def test_zero_length_segments_and_nan_coordinates_are_never_hit() -> None:
    good = [[3.0, -1.0], [3.0, 1.0]]
    point = [[1.0, 0.0], [1.0, 0.0]]
    nan = [[2.0, math.nan], [2.0, 1.0]]
    segs = SegmentSet(  # the constructor, unlike from_arrays, lets NaN through
        starts=np.array([point[0], nan[0], good[0]]), ends=np.array([point[1], nan[1], good[1]]),
        known=np.ones(3, bool), smooth=np.zeros(3, bool), owner=np.full(3, -1))
    angles = np.linspace(-0.2, 0.2, 101)
    for max_range in (5.0, math.inf):
        hits = cast(np.zeros(2), angles, segs, max_range)
        assert np.all(hits.segment == 2)
        assert np.allclose(hits.ranges, 3.0 / np.cos(angles), rtol=0.0, atol=1e-12)
    only = SegmentSet.from_arrays([point[0]], [point[1]])
    for n in (1, 100):
        hits = cast(np.zeros(2), np.zeros(n), only, 5.0)
        assert np.all(np.isinf(hits.ranges)) and np.all(hits.segment == -1)
        assert np.all(np.isnan(hits.incidence))


def test_max_range_is_inclusive_as_in_the_reference() -> None:
    segs = SegmentSet.from_arrays([[5.0, -1.0]], [[5.0, 1.0]])
    for max_range in (4.999999999, 5.0, 5.000000001, math.inf):
        for n in (1, 200):
            angles = np.zeros(n)
            kernel = cast(np.zeros(2), angles, segs, max_range)
            assert_same_hits(kernel, cast_numpy(np.zeros(2), angles, segs, max_range))
            assert np.all(np.isfinite(kernel.ranges)) == (max_range >= 5.0)


def test_rays_starting_on_a_segment_or_just_behind_it() -> None:
    segs = SegmentSet.from_arrays([[0.0, -1.0]], [[0.0, 1.0]])
    # rays along −x from x = 0 (range −0 computed), T_EPS/2 and 10·T_EPS behind the segment;
    # with no range bound (a finite one's exact bounding-box cut drops the segment behind, in
    # the reference too)
    for x, hit in ((0.0, True), (-raycast.T_EPS / 2, True), (-10 * raycast.T_EPS, False)):
        for n in (1, 100):
            org, angles = np.array([x, 0.3]), np.full(n, math.pi)
            for max_range in (5.0, math.inf):
                assert_same_hits(cast(org, angles, segs, max_range),
                                 cast_numpy(org, angles, segs, max_range))
            kernel = cast(org, angles, segs, math.inf)
            assert np.all(kernel.ranges == 0.0) == hit and np.all(kernel.ranges >= 0.0)
            assert not np.any(np.signbit(kernel.ranges))  # +0, as np.maximum(t, 0)


def test_empty_inputs() -> None:
    segs = SegmentSet.from_arrays([[1.0, -1.0]], [[1.0, 1.0]])
    none = cast(np.zeros(2), np.zeros(0), segs, 5.0)
    assert none.ranges.shape == (0,) and none.origins.shape == (0, 2)
    assert cast(np.zeros((0, 2)), np.zeros(0), segs, 5.0).segment.shape == (0,)
    empty = cast(np.array([1.0, 2.0]), np.zeros(3), SegmentSet.empty(), 5.0)
    assert np.all(np.isinf(empty.ranges)) and np.all(empty.segment == -1)
    assert np.array_equal(empty.origins, np.tile([1.0, 2.0], (3, 1)))


def test_far_angles_and_origins_far_from_the_frame_origin(numpy_pair_path: None) -> None:
    rng = np.random.default_rng(9)
    offset = np.array([1500.0, -800.0])
    starts = offset + rng.uniform(-5.0, 5.0, (80, 2))
    segs = SegmentSet.from_arrays(starts, starts + rng.uniform(-2.0, 2.0, (80, 2)))
    base = np.linspace(-math.pi, math.pi, 361)
    reference = cast_numpy(offset, base, segs, 8.0)
    assert np.isfinite(reference.ranges).sum() > 100
    for turns in (0, 1, -2, 1000):  # the same directions, angles wrapped by the slow modulo
        angles = base + turns * 2.0 * math.pi
        assert_same_hits(cast(offset, angles, segs, 8.0), cast_numpy(offset, angles, segs, 8.0))
        assert np.max(np.abs(cast(offset, angles, segs, 8.0).ranges - reference.ranges),
                      where=np.isfinite(reference.ranges), initial=0.0) < 1e-9


def test_bad_inputs_are_refused_as_by_the_reference() -> None:
    segs = SegmentSet.from_arrays([[1.0, 0.0]], [[1.0, 1.0]])
    for impl in (cast, cast_numpy, cast_ranges):
        with pytest.raises(ValueError, match="finite"):
            impl(np.zeros(2), np.array([0.0, math.inf]), segs, 1.0)
        with pytest.raises(ValueError, match="finite"):
            impl(np.array([[0.0, math.nan]]), np.zeros(1), segs, 0.0)  # before max_range
        with pytest.raises(ValueError, match="origins"):
            impl(np.zeros((3, 2)), np.zeros(2), segs, 1.0)
        with pytest.raises(ValueError, match="max_range"):
            impl(np.zeros(2), np.zeros(2), segs, -1.0)
        with pytest.raises(ValueError, match="max_range"):
            impl(np.zeros(2), np.zeros(2), segs, math.nan)


def test_unfrozen_sets_are_not_served_a_stale_table() -> None:
    starts = np.array([[2.0, -1.0]])
    ends = np.array([[2.0, 1.0]])
    segs = SegmentSet.from_arrays(starts, ends)
    assert cast(np.zeros(2), np.zeros(1), segs, 5.0).ranges[0] == 2.0
    segs.starts[0, 0] = segs.ends[0, 0] = 3.0
    assert cast(np.zeros(2), np.zeros(1), segs, 5.0).ranges[0] == 3.0
    frozen = segs.read_only()
    assert cast(np.zeros(2), np.zeros(1), frozen, 5.0).ranges[0] == 3.0


def test_angle_wrapping_matches_np_mod_bit_for_bit() -> None:
    rng = np.random.default_rng(2)
    edges = np.array([-3 * math.pi, -math.pi, math.pi, 3 * math.pi, 0.0, -0.0, 1e-17, -1e-17])
    angles = np.concatenate([rng.uniform(-10.0, 10.0, 2000), rng.uniform(-1e6, 1e6, 100),
                             edges, np.nextafter(edges, math.inf),
                             np.nextafter(edges, -math.inf)])
    out = np.empty_like(angles)
    range_kernels._wrap_angles(angles, out)
    assert np.array_equal(out, np.mod(angles + math.pi, 2 * math.pi) - math.pi)
    shifted = angles + math.pi
    near = angles[(shifted >= -2 * math.pi) & (shifted < 4 * math.pi)]
    assert np.array_equal(np.array([range_kernels._wrap_near(a) for a in near]),
                          np.mod(near + math.pi, 2 * math.pi) - math.pi)


@pytest.mark.parametrize("case", ["sorted", "rotated", "shuffled", "ties"])
def test_angle_order_sorts(case: str) -> None:
    rng = np.random.default_rng(4)
    wrapped = np.sort(rng.uniform(-math.pi, math.pi, 50))
    if case == "rotated":
        wrapped = np.roll(wrapped, 17)
    elif case == "shuffled":
        wrapped = rng.permutation(wrapped)
    elif case == "ties":
        wrapped = np.round(rng.permutation(wrapped), 0)
    order = range_kernels._angle_order(wrapped)
    assert np.array_equal(np.sort(order), np.arange(50))
    assert np.all(np.diff(wrapped[order]) >= 0.0)


def test_scan_encoding_matches_apply_range_limits() -> None:
    rng = np.random.default_rng(6)
    true = np.concatenate([rng.uniform(0.0, 9.0, 300), [np.inf, 0.1, 8.0, 0.0, math.nan],
                           np.linspace(0.0, 0.0999, 10)])
    true[::13] = np.inf
    noise = rng.standard_normal(true.size)
    for sigma in (0.015, 0.0, 2.0):
        measured = true.copy()
        finite = np.isfinite(measured)
        measured[finite] += sigma * noise[finite]  # the numpy LaserModel.scan
        expected = apply_range_limits(measured, 0.1, 8.0).astype(np.float32)
        got = range_kernels.noisy_rep117_float32(true, noise, sigma, 0.1, 8.0)
        assert got.dtype == np.float32 and np.array_equal(got, expected)
    expected = apply_range_limits(true, 0.1, 8.0).astype(np.float32)
    assert np.array_equal(range_kernels.noisy_rep117_float32(true, np.empty(0), 0.015, 0.1, 8.0),
                          expected)
    assert np.sum(np.isneginf(expected)) > 5 and np.sum(np.isposinf(expected)) > 20


def test_laser_scan_equals_its_numpy_form() -> None:
    profile = load_profile("hilare2")
    laser = LaserModel(profile.laser)
    spec = profile.laser
    segs = World.from_yaml("lab").segments()
    for k, pose in enumerate([Pose2D(1.5, 1.0, 0.0), Pose2D(8.0, 3.5, 1.2),
                              Pose2D(10.5, 6.5, -2.5)]):
        ranges, true = laser.scan(segs, pose, np.random.default_rng(k))
        hits = cast_numpy(laser.pose_in(pose).position,
                          laser.angles + laser.pose_in(pose).theta, segs, spec.range_max)
        noise = np.random.default_rng(k).standard_normal(spec.beam_count)
        measured = hits.ranges.copy()
        finite = np.isfinite(measured)
        measured[finite] += spec.sigma * noise[finite]
        expected = apply_range_limits(measured, spec.range_min, spec.range_max)
        assert np.max(np.abs(true[finite] - hits.ranges[finite]), initial=0.0) <= TOL
        assert np.array_equal(np.isfinite(true), finite) and finite.sum() > 100
        assert np.array_equal(ranges, expected.astype(np.float32))
