"""Tunables of RtCam and RtPtCam, with the defaults of ``seed-part1-avoid.md`` §8 (proposals).

[K] states no numeric gain or distance for Part I (digest §7): every default here is a proposal
of the digest or ours, and the field comment says which. Units: metres, seconds, radians; forces
are in the arbitrary unit of the attraction gain ``K_g`` (the command gains turn them into
speeds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Optional

from hilare.models.kinematics import LimitsLike

MODES = ("rotational", "classical")
"""``rotational``: eq. 1.16-1.18; ``classical``: the same code with φ² ≡ 1 and no torque (§2.5)."""

POINT_POTENTIALS = ("p1_plus_p2", "classical_1_8")
"""Point obstacles: ``U_p = p1 + p2`` (§1.7.3) or the barrier of eq. 1.8 only (§1.7.4)."""

WELL_TESTS = ("relative", "absolute", "both")
"""Potential-well detector: eq. 1.23 (relative), eq. 1.22 (absolute) or either."""

_POSITIVE = (
    "K_g", "d_m", "kappa_v", "kappa_w", "k2", "d_nc", "d0", "d_p", "eps_oc_min", "eps_oc_max",
    "eps_oi", "well_window", "well_s_min", "well_eps_r", "well_eps_w", "l_m", "l_l", "eps_T",
    "delta_m", "eps_s", "eps_d", "eps_theta", "eps_p", "f_eps", "goal_tolerance", "d_floor",
)
_NON_NEGATIVE = (
    "kappa_tau", "eps_oc_rate", "l_i", "kappa_tau_track", "control_point", "k_v", "d_stop",
    "reaction_time", "braking_band_margin", "track_heading_weight", "phi_tie_band",
)


@dataclass(frozen=True)
class AvoidParams:
    """Every tunable of the Avoid core; refuse impossible values at construction.

    Use :func:`dataclasses.replace` to derive a variant (``replace(p, mode="classical")``).

    Raises:
        ValueError: a field is out of its domain; the message names the field.
    """

    # -- attraction, hyperbolic cone (eq. 1.21, §1.7.3); §8: gives R_h = 0.484 m
    K_g: float = 2.0            # gain = force magnitude far from the goal
    d_m: float = 1.0            # [m] limit distance
    zeta: float = 0.9           # force ratio at d_m, in (0, 1)
    # -- force -> command (§1.7.5; κ_τ from Annex C.3, proposal §2.4)
    kappa_v: float = 0.2        # [m/s per force unit] = v_max / K_g (§8)
    kappa_w: float = 1.5        # [rad/s per force unit] (§8)
    kappa_tau: float = 0.5      # [rad/s per torque unit] RtCam (§8, prototype finding 2)
    # -- rotational potential (eq. 1.16-1.18); k1 derived per d0 from d_nc (eq. 1.17 inverse)
    k2: float = 2.0             # steering gain (§8)
    d_nc: float = 0.10          # [m] non-collision distance (§8)
    d0: float = 0.8             # [m] clearing distance, RtCam single class (§8)
    # [rad] facing a segment within this of square, the torque turns away from its bulk
    # (proposal: the sense of eq. 1.18's F_φ is ill-conditioned at |φ| → π/2)
    phi_tie_band: float = math.radians(10.0)
    # -- clearance per obstacle class (§2.3.3, digest §4.7)
    d_p: float = 0.15           # [m] planner clearance
    eps_oc_min: float = 0.05    # [m] known-obstacle margin, lower clamp
    eps_oc_max: float = 0.15    # [m] known-obstacle margin, upper clamp
    eps_oc_rate: float = 0.0    # [m/m] growth of ε_oc with the travelled distance (proposal)
    eps_oc_profile: tuple[tuple[float, float], ...] = ()  # optional (s, ε_oc) table, overrides
    eps_oi: float = 0.20        # [m] unknown-obstacle margin on top of the braking distance
    # None: RtCam uses the single d0, RtPtCam the per-class d0c/d0i (§2.3.3); True/False force it
    adaptive_clearance: Optional[bool] = None
    # -- variants
    mode: str = "rotational"
    point_potential: str = "p1_plus_p2"
    # -- potential-well detection (eq. 1.22, 1.23, §1.7.6)
    well_test: str = "relative"
    well_window: float = 5.0    # [s] T of eq. 1.23
    well_s_min: float = 0.10    # [m] S_min of eq. 1.23
    well_cycles: int = 100      # n of the absolute test (§8)
    well_eps_r: float = 0.05    # [m] ε_r of eq. 1.22
    well_eps_w: float = 0.05    # [rad] ε_ω of eq. 1.22
    # -- RtPtCam (ch. 2, §8)
    l_m: float = 3.0            # [m] memorised length before execution
    l_i: float = 2.0            # [m] anticipation distance (avoidance)
    l_l: float = 1.0            # [m] smoothing distance
    eps_T: float = 0.05  # noqa: N815  [m] "back on track" threshold (ε_T)
    track_heading_weight: float = 0.3  # [m/rad] w_θ of N(p − f̄) = |Δp| + w_θ|Δθ| (proposal)
    delta_m: float = 1.5        # [m] maximum drift δ_m (j2)
    kappa_tau_track: float = 3.0  # [rad/s per torque unit] RtPtCam (§8 gives 2.0; 3.0 passes P2)
    # -- matching real/virtual (§2.3.2, Fig. 2.9)
    eps_s: float = 0.05         # [m]
    eps_d: float = 0.10         # [m]
    eps_theta: float = math.radians(10.0)  # [rad]
    eps_p: float = 0.10         # [m] point-to-point (or point-to-virtual-segment) tolerance
    # -- misc
    f_eps: float = 0.05         # repulsion threshold for "F_r = 0" (digest §4.5 proposal)
    control_point: float = 0.30  # [m] l_c ahead of the axle (§1.5; must be > 0 for C.1)
    goal_tolerance: float = 0.05  # [m]
    braking_cap: bool = True    # |v| ≤ sqrt(2 a_max (d_front − d_stop)) (prototype finding 6)
    d_stop: float = 0.05        # [m] distance kept when braking to rest
    reaction_time: float = 0.15  # [s] command-to-wheels delay the braking must allow for: one
    #                              Avoid period, Loco's period and the odometry age (0: the
    #                              ideal loop of the oracle harness would need none)
    braking_band_margin: float = 0.05  # [m] lateral widening of the swept band for d_front
    k_v: float = 0.0            # damping −k_v q̇ (eq. 1.7, Annex C.2)
    d_floor: float = 1e-3       # [m] distance floor of the barrier (keeps 1/d finite)

    def __post_init__(self) -> None:
        for name in _POSITIVE:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"AvoidParams.{name} must be finite and > 0, got {value!r}")
        for name in _NON_NEGATIVE:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"AvoidParams.{name} must be finite and >= 0, got {value!r}")
        if not 0.0 < self.zeta < 1.0:
            raise ValueError(f"AvoidParams.zeta must be in (0, 1), got {self.zeta!r}")
        if self.mode not in MODES:
            raise ValueError(f"AvoidParams.mode must be one of {MODES}, got {self.mode!r}")
        if self.point_potential not in POINT_POTENTIALS:
            raise ValueError(
                f"AvoidParams.point_potential must be one of {POINT_POTENTIALS}, "
                f"got {self.point_potential!r}"
            )
        if self.well_test not in WELL_TESTS:
            raise ValueError(
                f"AvoidParams.well_test must be one of {WELL_TESTS}, got {self.well_test!r}"
            )
        if isinstance(self.well_cycles, bool) or not (
            isinstance(self.well_cycles, int) and self.well_cycles >= 2
        ):
            raise ValueError(
                f"AvoidParams.well_cycles must be an int >= 2, got {self.well_cycles!r}"
            )
        if self.eps_oc_min > self.eps_oc_max:
            raise ValueError(
                f"AvoidParams.eps_oc_min ({self.eps_oc_min}) must be <= eps_oc_max "
                f"({self.eps_oc_max})"
            )
        # p1 must dominate below d_nc and p2 near d0 (eq. 1.17): d_nc inside every clearance.
        smallest_d0 = min(self.d0, self.d_p + self.eps_oc_min)
        if not self.d_nc < smallest_d0:
            raise ValueError(
                f"AvoidParams.d_nc ({self.d_nc}) must be < every clearing distance "
                f"(d0 = {self.d0}, d_p + eps_oc_min = {self.d_p + self.eps_oc_min})"
            )
        if not self.d_floor < self.d_nc:
            raise ValueError(f"AvoidParams.d_floor ({self.d_floor}) must be < d_nc ({self.d_nc})")
        self._check_profile()

    def _check_profile(self) -> None:
        previous = -math.inf
        for item in self.eps_oc_profile:
            if len(item) != 2:
                raise ValueError(
                    f"AvoidParams.eps_oc_profile entries must be (s, eps_oc) pairs, got {item!r}"
                )
            s, eps = float(item[0]), float(item[1])
            if not (math.isfinite(s) and math.isfinite(eps) and eps > 0.0 and s > previous):
                raise ValueError(
                    "AvoidParams.eps_oc_profile must have increasing finite s and eps_oc > 0, "
                    f"got {item!r}"
                )
            previous = s

    # -- derived quantities ------------------------------------------------------------------

    @property
    def R_h(self) -> float:  # noqa: N802  (the thesis symbol)
        """Hyperbola parameter ``R_h = d_m √(1/ζ² − 1)`` [m] (§1.7.3, after eq. 1.21)."""
        return self.d_m * math.sqrt(1.0 / self.zeta**2 - 1.0)

    def k1_for(self, d0: float) -> float:
        """Barrier gain giving ``d_nc`` for clearing distance ``d0``: k1 = k2 (π d0 d_nc/2)².

        Inverse of eq. 1.17, ``d_nc = (2/(π d0)) √(k1/k2)`` (§1.6).
        """
        if not (math.isfinite(d0) and d0 > 0.0):
            raise ValueError(f"d0 must be finite and > 0, got {d0!r}")
        return self.k2 * (math.pi * d0 * self.d_nc / 2.0) ** 2

    def d0i(self, limits: LimitsLike) -> float:
        """Unknown-obstacle clearance ``½ a_max T_s² + ε_oi`` (§2.3.3).

        ``T_s = max(v_max/a_max, ω_max/α_max)`` is the time to stop from full speed.
        """
        stop_time = max(limits.v_max / limits.a_max, limits.w_max / limits.alpha_max)
        return 0.5 * limits.a_max * stop_time**2 + self.eps_oi

    def eps_oc(self, s: float) -> float:
        """Known-obstacle margin ε_oc(s) at travelled distance ``s`` [m] (§2.3.3, Fig. 2.10).

        The user profile (piecewise linear, held at its ends) when given, else the linear
        growth ``ε_min + rate·s``; clamped to [ε_oc,min, ε_oc,max] either way.
        """
        if not math.isfinite(s):
            raise ValueError(f"s must be finite, got {s!r}")
        if self.eps_oc_profile:
            xs = [float(p[0]) for p in self.eps_oc_profile]
            ys = [float(p[1]) for p in self.eps_oc_profile]
            raw = float(_interp(s, xs, ys))
        else:
            raw = self.eps_oc_min + self.eps_oc_rate * max(0.0, s)
        return min(self.eps_oc_max, max(self.eps_oc_min, raw))

    def d0c(self, s: float = 0.0) -> float:
        """Known-obstacle clearance ``d0c(s) = d_p + ε_oc(s)`` (§2.3.3)."""
        return self.d_p + self.eps_oc(s)

    def as_dict(self) -> dict[str, object]:
        """Field name → value (for logs and the comparison table)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _interp(x: float, xs: list[float], ys: list[float]) -> float:
    if x <= xs[0]:
        return ys[0]
    for i in range(1, len(xs)):
        if x <= xs[i]:
            t = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return ys[i - 1] + t * (ys[i] - ys[i - 1])
    return ys[-1]


__all__ = ["MODES", "POINT_POTENTIALS", "WELL_TESTS", "AvoidParams"]
