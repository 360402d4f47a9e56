"""Vectorised ray casting against segment sets (laser beams, sonar cone rays, US_VIR).

A ray from origin p along the unit direction d meets the segment a + s·e (s ∈ [0, 1]) where
p + t·d = a + s·e, i.e. with w = a − p and the scalar cross product u × v = u_x v_y − u_y v_x
[K ch. 2.3.1]::

    t = (w × e) / (d × e)        range along the ray, kept if 0 ≤ t ≤ max_range
    s = (w × d) / (d × e)        position along the segment, kept if 0 ≤ s ≤ 1

The caster keeps, per ray, the smallest t. :func:`cast` runs a compiled kernel
(:mod:`hilare.models.range_kernels`: the same per-pair expressions in scalar loops, one call
instead of ~40 numpy calls); :func:`cast_numpy` is its numpy reference, described here (the
kernel prunes the same way, and always pairs from 48 rays on). It first drops zero-length
segments and those whose bounding box misses the bounding box of every ray's reach (origin to
origin + max_range·d). Then:

* each ray is paired only with the segments whose angular interval, seen from the centre of
  the ray origins and widened by the angle the origins' spread subtends at the segment,
  contains the ray's direction (a sorted search over the ray angles); for a laser scan the
  spread is zero, for a sonar ring it is the ring's radius. Only those pairs are evaluated;
* when that pairing does not prune much (origins spread over an area comparable to the
  distances), every ray is evaluated against every remaining segment by broadcasting, in
  blocks of rays that fit the CPU cache, the denominators and numerators coming from
  (N, 2) @ (2, M) products.

Conventions:
    * A ray that starts on a segment hits it at range 0.
    * A ray collinear with a segment hits it at the nearest overlapping point, with a grazing
      incidence π/2; other rays parallel to a segment never hit it.
    * ``incidence`` is the angle between the ray and the segment's normal: 0 head-on, π/2
      grazing, always in [0, π/2].
    * No hit within ``max_range`` gives ``+inf`` and segment ``-1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import TWO_PI, FloatArray
from hilare.models.range_kernels import (  # the tolerances are shared with the kernel
    ANGLE_EPS,
    COLLINEAR_EPS,
    EX,
    EY,
    PAR_THR,
    S_EPS,
    SX,
    SY,
    T_EPS,
    TABLE_COLUMNS,
    TX,
    TY,
    cast_ray_ranges,
    cast_rays,
)
from hilare.models.world import SegmentSet

IntArray = NDArray[np.int64]

PARALLEL_EPS = 1e-10
"""|sin| of the ray-segment angle below which they are treated as parallel."""
BLOCK_ELEMENTS = 16384
"""Ray × segment pairs evaluated at once by broadcasting (a block stays in the L2 cache)."""
FAN_MAX_FILL = 0.5
"""The pair list is used unless it holds more than this share of all rays × segments."""
PAIRING_MIN = 4096
"""Below this many rays × segments, broadcasting everything is cheaper than pairing."""


@dataclass(frozen=True, eq=False)
class RayHits:
    """What N rays hit.

    Attributes:
        ranges: (N,) distance to the first hit [m], ``+inf`` when none within range.
        segment: (N,) index of the segment hit in the cast :class:`SegmentSet`, -1 when none.
        incidence: (N,) angle between the ray and the segment normal [rad], in [0, π/2];
            NaN when nothing is hit.
        origins: (N, 2) ray origins.
        angles: (N,) ray directions [rad].
    """

    ranges: FloatArray
    segment: IntArray
    incidence: FloatArray
    origins: FloatArray
    angles: FloatArray

    @property
    def hit(self) -> NDArray[np.bool_]:
        """(N,) True where a segment was hit."""
        return self.segment >= 0

    def points(self) -> FloatArray:
        """(N, 2) hit points; NaN rows where nothing was hit."""
        r = np.where(self.hit, self.ranges, np.nan)
        return self.origins + r[:, None] * np.stack([np.cos(self.angles), np.sin(self.angles)], 1)


@dataclass(frozen=True, eq=False)
class _Prepared:
    """Per-segment arrays the caster needs, component-major (2, M), cached on frozen sets."""

    start: FloatArray
    e: FloatArray
    lo: FloatArray
    hi: FloatArray
    nonzero: NDArray[np.bool_]


def _prepare(segments: SegmentSet) -> _Prepared:
    s = np.ascontiguousarray(segments.starts.T)
    t = np.ascontiguousarray(segments.ends.T)
    e = t - s
    nonzero = (e[0] != 0.0) | (e[1] != 0.0)
    return _Prepared(start=s, e=e, lo=np.minimum(s, t), hi=np.maximum(s, t), nonzero=nonzero)


def cast(
    origins: ArrayLike,
    angles: ArrayLike,
    segments: SegmentSet,
    max_range: float,
) -> RayHits:
    """Cast N rays against ``segments``; the first hit of each within ``max_range``.

    Runs the compiled kernel :func:`hilare.models.range_kernels.cast_rays`;
    :func:`cast_numpy` is its numpy reference.

    Args:
        origins: (2,) one origin shared by every ray, or (N, 2) one per ray [m].
        angles: (N,) ray directions in the segments' frame [rad].
        segments: the obstacles.
        max_range: farthest range considered [m], > 0 (``math.inf`` allowed).

    Returns:
        The :class:`RayHits` of the N rays.

    Raises:
        ValueError: mismatched shapes, non-finite origins or angles, max_range <= 0.
    """
    org, ang = _rays(origins, angles, max_range)
    ranges, seg, incidence, rows = cast_rays(org, ang, _table(segments), float(max_range))
    return RayHits(ranges, seg, incidence, rows, ang)


def cast_ranges(
    origins: ArrayLike,
    angles: ArrayLike,
    segments: SegmentSet,
    max_range: float,
) -> FloatArray:
    """``cast(origins, angles, segments, max_range).ranges``, without the rest of the hits.

    Raises:
        ValueError: as :func:`cast`.
    """
    org, ang = _rays(origins, angles, max_range)
    return cast_ray_ranges(org, ang, _table(segments), float(max_range))


def _rays(origins: ArrayLike, angles: ArrayLike, max_range: float
          ) -> tuple[FloatArray, FloatArray]:
    """The origins (K, 2), K = 1 or N, and angles (N,) of :func:`cast`, float64 C-contiguous;
    shapes and max_range checked (finiteness is, by the kernel)."""
    ang = np.ascontiguousarray(angles, dtype=np.float64).reshape(-1)
    n = ang.shape[0]
    org = np.ascontiguousarray(origins, dtype=np.float64)
    if org.shape == (2,):
        org = org.reshape(1, 2)
    elif org.shape != (n, 2):
        raise ValueError(f"origins must be (2,) or ({n}, 2) for {n} angles, got {org.shape}")
    # (non-finite origins or angles are reported first, by the kernel)
    if not max_range > 0.0 and np.isfinite(org).all() and np.isfinite(ang).all():
        raise ValueError(f"max_range must be > 0, got {max_range!r}")
    return org, ang


def _table(segments: SegmentSet) -> FloatArray:
    """The kernel's segment table, cached on frozen sets."""
    table: FloatArray = segments.cached("raycast_table", lambda: _kernel_table(segments))
    return table


def _kernel_table(segments: SegmentSet) -> FloatArray:
    """The (M, 7) segment table of :func:`~hilare.models.range_kernels.cast_rays`."""
    table = np.empty((len(segments), TABLE_COLUMNS))
    table[:, SX:SY + 1] = segments.starts
    table[:, TX:TY + 1] = segments.ends
    np.subtract(segments.ends, segments.starts, out=table[:, EX:EY + 1])
    table[:, PAR_THR] = PARALLEL_EPS * np.hypot(table[:, EX], table[:, EY])
    return table


def cast_numpy(
    origins: ArrayLike,
    angles: ArrayLike,
    segments: SegmentSet,
    max_range: float,
) -> RayHits:
    """:func:`cast` in numpy, the reference of the compiled kernel: the same arguments,
    results and errors."""
    ang = np.asarray(angles, dtype=np.float64).reshape(-1)
    n = ang.shape[0]
    org = np.asarray(origins, dtype=np.float64)
    single = org.shape == (2,)
    if not single and org.shape != (n, 2):
        raise ValueError(f"origins must be (2,) or ({n}, 2) for {n} angles, got {org.shape}")
    if not (np.isfinite(org).all() and np.isfinite(ang).all()):
        raise ValueError("ray origins and angles must be finite")
    if not max_range > 0.0:
        raise ValueError(f"max_range must be > 0, got {max_range!r}")

    ranges = np.full(n, np.inf)
    seg_out = np.full(n, -1, dtype=np.int64)
    incidence = np.full(n, np.nan)
    org_rows = np.array(np.broadcast_to(org, (n, 2))) if single else org.copy()
    result = RayHits(ranges, seg_out, incidence, org_rows, ang)
    if n == 0 or len(segments) == 0:
        return result

    # component-major layouts: every x or y row below is contiguous
    dirs = np.empty((2, n))
    np.cos(ang, out=dirs[0])
    np.sin(ang, out=dirs[1])
    org_t = org.reshape(2, 1) if single else np.ascontiguousarray(org.T)
    prep: _Prepared = segments.cached("raycast", lambda: _prepare(segments))
    keep = prep.nonzero  # zero-length segments are ignored
    if math.isfinite(max_range):
        tips = org_t + max_range * dirs
        lo = np.minimum(org_t.min(axis=1), tips.min(axis=1))
        hi = np.maximum(org_t.max(axis=1), tips.max(axis=1))
        keep = keep & (prep.lo[0] <= hi[0]) & (prep.lo[1] <= hi[1])
        keep &= (prep.hi[0] >= lo[0]) & (prep.hi[1] >= lo[1])
    idx = np.flatnonzero(keep)
    if idx.size == 0:
        return result
    rel: Optional[FloatArray]
    if single:
        ref, spread, rel = org.reshape(2, 1), 0.0, None
    else:
        ref = 0.5 * (org_t.min(axis=1) + org_t.max(axis=1)).reshape(2, 1)
        rel = org_t - ref
        spread = float(np.sqrt((rel[0] * rel[0] + rel[1] * rel[1]).max()))
    if idx.size == len(segments):
        a = prep.start - ref
        e = prep.e
    else:
        a = prep.start.take(idx, axis=1) - ref
        e = prep.e.take(idx, axis=1)

    best = np.full(n, -1, dtype=np.int64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        pairs = _angular_pairs(ang, a, e, spread) if n * idx.size > PAIRING_MIN else None
        if pairs is not None:
            _cast_pairs(pairs[0], pairs[1], dirs, rel, a, e, max_range, ranges, best)
        else:
            _cast_dense(dirs, rel, a, e, max_range, ranges, best)

    rows = np.flatnonzero(best >= 0)
    np.maximum(ranges, 0.0, out=ranges)
    seg_local = best.take(rows)
    seg_out[rows] = idx.take(seg_local)
    dh = dirs.take(rows, axis=1)
    eh = e.take(seg_local, axis=1)
    dot = np.abs(dh[0] * eh[0] + dh[1] * eh[1])
    crs = np.abs(dh[0] * eh[1] - dh[1] * eh[0])
    incidence[rows] = np.arctan2(dot, crs)
    return result


def _angular_pairs(
    angles: FloatArray, a: FloatArray, e: FloatArray, spread: float
) -> Optional[tuple[IntArray, IntArray]]:
    """(ray, segment) pairs worth testing, for rays leaving within ``spread`` of (0, 0).

    Seen from the origin, a segment farther than ``spread`` covers an angular interval; a ray
    leaving from a point within ``spread`` of the origin can only hit it if the ray's angle lies
    in that interval widened by asin(spread / distance) (and by :data:`ANGLE_EPS`). Segments
    within ``spread`` pair with every ray. The rays are sorted by angle once and each segment's
    rays are found by binary search. None when the pairs would not be much fewer than all
    rays × segments (broadcasting is then faster). ``a`` and ``e`` are (2, M).
    """
    n, m = angles.shape[0], a.shape[1]
    ax, ay = a[0], a[1]
    ex, ey = e[0], e[1]
    # distance from the origin to each segment (the nearest point a + s·e, s clipped to [0, 1])
    s = np.clip(-(ax * ex + ay * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    dist = np.hypot(ax + s * ex, ay + s * ey)
    through = dist <= spread + COLLINEAR_EPS
    wrapped = np.mod(angles + math.pi, TWO_PI) - math.pi
    order = np.argsort(wrapped, kind="stable")
    srt = wrapped.take(order)
    ext = np.concatenate([srt, srt + TWO_PI])
    phi_a = np.arctan2(ay, ax)
    phi_b = np.arctan2(ay + ey, ax + ex)
    width = np.mod(phi_b - phi_a + math.pi, TWO_PI) - math.pi
    if spread > 0.0:
        margin = np.arcsin(np.minimum(spread / np.maximum(dist, spread), 1.0)) + ANGLE_EPS
    else:
        margin = np.full(m, ANGLE_EPS)
    lo = np.where(width < 0.0, phi_b, phi_a) - margin
    lo = np.mod(lo + math.pi, TWO_PI) - math.pi
    first = np.searchsorted(ext, lo, side="left")
    last = np.searchsorted(ext, lo + (np.abs(width) + 2.0 * margin), side="right")
    count = np.minimum(last - first, n)
    if through.any():
        first[through] = 0
        count[through] = n
    total = int(count.sum())
    if total > FAN_MAX_FILL * n * m:
        return None
    seg = np.repeat(np.arange(m, dtype=np.int64), count)
    pos = np.arange(total, dtype=np.int64)
    pos += np.repeat(first - (np.cumsum(count) - count), count)
    pos %= n
    return order.take(pos), seg


def _cast_pairs(
    ray: IntArray,
    seg: IntArray,
    dirs: FloatArray,
    rel: Optional[FloatArray],
    a: FloatArray,
    e: FloatArray,
    max_range: float,
    ranges: FloatArray,
    best: IntArray,
) -> None:
    """Evaluate listed (ray, segment) pairs; fill ranges and best.

    Arrays are (2, ·); ``rel`` holds the ray origins relative to the reference point of ``a``
    (None: all at it).
    """
    if ray.size == 0:
        return
    d = dirs.take(ray, axis=1)
    w = a.take(seg, axis=1)
    if rel is not None:
        w -= rel.take(ray, axis=1)
    ev = e.take(seg, axis=1)
    dx, dy, wx, wy, ex, ey = d[0], d[1], w[0], w[1], ev[0], ev[1]
    den = dx * ey - dy * ex
    parallel = np.abs(den) <= PARALLEL_EPS * np.hypot(ex, ey)
    t = (wx * ey - wy * ex) / den
    s = (wx * dy - wy * dx) / den
    good = (s >= -S_EPS) & (s <= 1.0 + S_EPS) & (t >= -T_EPS) & (t <= max_range)
    good &= ~parallel
    if parallel.any():
        par = np.flatnonzero(parallel)
        t[par] = _collinear_range(
            d.take(par, axis=1), w.take(par, axis=1), ev.take(par, axis=1), max_range
        )
        good[par] = np.isfinite(t[par])
    keep = np.flatnonzero(good)
    ray, seg, t = ray.take(keep), seg.take(keep), t.take(keep)
    np.minimum.at(ranges, ray, t)
    win = np.flatnonzero(t == ranges.take(ray))[::-1]
    # reversed, so that the first listed of equally near segments is the one kept
    best[ray.take(win)] = seg.take(win)


def _cast_dense(
    dirs: FloatArray,
    rel: Optional[FloatArray],
    a: FloatArray,
    e: FloatArray,
    max_range: float,
    ranges: FloatArray,
    best: IntArray,
) -> None:
    """Evaluate every ray against every segment, block by block; fill ranges and best.

    Arrays are (2, ·); ``rel`` holds the ray origins relative to the reference point of ``a``
    (None: all at it).
    """
    n, m = dirs.shape[1], a.shape[1]
    ex, ey, ax, ay = e[0], e[1], a[0], a[1]
    e_mat = np.empty((2, m))  # d @ e_mat = d × e
    e_mat[0], e_mat[1] = ey, -ex
    a_mat = np.empty((2, m))  # d @ a_mat = a × d
    a_mat[0], a_mat[1] = -ay, ax
    cross_ae = ax * ey - ay * ex
    par_thr = PARALLEL_EPS * np.hypot(ex, ey)
    d_rows = dirs.T
    rel_rows = None if rel is None else rel.T
    cross_pd = None if rel is None else rel[0] * dirs[1] - rel[1] * dirs[0]
    block = max(8, BLOCK_ELEMENTS // m)
    for i0 in range(0, n, block):
        i1 = min(n, i0 + block)
        d = d_rows[i0:i1]
        den = d @ e_mat
        num_s = d @ a_mat
        if rel_rows is None or cross_pd is None:
            num_t = cross_ae
        else:
            num_t = cross_ae - rel_rows[i0:i1] @ e_mat
            num_s -= cross_pd[i0:i1, None]
        bad = np.abs(den) <= par_thr
        parallel_any = bool(bad.any())
        inv = np.divide(1.0, den, out=den)
        t = num_t * inv
        np.multiply(num_s, inv, out=num_s)
        bad |= num_s < -S_EPS
        bad |= num_s > 1.0 + S_EPS
        bad |= t < -T_EPS
        bad |= t > max_range  # NaNs only arise where den == 0, already marked parallel
        np.putmask(t, bad, np.inf)
        if parallel_any:
            rows, cols = np.nonzero(np.abs(d @ e_mat) <= par_thr)
            w = a.take(cols, axis=1)
            if rel is not None:
                w -= rel.take(i0 + rows, axis=1)
            t[rows, cols] = _collinear_range(
                dirs.take(i0 + rows, axis=1), w, e.take(cols, axis=1), max_range
            )
        j = np.argmin(t, axis=1)
        r = t[np.arange(i1 - i0), j]
        ranges[i0:i1] = r
        best[i0:i1] = np.where(r < np.inf, j, -1)


def _collinear_range(d: FloatArray, w: FloatArray, e: FloatArray, max_range: float) -> FloatArray:
    """Range along rays d parallel to segments w + s·e (origin at 0) to their nearest point.

    Arrays are (2, K). +inf unless the segment lies on the ray's line, in front of the origin
    and within range.
    """
    offset = w[0] * d[1] - w[1] * d[0]  # distance of the segment from the line
    t0 = w[0] * d[0] + w[1] * d[1]
    t1 = t0 + e[0] * d[0] + e[1] * d[1]
    near = np.maximum(np.minimum(t0, t1), 0.0)
    ok = (np.abs(offset) <= COLLINEAR_EPS) & (np.maximum(t0, t1) >= -T_EPS) & (near <= max_range)
    return np.where(ok, near, np.inf)
