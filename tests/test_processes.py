"""Modules in their own processes, as on the robot: the same replies across processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COUNTER = ROOT / "install" / "hilare" / "lib" / "hilare" / "counter"


def test_demo_against_a_counter_in_another_process() -> None:
    module = subprocess.Popen(
        [sys.executable, str(COUNTER)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, env=dict(os.environ),
    )
    try:
        demo = subprocess.run(
            [sys.executable, "-m", "hilare.cli", "demo-framework", "--connect"],
            capture_output=True, text=True, timeout=90, env=dict(os.environ), check=False,
        )
        assert demo.returncode == 0, demo.stdout + demo.stderr
        assert "every expectation met" in demo.stdout
        assert "interrupted by count_to#" in demo.stdout
    finally:
        module.send_signal(signal.SIGINT)
        try:
            out, _ = module.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            module.kill()
            out, _ = module.communicate()
    assert module.returncode == 0, out  # Ctrl-C is a clean shutdown
