"""``hilare plot`` and the viz node on a run recorded here (scenario runner, in process), and
the plot's errors on recordings it cannot draw."""

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from rclpy.serialization import serialize_message

from hilare.cli import main
from hilare.models.geometry import Pose2D
from hilare.recording.synthetic_bag import T0_NS, SyntheticTopic, offer, write_bag
from hilare.viz import markers as mk
from hilare.viz.conversions import header_seconds, specs_from_array
from hilare.viz.plot import plot_recording
from hilare.viz.run_record import (
    MAX_SNAPSHOTS,
    PlotError,
    decode_messages,
    nice_period,
    read_run,
    snapshot_times,
)
from hilare_msgs.msg import SimTruth

SCENARIO = {
    "name": "viz_short",
    "world": "empty_room",
    "profile": "hilare2",
    "start": {"x": 1.5, "y": 2.5, "theta": 0.0},
    "modules": ["loco", "us", "laser"],
    "script": [
        {"module": "us", "request": "set_mode", "args": {"mode": 7},
         "expect": "INVALID_PARAMETER"},
        {"module": "loco", "request": "move", "args": {"distance": 0.4}, "timeout": 10},
    ],
}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from hilare_sim.scenario import run_scenario
    from hilare_sim.scenario_spec import load_scenario

    directory = tmp_path_factory.mktemp("viz") / "run"
    result = run_scenario(load_scenario(SCENARIO), record=str(directory))
    assert result.passed, result.report()
    return directory


def test_recording_carries_the_viz_topics(recorded: Path) -> None:
    record = read_run(str(recorded))
    assert {"/viz/world", "/viz/robot"} <= set(record.topics)
    sketch = mk.sketch_from_markers(record.world_markers)
    assert (sketch.name, sketch.profile) == ("empty_room", "hilare2")
    assert sketch.known_edges.shape == (4, 2, 2)
    assert sketch.unknown_edges.shape == (4, 2, 2)


def test_viz_robot_footprint_follows_the_truth(recorded: Path) -> None:
    from hilare.recording.bag_source import open_recording

    record = read_run(str(recorded))
    source = open_recording(str(recorded))
    checked = 0
    for _topic, _t, msg in decode_messages(source, ["/viz/robot"]):
        layers = {s.ns: s for s in specs_from_array(msg)}
        footprint = layers.get(mk.NS_FOOTPRINT)
        truth = record.truth.at(header_seconds(msg.markers[0]))
        if footprint is None or truth is None:
            continue
        # the heading tick starts at the reference point; the node draws the newest truth it
        # received (20 Hz, delivered asynchronously): allow 0.15 s behind at <= 0.4 m/s
        assert math.dist(footprint.points[-2], (truth.x, truth.y)) < 0.06
        heading = footprint.points[-1] - footprint.points[-2]
        assert math.atan2(heading[1], heading[0]) == pytest.approx(truth.theta, abs=0.05)
        checked += 1
    assert checked >= 5


def test_timeline_from_the_control_posters(recorded: Path) -> None:
    record = read_run(str(recorded))
    moves = [a for a in record.activities if (a.module, a.request) == ("loco", "move")]
    assert len(moves) == 1
    assert moves[0].outcome == "SUCCEEDED"
    assert moves[0].end is not None
    assert moves[0].end > moves[0].start
    refused = [r for r in record.requests if r.module == "us" and r.rejected]
    assert [r.report for r in refused] == ["INVALID_PARAMETER"]
    assert record.odometry_topic == "/loco/position"


def test_snapshots_hold_sensor_data_dated_before_them(recorded: Path) -> None:
    record = read_run(str(recorded), every=0.5)
    times = [s.time for s in record.snapshots]
    assert times[0] == pytest.approx(record.start)
    assert np.diff(times)[:-1] == pytest.approx(0.5)
    later = [s for s in record.snapshots if s.time >= record.start + 0.5]
    assert all(s.scan is not None and s.scan.stamp <= s.time + 1e-6 for s in later)
    assert all(s.sonar and max(r.stamp for r in s.sonar) <= s.time + 1e-6 for s in later)
    assert all("laser" in s.segments and "us" in s.segments for s in later)


def test_plot_draws_every_layer_into_a_readable_png(recorded: Path, tmp_path: Path) -> None:
    output = tmp_path / "run.png"
    result = plot_recording(str(recorded), str(output))
    assert result.notes == []  # world and profile both came from the recording
    for layer in ("world", "truth", "odometry", "footprint", "laser", "sonar",
                  "laser segments", "us segments"):
        assert layer in result.layers
    with Image.open(output) as image:
        width, height = image.size
        pixels = np.asarray(image.convert("L"))
    assert width >= 1000
    assert height >= 800
    assert pixels.std() > 10.0  # not a blank page


def test_cli_plot_writes_next_to_the_recording_by_default(recorded: Path,
                                                          capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    assert main(["plot", str(recorded), "--every", "0.25", "--world", "lab"]) == 0
    output = Path(f"{recorded}.png")
    assert output.stat().st_size > 20_000
    assert "snapshots" in capsys.readouterr().out


def _truth_bag(directory: Path, count: int = 20) -> Path:
    messages = []
    for k in range(count):
        msg = SimTruth(x=1.0 + 0.05 * k, y=1.0, theta=0.0, clearance=0.5)
        t = T0_NS + k * 50_000_000
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)
        messages.append(("/sim/truth", t, bytes(serialize_message(msg))))
    write_bag(directory, [SyntheticTopic("/sim/truth", "hilare_msgs/msg/SimTruth", [offer()])],
              messages)
    return directory


def test_plot_without_a_map_says_so(tmp_path: Path) -> None:
    bag = _truth_bag(tmp_path / "truth_only")
    result = plot_recording(str(bag), str(tmp_path / "plain.png"))
    assert (tmp_path / "plain.png").stat().st_size > 10_000
    assert "world" not in result.layers
    assert any("no map drawn" in n for n in result.notes)
    assert any("profile not recorded" in n for n in result.notes)
    record = read_run(str(bag))
    assert record.truth.at(record.start + 0.5) == Pose2D(1.5, 1.0, 0.0)


def test_plot_draws_references_forces_and_band_when_recorded(tmp_path: Path) -> None:
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    from hilare_msgs.msg import AvoidForce, Reference

    bag = tmp_path / "avoid"
    messages = []
    for k in range(20):
        t = T0_NS + k * 50_000_000
        stamp = divmod(t, 1_000_000_000)
        truth = SimTruth(x=1.0 + 0.05 * k, y=1.0, theta=0.0, clearance=0.5)
        truth.header.stamp.sec, truth.header.stamp.nanosec = stamp
        ref = Reference(x=1.1 + 0.05 * k, y=1.0, pose_valid=True)
        ref.header.stamp.sec, ref.header.stamp.nanosec = stamp
        force = AvoidForce(control_x=1.3 + 0.05 * k, control_y=1.0, attraction_x=1.0,
                           repulsion_y=-0.5)
        force.header.stamp.sec, force.header.stamp.nanosec = stamp
        force.header.frame_id = "odom"
        band = PathMsg(poses=[PoseStamped() for _ in range(3)])
        for i, pose in enumerate(band.poses):
            pose.pose.position.x = 1.0 + 0.5 * i
        band.header.stamp.sec, band.header.stamp.nanosec = stamp
        band.header.frame_id = "map"
        messages += [("/sim/truth", t, bytes(serialize_message(truth))),
                     ("/pilo/ref", t, bytes(serialize_message(ref))),
                     ("/avoid/force", t, bytes(serialize_message(force))),
                     ("/band/state", t, bytes(serialize_message(band)))]
    write_bag(bag, [SyntheticTopic("/sim/truth", "hilare_msgs/msg/SimTruth", [offer()]),
                    SyntheticTopic("/pilo/ref", "hilare_msgs/msg/Reference", [offer()]),
                    SyntheticTopic("/avoid/force", "hilare_msgs/msg/AvoidForce", [offer()]),
                    SyntheticTopic("/band/state", "nav_msgs/msg/Path", [offer()])], messages)
    record = read_run(str(bag), every=0.5)
    assert record.references["/pilo/ref"].shape == (20, 2)
    assert all(s.force is not None and s.band is not None for s in record.snapshots)
    result = plot_recording(str(bag), str(tmp_path / "avoid.png"), world="empty_room")
    for layer in ("reference /pilo/ref", "force attraction", "force repulsion", "band",
                  "world"):
        assert layer in result.layers


def test_plot_errors_are_clear(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(PlotError, match="does not exist"):
        read_run(str(tmp_path / "missing"))
    odom_only = tmp_path / "no_truth"
    write_bag(odom_only, [SyntheticTopic("/odom", "nav_msgs/msg/Odometry", [offer()])], [])
    with pytest.raises(PlotError, match="no /sim/truth"):
        read_run(str(odom_only))
    assert main(["plot", str(odom_only)]) == 2
    assert "no /sim/truth" in capsys.readouterr().err
    truth = _truth_bag(tmp_path / "truth")
    with pytest.raises(PlotError, match="--every"):
        read_run(str(truth), every=0.0)
    with pytest.raises(PlotError, match="--world nowhere"):
        plot_recording(str(truth), str(tmp_path / "x.png"), world="nowhere")
    with pytest.raises(ValueError, match="no directory"):
        plot_recording(str(truth), str(tmp_path / "absent" / "x.png"))


def test_snapshot_instants() -> None:
    assert snapshot_times(0.0, 1.0, 0.5) == [0.0, 0.5, 1.0]
    assert snapshot_times(0.0, 1.2, 0.5) == [0.0, 0.5, 1.0]  # 0.2 s left: no extra one
    assert snapshot_times(0.0, 1.3, 0.5) == [0.0, 0.5, 1.0, 1.3]
    with pytest.raises(PlotError, match=f"at most {MAX_SNAPSHOTS}"):
        snapshot_times(0.0, 100.0, 0.1)
    assert nice_period(5.6) == 1.0
    assert nice_period(60.0) == 10.0
    assert nice_period(0.0) == 1.0
