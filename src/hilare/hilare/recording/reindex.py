"""Rebuild a recording whose process died: ``hilare bag reindex DIR``.

A recorder killed mid-run leaves an MCAP file without its summary (and often a last chunk cut
short) and no ``metadata.yaml``. Every complete record is still there: this reads the file
sequentially up to the first damaged record, rewrites it with a summary (same schemas,
channels, messages, times and chunk compression) and writes ``metadata.yaml`` from what was
read. The original file is kept next to it as ``<name>.damaged``.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from typing import Any, Optional

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from hilare.recording.recorder import (
    COMPRESSIONS,
    RecordingError,
    TopicSummary,
    bag_metadata,
)


@dataclass
class ReindexResult:
    """What the rebuilt recording holds."""

    path: str
    messages: int
    topics: int
    complete: bool              # the original file ended cleanly (it had its summary)
    damaged_copy: Optional[str]
    per_topic: dict[str, int] = field(default_factory=dict)


def _offers(channel: Channel) -> list[dict[str, Any]]:
    try:
        value = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]")
    except yaml.YAMLError:
        return []
    return value if isinstance(value, list) else []


def reindex(directory: str, compression: str = "zstd") -> ReindexResult:
    """Rebuild the MCAP file and ``metadata.yaml`` of the recording in ``directory``."""
    if compression not in COMPRESSIONS:
        raise RecordingError(f"unknown compression {compression!r}")
    files = sorted(glob.glob(os.path.join(directory, "*.mcap")))
    if not files:
        raise RecordingError(f"no .mcap file in {directory}")
    if len(files) > 1:
        raise RecordingError(f"{directory} holds several .mcap files; reindex one at a time")
    path = files[0]
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    complete = False
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
            complete = True
        except (McapError, EOFError, ValueError, OSError):
            complete = False  # everything up to the damaged record is kept
    rebuilt = path + ".rebuilding"
    counts: dict[int, int] = {}
    with open(rebuilt, "wb") as out:
        writer = Writer(out, compression=COMPRESSIONS[compression])
        writer.start(profile="ros2", library="hilare-reindex")
        schema_ids = {old: writer.register_schema(s.name, s.encoding, s.data)
                      for old, s in schemas.items()}
        channel_ids = {old: writer.register_channel(c.topic, c.message_encoding,
                                                    schema_ids.get(c.schema_id, 0), c.metadata)
                       for old, c in channels.items()}
        for message in messages:
            if message.channel_id not in channel_ids:
                continue
            writer.add_message(channel_ids[message.channel_id], message.log_time, message.data,
                               message.publish_time, message.sequence)
            counts[message.channel_id] = counts.get(message.channel_id, 0) + 1
        writer.finish()
    damaged: Optional[str] = None
    if not complete:
        damaged = path + ".damaged"
        os.replace(path, damaged)
    os.replace(rebuilt, path)
    times = [m.log_time for m in messages if m.channel_id in channel_ids]
    topics = [TopicSummary(c.topic, schemas[c.schema_id].name if c.schema_id in schemas else "",
                           _offers(c), c.metadata.get("topic_type_hash", ""),
                           counts.get(old, 0))
              for old, c in channels.items()]
    metadata = bag_metadata(os.path.basename(path), topics, min(times) if times else None,
                            max(times) if times else None, compression)
    with open(os.path.join(directory, "metadata.yaml"), "w", encoding="utf-8") as out_meta:
        yaml.safe_dump(metadata, out_meta, sort_keys=False)
    return ReindexResult(path, sum(counts.values()), len(topics), complete, damaged,
                         {t.name: t.count for t in topics})
