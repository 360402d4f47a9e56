"""The fast paths of the Bézier timing give the results of the plain implementation.

The reference below is the implementation the fast paths replaced (one limit check per
candidate law through :meth:`TimeLaw.evaluate` and ``np.interp``, a plain bisection of φ_m,
one bisection step per evaluation of the cubic, the Bernstein basis recomputed per call). The
tables, the interpolation and the limit checks are compared with it with ``==`` (a change in
any bit fails); the searches are not bisections any more, and are compared within their
tolerances: φ_m within RATE_TOLERANCE (secant steps instead of halvings), the cubic's duration
within 1e-9 relative (its closed form instead of the bisection).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Optional

import numpy as np
import pytest

from hilare.models.kinematics import KinematicLimits
from hilare.models.robot import load_profile
from hilare_band.bezier import Approximation, BezierCurve, CurvePiece, approximate_piece
from hilare_band.execution import ControllerParams, ExecutionController
from hilare_band.pieces import PathPiece, PieceKind, advance_pieces
from hilare_band.timing import (
    PRESCREEN_STRIDE,
    SAMPLES,
    TABLE_SIZE,
    CubicPiece,
    CurveGeometry,
    InfeasibleTimingError,
    RateInterpolation,
    TimedPiece,
    TimeLaw,
    TimingLaw,
    TimingOptions,
    TurnGeometry,
    interpolate_rates,
    max_end_speed,
    parameterize,
    polynomial_law,
    spline_law,
)
from hilare_band.timing import _evaluate_laws as evaluate_laws
from hilare_band.timing import _law as law_of
from hilare_band.timing import _laws_within as laws_within
from hilare_band.timing import _LawSearch as LawSearch
from hilare_band.timing import _limit_peaks_numpy as limit_peaks_numpy
from hilare_band.timing import _limit_ratios as limit_ratios
from hilare_band.timing import _packed_laws as packed_laws
from hilare_band.timing import _Probe as Probe

HILARE2 = load_profile("hilare2").limits
RATE_TOLERANCE = 2e-3

# -- the reference: the implementation before the fast paths ----------------------------------


def reference_rate_table(geometry: CurveGeometry) -> tuple[np.ndarray, ...]:
    t = np.linspace(0.0, 1.0, TABLE_SIZE)
    return (t, *geometry.rates(t))


def reference_within(piece: TimedPiece, table: tuple[np.ndarray, ...],
                     limits: KinematicLimits, slack: float = 1e-6) -> bool:
    phi, d1, d2 = piece.law.evaluate(np.linspace(0.0, piece.duration, SAMPLES))
    t, lin_t, turn_t, dlin_t, dturn_t = table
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


def reference_polynomial_law(phi_i: float, phi_f: float, phi_m: float) -> TimeLaw:
    if max(phi_i, phi_f) > phi_m * (1 + 1e-9):
        raise InfeasibleTimingError("end rates exceed φ_m")

    def extremes(u: float) -> tuple[float, float]:
        a, b = phi_i * u, phi_f * u
        c1, c2, c3 = a, 2.0 * (3.0 - 2.0 * a - b), 3.0 * (a + b - 2.0)
        taus = [0.0, 1.0]
        if abs(c3) > 1e-15:
            v = -c2 / (2.0 * c3)
            if 0.0 < v < 1.0:
                taus.append(v)
        vals = [c1 + c2 * t + c3 * t * t for t in taus]
        return max(vals) / u, min(vals) / u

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
        raise InfeasibleTimingError("would move backward")
    h = u
    c2 = (3.0 * (1.0 - 0.0) / h - 2.0 * phi_i - phi_f) / h
    c3 = (phi_i + phi_f - 2.0 * (1.0 - 0.0) / h) / (h * h)
    return TimeLaw((CubicPiece(0.0, h, 0.0, phi_i, c2, c3),))


def reference_law(options: TimingOptions, phi_i: float, phi_f: float, phi_m: float) -> TimeLaw:
    if options.law is TimingLaw.POLYNOMIAL:
        return reference_polynomial_law(phi_i, phi_f, phi_m)
    share = options.cruise_share if options.law is TimingLaw.SPLINE3 else 0.0
    return spline_law(phi_i, phi_f, phi_m, share, options.degenerate_b)


def reference_parameterize(geometry: CurveGeometry, v_start: float, v_end: float,
                           limits: KinematicLimits, opts: TimingOptions) -> TimedPiece:
    table = reference_rate_table(geometry)
    lin, _, _, _ = geometry.rates(np.array([0.0, 1.0]))
    phi_i = v_start / max(float(lin[0]), 1e-12)
    phi_f = v_end / max(float(lin[1]), 1e-12)
    caps = []
    speed_bound = geometry.piece.curve.speed_bound()
    turn_bound = float(np.max(np.abs(table[2])))
    if speed_bound > 0.0:
        caps.append(limits.v_max / speed_bound)
    if turn_bound > 1e-12:
        caps.append(limits.w_max / turn_bound)
    phi_cap = min(caps)
    floor = max(phi_i, phi_f)
    if floor > phi_cap * (1 + 1e-9):
        raise InfeasibleTimingError("end speeds too high")

    def timed(phi_m: float) -> Optional[TimedPiece]:
        try:
            law = reference_law(opts, phi_i, phi_f, phi_m)
        except InfeasibleTimingError:
            return None
        return TimedPiece(geometry, law, v_start, v_end, phi_m)

    def ok(piece: Optional[TimedPiece]) -> bool:
        return piece is not None and reference_within(piece, table, limits)

    best = timed(phi_cap)
    if best is not None and ok(best):
        return best
    lo, hi = floor, phi_cap
    found: Optional[TimedPiece] = None
    low_piece = timed(max(lo, 1e-9))
    if ok(low_piece):
        found = low_piece
    else:
        for frac in np.linspace(0.05, 1.0, 20):
            cand = timed(lo + frac * (hi - lo))
            if ok(cand):
                found = cand
                break
        if found is None:
            raise InfeasibleTimingError("no law meets the limits")
    assert found is not None
    lo = found.phi_max
    for _ in range(40):
        if hi - lo <= RATE_TOLERANCE * hi:
            break
        mid = 0.5 * (lo + hi)
        cand = timed(mid)
        if cand is not None and ok(cand):
            found, lo = cand, mid
        else:
            hi = mid
    return found


# -- random material ----------------------------------------------------------------------------


def random_pieces(rng: np.random.Generator, count: int) -> list[PathPiece]:
    """Arcs (R 0.5-2 m, 0.1-3 rad, both senses of motion) and segments (0.05-3 m)."""
    out = []
    for k in range(count):
        start = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)])
        sign = 1.0 if rng.uniform() < 0.7 else -1.0
        if k % 3 == 0:
            out.append(PathPiece(PieceKind.STRAIGHT, start, sign * float(rng.uniform(0.05, 3.0))))
        else:
            radius = float(rng.uniform(0.5, 2.0))
            kind = PieceKind.LEFT if k % 2 else PieceKind.RIGHT
            out.append(PathPiece(kind, start, sign * radius * float(rng.uniform(0.1, 3.0)),
                                 radius))
    return out


def random_curves(seed: int, count: int) -> Iterator[CurvePiece]:
    rng = np.random.default_rng(seed)
    for k, piece in enumerate(random_pieces(rng, count)):
        approximation = Approximation.FOUR_POINTS if k % 2 else Approximation.SIX_POINTS
        yield from approximate_piece(piece, approximation)


def law_key(piece: TimedPiece) -> tuple[float, ...]:
    """Everything a caller reads from a timed piece (the law's coefficients give the duration,
    the profile and the cut times)."""
    coefficients = [v for pc in piece.law.pieces for v in (pc.s0, pc.s1, pc.c0, pc.c1, pc.c2,
                                                            pc.c3)]
    return (piece.duration, piece.phi_max, piece.v_start, piece.v_end, *coefficients)


def random_laws(rng: np.random.Generator, count: int) -> list[TimeLaw]:
    laws = []
    for k in range(count):
        phi_m = float(rng.uniform(0.05, 3.0))
        phi_i, phi_f = (float(v) for v in rng.uniform(0.0, phi_m, 2) * (rng.uniform(size=2) < 0.7))
        options = TimingOptions(law=list(TimingLaw)[k % 3])
        try:
            laws.append(law_of(options, phi_i, phi_f, phi_m))
        except InfeasibleTimingError:
            continue
    return laws


# -- the fast paths against the reference -------------------------------------------------------


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5, 6])
def test_grid_derivatives_equal_the_bernstein_evaluation(degree: int) -> None:
    rng = np.random.default_rng(degree)
    t = np.linspace(0.0, 1.0, TABLE_SIZE)
    for _ in range(5):
        curve = BezierCurve(rng.uniform(-3, 3, (degree + 1, 2)))
        for order in (1, 2, 3):
            assert np.array_equal(curve.derivative_on_grid(TABLE_SIZE, order),
                                  curve.derivative(t, order))


def test_rate_tables_and_end_rates_equal_the_reference() -> None:
    for curve in random_curves(11, 40):
        geometry = CurveGeometry(curve)
        reference = reference_rate_table(geometry)
        for mine, theirs in zip(geometry.rate_table, reference, strict=True):
            assert np.array_equal(mine, theirs)
        lin, _, _, _ = geometry.rates(np.array([0.0, 1.0]))
        assert geometry.end_linear_rates == (float(lin[0]), float(lin[1]))
    turn = TurnGeometry(np.zeros(3), 1.0)
    assert turn.end_linear_rates == (0.0, 0.0)


def test_rate_interpolation_equals_np_interp() -> None:
    rng = np.random.default_rng(5)
    grid = np.linspace(0.0, 1.0, TABLE_SIZE)
    for curve in random_curves(12, 20):
        geometry = CurveGeometry(curve)
        table = geometry.rate_table
        phi = np.concatenate([
            rng.uniform(0.0, 1.0, 3000), grid, np.nextafter(grid, 2.0),
            np.nextafter(grid, -1.0), [-1e-3, -1e-300, 0.0, 1.0, 1.0 + 1e-15, 1.2, 0.5],
        ]).reshape(2, -1)  # (M, S) like the checks
        mine = interpolate_rates(RateInterpolation.of(table), phi)
        for k in range(4):
            assert np.array_equal(mine[k], np.interp(phi, table[0], table[k + 1]))


def test_batched_law_evaluation_equals_time_law_evaluate() -> None:
    rng = np.random.default_rng(6)
    laws = random_laws(rng, 60)
    # a law cut by restricted() may end inside a piece; a gap between pieces takes the
    # one-by-one path
    laws.append(laws[1].restricted(0.6 * laws[1].duration, 0.9))
    gap = TimeLaw((CubicPiece(0.0, 1.0, 0.0, 0.5, 0.0, 0.0), CubicPiece(1.5, 2.0, 0.5, 0.5, 0, 0)))
    late = TimeLaw((CubicPiece(0.5, 2.0, 0.0, 0.5, 0.0, 0.0),))
    for batch in (laws, laws[:1], laws[-3:], [*laws[:3], gap], [late, *laws[:2]]):
        phi, d1, d2 = evaluate_laws(batch, SAMPLES)
        for row, law in enumerate(batch):
            expected = law.evaluate(np.linspace(0.0, law.duration, SAMPLES))
            assert np.array_equal(phi[row], expected[0])
            assert np.array_equal(d1[row], expected[1])
            assert np.array_equal(d2[row], expected[2])


def test_batched_limit_checks_equal_one_check_per_law() -> None:
    rng = np.random.default_rng(7)
    verdicts = []
    for curve in random_curves(13, 30):
        geometry = CurveGeometry(curve)
        table = reference_rate_table(geometry)
        # rates around the convex-hull cap, where the verdicts change
        cap = HILARE2.v_max / curve.curve.speed_bound()
        laws = random_laws(rng, 12)
        laws += [spline_law(0.0, 0.0, cap * f, 0.5, 0.05) for f in np.linspace(0.1, 1.0, 8)]
        laws += [polynomial_law(0.0, 0.0, cap * f) for f in np.linspace(0.1, 1.0, 8)]
        batch = laws_within(geometry, laws, HILARE2)
        for law, verdict in zip(laws, batch, strict=True):
            expected = reference_within(TimedPiece(geometry, law, 0.0, 0.0, 1.0), table, HILARE2)
            assert bool(verdict) == expected
            verdicts.append(expected)
    assert any(verdicts) and not all(verdicts)  # both verdicts were exercised


def test_compiled_peaks_equal_the_array_operations() -> None:
    """The compiled limit check gives the array path's peaks bit for bit: the three laws,
    laws cut inside a piece, mixed widths in one batch, both strides; a law whose pieces do
    not follow each other takes the array path."""
    rng = np.random.default_rng(22)
    compared = 0
    for curve in random_curves(23, 30):
        geometry = CurveGeometry(curve)
        laws = random_laws(rng, 10)
        laws += [law.restricted(0.6 * law.duration, 0.9) for law in laws[:3]]
        for batch in (laws, laws[:1], [law for law in laws if len(law.pieces) == 1]):
            if not batch:
                continue
            for stride in (1, PRESCREEN_STRIDE):
                expected = limit_peaks_numpy(geometry, batch, stride)
                peaks, _ = limit_ratios(geometry, batch, HILARE2, stride)
                assert np.array_equal(peaks, expected)
                compared += 1
    assert compared > 100
    gap = TimeLaw((CubicPiece(0.0, 1.0, 0.0, 0.5, 0.0, 0.0), CubicPiece(1.5, 2.0, 0.5, 0.5, 0, 0)))
    assert packed_laws([gap]) is None
    geometry = CurveGeometry(next(random_curves(24, 1)))
    assert np.array_equal(limit_ratios(geometry, [gap], HILARE2)[0],
                          limit_peaks_numpy(geometry, [gap]))


def test_cubic_law_is_the_plain_bisection_within_its_tolerance() -> None:
    rng = np.random.default_rng(8)
    cases = [(0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0), (1.0, 1.0, 1.0), (0.3, 0.3, 0.3),
             (0.2, 0.9, 1.0), (1e-9, 0.0, 1e-9), (0.5, 0.5, 0.5 * (1 + 1e-10))]
    for _ in range(3000):
        phi_m = float(rng.uniform(1e-3, 10.0))
        phi_i, phi_f = (float(v) for v in rng.uniform(0.0, phi_m, 2))
        mode = int(rng.integers(5))
        cases.append([(phi_i, phi_f, phi_m), (0.0, phi_f, phi_m), (phi_i, 0.0, phi_m),
                      (phi_m, phi_f, phi_m), (phi_i, phi_m, phi_m)][mode])
    outcomes = set()
    for phi_i, phi_f, phi_m in cases:
        try:
            expected: Optional[TimeLaw] = reference_polynomial_law(phi_i, phi_f, phi_m)
        except InfeasibleTimingError:
            expected = None
        try:
            mine: Optional[TimeLaw] = polynomial_law(phi_i, phi_f, phi_m)
        except InfeasibleTimingError:
            mine = None
        assert (mine is None) == (expected is None), (phi_i, phi_f, phi_m)
        outcomes.add(expected is None)
        if mine is None or expected is None:
            continue
        # the bisection stops within 1e-9·u above the shortest duration, the closed form's
        # bracket 1e-10 above it
        assert mine.duration == pytest.approx(expected.duration, rel=1.2e-9, abs=0.0)
        # and the rate bound holds: max φ' <= φ_m (the cubic's extremes, both ends included)
        _, d1, _ = mine.evaluate(np.linspace(0.0, mine.duration, 2001))
        assert d1.max() <= phi_m * (1 + 1e-12) and d1.min() >= -1e-9
    assert outcomes == {True, False}


def assert_within_limits(piece: TimedPiece, limits: KinematicLimits) -> None:
    """The checked samples (those of the search) and a profile 12 times finer respect v_m,
    ω_m, a_m and α_m (the finer one to the sampling's resolution)."""
    assert isinstance(piece.geometry, CurveGeometry)
    table = reference_rate_table(piece.geometry)
    assert reference_within(piece, table, limits)
    profile = piece.profile(12 * (SAMPLES - 1) + 1)
    assert np.max(np.abs(profile.v)) <= limits.v_max * (1 + 1e-6)
    assert np.max(np.abs(profile.w)) <= limits.w_max * (1 + 1e-3)
    assert np.max(np.abs(profile.a)) <= limits.a_max * (1 + 2e-2)
    assert np.max(np.abs(profile.alpha)) <= limits.alpha_max * (1 + 2e-2)


SEARCH_GAP = RATE_TOLERANCE / (1.0 - RATE_TOLERANCE)
"""Largest relative gap between two answers of the φ_m search: each one lies feasible within
RATE_TOLERANCE·hi below an infeasible hi, hi <= φ/(1 − RATE_TOLERANCE), on both sides of the
same change of feasibility."""


@pytest.mark.parametrize("law", list(TimingLaw))
def test_parameterize_finds_the_bisection_rate_within_the_tolerance(law: TimingLaw) -> None:
    """The secant search and the plain bisection of φ_m agree on feasibility and on the rate
    (within the tolerance both stop at), and the law found respects the limits."""
    rng = np.random.default_rng(9)
    options = TimingOptions(law=law)
    outcomes = []
    refined = 0
    for curve in random_curves(14, 45):
        for v_start, v_end in ((float(rng.uniform(0.0, 0.3)), 0.0),
                               (float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.0, 0.3))),
                               (0.0, 0.0)):
            try:
                expected: Optional[TimedPiece] = reference_parameterize(
                    CurveGeometry(curve), v_start, v_end, HILARE2, options)
            except InfeasibleTimingError:
                expected = None
            try:
                mine: Optional[TimedPiece] = parameterize(CurveGeometry(curve), v_start, v_end,
                                                          HILARE2, options)
            except InfeasibleTimingError:
                mine = None
            where = (curve.source, v_start, v_end)
            assert (mine is None) == (expected is None), where
            outcomes.append(expected is None)
            if mine is None or expected is None:
                continue
            assert mine.phi_max == pytest.approx(
                expected.phi_max, rel=SEARCH_GAP, abs=0.0), where
            # the law is the one of its rate, with the requested end speeds
            assert mine.law == law_of(options, *end_rates(mine), mine.phi_max)
            assert (mine.v_start, mine.v_end) == (v_start, v_end)
            assert_within_limits(mine, HILARE2)
            refined += expected.phi_max < expected_cap(mine)
    assert any(outcomes) and not all(outcomes)
    assert refined > 20  # the search below the cap was exercised


def end_rates(piece: TimedPiece) -> tuple[float, float]:
    """φ_i, φ_f of a timed curve piece (its end speeds over |B'| at the ends)."""
    lin, _, _, _ = piece.geometry.rates(np.array([0.0, 1.0]))
    return (piece.v_start / max(float(lin[0]), 1e-12), piece.v_end / max(float(lin[1]), 1e-12))


def expected_cap(piece: TimedPiece) -> float:
    """The convex-hull cap of φ_m on a curve piece (§7.2)."""
    geometry = piece.geometry
    assert isinstance(geometry, CurveGeometry)
    turn = float(np.max(np.abs(reference_rate_table(geometry)[2])))
    speed_cap = HILARE2.v_max / geometry.piece.curve.speed_bound()
    return min(speed_cap, HILARE2.w_max / turn) if turn > 1e-12 else speed_cap


def test_the_refinement_brackets_a_change_of_feasibility() -> None:
    """Below the cap, the rate found is feasible and a rate within RATE_TOLERANCE above it is
    not (the bisection's guarantee), from rest and from a speed, for the three laws."""
    rng = np.random.default_rng(19)
    bracketed = 0
    for curve in random_curves(20, 30):
        for law in TimingLaw:
            options = TimingOptions(law=law)
            v_start = float(rng.uniform(0.0, 0.25)) if rng.uniform() < 0.6 else 0.0
            geometry = CurveGeometry(curve)
            try:
                piece = parameterize(geometry, v_start, 0.0, HILARE2, options)
            except InfeasibleTimingError:
                continue
            assert_within_limits(piece, HILARE2)
            if piece.phi_max >= expected_cap(piece):
                continue
            phi_i, phi_f = end_rates(piece)
            table = reference_rate_table(geometry)
            above = piece.phi_max * (1 + SEARCH_GAP)
            try:
                faster: Optional[TimeLaw] = law_of(options, phi_i, phi_f, above)
            except InfeasibleTimingError:
                faster = None
            assert faster is None or not reference_within(
                TimedPiece(geometry, faster, v_start, 0.0, above), table, HILARE2)
            bracketed += 1
    assert bracketed > 20


class ThresholdSearch(LawSearch):
    """The refinement alone: rates up to ``threshold`` are feasible, and ``load`` steers."""

    def __init__(self, threshold: float, load: Callable[[float], Optional[float]]) -> None:
        self.threshold = threshold
        self.load_of = load
        self.batches = 0
        self.some_law = spline_law(0.0, 0.0, 1.0)

    def probe(self, phi_ms: Sequence[float], laws: object = None,
              prescreen: bool = False) -> list[Probe]:
        self.batches += 1
        return [Probe(phi_m, self.some_law if phi_m <= self.threshold else None,
                      self.load_of(phi_m)) for phi_m in phi_ms]


def test_the_refinement_keeps_the_bisection_guarantee_whatever_the_loads() -> None:
    """Exact, distorted, misleading or missing loads: the rate found is feasible and within
    RATE_TOLERANCE of the change of feasibility, in a bounded number of batches (the
    midpoints of the batches that did not halve the bracket)."""
    rng = np.random.default_rng(21)
    bisection_steps = math.ceil(math.log2(1.0 / RATE_TOLERANCE))
    for k in range(300):
        cap = float(rng.uniform(0.1, 5.0))
        threshold = cap * float(rng.uniform(0.01, 0.999))
        power = float(rng.uniform(0.5, 2.0))

        def exact(x: float, c: float = threshold) -> Optional[float]:
            return x / c  # as from rest to rest

        def distorted(x: float, c: float = threshold, e: float = power) -> Optional[float]:
            return (x / c) ** e

        def misleading(x: float) -> Optional[float]:
            return float(rng.uniform(0.0, 3.0))

        def missing(x: float) -> Optional[float]:
            return None  # no law at the rates probed

        for load in (exact, distorted, misleading, missing):
            search = ThresholdSearch(threshold, load)
            start = search.probe([cap, 1e-9])
            found = search.refine(start, proportional=k % 2 == 0)
            assert found is not None and found.law is not None
            assert found.phi_m <= threshold
            assert threshold - found.phi_m <= SEARCH_GAP * found.phi_m
            assert search.batches - 1 <= 2 * bisection_steps + 1


def test_max_end_speed_reaches_a_timing_within_the_limits() -> None:
    rng = np.random.default_rng(10)
    reached = 0
    for curve in list(random_curves(15, 12)):
        v_start = float(rng.uniform(0.0, 0.25))
        options = TimingOptions()
        top = max_end_speed(CurveGeometry(curve), v_start, HILARE2, options)
        if top > 0.0:
            mine = parameterize(CurveGeometry(curve), v_start, top, HILARE2, options)
            assert_within_limits(mine, HILARE2)
            # the reference bisection finds that end speed feasible too, at the same rate
            ref = reference_parameterize(CurveGeometry(curve), v_start, top, HILARE2, options)
            assert mine.phi_max == pytest.approx(ref.phi_max, rel=SEARCH_GAP, abs=0.0)
            reached += 1
    assert reached > 5


def test_the_controller_run_is_unchanged_on_the_t73_path() -> None:
    """Every commit of the T7.3 path, from rest to the end (look-ahead, cuts, stop
    continuations, the cusp): durations and end speeds measured before the fast paths, with
    the bisection of φ_m. The secant search stops elsewhere within its tolerance: the same
    commits, the durations within 3·RATE_TOLERANCE (the rate's and the end speed's share),
    the end speeds within max_end_speed's resolution RATE_TOLERANCE·v_m."""
    cur = np.zeros(3)
    path = []
    for kind, length in [(PieceKind.STRAIGHT, 3.0), (PieceKind.LEFT, math.pi / 2),
                         (PieceKind.STRAIGHT, 2.0), (PieceKind.RIGHT, -math.pi / 3),
                         (PieceKind.STRAIGHT, -1.0)]:
        piece = PathPiece(kind, cur, length, 1.0 if kind is not PieceKind.STRAIGHT else math.inf)
        path.append(piece)
        cur = piece.end
    controller = ExecutionController(ControllerParams(KinematicLimits(T73_V_MAX, 0.6, 1.0,
                                                                      0.6)))
    got: list[object] = []
    for _ in range(40):
        out = controller.step(path, controller.s_i)
        if out.commit is None:
            got.append(out.state.value)
            break
        got.append(tuple((t.duration, t.v_end) for t in (*out.commit.nominal, *out.commit.stop)))
        path = advance_pieces(path, out.advance)
    assert len(got) == len(T73_COMMITS) and got[-1] == T73_COMMITS[-1]
    for commit, recorded in zip(got[:-1], T73_COMMITS[:-1], strict=True):
        assert isinstance(commit, tuple) and isinstance(recorded, tuple)
        assert len(commit) == len(recorded)
        for (duration, v_end), (duration_then, v_end_then) in zip(commit, recorded, strict=True):
            assert duration == pytest.approx(duration_then, rel=3 * RATE_TOLERANCE, abs=0.0)
            assert v_end == pytest.approx(v_end_then, rel=0.0, abs=RATE_TOLERANCE * T73_V_MAX)


T73_V_MAX = 0.5

T73_COMMITS: list[object] = [
    ((1.0497762342940251, 0.3475967724801228), (0.7503834384541744, 0.0)),
    ((0.49953402993207763, 0.44504192784098784), (0.9612884323045802, 0.0)),
    ((0.6174823018135267, 0.4999542484673974), (1.0973184998908931, 0.0)),
    ((0.7498665411851759, 0.5), (1.0975609756097569, 0.0)),
    ((0.7499999999999998, 0.5), (1.0975609756097564, 0.0)),
    ((0.75, 0.49999999999999994), (1.0975609756097549, 0.0)),
    ((0.7499999999999998, 0.5), (1.0975609756097564, 0.0)),
    ((1.7263931960253882, 0.27968750000000003), (7.286822683882748, 0.0)),
    ((5.4174138692560385, 0.34921875), (0.7540738403493158, 0.0)),
    ((0.45943572106306585, 0.49182976626507774), (1.0610662994808697, 0.0)),
    ((0.726438555238436, 0.5), (1.0975609756097564, 0.0)),
    ((0.75, 0.49999999999999994), (1.0975609756097549, 0.0)),
    ((2.523933199659703, 0.0),),
    ((4.3523838546271385, 0.3109375000000001), (0.6713483598848776, 0.0)),
    ((0.47198736144038567, 0.459381103515625), (0.9910956206441275, 0.0)),
    ((2.0204555115677714, 0.0),),
    'done',
]
"""(duration, end speed) of the nominal part and stop continuation of each commit."""


def reference_time_at(law: TimeLaw, phi: float) -> float:
    lo, hi = 0.0, law.duration
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if float(law.evaluate(np.array([mid]))[0][0]) < phi:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_time_at_and_phi_at_equal_the_array_evaluation() -> None:
    rng = np.random.default_rng(16)
    laws = random_laws(rng, 30)
    laws += [law.restricted(0.7 * law.duration, 0.8) for law in laws[:5]]
    for law in laws:
        for s in [*rng.uniform(-0.1, 1.1, 20) * law.duration, 0.0, law.duration]:
            assert law.phi_at(float(s)) == float(law.evaluate(np.array([s]))[0][0])
        for phi in rng.uniform(0.0, 1.0, 5):
            assert law.time_at(float(phi)) == reference_time_at(law, float(phi))


def test_a_remembered_timing_is_the_computed_one() -> None:
    rng = np.random.default_rng(17)
    options = TimingOptions(law=TimingLaw.POLYNOMIAL)
    raised = 0
    for curve in random_curves(18, 10):
        geometry = CurveGeometry(curve)
        for v_start, v_end in [(float(v), 0.0) for v in rng.uniform(0.0, 0.4, 3)] * 2:
            try:
                mine: object = law_key(parameterize(geometry, v_start, v_end, HILARE2, options))
            except InfeasibleTimingError:
                mine, raised = "infeasible", raised + 1
            try:
                fresh: object = law_key(parameterize(CurveGeometry(curve), v_start, v_end,
                                                     HILARE2, options))
            except InfeasibleTimingError:
                fresh = "infeasible"
            assert mine == fresh
        # other limits or options are other questions
        slow = KinematicLimits(0.1, 0.2, 0.1, 0.2)
        assert (parameterize(geometry, 0.0, 0.0, slow, options).duration
                > parameterize(geometry, 0.0, 0.0, HILARE2, options).duration)
    assert raised > 0


@pytest.mark.parametrize("law", [TimingLaw.SPLINE3, TimingLaw.POLYNOMIAL])
def test_the_braking_screen_refuses_only_what_the_search_refuses(law: TimingLaw) -> None:
    """Pieces too short to go from v0 to rest at a_max are refused before any law is built
    (a necessary condition on the length bound max |dP/dt|); the search without the screen
    refuses each of them too, and pieces the screen lets through are answered as before."""
    from hilare_band.timing import _parameterize as parameterize_once

    options = TimingOptions(law=law)
    rng = np.random.default_rng(7)
    screened = passed = 0
    for curve in random_curves(11, 120):
        geometry = CurveGeometry(curve)
        for v0 in rng.uniform(0.0, 0.4, 3).tolist():
            try:
                parameterize_once(geometry, v0, 0.0, HILARE2, options)
            except InfeasibleTimingError as refusal:
                if "at a_max, the piece is at most" in str(refusal):
                    screened += 1
                    with pytest.raises(InfeasibleTimingError):
                        parameterize_once(geometry, v0, 0.0, HILARE2, options,
                                          screen_braking=False)
                    continue
            passed += 1
    assert screened > 0 and passed > 0, (screened, passed)
