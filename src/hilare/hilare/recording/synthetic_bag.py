"""Synthetic recordings for replay tests and benchmarks: rosbag2-style directories written
directly with ``mcap.writer`` (exact, known log times), in the layout
:class:`hilare.recording.recorder.Recorder` writes. No ROS entity is created."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import yaml
from mcap.writer import CompressionType, Writer

from hilare.recording.recorder import TopicSummary, bag_metadata
from hilare.recording.schema import message_definition

T0_NS = 1_700_000_000_000_000_000
"""Start of every synthetic recording (a wall-clock-like epoch time)."""


def offer(durability: str = "volatile", reliability: str = "reliable") -> dict[str, Any]:
    """One offered QoS as the recorder stores it (the graph reports no depth)."""
    zero = {"sec": 0, "nsec": 0}
    return {"history": "unknown", "depth": 0, "reliability": reliability,
            "durability": durability, "deadline": zero, "lifespan": zero,
            "liveliness": "automatic", "liveliness_lease_duration": zero,
            "avoid_ros_namespace_conventions": False}


@dataclass
class SyntheticTopic:
    """A topic of a synthetic recording."""

    name: str
    type: str
    offers: list[dict[str, Any]]
    definition: Optional[str] = None  # ros2msg text; None: built from the installed type


def write_bag(directory: Path, topics: Sequence[SyntheticTopic],
              messages: Sequence[tuple[str, int, bytes]], chunk_size: int = 1 << 20,
              compression: CompressionType = CompressionType.ZSTD) -> Path:
    """Write ``messages`` (topic, log time [ns], CDR bytes; in log-time order) into a new
    recording ``directory``; returns the MCAP file."""
    os.makedirs(directory, exist_ok=True)
    name = f"{directory.name}_0.mcap"
    path = directory / name
    counts = {t.name: 0 for t in topics}
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=compression)
        writer.start(profile="ros2", library="hilare-test")
        channels = {}
        for topic in topics:
            text = (topic.definition if topic.definition is not None
                    else message_definition(topic.type))
            schema = writer.register_schema(topic.type, "ros2msg", text.encode())
            channels[topic.name] = writer.register_channel(
                topic.name, "cdr", schema,
                {"offered_qos_profiles": yaml.safe_dump(topic.offers, sort_keys=False),
                 "topic_type_hash": ""})
        for topic_name, log_time, data in messages:
            writer.add_message(channels[topic_name], log_time, data, log_time,
                               counts[topic_name])
            counts[topic_name] += 1
        writer.finish()
    times = [m[1] for m in messages]
    meta = bag_metadata(name, [TopicSummary(t.name, t.type, t.offers, "", counts[t.name])
                               for t in topics],
                        min(times) if times else None, max(times) if times else None, "zstd")
    with open(directory / "metadata.yaml", "w", encoding="utf-8") as out:
        yaml.safe_dump(meta, out, sort_keys=False)
    return path
