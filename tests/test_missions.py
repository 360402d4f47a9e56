"""Missions: scenarios in phases, each checked on its own part of the run (hilare mission)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest

from hilare.cli import main as hilare_main
from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import ScenarioError, load_scenario


def _two_phase_mission(second_end_x: float = 2.0) -> dict[str, Any]:
    return {
        "name": "two_moves", "world": "empty_room", "start": {"x": 1.0, "y": 1.2},
        "modules": ["loco"],
        "phases": [
            {"name": "forward", "description": "1 m ahead",
             "script": [{"module": "loco", "request": "move", "args": {"distance": 1.0},
                         "timeout": 15}],
             "expect": {"end_pose": {"x": 2.0, "y": 1.2, "tolerance": 0.05},
                        "min_clearance": 0.2}},
            {"name": "turn", "description": "a quarter turn on the spot",
             "script": [{"module": "loco", "request": "turn", "args": {"angle": 1.5707963},
                         "timeout": 15}],
             "expect": {"end_pose": {"x": second_end_x, "y": 1.2, "theta": 1.5707963,
                                     "tolerance": 0.05, "angle_tolerance": 0.03}}},
        ],
        "expect": {"no_collision": True},
    }


def test_phases_are_parsed_and_their_steps_make_the_script() -> None:
    mission = load_scenario(_two_phase_mission())
    assert [p.name for p in mission.phases] == ["forward", "turn"]
    assert [s.request for s in mission.script] == ["move", "turn"]
    assert mission.phases[0].expect.min_clearance == 0.2
    assert mission.expect.no_collision and mission.expect.end_pose is None


@pytest.mark.parametrize(("change", "message"), [
    ({"script": [{"sleep": 1}]}, "either a script or phases"),
    ({"phases": []}, "non-empty list"),
    ({"phases": [{"name": "a", "script": [{"sleep": 1}]},
                 {"name": "a", "script": [{"sleep": 1}]}]}, "used twice"),
    ({"phases": [{"name": "a"}]}, r"phases\[0\]: missing key 'script'"),
    ({"phases": [{"script": [{"sleep": 1}], "colour": 2}]}, "unknown key"),
    ({"phases": [{"script": [{"join": "x"}]}, {"script": [{"sleep": 1}]}]},
     "names no earlier step"),
])
def test_malformed_missions_are_refused(change: dict[str, Any], message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        load_scenario({**_two_phase_mission(), **change})


def test_each_phase_is_measured_on_its_own_part_of_the_run() -> None:
    lines: list[str] = []
    result = run_scenario(load_scenario(_two_phase_mission()), printer=lines.append,
                          progress_every=0.5)
    assert result.passed, result.report()
    forward, turn = result.phases
    assert forward.report == turn.report == "OK"
    assert forward.distance == pytest.approx(1.0, abs=0.02)
    assert turn.distance < 0.01  # on the spot
    assert forward.ended <= turn.started + 1e-9
    assert forward.min_clearance > 0.2 and forward.collisions == turn.collisions == 0
    table = result.summary()
    assert "forward" in table and "turn" in table and "FAILED" not in table
    assert any("robot (" in line and "phase 1/2 forward" in line for line in lines)
    assert any(line.startswith("phase 2/2 turn") for line in lines)


def test_phases_after_a_failed_one_are_not_run() -> None:
    mission = _two_phase_mission()
    mission["phases"][0]["expect"]["end_pose"]["x"] = 3.0  # the first phase fails
    result = run_scenario(load_scenario(mission))
    first, second = result.phases
    assert not first.passed and "end pose" in first.why()
    assert second.skipped_after == "forward" and not second.passed and not second.steps
    assert second.report == "not run" and second.why().startswith("not run: phase forward")
    assert [s.request for s in load_scenario(mission).script] == ["move", "turn"]
    assert len(result.steps) == 1  # the turn was never sent
    assert "skipped" in result.summary()


def test_a_failed_phase_says_why_in_one_line() -> None:
    result = run_scenario(load_scenario(_two_phase_mission(second_end_x=2.5)))
    assert not result.passed
    assert result.phases[0].passed and not result.phases[1].passed
    why = result.phases[1].why()
    assert why.startswith("end pose:") and "0.49" in why and "m off" in why
    assert "turn failed: end pose:" in result.summary()


def test_realtime_paces_the_run_to_the_wall_clock() -> None:
    mission = _two_phase_mission()
    mission["phases"] = mission["phases"][:1]
    began = time.monotonic()
    result = run_scenario(load_scenario(mission), realtime=True)
    wall = time.monotonic() - began
    assert result.passed, result.report()
    # the paced part (the script, about 3 s of simulated time) cannot go faster than real time
    script_time = result.phases[0].ended - result.phases[0].started
    assert wall >= script_time


def test_the_mission_command_records_prints_the_summary_and_plots(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import yaml

    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(_two_phase_mission()))
    record = tmp_path / "run"
    assert hilare_main(["mission", str(path), "--record", str(record)]) == 0
    out = capsys.readouterr().out
    assert "mission two_moves: 2 phases, fast mode" in out
    assert "PASSED" in out and f"plot: {record / 'mission.png'}" in out
    assert (record / "mission.png").stat().st_size > 10_000
    assert hilare_main(["mission", str(path), "--record", str(record)]) == 2  # exists


def test_the_mission_command_refuses_a_plain_scenario(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import yaml

    data = _two_phase_mission()
    data["script"] = data.pop("phases")[0]["script"]
    path = tmp_path / "plain.yaml"
    path.write_text(yaml.safe_dump(data))
    assert hilare_main(["mission", str(path), "--no-record"]) == 2
    assert "has no phases" in capsys.readouterr().err


def test_process_cpu_is_read_from_proc() -> None:
    import os
    import subprocess
    import sys

    from hilare_sim.processes import process_cpu_seconds

    before = time.process_time()
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        sum(range(1000))
    used = process_cpu_seconds(os.getpid())
    assert used is not None and used >= time.process_time() - before
    assert abs(used - time.process_time()) < 0.1  # /proc counts in clock ticks
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    assert process_cpu_seconds(int(done.stdout)) is None  # gone
