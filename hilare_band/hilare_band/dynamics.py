"""Damped particle dynamics of the bands and their stability bounds (thesis §5.4, §6.4, Annex C.2).

Potential forces alone give "periodic" stability; a dissipative term makes each particle (and
the whole band) converge (§5.4). Every particle, or bubble centre, keeps a velocity and moves by

    q' = q + F/(2μ)·dt² + q̇·dt ,   q̇' = q̇ + (F/μ)·dt ,   F = F_potential − k_v·q̇        (5.4)

with F bounded ("the bound total force"). Under a constant force the terminal speed is F/k_v and
the time constant μ/k_v (Annex C.2).

Stability of the discrete law (derived here, not in the thesis). Near an equilibrium the
potential acts as a stiffness k (F_potential ≈ −k·q). With a = k_v·dt/μ and b = k·dt²/μ the
step is linear with trace 2 − a − b/2 and determinant 1 − a + b/2; Jury's test gives

* stable iff ``dt < 2μ/k_v`` and ``dt < 2k_v/k``;
* with no stiffness the speed decays monotonically iff ``dt <= μ/k_v`` (the time constant of
  Annex C.2); for μ/k_v < dt < 2μ/k_v it alternates in sign while it decays (oscillation);
* with stiffness, the motion is free of oscillation iff ``(a + b/2)² >= 4b`` with positive
  eigenvalues (the discrete form of critical damping ``k_v² >= 4kμ``).

:func:`step_bounds` returns these limits; the bands refuse a period above the non-oscillating
limit unless told otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray


@dataclass(frozen=True)
class StepBounds:
    """Largest periods of the damped law (5.4) for given mass, damping and stiffness [s].

    Attributes:
        time_constant: μ/k_v (Annex C.2); at or below it a free particle's speed decays
            without changing sign.
        stable: the period above which the linearised law diverges.
        non_oscillating: the largest period without oscillation at the given stiffness
            (≤ both others).
    """

    time_constant: float
    stable: float
    non_oscillating: float


def _eigen_non_oscillating(a: float, b: float) -> bool:
    trace = 2.0 - a - 0.5 * b
    det = 1.0 - a + 0.5 * b
    disc = trace * trace - 4.0 * det
    return disc >= -1e-15 and trace > 0.0 and det >= 0.0


def step_bounds(mass: float, damping: float, stiffness: float = 0.0) -> StepBounds:
    """The Annex C.2-derived limits on the band period (see the module docstring).

    Raises:
        ValueError: a non-positive mass or damping, or a negative stiffness.
    """
    if not (math.isfinite(mass) and mass > 0.0):
        raise ValueError(f"mass must be > 0, got {mass!r}")
    if not (math.isfinite(damping) and damping > 0.0):
        raise ValueError(f"damping must be > 0, got {damping!r}")
    if not (math.isfinite(stiffness) and stiffness >= 0.0):
        raise ValueError(f"stiffness must be finite and >= 0, got {stiffness!r}")
    tau = mass / damping
    stable = 2.0 * tau
    if stiffness > 0.0:
        stable = min(stable, 2.0 * damping / stiffness)
    # largest dt without oscillation: bisection on the eigenvalue test (monotone in dt);
    # an under-damped particle (k_v² < 4kμ) oscillates at any period
    lo, hi = 0.0, tau
    if damping * damping < 4.0 * stiffness * mass:
        best = 0.0
    elif _eigen_non_oscillating(damping * hi / mass, stiffness * hi * hi / mass):
        best = hi
    else:
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if _eigen_non_oscillating(damping * mid / mass, stiffness * mid * mid / mass):
                lo = mid
            else:
                hi = mid
        best = lo
    return StepBounds(time_constant=tau, stable=stable, non_oscillating=min(best, stable))


def saturate_norm(force: FloatArray, bound: float) -> FloatArray:
    """Rows of ``force`` scaled down to a norm of at most ``bound`` ("the bound total force")."""
    if not math.isfinite(bound):
        return force
    norm = np.linalg.norm(force, axis=-1, keepdims=True)
    scale = np.where(norm > bound, bound / np.where(norm > 0.0, norm, 1.0), 1.0)
    return np.asarray(force * scale, dtype=np.float64)


def damped_step(
    position: ArrayLike,
    velocity: ArrayLike,
    potential_force: ArrayLike,
    dt: float,
    mass: float,
    damping: float,
    max_force: float = math.inf,
) -> tuple[FloatArray, FloatArray]:
    """One step of (5.4) for particles (..., D): new positions and velocities.

    ``potential_force`` is F_int + F_mdt + F_ext (or the bubble forces); the dissipation
    ``−k_v·q̇`` is added here and the total is bounded by ``max_force`` (row norm).

    Raises:
        ValueError: non-positive dt, mass or damping.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be > 0, got {dt!r}")
    if not (mass > 0.0 and damping >= 0.0):
        raise ValueError(f"mass must be > 0 and damping >= 0, got {mass!r}, {damping!r}")
    q = np.asarray(position, dtype=np.float64)
    v = np.asarray(velocity, dtype=np.float64)
    f = np.asarray(potential_force, dtype=np.float64) - damping * v
    f = saturate_norm(f, max_force)
    q_new = q + f / (2.0 * mass) * dt * dt + v * dt
    v_new = v + f / mass * dt
    return q_new, v_new


__all__ = ["StepBounds", "damped_step", "saturate_norm", "step_bounds"]
