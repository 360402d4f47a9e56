"""Compiled kernels of the sonar per-side segmentation (:mod:`hilare.models.segmentation`).

Why numba: one side cost about 60 small numpy calls on 8 echoes (echo mask, gradient runs,
least-squares fit, rebound test and model, placement), and their per-call overhead set the US
module's 0.4 ms per cycle. These kernels run the same steps in scalar loops, in two calls per
side: :func:`sonar_side_fit` up to the rebound candidate, :func:`sonar_side_finish` from the
rebound angle on. The angle itself stays ``np.arctan`` in Python between the two (libm's
``atan``, which a kernel would call, differs from numpy's in the last bit on this machine, and
θ enters the rebound window's inequalities).

Semantics. The steps are those of ``segment_sonar_side_numpy`` in the same order with the
same tests and tie rules (the first run of maximal length, then of smallest range; the first
minimum; the first of two equal neighbours). Sums follow numpy's pairwise order; the dot
products are sequential where numpy calls BLAS, so results agree with the reference to
rounding (1e-12), not always bit for bit. ``cos``, ``sin``, ``tan``, ``atan2`` and ``hypot``
are libm's, as Python's ``math`` and numpy's scalar calls are here, except that CPython's
``math.hypot`` is its own algorithm (the TLS spread). ``math.remainder`` is rebuilt from
exact ``fmod`` steps (:func:`ieee_remainder`). No ``fastmath``; ``error_model="numpy"``.

Compilation. ``@njit(cache=True)`` with eager signatures: compiled at the first import in a
fresh checkout, loaded from ``__pycache__`` afterwards.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FloatArray = np.ndarray
IntArray = np.ndarray

QUARTER_PI = math.pi / 4.0
TWO_PI = 2.0 * math.pi

# layout of the float output of the side kernels
OUT_N_MISSING = 0
OUT_CX, OUT_CY = 1, 2  # centroid of the echo points
OUT_FNX, OUT_FNY = 3, 4  # fitted outward normal
OUT_MSE = 5
OUT_L1, OUT_L2 = 6, 7  # ranges of the rebound pair
OUT_CANDIDATE = 8  # 1.0: the rebound angle is needed (wall-like fit, pair sharing an axis)
OUT_NX, OUT_NY = 9, 10  # final normal
OUT_OFFSET = 11
OUT_SX, OUT_SY, OUT_EX, OUT_EY = 12, 13, 14, 15
OUT_CORRECTED = 16
OUT_NEAREST = 17
OUT_SIZE = 18


@njit("float64(float64, float64)", cache=True, error_model="numpy")
def ieee_remainder(x: float, y: float) -> float:
    """``math.remainder(x, y)`` for finite x and y > 0: x − n·y, n the nearest integer to x/y
    (ties to even). Every step is exact: ``fmod`` is, and the subtractions are (Sterbenz)."""
    r = np.fmod(x, 2.0 * y)  # x − 2m·y: its parity fixes the ties
    if r > y:
        r -= 2.0 * y
    elif r < -y:
        r += 2.0 * y
    if r > 0.5 * y:
        r -= y
    elif r < -0.5 * y:
        r += y
    return r


@njit("float64(float64[::1], intp)", cache=True, error_model="numpy")
def _pairwise_sum(a: FloatArray, n: int) -> float:
    """``a[:n].sum()`` in numpy's order for n <= 128 (one block of its pairwise sum)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[0], a[1], a[2], a[3]
    r4, r5, r6, r7 = a[4], a[5], a[6], a[7]
    i = 8
    while i < n - (n % 8):
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[i]
        i += 1
    return res


@njit("boolean(float64, float64, float64)", cache=True, error_model="numpy")
def rebound_suspected(l1: float, d: float, theta: float) -> bool:
    """``segmentation.rebound_suspected``, the same expressions."""
    if not (math.isfinite(theta) and 0.0 < theta < QUARTER_PI and l1 > 0.0):
        return False
    reach = l1 * math.tan(2.0 * theta)
    return 0.5 * reach < d <= reach


@njit("UniTuple(intp, 2)(float64[::1], intp[::1], intp)", cache=True, error_model="numpy")
def _rebound_pair(ranges: FloatArray, idx: IntArray, m: int) -> tuple[int, int]:
    """Positions of ``c1`` (the first smallest range) and of ``c2`` (its neighbour of larger
    range, the one before it on a tie)."""
    k1 = 0
    for q in range(1, m):
        if ranges[idx[q]] < ranges[idx[k1]]:
            k1 = q
    if k1 == 0:
        return k1, 1
    if k1 == m - 1:
        return k1, k1 - 1
    k2 = k1 + 1 if ranges[idx[k1 + 1]] > ranges[idx[k1 - 1]] else k1 - 1
    return k1, k2


@njit(
    "intp(float64[::1], float64[:, ::1], float64[:, ::1], intp[::1], float64, float64, float64,"
    " intp, float64, boolean, float64, float64, intp[::1], float64[::1])",
    cache=True,
    error_model="numpy",
)
def sonar_side_fit(
    ranges: FloatArray, poses: FloatArray, axes: FloatArray, side: IntArray,
    min_range: float, max_range: float, max_missing_ratio: float, min_points: int,
    max_gradient: float, assume_walls: bool, wall_max_mean_sq_residual: float,
    max_axis_mismatch: float, out_idx: IntArray, out: FloatArray,
) -> int:
    """Echo selection, gradient run, TLS fit and outward normal of one side; the rebound pair.

    Returns the number of accepted sensors (their indices in ``out_idx[:count]``), or −1 when
    the side has no segment. ``out[OUT_CANDIDATE]`` is 1.0 when the caller must compute the
    rebound angle of the ranges ``out[OUT_L1]``, ``out[OUT_L2]``.
    """
    m_side = side.shape[0]
    if m_side == 0:
        return -1
    n_echo = 0
    for q in range(m_side):
        r = ranges[side[q]]
        if math.isfinite(r) and r > 0.0 and r >= min_range and r <= max_range:
            out_idx[n_echo] = side[q]
            n_echo += 1
    n_missing = m_side - n_echo
    out[OUT_N_MISSING] = n_missing
    if n_missing / m_side > max_missing_ratio:
        return -1
    if n_echo < min_points:
        return -1
    # longest run with |Δr| <= g_max; ties: the first with the smallest range
    best_start, best_len, best_min = 0, -1, 0.0
    start = 0
    run_min = ranges[out_idx[0]]
    for q in range(1, n_echo + 1):
        cut = q == n_echo or abs(ranges[out_idx[q]] - ranges[out_idx[q - 1]]) > max_gradient
        if cut:
            length = q - start
            if length > best_len or (length == best_len and -run_min > -best_min):
                best_start, best_len, best_min = start, length, run_min
            if q < n_echo:
                start = q
                run_min = ranges[out_idx[q]]
        else:
            run_min = min(run_min, ranges[out_idx[q]])
    if best_len < min_points:
        return -1
    m = best_len
    for q in range(m):
        out_idx[q] = out_idx[best_start + q]

    px = np.empty(m)
    py = np.empty(m)
    for q in range(m):
        k = out_idx[q]
        px[q] = poses[k, 0] + ranges[k] * axes[k, 0]
        py[q] = poses[k, 1] + ranges[k] * axes[k, 1]
    sx = _pairwise_sum(px, m)
    sy = _pairwise_sum(py, m)
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for q in range(m):
        sxx += px[q] * px[q]
        syy += py[q] * py[q]
        sxy += px[q] * py[q]
    # segmentation._tls_from_moments
    mx, my = sx / m, sy / m
    cxx = max(sxx - m * mx * mx, 0.0)
    cyy = max(syy - m * my * my, 0.0)
    cxy = sxy - m * mx * my
    phi = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)
    half_trace = 0.5 * (cxx + cyy)
    spread = math.hypot(0.5 * (cxx - cyy), cxy)
    lam_min = max(half_trace - spread, 0.0)
    c, s = math.cos(phi), math.sin(phi)
    mse = lam_min / m
    nx, ny = -s, c
    # segmentation._outward_normal
    if mx * mx + my * my > 0.0:
        ref_x, ref_y = mx, my
    else:
        ax = np.empty(m)
        ay = np.empty(m)
        for q in range(m):
            ax[q] = axes[out_idx[q], 0]
            ay[q] = axes[out_idx[q], 1]
        ref_x, ref_y = _pairwise_sum(ax, m) / m, _pairwise_sum(ay, m) / m
    if not nx * ref_x + ny * ref_y >= 0.0:
        nx, ny = -nx, -ny
    out[OUT_CX] = mx
    out[OUT_CY] = my
    out[OUT_FNX] = nx
    out[OUT_FNY] = ny
    out[OUT_MSE] = mse
    out[OUT_CANDIDATE] = 0.0
    if assume_walls and mse <= wall_max_mean_sq_residual:
        k1, k2 = _rebound_pair(ranges, out_idx, m)
        gap = ieee_remainder(poses[out_idx[k2], 2] - poses[out_idx[k1], 2], TWO_PI)
        if not abs(gap) > max_axis_mismatch:
            out[OUT_L1] = ranges[out_idx[k1]]
            out[OUT_L2] = ranges[out_idx[k2]]
            out[OUT_CANDIDATE] = 1.0
    return m


@njit(
    "void(float64[:, ::1], float64[:, ::1], intp[::1], intp, float64, float64, float64,"
    " float64[::1])",
    cache=True,
    error_model="numpy",
)
def _axis_ranges(
    poses: FloatArray, axes: FloatArray, idx: IntArray, m: int, nx: float, ny: float,
    offset: float, out: FloatArray,
) -> None:
    """``segmentation._axis_ranges``: axis ranges of the sensors to ``n · p = offset``."""
    for q in range(m):
        k = idx[q]
        along = axes[k, 0] * nx + axes[k, 1] * ny
        r = (offset - (poses[k, 0] * nx + poses[k, 1] * ny)) / along
        out[q] = r if (along > 1e-9) and (r > 0.0) else np.inf


@njit(
    "void(float64[::1], float64[:, ::1], float64[:, ::1], intp[::1], intp, float64, float64,"
    " float64, float64[::1])",
    cache=True,
    error_model="numpy",
)
def sonar_side_finish(
    ranges: FloatArray, poses: FloatArray, axes: FloatArray, idx: IntArray, m: int,
    theta: float, max_axis_mismatch: float, evidence_ratio: float, out: FloatArray,
) -> None:
    """Rebound test and model (when ``theta`` is not NaN), then placement at the nearest
    measure, for the side :func:`sonar_side_fit` left in ``idx[:m]`` and ``out``."""
    nx, ny = out[OUT_FNX], out[OUT_FNY]
    corrected = False
    if out[OUT_CANDIDATE] == 1.0 and math.isfinite(theta):
        k1, k2 = _rebound_pair(ranges, idx, m)
        c1, c2 = idx[k1], idx[k2]
        l1 = ranges[c1]
        bx, by = poses[c2, 0] - poses[c1, 0], poses[c2, 1] - poses[c1, 1]
        d = math.hypot(bx, by)
        if d != 0.0 and rebound_suspected(l1, d, theta):
            phi = poses[c1, 2]
            found = False
            cnx, cny = 0.0, 0.0
            for sign in (1.0, -1.0):
                tx, ty = math.cos(phi + sign * theta), math.sin(phi + sign * theta)
                if tx * bx + ty * by < 0.0:
                    cnx, cny = tx, ty
                    found = True
                    break
            if found:
                c1x = poses[c1, 0] + l1 * math.cos(phi)
                c1y = poses[c1, 1] + l1 * math.sin(phi)
                h1 = np.empty(m)
                _axis_ranges(poses, axes, idx, m, cnx, cny, cnx * c1x + cny * c1y, h1)
                genuine = h1.copy()
                # segmentation._rebound_reports
                for q in range(m - 1):
                    near, far = (q, q + 1) if genuine[q] <= genuine[q + 1] else (q + 1, q)
                    gap = ieee_remainder(poses[idx[far], 2] - poses[idx[near], 2], TWO_PI)
                    if abs(gap) > max_axis_mismatch or not math.isfinite(genuine[near]):
                        continue
                    dd = math.hypot(poses[idx[far], 0] - poses[idx[near], 0],
                                    poses[idx[far], 1] - poses[idx[near], 1])
                    if rebound_suspected(genuine[near], dd, theta):
                        rebound = 0.5 * genuine[near] * (1.0 + 1.0 / math.cos(2.0 * theta))
                        h1[far] = min(h1[far], rebound)
                h0 = np.empty(m)
                fitted_offset = nx * out[OUT_CX] + ny * out[OUT_CY]
                _axis_ranges(poses, axes, idx, m, nx, ny, fitted_offset, h0)
                for q in range(m):
                    h1[q] = (h1[q] - ranges[idx[q]]) ** 2
                    h0[q] = (h0[q] - ranges[idx[q]]) ** 2
                mse_h1 = _pairwise_sum(h1, m) / m
                mse_h0 = _pairwise_sum(h0, m) / m
                if math.isfinite(mse_h1) and mse_h1 < evidence_ratio * mse_h0:
                    nx, ny = cnx, cny
                    corrected = True
    # segmentation._place_at_nearest
    offset = np.inf
    nearest = np.inf
    for q in range(m):
        k = idx[q]
        px = poses[k, 0] + ranges[k] * axes[k, 0]
        py = poses[k, 1] + ranges[k] * axes[k, 1]
        offset = min(offset, px * nx + py * ny)
        nearest = min(nearest, ranges[k])
    for q, slot in ((0, OUT_SX), (m - 1, OUT_EX)):
        k = idx[q]
        px = poses[k, 0] + ranges[k] * axes[k, 0]
        py = poses[k, 1] + ranges[k] * axes[k, 1]
        shift = (px * nx + py * ny) - offset
        out[slot] = px - shift * nx
        out[slot + 1] = py - shift * ny
    out[OUT_NX] = nx
    out[OUT_NY] = ny
    out[OUT_OFFSET] = offset
    out[OUT_CORRECTED] = 1.0 if corrected else 0.0
    out[OUT_NEAREST] = nearest
