#!/usr/bin/env python3
"""Benchmark Pilo's core: ``parameterise`` and ``setpoints`` for two polylines.

Cases:

1. **p1**: the T-shaped polyline ``(0,0)→(6,0)→(9,3)→(13,3)`` of Avoid scenario P1 (digest
   ``seed-part1-avoid.md`` §5), blended with clothoids at ``corner_radius`` 0.5 m.
2. **random50**: a seeded random polyline of 50 interior corners (legs 0.5-4 m, deflections
   uniform in ±2.5 rad: sharp corners get blends of reduced radius).

Hilare2's limits (v 0.4 m/s, ω 0.8 rad/s, a 0.3 m/s², α 0.6 rad/s²), ``dt`` 0.05 s. Each
repetition times ``trajectory_from_poses`` (build), ``parameterise``, ``setpoints(dt)`` and one
``setpoint_at`` at a random time separately with ``time.perf_counter``; the cases are
interleaved call by call after a warm-up. Durations in ms (p50, p99, min over the repetitions).

Usage::

    scripts/run.sh python scripts/bench_pilo.py [--repeats N] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from bench_common import JsonDict, machine_info, summarize

from hilare.models.kinematics import KinematicLimits
from hilare.pilo.core import parameterise, trajectory_from_poses

SEED = 20240611
LIMITS = KinematicLimits(v_max=0.4, w_max=0.8, a_max=0.3, alpha_max=0.6)
DT = 0.05
CORNER_RADIUS = 0.5
P1 = np.array([(0.0, 0.0), (6.0, 0.0), (9.0, 3.0), (13.0, 3.0)])
RANDOM_CORNERS = 50
LEG_RANGE = (0.5, 4.0)  # [m]
MAX_DEFLECTION = 2.5  # [rad]
WARM_UP = 3


def random_polyline(corners: int, rng: np.random.Generator) -> np.ndarray:
    """A polyline of ``corners`` interior vertices, random legs and deflections."""
    headings = np.cumsum(np.concatenate([[0.0], rng.uniform(-MAX_DEFLECTION, MAX_DEFLECTION,
                                                            corners)]))
    legs = rng.uniform(*LEG_RANGE, corners + 1)
    steps = np.stack([legs * np.cos(headings), legs * np.sin(headings)], axis=1)
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


def measure(points: np.ndarray, fraction: float) -> dict[str, float]:
    """One repetition: seconds spent in each stage; one ``setpoint_at`` (the node's per-period
    call) at ``fraction`` of the duration."""
    t0 = time.perf_counter()
    traj = trajectory_from_poses(points, corner_radius=CORNER_RADIUS)
    t1 = time.perf_counter()
    timed = parameterise(traj, LIMITS, dt=DT)
    t2 = time.perf_counter()
    timed.setpoints(DT)
    t3 = time.perf_counter()
    timed.setpoint_at(fraction * timed.duration)
    t4 = time.perf_counter()
    return {"build": t1 - t0, "parameterise": t2 - t1, "setpoints": t3 - t2,
            "parameterise+setpoints": t3 - t1, "setpoint_at": t4 - t3}


def describe(points: np.ndarray) -> JsonDict:
    traj = trajectory_from_poses(points, corner_radius=CORNER_RADIUS)
    timed = parameterise(traj, LIMITS, dt=DT)
    kinds: dict[str, int] = {}
    for piece in traj.pieces:
        kinds[type(piece).__name__] = kinds.get(type(piece).__name__, 0) + 1
    return {
        "vertices": int(points.shape[0]),
        "length_m": traj.length,
        "pieces": kinds,
        "duration_s": timed.duration,
        "setpoints": math.ceil(timed.duration / DT) + 1,
        "lower_bound_duration_s": traj.length / LIMITS.v_max + LIMITS.v_max / LIMITS.a_max,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--json", type=Path, help="also write the result to this file")
    args = parser.parse_args()
    rng = np.random.default_rng(SEED)
    cases = {"p1": P1, "random50": random_polyline(RANDOM_CORNERS, rng)}
    samples: dict[str, dict[str, list[float]]] = {name: {} for name in cases}
    for repeat in range(WARM_UP + args.repeats):
        for name, points in cases.items():  # interleaved: both cases see the same load
            result = measure(points, float(rng.uniform()))
            if repeat >= WARM_UP:
                for stage, seconds in result.items():
                    samples[name].setdefault(stage, []).append(seconds)
    report: JsonDict = {
        "machine": machine_info(),
        "limits": LIMITS.__dict__,
        "dt_s": DT,
        "corner_radius_m": CORNER_RADIUS,
        "repeats": args.repeats,
        "cases": {
            name: {
                "trajectory": describe(points),
                **{stage: {k: v for k, v in summarize(values).items()
                           if k in ("n", "p50_ms", "p99_ms", "min_ms")}
                   for stage, values in samples[name].items()},
            }
            for name, points in cases.items()
        },
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
