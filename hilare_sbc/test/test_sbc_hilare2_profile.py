"""The rectangular Hilare2 profile (0.90 x 0.75 m, src/hilare/.../profiles/hilare2.yaml) on
the contact, parallelize and wall-chain plan, with the gains tuned on the disc (digest §5)."""

import math

import numpy as np
import pytest
from sbc_scenarios import run

from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare_sbc.contact import MoveToContact
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.status import Direction, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

BLOCK = [{"type": "polygon", "points": [[-2, -3.2], [4, -3.2], [4, 0], [-2, 0]]}]
CHAIN = WallFollow((
    OneWall(Side.RIGHT, 0.34, 3.0, 1.0,
            Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.SWITCH_WALL)),
    OneWall(Side.RIGHT, 0.34, 2.0, 0.0, Vertex(VertexType.NONE, 0.0, VertexAction.END_FOLLOW)),
))


def test_rectangular_hilare2_contact_parallelize_and_wall_chain() -> None:
    hilare2 = load_profile("hilare2")
    half_width = 0.375
    # the corners sweep 0.586 m turning on the spot, 0.136 m beyond the front: contact at
    # 0.25 m leaves 0.11 m for the parallelize rotation
    sweep = float(np.max(np.hypot(hilare2.footprint[:, 0], hilare2.footprint[:, 1])))
    assert sweep == pytest.approx(math.hypot(0.45, 0.375))
    plan = [MoveToContact(1.0, 0.25, 0.1, Direction.FORWARD), Parallelize(0.6, Side.RIGHT),
            CHAIN]
    result = run(hilare2, BLOCK, plan, Pose2D(0.5, 1.45, -math.pi / 2))
    assert result.statuses == ["DONE"] * 3
    assert not result.collided
    contact = result.reports[0].info["distance"]
    assert abs(contact - 0.25) <= 0.1
    rotation = result.trace.clearance[result.trace.where(1)]
    # a pure rotation at the contact pose: the corners come within front + d_c − sweep
    assert float(np.min(rotation)) == pytest.approx(0.45 + contact - sweep, abs=0.01)
    assert result.min_clearance >= 0.1
    follow = result.reports[2].info
    assert math.dist((follow["vertex1_x"], follow["vertex1_y"]), (4.0, 0.0)) <= 0.05
    assert abs(follow["distance"] - (0.34 + half_width)) <= 0.06  # the follow line
    end = result.end_pose
    assert math.dist((end.x, end.y), (4.0 + 0.34 + half_width, -2.0)) <= 0.1
    assert abs(math.remainder(end.theta + math.pi / 2, 2 * math.pi)) <= 0.1
