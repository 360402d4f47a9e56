"""Chapter-6 metric shapes (digest T6.7-T6.9): ∇d_cs jumps, Fig. 6.1/6.2 bubbles, RS balls."""

import math

import numpy as np
import pytest
from shapely import contains_xy
from shapely.geometry import MultiPoint, box

from hilare_band import reeds_shepp as rs
from hilare_band.metrics import (
    DiffDriveMetric,
    ReedsSheppMetric,
    plotter_arm_distance,
    rotating_robot_distance,
)
from hilare_band.obstacles import DiscShape, ObstacleSet, PolygonShape

R = 1.0


# -- T6.7 (Fig. 6.7): where ∇d_cs jumps --------------------------------------------------------


def test_gradient_of_dcs_jumps_only_on_j2_j3_and_where_the_closest_point_jumps() -> None:
    """A grid of configurations (heading 0.3) below the segment (−1, 1)-(1, 1)."""
    start, end = np.array([-1.0, 1.0]), np.array([1.0, 1.0])
    obstacles = ObstacleSet.from_segments([start], [end])
    h = 0.02
    xs, ys = np.arange(-1.5, 1.5, h), np.arange(-1.5, 0.5, h)
    gx, gy = np.meshgrid(xs, ys)
    cfg = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.3)])
    clear = ReedsSheppMetric(R).free_radius(cfg, obstacles)
    assert not clear.colliding.any()
    _, _, kinks = rs.segment_distance_detailed(cfg, start, end, R)
    domain = rs.point_distance(cfg, clear.witness, R).domain
    shape = gx.shape
    grad = clear.gradient[:, :2].reshape((*shape, 2))
    witness = clear.witness.reshape((*shape, 2))
    dom = domain.reshape(shape)
    on_circle = (kinks == rs.KINK_CIRCLE).reshape(shape)  # closest point on C_L: j2/j3
    counts = {"j2/j3": 0, "closest point": 0, "unexplained": 0}
    smooth_max = 0.0
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        ia, ib = tuple(a), tuple(b)
        jump = np.linalg.norm(grad[ia] - grad[ib], axis=-1)
        pair = np.sort(np.stack([dom[ia], dom[ib]]), axis=0)
        j23 = ((pair[0] == 2) & (pair[1] == 3)) | on_circle[ia] | on_circle[ib]
        moved = np.linalg.norm(witness[ia] - witness[ib], axis=-1) > 5 * h
        big = jump > 0.3  # 0.3 over 2 cm: a jump, not a slope
        counts["j2/j3"] += int(np.sum(big & j23 & ~moved))
        counts["closest point"] += int(np.sum(big & moved))
        counts["unexplained"] += int(np.sum(big & ~j23 & ~moved))
        smooth_max = max(smooth_max, float(jump[~j23 & ~moved].max()))
    assert counts["j2/j3"] > 0, counts  # Fig. 6.7 a-b
    assert counts["closest point"] > 0, counts  # Fig. 6.7 c-d
    assert counts["unexplained"] == 0, counts
    assert smooth_max < 0.3


# -- T6.8 (Figs. 6.1, 6.2): rotating-robot and plotter-arm bubbles ------------------------------

RECT = PolygonShape(np.array([[0.4, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.4, -0.3]]))


@pytest.mark.parametrize("body", [DiscShape(0.5), RECT], ids=["disc", "rectangle"])
def test_translation_plus_rotation_bubble_is_free(body: DiscShape | PolygonShape) -> None:
    """Robot enclosed by r = 0.5 at (0, 0, 0), nearest obstacle 1.5 away (Fig. 6.1)."""
    r = body.enclosing_radius
    assert r == pytest.approx(0.5)
    reach = 0.4 if isinstance(body, PolygonShape) else 0.5  # extent towards the wall at θ = 0
    obstacles = ObstacleSet.from_polygons([box(reach + 1.5, -3, 3, 3), box(-3, -3, 3, -2.6)])
    q = np.array([0.0, 0.0, 0.0])
    d = float(body.clearance(q[None], obstacles).distance[0])
    assert d == pytest.approx(1.5)
    rng = np.random.default_rng(68)
    samples = rng.uniform([-d, -d, -d / r], [d, d, d / r], size=(40000, 3))
    cost = rotating_robot_distance(q, samples, r)
    inside = samples[cost < d]
    assert inside.shape[0] > 3000
    clear = body.clearance(inside, obstacles)
    assert not clear.colliding.any()
    # no body point moved farther than d_t + d_r
    assert np.all(clear.distance >= d - cost[cost < d] - 1e-9)
    # the diff-drive metric bounds d_t + d_r from above: its bubbles are inside and free too
    diff = DiffDriveMetric(body).distance(q, samples)
    assert np.all(diff >= cost - 1e-9)
    if isinstance(body, PolygonShape):
        # without the rotation term the rectangle's corners reach the wall
        translated = samples[np.hypot(samples[:, 0], samples[:, 1]) < d]
        assert body.clearance(translated, obstacles).colliding.any()


def _arm_bubble(rho_q: float, d: float, h: float = 0.02) -> tuple[float, float, float]:
    """Area, roundness (area over the circle about the centroid through the farthest tip) and
    angular half-width of the tips reachable in B((ρ_q, 0), d) (Fig. 6.2)."""
    span = rho_q + d + 0.1
    xs = np.arange(-span, span, h)
    gx, gy = np.meshgrid(xs, xs)
    tips = np.column_stack([np.hypot(gx.ravel(), gy.ravel()), np.arctan2(gy.ravel(), gx.ravel())])
    inside = plotter_arm_distance(np.array([[rho_q, 0.0]]), tips) < d
    pts = np.column_stack([gx.ravel(), gy.ravel()])[inside]
    area = float(inside.sum() * h * h)
    far = float(np.hypot(*(pts - pts.mean(axis=0)).T).max())
    return area, area / (math.pi * far**2), float(np.abs(tips[inside, 1]).max())


def test_plotter_arm_bubbles_widen_with_d_and_tend_to_a_circle() -> None:
    """Arm at (ρ, θ) = (1, 0), d ∈ {0.5, 1, 2}, then larger d; and ρ_q = 0 (Fig. 6.2)."""
    shapes = {d: _arm_bubble(1.0, d) for d in (0.5, 1.0, 2.0, 4.0, 8.0)}
    areas = [shapes[d][0] for d in (0.5, 1.0, 2.0)]
    widths = [shapes[d][2] for d in (0.5, 1.0, 2.0)]
    assert areas[0] < areas[1] < areas[2]
    assert widths[0] < widths[1] < widths[2]
    # the arm tip runs ρ_q·Δθ: the half-width is d/ρ_q (grid-limited)
    assert widths == pytest.approx([0.5, 1.0, 2.0], abs=0.03)
    roundness = [shapes[d][1] for d in (0.5, 1.0, 2.0, 4.0, 8.0)]
    # measured 0.63, 0.57, 0.74, 0.89, 0.94: the approach to the circle is monotone from d = 1
    # (the thesis's claim is the limit d → ∞)
    assert roundness[2] > max(roundness[:2])
    assert roundness[1] < roundness[2] < roundness[3] < roundness[4]
    assert roundness[4] > 0.9
    # with the arm folded (ρ_q = 0) the bubble is a disc of radius d
    for d in (0.5, 1.0, 2.0):
        area, round_0, _ = _arm_bubble(0.0, d)
        assert round_0 > 0.99
        assert area == pytest.approx(math.pi * d * d, rel=0.03)


# -- T6.9 (Fig. 6.5): slices of RS balls and d_cp level sets -------------------------------------


@pytest.mark.parametrize("theta", [0.0, math.pi / 4, math.pi / 2])
def test_reeds_shepp_ball_slices_are_not_convex(theta: float) -> None:
    """{(x, y) : d_cc((0,0,0), (x, y, θ)) ≤ r}, r ∈ {0.5, 1.5, 3}."""
    for r in (0.5, 1.5, 3.0):
        h = r / 80.0
        xs = np.arange(-r - h, r + 2 * h, h)  # d_cc >= the Euclidean distance
        gx, gy = np.meshgrid(xs, xs)
        q = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, theta)])
        d = rs.distance(np.zeros(3), q, R)
        # a heading change θ costs at least R|θ|: the slices with r < R|θ| are empty
        assert d.min() >= R * theta - 1e-9
        inside = d <= r
        if r < R * theta:
            assert not inside.any()
            continue
        assert inside.sum() >= 10
        hull = MultiPoint(q[inside, :2]).convex_hull
        # points inside the hull of the slice but outside the slice: not convex
        gap = contains_xy(hull, q[:, 0], q[:, 1]) & (d > r + 0.01 * r)
        assert gap.any(), (theta, r)


def test_dcp_level_sets_follow_the_three_domains() -> None:
    """d_cp by the closed forms against min over the final heading of d_cc, with the domains."""
    xs = np.linspace(0.05, 3.0, 14)
    gx, gy = np.meshgrid(xs, xs)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    dcp = rs.point_distance(np.zeros(3), pts, R)
    headings = np.linspace(-math.pi, math.pi, 1441)
    cfg = np.column_stack([np.repeat(pts, headings.size, axis=0),
                           np.tile(headings, pts.shape[0])])
    brute = rs.distance(np.zeros(3), cfg, R).reshape(pts.shape[0], headings.size).min(axis=1)
    # the sampled minimum is above the true one by at most R·Δθ/2
    assert np.all(brute >= dcp.length - 1e-9)
    assert np.all(brute - dcp.length <= R * (headings[1] - headings[0]))
    # the domains are the regions of Fig. 6.3: C_L (centre (0, R), radius R), C_5 (centre
    # (0, −R), radius √5 R) and the half-line x = R above C_L
    x, y = pts[:, 0], pts[:, 1]
    in_cl = x**2 + (y - R) ** 2 < R**2
    in_c5 = x**2 + (y + R) ** 2 < 5 * R**2
    above = (~in_cl) & (x < R) & (y > R)
    expected = np.where(in_cl & in_c5, 2, np.where(in_cl | above, 1, 3))
    assert np.array_equal(dcp.domain, expected)
    assert set(dcp.domain.tolist()) == {1, 2, 3}
    # each level set d_cp = c runs through the domains of its lengths
    for c, kinds in ((0.5, {2, 3}), (1.5, {2, 3}), (3.0, {1, 3})):
        near = np.abs(dcp.length - c) < 0.35
        assert kinds <= set(dcp.domain[near].tolist()), c
