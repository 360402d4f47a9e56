"""The framework demonstration: every GenoM-on-ROS 2 feature, on the ``counter`` module.

``hilare demo-framework`` starts the module in process (or, with ``--connect``, talks to one
started with ``ros2 run hilare counter``) and walks through control requests, execution
requests with intermediate and final replies, interruption, concurrent activities, bad
requests, tracking a poster named at run time, staleness, ZOMBIE and abort, and the control
poster. Each step states what it expects; the exit code is non-zero when one is not met.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from action_msgs.msg import GoalStatus
from rclpy.parameter import Parameter

from hilare.counter.node import CounterModule
from hilare.genom.client import ExecHandle, FinalReply, ModuleClient
from hilare.genom.poster import PosterReader
from hilare.genom.states import ActivityState
from hilare.testing import RosHarness
from hilare_msgs.action import CounterCountTo, CounterFollow, CounterInjectFault, CounterWait
from hilare_msgs.msg import ControlPoster, CounterState
from hilare_msgs.srv import CounterReset, CounterSetStep

STATE_NAMES = {state.value: state.name for state in ActivityState}
STATUS_NAMES = {
    value: name.removeprefix("STATUS_")
    for name, value in vars(GoalStatus).items()
    if name.startswith("STATUS_") and isinstance(value, int)
}
TIMEOUT = 15.0


@dataclass
class Walkthrough:
    """Runs the steps and keeps the score."""

    harness: RosHarness
    client: ModuleClient
    controls: list[ControlPoster] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    printer: Callable[[str], None] = print

    def check(self, what: str, ok: bool, detail: str = "") -> None:
        mark = "ok " if ok else "FAIL"
        self.printer(f"  [{mark}] {what}{': ' + detail if detail else ''}")
        if not ok:
            self.failures.append(what)

    def section(self, title: str) -> None:
        self.printer(f"\n== {title}")

    def final(self, handle: ExecHandle) -> FinalReply:
        reply: FinalReply = self.harness.result(handle.final, TIMEOUT, handle.request)
        return reply

    def call(self, request: str, srv_type: Any, **fields: Any) -> Any:
        return self.harness.result(self.client.call(request, srv_type, **fields), TIMEOUT, request)

    @staticmethod
    def describe(reply: FinalReply) -> str:
        status = STATUS_NAMES.get(reply.status, str(reply.status))
        return f"status {status}, report {reply.report}"


def run(connect: bool = False, printer: Callable[[str], None] = print) -> int:
    """Run the walkthrough; returns the number of unmet expectations."""
    harness = RosHarness()
    try:
        if not connect:
            harness.add(CounterModule(
                context=harness.context,
                parameter_overrides=[Parameter("period", value=0.02)],
            ))
            harness.add(CounterModule(
                "source", context=harness.context,
                parameter_overrides=[Parameter("period", value=0.02)],
            ))
        node = harness.node("demo_client")
        walk = Walkthrough(harness, ModuleClient(node, "counter"), printer=printer)
        PosterReader(node, "/counter/control", ControlPoster, on_update=walk.controls.append)
        harness.wait(lambda: bool(walk.controls), TIMEOUT, "the counter's control poster")
        _steps(walk, connect)
        printer("")
        if walk.failures:
            printer(f"{len(walk.failures)} expectation(s) not met: {', '.join(walk.failures)}")
        else:
            printer("every expectation met")
        return len(walk.failures)
    finally:
        harness.close()


def _steps(walk: Walkthrough, connect: bool) -> None:
    h, client, check = walk.harness, walk.client, walk.check
    control = walk.controls[-1]
    walk.section("module and control poster /counter/control")
    tasks = ", ".join(f"{t.name} every {t.period * 1000:.0f} ms" for t in control.tasks)
    check("module running", control.module_state == ControlPoster.RUNNING, f"tasks: {tasks}")

    walk.section("control requests (services): /counter/set_step")
    ok = walk.call("set_step", CounterSetStep, step=2)
    check("set_step 2 accepted", ok.report.name == "OK", f"previous step {ok.previous_step}")
    bad = walk.call("set_step", CounterSetStep, step=0)
    check("set_step 0 refused", bad.report.name == "INVALID_PARAMETER", bad.report.message)

    walk.section("execution request (action) /counter/count_to: intermediate and final reply")
    walk.call("reset", CounterReset, value=0)
    handle = client.send("count_to", CounterCountTo, target=10)
    started = h.result(handle.intermediate, TIMEOUT)
    check("intermediate reply", started is not None,
          f"activity {started.request}#{started.id} in {STATE_NAMES[started.state.state]}")
    reply = walk.final(handle)
    progress = " ".join(f"{fb.progress:.1f}" for fb in handle.feedback if fb.progress > 0)
    check("final reply OK, value 10", reply.ok and reply.result.value == 10,
          f"{walk.describe(reply)}; progress {progress}")

    walk.section("incompatible requests: the newest wins")
    first = client.send("count_to", CounterCountTo, target=100000)
    h.wait(lambda: any(fb.value > 12 for fb in first.feedback), TIMEOUT)
    second = client.send("count_to", CounterCountTo, target=-4)
    reply1, reply2 = walk.final(first), walk.final(second)
    check("first interrupted, naming the second", reply1.report.name == "INTERRUPTED",
          reply1.report.message)
    check("second completes", reply2.ok and reply2.result.value == -4, walk.describe(reply2))

    walk.section("several activities of one request: /counter/wait x3")
    waits = [client.send("wait", CounterWait, duration=0.3 + 0.1 * i) for i in range(3)]
    for w in waits:
        h.result(w.intermediate, TIMEOUT)
    h.wait(lambda: len(walk.controls[-1].activities) >= 3, TIMEOUT)
    shown = [f"{a.request}#{a.id}:{STATE_NAMES[a.state.state]}"
             for a in walk.controls[-1].activities]
    check("three waits side by side", len(shown) == 3, " ".join(shown))
    check("all end OK", all(walk.final(w).ok for w in waits))

    walk.section("bad execution request: accepted, then aborted with the reason")
    reply = walk.final(client.send("count_to", CounterCountTo, target=1, timeout=math.nan))
    check("INVALID_PARAMETER", reply.report.name == "INVALID_PARAMETER", reply.report.message)

    if not connect:
        walk.section("track a poster named in the request: follow /source/state")
        source = ModuleClient(client.node, "source")
        follow = client.send("follow", CounterFollow, poster="/source/state", max_age=0.3)
        h.result(follow.intermediate, TIMEOUT)
        h.result(source.call("reset", CounterReset, value=42), TIMEOUT)
        state = PosterReader(client.node, "/counter/state", CounterState)
        h.wait(lambda: state.value is not None and state.value.value == 42, TIMEOUT)
        copied = state.value.value if state.value is not None else None
        check("value copied from the other module", copied == 42,
              f"/counter/state value {copied}")
        state.destroy()
        source_node = next(n for n in h.nodes if n.get_name() == "source")
        h.remove(source_node)
        reply = walk.final(follow)
        check("poster went stale: STALE_POSTER", reply.report.name == "STALE_POSTER",
              reply.report.message)

    walk.section("ZOMBIE: a codel raises; the module freezes until /counter/abort")
    reply = walk.final(client.send("inject_fault", CounterInjectFault,
                                   mode=CounterInjectFault.Goal.EXCEPTION))
    check("final reply carries the exception", reply.report.name == "CODEL_EXCEPTION",
          reply.report.message)
    h.wait(lambda: walk.controls[-1].module_state == ControlPoster.ZOMBIE, TIMEOUT)
    frozen = walk.call("set_step", CounterSetStep, step=1)
    check("requests refused while frozen", frozen.report.name == "WAIT_ABORT_ZOMBIE_ACTIVITY",
          frozen.report.message)
    aborted = h.result(client.abort(), TIMEOUT)
    h.wait(lambda: walk.controls[-1].module_state == ControlPoster.RUNNING, TIMEOUT)
    check("abort unfreezes", aborted.report.name == "OK", f"freed {list(aborted.aborted)}")
    check("serving again", walk.final(client.send("count_to", CounterCountTo, target=1)).ok)

    walk.section("timing figures in the control poster")
    h.wait(lambda: not walk.controls[-1].activities, TIMEOUT)
    for task in walk.controls[-1].tasks:
        check(f"task {task.name}", task.steps > 0,
              f"{task.steps} steps, mean {task.mean_duration * 1e6:.0f} us, "
              f"max {task.max_duration * 1e6:.0f} us, overruns {task.overruns}, "
              f"missed periods {task.missed_periods}")
    last = walk.controls[-1]
    check("request counters", last.requests_received > 0,
          f"{last.requests_received} received, {last.requests_rejected} refused")
