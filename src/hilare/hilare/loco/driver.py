"""Driving the base through Loco: a module writes a Reference poster and asks Loco to track it.

Avoid, SBC and the other reactive modules command the robot the GenoM way ([K] Annex A,
Fig. A.4): they never publish ``/cmd_vel`` themselves. Each writes its own reference poster
(``/<module>/ref``) and has Loco ``track`` it, once per activity; Loco stops the robot when
the poster goes stale, so a module that dies stops the robot within ``max_age``.
"""

from __future__ import annotations

from typing import Any, Optional

from rclpy.time import Time

from hilare.genom.activity import Activity
from hilare.genom.client import ExecHandle, ModuleClient
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterWriter
from hilare.genom.reports import Report, ReportCatalog
from hilare_msgs.action import LocoTrack
from hilare_msgs.msg import Reference


class LocoDriver:
    """The reference poster of ``module`` and the Loco ``track`` request that follows it.

    Attributes:
        v_sent, w_sent: the last speeds written; the saturation of the next command starts
            from them (the measured speeds lag them by the odometry period, as in Loco).
    """

    def __init__(self, module: GenomModule[Any], max_age: float, poster: str = "ref") -> None:
        self.module = module
        self.max_age = max_age
        self.poster: PosterWriter[Reference] = module.add_poster(poster, Reference)
        self.loco = ModuleClient(module, "loco")
        self.v_sent = 0.0
        self.w_sent = 0.0
        self.sent_at: Optional[float] = None
        """Node time [s] of the last write."""
        self.commanding = False
        """The last write was a speed command (not a pose set-point)."""
        self.sensor_waits = 0
        """Motions that braked to wait for late sensor measures (:meth:`wait_for_sensors`)."""

    @property
    def topic(self) -> str:
        """The resolved name of the reference poster."""
        return self.poster.topic

    def command(self, v: float, w: float, last: bool = False) -> None:
        """Write a speed command (``pose_valid`` false); ``last`` makes Loco's track end."""
        self._write(Reference(v=float(v), w=float(w), pose_valid=False, last=last))

    def setpoint(self, ref: Reference) -> None:
        """Write a pose set-point (pass-through of a tracked reference)."""
        self._write(Reference(x=ref.x, y=ref.y, theta=ref.theta, v=ref.v, w=ref.w,
                              pose_valid=True, last=ref.last))

    def _write(self, msg: Reference) -> None:
        self.v_sent, self.w_sent = msg.v, msg.w
        self.commanding = not msg.pose_valid
        self.sent_at = self.module.now_seconds()
        msg.header.frame_id = "odom"
        node = self.module
        node_time = Time(nanoseconds=round(node.now_seconds() * 1e9),
                         clock_type=node.get_clock().clock_type)
        self.poster.write(msg, stamp=node_time)

    def wait_for_sensors(self, act: Activity, why: str) -> Optional[Report]:
        """Late sensor measures: a zero command (Loco brakes at its limits) while the
        caller's motion waits, Loco kept tracking; Loco's failure report, if any. The first
        call of a wait counts it and logs ``why``."""
        if getattr(act.data, "late_since", None) is None:
            act.data.late_since = act.now
            self.sensor_waits += 1
            self.module.get_logger().warning(f"{why}: braking until fresh measures come")
        self.command(0.0, 0.0)
        return self.drive(act)

    @staticmethod
    def waiting_for_sensors(act: Activity) -> bool:
        """True while ``act`` waits for fresh sensor measures (see :meth:`sensors_back`)."""
        return getattr(act.data, "late_since", None) is not None

    @staticmethod
    def sensors_back(act: Activity) -> None:
        """Fresh measures again: the wait of ``act`` is over."""
        act.data.late_since = None

    def drive(self, act: Activity) -> Optional[Report]:
        """Have Loco track the poster (once per activity); Loco's failure report, if any."""
        handle: Optional[ExecHandle] = getattr(act.data, "loco", None)
        if handle is None:
            act.data.loco = self.loco.send("track", LocoTrack, poster=self.topic,
                                           max_age=self.max_age)
            return None
        if handle.final.done():
            report = handle.final.result().report
            if report.ok:
                report = ReportCatalog.INTERRUPTED.with_message("Loco's track ended")
            return report.with_message(f"loco: {report.name} {report.message}".strip())
        return None

    def stopped(self, act: Activity) -> bool:
        """Write a last zero command; True once Loco's track of this activity has ended."""
        self.command(0.0, 0.0, last=True)
        handle: Optional[ExecHandle] = getattr(act.data, "loco", None)
        return handle is None or handle.final.done()
