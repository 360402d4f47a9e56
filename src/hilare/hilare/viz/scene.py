"""Map-frame geometry of a run, for plots and markers (numpy and shapely, no ROS).

Sensor data arrive in the robot's frames and are dated. Drawing them on the map needs the robot
pose at their date — the reason every Hilare2 sensor poster is dated and carries the robot
position at acquisition ([K B.1, B.3], digest ``seed-architecture.md`` §1.6) — and the
sensor's mount on the body (robot profile, digest §3.1 and §3.4).

Frames follow REP-103/105: ``map`` (the simulator's world), ``odom``, ``base_link``, ``laser``,
``sonar_<i>``. The simulator starts odometry at the true start pose, so odom ≈ map up to
odometric drift; data dated in ``odom`` are drawn in ``map`` with that approximation unless a
ground-truth pose is available.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Optional

import numpy as np
import shapely
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray, Pose2D, polar_to_points
from hilare.models.world import World

DEFAULT_MAX_GAP = 0.25
"""[s] a pose track answers for dates at most this far from its nearest sample (ground truth
comes at 20 Hz, odometry at 40-50 Hz); beyond it the pose is unknown, not extrapolated."""
SONAR_ARC_POINTS = 7
"""Points on the far arc of a drawn sonar cone (apex + arc: a fan of 6 triangles)."""
CIRCLE_POINTS = 32
"""Vertices of a drawn circle (band bubbles)."""


def _finite_number(value: float, what: str) -> float:
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return x


@dataclass(frozen=True)
class PoseTrack:
    """Dated planar poses (ground truth or odometry), sorted by date.

    Attributes:
        times: (N,) dates [s], non-decreasing.
        poses: (N, 3) ``x, y, θ`` [m, m, rad].
    """

    times: FloatArray
    poses: FloatArray

    @classmethod
    def from_samples(cls, times: ArrayLike, poses: ArrayLike) -> PoseTrack:
        """A track from dates (N,) and poses (N, 3), sorted by date (stable).

        Raises:
            ValueError: mismatched shapes or a non-finite value.
        """
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        p = np.asarray(poses, dtype=np.float64)
        if p.size == 0:
            p = p.reshape(0, 3)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] != t.shape[0]:
            raise ValueError(f"a pose track needs times (N,) and poses (N, 3), got {t.shape} "
                             f"and {p.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("pose track dates and poses must be finite")
        order = np.argsort(t, kind="stable")
        return cls(times=t[order], poses=p[order])

    @classmethod
    def empty(cls) -> PoseTrack:
        """A track without samples."""
        return cls.from_samples(np.zeros(0), np.zeros((0, 3)))

    def __len__(self) -> int:
        return int(self.times.shape[0])

    @property
    def positions(self) -> FloatArray:
        """(N, 2) ``x, y`` [m]."""
        return self.poses[:, :2]

    def at(self, t: float, max_gap: float = DEFAULT_MAX_GAP) -> Optional[Pose2D]:
        """The pose at date ``t`` [s], interpolated linearly between the two samples around it
        (θ unwrapped first, so a turn through ±π interpolates the short way); None when the
        nearest sample is more than ``max_gap`` seconds away."""
        if max_gap < 0.0:
            raise ValueError(f"max_gap must be >= 0, got {max_gap!r}")
        n = len(self)
        if n == 0 or not math.isfinite(t):
            return None
        i = int(np.searchsorted(self.times, t))
        before = i - 1 if i > 0 else None
        after = i if i < n else None
        gaps = [abs(t - self.times[j]) for j in (before, after) if j is not None]
        if min(gaps) > max_gap:
            return None
        if before is None or after is None:
            x, y, theta = self.poses[before if after is None else after]
            return Pose2D(float(x), float(y), float(theta))
        t0, t1 = self.times[before], self.times[after]
        ratio = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
        p0, p1 = self.poses[before], self.poses[after]
        dtheta = math.remainder(float(p1[2] - p0[2]), 2.0 * math.pi)  # shortest turn
        return Pose2D(float(p0[0] + ratio * (p1[0] - p0[0])),
                      float(p0[1] + ratio * (p1[1] - p0[1])),
                      math.remainder(float(p0[2] + ratio * dtheta), 2.0 * math.pi))


def scan_points(ranges: ArrayLike, angle_min: float, angle_increment: float, range_min: float,
                range_max: float, robot: Pose2D, mount: Pose2D) -> FloatArray:
    """The points (N, 2) a laser scan hit, in the robot's parent frame.

    Beam ``i`` points at ``angle_min + i·angle_increment`` in the laser frame; ranges outside
    [range_min, range_max] and non-finite ones (REP-117: ±inf out of range, NaN faulty) hit
    nothing. The laser frame is ``robot ⊕ mount`` (digest §3.4: a scan is dated with the robot
    pose at acquisition).

    Raises:
        ValueError: a non-finite or zero angle increment, ranges not one-dimensional.
    """
    r = np.asarray(ranges, dtype=np.float64)
    if r.ndim != 1:
        raise ValueError(f"scan ranges must be one-dimensional, got shape {r.shape}")
    step = _finite_number(angle_increment, "scan angle_increment")
    if step == 0.0:
        raise ValueError("scan angle_increment must not be zero")
    start = _finite_number(angle_min, "scan angle_min")
    angles = start + step * np.arange(r.shape[0], dtype=np.float64)
    with np.errstate(invalid="ignore"):
        hit = np.isfinite(r) & (r >= range_min) & (r <= range_max)
    local = polar_to_points(r[hit], angles[hit])
    return robot.compose(mount).transform_points(local).reshape(-1, 2)


def sonar_cone(apex: Pose2D, distance: float, half_angle: float,
               arc_points: int = SONAR_ARC_POINTS) -> FloatArray:
    """The sector (arc_points + 1, 2) a sonar echo may come from: the apex, then the far arc
    from −half_angle to +half_angle about the sensor axis at ``distance``.

    The echo is the nearest point of the cone of full opening 2σ, not a point on the axis
    ([K ch. 2.3.1, fig. 2.6], digest §3.1 "cone").

    Raises:
        ValueError: distance not finite and > 0, half-angle not in (0, π/2], arc_points < 2.
    """
    d = float(distance)
    if not (math.isfinite(d) and d > 0.0):
        raise ValueError(f"sonar cone distance must be finite and > 0, got {distance!r}")
    if not 0.0 < half_angle <= math.pi / 2.0:
        raise ValueError(f"sonar cone half-angle must be in (0, pi/2], got {half_angle!r}")
    if arc_points < 2:
        raise ValueError(f"a sonar cone needs at least 2 arc points, got {arc_points}")
    angles = np.linspace(-half_angle, half_angle, arc_points)
    local = np.vstack([np.zeros((1, 2)), polar_to_points(np.full(arc_points, d), angles)])
    return apex.transform_points(local)


def sonar_cones(robot: Pose2D, mounts: Sequence[Pose2D], ranges: ArrayLike, half_angle: float,
                range_min: float, range_max: float) -> list[FloatArray]:
    """The cones (see :func:`sonar_cone`) of the sensors whose range is a usable echo
    (finite, within [range_min, range_max]); sensor ``k`` sits at ``robot ⊕ mounts[k]``."""
    r = np.asarray(ranges, dtype=np.float64).reshape(-1)
    if r.shape[0] != len(mounts):
        raise ValueError(f"{r.shape[0]} sonar ranges for {len(mounts)} sensor mounts")
    cones = []
    for mount, distance in zip(mounts, r, strict=True):
        if math.isfinite(distance) and range_min <= distance <= range_max and distance > 0.0:
            cones.append(sonar_cone(robot.compose(mount), float(distance), half_angle))
    return cones


def segments_to_map(segments: ArrayLike, robot: Pose2D) -> FloatArray:
    """Segments (M, 4) ``x1, y1, x2, y2`` or (M, 2, 2) in the robot frame, as (M, 2, 2) in the
    robot's parent frame; segments with a non-finite coordinate are dropped.

    Segments are expressed in the robot frame at their date ([K ch. 1.7.2]: "segments in the
    robot frame"); ``robot`` is the robot pose at that date."""
    s = np.asarray(segments, dtype=np.float64)
    if s.size == 0:
        return np.zeros((0, 2, 2))
    if s.ndim == 2 and s.shape[1] == 4:
        s = s.reshape(-1, 2, 2)
    if s.ndim != 3 or s.shape[1:] != (2, 2):
        raise ValueError(f"segments must have shape (M, 4) or (M, 2, 2), got {s.shape}")
    s = s[np.all(np.isfinite(s), axis=(1, 2))]
    return robot.transform_points(s.reshape(-1, 2)).reshape(-1, 2, 2)


def points_to_map(points: ArrayLike, robot: Pose2D) -> FloatArray:
    """Points (N, 2) in the robot frame, in its parent frame; non-finite points dropped."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    p = p[np.all(np.isfinite(p), axis=1)]
    return robot.transform_points(p).reshape(-1, 2)


def circle(center: ArrayLike, radius: float, points: int = CIRCLE_POINTS) -> FloatArray:
    """``points`` vertices (points, 2) of the circle, counter-clockwise, not closed.

    Raises:
        ValueError: a negative or non-finite radius, fewer than 3 points.
    """
    r = float(radius)
    if not (math.isfinite(r) and r >= 0.0):
        raise ValueError(f"circle radius must be finite and >= 0, got {radius!r}")
    if points < 3:
        raise ValueError(f"a circle needs at least 3 points, got {points}")
    c = np.asarray(center, dtype=np.float64).reshape(2)
    angles = np.linspace(0.0, 2.0 * math.pi, points, endpoint=False)
    return c + polar_to_points(np.full(points, r), angles)


def _edges(edges: ArrayLike) -> FloatArray:
    e = np.asarray(edges, dtype=np.float64)
    return e.reshape(-1, 2, 2) if e.size else np.zeros((0, 2, 2))


def _triangles(triangles: ArrayLike) -> FloatArray:
    t = np.asarray(triangles, dtype=np.float64)
    return t.reshape(-1, 3, 2) if t.size else np.zeros((0, 3, 2))


@dataclass(frozen=True)
class WorldSketch:
    """What a map drawing needs: obstacle edges, and the insides of solid obstacles as
    triangles, each split into known (in the map US_VIR and planners are given) and unknown.

    Attributes:
        name: the world's name.
        known_edges, unknown_edges: (M, 2, 2) segments [m].
        known_triangles, unknown_triangles: (T, 3, 2) triangles [m].
        profile: name of the robot profile of the run, when known ("" otherwise).
    """

    name: str
    known_edges: FloatArray
    unknown_edges: FloatArray
    known_triangles: FloatArray
    unknown_triangles: FloatArray
    profile: str = ""

    @classmethod
    def from_arrays(cls, name: str, known_edges: ArrayLike, unknown_edges: ArrayLike,
                    known_triangles: ArrayLike, unknown_triangles: ArrayLike,
                    profile: str = "") -> WorldSketch:
        """A sketch from array-likes (empty ones allowed)."""
        return cls(name=name, known_edges=_edges(known_edges),
                   unknown_edges=_edges(unknown_edges),
                   known_triangles=_triangles(known_triangles),
                   unknown_triangles=_triangles(unknown_triangles), profile=profile)

    @classmethod
    def from_world(cls, world: World, t: float = 0.0, profile: str = "") -> WorldSketch:
        """The obstacles of ``world`` at time ``t`` [s] (moving obstacles where they are
        then)."""
        segments = world.segments(t)
        edges = np.stack([segments.starts, segments.ends], axis=1)
        triangles: dict[bool, list[FloatArray]] = {True: [], False: []}
        for obstacle in world.obstacles:
            if not obstacle.closed:
                continue
            parts = shapely.get_parts(shapely.constrained_delaunay_triangles(
                obstacle.geometry(t)))
            for part in parts:
                triangles[obstacle.known].append(
                    np.asarray(part.exterior.coords, dtype=np.float64)[:3])
        return cls.from_arrays(world.name, edges[segments.known], edges[~segments.known],
                               triangles[True], triangles[False], profile)

    @property
    def empty(self) -> bool:
        """True when there is nothing to draw."""
        return not any(a.size for a in (self.known_edges, self.unknown_edges,
                                         self.known_triangles, self.unknown_triangles))

    def bounds(self) -> Optional[tuple[float, float, float, float]]:
        """``(xmin, ymin, xmax, ymax)`` of everything drawn, None when empty."""
        pts = np.concatenate([a.reshape(-1, 2) for a in (
            self.known_edges, self.unknown_edges, self.known_triangles,
            self.unknown_triangles)])
        if pts.size == 0:
            return None
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


# -- dated sensor and poster samples, and where they are on the map ---------------------------

PoseLookup = Callable[[float], Optional[Pose2D]]
"""The robot pose (base_link in map) at a date [s], None when unknown."""

ROBOT_FRAMES = frozenset({"base_link", ""})
WORLD_FRAMES = frozenset({"map", "odom"})  # odom ≈ map in the simulator (module docstring)


@dataclass(frozen=True, eq=False)
class ScanSample:
    """One laser scan (``sensor_msgs/LaserScan``), REP-117 ranges."""

    stamp: float
    ranges: FloatArray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float


@dataclass(frozen=True)
class RangeSample:
    """One sonar reading (``sensor_msgs/Range`` in frame ``sonar_<sensor>``)."""

    stamp: float
    sensor: int
    range: float
    range_min: float
    range_max: float
    half_angle: float


@dataclass(frozen=True, eq=False)
class SegmentsSample:
    """One ``hilare_msgs/Segments`` poster value: segments (M, 4) and points (N, 2) in
    ``base_link`` at ``stamp``; ``robot`` is the (odometric) pose at ``acquired``."""

    stamp: float
    acquired: float
    robot: Optional[Pose2D]
    segments: FloatArray
    points: FloatArray


@dataclass(frozen=True, eq=False)
class ForceSample:
    """Avoid's planar forces in ``frame`` (``base_link``, ``odom`` or ``map``).

    Attributes:
        origin: (2,) where the forces apply, in ``frame`` (Avoid: the control point, [K ch.
            1.5]); None for the robot's reference point.
        vectors: named force vectors (2,) in ``frame``, e.g. ``attraction`` and ``repulsion``
            ([K ch. 1]: F = F_g + ΣF_rep).
    """

    stamp: float
    frame: str
    origin: Optional[FloatArray]
    vectors: Mapping[str, FloatArray]


@dataclass(frozen=True, eq=False)
class BandSample:
    """Band bubbles: centres (N, 2) and radii (N,) in ``frame``."""

    stamp: float
    frame: str
    centres: FloatArray
    radii: FloatArray


def scan_in_map(sample: ScanSample, pose_at: PoseLookup, mount: Pose2D) -> Optional[FloatArray]:
    """The scan's hits (N, 2) in ``map``, with the robot pose at the scan's date (None when
    that pose is unknown)."""
    robot = pose_at(sample.stamp)
    if robot is None:
        return None
    return scan_points(sample.ranges, sample.angle_min, sample.angle_increment,
                       sample.range_min, sample.range_max, robot, mount)


def sonar_in_map(samples: Sequence[RangeSample], pose_at: PoseLookup,
                 mounts: Mapping[int, Pose2D]) -> list[FloatArray]:
    """The echo cones of ``samples`` in ``map``, each with the robot pose at its own date;
    readings of unknown sensors or without a usable echo draw nothing."""
    cones = []
    for s in samples:
        mount = mounts.get(s.sensor)
        robot = pose_at(s.stamp)
        if mount is None or robot is None:
            continue
        cones += sonar_cones(robot, [mount], [s.range], s.half_angle, s.range_min,
                             s.range_max)
    return cones


def segments_pose(sample: SegmentsSample, pose_at: PoseLookup) -> Optional[Pose2D]:
    """The pose of the frame the segments are in: the robot at the poster's date when known
    (ground truth in the simulator), else the acquisition pose the poster carries (exact when
    the poster is dated at acquisition, as US's is; Laser re-expresses its segments at every
    period, so the odometric motion since acquisition is then ignored)."""
    robot = pose_at(sample.stamp)
    return robot if robot is not None else sample.robot


def segments_in_map(sample: SegmentsSample, pose_at: PoseLookup
                    ) -> tuple[FloatArray, FloatArray]:
    """The segments (M, 2, 2) and leftover points (N, 2) of ``sample`` in ``map`` (empty when
    no pose is known)."""
    robot = segments_pose(sample, pose_at)
    if robot is None:
        return np.zeros((0, 2, 2)), np.zeros((0, 2))
    return segments_to_map(sample.segments, robot), points_to_map(sample.points, robot)


def frame_pose(frame: str, stamp: float, pose_at: PoseLookup) -> Optional[Pose2D]:
    """The pose in ``map`` of ``frame`` at ``stamp``: identity for ``map``/``odom``, the robot
    pose for ``base_link`` (or an empty frame); None for another frame or an unknown pose."""
    if frame in WORLD_FRAMES:
        return Pose2D()
    if frame in ROBOT_FRAMES:
        return pose_at(stamp)
    return None


def force_in_map(sample: ForceSample, pose_at: PoseLookup
                 ) -> Optional[tuple[FloatArray, dict[str, FloatArray]]]:
    """``(origin, vectors)`` in ``map``: the point the forces apply at and each force rotated
    from ``sample.frame``; None when a pose it needs is unknown."""
    frame = frame_pose(sample.frame, sample.stamp, pose_at)
    if frame is None:
        return None
    if sample.origin is None:
        robot = pose_at(sample.stamp)
        if robot is None:
            return None
        origin = robot.position
    else:
        origin = frame.transform_points(np.asarray(sample.origin, dtype=np.float64).reshape(2))
    c, s = math.cos(frame.theta), math.sin(frame.theta)
    vectors = {}
    for name, vector in sample.vectors.items():
        fx, fy = (float(v) for v in np.asarray(vector, dtype=np.float64).reshape(2))
        vectors[name] = np.array([c * fx - s * fy, s * fx + c * fy])
    return origin, vectors


def band_in_map(sample: BandSample, pose_at: PoseLookup
                ) -> Optional[tuple[FloatArray, FloatArray]]:
    """Bubble centres (N, 2) in ``map`` and radii (N,); None for an unknown frame or pose."""
    frame = frame_pose(sample.frame, sample.stamp, pose_at)
    if frame is None:
        return None
    return frame.transform_points(sample.centres).reshape(-1, 2), sample.radii
