"""Replay without ROS: options, topic selection, remaps, the playback clock and engine, QoS
rebuilding, opening recordings (good, malformed, truncated). No ``rclpy.init`` here."""

from __future__ import annotations

import io
import itertools
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy

from hilare.cli import main
from hilare.recording.bag_source import BagMessage, open_recording, plan_messages, plan_replay
from hilare.recording.playback import (
    MIN_PASS_NS,
    Playback,
    PlaybackStatus,
    progress_text,
)
from hilare.recording.playback_clock import PlaybackClock
from hilare.recording.replay_options import (
    ReplayError,
    ReplayOptions,
    absolute_topic,
    output_names,
    parse_remap,
    parse_remaps,
    select_topics,
)
from hilare.recording.replay_qos import (
    LATCHED_DEPTH_PER_PUBLISHER,
    STREAM_DEPTH,
    load_qos_overrides,
    qos_from_dict,
    replay_qos,
)
from hilare.recording.synthetic_bag import T0_NS, SyntheticTopic, offer, write_bag

MS = 1_000_000
STRING = "std_msgs/msg/String"
POSE = "hilare_msgs/msg/RobotPosition"


class FakeMonotonic:
    """A monotonic clock the test moves by hand."""

    def __init__(self) -> None:
        self.ns = 5_000 * MS

    def __call__(self) -> int:
        return self.ns


# -- options --------------------------------------------------------------------------------

@pytest.mark.parametrize("rate", [0, -1.0, float("nan"), float("inf"), "fast"])
def test_bad_rate_is_a_clear_error(rate: object) -> None:
    with pytest.raises(ReplayError, match="--rate must be"):
        ReplayOptions(path="x", rate=rate)  # type: ignore[arg-type]


def test_bad_offsets_durations_and_regex_are_clear_errors() -> None:
    with pytest.raises(ReplayError, match="--start-offset must be >= 0"):
        ReplayOptions(path="x", start_offset=-1)
    with pytest.raises(ReplayError, match="--duration must be > 0"):
        ReplayOptions(path="x", duration=0)
    with pytest.raises(ReplayError, match="--delay must be >= 0"):
        ReplayOptions(path="x", delay=-0.5)
    with pytest.raises(ReplayError, match="--clock must be >= 0"):
        ReplayOptions(path="x", clock_hz=-5)
    with pytest.raises(ReplayError, match="bad --exclude regular expression"):
        ReplayOptions(path="x", exclude="(unclosed")
    assert isinstance(ReplayError("x"), ValueError)


def test_window_is_offset_and_duration_in_recorded_time() -> None:
    options = ReplayOptions(path="x", start_offset=1.5, duration=0.25)
    assert options.window(T0_NS) == (T0_NS + 1_500 * MS, T0_NS + 1_750 * MS)
    assert ReplayOptions(path="x").window(T0_NS) == (T0_NS, None)


def test_remap_syntax() -> None:
    assert parse_remap("/scan:=/replayed/scan") == ("/scan", "/replayed/scan")
    assert parse_remap("scan:=other") == ("/scan", "/other")
    assert parse_remaps(["/a:=/b", "/c:=/d", "/a:=/b"]) == {"/a": "/b", "/c": "/d"}
    for bad in ["/a", "/a:=", ":=/b", "/a:=/b:=/c", "/a=/b"]:
        with pytest.raises(ReplayError, match="bad remap"):
            parse_remap(bad)
    with pytest.raises(ReplayError, match="not a valid topic name"):
        parse_remap("/a:=/b c")
    with pytest.raises(ReplayError, match="remapped twice"):
        parse_remaps(["/a:=/b", "/a:=/c"])
    with pytest.raises(ReplayError, match="not a valid topic name"):
        absolute_topic("/9lives")


def test_topic_selection_include_exclude() -> None:
    recorded = ["/loco/position", "/us/echos", "/laser/scan", "/rosout"]
    assert select_topics(recorded) == recorded
    assert select_topics(recorded, ["/laser/scan", "loco/position"]) == [
        "/loco/position", "/laser/scan"]
    # the regex matches in full: "/us" alone excludes nothing
    assert select_topics(recorded, exclude="/us") == recorded
    assert select_topics(recorded, exclude="/(us|rosout).*") == ["/loco/position",
                                                                "/laser/scan"]
    assert select_topics(recorded, ["/us/echos", "/laser/scan"], exclude="/us/.*") == [
        "/laser/scan"]
    with pytest.raises(ReplayError, match=r"unknown topic /nope: the recording holds "
                                          r"/loco/position"):
        select_topics(recorded, ["/nope"])


def test_output_names_remap_and_conflicts() -> None:
    types = {"/a": STRING, "/b": STRING, "/c": POSE}
    assert output_names(["/a", "/c"], types, {"/a": "/x"}) == {"/a": "/x", "/c": "/c"}
    assert output_names(["/a", "/b"], types, {"/a": "/b"}) == {"/a": "/b", "/b": "/b"}
    with pytest.raises(ReplayError, match="cannot remap /zzz"):
        output_names(["/a"], types, {"/zzz": "/y"})
    with pytest.raises(ReplayError, match="would both be published on /c"):
        output_names(["/a", "/c"], types, {"/a": "/c"})


# -- playback clock -------------------------------------------------------------------------

def test_clock_deadlines_are_absolute_and_scale_with_rate() -> None:
    wall = FakeMonotonic()
    clock = PlaybackClock(T0_NS, rate=2.0, monotonic_ns=wall)
    start = wall.ns
    assert clock.now() == T0_NS
    # 1 s of recording at rate 2 is due 0.5 s after the anchor, wherever the wall clock is
    assert clock.wall_deadline(T0_NS + 1_000 * MS) == start + 500 * MS
    wall.ns += 123 * MS
    assert clock.wall_deadline(T0_NS + 1_000 * MS) == start + 500 * MS
    assert clock.now() == T0_NS + 246 * MS
    assert clock.wait_seconds(T0_NS + 1_000 * MS) == pytest.approx(0.377)


def test_clock_does_not_drift_over_many_messages() -> None:
    wall = FakeMonotonic()
    clock = PlaybackClock(T0_NS, monotonic_ns=wall)
    start = wall.ns
    for i in range(1, 100_001):
        deadline = clock.wall_deadline(T0_NS + i * 10 * MS + 7)
        assert deadline is not None
        wall.ns = deadline + 300_000  # every message published 0.3 ms late
    # the last deadline is still exactly 1000 s after the start, not 1000 s + 100 000 · 0.3 ms
    assert clock.wall_deadline(T0_NS + 100_000 * 10 * MS) == start + 1_000_000 * MS


def test_clock_pause_resume_rate_change_and_jump() -> None:
    wall = FakeMonotonic()
    clock = PlaybackClock(T0_NS, monotonic_ns=wall)
    wall.ns += 100 * MS
    clock.pause()
    assert clock.paused and clock.wall_deadline(T0_NS + 200 * MS) is None
    wall.ns += 5_000 * MS
    assert clock.now() == T0_NS + 100 * MS  # time stood still
    clock.resume()
    wall.ns += 50 * MS
    assert clock.now() == T0_NS + 150 * MS
    clock.set_rate(0.5)
    wall.ns += 100 * MS
    assert clock.now() == T0_NS + 200 * MS
    assert clock.rate == 0.5
    clock.jump(T0_NS)
    assert clock.now() == T0_NS
    with pytest.raises(ReplayError, match="rate must be > 0"):
        clock.set_rate(0.0)


def test_clock_started_paused_waits() -> None:
    wall = FakeMonotonic()
    clock = PlaybackClock(T0_NS, paused=True, monotonic_ns=wall)
    wall.ns += 1_000 * MS
    assert clock.now() == T0_NS and clock.wait_seconds(T0_NS) is None


# -- playback engine ------------------------------------------------------------------------

def _messages(n: int, step_ns: int, topic: str = "/t") -> list[BagMessage]:
    return [BagMessage(topic, T0_NS + i * step_ns, f"m{i}".encode()) for i in range(n)]


class Sink:
    """Collects what the engine publishes and lets the test wait for it."""

    def __init__(self) -> None:
        self.got: list[BagMessage] = []
        self.cond = threading.Condition()

    def __call__(self, message: BagMessage) -> None:
        with self.cond:
            self.got.append(message)
            self.cond.notify_all()

    def wait_count(self, n: int, timeout: float = 10.0) -> bool:
        with self.cond:
            return self.cond.wait_for(lambda: len(self.got) >= n, timeout)


def test_engine_publishes_everything_in_order_then_finishes() -> None:
    sink = Sink()
    messages = _messages(20, 1 * MS)
    playback = Playback(lambda: iter(messages), sink, PlaybackClock(T0_NS, rate=10.0), T0_NS)
    playback.start()
    assert playback.finished.wait(10.0)
    assert sink.got == messages
    assert playback.published == 20 and playback.passes == 1 and not playback.error


def test_engine_loops_until_stopped() -> None:
    sink = Sink()
    messages = _messages(3, 1 * MS)
    playback = Playback(lambda: iter(messages), sink, PlaybackClock(T0_NS, rate=50.0), T0_NS,
                        loop=True)
    playback.start()
    assert sink.wait_count(10)
    playback.stop(timeout=10.0)
    assert playback.finished.is_set()
    assert [m.data for m in sink.got[:9]] == [b"m0", b"m1", b"m2"] * 3
    assert playback.passes >= 3


def test_engine_timeline_held_before_the_start_and_after_the_end() -> None:
    sink = Sink()
    messages = _messages(3, 1 * MS)
    playback = Playback(lambda: iter(messages), sink, PlaybackClock(T0_NS, rate=10.0),
                        T0_NS, window_end_ns=T0_NS + 2 * MS)
    assert playback.timeline_ns() == T0_NS  # not started: the window start
    playback.start()
    assert playback.finished.wait(10.0)
    assert playback.clock.now() > T0_NS + 2 * MS  # the clock runs on ...
    assert playback.timeline_ns() == T0_NS + 2 * MS  # ... what /clock shows does not
    assert playback.status().elapsed_ns == 2 * MS


def test_engine_delay_comes_before_the_first_message() -> None:
    published_at: list[int] = []
    sink = Sink()

    def publish(message: BagMessage) -> None:
        published_at.append(time.monotonic_ns())
        sink(message)

    playback = Playback(lambda: iter(_messages(1, MS)), publish, PlaybackClock(T0_NS), T0_NS,
                        delay_s=0.05)
    started_at = time.monotonic_ns()
    playback.start()
    assert sink.wait_count(1) and playback.finished.wait(10.0)
    assert published_at[0] - started_at >= 50 * MS  # never before the delay


def test_engine_loop_pass_lasts_until_the_window_end() -> None:
    times: list[int] = []
    sink = Sink()

    def publish(message: BagMessage) -> None:
        times.append(time.monotonic_ns())
        sink(message)

    messages = _messages(2, 1 * MS)  # 0 and 1 ms, in a 40 ms window
    playback = Playback(lambda: iter(messages), publish, PlaybackClock(T0_NS), T0_NS,
                        loop=True, window_end_ns=T0_NS + 40 * MS)
    playback.start()
    assert sink.wait_count(6)
    playback.stop(timeout=10.0)
    # each pass starts again no sooner than the window's length after the previous one
    starts = times[0:6:2]
    assert all(b - a >= 39 * MS for a, b in itertools.pairwise(starts)), starts


def test_engine_loop_of_a_single_instant_is_not_a_busy_loop() -> None:
    sink = Sink()
    message = BagMessage("/t", T0_NS, b"only")
    clock_at_publish: list[int] = []
    clock = PlaybackClock(T0_NS, rate=1.0)

    def publish(m: BagMessage) -> None:
        clock_at_publish.append(time.monotonic_ns())
        sink(m)

    playback = Playback(lambda: iter([message]), publish, clock, T0_NS, loop=True,
                        window_end_ns=T0_NS)
    playback.start()
    assert sink.wait_count(4)
    playback.stop(timeout=10.0)
    assert all(b - a >= MIN_PASS_NS for a, b in itertools.pairwise(clock_at_publish[:4]))


def test_engine_paused_publishes_nothing_until_play_next() -> None:
    sink = Sink()
    messages = _messages(3, 1 * MS)
    clock = PlaybackClock(T0_NS, paused=True)
    playback = Playback(lambda: iter(messages), sink, clock, T0_NS)
    playback.start()
    assert playback.started.wait(10.0)
    assert playback.play_next()
    assert sink.got == messages[:1]
    assert clock.now() == messages[0].log_time
    assert playback.play_next() and playback.play_next()
    assert sink.got == messages
    assert not playback.play_next()  # nothing left
    assert not playback.finished.is_set()  # paused at the end: stays
    playback.resume()
    assert playback.finished.wait(10.0)
    assert not playback.play_next()


def test_engine_play_next_refused_while_playing_and_pause_holds() -> None:
    sink = Sink()
    messages = _messages(2, 3_600_000 * MS)  # the second one an hour later
    playback = Playback(lambda: iter(messages), sink, PlaybackClock(T0_NS), T0_NS)
    playback.start()
    assert sink.wait_count(1)
    assert not playback.play_next()  # not paused
    playback.pause()
    assert playback.status().paused
    assert playback.play_next()  # the hour is skipped
    assert sink.got == messages
    playback.stop(timeout=10.0)
    assert playback.finished.is_set()


def test_engine_stops_on_damaged_source_with_the_error() -> None:
    def source() -> Iterator[BagMessage]:
        yield BagMessage("/t", T0_NS, b"ok")
        raise ReplayError("x.mcap is damaged")

    sink = Sink()
    playback = Playback(source, sink, PlaybackClock(T0_NS, rate=10.0), T0_NS)
    playback.start()
    assert playback.finished.wait(10.0)
    assert [m.data for m in sink.got] == [b"ok"]
    assert playback.error == "x.mcap is damaged"


def test_progress_text() -> None:
    status = PlaybackStatus(bag_ns=0, elapsed_ns=1_500 * MS, paused=True, rate=2.0,
                            published=7, passes=0, finished=False)
    assert progress_text(status, 3_000 * MS) == "[PAUSED] 1.500/3.000 s  rate 2  7 msgs"
    done = PlaybackStatus(0, 9_000 * MS, False, 1.0, 9, 2, True)
    assert progress_text(done, 3_000 * MS, loop=True) == (
        "[DONE] 3.000/3.000 s  rate 1  9 msgs  pass 2")


# -- QoS ------------------------------------------------------------------------------------

def test_qos_from_recorded_offer() -> None:
    latched = qos_from_dict(offer("transient_local"))
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert latched.reliability == ReliabilityPolicy.RELIABLE
    assert latched.history == HistoryPolicy.KEEP_LAST and latched.depth == STREAM_DEPTH
    assert latched.liveliness == LivelinessPolicy.AUTOMATIC
    # rosbag2 before metadata version 9 wrote enum numbers; infinite durations as INT_MAX
    old = qos_from_dict({"history": 1, "depth": 5, "reliability": 2, "durability": 2,
                         "deadline": {"sec": 2147483647, "nsec": 4294967295},
                         "liveliness": 1})
    assert old.reliability == ReliabilityPolicy.BEST_EFFORT and old.depth == 5
    assert old.deadline.nanoseconds == 0
    finite = qos_from_dict({"deadline": {"sec": 1, "nsec": 500}})
    assert finite.deadline.nanoseconds == 1_000_000_500
    with pytest.raises(ReplayError, match="bad QoS reliability 'sometimes'"):
        qos_from_dict({"reliability": "sometimes"})
    with pytest.raises(ReplayError, match="bad QoS depth"):
        qos_from_dict({"depth": -3})
    with pytest.raises(ReplayError, match="expected a mapping"):
        qos_from_dict(["reliable"])  # type: ignore[arg-type]


def test_replay_qos_follows_the_recorded_publishers() -> None:
    latched, warning = replay_qos([offer("transient_local")])
    assert warning == ""
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert latched.depth == LATCHED_DEPTH_PER_PUBLISHER
    two_posters, _ = replay_qos([offer("transient_local"), offer("transient_local")])
    assert two_posters.depth == 2 * LATCHED_DEPTH_PER_PUBLISHER
    stream, _ = replay_qos([offer("volatile", "best_effort")])
    assert stream.durability == DurabilityPolicy.VOLATILE
    assert stream.reliability == ReliabilityPolicy.BEST_EFFORT
    assert stream.depth == STREAM_DEPTH
    mixed, warning = replay_qos([offer("transient_local"), offer("volatile")])
    assert mixed.durability == DurabilityPolicy.VOLATILE and "different QoS" in warning
    none, warning = replay_qos([])
    assert none.reliability == ReliabilityPolicy.RELIABLE and "no recorded QoS" in warning


def test_qos_overrides_file(tmp_path: Path) -> None:
    path = tmp_path / "overrides.yaml"
    path.write_text(yaml.safe_dump({"/scan": {"reliability": "best_effort", "depth": 3,
                                              "history": "keep_last"},
                                    "pose": {"durability": "transient_local"}}))
    overrides = load_qos_overrides(str(path))
    assert set(overrides) == {"/scan", "/pose"}
    assert overrides["/scan"].reliability == ReliabilityPolicy.BEST_EFFORT
    assert overrides["/scan"].depth == 3
    assert overrides["/pose"].durability == DurabilityPolicy.TRANSIENT_LOCAL
    path.write_text("/scan: {durability: forever}\n")
    with pytest.raises(ReplayError, match="topic /scan: bad QoS durability"):
        load_qos_overrides(str(path))
    path.write_text("[1, 2]\n")
    with pytest.raises(ReplayError, match="must map topic names"):
        load_qos_overrides(str(path))
    with pytest.raises(ReplayError, match="cannot read QoS overrides"):
        load_qos_overrides(str(tmp_path / "missing.yaml"))


# -- opening recordings ---------------------------------------------------------------------

def _two_topic_bag(directory: Path, chunk_size: int = 1 << 20) -> Path:
    topics = [SyntheticTopic("/pose", POSE, [offer("transient_local")]),
              SyntheticTopic("/chatter", STRING, [offer()])]
    messages = [("/pose", T0_NS, b"pose0")]
    messages += [("/chatter", T0_NS + i * 100 * MS, f"c{i}".encode()) for i in range(1, 11)]
    messages.insert(6, ("/pose", T0_NS + 550 * MS, b"pose1"))
    return write_bag(directory, topics, messages, chunk_size=chunk_size)


def test_open_recording_directory_and_single_file(tmp_path: Path) -> None:
    mcap_file = _two_topic_bag(tmp_path / "run")
    source = open_recording(str(tmp_path / "run"))
    assert source.warning == ""
    assert source.start_ns == T0_NS and source.end_ns == T0_NS + 1_000 * MS
    assert {t.name: (t.type, t.message_count, t.latched) for t in source.topics.values()} == {
        "/pose": (POSE, 2, True), "/chatter": (STRING, 10, False)}
    times = [m.log_time for m in source.messages(["/pose", "/chatter"])]
    assert times == sorted(times) and len(times) == 12
    single = open_recording(str(mcap_file))
    assert single.topics.keys() == source.topics.keys()


def test_messages_stream_chunk_by_chunk_in_log_time_order(tmp_path: Path) -> None:
    _two_topic_bag(tmp_path / "small_chunks", chunk_size=64)
    source = open_recording(str(tmp_path / "small_chunks"))
    got = list(source.messages(["/chatter", "/pose"]))
    assert [m.data for m in got][:2] == [b"pose0", b"c1"]
    assert [m.log_time for m in got] == sorted(m.log_time for m in got)


def test_plan_window_and_latched_values_from_before_the_offset(tmp_path: Path) -> None:
    _two_topic_bag(tmp_path / "run")
    source = open_recording(str(tmp_path / "run"))
    options = ReplayOptions(path="run", start_offset=0.25, duration=0.5)
    plan = plan_replay(source, options)
    assert plan.first_ns == T0_NS + 250 * MS and plan.last_ns == T0_NS + 750 * MS
    assert plan.latched == ["/pose"]
    data = [m.data for m in plan_messages(source, plan)]
    # the poster written at 0 s comes first, then the window [0.25, 0.75] s
    assert data == [b"pose0", b"c3", b"c4", b"c5", b"pose1", b"c6", b"c7"]
    assert [m.data for m in plan_messages(source, plan, republish_latched=False)] == data[1:]
    with pytest.raises(ReplayError, match="past the end of the recording"):
        plan_replay(source, ReplayOptions(path="run", start_offset=5.0))
    excluded = plan_replay(source, ReplayOptions(path="run", exclude="/pose"))
    assert excluded.topics == ["/chatter"] and excluded.latched == []
    with pytest.raises(ReplayError, match="nothing to replay"):
        plan_replay(source, ReplayOptions(path="run", exclude=".*"))


def test_wrong_paths_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(ReplayError, match="does not exist"):
        open_recording(str(tmp_path / "missing"))
    text = tmp_path / "notes.mcap"
    text.write_text("hello, not a bag")
    with pytest.raises(ReplayError, match="is not an MCAP file"):
        open_recording(str(text))
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ReplayError, match=r"not a recording: .*metadata\.yaml not found, and "
                                          r"no \.mcap file"):
        open_recording(str(empty))


def test_malformed_metadata_falls_back_to_the_mcap_summary(tmp_path: Path) -> None:
    _two_topic_bag(tmp_path / "run")
    (tmp_path / "run" / "metadata.yaml").write_text("rosbag2_bagfile_information: [oops")
    source = open_recording(str(tmp_path / "run"))
    assert "not valid YAML" in source.warning and "MCAP summary" in source.warning
    assert source.topics["/pose"].latched  # the QoS comes from the channel metadata
    assert source.topics["/chatter"].message_count == 10
    (tmp_path / "run" / "metadata.yaml").write_text("just: text\n")
    assert "not a rosbag2 metadata file" in open_recording(str(tmp_path / "run")).warning
    (tmp_path / "run" / "metadata.yaml").unlink()
    assert "not found" in open_recording(str(tmp_path / "run")).warning


def test_metadata_naming_a_missing_file_is_an_error(tmp_path: Path) -> None:
    mcap_file = _two_topic_bag(tmp_path / "run")
    mcap_file.rename(tmp_path / "run" / "elsewhere.mcap")
    with pytest.raises(ReplayError, match="does not exist"):
        open_recording(str(tmp_path / "run"))


def test_truncated_recording_is_refused_with_the_repair_command(tmp_path: Path) -> None:
    mcap_file = _two_topic_bag(tmp_path / "killed", chunk_size=64)
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) * 6 // 10])  # killed: no summary, a cut chunk
    with pytest.raises(ReplayError, match=r"no summary section .*`hilare bag reindex .*killed`"):
        open_recording(str(tmp_path / "killed"))


def test_cli_errors_are_one_line_and_exit_2(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    _two_topic_bag(tmp_path / "run")
    bag = str(tmp_path / "run")
    cases = [
        ([str(tmp_path / "missing")], "does not exist"),
        ([bag, "--rate", "0"], "--rate must be > 0"),
        ([bag, "--rate", "-2"], "--rate must be > 0"),
        ([bag, "--topics", "/nope"], "unknown topic /nope"),
        ([bag, "--remap", "/chatter=/x"], "bad remap"),
        ([bag, "--remap", "/nothing:=/x"], "cannot remap /nothing"),
        ([bag, "--exclude", "[a-"], "bad --exclude regular expression"),
        ([bag, "--start-offset", "60"], "past the end"),
    ]
    for argv, message in cases:
        assert main(["replay", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err, (argv, err)
        assert "Traceback" not in err and err.count("\n") == 1
    mcap_file = tmp_path / "run" / "run_0.mcap"
    mcap_file.write_bytes(mcap_file.read_bytes()[:200])
    assert main(["replay", bag]) == 2
    assert "hilare bag reindex" in capsys.readouterr().err


# -- keyboard -------------------------------------------------------------------------------

def _wait_until(predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
    """Poll ``predicate`` until it holds or ``timeout`` passes (a wait, not a fixed sleep)."""
    deadline = time.monotonic() + timeout
    pause = threading.Event()
    while not predicate():
        if time.monotonic() > deadline:
            return False
        pause.wait(0.002)
    return True


def test_keyboard_controls_on_a_terminal() -> None:
    import termios

    from hilare.recording.replay import RATE_STEP, KeyboardControls

    master, slave = os.openpty()
    with os.fdopen(slave, "r") as terminal:
        before = termios.tcgetattr(terminal.fileno())
        sink = Sink()
        messages = _messages(3, 3_600_000 * MS)  # an hour apart: only keys move the replay
        playback = Playback(lambda: iter(messages), sink, PlaybackClock(T0_NS, paused=True),
                            T0_NS)
        playback.start()
        assert playback.started.wait(10.0)
        keys = KeyboardControls(playback, terminal)
        try:
            assert termios.tcgetattr(terminal.fileno()) != before  # cbreak while playing
            os.write(master, b"s")
            assert sink.wait_count(1) and sink.got == messages[:1]
            os.write(master, b"\x1b[C")  # → steps too
            assert sink.wait_count(2) and sink.got == messages[:2]
            os.write(master, b"\x1b[A")  # ↑
            assert _wait_until(lambda: playback.clock.rate == pytest.approx(RATE_STEP))
            os.write(master, b"\x1b[B")  # ↓
            assert _wait_until(lambda: playback.clock.rate == pytest.approx(1.0))
            os.write(master, b" ")
            assert _wait_until(lambda: not playback.clock.paused)
            os.write(master, b"q")
            assert playback.finished.wait(10.0)
            assert sink.got == messages[:2]  # quit before the hour-late third message
        finally:
            keys.close()
        try:
            assert termios.tcgetattr(terminal.fileno()) == before  # terminal restored
        finally:
            os.close(master)


# -- more recordings: several files, damage, unimportable types ------------------------------

def test_several_mcap_files_play_merged_in_log_time_order(tmp_path: Path) -> None:
    topic = [SyntheticTopic("/chatter", STRING, [offer()])]
    write_bag(tmp_path / "a", topic, [("/chatter", T0_NS + t * MS, f"a{t}".encode())
                                      for t in (0, 20, 40)])
    write_bag(tmp_path / "b", topic, [("/chatter", T0_NS + t * MS, f"b{t}".encode())
                                      for t in (10, 30, 50)])
    joined = tmp_path / "joined"
    joined.mkdir()
    for name in ("a", "b"):
        (tmp_path / name / f"{name}_0.mcap").rename(joined / f"{name}_0.mcap")
    source = open_recording(str(joined))  # no metadata.yaml: both files' summaries
    assert len(source.files) == 2 and "not found" in source.warning
    assert source.topics["/chatter"].message_count == 6
    assert [m.data for m in source.messages(["/chatter"])] == [
        b"a0", b"b10", b"a20", b"b30", b"a40", b"b50"]


def test_a_damaged_chunk_is_a_clear_error_while_reading(tmp_path: Path) -> None:
    topics = [SyntheticTopic("/chatter", STRING, [offer()])]
    payload = bytes(range(256)) * 4
    mcap_file = write_bag(tmp_path / "run", topics, [("/chatter", T0_NS + i * MS, payload)
                                                      for i in range(40)], chunk_size=2048)
    data = bytearray(mcap_file.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # the summary at the end stays intact
    mcap_file.write_bytes(bytes(data))
    source = open_recording(str(tmp_path / "run"))
    with pytest.raises(ReplayError, match=r"is damaged .*hilare bag reindex"):
        list(source.messages(["/chatter"]))


def test_publisher_specs_skip_or_refuse_unimportable_types(tmp_path: Path) -> None:
    from hilare.recording.replay import publisher_specs

    topics = [SyntheticTopic("/chatter", STRING, [offer()]),
              SyntheticTopic("/alien", "alien_msgs/msg/Thing", [offer()],
                             definition="int32 x\n")]
    write_bag(tmp_path / "run", topics, [("/chatter", T0_NS, b"x"), ("/alien", T0_NS, b"y")])
    source = open_recording(str(tmp_path / "run"))
    options = ReplayOptions(path="run")
    specs = publisher_specs(source, plan_replay(source, options), options)
    assert [s.topic for s in specs] == ["/chatter"]
    assert "skipped (type not importable): /alien" in specs[0].warning
    only_alien = ReplayOptions(path="run", topics=["/alien"])
    with pytest.raises(ReplayError, match="cannot replay /alien"):
        publisher_specs(source, plan_replay(source, only_alien), only_alien)
    no_chatter = ReplayOptions(path="run", exclude="/chatter")
    with pytest.raises(ReplayError, match="no topic can be replayed"):
        publisher_specs(source, plan_replay(source, no_chatter), no_chatter)


def test_publisher_specs_restore_or_override_the_qos(tmp_path: Path) -> None:
    from hilare.recording.replay import publisher_specs

    _two_topic_bag(tmp_path / "run")
    source = open_recording(str(tmp_path / "run"))
    options = ReplayOptions(path="run", remaps={"/chatter": "/talk"})
    specs = {s.topic: s for s in publisher_specs(source, plan_replay(source, options),
                                                 options)}
    assert specs["/pose"].qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert specs["/chatter"].qos.durability == DurabilityPolicy.VOLATILE
    assert specs["/chatter"].output == "/talk"
    overrides = tmp_path / "qos.yaml"
    overrides.write_text("/talk: {reliability: best_effort, depth: 7}\n")
    options.qos_overrides_path = str(overrides)
    specs = {s.topic: s for s in publisher_specs(source, plan_replay(source, options),
                                                 options)}
    assert specs["/chatter"].qos.reliability == ReliabilityPolicy.BEST_EFFORT
    assert specs["/chatter"].qos.depth == 7
    overrides.write_text("/elsewhere: {reliability: best_effort}\n")
    with pytest.raises(ReplayError, match="QoS overrides for /elsewhere"):
        publisher_specs(source, plan_replay(source, options), options)


def test_progress_line_in_place_on_a_terminal_and_sparse_on_a_pipe() -> None:
    from hilare.recording.replay import PIPE_PROGRESS_EVERY, ProgressLine

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    playing = PlaybackStatus(0, 1_000 * MS, False, 1.0, 3, 0, False)
    terminal = Terminal()
    line = ProgressLine(terminal, 2_000 * MS, loop=False)
    line.update(playing)
    line.update(PlaybackStatus(0, 2_000 * MS, False, 1.0, 5, 1, True), final=True)
    assert terminal.getvalue() == ("\r[PLAYING] 1.000/2.000 s  rate 1  3 msgs"
                                   "\r[DONE] 2.000/2.000 s  rate 1  5 msgs   \n")
    pipe = io.StringIO()
    line = ProgressLine(pipe, 2_000 * MS, loop=False)
    for _ in range(2 * PIPE_PROGRESS_EVERY):
        line.update(playing)
    # the first update (a state change) and every PIPE_PROGRESS_EVERY-th one
    assert pipe.getvalue().count("\n") == 3
    assert "\r" not in pipe.getvalue()


def test_messages_are_streamed_not_loaded_whole(tmp_path: Path) -> None:
    import tracemalloc

    n, size = 4000, 2048
    blob = os.urandom(size)
    write_bag(tmp_path / "big", [SyntheticTopic("/chatter", STRING, [offer()])],
              [("/chatter", T0_NS + i * MS, blob) for i in range(n)], chunk_size=256 * 1024)
    source = open_recording(str(tmp_path / "big"))
    tracemalloc.start()
    try:
        count = sum(1 for _ in source.messages(["/chatter"]))
        _current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert count == n
    assert peak < (n * size) // 4  # about one chunk at a time, not the 8 MB of messages
