"""Reeds–Shepp metric: d_cc solver, d_cp closed forms (Tables 6.1/6.2), d_cs (digest T6.0)."""

import math

import numpy as np
import pytest

from hilare_band import reeds_shepp as rs
from hilare_band.pieces import PieceKind

RNG_SEED = 7


def _random_configs(rng: np.random.Generator, n: int, span: float = 5.0) -> np.ndarray:
    return np.column_stack(
        [
            rng.uniform(-span, span, n),
            rng.uniform(-span, span, n),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )


def test_shortest_path_reaches_the_goal_and_is_a_metric() -> None:
    rng = np.random.default_rng(RNG_SEED)
    p, q, r = (_random_configs(rng, 500) for _ in range(3))
    radius = 1.3
    paths = rs.shortest_paths(p, q, radius)
    end = rs.interpolate(p, paths, 1.0)
    assert np.abs(end[:, :2] - q[:, :2]).max() < 1e-9
    heading_error = np.abs((end[:, 2] - q[:, 2] + math.pi) % (2 * math.pi) - math.pi)
    assert heading_error.max() < 1e-9
    d_pq = rs.distance(p, q, radius)
    assert np.allclose(d_pq, paths.length)
    assert np.allclose(d_pq, rs.distance(q, p, radius), atol=1e-9)  # symmetric
    assert np.all(d_pq >= np.hypot(*(q[:, :2] - p[:, :2]).T) - 1e-9)  # ≥ Euclidean
    triangle = rs.distance(p, r, radius) - d_pq - rs.distance(q, r, radius)
    assert triangle.max() <= 1e-9
    # at most 5 pieces, their lengths add up to the total
    assert np.allclose(np.abs(paths.segments).sum(axis=1) * radius, paths.length)


def test_distance_along_the_path_is_split_exactly_by_interpolation() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    p, q = _random_configs(rng, 200), _random_configs(rng, 200)
    paths = rs.shortest_paths(p, q, 1.0)
    for fraction in (0.25, 0.5, 0.8):
        x = rs.interpolate(p, paths, fraction)
        assert np.allclose(rs.distance(p, x, 1.0), fraction * paths.length, atol=1e-7)


def test_straight_and_pure_arc_lengths() -> None:
    assert rs.distance([0, 0, 0], [3, 0, 0], 1.0)[0] == pytest.approx(3.0)
    assert rs.distance([0, 0, 0], [-2, 0, 0], 1.0)[0] == pytest.approx(2.0)  # reverse
    quarter = [1.0, 1.0, math.pi / 2]  # left quarter circle of radius 1
    assert rs.distance([0, 0, 0], quarter, 1.0)[0] == pytest.approx(math.pi / 2)
    pieces = rs.path_pieces([0, 0, 0], quarter, 1.0)
    assert [pc.kind for pc in pieces] == [PieceKind.LEFT]
    assert np.allclose(pieces[-1].end, quarter)


DCP_VECTORS = [
    ((2.0, 0.5), 3, 2.06424),
    ((0.5, 0.05), 3, 0.50269),
    ((3.0, 3.0), 3, 4.33314),
    ((0.2, 0.3), 2, 0.91432),
    ((0.5, 0.8), 2, 1.43137),
    ((0.05, 0.05), 2, 0.40031),
    ((0.1, 1.9), 1, 2.61213),
    ((0.5, 2.5), 1, 3.10682),
    ((1.5, -0.7), 3, 1.67268),
    ((-0.3, 0.4), 2, 1.02154),
]


@pytest.mark.parametrize(("point", "domain", "length"), DCP_VECTORS)
def test_configuration_to_point_table_6_1(point: tuple[float, float], domain: int,
                                          length: float) -> None:
    pd = rs.point_distance(np.zeros((1, 3)), np.array([point]), 1.0)
    assert pd.length[0] == pytest.approx(length, abs=1e-5)
    assert pd.domain[0] == domain
    # d_cp is the least d_cc over the final heading
    headings = np.linspace(-math.pi, math.pi, 4001)
    targets = np.column_stack([np.full(4001, point[0]), np.full(4001, point[1]), headings])
    assert rs.distance(np.zeros(3), targets, 1.0).min() == pytest.approx(length, abs=2e-3)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((2.0, 0.5), (-0.96601, -0.25850, -0.03399)),
        ((0.2, 0.3), (0.51408, -1.65848, -0.48592)),
        ((0.1, 1.9), (0.31207, -0.95006, -0.68793)),
    ],
)
def test_configuration_gradient_table_6_2(point: tuple[float, float],
                                          expected: tuple[float, float, float]) -> None:
    pd = rs.point_distance(np.zeros((1, 3)), np.array([point]), 1.0)
    assert np.allclose(pd.gradient_config[0], expected, atol=1e-5)


def test_point_gradients_match_finite_differences_away_from_the_j2_j3_arc() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    configs = _random_configs(rng, 300, 2.0)
    points = rng.uniform(-3, 3, (300, 2))
    pd = rs.point_distance(configs, points, 1.0)
    h = 1e-6
    fd = np.zeros((300, 3))
    for k in range(3):
        dv = np.zeros(3)
        dv[k] = h
        fd[:, k] = (rs.point_distance(configs + dv, points, 1.0).length
                    - rs.point_distance(configs - dv, points, 1.0).length) / (2 * h)
    # exclude points within 1e-3 of a turning circle (the j2/j3 kink)
    cos_t, sin_t = np.cos(configs[:, 2]), np.sin(configs[:, 2])
    rel = points - configs[:, :2]
    x = cos_t * rel[:, 0] + sin_t * rel[:, 1]
    y = -sin_t * rel[:, 0] + cos_t * rel[:, 1]
    ring = np.abs(np.hypot(np.abs(x), np.abs(y) - 1.0) - 1.0)
    smooth = (ring > 1e-3) & (np.abs(x) > 1e-3) & (np.abs(y) > 1e-3)
    assert smooth.sum() > 250
    assert np.abs(fd - pd.gradient_config)[smooth].max() < 1e-5


def test_segment_distance_is_never_above_dense_sampling() -> None:
    rng = np.random.default_rng(RNG_SEED + 3)
    k = 400
    configs = _random_configs(rng, k, 3.0)
    starts = rng.uniform(-4, 4, (k, 2))
    ends = starts + rng.uniform(-3, 3, (k, 2))
    radius = 0.8
    d, closest = rs.segment_distance(configs, starts, ends, radius)
    lam = np.linspace(0.0, 1.0, 4001)
    for i in range(k):
        pts = starts[i] + lam[:, None] * (ends[i] - starts[i])
        dense = rs.point_distance(configs[i : i + 1], pts, radius).length.min()
        assert d[i] <= dense + 1e-9
        assert d[i] >= dense - 0.05  # the exact minimum is between samples
    # the closest point is on the segment and realises the distance
    assert np.allclose(rs.point_distance(configs, closest, radius).length, d)


def test_segment_gradient_matches_finite_differences_including_kinks() -> None:
    rng = np.random.default_rng(RNG_SEED + 4)
    k = 300
    configs = _random_configs(rng, k, 3.0)
    starts = rng.uniform(-4, 4, (k, 2))
    ends = starts + rng.uniform(-3, 3, (k, 2))
    _d, closest, kinks = rs.segment_distance_detailed(configs, starts, ends, 1.0)
    grad = rs.segment_gradient(configs, starts, ends, closest, kinks, 1.0)
    h = 1e-6
    fd = np.zeros((k, 3))
    for j in range(3):
        dv = np.zeros(3)
        dv[j] = h
        fd[:, j] = (rs.segment_distance(configs + dv, starts, ends, 1.0)[0]
                    - rs.segment_distance(configs - dv, starts, ends, 1.0)[0]) / (2 * h)
    err = np.abs(fd - grad).max(axis=1)
    assert np.any(kinks != rs.KINK_NONE)  # the kink branch is exercised
    assert np.percentile(err, 98) < 1e-4


def test_bad_radius_is_refused() -> None:
    with pytest.raises(ValueError, match="turning radius"):
        rs.distance([0, 0, 0], [1, 0, 0], 0.0)
    with pytest.raises(ValueError, match="turning radius"):
        rs.point_distance(np.zeros(3), np.ones(2), -1.0)
