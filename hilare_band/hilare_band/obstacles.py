"""Obstacles as segment arrays, and vectorised free distances of the robot body (thesis ch. 5-6).

The band sees obstacles as segments in the world frame: the edges of a known map
(:class:`hilare.models.world.World`), laser segments, or sonar echoes (points, stored as
zero-length segments) — §5.3 "virtual perception replaces the distance map; the band then
lives in the operational space and uses the robot's real shape and a polygonal environment".
Solid obstacles (polygons, boxes) also keep their outline, so that a body *inside* one counts as
a collision.

Two robot shapes give the clearance ``d(q)`` of the repulsion (5.x, §5.2: "the shortest
distance between the robot at q and the obstacles") and its gradient ``J_xᵀ ∂d/∂x``:

* :class:`DiscShape` (the circular robot of the first, bitmap, implementation);
* :class:`PolygonShape` (the footprint of a :class:`~hilare.models.robot.RobotProfile`).

Both are vectorised over N configurations × M segments (numpy broadcasting, no Python loop over
obstacles); they agree with :func:`hilare.models.collision.clearance` (tested).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Optional, Protocol

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from hilare.models.geometry import FloatArray
from hilare.models.robot import RobotProfile
from hilare.models.world import SegmentSet, World
from hilare_band.pieces import as_configurations

BoolArray = NDArray[np.bool_]


def _readonly(arr: FloatArray) -> FloatArray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """M obstacle segments (world frame) plus the outlines of the solid obstacles.

    Attributes:
        starts: (M, 2) first end points [m].
        ends: (M, 2) second end points [m] (equal to ``starts`` for point obstacles).
        solids: solid obstacles (shapely polygons); their inside is in collision.
    """

    starts: FloatArray
    ends: FloatArray
    solids: tuple[Polygon, ...] = ()
    _solid_union: list[Optional[BaseGeometry]] = field(
        default_factory=lambda: [None], init=False, repr=False
    )

    def __post_init__(self) -> None:
        s = np.array(self.starts, dtype=np.float64).reshape(-1, 2)
        e = np.array(self.ends, dtype=np.float64).reshape(-1, 2)
        if s.shape != e.shape:
            raise ValueError(f"obstacle starts {s.shape} and ends {e.shape} differ in shape")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(e))):
            raise ValueError("obstacle end points must be finite")
        object.__setattr__(self, "starts", _readonly(s))
        object.__setattr__(self, "ends", _readonly(e))
        solids = tuple(self.solids)
        for poly in solids:
            if not isinstance(poly, Polygon):
                raise ValueError(f"solids must be shapely Polygons, got {type(poly).__name__}")
        object.__setattr__(self, "solids", solids)

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def empty(cls) -> ObstacleSet:
        """No obstacle at all."""
        return cls(np.empty((0, 2)), np.empty((0, 2)))

    @classmethod
    def from_segments(
        cls, starts: ArrayLike, ends: ArrayLike, solids: Iterable[Polygon] = ()
    ) -> ObstacleSet:
        """Segments from their end points ((M, 2) each)."""
        return cls(np.asarray(starts, np.float64), np.asarray(ends, np.float64), tuple(solids))

    @classmethod
    def from_segment_set(cls, segments: SegmentSet) -> ObstacleSet:
        """The segments of a :class:`~hilare.models.world.SegmentSet` (laser, map...)."""
        return cls(segments.starts, segments.ends)

    @classmethod
    def from_points(cls, points: ArrayLike) -> ObstacleSet:
        """Point obstacles (sonar echoes...), as zero-length segments."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return cls(pts, pts)

    @classmethod
    def from_world(cls, world: World, t: float = 0.0, known_only: bool = False) -> ObstacleSet:
        """Every obstacle edge of ``world`` at time ``t`` [s] (only known ones if asked)."""
        segs = world.segments(t, known_only)
        solids = tuple(
            o.geometry(t)
            for o in world.obstacles
            if o.closed and (o.known or not known_only)
        )
        return cls(segs.starts, segs.ends, solids)

    @classmethod
    def from_polygons(cls, polygons: Iterable[Polygon]) -> ObstacleSet:
        """Solid polygons (with holes if any): their outline edges and their inside."""
        polys = tuple(polygons)
        starts: list[FloatArray] = []
        ends: list[FloatArray] = []
        for poly in polys:
            for ring in (poly.exterior, *poly.interiors):
                pts = np.asarray(ring.coords, dtype=np.float64)[:, :2]
                starts.append(pts[:-1])
                ends.append(pts[1:])
        if not starts:
            return cls(np.empty((0, 2)), np.empty((0, 2)), polys)
        return cls(np.concatenate(starts), np.concatenate(ends), polys)

    def merged(self, *others: ObstacleSet) -> ObstacleSet:
        """This set and ``others`` together."""
        sets = (self, *others)
        return ObstacleSet(
            np.concatenate([o.starts for o in sets]),
            np.concatenate([o.ends for o in sets]),
            tuple(p for o in sets for p in o.solids),
        )

    def grown(self, radius: float, quad_segs: int = 4) -> ObstacleSet:
        """The obstacles grown by ``radius`` [m]: solid polygons whose outline are the segments.

        Used for a point-reference metric (the Reeds–Shepp bubbles, §6.2: the bubble radius is
        measured from the reference point; digest §2.4 proposal). The arcs of the offset curve
        are approximated by polygons circumscribing them (radius / cos(π/(4·quad_segs))), so the
        grown set contains every point within ``radius`` of an obstacle.
        """
        if not (math.isfinite(radius) and radius >= 0.0):
            raise ValueError(f"growth radius must be finite and >= 0, got {radius!r}")
        if quad_segs < 1:
            raise ValueError(f"quad_segs must be >= 1, got {quad_segs}")
        if len(self) == 0 and not self.solids:
            return ObstacleSet.empty()
        geoms: list[BaseGeometry] = []
        for s, e in zip(self.starts, self.ends, strict=True):
            if np.array_equal(s, e):
                geoms.append(shapely.Point(s))
            else:
                geoms.append(LineString([s, e]))
        geoms.extend(self.solids)
        outer = radius / math.cos(math.pi / (4.0 * quad_segs)) if radius > 0.0 else 0.0
        if outer == 0.0:
            return self
        union = shapely.union_all([g.buffer(outer, quad_segs=quad_segs) for g in geoms])
        polys: list[Polygon]
        if isinstance(union, Polygon):
            polys = [union]
        elif isinstance(union, MultiPolygon):
            polys = list(union.geoms)
        else:
            polys = [g for g in getattr(union, "geoms", []) if isinstance(g, Polygon)]
        return ObstacleSet.from_polygons(polys)

    # -- queries ------------------------------------------------------------------------------

    def __len__(self) -> int:
        return int(self.starts.shape[0])

    def inside_solid(self, points: ArrayLike) -> BoolArray:
        """(N,) True where a point lies inside (or on) a solid obstacle."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if not self.solids:
            return np.zeros(pts.shape[0], dtype=bool)
        if self._solid_union[0] is None:
            union = shapely.union_all(list(self.solids))
            shapely.prepare(union)
            self._solid_union[0] = union
        return np.asarray(
            shapely.intersects_xy(self._solid_union[0], pts[:, 0], pts[:, 1]), dtype=bool
        )

    def near(self, centre: ArrayLike, distance: float) -> ObstacleSet:
        """The segments within ``distance`` of ``centre`` (bounding-box test), solids kept."""
        c = np.asarray(centre, dtype=np.float64).reshape(2)
        lo = np.minimum(self.starts, self.ends)
        hi = np.maximum(self.starts, self.ends)
        keep = np.all((lo <= c + distance) & (hi >= c - distance), axis=1)
        return ObstacleSet(self.starts[keep], self.ends[keep], self.solids)


# -- Euclidean distances ----------------------------------------------------------------------


def _point_segment_distances_xy(
    px: FloatArray, py: FloatArray, sx: FloatArray, sy: FloatArray, ex: FloatArray,
    ey: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Distances and closest points (x, y) from points to segments, coordinates in separate
    broadcast arrays: the arithmetic of the (..., 2) form in fewer, cheaper numpy calls."""
    vx = ex - sx
    vy = ey - sy
    ee = vx * vx + vy * vy
    lam = ((px - sx) * vx + (py - sy) * vy) / np.where(ee > 0.0, ee, 1.0)
    lam = np.clip(np.where(ee > 0.0, lam, 0.0), 0.0, 1.0)
    cx = sx + lam * vx
    cy = sy + lam * vy
    dx = px - cx
    dy = py - cy
    return np.sqrt(dx * dx + dy * dy), cx, cy


point_segment_distances_xy = _point_segment_distances_xy
"""Distances and closest points (x, y) from points to segments, each coordinate in its own
broadcast array (for callers that keep x and y apart; no stacking)."""


def point_segment_distances(
    points: FloatArray, starts: FloatArray, ends: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Distances (..., M) and closest points (..., M, 2) from points (..., 2) to M segments."""
    d, cx, cy = _point_segment_distances_xy(
        points[..., 0, None], points[..., 1, None], starts[..., 0], starts[..., 1],
        ends[..., 0], ends[..., 1],
    )
    return d, np.stack([cx, cy], axis=-1)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], dtype=np.float64)


def segments_intersect(
    a0: FloatArray, a1: FloatArray, b0: FloatArray, b1: FloatArray
) -> BoolArray:
    """Element-wise (broadcast) test: does segment a0a1 meet segment b0b1 (touching counts)."""
    da = a1 - a0
    db = b1 - b0
    d1 = _cross(db, a0 - b0)
    d2 = _cross(db, a1 - b0)
    d3 = _cross(da, b0 - a0)
    d4 = _cross(da, b1 - a0)
    proper = (d1 * d2 < 0.0) & (d3 * d4 < 0.0)

    def on(p: FloatArray, q0: FloatArray, q1: FloatArray, c: FloatArray) -> BoolArray:
        lo = np.minimum(q0, q1) - 1e-12
        hi = np.maximum(q0, q1) + 1e-12
        return (np.abs(c) <= 1e-12) & np.all((p >= lo) & (p <= hi), axis=-1)

    touch = on(a0, b0, b1, d1) | on(a1, b0, b1, d2) | on(b0, a0, a1, d3) | on(b1, a0, a1, d4)
    return np.asarray(proper | touch, dtype=bool)


def chords_blocked(points: ArrayLike, obstacles: ObstacleSet) -> BoolArray:
    """(N-1,) True where the straight chord between consecutive points meets an obstacle."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] < 2:
        return np.zeros(0, dtype=bool)
    if len(obstacles) == 0:
        out = np.zeros(pts.shape[0] - 1, dtype=bool)
    else:
        hit = segments_intersect(
            pts[:-1, None, :], pts[1:, None, :], obstacles.starts[None], obstacles.ends[None]
        )
        out = np.asarray(hit.any(axis=1), dtype=bool)
    if obstacles.solids:
        mid = 0.5 * (pts[:-1] + pts[1:])
        out = out | obstacles.inside_solid(mid)
    return out


@dataclass(frozen=True)
class Clearance:
    """Free distance of N configurations and its gradient (5.x, §5.2).

    Attributes:
        distance: (N,) shortest distance body–obstacles [m]; 0 when colliding; ``inf`` with
            no obstacle.
        gradient: (N, 3) ``J_xᵀ ∂d/∂x``: ∂d/∂(x, y) (a unit vector) and ∂d/∂θ [m/rad]. When
            colliding, the direction that leads out of the obstacle.
        colliding: (N,) the body touches or overlaps an obstacle.
        witness: (N, 2) closest obstacle point (NaN with no obstacle).
    """

    distance: FloatArray
    gradient: FloatArray
    colliding: BoolArray
    witness: FloatArray


class RobotShape(Protocol):
    """A robot body that knows its clearance to obstacles."""

    @property
    def enclosing_radius(self) -> float:
        """Radius of the smallest circle about the reference point containing the body [m]."""

    def clearance(self, configs: ArrayLike, obstacles: ObstacleSet) -> Clearance:
        """Clearance of the body at each configuration (N, 3)."""


def _no_obstacle(n: int) -> Clearance:
    return Clearance(
        distance=np.full(n, np.inf),
        gradient=np.zeros((n, 3)),
        colliding=np.zeros(n, dtype=bool),
        witness=np.full((n, 2), np.nan),
    )


def point_clearance(points: ArrayLike, obstacles: ObstacleSet) -> Clearance:
    """Signed-free distance of points: distance to the nearest segment, unit gradient away.

    Inside a solid the point is colliding and the gradient points to the nearest edge (out).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = pts.shape[0]
    if len(obstacles) == 0:
        return _no_obstacle(n)
    dist, closest = point_segment_distances(pts, obstacles.starts, obstacles.ends)
    best = np.argmin(dist, axis=1)
    rows = np.arange(n)
    d = dist[rows, best]
    witness = closest[rows, best]
    away = pts - witness
    norm = np.where(d > 0.0, d, 1.0)
    unit = away / norm[:, None]
    inside = obstacles.inside_solid(pts)
    unit = np.where(inside[:, None], -unit, unit)
    colliding = inside | (d <= 0.0)
    grad = np.zeros((n, 3))
    grad[:, :2] = unit
    return Clearance(np.where(colliding, 0.0, d), grad, colliding, witness)


@dataclass(frozen=True)
class DiscShape:
    """A circular robot of ``radius`` [m] centred on the reference point (§5.2 bitmap band)."""

    radius: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius >= 0.0):
            raise ValueError(f"disc radius must be finite and >= 0, got {self.radius!r}")

    @property
    def enclosing_radius(self) -> float:
        """The disc's radius [m]."""
        return self.radius

    def clearance(self, configs: ArrayLike, obstacles: ObstacleSet) -> Clearance:
        """Distance from the disc to the obstacles: centre distance minus the radius."""
        cfg = np.asarray(configs, dtype=np.float64)
        pts = cfg[..., :2].reshape(-1, 2)
        base = point_clearance(pts, obstacles)
        d = base.distance - self.radius
        colliding = base.colliding | (d <= 0.0)
        return Clearance(np.where(colliding, 0.0, d), base.gradient, colliding, base.witness)


PRUNE_MIN_SEGMENTS = 8
"""Below this many obstacle segments :meth:`PolygonShape.clearance` does not prune."""

REACH_MARGIN = 1e-3
"""Slack [m] on the body's reach (enclosing radius) when screening configurations for the
crossing and inside-body tests: far above their 1e-12 tolerances and the rounding."""


@dataclass(frozen=True)
class PolygonShape:
    """A polygonal body given in the robot frame (the profile's footprint), (F >= 3, 2)."""

    vertices: FloatArray
    _enclosing: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        v = np.array(self.vertices, dtype=np.float64).reshape(-1, 2)
        if v.shape[0] < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"a footprint needs >= 3 finite vertices, got {v.shape[0]}")
        object.__setattr__(self, "vertices", _readonly(v))
        # asked for twice per clearance call: computed once
        object.__setattr__(self, "_enclosing", float(np.max(np.hypot(v[:, 0], v[:, 1]))))

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> PolygonShape:
        """The footprint of a robot profile."""
        return cls(np.asarray(profile.footprint, dtype=np.float64))

    @property
    def enclosing_radius(self) -> float:
        """Distance from the reference point to the farthest vertex [m]."""
        return self._enclosing

    def world_vertices(self, configs: FloatArray) -> FloatArray:
        """Footprint vertices (N, F, 2) at each configuration."""
        c, s = np.cos(configs[:, 2]), np.sin(configs[:, 2])
        vx, vy = self.vertices[:, 0], self.vertices[:, 1]
        wx = configs[:, 0:1] + c[:, None] * vx - s[:, None] * vy
        wy = configs[:, 1:2] + s[:, None] * vx + c[:, None] * vy
        return np.stack([wx, wy], axis=-1)

    def _contains_body_frame(self, pts: FloatArray) -> BoolArray:
        """Crossing-number test of body-frame points (..., 2) against the footprint."""
        v0 = self.vertices
        v1 = np.roll(v0, -1, axis=0)
        px = pts[..., None, 0]
        py = pts[..., None, 1]
        crosses = (v0[:, 1] > py) != (v1[:, 1] > py)
        dy = v1[:, 1] - v0[:, 1]
        x_at = v0[:, 0] + (py - v0[:, 1]) * (v1[:, 0] - v0[:, 0]) / np.where(dy != 0, dy, 1.0)
        return np.asarray(np.sum(crosses & (px < x_at), axis=-1) % 2 == 1, dtype=bool)

    def _candidate_segments(self, cfg: FloatArray, obstacles: ObstacleSet
                            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """The segments that can hold each configuration's nearest obstacle, as coordinate
        arrays sx, sy, ex, ey: (1, M) for all of them, or (N, K) per configuration when that
        prunes; and each configuration's distance (N,) to its nearest segment.

        The body lies within ``r`` (its enclosing radius) of the reference point c, so for a
        segment at distance d_c from c the body's distance is within [d_c − r, d_c + r]: a
        segment whose d_c − r exceeds the smallest d_c + r cannot be the nearest, nor touch
        the body. The K kept per configuration are its K nearest by d_c, K the largest count.
        """
        s, e = obstacles.starts, obstacles.ends
        sx, sy, ex, ey = s[None, :, 0], s[None, :, 1], e[None, :, 0], e[None, :, 1]
        m = s.shape[0]
        dc = _point_segment_distances_xy(cfg[:, 0:1], cfg[:, 1:2], sx, sy, ex, ey)[0]  # (N, M)
        dmin = dc.min(axis=1)
        if m <= PRUNE_MIN_SEGMENTS:
            return sx, sy, ex, ey, dmin
        bound = dmin[:, None] + 2.0 * self.enclosing_radius
        k = int(np.max(np.sum(dc <= bound, axis=1)))
        if k >= m:
            return sx, sy, ex, ey, dmin
        # in their original order, so that a tie between two nearest segments (a robot
        # midway between walls) goes to the same one as without pruning
        nearest = np.sort(np.argpartition(dc, k - 1, axis=1)[:, :k], axis=1)  # (N, K)
        return sx[0, nearest], sy[0, nearest], ex[0, nearest], ey[0, nearest], dmin

    def clearance(self, configs: ArrayLike, obstacles: ObstacleSet) -> Clearance:
        """Distance footprint–segments for N configurations, vectorised over all pairs.

        d = min(vertex→segment, obstacle end→edge); zero when an edge crosses a segment, an
        obstacle point is inside the footprint, or a vertex is inside a solid. The gradient
        is ``J_xᵀ n`` with n the unit vector from the obstacle witness to the body witness
        (§5.2, F_ext = −k_p J_xᵀ (d − d_0) ∂d/∂x).

        x and y are kept in separate arrays (same operations, same rounding as the (..., 2)
        form, far fewer numpy calls on small arrays); the crossing and inside-body tests run
        only on the configurations that have a segment within reach of the body.
        """
        cfg = as_configurations(configs)
        n = cfg.shape[0]
        if len(obstacles) == 0:
            return _no_obstacle(n)
        body = self.world_vertices(cfg)  # (N, F, 2)
        f = body.shape[1]
        bx, by = body[..., 0], body[..., 1]
        sx, sy, ex, ey, dmin = self._candidate_segments(cfg, obstacles)  # (1 or N, M) each
        m = sx.shape[1]
        # body vertices to obstacle segments: (N, F, M)
        d1, c1x, c1y = _point_segment_distances_xy(
            bx[:, :, None], by[:, :, None], sx[:, None], sy[:, None], ex[:, None], ey[:, None]
        )
        # obstacle end points to body edges: (N, 2M, F)
        ox = np.concatenate([sx, ex], axis=1)[:, :, None]  # (1 or N, 2M, 1)
        oy = np.concatenate([sy, ey], axis=1)[:, :, None]
        nxt = np.arange(1, f + 1) % f
        evx = bx[:, nxt] - bx  # (N, F)
        evy = by[:, nxt] - by
        ee = evx * evx + evy * evy
        lam = np.clip(((ox - bx[:, None]) * evx[:, None] + (oy - by[:, None]) * evy[:, None])
                      / np.where(ee > 0, ee, 1.0)[:, None], 0.0, 1.0)
        foot_x = bx[:, None] + lam * evx[:, None]
        foot_y = by[:, None] + lam * evy[:, None]
        d2 = np.sqrt((ox - foot_x) ** 2 + (oy - foot_y) ** 2)
        # collisions: crossing edges, obstacle points inside the body, body inside a solid;
        # the first two need a segment within r of the reference point (the body's reach)
        colliding: BoolArray = np.asarray(
            obstacles.inside_solid(body.reshape(-1, 2)).reshape(n, f).any(axis=1), dtype=bool
        )
        reach = np.flatnonzero(dmin <= self.enclosing_radius + REACH_MARGIN)
        if reach.size:
            rs = reach if sx.shape[0] == n else np.zeros(reach.size, dtype=np.intp)
            s = np.stack([sx[rs], sy[rs]], axis=-1)  # (R, M, 2)
            e = np.stack([ex[rs], ey[rs]], axis=-1)
            edge_a = body[reach]
            edge_b = edge_a[:, nxt]
            crossing = segments_intersect(
                edge_a[:, :, None, :], edge_b[:, :, None, :], s[:, None], e[:, None]
            ).any(axis=(1, 2))
            ends = np.concatenate([s, e], axis=1)  # (R, 2M, 2)
            c_r = cfg[reach]
            cos_t, sin_t = np.cos(c_r[:, 2]), np.sin(c_r[:, 2])
            dx = ends[:, :, 0] - c_r[:, 0:1]
            dy = ends[:, :, 1] - c_r[:, 1:2]
            local = np.stack(
                [cos_t[:, None] * dx + sin_t[:, None] * dy,
                 -sin_t[:, None] * dx + cos_t[:, None] * dy],
                axis=-1,
            )
            inside_body = self._contains_body_frame(local).any(axis=1)
            colliding[reach] |= crossing | inside_body
        # witnesses
        flat1 = d1.reshape(n, -1)
        flat2 = d2.reshape(n, -1)
        i1 = np.argmin(flat1, axis=1)
        i2 = np.argmin(flat2, axis=1)
        rows = np.arange(n)
        best1 = flat1[rows, i1]
        best2 = flat2[rows, i2]
        use1 = best1 <= best2
        v_idx, s_idx = np.unravel_index(i1, (f, m))
        p_idx, e_idx = np.unravel_index(i2, (2 * m, f))
        o_rows = rows if ox.shape[0] == n else 0
        body_wx = np.where(use1, bx[rows, v_idx], foot_x[rows, p_idx, e_idx])
        body_wy = np.where(use1, by[rows, v_idx], foot_y[rows, p_idx, e_idx])
        obst_w = np.empty((n, 2))
        obst_w[:, 0] = np.where(use1, c1x[rows, v_idx, s_idx], ox[o_rows, p_idx, 0])
        obst_w[:, 1] = np.where(use1, c1y[rows, v_idx, s_idx], oy[o_rows, p_idx, 0])
        dist = np.where(use1, best1, best2)
        norm = np.where(dist > 0.0, dist, 1.0)
        unit_x = (body_wx - obst_w[:, 0]) / norm
        unit_y = (body_wy - obst_w[:, 1]) / norm
        grad = np.empty((n, 3))
        grad[:, 0] = unit_x
        grad[:, 1] = unit_y
        grad[:, 2] = unit_x * -(body_wy - cfg[:, 1]) + unit_y * (body_wx - cfg[:, 0])
        if np.any(colliding):
            # inside: leave along the reference point's way out
            ref = point_clearance(cfg[colliding, :2], obstacles)
            grad[colliding] = ref.gradient
        return Clearance(np.where(colliding, 0.0, dist), grad, colliding, obst_w)


def shape_for_profile(profile: RobotProfile) -> PolygonShape:
    """The footprint of ``profile`` as a :class:`PolygonShape`."""
    return PolygonShape.from_profile(profile)


def obstacles_from_points_and_segments(
    segments: Optional[SegmentSet] = None, points: Optional[ArrayLike] = None,
    extra: Sequence[ObstacleSet] = (),
) -> ObstacleSet:
    """One obstacle set from sensor segments, echo points and other sets."""
    sets: list[ObstacleSet] = list(extra)
    if segments is not None:
        sets.append(ObstacleSet.from_segment_set(segments))
    if points is not None:
        sets.append(ObstacleSet.from_points(points))
    if not sets:
        return ObstacleSet.empty()
    return sets[0].merged(*sets[1:]) if len(sets) > 1 else sets[0]


__all__ = [
    "Clearance",
    "DiscShape",
    "ObstacleSet",
    "PolygonShape",
    "RobotShape",
    "chords_blocked",
    "obstacles_from_points_and_segments",
    "point_clearance",
    "point_segment_distances",
    "point_segment_distances_xy",
    "segments_intersect",
    "shape_for_profile",
]
