"""Laser and sonar models: REP-117 ranges, noise, cones, specular loss, rebound, firing modes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hilare.models.geometry import Pose2D
from hilare.models.raycast import cast
from hilare.models.robot import LaserSpec, SonarModelSpec, SonarSpec, load_profile
from hilare.models.sensors import SELECT, LaserModel, SonarRing, apply_range_limits
from hilare.models.world import SegmentSet, World

PROFILE = load_profile("hilare2")


def wall(x: float, smooth: bool = False, half: float = 20.0) -> SegmentSet:
    """A long wall x = const."""
    return SegmentSet.from_arrays([[x, -half]], [[x, half]], smooth=smooth)


def rotated(segs: SegmentSet, angle: float) -> SegmentSet:
    return segs.transformed(Pose2D(0.0, 0.0, angle))


# -- laser -------------------------------------------------------------------------------------


def test_laser_scan_has_361_float32_beams_with_rep117_infinities() -> None:
    laser = LaserModel(PROFILE.laser)
    assert laser.angles.shape == (361,)
    assert laser.angles[0] == pytest.approx(-math.pi / 2)
    assert laser.angles[-1] == pytest.approx(math.pi / 2)
    # the laser sits at x = 0.40: a short wall 0.05 m ahead (closer than range_min = 0.1)
    near = SegmentSet.from_arrays([[0.45, -0.005]], [[0.45, 0.005]])
    ranges, true_ranges = laser.scan(near, Pose2D(), np.random.default_rng(0))
    assert ranges.dtype == np.float32 and ranges.shape == (361,)
    assert true_ranges[180] == pytest.approx(0.05)
    seen = np.isfinite(true_ranges)
    assert 15 <= seen.sum() <= 30  # ±5.7° of beams see the short wall
    assert np.all(ranges[seen] == -np.inf)
    # nothing else within range_max: +inf
    assert np.all(ranges[~seen] == np.inf)


def test_laser_beyond_range_max_is_plus_inf_and_inside_is_finite() -> None:
    laser = LaserModel(LaserSpec(mount=Pose2D(), sigma=0.0, range_max=5.0))
    ranges, true_ranges = laser.scan(wall(5.5), Pose2D(), None)
    assert np.all(ranges == np.inf) and np.all(np.isinf(true_ranges))
    ranges, true_ranges = laser.scan(wall(3.0), Pose2D(), None)
    ahead = np.abs(laser.angles) < math.acos(3.0 / 5.0) - 1e-6
    assert np.allclose(ranges[ahead], 3.0 / np.cos(laser.angles[ahead]), atol=1e-6)
    assert np.all(ranges[~ahead & (np.abs(laser.angles) > math.acos(0.6) + 1e-6)] == np.inf)


def test_laser_noise_is_gaussian_with_sigma_15_mm_and_seeded() -> None:
    laser = LaserModel(PROFILE.laser)
    world = wall(2.4)
    pose = Pose2D(0.0, 0.0, 0.0)
    errors = []
    for k in range(20):
        ranges, true_ranges = laser.scan(world, pose, np.random.default_rng(k))
        ok = np.isfinite(ranges)
        errors.append(ranges[ok].astype(np.float64) - true_ranges[ok])
    err = np.concatenate(errors)
    assert err.size > 3000
    assert abs(err.mean()) < 0.002
    assert err.std() == pytest.approx(0.015, rel=0.05)
    a1, t1 = laser.scan(world, pose, np.random.default_rng(42))
    a2, t2 = laser.scan(world, pose, np.random.default_rng(42))
    a3, _ = laser.scan(world, pose, np.random.default_rng(43))
    assert np.array_equal(a1, a2) and np.array_equal(t1, t2)
    assert not np.array_equal(a1, a3)


def test_laser_follows_the_robot_pose_and_its_mount() -> None:
    laser = LaserModel(LaserSpec(mount=Pose2D(0.4, 0.0, 0.0), sigma=0.0))
    # robot at (1, 0) facing +y; a wall y = 3: laser at (1, 0.4), centre beam 2.6 m
    ranges, _ = laser.scan(rotated(wall(3.0), math.pi / 2), Pose2D(1.0, 0.0, math.pi / 2), None)
    assert float(ranges[180]) == pytest.approx(2.6, abs=1e-6)


def test_range_limits_encoding() -> None:
    out = apply_range_limits([0.05, 0.5, 9.0, math.inf, math.nan], 0.1, 8.0)
    assert out.tolist() == [-math.inf, 0.5, math.inf, math.inf, math.inf]


# -- sonar -------------------------------------------------------------------------------------


def test_ring_of_the_profile_has_32_sensors_and_face_neighbours() -> None:
    ring = SonarRing.from_profile(PROFILE)
    assert len(ring) == 32
    assert ring.indices[:8].tolist() == [27, 28, 29, 30, 31, 32, 1, 2]
    pairs = ring.neighbours
    assert len(pairs) == 4 * 7  # seven neighbour pairs per face, none across corners
    assert (32, 1) in pairs and (2, 3) not in pairs


def test_cone_range_is_the_nearest_ray_echo_and_never_beyond_the_axis() -> None:
    ring = SonarRing.from_profile(PROFILE)
    world = World.from_yaml("empty_room")
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = Pose2D(rng.uniform(1.0, 3.0), rng.uniform(1.0, 4.0), rng.uniform(-math.pi, math.pi))
        reading = ring.fire(world.segments(), pose, None)
        assert reading.fired.all()
        rays = reading.ray_ranges
        axis = rays[:, rays.shape[1] // 2]
        assert np.array_equal(reading.true_ranges, rays.min(axis=1))
        assert np.all(reading.true_ranges <= axis)
    # at least one sensor sees something nearer off-axis than on its axis (a box corner, a wall
    # at an angle): the cone effect is real, not just a copy of the axis
    assert np.any(reading.true_ranges < axis - 1e-3)


def test_cone_rays_match_a_direct_cast() -> None:
    model = SonarModelSpec(rays_per_cone=7, cone_half_angle=math.radians(20.0))
    sonar = SonarSpec(1, Pose2D(0.2, 0.1, 0.3), "front")
    ring = SonarRing([sonar], model)
    world = World.from_yaml("lab").segments()
    pose = Pose2D(4.0, 1.0, 0.1)
    reading = ring.fire(world, pose, None)
    mount = pose.compose(sonar.mount)
    offsets = np.linspace(-math.radians(20.0), math.radians(20.0), 7)
    direct = cast(mount.position, mount.theta + offsets, world, model.range_max)
    assert np.allclose(reading.ray_ranges[0], direct.ranges)
    assert reading.true_ranges[0] == pytest.approx(direct.ranges.min())


@pytest.mark.parametrize("angle_deg", [45.0, -45.0])
def test_specular_loss_on_smooth_walls_at_grazing_incidence(angle_deg: float) -> None:
    model = SonarModelSpec(noise_sigma=0.0, noise_fraction=0.0)  # 15° cone, 25° critical
    ring = SonarRing([SonarSpec(1, Pose2D(), "front")], model)
    # a wall 1 m ahead, turned so that every cone ray meets it between 30° and 60°
    oblique = Pose2D(1.0, 0.0, math.radians(angle_deg))
    seg = np.array([[0.0, -3.0], [0.0, 3.0]])
    pts = oblique.transform_points(seg)
    for smooth, expect_echo in ((True, False), (False, True)):
        segs = SegmentSet.from_arrays(pts[:1], pts[1:], smooth=smooth)
        reading = ring.fire(segs, Pose2D(), None)
        assert bool(reading.hit[0]) is expect_echo
        if expect_echo:
            assert reading.ranges[0] == pytest.approx(reading.true_ranges[0])
            assert reading.ranges[0] < 1.0  # the nearest ray of the cone, not the axis
        else:
            assert reading.ranges[0] == np.inf
    # the same smooth wall head-on returns an echo at its distance
    head_on = ring.fire(wall(1.0, smooth=True), Pose2D(), None)
    assert head_on.ranges[0] == pytest.approx(1.0)


def test_specular_loss_blocks_the_ray_instead_of_seeing_through() -> None:
    model = SonarModelSpec(rays_per_cone=1, noise_sigma=0.0, noise_fraction=0.0)
    ring = SonarRing([SonarSpec(1, Pose2D(), "front")], model)
    front = Pose2D(1.0, 0.0, math.radians(60.0)).transform_points([[0.0, -1.0], [0.0, 1.0]])
    segs = SegmentSet.concatenate([
        SegmentSet.from_arrays(front[:1], front[1:], smooth=True),
        wall(2.0),  # a rough wall behind it
    ])
    assert ring.fire(segs, Pose2D(), None).ranges[0] == np.inf


def test_sonar_noise_and_seed() -> None:
    ring = SonarRing.from_profile(PROFILE)
    world = World.from_yaml("empty_room").segments()
    pose = Pose2D(2.0, 2.5, 0.2)
    r1 = ring.fire(world, pose, np.random.default_rng(9))
    r2 = ring.fire(world, pose, np.random.default_rng(9))
    r3 = ring.fire(world, pose, np.random.default_rng(10))
    assert np.array_equal(r1.ranges, r2.ranges)
    assert not np.array_equal(r1.ranges, r3.ranges)
    clean = ring.fire(world, pose, None)
    both = np.isfinite(r1.ranges) & np.isfinite(clean.ranges)
    assert both.sum() >= 20
    # σ = 1 cm + 1 %: the errors stay within a few σ
    sigma = 0.01 + 0.01 * clean.ranges[both]
    assert np.all(np.abs(r1.ranges[both] - clean.ranges[both]) < 5 * sigma)
    assert np.any(r1.ranges[both] != clean.ranges[both])


def test_sonar_range_limits_follow_rep117() -> None:
    model = SonarModelSpec(noise_sigma=0.0, noise_fraction=0.0, range_min=0.15, range_max=4.0)
    ring = SonarRing([SonarSpec(1, Pose2D(), "front")], model)
    assert ring.fire(wall(0.1), Pose2D(), None).ranges[0] == -np.inf
    assert ring.fire(wall(4.5), Pose2D(), None).ranges[0] == np.inf
    assert ring.fire(wall(2.0), Pose2D(), None).ranges[0] == pytest.approx(2.0)


def test_select_mode_fires_one_sensor_at_a_time_in_sequence() -> None:
    ring = SonarRing.from_profile(PROFILE)
    world = World.from_yaml("empty_room").segments()
    pose = Pose2D(3.0, 2.5, 0.0)
    fired = []
    for _ in range(4):
        reading = ring.fire(world, pose, None, mode=SELECT, active=[31, 32, 1])
        assert reading.fired.sum() == 1
        assert np.all(reading.ranges[~reading.fired] == np.inf)
        assert not reading.hit[~reading.fired].any()
        assert reading.hit[reading.fired].all()  # the east wall at ~2.5 m
        fired.append(int(reading.indices[reading.fired][0]))
    assert fired == [31, 32, 1, 31]
    ring.reset()
    whole = [ring.fire(world, pose, None, mode=SELECT) for _ in range(32)]
    assert sorted(int(r.indices[r.fired][0]) for r in whole) == list(range(1, 33))
    simult = ring.fire(world, pose, None, active=[3, 4])
    assert simult.fired.sum() == 2 and simult.hit[simult.fired].all()
    with pytest.raises(ValueError, match="unknown sonar index 40"):
        ring.fire(world, pose, None, active=[40])
    with pytest.raises(ValueError, match="mode"):
        ring.fire(world, pose, None, mode="burst")


def rebound_setup(smooth: bool) -> tuple[SegmentSet, float, float]:
    """Two sensors 0.2 m apart on one face; a wall 0.24 m ahead of c1 tilted by θ = 20° so that
    c1's reflected axis wave heads toward c2."""
    theta, l1 = math.radians(20.0), 0.24
    normal = np.array([-math.cos(theta), math.sin(theta)])
    along = np.array([normal[1], -normal[0]])
    hit = np.array([l1, 0.0])
    segs = SegmentSet.from_arrays([hit - 2.0 * along], [hit + 2.0 * along], smooth=smooth)
    return segs, theta, l1


def test_rebound_between_neighbours_follows_the_thesis_formula() -> None:
    sonars = [SonarSpec(1, Pose2D(0.0, 0.0, 0.0), "front"),
              SonarSpec(2, Pose2D(0.0, 0.2, 0.0), "front")]
    base = dict(cone_half_angle=math.radians(5.0), rays_per_cone=3, range_min=0.05,
                specular_critical_angle=math.radians(10.0), noise_sigma=0.0, noise_fraction=0.0)
    segs, theta, l1 = rebound_setup(smooth=True)
    expected = 0.5 * l1 * (1.0 + 1.0 / math.cos(2.0 * theta))  # v·t'2 / 2
    with_xt = SonarRing(sonars, SonarModelSpec(crosstalk=True, **base))
    reading = with_xt.fire(segs, Pose2D(), None)
    # c1's echo is lost (incidence 15-25° > 10° on a smooth wall); c2 hears c1's rebound
    assert reading.ranges[0] == np.inf
    assert reading.crosstalk.tolist() == [False, True]
    assert reading.ranges[1] == pytest.approx(expected)
    # without cross-talk, c2 hears nothing (its own echo is lost too)
    plain = SonarRing(sonars, SonarModelSpec(crosstalk=False, **base)).fire(segs, Pose2D(), None)
    assert plain.ranges.tolist() == [math.inf, math.inf] and not plain.crosstalk.any()
    # in Select mode only one sensor emits: no rebound reaches a listening neighbour
    with_xt.reset()
    select = [with_xt.fire(segs, Pose2D(), None, mode=SELECT) for _ in range(2)]
    assert not any(r.crosstalk.any() for r in select)
    # on a rough wall c1 gets its own echo (its cone ray nearest the normal), and the rebound
    # still reaches c2 before c2's own echo, which would come from 0.30 m: d > (l1/2)·tan 2θ
    rough, _, _ = rebound_setup(smooth=False)
    own = with_xt.fire(rough, Pose2D(), None)
    assert own.ranges[0] == pytest.approx(l1 * math.cos(theta) / math.cos(math.radians(15.0)))
    assert own.crosstalk.tolist() == [False, True] and own.ranges[1] == pytest.approx(expected)
    no_xt = SonarRing(sonars, SonarModelSpec(crosstalk=False, **base)).fire(rough, Pose2D(), None)
    c2_own = (l1 + 0.2 * math.tan(theta)) * math.cos(theta) / math.cos(math.radians(15.0))
    assert no_xt.ranges[1] == pytest.approx(c2_own) and c2_own > expected
