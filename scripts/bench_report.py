#!/usr/bin/env python3
"""Regenerate BENCHMARKS.md: run the benchmark scripts as child processes, keep their JSON,
render the tables.

Steps (one after the other, so that they do not load the machine for each other):

1. ``bench_executors.py``: throughput, timer jitter and idle CPU of the rclpy executors
   (JSON ``executors.json``);
2. ``bench_framework.py``: the framework against raw rclpy, both executors
   (``framework.json``);
3. ``bench_models.py``: range models, US_VIR, the simulator, ir-sim (``models.json``,
   ``models.md``);
4. the official jitter run: ``bench_framework.py --executors single --only jitter`` for
   ``--jitter-seconds`` 600 (``jitter_10min.json``) and, *at the same time*, the machine's
   noise floor, ``bench_executors.py --only jitter --jitter-drivers control.sleep`` for as long
   (``jitter_noise_10min.json``): a plain ``time.sleep`` loop without ROS, which shows how much
   of the tail the machine adds by itself during the same ten minutes;
5. the modules' cycle benchmarks, one after the other: ``bench_avoid.py`` (``avoid.json``),
   ``bench_pilo.py`` (``pilo.json``), ``bench_sbc.py`` (``sbc.json``), ``bench_replay.py``
   (``replay.json``), ``bench_band.py`` (``band.json``; recorded as not run while the script
   does not exist). Scripts without a ``--json`` option have their stdout kept instead;
6. ``bench_recorder.py`` (``recorder.json``): the recorder's throughput against the raw
   ``mcap`` writer (in isolation and end to end over DDS), and drops at 1× and 5× the full
   suite's traffic, the 5× run lasting 10 minutes;
7. ``bench_latency.py`` (``latency.json``): /scan to cmd_vel through Laser, Avoid and Loco
   in separate processes, with the raw rclpy relay floor in the same run;
8. ``bench_mission.py`` (``mission.json``): the default mission in fast mode in one process
   (real-time factor) and with each node in its own process (CPU per module).

``--only avoid,pilo,sbc,replay,band`` (``make bench-modules``) runs only the steps named (any
of executors, framework, models, jitter, avoid, pilo, sbc, replay, band, recorder, latency,
mission)
and keeps the other JSON and the header of the last full run; the refresh is recorded in
``report_meta.json``.

The JSON files go to ``--json-dir`` (``benchmarks/`` by default) with ``report_meta.json``
(machine, commit, load average, runtimes), so that ``--render-only`` re-derives the report
without measuring again.

Usage::

    scripts/run.sh python scripts/bench_report.py            # full, about 40 min
    scripts/run.sh python scripts/bench_report.py --quick --output /tmp/BENCHMARKS.quick.md
    scripts/run.sh python scripts/bench_report.py --render-only   # from benchmarks/*.json
    scripts/run.sh python scripts/bench_report.py --only avoid,pilo,sbc,replay,band
    scripts/run.sh python scripts/bench_report.py --only recorder   # about 15 min
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from bench_common import JsonDict, fmt, machine_info, markdown_table, ratio, read_json
from bench_recorder import TARGET_RATIO as RECORDER_TARGET_RATIO
from bench_recorder import render_markdown as recorder_tables

REPO = Path(__file__).resolve().parent.parent
SCRIPTS = REPO / "scripts"
BENCH_EXECUTORS = SCRIPTS / "bench_executors.py"
BENCH_FRAMEWORK = SCRIPTS / "bench_framework.py"
BENCH_MODELS = SCRIPTS / "bench_models.py"
BENCH_AVOID = SCRIPTS / "bench_avoid.py"
BENCH_PILO = SCRIPTS / "bench_pilo.py"
BENCH_SBC = SCRIPTS / "bench_sbc.py"
BENCH_REPLAY = SCRIPTS / "bench_replay.py"
BENCH_BAND = SCRIPTS / "bench_band.py"
BENCH_RECORDER = SCRIPTS / "bench_recorder.py"
BENCH_LATENCY = SCRIPTS / "bench_latency.py"
BENCH_MISSION = SCRIPTS / "bench_mission.py"
MODELS_JSON = "models.json"
MODELS_MD = "models.md"
DEFAULT_OUTPUT = REPO / "BENCHMARKS.md"
DEFAULT_JSON_DIR = REPO / "benchmarks"
QUICK_JSON_DIR_NAME = "benchmarks.quick"  # next to --output in quick mode

EXECUTORS_JSON = "executors.json"
FRAMEWORK_JSON = "framework.json"
LONG_JITTER_JSON = "jitter_10min.json"
NOISE_JSON = "jitter_noise_10min.json"
META_JSON = "report_meta.json"
AVOID_JSON = "avoid.json"
PILO_JSON = "pilo.json"
SBC_JSON = "sbc.json"
REPLAY_JSON = "replay.json"
BAND_JSON = "band.json"
RECORDER_JSON = "recorder.json"
LATENCY_JSON = "latency.json"
MISSION_JSON = "mission.json"

GROUPS = ("executors", "framework", "models", "jitter", "avoid", "pilo", "sbc", "replay",
          "band", "recorder", "latency", "mission")
"""Names ``--only`` accepts; ``jitter`` is the official jitter run and its noise floor, which
always run together."""
MODULE_GROUPS = ("avoid", "pilo", "sbc", "replay", "band")

LONG_JITTER_S = 600.0
QUICK_LONG_JITTER_S = 5.0
STEP_TIMEOUT_S = 1800.0  # a whole bench script; each of its cases has its own hard timeout
STEP_TIMEOUT_QUICK_S = 300.0
LONG_STEP_EXTRA_S = 120.0  # startup and shutdown around the long jitter run
LOAD_SAMPLE_S = 5.0
STOP_GRACE_S = 5.0

THROUGHPUT_TARGET_HZ = 1000.0
THROUGHPUT_LOW_PCT = 90.0  # below this share of the target a driver "cannot keep up"
FULL_CORE_PCT = 90.0
JITTER_P99_TARGET_MS = 1.0
JITTER_MISSED_TARGET = 0
FRAMEWORK_EXECUTOR = "single"
EXECUTOR_TITLES = {"single": "SingleThreadedExecutor", "events": "EventsExecutor"}
NOISE_DRIVER = "control.sleep"

MAKE_FULL = "make bench"
MAKE_QUICK = "make bench-quick"
CMD_FULL = "scripts/run.sh python scripts/bench_report.py"
CMD_QUICK = f"{CMD_FULL} --quick --output /tmp/BENCHMARKS.quick.md"
CMD_RENDER = f"{CMD_FULL} --render-only"
MAKE_MODULES = "make bench-modules"
CMD_MODULES = f"{CMD_FULL} --only {','.join(MODULE_GROUPS)}"

AVOID_TARGET_P99_MS = 0.5
AVOID_TARGET_CASES = ("rtcam_step", "rtptcam_step", "classify_plus_rtptcam_step")
NAV2_PEER_MS = 4.5  # the issue's figure for Nav2's collision monitor, one 360-point scan
AVOID_PERIOD_S = 0.05  # hilare_avoid/config/avoid.yaml: that of US (digest: 50 ms)
SBC_TARGET_P99_MS = 1.0
SBC_PERIOD_S = 0.05  # seed-architecture.md, open question 4: SBC 50 ms (proposal)
REPLAY_TARGET_MEDIAN_MS = 1.0
BAND_TARGET_P99_MS = 2.0  # band update at 50 bubbles
BAND_TARGET_BUBBLES = 50
BAND_BEZIER_TARGET_MS = 1.0  # Bezier fit + time parameterisation


# --- running the steps --------------------------------------------------------------------------
@dataclass
class Step:
    """One child process of the report and how it went."""

    name: str
    cmd: list[str]
    json_name: str
    timeout_s: float
    stdout_json: Optional[Path] = None
    """For scripts without ``--json``: their stdout (a JSON object) is kept in this file."""
    rc: Optional[int] = None
    seconds: Optional[float] = None
    note: str = ""
    load: list[float] = field(default_factory=list)
    started_at: str = ""
    commit: str = ""
    load_at_start: str = ""
    load_at_end: str = ""

    def as_json(self) -> JsonDict:
        shown = display_cmd(self.cmd) + (f" > {rel(self.stdout_json)}" if self.stdout_json
                                         else "")
        return {
            "name": self.name, "cmd": shown, "json": self.json_name,
            "rc": self.rc, "seconds": self.seconds, "note": self.note,
            "loadavg_1min": summary(self.load), "started_at": self.started_at,
            "commit": self.commit, "loadavg_at_start": self.load_at_start,
            "loadavg_at_end": self.load_at_end,
        }

    @property
    def script(self) -> Path:
        return Path(self.cmd[1])


def display_cmd(cmd: Sequence[str]) -> str:
    """The command as a reader would type it (``python`` and repo-relative paths)."""
    words = ["python" if word == sys.executable else rel(word) for word in cmd]
    return " ".join(words)


def rel(path: Any) -> str:
    """``path`` relative to the repository when it is inside it."""
    text = str(path)
    with contextlib.suppress(ValueError):
        return str(Path(text).resolve().relative_to(REPO))
    return text


def summary(values: Sequence[float]) -> JsonDict:
    if not values:
        return {"n": 0, "min": None, "mean": None, "max": None}
    return {"n": len(values), "min": min(values), "mean": sum(values) / len(values),
            "max": max(values)}


class LoadSampler:
    """Samples the 1-minute load average every ``LOAD_SAMPLE_S`` into the running steps."""

    def __init__(self) -> None:
        self._steps: list[Step] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="loadavg", daemon=True)

    def __enter__(self) -> LoadSampler:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def track(self, steps: Sequence[Step]) -> None:
        with self._lock:
            self._steps = list(steps)

    def _run(self) -> None:
        while not self._stop.wait(LOAD_SAMPLE_S):
            load = os.getloadavg()[0]
            with self._lock:
                for step in self._steps:
                    step.load.append(load)


def loadavg_text() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def now_iso() -> str:
    return dt.datetime.now(dt.UTC).astimezone().isoformat(timespec="seconds")


def run_steps(steps: Sequence[Step], sampler: LoadSampler, log_dir: Path) -> None:
    """Run ``steps`` at the same time (one step: output on our stdout; several: to log files,
    printed once they end), each with its hard timeout. A step whose script does not exist
    is recorded as not run."""
    missing = [s for s in steps if not s.script.is_file()]
    for step in missing:
        step.note = f"not run: {rel(step.script)} does not exist"
        print(f"[report] {step.name}: {step.note}", flush=True)
    steps = [s for s in steps if s not in missing]
    if not steps:
        return
    sampler.track(steps)
    logs: list[Optional[Path]] = []
    procs: list[subprocess.Popen] = []
    started = time.monotonic()
    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    for step in steps:
        print(f"[report] {step.name}: {display_cmd(step.cmd)}", flush=True)
        step.started_at, step.commit, step.load_at_start = now_iso(), commit, loadavg_text()
        log = log_dir / f"{step.name}.log" if len(steps) > 1 else None
        logs.append(log)
        err = log.open("wb") if log is not None else None
        out = captured(step).open("wb") if step.stdout_json is not None else err
        try:
            procs.append(subprocess.Popen(step.cmd, cwd=REPO, stdout=out, stderr=err,
                                          start_new_session=True))
        finally:
            for stream in {out, err}:
                if stream is not None:
                    stream.close()
    for step, proc, log in zip(steps, procs, logs, strict=True):
        remaining = step.timeout_s - (time.monotonic() - started)
        try:
            step.rc = proc.wait(timeout=max(0.0, remaining))
        except subprocess.TimeoutExpired:
            kill_group(proc)
            step.rc = proc.returncode
            step.note = f"killed after {step.timeout_s:.0f} s"
        step.seconds = round(time.monotonic() - started, 1)
        step.load_at_end = loadavg_text()
        keep_stdout_json(step)
        if log is not None:
            print(log.read_text(errors="replace"), flush=True)
        print(f"[report] {step.name}: rc={step.rc} in {step.seconds:.0f} s {step.note}",
              flush=True)
    sampler.track([])


def captured(step: Step) -> Path:
    """Where a step's stdout goes until it is known to be a JSON object."""
    assert step.stdout_json is not None
    return step.stdout_json.with_name(step.stdout_json.name + ".stdout")


def keep_stdout_json(step: Step) -> None:
    """Move a step's captured stdout to its JSON file when it parses as one JSON object (so
    a failed run leaves no JSON, and the report says *not measured*)."""
    if step.stdout_json is None:
        return
    raw = captured(step)
    data = read_json(raw)
    if data:
        os.replace(raw, step.stdout_json)
        return
    step.note = (step.note + "; " if step.note else "") + "stdout was not a JSON object"
    print(raw.read_text(errors="replace")[-2000:], flush=True)
    raw.unlink(missing_ok=True)


def kill_group(proc: subprocess.Popen) -> None:
    """SIGTERM the child's process group, SIGKILL it after a grace period."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=STOP_GRACE_S)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def plan(args: argparse.Namespace, json_dir: Path) -> list[tuple[str, list[Step]]]:
    """The report's steps by group (``--only`` names); the steps of a group run at the same
    time, the groups one after the other."""
    py = sys.executable
    quick = ["--quick"] if args.quick else []
    timeout = STEP_TIMEOUT_QUICK_S if args.quick else STEP_TIMEOUT_S
    long_s = args.long_jitter_seconds
    long_timeout = long_s + LONG_STEP_EXTRA_S
    # short sizes in quick mode; the scripts' own defaults otherwise
    avoid_size = ["--steps", "300", "--warmup", "30"] if args.quick else []
    pilo_size = ["--repeats", "20"] if args.quick else []
    sbc_size = ["--quick"] if args.quick else []
    replay_size = ["--quick", "--repeats", "1"] if args.quick else []
    groups = [
        ("executors", [Step("executors", [py, str(BENCH_EXECUTORS), *quick, "--json",
                                          str(json_dir / EXECUTORS_JSON)], EXECUTORS_JSON,
                            timeout)]),
        ("framework", [Step("framework", [py, str(BENCH_FRAMEWORK), *quick, "--json",
                                          str(json_dir / FRAMEWORK_JSON)], FRAMEWORK_JSON,
                            timeout)]),
        ("models", [Step("models", [py, str(BENCH_MODELS), *quick, "--json",
                                    str(json_dir / MODELS_JSON), "--markdown",
                                    str(json_dir / MODELS_MD)], MODELS_JSON, timeout)]),
        ("jitter", [
            Step("jitter_long", [py, str(BENCH_FRAMEWORK), "--executors", FRAMEWORK_EXECUTOR,
                                 "--only", "jitter", "--jitter-seconds", f"{long_s:g}",
                                 "--json", str(json_dir / LONG_JITTER_JSON)],
                 LONG_JITTER_JSON, long_timeout),
            Step("noise_long", [py, str(BENCH_EXECUTORS), "--only", "jitter",
                                "--jitter-drivers", NOISE_DRIVER, "--jitter-seconds",
                                f"{long_s:g}", "--json", str(json_dir / NOISE_JSON)],
                 NOISE_JSON, long_timeout),
        ]),
        # bench_avoid.py, bench_sbc.py and bench_band.py print their JSON on stdout only
        ("avoid", [Step("avoid", [py, str(BENCH_AVOID), *avoid_size], AVOID_JSON, timeout,
                        stdout_json=json_dir / AVOID_JSON)]),
        ("pilo", [Step("pilo", [py, str(BENCH_PILO), *pilo_size, "--json",
                                str(json_dir / PILO_JSON)], PILO_JSON, timeout)]),
        ("sbc", [Step("sbc", [py, str(BENCH_SBC), *sbc_size], SBC_JSON, timeout,
                      stdout_json=json_dir / SBC_JSON)]),
        ("replay", [Step("replay", [py, str(BENCH_REPLAY), *replay_size, "--json",
                                    str(json_dir / REPLAY_JSON)], REPLAY_JSON, timeout)]),
        ("band", [Step("band", [py, str(BENCH_BAND), *band_args(args.quick)], BAND_JSON,
                       timeout, stdout_json=json_dir / BAND_JSON)]),
        # about 15 minutes, 10 of them the 5x soak (--quick: 20 s)
        ("recorder", [Step("recorder", [py, str(BENCH_RECORDER), *quick, "--json",
                                        str(json_dir / RECORDER_JSON)], RECORDER_JSON,
                           timeout)]),
        # about 6 minutes: 200 events over 5 starts of Laser, Avoid and Loco (--quick: 1)
        ("latency", [Step("latency", [py, str(BENCH_LATENCY), *quick, "--json",
                                      str(json_dir / LATENCY_JSON)], LATENCY_JSON, timeout)]),
        # the default mission twice: in one process, then one process per node (~10 min)
        ("mission", [Step("mission", [py, str(BENCH_MISSION), *quick], MISSION_JSON, timeout,
                          stdout_json=json_dir / MISSION_JSON)]),
    ]
    assert tuple(name for name, _ in groups) == GROUPS
    return [(name, steps) for name, steps in groups if name in args.only]


def band_args(quick: bool) -> list[str]:
    return ["--quick"] if quick else []


# --- context of the run -------------------------------------------------------------------------
def git(*args: str) -> str:
    try:
        done = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True,
                              check=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return ""
    return done.stdout.strip()


def git_info(outputs: Sequence[Path]) -> JsonDict:
    """Commit and uncommitted changes, ignoring the files this report rewrites."""
    ignored = {rel(p).rstrip("/") for p in outputs if not Path(rel(p)).is_absolute()}
    dirty = []
    for line in git("status", "--porcelain", "--untracked-files=all").splitlines():
        path = line[3:].split(" -> ")[-1].strip('"')
        if not any(path == i or path.startswith(i + "/") for i in ignored):
            dirty.append(line)
    return {"commit": git("rev-parse", "--short", "HEAD") or "unknown", "dirty": dirty,
            "ignored": sorted(ignored)}


# --- reading the JSON ---------------------------------------------------------------------------
def exec_cases(data: JsonDict, kind: str) -> list[JsonDict]:
    """bench_executors cases of one kind."""
    return [c for c in data.get("cases", []) if c.get("kind") == kind]


def exec_case(data: JsonDict, kind: str, driver: str) -> JsonDict:
    return next((c for c in exec_cases(data, kind) if c.get("driver") == driver), {})


def fw_cases(data: JsonDict, key: str, executor: Optional[str] = None) -> list[JsonDict]:
    """bench_framework cases of one key (and executor)."""
    return [c for c in data.get("cases", [])
            if c.get("key") == key and executor in (None, c.get("executor"))]


def fw_case(data: JsonDict, key: str, executor: str) -> JsonDict:
    return next(iter(fw_cases(data, key, executor)), {})


def rate_of(rates: Sequence[JsonDict], hz: float) -> JsonDict:
    return next((r for r in rates if r.get("rate_hz") == hz), {})


def fired(rate: JsonDict) -> Optional[int]:
    """Wake-ups in the window (``fired`` in bench_framework, ``timers_fired`` in
    bench_executors)."""
    value = rate.get("fired", rate.get("timers_fired"))
    return int(value) if value is not None else None


def jitter_verdict(rate: JsonDict) -> str:
    """PASS when p99 ≤ 1 ms and no period was missed."""
    p99, missed = rate.get("p99_ms"), rate.get("missed_periods")
    if p99 is None or missed is None:
        return "MISS (no data)"
    why = []
    if p99 > JITTER_P99_TARGET_MS:
        why.append(f"p99 {p99:.2f} ms")
    if missed > JITTER_MISSED_TARGET:
        why.append(f"{missed} missed")
    return "MISS (" + ", ".join(why) + ")" if why else "PASS"


def ratio_verdict(row: JsonDict) -> str:
    """PASS when both the p50 and the p99 ratio are within the target."""
    target = row.get("target")
    if target is None:
        return "- (no target)"
    r50, r99 = row.get("ratio_p50"), row.get("ratio_p99")
    if r50 is None or r99 is None:
        return "MISS (no data)"
    over = [f"{name} {value:.2f}×" for name, value in (("p50", r50), ("p99", r99))
            if value > target]
    return "MISS (" + ", ".join(over) + ")" if over else "PASS"


def not_measured(name: str, meta: JsonDict) -> str:
    step: JsonDict = next((s for s in meta.get("steps", []) if s.get("json") == name), {})
    return (f"*Not measured: `{name}` is missing or empty (step rc={step.get('rc', '-')} "
            f"{step.get('note', '')}).*")


# --- rendering ----------------------------------------------------------------------------------
def render_header(meta: JsonDict) -> list[str]:
    info, gitinfo = meta["machine"], meta["git"]
    quick = meta.get("quick", False)
    dirty = gitinfo.get("dirty", [])
    ignored = gitinfo.get("ignored", [])
    besides = (" besides " + ", ".join(f"`{p}`" for p in ignored)) if ignored else ""
    dirty_text = (f"**dirty**: {len(dirty)} uncommitted path(s){besides}: "
                  + ", ".join(f"`{line.strip()}`" for line in dirty[:12])
                  + (" …" if len(dirty) > 12 else "")) if dirty else "clean"
    end = gitinfo.get("commit_at_end")
    moved = (f"; **HEAD moved to `{end}` during the run** (the code measured is the working "
             "tree at each step's start)" if end and end != gitinfo.get("commit") else "")
    lines = [
        "# Benchmarks" + (" (quick run: short durations, indicative only)" if quick else ""),
        "",
        "<!-- Generated by scripts/bench_report.py; do not edit by hand. -->",
        "",
        f"Regenerate with `{MAKE_FULL}` (= `{CMD_FULL}`, about 40 minutes, including the "
        "10-minute jitter run and the recorder's 10-minute soak); "
        f"`{MAKE_MODULES}` (= `{CMD_MODULES}`, a few minutes) "
        "re-measures sections 6-10 only and keeps the other sections' JSON as it is (any "
        f"subset of {', '.join(GROUPS)} can be given to `--only`); `{MAKE_QUICK}` "
        f"(= `{CMD_QUICK}`) is a short smoke run. `{CMD_RENDER}` re-derives this file from the "
        "JSON in `benchmarks/` without measuring again. The raw results of every run are in "
        f"`{meta.get('json_dir_display', 'benchmarks/')}`: `{EXECUTORS_JSON}`, "
        f"`{FRAMEWORK_JSON}`, `{MODELS_JSON}` (+ `{MODELS_MD}`), `{LONG_JITTER_JSON}`, "
        f"`{NOISE_JSON}`, `{AVOID_JSON}`, `{PILO_JSON}`, `{SBC_JSON}`, `{REPLAY_JSON}`, "
        f"`{BAND_JSON}`, `{RECORDER_JSON}`, `{META_JSON}`.",
        "",
        ("- date of the last full run (the steps below without a refresh line): "
         if meta.get("refreshes") and meta["refreshes"][0].get("date") != meta["date"]
         else "- date: ")
        + f"{meta['date']} (total runtime {fmt(meta.get('total_s'), '.0f')} s)"
        + (f"; steps {', '.join(meta['refreshes'][0]['only'])} only" if
           meta.get("refreshes") and meta["refreshes"][0].get("date") == meta["date"] else ""),
        f"- machine: {info.get('platform')}; CPU {info.get('cpu_model')}, "
        f"{info.get('cpu_count')} cores; Python {info.get('python')}; rclpy {info.get('rclpy')}; "
        f"RMW {info.get('rmw')}",
        f"- git: commit `{gitinfo.get('commit')}` at start, tree {dirty_text}" + moved,
        f"- load average (1, 5, 15 min) at start: {info.get('loadavg_at_start')}; at end: "
        f"{meta.get('loadavg_at_end', '-')}",
        "- the machine is a **shared 2-core VM**: other work runs on it at the same time, so "
        "the tails (p99, max) include other processes' scheduling; the noise floor in "
        "section 3 shows how much.",
    ]
    if meta.get("note"):
        lines.append(f"- note on this run: {meta['note']}")
    for refresh in meta.get("refreshes", []):
        if refresh.get("date") != meta["date"]:
            lines.append(refresh_line(refresh))
    lines += ["", "Steps (child processes, one group after the other; 1-min load average at "
              f"the step's start, sampled every {LOAD_SAMPLE_S:.0f} s while it ran, and at its "
              "end):", ""]
    lines.append(markdown_table(
        ["step", "command", "started", "commit", "rc", "s", "load start", "load min/mean/max",
         "load end"],
        [[s["name"], f"`{s['cmd']}`", (s.get("started_at") or "-")[:16],
          f"`{s['commit']}`" if s.get("commit") else "-", fmt(s.get("rc")),
          fmt(s.get("seconds"), ".0f"), first_load(s.get("loadavg_at_start")),
          "/".join(fmt(s["loadavg_1min"].get(k)) for k in ("min", "mean", "max"))
          + (f" ({s['note']})" if s.get("note") else ""), first_load(s.get("loadavg_at_end"))]
         for s in meta.get("steps", [])],
    ))
    return lines


def first_load(text: Optional[str]) -> str:
    """The 1-minute figure of a ``"1 5 15"`` load-average string."""
    return text.split()[0] if text else "-"


def refresh_line(refresh: JsonDict) -> str:
    """A header line for a later ``--only`` run."""
    gitinfo = refresh.get("git", {})
    dirty = gitinfo.get("dirty", [])
    end = gitinfo.get("commit_at_end")
    return (
        f"- refreshed by `--only {','.join(refresh.get('only', []))}` on {refresh.get('date')} "
        f"(runtime {fmt(refresh.get('total_s'), '.0f')} s) at commit `{gitinfo.get('commit')}`"
        + (f" (HEAD `{end}` at its end)" if end and end != gitinfo.get("commit") else "")
        + (f", tree **dirty** ({len(dirty)} uncommitted paths besides this report's files)"
           if dirty else ", tree clean")
        + f"; load average at start {refresh.get('machine', {}).get('loadavg_at_start')}, at "
        f"end {refresh.get('loadavg_at_end', '-')}"
        + (f"; note: {refresh['note']}" if refresh.get("note") else "")
    )


def render_executors(ex: JsonDict, fw: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 1. Executor choice (rclpy 7.1.6 wheels)", ""]
    if not ex.get("cases"):
        return [*lines, not_measured(EXECUTORS_JSON, meta)]
    cfg = ex.get("config", {})
    lines += [
        "`scripts/bench_executors.py`, raw rclpy: each executor and way of spinning it "
        "(*driver*) in its own child process. Throughput: a timer publishing "
        f"`std_msgs/UInt64` at {fmt(cfg.get('throughput_rate_hz'), '.0f')} msg/s to a "
        f"subscription of the same node (reliable, depth {cfg.get('qos_depth')}), "
        f"{fmt(cfg.get('throughput_s'), '.0f')} s after a {cfg.get('warmup_s')} s warm-up. "
        f"Jitter: a 20 Hz and a 50 Hz steady-clock timer, {fmt(cfg.get('jitter_s'), '.0f')} s "
        "(drivers known to fire no timers: a 3 s probe). Idle: one "
        f"{fmt(cfg.get('idle_timer_hz'), '.0f')} Hz no-op timer, "
        f"{fmt(cfg.get('idle_s'), '.0f')} s, process CPU / wall.",
        "",
        "### Throughput at 1000 msg/s",
        "",
        markdown_table(
            ["driver", "executor", "spin", "sent/s", "received/s", "% of 1000 msg/s", "CPU %",
             "status"],
            [[c["driver"], c.get("executor", "-"), c.get("spin_mode", "-"),
              fmt(c["result"].get("sent_per_s"), ".0f"),
              fmt(c["result"].get("received_per_s"), ".0f"),
              fmt(c["result"].get("delivered_pct_of_target"), ".1f"),
              fmt(c["result"].get("cpu_pct"), ".0f"), c.get("status", "-")]
             for c in exec_cases(ex, "throughput")],
        ),
        "",
        "### Timer jitter per executor (lateness vs the ideal schedule, ms)",
        "",
        "Missed = gaps between consecutive callbacks longer than 1.5 periods (bench_executors "
        "counts gaps; bench_framework below counts the periods skipped).",
        "",
    ]
    rows = []
    for c in exec_cases(ex, "jitter"):
        for rate in c["result"].get("rates", []) or [{}]:
            rows.append([
                c["driver"], fmt(rate.get("rate_hz"), ".0f"), fmt(c.get("duration_s"), ".0f"),
                f"{fmt(fired(rate))}/{fmt(rate.get('expected'), '.0f')}",
                fmt(rate.get("p50_ms"), ".2f"), fmt(rate.get("p99_ms"), ".2f"),
                fmt(rate.get("max_ms"), ".2f"), fmt(rate.get("missed_periods")),
                c.get("status", "-"),
            ])
    lines += [markdown_table(["driver", "Hz", "s", "fired/expected", "p50", "p99", "max",
                              "missed", "status"], rows)]
    lines += ["", "### Idle CPU per executor (one 20 Hz no-op timer)", ""]
    lines.append(markdown_table(
        ["driver", "wake-ups/expected", "CPU %", "status"],
        [[c["driver"], f"{fmt(fired(c['result']))}/{fmt(c['result'].get('expected'), '.0f')}",
          fmt(c["result"].get("cpu_pct"), ".2f"), c.get("status", "-")]
         for c in exec_cases(ex, "idle")],
    ))
    busy = exec_server_cpu(fw)
    if busy:
        lines += ["", "### A module with a running activity (bench_framework, execution "
                  "requests back to back)", "",
                  "CPU of the server processes while a client sends execution requests one "
                  "after the other (each activity ends at its first codel step), % of one core:",
                  ""]
        lines.append(markdown_table(
            ["case", "executor", "module process CPU %", "raw ActionServer process CPU %"],
            [[b["key"], b["executor"], fmt(b["fw"], ".0f"), fmt(b["raw"], ".0f")]
             for b in busy],
        ))
    lines += ["", "**Conclusion.** " + executor_conclusion(ex, fw)]
    return lines


def exec_server_cpu(fw: JsonDict) -> list[JsonDict]:
    rows = []
    for key in ("exec_50ms", "exec_1ms"):
        for case in fw_cases(fw, key):
            res = case.get("results", {})
            rows.append({"key": key, "executor": case.get("executor"),
                         "fw": res.get("server_fw", {}).get("cpu_pct"),
                         "raw": res.get("server_raw", {}).get("cpu_pct")})
    return rows


def executor_conclusion(ex: JsonDict, fw: JsonDict) -> str:
    def tp(driver: str) -> JsonDict:
        return exec_case(ex, "throughput", driver).get("result", {})

    def jit(driver: str, hz: float) -> JsonDict:
        return rate_of(exec_case(ex, "jitter", driver).get("result", {}).get("rates", []), hz)

    parts = []
    multi, single_spin = tp("multi.spin"), tp("single.spin")
    multi_pct = multi.get("delivered_pct_of_target")
    low = multi_pct is not None and multi_pct < THROUGHPUT_LOW_PCT
    parts.append(
        f"`MultiThreadedExecutor.spin()` delivers {fmt(multi.get('received_per_s'), '.0f')} of "
        f"{THROUGHPUT_TARGET_HZ:.0f} msg/s ({fmt(multi_pct, '.1f')} %) at "
        f"{fmt(multi.get('cpu_pct'), '.0f')} % CPU, `SingleThreadedExecutor.spin()` "
        f"{fmt(single_spin.get('received_per_s'), '.0f')} msg/s at "
        f"{fmt(single_spin.get('cpu_pct'), '.0f')} % CPU"
        + (": the MultiThreadedExecutor's 1 kHz timer fires below the rate asked (the "
           "framework's runtime cites rclpy "
           "issue #1452 and 60-190 msg/s)." if low
           else ".")
    )
    single, events = tp("single.spin_once"), tp("events.spin_once")
    s_cpu, e_cpu = single.get("cpu_pct"), events.get("cpu_pct")
    cheaper = s_cpu is not None and e_cpu is not None and e_cpu < s_cpu
    parts.append(
        f"`SingleThreadedExecutor` (spin_once loop) delivers "
        f"{fmt(single.get('received_per_s'), '.0f')} msg/s at {fmt(s_cpu, '.0f')} % CPU, "
        f"`EventsExecutor` (spin_once loop) {fmt(events.get('received_per_s'), '.0f')} msg/s at "
        f"{fmt(e_cpu, '.0f')} % CPU" + (" (cheaper per message)." if cheaper else ".")
    )
    spin_cases = [exec_case(ex, kind, "events.spin") for kind in ("throughput", "jitter", "idle")]
    spin_cases = [c for c in spin_cases if c]
    if spin_cases:
        fires = sum(fired(c.get("result", {})) or 0 for c in spin_cases)
        hung = sum("hung" in c.get("status", "") for c in spin_cases)
        idle_cpu = exec_case(ex, "idle", "events.spin").get("result", {}).get("cpu_pct")
        parts.append(
            f"`EventsExecutor.spin()` fired {fires} timer callbacks in {len(spin_cases)} cases and "
            f"{'hung (ignored `shutdown()`, killed)' if hung else 'returned'} in {hung} of "
            f"them, at {fmt(idle_cpu, '.0f')} % CPU with nothing to do."
        )
    s50, e50 = jit("single.spin_once", 50.0), jit("events.spin_once", 50.0)
    parts.append(
        f"At 50 Hz the timer p99 lateness is {fmt(s50.get('p99_ms'), '.2f')} ms "
        f"({fmt(s50.get('missed_periods'))} missed) with `SingleThreadedExecutor.spin_once` and "
        f"{fmt(e50.get('p99_ms'), '.2f')} ms ({fmt(e50.get('missed_periods'))} missed) with "
        "`EventsExecutor.spin_once`."
    )
    busy = {b["executor"]: b for b in exec_server_cpu(fw) if b["key"] == "exec_50ms"}
    if busy:
        ev_cpu = busy.get("events", {}).get("fw")
        full = ev_cpu is not None and ev_cpu >= FULL_CORE_PCT
        parts.append(
            "With the EventsExecutor a module with a running activity re-runs the pending "
            "coroutine without pause (`hilare.genom.runtime`): serving 50 ms-task execution "
            "requests back to back (an activity pending most of the time), the module "
            f"process uses {fmt(ev_cpu, '.0f')} % of a core"
            + (" (a full core)" if full else " (100 % = a full core)")
            + f", against {fmt(busy.get('single', {}).get('fw'), '.0f')} % with the "
            "SingleThreadedExecutor (raw ActionServer: "
            f"{fmt(busy.get('events', {}).get('raw'), '.0f')} % / "
            f"{fmt(busy.get('single', {}).get('raw'), '.0f')} %)."
        )
    parts.append(
        "The framework therefore uses the **SingleThreadedExecutor**, driven by `spin_once` "
        "(`hilare.genom.runtime.make_executor`): codels never block, so one thread suffices "
        "and the MultiThreadedExecutor's timer shortfall buys nothing; unlike the "
        "EventsExecutor, it can be stopped, fires timers whatever the way it is spun, and does "
        "not busy-loop on a pending coroutine, at the price of more CPU per message. Their "
        "timer tails above are of the same order as the noise floor (section 3) on this "
        "machine. `HILARE_EXECUTOR=events` selects the EventsExecutor for comparison only."
    )
    return " ".join(parts)


def render_overhead(fw: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 2. Framework overhead vs raw rclpy", ""]
    rows = fw.get("comparisons", [])
    if not rows:
        return [*lines, not_measured(FRAMEWORK_JSON, meta)]
    cfg = fw.get("config", {})
    lines += [
        "`scripts/bench_framework.py`: the framework and raw rclpy doing the same job, measured "
        "interleaved request by request in the same processes (so both see the same load), "
        f"across a process boundary; {cfg.get('samples')} samples per variant after "
        f"{cfg.get('warmup')} warm-up ones (the 50 ms-task case: at most 300). Times in ms; "
        "ratio = framework / raw; PASS when both the p50 and the p99 ratio are within the "
        "target. Control request: `ModuleClient.call` vs `call_async`; poster: "
        "`PosterWriter.write` → `PosterReader.on_update` vs publish → subscription callback; "
        "execution request: `ModuleClient.send` → final result vs a raw `ActionServer` "
        "(the framework steps codels only when the task wakes up, hence the *minus tick "
        "wait* rows, which subtract the wait for that wake-up measured by the module).",
    ]
    verdicts: dict[str, list[str]] = {}
    for ex in (FRAMEWORK_EXECUTOR, "events"):
        ex_rows = [r for r in rows if r.get("executor") == ex]
        if not ex_rows:
            continue
        title = EXECUTOR_TITLES.get(ex, ex)
        title += " (the one the framework uses)" if ex == FRAMEWORK_EXECUTOR else \
            " (for comparison)"
        table_rows = []
        for r in ex_rows:
            verdict = ratio_verdict(r)
            if r.get("target") is not None:
                verdicts.setdefault(ex, []).append(f"{r['label']}: {verdict}")
            fwd, raw = r.get("framework", {}), r.get("raw", {})
            table_rows.append([
                r["label"], fmt(fwd.get("p50_ms"), ".3f"), fmt(fwd.get("p99_ms"), ".3f"),
                fmt(raw.get("p50_ms"), ".3f"), fmt(raw.get("p99_ms"), ".3f"),
                fmt(r.get("ratio_p50")), fmt(r.get("ratio_p99")),
                f"≤ {r['target']:g}×" if r.get("target") is not None else "-", verdict,
                f"{fmt(fwd.get('n'))}/{fmt(raw.get('n'))}", r.get("status", "-"),
            ])
        lines += ["", f"### {title}", "", markdown_table(
            ["measurement", "fw p50", "fw p99", "raw p50", "raw p99", "ratio p50", "ratio p99",
             "target", "PASS/MISS", "n fw/raw", "status"], table_rows)]
    notes = []
    for key in ("exec_1ms", "exec_50ms"):
        for case in fw_cases(fw, key):
            client = case.get("results", {}).get("client", {})
            wait = client.get("framework", {}).get("tick_wait", {})
            fw_rtt = client.get("framework", {}).get("rtt", {})
            raw_rtt = client.get("raw", {}).get("rtt", {})
            notes.append([
                key, case.get("executor", "-"),
                f"{fmt(wait.get('p50_ms'))} / {fmt(wait.get('p99_ms'))}",
                f"{fmt(fw_rtt.get('first_p50_ms'))} → {fmt(fw_rtt.get('last_p50_ms'))}",
                f"{fmt(raw_rtt.get('first_p50_ms'))} → {fmt(raw_rtt.get('last_p50_ms'))}",
            ])
    if notes:
        lines += ["", "Execution requests: the wait for the task wake-up (acceptance → first "
                  "codel step), and the drift of the round-trip p50 between the first and the "
                  "last 10 % of the requests (ms):", "",
                  markdown_table(["case", "executor", "tick wait p50 / p99", "fw rtt p50 "
                                  "first → last 10 %", "raw rtt p50 first → last 10 %"],
                                 notes)]
    single = verdicts.get(FRAMEWORK_EXECUTOR, [])
    if single:
        misses = [v for v in single if "MISS" in v]
        lines += ["", f"**Summary (SingleThreadedExecutor).** {len(single) - len(misses)} of "
                  f"{len(single)} targeted rows PASS"
                  + (": " + "; ".join(misses) + "." if misses else ".")
                  + " The targets are ≤ 1.5× (control request), ≤ 1.5× (poster), ≤ 2× "
                  "(execution request)."]
    return lines


def jitter_rows(label: str, executor: str, seconds: Any, data: JsonDict, status: str,
                target: bool) -> list[list[str]]:
    rows = []
    for rate in data.get("rates", []) or [{}]:
        rows.append([
            label, executor, fmt(rate.get("rate_hz"), ".0f"), fmt(seconds, ".0f"),
            f"{fmt(fired(rate))}/{fmt(rate.get('expected'), '.0f')}",
            fmt(rate.get("p50_ms"), ".3f"), fmt(rate.get("p99_ms"), ".3f"),
            fmt(rate.get("max_ms"), ".3f"), fmt(rate.get("missed_periods")),
            fmt(rate.get("task_timing_missed")), fmt(data.get("cpu_pct")),
            jitter_verdict(rate) if target else "(reference)", status,
        ])
    return rows


JITTER_HEADERS = ["process", "executor", "Hz", "s", "fired/expected", "p50", "p99", "max",
                  "missed", "TaskTiming missed", "CPU %", "p99 ≤ 1 ms, 0 missed", "status"]


def framework_jitter_rows(fw: JsonDict) -> list[list[str]]:
    rows = []
    for case in fw_cases(fw, "jitter"):
        for variant, label in (("framework", "framework module"), ("raw", "raw node")):
            rows += jitter_rows(label, case.get("executor", "-"), case.get("duration_s"),
                                case.get("results", {}).get(variant, {}),
                                case.get("status", "-"), variant == "framework")
    return rows


def noise_rows(ex: JsonDict, label: str) -> list[list[str]]:
    case = exec_case(ex, "jitter", NOISE_DRIVER)
    if not case:
        return []
    return jitter_rows(label, "none", case.get("duration_s"), case.get("result", {}),
                       case.get("status", "-"), False)


def render_jitter(fw: JsonDict, long_fw: JsonDict, noise: JsonDict, ex: JsonDict,
                  meta: JsonDict) -> list[str]:
    lines = [
        "", "## 3. Execution-task timer jitter", "",
        "Wake-up lateness of a 20 Hz and a 50 Hz execution task (a `GenomModule` whose "
        "permanent codels record their wake-up time) and of a raw node with the same two "
        "timers, in two processes running side by side, against the ideal schedule "
        "`t0 + k·period` (ms). Missed = periods skipped (gaps > 1.5 periods, each counting the "
        "periods it skipped), *TaskTiming missed* = the module's own count. Targets for the "
        "framework module: p99 ≤ 1 ms and no missed period. The machine's noise floor is "
        "`bench_executors.py`'s `control.sleep` driver: a `time.sleep()` loop serving the same "
        "two rates without ROS (its missed column counts gaps).",
    ]
    long_case = fw_case(long_fw, "jitter", FRAMEWORK_EXECUTOR)
    long_s = long_case.get("duration_s")
    lines += ["", f"### Official run: {fmt(long_s, '.0f')} s, SingleThreadedExecutor, noise "
              "floor measured at the same time", ""]
    if long_case:
        rows = []
        for variant, label in (("framework", "framework module"), ("raw", "raw node")):
            rows += jitter_rows(label, FRAMEWORK_EXECUTOR, long_s,
                                long_case.get("results", {}).get(variant, {}),
                                long_case.get("status", "-"), variant == "framework")
        rows += noise_rows(noise, "noise floor (time.sleep, same minutes)")
        lines.append(markdown_table(JITTER_HEADERS, rows))
        lines += ["", "**Conclusion.** " + jitter_conclusion(long_case, noise)]
    else:
        lines.append(not_measured(LONG_JITTER_JSON, meta))
    lines += ["", "### Short runs, both executors", ""]
    short = framework_jitter_rows(fw)
    if short:
        short += noise_rows(ex, "noise floor (time.sleep, section 1's run)")
        lines.append(markdown_table(JITTER_HEADERS, short))
    else:
        lines.append(not_measured(FRAMEWORK_JSON, meta))
    return lines


def jitter_conclusion(long_case: JsonDict, noise: JsonDict) -> str:
    res = long_case.get("results", {})
    noise_rates = exec_case(noise, "jitter", NOISE_DRIVER).get("result", {}).get("rates", [])
    parts = []
    for hz in (20.0, 50.0):
        fwr = rate_of(res.get("framework", {}).get("rates", []), hz)
        raw = rate_of(res.get("raw", {}).get("rates", []), hz)
        nse = rate_of(noise_rates, hz)
        parts.append(
            f"At {hz:.0f} Hz the framework task's p99 is {fmt(fwr.get('p99_ms'), '.3f')} ms "
            f"(max {fmt(fwr.get('max_ms'), '.1f')} ms, {fmt(fwr.get('missed_periods'))} missed "
            f"periods): **{jitter_verdict(fwr)}**; the raw node's p99 is "
            f"{fmt(raw.get('p99_ms'), '.3f')} ms ({fmt(raw.get('missed_periods'))} missed) and "
            f"the noise floor's {fmt(nse.get('p99_ms'), '.3f')} ms (max "
            f"{fmt(nse.get('max_ms'), '.1f')} ms, {fmt(nse.get('missed_periods'))} gaps)."
        )
        p99_ratio = ratio(fwr.get("p99_ms"), raw.get("p99_ms"))
        parts[-1] += f" Framework/raw p99 ratio: {fmt(p99_ratio)}."
    parts.append(
        "A tail shared by the framework module, the raw node and the noise floor, measured in "
        "the same minutes, comes from the machine (and rclpy), not from the framework."
    )
    return " ".join(parts)


def render_idle(fw: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 4. Idle CPU of a module", ""]
    cases = fw_cases(fw, "idle")
    if not cases:
        return [*lines, not_measured(FRAMEWORK_JSON, meta)]
    labels = {"raw": "raw node, one 20 Hz no-op timer",
              "framework": "GenomModule, one 20 Hz task, no activity",
              "counter": "counter module, idle"}
    rows = []
    by: dict[tuple[str, str], Any] = {}
    for case in cases:
        proc = (case.get("processes") or [{}])[0]
        variant = proc.get("variant", "-")
        data = case.get("results", {}).get(proc.get("name", variant), {})
        by[(variant, case.get("executor", "-"))] = data.get("cpu_pct")
        rows.append([labels.get(variant, variant), case.get("executor", "-"),
                     fmt(case.get("duration_s"), ".0f"),
                     f"{fmt(fired(data))}/{fmt(data.get('expected'), '.0f')}",
                     fmt(data.get("cpu_pct")), case.get("status", "-")])
    lines += ["Process CPU time / wall time, % of one core, after a warm-up "
              "(`bench_framework.py`, spin_once loops).", "",
              markdown_table(["node", "executor", "s", "wake-ups/expected", "CPU %", "status"],
                             rows),
              "",
              f"With the SingleThreadedExecutor an idle module costs "
              f"{fmt(by.get(('framework', FRAMEWORK_EXECUTOR)))} % of a core "
              f"(counter module {fmt(by.get(('counter', FRAMEWORK_EXECUTOR)))} %), against "
              f"{fmt(by.get(('raw', FRAMEWORK_EXECUTOR)))} % for a raw node with the same "
              "timer. No target is set for idle CPU; section 1 shows the executors' own idle "
              "cost."]
    return lines


# --- sections 6-10: the modules' cycle benchmarks and replay ---------------------------------
def step_of(meta: JsonDict, json_name: str) -> JsonDict:
    return next((s for s in meta.get("steps", []) if s.get("json") == json_name), {})


def section_context(data: JsonDict, meta: JsonDict, json_name: str) -> list[str]:
    """The command that produced ``json_name``, the machine and the load while it ran."""
    step = step_of(meta, json_name)
    info = {**meta.get("machine", {}), **data.get("machine", {})}
    load = step.get("loadavg_1min", {})
    return [
        f"Command: `{step.get('cmd', '-')}` (rc {fmt(step.get('rc'))}, "
        f"{fmt(step.get('seconds'), '.0f')} s).",
        "",
        f"Machine: {info.get('platform')}, {info.get('cpu_model')} x {info.get('cpu_count')}, "
        f"Python {info.get('python')}; started {step.get('started_at', '-')} at commit "
        f"`{step.get('commit', '-')}`; load average (1, 5, 15 min) at start "
        f"{step.get('loadavg_at_start') or info.get('loadavg_at_start')}, 1-min "
        f"min/mean/max while it ran {'/'.join(fmt(load.get(k)) for k in ('min', 'mean', 'max'))}"
        f" ({fmt(load.get('n'))} samples), at end {step.get('loadavg_at_end', '-')}.",
    ]


def p99_verdict(p99: Optional[float], target: Optional[float]) -> str:
    if target is None:
        return "-"
    if p99 is None:
        return "MISS (no data)"
    return "PASS" if p99 <= target else f"MISS (p99 {p99:.3f} ms)"


def share_of(value_ms: Optional[float], period_s: float) -> str:
    """``value_ms`` as a percentage of a period."""
    r = ratio(value_ms, period_s * 1000.0)
    return "-" if r is None else f"{100.0 * r:.1f} %"


def timing_cells(stats: JsonDict) -> list[str]:
    return [fmt(stats.get("n")), fmt(stats.get("p50_ms"), ".3f"),
            fmt(stats.get("p99_ms"), ".3f"), fmt(stats.get("mean_ms"), ".3f"),
            fmt(stats.get("max_ms"), ".3f")]


AVOID_LABELS = {
    "classify": "classify (real obstacles vs the virtual map segments)",
    "rtcam_step": "RtCam.step (goal 5 m ahead)",
    "rtptcam_step": "RtPtCam.step (obstacles already classified)",
    "classify_plus_rtptcam_step": "track cycle: classify + RtPtCam.step",
}


def render_avoid(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 6. Avoid cycle (RtCam / RtPtCam)", ""]
    timings = data.get("timings", {})
    if not timings:
        return [*lines, not_measured(AVOID_JSON, meta)]
    target = data.get("target_p99_ms", AVOID_TARGET_P99_MS)
    inputs = data.get("inputs", {})
    lines += [
        "`scripts/bench_avoid.py`: one Avoid cycle on prepared input, `time.perf_counter` "
        "around each call, the cases interleaved call by call after "
        f"{fmt(data.get('warmup'))} warm-up cycles, {fmt(data.get('steps'))} timed. Input per "
        f"pose ({fmt(inputs.get('poses'))} free poses of the `lab` world, cycled): the laser "
        "scan segmented into "
        f"{fmt(inputs.get('laser_segments_mean'), '.1f')} segments on average (max "
        f"{fmt(inputs.get('laser_segments_max'))}), "
        f"{fmt(inputs.get('points_mean'), '.1f')} points (laser points + the 32 sonar echoes; "
        f"max {fmt(inputs.get('points_max'))}), {fmt(inputs.get('virtual_segments'))} virtual "
        f"map segments to classify against. Target: p99 ≤ {target:g} ms per step.",
        "",
        *section_context(data, meta, AVOID_JSON),
        "",
    ]
    rows = []
    verdicts = []
    for name, stats in timings.items():
        targeted = name in AVOID_TARGET_CASES
        verdict = p99_verdict(stats.get("p99_ms"), target if targeted else None)
        if targeted:
            verdicts.append((AVOID_LABELS.get(name, name), verdict))
        rows.append([AVOID_LABELS.get(name, name), *timing_cells(stats),
                     f"≤ {target:g}" if targeted else "- (part of the track cycle)", verdict,
                     share_of(stats.get("p99_ms"), AVOID_PERIOD_S),
                     f"{fmt(ratio(NAV2_PEER_MS, stats.get('p50_ms')), '.0f')}× / "
                     f"{fmt(ratio(NAV2_PEER_MS, stats.get('p99_ms')), '.0f')}×"])
    lines.append(markdown_table(
        ["case", "n", "p50 ms", "p99 ms", "mean ms", "max ms", "target p99 ms", "PASS/MISS",
         "p99 / 50 ms period", f"cited Nav2 {NAV2_PEER_MS:g} ms / ours (p50 / p99)"], rows))
    states = data.get("rtptcam_states", {})
    if states:
        lines += ["", "RtPtCam states over the timed steps: "
                  + ", ".join(f"{k} {v}" for k, v in states.items()) + "."]
    misses = [f"{label}: {v}" for label, v in verdicts if v != "PASS"]
    lines += [
        "",
        f"**Summary.** {len(verdicts) - len(misses)} of {len(verdicts)} targeted rows PASS"
        + (": " + "; ".join(misses) + "." if misses else ".")
        + " **Peer.** The issue's peer, the Nav2 collision monitor (C++; about "
        f"{NAV2_PEER_MS:g} ms per 360-point scan, the issue's figure), is **not runnable "
        "here**: this machine has the pinned rclpy wheels only, no Nav2 and no C++ ROS 2 build "
        "to compile it against, so no ratio in the same run can be given. Given instead: the "
        "cited figure divided by ours (last column; a cross-machine, cross-workload reference "
        "only, **not** measured in the same run), and the share of Avoid's "
        f"{AVOID_PERIOD_S * 1000:.0f} ms period (that of US) a step's p99 takes.",
    ]
    return lines


PILO_STAGES = {
    "build": "build (trajectory_from_poses)",
    "parameterise": "parameterise",
    "setpoints": "setpoints(dt), the whole trajectory",
    "parameterise+setpoints": "parameterise + setpoints",
    "setpoint_at": "setpoint_at (one set-point, the per-period call)",
}


def render_pilo(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 7. Pilo: trajectory parameterisation and set-points", ""]
    cases = data.get("cases", {})
    if not cases:
        return [*lines, not_measured(PILO_JSON, meta)]
    limits = data.get("limits", {})
    dt_s = data.get("dt_s") or AVOID_PERIOD_S
    lines += [
        "`scripts/bench_pilo.py`: `p1` is the polyline of Avoid scenario P1, `random50` a "
        "seeded random polyline of 50 corners; corners blended with clothoids (corner radius "
        f"{fmt(data.get('corner_radius_m'), 'g')} m), Hilare2's limits (v "
        f"{fmt(limits.get('v_max'), 'g')} m/s, ω {fmt(limits.get('w_max'), 'g')} rad/s, a "
        f"{fmt(limits.get('a_max'), 'g')} m/s², α {fmt(limits.get('alpha_max'), 'g')} rad/s²), "
        f"dt {fmt(dt_s, 'g')} s; {fmt(data.get('repeats'))} repetitions per case, the cases "
        "interleaved, each stage timed separately with `time.perf_counter`.",
        "",
        *section_context(data, meta, PILO_JSON),
        "",
    ]
    traj_rows = []
    for name, case in cases.items():
        traj = case.get("trajectory", {})
        pieces = ", ".join(f"{k} {v}" for k, v in traj.get("pieces", {}).items())
        traj_rows.append([
            name, fmt(traj.get("vertices")), fmt(traj.get("length_m"), ".2f"), pieces,
            fmt(traj.get("duration_s"), ".2f"), fmt(traj.get("lower_bound_duration_s"), ".2f"),
            fmt(ratio(traj.get("duration_s"), traj.get("lower_bound_duration_s")), ".3f"),
            fmt(traj.get("setpoints")),
        ])
    lines.append(markdown_table(
        ["case", "vertices", "length m", "pieces", "duration s", "bound L/v + v/a s",
         "duration / bound", "set-points"], traj_rows))
    rows = []
    for name, case in cases.items():
        count = case.get("trajectory", {}).get("setpoints")
        for stage, label in PILO_STAGES.items():
            stats = case.get(stage, {})
            per_point = ratio(stats.get("p50_ms"), count) if stage == "setpoints" else None
            rows.append([name, label, fmt(stats.get("n")), fmt(stats.get("p50_ms"), ".3f"),
                         fmt(stats.get("p99_ms"), ".3f"), fmt(stats.get("min_ms"), ".3f"),
                         fmt(per_point * 1000.0 if per_point is not None else None, ".1f"),
                         share_of(stats.get("p99_ms"), dt_s) if stage == "setpoint_at"
                         else "-"])
    lines += ["", markdown_table(
        ["case", "stage", "n", "p50 ms", "p99 ms", "min ms", "µs per set-point (p50)",
         f"p99 / {dt_s * 1000:.0f} ms period"], rows)]
    at = {name: case.get("setpoint_at", {}).get("p99_ms") for name, case in cases.items()}
    lines += [
        "",
        "**Summary.** No target is set for Pilo's core. No peer implementation is compared: "
        "none is runnable on this machine (ROS 2 comes as the pinned rclpy wheels only, no C++ "
        "ROS 2 packages or build). Given instead: the "
        "time a trajectory takes against the bound length/v_max + v_max/a_max (duration / "
        "bound), and the per-period call against the set-point period: `setpoint_at` p99 is "
        + ", ".join(f"{fmt(v, '.3f')} ms ({name}, {share_of(v, dt_s)} of {dt_s * 1000:.0f} ms)"
                    for name, v in at.items()) + ".",
    ]
    return lines


def render_sbc(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 8. SBC plan step (wall follow)", ""]
    overall = data.get("step", {})
    if not overall:
        return [*lines, not_measured(SBC_JSON, meta)]
    target = data.get("target_p99_ms", SBC_TARGET_P99_MS)
    inputs = data.get("inputs_per_step", {})
    lines += [
        "`scripts/bench_sbc.py`: `Plan.step` of SBC_WALL_FOLLOW on the WC-1 wall chain with "
        "clutter boxes, in the closed-loop harness (the 32-sonar ring, the US per-side "
        "segments and the segmented 361-beam laser simulated; only `Plan.step` timed, with "
        f"`time.perf_counter`); {fmt(data.get('runs'))} timed runs with different seeds. Per "
        f"step on average {fmt(inputs.get('laser_segments_mean'), '.1f')} laser segments (max "
        f"{fmt(inputs.get('laser_segments_max'))}), "
        f"{fmt(inputs.get('laser_points_mean'), '.1f')} laser points, "
        f"{fmt(inputs.get('sonar_valid_echoes_mean'), '.1f')} valid echoes of "
        f"{fmt(inputs.get('sonars'))} sonars. Target: p99 ≤ {target:g} ms per step.",
        "",
        *section_context(data, meta, SBC_JSON),
        "",
    ]
    rows = [["all steps", *timing_cells(overall), f"≤ {target:g}",
             p99_verdict(overall.get("p99_ms"), target),
             share_of(overall.get("p99_ms"), SBC_PERIOD_S)]]
    for phase, stats in data.get("per_phase", {}).items():
        rows.append([f"phase {phase}", *timing_cells(stats), "-", "-",
                     share_of(stats.get("p99_ms"), SBC_PERIOD_S)])
    lines.append(markdown_table(
        ["steps", "n", "p50 ms", "p99 ms", "mean ms", "max ms", "target p99 ms", "PASS/MISS",
         f"p99 / {SBC_PERIOD_S * 1000:.0f} ms period"], rows))
    per_run = data.get("per_run", [])
    replies = data.get("final_replies", [])
    if per_run:
        run_rows = [[str(k), fmt(r.get("p50_ms"), ".3f"), fmt(r.get("p99_ms"), ".3f"),
                     p99_verdict(r.get("p99_ms"), target),
                     replies[k] if k < len(replies) else "-"]
                    for k, r in enumerate(per_run)]
        lines += ["", "Per run (the shared machine's load varies between runs):", "",
                  markdown_table(["run (seed)", "p50 ms", "p99 ms", f"p99 ≤ {target:g} ms",
                                  "final reply"], run_rows)]
    run_p99 = [r.get("p99_ms") for r in per_run if r.get("p99_ms") is not None]
    passing = sum(v <= target for v in run_p99)
    lines += [
        "",
        f"**Summary.** Over all steps: **{p99_verdict(overall.get('p99_ms'), target)}** "
        f"(p50 {fmt(overall.get('p50_ms'), '.3f')} ms, p99 {fmt(overall.get('p99_ms'), '.3f')} "
        f"ms); {passing} of {len(run_p99)} runs have their own p99 within the target (best "
        f"run {fmt(min(run_p99) if run_p99 else None, '.3f')} ms, worst "
        f"{fmt(max(run_p99) if run_p99 else None, '.3f')} ms). No peer implementation is "
        "compared: none is runnable on this machine (rclpy wheels only, no C++ ROS 2 packages "
        "or build). Given instead: the best run's p99 (the closest to the step's own "
        "tail on this shared machine) and the share of the "
        f"{SBC_PERIOD_S * 1000:.0f} ms SBC period (seed-architecture.md, proposal) a step "
        "takes.",
    ]
    missions = data.get("hvl_mission", {})
    if missions:
        rows = [[m.get("what", name), fmt(m.get("sim_time_s"), ".1f"),
                 fmt(m.get("wall_time_s"), ".1f"), fmt(m.get("realtime_factor"), ".1f"),
                 "yes" if m.get("all_ok", m.get("passed")) else "**no**"]
                for name, m in missions.items()]
        lines += ["", "The HVL mission (out and back) in fast mode, timed on the wall clock:",
                  "", markdown_table(["run", "simulated s", "wall s", "real-time factor",
                                      "every reply OK"], rows)]
    return lines


def render_replay(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 9. Replay: timing at rate 1 and fastest full delivery", ""]
    timing = data.get("timing_rate_1", {})
    if not timing:
        return [*lines, not_measured(REPLAY_JSON, meta)]
    sweep = data.get("sweep", {})
    lines += [
        "`scripts/bench_replay.py`: the player (`hilare.recording.replay.PlayerNode`) and a "
        "subscriber in one process on its own domain. **Timing**: "
        f"{fmt(timing.get('messages'))} `std_msgs/String` with seeded random recorded "
        "intervals (5-40 ms) replayed at rate 1; error of each inter-message interval against "
        "the recorded one, at the player's publish call and at the subscriber. **Noise "
        "floor**: a plain Python thread (`threading.Condition.wait`, no ROS, no MCAP) waiting "
        "for the same deadlines, in the same process right after the replay. Target: median "
        f"interval error ≤ {REPLAY_TARGET_MEDIAN_MS:g} ms. **Sweep**: "
        f"{fmt(sweep.get('messages'))} 361-beam `LaserScan` recorded every 10 ms, replayed at "
        f"rising rates ({fmt(sweep.get('repeats'))} repeats per rate) to a reliable "
        "keep-last-10 reader (the suite's stream depth) and a keep-last-1000 one.",
        "",
        *section_context(data, meta, REPLAY_JSON),
        "",
    ]
    floor = timing.get("noise_floor", {})
    floor_interval = floor.get("interval_error", {})
    rows = []
    for label, stats, targeted in (
        ("player: publish interval error", timing.get("publish_interval_error") or {}, True),
        ("subscriber: arrival interval error", timing.get("arrival_interval_error") or {},
         True),
        ("noise floor: plain thread, interval error", floor_interval, False),
        ("noise floor: plain thread, lateness", floor.get("lateness", {}), False),
    ):
        rows.append([
            label, fmt(stats.get("n")), fmt(stats.get("median_ms"), ".3f"),
            fmt(stats.get("p99_ms"), ".3f"), fmt(stats.get("max_ms"), ".3f"),
            f"≤ {REPLAY_TARGET_MEDIAN_MS:g}" if targeted else "(reference)",
            median_verdict(stats.get("median_ms")) if targeted else "-",
            "-" if not targeted else
            f"{fmt(ratio(stats.get('median_ms'), floor_interval.get('median_ms')))} / "
            f"{fmt(ratio(stats.get('p99_ms'), floor_interval.get('p99_ms')))}",
        ])
    lines.append(markdown_table(
        ["measure (rate 1)", "n", "median ms", "p99 ms", "max ms", "target median ms",
         "PASS/MISS", "ratio to the floor's interval error (median / p99)"], rows))
    lines += ["", f"Delivered {fmt(timing.get('delivered'))} of {fmt(timing.get('messages'))}; "
              "publication lateness against the absolute deadlines (relative to the first "
              "publication), median of the first 10 %: "
              f"{fmt(timing.get('publish_lateness_first10pct_median_ms'), '.3f')} ms, of the "
              f"last 10 %: {fmt(timing.get('publish_lateness_last10pct_median_ms'), '.3f')} ms"
              + (f"; player error: {timing['error']}" if timing.get("error") else "") + "."]
    n = sweep.get("messages")
    sweep_rows, summary_rows = [], []
    for reader, res in sweep.get("readers", {}).items():
        for row in res.get("rates", []):
            delivered = row.get("delivered", [])
            rates = [v for v in row.get("msg_per_s", []) if v is not None]
            sweep_rows.append([
                reader, fmt(row.get("rate")), " / ".join(f"{d}/{n}" for d in delivered),
                " / ".join(f"{w:.3f}" for w in row.get("wall_s", [])),
                fmt(sum(rates) / len(rates) if rates else None, ".0f"),
                "yes" if delivered and min(delivered) == n else "**no**",
            ])
        top = res.get("top_rate", {})
        summary_rows.append([
            reader, res.get("reader_qos", "-"), fmt(res.get("fastest_full_delivery_rate")),
            fmt(res.get("fastest_rate_below_first_loss")),
            f"{fmt(top.get('published'))} published, {fmt(top.get('delivered'))} delivered, "
            f"{fmt(top.get('msg_per_s'), '.0f')} msg/s",
        ])
    if sweep_rows:
        lines += ["", markdown_table(["reader", "rate", "delivered (per repeat)",
                                      "wall s (per repeat)", "msg/s (mean)", "all delivered"],
                                     sweep_rows),
                  "", markdown_table(["reader", "QoS", "fastest full-delivery rate",
                                      "fastest rate below the first loss",
                                      f"top rate ({fmt(TOP_REPLAY_RATE, '.0f')})"],
                                     summary_rows)]
    pub = timing.get("publish_interval_error") or {}
    p99_ratio = ratio(pub.get("p99_ms"), floor_interval.get("p99_ms"))
    lines += [
        "",
        f"**Summary.** At rate 1 the player's median interval error is "
        f"{fmt(pub.get('median_ms'), '.3f')} ms: **{median_verdict(pub.get('median_ms'))}**; "
        f"the plain-thread floor's is {fmt(floor_interval.get('median_ms'), '.3f')} ms in the "
        f"same run (ratio {fmt(ratio(pub.get('median_ms'), floor_interval.get('median_ms')))}"
        f", p99 {fmt(pub.get('p99_ms'), '.3f')} vs {fmt(floor_interval.get('p99_ms'), '.3f')} "
        f"ms, ratio {fmt(p99_ratio)}). " + tail_reading(p99_ratio) + " Fastest "
        "full-delivery rate: "
        + ", ".join(f"{r[0]} {r[2]}" for r in summary_rows) + ".",
    ]
    return lines


SHARED_TAIL_RATIO = 1.5
"""A p99 within this factor of the floor's counts as the machine's own tail."""


def tail_reading(p99_ratio: Optional[float]) -> str:
    """What the player's p99 against the floor's says (the floor runs right after the replay,
    not at the same time, so the load may differ between the two)."""
    if p99_ratio is None:
        return ""
    if p99_ratio <= SHARED_TAIL_RATIO:
        return ("The p99 is of the order of the floor's: the tail is the machine's "
                "scheduling, not the player's.")
    return (f"The p99 is {p99_ratio:.1f}× the floor's: beyond the machine's own noise in this "
            "run (the floor is measured right after the replay, not at the same time, so part "
            "of the difference may be load that changed in between).")


TOP_REPLAY_RATE = 100_000.0  # bench_replay.py's TOP_RATE


def median_verdict(median_ms: Optional[float]) -> str:
    if median_ms is None:
        return "MISS (no data)"
    return ("PASS" if median_ms <= REPLAY_TARGET_MEDIAN_MS
            else f"MISS (median {median_ms:.3f} ms)")


BAND_METRICS = {"band_update_reeds_shepp": "Reeds-Shepp (R = 0.5 m)",
                "band_update_diff_drive": "diff-drive (Hilare2 footprint)"}
BAND_SIZES = (20, 50, 100)
LINEAR_EXPONENT_MAX = 1.25
"""Growth counts as linear when p50 grows as n^k with k ≤ this between 20 and 100 bubbles."""


def growth_exponent(small: Optional[float], large: Optional[float], n_small: int,
                    n_large: int) -> Optional[float]:
    """k in p50 ∝ n^k between two band sizes."""
    r = ratio(large, small)
    if r is None or r <= 0.0:
        return None
    return math.log(r) / math.log(n_large / n_small)


def render_band(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 10. Band: bubble band update and Bezier fit", ""]
    if not data:
        step = step_of(meta, BAND_JSON)
        if step.get("note", "").startswith("not run"):
            return [*lines, f"*Not measured: {step['note']} yet.*"]
        return [*lines, not_measured(BAND_JSON, meta)]
    targets = data.get("targets", {})
    band_target = targets.get("band_update_p99_ms_at_50", BAND_TARGET_P99_MS)
    bezier_target = targets.get("bezier_per_piece_ms", BAND_BEZIER_TARGET_MS)
    lines += [
        "`scripts/bench_band.py`: `BubbleBand.update` for bands of 20, 50 and 100 bubbles "
        "along a straight corridor with crates (centres 1.2 m apart, so that insertion and "
        "deletion keep the count), with the Reeds-Shepp and the diff-drive metric; "
        "`approximate_piece` + `parameterize` (3-spline, p = 0.5, and cubic polynomial time "
        "laws; 4- and 6-point Bezier approximations) of random arcs and segments from a random "
        "start speed to rest under Hilare2's limits (a piece too short to stop from its start "
        "speed is refused, counted, and timed rest to rest, both calls included); one "
        "committing `ExecutionController.step` on the T7.3 path. "
        "`time.perf_counter` per call after a warm-up. Targets: band update p99 ≤ "
        f"{band_target:g} ms at {BAND_TARGET_BUBBLES} bubbles and a linear growth with the "
        f"number of bubbles (here: p50 ∝ n^k with k ≤ {LINEAR_EXPONENT_MAX:g} from 20 to 100 "
        f"bubbles); Bezier fit + parameterisation ≤ {bezier_target:g} ms per piece (judged on "
        "the p99).",
        "",
        *section_context(data, meta, BAND_JSON),
        "",
    ]
    rows, growth_rows, verdicts = [], [], []
    for key, label in BAND_METRICS.items():
        res = data.get(key, {})
        p50: dict[int, Optional[float]] = {}
        for n in BAND_SIZES:
            stats = res.get(str(n), {})
            p50[n] = stats.get("p50_ms")
            targeted = n == BAND_TARGET_BUBBLES
            verdict = p99_verdict(stats.get("p99_ms"), band_target if targeted else None)
            if targeted:
                verdicts.append((f"{label} update at {n} bubbles", verdict))
            rows.append([label, str(n), fmt(stats.get("n")), fmt(stats.get("p50_ms"), ".3f"),
                         fmt(stats.get("p99_ms"), ".3f"), fmt(stats.get("min_ms"), ".3f"),
                         fmt(stats.get("bubbles_after")), stats.get("status_after", "-"),
                         fmt(stats.get("segments")),
                         f"≤ {band_target:g}" if targeted else "-", verdict])
        k = growth_exponent(p50[20], p50[100], 20, 100)
        linear = "MISS (no data)" if k is None else (
            "PASS" if k <= LINEAR_EXPONENT_MAX else f"MISS (k {k:.2f})")
        verdicts.append((f"{label} linear growth", linear))
        growth_rows.append([label, fmt(ratio(p50[50], p50[20]), ".2f"),
                            fmt(ratio(p50[100], p50[50]), ".2f"), fmt(k, ".2f"), linear])
    lines += [markdown_table(["metric", "bubbles", "n", "p50 ms", "p99 ms", "min ms",
                              "bubbles after", "status after", "obstacle segments",
                              "target p99 ms", "PASS/MISS"], rows),
              "", markdown_table(["metric", "p50 50/20 (linear: 2.5)",
                                  "p50 100/50 (linear: 2)", "exponent k (20 → 100)",
                                  f"linear (k ≤ {LINEAR_EXPONENT_MAX:g})"], growth_rows)]
    bezier_rows = []
    for name, stats in data.get("bezier_fit_and_timing_per_piece", {}).items():
        verdict = p99_verdict(stats.get("p99_ms"), bezier_target)
        verdicts.append((f"Bezier + timing {name}", verdict))
        p50 = stats.get("p50_ms")
        bezier_rows.append([name, fmt(stats.get("n")), fmt(p50, ".3f"),
                            fmt(stats.get("p99_ms"), ".3f"), fmt(stats.get("min_ms"), ".3f"),
                            fmt(stats.get("refused_start_speed")), f"≤ {bezier_target:g}",
                            verdict, "-" if p50 is None else
                            ("PASS" if p50 <= bezier_target else "MISS")])
    if bezier_rows:
        lines += ["", markdown_table(["Bezier approximation + time law, per piece", "n",
                                      "p50 ms", "p99 ms", "min ms",
                                      "refused start speed (then timed rest to rest)",
                                      "target ms", "PASS/MISS (p99)", "p50 within"],
                                     bezier_rows)]
    ctrl = data.get("controller_step", {})
    if ctrl:
        lines += ["", f"Controller: one committing `ExecutionController.step` (T7.3 path, "
                  f"look-ahead included): p50 {fmt(ctrl.get('p50_ms'), '.3f')} ms, p99 "
                  f"{fmt(ctrl.get('p99_ms'), '.3f')} ms over {fmt(ctrl.get('n'))} calls (no "
                  "target)."]
    misses = [f"{label}: {v}" for label, v in verdicts if v != "PASS"]
    lines += [
        "",
        f"**Summary.** {len(verdicts) - len(misses)} of {len(verdicts)} targeted rows PASS"
        + (": " + "; ".join(misses) + "." if misses else ".")
        + " No peer implementation is compared: none is runnable on this machine (rclpy "
        "wheels only, no C++ ROS 2 packages or build); given instead: the growth ratios "
        "between band sizes in the same run, which do not depend on the machine's speed.",
    ]
    return lines


RECORDER_SOAK_S = 600.0
RECORDER_SOAK_FACTOR = 5.0
RECORDER_EFFECTIVE_SHARE = 0.95
"""The soak counts as run at its factor when the publisher sent this share of the nominal."""


def render_recorder(data: JsonDict, meta: JsonDict) -> list[str]:
    lines = ["", "## 11. Recorder: throughput against the raw mcap writer, drops at 1× and 5× "
             "traffic", ""]
    iso = data.get("isolation", {})
    if not iso:
        step = step_of(meta, RECORDER_JSON)
        if step.get("note", "").startswith("not run"):
            return [*lines, f"*Not measured: {step['note']} yet.*"]
        return [*lines, not_measured(RECORDER_JSON, meta)]
    soak = data.get("suite_soak", {})
    lines += [
        "`scripts/bench_recorder.py` (method in its docstring), all processes on a private "
        f"domain ({fmt(data.get('domain_id'))}) with localhost-only discovery. **Isolation**: "
        "the same serialized messages (a cycle of one 361-beam `LaserScan`, 32 `Range`, one "
        "`hilare_msgs/UsEchos` and one `hilare_msgs/Reference`, serialized once) written by "
        "the raw `mcap` writer (`Writer.add_message`, the floor) and by the recorder's "
        "per-message callback (`Recorder._on_message`, what a raw subscription calls), 1 MiB "
        "chunks, per compression; target: recorder ≥ "
        f"{RECORDER_TARGET_RATIO:g}× raw. **End to end**: a publisher child publishing the "
        "same mix as fast as it can and at fixed rates, the `Recorder` in the benchmark "
        "process on a `SingleThreadedExecutor`. **Suite traffic**: every topic of the full "
        "suite at its nominal rate and QoS (table at the end) from a child process, at 1× and "
        f"at {fmt(soak.get('factor'), 'g')}× for {fmt(soak.get('seconds'), '.0f')} s, recorded "
        "with the QoS the recorder chooses, the counts read back from the MCAP; target: no "
        f"drop at {RECORDER_SOAK_FACTOR:g}× for {RECORDER_SOAK_S / 60:.0f} minutes.",
        "",
        *section_context(data, meta, RECORDER_JSON),
        "",
        *recorder_tables(data),
    ]
    verdicts: list[tuple[str, str]] = []
    for compression, case in iso.get("cases", {}).items():
        value = case.get("ratio_best")
        verdicts.append((f"isolation {compression} {fmt(value)}× raw",
                         "MISS (no data)" if value is None else
                         "PASS" if value >= RECORDER_TARGET_RATIO else f"MISS ({value:.2f}×)"))
    for key, label in (("suite_1x", "1×"), ("suite_soak", f"{fmt(soak.get('factor'), 'g')}×")):
        run = data.get(key, {})
        dropped = run.get("dropped_total")
        verdict = ("MISS (no data)" if dropped is None else
                   "PASS" if dropped == 0 else f"MISS ({dropped} of {run.get('published_total')} "
                   "dropped)")
        verdicts.append((f"drops at {label} for {fmt(run.get('seconds'), '.0f')} s", verdict))
    effective = soak.get("effective_factor")
    verdicts.append((
        f"traffic offered at {RECORDER_SOAK_FACTOR:g}×",
        "MISS (no data)" if effective is None else "PASS"
        if effective >= RECORDER_EFFECTIVE_SHARE * RECORDER_SOAK_FACTOR else
        f"MISS (the publisher reached {effective:.2f}×: late ticks skipped, max lag "
        f"{fmt(soak.get('publisher', {}).get('max_schedule_lag_ms'), '.0f')} ms)"))
    short = (soak.get("seconds") or 0.0) < RECORDER_SOAK_S or (
        soak.get("factor") or 0.0) < RECORDER_SOAK_FACTOR
    if short:
        verdicts.append(("soak length", f"MISS (this run's soak: {fmt(soak.get('factor'), 'g')}× "
                         f"for {fmt(soak.get('seconds'), '.0f')} s, not {RECORDER_SOAK_FACTOR:g}× "
                         f"for {RECORDER_SOAK_S:.0f} s)"))
    misses = [f"{label}: {v}" for label, v in verdicts if v != "PASS"]
    lines += recorder_drop_reading(data)
    flood = [c for c in data.get("e2e", {}).get("cases", []) if c.get("mode") == "flood"]
    e2e_text = ""
    if flood:
        e2e_text = (" End to end, the recorder takes "
                    + ", ".join(f"{fmt(c.get('recorded_msg_per_s'), '.0f')} msg/s "
                                f"({fmt(c.get('ratio_to_raw'))}× raw, {c['compression']})"
                                for c in flood)
                    + " from a flooding publisher (drops there are the publisher's keep-last "
                    "history overwriting what the recorder has not taken yet): the limit is the "
                    "rclpy executor (a wait-set rebuild over every entity of the node per "
                    "wake-up, and an asyncio task per callback), and the publisher child "
                    "taking most of the other core, not the MCAP writer; the suite's own "
                    "rates are the drop rows above.")
    lines += [
        f"**Summary.** {len(verdicts) - len(misses)} of {len(verdicts)} targeted rows PASS"
        + (": " + "; ".join(misses) + "." if misses else ".") + e2e_text,
    ]
    return lines


RECORDER_QOS_LABELS = {"poster": "posters (keep-last 1)", "stream": "streams (keep-last 10)",
                       "depth10": "/clock, /cmd_vel, feedback (keep-last 10)",
                       "sonar": "/sonar (keep-all)"}


def recorder_drop_reading(data: JsonDict) -> list[str]:
    """Where the soak's drops are, by the publishers' QoS."""
    soak = data.get("suite_soak", {})
    if not soak.get("dropped_total"):
        return []
    kind = {t["topic"]: t["qos"] for t in data.get("suite_mix", [])}
    dropped: dict[str, int] = {}
    for t in soak.get("topics", []):
        if t.get("dropped"):
            dropped[kind.get(t["topic"], "?")] = dropped.get(kind.get(t["topic"], "?"), 0) + \
                t["dropped"]
    events = soak.get("drop_clusters", [])
    text = (f"**Where the {fmt(soak.get('factor'), 'g')}× drops are.** By the publishers' QoS: "
            + ", ".join(f"{RECORDER_QOS_LABELS.get(k, k)} {dropped.get(k, 0)}"
                        for k in RECORDER_QOS_LABELS)
            + f"; in {len(events)} events, each on many topics at once (the line above), "
            "posters at 100 Hz included, whose 1000-deep recorder queues hold 10 s of them: "
            "those samples never reached the recorder's reader, they were lost in the DDS "
            "transport between the two processes (the stalls near each event are in the line "
            "above), and a keep-last writer cannot resend what its history no longer holds")
    text += (", while keep-all /sonar is resent." if not dropped.get("sonar") else
             "; /sonar (keep-all) lost some too: its reader queue overflowed during a stall.")
    return [text, ""]


def render(json_dir: Path, meta: JsonDict) -> str:
    ex = read_json(json_dir / EXECUTORS_JSON)
    fw = read_json(json_dir / FRAMEWORK_JSON)
    long_fw = read_json(json_dir / LONG_JITTER_JSON)
    noise = read_json(json_dir / NOISE_JSON)
    lines = render_header(meta)
    lines += render_executors(ex, fw, meta)
    lines += render_overhead(fw, meta)
    lines += render_jitter(fw, long_fw, noise, ex, meta)
    lines += render_idle(fw, meta)
    lines += render_models(json_dir)
    lines += render_avoid(read_json(json_dir / AVOID_JSON), meta)
    lines += render_pilo(read_json(json_dir / PILO_JSON), meta)
    lines += render_sbc(read_json(json_dir / SBC_JSON), meta)
    lines += render_replay(read_json(json_dir / REPLAY_JSON), meta)
    lines += render_band(read_json(json_dir / BAND_JSON), meta)
    lines += render_recorder(read_json(json_dir / RECORDER_JSON), meta)
    lines += render_latency(read_json(json_dir / LATENCY_JSON), meta)
    lines += render_mission(read_json(json_dir / MISSION_JSON), meta)
    return "\n".join(lines) + "\n"


MISSION_TITLE = "## 13. The suite: the default mission's real-time factor and CPU per module"


def render_mission(data: JsonDict, meta: JsonDict) -> list[str]:
    """Section 13: the whole suite on the default mission (issue 8)."""
    lines = ["", MISSION_TITLE, ""]
    if not data:
        return [*lines, not_measured(MISSION_JSON, meta)]
    inproc = data.get("in_process", {})
    procs = data.get("processes", {})
    lines += [
        f"`scripts/bench_mission.py`: the default mission (`{data.get('mission')}`: Pilo with "
        "Avoid, Band and SBC, every module running) in fast mode in one process, as `make "
        "demo` runs it, and with each node in its own process (the simulator capped at "
        f"{fmt(procs.get('cap'), 'g')}x real time), where each process's CPU time is read "
        "from `/proc` when the run ends. No peer runs this mission; the two runs are the "
        "comparison (the in-process run's stepping against the same nodes spread over "
        "processes and DDS).",
        "",
        *section_context(data, meta, MISSION_JSON),
        "",
    ]
    rows = []
    for label, run in (("in one process, fast mode", inproc),
                       ("one process per node", procs)):
        if not run:
            continue
        cpu = run.get("cpu_s")
        total = sum(cpu.values()) if isinstance(cpu, dict) else cpu
        rows.append([label, "PASS" if run.get("passed") else "FAIL",
                     fmt(run.get("sim_s"), ".1f"), fmt(run.get("wall_s"), ".1f"),
                     fmt(run.get("rtf"), ".2f"), fmt(total, ".1f"),
                     fmt(ratio(total, run.get("sim_s")), ".2f")])
    lines.append(markdown_table(
        ["run", "mission", "simulated s", "wall s", "real-time factor", "CPU s (all nodes)",
         "CPU s per simulated s"], rows))
    phases = inproc.get("phases", [])
    if phases:
        lines += ["", markdown_table(
            ["phase (in one process)", "report", "simulated s", "distance m",
             "min clearance m", "collisions"],
            [[p["name"], p["report"], fmt(p["sim_s"], ".1f"), fmt(p["distance_m"], ".2f"),
              fmt(p["min_clearance_m"], ".3f"), str(p["collisions"])] for p in phases])]
    per = procs.get("cpu_per_sim_s", {})
    if per:
        lines += ["", markdown_table(
            ["process", "CPU % of one core per simulated second"],
            [[name, f"{100.0 * share:.1f}"] for name, share in
             sorted(per.items(), key=lambda kv: -kv[1])])]
    lines += ["", "Sensor-to-command latency in the distributed run: §12 (/scan to cmd_vel "
              "through Laser, Avoid and Loco, each in its own process)."]
    return lines


def render_latency(data: JsonDict, meta: JsonDict) -> list[str]:
    """Section 12, as ``bench_latency.render_markdown`` writes it."""
    from bench_latency import SECTION_TITLE, render_markdown

    if not data:
        return ["", SECTION_TITLE, "", not_measured(LATENCY_JSON, meta)]
    return ["", render_markdown(data)]


def render_models(json_dir: Path) -> list[str]:
    """Section 5: the tables ``bench_models.py`` printed (models, US_VIR, simulator, ir-sim)."""
    lines = ["", "## 5. Range models, US_VIR, the simulator and ir-sim", "",
             f"`{display_cmd(['python', rel(BENCH_MODELS)])}` (the ir-sim venv comes from "
             "`scripts/setup_bench_irsim.sh`, which `make bench` runs first). Targets: laser "
             "cast ≤ 0.5 ms, sonar ring ≤ 0.3 ms, segmentation ≤ 1 ms, bitmap cost independent "
             "of the map size, simulator with Loco, US and Laser ≥ 10× real time, a lidar scan "
             "≥ 20× cheaper than ir-sim's.", ""]
    md = json_dir / MODELS_MD
    if not md.is_file():
        return [*lines, f"(not measured: {rel(md)} is missing)"]
    return [*lines, md.read_text().strip()]


# --- main ---------------------------------------------------------------------------------------
def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    doc = __doc__.splitlines()[0] if __doc__ else None
    p = argparse.ArgumentParser(description=doc)
    p.add_argument("--quick", action="store_true",
                   help="short durations (< 2 min in all); use with --output")
    p.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                   help="the Markdown report (default BENCHMARKS.md)")
    p.add_argument("--json-dir", type=Path, default=None,
                   help="raw JSON results (default benchmarks/, with --quick "
                        f"{QUICK_JSON_DIR_NAME}/ next to --output)")
    p.add_argument("--long-jitter-seconds", type=float, default=None,
                   help=f"the official jitter run (default {LONG_JITTER_S:.0f}, quick "
                        f"{QUICK_LONG_JITTER_S:.0f})")
    p.add_argument("--note", default="", help="a remark on the run, printed in the header")
    p.add_argument("--render-only", action="store_true",
                   help="do not measure: re-render from the JSON in --json-dir")
    p.add_argument("--only", default=",".join(GROUPS), metavar="GROUP[,GROUP...]",
                   help="run only these steps, keep the other JSON as it is: "
                        + ", ".join(GROUPS) + " (jitter = the official jitter run with its "
                        f"noise floor; {MAKE_MODULES} runs {','.join(MODULE_GROUPS)})")
    args = p.parse_args(argv)
    names = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = [name for name in names if name not in GROUPS]
    if unknown or not names:
        p.error(f"--only: unknown step(s) {', '.join(unknown) or '(none given)'}; choose from "
                + ", ".join(GROUPS))
    args.only = [name for name in GROUPS if name in names]
    if args.json_dir is None:
        args.json_dir = (args.output.resolve().parent / QUICK_JSON_DIR_NAME if args.quick
                         else DEFAULT_JSON_DIR)
    if args.long_jitter_seconds is None:
        args.long_jitter_seconds = QUICK_LONG_JITTER_S if args.quick else LONG_JITTER_S
    if args.quick and args.output.resolve() == DEFAULT_OUTPUT and not args.render_only:
        p.error("--quick would overwrite BENCHMARKS.md with indicative figures; pass --output")
    return args


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    json_dir: Path = args.json_dir.resolve()
    if args.render_only:
        saved = read_json(json_dir / META_JSON)
        if not saved:
            print(f"error: {json_dir / META_JSON} missing; run without --render-only",
                  file=sys.stderr)
            return 1
        write_atomic(args.output, render(json_dir, saved))
        print(f"[report] {args.output} re-rendered from {json_dir}")
        return 0
    json_dir.mkdir(parents=True, exist_ok=True)
    partial = tuple(args.only) != GROUPS
    run_info: JsonDict = {
        "date": now_iso(),
        "machine": machine_info(),
        "git": git_info([args.output.resolve(), json_dir]),
        "quick": args.quick,
        "note": args.note,
        "json_dir_display": rel(json_dir) + "/",
    }
    groups = plan(args, json_dir)
    for _, group in groups:
        for step in group:
            (json_dir / step.json_name).unlink(missing_ok=True)
    started = time.monotonic()
    steps: list[Step] = []
    with tempfile.TemporaryDirectory(prefix="bench_report_") as logs, LoadSampler() as sampler:
        for _, group in groups:
            run_steps(group, sampler, Path(logs))
            steps += group
    run_info["total_s"] = round(time.monotonic() - started, 1)
    run_info["loadavg_at_end"] = loadavg_text()
    run_info["git"]["commit_at_end"] = git("rev-parse", "--short", "HEAD") or "unknown"
    meta = merge_meta(read_json(json_dir / META_JSON) if partial else {}, run_info,
                      [s.as_json() for s in steps], args.only if partial else None)
    (json_dir / META_JSON).write_text(json.dumps(meta, indent=2))
    write_atomic(args.output, render(json_dir, meta))
    print(f"[report] {rel(args.output)} written in {run_info['total_s']:.0f} s; JSON in "
          f"{rel(json_dir)}/")
    return 0 if all(s.rc == 0 for s in steps if s.script.is_file()) else 1


def step_rank(name: str) -> int:
    """Steps in the order of the report (the jitter group's two steps at its place)."""
    group = "jitter" if name in ("jitter_long", "noise_long") else name
    return GROUPS.index(group) if group in GROUPS else len(GROUPS)


def merge_meta(saved: JsonDict, run_info: JsonDict, steps: list[JsonDict],
               only: Optional[Sequence[str]]) -> JsonDict:
    """The run's metadata. A full run (``only`` None) replaces everything; an ``--only`` run
    keeps the saved full run's header and the other steps, replaces its own steps and adds
    itself to ``refreshes`` (dropping earlier refreshes it covers entirely)."""
    if only is None or not saved:
        meta = {**run_info, "steps": steps}
        if only is not None:
            meta["refreshes"] = [{**run_info, "only": list(only)}]
        return meta
    meta = dict(saved)
    names = {s["name"] for s in steps}
    merged = [s for s in saved.get("steps", []) if s.get("name") not in names] + steps
    meta["steps"] = sorted(merged, key=lambda s: step_rank(s.get("name", "")))
    refreshes = [r for r in saved.get("refreshes", []) if not set(r.get("only", [])) <= set(only)]
    meta["refreshes"] = [*refreshes, {**run_info, "only": list(only)}]
    return meta


if __name__ == "__main__":
    sys.exit(main())
