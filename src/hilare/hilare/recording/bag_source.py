"""A recording opened for replay: its topics and a stream of its messages in log-time order.

Accepts a rosbag2-style directory as :class:`hilare.recording.recorder.Recorder` writes it, or
one ``.mcap`` file. ``metadata.yaml`` names the files and the offered QoS; when it is missing
or malformed and the MCAP files are readable, their summary sections are used instead (with a
warning), like ``hilare info``. Messages are read chunk by chunk through the MCAP chunk
index (``mcap.reader.SeekingReader``), so a recording is never loaded whole into memory. A
file without a summary (recorder killed) is refused with the command that repairs it. No ROS.
"""

from __future__ import annotations

import glob
import heapq
import os
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Optional

from mcap.exceptions import McapError
from mcap.reader import SeekingReader, make_reader
from mcap.summary import Summary

from hilare.recording.bag_info import BagInfoError, _qos_list, read_metadata
from hilare.recording.replay_options import (
    ReplayError,
    ReplayOptions,
    output_names,
    select_topics,
)

MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, log time [ns] and CDR bytes."""

    topic: str
    log_time: int
    data: bytes


@dataclass
class ReplayTopic:
    """One topic of a recording as replay needs it."""

    name: str
    type: str
    offers: list[dict[str, Any]]
    message_count: int

    @property
    def latched(self) -> bool:
        """Every recorded publisher offered transient-local durability (a poster)."""
        return bool(self.offers) and all(
            str(o.get("durability", "")).lower() in ("transient_local", "1")
            for o in self.offers)


@dataclass
class BagSource:
    """A readable recording: its MCAP files, time span and topics."""

    path: str
    files: list[str]
    start_ns: int
    end_ns: int
    topics: dict[str, ReplayTopic]
    warning: str = ""

    @property
    def duration_ns(self) -> int:
        """Recorded time between the first and the last message."""
        return self.end_ns - self.start_ns

    def messages(self, topics: Collection[str], first_ns: Optional[int] = None,
                 last_ns: Optional[int] = None) -> Iterator[BagMessage]:
        """The messages of ``topics`` with ``first_ns <= log_time <= last_ns``, in log-time
        order across files. Closing the iterator closes the files."""
        streams = [_file_messages(path, set(topics), first_ns, last_ns) for path in self.files]
        if len(streams) == 1:
            yield from streams[0]
            return
        yield from heapq.merge(*streams, key=lambda m: m.log_time)

    def latest_before(self, topics: Collection[str], before_ns: int) -> list[BagMessage]:
        """The last message of each topic with ``log_time < before_ns``, oldest first."""
        if not topics or before_ns <= self.start_ns:
            return []
        latest: dict[str, BagMessage] = {}
        for message in self.messages(topics, None, before_ns - 1):
            latest[message.topic] = message
        return sorted(latest.values(), key=lambda m: m.log_time)


def _file_messages(path: str, topics: set[str], first_ns: Optional[int],
                   last_ns: Optional[int]) -> Iterator[BagMessage]:
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)  # damage is an error, not data
            for _schema, channel, message in reader.iter_messages(
                    topics=sorted(topics), log_time_order=True, starting_at=first_ns,
                    ending_at=last_ns):
                data = message.data
                yield BagMessage(channel.topic, message.log_time,
                                 data if isinstance(data, bytes) else bytes(data))
    except OSError as exc:
        raise ReplayError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except Exception as exc:  # a damaged chunk: mcap, zstd and lz4 each raise their own type
        raise ReplayError(f"{path} is damaged ({type(exc).__name__}: {exc}); "
                          f"try `hilare bag reindex {os.path.dirname(path)}`") from exc


def _summary(path: str) -> Summary:
    summary: Optional[Summary] = None
    cause: Optional[Exception] = None
    try:
        with open(path, "rb") as stream:
            is_mcap = stream.read(len(MCAP_MAGIC)) == MCAP_MAGIC
            if is_mcap:
                stream.seek(0)
                try:
                    summary = SeekingReader(stream).get_summary()
                except (McapError, ValueError, EOFError) as exc:
                    cause = exc  # cut short: no footer, or a summary that ends mid-record
    except OSError as exc:
        raise ReplayError(f"cannot read {path}: {exc.strerror or exc}") from exc
    if not is_mcap:
        raise ReplayError(f"{path} is not an MCAP file")
    if summary is None or summary.statistics is None:
        raise ReplayError(
            f"{path} has no summary section (the recorder did not close it); rebuild it with "
            f"`hilare bag reindex {os.path.dirname(path) or '.'}`") from cause
    return summary


def _topics_from_summaries(summaries: Sequence[Summary]) -> dict[str, ReplayTopic]:
    topics: dict[str, ReplayTopic] = {}
    for summary in summaries:
        assert summary.statistics is not None
        counts = summary.statistics.channel_message_counts
        for channel_id, channel in sorted(summary.channels.items()):
            schema = summary.schemas.get(channel.schema_id)
            if channel.message_encoding != "cdr":
                continue  # only CDR payloads can be published as they are
            topic = topics.setdefault(channel.topic, ReplayTopic(
                channel.topic, schema.name if schema else "", [], 0))
            topic.message_count += int(counts.get(channel_id, 0))
            if not topic.offers:
                topic.offers = _qos_list(channel.metadata.get("offered_qos_profiles", ""))
            if not topic.type and schema is not None:
                topic.type = schema.name
    return topics


def open_recording(path: str) -> BagSource:
    """The recording at ``path`` (directory or ``.mcap`` file); ReplayError when it is not a
    readable one."""
    if not os.path.exists(path):
        raise ReplayError(f"{path} does not exist")
    warning = ""
    offers: dict[str, list[dict[str, Any]]] = {}
    if os.path.isfile(path):
        files = [path]
    elif not os.path.isdir(path):
        raise ReplayError(f"{path} is neither a recording directory nor an .mcap file")
    else:
        try:
            info = read_metadata(path)
            if info.storage and info.storage != "mcap":
                raise ReplayError(f"{path} is a {info.storage} recording; only MCAP is "
                                  f"supported")
            files = [os.path.join(path, f) for f in info.files]
            if not files:
                raise BagInfoError(f"{os.path.join(path, 'metadata.yaml')} names no file")
            missing = [f for f in files if not os.path.isfile(f)]
            if missing:
                raise ReplayError(f"{path}/metadata.yaml names {', '.join(missing)}, which "
                                  f"does not exist")
            offers = {t.name: t.offered_qos for t in info.topics if t.offered_qos}
        except BagInfoError as meta_error:
            files = sorted(glob.glob(os.path.join(path, "*.mcap")))
            if not files:
                raise ReplayError(f"{path} is not a recording: {meta_error}, and no .mcap "
                                  f"file") from meta_error
            warning = f"{meta_error}; using the MCAP summary instead"
    summaries = [_summary(f) for f in files]
    topics = _topics_from_summaries(summaries)
    for name, topic_offers in offers.items():
        if name in topics:
            topics[name].offers = topic_offers
    stats = [s.statistics for s in summaries if s.statistics and s.statistics.message_count]
    start = min((s.message_start_time for s in stats), default=0)
    end = max((s.message_end_time for s in stats), default=0)
    return BagSource(path=path, files=files, start_ns=start, end_ns=end, topics=topics,
                     warning=warning)


@dataclass
class ReplayPlan:
    """What one replay publishes: recorded topics, their output names, the time window."""

    topics: list[str]
    outputs: dict[str, str]
    first_ns: int
    last_ns: int                       # inclusive
    latched: list[str] = field(default_factory=list)

    @property
    def duration_ns(self) -> int:
        """Recorded time the window spans."""
        return max(0, self.last_ns - self.first_ns)


def plan_replay(source: BagSource, options: ReplayOptions) -> ReplayPlan:
    """Check ``options`` against ``source`` and decide what to play; ReplayError when they do
    not fit (unknown topic, bad remap, start offset past the end)."""
    recorded = list(source.topics)
    topics = select_topics(recorded, options.topics, options.exclude)
    if not topics:
        raise ReplayError(f"nothing to replay: no topic of {source.path} is selected"
                          if recorded else f"{source.path} holds no topic")
    outputs = output_names(topics, {t: source.topics[t].type for t in recorded}, options.remaps)
    first, last = options.window(source.start_ns)
    if first > source.end_ns:
        raise ReplayError(f"--start-offset {options.start_offset:g} s is past the end of the "
                          f"recording ({source.duration_ns / 1e9:.3f} s long)")
    last = source.end_ns if last is None else min(last, source.end_ns)
    latched = [t for t in topics if source.topics[t].latched]
    return ReplayPlan(topics=topics, outputs=outputs, first_ns=first, last_ns=last,
                      latched=latched)


def plan_messages(source: BagSource, plan: ReplayPlan,
                  republish_latched: bool = True) -> Iterator[BagMessage]:
    """The messages one pass of ``plan`` publishes: the latest latched values from before the
    window first (so a poster written once before the start offset still reaches its
    readers), then the window in log-time order."""
    if republish_latched and plan.latched:
        yield from source.latest_before(plan.latched, plan.first_ns)
    yield from source.messages(plan.topics, plan.first_ns, plan.last_ns)
