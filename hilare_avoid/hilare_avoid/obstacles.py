"""Obstacles as Avoid sees them, and the exact distance from the robot body to each.

[K] §1.7.2 splits the measures into segments ``S`` and left-over points ``M_p``, both in the
robot frame ``R_r`` (x forward, origin at the mid-axle). The distance ``d`` of eq. 1.16 is the
smallest distance from the robot **body** to the obstacle (digest §3.3 notes); Hilare2's body is
an axis-aligned rectangle ``[−back, front] × [−half_width, half_width]`` in ``R_r``.

The distances are vectorised over obstacles: this is the hot loop of every Avoid cycle. The
cycle's segment pass (:func:`segment_geometry`) is a compiled loop (numba) over the same
formulas, the vectorised functions being its reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.robot import RobotProfile

BoolArray = NDArray[np.bool_]

DEGENERATE_LENGTH = 1e-9
"""[m] segments shorter than this have no direction (eq. 1.15): they are kept as points."""


@dataclass(frozen=True)
class BodyBox:
    """The robot body as a rectangle in its own frame [m]: x ∈ [−back, front], |y| ≤ half_width."""

    front: float
    back: float
    half_width: float

    def __post_init__(self) -> None:
        for name in ("front", "back", "half_width"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"BodyBox.{name} must be finite and >= 0, got {value!r}")
        if self.front + self.back <= 0.0 or self.half_width <= 0.0:
            raise ValueError(f"BodyBox must have a positive area, got {self}")

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> BodyBox:
        """The bounding rectangle of the profile's footprint (exact for Hilare2's 0.90 × 0.75 m)."""
        fp = np.asarray(profile.footprint, dtype=np.float64)
        return cls(
            front=float(fp[:, 0].max()),
            back=float(-fp[:, 0].min()),
            half_width=float(np.abs(fp[:, 1]).max()),
        )

    def corners(self) -> FloatArray:
        """(4, 2) corners, counter-clockwise from front-left."""
        f, b, w = self.front, self.back, self.half_width
        return np.array([[f, w], [-b, w], [-b, -w], [f, -w]], dtype=np.float64)


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Segments and points in the robot frame, with their known/unknown class.

    Attributes:
        segments: (n, 4) ``[x1, y1, x2, y2]`` [m].
        points: (m, 2) ``[x, y]`` [m].
        segment_known: (n,) the segment matched the known map (§2.3.2).
        point_known: (m,) the point matched the known map.
        rejected: rows dropped by :meth:`from_arrays` because a coordinate was not finite.
        safety_points: (k, 2) points only the safety filter sees (no potential): Avoid's
            laser memory, geometry gone behind the laser (:mod:`hilare_avoid.memory`).
    """

    segments: FloatArray
    points: FloatArray
    segment_known: BoolArray
    point_known: BoolArray
    rejected: int = 0
    safety_points: FloatArray = field(default_factory=lambda: np.empty((0, 2)))

    def __post_init__(self) -> None:
        n = self.segments.shape[0] if self.segments.ndim == 2 else -1
        m = self.points.shape[0] if self.points.ndim == 2 else -1
        if self.segments.shape != (n, 4):
            raise ValueError(f"segments must have shape (n, 4), got {self.segments.shape}")
        if self.points.shape != (m, 2):
            raise ValueError(f"points must have shape (m, 2), got {self.points.shape}")
        if self.segment_known.shape != (n,) or self.point_known.shape != (m,):
            raise ValueError(
                f"known flags must have shapes ({n},) and ({m},), got "
                f"{self.segment_known.shape} and {self.point_known.shape}"
            )

    @classmethod
    def from_arrays(
        cls,
        segments: Optional[ArrayLike] = None,
        points: Optional[ArrayLike] = None,
        segment_known: Optional[ArrayLike] = None,
        point_known: Optional[ArrayLike] = None,
    ) -> ObstacleSet:
        """A set from array-likes, dropping (and counting) rows with a non-finite coordinate.

        Segments shorter than :data:`DEGENERATE_LENGTH` become points (they have no direction
        for eq. 1.15). Flags default to unknown (the larger clearance ``d0i`` applies).

        Raises:
            ValueError: a shape is not (n, 4) / (m, 2), or a flag array does not match.
        """
        seg = as_rows(segments, 4, "segments")
        pts = as_rows(points, 2, "points")
        seg_known = _flags(segment_known, seg.shape[0], "segment_known")
        pt_known = _flags(point_known, pts.shape[0], "point_known")
        seg_ok = np.isfinite(seg).all(axis=1)
        pt_ok = np.isfinite(pts).all(axis=1)
        rejected = int((~seg_ok).sum() + (~pt_ok).sum())
        seg, seg_known = seg[seg_ok], seg_known[seg_ok]
        pts, pt_known = pts[pt_ok], pt_known[pt_ok]
        short = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) < DEGENERATE_LENGTH
        if short.any():
            pts = np.concatenate([pts, 0.5 * (seg[short, :2] + seg[short, 2:])])
            pt_known = np.concatenate([pt_known, seg_known[short]])
            seg, seg_known = seg[~short], seg_known[~short]
        return cls(seg, pts, seg_known, pt_known, rejected)

    def nearest_point_per_run(self, body: BodyBox, gap: float) -> ObstacleSet:
        """The set with each run of points reduced to its point nearest to the body.

        A run is a sequence of consecutive points (in the sensor's order: the scan's angle,
        the sonar ring) less than ``gap`` apart: measures of one surface that segmentation
        left over (too short for a segment, or too noisy), that is one obstacle, whose
        distance is its shortest one (eqs. 1.5 and 1.8 take ``d`` to the obstacle; §1.7.2
        groups the measures by continuity before making obstacles of them). Without it a
        dense laser turns the last centimetres of a wall into tens of point obstacles whose
        forces add up (eq. 1.9), tens of times the force of the same wall as one segment.
        ``gap`` <= 0 keeps every point (one term per measure, eq. 1.9 literally).
        """
        pts = self.points
        if gap <= 0.0 or pts.shape[0] < 2:
            return self
        step = np.hypot(*np.diff(pts, axis=0).T)
        starts = np.flatnonzero(np.concatenate(([True], step >= gap)))
        if starts.size == pts.shape[0]:
            return self
        d, _ = point_body_distances(body.front, body.back, body.half_width, pts)
        ends = np.append(starts[1:], pts.shape[0])
        chosen = np.array([a + int(np.argmin(d[a:b])) for a, b in zip(starts, ends, strict=True)])
        return ObstacleSet(self.segments, pts[chosen], self.segment_known,
                           self.point_known[chosen], self.rejected)

    @classmethod
    def empty(cls) -> ObstacleSet:
        """No obstacle."""
        return cls(
            np.empty((0, 4)), np.empty((0, 2)), np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
        )

    @classmethod
    def concatenate(cls, sets: Sequence[ObstacleSet]) -> ObstacleSet:
        """All obstacles of ``sets`` in order; the rejected counts add up."""
        if not sets:
            return cls.empty()
        return cls(
            np.concatenate([s.segments for s in sets]),
            np.concatenate([s.points for s in sets]),
            np.concatenate([s.segment_known for s in sets]),
            np.concatenate([s.point_known for s in sets]),
            sum(s.rejected for s in sets),
        )

    @classmethod
    def from_world_frame(
        cls,
        pose: Pose2D,
        segments: Optional[ArrayLike] = None,
        points: Optional[ArrayLike] = None,
        segment_known: Optional[ArrayLike] = None,
        point_known: Optional[ArrayLike] = None,
    ) -> ObstacleSet:
        """Like :meth:`from_arrays`, coordinates given in the world, ``pose`` the robot's."""
        seg = as_rows(segments, 4, "segments")
        pts = as_rows(points, 2, "points")
        if seg.shape[0]:
            seg = np.hstack(
                [
                    pose.inverse_transform_points(seg[:, :2]),
                    pose.inverse_transform_points(seg[:, 2:]),
                ]
            )
        if pts.shape[0]:
            pts = pose.inverse_transform_points(pts)
        return cls.from_arrays(seg, pts, segment_known, point_known)

    def __len__(self) -> int:
        return int(self.segments.shape[0] + self.points.shape[0])

    def with_known(self, segment_known: ArrayLike, point_known: ArrayLike) -> ObstacleSet:
        """The same obstacles with new known flags."""
        return ObstacleSet(
            self.segments,
            self.points,
            _flags(segment_known, self.segments.shape[0], "segment_known"),
            _flags(point_known, self.points.shape[0], "point_known"),
            self.rejected,
        )


def as_rows(values: Optional[ArrayLike], width: int, what: str) -> FloatArray:
    if values is None:
        return np.empty((0, width), dtype=np.float64)
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return np.empty((0, width), dtype=np.float64)
    if arr.shape == (width,):
        arr = arr.reshape(1, width)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{what} must have shape (N, {width}), got {arr.shape}")
    return arr


def _flags(values: Optional[ArrayLike], n: int, what: str) -> BoolArray:
    if values is None:
        return np.zeros(n, dtype=bool)
    arr = np.asarray(values, dtype=bool)
    if arr.ndim == 0:
        return np.full(n, bool(arr))
    if arr.shape != (n,):
        raise ValueError(f"{what} must have shape ({n},), got {arr.shape}")
    return arr.copy()


# --------------------------------------------------------------------------------------------
# Body distances
# --------------------------------------------------------------------------------------------


def point_body_distances(
    front: float, back: float, half_width: float, points: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Distance from the body rectangle to each point, and the unit normal obstacle → robot.

    The closest body point is the point clamped into the rectangle. A point inside the body
    (d = 0) gets the normal that pushes the robot out through its nearest face.

    Args:
        front, back, half_width: the rectangle ``[−back, front] × [−half_width, half_width]``.
        points: (m, 2) in the robot frame.

    Returns:
        ``d`` (m,) [m] and ``normal`` (m, 2).
    """
    d, normal, _ = point_body_contacts(front, back, half_width, points)
    return d, normal


def point_body_contacts(
    front: float, back: float, half_width: float, points: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`point_body_distances` plus the closest body point of each (m, 2)."""
    # both coordinates at once (the same operations per element, half the numpy calls)
    closest = np.minimum(np.maximum(points, (-back, -half_width)), (front, half_width))
    delta = closest - points
    dx, dy = delta[:, 0], delta[:, 1]
    d = np.hypot(dx, dy)
    inside = d <= 0.0
    if inside.any():
        normal = delta / np.where(inside, 1.0, d)[:, None]
        normal[inside] = _escape_normals(front, back, half_width, points[inside])
    else:
        normal = delta / d[:, None]
    return d, normal, closest


def _escape_normals(front: float, back: float, half_width: float, pts: FloatArray) -> FloatArray:
    # Inside the body: the robot leaves through the face nearest to the point.
    depth = np.stack(
        [front - pts[:, 0], pts[:, 0] + back, half_width - pts[:, 1], pts[:, 1] + half_width],
        axis=1,
    )
    escape = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    return escape[np.argmin(depth, axis=1)]


def segment_body_distances(
    front: float, back: float, half_width: float, segments: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Exact distance from the body rectangle to each segment, and the unit normal obstacle → robot.

    Two disjoint convex sets are closest at a vertex of one of them, so the distance is the
    smallest of: each segment end to the rectangle, each rectangle corner to the segment. The
    rectangle and the segment intersect when no axis separates them (x, y and the segment's
    normal); then d = 0 and the normal is the segment's normal on the side of the axle.

    Args:
        front, back, half_width: the rectangle ``[−back, front] × [−half_width, half_width]``.
        segments: (n, 4) ``[x1, y1, x2, y2]`` in the robot frame, non-degenerate.

    Returns:
        ``d`` (n,) [m] and ``normal`` (n, 2).
    """
    if segments.shape[0] == 0:
        return np.empty(0), np.empty((0, 2))
    c = _SegmentCandidates(front, back, half_width, segments)
    return c.distances(front, back, half_width, segments)


class _SegmentCandidates:
    """The six vertex pairs of body/segment distance: two ends vs box, four corners vs segment.

    ``vx, vy`` (n, 6): offsets obstacle point → body point of each pair.
    """

    def __init__(self, front: float, back: float, half_width: float, segments: FloatArray):
        n = segments.shape[0]
        ax, ay, bx, by = segments[:, 0], segments[:, 1], segments[:, 2], segments[:, 3]
        self.ex, self.ey = bx - ax, by - ay
        self.vx = np.empty((n, 6))
        self.vy = np.empty((n, 6))
        # (np.clip costs several µs of wrapper per call: this is the hot loop)
        self.vx[:, 0] = np.minimum(np.maximum(ax, -back), front) - ax
        self.vy[:, 0] = np.minimum(np.maximum(ay, -half_width), half_width) - ay
        self.vx[:, 1] = np.minimum(np.maximum(bx, -back), front) - bx
        self.vy[:, 1] = np.minimum(np.maximum(by, -half_width), half_width) - by
        self.cx = np.array([front, -back, -back, front])
        self.cy = np.array([half_width, half_width, -half_width, -half_width])
        self.rel_x = self.cx[None, :] - ax[:, None]      # (n, 4) corner − a
        self.rel_y = self.cy[None, :] - ay[:, None]
        self.length2 = self.ex * self.ex + self.ey * self.ey
        t = (self.rel_x * self.ex[:, None] + self.rel_y * self.ey[:, None]) / self.length2[:, None]
        np.maximum(t, 0.0, out=t)
        np.minimum(t, 1.0, out=t)
        self.vx[:, 2:] = self.rel_x - t * self.ex[:, None]
        self.vy[:, 2:] = self.rel_y - t * self.ey[:, None]
        self.dist2 = self.vx * self.vx + self.vy * self.vy

    def distances(
        self, front: float, back: float, half_width: float, segments: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(d, normal) of :func:`segment_body_distances`."""
        n = segments.shape[0]
        best = np.argmin(self.dist2, axis=1)
        rows = np.arange(n)
        d = np.sqrt(self.dist2[rows, best])
        nx, ny = self.vx[rows, best], self.vy[rows, best]
        ax, ay, bx, by = segments[:, 0], segments[:, 1], segments[:, 2], segments[:, 3]
        # separating axis test: x extent, y extent, corners on both sides of the segment's line
        cross = self.ex[:, None] * self.rel_y - self.ey[:, None] * self.rel_x
        touching = (
            (np.minimum(ax, bx) <= front)
            & (np.maximum(ax, bx) >= -back)
            & (np.minimum(ay, by) <= half_width)
            & (np.maximum(ay, by) >= -half_width)
            & (cross.min(axis=1) <= 0.0)
            & (cross.max(axis=1) >= 0.0)
        )
        normal = np.empty((n, 2))
        if not touching.any():
            normal[:, 0] = nx / d
            normal[:, 1] = ny / d
            return d, normal
        d = np.where(touching, 0.0, d)
        safe = np.where(d > 0.0, d, 1.0)
        normal[:, 0] = nx / safe
        normal[:, 1] = ny / safe
        # the segment's unit normal, on the side of the axle midpoint (−a · n ≥ 0)
        length = np.sqrt(self.length2[touching])
        sx, sy = -self.ey[touching] / length, self.ex[touching] / length
        side = np.where(-(ax[touching] * sx + ay[touching] * sy) >= 0.0, 1.0, -1.0)
        normal[touching, 0] = side * sx
        normal[touching, 1] = side * sy
        return d, normal

    def candidates(
        self, segments: FloatArray, rows: NDArray[np.bool_]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(gaps, normals, body points) of :func:`segment_contact_candidates` for ``rows``."""
        vx, vy = self.vx[rows], self.vy[rows]
        k = vx.shape[0]
        gaps = np.sqrt(self.dist2[rows])
        safe = np.where(gaps > 0.0, gaps, np.inf)
        normals = np.stack((vx / safe, vy / safe), axis=2)
        body = np.empty((k, 6, 2))
        seg = segments[rows]
        body[:, 0, 0] = seg[:, 0] + vx[:, 0]
        body[:, 0, 1] = seg[:, 1] + vy[:, 0]
        body[:, 1, 0] = seg[:, 2] + vx[:, 1]
        body[:, 1, 1] = seg[:, 3] + vy[:, 1]
        body[:, 2:, 0] = self.cx[None, :]
        body[:, 2:, 1] = self.cy[None, :]
        return gaps.reshape(-1), normals.reshape(-1, 2), body.reshape(-1, 2)


def segment_contact_candidates(
    front: float, back: float, half_width: float, segments: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Every vertex pair that can become the contact when the body moves, flattened.

    A moving rectangle meets a segment first either with a corner (against the segment) or
    with a side (against a segment end), so the six pairs of :func:`segment_body_distances`
    cover the first contact of any small motion, not only the current closest pair.

    Returns:
        ``gaps`` (6n,) [m], ``normals`` (6n, 2) obstacle → robot (zero when the gap is 0),
        ``body_points`` (6n, 2), robot frame.
    """
    if segments.shape[0] == 0:
        return np.empty(0), np.empty((0, 2)), np.empty((0, 2))
    c = _SegmentCandidates(front, back, half_width, segments)
    return c.candidates(segments, np.ones(segments.shape[0], dtype=bool))


def segment_geometry(
    front: float, back: float, half_width: float, segments: FloatArray, horizon: float
) -> tuple[FloatArray, FloatArray, tuple[FloatArray, FloatArray, FloatArray]]:
    """Distances and normals of every segment, and the contact candidates of those closer
    than ``horizon``, from one pass over the vertex pairs (the Avoid cycle's hot loop).

    The same numbers as :func:`segment_body_distances` and :func:`segment_contact_candidates`
    (same formulas, same operation order), from a compiled loop over the segments (numba,
    eager signature, cached in ``__pycache__``): numpy's per-call overhead on (n, 6) arrays
    cost 60-90 us for the 5-10 segments of a scan.
    """
    per_segment, per_candidate, count = _segment_geometry_kernel(
        float(front), float(back), float(half_width),
        np.ascontiguousarray(segments, dtype=np.float64), float(horizon),
    )
    candidates = per_candidate[:count]
    return (
        per_segment[:, 0],
        per_segment[:, 1:],
        (candidates[:, 0], candidates[:, 1:3], candidates[:, 3:]),
    )


@njit(
    "Tuple((float64[:, ::1], float64[:, ::1], int64))"
    "(float64, float64, float64, float64[:, ::1], float64)",
    cache=True,
)
def _segment_geometry_kernel(
    front: float, back: float, half_width: float, segments: FloatArray, horizon: float
) -> tuple[FloatArray, FloatArray, int]:  # pragma: no cover (compiled)
    # The loop twin of _SegmentCandidates (distances, then candidates of the rows within
    # ``horizon``): each expression is the numpy one, in the same order, so results agree.
    # Rows: per segment (d, normal x, y); per candidate (gap, normal x, y, body point x, y).
    n = segments.shape[0]
    per_segment = np.empty((n, 3))
    per_candidate = np.empty((6 * n, 5))
    count = 0
    lo_x, lo_y, hw = -back, -half_width, half_width
    corner_x = (front, lo_x, lo_x, front)     # front-left, back-left, back-right, front-right
    corner_y = (hw, hw, lo_y, lo_y)
    vx = np.empty(6)
    vy = np.empty(6)
    dist2 = np.empty(6)
    body_x = np.empty(6)
    body_y = np.empty(6)
    for row in range(n):
        ax, ay, bx, by = segments[row, 0], segments[row, 1], segments[row, 2], segments[row, 3]
        ex, ey = bx - ax, by - ay
        # the two segment ends against the box: clamped end − end
        cx = ax if ax > lo_x else lo_x
        cy = ay if ay > lo_y else lo_y
        vx[0] = (cx if cx < front else front) - ax
        vy[0] = (cy if cy < hw else hw) - ay
        cx = bx if bx > lo_x else lo_x
        cy = by if by > lo_y else lo_y
        vx[1] = (cx if cx < front else front) - bx
        vy[1] = (cy if cy < hw else hw) - by
        # the four corners against the segment: corner − its projection a + t e
        length2 = ex * ex + ey * ey
        cross_lo, cross_hi = np.inf, -np.inf
        for c in range(4):
            rx, ry = corner_x[c] - ax, corner_y[c] - ay
            t = (rx * ex + ry * ey) / length2
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            vx[2 + c] = rx - t * ex
            vy[2 + c] = ry - t * ey
            cross = ex * ry - ey * rx
            cross_lo = min(cross_lo, cross)
            cross_hi = max(cross_hi, cross)
        best = 0
        for i in range(6):
            dist2[i] = vx[i] * vx[i] + vy[i] * vy[i]
            if dist2[i] < dist2[best]:
                best = i
        # separating axis test: x extent, y extent, corners on both sides of the segment's line
        touching = (
            min(ax, bx) <= front and max(ax, bx) >= lo_x
            and min(ay, by) <= hw and max(ay, by) >= lo_y
            and cross_lo <= 0.0 and cross_hi >= 0.0
        )
        if touching:
            d = 0.0
            # the segment's unit normal, on the side of the axle midpoint (−a · n ≥ 0)
            length = math.sqrt(length2)
            sx, sy = -ey / length, ex / length
            side = 1.0 if -(ax * sx + ay * sy) >= 0.0 else -1.0
            per_segment[row, 1] = side * sx
            per_segment[row, 2] = side * sy
        else:
            d = math.sqrt(dist2[best])
            safe = d if d > 0.0 else 1.0
            per_segment[row, 1] = vx[best] / safe
            per_segment[row, 2] = vy[best] / safe
        per_segment[row, 0] = d
        if d >= horizon:
            continue
        body_x[0], body_y[0] = ax + vx[0], ay + vy[0]
        body_x[1], body_y[1] = bx + vx[1], by + vy[1]
        for c in range(4):
            body_x[2 + c], body_y[2 + c] = corner_x[c], corner_y[c]
        for i in range(6):
            g = math.sqrt(dist2[i])
            per_candidate[count, 0] = g
            per_candidate[count, 1] = vx[i] / g if g > 0.0 else 0.0
            per_candidate[count, 2] = vy[i] / g if g > 0.0 else 0.0
            per_candidate[count, 3] = body_x[i]
            per_candidate[count, 4] = body_y[i]
            count += 1
    return per_segment, per_candidate, count


def body_distances(
    half_length_front: float,
    half_length_back: float,
    half_width: float,
    obstacles: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """Body distance and normal (obstacle → robot) for (n, 4) segments or (m, 2) points.

    Raises:
        ValueError: the array is neither (n, 4) nor (m, 2).
    """
    arr = np.asarray(obstacles, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] not in (2, 4):
        raise ValueError(f"obstacles must be (n, 4) segments or (m, 2) points, got {arr.shape}")
    if arr.shape[1] == 4:
        return segment_body_distances(half_length_front, half_length_back, half_width, arr)
    return point_body_distances(half_length_front, half_length_back, half_width, arr)


__all__ = [
    "DEGENERATE_LENGTH",
    "BodyBox",
    "ObstacleSet",
    "as_rows",
    "body_distances",
    "point_body_contacts",
    "point_body_distances",
    "segment_body_distances",
    "segment_contact_candidates",
    "segment_geometry",
]
