"""From forces at the control point to (v, ω), speed profiles, and the local-minimum monitor.

Force → command (Chapter 3's dynamic reading of §1.7.5, digest §1.2 proposal): a unit mass sits
at the control point ``P_c`` (``l_c`` ahead of the axle centre) and a unit inertia turns about
the axle centre. With ``q̇ = v R + l_c ω R⊥`` (eqs. 3.5-3.8), a force ``F = (F_x, F_y)`` at
``P_c`` in the robot frame and a torque ``Γ`` give

    v̇ = F_x ,    ω̇ = F_y / l_c + Γ

integrated over one cycle and saturated as in §1.7.5 (acceleration bound, then speed bound:
:func:`hilare.models.kinematics.saturate`). Damping terms (``−K q̇``, §3.2 "dissipative term")
are the caller's, since each action has its own gains and frame.

Local minimum (§1.7.6, the drift-free variant of eq. 1.23): the robot is trapped when, over a
window ``T``, it travelled less than ``S_min`` and turned less than ``θ_min`` while the task
is not achieved.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from hilare.models.geometry import FloatArray, wrap_angle
from hilare.models.kinematics import saturate
from hilare_sbc.body import RobotModel


def control_point_velocity(v: float, w: float, control_point: float) -> FloatArray:
    """``q̇`` in the robot frame: ``(v, l_c ω)`` (eq. 3.6 at θ = 0)."""
    return np.array([v, control_point * w])


class ForceIntegrator:
    """The dynamic force-to-speed law with the robot's saturations; holds (v, ω)."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.v = 0.0
        self.w = 0.0

    def reset(self, v: float = 0.0, w: float = 0.0) -> None:
        """Restart from the speeds (v, ω)."""
        self.v, self.w = v, w

    def step(
        self,
        force: FloatArray,
        torque: float,
        dt: float,
        lock_v: bool = False,
        lock_w: bool = False,
    ) -> tuple[float, float]:
        """Integrate one cycle: ``v̇ = F_x``, ``ω̇ = F_y / l_c + Γ``; then saturate.

        ``lock_v`` / ``lock_w`` hold that speed at 0 (Parallelize's pure rotation j4; a pure
        translation): the speed is still brought to 0 within the acceleration bound.
        """
        fx, fy = float(force[0]), float(force[1])
        if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(torque)):
            # an infinite barrier means "do not go there at all": push as hard as allowed
            fx = _finite(fx)
            fy = _finite(fy)
            torque = _finite(torque)
        a_v = fx
        a_w = fy / self.robot.control_point + torque
        v_cmd = 0.0 if lock_v else self.v + a_v * dt
        w_cmd = 0.0 if lock_w else self.w + a_w * dt
        self.v, self.w = saturate(self.v, self.w, v_cmd, w_cmd, dt, self.robot.limits)
        return self.v, self.w

    def command(self, v_cmd: float, w_cmd: float, dt: float) -> tuple[float, float]:
        """Aim at a speed set-point directly (free-space moves), with the same saturations."""
        self.v, self.w = saturate(self.v, self.w, v_cmd, w_cmd, dt, self.robot.limits)
        return self.v, self.w

    def damp(self, gain: float, dt: float) -> tuple[float, float]:
        """Damping only (``F = −k q̇``, ``Γ = −k ω``): the smooth stop of a failure or an abort."""
        return self.step(
            np.array([-gain * self.v, -gain * self.robot.control_point * self.w]),
            0.0, dt,
        )


_FINITE_LIMIT = 1e6


def _finite(x: float) -> float:
    if math.isnan(x):
        return 0.0
    return max(-_FINITE_LIMIT, min(_FINITE_LIMIT, x))


def braking_speed(remaining: float, speed_limit: float, deceleration: float, dt: float) -> float:
    """Largest speed (signed like ``remaining``) from which the robot still stops within
    ``remaining`` under ``deceleration``: ``min(v_lim, √(2 a |e|), |e|/dt)``.

    The discrete last term keeps the final step from overshooting.
    """
    e = abs(remaining)
    speed = min(speed_limit, math.sqrt(2.0 * deceleration * e), e / dt if dt > 0 else e)
    return math.copysign(speed, remaining)


class RotationCounter:
    """Rotation accumulated since a reference heading (unwrapped: turns may exceed π)."""

    def __init__(self, theta: float) -> None:
        self.last = theta
        self.total = 0.0

    def update(self, theta: float) -> float:
        """Account for the new heading [rad]; returns the total rotation [rad]."""
        self.total += wrap_angle(theta - self.last)
        self.last = theta
        return self.total


@dataclass(frozen=True)
class LocalMinimumParams:
    """Tunables of the local-minimum monitor (§1.7.6; digest §7 proposal).

    Attributes:
        window: ``T`` [s], the history judged.
        min_travel: ``S_min`` [m]: less path than this over ``T`` is "not moving".
        min_rotation: [rad]: less rotation than this over ``T`` is "not turning".
    """

    window: float = 3.0
    min_travel: float = 0.05
    min_rotation: float = 0.05

    def __post_init__(self) -> None:
        for name in ("window", "min_travel", "min_rotation"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"local minimum {name} must be > 0, got {value!r}")


class LocalMinimumMonitor:
    """Raises when the last ``window`` seconds held less than ``min_travel`` and
    ``min_rotation`` (eq. 1.23 variant: ``∫|v|dt < S_min`` over ``T``)."""

    def __init__(self, params: LocalMinimumParams) -> None:
        self.params = params
        self._history: deque[tuple[float, float, float]] = deque()
        self._travel = 0.0
        self._rotation = 0.0
        self._start: float | None = None

    def reset(self, now: float) -> None:
        """Forget the history; judging resumes one full window after ``now``."""
        self._history.clear()
        self._travel = self._rotation = 0.0
        self._start = now

    def update(self, v: float, w: float, dt: float, now: float) -> bool:
        """Account for one cycle; True when the robot is trapped."""
        if self._start is None:
            self._start = now - dt
        ds, dth = abs(v) * dt, abs(w) * dt
        self._history.append((now, ds, dth))
        self._travel += ds
        self._rotation += dth
        while self._history and self._history[0][0] <= now - self.params.window:
            _, old_ds, old_dth = self._history.popleft()
            self._travel -= old_ds
            self._rotation -= old_dth
        if now - self._start < self.params.window:
            return False
        return self._travel < self.params.min_travel and self._rotation < self.params.min_rotation


__all__ = [
    "ForceIntegrator",
    "LocalMinimumMonitor",
    "LocalMinimumParams",
    "RotationCounter",
    "braking_speed",
    "control_point_velocity",
]
