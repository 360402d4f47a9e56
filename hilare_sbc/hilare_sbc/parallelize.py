"""SBC_PARALLELIZE: turn on the spot until parallel to the wall on the given side.

Thesis §3.3.2, eq. 3.3; digest §3.2. With α the robot heading relative to the wall line
(eq. 1.15, in ]−π/2, π/2[) and rot = ∫ω dt the rotation done since the start:

    Γ_α = −k_α α                        alignment (P_α = ½ k_α α²)
    Γ_θ = K_θ Δθ,  Δθ = θ_min − rot      forced minimum rotation (P_θ = ½ K_θ (θ_min − θ)²)
    f_θ = exp(−λ |Δθ|)                   eq. 3.3; Δθ latched to 0 once reached
    Γ   = f_θ Γ_α + (1 − f_θ) Γ_θ − k_ω ω
    v   = 0                              j4: pure rotation

θ_min (signed, CCW +) comes from the planner and removes the ambiguity between candidate
objects (fig. 3.7); it must be chosen so that Γ_α has the sign of Γ_θ at the switch, else the
robot oscillates there (the thesis' warning, digest PA-3). The wall is the segment on the side
whose perpendicular foot is nearest (:func:`hilare_sbc.perception.side_candidates`); when the
alignment takes over and two such walls of different orientation are about equally near, the
action replies AMBIGUOUS_OBJECT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import Pose2D
from hilare_sbc.action import Action, check_finite
from hilare_sbc.body import RobotModel, segment_directions, wrap_half_pi
from hilare_sbc.control import RotationCounter
from hilare_sbc.observation import Observation
from hilare_sbc.perception import LASER, SONAR, build_percept, side_candidates
from hilare_sbc.potentials import rotation_switch
from hilare_sbc.status import ActionStatus, Side
from hilare_sbc.tunables import Tunables

MAX_FORCED_ROTATION = 2.0 * math.pi
"""Largest |θ_min| accepted [rad]."""


@dataclass(frozen=True)
class Parallelize:
    """SBC_PARALLELIZE(θ_min, s).

    Attributes:
        theta_min: minimum rotation before aligning [rad], signed (CCW +), |θ_min| ≤ 2π.
        side: the side the wall must end up on.
    """

    theta_min: float
    side: Side

    def __post_init__(self) -> None:
        value = check_finite("Parallelize theta_min", self.theta_min)
        if abs(value) > MAX_FORCED_ROTATION:
            raise ValueError(f"Parallelize |theta_min| must be <= 2π, got {value!r}")
        if not isinstance(self.side, Side):
            raise ValueError(f"Parallelize side must be LEFT or RIGHT, got {self.side!r}")


class ParallelizeAction(Action):
    """Executes :class:`Parallelize`."""

    request_name: ClassVar[str] = "SBC_PARALLELIZE"

    def __init__(self, request: Parallelize, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: Parallelize = request
        self._rotation = RotationCounter(0.0)
        self._latched = False
        self._latch_time = 0.0
        self._settled = 0
        self._aligning = False

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._rotation = RotationCounter(pose.theta)
        self._latched = self.spec.theta_min == 0.0
        self._latch_time = now
        self._settled = 0
        self._aligning = False
        self.phase = "ALIGN" if self._latched else "FORCED_ROTATION"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.parallelize
        rot = self._rotation.update(observation.pose.theta)
        # Δθ(t) = θ_min − ∫ω dt until it is reached (or passed), then 0 for good (eq. 3.3)
        remaining = 0.0
        if not self._latched:
            remaining = self.spec.theta_min - rot
            passed = remaining * self.spec.theta_min <= 0.0
            if passed or abs(remaining) <= g.latch_tolerance:
                self._latched = True
                self._latch_time = now
                remaining = 0.0
        f = rotation_switch(remaining, g.switch_slope)

        percept = build_percept(observation, self.robot, self.tunables.perception)
        idx, dist = side_candidates(percept, self.spec.side.sign, self.tunables.wall)
        # one sensor at a time: the laser when it sees a side wall (a sonar side segment of an
        # oblique wall is poorly oriented, and two views of one wall are no ambiguity)
        for source in (LASER, SONAR):
            mine = percept.source[idx] == source
            if np.any(mine):
                idx, dist = idx[mine], dist[mine]
                break
        alpha: Optional[float] = None
        if idx.size:
            order = np.argsort(dist)
            u = segment_directions(percept.segments[idx])
            headings = np.arctan2(u[:, 1], u[:, 0])
            alpha = wrap_half_pi(-float(headings[order[0]]))
            if f >= 0.5 and not self._aligning:
                self._aligning = True
                if self._ambiguous(dist[order], headings[order]):
                    self.info = {"rotation": rot, "alpha": alpha}
                    self.finish(ActionStatus.AMBIGUOUS_OBJECT,
                                "two walls of different orientation equally near on the side")
                    return
        torque_alpha = -g.k_alpha * alpha if alpha is not None else 0.0
        torque_theta = g.k_theta * remaining
        w = self.integrator.w
        torque = f * torque_alpha + (1.0 - f) * torque_theta - g.k_omega * w
        self.integrator.step(np.zeros(2), torque, dt, lock_v=True)
        self.phase = "ALIGN" if self._latched else "FORCED_ROTATION"
        self.info = {
            "rotation": rot,
            "remaining_rotation": remaining,
            "f_theta": f,
            "alpha": alpha if alpha is not None else math.nan,
            "torque_alpha": f * torque_alpha,
            "torque_theta": (1.0 - f) * torque_theta,
            "wall_distance": float(np.min(dist)) if idx.size else math.inf,
        }
        if not self._latched:
            return
        if alpha is None:
            self._settled = 0
            if now - self._latch_time > g.no_wall_time:
                self.finish(ActionStatus.NO_WALL, f"no wall on the {self.spec.side.value} side")
            return
        self._latch_time = now  # the no-wall timer runs only while no wall is seen
        if abs(alpha) <= g.align_tolerance and abs(self.integrator.w) <= g.rest_rate:
            self._settled += 1
            if self._settled >= g.settle_cycles:
                self.finish(ActionStatus.DONE)
        else:
            self._settled = 0

    def _ambiguous(self, distances: np.ndarray, headings: np.ndarray) -> bool:
        g = self.tunables.parallelize
        if distances.shape[0] < 2:
            return False
        for k in range(1, distances.shape[0]):
            if distances[k] - distances[0] > g.ambiguity_distance:
                break
            if abs(wrap_half_pi(float(headings[k] - headings[0]))) > g.ambiguity_angle:
                return True
        return False


__all__ = ["Parallelize", "ParallelizeAction"]
