"""The one place that knows both the framework's core types and hilare_msgs messages."""

from __future__ import annotations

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
