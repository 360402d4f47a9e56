"""Real/virtual matching: which perceived obstacles belong to the known map ([K] §2.3.2).

Real measures and virtual ones (US_VIR, computed from the map at the same pose, §2.3.1) are
segmented the same way and compared in the robot frame, memoryless, every cycle (Fig. 2.9).
A real segment ``s`` matches a virtual one ``s_v`` when, after orienting ``s_v`` so that
``s · s_v ≥ 0`` (``d1`` joins the starts, ``d2`` the ends; digest §4.7 reconstruction):

    (1) |K(s ∧ d1)|/2 + |K(s_v ∧ d2)|/2 ≤ ε_s (|s_v| + |s|)     area between them
    (2) |d1| + |d2| ≤ |s_v| + |s| + 2 ε_d                       longitudinal gap
    (3) arccos(s_v · s / (|s_v| |s|)) ≤ ε_θ                      near-collinear

For equal overlapping segments offset by ``h``, (1) reads ``h ≤ 2 ε_s``; for collinear ones with
a gap ``g``, (2) reads ``g ≤ ε_d``. Points match by distance (proposal: a real point also counts
as known when it lies within the tolerance of a virtual segment, because real and virtual
segmentations need not split the same echoes the same way).

:func:`classify` runs every cycle on every perceived obstacle against every virtual segment
(5-10 segments and ~30 points against ~30 virtual segments): its pair loops are compiled
(numba, eager signatures, cached in ``__pycache__``) and stop at a row's first match; the
numpy functions of the same tests stay the reference (tests compare both).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray
from hilare_avoid.obstacles import ObstacleSet, as_rows
from hilare_avoid.params import AvoidParams

BoolArray = NDArray[np.bool_]


def segment_match_matrix(
    real: FloatArray, virtual: FloatArray, eps_s: float, eps_d: float, eps_theta: float
) -> BoolArray:
    """(n, k) matrix: real segment i matches virtual segment j by the three tests of Fig. 2.9."""
    n, k = real.shape[0], virtual.shape[0]
    if n == 0 or k == 0:
        return np.zeros((n, k), dtype=bool)
    # x and y kept apart: reductions over a last axis of 2 cost more than the arithmetic
    sx = (real[:, 2] - real[:, 0])[:, None]                     # (n, 1)
    sy = (real[:, 3] - real[:, 1])[:, None]
    vx = (virtual[:, 2] - virtual[:, 0])[None, :]               # (1, k)
    vy = (virtual[:, 3] - virtual[:, 1])[None, :]
    dot = sx * vx + sy * vy                                      # (n, k)
    flip = dot < 0.0
    # reorient s_v: swap its ends where s · s_v < 0
    v_ax, v_ay, v_bx, v_by = virtual[:, 0], virtual[:, 1], virtual[:, 2], virtual[:, 3]
    start_x = np.where(flip, v_bx, v_ax)
    start_y = np.where(flip, v_by, v_ay)
    end_x = np.where(flip, v_ax, v_bx)
    end_y = np.where(flip, v_ay, v_by)
    d1x, d1y = start_x - real[:, 0:1], start_y - real[:, 1:2]
    d2x, d2y = end_x - real[:, 2:3], end_y - real[:, 3:4]
    len_s = np.sqrt(sx * sx + sy * sy)
    len_v = np.sqrt(vx * vx + vy * vy)
    # twice the area: the reoriented s_v is ±s_v exactly, so |K(s_v ∧ d2)| is unchanged; the
    # halves are dropped on both sides (scaling by 2 is exact, the test is the same)
    twice_area = np.abs(sx * d1y - sy * d1x) + np.abs(vx * d2y - vy * d2x)
    test_area = twice_area <= (2.0 * eps_s) * (len_v + len_s)
    gap = np.sqrt(d1x * d1x + d1y * d1y) + np.sqrt(d2x * d2x + d2y * d2y)
    test_gap = gap <= len_v + len_s + 2.0 * eps_d
    # |angle| ≤ ε_θ  ⇔  |s·s_v| ≥ cos(ε_θ)|s||s_v|
    test_angle = np.abs(dot) >= math.cos(eps_theta) * len_s * len_v
    return test_area & test_gap & test_angle


def match_segments(
    real: ArrayLike, virtual: ArrayLike, eps_s: float, eps_d: float, eps_theta: float
) -> BoolArray:
    """(n,) True where real segment i matches some virtual segment (§2.3.2, Fig. 2.9).

    Raises:
        ValueError: an array is not (·, 4) or a tolerance is negative.
    """
    if min(eps_s, eps_d, eps_theta) < 0.0:
        raise ValueError(f"tolerances must be >= 0, got {eps_s}, {eps_d}, {eps_theta}")
    r = as_rows(real, 4, "real segments")
    v = as_rows(virtual, 4, "virtual segments")
    return np.asarray(segment_match_matrix(r, v, eps_s, eps_d, eps_theta).any(axis=1))


def match_points(real: ArrayLike, virtual: ArrayLike, tol: float) -> BoolArray:
    """(m,) True where real point i lies within ``tol`` of some virtual point.

    Raises:
        ValueError: an array is not (·, 2) or ``tol`` is negative.
    """
    if tol < 0.0:
        raise ValueError(f"tol must be >= 0, got {tol}")
    r = as_rows(real, 2, "real points")
    v = as_rows(virtual, 2, "virtual points")
    if r.shape[0] == 0 or v.shape[0] == 0:
        return np.zeros(r.shape[0], dtype=bool)
    diff = r[:, None, :] - v[None, :, :]
    return np.asarray(((diff * diff).sum(axis=2) <= tol * tol).any(axis=1))


def points_near_segments(points: FloatArray, segments: FloatArray, tol: float) -> BoolArray:
    """(m,) True where a point lies within ``tol`` of some segment."""
    m, k = points.shape[0], segments.shape[0]
    if m == 0 or k == 0:
        return np.zeros(m, dtype=bool)
    ax, ay = segments[None, :, 0], segments[None, :, 1]
    ex, ey = segments[None, :, 2] - ax, segments[None, :, 3] - ay
    rx, ry = points[:, 0:1] - ax, points[:, 1:2] - ay
    length2 = np.maximum(ex * ex + ey * ey, 1e-300)
    t = np.minimum(np.maximum((rx * ex + ry * ey) / length2, 0.0), 1.0)
    dx, dy = rx - t * ex, ry - t * ey
    return np.asarray((dx * dx + dy * dy <= tol * tol).any(axis=1))


@njit("boolean[:](float64[:, ::1], float64[:, ::1], float64, float64, float64)", cache=True)
def _segments_matching(
    real: FloatArray, virtual: FloatArray, eps_s: float, eps_d: float, cos_theta: float
) -> BoolArray:  # pragma: no cover (compiled; equal to segment_match_matrix(...).any(axis=1))
    # the expressions of segment_match_matrix, pair by pair, in the same order
    n, k = real.shape[0], virtual.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        sx, sy = real[i, 2] - real[i, 0], real[i, 3] - real[i, 1]
        len_s = math.sqrt(sx * sx + sy * sy)
        for j in range(k):
            vx, vy = virtual[j, 2] - virtual[j, 0], virtual[j, 3] - virtual[j, 1]
            dot = sx * vx + sy * vy
            first, second = (2, 0) if dot < 0.0 else (0, 2)   # reorient s_v: s · s_v ≥ 0
            d1x, d1y = virtual[j, first] - real[i, 0], virtual[j, first + 1] - real[i, 1]
            d2x, d2y = virtual[j, second] - real[i, 2], virtual[j, second + 1] - real[i, 3]
            len_v = math.sqrt(vx * vx + vy * vy)
            twice_area = abs(sx * d1y - sy * d1x) + abs(vx * d2y - vy * d2x)
            if not twice_area <= (2.0 * eps_s) * (len_v + len_s):
                continue
            gap = math.sqrt(d1x * d1x + d1y * d1y) + math.sqrt(d2x * d2x + d2y * d2y)
            if gap <= len_v + len_s + 2.0 * eps_d and abs(dot) >= cos_theta * len_s * len_v:
                out[i] = True
                break
    return out


@njit("boolean[:](float64[:, ::1], float64[:, ::1], float64)", cache=True)
def _points_near(
    points: FloatArray, segments: FloatArray, tol: float
) -> BoolArray:  # pragma: no cover (compiled; equal to points_near_segments)
    # the expressions of points_near_segments, pair by pair, in the same order
    m, k = points.shape[0], segments.shape[0]
    out = np.zeros(m, dtype=np.bool_)
    tol2 = tol * tol
    for i in range(m):
        px, py = points[i, 0], points[i, 1]
        for j in range(k):
            ax, ay = segments[j, 0], segments[j, 1]
            ex, ey = segments[j, 2] - ax, segments[j, 3] - ay
            length2 = max(ex * ex + ey * ey, 1e-300)
            rx, ry = px - ax, py - ay
            t = (rx * ex + ry * ey) / length2
            t = min(max(t, 0.0), 1.0)
            dx, dy = rx - t * ex, ry - t * ey
            if dx * dx + dy * dy <= tol2:
                out[i] = True
                break
    return out


def classify(
    obstacles: ObstacleSet,
    virtual_segments: ArrayLike,
    virtual_points: ArrayLike,
    params: AvoidParams,
) -> ObstacleSet:
    """The obstacles with their known flags set by matching against the virtual measures.

    Segments: the three tests with ``ε_s, ε_d, ε_θ``; points: within ``ε_p`` of a virtual point
    or a virtual segment. Everything unmatched is unknown (so it gets the larger ``d0i``).
    """
    vs = as_rows(virtual_segments, 4, "virtual segments")
    vp = as_rows(virtual_points, 2, "virtual points")
    # (a copy of every row only when one of them is not finite)
    if not np.isfinite(vs).all():
        vs = vs[np.isfinite(vs).all(axis=1)]
    if not np.isfinite(vp).all():
        vp = vp[np.isfinite(vp).all(axis=1)]
    vs = np.ascontiguousarray(vs, dtype=np.float64)
    seg_known = _segments_matching(
        np.ascontiguousarray(obstacles.segments, dtype=np.float64), vs, params.eps_s,
        params.eps_d, math.cos(params.eps_theta),
    )
    pts = obstacles.points
    pt_known = _points_near(np.ascontiguousarray(pts, dtype=np.float64), vs, params.eps_p)
    if vp.shape[0]:
        pt_known |= match_points(pts, vp, params.eps_p)
    return obstacles.with_known(seg_known, pt_known)


__all__ = [
    "classify",
    "match_points",
    "match_segments",
    "points_near_segments",
    "segment_match_matrix",
]
