"""The robot as SBC sees it, and distances from its body to perceived obstacles (robot frame).

The thesis measures every task and repulsion distance from the robot **body** (§3.3.1: "the
shortest distance between the robot and the set O"; §1.6: ``d`` of the rotational potential),
and applies the forces at the control point ``P_c``, ``l_c`` ahead of the wheel-axle centre on
the x axis (§1.5, §1.7.5). :class:`RobotModel` holds the footprint, the limits and ``l_c``; the
functions below are vectorised numpy closest-point queries between that footprint and points or
segments given in the robot frame, plus the angular-sector ("task sector Ω", §3.3.1) tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

import numpy as np
from numpy.typing import NDArray

from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.kinematics import KinematicLimits
from hilare.models.robot import RobotProfile

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Footprint, limits and control point of the robot.

    Attributes:
        footprint: (V, 2) body polygon in ``base_link`` [m] (origin: middle of the wheel axle).
        limits: speed and acceleration bounds.
        control_point: ``l_c``, offset of ``P_c`` ahead of the axle centre [m] (> 0, §1.5).
        laser_mount: the laser's pose in ``base_link`` (servoed shots are aimed from it).
    """

    footprint: FloatArray
    limits: KinematicLimits
    control_point: float
    laser_mount: Pose2D = field(default_factory=Pose2D)
    edges: FootprintEdges = field(init=False, repr=False)
    _extents: tuple[float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        fp = np.array(self.footprint, dtype=np.float64)
        if fp.ndim != 2 or fp.shape[1] != 2 or fp.shape[0] < 3:
            raise ValueError(f"footprint must be (V >= 3, 2), got {fp.shape}")
        if not np.all(np.isfinite(fp)):
            raise ValueError("footprint must be finite")
        if not points_in_polygon(np.zeros((1, 2)), fp)[0]:
            raise ValueError("footprint must contain the origin of base_link")
        if not (math.isfinite(self.control_point) and self.control_point > 0.0):
            raise ValueError(
                f"control_point (l_c) must be > 0 (a point on the axle cannot be steered "
                f"sideways, §1.5), got {self.control_point!r}"
            )
        fp.setflags(write=False)
        object.__setattr__(self, "footprint", fp)
        object.__setattr__(self, "edges", FootprintEdges.of(fp))
        # half widths (right, left) and half lengths (back, front), asked every cycle
        object.__setattr__(self, "_extents", (float(np.max(-fp[:, 1])), float(np.max(fp[:, 1])),
                                              float(np.max(-fp[:, 0])), float(np.max(fp[:, 0]))))

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> RobotModel:
        """The model of a robot profile (its footprint, limits and control-point distance)."""
        return cls(profile.footprint, profile.limits, profile.control_point_distance,
                   profile.laser.mount)

    def half_width(self, side_sign: float) -> float:
        """Lateral extent of the body on the left (+1) or right (-1) side [m]."""
        if side_sign in (1.0, -1.0):
            return self._extents[1 if side_sign > 0 else 0]
        return float(np.max(side_sign * self.footprint[:, 1]))

    def half_length(self, direction_sign: float) -> float:
        """Longitudinal extent of the body forward (+1) or backward (-1) [m]."""
        if direction_sign in (1.0, -1.0):
            return self._extents[3 if direction_sign > 0 else 2]
        return float(np.max(direction_sign * self.footprint[:, 0]))

    @property
    def radius(self) -> float:
        """Distance from the origin to the farthest footprint vertex [m]."""
        return float(np.max(np.hypot(self.footprint[:, 0], self.footprint[:, 1])))


# -- closest points ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FootprintEdges:
    """The footprint's edges, precomputed once (every query of a step uses them).

    Attributes:
        vertices: (V, 2) polygon vertices.
        starts: (V, 2) edge starts (the vertices).
        deltas: (V, 2) edge vectors to the next vertex.
        inv_length2: (V,) 1 / |edge|² (0 for a degenerate edge).
    """

    vertices: FloatArray
    starts: FloatArray
    deltas: FloatArray
    inv_length2: FloatArray
    radius: float
    longest_edge: float
    stacked: tuple[FloatArray, FloatArray, FloatArray] = field(init=False, repr=False)
    """(vertices (2, V, 1), starts (2, 1, V), deltas (2, 1, V)): x and y stacked on axis 0,
    so one numpy call does both coordinates in :func:`_closest`."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "stacked", (
            np.ascontiguousarray(self.vertices.T[:, :, None]),
            np.ascontiguousarray(self.starts.T[:, None, :]),
            np.ascontiguousarray(self.deltas.T[:, None, :])))

    @classmethod
    def of(cls, polygon: FloatArray) -> FootprintEdges:
        """The edges of a (V, 2) polygon."""
        vertices = np.asarray(polygon, dtype=np.float64)
        deltas = np.roll(vertices, -1, axis=0) - vertices
        radius = float(np.max(np.hypot(vertices[:, 0], vertices[:, 1])))
        longest = float(np.max(np.hypot(deltas[:, 0], deltas[:, 1])))
        return cls(vertices, vertices, deltas, _inverse_length2(deltas), radius, longest)


Body = Union[FloatArray, FootprintEdges]


def _edges(body: Body) -> FootprintEdges:
    return body if isinstance(body, FootprintEdges) else FootprintEdges.of(body)


def _closest(points: FloatArray, starts: FloatArray, deltas: FloatArray, inv_length2: FloatArray
             ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Squared distances (N, M) and feet (x, y, each (N, M)) of points on segments."""
    px, py = points[:, 0:1], points[:, 1:2]
    sx, sy = starts[:, 0], starts[:, 1]
    dx, dy = deltas[:, 0], deltas[:, 1]
    t = ((px - sx) * dx + (py - sy) * dy) * inv_length2
    np.maximum(t, 0.0, out=t)  # clip to [0, 1] in place (np.clip's wrapper costs 2x)
    np.minimum(t, 1.0, out=t)
    fx = sx + t * dx
    fy = sy + t * dy
    ex, ey = px - fx, py - fy
    return ex * ex + ey * ey, fx, fy


def _closest_stacked(p: FloatArray, s: FloatArray, d: FloatArray, inv_length2: FloatArray
                     ) -> tuple[FloatArray, FloatArray]:
    """:func:`_closest` on x/y-stacked operands: points ``p`` (2, N, 1), segment starts ``s``
    and deltas ``d`` (2, 1, M); returns d2 (N, M) and feet (2, N, M).

    The same operations per element as two separate x and y passes (so the same bits), in
    half the numpy calls: the arrays are tiny and each call's overhead dominates.
    """
    w = p - s
    w *= d
    t = w[0] + w[1]
    t *= inv_length2
    np.maximum(t, 0.0, out=t)  # clip to [0, 1] in place (np.clip's wrapper costs 2x)
    np.minimum(t, 1.0, out=t)
    feet = t * d
    feet += s
    e = p - feet
    e *= e
    return e[0] + e[1], feet


def _pairs(x: FloatArray, y: FloatArray) -> FloatArray:
    """``np.column_stack((x, y))`` for two (N,) arrays, without its generic overhead."""
    out = np.empty((x.shape[0], 2))
    out[:, 0] = x
    out[:, 1] = y
    return out


def _inverse_length2(deltas: FloatArray) -> FloatArray:
    # a zero-length segment gets a huge inverse: its foot parameter is then 0·huge = 0
    length2 = deltas[:, 0] * deltas[:, 0] + deltas[:, 1] * deltas[:, 1]
    return np.asarray(1.0 / np.maximum(length2, 1e-300))


def closest_on_segments(
    points: FloatArray, starts: FloatArray, ends: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """For every point (N, 2) and segment (M, 2)+(M, 2): distance (N, M) and closest point
    (N, M, 2) on the segment."""
    deltas = ends - starts
    d2, fx, fy = _closest(points, starts, deltas, _inverse_length2(deltas))
    return np.sqrt(d2), np.stack([fx, fy], axis=-1)


def segment_distances(points: FloatArray, starts: FloatArray, ends: FloatArray) -> FloatArray:
    """Distance (N, M) from every point (N, 2) to every segment (M, 2)+(M, 2)."""
    deltas = ends - starts
    d2, _, _ = _closest(points, starts, deltas, _inverse_length2(deltas))
    return np.asarray(np.sqrt(d2))


def points_in_polygon(points: FloatArray, polygon: Body) -> BoolArray:
    """Even-odd test of (N, 2) points against a polygon (boundary counts as inside only by
    chance; callers handle distance 0 separately)."""
    edges = _edges(polygon)
    x, y = points[:, 0:1], points[:, 1:2]
    x1, y1 = edges.starts[:, 0], edges.starts[:, 1]
    dx, dy = edges.deltas[:, 0], edges.deltas[:, 1]
    straddle = (y1 > y) != (y1 + dy > y)
    with np.errstate(invalid="ignore", divide="ignore"):
        x_cross = x1 + (y - y1) * dx / dy
    crossings = np.count_nonzero(straddle & (x < x_cross), axis=1)
    return np.asarray(crossings % 2 == 1)


def points_to_body(points: FloatArray, footprint: Body) -> tuple[FloatArray, FloatArray]:
    """Distance (N,) from each point to the body and the closest body point (N, 2).

    A point inside the footprint has distance 0 and is its own closest point.
    """
    n = points.shape[0]
    if n == 0:
        return np.zeros(0), np.zeros((0, 2))
    edges = _edges(footprint)
    _, starts, deltas = edges.stacked
    d2, feet = _closest_stacked(points.T[:, :, None], starts, deltas, edges.inv_length2)
    flat = d2.argmin(axis=1) + np.arange(0, n * d2.shape[1], d2.shape[1])
    # the few per-point picks in plain Python (same values as np.where / np.sqrt)
    best = [math.sqrt(x) for x in d2.ravel()[flat].tolist()]
    body = np.column_stack((feet[0].ravel()[flat], feet[1].ravel()[flat]))
    # only a point within the circumscribed circle can be inside
    r2 = edges.radius ** 2
    near = [k for k, (x, y) in enumerate(points.tolist()) if x * x + y * y <= r2]
    if near:
        inside = np.flatnonzero(points_in_polygon(points[near], edges)).tolist()
        for k in (near[i] for i in inside):
            best[k] = 0.0
            body[k] = points[k]
    return np.array(best), body


def segments_touch_outline(starts: FloatArray, deltas: FloatArray,
                           edges: FootprintEdges) -> BoolArray:
    """Whether each segment (start, start + delta) crosses an edge of the footprint or starts
    inside it (its distance to the body is 0 then)."""
    rx, ry = deltas[:, 0:1], deltas[:, 1:2]
    sx, sy = edges.deltas[:, 0], edges.deltas[:, 1]
    qx = edges.starts[:, 0] - starts[:, 0:1]
    qy = edges.starts[:, 1] - starts[:, 1:2]
    denom = rx * sy - ry * sx
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (qx * sy - qy * sx) / denom
        u = (qx * ry - qy * rx) / denom
    hits = (denom != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    result: BoolArray = np.any(hits, axis=1) | points_in_polygon(starts, edges)
    return result


def segments_to_body(
    segments: FloatArray, footprint: Body
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Closest pair between each segment (K, 2, 2) and the body polygon.

    Returns:
        ``(distance (K,), obstacle point (K, 2), body point (K, 2))``; a segment touching,
        crossing or inside the footprint has distance 0.
    """
    k_count = segments.shape[0]
    if k_count == 0:
        return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    edges = _edges(footprint)
    vertices, starts, deltas = edges.stacked
    v_count = starts.shape[2]
    # x, y rows of the end points a_0..a_K-1, b_0..b_K-1
    ends = segments.transpose(2, 1, 0).reshape(2, 2 * k_count)
    # segment end points against the body edges
    d2_end, feet = _closest_stacked(ends[:, :, None], starts, deltas, edges.inv_length2)
    flat = d2_end.argmin(axis=1) + np.arange(0, 2 * k_count * v_count, v_count)
    d2_e = d2_end.ravel()[flat].tolist()
    fx_e, fy_e = feet[0].ravel()[flat].tolist(), feet[1].ravel()[flat].tolist()
    # body vertices against the segments
    a = ends[:, :k_count]
    seg_d = ends[:, k_count:] - a
    sq = seg_d * seg_d
    inv = 1.0 / np.maximum(sq[0] + sq[1], 1e-300)  # as _inverse_length2
    d2_vert, g = _closest_stacked(vertices, a[:, None, :], seg_d[:, None, :], inv)  # (V, K)
    i = d2_vert.argmin(axis=0)
    flat = i * k_count + np.arange(k_count)
    d2_v = d2_vert.ravel()[flat].tolist()
    gx, gy = g[0].ravel()[flat].tolist(), g[1].ravel()[flat].tolist()
    corners = edges.vertices[i].tolist()
    seg = segments.tolist()
    # the per-segment choices in plain Python: K is a handful, numpy calls cost more
    dist: list[float] = []
    obstacle: list[list[float]] = []
    body: list[list[float]] = []
    for k in range(k_count):
        if d2_e[k] <= d2_e[k_count + k]:  # end a nearer than end b
            d2, obs_e, body_e = d2_e[k], seg[k][0], [fx_e[k], fy_e[k]]
        else:
            m = k_count + k
            d2, obs_e, body_e = d2_e[m], seg[k][1], [fx_e[m], fy_e[m]]
        if d2_v[k] < d2:  # a body vertex nearer to the segment's inside
            dist.append(math.sqrt(d2_v[k]))
            obstacle.append([gx[k], gy[k]])
            body.append(corners[k])
        else:
            dist.append(math.sqrt(d2))
            obstacle.append(obs_e)
            body.append(body_e)
    # crossing an edge, or lying inside: distance 0. A segment crossing the outline passes
    # within half an edge of a vertex, and one inside has its end in the circumscribed
    # circle: only those few need the exact tests
    r2 = edges.radius ** 2
    suspect = [k for k in range(k_count)
               if dist[k] <= edges.longest_edge
               or seg[k][0][0] * seg[k][0][0] + seg[k][0][1] * seg[k][0][1] <= r2]
    if suspect:
        sa = segments[suspect, 0]
        crossing = segments_touch_outline(sa, segments[suspect, 1] - sa, edges)
        for m in np.flatnonzero(crossing).tolist():
            dist[suspect[m]] = 0.0
    return np.array(dist), np.array(obstacle), np.array(body)


# -- sectors and segment helpers --------------------------------------------------------------


def in_sector(points: FloatArray, axis_angle: float, half_angle: float) -> BoolArray:
    """Points (N, 2) whose bearing from the origin lies within ``half_angle`` of ``axis_angle``."""
    bearing = np.arctan2(points[:, 1], points[:, 0]) - axis_angle
    bearing = np.mod(bearing + math.pi, 2.0 * math.pi) - math.pi
    return np.asarray(np.abs(bearing) <= half_angle)


def clip_segments_to_sector(
    segments: FloatArray, axis_angle: float, half_angle: float
) -> tuple[FloatArray, BoolArray]:
    """The part of each segment (K, 2, 2) inside the sector (apex at the origin).

    The sector is the intersection of two half-planes, so the inside part of a segment is one
    parameter interval; ``half_angle`` must not exceed π/2 (an opening ≤ π, §3.3.1).

    Returns:
        ``(clipped (K, 2, 2), non_empty (K,))``; rows with ``non_empty`` False are meaningless.
    """
    if not 0.0 <= half_angle <= math.pi / 2.0:
        raise ValueError(f"sector half_angle must be in [0, π/2], got {half_angle!r}")
    a, b = segments[:, 0], segments[:, 1]
    lo = np.zeros(segments.shape[0])
    hi = np.ones(segments.shape[0])
    for bound in (axis_angle - half_angle, axis_angle + half_angle):
        # inward normal of the bounding ray: points toward the axis
        sign = 1.0 if bound < axis_angle else -1.0
        n = sign * np.array([-math.sin(bound), math.cos(bound)])
        fa, fb = a @ n, b @ n
        df = fb - fa
        with np.errstate(invalid="ignore", divide="ignore"):
            t0 = -fa / df
        entering = df > 0.0
        leaving = df < 0.0
        lo = np.where(entering, np.maximum(lo, t0), lo)
        hi = np.where(leaving, np.minimum(hi, t0), hi)
        parallel_out = (df == 0.0) & (fa < 0.0)
        hi = np.where(parallel_out, -1.0, hi)
    # for an opening below π the two half-planes meet in the wedge only (no opposite wedge)
    lo_c = np.clip(lo, 0.0, 1.0)
    hi_c = np.clip(hi, 0.0, 1.0)
    pa = a + lo_c[:, None] * (b - a)
    pb = a + hi_c[:, None] * (b - a)
    non_empty = hi > lo
    return np.stack([pa, pb], axis=1), np.asarray(non_empty)


def segment_directions(segments: FloatArray) -> FloatArray:
    """Unit direction vectors (K, 2) from the first to the second end point."""
    d = segments[:, 1] - segments[:, 0]
    length = np.hypot(d[:, 0], d[:, 1])
    return np.asarray(d / np.maximum(length, 1e-12)[:, None])


def wrap_half_pi(angle: float) -> float:
    """``angle`` folded into [-π/2, π/2) (a line has no orientation; eq. 1.15 range)."""
    return (angle + math.pi / 2.0) % math.pi - math.pi / 2.0


__all__ = [
    "Body",
    "FootprintEdges",
    "RobotModel",
    "clip_segments_to_sector",
    "closest_on_segments",
    "in_sector",
    "points_in_polygon",
    "points_to_body",
    "segment_directions",
    "segment_distances",
    "segments_to_body",
    "wrap_half_pi",
]
