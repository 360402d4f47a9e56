"""The US module: the 32-sonar ring as a poster, its segmentation and its monitoring.

A permanent 50 ms acquisition ([K] p. 143) gathers the ``/sonar`` readings
(``sensor_msgs/Range``, frame ``sonar_<i>``) of the period into ``/us/echos`` with the robot
position at acquisition, and writes the per-side segments with the rebound correction
([K] annex B.2) into ``/us/segments``. With no fresh reading nothing is written, so readers see
the poster age. ``/us/monitor`` ends when chosen sensors meet a condition.
"""

from __future__ import annotations

import array
import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import Range

from hilare.genom.activity import Activity
from hilare.genom.config import ModuleConfig, param
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterReader
from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.runtime import run_node
from hilare.genom.states import ActivityState
from hilare.models.robot import load_profile
from hilare.models.segmentation import segment_sonar_sides
from hilare.us.core import BELOW, JUMP, CycleAssembler, condition_met, cycle_arrays
from hilare_msgs.action import UsMonitor
from hilare_msgs.msg import RobotPosition, Segment2D, Segments, UsEchos
from hilare_msgs.srv import UsSensorGeometry, UsSetMode, UsSetSensor

S = ActivityState
SENSOR_COUNT = 32
SONAR_QOS = QoSProfile(depth=64, history=HistoryPolicy.KEEP_ALL)
"""Matches the ring's publisher: a cycle is 32 messages at once, none may be dropped."""
STALE_PERIODS = 5
"""A monitor ends with STALE_POSTER after this many periods without an acquisition (in the
in-process fast mode a sonar cycle can reach US a period or two late under load)."""


class UsReports(ReportCatalog, module_number=3):
    """Reports of US (module number 3); it uses the shared ones only."""


@dataclass
class UsConfig(ModuleConfig):
    """Parameters of US (``config/us.yaml``)."""

    period: float = param(0.05, "acquisition period [s] ([K] p. 143)", min=0.01, max=1.0,
                          read_only=True)
    profile: str = param("hilare2", "robot profile (sensor layout, sonar model)",
                         read_only=True)
    hardware_mode_service: str = param("/sim/set_sonar_mode",
                                       "service that sets the ring's firing mode", read_only=True)
    segmentation: bool = param(True, "compute /us/segments")


class UsModule(GenomModule[UsConfig]):
    """The ultrasonic ring."""

    reports = UsReports
    config_type = UsConfig

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("us", **node_kwargs)
        robot = load_profile(self.config.profile)
        self.model = robot.sonar_model
        specs = sorted(robot.sonars, key=lambda s: s.index)
        if [s.index for s in specs] != list(range(1, SENSOR_COUNT + 1)):
            raise ValueError(f"profile {robot.name}: US expects sonars 1..{SENSOR_COUNT}")
        self.geometry = np.array([[s.mount.x, s.mount.y, s.mount.theta] for s in specs])
        self.sides = {face: tuple(i - 1 for i in indices)
                      for face, indices in robot.faces().items()}
        self.enabled = np.ones(SENSOR_COUNT, dtype=bool)
        self.pulses = np.ones(SENSOR_COUNT, dtype=np.int64)
        self.mode = UsEchos.SIMULT
        self.buffer = CycleAssembler(SENSOR_COUNT)
        self.active: Optional[list[int]] = None
        self.last_ranges: Optional[np.ndarray] = None
        self.last_robot: Optional[RobotPosition] = None
        self.last_acquisition_time: Optional[float] = None
        self.acquisitions = 0
        self.create_subscription(Range, "/sonar", self._on_range, SONAR_QOS)
        self.position: PosterReader[RobotPosition] = self.add_reader("/loco/position",
                                                                     RobotPosition)
        self.hardware = self.create_client(UsSetMode, self.config.hardware_mode_service)
        self.echos_poster = self.add_poster("echos", UsEchos)
        self.segments_poster = self.add_poster("segments", Segments)
        self.add_task("acquisition", self.config.period, permanent=self._acquire)
        self.add_control_request("set_mode", UsSetMode, self._set_mode)
        self.add_control_request("set_sensor", UsSetSensor, self._set_sensor)
        self.add_control_request("set_geometry", UsSensorGeometry, self._geometry)
        self.add_control_request("get_geometry", UsSensorGeometry, self._geometry)
        self.add_execution_request(
            "monitor", UsMonitor, "acquisition", self._monitor_main,
            validate=self._validate_monitor, max_activities=8,
            description="end when monitored sensors meet a condition",
        )

    # ----------------------------------------------------------------- acquisition
    def _on_range(self, msg: Range) -> None:
        header = msg.header
        frame = header.frame_id
        index = _SENSOR_OF_FRAME.get(frame)
        if index is None:
            index = int(frame[6:]) if frame.startswith("sonar_") and frame[6:].isdigit() else 0
        stamp = header.stamp.sec + header.stamp.nanosec * 1e-9
        if not self.buffer.take(index, msg.range, stamp):
            self.get_logger().warning(
                f"sonar reading rejected (frame {frame!r}, range {msg.range}); "
                f"{self.buffer.rejected} so far", throttle_duration_sec=5.0)

    def _acquire(self, now: float) -> None:
        cycle = self.buffer.pop_complete(self.expected_readings())
        if cycle is None or now - cycle[0] > STALE_PERIODS * self.config.period:
            return  # nothing fresh: the poster ages, readers stop on it
        newest, readings = cycle
        ranges, fired = cycle_arrays(readings, SENSOR_COUNT, self.enabled)
        valid = fired & np.isfinite(ranges) & (ranges >= self.model.range_min) & (
            ranges <= self.model.range_max)
        r = np.where(valid, ranges, np.nan)
        gx, gy, gt = self.geometry[:, 0], self.geometry[:, 1], self.geometry[:, 2]
        msg = UsEchos()
        msg.header.frame_id = "base_link"
        msg.mode = self.mode
        msg.ranges = _float32_array(ranges)
        msg.valid = valid.tolist()
        msg.fired = fired.tolist()
        msg.sensor_x = _float32_array(gx)
        msg.sensor_y = _float32_array(gy)
        msg.sensor_theta = _float32_array(gt)
        msg.point_x = _float32_array(gx + r * np.cos(gt))
        msg.point_y = _float32_array(gy + r * np.sin(gt))
        msg.range_min = float(self.model.range_min)
        msg.range_max = float(self.model.range_max)
        msg.cone_half_angle = float(self.model.cone_half_angle)
        robot = self.position.value
        if robot is not None:
            msg.robot = robot
        stamp = self._stamp(newest)
        self.echos_poster.write(msg, stamp=stamp)
        self.last_ranges = np.where(fired, ranges, np.inf)
        self.last_robot = robot
        self.last_acquisition_time = now
        self.acquisitions += 1
        if self.config.segmentation:
            self._write_segments(np.where(valid, ranges, np.inf), msg, stamp)

    def expected_readings(self) -> int:
        """How many sensors fire per cycle in the current mode."""
        if self.mode == UsEchos.SELECT:
            return 1
        return len(self.active) if self.active else SENSOR_COUNT

    def _stamp(self, seconds: float) -> Time:
        return Time(nanoseconds=round(seconds * 1e9), clock_type=self.get_clock().clock_type)

    def _write_segments(self, ranges: np.ndarray, echos: UsEchos, stamp: Time) -> None:
        sides = segment_sonar_sides(ranges, self.geometry, self.sides)
        out = Segments()
        out.header.frame_id = "base_link"
        out.acquired = stamp.to_msg()
        out.robot = echos.robot
        for name, side in sides.items():
            if side is None:
                continue
            distance = float(abs(side.offset))
            out.segments.append(Segment2D(
                x1=float(side.start[0]), y1=float(side.start[1]),
                x2=float(side.end[0]), y2=float(side.end[1]),
                distance=distance, label=name))
        self.segments_poster.write(out, stamp=stamp)

    # ----------------------------------------------------------------- control requests
    def _sensor_list(self, sensors: Any) -> tuple[Optional[list[int]], Optional[Report]]:
        chosen = [int(s) for s in sensors]
        bad = [s for s in chosen if not 1 <= s <= SENSOR_COUNT]
        if bad:
            return None, ReportCatalog.INVALID_PARAMETER.with_message(
                f"sensors must be in 1..{SENSOR_COUNT}, got {bad}")
        return chosen or None, None

    def _set_mode(self, request: Any, response: Any) -> Report:
        if request.mode not in (UsEchos.SIMULT, UsEchos.SELECT):
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"mode must be 0 (SIMULT) or 1 (SELECT), got {request.mode}")
        active, problem = self._sensor_list(request.sensors)
        if problem is not None:
            return problem
        if not self.hardware.service_is_ready():
            return ReportCatalog.POSTER_NOT_FOUND.with_message(
                f"sonar hardware service {self.config.hardware_mode_service} is not available")
        self.hardware.call_async(UsSetMode.Request(mode=request.mode, sensors=active or []))
        self.mode = request.mode
        self.active = active
        return ReportCatalog.OK

    def _set_sensor(self, request: Any, response: Any) -> Report:
        if not 1 <= request.sensor <= SENSOR_COUNT:
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"sensor must be in 1..{SENSOR_COUNT}, got {request.sensor}")
        if not 1 <= request.pulses <= 16:
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"pulses must be in 1..16, got {request.pulses}")
        if not (math.isfinite(request.inhibition_window) and request.inhibition_window >= 0.0):
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"inhibition_window must be finite and >= 0, got {request.inhibition_window}")
        self.enabled[request.sensor - 1] = bool(request.enabled)
        self.pulses[request.sensor - 1] = int(request.pulses)
        return ReportCatalog.OK

    def _geometry(self, request: Any, response: Any) -> Report:
        if request.set:
            values = (request.x, request.y, request.theta)
            if not 1 <= request.sensor <= SENSOR_COUNT:
                return ReportCatalog.INVALID_PARAMETER.with_message(
                    f"sensor must be in 1..{SENSOR_COUNT}, got {request.sensor}")
            if not all(math.isfinite(v) for v in values):
                return ReportCatalog.INVALID_PARAMETER.with_message(f"non-finite pose {values}")
            self.geometry[request.sensor - 1] = values
        response.x = self.geometry[:, 0].tolist()
        response.y = self.geometry[:, 1].tolist()
        response.theta = self.geometry[:, 2].tolist()
        return ReportCatalog.OK

    # ----------------------------------------------------------------- monitor
    @staticmethod
    def _validate_monitor(goal: Any) -> Optional[str]:
        sensors = [int(s) for s in goal.sensors]
        if not sensors:
            return "sensors must name at least one sensor"
        if any(not 1 <= s <= SENSOR_COUNT for s in sensors):
            return f"sensors must be in 1..{SENSOR_COUNT}, got {sensors}"
        if goal.condition not in (BELOW, 1, JUMP):
            return f"condition must be 0 (BELOW), 1 (ABOVE) or 2 (JUMP), got {goal.condition}"
        if not (math.isfinite(goal.threshold) and goal.threshold > 0.0):
            return f"threshold must be finite and > 0, got {goal.threshold}"
        if not (math.isfinite(goal.timeout) and goal.timeout >= 0.0):
            return f"timeout must be finite and >= 0, got {goal.timeout}"
        return None

    def _monitor_main(self, act: Activity) -> ActivityState:
        goal = act.goal
        if goal.timeout > 0.0 and act.elapsed >= goal.timeout:
            return act.finish(ReportCatalog.TIMEOUT.with_message(
                f"condition not met within {goal.timeout} s"))
        last = self.last_acquisition_time
        since = act.now - (last if last is not None else act.now - act.elapsed)
        if since > STALE_PERIODS * self.config.period:
            return act.finish(ReportCatalog.STALE_POSTER.with_message(
                f"no sonar acquisition for {since:.3f} s"))
        if self.last_ranges is None or getattr(act.data, "seen", -1) == self.acquisitions:
            return S.EXEC  # nothing new since the last step
        act.data.seen = self.acquisitions
        ranges = self.last_ranges[[int(s) - 1 for s in goal.sensors]]
        act.feedback.ranges = ranges.astype(np.float32).tolist()
        hit = condition_met(int(goal.condition), float(goal.threshold), ranges,
                            getattr(act.data, "previous", None))
        act.data.previous = ranges
        if hit is not None:
            act.output.sensor = int(goal.sensors[hit])
            act.output.range = float(ranges[hit])
            if self.last_robot is not None:
                act.output.robot = self.last_robot
            return act.finish()
        act.progress()
        return S.EXEC


_SENSOR_OF_FRAME = {f"sonar_{i}": i for i in range(1, SENSOR_COUNT + 1)}
"""Sensor number of each frame the ring publishes (others are parsed: ``sonar_07`` is 7)."""


def _float32_array(values: np.ndarray) -> array.array[float]:
    """``values`` as a ``float32[]`` field stores them: the message checks and converts a
    list value by value, an ``array('f')`` not at all."""
    return array.array("f", np.ascontiguousarray(values, dtype=np.float32).tobytes())


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare us``."""
    return run_node(UsModule, args)
