"""The default mission behind ``make demo`` (issue 8): the lab, every module, three phases."""

from __future__ import annotations

import pytest

from hilare.models.world import World
from hilare_sim.missions import DEFAULT_MISSION
from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import KNOWN_MODULES, load_scenario


def test_the_default_mission_uses_every_module_in_the_shipped_lab() -> None:
    mission = load_scenario(DEFAULT_MISSION)
    assert [p.name for p in mission.phases] == ["pilo_avoid", "band", "sbc"]
    assert set(mission.modules) == set(KNOWN_MODULES)
    assert {s.module for s in mission.script} == {"pilo", "band", "sbc"}
    world = World.from_yaml(mission.world)
    unknown = [o.name for o in world.obstacles if not o.known]
    assert len(unknown) >= 2  # one for Pilo + Avoid, one for Band
    # the phase requests that name poses start where the previous phase is expected to end
    pilo, band, _ = mission.phases
    assert (pilo.script[0].args["start_x"], pilo.script[0].args["start_y"]) == \
        pytest.approx(mission.start[:2])
    first = band.script[0].args["path"]["poses"][0]["pose"]["position"]
    end = pilo.expect.end_pose
    assert end is not None and (first["x"], first["y"]) == pytest.approx((end.x, end.y))


@pytest.mark.scenario  # 161 s of simulated time; 1.5-3 min of wall time
@pytest.mark.timeout(900)
def test_the_default_mission_succeeds_in_every_phase_without_collision() -> None:
    result = run_scenario(load_scenario(DEFAULT_MISSION))
    assert result.passed, result.report()
    assert [p.report for p in result.phases] == ["OK", "OK", "OK"]
    assert all(p.collisions == 0 and p.distance > 5.0 for p in result.phases)
