"""Free-space displacements: SBC_TURN, SBC_MOVE, SBC_ARC (thesis §4.3, fig. 4.3).

"Basic Hilare functions" run on odometric (proprioceptive) feedback: the same task-potential
command with the goal distance measured by odometry instead of perception (§3.2). Each is a
braking profile on the remaining length or rotation: the set-point is the largest speed from
which the robot still stops in what remains, ``min(v_lim, √(2 a e), e/dt)`` (see
:func:`hilare_sbc.control.braking_speed`), saturated by the robot limits (§1.7.5). No
repulsion is added: the planner guarantees these moves collision-free (Ch. 4).

* ``SBC_TURN(Δθ)``: turn on the spot about the axle centre by Δθ (signed, CCW +; may exceed π).
* ``SBC_MOVE(Move1(Δθ, ΔL), Move2(...)...)``: each leg rotates first, then goes straight by the
  signed length ΔL (negative: backward).
* ``SBC_ARC(Δθ, r, u)``: a circular arc of radius r changing the heading by Δθ, forward or
  backward; ``v`` and ``ω = v/r`` are commanded in proportion and both limits are respected
  (``v ≤ min(v_max, ω_max r)``, ``v̇ ≤ min(a_max, ω̇_max r)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional

from hilare.models.geometry import Pose2D, wrap_angle
from hilare_sbc.action import Action, check_finite, check_positive
from hilare_sbc.body import RobotModel
from hilare_sbc.control import RotationCounter, braking_speed
from hilare_sbc.observation import Observation
from hilare_sbc.status import ActionStatus, Direction
from hilare_sbc.tunables import Tunables


@dataclass(frozen=True)
class Turn:
    """SBC_TURN(Δθ): rotation on the spot [rad], CCW positive."""

    dtheta: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "dtheta", check_finite("Turn dtheta", self.dtheta))


@dataclass(frozen=True)
class MoveLeg:
    """One ``Move_i(Δθ, ΔL)`` of SBC_MOVE: rotate by Δθ [rad], then go straight ΔL [m]."""

    dtheta: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "dtheta", check_finite("Move dtheta", self.dtheta))
        object.__setattr__(self, "length", check_finite("Move length", self.length))


@dataclass(frozen=True)
class Move:
    """SBC_MOVE(Move1, Move2, ...): legs executed in order."""

    legs: tuple[MoveLeg, ...]

    def __post_init__(self) -> None:
        legs = tuple(self.legs)
        if not legs:
            raise ValueError("Move needs at least one leg")
        for leg in legs:
            if not isinstance(leg, MoveLeg):
                raise ValueError(f"Move legs must be MoveLeg, got {type(leg).__name__}")
        object.__setattr__(self, "legs", legs)

    @classmethod
    def of(cls, *pairs: tuple[float, float]) -> Move:
        """``Move.of((Δθ1, ΔL1), (Δθ2, ΔL2))``."""
        return cls(tuple(MoveLeg(a, b) for a, b in pairs))


@dataclass(frozen=True)
class Arc:
    """SBC_ARC(Δθ, r, u): heading change [rad] (≠ 0) along a circle of radius r [m] (> 0)."""

    dtheta: float
    radius: float
    direction: Direction = Direction.FORWARD

    def __post_init__(self) -> None:
        dtheta = check_finite("Arc dtheta", self.dtheta)
        if dtheta == 0.0:
            raise ValueError("Arc dtheta must not be 0 (a straight line is SBC_MOVE)")
        object.__setattr__(self, "dtheta", dtheta)
        object.__setattr__(self, "radius", check_positive("Arc radius", self.radius))
        if not isinstance(self.direction, Direction):
            raise ValueError(f"Arc direction must be FORWARD or BACKWARD, got {self.direction!r}")


class TurnAction(Action):
    """Executes :class:`Turn`."""

    request_name: ClassVar[str] = "SBC_TURN"

    def __init__(self, request: Turn, robot: RobotModel, tunables: Optional[Tunables] = None
                 ) -> None:
        super().__init__(request, robot, tunables)
        self.turn: Turn = request
        self._rotation = RotationCounter(0.0)

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._rotation = RotationCounter(pose.theta)
        self.phase = "TURN"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.free_space
        lim = self.robot.limits
        remaining = self.turn.dtheta - self._rotation.update(observation.pose.theta)
        self.info = {"remaining_rotation": remaining}
        if abs(remaining) <= g.angle_tolerance:
            self.finish(ActionStatus.DONE)
            return
        w = braking_speed(remaining, g.speed_fraction * lim.w_max,
                          g.deceleration_fraction * lim.alpha_max, dt)
        self.integrator.command(0.0, w, dt)


class MoveAction(Action):
    """Executes :class:`Move`: per leg a TURN phase, then a STRAIGHT phase."""

    request_name: ClassVar[str] = "SBC_MOVE"

    def __init__(self, request: Move, robot: RobotModel, tunables: Optional[Tunables] = None
                 ) -> None:
        super().__init__(request, robot, tunables)
        self.move: Move = request
        self._leg = 0
        self._turning = True
        self._rotation = RotationCounter(0.0)
        self._leg_start = Pose2D()
        self._leg_heading = 0.0

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._start_leg(0, pose)

    def _start_leg(self, index: int, pose: Pose2D) -> None:
        self._leg = index
        self._turning = True
        self._rotation = RotationCounter(pose.theta)
        self._leg_heading = pose.theta + self.move.legs[index].dtheta
        self.phase = f"TURN_{index + 1}"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.free_space
        lim = self.robot.limits
        pose = observation.pose
        leg = self.move.legs[self._leg]
        if self._turning:
            remaining = leg.dtheta - self._rotation.update(pose.theta)
            self.info = {"leg": self._leg + 1, "remaining_rotation": remaining}
            if abs(remaining) > g.angle_tolerance or abs(self.integrator.w) > lim.alpha_max * dt:
                w = braking_speed(remaining, g.speed_fraction * lim.w_max,
                                  g.deceleration_fraction * lim.alpha_max, dt)
                self.integrator.command(0.0, w, dt)
                return
            self._turning = False
            self._leg_start = pose
            self.phase = f"STRAIGHT_{self._leg + 1}"
        u = (math.cos(self._leg_heading), math.sin(self._leg_heading))
        progress = (pose.x - self._leg_start.x) * u[0] + (pose.y - self._leg_start.y) * u[1]
        remaining = leg.length - progress
        self.info = {"leg": self._leg + 1, "remaining_length": remaining}
        if abs(remaining) <= g.position_tolerance and abs(self.integrator.v) <= lim.a_max * dt:
            if self._leg + 1 < len(self.move.legs):
                self._start_leg(self._leg + 1, pose)
                self.integrator.command(0.0, 0.0, dt)
                return
            self.finish(ActionStatus.DONE)
            return
        v = braking_speed(remaining, g.speed_fraction * lim.v_max,
                          g.deceleration_fraction * lim.a_max, dt)
        w = g.heading_gain * wrap_angle(self._leg_heading - pose.theta)
        self.integrator.command(v, w, dt)


class ArcAction(Action):
    """Executes :class:`Arc`."""

    request_name: ClassVar[str] = "SBC_ARC"

    def __init__(self, request: Arc, robot: RobotModel, tunables: Optional[Tunables] = None
                 ) -> None:
        super().__init__(request, robot, tunables)
        self.arc: Arc = request
        self._rotation = RotationCounter(0.0)

    def _begin(self, pose: Pose2D, now: float) -> None:
        self._rotation = RotationCounter(pose.theta)
        self.phase = "ARC"

    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        g = self.tunables.free_space
        lim = self.robot.limits
        r = self.arc.radius
        remaining = self.arc.dtheta - self._rotation.update(observation.pose.theta)
        self.info = {"remaining_rotation": remaining, "remaining_length": r * abs(remaining)}
        if abs(remaining) <= g.angle_tolerance:
            self.finish(ActionStatus.DONE)
            return
        speed_limit = g.speed_fraction * min(lim.v_max, lim.w_max * r)
        deceleration = g.deceleration_fraction * min(lim.a_max, lim.alpha_max * r)
        # the signed remaining rotation sets ω's sign; the path length sets the speed
        speed = braking_speed(r * remaining, speed_limit, deceleration, dt)
        # ramp the path speed ourselves so that v and ω stay in the ratio r (the per-axis
        # saturations of Loco would otherwise bend the arc while accelerating)
        reachable = abs(self.integrator.v) + deceleration * dt
        speed = math.copysign(min(abs(speed), reachable), speed)
        turn_sign = math.copysign(1.0, self.arc.dtheta)
        v = self.arc.direction.sign * turn_sign * speed
        self.integrator.command(v, speed / r, dt)


__all__ = ["Arc", "ArcAction", "Move", "MoveAction", "MoveLeg", "Turn", "TurnAction"]
