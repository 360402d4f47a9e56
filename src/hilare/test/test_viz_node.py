"""The viz node with real publishers in a private context: latched world, robot markers from
the truth and the sensors, Avoid's force once its topic appears, bad parameters refused."""

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import LaserScan, Range
from visualization_msgs.msg import MarkerArray

from hilare.genom.module import ConfigError
from hilare.genom.poster import POSTER_QOS, STREAM_QOS
from hilare.models.robot import load_profile
from hilare.testing import RosHarness
from hilare.viz import markers as mk
from hilare.viz.conversions import specs_from_array, time_msg
from hilare.viz.node import VizNode
from hilare_msgs.msg import AvoidForce, SimTruth

PROFILE = load_profile("hilare2")


@pytest.fixture
def harness() -> Iterator[RosHarness]:
    h = RosHarness()
    yield h
    h.close()


def _viz(harness: RosHarness, **params: Any) -> VizNode:
    overrides = [Parameter(k, value=v) for k, v in {"world": "empty_room", **params}.items()]
    return harness.add(VizNode(context=harness.context, parameter_overrides=overrides))


class _Probe:
    """Latest /viz/world and /viz/robot as specs, by namespace."""

    def __init__(self, harness: RosHarness) -> None:
        self.node = harness.node("probe")
        self.world: dict[str, mk.MarkerSpec] = {}
        self.robot: dict[str, list[mk.MarkerSpec]] = {}
        self.node.create_subscription(MarkerArray, "/viz/world", self._on_world, POSTER_QOS)
        self.node.create_subscription(MarkerArray, "/viz/robot", self._on_robot, STREAM_QOS)

    def _on_world(self, msg: MarkerArray) -> None:
        self.world = {s.ns: s for s in specs_from_array(msg)}

    def _on_robot(self, msg: MarkerArray) -> None:
        layers: dict[str, list[mk.MarkerSpec]] = {}
        for spec in specs_from_array(msg):
            layers.setdefault(spec.ns, []).append(spec)
        self.robot = layers


def _truth(stamp: float, x: float, y: float, theta: float) -> SimTruth:
    msg = SimTruth(x=x, y=y, theta=theta, clearance=1.0)
    msg.header.stamp = time_msg(stamp)
    msg.header.frame_id = "map"
    return msg


def test_world_is_latched_and_robot_markers_follow_truth_and_sensors(
        harness: RosHarness) -> None:
    _viz(harness, rate=20.0)
    probe = _Probe(harness)  # subscribes after the world was published: latched
    harness.wait(lambda: mk.NS_KNOWN_EDGES in probe.world, what="/viz/world")
    assert probe.world[mk.NS_KNOWN_EDGES].points.shape == (8, 2)
    assert probe.world[mk.NS_WORLD_LABEL].text == "world empty_room, robot hilare2"
    source = harness.node("sensors")
    truth_pub = source.create_publisher(SimTruth, "/sim/truth", STREAM_QOS)
    scan_pub = source.create_publisher(LaserScan, "/scan", STREAM_QOS)
    sonar_pub = source.create_publisher(Range, "/sonar", QoSProfile(depth=64))
    harness.wait(lambda: truth_pub.get_subscription_count() > 0, what="viz subscription")
    truth_pub.publish(_truth(1.0, 2.0, 2.5, math.pi / 2.0))
    scan = LaserScan(angle_min=0.0, angle_max=0.0, angle_increment=0.01, range_min=0.1,
                     range_max=8.0, ranges=[1.0])
    scan.header.stamp = time_msg(1.0)
    scan.header.frame_id = "laser"
    scan_pub.publish(scan)
    front = next(s for s in PROFILE.sonars if s.face == "front")
    sonar = Range(range=1.0, min_range=0.15, max_range=4.0, field_of_view=0.5)
    sonar.header.stamp = time_msg(1.0)
    sonar.header.frame_id = front.frame_id
    sonar_pub.publish(sonar)

    def drawn() -> bool:
        return all(ns in probe.robot for ns in (mk.NS_FOOTPRINT, mk.NS_LASER, mk.NS_SONAR))

    harness.wait(drawn, what="footprint, laser and sonar markers")
    tick = probe.robot[mk.NS_FOOTPRINT][0].points[-2]
    assert tick == pytest.approx([2.0, 2.5])
    mount = PROFILE.laser.mount  # robot faces +y: the beam ahead goes along +y
    hit = probe.robot[mk.NS_LASER][0].points[0]
    assert hit == pytest.approx([2.0 - mount.y, 2.5 + mount.x + 1.0])
    apex = probe.robot[mk.NS_SONAR][0].points[0]
    assert apex == pytest.approx([2.0 - front.mount.y, 2.5 + front.mount.x])


def test_force_topic_is_picked_up_when_it_appears(harness: RosHarness) -> None:
    viz = _viz(harness, rate=20.0)
    probe = _Probe(harness)
    source = harness.node("avoid")
    truth_pub = source.create_publisher(SimTruth, "/sim/truth", STREAM_QOS)
    force_pub = source.create_publisher(AvoidForce, "/avoid/force", POSTER_QOS)
    force = AvoidForce(control_x=1.3, control_y=2.0, attraction_x=1.0, attraction_y=0.0,
                       repulsion_x=0.0, repulsion_y=0.5)
    force.header.stamp = time_msg(1.0)
    force.header.frame_id = "odom"
    force_pub.publish(force)  # latched: received once the node subscribes
    harness.wait(lambda: truth_pub.get_subscription_count() > 0, what="viz subscription")
    truth_pub.publish(_truth(1.0, 1.0, 2.0, 0.0))
    harness.wait(lambda: mk.NS_FORCE in probe.robot, timeout=10.0, what="force arrows")
    arrows = {a.id: a for a in probe.robot[mk.NS_FORCE]}
    names = list(mk.FORCE_COLORS)
    attraction = arrows[names.index("attraction")].points
    repulsion = arrows[names.index("repulsion")].points
    assert attraction[0] == pytest.approx([1.3, 2.0])  # at the control point
    assert np.linalg.norm(attraction[1] - attraction[0]) > 0.0
    assert repulsion[1][1] > repulsion[0][1]  # along +y
    assert viz.unknown_messages == 0


@pytest.mark.parametrize(("params", "match"), [
    ({"rate": 0.0}, "rate"), ({"world": "atlantis"}, "atlantis"),
    ({"profile": "no_such_robot"}, "no_such_robot")])
def test_bad_parameters_are_refused(harness: RosHarness, params: dict[str, Any],
                                    match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        _viz(harness, **params)
