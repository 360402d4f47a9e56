"""Compiled scalar kernels of the Reeds–Shepp band's hot paths (thesis §6.2-6.3).

Why numba: a band update at 50 bubbles makes about 1,500 numpy calls on small arrays (the 44
candidate words of ``d_cc`` for ~440 finite-difference pairs, the ``d_cs`` candidate search of
the free radius, the interpolation of the safety check's paths); their per-call overhead, not
the arithmetic, kept the update over its 2 ms target. These kernels run the same formulas as
:mod:`hilare_band.reeds_shepp` pair by pair in compiled loops. The numpy functions there stay
the reference (tests compare both on random and degenerate inputs).

Semantics. The operations are those of the numpy code, in the same order; libm's ``atan2``,
``acos``, ``asin`` and ``hypot`` may differ from numpy's vectorised ones in the last bit, so
results agree to rounding, not bit for bit. No ``fastmath`` (IEEE semantics: NaN and inf tests
keep their meaning), monomorphic signatures (float64, C-contiguous arrays).

Compilation. ``@njit(cache=True)``: the first call in a fresh checkout (or after an edit of
this file) compiles, about 8 s on the shared 2-core VM, and writes the machine code to
``__pycache__`` (or ``$NUMBA_CACHE_DIR``); later processes load it in about 0.2 s.
:func:`warm_up` pays that at start-up. The callers pass arrays through :func:`kernel_array`
so that each kernel keeps a single signature (no recompilation for read-only views).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hilare.models.geometry import FloatArray

NDArrayInt = NDArray[np.int64]
NDArrayBool = NDArray[np.bool_]

def kernel_array(values: object, dtype: type = np.float64) -> NDArray[Any]:
    """``values`` as the kernels take them: C-contiguous, writeable (numba compiles a
    separate version for read-only arrays, such as broadcast views), of ``dtype``."""
    out: NDArray[Any] = np.ascontiguousarray(values, dtype=dtype)
    return out if out.flags.writeable else out.copy()


PI = math.pi
TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
ZERO = 10.0 * float(np.finfo(np.float64).eps)
"""Tolerance of the words' sign conditions (``_ZERO`` of :mod:`reeds_shepp`)."""

CANDIDATES = 44
SEGMENT_CANDIDATES = 49
"""End points (2), axis crossings (2), 10 per quadrant fold (4) and 5 safeguard samples."""

# the eight transforms of a pair (identity, time flip, reflection, both; then the same of the
# backward goal): signs of x, y, φ, sin φ, and whether the backward coordinates are used
_FLIP_X = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
_FLIP_Y = np.array([1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0])
_FLIP_PHI = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0])

# the (quadrant fold, normal side) cases of the segment candidates (reeds_shepp's
# _QUADRANT_FLIPS_X/Y, _NORMAL_SIGNS)
_FOLD_X = np.array([1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0])
_FOLD_Y = np.array([1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0])
_NORMAL_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


@njit(cache=True)
def _mod2pi(x: float) -> float:
    """x − 2π·rint(x/2π), as reeds_shepp._mod2pi."""
    return x - np.rint(x / TWO_PI) * TWO_PI


@njit(cache=True)
def _clip_unit(x: float) -> float:
    """np.clip(x, −1, 1) (NaN passes)."""
    if x < -1.0:
        return -1.0
    if x > 1.0:
        return 1.0
    return x


@njit(cache=True)
def _non_negative(x: float) -> float:
    """np.maximum(x, 0) (NaN passes)."""
    return 0.0 if x < 0.0 else x


LOWER_BOUND_SLACK = 1e-6
"""Margin (times the turning radius, plus 1e-9 relative) by which an exact lower bound of a
length must exceed a computed length for the kernels to skip an evaluation: far above the
closed forms' rounding (acos near 1 amplifies an ulp of its argument to ~1e-8)."""


@njit(cache=True)
def _above(lower_bound: float, length: float, scale: float) -> bool:
    """Whether a lower bound shows a value strictly greater than ``length``, rounding aside."""
    return lower_bound > length + 1e-9 * abs(length) + LOWER_BOUND_SLACK * scale


@njit(cache=True)
def _store(lengths: FloatArray, free: FloatArray, slot: int, ok: bool, t: float, u: float,
           v: float, total: float) -> float:
    """Candidate ``slot``'s length (inf unless ``ok``) and free lengths; returns the length."""
    length = total if ok else np.inf
    lengths[slot] = length
    free[0, slot] = t
    free[1, slot] = u
    free[2, slot] = v
    return length


@njit(cache=True)
def _skip(lengths: FloatArray, free: FloatArray, slot: int) -> None:
    """Candidate ``slot`` not evaluated: outside its domain, or a lower bound of its length
    already above a candidate's (so it is neither the least nor the first of the least)."""
    lengths[slot] = np.inf
    free[0, slot] = 0.0
    free[1, slot] = 0.0
    free[2, slot] = 0.0


@njit(cache=True)
def rs_candidates(x: float, y: float, phi: float, lengths: FloatArray, free: FloatArray,
                  work: FloatArray) -> None:
    """The 44 candidate words of one goal (x, y, φ) seen from the origin, R = 1.

    ``lengths`` (44,) gets each candidate's length (inf where its domain does not hold) and
    ``free`` (3, 44) the free lengths t, u, v of its base formula, in the order of
    ``reeds_shepp._candidates``: formulas 8.1-8.11 of [Reeds 90] on the forward transforms
    (candidates 4k..4k+3) and 8.3, 8.9, 8.10 also on the backward ones (§6.2). ``work``:
    (5, 8) scratch space.

    The words L+S+L+ (8.1) come first; a later candidate stops as soon as its domain fails
    or a lower bound of its length exceeds the least length so far (by the margin
    :data:`LOWER_BOUND_SLACK`): |u| plus its fixed quarter turns plus the distance to 2πZ
    of the heading its free arcs t and v must make up together (|t| + |v| >= |t ± v|, and
    t ± v is fixed modulo 2π by the formula, e.g. t + v ≡ φ + u in 8.3). A skipped
    candidate is longer than the least one, so the least length and its first index are
    those of the full evaluation; its pieces are set to 0.
    """
    cos_p = math.cos(phi)
    sin_p = math.sin(phi)
    xb = x * cos_p + y * sin_p
    yb = x * sin_p - y * cos_p
    norm_ms, bearing_ms = work[0], work[1]
    best = np.inf
    # 8.1: L+ S+ L+ on the forward transforms
    for k in range(4):
        xk = _FLIP_X[k] * x
        yk = _FLIP_Y[k] * y
        pk = _FLIP_PHI[k] * phi
        sk = _FLIP_PHI[k] * sin_p  # sin is odd: sin(−φ) = −sin φ, bit for bit
        # the goal seen from the centre of the turning circle at the goal
        xi_m = xk - sk
        eta_m = yk - 1.0 + cos_p
        u = norm_ms[k] = math.hypot(xi_m, eta_m)
        t = bearing_ms[k] = math.atan2(eta_m, xi_m)
        v = _mod2pi(pk - t)
        ok = t >= -ZERO and v >= -ZERO
        best = min(best, _store(lengths, free, k, ok, t, u, v, abs(t) + abs(u) + abs(v)))
    for k in range(8):
        forward = k < 4
        j = k if forward else k - 4
        xk = _FLIP_X[k] * (x if forward else xb)
        yk = _FLIP_Y[k] * (y if forward else yb)
        pk = _FLIP_PHI[k] * phi
        sk = _FLIP_PHI[k] * sin_p
        xi_m = xk - sk
        eta_m = yk - 1.0 + cos_p
        if forward:
            norm_m = norm_ms[k]
            bearing_m = bearing_ms[k]
        else:
            norm_m = math.hypot(xi_m, eta_m)
            bearing_m = np.nan  # computed when a formula needs it
        xi_p = xk + sk
        eta_p = yk - 1.0 - cos_p
        square_p = xi_p * xi_p + eta_p * eta_p
        heading_gap = abs(_mod2pi(pk))  # t − v ≡ φ in 8.2, 8.8, 8.11
        if forward:
            # 8.2: L+ S+ R+
            slot = 4 + j
            u = math.sqrt(_non_negative(square_p - 4.0))
            if square_p >= 4.0 and not _above(u + heading_gap, best, 1.0):
                t = _mod2pi(math.atan2(eta_p, xi_p) + math.atan2(2.0, u))
                v = _mod2pi(t - pk)
                ok = t >= -ZERO and v >= -ZERO
                best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                        abs(t) + abs(u) + abs(v)))
            else:
                _skip(lengths, free, slot)
        # 8.3 / 8.4: L+ R- L (CCC), forward (8..11) and backward (12..15); t + v ≡ φ + u
        slot = (8 if forward else 12) + j
        if norm_m <= 4.0:
            u = -2.0 * math.asin(_clip_unit(0.25 * norm_m))
            if u <= ZERO and not _above(abs(u) + abs(_mod2pi(pk + u)), best, 1.0):
                if math.isnan(bearing_m):
                    bearing_m = math.atan2(eta_m, xi_m)
                t = _mod2pi(bearing_m + 0.5 * u + PI)
                v = _mod2pi(pk - t + u)
                ok = t >= -ZERO
                best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                        abs(t) + abs(u) + abs(v)))
            else:
                _skip(lengths, free, slot)
        else:
            _skip(lengths, free, slot)
        # 8.9: L+ R- S- L- (CCSC with a quarter turn), 24.. forward, 32.. backward;
        # t + v ≡ φ − π/2
        slot = (24 if forward else 32) + j
        rho = norm_m
        r = math.sqrt(_non_negative(rho * rho - 4.0))
        u = 2.0 - r
        if (rho >= 2.0 and u <= ZERO
                and not _above(abs(u) + HALF_PI + abs(_mod2pi(pk - HALF_PI)), best, 1.0)):
            if math.isnan(bearing_m):
                bearing_m = math.atan2(eta_m, xi_m)
            t = _mod2pi(bearing_m + math.atan2(r, -2.0))
            v = _mod2pi(pk - HALF_PI - t)
            ok = t >= -ZERO and v <= ZERO
            best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                    abs(t) + abs(u) + abs(v) + HALF_PI))
        else:
            _skip(lengths, free, slot)
        # 8.10: L+ R- S- R-, 28.. forward, 36.. backward; v − t ≡ π/2 − φ
        slot = (28 if forward else 36) + j
        rho = math.hypot(-eta_p, xi_p)
        u = 2.0 - rho
        if (rho >= 2.0 and u <= ZERO
                and not _above(abs(u) + HALF_PI + abs(_mod2pi(HALF_PI - pk)), best, 1.0)):
            t = math.atan2(xi_p, -eta_p)
            v = _mod2pi(t + HALF_PI - pk)
            ok = t >= -ZERO and v <= ZERO
            best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                    abs(t) + abs(u) + abs(v) + HALF_PI))
        else:
            _skip(lengths, free, slot)
        if not forward:
            continue
        # ρ of 8.10 is |ξ+, η+| of 8.7 and 8.11 (hypot ignores signs and order)
        norm_p = rho
        # 8.7: L+ R+ L- R- (the middle arcs u and −u); t − v ≡ 2u + φ
        slot = 16 + j
        rho = 0.25 * (2.0 + norm_p)
        if rho <= 1.0:
            u = math.acos(_clip_unit(rho))
            if not _above(2.0 * abs(u) + abs(_mod2pi(2.0 * u + pk)), best, 1.0):
                vm = -u
                delta = _mod2pi(u - vm)
                cos_u = math.cos(u)
                cos_delta = math.cos(delta)
                a = math.sin(u) - math.sin(delta)
                b = cos_u - cos_delta - 1.0
                t1 = math.atan2(eta_p * a - xi_p * b, xi_p * a + eta_p * b)
                t2 = 2.0 * (cos_delta - cos_u - cos_u) + 3.0
                t = _mod2pi(t1 + PI if t2 < 0.0 else t1)
                v = _mod2pi(t - u + vm - pk)
                ok = t >= -ZERO and v <= ZERO
                best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                        abs(t) + 2.0 * abs(u) + abs(v)))
            else:
                _skip(lengths, free, slot)
        else:
            _skip(lengths, free, slot)
        # 8.8: L+ R- L- R+ (the middle arcs u and u): δ = 0, cos δ = 1, sin δ = 0
        slot = 20 + j
        rho = (20.0 - xi_p * xi_p - eta_p * eta_p) / 16.0
        if rho >= 0.0 and rho <= 1.0:
            u = -math.acos(_clip_unit(rho))
            if u >= -HALF_PI and not _above(2.0 * abs(u) + heading_gap, best, 1.0):
                cos_u = math.cos(u)
                a = math.sin(u)
                b = cos_u - 1.0 - 1.0
                t1 = math.atan2(eta_p * a - xi_p * b, xi_p * a + eta_p * b)
                t2 = 2.0 * (1.0 - cos_u - cos_u) + 3.0
                t = _mod2pi(t1 + PI if t2 < 0.0 else t1)
                v = _mod2pi(t - u + u - pk)
                ok = t >= -ZERO and v >= -ZERO
                best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                        abs(t) + 2.0 * abs(u) + abs(v)))
            else:
                _skip(lengths, free, slot)
        else:
            _skip(lengths, free, slot)
        # 8.11: L+ R- S- L- R+ (two quarter turns)
        slot = 40 + j
        rho = norm_p
        u = 4.0 - math.sqrt(_non_negative(rho * rho - 4.0))
        if rho >= 2.0 and u <= ZERO and not _above(abs(u) + PI + heading_gap, best, 1.0):
            t = _mod2pi(math.atan2((4.0 - u) * xi_p - 2.0 * eta_p,
                                   -2.0 * xi_p + (u - 4.0) * eta_p))
            v = _mod2pi(t - pk)
            ok = t >= -ZERO and v >= -ZERO
            best = min(best, _store(lengths, free, slot, ok, t, u, v,
                                    abs(t) + abs(u) + abs(v) + PI))
        else:
            _skip(lengths, free, slot)


@njit(cache=True)
def _relative(p: FloatArray, q: FloatArray, i: int, radius: float
              ) -> tuple[float, float, float]:
    """q_i in the frame of p_i, positions divided by the radius (reeds_shepp._relative)."""
    dx = q[i, 0] - p[i, 0]
    dy = q[i, 1] - p[i, 1]
    c = math.cos(p[i, 2])
    s = math.sin(p[i, 2])
    return (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, q[i, 2] - p[i, 2]


@njit(cache=True)
def _first_least(values: FloatArray) -> int:
    """np.argmin of a 1-d array without NaN: the first of the least values."""
    best = 0
    for c in range(1, values.shape[0]):
        if values[c] < values[best]:
            best = c
    return best


@njit(cache=True)
def rs_distance(p: FloatArray, q: FloatArray, radius: float, out: FloatArray) -> None:
    """``d_cc`` of the pairs (p_i, q_i) (N, 3) into ``out`` (N,): the shortest candidate."""
    lengths = np.empty(CANDIDATES)
    free = np.empty((3, CANDIDATES))
    work = np.empty((5, 8))
    for i in range(p.shape[0]):
        x, y, phi = _relative(p, q, i, radius)
        rs_candidates(x, y, phi, lengths, free, work)
        out[i] = lengths[_first_least(lengths)] * radius


@njit(cache=True)
def _pair_length(p: FloatArray, q: FloatArray, i: int, moved: int, shift: float,
                 radius: float, lengths: FloatArray, free: FloatArray, work: FloatArray
                 ) -> float:
    """d_cc of the pair i with coordinate ``moved`` (0-2 of p, 3-5 of q, −1 none) shifted by
    ``shift`` (a finite-difference step: the value is p_k + h, as numpy's ``+=``)."""
    px, py, pt = p[i, 0], p[i, 1], p[i, 2]
    qx, qy, qt = q[i, 0], q[i, 1], q[i, 2]
    if moved == 0:
        px += shift
    elif moved == 1:
        py += shift
    elif moved == 2:
        pt += shift
    elif moved == 3:
        qx += shift
    elif moved == 4:
        qy += shift
    elif moved == 5:
        qt += shift
    dx = qx - px
    dy = qy - py
    c = math.cos(pt)
    s = math.sin(pt)
    rs_candidates((c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, qt - pt, lengths,
                  free, work)
    return lengths[_first_least(lengths)] * radius


@njit(cache=True)
def rs_distance_gradients(p: FloatArray, q: FloatArray, radius: float, step: FloatArray,
                          wanted_p: NDArrayBool, wanted_q: NDArrayBool, known: FloatArray,
                          dist: FloatArray, grad_p: FloatArray, grad_q: FloatArray) -> None:
    """d_cc (N,) of the pairs and its forward differences (N, 3) on both ends, the wanted
    entries only (the others are left as they are), as metrics._fd_gradients_wanted:
    (d(p + h·e_k, q) − d(p, q))/h. ``known``: d of the first pairs, taken as given."""
    lengths = np.empty(CANDIDATES)
    free = np.empty((3, CANDIDATES))
    work = np.empty((5, 8))
    given = known.shape[0]
    for i in range(p.shape[0]):
        if i < given:
            d0 = known[i]
        else:
            d0 = _pair_length(p, q, i, -1, 0.0, radius, lengths, free, work)
        dist[i] = d0
        for k in range(3):
            if wanted_p[i, k]:
                d = _pair_length(p, q, i, k, step[k], radius, lengths, free, work)
                grad_p[i, k] = (d - d0) / step[k]
            if wanted_q[i, k]:
                d = _pair_length(p, q, i, 3 + k, step[k], radius, lengths, free, work)
                grad_q[i, k] = (d - d0) / step[k]


@njit(cache=True)
def rs_shortest_paths(p: FloatArray, q: FloatArray, radius: float, words: NDArrayInt,
                      sources: NDArrayInt, signs: FloatArray, length: FloatArray,
                      word: NDArrayInt, segments: FloatArray) -> None:
    """Shortest paths of the pairs: ``length`` (N,), ``word`` (N,), ``segments`` (N, 5).

    ``words``, ``sources``, ``signs``: the candidates' word types and piece recipes
    (``reeds_shepp._WORDS``, ``_SOURCES``, ``_SIGNS``): piece k of candidate c is
    ``signs[c, k]`` times its t, u or v (sources 0-2), a quarter turn (3) or nothing (4).
    """
    lengths = np.empty(CANDIDATES)
    free = np.empty((3, CANDIDATES))
    work = np.empty((5, 8))
    for i in range(p.shape[0]):
        x, y, phi = _relative(p, q, i, radius)
        rs_candidates(x, y, phi, lengths, free, work)
        best = _first_least(lengths)
        length[i] = lengths[best] * radius
        word[i] = words[best]
        for k in range(5):
            source = sources[best, k]
            if source < 3:
                value = free[source, best]
            elif source == 3:
                value = HALF_PI
            else:
                value = 0.0
            segments[i, k] = signs[best, k] * value


@njit(cache=True)
def rs_interpolate(p: FloatArray, letters: NDArrayInt, segments: FloatArray,
                   remaining_in: FloatArray, radius: float, out: FloatArray) -> None:
    """Configurations (N, 3) at the normalised lengths ``remaining_in`` along the paths from
    p (``reeds_shepp.interpolate``: the pieces in turn, each as far as the length left).

    ``letters`` (N, 5): each piece's letter (0 L, 1 S, 2 R, 3 none).
    """
    for i in range(p.shape[0]):
        x = p[i, 0]
        y = p[i, 1]
        th = p[i, 2]
        remaining = remaining_in[i]
        for k in range(5):
            seg = segments[i, k]
            step = np.sign(seg) * min(abs(seg), remaining)
            if step == 0.0:
                continue  # no move: the numpy form's update leaves x, y, θ as they are
            remaining = remaining - abs(step)
            letter = letters[i, k]
            cos_th = math.cos(th)
            sin_th = math.sin(th)
            if letter == 1:
                x = x + radius * step * cos_th
                y = y + radius * step * sin_th
            elif letter != 3:  # an arc, L or R
                right = letter == 2
                after = th + (-step if right else step)
                side = -radius if right else radius
                x = x + side * (math.sin(after) - sin_th)
                y = y - side * (math.cos(after) - cos_th)
                th = after
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = (th + PI) % TWO_PI - PI


# -- configuration to point and segment (Table 6.1, §6.2 Fig. 6.4) ----------------------------


@njit(cache=True)
def dcp_length(x: float, y: float, r: float) -> float:
    """``d_cp`` to the point (|X|, |Y|) of the robot frame's first quadrant (Table 6.1):
    j3 outside C_L with v ∈ [0, π/2], else j2 inside C_5, else j1."""
    rho2 = x * x + (y - r) * (y - r)
    d3 = math.sqrt(_non_negative(rho2 - r * r))
    v3 = math.atan2(y - r, x) + math.atan2(r, d3)
    if rho2 >= r * r and v3 >= -1e-12 and v3 <= HALF_PI + 1e-12:
        return r * v3 + d3
    s2 = x * x + (y + r) * (y + r)
    bearing = math.atan2(y + r, x)
    if s2 <= 5.0 * r * r:
        cos_v2 = _clip_unit((5.0 * r * r - s2) / (4.0 * r * r))
        v2 = math.acos(cos_v2)
        u2 = bearing - math.atan2(2.0 * r - r * cos_v2, r * math.sin(v2))
        return r * (u2 + v2)
    d1 = math.sqrt(_non_negative(s2 - r * r)) - 2.0 * r
    u1 = bearing - math.atan2(2.0 * r + d1, r)
    return r * u1 + r * HALF_PI + d1


@njit(cache=True)
def point_lengths(px: FloatArray, py: FloatArray, radius: float, out: FloatArray) -> None:
    """``d_cp`` (flat arrays) for points already in the robot frame."""
    for i in range(px.shape[0]):
        out[i] = dcp_length(abs(px[i]), abs(py[i]), radius)


@njit(cache=True)
def _line_circle(ax: float, ay: float, ex: float, ey: float, centre_y: float, r: float,
                 out: FloatArray, first: int) -> None:
    """The two λ of a + λe on the circle of centre (0, centre_y) (NaN: none) into
    out[first], out[first + 1] (reeds_shepp._line_circle_xy)."""
    ee = ex * ex + ey * ey
    wx = ax - 0.0
    wy = ay - centre_y
    b = wx * ex + wy * ey
    c = (wx * wx + wy * wy) - r * r
    disc = b * b - ee * c
    if disc >= 0.0 and ee > 0.0:
        root = math.sqrt(disc)
        out[first] = (-b - root) / ee
        out[first + 1] = (-b + root) / ee
    else:
        out[first] = np.nan
        out[first + 1] = np.nan


@njit(cache=True)
def segment_candidates(ax: float, ay: float, bx: float, by: float, r: float,
                       samples: FloatArray, out: FloatArray) -> None:
    """The 49 λ of reeds_shepp.segment_candidates for one segment a→b (robot frame), NaN
    where a candidate does not exist or lies off the segment (§6.2, digest §2.4 method 1)."""
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    nonzero = ee > 1e-24
    safe_ee = ee if nonzero else 1.0
    norm = math.sqrt(safe_ee)
    out[0] = 0.0
    out[1] = 1.0
    out[2] = -ax / ex if abs(ex) > 1e-15 else np.nan
    out[3] = -ay / ey if abs(ey) > 1e-15 else np.nan
    # the angles of ν: case 7 − j has the ν of case j (reeds_shepp's _mirrored)
    sin_v = np.empty(8)
    cos_v = np.empty(8)
    sin_u = np.empty(8)
    cos_u = np.empty(8)
    for j in range(4):
        nux = _NORMAL_SIGN[j] * (-(_FOLD_Y[j] * ey) / norm)
        nuy = _NORMAL_SIGN[j] * ((_FOLD_X[j] * ex) / norm)
        v = math.atan2(nuy, nux)
        u = math.atan2(-nux, nuy)
        sin_v[j] = sin_v[7 - j] = math.sin(v)
        cos_v[j] = cos_v[7 - j] = math.cos(v)
        cos_u[j] = cos_u[7 - j] = math.cos(u)
        sin_u[j] = sin_u[7 - j] = math.sin(u)
    for j in range(8):
        fold = j // 2
        afx = ax * _FOLD_X[j]
        afy = ay * _FOLD_Y[j]
        efx = ex * _FOLD_X[j]
        efy = ey * _FOLD_Y[j]
        base = 4 + 10 * fold
        if j % 2 == 0:
            # C_L crossings: the j2/j3 boundary, a kink of d_cp (one pair per fold)
            _line_circle(afx, afy, efx, efy, r, r, out, base)
        slot = base + 2 + 4 * (j % 2)
        nux = _NORMAL_SIGN[j] * (-efy / norm)
        nuy = _NORMAL_SIGN[j] * (efx / norm)
        # j3: final straight piece along ν from the tangent point T(v) on C_L
        tx = r * sin_v[j]
        ty = r * (1.0 - cos_v[j])
        d = nux * (afx - tx) + nuy * (afy - ty)
        out[slot] = ((tx + d * nux - afx) * efx + (ty + d * nuy - afy) * efy) / safe_ee
        # j1: final straight piece along ν = (−sin u, cos u) from Q(u)
        qx = r * cos_u[j] - 2.0 * r * sin_u[j]
        qy = r * sin_u[j] + 2.0 * r * cos_u[j] - r
        d = nux * (afx - qx) + nuy * (afy - qy)
        out[slot + 1] = ((qx + d * nux - afx) * efx + (qy + d * nuy - afy) * efy) / safe_ee
        # j2: on the second turning circle, centre C2(u) = (−2R sin u, 2R cos u − R)
        wx = afx - -2.0 * r * sin_u[j]
        wy = afy - (2.0 * r * cos_u[j] - r)
        bb = wx * efx + wy * efy
        cc = (wx * wx + wy * wy) - r * r
        disc = bb * bb - ee * cc
        if disc >= 0.0:
            root = math.sqrt(disc)
            out[slot + 2] = (-bb - root) / safe_ee
            out[slot + 3] = (-bb + root) / safe_ee
        else:
            out[slot + 2] = np.nan
            out[slot + 3] = np.nan
    for m in range(samples.shape[0]):
        out[44 + m] = samples[m]
    for m in range(SEGMENT_CANDIDATES):
        if not (out[m] >= 0.0 and out[m] <= 1.0):
            out[m] = np.nan
    if not nonzero:
        # a degenerate segment is a point: its first end is the only candidate
        for m in range(1, SEGMENT_CANDIDATES):
            out[m] = np.nan


@njit(cache=True)
def _lateral_reach_bound(y: float, r: float) -> float:
    """A lower bound of the length of any path (cusps allowed) from the origin, heading 0, to
    a lateral offset |Y| = y: the heading turns by at most s/R over a length s, so
    |Y| <= R(1 − cos(L/R)) <= L²/(2R) for L <= πR/2 and |Y| <= R + L − πR/2 beyond."""
    if y <= r:
        return math.sqrt(2.0 * r * y)
    return HALF_PI * r + y - r


@njit(cache=True)
def dcp_lower_bound(x: float, y: float, r: float) -> float:
    """A lower bound of ``dcp_length(x, y, r)`` (x, y >= 0): the straight line, and the
    lateral reach (:func:`_lateral_reach_bound`)."""
    return max(math.sqrt(x * x + y * y), _lateral_reach_bound(y, r))


@njit(cache=True)
def _segment_distance_one(cx: float, cy: float, cos_t: float, sin_t: float, sx: float,
                          sy: float, tx: float, ty: float, r: float, samples: FloatArray,
                          lam: FloatArray, cap: float, bounds: FloatArray, order: NDArrayInt
                          ) -> tuple[float, float, int]:
    """``d_cs`` of one configuration to one segment: (length, λ of the closest point, its
    candidate index); the least d_cp over the candidates, the first of equal ones.

    A candidate whose lower bound (:func:`dcp_lower_bound`) is above the least d_cp so far
    or above ``cap`` is not evaluated: it can be neither the least nor, when above ``cap``,
    below it (a result above ``cap`` may then be inf). The candidates go by their bounds, so
    that the first ones found cut the others. ``bounds`` (49,) and ``order`` (49,): scratch
    space."""
    dx = sx - cx
    dy = sy - cy
    ax = cos_t * dx + sin_t * dy
    ay = -sin_t * dx + cos_t * dy
    dx = tx - cx
    dy = ty - cy
    bx = cos_t * dx + sin_t * dy
    by = -sin_t * dx + cos_t * dy
    segment_candidates(ax, ay, bx, by, r, samples, lam)
    count = 0
    for m in range(SEGMENT_CANDIDATES):
        lm = lam[m]
        if math.isnan(lm):
            continue
        px = ax + lm * (bx - ax)
        py = ay + lm * (by - ay)
        bounds[m] = dcp_lower_bound(abs(px), abs(py), r)
        # insertion by bound (at most 49 entries)
        k = count
        while k > 0 and bounds[order[k - 1]] > bounds[m]:
            order[k] = order[k - 1]
            k -= 1
        order[k] = m
        count += 1
    best = 0
    best_length = np.inf
    for k in range(count):
        m = order[k]
        if _above(bounds[m], best_length, r) or _above(bounds[m], cap, r):
            break
        lm = lam[m]
        length = dcp_length(abs(ax + lm * (bx - ax)), abs(ay + lm * (by - ay)), r)
        if length < best_length or (length == best_length and m < best):
            best_length = length
            best = m
    lam_best = lam[best]
    return best_length, (lam_best if not math.isnan(lam_best) else 0.0), best


@njit(cache=True)
def segment_distances(configs: FloatArray, starts: FloatArray, ends: FloatArray, r: float,
                      samples: FloatArray, lengths: FloatArray, closest: FloatArray,
                      best: NDArrayInt) -> None:
    """``d_cs`` of K (configuration, segment) pairs: lengths (K,), closest points (K, 2) and
    the candidate index of each (reeds_shepp.segment_distance_detailed)."""
    lam = np.empty(SEGMENT_CANDIDATES)
    euclid = np.empty(SEGMENT_CANDIDATES)
    order = np.empty(SEGMENT_CANDIDATES, dtype=np.int64)
    for i in range(configs.shape[0]):
        cos_t = math.cos(configs[i, 2])
        sin_t = math.sin(configs[i, 2])
        length, lam_best, b = _segment_distance_one(
            configs[i, 0], configs[i, 1], cos_t, sin_t, starts[i, 0], starts[i, 1],
            ends[i, 0], ends[i, 1], r, samples, lam, np.inf, euclid, order)
        lengths[i] = length
        best[i] = b
        closest[i, 0] = starts[i, 0] + lam_best * (ends[i, 0] - starts[i, 0])
        closest[i, 1] = starts[i, 1] + lam_best * (ends[i, 1] - starts[i, 1])


@njit(cache=True)
def free_radius_search(configs: FloatArray, starts: FloatArray, ends: FloatArray, r: float,
                       max_radius: float, nearest_count: int, samples: FloatArray,
                       radius: FloatArray, witness: FloatArray, segment: NDArrayInt,
                       best: NDArrayInt) -> None:
    """``d^O_cs`` (§6.3) of each configuration against M segments, as
    ReedsSheppMetric.free_radius: the Euclidean distances screen the segments (d_cp at the
    Euclidean closest points of the ``nearest_count`` nearest ones bounds d_cs from above),
    the survivors get the exact search, the least lower bound first. Per configuration: ``radius``
    (max_radius when no segment is nearer), ``witness`` point, ``segment`` index and
    candidate ``best`` (−1 when none is nearer)."""
    m = starts.shape[0]
    euclid = np.empty(m)
    near_x = np.empty(m)
    near_y = np.empty(m)
    nearest = np.empty(max(nearest_count, 1), dtype=np.int64)
    survivors = np.empty(m, dtype=np.int64)
    seg_bounds = np.empty(m)
    lam = np.empty(SEGMENT_CANDIDATES)
    lam_euclid = np.empty(SEGMENT_CANDIDATES)
    lam_order = np.empty(SEGMENT_CANDIDATES, dtype=np.int64)
    keep = min(nearest_count, m)
    for i in range(configs.shape[0]):
        px = configs[i, 0]
        py = configs[i, 1]
        held = 0  # the ``keep`` least distances so far, by (distance, index): repeated argmins
        for j in range(m):
            # obstacles.point_segment_distances_xy
            vx = ends[j, 0] - starts[j, 0]
            vy = ends[j, 1] - starts[j, 1]
            ee = vx * vx + vy * vy
            if ee > 0.0:
                lj = ((px - starts[j, 0]) * vx + (py - starts[j, 1]) * vy) / ee
                lj = 0.0 if lj < 0.0 else (1.0 if lj > 1.0 else lj)
            else:
                lj = 0.0
            near_x[j] = starts[j, 0] + lj * vx
            near_y[j] = starts[j, 1] + lj * vy
            dx = px - near_x[j]
            dy = py - near_y[j]
            dj = math.sqrt(dx * dx + dy * dy)
            euclid[j] = dj
            if held < keep or dj < euclid[nearest[keep - 1]]:
                k = held if held < keep else keep - 1
                while k > 0 and euclid[nearest[k - 1]] > dj:
                    nearest[k] = nearest[k - 1]
                    k -= 1
                nearest[k] = j
                held = min(held + 1, keep)
        cos_t = math.cos(configs[i, 2])
        sin_t = math.sin(configs[i, 2])
        upper = np.inf
        for k in range(keep):
            col = nearest[k]
            dx = near_x[col] - px
            dy = near_y[col] - py
            length = dcp_length(abs(cos_t * dx + sin_t * dy), abs(-sin_t * dx + cos_t * dy), r)
            upper = min(upper, length)
        bound = upper if upper < max_radius else max_radius
        # the screened segments by a lower bound of their d_cs (the Euclidean distance, and
        # the lateral reach to their least |Y| in the robot frame): the search stops at the
        # first one above the least d_cs so far (ties: the first segment)
        count = 0
        for j in range(m):
            if euclid[j] <= bound + 1e-12:
                ya = -sin_t * (starts[j, 0] - px) + cos_t * (starts[j, 1] - py)
                yb = -sin_t * (ends[j, 0] - px) + cos_t * (ends[j, 1] - py)
                least_y = 0.0 if ya * yb <= 0.0 else min(abs(ya), abs(yb))
                seg_bounds[j] = max(euclid[j], _lateral_reach_bound(least_y, r))
                k = count
                while k > 0 and seg_bounds[survivors[k - 1]] > seg_bounds[j]:
                    survivors[k] = survivors[k - 1]
                    k -= 1
                survivors[k] = j
                count += 1
        found = -1
        found_best = -1
        found_length = np.inf
        found_lam = 0.0
        for k in range(count):
            j = survivors[k]
            if _above(seg_bounds[j], found_length, r):
                break
            length, lam_best, b = _segment_distance_one(
                px, py, cos_t, sin_t, starts[j, 0], starts[j, 1], ends[j, 0], ends[j, 1], r,
                samples, lam, found_length, lam_euclid, lam_order)
            if length < found_length or (length == found_length and found >= 0 and j < found):
                found = j
                found_best = b
                found_length = length
                found_lam = lam_best
        if found >= 0 and found_length < max_radius:
            radius[i] = found_length
            witness[i, 0] = starts[found, 0] + found_lam * (ends[found, 0] - starts[found, 0])
            witness[i, 1] = starts[found, 1] + found_lam * (ends[found, 1] - starts[found, 1])
            segment[i] = found
            best[i] = found_best
        else:
            radius[i] = max_radius
            witness[i, 0] = np.nan
            witness[i, 1] = np.nan
            segment[i] = -1
            best[i] = -1


@njit(cache=True)
def point_config_gradients(configs: FloatArray, points: FloatArray, r: float,
                           out: FloatArray) -> None:
    """∂d_cp/∂(x, y, θ) (N, 3) of configurations to points (Table 6.2 with the signs
    re-derived: j3 (cos v, sin v), j1 (−sin u, cos u), j2 (−sin u, cos u)/sin v, in the first
    quadrant, unfolded), as reeds_shepp.point_distance's ``gradient_config``."""
    for i in range(configs.shape[0]):
        cos_t = math.cos(configs[i, 2])
        sin_t = math.sin(configs[i, 2])
        dx = points[i, 0] - configs[i, 0]
        dy = points[i, 1] - configs[i, 1]
        big_x = cos_t * dx + sin_t * dy
        big_y = -sin_t * dx + cos_t * dy
        x = abs(big_x)
        y = abs(big_y)
        rho2 = x * x + (y - r) * (y - r)
        d3 = math.sqrt(_non_negative(rho2 - r * r))
        v3 = math.atan2(y - r, x) + math.atan2(r, d3)
        if rho2 >= r * r and v3 >= -1e-12 and v3 <= HALF_PI + 1e-12:
            gx = math.cos(v3)
            gy = math.sin(v3)
        else:
            s2 = x * x + (y + r) * (y + r)
            if s2 <= 5.0 * r * r:
                cos_v2 = _clip_unit((5.0 * r * r - s2) / (4.0 * r * r))
                v2 = math.acos(cos_v2)
                sin_v2 = math.sin(v2)
                u2 = math.atan2(y + r, x) - math.atan2(2.0 * r - r * cos_v2, r * sin_v2)
                sin_v2 = max(sin_v2, 1e-12)
                gx = -math.sin(u2) / sin_v2
                gy = math.cos(u2) / sin_v2
            else:
                d1 = math.sqrt(_non_negative(s2 - r * r)) - 2.0 * r
                u1 = math.atan2(y + r, x) - math.atan2(2.0 * r + d1, r)
                gx = -math.sin(u1)
                gy = math.cos(u1)
        if not big_x >= 0.0:
            gx = -gx
        if not big_y >= 0.0:
            gy = -gy
        out[i, 0] = -(cos_t * gx - sin_t * gy)
        out[i, 1] = -(sin_t * gx + cos_t * gy)
        out[i, 2] = big_y * gx - big_x * gy


def warm_up() -> None:
    """Compile (or load from the cache) every kernel on tiny inputs, so that a process that
    must not stall on its first band update (a node) can pay it at start-up."""
    p = np.zeros((2, 3))
    q = np.array([[1.0, 0.5, 0.3], [-0.5, 1.0, -2.0]])
    out = np.empty(2)
    rs_distance(p, q, 0.5, out)
    mask = np.ones((2, 3), dtype=np.bool_)
    grads = np.empty((2, 3)), np.empty((2, 3))
    rs_distance_gradients(p, q, 0.5, np.full(3, 1e-7), mask, mask, out[:1].copy(), out,
                          grads[0], grads[1])
    words = np.zeros(CANDIDATES, dtype=np.int64)
    recipe = np.full((CANDIDATES, 5), 4, dtype=np.int64)
    segments = np.empty((2, 5))
    word = np.empty(2, dtype=np.int64)
    rs_shortest_paths(p, q, 0.5, words, recipe, np.ones((CANDIDATES, 5)), out, word, segments)
    rs_interpolate(p, np.zeros((2, 5), dtype=np.int64), segments, np.zeros(2), 0.5, q.copy())
    point_lengths(out, out, 0.5, np.empty(2))
    point_config_gradients(p, q[:, :2].copy(), 0.5, grads[0])
    samples = np.linspace(0.1, 0.9, 5)
    ends = q[:, :2].copy()
    segment_distances(p, ends * 0.5, ends, 0.5, samples, out, np.empty((2, 2)), word)
    free_radius_search(p, ends * 0.5, ends, 0.5, np.inf, 4, samples, out, np.empty((2, 2)),
                       word, word.copy())
