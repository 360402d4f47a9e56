"""SBC_MOVE_TO_CONTACT: advance (or retreat) until an object in the task sector is at d_c.

Thesis §3.3.1 ("Movement to contact"), digest §3.1. The task object ``O_Ω`` is what lies in the
sector Ω centred on ``u x̂`` (u = ±1). With ``d`` the vector from the body to the nearest point
of ``O_Ω``:

    d_x = dᵀ(u x̂),   d_cx = d_c · d_x / |d|                       (projection on the motion axis)
    F_c = −dP/dd_x with P of eq. 3.2 (barrier + well + saturated linear branch)
    f_Lm = k_lm (1 − exp(−λ l_m)),  l_m = max(0, L_max − ∫|Ṡ|dt)   (distance budget)
    a_u = f_Lm · f_blind · (−F_c) − k_v v_u                          (F*_c = (f F_c − k_v v) î)

``F_c`` pushes away from the object, so the force along the motion is ``−F_c``: a saturated pull
``k_c m`` (m = d_m − d_cx) while nothing is in range, a spring inside, and an unbounded push
closer than d_cx. The same budget form with ``L_blind`` stops a search that perceives nothing.
Objects outside Ω only repel (the rotational potential, eq. 1.16), so the path may bend (j5
given up, as the thesis says). The action replies:

* ``DONE`` when ``| |d| − d_c |`` is within the convergence tolerance while slow, or within
  ``Δd`` once the motion has died out;
* ``MAX_DISTANCE`` when L_max is used up while an object was perceived;
* ``CONTACT_NOT_FOUND`` when nothing was ever perceived in Ω (L_blind or L_max used up);
* ``CONTACT_OUT_OF_TOLERANCE`` / ``LOCAL_MINIMUM`` when the robot is held elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import Pose2D, wrap_angle
from hilare_sbc.action import Action, check_non_negative, check_positive
from hilare_sbc.body import (
    RobotModel,
    clip_segments_to_sector,
    in_sector,
    segment_directions,
    segments_to_body,
)
from hilare_sbc.control import LocalMinimumMonitor
from hilare_sbc.observation import Observation
from hilare_sbc.perception import (
    LASER,
    SONAR,
    Percept,
    build_percept,
    repulsion,
    task_object_masks,
)
from hilare_sbc.potentials import contact_force, distance_budget
from hilare_sbc.status import ActionStatus, Direction
from hilare_sbc.tunables import Tunables

TASK_EXTENSION = 1.5
"""[m] a wall entering Ω is taken this much longer at both ends when deciding which other
segments and echoes belong to it (a sonar side segment sees the part beside the robot that
the front laser cannot)."""


@dataclass(frozen=True)
class MoveToContact:
    """SBC_MOVE_TO_CONTACT(L_max, d_c, Δd, u).

    Attributes:
        max_travel: ``L_max`` [m] (> 0): the most the robot may travel looking for contact.
        contact_distance: ``d_c`` [m] (> 0): body clearance to the object at the end.
        tolerance: ``Δd`` [m] (>= 0): accepted error on d_c once at rest.
        direction: ``u``, FORWARD or BACKWARD.
        blind_travel: ``L_blind`` [m] (> 0): stop after travelling this far with nothing
            perceived in the sector; None: ``min(L_max, 0.5 · sensor range)`` (digest §7).
        sector_half_angle: half opening of Ω [rad] in (0, π/2]; None: the tunable default.
    """

    max_travel: float
    contact_distance: float
    tolerance: float
    direction: Direction = Direction.FORWARD
    blind_travel: Optional[float] = None
    sector_half_angle: Optional[float] = None

    def __post_init__(self) -> None:
        check_positive("MoveToContact max_travel (L_max)", self.max_travel)
        check_positive("MoveToContact contact_distance (d_c)", self.contact_distance)
        check_non_negative("MoveToContact tolerance (Δd)", self.tolerance)
        if not isinstance(self.direction, Direction):
            raise ValueError(
                f"MoveToContact direction must be FORWARD or BACKWARD, got {self.direction!r}"
            )
        if self.blind_travel is not None:
            check_positive("MoveToContact blind_travel (L_blind)", self.blind_travel)
        if self.sector_half_angle is not None:
            h = check_positive("MoveToContact sector_half_angle", self.sector_half_angle)
            if h > math.pi / 2.0:
                raise ValueError(f"MoveToContact sector_half_angle must be <= π/2, got {h!r}")


@dataclass(frozen=True)
class _Target:
    """The nearest point of the task object, seen from the body."""

    distance: float  # |d|
    along: float  # d_x


class MoveToContactAction(Action):
    """Executes :class:`MoveToContact`."""

    request_name: ClassVar[str] = "SBC_MOVE_TO_CONTACT"

    def __init__(self, request: MoveToContact, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: MoveToContact = request
        self._monitor = LocalMinimumMonitor(self.tunables.local_minimum)
        self._travelled = 0.0
        self._blind = 0.0
        self._seen_any = False
        self._last_pose = Pose2D()
        self._heading = 0.0

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._travelled = 0.0
        self._blind = 0.0
        self._seen_any = False
        self._last_pose = pose
        self._heading = pose.theta
        self._monitor.reset(now)
        self.phase = "SEARCH"

    def _half_angle(self) -> float:
        if self.spec.sector_half_angle is not None:
            return self.spec.sector_half_angle
        return self.tunables.contact.sector_half_angle

    def _target(self, percept: Percept) -> Optional[_Target]:
        """The nearest point of O_Ω; laser measures are preferred to sonar ones when the laser
        sees something in Ω (the sonar per-side segments sit on the nearest echo, a
        conservative but biased placement, [K] p. 145)."""
        for source in (LASER, SONAR):
            target = self._target_from(percept, source)
            if target is not None:
                return target
        return None

    def _target_from(self, percept: Percept, source: int) -> Optional[_Target]:
        u = self.spec.direction.sign
        axis = 0.0 if u > 0 else math.pi
        half = self._half_angle()
        best: Optional[tuple[float, np.ndarray]] = None
        if percept.points.shape[0]:
            inside = in_sector(percept.points, axis, half) & (percept.pt_source == source)
            if np.any(inside):
                d = percept.pt_distance[inside]
                k = int(np.argmin(d))
                vec = percept.points[inside][k] - percept.pt_body[inside][k]
                best = (float(d[k]), vec)
        if percept.segments.shape[0]:
            clipped, ok = clip_segments_to_sector(percept.segments, axis, half)
            ok &= percept.source == source
            if np.any(ok):
                d, obstacle, body = segments_to_body(clipped[ok], self.robot.edges)
                k = int(np.argmin(d))
                if best is None or d[k] < best[0]:
                    best = (float(d[k]), obstacle[k] - body[k])
        if best is None:
            return None
        distance, vec = best
        return _Target(distance, float(vec[0]) * u)

    def _task_masks(self, percept: Percept) -> tuple[np.ndarray, np.ndarray]:
        """Obstacles outside the task object (repelled): not in Ω, and not a piece of a
        segment that enters Ω (another sensor's view of the same wall)."""
        u = self.spec.direction.sign
        axis = 0.0 if u > 0 else math.pi
        half = self._half_angle()
        entering = np.zeros(percept.segments.shape[0], dtype=bool)
        if percept.segments.shape[0]:
            _, entering = clip_segments_to_sector(percept.segments, axis, half)
        task = percept.segments[entering]
        if task.shape[0]:
            # the same wall seen by another sensor may lie beyond this view of it
            along = segment_directions(task)
            task = np.stack([task[:, 0] - TASK_EXTENSION * along,
                             task[:, 1] + TASK_EXTENSION * along], axis=1)
        keep_seg, keep_pt = task_object_masks(percept, list(task), self.tunables.perception)
        keep_seg &= ~entering
        if percept.points.shape[0]:
            keep_pt &= ~in_sector(percept.points, axis, half)
        return keep_seg, keep_pt

    def _saturation_distance(self, obs: Observation) -> float:
        d_m = self.tunables.contact.saturation_distance
        if obs.sonar is not None:
            d_m = min(d_m, obs.sonar.range_max)
        return max(d_m, 2.0 * self.spec.contact_distance)

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.contact
        spec = self.spec
        u = spec.direction.sign
        pose = observation.pose
        step_length = pose.distance_to(self._last_pose)
        self._last_pose = pose
        self._travelled += step_length

        percept = build_percept(observation, self.robot, self.tunables.perception)
        target = self._target(percept)
        d_m = self._saturation_distance(observation)
        m = d_m - spec.contact_distance
        k_c = g.cruise_speed * g.damping / m  # §1.3: v_cruise = k_c m / k_v
        if target is None:
            self._blind += step_length
            force_c = -k_c * m
            d_x = d_cx = math.inf
        else:
            self._seen_any = True
            self._blind = 0.0
            d_x = max(target.along, 1e-3)
            d_cx = spec.contact_distance * d_x / max(target.distance, 1e-3)
            force_c = contact_force(d_x, d_cx, max(d_m, d_cx + 1e-3), k_c, g.barrier)
        blind_budget = (spec.blind_travel if spec.blind_travel is not None
                        else min(spec.max_travel, 0.5 * d_m_sensor(observation, d_m)))
        f_lm = distance_budget(spec.max_travel, self._travelled, g.switch_slope)
        f_blind = 1.0 if self._seen_any else distance_budget(
            blind_budget, self._blind, g.switch_slope)
        f = f_lm * f_blind

        v, w = self.integrator.v, self.integrator.w
        # F*_c = (f F_c − k_v v) î, along the motion axis u x̂; F_u = −F_c
        fx = u * (f * -force_c) - g.damping * v
        force = np.array([fx, 0.0])
        # j5 as far as the repulsion allows: a weak pull back to the start heading
        torque = (-g.heading_gain * wrap_angle(pose.theta - self._heading)
                  - g.heading_damping * w)
        repelled = False
        if g.side_repulsion:
            keep_seg, keep_pt = self._task_masks(percept)
            f_rep, t_rep, _ = repulsion(percept, self.tunables.repulsion, keep_seg, keep_pt)
            force += f_rep
            torque += t_rep
            repelled = bool(np.any(f_rep != 0.0) or t_rep != 0.0)
        # j5: a straight line unless something outside Ω pushes the robot aside
        lock_w = not repelled and abs(w) < 1e-9 and abs(torque) < 1e-9
        self.integrator.step(force, torque, dt, lock_w=lock_w)

        error = target.distance - spec.contact_distance if target is not None else math.inf
        self.info = {
            "travelled": self._travelled,
            "blind_travel": self._blind,
            "distance": target.distance if target is not None else math.inf,
            "d_x": d_x,
            "d_cx": d_cx,
            "contact_error": error,
            "f_lm": f_lm,
            "f_blind": f_blind,
        }
        self.phase = "SEARCH" if target is None else "APPROACH"
        stuck = self._monitor.update(self.integrator.v, self.integrator.w, dt, now)
        slow = abs(self.integrator.v) <= g.slow_speed
        if target is not None and abs(error) <= g.converge_tolerance and slow:
            self.phase = "CONTACT"
            self.finish(ActionStatus.DONE)
            return
        at_rest = abs(self.integrator.v) <= self.tunables.stop.rest_speed
        if at_rest and f_lm < 0.05:
            self.finish(ActionStatus.MAX_DISTANCE if self._seen_any
                        else ActionStatus.CONTACT_NOT_FOUND, "maximum travel used up")
        elif at_rest and f_blind < 0.05:
            self.finish(ActionStatus.CONTACT_NOT_FOUND, "nothing perceived within L_blind")
        elif stuck:
            if target is not None and abs(error) <= spec.tolerance:
                self.phase = "CONTACT"
                self.finish(ActionStatus.DONE)
            elif target is not None:
                self.finish(ActionStatus.CONTACT_OUT_OF_TOLERANCE,
                            "held away from the contact distance")
            else:
                self.finish(ActionStatus.LOCAL_MINIMUM, "no progress")


def d_m_sensor(obs: Observation, fallback: float) -> float:
    """The sensor's maximum measurable distance (sonar range_max), else ``fallback``."""
    return obs.sonar.range_max if obs.sonar is not None else fallback


__all__ = ["MoveToContact", "MoveToContactAction"]
