"""The ``viz`` node: the run as Foxglove/RViz markers in the ``map`` frame, and TF.

Publishes ``/viz/world`` (latched ``visualization_msgs/MarkerArray``: the world's known and
unknown obstacles and a label naming the world and the robot profile) and ``/viz/robot`` at
``rate`` Hz (footprint, trail, laser points, sonar cones, laser and sonar segments, and
Avoid's force and Band's bubbles once ``/avoid/force`` and ``/band/state`` appear on the
graph, whatever their type: see :mod:`hilare.viz.conversions`).

Reads ``/sim/truth`` (the true pose, simulator only), ``/loco/position`` (odometry, used when
there is no truth), ``/scan``, ``/sonar``, ``/laser/segments`` and ``/us/segments``. Poses in
``odom`` are drawn in ``map`` as they are (odom ≈ map in the simulator). All the geometry is
in :mod:`hilare.viz.live`; this module only converts messages.

Where ``tf2_msgs`` is installed (a ROS install; not the PyPI wheels), it also publishes
``/tf`` (map -> odom -> base_link at ``rate``; map -> odom is the odometric drift when both
truth and odometry are known) and ``/tf_static`` (base_link -> laser and -> ``sonar_<i>``,
the frames of ``/scan`` and ``/sonar``): :mod:`hilare.viz.tf`. ``tf_enabled`` tells which.

``ros2 run hilare viz --ros-args -p world:=lab -p profile:=hilare2``
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Optional

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import LaserScan, Range
from visualization_msgs.msg import MarkerArray

from hilare.genom.module import ConfigError
from hilare.genom.poster import POSTER_QOS, STREAM_QOS
from hilare.genom.runtime import run_node
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare.recording.recorder import adapted_qos, message_class
from hilare.recording.schema import SchemaError
from hilare.viz.conversions import (
    band_sample,
    force_sample,
    header_seconds,
    marker_array,
    planar_pose,
    range_sample,
    scan_sample,
    segments_sample,
    time_msg,
)
from hilare.viz.live import LiveScene
from hilare.viz.scene import WorldSketch
from hilare.viz.tf import robot_transforms, sensor_transforms, tf_message_class
from hilare_msgs.msg import RobotPosition, Segments, SimTruth

WORLD_TOPIC = "/viz/world"
ROBOT_TOPIC = "/viz/robot"
FORCE_TOPIC = "/avoid/force"
BAND_TOPIC = "/band/state"
SONAR_QOS = QoSProfile(depth=64)
"""A sonar cycle is 32 messages at once: room for two cycles."""
DISCOVERY_PERIOD = 1.0  # [s] between looks at the graph for the optional topics
RATE_RANGE = (0.1, 50.0)  # [Hz]


def _source_label(source: str) -> str:
    """A world or profile source as the label shows it: a shipped name as it is, a file as an
    absolute path (so that ``hilare plot`` can load it again)."""
    path = Path(source)
    return str(path.resolve()) if path.is_file() else source


class VizNode(Node):
    """Markers of the world and of the robot's view of it."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("viz", **node_kwargs)

        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(name, default, ParameterDescriptor(
                description=description, read_only=True)).value

        world_source = str(declare("world", "empty_room", "world name or YAML file"))
        profile_source = str(declare("profile", "hilare2", "robot profile name or YAML file"))
        rate = float(declare("rate", 5.0, "/viz/robot publication rate [Hz]"))
        if not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
            raise ConfigError(f"rate must be in [{RATE_RANGE[0]}, {RATE_RANGE[1]}] Hz, "
                              f"got {rate}")
        try:
            self.world = World.from_yaml(world_source)
            profile = load_profile(profile_source)
        except (FileNotFoundError, ValueError) as exc:
            raise ConfigError(str(exc)) from exc
        self._profile_label = _source_label(profile_source)
        self.scene = LiveScene(profile, self._sketch(0.0))
        self.unknown_messages = 0  # optional-topic messages of a type we cannot draw
        self.world_pub = self.create_publisher(MarkerArray, WORLD_TOPIC, POSTER_QOS)
        self.robot_pub = self.create_publisher(MarkerArray, ROBOT_TOPIC, STREAM_QOS)
        self.create_subscription(SimTruth, "/sim/truth", self._on_truth, STREAM_QOS)
        self.create_subscription(RobotPosition, "/loco/position", self._on_position, POSTER_QOS)
        self.create_subscription(LaserScan, "/scan", self._on_scan, STREAM_QOS)
        self.create_subscription(Range, "/sonar", self._on_range, SONAR_QOS)
        self.create_subscription(Segments, "/laser/segments",
                                 lambda m: self._on_segments("laser", m), POSTER_QOS)
        self.create_subscription(Segments, "/us/segments",
                                 lambda m: self._on_segments("us", m), POSTER_QOS)
        self._optional: dict[str, Callable[[Any], None]] = {
            FORCE_TOPIC: self._on_force, BAND_TOPIC: self._on_band}
        self._discovery = self.create_timer(DISCOVERY_PERIOD, self._discover)
        self.create_timer(1.0 / rate, self._publish_robot)
        self._truth: Optional[Pose2D] = None
        self._odometry: Optional[Pose2D] = None
        self._tf_pub: Optional[Any] = None
        publish_tf = bool(declare("publish_tf", True,
                                  "publish /tf and /tf_static where tf2_msgs is installed"))
        self._tf_class = tf_message_class() if publish_tf else None
        self.tf_enabled = self._tf_class is not None
        if self._tf_class is not None:
            self._tf_pub = self.create_publisher(self._tf_class, "/tf", QoSProfile(depth=100))
            static = self.create_publisher(self._tf_class, "/tf_static", POSTER_QOS)
            static.publish(self._tf_class(transforms=sensor_transforms(
                profile, time_msg(self._now()))))
        else:
            self.get_logger().info("tf2_msgs is not installed: no /tf, markers in map only")
        self.publish_world()

    def _sketch(self, t: float) -> WorldSketch:
        return WorldSketch.from_world(self.world, t, profile=self._profile_label)

    def _now(self) -> float:
        return float(self.get_clock().now().nanoseconds * 1e-9)

    # ----------------------------------------------------------------- inputs
    def _on_truth(self, msg: SimTruth) -> None:
        self._truth = planar_pose(msg)
        self.scene.add_truth(header_seconds(msg), self._truth)

    def _on_position(self, msg: RobotPosition) -> None:
        self._odometry = planar_pose(msg)
        self.scene.add_odometry(header_seconds(msg), self._odometry)

    def _on_scan(self, msg: LaserScan) -> None:
        self.scene.add_scan(scan_sample(msg))

    def _on_range(self, msg: Range) -> None:
        sample = range_sample(msg)
        if sample is not None:
            self.scene.add_range(sample)

    def _on_segments(self, source: str, msg: Segments) -> None:
        self.scene.add_segments(source, segments_sample(msg))

    def _on_force(self, msg: Any) -> None:
        sample = force_sample(msg, self._now())
        if sample is None:
            self._unknown(FORCE_TOPIC, msg)
        else:
            self.scene.set_force(sample)

    def _on_band(self, msg: Any) -> None:
        sample = band_sample(msg, self._now())
        if sample is None:
            self._unknown(BAND_TOPIC, msg)
        else:
            self.scene.set_band(sample)

    def _unknown(self, topic: str, msg: Any) -> None:
        self.unknown_messages += 1
        self.get_logger().warning(
            f"{topic}: cannot draw a {type(msg).__name__} ({self.unknown_messages} so far)",
            throttle_duration_sec=10.0)

    def _discover(self) -> None:
        """Subscribe to the optional topics once a publisher advertises them."""
        types = dict(self.get_topic_names_and_types())
        for topic in list(self._optional):
            names = types.get(topic)
            if not names:
                continue
            handler = self._optional.pop(topic)
            try:
                msg_type = message_class(names[0])
            except SchemaError as exc:
                self.get_logger().warning(f"{topic}: {exc}; not drawn")
                continue
            offers = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            self.create_subscription(msg_type, topic, handler, adapted_qos(offers, depth=1))
        if not self._optional:
            self._discovery.cancel()

    # ----------------------------------------------------------------- outputs
    def publish_world(self) -> None:
        """Publish ``/viz/world`` (once for a static world, at every period for a moving one)."""
        self.world_pub.publish(marker_array(self.scene.world_markers(), time_msg(self._now())))

    def _publish_robot(self) -> None:
        if self.world.moving:
            self.scene.sketch = self._sketch(self._now())
            self.publish_world()
        stamp = time_msg(self._now())
        self.robot_pub.publish(marker_array(self.scene.robot_markers(), stamp))
        if self._tf_pub is not None and self._tf_class is not None:
            transforms = robot_transforms(self._truth, self._odometry, stamp)
            if transforms:
                self._tf_pub.publish(self._tf_class(transforms=transforms))


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare viz``."""
    return run_node(VizNode, args)
