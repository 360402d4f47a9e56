"""The life cycle every SBC action shares: start, step, smooth stop, abort.

An action is built from a frozen request (its validated parameters, the plan vocabulary of
§4.3), the :class:`~hilare_sbc.body.RobotModel` and the :class:`~hilare_sbc.tunables.Tunables`.
It is driven like a GenoM exec codel (STYLE 7): ``start(pose, now)`` once, then
``step(observation, dt, now)`` every cycle until the status is final. A failure is never a
jump to zero speed: the action first stops by damping only (§3.3.1: "when f_Lm → 0 ... only
damping is left, the velocity tends to zero"), then replies; ``abort()`` does the same and
replies ``ABORTED`` (digest §5.5 stress variant).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping
from typing import Any, ClassVar, Optional

from hilare.models.geometry import Pose2D
from hilare_sbc.body import RobotModel
from hilare_sbc.control import ForceIntegrator
from hilare_sbc.observation import Observation
from hilare_sbc.status import ActionOutput, ActionStatus, InfoValue
from hilare_sbc.tunables import Tunables

STOPPING = "STOPPING"
"""Phase of the smooth stop that precedes a failure reply or ABORTED."""


class Action(abc.ABC):
    """Base of every SBC action.

    Subclasses implement :meth:`_begin` (reset their state at start) and :meth:`_advance`
    (one control cycle, returning speeds through ``self.integrator`` and the phase), and call
    :meth:`finish` to reply.
    """

    request_name: ClassVar[str] = "SBC_ACTION"

    def __init__(self, request: Any, robot: RobotModel, tunables: Optional[Tunables] = None
                 ) -> None:
        self.request = request
        self.robot = robot
        self.tunables = tunables if tunables is not None else Tunables()
        self.integrator = ForceIntegrator(robot)
        self.start_pose: Optional[Pose2D] = None
        self.start_time = 0.0
        self.status = ActionStatus.RUNNING
        self.phase = "READY"
        self.info: dict[str, InfoValue] = {}
        self.laser_azimuth: Optional[float] = None
        """The azimuth the action asks of the servoed laser this cycle (None: none)."""
        self._pending: Optional[ActionStatus] = None
        self._pending_info: dict[str, InfoValue] = {}
        self._first_step = True

    @property
    def name(self) -> str:
        """The request name (``SBC_TURN``...)."""
        return self.request_name

    @property
    def started(self) -> bool:
        """True once :meth:`start` was called."""
        return self.start_pose is not None

    def start(self, pose: Pose2D, now: float) -> None:
        """Begin at ``pose`` (odom frame) at time ``now`` [s]."""
        if not pose.is_finite:
            raise ValueError(f"start pose must be finite, got {pose}")
        if not math.isfinite(now):
            raise ValueError(f"start time must be finite, got {now!r}")
        self.start_pose = pose
        self.start_time = now
        self.status = ActionStatus.RUNNING
        self.phase = "START"
        self.info = {}
        self.laser_azimuth = None
        self._pending = None
        self._pending_info = {}
        self._first_step = True
        self._begin(pose, now)

    def abort(self) -> None:
        """Stop by damping only, then reply ABORTED (no effect once the action has replied)."""
        if not self.status.final:
            self._pending = ActionStatus.ABORTED
            self._pending_info = {"reason": "abandoned"}

    def finish(self, status: ActionStatus, reason: str = "",
               extra: Optional[Mapping[str, InfoValue]] = None) -> None:
        """Reply ``status``; a failure (or a stop requested while moving) first brakes."""
        if self._pending is not None or self.status.final:
            return
        self._pending = status
        self._pending_info = dict(extra or {})
        if reason:
            self._pending_info["reason"] = reason

    def step(self, observation: Observation, dt: float, now: float) -> ActionOutput:
        """One control cycle.

        Raises:
            RuntimeError: called before :meth:`start`.
            ValueError: ``dt`` not finite and > 0, or ``now`` not finite.
        """
        if not self.started:
            raise RuntimeError(f"{self.name}: step() called before start()")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        if not math.isfinite(now):
            raise ValueError(f"now must be finite, got {now!r}")
        if self.status.final:
            return ActionOutput(0.0, 0.0, self.status, self.phase, dict(self.info))
        if self._first_step:
            # j1: an action starts from the robot's actual motion state
            self.integrator.reset(observation.v, observation.w)
            self._first_step = False
        if self._pending is None:
            self._advance(observation, dt, now)
        if self._pending is not None:
            return self._stopping(dt)
        return ActionOutput(self.integrator.v, self.integrator.w, self.status, self.phase,
                            dict(self.info), self.laser_azimuth)

    def _stopping(self, dt: float) -> ActionOutput:
        stop = self.tunables.stop
        if self._pending is ActionStatus.DONE:
            # a success is already at (or next to) its goal: brake at the acceleration bound
            v, w = self.integrator.command(0.0, 0.0, dt)
        else:
            v, w = self.integrator.damp(stop.damping, dt)
        if abs(v) <= stop.rest_speed and abs(w) <= stop.rest_rate:
            self.integrator.reset()
            assert self._pending is not None
            self.status = self._pending
            self.info.update(self._pending_info)
            return ActionOutput(0.0, 0.0, self.status, self.phase, dict(self.info))
        if self._pending is not ActionStatus.DONE:
            self.phase = STOPPING
        return ActionOutput(v, w, ActionStatus.RUNNING, self.phase, dict(self.info))

    @abc.abstractmethod
    def _begin(self, pose: Pose2D, now: float) -> None:
        """Reset the action's own state."""

    @abc.abstractmethod
    def _advance(self, observation: Observation, dt: float, now: float) -> None:
        """One control cycle: update ``self.integrator``, ``self.phase``, ``self.info``."""


def check_finite(name: str, value: float) -> float:
    """``value`` as a float, or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def check_non_negative(name: str, value: float) -> float:
    """A finite ``value`` >= 0, or ValueError naming ``name``."""
    x = check_finite(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def check_positive(name: str, value: float) -> float:
    """A finite ``value`` > 0, or ValueError naming ``name``."""
    x = check_finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


__all__ = ["STOPPING", "Action", "check_finite", "check_non_negative", "check_positive"]
