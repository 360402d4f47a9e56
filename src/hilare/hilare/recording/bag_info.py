"""``hilare info DIR``: what a recording holds, from its ``metadata.yaml`` or, when that file
is missing or malformed, from the MCAP file's summary section."""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from typing import Any, Optional

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader


class BagInfoError(Exception):
    """A directory that is not a readable recording."""


@dataclass
class TopicInfo:
    """One topic of a recording."""

    name: str
    type: str
    message_count: int
    offered_qos: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class BagInfo:
    """The summary of a recording."""

    path: str
    source: str  # "metadata.yaml" or the MCAP file read instead
    start_ns: int
    duration_ns: int
    message_count: int
    topics: list[TopicInfo]
    files: list[str]
    size_bytes: int
    storage: str = "mcap"
    warning: str = ""

    def report(self) -> str:
        """Human-readable text, ``ros2 bag info`` style."""
        lines = []
        if self.warning:
            lines.append(f"warning: {self.warning}")
        lines += [
            f"Files:             {', '.join(self.files)}",
            f"Bag size:          {_size(self.size_bytes)}",
            f"Storage id:        {self.storage}",
            f"Duration:          {self.duration_ns / 1e9:.3f} s",
            f"Start:             {self.start_ns / 1e9:.3f} s",
            f"Messages:          {self.message_count}",
            f"Topic information: ({len(self.topics)} topics, read from {self.source})",
        ]
        for topic in self.topics:
            lines.append(f"  {topic.name} | {topic.type} | {topic.message_count} msgs | "
                         f"{_qos_text(topic.offered_qos)}")
        return "\n".join(lines)


def _size(size: int) -> str:
    value = float(size)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if value < 1024 or unit == "GiB":
            return f"{value:.1f} {unit}" if unit != "B" else f"{size} B"
        value /= 1024
    return f"{size} B"


def _qos_text(offers: list[dict[str, Any]]) -> str:
    if not offers:
        return "QoS unknown"
    texts = sorted({f"{o.get('reliability', '?')}/{o.get('durability', '?')}/"
                    f"{o.get('history', '?')}({o.get('depth', '?')})" for o in offers})
    return "QoS " + ", ".join(texts)


def _qos_list(value: Any) -> list[dict[str, Any]]:
    """offered_qos_profiles: a YAML sequence (version 9) or YAML text (older versions)."""
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value) if value.strip() else []
        except yaml.YAMLError:
            return []
    return [v for v in value if isinstance(v, dict)] if isinstance(value, list) else []


def _dir_size(paths: list[str]) -> int:
    return sum(os.path.getsize(p) for p in paths if os.path.isfile(p))


def read_metadata(directory: str) -> BagInfo:
    """The recording described by ``directory/metadata.yaml``; BagInfoError if missing or
    malformed."""
    path = os.path.join(directory, "metadata.yaml")
    try:
        with open(path, encoding="utf-8") as stream:
            doc = yaml.safe_load(stream)
    except FileNotFoundError as exc:
        raise BagInfoError(f"{path} not found") from exc
    except OSError as exc:
        raise BagInfoError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except yaml.YAMLError as exc:
        raise BagInfoError(f"{path} is not valid YAML: {exc}") from exc
    try:
        info = doc["rosbag2_bagfile_information"]
        topics = [
            TopicInfo(name=str(t["topic_metadata"]["name"]), type=str(t["topic_metadata"]["type"]),
                      message_count=int(t["message_count"]),
                      offered_qos=_qos_list(t["topic_metadata"].get("offered_qos_profiles")))
            for t in info.get("topics_with_message_count") or []
        ]
        files = [str(f) for f in info.get("relative_file_paths") or []]
        return BagInfo(
            path=directory, source="metadata.yaml",
            start_ns=int(info["starting_time"]["nanoseconds_since_epoch"]),
            duration_ns=int(info["duration"]["nanoseconds"]),
            message_count=int(info["message_count"]),
            topics=topics, files=files,
            size_bytes=_dir_size([os.path.join(directory, f) for f in files]),
            storage=str(info.get("storage_identifier", "")),
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BagInfoError(f"{path} is not a rosbag2 metadata file (missing or bad field "
                           f"{exc})") from exc


def read_mcap_summary(path: str) -> BagInfo:
    """The recording in the MCAP file ``path``, from its summary section."""
    try:
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
    except (OSError, McapError, ValueError) as exc:
        raise BagInfoError(f"cannot read {path}: {exc}") from exc
    if summary is None or summary.statistics is None:
        raise BagInfoError(f"{path} has no summary section (recording not closed?)")
    stats = summary.statistics
    topics = []
    for channel_id, channel in sorted(summary.channels.items()):
        schema = summary.schemas.get(channel.schema_id)
        topics.append(TopicInfo(
            name=channel.topic, type=schema.name if schema else "?",
            message_count=int(stats.channel_message_counts.get(channel_id, 0)),
            offered_qos=_qos_list(channel.metadata.get("offered_qos_profiles", ""))))
    start = stats.message_start_time if stats.message_count else 0
    return BagInfo(
        path=os.path.dirname(path), source=os.path.basename(path), start_ns=start,
        duration_ns=(stats.message_end_time - start) if stats.message_count else 0,
        message_count=int(stats.message_count), topics=topics,
        files=[os.path.basename(path)], size_bytes=os.path.getsize(path))


def read_bag_info(path: str) -> BagInfo:
    """The recording at ``path`` (a directory, or an ``.mcap`` file). Falls back to the MCAP
    summary when ``metadata.yaml`` is missing or malformed; BagInfoError when neither works."""
    if os.path.isfile(path) and path.endswith(".mcap"):
        return read_mcap_summary(path)
    if not os.path.isdir(path):
        raise BagInfoError(f"{path} is not a recording directory")
    try:
        return read_metadata(path)
    except BagInfoError as meta_error:
        mcaps = sorted(glob.glob(os.path.join(path, "*.mcap")))
        if not mcaps:
            raise BagInfoError(f"{meta_error}, and no .mcap file in {path}") from meta_error
        infos = [read_mcap_summary(p) for p in mcaps]
        merged: Optional[BagInfo] = None
        for info in infos:
            if merged is None:
                merged = info
                continue
            end = max(merged.start_ns + merged.duration_ns, info.start_ns + info.duration_ns)
            merged.start_ns = min(merged.start_ns, info.start_ns)
            merged.duration_ns = end - merged.start_ns
            merged.message_count += info.message_count
            merged.topics += info.topics
            merged.files += info.files
            merged.size_bytes += info.size_bytes
        assert merged is not None
        merged.path = path
        merged.warning = f"{meta_error}; read the MCAP summary instead"
        return merged
