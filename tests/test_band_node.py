"""The Band module through ROS: conversions, parameters, and the Band scenarios in the
simulator with Loco, US and Laser (hilare_band/scenarios).

The scenario files assert every final reply, the end pose and the absence of collision. The
band, controller and command themselves are tested without ROS in ``hilare_band/test``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.parameter import Parameter

from hilare.genom.client import ModuleClient
from hilare.genom.module import ConfigError
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.testing import RosHarness
from hilare.viz.conversions import band_bubbles
from hilare_band.node import (
    BandModule,
    BandReports,
    path_from_msg,
    path_to_msg,
    segments_to_odom,
    virtual_scan_to_odom,
)
from hilare_msgs.action import BandBuild, BandRun, Stop
from hilare_msgs.msg import BandState, RobotPosition, Segment2D, Segments, SimTruth
from hilare_sim.scenario import InProcessRuntime, run_scenario
from hilare_sim.scenario_spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "hilare_band" / "scenarios"
CONFIG = ROOT / "hilare_band" / "config" / "band.yaml"


def _path(points: list[tuple[float, float]]) -> PathMsg:
    msg = PathMsg()
    for x, y in points:
        stamped = PoseStamped()
        stamped.pose.position.x, stamped.pose.position.y = x, y
        msg.poses.append(stamped)
    return msg


# -- conversions ---------------------------------------------------------------------------


def test_a_path_round_trips_with_its_headings() -> None:
    configs = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 1.2], [2.0, -1.0, -2.9]])
    back = path_from_msg(path_to_msg(configs, PathMsg().header.stamp), use_headings=True)
    assert np.allclose(back, configs)
    assert path_from_msg(path_to_msg(configs, PathMsg().header.stamp), False).shape == (3, 2)


def test_sensor_segments_go_to_odom_and_bad_rows_are_dropped() -> None:
    msg = Segments(robot=RobotPosition(x=1.0, y=2.0, theta=math.pi / 2))
    msg.segments = [Segment2D(x1=1.0, y1=0.0, x2=1.0, y2=1.0),
                    Segment2D(x1=float("nan"), y1=0.0, x2=1.0, y2=1.0)]
    msg.point_x, msg.point_y = [2.0, float("inf")], [0.0, 0.0]
    obstacles = segments_to_odom(msg)
    assert len(obstacles) == 2  # one segment, one point
    # robot at (1, 2) facing +y: body (1, 0) is odom (1, 3); body (1, 1) is (0, 3)
    assert np.allclose(obstacles.starts[0], [1.0, 3.0])
    assert np.allclose(obstacles.ends[0], [0.0, 3.0])
    assert np.allclose(obstacles.starts[1], [1.0, 4.0])


def test_a_virtual_scan_goes_to_odom_at_the_pose_it_was_computed_at() -> None:
    laser = load_profile("hilare2").laser
    angles = laser.angles()
    # a wall across the beams 2 m ahead of the laser, seen by the beams within ±10°
    ranges = np.where(np.abs(angles) <= math.radians(10.0), 2.0 / np.cos(angles), math.inf)
    obstacles = virtual_scan_to_odom(ranges, Pose2D(1.0, 2.0, math.pi / 2), laser)
    assert len(obstacles) >= 1
    ends = np.concatenate([obstacles.starts, obstacles.ends])
    # robot at (1, 2) facing +y: the wall, mount.x + 2 m ahead of the axle, is at odom y
    wall_y = 2.0 + laser.mount.x + 2.0
    assert np.allclose(ends[:, 1], wall_y, atol=1e-6)
    assert np.ptp(ends[:, 0]) > 0.6  # it spans the lit beams
    with pytest.raises(ValueError, match="virtual ranges for"):
        virtual_scan_to_odom(ranges[:10], Pose2D(0.0, 0.0, 0.0), laser)


def test_band_reports_are_numbered_in_module_9() -> None:
    assert BandReports.NO_FEASIBLE_BAND.code >> 16 == 9
    assert BandReports.BLOCKED.code >> 16 == 9
    assert BandReports.NO_FEASIBLE_BAND.code != BandReports.BLOCKED.code


# -- the node: parameters -------------------------------------------------------------------


def test_config_file_loads_and_changes_go_through_validation() -> None:
    harness = RosHarness(args=["--ros-args", "--params-file", str(CONFIG)])
    try:
        node = harness.add(BandModule(context=harness.context))
        assert node.config.metric == "reeds_shepp" and node.config.period == 0.05
        assert node.config.influence_distance == 1.5
        bad = node.set_parameters([Parameter("tracking_gains", value="1,2")])[0]
        assert not bad.successful and "tracking_gains" in bad.reason
        good = node.set_parameters([Parameter("contraction_gain", value=0.8)])[0]
        assert good.successful and node._band_params().contraction_gain == 0.8
    finally:
        harness.close()


def test_an_unknown_metric_stops_the_node_with_a_message() -> None:
    harness = RosHarness()
    try:
        with pytest.raises(ConfigError, match="metric"):
            BandModule(context=harness.context,
                       parameter_overrides=[Parameter("metric", value="dubins")])
    finally:
        harness.close()


# -- scenarios in the simulator --------------------------------------------------------------


@pytest.mark.scenario  # about 60 s of simulated time, 80-100 s of wall time each
@pytest.mark.timeout(400)
@pytest.mark.parametrize("name", ["band_room_box", "band_crate_across", "band_t57_corridor",
                                  "band_t57_corridor_us_vir"])
def test_band_deforms_round_an_unknown_box_on_the_path_and_reaches_the_goal(name: str) -> None:
    result = run_scenario(load_scenario(SCENARIOS / f"{name}.yaml"))
    assert result.passed, result.report()
    assert result.steps[0].report == "OK"


@pytest.mark.timeout(200)
def test_an_unknown_wall_across_the_room_blocks_the_band_and_the_robot_stops_short() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "band_blocked.yaml"))
    assert result.passed, result.report()
    assert "below R_min" in result.steps[0].detail


@pytest.mark.timeout(120)
def test_bad_paths_are_refused_and_the_robot_does_not_move() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "band_bad_input.yaml"))
    assert result.passed, result.report()
    refused = [s for s in result.steps if s.report in ("INVALID_PARAMETER", "NO_FEASIBLE_BAND")]
    assert len(refused) == 6 and all(s.detail for s in refused)
    assert "at least 2 poses" in refused[0].detail
    assert "same point" in refused[1].detail
    assert "NaN" in refused[2].detail
    assert "build one first" in refused[3].detail
    assert "R_min" in refused[5].detail or "obstacle" in refused[5].detail


def _stamp(msg: SimTruth) -> float:
    return float(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)


def _runtime(modules: list[str]) -> InProcessRuntime:
    return InProcessRuntime(load_scenario({
        "name": "band_probe", "world": str(SCENARIOS / "worlds" / "long_room_box.yaml"),
        "start": {"x": 2.0, "y": 3.0, "theta": 0.0}, "modules": modules,
        "script": [{"sleep": 1.0}]}))


@pytest.mark.timeout(120)
def test_build_posts_the_bubbles_and_a_stale_laser_stops_the_run() -> None:
    runtime = _runtime(["loco", "us", "laser", "band"])
    try:
        client = ModuleClient(runtime.executive, "band")
        truth = PosterReader(runtime.executive, "/sim/truth", SimTruth, qos=STREAM_QOS)
        state = PosterReader(runtime.executive, "/band/state", BandState)
        client.action_client("run", BandRun)
        client.action_client("build", BandBuild)
        runtime.wait_wall(client.servers_ready, 10.0, "the band servers")
        runtime.run_for(0.5)
        # the box is 10 m ahead, beyond the laser: the straight band is feasible so far
        build = client.send("build", BandBuild, path=_path([(2.0, 3.0), (9.0, 3.0)]))
        runtime.run_until(build.final, 20.0, "the build reply")
        built = build.final.result()
        assert built.report.ok, built.report
        assert built.result.bubbles >= 2 and built.result.length == pytest.approx(7.0, abs=0.3)
        runtime.run_for(0.2)
        assert state.value is not None
        bubbles = band_bubbles(state.value)
        assert bubbles is not None
        centres, radii = bubbles
        assert centres.shape == (built.result.bubbles, 2) and np.all(radii > 0.0)
        assert np.allclose(centres[0], [2.0, 3.0]) and np.allclose(centres[-1], [9.0, 3.0])
        run = client.send("run", BandRun)  # the band just built
        runtime.run_until(lambda: truth.value is not None and truth.value.v > 0.1, 30.0,
                          "the robot under way")
        samples: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=samples.append,
                     qos=STREAM_QOS)
        runtime.run.harness.remove(runtime.modules["laser"])  # /laser/segments ages
        removed = runtime.time
        runtime.run_until(run.final, 10.0, "the final reply")
        reply = run.final.result()
        assert reply.report.name == "STALE_POSTER"
        assert "/laser/segments" in reply.report.message
        # braking began within 0.5 s (sensor_brake_age 0.3 s + a scan and a period): 0.1 s
        # later the speed is down by more than a tenth of a second's worth of a_max (0.3)
        at_removal = next(abs(t.v) for t in samples if _stamp(t) >= removed)
        later = next(abs(t.v) for t in samples if _stamp(t) >= removed + 0.6)
        assert later < at_removal - 0.02, (at_removal, later)
        runtime.run_for(2.0)
        assert truth.value is not None and abs(truth.value.v) < 0.01
        assert truth.value.collisions == 0
    finally:
        runtime.close()


@pytest.mark.timeout(120)
def test_a_short_laser_gap_brakes_the_robot_and_the_run_goes_on_from_rest() -> None:
    """The scans stop for 0.7 s (Laser alive, re-expressing its last scan): Band brakes once
    the measures are sensor_brake_age old, waits, and with the scans back starts the
    execution again from rest where the robot is, to the goal."""
    runtime = _runtime(["loco", "us", "laser", "band"])
    try:
        client = ModuleClient(runtime.executive, "band")
        samples: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=samples.append,
                     qos=STREAM_QOS)
        client.action_client("run", BandRun)
        runtime.wait_wall(client.servers_ready, 10.0, "the band servers")
        runtime.run_for(0.5)
        run = client.send("run", BandRun, path=_path([(2.0, 3.0), (7.0, 3.0)]))
        runtime.run_until(lambda: bool(samples) and samples[-1].v > 0.2, 30.0,
                          "the robot at speed")
        dropped = runtime.sensor_gap("scan", 0.7)
        runtime.run_until(run.final, 60.0, "the final reply")
        reply = run.final.result()
        assert reply.report.name == "OK", reply.report
        gap = [abs(t.v) for t in samples if dropped <= _stamp(t) <= dropped + 0.75]
        assert min(gap) < gap[0] - 0.3 * 0.15, gap  # braked for over 0.15 s at a_max
        assert runtime.modules["band"].driver.sensor_waits == 1
        assert math.dist((samples[-1].x, samples[-1].y), (7.0, 3.0)) < 0.15
        assert samples[-1].collisions == 0
    finally:
        runtime.close()


@pytest.mark.timeout(120)
def test_stop_interrupts_the_run_and_the_robot_brakes_to_rest() -> None:
    runtime = _runtime(["loco", "us", "laser", "band"])
    try:
        client = ModuleClient(runtime.executive, "band")
        truth = PosterReader(runtime.executive, "/sim/truth", SimTruth, qos=STREAM_QOS)
        client.action_client("run", BandRun)
        client.action_client("stop", Stop)
        runtime.wait_wall(client.servers_ready, 10.0, "the band servers")
        runtime.run_for(0.5)
        run = client.send("run", BandRun, path=_path([(2.0, 3.0), (9.0, 3.0)]))
        runtime.run_until(lambda: bool(run.feedback) and run.feedback[-1].bubbles > 0
                          and truth.value is not None and truth.value.v > 0.1, 30.0,
                          "the robot under way")
        assert run.feedback[-1].remaining_length > 0.0
        stop = client.send("stop", Stop)
        runtime.run_until(stop.final, 10.0, "the stop reply")
        reply = run.final.result()
        assert reply.report.name == "INTERRUPTED" and "stop" in reply.report.message
        assert reply.result.travelled > 0.0 and reply.result.commits > 0
        assert stop.final.result().report.ok
        runtime.run_for(1.0)
        assert truth.value is not None and abs(truth.value.v) < 0.01
        here = (truth.value.x, truth.value.y)
        runtime.run_for(1.0)
        assert math.dist(here, (truth.value.x, truth.value.y)) < 0.005
        assert truth.value.collisions == 0
    finally:
        runtime.close()
