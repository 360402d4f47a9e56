#!/usr/bin/env python3
"""Benchmark the GenoM framework against raw rclpy doing the same job, in the same run.

Method. Every case runs in child processes (this script re-invoked with ``--child``), each
owning a private ``rclpy.Context``; the processes of one case share a random ``ROS_DOMAIN_ID``
in 100..200 with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, and the parent enforces hard
timeouts. Each case runs once per executor (``HILARE_EXECUTOR=single`` and ``events``); every
process is driven by ``executor.spin_once(timeout)`` loops, never ``spin()``
(``EventsExecutor.spin()`` fires no timers on these wheels). Readiness is waited for
(service/action discovery, subscription data, all with timeouts), never slept for.

Framework and raw are measured **interleaved**, request by request, in the same processes
(the framework module and the raw node side by side on one executor), so that both see the
same machine load: on a shared 2-core VM the p50 of one variant moves by up to 2x between
runs, which sequential runs would turn into fake ratios. Round trips and latency cross a
process boundary, as between a module and its clients: a server process and a measuring
client process. Times are ``time.perf_counter`` (CLOCK_MONOTONIC, system-wide on Linux, hence
comparable across processes); percentiles are taken after a warm-up.

1. control request: ``ModuleClient.call`` of a ``GenomModule`` control request
   (``hilare_msgs/srv/CounterSetStep``, the handler returns ``ReportCatalog.OK``) until the
   response arrives, alternating with a raw ``create_client``/``create_service`` pair.
2. poster: the writer process alternates, every ``POSTER_PERIOD_S``, a ``PosterWriter.write`` and
   a raw ``publish`` (header stamp set by hand) of a ``CounterState`` carrying the
   ``perf_counter_ns()`` taken just before the write; the reader process records the latency in
   ``PosterReader``'s ``on_update`` and in the raw subscription callback. Same QoS
   (``POSTER_QOS``: reliable, transient-local, keep-last 1) on both.
3. execution request: ``ModuleClient.send`` until ``ExecHandle.final`` resolves, for a request
   whose main codel ends at its first step, alternating with a raw ``ActionServer`` whose
   execute callback succeeds at once (``hilare_msgs/action/CounterWait``); module and raw server
   are separate processes here, so the module's task timer does not slow the raw server.
   GenoM steps codels only when the execution task wakes up, so the framework round trip
   includes waiting for the next wake-up (uniform in [0, period]). The module measures that
   wait per activity (clock time of the first step minus acceptance time) and returns it in
   ``Result.waited``; the table gives the round trip as measured and minus that wait, for a
   1 ms task and a 50 ms (20 Hz) one.
4. timer jitter: a ``GenomModule`` with a 20 Hz and a 50 Hz task whose permanent codels record
   their wake-up time (node clock, the timers' own clock) and a raw node with the same two
   timers, in two processes running at the same time. Lateness against the ideal schedule
   ``t0 + k * period`` (the oldest unserved tick), p50, p99, max, missed periods; for the
   module also its own ``TaskTiming`` count of missed periods.
5. idle CPU: process CPU time / wall time of a ``GenomModule`` with one 20 Hz task and no
   activity, of the ``counter`` module idle, and of a raw node with one 20 Hz no-op timer.

Usage::

    scripts/run.sh python scripts/bench_framework.py [--quick] [--samples N]
        [--jitter-seconds S] [--idle-seconds S] [--executors single events]
        [--only SECTION ...] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any, Optional

import rclpy
from bench_common import (
    NS_PER_S,
    PERCENT,
    JsonDict,
    fmt,
    isolated_env,
    lateness_stats,
    machine_info,
    markdown_table,
    ratio,
    read_json,
    start_child,
    stop_child,
    summarize,
    tail,
    trend,
    wait_child,
    write_json_atomic,
)
from rclpy.action import ActionClient, ActionServer
from rclpy.action.server import ServerGoalHandle
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from hilare.counter.node import CounterModule
from hilare.genom.activity import Activity
from hilare.genom.client import ModuleClient, spin_until
from hilare.genom.config import ModuleConfig
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterReader
from hilare.genom.reports import ReportCatalog
from hilare.genom.runtime import make_executor
from hilare.genom.states import ActivityState
from hilare_msgs.action import CounterWait
from hilare_msgs.msg import CounterState
from hilare_msgs.srv import CounterSetStep

# --- configuration ------------------------------------------------------------------------------
EXECUTORS: tuple[str, ...] = ("single", "events")
EXECUTOR_ENV = "HILARE_EXECUTOR"
FW = "framework"
RAW = "raw"
BOTH = "both"
COUNTER = "counter"
VARIANTS = (FW, RAW)

BENCH_MODULE = "bench_fw"
RAW_NODE = "bench_raw"
CLIENT_NODE = "bench_client"
CONTROL_REQUEST = "set_step"
EXEC_REQUEST = "wait"
POSTER = "state"
MAIN_TASK = "main"

DEFAULT_SAMPLES = 2000
DEFAULT_WARMUP = 200
QUICK_SAMPLES = 300
QUICK_WARMUP = 50
SLOW_EXEC_MAX_SAMPLES = 300  # the 50 ms case costs ~half a period per framework sample
QUICK_SLOW_EXEC_MAX_SAMPLES = 20
SLOW_EXEC_WARMUP = 5

EXEC_FAST_PERIOD_S = 0.001
EXEC_SLOW_PERIOD_S = 0.05
IDLE_TASK_HZ = 20.0
IDLE_TASK_PERIOD_S = 1.0 / IDLE_TASK_HZ  # the control/poster module has one idle 20 Hz task
POSTER_PERIOD_S = 0.002  # one write every 2 ms, framework and raw in turn

JITTER_RATES_HZ: tuple[float, ...] = (20.0, 50.0)
DEFAULT_JITTER_S = 10.0
QUICK_JITTER_S = 1.5
DEFAULT_IDLE_S = 5.0
QUICK_IDLE_S = 1.0
WARMUP_S = 0.5

SPIN_STEP_S = 0.1  # spin_once timeout of servers, jitter and idle loops
CLIENT_STEP_S = 0.01  # spin_once timeout while waiting for a reply
DISCOVERY_TIMEOUT_S = 10.0
CALL_TIMEOUT_S = 2.0
STARTUP_ALLOWANCE_S = 20.0  # interpreter start, imports, rclpy.init
PER_SAMPLE_ALLOWANCE_S = 0.02  # measuring budget per control round trip (p99 ~ 2 ms)
EXEC_PER_SAMPLE_ALLOWANCE_S = 0.06  # action round trips grow to ~30 ms with the goal history
SLOW_PER_SAMPLE_ALLOWANCE_S = 0.15
POSTER_SAMPLE_ALLOWANCE_S = 3 * POSTER_PERIOD_S
SERVER_EXTRA_S = 10.0  # a server outlives its clients' hard timeout by this much at most

RATIO_TARGET_POSTER = 1.5
RATIO_TARGET_CONTROL = 1.5
RATIO_TARGET_EXEC = 2.0

POSTER_QOS_RAW = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""The framework's POSTER_QOS, spelled out for the raw side."""

# child roles
ROLE_SERVER = "server"
ROLE_CONTROL = "control-client"
ROLE_EXEC = "exec-client"
ROLE_READER = "poster-reader"
ROLE_JITTER = "jitter"
ROLE_IDLE = "idle"
ROLES = (ROLE_SERVER, ROLE_CONTROL, ROLE_EXEC, ROLE_READER, ROLE_JITTER, ROLE_IDLE)
SERVE_CONTROL = "control"
SERVE_EXEC = "exec"
SERVE_POSTER = "poster"
CLIENT = "client"  # name of the measuring process's result in a case

# cases (sections of the report)
M_CONTROL = "control"
M_POSTER = "poster"
M_EXEC_FAST = "exec_1ms"
M_EXEC_SLOW = "exec_50ms"
M_JITTER = "jitter"
M_IDLE = "idle"
SECTION_OF = {M_CONTROL: "control", M_POSTER: "poster", M_EXEC_FAST: "exec",
              M_EXEC_SLOW: "exec", M_JITTER: "jitter", M_IDLE: "idle"}
SECTIONS = ("control", "poster", "exec", "jitter", "idle")

WakeHook = Callable[[str, float], None]
"""Called at every task wake-up with the task name and the node-clock time [s]."""


# --- the nodes under test -----------------------------------------------------------------------
class BenchModule(GenomModule[ModuleConfig]):
    """A tiny module: tasks at the given periods (a permanent codel only with ``on_wake``), a
    control request, an execution request on the first task whose main codel ends at once,
    and a poster."""

    def __init__(
        self, context: Context, periods: Mapping[str, float], on_wake: Optional[WakeHook] = None
    ) -> None:
        super().__init__(BENCH_MODULE, context=context)
        self.task_t0: dict[str, float] = {}
        self.poster = self.add_poster(POSTER, CounterState)
        for name, period in periods.items():
            self.task_t0[name] = self.now_seconds()
            codel = self._permanent(name, on_wake) if on_wake is not None else None
            self.add_task(name, period, permanent=codel)
        self.add_control_request(CONTROL_REQUEST, CounterSetStep, self._set_step)
        self.add_execution_request(EXEC_REQUEST, CounterWait, next(iter(periods)), self._main)

    @staticmethod
    def _permanent(name: str, on_wake: WakeHook) -> Callable[[float], None]:
        def codel(now: float) -> None:
            on_wake(name, now)

        return codel

    @staticmethod
    def _set_step(request: Any, response: Any) -> Any:
        response.previous_step = request.step
        return ReportCatalog.OK

    @staticmethod
    def _main(act: Activity) -> ActivityState:
        act.output.waited = act.now - act.created_at  # the wait for this task wake-up
        return act.finish(ReportCatalog.OK)


class RawServer:
    """The raw rclpy counterpart of :class:`BenchModule`: service, action, topic, timers."""

    def __init__(
        self, context: Context, periods: Mapping[str, float], on_wake: Optional[WakeHook] = None
    ) -> None:
        self.node = Node(RAW_NODE, context=context)
        self.fired: dict[str, int] = {}
        self.task_t0: dict[str, float] = {}
        self.node.create_service(CounterSetStep, f"~/{CONTROL_REQUEST}", self._set_step)
        self.action = ActionServer(self.node, CounterWait, f"~/{EXEC_REQUEST}", self._execute)
        self.publisher = self.node.create_publisher(CounterState, f"~/{POSTER}", POSTER_QOS_RAW)
        for name, period in periods.items():
            self.fired[name] = 0
            self.task_t0[name] = self.now()
            self.node.create_timer(period, self._timer_callback(name, on_wake))

    def now(self) -> float:
        """Node clock [s]."""
        return self.node.get_clock().now().nanoseconds / NS_PER_S

    def _timer_callback(self, name: str, on_wake: Optional[WakeHook]) -> Callable[[], None]:
        def callback() -> None:
            now = self.now()
            self.fired[name] += 1
            if on_wake is not None:
                on_wake(name, now)

        return callback

    def publish(self, sequence: int) -> None:
        """What a raw node does to publish a dated value."""
        msg = CounterState(value=time.perf_counter_ns(), step=sequence)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(msg)

    @staticmethod
    def _set_step(request: Any, response: Any) -> Any:
        response.previous_step = request.step
        return response

    @staticmethod
    def _execute(goal_handle: ServerGoalHandle) -> Any:
        goal_handle.succeed()
        return CounterWait.Result(waited=0.0)

    def destroy(self) -> None:
        """Destroy the action server and the node."""
        self.action.destroy()
        self.node.destroy_node()


# --- child side ---------------------------------------------------------------------------------
def raw_executor(name: str, context: Context) -> Executor:
    """The rclpy executor called ``name``, built without the framework."""
    if name == "events":
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


@contextmanager
def ros_session(args: argparse.Namespace) -> Iterator[tuple[Context, Executor]]:
    """A private context and the case's executor (the framework's ``make_executor`` unless the
    process is raw only); both are shut down on exit."""
    os.environ[EXECUTOR_ENV] = args.executor
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    if args.variant == RAW:
        executor = raw_executor(args.executor, context)
    else:
        executor = make_executor(context)
    try:
        yield context, executor
    finally:
        executor.shutdown()
        context.try_shutdown()


def spin_for(executor: Executor, seconds: float, stop: Callable[[], bool] = lambda: False) -> None:
    """Spin with ``spin_once`` for ``seconds`` of wall time, or until ``stop()``."""
    deadline = time.monotonic() + seconds
    while not stop() and (now := time.monotonic()) < deadline:
        executor.spin_once(timeout_sec=min(SPIN_STEP_S, deadline - now))


def raw_wait(executor: Executor, future: Future, timeout_s: float) -> bool:
    """The raw equivalent of the framework's ``spin_until``."""
    deadline = time.monotonic() + timeout_s
    while not future.done():
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return False
        executor.spin_once(timeout_sec=min(CLIENT_STEP_S, remaining))
    return True


def cpu_figures(cpu0: float, wall0: float) -> JsonDict:
    """Process CPU time over wall time since ``(cpu0, wall0)``."""
    wall = time.monotonic() - wall0
    cpu = time.process_time() - cpu0
    return {"wall_s": wall, "cpu_pct": PERCENT * cpu / wall if wall > 0 else None}


def child_server(args: argparse.Namespace) -> int:
    """The module and/or the raw node (``--variant``), serving until SIGTERM; with
    ``--serve poster`` a timer writes the framework and the raw poster in turn."""
    stopping: list[bool] = []

    def on_term(_signum: int, _frame: Optional[FrameType]) -> None:
        stopping.append(True)

    signal.signal(signal.SIGTERM, on_term)
    with ros_session(args) as (context, executor):
        module = BenchModule(context, {MAIN_TASK: args.period}) if args.variant != RAW else None
        raw = RawServer(context, {}) if args.variant != FW else None
        for node in (module, raw.node if raw else None):
            if node is not None:
                executor.add_node(node)
        if args.serve == SERVE_POSTER and module is not None and raw is not None:
            writes = [0]
            writer, publisher = module.poster, raw

            def write_in_turn() -> None:
                writes[0] += 1
                if writes[0] % 2:
                    writer.write(CounterState(value=time.perf_counter_ns(), step=writes[0]))
                else:
                    publisher.publish(writes[0])

            raw.node.create_timer(POSTER_PERIOD_S, write_in_turn)
        cpu0, wall0 = time.process_time(), time.monotonic()
        spin_for(executor, args.budget, stop=lambda: bool(stopping))
        result = cpu_figures(cpu0, wall0)
        if module is not None:
            executor.remove_node(module)
            module.destroy_node()
        if raw is not None:
            executor.remove_node(raw.node)
            raw.destroy()
    write_json_atomic(args.out, result)
    return 0


@dataclass
class RoundTrips:
    """Round-trip samples of one variant."""

    rtt: list[float] = field(default_factory=list)
    tick_wait: list[float] = field(default_factory=list)
    failures: int = 0
    warmup_failures: int = 0

    def as_json(self) -> JsonDict:
        res: JsonDict = {
            "failures": self.failures,
            "warmup_failures": self.warmup_failures,
            "rtt": summarize(self.rtt) | trend(self.rtt),
        }
        if self.tick_wait:
            res["tick_wait"] = summarize(self.tick_wait)
            res["rtt_minus_tick"] = summarize(
                [r - w for r, w in zip(self.rtt, self.tick_wait, strict=True)]
            )
        return res


OneTrip = Callable[[int], Optional[tuple[float, Optional[float]]]]
"""One request: ``(round trip [s], tick wait [s] or None)``, or None when it failed."""


def measure_interleaved(
    trips: Mapping[str, OneTrip], warmup: int, samples: int, budget_s: float
) -> dict[str, RoundTrips]:
    """``warmup`` then ``samples`` requests of every variant, one variant after the other
    (order swapped at every iteration), within ``budget_s``."""
    results = {name: RoundTrips() for name in trips}
    order = list(trips)
    deadline = time.monotonic() + budget_s
    for i in range(warmup + samples):
        if time.monotonic() > deadline:
            break
        for name in order if i % 2 == 0 else order[::-1]:
            got = trips[name](i)
            res = results[name]
            if i < warmup:
                res.warmup_failures += got is None
            elif got is None:
                res.failures += 1
            else:
                res.rtt.append(got[0])
                if got[1] is not None:
                    res.tick_wait.append(got[1])
    return results


def write_trips(args: argparse.Namespace, results: Mapping[str, RoundTrips],
                discovery_s: float) -> None:
    data: JsonDict = {name: res.as_json() for name, res in results.items()}
    data["discovery_s"] = discovery_s
    data["requested"] = args.samples
    data["failures"] = sum(res.failures for res in results.values())
    write_json_atomic(args.out, data)


def child_control_client(args: argparse.Namespace) -> int:
    """Control request round trips, ``ModuleClient.call`` and raw ``call_async`` in turn."""
    with ros_session(args) as (context, executor):
        node = Node(CLIENT_NODE, context=context)
        executor.add_node(node)
        began = time.monotonic()
        module = ModuleClient(node, BENCH_MODULE)
        module.service_client(CONTROL_REQUEST, CounterSetStep)
        client = node.create_client(CounterSetStep, f"/{RAW_NODE}/{CONTROL_REQUEST}")
        ready = module.wait_for_servers(DISCOVERY_TIMEOUT_S) and client.wait_for_service(
            timeout_sec=max(0.0, DISCOVERY_TIMEOUT_S - (time.monotonic() - began))
        )
        discovery = time.monotonic() - began

        def framework(i: int) -> Optional[tuple[float, Optional[float]]]:
            begin = time.perf_counter()
            future = module.call(CONTROL_REQUEST, CounterSetStep, step=i)
            if not spin_until(executor, future, CALL_TIMEOUT_S):
                return None
            elapsed = time.perf_counter() - begin
            return (elapsed, None) if future.result().report.code == 0 else None

        def raw(i: int) -> Optional[tuple[float, Optional[float]]]:
            begin = time.perf_counter()
            future = client.call_async(CounterSetStep.Request(step=i))
            if not raw_wait(executor, future, CALL_TIMEOUT_S):
                return None
            return time.perf_counter() - begin, None

        if not ready:
            write_json_atomic(args.out, {"error": "services not discovered"})
            return 1
        results = measure_interleaved({FW: framework, RAW: raw}, args.warmup, args.samples,
                                      args.budget)
        executor.remove_node(node)
        node.destroy_node()
    write_trips(args, results, discovery)
    return 0


def child_exec_client(args: argparse.Namespace) -> int:
    """Execution request round trips (goal sent → final result), framework and raw in turn."""
    with ros_session(args) as (context, executor):
        node = Node(CLIENT_NODE, context=context)
        executor.add_node(node)
        began = time.monotonic()
        module = ModuleClient(node, BENCH_MODULE)
        module.action_client(EXEC_REQUEST, CounterWait)
        action = ActionClient(node, CounterWait, f"/{RAW_NODE}/{EXEC_REQUEST}")
        ready = module.wait_for_servers(DISCOVERY_TIMEOUT_S) and action.wait_for_server(
            timeout_sec=max(0.0, DISCOVERY_TIMEOUT_S - (time.monotonic() - began))
        )
        discovery = time.monotonic() - began

        def framework(_i: int) -> Optional[tuple[float, Optional[float]]]:
            begin = time.perf_counter()
            handle = module.send(EXEC_REQUEST, CounterWait, duration=0.0)
            if not spin_until(executor, handle.final, CALL_TIMEOUT_S):
                return None
            elapsed = time.perf_counter() - begin
            reply = handle.final.result()
            return (elapsed, float(reply.result.waited)) if reply.ok else None

        def raw(_i: int) -> Optional[tuple[float, Optional[float]]]:
            begin = time.perf_counter()
            done = Future()

            def on_goal(sent: Future) -> None:
                handle = sent.result()
                if handle is None or not handle.accepted:
                    done.set_result(None)
                    return
                handle.get_result_async().add_done_callback(
                    lambda res: done.set_result(res.result())
                )

            action.send_goal_async(CounterWait.Goal(duration=0.0)).add_done_callback(on_goal)
            if not raw_wait(executor, done, CALL_TIMEOUT_S) or done.result() is None:
                return None
            return time.perf_counter() - begin, None

        if not ready:
            write_json_atomic(args.out, {"error": "action servers not discovered"})
            return 1
        results = measure_interleaved({FW: framework, RAW: raw}, args.warmup, args.samples,
                                      args.budget)
        executor.remove_node(node)
        node.destroy_node()
    write_trips(args, results, discovery)
    return 0


def child_poster_reader(args: argparse.Namespace) -> int:
    """Poster latency, write in the writer process → callback here, both variants."""
    latencies: dict[str, list[float]] = {FW: [], RAW: []}
    sequences: dict[str, list[int]] = {FW: [], RAW: []}
    wanted = args.warmup + args.samples

    def recorder(variant: str) -> Callable[[Any], None]:
        def on_update(msg: Any) -> None:
            latencies[variant].append((time.perf_counter_ns() - msg.value) / NS_PER_S)
            sequences[variant].append(int(msg.step))

        return on_update

    def done() -> bool:
        return all(len(lat) >= wanted for lat in latencies.values())

    with ros_session(args) as (context, executor):
        node = Node(CLIENT_NODE, context=context)
        PosterReader(node, f"/{BENCH_MODULE}/{POSTER}", CounterState, on_update=recorder(FW))
        node.create_subscription(CounterState, f"/{RAW_NODE}/{POSTER}", recorder(RAW),
                                 POSTER_QOS_RAW)
        executor.add_node(node)
        spin_for(executor, DISCOVERY_TIMEOUT_S + args.budget, stop=done)
        executor.remove_node(node)
        node.destroy_node()
    data: JsonDict = {"requested": args.samples, "failures": 0}
    for variant in VARIANTS:
        window = sequences[variant][args.warmup:wanted]
        missing = max(0, wanted - len(latencies[variant]))
        data["failures"] += missing
        data[variant] = {
            "latency": summarize(latencies[variant][args.warmup:wanted]),
            "received": len(latencies[variant]),
            # writes alternate, so consecutive sequence numbers of one variant differ by 2
            "lost_in_window": (window[-1] - window[0]) // 2 + 1 - len(window) if window else 0,
            "failures": missing,
        }
    write_json_atomic(args.out, data)
    return 0


def child_jitter(args: argparse.Namespace) -> int:
    """Wake-up lateness of tasks (framework) or timers (raw) at every rate of JITTER_RATES_HZ."""
    periods = {f"t{rate:.0f}": 1.0 / rate for rate in JITTER_RATES_HZ}
    wakes: dict[str, list[float]] = {name: [] for name in periods}

    def on_wake(name: str, now: float) -> None:
        wakes[name].append(now)

    with ros_session(args) as (context, executor):
        module: Optional[BenchModule] = None
        raw: Optional[RawServer] = None
        if args.variant == RAW:
            raw = RawServer(context, periods, on_wake=on_wake)
            node: Node = raw.node
            task_t0 = raw.task_t0
        else:
            module = BenchModule(context, periods, on_wake=on_wake)
            node = module
            task_t0 = module.task_t0

        def clock() -> float:
            return node.get_clock().now().nanoseconds / NS_PER_S

        executor.add_node(node)
        spin_for(executor, WARMUP_S)
        begin = clock()
        missed0 = {n: module.task_timing(n).missed_periods for n in periods} if module else {}
        cpu0, wall0 = time.process_time(), time.monotonic()
        spin_for(executor, args.duration)
        end = clock()
        result = cpu_figures(cpu0, wall0)
        rates = []
        for name, period in periods.items():
            stats = lateness_stats(wakes[name], task_t0[name], period, begin, end)
            if module is not None:
                missed = module.task_timing(name).missed_periods
                stats["task_timing_missed"] = missed - missed0[name]
            rates.append(stats)
        result["rates"] = rates
        executor.remove_node(node)
        if raw is not None:
            raw.destroy()
        else:
            node.destroy_node()
    write_json_atomic(args.out, result)
    return 0


def child_idle(args: argparse.Namespace) -> int:
    """CPU of an idle node: raw 20 Hz no-op timer, BenchModule with one 20 Hz task, counter."""
    with ros_session(args) as (context, executor):
        raw: Optional[RawServer] = None
        fired: Callable[[], int]
        if args.variant == RAW:
            raw = RawServer(context, {MAIN_TASK: IDLE_TASK_PERIOD_S})
            node: Node = raw.node
            server = raw

            def fired() -> int:
                return server.fired[MAIN_TASK]
        elif args.variant == COUNTER:
            counter = CounterModule(context=context)
            node = counter

            def fired() -> int:
                return counter.task_timing("count").steps
        else:
            module = BenchModule(context, {MAIN_TASK: IDLE_TASK_PERIOD_S})
            node = module

            def fired() -> int:
                return module.task_timing(MAIN_TASK).steps
        executor.add_node(node)
        spin_for(executor, WARMUP_S)
        fired0 = fired()
        cpu0, wall0 = time.process_time(), time.monotonic()
        spin_for(executor, args.duration)
        result = cpu_figures(cpu0, wall0)
        result["fired"] = fired() - fired0
        result["expected"] = result["wall_s"] * IDLE_TASK_HZ
        executor.remove_node(node)
        if raw is not None:
            raw.destroy()
        else:
            node.destroy_node()
    write_json_atomic(args.out, result)
    return 0


CHILDREN: dict[str, Callable[[argparse.Namespace], int]] = {
    ROLE_SERVER: child_server,
    ROLE_CONTROL: child_control_client,
    ROLE_EXEC: child_exec_client,
    ROLE_READER: child_poster_reader,
    ROLE_JITTER: child_jitter,
    ROLE_IDLE: child_idle,
}


# --- parent side --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Proc:
    """One child process of a case. Background processes (servers) are started first and
    stopped once every foreground (measuring) process has ended."""

    name: str
    role: str
    variant: str
    background: bool = False
    serve: str = SERVE_CONTROL
    period: float = IDLE_TASK_PERIOD_S


@dataclass
class Case:
    """One measurement for one executor: its processes and their results."""

    key: str
    executor: str
    procs: tuple[Proc, ...]
    budget_s: float
    samples: int = 0
    warmup: int = 0
    duration_s: float = 0.0
    status: str = "not run"
    data: dict[str, JsonDict] = field(default_factory=dict)
    stderr_tail: str = ""

    def hard_timeout(self) -> float:
        return STARTUP_ALLOWANCE_S + DISCOVERY_TIMEOUT_S + self.budget_s + self.duration_s

    def as_json(self) -> JsonDict:
        return {
            "key": self.key, "executor": self.executor,
            "processes": [p.__dict__ for p in self.procs], "samples": self.samples,
            "warmup": self.warmup, "duration_s": self.duration_s, "status": self.status,
            "results": self.data, "stderr_tail": self.stderr_tail,
        }


def child_cmd(case: Case, proc: Proc, out: Path) -> list[str]:
    budget = case.hard_timeout() + SERVER_EXTRA_S if proc.background else case.budget_s
    return [
        sys.executable, os.path.abspath(__file__), "--child", proc.role,
        "--variant", proc.variant, "--executor", case.executor, "--out", str(out),
        "--samples", str(case.samples), "--warmup", str(case.warmup),
        "--duration", str(case.duration_s), "--budget", str(budget),
        "--serve", proc.serve, "--period", str(proc.period),
    ]


def run_case(case: Case) -> None:
    """Start the servers, then the measuring processes together; wait with a hard timeout."""
    env = isolated_env({EXECUTOR_ENV: case.executor})
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="bench_fw_") as tmp_dir:
        tmp = Path(tmp_dir)
        ordered = sorted(case.procs, key=lambda p: not p.background)
        running = [
            (proc, start_child(child_cmd(case, proc, tmp / f"{proc.name}.json"), env,
                               tmp / f"{proc.name}.err"))
            for proc in ordered
        ]
        deadline = time.monotonic() + case.hard_timeout()
        for proc, child in running:
            if not proc.background and not wait_child(child, max(0.0, deadline - time.monotonic())):
                notes.append(f"{proc.name} killed after {case.hard_timeout():.0f} s")
        for proc, child in running:
            if proc.background and not stop_child(child):
                notes.append(f"{proc.name} killed")
        for proc, child in running:
            case.data[proc.name] = read_json(tmp / f"{proc.name}.json")
            if child.returncode not in (0, None) and not proc.background:
                notes.append(f"{proc.name} rc={child.returncode}")
            if "error" in case.data[proc.name]:
                notes.append(f"{proc.name}: {case.data[proc.name]['error']}")
            if case.data[proc.name].get("failures"):
                notes.append(f"{proc.name}: {case.data[proc.name]['failures']} failed")
            for variant in VARIANTS:
                result = case.data[proc.name].get(variant, {})
                got = (result.get("rtt") or result.get("latency") or {}).get("n")
                if got is not None and got < case.samples:
                    notes.append(f"{variant} truncated to {got}/{case.samples} (budget)")
        case.status = "; ".join(notes) or "ok"
        if case.status != "ok":
            case.stderr_tail = "".join(tail(tmp / f"{p.name}.err") for p in case.procs)


def build_plan(args: argparse.Namespace) -> list[Case]:
    """Every case for each executor."""
    samples, warmup = args.samples, args.warmup
    slow = min(samples, QUICK_SLOW_EXEC_MAX_SAMPLES if args.quick else SLOW_EXEC_MAX_SAMPLES)
    pairs = 2 * (samples + warmup)  # framework and raw requests
    plan: list[Case] = []
    for ex in args.executors:
        plan += [
            Case(M_CONTROL, ex, (
                Proc("server", ROLE_SERVER, BOTH, True, SERVE_CONTROL, IDLE_TASK_PERIOD_S),
                Proc(CLIENT, ROLE_CONTROL, BOTH),
            ), pairs * PER_SAMPLE_ALLOWANCE_S, samples, warmup),
            Case(M_POSTER, ex, (
                Proc("writer", ROLE_SERVER, BOTH, True, SERVE_POSTER, IDLE_TASK_PERIOD_S),
                Proc(CLIENT, ROLE_READER, BOTH),
            ), pairs * POSTER_SAMPLE_ALLOWANCE_S, samples, warmup),
            Case(M_EXEC_FAST, ex, (
                Proc("server_fw", ROLE_SERVER, FW, True, SERVE_EXEC, EXEC_FAST_PERIOD_S),
                Proc("server_raw", ROLE_SERVER, RAW, True, SERVE_EXEC),
                Proc(CLIENT, ROLE_EXEC, BOTH),
            ), pairs * EXEC_PER_SAMPLE_ALLOWANCE_S, samples, warmup),
            Case(M_EXEC_SLOW, ex, (
                Proc("server_fw", ROLE_SERVER, FW, True, SERVE_EXEC, EXEC_SLOW_PERIOD_S),
                Proc("server_raw", ROLE_SERVER, RAW, True, SERVE_EXEC),
                Proc(CLIENT, ROLE_EXEC, BOTH),
            ), 2 * (slow + SLOW_EXEC_WARMUP) * SLOW_PER_SAMPLE_ALLOWANCE_S, slow,
                SLOW_EXEC_WARMUP),
            Case(M_JITTER, ex, (Proc(FW, ROLE_JITTER, FW), Proc(RAW, ROLE_JITTER, RAW)),
                 WARMUP_S, duration_s=args.jitter_seconds),
        ]
        plan += [
            Case(M_IDLE, ex, (Proc(variant, ROLE_IDLE, variant),), WARMUP_S,
                 duration_s=args.idle_seconds)
            for variant in (RAW, FW, COUNTER)
        ]
    if args.only:
        plan = [c for c in plan if SECTION_OF[c.key] in args.only]
    return plan


@dataclass(frozen=True)
class ComparisonRow:
    """One line of the framework/raw table."""

    label: str
    key: str
    fw_metric: str
    raw_metric: str
    target: Optional[float]


COMPARISONS: tuple[ComparisonRow, ...] = (
    ComparisonRow("1 control request round trip", M_CONTROL, "rtt", "rtt", RATIO_TARGET_CONTROL),
    ComparisonRow("2 poster write → on_update", M_POSTER, "latency", "latency",
                  RATIO_TARGET_POSTER),
    ComparisonRow("3 exec request, task 1 ms", M_EXEC_FAST, "rtt", "rtt", RATIO_TARGET_EXEC),
    ComparisonRow("3 ... minus tick wait", M_EXEC_FAST, "rtt_minus_tick", "rtt",
                  RATIO_TARGET_EXEC),
    ComparisonRow("3 exec request, task 50 ms", M_EXEC_SLOW, "rtt", "rtt", None),
    ComparisonRow("3 ... minus tick wait", M_EXEC_SLOW, "rtt_minus_tick", "rtt",
                  RATIO_TARGET_EXEC),
)


def find(cases: Sequence[Case], key: str, executor: str) -> Optional[Case]:
    return next((c for c in cases if (c.key, c.executor) == (key, executor)), None)


def comparison_rows(cases: Sequence[Case], executors: Sequence[str]) -> list[JsonDict]:
    """Framework and raw figures, and their ratios, of every comparison and executor."""
    rows = []
    for comp in COMPARISONS:
        for ex in executors:
            case = find(cases, comp.key, ex)
            if case is None:
                continue
            client = case.data.get(CLIENT, {})
            fw = client.get(FW, {}).get(comp.fw_metric, {})
            raw = client.get(RAW, {}).get(comp.raw_metric, {})
            r50 = ratio(fw.get("p50_ms"), raw.get("p50_ms"))
            r99 = ratio(fw.get("p99_ms"), raw.get("p99_ms"))
            met = None
            if comp.target is not None and r50 is not None and r99 is not None:
                met = (f"p50 {'yes' if r50 <= comp.target else 'NO'}, "
                       f"p99 {'yes' if r99 <= comp.target else 'NO'}")
            rows.append({
                "label": comp.label, "executor": ex, "framework": fw, "raw": raw,
                "ratio_p50": r50, "ratio_p99": r99, "target": comp.target, "target_met": met,
                "status": case.status,
            })
    return rows


def render(info: JsonDict, cases: Sequence[Case], rows: Sequence[JsonDict]) -> str:
    parts = ["## Machine", ""] + [f"- {k}: {v}" for k, v in info.items()]
    if rows:
        parts += ["", "## Framework vs raw rclpy (ms, two processes, interleaved; "
                  "ratio = framework/raw)", ""]
        parts.append(markdown_table(
            ["measurement", "executor", "fw p50", "fw p99", "raw p50", "raw p99", "ratio p50",
             "ratio p99", "target", "n fw/raw", "status"],
            [[
                r["label"], r["executor"], fmt(r["framework"].get("p50_ms"), ".3f"),
                fmt(r["framework"].get("p99_ms"), ".3f"), fmt(r["raw"].get("p50_ms"), ".3f"),
                fmt(r["raw"].get("p99_ms"), ".3f"), fmt(r["ratio_p50"]), fmt(r["ratio_p99"]),
                f"≤{r['target']}: {r['target_met']}" if r["target"] else "-",
                f"{fmt(r['framework'].get('n'))}/{fmt(r['raw'].get('n'))}", r["status"],
            ] for r in rows],
        ))
        notes = []
        for case in cases:
            fw = case.data.get(CLIENT, {}).get(FW, {})
            raw = case.data.get(CLIENT, {}).get(RAW, {}).get("rtt", {})
            if "tick_wait" in fw:
                wait, rtt = fw["tick_wait"], fw["rtt"]
                cpu = case.data.get("server_fw", {}).get("cpu_pct")
                raw_cpu = case.data.get("server_raw", {}).get("cpu_pct")
                notes.append(
                    f"- {case.key}/{case.executor}: tick wait p50 {fmt(wait.get('p50_ms'))} "
                    f"p99 {fmt(wait.get('p99_ms'))}; rtt p50 first→last 10 %: fw "
                    f"{fmt(rtt.get('first_p50_ms'))}→{fmt(rtt.get('last_p50_ms'))}, raw "
                    f"{fmt(raw.get('first_p50_ms'))}→{fmt(raw.get('last_p50_ms'))}; server "
                    f"CPU fw {fmt(cpu, '.0f')} %, raw {fmt(raw_cpu, '.0f')} %"
                )
        if notes:
            parts += ["", "Execution requests (ms): wait for the task wake-up (acceptance → "
                      "first codel step), drift of the round trip over the run, CPU of the "
                      "server processes:", *notes]
    jitter = [c for c in cases if c.key == M_JITTER]
    if jitter:
        parts += ["", "## Task timer jitter (lateness vs ideal schedule, ms; framework and raw "
                  "processes side by side)", ""]
        jitter_rows = []
        for case in jitter:
            for variant in VARIANTS:
                data = case.data.get(variant, {})
                for rate in data.get("rates", []) or [{}]:
                    jitter_rows.append([
                        variant, case.executor, fmt(rate.get("rate_hz"), ".0f"),
                        fmt(case.duration_s, ".0f"),
                        f"{fmt(rate.get('fired'))}/{fmt(rate.get('expected'), '.0f')}",
                        fmt(rate.get("p50_ms"), ".3f"), fmt(rate.get("p99_ms"), ".3f"),
                        fmt(rate.get("max_ms"), ".3f"), fmt(rate.get("missed_periods")),
                        fmt(rate.get("task_timing_missed")), fmt(data.get("cpu_pct")),
                        case.status,
                    ])
        parts.append(markdown_table(
            ["variant", "executor", "Hz", "s", "fired/expected", "p50", "p99", "max", "missed",
             "TaskTiming missed", "CPU %", "status"],
            jitter_rows,
        ))
    idle = [c for c in cases if c.key == M_IDLE]
    if idle:
        parts += ["", f"## Idle CPU (% of one core, process CPU / wall; {IDLE_TASK_HZ:.0f} Hz)",
                  ""]
        labels = {RAW: "raw node, one no-op timer", FW: "GenomModule, one task, no activity",
                  COUNTER: "counter module, idle"}
        idle_rows = []
        for case in idle:
            proc = case.procs[0]
            data = case.data.get(proc.name, {})
            idle_rows.append([
                labels[proc.variant], case.executor, fmt(case.duration_s, ".1f"),
                f"{fmt(data.get('fired'))}/{fmt(data.get('expected'), '.0f')}",
                fmt(data.get("cpu_pct")), case.status,
            ])
        parts.append(markdown_table(
            ["node", "executor", "s", "wake-ups/expected", "CPU %", "status"], idle_rows
        ))
    return "\n".join(parts)


def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    doc = __doc__.splitlines()[0] if __doc__ else None
    p = argparse.ArgumentParser(description=doc)
    p.add_argument("--quick", action="store_true", help="fewer samples, short runs (< 60 s)")
    p.add_argument("--samples", type=int, default=None,
                   help=f"round trips per variant after warm-up (default {DEFAULT_SAMPLES})")
    p.add_argument("--warmup", type=int, default=None)
    p.add_argument("--jitter-seconds", type=float, default=None,
                   help=f"per jitter case (default {DEFAULT_JITTER_S:.0f}; 600 official)")
    p.add_argument("--idle-seconds", type=float, default=None)
    p.add_argument("--executors", nargs="+", choices=EXECUTORS, default=list(EXECUTORS))
    p.add_argument("--only", choices=SECTIONS, action="append",
                   help="run only these sections (repeatable)")
    p.add_argument("--json", type=Path, default=None, help="write all results as JSON here")
    # internal: child-process mode
    p.add_argument("--child", choices=ROLES, help=argparse.SUPPRESS)
    p.add_argument("--variant", choices=(FW, RAW, BOTH, COUNTER), help=argparse.SUPPRESS)
    p.add_argument("--executor", choices=EXECUTORS, help=argparse.SUPPRESS)
    p.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    p.add_argument("--duration", type=float, default=0.0, help=argparse.SUPPRESS)
    p.add_argument("--budget", type=float, default=0.0, help=argparse.SUPPRESS)
    p.add_argument("--serve", choices=(SERVE_CONTROL, SERVE_EXEC, SERVE_POSTER),
                   default=SERVE_CONTROL, help=argparse.SUPPRESS)
    p.add_argument("--period", type=float, default=IDLE_TASK_PERIOD_S, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child is None:
        quick = args.quick
        if args.samples is None:
            args.samples = QUICK_SAMPLES if quick else DEFAULT_SAMPLES
        if args.warmup is None:
            args.warmup = QUICK_WARMUP if quick else DEFAULT_WARMUP
        if args.jitter_seconds is None:
            args.jitter_seconds = QUICK_JITTER_S if quick else DEFAULT_JITTER_S
        if args.idle_seconds is None:
            args.idle_seconds = QUICK_IDLE_S if quick else DEFAULT_IDLE_S
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    if args.child is not None:
        return CHILDREN[args.child](args)
    info = machine_info()
    plan = build_plan(args)
    started = time.monotonic()
    for case in plan:
        label = f"{case.key} {case.executor} {'/'.join(p.variant for p in case.procs)}"
        print(f"[bench] {label:<36}", end=" ", flush=True)
        case_start = time.monotonic()
        run_case(case)
        print(f"{case.status} ({time.monotonic() - case_start:.1f} s)", flush=True)
    info["total_runtime_s"] = round(time.monotonic() - started, 1)
    rows = comparison_rows(plan, args.executors)
    print()
    print(render(info, plan, rows))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "machine": info,
            "config": {
                "quick": args.quick, "samples": args.samples, "warmup": args.warmup,
                "jitter_s": args.jitter_seconds, "idle_s": args.idle_seconds,
                "executors": args.executors,
                "exec_periods_s": [EXEC_FAST_PERIOD_S, EXEC_SLOW_PERIOD_S],
                "poster_period_s": POSTER_PERIOD_S, "jitter_rates_hz": list(JITTER_RATES_HZ),
                "idle_task_hz": IDLE_TASK_HZ, "spin_step_s": SPIN_STEP_S,
                "client_step_s": CLIENT_STEP_S,
            },
            "comparisons": rows,
            "cases": [c.as_json() for c in plan],
        }, indent=2))
        print(f"\nJSON written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
