"""The bubble band (thesis ch. 6, [Quinlan 93] generalised to the robot's own metric).

A band is a chain of bubbles ``B(p_i, r_i) = {q : d(p_i, q) <= r_i}`` whose radius is the free
distance at the centre in the robot's metric (:mod:`hilare_band.metrics`). Connected bubbles
(``d(p_i, p_{i+1}) <= r_i + r_{i+1}``, Prop. 6.3.1) contain the path between their centres
(Prop. 6.3.2), so a connected chain from start to goal gives a feasible collision-free path: the
concatenation of the paths ``[p_i, p_{i+1}]``.

Every movable centre feels (§6.4, eqs. 6.1-6.5):

* forward and backward connection potentials, convex parabolas whose zeros are the overlap and
  disconnection limits: ``P_f = (K_f/2)[d⁺ − (r_i + r_{i+1}) + ε_c][d⁺ − (r_i + r_{i+1}) + ε_o]``
  with gradient ``K_f[d⁺ − (r_i + r_{i+1}) + (ε_c + ε_o)/2] ∂d⁺/∂p_i`` (and P_b likewise);
* the contraction potential ``P_c = (K_c/2) d°²``, d° the distance from p_i to the point at the
  fraction ``r_{i−1}/(r_{i−1} + r_{i+1})`` of the path ``[p_{i−1}, p_{i+1}]`` (6.3);
* the repulsion ``P_r = (K_r/2)(r − d_c)² + (K_1/2)(1/r − 1/d_c)²`` for ``r <= d_c``, with force
  ``[K_r(d_c − r) + (K_1/r²)(1/r − 1/d_c)] ∂r/∂p_i``.

The connection forces are applied along the band's tangent (the direction from p_{i−1} to
p_{i+1}) only — our deviation: ``d_cc`` has a V-shaped kink in the heading and in the lateral
position at alignment, so the full gradient of an over-overlap push makes the bubbles turn
sideways instead of spacing out (seen on the T6.2 set-up: the band got 7 % longer). Spacing is
what (6.1)-(6.2) are about; shape stays with the contraction and the repulsion.

Centres move by the damped law (5.4) with the heading scaled by the metric's length per radian
(digest §9). The radii are constants in the gradients (digest §2.6, uncertain). Moves that would
shrink a bubble below ``R_min`` (§6.4: √2·R for Reeds–Shepp) or disconnect a connected pair are
refused (digest §9 "safety"). Then bubbles are inserted where neighbours near disconnection
(``d ≥ r_i + r_{i+1} − ε_c``, at the fraction ``r_i/(r_i + r_{i+1})`` of their path) and deleted
where they overlap too much (``d(p_{i−1}, p_{i+1}) <= r_{i−1} + r_{i+1} − ε_o``); ``ε_o > ε_c``
is the hysteresis (6.6). Loops (Fig. 6.9) are detected with the deletion test on non-adjacent
bubbles and cut only when the upper level allows it.

The initial band comes from a planner path that need not be feasible (§6.5, Figs. 6.10-6.11).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray
from hilare_band.dynamics import damped_step, step_bounds
from hilare_band.elastic_band import InfeasibleBandError, validate_path
from hilare_band.metrics import BubbleMetric, MetricPaths
from hilare_band.obstacles import ObstacleSet
from hilare_band.pieces import PathPiece, configurations_along, merge_pieces, sample_path

BoolArray = NDArray[np.bool_]

CONVERGENCE_WINDOW = 20
"""Updates over which the band length must stay still to be CONVERGED."""


class BubbleBandStatus(enum.Enum):
    """State of a bubble band."""

    INITIAL = "initial"
    OPTIMIZING = "optimizing"
    CONVERGED = "converged"
    DEFORMING = "deforming"
    BLOCKED = "blocked"
    NO_FEASIBLE_BAND = "no_feasible_band"


@dataclass(frozen=True)
class BubbleBandParams:
    """Tunables of the bubble band (digest §6 common set-up for R = 1, proposals).

    Attributes:
        forward_gain, backward_gain: K_f, K_b of the connection potentials.
        contraction_gain: K_c.
        repulsion_gain: K_r.
        barrier_gain: K_1 (K_r ≫ K_1, uncertain).
        connection_margin: ε_c [m] (6.1).
        overlap_margin: ε_o > ε_c [m] (6.2).
        influence_distance: d_c of the repulsion [m]; must exceed R_min.
        mass: μ; damping: k_ṗ; dt: band period [s]; max_force: bound of the total force.
        path_spacing: sampling of the planner path at creation [m].
        blocked_cycles: a bubble below R_min or a disconnected pair lasting this many
            updates makes the band BLOCKED.
        convergence_speed: CONVERGED when the band length changes slower than this over
            the last updates, with no insertion or deletion [m/s].
        cut_loops: the upper level allows cutting detected loops.
        heading_gain: K_h of an extra potential ``(K_h/2)(ρ·Δθ)²`` aligning each centre with
            the band's tangent (our addition, 0 = off: d_cc is nearly flat in heading along a
            straight band, which leaves S-shaped paths with short arcs between centres).
        max_bubbles: never more bubbles than this.
        enforce_stability: refuse a period above the Annex C.2 time constant μ/k_ṗ.
    """

    forward_gain: float = 1.0
    backward_gain: float = 1.0
    contraction_gain: float = 0.5
    repulsion_gain: float = 1.0
    barrier_gain: float = 0.01
    connection_margin: float = 0.05
    overlap_margin: float = 0.25
    influence_distance: float = 2.0
    mass: float = 1.0
    damping: float = 2.0
    dt: float = 0.05
    max_force: float = 5.0
    path_spacing: float = 0.1
    blocked_cycles: int = 10
    convergence_speed: float = 1e-3
    cut_loops: bool = False
    heading_gain: float = 0.0
    max_bubbles: int = 400
    enforce_stability: bool = True

    def __post_init__(self) -> None:
        for name in ("mass", "damping", "dt", "max_force", "path_spacing",
                     "convergence_speed", "influence_distance"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        for name in ("forward_gain", "backward_gain", "contraction_gain", "repulsion_gain",
                     "barrier_gain", "connection_margin", "heading_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if not (self.overlap_margin > self.connection_margin > 0.0):
            raise ValueError(
                "the hysteresis (6.6) needs overlap_margin > connection_margin > 0, got "
                f"ε_o = {self.overlap_margin!r}, ε_c = {self.connection_margin!r}"
            )
        if self.blocked_cycles < 1 or self.max_bubbles < 2:
            raise ValueError("blocked_cycles must be >= 1 and max_bubbles >= 2")
        if self.enforce_stability:
            stiffness = (self.forward_gain + self.backward_gain + self.contraction_gain
                         + self.repulsion_gain + self.heading_gain)
            bounds = step_bounds(self.mass, self.damping, stiffness)
            if self.dt > bounds.time_constant + 1e-12 or self.dt >= bounds.stable:
                raise ValueError(
                    f"dt = {self.dt} s breaks the Annex C.2 bounds (time constant μ/k_ṗ = "
                    f"{bounds.time_constant:.4g} s, stability limit {bounds.stable:.4g} s)"
                )

    @classmethod
    def for_turning_radius(cls, radius: float, **changes: float) -> BubbleBandParams:
        """The digest §6 set-up scaled to a turning radius R: ε_c = 0.05R, ε_o = 0.25R,
        d_c = 2R (other values as given in ``changes``)."""
        if not radius > 0.0:
            raise ValueError(f"radius must be > 0, got {radius!r}")
        values: dict[str, float] = {
            "connection_margin": 0.05 * radius,
            "overlap_margin": 0.25 * radius,
            "influence_distance": 2.0 * radius,
            "path_spacing": 0.1 * radius,
        }
        values.update(changes)
        return cls(**values)  # type: ignore[arg-type]


@dataclass(frozen=True)
class BubbleBandReport:
    """What one update did and how the band is.

    Attributes:
        status: state after the update.
        bubbles: number of bubbles.
        length: sum of the distances between successive centres [m].
        max_speed: fastest centre (scaled coordinates) [m/s].
        min_radius: smallest bubble radius [m].
        mean_radius: mean bubble radius [m].
        inserted, deleted: bubbles inserted/deleted by this update.
        refused: moves refused (R_min or connectivity).
        connected: every adjacent pair is connected.
        loops: detected loops as (i, j): bubbles i+1..j−1 can be cut.
    """

    status: BubbleBandStatus
    bubbles: int
    length: float
    max_speed: float
    min_radius: float
    mean_radius: float
    inserted: int
    deleted: int
    refused: int
    connected: bool
    loops: tuple[tuple[int, int], ...] = field(default_factory=tuple)


def path_configurations(path: ArrayLike, spacing: float, smoothing: float) -> FloatArray:
    """A planner path as configurations (K, 3) about ``spacing`` apart.

    A (K, 2) path gets headings from its tangent averaged over ``smoothing`` [m] on either side
    (the planner's corners are infeasible anyway; the band fixes them, §6.5); a (K, 3) path
    keeps its headings at the given vertices and interpolates between them.
    """
    arr = np.asarray(path, dtype=np.float64)
    pts = validate_path(arr)
    if arr.shape[1] == 3 and np.all(np.isfinite(arr)):
        keep = np.ones(arr.shape[0], dtype=bool)
        keep[1:] = np.hypot(*np.diff(arr[:, :2], axis=0).T) > 1e-9
        verts = arr[keep]
    else:
        verts = np.column_stack([pts, np.zeros(pts.shape[0])])
    seg = np.diff(verts[:, :2], axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    total = float(cum[-1])
    count = max(2, math.ceil(total / spacing) + 1)
    s = np.unique(np.concatenate([np.linspace(0.0, total, count), cum]))
    xy = np.column_stack([np.interp(s, cum, verts[:, 0]), np.interp(s, cum, verts[:, 1])])
    if arr.shape[1] == 3:
        unwrapped = np.unwrap(verts[:, 2])
        heading = np.interp(s, cum, unwrapped)
    else:
        ahead = np.column_stack([
            np.interp(np.minimum(s + smoothing, total), cum, verts[:, 0]),
            np.interp(np.minimum(s + smoothing, total), cum, verts[:, 1]),
        ])
        behind = np.column_stack([
            np.interp(np.maximum(s - smoothing, 0.0), cum, verts[:, 0]),
            np.interp(np.maximum(s - smoothing, 0.0), cum, verts[:, 1]),
        ])
        tangent = ahead - behind
        heading = np.arctan2(tangent[:, 1], tangent[:, 0])
    return np.column_stack([xy, np.mod(heading + math.pi, 2.0 * math.pi) - math.pi])


class BubbleBand:
    """A chain of bubbles in a metric, deformed by obstacles and optimised by internal forces.

    Build it with :meth:`from_path`; call :meth:`update` once per band period; give new
    obstacles with :meth:`set_obstacles`; let the executive consume the start with
    :meth:`advance_start`.
    """

    def __init__(
        self,
        centres: ArrayLike,
        metric: BubbleMetric,
        obstacles: ObstacleSet,
        params: Optional[BubbleBandParams] = None,
        movable: Optional[ArrayLike] = None,
    ) -> None:
        c = np.asarray(centres, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 3 or c.shape[0] < 2:
            raise ValueError(f"a band needs (n >= 2, 3) centres, got {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("bubble centres must be finite")
        self.params = params if params is not None else BubbleBandParams()
        self.metric = metric
        if not self.params.influence_distance > metric.minimum_radius:
            raise ValueError(
                f"influence_distance d_c = {self.params.influence_distance} must exceed R_min "
                f"= {metric.minimum_radius} (§6.4)"
            )
        self.centres = c.copy()
        n = c.shape[0]
        if movable is None:
            mov = np.ones(n, dtype=bool)
            mov[0] = mov[-1] = False
        else:
            mov = np.asarray(movable, dtype=bool).reshape(n).copy()
        self.movable = mov
        self.velocities = np.zeros((n, 3))
        self.status = BubbleBandStatus.INITIAL
        self.cycles = 0
        self._low_count = 0
        self.loops: tuple[tuple[int, int], ...] = ()
        self._history: list[tuple[float, int]] = []
        self._adjacent: Optional[FloatArray] = None
        self._skip_paths: Optional[MetricPaths] = None
        self._adjacent_paths: Optional[MetricPaths] = None
        self._set_prepared(obstacles)
        self._refresh_radii()

    # -- creation --------------------------------------------------------------------------

    @classmethod
    def from_path(
        cls,
        path: ArrayLike,
        metric: BubbleMetric,
        obstacles: ObstacleSet,
        params: Optional[BubbleBandParams] = None,
    ) -> BubbleBand:
        """The initial band of §6.5 (Figs. 6.10-6.11) along a planner path.

        The first bubble is the greatest one at the first configuration; the next centre is
        the last configuration of the path still inside the current bubble, and so on, until
        the goal is inside; a last immovable bubble is put on the goal. When the next
        configuration is already outside the bubble (a sharp corner), the centre is placed on
        the metric path towards it, inside the bubble (our addition).

        Raises:
            ValueError: malformed path.
            InfeasibleBandError: a centre would have a radius below R_min (the path runs
                through or too close to an obstacle) or the bubble count limit is reached.
        """
        p = params if params is not None else BubbleBandParams()
        prepared = metric.prepare(obstacles)
        configs = path_configurations(path, p.path_spacing, max(metric.angular_scale,
                                                                 p.path_spacing))
        r_min = metric.minimum_radius
        radii = metric.free_radius(configs, prepared).distance
        bad = np.flatnonzero(radii < r_min)
        centres = [configs[0]]
        r0 = float(radii[0])
        if r0 < r_min:
            raise InfeasibleBandError(
                f"the start {configs[0].round(3).tolist()} has free radius {r0:.3f} < R_min "
                f"{r_min:.3f}"
            )
        rad = [r0]
        k = 0
        last = configs.shape[0] - 1
        guard = 0
        while True:
            guard += 1
            if len(centres) > p.max_bubbles or guard > 10 * p.max_bubbles:
                raise InfeasibleBandError(
                    f"the path needs more than max_bubbles = {p.max_bubbles} bubbles"
                )
            here, r_here = centres[-1], rad[-1]
            rest = configs[k + 1:]
            inside = metric.distance(np.broadcast_to(here, rest.shape), rest) < r_here
            if inside[-1] and bool(np.all(inside)):
                break  # the goal is in the current bubble
            outside = np.flatnonzero(~inside)
            j = k + int(outside[0]) if outside.size else last  # last of the run inside
            if j > k:
                r_j = float(radii[j])
                if r_j < r_min:
                    where = configs[j]
                    raise InfeasibleBandError(
                        f"the path runs too close to an obstacle near ({where[0]:.3f}, "
                        f"{where[1]:.3f}): free radius {r_j:.3f} < R_min {r_min:.3f} "
                        f"({bad.size} of {configs.shape[0]} samples below R_min)"
                    )
                centres.append(configs[j])
                rad.append(r_j)
                k = j
                continue
            # the next sample is already outside: step towards it inside the current bubble
            target = configs[k + 1]
            d = float(metric.distance(here, target)[0])
            step = metric.interpolate(here, target, min(1.0, 0.9 * r_here / d))[0]
            r_step = float(metric.free_radius(step[None], prepared).distance[0])
            if r_step < r_min:
                raise InfeasibleBandError(
                    f"no bubble of radius >= R_min {r_min:.3f} reaches the path near "
                    f"({target[0]:.3f}, {target[1]:.3f})"
                )
            centres.append(step)
            rad.append(r_step)
        goal = configs[-1]
        r_goal = float(radii[-1])
        if r_goal < r_min:
            raise InfeasibleBandError(
                f"the goal {goal.round(3).tolist()} has free radius {r_goal:.3f} < R_min "
                f"{r_min:.3f}"
            )
        if float(metric.distance(centres[-1], goal)[0]) > 1e-9:
            centres.append(goal)
        movable = np.ones(len(centres), dtype=bool)
        movable[0] = movable[-1] = False
        return cls(np.array(centres), metric, obstacles, p, movable)

    # -- state -----------------------------------------------------------------------------

    def _set_prepared(self, obstacles: ObstacleSet) -> None:
        self.obstacles = obstacles
        self.prepared = self.metric.prepare(obstacles)

    def _refresh_radii(self) -> None:
        clear = self.metric.free_radius(self.centres, self.prepared)
        self.radii = clear.distance.copy()
        self.radius_gradients = clear.gradient.copy()

    @property
    def size(self) -> int:
        """Number of bubbles."""
        return int(self.centres.shape[0])

    def adjacent_distances(self) -> FloatArray:
        """(n−1,) distances between successive centres (cached between updates)."""
        if self._adjacent is None or self._adjacent.shape[0] != self.size - 1:
            self._adjacent = self.metric.distance(self.centres[:-1], self.centres[1:])
        return self._adjacent.copy()

    def is_connected(self) -> bool:
        """Every adjacent pair is connected (Prop. 6.3.1)."""
        d = self.adjacent_distances()
        return bool(np.all(d <= self.radii[:-1] + self.radii[1:] + 1e-9))

    def length(self) -> float:
        """Total length of the band's path, the sum of d(p_i, p_{i+1}) [m]."""
        return float(np.sum(self.adjacent_distances()))

    def pieces(self) -> list[PathPiece]:
        """The band's path as merged elementary pieces (arcs, segments, turns)."""
        out: list[PathPiece] = []
        for a, b in zip(self.centres[:-1], self.centres[1:], strict=True):
            out.extend(self.metric.pieces(a, b))
        return merge_pieces(out)

    def centre_positions(self) -> FloatArray:
        """(n,) arc length of the path at each centre [m]."""
        return np.concatenate([[0.0], np.cumsum(self.adjacent_distances())])

    def sample_path(self, spacing: float) -> FloatArray:
        """Configurations (K, 3) along the band's path about ``spacing`` apart."""
        return sample_path(self.pieces(), spacing)

    def containing_bubble_excess(self, configs: ArrayLike) -> FloatArray:
        """(K,) ``min_i d(q, p_i) − r_i``: <= 0 when q lies in the union of the bubbles."""
        q = np.atleast_2d(np.asarray(configs, dtype=np.float64))
        k, n = q.shape[0], self.size
        d = self.metric.distance(np.repeat(q, n, axis=0), np.tile(self.centres, (k, 1)))
        return np.asarray((d.reshape(k, n) - self.radii[None, :]).min(axis=1))

    # -- inputs ----------------------------------------------------------------------------

    def set_obstacles(self, obstacles: ObstacleSet) -> None:
        """New obstacles (perception): radii are recomputed and the band deforms (Fig. 6.14)."""
        self._set_prepared(obstacles)
        self._refresh_radii()
        if self.status is not BubbleBandStatus.BLOCKED:
            self.status = BubbleBandStatus.DEFORMING

    def set_start(self, config: ArrayLike) -> None:
        """The robot is at ``config``: the first bubble moves there (immovable).

        Raises:
            ValueError: a malformed configuration.
        """
        c = np.asarray(config, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"start must be a finite [x, y, theta], got {c.tolist()}")
        self.centres[0] = c
        self.velocities[0] = 0.0
        self.movable[0] = False
        self._adjacent = None
        self._refresh_radii()

    def advance_start(self, length: float, end_pose: Optional[ArrayLike] = None) -> FloatArray:
        """Fix the first ``length`` metres of the path for execution (§7.3, Fig. 7.11).

        The bubbles whose centre lies within the first ``length`` of the path are dropped and
        an immovable bubble is put at the configuration reached, ``p_1'``; its radius is the
        free radius there (at least ``r_1 − l`` by the triangle inequality, so the chain stays
        connected). Returns ``p_1'``.

        ``end_pose``, when given, is the configuration the executed part really ends at (a
        turn on the spot has no length but changes the heading).

        Raises:
            ValueError: ``length`` negative or beyond the end of the path.
        """
        pieces = self.pieces()
        total = float(sum(pc.abs_length for pc in pieces))
        if not (math.isfinite(length) and 0.0 <= length <= total + 1e-9):
            raise ValueError(f"advance length must be in [0, {total:.6g}], got {length!r}")
        new_start = self.centres[0].copy()
        travelled = 0.0
        for pc in pieces:
            ext = pc.abs_length
            if travelled + ext >= length - 1e-12:
                s = math.copysign(length - travelled, pc.length) if ext > 0 else 0.0
                new_start = configurations_along(pc, np.array([s]))[0]
                # turns on the spot at the very point keep their start heading
                break
            travelled += ext
            new_start = pc.end
        if end_pose is not None:
            end = np.asarray(end_pose, dtype=np.float64).reshape(-1)
            if end.shape != (3,) or not np.all(np.isfinite(end)):
                raise ValueError(f"end_pose must be a finite [x, y, theta], got {end.tolist()}")
            new_start = end.copy()
        positions = self.centre_positions()
        keep = positions > length + 1e-9
        keep[-1] = True
        centres = np.concatenate([new_start[None], self.centres[keep]])
        movable = np.concatenate([[False], self.movable[keep]])
        velocities = np.concatenate([np.zeros((1, 3)), self.velocities[keep]])
        if centres.shape[0] >= 2 and float(self.metric.distance(centres[0], centres[1])[0]) < 1e-9:
            centres, movable, velocities = centres[1:], movable[1:], velocities[1:]
            movable[0] = False
            if centres.shape[0] < 2:
                centres = np.concatenate([centres, centres])
                movable = np.array([False, False])
                velocities = np.zeros((2, 3))
        self.centres, self.movable, self.velocities = centres, movable, velocities
        self._adjacent = None
        self._refresh_radii()
        return new_start

    # -- update ----------------------------------------------------------------------------

    def _scaled(self, grad: FloatArray) -> FloatArray:
        """Gradient w.r.t. (x, y, θ) → w.r.t. the scaled coordinates (x, y, ρθ)."""
        out = grad.copy()
        out[..., 2] = grad[..., 2] / self.metric.angular_scale
        return out

    def _forces(self) -> tuple[FloatArray, FloatArray]:
        """Forces (n, 3) of (6.4) and the repulsion, in scaled coordinates (x, y, ρθ), and the
        current adjacent distances (n−1,). Zero on immovable bubbles."""
        p = self.params
        n = self.size
        force = np.zeros((n, 3))
        c, r = self.centres, self.radii
        if n < 3:
            return force, self.adjacent_distances()
        mid_margin = 0.5 * (p.connection_margin + p.overlap_margin)
        # barycentre of (6.3) on the path of the neighbours
        frac = r[:-2] / np.maximum(r[:-2] + r[2:], 1e-12)
        skip = self._skip_paths
        if (skip is not None and np.array_equal(skip.start, c[:-2])
                and np.array_equal(skip.goal, c[2:])):
            # the paths [p_{i−1}, p_{i+1}] of these very centres, solved by the last update's
            # safety check: interpolate along them without solving again
            bary = self.metric.interpolate_paths(skip, frac)
        else:
            bary = self.metric.interpolate(c[:-2], c[2:], frac)
        pairs_a = np.concatenate([c[:-1], c[1:-1]])
        pairs_b = np.concatenate([c[1:], bary])
        # only the partials the forces use: the connection terms act along the band (x, y of
        # both ends of a pair), the contraction on the whole of p_i (not on the barycentre);
        # nothing on immovable centres
        wanted_first = np.zeros((2 * n - 3, 3), dtype=bool)
        wanted_second = np.zeros((2 * n - 3, 3), dtype=bool)
        wanted_first[: n - 1, :2] = self.movable[:-1, None]
        wanted_second[: n - 1, :2] = self.movable[1:, None]
        wanted_first[n - 1:] = self.movable[1:-1, None]
        adjacent = self._adjacent_paths
        known = adjacent.length if (
            adjacent is not None and np.array_equal(adjacent.start, c[:-1])
            and np.array_equal(adjacent.goal, c[1:])) else None
        d_all, g_first, g_second = self.metric.distance_gradients(
            pairs_a, pairs_b, wanted_first, wanted_second, known=known
        )
        d_adj, d_bary = d_all[: n - 1], d_all[n - 1:]
        g_fwd = g_first[: n - 1]  # ∂d(p_i, p_{i+1})/∂p_i
        g_bwd = g_second[: n - 1]  # ∂d(p_i, p_{i+1})/∂p_{i+1}
        g_bary = g_first[n - 1:]
        i = np.arange(1, n - 1)
        forward = p.forward_gain * (d_adj[i] - (r[i] + r[i + 1]) + mid_margin)
        backward = p.backward_gain * (d_adj[i - 1] - (r[i - 1] + r[i]) + mid_margin)
        connection = -forward[:, None] * g_fwd[i] - backward[:, None] * g_bwd[i - 1]
        # along the band only: d_cc has a V-shaped kink in heading (and position) at
        # alignment, so pushing over-overlapping bubbles apart through the full gradient turns
        # them sideways (our deviation, see the module docstring)
        tangent = c[2:, :2] - c[:-2, :2]
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-12)[:, None]
        along = np.sum(connection[:, :2] * tangent, axis=1)
        f = np.zeros((n - 2, 3))
        f[:, :2] = along[:, None] * tangent
        f -= p.contraction_gain * d_bary[:, None] * g_bary
        ri = r[i]
        near = ri <= p.influence_distance
        safe = np.maximum(ri, 1e-6)
        push = p.repulsion_gain * (p.influence_distance - ri) + (p.barrier_gain / safe**2) * (
            1.0 / safe - 1.0 / p.influence_distance
        )
        f += np.where(near, push, 0.0)[:, None] * self.radius_gradients[i]
        if p.heading_gain > 0.0:
            # our addition: P_h = (K_h/2)(ρ Δθ)², Δθ from the band's tangent (or its reverse
            # for a centre driven backward), so that aligned centres join by straight lines
            tangent_angle = np.arctan2(tangent[:, 1], tangent[:, 0])
            # modulo π: the heading may be the tangent or its reverse
            delta = np.mod(c[1:-1, 2] - tangent_angle + 0.5 * math.pi, math.pi) - 0.5 * math.pi
            f[:, 2] -= p.heading_gain * self.metric.angular_scale**2 * delta
        f[:, 2] /= self.metric.angular_scale  # ∂/∂(ρθ) = (∂/∂θ)/ρ
        force[1:-1] = f
        force[~self.movable] = 0.0
        return force, d_adj

    def internal_and_external_forces(self) -> FloatArray:
        """(n, 3) forces of (6.4) and the repulsion on every centre (zero on fixed ones).

        Returned in scaled coordinates (x, y, ρθ).
        """
        return self._forces()[0]

    def update(self) -> BubbleBandReport:
        """One band period (digest §2.10): forces, damped move, safety, deletion, insertion.

        Batched metric calls per period: the forces' distance differences (along barycentre
        paths kept from the last update when the centres are still its own), the paths after
        the move (the safety check; their skip pairs are kept), insertion when needed, and
        one free-radius call.
        """
        p = self.params
        if self.status is BubbleBandStatus.BLOCKED:
            return self._report(0, 0, 0)
        self.cycles += 1
        rho = self.metric.angular_scale
        r_min = self.metric.minimum_radius
        old_c, old_r, old_g = self.centres.copy(), self.radii.copy(), self.radius_gradients.copy()
        force, d_before = self._forces()
        connected_before = d_before <= old_r[:-1] + old_r[1:] + 1e-9
        mov = self.movable
        scaled = old_c.copy()
        scaled[:, 2] *= rho
        new_scaled, new_v = damped_step(
            scaled[mov], self.velocities[mov], force[mov], p.dt, p.mass, p.damping, p.max_force
        )
        new_c = old_c.copy()
        new_c[mov, :2] = new_scaled[:, :2]
        new_c[mov, 2] = np.mod(new_scaled[:, 2] / rho + math.pi, 2.0 * math.pi) - math.pi
        velocities = self.velocities.copy()
        velocities[mov] = new_v
        clear = self.metric.free_radius(new_c, self.prepared)
        new_r, new_g = clear.distance.copy(), clear.gradient.copy()
        n = self.size
        # safety: refuse moves that shrink a bubble below R_min ...
        refuse = mov & (new_r < r_min) & (new_r < old_r)
        refused_total = 0
        d_adj, d_skip = d_before, np.zeros(max(n - 2, 0))
        for _ in range(n + 1):
            if np.any(refuse):
                refused_total += int(refuse.sum())
                new_c[refuse] = old_c[refuse]
                new_r[refuse] = old_r[refuse]
                new_g[refuse] = old_g[refuse]
                velocities[refuse] = 0.0
            # ... and moves that disconnect a pair connected before; the paths are kept: the
            # next update's barycentres lie on the skip pairs' ones
            paths = self.metric.shortest_paths(
                np.concatenate([new_c[:-1], new_c[:-2]]), np.concatenate([new_c[1:], new_c[2:]])
            )
            both = paths.length
            d_adj, d_skip = both[: n - 1], both[n - 1:]
            self._skip_paths = paths.take(slice(n - 1, None))
            self._adjacent_paths = paths.take(slice(0, n - 1))
            broken = connected_before & (d_adj > new_r[:-1] + new_r[1:] + 1e-9)
            ends = np.zeros(n, dtype=bool)
            ends[:-1] |= broken
            ends[1:] |= broken
            refuse = ends & mov & np.any(new_c != old_c, axis=1)
            if not np.any(refuse):
                break
        self.centres, self.radii, self.radius_gradients = new_c, new_r, new_g
        self.velocities = velocities
        self._adjacent = d_adj
        deleted = self._delete_pass(d_adj, d_skip)
        inserted = self._insert_pass()
        self.loops = self.detect_loops()
        if self.loops and p.cut_loops:
            i, j = self.loops[0]
            deleted += self.cut_loop(i, j)
            self.loops = self.detect_loops()
        # validity (§6.4): bubbles below R_min or disconnected pairs must not last
        d_adj = self.adjacent_distances()
        disconnected = bool(np.any(d_adj > self.radii[:-1] + self.radii[1:] + 1e-9))
        low = bool(np.any(self.radii < r_min))
        self._low_count = self._low_count + 1 if (low or disconnected) else 0
        if self._low_count >= p.blocked_cycles:
            self.status = BubbleBandStatus.BLOCKED
        else:
            length = float(np.sum(d_adj))
            self._history.append((length, inserted + deleted))
            del self._history[: -CONVERGENCE_WINDOW - 1]
            if self._settled(low or disconnected):
                self.status = BubbleBandStatus.CONVERGED
            elif self.status in (BubbleBandStatus.INITIAL, BubbleBandStatus.CONVERGED):
                self.status = BubbleBandStatus.OPTIMIZING
        return self._report(inserted, deleted, refused_total, d_adj)

    def _settled(self, low: bool) -> bool:
        """No insertion or deletion and a length rate below ``convergence_speed`` over the
        last :data:`CONVERGENCE_WINDOW` updates (the centres chatter at the sub-millimetre
        level where d_cc behaves like a square root, so their speed never vanishes)."""
        if low or len(self._history) <= CONVERGENCE_WINDOW:
            return False
        if any(changes for _, changes in self._history[1:]):
            return False
        rate = abs(self._history[-1][0] - self._history[0][0]) / (
            CONVERGENCE_WINDOW * self.params.dt
        )
        return rate < self.params.convergence_speed

    def _delete_pass(self, d_adj: FloatArray, d_skip: FloatArray) -> int:
        """Remove middle bubbles made redundant by their neighbours (ε_o test, greedy).

        ``d_adj``/``d_skip`` are d(p_i, p_{i+1}) and d(p_{i−1}, p_{i+1}) of the current centres;
        the adjacent distances after deletion follow from them without a new metric call.
        """
        n = self.size
        if n < 3:
            return 0
        r = self.radii
        test = d_skip <= r[:-2] + r[2:] - self.params.overlap_margin
        remove = np.zeros(n, dtype=bool)
        last = -2
        for i in (np.flatnonzero(test) + 1).tolist():
            if self.movable[i] and i - last >= 2:
                remove[i] = True
                last = i
        count = int(remove.sum())
        if count:
            adj = d_adj.copy()
            gone = np.flatnonzero(remove)
            adj[gone - 1] = d_skip[gone - 1]  # pair (i−1, i+1) replaces (i−1, i) ...
            keep_pairs = np.ones(n - 1, dtype=bool)
            keep_pairs[gone] = False  # ... and (i, i+1) disappears
            self._keep(~remove)
            self._adjacent = adj[keep_pairs]
        return count

    def _insert_pass(self) -> int:
        """Insert bubbles between neighbours close to disconnection (ε_c test, §6.5)."""
        p = self.params
        c, r = self.centres, self.radii
        d = self.adjacent_distances()
        need = np.flatnonzero(d >= r[:-1] + r[1:] - p.connection_margin)
        room = p.max_bubbles - self.size
        if need.size == 0 or room <= 0:
            return 0
        need = need[:room]
        frac = r[need] / np.maximum(r[need] + r[need + 1], 1e-12)
        new_c = self.metric.interpolate(c[need], c[need + 1], frac)
        clear = self.metric.free_radius(new_c, self.prepared)
        ok = clear.distance >= self.metric.minimum_radius
        if not np.any(ok):
            return 0
        sel = need[ok]
        where = sel + 1
        # the new bubble splits its pair's path exactly: d·f and d·(1 − f)
        split = np.empty(2 * sel.size)
        split[0::2] = d[sel] * frac[ok]
        split[1::2] = d[sel] * (1.0 - frac[ok])
        adj = np.delete(d, sel)
        adj = np.insert(adj, np.repeat(sel - np.arange(sel.size), 2), split)
        self.centres = np.insert(self.centres, where, new_c[ok], axis=0)
        self.radii = np.insert(self.radii, where, clear.distance[ok])
        self.radius_gradients = np.insert(self.radius_gradients, where, clear.gradient[ok],
                                          axis=0)
        self.movable = np.insert(self.movable, where, True)
        self.velocities = np.insert(self.velocities, where, np.zeros((int(ok.sum()), 3)), axis=0)
        self._adjacent = adj
        return int(ok.sum())

    def _keep(self, keep: BoolArray) -> None:
        self._adjacent = None
        self.centres = self.centres[keep]
        self.radii = self.radii[keep]
        self.radius_gradients = self.radius_gradients[keep]
        self.movable = self.movable[keep]
        self.velocities = self.velocities[keep]

    def detect_loops(self) -> tuple[tuple[int, int], ...]:
        """Pairs (i, j), j >= i+3, with ``d(p_i, p_j) <= r_i + r_j − ε_o`` (Fig. 6.9).

        The bubbles i+1..j−1 form a loop that :meth:`cut_loop` may remove. The Euclidean
        distance (a lower bound of both metrics) screens the pairs first.
        """
        n = self.size
        if n < 4:
            return ()
        c, r = self.centres, self.radii
        limit = r[:, None] + r[None, :] - self.params.overlap_margin
        euclid = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
        ii, jj = np.nonzero(np.triu(euclid <= limit, k=3))
        if ii.size == 0:
            return ()
        d = self.metric.distance(c[ii], c[jj])
        hit = d <= limit[ii, jj]
        loops = sorted(zip(ii[hit].tolist(), jj[hit].tolist(), strict=True),
                       key=lambda ij: (-(ij[1] - ij[0]), ij[0]))
        return tuple((int(a), int(b)) for a, b in loops)

    def cut_loop(self, i: int, j: int) -> int:
        """Delete the bubbles i+1..j−1 of a detected loop; returns how many were removed.

        Raises:
            ValueError: (i, j) is not a detected loop.
        """
        if (i, j) not in self.detect_loops():
            raise ValueError(f"({i}, {j}) is not a detected loop")
        keep = np.ones(self.size, dtype=bool)
        keep[i + 1: j] = False
        self._keep(keep)
        return j - i - 1

    def _report(
        self, inserted: int, deleted: int, refused: int, d_adj: Optional[FloatArray] = None
    ) -> BubbleBandReport:
        if d_adj is None:
            d_adj = self.adjacent_distances()
        speed = float(np.max(np.linalg.norm(self.velocities, axis=1))) if self.size else 0.0
        return BubbleBandReport(
            status=self.status,
            bubbles=self.size,
            length=float(np.sum(d_adj)),
            max_speed=speed,
            min_radius=float(np.min(self.radii)),
            mean_radius=float(np.mean(self.radii)),
            inserted=inserted,
            deleted=deleted,
            refused=refused,
            connected=bool(np.all(d_adj <= self.radii[:-1] + self.radii[1:] + 1e-9)),
            loops=self.loops,
        )

    def run(self, max_cycles: int) -> BubbleBandReport:
        """Update until CONVERGED or BLOCKED, at most ``max_cycles`` times."""
        if max_cycles < 1:
            raise ValueError(f"max_cycles must be >= 1, got {max_cycles}")
        report = self.update()
        for _ in range(max_cycles - 1):
            if report.status in (BubbleBandStatus.CONVERGED, BubbleBandStatus.BLOCKED):
                break
            report = self.update()
        return report


__all__ = [
    "BubbleBand",
    "BubbleBandParams",
    "BubbleBandReport",
    "BubbleBandStatus",
    "InfeasibleBandError",
    "path_configurations",
]
