"""The stepped replay: recorded time driven by the replay, timers before an instant's messages,
the simulator's streams before its timers, the same run every time."""

from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from hilare.recording.bag_source import open_recording
from hilare.recording.replay_options import ReplayOptions
from hilare.recording.stepped import SteppedReplay, stepping_harness
from hilare.recording.synthetic_bag import SyntheticTopic, offer, write_bag
from hilare.testing import fresh_domain_id

MS = 1_000_000
EARLY, LATE = "/st/early", "/st/late"


def _bag(tmp_path: Path) -> Path:
    topics = [SyntheticTopic(EARLY, "std_msgs/msg/String", [offer()]),
              SyntheticTopic(LATE, "std_msgs/msg/String", [offer()])]
    messages = []
    for k in range(1, 11):  # one of each every 20 ms, from 20 to 200 ms
        t = 20 * k * MS
        messages.append((EARLY, t, serialize_message(String(data=f"e{k}"))))
        messages.append((LATE, t, serialize_message(String(data=f"l{k}"))))
    return write_bag(tmp_path / "bag", topics, messages).parent


def _replay(bag: Path, early: bool) -> list[tuple[int, str]]:
    """What a node with a 50 ms timer sees: (time ns, event) in order."""
    harness = stepping_harness(domain_id=fresh_domain_id())
    try:
        replay = SteppedReplay(harness, open_recording(str(bag)),
                               ReplayOptions(path=str(bag), quiet=True), step_ns=10 * MS,
                               early_topics=[EARLY] if early else [], start_ns=0)
        node = harness.node("observer")
        replay.drive_clock(node.get_clock())
        events: list[tuple[int, str]] = []

        def now() -> int:
            return node.get_clock().now().nanoseconds
        node.create_timer(0.05, lambda: events.append((now(), "tick")))
        for topic in (EARLY, LATE):
            node.create_subscription(String, topic, lambda m: events.append((now(), m.data)),
                                     QoSProfile(depth=100))
        assert replay.run() == 20 and replay.finished and not replay.unmatched
        return events
    finally:
        harness.close()


def test_messages_arrive_at_their_log_time_after_the_timers_of_that_instant(
        tmp_path: Path) -> None:
    events = _replay(_bag(tmp_path), early=False)
    received = [(t, e) for t, e in events if e != "tick"]
    assert [e for _, e in received] == [f"{p}{k}" for k in range(1, 11) for p in "el"]
    assert [t for t, _ in received] == [20 * k * MS for k in range(1, 11) for _ in "el"]
    ticks = [t for t, e in events if e == "tick"]
    assert ticks and all(t % (50 * MS) == ticks[0] % (50 * MS) for t in ticks)
    for tick in ticks:  # at an instant with messages, the tick comes first
        at = [e for t, e in events if t == tick]
        assert at[0] == "tick", at


def _latest_seen_by_ticks(bag: Path, early: bool) -> dict[int, str]:
    """A reader node (first in the executor) keeps the latest early-topic message; a ticker
    node's 50 ms timer records what the reader holds when it fires."""
    harness = stepping_harness(domain_id=fresh_domain_id())
    try:
        replay = SteppedReplay(harness, open_recording(str(bag)),
                               ReplayOptions(path=str(bag), topics=[EARLY], quiet=True),
                               early_topics=[EARLY] if early else [], start_ns=0)
        reader, ticker = harness.node("reader"), harness.node("ticker")
        for node in (reader, ticker):
            replay.drive_clock(node.get_clock())
        latest = {"value": ""}
        reader.create_subscription(String, EARLY, lambda m: latest.update(value=m.data),
                                   QoSProfile(depth=100))
        seen: dict[int, str] = {}
        ticker.create_timer(0.05, lambda: seen.update(
            {ticker.get_clock().now().nanoseconds: latest["value"]}))
        replay.run()
        return seen
    finally:
        harness.close()


def test_early_topics_reach_readers_in_the_same_pass_as_the_instants_timers(
        tmp_path: Path) -> None:
    """As the simulator's streams do: published when the step starts, they are taken in the
    step's first pass, with the timers, so a callback can act on them before a later node's
    timer fires; a module's message of the same instant reaches its readers after."""
    bag = _bag(tmp_path)
    early, late = _latest_seen_by_ticks(bag, True), _latest_seen_by_ticks(bag, False)
    assert early.keys() == late.keys() and len(early) >= 3
    # the ticks fire at 60, 110 and 160 ms (clock attached at 0), the messages every 20 ms:
    # at 60 and 160 ms a tick shares its instant with a message
    shared = [t for t in early if t % (20 * MS) == 0]
    assert shared
    for t in shared:
        k = t // (20 * MS)
        assert early[t] == f"e{k}" and late[t] == f"e{k - 1}", (t, early[t], late[t])


def test_the_same_recording_gives_the_same_run(tmp_path: Path) -> None:
    bag = _bag(tmp_path)
    assert _replay(bag, early=True) == _replay(bag, early=True)


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    bag = _bag(tmp_path)
    harness = stepping_harness(domain_id=fresh_domain_id())
    try:
        source = open_recording(str(bag))
        options = ReplayOptions(path=str(bag), quiet=True)
        with pytest.raises(ValueError, match="step_ns"):
            SteppedReplay(harness, source, options, step_ns=0)
        with pytest.raises(ValueError, match="after the window"):
            SteppedReplay(harness, source, options, start_ns=30 * MS)
    finally:
        harness.close()
