#!/usr/bin/env python3
"""ir-sim side of the comparison in ``scripts/bench_models.py`` (run with ``.venv-bench``).

Run by ``bench_models.py`` as ``.venv-bench/bin/python scripts/bench_irsim.py SPEC OUT``, never
in the project venv (ir-sim and its dependencies live only in ``.venv-bench``, made by
``scripts/setup_bench_irsim.sh``). It imports neither ROS nor the project.

Method. ``SPEC`` (JSON, written by the parent) holds a world as obstacles (vertex lists; open
chains become ir-sim ``linestring`` obstacles, closed ones ``polygon`` obstacles, all static),
the robot (rectangle footprint, diff-drive kinematics, start pose, speed limits) and a 2-D
lidar (``lidar2d``: field of view, beam count, range limits, mount offset, no noise). The child
writes the ir-sim YAML world to a temporary file and builds the environment headless
(``irsim.make(..., display=False, headless=True)``: no figure, no rendering). Then:

* **scan**: ``robot.lidar.step(state)`` (broad phase on ir-sim's STRtree of the objects, exact
  ray casting against the obstacle edges) from the start pose, ``scan_reps`` times in
  ``blocks`` blocks after a warm-up; every sample is returned, so the parent takes the
  percentiles;
* **real-time factor**: ``env.step([v, w])`` (kinematics, collision check, lidar, status) for
  ``steps`` steps of ``step_time`` with a constant circle command (render off), ``blocks``
  times from a fresh environment; the factor is simulated seconds per wall second of a block,
  the best block is reported as well as the median.

OUT receives ``{"version", "scan_s": [...], "step_s": [...], "rtf": [...], "first_scan": [...],
"collided": bool}``, or ``{"error": "..."}`` when ir-sim cannot be imported or run.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

os.environ.setdefault("MPLBACKEND", "Agg")  # headless: never try Tk or Qt

import numpy as np
import yaml

JsonDict = dict[str, Any]
WARMUP = 20


def world_yaml(spec: JsonDict) -> JsonDict:
    """The ir-sim world (YAML mapping) of ``spec``."""
    robot = spec["robot"]
    lidar = spec["lidar"]
    obstacles = []
    for obs in spec["obstacles"]:
        shape = "polygon" if obs["closed"] else "linestring"
        obstacles.append({"shape": {"name": shape, "vertices": obs["points"]},
                          "state": [0.0, 0.0, 0.0]})
    xmin, ymin, xmax, ymax = spec["bounds"]
    return {
        "world": {
            "height": float(ymax - ymin), "width": float(xmax - xmin),
            "offset": [float(xmin), float(ymin)],
            "step_time": float(spec["step_time"]), "sample_time": float(spec["step_time"]),
            "collision_mode": "stop",
        },
        "robot": [{
            "kinematics": {"name": "diff"},
            "shape": {"name": "rectangle", "length": robot["length"], "width": robot["width"]},
            "state": list(robot["start"]),
            "vel_max": [robot["v_max"], robot["w_max"]],
            "vel_min": [-robot["v_max"], -robot["w_max"]],
            "sensors": [{
                "name": "lidar2d", "range_min": lidar["range_min"],
                "range_max": lidar["range_max"], "angle_range": lidar["angle_range"],
                "number": lidar["number"], "offset": lidar["offset"], "noise": False,
            }],
        }],
        "obstacle": obstacles,
    }


def make_env(path: Path) -> Any:
    """A headless ir-sim environment of the world file ``path``."""
    import irsim

    return irsim.make(str(path), display=False, headless=True, log_level="ERROR")


def run(spec: JsonDict) -> JsonDict:
    """Every measure of the module docstring."""
    from importlib import metadata

    result: JsonDict = {"version": metadata.version("ir-sim")}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_world.yaml"
        path.write_text(yaml.safe_dump(world_yaml(spec)))
        env = make_env(path)
        lidar = env.robot.lidar
        state = np.array(env.robot.state[0:3], dtype=float)
        lidar.step(state)
        result["first_scan"] = [float(x) for x in lidar.get_scan()["ranges"]]
        scan_s: list[float] = []
        blocks = int(spec["blocks"])
        per_block = max(1, int(spec["scan_reps"]) // blocks)
        for _ in range(WARMUP):
            lidar.step(state)
        for _ in range(blocks):
            for _ in range(per_block):
                t0 = time.perf_counter()
                lidar.step(state)
                scan_s.append(time.perf_counter() - t0)
        result["scan_s"] = scan_s
        env.end(0)

        steps = int(spec["steps"])
        v, w = spec["command"]
        rtf: list[float] = []
        step_s: list[float] = []
        collided = False
        for _ in range(blocks):
            env = make_env(path)
            env.step([v, w])  # first step outside the timing (lazy set-up)
            t0 = time.perf_counter()
            for _ in range(steps):
                s0 = time.perf_counter()
                env.step([v, w])
                step_s.append(time.perf_counter() - s0)
            wall = time.perf_counter() - t0
            rtf.append(steps * float(spec["step_time"]) / wall)
            collided = collided or bool(env.robot.collision)
            env.end(0)
        result.update(step_s=step_s, rtf=rtf, collided=collided)
    return result


def main(argv: list[str]) -> int:
    """``bench_irsim.py SPEC OUT``."""
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    spec = json.loads(Path(argv[1]).read_text())
    try:
        result = run(spec)
    except Exception as exc:
        result = {"error": f"{type(exc).__name__}: {exc}",
                  "traceback": traceback.format_exc()[-2000:]}
    Path(argv[2]).write_text(json.dumps(result))
    return 0 if "error" not in result else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
