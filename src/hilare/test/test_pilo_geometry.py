"""Pilo geometry: primitives, trajectories, continuity (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D, wrap_angle
from hilare.models.kinematics import arc_pose
from hilare.pilo.core import (
    Anticlothoid,
    Arc,
    Clothoid,
    Line,
    Trajectory,
    Turn,
)


def brute_force_clothoid(length: float, k0: float, k1: float, steps: int = 400_000
                         ) -> tuple[float, float, float]:
    """End pose by fine midpoint (Euler on the mid-step heading) integration of θ'(u) = κ(u)."""
    h = length / steps
    mid = (np.arange(steps) + 0.5) * h
    theta_mid = k0 * mid + 0.5 * (k1 - k0) / length * mid**2
    return (float(np.sum(np.cos(theta_mid)) * h), float(np.sum(np.sin(theta_mid)) * h),
            k0 * length + 0.5 * (k1 - k0) * length)


def fresnel_series(z: float, terms: int = 40) -> tuple[float, float]:
    """Normalised Fresnel integrals C(z) = ∫₀ᶻ cos(πt²/2) dt and S(z) by their power series."""
    c = s = 0.0
    for n in range(terms):
        c += (-1) ** n * (math.pi / 2) ** (2 * n) * z ** (4 * n + 1) / (
            math.factorial(2 * n) * (4 * n + 1))
        s += (-1) ** n * (math.pi / 2) ** (2 * n + 1) * z ** (4 * n + 3) / (
            math.factorial(2 * n + 1) * (4 * n + 3))
    return c, s


def assert_pose(actual: Pose2D, expected: Pose2D, tol: float = 1e-9) -> None:
    assert actual.x == pytest.approx(expected.x, abs=tol)
    assert actual.y == pytest.approx(expected.y, abs=tol)
    assert abs(wrap_angle(actual.theta - expected.theta)) < tol


# --- primitives ------------------------------------------------------------------------------
def test_line_end_pose_is_exact_forward_and_reverse() -> None:
    start = Pose2D(1.0, -2.0, 0.7)
    forward = Trajectory(start, [Line(3.0)])
    backward = Trajectory(start, [Line(3.0, reverse=True)])
    assert_pose(forward.end_pose, Pose2D(1.0 + 3 * math.cos(0.7), -2.0 + 3 * math.sin(0.7), 0.7))
    assert_pose(backward.end_pose, Pose2D(1.0 - 3 * math.cos(0.7), -2.0 - 3 * math.sin(0.7), 0.7))
    assert forward.length == backward.length == 3.0


@pytest.mark.parametrize("radius,angle", [(1.0, math.pi / 2), (0.4, -2.5), (5.0, 0.1),
                                          (2.0, 2 * math.pi)])
@pytest.mark.parametrize("reverse", [False, True])
def test_arc_end_pose_matches_the_constant_speed_arc(radius: float, angle: float,
                                                     reverse: bool) -> None:
    start = Pose2D(0.5, 0.2, -1.0)
    traj = Trajectory(start, [Arc(radius, angle, reverse=reverse)])
    kappa = math.copysign(1.0 / radius, angle)
    length = radius * abs(angle)
    # ω = κ|v| whichever the direction (the primitives' convention)
    expected = arc_pose(start, -1.0 if reverse else 1.0, kappa, length)
    assert traj.length == pytest.approx(length)
    assert_pose(traj.end_pose, expected)
    for s in np.linspace(0.0, length, 7):
        assert_pose(traj.pose_at(s), arc_pose(start, -1.0 if reverse else 1.0, kappa, s))
        assert traj.curvature_at(s) == pytest.approx(kappa)


@pytest.mark.parametrize("length,k0,k1", [(1.0, 0.0, 0.5), (2.0, 0.0, 2.0), (3.0, -1.5, 2.5),
                                          (0.3, 4.0, 0.0), (10.0, 0.0, 3.0)])
def test_clothoid_matches_brute_force_integration(length: float, k0: float, k1: float) -> None:
    traj = Trajectory(Pose2D(), [Clothoid(length, k0, k1)])
    x, y, theta = brute_force_clothoid(length, k0, k1)
    end = traj.end_pose
    assert math.hypot(end.x - x, end.y - y) < 1e-6
    assert abs(wrap_angle(end.theta - theta)) < 1e-12


@pytest.mark.parametrize("length,kappa", [(1.0, 0.5), (2.0, 1.0), (4.0, 2.0)])
def test_clothoid_from_zero_ends_at_half_the_turn_and_on_the_fresnel_integral(
        length: float, kappa: float) -> None:
    traj = Trajectory(Pose2D(), [Clothoid(length, 0.0, kappa)])
    end = traj.end_pose
    assert end.theta == pytest.approx(wrap_angle(kappa * length / 2), abs=1e-12)
    # θ(u) = a u² with a = κ/(2L): x(L) = √(π/(2a))·C(L√(2a/π)), y likewise with S
    a = kappa / (2 * length)
    scale = math.sqrt(math.pi / (2 * a))
    c, s = fresnel_series(length / scale)
    assert end.x == pytest.approx(scale * c, abs=1e-9)
    assert end.y == pytest.approx(scale * s, abs=1e-9)
    for u in (0.1 * length, 0.5 * length, 0.93 * length):
        c, s = fresnel_series(u / scale)
        pose = traj.pose_at(u)
        assert (pose.x, pose.y) == pytest.approx((scale * c, scale * s), abs=1e-9)
        assert traj.curvature_at(u) == pytest.approx(kappa * u / length)


def test_reverse_clothoid_mirrors_the_position_and_keeps_the_heading_change() -> None:
    forward = Trajectory(Pose2D(), [Clothoid(1.5, 0.2, 1.2)]).end_pose
    backward = Trajectory(Pose2D(), [Clothoid(1.5, 0.2, 1.2, reverse=True)]).end_pose
    assert (backward.x, backward.y) == pytest.approx((-forward.x, -forward.y), abs=1e-12)
    assert backward.theta == pytest.approx(forward.theta)


def test_anticlothoid_is_a_clothoid_whose_curvature_decreases() -> None:
    exit_spiral = Anticlothoid(0.8, -2.0)
    assert isinstance(exit_spiral, Clothoid)
    assert exit_spiral.is_anticlothoid
    assert exit_spiral.curvature_end == 0.0
    assert not Clothoid(0.8, 0.0, -2.0).is_anticlothoid
    # entry spiral then exit spiral of the same length: the turn is symmetric
    traj = Trajectory(Pose2D(), [Clothoid(0.8, 0.0, -2.0), exit_spiral])
    assert traj.end_pose.theta == pytest.approx(-1.6)
    assert traj.is_curvature_continuous


def test_turn_rotates_on_the_spot_and_pose_at_is_right_continuous() -> None:
    traj = Trajectory(Pose2D(1.0, 1.0, 0.0), [Line(2.0), Turn(math.pi / 2), Line(1.0)])
    assert traj.length == 3.0
    assert_pose(traj.end_pose, Pose2D(3.0, 2.0, math.pi / 2))
    assert_pose(traj.pose_at(2.0), Pose2D(3.0, 1.0, math.pi / 2))  # the turn is done at s = 2
    assert_pose(traj.pose_at(2.0 - 1e-9), Pose2D(3.0 - 1e-9, 1.0, 0.0), tol=1e-8)


def test_poses_at_vectorised_equals_pose_at() -> None:
    traj = Trajectory(Pose2D(0, 0, 0.3), [Line(1.0), Clothoid(1.0, 0.0, 1.0), Arc(1.0, 0.5),
                                          Anticlothoid(1.0, 1.0), Line(0.5, reverse=True)])
    s = np.linspace(0.0, traj.length, 41)
    batch = traj.poses_at(s)
    for si, row in zip(s, batch, strict=True):
        single = traj.pose_at(float(si))
        assert row == pytest.approx([single.x, single.y, single.theta], abs=1e-12)


# --- continuity ------------------------------------------------------------------------------
def test_position_and_heading_are_continuous_across_pieces() -> None:
    rng = np.random.default_rng(7)
    pieces = [Line(1.2), Arc(0.7, 1.1), Clothoid(0.9, 1 / 0.7, -0.5), Line(0.4, reverse=True),
              Clothoid(1.1, 0.3, 2.0, reverse=True), Arc(2.0, -0.8), Anticlothoid(0.5, 0.9)]
    traj = Trajectory(Pose2D(-1.0, 2.0, 2.0), pieces)
    eps = 1e-7
    for index in range(1, len(pieces)):
        s0 = float(traj.piece_distances[index])
        before, after = traj.pose_at(s0 - eps), traj.pose_at(s0 + eps)
        assert math.hypot(after.x - before.x, after.y - before.y) < 3 * eps
        assert abs(wrap_angle(after.theta - before.theta)) < 1e-5
        # the end of the previous piece is the start of this one
        previous_end = traj.piece_poses(index - 1, [pieces[index - 1].length])[0]
        assert previous_end[:2] == pytest.approx(
            [traj.piece_starts[index].x, traj.piece_starts[index].y], abs=1e-12)
    s = np.sort(rng.uniform(0.0, traj.length, 2000))
    steps = np.hypot(*np.diff(traj.poses_at(s)[:, :2], axis=0).T)
    assert np.all(steps <= np.diff(s) + 1e-9)  # never faster than the travelled distance


def test_curvature_jumps_are_reported_where_the_robot_keeps_moving() -> None:
    traj = Trajectory(Pose2D(), [Line(1.0), Arc(0.5, 1.0), Clothoid(1.0, 2.0, 0.0), Line(1.0),
                                 Arc(1.0, 0.5, reverse=True), Turn(1.0), Arc(1.0, 0.5)])
    jumps = traj.curvature_jumps()
    assert [(j.index, j.before, j.after) for j in jumps] == [(1, 0.0, 2.0)]
    assert jumps[0].s == pytest.approx(1.0)
    assert jumps[0].size == pytest.approx(2.0)
    assert not traj.is_curvature_continuous
    # the reverse arc starts and ends with a cusp (a stop), the last arc follows a turn too:
    # none of those junctions is a jump
    assert traj.cusps() == [pytest.approx(3.5), pytest.approx(4.0)]
    assert not traj.moving_junction(4)
    assert not traj.moving_junction(6)


# --- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("make,match", [
    (lambda: Line(0.0), "Line: length must be > 0"),
    (lambda: Line(-1.0), "Line: length must be > 0"),
    (lambda: Line(math.nan), "Line: length must be finite"),
    (lambda: Line("2"), "Line: length must be a number"),
    (lambda: Line(1.0, reverse="yes"), "Line: reverse must be true or false"),
    (lambda: Arc(0.0, 1.0), "Arc: radius must be > 0"),
    (lambda: Arc(-1.0, 1.0), "Arc: radius must be > 0"),
    (lambda: Arc(1.0, 0.0), "Arc: angle must not be 0"),
    (lambda: Arc(1.0, math.inf), "Arc: angle must be finite"),
    (lambda: Clothoid(0.0, 0.0, 1.0), "Clothoid: length must be > 0"),
    (lambda: Clothoid(1.0, math.nan, 1.0), "Clothoid: curvature_start must be finite"),
    (lambda: Clothoid(1.0, 0.5, 0.5), "use a Line or an Arc"),
    (lambda: Anticlothoid(1.0, 0.5, 1.0), "Anticlothoid: |curvature| must decrease"),
    (lambda: Anticlothoid(1.0, 0.5, -0.2), "Anticlothoid: |curvature| must decrease"),
    (lambda: Turn(0.0), "Turn: angle must not be 0"),
    (lambda: Turn(math.nan), "Turn: angle must be finite"),
    (lambda: Trajectory(Pose2D(), []), "at least one piece"),
    (lambda: Trajectory(Pose2D(), [Line(1.0), "arc"]), "piece 1 is a str"),
    (lambda: Trajectory(Pose2D(math.nan, 0.0, 0.0), [Line(1.0)]), "finite Pose2D"),
])
def test_bad_primitives_and_trajectories_are_refused(make: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make()  # type: ignore[operator]


def test_distances_outside_the_trajectory_are_refused() -> None:
    traj = Trajectory(Pose2D(), [Line(2.0)])
    with pytest.raises(ValueError, match=r"s must be in \[0, 2\] m"):
        traj.pose_at(2.5)
    with pytest.raises(ValueError, match="s must be in"):
        traj.poses_at([-0.1, 1.0])
    with pytest.raises(ValueError, match="s must be finite"):
        traj.curvature_at(math.nan)
    with pytest.raises(ValueError, match="piece 0 is a Turn"):
        Trajectory(Pose2D(), [Turn(1.0), Line(1.0)]).piece_poses(0, [0.0])
