"""The framework on ROS 2, in process: requests, replies, posters, control poster, faults.

Every test spins its own context and executor (``hilare.testing.RosHarness``); waits are on
futures or conditions with timeouts, never fixed sleeps.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from action_msgs.msg import GoalStatus
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.duration import Duration
from rclpy.parameter import Parameter

from hilare.counter.node import CounterModule
from hilare.genom.client import ExecHandle, FinalReply, ModuleClient, ServerUnavailableError
from hilare.genom.module import ConfigError
from hilare.genom.poster import PosterReader, PosterWriter
from hilare.testing import RosHarness
from hilare_msgs.action import CounterCountTo, CounterFollow, CounterInjectFault, CounterWait
from hilare_msgs.msg import ActivityState, ControlPoster, CounterState
from hilare_msgs.srv import CounterReset, CounterSetStep

PERIOD = 0.01
CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"


class Rig:
    """A counter module, a client node, a control-poster recorder."""

    def __init__(self, harness: RosHarness, **overrides: Any) -> None:
        self.h = harness
        params = {"period": PERIOD, "control_poster_period": 30.0, **overrides}
        self.module = harness.add(
            CounterModule(
                context=harness.context,
                parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
            )
        )
        self.node = harness.node("client")
        self.client = ModuleClient(self.node, "counter")
        self.controls: list[ControlPoster] = []
        self.control_reader = PosterReader(
            self.node, "/counter/control", ControlPoster, on_update=self.controls.append
        )
        self.h.wait(lambda: bool(self.controls), what="first control poster")

    def send(self, request: str, action_type: type, **fields: Any) -> ExecHandle:
        return self.client.send(request, action_type, **fields)

    def final(self, handle: ExecHandle, timeout: float = 10.0) -> FinalReply:
        reply: FinalReply = self.h.result(handle.final, timeout, f"final reply of {handle.request}")
        return reply

    def call(self, request: str, srv_type: type, **fields: Any) -> Any:
        return self.h.result(self.client.call(request, srv_type, **fields), what=request)

    def latest_control(self) -> ControlPoster:
        return self.controls[-1]


@pytest.fixture
def harness() -> Iterator[RosHarness]:
    h = RosHarness()
    yield h
    h.close()


@pytest.fixture
def rig(harness: RosHarness) -> Rig:
    return Rig(harness)


# ---------------------------------------------------------------- replies
def test_execution_request_gets_intermediate_feedback_and_final_reply(rig: Rig) -> None:
    handle = rig.send("count_to", CounterCountTo, target=5)
    started = rig.h.result(handle.intermediate, what="intermediate reply")
    assert started.request == "count_to" and started.id >= 1
    assert started.state.state == ActivityState.START
    reply = rig.final(handle)
    assert reply.ok and reply.status == GoalStatus.STATUS_SUCCEEDED
    assert reply.result.value == 5 and reply.report.name == "OK"
    progress = [fb.progress for fb in handle.feedback]
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert handle.feedback[0].activity.state.state == ActivityState.START
    assert rig.module.data.value == 5


def test_newer_incompatible_request_interrupts_and_is_named(rig: Rig) -> None:
    first = rig.send("count_to", CounterCountTo, target=100000)
    rig.h.result(first.intermediate, what="first started")
    rig.h.wait(lambda: any(fb.value > 0 for fb in first.feedback), what="first counting")
    second = rig.send("count_to", CounterCountTo, target=-3)
    reply1 = rig.final(first)
    assert reply1.status == GoalStatus.STATUS_ABORTED
    assert reply1.report.name == "INTERRUPTED"
    second_id = rig.h.result(second.intermediate, what="second started").id
    assert f"count_to#{second_id}" in reply1.report.message
    assert reply1.result.value > 0  # it had been counting up
    reply2 = rig.final(second)
    assert reply2.ok and reply2.result.value == -3


def test_follow_interrupts_count_to_because_both_write_the_value(rig: Rig) -> None:
    counting = rig.send("count_to", CounterCountTo, target=100000)
    rig.h.result(counting.intermediate)
    follow = rig.send("follow", CounterFollow, poster="/counter/state", max_age=1.0)
    assert rig.final(counting).report.name == "INTERRUPTED"
    rig.h.result(follow.intermediate)
    follow.cancel()
    reply = rig.final(follow)
    assert reply.status == GoalStatus.STATUS_CANCELED
    assert reply.report.name == "INTERRUPTED" and "cancel" in reply.report.message


def test_cancel_interrupts_and_abort_service_stops_one_or_all(rig: Rig) -> None:
    waits = [rig.send("wait", CounterWait, duration=60.0) for _ in range(3)]
    ids = [rig.h.result(w.intermediate).id for w in waits]
    response = rig.h.result(rig.client.abort(ids[0]))
    assert response.report.name == "OK" and list(response.aborted) == [ids[0]]
    assert rig.final(waits[0]).report.name == "INTERRUPTED"
    assert not waits[1].final.done()
    response = rig.h.result(rig.client.abort())
    assert sorted(response.aborted) == ids[1:]
    for w in waits[1:]:
        reply = rig.final(w)
        assert reply.status == GoalStatus.STATUS_ABORTED and "abort" in reply.report.message
    unknown = rig.h.result(rig.client.abort(424242))
    assert unknown.report.name == "UNKNOWN_ACTIVITY"


def test_several_activities_of_one_request_run_concurrently(rig: Rig) -> None:
    waits = [rig.send("wait", CounterWait, duration=0.3) for _ in range(8)]
    for w in waits:
        rig.h.result(w.intermediate)
    rig.h.wait(lambda: len(rig.latest_control().activities) == 8, what="8 activities shown")
    extra = rig.send("wait", CounterWait, duration=0.1)
    refused = rig.final(extra)
    assert refused.report.name == "TOO_MANY_ACTIVITIES" and "at most 8" in refused.report.message
    replies = [rig.final(w) for w in waits]
    assert all(r.ok for r in replies)
    assert all(r.result.waited >= 0.3 for r in replies)


# ---------------------------------------------------------------- bad input
def test_invalid_execution_request_is_accepted_then_aborted_with_the_reason(rig: Rig) -> None:
    reply = rig.final(rig.send("count_to", CounterCountTo, target=3, timeout=math.nan))
    assert reply.status == GoalStatus.STATUS_ABORTED
    assert reply.report.name == "INVALID_PARAMETER" and "timeout" in reply.report.message
    reply = rig.final(rig.send("follow", CounterFollow, poster="no spaces allowed", max_age=1.0))
    assert reply.report.name == "INVALID_PARAMETER" and "topic name" in reply.report.message
    reply = rig.final(rig.send("inject_fault", CounterInjectFault, mode=9))
    assert reply.report.name == "INVALID_PARAMETER"
    assert rig.latest_control().requests_rejected >= 3
    assert rig.final(rig.send("count_to", CounterCountTo, target=2)).ok


def test_control_request_validation_and_busy_report(rig: Rig) -> None:
    assert rig.call("set_step", CounterSetStep, step=4).report.name == "OK"
    zero = rig.call("set_step", CounterSetStep, step=0)
    assert zero.report.name == "INVALID_PARAMETER" and "non-zero" in zero.report.message
    huge = rig.call("set_step", CounterSetStep, step=5000)
    assert huge.report.name == "INVALID_PARAMETER" and "1000" in huge.report.message
    assert rig.module.config.step == 4 and zero.previous_step == 4
    handle = rig.send("count_to", CounterCountTo, target=100000)
    rig.h.result(handle.intermediate)
    busy = rig.call("reset", CounterReset, value=0)
    assert busy.report.name == "BUSY" and "count_to#" in busy.report.message
    handle.cancel()
    rig.final(handle)
    assert rig.call("reset", CounterReset, value=7).report.name == "OK"
    assert rig.module.data.value == 7


def test_ros_parameter_interface_uses_the_same_validation(rig: Rig) -> None:
    client = rig.node.create_client(SetParameters, "/counter/set_parameters")

    def set_param(name: str, value: ParameterValue) -> Any:
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
        return rig.h.result(client.call_async(request)).results[0]

    bad = set_param("step", ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=0))
    assert not bad.successful and "non-zero" in bad.reason
    read_only = set_param(
        "period", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5)
    )
    assert not read_only.successful
    good = set_param("step", ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=-2))
    assert good.successful and rig.module.data.step == -2


def test_invalid_startup_parameters_stop_the_module_with_a_clear_error(
    harness: RosHarness, tmp_path: Path
) -> None:
    with pytest.raises(ConfigError, match="step must be non-zero"):
        CounterModule(context=harness.context, parameter_overrides=[Parameter("step", value=0)])
    bad_yaml = tmp_path / "counter.yaml"
    bad_yaml.write_text("/counter:\n  ros__parameters:\n    busy_time: 3.0\n")
    other = RosHarness(args=["--ros-args", "--params-file", str(bad_yaml)])
    try:
        with pytest.raises(ConfigError, match="busy_time"):
            CounterModule(context=other.context)
    finally:
        other.close()


def test_the_shipped_yaml_configuration_loads(tmp_path: Path) -> None:
    shipped = CONFIG_DIR / "counter.yaml"
    h = RosHarness(args=["--ros-args", "--params-file", str(shipped)])
    try:
        module = h.add(CounterModule(context=h.context))
        assert module.config.period == 0.05 and module.config.max_waits == 8
    finally:
        h.close()


# ---------------------------------------------------------------- zombie
def test_zombie_freezes_the_module_until_abort_then_it_recovers(rig: Rig) -> None:
    reply = rig.final(rig.send("inject_fault", CounterInjectFault,
                               mode=CounterInjectFault.Goal.EXCEPTION, after_steps=2))
    assert reply.status == GoalStatus.STATUS_ABORTED
    assert reply.report.name == "CODEL_EXCEPTION" and "injected fault" in reply.report.message
    rig.h.wait(lambda: rig.latest_control().module_state == ControlPoster.ZOMBIE, what="ZOMBIE")
    zombie = [a for a in rig.latest_control().activities
              if a.state.state == ActivityState.ZOMBIE]
    assert len(zombie) == 1
    frozen = rig.call("set_step", CounterSetStep, step=2)
    assert frozen.report.name == "WAIT_ABORT_ZOMBIE_ACTIVITY" and "abort" in frozen.report.message
    refused = rig.final(rig.send("count_to", CounterCountTo, target=1))
    assert refused.report.name == "WAIT_ABORT_ZOMBIE_ACTIVITY"
    steps = rig.module.task_timing("count").steps
    rig.h.wait(lambda: rig.module.task_timing("count").steps >= steps + 5)
    assert rig.module.data.value == 0  # frozen: nothing counted
    response = rig.h.result(rig.client.abort(zombie[0].id))
    assert list(response.aborted) == [zombie[0].id]
    rig.h.wait(lambda: rig.latest_control().module_state == ControlPoster.RUNNING)
    assert rig.final(rig.send("count_to", CounterCountTo, target=3)).ok


def test_codel_returning_zombie_freezes_too(rig: Rig) -> None:
    reply = rig.final(rig.send("inject_fault", CounterInjectFault,
                               mode=CounterInjectFault.Goal.ZOMBIE))
    assert reply.report.name == "ZOMBIE"
    assert rig.module.core.frozen
    rig.h.result(rig.client.abort())
    assert not rig.module.core.frozen


# ---------------------------------------------------------------- posters
def test_poster_is_latched_for_a_late_reader(harness: RosHarness) -> None:
    writer_node = harness.node("writer")
    writer = PosterWriter(writer_node, "/test/latched", CounterState)
    writer.write(CounterState(value=11, step=1))
    reader_node = harness.node("late_reader")
    reader = PosterReader(reader_node, "/test/latched", CounterState)
    harness.wait(lambda: reader.value is not None, what="latched value")
    assert reader.value.value == 11 and reader.received == 1
    assert writer.writes == 1


def test_reader_age_staleness_and_out_of_order_rejection(harness: RosHarness) -> None:
    node = harness.node("poster_io")
    writer = PosterWriter(node, "/test/aged", CounterState)
    reader = PosterReader(node, "/test/aged", CounterState)
    assert reader.is_stale(10.0) and math.isinf(reader.age())
    now = node.get_clock().now()
    writer.write(CounterState(value=1), stamp=now)
    harness.wait(lambda: reader.value is not None)
    assert reader.age() < 1.0 and reader.fresh(1.0) is not None
    old = now - Duration(seconds=5.0)
    writer.write(CounterState(value=2), stamp=old)
    harness.wait(lambda: reader.rejected == 1, what="out-of-order rejection")
    assert reader.value.value == 1
    writer.write(CounterState(value=3), stamp=now - Duration(seconds=3.0))
    harness.wait(lambda: reader.rejected == 2)
    assert reader.is_stale(0.0) is (reader.age() > 0.0)


def test_the_age_of_measures_counts_from_their_acquisition_not_the_rewrite(
        harness: RosHarness) -> None:
    """Laser re-dates the segments it re-expresses: the header says when they were written,
    ``acquired`` when the laser measured them; staleness of measures goes by the latter."""
    from hilare_msgs.msg import Segments

    node = harness.node("measures_io")
    writer = PosterWriter(node, "/test/segments", Segments)
    reader = PosterReader(node, "/test/segments", Segments)
    now = node.get_clock().now()
    t_now = now.nanoseconds * 1e-9
    assert math.isinf(reader.measures_age(t_now)) and reader.fresh_measures(10.0) is None
    rewritten = Segments()
    rewritten.acquired = (now - Duration(seconds=0.4)).to_msg()
    writer.write(rewritten, stamp=now)
    harness.wait(lambda: reader.value is not None)
    assert reader.age(t_now) == pytest.approx(0.0, abs=1e-6)
    assert reader.measures_age(t_now) == pytest.approx(0.4, abs=1e-6)
    assert reader.fresh(0.3, t_now) is not None and reader.fresh_measures(0.3, t_now) is None
    assert reader.fresh_measures(0.5, t_now) is not None
    unset = Segments()  # no acquisition stamp: the header's date
    writer.write(unset, stamp=now + Duration(seconds=0.1))
    harness.wait(lambda: reader.value is not None and reader.value.acquired.sec == 0)
    assert reader.measures_age(t_now + 0.2) == pytest.approx(0.1, abs=1e-6)
    ahead = Segments()  # measured after a backward clock jump's target: not fresh
    ahead.acquired = (now + Duration(seconds=5.0)).to_msg()
    writer.write(ahead, stamp=now + Duration(seconds=0.2))
    harness.wait(lambda: reader.value is not None and reader.value.acquired.sec != 0)
    assert math.isinf(reader.measures_age(t_now + 0.2))


def test_follow_tracks_a_poster_named_at_run_time_and_ends_when_it_goes_stale(
    harness: RosHarness,
) -> None:
    rig = Rig(harness)
    source = harness.add(CounterModule("source", context=harness.context,
                                       parameter_overrides=[Parameter("period", value=PERIOD)]))
    source_client = ModuleClient(rig.node, "source")
    follow = rig.send("follow", CounterFollow, poster="/source/state", max_age=0.2,
                      until_set=False)
    rig.h.result(follow.intermediate)
    assert rig.h.result(source_client.call("reset", CounterReset, value=40)).report.name == "OK"
    rig.h.wait(lambda: rig.module.data.value == 40, what="followed value")
    harness.remove(source)  # the poster stops being written
    reply = rig.final(follow, timeout=5.0)
    assert reply.report.name == "STALE_POSTER" and "/source/state" in reply.report.message
    assert reply.result.value == 40
    subscribed = dict(rig.module.get_subscriber_names_and_types_by_node("counter", "/"))
    assert "/source/state" not in subscribed  # the end codel stopped tracking it


# ---------------------------------------------------------------- control poster
def test_control_poster_contents_timing_and_publication_on_change(rig: Rig) -> None:
    before = len(rig.controls)
    handle = rig.send("count_to", CounterCountTo, target=100000)
    rig.h.result(handle.intermediate)
    # control_poster_period is 30 s: these publications are change-driven
    rig.h.wait(lambda: any(
        a.request == "count_to" and a.state.state == ActivityState.EXEC
        for a in rig.latest_control().activities), what="EXEC in the control poster")
    assert len(rig.controls) > before
    steps0 = rig.module.task_timing("count").steps
    rig.h.wait(lambda: rig.module.task_timing("count").steps >= steps0 + 20)
    handle.cancel()
    rig.final(handle)
    rig.h.wait(lambda: not rig.latest_control().activities, what="activity gone")
    control = rig.latest_control()
    assert control.module == "counter" and control.module_state == ControlPoster.RUNNING
    (task,) = control.tasks
    assert task.name == "count" and task.period == pytest.approx(PERIOD)
    # durations are wall-clock: only their consistency is asserted (no timing in tests)
    assert task.steps >= 20 and 0.0 < task.mean_duration <= task.max_duration
    assert task.overruns <= task.steps and task.last_duration > 0.0
    assert control.requests_received >= 1
    assert control.header.stamp.sec > 0


def test_control_poster_is_also_published_periodically(harness: RosHarness) -> None:
    rig = Rig(harness, control_poster_period=0.1)
    count = len(rig.controls)
    harness.wait(lambda: len(rig.controls) >= count + 3, timeout=5.0, what="periodic posters")


def test_overruns_are_counted_when_a_step_is_longer_than_the_period(harness: RosHarness) -> None:
    rig = Rig(harness, busy_time=0.015)
    harness.wait(lambda: rig.module.task_timing("count").overruns >= 5, what="overruns")
    poster = harness.result(rig.client.call("set_step", CounterSetStep, step=1))
    assert poster.report.name == "OK"
    harness.wait(lambda: rig.latest_control().tasks[0].overruns >= 5)


def test_request_flood_the_period_holds_and_every_request_is_answered(rig: Rig) -> None:
    """About 100 requests per second for 2 s, of every kind, on a 10 ms task."""
    timing = rig.module.task_timing("count")
    steps0, began = timing.steps, time.monotonic()
    handles: list[ExecHandle] = []
    calls = []
    deadline = began + 2.0
    next_send = began
    i = 0
    while time.monotonic() < deadline:
        rig.h.executor.spin_once(timeout_sec=0.002)
        if time.monotonic() >= next_send:
            next_send += 0.01
            i += 1
            kind = i % 4
            if kind == 0:
                handles.append(rig.send("count_to", CounterCountTo, target=i))
            elif kind == 1:
                handles.append(rig.send("wait", CounterWait, duration=0.05))
            elif kind == 2:
                calls.append(rig.client.call("set_step", CounterSetStep, step=1 + i % 5))
            else:
                handles.append(rig.send("count_to", CounterCountTo, target=-1, timeout=math.nan))
    elapsed = time.monotonic() - began
    for handle in handles:
        rig.final(handle, timeout=20.0)
    for call in calls:
        rig.h.wait(call, timeout=20.0)
    assert i >= 150
    finals = [h.final.result() for h in handles]
    invalid = [f for f in finals if f.report.name == "INVALID_PARAMETER"]
    assert len(invalid) == sum(1 for k in range(1, i + 1) if k % 4 == 3)
    assert all(c.result().report.name == "OK" for c in calls)
    steps = timing.steps - steps0
    # The timer kept its period under the flood: every nominal wake-up either happened or is
    # accounted for as missed, and most happened.
    accounted = steps + timing.missed_periods
    assert accounted >= 0.9 * elapsed / PERIOD
    assert steps >= 0.6 * elapsed / PERIOD
    control = rig.latest_control()
    assert control.requests_received >= i


# ---------------------------------------------------------------- clients inside callbacks
def test_client_api_works_from_inside_callbacks_without_blocking(rig: Rig) -> None:
    """A supervisor chains requests from its own timer and reply callbacks, on the executor
    that also spins the module: nothing may block, or nothing would progress."""
    supervisor = rig.h.node("supervisor")
    client = ModuleClient(supervisor, "counter")
    replies: list[FinalReply] = []
    targets = [4, -2, 6]

    def send_next() -> None:
        handle = client.send("count_to", CounterCountTo, target=targets[len(replies)])
        handle.final.add_done_callback(on_final)

    def on_final(future: Any) -> None:
        replies.append(future.result())
        if len(replies) < len(targets):
            send_next()

    def on_tick() -> None:
        timer.cancel()
        send_next()

    timer = supervisor.create_timer(0.01, on_tick)
    rig.h.wait(lambda: len(replies) == len(targets), what="three chained replies")
    assert [r.result.value for r in replies] == targets and all(r.ok for r in replies)


# ---------------------------------------------------------------- simulated time
def test_tasks_follow_sim_time_published_on_clock(harness: RosHarness) -> None:
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock

    from hilare.genom.conversions import seconds_to_time_msg

    module = harness.add(CounterModule(
        context=harness.context,
        parameter_overrides=[Parameter("use_sim_time", value=True),
                             Parameter("period", value=0.1)],
    ))
    node = harness.node("clock_source")
    clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=10))
    client = ModuleClient(node, "counter")
    sim_time = [100.0]

    def advance(seconds: float) -> None:
        end = sim_time[0] + seconds
        while sim_time[0] < end - 1e-9:
            sim_time[0] = round(sim_time[0] + 0.01, 6)
            clock_pub.publish(Clock(clock=seconds_to_time_msg(sim_time[0])))
            harness.executor.spin_once(timeout_sec=0.001)

    harness.wait(lambda: clock_pub.get_subscription_count() > 0, what="/clock subscriber")
    advance(0.2)
    handle = client.send("count_to", CounterCountTo, target=1000, timeout=0.5)
    harness.wait(lambda: handle.goal_handle is not None, what="goal accepted")
    steps_before = module.task_timing("count").steps
    wall = time.monotonic()
    harness.wait(lambda: time.monotonic() - wall > 0.3, what="wall time passing")
    assert module.task_timing("count").steps == steps_before  # no /clock, no step
    advance(1.0)
    reply = harness.result(handle.final, what="timeout in sim time")
    assert reply.report.name == "TIMEOUT"
    assert 4 <= reply.result.value <= 6  # 0.5 s of sim time at 10 Hz, one step per period


def test_requests_made_before_the_server_exists_are_held_until_it_is_matched(
        harness: RosHarness) -> None:
    client = ModuleClient(harness.node("early_client"), "counter")
    handle = client.send("count_to", CounterCountTo, target=3)
    step = client.call("set_step", CounterSetStep, step=2)
    assert client.held_total == 2  # nothing was written to an unmatched endpoint
    harness.add(CounterModule(context=harness.context,
                              parameter_overrides=[Parameter("period", value=PERIOD)]))
    later = client.call("set_step", CounterSetStep, step=3)  # behind the held ones
    assert client.held_total == 3
    reply: FinalReply = harness.result(handle.final, what="count_to sent before the server")
    assert reply.ok and reply.result.value == 3  # steps are clamped at the target
    assert harness.result(step, what="set_step sent before the server").report.name == "OK"
    assert harness.result(later, what="the later set_step").previous_step == 2  # in order


def test_a_request_whose_server_never_appears_ends_with_a_timeout_report(
        harness: RosHarness) -> None:
    client = ModuleClient(harness.node("lonely_client"), "nobody", server_timeout_sec=0.2)
    handle = client.send("count_to", CounterCountTo, target=3)
    call = client.call("set_step", CounterSetStep, step=1)
    reply: FinalReply = harness.result(handle.final, what="the held request's timeout")
    assert reply.status == GoalStatus.STATUS_ABORTED and reply.report.name == "TIMEOUT"
    assert "/nobody/count_to" in reply.report.message
    harness.wait(call, what="the held call's timeout")
    with pytest.raises(ServerUnavailableError, match="/nobody/set_step"):
        call.result()


# ---------------------------------------------------------------- a module that dies
def test_a_request_in_flight_ends_module_lost_when_its_module_process_is_killed(
        harness: RosHarness) -> None:
    """A killed process sends no final reply: the client learns of the death from the
    liveliness of the module's control poster and ends the request MODULE_LOST."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(harness.context.get_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_LOCALHOST_ONLY", None)
    process = subprocess.Popen(
        [sys.executable, "-c", "import sys; from hilare.counter.node import main; "
         "sys.exit(main())", "--ros-args", "-p", f"period:={PERIOD}"],
        env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        client = ModuleClient(harness.node("survivor"), "counter", liveliness_lease_sec=1.0)
        client.action_client("wait", CounterWait)
        harness.wait(client.servers_ready, timeout=30.0, what="the counter process's servers")
        handle = client.send("wait", CounterWait, duration=600.0)
        harness.result(handle.intermediate, timeout=10.0, what="the wait under way")
        process.kill()
        process.communicate(timeout=10.0)
        reply: FinalReply = harness.result(handle.final, timeout=10.0,
                                           what="the reply for the killed module")
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert reply.status == GoalStatus.STATUS_ABORTED and reply.report.name == "MODULE_LOST"
    assert "/counter" in reply.report.message and reply.result is None
    assert client.lost_total == 1


def test_a_live_module_is_not_taken_for_lost_over_requests_longer_than_the_lease(
        rig: Rig) -> None:
    with pytest.raises(ValueError, match="twice the control poster's lease"):
        ModuleClient(rig.node, "counter", liveliness_lease_sec=0.5)
    client = ModuleClient(rig.node, "counter", liveliness_lease_sec=1.0)
    handles = [client.send("wait", CounterWait, duration=0.5 * k) for k in (1, 4, 7)]
    replies = [rig.final(h) for h in handles]
    assert [r.report.name for r in replies] == ["OK", "OK", "OK"]
    assert replies[-1].result.waited >= 3.5 - 1e-9 and client.lost_total == 0
