"""Execution controller and command (digest T7.5, T7.6): fixed parts, stop continuations."""

import itertools
import math

import numpy as np
import pytest

from hilare.models.kinematics import KinematicLimits
from hilare_band.bezier import Approximation
from hilare_band.execution import (
    CommandStage,
    CommandState,
    Commit,
    ControllerParams,
    ControllerState,
    ExecutionController,
    execution_finished,
    stopping_length,
    time_path,
    total_duration,
)
from hilare_band.pieces import PathPiece, PieceKind, advance_pieces
from hilare_band.timing import TimingLaw, TimingOptions

LIMITS = KinematicLimits(v_max=0.5, w_max=0.6, a_max=1.0, alpha_max=math.inf)
OPTIONS = TimingOptions(law=TimingLaw.SPLINE3, cruise_share=0.5, degenerate_b=0.05)


def _t73_path() -> list[PathPiece]:
    out, cur = [], np.zeros(3)
    for kind, length in [(PieceKind.STRAIGHT, 3.0), (PieceKind.LEFT, math.pi / 2),
                         (PieceKind.STRAIGHT, 2.0), (PieceKind.RIGHT, -math.pi / 3),
                         (PieceKind.STRAIGHT, -1.0)]:
        piece = PathPiece(kind, cur, length, 1.0 if kind is not PieceKind.STRAIGHT else math.inf)
        out.append(piece)
        cur = piece.end
    return out


def _run(stall_at: float = math.inf, controller_period: float = 0.1, dt: float = 0.01
         ) -> tuple[list[Commit], np.ndarray, np.ndarray, list[CommandState], CommandStage]:
    controller = ExecutionController(ControllerParams(LIMITS, Approximation.SIX_POINTS, OPTIONS,
                                                      commit_margin=1.0))
    command = CommandStage(np.zeros(3))
    path = _t73_path()
    commits: list[Commit] = []
    poses, speeds, states = [], [], []
    steps_per_period = round(controller_period / dt)
    k = 0
    while command.state is not CommandState.DONE and k < 20000:
        if k % steps_per_period == 0 and k * dt < stall_at:
            out = controller.step(path, command.s_c)
            if out.state is ControllerState.COMMITTED:
                assert out.commit is not None
                commits.append(out.commit)
                command.write(out.commit)
                path = advance_pieces(path, out.advance)
        sample = command.step(dt)
        poses.append(sample.pose)
        speeds.append(sample.v)
        states.append(sample.state)
        k += 1
    return commits, np.array(poses), np.array(speeds), states, command


def test_split_execution_costs_no_time_and_every_commit_can_stop() -> None:
    unsplit = total_duration(time_path(_t73_path(), LIMITS, Approximation.SIX_POINTS, OPTIONS))
    commits, poses, speeds, _, command = _run()
    assert len(commits) > 3
    assert all(c.ends_at_rest for c in commits)  # the poster's last curve ends at v = 0
    assert command.s_c <= unsplit * 1.01  # splitting costs nothing (12.15 vs 12.14)
    assert np.allclose(poses[-1], _t73_path()[-1].end, atol=1e-6)
    assert np.abs(speeds).max() <= LIMITS.v_max + 1e-9
    # consecutive commits continue each other in time and speed
    for a, b in itertools.pairwise(commits):
        assert b.start_time == pytest.approx(a.start_time + a.nominal_duration)
        assert b.nominal[0].v_start == pytest.approx(a.end_speed)
    assert commits[-1].final


def test_a_stalled_controller_makes_the_command_stop_on_the_continuation() -> None:
    commits, poses, speeds, states, command = _run(stall_at=3.0)
    assert command.state is CommandState.DONE
    assert CommandState.STOPPING in states
    last = commits[-1]
    assert last.end_speed > 0.0 and last.stop
    stop_start = states.index(CommandState.STOPPING)
    travelled = float(np.sum(np.hypot(*np.diff(poses[stop_start - 1:, :2], axis=0).T)))
    # (one command step of the nominal part is in the measured stretch)
    assert travelled <= stopping_length(last.end_speed, LIMITS.a_max) + LIMITS.v_max * 0.01 + 1e-3
    assert abs(speeds[-1]) == 0.0
    assert not np.allclose(poses[-1], _t73_path()[-1].end)  # it stopped early, safely


def test_command_waits_for_a_curve_ending_at_rest_and_refuses_gaps() -> None:
    command = CommandStage(np.zeros(3))
    sample = command.step(0.1)
    assert sample.state is CommandState.WAITING and sample.v == 0.0
    controller = ExecutionController(ControllerParams(LIMITS))
    out = controller.step(_t73_path(), 0.0)
    assert out.state is ControllerState.COMMITTED and out.commit is not None
    command.write(out.commit)
    assert command.state is CommandState.EXECUTING
    shifted = Commit(5, out.commit.start_time + 99.0, out.commit.nominal, out.commit.stop, 0.1)
    with pytest.raises(ValueError, match="starts at"):
        command.write(shifted)
    with pytest.raises(ValueError, match="dt"):
        command.step(-1.0)


def test_controller_waits_while_enough_is_committed_and_ends_with_the_path() -> None:
    controller = ExecutionController(ControllerParams(LIMITS, commit_margin=0.5))
    path = _t73_path()
    first = controller.step(path, 0.0)
    assert first.state is ControllerState.COMMITTED
    path = advance_pieces(path, first.advance)
    if controller.s_i > 0.5:
        assert controller.step(path, 0.0).state is ControllerState.WAITING
    assert ExecutionController(ControllerParams(LIMITS)).step([], 0.0).state is \
        ControllerState.DONE
    with pytest.raises(ValueError, match="commit_margin"):
        ControllerParams(LIMITS, commit_margin=0.0)


def test_execution_is_finished_when_a_restart_at_the_goal_finds_nothing_left() -> None:
    # the node's restart after a stop on a continuation close to the goal: the command waits
    # for a curve ending at rest, the controller has no piece left and ends without one
    # (band_t57_corridor_us_vir waited at the goal until its timeout before)
    commits, _, _, _, command = _run(stall_at=3.0)
    assert command.state is CommandState.DONE and not commits[-1].final
    controller = ExecutionController(ControllerParams(LIMITS))
    controller.step(_t73_path(), 0.0)
    assert not execution_finished(controller, command)  # a final curve is still to come
    controller.restart(command.s_c)
    command.restart()
    assert controller.step([], command.s_c).state is ControllerState.DONE
    assert command.state is CommandState.WAITING
    assert execution_finished(controller, command)
    executing = CommandStage(np.zeros(3))
    executing.write(commits[0])
    assert not execution_finished(ExecutionController(ControllerParams(LIMITS)), executing)
