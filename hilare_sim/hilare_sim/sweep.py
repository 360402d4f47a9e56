"""The randomised sweep (issue 8): seeded random worlds and goals through Pilo + Avoid and
through Band, in the simulator.

For each seed, :func:`hilare_sim.sweep_worlds.generate` draws a world (walls, boxes known to
the map or not, maybe a wall with a door), a start, a goal and a planned path round the known
obstacles; for each mode a scenario is built and run (:func:`hilare_sim.scenario.run_scenario`,
in process, simulated sensors):

* ``pilo_avoid``: modules loco, us, laser, avoid, pilo; ``pilo.execute`` of the path (a
  ``nav_msgs/Path``) with ``avoidance: true`` (Avoid tracks ``/pilo/ref``, Loco ``/avoid/ref``);
* ``band_dd``: modules loco, us, laser, band; ``band.run`` of the path (Loco tracks
  ``/band/ref``) with Band's ``metric: diff_drive`` (translation + rotation, [K] §6.1: the
  metric of a robot without a minimum turning radius, which Hilare2 is, seed-part3 §3.9);
* ``band``: the same with Band's default metric, Reeds-Shepp with a virtual turning radius
  ([K] §6.2, the car-like case; not in the default modes). It grows the obstacles by the
  body's enclosing radius (0.586 m) and asks R_min = √2 R = 0.566 m more, so it refuses
  (NO_FEASIBLE_BAND) any planned path passing within about 1.15 m of a seen obstacle, every
  door of 1.05-1.30 m among them; the diff-drive metric measures the footprint's own
  clearance against R_min = 0.05 m.

Seeds 0-49, full preset (2026-12-13, at 0211913): ``pilo_avoid`` 22/50 OK, 28 LOCAL_MINIMUM,
no collision, least clearance 0.038 m (seed 8); ``band_dd`` 8/50 OK, 37 NO_FEASIBLE_BAND
(36 beside an unknown box, 1 door), 4 BLOCKED, 1 TIMEOUT, no collision, least clearance
0.094 m (a BLOCKED run), 0.439 m over the successes; ``band`` (at a279837) 2/50 OK, both also
band_dd successes, 48 NO_FEASIBLE_BAND (beside 35 unknown boxes, 8 doors, 5 known boxes), no
collision. Most Band failures are the sweep's unknown boxes near the path
(``SweepConfig.on_path_probability``): the rooms are within the laser's 8 m, so Band sees the
box before it builds the band, and a band is built only through free bubbles ([K] pp.
110-112, the initial band); it deforms a band round what appears later (``band_room_box``),
it does not plan round what is already there.

Each run gives its final report, simulated and wall time, the smallest footprint clearance,
the collisions and the distance of the robot's axle from the goal at the end. A run
*succeeds* on an OK within ``GOAL_TOLERANCE`` of the goal; LOCAL_MINIMUM, BLOCKED, a timeout...
are failures, counted and reported (an unknown box may rightly make a goal unreachable);
a collision is never acceptable: :func:`main` exits 1 when any run collided (2 when a run
could not be run at all).

``scripts/run.sh python scripts/sweep.py --seeds 0-19 --out sweep.json`` (default modes
``pilo_avoid,band_dd``; ``--modes pilo_avoid,band,band_dd`` for all three)
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Optional

import yaml

from hilare_sim.scenario import run_scenario
from hilare_sim.scenario_spec import load_scenario
from hilare_sim.sweep_worlds import PRESETS, SweepWorld, generate

MODES = ("pilo_avoid", "band", "band_dd")
DEFAULT_MODES = ("pilo_avoid", "band_dd")
"""Pilo + Avoid, and Band with the metric of Hilare2's profile (module docstring)."""
GOAL_TOLERANCE = 0.15
"""[m] the axle's distance from the goal for a success (as the shipped P1 and Band scenarios)."""
V_NOMINAL = 0.4
"""[m/s] Hilare2's v_max, for the timeouts."""


@dataclass
class RunRecord:
    """One run of one seed in one mode."""

    seed: int
    mode: str
    plan: str
    path_length: float
    door: Optional[float]
    unknown_boxes: int
    report: str
    """The step's final report (OK, LOCAL_MINIMUM, BLOCKED, TIMEOUT, ERROR...)."""
    detail: str
    outcome: str
    """``OK`` for a success, else the report (``OK_OFF_GOAL`` for an OK away from the goal)."""
    success: bool
    collisions: int
    min_clearance: float
    end_error: float
    end_pose: Optional[list[float]]
    sim_time: float
    wall_time: float
    timeout: float


def parse_seeds(text: str) -> list[int]:
    """``"0-19"``, ``"3,7,9"``, ``"0-4,10"`` to a list of seeds (ValueError when malformed)."""
    seeds: list[int] = []
    for raw in text.split(","):
        part = raw.strip()
        if not part:
            continue
        if "-" in part:
            a, b = part.split("-", 1)
            lo, hi = int(a), int(b)  # ValueError on a negative or malformed bound
            if hi < lo:
                raise ValueError(f"empty seed range {part!r}")
            seeds.extend(range(lo, hi + 1))
        else:
            seeds.append(int(part))
    if not seeds:
        raise ValueError(f"no seeds in {text!r}")
    return seeds


def path_msg(world: SweepWorld) -> dict[str, Any]:
    """The planned path as the YAML of a ``nav_msgs/Path`` (odom frame = map at the start)."""
    return {"header": {"frame_id": "odom"},
            "poses": [{"pose": {"position": {"x": float(x), "y": float(y)}}}
                      for x, y in world.path]}


def timeout_for(world: SweepWorld) -> float:
    """[s] of simulated time for the request: four times the nominal travel, plus 60 s."""
    return round(60.0 + 4.0 * world.path_length / V_NOMINAL, 1)


def scenario_dict(world: SweepWorld, world_file: str, mode: str) -> dict[str, Any]:
    """The scenario of ``world`` in ``mode`` (format of :mod:`hilare_sim.scenario_spec`)."""
    x, y, theta = world.start
    if mode == "pilo_avoid":
        modules = ["loco", "us", "laser", "avoid", "pilo"]
        step: dict[str, Any] = {"module": "pilo", "request": "execute",
                                "args": {"avoidance": True, "path": path_msg(world)}}
    elif mode in ("band", "band_dd"):
        modules = ["loco", "us", "laser", "band"]
        step = {"module": "band", "request": "run", "args": {"path": path_msg(world)}}
    else:
        raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
    step.update(timeout=timeout_for(world), expect=None)  # every final report is recorded
    parameters = {"band": {"metric": "diff_drive"}} if mode == "band_dd" else {}
    return {
        "name": f"{world.name}_{mode}",
        "description": f"randomised sweep, {mode}: {world.world_dict()['description']}",
        "world": world_file,
        "profile": "hilare2",
        "start": {"x": x, "y": y, "theta": theta},
        "seed": world.seed,
        "modules": modules,
        "parameters": parameters,
        "script": [step],
        "expect": {"no_collision": True, "min_clearance": 0.0,
                   "end_pose": {"x": world.goal[0], "y": world.goal[1],
                                "tolerance": GOAL_TOLERANCE}},
    }


_COLLISIONS = re.compile(r"^(\d+) collision")
_CLEARANCE = re.compile(r"^min (\S+) m")
_END = re.compile(r"^\(([-\d.eE+]+), ([-\d.eE+]+), ([-\d.eE+]+)\), ([-\d.eE+]+) m off")


def _measures(result: Any) -> tuple[int, float, float, Optional[list[float]]]:
    """Collisions, min clearance, end error and end pose from the result's checks (the
    runner keeps them only in the checks' text)."""
    collisions, clearance, error = -1, math.nan, math.nan
    end: Optional[list[float]] = None
    for check in result.checks:
        if check.name == "no collision" and (m := _COLLISIONS.match(check.detail)):
            collisions = int(m.group(1))
        elif check.name == "clearance" and (m := _CLEARANCE.match(check.detail)):
            clearance = float(m.group(1))
        elif check.name == "end pose" and (m := _END.match(check.detail)):
            end = [float(m.group(i)) for i in (1, 2, 3)]
            error = float(m.group(4))
    return collisions, clearance, error, end


def run_one(world: SweepWorld, mode: str, workdir: Path,
            printer: Optional[Callable[[str], None]] = None) -> RunRecord:
    """Run ``world`` in ``mode``; the world and scenario files are written to ``workdir``."""
    world_file = world.write(workdir / f"{world.name}.world.yaml")
    data = scenario_dict(world, str(world_file.resolve()), mode)
    (workdir / f"{data['name']}.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    common: dict[str, Any] = {
        "seed": world.seed, "mode": mode, "plan": world.plan,
        "path_length": round(world.path_length, 3),
        "door": None if world.door is None else world.door.width,
        "unknown_boxes": sum(not b.known for b in world.boxes), "timeout": timeout_for(world)}
    began = time.monotonic()
    try:
        result = run_scenario(load_scenario(data), printer=printer)
    except Exception as exc:  # a run that could not be made at all: recorded, exit 2
        return RunRecord(**common, report="EXCEPTION",
                         detail=f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}",
                         outcome="EXCEPTION", success=False, collisions=-1,
                         min_clearance=math.nan, end_error=math.nan, end_pose=None,
                         sim_time=0.0, wall_time=time.monotonic() - began)
    step = result.steps[0]
    collisions, clearance, error, end = _measures(result)
    if step.report == "OK":
        success = error <= GOAL_TOLERANCE
        outcome = "OK" if success else "OK_OFF_GOAL"
    else:
        success, outcome = False, step.report
    return RunRecord(**common, report=step.report, detail=step.detail, outcome=outcome,
                     success=success, collisions=collisions, min_clearance=clearance,
                     end_error=error, end_pose=end, sim_time=round(result.sim_time, 2),
                     wall_time=round(result.wall_time, 2))


def summarise(records: Sequence[RunRecord], modes: Sequence[str]) -> dict[str, Any]:
    """Success rate, failure reports, clearances and collisions, per mode and overall."""
    per_mode: dict[str, Any] = {}
    for mode in modes:
        runs = [r for r in records if r.mode == mode]
        if not runs:
            continue
        ok = [r for r in runs if r.success]
        failed = [r for r in runs if not r.success]
        measured = [r for r in runs if math.isfinite(r.min_clearance)]
        lowest = min(measured, key=lambda r: r.min_clearance) if measured else None
        per_mode[mode] = {
            "runs": len(runs), "successes": len(ok),
            "success_rate": round(len(ok) / len(runs), 4),
            "outcomes": dict(Counter(r.outcome for r in runs).most_common()),
            "by_plan": {plan: {"runs": sum(r.plan == plan for r in runs),
                               "successes": sum(r.plan == plan and r.success for r in runs)}
                        for plan in sorted({r.plan for r in runs})},
            "failures": [{"seed": r.seed, "outcome": r.outcome, "detail": r.detail[:300],
                          "end_error": r.end_error} for r in failed],
            "min_clearance": None if lowest is None else lowest.min_clearance,
            "min_clearance_seed": None if lowest is None else lowest.seed,
            "collisions": sum(max(r.collisions, 0) for r in runs),
            "colliding_seeds": [r.seed for r in runs if r.collisions > 0],
            "max_end_error_ok": max((r.end_error for r in ok), default=None),
            "sim_time": round(sum(r.sim_time for r in runs), 2),
            "wall_time": round(sum(r.wall_time for r in runs), 2),
        }
    return {
        "runs": len(records),
        "successes": sum(r.success for r in records),
        "success_rate": round(sum(r.success for r in records) / len(records), 4)
        if records else None,
        "collisions": sum(max(r.collisions, 0) for r in records),
        "colliding_runs": [f"{r.seed}/{r.mode}" for r in records if r.collisions > 0],
        "errors": [f"{r.seed}/{r.mode}" for r in records if r.outcome == "EXCEPTION"
                   or r.collisions < 0],
        "min_clearance": min((r.min_clearance for r in records
                              if math.isfinite(r.min_clearance)), default=None),
        "modes": per_mode,
    }


HEADER = (f"{'seed':>4} {'mode':<10} {'plan':<13} {'L[m]':>5} {'door':>5} {'unk':>3} "
          f"{'outcome':<14} {'clear[m]':>8} {'coll':>4} {'end[m]':>6} {'sim[s]':>7} "
          f"{'wall[s]':>7}")


def row(r: RunRecord) -> str:
    """One line of the per-run table."""
    door = "-" if r.door is None else f"{r.door:.2f}"
    return (f"{r.seed:>4} {r.mode:<10} {r.plan:<13} {r.path_length:>5.2f} {door:>5} "
            f"{r.unknown_boxes:>3} {r.outcome:<14} {r.min_clearance:>8.3f} {r.collisions:>4} "
            f"{r.end_error:>6.3f} {r.sim_time:>7.1f} {r.wall_time:>7.1f}")


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as text."""
    lines = ["summary:"]
    for mode, s in summary["modes"].items():
        outcomes = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items())
        clear = "n/a" if s["min_clearance"] is None else (
            f"{s['min_clearance']:.3f} m (seed {s['min_clearance_seed']})")
        lines.append(f"  {mode}: {s['successes']}/{s['runs']} succeeded "
                     f"({100 * s['success_rate']:.0f} %); outcomes: {outcomes}; "
                     f"min clearance {clear}; collisions {s['collisions']}"
                     f"{' at seeds ' + str(s['colliding_seeds']) if s['colliding_seeds'] else ''}"
                     f"; {s['sim_time']:.0f} s simulated in {s['wall_time']:.0f} s")
        plans = ", ".join(f"{k} {v['successes']}/{v['runs']}" for k, v in s["by_plan"].items())
        lines.append(f"    by plan: {plans}")
        for f in s["failures"]:
            first = f["detail"].splitlines()[0] if f["detail"] else ""
            lines.append(f"    seed {f['seed']}: {f['outcome']} - {first[:160]}")
    total = summary["collisions"]
    lines.append(f"  total: {summary['successes']}/{summary['runs']} succeeded, "
                 f"{total} collision(s)"
                 f"{' in ' + ', '.join(summary['colliding_runs']) if total else ''}"
                 f"{'; errors: ' + ', '.join(summary['errors']) if summary['errors'] else ''}")
    return "\n".join(lines)


def run_sweep(seeds: Sequence[int], modes: Sequence[str], preset: str = "full",
              out: Optional[Path] = None, keep: Optional[Path] = None,
              printer: Callable[[str], None] = print, verbose: bool = False,
              command: str = "") -> dict[str, Any]:
    """Run every seed in every mode; the whole result (``runs``, ``summary``, ``worlds``) is
    returned and, with ``out``, written as JSON (after every run, so an interrupted sweep
    keeps what it did)."""
    for mode in modes:
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
    began = time.monotonic()
    records: list[RunRecord] = []
    worlds: dict[str, Any] = {}
    document: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="hilare_sweep_") as tmp:
        workdir = keep if keep is not None else Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        printer(HEADER)
        for seed in seeds:
            world = generate(seed, preset)
            worlds[str(seed)] = world.summary()
            for mode in modes:
                record = run_one(world, mode, workdir,
                                 printer=(lambda line: printer("      " + line)) if verbose
                                 else None)
                records.append(record)
                printer(row(record))
                document = _jsonable({
                    "command": command, "preset": preset, "seeds": list(seeds),
                    "modes": list(modes), "goal_tolerance": GOAL_TOLERANCE,
                    "wall_time": round(time.monotonic() - began, 1),
                    "summary": summarise(records, modes),
                    "runs": [asdict(r) for r in records],
                    "worlds": worlds,
                    "scenarios": str(keep) if keep is not None else None,
                })
                if out is not None:
                    out.write_text(json.dumps(document, indent=1, allow_nan=False))
    printer(format_summary(document["summary"]))
    printer(f"  wall time {document['wall_time']:.0f} s")
    return document


def _jsonable(value: Any) -> Any:
    """NaN and infinities as None (strict JSON), recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_jsonable(v) for v in value]
    return value


def exit_status(summary: dict[str, Any]) -> int:
    """1 when any run collided, 2 when a run could not be made, else 0."""
    if summary["collisions"] > 0:
        return 1
    return 2 if summary["errors"] else 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The sweep's command line (``scripts/sweep.py``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-19", help="e.g. 0-19 or 1,4,9 (default 0-19)")
    parser.add_argument("--modes", default=",".join(DEFAULT_MODES),
                        help=f"comma-separated, of {', '.join(MODES)} "
                             f"(default {','.join(DEFAULT_MODES)})")
    parser.add_argument("--preset", default="full", choices=sorted(PRESETS),
                        help="world sizes: full (rooms 7-11 m, goals 4-9 m) or short (~3 m)")
    parser.add_argument("--out", type=Path, default=Path("sweep.json"),
                        help="the JSON file written (default sweep.json)")
    parser.add_argument("--keep", type=Path, default=None,
                        help="directory to keep each run's world and scenario files in "
                             "(replay one with `scripts/hilare scenario run FILE`)")
    parser.add_argument("-v", "--verbose", action="store_true", help="print each run's steps")
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        parser.error(str(exc))
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        parser.error(f"unknown mode(s) {bad}; modes: {', '.join(MODES)}")
    command = " ".join(["scripts/sweep.py", *(argv if argv is not None else sys.argv[1:])])
    document = run_sweep(seeds, modes, args.preset, out=args.out, keep=args.keep,
                         verbose=args.verbose, command=command)
    print(f"  written to {args.out}")
    status = exit_status(document["summary"])
    if status == 1:
        print("  FAILED: collisions in " + ", ".join(document["summary"]["colliding_runs"]))
    elif status == 2:
        print("  FAILED: runs not made: " + ", ".join(document["summary"]["errors"]))
    return status
