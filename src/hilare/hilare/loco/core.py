"""Loco's control laws, free of ROS.

* Speed and acceleration saturation of a (v, ω) command, [K] §1.7.5 (digest
  ``seed-part1-avoid.md`` §2.4): each period the speeds move toward the command by at most
  ``a_max·dt`` and ``α_max·dt`` and are clamped to ``v_max`` and ``ω_max``.
* Reference tracking (``locoTrack``): the unicycle tracking law of Kanayama et al. (1990),
  with the reference speeds as feed-forward; [K] only says Loco "servoes the base on a
  reference", so the law is ours (proposal).
* Elementary motions (turn, move, arc, stop) closed on odometry with a braking-distance speed
  profile ``v ≤ sqrt(2·a_max·remaining)``, so the robot ends at rest on the target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from hilare.genom.reports import Report, ReportCatalog
from hilare.models import kinematics
from hilare.models.geometry import Pose2D, wrap_angle
from hilare.models.kinematics import KinematicLimits

LIMIT_NAMES = ("v_max", "w_max", "a_max", "alpha_max")


def check_limits(
    values: dict[str, float], ceiling: Optional[KinematicLimits] = None
) -> Optional[Report]:
    """None when every limit is finite, positive and within ``ceiling`` (the robot's)."""
    for name in LIMIT_NAMES:
        value = values[name]
        if not math.isfinite(value) or value <= 0.0:
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"{name} must be finite and > 0, got {value}"
            )
        if ceiling is not None and value > getattr(ceiling, name) + 1e-12:
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"{name} {value} exceeds the robot's limit {getattr(ceiling, name)}"
            )
    return None


def saturate(
    v_cmd: float, w_cmd: float, v_prev: float, w_prev: float, limits: KinematicLimits, dt: float
) -> tuple[float, float]:
    """Limit the change of (v, ω) over ``dt`` by the accelerations, then the speeds ([K] §1.7.5)."""
    return kinematics.saturate(v_prev, w_prev, v_cmd, w_cmd, dt, limits)


@dataclass(frozen=True)
class TrackingGains:
    """Gains of the tracking law."""

    k_x: float = 1.5      # [1/s] along-track error -> speed
    k_y: float = 40.0     # [1/m²] cross-track error (times v_r) -> turn rate
    k_theta: float = 3.0  # [1/s] heading error -> turn rate


def tracking_error(pose: Pose2D, ref: Pose2D) -> tuple[float, float, float]:
    """The reference expressed in the robot frame: (e_x, e_y, e_θ)."""
    dx, dy = ref.x - pose.x, ref.y - pose.y
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(ref.theta - pose.theta)


def tracking_command(
    pose: Pose2D, ref: Pose2D, v_ref: float, w_ref: float, gains: TrackingGains
) -> tuple[float, float]:
    """Kanayama-type law: v = v_r cos e_θ + k_x e_x,  ω = ω_r + v_r k_y e_y + k_θ sin e_θ.

    The heading term does not scale with v_r (a variant of Kanayama et al. 1990) so that a
    reference turning in place is tracked too.
    """
    e_x, e_y, e_theta = tracking_error(pose, ref)
    v = v_ref * math.cos(e_theta) + gains.k_x * e_x
    w = w_ref + v_ref * gains.k_y * e_y + gains.k_theta * math.sin(e_theta)
    return v, w


def braking_speed(remaining: float, speed_max: float, accel: float) -> float:
    """The highest speed from which the robot can still stop within ``remaining`` (≥ 0)."""
    return min(speed_max, math.sqrt(2.0 * accel * max(0.0, remaining)))


@dataclass
class MotionProgress:
    """Where an elementary motion stands after one step."""

    v: float
    w: float
    remaining: float      # fraction of the motion left, 1..0
    done: bool


class ElementaryMotion:
    """Turn, move or arc from a start pose, closed on odometry, ending at rest.

    Args:
        kind: ``"turn"``, ``"move"`` or ``"arc"``.
        start: pose when the motion starts.
        angle: signed rotation (turn, arc) [rad].
        distance: signed distance (move) [m].
        radius: arc radius [m] (> 0).
        limits: speed and acceleration limits.
    """

    POSITION_TOLERANCE = 0.005   # [m]
    ANGLE_TOLERANCE = 0.005      # [rad]
    STOPPED_SPEED = 0.02         # [m/s] and [rad/s]
    HEADING_GAIN = 2.0           # [1/s] heading hold during a move
    BRAKING_FRACTION = 0.8       # plan braking at 80 % of the deceleration limit: the margin
    #                              absorbs the command and odometry delays (no overshoot)

    def __init__(
        self,
        kind: str,
        start: Pose2D,
        limits: KinematicLimits,
        angle: float = 0.0,
        distance: float = 0.0,
        radius: float = 0.0,
    ) -> None:
        if kind not in ("turn", "move", "arc"):
            raise ValueError(f"unknown motion {kind!r}")
        self.kind = kind
        self.start = start
        self.limits = limits
        self.angle = angle
        self.distance = distance
        self.radius = radius
        self.turned = 0.0
        self.travelled = 0.0
        self._last_theta = start.theta

    @staticmethod
    def validate(kind: str, angle: float, distance: float, radius: float) -> Optional[str]:
        """None when the motion's arguments make sense, else a message."""
        values = {"angle": angle, "distance": distance, "radius": radius}
        for name, value in values.items():
            if not math.isfinite(value):
                return f"{name} must be finite, got {value}"
        if kind == "arc" and radius <= 0.0:
            return f"radius must be > 0 for an arc, got {radius}"
        if kind in ("turn", "arc") and abs(angle) > 4 * math.pi:
            return f"|angle| must be <= 4π, got {angle}"
        if kind == "move" and abs(distance) > 100.0:
            return f"|distance| must be <= 100 m, got {distance}"
        return None

    def step(self, pose: Pose2D, v: float, w: float, dt: float) -> MotionProgress:
        """The saturated (v, ω) for the next period, given the odometric pose and speeds."""
        self.turned += wrap_angle(pose.theta - self._last_theta)
        self._last_theta = pose.theta
        lim = self.limits
        brake = self.BRAKING_FRACTION
        if self.kind == "turn":
            left = self.angle - self.turned
            w_cmd = math.copysign(braking_speed(abs(left), lim.w_max, brake * lim.alpha_max), left)
            v_cmd = 0.0
            total, rest = abs(self.angle), abs(left)
            at_target = rest <= self.ANGLE_TOLERANCE
        elif self.kind == "move":
            dx, dy = pose.x - self.start.x, pose.y - self.start.y
            heading = (math.cos(self.start.theta), math.sin(self.start.theta))
            self.travelled = dx * heading[0] + dy * heading[1]
            left = self.distance - self.travelled
            v_cmd = math.copysign(braking_speed(abs(left), lim.v_max, brake * lim.a_max), left)
            w_cmd = self.HEADING_GAIN * wrap_angle(self.start.theta - pose.theta)
            total, rest = abs(self.distance), abs(left)
            at_target = rest <= self.POSITION_TOLERANCE
        else:
            left = self.angle - self.turned
            # both the angular and the linear limits bound the angular rate on an arc
            w_limit = min(lim.w_max, lim.v_max / self.radius)
            alpha = min(lim.alpha_max, lim.a_max / self.radius)
            w_cmd = math.copysign(braking_speed(abs(left), w_limit, brake * alpha), left)
            v_cmd = abs(w_cmd) * self.radius
            self.travelled = abs(self.turned) * self.radius
            total, rest = abs(self.angle), abs(left)
            at_target = rest <= self.ANGLE_TOLERANCE
        if at_target or (total > 0 and rest <= 0.0):
            v_cmd, w_cmd = 0.0, 0.0
        if self.kind == "arc":
            # keep v = |ω|·r during the speed changes too, so the path stays on the circle
            arc_limits = KinematicLimits(lim.v_max, w_limit, lim.a_max, alpha)
            _, w_out = saturate(0.0, w_cmd, 0.0, w, arc_limits, dt)
            v_out = abs(w_out) * self.radius
        else:
            v_out, w_out = saturate(v_cmd, w_cmd, v, w, lim, dt)
        stopped = abs(v) <= self.STOPPED_SPEED and abs(w) <= self.STOPPED_SPEED
        remaining = 0.0 if total == 0 else min(1.0, rest / total)
        return MotionProgress(v_out, w_out, remaining, done=(at_target or total == 0) and stopped)


def stop_step(v: float, w: float, limits: KinematicLimits, dt: float) -> tuple[float, float, bool]:
    """One period of a controlled stop: the saturated command and whether the robot is at rest."""
    v_out, w_out = saturate(0.0, 0.0, v, w, limits, dt)
    return v_out, w_out, v_out == 0.0 and w_out == 0.0
