"""Differential-drive kinematics, midpoint integration and odometry drift, without ROS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare.models.kinematics import (
    DiffDriveState,
    KinematicLimits,
    Odometry,
    OdometryErrors,
    arc_pose,
    body_speeds,
    saturate,
    step,
    wheel_rates,
)
from hilare.models.robot import load_profile

LIMITS = KinematicLimits(v_max=0.4, w_max=0.8, a_max=0.3, alpha_max=0.6)
DT = 0.025


def test_accelerations_and_speeds_are_bounded() -> None:
    state = DiffDriveState()
    vs, ws = [0.0], [0.0]
    for _ in range(200):
        state = step(state, 5.0, -5.0, DT, LIMITS)
        vs.append(state.v)
        ws.append(state.w)
    dv, dw = np.diff(vs), np.diff(ws)
    assert np.all(np.abs(dv) <= LIMITS.a_max * DT + 1e-12)
    assert np.all(np.abs(dw) <= LIMITS.alpha_max * DT + 1e-12)
    assert max(vs) == pytest.approx(0.4) and min(ws) == pytest.approx(-0.8)
    # v reaches v_max after v_max / a_max seconds, not sooner
    first = int(np.argmax(np.isclose(vs, 0.4)))
    assert first * DT == pytest.approx(0.4 / 0.3, abs=DT)
    # and braking is bounded as well
    braking = step(state, 0.0, 0.0, DT, LIMITS)
    assert braking.v == pytest.approx(0.4 - 0.3 * DT)
    assert braking.w == pytest.approx(-0.8 + 0.6 * DT)


def test_saturate_applies_acceleration_then_speed_bounds() -> None:
    assert saturate(0.0, 0.0, 1.0, 1.0, 10.0, LIMITS) == (0.4, 0.8)
    assert saturate(0.1, 0.0, 1.0, -1.0, 0.1, LIMITS) == pytest.approx((0.13, -0.06))


def test_straight_line_keeps_heading_and_lateral_position() -> None:
    state = DiffDriveState(Pose2D(1.0, 2.0, 0.5))
    travelled = 0.0
    for _ in range(120):
        state = step(state, 0.3, 0.0, DT, LIMITS)
        travelled += state.v * DT
    assert state.pose.theta == pytest.approx(0.5)
    # every point stays on the line through the start along the heading
    dx, dy = state.pose.x - 1.0, state.pose.y - 2.0
    assert -math.sin(0.5) * dx + math.cos(0.5) * dy == pytest.approx(0.0, abs=1e-12)
    assert math.hypot(dx, dy) == pytest.approx(travelled)


def test_pure_rotation_turns_in_place() -> None:
    state = DiffDriveState(Pose2D(1.0, -1.0, 0.0))
    turned = 0.0
    for _ in range(100):
        state = step(state, 0.0, 0.5, DT, LIMITS)
        turned += state.w * DT
    assert (state.pose.x, state.pose.y) == (1.0, -1.0)
    assert state.pose.theta == pytest.approx(math.remainder(turned, 2 * math.pi))


@pytest.mark.parametrize(("v", "w"), [(0.4, 0.8), (0.2, -0.5), (-0.3, 0.3)])
def test_midpoint_integration_follows_the_exact_arc(v: float, w: float) -> None:
    start = Pose2D(0.5, -0.2, 1.0)
    duration = 4.0
    errors = []
    for dt in (0.05, 0.025):
        state = DiffDriveState(start, v, w)  # already at speed: constant (v, w)
        for _ in range(round(duration / dt)):
            state = step(state, v, w, dt, LIMITS)
        exact = arc_pose(start, v, w, duration)
        errors.append(math.hypot(state.pose.x - exact.x, state.pose.y - exact.y))
        assert state.pose.theta == pytest.approx(exact.theta, abs=1e-12)
    assert errors[1] < 2e-5
    # second order: halving dt divides the position error by about four
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)
    # the radius is v / w: the pose stays on the circle around the centre of rotation
    centre = (start.x - v / w * math.sin(start.theta), start.y + v / w * math.cos(start.theta))
    radius = math.hypot(state.pose.x - centre[0], state.pose.y - centre[1])
    assert radius == pytest.approx(abs(v / w), abs=1e-4)


def test_wheel_rates_and_body_speeds_are_inverse() -> None:
    right, left = wheel_rates(0.3, 0.5, 0.6, 0.1)
    assert (right, left) == pytest.approx(((0.3 + 0.15) / 0.1, (0.3 - 0.15) / 0.1))
    assert body_speeds(right, left, 0.6, 0.1) == pytest.approx((0.3, 0.5))


def test_bad_commands_and_limits_are_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        step(DiffDriveState(), math.nan, 0.0, DT, LIMITS)
    with pytest.raises(ValueError, match="dt"):
        step(DiffDriveState(), 0.0, 0.0, -DT, LIMITS)
    with pytest.raises(ValueError, match="a_max"):
        KinematicLimits(0.4, 0.8, 0.0, 0.6)
    with pytest.raises(ValueError, match="error"):
        OdometryErrors(right_radius=0.7)


def drive(errors: OdometryErrors, seconds: float = 60.0) -> tuple[Pose2D, Pose2D, float]:
    """Ground truth and odometry along a fixed wandering command sequence."""
    profile = load_profile("hilare2")
    odo = Odometry(profile.wheel_base, profile.wheel_radius, errors)
    state = DiffDriveState()
    rng = np.random.default_rng(0)
    n = round(seconds / DT)
    w_cmd = 0.0
    for k in range(n):
        if k % 40 == 0:
            w_cmd = float(rng.uniform(-0.6, 0.6))
        state = step(state, 0.35, w_cmd, DT, profile)
        odo.update(state.v, state.w, DT)
    return state.pose, odo.pose, odo.distance


def test_ideal_odometry_equals_the_ground_truth() -> None:
    truth, odo, distance = drive(OdometryErrors())
    assert odo.x == pytest.approx(truth.x, abs=1e-9)
    assert odo.y == pytest.approx(truth.y, abs=1e-9)
    assert odo.theta == pytest.approx(truth.theta, abs=1e-9)
    assert distance > 15.0


def test_odometry_drift_grows_with_the_errors_and_the_distance() -> None:
    def drift(errors: OdometryErrors, seconds: float) -> float:
        truth, odo, _ = drive(errors, seconds)
        return math.hypot(odo.x - truth.x, odo.y - truth.y)

    small = OdometryErrors(right_radius=0.0025, left_radius=-0.0015, wheel_base=0.0025)
    large = OdometryErrors(right_radius=0.005, left_radius=-0.003, wheel_base=0.005)
    assert drift(small, 60.0) > 0.01
    assert drift(large, 60.0) > 1.5 * drift(small, 60.0)
    assert drift(large, 60.0) > 1.5 * drift(large, 20.0)
    # radii and axle 1 % too large together: headings exact, distances 1 % too long
    scale = OdometryErrors(right_radius=0.01, left_radius=0.01, wheel_base=0.01)
    truth, odo, distance = drive(scale, 10.0)
    _, _, true_distance = drive(OdometryErrors(), 10.0)
    assert odo.theta == pytest.approx(truth.theta, abs=1e-9)
    assert distance == pytest.approx(1.01 * true_distance)


def test_drifting_profile_builds_an_erroneous_odometry() -> None:
    odo = Odometry.from_profile(load_profile("hilare2_drift"))
    assert odo.radius_right == pytest.approx(0.10 * 1.005)
    assert odo.axle == pytest.approx(0.60 * 1.005)
    pose = odo.update_wheels(1.0, 1.0)  # one radian on both wheels
    assert pose.x == pytest.approx(0.5 * (0.1005 + 0.0997))
    odo.reset(Pose2D(1.0, 0.0, 0.0))
    assert odo.pose == Pose2D(1.0, 0.0, 0.0) and odo.distance == 0.0
