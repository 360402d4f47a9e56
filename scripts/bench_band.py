#!/usr/bin/env python3
"""Benchmark the Band core: bubble band updates, Bézier fit + parameterisation, controller steps.

Method. One process, ``time.perf_counter`` per call after a warm-up; p50, p99 and min in
milliseconds (the machine is a shared VM: judge on the p50, compare ratios within one run),
and the p50/p99 of the same calls' thread CPU time (``cpu_*_ms``: without the waits for a
core when other processes load the machine).

1. **band update**: :meth:`BubbleBand.update` for bands of 20, 50 and 100 bubbles, with the
   Reeds–Shepp metric (R = 0.5 m, Hilare2's footprint radius as obstacle growth) and with the
   diff-drive metric (Hilare2's footprint). The band lies along a straight corridor 3 m wide
   (walls plus a crate every 4 m on alternate sides, 4 + 4·k segments), centres 1.2 m apart, so
   that insertion and deletion leave the count steady. Targets: p99 ≤ 2 ms at 50 bubbles,
   growth about linear (p50 ratio 100/50 ≈ 2).
2. **Bézier + timing**: :func:`approximate_piece` then :func:`parameterize` (3-spline, p = 0.5;
   and cubic) of random arcs (R = 1, 0.2-1.5 rad, 4- and 6-point) and segments (0.3-3 m), from
   a random start speed (0-0.2 m/s) to rest, Hilare2's limits; a piece too short to stop from
   that speed is refused (counted) and timed rest to rest, both calls included. Target ≤ 1 ms
   per piece.
3. **controller step**: one committing :meth:`ExecutionController.step` on the digest's T7.3
   path (look-ahead included).

Before them, the first Reeds–Shepp metric calls of the process are timed once
(``reeds_shepp_kernels_first_calls``: compiling the numba kernels, or loading them from their
cache); every timed section starts with warm-up calls.

Prints one JSON document on stdout. ``--quick`` for fewer calls.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Optional

import numpy as np
from shapely.geometry import box

REPO = Path(__file__).resolve().parents[1]
for sub in ("hilare_band", "src/hilare"):
    sys.path.insert(0, str(REPO / sub))

from hilare.models.kinematics import KinematicLimits  # noqa: E402
from hilare.models.robot import load_profile  # noqa: E402
from hilare_band.bezier import Approximation, approximate_piece  # noqa: E402
from hilare_band.bubble_band import BubbleBand, BubbleBandParams  # noqa: E402
from hilare_band.execution import ControllerParams, ExecutionController  # noqa: E402
from hilare_band.metrics import BubbleMetric, DiffDriveMetric, ReedsSheppMetric  # noqa: E402
from hilare_band.obstacles import ObstacleSet  # noqa: E402
from hilare_band.pieces import PathPiece, PieceKind  # noqa: E402
from hilare_band.timing import (  # noqa: E402
    CurveGeometry,
    InfeasibleTimingError,
    TimingLaw,
    TimingOptions,
    parameterize,
)

MS = 1000.0
SPACING = 1.2


def summarize(samples: Sequence[float], cpu: Optional[Sequence[float]] = None
              ) -> dict[str, Any]:
    """n, p50, p99, min, mean in milliseconds; with ``cpu`` (the same calls' thread CPU
    times [s]) also their p50 and p99: on a loaded machine the wall time includes the waits
    for a core, the CPU time much less so."""
    arr = np.asarray(samples, dtype=float) * MS
    out = {
        "n": int(arr.size),
        "p50_ms": round(float(np.percentile(arr, 50)), 4),
        "p99_ms": round(float(np.percentile(arr, 99)), 4),
        "min_ms": round(float(arr.min()), 4),
        "mean_ms": round(float(arr.mean()), 4),
    }
    if cpu is not None:
        cpu_ms = np.asarray(cpu, dtype=float) * MS
        out["cpu_p50_ms"] = round(float(np.percentile(cpu_ms, 50)), 4)
        out["cpu_p99_ms"] = round(float(np.percentile(cpu_ms, 99)), 4)
    return out


def timed(call: Callable[[], object], repeats: int, warmup: int = 3) -> list[float]:
    """Durations [s] of ``repeats`` calls after ``warmup`` calls."""
    return timed_with_cpu(call, repeats, warmup)[0]


def timed_with_cpu(call: Callable[[], object], repeats: int, warmup: int = 3
                   ) -> tuple[list[float], list[float]]:
    """Wall and thread CPU durations [s] of ``repeats`` calls after ``warmup`` calls."""
    for _ in range(warmup):
        call()
    wall, cpu = [], []
    for _ in range(repeats):
        c0 = time.thread_time()
        t0 = time.perf_counter()
        call()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return wall, cpu


WIDTH = 2.8
"""Corridor width [m]: free radius ≈ 1.1 m on the axis in both metrics, so 1.2 m spacing
neither inserts (d >= r_i + r_j − ε_c) nor deletes (d(p_{i−1}, p_{i+1}) <= r + r − ε_o)."""
CRATES = 10


def corridor(bubbles: int) -> tuple[ObstacleSet, np.ndarray]:
    """A straight corridor with ``CRATES`` small crates along its walls (a fixed number of
    segments, whatever the length) and ``bubbles`` centres along its axis."""
    length = SPACING * (bubbles - 1) + 4.0
    walls = ObstacleSet.from_segments([[0.0, 0.0], [0.0, WIDTH]],
                                      [[length, 0.0], [length, WIDTH]])
    xs_crates = np.linspace(2.0, length - 2.0, CRATES)
    crates = [box(x, 0.0, x + 0.3, 0.2) if k % 2 == 0 else box(x, WIDTH - 0.2, x + 0.3, WIDTH)
              for k, x in enumerate(xs_crates)]
    obstacles = walls.merged(ObstacleSet.from_polygons(crates))
    xs = 2.0 + SPACING * np.arange(bubbles)
    centres = np.column_stack([xs, np.full(bubbles, 0.5 * WIDTH), np.zeros(bubbles)])
    return obstacles, centres


def bench_band(metric_name: str, metric: BubbleMetric, params: BubbleBandParams,
               sizes: Sequence[int], repeats: int) -> dict[str, Any]:
    """Update cost at each band size."""
    out: dict[str, Any] = {}
    for n in sizes:
        obstacles, centres = corridor(n)
        band = BubbleBand(centres, metric, obstacles, params)
        samples, cpu = timed_with_cpu(band.update, repeats)
        out[str(n)] = {**summarize(samples, cpu), "bubbles_after": band.size,
                       "status_after": band.status.value,
                       "segments": len(metric.prepare(obstacles))}
    p50 = {k: v["p50_ms"] for k, v in out.items()}
    if "50" in p50 and "100" in p50 and p50["50"]:
        out["growth_100_over_50"] = round(p50["100"] / p50["50"], 3)
    if "20" in p50 and "50" in p50 and p50["20"]:
        out["growth_50_over_20"] = round(p50["50"] / p50["20"], 3)
    out["metric"] = metric_name
    return out


def random_pieces(rng: np.random.Generator, count: int) -> list[PathPiece]:
    """Random arcs and segments from random starts."""
    pieces = []
    for k in range(count):
        start = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)])
        if k % 3 == 0:
            pieces.append(PathPiece(PieceKind.STRAIGHT, start, float(rng.uniform(0.3, 3.0))))
        else:
            kind = PieceKind.LEFT if k % 2 else PieceKind.RIGHT
            pieces.append(PathPiece(kind, start, float(rng.uniform(0.2, 1.5)), 1.0))
    return pieces


def bench_bezier(repeats: int, seed: int = 1) -> dict[str, Any]:
    """Fit + parameterisation per piece."""
    profile = load_profile("hilare2")
    limits = profile.limits
    rng = np.random.default_rng(seed)
    pieces = random_pieces(rng, repeats)
    speeds = rng.uniform(0.0, 0.2, repeats)
    out: dict[str, Any] = {}
    for approximation in Approximation:
        for law in (TimingLaw.SPLINE3, TimingLaw.POLYNOMIAL):
            options = TimingOptions(law=law)
            samples, cpu = [], []
            refused = 0
            for piece, v0 in zip(pieces, speeds, strict=True):
                c0 = time.thread_time()
                t0 = time.perf_counter()
                for curve in approximate_piece(piece, approximation):
                    try:
                        parameterize(CurveGeometry(curve), float(v0), 0.0, limits, options)
                    except InfeasibleTimingError:
                        # too short to stop from v0: the call (search included) still counts,
                        # then rest to rest
                        refused += 1
                        parameterize(CurveGeometry(curve), 0.0, 0.0, limits, options)
                samples.append(time.perf_counter() - t0)
                cpu.append(time.thread_time() - c0)
            out[f"{approximation.value}_{law.value}"] = {**summarize(samples, cpu),
                                                         "refused_start_speed": refused}
    return out


def t73_path() -> list[PathPiece]:
    """S⁺ 3 m, L⁺ π/2, S⁺ 2 m, cusp, R⁻ π/3, S⁻ 1 m (R = 1)."""
    out, cur = [], np.zeros(3)
    for kind, length in [(PieceKind.STRAIGHT, 3.0), (PieceKind.LEFT, math.pi / 2),
                         (PieceKind.STRAIGHT, 2.0), (PieceKind.RIGHT, -math.pi / 3),
                         (PieceKind.STRAIGHT, -1.0)]:
        piece = PathPiece(kind, cur, length, 1.0 if kind is not PieceKind.STRAIGHT else math.inf)
        out.append(piece)
        cur = piece.end
    return out


def bench_controller(repeats: int) -> dict[str, Any]:
    """One committing controller step from rest on the T7.3 path."""
    limits = KinematicLimits(0.5, 0.6, 1.0, 0.6)
    path = t73_path()

    def step() -> None:
        ExecutionController(ControllerParams(limits)).step(path, 0.0)

    return summarize(*timed_with_cpu(step, repeats))


def first_kernel_calls() -> dict[str, Any]:
    """Seconds of the first Reeds–Shepp metric calls of the process: compiling the numba
    kernels (no cache yet) or loading them from ``__pycache__``. Run before the sections, so
    that no timed call includes it (their warm-up calls would absorb it anyway)."""
    metric = ReedsSheppMetric(0.5, body_radius=0.3)
    obstacles, centres = corridor(5)
    prepared = metric.prepare(obstacles)
    t0 = time.perf_counter()
    metric.distance_gradients(centres[:-1], centres[1:], np.ones((4, 3), dtype=bool),
                              np.ones((4, 3), dtype=bool), known=np.ones(2))
    paths = metric.shortest_paths(centres[:-1], centres[1:])
    metric.interpolate_paths(paths, 0.5)
    metric.free_radius(centres, prepared)
    metric.distance(centres[:-1], centres[1:])
    return {"seconds": round(time.perf_counter() - t0, 3),
            "numba_cache_dir": os.environ.get("NUMBA_CACHE_DIR", "__pycache__")}


def machine() -> dict[str, Any]:
    """Where this ran."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__, "cpu_count": os.cpu_count(), "loadavg": load}


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the three sections and print the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--quick", action="store_true", help="fewer calls")
    args = parser.parse_args(argv)
    repeats = 30 if args.quick else 150
    profile = load_profile("hilare2")
    sizes = (20, 50, 100)
    rs = ReedsSheppMetric.for_profile(profile, 0.5)
    rs_params = BubbleBandParams.for_turning_radius(0.5, influence_distance=1.5)
    dd = DiffDriveMetric.for_profile(profile)
    dd_params = BubbleBandParams(influence_distance=1.0, connection_margin=0.02,
                                 overlap_margin=0.1)
    first = first_kernel_calls()
    result = {
        "machine": machine(),
        "reeds_shepp_kernels_first_calls": first,
        "band_update_reeds_shepp": bench_band("reeds_shepp", rs, rs_params, sizes, repeats),
        "band_update_diff_drive": bench_band("diff_drive", dd, dd_params, sizes, repeats),
        "bezier_fit_and_timing_per_piece": bench_bezier(repeats),
        "controller_step": bench_controller(max(10, repeats // 5)),
        "targets": {"band_update_p99_ms_at_50": 2.0, "bezier_per_piece_ms": 1.0},
    }
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
