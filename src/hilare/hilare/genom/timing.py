"""Timing figures of an execution task, as shown in the control poster."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

LATE_FACTOR = 1.5
"""A wake-up more than this many periods after the previous one has missed periods."""


@dataclass
class TaskTiming:
    """Step durations, overruns and missed periods of one execution task.

    Durations are wall-clock (the CPU the step costs); wake-up times are those of the clock the
    task runs on (sim time when simulating), so missed periods are counted in that time.
    """

    name: str
    period: float
    steps: int = 0
    overruns: int = 0
    missed_periods: int = 0
    last_duration: float = 0.0
    max_duration: float = 0.0
    total_duration: float = 0.0
    last_wake: Optional[float] = None

    @property
    def mean_duration(self) -> float:
        """Mean step duration [s]."""
        return self.total_duration / self.steps if self.steps else 0.0

    def record(self, wake_time: float, duration: float) -> None:
        """Account for one wake-up at clock time ``wake_time`` whose step took ``duration`` s."""
        if self.last_wake is not None:
            gap = wake_time - self.last_wake
            if gap > LATE_FACTOR * self.period:
                self.missed_periods += round(gap / self.period) - 1
            elif gap < 0.0:  # clock jumped back (replay loop): restart the accounting
                self.last_wake = None
        self.last_wake = wake_time
        self.steps += 1
        self.last_duration = duration
        self.total_duration += duration
        self.max_duration = max(self.max_duration, duration)
        if duration > self.period:
            self.overruns += 1
