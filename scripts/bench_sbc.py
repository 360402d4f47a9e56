#!/usr/bin/env python3
"""Benchmark one SBC step: a wall-follow cycle with 32 sonars and a laser segment set.

Set-up: the digest §5 disc robot (:func:`hilare_sbc.harness.circular_profile`) runs the WC-1
wall chain (follow the top of a block, switch round its convex corner, follow its side, stop
abeam the next corner) in a world with clutter boxes, so the laser segment set holds about a
dozen segments and the repulsion has obstacles to work on. The closed-loop harness simulates
the 32-sonar ring (seeded noise), the US per-side segments, the 361-beam laser segmented every
100 ms; only :meth:`hilare_sbc.plan.Plan.step` (perception, tracking, vertex detection,
potentials, integration) is timed, with ``time.perf_counter`` around each call, after a
warm-up run. Prints JSON: p50/p99/mean/min/max in ms over all steps and per phase, p50/p99 of
each run (the machine's load varies between runs; a run's p99 shows the step's own tail), the mean
counts of laser segments, laser points and valid sonar echoes per step, machine info.
Target: p99 ≤ 1 ms per step.

Then the HVL mission (thesis fig. 4.8, ``hilare_sbc/scenarios/sbc_hvl.yaml``: the go and the
return plans, 22 actions) in fast mode, timed on the wall clock with its real-time factor
(simulated / wall time), twice: in the ROS-free harness (the plans read from the scenario
file, the same world and robot profile), and through ROS in one process
(:func:`hilare_sim.scenario.run_scenario`: the simulator, Loco, US, Laser and SBC stepped
together by :class:`hilare_sim.inprocess.InProcessSim`, as fast as the CPU allows).

    scripts/run.sh python scripts/bench_sbc.py [--runs 6] [--warmup 1] [--mission both]
    scripts/run.sh python scripts/bench_sbc.py --quick --json /tmp/sbc.json

``--quick``: one run, no warm-up, the mission in the harness only. ``--json PATH`` also
writes the JSON to PATH (it is always printed on stdout).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from bench_common import machine_info, summarize

from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare_sbc.body import RobotModel
from hilare_sbc.harness import Harness, HarnessConfig, circular_profile, world_of
from hilare_sbc.plan import Plan, PlanStatus
from hilare_sbc.status import Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

D_W = 0.34
TARGET_P99_MS = 1.0
HVL_SCENARIO = Path(__file__).resolve().parents[1] / "hilare_sbc" / "scenarios" / "sbc_hvl.yaml"

WORLD: list[dict[str, Any]] = [
    {"type": "polygon", "points": [[-2, -3.2], [4, -3.2], [4, 0], [-2, 0]]},
    {"type": "segment", "points": [[-2.0, 2.2], [8.0, 2.2]]},   # the far wall of the hall
    {"type": "segment", "points": [[7.0, -5.0], [7.0, 2.2]]},   # and its end
    {"type": "box", "center": [2.0, 1.8], "size": [0.4, 0.3]},
    {"type": "box", "center": [5.5, 1.0], "size": [0.3, 0.3]},
    {"type": "box", "center": [6.2, -1.5], "size": [0.4, 0.4]},
    {"type": "box", "center": [5.8, -3.5], "size": [0.3, 0.5]},
]


def request() -> WallFollow:
    return WallFollow((
        OneWall(Side.RIGHT, D_W, 3.0, 1.0,
                Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.SWITCH_WALL)),
        OneWall(Side.RIGHT, D_W, 2.8, 0.8,
                Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.END_FOLLOW)),
    ))


def one_run(seed: int) -> tuple[list[float], list[str], list[tuple[int, int, int]], str]:
    profile = circular_profile()
    plan = Plan(RobotModel.from_profile(profile), requests=[request()])
    harness = Harness(world_of(WORLD), profile, plan, Pose2D(0.5, D_W + 0.3, 0.0),
                      HarnessConfig(seed=seed, timeout=90.0))
    durations: list[float] = []
    phases: list[str] = []
    counts: list[tuple[int, int, int]] = []
    while harness.time < harness.config.timeout:
        out = harness.step()
        obs = harness.last_observation
        assert obs is not None and obs.laser is not None and obs.sonar is not None
        durations.append(harness.last_step_duration)
        phases.append(out.phase)
        counts.append((obs.laser.segments.shape[0], obs.laser.points.shape[0],
                       int(obs.sonar.valid.sum())))
        if plan.status is not PlanStatus.RUNNING:
            break
    status = plan.reports[-1].status.value if plan.reports else plan.status.value
    return durations, phases, counts, status


def _scenario_file(name: str) -> Path:
    path = Path(name)
    return path if path.is_absolute() else HVL_SCENARIO.parent / path


def _plan_messages(actions: list[dict[str, Any]]) -> list[Any]:
    """``SbcAction`` messages from the scenario file's mappings."""
    from hilare_msgs.msg import SbcAction, SbcMoveLeg, SbcWall

    out = []
    for item in actions:
        fields = {k: (float(v) if isinstance(v, int) and not isinstance(v, bool) else v)
                  for k, v in item.items() if k not in ("legs", "walls")}
        legs = [SbcMoveLeg(**{k: float(v) for k, v in leg.items()})
                for leg in item.get("legs", [])]
        walls = [SbcWall(**{k: (float(v) if isinstance(v, (int, float)) else v)
                            for k, v in wall.items()}) for wall in item.get("walls", [])]
        out.append(SbcAction(legs=legs, walls=walls, **fields))
    return out


def mission_in_harness() -> dict[str, Any]:
    """The HVL scenario's plans in the ROS-free harness, timed on the wall clock."""
    from hilare_sbc.node import requests_from_msgs
    from hilare_sim.scenario_spec import load_scenario

    scenario = load_scenario(HVL_SCENARIO)
    profile = load_profile(_scenario_file(scenario.profile))
    plan_steps = [s for s in scenario.script if s.kind == "request" and s.request == "plan"]
    plan = Plan(RobotModel.from_profile(profile))
    for step in plan_steps:
        plan.append(requests_from_msgs(_plan_messages(step.args["actions"])),
                    task=str(step.args.get("task", "")))
    x, y, theta = scenario.start
    harness = Harness(World.from_yaml(_scenario_file(scenario.world)), profile, plan,
                      Pose2D(x, y, theta), HarnessConfig(seed=scenario.seed, timeout=900.0))
    started = time.perf_counter()
    result = harness.run()
    wall = time.perf_counter() - started
    end = result.end_pose
    return {
        "what": "HVL go + return (22 actions) in the ROS-free harness: sonar ring, laser, "
                "segmentation, Plan.step, kinematics and collision checks",
        "sim_time_s": result.duration,
        "wall_time_s": wall,
        "realtime_factor": result.duration / wall if wall > 0 else None,
        "actions": len(result.reports),
        "all_ok": result.statuses == ["DONE"] * len(plan),
        "collided": result.collided,
        "end_distance_to_a_m": math.hypot(end.x - x, end.y - y),
    }


def mission_through_ros() -> dict[str, Any]:
    """The HVL scenario through ROS in one process (fast mode), timed on the wall clock."""
    from hilare_sim.scenario import run_scenario
    from hilare_sim.scenario_spec import load_scenario

    result = run_scenario(load_scenario(HVL_SCENARIO))
    return {
        "what": "hilare_sbc/scenarios/sbc_hvl.yaml through ROS in one process: simulator, "
                "Loco, US, Laser and SBC stepped by InProcessSim (fast mode)",
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "realtime_factor": (result.sim_time / result.wall_time if result.wall_time > 0
                            else None),
        "passed": result.passed,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=6, help="timed runs (different seeds)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed runs first")
    parser.add_argument("--mission", choices=("none", "harness", "ros", "both"),
                        default=None, help="HVL mission timing (default: both; --quick: "
                        "harness)")
    parser.add_argument("--quick", action="store_true",
                        help="one run, no warm-up, the mission in the harness only")
    parser.add_argument("--json", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args()
    if args.quick:
        args.runs, args.warmup = 1, 0
    mission = args.mission or ("harness" if args.quick else "both")
    for k in range(args.warmup):
        one_run(1000 + k)
    durations: list[float] = []
    phases: list[str] = []
    counts: list[tuple[int, int, int]] = []
    statuses = []
    per_run = []
    for k in range(args.runs):
        run_durations, run_phases, run_counts, status = one_run(k)
        run_stats = summarize(run_durations)
        per_run.append({"p50_ms": run_stats["p50_ms"], "p99_ms": run_stats["p99_ms"]})
        durations += run_durations
        phases += run_phases
        counts += run_counts
        statuses.append(status)
    per_phase = {name: summarize([d for d, p in zip(durations, phases, strict=True) if p == name])
                 for name in sorted(set(phases))}
    inputs = np.array(counts, dtype=float)
    overall = summarize(durations)
    report = {
        "benchmark": "sbc_wall_follow_step",
        "what": "Plan.step of SBC_WALL_FOLLOW (WC-1 chain with clutter), 32 sonars + laser "
                "segments",
        "step": overall,
        "per_phase": per_phase,
        "inputs_per_step": {
            "laser_segments_mean": float(inputs[:, 0].mean()),
            "laser_segments_max": int(inputs[:, 0].max()),
            "laser_points_mean": float(inputs[:, 1].mean()),
            "sonar_valid_echoes_mean": float(inputs[:, 2].mean()),
            "sonars": 32,
        },
        "runs": args.runs,
        "per_run": per_run,
        "final_replies": statuses,
        "target_p99_ms": TARGET_P99_MS,
        "meets_target": bool(overall["p99_ms"] is not None
                             and overall["p99_ms"] <= TARGET_P99_MS),
        "machine": machine_info(),
    }
    missions: dict[str, Any] = {}
    if mission in ("harness", "both"):
        missions["harness"] = mission_in_harness()
    if mission in ("ros", "both"):
        missions["ros_in_process"] = mission_through_ros()
    if missions:
        report["hvl_mission"] = missions
    text = json.dumps(report, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
