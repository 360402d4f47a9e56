"""The suite's Fast DDS transport profile, loaded by every process of the suite.

Between processes on one host Fast DDS moves samples over its shared-memory transport: the
writer copies each one into its own participant's segment (default 512 KiB) and pushes a
descriptor into the reader participant's listening port (default 512 descriptors). When a
reader's process does not run for a moment (descheduled on a loaded machine, or frozen), a
full port drops every further sample for it, and a full writer segment reclaims the buffers
still queued for it; a reliable keep-last writer (posters: keep-last 1) cannot resend what its
history no longer holds, so those samples are lost. At five times the suite's traffic (~6000
messages/s) either limit is reached in about 0.1 s. :data:`FASTDDS_PROFILE` gives each
participant a port of 16384 descriptors and an 8 MiB segment; both sides need it (the reader
the port, the writer the segment: ``scripts/bench_recorder.py --stall-test`` measures each),
so :func:`hilare.genom.runtime.run_node`, ``hilare record`` and ``hilare replay`` load it
before their participant exists. A profile the user names in
``FASTRTPS_DEFAULT_PROFILES_FILE`` is kept.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path
from typing import Optional
from xml.etree import ElementTree

FASTDDS_PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
"""The environment variable Fast DDS 2.x reads its XML profiles from (once per process, when
the first participant is created)."""
FASTDDS_PROFILE = Path(__file__).with_name("fastdds_shm.xml")
"""The suite's Fast DDS profile (see the module docstring and the file's own comment)."""


class TransportProfileError(ValueError):
    """A Fast DDS profiles file that cannot be used (missing, malformed, not ``<dds>``)."""


def check_fastdds_profile(path: str | os.PathLike[str]) -> None:
    """Raise :class:`TransportProfileError` naming ``path`` when it is not a readable Fast DDS
    XML profiles file (Fast DDS itself only logs a parse error and goes on with its
    defaults)."""
    try:
        root = ElementTree.parse(path).getroot()
    except OSError as exc:
        raise TransportProfileError(
            f"Fast DDS profile {path} ({FASTDDS_PROFILES_ENV}): {exc.strerror or exc}") from exc
    except ElementTree.ParseError as exc:
        raise TransportProfileError(
            f"Fast DDS profile {path} ({FASTDDS_PROFILES_ENV}) is not well-formed XML: "
            f"{exc}") from exc
    if root.tag.rsplit("}", 1)[-1] != "dds":
        raise TransportProfileError(
            f"Fast DDS profile {path} ({FASTDDS_PROFILES_ENV}): the root element is "
            f"<{root.tag.rsplit('}', 1)[-1]}>, not <dds>")


def use_fastdds_profile(environ: Optional[MutableMapping[str, str]] = None) -> str:
    """Make the participant this process creates next load :data:`FASTDDS_PROFILE` (call it
    before ``rclpy.init``): sets :data:`FASTDDS_PROFILES_ENV` unless it is already set (the
    user's own profile is kept). Checks the file in use (:func:`check_fastdds_profile`) and
    returns its path."""
    env = os.environ if environ is None else environ
    path = env.get(FASTDDS_PROFILES_ENV) or str(FASTDDS_PROFILE)
    check_fastdds_profile(path)
    env[FASTDDS_PROFILES_ENV] = path
    return path
