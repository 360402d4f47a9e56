"""Action outcomes and the small enumerations of the plan vocabulary (thesis §4.3, figs. 4.3-4.4).

Every action step returns an :class:`ActionOutput`: the speed set-point for Loco, the status
(``RUNNING`` until a final reply), the current phase and numbers for progress reports (the
GenoM intermediate reply). The failure statuses are the error replies of the SBC module; the
thesis names none of them, so the set is ours (digest ``seed-part2-sbc.md`` §4.3, proposal).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Optional, Union


class ActionStatus(enum.Enum):
    """Where an action stands; everything but ``RUNNING`` is a final reply."""

    RUNNING = "RUNNING"
    DONE = "DONE"
    CONTACT_NOT_FOUND = "CONTACT_NOT_FOUND"
    """Move to contact: nothing perceived in the task sector within the blind travel."""
    MAX_DISTANCE = "MAX_DISTANCE"
    """Move to contact: the maximum travel L_max was used up before the contact; lose
    obstacles: its maximum travel was used up before the clearance was reached."""
    CONTACT_OUT_OF_TOLERANCE = "CONTACT_OUT_OF_TOLERANCE"
    """Move to contact: came to rest with | |d| - d_c | > Δd (e.g. held back by a repulsion)."""
    NO_WALL = "NO_WALL"
    """Parallelize, wall follow, corridor: no reference object on the requested side."""
    WALL_LOST = "WALL_LOST"
    """Wall follow: the wall stayed unseen for longer than the maximum opening."""
    BAD_APPROACH = "BAD_APPROACH"
    """Wall follow: the start heading to the wall exceeds α_m (sonar specularity, §3.3.3)."""
    VERTEX_NOT_FOUND = "VERTEX_NOT_FOUND"
    """Wall follow: travelled past L1 + L2 without the vertex event (§3.6.7)."""
    AMBIGUOUS_OBJECT = "AMBIGUOUS_OBJECT"
    """Parallelize: two differently oriented walls equally near on the side (fig. 3.7)."""
    NOT_A_CORRIDOR = "NOT_A_CORRIDOR"
    """Follow corridor: only one wall seen for longer than the allowed time."""
    LOCAL_MINIMUM = "LOCAL_MINIMUM"
    """The robot is held in a potential well (eq. 1.23 variant: too little travel)."""
    POSITION_LOST = "POSITION_LOST"
    """Maintain position: pushed farther than the maximum displacement, or not back within
    the tolerance at the end of the hold."""
    ABORTED = "ABORTED"
    """Abandoned by the sequencer or the client; the robot was stopped by damping only."""

    @property
    def final(self) -> bool:
        """True for every status but ``RUNNING``."""
        return self is not ActionStatus.RUNNING

    @property
    def failed(self) -> bool:
        """True for a final status other than ``DONE``."""
        return self not in (ActionStatus.RUNNING, ActionStatus.DONE)


class Side(enum.Enum):
    """The robot side the reference wall is on (``s`` of SBC_PARALLELIZE / SBC_ONE_WALL)."""

    LEFT = "LEFT"
    RIGHT = "RIGHT"

    @property
    def sign(self) -> float:
        """+1 for left (robot +y), -1 for right."""
        return 1.0 if self is Side.LEFT else -1.0

    @property
    def opposite(self) -> Side:
        """The other side."""
        return Side.RIGHT if self is Side.LEFT else Side.LEFT


class Direction(enum.Enum):
    """Direction of travel ``u`` of SBC_MOVE_TO_CONTACT and SBC_ARC."""

    FORWARD = "FORWARD"
    BACKWARD = "BACKWARD"

    @property
    def sign(self) -> float:
        """+1 forward, -1 backward."""
        return 1.0 if self is Direction.FORWARD else -1.0


class VertexType(enum.Enum):
    """Type of the vertex ending a wall (fig. 4.5); NONE for a last wall or a side switch."""

    CONVEX = "CONVEX"
    CONCAVE = "CONCAVE"
    NONE = "NONE"


class VertexAction(enum.Enum):
    """What SBC_WALL_FOLLOW does at the vertex (SBC_VERTEX, §4.3)."""

    END_FOLLOW = "END_FOLLOW"
    SWITCH_WALL = "SWITCH_WALL"
    SWITCH_SIDE = "SWITCH_SIDE"


InfoValue = Union[float, int, str, bool]


@dataclass(frozen=True)
class ActionOutput:
    """One step of an action.

    Attributes:
        v: linear speed set-point [m/s] (already within the robot's speed and acceleration
            limits).
        w: angular speed set-point [rad/s].
        status: ``RUNNING`` or the final reply.
        phase: name of the current phase (``"ACCELERATE"``, ``"FOLLOW"``, ``"SWITCH"``...).
        info: progress numbers (distances, angles, switching-function values) keyed by name.
        laser_azimuth: the servoed laser's next azimuth [rad, laser frame], or None when
            the action does not steer the laser (annex B.3 servoed acquisition).
    """

    v: float
    w: float
    status: ActionStatus
    phase: str
    info: Mapping[str, InfoValue] = field(default_factory=dict)
    laser_azimuth: Optional[float] = None


__all__ = [
    "ActionOutput",
    "ActionStatus",
    "Direction",
    "InfoValue",
    "Side",
    "VertexAction",
    "VertexType",
]
