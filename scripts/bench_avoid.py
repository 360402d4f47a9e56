#!/usr/bin/env python3
"""Benchmark one Avoid cycle (RtCam.step, RtPtCam.step, classification) on realistic input.

Input, per pose (24 free poses along the corridor and through the rooms of the shipped ``lab``
world, cycled): a noisy 361-beam scan of the ``hilare2`` laser (:class:`LaserModel.scan`),
segmented by :func:`hilare.models.segmentation.segment_scan` and moved to ``base_link``; the
32 sonar echoes of :class:`SonarRing.fire` as point obstacles; 30 virtual map segments (the
known lab walls perceived within 4 m, clipped, padded with short far segments to 30) to
classify against. The inputs are prepared beforehand, so only the Avoid work is timed.

Measured with ``time.perf_counter`` around each call, the cases interleaved call by call after
a warm-up: ``classify`` (real vs virtual matching), ``RtCam.step`` (goal 5 m ahead),
``RtPtCam.step`` (a 100 m stream, obstacles already classified) and the full track cycle
``classify + RtPtCam.step``. Prints JSON: p50/p99/mean/min/max in ms, obstacle counts, the
RtPtCam state mix, the garbage collections that ran during the measured steps (count per
generation and their pauses: a collection inside a timed call shows in its max), machine info.
``cpu_timings``: the same run again on ``time.thread_time``, the thread's CPU time: without the
time other processes of the machine held the core (most of a shared machine's wall p99), still
with what the hypervisor takes from a virtual CPU. Target: p99 ≤ 0.5 ms per step (wall clock,
``timings``).

    scripts/run.sh python scripts/bench_avoid.py [--steps 3000] [--warmup 300]
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import time
from collections.abc import Callable

import numpy as np
from bench_common import machine_info, summarize

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile, load_profile
from hilare.models.segmentation import ScanSegmentationParams, segment_scan
from hilare.models.sensors import LaserModel, SonarRing
from hilare.models.world import World
from hilare_avoid.matching import classify
from hilare_avoid.obstacles import ObstacleSet
from hilare_avoid.oracle import clip_to_disc
from hilare_avoid.params import AvoidParams
from hilare_avoid.rtcam import RtCam
from hilare_avoid.rtptcam import RtPtCam, SetPoint

POSES = [Pose2D(x, 1.0, 0.0) for x in np.linspace(1.0, 11.0, 12)] + [
    Pose2D(x, y, th)
    for x, y, th in [(2.5, 3.0, 1.57), (2.0, 6.5, 0.3), (4.0, 7.2, 0.0), (5.2, 4.0, -1.2),
                     (1.5, 4.0, 0.8), (3.0, 4.3, 2.5), (8.0, 3.5, 0.5), (10.5, 4.0, 1.2),
                     (7.5, 6.5, -0.4), (11.0, 7.0, 3.0), (9.2, 2.6, 1.57), (10.0, 6.0, -2.0)]
]
N_VIRTUAL = 30


def inputs(world: World, rng: np.random.Generator) -> list[tuple[Pose2D, ObstacleSet, np.ndarray]]:
    """(pose, real obstacles, virtual segments) per pose, all in base_link."""
    profile = load_profile("hilare2")
    laser = LaserModel(profile.laser)
    ring = SonarRing.from_profile(profile)
    seg_params = ScanSegmentationParams(min_range=profile.laser.range_min,
                                        max_range=profile.laser.range_max)
    segments = world.segments()
    known = world.segments(known_only=True)
    out = []
    for pose in POSES:
        ranges, _ = laser.scan(segments, pose, rng)
        scan = np.where(np.isfinite(ranges), ranges, np.nan)
        seg = segment_scan(laser.angles, scan, seg_params)
        mount = profile.laser.mount
        ends = mount.transform_points(seg.segments.reshape(-1, 2)).reshape(-1, 4)
        laser_points = mount.transform_points(seg.points) if len(seg.points) else seg.points
        sonar = ring.echo_points(ring.fire(segments, pose, rng))
        real = ObstacleSet.from_arrays(ends, np.concatenate([laser_points, sonar]))
        s, e, _ = clip_to_disc(known.starts, known.ends, pose.position, 4.0)
        virtual = np.hstack([pose.inverse_transform_points(s), pose.inverse_transform_points(e)])
        pad = N_VIRTUAL - len(virtual)
        if pad > 0:
            far = rng.uniform(6.0, 9.0, (pad, 2))
            virtual = np.vstack([virtual, np.hstack([far, far + 0.3])])
        out.append((pose, real, virtual[:N_VIRTUAL]))
    return out


class GcPauses:
    """Collections of the cyclic garbage collector while :attr:`armed`, and their pauses [s]."""

    def __init__(self) -> None:
        self.armed = False
        self.pauses: dict[int, list[float]] = {0: [], 1: [], 2: []}
        self._start = 0.0

    def __call__(self, phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            self._start = time.perf_counter()
        elif self.armed:
            self.pauses[info["generation"]].append(time.perf_counter() - self._start)

    def report(self) -> dict[str, object]:
        every = [p for pauses in self.pauses.values() for p in pauses]
        return {
            "collections": {str(g): len(p) for g, p in self.pauses.items()},
            "max_pause_ms": 1e3 * max(every) if every else 0.0,
            "total_pause_ms": 1e3 * sum(every),
        }


def fresh_tracker(params: AvoidParams, profile: RobotProfile) -> RtPtCam:
    """A tracker on a 100 m stream along x at 1 m/s, far longer than the run."""
    tracker = RtPtCam(params, profile)
    for i in range(2001):
        tracker.push(SetPoint(0.05 * i, 0.05 * i, 0.0, 0.0, 1.0, 0.0, i == 2000))
    return tracker


def run_cases(
    data: list[tuple[Pose2D, ObstacleSet, np.ndarray]],
    params: AvoidParams,
    profile: RobotProfile,
    steps: int,
    warmup: int,
    clock: Callable[[], float],
) -> tuple[dict[str, list[float]], dict[str, int], GcPauses]:
    """The four cases interleaved call by call, timed with ``clock``; also the RtPtCam states
    and the collections of the measured steps."""
    classified = [classify(real, virtual, np.empty((0, 2)), params) for _, real, virtual in data]
    rtcam = RtCam(params, profile)
    tracker = fresh_tracker(params, profile)
    full = fresh_tracker(params, profile)
    timings: dict[str, list[float]] = {"classify": [], "rtcam_step": [], "rtptcam_step": [],
                                       "classify_plus_rtptcam_step": []}
    states: dict[str, int] = {}
    now = 0.0
    collections = GcPauses()
    gc.callbacks.append(collections)
    for k in range(warmup + steps):
        collections.armed = k >= warmup
        pose, real, virtual = data[k % len(data)]
        obstacles = classified[k % len(data)]
        now += 0.05
        goal = (pose.x + 5.0 * math.cos(pose.theta), pose.y + 5.0 * math.sin(pose.theta))
        if k % 200 == 0:
            rtcam.reset()   # keep the well detector from ending the run
        t0 = clock()
        classify(real, virtual, np.empty((0, 2)), params)
        t1 = clock()
        rtcam.step(pose, 0.2, 0.0, real, goal, 0.05, now)
        t2 = clock()
        # the tracker sees the corridor poses as if it were on its track (y = 0 in its frame)
        track_pose = Pose2D(0.05 * (k % 1800), 0.0, 0.0)
        out = tracker.step(track_pose, 0.2, 0.0, obstacles, 0.05, now)
        t3 = clock()
        both = classify(real, virtual, np.empty((0, 2)), params)
        full.step(track_pose, 0.2, 0.0, both, 0.05, now)
        t4 = clock()
        if tracker.status != "RUNNING":
            tracker = fresh_tracker(params, profile)
        if full.status != "RUNNING":
            full = fresh_tracker(params, profile)
        if k >= warmup:
            timings["classify"].append(t1 - t0)
            timings["rtcam_step"].append(t2 - t1)
            timings["rtptcam_step"].append(t3 - t2)
            timings["classify_plus_rtptcam_step"].append(t4 - t3)
            states[out.state] = states.get(out.state, 0) + 1
    collections.armed = False
    gc.callbacks.remove(collections)
    return timings, states, collections


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--warmup", type=int, default=300)
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    world = World.from_yaml("lab")
    profile = load_profile("hilare2")
    params = AvoidParams()
    data = inputs(world, rng)
    timings, states, collections = run_cases(data, params, profile, args.steps, args.warmup,
                                             time.perf_counter)
    # the same run on the thread's CPU clock: without the time other processes held the core
    cpu_timings, _, _ = run_cases(data, params, profile, args.steps, args.warmup,
                                  time.thread_time)
    seg_counts = [d[1].segments.shape[0] for d in data]
    pt_counts = [d[1].points.shape[0] for d in data]
    report = {
        "benchmark": "avoid_step",
        "steps": args.steps,
        "warmup": args.warmup,
        "inputs": {
            "poses": len(data),
            "laser_segments_mean": float(np.mean(seg_counts)),
            "laser_segments_max": int(np.max(seg_counts)),
            "points_mean": float(np.mean(pt_counts)),
            "points_max": int(np.max(pt_counts)),
            "virtual_segments": N_VIRTUAL,
        },
        "rtptcam_states": states,
        "timings": {name: summarize(samples) for name, samples in timings.items()},
        "cpu_timings": {name: summarize(samples) for name, samples in cpu_timings.items()},
        "gc": collections.report(),
        "target_p99_ms": 0.5,
        "machine": machine_info(),
    }
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
