"""The in-process stepper: delivery within the step, idle steps skipped, repeatable runs."""

from __future__ import annotations

import math

import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan, Range

from hilare.genom.client import ModuleClient
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare.loco.node import LocoModule
from hilare.us.node import UsModule
from hilare_msgs.action import LocoMotion
from hilare_msgs.msg import RobotPosition, SimTruth, UsEchos
from hilare_sim.inprocess import InProcessSim, wait_discovery
from hilare_sim.node import SENSOR_QOS, SONAR_QOS


def test_every_message_of_a_step_is_taken_before_the_step_returns() -> None:
    run = InProcessSim(world="lab")
    try:
        received = {"sonar": 0, "scan": 0, "odom": 0, "truth": 0}

        def counter(key: str):  # type: ignore[no-untyped-def]
            def count(_msg: object) -> None:
                received[key] += 1
            return count
        node = run.executive
        node.create_subscription(Range, "/sonar", counter("sonar"), SONAR_QOS)
        node.create_subscription(LaserScan, "/scan", counter("scan"), SENSOR_QOS)
        node.create_subscription(Odometry, "/odom", counter("odom"), SENSOR_QOS)
        node.create_subscription(SimTruth, "/sim/truth", counter("truth"), SENSOR_QOS)
        wait_discovery(run, lambda: run.sim.sonar_pub.get_subscription_count() > 0
                       and run.sim.truth_pub.get_subscription_count() > 0)
        base = run.sim.outputs_published
        for _ in range(50):  # 0.5 s: 10 sonar cycles of 32, 5 scans, 25 odometry, 10 truth
            run.step()
            assert sum(received.values()) == run.sim.outputs_published - base
        assert received == {"sonar": 320, "scan": 5, "odom": 25, "truth": 10}
    finally:
        run.close()


def test_a_step_with_nothing_published_and_no_timer_due_does_not_spin() -> None:
    run = InProcessSim(world="empty_room")  # no module: no timer at all
    try:
        idle0 = run.idle_steps
        run.step(10)  # 10 ms steps; odometry every 20 ms, truth and sonar every 50 ms
        assert run.idle_steps - idle0 == 4  # at 10, 30, 70 and 90 ms
    finally:
        run.close()


def _move_and_turn() -> tuple[list[tuple[float, float, float]], int, int]:
    run = InProcessSim(world="lab", start_x=1.5, start_y=1.0, seed=3)  # mid-corridor
    try:
        run.add(LocoModule)
        run.add(UsModule)
        loco = ModuleClient(run.executive, "loco")
        truth: list[SimTruth] = []
        PosterReader(run.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        echos = PosterReader(run.executive, "/us/echos", UsEchos)
        position = loco.reader("position", RobotPosition)
        loco.action_client("move", LocoMotion)
        loco.action_client("turn", LocoMotion)
        wait_discovery(run, loco.servers_ready, 20.0, "Loco's action servers")
        run.run_until(lambda: position.value is not None, 2.0, "a /loco/position")
        for kind, goal in (("move", {"distance": 0.6}), ("turn", {"angle": math.pi / 3})):
            handle = loco.send(kind, LocoMotion, **goal)
            run.run_until(handle.final, 20.0, f"the end of the {kind}")
            assert handle.final.result().ok
        run.run_for(0.3)
        return [(t.x, t.y, t.theta) for t in truth], echos.received, position.received
    finally:
        run.close()


def test_the_same_script_gives_the_same_run() -> None:
    first = _move_and_turn()
    second = _move_and_turn()
    assert len(first[0]) > 50
    assert first[0][-1][2] == pytest.approx(math.pi / 3, abs=0.02)
    assert first == second  # every truth pose bit for bit, and as many poster updates
