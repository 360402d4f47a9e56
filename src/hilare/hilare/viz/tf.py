"""The robot's frames as ``geometry_msgs/TransformStamped`` (REP-105: map -> odom -> base_link,
then the laser and the 32 sonars on base_link), for ``/tf`` and ``/tf_static``.

The transforms themselves need only ``geometry_msgs``; the ``tf2_msgs/TFMessage`` that carries
them on ``/tf`` is imported by :func:`tf_message_class`, which returns None where that package
is not installed (the PyPI wheels of this machine have no ``tf2_msgs``): the viz node then
publishes markers in ``map`` only.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, Optional

from geometry_msgs.msg import TransformStamped

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"


def tf_message_class() -> Optional[Any]:
    """``tf2_msgs.msg.TFMessage``, or None when ``tf2_msgs`` is not installed."""
    try:
        return importlib.import_module("tf2_msgs.msg").TFMessage
    except ImportError:
        return None


def planar_transform(parent: str, child: str, pose: Pose2D, stamp: Any) -> TransformStamped:
    """The transform placing ``child`` at ``pose`` in ``parent`` (z = 0, yaw only)."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x = float(pose.x)
    msg.transform.translation.y = float(pose.y)
    msg.transform.rotation.z = math.sin(pose.theta / 2.0)
    msg.transform.rotation.w = math.cos(pose.theta / 2.0)
    return msg


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """``a ∘ b``: ``b`` expressed in ``a``'s parent frame."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose2D(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y,
                  math.remainder(a.theta + b.theta, math.tau))


def inverse(a: Pose2D) -> Pose2D:
    """The pose ``a⁻¹`` with ``a ∘ a⁻¹`` the identity."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose2D(-c * a.x - s * a.y, s * a.x - c * a.y, -a.theta)


def robot_transforms(truth: Optional[Pose2D], odometry: Optional[Pose2D],
                     stamp: Any) -> list[TransformStamped]:
    """map -> odom and odom -> base_link. With both poses, map -> odom is the odometric drift
    (``truth ∘ odometry⁻¹``), so that map -> base_link is the true pose; with one of them,
    odom coincides with map and base_link sits at that pose; with none, nothing."""
    if odometry is None and truth is None:
        return []
    if odometry is None:
        assert truth is not None
        return [planar_transform(MAP_FRAME, ODOM_FRAME, Pose2D(0.0, 0.0, 0.0), stamp),
                planar_transform(ODOM_FRAME, BASE_FRAME, truth, stamp)]
    drift = compose(truth, inverse(odometry)) if truth is not None else Pose2D(0.0, 0.0, 0.0)
    return [planar_transform(MAP_FRAME, ODOM_FRAME, drift, stamp),
            planar_transform(ODOM_FRAME, BASE_FRAME, odometry, stamp)]


def sensor_transforms(profile: RobotProfile, stamp: Any) -> list[TransformStamped]:
    """base_link -> the laser frame and -> each sonar's frame (``sonar_<i>``), for
    ``/tf_static``: the frames the ``LaserScan`` and ``Range`` messages name."""
    out = [planar_transform(BASE_FRAME, profile.laser.frame_id, profile.laser.mount, stamp)]
    out += [planar_transform(BASE_FRAME, sonar.frame_id, sonar.mount, stamp)
            for sonar in profile.sonars]
    return out
