"""The Reeds–Shepp metric of a car-like robot, vectorised (thesis §6.2, [Reeds 90], [Soueres 94]).

Three distances are used by the bubble band (digest ``seed-part3-band.md`` §0, §2.2-2.4):

* ``d_cc(p, q)``: length of the shortest Reeds–Shepp path between two configurations, a true
  metric; "46 simple sequences of at most 5 pieces with at most two cusps" (§6.2). The solver
  below evaluates the 44 candidate words of the usual formulation (Reeds & Shepp's formulas
  8.1-8.11 with their time-flip, reflection and backward symmetries) for whole arrays of
  configuration pairs at once, and keeps the shortest.
* ``d_cp(p, x)``: configuration to planar point, final heading free, by the closed forms of
  Table 6.1 (domains j1, j2, j3) and its derivatives of Table 6.2 (j2's ∂/∂y corrected to
  ``-cos u/sin v``, digest §2.3).
* ``d_cs(p, S)``: configuration to segment, ``min_{x∈S} d_cp(p, x)`` (§6.2, Fig. 6.4). The
  minimum is taken over an exhaustive candidate set: the end points, the crossings of the
  coordinate axes and of the turning circles (where ``d_cp`` has kinks), and for every domain
  the points where the gradient of its closed form is normal to the segment (digest §2.4,
  method 1). Every candidate lies on the segment, so the result is never below the true
  distance; a few uniform samples are added as a safeguard.

Lengths are in metres; the turning radius R scales everything (the words are solved for R = 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray
from hilare_band import rs_kernels
from hilare_band.pieces import PathPiece, PieceKind, merge_pieces

PI = math.pi
TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
_ZERO = 10.0 * np.finfo(np.float64).eps

# segment letters of the words: steering left, straight, steering right, nothing
_L, _S, _R, _N = 0, 1, 2, 3
WORD_TYPES: tuple[tuple[int, int, int, int, int], ...] = (
    (_L, _R, _L, _N, _N),  # 0
    (_R, _L, _R, _N, _N),  # 1
    (_L, _R, _L, _R, _N),  # 2
    (_R, _L, _R, _L, _N),  # 3
    (_L, _R, _S, _L, _N),  # 4
    (_R, _L, _S, _R, _N),  # 5
    (_L, _S, _R, _L, _N),  # 6
    (_R, _S, _L, _R, _N),  # 7
    (_L, _R, _S, _R, _N),  # 8
    (_R, _L, _S, _L, _N),  # 9
    (_R, _S, _R, _L, _N),  # 10
    (_L, _S, _L, _R, _N),  # 11
    (_L, _S, _R, _N, _N),  # 12
    (_R, _S, _L, _N, _N),  # 13
    (_L, _S, _L, _N, _N),  # 14
    (_R, _S, _R, _N, _N),  # 15
    (_L, _R, _S, _L, _R),  # 16
    (_R, _L, _S, _R, _L),  # 17
)
_WORD_TABLE = np.array(WORD_TYPES, dtype=np.int64)
_LETTER_KIND = {_L: PieceKind.LEFT, _S: PieceKind.STRAIGHT, _R: PieceKind.RIGHT}
WORD_NAMES = tuple("".join("LSR"[c] for c in w if c != _N) for w in WORD_TYPES)
"""Letters of each word type, e.g. ``"LSR"``."""

BoolArray = NDArray[np.bool_]


def _mod2pi(x: FloatArray) -> FloatArray:
    """Angle in [-π, π] (the value of the Reeds–Shepp formulas' mod2pi up to the tie at ±π)."""
    # rint is what round(decimals=0) runs, without its Python wrapper (15 calls per batch);
    # x − 2π·rint(x/2π) in one buffer
    turns = x / TWO_PI
    np.rint(turns, out=turns)
    turns *= TWO_PI
    return np.subtract(x, turns, out=turns)


# -- the base formulas of [Reeds 90], for R = 1, each for a whole array -----------------------
# Each returns (valid, t, u, v): the signed lengths of the word's free pieces. They see the
# goal (x, y, φ) from the centre of a turning circle at the goal, through values shared by
# several formulas and computed once per batch (:class:`_GoalFromCircles`).

Formula = tuple[BoolArray, FloatArray, FloatArray, FloatArray]


class _GoalFromCircles:
    """What the base formulas share, for the stacked inputs of :func:`_candidates`.

    ``xi_minus, eta_minus`` = (x − sin φ, y − 1 + cos φ) with their norm and bearing (8.1,
    8.3, 8.9); ``xi_plus, eta_plus`` = (x + sin φ, y − 1 − cos φ) (8.2, 8.7, 8.8, 8.10, 8.11),
    with the norm of the first ``forward`` entries (8.7 and 8.11 see forward inputs only), and
    ``square_plus`` = xi_plus² + eta_plus² (what 8.2 compares with 4). The same operations as
    each formula did on its own, so the same rounding. ``sin_p, cos_p``: sin φ and cos φ of
    the stacked headings (±φ: given by the caller from those of φ, sin being odd and cos even
    bit for bit).
    """

    def __init__(self, x: FloatArray, y: FloatArray, sin_p: FloatArray, cos_p: FloatArray,
                 forward: int) -> None:
        self.xi_minus = x - sin_p
        self.eta_minus = y - 1.0 + cos_p
        self.norm_minus = np.hypot(self.xi_minus, self.eta_minus)
        self.bearing_minus = np.arctan2(self.eta_minus, self.xi_minus)
        self.xi_plus = x + sin_p
        self.eta_plus = y - 1.0 - cos_p
        self.square_plus = self.xi_plus * self.xi_plus + self.eta_plus * self.eta_plus
        self.norm_plus_forward = np.hypot(self.xi_plus[:forward], self.eta_plus[:forward])


def _lp_sp_lp(phi: FloatArray, norm: FloatArray, bearing: FloatArray) -> Formula:  # 8.1
    u = norm
    t = bearing
    v = _mod2pi(phi - t)
    return (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_sp_rp(phi: FloatArray, xi: FloatArray, eta: FloatArray, u1: FloatArray
              ) -> Formula:  # 8.2, u1 = xi² + eta²
    ok = u1 >= 4.0
    u = np.sqrt(np.maximum(u1 - 4.0, 0.0))
    t = _mod2pi(np.arctan2(eta, xi) + np.arctan2(2.0, u))
    v = _mod2pi(t - phi)
    return ok & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_rm_l(phi: FloatArray, norm: FloatArray, bearing: FloatArray) -> Formula:  # 8.3 / 8.4
    u1 = norm
    ok = u1 <= 4.0
    u = -2.0 * np.arcsin(np.clip(0.25 * u1, -1.0, 1.0))
    t = _mod2pi(bearing + 0.5 * u + PI)
    v = _mod2pi(phi - t + u)
    return ok & (t >= -_ZERO) & (u <= _ZERO), t, u, v


def _tau_and_omega(t1: FloatArray, t2: FloatArray, u: FloatArray, v: FloatArray,
                   phi: FloatArray) -> tuple[FloatArray, FloatArray]:
    tau = _mod2pi(np.where(t2 < 0.0, t1 + PI, t1))  # = where(., mod2pi(t1 + π), mod2pi(t1))
    return tau, _mod2pi(tau - u + v - phi)


def _lp_rup_lum_rm(
    phi: FloatArray, xi: FloatArray, eta: FloatArray, norm: FloatArray
) -> Formula:  # 8.7
    rho = 0.25 * (2.0 + norm)
    ok = rho <= 1.0
    u = np.arccos(np.clip(rho, -1.0, 1.0))
    # τ, ω of [Reeds 90] with v = −u: cos v = cos u (cos is even, bit for bit)
    v = -u
    delta = _mod2pi(u - v)
    cos_u, cos_delta = np.cos(u), np.cos(delta)
    a = np.sin(u) - np.sin(delta)
    b = cos_u - cos_delta - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (cos_delta - cos_u - cos_u) + 3.0
    t, v = _tau_and_omega(t1, t2, u, v, phi)
    return ok & (t >= -_ZERO) & (v <= _ZERO), t, u, v


def _lp_rum_lum_rp(phi: FloatArray, xi: FloatArray, eta: FloatArray) -> Formula:  # 8.8
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    u = -np.arccos(np.clip(rho, -1.0, 1.0))
    ok = (rho >= 0.0) & (rho <= 1.0) & (u >= -HALF_PI)
    # τ, ω with v = u: δ = mod2pi(u − u) = 0, so cos δ = 1 and sin δ = 0 (exactly)
    cos_u = np.cos(u)
    a = np.sin(u)
    b = cos_u - 1.0 - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (1.0 - cos_u - cos_u) + 3.0
    t, v = _tau_and_omega(t1, t2, u, u, phi)
    return ok & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_rm_sm_lm(phi: FloatArray, norm: FloatArray, bearing: FloatArray) -> Formula:  # 8.9
    rho = norm
    ok = rho >= 2.0
    r = np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    u = 2.0 - r
    t = _mod2pi(bearing + np.arctan2(r, -2.0))
    v = _mod2pi(phi - HALF_PI - t)
    return ok & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO), t, u, v


def _lp_rm_sm_rm(phi: FloatArray, xi: FloatArray, eta: FloatArray) -> Formula:  # 8.10
    rho = np.hypot(-eta, xi)
    ok = rho >= 2.0
    t = np.arctan2(xi, -eta)
    u = 2.0 - rho
    v = _mod2pi(t + HALF_PI - phi)
    return ok & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO), t, u, v


def _lp_rm_s_lm_rp(
    phi: FloatArray, xi: FloatArray, eta: FloatArray, norm: FloatArray
) -> Formula:  # 8.11
    rho = norm
    u = 4.0 - np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    ok = (rho >= 2.0) & (u <= _ZERO)
    t = _mod2pi(np.arctan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _mod2pi(t - phi)
    return ok & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


@dataclass(frozen=True)
class ReedsSheppPaths:
    """Shortest Reeds–Shepp paths of N configuration pairs, in units of the turning radius.

    Attributes:
        length: (N,) total length [m] (already multiplied by the radius).
        word: (N,) index into :data:`WORD_TYPES`.
        segments: (N, 5) signed piece lengths for R = 1 (arcs: angles [rad]; 0 = unused).
        radius: the turning radius R [m].
    """

    length: FloatArray
    word: NDArray[np.int64]
    segments: FloatArray
    radius: float

    def take(self, rows: slice) -> ReedsSheppPaths:
        """The paths of the pairs ``rows``."""
        return ReedsSheppPaths(self.length[rows], self.word[rows], self.segments[rows],
                               self.radius)


_CANDIDATE_COUNT = 44

# where each of a word's (up to) five pieces comes from: a free length t, u or v of its base
# formula, a fixed quarter turn, or nothing
_FROM_T, _FROM_U, _FROM_V, _QUARTER_TURN, _UNUSED = 0, 1, 2, 3, 4
Recipe = tuple[tuple[int, float], ...]
"""Per piece: (source, sign relative to the symmetry's time flip)."""


@dataclass(frozen=True)
class _Candidates:
    """The 44 candidate paths of N pairs (R = 1).

    Attributes:
        length: (C, N) lengths, inf where the word does not apply.
        word: (C,) word types.
        free: (3, C, N) the free lengths t, u, v of each candidate's base formula (None when
            the pieces were not asked for).
        source, sign: (C, 5) how each piece follows from them (``_FROM_*``, ±1).
    """

    length: FloatArray
    word: NDArray[np.int64]
    free: FloatArray | None
    source: NDArray[np.int64]
    sign: FloatArray

    def segments(self, best: NDArray[np.intp]) -> FloatArray:
        """(N, 5) signed piece lengths of the candidates ``best`` (one per pair)."""
        assert self.free is not None, "pieces not computed (want_segments=False)"
        n = best.shape[0]
        cols = np.arange(n)
        values = np.empty((5, n))
        values[:3] = self.free[:, best, cols]
        values[_QUARTER_TURN] = HALF_PI
        values[_UNUSED] = 0.0
        # sign·value: ±1 times the piece, as the symmetries flip it (exact)
        return np.asarray(self.sign[best] * values[self.source[best], cols[:, None]],
                          dtype=np.float64)


def _recipe_tables() -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
    """Word types, piece sources and piece signs (C, 5) of the 44 candidates, in the order
    :func:`_candidates` stacks them (four symmetry rows per group)."""
    t_u_v: Recipe = ((_FROM_T, 1.0), (_FROM_U, 1.0), (_FROM_V, 1.0))
    v_u_t: Recipe = ((_FROM_V, 1.0), (_FROM_U, 1.0), (_FROM_T, 1.0))
    quarter_first: Recipe = ((_FROM_T, 1.0), (_QUARTER_TURN, -1.0), (_FROM_U, 1.0),
                             (_FROM_V, 1.0))
    quarter_last: Recipe = ((_FROM_V, 1.0), (_FROM_U, 1.0), (_QUARTER_TURN, -1.0),
                            (_FROM_T, 1.0))
    groups: tuple[tuple[int, Recipe], ...] = (
        (14, t_u_v), (12, t_u_v),  # CSC (8.1, 8.2)
        (0, t_u_v), (0, v_u_t),  # CCC (8.3, 8.4), forward then backward (reversed pieces)
        (2, ((_FROM_T, 1.0), (_FROM_U, 1.0), (_FROM_U, -1.0), (_FROM_V, 1.0))),  # 8.7
        (2, ((_FROM_T, 1.0), (_FROM_U, 1.0), (_FROM_U, 1.0), (_FROM_V, 1.0))),  # 8.8
        (4, quarter_first), (8, quarter_first),  # CCSC (8.9, 8.10) forward
        (6, quarter_last), (10, quarter_last),  # and backward
        (16, ((_FROM_T, 1.0), (_QUARTER_TURN, -1.0), (_FROM_U, 1.0), (_QUARTER_TURN, -1.0),
              (_FROM_V, 1.0))),  # CCSCC (8.11)
    )
    refl = np.array([0, 0, 1, 1], dtype=np.int64)
    flip = np.array([1.0, -1.0, 1.0, -1.0])
    words = np.concatenate([base + refl for base, _ in groups])
    source = np.full((len(groups), 5), _UNUSED, dtype=np.int64)
    relative_sign = np.ones((len(groups), 5))
    for k, (_, recipe) in enumerate(groups):
        for slot, (origin, s) in enumerate(recipe):
            source[k, slot], relative_sign[k, slot] = origin, s
    source = np.repeat(source, 4, axis=0)
    # unused pieces are +0.0 (sign +1), the others flip with time
    sign = np.where(source == _UNUSED, 1.0,
                    np.repeat(relative_sign, 4, axis=0) * np.tile(flip, len(groups))[:, None])
    return words, source, sign


_WORDS, _SOURCES, _SIGNS = _recipe_tables()

_SUBSET_MIN_SIZE = 1024
"""Stacked inputs from which a formula is evaluated on the entries its domain may hold only
(below, gathering them costs more than it saves)."""
_SUBSET_MAX_SHARE = 0.6
"""... when at most this share of the entries may hold."""


def _entries(may_hold: BoolArray) -> NDArray[np.intp] | None:
    """Flat indices where a formula's domain may hold, or None to evaluate it everywhere."""
    if may_hold.size < _SUBSET_MIN_SIZE:
        return None
    count = int(np.count_nonzero(may_hold))
    if count > _SUBSET_MAX_SHARE * may_hold.size:
        return None
    return np.flatnonzero(may_hold)


def _candidates(
    x: FloatArray, y: FloatArray, phi: FloatArray, want_segments: bool = True
) -> _Candidates:
    """Lengths, word types and (on demand) the pieces of the 44 candidates.

    The time-flip, reflection and backward symmetries only change signs and swap coordinates,
    so every base formula is evaluated once on the stacked transformed inputs (4N or 8N
    values) rather than once per symmetry. On large batches a formula runs only on the
    entries where a necessary condition of its domain holds (a superset of its ``ok``,
    checked first: ``u1 >= 4`` for 8.2, ``|..| <= 4`` for 8.3, ...); elsewhere its length is
    inf as before and its pieces 0 (never chosen: candidate 0, the argmin of a row with no
    valid word, is always evaluated). The pieces of a candidate are its formula's free
    lengths, signed and ordered by a recipe: they are assembled for the shortest candidate
    only. ``want_segments=False`` keeps no free lengths.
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
    # sin and cos of ±φ from those of φ (odd and even, bit for bit)
    minus_sin = -sin_p
    sin8 = np.concatenate([sin_p, minus_sin, minus_sin, sin_p, sin_p, minus_sin, minus_sin,
                           sin_p])
    cos8 = np.tile(cos_p, 8)

    lengths = np.empty((_CANDIDATE_COUNT, n))
    free = np.empty((3, _CANDIDATE_COUNT, n)) if want_segments else None
    goal = _GoalFromCircles(x8, y8, sin8, cos8, 4 * n)
    fwd = slice(0, 4 * n)  # the forward transforms: x4, y4, p4
    quarter = 4 * n

    def group(starts: tuple[int, ...], formula: Callable[..., Formula], extra: float,
              doubled_u: bool, may_hold: BoolArray | None, *args: FloatArray) -> None:
        """``formula`` on ``args`` (4N or 8N stacked) into the candidates ``starts[h]`` to
        ``starts[h] + 3`` for the h-th 4N quarter, of length |t| + |u| (twice if
        ``doubled_u``) + |v| + ``extra``."""
        idx = None if may_hold is None else _entries(may_hold)
        ok, t, u, v = formula(*args) if idx is None else formula(*(a[idx] for a in args))
        total = np.abs(t) + 2.0 * np.abs(u) + np.abs(v) if doubled_u else \
            np.abs(t) + np.abs(u) + np.abs(v)
        if extra:
            total = total + extra
        values = (t, u, v)
        if idx is None:
            length = np.where(ok, total, np.inf)
        else:
            size = args[0].shape[0]
            length = np.full(size, np.inf)
            length[idx] = np.where(ok, total, np.inf)
            if free is not None:
                values = (_scattered(t, idx, size), _scattered(u, idx, size),
                          _scattered(v, idx, size))
        for h, first in enumerate(starts):
            part = slice(h * quarter, (h + 1) * quarter)
            lengths[first:first + 4] = length[part].reshape(4, n)
            if free is not None:
                for k in range(3):
                    free[k, first:first + 4] = values[k][part].reshape(4, n)

    # CSC (8.1, 8.2)
    group((0,), _lp_sp_lp, 0.0, False, None, p4, goal.norm_minus[fwd], goal.bearing_minus[fwd])
    square4 = goal.square_plus[fwd]
    group((4,), _lp_sp_rp, 0.0, False, square4 >= 4.0, p4, goal.xi_plus[fwd],
          goal.eta_plus[fwd], square4)
    # CCC (8.3, 8.4), forward then backward
    group((8, 12), _lp_rm_l, 0.0, False, goal.norm_minus <= 4.0, p8, goal.norm_minus,
          goal.bearing_minus)
    # CCCC (8.7, 8.8): the middle arc twice; ρ <= 1 needs |..| <= 2 and 0 <= ρ <= 1 needs
    # 4 <= |..|² <= 20 (with a margin for the rounding of the other forms)
    norm4 = goal.norm_plus_forward
    group((16,), _lp_rup_lum_rm, 0.0, True, norm4 <= 2.0 + 1e-9, p4, goal.xi_plus[fwd],
          goal.eta_plus[fwd], norm4)
    group((20,), _lp_rum_lum_rp, 0.0, True,
          (square4 >= 4.0 - 1e-9) & (square4 <= 20.0 + 1e-9), p4, goal.xi_plus[fwd],
          goal.eta_plus[fwd])
    # CCSC (8.9, 8.10) with a fixed quarter turn, forward then backward; ρ >= 2
    group((24, 32), _lp_rm_sm_lm, HALF_PI, False, goal.norm_minus >= 2.0, p8, goal.norm_minus,
          goal.bearing_minus)
    group((28, 36), _lp_rm_sm_rm, HALF_PI, False, goal.square_plus >= 4.0 - 1e-9, p8,
          goal.xi_plus, goal.eta_plus)
    # CCSCC (8.11) with two fixed quarter turns: u = 4 − √(ρ² − 4) <= 0 needs ρ >= √20
    group((40,), _lp_rm_s_lm_rp, PI, False, norm4 >= 4.47, p4, goal.xi_plus[fwd],
          goal.eta_plus[fwd], norm4)
    return _Candidates(length=lengths, word=_WORDS, free=free, source=_SOURCES, sign=_SIGNS)


def _scattered(values: FloatArray, idx: NDArray[np.intp], size: int) -> FloatArray:
    """``values`` at ``idx`` of a (size,) array of zeros."""
    out = np.zeros(size)
    out[idx] = values
    return out


def _relative(p: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """q expressed in the frame of p: (x, y, Δθ) for (N, 3) arrays."""
    dx = q[:, 0] - p[:, 0]
    dy = q[:, 1] - p[:, 1]
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    return c * dx + s * dy, -s * dx + c * dy, q[:, 2] - p[:, 2]


def _pairs(p: ArrayLike, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    pa = np.atleast_2d(np.asarray(p, dtype=np.float64))
    qa = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if pa.shape[-1] != 3 or qa.shape[-1] != 3:
        raise ValueError(f"configurations must be (N, 3), got {pa.shape} and {qa.shape}")
    pa, qa = np.broadcast_arrays(pa, qa)
    return pa.reshape(-1, 3), qa.reshape(-1, 3)


def _kernel_pairs(p: ArrayLike, q: ArrayLike, radius: float) -> tuple[FloatArray, FloatArray]:
    """The pairs as the kernels take them: (N, 3) float64, C-contiguous."""
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"turning radius must be > 0, got {radius!r}")
    pa, qa = _pairs(p, q)
    return rs_kernels.kernel_array(pa), rs_kernels.kernel_array(qa)


def shortest_paths(p: ArrayLike, q: ArrayLike, radius: float) -> ReedsSheppPaths:
    """The shortest Reeds–Shepp paths from each ``p`` to each ``q`` ((N, 3) or (3,) each).

    Compiled (:func:`rs_kernels.rs_shortest_paths`); :func:`shortest_paths_numpy` is the
    reference."""
    pa, qa = _kernel_pairs(p, q, radius)
    n = pa.shape[0]
    length, word, segments = np.empty(n), np.empty(n, dtype=np.int64), np.empty((n, 5))
    rs_kernels.rs_shortest_paths(pa, qa, float(radius), _WORDS, _SOURCES, _SIGNS, length, word,
                                 segments)
    return ReedsSheppPaths(length=length, word=word, segments=segments, radius=radius)


def shortest_paths_numpy(p: ArrayLike, q: ArrayLike, radius: float) -> ReedsSheppPaths:
    """:func:`shortest_paths` by numpy array operations (the reference of the kernel)."""
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"turning radius must be > 0, got {radius!r}")
    pa, qa = _pairs(p, q)
    x, y, phi = _relative(pa, qa)
    found = _candidates(x / radius, y / radius, phi)
    best = np.argmin(found.length, axis=0)
    cols = np.arange(pa.shape[0])
    return ReedsSheppPaths(
        length=found.length[best, cols] * radius,
        word=found.word[best],
        segments=found.segments(best),
        radius=radius,
    )


def distance(p: ArrayLike, q: ArrayLike, radius: float) -> FloatArray:
    """``d_cc(p, q)``: shortest Reeds–Shepp length [m] for each pair (§6.2); compiled
    (:func:`rs_kernels.rs_distance`), :func:`distance_numpy` is the reference."""
    pa, qa = _kernel_pairs(p, q, radius)
    out = np.empty(pa.shape[0])
    rs_kernels.rs_distance(pa, qa, float(radius), out)
    return out


def distance_gradients(
    p: FloatArray, q: FloatArray, radius: float, step: FloatArray,
    wanted_p: Optional[NDArray[np.bool_]] = None, wanted_q: Optional[NDArray[np.bool_]] = None,
    known: Optional[FloatArray] = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``d_cc`` of the pairs (N, 3) and its forward differences (N, 3) on both ends with the
    steps ``step`` (3,), compiled (:func:`rs_kernels.rs_distance_gradients`).

    ``wanted_p``/``wanted_q``: (N, 3) masks of the partials to compute (default all), NaN
    elsewhere; ``known``: the distances of the first pairs, taken as given. Each value is
    what :func:`distance` gives for the shifted pair (each pair is solved on its own).
    """
    pa, qa = _kernel_pairs(p, q, radius)
    n = pa.shape[0]
    masks = [np.ones((n, 3), dtype=np.bool_) if w is None else
             rs_kernels.kernel_array(np.broadcast_to(np.asarray(w, dtype=np.bool_), (n, 3)),
                                     np.bool_)
             for w in (wanted_p, wanted_q)]
    given = np.empty(0) if known is None else rs_kernels.kernel_array(known)
    dist = np.empty(n)
    grad_p, grad_q = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    rs_kernels.rs_distance_gradients(pa, qa, float(radius),
                                     rs_kernels.kernel_array(step), masks[0],
                                     masks[1], given, dist, grad_p, grad_q)
    return dist, grad_p, grad_q


def distance_numpy(p: ArrayLike, q: ArrayLike, radius: float) -> FloatArray:
    """:func:`distance` by numpy array operations (the reference of the kernel)."""
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"turning radius must be > 0, got {radius!r}")
    pa, qa = _pairs(p, q)
    x, y, phi = _relative(pa, qa)
    found = _candidates(x / radius, y / radius, phi, want_segments=False)
    return np.asarray(found.length.min(axis=0) * radius, dtype=np.float64)


def _advance(
    x: FloatArray, y: FloatArray, th: FloatArray, letter: NDArray[np.int64], s: FloatArray,
    radius: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Move by the signed normalised lengths ``s`` along pieces of the given letters."""
    left = letter == _L
    right = letter == _R
    straight = letter == _S
    cos_th, sin_th = np.cos(th), np.sin(th)
    nx = np.where(straight, x + radius * s * cos_th, x)
    ny = np.where(straight, y + radius * s * sin_th, y)
    # one heading after the arc for both turns: th − s is th + (−s), and x − R·d is
    # x + (−R)·d, exactly
    after = th + np.where(right, -s, s)
    side = np.where(right, -radius, radius)
    turning = left | right
    nx = np.where(turning, x + side * (np.sin(after) - sin_th), nx)
    ny = np.where(turning, y - side * (np.cos(after) - cos_th), ny)
    nth = np.where(turning, after, th)
    return nx, ny, nth


def interpolate(p: ArrayLike, paths: ReedsSheppPaths, fraction: ArrayLike) -> FloatArray:
    """Configurations (N, 3) at ``fraction`` ∈ [0, 1] of the length of each path from ``p``.

    This is ``p_[p,q](s)`` of the thesis (§6.3, parameterisation by normalised arc length).
    Compiled (:func:`rs_kernels.rs_interpolate`); :func:`interpolate_numpy` is the reference.
    """
    pa = rs_kernels.kernel_array(np.atleast_2d(np.asarray(p, dtype=np.float64)).reshape(-1, 3))
    frac = np.broadcast_to(np.asarray(fraction, dtype=np.float64), paths.length.shape)
    remaining = rs_kernels.kernel_array(np.clip(frac, 0.0, 1.0) * paths.length / paths.radius)
    out = np.empty((pa.shape[0], 3))
    rs_kernels.rs_interpolate(pa, _WORD_TABLE[paths.word],
                              rs_kernels.kernel_array(paths.segments), remaining,
                              float(paths.radius), out)
    return out


def interpolate_numpy(p: ArrayLike, paths: ReedsSheppPaths, fraction: ArrayLike) -> FloatArray:
    """:func:`interpolate` by numpy array operations (the reference of the kernel)."""
    pa = np.atleast_2d(np.asarray(p, dtype=np.float64)).reshape(-1, 3)
    frac = np.broadcast_to(np.asarray(fraction, dtype=np.float64), paths.length.shape)
    remaining = np.clip(frac, 0.0, 1.0) * paths.length / paths.radius
    x, y, th = pa[:, 0].copy(), pa[:, 1].copy(), pa[:, 2].copy()
    letters = _WORD_TABLE[paths.word]
    for k in range(5):
        seg = paths.segments[:, k]
        step = np.sign(seg) * np.minimum(np.abs(seg), remaining)
        if not step.any():
            continue  # no path moves along this piece (the words' unused ends)
        remaining = remaining - np.abs(step)
        x, y, th = _advance(x, y, th, letters[:, k], step, paths.radius)
    out = np.stack([x, y, np.mod(th + PI, TWO_PI) - PI], axis=-1)
    return np.asarray(out, dtype=np.float64)


def path_pieces(p: ArrayLike, q: ArrayLike, radius: float) -> list[PathPiece]:
    """The elementary pieces (arcs and segments) of the shortest path from ``p`` to ``q``."""
    paths = shortest_paths(p, q, radius)
    start = np.atleast_2d(np.asarray(p, dtype=np.float64)).reshape(-1, 3)[0]
    letters = _WORD_TABLE[int(paths.word[0])]
    out: list[PathPiece] = []
    current = start.copy()
    for k in range(5):
        letter = int(letters[k])
        seg = float(paths.segments[0, k])
        if letter == _N or seg == 0.0:
            continue
        kind = _LETTER_KIND[letter]
        piece = PathPiece(kind, current, seg * radius, radius if kind is not PieceKind.STRAIGHT
                          else math.inf)
        out.append(piece)
        current = piece.end
    return merge_pieces(out)


# -- configuration to point: Table 6.1 / 6.2 ---------------------------------------------------


@dataclass(frozen=True)
class PointDistance:
    """``d_cp`` of configurations to points and its derivatives (Tables 6.1 and 6.2).

    Attributes:
        length: (N,) shortest length with free final heading [m].
        domain: (N,) 1, 2 or 3 for the domains j1, j2, j3 (first quadrant after folding).
        gradient_point: (N, 2) ∂d/∂(point), world frame.
        gradient_config: (N, 3) ∂d/∂(x, y, θ) of the configuration, world frame.
    """

    length: FloatArray
    domain: NDArray[np.int64]
    gradient_point: FloatArray
    gradient_config: FloatArray


def _dcp_first_quadrant(
    x: FloatArray, y: FloatArray, radius: float
) -> tuple[FloatArray, NDArray[np.int64], FloatArray, FloatArray]:
    """Length, domain and (∂L/∂X, ∂L/∂Y) for points with X, Y >= 0 in the robot frame.

    Domains of §2.2 (digest, derived): j3 ``l+_v s+_d`` outside the left turning circle C_L with
    v ∈ [0, π/2]; otherwise j2 ``l-_u l+_v`` inside C_5 (centre (0, -R), radius √5 R);
    otherwise j1 ``l-_u l+_{π/2} s+_d``.
    """
    r = radius
    # j3: tangent from the point to C_L (centre (0, R))
    rho2 = x * x + (y - r) ** 2
    d3 = np.sqrt(np.maximum(rho2 - r * r, 0.0))
    v3 = np.arctan2(y - r, x) + np.arctan2(r, d3)
    in_j3 = (rho2 >= r * r) & (v3 >= -1e-12) & (v3 <= HALF_PI + 1e-12)
    # j2: two arcs about (0, -R) then the second centre
    s2 = x * x + (y + r) ** 2
    in_c5 = s2 <= 5.0 * r * r
    cos_v2 = np.clip((5.0 * r * r - s2) / (4.0 * r * r), -1.0, 1.0)
    v2 = np.arccos(cos_v2)
    u2 = np.arctan2(y + r, x) - np.arctan2(2.0 * r - r * cos_v2, r * np.sin(v2))
    # j1: back-up arc, quarter turn, straight
    d1 = np.sqrt(np.maximum(s2 - r * r, 0.0)) - 2.0 * r
    u1 = np.arctan2(y + r, x) - np.arctan2(2.0 * r + d1, r)
    length = np.where(
        in_j3, r * v3 + d3, np.where(in_c5, r * (u2 + v2), r * u1 + r * HALF_PI + d1)
    )
    domain = np.where(in_j3, 3, np.where(in_c5, 2, 1)).astype(np.int64)
    # ∇_XY L (Table 6.2 with the signs re-derived): j3 (cos v, sin v), j1 (−sin u, cos u),
    # j2 (−sin u, cos u)/sin v
    sin_v2 = np.maximum(np.sin(v2), 1e-12)
    gx = np.where(in_j3, np.cos(v3), np.where(in_c5, -np.sin(u2) / sin_v2, -np.sin(u1)))
    gy = np.where(in_j3, np.sin(v3), np.where(in_c5, np.cos(u2) / sin_v2, np.cos(u1)))
    return np.asarray(length, np.float64), domain, gx, gy


def point_distance(configs: ArrayLike, points: ArrayLike, radius: float) -> PointDistance:
    """``d_cp`` from configurations (N, 3) to points (N, 2) (broadcast), with gradients.

    The point is expressed in the robot frame and folded into the first quadrant by the
    symmetries about the robot's axes (§2.3).
    """
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"turning radius must be > 0, got {radius!r}")
    c = np.atleast_2d(np.asarray(configs, dtype=np.float64))
    pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
    n = max(c.shape[0], pts.shape[0])
    c = np.broadcast_to(c[:, :3], (n, 3))
    pts = np.broadcast_to(pts[:, :2], (n, 2))
    cos_t, sin_t = np.cos(c[:, 2]), np.sin(c[:, 2])
    dx, dy = pts[:, 0] - c[:, 0], pts[:, 1] - c[:, 1]
    big_x = cos_t * dx + sin_t * dy
    big_y = -sin_t * dx + cos_t * dy
    length, domain, gx1, gy1 = _dcp_first_quadrant(np.abs(big_x), np.abs(big_y), radius)
    gx = np.where(big_x >= 0.0, gx1, -gx1)
    gy = np.where(big_y >= 0.0, gy1, -gy1)
    grad_point = np.stack([cos_t * gx - sin_t * gy, sin_t * gx + cos_t * gy], axis=-1)
    grad_config = np.stack(
        [-grad_point[:, 0], -grad_point[:, 1], big_y * gx - big_x * gy], axis=-1
    )
    return PointDistance(length, domain, grad_point, grad_config)


def _dcp_length_first_quadrant(x: FloatArray, y: FloatArray, radius: float) -> FloatArray:
    """The length of :func:`_dcp_first_quadrant` alone, each domain's closed form evaluated
    only where it applies (the same operations on the same values, so the same rounding)."""
    r = radius
    # j3 decides first: outside C_L with the tangent's v ∈ [0, π/2]
    rho2 = x * x + (y - r) ** 2
    d3 = np.sqrt(np.maximum(rho2 - r * r, 0.0))
    v3 = np.arctan2(y - r, x) + np.arctan2(r, d3)
    in_j3 = (rho2 >= r * r) & (v3 >= -1e-12) & (v3 <= HALF_PI + 1e-12)
    length = r * v3 + d3
    rest = ~in_j3
    if not rest.any():
        return np.asarray(length, np.float64)
    xr, yr = x[rest], y[rest]
    s2 = xr * xr + (yr + r) ** 2
    bearing = np.arctan2(yr + r, xr)
    in_c5 = s2 <= 5.0 * r * r
    out = np.empty_like(xr)
    # j2: two arcs, inside C_5
    s2_in = s2[in_c5]
    cos_v2 = np.clip((5.0 * r * r - s2_in) / (4.0 * r * r), -1.0, 1.0)
    v2 = np.arccos(cos_v2)
    u2 = bearing[in_c5] - np.arctan2(2.0 * r - r * cos_v2, r * np.sin(v2))
    out[in_c5] = r * (u2 + v2)
    # j1: back-up arc, quarter turn, straight
    outer = ~in_c5
    d1 = np.sqrt(np.maximum(s2[outer] - r * r, 0.0)) - 2.0 * r
    u1 = bearing[outer] - np.arctan2(2.0 * r + d1, r)
    out[outer] = r * u1 + r * HALF_PI + d1
    length[rest] = out
    return np.asarray(length, np.float64)


def point_distance_length(
    px: FloatArray, py: FloatArray, radius: float
) -> FloatArray:
    """``d_cp`` for points already in the robot frame (any shape); the length only.

    Compiled (:func:`rs_kernels.point_lengths`); :func:`point_distance_length_numpy` is the
    reference."""
    bx, by = np.broadcast_arrays(np.asarray(px, dtype=np.float64),
                                 np.asarray(py, dtype=np.float64))
    out = np.empty(bx.shape)
    rs_kernels.point_lengths(rs_kernels.kernel_array(bx).reshape(-1),
                             rs_kernels.kernel_array(by).reshape(-1), float(radius),
                             out.reshape(-1))
    return out


def point_distance_length_numpy(px: FloatArray, py: FloatArray, radius: float) -> FloatArray:
    """:func:`point_distance_length` by numpy array operations (the reference)."""
    return _dcp_length_first_quadrant(np.abs(px), np.abs(py), radius)


# -- configuration to segment -----------------------------------------------------------------

_SAFEGUARD_SAMPLES = np.linspace(0.1, 0.9, 5)
SAFEGUARD_SAMPLES = _SAFEGUARD_SAMPLES
"""The fractions of a segment always among its candidates (a safeguard of the search)."""


def _line_circle(
    a: FloatArray, e: FloatArray, centre: FloatArray, r: float
) -> tuple[FloatArray, FloatArray]:
    """Parameters λ of the two crossings of the line a + λe with a circle (NaN: none)."""
    ee = np.sum(e * e, axis=-1)
    w = a - centre
    b = np.sum(w * e, axis=-1)
    c = np.sum(w * w, axis=-1) - r * r
    disc = b * b - ee * c
    ok = (disc >= 0.0) & (ee > 0.0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(ee > 0.0, ee, 1.0)
    lam1 = np.where(ok, (-b - root) / safe, np.nan)
    lam2 = np.where(ok, (-b + root) / safe, np.nan)
    return lam1, lam2


def _line_circle_xy(
    ax: FloatArray, ay: FloatArray, ex: FloatArray, ey: FloatArray,
    centre_x: float, centre_y: float, r: float,
) -> tuple[FloatArray, FloatArray]:
    """:func:`_line_circle` with x and y in separate arrays of any shape (same arithmetic)."""
    ee = ex * ex + ey * ey
    wx, wy = ax - centre_x, ay - centre_y
    b = wx * ex + wy * ey
    c = (wx * wx + wy * wy) - r * r
    disc = b * b - ee * c
    ok = (disc >= 0.0) & (ee > 0.0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(ee > 0.0, ee, 1.0)
    lam1 = np.where(ok, (-b - root) / safe, np.nan)
    lam2 = np.where(ok, (-b + root) / safe, np.nan)
    return lam1, lam2


def segment_gradient(
    configs: FloatArray, starts: FloatArray, ends: FloatArray, closest: FloatArray,
    kinks: NDArray[np.int64], radius: float, step: float = 1e-7,
) -> FloatArray:
    """Gradient (K, 3) of d_cs with respect to the configuration.

    Away from kinks: ∂d_cp/∂p at the closest point (Danskin, digest §2.4). On a kink the
    closest point stays on the curve attached to the robot (turning circle or axis) while it
    slides along the segment; the length is re-evaluated at that moving point for perturbed
    configurations (central differences, cheap: no candidate search). The Danskin part is
    compiled (:func:`rs_kernels.point_config_gradients`, reference :func:`point_distance`).
    """
    grad = np.empty((configs.shape[0], 3))
    rs_kernels.point_config_gradients(rs_kernels.kernel_array(configs),
                                      rs_kernels.kernel_array(closest),
                                      float(radius), grad)
    on = kinks != KINK_NONE
    if not np.any(on):
        return grad
    c = configs[on]
    s, e, x = starts[on], ends[on], closest[on]
    kind = kinks[on]
    n = c.shape[0]
    cos0, sin0 = np.cos(c[:, 2]), np.sin(c[:, 2])
    side = np.sign(-sin0 * (x[:, 0] - c[:, 0]) + cos0 * (x[:, 1] - c[:, 1]))
    side = np.where(side == 0.0, 1.0, side)
    seg = e - s
    ee = np.sum(seg * seg, axis=1)
    lam0 = np.sum((x - s) * seg, axis=1) / np.where(ee > 0.0, ee, 1.0)
    h = step * max(radius, 1.0)
    # the six perturbed configurations (±h on x, y, θ), stacked: (6n, 3)
    shifts = np.zeros((6, 1, 3))
    for k in range(3):
        shifts[2 * k, 0, k] = h
        shifts[2 * k + 1, 0, k] = -h
    cc = (c[None, :, :] + shifts).reshape(-1, 3)
    s6, seg6, kind6 = np.tile(s, (6, 1)), np.tile(seg, (6, 1)), np.tile(kind, 6)
    side6, lam06 = np.tile(side, 6), np.tile(lam0, 6)
    ct, st = np.cos(cc[:, 2]), np.sin(cc[:, 2])
    # the moving curve: circle about p + side·R·(−sin θ, cos θ), or an axis of p
    centre = cc[:, :2] + (side6 * radius)[:, None] * np.stack([-st, ct], axis=1)
    lam_a, lam_b = _line_circle(s6, seg6, centre, radius)
    pick = np.where(np.abs(lam_a - lam06) <= np.abs(lam_b - lam06), lam_a, lam_b)
    normal_x = np.stack([ct, st], axis=1)  # X = 0 is the line ⊥ heading
    normal_y = np.stack([-st, ct], axis=1)  # Y = 0 is the line along the heading
    normal = np.where((kind6 == KINK_AXIS_X)[:, None], normal_x, normal_y)
    denom = np.sum(normal * seg6, axis=1)
    lam_axis = np.sum(normal * (cc[:, :2] - s6), axis=1) / np.where(
        np.abs(denom) > 1e-15, denom, 1.0
    )
    lam = np.where(kind6 == KINK_CIRCLE, pick, lam_axis)
    lam = np.where(np.isfinite(lam), np.clip(lam, 0.0, 1.0), lam06)
    pts = s6 + lam[:, None] * seg6
    dx, dy = pts[:, 0] - cc[:, 0], pts[:, 1] - cc[:, 1]
    values = point_distance_length(ct * dx + st * dy, -st * dx + ct * dy, radius).reshape(3, 2, n)
    steps = np.full(3, h)
    grad[on] = ((values[:, 0] - values[:, 1]) / (2.0 * steps[:, None])).T
    return grad


_QUADRANT_FLIPS_X = np.repeat(np.array([1.0, 1.0, -1.0, -1.0]), 2)
_QUADRANT_FLIPS_Y = np.repeat(np.array([1.0, -1.0, 1.0, -1.0]), 2)
_NORMAL_SIGNS = np.tile(np.array([1.0, -1.0]), 4)
"""The eight (quadrant fold, normal side) cases of :func:`segment_candidates`, quadrant-major:
(+, +), (+, −), (−, +), (−, −) folds, each with the normal ν and −ν."""

_CANDIDATES_PER_QUADRANT = 10
_CANDIDATE_COUNT_SEGMENT = 4 + 4 * _CANDIDATES_PER_QUADRANT + len(_SAFEGUARD_SAMPLES)


def _mirrored(first: FloatArray) -> FloatArray:
    """(K, 8) values of the eight cases from those (K, 4) of the first four: case 7 − j is j."""
    return np.concatenate([first, first[:, ::-1]], axis=1)


def segment_candidates(a: FloatArray, b: FloatArray, radius: float) -> FloatArray:
    """Parameters λ (K, C) on the segments a→b (robot frame, (K, 2)) where d_cp may be least.

    NaN marks a candidate that does not exist. See the module docstring for the list. Per
    quadrant fold: the two C_L crossings, then for ν and −ν the j3 foot, the j1 foot and the
    two j2 crossings. The eight (fold, side) cases go through one (K, 8) batch; x and y are
    kept in separate arrays (each entry gets the arithmetic of a per-case loop, so the same
    rounding).
    """
    return _segment_candidates_xy(a[:, 0], a[:, 1], b[:, 0], b[:, 1], radius)


def _segment_candidates_xy(ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray,
                           radius: float) -> FloatArray:
    """:func:`segment_candidates` with the ends' coordinates in separate (K,) arrays."""
    r = radius
    k = ax.shape[0]
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    nonzero = ee > 1e-24
    safe_ee = np.where(nonzero, ee, 1.0)
    norm = np.sqrt(safe_ee)
    out = np.empty((k, _CANDIDATE_COUNT_SEGMENT))
    out[:, 0] = 0.0
    out[:, 1] = 1.0
    # axis crossings (kinks of the folding |X|, |Y|)
    for col, (ak, ek) in ((2, (ax, ex)), (3, (ay, ey))):
        ok = np.abs(ek) > 1e-15
        out[:, col] = np.where(ok, -ak / np.where(ok, ek, 1.0), np.nan)
    # the segment folded into each quadrant, (K, 8) with each fold twice (ν and −ν)
    afx, afy = ax[:, None] * _QUADRANT_FLIPS_X, ay[:, None] * _QUADRANT_FLIPS_Y
    efx, efy = ex[:, None] * _QUADRANT_FLIPS_X, ey[:, None] * _QUADRANT_FLIPS_Y
    ee8, safe8 = ee[:, None], safe_ee[:, None]
    block = np.empty((k, 4, _CANDIDATES_PER_QUADRANT))
    # C_L crossings: the j2/j3 boundary, where d_cp has a kink (one per fold)
    cl1, cl2 = _line_circle_xy(afx[:, ::2], afy[:, ::2], efx[:, ::2], efy[:, ::2], 0.0, r, r)
    block[:, :, 0] = cl1
    block[:, :, 1] = cl2
    nux = _NORMAL_SIGNS * (-efy / norm[:, None])
    nuy = _NORMAL_SIGNS * (efx / norm[:, None])
    per_side = np.empty((k, 8, 4))
    # the case 7 − j has the ν of the case j (fold and side flip both signs, exactly), so the
    # angles of ν are solved on the first four cases and mirrored
    v4 = np.arctan2(nuy[:, :4], nux[:, :4])
    u4 = np.arctan2(-nux[:, :4], nuy[:, :4])
    sin_v, cos_v = _mirrored(np.sin(v4)), _mirrored(np.cos(v4))
    cos_u, sin_u = _mirrored(np.cos(u4)), _mirrored(np.sin(u4))
    # j3: final straight piece along ν, tangent point T(v) on C_L
    tx, ty = r * sin_v, r * (1.0 - cos_v)
    d = nux * (afx - tx) + nuy * (afy - ty)
    per_side[:, :, 0] = ((tx + d * nux - afx) * efx + (ty + d * nuy - afy) * efy) / safe8
    # j1: final straight piece along ν = (−sin u, cos u), starting at Q(u)
    qx = r * cos_u - 2.0 * r * sin_u
    qy = r * sin_u + 2.0 * r * cos_u - r
    d = nux * (afx - qx) + nuy * (afy - qy)
    per_side[:, :, 1] = ((qx + d * nux - afx) * efx + (qy + d * nuy - afy) * efy) / safe8
    # j2: gradient along the line of centres (−sin u, cos u) = ν; the point is on the second
    # turning circle, centre C2(u) = (−2R sin u, 2R cos u − R)
    wx = afx - -2.0 * r * sin_u
    wy = afy - (2.0 * r * cos_u - r)
    bb = wx * efx + wy * efy
    cc = (wx * wx + wy * wy) - r * r
    disc = bb * bb - ee8 * cc
    ok = disc >= 0.0
    root = np.sqrt(np.where(ok, disc, 0.0))
    per_side[:, :, 2] = np.where(ok, (-bb - root) / safe8, np.nan)
    per_side[:, :, 3] = np.where(ok, (-bb + root) / safe8, np.nan)
    block[:, :, 2:] = per_side.reshape(k, 4, 8)
    out[:, 4:4 + 4 * _CANDIDATES_PER_QUADRANT] = block.reshape(k, -1)
    out[:, 4 + 4 * _CANDIDATES_PER_QUADRANT:] = _SAFEGUARD_SAMPLES
    out = np.where((out >= 0.0) & (out <= 1.0), out, np.nan)
    # a degenerate segment is a point: its first end is the only candidate
    out[~nonzero, 1:] = np.nan
    return out


KINK_NONE, KINK_AXIS_X, KINK_AXIS_Y, KINK_CIRCLE = 0, 1, 2, 3
"""Where the closest point of a segment lies: a smooth critical point or an end (Danskin's
rule applies), the crossing of the robot's lateral axis (X = 0) or longitudinal axis (Y = 0),
or of a turning circle (the j2/j3 boundary)."""


def _kink_candidates() -> NDArray[np.int64]:
    """The kink kind of each entry of :func:`segment_candidates`."""
    kinds = [KINK_NONE, KINK_NONE, KINK_AXIS_X, KINK_AXIS_Y]
    for _quadrant in range(4):
        kinds += [KINK_CIRCLE, KINK_CIRCLE] + [KINK_NONE] * 8
    kinds += [KINK_NONE] * len(_SAFEGUARD_SAMPLES)
    return np.array(kinds, dtype=np.int64)


_KINKS = _kink_candidates()
KINKS = _KINKS
"""The ``KINK_*`` kind of each candidate of :func:`segment_candidates`."""


def segment_distance(
    configs: ArrayLike, starts: ArrayLike, ends: ArrayLike, radius: float
) -> tuple[FloatArray, FloatArray]:
    """``d_cs`` for K (configuration, segment) pairs: lengths (K,) and closest points (K, 2)."""
    lengths, closest, _ = segment_distance_detailed(configs, starts, ends, radius)
    return lengths, closest


def _kernel_segment_pairs(
    configs: ArrayLike, starts: ArrayLike, ends: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    c = np.atleast_2d(np.asarray(configs, dtype=np.float64))
    s = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    t = np.atleast_2d(np.asarray(ends, dtype=np.float64))
    k = max(c.shape[0], s.shape[0])
    return (rs_kernels.kernel_array(np.broadcast_to(c[:, :3], (k, 3))),
            rs_kernels.kernel_array(np.broadcast_to(s[:, :2], (k, 2))),
            rs_kernels.kernel_array(np.broadcast_to(t[:, :2], (k, 2))))


def segment_distance_detailed(
    configs: ArrayLike, starts: ArrayLike, ends: ArrayLike, radius: float
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """:func:`segment_distance` plus (K,) the kink kind of each closest point (``KINK_*``).

    On a kink Danskin's rule does not give the gradient of d_cs; see :func:`segment_gradient`.
    Compiled (:func:`rs_kernels.segment_distances`); :func:`segment_distance_detailed_numpy`
    is the reference.
    """
    c, s, t = _kernel_segment_pairs(configs, starts, ends)
    k = c.shape[0]
    lengths, closest, best = np.empty(k), np.empty((k, 2)), np.empty(k, dtype=np.int64)
    rs_kernels.segment_distances(c, s, t, float(radius), _SAFEGUARD_SAMPLES, lengths, closest,
                                 best)
    return lengths, closest, _KINKS[best]


def segment_distance_detailed_numpy(
    configs: ArrayLike, starts: ArrayLike, ends: ArrayLike, radius: float
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """:func:`segment_distance_detailed` by numpy array operations (the reference)."""
    c = np.atleast_2d(np.asarray(configs, dtype=np.float64))
    s = np.atleast_2d(np.asarray(starts, dtype=np.float64))
    t = np.atleast_2d(np.asarray(ends, dtype=np.float64))
    k = max(c.shape[0], s.shape[0])
    c = np.broadcast_to(c, (k, 3))
    s = np.broadcast_to(s, (k, 2))
    t = np.broadcast_to(t, (k, 2))
    cos_t, sin_t = np.cos(c[:, 2]), np.sin(c[:, 2])
    minus_sin = -sin_t
    cx, cy = c[:, 0], c[:, 1]
    # the ends in the robot frame, x and y apart
    dx, dy = s[:, 0] - cx, s[:, 1] - cy
    ax, ay = cos_t * dx + sin_t * dy, minus_sin * dx + cos_t * dy
    dx, dy = t[:, 0] - cx, t[:, 1] - cy
    bx, by = cos_t * dx + sin_t * dy, minus_sin * dx + cos_t * dy
    lam = _segment_candidates_xy(ax, ay, bx, by, radius)  # (K, C)
    exists = ~np.isnan(lam)
    lam_safe = np.where(exists, lam, 0.0)
    # d_cp only at the candidates that exist (most do not: off the segment)
    rows_c, cols_c = np.nonzero(exists)
    lam_c = lam[rows_c, cols_c]
    ax_c, ay_c = ax[rows_c], ay[rows_c]
    px = ax_c + lam_c * (bx[rows_c] - ax_c)
    py = ay_c + lam_c * (by[rows_c] - ay_c)
    lengths = np.full(lam.shape, np.inf)
    lengths[rows_c, cols_c] = point_distance_length_numpy(px, py, radius)
    best = np.argmin(lengths, axis=1)
    rows = np.arange(k)
    lam_best = lam_safe[rows, best]
    closest = s + lam_best[:, None] * (t - s)
    return lengths[rows, best], np.asarray(closest, dtype=np.float64), _KINKS[best]


__all__ = [
    "WORD_NAMES",
    "WORD_TYPES",
    "PointDistance",
    "ReedsSheppPaths",
    "distance",
    "distance_gradients",
    "distance_numpy",
    "interpolate",
    "interpolate_numpy",
    "path_pieces",
    "point_distance",
    "point_distance_length",
    "point_distance_length_numpy",
    "segment_candidates",
    "segment_distance",
    "segment_distance_detailed",
    "segment_distance_detailed_numpy",
    "segment_gradient",
    "shortest_paths",
    "shortest_paths_numpy",
]
