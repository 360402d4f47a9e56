"""Robot profiles and the footprint collision checks, without ROS."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from hilare.models.collision import clearance, collides, footprint_at
from hilare.models.geometry import Pose2D
from hilare.models.robot import (
    PROFILES_DIR,
    available_profiles,
    hilare2_sonar_layout,
    load_profile,
)
from hilare.models.world import World

# -- profiles ----------------------------------------------------------------------------------


def test_hilare2_profile_has_the_reconstructed_sonar_ring_and_laser() -> None:
    p = load_profile("hilare2")
    assert p.footprint.shape == (4, 2)
    assert np.ptp(p.footprint[:, 0]) == pytest.approx(0.90)
    assert np.ptp(p.footprint[:, 1]) == pytest.approx(0.75)
    assert (p.v_max, p.w_max, p.a_max, p.alpha_max) == (0.4, 0.8, 0.3, 0.6)
    assert p.odometry.ideal
    faces = p.faces()
    assert faces["front"] == (27, 28, 29, 30, 31, 32, 1, 2)
    assert faces["left"] == tuple(range(3, 11))
    assert faces["rear"] == tuple(range(11, 19))
    assert faces["right"] == tuple(range(19, 27))
    layout = {s.index: s for s in hilare2_sonar_layout()}
    for s in p.sonars:
        ref = layout[s.index]
        assert s.face == ref.face
        assert (s.mount.x, s.mount.y) == pytest.approx((ref.mount.x, ref.mount.y), abs=1e-4)
        assert s.mount.theta == pytest.approx(ref.mount.theta)
    assert p.sonar(31).mount.y == pytest.approx(0.0464, abs=1e-4)
    assert p.sonar(3).mount.theta == pytest.approx(math.pi / 2)
    assert p.laser.beam_count == 361
    assert p.laser.sigma == 0.015
    assert p.laser.angle_increment == pytest.approx(math.radians(0.5))
    assert p.sonar_model.cone_half_angle == pytest.approx(math.radians(15.0))
    assert p.sonar_model.period == 0.05
    assert p.limits.v_max == 0.4


def test_trailer_profile_keeps_the_base_and_takes_the_2003_limits() -> None:
    base, trailer = load_profile("hilare2"), load_profile("hilare2_trailer2003")
    assert (trailer.v_max, trailer.w_max, trailer.a_max, trailer.alpha_max) == (
        0.12, 0.15, 0.1, 0.1)
    assert trailer.name == "hilare2_trailer2003"
    assert trailer.sonars == base.sonars
    assert np.array_equal(trailer.footprint, base.footprint)
    drift = load_profile("hilare2_drift")
    assert not drift.odometry.ideal and drift.odometry.right_radius == 0.005
    assert set(available_profiles()) >= {"hilare2", "hilare2_trailer2003", "hilare2_drift"}


def test_corner_sensors_can_be_turned() -> None:
    layout = {s.index: s for s in hilare2_sonar_layout(corner_yaw=math.radians(45.0))}
    assert layout[3].mount.theta == pytest.approx(math.radians(135.0))
    assert layout[26].mount.theta == pytest.approx(math.radians(-135.0))
    assert layout[4].mount.theta == pytest.approx(math.radians(90.0))


def base_dict() -> dict[str, Any]:
    with open(PROFILES_DIR / "hilare2.yaml", encoding="utf-8") as fh:
        data: dict[str, Any] = yaml.safe_load(fh)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(speed=1.0), r"unknown key\(s\) speed"),
        (lambda d: d.pop("wheel_base"), r"missing key\(s\) wheel_base"),
        (lambda d: d.update(v_max=0.0), "v_max must be > 0"),
        (lambda d: d.update(wheel_radius="big"), "wheel_radius must be a number"),
        (lambda d: d["sonar_model"].update(rays_per_cone=4), "odd integer"),
        (lambda d: d["sonar_model"].update(range_min=5.0), "range_min < range_max"),
        (lambda d: d["sonar_model"].update(cone_deg=5.0), r"sonar_model: unknown key\(s\) cone"),
        (lambda d: d["laser"].update(angle_increment_deg=0.7), "whole number of increments"),
        (lambda d: d["sonars"].append(dict(d["sonars"][0])), r"duplicate sonar indices \[27\]"),
        (lambda d: d["sonars"][0].pop("face"), r"sonars\[0\]: missing 'face'"),
        (lambda d: d.update(footprint=[[1, 1], [2, 1], [2, 2]]), "contain base_link"),
        (lambda d: d["odometry"].update(wheel_base_error=0.9), "wheel_base error"),
    ],
)
def test_malformed_profiles_are_refused_clearly(change: Any, message: str) -> None:
    data = copy.deepcopy(base_dict())
    change(data)
    with pytest.raises(ValueError, match=message):
        load_profile(data)


def test_profiles_extend_files_and_refuse_cycles(tmp_path: Path) -> None:
    (tmp_path / "slow.yaml").write_text("name: slow\nextends: hilare2\nv_max: 0.05\n")
    (tmp_path / "slower.yaml").write_text("extends: slow.yaml\nw_max: 0.1\n")
    slower = load_profile(tmp_path / "slower.yaml")
    assert (slower.name, slower.v_max, slower.w_max, slower.a_max) == ("slower", 0.05, 0.1, 0.3)
    assert len(slower.sonars) == 32
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    with pytest.raises(ValueError, match="cycle"):
        load_profile(tmp_path / "a.yaml")
    with pytest.raises(FileNotFoundError, match="shipped"):
        load_profile("no_such_robot")


# -- collision ---------------------------------------------------------------------------------

PROFILE = load_profile("hilare2")  # 0.90 × 0.75 rectangle centred on base_link


def world_of(*obstacles: dict[str, Any]) -> World:
    return World.from_yaml({"obstacles": list(obstacles)})


def test_footprint_follows_the_pose() -> None:
    fp = footprint_at(PROFILE, Pose2D(1.0, 2.0, math.pi / 2))
    assert fp.area == pytest.approx(0.675)
    assert fp.bounds == pytest.approx((1.0 - 0.375, 2.0 - 0.45, 1.0 + 0.375, 2.0 + 0.45))


def test_clearance_matches_hand_computed_distances() -> None:
    wall = world_of({"type": "segment", "points": [[1.0, -5.0], [1.0, 5.0]]})
    assert clearance(PROFILE, Pose2D(), wall) == pytest.approx(0.55)
    assert clearance(PROFILE, Pose2D(0.0, 0.0, math.pi / 2), wall) == pytest.approx(0.625)
    # a wall end off the corner (0.45, 0.375): the nearest points are corner and wall end
    stub = world_of({"type": "segment", "points": [[1.0, 1.0], [1.0, 1.5]]})
    assert clearance(PROFILE, Pose2D(), stub) == pytest.approx(math.hypot(0.55, 0.625))
    # turned by 45°: the farthest corner reaches x = max(x cos 45° − y sin 45°)
    corner_x = max(PROFILE.footprint @ np.array([math.cos(math.pi / 4), -math.sin(math.pi / 4)]))
    assert clearance(PROFILE, Pose2D(0.0, 0.0, math.pi / 4), wall) == pytest.approx(1.0 - corner_x)
    assert not collides(PROFILE, Pose2D(), wall)
    assert collides(PROFILE, Pose2D(), wall, margin=0.6)
    assert not collides(PROFILE, Pose2D(), wall, margin=0.5)


def test_touching_overlapping_and_inside_a_solid_give_zero() -> None:
    box = {"name": "box", "type": "box", "center": [0.75, 0.0], "size": [0.6, 0.4]}
    touching = world_of(box)  # the box's west side is at x = 0.45, on the robot's front
    assert clearance(PROFILE, Pose2D(), touching) == 0.0
    assert collides(PROFILE, Pose2D(), touching)
    assert collides(PROFILE, Pose2D(0.2, 0.0, 0.0), touching)
    big = world_of({"type": "box", "center": [0.0, 0.0], "size": [3.0, 3.0]})
    assert clearance(PROFILE, Pose2D(), big) == 0.0  # inside a solid obstacle
    assert collides(PROFILE, Pose2D(), big)


def test_unknown_and_moving_obstacles() -> None:
    world = world_of(
        {"name": "ghost", "type": "box", "center": [1.0, 0.0], "size": [0.2, 0.2],
         "known": False},
        {"name": "cart", "type": "box", "center": [0.0, 3.0], "size": [0.2, 0.2],
         "velocity": [0.0, -0.5]},
    )
    assert clearance(PROFILE, Pose2D(), world) == pytest.approx(0.45)
    assert clearance(PROFILE, Pose2D(), world, known_only=True) == pytest.approx(2.525)
    # the cart's south side starts at y = 2.9 and comes at 0.5 m/s toward y = 0.375
    assert clearance(PROFILE, Pose2D(), world, t=4.0, known_only=True) == pytest.approx(0.525)
    assert not collides(PROFILE, Pose2D(), world, t=5.0, known_only=True)
    assert collides(PROFILE, Pose2D(), world, t=5.1, known_only=True)
    assert clearance(PROFILE, Pose2D(), World([])) == math.inf
    assert not collides(PROFILE, Pose2D(), World([]))
