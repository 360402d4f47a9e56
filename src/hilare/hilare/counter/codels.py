"""Codels of the demonstration module ``counter`` (no ROS).

The module counts: ``count_to`` adds the step every period until a target, ``wait`` lets
several activities run side by side, ``follow`` tracks another counter's poster named in the
request (GenoM's "track the poster named X") and ends on a stale poster, ``inject_fault``
exercises the failure paths (report, exception -> FAIL -> ZOMBIE, ZOMBIE).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Optional, Protocol

from hilare.genom.activity import Activity
from hilare.genom.config import ModuleConfig, param
from hilare.genom.reports import Report, ReportCatalog, numbered
from hilare.genom.states import ActivityState

S = ActivityState
TOPIC_NAME = re.compile(r"^[~/]?[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*$")

FAIL_REPORT, EXCEPTION, ZOMBIE = 0, 1, 2
"""Fault modes of ``inject_fault`` (the constants of ``CounterInjectFault.Goal``)."""


class CounterReports(ReportCatalog, module_number=1):
    """Reports of the counter module (module number 1)."""

    FAULT = numbered(1)
    BUSY = numbered(2)


@dataclass
class CounterConfig(ModuleConfig):
    """Parameters of the counter (``config/counter.yaml``)."""

    period: float = param(0.05, "period of the count task [s]", min=0.001, max=1.0, read_only=True)
    step: int = param(1, "increment of each count step (non-zero)", min=-1000, max=1000)
    busy_time: float = param(
        0.0, "CPU time each count-task wake-up burns [s], to exercise overruns", min=0.0, max=0.5
    )
    max_waits: int = param(8, "most wait activities at once", min=1, max=64, read_only=True)


class TrackedPoster(Protocol):
    """What a codel needs of a poster reader."""

    value: Any

    def age(self, now: Optional[float] = None) -> float: ...


@dataclass
class CounterData:
    """The counter's functional data (GenoM's fIDS)."""

    value: int = 0
    step: int = 1


class CounterCodels:
    """Codels and validators of the counter; ``track``/``untrack`` reach posters by name."""

    def __init__(
        self,
        data: CounterData,
        config: Callable[[], CounterConfig],
        track: Callable[[str], TrackedPoster],
        untrack: Callable[[TrackedPoster], None],
    ) -> None:
        self.data = data
        self.config = config
        self.track = track
        self.untrack = untrack

    # ----------------------------------------------------------- permanent codel
    def permanent(self, now: float) -> None:
        """Every wake-up of the count task: burn the configured CPU time (overrun tests)."""
        busy = self.config().busy_time
        if busy > 0.0:
            end = time.perf_counter() + busy
            while time.perf_counter() < end:
                pass

    # ----------------------------------------------------------- count_to
    @staticmethod
    def validate_count_to(goal: Any) -> Optional[str]:
        """``timeout`` must be finite and >= 0."""
        if not math.isfinite(goal.timeout) or goal.timeout < 0.0:
            return f"timeout must be finite and >= 0, got {goal.timeout}"
        return None

    def count_to_start(self, act: Activity) -> ActivityState:
        """Remember where the count started."""
        act.data.origin = self.data.value
        return S.EXEC

    def count_to_main(self, act: Activity) -> ActivityState:
        """Move the value one step toward the target; end on reaching it or on timeout."""
        target = int(act.goal.target)
        gap = target - self.data.value
        if gap != 0:
            move = min(abs(self.data.step), abs(gap))
            self.data.value += move if gap > 0 else -move
        act.output.value = self.data.value
        act.output.steps = act.steps + 1
        span = abs(target - act.data.origin)
        act.feedback.value = self.data.value
        act.feedback.progress = 1.0 if span == 0 else 1.0 - abs(target - self.data.value) / span
        act.progress()
        if self.data.value == target:
            return act.finish(ReportCatalog.OK)
        if act.goal.timeout > 0.0 and act.elapsed >= act.goal.timeout:
            return act.finish(
                ReportCatalog.TIMEOUT.with_message(
                    f"value {self.data.value} after {act.elapsed:.3f} s, target {target}"
                )
            )
        return S.EXEC

    # ----------------------------------------------------------- wait
    @staticmethod
    def validate_wait(goal: Any) -> Optional[str]:
        """``duration`` must be finite and >= 0."""
        if not math.isfinite(goal.duration) or goal.duration < 0.0:
            return f"duration must be finite and >= 0, got {goal.duration}"
        return None

    def wait_main(self, act: Activity) -> ActivityState:
        """End once ``duration`` seconds of clock time have passed."""
        remaining = max(0.0, act.goal.duration - act.elapsed)
        act.feedback.remaining = remaining
        act.output.waited = act.elapsed
        if remaining <= 0.0:
            return act.finish(ReportCatalog.OK)
        return S.EXEC

    # ----------------------------------------------------------- follow
    @staticmethod
    def validate_follow(goal: Any) -> Optional[str]:
        """A valid topic name and a positive, finite ``max_age``."""
        if not TOPIC_NAME.match(goal.poster):
            return f"poster must be a topic name, got {goal.poster!r}"
        if not math.isfinite(goal.max_age) or goal.max_age <= 0.0:
            return f"max_age must be finite and > 0, got {goal.max_age}"
        return None

    def follow_start(self, act: Activity) -> ActivityState:
        """Subscribe to the poster named in the request."""
        act.data.reader = self.track(act.goal.poster)
        return S.EXEC

    def follow_main(self, act: Activity) -> ActivityState:
        """Copy the followed value; END with STALE_POSTER when it is too old."""
        reader = act.data.reader
        age = reader.age(act.now)
        act.feedback.poster_age = age if math.isfinite(age) else -1.0
        never_came = reader.value is None and act.elapsed > act.goal.max_age
        if never_came or (reader.value is not None and age > act.goal.max_age):
            act.report = ReportCatalog.STALE_POSTER.with_message(
                f"{act.goal.poster} is {'absent' if reader.value is None else f'{age:.3f} s old'}"
                f" (max_age {act.goal.max_age} s)"
            )
            return S.END
        if reader.value is not None:
            self.data.value = int(reader.value.value)
            act.feedback.value = self.data.value
            act.output.value = self.data.value
            act.progress()
            if act.goal.until_set and self.data.value == act.goal.until:
                return S.END
        return S.EXEC

    def follow_release(self, act: Activity) -> ActivityState:
        """END and INTER: stop tracking the poster (the report is kept)."""
        reader = getattr(act.data, "reader", None)
        if reader is not None:
            self.untrack(reader)
            act.data.reader = None
        return S.ETHER

    # ----------------------------------------------------------- inject_fault
    def fault_main(self, act: Activity) -> ActivityState:
        """After ``after_steps`` steps, fail the way the goal asks."""
        if act.steps < act.goal.after_steps:
            return S.EXEC
        mode = int(act.goal.mode)
        if mode == EXCEPTION:
            raise RuntimeError("injected fault")
        if mode == ZOMBIE:
            return S.ZOMBIE
        return act.finish(CounterReports.FAULT.with_message("injected fault"))

    @staticmethod
    def validate_fault(goal: Any) -> Optional[Report | str]:
        """A known fault mode."""
        if int(goal.mode) not in (FAIL_REPORT, EXCEPTION, ZOMBIE):
            return f"mode must be 0 (FAIL_REPORT), 1 (EXCEPTION) or 2 (ZOMBIE), got {goal.mode}"
        return None
