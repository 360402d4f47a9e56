"""US_VIR bitmap mode: the segment model rasterised once, virtual rays marched in the grid.

[K §2.3.1, Figs. 2.7-2.8]: casting ``m`` rays against ``n`` model segments costs ``m × n``, so
the cycle time grows with the model. "Before execution, the model is projected in a global map
represented by a bitmap, the position of the robot is updated in this map and the virtual
measures are dynamically calculated in this map": with ``m`` fixed by the acquisition
parameters and each ray's march bounded by ``max_range``, the cycle time no longer depends on
the model. The price is accuracy: "the quality of these measures depends on the sampling of the
bitmap", which the real/virtual matching tolerances must absorb. Virtual obstacles (e.g.
corridors around the trajectory [K p. 40]) are extra segments written into the same grid.

Implementation:

* **Rasterisation** (:meth:`Raster.from_segments`, :meth:`Raster.add_segments`): a supercover
  of every segment, i.e. every cell the segment touches. Each segment is sampled densely (step
  0.9 cell, all segments at once); where two consecutive samples fall in diagonal cells, the
  cell the segment crosses in between is marked too, so a segment's cells form a 4-connected
  chain that no ray can slip through. Besides the occupancy, each cell keeps the labels of up to
  :data:`LABEL_LAYERS` segments touching it (our addition, see below).
* **Ray marching** (:meth:`Raster.cast`): all rays advance together in fixed steps of 0.9 cell,
  clamped to their stretch inside the grid, in blocks of :data:`CAST_BLOCK_STEPS` steps
  (growing); rays that have hit or left the grid leave the active set.
  Diagonal transitions are checked as in the rasterisation, so every cell a ray crosses is
  visited (the same cells as an exact grid traversal).
* **Range in the hit cell**. ``refine=False`` is the plain bitmap of [K]: the first occupied cell
  is the hit and the range is the middle of the ray's passage through it. That is off by up to
  half a cell at normal incidence, more at grazing incidence, and obstacles grow by up to a cell
  (a ray clipping the cell of a box corner stops there). ``refine=True`` (default) intersects the
  ray with the few segments labelled in the cell: the cell is a hit only if the ray meets one of
  them inside it, and the range is then exact. Cells touched by more than ``LABEL_LAYERS``
  segments, or marked without labels, fall back to the plain rule. Either way a cast costs
  ``O(N · max_range / step)`` array work plus at most ``LABEL_LAYERS`` intersections per
  occupied cell visited: independent of the number of segments in the model, as [K] requires.

Grid cells are ``[iy, ix]`` with cell ``(0, 0)`` at ``origin`` (its lower-left corner), x to
the right and y up, in the world (``map``) frame.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import as_points

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

DEFAULT_RESOLUTION = 0.05
"""Default cell size [m]. Proposal (``seed-part1-avoid.md`` §8: a 2-5 cm bitmap cell)."""

DEFAULT_MARGIN = 0.5
"""Free border added around the segments' bounding box when no bounds are given [m]. Proposal:
room for sensors standing just outside the model (rays outside the grid see nothing anyway)."""

SAMPLE_STEP_FRACTION = 0.9
"""Sampling step of segments and rays, as a fraction of the cell size. Must stay below 1 for the
diagonal-transition test to be exact (each step then moves at most one cell per axis, and the
one cell crossed in between is found); 0.9 leaves margin for rounding and halves the work of a
half-cell step."""

CAST_BLOCK_STEPS = 32
"""Ray-march steps of the first block evaluated together before finished rays are dropped."""

CAST_BLOCK_GROWTH = 2
"""Integer growth factor of the block from one block to the next: fewer rays are left after
the first blocks, so longer blocks cost little extra work and save numpy call overhead."""

CAST_BLOCK_MAX_STEPS = 128
"""Cap on the block length [steps]. The three block constants were tuned on 361-ray room scans
with 5 cm cells (32/2/128: 1.6 ms, against 1.9 ms for 16/2/128 or fixed blocks of 24)."""

LABEL_LAYERS = 4
"""Segment labels kept per cell for ``refine=True``. Two cover walls meeting at a corner; four
leave room for small features; more segments in one cell make that cell a plain bitmap cell."""

_TIE = 1e-9
"""Length tolerance [m]: a path through a cell corner, a hit on a cell's boundary."""


def _crossed_first(
    x0: FloatArray,
    y0: FloatArray,
    dx: FloatArray,
    dy: FloatArray,
    ix0: IntArray,
    iy0: IntArray,
    sx: IntArray,
    sy: IntArray,
    grid_origin: FloatArray,
    resolution: float,
) -> tuple[BoolArray, BoolArray]:
    """Which cell a path crosses on a diagonal step between two samples.

    The path goes from ``(x0, y0)`` in cell ``(ix0, iy0)`` along ``(dx, dy)`` (both non-zero)
    into the diagonal cell ``(ix0 + sx, iy0 + sy)``. It meets the x boundary first when
    ``t_x < t_y`` and then passes through ``(ix0 + sx, iy0)``; otherwise through
    ``(ix0, iy0 + sy)``; through both (a corner) when ``t_x = t_y``.

    Returns:
        Masks ``via_x`` (cell ``(ix0 + sx, iy0)`` crossed) and ``via_y`` (``(ix0, iy0 + sy)``).
    """
    bx = grid_origin[0] + resolution * (ix0 + (sx > 0))
    by = grid_origin[1] + resolution * (iy0 + (sy > 0))
    # t_x <= t_y  <=>  (bx - x0)/dx <= (by - y0)/dy, multiplied through by |dx|·|dy| > 0.
    lhs = (bx - x0) * np.abs(dy) * np.sign(dx)
    rhs = (by - y0) * np.abs(dx) * np.sign(dy)
    tie = _TIE * (np.abs(dx) + np.abs(dy))
    return np.asarray(lhs <= rhs + tie), np.asarray(rhs <= lhs + tie)


def _slabs(
    ox: FloatArray,
    oy: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    x_lo: float | FloatArray,
    x_hi: float | FloatArray,
    y_lo: float | FloatArray,
    y_hi: float | FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Distances at which rays enter and leave boxes ``[x_lo, x_hi] × [y_lo, y_hi]`` (slabs).

    Unclamped: the entry is negative for a ray starting inside, and ``leave < enter`` for a
    ray that misses the box. A ray parallel to an axis is inside that slab or misses it.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        ax, bx = (x_lo - ox) / ux, (x_hi - ox) / ux
        ay, by = (y_lo - oy) / uy, (y_hi - oy) / uy
    in_x = (ox >= x_lo) & (ox <= x_hi)
    in_y = (oy >= y_lo) & (oy <= y_hi)
    enter_x = np.where(ux == 0.0, np.where(in_x, -np.inf, np.inf), np.minimum(ax, bx))
    leave_x = np.where(ux == 0.0, np.where(in_x, np.inf, -np.inf), np.maximum(ax, bx))
    enter_y = np.where(uy == 0.0, np.where(in_y, -np.inf, np.inf), np.minimum(ay, by))
    leave_y = np.where(uy == 0.0, np.where(in_y, np.inf, -np.inf), np.maximum(ay, by))
    enter = np.maximum(enter_x, enter_y)
    leave = np.minimum(leave_x, leave_y)
    return np.asarray(enter, dtype=np.float64), np.asarray(leave, dtype=np.float64)


def _ray_segment_hits(
    ox: FloatArray,
    oy: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    ax: FloatArray,
    ay: FloatArray,
    bx: FloatArray,
    by: FloatArray,
) -> FloatArray:
    """Distance along unit rays to segments ``a``–``b`` (broadcast), +inf when they miss.

    With ``v = b − a`` and ``w = a − o``: ``t = (w × v) / (u × v)`` along the ray,
    ``s = (w × u) / (u × v)`` along the segment, hit when ``t >= 0`` and ``s ∈ [0, 1]``
    [K §2.3.1, Fig. 2.6]. Parallel rays miss.
    """
    vx, vy = bx - ax, by - ay
    wx, wy = ax - ox, ay - oy
    den = ux * vy - uy * vx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * vy - wy * vx) / den
        s = (wx * uy - wy * ux) / den
    ok = (den != 0.0) & (t >= -_TIE) & (s >= -_TIE) & (s <= 1.0 + _TIE)
    return np.asarray(np.where(ok, np.maximum(t, 0.0), np.inf), dtype=np.float64)


class Raster:
    """An occupancy bitmap of a segment model, with vectorised ray marching [K §2.3.1].

    Attributes:
        origin: ``(2,)`` world position of the lower-left corner of cell ``(0, 0)`` [m].
        resolution: Cell size [m].
    """

    def __init__(self, occupied: ArrayLike, origin: ArrayLike, resolution: float) -> None:
        """Wrap an existing occupancy grid (its cells carry no segment labels).

        Args:
            occupied: ``(ny, nx)`` occupancy (anything convertible to bool).
            origin: ``(2,)`` world position of the lower-left corner of cell ``(0, 0)`` [m].
            resolution: Cell size [m], > 0.

        Raises:
            ValueError: a grid that is not 2-D and non-empty, a bad origin or resolution.
        """
        grid = np.array(occupied, dtype=bool)
        if grid.ndim != 2 or grid.size == 0:
            raise ValueError(f"occupied must be a non-empty 2-D grid, got shape {grid.shape}")
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise ValueError(f"resolution must be a finite positive length, got {resolution!r}")
        org = np.asarray(origin, dtype=np.float64)
        if org.shape != (2,) or not np.all(np.isfinite(org)):
            raise ValueError(f"origin must be 2 finite coordinates, got {origin!r}")
        # A free border of one cell: lookups clip indices into it instead of masking.
        self._padded = np.zeros((grid.shape[0] + 2, grid.shape[1] + 2), dtype=bool)
        self._padded[1:-1, 1:-1] = grid
        self.origin: FloatArray = org
        self.resolution = float(resolution)
        # Segment labels per cell (-1: none) and the number of segments touching each cell.
        self._labels = np.full((LABEL_LAYERS, grid.size), -1, dtype=np.int32)
        self._counts = np.zeros(grid.size, dtype=np.int32)
        self._starts = np.empty((0, 2))
        self._ends = np.empty((0, 2))

    # ----------------------------------------------------------------------------------------
    # Construction
    # ----------------------------------------------------------------------------------------

    @classmethod
    def from_segments(
        cls,
        starts: ArrayLike,
        ends: ArrayLike,
        resolution: float = DEFAULT_RESOLUTION,
        bounds: Optional[tuple[float, float, float, float]] = None,
        margin: float = DEFAULT_MARGIN,
    ) -> Raster:
        """Rasterise segments once into a new bitmap.

        Args:
            starts: ``(M, 2)`` segment start points in the world frame [m].
            ends: ``(M, 2)`` segment end points [m].
            resolution: Cell size [m].
            bounds: ``(x_min, y_min, x_max, y_max)`` of the grid [m]; by default the segments'
                bounding box grown by ``margin``. Parts of segments outside are dropped.
            margin: Free border around the bounding box when ``bounds`` is None [m].

        Raises:
            ValueError: mis-shaped or non-finite inputs, no segments and no bounds, or empty
                bounds.
        """
        s = as_points(what="starts", points=starts)
        e = as_points(what="ends", points=ends)
        if s.shape != e.shape:
            raise ValueError(f"starts and ends differ in shape: {s.shape} vs {e.shape}")
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise ValueError(f"resolution must be a finite positive length, got {resolution!r}")
        if bounds is None:
            if len(s) == 0:
                raise ValueError("bounds are required when there are no segments")
            if not (math.isfinite(margin) and margin >= 0.0):
                raise ValueError(f"margin must be a finite length >= 0, got {margin!r}")
            both = np.vstack((s, e))
            lo = both.min(axis=0) - margin
            hi = both.max(axis=0) + margin
        else:
            lo = np.array(bounds[:2], dtype=np.float64)
            hi = np.array(bounds[2:], dtype=np.float64)
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
                raise ValueError(f"bounds must be finite with min < max on both axes: {bounds}")
        # One cell more than the extent, so that a segment on the upper bound still falls inside.
        nx, ny = (np.floor((hi - lo) / resolution).astype(int) + 1).tolist()
        raster = cls(np.zeros((ny, nx), dtype=bool), lo, resolution)
        raster.add_segments(s, e)
        return raster

    def copy(self) -> Raster:
        """An independent copy (to add virtual obstacles without touching the original)."""
        other = Raster(self.occupied.copy(), self.origin.copy(), self.resolution)
        other._labels = self._labels.copy()
        other._counts = self._counts.copy()
        other._starts = self._starts.copy()
        other._ends = self._ends.copy()
        return other

    @property
    def occupied(self) -> BoolArray:
        """``(ny, nx)`` occupancy, ``occupied[iy, ix]`` (a writable view of the grid)."""
        return self._padded[1:-1, 1:-1]

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape ``(ny, nx)``."""
        ny, nx = self._padded.shape
        return int(ny) - 2, int(nx) - 2

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """World extent ``(x_min, y_min, x_max, y_max)`` of the grid [m]."""
        ny, nx = self.shape
        x0, y0 = self.origin.tolist()
        return x0, y0, x0 + nx * self.resolution, y0 + ny * self.resolution

    @property
    def n_segments(self) -> int:
        """Number of segments written into the grid so far."""
        return len(self._starts)

    def cell_of(self, points: ArrayLike) -> tuple[IntArray, IntArray]:
        """Cell indices ``(ix, iy)`` of world points ``(..., 2)`` (may lie outside the grid)."""
        p = np.asarray(points, dtype=np.float64)
        c = np.floor((p - self.origin) / self.resolution).astype(np.intp)
        return c[..., 0], c[..., 1]

    # ----------------------------------------------------------------------------------------
    # Rasterisation
    # ----------------------------------------------------------------------------------------

    def add_segments(self, starts: ArrayLike, ends: ArrayLike) -> None:
        """Mark every cell the segments touch (supercover); e.g. virtual obstacles [K p. 40].

        Args:
            starts: ``(M, 2)`` segment start points in the world frame [m].
            ends: ``(M, 2)`` segment end points [m].

        Raises:
            ValueError: mis-shaped or non-finite inputs.
        """
        s = as_points(what="starts", points=starts)
        e = as_points(what="ends", points=ends)
        if s.shape != e.shape:
            raise ValueError(f"starts and ends differ in shape: {s.shape} vs {e.shape}")
        if len(s) == 0:
            return
        ix, iy, seg = self._supercover(s, e)
        first_label = self.n_segments
        self._starts = np.vstack((self._starts, s))
        self._ends = np.vstack((self._ends, e))
        self._mark(ix, iy, seg + first_label)

    def _supercover(self, s: FloatArray, e: FloatArray) -> tuple[IntArray, IntArray, IntArray]:
        """Cells touched by the segments (with repeats) and the segment of each, all at once."""
        step = SAMPLE_STEP_FRACTION * self.resolution
        d = e - s
        length = np.hypot(d[:, 0], d[:, 1])
        n = np.maximum(np.ceil(length / step).astype(np.intp), 1) + 1  # samples, ends included
        seg = np.repeat(np.arange(len(s)), n)
        k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        t = k / (n - 1)[seg]
        p = s[seg] + t[:, None] * d[seg]
        ix, iy = self.cell_of(p)
        sx = ix[1:] - ix[:-1]
        sy = iy[1:] - iy[:-1]
        diag = np.flatnonzero((seg[1:] == seg[:-1]) & (sx != 0) & (sy != 0))
        via_x, via_y = _crossed_first(
            p[diag, 0],
            p[diag, 1],
            d[seg[diag], 0],
            d[seg[diag], 1],
            ix[diag],
            iy[diag],
            sx[diag],
            sy[diag],
            self.origin,
            self.resolution,
        )
        all_ix = np.concatenate((ix, (ix[diag] + sx[diag])[via_x], ix[diag][via_y]))
        all_iy = np.concatenate((iy, iy[diag][via_x], (iy[diag] + sy[diag])[via_y]))
        all_seg = np.concatenate((seg, seg[diag][via_x], seg[diag][via_y]))
        return all_ix, all_iy, all_seg

    def _mark(self, ix: IntArray, iy: IntArray, labels: IntArray) -> None:
        """Set the cells inside the grid and record up to ``LABEL_LAYERS`` labels per cell."""
        ny, nx = self.shape
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        self.occupied[iy[inside], ix[inside]] = True
        cell = iy[inside] * nx + ix[inside]
        # Distinct (cell, label) pairs, sorted by cell; rank of each label within its cell.
        keys = np.unique(cell.astype(np.int64) * (self.n_segments + 1) + labels[inside])
        cell_u = keys // (self.n_segments + 1)
        label_u = keys % (self.n_segments + 1)
        starts_of_runs = np.flatnonzero(np.r_[True, cell_u[1:] != cell_u[:-1]])
        run_len = np.diff(np.r_[starts_of_runs, len(cell_u)])
        rank = np.arange(len(cell_u)) - np.repeat(starts_of_runs, run_len)
        rank = rank + self._counts[cell_u]
        keep = rank < LABEL_LAYERS
        self._labels[rank[keep], cell_u[keep]] = label_u[keep]
        np.add.at(self._counts, cell_u, 1)

    # ----------------------------------------------------------------------------------------
    # Ray marching
    # ----------------------------------------------------------------------------------------

    def _lookup(self, ix: NDArray[np.integer], iy: NDArray[np.integer]) -> BoolArray:
        """Occupancy of cells ``(ix, iy)``, each index within ``[-1, n]`` (the free border)."""
        nx = self.shape[1]
        return np.asarray(self._padded.ravel()[(iy + 1) * (nx + 2) + (ix + 1)])

    def _cell_passage(
        self,
        ox: FloatArray,
        oy: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        ix: NDArray[np.integer],
        iy: NDArray[np.integer],
    ) -> tuple[FloatArray, FloatArray]:
        """Distances along the rays at which they enter and leave cells ``(ix, iy)`` (slabs).

        The entry is clamped at 0 (a ray starting inside a cell enters it at once).
        """
        res = self.resolution
        lo_x = self.origin[0] + res * ix
        lo_y = self.origin[1] + res * iy
        enter, leave = _slabs(ox, oy, ux, uy, lo_x, lo_x + res, lo_y, lo_y + res)
        enter = np.maximum(enter, 0.0)
        return enter, np.maximum(leave, enter)

    def cast(
        self,
        origins: ArrayLike,
        angles: ArrayLike,
        max_range: float,
        refine: bool = True,
    ) -> FloatArray:
        """March rays in the bitmap, all at once; the range to the first hit.

        Args:
            origins: ``(N, 2)`` ray origins, or ``(2,)`` shared by all rays, world frame [m].
            angles: ``(N,)`` ray directions in the world frame [rad].
            max_range: Longest range searched [m].
            refine: Intersect the ray with the segments labelled in occupied cells (exact
                ranges); False gives the plain bitmap of [K] (see the module docstring).

        Returns:
            ``(N,)`` ranges [m], ``+inf`` when nothing is met within ``max_range``.

        Raises:
            ValueError: mis-shaped or non-finite inputs, or a ``max_range`` that is not a finite
                positive length.
        """
        a = np.atleast_1d(np.asarray(angles, dtype=np.float64))
        if a.ndim != 1:
            raise ValueError(f"angles must have shape (N,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("angles must all be finite")
        o = np.asarray(origins, dtype=np.float64)
        if o.shape == (2,):
            o = np.broadcast_to(o, (len(a), 2))
        if o.shape != (len(a), 2):
            raise ValueError(f"origins must be (2,) or ({len(a)}, 2), got {o.shape}")
        if not np.all(np.isfinite(o)):
            raise ValueError("origins must all be finite")
        if not (math.isfinite(max_range) and max_range > 0.0):
            raise ValueError(f"max_range must be a finite positive length, got {max_range!r}")

        ranges = np.full(len(a), np.inf)
        ox, oy = o[:, 0].copy(), o[:, 1].copy()
        ux, uy = np.cos(a), np.sin(a)
        # Each ray's stretch inside the grid: samples are clamped to it, so that cell indices
        # never leave the grid's free border and need no clipping.
        x0, y0, x1, y1 = self.bounds
        enter, leave = _slabs(ox, oy, ux, uy, x0, x1, y0, y1)
        t_lo = np.maximum(enter, 0.0)
        t_hi = np.minimum(leave, max_range)
        step = SAMPLE_STEP_FRACTION * self.resolution
        n_steps = math.ceil(max_range / step)
        active = np.flatnonzero(t_hi >= t_lo)
        k0, block = 0, CAST_BLOCK_STEPS
        while len(active) and k0 <= n_steps:
            k1 = min(k0 + block, n_steps + 1)
            block = min(block * CAST_BLOCK_GROWTH, CAST_BLOCK_MAX_STEPS)
            hit, hit_range = self._march_block(
                ox[active],
                oy[active],
                ux[active],
                uy[active],
                t_lo[active],
                t_hi[active],
                np.minimum(np.arange(max(k0 - 1, 0), k1) * step, max_range),
                k0 > 0,
                refine,
            )
            ranges[active[hit]] = hit_range
            keep = np.ones(len(active), dtype=bool)
            keep[hit] = False
            keep &= t_hi[active] > (k1 - 1) * step  # rays that left the grid are done
            active = active[keep]
            k0 = k1
        ranges[ranges > max_range] = np.inf
        return ranges

    def _march_block(
        self,
        ox: FloatArray,
        oy: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        t_lo: FloatArray,
        t_hi: FloatArray,
        t: FloatArray,
        overlap: bool,
        refine: bool,
    ) -> tuple[IntArray, FloatArray]:
        """One block of samples ``t`` (``(S,)`` distances) of the given rays.

        The cells a ray crosses are its samples' cells and, on a diagonal transition between
        two samples, the cell crossed in between (a corner crossing keeps the x-side cell; the
        y-side one is entered at the same distance). They are ordered along the ray as columns
        ``2c`` (the cell crossed before sample ``c``) and ``2c + 1`` (sample ``c``'s cell) of an
        ``(A, 2S)`` event grid. Each ray's first occupied cell is examined; with ``refine``, a
        cell the ray crosses without meeting its segments is dropped and the next one
        examined, so the work does not depend on what lies beyond the hit.

        Args:
            ox, oy, ux, uy: ray origins and unit directions.
            t_lo, t_hi: each ray's stretch inside the grid; samples are clamped to it.
            t: sample distances; with ``overlap`` the first one was the previous block's last
                sample and only serves the transition into this block.
            refine: see :meth:`cast`.

        Returns:
            Positions (into the given rays) of the rays that hit in this block, and the ranges.
        """
        inv = 1.0 / self.resolution
        tr = np.minimum(np.maximum(t[None, :], t_lo[:, None]), t_hi[:, None])
        # Grid coordinates are >= 0 inside the grid, so truncation is the floor.
        gx = ((ox - self.origin[0]) * inv)[:, None] + (ux * inv)[:, None] * tr
        gy = ((oy - self.origin[1]) * inv)[:, None] + (uy * inv)[:, None] * tr
        ix = gx.astype(np.int32)
        iy = gy.astype(np.int32)
        n_rays, n_samples = ix.shape
        event = np.zeros((n_rays, n_samples, 2), dtype=bool)
        event[:, :, 1] = self._lookup(ix, iy)
        mid_ix = np.zeros((n_rays, n_samples), dtype=np.int32)
        mid_iy = np.zeros((n_rays, n_samples), dtype=np.int32)
        sx = ix[:, 1:] - ix[:, :-1]
        sy = iy[:, 1:] - iy[:, :-1]
        # flatnonzero + divmod: several times faster than a 2-D nonzero on sparse masks.
        d_rows, d_cols = np.divmod(np.flatnonzero((sx != 0) & (sy != 0)), n_samples - 1)
        if len(d_rows):
            x0, y0 = ix[d_rows, d_cols], iy[d_rows, d_cols]
            dx, dy = sx[d_rows, d_cols], sy[d_rows, d_cols]
            org = self.origin
            via_x, _ = _crossed_first(
                org[0] + gx[d_rows, d_cols] * self.resolution,
                org[1] + gy[d_rows, d_cols] * self.resolution,
                ux[d_rows],
                uy[d_rows],
                x0,
                y0,
                dx,
                dy,
                org,
                self.resolution,
            )
            m_ix = np.where(via_x, x0 + dx, x0)
            m_iy = np.where(via_x, y0, y0 + dy)
            mid_ix[d_rows, d_cols + 1] = m_ix
            mid_iy[d_rows, d_cols + 1] = m_iy
            event[d_rows, d_cols + 1, 0] = self._lookup(m_ix, m_iy)
        if overlap:
            event[:, 0, :] = False  # the first sample was tested with the previous block
        event_2d = event.reshape(n_rays, 2 * n_samples)

        hits: list[IntArray] = []
        ranges: list[FloatArray] = []
        rows = np.flatnonzero(event_2d.any(axis=1))
        while len(rows):
            col = np.argmax(event_2d[rows], axis=1)
            sample, is_mid = col // 2, col % 2 == 0
            c_ix = np.where(is_mid, mid_ix[rows, sample], ix[rows, sample])
            c_iy = np.where(is_mid, mid_iy[rows, sample], iy[rows, sample])
            enter, leave = self._cell_passage(ox[rows], oy[rows], ux[rows], uy[rows], c_ix, c_iy)
            estimate = 0.5 * (enter + leave)
            if refine:
                cell = c_iy.astype(np.intp) * self.shape[1] + c_ix
                estimate = self._refine(
                    ox[rows], oy[rows], ux[rows], uy[rows], cell, enter, leave, estimate
                )
            accepted = np.isfinite(estimate)
            hits.append(rows[accepted])
            ranges.append(estimate[accepted])
            rejected = rows[~accepted]
            event_2d[rejected, col[~accepted]] = False
            rows = rejected[event_2d[rejected].any(axis=1)]
        if not hits:
            return np.empty(0, dtype=np.intp), np.empty(0)
        return np.concatenate(hits).astype(np.intp), np.concatenate(ranges)

    def _refine(
        self,
        ox: FloatArray,
        oy: FloatArray,
        ux: FloatArray,
        uy: FloatArray,
        cell: IntArray,
        enter: FloatArray,
        leave: FloatArray,
        fallback: FloatArray,
    ) -> FloatArray:
        """Exact range of each event from the cell's labelled segments, +inf for a false hit.

        A cell with no labels or more segments than ``LABEL_LAYERS`` keeps ``fallback``.
        """
        labels = self._labels[:, cell]  # (LABEL_LAYERS, E)
        known = labels >= 0
        safe = np.where(known, labels, 0)
        a, b = self._starts[safe], self._ends[safe]
        t = _ray_segment_hits(ox, oy, ux, uy, a[..., 0], a[..., 1], b[..., 0], b[..., 1])
        in_cell = known & (t >= enter - _TIE) & (t <= leave + _TIE)
        exact = np.where(in_cell, t, np.inf).min(axis=0)
        counts = self._counts[cell]
        plain = (counts == 0) | (counts > LABEL_LAYERS)
        return np.asarray(np.where(plain, fallback, exact), dtype=np.float64)
