"""The live scene behind ``/viz/robot``: the latest dated samples, turned into markers (no ROS).

The node feeds samples as they arrive; every publication period it asks for the markers. Each
sample is drawn with the robot pose at its own date, taken from a short history of ground
truth (simulator) or, without it, of odometry (odom ≈ map, see :mod:`hilare.viz.scene`).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Optional

import numpy as np

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare.viz import markers as mk
from hilare.viz.scene import (
    DEFAULT_MAX_GAP,
    BandSample,
    ForceSample,
    PoseTrack,
    RangeSample,
    ScanSample,
    SegmentsSample,
    WorldSketch,
    band_in_map,
    force_in_map,
    scan_in_map,
    segments_in_map,
    sonar_in_map,
)

POSE_HISTORY = 2.0  # [s] of poses kept to date samples that arrive late
SONAR_WINDOW = 0.1  # [s] readings this much older than the newest one are still drawn (a cycle)
STALE_AFTER = 1.0  # [s] a sample older than this (vs the newest pose) is no longer drawn
TRAIL_SPACING = 0.02  # [m] between two trail points
TRAIL_MAX_POINTS = 5000
FORCE_METRES_PER_UNIT = 0.5  # drawn arrow length per unit of force


class LiveScene:
    """The latest world and robot data of a running system.

    Args:
        profile: the robot (footprint, laser and sonar mounts).
        sketch: the world to draw on ``/viz/world``.
    """

    def __init__(self, profile: RobotProfile, sketch: WorldSketch) -> None:
        self.profile = profile
        self.sketch = sketch
        self.laser_mount = profile.laser.mount
        self.sonar_mounts = {s.index: s.mount for s in profile.sonars}
        self._truth: deque[tuple[float, float, float, float]] = deque()
        self._odometry: deque[tuple[float, float, float, float]] = deque()
        self._tracks: dict[str, PoseTrack] = {}
        self.trail: list[tuple[float, float]] = []
        self.scan: Optional[ScanSample] = None
        self.sonar: dict[int, RangeSample] = {}
        self.segments: dict[str, SegmentsSample] = {}
        self.force: Optional[ForceSample] = None
        self.band: Optional[BandSample] = None
        self.rejected = 0  # samples refused: non-finite, or dated before the newest pose

    # ----------------------------------------------------------------- inputs
    def _add_pose(self, history: deque[tuple[float, float, float, float]], name: str,
                  stamp: float, pose: Pose2D) -> bool:
        if not (math.isfinite(stamp) and pose.is_finite) or (history and stamp < history[-1][0]):
            self.rejected += 1
            return False
        history.append((stamp, pose.x, pose.y, pose.theta))
        while history and history[0][0] < stamp - POSE_HISTORY:
            history.popleft()
        self._tracks.pop(name, None)
        return True

    def add_truth(self, stamp: float, pose: Pose2D) -> None:
        """A ground-truth pose (``/sim/truth``); extends the trail."""
        if self._add_pose(self._truth, "truth", stamp, pose):
            self._extend_trail(pose)

    def add_odometry(self, stamp: float, pose: Pose2D) -> None:
        """An odometric pose (``/loco/position``); extends the trail when there is no truth."""
        if self._add_pose(self._odometry, "odometry", stamp, pose) and not self._truth:
            self._extend_trail(pose)

    def _extend_trail(self, pose: Pose2D) -> None:
        if self.trail and math.hypot(pose.x - self.trail[-1][0],
                                     pose.y - self.trail[-1][1]) < TRAIL_SPACING:
            return
        self.trail.append((pose.x, pose.y))
        if len(self.trail) > TRAIL_MAX_POINTS:
            del self.trail[: len(self.trail) - TRAIL_MAX_POINTS]

    def add_scan(self, sample: ScanSample) -> None:
        """The latest laser scan."""
        self.scan = sample

    def add_range(self, sample: RangeSample) -> None:
        """A sonar reading (the latest per sensor is kept)."""
        self.sonar[sample.sensor] = sample

    def add_segments(self, source: str, sample: SegmentsSample) -> None:
        """The latest segments of ``source`` (``laser`` or ``us``)."""
        if source not in ("laser", "us"):
            raise ValueError(f"segments source must be 'laser' or 'us', got {source!r}")
        self.segments[source] = sample

    def set_force(self, sample: ForceSample) -> None:
        """Avoid's latest force."""
        self.force = sample

    def set_band(self, sample: BandSample) -> None:
        """Band's latest bubbles."""
        self.band = sample

    # ----------------------------------------------------------------- poses
    def _track(self, name: str) -> PoseTrack:
        track = self._tracks.get(name)
        if track is None:
            history = self._truth if name == "truth" else self._odometry
            data = np.array(history, dtype=np.float64).reshape(-1, 4)
            track = PoseTrack.from_samples(data[:, 0], data[:, 1:])
            self._tracks[name] = track
        return track

    def pose_at(self, stamp: float) -> Optional[Pose2D]:
        """The robot pose at ``stamp``: ground truth when there is any, else odometry."""
        name = "truth" if self._truth else "odometry"
        return self._track(name).at(stamp, DEFAULT_MAX_GAP)

    def current(self) -> Optional[tuple[float, Pose2D]]:
        """The newest pose and its date (truth first)."""
        history = self._truth or self._odometry
        if not history:
            return None
        t, x, y, theta = history[-1]
        return t, Pose2D(x, y, theta)

    # ----------------------------------------------------------------- markers
    def world_markers(self) -> list[mk.MarkerSpec]:
        """The ``/viz/world`` markers."""
        return mk.world_markers(self.sketch)

    def robot_markers(self) -> list[mk.MarkerSpec]:
        """The ``/viz/robot`` markers; layers without fresh data are empty (DELETE)."""
        now = self.current()
        empty = np.zeros((0, 2))
        if now is None:
            footprint = mk.MarkerSpec(mk.NS_FOOTPRINT, 0, "line_list", empty,
                                      mk.FOOTPRINT_COLOR, mk.FOOTPRINT_WIDTH)
            newest = -math.inf
        else:
            newest, pose = now
            footprint = mk.footprint_marker(self.profile, pose)

        def fresh(stamp: float) -> bool:
            return stamp >= newest - STALE_AFTER

        laser = None
        if self.scan is not None and fresh(self.scan.stamp):
            laser = scan_in_map(self.scan, self.pose_at, self.laser_mount)
        latest_sonar = max((s.stamp for s in self.sonar.values()), default=-math.inf)
        readings = [s for s in self.sonar.values()
                    if s.stamp >= latest_sonar - SONAR_WINDOW and fresh(s.stamp)]
        out = [footprint, mk.trail_marker(self.trail),
               mk.laser_marker(laser if laser is not None else empty),
               mk.sonar_marker(sonar_in_map(readings, self.pose_at, self.sonar_mounts))]
        for source, ns, color in (("laser", mk.NS_LASER_SEGMENTS, mk.LASER_SEGMENT_COLOR),
                                  ("us", mk.NS_US_SEGMENTS, mk.US_SEGMENT_COLOR)):
            sample = self.segments.get(source)
            drawn = (segments_in_map(sample, self.pose_at)[0]
                     if sample is not None and fresh(sample.stamp) else np.zeros((0, 2, 2)))
            out.append(mk.segments_marker(ns, drawn, color))
        if self.force is not None:
            placed = force_in_map(self.force, self.pose_at) if fresh(self.force.stamp) else None
            if placed is None:  # zero forces draw nothing
                zero = dict.fromkeys(self.force.vectors, np.zeros(2))
                out += mk.force_markers(np.zeros(2), zero)
            else:
                out += mk.force_markers(placed[0], placed[1], FORCE_METRES_PER_UNIT)
        if self.band is not None:
            bubbles = band_in_map(self.band, self.pose_at) if fresh(self.band.stamp) else None
            out += mk.band_markers(*(bubbles if bubbles is not None
                                     else (np.zeros((0, 2)), np.zeros(0))))
        return out
