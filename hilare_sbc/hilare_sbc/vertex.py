"""Vertex detection for chained wall following (thesis §3.6.6, annex B.3; digest §3.6.6).

Three detectors, all in the robot frame, all pure:

* :func:`laser_convex_vertex` — laser "on the fly": the forward end of the tracked (merged)
  wall is the convex vertex candidate, i.e. a segment end with no continuation [B.3 method 1].
  It is tracked continuously while visible (§3.6.3).
* :func:`sonar_convex_vertex` — selective sonar monitoring [B.3 method 3]: the foremost sensor
  of the wall side stops echoing on the wall while the ones behind it still do; the vertex is
  where that sensor's trailing cone edge leaves the wall, ``x_v = x_s − r tan β`` (detected once,
  §3.6.4).
* :func:`concave_vertex` — an inside corner: a segment ahead whose direction differs from the
  wall's by at least the minimum angular change, rising from the wall toward the robot; the
  vertex is the intersection of the two lines [B.3: "the intersection of two segments whose
  angles differ enough"]. Laser or sonar segments alike.

Walls meeting at less than the minimum angular change are one wall for these detectors (the
controller's parameter of §3.6.6, default 0.35 rad, digest §7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hilare.models.geometry import FloatArray
from hilare_sbc.body import closest_on_segments, segment_directions
from hilare_sbc.observation import SonarEchoes
from hilare_sbc.perception import Line, Percept, WallView, intersect_lines

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class VertexParams:
    """Tunables of the vertex detectors (proposals; digest §7).

    Attributes:
        min_angle_change: smallest angle between successive walls taken as a vertex [rad].
        laser_max_range: a wall end farther than this from the robot is a range limit, not a
            vertex [m].
        sonar_axis_tolerance: a sonar belongs to the wall side when its axis is within this of
            the side normal [rad].
        sonar_match: an echo "is on the wall" within this of the expected range [m].
        sonar_min_behind: sensors behind the foremost that must still see the wall.
        corner_reach: a concave frontal segment must come within this of the corner [m].
        track_min_abscissa: a tracked vertex is re-estimated only while it is at least this
            far ahead of the robot centre [m] (closer, the laser sees too little of the wall).
        min_incidence: a laser wall end seen under a smaller angle to the wall (from the
            robot centre) is ignored [rad]: at 0.5° steps the beams then land farther apart than
            the segmentation's range-jump bound, which cuts the wall (e.g. 0.64 m beside the
            robot, ends beyond ≈ 3 m).
    """

    min_angle_change: float = 0.35
    laser_max_range: float = 6.0
    sonar_axis_tolerance: float = math.radians(20.0)
    sonar_match: float = 0.15
    sonar_min_behind: int = 2
    corner_reach: float = 0.5
    track_min_abscissa: float = 0.6
    min_incidence: float = math.radians(12.0)

    def __post_init__(self) -> None:
        if not 0.0 < self.min_angle_change < math.pi / 2.0:
            raise ValueError(
                f"vertex min_angle_change must be in (0, π/2), got {self.min_angle_change!r}"
            )
        for name in ("laser_max_range", "sonar_axis_tolerance", "sonar_match", "corner_reach",
                     "track_min_abscissa", "min_incidence"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"vertex {name} must be > 0, got {value!r}")
        if self.sonar_min_behind < 1:
            raise ValueError(f"vertex sonar_min_behind must be >= 1, got {self.sonar_min_behind}")


def foot_of_origin(line: Line) -> FloatArray:
    """The projection of the robot centre on ``line``."""
    return np.asarray(line.point - float(line.point @ line.direction) * line.direction)


def laser_convex_vertex(wall: WallView, params: VertexParams) -> Optional[FloatArray]:
    """The forward end of the wall as the laser sees it, or None (not seen by the laser,
    behind, or at the range limit)."""
    if not wall.seen or wall.laser_extent is None:
        return None
    hi = wall.laser_extent[1]
    if hi <= 0.0:
        return None
    foot = foot_of_origin(wall.line)
    vertex = foot + hi * wall.line.direction
    if float(np.hypot(*vertex)) > params.laser_max_range:
        return None
    # at grazing incidence the beams hit the wall so far apart that the scan segmentation
    # cuts the wall: an end seen under less than min_incidence is no evidence of a vertex
    lateral = float(np.hypot(*foot))
    if lateral < hi * math.tan(params.min_incidence):
        return None
    return np.asarray(vertex, dtype=np.float64)


def side_sonars(echoes: SonarEchoes, side_sign: float, params: VertexParams) -> NDArray[np.intp]:
    """Indices of the sensors looking at the wall side, foremost first."""
    poses = echoes.sensor_poses
    normal = side_sign * math.pi / 2.0
    off = np.abs(np.mod(poses[:, 2] - normal + math.pi, 2.0 * math.pi) - math.pi)
    idx = np.flatnonzero((off <= params.sonar_axis_tolerance) & (side_sign * poses[:, 1] > 0.0))
    return np.asarray(idx[np.argsort(-poses[idx, 0])], dtype=np.intp)


def sonar_convex_vertex(
    echoes: SonarEchoes, wall_line: Line, side_sign: float, params: VertexParams
) -> Optional[FloatArray]:
    """The convex vertex from side-sonar monitoring, or None.

    The foremost side sensor must have lost the wall (no echo, or an echo farther than the
    wall by ``sonar_match``) while the ``sonar_min_behind`` next ones still echo on it.
    """
    idx = side_sonars(echoes, side_sign, params)
    if idx.size < params.sonar_min_behind + 1:
        return None
    poses = echoes.sensor_poses[idx]
    axes = np.column_stack((np.cos(poses[:, 2]), np.sin(poses[:, 2])))
    toward_robot = -side_sign * wall_line.normal
    # range along each axis to the wall line: (p0 − s)·n / (axis·n), n pointing to the wall
    to_wall = -toward_robot
    along = axes @ to_wall
    gap = (wall_line.point - poses[:, :2]) @ to_wall
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = np.where(along > 1e-6, gap / along, np.inf)
    r = echoes.ranges[idx]
    valid = echoes.valid[idx]
    on_wall = valid & np.isfinite(expected) & (np.abs(r - expected) <= params.sonar_match)
    if on_wall[0] or not np.all(on_wall[1:1 + params.sonar_min_behind]):
        return None
    if not np.isfinite(expected[0]):
        return None
    # the trailing edge of the foremost cone has just left the wall
    trailing = poses[0, 2] + side_sign * echoes.cone_half_angle
    edge = np.array([math.cos(trailing), math.sin(trailing)])
    edge_along = float(edge @ to_wall)
    if edge_along <= 1e-6:
        return None
    hit = poses[0, :2] + (float(gap[0]) / edge_along) * edge
    # back onto the wall line (numerically already on it)
    foot = foot_of_origin(wall_line)
    s = float((hit - foot) @ wall_line.direction)
    return np.asarray(foot + s * wall_line.direction, dtype=np.float64)


@dataclass(frozen=True)
class ConcaveCorner:
    """An inside corner ahead: the vertex and the frontal wall's line (oriented onward)."""

    vertex: FloatArray
    frontal: Line
    segment_index: int
    angle: float


def concave_vertex(
    percept: Percept,
    wall_line: Line,
    side_sign: float,
    exclude: BoolArray,
    params: VertexParams,
) -> Optional[ConcaveCorner]:
    """The nearest inside corner ahead of the robot on the wall side, or None.

    Args:
        percept: this step's obstacles.
        wall_line: the wall being followed, oriented along the travel.
        side_sign: +1 wall on the left, -1 on the right.
        exclude: (K,) segments that are the wall itself.
        params: tunables.
    """
    segs = percept.segments
    if segs.shape[0] == 0:
        return None
    toward_robot = -side_sign * wall_line.normal
    dirs = segment_directions(segs)
    best: Optional[ConcaveCorner] = None
    best_x = math.inf
    foot = foot_of_origin(wall_line)
    for k in np.flatnonzero(~exclude):
        d = dirs[k]
        cos = abs(float(d @ wall_line.direction))
        angle = math.acos(min(1.0, cos))
        if angle < params.min_angle_change:
            continue
        frontal = Line(segs[k, 0].copy(), d)
        vertex = intersect_lines(wall_line, frontal)
        if vertex is None:
            continue
        x_v = float((vertex - foot) @ wall_line.direction)
        if x_v <= 0.0:
            continue
        dist, _ = closest_on_segments(vertex[None], segs[k:k + 1, 0], segs[k:k + 1, 1])
        if float(dist[0, 0]) > params.corner_reach:
            continue
        mid = 0.5 * (segs[k, 0] + segs[k, 1])
        if float((mid - vertex) @ toward_robot) <= 0.0:
            continue  # the segment goes away from the robot's side: not an inside corner
        onward = d if float(d @ toward_robot) > 0.0 else -d
        if x_v < best_x:
            best_x = x_v
            # the angle between the walls as turned by the robot (< π)
            turn = math.acos(max(-1.0, min(1.0, float(onward @ wall_line.direction))))
            best = ConcaveCorner(np.asarray(vertex), Line(vertex.copy(), onward), int(k), turn)
    return best


__all__ = [
    "ConcaveCorner",
    "VertexParams",
    "concave_vertex",
    "foot_of_origin",
    "laser_convex_vertex",
    "side_sonars",
    "sonar_convex_vertex",
]
