"""``hilare replay DIR``: publish a recording again with its timing and QoS (ARCHITECTURE §7).

The player node (``hilare_player``) publishes each recorded CDR payload as it is
(``Publisher.publish`` takes bytes: no deserialization), from the playback thread
(:class:`hilare.recording.playback.Playback`), each topic with the QoS its recorded publishers
offered (:mod:`hilare.recording.replay_qos`), so latched posters stay latched. With
``--clock`` it publishes ``/clock`` from the recorded timeline, for nodes on ``use_sim_time``.

Controls, as rosbag2's player: services ``~/pause``, ``~/resume``, ``~/toggle_paused``,
``~/play_next`` and ``~/is_paused`` (``std_srvs/Trigger``; ``is_paused`` answers in
``success``), and the parameter ``rate`` for rosbag2's ``~/set_rate``/``~/get_rate`` (no
std_srvs type carries a number): ``ros2 param set /hilare_player rate 2.0``. On a terminal:
space pauses/resumes, ``s`` or → plays the next message, ↑/↓ change the rate by 10 %, ``q``
quits.
"""

from __future__ import annotations

import os
import select
import sys
import termios
import threading
import time
import tty
from dataclasses import dataclass
from typing import IO, Any, Optional

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from hilare.genom.runtime import make_executor
from hilare.genom.transport import TransportProfileError, use_fastdds_profile
from hilare.recording.bag_source import (
    BagMessage,
    BagSource,
    ReplayPlan,
    open_recording,
    plan_messages,
    plan_replay,
)
from hilare.recording.playback import Playback, PlaybackStatus, progress_text
from hilare.recording.playback_clock import MonotonicNs, PlaybackClock
from hilare.recording.recorder import message_class
from hilare.recording.replay_options import ReplayError, ReplayOptions
from hilare.recording.replay_qos import load_qos_overrides, replay_qos
from hilare.recording.schema import SchemaError

NODE_NAME = "hilare_player"
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
"""``/clock``: reliable, so that best-effort (rclpy's time source) and reliable readers match."""
PROGRESS_PERIOD = 0.2
"""[s] progress line refresh on a terminal (every :data:`PIPE_PROGRESS_EVERY` on a pipe)."""
PIPE_PROGRESS_EVERY = 5
SPIN_STEP = 0.05
"""[s] spin_once timeout of the command's loop (how soon it sees the end of the replay)."""
ACK_TIMEOUT = 2.0
"""[s] at the end, how long reliable publishers may wait for readers to acknowledge."""
RATE_STEP = 1.1
"""Rate factor of one ↑/↓ key press (rosbag2: ±10 %)."""


@dataclass
class TopicPublisher:
    """How one recorded topic is published."""

    topic: str          # recorded name
    output: str         # published name (after remap)
    type: str
    msg_class: Any
    qos: QoSProfile
    warning: str = ""


def publisher_specs(source: BagSource, plan: ReplayPlan,
                    options: ReplayOptions) -> list[TopicPublisher]:
    """The publishers a replay needs, checked before any ROS entity exists. A topic whose
    type cannot be imported is skipped with a warning, unless ``--topics`` asked for it."""
    overrides = (load_qos_overrides(options.qos_overrides_path)
                 if options.qos_overrides_path else {})
    unknown = sorted(set(overrides) - set(source.topics) - set(plan.outputs.values()))
    if unknown:
        raise ReplayError(f"QoS overrides for {', '.join(unknown)}: not a replayed topic")
    specs: list[TopicPublisher] = []
    skipped: list[str] = []
    for topic in plan.topics:
        info = source.topics[topic]
        try:
            cls = message_class(info.type)
        except (SchemaError, ValueError) as exc:
            if options.topics is not None:
                raise ReplayError(f"cannot replay {topic}: {exc}") from exc
            skipped.append(f"{topic} ({info.type or 'no type'})")
            continue
        output = plan.outputs[topic]
        override = overrides.get(output, overrides.get(topic))
        if override is not None:
            qos, warning = override, ""
        else:
            qos, warning = replay_qos(info.offers)
        specs.append(TopicPublisher(topic, output, info.type, cls, qos,
                                    f"{topic}: {warning}" if warning else ""))
    if not specs:
        raise ReplayError(f"no topic can be replayed: cannot import the types of "
                          f"{', '.join(skipped)}")
    if skipped:
        specs[0].warning = "; ".join(filter(None, [
            specs[0].warning, f"skipped (type not importable): {', '.join(skipped)}"]))
    return specs


class PlayerNode(Node):
    """The replay of one recording: publishers, ``/clock``, control services, progress."""

    def __init__(
        self,
        source: BagSource,
        options: ReplayOptions,
        plan: Optional[ReplayPlan] = None,
        specs: Optional[list[TopicPublisher]] = None,
        *,
        context: Optional[Context] = None,
        node_name: str = NODE_NAME,
        progress: Optional[IO[str]] = None,
        monotonic_ns: MonotonicNs = time.monotonic_ns,
    ) -> None:
        plan = plan if plan is not None else plan_replay(source, options)
        specs = specs if specs is not None else publisher_specs(source, plan, options)
        super().__init__(node_name, context=context)
        self.source = source
        self.options = options
        self.plan = plan
        self.specs = specs
        for spec in specs:
            if spec.warning:
                self.get_logger().warning(spec.warning)
        self.topic_publishers: dict[str, Publisher] = {
            spec.topic: self.create_publisher(spec.msg_class, spec.output, spec.qos)
            for spec in specs}
        replayed = [spec.topic for spec in specs]
        self.playback = Playback(
            source=lambda: plan_messages(
                source, _only(plan, replayed), options.republish_latched),
            publish=self._publish,
            clock=PlaybackClock(plan.first_ns, options.rate, options.start_paused,
                                monotonic_ns),
            window_start_ns=plan.first_ns, loop=options.loop, delay_s=options.delay,
            window_end_ns=plan.last_ns)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.clock_publisher: Optional[Publisher] = None
        if options.clock_hz > 0:
            self.clock_publisher = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS)
            self.create_timer(1.0 / options.clock_hz, self.publish_clock, clock=steady)
        self._declare_rate()
        for name, handler in (("pause", self._on_pause), ("resume", self._on_resume),
                              ("toggle_paused", self._on_toggle), ("play_next", self._on_next),
                              ("is_paused", self._on_is_paused)):
            self.create_service(Trigger, f"~/{name}", handler)
        self._progress: Optional[ProgressLine] = None
        if progress is not None and not options.quiet:
            self._progress = ProgressLine(progress, plan.duration_ns, options.loop)
            self.create_timer(PROGRESS_PERIOD, self.show_progress, clock=steady)

    # -- playing ---------------------------------------------------------------------------

    def _publish(self, message: BagMessage) -> None:
        self.topic_publishers[message.topic].publish(message.data)

    def start(self) -> None:
        """Start the playback thread."""
        self.playback.start()

    @property
    def finished(self) -> bool:
        """The replay ended (last message, ``q``, stop or error)."""
        return self.playback.finished.is_set()

    def publish_clock(self) -> None:
        """Publish the recorded time reached as ``/clock``."""
        if self.clock_publisher is None:
            return
        msg = ClockMsg()
        now = self.playback.timeline_ns()
        msg.clock.sec, msg.clock.nanosec = divmod(now, 1_000_000_000)
        self.clock_publisher.publish(msg)

    def wait_for_acks(self, timeout: float = ACK_TIMEOUT) -> bool:
        """Wait (at most ``timeout`` s in all) until reliable readers acknowledged every
        replayed message, so that ending the process loses nothing in flight."""
        deadline = time.monotonic() + timeout
        acked = True
        for spec in self.specs:
            if spec.qos.reliability != ReliabilityPolicy.RELIABLE:
                continue
            left = max(0.0, deadline - time.monotonic())
            acked &= self.topic_publishers[spec.topic].wait_for_all_acked(
                Duration(nanoseconds=int(left * 1e9)))
        return acked

    def show_progress(self, final: bool = False) -> None:
        """Refresh the progress line."""
        if self._progress is not None:
            self._progress.update(self.playback.status(), final)

    def destroy_node(self) -> None:
        """Stop the playback thread, then destroy the node."""
        self.playback.stop(timeout=5.0)
        super().destroy_node()

    # -- controls --------------------------------------------------------------------------

    def _declare_rate(self) -> None:
        self.declare_parameter("rate", float(self.options.rate), ParameterDescriptor(
            description="replay rate factor (> 0): recorded seconds per wall second",
            dynamic_typing=True))
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name != "rate":
                continue
            value = param.value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return SetParametersResult(successful=False,
                                           reason=f"rate must be a number, got {value!r}")
            try:
                self.playback.set_rate(float(value))
            except ReplayError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_pause(self, _request: Trigger.Request, response: Trigger.Response
                  ) -> Trigger.Response:
        self.playback.pause()
        response.success, response.message = True, "paused"
        return response

    def _on_resume(self, _request: Trigger.Request, response: Trigger.Response
                   ) -> Trigger.Response:
        self.playback.resume()
        response.success, response.message = True, "playing"
        return response

    def _on_toggle(self, _request: Trigger.Request, response: Trigger.Response
                   ) -> Trigger.Response:
        paused = self.playback.toggle_paused()
        response.success, response.message = True, "paused" if paused else "playing"
        return response

    def _on_next(self, _request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        response.success = self.playback.play_next()
        if response.success:
            response.message = "published the next message"
        elif not self.playback.clock.paused:
            response.message = "not paused: pause first"
        else:
            response.message = "no message left"
        return response

    def _on_is_paused(self, _request: Trigger.Request, response: Trigger.Response
                      ) -> Trigger.Response:
        response.success = self.playback.clock.paused
        response.message = "paused" if response.success else "playing"
        return response


def _only(plan: ReplayPlan, topics: list[str]) -> ReplayPlan:
    """``plan`` restricted to ``topics`` (those with a publisher)."""
    if topics == plan.topics:
        return plan
    keep = set(topics)
    return ReplayPlan([t for t in plan.topics if t in keep],
                      {t: o for t, o in plan.outputs.items() if t in keep},
                      plan.first_ns, plan.last_ns, [t for t in plan.latched if t in keep])


class ProgressLine:
    """The progress line on stderr: rewritten in place on a terminal, one line per second
    otherwise."""

    def __init__(self, stream: IO[str], total_ns: int, loop: bool) -> None:
        self.stream = stream
        self.total_ns = total_ns
        self.loop = loop
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self._calls = 0
        self._last_paused: Optional[bool] = None
        self._width = 0

    def update(self, status: PlaybackStatus, final: bool = False) -> None:
        """Show ``status``; ``final`` ends the line."""
        self._calls += 1
        text = progress_text(status, self.total_ns, self.loop)
        if self.tty:
            pad = " " * max(0, self._width - len(text))
            self._width = len(text)
            self.stream.write(f"\r{text}{pad}" + ("\n" if final else ""))
        elif final or status.paused != self._last_paused or \
                self._calls % PIPE_PROGRESS_EVERY == 0:
            self.stream.write(text + "\n")
        self._last_paused = status.paused
        self.stream.flush()


class KeyboardControls:
    """Space, ``s``/→, ↑/↓ and ``q`` on a terminal stdin, read in a thread (cbreak mode,
    restored by :meth:`close`)."""

    def __init__(self, playback: Playback, stdin: IO[str]) -> None:
        self.playback = playback
        self.fd = stdin.fileno()
        self._saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name="hilare-replay-keys",
                                        daemon=True)
        self._thread.start()

    def handle(self, keys: bytes) -> None:
        """Act on one key press (an escape sequence for arrows)."""
        if keys == b" ":
            self.playback.toggle_paused()
        elif keys in (b"s", b"\x1b[C"):
            self.playback.play_next()
        elif keys == b"\x1b[A":
            self.playback.set_rate(self.playback.clock.rate * RATE_STEP)
        elif keys == b"\x1b[B":
            self.playback.set_rate(self.playback.clock.rate / RATE_STEP)
        elif keys in (b"q", b"Q"):
            self.playback.stop()

    def _read(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], 0.1)
            if ready:
                keys = os.read(self.fd, 8)
                if not keys:
                    return  # end of input
                self.handle(keys)

    def close(self) -> None:
        """Stop reading and restore the terminal."""
        self._stop.set()
        self._thread.join(1.0)
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)


def _keyboard(playback: Playback, stdin: Optional[IO[str]]) -> Optional[KeyboardControls]:
    try:
        if stdin is None or not stdin.isatty():
            return None
        return KeyboardControls(playback, stdin)
    except (OSError, ValueError, termios.error):
        return None  # stdin is no terminal we can drive


def run_replay(options: ReplayOptions, stderr: Optional[IO[str]] = None,
               stdin: Optional[IO[str]] = None) -> int:
    """The ``hilare replay`` command: 0 when everything was replayed, 2 when the recording or
    an option is unusable, 1 when the replay stopped on an error. ``stderr`` and ``stdin``
    default to the process's (looked up at call time)."""
    stderr = stderr if stderr is not None else sys.stderr
    stdin = stdin if stdin is not None else sys.stdin
    try:
        source = open_recording(options.path)
        plan = plan_replay(source, options)
        specs = publisher_specs(source, plan, options)
    except ReplayError as exc:
        print(f"error: {exc}", file=stderr)
        return 2
    if source.warning:
        print(f"warning: {source.warning}", file=stderr)
    try:
        use_fastdds_profile()  # the suite's transport (hilare.genom.transport)
    except TransportProfileError as exc:
        print(f"error: {exc}", file=stderr)
        return 2
    rclpy.init()
    executor = make_executor()
    node = PlayerNode(source, options, plan, specs, progress=stderr)
    executor.add_node(node)
    keyboard = _keyboard(node.playback, stdin)
    interrupted = False
    try:
        node.start()
        while rclpy.ok() and not node.finished:
            executor.spin_once(timeout_sec=SPIN_STEP)
        interrupted = not rclpy.ok()
        if not interrupted:
            node.wait_for_acks()
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    finally:
        if keyboard is not None:
            keyboard.close()
        node.playback.stop(timeout=5.0)
        node.show_progress(final=True)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if node.playback.error and not interrupted:
        print(f"error: {node.playback.error}", file=stderr)
        return 1
    return 0
