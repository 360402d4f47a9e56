"""Potential-well (local minimum) detection, [K] §1.7.6 (eq. 1.22, 1.23; digest §2.8).

A potential well is where attraction and repulsion cancel; the robot then oscillates around it
rather than stopping dead. [K] treats it as an **error** handed to the upper layer.

* Relative test (eq. 1.23, preferred by [K]: immune to global pose errors): the curvilinear
  displacement ``S = ∫ v dt`` over the last ``T`` seconds; a well when ``|S| < S_min``. The
  speed is signed (proposal), so a back-and-forth oscillation integrates to about zero.
* Absolute test (eq. 1.22): over the last ``n`` cycles the robot stayed inside a circle of
  radius ``r_p = v_max dt + ½ a_max dt² + ε_r`` and its heading inside a cone of half-angle
  ``θ_p = ω_max dt + ½ α_max dt² + ε_ω``. [K] leaves open whether ``dt`` is one cycle or the
  window; here it is the control period (one cycle), the reading that gives a small circle.

Both are suppressed during the first ``T`` seconds (or ``n`` cycles) after :meth:`reset` and
while the caller says the goal is within tolerance (proposal, digest §2.8).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from hilare.models.geometry import Pose2D
from hilare.models.kinematics import LimitsLike


class PotentialWellDetector:
    """Relative (eq. 1.23) and absolute (eq. 1.22) potential-well tests.

    Args:
        window: T [s] of eq. 1.23.
        s_min: S_min [m] of eq. 1.23.
        test: ``"relative"``, ``"absolute"`` or ``"both"`` (either fires).
        cycles: n of eq. 1.22.
        eps_r, eps_w: ε_r [m], ε_ω [rad] of eq. 1.22.
        limits: the robot's limits (eq. 1.22 radii); required for the absolute test.

    Raises:
        ValueError: a non-positive window, threshold or cycle count, an unknown test, or the
            absolute test without limits.
    """

    def __init__(
        self,
        window: float = 5.0,
        s_min: float = 0.10,
        test: str = "relative",
        cycles: int = 100,
        eps_r: float = 0.05,
        eps_w: float = 0.05,
        limits: LimitsLike | None = None,
    ) -> None:
        if not (math.isfinite(window) and window > 0.0):
            raise ValueError(f"window must be finite and > 0, got {window!r}")
        if not (math.isfinite(s_min) and s_min > 0.0):
            raise ValueError(f"s_min must be finite and > 0, got {s_min!r}")
        if test not in ("relative", "absolute", "both"):
            raise ValueError(f"test must be relative, absolute or both, got {test!r}")
        if cycles < 2:
            raise ValueError(f"cycles must be >= 2, got {cycles!r}")
        if test != "relative" and limits is None:
            raise ValueError("the absolute test (eq. 1.22) needs the robot's limits")
        self.window = window
        self.s_min = s_min
        self.test = test
        self.cycles = cycles
        self.eps_r = eps_r
        self.eps_w = eps_w
        self.limits = limits
        self._steps: deque[tuple[float, float]] = deque()   # (time, v·dt)
        self._poses: deque[Pose2D] = deque(maxlen=cycles)
        self._sum = 0.0
        self._start: float | None = None
        self.displacement = 0.0
        """``S`` of eq. 1.23 over the last window at the last update [m]."""

    def reset(self) -> None:
        """Forget the history; the next update starts a new suppression period."""
        self._steps.clear()
        self._poses.clear()
        self._sum = 0.0
        self._start = None
        self.displacement = 0.0

    def update(
        self, now: float, v: float, dt: float, pose: Pose2D | None = None, suppress: bool = False
    ) -> bool:
        """Account for one cycle at speed ``v`` [m/s] lasting ``dt`` [s]; True if a well is seen.

        Args:
            now: time at the end of the cycle [s].
            v: signed linear speed during the cycle [m/s].
            dt: cycle length [s].
            pose: the robot pose (needed by the absolute test only).
            suppress: do not signal (e.g. the goal is within tolerance); the history still grows.
        """
        if self._start is None:
            self._start = now - dt
        self._steps.append((now, v * dt))
        self._sum += v * dt
        horizon = now - self.window
        while self._steps and self._steps[0][0] <= horizon + 1e-12:
            self._sum -= self._steps.popleft()[1]
        self.displacement = self._sum
        if pose is not None:
            self._poses.append(pose)
        if suppress:
            return False
        return self.relative_well(now) or self.absolute_well(dt)

    def relative_well(self, now: float) -> bool:
        """Eq. 1.23: ``|∫ v dt| < S_min`` over a full window (after the first ``T`` seconds)."""
        if self.test == "absolute" or self._start is None:
            return False
        if now - self._start < self.window - 1e-9:
            return False
        return abs(self._sum) < self.s_min

    def absolute_well(self, dt: float) -> bool:
        """Eq. 1.22: the last ``n`` poses inside the circle ``r_p`` and the cone ``θ_p``."""
        if self.test == "relative" or self.limits is None or len(self._poses) < self.cycles:
            return False
        lim = self.limits
        r_p = lim.v_max * dt + 0.5 * lim.a_max * dt * dt + self.eps_r
        theta_p = lim.w_max * dt + 0.5 * lim.alpha_max * dt * dt + self.eps_w
        xy = np.array([[p.x, p.y] for p in self._poses])
        centre = xy.mean(axis=0)
        if float(np.hypot(*(xy - centre).T).max()) > r_p:
            return False
        headings = np.array([p.theta for p in self._poses])
        mean = math.atan2(float(np.sin(headings).mean()), float(np.cos(headings).mean()))
        spread = np.abs(np.mod(headings - mean + math.pi, 2.0 * math.pi) - math.pi)
        return bool(spread.max() <= theta_p)


__all__ = ["PotentialWellDetector"]
