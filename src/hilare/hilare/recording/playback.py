"""The replay engine: publish a stream of recorded messages at their recorded times.

Runs in its own thread (:meth:`Playback.run`), as rosbag2's player does, so that scheduling
does not depend on what the executor is busy with. It waits on a condition variable until the
next message is due on the :class:`PlaybackClock` (an absolute deadline, so no drift), then
calls ``publish``. Pause, resume, rate changes, single steps and stop come from other threads
(services, keyboard) and wake it at once. No ROS: ``publish`` is any callable.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Optional

from hilare.recording.bag_source import BagMessage
from hilare.recording.playback_clock import PlaybackClock
from hilare.recording.replay_options import ReplayError

MIN_PASS_NS = 1_000_000
"""[ns] shortest pass of a loop in recorded time: a window of one instant (a single message)
must not loop as fast as the CPU allows."""

MessageSource = Callable[[], Iterator[BagMessage]]
Publish = Callable[[BagMessage], None]


@dataclass(frozen=True)
class PlaybackStatus:
    """A snapshot of the replay for progress lines and tests."""

    bag_ns: int          # recorded time reached
    elapsed_ns: int      # recorded time since the window start
    paused: bool
    rate: float
    published: int       # messages published so far, all passes together
    passes: int          # completed passes (loops)
    finished: bool


class Playback:
    """Publish the messages of ``source()`` (called once per pass, log-time order) when
    ``clock`` reaches their log time; ``loop`` restarts at ``window_start_ns`` once recorded
    time reaches the window end."""

    def __init__(self, source: MessageSource, publish: Publish, clock: PlaybackClock,
                 window_start_ns: int, loop: bool = False, delay_s: float = 0.0,
                 window_end_ns: Optional[int] = None) -> None:
        self._source = source
        self._publish = publish
        self.clock = clock
        self.window_start_ns = window_start_ns
        self.window_end_ns = window_end_ns
        # a pass lasts until the window's end (--duration), never less than MIN_PASS_NS
        self.pass_end_ns = max(window_end_ns if window_end_ns is not None else window_start_ns,
                               window_start_ns + MIN_PASS_NS)
        self.loop = loop
        self.delay_s = delay_s
        self._cond = threading.Condition()
        self._iterator: Optional[Iterator[BagMessage]] = None
        self._pending: Optional[BagMessage] = None
        self._stopping = False
        self.published = 0
        self.passes = 0
        self.error = ""
        self.started = threading.Event()   # the first pass is ready (delay over)
        self.finished = threading.Event()
        self._thread: Optional[threading.Thread] = None

    # -- control (any thread) --------------------------------------------------------------

    def start(self) -> None:
        """Run :meth:`run` in a daemon thread."""
        if self._thread is not None:
            raise RuntimeError("playback already started")
        self._thread = threading.Thread(target=self.run, name="hilare-replay", daemon=True)
        self._thread.start()

    def stop(self, timeout: Optional[float] = None) -> None:
        """End the replay and wait for the thread (when started)."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)

    def pause(self) -> None:
        """Freeze recorded time."""
        with self._cond:
            self.clock.pause()
            self._cond.notify_all()

    def resume(self) -> None:
        """Let recorded time run again."""
        with self._cond:
            self.clock.resume()
            self._cond.notify_all()

    def toggle_paused(self) -> bool:
        """Pause when playing, resume when paused; returns the new paused state."""
        with self._cond:
            if self.clock.paused:
                self.clock.resume()
            else:
                self.clock.pause()
            self._cond.notify_all()
            return self.clock.paused

    def set_rate(self, rate: float) -> None:
        """Change the rate factor (> 0; ReplayError otherwise)."""
        with self._cond:
            self.clock.set_rate(rate)
            self._cond.notify_all()

    def play_next(self) -> bool:
        """While paused, publish the next message now and move recorded time to it. Returns
        False when not paused or nothing is left (as rosbag2's ``play_next``)."""
        with self._cond:
            if not self.clock.paused or self._pending is None or self._stopping:
                return False
            message = self._pending
            if not self._send(message):
                return False
            self.clock.jump(max(message.log_time, self.clock.now()))
            self._advance()
            self._cond.notify_all()
            return True

    def timeline_ns(self) -> int:
        """The recorded time reached, held at the window start until playing starts and at
        the end of the pass once it is over (what ``/clock`` shows)."""
        with self._cond:
            return self._timeline_ns()

    def _timeline_ns(self) -> int:
        if not self.started.is_set():
            return self.window_start_ns
        now = max(self.clock.now(), self.window_start_ns)
        return now if self.window_end_ns is None else min(now, self.window_end_ns)

    def status(self) -> PlaybackStatus:
        """Where the replay is."""
        with self._cond:
            now = self._timeline_ns()
            return PlaybackStatus(
                bag_ns=now, elapsed_ns=max(0, now - self.window_start_ns),
                paused=self.clock.paused, rate=self.clock.rate, published=self.published,
                passes=self.passes, finished=self.finished.is_set())

    # -- the playing thread ------------------------------------------------------------------

    def _advance(self) -> None:
        """Read the next pending message (under the lock); a damaged file ends the replay."""
        assert self._iterator is not None
        try:
            self._pending = next(self._iterator, None)
        except ReplayError as exc:
            self.error = str(exc)
            self._pending = None
            self._stopping = True

    def _send(self, message: BagMessage) -> bool:
        try:
            self._publish(message)
        except Exception as exc:  # the middleware's own error types: the replay stops cleanly
            self.error = f"publishing on {message.topic} failed: {exc}"
            self._stopping = True
            return False
        self.published += 1
        return True

    def _play_pass(self) -> None:
        with self._cond:
            self._iterator = self._source()
            self._advance()
            self.started.set()
            while not self._stopping:
                message = self._pending
                if message is None:
                    if not self.clock.paused:
                        return
                    self._cond.wait()  # paused at the end: stay until resumed or stopped
                    continue
                wait = self.clock.wait_seconds(message.log_time)
                if wait is None or wait > 0:
                    self._cond.wait(wait)  # paused (None): until woken by a control
                    continue
                if self._send(message):
                    self._advance()

    def run(self) -> None:
        """Play until the end (every pass when looping) or :meth:`stop`."""
        try:
            with self._cond:
                if self.delay_s > 0:
                    self._cond.wait_for(lambda: self._stopping, self.delay_s)
            while True:
                with self._cond:
                    if self._stopping:
                        break
                    self.clock.jump(self.window_start_ns)
                self._play_pass()
                self._close_iterator()
                with self._cond:
                    if self._stopping:
                        break
                    self.passes += 1
                    if not self.loop:
                        break
                    self._wait_until(self.pass_end_ns)
        finally:
            self._close_iterator()
            self.started.set()
            self.finished.set()

    def _wait_until(self, bag_ns: int) -> None:
        """Under the lock: wait until recorded time reaches ``bag_ns`` or the replay stops."""
        while not self._stopping:
            wait = self.clock.wait_seconds(bag_ns)
            if wait is not None and wait <= 0:
                return
            self._cond.wait(wait)

    def _close_iterator(self) -> None:
        with self._cond:
            iterator, self._iterator, self._pending = self._iterator, None, None
        close = getattr(iterator, "close", None)
        if close is not None:
            close()


def progress_text(status: PlaybackStatus, total_ns: int, loop: bool = False) -> str:
    """One progress line: state, recorded time played of the window, rate, messages."""
    if status.finished:
        state = "DONE"
    else:
        state = "PAUSED" if status.paused else "PLAYING"
    elapsed = min(status.elapsed_ns, total_ns) / 1e9
    text = (f"[{state}] {elapsed:.3f}/{total_ns / 1e9:.3f} s  rate {status.rate:g}  "
            f"{status.published} msgs")
    if loop:
        text += f"  pass {status.passes + (0 if status.finished else 1)}"
    return text
