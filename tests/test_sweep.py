"""The randomised sweep (hilare_sim.sweep): a short one in `make test`, a longer one in
`make scenarios`; zero collisions is the hard requirement, failures to reach a goal are
counted."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from hilare_sim.scenario_spec import load_scenario
from hilare_sim.sweep import (
    DEFAULT_MODES,
    RunRecord,
    _measures,
    exit_status,
    format_summary,
    main,
    parse_seeds,
    run_sweep,
    scenario_dict,
    summarise,
)
from hilare_sim.sweep_worlds import generate

SHORT_SEEDS = [1, 7]
"""Short preset. Seed 1: a 1.29 m door, which Pilo + Avoid passes and Band (diff-drive metric)
builds a band through but ends BLOCKED at (Reeds-Shepp refuses the path); seed 7: both modes
reach the goal."""


def test_seed_lists() -> None:
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("5, 2,7-8") == [5, 2, 7, 8]
    with pytest.raises(ValueError):
        parse_seeds("4-2")
    with pytest.raises(ValueError):
        parse_seeds(",")


@pytest.mark.parametrize("mode", ["pilo_avoid", "band", "band_dd"])
def test_the_scenarios_are_valid(mode: str, tmp_path: Path) -> None:
    world = generate(4, "full")
    file = world.write(tmp_path / "w.yaml")
    scenario = load_scenario(scenario_dict(world, str(file), mode))
    step = scenario.script[0]
    assert step.expect is None and step.timeout > 60
    assert len(step.args["path"]["poses"]) == len(world.path)
    assert scenario.start == world.start
    assert scenario.expect.end_pose is not None and scenario.expect.no_collision
    if mode == "pilo_avoid":
        assert step.args["avoidance"] is True and "avoid" in scenario.modules
    else:
        assert step.request == "run" and "band" in scenario.modules
        assert scenario.parameters.get("band", {}).get("metric") == (
            "diff_drive" if mode == "band_dd" else None)


def test_the_measures_are_read_from_the_runner_checks() -> None:
    checks = [SimpleNamespace(name="no collision", detail="2 collision(s)"),
              SimpleNamespace(name="clearance", detail="min 0.123 m (at least 0 m)"),
              SimpleNamespace(name="end pose", detail="(1.000, -2.500, 0.100), 0.042 m off")]
    assert _measures(SimpleNamespace(checks=checks)) == (2, 0.123, 0.042, [1.0, -2.5, 0.1])
    collisions, clearance, error, end = _measures(SimpleNamespace(checks=[]))
    assert collisions == -1 and math.isnan(clearance) and math.isnan(error) and end is None


def _record(seed: int, mode: str, outcome: str, collisions: int = 0,
            clearance: float = 0.2) -> RunRecord:
    return RunRecord(seed=seed, mode=mode, plan="straight", path_length=4.0, door=None,
                     unknown_boxes=1, report=outcome.replace("OK_OFF_GOAL", "OK"),
                     detail=f"{outcome} detail", outcome=outcome, success=outcome == "OK",
                     collisions=collisions, min_clearance=clearance,
                     end_error=0.05 if outcome == "OK" else 2.0, end_pose=None,
                     sim_time=10.0, wall_time=3.0, timeout=80.0)


def test_the_summary_counts_outcomes_and_the_exit_status_follows_collisions() -> None:
    records = [_record(0, "band", "OK"), _record(1, "band", "NO_FEASIBLE_BAND", clearance=0.6),
               _record(0, "pilo_avoid", "LOCAL_MINIMUM", clearance=0.1),
               _record(1, "pilo_avoid", "OK_OFF_GOAL", clearance=0.3)]
    summary = summarise(records, ["pilo_avoid", "band"])
    assert summary["successes"] == 1 and summary["collisions"] == 0
    assert summary["modes"]["pilo_avoid"]["outcomes"] == {"LOCAL_MINIMUM": 1, "OK_OFF_GOAL": 1}
    assert summary["modes"]["band"]["success_rate"] == 0.5
    assert summary["min_clearance"] == 0.1
    assert exit_status(summary) == 0  # failures to reach the goal are not fatal
    assert "seed 1: NO_FEASIBLE_BAND" in format_summary(summary)
    records.append(_record(2, "pilo_avoid", "TIMEOUT", collisions=1, clearance=0.0))
    summary = summarise(records, ["pilo_avoid", "band"])
    assert summary["colliding_runs"] == ["2/pilo_avoid"] and exit_status(summary) == 1
    crashed = _record(3, "band", "EXCEPTION", collisions=-1, clearance=math.nan)
    summary = summarise([*records[:4], crashed], ["pilo_avoid", "band"])
    assert summary["errors"] == ["3/band"] and exit_status(summary) == 2


def _consistent(document: dict, seeds: list[int], modes: list[str]) -> None:
    runs, summary = document["runs"], document["summary"]
    assert [(r["seed"], r["mode"]) for r in runs] == [(s, m) for s in seeds for m in modes]
    assert summary["runs"] == len(runs)
    assert summary["successes"] == sum(r["success"] for r in runs)
    assert summary["collisions"] == sum(r["collisions"] for r in runs)
    assert summary["errors"] == []
    assert set(document["worlds"]) == {str(s) for s in seeds}
    for mode in modes:
        mine = [r for r in runs if r["mode"] == mode]
        s = summary["modes"][mode]
        assert s["runs"] == len(mine) and sum(s["outcomes"].values()) == len(mine)
        assert s["successes"] == sum(r["success"] for r in mine)
        assert s["success_rate"] == pytest.approx(s["successes"] / len(mine), abs=1e-4)
        assert len(s["failures"]) == len(mine) - s["successes"]
        assert sum(v["runs"] for v in s["by_plan"].values()) == len(mine)
        assert sum(v["successes"] for v in s["by_plan"].values()) == s["successes"]
        assert s["min_clearance"] == min(r["min_clearance"] for r in mine)
        for r in mine:
            assert r["success"] == (r["report"] == "OK" and r["end_error"] <= 0.15)
            assert r["min_clearance"] is not None and r["sim_time"] > 0


def test_a_short_sweep_has_no_collision_and_writes_its_summary(tmp_path: Path) -> None:
    # 2 seeds x 2 modes in small rooms (goals about 3 m away): about 35 s of CPU
    out = tmp_path / "sweep.json"
    lines: list[str] = []
    document = run_sweep(SHORT_SEEDS, list(DEFAULT_MODES), "short", out=out,
                         keep=tmp_path / "runs", printer=lines.append)
    assert document["summary"]["collisions"] == 0, "\n".join(lines)
    assert exit_status(document["summary"]) == 0
    assert json.loads(out.read_text()) == json.loads(json.dumps(document))
    _consistent(document, SHORT_SEEDS, list(DEFAULT_MODES))
    assert any("summary:" in line for line in lines)
    # every run's scenario is kept, to be replayed with `scripts/hilare scenario run`
    assert len(list((tmp_path / "runs").glob("sweep_short_*_*.yaml"))) == 2 * len(SHORT_SEEDS)


KNOWN_COLLISIONS: dict[str, str] = {}
"""Collisions the 20-seed sweep shows now (module bugs, reported): the test fails on any other
one, and on a known one that has gone (remove it here). "1/pilo_avoid" (the rear corner swept
into a door jamb the laser no longer saw, while Avoid turned the robot on the spot) went with
Avoid's laser memory (hilare_avoid/memory.py); "26/pilo_avoid" of the 50-seed sweep (a jamb
tip forgotten while the laser's edge beams grazed past it) with the memory forgetting only
what a scan shows free."""


@pytest.mark.scenario  # 5-10 minutes of wall time
@pytest.mark.timeout(3600)
def test_a_longer_sweep_has_no_collision_but_the_known_ones(tmp_path: Path) -> None:
    out = tmp_path / "sweep.json"
    status = main(["--seeds", "0-19", "--out", str(out)])
    document = json.loads(out.read_text())
    _consistent(document, list(range(20)), list(DEFAULT_MODES))
    colliding, known = set(document["summary"]["colliding_runs"]), set(KNOWN_COLLISIONS)
    assert colliding <= known, f"new collisions: {sorted(colliding - known)}"
    assert colliding == known, f"fixed, remove from KNOWN_COLLISIONS: {sorted(known - colliding)}"
    assert status == (1 if colliding else 0)
