"""The control part of a GenoM module, free of ROS.

:class:`ModuleCore` is what GenoM's control task does (digest ``seed-architecture.md``
§1.3-1.9): it admits or refuses execution requests, diverts the running activities that an
arriving request is incompatible with to INTER (the newest request wins), starts waiting
activities once their incompatible predecessors are gone (the intermediate reply), steps one
codel per activity per execution-task period, handles ``abort`` and freezes the module when an
activity turns ZOMBIE. The ROS node layer (:mod:`hilare.genom.module`) only translates actions,
services and timers into calls of this class and its listener, so the whole life cycle can be
stepped by hand in unit tests.
"""

from __future__ import annotations

import logging
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Optional, Protocol

from hilare.genom.activity import Activity, Codel, ExecRequest
from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.states import ALIVE, INTERRUPTIBLE, ActivityState, is_allowed

S = ActivityState
ABORT_ALL = -1
_log = logging.getLogger(__name__)


@dataclass
class TaskSpec:
    """An execution task: a period, and an optional permanent codel run at every wake-up
    before the activities' codels (GenoM's permanent activity, e.g. a sensor acquisition)."""

    name: str
    period: float
    permanent: Optional[Callable[[float], None]] = None
    description: str = ""

    def __post_init__(self) -> None:
        if not self.period > 0.0:
            raise ValueError(f"task {self.name}: period must be > 0, got {self.period}")


class CoreListener(Protocol):
    """What the module layer is told; every method is called from within a core call."""

    def activity_started(self, activity: Activity) -> None:
        """The activity left INIT: send the intermediate reply."""

    def activity_changed(self, activity: Activity, previous: ActivityState) -> None:
        """The activity changed state, or asked for its feedback to be published."""

    def activity_finished(self, activity: Activity) -> None:
        """Final reply: the activity reached ETHER, turned ZOMBIE, or was refused."""

    def module_frozen(self, zombie: Activity) -> None:
        """An activity turned ZOMBIE: the module is frozen until aborted."""

    def module_unfrozen(self) -> None:
        """The zombie activity was aborted: the module serves requests again."""


class _SilentListener:
    def activity_started(self, activity: Activity) -> None:
        pass

    def activity_changed(self, activity: Activity, previous: ActivityState) -> None:
        pass

    def activity_finished(self, activity: Activity) -> None:
        pass

    def module_frozen(self, zombie: Activity) -> None:
        pass

    def module_unfrozen(self) -> None:
        pass


class ModuleCore:
    """Activity table, request admission, incompatibility, stepping, abort and ZOMBIE.

    Args:
        name: module name (used in messages).
        reports: the module's report catalog.
        listener: receives the replies and state changes; a silent one by default.
    """

    def __init__(
        self,
        name: str,
        reports: type[ReportCatalog] = ReportCatalog,
        listener: Optional[CoreListener] = None,
        log_error: Optional[Callable[[str], None]] = None,
    ) -> None:
        self.name = name
        self.log_error: Callable[[str], None] = log_error if log_error is not None else _log.error
        self.reports = reports
        self.listener: CoreListener = listener if listener is not None else _SilentListener()
        self.tasks: dict[str, TaskSpec] = {}
        self.requests: dict[str, ExecRequest] = {}
        self.activities: dict[int, Activity] = {}
        self.zombie: Optional[Activity] = None
        self.requests_received = 0
        self.requests_rejected = 0
        self.permanent_failures = 0
        self.last_report: Report = ReportCatalog.OK
        self._next_id = 1

    # ------------------------------------------------------------------ declarations
    def add_task(self, task: TaskSpec) -> TaskSpec:
        """Declare an execution task."""
        if task.name in self.tasks:
            raise ValueError(f"{self.name}: task {task.name} declared twice")
        self.tasks[task.name] = task
        return task

    def add_request(self, request: ExecRequest) -> ExecRequest:
        """Declare an execution request; its task must exist."""
        if request.name in self.requests:
            raise ValueError(f"{self.name}: request {request.name} declared twice")
        if request.task not in self.tasks:
            raise ValueError(f"{self.name}: {request.name} names unknown task {request.task}")
        self.requests[request.name] = request
        return request

    # ------------------------------------------------------------------ queries
    @property
    def frozen(self) -> bool:
        """True while a ZOMBIE activity freezes the module."""
        return self.zombie is not None

    def alive(self, request: Optional[str] = None) -> list[Activity]:
        """Activities that still hold their resources, oldest first."""
        return [
            act
            for act in sorted(self.activities.values(), key=lambda a: a.id)
            if act.state in ALIVE and (request is None or act.request.name == request)
        ]

    def task_activities(self, task: str) -> list[Activity]:
        """Activities attached to ``task`` (zombies excluded), oldest first."""
        return [act for act in self.alive() if act.request.task == task]

    # ------------------------------------------------------------------ control part
    def submit(
        self,
        request: str,
        goal: Any,
        *,
        output: Any = None,
        feedback: Any = None,
        now: float = 0.0,
        handle: Any = None,
    ) -> Activity:
        """Handle an execution request: refuse it with a report, or create its activity.

        The returned activity is in ETHER (refused: its final reply has gone out), INIT
        (waiting for incompatible activities to end) or START (started: intermediate reply
        sent).
        """
        spec = self.requests[request]
        self.requests_received += 1
        act = Activity(
            id=self._next_id, request=spec, goal=goal, created_at=now, now=now, handle=handle
        )
        self._next_id += 1
        if output is not None:
            act.output = output
        if feedback is not None:
            act.feedback = feedback

        refusal = self._admission_report(spec, goal)
        if refusal is not None:
            self.requests_rejected += 1
            self.last_report = refusal
            act.report = refusal
            act.state = S.ETHER
            self.listener.activity_finished(act)
            return act

        self.last_report = ReportCatalog.OK
        for other in self.alive():
            if spec.interrupts(other.request.name):
                self._interrupt(other, by=act.name, now=now)
        self.activities[act.id] = act
        self._control_step(now)
        return act

    def _admission_report(self, spec: ExecRequest, goal: Any) -> Optional[Report]:
        if self.zombie is not None:
            return ReportCatalog.WAIT_ABORT_ZOMBIE_ACTIVITY.with_message(
                f"{self.name} is frozen by zombie activity {self.zombie.name} "
                f"({self.zombie.report}); call /{self.name}/abort"
            )
        try:
            verdict = spec.check_input(goal)
        except Exception as exc:  # a validator bug must not take the module down
            self.log_error(f"validator of {spec.name} raised:\n{traceback.format_exc()}")
            return ReportCatalog.CODEL_EXCEPTION.with_message(
                f"validator of {spec.name} raised {exc!r}"
            )
        if verdict is not None:
            return verdict
        if not spec.interrupts(spec.name):
            running = len(self.alive(spec.name))
            if running >= spec.max_activities:
                return ReportCatalog.TOO_MANY_ACTIVITIES.with_message(
                    f"{spec.name} already has {running} activities (at most {spec.max_activities})"
                )
        return None

    def abort(
        self, activity_id: int = ABORT_ALL, now: float = 0.0, by: str = "abort"
    ) -> tuple[Report, list[int]]:
        """Interrupt one activity, or all (``ABORT_ALL``); the only way out of ZOMBIE.

        Returns the report of the abort request and the ids it acted on.
        """
        if activity_id == ABORT_ALL:
            targets = sorted(self.activities.values(), key=lambda a: a.id)
        elif activity_id in self.activities:
            targets = [self.activities[activity_id]]
        else:
            return (
                ReportCatalog.UNKNOWN_ACTIVITY.with_message(
                    f"{self.name} has no activity {activity_id}"
                ),
                [],
            )
        acted: list[int] = []
        for act in targets:
            if act.state == S.ZOMBIE:
                del self.activities[act.id]
                acted.append(act.id)
                if self.zombie is act:
                    self.zombie = None
                    self.listener.module_unfrozen()
            elif self._interrupt(act, by=by, now=now):
                acted.append(act.id)
        self._control_step(now)
        return ReportCatalog.OK, acted

    def wake(self, activity_id: int) -> bool:
        """Bring a SLEEPing activity back to EXEC; False when it was not asleep."""
        act = self.activities.get(activity_id)
        if act is None or act.state != S.SLEEP:
            return False
        self._set_state(act, S.EXEC)
        return True

    def shutdown(self, now: float = 0.0) -> None:
        """End every activity with ``SHUTDOWN`` (the module is going away)."""
        for act in sorted(self.activities.values(), key=lambda a: a.id):
            if act.state != S.ZOMBIE:
                act.report = ReportCatalog.SHUTDOWN.with_message(f"{self.name} is shutting down")
                self._set_state(act, S.ETHER)
        self.activities.clear()

    def _interrupt(self, act: Activity, by: str, now: float) -> bool:
        if act.state not in INTERRUPTIBLE:
            return False
        act.interrupted_by = by
        act.report = ReportCatalog.INTERRUPTED.with_message(f"{act.name} interrupted by {by}")
        never_ran = act.state == S.INIT or (act.state == S.START and act.steps == 0)
        self._set_state(act, S.ETHER if never_ran else S.INTER)
        return True

    def _blocked(self, act: Activity) -> bool:
        return any(
            other.id < act.id and act.request.interrupts(other.request.name)
            for other in self.alive()
            if other is not act
        )

    def _control_step(self, now: float) -> None:
        for act in self.alive():
            if act.state == S.INIT and not self._blocked(act):
                act.started_at = now
                act.now = now
                act.state = S.START
                self.listener.activity_started(act)
        for act_id in [i for i, a in self.activities.items() if a.state == S.ETHER]:
            del self.activities[act_id]

    # ------------------------------------------------------------------ execution part
    def tick(self, task: str, now: float) -> None:
        """One wake-up of execution task ``task``: its permanent codel, then one codel step of
        each of its activities, then the control step (start waiting activities)."""
        spec = self.tasks[task]
        if self.zombie is not None:
            return
        if spec.permanent is not None:
            try:
                spec.permanent(now)
            except Exception as exc:
                self.permanent_failures += 1
                self.last_report = ReportCatalog.CODEL_EXCEPTION.with_message(
                    f"permanent codel of task {task} raised {exc!r}"
                )
                self.log_error(f"permanent codel of {task} raised:\n{traceback.format_exc()}")
        for act in self.task_activities(task):
            if act.state in (S.INIT, S.SLEEP) or self.zombie is not None:
                continue
            self._step(act, now)
        self._control_step(now)

    def _codel_for(self, act: Activity) -> tuple[Optional[Codel], ActivityState]:
        """The codel to run now, and the state to take when there is none."""
        spec = act.request
        if act.state == S.START:
            return (spec.start or spec.main), S.EXEC
        if act.state == S.EXEC:
            return spec.main, S.EXEC
        if act.state == S.END:
            return spec.end, S.ETHER
        if act.state == S.INTER:
            return spec.inter, S.ETHER
        if act.state == S.FAIL:
            return spec.fail, S.ZOMBIE
        raise AssertionError(f"no codel for state {act.state.name}")

    def _step(self, act: Activity, now: float) -> None:
        act.now = now
        ran_in = act.state
        codel, default_next = self._codel_for(act)
        if codel is None:
            self._set_state(act, default_next)
            return
        try:
            requested = codel(act)
            next_state = ActivityState(requested)
        except Exception as exc:
            self.log_error(
                f"{ran_in.name} codel of {act.name} raised:\n{traceback.format_exc()}"
            )
            act.report = ReportCatalog.CODEL_EXCEPTION.with_message(
                f"{act.name}: {ran_in.name} codel raised {exc!r}"
            )
            next_state = S.ZOMBIE if ran_in == S.FAIL else S.FAIL
        else:
            if not is_allowed(ran_in, next_state):
                act.report = ReportCatalog.INVALID_TRANSITION.with_message(
                    f"{act.name}: a {ran_in.name} codel may not return {next_state.name}"
                )
                next_state = S.ZOMBIE if ran_in == S.FAIL else S.FAIL
        act.steps += 1
        self._set_state(act, next_state)

    def _set_state(self, act: Activity, state: ActivityState) -> None:
        previous = act.state
        act.state = state
        if state in (S.ETHER, S.ZOMBIE) and act.feedback_pending:
            # the last progress goes out before the final reply
            act.feedback_pending = False
            self.listener.activity_changed(act, previous)
        if state == S.ETHER:
            self.listener.activity_finished(act)
            return
        if state == S.ZOMBIE:
            if act.report.ok:
                act.report = ReportCatalog.ZOMBIE.with_message(f"{act.name} turned zombie")
            self.zombie = act
            self.listener.activity_finished(act)
            self.listener.module_frozen(act)
            return
        if state != previous or act.feedback_pending:
            act.feedback_pending = False
            self.listener.activity_changed(act, previous)


def states_of(activities: Iterable[Activity]) -> list[tuple[str, str]]:
    """``(activity name, state name)`` pairs, for messages and tests."""
    return [(act.name, act.state.name) for act in activities]
