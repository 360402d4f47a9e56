"""Activities (running instances of execution requests) and the declaration of requests.

Codels are short step functions (GenoM codels, digest ``seed-architecture.md`` §1.8): each gets
the :class:`Activity`, does one bounded piece of work and returns the next
:class:`~hilare.genom.states.ActivityState`. Returning the state it ran in means "continue at
the next period". A codel never blocks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, Optional, Union

from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.states import ActivityState

Codel = Callable[["Activity"], ActivityState]
"""A codel: one step of an activity, returning the next state."""

Validator = Callable[[Any], Union[Report, str, None]]
"""A control codel of an execution request: None when the input is valid, else a report or a
message (turned into ``INVALID_PARAMETER``)."""

ALL_REQUESTS = "*"
"""Incompatibility wildcard: the request interrupts every other activity of the module."""


@dataclass
class ExecRequest:
    """Declaration of one execution request (GenoM ``request ... type: exec``).

    Attributes:
        name: request name, also the action name ``/<module>/<name>``.
        task: name of the execution task whose period steps the codels.
        main: codel run while the activity is in EXEC.
        start: codel run once in START (none: the first step runs ``main``).
        end: codel run in END (none: END goes straight to ETHER).
        inter: codel run in INTER after an interruption (none: straight to ETHER).
        fail: codel run in FAIL before the module freezes (none: straight to ZOMBIE).
        incompatible: names of the requests this one interrupts when it arrives (often itself),
            or ``{ALL_REQUESTS}``.
        max_activities: how many activities of this request may live at once when it is not
            incompatible with itself.
        validate: control codel checking the input before any activity is created.
        description: one line for the documentation and the control poster.
    """

    name: str
    task: str
    main: Codel
    start: Optional[Codel] = None
    end: Optional[Codel] = None
    inter: Optional[Codel] = None
    fail: Optional[Codel] = None
    incompatible: frozenset[str] = frozenset()
    max_activities: int = 1
    validate: Optional[Validator] = None
    description: str = ""

    def __post_init__(self) -> None:
        self.incompatible = frozenset(self.incompatible)
        if self.max_activities < 1:
            raise ValueError(f"{self.name}: max_activities must be >= 1")
        if self.name in self.incompatible and self.max_activities != 1:
            raise ValueError(f"{self.name}: a self-incompatible request has one activity at most")

    def interrupts(self, other: str) -> bool:
        """True when an arriving activity of this request interrupts one of ``other``."""
        return ALL_REQUESTS in self.incompatible or other in self.incompatible

    def check_input(self, goal: Any) -> Report | None:
        """Run the validator; None when the input is accepted."""
        if self.validate is None:
            return None
        verdict = self.validate(goal)
        if verdict is None:
            return None
        if isinstance(verdict, str):
            return ReportCatalog.INVALID_PARAMETER.with_message(verdict)
        return None if verdict.ok else verdict


@dataclass
class Activity:
    """One activity: its input, output, feedback, per-activity scratch data and state.

    ``goal``, ``output`` and ``feedback`` are whatever objects the module layer hands over
    (ROS action goal, result and feedback messages in a node; plain namespaces in unit tests).
    Codels read ``goal``, fill ``output`` and ``feedback``, keep their own variables in
    ``data`` and end the activity with :meth:`finish`.
    """

    id: int
    request: ExecRequest
    goal: Any
    output: Any = field(default_factory=SimpleNamespace)
    feedback: Any = field(default_factory=SimpleNamespace)
    data: SimpleNamespace = field(default_factory=SimpleNamespace)
    state: ActivityState = ActivityState.INIT
    report: Report = ReportCatalog.OK
    interrupted_by: str = ""
    created_at: float = 0.0
    started_at: Optional[float] = None
    now: float = 0.0
    steps: int = 0
    feedback_pending: bool = False
    handle: Any = None
    """The module layer's handle on the activity (the action goal, in a node)."""

    @property
    def name(self) -> str:
        """``<request>#<id>``, the way reports name an activity."""
        return f"{self.request.name}#{self.id}"

    @property
    def elapsed(self) -> float:
        """Clock seconds since the activity left INIT (0 before)."""
        return 0.0 if self.started_at is None else self.now - self.started_at

    def finish(self, report: Report = ReportCatalog.OK) -> ActivityState:
        """End now with ``report``: sets it and returns ETHER (use as ``return act.finish(r)``)."""
        self.report = report
        return ActivityState.ETHER

    def progress(self) -> None:
        """Ask for the feedback to be published after this step."""
        self.feedback_pending = True
