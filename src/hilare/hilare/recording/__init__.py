"""Recording runs as rosbag2-style directories (ARCHITECTURE §7): ``metadata.yaml`` plus one MCAP
file with the ``ros2`` profile, ``ros2msg`` schemas, CDR payloads and offered QoS per channel.

The recorder (rclpy) is loaded on first use, so that the ROS-free parts (info, schemas, the
replay's options, clock and bag reading) import without rclpy.
"""

from importlib import import_module
from typing import Any

from hilare.recording.bag_info import BagInfo, BagInfoError, read_bag_info
from hilare.recording.schema import SchemaError, message_definition

_LAZY = {"Recorder": "hilare.recording.recorder", "RecordingError": "hilare.recording.recorder"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hilare.recording' has no attribute {name!r}")


__all__ = [
    "BagInfo",
    "BagInfoError",
    "Recorder",
    "RecordingError",
    "SchemaError",
    "message_definition",
    "read_bag_info",
]
