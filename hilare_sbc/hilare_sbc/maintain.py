"""SBC_MAINTAIN_POSITION: stay at a point while dodging obstacles that come near (thesis §3.4).

The thesis names the action in one sentence ("maintain the robot attracted to a certain
position while avoiding approaching obstacles", useful with several robots) and gives no
formula; this is the digest §3.5 proposal, built from Part I's terms:

    F = −K_g (q − q_g) / √(|q − q_g|² + R²)   attraction of eq. 1.21 (§1.7.3) on the control
                                              point q toward the held point q_g
        + F_rep                                the rotational repulsion of every perceived
                                              obstacle (eq. 1.16-1.19)
        − k_d q̇                                damping (§3.2 "dissipative term")
    Γ = Γ_rep

``K_g = v_cruise k_d`` (Annex C.2: the nearly constant far-field pull gives the return speed)
and ``R`` from the limit distance (:class:`~hilare_sbc.tunables.MaintainGains`). The held
point is the control point's position at the start, optionally offset in the start frame.

There is no natural end: without a duration the action runs until it is abandoned (ABORTED).
With a duration it replies ``DONE`` at its end when the control point is back within the
tolerance (at rest), else ``POSITION_LOST``; being pushed farther than ``max_displacement``
from the point ends it with ``POSITION_LOST`` at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.action import Action, check_finite, check_positive
from hilare_sbc.body import RobotModel
from hilare_sbc.control import control_point_velocity
from hilare_sbc.observation import Observation
from hilare_sbc.perception import build_percept, repulsion
from hilare_sbc.status import ActionStatus
from hilare_sbc.tunables import Tunables


def attraction_force(error: FloatArray, gain: float, softening: float) -> FloatArray:
    """Eq. 1.21: ``F_g = K_g e / √(|e|² + R²)`` with ``e = q_g − q`` (points to the goal)."""
    norm2 = float(error @ error)
    return np.asarray(gain * error / math.sqrt(norm2 + softening * softening))


def attraction_potential(distance: float, gain: float, softening: float) -> float:
    """``U_g = K_g √(d_g² + R²)`` (§1.7.3, the hyperboloid of revolution)."""
    return gain * math.sqrt(distance * distance + softening * softening)


@dataclass(frozen=True)
class MaintainPosition:
    """SBC_MAINTAIN_POSITION (proposal; the thesis names the action only, §3.4).

    Attributes:
        tolerance: the hold succeeds when the control point ends within this of the held
            point [m] (> 0).
        max_displacement: POSITION_LOST when pushed farther than this [m] (> tolerance).
        duration: hold this long [s] (> 0); None: until abandoned.
        dx, dy: the held point relative to the control point's start position, in the start
            frame of the robot [m] (0, 0: where it is).
    """

    tolerance: float = 0.05
    max_displacement: float = 1.0
    duration: Optional[float] = None
    dx: float = 0.0
    dy: float = 0.0

    def __post_init__(self) -> None:
        check_positive("MaintainPosition tolerance", self.tolerance)
        check_positive("MaintainPosition max_displacement", self.max_displacement)
        if self.max_displacement <= self.tolerance:
            raise ValueError(
                f"MaintainPosition max_displacement ({self.max_displacement!r}) must exceed "
                f"the tolerance ({self.tolerance!r})")
        if self.duration is not None:
            check_positive("MaintainPosition duration", self.duration)
        check_finite("MaintainPosition dx", self.dx)
        check_finite("MaintainPosition dy", self.dy)
        if math.hypot(self.dx, self.dy) >= self.max_displacement:
            raise ValueError("MaintainPosition (dx, dy) must lie within max_displacement of "
                             "the start")


class MaintainPositionAction(Action):
    """Executes :class:`MaintainPosition`."""

    request_name: ClassVar[str] = "SBC_MAINTAIN_POSITION"

    def __init__(self, request: MaintainPosition, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: MaintainPosition = request
        self._goal = np.zeros(2)
        self._max_error = 0.0

    def _begin(self, pose: Pose2D, now: float) -> None:
        l_c = self.robot.control_point
        start_frame = pose.transform_points(np.array([[l_c + self.spec.dx, self.spec.dy]]))
        self._goal = np.asarray(start_frame[0], dtype=np.float64)  # odom frame
        self._max_error = 0.0
        self.phase = "HOLD"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.maintain
        pose = observation.pose
        l_c = self.robot.control_point
        goal = pose.inverse().transform_points(self._goal[None, :])[0]  # robot frame
        error = goal - np.array([l_c, 0.0])
        distance = float(np.hypot(*error))
        force = attraction_force(error, g.gain, g.softening)
        force = force - g.damping * control_point_velocity(self.integrator.v,
                                                           self.integrator.w, l_c)
        percept = build_percept(observation, self.robot, self.tunables.perception)
        f_rep, t_rep, nearest = repulsion(percept, self.tunables.repulsion)
        self.integrator.step(force + f_rep, t_rep, dt)
        self._max_error = max(self._max_error, distance)
        elapsed = now - self.start_time
        self.info = {
            "error": distance,
            "max_error": self._max_error,
            "elapsed": elapsed,
            "nearest": nearest,
            "held_x": float(self._goal[0]),
            "held_y": float(self._goal[1]),
        }
        if distance > self.spec.max_displacement:
            self.finish(ActionStatus.POSITION_LOST,
                        f"pushed {distance:.2f} m from the held point (max "
                        f"{self.spec.max_displacement:.2f} m)")
        elif self.spec.duration is not None and elapsed >= self.spec.duration:
            if distance <= self.spec.tolerance and abs(self.integrator.v) <= g.rest_speed:
                self.finish(ActionStatus.DONE)
            else:
                self.finish(ActionStatus.POSITION_LOST,
                            f"{distance:.3f} m from the held point at the end of the hold "
                            f"(tolerance {self.spec.tolerance:.3f} m)")


__all__ = [
    "MaintainPosition",
    "MaintainPositionAction",
    "attraction_force",
    "attraction_potential",
]
