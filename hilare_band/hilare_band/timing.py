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

The acceleration bounds are "similar" in the thesis (no formula): here φ_m is lowered by
bisection until the sampled linear and angular accelerations ``a = d|BP'|/dt φ'² + |BP'| φ''``,
``α = dΩ/dt φ'² + Ω φ''`` (Ω = κ|BP'|) respect a_m and α_m.

Turns on the spot (zero turning radius) use the same laws on the heading (rate |Δθ|, limits
ω_m, α_m).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Optional, Protocol

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray
from hilare.models.kinematics import LimitsLike
from hilare_band.bezier import CurvePiece

SAMPLES = 161
"""Samples of a profile when checking the limits."""

TABLE_SIZE = 257
"""Grid of the rate tables used by the limit checks (linear interpolation in t)."""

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


def _table(geometry: Geometry) -> tuple[FloatArray, ...]:
    t = np.linspace(0.0, 1.0, TABLE_SIZE)
    return (t, *geometry.rates(t))


@dataclass(frozen=True)
class CurveGeometry:
    """A Bézier piece: the reference point moves along the curve."""

    piece: CurvePiece

    @property
    def direction(self) -> int:
        """The piece's sense of motion."""
        return self.piece.direction

    def rates(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """|B'|, the turning rate κ|B'| and their t-derivatives."""
        c = self.piece.curve
        d1, d2, d3 = c.derivative(t, 1), c.derivative(t, 2), c.derivative(t, 3)
        speed = np.maximum(np.linalg.norm(d1, axis=1), 1e-12)
        cross12 = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        cross13 = d1[:, 0] * d3[:, 1] - d1[:, 1] * d3[:, 0]
        dot12 = np.sum(d1 * d2, axis=1)
        turn = cross12 / speed**2  # dθ/dt = κ|B'|
        dspeed = dot12 / speed
        dturn = cross13 / speed**2 - 2.0 * cross12 * dot12 / speed**4
        return speed, turn, dspeed, dturn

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
        """Rates on the grid (computed once)."""
        return _table(self)

    @cached_property
    def _bounds(self) -> tuple[float, float]:
        return self.piece.curve.speed_bound(), float(np.max(np.abs(self.rate_table[2])))


@dataclass(frozen=True)
class TurnGeometry:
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

    def pose(self, t: FloatArray) -> FloatArray:
        """The fixed point with the heading turning linearly in t."""
        th = self.start[2] + self.angle * t
        return np.column_stack([
            np.full_like(t, self.start[0]), np.full_like(t, self.start[1]),
            np.mod(th + math.pi, 2 * math.pi) - math.pi,
        ])


@dataclass(frozen=True)
class CubicPiece:
    """φ on [s0, s1]: φ(s) = c0 + c1 τ + c2 τ² + c3 τ³ with τ = s − s0."""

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
            if float(self.evaluate(np.array([mid]))[0][0]) < phi:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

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


def polynomial_law(phi_i: float, phi_f: float, phi_m: float) -> TimeLaw:
    """One cubic (7.17-7.18): the shortest duration with φ' <= φ_m and φ' >= 0.

    Raises:
        InfeasibleTimingError: the end rates exceed φ_m or no monotone cubic exists.
    """
    if max(phi_i, phi_f) > phi_m * (1 + 1e-9):
        raise InfeasibleTimingError(f"end rates {phi_i:.4g}, {phi_f:.4g} exceed φ_m = {phi_m:.4g}")

    def extremes(u: float) -> tuple[float, float]:
        # h(τ) = aτ + (3 − 2a − b)τ² + (a + b − 2)τ³, φ' = h'(τ)/u, τ ∈ [0, 1]
        a, b = phi_i * u, phi_f * u
        c1, c2, c3 = a, 2.0 * (3.0 - 2.0 * a - b), 3.0 * (a + b - 2.0)
        taus = [0.0, 1.0]
        if abs(c3) > 1e-15:
            v = -c2 / (2.0 * c3)
            if 0.0 < v < 1.0:
                taus.append(v)
        vals = [c1 + c2 * t + c3 * t * t for t in taus]
        return max(vals) / u, min(vals) / u

    # the smallest u (duration/T) with max φ' <= φ_m; max φ' decreases as u grows
    lo, hi = 1e-9, 1.0
    while extremes(hi)[0] > phi_m:
        hi *= 2.0
        if hi > 1e9:
            raise InfeasibleTimingError("no cubic reaches the end rates")
    for _ in range(100):
        if hi - lo <= 1e-9 * hi:
            break
        mid = 0.5 * (lo + hi)
        if extremes(mid)[0] > phi_m:
            lo = mid
        else:
            hi = mid
    u = hi
    if extremes(u)[1] < -1e-9:
        raise InfeasibleTimingError(
            f"the cubic from φ_i = {phi_i:.4g} to φ_f = {phi_f:.4g} under φ_m = {phi_m:.4g} "
            "would move backward"
        )
    return TimeLaw((_hermite(0.0, u, 0.0, 1.0, phi_i, phi_f),))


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


def _within(piece: TimedPiece, limits: LimitsLike, slack: float = 1e-6) -> bool:
    """The sampled profile respects the four limits (rates interpolated from the table)."""
    phi, d1, d2 = piece.law.evaluate(np.linspace(0.0, piece.duration, SAMPLES))
    t, lin_t, turn_t, dlin_t, dturn_t = piece.geometry.rate_table
    lin = np.interp(phi, t, lin_t)
    turn = np.interp(phi, t, turn_t)
    sq = d1 * d1
    a = np.interp(phi, t, dlin_t) * sq + lin * d2
    alpha = np.interp(phi, t, dturn_t) * sq + turn * d2
    return bool(
        np.max(np.abs(lin * d1)) <= limits.v_max * (1 + slack)
        and np.max(np.abs(turn * d1)) <= limits.w_max * (1 + slack)
        and np.max(np.abs(a)) <= limits.a_max * (1 + slack)
        and np.max(np.abs(alpha)) <= limits.alpha_max * (1 + slack)
    )


def parameterize(
    geometry: Geometry,
    v_start: float,
    v_end: float,
    limits: LimitsLike,
    options: Optional[TimingOptions] = None,
) -> TimedPiece:
    """The fastest law of the chosen kind from ``v_start`` to ``v_end`` within the limits.

    Raises:
        ValueError: negative or non-finite end speeds.
        InfeasibleTimingError: the end speeds cannot be met on this piece within the limits.
    """
    opts = options if options is not None else TimingOptions()
    for name, v in (("v_start", v_start), ("v_end", v_end)):
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
    zero_one = np.array([0.0, 1.0])
    lin, _, _, _ = geometry.rates(zero_one)
    if geometry.direction == 0:
        if v_start > 0.0 or v_end > 0.0:
            raise InfeasibleTimingError("a turn on the spot starts and ends at rest")
        phi_i = phi_f = 0.0
    else:
        phi_i = v_start / max(float(lin[0]), 1e-12)
        phi_f = v_end / max(float(lin[1]), 1e-12)
    caps = []
    if geometry.linear_rate_bound() > 0.0:
        caps.append(limits.v_max / geometry.linear_rate_bound())
    if geometry.angular_rate_bound() > 1e-12:
        caps.append(limits.w_max / geometry.angular_rate_bound())
    if not caps:
        raise InfeasibleTimingError("the piece neither moves nor turns")
    phi_cap = min(caps)
    floor = max(phi_i, phi_f)
    if floor > phi_cap * (1 + 1e-9):
        raise InfeasibleTimingError(
            f"end speeds {v_start:.3g}, {v_end:.3g} m/s exceed what the piece allows "
            f"(φ_m = {phi_cap:.4g})"
        )

    def timed(phi_m: float) -> Optional[TimedPiece]:
        try:
            law = _law(opts, phi_i, phi_f, phi_m)
        except InfeasibleTimingError:
            return None
        return TimedPiece(geometry, law, v_start, v_end, phi_m)

    best = timed(phi_cap)
    if best is not None and _within(best, limits):
        return best
    lo, hi = floor, phi_cap
    found: Optional[TimedPiece] = None
    low_piece = timed(max(lo, 1e-9))
    if low_piece is not None and _within(low_piece, limits):
        found = low_piece
    else:
        # slower is not always easier (the end rates must still be met): scan upwards
        for frac in np.linspace(0.05, 1.0, 20):
            cand = timed(lo + frac * (hi - lo))
            if cand is not None and _within(cand, limits):
                found = cand
                lo = lo + frac * (hi - lo)
                break
        if found is None:
            raise InfeasibleTimingError(
                f"no {opts.law.value} law meets the limits from {v_start:.3g} to "
                f"{v_end:.3g} m/s on this piece"
            )
    lo = found.phi_max
    for _ in range(40):
        if hi - lo <= RATE_TOLERANCE * hi:
            break
        mid = 0.5 * (lo + hi)
        cand = timed(mid)
        if cand is not None and _within(cand, limits):
            found, lo = cand, mid
        else:
            hi = mid
    return found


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
