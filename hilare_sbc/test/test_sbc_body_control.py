"""Body distances, sectors, the force-to-speed law and the local-minimum monitor."""

import math

import numpy as np
import pytest

from hilare.models.kinematics import KinematicLimits
from hilare_sbc.body import (
    RobotModel,
    clip_segments_to_sector,
    in_sector,
    points_to_body,
    segments_to_body,
    wrap_half_pi,
)
from hilare_sbc.control import (
    ForceIntegrator,
    LocalMinimumMonitor,
    LocalMinimumParams,
    RotationCounter,
    braking_speed,
)
from hilare_sbc.tunables import WallFollowGains
from hilare_sbc.wall_follow import gains_summary

SQUARE = np.array([[0.3, 0.3], [-0.3, 0.3], [-0.3, -0.3], [0.3, -0.3]])
LIMITS = KinematicLimits(0.4, 0.6, 0.3, 0.8)


def robot() -> RobotModel:
    return RobotModel(SQUARE, LIMITS, 0.3)


def test_robot_model_refuses_a_control_point_on_the_axle_and_a_bad_footprint() -> None:
    with pytest.raises(ValueError, match="control_point"):
        RobotModel(SQUARE, LIMITS, 0.0)
    with pytest.raises(ValueError, match="origin"):
        RobotModel(SQUARE + 1.0, LIMITS, 0.3)
    with pytest.raises(ValueError, match="footprint"):
        RobotModel(np.zeros((2, 2)), LIMITS, 0.3)
    model = robot()
    assert model.half_width(-1.0) == pytest.approx(0.3)
    assert model.half_length(1.0) == pytest.approx(0.3)


def test_points_to_body_measures_from_the_footprint() -> None:
    pts = np.array([[1.0, 0.0], [0.0, -0.5], [0.1, 0.1], [0.5, 0.5]])
    d, body = points_to_body(pts, SQUARE)
    assert d[0] == pytest.approx(0.7)
    assert body[0] == pytest.approx([0.3, 0.0])
    assert d[1] == pytest.approx(0.2)
    assert d[2] == 0.0  # inside the body
    assert d[3] == pytest.approx(math.hypot(0.2, 0.2))


def test_segments_to_body_finds_the_closest_pair_and_contact() -> None:
    segs = np.array([
        [[1.0, -2.0], [1.0, 2.0]],  # wall ahead: 0.7 from the front face
        [[0.5, 0.6], [2.0, 2.0]],  # beyond the corner (0.3, 0.3)
        [[-1.0, 0.0], [1.0, 0.0]],  # through the body
    ])
    d, obstacle, body = segments_to_body(segs, SQUARE)
    assert d[0] == pytest.approx(0.7)
    assert obstacle[0][0] == pytest.approx(1.0)
    assert body[0][0] == pytest.approx(0.3)
    assert d[1] == pytest.approx(math.hypot(0.2, 0.3))
    assert body[1] == pytest.approx([0.3, 0.3])
    assert d[2] == 0.0


def test_sector_tests_and_clipping() -> None:
    pts = np.array([[1.0, 0.0], [1.0, 1.0], [-1.0, 0.0]])
    assert in_sector(pts, 0.0, math.radians(30)).tolist() == [True, False, False]
    assert in_sector(pts, math.pi, math.radians(30)).tolist() == [False, False, True]
    segs = np.array([[[2.0, -5.0], [2.0, 5.0]], [[-2.0, -1.0], [-2.0, 1.0]]])
    clipped, ok = clip_segments_to_sector(segs, 0.0, math.radians(45))
    assert ok.tolist() == [True, False]
    assert sorted(clipped[0, :, 1]) == pytest.approx([-2.0, 2.0])
    with pytest.raises(ValueError, match="half_angle"):
        clip_segments_to_sector(segs, 0.0, 2.0)


def test_wrap_half_pi_folds_line_angles() -> None:
    assert wrap_half_pi(math.pi - 0.1) == pytest.approx(-0.1)
    assert wrap_half_pi(0.2) == pytest.approx(0.2)
    assert -math.pi / 2 <= wrap_half_pi(3 * math.pi / 2 + 0.3) < math.pi / 2


def test_force_integrator_reaches_the_cruise_speed_of_a_damped_constant_force() -> None:
    integrator = ForceIntegrator(robot())
    drive, damping, dt = 0.45, 1.5, 0.05
    accelerations = []
    for _ in range(400):
        v_before = integrator.v
        integrator.step(np.array([drive - damping * integrator.v, 0.0]), 0.0, dt)
        accelerations.append((integrator.v - v_before) / dt)
    assert integrator.v == pytest.approx(drive / damping, rel=1e-3)  # Annex C.2: F/k_v
    assert max(accelerations) <= LIMITS.a_max + 1e-9  # §1.7.5 saturation
    assert integrator.w == 0.0


def test_lateral_force_turns_toward_it_through_the_control_point() -> None:
    integrator = ForceIntegrator(robot())
    integrator.step(np.array([0.0, 0.03]), 0.0, 0.05)
    # ω̇ = F_y / l_c: a leftward force turns left (CCW)
    assert integrator.w == pytest.approx(0.05 * 0.03 / 0.3)
    integrator.reset()
    integrator.step(np.array([0.0, 0.0]), -0.2, 0.05)
    assert integrator.w == pytest.approx(-0.01)
    integrator.reset(0.2, 0.1)
    integrator.step(np.array([1.0, 1.0]), 0.0, 0.05, lock_v=True)
    assert integrator.v == pytest.approx(0.2 - LIMITS.a_max * 0.05)


def test_braking_speed_stops_within_the_remaining_length() -> None:
    assert braking_speed(0.0, 0.4, 0.3, 0.05) == 0.0
    assert braking_speed(-2.0, 0.4, 0.3, 0.05) == -0.4
    assert braking_speed(0.1, 0.4, 0.3, 0.05) == pytest.approx(math.sqrt(2 * 0.3 * 0.1))
    assert braking_speed(0.001, 0.4, 0.3, 0.05) == pytest.approx(0.02)


def test_rotation_counter_unwraps() -> None:
    counter = RotationCounter(3.0)
    for theta in (3.1, -3.1, -2.9):
        counter.update(theta)
    assert counter.total == pytest.approx(2 * math.pi - 5.9)


def test_local_minimum_monitor_needs_a_full_window_of_no_progress() -> None:
    monitor = LocalMinimumMonitor(LocalMinimumParams(window=1.0, min_travel=0.05,
                                                     min_rotation=0.05))
    monitor.reset(0.0)
    t = 0.0
    fired_moving = False
    for _ in range(40):
        t += 0.05
        fired_moving |= monitor.update(0.2, 0.0, 0.05, t)
    assert not fired_moving
    fired_at = None
    for _ in range(40):
        t += 0.05
        if monitor.update(0.0, 0.0, 0.05, t) and fired_at is None:
            fired_at = t
    assert fired_at is not None
    assert fired_at - 2.0 >= 0.7  # the moving part of the window had to slide out first
    with pytest.raises(ValueError, match="window"):
        LocalMinimumParams(window=0.0)


def test_default_wall_follow_tuning_is_stable_and_keeps_the_wall_visible() -> None:
    numbers = gains_summary(WallFollowGains(), control_point=0.3)
    assert numbers["routh_margin"] > 0.0  # DERIVATIONS.md §5: (b + k_y) c > v k_y / l_c
    assert numbers["approach_angle"] < WallFollowGains().max_approach_angle
    unstable = gains_summary(WallFollowGains(k_ydot=0.01, k_thetadot=0.01, k_alpha=0.01,
                                             k_y=50.0), control_point=0.3)
    assert unstable["routh_margin"] < 0.0
