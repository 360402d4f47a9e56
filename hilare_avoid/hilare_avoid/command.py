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
from typing import Optional

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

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
    return float(_free_travel_kernel(
        float(half_width), np.ascontiguousarray(segments, dtype=np.float64),
        np.ascontiguousarray(points, dtype=np.float64), sign, float(lead), float(trail),
    ))


def free_travel_reference(
    front: float,
    back: float,
    half_width: float,
    segments: FloatArray,
    points: FloatArray,
    forward: bool,
) -> float:
    """:func:`free_travel` vectorised with numpy: the reference of its compiled loop."""
    sign = 1.0 if forward else -1.0
    lead, trail = (front, back) if forward else (back, front)
    best = math.inf
    if points.shape[0]:
        x = sign * points[:, 0]
        in_band = (np.abs(points[:, 1]) <= half_width) & (x >= -trail)
        if in_band.any():
            best = min(best, float(np.maximum(x[in_band] - lead, 0.0).min()))
    if segments.shape[0]:
        best = min(best, _segment_free_travel(half_width, segments, sign, lead, trail))
    return best


def _segment_free_travel(
    half_width: float, segments: FloatArray, sign: float, lead: float, trail: float
) -> float:
    """The segments' part of :func:`free_travel`, vectorised (the reference)."""
    best = math.inf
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
    t_lo = np.where(flat, 0.0, np.minimum(np.maximum(lo_raw, 0.0), 1.0))
    t_hi = np.where(flat, 1.0, np.minimum(np.maximum(hi_raw, 0.0), 1.0))
    if keep.any():
        dx = x2 - x1
        xa = x1 + t_lo * dx
        xb = x1 + t_hi * dx
        near = np.minimum(xa, xb)[keep]
        far = np.maximum(xa, xb)[keep]
        ahead = far >= -trail
        if ahead.any():
            best = float(np.maximum(near[ahead] - lead, 0.0).min())
    return best


@njit("float64(float64, float64[:, ::1], float64[:, ::1], float64, float64, float64)",
      cache=True)
def _free_travel_kernel(
    half_width: float, segments: FloatArray, points: FloatArray, sign: float, lead: float,
    trail: float,
) -> float:  # pragma: no cover (compiled; equal to free_travel_reference)
    # free_travel_reference point by point and segment by segment (same expressions, order)
    best = np.inf
    for i in range(points.shape[0]):
        x = sign * points[i, 0]
        if abs(points[i, 1]) <= half_width and x >= -trail:
            gap = x - lead
            best = min(best, gap if gap > 0.0 else 0.0)
    for i in range(segments.shape[0]):
        x1, y1 = sign * segments[i, 0], segments[i, 1]
        x2, y2 = sign * segments[i, 2], segments[i, 3]
        dy = y2 - y1
        if abs(dy) < 1e-12:
            if not abs(y1) <= half_width:
                continue
            t_lo, t_hi = 0.0, 1.0
        else:
            # parameter range of the part inside |y| ≤ half_width
            ta = (-half_width - y1) / dy
            tb = (half_width - y1) / dy
            lo_raw, hi_raw = min(ta, tb), max(ta, tb)
            if not (lo_raw <= 1.0 and hi_raw >= 0.0):
                continue
            t_lo = 0.0 if lo_raw < 0.0 else lo_raw     # within [0, 1] since lo_raw ≤ 1
            t_hi = 1.0 if hi_raw > 1.0 else hi_raw     # within [0, 1] since hi_raw ≥ 0
        dx = x2 - x1
        xa = x1 + t_lo * dx
        xb = x1 + t_hi * dx
        if max(xa, xb) >= -trail:
            gap = min(xa, xb) - lead
            best = min(best, gap if gap > 0.0 else 0.0)
    return best


def stoppable_speed(decel: ArrayLike, gap: ArrayLike, latency: float) -> FloatArray:
    """The highest speed ``s`` with ``s·L + s²/(2 ā) ≤ gap``: braking at ``ā`` that starts
    ``L`` seconds late still stops within ``gap`` (``√(2 ā gap)`` when ``L = 0``)."""
    a = np.asarray(decel, dtype=np.float64)
    g = np.maximum(np.asarray(gap, dtype=np.float64), 0.0)
    if latency <= 0.0:
        return np.sqrt(2.0 * a * g)
    return np.sqrt((a * latency) ** 2 + 2.0 * a * g) - a * latency


def braking_speed_cap(free_distance: float, a_max: float, d_stop: float,
                      latency: float = 0.0) -> float:
    """The highest speed that can stop before ``d_front − d_stop`` (prototype finding 6):
    ``√(2 a_max max(0, d_front − d_stop))`` for an immediate reaction, less with a delay."""
    if math.isinf(free_distance):
        return math.inf
    # stoppable_speed for one gap, in floats (a numpy call on scalars costs microseconds)
    gap = free_distance - d_stop
    gap = gap if gap > 0.0 else 0.0
    if latency <= 0.0:
        return math.sqrt(2.0 * a_max * gap)
    reaction = a_max * latency
    return math.sqrt(reaction * reaction + 2.0 * a_max * gap) - reaction


def closing_constraints(
    contacts: FloatArray,
    normals: FloatArray,
    gaps: FloatArray,
    limits: LimitsLike,
    d_stop: float,
    braking_share: float = 0.5,
    latency: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """Half-planes ``A (v, ω) ≤ c`` keeping every body point able to stop before its obstacle.

    Rotation-aware extension of the braking cap (proposal, prototype finding 6): the force law
    acts at the control point and never sees the body's rear, so turning away from an obstacle
    ahead can swing the rear corners into another one. A body point ``c`` moves at
    ``(v − ω c_y, ω c_x)``, so its closing speed on an obstacle with normal ``n`` (obstacle →
    robot) is ``s = a v + b ω`` with ``a = −n_x``, ``b = n_x c_y − n_y c_x``. Braking can reduce
    ``s`` at ``ā = share·(|a| a_max + |b| α_max)`` (``share`` < 1 because v and ω also have to
    stop together), so requiring ``s ≤ √(2 ā (gap − d_stop))`` lets the point stop in time
    (less when braking starts ``latency`` seconds late, :func:`stoppable_speed`).
    For a pure translation toward a point ahead (share 1) this is ``v ≤ √(2 a_max gap)``.

    Returns:
        ``A`` (k, 2) and ``c`` (k,).
    """
    return _closing_kernel(
        np.asarray(contacts, dtype=np.float64), np.asarray(normals, dtype=np.float64),
        np.asarray(gaps, dtype=np.float64), float(limits.a_max), float(limits.alpha_max),
        float(d_stop), float(braking_share), float(latency),
    )


@njit(
    "Tuple((float64[:, ::1], float64[::1]))"
    "(float64[:, :], float64[:, :], float64[:], float64, float64, float64, float64, float64)",
    cache=True,
)
def _closing_kernel(
    contacts: FloatArray, normals: FloatArray, gaps: FloatArray, a_max: float,
    alpha_max: float, d_stop: float, braking_share: float, latency: float,
) -> tuple[FloatArray, FloatArray]:  # pragma: no cover (compiled)
    # closing_constraints row by row: a = −n_x, b = n_x c_y − n_y c_x, the bound is
    # stoppable_speed's (same expressions, same order)
    k = normals.shape[0]
    rows = np.empty((k, 2))
    bound = np.empty(k)
    for i in range(k):
        a = -normals[i, 0]
        b = normals[i, 0] * contacts[i, 1] - normals[i, 1] * contacts[i, 0]
        rows[i, 0] = a
        rows[i, 1] = b
        decel = braking_share * (abs(a) * a_max + abs(b) * alpha_max)
        gap = gaps[i] - d_stop
        gap = gap if gap > 0.0 else 0.0
        if latency <= 0.0:
            bound[i] = math.sqrt(2.0 * decel * gap)
        else:
            reaction = decel * latency
            bound[i] = math.sqrt(reaction * reaction + 2.0 * decel * gap) - decel * latency
    return rows, bound


def safe_command(
    v_cmd: float,
    w_cmd: float,
    constraints: tuple[FloatArray, FloatArray],
    limits: LimitsLike,
    reachable: Optional[tuple[float, float, float, float]] = None,
) -> tuple[float, float]:
    """The command nearest to (v_cmd, ω_cmd) that meets every half-plane, inside a speed box.

    Nearest in the speeds scaled by (v_max, ω_max); a 2-D quadratic programme solved exactly
    by enumeration (the optimum is the clamped command itself, a projection on one line, or a
    vertex of two). ``reachable`` = (v_lo, v_hi, ω_lo, ω_hi) is the box the accelerations allow
    within one period (default: the speed limits); when the box and the half-planes do not
    meet (braking started too late), the box point with the least violation is returned.
    """
    a_mat, bound = constraints
    vm, wm = limits.v_max, limits.w_max
    v_lo, v_hi, w_lo, w_hi = reachable if reachable is not None else (-vm, vm, -wm, wm)
    lo0, lo1, hi0, hi1 = v_lo / vm, w_lo / wm, v_hi / vm, w_hi / wm
    x0v = min(max(v_cmd / vm, lo0), hi0)
    x0w = min(max(w_cmd / wm, lo1), hi1)
    if a_mat.shape[0] == 0:
        return float(x0v * vm), float(x0w * wm)
    scaled_v = a_mat[:, 0] * vm
    scaled_w = a_mat[:, 1] * wm
    # only the constraints that some command in the box could violate: a linear function is
    # largest over the box at a corner, the v and ω terms each at their own end
    worst = np.maximum(scaled_v * lo0, scaled_v * hi0)
    worst += np.maximum(scaled_w * lo1, scaled_w * hi1)
    keep = worst > bound + 1e-12
    if not keep.any():
        return float(x0v * vm), float(x0w * wm)
    scaled = np.empty((a_mat.shape[0], 2))
    scaled[:, 0] = scaled_v
    scaled[:, 1] = scaled_w
    scaled, bound = scaled[keep], bound[keep]
    if bool(np.all(scaled[:, 0] * x0v + scaled[:, 1] * x0w <= bound + 1e-12)):
        return float(x0v * vm), float(x0w * wm)
    lo = np.array([lo0, lo1])
    hi = np.array([hi0, hi1])
    x0 = np.array([x0v, x0w])
    box = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    box_rhs = np.array([hi[0], -lo[0], hi[1], -lo[1]])
    rows = np.vstack((scaled, box))
    rhs = np.concatenate((bound, box_rhs))
    norm2 = np.maximum((rows * rows).sum(axis=1), 1e-300)
    # projections of x0 on each line, and the vertices of every pair of lines
    proj = x0 - ((rows @ x0 - rhs) / norm2)[:, None] * rows
    i, j = np.triu_indices(rows.shape[0], 1)
    det = rows[i, 0] * rows[j, 1] - rows[i, 1] * rows[j, 0]
    ok = np.abs(det) > 1e-12
    i, j, det = i[ok], j[ok], det[ok]
    vx = (rhs[i] * rows[j, 1] - rows[i, 1] * rhs[j]) / det
    vy = (rows[i, 0] * rhs[j] - rhs[i] * rows[j, 0]) / det
    candidates = np.vstack((proj, np.column_stack((vx, vy)), x0[None, :]))
    candidates = candidates[np.all(candidates @ box.T <= box_rhs + 1e-9, axis=1)]
    violation = (candidates @ scaled.T - bound).max(axis=1)
    feasible = violation <= 1e-9
    if feasible.any():
        pool = candidates[feasible]
        best = pool[np.argmin(((pool - x0) ** 2).sum(axis=1))]
    else:
        best = candidates[np.argmin(violation)]
    return float(best[0] * vm), float(best[1] * wm)


def reachable_box(
    v_prev: float, w_prev: float, dt: float, limits: LimitsLike
) -> tuple[float, float, float, float]:
    """(v_lo, v_hi, ω_lo, ω_hi) the saturation of §1.7.5 allows after one period ``dt``.

    A speed beyond its limit by more than one period's change (a measured speed, not one we
    commanded) saturates to the limit whatever the command: the range is that single value
    (an empty range made :func:`safe_command` fail).
    """
    dv, dw = limits.a_max * dt, limits.alpha_max * dt
    v_lo, v_hi = max(-limits.v_max, v_prev - dv), min(limits.v_max, v_prev + dv)
    w_lo, w_hi = max(-limits.w_max, w_prev - dw), min(limits.w_max, w_prev + dw)
    if v_lo > v_hi:
        v_lo = v_hi = max(-limits.v_max, min(limits.v_max, v_prev))
    if w_lo > w_hi:
        w_lo = w_hi = max(-limits.w_max, min(limits.w_max, w_prev))
    return v_lo, v_hi, w_lo, w_hi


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
    "closing_constraints",
    "damping_force",
    "force_to_command",
    "free_travel",
    "free_travel_reference",
    "reachable_box",
    "safe_command",
    "saturated_command",
]
