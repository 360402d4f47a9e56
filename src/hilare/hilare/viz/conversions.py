"""The one place that knows both ROS messages and the viz core types: markers to and from
``visualization_msgs/Marker``, and the pieces of sensor and poster messages the drawings use.

Avoid's force poster is ``hilare_msgs/AvoidForce``; Band's state has no message type yet.
:func:`planar_forces` and :func:`band_bubbles` read them by field name from whatever type the
topic has (documented there), and return None for a type they do not recognise.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from typing import Any, Optional

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from hilare.models.geometry import FloatArray, Pose2D
from hilare.viz.markers import MarkerSpec
from hilare.viz.scene import BandSample, ForceSample, RangeSample, ScanSample, SegmentsSample

MAP_FRAME = "map"
_TYPES = {
    "line_list": Marker.LINE_LIST, "line_strip": Marker.LINE_STRIP, "points": Marker.POINTS,
    "triangle_list": Marker.TRIANGLE_LIST, "arrow": Marker.ARROW,
    "text": Marker.TEXT_VIEW_FACING,
}
_KINDS = {value: key for key, value in _TYPES.items()}
_SONAR_FRAME = re.compile(r"^sonar_(\d+)$")
ARROW_HEAD_RATIO = 2.0  # head diameter / shaft diameter


def time_seconds(stamp: Any) -> float:
    """A ``builtin_interfaces/Time`` in seconds."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def time_msg(seconds: float) -> TimeMsg:
    """Seconds as a ``builtin_interfaces/Time``."""
    nanoseconds = round(seconds * 1e9)
    return TimeMsg(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def yaw_of(orientation: Any) -> float:
    """Heading of a quaternion that only rotates about z [rad]."""
    return 2.0 * math.atan2(float(orientation.z), float(orientation.w))


def marker_msg(spec: MarkerSpec, stamp: TimeMsg, frame_id: str = MAP_FRAME) -> Marker:
    """``spec`` as a Marker in ``frame_id``; an empty spec becomes a DELETE of its ns/id."""
    msg = Marker()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.ns = spec.ns
    msg.id = spec.id
    msg.type = _TYPES[spec.kind]
    msg.pose.orientation.w = 1.0
    if spec.empty:
        msg.action = Marker.DELETE
        return msg
    msg.action = Marker.ADD
    msg.color.r, msg.color.g, msg.color.b, msg.color.a = (float(c) for c in spec.color)
    if spec.kind == "text":
        msg.pose.position.x = float(spec.points[0, 0])
        msg.pose.position.y = float(spec.points[0, 1])
        msg.pose.position.z = spec.z
        msg.scale.z = spec.width
        msg.text = spec.text
        return msg
    if spec.kind == "triangle_list":
        msg.scale.x = msg.scale.y = msg.scale.z = 1.0
    elif spec.kind == "arrow":
        msg.scale.x = spec.width
        msg.scale.y = ARROW_HEAD_RATIO * spec.width
        msg.scale.z = 0.0  # Foxglove and RViz pick the head length
    else:
        msg.scale.x = msg.scale.y = spec.width
    msg.points = [Point(x=float(x), y=float(y), z=spec.z) for x, y in spec.points]
    return msg


def marker_array(specs: Iterable[MarkerSpec], stamp: TimeMsg,
                 frame_id: str = MAP_FRAME) -> MarkerArray:
    """A MarkerArray of ``specs``."""
    return MarkerArray(markers=[marker_msg(s, stamp, frame_id) for s in specs])


def spec_from_marker(msg: Any) -> Optional[MarkerSpec]:
    """A marker message back as a spec in its frame (its pose applied); None for a DELETE or
    a type this package does not draw."""
    kind = _KINDS.get(int(msg.type))
    if kind is None or int(msg.action) != Marker.ADD:
        return None
    color = (float(msg.color.r), float(msg.color.g), float(msg.color.b), float(msg.color.a))
    pose = Pose2D(float(msg.pose.position.x), float(msg.pose.position.y),
                  yaw_of(msg.pose.orientation))
    if kind == "text":
        return MarkerSpec(msg.ns, int(msg.id), kind, np.array([[pose.x, pose.y]]), color,
                          float(msg.scale.z) or 1.0, text=str(msg.text),
                          z=float(msg.pose.position.z))
    local = np.array([[p.x, p.y] for p in msg.points], dtype=np.float64).reshape(-1, 2)
    z = float(msg.points[0].z) if len(msg.points) else 0.0
    return MarkerSpec(msg.ns, int(msg.id), kind, pose.transform_points(local),
                      color, float(msg.scale.x) or 1.0, z=z)


def specs_from_array(msg: Any) -> list[MarkerSpec]:
    """Every drawable marker of a MarkerArray."""
    return [s for s in (spec_from_marker(m) for m in msg.markers) if s is not None]


def sonar_index(frame_id: str) -> Optional[int]:
    """The sensor number in a ``sonar_<i>`` frame name, None for another frame."""
    match = _SONAR_FRAME.match(frame_id)
    return int(match.group(1)) if match else None


def segments_array(msg: Any) -> FloatArray:
    """The segments of a ``hilare_msgs/Segments`` as (M, 4) ``x1, y1, x2, y2``."""
    rows = [(s.x1, s.y1, s.x2, s.y2) for s in msg.segments]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def segment_points(msg: Any) -> FloatArray:
    """The leftover point obstacles of a ``hilare_msgs/Segments`` (N, 2)."""
    x = np.asarray(msg.point_x, dtype=np.float64)
    y = np.asarray(msg.point_y, dtype=np.float64)
    n = min(x.shape[0], y.shape[0])
    return np.stack([x[:n], y[:n]], axis=1)


def _xy(value: Any) -> Optional[FloatArray]:
    try:
        return np.array([float(value.x), float(value.y)], dtype=np.float64)
    except (AttributeError, TypeError, ValueError):
        return None


def planar_forces(msg: Any
                  ) -> Optional[tuple[str, Optional[FloatArray], dict[str, FloatArray]]]:
    """``(frame_id, origin, {name: (fx, fy)})`` of a force message, or None when the type is
    not one of: ``hilare_msgs/AvoidForce`` (attraction and repulsion at the control point),
    ``geometry_msgs/Vector3Stamped`` (``vector``), ``geometry_msgs/WrenchStamped``
    (``wrench.force``), or any type with a ``force`` vector or ``fx``/``fy`` fields (those
    three at the robot's reference point: origin None). An empty or missing frame means
    ``base_link``."""
    header = getattr(msg, "header", None)
    frame = str(getattr(header, "frame_id", "") or "base_link")
    try:
        if all(hasattr(msg, f) for f in ("control_x", "attraction_x", "repulsion_x")):
            origin = np.array([float(msg.control_x), float(msg.control_y)])
            return frame, origin, {
                "attraction": np.array([float(msg.attraction_x), float(msg.attraction_y)]),
                "repulsion": np.array([float(msg.repulsion_x), float(msg.repulsion_y)])}
        if hasattr(msg, "fx") and hasattr(msg, "fy"):
            return frame, None, {"force": np.array([float(msg.fx), float(msg.fy)])}
    except (TypeError, ValueError):
        return None
    for candidate in (getattr(msg, "vector", None),
                      getattr(getattr(msg, "wrench", None), "force", None),
                      getattr(msg, "force", None)):
        if candidate is not None:
            value = _xy(candidate)
            if value is not None:
                return frame, None, {"force": value}
    return None


def _radius(item: Any) -> Optional[float]:
    for name in ("radius", "r"):
        if hasattr(item, name):
            try:
                return float(getattr(item, name))
            except (TypeError, ValueError):
                return None
    return None


def band_bubbles(msg: Any) -> Optional[tuple[FloatArray, FloatArray]]:
    """Bubble centres (N, 2) and radii (N,) of a band message, or None when the type is not
    one of: a ``bubbles`` sequence of items with ``x``, ``y`` and ``radius`` (or ``r``);
    parallel arrays ``x``, ``y`` and ``radius``/``radii``/``r``; a ``nav_msgs/Path`` (radii
    0: the band's configurations only)."""
    bubbles = getattr(msg, "bubbles", None)
    if bubbles is not None:
        centres, radii = [], []
        for item in bubbles:
            centre, radius = _xy(item), _radius(item)
            if centre is None or radius is None:
                return None
            centres.append(centre)
            radii.append(radius)
        return (np.array(centres, dtype=np.float64).reshape(-1, 2),
                np.array(radii, dtype=np.float64))
    if hasattr(msg, "x") and hasattr(msg, "y"):
        radius = next((getattr(msg, n) for n in ("radius", "radii", "r") if hasattr(msg, n)),
                      None)
        try:
            x = np.asarray(msg.x, dtype=np.float64).reshape(-1)
            y = np.asarray(msg.y, dtype=np.float64).reshape(-1)
            r = np.asarray(radius, dtype=np.float64).reshape(-1) if radius is not None else None
        except (TypeError, ValueError):
            return None
        if r is None or not x.shape == y.shape == r.shape:
            return None
        return np.stack([x, y], axis=1), r
    poses = getattr(msg, "poses", None)
    if poses is not None:
        try:
            path = np.array([[p.pose.position.x, p.pose.position.y] for p in poses],
                            dtype=np.float64).reshape(-1, 2)
        except AttributeError:
            return None
        return path, np.zeros(path.shape[0])
    return None


# -- messages to dated samples (node and bag reader alike) ------------------------------------


def header_seconds(msg: Any) -> float:
    """The header stamp of ``msg`` [s]."""
    return time_seconds(msg.header.stamp)


def planar_pose(msg: Any) -> Pose2D:
    """``x, y, theta`` of a ``SimTruth``, ``RobotPosition`` or ``Reference``."""
    return Pose2D(float(msg.x), float(msg.y), float(msg.theta))


def odometry_pose(msg: Any) -> Pose2D:
    """The planar pose of a ``nav_msgs/Odometry``."""
    position = msg.pose.pose.position
    return Pose2D(float(position.x), float(position.y), yaw_of(msg.pose.pose.orientation))


def scan_sample(msg: Any) -> ScanSample:
    """A ``sensor_msgs/LaserScan`` as a sample."""
    return ScanSample(header_seconds(msg), np.asarray(msg.ranges, dtype=np.float64),
                      float(msg.angle_min), float(msg.angle_increment), float(msg.range_min),
                      float(msg.range_max))


def range_sample(msg: Any) -> Optional[RangeSample]:
    """A sonar ``sensor_msgs/Range`` as a sample; None when its frame is not ``sonar_<i>``."""
    sensor = sonar_index(msg.header.frame_id)
    if sensor is None:
        return None
    return RangeSample(header_seconds(msg), sensor, float(msg.range), float(msg.min_range),
                       float(msg.max_range), float(msg.field_of_view) / 2.0)


def segments_sample(msg: Any) -> SegmentsSample:
    """A ``hilare_msgs/Segments`` as a sample (the acquisition pose when it is dated)."""
    robot = planar_pose(msg.robot) if time_seconds(msg.robot.header.stamp) > 0.0 else None
    return SegmentsSample(header_seconds(msg), time_seconds(msg.acquired), robot,
                          segments_array(msg), segment_points(msg))


def _dated(msg: Any, received: float) -> float:
    """The header stamp of ``msg``, or ``received`` when it has no (non-zero) stamp."""
    header = getattr(msg, "header", None)
    stamp = time_seconds(header.stamp) if header is not None else 0.0
    return stamp if stamp > 0.0 else received


def force_sample(msg: Any, received: float) -> Optional[ForceSample]:
    """A force message as a sample (see :func:`planar_forces`), dated by its header or else
    by ``received`` [s]; None for an unknown type."""
    forces = planar_forces(msg)
    if forces is None:
        return None
    return ForceSample(_dated(msg, received), forces[0], forces[1], forces[2])


def band_sample(msg: Any, received: float) -> Optional[BandSample]:
    """A band message as a sample (see :func:`band_bubbles`), dated like
    :func:`force_sample`; an empty or missing frame means ``map`` (the band is a path in the
    world). None for an unknown type."""
    bubbles = band_bubbles(msg)
    if bubbles is None:
        return None
    frame = str(getattr(getattr(msg, "header", None), "frame_id", "") or "map")
    return BandSample(_dated(msg, received), frame, bubbles[0], bubbles[1])
