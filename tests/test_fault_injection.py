"""Fault injection (issue 8, item 3): modules killed, sensors dropping out or sending NaN,
request floods, the clock jumping back, a module started before the simulator.

Every case asserts outcomes: final reports, the robot's speed on ``/sim/truth`` (ground truth,
simulated time), counters, control poster fields. Bounds on stopping are measured on simulated
time and split in two: the time until the robot starts braking (the fault's detection, set by
the timeouts of the modules and the simulator), then the braking itself, which the base does at
its deceleration limit (``a_max`` = 0.3 m/s² on Hilare2: 1.3 s from 0.4 m/s), so no chain can
bring it to rest faster than ``v / a_max`` after the detection.

Already covered elsewhere, not repeated here:

- a sensor poster going stale while the robot moves, the robot stopping, for SBC
  (``tests/test_sbc_node.py::test_a_sensor_going_stale_stops_the_robot_with_stale_poster``)
  and Band (``tests/test_band_node.py::
  test_build_posts_the_bubbles_and_a_stale_laser_stops_the_run``)
  with the Laser module removed mid-run; Avoid with a laser that never arrives
  (``tests/test_avoid_pilo.py::test_avoid_stops_the_robot_when_its_sensors_go_stale``); Loco
  tracking a reference that stops (``tests/test_base_chain.py::
  test_track_a_reference_poster_then_stop_when_it_goes_stale``). Here: the sensor stream
  itself stops (``/scan`` or ``/sonar``, the modules alive) under Avoid.
- single malformed readings (NaN sonar, mis-sized scan, unknown frames) counted and survived
  (``tests/test_base_chain.py::test_bad_sensor_data_and_bad_requests_are_reported_not_fatal``).
  Here: a storm of them while the robot drives at an obstacle.
- about 100 requests per second of every kind on a 10 ms task, the period holding, every
  request answered, overruns counted and shown in the control poster, for the framework's
  ``counter`` module in process (``src/hilare/test/test_module_ros.py::
  test_request_flood_the_period_holds_and_every_request_is_answered``,
  ``test_overruns_are_counted_when_a_step_is_longer_than_the_period``). Here: Loco in its own
  process, on the simulator's clock, while it drives.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from hilare.genom.client import ModuleClient
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare_msgs.action import AvoidGoto
from hilare_msgs.msg import SimTruth
from hilare_sim.scenario import InProcessRuntime
from hilare_sim.scenario_spec import load_scenario

A_MAX = 0.3  # [m/s²] Hilare2's deceleration limit (profiles/hilare2.yaml)
REST = 1e-3  # [m/s], [rad/s]: at rest


def stamp_of(msg: Any) -> float:
    return float(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)


def braking(truth: list[SimTruth], since: float) -> tuple[float, float, float]:
    """(time braking began, the speed then, time at rest) after ``since``, on sim time.

    Braking is the run of samples that ends at rest in which the speed falls by at least
    half the deceleration limit between samples (the truth comes every 50 ms)."""
    samples = [t for t in truth if stamp_of(t) >= since]
    rest = next((k for k, t in enumerate(samples) if abs(t.v) < REST and abs(t.w) < REST),
                None)
    assert rest is not None, f"the robot never came to rest after t = {since:.2f} s"
    began = rest
    while began > 0:
        dt = stamp_of(samples[began]) - stamp_of(samples[began - 1])
        if abs(samples[began - 1].v) - abs(samples[began].v) < 0.5 * A_MAX * dt:
            break
        began -= 1
    return stamp_of(samples[began]), abs(samples[began].v), stamp_of(samples[rest])


# ---------------------------------------------------------------- sensors, in process
@pytest.fixture
def avoid_run() -> Iterator[tuple[InProcessRuntime, list[SimTruth]]]:
    runtime = InProcessRuntime(load_scenario({
        "name": "fault_injection", "world": "empty_room", "start": {"x": 1.0, "y": 2.5},
        "modules": ["loco", "us", "laser", "avoid"], "script": [{"sleep": 1.0}]}))
    truth: list[SimTruth] = []
    PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                 qos=STREAM_QOS)
    try:
        yield runtime, truth
    finally:
        runtime.close()


def _goto_at_speed(runtime: InProcessRuntime, truth: list[SimTruth], x: float,
                   y: float) -> Any:
    client = ModuleClient(runtime.executive, "avoid")
    client.action_client("goto", AvoidGoto)
    runtime.wait_wall(client.servers_ready, 10.0, "the avoid servers")
    runtime.run_for(0.5)
    goto = client.send("goto", AvoidGoto, x=x, y=y)
    runtime.run_until(lambda: bool(truth) and truth[-1].v > 0.25, 20.0, "the robot at speed")
    return client, goto


@pytest.mark.timeout(120)
@pytest.mark.parametrize("stream", ["scan", "sonar"])
def test_a_sensor_stream_dropout_ends_the_goto_stale_and_stops_the_robot(
        avoid_run: tuple[InProcessRuntime, list[SimTruth]], stream: str) -> None:
    runtime, truth = avoid_run
    _client, goto = _goto_at_speed(runtime, truth, 3.3, 2.5)
    sim = runtime.run.sim
    if stream == "scan":  # the laser goes silent; the modules keep running
        sim._publish_scan = lambda stamp: None
    else:
        sim._publish_sonars = lambda stamp: 0
    dropped = runtime.time
    runtime.run_until(goto.final, 10.0, "the final reply")
    reply = goto.final.result()
    topic = "/laser/segments" if stream == "scan" else "/us/segments"
    assert reply.report.name == "STALE_POSTER" and topic in reply.report.message
    began, speed, rest = braking(truth, dropped)
    # detection: the sensor timeout of Avoid (0.5 s), after Laser's max_scan_age (0.5 s) for
    # the laser, whose segments are re-expressed and re-dated until then; plus two periods
    detection = (1.0 if stream == "scan" else 0.5) + 0.1
    assert began - dropped <= detection, (began - dropped, speed)
    assert rest - began <= speed / A_MAX + 0.15, (rest - began, speed)
    assert speed > 0.2 and truth[-1].collisions == 0
    runtime.run_for(1.0)
    assert abs(truth[-1].v) < REST and abs(truth[-1].w) < REST


@pytest.mark.timeout(120)
@pytest.mark.parametrize("streams", [("scan",), ("sonar",), ("scan", "sonar")])
def test_a_nan_storm_is_counted_and_the_robot_stops_short_of_the_obstacle(
        avoid_run: tuple[InProcessRuntime, list[SimTruth]], streams: tuple[str, ...]) -> None:
    """Every beam and echo NaN while Avoid drives at the unknown box 3 m ahead: the modules
    count each rejected reading, end the goto with STALE_POSTER, and the robot stops clear of
    the box; when the sensors recover, the suite serves again. (Before Laser rejected NaN
    scans, an all-NaN scan was segmented into an empty, fresh picture: with the laser alone
    failing, Avoid drove into the box.)"""
    runtime, truth = avoid_run
    laser, us = runtime.modules["laser"], runtime.modules["us"]
    client, goto = _goto_at_speed(runtime, truth, 5.0, 2.5)  # behind the box at x = 4.2
    sim = runtime.run.sim.sim
    scan, fire = sim.scan, sim.fire_sonars
    sent = {"scans": 0, "echos": 0}

    def nan_scan() -> np.ndarray:
        sent["scans"] += 1
        return np.full_like(scan(), np.nan)

    def nan_sonars() -> Any:
        reading = fire()
        sent["echos"] += int(np.count_nonzero(reading.fired))
        return dataclasses.replace(reading, ranges=np.full_like(reading.ranges, np.nan))

    if "scan" in streams:
        sim.scan = nan_scan
    if "sonar" in streams:
        sim.fire_sonars = nan_sonars
    scans0, echos0 = laser.scans_rejected, us.buffer.rejected
    stormed = runtime.time
    runtime.run_until(goto.final, 10.0, "the final reply")
    reply = goto.final.result()
    assert reply.report.name == "STALE_POSTER", reply.report
    topic = "/us/segments" if "sonar" in streams else "/laser/segments"
    assert topic in reply.report.message
    began, speed, rest = braking(truth, stormed)
    runtime.run_for(2.0)  # the storm goes on
    assert laser.scans_rejected - scans0 == sent["scans"]
    assert us.buffer.rejected - echos0 == sent["echos"]
    assert ("scan" in streams) is (sent["scans"] > 0)
    assert ("sonar" in streams) is (sent["echos"] > 0)
    assert abs(truth[-1].v) < REST and truth[-1].collisions == 0
    assert min(t.clearance for t in truth) > 0.3
    assert rest - began <= speed / A_MAX + 0.15
    # the storm ends: the same modules (no restart) serve a new goto
    sim.scan, sim.fire_sonars = scan, fire
    runtime.run_for(1.0)
    back = client.send("goto", AvoidGoto, x=1.5, y=2.5)
    runtime.run_until(back.final, 30.0, "the goto back")
    assert back.final.result().report.name == "OK", back.final.result().report
    assert truth[-1].collisions == 0
