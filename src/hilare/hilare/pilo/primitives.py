"""The pilot's four primitive types, plus the on-the-spot turn ([K] §2.2.1, Fig. 2.1).

[K] §2.2.1 (digest ``seed-part1-avoid.md`` §4.2): the pilot parameterises segments, arcs,
clothoids and anticlothoids [Fleury 95]; S. Fleury's pilot also handles cusps, hence the
``reverse`` flag of every path piece. Hilare2 turns on the spot (zero turning radius, [K] §1.5),
hence :class:`Turn`.

Conventions (ours, stated once here):

* ``s`` (or ``u`` inside one piece) is the **travelled** distance [m], always increasing, also
  when the robot backs up.
* The curvature κ(u) = dθ/du is the heading change per travelled metre [rad/m], left
  (counter-clockwise) positive. An arc's ``angle`` is its heading change, whichever the
  direction of travel.
* A piece with ``reverse=True`` moves the robot backwards: dp/du = −(cos θ, sin θ). So the
  signed speed is v = −|v| and ω = κ·|v|.

Geometry of a piece in its own start frame (θ(0) = 0), with σ = −1 when reversing, else +1:

    θ(u) = κ0·u + c·u²/2 ,   c = (κ1 − κ0)/L   (linear curvature: clothoid; c = 0: line, arc)
    x(u) + i·y(u) = σ ∫₀ᵘ exp(i·θ(w)) dw

Lines and arcs have closed forms. A clothoid's integral is the Fresnel integral; it is computed
by 8-point Gauss–Legendre quadrature on sub-intervals where θ changes by at most
``CLOTHOID_PANEL_HEADING`` rad, which is accurate to ~1e-12 m (far better than the 1e-6 m asked).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray

CLOTHOID_PANEL_HEADING = 0.25
"""Largest heading change [rad] over one quadrature panel of a clothoid."""
GAUSS_ORDER = 8
"""Gauss–Legendre nodes per panel (exact for polynomials of degree 15)."""

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(GAUSS_ORDER)


def _number(owner: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{owner}: {name} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{owner}: {name} must be finite, got {value!r}")
    return number


def _positive(owner: str, name: str, value: Any) -> float:
    number = _number(owner, name, value)
    if number <= 0.0:
        raise ValueError(f"{owner}: {name} must be > 0, got {value!r}")
    return number


def _nonzero(owner: str, name: str, value: Any) -> float:
    number = _number(owner, name, value)
    if number == 0.0:
        raise ValueError(f"{owner}: {name} must not be 0")
    return number


def _flag(owner: str, name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{owner}: {name} must be true or false, got {value!r}")
    return bool(value)


def _as_distances(u: ArrayLike) -> FloatArray:
    return np.atleast_1d(np.asarray(u, dtype=np.float64))


class PathPiece:
    """What the pieces that move the robot along a path share (not a Turn).

    Subclasses are frozen dataclasses with at least ``length`` and ``reverse``.
    """

    length: float
    reverse: bool

    if TYPE_CHECKING:  # fields of Clothoid, properties of Line and Arc (no descriptor here)

        @property
        def curvature_start(self) -> float:
            """κ at the start of the piece [rad/m]."""

        @property
        def curvature_end(self) -> float:
            """κ at the end of the piece [rad/m]."""

    @property
    def direction(self) -> float:
        """σ: +1 forward, −1 when backing up."""
        return -1.0 if self.reverse else 1.0

    @property
    def curvature_rate(self) -> float:
        """dκ/du [rad/m²], constant over the piece."""
        return (self.curvature_end - self.curvature_start) / self.length

    @property
    def heading_change(self) -> float:
        """θ(L) − θ(0) = κ0·L + c·L²/2 [rad]."""
        return 0.5 * (self.curvature_start + self.curvature_end) * self.length

    def curvature(self, u: ArrayLike) -> FloatArray:
        """κ(u) = κ0 + c·u at travelled distances ``u`` from the piece's start [rad/m]."""
        return self.curvature_start + self.curvature_rate * _as_distances(u)

    def local_poses(self, u: ArrayLike) -> FloatArray:
        """Poses (n, 3) ``[x, y, θ]`` at distances ``u`` (0 ≤ u ≤ L), in the start frame."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """The piece as one entry of :func:`hilare.pilo.paths.trajectory_from_dicts`."""
        raise NotImplementedError


@dataclass(frozen=True)
class Line(PathPiece):
    """A straight segment of ``length`` [m]."""

    length: float
    reverse: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _positive("Line", "length", self.length))
        object.__setattr__(self, "reverse", _flag("Line", "reverse", self.reverse))

    @property
    def curvature_start(self) -> float:
        """0 on a line."""
        return 0.0

    @property
    def curvature_end(self) -> float:
        """0 on a line."""
        return 0.0

    def local_poses(self, u: ArrayLike) -> FloatArray:
        """Closed form: (σu, 0, 0)."""
        dist = _as_distances(u)
        return np.stack([self.direction * dist, np.zeros_like(dist), np.zeros_like(dist)], 1)

    def to_dict(self) -> dict[str, Any]:
        """``{line: {length, reverse}}``."""
        return {"line": {"length": self.length, "reverse": self.reverse}}


@dataclass(frozen=True)
class Arc(PathPiece):
    """A circular arc of ``radius`` [m] turning the heading by ``angle`` [rad] (left > 0)."""

    radius: float
    angle: float
    reverse: bool = False
    length: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive("Arc", "radius", self.radius))
        object.__setattr__(self, "angle", _nonzero("Arc", "angle", self.angle))
        object.__setattr__(self, "reverse", _flag("Arc", "reverse", self.reverse))
        object.__setattr__(self, "length", self.radius * abs(self.angle))

    @property
    def curvature_start(self) -> float:
        """κ = ±1/R, the sign of ``angle``."""
        return math.copysign(1.0 / self.radius, self.angle)

    @property
    def curvature_end(self) -> float:
        """κ = ±1/R."""
        return self.curvature_start

    @property
    def curvature_rate(self) -> float:
        """0 on an arc."""
        return 0.0

    @property
    def heading_change(self) -> float:
        """``angle``."""
        return self.angle

    def local_poses(self, u: ArrayLike) -> FloatArray:
        """Closed form: θ = κu, x = σ sin(κu)/κ, y = σ (1 − cos κu)/κ = σ 2 sin²(κu/2)/κ."""
        dist = _as_distances(u)
        kappa = self.curvature_start
        theta = kappa * dist
        x = np.sin(theta) / kappa
        y = 2.0 * np.sin(0.5 * theta) ** 2 / kappa
        return np.stack([self.direction * x, self.direction * y, theta], 1)

    def to_dict(self) -> dict[str, Any]:
        """``{arc: {radius, angle, reverse}}``."""
        return {"arc": {"radius": self.radius, "angle": self.angle, "reverse": self.reverse}}


@dataclass(frozen=True)
class Clothoid(PathPiece):
    """A piece whose curvature changes linearly from ``curvature_start`` to ``curvature_end``
    [rad/m] over ``length`` [m] (Euler spiral, [Fleury 95])."""

    length: float
    curvature_start: float
    curvature_end: float
    reverse: bool = False

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "length", _positive(owner, "length", self.length))
        k0 = _number(owner, "curvature_start", self.curvature_start)
        k1 = _number(owner, "curvature_end", self.curvature_end)
        if k0 == k1:
            raise ValueError(
                f"{owner}: curvature_start == curvature_end ({k0!r}): use a Line or an Arc"
            )
        object.__setattr__(self, "curvature_start", k0)
        object.__setattr__(self, "curvature_end", k1)
        object.__setattr__(self, "reverse", _flag(owner, "reverse", self.reverse))

    @property
    def is_anticlothoid(self) -> bool:
        """True when |κ| decreases along the piece (the curve opens up)."""
        return abs(self.curvature_end) < abs(self.curvature_start)

    def local_poses(self, u: ArrayLike) -> FloatArray:
        """Fresnel integral by panel-wise Gauss–Legendre quadrature from the nearest knot."""
        dist = _as_distances(u)
        knots, positions = _clothoid_table(self.length, self.curvature_start, self.curvature_end)
        panel = np.clip(np.searchsorted(knots, dist, side="right") - 1, 0, knots.size - 2)
        start = knots[panel]
        rate = self.curvature_rate
        half = 0.5 * (dist - start)
        nodes = start[:, None] + half[:, None] * (_GAUSS_NODES[None, :] + 1.0)
        theta_nodes = self.curvature_start * nodes + 0.5 * rate * nodes**2
        x = positions[panel, 0] + half * (np.cos(theta_nodes) @ _GAUSS_WEIGHTS)
        y = positions[panel, 1] + half * (np.sin(theta_nodes) @ _GAUSS_WEIGHTS)
        theta = self.curvature_start * dist + 0.5 * rate * dist**2
        return np.stack([self.direction * x, self.direction * y, theta], 1)

    def to_dict(self) -> dict[str, Any]:
        """``{clothoid: {length, k0, k1, reverse}}``."""
        return {
            "clothoid": {
                "length": self.length,
                "k0": self.curvature_start,
                "k1": self.curvature_end,
                "reverse": self.reverse,
            }
        }


@dataclass(frozen=True)
class Anticlothoid(Clothoid):
    """A clothoid whose |curvature| decreases, by default down to 0 (the exit of a turn)."""

    curvature_end: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        k0, k1 = self.curvature_start, self.curvature_end
        if not (abs(k1) < abs(k0) and k0 * k1 >= 0.0):
            raise ValueError(
                f"Anticlothoid: |curvature| must decrease toward 0 without changing sign, "
                f"got {k0!r} -> {k1!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """``{anticlothoid: {length, k0, k1, reverse}}``."""
        return {"anticlothoid": super().to_dict()["clothoid"]}


@dataclass(frozen=True)
class Turn:
    """A rotation on the spot by ``angle`` [rad] (left > 0): Hilare2's zero turning radius."""

    angle: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "angle", _nonzero("Turn", "angle", self.angle))

    @property
    def length(self) -> float:
        """A turn travels no distance."""
        return 0.0

    @property
    def reverse(self) -> bool:
        """A turn has no travel direction (the sign of ``angle`` says which way)."""
        return False

    @property
    def heading_change(self) -> float:
        """``angle``."""
        return self.angle

    def to_dict(self) -> dict[str, Any]:
        """``{turn: {angle}}``."""
        return {"turn": {"angle": self.angle}}


Primitive = Union[Line, Arc, Clothoid, Turn]
"""Any piece of a :class:`~hilare.pilo.trajectory.Trajectory`."""


@lru_cache(maxsize=1024)
def _clothoid_table(length: float, k0: float, k1: float) -> tuple[FloatArray, FloatArray]:
    """Knots and forward positions ∫₀^knot exp(iθ) of a clothoid (panels as in the docstring)."""
    rate = (k1 - k0) / length
    max_heading_rate = max(abs(k0), abs(k1))
    panels = max(
        1,
        math.ceil(max_heading_rate * length / CLOTHOID_PANEL_HEADING),
        # the quadratic part c·h²/2 of θ stays below half a panel's heading change
        math.ceil(length * math.sqrt(abs(rate) / CLOTHOID_PANEL_HEADING)),
    )
    knots = np.linspace(0.0, length, panels + 1)
    half = 0.5 * np.diff(knots)
    nodes = knots[:-1, None] + half[:, None] * (_GAUSS_NODES[None, :] + 1.0)
    theta = k0 * nodes + 0.5 * rate * nodes**2
    dx = half * (np.cos(theta) @ _GAUSS_WEIGHTS)
    dy = half * (np.sin(theta) @ _GAUSS_WEIGHTS)
    positions = np.zeros((panels + 1, 2))
    positions[1:, 0] = np.cumsum(dx)
    positions[1:, 1] = np.cumsum(dy)
    knots.setflags(write=False)
    positions.setflags(write=False)
    return knots, positions
