#!/usr/bin/env python3
"""Benchmark the whole suite on the default mission: real-time factor and CPU per module.

Method. The default mission (``hilare_sim/hilare_sim/missions/lab.yaml``: Pilo with Avoid,
Band, SBC; every module running) is run

1. **in one process, fast mode** (the stepped simulator, as ``make demo``): wall time, the
   simulated time it covered, the real-time factor (simulated / wall seconds), the process's
   CPU time, each phase's report and simulated duration;
2. **with each node in its own process** (as on the robot: ``hilare mission --processes``),
   the simulator capped at ``--processes-factor`` times real time: the CPU time of each
   node's process per second of simulated time (read from ``/proc``), the factor reached.

The sensor-to-command latency of the distributed run is §12's (``bench_latency.py``).
Prints one JSON document on stdout; ``--quick`` skips the processes run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from bench_common import machine_info  # noqa: E402

PROCESSES_FACTOR = 0.5
"""As ``hilare mission --processes`` (hilare.cli.PROCESSES_FACTOR): the nine processes fall
behind /clock on two cores at 1x and 2x."""


def _phases(result: Any) -> list[dict[str, Any]]:
    return [{"name": p.phase.name, "report": p.report, "passed": p.passed,
             "sim_s": round(p.ended - p.started, 2), "distance_m": round(p.distance, 3),
             "min_clearance_m": round(p.min_clearance, 3), "collisions": p.collisions,
             "why": p.why()} for p in result.phases]


def run_in_process(mission: Any) -> dict[str, Any]:
    from hilare_sim.scenario import run_scenario

    cpu0 = time.process_time()
    result = run_scenario(mission)
    cpu = time.process_time() - cpu0
    return {"passed": result.passed, "sim_s": result.sim_time, "wall_s": result.wall_time,
            "rtf": result.sim_time / result.wall_time, "cpu_s": cpu,
            "cpu_per_sim_s": cpu / result.sim_time, "phases": _phases(result)}


def run_in_processes(mission: Any, factor: float) -> dict[str, Any]:
    from hilare_sim.scenario import run_scenario

    result = run_scenario(mission, processes=True, realtime_factor=factor)
    return {"passed": result.passed, "sim_s": result.sim_time, "wall_s": result.wall_time,
            "rtf": result.sim_time / result.wall_time, "cap": factor,
            "cpu_s": result.process_cpu,
            "cpu_per_sim_s": {k: v / result.sim_time for k, v in result.process_cpu.items()},
            "phases": _phases(result)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", help="mission file (default: the shipped lab mission)")
    parser.add_argument("--processes-factor", type=float, default=PROCESSES_FACTOR)
    parser.add_argument("--quick", action="store_true", help="in-process run only")
    args = parser.parse_args()
    from hilare.testing import isolate_ros_environment
    from hilare_sim.missions import DEFAULT_MISSION
    from hilare_sim.scenario_spec import load_scenario

    isolate_ros_environment()
    path = Path(args.mission) if args.mission else DEFAULT_MISSION
    mission = load_scenario(path)
    out: dict[str, Any] = {"machine": machine_info(), "mission": str(path.relative_to(REPO))
                           if path.is_relative_to(REPO) else str(path),
                           "in_process": run_in_process(mission)}
    if not args.quick:
        out["processes"] = run_in_processes(mission, args.processes_factor)
    json.dump(out, sys.stdout, indent=2)
    print()
    passed = out["in_process"]["passed"] and out.get("processes", {"passed": True})["passed"]
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
