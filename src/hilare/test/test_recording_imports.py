"""The ROS-free parts of hilare.recording import without rclpy (the recorder loads lazily)."""

from __future__ import annotations

import subprocess
import sys


def test_reading_tools_do_not_load_rclpy() -> None:
    code = (
        "import sys\n"
        "import hilare.recording, hilare.recording.bag_info, hilare.recording.schema\n"
        "import hilare.recording.replay_options, hilare.recording.playback\n"
        "import hilare.recording.bag_source, hilare.recording.playback_clock\n"
        "print('rclpy' in sys.modules)\n"
        "from hilare.recording import Recorder\n"
        "print('rclpy' in sys.modules, Recorder.__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout.split("\n")
    assert out[0] == "False"
    assert out[1] == "True Recorder"
