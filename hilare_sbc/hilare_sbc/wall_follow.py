"""SBC_WALL_FOLLOW: follow one wall or a chain of walls, switching at vertices on the fly.

Thesis §3.3.3 (eq. 3.4) and its Chapter-4 adaptation §3.6 (pp. 75-76, annex B.3); digest §3.3,
§3.6. Each wall is an ``SBC_ONE_WALL(s, d_w, L1, L2, SBC_VERTEX(type, Δθ, action))``.

**Following one wall** (eq. 3.4, in the wall frame: x along the wall, y = distance of the
control point, α = heading relative to the wall):

    F_x = k_x sat(x_p − x) − k_ẋ ẋ                 saturated attraction to the end (drive c)
    F_y = −k_y sat(y − y*) + η (1/δ − 1/δ*)/δ² − k_ẏ ẏ     (barrier on the body clearance δ)
    Γ   = −k_α α − k_θ̇ θ̇

``y* = d_w + half width`` (d_w a body clearance, the default) or ``d_w`` (centre). While no
end is known the longitudinal term is the constant drive ``c`` (cruise ``c/k_ẋ``, §1.3).

**Switching at a vertex** (§3.6.3-3.6.4). The vertex is the centre of a circle the robot
rounds: a convex vertex itself (``R = y*``, the thesis' ``d_w + E/2``), or for a concave one
the centre of the arc of radius ``cruise/ω`` tangent to both follow lines. The ring potential
``P_sw = (ρ² − R²)²/(ρ² + ε_r²)`` holds the control point on that circle while a tangential
drive carries it round; blends:

    P = (1 − f_wf) P_wf(current) + f_wf P_sw,     f_wf = exp(−λ x_s)   until x_s ≤ 0 (t0)
    P = (1 − f_sw) P_sw + f_sw P_wf(next),        f_sw = 1 − exp(−λ' |∫_{t0} ω dt|)

with ``x_s`` the abscissa (robot frame) where the arc starts and ``λ' = 3/|Δθ_v|``. The switch
completes when the turn reaches the angle between the walls (minus a tolerance).

**Window.** A vertex counts only when its abscissa along the wall lies in ``[L1, L1 + L2]``
(§3.6.7: L1 "can never see it", L2 "certainly passed"); past ``L1 + L2`` without one the
action replies VERTEX_NOT_FOUND. Progress on wall 0 is measured from the start; on the next
walls from the vertex's foot on the new follow line (for a concave corner, from the crossing
of the two follow lines).

**Actions at the vertex.** End_Follow stops abeam a convex vertex, at the follow distance
from the frontal wall of a concave one, or after L1 for type None. Switch_Wall chains to the
next wall; Switch_Side (type None) blends over to the next wall on the other side once one is
seen past L1.

Objects other than the followed walls are repelled (rotational potential, §3.3.3 item 3); a
potential well is reported as LOCAL_MINIMUM, a wall unseen over more than ``max_opening`` of
travel as WALL_LOST.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import ClassVar, Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.action import Action, check_non_negative, check_positive
from hilare_sbc.body import RobotModel
from hilare_sbc.control import LocalMinimumMonitor, RotationCounter, control_point_velocity
from hilare_sbc.observation import Observation
from hilare_sbc.perception import (
    Line,
    Percept,
    WallTracker,
    WallView,
    build_percept,
    intersect_lines,
    repulsion,
    task_object_masks,
)
from hilare_sbc.potentials import (
    approach_switch,
    barrier_force,
    ring_force,
    saturated_spring,
    turn_switch,
)
from hilare_sbc.servoed import ServoedVertexSearch
from hilare_sbc.status import ActionStatus, InfoValue, Side, VertexAction, VertexType
from hilare_sbc.tunables import Tunables, WallFollowGains
from hilare_sbc.vertex import (
    concave_vertex,
    foot_of_origin,
    laser_convex_vertex,
    sonar_convex_vertex,
)

CONVEX_FREEZE_DISTANCE = 1.0
"""[m] the wall line is held (odometry only) once a convex vertex is this close ahead."""


WALL_END_MARGIN = 0.1
"""[m] a remembered wall end is dropped when the laser sees the wall go on this far past it."""

END_SETTLE_DISTANCE = 0.05
"""[m] at rest within this of the End_Follow stop counts as arrived (the final approach is
asymptotic), farther as a local minimum."""


class DwReference(enum.Enum):
    """What the follow distance d_w is measured from (digest §3.3 open question 2)."""

    BODY = "BODY"
    CENTER = "CENTER"


class VertexDetection(enum.Enum):
    """Which convex-vertex detector runs (§3.6.6): AUTO = laser when laser data comes."""

    AUTO = "AUTO"
    LASER = "LASER"
    SONAR = "SONAR"
    SERVOED = "SERVOED"
    """Servoed laser shots along the sonar wall (annex B.3 method 2, :mod:`hilare_sbc.servoed`);
    needs the shot input (``Observation.shot``) and steers the laser's azimuth."""


@dataclass(frozen=True)
class Vertex:
    """SBC_VERTEX(type, Δθ, action).

    Attributes:
        type: CONVEX, CONCAVE or NONE.
        angle: ``Δθ`` [rad], the angle between this wall and the next one (magnitude; the
            turn direction follows from the side and the type), in [0, π).
        action: END_FOLLOW, SWITCH_WALL or SWITCH_SIDE.
    """

    type: VertexType = VertexType.NONE
    angle: float = 0.0
    action: VertexAction = VertexAction.END_FOLLOW

    def __post_init__(self) -> None:
        if not isinstance(self.type, VertexType):
            raise ValueError(f"vertex type must be CONVEX, CONCAVE or NONE, got {self.type!r}")
        if not isinstance(self.action, VertexAction):
            raise ValueError(
                f"vertex action must be END_FOLLOW, SWITCH_WALL or SWITCH_SIDE, got "
                f"{self.action!r}"
            )
        angle = check_non_negative("vertex angle (Δθ)", self.angle)
        if angle >= math.pi:
            raise ValueError(f"vertex angle (Δθ) must be < π, got {angle!r}")
        if self.type is VertexType.NONE and self.action is VertexAction.SWITCH_WALL:
            raise ValueError("a vertex of type NONE cannot SWITCH_WALL (use SWITCH_SIDE or "
                             "END_FOLLOW)")
        if self.type is not VertexType.NONE and self.action is VertexAction.SWITCH_SIDE:
            raise ValueError("SWITCH_SIDE goes with a vertex of type NONE")
        if self.action is VertexAction.SWITCH_WALL and angle == 0.0:
            raise ValueError("SWITCH_WALL needs the angle Δθ between the walls (> 0)")


@dataclass(frozen=True)
class OneWall:
    """SBC_ONE_WALL(s, d_w, L1, L2, vertex).

    Attributes:
        side: the wall is on this side of the robot.
        follow_distance: ``d_w`` [m] (> 0).
        blind_length: ``L1`` [m] (>= 0): before it the vertex cannot be seen.
        search_length: ``L2`` [m] (>= 0): the vertex lies in ``[L1, L1 + L2]``. The thesis'
            plans have L2 < L1 (e.g. 2.6 / 0.87), so L2 is a length, not an end abscissa;
            :meth:`from_window` takes the window ends instead.
        vertex: what ends this wall.
    """

    side: Side
    follow_distance: float
    blind_length: float
    search_length: float
    vertex: Vertex = field(default_factory=Vertex)

    def __post_init__(self) -> None:
        if not isinstance(self.side, Side):
            raise ValueError(f"wall side must be LEFT or RIGHT, got {self.side!r}")
        check_positive("wall follow_distance (d_w)", self.follow_distance)
        check_non_negative("wall blind_length (L1)", self.blind_length)
        check_non_negative("wall search_length (L2)", self.search_length)
        if not isinstance(self.vertex, Vertex):
            raise ValueError(f"wall vertex must be a Vertex, got {type(self.vertex).__name__}")

    @classmethod
    def from_window(cls, side: Side, follow_distance: float, window_start: float,
                    window_end: float, vertex: Optional[Vertex] = None) -> OneWall:
        """A wall whose vertex lies between the abscissae ``window_start`` and ``window_end``.

        Raises:
            ValueError: ``window_end < window_start`` (an empty window) or a negative bound.
        """
        check_non_negative("window_start", window_start)
        check_non_negative("window_end", window_end)
        if window_end < window_start:
            raise ValueError(
                f"window_end ({window_end}) must not be before window_start ({window_start})"
            )
        return cls(side, follow_distance, window_start, window_end - window_start,
                   vertex if vertex is not None else Vertex())

    @property
    def window(self) -> tuple[float, float]:
        """``(L1, L1 + L2)``."""
        return self.blind_length, self.blind_length + self.search_length


@dataclass(frozen=True)
class WallFollow:
    """SBC_WALL_FOLLOW(walls).

    Attributes:
        walls: the walls in order; only the last one may (and must) END_FOLLOW.
        max_opening: largest gap along a wall that is crossed (merged) [m] (§3.3.3 item 2).
        dw_reference: BODY (d_w is the body clearance, default) or CENTER.
        vertex_detection: convex-vertex detector.
        max_approach_angle: ``α_m`` [rad] checked at the start; None: the tunable default.
    """

    walls: tuple[OneWall, ...]
    max_opening: float = 1.0
    dw_reference: DwReference = DwReference.BODY
    vertex_detection: VertexDetection = VertexDetection.AUTO
    max_approach_angle: Optional[float] = None

    def __post_init__(self) -> None:
        walls = tuple(self.walls)
        if not walls:
            raise ValueError("WallFollow needs at least one wall")
        for k, w in enumerate(walls):
            if not isinstance(w, OneWall):
                raise ValueError(f"wall {k} must be a OneWall, got {type(w).__name__}")
            last = k == len(walls) - 1
            if last and w.vertex.action is not VertexAction.END_FOLLOW:
                raise ValueError("the last wall must END_FOLLOW")
            if not last and w.vertex.action is VertexAction.END_FOLLOW:
                raise ValueError(f"wall {k}: END_FOLLOW is only allowed on the last wall")
            if not last and w.vertex.action is VertexAction.SWITCH_SIDE and (
                    walls[k + 1].side is w.side):
                raise ValueError(f"wall {k}: SWITCH_SIDE needs the next wall on the other side")
            if not last and w.vertex.action is VertexAction.SWITCH_WALL and (
                    walls[k + 1].side is not w.side):
                raise ValueError(f"wall {k}: SWITCH_WALL keeps the side; use SWITCH_SIDE")
        object.__setattr__(self, "walls", walls)
        check_non_negative("WallFollow max_opening", self.max_opening)
        if not isinstance(self.dw_reference, DwReference):
            raise ValueError(f"dw_reference must be BODY or CENTER, got {self.dw_reference!r}")
        if not isinstance(self.vertex_detection, VertexDetection):
            raise ValueError(
                f"vertex_detection must be AUTO, LASER, SONAR or SERVOED, got "
                f"{self.vertex_detection!r}"
            )
        if self.max_approach_angle is not None:
            check_positive("WallFollow max_approach_angle (α_m)", self.max_approach_angle)


@dataclass(frozen=True)
class VertexEvent:
    """A vertex accepted in its window: which wall, where along it, how it was seen."""

    wall: int
    abscissa: float
    kind: VertexType
    source: str
    position: tuple[float, float]
    time: float


@dataclass
class _Switch:
    """State of a wall switch (convex or concave) round a circle."""

    centre: FloatArray  # odom
    radius: float  # centre-to-robot-centre radius R
    circulation: float  # +1 CCW, -1 CW
    turn: float  # rotation that completes the switch [rad]
    origin: FloatArray  # odom point the next wall's progress is counted from
    next_line: Line  # odom, oriented onward
    start: FloatArray  # odom point where the arc starts (x_s is its robot-frame abscissa)
    started_turn: bool = False
    counter: Optional[RotationCounter] = None
    f_wf: float = 0.0
    f_sw: float = 0.0


@dataclass(frozen=True)
class _Term:
    force: FloatArray
    torque: float


def _rotate(u: FloatArray, angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])


class WallFollowAction(Action):
    """Executes :class:`WallFollow`."""

    request_name: ClassVar[str] = "SBC_WALL_FOLLOW"

    def __init__(self, request: WallFollow, robot: RobotModel,
                 tunables: Optional[Tunables] = None) -> None:
        super().__init__(request, robot, tunables)
        self.spec: WallFollow = request
        self.events: list[VertexEvent] = []
        self._event_info: dict[str, InfoValue] = {}
        self._monitor = LocalMinimumMonitor(self.tunables.local_minimum)
        self._reset_state(Pose2D(), 0.0)

    # -- state ----------------------------------------------------------------------------

    def _reset_state(self, pose: Pose2D, now: float) -> None:
        self._index = 0
        self._tracker: Optional[WallTracker] = None
        self._next_tracker: Optional[WallTracker] = None
        self._progress = 0.0
        self._lost_travel = 0.0
        self._vertex_odom: Optional[FloatArray] = None
        self._vertex_source = ""
        self._corner_frontal: Optional[Line] = None  # odom, concave
        self._wall_end_odom: Optional[FloatArray] = None
        self._switch: Optional[_Switch] = None
        self._side_switch_travel = 0.0
        self._last_pose = pose
        self._acquire_deadline = now
        self._min_switch_speed = math.inf
        self._servoed = ServoedVertexSearch(self.robot.laser_mount, self.tunables.servoed)
        self._servoed_wall = 0

    def _begin(self, pose: Pose2D, now: float) -> None:
        self.events = []
        self._event_info = {}
        self._reset_state(pose, now)
        self._acquire_deadline = now + self.tunables.wall_follow.no_wall_time
        self._monitor.reset(now)
        self.phase = "ACQUIRE"

    @property
    def wall(self) -> OneWall:
        """The wall being followed."""
        return self.spec.walls[self._index]

    def _target(self, wall: OneWall) -> tuple[float, float]:
        """(y*, body-clearance target) of ``wall``."""
        half = self.robot.half_width(wall.side.sign)
        if self.spec.dw_reference is DwReference.BODY:
            return wall.follow_distance + half, wall.follow_distance
        return wall.follow_distance, max(wall.follow_distance - half, 0.01)

    # -- force terms ------------------------------------------------------------------------

    def _wall_term(self, line: Line, wall: OneWall, remaining: Optional[float]) -> _Term:
        """Eq. 3.4 for the wall ``line`` (robot frame, oriented along the travel)."""
        g = self.tunables.wall_follow
        u = line.direction
        n = -wall.side.sign * line.normal  # from the wall toward the robot
        y_target, body_target = self._target(wall)
        l_c = self.robot.control_point
        q_dot = control_point_velocity(self.integrator.v, self.integrator.w, l_c)
        y_pc = float((np.array([l_c, 0.0]) - line.point) @ n)
        clearance = float(np.min((self.robot.footprint - line.point) @ n))
        alpha = -math.atan2(u[1], u[0])  # heading relative to the wall
        if remaining is None:
            along = g.drive
        else:
            along = -saturated_spring(remaining, g.k_x, g.drive / g.k_x)
        along -= g.k_xdot * float(q_dot @ u)
        lateral = saturated_spring(y_pc - y_target, g.k_y, g.lateral_saturation)
        lateral += min(barrier_force(clearance, body_target, g.barrier), 10.0 * g.drive)
        lateral -= g.k_ydot * float(q_dot @ n)
        torque = -g.k_alpha * alpha - g.k_thetadot * self.integrator.w
        return _Term(along * u + lateral * n, torque)

    def _ring_term(self, centre: FloatArray, radius: float, circulation: float) -> _Term:
        """P_sw (§3.6.4) round ``centre`` (robot frame) plus the tangential drive."""
        g = self.tunables.wall_follow
        l_c = self.robot.control_point
        pc = np.array([l_c, 0.0])
        rel = pc - centre
        rho = max(float(np.hypot(*rel)), 1e-6)
        e_rho = rel / rho
        tangent = _rotate(e_rho, circulation * math.pi / 2.0)
        # the control point on radius √(R² − l_c²) puts the axle centre on R (tangent heading)
        r_pc = math.sqrt(max(radius * radius - l_c * l_c, 0.25 * radius * radius))
        q_dot = control_point_velocity(self.integrator.v, self.integrator.w, l_c)
        limit = g.k_y * g.lateral_saturation
        radial = g.ring_gain * ring_force(rho, r_pc, g.ring_softening)
        radial = max(-limit, min(10.0 * limit, radial)) - g.k_ydot * float(q_dot @ e_rho)
        along = g.drive - g.k_xdot * float(q_dot @ tangent)
        alpha = -math.atan2(tangent[1], tangent[0])
        w_ref = circulation * float(q_dot @ tangent) / rho
        torque = -g.k_alpha * alpha - g.k_thetadot * (self.integrator.w - w_ref)
        return _Term(along * tangent + radial * e_rho, torque)

    @staticmethod
    def _blend(a: _Term, b: _Term, f: float) -> _Term:
        return _Term((1.0 - f) * a.force + f * b.force, (1.0 - f) * a.torque + f * b.torque)

    # -- the cycle --------------------------------------------------------------------------

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        self.laser_azimuth = None  # asked again below only while a servoed search runs
        pose = observation.pose
        step = np.array([pose.x - self._last_pose.x, pose.y - self._last_pose.y])
        self._last_pose = pose
        percept = build_percept(observation, self.robot, self.tunables.perception)
        self.info = {"wall": self._index + 1, **self._event_info}
        if self._tracker is None and not self._acquire(percept, pose, now):
            self.integrator.damp(self.tunables.stop.damping, dt)
            return
        assert self._tracker is not None
        if self._switch is None and self.phase != "SWITCH_SIDE":
            line_odom = self._tracker.line_odom
            if line_odom is not None:
                self._progress += float(step @ line_odom.direction)
        self._side_switch_travel += float(np.hypot(*step))

        task_lines: list[FloatArray] = []
        if self._switch is not None:
            term = self._switch_cycle(observation, percept, pose, task_lines)
        elif self.phase == "SWITCH_SIDE":
            term = self._side_switch_cycle(percept, pose, task_lines)
        else:
            term = self._follow_cycle(observation, percept, pose, now, float(np.hypot(*step)),
                                      task_lines)
        if term is None or self._pending is not None:
            self.integrator.damp(self.tunables.stop.damping, dt)
            return
        keep_seg, keep_pt = task_object_masks(percept, task_lines, self.tunables.perception)
        f_rep, t_rep, nearest = repulsion(percept, self.tunables.repulsion, keep_seg, keep_pt)
        self.integrator.step(term.force + f_rep, term.torque + t_rep, dt)
        self.info["obstacle_clearance"] = nearest
        self.info["v"] = self.integrator.v
        if self._switch is not None:
            self._min_switch_speed = min(self._min_switch_speed, self.integrator.v)
            self._event_info["min_switch_speed"] = self._min_switch_speed
            self.info["min_switch_speed"] = self._min_switch_speed
        if self._monitor.update(self.integrator.v, self.integrator.w, dt, now):
            remaining = self.info.get("remaining")
            if isinstance(remaining, float) and abs(remaining) <= END_SETTLE_DISTANCE:
                self._arrive()  # the slow end of the final approach
            else:
                self.finish(ActionStatus.LOCAL_MINIMUM, "held in a potential well")

    def _arrive(self) -> None:
        """At the End_Follow stop: DONE, or WALL_LOST if the stop was a wall ending early."""
        if self.info.get("wall_ends_early") is True:
            wall = self.wall
            self.finish(ActionStatus.WALL_LOST,
                        f"wall {self._index + 1} ends at {self._progress:.2f} m, before "
                        f"L1 = {wall.blind_length:.2f} m (gap wider than max_opening?)")
        else:
            self.finish(ActionStatus.DONE)

    def _acquire(self, percept: Percept, pose: Pose2D, now: float) -> bool:
        tracker = WallTracker(self.wall.side.sign, self.tunables.wall, self.spec.max_opening)
        view = tracker.acquire(percept, pose)
        if view is None:
            self.phase = "ACQUIRE"
            if now >= self._acquire_deadline:
                self.finish(ActionStatus.NO_WALL, f"no wall on the {self.wall.side.value} side")
            return False
        alpha = -math.atan2(view.line.direction[1], view.line.direction[0])
        limit = (self.spec.max_approach_angle if self.spec.max_approach_angle is not None
                 else self.tunables.wall_follow.max_approach_angle)
        if abs(alpha) > limit:
            self.info["alpha"] = alpha
            self.finish(ActionStatus.BAD_APPROACH,
                        f"approach angle {abs(alpha):.2f} rad exceeds α_m = {limit:.2f} rad")
            return False
        self._tracker = tracker
        self.phase = "FOLLOW"
        return True

    def _task_segment(self, line: Line, back: float, ahead: float) -> FloatArray:
        foot = foot_of_origin(line)
        return np.array([foot - back * line.direction, foot + ahead * line.direction])

    def _follow_cycle(self, obs: Observation, percept: Percept, pose: Pose2D, now: float,
                      step_length: float, task_lines: list[FloatArray]) -> Optional[_Term]:
        g = self.tunables.wall_follow
        wall = self.wall
        assert self._tracker is not None
        view = self._tracker.update(percept, pose)
        assert view is not None
        if view.seen:
            self._lost_travel = 0.0
        else:
            self._lost_travel += step_length
            if self._lost_travel > self.spec.max_opening:
                self.finish(ActionStatus.WALL_LOST,
                            f"wall unseen over {self._lost_travel:.2f} m (max_opening "
                            f"{self.spec.max_opening} m)")
                return None
        line = view.line
        u = line.direction
        foot = foot_of_origin(line)
        task_lines.append(self._task_segment(line, 3.0, 10.0))
        vertex_robot = self._detect_vertex(obs, percept, view, pose, now)
        if (vertex_robot is not None and wall.vertex.type is VertexType.CONVEX
                and float((vertex_robot - foot) @ u) < CONVEX_FREEZE_DISTANCE):
            # near an outside corner the side measures mix both faces: hold the wall line
            self._tracker.frozen = True
        remaining: Optional[float] = None
        kind = wall.vertex.type
        wall_end = self._early_wall_end(view, vertex_robot, wall)
        if wall.vertex.action is VertexAction.END_FOLLOW:
            if kind is VertexType.NONE:
                remaining = wall.blind_length - self._progress
            elif vertex_robot is not None:
                remaining = self._end_abscissa(vertex_robot, line, wall)
        elif wall.vertex.action is VertexAction.SWITCH_WALL and vertex_robot is not None:
            self._maybe_start_switch(vertex_robot, view, pose)
        elif wall.vertex.action is VertexAction.SWITCH_SIDE:
            self._maybe_start_side_switch(percept, pose)

        y_target, _ = self._target(wall)
        self.info.update({
            "progress": self._progress,
            "distance": float(-(line.point @ (-wall.side.sign * line.normal))),
            "distance_error": float(-(line.point @ (-wall.side.sign * line.normal))) - y_target,
            "alpha": -math.atan2(u[1], u[0]),
            "wall_seen": view.seen,
        })
        if vertex_robot is not None:
            self.info["vertex_abscissa"] = float((vertex_robot - foot) @ u)
        ends_early = wall_end is not None and (remaining is None or wall_end < remaining)
        if ends_early:
            assert wall_end is not None
            remaining = wall_end
        if remaining is not None:
            self.info["remaining"] = remaining
            self.info["wall_ends_early"] = ends_early
            self.phase = "END"
            if abs(remaining) <= g.end_tolerance and abs(self.integrator.v) <= g.rest_speed:
                self._arrive()
                return None
        elif self.phase != "SWITCH_SIDE":
            self.phase = "FOLLOW" if self._switch is None else "SWITCH"
        window_end = wall.blind_length + wall.search_length
        needs_event = kind is not VertexType.NONE or (
            wall.vertex.action is VertexAction.SWITCH_SIDE)
        if (needs_event and self._vertex_odom is None and self._switch is None
                and self.phase != "SWITCH_SIDE" and self._progress > window_end):
            self.finish(ActionStatus.VERTEX_NOT_FOUND,
                        f"no {kind.value.lower()} vertex within [{wall.blind_length:.2f}, "
                        f"{window_end:.2f}] m of wall {self._index + 1}")
            return None
        return self._wall_term(line, wall, remaining)

    def _early_wall_end(self, view: WallView, vertex: Optional[FloatArray], wall: OneWall
                        ) -> Optional[float]:
        """Remaining length to the end of the wall when the laser sees it end before L1.

        A gap wider than ``max_opening`` is not merged, so the wall ends there: the robot
        stops at its end (the thesis' P_x-minimum at a segment end, §3.3.3 item 2) and the
        action replies WALL_LOST. The end is remembered in odom (the front laser loses it as
        it comes abeam) and forgotten if the wall is later seen to go on past it.
        """
        if vertex is not None:
            self._wall_end_odom = None
            return None
        pose = self._last_pose
        line = view.line
        foot = foot_of_origin(line)
        if self._wall_end_odom is not None:
            known = pose.inverse_transform_points(self._wall_end_odom)
            known_along = float((known - foot) @ line.direction)
            margin = WALL_END_MARGIN
            if any(lo <= known_along + margin and hi > known_along + margin
                   for lo, hi in view.laser_intervals):
                self._wall_end_odom = None  # the (merged) wall goes on past it: no end there
        end = laser_convex_vertex(view, self.tunables.vertex)
        if end is not None:
            along = float((end - foot) @ line.direction)
            early = (self._progress + along
                     < wall.blind_length - self.tunables.wall_follow.end_tolerance)
            first = self._wall_end_odom is None and early
            refine = (self._wall_end_odom is not None
                      and along >= self.tunables.vertex.track_min_abscissa)
            if first or refine:
                self._wall_end_odom = pose.transform_points(end)
        if self._wall_end_odom is None:
            return None
        known = pose.inverse_transform_points(self._wall_end_odom)
        return float((known - foot) @ line.direction)

    def _end_abscissa(self, vertex: FloatArray, line: Line, wall: OneWall) -> float:
        """Remaining length to the End_Follow stop, along the wall."""
        if wall.vertex.type is VertexType.CONVEX:
            return float((vertex - foot_of_origin(line)) @ line.direction)
        assert self._corner_frontal is not None
        frontal = self._corner_frontal.in_frame_of(self._last_pose)
        stop = self._offset_crossing(line, wall, frontal, wall)
        return float(stop @ line.direction) if stop is not None else 0.0

    def _offset_line(self, line: Line, wall: OneWall) -> Line:
        y_target, _ = self._target(wall)
        n = -wall.side.sign * line.normal
        return Line(line.point + y_target * n, line.direction)

    def _offset_crossing(self, a: Line, wall_a: OneWall, b: Line, wall_b: OneWall
                         ) -> Optional[FloatArray]:
        return intersect_lines(self._offset_line(a, wall_a), self._offset_line(b, wall_b))

    # -- vertex detection -------------------------------------------------------------------

    def _in_window(self, abscissa: float, wall: OneWall) -> bool:
        lo, hi = wall.window
        return lo <= abscissa <= hi

    def _detect_vertex(self, obs: Observation, percept: Percept, view: WallView, pose: Pose2D,
                       now: float) -> Optional[FloatArray]:
        """The accepted vertex in the robot frame (updated while tracked), or None."""
        wall = self.wall
        vp = self.tunables.vertex
        line = view.line
        foot = foot_of_origin(line)
        candidate: Optional[FloatArray] = None
        source = ""
        frontal: Optional[Line] = None
        if wall.vertex.type is VertexType.CONVEX:
            method = self.spec.vertex_detection
            use_laser = method is VertexDetection.LASER or (
                method is VertexDetection.AUTO and obs.laser is not None)
            if method is VertexDetection.SERVOED:
                candidate = self._servoed_cycle(obs, line, pose)
                source = "servoed"
            elif use_laser:
                candidate = laser_convex_vertex(view, vp)
                source = "laser"
            elif obs.sonar is not None:
                candidate = sonar_convex_vertex(obs.sonar, line, wall.side.sign, vp)
                source = "sonar"
        elif wall.vertex.type is VertexType.CONCAVE:
            corner = concave_vertex(percept, line, wall.side.sign, view.matched, vp)
            if corner is not None:
                candidate, frontal = corner.vertex, corner.frontal
                source = "laser" if percept.source[corner.segment_index] == 0 else "sonar"
        if candidate is not None:
            abscissa = self._progress + float((candidate - foot) @ line.direction)
            odom = pose.transform_points(candidate)
            if self._vertex_odom is None:
                if self._in_window(abscissa, wall):
                    self._vertex_odom = odom
                    self._vertex_source = source
                    self.events.append(VertexEvent(
                        self._index, abscissa, wall.vertex.type, source,
                        (float(odom[0]), float(odom[1])), now))
                    self._set_event_info()
            elif (float(np.hypot(*(odom - self._vertex_odom))) <= 0.3
                  and float(candidate[0]) >= vp.track_min_abscissa and self._switch is None):
                self._vertex_odom = odom  # tracked continuously (§3.6.3)
                event = self.events[-1]
                self.events[-1] = VertexEvent(event.wall, abscissa, event.kind, event.source,
                                              (float(odom[0]), float(odom[1])), event.time)
                self._set_event_info()
            if frontal is not None and self._vertex_odom is not None:
                self._corner_frontal = frontal.transformed(pose)
        if self._vertex_odom is None:
            return None
        return pose.inverse_transform_points(self._vertex_odom)

    def _servoed_cycle(self, obs: Observation, line: Line, pose: Pose2D
                       ) -> Optional[FloatArray]:
        """One cycle of the servoed search on the current wall; asks the next azimuth."""
        if self._servoed_wall != self._index:  # a new wall: a new search
            self._servoed.reset()
            self._servoed_wall = self._index
        candidate = self._servoed.update(obs.shot, line, pose)
        if candidate is None:
            self.laser_azimuth = self._servoed.aim(line, pose)
        self.info["servoed_shots"] = self._servoed.shots
        return candidate

    def _set_event_info(self) -> None:
        event = self.events[-1]
        k = event.wall + 1
        self._event_info[f"vertex{k}_abscissa"] = event.abscissa
        self._event_info[f"vertex{k}_x"] = event.position[0]
        self._event_info[f"vertex{k}_y"] = event.position[1]
        self._event_info[f"vertex{k}_source"] = event.source
        self.info.update(self._event_info)

    # -- wall switch ------------------------------------------------------------------------

    def _maybe_start_switch(self, vertex: FloatArray, view: WallView, pose: Pose2D) -> None:
        """Prepare the switch circle; enter SWITCH once the approach function is non-zero."""
        g = self.tunables.wall_follow
        wall = self.wall
        nxt = self.spec.walls[self._index + 1]
        line = view.line
        s = wall.side.sign
        if wall.vertex.type is VertexType.CONVEX:
            y_target, _ = self._target(wall)
            centre = vertex
            radius = y_target
            circulation = s  # right wall: clockwise round the vertex
            u_next = _rotate(line.direction, s * wall.vertex.angle)
            next_line = Line(vertex.copy(), u_next)
            turn = wall.vertex.angle
            start = vertex + y_target * (-s * line.normal)  # arc start: abeam the vertex
            origin = vertex
        else:
            if self._corner_frontal is None:
                return
            frontal = self._corner_frontal.in_frame_of(pose)
            crossing = self._offset_crossing(line, wall, frontal, nxt)
            if crossing is None:
                return
            turn = math.acos(max(-1.0, min(1.0, float(line.direction @ frontal.direction))))
            radius = g.cruise_speed / (g.concave_turn_speed_fraction * self.robot.limits.w_max)
            half = 0.5 * (math.pi - turn)  # half the interior angle of the two follow lines
            back = radius / math.tan(half)
            bisector = -line.direction + frontal.direction
            bisector /= max(float(np.hypot(*bisector)), 1e-9)
            centre = crossing + (radius / math.sin(half)) * bisector
            circulation = -s  # right wall: counter-clockwise round the inside corner
            next_line = frontal
            start = crossing - back * line.direction
            origin = crossing
        x_start = float(start[0])
        if approach_switch(x_start, g.switch_slope) < 0.01:
            return
        self._switch = _Switch(
            centre=pose.transform_points(centre),
            radius=radius,
            circulation=circulation,
            turn=turn,
            origin=pose.transform_points(origin),
            next_line=next_line.transformed(pose),
            start=pose.transform_points(start),
        )
        self._next_tracker = WallTracker(nxt.side.sign, self.tunables.wall, self.spec.max_opening)
        self._next_tracker.set_line(next_line, pose)
        self.phase = "SWITCH"

    def _switch_cycle(self, obs: Observation, percept: Percept, pose: Pose2D,
                      task_lines: list[FloatArray]) -> Optional[_Term]:
        g = self.tunables.wall_follow
        sw = self._switch
        assert sw is not None and self._tracker is not None and self._next_tracker is not None
        wall = self.wall
        nxt = self.spec.walls[self._index + 1]
        centre = pose.inverse_transform_points(sw.centre)
        ring = self._ring_term(centre, sw.radius, sw.circulation)
        next_view = self._next_tracker.update(percept, pose)
        assert next_view is not None
        task_lines.append(self._task_segment(next_view.line, 3.0, 10.0))
        self.phase = "SWITCH"
        if not sw.started_turn:
            view = self._tracker.update(percept, pose)
            assert view is not None
            task_lines.append(self._task_segment(view.line, 3.0, 10.0))
            start = pose.inverse_transform_points(sw.start)
            x_s = float(start[0])
            sw.f_wf = max(sw.f_wf, approach_switch(x_s, g.switch_slope))
            self.info.update({"x_s": x_s, "f_wf": sw.f_wf, "f_sw": 0.0})
            if x_s > 0.0:
                return self._blend(self._wall_term(view.line, wall, None), ring, sw.f_wf)
            sw.started_turn = True
            sw.counter = RotationCounter(pose.theta)
        assert sw.counter is not None
        turned = sw.counter.update(pose.theta)
        slope = g.turn_slope_factor / max(sw.turn, 1e-3)
        sw.f_sw = max(sw.f_sw, turn_switch(turned, slope))
        # done when the heading has come round to the next wall (the turn may have begun
        # before t0, and the wall angle is only known to the sensors' accuracy)
        alpha_next = -math.atan2(next_view.line.direction[1], next_view.line.direction[0])
        self.info.update({"turned": turned, "f_wf": 1.0, "f_sw": sw.f_sw,
                          "alpha_next": alpha_next})
        if abs(alpha_next) <= g.switch_turn_tolerance:
            self._complete_switch(pose)
            return self._wall_term(next_view.line, nxt, None)
        return self._blend(ring, self._wall_term(next_view.line, nxt, None), sw.f_sw)

    def _complete_switch(self, pose: Pose2D) -> None:
        sw = self._switch
        assert sw is not None and self._next_tracker is not None
        line = self._next_tracker.line_odom
        assert line is not None
        self._index += 1
        self._tracker = self._next_tracker
        self._next_tracker = None
        self._progress = float((pose.position - sw.origin) @ line.direction)
        self._lost_travel = 0.0
        self._vertex_odom = None
        self._corner_frontal = None
        self._wall_end_odom = None
        self._switch = None
        self.phase = "FOLLOW"
        self.info["wall"] = self._index + 1

    # -- side switch ------------------------------------------------------------------------

    def _maybe_start_side_switch(self, percept: Percept, pose: Pose2D) -> None:
        wall = self.wall
        if self._progress < wall.blind_length:
            return
        nxt = self.spec.walls[self._index + 1]
        tracker = WallTracker(nxt.side.sign, self.tunables.wall, self.spec.max_opening)
        view = tracker.acquire(percept, pose)
        if view is None:
            return
        abscissa = self._progress
        if not self._in_window(abscissa, wall):
            return
        self._next_tracker = tracker
        self._vertex_odom = pose.position
        self.events.append(VertexEvent(self._index, abscissa, VertexType.NONE, "side",
                                       (pose.x, pose.y), 0.0))
        self._set_event_info()
        self._side_switch_travel = 0.0
        self.phase = "SWITCH_SIDE"

    def _side_switch_cycle(self, percept: Percept, pose: Pose2D,
                           task_lines: list[FloatArray]) -> Optional[_Term]:
        g = self.tunables.wall_follow
        assert self._tracker is not None and self._next_tracker is not None
        view = self._tracker.update(percept, pose)
        next_view = self._next_tracker.update(percept, pose)
        assert view is not None and next_view is not None
        task_lines.append(self._task_segment(view.line, 3.0, 10.0))
        task_lines.append(self._task_segment(next_view.line, 3.0, 10.0))
        f = turn_switch(self._side_switch_travel, 3.0 / g.side_switch_length)
        self.info.update({"f_side": f})
        nxt = self.spec.walls[self._index + 1]
        term = self._blend(self._wall_term(view.line, self.wall, None),
                           self._wall_term(next_view.line, nxt, None), f)
        if f >= 0.95:
            self._index += 1
            self._tracker = self._next_tracker
            self._next_tracker = None
            self._progress = 0.0
            self._lost_travel = 0.0
            self._vertex_odom = None
            self.phase = "FOLLOW"
        return term


def gains_summary(g: WallFollowGains, control_point: float) -> dict[str, float]:
    """Derived numbers of the wall-follow tuning (DERIVATIONS.md §5): cruise speed, steady
    approach angle ``k_y e_sat / (l_c k_α + k_ẏ v)``, stability margin of the linearised loop."""
    v = g.cruise_speed
    approach = g.k_y * g.lateral_saturation / (control_point * g.k_alpha + g.k_ydot * v)
    c = g.k_ydot + g.k_thetadot
    b = g.k_ydot * v / control_point + g.k_alpha
    margin = (b + g.k_y) * c - v * g.k_y / control_point
    return {"cruise_speed": v, "approach_angle": approach, "routh_margin": margin}


__all__ = [
    "DwReference",
    "OneWall",
    "Vertex",
    "VertexDetection",
    "VertexEvent",
    "WallFollow",
    "WallFollowAction",
    "gains_summary",
]
