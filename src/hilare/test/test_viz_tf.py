"""The robot's frames for /tf: map -> odom is the odometric drift, map -> base_link the truth;
the sensors' static frames are the ones the simulator's messages name."""

from __future__ import annotations

import math

import pytest

from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.testing import RosHarness
from hilare.viz.conversions import time_msg
from hilare.viz.tf import (
    compose,
    inverse,
    robot_transforms,
    sensor_transforms,
    tf_message_class,
)

STAMP = time_msg(12.5)


def _pose(transform: object) -> Pose2D:
    t = transform.transform  # type: ignore[attr-defined]
    return Pose2D(t.translation.x, t.translation.y,
                  2.0 * math.atan2(t.rotation.z, t.rotation.w))


def _close(a: Pose2D, b: Pose2D) -> bool:
    return (abs(a.x - b.x) < 1e-12 and abs(a.y - b.y) < 1e-12
            and abs(math.remainder(a.theta - b.theta, math.tau)) < 1e-12)


def test_compose_and_inverse() -> None:
    a = Pose2D(1.0, -2.0, 0.7)
    b = Pose2D(0.3, 0.4, -2.9)
    assert _close(compose(a, inverse(a)), Pose2D(0.0, 0.0, 0.0))
    assert _close(compose(inverse(a), compose(a, b)), b)
    # a quarter turn: (1, 0) in the child frame is (0, 1) in the parent
    assert _close(compose(Pose2D(0.0, 0.0, math.pi / 2), Pose2D(1.0, 0.0, 0.0)),
                  Pose2D(0.0, 1.0, math.pi / 2))


def test_map_to_base_link_is_the_truth_and_map_to_odom_the_drift() -> None:
    truth = Pose2D(3.2, 1.1, 0.45)
    odometry = Pose2D(3.25, 1.02, 0.39)
    map_odom, odom_base = robot_transforms(truth, odometry, STAMP)
    assert (map_odom.header.frame_id, map_odom.child_frame_id) == ("map", "odom")
    assert (odom_base.header.frame_id, odom_base.child_frame_id) == ("odom", "base_link")
    assert odom_base.header.stamp == STAMP
    assert _close(_pose(odom_base), odometry)
    assert _close(compose(_pose(map_odom), _pose(odom_base)), truth)


def test_one_pose_puts_odom_on_map_and_none_gives_nothing() -> None:
    pose = Pose2D(1.0, 2.0, -1.0)
    for truth, odometry in ((pose, None), (None, pose)):
        map_odom, odom_base = robot_transforms(truth, odometry, STAMP)
        assert _close(_pose(map_odom), Pose2D(0.0, 0.0, 0.0))
        assert _close(_pose(odom_base), pose)
    assert robot_transforms(None, None, STAMP) == []


def test_sensor_frames_match_the_profile_and_the_simulator_names() -> None:
    profile = load_profile("hilare2")
    transforms = sensor_transforms(profile, STAMP)
    assert len(transforms) == 1 + len(profile.sonars) == 33
    assert all(t.header.frame_id == "base_link" for t in transforms)
    laser = transforms[0]
    assert laser.child_frame_id == profile.laser.frame_id
    assert _close(_pose(laser), profile.laser.mount)
    by_frame = {t.child_frame_id: _pose(t) for t in transforms[1:]}
    assert set(by_frame) == {f"sonar_{i}" for i in range(1, 33)}
    for sonar in profile.sonars:
        assert _close(by_frame[sonar.frame_id], sonar.mount)


def test_the_viz_node_says_whether_it_publishes_tf() -> None:
    from rclpy.parameter import Parameter

    from hilare.viz.node import VizNode

    harness = RosHarness()
    try:
        node = harness.add(VizNode(context=harness.context))
        assert node.tf_enabled == (tf_message_class() is not None)
        off = harness.add(VizNode(context=harness.context, namespace="off",
                                  parameter_overrides=[Parameter("publish_tf", value=False)]))
        assert not off.tf_enabled
    finally:
        harness.close()


@pytest.mark.skipif(tf_message_class() is not None, reason="tf2_msgs is installed here")
def test_without_tf2_msgs_there_is_no_tf_publisher() -> None:
    from hilare.viz.node import VizNode

    harness = RosHarness()
    try:
        node = harness.add(VizNode(context=harness.context))
        assert not node.tf_enabled
        assert not [p for p in node.publishers if p.topic_name in ("/tf", "/tf_static")]
    finally:
        harness.close()
