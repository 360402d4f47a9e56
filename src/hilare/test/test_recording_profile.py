"""The suite's Fast DDS profile (``hilare/genom/fastdds_shm.xml``, loaded by every suite
process and by ``hilare record``/``replay``): well-formed, what it sets, applied to a
participant created after it is set, and a clear error for a malformed one
(scripts/bench_recorder.py --stall-test measures what it changes)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree

import pytest
from rclpy.node import Node

from hilare.genom.runtime import run_node
from hilare.genom.transport import (
    FASTDDS_PROFILE,
    FASTDDS_PROFILES_ENV,
    TransportProfileError,
    check_fastdds_profile,
    use_fastdds_profile,
)
from hilare.testing import reserve_domain_id

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
DEFAULT_PORT_QUEUE = 512  # Fast DDS 2.14's SharedMemTransportDescriptor defaults
DEFAULT_SEGMENT = 512 * 1024

PROBE = """
import json, os, time
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("profile_probe")
node.create_publisher(String, "/profile_probe", 10)
time.sleep(0.3)
files = {}
for line in open("/proc/self/maps"):
    name = line.split()[-1] if line.split() else ""
    if name.startswith("/dev/shm/fastrtps_"):
        files[name.removeprefix("/dev/shm/")] = os.path.getsize(name)
print(json.dumps(files))
node.destroy_node()
rclpy.shutdown()
"""


def _ports_in_use(domain: int) -> bool:
    """Whether shared-memory port files of ``domain``'s range exist already (left by a killed
    participant: Fast DDS opens an existing port file as it is, at its old size)."""
    base = 7400 + 250 * domain
    names = (n.removeprefix("fastrtps_port") for n in os.listdir("/dev/shm")
             if n.startswith("fastrtps_port"))
    return any(n.isdigit() and base <= int(n) < base + 250 for n in names)


def _clean_domain() -> int:
    """A domain reserved for this process with no port files left in its range."""
    for _ in range(50):
        domain = reserve_domain_id()
        if not _ports_in_use(domain):
            return domain
    raise AssertionError("no ROS domain without stale Fast DDS port files in /dev/shm")


def _probe(profile: str | None, domain: int) -> dict[str, int]:
    """The Fast DDS shared-memory files a fresh process maps once it has a node, alone in
    ``domain``."""
    env = os.environ.copy()
    env["ROS_DOMAIN_ID"] = str(domain)
    env.pop(FASTDDS_PROFILES_ENV, None)
    if profile is not None:
        env[FASTDDS_PROFILES_ENV] = profile
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, timeout=60, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _own_port_size(files: dict[str, int], domain: int) -> int:
    """The size of the participant's own unicast listening port (7400 + 250 × domain + ...),
    which grows with its port_queue_capacity."""
    base = 7400 + 250 * domain
    sizes = [size for name, size in files.items()
             if name.startswith("fastrtps_port") and int(name.removeprefix("fastrtps_port"))
             >= base]
    assert sizes, files
    return max(sizes)


def test_profile_sets_a_large_shm_transport_and_keeps_udp() -> None:
    root = ElementTree.parse(FASTDDS_PROFILE).getroot()
    descriptors = {d.findtext("f:transport_id", default="", namespaces=NS): d
                   for d in root.iterfind(".//f:transport_descriptor", NS)}
    kinds = {tid: d.findtext("f:type", default="", namespaces=NS)
             for tid, d in descriptors.items()}
    assert sorted(kinds.values()) == ["SHM", "UDPv4"]
    shm = next(d for d in descriptors.values() if d.findtext("f:type", namespaces=NS) == "SHM")
    assert int(shm.findtext("f:port_queue_capacity", namespaces=NS) or 0) >= 16 * DEFAULT_PORT_QUEUE
    assert int(shm.findtext("f:segment_size", namespaces=NS) or 0) >= 16 * DEFAULT_SEGMENT
    participant = root.find(".//f:participant", NS)
    assert participant is not None and participant.get("is_default_profile") == "true"
    assert participant.findtext(".//f:useBuiltinTransports", namespaces=NS) == "false"
    used = [t.text or "" for t in participant.iterfind(".//f:userTransports/f:transport_id", NS)]
    assert sorted(used) == sorted(descriptors)
    check_fastdds_profile(FASTDDS_PROFILE)


def test_profile_is_applied_to_a_participant_created_after_it() -> None:
    # each probe alone in a domain of its own: a port file left in /dev/shm by a killed
    # participant of the same domain is reopened at its old size (a CI run failed so)
    default_domain, profiled_domain = _clean_domain(), _clean_domain()
    default = _probe(None, default_domain)
    profiled = _probe(str(FASTDDS_PROFILE), profiled_domain)
    assert _own_port_size(profiled, profiled_domain) > \
        _own_port_size(default, default_domain) * 4
    # this participant's own segment (others' mapped segments are those of its peers)
    assert max(profiled.values()) >= 16 * DEFAULT_SEGMENT


def test_use_fastdds_profile_sets_the_variable_unless_set(tmp_path: Path) -> None:
    env: dict[str, str] = {}
    assert use_fastdds_profile(env) == str(FASTDDS_PROFILE)
    assert env == {FASTDDS_PROFILES_ENV: str(FASTDDS_PROFILE)}
    own = tmp_path / "own.xml"
    own.write_text(f'<dds xmlns="{NS["f"]}"><profiles/></dds>')
    mine = {FASTDDS_PROFILES_ENV: str(own)}
    assert use_fastdds_profile(mine) == str(own)
    assert mine == {FASTDDS_PROFILES_ENV: str(own)}


@pytest.mark.parametrize(("text", "message"), [
    ("<dds><profiles>", "not well-formed XML"),
    ("<profiles/>", "not <dds>"),
    (None, "No such file"),
])
def test_a_bad_profile_is_a_clear_error(tmp_path: Path, text: str | None, message: str) -> None:
    path = tmp_path / "bad.xml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(TransportProfileError, match=message) as info:
        use_fastdds_profile({FASTDDS_PROFILES_ENV: str(path)})
    assert str(path) in str(info.value) and FASTDDS_PROFILES_ENV in str(info.value)


def test_hilare_record_rejects_a_malformed_profile(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text("<dds><profiles></dds>")
    env = {**os.environ, FASTDDS_PROFILES_ENV: str(bad)}
    out = subprocess.run([sys.executable, "-m", "hilare.cli", "record", str(tmp_path / "bag")],
                         env=env, capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 2, out.stderr
    assert "not well-formed XML" in out.stderr and str(bad) in out.stderr
    assert not (tmp_path / "bag").exists()


def test_a_suite_process_loads_the_profile_before_its_participant(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(FASTDDS_PROFILES_ENV, raising=False)
    seen: dict[str, str | None] = {}

    def factory() -> Node:
        seen["profile"] = os.environ.get(FASTDDS_PROFILES_ENV)
        raise KeyboardInterrupt  # a Ctrl-C while starting: a clean exit

    assert run_node(factory, args=[]) == 0
    assert seen == {"profile": str(FASTDDS_PROFILE)}


def test_a_suite_process_with_a_bad_profile_exits_with_the_reason(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text("<profiles/>")
    monkeypatch.setenv(FASTDDS_PROFILES_ENV, str(bad))

    def factory() -> Node:
        raise AssertionError("no node may start on a broken transport profile")

    assert run_node(factory, args=[]) == 2
    assert "not <dds>" in capsys.readouterr().err
