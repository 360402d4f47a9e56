"""The Loco module: servoing the base on a reference poster, elementary motions, odometry.

Reads ``/odom`` (the wheel odometry, from the simulator or a robot driver), writes the poster
``/loco/position`` and the command ``/cmd_vel``. Execution requests ``track``, ``turn``,
``move``, ``arc`` and ``stop`` all drive the base, so each one interrupts the others (the
newest wins) and an interrupted motion decelerates to rest before its final reply. With no
fresh odometry nothing moves: motions end with ``STALE_POSTER``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile

from hilare.genom.activity import Activity
from hilare.genom.config import ModuleConfig, param
from hilare.genom.module import GenomModule
from hilare.genom.poster import STREAM_QOS, PosterReader, stamp_seconds
from hilare.genom.reports import Report, ReportCatalog, numbered
from hilare.genom.runtime import run_node
from hilare.genom.states import ActivityState
from hilare.loco.core import (
    LIMIT_NAMES,
    ElementaryMotion,
    TrackingGains,
    check_limits,
    saturate,
    stop_step,
    tracking_command,
    tracking_error,
)
from hilare.models.geometry import Pose2D
from hilare.models.kinematics import KinematicLimits
from hilare.models.robot import load_profile
from hilare_msgs.action import LocoMotion, LocoTrack, Stop
from hilare_msgs.msg import Reference, RobotPosition
from hilare_msgs.srv import LocoSetPosition, LocoSetSpeedLimits

S = ActivityState
MOTIONS = frozenset({"track", "turn", "move", "arc", "stop"})
DRIVING_STATES = frozenset({S.START, S.EXEC, S.END, S.INTER})
"""States whose codels command the base at every period."""


class LocoReports(ReportCatalog, module_number=2):
    """Reports of Loco (module number 2)."""

    TRACKING_LOST = numbered(1)


@dataclass
class LocoConfig(ModuleConfig):
    """Parameters of Loco (``config/loco.yaml``)."""

    period: float = param(0.025, "control task period [s] (40 Hz, after [B])", min=0.005,
                          max=0.2, read_only=True)
    profile: str = param("hilare2", "robot profile (name or YAML path)", read_only=True)
    odom_timeout: float = param(0.2, "odometry older than this stops the robot [s]",
                                min=0.01, max=5.0)
    max_tracking_error: float = param(1.0, "track ends TRACKING_LOST beyond this error [m]",
                                      min=0.05, max=100.0)
    goal_tolerance: float = param(0.03, "track of a last reference ends within this [m]",
                                  min=0.001, max=1.0)
    k_x: float = param(1.5, "tracking gain on the along-track error [1/s]", min=0.0, max=50.0)
    k_y: float = param(40.0, "tracking gain on the cross-track error [1/m²]", min=0.0,
                       max=500.0)
    k_theta: float = param(3.0, "tracking gain on the heading error [1/s]", min=0.0, max=50.0)


class LocoModule(GenomModule[LocoConfig]):
    """Locomotion of the Hilare2 base."""

    reports = LocoReports
    config_type = LocoConfig

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("loco", **node_kwargs)
        self.robot = load_profile(self.config.profile)
        self.ceiling = self.robot.limits
        self.limits: KinematicLimits = self.ceiling
        self.offset = Pose2D()  # reported position = offset ∘ odometry
        self.v_cmd = 0.0
        self.w_cmd = 0.0
        self.commanding = False
        self._commanded_at: Optional[float] = None
        self.odom: PosterReader[Odometry] = PosterReader(self, "/odom", Odometry,
                                                         qos=STREAM_QOS)
        self.position_poster = self.add_poster("position", RobotPosition)
        self.cmd_pub = self.create_publisher(Twist, "/cmd_vel", QoSProfile(depth=10))
        self._cmd_msg = Twist()  # refilled: publish serialises it at once
        self.add_task("control", self.config.period, permanent=self._permanent)
        self.add_control_request("set_speed_limits", LocoSetSpeedLimits, self._set_limits)
        self.add_control_request("set_position", LocoSetPosition, self._set_position)
        self.add_execution_request(
            "track", LocoTrack, "control", self._track_main, start=self._track_start,
            end=self._decelerate, inter=self._decelerate, incompatible=MOTIONS,
            validate=self._validate_track,
            description="servo on the Reference poster named in the request",
        )
        for kind in ("turn", "move", "arc"):
            self.add_execution_request(
                kind, LocoMotion, "control", self._motion_main,
                start=self._motion_start(kind), end=self._decelerate, inter=self._decelerate,
                incompatible=MOTIONS, validate=self._motion_validator(kind),
                description=f"elementary motion: {kind}",
            )
        self.add_execution_request(
            "stop", Stop, "control", self._decelerate, incompatible=MOTIONS,
            description="decelerate to rest",
        )

    # ----------------------------------------------------------------- odometry
    def pose(self) -> Optional[tuple[Pose2D, float, float]]:
        """The reported pose and speeds, or None when the odometry is stale."""
        msg = self.odom.fresh(self.config.odom_timeout, self.now_seconds())
        if msg is None:
            return None
        q = msg.pose.pose.orientation
        odom_pose = Pose2D(msg.pose.pose.position.x, msg.pose.pose.position.y,
                           2.0 * math.atan2(q.z, q.w))
        return (self.offset.compose(odom_pose), msg.twist.twist.linear.x,
                msg.twist.twist.angular.z)

    def _permanent(self, now: float) -> None:
        current = self.pose()
        if current is not None:
            pose, v, w = current
            msg = RobotPosition(x=pose.x, y=pose.y, theta=pose.theta, v=v, w=w)
            msg.header.frame_id = "odom"
            odom = self.odom.value
            if odom is not None and stamp_seconds(odom) is not None:
                msg.header.stamp = odom.header.stamp  # the data's date: the odometry's
            self.position_poster.write(msg)
        if not self.commanding:
            self.v_cmd = self.w_cmd = 0.0
        self.commanding = False  # codels of this wake-up set it again
        driving = any(a.state in DRIVING_STATES for a in self.core.task_activities("control"))
        if not driving:
            self._publish_cmd()  # hold the base; a running motion's codel publishes its own

    def _publish_cmd(self) -> None:
        twist = self._cmd_msg
        twist.linear.x = float(self.v_cmd)
        twist.angular.z = float(self.w_cmd)
        self.cmd_pub.publish(twist)

    def _command(self, v: float, w: float) -> None:
        self.v_cmd, self.w_cmd = v, w
        self.commanding = True
        self._commanded_at = self.now_seconds()
        self._publish_cmd()

    def _no_odometry(self, act: Activity) -> ActivityState:
        self._command(0.0, 0.0)
        return act.finish(ReportCatalog.STALE_POSTER.with_message(
            f"/odom older than {self.config.odom_timeout} s: robot stopped"))

    # ----------------------------------------------------------------- track
    @staticmethod
    def _validate_track(goal: Any) -> Optional[str]:
        if not goal.poster:
            return "poster must name a Reference topic"
        if not (math.isfinite(goal.max_age) and goal.max_age > 0.0):
            return f"max_age must be finite and > 0, got {goal.max_age}"
        return None

    def _track_start(self, act: Activity) -> ActivityState:
        act.data.reader = self.add_reader(act.goal.poster, Reference,
                                          on_update=lambda ref: self._serve_at_once(act, ref))
        return S.EXEC

    def _serve_at_once(self, act: Activity, ref: Reference) -> None:
        """Command a fresh reference when it arrives, between control periods: the base starts
        braking or swerving one hop after Avoid (or Pilo) decided it, not up to a period
        later. The checks that end the activity (staleness, tracking lost, the last
        reference) stay with the period's codel, which re-commands from the same reference."""
        if (act.state is not S.EXEC or ref.last
                or not all(math.isfinite(x) for x in (ref.x, ref.y, ref.theta, ref.v, ref.w))):
            return
        current = self.pose()
        if current is None:
            return
        self._command(*self._limited(*self._reference_command(current[0], ref)))

    def _reference_command(self, pose: Pose2D, ref: Reference) -> tuple[float, float]:
        if not ref.pose_valid:
            return ref.v, ref.w
        gains = TrackingGains(self.config.k_x, self.config.k_y, self.config.k_theta)
        return tracking_command(pose, Pose2D(ref.x, ref.y, ref.theta), ref.v, ref.w, gains)

    def _track_main(self, act: Activity) -> ActivityState:
        current = self.pose()
        if current is None:
            return self._stop_with(act, ReportCatalog.STALE_POSTER.with_message(
                f"/odom older than {self.config.odom_timeout} s"))
        pose = current[0]
        reader: PosterReader[Reference] = act.data.reader
        age = reader.age(act.now)
        act.feedback.reference_age = age if math.isfinite(age) else -1.0
        ref = reader.value
        if ref is None or age > act.goal.max_age:
            if ref is None and act.elapsed <= act.goal.max_age:
                self._command(*self._limited(0.0, 0.0))
                return S.EXEC  # give the reference time to come
            what = "absent" if ref is None else f"{age:.3f} s old"
            return self._stop_with(act, ReportCatalog.STALE_POSTER.with_message(
                f"{act.goal.poster} is {what} (max_age {act.goal.max_age} s): robot stopped"))
        if not all(math.isfinite(x) for x in (ref.x, ref.y, ref.theta, ref.v, ref.w)):
            return self._stop_with(act, ReportCatalog.INVALID_PARAMETER.with_message(
                f"{act.goal.poster} carries a non-finite reference"))
        v_cmd, w_cmd = self._reference_command(pose, ref)
        if ref.pose_valid:
            e_x, e_y, e_theta = tracking_error(pose, Pose2D(ref.x, ref.y, ref.theta))
            distance = math.hypot(e_x, e_y)
            act.feedback.position_error = distance
            act.feedback.heading_error = e_theta
            if distance > self.config.max_tracking_error:
                return self._stop_with(act, LocoReports.TRACKING_LOST.with_message(
                    f"{distance:.2f} m from the reference "
                    f"(max {self.config.max_tracking_error} m)"))
            if ref.last and distance <= self.config.goal_tolerance and abs(ref.v) < 1e-3:
                act.output.final_position = self.position_poster.last or RobotPosition()
                return S.END
        elif ref.last:
            return S.END
        act.progress()
        self._command(*self._limited(v_cmd, w_cmd))
        return S.EXEC

    def _limited(self, v_cmd: float, w_cmd: float) -> tuple[float, float]:
        """Saturate relative to the last command sent, not to the measured speeds: those lag
        by the odometry period and a second limiter would halve the accelerations. The time
        since that command bounds the change, so that a reference served between periods and
        the period's own command together keep the accelerations; it is capped at two
        periods, so that a command after a pause does not jump (a timer on a coarser clock,
        the simulator's 10 ms steps, fires 25 ms periods 20 and 30 ms apart)."""
        now = self.now_seconds()
        dt = self.config.period if self._commanded_at is None else min(
            2.0 * self.config.period, max(0.0, now - self._commanded_at))
        return saturate(v_cmd, w_cmd, self.v_cmd, self.w_cmd, self.limits, dt)

    def _stop_with(self, act: Activity, report: Report) -> ActivityState:
        act.report = report
        return S.END

    # ----------------------------------------------------------------- motions
    def _motion_validator(self, kind: str) -> Any:
        def validate(goal: Any) -> Optional[str]:
            problem = ElementaryMotion.validate(kind, goal.angle, goal.distance, goal.radius)
            if problem is None and not (math.isfinite(goal.v_max) and goal.v_max >= 0.0):
                problem = f"v_max must be finite and >= 0, got {goal.v_max}"
            return problem
        return validate

    def _motion_start(self, kind: str) -> Any:
        def start(act: Activity) -> ActivityState:
            current = self.pose()
            if current is None:
                return self._no_odometry(act)
            limits = self.limits
            if act.goal.v_max > 0.0:
                limits = KinematicLimits(min(limits.v_max, act.goal.v_max), limits.w_max,
                                         limits.a_max, limits.alpha_max)
            act.data.motion = ElementaryMotion(
                kind, current[0], limits, angle=act.goal.angle, distance=act.goal.distance,
                radius=act.goal.radius)
            return self._motion_main(act)
        return start

    def _motion_main(self, act: Activity) -> ActivityState:
        current = self.pose()
        if current is None:
            return self._stop_with(act, ReportCatalog.STALE_POSTER.with_message(
                f"/odom older than {self.config.odom_timeout} s"))
        pose, v, w = current
        motion: ElementaryMotion = act.data.motion
        progress = motion.step(pose, self.v_cmd, self.w_cmd, self.config.period)
        act.feedback.remaining = progress.remaining
        act.output.travelled = motion.travelled
        act.output.turned = motion.turned
        act.progress()
        if progress.done and abs(v) <= motion.STOPPED_SPEED and abs(w) <= motion.STOPPED_SPEED:
            self._command(0.0, 0.0)
            act.output.final_position = self.position_poster.last or RobotPosition()
            return S.ETHER
        self._command(progress.v, progress.w)
        return S.EXEC

    def _decelerate(self, act: Activity) -> ActivityState:
        """END, INTER and stop: brake to rest under the limits, several periods if needed."""
        current = self.pose()
        if current is None:
            self._command(0.0, 0.0)
            return S.ETHER
        _, v, w = current
        v_out, w_out, at_rest = stop_step(self.v_cmd, self.w_cmd, self.limits, self.config.period)
        self._command(v_out, w_out)
        if hasattr(act.feedback, "speed"):
            act.feedback.speed = abs(v)
        if at_rest and abs(v) < 1e-3 and abs(w) < 1e-3:
            reader = getattr(act.data, "reader", None)
            if reader is not None:  # stop tracking the reference poster
                reader.destroy()
                act.data.reader = None
            if hasattr(act.output, "final_position"):
                act.output.final_position = self.position_poster.last or RobotPosition()
            return S.ETHER
        return act.state  # pause in END / INTER / EXEC (stop) until at rest

    # ----------------------------------------------------------------- control requests
    def _set_limits(self, request: Any, response: Any) -> Report:
        values = {name: float(getattr(request, name)) for name in LIMIT_NAMES}
        problem = check_limits(values, self.ceiling)
        if problem is not None:
            return problem
        self.limits = KinematicLimits(**values)
        return ReportCatalog.OK

    def _set_position(self, request: Any, response: Any) -> Report:
        values = (request.x, request.y, request.theta)
        if not all(math.isfinite(x) for x in values):
            return ReportCatalog.INVALID_PARAMETER.with_message(f"non-finite pose {values}")
        msg = self.odom.value
        if msg is None:
            return ReportCatalog.STALE_POSTER.with_message("no odometry received yet")
        q = msg.pose.pose.orientation
        odom_pose = Pose2D(msg.pose.pose.position.x, msg.pose.pose.position.y,
                           2.0 * math.atan2(q.z, q.w))
        self.offset = Pose2D(*values).compose(odom_pose.inverse())
        return ReportCatalog.OK


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare loco``."""
    return run_node(LocoModule, args)
