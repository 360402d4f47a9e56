"""The fast paths of the Reeds–Shepp band update give the previous computations' results.

Each test compares a fast path with the code it replaced, kept below as reference functions
(verbatim from commit fb18722, renamed ``_ref_*``), on random inputs with the degenerate cases
mixed in (zero-length, axis-parallel and through-the-centre segments, turns on the spot,
reversals). Equality is bit for bit (``np.array_equal``): the fast paths do the same floating-
point operations on the same values, they only skip, share or batch them.
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from shapely.geometry import box

from hilare.models.geometry import FloatArray
from hilare.models.robot import load_profile
from hilare_band import metrics
from hilare_band import reeds_shepp as rs
from hilare_band.bubble_band import BubbleBand, BubbleBandParams
from hilare_band.metrics import NEAREST_FOR_BOUND, DiffDriveMetric, MetricPaths, ReedsSheppMetric
from hilare_band.obstacles import (
    Clearance,
    ObstacleSet,
    PolygonShape,
    point_clearance,
    point_segment_distances,
)

RADII = (0.5, 1.0, 2.3)


def use_numpy_paths(patch: pytest.MonkeyPatch) -> None:
    """The Reeds–Shepp metric on its numpy functions instead of the compiled kernels."""
    for name in ("distance", "shortest_paths", "interpolate", "point_distance_length",
                 "segment_distance_detailed"):
        patch.setattr(rs, name, getattr(rs, f"{name}_numpy"))
    patch.setattr(ReedsSheppMetric, "free_radius", ReedsSheppMetric.free_radius_numpy)
    patch.setattr(ReedsSheppMetric, "distance_gradients",
                  ReedsSheppMetric.distance_gradients_numpy)

# -- reference: the Reeds–Shepp code before the fast paths (fb18722) ----------------------------


def _ref_mod2pi(x: FloatArray) -> FloatArray:
    return np.asarray(x - 2.0 * math.pi * np.round(x / (2.0 * math.pi)), dtype=np.float64)


def _ref_lp_sp_lp(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.1
    xi, eta = x - np.sin(phi), y - 1.0 + np.cos(phi)
    u = np.hypot(xi, eta)
    t = np.arctan2(eta, xi)
    v = _ref_mod2pi(phi - t)
    return (t >= -rs._ZERO) & (v >= -rs._ZERO), t, u, v


def _ref_lp_sp_rp(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.2
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    u1 = xi * xi + eta * eta
    ok = u1 >= 4.0
    u = np.sqrt(np.maximum(u1 - 4.0, 0.0))
    t = _ref_mod2pi(np.arctan2(eta, xi) + np.arctan2(2.0, u))
    v = _ref_mod2pi(t - phi)
    return ok & (t >= -rs._ZERO) & (v >= -rs._ZERO), t, u, v


def _ref_lp_rm_l(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.3 / 8.4
    xi, eta = x - np.sin(phi), y - 1.0 + np.cos(phi)
    u1 = np.hypot(xi, eta)
    ok = u1 <= 4.0
    u = -2.0 * np.arcsin(np.clip(0.25 * u1, -1.0, 1.0))
    t = _ref_mod2pi(np.arctan2(eta, xi) + 0.5 * u + math.pi)
    v = _ref_mod2pi(phi - t + u)
    return ok & (t >= -rs._ZERO) & (u <= rs._ZERO), t, u, v


def _ref_tau_omega(
    u: FloatArray, v: FloatArray, xi: FloatArray, eta: FloatArray, phi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    delta = _ref_mod2pi(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = np.where(t2 < 0.0, _ref_mod2pi(t1 + math.pi), _ref_mod2pi(t1))
    return tau, _ref_mod2pi(tau - u + v - phi)


def _ref_lp_rup_lum_rm(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.7
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = 0.25 * (2.0 + np.hypot(xi, eta))
    ok = rho <= 1.0
    u = np.arccos(np.clip(rho, -1.0, 1.0))
    t, v = _ref_tau_omega(u, -u, xi, eta, phi)
    return ok & (t >= -rs._ZERO) & (v <= rs._ZERO), t, u, v


def _ref_lp_rum_lum_rp(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.8
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    u = -np.arccos(np.clip(rho, -1.0, 1.0))
    ok = (rho >= 0.0) & (rho <= 1.0) & (u >= -rs.HALF_PI)
    t, v = _ref_tau_omega(u, u, xi, eta, phi)
    return ok & (t >= -rs._ZERO) & (v >= -rs._ZERO), t, u, v


def _ref_lp_rm_sm_lm(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.9
    xi, eta = x - np.sin(phi), y - 1.0 + np.cos(phi)
    rho = np.hypot(xi, eta)
    ok = rho >= 2.0
    r = np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    u = 2.0 - r
    t = _ref_mod2pi(np.arctan2(eta, xi) + np.arctan2(r, -2.0))
    v = _ref_mod2pi(phi - rs.HALF_PI - t)
    return ok & (t >= -rs._ZERO) & (u <= rs._ZERO) & (v <= rs._ZERO), t, u, v


def _ref_lp_rm_sm_rm(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.10
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = np.hypot(-eta, xi)
    ok = rho >= 2.0
    t = np.arctan2(xi, -eta)
    u = 2.0 - rho
    v = _ref_mod2pi(t + rs.HALF_PI - phi)
    return ok & (t >= -rs._ZERO) & (u <= rs._ZERO) & (v <= rs._ZERO), t, u, v


def _ref_lp_rm_s_lm_rp(x: FloatArray, y: FloatArray, phi: FloatArray) -> rs.Formula:  # 8.11
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = np.hypot(xi, eta)
    u = 4.0 - np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    ok = (rho >= 2.0) & (u <= rs._ZERO)
    t = _ref_mod2pi(np.arctan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _ref_mod2pi(t - phi)
    return ok & (t >= -rs._ZERO) & (v >= -rs._ZERO), t, u, v


def _ref_candidates(
    x: FloatArray, y: FloatArray, phi: FloatArray, want_segments: bool = True
) -> tuple[FloatArray, NDArray[np.int64], FloatArray]:
    """The 44 candidates as computed before the shared values (verbatim).

    The time-flip, reflection and backward symmetries only change signs and swap coordinates,
    so every base formula is evaluated once on the stacked transformed inputs (4N or 8N
    values) rather than once per symmetry. ``want_segments=False`` skips the pieces.
    """
    n = x.shape[0]
    cos_p, sin_p = np.cos(phi), np.sin(phi)
    xb = x * cos_p + y * sin_p
    yb = x * sin_p - y * cos_p
    # forward transforms: identity, time flip, reflection, both; then the same backward
    x4 = np.concatenate([x, -x, x, -x])
    y4 = np.concatenate([y, y, -y, -y])
    p4 = np.concatenate([phi, -phi, -phi, phi])
    x8 = np.concatenate([x4, xb, -xb, xb, -xb])
    y8 = np.concatenate([y4, yb, yb, -yb, -yb])
    p8 = np.concatenate([p4, phi, -phi, -phi, phi])
    flip = np.array([1.0, -1.0, 1.0, -1.0])[:, None]
    refl = np.array([0, 0, 1, 1], dtype=np.int64)
    quarter = flip * rs.HALF_PI * np.ones((1, n))

    lengths: list[FloatArray] = []
    words: list[NDArray[np.int64]] = []
    slots: list[list[FloatArray]] = [[], [], [], [], []]

    def rows(result: rs.Formula, count: int) -> rs.Formula:
        ok, t, u, v = result
        return ok.reshape(count, n), t.reshape(count, n), u.reshape(count, n), v.reshape(count, n)

    def add(ok: rs.BoolArray, total: FloatArray, word: NDArray[np.int64],
            pieces: tuple[FloatArray, ...]) -> None:
        lengths.append(np.where(ok, total, np.inf))
        words.append(word)
        if want_segments:
            zero = np.zeros(total.shape)
            for k in range(5):
                slots[k].append(pieces[k] if k < len(pieces) else zero)

    # CSC (8.1, 8.2)
    for formula, base in ((_ref_lp_sp_lp, 14), (_ref_lp_sp_rp, 12)):
        ok, t, u, v = rows(formula(x4, y4, p4), 4)
        add(ok, np.abs(t) + np.abs(u) + np.abs(v), base + refl,
            (flip * t, flip * u, flip * v))
    # CCC (8.3, 8.4), forward then backward
    ok, t, u, v = rows(_ref_lp_rm_l(x8, y8, p8), 8)
    total = np.abs(t) + np.abs(u) + np.abs(v)
    add(ok[:4], total[:4], refl, (flip * t[:4], flip * u[:4], flip * v[:4]))
    add(ok[4:], total[4:], refl, (flip * v[4:], flip * u[4:], flip * t[4:]))
    # CCCC (8.7, 8.8)
    ok, t, u, v = rows(_ref_lp_rup_lum_rm(x4, y4, p4), 4)
    add(ok, np.abs(t) + 2.0 * np.abs(u) + np.abs(v), 2 + refl,
        (flip * t, flip * u, -flip * u, flip * v))
    ok, t, u, v = rows(_ref_lp_rum_lum_rp(x4, y4, p4), 4)
    add(ok, np.abs(t) + 2.0 * np.abs(u) + np.abs(v), 2 + refl,
        (flip * t, flip * u, flip * u, flip * v))
    # CCSC (8.9, 8.10) with a fixed quarter turn, forward then backward
    lsl = rows(_ref_lp_rm_sm_lm(x8, y8, p8), 8)
    lsr = rows(_ref_lp_rm_sm_rm(x8, y8, p8), 8)
    for result, base in ((lsl, 4), (lsr, 8)):
        ok, t, u, v = result[0][:4], result[1][:4], result[2][:4], result[3][:4]
        add(ok, np.abs(t) + np.abs(u) + np.abs(v) + rs.HALF_PI, base + refl,
            (flip * t, -quarter, flip * u, flip * v))
    for result, base in ((lsl, 6), (lsr, 10)):
        ok, t, u, v = result[0][4:], result[1][4:], result[2][4:], result[3][4:]
        add(ok, np.abs(t) + np.abs(u) + np.abs(v) + rs.HALF_PI, base + refl,
            (flip * v, flip * u, -quarter, flip * t))
    # CCSCC (8.11) with two fixed quarter turns
    ok, t, u, v = rows(_ref_lp_rm_s_lm_rp(x4, y4, p4), 4)
    add(ok, np.abs(t) + np.abs(u) + np.abs(v) + math.pi, 16 + refl,
        (flip * t, -quarter, flip * u, -quarter, flip * v))
    all_lengths = np.concatenate(lengths, axis=0)
    all_words = np.concatenate(words)
    all_segs = (
        np.stack([np.concatenate(slot, axis=0) for slot in slots], axis=-1)
        if want_segments else np.zeros((0, n, 5))
    )
    return all_lengths, all_words, all_segs


def _ref_distance(p: FloatArray, q: FloatArray, radius: float) -> FloatArray:
    x, y, phi = rs._relative(p, q)
    lengths, _, _ = _ref_candidates(x / radius, y / radius, phi, want_segments=False)
    return np.asarray(lengths.min(axis=0) * radius, dtype=np.float64)


def _ref_shortest_paths(p: FloatArray, q: FloatArray, radius: float) -> rs.ReedsSheppPaths:
    pa, qa = rs._pairs(p, q)
    x, y, phi = rs._relative(pa, qa)
    lengths, words, segs = _ref_candidates(x / radius, y / radius, phi)
    best = np.argmin(lengths, axis=0)
    cols = np.arange(pa.shape[0])
    return rs.ReedsSheppPaths(lengths[best, cols] * radius, words[best], segs[best, cols],
                              radius)


def _ref_point_distance_length(px: FloatArray, py: FloatArray, radius: float) -> FloatArray:
    return rs._dcp_first_quadrant(np.abs(px), np.abs(py), radius)[0]


def _ref_segment_candidates(a: FloatArray, b: FloatArray, radius: float) -> FloatArray:
    """The segment candidates as computed before the (K, 8) batch: one quadrant fold and one
    normal side at a time (verbatim)."""
    r = radius
    e = b - a
    ee = np.sum(e * e, axis=-1)
    nonzero = ee > 1e-24
    safe_ee = np.where(nonzero, ee, 1.0)
    norm = np.sqrt(safe_ee)
    lams: list[FloatArray] = [np.zeros(a.shape[0]), np.ones(a.shape[0])]
    # axis crossings (kinks of the folding |X|, |Y|)
    for k in (0, 1):
        ek = e[:, k]
        ok = np.abs(ek) > 1e-15
        lams.append(np.where(ok, -a[:, k] / np.where(ok, ek, 1.0), np.nan))
    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            flip = np.array([sx, sy])
            af = a * flip
            ef = e * flip
            nrm = np.stack([-ef[:, 1], ef[:, 0]], axis=-1) / norm[:, None]
            # C_L crossings: the j2/j3 boundary, where d_cp has a kink
            for lam in rs._line_circle(af, ef, np.array([0.0, r]), r):
                lams.append(lam)
            for sign in (1.0, -1.0):
                nu = sign * nrm
                # j3: final straight piece along ν, tangent point T(v) on C_L
                v = np.arctan2(nu[:, 1], nu[:, 0])
                tangent = np.stack([r * np.sin(v), r * (1.0 - np.cos(v))], axis=-1)
                d = np.sum(nu * (af - tangent), axis=-1)
                foot = tangent + d[:, None] * nu
                lams.append(np.sum((foot - af) * ef, axis=-1) / safe_ee)
                # j1: final straight piece along ν = (−sin u, cos u), starting at Q(u)
                u = np.arctan2(-nu[:, 0], nu[:, 1])
                q = np.stack(
                    [r * np.cos(u) - 2.0 * r * np.sin(u), r * np.sin(u) + 2.0 * r * np.cos(u) - r],
                    axis=-1,
                )
                d = np.sum(nu * (af - q), axis=-1)
                foot = q + d[:, None] * nu
                lams.append(np.sum((foot - af) * ef, axis=-1) / safe_ee)
                # j2: gradient along the line of centres (−sin u, cos u) = ν; the point is on
                # the second turning circle, centre C2(u) = (−2R sin u, 2R cos u − R)
                centre2 = np.stack([-2.0 * r * np.sin(u), 2.0 * r * np.cos(u) - r], axis=-1)
                ww = af - centre2
                bb = np.sum(ww * ef, axis=-1)
                cc = np.sum(ww * ww, axis=-1) - r * r
                disc = bb * bb - ee * cc
                ok = disc >= 0.0
                root = np.sqrt(np.where(ok, disc, 0.0))
                lams.append(np.where(ok, (-bb - root) / safe_ee, np.nan))
                lams.append(np.where(ok, (-bb + root) / safe_ee, np.nan))
    for lam in rs._SAFEGUARD_SAMPLES:
        lams.append(np.full(a.shape[0], lam))
    out = np.stack(lams, axis=-1)
    out = np.where((out >= 0.0) & (out <= 1.0), out, np.nan)
    # a degenerate segment is a point: its first end is the only candidate
    out[~nonzero, 1:] = np.nan
    return out


def _ref_segment_distance_detailed(
    configs: FloatArray, starts: FloatArray, ends: FloatArray, radius: float
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    c, s, t = configs, starts, ends
    k = c.shape[0]
    cos_t, sin_t = np.cos(c[:, 2])[:, None], np.sin(c[:, 2])[:, None]

    def to_robot(pts: FloatArray) -> FloatArray:
        dx = pts[:, 0:1] - c[:, 0:1]
        dy = pts[:, 1:2] - c[:, 1:2]
        return np.concatenate([cos_t * dx + sin_t * dy, -sin_t * dx + cos_t * dy], axis=-1)

    a = to_robot(s)
    b = to_robot(t)
    lam = _ref_segment_candidates(a, b, radius)
    lam_safe = np.where(np.isnan(lam), 0.0, lam)
    px = a[:, 0:1] + lam_safe * (b[:, 0:1] - a[:, 0:1])
    py = a[:, 1:2] + lam_safe * (b[:, 1:2] - a[:, 1:2])
    lengths = _ref_point_distance_length(px, py, radius)
    lengths = np.where(np.isnan(lam), np.inf, lengths)
    best = np.argmin(lengths, axis=1)
    rows = np.arange(k)
    closest = s + lam_safe[rows, best][:, None] * (t - s)
    return lengths[rows, best], np.asarray(closest, dtype=np.float64), rs._KINKS[best]


def _ref_interpolate(p: FloatArray, paths: rs.ReedsSheppPaths, fraction: FloatArray
                     ) -> FloatArray:
    """rs.interpolate with its advance step as it was (trigonometry per branch)."""

    def advance(x: FloatArray, y: FloatArray, th: FloatArray, letter: NDArray[np.int64],
                s: FloatArray, radius: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        left = letter == rs._L
        right = letter == rs._R
        straight = letter == rs._S
        nx = np.where(straight, x + radius * s * np.cos(th), x)
        ny = np.where(straight, y + radius * s * np.sin(th), y)
        nx = np.where(left, x + radius * (np.sin(th + s) - np.sin(th)), nx)
        ny = np.where(left, y - radius * (np.cos(th + s) - np.cos(th)), ny)
        nx = np.where(right, x - radius * (np.sin(th - s) - np.sin(th)), nx)
        ny = np.where(right, y + radius * (np.cos(th - s) - np.cos(th)), ny)
        nth = np.where(left, th + s, np.where(right, th - s, th))
        return nx, ny, nth

    frac = np.broadcast_to(np.asarray(fraction, dtype=np.float64), paths.length.shape)
    remaining = np.clip(frac, 0.0, 1.0) * paths.length / paths.radius
    x, y, th = p[:, 0].copy(), p[:, 1].copy(), p[:, 2].copy()
    letters = rs._WORD_TABLE[paths.word]
    for k in range(5):
        seg = paths.segments[:, k]
        step = np.sign(seg) * np.minimum(np.abs(seg), remaining)
        remaining = remaining - np.abs(step)
        x, y, th = advance(x, y, th, letters[:, k], step, paths.radius)
    return np.stack([x, y, np.mod(th + math.pi, 2.0 * math.pi) - math.pi], axis=-1)


def _ref_free_radius(metric: ReedsSheppMetric, configs: FloatArray, prepared: ObstacleSet
                     ) -> Clearance:
    """ReedsSheppMetric.free_radius before the repeated argmins and the x/y distances
    (verbatim from dfe9a6e)."""
    cfg = np.atleast_2d(np.asarray(configs, dtype=np.float64))
    n = cfg.shape[0]
    r = metric.turning_radius
    radius = np.full(n, metric.max_radius)
    grad = np.zeros((n, 3))
    witness = np.full((n, 2), np.nan)
    if len(prepared) > 0:
        euclid, closest = point_segment_distances(cfg[:, :2], prepared.starts, prepared.ends)
        # upper bound: d_cp at the Euclidean closest points of the few nearest segments
        m = euclid.shape[1]
        near = min(NEAREST_FOR_BOUND, m)
        idx = np.argpartition(euclid, near - 1, axis=1)[:, :near] if near < m else \
            np.broadcast_to(np.arange(m), (n, m))
        rows_n = np.arange(n)[:, None]
        pts = closest[rows_n, idx]
        cos_t, sin_t = np.cos(cfg[:, 2])[:, None], np.sin(cfg[:, 2])[:, None]
        dx = pts[..., 0] - cfg[:, 0:1]
        dy = pts[..., 1] - cfg[:, 1:2]
        upper = rs.point_distance_length(
            cos_t * dx + sin_t * dy, -sin_t * dx + cos_t * dy, r
        ).min(axis=1)
        bound = np.minimum(upper, metric.max_radius)
        rows, cols = np.nonzero(euclid <= bound[:, None] + 1e-12)
        if rows.size:
            lengths, points, kinks = rs.segment_distance_detailed(
                cfg[rows], prepared.starts[cols], prepared.ends[cols], r
            )
            order = np.lexsort((lengths, rows))
            first = np.ones(order.size, dtype=bool)
            first[1:] = rows[order][1:] != rows[order][:-1]
            pick = order[first]
            better = lengths[pick] < radius[rows[pick]]
            pick = pick[better]
            who = rows[pick]
            radius[who] = lengths[pick]
            witness[who] = points[pick]
            if who.size:
                grad[who] = rs.segment_gradient(
                    cfg[who], prepared.starts[cols[pick]], prepared.ends[cols[pick]],
                    witness[who], kinks[pick], r,
                )
    inside = prepared.inside_solid(cfg[:, :2]) if prepared.solids else np.zeros(n, bool)
    colliding = inside | (radius <= 0.0)
    if np.any(inside):
        # inside a grown obstacle: leave it along the nearest edge (Euclidean way out)
        out = point_clearance(cfg[inside, :2], prepared)
        grad[inside] = out.gradient
    radius = np.where(colliding, 0.0, radius)
    return Clearance(radius, grad, colliding, witness)


# -- inputs -------------------------------------------------------------------------------------


def _configs(rng: np.random.Generator, n: int, span: float = 3.0) -> FloatArray:
    return rng.uniform([-span, -span, -math.pi], [span, span, math.pi], (n, 3))


def _pairs_with_special_cases(rng: np.random.Generator, n: int) -> tuple[FloatArray, FloatArray]:
    """Random pairs; then turns on the spot, same heading, the same configuration, reversals,
    and the band's finite-difference neighbours (1e-7 apart)."""
    p, q = _configs(rng, n), _configs(rng, n)
    q[:40, :2] = p[:40, :2]
    q[40:80, 2] = p[40:80, 2]
    q[80:100] = p[80:100]
    q[100:140, 2] = p[100:140, 2] + math.pi
    q[140:200] = p[140:200] + rng.normal(0.0, 1e-7, (60, 3))
    return p, q


def _segments_with_special_cases(
    rng: np.random.Generator, configs: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Segments near the configurations: random, points, axis-parallel, through the centre."""
    k = configs.shape[0]
    starts = configs[:, :2] + rng.uniform(-2.0, 2.0, (k, 2))
    ends = starts + rng.uniform(-2.0, 2.0, (k, 2))
    ends[:20] = starts[:20]  # point obstacles
    ends[20:40, 0] = starts[20:40, 0]  # parallel to the world axes
    ends[40:60, 1] = starts[40:60, 1]
    starts[60:80] = configs[60:80, :2]  # starting at the reference point
    # along the robot's own axes (the folds' kinks)
    heading = np.column_stack([np.cos(configs[80:100, 2]), np.sin(configs[80:100, 2])])
    starts[80:100] = configs[80:100, :2] - heading
    ends[80:100] = configs[80:100, :2] + 2.0 * heading
    return starts, ends


# -- Reeds–Shepp pieces -------------------------------------------------------------------------


@pytest.mark.parametrize("radius", RADII)
def test_length_only_d_cp_matches_the_three_domain_form(radius: float) -> None:
    """Each domain's closed form evaluated where it applies gives the np.where selection of
    all three, domain borders (axes, C_L, C_5) included."""
    rng = np.random.default_rng(21)
    px, py = rng.uniform(-3.0, 3.0, (300, 49)), rng.uniform(-3.0, 3.0, (300, 49))
    px[:10], py[10:20] = 0.0, 0.0  # on the axes
    py[20:30] = 2.0 * radius  # top of C_L
    t = rng.uniform(0.0, 2.0 * math.pi, (10, 49))
    px[30:40], py[30:40] = radius * np.cos(t), radius + radius * np.sin(t)  # on C_L
    px[40:50], py[40:50] = math.sqrt(5.0) * radius * np.cos(t), -radius + math.sqrt(
        5.0) * radius * np.sin(t)  # on C_5
    fast = rs.point_distance_length_numpy(px, py, radius)
    assert fast.shape == px.shape
    assert np.array_equal(fast, _ref_point_distance_length(px, py, radius))
    flat = rs.point_distance_length_numpy(px[0], py[0], radius)
    assert np.array_equal(flat, _ref_point_distance_length(px[0], py[0], radius))


@pytest.mark.parametrize("radius", RADII)
def test_batched_segment_candidates_match_the_per_fold_loop(radius: float) -> None:
    rng = np.random.default_rng(22)
    configs = _configs(rng, 400)
    starts, ends = _segments_with_special_cases(rng, configs)
    a = starts - configs[:, :2]  # already "robot frame" inputs: any (K, 2) pair works
    b = ends - configs[:, :2]
    fast = rs.segment_candidates(a, b, radius)
    ref = _ref_segment_candidates(a, b, radius)
    assert fast.shape == ref.shape
    assert np.array_equal(fast, ref, equal_nan=True)
    assert 0 < np.isnan(fast).sum() < fast.size


@pytest.mark.parametrize("radius", RADII)
def test_segment_distance_matches_the_dense_evaluation(radius: float) -> None:
    """d_cs evaluated at the existing candidates only: the same lengths, closest points and
    kink kinds as evaluating every candidate and masking the others."""
    rng = np.random.default_rng(23)
    configs = _configs(rng, 500)
    starts, ends = _segments_with_special_cases(rng, configs)
    fast = rs.segment_distance_detailed_numpy(configs, starts, ends, radius)
    ref = _ref_segment_distance_detailed(configs, starts, ends, radius)
    for got, want in zip(fast, ref, strict=True):
        assert np.array_equal(got, want)
    assert np.any(fast[2] != rs.KINK_NONE)  # kinks exercised


@pytest.mark.parametrize("radius", RADII)
def test_shared_formula_values_give_the_same_paths(radius: float) -> None:
    """d_cc and the shortest paths (lengths, words, pieces) with the formulas' shared values
    computed once equal the per-formula evaluation."""
    rng = np.random.default_rng(24)
    p, q = _pairs_with_special_cases(rng, 2000)
    assert np.array_equal(rs.distance_numpy(p, q, radius), _ref_distance(p, q, radius))
    fast, ref = rs.shortest_paths_numpy(p, q, radius), _ref_shortest_paths(p, q, radius)
    assert np.array_equal(fast.length, ref.length)
    assert np.array_equal(fast.word, ref.word)
    assert np.array_equal(fast.segments, ref.segments)



@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize(("min_size", "max_share"), [(0, 1.0), (0, 0.0), (10**9, 1.0)],
                         ids=["always-on-the-domain", "share-0", "never"])
def test_formulas_on_their_domains_give_the_same_paths(
    monkeypatch: pytest.MonkeyPatch, radius: float, min_size: int, max_share: float
) -> None:
    """Each formula evaluated only where a necessary condition of its domain holds (forced on
    every batch, on none, or only where nothing may hold) gives the lengths, words and
    pieces of every formula evaluated everywhere, on random pairs, the special cases, and
    the band's kind of inputs (neighbours 0.3-2.5 m apart, nearly aligned, and their
    finite-difference copies) and far pairs."""
    monkeypatch.setattr(rs, "_SUBSET_MIN_SIZE", min_size)
    monkeypatch.setattr(rs, "_SUBSET_MAX_SHARE", max_share)
    rng = np.random.default_rng(28)
    p, q = _pairs_with_special_cases(rng, 600)
    band_p = _configs(rng, 300, span=10.0)
    band_p[:, 2] = rng.normal(0.0, 0.3, 300)
    step = rng.uniform(0.3, 2.5, 300)
    band_q = band_p + np.column_stack([step * np.cos(band_p[:, 2]), step * np.sin(band_p[:, 2]),
                                       rng.normal(0.0, 0.3, 300)])
    shifted = band_p.copy()
    shifted[np.arange(300), rng.integers(0, 3, 300)] += 1e-7 * radius
    far_p, far_q = _configs(rng, 300, span=15.0), _configs(rng, 300, span=15.0)
    p = np.concatenate([p, band_p, shifted, far_p])
    q = np.concatenate([q, band_q, band_q, far_q])
    assert np.array_equal(rs.distance_numpy(p, q, radius), _ref_distance(p, q, radius))
    fast, ref = rs.shortest_paths_numpy(p, q, radius), _ref_shortest_paths(p, q, radius)
    assert np.array_equal(fast.length, ref.length)
    assert np.array_equal(fast.word, ref.word)
    assert np.array_equal(fast.segments, ref.segments)
    # every candidate applies somewhere, none everywhere (each formula is cut to a part)
    x, y, phi = rs._relative(p, q)
    valid = np.isfinite(rs._candidates(x / radius, y / radius, phi).length)
    assert np.all(valid.any(axis=1))
    assert not np.any(valid.all(axis=1))


@pytest.mark.parametrize("radius", RADII)
def test_interpolation_shares_the_heading_trigonometry(radius: float) -> None:
    """p_[p,q](s) with sin/cos of the heading computed once per piece equals the per-branch
    form, at the ends, at cusps' fractions and in between."""
    rng = np.random.default_rng(27)
    p, q = _pairs_with_special_cases(rng, 1000)
    paths = rs.shortest_paths_numpy(p, q, radius)
    for fraction in (0.0, 1.0, rng.uniform(0.0, 1.0, 1000), rng.uniform(-0.5, 1.5, 1000)):
        assert np.array_equal(rs.interpolate_numpy(p, paths, fraction),
                              _ref_interpolate(p, paths, fraction))


# -- metrics: only the wanted finite differences ------------------------------------------------


def _metrics() -> list[ReedsSheppMetric | DiffDriveMetric]:
    shape = PolygonShape.from_profile(load_profile("hilare2"))
    return [ReedsSheppMetric(0.5), ReedsSheppMetric(2.3), DiffDriveMetric(shape),
            DiffDriveMetric(shape, reverse=False)]


@pytest.mark.parametrize("metric", _metrics(), ids=["rs0.5", "rs2.3", "dd", "dd-forward"])
def test_wanted_differences_equal_the_full_batch(metric: ReedsSheppMetric | DiffDriveMetric
                                                 ) -> None:
    """Masked gradients: the wanted partials are those of the full 7-block batch, the others
    NaN for Reeds–Shepp (skipped); the distances are the same."""
    rng = np.random.default_rng(25)
    p, q = _pairs_with_special_cases(rng, 300)
    wanted_p = rng.random((300, 3)) < 0.6
    wanted_q = rng.random((300, 3)) < 0.4
    wanted_q[:50] = False  # a pair with nothing wanted on one side
    d_full, gp_full, gq_full = metric.distance_gradients(p, q)
    d, gp, gq = metric.distance_gradients(p, q, wanted_p, wanted_q)
    assert np.array_equal(d, d_full)
    for got, full, wanted in ((gp, gp_full, wanted_p), (gq, gq_full, wanted_q)):
        assert np.array_equal(got[wanted], full[wanted])
        if isinstance(metric, ReedsSheppMetric):
            assert np.all(np.isnan(got[~wanted]))  # skipped
        else:
            assert np.array_equal(got, full)  # cheaper in full
    # one mask only: the other side in full
    d, gp, gq = metric.distance_gradients(p, q, wanted_p=wanted_p)
    assert np.array_equal(gq, gq_full)
    assert np.array_equal(gp[wanted_p], gp_full[wanted_p])
    # the distances of the first pairs given (as the safety check's paths have them)
    known = metric.shortest_paths(p[:120], q[:120]).length
    d, gp, gq = metric.distance_gradients(p, q, wanted_p, wanted_q, known=known)
    assert np.array_equal(d, d_full)
    for got, full, wanted in ((gp, gp_full, wanted_p), (gq, gq_full, wanted_q)):
        assert np.array_equal(got[wanted], full[wanted])


def test_a_given_distance_is_not_solved_again(monkeypatch: pytest.MonkeyPatch) -> None:
    """Reeds–Shepp differences with known distances solve the other pairs only (a wrong
    known value shows in the result: it is taken as given); numpy paths (the compiled one:
    test_rs_kernels.py)."""
    use_numpy_paths(monkeypatch)
    metric = ReedsSheppMetric(0.5)
    rng = np.random.default_rng(31)
    p, q = _configs(rng, 50), _configs(rng, 50)
    wanted = np.zeros((50, 3), dtype=bool)
    wanted[:, 0] = True
    sizes: list[int] = []
    original = rs.distance

    def counting(a: FloatArray, b: FloatArray, radius: float) -> FloatArray:
        sizes.append(len(a))
        return original(a, b, radius)

    monkeypatch.setattr(rs, "distance", counting)
    known = metric.distance(p[:20], q[:20]) + 1.0
    sizes.clear()
    d, _, _ = metric.distance_gradients(p, q, wanted, np.zeros((50, 3), dtype=bool),
                                         known=known)
    assert sizes == [30 + 50]
    assert np.array_equal(d[:20], known)
    assert np.array_equal(d[20:], original(p[20:], q[20:], 0.5))


# -- the band: whole updates against the reference code -----------------------------------------


@dataclass(frozen=True)
class _AsBeforeReedsShepp(ReedsSheppMetric):
    """The metric as the band used it before: every partial derivative computed, distances
    alone for the safety check, barycentre paths solved again at each update."""

    def distance_gradients(
        self, p: FloatArray, q: FloatArray, wanted_p: object = None, wanted_q: object = None,
        known: object = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        return super().distance_gradients(p, q)

    def shortest_paths(self, p: FloatArray, q: FloatArray) -> MetricPaths:
        return MetricPaths(p, q, self.distance(p, q))  # nothing solved: interpolation solves


def _corridor_band(metric: ReedsSheppMetric, bubbles: int, seed: int, width: float
                   ) -> BubbleBand:
    """The benchmark's corridor with crates, its centres jittered and unevenly spaced so that
    insertions, deletions and refused moves happen."""
    rng = np.random.default_rng(seed)
    length = 1.2 * (bubbles - 1) + 4.0
    walls = ObstacleSet.from_segments([[0.0, 0.0], [0.0, width]], [[length, 0.0], [length, width]])
    crates = [box(x, 0.0, x + 0.3, 0.2) if k % 2 == 0 else box(x, width - 0.2, x + 0.3, width)
              for k, x in enumerate(np.linspace(2.0, length - 2.0, 10))]
    obstacles = walls.merged(ObstacleSet.from_polygons(crates))
    xs = 2.0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.3, 1.8, bubbles - 1))])
    ys = np.clip(0.5 * width + rng.normal(0.0, 0.2, bubbles), 1.0, width - 1.0)
    centres = np.column_stack([xs, ys, rng.normal(0.0, 0.4, bubbles)])
    # never BLOCKED: every update runs (low bubbles keep the refusals coming)
    params = BubbleBandParams.for_turning_radius(0.5, influence_distance=1.5,
                                                 blocked_cycles=1000)
    return BubbleBand(centres, metric, obstacles, params)


def _run(band: BubbleBand, updates: int) -> list[tuple[Any, ...]]:
    states = []
    for _ in range(updates):
        report = band.update()
        states.append((band.centres.copy(), band.radii.copy(), band.radius_gradients.copy(),
                       band.velocities.copy(), band.movable.copy(), band.status, report))
    return states


@pytest.mark.parametrize(("bubbles", "seed", "width"),
                         [(20, 36, 2.4), (40, 32, 2.4), (30, 35, 2.8)])
def test_band_updates_equal_the_reference_code(
    monkeypatch: pytest.MonkeyPatch, bubbles: int, seed: int, width: float
) -> None:
    """Updates of a band on the numpy fast paths give, update after update, the centres,
    radii, gradients, velocities, status and reports of the reference code (the previous
    solver, d_cp and d_cs, every finite difference, barycentre paths solved afresh), through
    insertions, deletions and refusals. (The compiled kernels: test_rs_kernels.py.)"""
    with monkeypatch.context() as patch:
        use_numpy_paths(patch)
        fast = _run(_corridor_band(ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5),
                                   bubbles, seed, width), 40)
    with monkeypatch.context() as patch:
        use_numpy_paths(patch)
        patch.setattr(rs, "distance", _ref_distance)
        patch.setattr(rs, "shortest_paths", _ref_shortest_paths)
        patch.setattr(rs, "point_distance_length", _ref_point_distance_length)
        patch.setattr(rs, "point_distance_length_numpy", _ref_point_distance_length)
        patch.setattr(rs, "segment_distance_detailed_numpy", _ref_segment_distance_detailed)
        body = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5).body_radius
        ref = _run(_corridor_band(_AsBeforeReedsShepp(0.5, body_radius=body), bubbles, seed,
                                  width), 40)
    for k, (got, want) in enumerate(zip(fast, ref, strict=True)):
        for a, b in zip(got, want, strict=True):
            if isinstance(a, np.ndarray):
                assert np.array_equal(a, b), f"update {k}"
            else:
                assert a == b, f"update {k}"
    reports = [state[-1] for state in fast]
    assert sum(r.inserted for r in reports) > 0
    assert sum(r.deleted for r in reports) > 0
    if width < 2.5:
        assert sum(r.refused for r in reports) > 0


@pytest.mark.parametrize("metric", _metrics()[::2], ids=["rs0.5", "dd"])
def test_solved_paths_interpolate_as_a_fresh_solve(metric: ReedsSheppMetric | DiffDriveMetric
                                                  ) -> None:
    rng = np.random.default_rng(26)
    p, q = _pairs_with_special_cases(rng, 300)
    fraction = rng.uniform(0.0, 1.0, 300)
    paths = metric.shortest_paths(p, q)
    assert np.array_equal(paths.length, metric.distance(p, q))
    assert np.array_equal(metric.interpolate_paths(paths, fraction),
                          metric.interpolate(p, q, fraction))
    part = paths.take(slice(100, None))
    assert np.array_equal(metric.interpolate_paths(part, fraction[100:]),
                          metric.interpolate(p[100:], q[100:], fraction[100:]))


def test_free_radius_bound_from_repeated_argmins_equals_the_argpartition_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The four nearest segments of the d_cs upper bound found by repeated argmins (ties to
    the first) give the free radii, gradients and witnesses of ``np.argpartition``'s, among
    polygons whose edges meet (equal Euclidean distances at shared corners)."""
    rng = np.random.default_rng(32)
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    polygons = [box(x, y, x + w, y + h) for x, y, w, h in
                rng.uniform([0.0, 0.0, 0.1, 0.1], [10.0, 10.0, 1.0, 1.0], (12, 4))]
    starts = rng.uniform(0.0, 10.0, (30, 2))
    obstacles = ObstacleSet.from_polygons(polygons).merged(
        ObstacleSet.from_segments(starts, starts + rng.uniform(-1.5, 1.5, (30, 2))))
    prepared = metric.prepare(obstacles)
    configs = _configs(rng, 400, span=6.0) + np.array([5.0, 5.0, 0.0])
    few = ObstacleSet.from_segments(starts[:3], starts[:3] + 1.0)  # fewer than four
    fast = [metric.free_radius_numpy(configs, prepared), metric.free_radius_numpy(configs, few)]

    def by_argpartition(values: FloatArray, count: int) -> NDArray[np.intp]:
        m = values.shape[1]
        if count >= m:
            return np.broadcast_to(np.arange(m), (values.shape[0], m))
        return np.argpartition(values, count - 1, axis=1)[:, :count]

    monkeypatch.setattr(metrics, "_nearest_columns", by_argpartition)
    ref = [metric.free_radius_numpy(configs, prepared), metric.free_radius_numpy(configs, few)]
    for got, want in zip(fast, ref, strict=True):
        for name in ("distance", "gradient", "colliding", "witness"):
            assert np.array_equal(getattr(got, name), getattr(want, name), equal_nan=True)
    assert 0 < fast[0].colliding.sum() < 300
    values = rng.integers(0, 5, (200, 40)).astype(float)  # many ties
    nearest = metrics._nearest_columns(values, 4)
    assert np.array_equal(np.sort(np.take_along_axis(values, nearest, axis=1), axis=1),
                          np.sort(values, axis=1)[:, :4])
    assert np.all(np.sort(nearest, axis=1)[:, 1:] != np.sort(nearest, axis=1)[:, :-1])


def test_the_band_interpolates_along_the_paths_of_its_safety_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """While the centres stay as the last update left them, the barycentres come from the
    paths kept by its safety check, not from a new solve; a change of the centres (here
    set_start) makes the band solve again."""
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    # the benchmark's straight corridor: neither insertion nor deletion
    walls = ObstacleSet.from_segments([[0.0, 0.0], [0.0, 2.8]], [[30.0, 0.0], [30.0, 2.8]])
    centres = np.column_stack([2.0 + 1.2 * np.arange(20), np.full(20, 1.4), np.zeros(20)])
    band = BubbleBand(centres, metric, walls,
                      BubbleBandParams.for_turning_radius(0.5, influence_distance=1.5))
    solves: list[int] = []
    original = ReedsSheppMetric.interpolate

    def counting(self: ReedsSheppMetric, p: FloatArray, q: FloatArray,
                 fraction: FloatArray) -> FloatArray:
        solves.append(len(p))
        return original(self, p, q, fraction)

    monkeypatch.setattr(ReedsSheppMetric, "interpolate", counting)
    band.update()
    assert solves == [18]  # nothing kept yet
    for _ in range(5):
        solves.clear()
        report = band.update()
        assert report.inserted == report.deleted == 0
        assert solves == []
    band.set_start(band.centres[0] + np.array([0.01, 0.0, 0.0]))
    solves.clear()
    band.update()
    assert solves == [18]


def test_the_band_takes_its_adjacent_distances_from_the_last_safety_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The forces' differences solve the adjacent pairs again only when the centres changed
    since the last safety check (here: the first update, and after set_start)."""
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    walls = ObstacleSet.from_segments([[0.0, 0.0], [0.0, 2.8]], [[30.0, 0.0], [30.0, 2.8]])
    centres = np.column_stack([2.0 + 1.2 * np.arange(20), np.full(20, 1.4), np.zeros(20)])
    band = BubbleBand(centres, metric, walls,
                      BubbleBandParams.for_turning_radius(0.5, influence_distance=1.5))
    known_sizes: list[int] = []
    original = ReedsSheppMetric.distance_gradients

    def recording(self: ReedsSheppMetric, p: FloatArray, q: FloatArray, wanted_p: Any = None,
                  wanted_q: Any = None, known: Any = None) -> tuple[Any, ...]:
        known_sizes.append(0 if known is None else len(known))
        return original(self, p, q, wanted_p, wanted_q, known)

    monkeypatch.setattr(ReedsSheppMetric, "distance_gradients", recording)
    for _ in range(4):
        report = band.update()
        assert report.inserted == report.deleted == 0
    assert known_sizes == [0, 19, 19, 19]
    band.set_start(band.centres[0] + np.array([0.01, 0.0, 0.0]))
    band.update()
    assert known_sizes[-1] == 0


def test_free_radius_equals_the_reference_code(monkeypatch: pytest.MonkeyPatch) -> None:
    """d_cs of configurations among random obstacles (segments and polygons whose edges meet,
    configurations inside some), gradients, collision flags and witnesses: as computed
    before the repeated argmins and the x/y Euclidean distances; also with fewer segments
    than the bound takes and with none (numpy paths on both sides)."""
    use_numpy_paths(monkeypatch)
    rng = np.random.default_rng(33)
    metric = ReedsSheppMetric.for_profile(load_profile("hilare2"), 0.5)
    polygons = [box(x, y, x + w, y + h) for x, y, w, h in
                rng.uniform([0.0, 0.0, 0.1, 0.1], [10.0, 10.0, 1.0, 1.0], (12, 4))]
    starts = rng.uniform(0.0, 10.0, (30, 2))
    obstacles = ObstacleSet.from_polygons(polygons).merged(
        ObstacleSet.from_segments(starts, starts + rng.uniform(-1.5, 1.5, (30, 2))))
    configs = _configs(rng, 400, span=6.0) + np.array([5.0, 5.0, 0.0])
    for prepared in (metric.prepare(obstacles),
                     ObstacleSet.from_segments(starts[:3], starts[:3] + 1.0),
                     ObstacleSet.from_segments(np.zeros((0, 2)), np.zeros((0, 2)))):
        got = metric.free_radius_numpy(configs, prepared)
        want = _ref_free_radius(metric, configs, prepared)
        for name in ("distance", "gradient", "colliding", "witness"):
            assert np.array_equal(getattr(got, name), getattr(want, name), equal_nan=True)
