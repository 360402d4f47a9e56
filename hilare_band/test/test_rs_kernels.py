"""The compiled Reeds–Shepp kernels (rs_kernels) against their numpy references.

The kernels run the numpy code's formulas pair by pair with libm's transcendental functions,
which may differ from numpy's vectorised ones in the last bit: lengths and points agree to
1e-12 (relative to the turning radius for lengths near 0), not bit for bit. Where two words
tie to rounding the kernel may pick the other one: its path must then reach the goal with
the same length. Inputs: random, the degenerate cases of test_band_rs_fast_paths (coincident
configurations, turns on the spot, reversals, finite-difference neighbours; point,
axis-parallel and through-the-centre segments), and goals on the borders of the formulas'
domains.
"""

import math
from typing import Any

import numpy as np
import pytest
from shapely.geometry import box
from test_band_rs_fast_paths import (
    RADII,
    _configs,
    _corridor_band,
    _pairs_with_special_cases,
    _run,
    _segments_with_special_cases,
    use_numpy_paths,
)

from hilare.models.geometry import FloatArray
from hilare.models.robot import load_profile
from hilare_band import reeds_shepp as rs
from hilare_band import rs_kernels
from hilare_band.metrics import FD_STEP, ReedsSheppMetric
from hilare_band.obstacles import ObstacleSet

TOLERANCE = 1e-12


def _close(got: FloatArray, want: FloatArray, scale: float) -> bool:
    """|got − want| <= 1e-12 · max(|want|, scale), inf with inf."""
    finite = np.isfinite(want)
    if not np.array_equal(np.isfinite(got), finite):
        return False
    if not np.array_equal(got[~finite], want[~finite]):
        return False
    bound = TOLERANCE * np.maximum(np.abs(want[finite]), scale)
    return bool(np.all(np.abs(got[finite] - want[finite]) <= bound))


def _angle_gap(a: FloatArray, b: FloatArray) -> FloatArray:
    """|a − b| modulo 2π (±π are the same heading)."""
    return np.abs(np.mod(a - b + math.pi, 2.0 * math.pi) - math.pi)


def _domain_borders(radius: float) -> tuple[FloatArray, FloatArray]:
    """Pairs from the origin whose goal (R = 1 units) lies on a border of the formulas'
    domains: |ξ, η| of 8.3/8.9/8.11 equal to 4, 2 and √20 along the axes, with headings
    0, ±π/2, π (where the transforms' circles meet), and the same goals nudged by an ulp."""
    goals = []
    for d in (2.0, 4.0, math.sqrt(20.0), 2.0 * math.sqrt(2.0)):
        for heading in (0.0, 0.5 * math.pi, -0.5 * math.pi, math.pi):
            goals += [(d, 0.0, heading), (0.0, d, heading), (-d, 0.0, heading),
                      (d, 2.0, heading), (d - 1.0, 1.0, heading)]
    q = np.array(goals, dtype=np.float64)
    q = np.concatenate([q, np.nextafter(q, np.inf), np.nextafter(q, -np.inf)])
    q[:, :2] *= radius
    return np.zeros_like(q), q


def _all_pairs(rng: np.random.Generator, n: int, radius: float) -> tuple[FloatArray, FloatArray]:
    p, q = _pairs_with_special_cases(rng, n)
    bp, bq = _domain_borders(radius)
    return np.concatenate([p, bp]), np.concatenate([q, bq])


@pytest.mark.parametrize("radius", RADII)
def test_distance_kernel_matches_numpy(radius: float) -> None:
    rng = np.random.default_rng(41)
    p, q = _all_pairs(rng, 3000, radius)
    got, want = rs.distance(p, q, radius), rs.distance_numpy(p, q, radius)
    assert _close(got, want, radius)
    assert np.all(got[80:100] == 0.0)  # coincident configurations


@pytest.mark.parametrize("radius", RADII)
def test_shortest_paths_kernel_matches_numpy(radius: float) -> None:
    """Same lengths; the same pieces but where candidates tie, and then a path of the same
    length that reaches the goal."""
    rng = np.random.default_rng(42)
    p, q = _all_pairs(rng, 3000, radius)
    got, want = rs.shortest_paths(p, q, radius), rs.shortest_paths_numpy(p, q, radius)
    assert _close(got.length, want.length, radius)
    same = (got.word == want.word) & np.all(
        np.abs(got.segments - want.segments) <= 1e-12 * 2.0 * math.pi, axis=1)
    assert same.mean() > 0.98
    # the others are ties (a word, or the same word by another symmetry): every path ends at
    # its goal
    ends = rs.interpolate(p, got, 1.0)
    assert np.all(np.abs(ends[:, :2] - q[:, :2]) <= 1e-9 * max(radius, 1.0))
    assert np.all(_angle_gap(ends[:, 2], q[:, 2]) <= 1e-9)
    # distance and shortest_paths share the solver: the same lengths bit for bit
    assert np.array_equal(got.length, rs.distance(p, q, radius))


@pytest.mark.parametrize("radius", RADII)
def test_distance_differences_kernel_matches_numpy(radius: float) -> None:
    """The finite-difference gradients of d_cc (wanted partials, known first distances): the
    same masks; distances to 1e-12, differences to what 1e-12 on the distances allows
    (2e-12·(d + R)/step); the known distances are taken as given."""
    rng = np.random.default_rng(48)
    p, q = _all_pairs(rng, 600, radius)
    n = p.shape[0]
    wanted_p, wanted_q = rng.random((n, 3)) < 0.6, rng.random((n, 3)) < 0.4
    wanted_q[:50] = False
    metric = ReedsSheppMetric(radius)
    h = FD_STEP * radius
    for known in (None, rs.distance_numpy(p[:120], q[:120], radius)):
        got = metric.distance_gradients(p, q, wanted_p, wanted_q, known=known)
        want = metric.distance_gradients_numpy(p, q, wanted_p, wanted_q, known=known)
        assert _close(got[0], want[0], radius)
        allowed = 2e-12 * (want[0][:, None] + radius) / np.array([h, h, FD_STEP])
        for g, w, wanted in ((got[1], want[1], wanted_p), (got[2], want[2], wanted_q)):
            assert np.array_equal(np.isnan(g), ~wanted)
            assert np.all(np.abs(g[wanted] - w[wanted]) <= np.broadcast_to(allowed, g.shape)[
                wanted])
    # every partial without masks; a wrong known distance shows (it is not solved again)
    full = metric.distance_gradients(p, q)
    assert not np.any(np.isnan(full[1])) and not np.any(np.isnan(full[2]))
    wrong = rs.distance(p[:20], q[:20], radius) + 1.0
    d, gp, _ = metric.distance_gradients(p, q, wanted_p, wanted_q, known=wrong)
    assert np.array_equal(d[:20], wrong)
    assert np.array_equal(d[20:], full[0][20:])
    moved = p[:20].copy()
    moved[:, 0] += h
    shifted = rs.distance(moved, q[:20], radius)
    rows = wanted_p[:20, 0]
    assert np.array_equal(gp[:20][rows, 0], ((shifted - wrong) / h)[rows])


@pytest.mark.parametrize("radius", RADII)
def test_interpolation_kernel_matches_numpy(radius: float) -> None:
    """Along the same solved paths, at the ends, inside, and at fractions out of [0, 1]."""
    rng = np.random.default_rng(43)
    p, q = _all_pairs(rng, 1000, radius)
    paths = rs.shortest_paths_numpy(p, q, radius)
    n = p.shape[0]
    for fraction in (0.0, 1.0, rng.uniform(0.0, 1.0, n), rng.uniform(-0.5, 1.5, n)):
        got, want = rs.interpolate(p, paths, fraction), rs.interpolate_numpy(p, paths, fraction)
        assert np.all(np.abs(got[:, :2] - want[:, :2]) <= TOLERANCE * (np.abs(want[:, :2]) + 1))
        assert np.all(_angle_gap(got[:, 2], want[:, 2]) <= TOLERANCE * math.pi)


@pytest.mark.parametrize("radius", RADII)
def test_point_length_kernel_matches_numpy(radius: float) -> None:
    """d_cp (Table 6.1) on random points and on the domains' borders: the axes, C_L, C_5."""
    rng = np.random.default_rng(44)
    px, py = rng.uniform(-3.0, 3.0, (300, 49)), rng.uniform(-3.0, 3.0, (300, 49))
    px[:10], py[10:20] = 0.0, 0.0
    py[20:30] = 2.0 * radius
    t = rng.uniform(0.0, 2.0 * math.pi, (10, 49))
    px[30:40], py[30:40] = radius * np.cos(t), radius + radius * np.sin(t)
    px[40:50], py[40:50] = math.sqrt(5.0) * radius * np.cos(t), -radius + math.sqrt(
        5.0) * radius * np.sin(t)
    px[50:60], py[50:60] = 0.0, 0.0  # the reference point itself
    got = rs.point_distance_length(px, py, radius)
    assert got.shape == px.shape
    assert _close(got, rs.point_distance_length_numpy(px, py, radius), radius)
    assert np.all(got[50:60] == 0.0)


@pytest.mark.parametrize("radius", RADII)
def test_the_search_bound_of_d_cp_is_below_it(radius: float) -> None:
    """The lower bound that lets the d_cs search skip candidates (straight line, lateral
    reach) is below d_cp everywhere, by more than the search's margin, and tight in places
    (straight ahead; the lateral reach for points beside the robot)."""
    rng = np.random.default_rng(49)
    pts = np.abs(rng.uniform(-4.0, 4.0, (20000, 2))) * radius
    pts[:2000, 0] *= 1e-3  # beside the robot
    pts[2000:3000, 1] = 0.0  # straight ahead
    length = rs.point_distance_length_numpy(pts[:, 0], pts[:, 1], radius)
    bound = np.array([rs_kernels.dcp_lower_bound(x, y, radius) for x, y in pts])
    assert np.all(bound <= length + 1e-12 * np.maximum(length, radius))
    assert np.allclose(bound[2000:3000], length[2000:3000], rtol=1e-12)
    lateral = pts[:2000, 1] > radius
    assert np.all(length[:2000][lateral] - bound[:2000][lateral] < 0.5 * length[:2000][lateral])


@pytest.mark.parametrize("radius", RADII)
def test_point_gradient_kernel_matches_numpy(radius: float) -> None:
    """∂d_cp/∂p (Table 6.2), what segment_gradient takes at the closest points: random points
    and points on the axes, on C_L and C_5 and at the reference point, any heading."""
    rng = np.random.default_rng(47)
    configs = _configs(rng, 600)
    local = rng.uniform(-3.0, 3.0, (600, 2))
    local[:50, 0], local[50:100, 1] = 0.0, 0.0
    t = rng.uniform(0.0, 2.0 * math.pi, 50)
    local[100:150] = np.column_stack([radius * np.cos(t), radius + radius * np.sin(t)])
    local[150:200] = np.column_stack([math.sqrt(5.0) * radius * np.cos(t),
                                      -radius + math.sqrt(5.0) * radius * np.sin(t)])
    local[200:210] = 0.0
    c, s = np.cos(configs[:, 2]), np.sin(configs[:, 2])
    points = configs[:, :2] + np.column_stack([c * local[:, 0] - s * local[:, 1],
                                               s * local[:, 0] + c * local[:, 1]])
    got = np.empty((600, 3))
    rs_kernels.point_config_gradients(configs, points, radius, got)
    want = rs.point_distance(configs, points, radius).gradient_config
    # the gradient of j2 grows as 1/sin v near C_5's axis: relative to its size
    assert np.all(np.abs(got - want) <= 1e-9 * (np.abs(want) + 1.0))
    assert np.mean(np.all(np.abs(got - want) <= 1e-12 * (np.abs(want) + 1.0), axis=1)) > 0.95


@pytest.mark.parametrize("radius", RADII)
def test_segment_distance_kernel_matches_numpy(radius: float) -> None:
    """d_cs lengths agree; the closest point is the reference's or, where two candidates tie
    to rounding, a point of the segment at the same d_cp."""
    rng = np.random.default_rng(45)
    configs = _configs(rng, 1500)
    starts, ends = _segments_with_special_cases(rng, configs)
    got = rs.segment_distance_detailed(configs, starts, ends, radius)
    want = rs.segment_distance_detailed_numpy(configs, starts, ends, radius)
    assert _close(got[0], want[0], radius)
    same = np.all(np.abs(got[1] - want[1]) <= 1e-12 * (np.abs(want[1]) + 1.0), axis=1)
    assert same.mean() > 0.99
    assert np.array_equal(got[2][same], want[2][same])
    assert np.any(got[2] != rs.KINK_NONE)
    # the other closest points: on the segment, at the reported length
    rest = ~same
    d = rs.point_distance(configs[rest], got[1][rest], radius).length
    assert _close(d, got[0][rest], radius) if rest.any() else True
    # zero-length segments (rows 0-19): the point itself
    assert np.array_equal(got[1][:20], starts[:20])


def _obstacles(rng: np.random.Generator) -> tuple[ObstacleSet, FloatArray]:
    polygons = [box(x, y, x + w, y + h) for x, y, w, h in
                rng.uniform([0.0, 0.0, 0.1, 0.1], [10.0, 10.0, 1.0, 1.0], (12, 4))]
    starts = rng.uniform(0.0, 10.0, (30, 2))
    ends = starts + rng.uniform(-1.5, 1.5, (30, 2))
    ends[:3] = starts[:3]  # point obstacles
    return ObstacleSet.from_polygons(polygons).merged(ObstacleSet.from_segments(starts, ends)
                                                      ), starts


def test_free_radius_kernel_matches_numpy() -> None:
    """Radii, collision flags, witnesses and gradients among random obstacles (configurations
    inside some), with fewer segments than the bound takes, with none, and with a radius
    cap."""
    rng = np.random.default_rng(46)
    obstacles, starts = _obstacles(rng)
    configs = _configs(rng, 600, span=6.0) + np.array([5.0, 5.0, 0.0])
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    capped = ReedsSheppMetric(0.5, metric.body_radius, max_radius=0.6)
    cases = [(metric, metric.prepare(obstacles)), (capped, capped.prepare(obstacles)),
             (metric, ObstacleSet.from_segments(starts[:3], starts[:3] + 1.0)),
             (metric, ObstacleSet.from_segments(np.zeros((0, 2)), np.zeros((0, 2))))]
    for m, prepared in cases:
        got, want = m.free_radius(configs, prepared), m.free_radius_numpy(configs, prepared)
        assert _close(got.distance, want.distance, 0.5)
        assert np.array_equal(got.colliding, want.colliding)
        assert np.array_equal(np.isnan(got.witness), np.isnan(want.witness))
        same = np.all(np.abs(got.witness - want.witness) <= 1e-12 * 10.0, axis=1)
        witnessed = ~np.isnan(want.witness[:, 0])
        assert not witnessed.any() or same[witnessed].mean() > 0.99
        # the gradient follows the witness (Danskin): close where the witness is the same
        assert np.all(np.abs(got.gradient[same] - want.gradient[same]) <= 1e-6)
    assert np.sum(capped.free_radius(configs, capped.prepare(obstacles)).distance == 0.6) > 0


@pytest.mark.parametrize(("bubbles", "seed", "width"),
                         [(20, 36, 2.4), (40, 32, 2.4), (30, 35, 2.8)])
def test_band_updates_on_the_kernels_follow_the_numpy_ones(
    monkeypatch: pytest.MonkeyPatch, bubbles: int, seed: int, width: float
) -> None:
    """40 updates through insertions, deletions and refusals: the same events and statuses;
    the centres, radii and velocities to rounding (amplified by the finite differences)."""
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    fast = _run(_corridor_band(metric, bubbles, seed, width), 40)
    with monkeypatch.context() as patch:
        use_numpy_paths(patch)
        ref = _run(_corridor_band(metric, bubbles, seed, width), 40)
    for k, (got, want) in enumerate(zip(fast, ref, strict=True)):
        centres, radii, _grads, velocities, movable, status, report = got
        assert centres.shape == want[0].shape, f"update {k}"
        assert np.all(np.abs(centres - want[0]) <= 1e-6), f"update {k}"
        assert np.all(np.abs(radii - want[1]) <= 1e-6), f"update {k}"
        assert np.all(np.abs(velocities - want[3]) <= 1e-4), f"update {k}"
        assert np.array_equal(movable, want[4])
        assert status == want[5]
        assert (report.inserted, report.deleted, report.refused) == (
            want[6].inserted, want[6].deleted, want[6].refused), f"update {k}"
    assert sum(state[-1].inserted for state in fast) > 0
    assert sum(state[-1].deleted for state in fast) > 0


def test_warm_up_leaves_every_kernel_compiled() -> None:
    """After warm_up, no kernel compiles on its first real call: each has one signature
    (float64/int64/bool C-contiguous writeable arrays, whatever the callers passed)."""
    rs_kernels.warm_up()
    kernels: list[Any] = [rs_kernels.rs_distance, rs_kernels.rs_distance_gradients,
               rs_kernels.rs_shortest_paths, rs_kernels.rs_interpolate, rs_kernels.point_lengths,
               rs_kernels.point_config_gradients, rs_kernels.segment_distances,
               rs_kernels.free_radius_search]
    before = [len(k.signatures) for k in kernels]
    assert all(count >= 1 for count in before)
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    band = _corridor_band(metric, 20, 36, 2.4)
    _run(band, 3)
    assert [len(k.signatures) for k in kernels] == before == [1] * len(kernels)
