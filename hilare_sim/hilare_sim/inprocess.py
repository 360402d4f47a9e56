"""The simulator and modules in one process, stepped together (tests, scenarios, benchmarks).

The simulator is stepped by its owner instead of by a timer; after each physics step the
executor runs every callback that is ready, so the modules' timers (on the simulator's clock,
attached directly: no ``/clock`` traffic) and subscriptions keep pace with simulated time.
The whole suite then runs as fast as the CPU allows, and a wall-clock stall cannot make a
module miss a period.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, Optional, TypeVar

from rclpy.executors import TimeoutException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from hilare.testing import RosHarness
from hilare_sim.node import SimNode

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

    def step(self, steps: int = 1) -> None:
        """Advance the simulation by ``steps`` physics steps, letting every node react."""
        for _ in range(steps):
            sent = self.sim.advance()
            self.spin_idle(SENSOR_DELIVERY_WAIT if sent else DELIVERY_WAIT)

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
