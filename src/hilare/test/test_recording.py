"""Recording (ARCHITECTURE §7): ros2msg schemas, the MCAP recorder, metadata.yaml, ``info``.

In process on a private context (``hilare.testing.RosHarness``); waits are conditions with
timeouts, never fixed sleeps.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import LaserScan

from hilare.cli import main
from hilare.genom.poster import STREAM_QOS, PosterWriter
from hilare.recording.bag_info import BagInfoError, read_bag_info
from hilare.recording.recorder import Recorder, RecordingError
from hilare.recording.schema import SEPARATOR, dependencies, message_definition
from hilare.testing import RosHarness
from hilare_msgs.msg import RobotPosition, Segments

POSE_TOPIC = "/test_rec/pose"
SCAN_TOPIC = "/test_rec/scan"


# -- schema ---------------------------------------------------------------------------------

def test_laserscan_definition_has_header_and_time() -> None:
    text = message_definition("sensor_msgs/msg/LaserScan")
    assert text.startswith("# Single scan")
    assert "float32[] ranges" in text
    assert f"{SEPARATOR}\nMSG: std_msgs/Header\n" in text
    assert f"{SEPARATOR}\nMSG: builtin_interfaces/Time\n" in text
    assert text.count("MSG: ") == 2
    assert dependencies("sensor_msgs/msg/LaserScan") == [
        ("std_msgs", "Header"), ("builtin_interfaces", "Time")]


def test_hilare_msgs_definition_resolves_nested_and_same_package_types() -> None:
    deps = dependencies("hilare_msgs/msg/Segments")
    assert ("hilare_msgs", "Segment2D") in deps
    assert ("std_msgs", "Header") in deps and ("builtin_interfaces", "Time") in deps
    assert len(deps) == len(set(deps))
    text = message_definition("hilare_msgs/Segments")
    assert "MSG: hilare_msgs/Segment2D" in text


def test_unknown_type_is_a_schema_error() -> None:
    from hilare.recording.schema import SchemaError

    with pytest.raises(SchemaError):
        message_definition("no_such_pkg/msg/Nothing")
    with pytest.raises(SchemaError):
        message_definition("not a type")


# -- recorder -------------------------------------------------------------------------------

@pytest.fixture
def harness() -> Iterator[RosHarness]:
    h = RosHarness()
    try:
        yield h
    finally:
        h.close()


def _scan(i: int) -> LaserScan:
    msg = LaserScan()
    msg.header.frame_id = "laser"
    msg.header.stamp.sec = 100 + i
    msg.angle_min = -1.0
    msg.angle_max = 1.0
    msg.ranges = [float(i), float(i) + 0.5, 3.25]
    return msg


def _record_pose_and_scans(harness: RosHarness, bag: Path, n_scans: int,
                           compression: str = "zstd") -> tuple[RobotPosition, list[LaserScan]]:
    pub = harness.node("rec_test_pub")
    poster = PosterWriter(pub, POSE_TOPIC, RobotPosition)
    pose = RobotPosition(x=1.5, y=-2.0, theta=0.25)
    poster.write(pose)  # latched, before the recorder exists
    scan_pub = pub.create_publisher(LaserScan, SCAN_TOPIC, STREAM_QOS)
    rec_node = harness.node("rec_test_recorder")
    recorder = Recorder(rec_node, str(bag), topics=[POSE_TOPIC, SCAN_TOPIC],
                        compression=compression, discovery_period=0.05)
    harness.wait(lambda: POSE_TOPIC in recorder.topics and SCAN_TOPIC in recorder.topics,
                 what="the recorder to subscribe")
    harness.wait(lambda: scan_pub.get_subscription_count() >= 1, what="scan match")
    harness.wait(lambda: recorder.topics[POSE_TOPIC].count == 1, what="latched pose")
    scans = [_scan(i) for i in range(n_scans)]
    for msg in scans:
        scan_pub.publish(msg)
    harness.wait(lambda: recorder.topics[SCAN_TOPIC].count == n_scans, what="all scans")
    recorder.close()
    return pose, scans


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_record_latched_poster_and_stream(harness: RosHarness, tmp_path: Path,
                                          compression: str) -> None:
    bag = tmp_path / "run1"
    pose, scans = _record_pose_and_scans(harness, bag, 20, compression)
    assert sorted(os.listdir(bag)) == ["metadata.yaml", "run1_0.mcap"]

    with open(bag / "run1_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        got: dict[str, list[bytes]] = {POSE_TOPIC: [], SCAN_TOPIC: []}
        log_times = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert channel.message_encoding == "cdr"
            assert schema is not None and schema.encoding == "ros2msg"
            got[channel.topic].append(message.data)
            log_times.append(message.log_time)
            assert message.publish_time == message.log_time
            if channel.topic == SCAN_TOPIC:
                assert schema.name == "sensor_msgs/msg/LaserScan"
                assert b"MSG: std_msgs/Header" in schema.data
                assert b"MSG: builtin_interfaces/Time" in schema.data
                offers = yaml.safe_load(channel.metadata["offered_qos_profiles"])
                assert offers[0]["durability"] == "volatile"
                assert offers[0]["reliability"] == "reliable"
            else:
                assert schema.name == "hilare_msgs/msg/RobotPosition"
                offers = yaml.safe_load(channel.metadata["offered_qos_profiles"])
                assert offers[0]["durability"] == "transient_local"
                assert offers[0]["reliability"] == "reliable"
                assert isinstance(offers[0]["depth"], int)  # the graph does not carry depth
                assert set(offers[0]) >= {"history", "deadline", "lifespan", "liveliness",
                                          "liveliness_lease_duration",
                                          "avoid_ros_namespace_conventions"}
            assert "topic_type_hash" in channel.metadata
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
    assert log_times == sorted(log_times)
    assert len(got[POSE_TOPIC]) == 1
    assert deserialize_message(got[POSE_TOPIC][0], RobotPosition) == pose
    decoded = [deserialize_message(data, LaserScan) for data in got[SCAN_TOPIC]]
    assert [m.header.stamp.sec for m in decoded] == [m.header.stamp.sec for m in scans]
    assert decoded == scans
    from rclpy.serialization import serialize_message
    assert got[SCAN_TOPIC] == [serialize_message(m) for m in scans]

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 21
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts == {POSE_TOPIC: 1, SCAN_TOPIC: 20}
    for topic in meta["topics_with_message_count"]:
        assert topic["topic_metadata"]["serialization_format"] == "cdr"
        assert isinstance(topic["topic_metadata"]["offered_qos_profiles"], list)
    assert meta["relative_file_paths"] == ["run1_0.mcap"]
    assert meta["files"][0]["message_count"] == 21
    assert meta["duration"]["nanoseconds"] == max(log_times) - min(log_times)
    assert meta["starting_time"]["nanoseconds_since_epoch"] == min(log_times)


def test_record_all_topics_discovers_late_publisher(harness: RosHarness, tmp_path: Path) -> None:
    rec_node = harness.node("rec_all_recorder")
    recorder = Recorder(rec_node, str(tmp_path / "all"), discovery_period=0.05)
    pub = harness.node("rec_all_pub")
    seg_pub = pub.create_publisher(Segments, "/test_rec/segments", STREAM_QOS)
    harness.wait(lambda: "/test_rec/segments" in recorder.topics, what="discovery")
    harness.wait(lambda: seg_pub.get_subscription_count() >= 1, what="match")
    seg_pub.publish(Segments())
    harness.wait(lambda: recorder.topics["/test_rec/segments"].count == 1, what="message")
    recorder.close()
    assert "/rosout" not in recorder.topics and "/parameter_events" not in recorder.topics
    info = read_bag_info(str(tmp_path / "all"))
    assert {t.name: t.message_count for t in info.topics}["/test_rec/segments"] == 1


def test_unusable_directories_are_clear_errors(harness: RosHarness, tmp_path: Path) -> None:
    node = harness.node("rec_err")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RecordingError, match="cannot write"):
        Recorder(node, str(blocker / "bag"))
    full = tmp_path / "full"
    full.mkdir()
    (full / "other").write_text("x")
    with pytest.raises(RecordingError, match="not empty"):
        Recorder(node, str(full))
    with pytest.raises(RecordingError, match="compression"):
        Recorder(node, str(tmp_path / "new"), compression="bz2")


def test_cli_record_unusable_directory_exits_2(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    full = tmp_path / "full"
    full.mkdir()
    (full / "other").write_text("x")
    assert main(["record", str(full)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "not empty" in err and "Traceback" not in err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["record", str(blocker / "bag")]) == 2
    assert "cannot write" in capsys.readouterr().err


# -- info -----------------------------------------------------------------------------------

def test_info_reports_and_falls_back_to_mcap_summary(harness: RosHarness, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "run2"
    _record_pose_and_scans(harness, bag, 5)
    info = read_bag_info(str(bag))
    assert info.source == "metadata.yaml" and info.message_count == 6
    assert {t.name: t.message_count for t in info.topics} == {POSE_TOPIC: 1, SCAN_TOPIC: 5}
    assert info.size_bytes == os.path.getsize(bag / "run2_0.mcap")
    assert main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert SCAN_TOPIC in out and "sensor_msgs/msg/LaserScan" in out and "transient_local" in out

    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, map")
    fallback = read_bag_info(str(bag))
    assert fallback.source == "run2_0.mcap" and "not valid YAML" in fallback.warning
    assert {t.name: t.message_count for t in fallback.topics} == {POSE_TOPIC: 1, SCAN_TOPIC: 5}
    assert {t.name: t.type for t in fallback.topics}[POSE_TOPIC] == "hilare_msgs/msg/RobotPosition"
    assert fallback.duration_ns == info.duration_ns
    os.remove(bag / "metadata.yaml")
    assert read_bag_info(str(bag)).message_count == 6


def test_info_without_metadata_is_a_clear_error(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(BagInfoError, match=r"metadata\.yaml not found"):
        read_bag_info(str(tmp_path))
    assert main(["info", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "metadata.yaml not found" in err and "Traceback" not in err
    (tmp_path / "metadata.yaml").write_text("just: text\n")
    with pytest.raises(BagInfoError, match="not a rosbag2 metadata file"):
        read_bag_info(str(tmp_path))
    assert main(["info", str(tmp_path / "missing")]) == 2


# -- reindex ------------------------------------------------------------------------------------

def test_reindex_recovers_the_complete_chunks_of_a_killed_recording(
        harness: RosHarness, tmp_path: Path) -> None:
    from hilare.recording.reindex import reindex

    bag = tmp_path / "killed"
    pub = harness.node("reindex_pub")
    scan_pub = pub.create_publisher(LaserScan, SCAN_TOPIC, STREAM_QOS)
    recorder = Recorder(harness.node("reindex_rec"), str(bag), topics=[SCAN_TOPIC],
                        compression="none", chunk_size=512, discovery_period=0.05)
    harness.wait(lambda: SCAN_TOPIC in recorder.topics, what="the recorder to subscribe")
    harness.wait(lambda: scan_pub.get_subscription_count() >= 1, what="scan match")
    scans = [_scan(i) for i in range(60)]
    for msg in scans:
        scan_pub.publish(msg)
    harness.wait(lambda: recorder.topics[SCAN_TOPIC].count == 60, what="all scans")
    recorder.close()
    mcap_file = bag / "killed_0.mcap"
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) * 6 // 10])  # killed: no summary, a cut chunk
    (bag / "metadata.yaml").unlink()

    result = reindex(str(bag))
    assert not result.complete and result.damaged_copy is not None
    assert os.path.getsize(result.damaged_copy) == len(data) * 6 // 10
    assert 10 <= result.messages < 60  # the complete chunks, not the cut one
    with open(mcap_file, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == result.messages
        recovered = [deserialize_message(m.data, LaserScan)
                     for _s, _c, m in reader.iter_messages()]
    # the recovered messages are the first ones published, intact and in order
    assert [list(m.ranges) for m in recovered] == [list(m.ranges) for m in
                                                   scans[: len(recovered)]]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == result.messages
    assert meta["topics_with_message_count"][0]["topic_metadata"]["name"] == SCAN_TOPIC
    assert read_bag_info(str(bag)).message_count == result.messages


def test_reindex_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                         ) -> None:
    assert main(["bag", "reindex", str(tmp_path)]) == 2
    assert "no .mcap file" in capsys.readouterr().err


class _DiskWithQuota:
    """A file on a disk that fills after ``quota`` bytes: writes beyond fail with ENOSPC (what
    the recorder's stream meets on a full disk), also when closing flushes."""

    def __init__(self, path: str, quota: int) -> None:
        self._file = open(path, "wb")  # noqa: SIM115  (closed by close())
        self.quota = quota
        self.written = 0

    def write(self, data: bytes) -> int:
        if self.written + len(data) > self.quota:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.written += len(data)
        return self._file.write(data)

    def tell(self) -> int:
        return self._file.tell()

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    @property
    def closed(self) -> bool:
        return self._file.closed


def test_a_full_disk_stops_the_recording_with_one_error_and_a_closed_readable_file(
        harness: RosHarness, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from hilare.recording import recorder as recorder_module
    from hilare.recording.reindex import reindex

    disks: list[_DiskWithQuota] = []

    def small_disk(path: str) -> _DiskWithQuota:
        disks.append(_DiskWithQuota(path, quota=6_000))
        return disks[-1]

    monkeypatch.setattr(recorder_module, "open_output", small_disk)
    bag = tmp_path / "full"
    scan_pub = harness.node("full_pub").create_publisher(LaserScan, SCAN_TOPIC, STREAM_QOS)
    recorder = Recorder(harness.node("full_rec"), str(bag), topics=[SCAN_TOPIC],
                        compression="none", chunk_size=1024, discovery_period=0.05)
    harness.wait(lambda: SCAN_TOPIC in recorder.topics, what="the recorder to subscribe")
    harness.wait(lambda: scan_pub.get_subscription_count() >= 1, what="scan match")
    scans = [_scan(i) for i in range(200)]  # about 26 kB in all: the 6 kB disk fills
    for msg in scans:
        scan_pub.publish(msg)
    harness.wait(lambda: recorder.error is not None, what="the full disk to be noticed")
    assert "No space left on device" in recorder.error
    assert f"hilare bag reindex {bag}" in recorder.error
    assert recorder.closed and disks[0].closed  # stopped, and the file closed
    stopped_at = recorder.message_count
    scan_pub.publish(_scan(999))
    harness.executor.spin_once(timeout_sec=0.05)
    assert recorder.message_count == stopped_at  # nothing written after the failure
    recorder.close()  # closing again is harmless
    assert not (bag / "metadata.yaml").exists()  # no room for it: reindex writes it

    result = reindex(str(bag))  # once there is room: the complete chunks, in order
    assert 1 <= result.messages <= stopped_at
    with open(bag / "full_0.mcap", "rb") as stream:
        recovered = [deserialize_message(m.data, LaserScan)
                     for _s, _c, m in make_reader(stream).iter_messages()]
    assert [list(m.ranges) for m in recovered] == [list(m.ranges) for m in
                                                   scans[: len(recovered)]]
    assert read_bag_info(str(bag)).message_count == result.messages


def test_hilare_record_on_a_full_disk_exits_with_the_error(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    from hilare.recording import recorder as recorder_module

    monkeypatch.setattr(recorder_module, "open_output",
                        lambda path: _DiskWithQuota(path, quota=0))
    assert main(["record", str(tmp_path / "bag")]) == 2  # not even the header fits
    err = capsys.readouterr().err
    assert err.startswith("error: cannot write to ") and "No space left on device" in err
    assert "Traceback" not in err
