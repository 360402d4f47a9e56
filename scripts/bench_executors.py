#!/usr/bin/env python3
"""Benchmark rclpy executors: message throughput, timer jitter and idle CPU.

Standalone (raw rclpy + std_msgs + numpy). Every measurement ("case") runs in
a child process (this script re-invoked with ``--case``) that owns a private
``rclpy.Context``, a random ``ROS_DOMAIN_ID`` in 100..200 and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. The parent enforces a hard
timeout, so an executor that hangs or never fires its timers is reported as
such instead of blocking the benchmark.

Drivers (executor + the way it is spun, always in the child's main thread):

* ``single.spin``              SingleThreadedExecutor.spin()
* ``single.spin_once``         SingleThreadedExecutor.spin_once(timeout) loop
* ``multi.spin``               MultiThreadedExecutor().spin() (default threads)
* ``events.spin``              rclpy.experimental.EventsExecutor.spin()
* ``events.spin_once``         EventsExecutor.spin_once(timeout) loop
* ``events.spin_until_future`` EventsExecutor.spin_until_future_complete(
                               never-done future, timeout_sec=T)
* ``control.sleep``            jitter only: plain time.sleep() loop, no ROS, to
                               show the scheduling noise of the machine itself

``spin()`` drivers are stopped by a watchdog thread that takes the measurement
snapshot at the deadline, then calls ``executor.shutdown()``. If ``spin()``
does not return within a grace period, the parent kills the child and keeps
the snapshot, marking the case "hung".

Measurements (each after a short warm-up):

1. throughput: one node, a timer publishing std_msgs/UInt64 at a target rate
   to a subscription in the same node (reliable, keep-last depth 100).
2. jitter: a 20 Hz and a 50 Hz timer (steady clock) in one node. Lateness of
   each callback = callback time - due time of the oldest unserved tick
   ``t0 + k * period``; missed periods = gaps between consecutive callbacks
   greater than 1.5 periods.
3. idle: one 20 Hz no-op timer; process CPU time / wall time.

Usage::

    bench_executors.py [--quick] [--jitter-seconds S] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from bench_common import machine_info as common_machine_info

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.executors import Executor
    from rclpy.node import Node

# --- configuration -----------------------------------------------------------
DOMAIN_ID_MIN = 100
DOMAIN_ID_MAX = 200
DISCOVERY_RANGE = "LOCALHOST"

THROUGHPUT_RATE_HZ = 1000.0
THROUGHPUT_TOPIC = "bench_executors_throughput"
QOS_DEPTH = 100
MATCH_TIMEOUT_S = 5.0
MATCH_POLL_S = 0.01

JITTER_RATES_HZ: tuple[float, ...] = (20.0, 50.0)
MISSED_PERIOD_FACTOR = 1.5
EARLY_TOLERANCE_FRACTION = 0.05  # a callback this early still serves its tick
IDLE_TIMER_HZ = 20.0

WARMUP_S = 0.5
SPIN_ONCE_TIMEOUT_S = 0.1
STOP_TIMEOUT_S = 2.0  # executor.shutdown(timeout_sec=...) in the watchdog
STARTUP_ALLOWANCE_S = 20.0  # child interpreter start + rclpy import/init
HANG_GRACE_S = 2.0  # time allowed for spin() to return after the stop request
PARENT_POLL_S = 0.05

DEFAULT_THROUGHPUT_S = 5.0
DEFAULT_JITTER_S = 10.0
DEFAULT_IDLE_S = 4.0
QUICK_THROUGHPUT_S = 1.5
QUICK_JITTER_S = 2.0
QUICK_IDLE_S = 1.5
# Drivers known (or suspected) not to fire timers are only probed this long
# in the jitter section, whatever --jitter-seconds says.
PROBE_ONLY_DRIVERS = frozenset({"events.spin"})
PROBE_S = 3.0

SINGLE = "SingleThreadedExecutor"
MULTI = "MultiThreadedExecutor"
EVENTS = "EventsExecutor"
SPIN = "spin"
SPIN_ONCE = "spin_once"
SPIN_UNTIL_FUTURE = "spin_until_future_complete"
SLEEP = "sleep"
CONTROL = "none (time.sleep loop, no ROS)"

DRIVERS: dict[str, tuple[str, str]] = {
    "single.spin": (SINGLE, SPIN),
    "single.spin_once": (SINGLE, SPIN_ONCE),
    "multi.spin": (MULTI, SPIN),
    "events.spin": (EVENTS, SPIN),
    "events.spin_once": (EVENTS, SPIN_ONCE),
    "events.spin_until_future": (EVENTS, SPIN_UNTIL_FUTURE),
    "control.sleep": (CONTROL, SLEEP),
}
EXECUTOR_DRIVERS: tuple[str, ...] = tuple(d for d, (_, m) in DRIVERS.items() if m != SLEEP)
THROUGHPUT_DRIVERS = EXECUTOR_DRIVERS
JITTER_DRIVERS: tuple[str, ...] = (
    "single.spin",
    "single.spin_once",
    "events.spin_once",
    "events.spin_until_future",
    "events.spin",
    "control.sleep",
)
IDLE_DRIVERS = EXECUTOR_DRIVERS

KIND_THROUGHPUT = "throughput"
KIND_JITTER = "jitter"
KIND_IDLE = "idle"
KINDS = (KIND_THROUGHPUT, KIND_JITTER, KIND_IDLE)

MS_PER_S = 1000.0
PERCENT = 100.0

JsonDict = dict[str, Any]


# --- child side ----------------------------------------------------------------
def _cpu_s() -> float:
    return time.process_time()


class Bench:
    """Base class of one measurement living inside the child process."""

    def __init__(self, node: Node, rate_hz: float) -> None:
        self.node = node
        self.rate_hz = rate_hz
        self.begin_wall = 0.0
        self.begin_cpu = 0.0

    def setup(self) -> None:
        """Create entities (called before spinning)."""

    def begin(self) -> None:
        """Mark the start of the measurement window (after warm-up)."""
        self.begin_wall = time.monotonic()
        self.begin_cpu = _cpu_s()

    def snapshot(self) -> JsonDict:
        """Return the results for the window [begin, now]."""
        wall = time.monotonic() - self.begin_wall
        cpu = _cpu_s() - self.begin_cpu
        return {"wall_s": wall, "cpu_pct": PERCENT * cpu / wall if wall > 0 else 0.0}


class ThroughputBench(Bench):
    """A timer publishing UInt64 to a subscription of the same node."""

    def __init__(self, node: Node, rate_hz: float) -> None:
        super().__init__(node, rate_hz)
        self.sent = 0
        self.received = 0
        self.sent0 = 0
        self.received0 = 0
        self.matched = False

    def setup(self) -> None:
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import UInt64

        qos = QoSProfile(
            depth=QOS_DEPTH,
            history=HistoryPolicy.KEEP_LAST,
            reliability=ReliabilityPolicy.RELIABLE,
        )
        self._msg_type = UInt64
        self._pub = self.node.create_publisher(UInt64, THROUGHPUT_TOPIC, qos)
        self._sub = self.node.create_subscription(UInt64, THROUGHPUT_TOPIC, self._on_msg, qos)
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while time.monotonic() < deadline:
            if self._pub.get_subscription_count() > 0:
                self.matched = True
                break
            time.sleep(MATCH_POLL_S)
        self._timer = self.node.create_timer(1.0 / self.rate_hz, self._on_timer)

    def _on_timer(self) -> None:
        msg = self._msg_type()
        msg.data = self.sent
        self._pub.publish(msg)
        self.sent += 1

    def _on_msg(self, _msg: Any) -> None:
        self.received += 1

    def begin(self) -> None:
        self.sent0 = self.sent
        self.received0 = self.received
        super().begin()

    def snapshot(self) -> JsonDict:
        res = super().snapshot()
        wall = res["wall_s"]
        sent = self.sent - self.sent0
        received = self.received - self.received0
        res.update(
            target_hz=self.rate_hz,
            matched=self.matched,
            timers_fired=sent,
            sent=sent,
            received=received,
            sent_per_s=sent / wall,
            received_per_s=received / wall,
            delivered_pct_of_sent=PERCENT * received / sent if sent else 0.0,
            delivered_pct_of_target=PERCENT * received / (wall * self.rate_hz),
        )
        return res


def lateness_stats(
    times: Sequence[float], t0: float, period: float, window_start: float, window_end: float
) -> JsonDict:
    """Lateness (vs. oldest unserved tick t0 + k*period) and missed periods."""
    due = t0 + period
    late: list[float] = []
    in_window: list[float] = []
    for t in times:
        if t >= window_start:
            late.append(t - due)
            in_window.append(t)
        served = np.floor((t - t0) / period + EARLY_TOLERANCE_FRACTION)
        due = t0 + (float(served) + 1.0) * period
    expected = (window_end - window_start) / period
    res: JsonDict = {
        "rate_hz": 1.0 / period,
        "timers_fired": len(in_window),
        "expected": expected,
    }
    if late:
        arr = np.asarray(late) * MS_PER_S
        gaps = np.diff(np.asarray(in_window))
        res.update(
            p50_ms=float(np.percentile(arr, 50)),
            p99_ms=float(np.percentile(arr, 99)),
            max_ms=float(arr.max()),
            missed_periods=int(np.count_nonzero(gaps > MISSED_PERIOD_FACTOR * period)),
        )
    else:
        res.update(p50_ms=None, p99_ms=None, max_ms=None, missed_periods=None)
    return res


class JitterBench(Bench):
    """One steady-clock timer per rate in JITTER_RATES_HZ, recording call times."""

    def __init__(self, node: Node, rate_hz: float) -> None:
        super().__init__(node, rate_hz)
        self._t0: dict[float, float] = {}
        self._times: dict[float, list[float]] = {}
        self._timers: list[Any] = []

    def setup(self) -> None:
        from rclpy.clock import Clock, ClockType

        clock = Clock(clock_type=ClockType.STEADY_TIME)  # == time.monotonic
        for rate in JITTER_RATES_HZ:
            times: list[float] = []
            self._times[rate] = times
            self._t0[rate] = time.monotonic()
            self._timers.append(
                self.node.create_timer(1.0 / rate, self._make_cb(times), clock=clock)
            )

    @staticmethod
    def _make_cb(times: list[float]) -> Callable[[], None]:
        def cb() -> None:
            times.append(time.monotonic())

        return cb

    def snapshot(self) -> JsonDict:
        res = super().snapshot()
        end = time.monotonic()
        res["rates"] = [
            lateness_stats(list(self._times[r]), self._t0[r], 1.0 / r, self.begin_wall, end)
            for r in JITTER_RATES_HZ
        ]
        res["timers_fired"] = sum(x["timers_fired"] for x in res["rates"])
        return res


class IdleBench(Bench):
    """One no-op timer; CPU% comes from the base snapshot."""

    def __init__(self, node: Node, rate_hz: float) -> None:
        super().__init__(node, rate_hz)
        self.fired = 0
        self.fired0 = 0

    def setup(self) -> None:
        self._timer = self.node.create_timer(1.0 / self.rate_hz, self._on_timer)

    def _on_timer(self) -> None:
        self.fired += 1

    def begin(self) -> None:
        self.fired0 = self.fired
        super().begin()

    def snapshot(self) -> JsonDict:
        res = super().snapshot()
        fired = self.fired - self.fired0
        res.update(
            rate_hz=self.rate_hz,
            timers_fired=fired,
            expected=res["wall_s"] * self.rate_hz,
        )
        return res


BENCHES: dict[str, tuple[type[Bench], float]] = {
    KIND_THROUGHPUT: (ThroughputBench, THROUGHPUT_RATE_HZ),
    KIND_JITTER: (JitterBench, JITTER_RATES_HZ[0]),
    KIND_IDLE: (IdleBench, IDLE_TIMER_HZ),
}


def write_json_atomic(path: Path, data: JsonDict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)


def make_executor(executor_name: str, ctx: Context) -> Executor:
    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor

    if executor_name == SINGLE:
        return SingleThreadedExecutor(context=ctx)
    if executor_name == MULTI:
        return MultiThreadedExecutor(context=ctx)
    if executor_name == EVENTS:
        return EventsExecutor(context=ctx)
    raise ValueError(executor_name)


def drive(executor: Executor, mode: str, bench: Bench, duration: float, out: Path) -> None:
    """Spin ``executor`` with ``mode``; the watchdog snapshots at the deadline."""
    from rclpy.task import Future

    start = time.monotonic()
    begin_at = start + WARMUP_S
    deadline = begin_at + duration
    result: JsonDict = {}
    snap_done = threading.Event()

    def watchdog() -> None:
        time.sleep(max(0.0, begin_at - time.monotonic()))
        bench.begin()
        time.sleep(max(0.0, deadline - time.monotonic()))
        result.update(bench.snapshot())
        result["spin_returned"] = False
        result["snapshot_at"] = time.time()
        write_json_atomic(out, result)
        snap_done.set()
        if mode == SPIN:
            executor.shutdown(timeout_sec=STOP_TIMEOUT_S)

    thread = threading.Thread(target=watchdog, name="bench-watchdog", daemon=True)
    thread.start()
    if mode == SPIN:
        executor.spin()
    elif mode == SPIN_ONCE:
        while (now := time.monotonic()) < deadline:
            executor.spin_once(timeout_sec=min(SPIN_ONCE_TIMEOUT_S, deadline - now))
    elif mode == SPIN_UNTIL_FUTURE:
        executor.spin_until_future_complete(Future(), timeout_sec=deadline - time.monotonic())
    else:
        raise ValueError(mode)
    snap_done.wait()
    result["spin_returned"] = True
    result["spin_returned_after_deadline_s"] = time.monotonic() - deadline
    write_json_atomic(out, result)


def run_sleep_control(duration: float, out: Path) -> int:
    """Jitter control without ROS: a time.sleep() loop serving all jitter rates.

    Shows how much lateness the machine (VM scheduling, other load) adds by itself.
    """
    t0 = time.monotonic()
    periods = {r: 1.0 / r for r in JITTER_RATES_HZ}
    times: dict[float, list[float]] = {r: [] for r in JITTER_RATES_HZ}
    next_due = {r: t0 + periods[r] for r in JITTER_RATES_HZ}
    begin = t0 + WARMUP_S
    end = begin + duration
    cpu0 = 0.0
    measuring = False
    while (now := time.monotonic()) < end:
        if not measuring and now >= begin:
            cpu0, measuring = _cpu_s(), True
        rate = min(next_due, key=lambda r: next_due[r])
        time.sleep(max(0.0, next_due[rate] - now))
        t = time.monotonic()
        times[rate].append(t)
        served = np.floor((t - t0) / periods[rate] + EARLY_TOLERANCE_FRACTION)
        next_due[rate] = t0 + (float(served) + 1.0) * periods[rate]
    wall = time.monotonic() - begin
    rates = [lateness_stats(times[r], t0, periods[r], begin, end) for r in JITTER_RATES_HZ]
    write_json_atomic(out, {
        "wall_s": wall,
        "cpu_pct": PERCENT * (_cpu_s() - cpu0) / wall,
        "rates": rates,
        "timers_fired": sum(x["timers_fired"] for x in rates),
        "spin_returned": True,
    })
    return 0


def run_child(kind: str, driver: str, duration: float, out: Path) -> int:
    """Entry point of a child process: one (kind, driver) case."""
    if DRIVERS[driver][1] == SLEEP:
        return run_sleep_control(duration, out)
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.utilities import get_rmw_implementation_identifier

    executor_name, mode = DRIVERS[driver]
    bench_cls, rate = BENCHES[kind]
    ctx = Context()
    rclpy.init(context=ctx)
    node: Node | None = None
    executor: Executor | None = None
    try:
        node = Node(f"bench_{kind}", context=ctx)
        executor = make_executor(executor_name, ctx)
        bench = bench_cls(node, rate)
        bench.setup()
        executor.add_node(node)
        drive(executor, mode, bench, duration, out)
        data = json.loads(out.read_text())
        data["rmw"] = get_rmw_implementation_identifier()
        data["domain_id"] = os.environ.get("ROS_DOMAIN_ID")
        write_json_atomic(out, data)
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=STOP_TIMEOUT_S)
        if node is not None:
            node.destroy_node()
        ctx.try_shutdown()
    return 0


# --- parent side ---------------------------------------------------------------
@dataclass
class CaseResult:
    """Outcome of one child process."""

    kind: str
    driver: str
    duration_s: float
    status: str
    data: JsonDict
    returncode: int | None
    stderr_tail: str

    def as_json(self) -> JsonDict:
        executor_name, mode = DRIVERS[self.driver]
        return {
            "kind": self.kind,
            "driver": self.driver,
            "executor": executor_name,
            "spin_mode": mode,
            "duration_s": self.duration_s,
            "status": self.status,
            "returncode": self.returncode,
            "result": self.data,
            "stderr_tail": self.stderr_tail,
        }


def _read_result(path: Path) -> JsonDict:
    try:
        data: JsonDict = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data


def run_case(kind: str, driver: str, duration: float) -> CaseResult:
    """Run one case in a child process with a hard timeout."""
    env = os.environ.copy()
    env["ROS_DOMAIN_ID"] = str(random.randint(DOMAIN_ID_MIN, DOMAIN_ID_MAX))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = DISCOVERY_RANGE
    hard_timeout = STARTUP_ALLOWANCE_S + WARMUP_S + duration + HANG_GRACE_S
    with tempfile.TemporaryDirectory(prefix="bench_exec_") as tmp:
        out = Path(tmp) / "result.json"
        err_path = Path(tmp) / "stderr.txt"
        cmd = [
            sys.executable,
            os.path.abspath(__file__),
            "--case",
            kind,
            "--driver",
            driver,
            "--duration",
            str(duration),
            "--result",
            str(out),
        ]
        started = time.monotonic()
        killed_reason = ""
        with err_path.open("wb") as err_f:
            proc = subprocess.Popen(
                cmd,
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=err_f,
                start_new_session=True,
            )
            while proc.poll() is None:
                now = time.monotonic()
                data = _read_result(out)
                snap_at = data.get("snapshot_at")
                if snap_at is not None and time.time() - snap_at > HANG_GRACE_S:
                    killed_reason = (
                        f"hung: spin() ignored stop, killed after {HANG_GRACE_S:.0f}s"
                    )
                elif now - started > hard_timeout:
                    killed_reason = f"hung: killed after {hard_timeout:.0f}s"
                if killed_reason:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
                    break
                time.sleep(PARENT_POLL_S)
        data = _read_result(out)
        stderr_tail = err_path.read_text(errors="replace")[-2000:]
    rc = proc.returncode
    fired = data.get("timers_fired")
    notes = []
    if killed_reason:
        notes.append(killed_reason)
    elif rc != 0:
        notes.append(f"crashed rc={rc}")
    if not data:
        notes.append("no result")
    elif fired == 0:
        notes.append("timers fired: 0")
    status = "; ".join(notes) if notes else "ok"
    return CaseResult(kind, driver, duration, status, data, rc, stderr_tail)


def machine_info() -> JsonDict:
    """Platform, CPU, Python and rclpy versions (bench_common's, without the load)."""
    info = common_machine_info()
    return {key: info[key] for key in ("platform", "cpu_model", "cpu_count", "python", "rclpy")}


def _fmt(value: Any, spec: str = ".1f") -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return format(value, spec)
    return str(value)


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def render(info: JsonDict, results: Sequence[CaseResult]) -> str:
    parts = ["## Machine", ""]
    parts += [f"- {k}: {v}" for k, v in info.items()]
    tp = [r for r in results if r.kind == KIND_THROUGHPUT]
    if tp:
        title = (
            f"## Throughput (target {THROUGHPUT_RATE_HZ:.0f} msg/s, UInt64, "
            f"reliable depth {QOS_DEPTH}, same node)"
        )
        parts += ["", title, ""]
        rows = [
            [
                r.driver,
                r.status,
                _fmt(r.data.get("timers_fired")),
                _fmt(r.data.get("sent_per_s")),
                _fmt(r.data.get("received")),
                _fmt(r.data.get("received_per_s")),
                _fmt(r.data.get("delivered_pct_of_sent")),
                _fmt(r.data.get("cpu_pct")),
            ]
            for r in tp
        ]
        parts.append(table(
            ["driver", "status", "timers fired", "sent/s", "received", "recv/s",
             "recv % of sent", "CPU %"],
            rows,
        ))
    jt = [r for r in results if r.kind == KIND_JITTER]
    if jt:
        parts += ["", "## Timer jitter (lateness vs. ideal schedule, ms)", ""]
        rows = []
        for r in jt:
            for rate in r.data.get("rates", []) or [{}]:
                rows.append([
                    r.driver,
                    _fmt(rate.get("rate_hz"), ".0f"),
                    _fmt(r.duration_s, ".0f"),
                    r.status,
                    f"{_fmt(rate.get('timers_fired'))}/{_fmt(rate.get('expected'), '.0f')}",
                    _fmt(rate.get("p50_ms"), ".2f"),
                    _fmt(rate.get("p99_ms"), ".2f"),
                    _fmt(rate.get("max_ms"), ".2f"),
                    _fmt(rate.get("missed_periods")),
                ])
        parts.append(table(
            ["driver", "Hz", "s", "status", "fired/expected", "p50", "p99", "max",
             "missed periods"],
            rows,
        ))
    idle = [r for r in results if r.kind == KIND_IDLE]
    if idle:
        parts += ["", f"## Idle CPU (one {IDLE_TIMER_HZ:.0f} Hz no-op timer)", ""]
        rows = [
            [
                r.driver,
                r.status,
                f"{_fmt(r.data.get('timers_fired'))}/{_fmt(r.data.get('expected'), '.0f')}",
                _fmt(r.data.get("cpu_pct"), ".2f"),
            ]
            for r in idle
        ]
        parts.append(table(["driver", "status", "fired/expected", "CPU % (process/wall)"], rows))
    return "\n".join(parts)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--quick", action="store_true", help="short durations (< 60 s total)")
    p.add_argument("--throughput-seconds", type=float, default=None)
    p.add_argument("--jitter-seconds", type=float, default=None)
    p.add_argument("--idle-seconds", type=float, default=None)
    p.add_argument("--only", choices=KINDS, action="append", help="run only these sections")
    p.add_argument("--jitter-drivers", nargs="+", choices=tuple(DRIVERS), default=None)
    p.add_argument("--json", type=Path, default=None, help="write results as JSON here")
    # internal: child-process mode
    p.add_argument("--case", choices=KINDS, help=argparse.SUPPRESS)
    p.add_argument("--driver", choices=tuple(DRIVERS), help=argparse.SUPPRESS)
    p.add_argument("--duration", type=float, help=argparse.SUPPRESS)
    p.add_argument("--result", type=Path, help=argparse.SUPPRESS)
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.case:
        return run_child(args.case, args.driver, args.duration, args.result)

    tp_s = args.throughput_seconds or (QUICK_THROUGHPUT_S if args.quick else DEFAULT_THROUGHPUT_S)
    jt_s = args.jitter_seconds or (QUICK_JITTER_S if args.quick else DEFAULT_JITTER_S)
    idle_s = args.idle_seconds or (QUICK_IDLE_S if args.quick else DEFAULT_IDLE_S)
    kinds = args.only or list(KINDS)
    plan: list[tuple[str, str, float]] = []
    if KIND_THROUGHPUT in kinds:
        plan += [(KIND_THROUGHPUT, d, tp_s) for d in THROUGHPUT_DRIVERS]
    if KIND_JITTER in kinds:
        for d in args.jitter_drivers or JITTER_DRIVERS:
            plan.append((KIND_JITTER, d, min(jt_s, PROBE_S) if d in PROBE_ONLY_DRIVERS else jt_s))
    if KIND_IDLE in kinds:
        plan += [(KIND_IDLE, d, idle_s) for d in IDLE_DRIVERS]

    info = machine_info()
    t_start = time.monotonic()
    results: list[CaseResult] = []
    for kind, driver, dur in plan:
        print(f"[bench] {kind:<10} {driver:<26} {dur:.0f}s ...", end=" ", flush=True)
        res = run_case(kind, driver, dur)
        results.append(res)
        print(res.status, flush=True)
    total_s = time.monotonic() - t_start
    rmw = next((r.data["rmw"] for r in results if "rmw" in r.data), "unknown")
    info["rmw"] = rmw
    info["total_runtime_s"] = round(total_s, 1)
    print()
    print(render(info, results))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(
            {
                "machine": info,
                "config": {
                    "quick": args.quick,
                    "throughput_s": tp_s,
                    "jitter_s": jt_s,
                    "idle_s": idle_s,
                    "warmup_s": WARMUP_S,
                    "throughput_rate_hz": THROUGHPUT_RATE_HZ,
                    "qos_depth": QOS_DEPTH,
                    "jitter_rates_hz": list(JITTER_RATES_HZ),
                    "idle_timer_hz": IDLE_TIMER_HZ,
                    "spin_once_timeout_s": SPIN_ONCE_TIMEOUT_S,
                },
                "cases": [r.as_json() for r in results],
            },
            indent=2,
        ))
        print(f"\nJSON written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
