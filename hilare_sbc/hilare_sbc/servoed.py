"""Convex vertex detection with the servoed laser (thesis annex B.3, "servoed acquisition";
digest §3.6.6 method 2).

In this mode the Laser module does not scan: it fires single shots along an azimuth the client
writes in a poster, and posts each range with the azimuth it was taken at. The thesis: "use the
segments orientation obtained by the ultrasonic sonars and determine in the case of a convex
vertex the distance and the extremity by laser shots normal to the segments [...] The
approximative position of the vertex [...] attracts the robot, while an exact detection of the
vertex is confirmed by a discontinuity of the last shots". It gives no aiming rule; ours
(proposal):

* The wall line comes from the tracker (sonar per-side segments in this mode), held in odom.
* Every cycle one shot is aimed at a point of that line, at abscissa ``s`` along it (odom).
  A **hit** is a return within ``hit_tolerance`` of the line, measured across it; the hit
  point, projected on the line, is wall known to exist. A **miss** is a return beyond the
  line's plane by more than that (or no return): the beam passed the wall's end. A return in
  front of the line is some other obstacle and tells nothing about the wall.
* The aim climbs ahead of the farthest hit by ``step`` while every shot hits (the first one
  is normal to the wall from the laser, the thesis' shot), and bisects between the farthest
  hit and the nearest miss once a miss is seen: the end is bracketed.
* When the bracket is narrower than ``resolution``, one more shot at ``max_opening`` past the
  farthest hit confirms the discontinuity (a miss there: the wall ends; a hit: it was an
  opening, and the climb goes on from that hit). Then the vertex is the farthest hit, fixed
  in odom (the §3.6.4 "detected once" case), and the search stops aiming.

Pure: no ROS; the shot is an input and the azimuth an output, like the posters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.observation import LaserShot
from hilare_sbc.perception import Line


@dataclass(frozen=True)
class ServoedParams:
    """Tunables of the servoed search (proposals).

    Attributes:
        step: the aim climbs this far ahead of the farthest hit while every shot hits [m].
        resolution: bracket width at which the end is taken as found [m].
        hit_tolerance: a return within this of the line (across it) is a hit [m].
        max_range: farthest aim from the laser [m]: the aim stops there, and a shot whose
            beam meets the line farther away is no evidence (a range limit, not an end; at
            4 m a wall 0.64 m aside is seen at 9° from its direction).
        max_azimuth: the platform turns within ± this [rad].
        max_opening: the confirming shot is aimed this far past the end [m] (the gap merged
            across, as for the laser segments).
    """

    step: float = 0.5
    resolution: float = 0.02
    hit_tolerance: float = 0.1
    max_range: float = 4.0
    max_azimuth: float = math.radians(100.0)
    max_opening: float = 0.3

    def __post_init__(self) -> None:
        for name in ("step", "resolution", "hit_tolerance", "max_range", "max_azimuth",
                     "max_opening"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"servoed {name} must be finite and > 0, got {value!r}")
        if self.resolution >= self.step:
            raise ValueError("servoed resolution must be below the step")


class ServoedVertexSearch:
    """Brackets the forward end of a wall with servoed laser shots (see the module text).

    Args:
        mount: the laser's pose in ``base_link``.
        params: tunables.
    """

    def __init__(self, mount: Pose2D, params: Optional[ServoedParams] = None) -> None:
        self.mount = mount
        self.params = params if params is not None else ServoedParams()
        self.hit_max: Optional[FloatArray] = None
        """Farthest wall point confirmed by a hit (odom)."""
        self.miss_min: Optional[float] = None
        """Abscissa (along the line, from hit_max) of the nearest miss, or None."""
        self.confirming = False
        self.vertex: Optional[FloatArray] = None
        """The located end (odom), once confirmed."""
        self.shots = 0
        self._aim_odom: Optional[FloatArray] = None

    def reset(self) -> None:
        """Forget everything (a new wall)."""
        self.hit_max = None
        self.miss_min = None
        self.confirming = False
        self.vertex = None
        self._aim_odom = None

    # -- one cycle ----------------------------------------------------------------------------

    def update(self, shot: Optional[LaserShot], line_robot: Line, pose: Pose2D
               ) -> Optional[FloatArray]:
        """Account for ``shot`` (the reply to the last aim) against the wall ``line_robot``
        (robot frame, oriented along the travel); the vertex in the robot frame once located.
        """
        line = line_robot.transformed(pose)  # odom
        if shot is not None and self.vertex is None and self._aim_odom is not None:
            self._account(shot, line)
        if self.vertex is None:
            return None
        return pose.inverse_transform_points(self.vertex)

    def aim(self, line_robot: Line, pose: Pose2D) -> Optional[float]:
        """The azimuth (laser frame) for the next shot, or None once the vertex is located."""
        if self.vertex is not None:
            return None
        line = line_robot.transformed(pose)
        laser = pose.compose(self.mount)
        origin = np.array([laser.x, laser.y])
        foot = line.point + float((origin - line.point) @ line.direction) * line.direction
        if self.hit_max is None:
            target = foot  # the thesis' shot normal to the wall
        else:
            base = self._on_line(self.hit_max, line)
            if self.confirming:
                gap = self.params.max_opening
            elif self.miss_min is None:
                gap = self.params.step
            else:
                gap = 0.5 * self.miss_min
            target = base + gap * line.direction
            if float((target - foot) @ line.direction) < 0.0:
                target = foot  # the robot has passed it: the normal shot again
        if float(np.hypot(*(target - origin))) > self.params.max_range:
            # the farthest point of the line within range (beyond it a miss means nothing)
            h = float(np.hypot(*(foot - origin)))
            reach = math.sqrt(max(self.params.max_range ** 2 - h * h, 0.0))
            target = foot + reach * line.direction
        ray = target - origin
        self._aim_odom = target
        azimuth = math.remainder(math.atan2(ray[1], ray[0]) - laser.theta, 2.0 * math.pi)
        return max(-self.params.max_azimuth, min(self.params.max_azimuth, azimuth))

    # -- internals ----------------------------------------------------------------------------

    @staticmethod
    def _on_line(point: FloatArray, line: Line) -> FloatArray:
        return np.asarray(line.point + float((point - line.point) @ line.direction)
                          * line.direction)

    def _account(self, shot: LaserShot, line: Line) -> None:
        p = self.params
        laser = shot.pose.compose(self.mount)
        origin = np.array([laser.x, laser.y])
        angle = laser.theta + shot.azimuth
        beam = np.array([math.cos(angle), math.sin(angle)])
        # range to the line along the beam (the wall where it was predicted)
        denom = float(beam @ line.normal)
        if abs(denom) < 1e-6:
            return
        expected = float((line.point - origin) @ line.normal) / denom
        if not 0.0 < expected <= p.max_range + p.hit_tolerance:
            return  # behind the laser, or beyond its range: no evidence either way
        self.shots += 1
        aimed = self._on_line(origin + expected * beam, line)
        # the return's offset from the wall line, positive toward the laser: ≈ 0 on the wall,
        # negative past the wall's end (the beam went on beyond its plane). Judged across
        # the wall, not along the beam: at grazing incidence a small error of the sonar
        # line is a large range error but stays a small offset
        toward = np.asarray(line.normal if float((origin - line.point) @ line.normal) >= 0.0
                            else -line.normal)
        offset = (-math.inf if not math.isfinite(shot.range)
                  else float((origin + shot.range * beam - line.point) @ toward))
        if abs(offset) <= p.hit_tolerance:
            point = self._on_line(origin + shot.range * beam, line)
            if self.hit_max is None or self._ahead(point, self.hit_max, line) > 0.0:
                if self.confirming:  # the wall goes on past a gap: climb again from there
                    self.confirming = False
                    self.miss_min = None
                elif self.miss_min is not None and self.hit_max is not None:
                    self.miss_min -= self._ahead(point, self.hit_max, line)
                self.hit_max = point
        elif offset < -p.hit_tolerance and self.hit_max is not None:
            ahead = self._ahead(aimed, self.hit_max, line)
            if ahead <= 0.0:
                return  # behind the known wall: an occlusion, not an end
            if self.confirming:
                self.vertex = self.hit_max  # the discontinuity is confirmed
                return
            if self.miss_min is None or ahead < self.miss_min:
                self.miss_min = ahead
        if self.miss_min is not None and self.miss_min <= p.resolution:
            self.confirming = True

    @staticmethod
    def _ahead(point: FloatArray, reference: FloatArray, line: Line) -> float:
        return float((point - reference) @ line.direction)


__all__ = ["LaserShot", "ServoedParams", "ServoedVertexSearch"]
