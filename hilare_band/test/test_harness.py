"""Closed loop: band, execution controller, command and an ideal diff-drive Hilare2."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare_band.bubble_band import BubbleBandParams, BubbleBandStatus
from hilare_band.metrics import DiffDriveMetric, ReedsSheppMetric

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import HarnessConfig, run_closed_loop

PROFILE = load_profile("hilare2")
START_GOAL = np.array([[1.5, 3.0, 0.0], [10.5, 3.0, 0.0]])  # the planner's straight line


def _world(box_y: float) -> World:
    """A 12 m × 6 m room, walls known; a 0.6 m box the planner does not know."""
    return World.from_dict({
        "name": "band_harness",
        "obstacles": [
            {"name": "south", "type": "segment", "points": [[0, 0], [12, 0]]},
            {"name": "east", "type": "segment", "points": [[12, 0], [12, 6]]},
            {"name": "north", "type": "segment", "points": [[12, 6], [0, 6]]},
            {"name": "west", "type": "segment", "points": [[0, 6], [0, 0]]},
            {"name": "crate", "type": "box", "center": [6.0, box_y], "size": [0.6, 0.6],
             "known": False},
        ],
    })


def _config(box_y: float, car_like: bool) -> HarnessConfig:
    if car_like:
        radius = 0.4  # a virtual turning radius: Hilare2 can follow any curvature
        metric = ReedsSheppMetric.for_profile(PROFILE, radius)
        params = BubbleBandParams.for_turning_radius(
            radius, influence_distance=1.5, blocked_cycles=60, path_spacing=0.05,
            heading_gain=1.0)
    else:
        metric = DiffDriveMetric.for_profile(PROFILE)
        params = BubbleBandParams(influence_distance=1.5, connection_margin=0.02,
                                  overlap_margin=0.1, path_spacing=0.05, blocked_cycles=60)
    return HarnessConfig(_world(box_y), PROFILE, metric, START_GOAL, params, START_GOAL[1],
                         detection_range=4.0, band_period=0.1, max_time=90.0)


@pytest.mark.parametrize("car_like", [True, False], ids=["reeds_shepp", "diff_drive"])
def test_unknown_box_beside_the_path_goal_reached_without_collision(car_like: bool) -> None:
    result = run_closed_loop(_config(box_y=4.4, car_like=car_like))
    assert result.revealed == 1  # the crate was seen on the way
    assert not result.collided
    assert result.reached, f"stopped at {result.final_pose} ({result.band_status})"
    assert result.min_clearance > 0.3
    assert result.max_tracking_error < 0.05
    # the band deformed away from the crate (it sits above the planner's line)
    near = result.trace[np.abs(result.trace[:, 0] - 6.0) < 0.5]
    assert near.size and near[:, 1].max() < 3.0 - 0.03
    assert BubbleBandStatus.DEFORMING in result.statuses


def test_unknown_box_across_the_path_blocks_the_band_and_the_robot_stops_safely() -> None:
    result = run_closed_loop(_config(box_y=3.2, car_like=True))
    assert result.revealed == 1
    assert not result.collided
    assert result.band_status is BubbleBandStatus.BLOCKED
    assert not result.reached
    assert math.hypot(*(result.final_pose[:2] - np.array([6.0, 3.2]))) > 1.0
