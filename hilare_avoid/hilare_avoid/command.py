"""Force → (v, ω) at the control point, with the braking cap and the saturation (§1.7.5).

[K] §1.7.5 (digest §2.4): the resultant ``F`` acts at the control point ``q = X + l_c R`` and

    v = κ_v Fᵀ R ,   ω = κ_ω Fᵀ R⊥ + κ_τ F_φ

The κ_τ torque term is a proposal from Annex C.3 (``Δθ_T = (K_T/l_c) F_y + K_Γ Γ``): without it a
flat face meeting the flat bumper is an exact, symmetric local minimum (prototype finding 2).

Braking cap (prototype finding 6, proposal): the barrier of eq. 1.16 only prevents a collision
if the robot can stop inside the clearing distance, which ``d0c`` (0.25 m) below the braking
distance ``v_max²/(2 a_max)`` (0.27 m) does not guarantee. So the linear speed is capped by

    |v| ≤ √(2 a_max max(0, d_front − d_stop))

where ``d_front`` is how far the body can translate along its heading, in the commanded
direction of travel, before touching an obstacle: the robot brakes along that straight line,
so this is the distance the braking parabola may use. The band swept by the body is widened by
``braking_band_margin`` on each side so that obstacles grazing the sides count too. The cap acts
on the command before the acceleration saturation, so braking never needs more than ``a_max``
beyond one period's discretisation (covered by ``d_stop``).
"""

from __future__ import annotations

import math

import numpy as np

from hilare.models.geometry import FloatArray
from hilare.models.kinematics import LimitsLike, saturate


def force_to_command(
    force_robot: tuple[float, float],
    torque: float,
    kappa_v: float,
    kappa_w: float,
    kappa_tau: float,
) -> tuple[float, float]:
    """``(v, ω)`` from the resultant in the robot frame (x along R, y along R⊥), §1.7.5.

    ``v = κ_v F_x``, ``ω = κ_ω F_y + κ_τ τ`` (κ_τ = 0 is §1.7.5 literally).
    """
    fx, fy = force_robot
    return kappa_v * fx, kappa_w * fy + kappa_tau * torque


def damping_force(v_prev: float, w_prev: float, control_point: float, k_v: float) -> FloatArray:
    """``−k_v q̇`` in the robot frame, ``q̇ = v R + l_c ω R⊥`` of the previous cycle (Annex C.2)."""
    return np.array([-k_v * v_prev, -k_v * control_point * w_prev])


def free_travel(
    front: float,
    back: float,
    half_width: float,
    segments: FloatArray,
    points: FloatArray,
    forward: bool,
) -> float:
    """Distance [m] the body can translate along ±x before touching a segment or a point.

    Each segment is clipped to the band |y| ≤ half_width; the part left is straight, so its
    nearest abscissa is at one of its clipped ends. Parts overlapping the body count as 0, parts
    behind the direction of travel are ignored. ``math.inf`` when nothing lies in the band.

    Args:
        front, back, half_width: the body rectangle (half_width already widened by the caller).
        segments: (n, 4) robot frame.
        points: (m, 2) robot frame.
        forward: travel along +x (else −x).
    """
    sign = 1.0 if forward else -1.0
    lead, trail = (front, back) if forward else (back, front)
    best = math.inf
    if points.shape[0]:
        x = sign * points[:, 0]
        in_band = (np.abs(points[:, 1]) <= half_width) & (x >= -trail)
        if in_band.any():
            best = min(best, float(np.maximum(x[in_band] - lead, 0.0).min()))
    if segments.shape[0]:
        x1, y1 = sign * segments[:, 0], segments[:, 1]
        x2, y2 = sign * segments[:, 2], segments[:, 3]
        dy = y2 - y1
        flat = np.abs(dy) < 1e-12
        safe = np.where(flat, 1.0, dy)
        # parameter range of the part inside |y| ≤ half_width
        ta = (-half_width - y1) / safe
        tb = (half_width - y1) / safe
        lo_raw, hi_raw = np.minimum(ta, tb), np.maximum(ta, tb)
        keep = np.where(flat, np.abs(y1) <= half_width, (lo_raw <= 1.0) & (hi_raw >= 0.0))
        t_lo = np.where(flat, 0.0, np.clip(lo_raw, 0.0, 1.0))
        t_hi = np.where(flat, 1.0, np.clip(hi_raw, 0.0, 1.0))
        if keep.any():
            dx = x2 - x1
            xa = x1 + t_lo * dx
            xb = x1 + t_hi * dx
            near = np.minimum(xa, xb)[keep]
            far = np.maximum(xa, xb)[keep]
            ahead = far >= -trail
            if ahead.any():
                best = min(best, float(np.maximum(near[ahead] - lead, 0.0).min()))
    return best


def braking_speed_cap(free_distance: float, a_max: float, d_stop: float) -> float:
    """``√(2 a_max max(0, d_front − d_stop))``: the highest speed that can stop in time."""
    if math.isinf(free_distance):
        return math.inf
    return math.sqrt(2.0 * a_max * max(0.0, free_distance - d_stop))


def saturated_command(
    v_cmd: float,
    w_cmd: float,
    v_prev: float,
    w_prev: float,
    dt: float,
    limits: LimitsLike,
    v_cap: float = math.inf,
) -> tuple[float, float]:
    """Apply the speed cap to the command, then the acceleration and speed saturation (§1.7.5)."""
    v_cmd = max(-v_cap, min(v_cap, v_cmd))
    return saturate(v_prev, w_prev, v_cmd, w_cmd, dt, limits)


__all__ = [
    "braking_speed_cap",
    "damping_force",
    "force_to_command",
    "free_travel",
    "saturated_command",
]
