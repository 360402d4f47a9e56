"""The compiled segmentations (laser scans, sonar sides) against their numpy references.

Same structure (which beams make which segment and which are point obstacles; which sides have
a segment, from which sensors, rebound-corrected or not), values within 1e-12, on random
inputs and on inputs sitting exactly on the thresholds (range jumps and angle gaps equal to
their bounds, noise-free collinear points, equal ranges, exactly half the sensors silent).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hilare.models import segmentation_kernels as sk
from hilare.models.segmentation import (
    HILARE2_SONAR_SIDES,
    ScanSegmentation,
    ScanSegmentationParams,
    SideSegment,
    SonarSegmentationParams,
    _farthest_from_chord,
    _sensor_axes,
    rebound_echo_time,
    segment_scan,
    segment_scan_numpy,
    segment_sonar_side,
    segment_sonar_side_numpy,
)

TOL = 1e-12
FLOAT_FIELDS = ("start", "end", "normal", "offset", "mean_sq_residual", "nearest_range",
                "uncorrected_normal")


def ring_poses() -> np.ndarray:
    """(32, 3) Hilare2-like ring: four flat faces of eight sensors."""
    poses = np.zeros((32, 3))
    along_y = np.linspace(-0.325, 0.325, 8)
    along_x = np.linspace(0.40, -0.40, 8)
    for k, i in enumerate(HILARE2_SONAR_SIDES["front"]):
        poses[i] = (0.45, along_y[k], 0.0)
    for k, i in enumerate(HILARE2_SONAR_SIDES["left"]):
        poses[i] = (along_x[k], 0.375, math.pi / 2)
    for k, i in enumerate(HILARE2_SONAR_SIDES["rear"]):
        poses[i] = (-0.45, -along_y[k], math.pi)
    for k, i in enumerate(HILARE2_SONAR_SIDES["right"]):
        poses[i] = (-along_x[k], -0.375, -math.pi / 2)
    return poses


def wall_ranges(poses: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    axes = _sensor_axes(poses)
    along = axes @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (offset - poses[:, :2] @ normal) / along
    return np.where((along > 1e-9) & (r > 0), r, np.inf)


def both(ranges: np.ndarray, poses: np.ndarray, params: SonarSegmentationParams
         ) -> list[tuple[SideSegment | None, SideSegment | None]]:
    r = np.ascontiguousarray(ranges, dtype=np.float64)
    p = np.ascontiguousarray(poses, dtype=np.float64)
    return [(segment_sonar_side_numpy(r, p, list(ix), params),
             segment_sonar_side(r, p, np.asarray(ix, dtype=np.intp), params))
            for ix in HILARE2_SONAR_SIDES.values()]


def assert_same(reference: SideSegment | None, compiled: SideSegment | None) -> None:
    assert (reference is None) == (compiled is None)
    if reference is None or compiled is None:
        return
    assert compiled.sensor_indices == reference.sensor_indices
    assert compiled.n_missing == reference.n_missing
    assert compiled.rebound_corrected == reference.rebound_corrected
    for name in FLOAT_FIELDS:
        np.testing.assert_allclose(getattr(compiled, name), getattr(reference, name),
                                   rtol=0.0, atol=TOL, err_msg=name)


def test_random_walls_and_dropouts_match_the_reference() -> None:
    rng = np.random.default_rng(7)
    poses = ring_poses()
    params = SonarSegmentationParams()
    found = 0
    for _ in range(400):
        normal_angle = rng.uniform(-math.pi, math.pi)
        normal = np.array([math.cos(normal_angle), math.sin(normal_angle)])
        ranges = wall_ranges(poses, normal, rng.uniform(0.5, 3.0))
        ranges = ranges + rng.normal(0.0, rng.choice([0.0, 0.003, 0.05]), 32)
        ranges[rng.random(32) < rng.uniform(0.0, 0.4)] = np.inf
        for reference, compiled in both(ranges, poses, params):
            assert_same(reference, compiled)
            found += reference is not None
    assert found > 200  # the comparison covers accepted sides, not only rejections


def rebound_ranges(poses: np.ndarray, theta_deg: float, offset: float) -> np.ndarray:
    """Front wall at θ with the far neighbours hearing the rebound of the nearer sensors."""
    theta = math.radians(theta_deg)
    normal = np.array([math.cos(theta), math.sin(theta)])
    genuine = wall_ranges(poses, normal, offset)
    reports = genuine.copy()
    front = list(HILARE2_SONAR_SIDES["front"])
    for near, far in itertools.pairwise(front):
        if genuine[near] <= genuine[far]:
            t2 = rebound_echo_time(genuine[near], theta)
            reports[far] = min(reports[far], 0.5 * t2 * 343.0)
    return reports


def test_rebound_cases_match_the_reference() -> None:
    rng = np.random.default_rng(11)
    poses = ring_poses()
    params = SonarSegmentationParams()
    corrected = 0
    for _ in range(300):
        ranges = rebound_ranges(poses, rng.uniform(-30.0, 40.0), rng.uniform(0.3, 2.0))
        ranges = ranges + rng.normal(0.0, rng.choice([0.0, 0.001, 0.01]), 32)
        for reference, compiled in both(ranges, poses, params):
            assert_same(reference, compiled)
            corrected += reference is not None and reference.rebound_corrected
    assert corrected >= 5  # the rebound model and the evidence test are exercised


def test_random_rings_match_the_reference() -> None:
    rng = np.random.default_rng(3)
    params = SonarSegmentationParams(max_range=6.0)
    for _ in range(300):
        poses = np.column_stack((rng.normal(0.0, 0.4, (32, 2)),
                                 rng.uniform(-2.0 * math.pi, 2.0 * math.pi, 32)))
        ranges = rng.uniform(0.1, 5.0, 32)
        ranges[rng.random(32) < 0.2] = rng.choice([np.nan, np.inf, -1.0, 0.0, 7.0])
        for reference, compiled in both(ranges, poses, params):
            assert_same(reference, compiled)


def test_threshold_ties_match_the_reference() -> None:
    """Ranges on a binary grid: gradients exactly g_max, equal minima, ranges exactly at the
    bounds, exactly half the sensors silent."""
    rng = np.random.default_rng(5)
    poses = ring_poses()
    params = SonarSegmentationParams(max_gradient=0.125, max_range=2.0, min_range=0.25,
                                     max_missing_ratio=0.5, min_points=3)
    rejected = accepted = 0
    for _ in range(600):
        ranges = rng.integers(2, 18, 32) * 0.125
        ranges[rng.random(32) < 0.3] = np.inf
        for reference, compiled in both(ranges, poses, params):
            assert_same(reference, compiled)
            rejected += reference is None
            accepted += reference is not None
    assert rejected > 100 and accepted > 100
    # exactly half silent: kept (the test is ">")
    ranges = np.full(32, 1.0)
    ranges[list(HILARE2_SONAR_SIDES["front"])[:4]] = np.inf
    for reference, compiled in both(ranges, poses, params):
        assert_same(reference, compiled)
        assert reference is not None


@pytest.mark.parametrize("y", [2.0 * math.pi, math.pi])
def test_ieee_remainder_equals_math_remainder(y: float) -> None:
    rng = np.random.default_rng(1)
    xs = list(rng.uniform(-40.0, 40.0, 2000)) + [k * y / 2.0 for k in range(-20, 21)]
    xs += [math.nextafter(k * y / 2.0, s) for k in range(-9, 10) for s in (-math.inf, math.inf)]
    xs += [0.0, -0.0, 1e-300, -1e-300, 5e15, -5e15]
    for x in xs:
        assert sk.ieee_remainder(x, y) == math.remainder(x, y), x


# ------------------------------------------------------------------------------------------
# Laser segmentation
# ------------------------------------------------------------------------------------------

LASER_ANGLES = np.linspace(-math.pi / 2, math.pi / 2, 361)


def polygon_scan(vertices: np.ndarray, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Exact ranges from ``origin`` to the closed polygon (inf where no edge is hit)."""
    a, b = vertices, np.roll(vertices, -1, axis=0)
    d = np.column_stack((np.cos(angles), np.sin(angles)))
    e = b - a
    w = a - origin
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    return np.where(hit, t, np.inf).min(axis=1)


def assert_same_scan(reference: ScanSegmentation, compiled: ScanSegmentation) -> None:
    for name in ("n_points", "beam_indices", "point_indices"):
        ref, got = getattr(reference, name), getattr(compiled, name)
        assert got.dtype == ref.dtype and got.shape == ref.shape, name
        np.testing.assert_array_equal(got, ref, err_msg=name)
    assert compiled.n_invalid == reference.n_invalid
    for name in ("segments", "mean_sq_residual", "distances", "points"):
        ref, got = getattr(reference, name), getattr(compiled, name)
        assert got.dtype == ref.dtype and got.shape == ref.shape, name
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=TOL, err_msg=name)


def random_room(rng: np.random.Generator) -> np.ndarray:
    """A random star-shaped polygon around the origin, with some short edges (corners,
    stubs) and some long ones."""
    n = int(rng.integers(4, 14))
    angles = np.sort(rng.uniform(-math.pi, math.pi, n))
    radii = rng.uniform(0.4, 6.0, n)
    return np.column_stack((radii * np.cos(angles), radii * np.sin(angles)))


@pytest.mark.parametrize("seed", range(4))
def test_random_scans_match_the_reference(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    params_list = [
        ScanSegmentationParams(),
        ScanSegmentationParams(min_points=3, min_length=0.05, max_residual=0.04),
        ScanSegmentationParams(max_mean_sq_residual=0.05**2, max_angle_gap=0.02,
                               max_range=5.0, min_range=0.3),
    ]
    segments = points = 0
    for _ in range(60):
        ranges = polygon_scan(random_room(rng), rng.normal(0.0, 0.1, 2), LASER_ANGLES)
        ranges = ranges + rng.normal(0.0, rng.choice([0.0, 0.005, 0.015, 0.05]), 361)
        ranges[rng.random(361) < rng.uniform(0.0, 0.2)] = np.nan
        for params in params_list:
            reference = segment_scan_numpy(LASER_ANGLES, ranges, params)
            assert_same_scan(reference, segment_scan(LASER_ANGLES, ranges, params))
            segments += len(reference.segments)
            points += len(reference.points)
    assert segments > 300 and points > 300  # both kinds of output are compared


def test_threshold_ties_in_scans_match_the_reference() -> None:
    """Binary-exact grids: range steps equal to the jump bound, angle steps equal to the gap
    bound, noise-free lines (zero residuals, equal chord distances)."""
    rng = np.random.default_rng(9)
    step = 2.0**-7
    angles = np.arange(-180, 181) * step
    params = ScanSegmentationParams(max_angle_gap=2.0 * step, max_range_jump=0.125,
                                    range_jump_ratio=0.0, min_points=3, min_length=0.0625,
                                    max_residual=0.0625, max_mean_sq_residual=2.0**-10)
    runs_cut = 0
    for _ in range(200):
        levels = rng.integers(8, 40, 361)
        # piecewise constant and piecewise linear-in-index ranges on a 1/16 m grid
        hold = np.repeat(levels[: 361 // 19 + 1], 19)[:361]
        ramp = np.cumsum(rng.choice([-2, -1, 0, 1, 2], 361)) % 32 + 8
        ranges = np.where(rng.random(361) < 0.5, hold, ramp) * 0.0625
        keep = np.ones(361, dtype=bool)
        keep[rng.integers(0, 361, int(rng.integers(0, 40)))] = False
        a, r = angles[keep], ranges[keep]
        runs_cut += int(np.count_nonzero(np.abs(np.diff(r)) == 0.125))
        reference = segment_scan_numpy(a, r, params)
        assert_same_scan(reference, segment_scan(a, r, params))
    assert runs_cut > 100  # jumps exactly on the bound occur


def test_degenerate_scans_match_the_reference() -> None:
    for ranges in (np.full(5, np.nan), np.array([1.0]), np.array([1.0, 1.0]),
                   np.full(50, 2.0), np.array([]), np.linspace(1.0, 3.0, 20)):
        angles = np.linspace(-0.5, 0.5, len(ranges))
        assert_same_scan(segment_scan_numpy(angles, ranges), segment_scan(angles, ranges))


def test_farthest_from_chord_ties_go_to_the_first_point() -> None:
    """Integer points: many exactly equal distances to the chord (and zero chords)."""
    rng = np.random.default_rng(13)
    ties = 0
    for _ in range(2000):
        m = int(rng.integers(3, 12))
        xy = np.ascontiguousarray(rng.integers(-3, 4, (m, 2)).astype(np.float64))
        chord = xy[-1] - xy[0]
        dist = np.abs(chord[0] * (xy[1:-1, 1] - xy[0, 1]) - chord[1] * (xy[1:-1, 0] - xy[0, 0]))
        ties += int(np.count_nonzero(dist == dist.max()) > 1)
        assert sk._farthest_from_chord(xy, 0, m) == _farthest_from_chord(xy, 0, m)
    assert ties > 200
