"""Loco's control laws, closed on a simple unicycle, without ROS."""

from __future__ import annotations

import itertools
import math

import pytest

from hilare.loco.core import (
    ElementaryMotion,
    TrackingGains,
    check_limits,
    saturate,
    stop_step,
    tracking_command,
)
from hilare.models.geometry import Pose2D as Pose
from hilare.models.geometry import wrap_angle as wrap
from hilare.models.kinematics import KinematicLimits

LIMITS = KinematicLimits(v_max=0.4, w_max=0.8, a_max=0.3, alpha_max=0.6)
DT = 0.025


def integrate(pose: Pose, v: float, w: float, dt: float) -> Pose:
    mid = pose.theta + 0.5 * w * dt
    return Pose(pose.x + v * dt * math.cos(mid), pose.y + v * dt * math.sin(mid),
                wrap(pose.theta + w * dt))


def run_motion(motion: ElementaryMotion, start: Pose, max_time: float = 60.0
               ) -> tuple[Pose, list[tuple[float, float]]]:
    pose, v, w = start, 0.0, 0.0
    speeds = []
    t = 0.0
    while t < max_time:
        progress = motion.step(pose, v, w, DT)
        if progress.done:
            return pose, speeds
        v, w = progress.v, progress.w
        speeds.append((v, w))
        pose = integrate(pose, v, w, DT)
        t += DT
    raise AssertionError("motion did not end")


def test_saturation_limits_accelerations_then_speeds() -> None:
    v, w = saturate(10.0, -10.0, 0.0, 0.0, LIMITS, 0.1)
    assert v == pytest.approx(0.03) and w == pytest.approx(-0.06)
    v, w = saturate(10.0, 10.0, 0.39, 0.79, LIMITS, 0.1)
    assert (v, w) == (0.4, 0.8)


@pytest.mark.parametrize("angle", [math.pi / 2, -2.0, 0.05, 2 * math.pi])
def test_turn_ends_at_rest_on_the_angle_without_moving(angle: float) -> None:
    start = Pose(1.0, 2.0, 0.3)
    end, speeds = run_motion(ElementaryMotion("turn", start, LIMITS, angle=angle), start)
    turned = sum(w for _, w in speeds) * DT
    assert turned == pytest.approx(angle, abs=0.01)
    assert (end.x, end.y) == pytest.approx((1.0, 2.0))
    assert all(abs(w) <= LIMITS.w_max + 1e-12 for _, w in speeds)
    accels = [abs(b[1] - a[1]) / DT for a, b in itertools.pairwise(speeds)]
    assert max(accels) <= LIMITS.alpha_max + 1e-9


@pytest.mark.parametrize("distance", [1.5, -0.7, 0.01])
def test_move_ends_at_rest_on_the_distance_along_the_start_heading(distance: float) -> None:
    start = Pose(0.0, 0.0, math.pi / 4)
    end, speeds = run_motion(ElementaryMotion("move", start, LIMITS, distance=distance), start)
    along = end.x * math.cos(start.theta) + end.y * math.sin(start.theta)
    assert along == pytest.approx(distance, abs=0.01)
    assert abs(wrap(end.theta - start.theta)) < 0.01
    assert max(abs(v) for v, _ in speeds) <= LIMITS.v_max + 1e-12


def test_arc_follows_the_circle() -> None:
    start = Pose(0.0, 0.0, 0.0)
    radius, angle = 1.05, math.pi / 2  # Table 4.x arcs of [K]: r = 1.05 m
    end, _ = run_motion(ElementaryMotion("arc", start, LIMITS, angle=angle, radius=radius),
                        start)
    # left turn of 90° on a circle centred at (0, r): end at (r, r) heading +90°
    assert (end.x, end.y) == pytest.approx((radius, radius), abs=0.03)
    assert end.theta == pytest.approx(angle, abs=0.01)


def test_motion_validation_messages() -> None:
    assert "radius" in (ElementaryMotion.validate("arc", 1.0, 0.0, 0.0) or "")
    assert "finite" in (ElementaryMotion.validate("move", 0.0, math.nan, 0.0) or "")
    assert ElementaryMotion.validate("turn", 1.0, 0.0, 0.0) is None
    too_fast = {"v_max": 1.0, "w_max": 0.5, "a_max": 0.1, "alpha_max": 0.1}
    assert "exceeds" in str(check_limits(too_fast, LIMITS))
    assert "> 0" in str(check_limits({**too_fast, "w_max": -1.0}))


def test_tracking_converges_on_a_moving_reference() -> None:
    pose = Pose(0.0, -0.3, 0.4)  # starts off the line, badly headed
    v, w, gains = 0.0, 0.0, TrackingGains()
    for k in range(800):
        t = k * DT
        ref = Pose(0.2 * t, 0.0, 0.0)
        v_cmd, w_cmd = tracking_command(pose, ref, 0.2, 0.0, gains)
        v, w = saturate(v_cmd, w_cmd, v, w, LIMITS, DT)
        pose = integrate(pose, v, w, DT)
    ref = Pose(0.2 * 800 * DT, 0.0, 0.0)
    assert math.hypot(pose.x - ref.x, pose.y - ref.y) < 0.02
    assert abs(pose.theta) < 0.02


def test_stop_decelerates_under_the_limits() -> None:
    v, w, steps = 0.4, -0.8, 0
    while True:
        v2, w2, rest = stop_step(v, w, LIMITS, DT)
        assert abs(v2 - v) <= LIMITS.a_max * DT + 1e-12
        v, w, steps = v2, w2, steps + 1
        if rest:
            break
    assert steps == math.ceil(0.8 / (LIMITS.alpha_max * DT) - 1e-9)
