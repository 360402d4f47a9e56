"""US's data handling without ROS: assembling one acquisition from the sensors' readings, and
the monitoring conditions of ``/us/monitor`` ([K] annex B.1, B.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

BELOW, ABOVE, JUMP = 0, 1, 2
"""Monitoring conditions (the constants of ``UsMonitor.Goal``)."""


@dataclass
class CycleAssembler:
    """Groups the sensors' readings into firing cycles (one stamp per cycle).

    The readings of one cycle arrive one message per sensor; a cycle is complete when it has
    the ``expected`` number of readings or when a reading of a later cycle has arrived.
    """

    count: int
    cycles: dict[float, dict[int, float]] = field(default_factory=dict)
    rejected: int = 0
    skipped_cycles: int = 0

    def take(self, index: int, value: float, stamp: float) -> bool:
        """Record sensor ``index`` (1-based); False (counted) for an unknown sensor or a
        NaN or negative finite range. ±inf are valid REP-117 values (beyond range_max,
        below range_min)."""
        if not 1 <= index <= self.count or math.isnan(value) or (
                math.isfinite(value) and value < 0.0):
            self.rejected += 1
            return False
        self.cycles.setdefault(stamp, {})[index] = float(value)
        return True

    def pop_complete(self, expected: int) -> Optional[tuple[float, dict[int, float]]]:
        """The newest complete cycle (older ones are dropped and counted), or None."""
        stamps = sorted(self.cycles)
        complete = [s for k, s in enumerate(stamps)
                    if len(self.cycles[s]) >= expected or k < len(stamps) - 1]
        if not complete:
            return None
        newest = complete[-1]
        readings = self.cycles.pop(newest)
        for stamp in stamps:
            if stamp < newest:
                del self.cycles[stamp]
                self.skipped_cycles += 1
        return newest, readings


def cycle_arrays(readings: dict[int, float], count: int, enabled: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Ranges (+inf where a sensor did not fire or is disabled) and fired flags."""
    ranges = np.full(count, np.inf, dtype=np.float64)
    fired = np.zeros(count, dtype=bool)
    for index, value in readings.items():
        if enabled[index - 1]:
            ranges[index - 1] = value
            fired[index - 1] = True
    return ranges, fired


def condition_met(
    condition: int, threshold: float, ranges: np.ndarray, previous: Optional[np.ndarray]
) -> Optional[int]:
    """Position (in ``ranges``) of the first monitored sensor meeting the condition, or None.

    BELOW: a finite range under ``threshold``; ABOVE: a range over it (a lost echo counts);
    JUMP: a change of more than ``threshold`` since the previous acquisition (an echo lost or
    found counts as a jump).
    """
    if condition == BELOW:
        hits = np.flatnonzero(np.isfinite(ranges) & (ranges < threshold))
    elif condition == ABOVE:
        hits = np.flatnonzero(ranges > threshold)
    elif condition == JUMP:
        if previous is None:
            return None
        both = np.isfinite(ranges) & np.isfinite(previous)
        changed = np.isfinite(ranges) != np.isfinite(previous)
        with np.errstate(invalid="ignore"):
            jumped = both & (np.abs(ranges - previous) > threshold)
        hits = np.flatnonzero(jumped | changed)
    else:
        raise ValueError(f"unknown monitoring condition {condition}")
    return int(hits[0]) if hits.size else None
