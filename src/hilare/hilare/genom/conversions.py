"""The one place that knows both the framework's core types and hilare_msgs messages.

Also the hand-made wire form of ``sensor_msgs/Range``: the simulator sends 640 of them per
simulated second and US reads them all, and rclpy's conversion of each message to and from
Python cost more than the sonar model itself.
"""

from __future__ import annotations

import struct
from typing import NamedTuple, Optional

from builtin_interfaces.msg import Time as TimeMsg

from hilare.genom.activity import Activity
from hilare.genom.reports import Report
from hilare.genom.timing import TaskTiming
from hilare_msgs.msg import Activity as ActivityMsg
from hilare_msgs.msg import ActivityState as ActivityStateMsg
from hilare_msgs.msg import Report as ReportMsg
from hilare_msgs.msg import TaskInfo


def seconds_to_time_msg(seconds: float) -> TimeMsg:
    """A ``builtin_interfaces/Time`` for ``seconds`` (>= 0)."""
    total_ns = max(0, round(seconds * 1e9))
    return TimeMsg(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def report_to_msg(report: Report) -> ReportMsg:
    """Core report to message."""
    return ReportMsg(code=report.code, name=report.name, message=report.message)


def report_from_msg(msg: ReportMsg) -> Report:
    """Message to core report."""
    return Report(code=int(msg.code), name=str(msg.name), message=str(msg.message))


def activity_to_msg(act: Activity) -> ActivityMsg:
    """Core activity to the message of the control poster and of feedback."""
    msg = ActivityMsg()
    msg.id = act.id
    msg.request = act.request.name
    msg.task = act.request.task
    msg.state = ActivityStateMsg(state=int(act.state))
    msg.report = report_to_msg(act.report)
    msg.interrupted_by = act.interrupted_by
    if act.started_at is not None:
        msg.started = seconds_to_time_msg(act.started_at)
    msg.steps = act.steps
    return msg


def task_to_msg(timing: TaskTiming, activity_count: int) -> TaskInfo:
    """Task timing figures to message."""
    return TaskInfo(
        name=timing.name,
        period=float(timing.period),
        last_duration=float(timing.last_duration),
        max_duration=float(timing.max_duration),
        mean_duration=float(timing.mean_duration),
        steps=timing.steps,
        overruns=timing.overruns,
        missed_periods=timing.missed_periods,
        activity_count=activity_count,
    )


# --------------------------------------------------------------------------------------------
# sensor_msgs/Range in CDR (OMG DDS-XTypes 1.3 §7.4.3, XCDR1, little-endian: what Fast DDS
# sends for ROS 2 types). Fields in order: header (stamp.sec int32, stamp.nanosec uint32,
# frame_id string: uint32 length with the NUL, the bytes, NUL), radiation_type uint8, then
# field_of_view, min_range, max_range, range, variance float32, each aligned to 4 bytes from
# the end of the 4-byte encapsulation header.
# --------------------------------------------------------------------------------------------
CDR_LE_HEADER = b"\x00\x01\x00\x00"
"""Encapsulation of a plain little-endian CDR sample (representation id 0x0001, no options)."""
_STAMP_AND_LENGTH = struct.Struct("<iII")
_FLOATS = struct.Struct("<5f")


class RangeReading(NamedTuple):
    """The fields of a ``sensor_msgs/Range`` a reader of the sonar ring uses."""

    sec: int
    nanosec: int
    frame_id: str
    range: float


def _radiation_and_padding(frame_length: int, radiation_type: int) -> bytes:
    """radiation_type and the padding that aligns the next float32, after a frame_id of
    ``frame_length`` bytes (NUL included)."""
    end = 12 + frame_length + 1  # stamp, string length, string, radiation_type
    return bytes((radiation_type,)) + bytes(-end % 4)


class RangeEncoder:
    """Serialises ``sensor_msgs/Range`` messages that differ only in stamp, frame and range:
    the constant parts are packed once, per frame."""

    def __init__(self, radiation_type: int, field_of_view: float, min_range: float,
                 max_range: float, variance: float = 0.0) -> None:
        self.radiation_type = radiation_type
        self._limits = struct.pack("<3f", field_of_view, min_range, max_range)
        self._variance = struct.pack("<f", variance)
        self._frames: dict[str, bytes] = {}

    def _frame_part(self, frame_id: str) -> bytes:
        part = self._frames.get(frame_id)
        if part is None:
            name = frame_id.encode() + b"\x00"
            part = (name + _radiation_and_padding(len(name), self.radiation_type)
                    + self._limits)
            self._frames[frame_id] = part
        return part

    def stamp_prefix(self, sec: int, nanosec: int, frame_id: str) -> bytes:
        """Encapsulation, stamp and frame_id length: the bytes before the frame's name."""
        return CDR_LE_HEADER + _STAMP_AND_LENGTH.pack(sec, nanosec,
                                                      len(frame_id.encode()) + 1)

    def encode(self, sec: int, nanosec: int, frame_id: str, range_value: float) -> bytes:
        """One serialised message (``Publisher.publish`` sends bytes as they are)."""
        return b"".join((self.stamp_prefix(sec, nanosec, frame_id),
                         self._frame_part(frame_id),
                         struct.pack("<f", range_value), self._variance))


def range_from_cdr(data: bytes) -> Optional[RangeReading]:
    """Stamp, frame and range of a serialised ``sensor_msgs/Range``; None when the sample is
    not plain little-endian CDR (big-endian, XCDR2: deserialise it with rclpy instead).

    Raises:
        struct.error, UnicodeDecodeError: a truncated or corrupt sample.
    """
    if data[:2] != CDR_LE_HEADER[:2]:
        return None
    sec, nanosec, length = _STAMP_AND_LENGTH.unpack_from(data, 4)
    frame_id = data[16:16 + length - 1].decode() if length > 0 else ""
    start = 4 + 12 + length + 1  # after radiation_type
    start += -(start - 4) % 4
    value = _FLOATS.unpack_from(data, start)[3]
    return RangeReading(sec, nanosec, frame_id, value)
