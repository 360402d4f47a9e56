"""The hand-made wire form of sensor_msgs/Range agrees with rclpy's serialisation both ways."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Range

from hilare.genom.conversions import RangeEncoder, range_from_cdr

FRAMES = ["", "s", "ab", "abc", "sonar_1", "sonar_12", "sonar_123", "base_link", "é_sonar"]
VALUES = [0.0, 0.35, 1.5, 4.999, 1e-30, math.inf, -math.inf, 3.0e38]


def _range_msg(sec: int, nanosec: int, frame: str, value: float) -> Range:
    msg = Range()
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nanosec
    msg.header.frame_id = frame
    msg.radiation_type = Range.ULTRASOUND
    msg.field_of_view = 0.4363
    msg.min_range = 0.1
    msg.max_range = 5.0
    msg.range = value
    msg.variance = 0.25
    return msg


def test_encoded_ranges_deserialise_to_the_same_message() -> None:
    encoder = RangeEncoder(Range.ULTRASOUND, 0.4363, 0.1, 5.0, variance=0.25)
    for frame in FRAMES:
        for value in VALUES:
            data = encoder.encode(12, 345_678_901, frame, value)
            by_rclpy = serialize_message(_range_msg(12, 345_678_901, frame, value))
            assert deserialize_message(data, Range) == deserialize_message(by_rclpy, Range)
            assert len(data) == len(by_rclpy)


def test_serialised_ranges_decode_to_their_stamp_frame_and_float32_range() -> None:
    rng = np.random.default_rng(7)
    for frame in FRAMES:
        for value in [*VALUES, float("nan"), *rng.uniform(0.0, 5.0, 5).tolist()]:
            sec, nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
            reading = range_from_cdr(serialize_message(_range_msg(sec, nanosec, frame, value)))
            assert reading is not None
            assert (reading.sec, reading.nanosec, reading.frame_id) == (sec, nanosec, frame)
            expected = float(np.float32(value))
            assert reading.range == expected or (math.isnan(expected)
                                                 and math.isnan(reading.range))


def test_a_sample_that_is_not_little_endian_cdr_is_left_to_rclpy() -> None:
    data = serialize_message(_range_msg(1, 2, "sonar_3", 1.0))
    assert range_from_cdr(b"\x00\x00" + data[2:]) is None  # big-endian CDR
    assert range_from_cdr(b"\x00\x07" + data[2:]) is None  # XCDR2


def test_a_truncated_sample_raises() -> None:
    data = serialize_message(_range_msg(1, 2, "sonar_3", 1.0))
    with pytest.raises(struct.error):
        range_from_cdr(data[:20])
