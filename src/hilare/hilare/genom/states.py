"""GenoM activity states and the transitions a codel may ask for.

The life cycle follows the GenoM v1/v2 templates (digest ``seed-architecture.md`` §1.7):
``ETHER -> INIT -> START -> EXEC (repeated) -> END -> ETHER``, plus ``INTER`` (being
interrupted), ``FAIL`` (last clean-up before freezing), ``SLEEP`` (parked until woken) and
``ZOMBIE`` (abnormal stop; the module freezes until an abort). The numeric values are those of
``hilare_msgs/ActivityState``.
"""

from __future__ import annotations

from enum import IntEnum


class ActivityState(IntEnum):
    """State of one activity; the value is the one carried by ``hilare_msgs/ActivityState``."""

    ETHER = 0
    INIT = 1
    START = 2
    EXEC = 3
    END = 4
    INTER = 5
    FAIL = 6
    SLEEP = 7
    ZOMBIE = 8


S = ActivityState

# States a codel may return, keyed by the state whose codel ran (GenoM transition table).
# INTER -> INTER is our addition: an interruption codel may need several periods (a robot
# decelerating to a stop), so it may "pause" in INTER like EXEC does in EXEC.
ALLOWED_TRANSITIONS: dict[ActivityState, frozenset[ActivityState]] = {
    S.START: frozenset({S.START, S.EXEC, S.SLEEP, S.END, S.ETHER, S.FAIL, S.ZOMBIE}),
    S.EXEC: frozenset({S.EXEC, S.SLEEP, S.END, S.ETHER, S.FAIL, S.ZOMBIE}),
    S.END: frozenset({S.END, S.ETHER, S.FAIL, S.ZOMBIE}),
    S.INTER: frozenset({S.INTER, S.ETHER, S.FAIL, S.ZOMBIE}),
    S.FAIL: frozenset({S.FAIL, S.ZOMBIE}),
}

# States from which the control part may divert an activity to INTER. The termination states
# END, FAIL and INTER are never interrupted (GenoM rule).
INTERRUPTIBLE: frozenset[ActivityState] = frozenset({S.INIT, S.START, S.EXEC, S.SLEEP})

# States in which an activity still holds its resources (blocks incompatible newcomers).
ALIVE: frozenset[ActivityState] = frozenset(
    {S.INIT, S.START, S.EXEC, S.END, S.INTER, S.FAIL, S.SLEEP}
)


def is_allowed(current: ActivityState, requested: ActivityState) -> bool:
    """Return True when a codel run in ``current`` may move the activity to ``requested``."""
    return requested in ALLOWED_TRANSITIONS.get(current, frozenset())
