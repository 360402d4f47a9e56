"""Regression by replay (issue 7): a recorded run's inputs replayed into Avoid alone reproduce
the reference it wrote.

A Pilo -> Avoid -> Loco run past the T2 wall is recorded (in process, on simulated time).
Then a fresh Avoid is asked to track ``/pilo/ref`` while a stepped replay
(:class:`hilare.recording.stepped.SteppedReplay`, which owns the replayed time) publishes only
the recorded ``/pilo/ref``, ``/loco/position``, ``/laser/segments`` and ``/us/segments``: no
simulator, no Loco, no Pilo. Its ``/avoid/ref`` must match the recorded one, set-point for
set-point while it passes the stream through, (v, w) while it avoids. Both the recorded run
and the replay are stepped, not paced by the wall clock, so the comparison does not depend on
the machine's load.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from action_msgs.msg import GoalStatusArray
from mcap.reader import make_reader
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from hilare.genom.client import ModuleClient
from hilare.genom.poster import POSTER_QOS
from hilare.recording.bag_source import open_recording
from hilare.recording.replay_options import ReplayOptions
from hilare.recording.stepped import SteppedReplay, stepping_harness
from hilare.testing import fresh_domain_id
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


def _stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _recorded_references(bag: Path) -> list[Reference]:
    refs = []
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        for _schema, _channel, message in make_reader(stream).iter_messages(
                topics=["/avoid/ref"]):
            refs.append(deserialize_message(message.data, Reference))
    return refs


def _track_accepted_ns(bag: Path) -> int:
    with open(next(bag.glob("*.mcap")), "rb") as stream:
        for _schema, _channel, message in make_reader(stream).iter_messages(
                topics=["/avoid/track/_action/status"]):
            for status in deserialize_message(message.data, GoalStatusArray).status_list:
                stamp = status.goal_info.stamp
                return stamp.sec * 1_000_000_000 + stamp.nanosec
    raise AssertionError("the recording holds no status of Avoid's track request")


def _fields(ref: Reference) -> tuple[object, ...]:
    return (ref.pose_valid, ref.x, ref.y, ref.theta, ref.v, ref.w)


@pytest.mark.timeout(300)
def test_avoid_reproduces_its_recorded_reference_from_replayed_inputs(tmp_path: Path) -> None:
    bag = tmp_path / "run"
    result = run_scenario(load_scenario(RUN), record=str(bag))
    # whatever the run's outcome, the replay must reproduce it
    assert result.steps[0].report != "TIMEOUT", result.report()
    recorded = [r for r in _recorded_references(bag) if not r.last]
    avoiding = sum(not r.pose_valid for r in recorded)
    assert avoiding >= 0.05 * len(recorded), "the recorded run must contain avoidance"

    harness = stepping_harness(domain_id=fresh_domain_id())
    try:
        # the recorded run's nodes got their clocks at simulated time 0: attached at the same
        # time, Avoid's timer keeps the phase it had. /pilo/ref goes before an instant's
        # timers: in the recorded run, the reader Avoid's start codel made at 0.26 s got that
        # instant's set-point as its latched value, so Pilo had written it before
        replay = SteppedReplay(harness, open_recording(str(bag)),
                               ReplayOptions(path=str(bag), topics=INPUTS, quiet=True),
                               start_ns=0, early_topics=["/pilo/ref"])
        avoid = harness.add(AvoidModule(
            context=harness.context, parameter_overrides=[Parameter("l_m", value=1.0)]))
        executive = harness.node("executive")
        for node in (avoid, executive):
            replay.drive_clock(node.get_clock())
        replayed: list[Reference] = []
        executive.create_subscription(Reference, "/avoid/ref", replayed.append, POSTER_QOS)
        client = ModuleClient(executive, "avoid")
        client.action_client("track", AvoidTrack)
        harness.wait(client.servers_ready, what="Avoid's track server")
        # the request goes in when the recorded one was accepted (its goal status stamp),
        # after that instant's inputs, as Pilo sent it after writing that instant's
        # set-point: Avoid's new reader gets that set-point as the latched value, and which
        # set-points Avoid buffers depends on it
        accepted_ns = _track_accepted_ns(bag)
        replay.run(until_ns=accepted_ns)
        handle = client.send("track", AvoidTrack, poster="/pilo/ref", max_age=1.0)
        replay.spinner.spin()
        assert handle.intermediate.done(), "the track request was not accepted at once"
        assert replay.run() > 0 and replay.finished and not replay.unmatched
        assert avoid.rejected_measures == 0
    finally:
        harness.close()

    replayed = [r for r in replayed if not r.last]
    # stepped on both sides, the replayed Avoid computes at the same instants from the same
    # inputs: every reference must come back, bit for bit, in the same order
    assert [_stamp_ns(r) for r in replayed] == [_stamp_ns(r) for r in recorded]
    differing = [(_stamp_ns(a), _fields(a), _fields(b)) for a, b in zip(recorded, replayed,
                                                                         strict=True)
                 if _fields(a) != _fields(b)]
    assert not differing, f"{len(differing)} of {len(recorded)} differ, first {differing[0]}"
