"""The command stage's last step: the reference of the execution controller (§7.3) turned into
(v, ω) by a tracking law, and the law's gains as the node's parameter gives them."""

from __future__ import annotations

import math

import numpy as np

from hilare.models.geometry import Pose2D, wrap_angle


def tracking_command(ref: np.ndarray, v_ref: float, w_ref: float, pose: Pose2D,
                     gains: tuple[float, float, float]) -> tuple[float, float]:
    """Kanayama's tracking law (Kanayama et al. 1990; the harness of this package): feedback on
    the reference error expressed in the robot frame, added to the reference speeds."""
    kx, ky, kth = gains
    dx, dy = float(ref[0]) - pose.x, float(ref[1]) - pose.y
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    ex, ey = c * dx + s * dy, -s * dx + c * dy
    eth = wrap_angle(float(ref[2]) - pose.theta)
    v = v_ref * math.cos(eth) + kx * ex
    w = w_ref + v_ref * (ky * ey + kth * math.sin(eth))
    return v, w


def parse_gains(text: str) -> tuple[float, float, float]:
    """``"k_x,k_y,k_theta"`` as three finite non-negative floats.

    Raises:
        ValueError: not three finite values >= 0.
    """
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise ValueError(f"tracking_gains must be three numbers, got {text!r}") from exc
    if len(values) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in values):
        raise ValueError(f"tracking_gains must be three finite values >= 0, got {text!r}")
    return values[0], values[1], values[2]
