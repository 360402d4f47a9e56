#!/usr/bin/env python3
"""Benchmark the range models, US_VIR, the simulator's real-time factor, and ir-sim's lidar.

Method. Everything but ir-sim runs in this process, in one run, so that every ratio compares
costs measured under the same machine load (the machine is a shared 2-core VM: absolute
numbers move by up to 2x between runs, ratios much less). Durations are
``time.perf_counter`` per call; the cases of one table are measured **interleaved**, call by
call (A, B, A, B...), after a warm-up, and reported as p50, p99 and min over all calls.
Targets are judged on the p50; the load average is printed at start and end.

1. **laser**: :func:`hilare.models.raycast.cast` of 361 beams over 180° from one origin,
   ``max_range`` 8 m, against 200 random segments (seeded: centres uniform in a 16 m square
   around the origin, lengths 0.2-1.5 m, random headings; a frozen :class:`SegmentSet`, as
   :meth:`World.segments` hands out, so the caster's per-set arrays are cached); and a full
   :meth:`LaserModel.scan` (cast + noise + REP-117 encoding) of the ``hilare2`` laser in the
   shipped ``lab`` world, cycling over free poses. Target: cast ≤ 0.5 ms.
2. **sonar**: :meth:`SonarRing.fire` of the 32 cones (5 rays each, Simult, noise on) in ``lab``
   and against the 200 random segments. Target ≤ 0.3 ms.
3. **segmentation**: :func:`segment_scan` of 361-beam noisy scans of ``empty_room`` (simulated by
   :meth:`LaserModel.scan` from 16 poses, out-of-range beams as NaN like the Laser module).
   Target ≤ 1 ms.
4. **US_VIR**: :meth:`VirtualSensors.sonar_ranges` in POLYGON and BITMAP mode (5 cm cells) in
   worlds of 10 and 1000 known segments: the ``empty_room`` walls, four tiny markers at the
   corners of a fixed 14 m x 13 m area (so the bitmap has the same extent in every world) and
   random clutter segments, either all **outside** the room (the ring sees the same room: the
   readings must not change) or **mixed** (10 % short segments inside the room, none within
   1.2 m of the robot: the ring then sees more, so this is not a pure map-size effect). Pass
   when the bitmap p50 grows by less than 1.25x from 10 to 1000 segments (flat within the
   noise of a p50 here) while the polygon p50 grows by more than 1.5x.
5. **simulator**: real-time factor (simulated seconds per wall second) of
   :class:`hilare_sim.inprocess.InProcessSim` in fast mode with Loco, US and Laser, the robot
   doing Loco ``move`` 1 m / ``turn`` 90° requests until ``--sim-seconds`` have passed (best
   and median of several fresh runs); of the bare simulator core (``Simulator.step`` with a
   scripted command, the laser scan, the sonar cycle and the truth clearance when due, no
   ROS). Target in-process ≥ 10x (stretch 20x). The in-process wall time is split by timing
   wrappers (core, SimNode message building and publishing, executor passes, callbacks), with
   the number of steps that spun the executor at all (a step that published nothing and made
   no timer due is skipped), and a separate run under cProfile gives the top functions by
   ``tottime``. A diagnostic run with rclpy's stock ``SingleThreadedExecutor`` in place of
   ``InProcessSim``'s ``SteppingExecutor`` (patched in this process only) shows what the
   stepping executor buys: whole passes without a wait set per handler, a subscription's
   whole queue per handler, the QoS event handlers left out of the wait sets.
6. **ir-sim**: the same worlds (``empty_room``, ``lab``: open chains as ir-sim ``linestring``,
   solids as ``polygon`` obstacles), a diff-drive robot with the Hilare2 rectangle and a 180°
   ``lidar2d`` of 361 beams at the laser mount, in a child process run by
   ``.venv-bench/bin/python scripts/bench_irsim.py`` (see that file; ``.venv-bench`` comes from
   ``scripts/setup_bench_irsim.sh``). ir-sim's cost per scan (``lidar.step``) and its
   real-time factor over ``env.step`` (10 Hz steps, render off) are compared with our
   :meth:`LaserModel.scan` at the same pose, measured just before and after the child.
   Target: ours ≥ 20x cheaper per scan. ``max |Δ|`` checks that both see the same world.

Usage::

    scripts/run.sh python scripts/bench_models.py [--quick] [--json OUT]
        [--only laser sonar segmentation usvir sim irsim] [--sim-seconds S]
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import json
import math
import os
import pstats
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import wraps
from pathlib import Path
from typing import Any, Optional

import numpy as np
from bench_common import (
    JsonDict,
    fmt,
    isolated_env,
    machine_info,
    markdown_table,
    ratio,
    read_json,
    start_child,
    summarize,
    tail,
    wait_child,
)

from hilare.models.geometry import Pose2D
from hilare.models.raycast import cast
from hilare.models.robot import RobotProfile, load_profile
from hilare.models.segmentation import segment_scan
from hilare.models.sensors import LaserModel, SonarRing
from hilare.models.world import SegmentSet, World

ROOT = Path(__file__).resolve().parent.parent
BENCH_PYTHON = ROOT / ".venv-bench" / "bin" / "python"
IRSIM_CHILD = Path(__file__).resolve().parent / "bench_irsim.py"
SECTIONS = ("laser", "sonar", "segmentation", "usvir", "sim", "irsim")
SEED = 20240611

LASER_BEAMS = 361
RANDOM_SEGMENTS = 200
RANDOM_HALF_SIZE = 8.0  # [m] the random segments' centres lie in [-8, 8]²
LASER_RANGE = 8.0
TARGET_CAST_MS = 0.5
TARGET_SONAR_MS = 0.3
TARGET_SEGMENT_MS = 1.0
TARGET_RTF = 10.0
STRETCH_RTF = 20.0
TARGET_IRSIM_RATIO = 20.0
USVIR_BITMAP_MAX_GROWTH = 1.25  # "does not grow": within the run-to-run noise of a p50
USVIR_POLYGON_MIN_GROWTH = 1.5  # "grows": clearly more than that noise
USVIR_SIZES = (10, 1000)
USVIR_AREA = (-4.0, -4.0, 10.0, 9.0)  # fixed extent of every US_VIR world [m]
ROOM = (6.0, 5.0)  # empty_room
ROBOT_START = (1.5, 2.5, 0.0)  # in empty_room, as in tests/test_base_chain.py
CLEAR_RADIUS = 1.2  # [m] no inside clutter this close to the robot
IRSIM_TIMEOUT_S = 600.0
MOTION_TIMEOUT_S = 30.0  # [s] simulated, for one Loco move or turn
MS = 1000.0
WAIT_SETS = "executor wait sets"

LAB_POSES = ((1.5, 1.0, 0.0), (10.5, 1.0, math.pi), (2.0, 3.5, 0.5), (3.0, 7.0, -0.7),
             (8.0, 3.5, 1.2), (10.5, 6.5, -2.5), (5.0, 1.0, 0.0), (7.5, 6.0, math.pi / 2))
"""Free poses of the ``lab`` world (corridor, room A, room B)."""


@dataclass(frozen=True)
class Config:
    """Repetitions of every measure."""

    reps_fast: int  # calls per case, sub-millisecond cases
    reps_slow: int  # calls per case, millisecond cases
    warmup: int
    sim_seconds: float
    sim_runs: int
    profile_seconds: float
    core_runs: int
    irsim_scans: int
    irsim_steps: int
    irsim_blocks: int


def make_config(args: argparse.Namespace) -> Config:
    """The repetitions for ``--quick`` or the default mode."""
    if args.quick:
        cfg = Config(reps_fast=300, reps_slow=100, warmup=30, sim_seconds=10.0, sim_runs=1,
                     profile_seconds=5.0, core_runs=2, irsim_scans=300, irsim_steps=200,
                     irsim_blocks=2)
    else:
        cfg = Config(reps_fast=3000, reps_slow=600, warmup=200, sim_seconds=20.0, sim_runs=3,
                     profile_seconds=10.0, core_runs=3, irsim_scans=2000, irsim_steps=1000,
                     irsim_blocks=3)
    if args.sim_seconds is not None:
        cfg = Config(**{**cfg.__dict__, "sim_seconds": float(args.sim_seconds)})
    return cfg


# --- measuring ----------------------------------------------------------------------------------
def interleaved(cases: Mapping[str, Callable[[], object]], reps: int, warmup: int
                ) -> dict[str, list[float]]:
    """Durations [s] of ``reps`` calls of every case, called in turn (A, B, A, B...)."""
    for _ in range(warmup):
        for fn in cases.values():
            fn()
    samples: dict[str, list[float]] = {name: [] for name in cases}
    gc.collect()
    clock = time.perf_counter
    for _ in range(reps):
        for name, fn in cases.items():
            t0 = clock()
            fn()
            samples[name].append(clock() - t0)
    return samples


def cycler(items: Sequence[Any]) -> Callable[[], Any]:
    """A function returning the items in turn, forever."""
    state = {"i": 0}

    def nxt() -> Any:
        i = state["i"]
        state["i"] = (i + 1) % len(items)
        return items[i]
    return nxt


def ranges_of(sensors: Any, poses: Callable[[], Pose2D]) -> Callable[[], object]:
    """A call of ``sensors.sonar_ranges`` from the next pose."""
    return lambda: sensors.sonar_ranges(poses(), None)


def scan_of(laser: LaserModel, segs: SegmentSet, pose: Pose2D, rng: np.random.Generator
            ) -> Callable[[], object]:
    """A call of ``laser.scan`` of ``segs`` from ``pose``."""
    return lambda: laser.scan(segs, pose, rng)


def verdict(ok: Optional[bool]) -> str:
    """PASS, MISS or - (not measured)."""
    return "-" if ok is None else ("PASS" if ok else "MISS")


def at_most(stats: JsonDict, target_ms: float) -> bool:
    """The p50 is within the target."""
    return bool(stats["p50_ms"] is not None and stats["p50_ms"] <= target_ms)


# --- worlds -------------------------------------------------------------------------------------
def random_segments(n: int, rng: np.random.Generator) -> SegmentSet:
    """``n`` random segments around the origin, frozen (see the module docstring)."""
    centres = rng.uniform(-RANDOM_HALF_SIZE, RANDOM_HALF_SIZE, size=(n, 2))
    half = 0.5 * rng.uniform(0.2, 1.5, size=n)
    heading = rng.uniform(0.0, math.pi, size=n)
    d = np.stack([np.cos(heading), np.sin(heading)], axis=1) * half[:, None]
    return SegmentSet.from_arrays(centres - d, centres + d).read_only()


def usvir_world(n_segments: int, inside_share: float, rng: np.random.Generator) -> World:
    """``empty_room``'s walls, four corner markers of ``USVIR_AREA`` and random clutter."""
    w, h = ROOM
    obstacles: list[JsonDict] = [
        {"type": "segment", "points": [[0.0, 0.0], [w, 0.0]]},
        {"type": "segment", "points": [[w, 0.0], [w, h]]},
        {"type": "segment", "points": [[w, h], [0.0, h]]},
        {"type": "segment", "points": [[0.0, h], [0.0, 0.0]]},
    ]
    x0, y0, x1, y1 = USVIR_AREA
    for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        obstacles.append({"type": "segment", "points": [[cx, cy], [cx + 0.01, cy]]})
    clutter = n_segments - len(obstacles)
    inside = round(clutter * inside_share)
    rx, ry = ROBOT_START[0], ROBOT_START[1]
    while inside > 0:
        c = rng.uniform([0.2, 0.2], [w - 0.2, h - 0.2])
        if math.hypot(c[0] - rx, c[1] - ry) < CLEAR_RADIUS:
            continue
        a, length = rng.uniform(0.0, math.pi), rng.uniform(0.05, 0.2)
        d = 0.5 * length * np.array([math.cos(a), math.sin(a)])
        obstacles.append({"type": "segment", "points": [(c - d).tolist(), (c + d).tolist()]})
        inside -= 1
        clutter -= 1
    while clutter > 0:
        c = rng.uniform([x0 + 0.5, y0 + 0.5], [x1 - 0.5, y1 - 0.5])
        a, length = rng.uniform(0.0, math.pi), rng.uniform(0.1, 1.0)
        d = 0.5 * length * np.array([math.cos(a), math.sin(a)])
        p, q = c - d, c + d
        if min(p[0], q[0]) < w + 0.1 and max(p[0], q[0]) > -0.1 and \
                min(p[1], q[1]) < h + 0.1 and max(p[1], q[1]) > -0.1:
            continue  # touches the room: outside clutter only
        obstacles.append({"type": "segment", "points": [p.tolist(), q.tolist()]})
        clutter -= 1
    for i, obs in enumerate(obstacles):
        obs["name"] = f"s{i}"
    return World.from_dict({"name": f"usvir_{n_segments}", "obstacles": obstacles})


# --- 1-3: range models and segmentation -----------------------------------------------------------
def bench_range_models(cfg: Config, profile: RobotProfile, sections: Sequence[str]) -> JsonDict:
    """Sections 1-3, interleaved in one table."""
    rng = np.random.default_rng(SEED)
    segs200 = random_segments(RANDOM_SEGMENTS, rng)
    lab = World.from_yaml("lab")
    lab_segs = lab.segments()
    laser = LaserModel(profile.laser)
    ring = SonarRing.from_profile(profile)
    beam_angles = np.linspace(-math.pi / 2, math.pi / 2, LASER_BEAMS)
    origin = np.zeros(2)
    lab_pose = cycler([Pose2D(*p) for p in LAB_POSES])
    noise = np.random.default_rng(SEED + 1)
    room = World.from_yaml("empty_room")
    room_scans = []
    for k in range(16):
        pose = Pose2D(1.2 + 0.2 * (k % 4), 1.5 + 0.5 * (k // 4), -0.6 + 0.08 * k)
        r32, _ = laser.scan(room.segments(), pose, noise)
        r = np.asarray(r32, dtype=np.float64)
        spec = profile.laser
        r = np.where((r < spec.range_min) | (r > spec.range_max), np.nan, r)
        room_scans.append(r)
    scan_of = cycler(room_scans)
    angles = laser.angles
    cases: dict[str, Callable[[], object]] = {}
    if "laser" in sections:
        cases["laser cast 361 beams x 200 random segments"] = (
            lambda: cast(origin, beam_angles, segs200, LASER_RANGE))
        cases[f"LaserModel.scan, lab ({len(lab_segs)} segments)"] = (
            lambda: laser.scan(lab_segs, lab_pose(), noise))
    if "sonar" in sections:
        cases[f"SonarRing.fire 32 cones, lab ({len(lab_segs)} segments)"] = (
            lambda: ring.fire(lab_segs, lab_pose(), noise))
        cases["SonarRing.fire 32 cones x 200 random segments"] = (
            lambda: ring.fire(segs200, Pose2D(0.0, 0.0, 0.3), noise))
    if "segmentation" in sections:
        cases["segment_scan 361-beam noisy room scan"] = lambda: segment_scan(angles, scan_of())
    if not cases:
        return {}
    targets = {
        "laser cast 361 beams x 200 random segments": TARGET_CAST_MS,
        "SonarRing.fire 32 cones x 200 random segments": TARGET_SONAR_MS,
        f"SonarRing.fire 32 cones, lab ({len(lab_segs)} segments)": TARGET_SONAR_MS,
        "segment_scan 361-beam noisy room scan": TARGET_SEGMENT_MS,
    }
    samples = interleaved(cases, cfg.reps_fast, cfg.warmup)
    found = [len(segment_scan(angles, s).segments) for s in room_scans]
    rows: list[JsonDict] = []
    for name, vals in samples.items():
        stats = summarize(vals)
        target = targets.get(name)
        rows.append({"case": name, **stats, "target_ms": target,
                     "pass": None if target is None else at_most(stats, target)})
    return {"rows": rows, "segments_found_per_room_scan": [min(found), max(found)]}


def table_range_models(res: JsonDict) -> str:
    """Markdown of sections 1-3."""
    rows = [[r["case"], str(r["n"]), fmt(r["p50_ms"], ".3f"), fmt(r["p99_ms"], ".3f"),
             fmt(r["min_ms"], ".3f"), "-" if r["target_ms"] is None else f"≤ {r['target_ms']:g}",
             verdict(r["pass"])] for r in res["rows"]]
    return markdown_table(["case", "calls", "p50 ms", "p99 ms", "min ms", "target ms (p50)",
                           "verdict"], rows)


# --- 4: US_VIR ------------------------------------------------------------------------------------
def bench_usvir(cfg: Config, profile: RobotProfile) -> JsonDict:
    """Section 4: polygon vs bitmap at 10 and 1000 segments, clutter outside or mixed."""
    from hilare.us_vir.core import BITMAP, POLYGON, VirtualSensors

    rng = np.random.default_rng(SEED + 2)
    poses = cycler([Pose2D(ROBOT_START[0] + dx, ROBOT_START[1], th)
                    for dx, th in ((0.0, 0.0), (0.1, 0.4), (-0.1, -0.4), (0.05, 1.0))])
    cases: dict[str, Callable[[], object]] = {}
    meta: dict[str, JsonDict] = {}
    for layout, share in (("outside", 0.0), ("mixed", 0.1)):
        for n in USVIR_SIZES:
            world = usvir_world(n, share, rng)
            poly = VirtualSensors(world, profile)
            poly.set_mode(POLYGON)
            bmp = VirtualSensors(world, profile)
            t0 = time.perf_counter()
            bmp.set_mode(BITMAP)
            build_ms = (time.perf_counter() - t0) * MS
            assert bmp.raster is not None
            pose0 = Pose2D(*ROBOT_START)
            a = poly.sonar_ranges(pose0, None)
            b = bmp.sonar_ranges(pose0, None)
            both = np.isfinite(a) & np.isfinite(b)
            key = f"{layout}/{n}"
            meta[key] = {
                "layout": layout, "segments": len(world.segments()),
                "grid": list(bmp.raster.shape), "bitmap_build_ms": build_ms,
                "max_abs_diff_m": float(np.max(np.abs(a[both] - b[both]))) if both.any() else None,
                "finite_mismatch": int(np.sum(np.isfinite(a) != np.isfinite(b))),
            }
            cases[f"{key}/polygon"] = ranges_of(poly, poses)
            cases[f"{key}/bitmap"] = ranges_of(bmp, poses)
    samples = interleaved(cases, cfg.reps_slow, max(10, cfg.warmup // 10))
    rows = []
    for key, m in meta.items():
        pol = summarize(samples[f"{key}/polygon"])
        bit = summarize(samples[f"{key}/bitmap"])
        rows.append({**m, "polygon": pol, "bitmap": bit,
                     "polygon_over_bitmap": ratio(pol["p50_ms"], bit["p50_ms"])})
    growth = {}
    for layout in ("outside", "mixed"):
        lo, hi = (next(r for r in rows if r["layout"] == layout and r["segments"] == n)
                  for n in USVIR_SIZES)
        g_pol = ratio(hi["polygon"]["p50_ms"], lo["polygon"]["p50_ms"])
        g_bit = ratio(hi["bitmap"]["p50_ms"], lo["bitmap"]["p50_ms"])
        growth[layout] = {
            "polygon_growth": g_pol, "bitmap_growth": g_bit,
            "pass": bool(g_pol is not None and g_bit is not None
                         and g_bit < USVIR_BITMAP_MAX_GROWTH and g_pol > USVIR_POLYGON_MIN_GROWTH),
        }
    return {"rows": rows, "growth": growth, "calls": cfg.reps_slow}


def table_usvir(res: JsonDict) -> str:
    """Markdown of section 4."""
    rows = []
    for r in res["rows"]:
        rows.append([r["layout"], str(r["segments"]), "x".join(map(str, r["grid"])),
                     fmt(r["polygon"]["p50_ms"], ".3f"), fmt(r["polygon"]["p99_ms"], ".3f"),
                     fmt(r["bitmap"]["p50_ms"], ".3f"), fmt(r["bitmap"]["p99_ms"], ".3f"),
                     fmt(r["polygon_over_bitmap"]), fmt(r["bitmap_build_ms"], ".1f"),
                     fmt(r["max_abs_diff_m"], ".3f")])
    text = markdown_table(["clutter", "segments", "grid (ny x nx)", "polygon p50 ms",
                           "polygon p99 ms", "bitmap p50 ms", "bitmap p99 ms", "polygon/bitmap",
                           "bitmap build ms", "max abs Δ m"], rows)
    growth = [[layout, fmt(g["polygon_growth"]), fmt(g["bitmap_growth"]), verdict(g["pass"])]
              for layout, g in res["growth"].items()]
    text += "\n\n" + markdown_table(
        ["clutter", f"polygon p50 {USVIR_SIZES[1]}/{USVIR_SIZES[0]}",
         f"bitmap p50 {USVIR_SIZES[1]}/{USVIR_SIZES[0]}",
         f"verdict (bitmap < {USVIR_BITMAP_MAX_GROWTH}x, polygon > {USVIR_POLYGON_MIN_GROWTH}x)"],
        growth)
    return text


# --- 5: simulator -------------------------------------------------------------------------------
def scripted_command(t: float) -> tuple[float, float]:
    """A square: 5 s forward at 0.2 m/s, 2.5 s turning at π/5 rad/s, repeated."""
    phase = t % 7.5
    return (0.2, 0.0) if phase < 5.0 else (0.0, math.pi / 5.0)


def bench_core(cfg: Config, profile: RobotProfile) -> JsonDict:
    """Bare simulator core, no ROS: the work SimNode.advance does before building messages."""
    from hilare_sim.core import SimSettings, Simulator

    rtf: list[float] = []
    counts: JsonDict = {}
    for _ in range(cfg.core_runs):
        sim = Simulator(World.from_yaml("empty_room"), profile, Pose2D(*ROBOT_START),
                        SimSettings())
        n = round(cfg.sim_seconds / sim.settings.step)
        scans = cycles = 0
        t0 = time.perf_counter()
        for _ in range(n):
            sim.command(*scripted_command(sim.time))
            res = sim.step()
            if res.truth_due:
                sim.clearance()
            if res.sonar_due:
                sim.fire_sonars()
                cycles += 1
            if res.laser_due:
                sim.scan()
                scans += 1
        wall = time.perf_counter() - t0
        rtf.append(sim.time / wall)
        counts = {"steps": n, "scans": scans, "sonar_cycles": cycles,
                  "collisions": sim.counters.collisions, "sim_s": sim.time}
    return {"rtf": rtf, **counts}


class Timers:
    """Accumulated wall time and call counts of wrapped callables."""

    def __init__(self) -> None:
        self.total: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn``, timed under ``name``."""
        self.total.setdefault(name, 0.0)
        self.calls.setdefault(name, 0)

        @wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.total[name] += time.perf_counter() - t0
                self.calls[name] += 1
        return timed

    def patch(self, obj: Any, attr: str, name: str) -> None:
        """Time the method ``attr`` of ``obj`` (an instance attribute shadows it)."""
        vars(obj)[attr] = self.wrap(name, getattr(obj, attr))


def inprocess_run(sim_seconds: float, timers: Optional[Timers] = None,
                  profiler: Optional[cProfile.Profile] = None) -> JsonDict:
    """One InProcessSim run with Loco, US and Laser; move/turn until ``sim_seconds``."""
    from hilare.genom.client import ModuleClient
    from hilare.genom.poster import STREAM_QOS, PosterReader
    from hilare.laser.node import LaserModule
    from hilare.loco.node import LocoModule
    from hilare.us.node import UsModule
    from hilare_msgs.action import LocoMotion
    from hilare_msgs.msg import RobotPosition, Segments, SimTruth, UsEchos
    from hilare_sim.inprocess import InProcessSim, wait_discovery

    run = InProcessSim(world="empty_room", start_x=ROBOT_START[0], start_y=ROBOT_START[1],
                       start_theta=ROBOT_START[2])
    try:
        run.add(LocoModule)
        run.add(UsModule)
        run.add(LaserModule)
        loco = ModuleClient(run.executive, "loco")
        position = loco.reader("position", RobotPosition)
        echos = PosterReader(run.executive, "/us/echos", UsEchos)
        laser_segments = PosterReader(run.executive, "/laser/segments", Segments)
        truth: list[SimTruth] = []
        PosterReader(run.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        loco.action_client("move", LocoMotion)
        loco.action_client("turn", LocoMotion)
        wait_discovery(run, loco.servers_ready, 20.0, "Loco's action servers")
        run.run_until(lambda: position.value is not None, 2.0, "a /loco/position")
        if timers is not None:
            core = run.sim.sim
            timers.patch(core, "step", "core: Simulator.step")
            timers.patch(core, "scan", "core: laser scan")
            timers.patch(core, "fire_sonars", "core: sonar cycle")
            timers.patch(core, "clearance", "core: truth clearance")
            timers.patch(run.sim, "advance", "SimNode.advance")
            timers.patch(run, "spin_idle", "InProcessSim.spin_idle")
            executor = run.harness.executor
            # the wait sets: SteppingExecutor.wait_once per pass, else one rclpy
            # wait_for_ready_callbacks per handler
            timers.patch(executor, "wait_once" if hasattr(executor, "wait_once")
                         else "wait_for_ready_callbacks", WAIT_SETS)
        echos0, segs0, steps0 = echos.received, laser_segments.received, run.sim.sim.counters.steps
        idle0 = run.idle_steps
        t_sim0 = run.time
        replies: list[str] = []
        sensor_steps = 0
        advance = run.sim.advance

        def counting_advance(steps: int = 1) -> int:
            nonlocal sensor_steps
            sent = advance(steps)
            sensor_steps += 1 if sent else 0
            return sent
        vars(run.sim)["advance"] = counting_advance  # an instance attribute shadows the method
        if profiler is not None:
            profiler.enable()
        cpu0 = time.process_time()
        wall0 = time.perf_counter()
        while run.time - t_sim0 < sim_seconds and "TIMEOUT" not in replies:
            for kind, goal in (("move", {"distance": 1.0}), ("turn", {"angle": math.pi / 2})):
                handle = loco.send(kind, LocoMotion, **goal)
                try:
                    run.run_until(handle.final, MOTION_TIMEOUT_S, f"the end of the {kind}")
                except AssertionError:
                    replies.append("TIMEOUT")
                    break
                reply = handle.final.result()
                replies.append(reply.report.name if not reply.ok else "OK")
        wall = time.perf_counter() - wall0
        cpu = time.process_time() - cpu0
        if profiler is not None:
            profiler.disable()
        sim_s = run.time - t_sim0
        steps = run.sim.sim.counters.steps - steps0
        return {
            "sim_s": sim_s, "wall_s": wall, "cpu_s": cpu, "rtf": sim_s / wall, "steps": steps,
            "entities": wait_set_entities(run.nodes()),
            "sensor_steps": sensor_steps, "idle_steps": run.idle_steps - idle0,
            "motions": len(replies), "motions_ok": sum(r == "OK" for r in replies),
            "replies": sorted(set(replies)),
            "us_echos_updates": echos.received - echos0,
            "laser_segments_updates": laser_segments.received - segs0,
            "collisions": truth[-1].collisions if truth else None,
            "timers": None if timers is None else dict(timers.total),
            "timer_calls": None if timers is None else dict(timers.calls),
        }
    finally:
        run.close()


def wait_set_entities(nodes: Any) -> JsonDict:
    """How many entities the executor puts in each wait set, by kind, over ``nodes``."""
    kinds = ("subscriptions", "timers", "clients", "services", "guards", "waitables")
    counts = {k: sum(len(list(getattr(n, k))) for n in nodes) for k in kinds}
    counts["nodes"] = len(list(nodes))
    return counts


def profile_top(profiler: cProfile.Profile, top: int = 5) -> JsonDict:
    """The ``top`` functions by tottime and the total profiled time."""
    stats = pstats.Stats(profiler)
    raw: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    total = float(stats.total_tt)  # type: ignore[attr-defined]
    waits = sum(int(v[1]) for k, v in raw.items()
                if k[0] == "~" and "_rclpy_pybind11.wait>" in k[2])
    rows = []
    for (file, line, func), (_cc, ncalls, tottime, cumtime, _callers) in sorted(
            raw.items(), key=lambda kv: kv[1][2], reverse=True)[:top]:
        where = func if file == "~" else f"{Path(file).name}:{line} {func}"
        rows.append({"function": where, "calls": int(ncalls), "tottime_s": float(tottime),
                     "cumtime_s": float(cumtime), "share": tottime / total if total else None})
    return {"total_s": total, "top": rows, "rclpy_waits": waits}


def bench_sim(cfg: Config, profile: RobotProfile) -> JsonDict:
    """Section 5."""
    from rclpy.executors import SingleThreadedExecutor

    from hilare_sim import inprocess

    os.environ.update(isolated_env())  # private domain for the in-process contexts
    # InProcessSim.spin_idle needs wait_for_ready_callbacks, which the EventsExecutor lacks
    os.environ["HILARE_EXECUTOR"] = "single"
    core = bench_core(cfg, profile)
    runs = [inprocess_run(cfg.sim_seconds) for _ in range(cfg.sim_runs)]
    timed = inprocess_run(cfg.sim_seconds, timers=Timers())
    profiler = cProfile.Profile()
    profiled = inprocess_run(cfg.profile_seconds, profiler=profiler)
    # diagnostic: rclpy's stock executor (one message per handler, QoS event handlers in
    # every wait set) under the same synchronous stepping, patched in this process only
    shipped = inprocess.SteppingExecutor
    try:
        inprocess.SteppingExecutor = SingleThreadedExecutor  # type: ignore[misc]
        stock = inprocess_run(cfg.sim_seconds)
    except Exception as exc:  # a diagnostic: report, never abort the benchmark
        stock = {"error": f"{type(exc).__name__}: {exc}"}
    finally:
        inprocess.SteppingExecutor = shipped  # type: ignore[misc]
    core_again = bench_core(cfg, profile)
    core["rtf"] += core_again["rtf"]
    rtfs = [r["rtf"] for r in runs]
    best = max(rtfs)
    return {
        "core": core, "inprocess": runs, "timed": timed, "stock_executor": stock,
        "profile": {**profile_top(profiler), "sim_s": profiled["sim_s"],
                    "wall_s": profiled["wall_s"]},
        "rtf_best": best, "rtf_median": float(np.median(rtfs)),
        "pass": best >= TARGET_RTF, "stretch": best >= STRETCH_RTF,
        "inprocess_constants": {k: v for k, v in vars(inprocess).items()
                                if k.isupper() and isinstance(v, (int, float))},
    }


def table_sim(res: JsonDict) -> str:
    """Markdown of section 5: factors, wall-time split, cProfile top 5."""
    core = res["core"]
    runs = res["inprocess"]
    stock = res.get("stock_executor") or res.get("nowait") or {"error": "not run"}
    def rates(r: JsonDict) -> str:
        sim_s = max(r["sim_s"], 1e-9)
        return (f"{r['us_echos_updates'] / sim_s:.1f} / {r['laser_segments_updates'] / sim_s:.1f}"
                f" ({r['motions_ok']}/{r['motions']} motions OK)")
    best_run = max(runs, key=lambda r: r["rtf"])
    rows = [
        ["bare core (Simulator.step + laser + sonar + clearance, no ROS)",
         fmt(core["sim_s"], ".1f"), str(len(core["rtf"])), fmt(max(core["rtf"]), ".1f"),
         fmt(float(np.median(core["rtf"])), ".1f"), "-", "-", "-"],
        ["InProcessSim fast, Loco + US + Laser, move/turn",
         fmt(float(np.median([r["sim_s"] for r in runs])), ".1f"), str(len(runs)),
         fmt(res["rtf_best"], ".1f"), fmt(res["rtf_median"], ".1f"), rates(best_run),
         f"≥ {TARGET_RTF:g} (stretch {STRETCH_RTF:g})",
         verdict(res["pass"]) + (" (stretch PASS)" if res["stretch"] else "")],
    ]
    label = ("diagnostic: same, rclpy's stock SingleThreadedExecutor (one message per "
             "handler, QoS event handlers waited on)")
    if "error" in stock:
        rows.append([label, "-", "1", "-", "-", "-", "-", f"failed: {stock['error']}"])
    else:
        rows.append([label, fmt(stock["sim_s"], ".1f"), "1", fmt(stock["rtf"], ".1f"),
                     fmt(stock["rtf"], ".1f"), rates(stock), "-",
                     f"shipped best / this: {res['rtf_best'] / stock['rtf']:.1f}x"])
    text = markdown_table(["run", "sim s", "runs", "RTF best", "RTF median",
                           "/us/echos / /laser/segments Hz (sim; 20 / 30 expected: Laser "
                           "writes each 10 Hz scan and re-expresses at 20 Hz)", "target",
                           "verdict"], rows)
    t = res["timed"]
    tm = t["timers"]
    calls = t["timer_calls"]
    core_s = sum(v for k, v in tm.items() if k.startswith("core:"))
    advance = tm["SimNode.advance"]
    waits = tm[WAIT_SETS]
    spin = tm["InProcessSim.spin_idle"]
    wall = t["wall_s"]
    n_wait = calls[WAIT_SETS]
    split = [
        ("simulator core (step, laser, sonar, clearance)", core_s),
        ("  of which laser scans", tm["core: laser scan"]),
        ("  of which sonar cycles", tm["core: sonar cycle"]),
        ("SimNode.advance minus core (messages, publish, clock)", advance - core_s),
        (f"executor wait sets, SteppingExecutor.wait_once ({n_wait} passes, "
         f"{waits / max(n_wait, 1) * MS:.3f} ms each: fill, zero-timeout wait, ready entities)",
         waits),
        ("callbacks of Loco, US, Laser, clients (spin_idle minus waits)", spin - waits),
        ("rest (run_until, sending goals)",
         wall - advance - spin),
        ("process CPU time over the run (both threads of rclpy included)", t["cpu_s"]),
    ]
    text += "\n\n" + markdown_table(
        [f"where the in-process wall time goes ({t['sim_s']:.1f} s simulated, "
         f"{wall:.2f} s wall, RTF {t['rtf']:.1f})", "wall s", "share"],
        [[name, fmt(v, ".3f"), f"{100.0 * v / wall:.0f} %"] for name, v in split])
    if "idle_steps" in t:
        text += (f"\n\nSteps that spun the executor: {t['steps'] - t['idle_steps']} of "
                 f"{t['steps']} ({t['sensor_steps']} with sensor data); the other "
                 f"{t['idle_steps']} published nothing and made no timer due.")
    ent = t["entities"]
    text += ("\n\nWait set of the executor: " + ", ".join(
        f"{ent[k]} {k}" for k in ("nodes", "subscriptions", "timers", "services", "clients",
                                   "waitables", "guards")) + ".")
    p = res["profile"]
    text += "\n\n" + markdown_table(
        [f"cProfile top 5 by tottime ({p['sim_s']:.1f} s simulated, {p['total_s']:.2f} s "
         f"profiled, {p['rclpy_waits']} rclpy wait sets built)", "calls", "tottime s", "share"],
        [[r["function"], str(r["calls"]), fmt(r["tottime_s"], ".3f"),
          f"{100.0 * (r['share'] or 0.0):.0f} %"] for r in p["top"]])
    return text


# --- 6: ir-sim ----------------------------------------------------------------------------------
IRSIM_CASES = {
    "empty_room": (2.0, 2.5, 0.0),
    "lab": (2.0, 3.5, 0.0),
}
"""World and start pose of each ir-sim comparison (the robot circles at 0.2 m/s, 0.4 rad/s in
free space from there)."""
IRSIM_COMMAND = (0.2, 0.4)
IRSIM_STEP = 0.1


def irsim_spec(world_name: str, start: tuple[float, float, float], profile: RobotProfile,
               cfg: Config) -> JsonDict:
    """The child's input for one world (see ``bench_irsim.py``)."""
    world = World.from_yaml(world_name)
    obstacles = []
    for obs in world.obstacles:
        obstacles.append({"points": obs.points.tolist(), "closed": obs.closed})
    xmin, ymin, xmax, ymax = world.bounds()
    fp = profile.footprint
    spec = profile.laser
    return {
        "obstacles": obstacles, "bounds": [xmin - 1.0, ymin - 1.0, xmax + 1.0, ymax + 1.0],
        "robot": {"length": float(fp[:, 0].max() - fp[:, 0].min()),
                  "width": float(fp[:, 1].max() - fp[:, 1].min()),
                  "start": list(start), "v_max": profile.v_max, "w_max": profile.w_max},
        "lidar": {"range_min": spec.range_min, "range_max": spec.range_max,
                  "angle_range": spec.angle_max - spec.angle_min, "number": spec.beam_count,
                  "offset": [spec.mount.x, spec.mount.y, spec.mount.theta]},
        "step_time": IRSIM_STEP, "command": list(IRSIM_COMMAND), "steps": cfg.irsim_steps,
        "scan_reps": cfg.irsim_scans, "blocks": cfg.irsim_blocks,
    }


def run_irsim_child(spec: JsonDict, python: Path, tmp: Path) -> JsonDict:
    """Run ``bench_irsim.py`` under ``python``; its JSON, or an ``error``."""
    if not python.exists():
        return {"error": f"{python} not found: run scripts/setup_bench_irsim.sh first"}
    spec_path, out_path, err_path = tmp / "spec.json", tmp / "out.json", tmp / "stderr.txt"
    spec_path.write_text(json.dumps(spec))
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    proc = start_child([str(python), str(IRSIM_CHILD), str(spec_path), str(out_path)], env,
                       err_path)
    if not wait_child(proc, IRSIM_TIMEOUT_S):
        return {"error": f"ir-sim child killed after {IRSIM_TIMEOUT_S:g} s",
                "stderr": tail(err_path)}
    data = read_json(out_path)
    if not data:
        return {"error": f"ir-sim child exited {proc.returncode} without a result",
                "stderr": tail(err_path)}
    return data


def bench_irsim(cfg: Config, profile: RobotProfile, python: Path) -> JsonDict:
    """Section 6: per world, our scan before, ir-sim child, our scan after."""
    laser = LaserModel(profile.laser)
    rng = np.random.default_rng(SEED + 3)
    out: JsonDict = {"python": str(python), "worlds": {}}
    for world_name, start in IRSIM_CASES.items():
        segs = World.from_yaml(world_name).segments()
        pose = Pose2D(*start)
        ours: list[float] = []
        half = max(1, cfg.irsim_scans // 2)
        scan = scan_of(laser, segs, pose, rng)
        ours += interleaved({"ours": scan}, half, cfg.warmup)["ours"]
        with tempfile.TemporaryDirectory() as tmp:
            child = run_irsim_child(irsim_spec(world_name, start, profile, cfg), python,
                                    Path(tmp))
        ours += interleaved({"ours": scan}, half, cfg.warmup)["ours"]
        ours_stats = summarize(ours)
        entry: JsonDict = {"segments": len(segs), "pose": list(start), "ours": ours_stats}
        if "error" in child:
            entry["error"] = child["error"]
            entry["stderr"] = child.get("stderr") or child.get("traceback")
        else:
            theirs = summarize(child["scan_s"])
            truth = laser.cast(segs, pose).ranges
            theirs_first = np.asarray(child["first_scan"])
            hit = np.isfinite(truth)
            diff = float(np.max(np.abs(truth[hit] - theirs_first[hit]))) if hit.any() else None
            entry.update(
                irsim_version=child["version"], irsim=theirs,
                irsim_step=summarize(child["step_s"]), irsim_rtf=child["rtf"],
                irsim_collided=child["collided"], max_abs_diff_m=diff,
                ratio=ratio(theirs["p50_ms"], ours_stats["p50_ms"]),
            )
            entry["pass"] = bool(entry["ratio"] is not None
                                 and entry["ratio"] >= TARGET_IRSIM_RATIO)
        out["worlds"][world_name] = entry
    return out


def table_irsim(res: JsonDict) -> str:
    """Markdown of section 6."""
    rows = []
    for name, e in res["worlds"].items():
        if "error" in e:
            rows.append([f"{name} ({e['segments']} segments)", fmt(e["ours"]["p50_ms"], ".3f"),
                         fmt(e["ours"]["p99_ms"], ".3f"), "-", "-", "-", "-", "-", "-",
                         f"ERROR: {e['error']}"])
            continue
        rows.append([
            f"{name} ({e['segments']} segments)", fmt(e["ours"]["p50_ms"], ".3f"),
            fmt(e["ours"]["p99_ms"], ".3f"), fmt(e["irsim"]["p50_ms"], ".3f"),
            fmt(e["irsim"]["p99_ms"], ".3f"), fmt(e["ratio"], ".1f"),
            fmt(e["max_abs_diff_m"], ".1e"), fmt(e["irsim_step"]["p50_ms"], ".3f"),
            f"{max(e['irsim_rtf']):.0f} / {float(np.median(e['irsim_rtf'])):.0f}",
            f"{verdict(e['pass'])} (≥ {TARGET_IRSIM_RATIO:g}x)"])
    version = next((e.get("irsim_version") for e in res["worlds"].values()
                    if e.get("irsim_version")), "?")
    return markdown_table(
        ["world", "ours LaserModel.scan p50 ms", "ours p99 ms",
         f"ir-sim {version} lidar.step p50 ms", "ir-sim p99 ms", "ir-sim/ours (p50)",
         "max abs Δ m", "ir-sim env.step p50 ms", f"ir-sim RTF best / median ({IRSIM_STEP:g} s "
         "steps)", "verdict"], rows)


# --- main ---------------------------------------------------------------------------------------
def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    """Command line."""
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer repetitions (about a minute)")
    p.add_argument("--json", type=Path, help="write every result to this JSON file")
    p.add_argument("--markdown", type=Path, help="also write the printed tables to this file")
    p.add_argument("--only", nargs="+", choices=SECTIONS, help="run only these sections")
    p.add_argument("--sim-seconds", type=float, help="simulated seconds per simulator run")
    p.add_argument("--bench-python", type=Path, default=BENCH_PYTHON,
                   help="python of the ir-sim venv (default .venv-bench/bin/python)")
    return p.parse_args(argv)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the sections, print the Markdown tables, optionally write the JSON."""
    args = parse_args(argv)
    cfg = make_config(args)
    sections = tuple(args.only or SECTIONS)
    profile = load_profile("hilare2")
    began = time.monotonic()
    machine = machine_info()
    machine["numpy"] = np.__version__
    results: JsonDict = {"machine": machine, "config": {"quick": args.quick, **cfg.__dict__},
                         "sections": list(sections)}
    out: list[str] = [
        f"Machine: {machine['platform']}, {machine['cpu_model']} x {machine['cpu_count']}, "
        f"Python {machine['python']}, numpy {np.__version__}, {machine['rmw']}; "
        f"load average at start {machine['loadavg_at_start']}"
        f"{' (--quick)' if args.quick else ''}."]
    if {"laser", "sonar", "segmentation"} & set(sections):
        results["range_models"] = bench_range_models(cfg, profile, sections)
        out.append("### Range models and segmentation (interleaved, one run)\n\n"
                   + table_range_models(results["range_models"]))
        found = results["range_models"].get("segments_found_per_room_scan")
        if found and "segmentation" in sections:
            out[-1] += f"\n\nsegment_scan found {found[0]}-{found[1]} segments per room scan."
    if "usvir" in sections:
        results["usvir"] = bench_usvir(cfg, profile)
        out.append("### US_VIR sonar_ranges, polygon vs bitmap (interleaved, "
                   f"{results['usvir']['calls']} calls each)\n\n" + table_usvir(results["usvir"]))
    if "sim" in sections:
        results["sim"] = bench_sim(cfg, profile)
        out.append("### Simulator real-time factor (sim s per wall s)\n\n"
                   + table_sim(results["sim"]))
    if "irsim" in sections:
        results["irsim"] = bench_irsim(cfg, profile, args.bench_python)
        out.append("### Laser scan: ours vs ir-sim (361 beams, 180°, same world and pose)\n\n"
                   + table_irsim(results["irsim"]))
        sim = results.get("sim")
        if sim:
            out[-1] += ("\n\nFor reference, our bare simulator core runs at RTF "
                        f"{max(sim['core']['rtf']):.0f} (best) with 0.01 s physics steps, "
                        "a 10 Hz laser and a 20 Hz sonar ring (table above); ir-sim's steps "
                        f"here are {IRSIM_STEP:g} s with its lidar at every step.")
        for name, e in results["irsim"]["worlds"].items():
            if "error" in e:
                out.append(f"ir-sim {name}: {e['error']}\n\n```\n{e.get('stderr') or ''}\n```")
    load_end = " ".join(f"{x:.2f}" for x in os.getloadavg())
    machine["loadavg_at_end"] = load_end
    machine["total_runtime_s"] = round(time.monotonic() - began, 1)
    out.append(f"Load average at end {load_end}; total {machine['total_runtime_s']} s.")
    print("\n\n".join(out))
    if args.markdown:
        args.markdown.write_text("\n\n".join(out) + "\n")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
