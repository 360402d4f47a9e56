"""The replay timeline: recorded time as a function of a monotonic clock, with rate and pause.

Recorded time runs as ``bag = anchor_bag + rate · (now - anchor_wall)``. Each message's
deadline is computed from the anchor, never from the previous message, so scheduling errors
do not accumulate; the anchor only moves when the rate changes, on pause/resume and on jumps
(loop restart, step). The same role as rosbag2's ``TimeControllerClock``. No ROS here: the
monotonic clock is injected (``time.monotonic_ns`` by default) so tests can drive it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Optional

from hilare.recording.replay_options import positive

MonotonicNs = Callable[[], int]


class PlaybackClock:
    """Recorded time [ns] that runs at ``rate`` times a monotonic clock, or stands still
    while paused. Thread-safe."""

    def __init__(self, start_bag_ns: int, rate: float = 1.0, paused: bool = False,
                 monotonic_ns: MonotonicNs = time.monotonic_ns) -> None:
        self._monotonic_ns = monotonic_ns
        self._lock = threading.Lock()
        self._rate = positive("rate", rate)
        self._paused = paused
        self._anchor_bag = int(start_bag_ns)
        self._anchor_wall = monotonic_ns()

    def _bag_at(self, wall_ns: int) -> int:
        if self._paused:
            return self._anchor_bag
        return self._anchor_bag + round((wall_ns - self._anchor_wall) * self._rate)

    def _reanchor(self) -> None:
        now = self._monotonic_ns()
        self._anchor_bag = self._bag_at(now)
        self._anchor_wall = now

    def now(self) -> int:
        """The recorded time reached now."""
        with self._lock:
            return self._bag_at(self._monotonic_ns())

    def wall_deadline(self, bag_ns: int) -> Optional[int]:
        """The monotonic time at which recorded time ``bag_ns`` is reached; None while paused
        (it is never reached)."""
        with self._lock:
            if self._paused:
                return None
            return self._anchor_wall + round((bag_ns - self._anchor_bag) / self._rate)

    def wait_seconds(self, bag_ns: int) -> Optional[float]:
        """Wall seconds until ``bag_ns`` (<= 0 when due); None while paused."""
        deadline = self.wall_deadline(bag_ns)
        if deadline is None:
            return None
        return (deadline - self._monotonic_ns()) / 1e9

    @property
    def rate(self) -> float:
        """Recorded seconds per wall second."""
        return self._rate

    @property
    def paused(self) -> bool:
        """Whether recorded time stands still."""
        return self._paused

    def set_rate(self, rate: float) -> None:
        """Change the rate from now on (recorded time stays continuous)."""
        value = positive("rate", rate)
        with self._lock:
            self._reanchor()
            self._rate = value

    def pause(self) -> None:
        """Stop recorded time where it is."""
        with self._lock:
            if not self._paused:
                self._reanchor()
                self._paused = True

    def resume(self) -> None:
        """Let recorded time run again from where it stopped."""
        with self._lock:
            if self._paused:
                self._anchor_wall = self._monotonic_ns()
                self._paused = False

    def jump(self, bag_ns: int) -> None:
        """Set recorded time to ``bag_ns`` (a loop restart, a step while paused)."""
        with self._lock:
            self._anchor_bag = int(bag_ns)
            self._anchor_wall = self._monotonic_ns()
