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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hilare.models.geometry import FloatArray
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
    """

    footprint: FloatArray
    limits: KinematicLimits
    control_point: float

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

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> RobotModel:
        """The model of a robot profile (its footprint, limits and control-point distance)."""
        return cls(profile.footprint, profile.limits, profile.control_point_distance)

    def half_width(self, side_sign: float) -> float:
        """Lateral extent of the body on the left (+1) or right (-1) side [m]."""
        return float(np.max(side_sign * self.footprint[:, 1]))

    def half_length(self, direction_sign: float) -> float:
        """Longitudinal extent of the body forward (+1) or backward (-1) [m]."""
        return float(np.max(direction_sign * self.footprint[:, 0]))

    @property
    def radius(self) -> float:
        """Distance from the origin to the farthest footprint vertex [m]."""
        return float(np.max(np.hypot(self.footprint[:, 0], self.footprint[:, 1])))


# -- closest points ---------------------------------------------------------------------------


def closest_on_segments(
    points: FloatArray, starts: FloatArray, ends: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """For every point (N, 2) and segment (M, 2)+(M, 2): distance (N, M) and closest point
    (N, M, 2) on the segment."""
    d = ends - starts  # (M, 2)
    length2 = np.einsum("ij,ij->i", d, d)
    rel = points[:, None, :] - starts[None, :, :]  # (N, M, 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.einsum("nmk,mk->nm", rel, d) / length2[None, :]
    t = np.clip(np.nan_to_num(t, nan=0.0), 0.0, 1.0)
    foot = starts[None, :, :] + t[:, :, None] * d[None, :, :]
    dist = np.hypot(points[:, None, 0] - foot[:, :, 0], points[:, None, 1] - foot[:, :, 1])
    return dist, foot


def points_in_polygon(points: FloatArray, polygon: FloatArray) -> BoolArray:
    """Even-odd test of (N, 2) points against a (V, 2) polygon (boundary counts as inside
    only by chance; callers handle distance 0 separately)."""
    x, y = points[:, 0:1], points[:, 1:2]
    x1, y1 = polygon[:, 0][None, :], polygon[:, 1][None, :]
    x2, y2 = np.roll(polygon[:, 0], -1)[None, :], np.roll(polygon[:, 1], -1)[None, :]
    straddle = (y1 > y) != (y2 > y)
    with np.errstate(invalid="ignore", divide="ignore"):
        x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    crossings = np.sum(straddle & (x < x_cross), axis=1)
    return np.asarray(crossings % 2 == 1)


def points_to_body(
    points: FloatArray, footprint: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Distance (N,) from each point to the body and the closest body point (N, 2).

    A point inside the footprint has distance 0 and is its own closest point.
    """
    if points.shape[0] == 0:
        return np.zeros(0), np.zeros((0, 2))
    dist, foot = closest_on_segments(points, footprint, np.roll(footprint, -1, axis=0))
    k = np.argmin(dist, axis=1)
    rows = np.arange(points.shape[0])
    best = dist[rows, k]
    body = foot[rows, k]
    inside = points_in_polygon(points, footprint)
    best = np.where(inside, 0.0, best)
    body = np.where(inside[:, None], points, body)
    return best, body


def _cross(ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray) -> FloatArray:
    return np.asarray(ax * by - ay * bx)


def segments_to_body(
    segments: FloatArray, footprint: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Closest pair between each segment (K, 2, 2) and the body polygon (V, 2).

    Returns:
        ``(distance (K,), obstacle point (K, 2), body point (K, 2))``; a segment touching,
        crossing or inside the footprint has distance 0.
    """
    k_count = segments.shape[0]
    if k_count == 0:
        return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    a, b = segments[:, 0], segments[:, 1]
    edge_a, edge_b = footprint, np.roll(footprint, -1, axis=0)
    # segment end points against the body edges
    ends = np.concatenate([a, b])  # (2K, 2)
    d_end, foot_end = closest_on_segments(ends, edge_a, edge_b)  # (2K, V)
    j = np.argmin(d_end, axis=1)
    rows = np.arange(2 * k_count)
    d_end_best = d_end[rows, j].reshape(2, k_count)
    body_end = foot_end[rows, j].reshape(2, k_count, 2)
    # body vertices against the segments
    d_vert, foot_vert = closest_on_segments(footprint, a, b)  # (V, K)
    i = np.argmin(d_vert, axis=0)
    cols = np.arange(k_count)
    d_vert_best = d_vert[i, cols]
    obs_vert = foot_vert[i, cols]
    body_vert = footprint[i]
    use_a = d_end_best[0] <= d_end_best[1]
    d_e = np.where(use_a, d_end_best[0], d_end_best[1])
    obs_e = np.where(use_a[:, None], a, b)
    body_e = np.where(use_a[:, None], body_end[0], body_end[1])
    use_vert = d_vert_best < d_e
    dist = np.where(use_vert, d_vert_best, d_e)
    obstacle = np.where(use_vert[:, None], obs_vert, obs_e)
    body = np.where(use_vert[:, None], body_vert, body_e)
    # crossing an edge, or lying inside: distance 0
    r = (b - a)[:, None, :]
    s = (edge_b - edge_a)[None, :, :]
    qp = edge_a[None, :, :] - a[:, None, :]
    denom = _cross(r[..., 0], r[..., 1], s[..., 0], s[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        t = _cross(qp[..., 0], qp[..., 1], s[..., 0], s[..., 1]) / denom
        u = _cross(qp[..., 0], qp[..., 1], r[..., 0], r[..., 1]) / denom
    hits = (denom != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    crossing = np.any(hits, axis=1) | points_in_polygon(a, footprint)
    dist = np.where(crossing, 0.0, dist)
    return dist, obstacle, body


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
    "RobotModel",
    "clip_segments_to_sector",
    "closest_on_segments",
    "in_sector",
    "points_in_polygon",
    "points_to_body",
    "segment_directions",
    "segments_to_body",
    "wrap_half_pi",
]
