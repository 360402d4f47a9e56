"""Replay on a live ROS graph (ARCHITECTURE §7): record → replay → record again, QoS
restoration, timing, window and topic options, controls, ``/clock``, the command.

In process on private contexts (``hilare.testing.RosHarness``), each test on its own
ROS_DOMAIN_ID (``fresh_domain_id``); waits are conditions with timeouts, never fixed sleeps.
Timing tolerances are generous (CI machines are noisy): they check the scheduling, the
precise numbers come from ``scripts/bench_replay.py``.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from std_srvs.srv import Trigger

from hilare.genom.poster import POSTER_QOS, STREAM_QOS, PosterWriter
from hilare.recording.bag_source import open_recording
from hilare.recording.recorder import Recorder
from hilare.recording.replay import PlayerNode
from hilare.recording.replay_options import ReplayOptions
from hilare.recording.synthetic_bag import T0_NS, SyntheticTopic, offer, write_bag
from hilare.testing import RosHarness, fresh_domain_id
from hilare_msgs.msg import RobotPosition, Segment2D, Segments

MS = 1_000_000
POSE, SCAN, SEGMENTS, CHATTER = "/rt/pose", "/rt/scan", "/rt/segments", "/rt/chatter"
VOLATILE_QOS = QoSProfile(depth=100)


@pytest.fixture
def harness() -> Iterator[RosHarness]:
    h = RosHarness(domain_id=fresh_domain_id())
    try:
        yield h
    finally:
        h.close()


class Inbox:
    """A subscription that keeps what it receives with its arrival time."""

    def __init__(self, node: Node, msg_type: Any, topic: str, qos: QoSProfile) -> None:
        self.messages: list[Any] = []
        self.arrivals: list[int] = []
        self.subscription = node.create_subscription(msg_type, topic, self._on_message, qos)

    def _on_message(self, msg: Any) -> None:
        self.arrivals.append(time.monotonic_ns())
        self.messages.append(msg)


def _player(harness: RosHarness, path: Path, **options: Any) -> PlayerNode:
    options.setdefault("quiet", True)
    node = PlayerNode(open_recording(str(path)), ReplayOptions(path=str(path), **options),
                      context=harness.context)
    harness.add(node)
    return node


def _trigger(harness: RosHarness, client_node: Node, name: str) -> Trigger.Response:
    client = client_node.create_client(Trigger, f"/hilare_player/{name}")
    harness.wait(client.service_is_ready, what=f"service {name}")
    response = harness.result(client.call_async(Trigger.Request()), what=f"{name} reply")
    client_node.destroy_client(client)
    return response


def _chatter_bag(directory: Path, times_ms: list[int], pose_ms: list[int] | None = None
                 ) -> Path:
    topics = [SyntheticTopic(CHATTER, "std_msgs/msg/String", [offer()]),
              SyntheticTopic(POSE, "hilare_msgs/msg/RobotPosition", [offer("transient_local")])]
    messages = [(CHATTER, T0_NS + t * MS, serialize_message(String(data=f"c{i}")))
                for i, t in enumerate(times_ms)]
    messages += [(POSE, T0_NS + t * MS, serialize_message(RobotPosition(x=float(i))))
                 for i, t in enumerate(pose_ms or [])]
    messages.sort(key=lambda m: m[1])
    write_bag(directory, topics, messages)
    return directory


def _bag_messages(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    got: dict[str, list[tuple[int, bytes]]] = {}
    mcap_file = next(p for p in path.iterdir() if p.suffix == ".mcap")
    with open(mcap_file, "rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages():
            got.setdefault(channel.topic, []).append((message.log_time, message.data))
    return got


# -- round trip -----------------------------------------------------------------------------

def _record_live_system(harness: RosHarness, bag: Path, n: int) -> None:
    """Latched poster (written before and during the recording), two volatile streams (a
    sensor_msgs and a hilare_msgs type), one message each every 20 ms."""
    live = harness.node("rt_live")
    poster = PosterWriter(live, POSE, RobotPosition)
    poster.write(RobotPosition(x=1.0, y=2.0, theta=0.5))  # before the recorder exists
    scan_pub = live.create_publisher(LaserScan, SCAN, STREAM_QOS)
    seg_pub = live.create_publisher(Segments, SEGMENTS, STREAM_QOS)
    recorder = Recorder(harness.node("rt_recorder"), str(bag), topics=[POSE, SCAN, SEGMENTS],
                        discovery_period=0.05)
    harness.wait(lambda: len(recorder.topics) == 3, what="the recorder to subscribe")
    harness.wait(lambda: scan_pub.get_subscription_count() >= 1
                 and seg_pub.get_subscription_count() >= 1, what="streams matched")
    harness.wait(lambda: recorder.topics[POSE].count == 1, what="the latched pose")
    sent = {"i": 0}

    def publish_step() -> None:
        i = sent["i"]
        if i >= n:
            return
        scan = LaserScan(angle_min=-1.0, angle_max=1.0, ranges=[float(i), 2.5])
        scan.header.stamp.sec, scan.header.frame_id = 100 + i, "laser"
        scan_pub.publish(scan)
        seg = Segments(segments=[Segment2D(x1=float(i), y1=0.0, x2=1.0, y2=float(-i))])
        seg.header.stamp.sec = 100 + i
        seg_pub.publish(seg)
        if i == n // 2:
            poster.write(RobotPosition(x=3.0, y=4.0, theta=-0.5))
        sent["i"] = i + 1

    timer = live.create_timer(0.02, publish_step)
    harness.wait(lambda: recorder.topics[SCAN].count == n and recorder.topics[SEGMENTS].count
                 == n and recorder.topics[POSE].count == 2, what="every live message")
    live.destroy_timer(timer)
    recorder.close()


def test_record_replay_record_round_trip(tmp_path: Path) -> None:
    n = 25
    first, second = tmp_path / "first", tmp_path / "second"
    live = RosHarness(domain_id=fresh_domain_id())
    try:
        _record_live_system(live, first, n)
    finally:
        live.close()

    replay = RosHarness(domain_id=fresh_domain_id())  # nothing of the live system here
    try:
        player = _player(replay, first, start_paused=True)
        recorder = Recorder(replay.node("rt_recorder2"), str(second),
                            topics=[POSE, SCAN, SEGMENTS], discovery_period=0.05)
        replay.wait(lambda: len(recorder.topics) == 3, what="the recorder to subscribe")
        replay.wait(lambda: all(p.get_subscription_count() >= 1
                                for p in player.topic_publishers.values()), what="matching")
        player.start()
        assert _trigger(replay, replay.node("rt_client"), "resume").success
        replay.wait(lambda: player.finished, timeout=30.0, what="the end of the replay")
        replay.wait(lambda: recorder.message_count == 2 * n + 2, what="every replayed message")
        recorder.close()
        assert not player.playback.error
    finally:
        replay.close()

    before, after = _bag_messages(first), _bag_messages(second)
    assert set(before) == set(after) == {POSE, SCAN, SEGMENTS}
    for topic in before:
        # same bytes, same order, nothing lost
        assert [d for _t, d in after[topic]] == [d for _t, d in before[topic]], topic
    poses = [deserialize_message(d, RobotPosition) for _t, d in after[POSE]]
    assert [(p.x, p.y) for p in poses] == [(1.0, 2.0), (3.0, 4.0)]
    scans = [deserialize_message(d, LaserScan) for _t, d in after[SCAN]]
    assert [s.header.stamp.sec for s in scans] == list(range(100, 100 + n))
    # log times: the recorded ones shifted by the replay offset (tolerance for CI jitter)
    pairs = [(t1, t2) for topic in (SCAN, SEGMENTS)
             for (t1, _), (t2, _) in zip(before[topic], after[topic], strict=True)]
    offsets = [t2 - t1 for t1, t2 in pairs]
    median = statistics.median(offsets)
    deviations = [abs(o - median) for o in offsets]
    assert statistics.median(deviations) < 20 * MS
    assert max(deviations) < 250 * MS  # a replay in one burst would be 480 ms off
    # the second recording saw the same QoS as the first: the poster latched, streams not
    info = {t.name: t for t in open_recording(str(second)).topics.values()}
    assert info[POSE].latched and not info[SCAN].latched and not info[SEGMENTS].latched


# -- QoS restoration ------------------------------------------------------------------------

def test_latched_poster_reaches_a_late_joiner_and_streams_stay_volatile(
        harness: RosHarness, tmp_path: Path) -> None:
    bag = _chatter_bag(tmp_path / "bag", [100, 120, 140], pose_ms=[0])
    player = _player(harness, bag, rate=4.0)
    player.start()
    harness.wait(lambda: player.finished, what="the end of the replay")
    assert player.playback.published == 4
    # after the replay ended, a late reader of the poster still gets the value
    probe = harness.node("late_joiner")
    late = Inbox(probe, RobotPosition, POSE, POSTER_QOS)
    harness.wait(lambda: len(late.messages) == 1, what="the latched pose")
    assert late.messages[0].x == 0.0
    offers = {topic: probe.get_publishers_info_by_topic(topic)[0].qos_profile
              for topic in (POSE, CHATTER)}
    assert offers[POSE].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offers[POSE].reliability == ReliabilityPolicy.RELIABLE
    assert offers[CHATTER].durability == DurabilityPolicy.VOLATILE
    assert offers[CHATTER].reliability == ReliabilityPolicy.RELIABLE


# -- timing ---------------------------------------------------------------------------------

TIMING_GAPS_MS = [20, 35, 20, 50, 25, 40] * 5


def _timed_replay(harness: RosHarness, tmp_path: Path, rate: float
                  ) -> tuple[PlayerNode, Inbox, list[int]]:
    """Replay chatter recorded at :data:`TIMING_GAPS_MS` intervals; returns the player, what
    the probe received (with arrival times) and the recorded times [ms]."""
    times_ms = [sum(TIMING_GAPS_MS[:i]) for i in range(len(TIMING_GAPS_MS) + 1)]
    bag = _chatter_bag(tmp_path / "bag", times_ms)
    player = _player(harness, bag, rate=rate, start_paused=True)
    inbox = Inbox(harness.node("timing_probe"), String, CHATTER, VOLATILE_QOS)
    harness.wait(lambda: player.topic_publishers[CHATTER].get_subscription_count() >= 1,
                 what="matching")
    player.start()
    player.playback.resume()
    harness.wait(lambda: len(inbox.messages) == len(times_ms), what="every message")
    assert [m.data for m in inbox.messages] == [f"c{i}" for i in range(len(times_ms))]
    return player, inbox, times_ms


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_intervals_follow_the_recording_scaled_by_rate(harness: RosHarness, tmp_path: Path,
                                                       rate: float) -> None:
    player, inbox, times_ms = _timed_replay(harness, tmp_path, rate)
    # Each message against the player's own schedule (anchored at resume, never at the
    # previous message). A loaded machine can only make a message late, never early, so the
    # bounds below hold under CI load; the timing error itself is measured by
    # scripts/bench_replay.py (BENCHMARKS §9) and by the strict variant under make scenarios.
    deadlines = [player.playback.clock.wall_deadline(T0_NS + t * MS) for t in times_ms]
    assert None not in deadlines
    lateness_ms = [(arrival - deadline) / MS
                   for arrival, deadline in zip(inbox.arrivals, deadlines, strict=True)]
    assert min(lateness_ms) > -0.5, lateness_ms  # nothing is published ahead of its time
    span_ms, recorded_span_ms = (inbox.arrivals[-1] - inbox.arrivals[0]) / MS, times_ms[-1]
    # the schedule itself runs at the asked rate (checked against the recording, not the clock)
    assert span_ms > recorded_span_ms / rate - max(lateness_ms), (span_ms, lateness_ms)
    # rate 2 plays in half the time: far from the span at rate 1 even with 275 ms of stalls
    assert span_ms < 1.5 * recorded_span_ms / rate, (span_ms, lateness_ms)


@pytest.mark.scenario
@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_intervals_match_the_recording_within_10_ms_on_a_quiet_machine(
        harness: RosHarness, tmp_path: Path, rate: float) -> None:
    _player_node, inbox, _times = _timed_replay(harness, tmp_path, rate)
    got = [(b - a) / MS for a, b in zip(inbox.arrivals, inbox.arrivals[1:], strict=False)]
    errors = [abs(g - w / rate) for g, w in zip(got, TIMING_GAPS_MS, strict=True)]
    assert statistics.median(errors) < 10.0, errors


# -- window and topic options ---------------------------------------------------------------

def test_start_offset_duration_include_and_remap(harness: RosHarness, tmp_path: Path) -> None:
    bag = _chatter_bag(tmp_path / "bag", [i * 50 for i in range(20)], pose_ms=[0, 600])
    player = _player(harness, bag, start_offset=0.2, duration=0.3, rate=2.0,
                     topics=[CHATTER, POSE], remaps={CHATTER: "/replayed/chatter"},
                     start_paused=True)
    probe = harness.node("window_probe")
    chatter = Inbox(probe, String, "/replayed/chatter", VOLATILE_QOS)
    poses = Inbox(probe, RobotPosition, POSE, POSTER_QOS)
    harness.wait(lambda: player.topic_publishers[CHATTER].get_subscription_count() >= 1,
                 what="matching")
    player.start()
    player.playback.resume()
    harness.wait(lambda: player.finished, what="the end of the replay")
    harness.wait(lambda: len(chatter.messages) == 7 and len(poses.messages) == 1,
                 what="the window")
    # [0.2, 0.5] s: c4 (200 ms) .. c10 (500 ms); the pose written at 0 s is replayed at start
    assert [m.data for m in chatter.messages] == [f"c{i}" for i in range(4, 11)]
    assert poses.messages[0].x == 0.0
    assert probe.count_publishers(CHATTER) == 0  # remapped away
    assert player.playback.published == 8


def test_exclude_leaves_the_other_topics_whole(harness: RosHarness, tmp_path: Path) -> None:
    bag = _chatter_bag(tmp_path / "bag", [0, 10, 20], pose_ms=[5])
    player = _player(harness, bag, exclude="/rt/ch.*", rate=5.0)
    probe = harness.node("exclude_probe")
    poses = Inbox(probe, RobotPosition, POSE, POSTER_QOS)
    assert set(player.topic_publishers) == {POSE}
    player.start()
    harness.wait(lambda: player.finished and len(poses.messages) == 1, what="the pose")
    assert probe.count_publishers(CHATTER) == 0
    assert player.playback.published == 1


# -- controls -------------------------------------------------------------------------------

def test_pause_play_next_resume_and_rate_services(harness: RosHarness, tmp_path: Path) -> None:
    times_ms = [i * 10 for i in range(20)]
    bag = _chatter_bag(tmp_path / "bag", times_ms)
    player = _player(harness, bag, start_paused=True)
    client = harness.node("control_client")
    inbox = Inbox(client, String, CHATTER, VOLATILE_QOS)
    harness.wait(lambda: player.topic_publishers[CHATTER].get_subscription_count() >= 1,
                 what="matching")
    player.start()
    assert _trigger(harness, client, "is_paused").success
    for k in (1, 2, 3):
        reply = _trigger(harness, client, "play_next")
        assert reply.success, reply.message
        harness.wait(lambda k=k: len(inbox.messages) >= k, what=f"message {k}")
        # one message per step, and recorded time moved to it exactly
        assert [m.data for m in inbox.messages] == [f"c{i}" for i in range(k)]
        assert player.playback.clock.now() == T0_NS + times_ms[k - 1] * MS

    params = client.create_client(SetParameters, "/hilare_player/set_parameters")
    harness.wait(params.service_is_ready, what="parameter service")
    bad = harness.result(params.call_async(SetParameters.Request(
        parameters=[Parameter("rate", value=-1.0).to_parameter_msg()])))
    assert not bad.results[0].successful and "rate must be > 0" in bad.results[0].reason
    good = harness.result(params.call_async(SetParameters.Request(
        parameters=[Parameter("rate", value=4.0).to_parameter_msg()])))
    assert good.results[0].successful and player.playback.clock.rate == 4.0

    assert _trigger(harness, client, "toggle_paused").message == "playing"
    reply = _trigger(harness, client, "play_next")
    assert not reply.success and "not paused" in reply.message
    harness.wait(lambda: player.finished, what="the end of the replay")
    harness.wait(lambda: len(inbox.messages) == 20, what="the rest")
    assert [m.data for m in inbox.messages] == [f"c{i}" for i in range(20)]
    assert _trigger(harness, client, "pause").success
    assert not _trigger(harness, client, "play_next").success  # nothing left


def test_clock_drives_a_sim_time_node_on_the_recorded_timeline(harness: RosHarness,
                                                               tmp_path: Path) -> None:
    bag = _chatter_bag(tmp_path / "bag", [0, 400, 800])
    player = _player(harness, bag, clock_hz=100.0)
    sim_node = harness.node("sim_time_reader",
                            parameter_overrides=[Parameter("use_sim_time", value=True)])
    assert sim_node.get_clock().now().nanoseconds < T0_NS  # no /clock yet
    harness.wait(lambda: sim_node.get_clock().now().nanoseconds == T0_NS,
                 what="/clock held at the start before playing")
    player.start()
    harness.wait(lambda: sim_node.get_clock().now().nanoseconds >= T0_NS + 300 * MS,
                 what="sim time to follow the replay")
    harness.wait(lambda: player.finished, what="the end of the replay")
    harness.wait(lambda: sim_node.get_clock().now().nanoseconds == T0_NS + 800 * MS,
                 what="/clock held at the end of the recording")


# -- the command ----------------------------------------------------------------------------

def test_command_replays_with_controls_and_falls_back_on_bad_metadata(
        harness: RosHarness, tmp_path: Path) -> None:
    bag = _chatter_bag(tmp_path / "bag", [0, 20, 40, 60, 80], pose_ms=[10])
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [broken")
    domain = harness.context.get_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    process = subprocess.Popen(
        [sys.executable, "-m", "hilare.cli", "replay", str(bag), "--start-paused",
         "--remap", f"{CHATTER}:=/cli/chatter", "--rate", "2"],
        env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        probe = harness.node("cli_probe")
        inbox = Inbox(probe, String, "/cli/chatter", VOLATILE_QOS)
        poses = Inbox(probe, RobotPosition, POSE, POSTER_QOS)
        harness.wait(lambda: probe.count_publishers("/cli/chatter") >= 1
                     and inbox.subscription.get_publisher_count() >= 1, timeout=30.0,
                     what="the command's publisher")
        assert _trigger(harness, probe, "resume").success
        harness.wait(lambda: len(inbox.messages) == 5 and len(poses.messages) == 1,
                     timeout=30.0, what="the replayed messages")
        _out, err = process.communicate(timeout=30.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, err
    assert [m.data for m in inbox.messages] == [f"c{i}" for i in range(5)]
    assert "warning:" in err and "MCAP summary" in err
    assert "[DONE]" in err and "6 msgs" in err and "Traceback" not in err


def test_command_stops_with_exit_1_on_a_damaged_chunk(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    from hilare.cli import main

    topics = [SyntheticTopic(CHATTER, "std_msgs/msg/String", [offer()])]
    messages = [(CHATTER, T0_NS + i * MS, serialize_message(String(data="x" * 500)))
                for i in range(40)]
    mcap_file = write_bag(tmp_path / "run", topics, messages, chunk_size=2048)
    data = bytearray(mcap_file.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)
    mcap_file.write_bytes(bytes(data))
    assert main(["replay", str(tmp_path / "run"), "--quiet", "--rate", "20"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "is damaged" in err and "Traceback" not in err
