"""One step's perception in the robot frame: obstacles, their body distances, walls, repulsion.

:func:`build_percept` gathers the segments (laser, and the US module's per-side sonar segments)
and the point obstacles (laser left-overs, sonar echoes not explained by a segment) of an
:class:`~hilare_sbc.observation.Observation`, and computes once the body clearance and closest
points of each (thesis §1.7.2: segments and point obstacles ``M_p``; §3.3.1: distances from the
body).

:func:`repulsion` is the rotational potential added to every task potential for the objects
that are **not** the task object (``O \\ O_Ω``, §3.3.1, §3.3.3 item 3): eq. 1.16-1.19 for
segments, ``p1 + p2`` for points. :func:`task_object_masks` decides which obstacles belong to
the task object (near and collinear with the task's reference lines).

:class:`WallTracker` follows one wall across cycles: acquisition in the side sector, then
matching against the odometric prediction, collinear merging across openings no longer than
``max_opening`` (§3.3.3 item 2; segment matching §2.3.2), and a short odometric coast when the
wall is not seen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from hilare.models.geometry import FloatArray, Pose2D
from hilare_sbc.body import (
    RobotModel,
    in_sector,
    points_to_body,
    segment_directions,
    segment_distances,
    segments_to_body,
)
from hilare_sbc.observation import Observation
from hilare_sbc.potentials import point_repulsion, rotational_repulsion

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

LASER = 0
SONAR = 1


@dataclass(frozen=True)
class PerceptionParams:
    """Which sensors feed the actions, and the matching tolerances (all proposals).

    Attributes:
        use_laser: take the laser segments and points.
        use_sonar_echoes: take the sonar echoes as point obstacles.
        use_sonar_segments: take the US module's per-side segments.
        explained_margin: a sonar echo within this of a segment is that segment's, not a point
            obstacle of its own [m] (avoids counting one wall twice in the repulsion).
        task_margin: an obstacle within this of a task reference line is part of the task
            object, not repelled [m].
        task_angle: a segment within this angle of a task line counts as collinear [rad].
        sonar_task_margin: ``task_margin`` for the sonar per-side segments, which sit on the
            nearest echo and so may be off the wall by a cone's width [m].
        body_range: exact body distances are computed for obstacles within this of the
            robot's circumscribed circle; farther ones get the lower bound "centre distance −
            radius" [m] (keep it above the repulsion's d0).
    """

    use_laser: bool = True
    use_sonar_echoes: bool = True
    use_sonar_segments: bool = True
    explained_margin: float = 0.10
    task_margin: float = 0.15
    task_angle: float = 0.35
    sonar_task_margin: float = 0.3
    body_range: float = 1.0

    def __post_init__(self) -> None:
        for name in ("explained_margin", "task_margin", "task_angle", "sonar_task_margin",
                     "body_range"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"perception {name} must be >= 0, got {value!r}")


@dataclass(frozen=True, eq=False)
class Percept:
    """Obstacles of one step in the robot frame, with their body geometry.

    Attributes:
        segments: (K, 2, 2) segment end points.
        source: (K,) ``LASER`` or ``SONAR``.
        seg_distance: (K,) body clearance of each segment [m].
        seg_obstacle: (K, 2) closest point of each segment to the body.
        seg_body: (K, 2) closest body point.
        points: (P, 2) point obstacles.
        pt_source: (P,) ``LASER`` or ``SONAR``.
        pt_distance: (P,) body clearance of each point.
        pt_body: (P, 2) closest body point.
        sonar: whether sonar echoes were available this step.
    """

    segments: FloatArray
    source: IntArray
    seg_distance: FloatArray
    seg_obstacle: FloatArray
    seg_body: FloatArray
    points: FloatArray
    pt_source: IntArray
    pt_distance: FloatArray
    pt_body: FloatArray
    sonar: bool

    @property
    def empty(self) -> bool:
        """True when nothing at all is perceived."""
        return self.segments.shape[0] == 0 and self.points.shape[0] == 0


def build_percept(obs: Observation, robot: RobotModel, params: PerceptionParams) -> Percept:
    """Gather the obstacles of ``obs`` and their body distances."""
    seg_list: list[FloatArray] = []
    src: list[int] = []
    pts_list: list[FloatArray] = []
    pts_src: list[int] = []
    if params.use_laser and obs.laser is not None:
        seg_list.append(obs.laser.segments)
        src += [LASER] * obs.laser.segments.shape[0]
        pts_list.append(obs.laser.points)
        pts_src += [LASER] * obs.laser.points.shape[0]
    if params.use_sonar_segments and obs.sonar_segments is not None:
        seg_list.append(obs.sonar_segments.segments)
        src += [SONAR] * obs.sonar_segments.segments.shape[0]
    segments = (np.concatenate(seg_list) if len(seg_list) > 1 else seg_list[0] if seg_list
                else np.zeros((0, 2, 2)))
    source = np.array(src, dtype=np.int64)
    if params.use_sonar_echoes and obs.sonar is not None:
        echoes = obs.sonar.valid_points()
        if echoes.shape[0] and segments.shape[0]:
            dist = segment_distances(echoes, segments[:, 0], segments[:, 1])
            echoes = echoes[dist.min(axis=1) > params.explained_margin]
        pts_list.append(echoes)
        pts_src += [SONAR] * echoes.shape[0]
    points = (np.concatenate(pts_list) if len(pts_list) > 1 else pts_list[0] if pts_list
              else np.zeros((0, 2)))
    pt_source = np.array(pts_src, dtype=np.int64)
    seg_d, seg_o, seg_b = _segments_to_body_near(segments, robot, params.body_range)
    pt_d, pt_b = _points_to_body_near(points, robot, params.body_range)
    return Percept(
        segments=segments, source=source, seg_distance=seg_d, seg_obstacle=seg_o,
        seg_body=seg_b, points=points, pt_source=pt_source, pt_distance=pt_d, pt_body=pt_b,
        sonar=obs.sonar is not None,
    )


def _segments_to_body_near(segments: FloatArray, robot: RobotModel, body_range: float
                           ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`segments_to_body` for the segments within ``body_range`` of the circumscribed
    circle; the others get the lower bound "centre distance − radius" and the points on the
    line to the centre (they are beyond every repulsion's reach)."""
    k = segments.shape[0]
    if k == 0:
        return segments_to_body(segments, robot.edges)
    radius = robot.edges.radius
    reach = radius + body_range
    # the centre's foot on each segment, in plain Python with the operations of
    # closest_on_segments (the same bits; a handful of segments costs less than numpy calls)
    near: list[bool] = []
    far_d: list[float] = []
    far_o: list[list[float]] = []
    far_b: list[list[float]] = []
    for (ax, ay), (bx, by) in segments.tolist():
        dx, dy = bx - ax, by - ay
        length2 = dx * dx + dy * dy
        t = ((0.0 - ax) * dx + (0.0 - ay) * dy) * (1.0 / (length2 if length2 >= 1e-300
                                                          else 1e-300))
        t = t if t >= 0.0 else 0.0  # np.maximum / np.minimum, signed zeros included
        t = t if t <= 1.0 else 1.0
        fx, fy = ax + t * dx, ay + t * dy
        ex, ey = 0.0 - fx, 0.0 - fy
        centre = math.sqrt(ex * ex + ey * ey)
        near.append(centre <= reach)
        far_d.append(centre - radius)
        far_o.append([fx, fy])
        scale = radius / (centre if centre >= 1e-12 else 1e-12)
        far_b.append([fx * scale, fy * scale])
    if all(near):
        return segments_to_body(segments, robot.edges)
    dist, obstacle, body = np.array(far_d), np.array(far_o), np.array(far_b)
    if any(near):
        d, o, b = segments_to_body(segments[near], robot.edges)
        dist[near], obstacle[near], body[near] = d, o, b
    return dist, obstacle, body


def _points_to_body_near(points: FloatArray, robot: RobotModel, body_range: float
                         ) -> tuple[FloatArray, FloatArray]:
    """:func:`points_to_body` with the same far-obstacle shortcut."""
    if points.shape[0] == 0:
        return points_to_body(points, robot.edges)
    radius = robot.edges.radius
    reach = radius + body_range
    centre = [math.sqrt(x * x + y * y) for x, y in points.tolist()]
    near = [c <= reach for c in centre]
    if all(near):
        return points_to_body(points, robot.edges)
    dist = np.array([c - radius for c in centre])
    body = points * np.array([radius / (c if c >= 1e-12 else 1e-12) for c in centre])[:, None]
    if any(near):
        d, b = points_to_body(points[near], robot.edges)
        dist[near], body[near] = d, b
    return dist, body


# -- repulsion from the objects outside the task ----------------------------------------------


@dataclass(frozen=True)
class RepulsionParams:
    """Gains of the rotational potential (eq. 1.16-1.18); values are proposals.

    Attributes:
        d0: influence (clearing) distance, body clearance [m].
        k2: gain of the steering term p2 [N/m at unit mass].
        non_collision: ``d_nc`` [m]: below it the barrier p1 dominates every heading; sets
            ``k1 = k2 (π d0 d_nc / 2)²`` (eq. 1.17 inverted).
        torque_gain: ``κ_τ`` multiplying the rotational torque (Annex C.3 ``K_Γ``, proposal).
    """

    d0: float = 0.3
    k2: float = 0.8
    non_collision: float = 0.1
    torque_gain: float = 3.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.d0) and self.d0 > 0.0):
            raise ValueError(f"repulsion d0 must be > 0, got {self.d0!r}")
        if not (math.isfinite(self.k2) and self.k2 >= 0.0):
            raise ValueError(f"repulsion k2 must be >= 0, got {self.k2!r}")
        if not 0.0 < self.non_collision < self.d0:
            raise ValueError(
                f"repulsion non_collision distance must be in (0, d0={self.d0}), got "
                f"{self.non_collision!r}"
            )
        if not (math.isfinite(self.torque_gain) and self.torque_gain >= 0.0):
            raise ValueError(f"repulsion torque_gain must be >= 0, got {self.torque_gain!r}")

    @property
    def k1(self) -> float:
        """``k1 = k2 (π d0 d_nc / 2)²`` (eq. 1.17: ``p1 = (π/2)² p2`` at ``d_nc``)."""
        return self.k2 * (math.pi * self.d0 * self.non_collision / 2.0) ** 2


def unit_normals(body: FloatArray, obstacle: FloatArray) -> FloatArray:
    """(K, 2) unit vectors from each obstacle point toward its closest body point."""
    n = body - obstacle
    length = np.hypot(n[:, 0], n[:, 1])
    safe = length > 1e-9
    if safe.all():  # the usual case: no obstacle touches the body
        return np.asarray(n / np.maximum(length, 1e-12)[:, None], dtype=np.float64)
    # an obstacle touching the body: push it away from the obstacle point toward the origin
    fallback = -obstacle
    fallback_len = np.maximum(np.hypot(fallback[:, 0], fallback[:, 1]), 1e-9)
    out = np.where(safe[:, None], n / np.maximum(length, 1e-12)[:, None],
                   fallback / fallback_len[:, None])
    return np.asarray(out, dtype=np.float64)


def repulsion(
    percept: Percept,
    params: RepulsionParams,
    keep_segments: Optional[BoolArray] = None,
    keep_points: Optional[BoolArray] = None,
) -> tuple[FloatArray, float, float]:
    """Rotational repulsion of the kept obstacles (eq. 1.16-1.19), robot frame.

    Returns:
        ``(force (2,), torque, nearest clearance among the kept obstacles)``.
    """
    seg_mask = (np.ones(percept.segments.shape[0], dtype=bool) if keep_segments is None
                else keep_segments)
    pt_mask = np.ones(percept.points.shape[0], dtype=bool) if keep_points is None else keep_points
    force = np.zeros(2)
    torque = 0.0
    nearest = math.inf
    if seg_mask.any():
        d = percept.seg_distance[seg_mask]
        normals = unit_normals(percept.seg_body[seg_mask], percept.seg_obstacle[seg_mask])
        u = segment_directions(percept.segments[seg_mask])
        # eq. 1.15: heading of the robot (0 in its own frame) relative to the segment line
        alpha = -np.arctan2(u[:, 1], u[:, 0])
        alpha = (alpha + math.pi / 2.0) % math.pi - math.pi / 2.0
        f, t = rotational_repulsion(d, normals, alpha, params.d0, params.k1, params.k2)
        force += f
        torque += params.torque_gain * t
        nearest = min(nearest, float(d.min()))
    if pt_mask.any():
        d = percept.pt_distance[pt_mask]
        normals = unit_normals(percept.pt_body[pt_mask], percept.points[pt_mask])
        force += point_repulsion(d, normals, params.d0, params.k1, params.k2)
        nearest = min(nearest, float(d.min()))
    return force, torque, nearest


def task_object_masks(
    percept: Percept, task_segments: Sequence[FloatArray], params: PerceptionParams
) -> tuple[BoolArray, BoolArray]:
    """Which obstacles are **not** part of the task object (to be repelled).

    A segment belongs to the task object when it is collinear (within ``task_angle``) with a
    task segment and both its ends lie within ``task_margin`` of it; a point when it lies
    within ``task_margin`` of a task segment.

    Args:
        percept: this step's obstacles.
        task_segments: (2, 2) reference segments in the robot frame (walls being followed,
            their predicted continuation, the next wall...).

    Returns:
        ``(keep_segments (K,), keep_points (P,))``.
    """
    keep_seg = np.ones(percept.segments.shape[0], dtype=bool)
    keep_pt = np.ones(percept.points.shape[0], dtype=bool)
    if not task_segments:
        return keep_seg, keep_pt
    task = np.asarray(task_segments, dtype=np.float64).reshape(-1, 2, 2)
    n_pts, n_seg = percept.points.shape[0], percept.segments.shape[0]
    if n_pts + n_seg == 0:
        return keep_seg, keep_pt
    # one distance query for the points and the segment ends together
    queries = np.concatenate([percept.points, percept.segments.reshape(-1, 2)])
    d = segment_distances(queries, task[:, 0], task[:, 1])  # (P + 2K, T)
    if n_pts:
        keep_pt &= d[:n_pts].min(axis=1) > params.task_margin
    if n_seg:
        worse_end = np.maximum(d[n_pts::2], d[n_pts + 1::2])  # (K, T)
        u = segment_directions(percept.segments)
        tu = segment_directions(task)
        collinear = np.abs(u @ tu.T) >= math.cos(params.task_angle)
        margin = np.where(percept.source == SONAR, params.sonar_task_margin, params.task_margin)
        keep_seg &= ~np.any(collinear & (worse_end <= margin[:, None]), axis=1)
    return keep_seg, keep_pt


# -- wall lines -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Line:
    """An oriented line ``p + s u`` (``u`` unit) in some frame."""

    point: FloatArray
    direction: FloatArray

    def transformed(self, pose: Pose2D) -> Line:
        """This line (given in ``pose``'s frame) expressed in ``pose``'s parent frame."""
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        d = self.direction
        return Line(pose.transform_points(self.point),
                    np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]]))

    def in_frame_of(self, pose: Pose2D) -> Line:
        """This line (given in the parent frame) expressed in the frame ``pose``."""
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        d = self.direction
        return Line(pose.inverse_transform_points(self.point),
                    np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]]))

    @property
    def normal(self) -> FloatArray:
        """``u`` turned by +90° (left of the direction)."""
        return np.array([-self.direction[1], self.direction[0]])

    def signed_offset(self, q: FloatArray) -> float:
        """Signed distance of point ``q`` to the line, positive on the left of ``u``."""
        return float((q - self.point) @ self.normal)

    def abscissa(self, q: FloatArray) -> float:
        """Coordinate of the projection of ``q`` along ``u`` from ``point``."""
        return float((q - self.point) @ self.direction)

    @property
    def heading(self) -> float:
        """Angle of ``u`` [rad]."""
        return math.atan2(self.direction[1], self.direction[0])

    def at(self, s: float) -> FloatArray:
        """The point at abscissa ``s``."""
        return np.asarray(self.point + s * self.direction, dtype=np.float64)


def intersect_lines(a: Line, b: Line) -> Optional[FloatArray]:
    """Intersection point of two lines, or None when (nearly) parallel."""
    cross = a.direction[0] * b.direction[1] - a.direction[1] * b.direction[0]
    if abs(cross) < 1e-9:
        return None
    diff = b.point - a.point
    t = (diff[0] * b.direction[1] - diff[1] * b.direction[0]) / cross
    return a.at(float(t))


@dataclass(frozen=True)
class WallParams:
    """Tunables of wall acquisition and tracking (proposals).

    Attributes:
        sector_half_angle: half opening of the side sector Ω, centred on ±y [rad].
        track_angle: a segment matches the predicted wall within this angle [rad].
        track_offset: ... and within this lateral offset [m].
        smoothing: weight of a new measurement in the wall-line estimate (1: no filtering).
        min_length: shortest segment taken as a wall [m].
        foot_reach: a side wall must reach within this of the foot of the perpendicular from
            the robot centre [m] (the laser sees a side wall only ahead of its mount).
    """

    sector_half_angle: float = math.radians(75.0)
    track_angle: float = 0.35
    track_offset: float = 0.2
    smoothing: float = 0.5
    min_length: float = 0.2
    foot_reach: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.sector_half_angle <= math.pi / 2.0:
            raise ValueError(
                f"wall sector_half_angle must be in (0, π/2], got {self.sector_half_angle!r}"
            )
        if not (self.track_angle > 0.0 and self.track_offset > 0.0):
            raise ValueError("wall track_angle and track_offset must be > 0")
        if not 0.0 < self.smoothing <= 1.0:
            raise ValueError(f"wall smoothing must be in (0, 1], got {self.smoothing!r}")
        if not (self.min_length >= 0.0 and self.foot_reach >= 0.0):
            raise ValueError("wall min_length and foot_reach must be >= 0")


@dataclass(frozen=True)
class WallView:
    """The tracked wall in the robot frame.

    Attributes:
        line: the wall line, ``direction`` along the travel, robot on the ``side`` of it.
        seen: measured this step (False: odometric prediction).
        extent: (lo, hi) abscissae of the merged wall pieces around the robot, along ``line``
            from the foot of the robot centre [m]; None when not seen.
        laser_extent: the same from the laser segments only (a sonar side segment spans its
            sensors, not the wall: its end is no wall end); None without a laser match.
        segment_index: index of the main matched segment in the percept (or -1).
        matched: (K,) mask of the percept segments taken as this wall.
    """

    line: Line
    seen: bool
    extent: Optional[tuple[float, float]]
    segment_index: int
    matched: BoolArray
    laser_extent: Optional[tuple[float, float]] = None
    laser_intervals: tuple[tuple[float, float], ...] = ()


def _oriented(u: FloatArray, reference: FloatArray) -> FloatArray:
    return u if float(u @ reference) >= 0.0 else -u


def side_candidates(
    percept: Percept, side_sign: float, params: WallParams
) -> tuple[IntArray, FloatArray]:
    """Percept segments that are walls **on the side**, and their distance to the centre.

    A wall is on the side when the foot of the perpendicular from the robot centre to its line
    lies in the side sector (the wall's normal points at the side, as for Parallelize and Wall
    Follow, §3.3.2-3.3.3) and the segment reaches within ``foot_reach`` of that foot. Ranking
    by the perpendicular distance, not by the nearest point, keeps a wall in front of the
    robot from being taken for a side wall.
    """
    if percept.segments.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    a, b = percept.segments[:, 0], percept.segments[:, 1]
    lengths = np.hypot(*(b - a).T)
    u = segment_directions(percept.segments)
    t_foot = -np.einsum("ij,ij->i", a, u)  # abscissa of the foot along u from a
    foot = a + t_foot[:, None] * u
    reach = np.maximum(0.0, np.maximum(-t_foot, t_foot - lengths))
    ok = (
        in_sector(foot, side_sign * math.pi / 2.0, params.sector_half_angle)
        & (lengths >= params.min_length)
        & (reach <= params.foot_reach)
    )
    idx = np.flatnonzero(ok).astype(np.int64)
    return idx, np.hypot(foot[idx, 0], foot[idx, 1])


class WallTracker:
    """Follows one wall across steps (odom-frame line estimate, robot-frame views).

    Args:
        side_sign: +1 wall on the left, -1 on the right.
        params: tracking tunables.
        max_opening: largest gap merged across along the wall [m] (§3.3.3 item 2).
    """

    def __init__(self, side_sign: float, params: WallParams, max_opening: float) -> None:
        self.side_sign = side_sign
        self.params = params
        self.max_opening = max_opening
        self.line_odom: Optional[Line] = None
        self.frozen = False
        """While True, :meth:`update` returns the odometric prediction as seen (used near a
        convex vertex, where side measures mix the two faces of the corner)."""

    def set_line(self, line_robot: Line, pose: Pose2D) -> None:
        """Start tracking ``line_robot`` (robot frame), oriented along the travel."""
        self.line_odom = line_robot.transformed(pose)

    def acquire(self, percept: Percept, pose: Pose2D) -> Optional[WallView]:
        """Pick the nearest wall in the side sector and start tracking it."""
        idx, dist = side_candidates(percept, self.side_sign, self.params)
        if idx.size == 0:
            return None
        order = np.argsort(dist)
        k = int(idx[order[0]])
        seg = percept.segments[k]
        u = _oriented(segment_directions(seg[None])[0], np.array([1.0, 0.0]))
        self.set_line(Line(seg[0].copy(), u), pose)
        return self.update(percept, pose)

    def predicted(self, pose: Pose2D) -> Optional[Line]:
        """The odometric prediction of the wall line in the current robot frame."""
        if self.line_odom is None:
            return None
        return self.line_odom.in_frame_of(pose)

    def update(self, percept: Percept, pose: Pose2D) -> Optional[WallView]:
        """Match this step's segments to the predicted wall; refine the estimate."""
        pred = self.predicted(pose)
        if pred is None:
            return None
        k_count = percept.segments.shape[0]
        if self.frozen:
            return WallView(pred, True, None, -1, np.zeros(k_count, dtype=bool))
        if k_count == 0:
            return WallView(pred, False, None, -1, np.zeros(0, dtype=bool))
        segs = percept.segments
        delta = segs[:, 1] - segs[:, 0]
        lengths = np.sqrt(delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1])
        along = (delta @ pred.direction) / np.maximum(lengths, 1e-12)  # cos, signed
        off = np.abs((segs.reshape(-1, 2) - pred.point) @ pred.normal).reshape(-1, 2)
        matched = (
            (np.abs(along) >= math.cos(self.params.track_angle))
            & (off.max(axis=1) <= self.params.track_offset)
            & (lengths >= self.params.min_length)
        )
        laser_source = percept.source == LASER
        if (matched & laser_source).any():
            matched &= laser_source
        if not matched.any():
            return WallView(pred, False, None, -1, matched)
        idx = np.flatnonzero(matched)
        segs = segs[idx]
        weights = lengths[idx]
        # length-weighted mean direction, each piece oriented like the prediction
        signed = delta[idx] * np.where(along[idx] >= 0.0, 1.0, -1.0)[:, None]
        mx, my = float(signed[:, 0].sum()), float(signed[:, 1].sum())
        norm = math.hypot(mx, my)
        mx, my = mx / norm, my / norm
        mids = 0.5 * (segs[:, 0] + segs[:, 1])
        offset = float((weights * (mids[:, 0] * -my + mids[:, 1] * mx)).sum() / weights.sum())
        g = self.params.smoothing
        px, py = float(pred.direction[0]), float(pred.direction[1])
        bx, by = (1.0 - g) * px + g * mx, (1.0 - g) * py + g * my
        norm = math.hypot(bx, by)
        bx, by = bx / norm, by / norm
        pred_off = float(pred.point[0]) * -by + float(pred.point[1]) * bx
        meas_off = offset * ((-my) * -by + mx * bx)  # the measured line's offset along bn
        off_b = (1.0 - g) * pred_off + g * meas_off
        line = Line(np.array([-by * off_b, bx * off_b]), np.array([bx, by]))
        self.line_odom = line.transformed(pose)
        laser = laser_source[idx]
        laser_extent: Optional[tuple[float, float]] = None
        laser_intervals: tuple[tuple[float, float], ...] = ()
        if laser.any():
            laser_extent, laser_intervals = self._extent(line, segs[laser])
        extent = laser_extent if laser.all() else self._extent(line, segs)[0]
        main = int(idx[int(np.argmax(weights))])
        return WallView(line, True, extent, main, matched, laser_extent, laser_intervals)

    def _extent(self, line: Line, segs: FloatArray
                ) -> tuple[tuple[float, float], tuple[tuple[float, float], ...]]:
        """The merged interval (gaps ≤ max_opening) nearest to the robot's abscissa, and all
        the merged intervals."""
        foot = line.point - float(line.point @ line.direction) * line.direction
        s = (segs.reshape(-1, 2) - foot) @ line.direction
        s = s.reshape(-1, 2)
        intervals = sorted((float(min(a, b)), float(max(a, b))) for a, b in s)
        merged: list[list[float]] = []
        for lo, hi in intervals:
            if merged and lo - merged[-1][1] <= self.max_opening:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        best = min(merged, key=lambda iv: 0.0 if iv[0] <= 0.0 <= iv[1]
                   else min(abs(iv[0]), abs(iv[1])))
        return (best[0], best[1]), tuple((lo, hi) for lo, hi in merged)


__all__ = [
    "LASER",
    "SONAR",
    "Line",
    "Percept",
    "PerceptionParams",
    "RepulsionParams",
    "WallParams",
    "WallTracker",
    "WallView",
    "build_percept",
    "intersect_lines",
    "repulsion",
    "side_candidates",
    "task_object_masks",
    "unit_normals",
]
