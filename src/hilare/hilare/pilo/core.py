"""Pilo's core: the time-optimal speed profile of a trajectory and its set-points f(t).

[K] §2.2.1 (Fig. 2.1; digest ``seed-part1-avoid.md`` §4.2, §6): the pilot parameterises the
trajectory's primitives with ``v_max``, ``a_max`` and ``dt`` and emits a time-indexed sequence of
set-points f(t), each a pose (x, y, θ), velocities (v, ω) and accelerations. This module is that
parameterisation; :mod:`hilare.pilo.primitives` and :mod:`hilare.pilo.trajectory` hold the
geometry, :mod:`hilare.pilo.paths` builds trajectories from polylines and dictionaries. Every
public name of those modules is re-exported here.

**Limits along the path** (our derivation; [K] names the limits only). With u = |v|² along the
travelled distance s, ā = d|v|/dt = ½ du/ds, κ(s) = dθ/ds and κ' = dκ/ds:

    |v| ≤ v_max                                   (speed)
    |ā| ≤ a_max                                   (acceleration)
    |ω| = |κ|·|v| ≤ ω_max   ⇒  u ≤ ω_max²/κ²       (turn rate, ω = κ|v|)
    |α| = |dω/dt| = |κ'·u + κ·ā| ≤ α_max          (angular acceleration: dω/dt = κ̇|v| + κ ā,
                                                   κ̇ = κ'·|v|; on lines and arcs κ' = 0)

**Discretisation.** Each run (a stretch travelled in one direction without a stop: stops are
at cusps, around turns on the spot and at the end) is cut into intervals of at most
``grid_step`` metres, each inside one piece, with a constant ā per interval, so u is linear in
s there. κ is linear in s inside a piece, hence α = κ'·u + κ·ā is linear over an interval too
and bounding it at both ends bounds it everywhere. In the variables of the interval's start
(u_i, ā) every bound is linear; so is it in those of its end, u_{i+1} = u_i + 2·h·ā.

**Passes** (forward-backward over the s-grid, as in time-optimal path parameterisation):
node caps c_i (speed, turn rate, α at ā = 0, curvature jumps), then backward
B_i = min(c_i, B_{i+1} − 2h·ā_lo(B_{i+1})) from B_N = 0 with the lower acceleration bound in
end variables, then forward F_{i+1} = min(B_{i+1}, F_i + 2h·ā_hi(F_i)) from F_0 = 0 with the
upper bound in start variables. The result satisfies every bound of every interval: the upper
ones by the forward step, the lower ones because F_i ≤ B_i. A bound whose ā coefficient changes
sign between the two sets of variables (only next to κ = 0) is enforced by a slightly lower
node cap instead.

**Curvature jumps** (line meeting arc): ω jumps by Δκ·|v|. We cap |v| there at
α_max·dt/Δκ, so that the jump fits in one control period of ``dt`` at α_max, the change Loco's
saturation lets through in one period ([K] §1.7.5; :func:`hilare.models.kinematics.saturate`).
The ``alpha`` field of a set-point is the finite value on either side; the jump is not in it.

**Turns on the spot** get their own angular trapezoid (ω_max, α_max); v = 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray, Pose2D, wrap_angles
from hilare.models.kinematics import KinematicLimits, LimitsLike
from hilare.pilo.paths import (
    CornerBlend,
    corner_blends,
    primitive_from_dict,
    trajectory_from_dicts,
    trajectory_from_poses,
    trajectory_to_dicts,
)
from hilare.pilo.primitives import (
    Anticlothoid,
    Arc,
    Clothoid,
    Line,
    PathPiece,
    Primitive,
    Turn,
)
from hilare.pilo.trajectory import CurvatureJump, Trajectory

__all__ = [
    "DEFAULT_DT",
    "GRID_STEP",
    "Anticlothoid",
    "Arc",
    "Clothoid",
    "CornerBlend",
    "CurvatureJump",
    "Line",
    "PathPiece",
    "Primitive",
    "SetPoint",
    "SetPointArrays",
    "TimedTrajectory",
    "Trajectory",
    "Turn",
    "corner_blends",
    "parameterise",
    "primitive_from_dict",
    "trajectory_from_dicts",
    "trajectory_from_poses",
    "trajectory_to_dicts",
]

DEFAULT_DT = 0.05
"""Control period [s] (digest ``seed-part1-avoid.md`` §8, proposal)."""
GRID_STEP = 0.02
"""Longest interval of the s-grid [m]."""
MIN_INTERVALS = 8
"""Fewest intervals per piece."""
TIME_EPS = 1e-9
"""Times [s] closer than this are the same instant."""


@dataclass(frozen=True)
class SetPoint:
    """One set-point of f(t) ([K] §2.2.1): pose, velocities and accelerations at time ``t``.

    Attributes:
        t: time since the start of the trajectory [s].
        x, y, theta: pose in the trajectory's frame [m, m, rad]; θ in [-π, π).
        v, w: signed linear speed (< 0 backing up) and turn rate [m/s, rad/s].
        a, alpha: dv/dt and dω/dt [m/s², rad/s²].
        s: travelled distance since the start [m] (increases when backing up too).
        last: True for the final set-point (at rest at the end).
    """

    t: float
    x: float
    y: float
    theta: float
    v: float
    w: float
    a: float
    alpha: float
    s: float
    last: bool = False

    @property
    def pose(self) -> Pose2D:
        """``(x, y, theta)`` as a :class:`Pose2D`."""
        return Pose2D(self.x, self.y, self.theta)


@dataclass(frozen=True)
class SetPointArrays:
    """Set-points as arrays of equal length (the fields of :class:`SetPoint`)."""

    t: FloatArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v: FloatArray
    w: FloatArray
    a: FloatArray
    alpha: FloatArray
    s: FloatArray
    last: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)

    def to_list(self) -> list[SetPoint]:
        """One :class:`SetPoint` per sample."""
        columns = (self.t, self.x, self.y, self.theta, self.v, self.w, self.a, self.alpha, self.s)
        rows = zip(*(c.tolist() for c in columns), self.last.tolist(), strict=True)
        return [SetPoint(*row) for row in rows]


@dataclass(frozen=True)
class _Run:
    """One stretch travelled in one direction from rest to rest, on an s-grid."""

    t0: float
    direction: float
    s: FloatArray  # node distances along the trajectory [m], N + 1
    v: FloatArray  # node speeds |v| [m/s], N + 1
    t: FloatArray  # node times since t0 [s], N + 1
    a: FloatArray  # d|v|/dt of each interval [m/s²], N
    piece: np.ndarray  # piece index of each interval, N

    @property
    def duration(self) -> float:
        return float(self.t[-1])


@dataclass(frozen=True)
class _Spin:
    """A turn on the spot: angular trapezoid (or triangle)."""

    t0: float
    index: int
    angle: float
    w_peak: float  # [rad/s], > 0
    ramp: float  # acceleration (and deceleration) time [s]
    cruise: float  # time at w_peak [s]
    alpha: float  # [rad/s²]

    @property
    def duration(self) -> float:
        return 2.0 * self.ramp + self.cruise

    def rotation(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """|angle turned|, |ω| and signed-free α (+ ramp up, − ramp down) at times ``tau``."""
        ramp, cruise, w_peak, alpha = self.ramp, self.cruise, self.w_peak, self.alpha
        tau = np.clip(tau, 0.0, self.duration)
        up = tau < ramp
        down = tau > ramp + cruise
        back = self.duration - tau
        turned = np.where(
            up,
            0.5 * alpha * tau**2,
            np.where(down, abs(self.angle) - 0.5 * alpha * back**2,
                     0.5 * alpha * ramp**2 + w_peak * (tau - ramp)),
        )
        rate = np.where(up, alpha * tau, np.where(down, alpha * back, w_peak))
        accel = np.where(up, alpha, np.where(down, -alpha, 0.0))
        return turned, rate, accel


_Phase = Union[_Run, _Spin]


class TimedTrajectory:
    """A trajectory with its speed profile: f(t) for t in [0, duration].

    Built by :func:`parameterise`. ``limits`` are the limits the profile respects (``v_max``
    possibly lowered by the caller).
    """

    def __init__(
        self,
        trajectory: Trajectory,
        limits: KinematicLimits,
        dt: float,
        phases: Sequence[_Phase],
    ) -> None:
        self.trajectory = trajectory
        self.limits = limits
        self.dt = dt
        self._phases = tuple(phases)
        self._phase_starts = np.array([p.t0 for p in self._phases])
        last = self._phases[-1]
        self.duration = last.t0 + last.duration
        """Time from rest at the start to rest at the end [s]."""

    def __repr__(self) -> str:
        return (
            f"TimedTrajectory(length={self.trajectory.length:.3f} m, "
            f"duration={self.duration:.3f} s, phases={len(self._phases)})"
        )

    @property
    def stop_times(self) -> list[float]:
        """Times at which the robot is at rest [s]: start, cusps, around turns, end."""
        times = [p.t0 for p in self._phases]
        times.append(self.duration)
        return sorted(set(times))

    def sample_times(self, times: ArrayLike) -> SetPointArrays:
        """Set-points at ``times`` [s]; times at or past ``duration`` give the final one.

        Raises:
            ValueError: a negative or non-finite time.
        """
        t = np.atleast_1d(np.asarray(times, dtype=np.float64))
        if not np.all(np.isfinite(t)) or np.any(t < 0.0):
            raise ValueError("TimedTrajectory: times must be finite and >= 0")
        n = t.size
        cols = {name: np.zeros(n) for name in ("x", "y", "theta", "v", "w", "a", "alpha", "s")}
        phase_of = np.clip(np.searchsorted(self._phase_starts, t, side="right") - 1, 0, None)
        for k in np.unique(phase_of):
            mask = phase_of == k
            phase = self._phases[int(k)]
            tau = t[mask] - phase.t0
            if isinstance(phase, _Run):
                self._fill_run(phase, tau, mask, cols)
            else:
                self._fill_spin(phase, tau, mask, cols)
        last = t >= self.duration - TIME_EPS
        end = self.trajectory.end_pose
        for name, value in (("x", end.x), ("y", end.y), ("theta", end.theta), ("v", 0.0),
                            ("w", 0.0), ("a", 0.0), ("alpha", 0.0),
                            ("s", self.trajectory.length)):
            cols[name][last] = value
        cols["theta"] = wrap_angles(cols["theta"])
        return SetPointArrays(t=np.minimum(t, self.duration) if n else t, last=last, **cols)

    def _fill_run(
        self, run: _Run, tau: FloatArray, mask: np.ndarray, cols: dict[str, FloatArray]
    ) -> None:
        i = np.clip(np.searchsorted(run.t, tau, side="right") - 1, 0, run.a.size - 1)
        d_tau = np.clip(tau - run.t[i], 0.0, run.t[i + 1] - run.t[i])
        accel = run.a[i]
        speed = np.maximum(run.v[i] + accel * d_tau, 0.0)
        s = np.minimum(run.s[i] + run.v[i] * d_tau + 0.5 * accel * d_tau**2, run.s[i + 1])
        pieces = run.piece[i]
        out = {name: np.zeros(tau.size) for name in ("x", "y", "theta", "w", "alpha")}
        traj = self.trajectory
        for index in np.unique(pieces):
            sel = pieces == index
            piece = traj.pieces[int(index)]
            assert isinstance(piece, PathPiece)
            u = np.clip(s[sel] - traj.piece_distances[index], 0.0, piece.length)
            poses = traj.piece_poses(int(index), u)
            kappa = piece.curvature(u)
            out["x"][sel], out["y"][sel], out["theta"][sel] = poses.T
            out["w"][sel] = kappa * speed[sel]  # ω = κ|v|
            # α = κ'·|v|² + κ·d|v|/dt (module docstring)
            out["alpha"][sel] = piece.curvature_rate * speed[sel] ** 2 + kappa * accel[sel]
        for name, values in out.items():
            cols[name][mask] = values
        cols["v"][mask] = run.direction * speed
        cols["a"][mask] = run.direction * accel
        cols["s"][mask] = s

    def _fill_spin(
        self, spin: _Spin, tau: FloatArray, mask: np.ndarray, cols: dict[str, FloatArray]
    ) -> None:
        turned, rate, accel = spin.rotation(tau)
        sign = math.copysign(1.0, spin.angle)
        start = self.trajectory.piece_starts[spin.index]
        cols["x"][mask] = start.x
        cols["y"][mask] = start.y
        cols["theta"][mask] = start.theta + sign * turned
        cols["v"][mask] = 0.0
        cols["w"][mask] = sign * rate
        cols["a"][mask] = 0.0
        cols["alpha"][mask] = sign * accel
        cols["s"][mask] = self.trajectory.piece_distances[spin.index]

    def setpoint_at(self, t: float) -> SetPoint:
        """The set-point at time ``t`` [s] (the final one, ``last=True``, from ``duration`` on).

        Raises:
            ValueError: ``t`` negative or not finite.
        """
        return self.sample_times([t]).to_list()[0]

    def sample(self, dt: Optional[float] = None) -> SetPointArrays:
        """Set-points every ``dt`` [s] (default: the profile's ``dt``) from 0, plus the final
        one at ``duration``."""
        step = self.dt if dt is None else _check_dt(dt)
        count = math.ceil((self.duration - TIME_EPS) / step)
        times = np.append(np.arange(count) * step, self.duration)
        return self.sample_times(times)

    def setpoints(self, dt: Optional[float] = None) -> list[SetPoint]:
        """:meth:`sample` as a list of :class:`SetPoint` (the last has ``last=True``, v = ω = 0)."""
        return self.sample(dt).to_list()


def _check_dt(dt: float) -> float:
    if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and math.isfinite(dt)
                                    and dt > 0.0):
        raise ValueError(f"dt must be a finite number > 0 [s], got {dt!r}")
    return float(dt)


def _checked_limits(limits: LimitsLike, v_max: Optional[float]) -> KinematicLimits:
    values = {}
    for name in ("v_max", "w_max", "a_max", "alpha_max"):
        value = getattr(limits, name, None)
        if not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"parameterise: limits.{name} must be finite and > 0, got {value!r}")
        values[name] = float(value)
    if v_max is not None:
        if not (isinstance(v_max, (int, float)) and math.isfinite(v_max) and v_max > 0.0):
            raise ValueError(f"parameterise: v_max must be finite and > 0, got {v_max!r}")
        if v_max > values["v_max"]:
            raise ValueError(
                f"parameterise: v_max {v_max} exceeds the limit {values['v_max']}"
            )
        values["v_max"] = float(v_max)
    return KinematicLimits(**values)


# --- one run: grid, caps, passes -------------------------------------------------------------
@dataclass
class _Grid:
    s: FloatArray  # node distances, N + 1
    h: FloatArray  # interval lengths, N
    k0: FloatArray  # κ at each interval's start (inside its piece), N
    k1: FloatArray  # κ at each interval's end, N
    rate: FloatArray  # κ' of each interval's piece, N
    piece: np.ndarray  # piece index, N
    spans: list[tuple[int, int, int]]  # (piece index, first interval, end interval)


def _grid(trajectory: Trajectory, indices: Sequence[int], grid_step: float,
          limits: KinematicLimits) -> _Grid:
    s_parts, k_parts, piece_parts, spans = [], [], [], []
    first = 0
    for index in indices:
        piece = trajectory.pieces[index]
        assert isinstance(piece, PathPiece)
        count = max(MIN_INTERVALS, math.ceil(piece.length / grid_step))
        # keep |κ| < 2h|κ'| rare and mild: h ≤ α_max / (4 a_max |κ'|) (see _caps)
        rate = abs(piece.curvature_rate)
        if rate > 0.0:
            count = max(count, math.ceil(piece.length * 4.0 * limits.a_max * rate
                                         / limits.alpha_max))
        u = np.linspace(0.0, piece.length, count + 1)
        kappa = piece.curvature(u)
        s_parts.append(trajectory.piece_distances[index] + u[:-1])
        k_parts.append((kappa[:-1], kappa[1:]))
        piece_parts.append(np.full(count, index, dtype=np.int64))
        spans.append((index, first, first + count))
        first += count
    last = trajectory.pieces[indices[-1]]
    s_end = trajectory.piece_distances[indices[-1]] + last.length
    s = np.append(np.concatenate(s_parts), s_end)
    k0 = np.concatenate([k[0] for k in k_parts])
    k1 = np.concatenate([k[1] for k in k_parts])
    piece_of = np.concatenate(piece_parts)
    rates = np.zeros(piece_of.size)
    for index, first_interval, end_interval in spans:
        piece = trajectory.pieces[index]
        assert isinstance(piece, PathPiece)
        rates[first_interval:end_interval] = piece.curvature_rate
    return _Grid(s, np.diff(s), k0, k1, rates, piece_of, spans)


def _caps(grid: _Grid, trajectory: Trajectory, limits: KinematicLimits, dt: float) -> FloatArray:
    """Upper bounds of u = |v|² at the nodes (module docstring)."""
    n = grid.h.size
    caps = np.full(n + 1, limits.v_max**2)
    w2 = limits.w_max**2
    with np.errstate(divide="ignore"):
        # turn rate: u ≤ ω_max²/κ² with the interval's largest |κ| (at one end: κ is linear)
        # at both its ends, so that κ²u stays below ω_max² inside it too
        turn_rate = w2 / np.maximum(grid.k0**2, grid.k1**2)
        caps[:-1] = np.minimum(caps[:-1], turn_rate)
        caps[1:] = np.minimum(caps[1:], turn_rate)
        # α with ā = 0: κ'·u ≤ α_max, so that ā = 0 is always admissible
        static = limits.alpha_max / np.abs(grid.rate)
    caps[:-1] = np.minimum(caps[:-1], static)
    caps[1:] = np.minimum(caps[1:], static)
    # bounds whose ā coefficient flips sign between start and end variables: make them hold
    # for any |ā| ≤ a_max, u_i ≤ (α_max − |c_a|·a_max)/|κ'|
    two_h_rate = 2.0 * grid.h * grid.rate
    for start_coef, end_coef in ((grid.k0, grid.k0 - two_h_rate), (grid.k1 + two_h_rate, grid.k1)):
        flips = start_coef * end_coef < 0.0
        if np.any(flips):
            bound = (limits.alpha_max - np.abs(start_coef[flips]) * limits.a_max) / np.abs(
                grid.rate[flips])
            caps[:-1][flips] = np.minimum(caps[:-1][flips], np.maximum(bound, 0.0))
    # curvature jumps passed at speed: Δκ·|v| ≤ α_max·dt
    for _, first, _ in grid.spans[1:]:
        jump = abs(grid.k0[first] - grid.k1[first - 1])
        if jump > 0.0:
            caps[first] = min(caps[first], (limits.alpha_max * dt / jump) ** 2)
    caps[0] = 0.0
    caps[-1] = 0.0
    return caps


def _accel_hi(u: float, h: float, k0: float, k1: float, rate: float,
              limits: KinematicLimits) -> float:
    """Largest ā on an interval starting at u = |v|² (start variables)."""
    best = limits.a_max
    alpha = limits.alpha_max
    # α at the start: κ'·u + κ0·ā ; at the end: κ'·u + (κ1 + 2hκ')·ā
    for coef in (k0, k1 + 2.0 * h * rate):
        if coef > 0.0:
            best = min(best, (alpha - rate * u) / coef)
        elif coef < 0.0:
            best = min(best, (-alpha - rate * u) / coef)
    return best


def _accel_lo_end(u_end: float, h: float, k0: float, k1: float, rate: float,
                  limits: KinematicLimits) -> float:
    """Smallest ā on an interval ending at u = |v|² (end variables)."""
    best = -limits.a_max
    alpha = limits.alpha_max
    # α at the start: κ'·u_end + (κ0 − 2hκ')·ā ; at the end: κ'·u_end + κ1·ā
    for coef in (k0 - 2.0 * h * rate, k1):
        if coef > 0.0:
            best = max(best, (-alpha - rate * u_end) / coef)
        elif coef < 0.0:
            best = max(best, (alpha - rate * u_end) / coef)
    return best


def _constant_bound(k: float, limits: KinematicLimits) -> float:
    """|ā| bound on a line or an arc: a_max, and α = κ·ā ≤ α_max."""
    return limits.a_max if k == 0.0 else min(limits.a_max, limits.alpha_max / abs(k))


def _backward(grid: _Grid, caps: FloatArray, limits: KinematicLimits) -> FloatArray:
    b = caps.copy()
    b[-1] = caps[-1]
    for _, first, end in reversed(grid.spans):
        rate = grid.rate[first]
        if rate == 0.0:
            # B_n = min_{p ≥ n} (C_p + 2A(s_p − s_n)), C_end = B_end already final
            bound = _constant_bound(float(grid.k0[first]), limits)
            s = grid.s[first:end + 1]
            vals = b[first:end + 1] + 2.0 * bound * s
            b[first:end + 1] = np.minimum.accumulate(vals[::-1])[::-1] - 2.0 * bound * s
            continue
        for i in range(end - 1, first - 1, -1):
            h = float(grid.h[i])
            lo = _accel_lo_end(float(b[i + 1]), h, float(grid.k0[i]), float(grid.k1[i]),
                               float(rate), limits)
            b[i] = min(float(caps[i]), float(b[i + 1]) - 2.0 * h * min(lo, 0.0))
    return np.maximum(b, 0.0)


def _forward(grid: _Grid, back: FloatArray, limits: KinematicLimits) -> FloatArray:
    f = back.copy()
    f[0] = 0.0
    for _, first, end in grid.spans:
        rate = grid.rate[first]
        if rate == 0.0:
            bound = _constant_bound(float(grid.k0[first]), limits)
            s = grid.s[first:end + 1]
            vals = f[first:end + 1] - 2.0 * bound * s  # f[first] already final
            f[first:end + 1] = np.minimum.accumulate(vals) + 2.0 * bound * s
            continue
        for i in range(first, end):
            h = float(grid.h[i])
            hi = _accel_hi(float(f[i]), h, float(grid.k0[i]), float(grid.k1[i]),
                           float(rate), limits)
            f[i + 1] = min(float(back[i + 1]), float(f[i]) + 2.0 * h * max(hi, 0.0))
    return np.maximum(f, 0.0)


def _run(trajectory: Trajectory, indices: Sequence[int], t0: float, limits: KinematicLimits,
         dt: float, grid_step: float) -> _Run:
    grid = _grid(trajectory, indices, grid_step, limits)
    caps = _caps(grid, trajectory, limits, dt)
    u = _forward(grid, _backward(grid, caps, limits), limits)
    v = np.sqrt(u)
    accel = (u[1:] - u[:-1]) / (2.0 * grid.h)
    # constant ā per interval: the mean speed is (v_i + v_{i+1})/2
    times = np.concatenate([[0.0], np.cumsum(2.0 * grid.h / (v[:-1] + v[1:]))])
    piece = trajectory.pieces[indices[0]]
    assert isinstance(piece, PathPiece)
    return _Run(t0, piece.direction, grid.s, v, times, accel, grid.piece)


def _spin(index: int, angle: float, t0: float, limits: KinematicLimits) -> _Spin:
    """Angular trapezoid: ramps at α_max to ω_max, or a triangle when |angle| < ω_max²/α_max."""
    w_max, alpha = limits.w_max, limits.alpha_max
    size = abs(angle)
    if size >= w_max**2 / alpha:
        ramp = w_max / alpha
        return _Spin(t0, index, angle, w_max, ramp, (size - w_max**2 / alpha) / w_max, alpha)
    w_peak = math.sqrt(size * alpha)
    return _Spin(t0, index, angle, w_peak, w_peak / alpha, 0.0, alpha)


def parameterise(
    trajectory: Trajectory,
    limits: LimitsLike,
    v_max: Optional[float] = None,
    dt: float = DEFAULT_DT,
    grid_step: float = GRID_STEP,
) -> TimedTrajectory:
    """The time-optimal speed profile of ``trajectory`` under ``limits`` (module docstring).

    Args:
        trajectory: the geometry.
        limits: ``v_max``, ``w_max``, ``a_max``, ``alpha_max`` (a :class:`KinematicLimits` or a
            robot profile), all finite and > 0.
        v_max: a lower speed limit for this trajectory [m/s] (≤ ``limits.v_max``).
        dt: control period [s]: curvature jumps are passed slowly enough for ω to jump by at
            most α_max·dt; also the default sampling period.
        grid_step: longest interval of the s-grid [m].

    Returns:
        The timed trajectory, at rest at its start, at each cusp, around each turn on the spot
        and at its end.

    Raises:
        ValueError: bad limits, ``v_max``, ``dt`` or ``grid_step``.
    """
    if not isinstance(trajectory, Trajectory):
        raise ValueError(f"parameterise: expected a Trajectory, got {type(trajectory).__name__}")
    checked = _checked_limits(limits, v_max)
    dt = _check_dt(dt)
    if not (isinstance(grid_step, (int, float)) and math.isfinite(grid_step) and grid_step > 0):
        raise ValueError(f"parameterise: grid_step must be finite and > 0, got {grid_step!r}")
    phases: list[_Phase] = []
    t0 = 0.0
    run: list[int] = []

    def close_run() -> None:
        nonlocal t0
        if run:
            phase = _run(trajectory, run, t0, checked, dt, float(grid_step))
            phases.append(phase)
            t0 += phase.duration
            run.clear()

    for index, piece in enumerate(trajectory.pieces):
        if isinstance(piece, Turn):
            close_run()
            spin = _spin(index, piece.angle, t0, checked)
            phases.append(spin)
            t0 += spin.duration
        else:
            if run and not trajectory.moving_junction(index):
                close_run()
            run.append(index)
    close_run()
    return TimedTrajectory(trajectory, checked, dt, phases)
