"""The SBCM sequencer (§4.2): start, concatenate, abandon, suspend on error, per-action reports."""

import math

import numpy as np
import pytest
from sbc_scenarios import segment

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact
from hilare_sbc.free_space import Move, Turn
from hilare_sbc.harness import Harness, HarnessConfig, world_of
from hilare_sbc.plan import Plan, PlanOutput, PlanStatus
from hilare_sbc.status import ActionStatus, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

WORLD = world_of([segment(-1.0, 0.0, 14.0, 0.0)])


START = Pose2D(0.0, 0.8, 0.0)


def harness(profile: RobotProfile, plan: Plan, start: Pose2D = START) -> Harness:
    return Harness(WORLD, profile, plan, start, HarnessConfig(timeout=90.0))


def test_actions_run_in_order_without_gaps(disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=[Turn(0.5), Move.of((-0.5, 0.5)),
                                                         Turn(-0.3)], task="map1")
    result = harness(disc, plan).run()
    assert result.status is PlanStatus.DONE
    assert [r.index for r in result.reports] == [0, 1, 2]
    assert [r.name for r in result.reports] == ["SBC_TURN", "SBC_MOVE", "SBC_TURN"]
    assert all(r.task == "map1" for r in result.reports)
    for before, after in zip(result.reports, result.reports[1:], strict=False):
        assert after.start_time == before.end_time  # the next action starts in the same cycle
        assert after.start_pose == before.end_pose


def test_error_reply_suspends_and_resume_goes_on(disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=[
        MoveToContact(0.5, 0.3, 0.05),  # the wall beside in the sector is out of reach
        Turn(math.pi / 2),
    ])
    h = harness(disc, plan)
    result = h.run()
    assert result.status is PlanStatus.SUSPENDED
    assert [r.status for r in result.reports] == [ActionStatus.MAX_DISTANCE]
    assert plan.progress()[:2] == (0, "SBC_MOVE_TO_CONTACT")
    out = h.step()  # suspended: the robot is held still
    assert (out.v, out.w, out.status) == (0.0, 0.0, PlanStatus.SUSPENDED)
    with pytest.raises(ValueError, match="already started"):
        plan.start(Pose2D(), 0.0)
    plan.resume()
    result = h.run()
    assert result.status is PlanStatus.DONE
    assert result.reports[-1].name == "SBC_TURN"
    assert result.reports[-1].status is ActionStatus.DONE
    with pytest.raises(ValueError, match="only a suspended plan"):
        plan.resume()


def test_concatenate_while_running_and_after_done(disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=[Turn(1.0)], task="task1")
    h = harness(disc, plan)
    appended = []

    def controller(_: Harness, out: PlanOutput) -> None:
        if out.phase == "TURN" and not appended:
            plan.append([Turn(-1.0)], task="task2")  # C while task 1 runs
            appended.append(True)

    result = h.run(controller)
    assert result.status is PlanStatus.DONE
    assert [r.task for r in result.reports] == ["task1", "task2"]
    assert result.end_pose.theta == pytest.approx(0.0, abs=0.01)
    plan.append([Turn(0.5)], task="task3")  # after the end: the plan runs again
    assert plan.status is PlanStatus.RUNNING
    result = h.run()
    assert result.status is PlanStatus.DONE
    assert result.reports[-1].task == "task3"


def test_abandon_mid_wall_follow_stops_by_damping_and_reports_aborted(
        disc: RobotProfile) -> None:
    end = Vertex(VertexType.NONE, 0.0, VertexAction.END_FOLLOW)
    plan = Plan(RobotModel.from_profile(disc), requests=[
        WallFollow((OneWall(Side.RIGHT, 0.5, 10.0, 0.0, end),)), Turn(1.0)])
    h = harness(disc, plan)
    abandoned_at: list[float] = []

    def controller(harness_: Harness, out: PlanOutput) -> None:
        if not abandoned_at and harness_.time > 8.0:
            plan.abandon()  # A
            abandoned_at.append(harness_.time)

    result = h.run(controller)
    assert result.status is PlanStatus.ABANDONED
    assert [r.status for r in result.reports] == [ActionStatus.ABORTED]
    tr = result.trace
    after = tr.t > abandoned_at[0]
    speeds = np.abs(tr.v[after])
    assert speeds[0] > 0.2  # it was moving
    assert np.all(np.diff(speeds) <= 1e-9)  # then only slowed down
    assert speeds[-1] == 0.0
    assert "STOPPING" in tr.phase
    assert len(plan.reports) == 1  # the Turn was dropped
    with pytest.raises(ValueError, match="abandoned"):
        plan.append([Turn(1.0)])


def test_collisions_are_detected_and_refused(disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=[Move.of((-math.pi / 2, 2.0))])
    result = harness(disc, plan).run()
    assert result.collided
    assert result.collisions > 0
    assert result.min_clearance == pytest.approx(0.0, abs=0.02)
    assert float(result.trace.y.min()) >= 0.3 - 0.02  # the body never went through the wall
