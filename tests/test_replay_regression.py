"""Regression by replay (issue 7): a recorded run's inputs replayed into Avoid alone reproduce
the reference it wrote.

A Pilo -> Avoid -> Loco run past the T2 wall is recorded (in process, on simulated time).
Then a fresh Avoid, on the replayed ``/clock``, is asked to track ``/pilo/ref`` while
``hilare replay``'s player publishes only the recorded ``/pilo/ref``, ``/loco/position``,
``/laser/segments`` and ``/us/segments``: no simulator, no Loco, no Pilo. Its ``/avoid/ref``
must match the recorded one, set-point for set-point while it passes the stream through,
(v, w) while it avoids.

Not in ``make test``: the player paces by the wall clock, and on a loaded machine the replayed
Avoid sees some posters a cycle earlier or later than the original did; its state machine then
leaves NOMINAL at other cycles (a loaded CI clone: 207 of 440 references agreed, 131 in another
mode; a quieter run passes). Making it deterministic needs the player stepped by the test, not
by the wall clock.
"""

from __future__ import annotations

import bisect
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from hilare.genom.client import ModuleClient
from hilare.genom.poster import POSTER_QOS
from hilare.recording.bag_source import open_recording
from hilare.recording.replay import PlayerNode
from hilare.recording.replay_options import ReplayOptions
from hilare.testing import RosHarness, fresh_domain_id
from hilare_avoid.node import AvoidModule
from hilare_msgs.action import AvoidTrack
from hilare_msgs.msg import Reference
from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]
RUN = {  # pilo_past_thin_wall.yaml, shortened: 1 m memorised, 7 m from x = 1
    "name": "pilo_past_thin_wall_short",
    "world": str(ROOT / "hilare_avoid" / "scenarios" / "worlds" / "t2_thin_wall.yaml"),
    "start": {"x": 1.0, "y": 0.0}, "modules": ["loco", "us", "laser", "avoid", "pilo"],
    "parameters": {"avoid": {"l_m": 1.0}},
    "script": [{"module": "pilo", "request": "execute", "timeout": 60,
                "args": {"avoidance": True, "from_robot": True,
                         "pieces": [{"kind": 0, "length": 7.0}]}}],
}
INPUTS = ["/pilo/ref", "/loco/position", "/laser/segments", "/us/segments"]
MATCH_NS = 10_000_000  # references of the same Avoid cycle carry stamps this close


def _stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _recorded_references(bag: Path) -> list[Reference]:
    refs = []
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        for _schema, _channel, message in make_reader(stream).iter_messages(
                topics=["/avoid/ref"]):
            refs.append(deserialize_message(message.data, Reference))
    return refs


def _agree(a: Reference, b: Reference) -> bool:
    if a.pose_valid != b.pose_valid:
        return False
    if a.pose_valid:
        return abs(a.x - b.x) <= 0.02 and abs(a.y - b.y) <= 0.02
    return abs(a.v - b.v) <= 0.03 and abs(a.w - b.w) <= 0.10


@pytest.mark.scenario  # `make scenarios`: see the note below
@pytest.mark.timeout(400)
def test_avoid_reproduces_its_recorded_reference_from_replayed_inputs(tmp_path: Path) -> None:
    bag = tmp_path / "run"
    result = run_scenario(load_scenario(RUN), record=str(bag))
    # whatever the run's outcome, the replay must reproduce it
    assert result.steps[0].report != "TIMEOUT", result.report()
    recorded = [r for r in _recorded_references(bag) if not r.last]
    avoiding = sum(not r.pose_valid for r in recorded)
    assert avoiding >= 0.05 * len(recorded), "the recorded run must contain avoidance"

    harness = RosHarness(domain_id=fresh_domain_id())
    try:
        avoid = harness.add(AvoidModule(
            context=harness.context, parameter_overrides=[
                Parameter("use_sim_time", value=True), Parameter("l_m", value=1.0),
                # the player paces by the wall clock: on a loaded machine this executor can
                # lag it by more than the safety timeouts, which are not what is tested here
                Parameter("position_timeout", value=1.0), Parameter("sensor_timeout", value=1.5),
                Parameter("input_max_age", value=1.0)]))
        executive = harness.node("executive")
        replayed: list[Reference] = []
        executive.create_subscription(Reference, "/avoid/ref", replayed.append, POSTER_QOS)
        player = harness.add(PlayerNode(
            open_recording(str(bag)),
            ReplayOptions(path=str(bag), topics=INPUTS, clock_hz=200.0, rate=1.0, quiet=True),
            context=harness.context))
        client = ModuleClient(executive, "avoid")
        client.action_client("track", AvoidTrack)
        harness.wait(client.servers_ready, what="Avoid's track server")
        # sim time is held at the recording's start until the player starts: the request
        # waits for its stream without ageing
        handle = client.send("track", AvoidTrack, poster="/pilo/ref", max_age=1.0)
        harness.wait(handle.intermediate, what="the track activity to start")
        player.start()
        harness.wait(lambda: player.finished, timeout=120.0, what="the end of the replay")
        assert avoid.rejected_measures == 0
    finally:
        harness.close()

    replayed = [r for r in replayed if not r.last]
    stamps = [_stamp_ns(r) for r in replayed]
    pairs = []
    for ref in recorded:
        i = bisect.bisect_left(stamps, _stamp_ns(ref))
        near = [j for j in (i - 1, i) if 0 <= j < len(stamps)
                and abs(stamps[j] - _stamp_ns(ref)) <= MATCH_NS]
        if near:
            pairs.append((ref, replayed[near[0]]))
    assert len(pairs) >= 0.8 * len(recorded), (len(pairs), len(recorded), len(replayed))
    agreeing = sum(_agree(a, b) for a, b in pairs)
    mode_flips = sum(a.pose_valid != b.pose_valid for a, b in pairs)
    worst = max((abs(a.v - b.v) for a, b in pairs if not a.pose_valid and not b.pose_valid),
                default=0.0)
    detail = (f"{agreeing} of {len(pairs)} references agree; {mode_flips} differ in mode "
              f"(pass-through vs command); worst |dv| while avoiding {worst:.3f} m/s")
    assert agreeing >= 0.9 * len(pairs), detail
    avoid_pairs = [(a, b) for a, b in pairs if not a.pose_valid]
    assert avoid_pairs and sum(_agree(a, b) for a, b in avoid_pairs) >= 0.8 * len(avoid_pairs)
