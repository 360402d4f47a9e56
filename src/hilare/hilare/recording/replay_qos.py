"""The QoS a replayed topic is offered with, rebuilt from the offers stored in the recording.

The recorder stores each publisher's offered QoS (``offered_qos_profiles``, rosbag2 metadata
version 9: policy names and ``{sec, nsec}`` durations; older versions wrote enum numbers,
also read here). Replay follows rosbag2's ``adapt_offer_to_recorded_offers``: when every
recorded publisher offered the same compatibility-relevant policies (reliability, durability,
deadline, liveliness, lease), that profile is offered again; otherwise rosbag2's default
(reliable, volatile). So a latched poster is replayed transient-local and a stream volatile.

The ROS graph does not report history depth (``unknown``, depth 0): the depth is then
:data:`LATCHED_DEPTH_PER_PUBLISHER` per recorded publisher for transient-local topics (each
original writer kept its last value, as a GenoM poster does) and :data:`STREAM_DEPTH` for the
others. Only ``rclpy.qos`` is imported: no context is needed, tests run without ``rclpy.init``.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

import yaml
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from hilare.recording.replay_options import ReplayError

STREAM_DEPTH = 100
"""Keep-last depth of replayed volatile topics whose depth is unknown: deeper than rosbag2's
10 because a fast replay bursts and reliable readers must be able to catch up."""
LATCHED_DEPTH_PER_PUBLISHER = 1
"""Keep-last depth per recorded publisher of a transient-local topic (poster QoS, §4)."""

# rmw writes an infinite duration as the largest value it can hold
_INFINITE_SECONDS = 2_147_483_647
_INFINITE_NS = 9_223_372_036_854_775_807

E = TypeVar("E", bound=enum.IntEnum)


def _policy(kind: type[E], value: Any, field: str) -> E:
    """A policy from its name (``reliable``) or its rmw number (``1``)."""
    try:
        if isinstance(value, bool):
            raise ValueError(value)
        if isinstance(value, int):
            return kind(value)
        text = str(value).strip()
        if text.isdigit():
            return kind(int(text))
        return kind[text.upper()]
    except (KeyError, ValueError) as exc:
        names = ", ".join(m.name.lower() for m in kind)
        raise ReplayError(f"bad QoS {field} {value!r}: one of {names}") from exc


def _duration(value: Any, field: str) -> Duration:
    """``{sec, nsec}`` or nanoseconds; an infinite (or unset) duration gives the default."""
    if value is None:
        return Duration()
    try:
        if isinstance(value, Mapping):
            sec, nsec = int(value.get("sec", 0)), int(value.get("nsec", 0))
            nanoseconds = sec * 1_000_000_000 + nsec
            infinite = sec >= _INFINITE_SECONDS
        else:
            nanoseconds = int(value)
            infinite = False
    except (TypeError, ValueError) as exc:
        raise ReplayError(f"bad QoS {field} {value!r}: expected {{sec, nsec}}") from exc
    if nanoseconds < 0:
        raise ReplayError(f"bad QoS {field} {value!r}: negative")
    if infinite or nanoseconds >= _INFINITE_NS:
        return Duration()
    return Duration(nanoseconds=nanoseconds)


def qos_from_dict(offer: Mapping[str, Any], default_depth: int = STREAM_DEPTH) -> QoSProfile:
    """One stored QoS profile as a QoSProfile; an unknown history or depth 0 gives keep-last
    ``default_depth``. ReplayError on a value that is not a policy."""
    if not isinstance(offer, Mapping):
        raise ReplayError(f"bad QoS profile {offer!r}: expected a mapping")
    history = _policy(HistoryPolicy, offer.get("history", "keep_last"), "history")
    try:
        depth = int(offer.get("depth", 0) or 0)
    except (TypeError, ValueError) as exc:
        raise ReplayError(f"bad QoS depth {offer.get('depth')!r}") from exc
    if depth < 0:
        raise ReplayError(f"bad QoS depth {depth}: negative")
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    if history == HistoryPolicy.KEEP_LAST and depth == 0:
        depth = default_depth
    reliability = _policy(ReliabilityPolicy, offer.get("reliability", "reliable"),
                          "reliability")
    durability = _policy(DurabilityPolicy, offer.get("durability", "volatile"), "durability")
    liveliness = _policy(LivelinessPolicy, offer.get("liveliness", "system_default"),
                         "liveliness")
    # a publisher must offer a concrete policy: "unknown" means "as the middleware likes"
    if reliability in (ReliabilityPolicy.UNKNOWN, ReliabilityPolicy.BEST_AVAILABLE):
        reliability = ReliabilityPolicy.RELIABLE
    if durability in (DurabilityPolicy.UNKNOWN, DurabilityPolicy.BEST_AVAILABLE):
        durability = DurabilityPolicy.VOLATILE
    if liveliness in (LivelinessPolicy.UNKNOWN, LivelinessPolicy.BEST_AVAILABLE):
        liveliness = LivelinessPolicy.SYSTEM_DEFAULT
    return QoSProfile(
        history=history,
        depth=max(depth, 1) if history == HistoryPolicy.KEEP_LAST else depth,
        reliability=reliability,
        durability=durability,
        deadline=_duration(offer.get("deadline"), "deadline"),
        lifespan=_duration(offer.get("lifespan"), "lifespan"),
        liveliness=liveliness,
        liveliness_lease_duration=_duration(offer.get("liveliness_lease_duration"),
                                            "liveliness_lease_duration"),
        avoid_ros_namespace_conventions=bool(offer.get("avoid_ros_namespace_conventions",
                                                       False)),
    )


def default_replay_qos() -> QoSProfile:
    """rosbag2's fallback offer: reliable, volatile, keep-last."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _compatibility_key(qos: QoSProfile) -> tuple[Any, ...]:
    # history and lifespan do not decide whether a reader matches (rosbag2 ignores them too)
    return (qos.reliability, qos.durability, qos.deadline.nanoseconds, qos.liveliness,
            qos.liveliness_lease_duration.nanoseconds)


def replay_qos(offers: Sequence[Mapping[str, Any]]) -> tuple[QoSProfile, str]:
    """The QoS to replay a topic with, and a warning (empty when none)."""
    if not offers:
        return default_replay_qos(), "no recorded QoS; replaying reliable and volatile"
    profiles = [qos_from_dict(o) for o in offers]
    if len({_compatibility_key(p) for p in profiles}) > 1:
        return default_replay_qos(), ("the recorded publishers offered different QoS; "
                                      "replaying reliable and volatile (as rosbag2 does)")
    chosen = profiles[0]
    recorded_depth = max(int(o.get("depth", 0) or 0) for o in offers)
    if chosen.history == HistoryPolicy.KEEP_LAST and recorded_depth == 0:
        if chosen.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            chosen.depth = LATCHED_DEPTH_PER_PUBLISHER * len(offers)
        else:
            chosen.depth = STREAM_DEPTH
    return chosen, ""


def load_qos_overrides(path: str) -> dict[str, QoSProfile]:
    """A rosbag2 ``--qos-profile-overrides-path`` file: ``{topic: {policy: value, ...}}``."""
    try:
        with open(path, encoding="utf-8") as stream:
            doc = yaml.safe_load(stream)
    except OSError as exc:
        raise ReplayError(f"cannot read QoS overrides {path}: {exc.strerror or exc}") from exc
    except yaml.YAMLError as exc:
        raise ReplayError(f"QoS overrides {path} is not valid YAML: {exc}") from exc
    if doc is None:
        return {}
    if not isinstance(doc, Mapping):
        raise ReplayError(f"QoS overrides {path} must map topic names to QoS profiles")
    overrides: dict[str, QoSProfile] = {}
    for topic, offer in doc.items():
        name = str(topic) if str(topic).startswith("/") else f"/{topic}"
        try:
            overrides[name] = qos_from_dict(offer)
        except ReplayError as exc:
            raise ReplayError(f"QoS overrides {path}, topic {name}: {exc}") from exc
    return overrides
