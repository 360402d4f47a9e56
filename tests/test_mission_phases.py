"""The default mission's three phases (issue 8), each an ordinary scenario file that starts where
the previous one ends, in the world ``mission_lab`` with the same modules and parameters
(src/hilare/missions): Pilo with Avoid past an unknown trolley through a 1.05 m door, Band past
an unknown crate, an SBC plan round the workbench. Each file asserts its final reply, no
collision, a minimum clearance and the end pose (the next phase's start)."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import pytest

from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import load_scenario

MISSIONS = Path(__file__).resolve().parents[1] / "src" / "hilare" / "missions"
PHASES = ("phase1_pilo_avoid", "phase2_band", "phase3_sbc")


def test_the_phases_chain_in_one_world_with_one_module_set() -> None:
    phases = [load_scenario(MISSIONS / f"{name}.yaml") for name in PHASES]
    first = phases[0]
    for phase in phases[1:]:
        assert (phase.world, phase.map, phase.profile) == (first.world, first.map, first.profile)
        assert phase.modules == first.modules and phase.parameters == first.parameters
    for before, after in pairwise(phases):
        end = before.expect.end_pose
        assert end is not None and end.theta is not None
        assert after.start == pytest.approx((end.x, end.y, end.theta))


@pytest.mark.scenario  # 55 s of simulated time, 20-100 s of wall time
@pytest.mark.timeout(400)
def test_phase1_pilo_with_avoid_through_the_door_past_the_trolley() -> None:
    result = run_scenario(load_scenario(MISSIONS / "phase1_pilo_avoid.yaml"))
    assert result.passed, result.report()


@pytest.mark.scenario  # 66 s of simulated time, 65-190 s of wall time
@pytest.mark.timeout(400)
def test_phase2_band_past_the_crate() -> None:
    result = run_scenario(load_scenario(MISSIONS / "phase2_band.yaml"))
    assert result.passed, result.report()


@pytest.mark.scenario  # 41 s of simulated time, 17-80 s of wall time
@pytest.mark.timeout(400)
def test_phase3_sbc_plan_round_the_workbench() -> None:
    result = run_scenario(load_scenario(MISSIONS / "phase3_sbc.yaml"))
    assert result.passed, result.report()
