"""Codels of the demonstration module, stepped without ROS."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, Optional

from hilare.counter.codels import (
    EXCEPTION,
    FAIL_REPORT,
    CounterCodels,
    CounterConfig,
    CounterData,
)
from hilare.genom.activity import ExecRequest
from hilare.genom.core import ModuleCore, TaskSpec
from hilare.genom.states import ActivityState

S = ActivityState


class FakePoster:
    def __init__(self) -> None:
        self.value: Any = None
        self.stamp: Optional[float] = None

    def age(self, now: Optional[float] = None) -> float:
        return math.inf if self.stamp is None else (now or 0.0) - self.stamp


def make(step: int = 1) -> tuple[ModuleCore, CounterCodels, FakePoster, list[Any]]:
    poster = FakePoster()
    untracked: list[Any] = []
    data = CounterData(step=step)
    codels = CounterCodels(data, CounterConfig, lambda topic: poster, untracked.append)
    core = ModuleCore("counter")
    core.add_task(TaskSpec("count", 0.05))
    core.add_request(ExecRequest("count_to", "count", codels.count_to_main,
                                 start=codels.count_to_start,
                                 validate=codels.validate_count_to))
    core.add_request(ExecRequest("follow", "count", codels.follow_main,
                                 start=codels.follow_start, end=codels.follow_release,
                                 inter=codels.follow_release, validate=codels.validate_follow))
    core.add_request(ExecRequest("fault", "count", codels.fault_main,
                                 validate=codels.validate_fault))
    return core, codels, poster, untracked


def test_count_to_moves_by_the_step_and_never_overshoots() -> None:
    core, codels, _, _ = make(step=3)
    act = core.submit("count_to", SimpleNamespace(target=10, timeout=0.0))
    t = 0.0
    values = []
    while act.state != S.ETHER and t < 5:
        t += 0.05
        core.tick("count", t)
        values.append(codels.data.value)
    assert values == [0, 3, 6, 9, 10]  # the START step runs the start codel only
    assert act.report.ok and act.output.value == 10 and act.feedback.progress == 1.0


def test_count_to_times_out_with_a_report() -> None:
    core, _, _, _ = make(step=1)
    act = core.submit("count_to", SimpleNamespace(target=1000, timeout=0.2), now=0.0)
    t = 0.0
    while act.state != S.ETHER:
        t = round(t + 0.05, 3)
        core.tick("count", t)
    assert act.report.name == "TIMEOUT" and t == 0.2
    assert "target 1000" in act.report.message


def test_count_to_rejects_a_nan_timeout() -> None:
    core, _, _, _ = make()
    act = core.submit("count_to", SimpleNamespace(target=1, timeout=float("nan")))
    assert act.report.name == "INVALID_PARAMETER" and "timeout" in act.report.message


def test_follow_copies_the_poster_and_ends_stale_then_releases_it() -> None:
    core, codels, poster, untracked = make()
    goal = SimpleNamespace(poster="/other/state", max_age=0.3, until_set=False, until=0)
    act = core.submit("follow", goal, now=0.0)
    core.tick("count", 0.05)  # start codel tracks the poster
    poster.value, poster.stamp = SimpleNamespace(value=42), 0.05
    core.tick("count", 0.1)
    assert codels.data.value == 42 and act.state == S.EXEC
    core.tick("count", 0.3)
    assert act.state == S.EXEC
    core.tick("count", 0.4)  # age 0.35 > 0.3
    assert act.state == S.END and act.report.name == "STALE_POSTER"
    core.tick("count", 0.45)
    assert act.state == S.ETHER and act.report.name == "STALE_POSTER"
    assert untracked == [poster]


def test_follow_of_a_poster_that_never_comes_is_stale_after_max_age() -> None:
    core, _, _, _ = make()
    act = core.submit("follow", SimpleNamespace(poster="nobody/state", max_age=0.1,
                                                until_set=False, until=0), now=0.0)
    for t in (0.05, 0.1, 0.15):
        core.tick("count", t)
    assert act.report.name == "STALE_POSTER" and "absent" in act.report.message


def test_follow_validation() -> None:
    core, _, _, _ = make()
    bad_name = core.submit("follow", SimpleNamespace(poster="not a topic!", max_age=1.0,
                                                     until_set=False, until=0))
    bad_age = core.submit("follow", SimpleNamespace(poster="/a/b", max_age=0.0,
                                                    until_set=False, until=0))
    assert bad_name.report.name == bad_age.report.name == "INVALID_PARAMETER"
    assert "topic name" in bad_name.report.message and "max_age" in bad_age.report.message


def test_faults() -> None:
    core, _, _, _ = make()
    act = core.submit("fault", SimpleNamespace(mode=FAIL_REPORT, after_steps=1))
    core.tick("count", 0.05)
    core.tick("count", 0.1)
    assert act.report.name == "FAULT"
    act = core.submit("fault", SimpleNamespace(mode=EXCEPTION, after_steps=0))
    core.tick("count", 0.15)
    assert act.state == S.FAIL
    core.tick("count", 0.2)
    assert act.state == S.ZOMBIE and core.frozen
    bad = core.submit("fault", SimpleNamespace(mode=7, after_steps=0))
    assert bad.report.name == "WAIT_ABORT_ZOMBIE_ACTIVITY"
