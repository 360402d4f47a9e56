"""The GenoM control part stepped by hand, without ROS."""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import pytest

from hilare.genom.activity import ALL_REQUESTS, Activity, ExecRequest
from hilare.genom.core import ABORT_ALL, ModuleCore, TaskSpec
from hilare.genom.reports import ReportCatalog
from hilare.genom.states import ActivityState

S = ActivityState
R = ReportCatalog

# The GenoM transition table (digest seed-architecture.md §1.7), typed out again here, plus our
# INTER -> INTER: which state a codel run in the row state may return.
SPEC_TABLE = {
    S.START: {S.START, S.EXEC, S.SLEEP, S.END, S.ETHER, S.FAIL, S.ZOMBIE},
    S.EXEC: {S.EXEC, S.SLEEP, S.END, S.ETHER, S.FAIL, S.ZOMBIE},
    S.END: {S.END, S.ETHER, S.FAIL, S.ZOMBIE},
    S.INTER: {S.INTER, S.ETHER, S.FAIL, S.ZOMBIE},
    S.FAIL: {S.FAIL, S.ZOMBIE},
}


class Recorder:
    """A listener that writes down every call."""

    def __init__(self) -> None:
        self.events: list[tuple[str, str, str]] = []
        self.finished: list[Activity] = []
        self.frozen = 0
        self.unfrozen = 0

    def activity_started(self, activity: Activity) -> None:
        self.events.append(("started", activity.name, activity.state.name))

    def activity_changed(self, activity: Activity, previous: ActivityState) -> None:
        self.events.append(("changed", activity.name, f"{previous.name}->{activity.state.name}"))

    def activity_finished(self, activity: Activity) -> None:
        self.events.append(("finished", activity.name, activity.report.name))
        self.finished.append(activity)

    def module_frozen(self, zombie: Activity) -> None:
        self.frozen += 1

    def module_unfrozen(self) -> None:
        self.unfrozen += 1


def returning(*states: ActivityState) -> Callable[[Activity], ActivityState]:
    """A codel that returns the given states in turn, then repeats the last."""
    sequence = list(states)

    def codel(act: Activity) -> ActivityState:
        return sequence.pop(0) if len(sequence) > 1 else sequence[0]

    return codel


def make_core(*requests: ExecRequest, permanent: Any = None) -> tuple[ModuleCore, Recorder]:
    recorder = Recorder()
    core = ModuleCore("test", listener=recorder)
    core.add_task(TaskSpec("main", 0.1, permanent=permanent))
    for request in requests:
        core.add_request(request)
    return core, recorder


def goal(**fields: Any) -> SimpleNamespace:
    return SimpleNamespace(**fields)


# ---------------------------------------------------------------------- transitions
@pytest.mark.parametrize("ran_in", list(SPEC_TABLE))
@pytest.mark.parametrize("returned", [s for s in S if s not in (S.INIT, S.INTER)] + [S.INTER])
def test_every_codel_transition_is_allowed_or_refused_per_the_table(
    ran_in: ActivityState, returned: ActivityState
) -> None:
    # Codels that drive the activity into `ran_in`; there, its codel returns `returned`.
    path = {
        S.START: S.FAIL if ran_in == S.FAIL else S.EXEC,
        S.EXEC: S.END if ran_in == S.END else S.EXEC,
        S.END: S.ETHER,
        S.INTER: S.ETHER,
        S.FAIL: S.ZOMBIE,
    }

    def codel_of(state: ActivityState) -> Callable[[Activity], ActivityState]:
        return lambda act: returned if state == ran_in else path[state]

    request = ExecRequest(
        name="r", task="main", start=codel_of(S.START), main=codel_of(S.EXEC),
        end=codel_of(S.END), inter=codel_of(S.INTER), fail=codel_of(S.FAIL),
    )
    core, _ = make_core(request)
    act = core.submit("r", goal())
    if ran_in == S.INTER:
        core.tick("main", 0.1)  # START codel -> EXEC
        core.abort(act.id)
    for _ in range(4):
        if act.state == ran_in:
            break
        core.tick("main", 0.1)
    assert act.state == ran_in
    core.tick("main", 0.2)
    if returned in SPEC_TABLE[ran_in]:
        assert act.state == returned
        assert act.report.name in ("OK", "INTERRUPTED", "ZOMBIE")
    else:
        assert act.report.name == "INVALID_TRANSITION"
        assert act.state == (S.ZOMBIE if ran_in == S.FAIL else S.FAIL)


def test_normal_life_cycle_and_replies_in_order() -> None:
    request = ExecRequest(
        name="go", task="main", start=returning(S.EXEC), main=returning(S.EXEC, S.END),
        end=returning(S.ETHER),
    )
    core, rec = make_core(request)
    act = core.submit("go", goal(), now=1.0)
    assert act.state == S.START and act.started_at == 1.0
    for t in (1.1, 1.2, 1.3, 1.4):
        core.tick("main", t)
    assert act.state == S.ETHER and act.report.ok and act.steps == 4
    assert rec.events == [
        ("started", "go#1", "START"),
        ("changed", "go#1", "START->EXEC"),
        ("changed", "go#1", "EXEC->END"),
        ("finished", "go#1", "OK"),
    ]
    assert core.activities == {}


def test_without_start_codel_the_first_step_runs_main_and_missing_end_goes_to_ether() -> None:
    calls: list[ActivityState] = []

    def main(act: Activity) -> ActivityState:
        calls.append(act.state)
        return S.END

    core, _ = make_core(ExecRequest(name="go", task="main", main=main))
    act = core.submit("go", goal())
    core.tick("main", 0.1)
    assert calls == [S.START]
    assert act.state == S.END
    core.tick("main", 0.2)
    assert act.state == S.ETHER


def test_codel_steps_only_on_its_own_task() -> None:
    core, _ = make_core()
    core.add_task(TaskSpec("other", 0.5))
    act_main = core.add_request(ExecRequest(name="a", task="main", main=returning(S.EXEC)))
    core.add_request(ExecRequest(name="b", task="other", main=returning(S.EXEC)))
    a = core.submit("a", goal())
    b = core.submit("b", goal())
    core.tick("main", 0.1)
    core.tick("main", 0.2)
    assert (a.steps, b.steps) == (2, 0)
    assert act_main.task == "main"


# ---------------------------------------------------------------------- incompatibility
def test_newest_incompatible_request_wins_and_the_interrupted_report_names_it() -> None:
    inter_calls: list[str] = []

    def inter(act: Activity) -> ActivityState:
        inter_calls.append(act.name)
        return S.ETHER

    request = ExecRequest(
        name="track", task="main", main=returning(S.EXEC), inter=inter, incompatible={"track"}
    )
    core, rec = make_core(request)
    first = core.submit("track", goal())
    core.tick("main", 0.1)
    second = core.submit("track", goal(), now=0.15)
    assert first.state == S.INTER and second.state == S.INIT
    assert first.interrupted_by == "track#2"
    core.tick("main", 0.2)  # first runs its inter codel, then second starts
    assert inter_calls == ["track#1"]
    assert first.state == S.ETHER and first.report.name == "INTERRUPTED"
    assert "track#2" in first.report.message
    assert second.state == S.START and second.started_at == 0.2
    started = [e for e in rec.events if e[0] == "started"]
    finished_first = rec.events.index(("finished", "track#1", "INTERRUPTED"))
    assert rec.events.index(("started", "track#2", "START")) > finished_first
    assert len(started) == 2


def test_interrupting_an_activity_still_waiting_sends_its_final_reply_at_once() -> None:
    slow_inter = ExecRequest(
        name="a", task="main", main=returning(S.EXEC), inter=returning(S.INTER, S.ETHER),
        incompatible={"a"},
    )
    core, rec = make_core(slow_inter)
    first = core.submit("a", goal())
    core.tick("main", 0.1)
    second = core.submit("a", goal())
    third = core.submit("a", goal())
    assert second.state == S.ETHER and second.report.name == "INTERRUPTED"
    assert second.interrupted_by == "a#3"
    assert first.state == S.INTER and third.state == S.INIT
    core.tick("main", 0.2)  # inter codel pauses in INTER
    assert first.state == S.INTER and third.state == S.INIT
    core.tick("main", 0.3)
    assert first.state == S.ETHER and third.state == S.START
    assert [a.name for a in rec.finished] == ["a#2", "a#1"]


def test_termination_states_are_not_interrupted_and_the_newcomer_waits() -> None:
    request = ExecRequest(
        name="a", task="main", main=returning(S.END), end=returning(S.END, S.ETHER),
        incompatible={ALL_REQUESTS},
    )
    core, _ = make_core(request)
    first = core.submit("a", goal())
    core.tick("main", 0.1)
    assert first.state == S.END
    second = core.submit("a", goal())
    assert first.state == S.END and first.report.ok
    assert second.state == S.INIT
    core.tick("main", 0.2)
    assert first.state == S.END
    core.tick("main", 0.3)
    assert first.state == S.ETHER and first.report.ok
    assert second.state == S.START


def test_compatible_requests_run_side_by_side_up_to_their_limit() -> None:
    core, _ = make_core(
        ExecRequest(name="wait", task="main", main=returning(S.EXEC), max_activities=3),
        ExecRequest(name="other", task="main", main=returning(S.EXEC)),
    )
    waits = [core.submit("wait", goal()) for _ in range(3)]
    other = core.submit("other", goal())
    assert all(w.state == S.START for w in waits) and other.state == S.START
    refused = core.submit("wait", goal())
    assert refused.state == S.ETHER and refused.report.name == "TOO_MANY_ACTIVITIES"
    assert core.requests_rejected == 1
    core.tick("main", 0.1)
    assert [w.state for w in waits] == [S.EXEC] * 3


def test_a_request_declared_self_incompatible_cannot_have_several_activities() -> None:
    with pytest.raises(ValueError):
        ExecRequest(name="a", task="main", main=returning(S.EXEC), incompatible={"a"},
                    max_activities=2)


# ---------------------------------------------------------------------- admission
def test_invalid_input_is_refused_with_a_report_and_creates_no_activity() -> None:
    request = ExecRequest(
        name="go", task="main", main=returning(S.EXEC),
        validate=lambda g: None if g.distance >= 0 else f"distance must be >= 0, got {g.distance}",
    )
    core, rec = make_core(request)
    act = core.submit("go", goal(distance=-1.0))
    assert act.state == S.ETHER
    assert act.report.name == "INVALID_PARAMETER"
    assert act.report.message == "distance must be >= 0, got -1.0"
    assert rec.finished == [act] and core.activities == {}
    assert (core.requests_received, core.requests_rejected) == (1, 1)
    assert core.submit("go", goal(distance=2.0)).state == S.START


def test_a_validator_that_raises_is_reported_not_propagated() -> None:
    def validate(g: Any) -> None:
        raise KeyError("boom")

    core, _ = make_core(ExecRequest(name="go", task="main", main=returning(S.EXEC),
                                    validate=validate))
    act = core.submit("go", goal())
    assert act.report.name == "CODEL_EXCEPTION" and "boom" in act.report.message


# ---------------------------------------------------------------------- failure and zombie
def test_exception_goes_to_fail_then_zombie_and_freezes_until_abort() -> None:
    def main(act: Activity) -> ActivityState:
        raise RuntimeError("sensor gone")

    fail_calls: list[str] = []

    def fail(act: Activity) -> ActivityState:
        fail_calls.append(act.name)
        return S.ZOMBIE

    core, rec = make_core(
        ExecRequest(name="bad", task="main", main=main, fail=fail),
        ExecRequest(name="ok", task="main", main=returning(S.EXEC), max_activities=4),
    )
    bystander = core.submit("ok", goal())
    bad = core.submit("bad", goal())
    core.tick("main", 0.1)
    assert bad.state == S.FAIL and bad.report.name == "CODEL_EXCEPTION"
    assert "sensor gone" in bad.report.message
    core.tick("main", 0.2)
    assert fail_calls == ["bad#2"] and bad.state == S.ZOMBIE
    assert core.frozen and rec.frozen == 1
    assert rec.finished[-1] is bad  # its final reply went out
    steps_before = bystander.steps
    core.tick("main", 0.3)
    assert bystander.steps == steps_before  # the whole module is frozen
    refused = core.submit("ok", goal())
    assert refused.report.name == "WAIT_ABORT_ZOMBIE_ACTIVITY"
    assert "bad#2" in refused.report.message
    report, acted = core.abort(bad.id)
    assert report.ok and acted == [bad.id]
    assert not core.frozen and rec.unfrozen == 1
    core.tick("main", 0.4)
    assert bystander.steps == steps_before + 1
    assert core.submit("ok", goal()).state == S.START


def test_exception_in_the_fail_codel_goes_zombie_and_no_fail_codel_goes_zombie_directly() -> None:
    def boom(act: Activity) -> ActivityState:
        raise ValueError("x")

    core, _ = make_core(
        ExecRequest(name="a", task="main", main=returning(S.FAIL), fail=boom),
    )
    a = core.submit("a", goal())
    core.tick("main", 0.1)
    assert a.state == S.FAIL
    core.tick("main", 0.2)
    assert a.state == S.ZOMBIE and a.report.name == "CODEL_EXCEPTION"

    core2, _ = make_core(ExecRequest(name="a", task="main", main=returning(S.FAIL)))
    b = core2.submit("a", goal())
    core2.tick("main", 0.1)
    core2.tick("main", 0.2)
    assert b.state == S.ZOMBIE and b.report.name == "ZOMBIE" and core2.frozen


def test_abort_all_and_unknown_ids() -> None:
    core, _ = make_core(
        ExecRequest(name="w", task="main", main=returning(S.EXEC), max_activities=5)
    )
    acts = [core.submit("w", goal()) for _ in range(3)]
    core.tick("main", 0.1)
    report, acted = core.abort(ABORT_ALL)
    assert report.ok and acted == [a.id for a in acts]
    assert all(a.state == S.INTER for a in acts)
    core.tick("main", 0.2)
    assert all(a.state == S.ETHER and a.interrupted_by == "abort" for a in acts)
    report, acted = core.abort(99)
    assert report.name == "UNKNOWN_ACTIVITY" and acted == []


def test_sleep_parks_the_activity_until_woken() -> None:
    core, _ = make_core(ExecRequest(name="s", task="main", main=returning(S.SLEEP, S.END)))
    act = core.submit("s", goal())
    core.tick("main", 0.1)
    core.tick("main", 0.2)
    assert act.state == S.SLEEP and act.steps == 1
    assert core.wake(act.id) and act.state == S.EXEC
    assert not core.wake(act.id)
    core.tick("main", 0.3)
    assert act.state == S.END


def test_shutdown_ends_every_activity_with_a_report() -> None:
    core, rec = make_core(ExecRequest(name="w", task="main", main=returning(S.EXEC),
                                      max_activities=2))
    core.submit("w", goal())
    core.submit("w", goal())
    core.shutdown()
    assert [a.report.name for a in rec.finished] == ["SHUTDOWN", "SHUTDOWN"]
    assert core.activities == {}


def test_a_failing_permanent_codel_is_counted_and_the_task_keeps_running() -> None:
    calls: list[float] = []

    def permanent(now: float) -> None:
        calls.append(now)
        raise OSError("device")

    core, _ = make_core(ExecRequest(name="w", task="main", main=returning(S.EXEC)),
                        permanent=permanent)
    act = core.submit("w", goal())
    core.tick("main", 0.1)
    core.tick("main", 0.2)
    assert calls == [0.1, 0.2] and core.permanent_failures == 2
    assert act.steps == 2 and core.last_report.name == "CODEL_EXCEPTION"


def test_declarations_are_checked() -> None:
    core, _ = make_core()
    with pytest.raises(ValueError):
        core.add_request(ExecRequest(name="x", task="nope", main=returning(S.EXEC)))
    with pytest.raises(ValueError):
        core.add_task(TaskSpec("main", 0.2))
    with pytest.raises(ValueError):
        TaskSpec("t", 0.0)


def test_codel_returning_a_non_state_is_an_invalid_transition_not_a_crash() -> None:
    core, _ = make_core(ExecRequest(name="a", task="main", main=lambda act: 42))  # type: ignore[arg-type,return-value]
    act = core.submit("a", goal())
    core.tick("main", 0.1)
    assert act.state == S.FAIL and act.report.name == "CODEL_EXCEPTION"
    assert R.CODEL_EXCEPTION.code == act.report.code
