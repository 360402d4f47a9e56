"""The simulator and modules in one process, stepped together (tests, scenarios, benchmarks).

The simulator is stepped by its owner instead of by a timer; after each physics step the
executor runs every callback that is ready, and those they make ready, until the graph is
quiet, so the modules' timers (on the simulator's clock, attached directly: no ``/clock``
traffic) and subscriptions keep pace with simulated time. The whole suite then runs as fast
as the CPU allows, a wall-clock stall cannot make a module miss a period, and no step waits
on the wall clock: Fast DDS delivers within one process before ``publish`` returns (checked
when the run starts), so the same script gives the same run on a quiet or a loaded machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any, Optional, TypeVar

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from hilare.genom.stepping import (
    LocalMatching,
    QuiescentSpinner,
    SteppingExecutor,
    check_synchronous_delivery,
    timer_due,
)
from hilare.testing import RosHarness
from hilare_sim.node import SimNode

NodeT = TypeVar("NodeT", bound=Node)


class InProcessSim:
    """A private ROS context holding the simulator and the modules it drives.

    Nodes are created without rclpy's six parameter services each (two thirds of the
    services of a Loco + US + Laser run, rebuilt into every wait set): set parameters with
    overrides or ``node.set_parameters``, or pass ``start_parameter_services=True`` to
    :meth:`add`.

    Args:
        sim_parameters: parameters of the simulator node (world, profile, start_x...).
    """

    def __init__(self, **sim_parameters: Any) -> None:
        self.harness = RosHarness(executor_factory=lambda context: SteppingExecutor(
            context=context))
        own = getattr(self.harness.executor, "matching", None)
        # another executor (a benchmark's diagnostic with rclpy's stock one): watch here
        self._watch = own is None
        self.matching: LocalMatching = (own if isinstance(own, LocalMatching)
                                        else LocalMatching(lambda: list(self.harness.nodes)))
        params = [Parameter(k, value=v) for k, v in {"mode": "fast", **sim_parameters}.items()]
        self.sim = self._spin_node(SimNode(context=self.harness.context,
                                           parameter_overrides=params,
                                           start_parameter_services=False))
        self.sim.step_externally()
        self.executive = self.add(lambda **kw: Node("executive", **kw))
        check_synchronous_delivery(self.executive, self.harness.wait)
        self.spinner = QuiescentSpinner(self.harness.executor)
        self.idle_steps = 0
        """Steps after which no callback could run, so the executor was not spun."""
        self.pace: Optional[float] = None
        """When set, simulated time runs at most this many times faster than the wall clock
        (1.0: real time). Pacing only waits between steps: the run itself is unchanged."""
        self._pace_anchor: Optional[tuple[float, float, float]] = None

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
        kwargs.setdefault("start_parameter_services", False)
        node = factory(context=self.harness.context, **kwargs)
        self.sim.drive_clock(node.get_clock())
        return self._spin_node(node)

    def _spin_node(self, node: NodeT) -> NodeT:
        self.harness.add(node)
        if self._watch:
            self.matching.watch(node)
        return node

    def spin_idle(self) -> int:
        """Run every ready callback, and those they make ready, until the graph is quiet
        (:class:`hilare.genom.stepping.QuiescentSpinner`), then wait for DDS to match any
        endpoint made meanwhile (:class:`~hilare.genom.stepping.LocalMatching`, between
        passes); returns how many handlers ran."""
        return self.spinner.spin()

    def step(self, steps: int = 1) -> None:
        """Advance the simulation by ``steps`` physics steps, letting every node react.

        A step that published nothing and made no timer due leaves the executor alone:
        nothing in the graph can have changed (requests sent from outside a callback are
        taken by :meth:`run_until`'s first pass, or at the next step that has work).
        """
        for _ in range(steps):
            before = self.sim.outputs_published
            self.sim.advance()
            if self.sim.outputs_published != before or timer_due(self.harness.nodes):
                self.spin_idle()
            else:
                self.idle_steps += 1
            if self.pace is not None:
                self._wait_for_the_wall_clock(self.pace)

    def _wait_for_the_wall_clock(self, factor: float) -> None:
        now = time.monotonic()
        if self._pace_anchor is None or self._pace_anchor[2] != factor:
            self._pace_anchor = (now, self.time, factor)
            return
        wall0, sim0, _ = self._pace_anchor
        ahead = (self.time - sim0) / factor - (now - wall0)
        if ahead > 0.0:
            time.sleep(ahead)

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
