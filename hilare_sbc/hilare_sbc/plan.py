"""The sequencer of SBCM (thesis §4.2, fig. 4.2): runs a plan of SBC actions, pure and steppable.

The controller talks to the sequencer with three requests: **S** start (:meth:`Plan.start`),
**C** concatenate more plan while it runs (:meth:`Plan.append`), **A** abandon
(:meth:`Plan.abandon`). The sequencer dispatches one action at a time, follows its progress
(the GenoM intermediate reply: index, action, phase) and interprets its final reply: on success
the next action starts in the same cycle (no gap between actions or appended plans); on an
error reply the sequencer **suspends** and reports the failure upward (§4.2); the controller
then abandons, or resumes with the next action, possibly after appending a new plan.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Optional

from hilare.models.geometry import Pose2D
from hilare_sbc.action import Action
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact, MoveToContactAction
from hilare_sbc.corridor import FollowCorridor, FollowCorridorAction
from hilare_sbc.free_space import Arc, ArcAction, Move, MoveAction, Turn, TurnAction
from hilare_sbc.lose_obstacles import LoseObstacles, LoseObstaclesAction
from hilare_sbc.maintain import MaintainPosition, MaintainPositionAction
from hilare_sbc.observation import Observation
from hilare_sbc.parallelize import Parallelize, ParallelizeAction
from hilare_sbc.status import ActionStatus, InfoValue
from hilare_sbc.tunables import Tunables
from hilare_sbc.wall_follow import WallFollow, WallFollowAction

ActionFactory = Callable[[Any, RobotModel, Tunables], Action]

ACTIONS: Mapping[type, ActionFactory] = {
    Turn: TurnAction,
    Move: MoveAction,
    Arc: ArcAction,
    MoveToContact: MoveToContactAction,
    Parallelize: ParallelizeAction,
    WallFollow: WallFollowAction,
    FollowCorridor: FollowCorridorAction,
    MaintainPosition: MaintainPositionAction,
    LoseObstacles: LoseObstaclesAction,
}
"""Request type → the action class that executes it."""


def make_action(request: Any, robot: RobotModel, tunables: Optional[Tunables] = None) -> Action:
    """The action executing ``request`` (a :class:`Turn`, :class:`Move`... instance).

    Raises:
        ValueError: ``request`` is not one of the SBC request types.
    """
    factory = ACTIONS.get(type(request))
    if factory is None:
        names = ", ".join(sorted(t.__name__ for t in ACTIONS))
        raise ValueError(f"unknown SBC request {type(request).__name__} (known: {names})")
    return factory(request, robot, tunables if tunables is not None else Tunables())


class PlanStatus(enum.Enum):
    """State of the sequencer."""

    IDLE = "IDLE"
    RUNNING = "RUNNING"
    DONE = "DONE"
    SUSPENDED = "SUSPENDED"
    ABANDONED = "ABANDONED"


@dataclass(frozen=True)
class ActionReport:
    """The final reply of one plan step.

    Attributes:
        index: position of the action in the plan (0-based).
        name: request name (``SBC_WALL_FOLLOW``...).
        task: label given with :meth:`Plan.append` (e.g. the environment model of the task).
        status: the action's final status.
        phase: the phase it ended in.
        start_time, end_time: [s].
        start_pose, end_pose: odometric poses.
        info: the action's last progress numbers.
    """

    index: int
    name: str
    task: str
    status: ActionStatus
    phase: str
    start_time: float
    end_time: float
    start_pose: Pose2D
    end_pose: Pose2D
    info: Mapping[str, InfoValue] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanOutput:
    """One sequencer cycle: the set-point, where the plan stands, and replies that came in."""

    v: float
    w: float
    status: PlanStatus
    index: int
    name: str
    phase: str
    info: Mapping[str, InfoValue]
    finished: tuple[ActionReport, ...] = ()
    laser_azimuth: Optional[float] = None
    """The servoed laser's next azimuth asked by the running action (None: none)."""


@dataclass
class _Entry:
    request: Any
    task: str


class Plan:
    """A list of SBC requests run one after the other.

    Args:
        robot: the robot model given to every action.
        tunables: gains given to every action.
        requests: the first plan (more with :meth:`append`).
        task: label of those requests.
    """

    def __init__(
        self,
        robot: RobotModel,
        tunables: Optional[Tunables] = None,
        requests: Iterable[Any] = (),
        task: str = "",
    ) -> None:
        self.robot = robot
        self.tunables = tunables if tunables is not None else Tunables()
        self._entries: list[_Entry] = []
        self.reports: list[ActionReport] = []
        self.status = PlanStatus.IDLE
        self._index = -1
        self._action: Optional[Action] = None
        self._abandoning = False
        self.append(requests, task)

    # -- controller requests ----------------------------------------------------------------

    def append(self, requests: Iterable[Any], task: str = "") -> None:
        """C: concatenate requests to the plan (allowed while it runs or after it is done).

        Raises:
            ValueError: a request of an unknown type (nothing is appended then), or the plan
                was abandoned.
        """
        items = list(requests)
        for r in items:
            if type(r) not in ACTIONS:
                names = ", ".join(sorted(t.__name__ for t in ACTIONS))
                raise ValueError(f"unknown SBC request {type(r).__name__} (known: {names})")
        if self.status is PlanStatus.ABANDONED:
            raise ValueError("cannot append to an abandoned plan")
        self._entries.extend(_Entry(r, task) for r in items)
        if self.status is PlanStatus.DONE and items:
            self.status = PlanStatus.RUNNING

    def start(self, pose: Pose2D, now: float) -> None:
        """S: start executing from the first action at the next :meth:`step`.

        Raises:
            ValueError: the plan is not IDLE (already started) or is empty.
        """
        if self.status is not PlanStatus.IDLE:
            raise ValueError(f"plan already started (status {self.status.value})")
        if not self._entries:
            raise ValueError("cannot start an empty plan")
        if not (pose.is_finite and math.isfinite(now)):
            raise ValueError("start pose and time must be finite")
        self.status = PlanStatus.RUNNING

    def abandon(self) -> None:
        """A: abort the running action (it stops by damping, then replies ABORTED) and drop
        the rest of the plan."""
        if self.status in (PlanStatus.DONE, PlanStatus.ABANDONED):
            return
        if self._action is not None and not self._action.status.final:
            self._action.abort()
            self._abandoning = True
        else:
            self.status = PlanStatus.ABANDONED

    def resume(self) -> None:
        """After a suspension, continue with the action after the failed one.

        Raises:
            ValueError: the plan is not suspended.
        """
        if self.status is not PlanStatus.SUSPENDED:
            raise ValueError(f"only a suspended plan can resume (status {self.status.value})")
        self.status = PlanStatus.RUNNING

    # -- progress ---------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def index(self) -> int:
        """Index of the current (or last) action; -1 before the first."""
        return self._index

    @property
    def current(self) -> Optional[Action]:
        """The action being run (or the last one)."""
        return self._action

    def progress(self) -> tuple[int, str, str]:
        """(index, action name, phase) of the current action."""
        if self._action is None:
            return self._index, "", self.status.value
        return self._index, self._action.name, self._action.phase

    # -- execution --------------------------------------------------------------------------

    def step(self, observation: Observation, dt: float, now: float) -> PlanOutput:
        """One sequencer cycle: step the current action, dispatch the next one on success."""
        finished: list[ActionReport] = []
        if self.status is not PlanStatus.RUNNING:
            return self._output(0.0, 0.0, {}, finished)
        idle = self._action is None or self._action.status.final
        if idle and not self._dispatch(observation, now):
            return self._output(0.0, 0.0, {}, finished)
        assert self._action is not None
        out = self._action.step(observation, dt, now)
        if not out.status.final:
            return self._output(out.v, out.w, out.info, finished, out.laser_azimuth)
        report = self._report(observation.pose, now)
        finished.append(report)
        if self._abandoning:
            self.status = PlanStatus.ABANDONED
            return self._output(0.0, 0.0, out.info, finished)
        if out.status.failed:
            self.status = PlanStatus.SUSPENDED
            return self._output(0.0, 0.0, out.info, finished)
        # success: go on with the next action in this very cycle
        if self._dispatch(observation, now):
            assert self._action is not None
            nxt = self._action.step(observation, dt, now)
            if nxt.status.final:  # a trivial action may finish at once
                finished.append(self._report(observation.pose, now))
                if nxt.status.failed:
                    self.status = PlanStatus.SUSPENDED
                return self._output(0.0, 0.0, nxt.info, finished)
            return self._output(nxt.v, nxt.w, nxt.info, finished, nxt.laser_azimuth)
        return self._output(0.0, 0.0, out.info, finished)

    def _dispatch(self, observation: Observation, now: float) -> bool:
        """Start the next action; False (plan DONE) when none is left."""
        if self._index + 1 >= len(self._entries):
            self.status = PlanStatus.DONE
            return False
        self._index += 1
        entry = self._entries[self._index]
        self._action = make_action(entry.request, self.robot, self.tunables)
        self._action.start(observation.pose, now)
        return True

    def _report(self, pose: Pose2D, now: float) -> ActionReport:
        action = self._action
        assert action is not None and action.start_pose is not None
        report = ActionReport(
            index=self._index,
            name=action.name,
            task=self._entries[self._index].task,
            status=action.status,
            phase=action.phase,
            start_time=action.start_time,
            end_time=now,
            start_pose=action.start_pose,
            end_pose=pose,
            info=dict(action.info),
        )
        self.reports.append(report)
        return report

    def _output(self, v: float, w: float, info: Mapping[str, InfoValue],
                finished: list[ActionReport], laser_azimuth: Optional[float] = None
                ) -> PlanOutput:
        index, name, phase = self.progress()
        return PlanOutput(v, w, self.status, index, name, phase, dict(info), tuple(finished),
                          laser_azimuth)


__all__ = [
    "ACTIONS",
    "ActionReport",
    "Plan",
    "PlanOutput",
    "PlanStatus",
    "make_action",
]
