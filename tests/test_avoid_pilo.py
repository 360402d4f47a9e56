"""Avoid and Pilo in the simulator: the thesis scenarios with simulated laser and sonar.

Each scenario file asserts its final report (OK, LOCAL_MINIMUM), the absence of collision and,
for successes, the end pose; the oracle-perception versions of the same tests are unit tests
of the Avoid core (``hilare_avoid/test``).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]
AVOID_SCENARIOS = ROOT / "hilare_avoid" / "scenarios"
BASE_SCENARIOS = ROOT / "src" / "hilare" / "scenarios"


IN_MAKE_TEST = {"avoid_t1_u_trap", "avoid_t2_thin_wall_rotational", "avoid_t4_corridor_rotational"}
"""The others run with ``make scenarios`` (``pytest -m scenario``), to keep ``make test``
short; with the stepped simulator each takes 3-7 s of wall time (P1/P2 about 14 s)."""


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", [
    name if name in IN_MAKE_TEST else pytest.param(name, marks=pytest.mark.scenario)
    for name in sorted(p.stem for p in AVOID_SCENARIOS.glob("avoid_*.yaml"))])
def test_avoid_scenarios_with_simulated_sensors(name: str) -> None:
    result = run_scenario(load_scenario(AVOID_SCENARIOS / f"{name}.yaml"))
    assert result.passed, result.report()


@pytest.mark.timeout(300)
def test_pilo_executes_a_trajectory_through_avoid_and_loco() -> None:
    result = run_scenario(load_scenario(AVOID_SCENARIOS / "pilo_avoidance_clear_way.yaml"))
    assert result.passed, result.report()


@pytest.mark.timeout(300)
def test_pilo_with_avoidance_past_a_wall_inside_the_clearing_distance() -> None:
    # flaky (one run in three 0.27 m off) while in-process stepping waited on the wall clock;
    # stepped deterministically it gives the same run every time
    result = run_scenario(load_scenario(AVOID_SCENARIOS / "pilo_past_thin_wall.yaml"))
    assert result.passed, result.report()


@pytest.mark.timeout(300)
def test_pilo_polyline_with_avoidance_past_two_unknown_boxes() -> None:
    # P1/P2 (digest §5): OK at the end of the polyline, no collision, clearance >= d_nc, axle
    # within 0.15 m of (13, 3); the robot gets there ~25 s after the last set-point (l_m
    # buffering plus two detours), which Pilo waits for while the robot moves
    result = run_scenario(load_scenario(AVOID_SCENARIOS / "pilo_p1_path_avoidance.yaml"))
    assert result.passed, result.report()


@pytest.mark.timeout(300)
def test_pilo_without_avoidance_and_bad_trajectories() -> None:
    result = run_scenario(load_scenario(BASE_SCENARIOS / "pilo_trajectory.yaml"))
    assert result.passed, result.report()
    refused = [s for s in result.steps if s.report == "INVALID_PARAMETER"]
    assert len(refused) == 2 and all(s.detail for s in refused)


def test_avoid_stops_the_robot_when_its_sensors_go_stale() -> None:
    # no Laser module runs: /laser/segments never arrives, so goto must not move the robot
    result = run_scenario(load_scenario({
        "name": "avoid_without_laser", "world": "empty_room",
        "start": {"x": 1.0, "y": 2.5}, "modules": ["loco", "us", "avoid"],
        "script": [{"module": "avoid", "request": "goto", "args": {"x": 3.0, "y": 2.5},
                    "timeout": 10, "expect": "STALE_POSTER"}],
        "expect": {"end_pose": {"x": 1.0, "y": 2.5, "tolerance": 0.01}},
    }))
    assert result.passed, result.report()
    assert "/laser/segments" in result.steps[0].detail


def test_avoid_refuses_impossible_requests_with_a_message() -> None:
    result = run_scenario(load_scenario({
        "name": "avoid_bad_input", "world": "empty_room", "start": {"x": 2.0, "y": 2.5},
        "modules": ["loco", "us", "laser", "avoid"],
        "script": [
            {"module": "avoid", "request": "goto", "args": {"x": float("nan"), "y": 2.5},
             "expect": "INVALID_PARAMETER"},
            {"module": "avoid", "request": "set_mode", "args": {"mode": "vortex"},
             "expect": "INVALID_PARAMETER"},
            {"module": "avoid", "request": "set_mem_length", "args": {"l_m": -1.0},
             "expect": "INVALID_PARAMETER"},
            {"module": "avoid", "request": "get_out", "args": {"max_travel": float("inf")},
             "expect": "INVALID_PARAMETER"},
            # nothing within d0 = 0.8 m of the body: get_out has nothing to do
            {"module": "avoid", "request": "get_out", "args": {}, "timeout": 5, "expect": "OK"},
        ],
        "expect": {"end_pose": {"x": 2.0, "y": 2.5, "tolerance": 0.01}},
    }))
    assert result.passed, result.report()
    messages = [s.detail for s in result.steps[:4]]
    assert "x must be finite" in messages[0]
    assert "vortex" in messages[1]
    assert all(messages)
