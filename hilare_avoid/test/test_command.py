"""Force → command (§1.7.5 with κ_τ), the braking cap and the rotation-aware safety filter."""

import math

import numpy as np
import pytest

from hilare.models import kinematics
from hilare.models.geometry import Pose2D
from hilare_avoid import command
from hilare_avoid.obstacles import segment_body_distances, segment_contact_candidates

FRONT, BACK, HALF_WIDTH = 0.45, 0.45, 0.375


def test_force_to_command_splits_along_and_across_the_heading() -> None:
    v, w = command.force_to_command((1.0, 0.5), torque=0.2, kappa_v=0.2, kappa_w=1.5, kappa_tau=2.0)
    assert v == pytest.approx(0.2)
    assert w == pytest.approx(1.5 * 0.5 + 2.0 * 0.2)


def test_damping_opposes_the_previous_control_point_velocity() -> None:
    np.testing.assert_allclose(command.damping_force(0.3, 0.5, 0.3, 2.0), [-0.6, -0.3])


def test_free_travel_sees_only_the_swept_band_in_the_direction_of_motion() -> None:
    segments = np.array(
        [
            [2.0, -0.2, 2.0, 0.2],     # ahead, in the band: free 1.55
            [1.0, 0.6, 3.0, 0.6],      # beside, outside the band
            [-3.0, -1.0, -3.0, 1.0],   # behind: 2.55 when backing up
        ]
    )
    points = np.array([[1.5, 0.3]])     # ahead inside the band: 1.05
    fwd = command.free_travel(FRONT, BACK, HALF_WIDTH, segments, points, forward=True)
    bwd = command.free_travel(FRONT, BACK, HALF_WIDTH, segments, points, forward=False)
    assert fwd == pytest.approx(1.05) and bwd == pytest.approx(2.55)
    oblique = np.array([[1.0, -2.0, 3.0, 2.0]])   # crosses the band between x = 1.8125 and 2.1875
    assert command.free_travel(FRONT, BACK, HALF_WIDTH, oblique, np.empty((0, 2)), True) == (
        pytest.approx(1.8125 - FRONT)
    )
    assert math.isinf(command.free_travel(FRONT, BACK, HALF_WIDTH, segments[1:2], points[:0], True))


def test_the_compiled_free_travel_equals_the_vectorised_reference() -> None:
    rng = np.random.default_rng(14)
    finite = 0
    for _ in range(400):
        n, m = (int(x) for x in rng.integers(0, 25, 2))
        segments = rng.uniform(-3.0, 3.0, (n, 4))
        flat = rng.random(n) < 0.2
        segments[flat, 3] = segments[flat, 1]            # parallel to the band: the flat case
        points = rng.uniform(-3.0, 3.0, (m, 2))
        for forward in (True, False):
            got = command.free_travel(FRONT, BACK, HALF_WIDTH, segments, points, forward)
            expected = command.free_travel_reference(FRONT, BACK, HALF_WIDTH, segments, points,
                                                     forward)
            assert got == expected or (math.isinf(got) and math.isinf(expected))
            finite += math.isfinite(got)
    assert 100 < finite < 800        # both outcomes sampled


def test_the_compiled_closing_constraints_are_the_documented_formula(profile) -> None:
    limits = profile.limits
    rng = np.random.default_rng(21)
    contacts = rng.uniform(-0.5, 0.5, (300, 2))
    angle = rng.uniform(-math.pi, math.pi, 300)
    normals = np.column_stack([np.cos(angle), np.sin(angle)])
    gaps = rng.uniform(0.0, 0.8, 300)
    for latency in (0.0, 0.15):
        a_mat, bound = command.closing_constraints(contacts, normals, gaps, limits, 0.05,
                                                   latency=latency)
        a = -normals[:, 0]
        b = normals[:, 0] * contacts[:, 1] - normals[:, 1] * contacts[:, 0]
        decel = 0.5 * (np.abs(a) * limits.a_max + np.abs(b) * limits.alpha_max)
        np.testing.assert_array_equal(a_mat, np.column_stack([a, b]))
        np.testing.assert_array_equal(bound, command.stoppable_speed(decel, gaps - 0.05, latency))
    empty = command.closing_constraints(contacts[:0], normals[:0], gaps[:0], limits, 0.05)
    assert empty[0].shape == (0, 2) and empty[1].shape == (0,)


def test_the_braking_cap_is_the_stoppable_speed_of_the_free_distance() -> None:
    rng = np.random.default_rng(15)
    free = rng.uniform(-0.2, 3.0, 500)
    for latency in (0.0, 0.15):
        expected = command.stoppable_speed(0.3, free - 0.05, latency)
        got = [command.braking_speed_cap(f, 0.3, 0.05, latency) for f in free.tolist()]
        np.testing.assert_allclose(got, expected, rtol=1e-15, atol=0.0)
    assert math.isinf(command.braking_speed_cap(math.inf, 0.3, 0.05, 0.15))


def test_safe_command_keeps_a_feasible_command_and_the_rest_is_always_feasible(profile) -> None:
    limits = profile.limits
    empty = (np.empty((0, 2)), np.empty(0))
    assert command.safe_command(0.3, -0.2, empty, limits) == pytest.approx((0.3, -0.2))
    a = np.array([[1.0, 0.0], [0.0, 1.0]])
    tight = (a, np.zeros(2))                      # v ≤ 0 and ω ≤ 0
    v, w = command.safe_command(0.3, 0.5, tight, limits)
    assert v == pytest.approx(0.0, abs=1e-12) and w == pytest.approx(0.0, abs=1e-12)
    v, w = command.safe_command(-0.3, 0.5, tight, limits)     # only ω had to change
    assert v == pytest.approx(-0.3) and w == pytest.approx(0.0, abs=1e-12)


def test_safe_command_result_meets_every_constraint_inside_the_box(profile) -> None:
    rng = np.random.default_rng(3)
    limits = profile.limits
    for _ in range(200):
        a = rng.normal(size=(6, 2))
        bound = rng.uniform(0.0, 0.3, 6)
        box = (-0.2, 0.3, -0.5, 0.1)
        v, w = command.safe_command(*rng.uniform(-1, 1, 2), (a, bound), limits, box)
        assert box[0] - 1e-12 <= v <= box[1] + 1e-12 and box[2] - 1e-12 <= w <= box[3] + 1e-12
        if box[0] <= 0.0 <= box[1] and box[2] <= 0.0 <= box[3]:
            assert np.all(a @ [v, w] <= bound + 1e-9)   # rest is in the box: a solution exists


def test_the_filter_stops_a_straight_approach_before_the_wall(profile) -> None:
    # full speed at a wall 0.6 m ahead, the command keeps asking for v_max
    limits = profile.limits
    state = kinematics.DiffDriveState(Pose2D(0.0, 0.0, 0.0), limits.v_max, 0.0)
    wall_x = FRONT + 0.6
    dt = 0.05
    for _ in range(200):
        x = state.pose.x
        seg = np.array([[wall_x - x, -2.0, wall_x - x, 2.0]])
        gaps, normals, points = segment_contact_candidates(FRONT, BACK, HALF_WIDTH, seg)
        constraints = command.closing_constraints(points, normals, gaps, limits, d_stop=0.05)
        box = command.reachable_box(state.v, state.w, dt, limits)
        v, w = command.safe_command(limits.v_max, 0.0, constraints, limits, box)
        state = kinematics.step(state, v, w, dt, limits)
    x = wall_x - state.pose.x
    gap, _ = segment_body_distances(FRONT, BACK, HALF_WIDTH, np.array([[x, -2.0, x, 2.0]]))
    assert state.v == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < gap[0] <= 0.06


def test_the_filter_stops_the_rear_swinging_into_an_obstacle(profile) -> None:
    # a post just right of the rear-right corner: turning left (ω > 0) swings the rear into it
    limits = profile.limits
    post = np.array([[-0.40, -0.42, -0.40, -0.60]])
    gaps, normals, points = segment_contact_candidates(FRONT, BACK, HALF_WIDTH, post)
    constraints = command.closing_constraints(points, normals, gaps, limits, d_stop=0.05)
    _, w = command.safe_command(0.0, limits.w_max, constraints, limits)
    assert w == pytest.approx(0.0, abs=1e-12)
    _, w = command.safe_command(0.0, -limits.w_max, constraints, limits)   # away: allowed
    assert w == pytest.approx(-limits.w_max)


def test_reachable_box_is_one_period_of_saturation(profile) -> None:
    limits = profile.limits
    assert command.reachable_box(0.39, -0.79, 0.05, limits) == pytest.approx(
        (0.375, 0.4, -0.8, -0.76)
    )


def test_a_speed_beyond_its_limit_saturates_to_the_limit_and_the_filter_still_answers(
    profile,
) -> None:
    limits = profile.limits
    for v_prev, w_prev in [(0.6, 0.0), (-0.6, 1.2), (0.2, -1.5)]:
        box = command.reachable_box(v_prev, w_prev, 0.05, limits)
        assert box[0] <= box[1] and box[2] <= box[3]
        for v_cmd, w_cmd in [(-1.0, -1.0), (0.0, 0.0), (1.0, 1.0)]:
            v, w = kinematics.saturate(v_prev, w_prev, v_cmd, w_cmd, 0.05, limits)
            assert box[0] <= v <= box[1] and box[2] <= w <= box[3]
        # a constraint that the box cannot meet: the box point with the least violation
        blocking = (np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-0.5, -0.5]))
        v, w = command.safe_command(0.3, 0.0, blocking, limits, box)
        assert box[0] <= v <= box[1] and box[2] <= w <= box[3]
