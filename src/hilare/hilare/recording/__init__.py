"""Recording runs as rosbag2-style directories (ARCHITECTURE §7): ``metadata.yaml`` plus one MCAP
file with the ``ros2`` profile, ``ros2msg`` schemas, CDR payloads and offered QoS per channel."""

from hilare.recording.bag_info import BagInfo, BagInfoError, read_bag_info
from hilare.recording.recorder import Recorder, RecordingError
from hilare.recording.schema import SchemaError, message_definition

__all__ = [
    "BagInfo",
    "BagInfoError",
    "Recorder",
    "RecordingError",
    "SchemaError",
    "message_definition",
    "read_bag_info",
]
