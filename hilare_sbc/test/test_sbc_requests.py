"""Request validation: impossible parameters give a ValueError that says what is wrong."""

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact
from hilare_sbc.corridor import FollowCorridor
from hilare_sbc.free_space import Arc, Move, MoveLeg, Turn, TurnAction
from hilare_sbc.harness import circular_profile
from hilare_sbc.observation import Observation, PerceivedSegments, SonarEchoes
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.plan import Plan, make_action
from hilare_sbc.status import Direction, Side, VertexAction, VertexType
from hilare_sbc.tunables import ContactGains, Tunables, WallFollowGains
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

END = Vertex(VertexType.NONE, 0.0, VertexAction.END_FOLLOW)
SWITCH = Vertex(VertexType.CONVEX, 1.57, VertexAction.SWITCH_WALL)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Turn(math.nan), "Turn dtheta must be finite"),
        (lambda: Move(()), "at least one leg"),
        (lambda: MoveLeg(0.1, math.inf), "Move length must be finite"),
        (lambda: Arc(0.0, 1.0), "must not be 0"),
        (lambda: Arc(0.5, -1.0), "Arc radius must be > 0"),
        (lambda: Arc(0.5, 1.0, "FORWARD"), "FORWARD or BACKWARD"),  # type: ignore[arg-type]
        (lambda: MoveToContact(-1.0, 0.1, 0.1), r"max_travel \(L_max\) must be > 0"),
        (lambda: MoveToContact(1.0, 0.0, 0.1), r"contact_distance \(d_c\) must be > 0"),
        (lambda: MoveToContact(1.0, 0.1, -0.1), r"tolerance \(Δd\) must be >= 0"),
        (lambda: MoveToContact(1.0, 0.1, 0.1, blind_travel=0.0), "L_blind"),
        (lambda: MoveToContact(1.0, 0.1, 0.1, sector_half_angle=2.0), "<= π/2"),
        (lambda: Parallelize(0.6, "RIGHT"), "LEFT or RIGHT"),  # type: ignore[arg-type]
        (lambda: Parallelize(7.0, Side.RIGHT), "2π"),
        (lambda: OneWall(Side.RIGHT, -0.3, 1.0, 1.0, END), r"follow_distance \(d_w\)"),
        (lambda: OneWall(Side.RIGHT, 0.3, -1.0, 1.0, END), r"blind_length \(L1\)"),
        (lambda: OneWall(Side.RIGHT, 0.3, 1.0, -1.0, END), r"search_length \(L2\)"),
        (lambda: OneWall("UP", 0.3, 1.0, 1.0, END), "LEFT or RIGHT"),  # type: ignore[arg-type]
        (lambda: OneWall.from_window(Side.RIGHT, 0.3, 3.0, 2.0), "must not be before"),
        (lambda: Vertex(VertexType.NONE, 0.0, VertexAction.SWITCH_WALL), "cannot SWITCH_WALL"),
        (lambda: Vertex(VertexType.CONVEX, 0.0, VertexAction.SWITCH_WALL), "needs the angle"),
        (lambda: Vertex(VertexType.CONVEX, 1.0, VertexAction.SWITCH_SIDE), "type NONE"),
        (lambda: Vertex(VertexType.CONVEX, 4.0, VertexAction.END_FOLLOW), "< π"),
        (lambda: WallFollow(()), "at least one wall"),
        (lambda: WallFollow((OneWall(Side.RIGHT, 0.3, 1.0, 1.0, SWITCH),)), "last wall"),
        (lambda: WallFollow((OneWall(Side.RIGHT, 0.3, 1.0, 1.0, END),
                             OneWall(Side.RIGHT, 0.3, 1.0, 1.0, END))), "only allowed on the last"),
        (lambda: WallFollow((OneWall(Side.RIGHT, 0.3, 1.0, 1.0, SWITCH),
                             OneWall(Side.LEFT, 0.3, 1.0, 1.0, END))), "keeps the side"),
        (lambda: WallFollow((OneWall(Side.RIGHT, 0.3, 1.0, 1.0, END),), max_opening=-1.0),
         "max_opening must be >= 0"),
        (lambda: FollowCorridor(0.0), "length must be > 0"),
        (lambda: ContactGains(damping=0.0), "damping must be finite and > 0"),
        (lambda: WallFollowGains(k_y=-1.0), "k_y"),
    ],
)
def test_impossible_parameters_are_refused_with_a_clear_message(build, message) -> None:
    with pytest.raises(ValueError, match=message):
        build()


def test_thesis_plan_values_are_accepted() -> None:
    # table 4.2 prints L2 < L1 (a length, not an end abscissa): the request accepts it
    wall = OneWall(Side.RIGHT, 0.34, 2.6, 0.87, Vertex(VertexType.CONVEX, 1.51,
                                                        VertexAction.SWITCH_WALL))
    assert wall.window == pytest.approx((2.6, 3.47))
    assert OneWall.from_window(Side.LEFT, 0.34, 14.11, 16.81).search_length == pytest.approx(2.7)
    assert MoveToContact(0.75, 0.07, 0.1, Direction.FORWARD).max_travel == 0.75


def test_observation_validates_its_arrays() -> None:
    poses = np.zeros((3, 3))
    with pytest.raises(ValueError, match=r"sensor_poses must have shape \(2, 3\)"):
        SonarEchoes(np.ones(2), np.ones(2, bool), poses)
    with pytest.raises(ValueError, match="valid must have 3 entries"):
        SonarEchoes(np.ones(3), np.ones(2, bool), poses)
    with pytest.raises(ValueError, match="segments must have shape"):
        PerceivedSegments(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        PerceivedSegments(np.full((1, 2, 2), np.nan))
    with pytest.raises(ValueError, match="pose must be finite"):
        Observation(Pose2D(math.nan, 0.0, 0.0))
    echoes = SonarEchoes(np.array([1.0, np.inf, -1.0]), np.ones(3, bool), poses, range_max=4.0)
    assert echoes.valid.tolist() == [True, False, False]  # REP-117 values are just not valid
    assert np.isnan(echoes.points[1]).all()


def test_actions_refuse_bad_cycles_and_unknown_requests() -> None:
    model = RobotModel.from_profile(circular_profile())
    action = TurnAction(Turn(1.0), model, Tunables())
    with pytest.raises(RuntimeError, match="before start"):
        action.step(Observation(Pose2D()), 0.05, 0.0)
    action.start(Pose2D(), 0.0)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        action.step(Observation(Pose2D()), 0.0, 0.0)
    with pytest.raises(ValueError, match="unknown SBC request"):
        make_action("SBC_TURN", model)
    plan = Plan(model)
    with pytest.raises(ValueError, match="unknown SBC request"):
        plan.append([Turn(1.0), 42])
    assert len(plan) == 0  # nothing appended
    with pytest.raises(ValueError, match="empty plan"):
        plan.start(Pose2D(), 0.0)
