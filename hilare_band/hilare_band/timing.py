"""Time parameterisation of Bézier pieces under speed and acceleration limits (thesis §7.2).

The executed curve is ``s ↦ BP(φ(s))`` with ``φ: [0, Δs] → [0, 1]`` increasing (s: execution
time). Boundary conditions (7.17): φ(0) = 0, φ(Δs) = 1, φ'(0) = φ_i = v_i/|BP'(0)|,
φ'(Δs) = φ_f = v_f/|BP'(1)|. The greatest rate φ_m comes from the speed bound of the convex
hull, ``|BP'| <= n max|Δp|`` so ``φ' <= φ_m = v_m/(n max|Δp|)`` (§7.2), and from the angular
speed ``ω = κ|BP'|φ' <= ω_m``. Three laws (Fig. 7.6):

* ``POLYNOMIAL``: one cubic; its duration makes ``max φ' = φ_m`` (7.18); rest to rest
  Δs = 1.5/φ_m;
* ``SPLINE2``: two cubics, C² at the join where φ' = φ_m and φ'' = 0 (7.19-7.20); closed form
  ``L1 = k(φ_m − φ_i)``, ``L2 = k(φ_m − φ_f)``, ``k = 3/[(φ_m − φ_i)(2φ_m + φ_i) + (φ_m −
  φ_f)(2φ_m + φ_f)]`` (digest §3.5, derived);
* ``SPLINE3``: three pieces, the middle one linear (cruise at φ_m) for a share p of the time
  (7.21-7.23), with the degenerate-case constant b of (7.25).

The acceleration bounds are "similar" in the thesis (no formula): here φ_m is lowered until
the sampled linear and angular accelerations ``a = d|BP'|/dt φ'² + |BP'| φ''``,
``α = dΩ/dt φ'² + Ω φ''`` (Ω = κ|BP'|) respect a_m and α_m, to the guarantee of a bisection
(a feasible rate within RATE_TOLERANCE of an infeasible one above it, or the cap).

Speed (the Band codel runs these searches dozens of times per step): the candidate laws of a
search are checked in batches, one compiled pass per batch (numba, ``cache=True``: the first
call in a fresh checkout compiles, ~0.5 s, later processes load it, ~0.1 s; the array version
stays as the reference and the fallback); the rate is refined by a bracketing regula falsi
steered by the laws' *load* (exactly proportional to φ_m from rest to rest), which usually
ends in one batch after the first; the cubic's duration comes from its closed form; a
curve keeps its rate table and a geometry its answers. The tables and checks equal those of
the plain implementation bit for bit, the searches' results within their tolerances
(``test_bezier_timing_fast_paths``).

Turns on the spot (zero turning radius) use the same laws on the heading (rate |Δθ|, limits
ω_m, α_m).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple, Optional, Protocol

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray
from hilare.models.kinematics import LimitsLike
from hilare_band.bezier import BezierCurve, CurvePiece

SAMPLES = 161
"""Samples of a profile when checking the limits."""

TABLE_SIZE = 257
"""Grid of the rate tables used by the limit checks (linear interpolation in t). TABLE_SIZE − 1
must be a power of two (:func:`interpolate_rates` locates φ on the grid by one product)."""

RATE_TOLERANCE = 2e-3
"""Relative resolution of the searches on φ_m and on the end speed."""


class TimingLaw(enum.Enum):
    """The three reparameterisations of §7.2 (Figs. 7.6 a-c)."""

    POLYNOMIAL = "poly"
    SPLINE2 = "spline2"
    SPLINE3 = "spline3"


class InfeasibleTimingError(ValueError):
    """No parameterisation meets the end speeds and the limits on this piece."""


class Geometry(Protocol):
    """A piece's geometry as seen by the timing: rates of the reference point and heading."""

    @property
    def direction(self) -> int:
        """+1 forward, −1 backward, 0 turning on the spot."""

    def rates(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(|dP/dt|, dθ/dt, d|dP/dt|/dt, d²θ/dt²) at parameters t."""

    def linear_rate_bound(self) -> float:
        """An upper bound of |dP/dt| on [0, 1] (the hull bound for a Bézier curve)."""

    def angular_rate_bound(self) -> float:
        """The largest |dθ/dt| on [0, 1]."""

    def pose(self, t: FloatArray) -> FloatArray:
        """Robot configurations (K, 3) at parameters t."""

    @property
    def rate_table(self) -> tuple[FloatArray, ...]:
        """(t, |dP/dt|, dθ/dt, d|dP/dt|/dt, d²θ/dt²) on a fixed grid, for fast checks."""

    @property
    def end_linear_rates(self) -> tuple[float, float]:
        """|dP/dt| at t = 0 and t = 1 (they turn end speeds into end rates φ_i, φ_f)."""

    @property
    def rate_interpolation(self) -> RateInterpolation:
        """The rate table prepared for :func:`interpolate_rates`."""

    @property
    def timing_memo(self) -> dict[tuple[object, ...], TimedPiece | str]:
        """:func:`parameterize`'s answers on this geometry (a law, or why none exists)."""


def _read_only(values: FloatArray) -> FloatArray:
    values.setflags(write=False)
    return values


TABLE_GRID = _read_only(np.linspace(0.0, 1.0, TABLE_SIZE))
"""The nodes of the rate tables (shared by all of them: read-only)."""


def _table_grid() -> FloatArray:
    return TABLE_GRID


def _table(geometry: Geometry) -> tuple[FloatArray, ...]:
    t = _table_grid()
    return (t, *geometry.rates(t))


def _end_linear_rates(geometry: Geometry) -> tuple[float, float]:
    lin, _, _, _ = geometry.rates(np.array([0.0, 1.0]))
    return float(lin[0]), float(lin[1])


class _GeometryCaches:
    """What both geometries keep once computed, derived from their ``rate_table``."""

    @property
    def rate_table(self) -> tuple[FloatArray, ...]:
        """Rates on the grid; each geometry computes its own."""
        raise NotImplementedError

    @cached_property
    def rate_interpolation(self) -> RateInterpolation:
        """The rate table prepared for the limit checks (computed once)."""
        return RateInterpolation.of(self.rate_table)

    @cached_property
    def timing_memo(self) -> dict[tuple[object, ...], TimedPiece | str]:
        """:func:`parameterize`'s answers on this geometry (filled as they are computed)."""
        return {}


@dataclass(frozen=True)
class CurveGeometry(_GeometryCaches):
    """A Bézier piece: the reference point moves along the curve."""

    piece: CurvePiece

    @property
    def direction(self) -> int:
        """The piece's sense of motion."""
        return self.piece.direction

    def rates(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """|B'|, the turning rate κ|B'| and their t-derivatives."""
        return self.piece.curve.rates(t)

    def linear_rate_bound(self) -> float:
        """``n max|Δp|`` (convex hull of the hodograph, §7.2)."""
        return self._bounds[0]

    def angular_rate_bound(self) -> float:
        """Largest |κ||B'| (on the grid)."""
        return self._bounds[1]

    def pose(self, t: FloatArray) -> FloatArray:
        """Points of the curve with the robot heading."""
        pts = self.piece.curve.point(t)
        return np.column_stack([pts, self.piece.heading(t)])

    @cached_property
    def rate_table(self) -> tuple[FloatArray, ...]:
        """Rates on the grid (computed once per curve, :meth:`BezierCurve.grid_rates`: another
        geometry of the same curve shares them; the values equal :meth:`rates` on the grid)."""
        return (_table_grid(), *self.piece.curve.grid_rates(TABLE_SIZE))

    @cached_property
    def backwards(self) -> CurveGeometry:
        """The same curve run backwards in time (control points reversed), built once: the
        backward speed passes of the execution controller ask about it repeatedly."""
        c = self.piece
        return CurveGeometry(CurvePiece(BezierCurve(c.curve.points[::-1].copy()), c.direction,
                                        c.source))

    @cached_property
    def end_linear_rates(self) -> tuple[float, float]:
        """|B'(0)| and |B'(1)|: the ends of the table's |B'| (the grid's ends are t = 0 and 1,
        where the Bernstein rows are exact zeros and ones, so these are :meth:`rates`)."""
        speed = self.rate_table[1]
        return float(speed[0]), float(speed[-1])

    @cached_property
    def _bounds(self) -> tuple[float, float]:
        return self.piece.curve.speed_bound(), float(np.max(np.abs(self.rate_table[2])))


@dataclass(frozen=True)
class TurnGeometry(_GeometryCaches):
    """A rotation on the spot by ``angle`` from ``start`` ([x, y, θ])."""

    start: FloatArray
    angle: float

    @property
    def direction(self) -> int:
        """0: the reference point does not move."""
        return 0

    def rates(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """No translation; heading rate Δθ."""
        z = np.zeros_like(t)
        return z, np.full_like(t, self.angle), z, z

    def linear_rate_bound(self) -> float:
        """0."""
        return 0.0

    def angular_rate_bound(self) -> float:
        """|Δθ|."""
        return abs(self.angle)

    @cached_property
    def rate_table(self) -> tuple[FloatArray, ...]:
        """Rates on the grid (computed once)."""
        return _table(self)

    @cached_property
    def end_linear_rates(self) -> tuple[float, float]:
        """(0, 0): the reference point does not move."""
        return _end_linear_rates(self)

    def pose(self, t: FloatArray) -> FloatArray:
        """The fixed point with the heading turning linearly in t."""
        th = self.start[2] + self.angle * t
        return np.column_stack([
            np.full_like(t, self.start[0]), np.full_like(t, self.start[1]),
            np.mod(th + math.pi, 2 * math.pi) - math.pi,
        ])


class CubicPiece(NamedTuple):
    """φ on [s0, s1]: φ(s) = c0 + c1 τ + c2 τ² + c3 τ³ with τ = s − s0.

    A named tuple (immutable, compared by value): the φ_m search builds a few per candidate
    law, at a third of a frozen dataclass's cost.
    """

    s0: float
    s1: float
    c0: float
    c1: float
    c2: float
    c3: float


@dataclass(frozen=True)
class TimeLaw:
    """A piecewise-cubic φ: [0, duration] → [0, 1] (C¹, increasing)."""

    pieces: tuple[CubicPiece, ...]

    @property
    def duration(self) -> float:
        """Δs [s]."""
        return self.pieces[-1].s1

    def restricted(self, s_end: float, scale: float) -> TimeLaw:
        """φ/scale on [0, s_end]: the law of a curve cut at φ(s_end) = scale (de Casteljau
        split, §7.1: "a curve can be re-parameterised to stop, change speed or be dropped")."""
        if not 0.0 < s_end <= self.duration + 1e-12:
            raise ValueError(f"cut time {s_end!r} outside (0, {self.duration}]")
        out = []
        for pc in self.pieces:
            if pc.s0 >= s_end:
                break
            out.append(CubicPiece(pc.s0, min(pc.s1, s_end), pc.c0 / scale, pc.c1 / scale,
                                  pc.c2 / scale, pc.c3 / scale))
        return TimeLaw(tuple(out))

    def time_at(self, phi: float) -> float:
        """The time s at which φ(s) = ``phi`` (φ increasing), by bisection."""
        lo, hi = 0.0, self.duration
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.phi_at(mid) < phi:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def phi_at(self, s: float) -> float:
        """φ at one time s: :meth:`evaluate`'s arithmetic on floats (the same value, without
        the array overhead that dominated the 60 steps of :meth:`time_at`)."""
        s = min(max(s, 0.0), self.duration)
        value = 0.0
        last = len(self.pieces) - 1
        for k, pc in enumerate(self.pieces):
            # as in evaluate(), a later piece that also holds s wins
            if s >= pc.s0 and (s < pc.s1 or k == last):
                tau = s - pc.s0
                value = pc.c0 + tau * (pc.c1 + tau * (pc.c2 + tau * pc.c3))
        return float(value)

    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """φ, φ' and φ'' at times s (clipped to [0, Δs])."""
        ss = np.clip(np.asarray(s, dtype=np.float64).reshape(-1), 0.0, self.duration)
        phi = np.zeros_like(ss)
        d1 = np.zeros_like(ss)
        d2 = np.zeros_like(ss)
        for k, pc in enumerate(self.pieces):
            last = k == len(self.pieces) - 1
            sel = (ss >= pc.s0) & ((ss < pc.s1) | last)
            tau = ss[sel] - pc.s0
            phi[sel] = pc.c0 + tau * (pc.c1 + tau * (pc.c2 + tau * pc.c3))
            d1[sel] = pc.c1 + tau * (2.0 * pc.c2 + 3.0 * tau * pc.c3)
            d2[sel] = 2.0 * pc.c2 + 6.0 * tau * pc.c3
        return phi, d1, d2


def _hermite(s0: float, length: float, phi0: float, phi1: float, d0: float,
             d1: float) -> CubicPiece:
    """The cubic with values phi0, phi1 and slopes d0, d1 at both ends of [s0, s0 + length]."""
    h = length
    c2 = (3.0 * (phi1 - phi0) / h - 2.0 * d0 - d1) / h
    c3 = (d0 + d1 - 2.0 * (phi1 - phi0) / h) / (h * h)
    return CubicPiece(s0, s0 + h, phi0, d0, c2, c3)


def _cubic_rate_extremes(phi_i: float, phi_f: float, u: float) -> tuple[float, float]:
    """Largest and smallest φ' of the cubic law whose duration is u (in units of T).

    h(τ) = aτ + (3 − 2a − b)τ² + (a + b − 2)τ³ with a = φ_i u, b = φ_f u, and φ' = h'(τ)/u on
    τ ∈ [0, 1]: the extremes are at the ends or at the vertex of the parabola h'.
    """
    a, b = phi_i * u, phi_f * u
    c1, c2, c3 = a, 2.0 * (3.0 - 2.0 * a - b), 3.0 * (a + b - 2.0)
    # h'(0) and h'(1), written as h'(τ) at τ = 0 and 1 to keep the rounding of the general form
    largest = smallest = c1 + c2 * 0.0 + c3 * 0.0 * 0.0
    at_end = c1 + c2 * 1.0 + c3 * 1.0 * 1.0
    largest, smallest = max(largest, at_end), min(smallest, at_end)
    if abs(c3) > 1e-15:
        v = -c2 / (2.0 * c3)
        if 0.0 < v < 1.0:
            at_vertex = c1 + c2 * v + c3 * v * v
            largest, smallest = max(largest, at_vertex), min(smallest, at_vertex)
    return largest / u, smallest / u


CUBIC_BRACKET = 1e-10
"""Relative half-width of the bracket around the closed-form cubic duration."""

CUBIC_SEPARATION = 1e-11
"""Relative margin by which max φ' must clear φ_m at the bracket ends: far above the rounding
of :func:`_cubic_rate_extremes` (about 1e-13 relative)."""


def _cubic_duration_bracket(phi_i: float, phi_f: float,
                            phi_m: float) -> tuple[float, float, float]:
    """(below, above, min φ' at above): every u <= below has max φ' > φ_m, every u >= above
    has max φ' <= φ_m (−inf / +inf, nan when not established), as computed by
    :func:`_cubic_rate_extremes`.

    For every τ, φ'(τ) = φ_i + 2(3/u − 2φ_i − φ_f)τ + 3(φ_i + φ_f − 2/u)τ² has the derivative
    −6τ(1 − τ)/u² <= 0 in u, so max φ' does not increase with u. The closed form of
    max φ' = φ_m (digest §3.5 a, the root of the printed quadratic, written stably),
    ``u* = 3 / (φ_i + φ_f + φ_m + sqrt((φ_m − φ_i)(φ_m − φ_f)))``, gives the candidates
    u*(1 ∓ ε); each is kept only if the exact evaluation puts it clearly on its side (when
    φ_i = φ_m, max φ' stays at φ_m beyond u*, and the upper side is left open).
    """
    total = phi_i + phi_f + phi_m + math.sqrt(max((phi_m - phi_i) * (phi_m - phi_f), 0.0))
    guess = 3.0 / total if total > 0.0 else math.inf
    if not math.isfinite(guess):
        return -math.inf, math.inf, math.nan
    below, above = guess * (1.0 - CUBIC_BRACKET), guess * (1.0 + CUBIC_BRACKET)
    if not _cubic_rate_extremes(phi_i, phi_f, below)[0] > phi_m * (1.0 + CUBIC_SEPARATION):
        below = -math.inf
    largest, smallest = _cubic_rate_extremes(phi_i, phi_f, above)
    if not largest < phi_m * (1.0 - CUBIC_SEPARATION):
        above, smallest = math.inf, math.nan
    return below, above, smallest


def polynomial_law(phi_i: float, phi_f: float, phi_m: float) -> TimeLaw:
    """One cubic (7.17-7.18): the shortest duration with φ' <= φ_m and φ' >= 0.

    The duration (u = Δs/T) is the upper end of :func:`_cubic_duration_bracket`, 1e-10
    relative above the closed form (digest §3.5 a), where max φ' <= φ_m is checked: within
    the 1e-9 of the bisection it replaces. Where the bracket is not established (an end rate
    at φ_m: max φ' stays at φ_m beyond the closed form), the bisection to 1e-9 relative.

    Raises:
        InfeasibleTimingError: the end rates exceed φ_m or no monotone cubic exists.
    """
    if max(phi_i, phi_f) > phi_m * (1 + 1e-9):
        raise InfeasibleTimingError(f"end rates {phi_i:.4g}, {phi_f:.4g} exceed φ_m = {phi_m:.4g}")
    below, above, smallest = _cubic_duration_bracket(phi_i, phi_f, phi_m)
    if math.isfinite(below) and math.isfinite(above):
        u = above  # the smallest duration lies in [below, above], 2e-10 wide
    else:
        u = _cubic_duration_by_bisection(phi_i, phi_f, phi_m, below)
        smallest = _cubic_rate_extremes(phi_i, phi_f, u)[1]
    if smallest < -1e-9:
        raise InfeasibleTimingError(
            f"the cubic from φ_i = {phi_i:.4g} to φ_f = {phi_f:.4g} under φ_m = {phi_m:.4g} "
            "would move backward"
        )
    return TimeLaw((_hermite(0.0, u, 0.0, 1.0, phi_i, phi_f),))


def _cubic_duration_by_bisection(phi_i: float, phi_f: float, phi_m: float,
                                 below: float) -> float:
    """The smallest u with max φ' <= φ_m to 1e-9 relative (every u <= ``below`` is too fast).

    Raises:
        InfeasibleTimingError: no duration up to 1e9 T reaches the end rates.
    """

    def too_fast(u: float) -> bool:
        return u <= below or _cubic_rate_extremes(phi_i, phi_f, u)[0] > phi_m

    # the smallest u with max φ' <= φ_m; max φ' decreases as u grows
    lo, hi = 1e-9, 1.0
    while too_fast(hi):
        hi *= 2.0
        if hi > 1e9:
            raise InfeasibleTimingError("no cubic reaches the end rates")
    for _ in range(100):
        if hi - lo <= 1e-9 * hi:
            break
        mid = 0.5 * (lo + hi)
        if too_fast(mid):
            lo = mid
        else:
            hi = mid
    return hi


def spline_law(phi_i: float, phi_f: float, phi_m: float, cruise_share: float = 0.0,
               b: float = 0.0) -> TimeLaw:
    """Two (``cruise_share`` = 0) or three cubic pieces with φ' = φ_m, φ'' = 0 at the joins.

    (7.19-7.25): the end pieces are ``φ' = φ_m − A((s_s − s)/L)²`` with lengths L1 = kA1 and
    L3 = kA3, ``A1 = φ_m − (1−b)φ_i − bφ_f``, ``A3 = φ_m − bφ_i − (1−b)φ_f`` (b = 0 gives
    7.20/7.22), a middle cruise of length ``p/(1−p)·(L1 + L3)`` (7.23), and k so that φ
    reaches 1.

    Raises:
        InfeasibleTimingError: end rates above φ_m; ValueError: p ∉ [0, 1) or b ∉ [0, 1].
    """
    if not 0.0 <= cruise_share < 1.0:
        raise ValueError(f"cruise share p must be in [0, 1), got {cruise_share!r}")
    if not 0.0 <= b <= 1.0:
        raise ValueError(f"b must be in [0, 1], got {b!r}")
    if max(phi_i, phi_f) > phi_m * (1 + 1e-9):
        raise InfeasibleTimingError(f"end rates {phi_i:.4g}, {phi_f:.4g} exceed φ_m = {phi_m:.4g}")
    a1 = phi_m - (1.0 - b) * phi_i - b * phi_f
    a3 = phi_m - b * phi_i - (1.0 - b) * phi_f
    ratio = cruise_share / (1.0 - cruise_share)
    if a1 <= 0.0 and a3 <= 0.0:
        # cruising already: a linear φ
        if abs(phi_i - phi_f) > 1e-9 or phi_m <= 0.0:
            raise InfeasibleTimingError("degenerate end rates; use b > 0")
        return TimeLaw((CubicPiece(0.0, 1.0 / phi_m, 0.0, phi_m, 0.0, 0.0),))
    a1, a3 = max(a1, 0.0), max(a3, 0.0)
    # φ increments: piece 1 L1(φ_m − (φ_m − φ_i)/3), cruise φ_m L2, piece 3 L3(φ_m − (φ_m − φ_f)/3)
    inc1 = a1 * (phi_m - (phi_m - phi_i) / 3.0)
    inc3 = a3 * (phi_m - (phi_m - phi_f) / 3.0)
    k = 1.0 / (inc1 + inc3 + phi_m * ratio * (a1 + a3))
    l1, l3 = k * a1, k * a3
    l2 = ratio * (l1 + l3)
    pieces = []
    s, phi = 0.0, 0.0
    if l1 > 0.0:
        # φ' = φ_m − (φ_m − φ_i)((l1 − τ)/l1)²
        c = (phi_m - phi_i) / (l1 * l1)
        pieces.append(CubicPiece(0.0, l1, 0.0, phi_i, c * l1, -c / 3.0))
        phi = l1 * (phi_m - (phi_m - phi_i) / 3.0)
        s = l1
    if l2 > 0.0:
        pieces.append(CubicPiece(s, s + l2, phi, phi_m, 0.0, 0.0))
        phi += phi_m * l2
        s += l2
    if l3 > 0.0:
        c = (phi_m - phi_f) / (l3 * l3)
        pieces.append(CubicPiece(s, s + l3, phi, phi_m, 0.0, -c / 3.0))
        s += l3
    return TimeLaw(tuple(pieces))


@dataclass(frozen=True)
class TimingOptions:
    """How to parameterise (the thesis's modes: approximation × law).

    Attributes:
        law: polynomial, 2-spline or 3-spline.
        cruise_share: p of the 3-spline (7.23).
        degenerate_b: b of (7.24-7.25).
    """

    law: TimingLaw = TimingLaw.SPLINE3
    cruise_share: float = 0.5
    degenerate_b: float = 0.05

    def __post_init__(self) -> None:
        if not 0.0 <= self.cruise_share < 1.0:
            raise ValueError(f"cruise_share must be in [0, 1), got {self.cruise_share!r}")
        if not 0.0 <= self.degenerate_b <= 1.0:
            raise ValueError(f"degenerate_b must be in [0, 1], got {self.degenerate_b!r}")


@dataclass(frozen=True)
class Profile:
    """Sampled execution profile of a timed piece.

    Attributes:
        s: (K,) times from the piece start [s].
        pose: (K, 3) reference configurations.
        v: (K,) signed linear speed [m/s]; w: angular speed [rad/s].
        a: (K,) linear acceleration [m/s²]; alpha: angular acceleration [rad/s²].
    """

    s: FloatArray
    pose: FloatArray
    v: FloatArray
    w: FloatArray
    a: FloatArray
    alpha: FloatArray


@dataclass(frozen=True)
class TimedPiece:
    """A geometry with its time law: what the command stage executes.

    Attributes:
        geometry: the curve or the turn.
        law: φ(s).
        v_start, v_end: linear speeds at both ends [m/s] (unsigned).
        phi_max: the φ_m used.
    """

    geometry: Geometry
    law: TimeLaw
    v_start: float
    v_end: float
    phi_max: float
    label: str = field(default="")

    @property
    def duration(self) -> float:
        """Execution time [s]."""
        return self.law.duration

    def sample(self, s: ArrayLike) -> Profile:
        """Reference pose, speeds and accelerations at times s from the start."""
        ss = np.clip(np.asarray(s, dtype=np.float64).reshape(-1), 0.0, self.duration)
        phi, d1, d2 = self.law.evaluate(ss)
        lin, turn, dlin, dturn = self.geometry.rates(phi)
        sign = float(self.geometry.direction) if self.geometry.direction != 0 else 0.0
        v = sign * lin * d1
        w = turn * d1
        a = sign * (dlin * d1 * d1 + lin * d2)
        alpha = dturn * d1 * d1 + turn * d2
        return Profile(ss, self.geometry.pose(phi), v, w, a, alpha)

    def profile(self, count: int = SAMPLES) -> Profile:
        """The whole profile, ``count`` samples."""
        return self.sample(np.linspace(0.0, self.duration, count))


def _law(options: TimingOptions, phi_i: float, phi_f: float, phi_m: float) -> TimeLaw:
    if options.law is TimingLaw.POLYNOMIAL:
        return polynomial_law(phi_i, phi_f, phi_m)
    share = options.cruise_share if options.law is TimingLaw.SPLINE3 else 0.0
    return spline_law(phi_i, phi_f, phi_m, share, options.degenerate_b)


_PADDING_PIECE = (math.inf, 0.0, 0.0, 0.0, 0.0)
"""s0, c0..c3 of a piece that no sample selects (it starts at +inf)."""


def _packed_laws(laws: Sequence[TimeLaw]) -> Optional[tuple[FloatArray, FloatArray, int]]:
    """(coefficients, durations, width): s0, c0..c3 of each law's pieces, (M·width, 5) with
    the shorter laws padded by pieces that start at +inf, and the durations (M,); None when a
    law's pieces do not follow each other from s = 0 (the batched evaluations need that)."""
    width = max(len(law.pieces) for law in laws)
    flat: list[float] = []
    durations: list[float] = []
    for law in laws:
        pieces = law.pieces
        for k, pc in enumerate(pieces):
            if pc.s0 != (pieces[k - 1].s1 if k else 0.0):
                return None
            flat += (pc.s0, pc.c0, pc.c1, pc.c2, pc.c3)
        flat += _PADDING_PIECE * (width - len(pieces))
        durations.append(pieces[-1].s1)
    return np.array(flat).reshape(len(laws) * width, 5), np.array(durations), width


def _evaluate_laws(laws: Sequence[TimeLaw], count: int,
                   stride: int = 1) -> tuple[FloatArray, ...]:
    """φ, φ', φ'' (M, K) of M laws, each at ``linspace(0, duration, count)[::stride]``
    (``stride`` must divide count − 1, so the last sample is kept).

    Row by row the same samples and the same arithmetic as :meth:`TimeLaw.evaluate` (hence
    the same values), in one pass of array operations instead of one per law and piece. The
    laws built by this module have pieces that follow each other from s = 0 (each starts
    where the previous one ends), so a sample belongs to the last piece starting at or before
    it; a law of another shape is evaluated on its own.
    """
    packed = _packed_laws(laws)
    if packed is None:
        return _evaluate_laws_one_by_one(laws, count, stride)
    coefficients, durations, width = packed
    # np.linspace(0, duration, count) row by row (its arithmetic: k·(duration/(count − 1)),
    # the last sample set to the duration); every sample lies in [0, duration], so the
    # clipping of evaluate() changes nothing
    s = np.arange(0, count, stride, dtype=np.float64) * (durations / (count - 1))[:, None]
    s[:, -1] = durations
    if width == 1:
        # one piece per law (the cubic): its coefficients broadcast along the row
        s0, c0, c1, c2, c3 = (column[:, None] for column in coefficients.T)
    else:
        index = np.arange(0, len(laws) * width, width)[:, None] + (
            s >= coefficients[1::width, 0, None])
        for k in range(2, width):
            index += s >= coefficients[k::width, 0, None]
        # np.take: much faster than fancy indexing; by quantity, so each is contiguous
        s0, c0, c1, c2, c3 = np.take(coefficients.T, index, axis=1)
    tau = s - s0
    twice_c2 = 2.0 * c2
    phi = c0 + tau * (c1 + tau * (c2 + tau * c3))
    d1 = c1 + tau * (twice_c2 + 3.0 * tau * c3)
    d2 = twice_c2 + 6.0 * tau * c3
    return phi, d1, d2


def _evaluate_laws_one_by_one(laws: Sequence[TimeLaw], count: int,
                              stride: int = 1) -> tuple[FloatArray, ...]:
    values = [law.evaluate(np.linspace(0.0, law.duration, count)[::stride]) for law in laws]
    phi, d1, d2 = (np.array([v[k] for v in values]) for k in range(3))
    return phi, d1, d2


@dataclass(frozen=True)
class RateInterpolation:
    """The rate table laid out for :func:`interpolate_rates`.

    Attributes:
        rows: (9, TABLE_SIZE + 1): per column a node t_j, the four rates there and the four
            slopes to the next node; column 0 (φ < 0) and the last one (φ >= 1) are the end
            values with zero slopes, columns 1..TABLE_SIZE − 1 the grid intervals (stored
            by quantity so that each one gathered is a contiguous array).
        values: (4, TABLE_SIZE) the rates at the nodes (for the np.interp fallback).
        t: (TABLE_SIZE,) the nodes.
    """

    rows: FloatArray
    values: FloatArray
    t: FloatArray

    @classmethod
    def of(cls, table: tuple[FloatArray, ...]) -> RateInterpolation:
        """From ``(t, |dP/dt|, dθ/dt, d|dP/dt|/dt, d²θ/dt²)`` on the uniform grid."""
        t = table[0]
        values = np.array(table[1:])
        rows = np.zeros((9, TABLE_SIZE + 1))
        rows[0, 1:] = t
        rows[1:5, 1:] = values
        rows[:5, 0] = rows[:5, 1]  # below the grid: the first node's values, zero slope
        # np.interp's slopes: (y[j+1] − y[j]) / (x[j+1] − x[j]); the last column keeps the
        # last node's values with zero slope
        rows[5:, 1:-1] = (values[:, 1:] - values[:, :-1]) / (t[1:] - t[:-1])
        return cls(rows, values, t)


def interpolate_rates(table: RateInterpolation, phi: FloatArray) -> FloatArray:
    """``np.interp(phi, t, rate)`` of the four rates at once (4, ...), the same values.

    The grid is ``linspace(0, 1, TABLE_SIZE)`` with TABLE_SIZE − 1 a power of two, so its
    nodes are exact binary fractions and the interval of φ is ``floor(φ (TABLE_SIZE − 1))``
    (np.interp finds it by binary search); inside it, np.interp's formula
    ``slope·(φ − t_j) + y_j``; before the first node and from the last one on, the end values
    (rows of zero slope), as np.interp does.
    """
    intervals = TABLE_SIZE - 1
    row_index = np.clip(np.floor(phi * intervals) + 1.0, 0, intervals + 1).astype(np.intp)
    rows = np.take(table.rows, row_index, axis=1)  # (9, ...)
    out = rows[5:] * (phi - rows[0]) + rows[1:5]
    if np.isnan(out).any():  # np.interp retries from the right node; not worth copying
        out = np.stack([np.interp(phi, table.t, table.values[k]) for k in range(4)])
    return out


def _limit_ratios(geometry: Geometry, laws: Sequence[TimeLaw], limits: LimitsLike,
                  stride: int = 1) -> tuple[FloatArray, FloatArray]:
    """(peaks, bounds): the sampled peaks |v|, |ω|, |a|, |α| (4, M) of each law's profile on
    ``geometry`` and the four limits (4, 1).

    v = |B'|φ', ω = Ω φ', a = d|B'|/dt φ'² + |B'|φ'' and α = dΩ/dt φ'² + Ω φ'' (Ω = κ|B'|),
    with the rates interpolated from the table; all laws at once (one array pass).
    """
    bounds = np.array([[limits.v_max], [limits.w_max], [limits.a_max], [limits.alpha_max]])
    packed = _packed_laws(laws)
    if packed is not None:
        coefficients, durations, width = packed
        peaks = np.empty((4, len(laws)))
        if _profile_peaks(coefficients, durations, width, SAMPLES, stride,
                          geometry.rate_interpolation.rows, peaks):
            return peaks, bounds
    return _limit_peaks_numpy(geometry, laws, stride), bounds


def _limit_peaks_numpy(geometry: Geometry, laws: Sequence[TimeLaw],
                       stride: int = 1) -> FloatArray:
    """:func:`_limit_ratios`' peaks by array operations (the reference of
    :func:`_profile_peaks`, and its fallback)."""
    phi, d1, d2 = _evaluate_laws(laws, SAMPLES, stride)
    rates = interpolate_rates(geometry.rate_interpolation, phi)  # |B'|, Ω, d|B'|/dt, dΩ/dt
    moving = rates[:2]
    profile = np.empty(rates.shape)
    np.multiply(moving, d1, out=profile[:2])  # v, ω
    np.multiply(rates[2:], d1 * d1, out=profile[2:])
    profile[2:] += moving * d2  # a, α
    return np.asarray(np.abs(profile).max(axis=2))  # (4, M)


@njit(cache=True)
def _profile_peaks(coefficients: FloatArray, durations: FloatArray, width: int, count: int,
                   stride: int, rows: FloatArray, peaks: FloatArray) -> bool:
    """Fills ``peaks`` (4, M) with :func:`_limit_peaks_numpy`'s values, sample by sample in
    one compiled loop; False (``peaks`` unfinished) where a value is NaN, which the array
    path handles.

    Why compiled: a batch is ~50 array operations on a few thousand values, whose per-call
    cost, not the arithmetic, made 60-90 us of each batch. The same operations in the same
    order as the array path (:func:`_evaluate_laws`, :func:`interpolate_rates`, the profile
    of :func:`_limit_peaks_numpy`), no fastmath: the same values, bit for bit (tested).
    """
    intervals = rows.shape[1] - 2  # TABLE_SIZE − 1
    samples = (count - 1) // stride + 1
    for m in range(durations.shape[0]):
        duration = durations[m]
        step = duration / (count - 1)
        v_peak = w_peak = a_peak = alpha_peak = 0.0
        for j in range(samples):
            s = duration if j == samples - 1 else float(j * stride) * step
            index = m * width
            for k in range(1, width):
                if s >= coefficients[m * width + k, 0]:
                    index += 1
            c0, c1, c2, c3 = (coefficients[index, 1], coefficients[index, 2],
                              coefficients[index, 3], coefficients[index, 4])
            tau = s - coefficients[index, 0]
            twice_c2 = 2.0 * c2
            phi = c0 + tau * (c1 + tau * (c2 + tau * c3))
            d1 = c1 + tau * (twice_c2 + 3.0 * tau * c3)
            d2 = twice_c2 + 6.0 * tau * c3
            if math.isnan(phi):
                return False
            position = min(max(np.floor(phi * intervals) + 1.0, 0.0), intervals + 1.0)
            column = int(position)
            offset = phi - rows[0, column]
            speed = rows[5, column] * offset + rows[1, column]
            turn = rows[6, column] * offset + rows[2, column]
            dspeed = rows[7, column] * offset + rows[3, column]
            dturn = rows[8, column] * offset + rows[4, column]
            square = d1 * d1
            v = abs(speed * d1)
            w = abs(turn * d1)
            a = abs(dspeed * square + speed * d2)
            alpha = abs(dturn * square + turn * d2)
            if math.isnan(v) or math.isnan(w) or math.isnan(a) or math.isnan(alpha):
                return False
            v_peak = max(v_peak, v)
            w_peak = max(w_peak, w)
            a_peak = max(a_peak, a)
            alpha_peak = max(alpha_peak, alpha)
        peaks[0, m] = v_peak
        peaks[1, m] = w_peak
        peaks[2, m] = a_peak
        peaks[3, m] = alpha_peak
    return True


LIMIT_CHECK_SLACK = 1e-6
"""Relative slack of the limit checks of the φ_m search."""

BRAKING_SCREEN_MARGIN = 1.01
"""The speed change a piece is refused for before the search, relative to what a_max allows
over its length bound: above the checks' slack and what the acceleration of a smooth law can
exceed its sampled peak by."""


def _laws_within(geometry: Geometry, laws: Sequence[TimeLaw], limits: LimitsLike,
                 slack: float = LIMIT_CHECK_SLACK, stride: int = 1) -> FloatArray:
    """For each law, whether its sampled profile on ``geometry`` respects the four limits
    (each peak of :func:`_limit_ratios` within its bound, ``slack`` relative)."""
    peaks, bounds = _limit_ratios(geometry, laws, limits, stride)
    return np.asarray((peaks <= bounds * (1 + slack)).all(axis=0))


def _laws_within_and_load(geometry: Geometry, laws: Sequence[TimeLaw], limits: LimitsLike,
                          stride: int = 1) -> tuple[list[bool], list[float]]:
    """:func:`_laws_within`'s verdicts, and per law its *load*: the largest of |v|/v_m,
    |ω|/ω_m, sqrt(|a|/a_m), sqrt(|α|/α_m).

    The load steers the φ_m search (the verdicts alone decide feasibility). From rest to
    rest the laws of §7.2 are one shape scaled in time, φ(s) = Ψ(φ_m s), so v, ω grow as φ_m
    and a, α as φ_m² at the same curve points: the load is then exactly proportional to φ_m,
    and otherwise close to it, which is what the secant steps of :meth:`_LawSearch.refine`
    rely on for speed (not for correctness).
    """
    peaks, bounds = _limit_ratios(geometry, laws, limits, stride)
    verdicts = np.asarray((peaks <= bounds * (1 + LIMIT_CHECK_SLACK)).all(axis=0), dtype=bool)
    ratios = peaks / bounds
    np.sqrt(ratios[2:], out=ratios[2:])
    return verdicts.tolist(), ratios.max(axis=0).tolist()


SCAN_FRACTIONS = np.linspace(0.05, 1.0, 20)
"""Where :func:`parameterize` looks for a first feasible φ_m between the floor and the cap."""

PRESCREEN_STRIDE = 8
"""Every 8th sample (21 of the 161, both ends included) for the prescreen of a scan."""

INNER_FRACTIONS = (0.5, 0.75, 0.9)
"""Where the first batch also looks between the floor and the cap when an end speed is not
zero (the refined rate's quartiles there, on the bench's pieces, are 0.46, 0.63, 0.81)."""

REFINE_BATCHES = 40
"""At most this many batches of the φ_m refinement (the bracket halves at least every other
batch)."""

CLUSTER_OFFSETS = (-1.35, -0.45, 0.45, 1.35)
"""Candidates around a predicted root, in units of RATE_TOLERANCE·φ: 0.9 apart, so that two
neighbours astride the root end the search; they catch a prediction off by up to 1.35."""

CLUSTER_WINGS = (-0.02, 0.02)
"""Two more candidates at ±2 % of the prediction: a missed cluster still shrinks the
bracket around it, and the next secant step works on close points."""

EXACT_CLUSTER_OFFSETS = (-0.45, 0.45)
"""The first batch's candidates from rest to rest, where the load is proportional to φ_m and
the prediction from the cap exact: the two neighbours astride it."""


@dataclass
class _Probe:
    """One checked candidate rate: its law if feasible (else None) and its load."""

    phi_m: float
    law: Optional[TimeLaw]
    load: Optional[float]


class _LawSearch:
    """The candidate laws of one :func:`parameterize` call, checked in batches."""

    def __init__(self, geometry: Geometry, limits: LimitsLike, options: TimingOptions,
                 phi_i: float, phi_f: float, phi_cap: float) -> None:
        self.geometry = geometry
        self.limits = limits
        self.options = options
        self.phi_i = phi_i
        self.phi_f = phi_f
        self.phi_cap = phi_cap

    def law(self, phi_m: float) -> Optional[TimeLaw]:
        """The law for ``phi_m``, None when the law cannot meet the end rates."""
        try:
            return _law(self.options, self.phi_i, self.phi_f, phi_m)
        except InfeasibleTimingError:
            return None

    def probe(self, phi_ms: Sequence[float], laws: Optional[Sequence[Optional[TimeLaw]]] = None,
              prescreen: bool = False) -> list[_Probe]:
        """Each candidate checked: its law kept when it exists and respects the limits.

        ``prescreen``: for laws expected to fail, check every ``PRESCREEN_STRIDE``-th sample
        first and the full profile only for those that pass (the same verdicts: a violation
        among those samples is one among all); the load is then that of the samples checked
        last.
        """
        if laws is None:
            laws = [self.law(phi_m) for phi_m in phi_ms]
        probes = [_Probe(phi_m, None, None) for phi_m in phi_ms]
        pending = [k for k, law in enumerate(laws) if law is not None]
        for stride in (PRESCREEN_STRIDE, 1) if prescreen else (1,):
            if not pending:
                break
            batch = [law for k in pending if (law := laws[k]) is not None]
            verdicts, loads = _laws_within_and_load(self.geometry, batch, self.limits, stride)
            for k, load in zip(pending, loads, strict=True):
                probes[k].load = load
            pending = [k for k, ok in zip(pending, verdicts, strict=True) if ok]
        for k in pending:
            probes[k].law = laws[k]
        return probes

    def first_feasible(self, phi_ms: Sequence[float],
                       prescreen: bool = False) -> Optional[_Probe]:
        """The first candidate (in order) that is feasible."""
        for probe in self.probe(phi_ms, prescreen=prescreen):
            if probe.law is not None:
                return probe
        return None

    def refine(self, probes: Sequence[_Probe], proportional: bool = False) -> Optional[_Probe]:
        """The largest feasible φ_m found above the checked ``probes``, to the bisection's
        guarantee: on return some infeasible rate lies within ``RATE_TOLERANCE`` above it
        (hi − lo <= RATE_TOLERANCE·hi, hi infeasible or the cap). None if no probe is
        feasible.

        The bracket is the largest feasible candidate and the next one checked above it (the
        greatest must be infeasible). Then bracketing regula falsi on ``load − 1`` in
        batches: each batch holds a cluster around the predicted root
        (:data:`CLUSTER_OFFSETS`, which usually ends the search) and two wings; after a batch
        that did not halve the bracket, the midpoint too (so that it halves at least every
        other batch). ``proportional``: the load is proportional to φ_m (from rest to rest),
        the first prediction exact, and the first batch only its two neighbours.
        """
        known = sorted(probes, key=lambda probe: probe.phi_m)
        bracket = _feasibility_change(known)
        if bracket is None:
            return None
        lo, hi = bracket
        halved = True
        for batch_index in range(REFINE_BATCHES):
            width = hi.phi_m - lo.phi_m
            if width <= RATE_TOLERANCE * hi.phi_m:
                break
            guess = _predicted_root(lo, hi, known)
            spacing = RATE_TOLERANCE * guess
            if batch_index == 0 and proportional:
                candidates = {guess + offset * spacing for offset in EXACT_CLUSTER_OFFSETS}
            else:
                candidates = {guess + offset * spacing for offset in CLUSTER_OFFSETS}
                candidates.update(guess * (1.0 + wing) for wing in CLUSTER_WINGS)
            if not halved:
                # the prediction is off: a bisection step as well (as Brent's method does)
                candidates.add(0.5 * (lo.phi_m + hi.phi_m))
            inside = sorted(c for c in candidates if lo.phi_m < c < hi.phi_m)
            batch = self.probe(inside)
            known += batch
            bracket = _feasibility_change([lo, *batch, hi])
            assert bracket is not None  # lo is feasible
            lo, hi = bracket
            halved = hi.phi_m - lo.phi_m <= 0.5 * width
        return lo


def _feasibility_change(ordered: Sequence[_Probe]) -> Optional[tuple[_Probe, _Probe]]:
    """The last feasible probe of ``ordered`` (by φ_m, the last one infeasible) and the one
    after it, None if none is feasible."""
    for k in range(len(ordered) - 2, -1, -1):
        if ordered[k].law is not None:
            return ordered[k], ordered[k + 1]
    return None


def _predicted_root(lo: _Probe, hi: _Probe, known: Sequence[_Probe]) -> float:
    """Where the load reaches 1 in (lo, hi): inverse quadratic interpolation through the three
    known loads nearest 1 (as in Brent's method) when it falls inside the bracket, else the
    chord between lo and hi, else the load taken proportional to φ_m (from rest exact), else
    the midpoint."""
    x0, x1 = lo.phi_m, hi.phi_m
    points = sorted(((probe.load, probe.phi_m) for probe in known if probe.load is not None),
                    key=lambda point: abs(point[0] - 1.0))[:3]
    if len(points) == 3:
        (fa, a), (fb, b), (fc, c) = points
        if len({fa, fb, fc}) == 3:  # distinct loads
            guess = (a * (1.0 - fb) * (1.0 - fc) / ((fa - fb) * (fa - fc))
                     + b * (1.0 - fa) * (1.0 - fc) / ((fb - fa) * (fb - fc))
                     + c * (1.0 - fa) * (1.0 - fb) / ((fc - fa) * (fc - fb)))
            if x0 < guess < x1:
                return guess
    if lo.load is not None and hi.load is not None and hi.load > lo.load:
        guess = x0 + (1.0 - lo.load) * (x1 - x0) / (hi.load - lo.load)
    elif hi.load is not None and hi.load > 0.0:
        guess = x1 / hi.load
    elif lo.load is not None and lo.load > 0.0:
        guess = x0 / lo.load
    else:
        guess = 0.5 * (x0 + x1)
    return min(max(guess, x0), x1)


def parameterize(
    geometry: Geometry,
    v_start: float,
    v_end: float,
    limits: LimitsLike,
    options: Optional[TimingOptions] = None,
) -> TimedPiece:
    """The fastest law of the chosen kind from ``v_start`` to ``v_end`` within the limits.

    φ_m is the largest rate the convex-hull bounds allow (v_m, ω_m, §7.2) when that law meets
    the acceleration limits; otherwise the first feasible rate of a scan upwards from the end
    rates, refined by bisection toward the cap.

    Raises:
        ValueError: negative or non-finite end speeds.
        InfeasibleTimingError: the end speeds cannot be met on this piece within the limits.
    """
    opts = options if options is not None else TimingOptions()
    for name, v in (("v_start", v_start), ("v_end", v_end)):
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
    # the controller asks the same question several times per step (max_end_speed's last
    # probe, then the timing at that speed; entry_cap's startability, then its end speed):
    # the answer depends only on these, so each geometry keeps it
    key = (v_start, v_end, limits.v_max, limits.w_max, limits.a_max, limits.alpha_max, opts)
    known = geometry.timing_memo.get(key)
    if known is None:
        try:
            known = _parameterize(geometry, v_start, v_end, limits, opts)
        except InfeasibleTimingError as error:
            known = str(error)
        geometry.timing_memo[key] = known
    if isinstance(known, str):
        raise InfeasibleTimingError(known)
    return known


def _parameterize(geometry: Geometry, v_start: float, v_end: float, limits: LimitsLike,
                  opts: TimingOptions, screen_braking: bool = True) -> TimedPiece:
    """:func:`parameterize` once its arguments are checked (``screen_braking`` False: no
    refusal before the search, for the tests of that screen)."""
    if geometry.direction == 0:
        if v_start > 0.0 or v_end > 0.0:
            raise InfeasibleTimingError("a turn on the spot starts and ends at rest")
        phi_i = phi_f = 0.0
    else:
        lin_start, lin_end = geometry.end_linear_rates
        phi_i = v_start / max(lin_start, 1e-12)
        phi_f = v_end / max(lin_end, 1e-12)
    caps = []
    if geometry.linear_rate_bound() > 0.0:
        caps.append(limits.v_max / geometry.linear_rate_bound())
    if geometry.angular_rate_bound() > 1e-12:
        caps.append(limits.w_max / geometry.angular_rate_bound())
    if not caps:
        raise InfeasibleTimingError("the piece neither moves nor turns")
    phi_cap = min(caps)
    if screen_braking:
        # a necessary condition, before any law is built: the linear speed goes from v_start
        # to v_end within the piece's length, at most max |dP/dt| (t runs over [0, 1]), at
        # |a| <= a_max: |v_end² - v_start²| <= 2 a_max L. The margin covers the search's
        # slack and the acceleration between its samples; a refusal here is one the search
        # would make after trying its whole scan (bench_band: 4 ms of a 0.25 ms piece)
        needed = abs(v_end * v_end - v_start * v_start) / (2.0 * limits.a_max)
        length_bound = geometry.linear_rate_bound()
        if needed > BRAKING_SCREEN_MARGIN * length_bound:
            raise InfeasibleTimingError(
                f"from {v_start:.3g} to {v_end:.3g} m/s takes {needed:.3g} m at a_max, the "
                f"piece is at most {length_bound:.3g} m long")
    floor = max(phi_i, phi_f)
    if floor > phi_cap * (1 + 1e-9):
        raise InfeasibleTimingError(
            f"end speeds {v_start:.3g}, {v_end:.3g} m/s exceed what the piece allows "
            f"(φ_m = {phi_cap:.4g})"
        )
    search = _LawSearch(geometry, limits, opts, phi_i, phi_f, phi_cap)
    lo, hi = floor, phi_cap
    # the fastest law; failing that the slowest; failing that a scan upwards (slower is not
    # always easier: the end rates must still be met)
    slowest = max(lo, 1e-9)
    scan = [lo + frac * (hi - lo) for frac in SCAN_FRACTIONS.tolist()]  # floats: faster laws
    slowest_law = search.law(slowest)
    # the fastest fails most of the time: the next candidate shares its batch (from rest, the
    # cubic has no law at φ_m = 1e-9; then the next is the scan's first)
    scan_checked = 1 if slowest_law is None else 0
    # when moving at an end, rates inside the bracket join the batch: their loads locate the
    # root well enough for one more batch to end the search (from rest the load is
    # proportional to φ_m, and the cap's alone locates it)
    inner = [lo + frac * (hi - lo) for frac in INNER_FRACTIONS] if floor > 0.0 else []
    head = search.probe([phi_cap, slowest, *scan[:scan_checked], *inner],
                        [search.law(phi_cap), slowest_law,
                         *(search.law(phi_m) for phi_m in (*scan[:scan_checked], *inner))])
    fastest = head[0]
    if fastest.law is not None:
        return TimedPiece(geometry, fastest.law, v_start, v_end, phi_cap)
    if head[1].law is not None:
        probes = [fastest, head[1], *head[2 + scan_checked:]]
    elif scan_checked and head[2].law is not None:
        probes = [fastest, *head[2:]]
    else:
        # the rest of the scan, which then mostly fails throughout: screened on a subset
        first = search.first_feasible(scan[scan_checked:], prescreen=True)
        probes = [fastest] if first is None else [fastest, first]
    found = search.refine(probes, proportional=floor == 0.0)
    if found is None or found.law is None:
        raise InfeasibleTimingError(
            f"no {opts.law.value} law meets the limits from {v_start:.3g} to "
            f"{v_end:.3g} m/s on this piece"
        )
    return TimedPiece(geometry, found.law, v_start, v_end, found.phi_m)


def max_end_speed(
    geometry: Geometry,
    v_start: float,
    limits: LimitsLike,
    options: Optional[TimingOptions] = None,
    cap: float = math.inf,
) -> float:
    """The largest end speed <= ``cap`` reachable on this piece from ``v_start`` (0 if none).

    Used to choose a piece's final speed (§7.3: "the largest speed that the parameterisation
    allows").
    """
    top = min(cap, limits.v_max)
    if geometry.direction == 0 or top <= 0.0:
        return 0.0

    def ok(v: float) -> bool:
        try:
            parameterize(geometry, v_start, v, limits, options)
        except InfeasibleTimingError:
            return False
        return True

    if ok(top):
        return top
    # the feasible end speeds form an interval that may be narrow around v_start (a short
    # piece can hardly change speed): try v_start and its neighbourhood as well
    grid = np.unique(np.concatenate([
        np.linspace(0.0, top, 5),
        np.clip(v_start * np.array([0.5, 0.8, 1.0, 1.25, 1.6, 2.0]), 0.0, top),
    ]))
    feasible = [float(v) for v in grid if ok(float(v))]
    if not feasible:
        return 0.0
    lo = float(max(feasible))
    hi = float(min([v for v in grid if v > lo], default=top))
    while hi - lo > RATE_TOLERANCE * top:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


__all__ = [
    "RATE_TOLERANCE",
    "SAMPLES",
    "TABLE_SIZE",
    "CubicPiece",
    "CurveGeometry",
    "Geometry",
    "InfeasibleTimingError",
    "Profile",
    "TimeLaw",
    "TimedPiece",
    "TimingLaw",
    "TimingOptions",
    "TurnGeometry",
    "max_end_speed",
    "parameterize",
    "polynomial_law",
    "spline_law",
]
