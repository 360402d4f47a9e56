"""Metrics of the bubble band: the robot's own distance between configurations (thesis §6.1-6.2).

A bubble is "the largest free sphere, in the robot's own metric, around a configuration"
(§6.1). Two metrics are provided, one per kind of robot:

* :class:`DiffDriveMetric` for a robot with zero turning radius (Hilare2). §6.1 (Fig. 6.1)
  bounds the displacement of every body point by ``d_t + d_r``: translation plus ``r·|Δθ|``,
  r the radius of the circle enclosing the body. A differential drive cannot translate
  sideways, so the path between two configurations is *rotate, translate (forward or
  backward), rotate* and the distance is ``r|α1| + |pq| + r|α2|`` (our adaptation; deviation
  from the holonomic ``d_t + d_r`` of Fig. 6.1, which it bounds from above). Along such a path
  every body point moves at most the path's cost, so the bubble ``{q : d(p, q) < d(p)}``,
  with ``d(p)`` the Euclidean clearance of the footprint at p, is free; and for connected
  bubbles the path ``[p, q]`` lies in their union (Prop. 6.3.2 holds: a point at cost s from p
  is at cost d − s from q).
* :class:`ReedsSheppMetric` for a car-like robot of turning radius R (§6.2): ``d_cc`` between
  bubbles, ``d_cs`` to the obstacle segments for the radius. The reference point is measured
  against obstacles grown by the body's enclosing radius (digest §2.4 proposal, conservative).

Both expose the same vectorised interface (:class:`BubbleMetric`): distances, their gradients
with respect to both ends (forward finite differences, digest §6.3 proposal), interpolation
along the path at a fraction of its length, the elementary pieces of the path, and the free
radius of configurations with its gradient.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray
from hilare.models.robot import RobotProfile
from hilare_band import reeds_shepp, rs_kernels
from hilare_band.obstacles import (
    Clearance,
    ObstacleSet,
    PolygonShape,
    RobotShape,
    point_clearance,
    point_segment_distances_xy,
)
from hilare_band.pieces import PathPiece, PieceKind, merge_pieces

BoolArray = NDArray[np.bool_]

FD_STEP = 1e-7
"""Relative step of the finite-difference gradients (times the metric's length scale)."""

NEAREST_FOR_BOUND = 4
"""Segments (nearest in the Euclidean sense) whose closest point gives the upper bound of
d_cs that screens the others (the exact search then runs on the survivors only)."""


@dataclass(frozen=True)
class MetricPaths:
    """Shortest paths of N configuration pairs in a metric, kept for later interpolation.

    The arrays are those given to :meth:`BubbleMetric.shortest_paths` (not copied).

    Attributes:
        start, goal: (N, 3) the pairs.
        length: (N,) their distances [m] (what :meth:`BubbleMetric.distance` gives).
        solved: the Reeds–Shepp words and pieces (None for the diff-drive metric, whose
            interpolation is a few array operations from the pairs).
    """

    start: FloatArray
    goal: FloatArray
    length: FloatArray
    solved: Optional[reeds_shepp.ReedsSheppPaths] = None

    def take(self, rows: slice) -> MetricPaths:
        """The paths of the pairs ``rows``."""
        return MetricPaths(self.start[rows], self.goal[rows], self.length[rows],
                           None if self.solved is None else self.solved.take(rows))


class BubbleMetric(Protocol):
    """What the bubble band needs from a metric."""

    @property
    def angular_scale(self) -> float:
        """Length per radian used to mix headings with positions [m/rad]."""

    @property
    def minimum_radius(self) -> float:
        """Smallest admissible bubble radius R_min [m] (§6.4)."""

    def prepare(self, obstacles: ObstacleSet) -> ObstacleSet:
        """The obstacle set this metric measures free radii against (grown, for instance)."""

    def distance(self, p: ArrayLike, q: ArrayLike) -> FloatArray:
        """(N,) distance of each pair."""

    def distance_gradients(
        self, p: ArrayLike, q: ArrayLike, wanted_p: Optional[BoolArray] = None,
        wanted_q: Optional[BoolArray] = None, known: Optional[FloatArray] = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(N,) distances, (N, 3) ∂d/∂p and (N, 3) ∂d/∂q.

        ``wanted_p``/``wanted_q``: (N, 3) masks of the partial derivatives the caller uses
        (default: all); a metric may skip the others, which then come back NaN. ``known``:
        the distances of the first pairs, as :meth:`distance` gives them (a metric may take
        them instead of solving those pairs again).
        """

    def interpolate(self, p: ArrayLike, q: ArrayLike, fraction: ArrayLike) -> FloatArray:
        """(N, 3) configurations at ``fraction`` of the length of the path [p, q]."""

    def shortest_paths(self, p: ArrayLike, q: ArrayLike) -> MetricPaths:
        """The paths [p, q] with their lengths, for :meth:`interpolate_paths` later."""

    def interpolate_paths(self, paths: MetricPaths, fraction: ArrayLike) -> FloatArray:
        """:meth:`interpolate` on paths already solved (the same configurations)."""

    def pieces(self, p: ArrayLike, q: ArrayLike) -> list[PathPiece]:
        """Elementary pieces of the path from p to q (one pair)."""

    def free_radius(self, configs: ArrayLike, prepared: ObstacleSet) -> Clearance:
        """Greatest bubble radius at each configuration, with its gradient (§6.3)."""


class _DistanceFn(Protocol):
    def __call__(self, p: FloatArray, q: FloatArray) -> FloatArray: ...


def _fd_gradients(
    p: FloatArray, q: FloatArray, step: FloatArray, distance_of: _DistanceFn,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """d(p, q) and its forward differences on both arguments, in one batched call."""
    n = p.shape[0]
    # block 0 is (p, q); block 1 + k moves p along axis k, block 4 + k moves q along axis k
    ps = np.tile(p, (7, 1))
    qs = np.tile(q, (7, 1))
    for k in range(3):
        ps[(1 + k) * n:(2 + k) * n, k] += step[k]
        qs[(4 + k) * n:(5 + k) * n, k] += step[k]
    values = distance_of(ps, qs).reshape(7, n)
    dist = values[0]
    grads = (values[1:] - dist[None, :]) / np.concatenate([step, step])[:, None]
    return dist.copy(), grads[:3].T.copy(), grads[3:].T.copy()


def _fd_gradients_wanted(
    p: FloatArray, q: FloatArray, step: FloatArray, distance_of: _DistanceFn,
    wanted_p: Optional[BoolArray], wanted_q: Optional[BoolArray],
    known: Optional[FloatArray] = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_fd_gradients` on the wanted (pair, axis) entries only, NaN elsewhere.

    The distance is computed pair by pair, so each wanted difference is what the full batch
    gives, bit for bit. ``known``: d of the first pairs, taken as given (not solved again).
    """
    n = p.shape[0]
    masks = [np.broadcast_to(True if w is None else np.asarray(w, dtype=bool), (n, 3))
             for w in (wanted_p, wanted_q)]
    given = 0 if known is None else int(known.shape[0])
    ps, qs = [p[given:]], [q[given:]]
    blocks: list[tuple[int, int, NDArray[np.intp]]] = []  # (side, axis, pairs)
    for side in (0, 1):
        for k in range(3):
            rows = np.flatnonzero(masks[side][:, k])
            if rows.size == 0:
                continue
            moved = (p if side == 0 else q)[rows]
            moved[:, k] += step[k]
            ps.append(moved if side == 0 else p[rows])
            qs.append(q[rows] if side == 0 else moved)
            blocks.append((side, k, rows))
    values = distance_of(np.concatenate(ps), np.concatenate(qs))
    if known is not None:
        values = np.concatenate([np.asarray(known, dtype=np.float64), values])
    dist = values[:n].copy()
    grads = (np.full((n, 3), np.nan), np.full((n, 3), np.nan))
    start = n
    for side, k, rows in blocks:
        grads[side][rows, k] = (values[start:start + rows.size] - dist[rows]) / step[k]
        start += rows.size
    return dist, grads[0], grads[1]


def _pairs(p: ArrayLike, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    if (isinstance(p, np.ndarray) and isinstance(q, np.ndarray) and p.ndim == 2
            and p.shape == q.shape and p.shape[1] == 3 and p.dtype == np.float64
            and q.dtype == np.float64 and p.flags.c_contiguous and q.flags.c_contiguous):
        return p, q  # already what the general path below would return (the band's calls)
    pa = np.atleast_2d(np.asarray(p, dtype=np.float64))
    qa = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if pa.shape[-1] != 3 or qa.shape[-1] != 3:
        raise ValueError(f"configurations must be (N, 3), got {pa.shape} and {qa.shape}")
    n = max(pa.shape[0], qa.shape[0])
    return (
        np.ascontiguousarray(np.broadcast_to(pa, (n, 3)), dtype=np.float64),
        np.ascontiguousarray(np.broadcast_to(qa, (n, 3)), dtype=np.float64),
    )


def _wrap(a: FloatArray) -> FloatArray:
    return np.asarray(np.mod(a + math.pi, 2.0 * math.pi) - math.pi, dtype=np.float64)


def rotating_robot_distance(q: ArrayLike, p: ArrayLike, enclosing_radius: float) -> FloatArray:
    """``d_t + d_r`` of a planar rotating robot (§6.1, Fig. 6.1): translation then rotation.

    ``d_t = |q_xy − p_xy|`` and ``d_r = r|q_θ − p_θ|`` (the angle taken the short way), r the
    radius of the circle enclosing the body: no body point moves farther than ``d_t + d_r``,
    so ``B(q, d) = {p : d_t + d_r < d}`` is free when d is the body's clearance at q.
    :class:`DiffDriveMetric` bounds it from above.
    """
    if not (math.isfinite(enclosing_radius) and enclosing_radius >= 0.0):
        raise ValueError(f"enclosing_radius must be >= 0, got {enclosing_radius!r}")
    qa, pa = _pairs(q, p)
    d_t = np.hypot(qa[:, 0] - pa[:, 0], qa[:, 1] - pa[:, 1])
    return np.asarray(d_t + enclosing_radius * np.abs(_wrap(qa[:, 2] - pa[:, 2])), np.float64)


def plotter_arm_distance(q: ArrayLike, p: ArrayLike) -> FloatArray:
    """``d_r + d_t = ρ_q|θ_q − θ_p| + |ρ_q − ρ_p|`` of the plotter arm (§6.1, Fig. 6.2).

    Configurations are (N, 2) polar coordinates (ρ, θ): arm length and rotation about the
    origin. The arm rotates first (its tip runs the arc ρ_q|Δθ|, Δθ taken the short way),
    then translates along itself; the sum is the farthest any point of the arm moves.
    """
    qa = np.atleast_2d(np.asarray(q, dtype=np.float64))
    pa = np.atleast_2d(np.asarray(p, dtype=np.float64))
    if qa.shape[-1] != 2 or pa.shape[-1] != 2:
        raise ValueError(f"arm configurations must be (N, 2), got {qa.shape} and {pa.shape}")
    if np.any(qa[:, 0] < 0.0) or np.any(pa[:, 0] < 0.0):
        raise ValueError("arm lengths ρ must be >= 0")
    return np.asarray(
        qa[:, 0] * np.abs(_wrap(qa[:, 1] - pa[:, 1])) + np.abs(qa[:, 0] - pa[:, 0]), np.float64
    )


@dataclass(frozen=True)
class DiffDriveMetric:
    """Rotate–translate–rotate distance of a zero-turning-radius robot (§6.1, adapted).

    Attributes:
        shape: the robot body (footprint or disc) whose clearance gives the bubble radius.
        rotation_radius: weight r of the rotations [m/rad]; default: the body's enclosing
            radius, so that ``r|Δθ|`` bounds the displacement of every body point (§6.1).
        min_radius: smallest admissible bubble radius [m] (a clearance margin; the √2·R of
            §6.4 does not apply with R = 0).
        reverse: allow backward translations (Hilare2 can reverse).
    """

    shape: RobotShape
    rotation_radius: float = -1.0
    min_radius: float = 0.05
    reverse: bool = True

    def __post_init__(self) -> None:
        if self.rotation_radius < 0.0:
            object.__setattr__(self, "rotation_radius", float(self.shape.enclosing_radius))
        if not (math.isfinite(self.rotation_radius) and self.rotation_radius >= 0.0):
            raise ValueError(f"rotation_radius must be >= 0, got {self.rotation_radius!r}")
        if not (math.isfinite(self.min_radius) and self.min_radius >= 0.0):
            raise ValueError(f"min_radius must be >= 0, got {self.min_radius!r}")

    @classmethod
    def for_profile(cls, profile: RobotProfile, min_radius: float = 0.05) -> DiffDriveMetric:
        """The metric of a differential-drive profile (its footprint)."""
        return cls(PolygonShape.from_profile(profile), min_radius=min_radius)

    @property
    def angular_scale(self) -> float:
        """The rotation weight r [m/rad] (at least 1 cm, so headings stay coupled)."""
        return max(self.rotation_radius, 0.01)

    @property
    def minimum_radius(self) -> float:
        """The configured clearance margin [m]."""
        return self.min_radius

    def prepare(self, obstacles: ObstacleSet) -> ObstacleSet:
        """The obstacles as they are: the footprint is measured directly."""
        return obstacles

    def _costs(
        self, p: FloatArray, q: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
               FloatArray]:
        """Rotate, translate, rotate both ways: forward cost and rotations, the translation's
        length, backward rotations and cost (the forward ones again when not reversing)."""
        r = self.rotation_radius
        dx = q[:, 0] - p[:, 0]
        dy = q[:, 1] - p[:, 1]
        length = np.hypot(dx, dy)
        phi = np.arctan2(dy, dx)
        a1f = _wrap(phi - p[:, 2])
        a2f = _wrap(q[:, 2] - phi)
        cost_f = r * (np.abs(a1f) + np.abs(a2f)) + length
        if not self.reverse:
            return cost_f, a1f, a2f, length, a1f, a2f, cost_f
        a1b = _wrap(phi + math.pi - p[:, 2])
        a2b = _wrap(q[:, 2] - phi - math.pi)
        cost_b = r * (np.abs(a1b) + np.abs(a2b)) + length
        return cost_f, a1f, a2f, length, a1b, a2b, cost_b

    def _cost(self, p: FloatArray, q: FloatArray) -> FloatArray:
        """The distance alone: :meth:`_terms`' cost without its other outputs."""
        cost_f, _, _, length, _, _, cost_b = self._costs(p, q)
        cost = np.where(cost_b < cost_f, cost_b, cost_f)
        still = length <= 1e-12
        if still.any():
            turn = _wrap(q[:, 2] - p[:, 2])
            cost = np.where(still, self.rotation_radius * np.abs(turn), cost)
        return cost

    def _terms(
        self, p: FloatArray, q: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Distance, first and second rotation, signed translation and its heading."""
        r = self.rotation_radius
        cost_f, a1f, a2f, length, a1b, a2b, cost_b = self._costs(p, q)
        back = cost_b < cost_f
        a1 = np.where(back, a1b, a1f)
        a2 = np.where(back, a2b, a2f)
        cost = np.where(back, cost_b, cost_f)
        signed = np.where(back, -length, length)
        # no translation: a single rotation
        still = length <= 1e-12
        if still.any():
            turn = _wrap(q[:, 2] - p[:, 2])
            a1 = np.where(still, turn, a1)
            a2 = np.where(still, 0.0, a2)
            cost = np.where(still, r * np.abs(turn), cost)
            signed = np.where(still, 0.0, signed)
        heading = p[:, 2] + a1
        return cost, a1, a2, signed, heading

    def distance(self, p: ArrayLike, q: ArrayLike) -> FloatArray:
        """``r|α1| + |pq| + r|α2|`` for each pair [m]."""
        pa, qa = _pairs(p, q)
        return self._cost(pa, qa)

    def distance_gradients(
        self, p: ArrayLike, q: ArrayLike, wanted_p: Optional[BoolArray] = None,
        wanted_q: Optional[BoolArray] = None, known: Optional[FloatArray] = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Distances and their forward-difference gradients on both ends, all of them: the
        cost is a few array operations, cheaper to difference in full than to gather the
        ``wanted_*`` partials or to take the ``known`` distances."""
        pa, qa = _pairs(p, q)
        step = np.array([1.0, 1.0, 1.0 / self.angular_scale]) * FD_STEP * max(
            1.0, self.angular_scale
        )
        return _fd_gradients(pa, qa, step, self._cost)

    def interpolate(self, p: ArrayLike, q: ArrayLike, fraction: ArrayLike) -> FloatArray:
        """Configurations at a fraction of the path's cost (rotations weighted by r)."""
        pa, qa = _pairs(p, q)
        cost, a1, a2, signed, heading = self._terms(pa, qa)
        r = self.rotation_radius
        s = np.clip(np.broadcast_to(np.asarray(fraction, np.float64), cost.shape), 0.0, 1.0)
        s = s * cost
        c1 = r * np.abs(a1)
        c2 = c1 + np.abs(signed)
        out = np.empty_like(pa)
        # first rotation
        part1 = np.where(c1 > 0.0, np.minimum(s, c1) / np.where(c1 > 0.0, c1, 1.0), 1.0)
        th1 = pa[:, 2] + part1 * a1
        # translation
        dist = np.clip(s - c1, 0.0, np.abs(signed))
        direction = np.sign(signed)
        out[:, 0] = pa[:, 0] + direction * dist * np.cos(heading)
        out[:, 1] = pa[:, 1] + direction * dist * np.sin(heading)
        # last rotation
        rest = np.clip(s - c2, 0.0, None)
        c3 = r * np.abs(a2)
        part3 = np.where(c3 > 0.0, np.minimum(rest, c3) / np.where(c3 > 0.0, c3, 1.0), 0.0)
        th = np.where(s <= c1, th1, heading + part3 * a2)
        if r == 0.0:
            th = np.where(s >= cost, qa[:, 2], np.where(s <= 0.0, pa[:, 2], heading))
        out[:, 2] = _wrap(th)
        return out

    def shortest_paths(self, p: ArrayLike, q: ArrayLike) -> MetricPaths:
        """The pairs and their distances (interpolation recomputes the rest)."""
        pa, qa = _pairs(p, q)
        return MetricPaths(pa, qa, self._cost(pa, qa))

    def interpolate_paths(self, paths: MetricPaths, fraction: ArrayLike) -> FloatArray:
        """:meth:`interpolate` on the stored pairs."""
        return self.interpolate(paths.start, paths.goal, fraction)

    def pieces(self, p: ArrayLike, q: ArrayLike) -> list[PathPiece]:
        """Turn on the spot, straight line (forward or backward), turn on the spot."""
        pa, qa = _pairs(p, q)
        _, a1, a2, signed, _heading = self._terms(pa[:1], qa[:1])
        start = pa[0]
        out = [PathPiece(PieceKind.TURN, start, 0.0, angle=float(a1[0]))]
        out.append(PathPiece(PieceKind.STRAIGHT, out[-1].end, float(signed[0])))
        out.append(PathPiece(PieceKind.TURN, out[-1].end, 0.0, angle=float(a2[0])))
        return merge_pieces(out)

    def free_radius(self, configs: ArrayLike, prepared: ObstacleSet) -> Clearance:
        """Euclidean clearance of the body: the bubble radius of Fig. 6.1."""
        return self.shape.clearance(configs, prepared)


@dataclass(frozen=True)
class ReedsSheppMetric:
    """Reeds–Shepp distance of a car-like robot of turning radius R (§6.2).

    Attributes:
        turning_radius: R [m].
        body_radius: obstacles are grown by this radius before measuring the reference point
            (the body's enclosing radius for a conservative bubble; 0 if already grown).
        min_radius: R_min; default √2·R ("p2R", §6.4, uncertain reading).
        max_radius: bubble radii are capped here [m] (a smaller bubble is still free); it also
            bounds the work of the distance search.
    """

    turning_radius: float
    body_radius: float = 0.0
    min_radius: float = -1.0
    max_radius: float = math.inf

    def __post_init__(self) -> None:
        if not (math.isfinite(self.turning_radius) and self.turning_radius > 0.0):
            raise ValueError(f"turning_radius must be > 0, got {self.turning_radius!r}")
        if not (math.isfinite(self.body_radius) and self.body_radius >= 0.0):
            raise ValueError(f"body_radius must be >= 0, got {self.body_radius!r}")
        if self.min_radius < 0.0:
            object.__setattr__(self, "min_radius", math.sqrt(2.0) * self.turning_radius)
        if not (math.isfinite(self.min_radius) and self.min_radius >= 0.0):
            raise ValueError(f"min_radius must be >= 0, got {self.min_radius!r}")
        if not self.max_radius > 0.0:
            raise ValueError(f"max_radius must be > 0, got {self.max_radius!r}")

    @classmethod
    def for_profile(cls, profile: RobotProfile, turning_radius: float) -> ReedsSheppMetric:
        """A car-like use of ``profile``: obstacles grown by its footprint's enclosing radius."""
        return cls(turning_radius, body_radius=PolygonShape.from_profile(profile).enclosing_radius)

    @property
    def angular_scale(self) -> float:
        """R [m/rad]: an arc of one radian is R long."""
        return self.turning_radius

    @property
    def minimum_radius(self) -> float:
        """R_min [m]."""
        return self.min_radius

    def prepare(self, obstacles: ObstacleSet) -> ObstacleSet:
        """The obstacles grown by the body radius."""
        return obstacles.grown(self.body_radius) if self.body_radius > 0.0 else obstacles

    def distance(self, p: ArrayLike, q: ArrayLike) -> FloatArray:
        """``d_cc`` for each pair [m]."""
        pa, qa = _pairs(p, q)
        return reeds_shepp.distance(pa, qa, self.turning_radius)

    def distance_gradients(
        self, p: ArrayLike, q: ArrayLike, wanted_p: Optional[BoolArray] = None,
        wanted_q: Optional[BoolArray] = None, known: Optional[FloatArray] = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``d_cc`` and its forward-difference gradients on both ends, in one batch; with
        masks, the wanted partials only (NaN elsewhere): each difference is a whole
        44-candidate solve, the band needs about 9 of the 14 per bubble. ``known`` distances
        of the first pairs (the band's adjacent pairs, solved by its last safety check) are
        not solved again."""
        pa, qa = _pairs(p, q)
        step = np.array([1.0, 1.0, 1.0 / self.turning_radius]) * FD_STEP * self.turning_radius
        # compiled, pair by pair: the values of _fd_gradients(_wanted) on self._distance
        return reeds_shepp.distance_gradients(pa, qa, self.turning_radius, step, wanted_p,
                                              wanted_q, known)

    def distance_gradients_numpy(
        self, p: ArrayLike, q: ArrayLike, wanted_p: Optional[BoolArray] = None,
        wanted_q: Optional[BoolArray] = None, known: Optional[FloatArray] = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`distance_gradients` by batched calls of :func:`reeds_shepp.distance` (the
        reference of the kernel)."""
        pa, qa = _pairs(p, q)
        step = np.array([1.0, 1.0, 1.0 / self.turning_radius]) * FD_STEP * self.turning_radius
        if wanted_p is None and wanted_q is None and known is None:
            return _fd_gradients(pa, qa, step, self._distance)
        return _fd_gradients_wanted(pa, qa, step, self._distance, wanted_p, wanted_q, known)

    def _distance(self, p: FloatArray, q: FloatArray) -> FloatArray:
        return reeds_shepp.distance(p, q, self.turning_radius)

    def interpolate(self, p: ArrayLike, q: ArrayLike, fraction: ArrayLike) -> FloatArray:
        """``p_[p,q](s)`` at the given fractions of the shortest path's length."""
        pa, qa = _pairs(p, q)
        paths = reeds_shepp.shortest_paths(pa, qa, self.turning_radius)
        return reeds_shepp.interpolate(pa, paths, fraction)

    def shortest_paths(self, p: ArrayLike, q: ArrayLike) -> MetricPaths:
        """The shortest Reeds–Shepp paths, their words and pieces solved once."""
        pa, qa = _pairs(p, q)
        solved = reeds_shepp.shortest_paths(pa, qa, self.turning_radius)
        return MetricPaths(pa, qa, solved.length, solved)

    def interpolate_paths(self, paths: MetricPaths, fraction: ArrayLike) -> FloatArray:
        """``p_[p,q](s)`` along the solved paths (no new solve)."""
        if paths.solved is None:
            return self.interpolate(paths.start, paths.goal, fraction)
        return reeds_shepp.interpolate(paths.start, paths.solved, fraction)

    def pieces(self, p: ArrayLike, q: ArrayLike) -> list[PathPiece]:
        """Arcs and segments of the shortest path."""
        pa, qa = _pairs(p, q)
        return reeds_shepp.path_pieces(pa[:1], qa[:1], self.turning_radius)

    def free_radius(self, configs: ArrayLike, prepared: ObstacleSet) -> Clearance:
        """``d^O_cs`` (§6.3) of each configuration against the (grown) obstacle segments.

        The screening and the exact search of :meth:`free_radius_numpy` (the reference) in
        one compiled loop (:func:`rs_kernels.free_radius_search`); the gradient as there.
        """
        cfg = rs_kernels.kernel_array(np.atleast_2d(np.asarray(configs, dtype=np.float64))[:, :3])
        n = cfg.shape[0]
        r = self.turning_radius
        radius = np.full(n, self.max_radius)
        grad = np.zeros((n, 3))
        witness = np.full((n, 2), np.nan)
        if len(prepared) > 0:
            starts = rs_kernels.kernel_array(prepared.starts)
            ends = rs_kernels.kernel_array(prepared.ends)
            segment = np.empty(n, dtype=np.int64)
            best = np.empty(n, dtype=np.int64)
            rs_kernels.free_radius_search(cfg, starts, ends, r, float(self.max_radius),
                                          NEAREST_FOR_BOUND, reeds_shepp.SAFEGUARD_SAMPLES,
                                          radius, witness, segment, best)
            who = np.flatnonzero(segment >= 0)
            if who.size:
                grad[who] = reeds_shepp.segment_gradient(
                    cfg[who], starts[segment[who]], ends[segment[who]], witness[who],
                    reeds_shepp.KINKS[best[who]], r,
                )
        return self._collisions(cfg, prepared, radius, grad, witness)

    def _collisions(self, cfg: FloatArray, prepared: ObstacleSet, radius: FloatArray,
                    grad: FloatArray, witness: FloatArray) -> Clearance:
        """The clearance, zero (and the way out as gradient) inside a solid obstacle."""
        n = cfg.shape[0]
        inside = prepared.inside_solid(cfg[:, :2]) if prepared.solids else np.zeros(n, bool)
        colliding = inside | (radius <= 0.0)
        if np.any(inside):
            # inside a grown obstacle: leave it along the nearest edge (Euclidean way out)
            out = point_clearance(cfg[inside, :2], prepared)
            grad[inside] = out.gradient
        radius = np.where(colliding, 0.0, radius)
        return Clearance(radius, grad, colliding, witness)

    def free_radius_numpy(self, configs: ArrayLike, prepared: ObstacleSet) -> Clearance:
        """:meth:`free_radius` by numpy array operations (the reference of the kernel).

        Segments farther (in the Euclidean sense, a lower bound of ``d_cp``) than the best
        upper bound found at the Euclidean closest points are skipped; the rest go through the
        exact candidate search of :func:`reeds_shepp.segment_distance`. The gradient is that of
        ``d_cp`` at the closest point (Danskin, digest §2.4).
        """
        cfg = np.atleast_2d(np.asarray(configs, dtype=np.float64))
        n = cfg.shape[0]
        r = self.turning_radius
        radius = np.full(n, self.max_radius)
        grad = np.zeros((n, 3))
        witness = np.full((n, 2), np.nan)
        if len(prepared) > 0:
            starts, ends = prepared.starts, prepared.ends
            euclid, closest_x, closest_y = point_segment_distances_xy(
                cfg[:, 0, None], cfg[:, 1, None], starts[:, 0], starts[:, 1], ends[:, 0],
                ends[:, 1])
            # upper bound: d_cp at the Euclidean closest points of the few nearest segments
            rows_n = np.arange(n)[:, None]
            nearest = _nearest_columns(euclid, NEAREST_FOR_BOUND)
            cos_t, sin_t = np.cos(cfg[:, 2])[:, None], np.sin(cfg[:, 2])[:, None]
            dx = closest_x[rows_n, nearest] - cfg[:, 0:1]
            dy = closest_y[rows_n, nearest] - cfg[:, 1:2]
            upper = reeds_shepp.point_distance_length_numpy(
                cos_t * dx + sin_t * dy, -sin_t * dx + cos_t * dy, r
            ).min(axis=1)
            bound = np.minimum(upper, self.max_radius)
            rows, cols = np.nonzero(euclid <= bound[:, None] + 1e-12)
            if rows.size:
                lengths, points, kinks = reeds_shepp.segment_distance_detailed_numpy(
                    cfg[rows], prepared.starts[cols], prepared.ends[cols], r
                )
                order = np.lexsort((lengths, rows))
                first = np.ones(order.size, dtype=bool)
                first[1:] = rows[order][1:] != rows[order][:-1]
                pick = order[first]
                better = lengths[pick] < radius[rows[pick]]
                pick = pick[better]
                who = rows[pick]
                radius[who] = lengths[pick]
                witness[who] = points[pick]
                if who.size:
                    grad[who] = reeds_shepp.segment_gradient(
                        cfg[who], prepared.starts[cols[pick]], prepared.ends[cols[pick]],
                        witness[who], kinks[pick], r,
                    )
        return self._collisions(cfg, prepared, radius, grad, witness)


def _nearest_columns(values: FloatArray, count: int) -> NDArray[np.intp]:
    """(N, min(count, M)) columns of the ``count`` least values of each row (N, M) (the first
    of equal ones): repeated argmins, several times faster than ``np.argpartition`` for the
    few columns the bound of :meth:`ReedsSheppMetric.free_radius` takes."""
    n, m = values.shape
    if count >= m:
        return np.broadcast_to(np.arange(m), (n, m))
    work = values.copy()
    rows = np.arange(n)
    out = np.empty((n, count), dtype=np.intp)
    for k in range(count):
        col = np.argmin(work, axis=1)
        out[:, k] = col
        work[rows, col] = np.inf
    return out


def metric_for_profile(
    profile: RobotProfile, turning_radius: float = 0.0, min_radius: float = -1.0
) -> BubbleMetric:
    """The bubble metric of a robot: diff-drive with R = 0, Reeds–Shepp otherwise."""
    if turning_radius <= 0.0:
        return DiffDriveMetric.for_profile(profile, min_radius=0.05 if min_radius < 0 else
                                           min_radius)
    metric = ReedsSheppMetric.for_profile(profile, turning_radius)
    if min_radius >= 0.0:
        metric = ReedsSheppMetric(turning_radius, metric.body_radius, min_radius)
    return metric


__all__ = [
    "FD_STEP",
    "BubbleMetric",
    "DiffDriveMetric",
    "MetricPaths",
    "ReedsSheppMetric",
    "metric_for_profile",
    "plotter_arm_distance",
    "rotating_robot_distance",
]
