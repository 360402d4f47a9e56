"""The Pilo module: trajectory execution (thesis §2.2.1, Fig. A.4).

``execute`` turns a trajectory (primitives, or a ``nav_msgs/Path`` joined with corner blends)
into time-indexed set-points under the speed and acceleration limits and writes the set-point
of the moment to the poster ``/pilo/ref`` every period. Without avoidance it asks Loco to track
``/pilo/ref``; with avoidance it asks Avoid to track ``/pilo/ref`` (Avoid then has Loco track
``/avoid/ref``). The final reply is Pilo's own, or the first failure of the module that drives
the robot, named in ``reported_by``. Without a fresh ``/loco/position`` nothing starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

from hilare.genom.activity import Activity
from hilare.genom.client import ExecHandle, FinalReply, ModuleClient
from hilare.genom.config import ModuleConfig, param
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterReader
from hilare.genom.reports import Report, ReportCatalog, numbered
from hilare.genom.runtime import run_node
from hilare.genom.states import ActivityState
from hilare.loco.core import LIMIT_NAMES, check_limits
from hilare.models.geometry import Pose2D
from hilare.models.kinematics import KinematicLimits
from hilare.models.robot import load_profile
from hilare.pilo.core import (
    Arc,
    Clothoid,
    Line,
    SetPoint,
    TimedTrajectory,
    Trajectory,
    Turn,
    parameterise,
    trajectory_from_poses,
)
from hilare_msgs.action import AvoidTrack, LocoTrack, PiloExecute, Stop
from hilare_msgs.msg import Reference, RobotPosition, TrajectoryPiece
from hilare_msgs.srv import LocoSetSpeedLimits

S = ActivityState
EXECUTIONS = frozenset({"execute", "stop"})


class PiloReports(ReportCatalog, module_number=6):
    """Reports of Pilo (module number 6)."""

    DOWNSTREAM_REFUSED = numbered(1)


@dataclass
class PiloConfig(ModuleConfig):
    """Parameters of Pilo (``config/pilo.yaml``)."""

    period: float = param(0.05, "set-point period [s] (the stream f(t) of §2.2.1)", min=0.005,
                          max=0.5, read_only=True)
    profile: str = param("hilare2", "robot profile (name or YAML path)", read_only=True)
    position_timeout: float = param(0.3, "an older /loco/position refuses to start [s]",
                                    min=0.01, max=5.0)
    corner_radius: float = param(0.5, "default corner blend radius for paths [m]", min=0.01,
                                 max=10.0)
    reference_max_age: float = param(0.3, "the tracker stops when /pilo/ref is older [s]",
                                     min=0.05, max=5.0)
    end_timeout: float = param(20.0, "after the last set-point, give up on the tracker's "
                               "final reply when the robot has not moved end_progress in this "
                               "long [s] (RtPtCam runs behind the stream: l_m, detours)",
                               min=0.5, max=600.0)
    end_progress: float = param(0.2, "the robot moving this far restarts end_timeout [m]",
                                min=0.01, max=10.0)


def pieces_from_msgs(pieces: Any) -> list[Any]:
    """``hilare_msgs/TrajectoryPiece[]`` → Pilo primitives (ValueError naming the bad piece)."""
    out: list[Any] = []
    for i, piece in enumerate(pieces):
        try:
            if piece.kind == TrajectoryPiece.LINE:
                out.append(Line(piece.length, reverse=piece.reverse))
            elif piece.kind == TrajectoryPiece.ARC:
                out.append(Arc(piece.radius, piece.angle, reverse=piece.reverse))
            elif piece.kind == TrajectoryPiece.CLOTHOID:
                out.append(Clothoid(piece.length, piece.curvature_start, piece.curvature_end,
                                    reverse=piece.reverse))
            elif piece.kind == TrajectoryPiece.TURN:
                out.append(Turn(piece.angle))
            else:
                raise ValueError(f"unknown kind {piece.kind}")
        except ValueError as exc:
            raise ValueError(f"pieces[{i}]: {exc}") from exc
    return out


def reference_of(setpoint: SetPoint, last: bool) -> Reference:
    """The poster value of one set-point (velocities zero on the final one)."""
    msg = Reference(x=float(setpoint.x), y=float(setpoint.y), theta=float(setpoint.theta),
                    v=0.0 if last else float(setpoint.v), w=0.0 if last else float(setpoint.w),
                    pose_valid=True, last=last)
    msg.header.frame_id = "odom"
    return msg


class PiloModule(GenomModule[PiloConfig]):
    """The pilot: trajectories to set-points, executed by Loco with or without Avoid."""

    reports = PiloReports
    config_type = PiloConfig

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("pilo", **node_kwargs)
        self.robot = load_profile(self.config.profile)
        self.ceiling = self.robot.limits
        self.limits: KinematicLimits = self.ceiling
        self.position: PosterReader[RobotPosition] = self.add_reader("/loco/position",
                                                                     RobotPosition)
        self.ref_poster = self.add_poster("ref", Reference)
        self.loco = ModuleClient(self, "loco")
        self.avoid = ModuleClient(self, "avoid")
        self.add_task("pilot", self.config.period)
        self.add_execution_request(
            "execute", PiloExecute, "pilot", self._execute_main, start=self._execute_start,
            end=self._release, inter=self._interrupted, incompatible=EXECUTIONS,
            validate=self._validate_execute,
            description="execute a trajectory (pieces or a Path), with or without avoidance",
        )
        self.add_execution_request(
            "stop", Stop, "pilot", self._stop_main, incompatible=EXECUTIONS,
            description="stop the trajectory: Loco decelerates to rest",
        )
        self.add_control_request("set_limits", LocoSetSpeedLimits, self._set_limits)

    # ----------------------------------------------------------------- execute
    @staticmethod
    def _validate_execute(goal: Any) -> Optional[str]:
        has_pieces, has_path = len(goal.pieces) > 0, len(goal.path.poses) > 0
        if has_pieces == has_path:
            return "give either pieces or a path (not both, not neither)"
        for name in ("start_x", "start_y", "start_theta", "v_max", "corner_radius"):
            value = getattr(goal, name)
            if not math.isfinite(value):
                return f"{name} must be finite, got {value}"
        if goal.v_max < 0.0 or goal.corner_radius < 0.0:
            return "v_max and corner_radius must be >= 0"
        if has_pieces:
            try:
                pieces_from_msgs(goal.pieces)
            except ValueError as exc:
                return str(exc)
        return None

    def _robot_pose(self) -> Optional[Pose2D]:
        msg = self.position.fresh(self.config.position_timeout, self.now_seconds())
        return None if msg is None else Pose2D(msg.x, msg.y, msg.theta)

    def _plan(self, goal: Any, robot: Pose2D) -> TimedTrajectory:
        limits = self.limits
        if goal.v_max > 0.0:
            limits = KinematicLimits(min(limits.v_max, goal.v_max), limits.w_max,
                                     limits.a_max, limits.alpha_max)
        if goal.pieces:
            start = robot if goal.from_robot else Pose2D(goal.start_x, goal.start_y,
                                                         goal.start_theta)
            trajectory = Trajectory(start, pieces_from_msgs(goal.pieces))
        else:
            # the path's positions: its orientations are rarely meaningful (often identity)
            poses = [(s.pose.position.x, s.pose.position.y) for s in goal.path.poses]
            radius = goal.corner_radius or self.config.corner_radius
            trajectory = trajectory_from_poses(poses, corner_radius=radius)
        return parameterise(trajectory, limits, dt=self.config.period)

    def _execute_start(self, act: Activity) -> ActivityState:
        robot = self._robot_pose()
        if robot is None:
            return act.finish(ReportCatalog.STALE_POSTER.with_message(
                f"/loco/position older than {self.config.position_timeout} s: not started"))
        try:
            timed = self._plan(act.goal, robot)
        except ValueError as exc:
            return act.finish(ReportCatalog.INVALID_PARAMETER.with_message(str(exc)))
        first = timed.setpoint_at(0.0)
        offset = math.hypot(first.x - robot.x, first.y - robot.y)
        if offset > 0.5:
            return act.finish(ReportCatalog.INVALID_PARAMETER.with_message(
                f"the trajectory starts {offset:.2f} m from the robot (max 0.5 m)"))
        act.data.timed = timed
        act.data.t0 = act.now
        act.output.length = float(timed.trajectory.length)
        act.output.duration = float(timed.duration)
        self._publish(timed, 0.0)  # the first set-point is there before the tracker starts
        act.data.tracker = self._start_tracker(bool(act.goal.avoidance), act)
        return S.EXEC

    def _start_tracker(self, avoidance: bool, act: Activity) -> ExecHandle:
        poster = self.ref_poster.topic
        if avoidance:
            def on_feedback(feedback: Any) -> None:
                act.feedback.avoid_state = feedback.state
            return self.avoid.send("track", AvoidTrack, on_feedback=on_feedback, poster=poster,
                                   max_age=self.config.reference_max_age)
        return self.loco.send("track", LocoTrack, poster=poster,
                              max_age=self.config.reference_max_age)

    def _publish(self, timed: TimedTrajectory, t: float) -> None:
        last = t >= timed.duration
        setpoint = timed.setpoint_at(min(t, timed.duration))
        self.ref_poster.write(reference_of(setpoint, last))

    def _execute_main(self, act: Activity) -> ActivityState:
        timed: TimedTrajectory = act.data.timed
        t = act.now - act.data.t0
        self._publish(timed, t)
        act.feedback.setpoint_time = min(t, timed.duration)
        act.feedback.progress = min(1.0, t / timed.duration) if timed.duration > 0 else 1.0
        act.output.elapsed = t
        act.progress()
        tracker: ExecHandle = act.data.tracker
        if tracker.final.done():
            return self._tracker_finished(act, tracker.final.result())
        if t >= timed.duration and self._end_wait_over(act):
            (self.avoid if act.goal.avoidance else self.loco).send("stop", Stop)
            return act.finish(ReportCatalog.TIMEOUT.with_message(
                f"no final reply from the tracker, and the robot moved less than "
                f"{self.config.end_progress} m in the {self.config.end_timeout} s after the "
                "last set-point"))
        return S.EXEC

    def _end_wait_over(self, act: Activity) -> bool:
        """After the last set-point: True when the robot has not moved ``end_progress`` for
        ``end_timeout``. A tracker runs behind the stream (Avoid starts once ``l_m`` is
        memorised and falls further behind on each detour, [K] §2.2.3), so a fixed wait after
        the stream's end would cut off a tracker still on its way to the end."""
        if getattr(act.data, "end_clock", None) is None:
            act.data.end_clock = act.now
        robot = self._robot_pose()
        mark = getattr(act.data, "end_mark", None)
        if robot is not None and (mark is None or math.hypot(
                robot.x - mark[0], robot.y - mark[1]) >= self.config.end_progress):
            act.data.end_mark = (robot.x, robot.y)
            act.data.end_clock = act.now
            return False
        return act.now - act.data.end_clock > self.config.end_timeout

    def _tracker_finished(self, act: Activity, reply: FinalReply) -> ActivityState:
        module = "avoid" if act.goal.avoidance else "loco"
        act.output.reported_by = module
        if reply.result is not None and hasattr(reply.result, "final_position"):
            act.output.final_position = reply.result.final_position
        if reply.report.ok:
            timed: TimedTrajectory = act.data.timed
            if act.now - act.data.t0 + 1e-9 < timed.duration:
                return act.finish(PiloReports.DOWNSTREAM_REFUSED.with_message(
                    f"{module} ended OK before the end of the trajectory"))
            act.output.reported_by = "pilo"
            return act.finish(ReportCatalog.OK)
        return act.finish(reply.report.with_message(
            f"{module}: {reply.report.name} {reply.report.message}".strip()))

    def _release(self, act: Activity) -> ActivityState:
        act.output.final_position = (self.position.value or act.output.final_position
                                     or RobotPosition())
        return S.ETHER

    def _interrupted(self, act: Activity) -> ActivityState:
        """Stop the tracker: a last set-point where the robot is makes Loco brake to rest."""
        tracker: Optional[ExecHandle] = getattr(act.data, "tracker", None)
        if tracker is not None and not tracker.final.done():
            module = self.avoid if act.goal.avoidance else self.loco
            module.send("stop", Stop)
            act.data.tracker = None
        return self._release(act)

    def _stop_main(self, act: Activity) -> ActivityState:
        if getattr(act.data, "sent", None) is None:
            act.data.sent = self.loco.send("stop", Stop)
        reply: ExecHandle = act.data.sent
        if reply.final.done():
            return act.finish(reply.final.result().report)
        return S.EXEC

    # ----------------------------------------------------------------- control
    def _set_limits(self, request: Any, response: Any) -> Report:
        values = {name: float(getattr(request, name)) for name in LIMIT_NAMES}
        problem = check_limits(values, self.ceiling)
        if problem is not None:
            return problem
        self.limits = KinematicLimits(**values)
        return ReportCatalog.OK


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare pilo``."""
    return run_node(PiloModule, args)
