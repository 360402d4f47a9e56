"""Percepts, task-object masks, repulsion, wall tracking and vertex detection on synthetic data."""

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.body import RobotModel
from hilare_sbc.observation import Observation, PerceivedSegments, SonarEchoes
from hilare_sbc.perception import (
    LASER,
    SONAR,
    Line,
    PerceptionParams,
    RepulsionParams,
    WallParams,
    WallTracker,
    build_percept,
    repulsion,
    side_candidates,
    task_object_masks,
)
from hilare_sbc.vertex import (
    VertexParams,
    concave_vertex,
    laser_convex_vertex,
    side_sonars,
    sonar_convex_vertex,
)


@pytest.fixture(scope="module")
def model(disc: RobotProfile) -> RobotModel:
    return RobotModel.from_profile(disc)


def ring(disc: RobotProfile) -> np.ndarray:
    specs = sorted(disc.sonars, key=lambda s: s.index)
    return np.array([[s.mount.x, s.mount.y, s.mount.theta] for s in specs])


def right_wall_echoes(poses: np.ndarray, wall_y: float, end_x: float = math.inf) -> np.ndarray:
    """Ranges of sensors facing -y to a wall y = wall_y that stops at x = end_x."""
    ranges = np.full(poses.shape[0], np.inf)
    facing = np.abs(poses[:, 2] + math.pi / 2) < 1e-6
    ranges[facing] = poses[facing, 1] - wall_y
    ranges[facing & (poses[:, 0] > end_x)] = np.inf
    return ranges


def test_percept_drops_echoes_explained_by_a_segment(disc: RobotProfile,
                                                     model: RobotModel) -> None:
    poses = ring(disc)
    ranges = right_wall_echoes(poses, -0.8)
    ranges[0] = 1.0  # a front sensor sees something of its own
    echoes = SonarEchoes(ranges, np.isfinite(ranges), poses)
    laser = PerceivedSegments(np.array([[[-3.0, -0.8], [3.0, -0.8]]]))
    percept = build_percept(Observation(Pose2D(), sonar=echoes, laser=laser), model,
                            PerceptionParams())
    assert percept.segments.shape[0] == 1
    assert percept.source.tolist() == [LASER]
    assert percept.points.shape[0] == 1  # only the unexplained echo remains a point
    assert percept.pt_source.tolist() == [SONAR]
    assert percept.seg_distance[0] == pytest.approx(0.5, abs=1e-3)


def test_task_object_masks_keep_only_the_other_obstacles(model: RobotModel) -> None:
    laser = PerceivedSegments(
        np.array([[[-3.0, -0.8], [3.0, -0.8]],  # the wall
                  [[0.5, -0.75], [1.0, -0.72]],  # a piece of it
                  [[1.0, 0.5], [1.0, 1.0]]]),  # something else
        np.array([[2.0, -0.78], [0.8, 0.6]]),
    )
    percept = build_percept(Observation(Pose2D(), laser=laser), model, PerceptionParams())
    keep_seg, keep_pt = task_object_masks(percept, [np.array([[-3.0, -0.8], [3.0, -0.8]])],
                                          PerceptionParams())
    assert keep_seg.tolist() == [False, False, True]
    assert keep_pt.tolist() == [False, True]


def test_repulsion_pushes_away_from_kept_obstacles_only(model: RobotModel) -> None:
    laser = PerceivedSegments(np.array([[[-1.0, 0.5], [1.0, 0.5]]]))  # 0.2 from the body, left
    percept = build_percept(Observation(Pose2D(), laser=laser), model, PerceptionParams())
    params = RepulsionParams()
    force, torque, nearest = repulsion(percept, params)
    assert force[1] < 0.0 and abs(force[0]) < 1e-9  # pushed to the right
    assert torque == pytest.approx(0.0, abs=1e-12)  # parallel: nothing to steer
    assert nearest == pytest.approx(0.2, abs=1e-3)
    none, _, far = repulsion(percept, params, keep_segments=np.array([False]))
    assert np.all(none == 0.0) and far == math.inf
    assert params.k1 == pytest.approx(params.k2 * (math.pi * params.d0 * params.non_collision
                                                    / 2) ** 2)
    with pytest.raises(ValueError, match="non_collision"):
        RepulsionParams(d0=0.3, non_collision=0.5)


def test_side_candidates_take_walls_whose_normal_points_at_the_side(model: RobotModel) -> None:
    laser = PerceivedSegments(np.array([
        [[0.45, -3.0], [0.45, 3.0]],  # in front: its foot is straight ahead
        [[-1.0, -0.9], [2.0, -0.9]],  # on the right
    ]))
    percept = build_percept(Observation(Pose2D(), laser=laser), model, PerceptionParams())
    idx, dist = side_candidates(percept, -1.0, WallParams())
    assert idx.tolist() == [1]
    assert dist[0] == pytest.approx(0.9)
    assert side_candidates(percept, 1.0, WallParams())[0].size == 0


def test_wall_tracker_merges_openings_up_to_max_opening(model: RobotModel) -> None:
    pieces = np.array([[[0.3, -0.8], [2.0, -0.8]], [[2.6, -0.8], [5.0, -0.8]]])
    percept = build_percept(Observation(Pose2D(), laser=PerceivedSegments(pieces)), model,
                            PerceptionParams())
    wide = WallTracker(-1.0, WallParams(), max_opening=1.0).acquire(percept, Pose2D())
    narrow = WallTracker(-1.0, WallParams(), max_opening=0.3).acquire(percept, Pose2D())
    assert wide is not None and narrow is not None
    assert wide.laser_extent == pytest.approx((0.3, 5.0), abs=1e-6)
    assert narrow.laser_extent == pytest.approx((0.3, 2.0), abs=1e-6)
    assert len(narrow.laser_intervals) == 2
    assert wide.line.direction == pytest.approx([1.0, 0.0])
    # the estimate follows the robot by odometry when nothing matches
    tracker = WallTracker(-1.0, WallParams(), max_opening=1.0)
    tracker.acquire(percept, Pose2D())
    empty = build_percept(Observation(Pose2D(1.0, 0.0, 0.0)), model, PerceptionParams())
    view = tracker.update(empty, Pose2D(1.0, 0.0, 0.0))
    assert view is not None and not view.seen
    assert view.line.signed_offset(np.zeros(2)) == pytest.approx(0.8)


def test_laser_convex_vertex_is_the_wall_end_within_range(model: RobotModel) -> None:
    params = VertexParams()
    for end_x, expected in ((3.0, True), (7.0, False)):
        wall = PerceivedSegments(np.array([[[0.3, -0.8], [end_x, -0.8]]]))
        percept = build_percept(Observation(Pose2D(), laser=wall), model, PerceptionParams())
        view = WallTracker(-1.0, WallParams(), 1.0).acquire(percept, Pose2D())
        assert view is not None
        vertex = laser_convex_vertex(view, params)
        assert (vertex is not None) is expected
        if vertex is not None:
            assert vertex == pytest.approx([end_x, -0.8])


def test_sonar_monitoring_finds_the_corner_behind_the_foremost_cone(disc: RobotProfile) -> None:
    poses = ring(disc)
    params = VertexParams()
    line = Line(np.array([0.0, -0.64]), np.array([1.0, 0.0]))
    side = side_sonars(SonarEchoes(np.ones(32), np.ones(32, bool), poses), -1.0, params)
    assert side.size == 8
    assert np.all(np.diff(poses[side, 0]) < 0.0)  # foremost first
    still_on = SonarEchoes(r := right_wall_echoes(poses, -0.64), np.isfinite(r), poses)
    assert sonar_convex_vertex(still_on, line, -1.0, params) is None
    front_x = float(poses[side[0], 0])
    past = right_wall_echoes(poses, -0.64, end_x=front_x - 0.01)
    lost = SonarEchoes(past, np.isfinite(past), poses, cone_half_angle=math.radians(15.0))
    vertex = sonar_convex_vertex(lost, line, -1.0, params)
    assert vertex is not None
    expected_x = front_x - (0.64 - 0.3) * math.tan(math.radians(15.0))
    assert vertex == pytest.approx([expected_x, -0.64], abs=1e-6)


def test_concave_vertex_is_the_intersection_with_the_frontal_wall(model: RobotModel) -> None:
    segs = np.array([[[0.3, -0.64], [3.5, -0.64]], [[3.5, -0.64], [3.5, 3.0]],
                     [[5.0, -2.0], [5.0, -0.7]]])  # the last one goes away: not inside
    percept = build_percept(Observation(Pose2D(), laser=PerceivedSegments(segs)), model,
                            PerceptionParams())
    line = Line(np.array([0.0, -0.64]), np.array([1.0, 0.0]))
    exclude = np.array([True, False, False])
    corner = concave_vertex(percept, line, -1.0, exclude, VertexParams())
    assert corner is not None
    assert corner.vertex == pytest.approx([3.5, -0.64])
    assert corner.frontal.direction == pytest.approx([0.0, 1.0])  # oriented onward
    assert corner.angle == pytest.approx(math.pi / 2)
    assert corner.segment_index == 1
