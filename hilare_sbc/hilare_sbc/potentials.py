"""Primitive potentials, their forces, and the switching (control) functions of the task potential.

Thesis Part II, §3.2: a task potential is ``P(q, t) = Σ_i F_i(t) P_i(q)`` (eq. 3.1), positive
monotonic weights on positive convex potentials; the weights are driven by task progress
(distance travelled, angle rotated, vertex abscissa), and every task gets a damping term. This
module is the library of primitives the thesis suggests (p. 70): one function per potential or
force, the formula beside it, no state. Signs were re-derived (the PDF text lost them); see
``hilare_sbc/DERIVATIONS.md``.

Conventions: forces are ``F = -∇P``. Distances are body clearances unless stated.
"""

from __future__ import annotations

import math

import numpy as np

from hilare.models.geometry import FloatArray

# -- Advance to Contact, eq. 3.2 (§3.3.1) -----------------------------------------------------


def _check_contact(d_cx: float, d_m: float) -> None:
    if not 0.0 < d_cx < d_m:
        raise ValueError(f"need 0 < d_cx < d_m, got d_cx={d_cx!r}, d_m={d_m!r}")


def contact_potential(d_x: float, d_cx: float, d_m: float, k_c: float, eta: float) -> float:
    """P(d_x) of eq. 3.2: barrier + well up to d_cx, well up to d_m, linear beyond.

    ``P1 = η/2 (1/d_x − 1/d_cx)²``, ``P2 = k_c/2 (d_x − d_cx)²``,
    ``P3 = k_c m (d_x − d_cx) − k_c m²/2`` with ``m = d_m − d_cx``.
    """
    _check_contact(d_cx, d_m)
    if d_x <= 0.0:
        return math.inf
    m = d_m - d_cx
    if d_x <= d_cx:
        return 0.5 * eta * (1.0 / d_x - 1.0 / d_cx) ** 2 + 0.5 * k_c * (d_x - d_cx) ** 2
    if d_x <= d_m:
        return 0.5 * k_c * (d_x - d_cx) ** 2
    return k_c * m * (d_x - d_cx) - 0.5 * k_c * m * m


def contact_force(d_x: float, d_cx: float, d_m: float, k_c: float, eta: float) -> float:
    """F_c = −dP/dd_x (§3.3.1): positive when it pushes away from the object.

    ``η/d_x² (1/d_x − 1/d_cx) + k_c (d_cx − d_x)`` on ]0, d_cx], ``k_c (d_cx − d_x)`` up to d_m,
    ``−k_c m`` beyond (saturated attraction; also for no object at all, ``d_x = +inf``).
    """
    _check_contact(d_cx, d_m)
    if d_x > d_m:
        return -k_c * (d_m - d_cx)
    if d_x <= 0.0:
        return math.inf
    force = k_c * (d_cx - d_x)
    if d_x <= d_cx:
        force += eta / (d_x * d_x) * (1.0 / d_x - 1.0 / d_cx)
    return force


def distance_budget(budget: float, travelled: float, lam: float, gain: float = 1.0) -> float:
    """f_Lm = k_lm (1 − exp(−λ l_m)), ``l_m = max(0, L_m − ∫|Ṡ|dt)`` (§3.3.1, fig. 3.3).

    ≈ ``gain`` while far from the budget, 0 once it is used up; the same form stops the
    blind travel (``L_blind``).
    """
    remaining = max(0.0, budget - travelled)
    return gain * (1.0 - math.exp(-lam * remaining))


# -- Parallelize, eq. 3.3 (§3.3.2) ------------------------------------------------------------


def rotation_switch(remaining_rotation: float, lam: float) -> float:
    """f_θ = exp(−λ |Δθ|) (eq. 3.3): ≈ 0 during the forced rotation, 1 once it is done."""
    return math.exp(-lam * abs(remaining_rotation))


# -- Wall follow, eq. 3.4 (§3.3.3) ------------------------------------------------------------


def saturated_spring(error: float, stiffness: float, saturation: float) -> float:
    """``−k e`` for ``|e| ≤ e_sat``, ``−k e_sat sign(e)`` beyond: the force of a quadratic well
    continued by its tangent line (convex; the P2/P3 construction of eq. 3.2 applied to P_x, P_y
    of eq. 3.4)."""
    return -stiffness * max(-saturation, min(saturation, error))


def barrier_force(distance: float, target: float, eta: float) -> float:
    """``η (1/y − 1/y*)/y²`` for ``0 < y < y*``, else 0 (the barrier of P_y, eq. 3.4); pushes
    away from the wall and grows without bound at contact."""
    if distance >= target:
        return 0.0
    if distance <= 0.0:
        return math.inf
    return eta * (1.0 / distance - 1.0 / target) / (distance * distance)


# -- Wall switching (§3.6.3-3.6.4) ------------------------------------------------------------


def approach_switch(vertex_abscissa: float, lam: float, gain: float = 1.0) -> float:
    """f_wf = k_wf exp(−λ x_s) for x_s > 0, else 1 (§3.6.3): 0 → 1 as the vertex comes abeam.

    ``gain`` must be 1 for continuity at x_s = 0 (the thesis' "k_wf = 1").
    """
    if vertex_abscissa <= 0.0:
        return 1.0
    return gain * math.exp(-lam * vertex_abscissa)


def turn_switch(turned: float, lam: float, gain: float = 1.0) -> float:
    """f_sw = k_sw (1 − exp(−λ |Δθ|)), Δθ = ∫_{t0} ω dt (§3.6.3): 0 → 1 around the vertex."""
    return gain * (1.0 - math.exp(-lam * abs(turned)))


def ring_potential(rho: float, radius: float, softening: float) -> float:
    """P_sw = (ρ² − R²)² / (ρ² + ε²) (§3.6.4): minimum 0 on the circle ρ = R, steep inside."""
    return (rho * rho - radius * radius) ** 2 / (rho * rho + softening * softening)


def ring_force(rho: float, radius: float, softening: float) -> float:
    """−dP_sw/dρ, the radial force (positive outward) of :func:`ring_potential`.

    dP/dρ = 2ρ (ρ² − R²)(ρ² + R² + 2ε²) / (ρ² + ε²)²  (derived; DERIVATIONS.md §6).
    """
    r2, big, eps2 = rho * rho, radius * radius, softening * softening
    return -2.0 * rho * (r2 - big) * (r2 + big + 2.0 * eps2) / (r2 + eps2) ** 2


# -- Repulsion added to every task potential: the rotational potential (§1.6, eq. 1.16) -------


def rotational_repulsion(
    distances: FloatArray,
    normals: FloatArray,
    alphas: FloatArray,
    d0: float,
    k1: float,
    k2: float,
) -> tuple[FloatArray, float]:
    """Sum of the segment forces of eq. 1.18 and their torques.

    ``U = α² p2 + p1`` for ``d < d0`` with ``p1 = k1/2 (1/d − 1/d0)²``, ``p2 = k2/2 (d0 − d)²``
    (eq. 1.16); in the obstacle frame ``F_y = k1 (1/d − 1/d0)/d² + α² k2 (d0 − d)`` along the
    outward normal and ``Γ = −α k2 (d0 − d)²`` (eq. 1.18); summed over obstacles (eq. 1.19).

    Args:
        distances: (K,) body clearances [m].
        normals: (K, 2) unit vectors from the obstacle toward the body (robot frame).
        alphas: (K,) robot heading relative to each segment, in ]−π/2, π/2[ (eq. 1.15); pass
            π/2 for point obstacles, whose potential is p1 + p2 (see :func:`point_alpha`).
        d0, k1, k2: influence distance [m] and gains.

    Returns:
        ``(force (2,), torque)`` in the robot frame.
    """
    near = distances < d0
    if not near.any():
        return np.zeros(2), 0.0
    d = np.maximum(distances[near], 1e-6)
    a = alphas[near]
    magnitude = k1 * (1.0 / d - 1.0 / d0) / (d * d) + a * a * k2 * (d0 - d)
    force = np.sum(magnitude[:, None] * normals[near], axis=0)
    torque = float(np.sum(-a * k2 * (d0 - d) ** 2))
    return np.asarray(force, dtype=np.float64), torque


POINT_ALPHA = 1.0
"""α used for point obstacles so that ``α² p2 + p1 = p2 + p1`` (§1.7.4: ``U_p = p1 + p2``); their
torque is then dropped (a point has no orientation)."""


def point_repulsion(
    distances: FloatArray, normals: FloatArray, d0: float, k1: float, k2: float
) -> FloatArray:
    """Sum of the point-obstacle forces ``[k1 (1/d − 1/d0)/d² + k2 (d0 − d)] n`` (§1.7.4)."""
    force, _ = rotational_repulsion(
        distances, normals, np.full(distances.shape, POINT_ALPHA), d0, k1, k2
    )
    return force


__all__ = [
    "POINT_ALPHA",
    "approach_switch",
    "barrier_force",
    "contact_force",
    "contact_potential",
    "distance_budget",
    "point_repulsion",
    "ring_force",
    "ring_potential",
    "rotation_switch",
    "rotational_repulsion",
    "saturated_spring",
    "turn_switch",
]
