"""Convex vertex detection with the servoed laser (annex B.3 method 2, hilare_sbc.servoed):
the search alone against the exact ray caster, then in the closed loop (WC-1 with the sonar
ring for the wall and one servoed shot per cycle for the vertex)."""

import math
from typing import Any, Optional

import numpy as np
import pytest
from sbc_scenarios import run

from hilare.models import raycast
from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.harness import HarnessConfig, world_of
from hilare_sbc.observation import LaserShot
from hilare_sbc.perception import Line
from hilare_sbc.servoed import ServoedParams, ServoedVertexSearch
from hilare_sbc.status import Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, VertexDetection, WallFollow

MOUNT = Pose2D(0.25, 0.0, 0.0)  # the disc's laser


def block(x0: float, x1: float) -> dict[str, Any]:
    """A block whose top side y = 0 runs from x0 to x1 (convex ends)."""
    return {"type": "polygon", "points": [[x0, -2], [x1, -2], [x1, 0], [x0, 0]]}


def drive_along(obstacles: list[dict[str, Any]], until: float = 4.0
                ) -> tuple[Optional[FloatArray], float, int]:
    """The robot slides along y = 0.64 at 0.3 m/s (the wall y = 0 on its right, its line
    known exactly); one shot per 50 ms cycle. Returns (vertex found, robot x then, shots)."""
    world = world_of(obstacles)
    search = ServoedVertexSearch(MOUNT)
    wall = Line(np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    shot: Optional[LaserShot] = None
    x = -1.0
    while x < until:
        pose = Pose2D(x, 0.64, 0.0)
        seen = wall.in_frame_of(pose)
        found = search.update(shot, seen, pose)
        if found is not None:
            return pose.transform_points(found), x, search.shots
        azimuth = search.aim(seen, pose)
        assert azimuth is not None
        laser = pose.compose(MOUNT)
        hits = raycast.cast(np.array([laser.x, laser.y]), [laser.theta + azimuth],
                            world.segments(0.0), 8.0)
        shot = LaserShot(azimuth, float(hits.ranges[0]), pose)
        x += 0.3 * 0.05
    return None, x, search.shots


def test_the_wall_end_is_bracketed_to_the_resolution_well_ahead() -> None:
    vertex, x, shots = drive_along([block(-3.0, 3.0)])
    assert vertex is not None
    np.testing.assert_allclose(vertex, [3.0, 0.0], atol=ServoedParams().resolution)
    assert x <= 0.0  # located with the corner still ≥ 3 m ahead of the robot centre
    assert shots <= 20


def test_an_opening_narrower_than_max_opening_is_not_an_end() -> None:
    # a 0.2 m gap at x in [1.0, 1.2] (max_opening 0.3), a wider one (0.6 m) ends the wall
    narrow, _, _ = drive_along([block(-3.0, 1.0), block(1.2, 3.0)])
    assert narrow is not None
    np.testing.assert_allclose(narrow, [3.0, 0.0], atol=0.02)
    wide, _, _ = drive_along([block(-3.0, 1.0), block(1.6, 3.0)])
    assert wide is not None
    np.testing.assert_allclose(wide, [1.0, 0.0], atol=0.02)


def test_the_range_limit_is_not_taken_for_an_end() -> None:
    vertex, x, shots = drive_along([{"type": "segment", "points": [[-3, 0], [20, 0]]}])
    assert vertex is None and x >= 4.0 and shots > 300


def test_an_obstacle_in_front_of_the_wall_is_no_evidence() -> None:
    # a post 0.3 m off the wall at x = 1.5 intercepts some shots (returns in front of the line)
    post = {"type": "box", "center": [1.5, 0.3], "size": [0.1, 0.1]}
    vertex, _, _ = drive_along([block(-3.0, 3.0), post])
    assert vertex is not None
    np.testing.assert_allclose(vertex, [3.0, 0.0], atol=0.02)


def test_wc1_with_the_sonar_wall_and_servoed_shots(disc: RobotProfile) -> None:
    chain = WallFollow((
        OneWall(Side.RIGHT, 0.34, 3.0, 1.0,
                Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.SWITCH_WALL)),
        OneWall(Side.RIGHT, 0.34, 2.8, 0.8,
                Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.END_FOLLOW)),
    ), vertex_detection=VertexDetection.SERVOED)
    result = run(disc, [{"type": "polygon", "points": [[-2, -3.2], [4, -3.2], [4, 0],
                                                        [-2, 0]]}],
                 [chain], Pose2D(0.5, 0.64, 0.0), use_laser=False, servoed_laser=True)
    assert result.statuses == ["DONE"]
    assert not result.collided and result.min_clearance > 0.25
    info = result.reports[0].info
    assert info["vertex1_source"] == info["vertex2_source"] == "servoed"
    assert math.dist((info["vertex1_x"], info["vertex1_y"]), (4.0, 0.0)) <= 0.05
    assert math.dist((info["vertex2_x"], info["vertex2_y"]), (4.0, -3.2)) <= 0.05
    assert 3.0 <= info["vertex1_abscissa"] <= 4.0 and 2.8 <= info["vertex2_abscissa"] <= 3.6
    assert info["min_switch_speed"] > 0.05
    end = result.end_pose
    assert math.dist((end.x, end.y), (4.64, -3.2)) <= 0.05
    first = next(k for k, i in enumerate(result.trace.info) if "vertex1_x" in i)
    assert result.trace.x[first] <= 2.0  # located ≥ 2 m before the corner comes abeam


def test_servoed_inputs_are_validated() -> None:
    with pytest.raises(ValueError, match="shot range must be > 0"):
        LaserShot(0.0, -1.0, Pose2D())
    with pytest.raises(ValueError, match="shot azimuth must be finite"):
        LaserShot(math.nan, 1.0, Pose2D())
    with pytest.raises(ValueError, match="resolution must be below the step"):
        ServoedParams(step=0.01, resolution=0.02)
    with pytest.raises(ValueError, match="servoed_laser replaces the laser scans"):
        HarnessConfig(servoed_laser=True)
