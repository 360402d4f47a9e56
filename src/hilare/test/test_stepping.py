"""The stepping executor's whole-pass spin runs what rclpy's per-handler spin runs, in order."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from builtin_interfaces.msg import Time as TimeMsg
from rclpy.clock import ROSClock
from rclpy.qos import QoSProfile
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from std_srvs.srv import Trigger

from hilare.genom.stepping import QuiescentSpinner, SteppingExecutor
from hilare.testing import RosHarness, fresh_domain_id

STEP_NS = 10_000_000
STEPS = 30


def _stepped_log(spin: Callable[[QuiescentSpinner, SteppingExecutor], int]) -> list[str]:
    """Timers, sync and coroutine subscriptions, a service, its client and a pending task
    on two nodes, stepped 10 ms at a time, a message published before each step's spin as
    the simulator does; what ran, in order, and how many handlers."""
    harness = RosHarness(domain_id=fresh_domain_id(),
                         executor_factory=lambda context: SteppingExecutor(context=context))
    executor = harness.executor
    assert isinstance(executor, SteppingExecutor)
    log: list[str] = []
    try:
        driver = harness.node("driver")
        first, second = harness.node("first"), harness.node("second")
        time_source = TimeSource()
        time_source.ros_time_is_active = True
        for node in (first, second):
            clock = node.get_clock()
            assert isinstance(clock, ROSClock)
            time_source.attach_clock(clock)
        qos = QoSProfile(depth=10)
        ping = first.create_publisher(String, "/ping", qos)
        pong = second.create_publisher(String, "/pong", qos)
        steps = driver.create_publisher(String, "/step", qos)
        ticks = {"first": 0, "second": 0}

        def first_tick() -> None:
            ticks["first"] += 1
            log.append(f"first tick {ticks['first']}")
            ping.publish(String(data=f"ping {ticks['first']}"))

        def answer(_request: Any, response: Any) -> Any:
            log.append("first serves")
            response.success = True
            return response
        def logger(name: str) -> Callable[[Any], None]:
            return lambda msg: log.append(f"{name} {msg.data}")
        first.create_timer(0.05, first_tick)
        first.create_subscription(String, "/ping", logger("first"), qos)
        first.create_subscription(String, "/pong", logger("first"), qos)
        first.create_service(Trigger, "/svc", answer)
        client = second.create_client(Trigger, "/svc")

        async def second_hears(msg: String) -> None:
            log.append(f"second {msg.data}")

        async def ask() -> None:
            log.append("second asks")
            reply = await client.call_async(Trigger.Request())
            log.append(f"second told {reply.success}")

        def second_tick() -> None:
            ticks["second"] += 1
            log.append(f"second tick {ticks['second']}")
            pong.publish(String(data=f"pong {ticks['second']}"))
            if ticks["second"] % 4 == 1:
                executor.create_task(ask)
        second.create_timer(0.02, second_tick)
        second.create_subscription(String, "/ping", second_hears, qos)  # type: ignore[arg-type]
        second.create_subscription(String, "/step", logger("second"), qos)
        first.create_subscription(String, "/step", logger("first"), qos)
        harness.wait(client.service_is_ready, 10.0, "the service")
        spinner = QuiescentSpinner(executor)
        for step in range(1, STEPS + 1):
            time_source.clock_callback(ClockMsg(clock=TimeMsg(nanosec=step * STEP_NS)))
            steps.publish(String(data=f"step {step}"))
            ran = spin(spinner, executor)
            log.append(f"step {step}: {ran} handlers")
        assert spinner.unsettled == 0
        return log
    finally:
        harness.close()


def test_whole_passes_run_the_handlers_of_rclpys_passes_in_their_order() -> None:
    by_passes = _stepped_log(lambda spinner, executor: spinner.spin_by_passes(executor))
    by_handlers = _stepped_log(lambda spinner, _executor: spinner.spin_by_handlers())
    assert by_passes == by_handlers
    for event in ("first tick 6", "second tick 15", "first ping 6", "second ping 6",
                  "first pong 15", "second asks", "first serves", "second told True",
                  "first step 30", "second step 30"):
        assert event in by_passes
    assert by_passes.count("second told True") == 4  # a task resumed when its reply came
