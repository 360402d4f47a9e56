"""Differential-drive kinematics of Hilare2, with saturation, midpoint integration and odometry.

Model [K ch. 1.5]: wheel radius r, axle length E, wheel rates q̇r, q̇l;
v = r(q̇r + q̇l)/2, ω = r(q̇r − q̇l)/E; zero turning radius, reference point at the middle of the
motor-wheel axis. Integration scheme (digest ``seed-architecture.md`` §3.5, after [K Annex C.3]):

    v = v_prev + clamp(v_cmd − v_prev, ±a_max·dt) ;  ω = ω_prev + clamp(ω_cmd − ω_prev, ±α_max·dt)
    v = clamp(v, ±v_max) ;  ω = clamp(ω, ±ω_max)
    wheel arcs  D_r = (v + E·ω/2)·dt ,  D_l = (v − E·ω/2)·dt
    ΔS = (D_r + D_l)/2 ;  Δθ = (D_r − D_l)/E
    x += ΔS·cos(θ + Δθ/2) ;  y += ΔS·sin(θ + Δθ/2) ;  θ += Δθ

The ground truth uses the true wheel geometry, so ΔS = v·dt and Δθ = ω·dt exactly. The
:class:`Odometry` sees the same wheel rotations but converts them to arcs with the radii and
axle it believes in (relative errors of :class:`OdometryErrors`), so its pose drifts from the
ground truth when the errors are not zero, as with Hilare2's separate odometric wheels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Protocol

from hilare.models.geometry import IDENTITY, Pose2D, wrap_angle


class LimitsLike(Protocol):
    """Anything that carries the four limits (a :class:`KinematicLimits`, a ``RobotProfile``)."""

    @property
    def v_max(self) -> float:
        """Maximum linear speed [m/s]."""

    @property
    def w_max(self) -> float:
        """Maximum angular speed [rad/s]."""

    @property
    def a_max(self) -> float:
        """Maximum linear acceleration [m/s²]."""

    @property
    def alpha_max(self) -> float:
        """Maximum angular acceleration [rad/s²]."""


@dataclass(frozen=True)
class KinematicLimits:
    """Speed and acceleration bounds; ``math.inf`` means unbounded."""

    v_max: float
    w_max: float
    a_max: float
    alpha_max: float

    def __post_init__(self) -> None:
        for name in ("v_max", "w_max", "a_max", "alpha_max"):
            value = getattr(self, name)
            if not value > 0.0:  # also refuses NaN
                raise ValueError(f"{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class DiffDriveState:
    """Ground-truth state of the robot: pose in the world, current speeds [m/s, rad/s]."""

    pose: Pose2D = IDENTITY
    v: float = 0.0
    w: float = 0.0


def _clamp(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))


def saturate(
    v_prev: float, w_prev: float, v_cmd: float, w_cmd: float, dt: float, limits: LimitsLike
) -> tuple[float, float]:
    """Speeds after ``dt`` [s] aiming at the commands: acceleration bound, then speed bound."""
    v = v_prev + _clamp(v_cmd - v_prev, limits.a_max * dt)
    w = w_prev + _clamp(w_cmd - w_prev, limits.alpha_max * dt)
    return _clamp(v, limits.v_max), _clamp(w, limits.w_max)


def midpoint_step(pose: Pose2D, ds: float, dtheta: float) -> Pose2D:
    """The pose after travelling the arc ``ds`` [m] while turning by ``dtheta`` [rad].

    The chord is taken along the mid-step heading θ + Δθ/2 (second-order accurate).
    """
    mid = pose.theta + 0.5 * dtheta
    return Pose2D(
        pose.x + ds * math.cos(mid),
        pose.y + ds * math.sin(mid),
        wrap_angle(pose.theta + dtheta),
    )


def step(
    state: DiffDriveState, v_cmd: float, w_cmd: float, dt: float, limits: LimitsLike
) -> DiffDriveState:
    """Advance the ground truth by ``dt`` [s] under the commands (the §3.5 scheme).

    Raises:
        ValueError: a non-finite command or a negative or non-finite ``dt``.
    """
    if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
        raise ValueError(f"commands must be finite, got v={v_cmd!r}, w={w_cmd!r}")
    if not (math.isfinite(dt) and dt >= 0.0):
        raise ValueError(f"dt must be finite and >= 0, got {dt!r}")
    v, w = saturate(state.v, state.w, v_cmd, w_cmd, dt, limits)
    return DiffDriveState(midpoint_step(state.pose, v * dt, w * dt), v, w)


def arc_pose(pose: Pose2D, v: float, w: float, duration: float) -> Pose2D:
    """Closed-form pose after moving at constant (v, ω) for ``duration`` [s] (exact arc)."""
    if abs(w) < 1e-12:
        return Pose2D(
            pose.x + v * duration * math.cos(pose.theta),
            pose.y + v * duration * math.sin(pose.theta),
            pose.theta,
        )
    radius = v / w
    theta = pose.theta + w * duration
    return Pose2D(
        pose.x + radius * (math.sin(theta) - math.sin(pose.theta)),
        pose.y - radius * (math.cos(theta) - math.cos(pose.theta)),
        wrap_angle(theta),
    )


def wheel_rates(v: float, w: float, wheel_base: float, wheel_radius: float) -> tuple[float, float]:
    """Right and left wheel rates [rad/s] giving body speeds (v, ω)."""
    half = 0.5 * wheel_base * w
    return (v + half) / wheel_radius, (v - half) / wheel_radius


def body_speeds(
    rate_right: float, rate_left: float, wheel_base: float, wheel_radius: float
) -> tuple[float, float]:
    """Body speeds (v, ω) from the wheel rates [rad/s]: v = r(q̇r + q̇l)/2, ω = r(q̇r − q̇l)/E."""
    return (
        wheel_radius * (rate_right + rate_left) / 2.0,
        wheel_radius * (rate_right - rate_left) / wheel_base,
    )


@dataclass(frozen=True)
class OdometryErrors:
    """Relative errors of the geometry the odometry believes in (0.01 = 1 % too large)."""

    right_radius: float = 0.0
    left_radius: float = 0.0
    wheel_base: float = 0.0

    def __post_init__(self) -> None:
        for name in ("right_radius", "left_radius", "wheel_base"):
            value = getattr(self, name)
            if not (math.isfinite(value) and -0.5 < value < 0.5):
                raise ValueError(f"odometry {name} error must be in (-0.5, 0.5), got {value!r}")

    @property
    def ideal(self) -> bool:
        """True when every error is zero (odometry equals the ground truth)."""
        return self.right_radius == 0.0 and self.left_radius == 0.0 and self.wheel_base == 0.0


class OdometryGeometry(Protocol):
    """What :meth:`Odometry.from_profile` reads (a ``RobotProfile`` has it)."""

    @property
    def wheel_base(self) -> float:
        """True axle length [m]."""

    @property
    def wheel_radius(self) -> float:
        """True wheel radius [m]."""

    @property
    def odometry(self) -> OdometryErrors:
        """Relative errors of the odometric geometry."""


class Odometry:
    """Dead reckoning from wheel rotations, with possibly wrong wheel radii and axle length.

    Args:
        wheel_base: true axle length E [m].
        wheel_radius: true wheel radius r [m].
        errors: relative errors of the radii and axle the odometry uses.
        pose: initial odometric pose (``odom`` frame).
    """

    def __init__(
        self,
        wheel_base: float,
        wheel_radius: float,
        errors: Optional[OdometryErrors] = None,
        pose: Pose2D = IDENTITY,
    ) -> None:
        if not (wheel_base > 0.0 and wheel_radius > 0.0):
            raise ValueError(
                f"wheel_base and wheel_radius must be > 0, got {wheel_base!r}, {wheel_radius!r}"
            )
        self.wheel_base = wheel_base
        self.wheel_radius = wheel_radius
        errors = errors if errors is not None else OdometryErrors()
        self.errors = errors
        self.radius_right = wheel_radius * (1.0 + errors.right_radius)
        self.radius_left = wheel_radius * (1.0 + errors.left_radius)
        self.axle = wheel_base * (1.0 + errors.wheel_base)
        self.pose = pose
        self.distance = 0.0
        """Travelled distance as the odometry measures it [m]."""

    @classmethod
    def from_profile(cls, profile: OdometryGeometry, pose: Pose2D = IDENTITY) -> Odometry:
        """The odometry of a robot profile (its wheel geometry and odometry errors)."""
        return cls(profile.wheel_base, profile.wheel_radius, profile.odometry, pose)

    def reset(self, pose: Pose2D = IDENTITY) -> None:
        """Restart from ``pose`` with a zero travelled distance."""
        self.pose = pose
        self.distance = 0.0

    def update_wheels(self, dphi_right: float, dphi_left: float) -> Pose2D:
        """Account for wheel rotations [rad] since the last update; returns the new pose."""
        d_r = self.radius_right * dphi_right
        d_l = self.radius_left * dphi_left
        ds = 0.5 * (d_r + d_l)
        self.pose = midpoint_step(self.pose, ds, (d_r - d_l) / self.axle)
        self.distance += abs(ds)
        return self.pose

    def update(self, v: float, w: float, dt: float) -> Pose2D:
        """Account for a true body motion (v, ω) held for ``dt`` [s]; returns the new pose.

        The true wheel rotations come from the true geometry; the odometry then reads them with
        its own (erroneous) one.
        """
        rate_r, rate_l = wheel_rates(v, w, self.wheel_base, self.wheel_radius)
        return self.update_wheels(rate_r * dt, rate_l * dt)
