"""The command stage's tracking law and its gains (no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare_band.tracking import parse_gains, tracking_command


def test_tracking_passes_the_reference_speeds_on_zero_error_and_corrects_a_lag() -> None:
    gains = (2.0, 8.0, 3.0)
    v, w = tracking_command(np.array([1.0, 0.0, 0.0]), 0.3, 0.1, Pose2D(1.0, 0.0, 0.0), gains)
    assert (v, w) == pytest.approx((0.3, 0.1))
    v_lag, _ = tracking_command(np.array([1.1, 0.0, 0.0]), 0.3, 0.0, Pose2D(1.0, 0.0, 0.0),
                                gains)
    assert v_lag == pytest.approx(0.3 + 2.0 * 0.1)
    _, w_left = tracking_command(np.array([1.0, 0.1, 0.0]), 0.3, 0.0, Pose2D(1.0, 0.0, 0.0),
                                 gains)
    assert w_left > 0.0  # the reference is to the left: turn left


@pytest.mark.parametrize("text", ["1,2", "1,2,x", "1,2,-3", "1,2,nan"])
def test_bad_tracking_gains_are_refused_with_a_message(text: str) -> None:
    with pytest.raises(ValueError, match="tracking_gains"):
        parse_gains(text)
