"""Gains and thresholds of the SBC actions, one frozen dataclass per action, all in one bundle.

The thesis gives the structure of every potential but almost no numbers (digest §7): the values
below are our proposals, tuned in the closed-loop harness with the digest §5 robot (v_max 0.4
m/s, ω_max 0.6 rad/s, a_max 0.3 m/s², ω̇_max 0.8 rad/s², l_c 0.3 m, dt 0.05 s). Gains act on a
unit mass at the control point and a unit inertia about the axle (see
:mod:`hilare_sbc.control`), so a stiffness ``k`` is in s⁻² and a damping in s⁻¹; "critical"
means ``2 √k``. The ROS node loads these from ``config/sbc.yaml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from hilare_sbc.control import LocalMinimumParams
from hilare_sbc.perception import PerceptionParams, RepulsionParams, WallParams
from hilare_sbc.servoed import ServoedParams
from hilare_sbc.vertex import VertexParams


def _check_positive(obj: object, *names: str, allow_zero: bool = False) -> None:
    for name in names:
        value = getattr(obj, name)
        ok = value >= 0.0 if allow_zero else value > 0.0
        if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
            bound = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{type(obj).__name__}.{name} must be finite and {bound}, got "
                             f"{value!r}")


@dataclass(frozen=True)
class StopParams:
    """The smooth stop by damping only (failures, aborts; §3.3.1 "only damping is left").

    Attributes:
        damping: ``k`` of ``v̇ = −k v``, ``ω̇ = −k ω`` [s⁻¹].
        rest_speed: below this |v| [m/s] ...
        rest_rate: ... and this |ω| [rad/s] the robot is at rest.
    """

    damping: float = 2.0
    rest_speed: float = 0.01
    rest_rate: float = 0.01

    def __post_init__(self) -> None:
        _check_positive(self, "damping", "rest_speed", "rest_rate")


@dataclass(frozen=True)
class FreeSpaceGains:
    """SBC_TURN / SBC_MOVE / SBC_ARC: odometric moves with braking profiles (fig. 4.3).

    Attributes:
        position_tolerance: end when the remaining length is below this [m] ...
        angle_tolerance: ... or the remaining rotation below this [rad].
        speed_fraction: fraction of v_max / ω_max used.
        heading_gain: heading correction on straight legs [s⁻¹] (keeps the leg's heading).
        deceleration_fraction: fraction of a_max / ω̇_max planned for braking (margin for the
            discrete steps).
    """

    position_tolerance: float = 0.002
    angle_tolerance: float = 0.002
    speed_fraction: float = 1.0
    heading_gain: float = 2.0
    deceleration_fraction: float = 0.9

    def __post_init__(self) -> None:
        _check_positive(self, "position_tolerance", "angle_tolerance", "speed_fraction",
                        "heading_gain", "deceleration_fraction")
        if self.speed_fraction > 1.0 or self.deceleration_fraction > 1.0:
            raise ValueError("speed_fraction and deceleration_fraction must be <= 1")


@dataclass(frozen=True)
class ContactGains:
    """SBC_MOVE_TO_CONTACT (eq. 3.2, §3.3.1).

    Attributes:
        cruise_speed: speed of the saturated branch, ``k_c m / k_v`` [m/s] (§1.3 design rule;
            the digest proposes ≈ 0.8 v_max); ``k_c`` follows from it per request.
        damping: ``k_v`` [s⁻¹].
        barrier: ``η`` of P1 [m³/s²].
        saturation_distance: ``d_m``, where the linear branch P3 starts [m]; the sensor range
            is used when it is shorter (DERIVATIONS.md §3).
        switch_slope: ``λ`` of f_Lm and of the blind-travel function [m⁻¹] (figs. 3.3: 1, 10).
        sector_half_angle: half opening of the task sector Ω [rad].
        converge_tolerance: end as soon as | |d| − d_c | is below this and the robot is slow
            [m].
        slow_speed: "slow" for that test [m/s].
        side_repulsion: add the rotational repulsion of the objects outside Ω (§3.3.1).
        heading_gain: stiffness of a pull back to the start heading [s⁻²] (proposal: keeps
            j5, the straight line, once the repulsion has bent the path).
        heading_damping: angular damping [s⁻¹].
    """

    cruise_speed: float = 0.3
    damping: float = 3.0
    barrier: float = 0.002
    saturation_distance: float = 1.0
    switch_slope: float = 10.0
    sector_half_angle: float = math.radians(30.0)
    converge_tolerance: float = 0.01
    slow_speed: float = 0.03
    side_repulsion: bool = True
    heading_gain: float = 1.0
    heading_damping: float = 2.0

    def __post_init__(self) -> None:
        _check_positive(self, "cruise_speed", "damping", "saturation_distance", "switch_slope",
                        "converge_tolerance", "slow_speed", "heading_damping")
        _check_positive(self, "heading_gain", allow_zero=True)
        _check_positive(self, "barrier", allow_zero=True)
        if not 0.0 < self.sector_half_angle <= math.pi / 2.0:
            raise ValueError(
                f"contact sector_half_angle must be in (0, π/2], got {self.sector_half_angle!r}"
            )


@dataclass(frozen=True)
class ParallelizeGains:
    """SBC_PARALLELIZE (§3.3.2, eq. 3.3).

    Attributes:
        k_alpha: ``k_α`` of P_α [s⁻²].
        k_theta: ``K_θ`` of the forced rotation P_θ [s⁻²].
        k_omega: ``k_ω`` angular damping [s⁻¹] (critical for k_α: 2√2).
        switch_slope: ``λ`` of f_θ [rad⁻¹].
        latch_tolerance: the forced rotation counts as done within this of θ_min [rad].
        align_tolerance: success when |α| is below this [rad] ...
        rest_rate: ... and |ω| below this [rad/s] for ``settle_cycles`` cycles.
        settle_cycles: cycles the success condition must hold.
        no_wall_time: NO_WALL after this long without a wall once the forced rotation is
            done [s].
        ambiguity_distance: two side walls whose clearances differ by less than this ...
        ambiguity_angle: ... and whose orientations differ by more than this are ambiguous
            (fig. 3.7) when the alignment takes over.
    """

    k_alpha: float = 2.0
    k_theta: float = 2.0
    k_omega: float = 2.83
    switch_slope: float = 10.0
    latch_tolerance: float = 0.02
    align_tolerance: float = math.radians(1.0)
    rest_rate: float = 0.02
    settle_cycles: int = 3
    no_wall_time: float = 3.0
    ambiguity_distance: float = 0.05
    ambiguity_angle: float = 0.3

    def __post_init__(self) -> None:
        _check_positive(self, "k_alpha", "k_theta", "k_omega", "switch_slope",
                        "latch_tolerance", "align_tolerance", "rest_rate", "settle_cycles",
                        "no_wall_time", "ambiguity_angle")
        _check_positive(self, "ambiguity_distance", allow_zero=True)


@dataclass(frozen=True)
class WallFollowGains:
    """SBC_WALL_FOLLOW (eq. 3.4, §3.3.3, §3.6).

    Attributes:
        cruise_speed: speed along the wall, ``c / k_ẋ`` [m/s].
        k_x: stiffness of the end attraction P_x (saturated at the drive c) [s⁻²].
        k_xdot: longitudinal damping ``k_ẋ`` [s⁻¹].
        k_y: lateral stiffness of P_y [s⁻²].
        lateral_saturation: P_y is linear beyond this error [m], which fixes the approach angle
            ``k_y e_sat / (l_c k_α)`` (the "constant approach angle" of fig. 3.13).
        k_ydot: lateral damping ``k_ẏ`` [s⁻¹].
        k_alpha: ``k_α`` of P_α [s⁻²]; ``k_α > k_y`` as in fig. 3.13.
        k_thetadot: heading damping ``k_θ̇`` [s⁻¹].
        barrier: ``η`` of the barrier in P_y, on the body clearance [m³/s²].
        max_approach_angle: ``α_m`` [rad]: BAD_APPROACH when exceeded at the start (a
            request may set its own).
        switch_slope: ``λ`` of f_wf [m⁻¹].
        turn_slope_factor: f_sw uses ``λ = factor / |Δθ_v|`` [-] (digest proposal 3).
        ring_softening: ``ε_r`` of P_sw [m].
        ring_gain: scale of P_sw [-]; its radial stiffness near the circle is ``8 × gain``.
        end_tolerance: End_Follow succeeds when the remaining length is below this [m] ...
        rest_speed: ... and |v| below this [m/s].
        switch_turn_tolerance: a wall switch is complete when the heading is within this of
            the next wall's [rad].
        side_switch_length: distance over which a Switch_Side blends the two sides [m].
        concave_turn_speed_fraction: the inside-corner arc has radius
            ``cruise / (fraction · ω_max)`` [-].
        no_wall_time: NO_WALL when no wall is found on the side for this long at the start [s].
    """

    cruise_speed: float = 0.3
    k_x: float = 0.56
    k_xdot: float = 1.5
    k_y: float = 1.5
    lateral_saturation: float = 0.2
    k_ydot: float = 2.45
    k_alpha: float = 3.0
    k_thetadot: float = 3.46
    barrier: float = 0.005
    max_approach_angle: float = 0.8
    switch_slope: float = 10.0
    turn_slope_factor: float = 3.0
    ring_softening: float = 0.05
    ring_gain: float = 0.25
    end_tolerance: float = 0.01
    rest_speed: float = 0.02
    switch_turn_tolerance: float = 0.1
    side_switch_length: float = 0.5
    concave_turn_speed_fraction: float = 0.8
    no_wall_time: float = 2.0

    def __post_init__(self) -> None:
        _check_positive(self, "concave_turn_speed_fraction", "no_wall_time")
        _check_positive(self, "cruise_speed", "k_x", "k_xdot", "k_y", "lateral_saturation",
                        "k_ydot", "k_alpha", "k_thetadot", "max_approach_angle",
                        "switch_slope", "turn_slope_factor", "ring_softening", "ring_gain",
                        "end_tolerance", "rest_speed", "switch_turn_tolerance",
                        "side_switch_length")
        _check_positive(self, "barrier", allow_zero=True)

    @property
    def drive(self) -> float:
        """The saturated longitudinal force ``c = cruise · k_ẋ`` (§1.3: v → c / k_ẋ)."""
        return self.cruise_speed * self.k_xdot


@dataclass(frozen=True)
class MaintainGains:
    """SBC_MAINTAIN_POSITION (§3.4, proposal): the attraction of eq. 1.21 plus the repulsion.

    ``U_g = K_g √(d_g² + R²)`` (§1.7.3) pulls the control point back to the held point with
    a force of norm ``K_g d_g / √(d_g² + R²)``: linear near it, nearly constant far away. The
    thesis makes R a function of the limit distance d_m: at ``d_m`` the force reaches the
    fraction ``j = d_m / √(d_m² + R²)`` of ``K_g``, so ``R = d_m √(1/j² − 1)``.

    Attributes:
        cruise_speed: return speed far from the point, ``K_g / k_d`` [m/s] (Annex C.2).
        damping: ``k_d`` of ``−k_d q̇`` [s⁻¹].
        limit_distance: ``d_m`` [m].
        limit_fraction: ``j`` in (0, 1) [-].
        rest_speed: "at rest" for the end of a timed hold [m/s].
    """

    cruise_speed: float = 0.15
    damping: float = 3.0
    limit_distance: float = 0.3
    limit_fraction: float = 0.9
    rest_speed: float = 0.02

    def __post_init__(self) -> None:
        _check_positive(self, "cruise_speed", "damping", "limit_distance", "rest_speed")
        if not 0.0 < self.limit_fraction < 1.0:
            raise ValueError(f"MaintainGains.limit_fraction must be in (0, 1), got "
                             f"{self.limit_fraction!r}")

    @property
    def gain(self) -> float:
        """``K_g = cruise · k_d`` [m/s²]."""
        return self.cruise_speed * self.damping

    @property
    def softening(self) -> float:
        """``R = d_m √(1/j² − 1)`` [m]."""
        return self.limit_distance * math.sqrt(1.0 / self.limit_fraction ** 2 - 1.0)


@dataclass(frozen=True)
class LoseObstaclesGains:
    """SBC_LOSE_OBSTACLES (§3.4, proposal): a purely repulsive potential.

    Every perceived obstacle repels with the point form of the rotational potential,
    ``p1 + p2`` (eq. 1.16 without the heading weight: the task is to leave, not to turn
    parallel), of influence distance ``d_i = clearance + influence_margin`` so that the push is
    still positive where the clearance is reached.

    Attributes:
        influence_margin: ``d_i − clearance`` [m] (> 0).
        k2: gain of ``p2 = k2/2 (d_i − d)²`` [s⁻²].
        non_collision: ``d_nc`` [m], sets ``k1 = k2 (π d_i d_nc / 2)²`` (eq. 1.17 inverted).
        damping: ``k_d`` of ``−k_d q̇`` [s⁻¹].
        cruise_speed: the push is saturated at ``k_d · cruise`` so the robot leaves at most
            this fast (Annex C.2) and stops within ``cruise² / (2 a_max)`` [m/s].
    """

    influence_margin: float = 0.1
    k2: float = 2.0
    non_collision: float = 0.05
    damping: float = 2.0
    cruise_speed: float = 0.15

    def __post_init__(self) -> None:
        _check_positive(self, "influence_margin", "k2", "non_collision", "damping",
                        "cruise_speed")


@dataclass(frozen=True)
class Tunables:
    """Everything an SBC action needs besides its request parameters."""

    stop: StopParams = field(default_factory=StopParams)
    free_space: FreeSpaceGains = field(default_factory=FreeSpaceGains)
    contact: ContactGains = field(default_factory=ContactGains)
    parallelize: ParallelizeGains = field(default_factory=ParallelizeGains)
    wall_follow: WallFollowGains = field(default_factory=WallFollowGains)
    maintain: MaintainGains = field(default_factory=MaintainGains)
    lose_obstacles: LoseObstaclesGains = field(default_factory=LoseObstaclesGains)
    wall: WallParams = field(default_factory=WallParams)
    vertex: VertexParams = field(default_factory=VertexParams)
    servoed: ServoedParams = field(default_factory=ServoedParams)
    repulsion: RepulsionParams = field(default_factory=RepulsionParams)
    perception: PerceptionParams = field(default_factory=PerceptionParams)
    local_minimum: LocalMinimumParams = field(default_factory=LocalMinimumParams)

    def section_names(self) -> list[str]:
        """Names of the sections (the YAML layout of the node's parameters)."""
        return [f.name for f in fields(self)]


__all__ = [
    "ContactGains",
    "FreeSpaceGains",
    "LoseObstaclesGains",
    "MaintainGains",
    "ParallelizeGains",
    "StopParams",
    "Tunables",
    "WallFollowGains",
]
