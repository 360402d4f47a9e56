"""Bubble band execution: path timing, the execution controller and the command (thesis §7.3).

The band keeps evolving, so the *execution controller* fixes a part of it ahead of the robot
before executing it (Fig. 7.11). One :meth:`ExecutionController.step`:

1. reads the first elementary pieces of the band's path (``[p1, p2]``, ``[p2, p3]``);
2. approximates the first piece by Bézier curves and parameterises it from ``v_i``; its final
   speed is 0 at a cusp or at the end of the path, otherwise the largest the parameterisation
   allows, also ``<= sqrt((2/3)·a_m·ℓ_next)`` (digest proposal) so the next piece can stop;
3. fixes a part of it: on a segment, a length ``l = (3/2)·v_i²/a_m`` (uncertain reading of the
   text, whose square was lost; at least ``min_part_length``), or the whole segment if the
   rest could not stop the robot from v_m, ``ℓ_p − l < (3/2)·v_m²/a_m``; on an arc, its first
   Bézier sub-curve. Cuts are made where the curvature is zero, so the Bézier curve meets the
   band's path there; the part keeps the piece's time law restricted to it (de Casteljau
   split, §7.1), so splitting costs no time (Fig. 7.12);
4. if the part's final speed is not 0, prepares the zero-final-speed continuation on what
   follows (the safety "stop" continuation, Fig. 7.12), timed with the 2-spline (no cruise:
   it brakes within (4/3)·v²/a_m, inside the rule's (3/2)·v²/a_m); when no stop fits before
   the next turn or cusp, the part itself is re-timed to end at rest;
5. commits only when the execution is within ``commit_margin`` of the end of what was already
   committed (step 11, Δ), asking the band to advance its start to the end of the part;
   otherwise it waits for a fresher band.

The *command* (:class:`CommandStage`) executes the committed parts in time order. It starts
only when the last curve written ends at zero speed; when a nominal part ends and nothing new
was committed it executes that part's stop continuation and ends the track: the robot stops
safely even if the controller stalls.

:func:`time_path` times a whole path at once (the unsplit reference of Figs. 7.7-7.10).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from hilare.models.geometry import FloatArray
from hilare.models.kinematics import LimitsLike
from hilare_band.bezier import Approximation, CurvePiece, approximate_piece
from hilare_band.pieces import (
    PathPiece,
    PieceKind,
    drop_short_pieces,
    is_cusp,
    straighten_small_turns,
)
from hilare_band.timing import (
    RATE_TOLERANCE,
    CurveGeometry,
    Geometry,
    InfeasibleTimingError,
    Profile,
    TimedPiece,
    TimingLaw,
    TimingOptions,
    TurnGeometry,
    max_end_speed,
    parameterize,
)

STOP_FACTOR = 1.5
"""The 3/2 of the length rule l = (3/2)·v²/a_m (§7.3)."""


def stopping_length(speed: float, a_max: float) -> float:
    """``(3/2)·v²/a_m``: the length the execution controller keeps to stop from ``speed``."""
    return STOP_FACTOR * speed * speed / a_max


def geometries_of(
    piece: PathPiece, approximation: Approximation, max_arc_angle: float
) -> list[Geometry]:
    """The timed geometries of one elementary piece: Bézier curves, or a turn on the spot."""
    if piece.kind is PieceKind.TURN:
        return [TurnGeometry(np.asarray(piece.start, dtype=np.float64), piece.angle)]
    return [CurveGeometry(c) for c in approximate_piece(piece, approximation, max_arc_angle)]


def _reversed(geometry: Geometry) -> Geometry:
    """The same geometry run backwards in time (for the backward speed pass)."""
    if isinstance(geometry, CurveGeometry):
        return geometry.backwards
    return geometry


def _startable(geometry: Geometry, v: float, limits: LimitsLike,
               options: Optional[TimingOptions]) -> bool:
    """The geometry can be entered at ``v`` and left at some speed."""
    # leaving at rest first: one timing, where the largest exit speed takes a search of
    # about twenty (entry_cap's bisection asks this nine times per piece)
    try:
        parameterize(geometry, v, 0.0, limits, options)
    except InfeasibleTimingError:
        return max_end_speed(geometry, v, limits, options) > 0.0
    return True


def entry_cap(
    geometry: Geometry, exit_cap: float, limits: LimitsLike,
    options: Optional[TimingOptions] = None,
) -> tuple[float, float]:
    """Largest entry speed from which the geometry can be left at a speed <= ``exit_cap``,
    and the largest exit speed <= ``exit_cap`` its end admits.

    The backward pass runs the geometry backwards from its exit. The exit cap is a *bound*:
    when the end of the piece cannot be run at the cap itself (a Bézier arc's end, where the
    curvature ramps up, bounds the speed through the angular acceleration), the pass starts
    from the largest speed it admits (bisection; feasibility assumed monotone in the speed)
    instead of concluding that the piece must be entered at rest. §7.2: "the final speed of
    a Bézier piece is zero only at a cusp or at the end of the path".
    """
    back = _reversed(geometry)
    top = min(exit_cap, limits.v_max)
    if top <= 0.0 or geometry.direction == 0:
        return max_end_speed(back, 0.0, limits, options), 0.0
    if _startable(back, top, limits, options):
        return max_end_speed(back, top, limits, options), top
    lo, hi = 0.0, top
    while hi - lo > RATE_TOLERANCE * top:
        mid = 0.5 * (lo + hi)
        if _startable(back, mid, limits, options):
            lo = mid
        else:
            hi = mid
    return max_end_speed(back, lo, limits, options), lo


def time_sequence(
    geometries: Sequence[Geometry],
    limits: LimitsLike,
    options: Optional[TimingOptions] = None,
    v_start: float = 0.0,
    v_end_cap: float = 0.0,
    stops: Optional[Sequence[bool]] = None,
) -> list[TimedPiece]:
    """Time consecutive geometries, speeds continuous at their joints.

    ``stops[k]`` forces zero speed after geometry k (a cusp, a turn); the last one ends at most
    at ``v_end_cap``. A backward pass bounds each joint speed by what the rest can brake from;
    a forward pass then takes the largest reachable speed (§7.2: "the final speed is zero only
    at a cusp or at the end; otherwise the parameterisation sets it").

    Raises:
        InfeasibleTimingError: ``v_start`` cannot be handled by the first geometry.
    """
    n = len(geometries)
    if n == 0:
        return []
    stop_after = list(stops) if stops is not None else [False] * n
    if len(stop_after) != n:
        raise ValueError(f"stops must have {n} entries, got {len(stop_after)}")
    # backward: largest entry speed of each geometry that can still meet its exit cap
    exit_cap = [0.0] * n
    entry_caps = [0.0] * n
    for k in range(n - 1, -1, -1):
        cap = v_end_cap if k == n - 1 else (0.0 if stop_after[k] else entry_caps[k + 1])
        entry_caps[k], exit_cap[k] = entry_cap(geometries[k], cap, limits, options)
    out: list[TimedPiece] = []
    v_in = v_start
    for k, geometry in enumerate(geometries):
        cap = 0.0 if (stop_after[k] and k < n - 1) else exit_cap[k]
        v_out = max_end_speed(geometry, v_in, limits, options, cap=cap)
        out.append(parameterize(geometry, v_in, v_out, limits, options))
        v_in = v_out
    return out


def time_path(
    pieces: Sequence[PathPiece],
    limits: LimitsLike,
    approximation: Approximation = Approximation.SIX_POINTS,
    options: Optional[TimingOptions] = None,
    max_arc_angle: float = math.pi / 2,
) -> list[TimedPiece]:
    """A whole path timed at once, stopping at cusps, turns and the end (Figs. 7.7-7.10)."""
    geometries: list[Geometry] = []
    stops: list[bool] = []
    for k, piece in enumerate(pieces):
        geos = geometries_of(piece, approximation, max_arc_angle)
        cusp_after = k + 1 < len(pieces) and is_cusp(piece, pieces[k + 1])
        geometries.extend(geos)
        stops.extend([False] * (len(geos) - 1) + [cusp_after or piece.kind is PieceKind.TURN])
    return time_sequence(geometries, limits, options, 0.0, 0.0, stops)


def nominal_geometries(timed: Sequence[TimedPiece]) -> list[Geometry]:
    """The geometries of timed pieces."""
    return [t.geometry for t in timed]


def total_duration(timed: Sequence[TimedPiece]) -> float:
    """Sum of the durations [s]."""
    return float(sum(t.duration for t in timed))


# -- the execution controller -----------------------------------------------------------------


@dataclass(frozen=True)
class ControllerParams:
    """Tunables of the execution controller.

    Attributes:
        limits: v_m, ω_m, a_m, α_m of the execution.
        approximation: 4- or 6-point arcs.
        timing: law and its constants.
        max_arc_angle: arcs wider than this are split [rad].
        commit_margin: Δ of step 11 [s]: commit when the committed execution ends within it.
        min_part_length: never fix a part shorter than this, unless the piece is [m].
        min_piece_length: pieces of the band's path shorter than this are dropped [m].
        min_arc_angle: arcs turning less than this are executed along their chord [rad].
        min_turn_angle: turns on the spot smaller than this are skipped [rad].
        look_ahead_margin: share of the look-ahead entry speed used as the final speed of a
            part (the pieces ahead may still change before they are fixed).
    """

    limits: LimitsLike
    approximation: Approximation = Approximation.SIX_POINTS
    timing: TimingOptions = field(default_factory=TimingOptions)
    max_arc_angle: float = math.pi / 2
    commit_margin: float = 1.0
    min_part_length: float = 0.2
    min_piece_length: float = 1e-3
    min_arc_angle: float = 0.1
    min_turn_angle: float = 0.035
    look_ahead_margin: float = 0.8

    def __post_init__(self) -> None:
        if not (math.isfinite(self.commit_margin) and self.commit_margin > 0.0):
            raise ValueError(f"commit_margin must be > 0, got {self.commit_margin!r}")
        if not (math.isfinite(self.min_part_length) and self.min_part_length > 0.0):
            raise ValueError(f"min_part_length must be > 0, got {self.min_part_length!r}")


@dataclass(frozen=True)
class Commit:
    """One write of the execution controller's poster (Fig. 7.12).

    Attributes:
        sequence: commit number (0, 1, ...).
        start_time: execution time at which the nominal part starts [s].
        nominal: timed curves of the fixed part.
        stop: timed curves of the zero-final-speed continuation (empty when the nominal part
            already ends at rest).
        length: length of the fixed part along the band's path [m] (the band advance).
        final: True when the nominal part ends the path.
        end_pose: configuration at the end of the nominal part (the band's new start).
    """

    sequence: int
    start_time: float
    nominal: tuple[TimedPiece, ...]
    stop: tuple[TimedPiece, ...]
    length: float
    final: bool = False
    end_pose: Optional[FloatArray] = None

    @property
    def nominal_duration(self) -> float:
        """Duration of the nominal part [s]."""
        return float(sum(t.duration for t in self.nominal))

    @property
    def end_speed(self) -> float:
        """Speed at the end of the nominal part [m/s]."""
        return self.nominal[-1].v_end if self.nominal else 0.0

    @property
    def ends_at_rest(self) -> bool:
        """The last curve written (stop continuation, or the nominal part) ends at zero speed."""
        last = self.stop[-1] if self.stop else self.nominal[-1]
        return last.v_end <= 1e-9


class ControllerState(enum.Enum):
    """What the last controller step did."""

    COMMITTED = "committed"
    WAITING = "waiting"
    STALLED = "stalled"
    DONE = "done"


@dataclass(frozen=True)
class ControllerOutput:
    """Result of one controller step.

    Attributes:
        state: committed a part, waited for the margin, could not time the band's path from
            the current speed (STALLED: the command brakes on its continuation; restart from
            rest with :meth:`ExecutionController.restart`), or the path is done.
        commit: the new poster content (with COMMITTED).
        advance: length by which the band must advance its start (with COMMITTED) [m].
    """

    state: ControllerState
    commit: Optional[Commit] = None
    advance: float = 0.0


class ExecutionController:
    """The Kinan execution controller of §7.3, stepped by its owner at its own period."""

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        self.v_i = 0.0
        self.s_i = 0.0
        self.sequence = 0
        self.done = False
        # braking without a cruise share: the 2-spline stops from v within (4/3)·v²/a_m,
        # inside the (3/2)·v²/a_m of the length rule
        self._stop_timing = TimingOptions(TimingLaw.SPLINE2, 0.0, params.timing.degenerate_b)
        self._step_geometries: dict[int, tuple[PathPiece, list[Geometry]]] = {}

    def restart(self, s_c: float) -> None:
        """Start again from rest at execution time ``s_c`` (after a stop)."""
        self.v_i = 0.0
        self.s_i = s_c
        self.done = False

    def _geometries(self, piece: PathPiece) -> list[Geometry]:
        """The geometries of a piece of this step's path, built once per step: the look-ahead,
        the timing and the stop continuation ask about the same pieces, and a geometry keeps
        its rate tables and timings (:func:`parameterize`)."""
        known = self._step_geometries.get(id(piece))
        if known is None:
            p = self.params
            # the piece is kept with its geometries, so its id stays its own during the step
            known = piece, geometries_of(piece, p.approximation, p.max_arc_angle)
            self._step_geometries[id(piece)] = known
        return known[1]

    def step(self, pieces: Sequence[PathPiece], s_c: float) -> ControllerOutput:
        """One iteration of the main loop (steps 1-13) given the band's path and the
        command's current execution time ``s_c``."""
        try:
            return self._step(pieces, s_c)
        finally:
            self._step_geometries.clear()

    def _step(self, pieces: Sequence[PathPiece], s_c: float) -> ControllerOutput:
        p = self.params
        lim = p.limits
        pieces = straighten_small_turns(
            drop_short_pieces(pieces, p.min_piece_length), p.min_arc_angle, p.min_turn_angle
        )
        if self.done or not pieces:
            self.done = self.done or (not pieces and self.v_i <= 1e-9)
            return ControllerOutput(ControllerState.DONE if self.done else ControllerState.WAITING)
        if self.s_i - s_c > p.commit_margin:
            return ControllerOutput(ControllerState.WAITING)  # step 11: time left
        first = pieces[0]
        following = pieces[1] if len(pieces) > 1 else None
        must_stop = following is None or is_cusp(first, following)
        cap = 0.0
        if not must_stop and following is not None:
            # what follows must be enterable at this speed and able to stop (§7.3)
            cap = self._entry_cap(pieces[1:])
        geos = self._geometries(first)
        try:
            timed = time_sequence(geos, lim, p.timing, self.v_i, cap,
                                  [False] * (len(geos) - 1) + [must_stop])
        except InfeasibleTimingError:
            # the band changed ahead: no valid continuation from this speed
            return ControllerOutput(ControllerState.STALLED)
        nominal, length, rest = self._cut(first, geos, timed)
        v_f = nominal[-1].v_end
        if rest:
            # the rest of the piece will be re-timed from v_f at the next step: it must work
            try:
                time_sequence(rest, lim, p.timing, v_f, cap,
                              [False] * (len(rest) - 1) + [must_stop])
            except InfeasibleTimingError:
                nominal, length, rest = list(timed), first.abs_length, []
                v_f = nominal[-1].v_end
        stop: list[TimedPiece] = []
        if v_f > 1e-9:
            stop = self._stop_continuation(rest, following, v_f)
            if not stop:
                # no way to stop after the part: the part itself ends at rest
                nominal = time_sequence(nominal_geometries(nominal), lim, p.timing, self.v_i,
                                        0.0, [False] * (len(nominal) - 1) + [True])
                v_f = 0.0
        final = following is None and not rest
        end_pose = nominal[-1].geometry.pose(np.array([1.0]))[0]
        commit = Commit(self.sequence, self.s_i, tuple(nominal), tuple(stop), length, final,
                        end_pose)
        self.sequence += 1
        self.s_i += commit.nominal_duration
        self.v_i = v_f
        self.done = final
        return ControllerOutput(ControllerState.COMMITTED, commit, length)

    def _entry_cap(self, ahead: Sequence[PathPiece]) -> float:
        """Largest speed at which the pieces ahead can be entered and the robot still stop
        within them: a backward pass over the pieces up to a stopping distance from v_m (or
        the next cusp or turn), plus the rule's ``v <= sqrt((2/3)·a_m·ℓ_next)``."""
        p = self.params
        lim = p.limits
        window: list[Geometry] = []
        travelled = 0.0
        horizon = stopping_length(lim.v_max, lim.a_max)
        for k, piece in enumerate(ahead):
            if piece.kind is PieceKind.TURN:
                break
            geos = self._geometries(piece)
            window.extend(geos)
            travelled += piece.abs_length
            cusp = k + 1 < len(ahead) and is_cusp(piece, ahead[k + 1])
            if travelled >= horizon or cusp:
                break
        cap = 0.0
        for geometry in reversed(window):
            cap = entry_cap(geometry, cap, lim, p.timing)[0]
        rule = math.sqrt(2.0 / 3.0 * lim.a_max * ahead[0].abs_length) if ahead else 0.0
        # the band ahead keeps moving until it is fixed: keep a margin on the look-ahead
        return min(lim.v_max, p.look_ahead_margin * cap, rule)

    def _cut(
        self, piece: PathPiece, geos: Sequence[Geometry], timed: Sequence[TimedPiece]
    ) -> tuple[list[TimedPiece], float, list[Geometry]]:
        """The fixed part (timed), its length along the band's path, and what remains."""
        p = self.params
        lim = p.limits
        if piece.kind is PieceKind.TURN:
            return list(timed), 0.0, []
        if piece.kind is not PieceKind.STRAIGHT:
            # an arc: its first Bézier sub-curve (zero curvature at both ends)
            first = geos[0]
            assert isinstance(first, CurveGeometry)
            return [timed[0]], first.piece.source.abs_length, list(geos[1:])
        extent = piece.abs_length
        length = max(stopping_length(self.v_i, lim.a_max), p.min_part_length)
        if length >= extent or extent - length < stopping_length(lim.v_max, lim.a_max):
            return list(timed), extent, []
        seg = timed[0]
        geometry = seg.geometry
        assert isinstance(geometry, CurveGeometry)
        fraction = length / extent
        s_cut = seg.law.time_at(fraction)
        head_curve, tail_curve = geometry.piece.curve.split(fraction)
        head_piece, tail_piece = piece.split(length)
        head = CurveGeometry(CurvePiece(head_curve, geometry.direction, head_piece))
        _, speed, _ = seg.law.evaluate(np.array([s_cut]))
        v_cut = float(speed[0]) * extent
        part = TimedPiece(head, seg.law.restricted(s_cut, fraction), seg.v_start, v_cut,
                          seg.phi_max)
        tail = CurveGeometry(CurvePiece(tail_curve, geometry.direction, tail_piece))
        return [part], length, [tail]

    def _stop_continuation(
        self, rest: Sequence[Geometry], following: Optional[PathPiece], v_f: float
    ) -> list[TimedPiece]:
        """Zero-final-speed curves after the part: the shortest stretch of at least
        (3/2)·v²/a_m (§7.3), lengthened while the law cannot brake within it; [] if the
        stretch before the next turn or cusp is not enough."""
        lim = self.params.limits
        ahead: list[Geometry] = list(rest)
        if following is not None and not (rest and following.kind is PieceKind.TURN):
            ahead.extend(self._geometries(following))
        usable: list[CurveGeometry] = []
        for geo in ahead:
            if not isinstance(geo, CurveGeometry):
                break  # a turn on the spot: the robot must be stopped before it
            if usable and geo.direction != usable[-1].direction:
                break  # a cusp
            usable.append(geo)
        total = float(sum(g.piece.source.abs_length for g in usable))
        need = stopping_length(v_f, lim.a_max)
        for factor in (1.0, 1.5, 2.0, 3.0, 4.0, 6.0):
            target = min(total, factor * need)
            chosen: list[Geometry] = []
            travelled = 0.0
            for geo in usable:
                extent = geo.piece.source.abs_length
                if (geo.piece.source.kind is PieceKind.STRAIGHT and travelled + extent > target
                        and target - travelled > 1e-6):
                    fraction = (target - travelled) / extent
                    head, _ = geo.piece.curve.split(fraction)
                    src, _ = geo.piece.source.split(target - travelled)
                    chosen.append(CurveGeometry(CurvePiece(head, geo.direction, src)))
                    travelled = target
                else:
                    chosen.append(geo)
                    travelled += extent
                if travelled >= target - 1e-9:
                    break
            if chosen:
                try:
                    return time_sequence(chosen, lim, self._stop_timing, v_f, 0.0)
                except InfeasibleTimingError:
                    pass
            if target >= total:
                break
        return []


# -- the command ------------------------------------------------------------------------------


class CommandState(enum.Enum):
    """State of the command's track request."""

    WAITING = "waiting"
    EXECUTING = "executing"
    STOPPING = "stopping"
    DONE = "done"


@dataclass(frozen=True)
class CommandSample:
    """The command's poster: reference and execution time.

    Attributes:
        state: waiting, executing a nominal part, executing a stop continuation, done.
        s_c: current execution time [s].
        pose: reference configuration [x, y, θ].
        v, w: reference speeds [m/s, rad/s].
        commit: sequence number of the part being executed (−1 before the first).
    """

    state: CommandState
    s_c: float
    pose: FloatArray
    v: float
    w: float
    commit: int


class CommandStage:
    """Executes committed parts in time order; falls back on the stop continuation."""

    def __init__(self, initial_pose: Union[Sequence[float], FloatArray]) -> None:
        self.pose = np.asarray(initial_pose, dtype=np.float64).reshape(3).copy()
        self.state = CommandState.WAITING
        self.s_c = 0.0
        self._queue: list[Commit] = []
        self._current: Optional[Commit] = None
        self._stop_start = 0.0

    def write(self, commit: Commit) -> None:
        """The controller's poster was written with ``commit``.

        Raises:
            ValueError: a commit that does not start where the committed execution ends.
        """
        if self.state is CommandState.DONE:
            return
        last = self._queue[-1] if self._queue else self._current
        if last is not None:
            expected = last.start_time + last.nominal_duration
            if abs(commit.start_time - expected) > 1e-6:
                raise ValueError(
                    f"commit {commit.sequence} starts at {commit.start_time:.6g} s, the "
                    f"committed execution ends at {expected:.6g} s"
                )
        self._queue.append(commit)
        if self.state is CommandState.WAITING and commit.ends_at_rest:
            self._current = self._queue.pop(0)
            self.state = CommandState.EXECUTING
            self.s_c = commit.start_time

    def restart(self) -> None:
        """A new track request after a stop: wait for a curve ending at rest."""
        self._queue.clear()
        self._current = None
        self.state = CommandState.WAITING

    @staticmethod
    def _locate(timed: Sequence[TimedPiece], s: float) -> tuple[TimedPiece, float]:
        for piece in timed:
            if s <= piece.duration:
                return piece, s
            s -= piece.duration
        return timed[-1], timed[-1].duration

    def _sample(self, timed: Sequence[TimedPiece], s: float) -> Profile:
        piece, local = self._locate(timed, s)
        return piece.sample(np.array([local]))

    def step(self, dt: float) -> CommandSample:
        """Advance the execution time by ``dt`` [s] and return the reference there."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f"dt must be finite and >= 0, got {dt!r}")
        if self.state in (CommandState.WAITING, CommandState.DONE) or self._current is None:
            return CommandSample(self.state, self.s_c, self.pose.copy(), 0.0, 0.0,
                                 self._current.sequence if self._current else -1)
        self.s_c += dt
        cur = self._current
        if self.state is CommandState.EXECUTING:
            end = cur.start_time + cur.nominal_duration
            if self.s_c >= end - 1e-12:
                if self._queue:
                    self._current = self._queue.pop(0)
                    cur = self._current
                elif cur.stop:
                    self.state = CommandState.STOPPING
                    self._stop_start = end
                else:
                    prof = self._sample(cur.nominal, cur.nominal_duration)
                    self.pose = prof.pose[0].copy()
                    self.state = CommandState.DONE
                    return CommandSample(self.state, self.s_c, self.pose.copy(), 0.0, 0.0,
                                         cur.sequence)
        if self.state is CommandState.STOPPING:
            local = self.s_c - self._stop_start
            total = float(sum(t.duration for t in cur.stop))
            prof = self._sample(cur.stop, min(local, total))
            self.pose = prof.pose[0].copy()
            if local >= total:
                self.state = CommandState.DONE
                return CommandSample(self.state, self.s_c, self.pose.copy(), 0.0, 0.0,
                                     cur.sequence)
            return CommandSample(self.state, self.s_c, self.pose.copy(), float(prof.v[0]),
                                 float(prof.w[0]), cur.sequence)
        prof = self._sample(cur.nominal, self.s_c - cur.start_time)
        self.pose = prof.pose[0].copy()
        return CommandSample(self.state, self.s_c, self.pose.copy(), float(prof.v[0]),
                             float(prof.w[0]), cur.sequence)

    @property
    def committed_until(self) -> float:
        """Execution time at which everything committed so far (nominal) ends [s]."""
        last = self._queue[-1] if self._queue else self._current
        return last.start_time + last.nominal_duration if last is not None else self.s_c



def execution_finished(controller: ExecutionController, command: CommandStage) -> bool:
    """The path is executed: the controller has nothing left and no curve will reach the
    command again.

    Usually the command ends DONE on the controller's final commit. After a stop on a
    continuation close to the goal, the caller restarts both (the command then waits for a
    curve ending at rest); the controller, finding no piece left, ends without one, and the
    command would wait for ever: that is finished too.
    """
    return controller.done and command.state in (CommandState.DONE, CommandState.WAITING)

__all__ = [
    "STOP_FACTOR",
    "CommandSample",
    "CommandStage",
    "CommandState",
    "Commit",
    "ControllerOutput",
    "ControllerParams",
    "ControllerState",
    "ExecutionController",
    "entry_cap",
    "execution_finished",
    "geometries_of",
    "stopping_length",
    "time_path",
    "time_sequence",
    "total_duration",
]
