"""Potentials and forces of RtCam: the rotational potential and the hyperbolic attraction.

[K] §1.6 (eq. 1.15-1.20) and §1.7.3-1.7.4 (eq. 1.21); digest ``seed-part1-avoid.md`` §2.5-2.7.
Every function is vectorised over obstacles (numpy arrays of distances and angles) and works in
the obstacle frame ``R_o``: y along the outward normal (``y = d``), the third coordinate the
robot-to-segment angle φ. The caller turns the normal component into a vector with the
obstacle → robot unit normal.

Symbols: ``d`` body distance [m], ``d0`` clearing distance [m] (scalar or per obstacle), ``k1``
barrier gain, ``k2`` steering gain, φ ∈ (−π/2, π/2] robot-to-segment angle.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray

HALF_PI = 0.5 * math.pi


# -- eq. 1.17: non-collision distance ------------------------------------------------------------


def non_collision_distance(k1: ArrayLike, k2: float, d0: ArrayLike) -> FloatArray:
    """``d_nc = (2/(π d0)) √(k1/k2)``: below it p1 > (π/2)² p2 for every heading (eq. 1.17)."""
    return np.asarray(2.0 / (math.pi * np.asarray(d0)) * np.sqrt(np.asarray(k1) / k2))


def barrier_gain(k2: float, d0: ArrayLike, d_nc: float) -> FloatArray:
    """``k1 = k2 (π d0 d_nc / 2)²``, the inverse of eq. 1.17 (digest §2.5, tuning proposal)."""
    return np.asarray(k2 * (math.pi * np.asarray(d0, dtype=np.float64) * d_nc / 2.0) ** 2)


# -- eq. 1.15: robot-to-segment angle -----------------------------------------------------------


def segment_angles(segments: FloatArray, tie_band: float = 0.0) -> FloatArray:
    """φ of each segment for a robot heading along +x of the segments' frame (eq. 1.15).

    ``φ = arcsin(K(V_s ∧ i)/|V_s|)`` folded into (−π/2, π/2]: φ = θ_robot − ψ_segment modulo π,
    with θ_robot = 0 in the robot frame. Reversing a segment leaves φ unchanged here (the fold
    is modulo π), so the torque does not depend on how perception orients segments.

    Facing a segment squarely (|φ| within ``tie_band`` of π/2, and always at the exact tie),
    both parallel headings are about as near and the aligning torque's sense would flip with
    any noise; there the sign is chosen so that the torque turns the robot away from the side
    where the segment's middle lies (proposal; [K]'s φ interval is open at ±π/2).
    """
    psi = np.arctan2(segments[:, 3] - segments[:, 1], segments[:, 2] - segments[:, 0])
    phi = np.mod(-psi + HALF_PI, math.pi) - HALF_PI   # into [−π/2, π/2)
    tie = np.abs(np.abs(phi) - HALF_PI) <= max(tie_band, 1e-9)
    if tie.any():
        y_mid = 0.5 * (segments[:, 1] + segments[:, 3])
        phi = np.where(tie, np.where(y_mid < 0.0, -HALF_PI, HALF_PI), phi)
    return phi


def segment_angle(x1: float, y1: float, x2: float, y2: float, tie_band: float = 0.0) -> float:
    """φ of one segment ``[x1, y1, x2, y2]``: :func:`segment_angles` for a single row, in floats
    (the Avoid cycle's per-segment loop; same expressions, same order)."""
    psi = math.atan2(y2 - y1, x2 - x1)
    phi = (-psi + HALF_PI) % math.pi - HALF_PI   # into [−π/2, π/2)
    if abs(abs(phi) - HALF_PI) <= max(tie_band, 1e-9):
        return -HALF_PI if 0.5 * (y1 + y2) < 0.0 else HALF_PI
    return phi


# -- eq. 1.16: potentials -----------------------------------------------------------------------


def barrier_potential(d: ArrayLike, d0: ArrayLike, k1: ArrayLike) -> FloatArray:
    """``p1 = ½ k1 (1/d − 1/d0)²`` inside d0, else 0 (§1.6)."""
    d_arr = np.asarray(d, dtype=np.float64)
    d0_arr = np.asarray(d0, dtype=np.float64)
    with np.errstate(divide="ignore"):
        p = 0.5 * np.asarray(k1) * (1.0 / d_arr - 1.0 / d0_arr) ** 2
    return np.where(d_arr < d0_arr, p, 0.0)


def steering_potential(d: ArrayLike, d0: ArrayLike, k2: float) -> FloatArray:
    """``p2 = ½ k2 (d0 − d)²`` inside d0, else 0 (§1.6)."""
    d_arr = np.asarray(d, dtype=np.float64)
    d0_arr = np.asarray(d0, dtype=np.float64)
    return np.where(d_arr < d0_arr, 0.5 * k2 * (d0_arr - d_arr) ** 2, 0.0)


def rotational_potential(
    d: ArrayLike, phi: ArrayLike, d0: ArrayLike, k1: ArrayLike, k2: float
) -> FloatArray:
    """``U = φ² p2 + p1`` if d < d0, else 0 (eq. 1.16)."""
    return np.asarray(phi) ** 2 * steering_potential(d, d0, k2) + barrier_potential(d, d0, k1)


# -- eq. 1.18: forces ----------------------------------------------------------------------------


def rotational_segment_forces(
    d: FloatArray,
    phi: FloatArray,
    d0: ArrayLike,
    k1: ArrayLike,
    k2: float,
    classical: bool = False,
    d_floor: float = 1e-3,
) -> tuple[FloatArray, FloatArray]:
    """Normal force ``F_y`` and torque ``F_φ`` of each segment (eq. 1.18).

    ``F_y = k1 (1/y − 1/d0)/y² + φ² k2 (d0 − y)`` along the outward normal and
    ``F_φ = −φ k2 (d0 − y)²`` about the rotation centre, both zero beyond ``d0``
    (eq. 1.18 prints ``1/dc``: read ``1/d0``; the minus sign of ``F_φ`` is ``−∂U/∂φ``).
    ``classical``: the [K] Fig. 1.17 baseline, φ² ≡ 1 and no torque (§2.5).

    ``d`` is floored at ``d_floor`` so that a contact gives a huge, finite push.
    """
    y = np.maximum(d, d_floor)
    d0_arr = np.asarray(d0, dtype=np.float64)
    inside = d < d0_arr
    gap = np.where(inside, d0_arr - y, 0.0)
    barrier = np.asarray(k1) * (1.0 / y - 1.0 / d0_arr) / (y * y)
    weight = 1.0 if classical else phi * phi
    f_y = np.where(inside, barrier + weight * k2 * gap, 0.0)
    if classical:
        torque = np.zeros_like(f_y)
    else:
        torque = -phi * k2 * gap * gap
    return f_y, torque


def rotational_segment_force(
    d: float,
    phi: float,
    d0: float,
    k1: float,
    k2: float,
    classical: bool = False,
    d_floor: float = 1e-3,
) -> tuple[float, float]:
    """``(F_y, F_φ)`` of one segment: :func:`rotational_segment_forces` in floats (eq. 1.18)."""
    y = d if d > d_floor else d_floor
    inside = d < d0
    gap = d0 - y if inside else 0.0
    barrier = k1 * (1.0 / y - 1.0 / d0) / (y * y)
    weight = 1.0 if classical else phi * phi
    f_y = barrier + weight * k2 * gap if inside else 0.0
    torque = 0.0 if classical else -phi * k2 * gap * gap
    return f_y, torque


def point_forces(
    d: FloatArray,
    d0: ArrayLike,
    k1: ArrayLike,
    k2: float,
    potential: str = "p1_plus_p2",
    d_floor: float = 1e-3,
) -> FloatArray:
    """Normal force of each point obstacle (§1.7.3-1.7.4).

    ``p1_plus_p2``: ``U_p = p1 + p2`` gives ``F = k1 (1/d − 1/d0)/d² + k2 (d0 − d)``;
    ``classical_1_8``: the barrier of eq. 1.8 only, ``η (1/d − 1/d0)/d²`` with η = k1.
    Zero beyond d0.

    Raises:
        ValueError: unknown ``potential``.
    """
    if potential not in ("p1_plus_p2", "classical_1_8"):
        raise ValueError(f"unknown point potential {potential!r}")
    y = np.maximum(d, d_floor)
    d0_arr = np.asarray(d0, dtype=np.float64)
    inside = d < d0_arr
    force = np.asarray(k1) * (1.0 / y - 1.0 / d0_arr) / (y * y)
    if potential == "p1_plus_p2":
        force = force + k2 * (d0_arr - y)
    return np.where(inside, force, 0.0)


def effective_clearance(
    phi: ArrayLike,
    d0: ArrayLike,
    k1: ArrayLike,
    k2: float,
    threshold: float,
    classical: bool = False,
) -> FloatArray:
    """Distance where ``|F_y(d, φ)|`` falls to ``threshold`` (T5's logged "effective clearance").

    ``F_y`` decreases strictly on (0, d0) (eq. 1.18), so bisection finds the unique crossing;
    0 if the force is below the threshold everywhere resolvable, d0 if threshold ≤ 0.
    """
    phi_arr, d0_arr = np.broadcast_arrays(
        np.asarray(phi, dtype=np.float64), np.asarray(d0, dtype=np.float64)
    )
    lo = np.full(phi_arr.shape, 1e-6)
    hi = d0_arr.astype(np.float64).copy()
    if threshold <= 0.0:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f, _ = rotational_segment_forces(mid, phi_arr, d0_arr, k1, k2, classical, d_floor=1e-9)
        above = f > threshold
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    return 0.5 * (lo + hi)


# -- eq. 1.21: hyperbolic attraction -------------------------------------------------------------


def hyperbolic_attraction(
    position: ArrayLike, goal: ArrayLike, K_g: float, R_h: float  # noqa: N803
) -> FloatArray:
    """``F_g = −K_g (X − X_g) / √(d_g² + R_h²)`` (eq. 1.21, §1.7.3).

    The magnitude ``K_g d_g/√(d_g² + R_h²)`` rises from 0 at the goal (slope K_g/R_h) toward
    K_g, and equals ``K_g ζ`` at ``d_g = d_m`` when ``R_h = d_m √(1/ζ² − 1)``.
    """
    x, y = np.asarray(position, dtype=np.float64).tolist()
    gx, gy = np.asarray(goal, dtype=np.float64).tolist()
    return np.array(hyperbolic_attraction_xy(x, y, gx, gy, K_g, R_h))


def hyperbolic_attraction_xy(
    x: float, y: float, gx: float, gy: float, K_g: float, R_h: float  # noqa: N803
) -> tuple[float, float]:
    """:func:`hyperbolic_attraction` at ``(x, y)`` toward ``(gx, gy)``, in floats (eq. 1.21)."""
    dx, dy = x - gx, y - gy
    root = math.sqrt(dx * dx + dy * dy + R_h * R_h)
    return -K_g * dx / root, -K_g * dy / root


def hyperbolic_potential(distance: ArrayLike, K_g: float, R_h: float) -> FloatArray:  # noqa: N803
    """``U_g = K_g √(d_g² + R_h²)`` (§1.7.3)."""
    return np.asarray(K_g * np.sqrt(np.asarray(distance) ** 2 + R_h * R_h))


def attraction_magnitude(distance: ArrayLike, K_g: float, R_h: float) -> FloatArray:  # noqa: N803
    """``‖F_g‖ = K_g d_g / √(d_g² + R_h²)`` (eq. 1.21)."""
    dist = np.asarray(distance, dtype=np.float64)
    return np.asarray(K_g * dist / np.sqrt(dist * dist + R_h * R_h))


__all__ = [
    "attraction_magnitude",
    "barrier_gain",
    "barrier_potential",
    "effective_clearance",
    "hyperbolic_attraction",
    "hyperbolic_attraction_xy",
    "hyperbolic_potential",
    "non_collision_distance",
    "point_forces",
    "rotational_potential",
    "rotational_segment_force",
    "rotational_segment_forces",
    "segment_angle",
    "segment_angles",
    "steering_potential",
]
