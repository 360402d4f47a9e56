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

    scripts/run.sh python scripts/bench_sbc.py [--runs 6] [--warmup 1]
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np
from bench_common import machine_info, summarize

from hilare.models.geometry import Pose2D
from hilare_sbc.body import RobotModel
from hilare_sbc.harness import Harness, HarnessConfig, circular_profile, world_of
from hilare_sbc.plan import Plan, PlanStatus
from hilare_sbc.status import Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

D_W = 0.34
TARGET_P99_MS = 1.0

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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=6, help="timed runs (different seeds)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed runs first")
    args = parser.parse_args()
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
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
