"""Pilo speed profile and set-points f(t) under Hilare2's limits (no ROS)."""

from __future__ import annotations

import math
from dataclasses import astuple

import numpy as np
import pytest

from hilare.models.geometry import Pose2D, wrap_angle
from hilare.models.kinematics import DiffDriveState, KinematicLimits, step
from hilare.models.robot import load_profile
from hilare.pilo.core import (
    Anticlothoid,
    Arc,
    Clothoid,
    Line,
    SetPointArrays,
    TimedTrajectory,
    Trajectory,
    Turn,
    parameterise,
    trajectory_from_poses,
)

LIMITS = KinematicLimits(v_max=0.4, w_max=0.8, a_max=0.3, alpha_max=0.6)
DT = 0.05
P1 = np.array([(0.0, 0.0), (6.0, 0.0), (9.0, 3.0), (13.0, 3.0)])

MIXED = Trajectory(Pose2D(1.0, -1.0, 0.4), [
    Line(2.6), Clothoid(0.8, 0.0, 2.0), Arc(0.5, 1.2), Anticlothoid(0.8, 2.0),
    Line(1.5, reverse=True), Arc(0.8, -0.7, reverse=True), Turn(-2.0),
    Clothoid(2.0, 0.0, -3.0), Line(0.3), Arc(1.5, 0.6),
])
"""Forward and reverse runs, a turn on the spot, a steep clothoid, curvature jumps."""


def trapezoid_duration(distance: float, speed: float, accel: float) -> float:
    """Rest-to-rest time over ``distance`` with |v| ≤ speed and |a| ≤ accel."""
    if distance >= speed**2 / accel:
        return distance / speed + speed / accel
    return 2.0 * math.sqrt(distance / accel)


def check_limits(samples: SetPointArrays, limits: KinematicLimits) -> None:
    """The analytic fields and the finite differences of the sampled speeds within limits."""
    assert np.max(np.abs(samples.v)) <= limits.v_max * (1 + 1e-9)
    assert np.max(np.abs(samples.w)) <= limits.w_max * (1 + 1e-9)
    assert np.max(np.abs(samples.a)) <= limits.a_max * 1.01
    assert np.max(np.abs(samples.alpha)) <= limits.alpha_max * 1.01
    dt = np.diff(samples.t)
    assert np.max(np.abs(np.diff(samples.v)) / dt) <= limits.a_max * 1.01


def speed_at_distance(timed: TimedTrajectory, s: float) -> float:
    """|v| where the travelled distance reaches ``s``: bisection on t (s(t) is monotone)."""
    lo, hi = 0.0, timed.duration
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if timed.setpoint_at(mid).s < s else (lo, mid)
    return abs(timed.setpoint_at(hi).v)


@pytest.mark.parametrize("name", ["p1", "mixed", "p1_plain_arcs"])
def test_limits_hold_along_the_whole_sampled_trajectory(name: str) -> None:
    traj = {"p1": trajectory_from_poses(P1), "mixed": MIXED,
            "p1_plain_arcs": trajectory_from_poses(P1, use_clothoids=False)}[name]
    timed = parameterise(traj, LIMITS, dt=DT)
    samples = timed.sample(0.005)
    check_limits(samples, LIMITS)
    assert samples.v[0] == samples.w[0] == 0.0
    assert samples.v[-1] == samples.w[-1] == 0.0
    assert samples.last[-1] and not np.any(samples.last[:-1])
    assert np.all(np.diff(samples.s) >= -1e-12)
    assert samples.s[-1] == pytest.approx(traj.length)
    if traj.is_curvature_continuous:
        # no jump: ω's finite differences are bounded by α_max too
        assert np.max(np.abs(np.diff(samples.w)) / np.diff(samples.t)) <= LIMITS.alpha_max * 1.01


def test_curvature_jumps_are_passed_slowly_enough_for_one_period() -> None:
    traj = trajectory_from_poses(P1, use_clothoids=False)
    timed = parameterise(traj, LIMITS, dt=DT)
    jumps = traj.curvature_jumps()
    assert len(jumps) == 4
    for jump in jumps:
        speed = speed_at_distance(timed, jump.s)
        assert 0.0 < speed * jump.size <= LIMITS.alpha_max * DT * (1 + 1e-3)


def test_the_robot_stops_at_cusps_and_around_turns() -> None:
    timed = parameterise(MIXED, LIMITS, dt=DT)
    samples = timed.sample(0.002)
    cusps = MIXED.cusps()
    assert len(cusps) == 2
    stop_times = np.array(timed.stop_times)
    for s in cusps:
        k = int(np.searchsorted(samples.s, s))
        # |v| ≤ a_max·|t − t_stop|: the robot brakes to rest, it does not flip its speed
        t_stop = stop_times[np.argmin(np.abs(stop_times - samples.t[k]))]
        near = np.abs(samples.t - t_stop) < 0.2
        assert np.all(np.abs(samples.v[near]) <= LIMITS.a_max * np.abs(samples.t[near] - t_stop)
                      + 1e-9)
        point = timed.setpoint_at(float(t_stop))
        assert point.v == 0.0 and point.s == pytest.approx(s)
    forward, backward = samples.v > 1e-9, samples.v < -1e-9
    assert forward.any() and backward.any()
    # the reverse pieces (between the two cusps) are driven backwards, the rest forwards
    assert np.all((samples.s[backward] >= cusps[0]) & (samples.s[backward] <= cusps[1]))
    assert not np.any((samples.s[forward] > cusps[0]) & (samples.s[forward] < cusps[1]))
    turning = (samples.v == 0.0) & (np.abs(samples.w) > 0.0)
    assert turning.any()
    assert np.max(np.abs(samples.w[turning])) == pytest.approx(LIMITS.w_max)


@pytest.mark.parametrize("name", ["p1", "mixed"])
def test_integrating_the_set_point_speeds_reproduces_the_poses(name: str) -> None:
    traj = trajectory_from_poses(P1) if name == "p1" else MIXED
    timed = parameterise(traj, LIMITS, dt=DT)
    samples = timed.sample(DT)
    state = DiffDriveState(Pose2D(samples.x[0], samples.y[0], samples.theta[0]))
    worst = 0.0
    for k in range(len(samples) - 1):
        dt = samples.t[k + 1] - samples.t[k]
        # the period's mean speeds, through Loco's model (saturating: a limit breach would show)
        v = 0.5 * (samples.v[k] + samples.v[k + 1])
        w = 0.5 * (samples.w[k] + samples.w[k + 1])
        state = step(state, v, w, dt, LIMITS)
        worst = max(worst, math.hypot(state.pose.x - samples.x[k + 1],
                                      state.pose.y - samples.y[k + 1]))
        assert abs(wrap_angle(state.pose.theta - samples.theta[k + 1])) < 5e-3
    assert traj.length >= 10.0
    assert worst < 3e-3


@pytest.mark.parametrize("length", [10.0, 2.0, 0.3])
def test_straight_line_duration_is_the_analytic_trapezoid(length: float) -> None:
    timed = parameterise(Trajectory(Pose2D(), [Line(length)]), LIMITS)
    expected = trapezoid_duration(length, LIMITS.v_max, LIMITS.a_max)
    assert timed.duration == pytest.approx(expected, rel=0.01)
    assert timed.duration >= expected * (1 - 1e-9)  # never faster than the limits allow


@pytest.mark.parametrize("angle", [math.pi, -0.5])
def test_turn_on_the_spot_gets_its_own_angular_trapezoid(angle: float) -> None:
    timed = parameterise(Trajectory(Pose2D(2.0, 1.0, 0.0), [Turn(angle)]), LIMITS)
    assert timed.duration == pytest.approx(
        trapezoid_duration(abs(angle), LIMITS.w_max, LIMITS.alpha_max), rel=1e-9)
    samples = timed.sample(0.01)
    assert np.all(samples.v == 0.0) and np.all(samples.x == 2.0) and np.all(samples.y == 1.0)
    assert np.max(np.abs(np.diff(samples.w)) / np.diff(samples.t)) <= LIMITS.alpha_max * 1.001
    assert samples.theta[-1] == pytest.approx(wrap_angle(angle))
    assert np.all(np.sign(samples.w[1:-1]) == math.copysign(1.0, angle))


def test_the_profile_uses_the_limits_it_has() -> None:
    """Not only safe but fast: each active limit is reached where it binds."""
    p1 = parameterise(trajectory_from_poses(P1), LIMITS).sample(0.01)
    assert np.max(p1.v) == pytest.approx(LIMITS.v_max)
    tight_arc = parameterise(Trajectory(Pose2D(), [Arc(0.3, 6.0)]), LIMITS).sample(0.01)
    assert np.max(np.abs(tight_arc.w)) == pytest.approx(LIMITS.w_max, rel=1e-3)
    assert np.max(tight_arc.v) == pytest.approx(LIMITS.w_max * 0.3, rel=1e-3)
    # on a tight arc α = κ·a binds before a_max: a ≤ α_max·R = 0.18 m/s²
    assert np.max(np.abs(tight_arc.a)) == pytest.approx(LIMITS.alpha_max * 0.3, rel=1e-6)
    # a steep clothoid at constant speed needs κ'·v² ≤ α_max
    steep = Trajectory(Pose2D(), [Line(3.0), Clothoid(1.0, 0.0, 8.0), Turn(1.0)])
    samples = parameterise(steep, LIMITS).sample(0.01)
    on_spiral = (samples.s > 3.05) & (samples.s < 3.2)
    assert np.max(samples.v[on_spiral]) <= math.sqrt(LIMITS.alpha_max / 8.0) + 1e-9
    assert np.max(np.abs(samples.alpha)) == pytest.approx(LIMITS.alpha_max, rel=1e-3)


def test_a_lower_v_max_is_obeyed_and_a_robot_profile_gives_the_limits() -> None:
    traj = trajectory_from_poses(P1)
    slow = parameterise(traj, LIMITS, v_max=0.3)
    assert slow.limits.v_max == 0.3
    assert np.max(np.abs(slow.sample(0.02).v)) == pytest.approx(0.3)
    profile = load_profile("hilare2")
    from_profile = parameterise(traj, profile)
    assert from_profile.limits == profile.limits
    assert from_profile.duration < slow.duration


def test_setpoint_at_matches_the_sampled_stream() -> None:
    timed = parameterise(MIXED, LIMITS, dt=DT)
    points = timed.setpoints()
    assert points[1].t == pytest.approx(DT)
    assert points[-1].t == pytest.approx(timed.duration) and points[-1].last
    assert all(not p.last for p in points[:-1])
    assert points[-1].pose == MIXED.end_pose
    for point in points[::37]:
        again = timed.setpoint_at(point.t)
        assert again.last == point.last
        assert astuple(again) == pytest.approx(astuple(point), abs=1e-12)
    after_end = timed.setpoint_at(timed.duration + 5.0)
    assert after_end.last and after_end.v == 0.0 and after_end.w == 0.0
    assert after_end.pose == MIXED.end_pose
    first = timed.setpoint_at(0.0)
    assert (first.x, first.y, first.theta) == pytest.approx((1.0, -1.0, 0.4))


def test_bad_arguments_are_refused() -> None:
    traj = trajectory_from_poses(P1)
    timed = parameterise(traj, LIMITS)
    with pytest.raises(ValueError, match="times must be finite and >= 0"):
        timed.setpoint_at(-0.1)
    with pytest.raises(ValueError, match="times must be finite and >= 0"):
        timed.setpoint_at(math.nan)
    with pytest.raises(ValueError, match="dt must be a finite number > 0"):
        timed.setpoints(0.0)
    with pytest.raises(ValueError, match="dt must be a finite number > 0"):
        parameterise(traj, LIMITS, dt=-1.0)
    with pytest.raises(ValueError, match=r"v_max 0\.5 exceeds the limit 0\.4"):
        parameterise(traj, LIMITS, v_max=0.5)
    with pytest.raises(ValueError, match="v_max must be finite and > 0"):
        parameterise(traj, LIMITS, v_max=0.0)
    with pytest.raises(ValueError, match=r"limits\.w_max must be finite"):
        parameterise(traj, KinematicLimits(0.4, math.inf, 0.3, 0.6))
    with pytest.raises(ValueError, match="expected a Trajectory"):
        parameterise(P1, LIMITS)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="grid_step must be finite"):
        parameterise(traj, LIMITS, grid_step=0.0)


def random_trajectory(rng: np.random.Generator) -> Trajectory:
    """Chains of every primitive, with direction changes and curvature jumps (seeded)."""
    pieces: list[Line | Arc | Clothoid | Turn] = []
    reverse = False
    while len(pieces) < 6:
        if rng.random() < 0.15:
            reverse = not reverse
        kind = int(rng.integers(0, 4))
        if kind == 0:
            pieces.append(Line(float(rng.uniform(0.05, 3.0)), reverse=reverse))
        elif kind == 1:
            pieces.append(Arc(float(rng.uniform(0.1, 3.0)), float(rng.uniform(-2.0, 2.0)),
                              reverse=reverse))
        elif kind == 2:
            k0, k1 = rng.uniform(-5.0, 5.0, 2)
            pieces.append(Clothoid(float(rng.uniform(0.02, 2.0)), float(k0), float(k1),
                                   reverse=reverse))
        else:
            pieces.append(Turn(float(rng.uniform(-3.0, 3.0))))
    return Trajectory(Pose2D(), pieces)


def test_limits_hold_on_random_chains_of_primitives() -> None:
    rng = np.random.default_rng(20240611)
    for _ in range(40):
        traj = random_trajectory(rng)
        timed = parameterise(traj, LIMITS, dt=DT)
        samples = timed.sample(0.01)
        check_limits(samples, LIMITS)
        assert samples.v[-1] == 0.0 and samples.last[-1]
        assert (samples.x[-1], samples.y[-1]) == (traj.end_pose.x, traj.end_pose.y)
        for jump in traj.curvature_jumps():
            assert speed_at_distance(timed, jump.s) * jump.size <= LIMITS.alpha_max * DT * 1.001
