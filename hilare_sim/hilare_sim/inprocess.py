"""The simulator and modules in one process, stepped together (tests, scenarios, benchmarks).

The simulator is stepped by its owner instead of by a timer; after each physics step the
executor runs every callback that is ready, so the modules' timers (on the simulator's clock,
attached directly: no ``/clock`` traffic) and subscriptions keep pace with simulated time.
The whole suite then runs as fast as the CPU allows, and a wall-clock stall cannot make a
module miss a period.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any, Optional, TypeVar

from rclpy.executors import TimeoutException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from sensor_msgs.msg import LaserScan, Range

from hilare.testing import RosHarness
from hilare_sim.node import SENSOR_QOS, SONAR_QOS, SimNode

NodeT = TypeVar("NodeT", bound=Node)
MAX_CALLBACKS_PER_STEP = 500
DELIVERY_WAIT = 0.0005
"""[s] of wall time a step waits for messages still in DDS after the last ready callback:
delivery between nodes is asynchronous even in one process (about 0.1-0.4 ms here), and a
step that does not wait for it lets the simulation outrun its own sensor streams."""
SENSOR_DELIVERY_WAIT = 0.005
"""[s] the same after a step that published sensor data: a sonar cycle is 32 messages, which
rclpy takes about 7 ms to deliver and process here, arriving with gaps of over a
millisecond."""
DELIVERY_POLL = 0.001
"""[s] wait of one poll while awaiting delivery."""
DELIVERY_TIMEOUT = 0.5
"""[s] of wall time a step waits at most for its sensor messages to reach the delivery probe.
On a loaded machine DDS delivery can take far longer than the idle wait above; without this
bound the simulation outran its sensor streams and modules rightly stopped on stale data."""


class InProcessSim:
    """A private ROS context holding the simulator and the modules it drives.

    Args:
        sim_parameters: parameters of the simulator node (world, profile, start_x...).
    """

    def __init__(self, **sim_parameters: Any) -> None:
        self.harness = RosHarness()
        params = [Parameter(k, value=v) for k, v in {"mode": "fast", **sim_parameters}.items()]
        self.sim = self.harness.add(SimNode(context=self.harness.context,
                                            parameter_overrides=params))
        self.sim.step_externally()
        self.executive = self.add(lambda **kw: Node("executive", **kw))
        # delivery probe: raw (undeserialised) readers of the sensor streams, in the same
        # participant as the modules' readers, so their arrival tells delivery has happened
        self.probe_received = 0
        self.probe_late_steps = 0
        for msg_type, topic, qos in ((Range, "/sonar", SONAR_QOS), (LaserScan, "/scan",
                                                                    SENSOR_QOS)):
            self.executive.create_subscription(msg_type, topic, self._probe, qos, raw=True)

    @property
    def context(self) -> Any:
        """The ROS context of the run."""
        return self.harness.context

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.sim.sim.time

    def add(self, factory: Callable[..., NodeT], **kwargs: Any) -> NodeT:
        """Create a node in the run's context, on simulated time, and spin it."""
        node = factory(context=self.harness.context, **kwargs)
        self.sim.drive_clock(node.get_clock())
        return self.harness.add(node)

    def spin_idle(self, wait: float = DELIVERY_WAIT) -> int:
        """Run every ready callback (and those they make ready) until nothing more comes
        within ``wait`` seconds; returns how many ran."""
        executor = self.harness.executor
        for count in range(MAX_CALLBACKS_PER_STEP):
            try:
                handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=wait)
            except TimeoutException:
                return count
            handler()
            exception = handler.exception()
            if exception is not None:
                raise exception
        return MAX_CALLBACKS_PER_STEP

    def _probe(self, _data: bytes) -> None:
        self.probe_received += 1

    def _await_delivery(self, target: int) -> None:
        """Run callbacks until the probe has seen ``target`` sensor messages (bounded)."""
        executor = self.harness.executor
        deadline = time.monotonic() + DELIVERY_TIMEOUT
        while self.probe_received < target:
            if time.monotonic() >= deadline:
                self.probe_late_steps += 1
                self.probe_received = target  # count them as delivered from now on
                return
            try:
                # a constant timeout: rclpy restarts its callback generator whenever the
                # arguments change, and a restarted one re-runs pending action coroutines
                # first and never reaches the subscriptions
                handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=DELIVERY_POLL)
            except TimeoutException:
                continue
            handler()
            exception = handler.exception()
            if exception is not None:
                raise exception

    def step(self, steps: int = 1) -> None:
        """Advance the simulation by ``steps`` physics steps, letting every node react."""
        for _ in range(steps):
            target = self.probe_received + self.sim.advance()
            if target > self.probe_received:
                self._await_delivery(target)
                self.spin_idle(SENSOR_DELIVERY_WAIT)
            else:
                self.spin_idle(DELIVERY_WAIT)

    def run_for(self, seconds: float) -> None:
        """Advance by ``seconds`` of simulated time."""
        self.step(max(1, round(seconds / self.sim.sim.settings.step)))

    def run_until(
        self, condition: Future | Callable[[], bool], timeout: float, what: str = "condition"
    ) -> None:
        """Step until the future is done or the predicate holds; AssertionError after
        ``timeout`` seconds of simulated time."""
        deadline = self.time + timeout
        done = condition.done if isinstance(condition, Future) else condition
        self.spin_idle()
        while not done():
            if self.time >= deadline:
                raise AssertionError(f"no {what} within {timeout} s of simulated time")
            self.step()

    def nodes(self) -> Iterable[Node]:
        """Every node of the run."""
        return list(self.harness.nodes)

    def close(self) -> None:
        """Destroy everything."""
        self.harness.close()


def wait_discovery(run: InProcessSim, ready: Callable[[], bool], timeout: float = 10.0,
                   what: Optional[str] = None) -> None:
    """Spin without stepping (wall time) until ``ready`` — e.g. servers discovered."""
    run.harness.wait(ready, timeout, what or "discovery")
