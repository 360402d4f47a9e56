"""Map-frame geometry of the viz package against hand-computed cases (no ROS)."""

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare.models.world import World
from hilare.viz.scene import (
    BandSample,
    ForceSample,
    PoseLookup,
    PoseTrack,
    RangeSample,
    ScanSample,
    SegmentsSample,
    WorldSketch,
    band_in_map,
    circle,
    force_in_map,
    scan_in_map,
    scan_points,
    segments_in_map,
    segments_to_map,
    sonar_cone,
    sonar_cones,
    sonar_in_map,
)

QUARTER = math.pi / 2.0


def test_pose_track_interpolates_position_and_heading_the_short_way() -> None:
    track = PoseTrack.from_samples([1.0, 0.0], [[2.0, 0.0, -3.0], [0.0, 0.0, 3.0]])
    assert track.times.tolist() == [0.0, 1.0]  # sorted by date
    mid = track.at(0.5, max_gap=1.0)
    assert mid is not None
    assert mid.x == pytest.approx(1.0)
    # 3.0 -> -3.0 rad is a turn of 2π - 6 through ±π, not of -6 rad through 0
    assert abs(mid.theta) == pytest.approx(math.pi, abs=1e-9)


def test_pose_track_refuses_dates_far_from_every_sample() -> None:
    track = PoseTrack.from_samples([0.0, 0.05, 2.0], np.zeros((3, 3)))
    assert track.at(0.2, max_gap=0.25) is not None  # 0.15 s after a sample
    assert track.at(1.0, max_gap=0.25) is None  # inside a 1.95 s hole
    assert track.at(-1.0) is None
    assert track.at(2.1) is not None  # held at the last sample within the gap
    assert PoseTrack.empty().at(0.0) is None


def test_pose_track_bad_input() -> None:
    with pytest.raises(ValueError, match="poses"):
        PoseTrack.from_samples([0.0, 1.0], [[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="finite"):
        PoseTrack.from_samples([0.0], [[math.nan, 0.0, 0.0]])
    with pytest.raises(ValueError, match="max_gap"):
        PoseTrack.empty().at(0.0, max_gap=-1.0)


def test_scan_points_apply_mount_and_robot_pose_and_drop_invalid_ranges() -> None:
    robot = Pose2D(1.0, 2.0, QUARTER)  # facing +y
    mount = Pose2D(0.3, 0.0, 0.0)  # laser 0.3 m ahead of base_link
    ranges = [1.0, math.inf, 2.0, math.nan, 0.01]  # beams at -90°, -45°, 0°, 45°, 90°
    pts = scan_points(ranges, -QUARTER, QUARTER / 2.0, 0.1, 8.0, robot, mount)
    # laser at (1, 2.3) facing +y: the -90° beam points to +x, the 0° beam to +y
    assert pts == pytest.approx(np.array([[2.0, 2.3], [1.0, 4.3]]))


def test_scan_points_bad_input() -> None:
    with pytest.raises(ValueError, match="angle_increment"):
        scan_points([1.0], 0.0, 0.0, 0.1, 8.0, Pose2D(), Pose2D())
    with pytest.raises(ValueError, match="one-dimensional"):
        scan_points([[1.0]], 0.0, 0.1, 0.1, 8.0, Pose2D(), Pose2D())


def test_sonar_cone_is_a_sector_at_the_echo_distance() -> None:
    cone = sonar_cone(Pose2D(1.0, 1.0, QUARTER), 2.0, math.radians(15.0), arc_points=3)
    assert cone[0] == pytest.approx([1.0, 1.0])  # apex at the sensor
    assert np.hypot(*(cone[1:] - [1.0, 1.0]).T) == pytest.approx([2.0, 2.0, 2.0])
    assert cone[2] == pytest.approx([1.0, 3.0])  # the axis point, along +y
    edge = math.atan2(cone[1][1] - 1.0, cone[1][0] - 1.0)
    assert edge == pytest.approx(QUARTER - math.radians(15.0))


@pytest.mark.parametrize(("distance", "half", "match"), [
    (math.inf, 0.2, "distance"), (0.0, 0.2, "distance"), (1.0, 0.0, "half-angle"),
    (1.0, 2.0, "half-angle")])
def test_sonar_cone_bad_input(distance: float, half: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        sonar_cone(Pose2D(), distance, half)


def test_sonar_cones_skip_readings_without_echo() -> None:
    mounts = [Pose2D(0.45, 0.0, 0.0), Pose2D(0.0, 0.375, QUARTER), Pose2D(-0.45, 0.0, math.pi)]
    cones = sonar_cones(Pose2D(), mounts, [1.0, math.inf, 0.05], 0.2, 0.15, 4.0)
    assert len(cones) == 1  # +inf: no echo; 0.05 m: below range_min
    assert cones[0][0] == pytest.approx([0.45, 0.0])
    with pytest.raises(ValueError, match="mounts"):
        sonar_cones(Pose2D(), mounts, [1.0], 0.2, 0.15, 4.0)


def test_segments_to_map_accepts_both_layouts_and_drops_non_finite() -> None:
    robot = Pose2D(1.0, 0.0, math.pi)
    flat = segments_to_map([[1.0, 0.0, 1.0, 1.0], [math.nan, 0, 0, 0]], robot)
    assert flat.shape == (1, 2, 2)
    assert flat[0] == pytest.approx(np.array([[0.0, 0.0], [0.0, -1.0]]))
    nested = segments_to_map([[[1.0, 0.0], [1.0, 1.0]]], robot)
    assert nested == pytest.approx(flat)
    assert segments_to_map([], robot).shape == (0, 2, 2)
    with pytest.raises(ValueError, match="shape"):
        segments_to_map([[1.0, 2.0, 3.0]], robot)


def test_circle_vertices_lie_on_the_circle() -> None:
    ring = circle([1.0, -1.0], 0.5, points=12)
    assert ring.shape == (12, 2)
    assert np.hypot(*(ring - [1.0, -1.0]).T) == pytest.approx(np.full(12, 0.5))
    with pytest.raises(ValueError, match="radius"):
        circle([0.0, 0.0], -1.0)


def test_world_sketch_splits_known_and_unknown_and_triangulates_solids() -> None:
    world = World.from_yaml("empty_room")
    sketch = WorldSketch.from_world(world, profile="hilare2")
    assert sketch.name == "empty_room"
    assert sketch.known_edges.shape == (4, 2, 2)  # the four walls
    assert sketch.unknown_edges.shape == (4, 2, 2)  # the box's four sides
    assert sketch.known_triangles.shape == (0, 3, 2)  # walls are thin: nothing to fill
    triangles = sketch.unknown_triangles
    assert triangles.shape[0] >= 2
    x, y = triangles[..., 0], triangles[..., 1]
    area = 0.5 * np.abs((x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0])
                        - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0]))
    assert area.sum() == pytest.approx(0.36)  # the 0.6 m × 0.6 m box, filled exactly
    assert sketch.bounds() == pytest.approx((0.0, 0.0, 6.0, 5.0))


def test_world_sketch_of_a_moving_obstacle_follows_it() -> None:
    world = World.from_dict({"obstacles": [
        {"type": "box", "center": [1.0, 1.0], "size": [0.2, 0.2], "velocity": [0.5, 0.0]}]})
    later = WorldSketch.from_world(world, t=2.0)
    assert later.known_triangles[..., 0].mean() == pytest.approx(2.0)


def _lookup(pose: Pose2D) -> PoseLookup:
    return lambda t: pose if 0.0 <= t <= 10.0 else None


def test_samples_are_placed_with_the_pose_at_their_date() -> None:
    pose_at = _lookup(Pose2D(2.0, 1.0, QUARTER))
    scan = ScanSample(1.0, np.array([1.0]), 0.0, 0.1, 0.1, 8.0)
    assert scan_in_map(scan, pose_at, Pose2D()) == pytest.approx(np.array([[2.0, 2.0]]))
    assert scan_in_map(ScanSample(20.0, np.array([1.0]), 0.0, 0.1, 0.1, 8.0), pose_at,
                       Pose2D()) is None  # pose unknown at that date
    readings = [RangeSample(1.0, 1, 1.0, 0.15, 4.0, 0.2),
                RangeSample(1.0, 99, 1.0, 0.15, 4.0, 0.2)]  # sensor 99 is not mounted
    cones = sonar_in_map(readings, pose_at, {1: Pose2D(0.45, 0.0, 0.0)})
    assert len(cones) == 1
    assert cones[0][0] == pytest.approx([2.0, 1.45])


def test_segments_use_the_pose_at_their_date_before_the_carried_acquisition_pose() -> None:
    sample = SegmentsSample(1.0, 0.9, Pose2D(5.0, 5.0, 0.0), np.array([[1.0, 0.0, 1.0, 1.0]]),
                            np.array([[2.0, 0.0]]))
    segs, pts = segments_in_map(sample, _lookup(Pose2D(0.0, 0.0, QUARTER)))
    assert segs[0] == pytest.approx(np.array([[0.0, 1.0], [-1.0, 1.0]]))
    assert pts == pytest.approx(np.array([[0.0, 2.0]]))
    segs, _ = segments_in_map(sample, lambda t: None)  # no pose: the carried one
    assert segs[0] == pytest.approx(np.array([[6.0, 5.0], [6.0, 6.0]]))


def test_force_and_band_frames() -> None:
    pose_at = _lookup(Pose2D(1.0, 1.0, QUARTER))
    at_robot = force_in_map(ForceSample(1.0, "base_link", None, {"force": np.array([1.0, 0.0])}),
                            pose_at)
    assert at_robot is not None
    assert at_robot[0] == pytest.approx([1.0, 1.0])  # the robot's reference point
    assert at_robot[1]["force"] == pytest.approx([0.0, 1.0])  # robot x axis is map +y
    at_point = force_in_map(ForceSample(1.0, "odom", np.array([1.3, 1.0]),
                                        {"repulsion": np.array([-1.0, 0.0])}), pose_at)
    assert at_point is not None
    assert at_point[0] == pytest.approx([1.3, 1.0])  # odom ≈ map: kept as it is
    assert at_point[1]["repulsion"] == pytest.approx([-1.0, 0.0])
    assert force_in_map(ForceSample(1.0, "camera", None, {"force": np.ones(2)}), pose_at) is None
    band = band_in_map(BandSample(1.0, "base_link", np.array([[1.0, 0.0]]), np.array([0.3])),
                       pose_at)
    assert band is not None
    assert band[0] == pytest.approx(np.array([[1.0, 2.0]]))
    assert band[1].tolist() == [0.3]
