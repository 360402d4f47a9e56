"""Mission HVTL (thesis fig. 4.9, digest §5.5) in the harness: one long trip planned on two
environment models, on the synthetic world ``scenarios/worlds/hvtl.yaml``.

Task 1 (map 1, the HVL world) is the HVL go plan from A to B; the controller starts it (S) and,
while it runs, sends task 2 (map 2, the side corridor below B and the room it opens into) with
C. Task 2 is planned in map 2's frame: its nominal poses are given there and mapped through the
frame's origin. The thesis prints no plan for HVTL; ours follows the HVL habits: turn down the
corridor, follow it, relocalise by a contact with its east wall (the hand-over uncertainty is
task 1's goal uncertainty), then follow that wall round the convex corner into the room and
along the room's top wall.

Also the digest's two variants: a failure in task 2 suspends the sequencer and is the reply
passed to the controller; an abandon (A) in the middle of a wall follow stops the robot by
damping only and replies ABORTED.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from sbc_hvl import HVL_GO, A, B

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare.models.world import World
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact
from hilare_sbc.corridor import FollowCorridor
from hilare_sbc.free_space import Turn
from hilare_sbc.harness import Harness, HarnessConfig, HarnessResult
from hilare_sbc.plan import Plan, PlanOutput, PlanStatus
from hilare_sbc.status import ActionStatus, Direction, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

WORLD = World.from_yaml(Path(__file__).resolve().parents[1] / "scenarios" / "worlds"
                        / "hvtl.yaml")
MAP2_ORIGIN = (-13.6875, -7.79)  # the corridor's mouth, in map 1 (axes parallel)
CONVEX, NONE = VertexType.CONVEX, VertexType.NONE
SWITCH, END = VertexAction.SWITCH_WALL, VertexAction.END_FOLLOW
# Task 2, in map 2: from B (heading -2.26) turn down the corridor (-π/2), follow it 1.6 m,
# turn 0.6 rad toward its east wall (x = 1.3125 in map 2), contact at 0.3 m, turn back, follow
# the wall on the left round the convex corner (1.3125, -4.21), Δθ = +π/2, then the room's top
# wall (y = -4.21) for 2.0 m. Window of the corner: the contact leaves the robot about 2.5 m
# above it; [1.0, 2.5] is its uncertainty after the contact.
TASK2 = (
    Turn(0.69), FollowCorridor(1.6), Turn(0.6),
    MoveToContact(1.6, 0.3, 0.1, Direction.FORWARD), Turn(-0.6),
    WallFollow((OneWall(Side.LEFT, 0.34, 1.0, 1.5, Vertex(CONVEX, 1.57, SWITCH)),
                OneWall(Side.LEFT, 0.34, 2.0, 0.0, Vertex(NONE, 0.0, END)))),
)
# nominal end in map 2: 2.0 m along the top wall from the corner's foot on the follow line
# (centre 0.34 + 0.3 = 0.64 below the wall), heading east
TASK2_END_MAP2 = (1.3125 + 2.0, -4.21 - 0.64, 0.0)
# the tail of the go plan (from abeam V4, digest §5.4 nominal trace) for the short variants
TAIL_START = Pose2D(-12.415, -7.069, -3.080)
TAIL = HVL_GO[12:]


def in_map1(p: tuple[float, float, float]) -> tuple[float, float, float]:
    """A map-2 pose in map 1 (the frames differ by a translation)."""
    return (p[0] + MAP2_ORIGIN[0], p[1] + MAP2_ORIGIN[1], p[2])


def _harness(profile: RobotProfile, plan: Plan, start: Pose2D, timeout: float = 600.0
             ) -> Harness:
    return Harness(WORLD, profile, plan, start, HarnessConfig(timeout=timeout))


class Controller:
    """The controller of fig. 4.2: sends task 2 with C once task 1 has reached ``at``."""

    def __init__(self, task2: tuple[object, ...], at: int) -> None:
        self.task2 = task2
        self.at = at
        self.sent_at: float | None = None
        self.sent_while = PlanStatus.IDLE

    def __call__(self, harness: Harness, out: PlanOutput) -> None:
        if self.sent_at is None and out.index >= self.at:
            self.sent_while = harness.plan.status
            harness.plan.append(self.task2, task="map2")
            self.sent_at = harness.time


@pytest.fixture(scope="module")
def hvtl(disc: RobotProfile) -> tuple[HarnessResult, Controller]:
    plan = Plan(RobotModel.from_profile(disc), requests=HVL_GO, task="map1")
    controller = Controller(TASK2, at=11)  # during the go plan's long corridor wall follow
    return _harness(disc, plan, A).run(controller), controller


def test_hvtl_every_action_replies_ok_without_collision(
        hvtl: tuple[HarnessResult, Controller]) -> None:
    result, controller = hvtl
    assert controller.sent_while is PlanStatus.RUNNING  # C while task 1 runs
    assert result.status is PlanStatus.DONE
    assert result.statuses == ["DONE"] * (len(HVL_GO) + len(TASK2))
    assert [r.task for r in result.reports] == ["map1"] * len(HVL_GO) + ["map2"] * len(TASK2)
    assert not result.collided
    assert result.min_clearance > 0.0


def test_hvtl_task2_follows_task1_with_no_gap(hvtl: tuple[HarnessResult, Controller]) -> None:
    result, _ = hvtl
    last1, first2 = result.reports[len(HVL_GO) - 1], result.reports[len(HVL_GO)]
    assert first2.start_time == last1.end_time
    assert first2.start_pose == last1.end_pose
    end1 = last1.end_pose  # ideal odometry: odometry = truth
    assert math.hypot(end1.x - B[0], end1.y - B[1]) <= 0.2  # task 1's goal (digest §5.4)


def test_hvtl_task2_contact_and_corner_within_their_tolerances(
        hvtl: tuple[HarnessResult, Controller]) -> None:
    result, _ = hvtl
    contact = result.reports[len(HVL_GO) + 3]
    assert contact.name == "SBC_MOVE_TO_CONTACT"
    assert contact.info["travelled"] <= 1.6
    assert abs(contact.info["distance"] - 0.3) <= 0.1
    follow = result.reports[-1].info
    assert 1.0 <= follow["vertex1_abscissa"] <= 2.5
    corner = in_map1((1.3125, -4.21, 0.0))
    assert math.dist((follow["vertex1_x"], follow["vertex1_y"]), corner[:2]) <= 0.1
    assert follow["min_switch_speed"] > 0.05  # the switch does not stop


def test_hvtl_ends_at_task2_goal(hvtl: tuple[HarnessResult, Controller]) -> None:
    result, _ = hvtl
    goal = in_map1(TASK2_END_MAP2)
    end = result.end_pose
    assert math.hypot(end.x - goal[0], end.y - goal[1]) <= 0.15
    assert abs(math.remainder(end.theta - goal[2], 2.0 * math.pi)) <= 0.1


def test_hvtl_a_failure_in_task2_suspends_the_sequencer_and_is_reported(
        disc: RobotProfile) -> None:
    # task 2 planned with the corner 3.0-3.5 m down the wall: it is 1.8 m down, so the laser
    # sees the wall end before the window opens (WALL_LOST, DERIVATIONS §5 "Openings")
    wrong = (*TASK2[:5], WallFollow((
        OneWall(Side.LEFT, 0.34, 3.0, 0.5, Vertex(CONVEX, 1.57, SWITCH)),
        OneWall(Side.LEFT, 0.34, 2.0, 0.0, Vertex(NONE, 0.0, END)))))
    plan = Plan(RobotModel.from_profile(disc), requests=TAIL, task="map1")
    result = _harness(disc, plan, TAIL_START, timeout=200.0).run(Controller(wrong, at=1))
    assert result.status is PlanStatus.SUSPENDED
    assert result.statuses == ["DONE"] * (len(TAIL) + 5) + [result.statuses[-1]]
    failed = result.reports[-1]
    assert failed.task == "map2" and failed.name == "SBC_WALL_FOLLOW"
    assert failed.status is ActionStatus.WALL_LOST
    assert "before L1 = 3.00 m" in str(failed.info["reason"])
    assert plan.index == len(plan) - 1  # kept its place: the controller may resume
    assert not result.collided
    assert abs(result.trace.v[-1]) < 0.02  # stopped before replying


def test_hvtl_abandon_during_a_wall_follow_stops_by_damping_and_replies_aborted(
        disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=TAIL, task="map1")
    controller = Controller(TASK2, at=1)
    abandoned: list[float] = []

    def executive(harness: Harness, out: PlanOutput) -> None:
        controller(harness, out)
        if (not abandoned and out.name == "SBC_WALL_FOLLOW" and out.phase == "FOLLOW"
                and harness.state.v > 0.25):
            harness.plan.abandon()
            abandoned.append(harness.time)

    result = _harness(disc, plan, TAIL_START, timeout=200.0).run(executive)
    assert abandoned, "the wall follow never reached 0.25 m/s"
    assert result.status is PlanStatus.ABANDONED
    assert result.reports[-1].status is ActionStatus.ABORTED
    assert result.reports[-1].name == "SBC_WALL_FOLLOW"
    after = result.trace.t > abandoned[0]
    v = result.trace.v[after]
    assert np.all(np.diff(np.abs(v)) <= 1e-9)  # the speed only decreases: damping only
    assert abs(v[-1]) < 0.02 and abs(result.trace.w[-1]) < 0.02
    assert not result.collided
