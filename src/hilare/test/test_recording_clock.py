"""The recorder's cheap write path: the clock reader, the draining callback, and the check of
the offers that replaces the QoS event handlers.

In process on a private context (``hilare.testing.RosHarness``); waits are conditions with
timeouts, never fixed sleeps.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rclpy.clock import Clock, ROSClock
from rclpy.clock_type import ClockType
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rclpy.time import Time
from std_msgs.msg import String

from hilare.recording.recorder import READER_DEPTH, Recorder, clock_reader
from hilare.testing import RosHarness

TOPIC = "/test_rec_clock/chatter"
BURST = READER_DEPTH // 2  # all of it fits in the recorder's reader queue
TOLERANCE_NS = 50_000_000


@pytest.fixture
def harness() -> Iterator[RosHarness]:
    h = RosHarness()
    try:
        yield h
    finally:
        h.close()


def test_clock_reader_follows_the_ros_time_override() -> None:
    clock = ROSClock()
    read = clock_reader(clock)
    assert abs(read() - time.time_ns()) < TOLERANCE_NS
    assert abs(read() - clock.now().nanoseconds) < TOLERANCE_NS
    clock._set_ros_time_is_active(True)
    clock.set_ros_time_override(Time(seconds=42, clock_type=ClockType.ROS_TIME))
    assert read() == 42_000_000_000 == clock.now().nanoseconds
    clock._set_ros_time_is_active(False)
    assert abs(read() - time.time_ns()) < TOLERANCE_NS


@pytest.mark.parametrize("kind", [ClockType.SYSTEM_TIME, ClockType.STEADY_TIME])
def test_clock_reader_of_system_and_steady_clocks(kind: ClockType) -> None:
    clock = Clock(clock_type=kind)
    assert abs(clock_reader(clock)() - clock.now().nanoseconds) < TOLERANCE_NS


def test_burst_is_drained_in_order_with_sim_time(harness: RosHarness, tmp_path: Path) -> None:
    pub_node = harness.node("rec_clock_pub")
    pub = pub_node.create_publisher(String, TOPIC, QoSProfile(depth=BURST))
    rec_node = harness.node("rec_clock_recorder")
    clock = rec_node.get_clock()
    assert isinstance(clock, ROSClock)
    clock._set_ros_time_is_active(True)
    clock.set_ros_time_override(Time(seconds=7, clock_type=ClockType.ROS_TIME))
    recorder = Recorder(rec_node, str(tmp_path / "bag"), topics=[TOPIC], discovery_period=0.05)
    harness.wait(lambda: TOPIC in recorder.topics, what="the recorder to subscribe")
    harness.wait(lambda: pub.get_subscription_count() >= 1, what="match")
    sent = [String(data=f"m{i}") for i in range(BURST)]
    for msg in sent:
        pub.publish(msg)
    harness.wait(lambda: recorder.topics[TOPIC].count == BURST, what="the whole burst")
    recorder.close()
    with open(next((tmp_path / "bag").glob("*.mcap")), "rb") as stream:
        messages = [m for _, _, m in make_reader(stream).iter_messages(log_time_order=False)]
    assert [m.data for m in messages] == [bytes(serialize_message(m)) for m in sent]
    assert [m.sequence for m in messages] == list(range(BURST))
    assert {m.log_time for m in messages} == {7_000_000_000}


def test_publisher_the_recording_cannot_receive_is_reported(harness: RosHarness,
                                                            tmp_path: Path) -> None:
    from rclpy.qos import ReliabilityPolicy

    pub_node = harness.node("rec_clock_pub2")
    pub_node.create_publisher(String, TOPIC, QoSProfile(depth=10))
    recorder = Recorder(harness.node("rec_clock_recorder2"), str(tmp_path / "bag"),
                        topics=[TOPIC], discovery_period=0.05)
    harness.wait(lambda: TOPIC in recorder.topics, what="the recorder to subscribe")
    assert recorder.incompatible == {}
    pub_node.create_publisher(String, TOPIC, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    harness.wait(lambda: TOPIC in recorder.incompatible, what="the best-effort publisher")
    assert "best_effort" in recorder.incompatible[TOPIC][0]
    recorder.close()
