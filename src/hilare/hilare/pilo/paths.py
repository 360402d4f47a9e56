"""Trajectories for the pilot from a polyline (a planner's path) or from a YAML/JSON list.

**Corner blends** (our construction; [K] §2.2.1 only says the pilot takes segments, arcs,
clothoids and anticlothoids [Fleury 95]). A polyline's interior vertex V with deflection φ
(heading change, left > 0) is replaced by a symmetric blend: a clothoid from κ = 0 to ±1/R, an
arc of radius R, and an anticlothoid back to 0. The clothoids turn ``clothoid_fraction``·φ
together (each of length Ls = fraction·|φ|·R, since a clothoid from 0 to 1/R over Ls turns by
Ls/(2R)); the arc turns the rest. Without clothoids it is the plain arc. The blend is tangent to
both legs at the distance T = R·T₁(φ) from V, T₁ being the unit blend's ``y_end / sin φ``
(symmetry about the bisector).

**Corner cut**: the blend passes at the distance R·c₁(φ) from V, c₁ the distance from V to the
unit blend's midpoint (its apex, on the bisector). For the plain arc this is
R·(1/cos(φ/2) − 1); the clothoids push the arc inward, adding their shift p ≈ Ls²/(24R) over
cos(φ/2). :attr:`CornerBlend.corner_cut` is that exact distance, so the trajectory never passes
farther than it from the vertex.

**Radius per corner**: R = corner_radius, lowered when the blend would use more than half of a
shared leg (the whole of the first or last leg) or cut the corner by more than
``max_corner_cut``. Below ``MIN_BLEND_RADIUS`` (a reversal, a very short leg) the corner becomes
a :class:`Turn` on the spot at V: Hilare2's zero turning radius makes that exact.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import IDENTITY, FloatArray, Pose2D, wrap_angle
from hilare.pilo.primitives import Anticlothoid, Arc, Clothoid, Line, Primitive, Turn
from hilare.pilo.trajectory import Trajectory

DEFAULT_CORNER_RADIUS = 0.5
"""[m]; with Hilare2's ω_max = 0.8 rad/s the arc's speed limit ω_max·R is its v_max, 0.4 m/s."""
DEFAULT_CLOTHOID_FRACTION = 0.5
"""Share of each corner's deflection turned along its two clothoids."""
MIN_BLEND_RADIUS = 0.01
"""[m] below this a corner is turned on the spot."""
REPEAT_TOLERANCE = 1e-6
"""[m] consecutive points closer than this are one point."""
STRAIGHT_TOLERANCE = 1e-9
"""[rad] smaller deflections are no corner."""
HEADING_TOLERANCE = 1e-6
"""[rad] smaller heading differences need no turn on the spot."""
MIN_LINE = 1e-9
"""[m] shorter leftovers of a leg are dropped."""

PoseInput = Union[Sequence[Pose2D], Sequence[Sequence[float]], ArrayLike]


@dataclass(frozen=True)
class CornerBlend:
    """How one interior vertex of a polyline is passed.

    Attributes:
        index: index of the vertex in the cleaned polyline (repeats dropped).
        vertex: (x, y) of the vertex [m].
        deflection: heading change at the vertex, in (−π, π] [rad].
        radius: radius of the blend's arc [m]; 0 when the corner is a turn on the spot.
        tangent_distance: distance from the vertex to where the blend leaves each leg [m].
        corner_cut: distance from the vertex to the blend [m] (0 for a turn on the spot).
        pieces: the primitives replacing the corner.
    """

    index: int
    vertex: tuple[float, float]
    deflection: float
    radius: float
    tangent_distance: float
    corner_cut: float
    pieces: tuple[Primitive, ...]


def _unit_blend(deflection: float, fraction: float) -> tuple[float, float]:
    """Tangent distance T₁ and corner cut c₁ of the radius-1 blend."""
    pieces = _blend_pieces(deflection, 1.0, fraction)
    unit = Trajectory(IDENTITY, pieces)
    end = unit.end_pose
    tangent = end.y / math.sin(deflection)  # symmetric blend: end = V + T·(cos φ, sin φ)
    apex = unit.pose_at(0.5 * unit.length)
    cut = math.hypot(apex.x - tangent, apex.y)
    return tangent, cut


def _blend_pieces(deflection: float, radius: float, fraction: float) -> list[Primitive]:
    sign = math.copysign(1.0, deflection)
    kappa = sign / radius
    spiral = fraction * abs(deflection) * radius  # Ls: each clothoid turns fraction·φ/2
    arc_angle = (1.0 - fraction) * deflection
    pieces: list[Primitive] = []
    if spiral > 0.0:
        pieces.append(Clothoid(spiral, 0.0, kappa))
    if abs(arc_angle) > 0.0:
        pieces.append(Arc(radius, arc_angle))
    if spiral > 0.0:
        pieces.append(Anticlothoid(spiral, kappa, 0.0))
    return pieces


def _clean_points(poses: PoseInput) -> tuple[FloatArray, Optional[FloatArray]]:
    """Distinct consecutive points (n, 2) and their headings (None when none were given)."""
    if isinstance(poses, (str, bytes, Mapping)):
        raise ValueError("trajectory_from_poses: expected a sequence of poses or an array")
    items: Any = poses if isinstance(poses, np.ndarray) else list(poses)  # type: ignore[arg-type]
    if len(items) and all(isinstance(p, Pose2D) for p in items):
        arr = np.array([[p.x, p.y, p.theta] for p in items], dtype=np.float64)
    else:
        try:
            arr = np.asarray(items, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"trajectory_from_poses: poses are not numbers ({exc})") from exc
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(
            f"trajectory_from_poses: poses must have shape (n, 2) or (n, 3), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise ValueError(f"trajectory_from_poses: pose {bad} is not finite: {arr[bad].tolist()}")
    if arr.shape[0] < 2:
        raise ValueError(f"trajectory_from_poses: needs at least 2 points, got {arr.shape[0]}")
    keep = [0]
    for i in range(1, arr.shape[0]):
        if math.dist(arr[i, :2], arr[keep[-1], :2]) > REPEAT_TOLERANCE:
            keep.append(i)
    if len(keep) < 2:
        raise ValueError(
            "trajectory_from_poses: all points coincide (within "
            f"{REPEAT_TOLERANCE} m): no path to follow"
        )
    points = arr[keep, :2]
    if arr.shape[1] == 2:
        return points, None
    headings = arr[keep, 2].copy()
    headings[-1] = arr[-1, 2]  # a dropped repeat of the last point carries the goal heading
    return points, headings


def _check_fraction(value: float) -> float:
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
        raise ValueError(f"clothoid_fraction must be in [0, 1], got {value!r}")
    return float(value)


def _check_positive(name: str, value: Any, allow_none: bool = False) -> Optional[float]:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not (
        isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0
    ):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def corner_blends(
    points: ArrayLike,
    corner_radius: float = DEFAULT_CORNER_RADIUS,
    use_clothoids: bool = True,
    clothoid_fraction: float = DEFAULT_CLOTHOID_FRACTION,
    max_corner_cut: Optional[float] = None,
) -> list[CornerBlend]:
    """The blend of every interior vertex of a polyline of distinct points (n, 2) (module
    docstring). Collinear vertices get no entry.

    Raises:
        ValueError: bad radius, fraction or cut bound; points not (n ≥ 2, 2) or repeated.
    """
    radius = _check_positive("corner_radius", corner_radius)
    assert radius is not None
    cut_bound = _check_positive("max_corner_cut", max_corner_cut, allow_none=True)
    fraction = _check_fraction(clothoid_fraction) if use_clothoids else 0.0
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(
            f"corner_blends: points must be finite, shape (n >= 2, 2), got {pts.shape}"
        )
    legs = np.diff(pts, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lengths <= REPEAT_TOLERANCE):
        raise ValueError("corner_blends: consecutive points must be distinct")
    headings = np.arctan2(legs[:, 1], legs[:, 0])
    last_leg = lengths.size - 1
    blends = []
    for j in range(1, pts.shape[0] - 1):
        deflection = wrap_angle(float(headings[j] - headings[j - 1]))
        if deflection == -math.pi:
            deflection = math.pi
        if abs(deflection) < STRAIGHT_TOLERANCE:
            continue
        vertex = (float(pts[j, 0]), float(pts[j, 1]))
        # each blend may use half of a leg it shares with another vertex, a whole end leg
        room = min(
            lengths[j - 1] * (1.0 if j - 1 == 0 else 0.5),
            lengths[j] * (1.0 if j == last_leg else 0.5),
        )
        r = 0.0
        if abs(deflection) < math.pi - 1e-6:
            unit_tangent, unit_cut = _unit_blend(deflection, fraction)
            r = min(radius, room / unit_tangent)
            if cut_bound is not None and unit_cut > 0.0:
                r = min(r, cut_bound / unit_cut)
        if r < MIN_BLEND_RADIUS:
            blends.append(CornerBlend(j, vertex, deflection, 0.0, 0.0, 0.0, (Turn(deflection),)))
            continue
        blends.append(
            CornerBlend(
                j,
                vertex,
                deflection,
                r,
                r * unit_tangent,
                r * unit_cut,
                tuple(_blend_pieces(deflection, r, fraction)),
            )
        )
    return blends


def trajectory_from_poses(
    poses: PoseInput,
    corner_radius: float = DEFAULT_CORNER_RADIUS,
    use_clothoids: bool = True,
    *,
    clothoid_fraction: float = DEFAULT_CLOTHOID_FRACTION,
    max_corner_cut: Optional[float] = None,
    turn_to_headings: bool = True,
) -> Trajectory:
    """A forward trajectory along a polyline: lines joined by corner blends (module docstring).

    Args:
        poses: :class:`Pose2D` items, or an (n, 2) array of points, or (n, 3) with headings.
        corner_radius: radius of the blends' arcs [m] (lowered at tight corners).
        use_clothoids: clothoid–arc–anticlothoid blends (curvature-continuous, so the robot
            does not slow down at the junctions); False: plain arcs.
        clothoid_fraction: share of a corner's deflection turned along its clothoids.
        max_corner_cut: when given, no corner is cut by more than this [m].
        turn_to_headings: with headings given, turn on the spot at the start from the first
            heading to the first leg's, and at the end from the last leg's to the last heading.

    Raises:
        ValueError: fewer than 2 distinct points, a non-finite value, a bad shape or option.
    """
    points, headings = _clean_points(poses)
    blends = {b.index: b for b in corner_blends(points, corner_radius, use_clothoids,
                                                clothoid_fraction, max_corner_cut)}
    legs = np.diff(points, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    leg_headings = np.arctan2(legs[:, 1], legs[:, 0])
    pieces: list[Primitive] = []
    start_heading = float(leg_headings[0])
    if headings is not None and turn_to_headings:
        start_heading = float(headings[0])
        turn = wrap_angle(float(leg_headings[0]) - start_heading)
        if abs(turn) > HEADING_TOLERANCE:
            pieces.append(Turn(turn))
    for i, length in enumerate(lengths.tolist()):
        before = blends.get(i)
        after = blends.get(i + 1)
        line = length - (before.tangent_distance if before else 0.0) - (
            after.tangent_distance if after else 0.0)
        if line > MIN_LINE:
            pieces.append(Line(line))
        if after is not None:
            pieces.extend(after.pieces)
    if headings is not None and turn_to_headings:
        turn = wrap_angle(float(headings[-1]) - float(leg_headings[-1]))
        if abs(turn) > HEADING_TOLERANCE:
            pieces.append(Turn(turn))
    start = Pose2D(float(points[0, 0]), float(points[0, 1]), start_heading)
    return Trajectory(start, pieces)


# --- dictionaries (YAML / JSON) ---------------------------------------------------------------
_FIELDS: dict[str, dict[str, str]] = {
    # kind -> {accepted key: constructor argument}
    "line": {"length": "length", "reverse": "reverse"},
    "arc": {"radius": "radius", "angle": "angle", "reverse": "reverse"},
    "clothoid": {"length": "length", "k0": "curvature_start", "k1": "curvature_end",
                 "curvature_start": "curvature_start", "curvature_end": "curvature_end",
                 "reverse": "reverse"},
    "turn": {"angle": "angle"},
}
_FIELDS["anticlothoid"] = _FIELDS["clothoid"]
_SCALAR_KEY = {"line": "length", "turn": "angle"}
_CONSTRUCTORS: dict[str, Any] = {
    "line": Line, "arc": Arc, "clothoid": Clothoid, "anticlothoid": Anticlothoid, "turn": Turn,
}


def primitive_from_dict(item: Mapping[str, Any]) -> Primitive:
    """One primitive from ``{line: 6.0}``, ``{line: {length: 6, reverse: true}}``,
    ``{arc: {radius, angle}}``, ``{clothoid: {length, k0, k1}}``, ``{anticlothoid: {length,
    k0, k1 = 0}}`` or ``{turn: angle}`` (angles in radians; ``reverse`` optional).

    Raises:
        ValueError: not a one-key mapping, unknown kind or key, missing or bad value.
    """
    if not isinstance(item, Mapping) or len(item) != 1:
        raise ValueError(f"expected a mapping with one key among {sorted(_CONSTRUCTORS)}")
    (kind, value), = item.items()
    if kind not in _CONSTRUCTORS:
        raise ValueError(f"unknown primitive {kind!r} (known: {', '.join(sorted(_CONSTRUCTORS))})")
    fields = _FIELDS[kind]
    if not isinstance(value, Mapping):
        if kind not in _SCALAR_KEY:
            raise ValueError(f"{kind} needs a mapping of {', '.join(sorted(fields))}")
        value = {_SCALAR_KEY[kind]: value}
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise ValueError(f"{kind}: unknown keys {unknown} (accepted: {sorted(fields)})")
    kwargs = {fields[key]: v for key, v in value.items()}
    required = {"line": ("length",), "arc": ("radius", "angle"),
                "clothoid": ("length", "curvature_start", "curvature_end"),
                "anticlothoid": ("length", "curvature_start"), "turn": ("angle",)}[kind]
    missing = [name for name in required if name not in kwargs]
    if missing:
        raise ValueError(f"{kind}: missing {', '.join(missing)}")
    primitive: Primitive = _CONSTRUCTORS[kind](**kwargs)
    return primitive


def trajectory_from_dicts(items: Sequence[Mapping[str, Any]], start: Pose2D = IDENTITY
                          ) -> Trajectory:
    """A trajectory from a list of :func:`primitive_from_dict` entries, starting at ``start``.

    Raises:
        ValueError: an empty or non-list input, or a bad entry (the message names it).
    """
    if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Sequence):
        raise ValueError("trajectory_from_dicts: expected a list of primitives")
    if not items:
        raise ValueError("trajectory_from_dicts: the list of primitives is empty")
    pieces = []
    for index, item in enumerate(items):
        try:
            pieces.append(primitive_from_dict(item))
        except (ValueError, TypeError) as exc:
            raise ValueError(f"trajectory_from_dicts: entry {index} ({item!r}): {exc}") from exc
    return Trajectory(start, pieces)


def trajectory_to_dicts(trajectory: Trajectory) -> list[dict[str, Any]]:
    """The pieces of ``trajectory`` as :func:`trajectory_from_dicts` reads them."""
    return [piece.to_dict() for piece in trajectory.pieces]
