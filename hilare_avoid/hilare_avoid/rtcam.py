"""RtCam: collision-free motion toward a goal with the rotational potential ([K] §1.7).

One cycle (digest §3.3): the hyperbolic attraction (eq. 1.21) at the control point
``q = X + l_c R``, plus the repulsion of every segment (eq. 1.16-1.19, one φ per segment) and
point (§1.7.3-1.7.4) closer than its clearing distance, plus the optional damping ``−k_v q̇``;
the resultant becomes ``(v, ω)`` by the §1.7.5 law with the κ_τ torque term, capped by the
braking distance and saturated; the potential-well monitor (eq. 1.23) ends the run with
``LOCAL_MINIMUM``. :class:`ForceField` holds the parts RtPtCam reuses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.kinematics import KinematicLimits
from hilare.models.robot import RobotProfile
from hilare_avoid import command, potentials
from hilare_avoid.obstacles import (
    BodyBox,
    ObstacleSet,
    point_body_contacts,
    segment_geometry,
)
from hilare_avoid.params import AvoidParams
from hilare_avoid.well import PotentialWellDetector

if TYPE_CHECKING:
    from hilare_avoid.rtptcam import SetPoint

RUNNING = "RUNNING"
GOAL = "GOAL"
LOCAL_MINIMUM = "LOCAL_MINIMUM"
MAX_DRIFT = "MAX_DRIFT"
WAITING = "WAITING"
"""RtPtCam only: less than ``l_m`` buffered, the robot holds still (§2.2.3)."""
TERMINAL = (GOAL, LOCAL_MINIMUM, MAX_DRIFT)


@dataclass
class AvoidOutput:
    """What one Avoid cycle produces.

    Attributes:
        v, w: saturated command [m/s, rad/s].
        force: resultant (attraction + repulsion + damping) in the world frame.
        torque: summed rotational torque ``Σ F_φ`` (eq. 1.18).
        repulsion: summed repulsion in the world frame (eq. 1.19).
        repulsion_norm: ``‖F_r‖``, compared with ``f_eps`` by RtPtCam (§2.2.3).
        min_distance: smallest body distance to any obstacle [m] (inf without obstacles).
        active_obstacles: obstacles closer than their clearing distance.
        status: ``RUNNING``, ``GOAL``, ``LOCAL_MINIMUM``, ``MAX_DRIFT`` (or ``WAITING``).
        attraction_point: where the control point is attracted, world frame.
        state: RtPtCam state ``NOMINAL``/``AVOIDANCE``/``SMOOTHING`` ("" for RtCam).
        reference: the set-point passed through in NOMINAL, else None.
        d0_known, d0_unknown: clearing distances used this cycle [m].
        v_cap: braking-distance speed cap [m/s] (inf when off or nothing ahead).
        rejected: obstacle rows dropped for non-finite coordinates (from the ObstacleSet).
        projection: RtPtCam projection abscissa on the trajectory [m] (nan for RtCam).
        target_at_end: RtPtCam: q* is the window end f̄(T') (eq. 2.5/2.7 "else" branch or clip).
    """

    v: float
    w: float
    force: tuple[float, float]
    torque: float
    repulsion: tuple[float, float]
    repulsion_norm: float
    min_distance: float
    active_obstacles: int
    status: str
    attraction_point: tuple[float, float]
    state: str = ""
    reference: Optional[SetPoint] = None
    d0_known: float = math.nan
    d0_unknown: float = math.nan
    v_cap: float = math.inf
    rejected: int = 0
    projection: float = math.nan
    target_at_end: bool = False


@dataclass
class Repulsion:
    """Summed repulsion of one obstacle set, in the robot frame."""

    force: FloatArray      # (2,) robot frame
    torque: float
    min_distance: float
    active: int
    contacts: FloatArray   # (k, 2) candidate contact body points within the stop horizon
    normals: FloatArray    # (k, 2) their unit normals obstacle → robot
    gaps: FloatArray       # (k,) their gaps [m]
    segments: FloatArray = field(default_factory=lambda: np.empty((0, 4)))
    points: FloatArray = field(default_factory=lambda: np.empty((0, 2)))
    body: Optional[BodyBox] = None
    band_margin: float = 0.0
    _free: dict[bool, float] = field(default_factory=dict, repr=False)

    def free_travel(self, forward: bool) -> float:
        """Body translation to contact along ±x [m] (computed on demand, once per direction)."""
        if forward not in self._free:
            if self.body is None or (self.segments.shape[0] + self.points.shape[0]) == 0:
                self._free[forward] = math.inf
            else:
                b = self.body
                self._free[forward] = command.free_travel(
                    b.front, b.back, b.half_width + self.band_margin, self.segments,
                    self.points, forward,
                )
        return self._free[forward]


class ForceField:
    """The parts of RtCam that RtPtCam reuses: repulsion, attraction, force → command.

    Args:
        params: tunables.
        profile: robot footprint (its bounding rectangle) and limits.
        adaptive_clearance: per-class clearing distances (d0c known, d0i unknown) instead of
            the single ``d0``.
    """

    def __init__(
        self, params: AvoidParams, profile: RobotProfile, adaptive_clearance: bool
    ) -> None:
        self.params = params
        self.body = BodyBox.from_profile(profile)
        self.limits: KinematicLimits = profile.limits
        self.adaptive_clearance = adaptive_clearance
        self.classical = params.mode == "classical"
        self.d0_unknown = params.d0i(self.limits) if adaptive_clearance else params.d0
        if params.d_nc >= self.d0_unknown:
            raise ValueError(
                f"d_nc ({params.d_nc}) must be < the unknown-obstacle clearance {self.d0_unknown}"
            )
        self._k1_unknown = params.k1_for(self.d0_unknown)
        lim = self.limits
        # farthest a body point can move while braking from full speed (approach_scale input)
        self.stop_horizon = (
            lim.v_max**2 / (2.0 * lim.a_max)
            + profile.footprint_radius() * lim.w_max**2 / (2.0 * lim.alpha_max)
            + params.d_stop
        )

    def clearances(self, s: float) -> tuple[float, float]:
        """(d0 known, d0 unknown) at curvilinear abscissa / travelled distance ``s``."""
        if not self.adaptive_clearance:
            return self.params.d0, self.params.d0
        return self.params.d0c(s), self.d0_unknown

    def repulsion(self, obstacles: ObstacleSet, s: float) -> Repulsion:
        """Σ eq. 1.18 over segments and Σ §1.7.3 point forces over points (eq. 1.19)."""
        p = self.params
        body = self.body
        fx = fy = 0.0
        torque = 0.0
        min_distance = math.inf
        active = 0
        d0_known, d0_unknown = self.clearances(s)
        k1_known = p.k1_for(d0_known)
        segs, pts = obstacles.segments, obstacles.points
        near_contacts: list[FloatArray] = []
        near_normals: list[FloatArray] = []
        near_gaps: list[FloatArray] = []
        if segs.shape[0]:
            d, normal, (gaps, normals, contacts) = segment_geometry(
                body.front, body.back, body.half_width, segs, self.stop_horizon
            )
            near_contacts.append(contacts)
            near_normals.append(normals)
            near_gaps.append(gaps)
            distances = d.tolist()
            min_distance = min(distances)
            # a handful of segments per scan: one float loop beats numpy's per-call overhead
            for i, (di, known) in enumerate(
                zip(distances, obstacles.segment_known.tolist(), strict=True)
            ):
                clearance = d0_known if known else d0_unknown
                if di < clearance:
                    x1, y1, x2, y2 = segs[i].tolist()
                    f_y, tau = potentials.rotational_segment_force(
                        di, potentials.segment_angle(x1, y1, x2, y2, p.phi_tie_band), clearance,
                        k1_known if known else self._k1_unknown, p.k2, self.classical,
                        p.d_floor,
                    )
                    nx, ny = normal[i].tolist()
                    fx += f_y * nx
                    fy += f_y * ny
                    torque += tau
                    active += 1
        if pts.shape[0]:
            d, normal, contact = point_body_contacts(body.front, body.back, body.half_width, pts)
            min_distance = min(min_distance, float(np.minimum.reduce(d)))
            close = d < self.stop_horizon
            near_contacts.append(contact[close])
            near_normals.append(normal[close])
            near_gaps.append(d[close])
            known = obstacles.point_known
            d0 = np.where(known, d0_known, d0_unknown)
            near = d < d0
            count = int(np.count_nonzero(near))
            if count:
                k1 = np.where(known[near], k1_known, self._k1_unknown)
                f_n = potentials.point_forces(
                    d[near], d0[near], k1, p.k2, p.point_potential, p.d_floor
                )
                point_force = (f_n @ normal[near]).tolist()
                fx += point_force[0]
                fy += point_force[1]
                active += count
        safety = obstacles.safety_points
        if safety.shape[0]:
            # the rotation-aware braking constraints and the free travel only: no potential
            d, normal, contact = point_body_contacts(body.front, body.back, body.half_width,
                                                     safety)
            close = d < self.stop_horizon
            near_contacts.append(contact[close])
            near_normals.append(normal[close])
            near_gaps.append(d[close])
            pts = np.concatenate([pts, safety])
        if len(near_gaps) > 1:
            contacts = np.concatenate(near_contacts)
            normals = np.concatenate(near_normals)
            gaps = np.concatenate(near_gaps)
        elif near_gaps:
            contacts, normals, gaps = near_contacts[0], near_normals[0], near_gaps[0]
        else:
            contacts, normals, gaps = np.empty((0, 2)), np.empty((0, 2)), np.empty(0)
        return Repulsion(
            np.array([fx, fy]), torque, min_distance, active, contacts, normals, gaps, segs, pts,
            body, p.braking_band_margin,
        )

    def control_point(self, pose: Pose2D) -> FloatArray:
        """``q = X + l_c R`` (§1.7.5)."""
        lc = self.params.control_point
        return np.array([pose.x + lc * math.cos(pose.theta), pose.y + lc * math.sin(pose.theta)])

    def command(
        self,
        pose: Pose2D,
        v: float,
        w: float,
        target: FloatArray,
        rep: Repulsion,
        dt: float,
        kappa_tau: float,
    ) -> tuple[float, float, FloatArray, float]:
        """(v, ω, world resultant, speed cap) for the control point attracted to ``target``."""
        p = self.params
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        lc = p.control_point
        tx, ty = target.tolist()
        ax, ay = potentials.hyperbolic_attraction_xy(
            pose.x + lc * c, pose.y + lc * s, tx, ty, p.K_g, p.R_h
        )
        # robot-frame resultant: attraction rotated in, repulsion as is, damping (Annex C.2)
        rx, ry = rep.force.tolist()
        fx = (c * ax + s * ay) + rx
        fy = (-s * ax + c * ay) + ry
        if p.k_v > 0.0:
            # −k_v q̇ of command.damping_force, in floats
            fx += -p.k_v * v
            fy += -p.k_v * lc * w
        v_cmd, w_cmd = command.force_to_command((fx, fy), rep.torque, p.kappa_v, p.kappa_w,
                                                kappa_tau)
        v_out, w_out, v_cap = self.safety_filter(v_cmd, w_cmd, rep, v, w, dt)
        world = np.array([c * fx - s * fy, s * fx + c * fy])
        return v_out, w_out, world, v_cap

    def safety_filter(
        self, v_cmd: float, w_cmd: float, rep: Repulsion, v: float, w: float, dt: float
    ) -> tuple[float, float, float]:
        """The command for the next period, kept able to stop before every obstacle.

        Within the speeds reachable from (v, ω) in ``dt`` (the §1.7.5 saturation), the nearest
        to the command that meets :func:`hilare_avoid.command.closing_constraints`, then the
        linear cap on :func:`hilare_avoid.command.free_travel`. Returns (v, ω, cap); with
        ``braking_cap`` off, the plain saturation and an infinite cap.
        """
        lim = self.limits
        if not self.params.braking_cap:
            v_out, w_out = command.saturated_command(v_cmd, w_cmd, v, w, dt, lim)
            return v_out, w_out, math.inf
        constraints = command.closing_constraints(
            rep.contacts, rep.normals, rep.gaps, lim, self.params.d_stop,
            latency=self.params.reaction_time,
        )
        box = command.reachable_box(v, w, dt, lim)
        v_safe, w_safe = command.safe_command(v_cmd, w_cmd, constraints, lim, box)
        free = rep.free_travel(v_safe >= 0.0)
        v_cap = command.braking_speed_cap(free, lim.a_max, self.params.d_stop,
                                          self.params.reaction_time)
        v_out, w_out = command.saturated_command(v_safe, w_safe, v, w, dt, lim, v_cap)
        return v_out, w_out, v_cap

    def binds(
        self, v_cmd: float, w_cmd: float, rep: Repulsion, v: float, w: float, dt: float
    ) -> bool:
        """True when :meth:`safety_filter` changes this command more than the saturation does."""
        plain = command.saturated_command(v_cmd, w_cmd, v, w, dt, self.limits)
        v_safe, w_safe, _ = self.safety_filter(v_cmd, w_cmd, rep, v, w, dt)
        return abs(v_safe - plain[0]) > 1e-9 or abs(w_safe - plain[1]) > 1e-9

    def brake(self, v: float, w: float, dt: float) -> tuple[float, float]:
        """The saturated command toward rest (used once a run has ended)."""
        return command.saturated_command(0.0, 0.0, v, w, dt, self.limits)

    def to_world(self, pose: Pose2D, vector: FloatArray) -> tuple[float, float]:
        """A robot-frame vector in the world frame."""
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        x, y = vector.tolist()
        return (c * x - s * y, s * x + c * y)

    def well_detector(self) -> PotentialWellDetector:
        """A detector configured from the params (eq. 1.22/1.23)."""
        p = self.params
        return PotentialWellDetector(
            p.well_window, p.well_s_min, p.well_test, p.well_cycles, p.well_eps_r, p.well_eps_w,
            self.limits,
        )


def check_step_inputs(pose: Pose2D, v: float, w: float, dt: float, now: float) -> None:
    """Refuse non-finite state or a non-positive period (a caller bug, not sensor noise)."""
    if not pose.is_finite:
        raise ValueError(f"pose must be finite, got {pose}")
    if not (math.isfinite(v) and math.isfinite(w)):
        raise ValueError(f"speeds must be finite, got v={v!r}, w={w!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    if not math.isfinite(now):
        raise ValueError(f"now must be finite, got {now!r}")


class RtCam:
    """Goal reaching with the rotational potential ([K] §1.7, ``avoidGoto``).

    Args:
        params: tunables (``mode`` picks rotational or classical).
        profile: robot footprint and limits.

    The clearing distance is the single ``d0`` unless ``params.adaptive_clearance`` is True,
    in which case known obstacles use ``d0c(s)`` (``s`` the travelled distance) and unknown
    ones ``d0i`` (§2.3.3).
    """

    def __init__(self, params: AvoidParams, profile: RobotProfile) -> None:
        self.params = params
        self.profile = profile
        self.field = ForceField(params, profile, bool(params.adaptive_clearance))
        self.detector = self.field.well_detector()
        self._status = RUNNING
        self._travelled = 0.0

    def reset(self) -> None:
        """Start a new run (forget the status, the travelled distance and the well history)."""
        self.detector.reset()
        self._status = RUNNING
        self._travelled = 0.0

    @property
    def status(self) -> str:
        """Status of the run (terminal statuses stay until :meth:`reset`)."""
        return self._status

    def step(
        self,
        pose: Pose2D,
        v: float,
        w: float,
        obstacles: ObstacleSet,
        goal_xy: tuple[float, float],
        dt: float,
        now: float,
    ) -> AvoidOutput:
        """One RtCam cycle (digest §3.3).

        Args:
            pose: robot pose in the world.
            v, w: current speeds [m/s, rad/s].
            obstacles: perceived obstacles in the robot frame.
            goal_xy: goal of the control point in the world [m].
            dt: control period [s].
            now: time at this cycle [s].

        Raises:
            ValueError: non-finite pose, speeds, goal or time, or dt <= 0.
        """
        check_step_inputs(pose, v, w, dt, now)
        goal = np.asarray(goal_xy, dtype=np.float64).reshape(-1)
        if goal.shape != (2,):
            raise ValueError(f"goal_xy must be two finite numbers, got {goal_xy!r}")
        gx, gy = goal.tolist()
        if not (math.isfinite(gx) and math.isfinite(gy)):
            raise ValueError(f"goal_xy must be two finite numbers, got {goal_xy!r}")
        p = self.params
        self._travelled += abs(v) * dt
        rep = self.field.repulsion(obstacles, self._travelled)
        qx, qy = self.field.control_point(pose).tolist()
        at_goal = math.hypot(qx - gx, qy - gy) <= p.goal_tolerance
        well = self.detector.update(now, v, dt, pose, suppress=at_goal)
        if self._status == RUNNING:
            if at_goal:
                self._status = GOAL
            elif well:
                self._status = LOCAL_MINIMUM
        v_cap = math.inf
        if self._status == RUNNING:
            v_out, w_out, world, v_cap = self.field.command(
                pose, v, w, goal, rep, dt, p.kappa_tau
            )
        else:
            v_out, w_out = self.field.brake(v, w, dt)
            world = np.asarray(self.field.to_world(pose, rep.force))
        return self._output(pose, rep, world, v_out, w_out, (gx, gy), v_cap, obstacles.rejected)

    def repel(
        self,
        pose: Pose2D,
        v: float,
        w: float,
        obstacles: ObstacleSet,
        dt: float,
        now: float,
    ) -> AvoidOutput:
        """One cycle of repulsion alone (``avoidGetout``, Annex A.2.4): leave the obstacles.

        The same force law without attraction; the status stays RUNNING (the caller ends the
        action once no obstacle is active) unless the well detector fires.

        Raises:
            ValueError: non-finite pose, speeds or time, or dt <= 0.
        """
        check_step_inputs(pose, v, w, dt, now)
        self._travelled += abs(v) * dt
        rep = self.field.repulsion(obstacles, self._travelled)
        if self.detector.update(now, v, dt, pose) and self._status == RUNNING:
            self._status = LOCAL_MINIMUM
        here = (pose.x, pose.y)
        v_cap = math.inf
        if self._status == RUNNING:
            q = self.field.control_point(pose)
            v_out, w_out, world, v_cap = self.field.command(
                pose, v, w, q, rep, dt, self.params.kappa_tau
            )
        else:
            v_out, w_out = self.field.brake(v, w, dt)
            world = np.asarray(self.field.to_world(pose, rep.force))
        return self._output(pose, rep, world, v_out, w_out, here, v_cap, obstacles.rejected)

    def _output(
        self,
        pose: Pose2D,
        rep: Repulsion,
        world: FloatArray,
        v_out: float,
        w_out: float,
        attraction_point: tuple[float, float],
        v_cap: float,
        rejected: int,
    ) -> AvoidOutput:
        d0_known, d0_unknown = self.field.clearances(self._travelled)
        fx, fy = rep.force.tolist()
        wx, wy = world.tolist()
        return AvoidOutput(
            v=v_out,
            w=w_out,
            force=(wx, wy),
            torque=rep.torque,
            repulsion=self.field.to_world(pose, rep.force),
            repulsion_norm=math.hypot(fx, fy),
            min_distance=rep.min_distance,
            active_obstacles=rep.active,
            status=self._status,
            attraction_point=attraction_point,
            d0_known=d0_known,
            d0_unknown=d0_unknown,
            v_cap=v_cap,
            rejected=rejected,
        )


__all__ = [
    "GOAL",
    "LOCAL_MINIMUM",
    "MAX_DRIFT",
    "RUNNING",
    "TERMINAL",
    "WAITING",
    "AvoidOutput",
    "ForceField",
    "Repulsion",
    "RtCam",
    "check_step_inputs",
]
