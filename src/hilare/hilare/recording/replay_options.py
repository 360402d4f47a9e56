"""What ``hilare replay`` is asked to do, validated without ROS (ARCHITECTURE §7).

The options follow ``ros2 bag play`` (rosbag2 ``PlayOptions``): rate factor, loop, topic
include list and exclude regular expression, ``old:=new`` remaps, start offset and playback
duration in recorded seconds, ``/clock`` frequency, delay before start, start paused.
Bad values raise :class:`ReplayError` (a ValueError) with a message meant for the user.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Optional

DEFAULT_CLOCK_HZ = 40.0
"""[Hz] ``--clock`` without a value: rosbag2's default ``/clock`` frequency."""

_TOPIC_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class ReplayError(ValueError):
    """A replay that cannot start: bad option, unusable recording. The message is for the
    user."""


def _finite(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ReplayError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(number):
        raise ReplayError(f"{name} must be finite, got {value!r}")
    return number


def positive(name: str, value: float) -> float:
    """``value`` as a float > 0; ReplayError otherwise."""
    number = _finite(name, value)
    if number <= 0.0:
        raise ReplayError(f"{name} must be > 0, got {value!r}")
    return number


def non_negative(name: str, value: float) -> float:
    """``value`` as a float >= 0; ReplayError otherwise."""
    number = _finite(name, value)
    if number < 0.0:
        raise ReplayError(f"{name} must be >= 0, got {value!r}")
    return number


def absolute_topic(name: str) -> str:
    """``name`` as an absolute ROS topic name (a leading ``/`` added); ReplayError when it is
    not a valid topic name (tokens of letters, digits and ``_``, not starting with a digit)."""
    text = name.strip()
    if not text:
        raise ReplayError("empty topic name")
    full = text if text.startswith("/") else "/" + text
    tokens = full[1:].split("/")
    if any(not _TOPIC_TOKEN.match(token) for token in tokens):
        raise ReplayError(f"{name!r} is not a valid topic name")
    return full


def parse_remap(text: str) -> tuple[str, str]:
    """``old:=new`` → (``/old``, ``/new``); ReplayError on any other shape."""
    parts = text.split(":=")
    if len(parts) != 2 or not parts[0].strip() or not parts[1].strip():
        raise ReplayError(f"bad remap {text!r}: expected OLD:=NEW, e.g. /scan:=/replayed/scan")
    return absolute_topic(parts[0]), absolute_topic(parts[1])


def parse_remaps(texts: Iterable[str]) -> dict[str, str]:
    """Every ``old:=new`` of ``texts`` as a mapping; one old name remapped twice is an error."""
    remaps: dict[str, str] = {}
    for text in texts:
        old, new = parse_remap(text)
        if old in remaps and remaps[old] != new:
            raise ReplayError(f"{old} is remapped twice ({remaps[old]} and {new})")
        remaps[old] = new
    return remaps


def compile_exclude(pattern: Optional[str]) -> Optional[re.Pattern[str]]:
    """The ``--exclude`` regular expression, compiled; ReplayError when it is not one."""
    if pattern is None or pattern == "":
        return None
    try:
        return re.compile(pattern)
    except re.error as exc:
        raise ReplayError(f"bad --exclude regular expression {pattern!r}: {exc}") from exc


def select_topics(
    recorded: Sequence[str],
    include: Optional[Sequence[str]] = None,
    exclude: Optional[str] = None,
) -> list[str]:
    """The recorded topics to replay, in recording order.

    ``include`` (None = all) names recorded topics; a name the recording does not hold is an
    error (a typo would otherwise replay nothing). ``exclude`` then drops every topic the
    regular expression matches in full, as rosbag2's ``--exclude-regex`` does."""
    recorded_set = set(recorded)
    if include is not None:
        wanted = [absolute_topic(t) for t in include]
        unknown = [t for t in wanted if t not in recorded_set]
        if unknown:
            raise ReplayError(f"unknown topic{'s' if len(unknown) > 1 else ''} "
                              f"{', '.join(unknown)}: the recording holds "
                              f"{', '.join(recorded) or 'no topic'}")
        chosen = [t for t in recorded if t in set(wanted)]
    else:
        chosen = list(recorded)
    regex = compile_exclude(exclude)
    if regex is not None:
        chosen = [t for t in chosen if not regex.fullmatch(t)]
    return chosen


def output_names(topics: Sequence[str], types: Mapping[str, str],
                 remaps: Mapping[str, str]) -> dict[str, str]:
    """Recorded topic → published topic. A remap of a topic the recording does not hold is an
    error; so is sending two topics of different types to one name."""
    unknown = sorted(set(remaps) - set(types))
    if unknown:
        raise ReplayError(f"cannot remap {', '.join(unknown)}: not a topic of the recording")
    names = {t: remaps.get(t, t) for t in topics}
    by_output: dict[str, str] = {}
    for topic, out in names.items():
        other = by_output.setdefault(out, topic)
        if other != topic and types[other] != types[topic]:
            raise ReplayError(f"{other} ({types[other]}) and {topic} ({types[topic]}) would "
                              f"both be published on {out}")
    return names


@dataclass
class ReplayOptions:
    """One replay. Times in seconds of recorded time except ``delay`` (wall seconds)."""

    path: str
    rate: float = 1.0
    loop: bool = False
    topics: Optional[list[str]] = None
    exclude: Optional[str] = None
    remaps: dict[str, str] = field(default_factory=dict)
    start_offset: float = 0.0
    duration: Optional[float] = None
    clock_hz: float = 0.0           # 0: no /clock
    delay: float = 0.0
    start_paused: bool = False
    quiet: bool = False
    qos_overrides_path: Optional[str] = None
    republish_latched: bool = True  # latched values older than the start offset sent at start

    def __post_init__(self) -> None:
        self.rate = positive("--rate", self.rate)
        self.start_offset = non_negative("--start-offset", self.start_offset)
        if self.duration is not None:
            self.duration = positive("--duration", self.duration)
        self.clock_hz = non_negative("--clock", self.clock_hz)
        self.delay = non_negative("--delay", self.delay)
        compile_exclude(self.exclude)
        if self.topics is not None:
            self.topics = [absolute_topic(t) for t in self.topics]
        self.remaps = {absolute_topic(k): absolute_topic(v) for k, v in self.remaps.items()}

    def window(self, bag_start_ns: int) -> tuple[int, Optional[int]]:
        """[first, last] recorded log times to play (last None = to the end), inclusive."""
        first = bag_start_ns + round(self.start_offset * 1e9)
        last = None if self.duration is None else first + round(self.duration * 1e9)
        return first, last
