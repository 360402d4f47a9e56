"""Virtual measures without ROS ([K] §2.3.1; digest ``seed-architecture.md`` §3.3).

From the known map, the current (odometric) pose and a sensor model, compute the echoes the
real ring should see, in polygon mode (exact ray casting against the map's segments, the same
code as the simulator) or in bitmap mode (the map rasterised once, rays marched in the grid:
the cost does not grow with the map). Virtual obstacles (e.g. a corridor around a trajectory,
[K] p. 40) are added to both.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional

import numpy as np

from hilare.models.bitmap import Raster
from hilare.models.geometry import Pose2D
from hilare.models.raycast import cast
from hilare.models.robot import LaserSpec, RobotProfile, SonarModelSpec
from hilare.models.sensors import SonarReading, SonarRing, apply_range_limits
from hilare.models.world import SegmentSet, World

POLYGON, BITMAP = 0, 1
"""Computation modes (the constants of ``UsVirSetMode``)."""
DEFAULT_RESOLUTION = 0.05  # [m] bitmap cell


class VirtualSensors:
    """The virtual ring (and scanner) over a known map plus virtual obstacles."""

    def __init__(self, known: World, profile: RobotProfile, resolution: float = DEFAULT_RESOLUTION
                 ) -> None:
        self.profile = profile
        self._order = np.array([s.index for s in profile.sonars])  # ring position -> number
        self.base_segments = known.segments()
        self.virtual: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.mode = POLYGON
        self.resolution = resolution
        self.noise_sigma = 0.0
        self.specular = False
        self.model = dataclasses.replace(profile.sonar_model, noise_sigma=0.0,
                                         noise_fraction=0.0, crosstalk=False)
        self._rebuild()

    # ----------------------------------------------------------------- configuration
    def set_mode(self, mode: int, resolution: Optional[float] = None) -> Optional[str]:
        """Select POLYGON or BITMAP; None when accepted, else why not."""
        if mode not in (POLYGON, BITMAP):
            return f"mode must be 0 (POLYGON) or 1 (BITMAP), got {mode}"
        if resolution is not None and resolution > 0.0:
            if not (math.isfinite(resolution) and 0.005 <= resolution <= 1.0):
                return f"resolution must be in [0.005, 1] m, got {resolution}"
            self.resolution = resolution
        self.mode = mode
        self._rebuild()
        return None

    def set_sensor_model(self, cone_half_angle: float, rays_per_cone: int, range_min: float,
                         range_max: float, noise_sigma: float, specular: bool,
                         critical_angle: float) -> Optional[str]:
        """Change the virtual sonar; None when accepted, else why not."""
        if not (0.0 < cone_half_angle < math.pi / 2):
            return f"cone_half_angle must be in (0, pi/2), got {cone_half_angle}"
        if rays_per_cone < 1 or rays_per_cone % 2 == 0:
            return f"rays_per_cone must be odd and >= 1, got {rays_per_cone}"
        if not (0.0 <= range_min < range_max and math.isfinite(range_max)):
            return f"need 0 <= range_min < range_max, got {range_min}, {range_max}"
        if not (math.isfinite(noise_sigma) and noise_sigma >= 0.0):
            return f"noise_sigma must be finite and >= 0, got {noise_sigma}"
        if not (0.0 <= critical_angle <= math.pi / 2):
            return f"specular_critical_angle must be in [0, pi/2], got {critical_angle}"
        self.model = dataclasses.replace(
            self.model, cone_half_angle=cone_half_angle, rays_per_cone=rays_per_cone,
            range_min=range_min, range_max=range_max, noise_sigma=noise_sigma,
            specular_critical_angle=critical_angle if specular else math.pi / 2)
        self.specular = specular
        self._rebuild()
        return None

    def add_obstacle(self, name: str, xs: list[float], ys: list[float], closed: bool
                     ) -> Optional[str]:
        """Add a virtual polyline obstacle (map frame); None when accepted."""
        if not name:
            return "a virtual obstacle needs a name"
        if len(xs) != len(ys) or len(xs) < 2:
            return f"need as many x as y and at least 2 points, got {len(xs)} x, {len(ys)} y"
        pts = np.column_stack([xs, ys]).astype(np.float64)
        if not np.isfinite(pts).all():
            return "virtual obstacle points must be finite"
        if closed:
            pts = np.vstack([pts, pts[:1]])
        self.virtual[name] = (pts[:-1], pts[1:])
        self._rebuild()
        return None

    def remove_obstacle(self, name: str) -> Optional[str]:
        """Remove a virtual obstacle; None when it existed."""
        if self.virtual.pop(name, None) is None:
            return f"no virtual obstacle named {name!r}"
        self._rebuild()
        return None

    def _rebuild(self) -> None:
        parts = [self.base_segments] + [
            SegmentSet.from_arrays(s, e, known=True) for s, e in self.virtual.values()]
        self.segments = SegmentSet.concatenate(parts)
        self.ring = SonarRing(self.profile.sonars, self.model)
        self.raster: Optional[Raster] = None
        if self.mode == BITMAP and len(self.segments):
            self.raster = Raster.from_segments(self.segments.starts, self.segments.ends,
                                               self.resolution)

    # ----------------------------------------------------------------- measures
    def sonar(self, pose: Pose2D, rng: Optional[np.random.Generator]) -> SonarReading | np.ndarray:
        """Virtual echoes from ``pose`` (map frame): a :class:`SonarReading` in polygon mode,
        the (32,) ranges in bitmap mode."""
        if self.mode == POLYGON or self.raster is None:
            return self.ring.fire(self.segments, pose, rng if self.noise_sigma or
                                  self.model.noise_sigma else None)
        return self._bitmap_sonar(pose, rng)

    def sonar_ranges(self, pose: Pose2D, rng: Optional[np.random.Generator]) -> np.ndarray:
        """The virtual ranges by sensor number (position 0 = sensor 1), REP-117 infinities."""
        reading = self.sonar(pose, rng)
        ranges = reading.ranges if isinstance(reading, SonarReading) else reading
        by_number = np.full(self._order.size, np.inf)
        by_number[self._order - 1] = ranges
        return by_number

    def _bitmap_sonar(self, pose: Pose2D, rng: Optional[np.random.Generator]) -> np.ndarray:
        assert self.raster is not None
        mounts = [s.mount for s in self.profile.sonars]
        world = [pose.compose(m) for m in mounts]
        offsets = self.model.ray_offsets()
        origins = np.repeat([[w.x, w.y] for w in world], offsets.size, axis=0)
        angles = (np.array([w.theta for w in world])[:, None] + offsets[None, :]).ravel()
        hits = self.raster.cast(origins, angles, self.model.range_max)
        ranges = hits.reshape(len(mounts), offsets.size).min(axis=1)
        if rng is not None and self.model.noise_sigma > 0.0:
            finite = np.isfinite(ranges)
            ranges[finite] += self.model.noise_sigma * rng.standard_normal(int(finite.sum()))
        return apply_range_limits(ranges, self.model.range_min, self.model.range_max)

    def laser(self, pose: Pose2D, spec: LaserSpec) -> np.ndarray:
        """Laser-type virtual rays from the scanner mount at ``pose`` (noise-free)."""
        mount = pose.compose(spec.mount)
        angles = spec.angles() + mount.theta
        if self.mode == BITMAP and self.raster is not None:
            ranges = self.raster.cast(np.array([mount.x, mount.y]), angles, spec.range_max)
        else:
            ranges = cast(np.array([mount.x, mount.y]), angles, self.segments,
                          spec.range_max).ranges
        return apply_range_limits(ranges, spec.range_min, spec.range_max)


def sensor_model_of(profile: RobotProfile) -> SonarModelSpec:
    """The profile's sonar model (for the defaults of the node's parameters)."""
    return profile.sonar_model
