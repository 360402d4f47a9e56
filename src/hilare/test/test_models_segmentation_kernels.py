"""The compiled sonar per-side segmentation against its numpy reference.

Same structure (which sides have a segment, which sensors make it, whether the rebound
correction applies), values within 1e-12, on random rings and walls, on rebound cases and on
inputs sitting exactly on the thresholds (ties of the gradient, missing-ratio and range
bounds, equal ranges).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hilare.models import segmentation_kernels as sk
from hilare.models.segmentation import (
    HILARE2_SONAR_SIDES,
    SideSegment,
    SonarSegmentationParams,
    _sensor_axes,
    rebound_echo_time,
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
