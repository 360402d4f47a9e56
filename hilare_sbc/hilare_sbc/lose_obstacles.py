"""SBC_LOSE_OBSTACLES: move away from every obstacle until all are at a clearance (thesis §3.4).

The thesis: "go away of all obstacles", useful when the robot is in collision in the planner's
model (a grown robot) but not in reality. No formula is given; this is the digest §3.5
proposal, a purely repulsive potential. Every perceived obstacle (laser and sonar segments,
points) at body clearance ``d`` repels with the point form of eq. 1.16 (``U = p1 + p2``, no
heading weight: the task is to leave, not to turn parallel to the obstacle):

    p1 = k1/2 (1/d − 1/d_i)²,  p2 = k2/2 (d_i − d)²   for d < d_i = clearance + margin
    F  = Σ [k1 (1/d − 1/d_i)/d² + k2 (d_i − d)] n − k_d q̇      (n from the obstacle to the body)

saturated at ``k_d v_cruise`` (the robot leaves at most at ``v_cruise``, Annex C.2). The force
acts on a control point ``l_c`` ahead of the axle when the push is forward and ``l_c``
**behind** it when the push is backward (latched at the first push): with the front point,
backing out of a corner turns the robot toward the side wall and the rear swings into it
(the point ahead steers, the rear follows), so the point must lead in the direction of motion.
For the rear point ``q̇ = v R − l_c ω R⊥``, so ``ω̇ = −F_y / l_c``: the lateral force changes
sign before it reaches :class:`~hilare_sbc.control.ForceIntegrator`.
Replies: ``DONE`` once the nearest perceived obstacle is at least ``clearance`` away (at once
when nothing is near); ``MAX_DISTANCE`` when ``max_travel`` is used up first;
``LOCAL_MINIMUM`` when the pushes balance (a passage narrower than twice the clearance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.action import Action, check_positive
from hilare_sbc.body import RobotModel
from hilare_sbc.control import LocalMinimumMonitor
from hilare_sbc.observation import Observation
from hilare_sbc.perception import Percept, build_percept, unit_normals
from hilare_sbc.potentials import point_repulsion
from hilare_sbc.status import ActionStatus
from hilare_sbc.tunables import Tunables


@dataclass(frozen=True)
class LoseObstacles:
    """SBC_LOSE_OBSTACLES (proposal; the thesis names the action only, §3.4).

    Attributes:
        clearance: body clearance to reach from every perceived obstacle [m] (> 0). Beyond
            ``perception.body_range`` the distances are lower bounds, so the success test
            stays on the safe side.
        max_travel: the most the robot may travel doing so [m] (> 0).
    """

    clearance: float = 0.3
    max_travel: float = 1.0

    def __post_init__(self) -> None:
        check_positive("LoseObstacles clearance", self.clearance)
        check_positive("LoseObstacles max_travel", self.max_travel)


def _nearest(percept: Percept) -> float:
    d = np.concatenate([percept.seg_distance, percept.pt_distance])
    return float(d.min()) if d.size else math.inf


class LoseObstaclesAction(Action):
    """Executes :class:`LoseObstacles`."""

    request_name: ClassVar[str] = "SBC_LOSE_OBSTACLES"

    def __init__(self, request: LoseObstacles, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: LoseObstacles = request
        self._monitor = LocalMinimumMonitor(self.tunables.local_minimum)
        self._travelled = 0.0
        self._lead = 0.0  # +1: control point ahead; -1: behind; 0: not chosen yet

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._monitor.reset(now)
        self._travelled = 0.0
        self._lead = 0.0
        self.phase = "LEAVE"

    def push(self, percept: Percept) -> FloatArray:
        """The repulsive force of every perceived obstacle (robot frame)."""
        g = self.tunables.lose_obstacles
        d_i = self.spec.clearance + g.influence_margin
        k1 = g.k2 * (math.pi * d_i * g.non_collision / 2.0) ** 2
        d = np.concatenate([percept.seg_distance, percept.pt_distance])
        if not d.size:
            return np.zeros(2)
        normals = unit_normals(np.concatenate([percept.seg_body, percept.pt_body]),
                               np.concatenate([percept.seg_obstacle, percept.points]))
        force = point_repulsion(d, normals, d_i, k1, g.k2)
        norm = float(np.hypot(*force))
        cap = g.damping * g.cruise_speed
        return force * (cap / norm) if norm > cap else force

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.lose_obstacles
        percept = build_percept(observation, self.robot, self.tunables.perception)
        nearest = _nearest(percept)
        self._travelled += abs(self.integrator.v) * dt
        self.info = {"nearest": nearest, "travelled": self._travelled}
        if nearest >= self.spec.clearance:
            self.finish(ActionStatus.DONE)
            return
        if self._travelled >= self.spec.max_travel:
            self.finish(ActionStatus.MAX_DISTANCE,
                        f"travelled {self._travelled:.2f} m, nearest obstacle still at "
                        f"{nearest:.3f} m")
            return
        push = self.push(percept)
        if self._lead == 0.0 and float(np.hypot(*push)) > 0.0:
            self._lead = 1.0 if push[0] >= 0.0 else -1.0
        lead = self._lead if self._lead != 0.0 else 1.0
        l_c = self.robot.control_point
        # q̇ of the leading point is (v, lead·l_c ω); F_y acts on ω with the sign of lead
        force = np.array([push[0] - g.damping * self.integrator.v,
                          lead * push[1] - g.damping * l_c * self.integrator.w])
        self.integrator.step(force, 0.0, dt)
        self.phase = "LEAVE_FORWARD" if lead > 0 else "LEAVE_BACKWARD"
        if self._monitor.update(self.integrator.v, self.integrator.w, dt, now):
            self.finish(ActionStatus.LOCAL_MINIMUM,
                        f"the pushes balance with the nearest obstacle at {nearest:.3f} m")


__all__ = ["LoseObstacles", "LoseObstaclesAction"]
