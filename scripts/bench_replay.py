#!/usr/bin/env python3
"""Benchmark ``hilare replay``: timing error at rate 1, and the fastest rate that still
delivers every message of a recording. Prints JSON.

Method. Recordings are synthetic (:mod:`hilare.recording.synthetic_bag`: exact log times,
the layout the recorder writes). One process, on its own ``ROS_DOMAIN_ID`` and
localhost-only discovery: the player (:class:`hilare.recording.replay.PlayerNode`, its
playback thread publishing) and a subscriber node spun by a ``SingleThreadedExecutor`` in
the main thread, as in the tests and as ``hilare replay`` next to an in-process reader. Each
replay starts paused until the subscriber has matched, then resumes.

1. **timing** (rate 1): ``--timing-messages`` ``std_msgs/String`` with seeded random
   recorded intervals (uniform 5-40 ms). For each message, the publish time (taken in the
   player's publish call) and the arrival time (the subscription callback), both
   ``time.monotonic_ns``. Reported: the error of each inter-message interval against the
   recorded one (``|Δpublish - Δrecorded|`` and ``|Δarrival - Δrecorded|``: median, p99,
   max), and the lateness of each publication against its absolute deadline
   (first recorded message = start) at the beginning and end of the run, which shows whether
   errors accumulate. Target: median interval error ≤ 1 ms. **noise floor**: the same
   deadlines waited for by a bare Python thread (``threading.Condition.wait``, no ROS, no
   MCAP), so that the machine's own scheduling noise (a shared 2-core VM here) can be told
   apart from the player's.
2. **sweep**: ``--sweep-messages`` ``sensor_msgs/LaserScan`` of 361 beams recorded every
   10 ms (a 100 Hz laser, the heaviest stream of a run), replayed at rates 1, 2, 5, 10, ...
   to a reliable keep-last-10 reader (the depth of the suite's ``STREAM_QOS``) and to a
   keep-last-1000 one, ``--repeats`` times per rate and reader. A replay delivers every
   message when the reader counted them all (the reader is given up to ``--idle`` s after
   the last publication without a new arrival). Reported per rate: delivered counts, wall
   time, achieved msg/s; and the fastest rate at which every repeat delivered everything.
   A reader's sweep stops after two consecutive rates that lose messages. Then one replay at
   rate 100 000 gives the player's top publishing rate. A keep-last-10 reader loses messages
   whenever its process stalls longer than 10 periods of the stream: on a loaded VM that
   happens even at rate 1 (see the noise floor).

Usage::

    scripts/run.sh python scripts/bench_replay.py [--quick] [--json OUT]
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import random
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from bench_common import isolated_env, machine_info, write_json_atomic

MS = 1_000_000
RATES = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000)
SCAN_BEAMS = 361
SCAN_PERIOD_MS = 10
TIMING_GAP_MS = (5, 40)
SEED = 7
READERS = {"stream_depth_10": 10, "deep_depth_1000": 1000}
"""Reader histories: the suite's STREAM_QOS depth, and one deep enough to hold a whole burst
(so that losses then come from the player or the transport, not from the reader)."""
TOP_RATE = 100_000.0
"""A rate at which every message is due at once: the player's top publishing rate."""


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, round(q / 100.0 * (len(ordered) - 1))))
    return ordered[index]


def _summary_ms(values_ns: list[int]) -> dict[str, float]:
    values = [abs(v) / MS for v in values_ns]
    return {"median_ms": statistics.median(values), "p99_ms": _percentile(values, 99.0),
            "max_ms": max(values), "n": len(values)}


def _replay(directory: Path, rate: float, msg_type: Any, topic: str, qos: Any,
            expected: int, idle_s: float) -> dict[str, Any]:
    from hilare.recording.bag_source import BagMessage, open_recording
    from hilare.recording.replay import PlayerNode
    from hilare.recording.replay_options import ReplayOptions
    from hilare.testing import RosHarness, fresh_domain_id

    harness = RosHarness(domain_id=fresh_domain_id())
    try:
        player = PlayerNode(open_recording(str(directory)),
                            ReplayOptions(path=str(directory), rate=rate, start_paused=True,
                                          quiet=True), context=harness.context)
        harness.add(player)
        published: list[tuple[int, int]] = []
        publish = player._publish  # time each publication where the player makes it

        def timed_publish(message: BagMessage) -> None:
            publish(message)
            published.append((time.monotonic_ns(), message.log_time))

        player.playback._publish = timed_publish
        arrivals: list[int] = []
        probe = harness.node("bench_replay_reader")
        probe.create_subscription(msg_type, topic, lambda _m: arrivals.append(
            time.monotonic_ns()), qos)
        harness.wait(lambda: player.topic_publishers[topic].get_subscription_count() >= 1,
                     what="matching")
        player.start()
        player.playback.resume()
        harness.wait(lambda: player.finished, timeout=600.0, what="the end of the replay")
        seen, last_change = len(arrivals), time.monotonic()
        while len(arrivals) < expected and time.monotonic() - last_change < idle_s:
            harness.executor.spin_once(timeout_sec=0.01)
            if len(arrivals) != seen:
                seen, last_change = len(arrivals), time.monotonic()
        return {"published": published, "arrivals": arrivals,
                "error": player.playback.error}
    finally:
        harness.close()


def bench_timing(workdir: Path, n: int) -> dict[str, Any]:
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from hilare.recording.synthetic_bag import T0_NS, SyntheticTopic, offer, write_bag

    rng = random.Random(SEED)
    times = [T0_NS]
    for _ in range(n - 1):
        times.append(times[-1] + rng.randint(TIMING_GAP_MS[0] * MS, TIMING_GAP_MS[1] * MS))
    directory = workdir / "timing"
    write_bag(directory, [SyntheticTopic("/bench/chatter", "std_msgs/msg/String", [offer()])],
              [("/bench/chatter", t, serialize_message(String(data=f"m{i}")))
               for i, t in enumerate(times)])
    run = _replay(directory, 1.0, String, "/bench/chatter", QoSProfile(depth=1000), n, 5.0)
    pub = [t for t, _ in run["published"]]
    log = [t for _, t in run["published"]]
    arr = run["arrivals"]
    pub_err = [(pub[i + 1] - pub[i]) - (log[i + 1] - log[i]) for i in range(len(pub) - 1)]
    arr_err = ([(arr[i + 1] - arr[i]) - (times[i + 1] - times[i]) for i in range(len(arr) - 1)]
               if len(arr) == n else [])
    lateness = [(p - pub[0]) - (lg - log[0]) for p, lg in zip(pub, log, strict=True)]
    k = max(1, n // 10)
    return {
        "messages": n, "delivered": len(arr),
        "recorded_s": (times[-1] - times[0]) / 1e9,
        "publish_interval_error": _summary_ms(pub_err),
        "arrival_interval_error": _summary_ms(arr_err) if arr_err else None,
        "publish_lateness_first10pct_median_ms": statistics.median(lateness[:k]) / MS,
        "publish_lateness_last10pct_median_ms": statistics.median(lateness[-k:]) / MS,
        "error": run["error"],
        "noise_floor": noise_floor([b - a for a, b in itertools.pairwise(times)]),
    }


def bench_sweep(workdir: Path, n: int, idle_s: float, repeats: int) -> dict[str, Any]:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import LaserScan

    from hilare.recording.synthetic_bag import T0_NS, SyntheticTopic, offer, write_bag

    directory = workdir / "sweep"
    messages = []
    for i in range(n):
        scan = LaserScan(angle_min=-1.5708, angle_max=1.5708, range_max=8.0,
                         ranges=[float(i % 7) + 0.5] * SCAN_BEAMS)
        scan.header.stamp.sec = i
        messages.append(("/bench/scan", T0_NS + i * SCAN_PERIOD_MS * MS,
                         serialize_message(scan)))
    write_bag(directory, [SyntheticTopic("/bench/scan", "sensor_msgs/msg/LaserScan",
                                         [offer()])], messages)
    return {"messages": n, "recorded_s": n * SCAN_PERIOD_MS / 1000.0, "repeats": repeats,
            "readers": {name: _sweep_reader(directory, depth, n, idle_s, repeats)
                        for name, depth in READERS.items()}}


def _sweep_reader(directory: Path, depth: int, n: int, idle_s: float,
                  repeats: int) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []
    lossy_in_a_row = 0
    for rate in RATES:
        runs = [_sweep_run(directory, float(rate), depth, n, idle_s) for _ in range(repeats)]
        delivered: list[int] = [r["delivered"] for r in runs]
        row: dict[str, Any] = {"rate": rate, "delivered": delivered,
                               "wall_s": [r["wall_s"] for r in runs],
                               "msg_per_s": [r["msg_per_s"] for r in runs],
                               "errors": [r["error"] for r in runs if r["error"]]}
        rows.append(row)
        print(json.dumps({"reader_depth": depth, **row}), file=sys.stderr)
        lossy_in_a_row = lossy_in_a_row + 1 if min(delivered) < n else 0
        if lossy_in_a_row >= 2:
            break
    full = [r["rate"] for r in rows if min(r["delivered"]) == n]
    top = _sweep_run(directory, TOP_RATE, depth, n, idle_s)
    return {"reader_qos": f"reliable, volatile, keep-last {depth}", "rates": rows,
            "fastest_full_delivery_rate": max(full) if full else None,
            "fastest_rate_below_first_loss": _below_first_loss(rows, n),
            "top_rate": {"rate": TOP_RATE, **top}}


def _below_first_loss(rows: list[dict[str, Any]], n: int) -> Any:
    best = None
    for row in rows:
        if min(row["delivered"]) < n:
            break
        best = row["rate"]
    return best


def _sweep_run(directory: Path, rate: float, depth: int, n: int, idle_s: float
               ) -> dict[str, Any]:
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import LaserScan

    qos = QoSProfile(depth=depth)  # reliable, volatile, keep-last
    run = _replay(directory, rate, LaserScan, "/bench/scan", qos, n, idle_s)
    pub = [t for t, _ in run["published"]]
    wall = (pub[-1] - pub[0]) / 1e9 if len(pub) > 1 else 0.0
    return {"published": len(pub), "delivered": len(run["arrivals"]), "wall_s": wall,
            "msg_per_s": (len(pub) - 1) / wall if wall > 0 else None, "error": run["error"]}


def noise_floor(gaps_ns: list[int]) -> dict[str, Any]:
    """Lateness of a bare thread waiting for the same deadlines (no ROS, no MCAP)."""
    cond = threading.Condition()
    lateness: list[int] = []
    due = time.monotonic_ns()
    with cond:
        for gap in gaps_ns:
            due += gap
            while (wait := (due - time.monotonic_ns()) / 1e9) > 0:
                cond.wait(wait)
            lateness.append(time.monotonic_ns() - due)
    intervals = [b - a for a, b in itertools.pairwise(lateness)]
    return {"interval_error": _summary_ms(intervals), "lateness": _summary_ms(lateness)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer messages")
    parser.add_argument("--timing-messages", type=int, default=600)
    parser.add_argument("--sweep-messages", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=2, help="replays per sweep rate")
    parser.add_argument("--idle", type=float, default=2.0,
                        help="seconds without a new arrival before a sweep run ends")
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args()
    if args.quick:
        args.timing_messages, args.sweep_messages = 150, 300
    os.environ.update(isolated_env())
    result: dict[str, Any] = {"benchmark": "replay", "machine": machine_info()}
    with tempfile.TemporaryDirectory(prefix="bench_replay_") as tmp:
        result["timing_rate_1"] = bench_timing(Path(tmp), args.timing_messages)
        result["sweep"] = bench_sweep(Path(tmp), args.sweep_messages, args.idle,
                                      args.repeats)
    result["loadavg_at_end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    text = json.dumps(result, indent=2)
    print(text)
    if args.json is not None:
        write_json_atomic(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
