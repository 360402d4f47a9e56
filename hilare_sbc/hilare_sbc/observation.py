"""What an SBC step sees: the odometric pose and speeds, sonar echoes and segmented obstacles.

The types mirror the posters the SBC module reads (thesis annex A; digest §6):

* :class:`SonarEchoes` is ``hilare_msgs/UsEchos`` (``/us/echos``): one range per sensor, a
  validity mask and the sensor poses in ``base_link``;
* :class:`PerceivedSegments` is ``hilare_msgs/Segments`` (``/laser/segments`` and
  ``/us/segments``): segments and left-over points in ``base_link``, already re-expressed in the
  current robot frame by the Laser module;
* :class:`Observation` bundles them with the Loco position (``/loco/position``, odom frame).

Everything is validated on construction: mis-sized or non-finite geometry raises
:class:`ValueError` with a message; a non-finite or non-positive range is simply not valid
(REP-117 infinities are normal sonar readings).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray, Pose2D

BoolArray = NDArray[np.bool_]


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class SonarEchoes:
    """One acquisition of the sonar ring, in the robot frame.

    Attributes:
        ranges: (K,) ranges [m], REP-117 (±inf and NaN allowed; they are not valid).
        valid: (K,) the sensor returned a usable echo; ANDed on construction with
            ``0 < range <= range_max`` and finiteness.
        sensor_poses: (K, 3) sensor poses ``x, y, θ`` in ``base_link`` [m, m, rad].
        range_max: detection limit [m] (``d_m`` of §3.3.1 when the sonars are the sensor).
        cone_half_angle: half opening of a sensor's cone [rad] (vertex monitoring uses it).
        points: (K, 2) echo points ``mount + r · axis`` (NaN rows where not valid); derived.
    """

    ranges: FloatArray
    valid: BoolArray
    sensor_poses: FloatArray
    range_max: float = 4.0
    cone_half_angle: float = math.radians(15.0)
    points: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        ranges = np.array(self.ranges, dtype=np.float64).reshape(-1)
        k = ranges.shape[0]
        poses = np.array(self.sensor_poses, dtype=np.float64)
        if poses.shape != (k, 3):
            raise ValueError(f"sensor_poses must have shape ({k}, 3) for {k} ranges, got "
                             f"{poses.shape}")
        if not np.all(np.isfinite(poses)):
            raise ValueError("sensor_poses must be finite")
        valid = np.array(self.valid, dtype=bool).reshape(-1)
        if valid.shape != (k,):
            raise ValueError(f"valid must have {k} entries (one per range), got {valid.shape[0]}")
        if not (math.isfinite(self.range_max) and self.range_max > 0.0):
            raise ValueError(f"range_max must be finite and > 0, got {self.range_max!r}")
        if not 0.0 <= self.cone_half_angle < math.pi / 2.0:
            raise ValueError(f"cone_half_angle must be in [0, π/2), got {self.cone_half_angle!r}")
        with np.errstate(invalid="ignore"):
            valid &= np.isfinite(ranges) & (ranges > 0.0) & (ranges <= self.range_max)
        r = np.where(valid, ranges, np.nan)
        points = np.column_stack(
            (poses[:, 0] + r * np.cos(poses[:, 2]), poses[:, 1] + r * np.sin(poses[:, 2]))
        )
        object.__setattr__(self, "ranges", _readonly(ranges))
        object.__setattr__(self, "valid", _readonly(valid))
        object.__setattr__(self, "sensor_poses", _readonly(poses))
        object.__setattr__(self, "points", _readonly(points))

    def __len__(self) -> int:
        return int(self.ranges.shape[0])

    def valid_points(self) -> FloatArray:
        """(M, 2) the echo points of the valid sensors."""
        return np.asarray(self.points[self.valid], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class PerceivedSegments:
    """Segmented obstacles in the robot frame (a ``hilare_msgs/Segments`` poster).

    Attributes:
        segments: (K, 2, 2) end points [m].
        points: (P, 2) point obstacles left over by the segmentation [m].
    """

    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self) -> None:
        seg = np.array(self.segments, dtype=np.float64)
        if seg.size == 0:
            seg = seg.reshape(0, 2, 2)
        if seg.ndim != 3 or seg.shape[1:] != (2, 2):
            raise ValueError(f"segments must have shape (K, 2, 2), got {seg.shape}")
        pts = np.array(self.points, dtype=np.float64)
        if pts.size == 0:
            pts = pts.reshape(0, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points must have shape (P, 2), got {pts.shape}")
        if not (np.all(np.isfinite(seg)) and np.all(np.isfinite(pts))):
            raise ValueError("segments and points must be finite")
        object.__setattr__(self, "segments", _readonly(seg))
        object.__setattr__(self, "points", _readonly(pts))

    @classmethod
    def from_arrays(cls, segments: ArrayLike, points: Optional[ArrayLike] = None
                    ) -> PerceivedSegments:
        """From array-likes (``points`` None: no point obstacle)."""
        return cls(np.asarray(segments, dtype=np.float64),
                   np.zeros((0, 2)) if points is None else np.asarray(points, dtype=np.float64))


@dataclass(frozen=True)
class LaserShot:
    """One servoed shot (the Laser module's shot poster, servoed mode; annex B.3).

    Attributes:
        azimuth: direction of the beam in the laser frame [rad].
        range: measured range [m]; ``inf`` when nothing returned within range.
        pose: odometric robot pose when the shot was taken.
    """

    azimuth: float
    range: float
    pose: Pose2D

    def __post_init__(self) -> None:
        if not math.isfinite(self.azimuth):
            raise ValueError(f"shot azimuth must be finite, got {self.azimuth!r}")
        if math.isnan(self.range) or self.range <= 0.0:
            raise ValueError(f"shot range must be > 0 (inf: no return), got {self.range!r}")
        if not self.pose.is_finite:
            raise ValueError("shot pose must be finite")


@dataclass(frozen=True, eq=False)
class Observation:
    """Everything one SBC step reads.

    Attributes:
        pose: odometric pose of ``base_link`` in ``odom`` (``/loco/position``).
        v: measured linear speed [m/s].
        w: measured angular speed [rad/s].
        sonar: the last sonar acquisition, or None.
        laser: laser segments and points in the current robot frame, or None.
        sonar_segments: the US module's per-side segments, or None.
        shot: the last servoed laser shot (the reply to the azimuth asked last cycle), or
            None.
    """

    pose: Pose2D
    v: float = 0.0
    w: float = 0.0
    sonar: Optional[SonarEchoes] = None
    laser: Optional[PerceivedSegments] = None
    sonar_segments: Optional[PerceivedSegments] = None
    shot: Optional[LaserShot] = None

    def __post_init__(self) -> None:
        if not self.pose.is_finite:
            raise ValueError(f"pose must be finite, got {self.pose}")
        if not (math.isfinite(self.v) and math.isfinite(self.w)):
            raise ValueError(f"speeds must be finite, got v={self.v!r}, w={self.w!r}")


__all__ = ["LaserShot", "Observation", "PerceivedSegments", "SonarEchoes"]
