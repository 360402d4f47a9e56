"""RtPtCam: the set-point buffer, readiness, pass-through, and the P11 state machine."""

import itertools
import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare_avoid.obstacles import ObstacleSet
from hilare_avoid.oracle import polyline_setpoints, stop_and_turn_setpoints
from hilare_avoid.params import AvoidParams
from hilare_avoid.rtcam import GOAL, MAX_DRIFT, RUNNING, WAITING
from hilare_avoid.rtptcam import (
    AVOIDANCE,
    NOMINAL,
    SMOOTHING,
    STATES,
    TRANSITIONS,
    RtPtCam,
    SetPoint,
    TrajectoryBuffer,
    _window_distances,
    first_crossing,
    next_state,
    window_distances,
)

DT = 0.05
FREE = ObstacleSet.empty()
BLOCK = ObstacleSet.from_arrays(None, [[0.6, 0.0]])        # 0.15 m ahead of the bumper


def straight(length: float = 10.0) -> list[SetPoint]:
    return polyline_setpoints(((0.0, 0.0), (length, 0.0)), 0.3)


def tracker(profile, params: AvoidParams, setpoints: list[SetPoint]) -> RtPtCam:
    core = RtPtCam(params, profile)
    for sp in setpoints:
        core.push(sp)
    return core


# -- P11: the transition table ---------------------------------------------------------------


def test_P11_next_state_is_exactly_the_table() -> None:
    expected = {
        (NOMINAL, False, False): NOMINAL, (NOMINAL, False, True): NOMINAL,
        (NOMINAL, True, False): AVOIDANCE, (NOMINAL, True, True): AVOIDANCE,
        (AVOIDANCE, True, False): AVOIDANCE, (AVOIDANCE, True, True): AVOIDANCE,
        (AVOIDANCE, False, False): SMOOTHING, (AVOIDANCE, False, True): SMOOTHING,
        (SMOOTHING, True, False): AVOIDANCE, (SMOOTHING, True, True): AVOIDANCE,
        (SMOOTHING, False, False): SMOOTHING, (SMOOTHING, False, True): NOMINAL,
    }
    for (state, repulsed, on_track), target in expected.items():
        assert next_state(state, repulsed, on_track) == target
        assert (state, target) in TRANSITIONS
    assert (NOMINAL, SMOOTHING) not in TRANSITIONS and (AVOIDANCE, NOMINAL) not in TRANSITIONS
    with pytest.raises(ValueError, match="unknown state"):
        next_state("PANIC", False, False)


def test_P11_scripted_inputs_walk_the_machine(profile, params) -> None:
    core = tracker(profile, params, straight())
    now = DT

    def step(pose: Pose2D, obstacles: ObstacleSet) -> str:
        nonlocal now
        out = core.step(pose, 0.2, 0.0, obstacles, DT, now)
        now += DT
        assert out.status == RUNNING
        return out.state

    assert step(Pose2D(0.0, 0.0, 0.0), FREE) == NOMINAL
    # off the track without repulsion: NOMINAL stays NOMINAL (no NOMINAL → SMOOTHING)
    assert step(Pose2D(0.0, 0.6, 0.0), FREE) == NOMINAL
    assert step(Pose2D(0.3, 0.0, 0.0), BLOCK) == AVOIDANCE
    assert step(Pose2D(0.3, 0.0, 0.0), BLOCK) == AVOIDANCE
    # repulsion gone but off the track: SMOOTHING, never NOMINAL directly
    assert step(Pose2D(0.4, 0.5, 0.0), FREE) == SMOOTHING
    # on the track while repulsed: back to AVOIDANCE, not NOMINAL
    assert step(Pose2D(0.5, 0.0, 0.0), BLOCK) == AVOIDANCE
    assert step(Pose2D(0.5, 0.0, 0.0), FREE) == SMOOTHING
    assert step(Pose2D(0.6, 0.3, 0.3), FREE) == SMOOTHING
    # on the track, heading aligned, no repulsion: back to the pass-through
    assert step(Pose2D(0.6, 0.01, 0.0), FREE) == NOMINAL
    assert all((a, b) in TRANSITIONS for _, a, b in core.transitions)
    assert [(a, b) for _, a, b in core.transitions] == [
        (NOMINAL, AVOIDANCE), (AVOIDANCE, SMOOTHING), (SMOOTHING, AVOIDANCE),
        (AVOIDANCE, SMOOTHING), (SMOOTHING, NOMINAL),
    ]


def test_P11_random_inputs_only_ever_take_allowed_transitions(profile, params) -> None:
    rng = np.random.default_rng(5)
    core = tracker(profile, params, straight())
    for i in range(400):
        pose = Pose2D(0.2 + 0.01 * i, float(rng.choice([0.0, 0.02, 0.4])), 0.0)
        obstacles = BLOCK if rng.random() < 0.3 else FREE
        core.step(pose, 0.2, 0.0, obstacles, DT, DT * (i + 1))
    pairs = {(a, b) for _, a, b in core.transitions}
    assert pairs <= TRANSITIONS
    assert {(NOMINAL, AVOIDANCE), (AVOIDANCE, SMOOTHING), (SMOOTHING, NOMINAL)} <= pairs


# -- the stream ------------------------------------------------------------------------------


def test_duplicates_out_of_order_and_nan_set_points_are_counted(profile, params) -> None:
    core = RtPtCam(params, profile)
    assert core.push(SetPoint(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert core.push(SetPoint(0.1, 0.03, 0.0, 0.0, 0.3, 0.0))
    assert not core.push(SetPoint(0.1, 0.03, 0.0, 0.0, 0.3, 0.0))     # duplicate
    assert not core.push(SetPoint(0.05, 0.01, 0.0, 0.0, 0.3, 0.0))    # out of order
    assert not core.push(SetPoint(0.2, math.nan, 0.0, 0.0, 0.3, 0.0))
    assert core.push(SetPoint(0.2, 0.06, 0.0, 0.0, 0.3, 0.0, last=True))
    assert not core.push(SetPoint(0.3, 0.09, 0.0, 0.0, 0.3, 0.0))      # after the last one
    assert core.rejected_setpoints == 4
    assert core.buffered_length() == pytest.approx(0.06)


def test_execution_waits_for_l_m_or_the_last_set_point(profile, params) -> None:
    stream = straight(6.0)
    core = RtPtCam(params, profile)
    ready_at = None
    for sp in stream:
        core.push(sp)
        out = core.step(Pose2D(), 0.0, 0.0, FREE, DT, sp.t + DT)
        if core.ready():
            ready_at = sp
            break
        assert out.status == WAITING and out.v == 0.0
    assert ready_at is not None and core.buffered_length() >= params.l_m
    short = tracker(profile, params, straight(1.0))      # 1 m < l_m, but complete
    assert short.ready()


def test_nominal_passes_the_set_point_for_now_through(profile, params) -> None:
    stream = straight()
    core = tracker(profile, params, stream)
    core.step(Pose2D(), 0.0, 0.0, FREE, DT, 100.0)       # starts: t = 0 is now 100 s
    pose = Pose2D(stream[40].x, 0.0, 0.0)
    out = core.step(pose, stream[40].v, 0.0, FREE, DT, 100.0 + 2.0)
    assert out.state == NOMINAL and out.reference is not None
    assert out.reference.t == pytest.approx(2.0)
    assert (out.reference.x, out.reference.y) == pytest.approx((stream[40].x, 0.0))
    assert core.buffered_length() < stream[-1].x          # the set-points behind are released


def test_drift_beyond_delta_m_aborts(profile, params) -> None:
    core = tracker(profile, params, straight())
    core.step(Pose2D(), 0.0, 0.0, FREE, DT, DT)
    core.step(Pose2D(0.3, 0.0, 0.0), 0.1, 0.0, BLOCK, DT, 2 * DT)           # AVOIDANCE
    out = core.step(Pose2D(0.3, 2.0, 0.0), 0.1, 0.0, BLOCK, DT, 3 * DT)
    assert out.status == MAX_DRIFT and out.reference is None


def test_goal_after_the_last_set_point(profile, params) -> None:
    stream = straight(1.0)
    core = tracker(profile, params, stream)
    end = stream[-1]
    core.step(Pose2D(), 0.0, 0.0, FREE, DT, DT)
    out = core.step(Pose2D(end.x, end.y, 0.0), 0.0, 0.0, FREE, DT, DT + end.t + 1.0)
    assert out.status == GOAL


def test_avoidance_projection_is_monotone_and_bounded_to_the_window(profile, params) -> None:
    core = tracker(profile, params, straight())
    core.step(Pose2D(), 0.0, 0.0, FREE, DT, DT)
    projections = []
    # the robot wanders back and forth beside the track while repulsed
    for i, x in enumerate(itertools.chain(np.linspace(0.3, 2.0, 30), np.linspace(2.0, 0.5, 30))):
        out = core.step(Pose2D(float(x), 0.4, 0.0), -0.1 if i >= 30 else 0.1, 0.0, BLOCK, DT,
                        DT * (i + 2))
        assert out.state == AVOIDANCE
        projections.append(out.projection)
        # q* = f̄(s + l_i) shifted by l_c for the control point, on the track
        assert out.attraction_point[1] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(projections) >= 0.0)
    assert projections[29] == pytest.approx(2.0, abs=0.02)   # abeam of x = 2
    assert projections[-1] == projections[29]               # backing up does not rewind it


def test_first_crossing_helper() -> None:
    cum = np.arange(5, dtype=float)
    assert first_crossing(np.array([-2.0, -1.0, 1.0, 2.0, 3.0]), cum, 0) == pytest.approx(1.5)
    assert first_crossing(np.array([-2.0, -1.0, 1.0, 2.0, 3.0]), cum, 3) == 3.0
    assert first_crossing(-np.ones(5), cum, 0) is None


def test_pilot_streams_are_consistent_with_their_speeds() -> None:
    for stream in (polyline_setpoints(((0, 0), (6, 0), (9, 3), (13, 3)), 0.3),
                   stop_and_turn_setpoints(((2, 2.5), (7.2, 2.5), (7.2, 8)), 0.3)):
        x, y, th = stream[0].x, stream[0].y, stream[0].theta
        for a, b in itertools.pairwise(stream):
            h = b.t - a.t
            x += a.v * h * math.cos(th + 0.5 * a.w * h)
            y += a.v * h * math.sin(th + 0.5 * a.w * h)
            th += a.w * h
        assert (x, y) == pytest.approx((stream[-1].x, stream[-1].y), abs=0.03)
        assert stream[-1].last and stream[-1].v == 0.0
        assert max(abs(sp.w) for sp in stream) <= 0.6 + 1e-9


def test_states_constant() -> None:
    assert set(STATES) == {NOMINAL, AVOIDANCE, SMOOTHING}


def test_the_buffer_keeps_each_chord_equal_to_the_difference_of_its_ends() -> None:
    # the chords are cached at push time; they must survive growth and the batched release
    rng = np.random.default_rng(17)
    buf = TrajectoryBuffer()
    xy = np.cumsum(rng.uniform(-0.05, 0.05, (9000, 2)), axis=0)
    xy[7000] = xy[6999]                                  # a repeated position: zero chord
    for i, (x, y) in enumerate(xy.tolist()):
        assert buf.push(SetPoint(0.05 * i, x, y, 0.0, 0.3, 0.0))
        if i == 6000:
            buf.release_before(5000)                     # past the trim threshold
    win = buf.window
    assert buf.first == 0 and len(win) == 9000 - 5000   # the batch release did happen
    ex, ey = np.diff(win[:, 1]), np.diff(win[:, 2])
    np.testing.assert_array_equal(win[:-1, 7], ex)
    np.testing.assert_array_equal(win[:-1, 8], ey)
    np.testing.assert_array_equal(win[:-1, 9], np.maximum(ex * ex + ey * ey, 1e-300))


def test_the_compiled_window_distances_equal_the_numpy_reference() -> None:
    rng = np.random.default_rng(20)
    buf = TrajectoryBuffer()
    xy = np.cumsum(rng.uniform(-0.05, 0.05, (400, 2)), axis=0)
    headings = rng.uniform(-4.0, 4.0, 400)                   # beyond ±π: the wrap matters
    for i, ((x, y), theta) in enumerate(zip(xy.tolist(), headings.tolist(), strict=True)):
        buf.push(SetPoint(0.05 * i, x, y, theta, 0.3, 0.0))
    rows = buf.window
    for x, y, theta in rng.uniform(-3.0, 3.0, (300, 3)).tolist():
        for count in (2, 3, 400):
            expected = window_distances(rows[:count], x, y, theta, 0.3)
            assert _window_distances(rows[:count], x, y, theta, 0.3) == expected
