"""The SBC module through ROS: message conversions, parameters, and the SBC scenarios in the
simulator with Loco, US and Laser (hilare_sbc/scenarios).

The scenario files assert every final reply, the end pose and the absence of collision; the
plan's OK reply lists each action's report, which the tests read back. The closed-loop
behaviour of each action is tested without ROS in ``hilare_sbc/test``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter

from hilare.genom.client import ModuleClient
from hilare.genom.module import ConfigError
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare.models.geometry import Pose2D
from hilare.testing import RosHarness
from hilare_msgs.action import SbcPlan, Stop
from hilare_msgs.msg import (
    RobotPosition,
    SbcAction,
    SbcMoveLeg,
    SbcWall,
    Segment2D,
    Segments,
    SimTruth,
    UsEchos,
)
from hilare_sbc.contact import MoveToContact
from hilare_sbc.corridor import FollowCorridor
from hilare_sbc.free_space import Arc, Move, Turn
from hilare_sbc.lose_obstacles import LoseObstacles
from hilare_sbc.maintain import MaintainPosition
from hilare_sbc.node import (
    SbcModule,
    SbcReports,
    echoes_from_msg,
    request_from_msg,
    requests_from_msgs,
    segments_from_msg,
    status_report,
    tunable_names,
    tunables_with,
)
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.status import ActionStatus, Direction, Side, VertexAction, VertexType
from hilare_sbc.tunables import Tunables
from hilare_sbc.wall_follow import DwReference, WallFollow
from hilare_sim.scenario import InProcessRuntime, ScenarioResult, run_scenario
from hilare_sim.scenario_spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "hilare_sbc" / "scenarios"
CONFIG = ROOT / "hilare_sbc" / "config" / "sbc.yaml"


# -- conversions --------------------------------------------------------------------------


def test_every_action_kind_converts_to_its_core_request() -> None:
    wall = SbcWall(side="right", follow_distance=0.34, blind_length=3.0, search_length=1.0,
                   vertex_type="CONVEX", vertex_angle=1.57, vertex_action="SWITCH_WALL")
    last = SbcWall(side="RIGHT", follow_distance=0.34, blind_length=2.0)
    assert request_from_msg("turn", SbcAction(dtheta=0.5)) == Turn(0.5)
    assert request_from_msg("move", SbcAction(legs=[SbcMoveLeg(dtheta=0.1, length=-0.4)])) \
        == Move.of((0.1, -0.4))
    assert request_from_msg("arc", SbcAction(dtheta=-0.3, radius=1.05,
                                             direction="backward")) \
        == Arc(-0.3, 1.05, Direction.BACKWARD)
    contact = request_from_msg("move_to_contact", SbcAction(
        max_travel=0.7, contact_distance=0.15, tolerance=0.17))
    assert contact == MoveToContact(0.7, 0.15, 0.17, Direction.FORWARD)
    assert contact.blind_travel is None and contact.sector_half_angle is None  # 0: defaults
    assert request_from_msg("parallelize", SbcAction(theta_min=0.6, side="RIGHT")) \
        == Parallelize(0.6, Side.RIGHT)
    follow = request_from_msg("wall_follow", SbcAction(walls=[wall, last],
                                                       dw_reference="CENTER"))
    assert isinstance(follow, WallFollow)
    assert follow.max_opening == 1.0 and follow.dw_reference is DwReference.CENTER
    assert follow.walls[0].vertex.type is VertexType.CONVEX
    assert follow.walls[0].vertex.action is VertexAction.SWITCH_WALL
    assert follow.walls[1].vertex.action is VertexAction.END_FOLLOW  # the message default
    assert request_from_msg("follow_corridor", SbcAction(length=3.0)) == FollowCorridor(3.0)
    assert request_from_msg("maintain_position", SbcAction()) == MaintainPosition(0.05, 1.0)
    assert request_from_msg("maintain_position", SbcAction(tolerance=0.1, max_travel=0.4)) \
        == MaintainPosition(0.1, 0.4)
    assert request_from_msg("lose_obstacles", SbcAction(min_clearance=0.3)) \
        == LoseObstacles(0.3, 1.0)


@pytest.mark.parametrize(("kind", "fields", "message"), [
    ("turn", {"dtheta": math.inf}, "Turn dtheta must be finite"),
    ("arc", {"dtheta": 0.5, "radius": 1.0, "direction": "UP"}, "FORWARD or BACKWARD"),
    ("parallelize", {"theta_min": 0.6, "side": "ABOVE"}, "LEFT or RIGHT"),
    ("move_to_contact", {"max_travel": 1.0, "contact_distance": 0.1, "tolerance": -0.1},
     r"tolerance \(Δd\) must be >= 0"),
    ("wall_follow", {"walls": [SbcWall(side="LEFT", follow_distance=0.3,
                                       vertex_type="SQUARE")]}, "CONVEX, CONCAVE or NONE"),
    ("wall_follow", {"walls": []}, "at least one wall"),
    ("wall_follow", {"walls": [SbcWall(side="LEFT", follow_distance=0.3)],
                     "vertex_detection": "servoed"}, "servoed shot mode"),
    ("maintain_position", {"tolerance": 0.5, "max_travel": 0.2}, "must exceed the tolerance"),
    ("lose_obstacles", {"min_clearance": -0.1}, "clearance must be > 0"),
    ("fly", {}, "unknown action kind 'fly'.*maintain_position, lose_obstacles"),
])
def test_impossible_parameters_give_the_core_message(kind: str, fields: dict[str, Any],
                                                     message: str) -> None:
    with pytest.raises(ValueError, match=message):
        request_from_msg(kind, SbcAction(**fields))


def test_a_plan_names_its_bad_action() -> None:
    with pytest.raises(ValueError, match=r"action 1 \(arc\): Arc radius must be > 0"):
        requests_from_msgs([SbcAction(kind="turn", dtheta=1.0),
                            SbcAction(kind="arc", dtheta=1.0, radius=0.0)])


def test_every_failure_of_the_core_has_a_numbered_sbc_report() -> None:
    for status in ActionStatus:
        if status.failed:
            report = status_report(status, "why")
            assert report.name == status.value and report.message == "why"
            assert report.code >> 16 == 8  # module number of SBC
    assert status_report(ActionStatus.DONE).ok
    assert SbcReports.NO_PLAN.code == (8 << 16) | 12


def test_segments_are_re_expressed_in_the_current_robot_frame() -> None:
    msg = Segments(segments=[Segment2D(x1=1.0, y1=-1.0, x2=1.0, y2=1.0),
                             Segment2D(x1=math.nan, y1=0.0, x2=1.0, y2=1.0)],
                   point_x=[2.0], point_y=[0.0])
    msg.robot = RobotPosition(x=0.0, y=0.0, theta=0.0)
    msg.robot.header.stamp.sec = 1  # expressed at the origin
    view, dropped = segments_from_msg(msg, Pose2D(0.5, 0.0, 0.0))  # the robot moved 0.5 m
    assert dropped == 1
    np.testing.assert_allclose(view.segments, [[[0.5, -1.0], [0.5, 1.0]]])
    np.testing.assert_allclose(view.points, [[1.5, 0.0]])


def test_sonar_echoes_move_with_the_robot_and_refuse_mis_sized_geometry() -> None:
    msg = UsEchos(ranges=[1.0, math.inf], valid=[True, False], sensor_x=[0.3, 0.0],
                  sensor_y=[0.0, 0.3], sensor_theta=[0.0, math.pi / 2], range_max=4.0,
                  cone_half_angle=0.26)
    msg.robot = RobotPosition(x=0.0, y=0.0, theta=0.0)
    msg.robot.header.stamp.sec = 1
    echoes = echoes_from_msg(msg, Pose2D(0.0, 0.0, math.pi / 2))  # turned left since
    np.testing.assert_allclose(echoes.valid_points(), [[0.0, -1.3]], atol=1e-12)
    msg.sensor_theta = [0.0]
    with pytest.raises(ValueError, match="2 ranges but sensor poses"):
        echoes_from_msg(msg, Pose2D())


def test_tunables_change_through_the_core_validation() -> None:
    names = tunable_names(Tunables())
    assert names["contact.damping"] == 3.0 and names["parallelize.settle_cycles"] == 3
    changed = tunables_with(Tunables(), {"wall_follow.k_y": 2, "perception.use_laser": False})
    assert changed.wall_follow.k_y == 2.0 and not changed.perception.use_laser
    with pytest.raises(ValueError, match="k_y"):
        tunables_with(Tunables(), {"wall_follow.k_y": -1.0})
    with pytest.raises(ValueError, match="unknown SBC tunable"):
        tunables_with(Tunables(), {"contact.speed": 1.0})


# -- the node: parameters ----------------------------------------------------------------


def test_config_file_loads_and_holds_the_core_defaults() -> None:
    harness = RosHarness(args=["--ros-args", "--params-file", str(CONFIG)])
    try:
        node = harness.add(SbcModule(context=harness.context))
        assert node.tunables == Tunables()  # the YAML repeats the tuned values
        assert node.config.period == 0.05 and node.config.use_laser
        bad = node.set_parameters([Parameter("contact.damping", value=0.0)])[0]
        assert not bad.successful and "damping must be finite and > 0" in bad.reason
        good = node.set_parameters([Parameter("contact.damping", value=4.0)])[0]
        assert good.successful and node.tunables.contact.damping == 4.0
    finally:
        harness.close()


def test_an_invalid_gain_in_the_parameters_stops_the_node_with_a_message() -> None:
    harness = RosHarness()
    try:
        with pytest.raises(ConfigError, match="k_alpha"):
            SbcModule(context=harness.context, parameter_overrides=[
                Parameter("parallelize.k_alpha", value=-2.0)])
    finally:
        harness.close()


# -- scenarios in the simulator ----------------------------------------------------------


def _replies(result: ScenarioResult, step: int) -> list[tuple[str, str]]:
    """(action, report) of every action, from the plan's final reply."""
    return re.findall(r"\d+ (SBC_[A-Z_]+) ([A-Z_]+)", result.steps[step].detail)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("scenario", ["sbc_contact_wall_chain",  # the disc robot
                                      "sbc_contact_wall_chain_hilare2"])  # the rectangle
def test_contact_parallelize_and_wall_chain_plan(scenario: str) -> None:
    result = run_scenario(load_scenario(SCENARIOS / f"{scenario}.yaml"))
    assert result.passed, result.report()
    assert _replies(result, 0) == [("SBC_MOVE_TO_CONTACT", "OK"), ("SBC_PARALLELIZE", "OK"),
                                   ("SBC_WALL_FOLLOW", "OK")]


@pytest.mark.scenario  # about 80 s of wall time: `make scenarios`
@pytest.mark.timeout(300)
def test_lms_mission_with_a_concatenated_plan() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_lms.yaml"))
    assert result.passed, result.report()
    assert _replies(result, 3) == [("SBC_MOVE", "OK"), ("SBC_MOVE_TO_CONTACT", "OK"),
                                   ("SBC_PARALLELIZE", "OK"), ("SBC_WALL_FOLLOW", "OK"),
                                   ("SBC_MOVE", "OK")]


@pytest.mark.scenario  # about 100 s of wall time (284 s simulated): `make scenarios`
@pytest.mark.timeout(600)
def test_hvl_mission_out_and_back() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_hvl.yaml"))
    assert result.passed, result.report()
    replies = _replies(result, 0) + _replies(result, 1)
    assert len(replies) == 22 and all(report == "OK" for _, report in replies)


@pytest.mark.scenario  # about 65 s of wall time (200 s simulated): `make scenarios`
@pytest.mark.timeout(400)
def test_hvtl_mission_two_tasks_on_two_maps() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_hvtl.yaml"))
    assert result.passed, result.report()
    assert result.steps[2].report == "OK"  # C: task 2 appended while task 1 runs
    replies = _replies(result, 3)
    assert len(replies) == 21 and all(report == "OK" for _, report in replies)
    assert [a for a, _ in replies[15:]] == [
        "SBC_TURN", "SBC_FOLLOW_CORRIDOR", "SBC_TURN", "SBC_MOVE_TO_CONTACT", "SBC_TURN",
        "SBC_WALL_FOLLOW"]


def test_impossible_requests_are_refused_with_a_message() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_bad_input.yaml"))
    assert result.passed, result.report()
    refused = [s for s in result.steps if s.report in ("INVALID_PARAMETER", "NO_PLAN")]
    assert len(refused) == len(result.steps) and all(s.detail for s in refused)
    assert "action 1 (move_to_contact)" in result.steps[7].detail


def test_an_abandoned_plan_stops_the_robot() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_abandon.yaml"))
    assert result.passed, result.report()
    aborted = result.steps[3]
    assert aborted.report == "ABORTED" and "SBC_WALL_FOLLOW" in aborted.detail


def test_lose_obstacles_then_maintain_position_until_abandoned() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_lose_maintain.yaml"))
    assert result.passed, result.report()
    assert result.steps[3].report == "ABORTED"
    assert re.findall(r"\d+ (SBC_[A-Z_]+) ([A-Z_]+)", result.steps[3].detail) == [
        ("SBC_LOSE_OBSTACLES", "OK"), ("SBC_MAINTAIN_POSITION", "ABORTED")]


def test_an_error_suspends_the_plan_and_resume_goes_on_after_it() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "sbc_suspend_resume.yaml"))
    assert result.passed, result.report()
    assert _replies(result, 0) == [("SBC_MOVE", "OK"), ("SBC_PARALLELIZE", "NO_WALL")]
    assert "no wall on the LEFT side; plan suspended" in result.steps[0].detail
    # resumed after the failed action 1: its action 2, then the appended action 3
    assert re.findall(r"(\d+) SBC_TURN OK", result.steps[2].detail) == ["2", "3"]


def _runtime(modules: list[str], start: tuple[float, float, float]) -> InProcessRuntime:
    return InProcessRuntime(load_scenario({
        "name": "sbc_probe", "world": str(SCENARIOS / "worlds" / "sbc_block.yaml"),
        "profile": str(SCENARIOS / "disc.yaml"),
        "start": {"x": start[0], "y": start[1], "theta": start[2]}, "modules": modules,
        "script": [{"sleep": 1.0}]}))


FOLLOW = SbcAction(kind="wall_follow", walls=[SbcWall(
    side="RIGHT", follow_distance=0.34, blind_length=3.0, search_length=1.0,
    vertex_type="CONVEX", vertex_angle=math.pi / 2, vertex_action="END_FOLLOW")])


@pytest.mark.timeout(120)
def test_plan_feedback_and_the_stop_request_brake_to_rest() -> None:
    runtime = _runtime(["loco", "us", "laser", "sbc"], (-0.3, 0.64, 0.0))
    try:
        client = ModuleClient(runtime.executive, "sbc")
        truth = PosterReader(runtime.executive, "/sim/truth", SimTruth, qos=STREAM_QOS)
        client.action_client("plan", SbcPlan)
        runtime.wait_wall(client.servers_ready, 10.0, "the sbc servers")
        runtime.run_for(0.2)
        plan = client.send("plan", SbcPlan, actions=[
            SbcAction(kind="move", legs=[SbcMoveLeg(length=0.3)]), FOLLOW])
        runtime.run_until(lambda: bool(plan.feedback) and plan.feedback[-1].index == 1
                          and truth.value is not None and truth.value.v > 0.2, 30.0,
                          "the wall follow at speed")
        stop = client.send("stop", Stop)
        runtime.run_until(stop.final, 10.0, "the stop reply")
        reply = plan.final.result()
        assert reply.report.name == "INTERRUPTED" and "stop" in reply.report.message
        assert [(a.action, a.report.name) for a in reply.result.actions] == [
            ("SBC_MOVE", "OK"), ("SBC_WALL_FOLLOW", "ABORTED")]
        assert stop.final.result().report.ok
        progress = [f for f in plan.feedback if f.action]  # the first is the intermediate reply
        indexes = [f.index for f in progress]
        assert indexes == sorted(indexes) and indexes[0] == 0
        assert next(f.action for f in progress if f.index == 1) == "SBC_WALL_FOLLOW"
        assert {f.action for f in progress} == {"SBC_MOVE", "SBC_WALL_FOLLOW"}
        assert {"STRAIGHT_1", "FOLLOW", "STOPPING"} <= {f.phase for f in progress}
        assert truth.value is not None
        assert abs(truth.value.v) < 0.02 and abs(truth.value.w) < 0.02
        here = (truth.value.x, truth.value.y)
        runtime.run_for(1.0)
        assert math.dist(here, (truth.value.x, truth.value.y)) < 0.005
        assert truth.value.collisions == 0
    finally:
        runtime.close()


@pytest.mark.timeout(120)
def test_a_sensor_going_stale_stops_the_robot_with_stale_poster() -> None:
    runtime = _runtime(["loco", "us", "laser", "sbc"], (0.0, 0.64, 0.0))
    try:
        client = ModuleClient(runtime.executive, "sbc")
        truth = PosterReader(runtime.executive, "/sim/truth", SimTruth, qos=STREAM_QOS)
        client.action_client("plan", SbcPlan)
        runtime.wait_wall(client.servers_ready, 10.0, "the sbc servers")
        runtime.run_for(0.2)
        plan = client.send("plan", SbcPlan, actions=[FOLLOW])
        runtime.run_until(lambda: truth.value is not None and truth.value.v > 0.2, 30.0,
                          "the wall follow at speed")
        samples: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=samples.append,
                     qos=STREAM_QOS)
        runtime.run.harness.remove(runtime.modules["laser"])  # /laser/segments ages
        removed = runtime.time
        runtime.run_until(plan.final, 10.0, "the final reply")
        reply = plan.final.result()
        assert reply.report.name == "STALE_POSTER"
        assert "/laser/segments" in reply.report.message
        # braking began within 0.5 s (sensor_brake_age 0.3 s + a scan and a period): 0.1 s
        # later the speed is down by more than a tenth of a second's worth of a_max (0.3)
        at_removal = next(abs(t.v) for t in samples if _stamp(t) >= removed)
        later = next(abs(t.v) for t in samples if _stamp(t) >= removed + 0.6)
        assert later < at_removal - 0.02, (at_removal, later)
        assert [a.report.name for a in reply.result.actions] == ["STALE_POSTER"]
        runtime.run_for(1.0)
        assert truth.value is not None and abs(truth.value.v) < 0.01
        assert truth.value.collisions == 0
    finally:
        runtime.close()


def _stamp(msg: Any) -> float:
    return float(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)


@pytest.mark.timeout(120)
def test_a_short_laser_gap_brakes_the_robot_and_the_wall_follow_carries_on() -> None:
    """The scans stop for 0.7 s (Laser alive, re-expressing its last scan): SBC brakes once
    the measures are sensor_brake_age old and, the scans back before sensor_timeout, the
    follow goes on to its vertex."""
    runtime = _runtime(["loco", "us", "laser", "sbc"], (0.0, 0.64, 0.0))
    try:
        client = ModuleClient(runtime.executive, "sbc")
        samples: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=samples.append,
                     qos=STREAM_QOS)
        client.action_client("plan", SbcPlan)
        runtime.wait_wall(client.servers_ready, 10.0, "the sbc servers")
        runtime.run_for(0.2)
        plan = client.send("plan", SbcPlan, actions=[FOLLOW])
        runtime.run_until(lambda: bool(samples) and samples[-1].v > 0.2, 30.0,
                          "the wall follow at speed")
        dropped = runtime.sensor_gap("scan", 0.7)
        runtime.run_until(plan.final, 60.0, "the final reply")
        reply = plan.final.result()
        assert reply.report.name == "OK", reply.report
        gap = [abs(t.v) for t in samples if dropped <= _stamp(t) <= dropped + 0.75]
        assert min(gap) < gap[0] - 0.3 * 0.15, gap  # braked for over 0.15 s at a_max
        assert runtime.modules["sbc"].driver.sensor_waits == 1
        assert samples[-1].collisions == 0
    finally:
        runtime.close()


def test_without_a_laser_nothing_moves() -> None:
    result = run_scenario(load_scenario({
        "name": "sbc_without_laser", "world": str(SCENARIOS / "worlds" / "sbc_block.yaml"),
        "profile": str(SCENARIOS / "disc.yaml"), "start": {"x": 0.5, "y": 1.3, "theta": -1.57},
        "modules": ["loco", "us", "sbc"],
        "script": [{"module": "sbc", "request": "move_to_contact",
                    "args": {"max_travel": 1.0, "contact_distance": 0.15, "tolerance": 0.1},
                    "timeout": 10, "expect": "STALE_POSTER"}],
        "expect": {"end_pose": {"x": 0.5, "y": 1.3, "tolerance": 0.005}},
    }))
    assert result.passed, result.report()
    assert "/laser/segments never received" in result.steps[0].detail
