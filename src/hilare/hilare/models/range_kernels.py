"""Compiled kernels of the range models: the ray-segment cast of :mod:`hilare.models.raycast`
and the encoding of a laser scan (:meth:`hilare.models.sensors.LaserModel.scan`).

Why numba: a 361-beam scan against a room's few dozen segments cost about 40 numpy calls,
and their per-call overhead, not the arithmetic, set its duration (0.16 ms, where the scan
should cost a small fraction of ir-sim's 0.6-1 ms); the scan's noise and REP-117 encoding
added a dozen more. These kernels run the numpy code's per-element operations in scalar loops
(rays × segments for the cast), in one call each.

Semantics. The pair test is that of ``raycast._cast_pairs`` expression by expression (same
products, differences and divisions in the same order, the same tolerances), with the same
conventions (collinear rays, range 0 on the segment, ties to the first segment listed,
max_range inclusive). The pruning is that of ``raycast._angular_pairs`` (bounding boxes, then
each segment's angular interval seen from the origins' centre, widened by the angle their
spread subtends and by ANGLE_EPS): it only decides which pairs are tested, and skips none
that can hit. Directions come from libm's ``cos``/``sin``, as numpy's do on this platform, so
the ranges equal those of the numpy pair path bit for bit; the numpy broadcasting path forms
the same quantities through matrix products and agrees to rounding. ``atan2`` may differ from
numpy's in the last bit (incidence). No ``fastmath``, and ``error_model="numpy"``: IEEE
semantics, a division by zero gives inf or NaN instead of raising, NaN comparisons are false
(a segment with a NaN coordinate is never hit).

Compilation. ``@njit(cache=True)`` with an eager signature: the first import in a fresh
checkout compiles (a few seconds) and writes the machine code to ``__pycache__``; later
processes load it from there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hilare.models.geometry import FloatArray

PI = math.pi
TWO_PI = 2.0 * math.pi

# the tolerances, shared with the numpy caster of hilare.models.raycast
COLLINEAR_EPS = 1e-9
"""Distance [m] from the ray's line below which a parallel segment is collinear with it."""
S_EPS = 1e-12
"""Tolerance on the segment parameter s, so that rays through shared vertices hit."""
T_EPS = 1e-10
"""Tolerance [m] behind the origin, so that rays starting on a segment hit it at 0."""
ANGLE_EPS = 1e-9
"""Widening [rad] of a segment's angular interval, so that rays through end points are kept."""

PAIRING_MIN_RAYS = 48
"""From this many rays on, segments are paired with the rays of their angular interval
(sorting the rays and two atan2 per segment cost about as much as testing ~50 pairs)."""

# columns of the segment table (one row per segment)
SX, SY, TX, TY, EX, EY, PAR_THR = range(7)
TABLE_COLUMNS = 7


@njit("float64(float64)", cache=True, error_model="numpy")
def _wrap_near(x: float) -> float:
    """``np.mod(x + π, 2π) − π`` for x + π in [−2π, 4π), bit for bit, without a modulo.

    There fmod is the identity, or an exact subtraction of 2π, and np.mod adds 2π to a
    negative remainder. (A ``%`` in a branch is evaluated whether taken or not: LLVM
    speculates its ``frem``, which costs ~10 ns.)
    """
    y = x + PI
    if y < 0.0:
        y += TWO_PI
    elif y >= TWO_PI:
        y -= TWO_PI
    return y - PI


@njit("void(float64[::1], float64[::1])", cache=True, error_model="numpy")
def _wrap_angles(angles: FloatArray, out: FloatArray) -> None:
    """``out = np.mod(angles + π, 2π) − π``; the modulo only in a second pass, if needed."""
    far = False
    for i in range(angles.shape[0]):
        y = angles[i] + PI
        far |= not (y >= -TWO_PI and y < 2.0 * TWO_PI)
        out[i] = _wrap_near(angles[i])
    if far:
        for i in range(angles.shape[0]):
            y = angles[i] + PI
            if not (y >= -TWO_PI and y < 2.0 * TWO_PI):
                out[i] = y % TWO_PI - PI


@njit(
    "float64(float64, float64, float64, float64, float64, float64, float64, float64)",
    cache=True,
    error_model="numpy",
)
def _pair_range(
    dx: float, dy: float, wx: float, wy: float, ex: float, ey: float, par_thr: float,
    max_range: float,
) -> float:
    """Range along a ray (origin 0, direction d) to the segment w + s·e, +inf if it misses it
    within ``max_range`` (raycast._cast_pairs and _collinear_range, expression by expression).

    Branch-free (both cases computed, then selected), so that loops over rays vectorise.
    """
    den = dx * ey - dy * ex
    num_s = wx * dy - wy * dx  # also the offset of a parallel segment from the ray's line
    t = (wx * ey - wy * ex) / den
    s = num_s / den
    hit = (s >= -S_EPS) & (s <= 1.0 + S_EPS) & (t >= -T_EPS) & (t <= max_range)
    # parallel: hit only if collinear, at the nearest overlapping point
    t0 = wx * dx + wy * dy
    t1 = t0 + ex * dx + ey * dy
    lo = t0 if t0 < t1 else t1
    hi = t1 if t0 < t1 else t0
    near = lo if lo > 0.0 else 0.0  # np.maximum(lo, 0.0)
    collinear = (abs(num_s) <= COLLINEAR_EPS) & (hi >= -T_EPS) & (near <= max_range)
    if abs(den) <= par_thr:
        return near if collinear else np.inf
    return t if hit else np.inf


@njit(
    "void(intp, intp, float64[::1], float64[::1], float64[::1], float64[::1], float64, float64,"
    " float64, float64, float64, float64, float64[::1], intp[::1], intp)",
    cache=True,
    error_model="numpy",
)
def _test_rays(
    q0: int, q1: int, dx: FloatArray, dy: FloatArray, rel_x: FloatArray, rel_y: FloatArray,
    ax: float, ay: float, ex: float, ey: float, par_thr: float, max_range: float,
    best_t: FloatArray, best_j: np.ndarray, jj: int,
) -> None:
    """Rays q0..q1−1 against segment ``jj`` (start a relative to the origins' centre, e):
    keep the range where it beats ``best_t`` (strictly: ties keep the earlier segment)."""
    for q in range(q0, q1):
        t = _pair_range(dx[q], dy[q], ax - rel_x[q], ay - rel_y[q], ex, ey, par_thr, max_range)
        better = t < best_t[q]
        best_t[q] = t if better else best_t[q]
        best_j[q] = jj if better else best_j[q]


@njit("intp(float64[::1], float64, intp)", cache=True, error_model="numpy")
def _first_not_below(srt: FloatArray, value: float, n: int) -> int:
    """First index p of ``srt`` (sorted, n values) with srt[p] >= value; n if none
    (``np.searchsorted(.., side='left')``)."""
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if srt[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit("intp[::1](float64[::1])", cache=True, error_model="numpy")
def _angle_order(wrapped: FloatArray) -> np.ndarray:
    """Indices sorting ``wrapped``: a rotation when the angles already ascend around the
    circle (a laser scan, a sonar ring), else a sort."""
    n = wrapped.shape[0]
    start = 0
    descents = 0
    for i in range(1, n):
        if wrapped[i] < wrapped[i - 1]:
            descents += 1
            start = i
    if descents == 0 or (descents == 1 and wrapped[n - 1] <= wrapped[0]):
        order = np.empty(n, dtype=np.intp)
        for k in range(n):
            i = start + k  # (start + k) % n, without an integer division
            order[k] = i if i < n else i - n
        return order
    return np.argsort(wrapped, kind="mergesort").astype(np.intp)


_CAST_ARGS = "float64[:, ::1], float64[::1], float64[:, ::1], float64"


@njit(
    "void(" + _CAST_ARGS + ", float64[::1], int64[::1], float64[::1], float64[:, ::1])",
    cache=True,
    error_model="numpy",
)
def _cast_into(
    origins: FloatArray, angles: FloatArray, table: FloatArray, max_range: float,
    ranges: FloatArray, segment: np.ndarray, incidence: FloatArray, rows: FloatArray,
) -> None:
    """:func:`cast_rays` into given arrays; ``segment``, ``incidence`` and ``rows`` are
    skipped when empty."""
    n = angles.shape[0]
    k_org = origins.shape[0]
    for i in range(n):
        if not math.isfinite(angles[i]):
            raise ValueError("ray origins and angles must be finite")
    for i in range(k_org):
        if not (math.isfinite(origins[i, 0]) and math.isfinite(origins[i, 1])):
            raise ValueError("ray origins and angles must be finite")
    shared = k_org == 1
    with_hits = segment.shape[0] > 0
    ranges[:] = np.inf
    if with_hits:
        segment[:] = -1
        incidence[:] = np.nan
        for i in range(n):
            o = 0 if shared else i
            rows[i, 0] = origins[o, 0]
            rows[i, 1] = origins[o, 1]
    m = table.shape[0]
    if n == 0 or m == 0:
        return

    dx = np.empty(n)
    dy = np.empty(n)
    for i in range(n):
        dx[i] = math.cos(angles[i])
        dy[i] = math.sin(angles[i])

    # bounding box of the origins, and of the rays' reach when the range is finite
    olo_x = ohi_x = origins[0, 0]
    olo_y = ohi_y = origins[0, 1]
    for o in range(1, k_org):
        olo_x = min(olo_x, origins[o, 0])
        ohi_x = max(ohi_x, origins[o, 0])
        olo_y = min(olo_y, origins[o, 1])
        ohi_y = max(ohi_y, origins[o, 1])
    finite_range = math.isfinite(max_range)
    lo_x, hi_x, lo_y, hi_y = olo_x, ohi_x, olo_y, ohi_y
    if finite_range:
        for i in range(n):
            o = 0 if shared else i
            tip_x = origins[o, 0] + max_range * dx[i]
            tip_y = origins[o, 1] + max_range * dy[i]
            lo_x = min(lo_x, tip_x)
            hi_x = max(hi_x, tip_x)
            lo_y = min(lo_y, tip_y)
            hi_y = max(hi_y, tip_y)
    kept = np.empty(m, dtype=np.intp)
    m_kept = 0
    for j in range(m):
        sx, sy, tx, ty = table[j, SX], table[j, SY], table[j, TX], table[j, TY]
        if table[j, EX] == 0.0 and table[j, EY] == 0.0:
            continue  # zero-length segments are ignored
        if finite_range and not (min(sx, tx) <= hi_x and min(sy, ty) <= hi_y
                                 and max(sx, tx) >= lo_x and max(sy, ty) >= lo_y):
            continue
        kept[m_kept] = j
        m_kept += 1
    if m_kept == 0:
        return

    # origins relative to the centre of their bounding box (the shared origin itself)
    if shared:
        ref_x, ref_y = origins[0, 0], origins[0, 1]
    else:
        ref_x = 0.5 * (olo_x + ohi_x)
        ref_y = 0.5 * (olo_y + ohi_y)
    rel_x = np.zeros(n)
    rel_y = np.zeros(n)
    spread = 0.0
    if not shared:
        spread_sq = 0.0
        for i in range(n):
            rel_x[i] = origins[i, 0] - ref_x
            rel_y[i] = origins[i, 1] - ref_y
            spread_sq = max(spread_sq, rel_x[i] * rel_x[i] + rel_y[i] * rel_y[i])
        spread = math.sqrt(spread_sq)

    best_t = np.full(n, np.inf)
    best_j = np.full(n, -1, dtype=np.intp)
    if n < PAIRING_MIN_RAYS:
        for i in range(n):
            for jj in range(m_kept):
                j = kept[jj]
                t = _pair_range(dx[i], dy[i], (table[j, SX] - ref_x) - rel_x[i],
                                (table[j, SY] - ref_y) - rel_y[i], table[j, EX], table[j, EY],
                                table[j, PAR_THR], max_range)
                if t < best_t[i]:  # strictly: ties keep the earlier segment
                    best_t[i] = t
                    best_j[i] = jj
        order = np.arange(n)
    else:
        # the rays in the order of their angles, so that a segment's rays are contiguous
        wrapped = np.empty(n)
        _wrap_angles(angles, wrapped)
        order = _angle_order(wrapped)
        srt = np.empty(n)
        dxs = np.empty(n)
        dys = np.empty(n)
        rxs = np.empty(n)
        rys = np.empty(n)
        for q in range(n):
            i = order[q]
            srt[q] = wrapped[i]
            dxs[q] = dx[i]
            dys[q] = dy[i]
            rxs[q] = rel_x[i]
            rys[q] = rel_y[i]
        for jj in range(m_kept):  # ascending, so that ties keep the earlier segment
            j = kept[jj]
            ax = table[j, SX] - ref_x
            ay = table[j, SY] - ref_y
            ex = table[j, EX]
            ey = table[j, EY]
            s = -(ax * ex + ay * ey) / (ex * ex + ey * ey)
            s = min(max(s, 0.0), 1.0)
            dist = math.hypot(ax + s * ex, ay + s * ey)
            if dist <= spread + COLLINEAR_EPS:
                first, last = 0, n  # near the origins: every ray
            else:
                phi_a = math.atan2(ay, ax)
                phi_b = math.atan2(ay + ey, ax + ex)
                width = _wrap_near(phi_b - phi_a)  # in [−2π, 2π]
                if spread > 0.0:
                    margin = math.asin(min(spread / max(dist, spread), 1.0)) + ANGLE_EPS
                else:
                    margin = ANGLE_EPS
                lo = _wrap_near((phi_b if width < 0.0 else phi_a) - margin)  # margin <= π/2 + ε
                hi = lo + (abs(width) + 2.0 * margin)
                first = _first_not_below(srt, lo, n)
                last = first
                # past π the sorted angles go on as srt + 2π, once round at most
                while last < first + n:
                    if (srt[last] if last < n else srt[last - n] + TWO_PI) > hi:
                        break
                    last += 1
            _test_rays(first, min(last, n), dxs, dys, rxs, rys, ax, ay, ex, ey,
                       table[j, PAR_THR], max_range, best_t, best_j, jj)
            if last > n:
                _test_rays(0, last - n, dxs, dys, rxs, rys, ax, ay, ex, ey,
                           table[j, PAR_THR], max_range, best_t, best_j, jj)

    for q in range(n):  # best_t, best_j are in the order ``order``
        jj = best_j[q]
        if jj < 0:
            continue
        i = order[q]
        t = best_t[q]
        ranges[i] = t if t > 0.0 else 0.0  # np.maximum(t, 0.0): 0 behind the origin (T_EPS)
        if not with_hits:
            continue
        j = kept[jj]
        segment[i] = j
        ex = table[j, EX]
        ey = table[j, EY]
        dot = abs(dx[i] * ex + dy[i] * ey)
        crs = abs(dx[i] * ey - dy[i] * ex)
        incidence[i] = math.atan2(dot, crs)


@njit(
    "Tuple((float64[::1], int64[::1], float64[::1], float64[:, ::1]))(" + _CAST_ARGS + ")",
    cache=True,
    error_model="numpy",
)
def cast_rays(
    origins: FloatArray, angles: FloatArray, table: FloatArray, max_range: float
) -> tuple[FloatArray, np.ndarray, FloatArray, FloatArray]:
    """First hit of each ray within ``max_range``.

    Args:
        origins: (1, 2) one origin shared by every ray, or (N, 2) one per ray.
        angles: (N,) ray directions.
        table: (M, 7) per segment: start x, y, end x, y, end − start x, y and the parallel
            threshold ``PARALLEL_EPS·|e|`` (columns ``SX`` .. ``PAR_THR``).
        max_range: > 0, may be +inf.

    Returns:
        ``(ranges, segment, incidence, origin_rows)`` as in :class:`raycast.RayHits`.

    Raises:
        ValueError: a non-finite origin or angle.
    """
    n = angles.shape[0]
    ranges = np.empty(n)
    segment = np.empty(n, dtype=np.int64)
    incidence = np.empty(n)
    rows = np.empty((n, 2))
    _cast_into(origins, angles, table, max_range, ranges, segment, incidence, rows)
    return ranges, segment, incidence, rows


@njit("float64[::1](" + _CAST_ARGS + ")", cache=True, error_model="numpy")
def cast_ray_ranges(
    origins: FloatArray, angles: FloatArray, table: FloatArray, max_range: float
) -> FloatArray:
    """The ranges of :func:`cast_rays` alone (a laser scan needs no incidence, whose atan2
    costs a third of a 361-beam cast, and one array returned costs 1 µs less than four)."""
    ranges = np.empty(angles.shape[0])
    _cast_into(origins, angles, table, max_range, ranges, np.empty(0, dtype=np.int64),
               np.empty(0), np.empty((0, 2)))
    return ranges


@njit(
    "float32[::1](float64[::1], float64[::1], float64, float64, float64)",
    cache=True,
    error_model="numpy",
)
def noisy_rep117_float32(
    true_ranges: FloatArray, noise: FloatArray, sigma: float, range_min: float,
    range_max: float,
) -> np.ndarray:
    """A laser scan's measured ranges: ``true + sigma·noise`` (no noise if ``noise`` is empty;
    +inf stays +inf), REP-117 encoded as :func:`hilare.models.sensors.apply_range_limits`
    (NaN and above ``range_max`` +inf, then below ``range_min`` −inf), as float32."""
    n = true_ranges.shape[0]
    noisy = noise.shape[0] > 0
    out = np.empty(n, dtype=np.float32)
    for i in range(n):
        r = true_ranges[i] + sigma * noise[i] if noisy else true_ranges[i]
        if math.isnan(r) or r > range_max:
            r = np.inf
        if r < range_min:
            r = -np.inf
        out[i] = r  # rounds to nearest, as astype(np.float32)
    return out
