"""Segmentation of range measures into segment and point obstacles [K §1.7.2, annex B.2].

Two algorithms, both pure numpy, both working in the frame the measures are given in:

* **Generic (laser) segmentation** [K §1.7.2, Fig. 1.12], :func:`segment_scan`. The scan is cut
  into runs by continuity of the polar angle and of the range; each run is split recursively at
  the point farthest from its chord (split-and-merge); each piece is fitted by total least
  squares (orthogonal regression) and accepted when the mean squared orthogonal distance
  ``(1/m) Σ d_j²`` stays below a sensor-dependent bound [K eq. p. 19], it has enough points and
  it is long enough (and no point lies farther than ``max_residual``, which catches a corner
  near the end of a piece). Adjacent collinear pieces are merged again, boundary beams are
  handed to the line they fit best, end points are the projections of the extreme points onto
  the fitted line, and where two segments of a run meet, their common end is the intersection
  of the two lines (the corner). Points of rejected pieces are orientation-less point
  obstacles ``M_p`` [K p. 21]. Runs and fits are vectorised (cumulative moments give the TLS fit
  of any slice in O(1)); the recursion is per piece.
* **Sonar per-side segmentation** [K annex B.2, Fig. B.3], :func:`segment_sonar_sides`: one
  candidate segment per robot side; echoes filtered by a range-gradient limit, a maximum ratio of
  silent sensors and a minimum number of accepted echoes; a least-squares line in the robot
  frame; for walls, the orientation error caused by a *rebound* between neighbouring sensors
  (Fig. B.4) is corrected with ``tan²θ = 1 − t1/t'2``; the segment is finally placed at the
  distance of the nearest measure (the conservative choice of [K p. 145]), read as: the line
  keeps its orientation and moves to the accepted echo nearest the robot along its normal, so
  no echo lies between segment and robot (on a face of parallel sensors, the smallest range).

Rebound model [K B.2, Fig. B.4], re-derived (``seed-architecture.md`` §3.2): sensors ``c1``,
``c2`` on one face, ``d`` apart, a wall whose normal makes the angle ``θ`` with their common axis,
``l1`` the axis range of ``c1`` (``t1 = 2 l1 / v``). The axis wave of ``c1`` reflects at ``2θ``
and reaches the face again after ``l1 / cos 2θ``, at the lateral offset ``l1 tan 2θ``, so ``c2``
hears it at ``t'2 = (l1/v)(1 + 1/cos 2θ)``. The angle read naively from the two ranges is
``tan θ' = (l1/2d)(1/cos 2θ − 1)``; inverting gives ``cos 2θ = 1/(1 + 2d tan θ'/l1)`` or,
from the times alone, ``tan²θ = 1 − t1/t'2``.

When a rebound is suspected (our test; [K] gives none): the rebound
must be *received* by ``c2`` (the reflected cone spans lateral offsets from 0 to about
``l1 tan 2θ``, which fixes the inequality whose sign the thesis text lost: ``d ≤ l1 tan 2θ``),
and it must *arrive before* ``c2``'s own echo ``2(l1 + d tan θ)/v``, which works out to
``d > (l1/2) tan 2θ``. A pair of ranges is taken for a rebound when the angle ``θ`` recovered
from it falls in that window, ``(l1/2) tan 2θ < d ≤ l1 tan 2θ``, *and* the rebound model
(the wall at θ through ``c1``'s echo, each sensor reporting its neighbour's rebound where the
window allows) explains the side's ranges clearly better than the plain least-squares wall.
The window alone would accept near-parallel walls and noisy pairs; the comparison rejects them.

Tunables are dataclass fields with units; their sources are given beside them: [B] is
Bonnafous & Lamiraux 2003 (laser σ ≈ 15 mm, 0.5° steps), "proposal" marks our own choices
(``seed-part1-avoid.md`` §3.2, §8 and ``seed-architecture.md`` §3.1-§3.2).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models import segmentation_kernels as _sk

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

LASER_ANGULAR_STEP = math.radians(0.5)
"""Angular step of the laser scanner [rad]: 0.5° [B], [C]."""

LASER_NOISE_SIGMA = 0.015
"""Range noise (one standard deviation) of the laser scanner [m]: about 15 mm [B]."""

SOUND_SPEED = 343.0
"""Speed of sound in air at 20 °C [m/s] (physics)."""

HILARE2_SONAR_SIDES: Mapping[str, tuple[int, ...]] = {
    "front": (26, 27, 28, 29, 30, 31, 0, 1),
    "left": (2, 3, 4, 5, 6, 7, 8, 9),
    "rear": (10, 11, 12, 13, 14, 15, 16, 17),
    "right": (18, 19, 20, 21, 22, 23, 24, 25),
}
"""0-based sensor indices of the four sides of Hilare2, in order along each side [K Fig. B.1].

Reading of the figure (uncertain, ``seed-architecture.md`` §3.1): counter-clockwise seen from
above, front 27…32, 1, 2 from right to left, left side 3…10 front to rear, rear 11…18 left to
right, right side 19…26 rear to front (1-based labels of the figure).
"""


# --------------------------------------------------------------------------------------------
# Parameters and results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScanSegmentationParams:
    """Tunables of the generic (laser) segmentation [K §1.7.2].

    Attributes:
        max_angle_gap: Largest polar-angle gap between consecutive valid beams inside one run
            [rad]. Proposal: 5 × the 0.5° step, so up to four dropped (invalid) beams do not
            cut a wall in two; range continuity separates objects. ``seed-part1`` §3.2 proposes
            2 × the step, which splits a wall at every pair of dropped beams.
        max_range_jump: Range jump between consecutive beams that cuts a run, at zero range [m].
            Proposal, ``seed-part1`` §3.2: 0.15 m.
        range_jump_ratio: Growth of the range-jump threshold with the range [m per m]; the
            threshold is ``max_range_jump + range_jump_ratio · min(r_i, r_i+1)``. Proposal:
            0.05, which keeps walls seen up to about 80° from their normal in one run at 0.5°
            steps (the jump there is about ``r · Δφ · tan α``).
        max_mean_sq_residual: Acceptance bound σ_seg on ``(1/m) Σ d_j²`` [m²]. Proposal,
            ``seed-part1`` §8: (0.02 m)² for a laser with σ = 15 mm noise [B].
        max_residual: Largest orthogonal distance of one point to an accepted line [m]; a larger
            one splits the piece. Proposal: 5 σ = 0.075 m, so that a corner near the end of a
            piece is not hidden by a small mean.
        min_points: Fewest points of a segment. Proposal: 5 (``seed-part1`` §8 says 3 for all
            sensors; three laser points span 1°, too little for an orientation).
        min_length: Shortest segment [m]. Proposal: 0.15 m, so that poles and chair legs stay
            point obstacles.
        max_corner_snap: Where two segments of one run meet, their shared end point becomes the
            intersection of their lines if it lies no farther from either projected end point
            than the gap between them plus this margin [m]. Proposal: 0.10 m.
        min_range: Ranges below this are invalid [m] (``LaserScan.range_min``).
        max_range: Ranges above this are invalid [m] (``LaserScan.range_max``).
    """

    max_angle_gap: float = 5.0 * LASER_ANGULAR_STEP
    max_range_jump: float = 0.15
    range_jump_ratio: float = 0.05
    max_mean_sq_residual: float = 0.02**2
    max_residual: float = 5.0 * LASER_NOISE_SIGMA
    min_points: int = 5
    min_length: float = 0.15
    max_corner_snap: float = 0.10
    min_range: float = 0.0
    max_range: float = math.inf

    def __post_init__(self) -> None:
        """Reject values the algorithm cannot work with."""
        for name in ("max_angle_gap", "max_range_jump", "max_mean_sq_residual", "max_residual"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("range_jump_ratio", "min_length", "max_corner_snap", "min_range"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.min_points < 2:
            raise ValueError(f"min_points must be >= 2, got {self.min_points}")
        if not self.max_range > self.min_range:
            raise ValueError("max_range must be greater than min_range")


@dataclass(frozen=True)
class ScanSegmentation:
    """Segments and point obstacles of one scan, in the sensor frame (x forward, y left).

    Attributes:
        segments: ``(K, 2, 2)`` endpoints, ``segments[k, 0]`` the one of the lower beam index.
        mean_sq_residual: ``(K,)`` fit quality ``(1/m) Σ d_j²`` of each segment [m²].
        n_points: ``(K,)`` number of beams of each segment.
        beam_indices: ``(K, 2)`` first and last beam index (into the input arrays) of each
            segment, inclusive.
        distances: ``(K,)`` distance from the sensor origin to each segment [m].
        points: ``(P, 2)`` point obstacles: valid beams not used by any segment.
        point_indices: ``(P,)`` beam index of each point obstacle.
        n_invalid: Number of beams dropped as invalid (NaN, ±inf, negative or out of
            ``[min_range, max_range]``).
    """

    segments: FloatArray
    mean_sq_residual: FloatArray
    n_points: IntArray
    beam_indices: IntArray
    distances: FloatArray
    points: FloatArray
    point_indices: IntArray
    n_invalid: int


@dataclass(frozen=True)
class SonarSegmentationParams:
    """Tunables of the sonar per-side segmentation [K annex B.2].

    Attributes:
        max_gradient: g_max, largest range difference between neighbouring echoing sensors of a
            side inside one accepted run [m]. Proposal, ``seed-architecture`` §3.2: 0.15 m.
        max_missing_ratio: Largest fraction of the sensors of a side without echo; above it the
            side has no segment. Proposal, ``seed-architecture`` §3.2: 0.5.
        min_points: n_min, fewest accepted echoes for a segment. Proposal,
            ``seed-architecture`` §3.2: 3.
        min_range: Echoes below this are treated as missing [m]. Proposal: 0 (any positive).
        max_range: Echoes beyond this are treated as missing [m]. Proposal,
            ``seed-architecture`` §3.1: 4.0 m.
        assume_walls: Apply the rebound correction, which presumes a wall [K B.2: "suppose that
            the detected object is a wall"].
        wall_max_mean_sq_residual: A side's fit counts as a wall (planar) when its mean squared
            orthogonal residual is at most this [m²]. Proposal, ``seed-part1`` §8: (0.05 m)².
        rebound_max_axis_mismatch: The two sensors of a rebound pair must point the same way
            within this angle [rad] (the model assumes a common axis). Proposal: 5°.
        rebound_evidence_ratio: A rebound is taken as real only if the rebound model's mean
            squared range residual is below this fraction of the plain wall's (see
            ``_rebound_normal``). Proposal: 0.5.
    """

    max_gradient: float = 0.15
    max_missing_ratio: float = 0.5
    min_points: int = 3
    min_range: float = 0.0
    max_range: float = 4.0
    assume_walls: bool = True
    wall_max_mean_sq_residual: float = 0.05**2
    rebound_max_axis_mismatch: float = math.radians(5.0)
    rebound_evidence_ratio: float = 0.5

    def __post_init__(self) -> None:
        """Reject values the algorithm cannot work with."""
        if not self.max_gradient > 0.0:
            raise ValueError(f"max_gradient must be > 0, got {self.max_gradient!r}")
        if not 0.0 <= self.max_missing_ratio <= 1.0:
            raise ValueError(f"max_missing_ratio must be in [0, 1], got {self.max_missing_ratio}")
        if self.min_points < 2:
            raise ValueError(f"min_points must be >= 2, got {self.min_points}")
        if self.min_range < 0.0 or not self.max_range > self.min_range:
            raise ValueError("need 0 <= min_range < max_range")
        if not self.rebound_evidence_ratio > 0.0:
            raise ValueError(
                f"rebound_evidence_ratio must be > 0, got {self.rebound_evidence_ratio}"
            )


@dataclass(frozen=True)
class SideSegment:
    """The segment of one robot side, in the robot frame.

    Attributes:
        start: ``(2,)`` endpoint on the side of the first sensor of the side's list.
        end: ``(2,)`` endpoint on the side of the last sensor.
        normal: ``(2,)`` unit normal pointing away from the robot origin.
        offset: Distance from the robot origin to the segment's line [m] (``normal · p``).
        sensor_indices: Sensors whose echoes made the segment, in side order.
        n_missing: Sensors of the side without echo.
        mean_sq_residual: Fit quality ``(1/m) Σ d_j²`` of the least-squares line [m²].
        nearest_range: The smallest accepted range, the measure the line is placed at [m].
        rebound_corrected: Whether the orientation was corrected for a rebound.
        uncorrected_normal: ``(2,)`` the fitted normal before any rebound correction.
    """

    start: FloatArray
    end: FloatArray
    normal: FloatArray
    offset: float
    sensor_indices: tuple[int, ...]
    n_missing: int
    mean_sq_residual: float
    nearest_range: float
    rebound_corrected: bool
    uncorrected_normal: FloatArray


# --------------------------------------------------------------------------------------------
# Shared helpers: total least squares
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _LineFit:
    centroid: FloatArray  # (2,)
    direction: FloatArray  # (2,) unit
    normal: FloatArray  # (2,) unit, direction rotated by +90°
    mean_sq_residual: float


def _tls_from_moments(n: int, sx: float, sy: float, sxx: float, syy: float, sxy: float) -> _LineFit:
    """Orthogonal-regression line from raw moments of ``n`` points.

    The line passes through the centroid along the principal axis of the scatter matrix; the
    smallest eigenvalue divided by ``n`` is the mean squared orthogonal distance.
    """
    mx, my = sx / n, sy / n
    cxx = max(sxx - n * mx * mx, 0.0)
    cyy = max(syy - n * my * my, 0.0)
    cxy = sxy - n * mx * my
    phi = 0.5 * math.atan2(2.0 * cxy, cxx - cyy)
    half_trace = 0.5 * (cxx + cyy)
    spread = math.hypot(0.5 * (cxx - cyy), cxy)
    lam_min = max(half_trace - spread, 0.0)
    c, s = math.cos(phi), math.sin(phi)
    return _LineFit(
        centroid=np.array([mx, my]),
        direction=np.array([c, s]),
        normal=np.array([-s, c]),
        mean_sq_residual=lam_min / n,
    )


def _tls_fit(points: FloatArray) -> _LineFit:
    """Orthogonal-regression line of ``points`` ``(m, 2)``, m >= 1."""
    x, y = points[:, 0], points[:, 1]
    return _tls_from_moments(
        len(points),
        float(x.sum()),
        float(y.sum()),
        float(x @ x),
        float(y @ y),
        float(x @ y),
    )


class _PrefixMoments:
    """Cumulative moments of a point sequence: the TLS fit of any slice in O(1)."""

    def __init__(self, xy: FloatArray) -> None:
        x, y = xy[:, 0], xy[:, 1]
        # Centre on the mean first: keeps the cancellation in "Σx² − n·x̄²" small.
        self.shift = xy.mean(axis=0) if len(xy) else np.zeros(2)
        x = x - self.shift[0]
        y = y - self.shift[1]
        zero = np.zeros((5, 1))
        self.cum = np.hstack((zero, np.cumsum(np.vstack((x, y, x * x, y * y, x * y)), axis=1)))

    def fit(self, i: int, j: int) -> _LineFit:
        """TLS fit of points ``i`` to ``j - 1``."""
        sx, sy, sxx, syy, sxy = (self.cum[:, j] - self.cum[:, i]).tolist()
        fit = _tls_from_moments(j - i, sx, sy, sxx, syy, sxy)
        return _LineFit(fit.centroid + self.shift, fit.direction, fit.normal, fit.mean_sq_residual)


def _project_on_line(points: FloatArray, fit: _LineFit) -> FloatArray:
    """Orthogonal projections of ``points`` ``(m, 2)`` on the fitted line."""
    along = (points - fit.centroid) @ fit.direction
    return fit.centroid + along[:, None] * fit.direction


def _point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distances ``(K,)`` from point ``p`` ``(2,)`` to segments ``a``–``b`` ``(K, 2)``."""
    ab = b - a
    length_sq = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", p - a, ab) / np.where(length_sq > 0.0, length_sq, 1.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a + t[:, None] * ab
    return np.asarray(np.hypot(*(closest - p).T), dtype=np.float64)


# --------------------------------------------------------------------------------------------
# Generic (laser) segmentation [K §1.7.2]
# --------------------------------------------------------------------------------------------


def _validate_scan(angles: ArrayLike, ranges: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Both inputs as float arrays of one shape ``(N,)``, angles finite and monotonic."""
    a = np.asarray(angles, dtype=np.float64)
    r = np.asarray(ranges, dtype=np.float64)
    if a.ndim != 1 or r.ndim != 1 or a.shape != r.shape:
        raise ValueError(
            "angles and ranges must be 1-D arrays of the same length, "
            f"got shapes {a.shape} and {r.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError("angles must all be finite")
    steps = np.diff(a)
    if len(steps) and not (np.all(steps > 0.0) or np.all(steps < 0.0)):
        raise ValueError("angles must be strictly monotonic (one scan, in beam order)")
    return a, r


def _usable(ranges: FloatArray, min_range: float, max_range: float) -> NDArray[np.bool_]:
    """Mask of usable ranges: finite, positive, inside ``[min_range, max_range]``."""
    with np.errstate(invalid="ignore"):
        return np.asarray(
            np.isfinite(ranges) & (ranges > 0.0) & (ranges >= min_range) & (ranges <= max_range)
        )


def _valid_beams(ranges: FloatArray, params: ScanSegmentationParams) -> NDArray[np.bool_]:
    """Usable laser beams."""
    return _usable(ranges, params.min_range, params.max_range)


def _split_runs(
    angles: FloatArray, ranges: FloatArray, params: ScanSegmentationParams
) -> list[tuple[int, int]]:
    """Cut the valid beams into runs by continuity of polar angle and range [K §1.7.2].

    Returns ``(start, stop)`` index pairs (stop exclusive) into the valid-beam arrays. A run
    ends where ``|Δφ| > max_angle_gap`` or ``|Δr| > max_range_jump + range_jump_ratio ·
    min(r_i, r_i+1)``.
    """
    n = len(ranges)
    if n == 0:
        return []
    jump_bound = params.max_range_jump + params.range_jump_ratio * np.minimum(
        ranges[:-1], ranges[1:]
    )
    breaks = (np.abs(np.diff(angles)) > params.max_angle_gap) | (
        np.abs(np.diff(ranges)) > jump_bound
    )
    cuts = np.concatenate(([0], np.flatnonzero(breaks) + 1, [n]))
    return list(zip(cuts[:-1].tolist(), cuts[1:].tolist(), strict=True))


def _piece_fits(
    xy: FloatArray, moments: _PrefixMoments, i: int, j: int, params: ScanSegmentationParams
) -> tuple[bool, _LineFit]:
    """Fit points ``i..j-1`` and test them: mean squared and largest orthogonal residual."""
    fit = moments.fit(i, j)
    if fit.mean_sq_residual > params.max_mean_sq_residual:
        return False, fit
    worst = float(np.max(np.abs((xy[i:j] - fit.centroid) @ fit.normal)))
    return worst <= params.max_residual, fit


def _farthest_from_chord(xy: FloatArray, i: int, j: int) -> int:
    """Index in ``]i, j-1[`` of the point farthest from the chord ``xy[i]``–``xy[j-1]``."""
    chord = xy[j - 1] - xy[i]
    rel = xy[i + 1 : j - 1] - xy[i]
    if float(chord @ chord) > 0.0:
        dist = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0])
    else:
        dist = np.einsum("ij,ij->i", rel, rel)
    return i + 1 + int(np.argmax(dist))


def _split_run(
    xy: FloatArray, moments: _PrefixMoments, start: int, stop: int, params: ScanSegmentationParams
) -> list[tuple[int, int, _LineFit | None]]:
    """Split one run recursively at the point farthest from the chord (split step).

    Returns the pieces in beam order as ``(i, j, fit)``, ``fit`` None for a rejected piece
    (fewer than ``min_points`` points, or no acceptable line).
    """
    pieces: list[tuple[int, int, _LineFit | None]] = []
    stack = [(start, stop)]
    while stack:
        i, j = stack.pop()
        if j - i < params.min_points:
            pieces.append((i, j, None))
            continue
        ok, fit = _piece_fits(xy, moments, i, j, params)
        if ok:
            pieces.append((i, j, fit))
            continue
        k = _farthest_from_chord(xy, i, j)
        stack.append((k, j))  # popped after the left half: pieces come out in beam order
        stack.append((i, k))
    return pieces


def _merge_pieces(
    xy: FloatArray,
    moments: _PrefixMoments,
    pieces: list[tuple[int, int, _LineFit | None]],
    params: ScanSegmentationParams,
) -> list[tuple[int, int, _LineFit | None]]:
    """Merge neighbouring accepted pieces whose union still passes the test (merge step)."""
    merged: list[tuple[int, int, _LineFit | None]] = []
    for piece in pieces:
        if merged and piece[2] is not None and merged[-1][2] is not None:
            i0 = merged[-1][0]
            ok, fit = _piece_fits(xy, moments, i0, piece[1], params)
            if ok:
                merged[-1] = (i0, piece[1], fit)
                continue
        merged.append(piece)
    return merged


def _line_distance(point: FloatArray, fit: _LineFit) -> float:
    """Orthogonal distance of one point to a fitted line."""
    return abs(float((point - fit.centroid) @ fit.normal))


def _move_boundary(
    xy: FloatArray,
    i0: int,
    boundary: int,
    j1: int,
    left: _LineFit,
    right: _LineFit,
    min_points: int,
) -> int:
    """Boundary index between two lines after handing points to the line they fit better."""
    while boundary < j1 - min_points and _line_distance(xy[boundary], left) < _line_distance(
        xy[boundary], right
    ):
        boundary += 1
    while boundary - i0 > min_points and _line_distance(xy[boundary - 1], right) < _line_distance(
        xy[boundary - 1], left
    ):
        boundary -= 1
    return boundary


def _grow_into(
    xy: FloatArray, fit: _LineFit, start: int, stop: int, step: int, max_residual: float
) -> int:
    """How far a line's points continue into a rejected neighbour: first index not taken."""
    k = start
    while k != stop and _line_distance(xy[k], fit) <= max_residual:
        k += step
    return k


def _refine_breakpoints(
    xy: FloatArray,
    moments: _PrefixMoments,
    pieces: list[tuple[int, int, _LineFit | None]],
    params: ScanSegmentationParams,
) -> list[tuple[int, int, _LineFit | None]]:
    """Move the boundaries between adjacent pieces of a run to where the points fit best.

    The split point is the one farthest from the chord, which noise can put a few beams away
    from the true corner; a corner seen next to a short stub can leave a small piece that
    straddles the corner. So, at each boundary with a line on one side:

    * the longer line (or the only one, next to a rejected piece) takes the neighbour's
      points that lie within ``max_residual`` of it; a shorter line left with fewer than
      ``min_points`` points is dissolved into point obstacles;
    * between two lines that remain, boundary points go to the line they are closer to.

    The end points (projections of the extreme points) depend on exactly these beams. A change
    is kept only if the refitted pieces still pass the acceptance test.
    """
    out = list(pieces)
    for n in range(len(out) - 1):
        i0, j0, left = out[n]
        i1, j1, right = out[n + 1]
        if j0 != i1 or (left is None and right is None):
            continue
        left_wins = right is None or (left is not None and j0 - i0 >= j1 - i1)
        if left_wins:
            assert left is not None
            boundary = _grow_into(xy, left, j0, j1, 1, params.max_residual)
        else:
            assert right is not None
            boundary = _grow_into(xy, right, i1 - 1, i0 - 1, -1, params.max_residual) + 1
        keep_left = left is not None and boundary - i0 >= params.min_points
        keep_right = right is not None and j1 - boundary >= params.min_points
        if keep_left and keep_right:
            assert left is not None and right is not None
            boundary = _move_boundary(xy, i0, boundary, j1, left, right, params.min_points)
        if boundary == j0:
            continue
        ok = True
        fit_l: _LineFit | None = None
        fit_r: _LineFit | None = None
        if keep_left:
            ok_l, fit_l = _piece_fits(xy, moments, i0, boundary, params)
            ok = ok and ok_l
        if keep_right:
            ok_r, fit_r = _piece_fits(xy, moments, boundary, j1, params)
            ok = ok and ok_r
        if ok:
            out[n] = (i0, boundary, fit_l)
            out[n + 1] = (boundary, j1, fit_r)
    return [piece for piece in out if piece[1] > piece[0]]


def _line_intersection(a: _LineFit, b: _LineFit) -> FloatArray | None:
    """Intersection of two fitted lines, None when they are (nearly) parallel."""
    den = float(a.direction[0] * b.direction[1] - a.direction[1] * b.direction[0])
    if abs(den) < 1e-9:
        return None
    w = b.centroid - a.centroid
    s = float(w[0] * b.direction[1] - w[1] * b.direction[0]) / den
    return np.asarray(a.centroid + s * a.direction, dtype=np.float64)


def _piece_endpoints(
    xy: FloatArray,
    pieces: list[tuple[int, int, _LineFit | None]],
    params: ScanSegmentationParams,
) -> list[FloatArray | None]:
    """End points ``(2, 2)`` of each accepted piece (None for rejected pieces).

    An end point is the projection of the extreme point on the fitted line. Where two accepted
    pieces of one run share a boundary (a corner seen without a gap), their common end is the
    intersection of the two lines, if that lies no farther from either projection than the gap
    between the two projections plus ``max_corner_snap``: the corner itself, not the beam
    nearest to it (at grazing incidence beams can be 10 cm or more apart).
    """
    ends: list[FloatArray | None] = [
        None if fit is None else _project_on_line(xy[[i, j - 1]], fit) for i, j, fit in pieces
    ]
    for n in range(len(pieces) - 1):
        left, right = pieces[n], pieces[n + 1]
        left_ends, right_ends = ends[n], ends[n + 1]
        if left[2] is None or right[2] is None or left_ends is None or right_ends is None:
            continue
        if left[1] != right[0]:
            continue
        corner = _line_intersection(left[2], right[2])
        if corner is None:
            continue
        # The corner lies between the two boundary beams: no farther from either than the gap
        # between them, give or take the noise margin.
        reach = float(np.hypot(*(right_ends[0] - left_ends[1]))) + params.max_corner_snap
        if (
            float(np.hypot(*(corner - left_ends[1]))) <= reach
            and float(np.hypot(*(corner - right_ends[0]))) <= reach
        ):
            left_ends[1] = corner
            right_ends[0] = corner
    return ends


def segment_scan(
    angles: ArrayLike,
    ranges: ArrayLike,
    params: ScanSegmentationParams | None = None,
) -> ScanSegmentation:
    """:func:`segment_scan_numpy` with its loop over runs in one compiled kernel
    (``segmentation_kernels.segment_valid_beams``): the same steps, the same segments and
    point obstacles, values equal to rounding (numpy's small dot products go through BLAS,
    the TLS spread through CPython's own ``math.hypot``). The beam validation, the polar to
    Cartesian step and the points' mean stay numpy.
    """
    params = params or ScanSegmentationParams()
    a_all, r_all = _validate_scan(angles, ranges)
    valid = _valid_beams(r_all, params)
    beam_of = np.flatnonzero(valid)
    a, r = a_all[valid], r_all[valid]
    xy = np.column_stack((r * np.cos(a), r * np.sin(a)))
    shift = xy.mean(axis=0) if len(xy) else np.zeros(2)
    n = len(xy)
    seg = np.empty((n, 4))
    mse = np.empty(n)
    spans = np.empty((n, 2), dtype=np.intp)
    point_mask = np.zeros(n, dtype=bool)
    k = _sk.segment_valid_beams(
        a, r, xy, shift, params.max_angle_gap, params.max_range_jump, params.range_jump_ratio,
        params.max_mean_sq_residual, params.max_residual, params.min_points,
        params.min_length, params.max_corner_snap, seg, mse, spans, point_mask,
    )
    seg, spans = seg[:k], spans[:k]
    distances = np.empty(k)
    _sk.origin_segment_distances(seg, distances)
    return ScanSegmentation(
        segments=seg.reshape(-1, 2, 2),
        mean_sq_residual=mse[:k].copy(),
        n_points=spans[:, 1] - spans[:, 0],
        beam_indices=np.column_stack((beam_of[spans[:, 0]], beam_of[spans[:, 1] - 1])),
        distances=distances,
        points=xy[point_mask],
        point_indices=beam_of[point_mask],
        n_invalid=int(len(r_all) - len(beam_of)),
    )


def segment_scan_numpy(
    angles: ArrayLike,
    ranges: ArrayLike,
    params: ScanSegmentationParams | None = None,
) -> ScanSegmentation:
    """Segment one range scan into line segments and point obstacles [K §1.7.2]; the numpy
    reference of :func:`segment_scan`.

    Args:
        angles: ``(N,)`` beam angles in the sensor frame [rad], strictly monotonic.
        ranges: ``(N,)`` ranges [m]; NaN, ±inf, non-positive and out-of-bounds values are
            dropped and counted in ``n_invalid``.
        params: Tunables; the defaults suit a 0.5° laser with σ = 15 mm.

    Returns:
        The segments (endpoints in the sensor frame, x forward), their fit quality, and the
        point obstacles left over.

    Raises:
        ValueError: ``angles`` and ``ranges`` are not 1-D of one length, or ``angles`` are not
            finite and strictly monotonic.
    """
    params = params or ScanSegmentationParams()
    a_all, r_all = _validate_scan(angles, ranges)
    valid = _valid_beams(r_all, params)
    beam_of = np.flatnonzero(valid)
    a, r = a_all[valid], r_all[valid]
    xy = np.column_stack((r * np.cos(a), r * np.sin(a)))
    moments = _PrefixMoments(xy)

    seg_list: list[FloatArray] = []
    mse_list: list[float] = []
    span_list: list[tuple[int, int]] = []
    point_mask = np.zeros(len(xy), dtype=bool)
    for start, stop in _split_runs(a, r, params):
        pieces = _merge_pieces(xy, moments, _split_run(xy, moments, start, stop, params), params)
        pieces = _refine_breakpoints(xy, moments, pieces, params)
        ends = _piece_endpoints(xy, pieces, params)
        for (i, j, fit), end_points in zip(pieces, ends, strict=True):
            if (
                fit is not None
                and end_points is not None
                and float(np.hypot(*(end_points[1] - end_points[0]))) >= params.min_length
            ):
                seg_list.append(end_points)
                mse_list.append(fit.mean_sq_residual)
                span_list.append((i, j))
            else:
                point_mask[i:j] = True

    segments = np.array(seg_list).reshape(-1, 2, 2)
    spans = np.array(span_list, dtype=np.intp).reshape(-1, 2)
    beam_indices = np.column_stack((beam_of[spans[:, 0]], beam_of[spans[:, 1] - 1])).astype(np.intp)
    return ScanSegmentation(
        segments=segments,
        mean_sq_residual=np.array(mse_list, dtype=np.float64),
        n_points=(spans[:, 1] - spans[:, 0]).astype(np.intp),
        beam_indices=beam_indices.reshape(-1, 2),
        distances=_point_segment_distance(np.zeros(2), segments[:, 0], segments[:, 1]),
        points=xy[point_mask],
        point_indices=beam_of[point_mask].astype(np.intp),
        n_invalid=int(len(r_all) - len(beam_of)),
    )


# --------------------------------------------------------------------------------------------
# Rebound correction [K annex B.2, Fig. B.4]
# --------------------------------------------------------------------------------------------


@overload
def rebound_corrected_angle(t1: float, t2_prime: float) -> float: ...
@overload
def rebound_corrected_angle(t1: ArrayLike, t2_prime: ArrayLike) -> FloatArray: ...
def rebound_corrected_angle(t1: ArrayLike, t2_prime: ArrayLike) -> float | FloatArray:
    """Wall angle θ from the echo time of ``c1`` and the rebound time heard by ``c2``.

    ``tan²θ = 1 − t1 / t'2`` [K p. 145]. Only the ratio matters, so ranges ``r = v t / 2``
    work as well as times.

    Args:
        t1: Echo time of ``c1`` (or its range).
        t2_prime: Rebound time of ``c1``'s wave at ``c2`` (or the range ``c2`` reports).

    Returns:
        θ in [0, π/4) [rad], the angle between the wall normal and the sensors' axis; NaN where
        ``t'2 < t1`` or a time is not positive (no rebound can produce that).
    """
    t1_a = np.asarray(t1, dtype=np.float64)
    t2_a = np.asarray(t2_prime, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        tan_sq = 1.0 - t1_a / t2_a
        ok = (t1_a > 0.0) & (t2_a >= t1_a) & np.isfinite(tan_sq)
        theta = np.where(ok, np.arctan(np.sqrt(np.where(ok, tan_sq, 0.0))), np.nan)
    if theta.ndim == 0:
        return float(theta)
    return np.asarray(theta, dtype=np.float64)


def _rebound_angle(t1: float, t2_prime: float) -> float:
    """:func:`rebound_corrected_angle` of two floats, the same value without the array
    machinery (np.arctan kept: ``math.atan`` may differ in the last bit)."""
    if not (t1 > 0.0 and t2_prime >= t1):  # also false for NaN
        return math.nan
    tan_sq = 1.0 - t1 / t2_prime
    if not math.isfinite(tan_sq):
        return math.nan
    return float(np.arctan(math.sqrt(tan_sq)))


@overload
def rebound_corrected_angle_from_naive(theta_prime: float, l1: float, d: float) -> float: ...
@overload
def rebound_corrected_angle_from_naive(
    theta_prime: ArrayLike, l1: ArrayLike, d: ArrayLike
) -> FloatArray: ...
def rebound_corrected_angle_from_naive(
    theta_prime: ArrayLike, l1: ArrayLike, d: ArrayLike
) -> float | FloatArray:
    """Wall angle θ from the naive two-sensor angle θ' (range form) [K p. 145].

    ``cos 2θ = 1 / (1 + 2 d tan θ' / l1)``.

    Args:
        theta_prime: Angle computed naively from the two ranges, ``atan((r'2 − r1)/d)`` [rad].
        l1: Range of ``c1`` [m].
        d: Distance between ``c1`` and ``c2`` [m].

    Returns:
        θ [rad], NaN where θ' < 0 or ``l1 <= 0``.
    """
    tp = np.asarray(theta_prime, dtype=np.float64)
    l1_a = np.asarray(l1, dtype=np.float64)
    d_a = np.asarray(d, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos2 = 1.0 / (1.0 + 2.0 * d_a * np.tan(tp) / l1_a)
        ok = (tp >= 0.0) & (l1_a > 0.0) & (cos2 > 0.0) & (cos2 <= 1.0)
        theta = np.where(ok, 0.5 * np.arccos(np.clip(cos2, 0.0, 1.0)), np.nan)
    if theta.ndim == 0:
        return float(theta)
    return np.asarray(theta, dtype=np.float64)


def rebound_echo_time(l1: float, theta: float, sound_speed: float = SOUND_SPEED) -> float:
    """Arrival time at ``c2`` of ``c1``'s wave rebounding on a wall (forward model) [s].

    ``t'2 = (l1 / v)(1 + 1/cos 2θ)`` [K p. 145]; for the simulator and the tests.

    Args:
        l1: Axis range of ``c1`` to the wall [m].
        theta: Angle between the wall normal and the sensor axis [rad], below π/4.
        sound_speed: ``v`` [m/s].
    """
    return (l1 / sound_speed) * (1.0 + 1.0 / math.cos(2.0 * theta))


def rebound_suspected(l1: float, d: float, theta: float) -> bool:
    """Whether a rebound of angle ``theta`` is plausible between two sensors ``d`` apart.

    The window ``(l1/2) tan 2θ < d ≤ l1 tan 2θ``: ``c2`` receives ``c1``'s reflected cone
    (offsets up to ``l1 tan 2θ``), and that wave arrives before ``c2``'s own echo
    (``l1 (1 + 1/cos 2θ) < 2 (l1 + d tan θ)`` ⇔ ``d > (l1/2) tan 2θ``).

    Args:
        l1: Range of ``c1``, the nearer sensor [m].
        d: Distance between the two sensors [m].
        theta: Wall angle recovered under the rebound hypothesis [rad].
    """
    if not (math.isfinite(theta) and 0.0 < theta < math.pi / 4.0 and l1 > 0.0):
        return False
    reach = l1 * math.tan(2.0 * theta)
    return 0.5 * reach < d <= reach


# --------------------------------------------------------------------------------------------
# Sonar per-side segmentation [K annex B.2]
# --------------------------------------------------------------------------------------------


def _validate_sonar(
    ranges: ArrayLike, sensor_poses: ArrayLike, sides: Mapping[str, Sequence[int]]
) -> tuple[FloatArray, FloatArray]:
    """Ranges ``(N,)`` and poses ``(N, 3)`` as float arrays; side indices inside ``[0, N)``."""
    r = np.asarray(ranges, dtype=np.float64)
    poses = np.asarray(sensor_poses, dtype=np.float64)
    if r.ndim != 1 or poses.shape != (len(r), 3):
        raise ValueError(
            "ranges must be (N,) and sensor_poses (N, 3) [x, y, theta], "
            f"got shapes {r.shape} and {poses.shape}"
        )
    if not np.all(np.isfinite(poses)):
        raise ValueError("sensor_poses must all be finite")
    for side, indices in sides.items():
        if len(indices) == 0 or (min(indices) >= 0 and max(indices) < len(r)):
            continue  # the common case without a per-index loop
        bad = [i for i in indices if not 0 <= int(i) < len(r)]
        if bad:
            raise ValueError(f"side {side!r}: sensor indices {bad} outside [0, {len(r)})")
    return r, poses


def _echo_mask(ranges: FloatArray, params: SonarSegmentationParams) -> NDArray[np.bool_]:
    """Which sensors returned a usable echo."""
    return _usable(ranges, params.min_range, params.max_range)


def sonar_echo_points(ranges: ArrayLike, sensor_poses: ArrayLike) -> FloatArray:
    """Echo points ``(N, 2)`` in the robot frame: ``mount + r · axis`` (NaN rows stay NaN).

    Args:
        ranges: ``(N,)`` sonar ranges [m].
        sensor_poses: ``(N, 3)`` sensor poses ``x, y, θ`` in the robot frame [m, m, rad].
    """
    r = np.asarray(ranges, dtype=np.float64)
    poses = np.asarray(sensor_poses, dtype=np.float64)
    return _echo_points(r, poses, _sensor_axes(poses))


def _sensor_axes(poses: FloatArray) -> FloatArray:
    """Unit axes ``(N, 2)`` of sensors posed ``(N, 3)``."""
    return np.column_stack((np.cos(poses[:, 2]), np.sin(poses[:, 2])))


def _echo_points(r: FloatArray, poses: FloatArray, axes: FloatArray) -> FloatArray:
    return np.asarray(poses[:, :2] + r[:, None] * axes, dtype=np.float64)


def _gradient_run(side_ranges: FloatArray, params: SonarSegmentationParams) -> IntArray:
    """Positions (into ``side_ranges``) of the longest run with ``|Δr| ≤ g_max``.

    Neighbours are consecutive echoing sensors of the side; a silent sensor does not cut a run
    (the missing ratio is tested separately). Ties go to the run with the nearest echo (the
    conservative choice).
    """
    cuts = (np.flatnonzero(np.abs(np.diff(side_ranges)) > params.max_gradient) + 1).tolist()
    bounds = [0, *cuts, len(side_ranges)]
    start, stop = max(itertools.pairwise(bounds),
                      key=lambda run: (run[1] - run[0], -float(side_ranges[run[0]:run[1]].min())))
    return np.arange(start, stop, dtype=np.intp)


def _outward_normal(fit: _LineFit, axes: FloatArray) -> FloatArray:
    """The fitted normal oriented away from the robot origin (along the sensors' mean axis)."""
    n = fit.normal
    reference = fit.centroid if float(fit.centroid @ fit.centroid) > 0.0 else axes.mean(axis=0)
    return n if float(n @ reference) >= 0.0 else -n


def _place_at_nearest(points: FloatArray, normal: FloatArray) -> tuple[float, FloatArray]:
    """Put the line of normal ``normal`` through the measure nearest the robot along it.

    Conservative placement [K p. 145]: the line offset is the smallest ``normal · p`` over the
    accepted echoes, so no echo lies between the segment and the robot. On a face whose sensors
    share one axis this is the echo of smallest range.

    Returns:
        The offset [m] and the projections of the first and last point on that line ``(2, 2)``.
    """
    offsets = points @ normal
    offset = float(offsets.min())
    ends = points[[0, -1]] - ((points[[0, -1]] @ normal) - offset)[:, None] * normal
    return offset, ends


def _axis_ranges(side_poses: FloatArray, normal: FloatArray, offset: float) -> FloatArray:
    """Axis ranges of the sensors to the line ``normal · p = offset`` (+inf if not ahead)."""
    axes = np.column_stack((np.cos(side_poses[:, 2]), np.sin(side_poses[:, 2])))
    along = axes @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (offset - side_poses[:, :2] @ normal) / along
    return np.asarray(np.where((along > 1e-9) & (r > 0.0), r, np.inf), dtype=np.float64)


def _rebound_reports(
    side_poses: FloatArray,
    normal: FloatArray,
    offset: float,
    theta: float,
    params: SonarSegmentationParams,
) -> FloatArray:
    """Ranges the sensors would report facing that wall if rebounds are heard (the H1 model).

    The reflected axis wave travels towards the side where the wall recedes, so of two
    neighbours sharing an axis, the farther one may hear the nearer one's rebound
    ``l (1 + 1/cos 2θ)/2``; it reports it when :func:`rebound_suspected` accepts the pair.
    """
    genuine = _axis_ranges(side_poses, normal, offset)
    reports = genuine.copy()
    for k in range(len(genuine) - 1):
        near, far = (k, k + 1) if genuine[k] <= genuine[k + 1] else (k + 1, k)
        axis_gap = math.remainder(float(side_poses[far, 2] - side_poses[near, 2]), 2.0 * math.pi)
        if abs(axis_gap) > params.rebound_max_axis_mismatch or not math.isfinite(genuine[near]):
            continue
        d = float(np.hypot(*(side_poses[far, :2] - side_poses[near, :2])))
        if rebound_suspected(float(genuine[near]), d, theta):
            rebound = 0.5 * float(genuine[near]) * (1.0 + 1.0 / math.cos(2.0 * theta))
            reports[far] = min(reports[far], rebound)
    return reports


def _rebound_normal(
    side_ranges: FloatArray,
    side_poses: FloatArray,
    fitted_normal: FloatArray,
    fitted_offset: float,
    params: SonarSegmentationParams,
) -> FloatArray | None:
    """The corrected outward normal if a rebound is suspected, else None.

    Test (ours; [K] gives none): ``c1`` is the sensor of smallest range, ``c2`` its neighbour
    in side order with the larger range, sharing ``c1``'s axis (``rebound_max_axis_mismatch``).

    1. *Window*: θ from :func:`rebound_corrected_angle` on the pair must satisfy
       :func:`rebound_suspected` (``c2`` can hear the rebound, and before its own echo).
    2. *Evidence*: the rebound model H1 (the wall at θ through ``c1``'s echo, every sensor
       reporting what :func:`_rebound_reports` predicts) must explain the side's ranges better
       than the plain least-squares wall H0: mean squared range residual of H1 below
       ``rebound_evidence_ratio`` times that of H0. This rejects the near-parallel walls and
       noisy pairs that the window alone would take for rebounds.

    The corrected normal is ``c1``'s axis turned by θ so that the wall recedes towards ``c2``.
    """
    k1 = int(np.argmin(side_ranges))
    neighbours = [k for k in (k1 - 1, k1 + 1) if 0 <= k < len(side_ranges)]
    k2 = max(neighbours, key=lambda k: float(side_ranges[k]))
    axis_gap = math.remainder(float(side_poses[k2, 2] - side_poses[k1, 2]), 2.0 * math.pi)
    if abs(axis_gap) > params.rebound_max_axis_mismatch:
        return None
    l1, l2 = float(side_ranges[k1]), float(side_ranges[k2])
    baseline = side_poses[k2, :2] - side_poses[k1, :2]
    d = float(np.hypot(*baseline))
    theta = _rebound_angle(l1, l2)
    if d == 0.0 or not rebound_suspected(l1, d, theta):
        return None
    phi = float(side_poses[k1, 2])
    candidates = [
        np.array([math.cos(phi + sign * theta), math.sin(phi + sign * theta)]) for sign in (1, -1)
    ]
    normal = next((n for n in candidates if float(n @ baseline) < 0.0), None)
    if normal is None:
        return None
    c1_point = side_poses[k1, :2] + l1 * np.array([math.cos(phi), math.sin(phi)])
    h1 = _rebound_reports(side_poses, normal, float(normal @ c1_point), theta, params)
    h0 = _axis_ranges(side_poses, fitted_normal, fitted_offset)
    with np.errstate(invalid="ignore"):
        mse_h1 = float(np.mean((h1 - side_ranges) ** 2))
        mse_h0 = float(np.mean((h0 - side_ranges) ** 2))
    if not (math.isfinite(mse_h1) and mse_h1 < params.rebound_evidence_ratio * mse_h0):
        return None
    return normal


def segment_sonar_side_numpy(
    ranges: FloatArray,
    sensor_poses: FloatArray,
    indices: Sequence[int],
    params: SonarSegmentationParams,
) -> SideSegment | None:
    """The segment of one side [K B.2 pseudo-code], or None if the side has none; the numpy
    reference of the compiled :func:`segment_sonar_side`.

    Steps: echoes of the side; missing-ratio test; gradient filter; ``n_min`` test;
    least-squares line; rebound correction for walls (when suspected: rebound window on the
    nearest pair, and the rebound model fitting the side's ranges better than the plain line);
    placement at the nearest measure.

    Args:
        ranges: ``(N,)`` all sonar ranges [m].
        sensor_poses: ``(N, 3)`` all sensor poses in the robot frame.
        indices: The side's sensors, in order along the side.
        params: Tunables.
    """
    idx = np.asarray(indices, dtype=np.intp)
    if len(idx) == 0:
        return None
    echo = _echo_mask(ranges[idx], params)
    n_missing = int(len(idx) - np.count_nonzero(echo))
    if n_missing / len(idx) > params.max_missing_ratio:
        return None
    idx = idx[echo]
    if len(idx) < params.min_points:
        return None
    idx = idx[_gradient_run(ranges[idx], params)]
    if len(idx) < params.min_points:
        return None

    side_ranges, side_poses = ranges[idx], sensor_poses[idx]
    axes = _sensor_axes(side_poses)
    points = _echo_points(side_ranges, side_poses, axes)
    fit = _tls_fit(points)
    fitted_normal = _outward_normal(fit, axes)
    normal = fitted_normal
    corrected = None
    if params.assume_walls and fit.mean_sq_residual <= params.wall_max_mean_sq_residual:
        fitted_offset = float(fitted_normal @ fit.centroid)
        corrected = _rebound_normal(side_ranges, side_poses, fitted_normal, fitted_offset, params)
    if corrected is not None:
        normal = corrected
    offset, ends = _place_at_nearest(points, normal)
    return SideSegment(
        start=ends[0],
        end=ends[1],
        normal=normal,
        offset=offset,
        sensor_indices=tuple(int(i) for i in idx),
        n_missing=n_missing,
        mean_sq_residual=fit.mean_sq_residual,
        nearest_range=float(side_ranges.min()),
        rebound_corrected=corrected is not None,
        uncorrected_normal=fitted_normal,
    )


def segment_sonar_sides(
    ranges: ArrayLike,
    sensor_poses: ArrayLike,
    sides: Mapping[str, Sequence[int]] = HILARE2_SONAR_SIDES,
    params: SonarSegmentationParams | None = None,
) -> dict[str, SideSegment | None]:
    """One candidate segment per robot side from a sonar ring [K annex B.2, Fig. B.3].

    Args:
        ranges: ``(N,)`` sonar ranges [m] (32 on Hilare2); NaN, ±inf, non-positive or
            out-of-range values count as "no echo".
        sensor_poses: ``(N, 3)`` sensor poses ``x, y, θ`` in the robot frame [m, m, rad].
        sides: Side name -> 0-based sensor indices in order along the side.
        params: Tunables.

    Returns:
        Side name -> its segment in the robot frame, or None when the side has too many silent
        sensors or too few accepted echoes.

    Raises:
        ValueError: mis-sized arrays, non-finite poses, or side indices out of range.
    """
    params = params or SonarSegmentationParams()
    r, poses = _validate_sonar(ranges, sensor_poses, sides)
    r = np.ascontiguousarray(r)
    poses = np.ascontiguousarray(poses)
    axes = np.ascontiguousarray(_sensor_axes(poses))  # numpy's cos/sin, as the reference's
    return {
        side: segment_sonar_side(r, poses, np.asarray(ix, dtype=np.intp), params, axes)
        for side, ix in sides.items()
    }


def segment_sonar_side(
    ranges: FloatArray,
    sensor_poses: FloatArray,
    indices: ArrayLike,
    params: SonarSegmentationParams,
    axes: FloatArray | None = None,
) -> SideSegment | None:
    """:func:`segment_sonar_side_numpy` in two compiled kernels (the same steps, equal to
    rounding); only the rebound angle is computed here, with numpy's ``arctan``.

    Args:
        ranges: ``(N,)`` all sonar ranges [m], C-contiguous float64.
        sensor_poses: ``(N, 3)`` all sensor poses in the robot frame, C-contiguous float64.
        indices: The side's sensors, in order along the side.
        params: Tunables.
        axes: ``(N, 2)`` the sensors' unit axes if already computed.
    """
    if axes is None:
        axes = np.ascontiguousarray(_sensor_axes(sensor_poses))
    side = np.ascontiguousarray(indices, dtype=np.intp)
    chosen = np.empty(len(side), dtype=np.intp)
    out = np.empty(_sk.OUT_SIZE)
    count = _sk.sonar_side_fit(
        ranges, sensor_poses, axes, side, params.min_range, params.max_range,
        params.max_missing_ratio, params.min_points, params.max_gradient, params.assume_walls,
        params.wall_max_mean_sq_residual, params.rebound_max_axis_mismatch, chosen, out,
    )
    if count < 0:
        return None
    theta = (
        _rebound_angle(float(out[_sk.OUT_L1]), float(out[_sk.OUT_L2]))
        if out[_sk.OUT_CANDIDATE] == 1.0
        else math.nan
    )
    _sk.sonar_side_finish(
        ranges, sensor_poses, axes, chosen, count, theta, params.rebound_max_axis_mismatch,
        params.rebound_evidence_ratio, out,
    )
    values = out.tolist()
    return SideSegment(
        start=out[_sk.OUT_SX : _sk.OUT_SY + 1].copy(),
        end=out[_sk.OUT_EX : _sk.OUT_EY + 1].copy(),
        normal=out[_sk.OUT_NX : _sk.OUT_NY + 1].copy(),
        offset=values[_sk.OUT_OFFSET],
        sensor_indices=tuple(chosen[:count].tolist()),
        n_missing=int(values[_sk.OUT_N_MISSING]),
        mean_sq_residual=values[_sk.OUT_MSE],
        nearest_range=values[_sk.OUT_NEAREST],
        rebound_corrected=values[_sk.OUT_CORRECTED] == 1.0,
        uncorrected_normal=out[_sk.OUT_FNX : _sk.OUT_FNY + 1].copy(),
    )
