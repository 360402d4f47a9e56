"""Avoid's laser memory: geometry gone behind the laser's line, re-expressed with odometry."""

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare_avoid.memory import CELL, LaserMemory

NONE = np.zeros((0, 2))


def _memory(duration: float = 5.0) -> LaserMemory:
    return LaserMemory(duration=duration, radius=1.5, line_x=0.4, reach=8.0)


def test_a_jamb_seen_ahead_is_given_back_once_it_is_beside_the_robot() -> None:
    memory = _memory()
    # at the origin facing +x, the laser sees a wall end (a jamb) 1 m ahead, 0.7 m to the right
    jamb = np.array([[1.0, -0.7, 1.0, -2.0]])
    memory.remember(0.0, Pose2D(0.0, 0.0, 0.0), jamb, NONE)
    assert memory.behind(Pose2D(0.0, 0.0, 0.0), 0.1).size == 0  # ahead: the scan's business
    # 1.2 m on, the jamb is beside the axle (x = -0.2), its part within the radius given back
    beside = memory.behind(Pose2D(1.2, 0.0, 0.0), 4.0)
    assert beside.size and np.allclose(beside[:, 0], -0.2)
    assert beside[:, 1].max() == pytest.approx(-0.7) and np.all(np.hypot(*beside.T) <= 1.5)
    # one point per cell: the same geometry seen again is not counted twice
    memory.remember(0.1, Pose2D(0.0, 0.0, 0.0), jamb, NONE)
    assert len(memory.behind(Pose2D(1.2, 0.0, 0.0), 4.0)) == len(beside)
    # turned by 90° on the spot there: the wall runs straight back from x = -0.7, 0.2 m left
    turned = memory.behind(Pose2D(1.2, 0.0, math.pi / 2), 4.5)
    assert turned.size and np.allclose(turned[:, 1], 0.2)
    assert turned[:, 0].max() == pytest.approx(-0.7, abs=CELL)
    # forgotten after the duration
    assert memory.behind(Pose2D(1.2, 0.0, 0.0), 5.2).size == 0 and len(memory) == 0


def test_a_scan_that_no_longer_sees_an_obstacle_clears_it() -> None:
    memory = _memory()
    box = np.array([[1.0, -0.2, 1.0, 0.2]])
    memory.remember(0.0, Pose2D(0.0, 0.0, 0.0), box, NONE)
    assert len(memory) > 0
    memory.remember(0.1, Pose2D(0.0, 0.0, 0.0), np.zeros((0, 4)), NONE)  # it went away
    assert len(memory) == 0
    assert memory.behind(Pose2D(1.5, 0.0, 0.0), 0.2).size == 0


def test_points_come_back_ordered_by_bearing_and_a_clock_jump_resets() -> None:
    memory = _memory()
    wall = np.array([[1.0, -1.0, 1.0, 1.0]])
    memory.remember(0.0, Pose2D(0.0, 0.0, 0.0), wall, NONE)
    points = memory.behind(Pose2D(1.5, 0.0, 0.0), 1.0)
    bearings = np.arctan2(points[:, 1], points[:, 0])
    assert np.all(np.diff(bearings) >= 0.0)
    memory.remember(0.5, Pose2D(0.0, 0.0, 0.0), np.zeros((0, 4)), np.array([[-1.0, 0.0]]))
    memory.remember(0.2, Pose2D(0.0, 0.0, 0.0), np.zeros((0, 4)), NONE)  # a replay loop
    assert len(memory) == 0
    off = _memory(duration=0.0)
    off.remember(0.0, Pose2D(0.0, 0.0, 0.0), wall, NONE)
    assert len(off) == 0
    with pytest.raises(ValueError, match="radius"):
        LaserMemory(duration=1.0, radius=math.nan, line_x=0.4, reach=8.0)


def test_safety_points_bind_the_braking_constraints_but_add_no_force() -> None:
    from dataclasses import replace

    from hilare.models.robot import load_profile
    from hilare_avoid.obstacles import ObstacleSet
    from hilare_avoid.params import AvoidParams
    from hilare_avoid.rtcam import ForceField

    field = ForceField(AvoidParams(), load_profile("hilare2"), adaptive_clearance=False)
    empty = ObstacleSet.from_arrays()
    # a jamb 5 cm outside the rear-left corner of the body
    body = field.body
    jamb = np.array([[-body.back + 0.02, body.half_width + 0.05]])
    remembered = replace(empty, safety_points=jamb)
    free, guarded = field.repulsion(empty, 0.0), field.repulsion(remembered, 0.0)
    assert np.array_equal(guarded.force, free.force) and guarded.torque == free.torque
    assert free.gaps.size == 0 and guarded.gaps.size == 1
    assert guarded.gaps[0] == pytest.approx(0.05, abs=1e-9)
    # turning right on the spot swings that corner into the jamb: the filter refuses it
    _, w_free, _ = field.safety_filter(0.0, -0.8, free, 0.0, -0.5, 0.05)
    _, w_safe, _ = field.safety_filter(0.0, -0.8, guarded, 0.0, -0.5, 0.05)
    assert w_free < -0.5 and w_safe > w_free


def test_a_jamb_tip_beside_the_laser_line_is_kept_while_the_beams_graze_past_it() -> None:
    # Sweep seed 26: a door jamb seen ahead came to lie just in front of the laser's line,
    # where the 180° scan's edge beams run along the wall and hit it only farther on; taking
    # the whole half-plane ahead as seen forgot the tip, and the rear corner swept into it.
    memory = _memory()
    tip = np.array([1.0, -0.6])
    wall = np.array([[*tip, 1.0, -2.0]])  # the jamb, running away to the right
    memory.remember(0.0, Pose2D(0.0, 0.0, 0.0), wall, NONE)
    # 0.59 m on the tip is 1 cm ahead of the line (0.6 m off, bearing -89°); the beam at -89.5°
    # meets the wall's line 1.15 m from the laser: the scan shows the wall from there only
    step = 0.59
    laser_x = 0.4 - 1e-3  # the scan's geometry as Laser gives it, in the robot frame
    grazing = np.array([[laser_x + 0.01, -1.15, laser_x + 0.01, -2.0]])
    memory.remember(0.1, Pose2D(step, 0.0, 0.0), grazing, NONE)
    # 0.7 m farther the tip is beside the rear half of the body: it must come back
    here = Pose2D(1.3, 0.0, 0.0)
    kept = memory.behind(here, 0.2)
    expected = here.inverse().transform_points(tip[None])[0]
    assert kept.size and np.min(np.hypot(*(kept - expected).T)) <= CELL


def test_only_a_scan_whose_beams_pass_a_cell_clears_it() -> None:
    memory = _memory()
    wall = np.array([[2.0, -0.32, 2.0, 0.28]])  # 1.6 m ahead of the laser
    memory.remember(0.0, Pose2D(0.0, 0.0, 0.0), wall, NONE)
    n = len(memory)
    # a box now stands between laser and wall: the wall is occluded, not gone
    box = np.array([[1.0, -0.5, 1.0, 0.5]])
    memory.remember(0.1, Pose2D(0.0, 0.0, 0.0), box, NONE)
    assert len(memory) > n
    behind_box = Pose2D(2.4, 0.0, 0.0)
    assert np.any(np.isclose(memory.behind(behind_box, 0.2)[:, 0], -0.4))
    # the box gone and the wall gone too: beams reach past both, everything is forgotten
    memory.remember(0.2, Pose2D(0.0, 0.0, 0.0), np.zeros((0, 4)), NONE)
    assert len(memory) == 0
    # a wall seen edge-on through a single point in its direction: the point occludes it
    memory.remember(0.3, Pose2D(0.0, 0.0, 0.0), wall, NONE)
    memory.remember(0.4, Pose2D(0.0, 0.0, 0.0), np.zeros((0, 4)), np.array([[1.0, 0.0]]))
    assert np.any(np.isclose(memory.behind(behind_box, 0.5)[:, 0], -0.4))


def test_seen_free_needs_the_whole_bearing_window_inside_the_field() -> None:
    from hilare_avoid.memory import FREE_MARGIN, seen_free

    # laser frame: ahead, on the edge of the field, behind, out of reach
    cells = np.array([[1.0, 0.0], [FREE_MARGIN / 2, 1.0], [0.1, 1.0], [-0.5, 0.0], [9.0, 0.0]])
    free = seen_free(cells, np.zeros((0, 4)), NONE, reach=8.0)
    assert free.tolist() == [True, False, True, False, False]
    # a hit at the cell's own range keeps it (seen again, not gone); beyond it does not
    assert not seen_free(cells[:1], np.zeros((0, 4)), np.array([[1.0 + FREE_MARGIN / 2, 0.0]]),
                         reach=8.0)[0]
    assert seen_free(cells[:1], np.zeros((0, 4)), np.array([[1.2, 0.0]]), reach=8.0)[0]
