"""The Laser module: segmentation of each scan, re-expressed in the current robot frame.

Each new ``/scan`` (``sensor_msgs/LaserScan``) is checked (sizes, angles), segmented
([K] §1.7.2: continuity split, least-squares fits under a mean-squared-distance bound,
leftover points kept as point obstacles), stored in ``base_link`` with the robot position
at acquisition, and written to ``/laser/segments`` at once: a new obstacle reaches Avoid one
hop after the scan, not up to a period later. Between scans, every period, the stored
segments are re-expressed in the current robot frame ([K] annex B.3: the dated poster lets a
client re-segment only after a fresh acquisition) and written again. Without a scan younger
than ``max_scan_age`` nothing is written. A scan with more than ``max_nan_fraction`` NaN ranges
(invalid measures; out-of-range beams are ±inf by REP-117) is rejected and counted like a
malformed one: an empty picture from a failing laser would tell Avoid the way is clear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from rclpy.qos import QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import LaserScan

from hilare.genom.config import ModuleConfig, param
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterReader
from hilare.genom.reports import ReportCatalog
from hilare.genom.runtime import run_node
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.segmentation import segment_scan
from hilare_msgs.msg import RobotPosition, Segment2D, Segments


class LaserReports(ReportCatalog, module_number=5):
    """Reports of Laser (module number 5); it uses the shared ones only."""


@dataclass
class LaserConfig(ModuleConfig):
    """Parameters of Laser (``config/laser.yaml``)."""

    period: float = param(0.05, "re-expression period [s]", min=0.005, max=1.0, read_only=True)
    profile: str = param("hilare2", "robot profile (laser mount)", read_only=True)
    max_scan_age: float = param(0.5, "segments of an older scan are not written [s]",
                                min=0.05, max=10.0)
    max_nan_fraction: float = param(
        0.5, "a scan with a larger fraction of NaN ranges is rejected (proposal)", min=0.0,
        max=1.0)


@dataclass
class StoredScan:
    """One segmented scan in base_link at acquisition."""

    stamp: float
    robot: Optional[RobotPosition]
    segments: np.ndarray      # (K, 2, 2) base_link
    points: np.ndarray        # (P, 2) base_link
    rejected: int


def scan_angles(msg: LaserScan) -> Optional[np.ndarray]:
    """The beam angles of a scan, or None when its fields are inconsistent."""
    n = len(msg.ranges)
    inc = msg.angle_increment
    if n < 2 or not (math.isfinite(inc) and inc != 0.0 and math.isfinite(msg.angle_min)):
        return None
    expected = msg.angle_min + inc * (n - 1)
    if abs(expected - msg.angle_max) > abs(inc) / 2 + 1e-6:
        return None
    return np.asarray(msg.angle_min + inc * np.arange(n), dtype=np.float64)


class LaserModule(GenomModule[LaserConfig]):
    """Scan acquisition and segmentation."""

    reports = LaserReports
    config_type = LaserConfig

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("laser", **node_kwargs)
        self.mount: Pose2D = load_profile(self.config.profile).laser.mount
        self.scans_rejected = 0
        self.scans_segmented = 0
        self.stored: Optional[StoredScan] = None
        self.position: PosterReader[RobotPosition] = self.add_reader("/loco/position",
                                                                     RobotPosition)
        self.create_subscription(LaserScan, "/scan", self._on_scan, QoSProfile(depth=5))
        self.segments_poster = self.add_poster("segments", Segments)
        self.add_task("segmentation", self.config.period, permanent=self._permanent)

    def _on_scan(self, msg: LaserScan) -> None:
        if self._segment(msg):
            self._write(self.now_seconds())

    def _permanent(self, now: float) -> None:
        self._write(now)

    def _write(self, now: float) -> None:
        stored = self.stored
        if stored is None or now - stored.stamp > self.config.max_scan_age:
            return
        self.segments_poster.write(self._expressed_now(stored),
                                   stamp=Time(nanoseconds=round(now * 1e9),
                                              clock_type=self.get_clock().clock_type))

    def _segment(self, msg: LaserScan) -> bool:
        """Segment and store ``msg``; False when it is rejected."""
        angles = scan_angles(msg)
        if angles is None:
            self.scans_rejected += 1
            self.get_logger().warning(
                f"scan rejected: {len(msg.ranges)} ranges do not fit angle_min "
                f"{msg.angle_min}, angle_max {msg.angle_max}, increment {msg.angle_increment} "
                f"({self.scans_rejected} so far)", throttle_duration_sec=5.0)
            return False
        ranges = np.asarray(msg.ranges, dtype=np.float64)
        nan_fraction = float(np.count_nonzero(np.isnan(ranges))) / len(ranges)
        if nan_fraction > self.config.max_nan_fraction:
            self.scans_rejected += 1
            self.get_logger().warning(
                f"scan rejected: {nan_fraction:.0%} of its ranges are NaN (max "
                f"{self.config.max_nan_fraction:.0%}; {self.scans_rejected} so far)",
                throttle_duration_sec=5.0)
            return False
        ranges = np.where((ranges < msg.range_min) | (ranges > msg.range_max), np.nan, ranges)
        result = segment_scan(angles, ranges)
        seg = result.segments.reshape(-1, 2)
        segments = self.mount.transform_points(seg).reshape(-1, 2, 2) if seg.size else (
            np.zeros((0, 2, 2)))
        points = (self.mount.transform_points(result.points) if result.points.size
                  else np.zeros((0, 2)))
        self.stored = StoredScan(
            stamp=msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
            robot=self.position.value, segments=segments, points=points,
            rejected=int(result.n_invalid))
        self.scans_segmented += 1
        return True

    def _expressed_now(self, stored: StoredScan) -> Segments:
        """The stored segments in the current robot frame (odometric motion since acquisition)."""
        segments, points = stored.segments, stored.points
        now_robot = self.position.value
        if stored.robot is not None and now_robot is not None:
            then = Pose2D(stored.robot.x, stored.robot.y, stored.robot.theta)
            current = Pose2D(now_robot.x, now_robot.y, now_robot.theta)
            motion = current.inverse().compose(then)  # acquisition frame in the current one
            if segments.size:
                segments = motion.transform_points(segments.reshape(-1, 2)).reshape(-1, 2, 2)
            if points.size:
                points = motion.transform_points(points)
        out = Segments()
        out.header.frame_id = "base_link"
        out.acquired = Time(nanoseconds=round(stored.stamp * 1e9)).to_msg()
        # the pose the segments are expressed at: the current one once re-expressed
        expressed_at = now_robot if (stored.robot is not None and now_robot is not None) \
            else stored.robot
        if expressed_at is not None:
            out.robot = expressed_at
        for (x1, y1), (x2, y2) in segments:
            out.segments.append(Segment2D(
                x1=float(x1), y1=float(y1), x2=float(x2), y2=float(y2),
                distance=float(_segment_distance(x1, y1, x2, y2))))
        out.point_x = points[:, 0].astype(np.float32).tolist()
        out.point_y = points[:, 1].astype(np.float32).tolist()
        out.rejected_measures = stored.rejected
        return out


def _segment_distance(x1: float, y1: float, x2: float, y2: float) -> float:
    """Distance from the origin to the segment."""
    dx, dy = x2 - x1, y2 - y1
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, -(x1 * dx + y1 * dy) / length2))
    return math.hypot(x1 + t * dx, y1 + t * dy)


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare laser``."""
    return run_node(LaserModule, args)
