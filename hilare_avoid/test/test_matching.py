"""P10: real/virtual segment matching, the three tests of Fig. 2.9, and classification."""

import math

import numpy as np
import pytest

from hilare_avoid.matching import (
    classify,
    match_points,
    match_segments,
    points_near_segments,
    segment_match_matrix,
)
from hilare_avoid.obstacles import ObstacleSet
from hilare_avoid.params import AvoidParams

EPS_S, EPS_D, EPS_T = 0.05, 0.10, math.radians(10.0)
REAL = np.array([[0.0, 1.0, 2.0, 1.0]])


def matches(virtual: list[list[float]], real: np.ndarray = REAL) -> bool:
    return bool(match_segments(real, np.array(virtual), EPS_S, EPS_D, EPS_T)[0])


def test_identical_segments_match() -> None:
    assert matches([[0.0, 1.0, 2.0, 1.0]])


def test_lateral_offset_beyond_twice_eps_s_fails_test_1() -> None:
    assert matches([[0.0, 1.0 + 1.9 * EPS_S, 2.0, 1.0 + 1.9 * EPS_S]])
    assert not matches([[0.0, 1.0 + 2.1 * EPS_S, 2.0, 1.0 + 2.1 * EPS_S]])


def test_collinear_gap_beyond_eps_d_fails_test_2() -> None:
    assert matches([[2.0 + 0.9 * EPS_D, 1.0, 4.0, 1.0]])
    assert not matches([[2.0 + 1.1 * EPS_D, 1.0, 4.0, 1.0]])


def test_angle_beyond_eps_theta_fails_test_3() -> None:
    def turned(angle: float) -> list[float]:
        return [1.0 - math.cos(angle), 1.0 - math.sin(angle), 1.0 + math.cos(angle),
                1.0 + math.sin(angle)]

    # a rotation about the common middle: little area or gap, only the angle test decides
    loose = match_segments(REAL, np.array([turned(math.radians(12.0))]), 10.0, 10.0, EPS_T)
    tight = match_segments(REAL, np.array([turned(math.radians(8.0))]), 10.0, 10.0, EPS_T)
    assert tight[0] and not loose[0]


def test_opposite_orientation_is_reoriented_first() -> None:
    assert matches([[2.0, 1.0, 0.0, 1.0]])
    assert matches([[2.0, 1.0 + 1.9 * EPS_S, 0.0, 1.0 + 1.9 * EPS_S]])


def test_a_piece_of_a_longer_model_segment_matches() -> None:
    assert matches([[-3.0, 1.0, 5.0, 1.0]])


def test_each_real_segment_gets_its_own_answer() -> None:
    real = np.array([[0, 1, 2, 1], [0, -1, 2, -1], [5, 5, 6, 6]], dtype=float)
    virtual = np.array([[0, 1, 2, 1], [5.0, 5.0, 6.0, 6.0]])
    assert match_segments(real, virtual, EPS_S, EPS_D, EPS_T).tolist() == [True, False, True]
    assert match_segments(real, np.empty((0, 4)), EPS_S, EPS_D, EPS_T).tolist() == [False] * 3


def test_points_match_by_distance() -> None:
    real = np.array([[1.0, 1.0], [3.0, 3.0]])
    assert match_points(real, np.array([[1.05, 1.0]]), 0.1).tolist() == [True, False]
    with pytest.raises(ValueError, match="tol"):
        match_points(real, real, -1.0)


def test_classify_sets_the_known_flags() -> None:
    obstacles = ObstacleSet.from_arrays(
        [[0, 1, 2, 1], [0, -1, 2, -1]], [[1.0, 1.02], [4.0, 4.0], [7.0, 7.0]]
    )
    virtual_segments = np.array([[0.02, 1.01, 2.0, 1.01], [np.nan, 0, 0, 0]])
    virtual_points = np.array([[7.05, 7.0]])
    known = classify(obstacles, virtual_segments, virtual_points, AvoidParams())
    assert known.segment_known.tolist() == [True, False]
    # on a virtual segment, far from everything, near a virtual point
    assert known.point_known.tolist() == [True, False, True]


def test_malformed_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="virtual segments must have shape"):
        match_segments(REAL, np.zeros((2, 3)), EPS_S, EPS_D, EPS_T)
    with pytest.raises(ValueError, match="tolerances must be >= 0"):
        match_segments(REAL, REAL, -EPS_S, EPS_D, EPS_T)


def _fig_2_9(real: list[float], virtual: list[float]) -> bool:
    # the three tests of Fig. 2.9 for one pair, written out as in the module docstring
    s = np.subtract(real[2:], real[:2])
    v_start, v_end = np.array(virtual[:2]), np.array(virtual[2:])
    if float(s @ (v_end - v_start)) < 0.0:
        v_start, v_end = v_end, v_start
    s_v = v_end - v_start
    d1, d2 = v_start - real[:2], v_end - real[2:]
    len_s, len_v = math.hypot(*s), math.hypot(*s_v)
    area = 0.5 * abs(s[0] * d1[1] - s[1] * d1[0]) + 0.5 * abs(s_v[0] * d2[1] - s_v[1] * d2[0])
    gap = math.hypot(*d1) + math.hypot(*d2)
    return bool(
        area <= EPS_S * (len_v + len_s)
        and gap <= len_v + len_s + 2.0 * EPS_D
        and abs(float(s @ s_v)) >= math.cos(EPS_T) * len_s * len_v
    )


def test_the_match_matrix_is_fig_2_9_pair_by_pair() -> None:
    rng = np.random.default_rng(18)
    real = rng.uniform(-2.0, 2.0, (12, 4))
    # virtual segments near copies of the real ones (either orientation) and random ones
    near = real[rng.integers(0, 12, 60)] + rng.normal(0.0, 0.06, (60, 4))
    near[::2] = near[::2][:, [2, 3, 0, 1]]
    virtual = np.vstack([near, rng.uniform(-2.0, 2.0, (20, 4))])
    got = segment_match_matrix(real, virtual, EPS_S, EPS_D, EPS_T)
    expected = [[_fig_2_9(r, v) for v in virtual.tolist()] for r in real.tolist()]
    np.testing.assert_array_equal(got, expected)
    assert 20 < got.sum() < got.size - 20          # both outcomes well sampled


def test_classify_flags_equal_the_vectorised_tests() -> None:
    # classify's compiled pair loops against the numpy functions of the same tests
    params = AvoidParams()
    rng = np.random.default_rng(19)
    known_segments = known_points = 0
    for _ in range(200):
        n, m, k = (int(x) for x in rng.integers(0, 12, 3))
        virtual = rng.uniform(-3.0, 3.0, (k, 4))
        real = np.vstack([
            rng.uniform(-3.0, 3.0, (n, 4)),
            virtual[: n // 2] + rng.normal(0.0, 0.05, (min(n // 2, k), 4)),   # near copies
        ])
        points = np.vstack([
            rng.uniform(-3.0, 3.0, (m, 2)),
            virtual[: m // 2, :2] + rng.normal(0.0, 0.08, (min(m // 2, k), 2)),
        ])
        obstacles = ObstacleSet.from_arrays(real, points)
        got = classify(obstacles, virtual, np.empty((0, 2)), params)
        expected_segments = segment_match_matrix(
            obstacles.segments, virtual, params.eps_s, params.eps_d, params.eps_theta
        ).any(axis=1)
        expected_points = points_near_segments(obstacles.points, virtual, params.eps_p)
        np.testing.assert_array_equal(got.segment_known, expected_segments)
        np.testing.assert_array_equal(got.point_known, expected_points)
        known_segments += int(expected_segments.sum())
        known_points += int(expected_points.sum())
    assert known_segments > 50 and known_points > 50      # matches do occur in the sample
