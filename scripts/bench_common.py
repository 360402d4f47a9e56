"""Shared helpers of the benchmark scripts: statistics, child processes, machine info, Markdown.

Free of ROS imports, so a parent process that only orchestrates children stays light.
Child processes are isolated from each other and from the rest of the machine by a random
``ROS_DOMAIN_ID`` in ``DOMAIN_ID_MIN..DOMAIN_ID_MAX`` and localhost-only discovery.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import random
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any, Optional

import numpy as np

JsonDict = dict[str, Any]

DOMAIN_ID_MIN = 100
DOMAIN_ID_MAX = 200
DISCOVERY_RANGE = "LOCALHOST"

MS_PER_S = 1000.0
NS_PER_S = 1_000_000_000
PERCENT = 100.0
P50 = 50.0
P99 = 99.0

MISSED_PERIOD_FACTOR = 1.5
"""A gap between two wake-ups longer than this many periods counts as missed periods."""
EARLY_TOLERANCE_FRACTION = 0.05
"""A wake-up this early (fraction of a period) still serves its tick."""

CHILD_POLL_S = 0.05
STOP_GRACE_S = 3.0
STDERR_TAIL_CHARS = 2000


# --- statistics ---------------------------------------------------------------------------------
def summarize(samples_s: Sequence[float]) -> JsonDict:
    """Count, p50, p99, mean, min and max of durations given in seconds, in milliseconds."""
    if not samples_s:
        return {"n": 0, "p50_ms": None, "p99_ms": None, "mean_ms": None, "min_ms": None,
                "max_ms": None}
    arr = np.asarray(samples_s, dtype=float) * MS_PER_S
    return {
        "n": int(arr.size),
        "p50_ms": float(np.percentile(arr, P50)),
        "p99_ms": float(np.percentile(arr, P99)),
        "mean_ms": float(arr.mean()),
        "min_ms": float(arr.min()),
        "max_ms": float(arr.max()),
    }


TREND_FRACTION = 0.1
"""Share of the samples at each end whose medians :func:`trend` compares."""


def trend(samples_s: Sequence[float]) -> JsonDict:
    """Median of the first and of the last ``TREND_FRACTION`` of the samples [ms], to show a
    drift over the run (e.g. a cost growing with the number of requests served)."""
    k = max(1, int(len(samples_s) * TREND_FRACTION))
    if len(samples_s) < 2 * k:
        return {"first_p50_ms": None, "last_p50_ms": None}
    return {
        "first_p50_ms": float(np.median(samples_s[:k])) * MS_PER_S,
        "last_p50_ms": float(np.median(samples_s[-k:])) * MS_PER_S,
    }


def ratio(numerator: Optional[float], denominator: Optional[float]) -> Optional[float]:
    """``numerator / denominator``, None when either is missing or the denominator is 0."""
    if numerator is None or denominator is None or denominator <= 0.0:
        return None
    return numerator / denominator


def lateness_stats(
    times: Sequence[float], t0: float, period: float, window_start: float, window_end: float
) -> JsonDict:
    """Wake-up lateness of a periodic callback against the ideal schedule ``t0 + k*period``.

    Each wake-up is compared with the due time of the oldest tick it has not served yet, so a
    late wake-up does not make every later one look late; missed periods are gaps between
    consecutive wake-ups longer than ``MISSED_PERIOD_FACTOR`` periods (each counts the periods
    it skipped). Only wake-ups inside ``[window_start, window_end]`` are reported.
    """
    due = t0 + period
    late: list[float] = []
    in_window: list[float] = []
    for t in times:
        if window_start <= t <= window_end:
            late.append(t - due)
            in_window.append(t)
        served = math.floor((t - t0) / period + EARLY_TOLERANCE_FRACTION)
        due = t0 + (served + 1.0) * period
    res: JsonDict = {
        "rate_hz": 1.0 / period,
        "fired": len(in_window),
        "expected": (window_end - window_start) / period,
    }
    if late:
        arr = np.asarray(late) * MS_PER_S
        gaps = np.diff(np.asarray(in_window)) / period
        skipped = gaps[gaps > MISSED_PERIOD_FACTOR]
        res.update(
            p50_ms=float(np.percentile(arr, P50)),
            p99_ms=float(np.percentile(arr, P99)),
            max_ms=float(arr.max()),
            missed_periods=int(np.sum(np.rint(skipped) - 1.0)),
        )
    else:
        res.update(p50_ms=None, p99_ms=None, max_ms=None, missed_periods=None)
    return res


# --- child processes ----------------------------------------------------------------------------
def isolated_env(extra: Optional[Mapping[str, str]] = None) -> dict[str, str]:
    """A copy of the environment with a random domain id and localhost-only discovery."""
    env = os.environ.copy()
    env["ROS_DOMAIN_ID"] = str(random.randint(DOMAIN_ID_MIN, DOMAIN_ID_MAX))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = DISCOVERY_RANGE
    env.pop("ROS_STATIC_PEERS", None)
    if extra:
        env.update(extra)
    return env


def start_child(cmd: Sequence[str], env: Mapping[str, str], stderr_path: Path) -> subprocess.Popen:
    """Start ``cmd`` in its own session (so its whole group can be killed), stderr to a file."""
    with stderr_path.open("wb") as err:
        return subprocess.Popen(
            list(cmd), env=dict(env), stdout=subprocess.DEVNULL, stderr=err,
            start_new_session=True,
        )


def kill_child(proc: subprocess.Popen) -> None:
    """SIGKILL the child's process group and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def wait_child(proc: subprocess.Popen, timeout_s: float) -> bool:
    """Wait for the child to exit; on timeout kill it. Returns False when it had to be killed."""
    deadline = time.monotonic() + timeout_s
    while proc.poll() is None:
        if time.monotonic() > deadline:
            kill_child(proc)
            return False
        time.sleep(CHILD_POLL_S)
    return True


def stop_child(proc: subprocess.Popen, grace_s: float = STOP_GRACE_S) -> bool:
    """SIGTERM the child, then SIGKILL after ``grace_s``. Returns False when it was killed."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            proc.send_signal(signal.SIGTERM)
    return wait_child(proc, grace_s)


def read_json(path: Path) -> JsonDict:
    """The JSON object in ``path``, or an empty dict when it is missing or unreadable."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def write_json_atomic(path: Path, data: JsonDict) -> None:
    """Write ``data`` so that a reader never sees a half-written file."""
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)


def tail(path: Path, chars: int = STDERR_TAIL_CHARS) -> str:
    """The last ``chars`` characters of a text file (empty when missing)."""
    try:
        return path.read_text(errors="replace")[-chars:]
    except OSError:
        return ""


# --- machine ------------------------------------------------------------------------------------
def machine_info() -> JsonDict:
    """Platform, CPU, Python and rclpy versions, and the current load average."""
    cpu_model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    rclpy_version = "unknown"
    for dist in ("ros-jazzy-rclpy", "ros-rclpy", "rclpy"):
        try:
            rclpy_version = f"{metadata.version(dist)} ({dist})"
            break
        except metadata.PackageNotFoundError:
            continue
    return {
        "platform": platform.platform(),
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "rclpy": rclpy_version,
        "rmw": os.environ.get("RMW_IMPLEMENTATION", "default (rmw_fastrtps_cpp)"),
        "loadavg_at_start": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }


# --- Markdown -----------------------------------------------------------------------------------
def fmt(value: Any, spec: str = ".2f") -> str:
    """A table cell: ``-`` for None, floats with ``spec``."""
    if value is None:
        return "-"
    if isinstance(value, float):
        return format(value, spec)
    return str(value)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)
