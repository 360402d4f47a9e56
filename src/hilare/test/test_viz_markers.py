"""Marker builders (pure) and their message conversion, on known geometry."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare.viz import markers as mk
from hilare.viz.conversions import (
    band_bubbles,
    marker_array,
    marker_msg,
    planar_forces,
    range_sample,
    sonar_index,
    spec_from_marker,
    specs_from_array,
    time_msg,
)
from hilare.viz.live import STALE_AFTER, LiveScene
from hilare.viz.scene import (
    BandSample,
    ForceSample,
    RangeSample,
    ScanSample,
    SegmentsSample,
    WorldSketch,
    sonar_cone,
)

PROFILE = load_profile("hilare2")


def _by_ns(specs: list[mk.MarkerSpec]) -> dict[str, mk.MarkerSpec]:
    return {s.ns: s for s in specs}


def test_world_markers_draw_known_and_unknown_in_different_colours() -> None:
    sketch = WorldSketch.from_world(World.from_yaml("empty_room"), profile="hilare2")
    layers = _by_ns(mk.world_markers(sketch))
    known, unknown = layers[mk.NS_KNOWN_EDGES], layers[mk.NS_UNKNOWN_EDGES]
    assert known.kind == unknown.kind == "line_list"
    assert known.points.shape == (8, 2)  # 4 walls, 2 vertices each
    assert unknown.points.shape == (8, 2)  # the box's 4 sides
    assert known.color != unknown.color
    assert layers[mk.NS_UNKNOWN_SOLIDS].kind == "triangle_list"
    assert layers[mk.NS_UNKNOWN_SOLIDS].points.shape[0] % 3 == 0
    assert layers[mk.NS_KNOWN_SOLIDS].empty  # walls are not solids
    label = layers[mk.NS_WORLD_LABEL]
    assert label.text == "world empty_room, robot hilare2"
    assert label.points[0][1] > 5.0  # above the map


def test_world_markers_round_trip_to_a_sketch() -> None:
    sketch = WorldSketch.from_world(World.from_yaml("lab"), profile="hilare2")
    back = mk.sketch_from_markers(mk.world_markers(sketch))
    assert (back.name, back.profile) == (sketch.name, "hilare2")
    for field in ("known_edges", "unknown_edges", "known_triangles", "unknown_triangles"):
        assert getattr(back, field) == pytest.approx(getattr(sketch, field))
    with pytest.raises(ValueError, match="no world layer"):
        mk.sketch_from_markers([mk.laser_marker(np.zeros((1, 2)))])


def test_world_label_parsing() -> None:
    assert mk.parse_world_label(mk.world_label("lab", "/tmp/my robot.yaml")) == (
        "lab", "/tmp/my_robot.yaml")
    with pytest.raises(ValueError, match="not a world label"):
        mk.parse_world_label("hello")


def test_footprint_marker_outlines_the_profile_at_the_pose() -> None:
    pose = Pose2D(2.0, 1.0, math.pi / 2.0)
    spec = mk.footprint_marker(PROFILE, pose)
    n = PROFILE.footprint.shape[0]
    assert spec.kind == "line_list"
    assert spec.points.shape == (2 * n + 2, 2)  # closed outline + heading tick
    expected = pose.transform_points(PROFILE.footprint)
    assert spec.points[: 2 * n : 2] == pytest.approx(expected)
    tick_start, tick_end = spec.points[-2:]
    assert tick_start == pytest.approx([2.0, 1.0])
    assert tick_end[0] == pytest.approx(2.0)  # facing +y
    assert tick_end[1] == pytest.approx(1.0 + PROFILE.footprint[:, 0].max())


def test_sonar_marker_is_a_fan_of_triangles_per_cone() -> None:
    cone = sonar_cone(Pose2D(), 1.0, 0.2, arc_points=4)
    spec = mk.sonar_marker([cone, cone])
    assert spec.points.shape == (2 * 3 * 3, 2)  # 2 cones × 3 triangles × 3 vertices
    assert spec.points[0] == pytest.approx([0.0, 0.0])  # every triangle starts at the apex
    assert spec.points[3] == pytest.approx([0.0, 0.0])
    assert mk.sonar_marker([]).empty


def test_force_and_band_markers() -> None:
    arrows = mk.force_markers([1.0, 1.0], {"repulsion": [2.0, 0.0], "attraction": [0.0, 0.0],
                                           "torque_like": [math.nan, 0.0]},
                              metres_per_unit=0.5)
    by_name = {a.id: a for a in arrows}
    names = list(mk.FORCE_COLORS)
    repulsion = by_name[names.index("repulsion")]
    assert repulsion.points == pytest.approx(np.array([[1.0, 1.0], [2.0, 1.0]]))
    assert repulsion.color == mk.FORCE_COLORS["repulsion"]
    assert by_name[names.index("attraction")].empty  # zero force
    assert by_name[len(names)].empty  # unknown name after the known ones; NaN draws nothing
    bubbles, path = mk.band_markers([[0.0, 0.0], [1.0, 0.0], [math.nan, 0.0]],
                                    [0.5, 0.25, 1.0])
    assert path.points == pytest.approx(np.array([[0.0, 0.0], [1.0, 0.0]]))
    first, second = np.split(bubbles.points, 2)  # two rings of equal vertex counts
    assert np.hypot(*first.T) == pytest.approx(np.full(len(first), 0.5))
    assert np.hypot(*(second - [1.0, 0.0]).T) == pytest.approx(np.full(len(second), 0.25))
    with pytest.raises(ValueError, match="radii"):
        mk.band_markers([[0.0, 0.0]], [0.5, 0.5])


@pytest.mark.parametrize(("kind", "points", "match"), [
    ("circle", [[0.0, 0.0]], "unknown kind"),
    ("line_list", [[0.0, 0.0]], "multiple of 2"),
    ("triangle_list", [[0.0, 0.0], [1.0, 0.0]], "multiple of 3"),
    ("arrow", [[0.0, 0.0]], "2 points"),
    ("points", [[math.inf, 0.0]], "finite"),
])
def test_marker_spec_bad_input(kind: str, points: list[list[float]], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        mk.MarkerSpec("ns", 0, kind, np.array(points), (0.0, 0.0, 0.0, 1.0), 0.1)


def test_marker_spec_bad_colour_and_width() -> None:
    with pytest.raises(ValueError, match="color"):
        mk.MarkerSpec("ns", 0, "points", np.zeros((1, 2)), (2.0, 0.0, 0.0, 1.0), 0.1)
    with pytest.raises(ValueError, match="width"):
        mk.MarkerSpec("ns", 0, "points", np.zeros((1, 2)), (0.0, 0.0, 0.0, 1.0), 0.0)


def test_marker_messages_round_trip_and_empty_means_delete() -> None:
    from visualization_msgs.msg import Marker

    sketch = WorldSketch.from_world(World.from_yaml("empty_room"), profile="hilare2")
    specs = mk.world_markers(sketch)
    msg = marker_array(specs, time_msg(1.5))
    assert all(m.header.frame_id == "map" for m in msg.markers)
    assert msg.markers[0].header.stamp.sec == 1
    assert msg.markers[0].header.stamp.nanosec == 500_000_000
    deleted = [m for m in msg.markers if m.action == Marker.DELETE]
    assert [m.ns for m in deleted] == [mk.NS_KNOWN_SOLIDS]  # the only empty layer
    back = specs_from_array(msg)
    assert mk.sketch_from_markers(back).unknown_triangles == pytest.approx(
        sketch.unknown_triangles)
    text = next(m for m in msg.markers if m.type == Marker.TEXT_VIEW_FACING)
    assert text.scale.z == pytest.approx(mk.LABEL_HEIGHT)
    line = marker_msg(mk.segments_marker(mk.NS_US_SEGMENTS, np.ones((1, 2, 2)),
                                         mk.US_SEGMENT_COLOR), time_msg(0.0))
    assert line.type == Marker.LINE_LIST
    assert line.scale.x == pytest.approx(mk.SEGMENT_WIDTH)
    assert spec_from_marker(Marker(type=Marker.CUBE)) is None  # not drawn by this package


def test_message_readers_are_tolerant_of_unknown_types() -> None:
    assert sonar_index("sonar_12") == 12
    assert sonar_index("laser") is None
    header = SimpleNamespace(frame_id="odom", stamp=SimpleNamespace(sec=1, nanosec=0))
    avoid = SimpleNamespace(header=header, control_x=1.0, control_y=2.0, attraction_x=0.5,
                            attraction_y=0.0, repulsion_x=0.0, repulsion_y=-0.5, torque=0.0)
    forces = planar_forces(avoid)
    assert forces is not None
    frame, origin, vectors = forces
    assert frame == "odom"
    assert origin is not None
    assert origin.tolist() == [1.0, 2.0]
    assert vectors["repulsion"].tolist() == [0.0, -0.5]
    forces = planar_forces(SimpleNamespace(header=header,
                                           vector=SimpleNamespace(x=1.0, y=2.0, z=0.0)))
    assert forces is not None
    assert forces[1] is None  # at the robot's reference point
    assert forces[2]["force"].tolist() == [1.0, 2.0]
    forces = planar_forces(SimpleNamespace(fx=0.5, fy=-0.5))
    assert forces is not None
    assert forces[0] == "base_link"  # no header: the robot frame
    assert planar_forces(SimpleNamespace(data=1.0)) is None
    bubbles = band_bubbles(SimpleNamespace(bubbles=[
        SimpleNamespace(x=1.0, y=2.0, radius=0.3), SimpleNamespace(x=2.0, y=2.0, r=0.4)]))
    assert bubbles is not None
    centres, radii = bubbles
    assert centres.tolist() == [[1.0, 2.0], [2.0, 2.0]]
    assert radii.tolist() == [0.3, 0.4]
    bubbles = band_bubbles(SimpleNamespace(x=[0.0, 1.0], y=[0.0, 0.0], radii=[0.1, 0.2]))
    assert bubbles is not None
    assert bubbles[1].tolist() == [0.1, 0.2]
    assert band_bubbles(SimpleNamespace(x=[0.0], y=[0.0])) is None  # no radius
    assert band_bubbles(SimpleNamespace(bubbles=[SimpleNamespace(x=1.0)])) is None
    stamp = SimpleNamespace(sec=2, nanosec=0)
    sonar = SimpleNamespace(header=SimpleNamespace(frame_id="sonar_3", stamp=stamp), range=1.0,
                            min_range=0.15, max_range=4.0, field_of_view=0.5)
    sample = range_sample(sonar)
    assert sample is not None
    assert (sample.sensor, sample.half_angle, sample.stamp) == (3, 0.25, 2.0)


def _scene() -> LiveScene:
    sketch = WorldSketch.from_world(World.from_yaml("empty_room"), profile="hilare2")
    return LiveScene(PROFILE, sketch)


def test_live_scene_draws_each_sample_with_the_pose_at_its_date() -> None:
    scene = _scene()
    for k in range(11):  # driving along +x at 1 m/s, truth every 0.1 s
        scene.add_truth(0.1 * k, Pose2D(1.0 + 0.1 * k, 2.0, 0.0))
    mount = PROFILE.laser.mount
    scene.add_scan(ScanSample(0.5, np.array([1.0]), 0.0, 0.1, 0.1, 8.0))  # one beam ahead
    layers = _by_ns(scene.robot_markers())
    hit = layers[mk.NS_LASER].points
    assert hit == pytest.approx(np.array([[1.5 + mount.x + 1.0, 2.0 + mount.y]]))
    footprint = layers[mk.NS_FOOTPRINT].points
    assert footprint[-2] == pytest.approx([2.0, 2.0])  # heading tick from the newest pose
    trail = layers[mk.NS_TRAIL].points
    assert trail[0] == pytest.approx([1.0, 2.0])
    assert trail[-1] == pytest.approx([2.0, 2.0])
    assert mk.NS_FORCE not in layers  # no force ever received: no layer at all


def test_live_scene_sonar_window_staleness_and_bad_poses() -> None:
    scene = _scene()
    scene.add_truth(0.0, Pose2D(1.0, 2.0, 0.0))
    scene.add_truth(10.0, Pose2D(1.0, 2.0, 0.0))
    scene.add_truth(5.0, Pose2D(9.0, 9.0, 0.0))  # out of order: refused
    scene.add_truth(11.0, Pose2D(math.nan, 0.0, 0.0))  # refused
    assert scene.rejected == 2
    front = next(s.index for s in PROFILE.sonars if s.face == "front")
    other = next(s.index for s in PROFILE.sonars if s.face == "left")
    scene.add_range(RangeSample(10.0, front, 1.0, 0.15, 4.0, 0.2))
    scene.add_range(RangeSample(9.5, other, 1.0, 0.15, 4.0, 0.2))  # an older cycle
    sonar = _by_ns(scene.robot_markers())[mk.NS_SONAR]
    assert sonar.points.shape[0] > 0
    assert sonar.points.shape[0] == mk.sonar_marker(
        [sonar_cone(Pose2D(), 1.0, 0.2)]).points.shape[0]  # one cone only
    scene.add_segments("us", SegmentsSample(10.0 - 2 * STALE_AFTER, 0.0, None,
                                            np.ones((1, 4)), np.zeros((0, 2))))
    assert _by_ns(scene.robot_markers())[mk.NS_US_SEGMENTS].empty  # stale
    with pytest.raises(ValueError, match="source"):
        scene.add_segments("radar", SegmentsSample(0.0, 0.0, None, np.ones((1, 4)),
                                                   np.zeros((0, 2))))


def test_live_scene_force_and_band_layers_once_received() -> None:
    scene = _scene()
    scene.add_truth(1.0, Pose2D(1.0, 2.0, math.pi / 2.0))
    scene.set_force(ForceSample(1.0, "base_link", None, {"force": np.array([2.0, 0.0])}))
    scene.set_band(BandSample(1.0, "map", np.array([[1.0, 2.0], [2.0, 2.0]]),
                              np.array([0.2, 0.3])))
    layers = _by_ns(scene.robot_markers())
    arrow = layers[mk.NS_FORCE].points  # the one force, at the robot
    assert arrow[0] == pytest.approx([1.0, 2.0])
    assert arrow[1][0] == pytest.approx(1.0)
    assert arrow[1][1] > 2.0  # the robot's x axis points along map +y
    assert layers[mk.NS_BAND_PATH].points.shape == (2, 2)


def test_live_scene_falls_back_to_odometry_without_truth() -> None:
    scene = _scene()
    assert _by_ns(scene.robot_markers())[mk.NS_FOOTPRINT].empty  # no pose yet
    scene.add_odometry(1.0, Pose2D(3.0, 3.0, 0.0))
    assert scene.pose_at(1.0) == Pose2D(3.0, 3.0, 0.0)
    assert not _by_ns(scene.robot_markers())[mk.NS_FOOTPRINT].empty
