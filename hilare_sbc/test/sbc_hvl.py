"""The HVL mission (fig. 4.8, tables 4.2-4.3) on the digest §5.4 synthetic world: the world,
the poses A and B and both plans, shared by the HVL and HVTL tests (imported by name)."""

import math

from hilare.models.geometry import Pose2D
from hilare_sbc.contact import MoveToContact
from hilare_sbc.free_space import Arc, Move, Turn
from hilare_sbc.harness import world_of
from hilare_sbc.status import Direction, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

_W3_START, _W3_END = (4.186, -5.440), (-16.0, -6.685)


def _note2_box() -> dict[str, object]:
    """The unmodelled 0.3 × 0.25 box attached to W3 at x = −5, 0.25 m into the corridor."""
    ux, uy = _W3_END[0] - _W3_START[0], _W3_END[1] - _W3_START[1]
    norm = math.hypot(ux, uy)
    ux, uy = ux / norm, uy / norm
    t = (-5.0 - _W3_START[0]) / ux
    on_wall = (_W3_START[0] + t * ux, _W3_START[1] + t * uy)
    south = (uy, -ux) if -ux < 0 else (-uy, ux)  # the wall normal into the corridor
    centre = [on_wall[0] + 0.125 * south[0], on_wall[1] + 0.125 * south[1]]
    return {"type": "box", "center": centre, "size": [0.3, 0.25],
            "yaw_deg": math.degrees(math.atan2(uy, ux)), "known": False}


HVL = world_of([
    {"type": "polygon", "points": [[-16.0, 0.0], [3.855, 0.0], [4.186, -5.44], [-16.0, -6.685]]},
    {"type": "polyline", "points": [[-3, 0], [-3, 4], [6.2, 4], [6.2, -6.562], [-5.0, -7.253],
                                    [-12.375, -7.708], [-12.375, -12]]},
    {"type": "polyline", "points": [[-15.0, -12], [-15.0, -7.870], [-16.0, -7.931]]},
    _note2_box(),
])
A = Pose2D(0.095, 2.428, math.pi)
B = (-13.909, -7.631, -2.260)
FWD = Direction.FORWARD
CONVEX, NONE = VertexType.CONVEX, VertexType.NONE
SWITCH, END = VertexAction.SWITCH_WALL, VertexAction.END_FOLLOW
# d_c = 0.15 instead of the printed 0.07 (digest §5.4 "known issue": the ideal turn and arc
# after an oblique 7 cm contact leave a disc robot ≈ 1 cm from the wall)
HVL_GO = (
    Move.of((1.58, 1.74)), Turn(0.87), MoveToContact(0.75, 0.15, 0.1, FWD), Turn(0.34),
    Arc(0.35, 1.05, FWD),
    WallFollow((OneWall(Side.RIGHT, 0.34, 2.6, 0.87, Vertex(CONVEX, 1.51, SWITCH)),
                OneWall(Side.RIGHT, 0.34, 5.22, 0.38, Vertex(CONVEX, 1.57, SWITCH)),
                OneWall(Side.RIGHT, 0.34, 0.29, 0.0, Vertex(NONE, 0.0, END)))),
    Arc(0.34, 1.05, FWD), Turn(0.43), MoveToContact(0.27, 0.15, 0.1, FWD), Turn(-0.43),
    Arc(-0.34, 1.05, FWD),
    WallFollow((OneWall(Side.LEFT, 0.34, 14.11, 2.70, Vertex(CONVEX, 1.57, END)),)),
    Move.of((0.0, 0.43)), Arc(0.34, 1.05, FWD), Move.of((0.02, 0.60), (0.46, 0.27)),
)
HVL_RETURN = (
    Turn(-2.60), MoveToContact(0.79, 0.21, 0.1, FWD), Turn(-0.75), Arc(-0.56, 1.05, FWD),
    WallFollow((OneWall(Side.LEFT, 0.34, 16.62, 1.57, Vertex(CONVEX, 1.57, SWITCH)),
                OneWall(Side.LEFT, 0.34, 4.83, 0.77, Vertex(CONVEX, 1.51, SWITCH)),
                OneWall(Side.LEFT, 0.34, 1.35, 0.0, Vertex(NONE, 0.0, END)))),
    Arc(-0.56, 1.05, FWD), Move.of((-0.22, 2.87)),
)
