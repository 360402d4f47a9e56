"""RtCam cycle: T11 stability (Annex C.1), status handling, inputs, clearance classes."""

import math
from dataclasses import replace

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare_avoid.obstacles import ObstacleSet
from hilare_avoid.oracle import run_rtcam
from hilare_avoid.rtcam import GOAL, LOCAL_MINIMUM, RUNNING, RtCam

NO_WALLS = np.empty((0, 4))


def control_point_distances(path: np.ndarray, lc: float) -> np.ndarray:
    q = path[:, :2] + lc * np.column_stack((np.cos(path[:, 2]), np.sin(path[:, 2])))
    return np.hypot(q[:, 0], q[:, 1])


def random_starts(n: int = 20) -> list[Pose2D]:
    rng = np.random.default_rng(11)
    return [Pose2D(*rng.uniform(-4.0, 4.0, 2), rng.uniform(-math.pi, math.pi)) for _ in range(n)]


def test_T11_control_point_converges_monotonically_with_lc_positive(profile, params) -> None:
    for start in random_starts():
        result = run_rtcam(NO_WALLS, profile, params, start, (0.0, 0.0), t_max=60.0)
        d = control_point_distances(result.path, params.control_point)
        assert result.status == GOAL and result.time < 60.0
        assert d[-1] < 0.05
        # L = ½|q − q_g|² decreases strictly at every cycle, saturation included
        assert np.all(np.diff(d) < 0.0)


def test_T11_lc_zero_has_no_guarantee_and_this_is_what_it_does(profile, params) -> None:
    """l_c = 0: det B(0) = 0, only the weak Lyapunov property (Annex C.1). Recorded here for the
    same 20 starts, noise-free: every run still reaches the goal (turning toward it changes the
    state), but the distance is no longer strictly decreasing: it rises by micrometres in some
    cycles while the robot turns with the acceleration limits. Observed, not promised."""
    rises = []
    for start in random_starts():
        result = run_rtcam(NO_WALLS, profile, replace(params, control_point=0.0), start,
                           (0.0, 0.0), t_max=60.0)
        assert result.status == GOAL
        rises.append(float(np.diff(control_point_distances(result.path, 0.0)).max()))
    assert max(rises) > 0.0          # the strict decrease of l_c > 0 is lost...
    assert max(rises) < 1e-4         # ...by tiny amounts only


def test_goal_is_terminal_and_brakes(profile, params) -> None:
    core = RtCam(params, profile)
    out = core.step(Pose2D(-0.3, 0.0, 0.0), 0.2, 0.1, ObstacleSet.empty(), (0.0, 0.0), 0.05, 0.05)
    assert out.status == GOAL
    assert out.v == pytest.approx(0.2 - 0.3 * 0.05) and out.w == pytest.approx(0.1 - 0.6 * 0.05)
    again = core.step(Pose2D(-3.0, 0.0, 0.0), 0.0, 0.0, ObstacleSet.empty(), (0.0, 0.0), 0.05, 0.1)
    assert again.status == GOAL and again.v == 0.0
    core.reset()
    fresh = core.step(Pose2D(-3.0, 0.0, 0.0), 0.0, 0.0, ObstacleSet.empty(), (0.0, 0.0), 0.05, 0.1)
    assert fresh.status == RUNNING and fresh.v > 0.0


def test_a_blocked_robot_reports_a_local_minimum(profile, params) -> None:
    core = RtCam(params, profile)
    wall = ObstacleSet.from_arrays([[0.6, -2.0, 0.6, 2.0]])     # 0.15 m ahead, goal behind it
    statuses = [core.step(Pose2D(), 0.0, 0.0, wall, (5.0, 0.0), 0.05, 0.05 * (i + 1)).status
                for i in range(120)]
    assert statuses[-1] == LOCAL_MINIMUM
    assert statuses.index(LOCAL_MINIMUM) == pytest.approx(99, abs=1)   # one window T = 5 s


def test_nan_obstacles_are_counted_and_ignored(profile, params) -> None:
    core = RtCam(params, profile)
    obstacles = ObstacleSet.from_arrays([[math.nan, 0, 1, 1]], [[math.inf, 0.0]])
    out = core.step(Pose2D(), 0.0, 0.0, obstacles, (5.0, 0.0), 0.05, 0.05)
    assert out.rejected == 2 and out.active_obstacles == 0 and math.isinf(out.min_distance)
    assert out.v > 0.0


@pytest.mark.parametrize(
    ("pose", "v", "goal", "dt", "message"),
    [
        (Pose2D(math.nan, 0.0, 0.0), 0.0, (1.0, 0.0), 0.05, "pose must be finite"),
        (Pose2D(), math.inf, (1.0, 0.0), 0.05, "speeds must be finite"),
        (Pose2D(), 0.0, (math.nan, 0.0), 0.05, "goal_xy"),
        (Pose2D(), 0.0, (1.0, 0.0), 0.0, "dt must be"),
    ],
)
def test_bad_step_inputs_are_refused(profile, params, pose, v, goal, dt, message) -> None:
    with pytest.raises(ValueError, match=message):
        RtCam(params, profile).step(pose, v, 0.0, ObstacleSet.empty(), goal, dt, 1.0)


def test_repulsion_pushes_away_and_the_torque_turns_parallel(profile, params) -> None:
    core = RtCam(params, profile)
    # a wall on the left at 0.3 m, turned by 20° toward the robot's heading
    angle = math.radians(20.0)
    wall = ObstacleSet.from_arrays(
        [[-2.0, 0.675 - 2.0 * math.tan(angle), 2.0, 0.675 + 2.0 * math.tan(angle)]]
    )
    out = core.step(Pose2D(), 0.0, 0.0, wall, (10.0, 0.0), 0.05, 0.05)
    assert out.repulsion[1] < 0.0 and out.active_obstacles == 1
    assert out.torque > 0.0      # φ = −20°: turn left, parallel to the wall


def test_adaptive_clearance_uses_d0c_for_known_and_d0i_for_unknown(profile, params) -> None:
    core = RtCam(replace(params, adaptive_clearance=True), profile)
    # known wall 0.25 m away (outside d0c = 0.20), unknown point 0.40 m away (inside d0i)
    obstacles = ObstacleSet.from_arrays([[-1.0, 0.625, 1.0, 0.625]], [[0.0, -0.775]],
                                        segment_known=[True])
    out = core.step(Pose2D(), 0.0, 0.0, obstacles, (10.0, 0.0), 0.05, 0.05)
    assert out.d0_known == pytest.approx(0.20) and out.d0_unknown == pytest.approx(0.4667, 1e-3)
    assert out.active_obstacles == 1 and out.repulsion[1] > 0.0
    single = RtCam(params, profile).step(Pose2D(), 0.0, 0.0, obstacles, (10.0, 0.0), 0.05, 0.05)
    assert single.active_obstacles == 2 and single.d0_known == single.d0_unknown == 0.8


def test_repel_moves_away_without_a_goal(profile, params) -> None:
    core = RtCam(params, profile)
    wall = ObstacleSet.from_arrays([[0.55, -2.0, 0.55, 2.0]])     # 0.10 m ahead
    out = core.repel(Pose2D(), 0.0, 0.0, wall, 0.05, 0.05)
    assert out.v < 0.0 and out.status == RUNNING
    assert out.attraction_point == (0.0, 0.0)
