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
class SensorReading:
    """The last reading of one sensor."""

    range: float
    stamp: float


@dataclass
class RingBuffer:
    """The latest reading of each of ``count`` sensors and the rejected ones."""

    count: int
    readings: dict[int, SensorReading] = field(default_factory=dict)
    rejected: int = 0

    def take(self, index: int, value: float, stamp: float) -> bool:
        """Record sensor ``index`` (1-based); False (counted) for an unknown sensor or a
        negative or NaN range. ±inf are valid REP-117 values."""
        if not 1 <= index <= self.count or math.isnan(value) or value < 0.0:
            self.rejected += 1
            return False
        self.readings[index] = SensorReading(float(value), stamp)
        return True

    def acquisition(
        self, now: float, window: float, enabled: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, Optional[float]]:
        """Ranges (+inf where nothing fresh), fired flags, and the newest stamp used.

        A reading belongs to this acquisition when its stamp is within ``window`` before
        ``now``; disabled sensors never count as fired.
        """
        ranges = np.full(self.count, np.inf, dtype=np.float64)
        fired = np.zeros(self.count, dtype=bool)
        newest: Optional[float] = None
        for index, reading in self.readings.items():
            if not enabled[index - 1] or not (now - window < reading.stamp <= now + 1e-9):
                continue
            ranges[index - 1] = reading.range
            fired[index - 1] = True
            newest = reading.stamp if newest is None else max(newest, reading.stamp)
        return ranges, fired, newest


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
