"""SBC_FOLLOW_CORRIDOR: move along a corridor, in its "valley" (thesis §3.4, fig. 3.17).

The thesis gives one sentence and a figure; this is the digest §3.4 proposal, built from the
eq. 3.4 terms of Wall Follow applied to both walls:

    F_y = −k_y sat(e) + barriers of both walls − k_ẏ ẏ,   e = distance of P_c from the
          centre line shifted by ``offset`` (the sum of the two P_y wells of equal stiffness
          k_y/2 has its single minimum there)
    Γ   = −k_α α − k_θ̇ θ̇,   α = heading relative to the corridor axis (mean of the walls)
    F_x = k_x sat(L − s) − k_ẋ ẋ                     saturated attraction to the end

The robot stops after ``length`` along the axis. One wall unseen for longer than the allowed
time gives NOT_A_CORRIDOR; none at the start gives NO_WALL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.action import Action, check_finite, check_non_negative, check_positive
from hilare_sbc.body import RobotModel
from hilare_sbc.control import LocalMinimumMonitor, control_point_velocity
from hilare_sbc.observation import Observation
from hilare_sbc.perception import (
    Line,
    WallTracker,
    WallView,
    build_percept,
    repulsion,
    task_object_masks,
)
from hilare_sbc.potentials import barrier_force, saturated_spring
from hilare_sbc.status import ActionStatus
from hilare_sbc.tunables import Tunables
from hilare_sbc.vertex import foot_of_origin


@dataclass(frozen=True)
class FollowCorridor:
    """SBC_FOLLOW_CORRIDOR(L, offset) (proposal; the thesis names the action only).

    Attributes:
        length: distance to travel along the corridor axis [m] (> 0).
        offset: lateral offset of the path from the centre line [m], positive to the left.
        min_clearance: body clearance kept to either wall by the barriers [m] (> 0).
        max_opening: gaps merged along each wall [m].
        one_wall_time: NOT_A_CORRIDOR after this long with a single wall seen [s].
    """

    length: float
    offset: float = 0.0
    min_clearance: float = 0.15
    max_opening: float = 1.0
    one_wall_time: float = 3.0

    def __post_init__(self) -> None:
        check_positive("FollowCorridor length", self.length)
        check_finite("FollowCorridor offset", self.offset)
        check_positive("FollowCorridor min_clearance", self.min_clearance)
        check_non_negative("FollowCorridor max_opening", self.max_opening)
        check_positive("FollowCorridor one_wall_time", self.one_wall_time)


class FollowCorridorAction(Action):
    """Executes :class:`FollowCorridor`."""

    request_name: ClassVar[str] = "SBC_FOLLOW_CORRIDOR"

    def __init__(self, request: FollowCorridor, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: FollowCorridor = request
        self._monitor = LocalMinimumMonitor(self.tunables.local_minimum)
        self._left: Optional[WallTracker] = None
        self._right: Optional[WallTracker] = None
        self._progress = 0.0
        self._last_pose = Pose2D()
        self._deadline = 0.0
        self._single_since: Optional[float] = None

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._left = self._right = None
        self._progress = 0.0
        self._last_pose = pose
        self._deadline = now + self.tunables.wall_follow.no_wall_time
        self._single_since = None
        self._monitor.reset(now)
        self.phase = "ACQUIRE"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.wall_follow
        pose = observation.pose
        step = pose.position - self._last_pose.position
        self._last_pose = pose
        percept = build_percept(observation, self.robot, self.tunables.perception)
        if self._left is None or self._right is None:
            for side_sign in (1.0, -1.0):
                if (self._left if side_sign > 0 else self._right) is None:
                    tracker = WallTracker(side_sign, self.tunables.wall, self.spec.max_opening)
                    if tracker.acquire(percept, pose) is not None:
                        if side_sign > 0:
                            self._left = tracker
                        else:
                            self._right = tracker
            if self._left is None or self._right is None:
                if now >= self._deadline:
                    if self._left is None and self._right is None:
                        self.finish(ActionStatus.NO_WALL, "no corridor wall found")
                    else:
                        self.finish(ActionStatus.NOT_A_CORRIDOR, "only one wall found")
                self.integrator.damp(self.tunables.stop.damping, dt)
                return
            self.phase = "FOLLOW"
        left = self._left.update(percept, pose)
        right = self._right.update(percept, pose)
        assert left is not None and right is not None
        self._check_single(left, right, now)
        if self._pending is not None:
            return
        axis = self._axis(left.line, right.line)
        self._progress += float(step @ self._axis_odom(axis, pose))
        remaining = self.spec.length - self._progress
        force, torque, width, error = self._forces(left.line, right.line, axis, remaining)
        task = [self._span(left.line), self._span(right.line)]
        keep_seg, keep_pt = task_object_masks(percept, task, self.tunables.perception)
        f_rep, t_rep, _ = repulsion(percept, self.tunables.repulsion, keep_seg, keep_pt)
        self.integrator.step(force + f_rep, torque + t_rep, dt)
        self.info = {
            "progress": self._progress,
            "remaining": remaining,
            "width": width,
            "centre_error": error,
            "alpha": -math.atan2(axis[1], axis[0]),
        }
        if abs(remaining) <= g.end_tolerance and abs(self.integrator.v) <= g.rest_speed:
            self.finish(ActionStatus.DONE)
        elif self._monitor.update(self.integrator.v, self.integrator.w, dt, now):
            self.finish(ActionStatus.LOCAL_MINIMUM, "held in a potential well")

    def _check_single(self, left: WallView, right: WallView, now: float) -> None:
        if left.seen and right.seen:
            self._single_since = None
            return
        if self._single_since is None:
            self._single_since = now
        elif now - self._single_since > self.spec.one_wall_time:
            self.finish(ActionStatus.NOT_A_CORRIDOR if (left.seen or right.seen)
                        else ActionStatus.NO_WALL, "a corridor wall stayed unseen")

    @staticmethod
    def _axis(left: Line, right: Line) -> FloatArray:
        d = left.direction + right.direction
        return np.asarray(d / max(float(np.hypot(*d)), 1e-9))

    @staticmethod
    def _axis_odom(axis: FloatArray, pose: Pose2D) -> FloatArray:
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        return np.array([c * axis[0] - s * axis[1], s * axis[0] + c * axis[1]])

    @staticmethod
    def _span(line: Line) -> FloatArray:
        foot = foot_of_origin(line)
        return np.array([foot - 3.0 * line.direction, foot + 10.0 * line.direction])

    def _forces(self, left: Line, right: Line, axis: FloatArray, remaining: float
                ) -> tuple[FloatArray, float, float, float]:
        g = self.tunables.wall_follow
        l_c = self.robot.control_point
        pc = np.array([l_c, 0.0])
        n_left = np.array([-axis[1], axis[0]])  # toward the left wall
        # signed lateral positions of the walls along n_left, seen from P_c
        y_left = float((left.point - pc) @ n_left)
        y_right = float((right.point - pc) @ n_left)
        width = y_left - y_right
        centre = 0.5 * (y_left + y_right) + self.spec.offset
        error = -centre  # P_c's offset from the (shifted) centre line, + to the left
        q_dot = control_point_velocity(self.integrator.v, self.integrator.w, l_c)
        lateral = saturated_spring(error, g.k_y, g.lateral_saturation)
        lateral -= g.k_ydot * float(q_dot @ n_left)
        clear_left = float(np.min((left.point - self.robot.footprint) @ n_left))
        clear_right = float(np.min((self.robot.footprint - right.point) @ n_left))
        cap = 10.0 * g.drive
        lateral -= min(barrier_force(clear_left, self.spec.min_clearance, g.barrier), cap)
        lateral += min(barrier_force(clear_right, self.spec.min_clearance, g.barrier), cap)
        along = -saturated_spring(remaining, g.k_x, g.drive / g.k_x)
        along -= g.k_xdot * float(q_dot @ axis)
        alpha = -math.atan2(axis[1], axis[0])
        torque = -g.k_alpha * alpha - g.k_thetadot * self.integrator.w
        return along * axis + lateral * n_left, torque, width, error


__all__ = ["FollowCorridor", "FollowCorridorAction"]
