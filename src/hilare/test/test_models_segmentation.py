"""Laser segmentation, sonar per-side segmentation and rebound correction [K §1.7.2, B.2].

Scans are synthesised here with an exact ray/segment intersection (independent of
``hilare.models.raycast``) and σ = 15 mm Gaussian noise from a seeded generator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hilare.models.segmentation import (
    HILARE2_SONAR_SIDES,
    SOUND_SPEED,
    ScanSegmentationParams,
    SonarSegmentationParams,
    rebound_corrected_angle,
    rebound_corrected_angle_from_naive,
    rebound_echo_time,
    segment_scan,
    segment_sonar_sides,
    sonar_echo_points,
)

SIGMA = 0.015
LASER_ANGLES = np.linspace(-math.pi / 2, math.pi / 2, 361)
ROOM = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 3.5], [0.0, 3.5]])
ENDPOINT_TOL = 0.05


# ------------------------------------------------------------------------------------------
# Synthetic scans
# ------------------------------------------------------------------------------------------


def polygon_edges(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return vertices, np.roll(vertices, -1, axis=0)


def exact_cast(
    origin: np.ndarray, angles: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Range and index of the first segment hit by each ray (inf, -1 when none)."""
    u = np.column_stack((np.cos(angles), np.sin(angles)))
    v = ends - starts
    w = starts - origin
    den = u[:, None, 0] * v[None, :, 1] - u[:, None, 1] * v[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * v[None, :, 1] - w[None, :, 1] * v[None, :, 0]) / den
        s = (w[None, :, 0] * u[:, None, 1] - w[None, :, 1] * u[:, None, 0]) / den
    ok = (den != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    t = np.where(ok, t, np.inf)
    first = np.argmin(t, axis=1)
    r = t[np.arange(len(angles)), first]
    return r, np.where(np.isfinite(r), first, -1)


def to_sensor(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return (points - pose[:2]) @ np.array([[c, -s], [s, c]])


def room_scan(
    pose: np.ndarray,
    rng: np.random.Generator,
    extra: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    starts, ends = polygon_edges(ROOM)
    if extra is not None:
        starts, ends = np.vstack((starts, extra[0])), np.vstack((ends, extra[1]))
    r, hit = exact_cast(pose[:2], LASER_ANGLES + pose[2], starts, ends)
    return r + rng.normal(0.0, SIGMA, r.shape), r, hit


def expected_wall_ends(pose: np.ndarray, r: np.ndarray, hit: np.ndarray) -> dict[int, np.ndarray]:
    """Visible end points of each room wall in the sensor frame: a corner, or the FOV edge."""
    out = {}
    beams = np.column_stack((np.cos(LASER_ANGLES + pose[2]), np.sin(LASER_ANGLES + pose[2])))
    for wall in range(len(ROOM)):
        idx = np.flatnonzero(hit == wall)
        if len(idx) < 10:
            continue
        ends = []
        for beam in (idx[0], idx[-1]):
            p = pose[:2] + r[beam] * beams[beam]
            if beam not in (0, len(LASER_ANGLES) - 1):  # not the FOV edge: the nearest corner
                corners = ROOM[[wall, (wall + 1) % len(ROOM)]]
                p = corners[np.argmin(np.hypot(*(corners - p).T))]
            ends.append(p)
        ends_s = to_sensor(np.array(ends), pose)
        if np.hypot(*(ends_s[1] - ends_s[0])) > 0.3:
            out[wall] = ends_s
    return out


def distance_to_room(point: np.ndarray) -> float:
    starts, ends = polygon_edges(ROOM)
    d = ends - starts
    t = np.clip(np.einsum("ij,ij->i", point - starts, d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return float(np.min(np.hypot(*(starts + t[:, None] * d - point).T)))


def match_segment(segments: np.ndarray, ends: np.ndarray) -> float:
    """Smallest worst-endpoint error between ``ends`` and any segment, either orientation."""
    direct = np.max(np.hypot(*(segments - ends).transpose(2, 0, 1)), axis=1)
    flipped = np.max(np.hypot(*(segments[:, ::-1] - ends).transpose(2, 0, 1)), axis=1)
    return float(np.min(np.minimum(direct, flipped)))


# ------------------------------------------------------------------------------------------
# Laser segmentation
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("pose", "seed"),
    [
        (np.array([1.2, 1.5, 0.2]), 1),
        (np.array([2.5, 1.0, 0.8]), 2),
        (np.array([3.9, 2.6, -2.5]), 3),
        (np.array([0.8, 0.7, math.pi / 4]), 4),
    ],
)
def test_scan_recovers_room_wall_end_points(pose: np.ndarray, seed: int) -> None:
    noisy, exact, hit = room_scan(pose, np.random.default_rng(seed))
    result = segment_scan(LASER_ANGLES, noisy)

    expected = expected_wall_ends(pose, exact, hit)
    assert len(expected) >= 2
    for wall, ends in expected.items():
        assert match_segment(result.segments, ends) <= ENDPOINT_TOL, f"wall {wall}"
    # nothing else of note: every segment lies on the room boundary, one long segment a wall
    lengths = np.hypot(*(result.segments[:, 1] - result.segments[:, 0]).T)
    assert np.count_nonzero(lengths > 0.3) == len(expected)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    for end_point in result.segments.reshape(-1, 2) @ np.array([[c, s], [-s, c]]) + pose[:2]:
        assert distance_to_room(end_point) < ENDPOINT_TOL
    assert result.n_invalid == 0
    assert len(result.points) <= 4  # at most a stray beam or two near corners
    assert np.all(result.mean_sq_residual <= ScanSegmentationParams().max_mean_sq_residual)
    assert np.all(result.mean_sq_residual < (2 * SIGMA) ** 2)
    assert result.n_points.sum() + len(result.points) == len(LASER_ANGLES)
    # beam spans are ordered, disjoint, and the distances are those to the segments
    spans = result.beam_indices
    assert np.all(spans[:, 0] <= spans[:, 1])
    assert np.all(spans[1:, 0] > spans[:-1, 1])
    assert np.all(result.distances > 0.3)


def test_small_pole_leaves_point_obstacles() -> None:
    pose = np.array([1.0, 1.7, 0.0])
    centre = np.array([2.5, 1.9])
    phi = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    pole = centre + 0.03 * np.column_stack((np.cos(phi), np.sin(phi)))
    noisy, _, hit = room_scan(pose, np.random.default_rng(7), extra=polygon_edges(pole))
    pole_beams = np.flatnonzero(hit >= len(ROOM))
    assert len(pole_beams) >= 2

    result = segment_scan(LASER_ANGLES, noisy)

    assert set(pole_beams.tolist()) <= set(result.point_indices.tolist())
    centre_s = to_sensor(centre[None], pose)[0]
    for a, b in result.segments:
        t = np.clip((centre_s - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        assert np.hypot(*(a + t * (b - a) - centre_s)) > 0.2
    pole_points = result.points[np.isin(result.point_indices, pole_beams)]
    assert np.all(np.hypot(*(pole_points - centre_s).T) < 0.03 + 4 * SIGMA)
    assert len(result.segments) >= 3  # the walls are still there


def test_invalid_ranges_are_ignored_and_counted() -> None:
    pose = np.array([1.2, 1.5, 0.2])
    noisy, exact, hit = room_scan(pose, np.random.default_rng(11))
    bad = np.array([5, 40, 41, 100, 180, 181, 250, 300, 355])
    noisy[bad[:3]] = np.nan
    noisy[bad[3:5]] = np.inf
    noisy[bad[5:7]] = -1.0
    noisy[bad[7]] = 0.0
    noisy[bad[8]] = -np.inf

    result = segment_scan(LASER_ANGLES, noisy)

    assert result.n_invalid == len(bad)
    assert not set(bad.tolist()) & set(result.point_indices.tolist())
    for wall, ends in expected_wall_ends(pose, exact, hit).items():
        assert match_segment(result.segments, ends) <= ENDPOINT_TOL, f"wall {wall}"
    assert np.all(np.isfinite(result.segments))


def test_range_limits_drop_beams() -> None:
    noisy, _, _ = room_scan(np.array([1.2, 1.5, 0.2]), np.random.default_rng(5))
    result = segment_scan(LASER_ANGLES, noisy, ScanSegmentationParams(max_range=2.5))
    assert result.n_invalid == int(np.count_nonzero(noisy > 2.5))
    assert np.all(np.hypot(*result.points.T) <= 2.5) if len(result.points) else True


def test_mis_sized_or_malformed_scans_raise() -> None:
    with pytest.raises(ValueError, match="same length"):
        segment_scan(LASER_ANGLES, np.ones(360))
    with pytest.raises(ValueError, match="1-D"):
        segment_scan(np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="monotonic"):
        segment_scan(np.array([0.0, 0.1, 0.05]), np.ones(3))
    with pytest.raises(ValueError, match="min_points"):
        ScanSegmentationParams(min_points=1)


def test_empty_and_all_invalid_scans_give_empty_results() -> None:
    empty = segment_scan(np.empty(0), np.empty(0))
    assert empty.segments.shape == (0, 2, 2)
    assert empty.points.shape == (0, 2)
    silent = segment_scan(LASER_ANGLES, np.full(361, np.inf))
    assert silent.segments.shape == (0, 2, 2)
    assert silent.n_invalid == 361


def test_descending_angles_give_the_same_walls() -> None:
    pose = np.array([2.5, 1.0, 0.8])
    noisy, exact, hit = room_scan(pose, np.random.default_rng(2))
    result = segment_scan(LASER_ANGLES[::-1], noisy[::-1])
    for ends in expected_wall_ends(pose, exact, hit).values():
        assert match_segment(result.segments, ends) <= ENDPOINT_TOL


# ------------------------------------------------------------------------------------------
# Sonar ring (the seed-architecture §3.1 layout) and axis-model echoes
# ------------------------------------------------------------------------------------------


def hilare2_sonar_poses() -> np.ndarray:
    """(32, 3) poses, index = label − 1, in the order of HILARE2_SONAR_SIDES along each side."""
    poses = np.zeros((32, 3))
    along_y = np.linspace(-0.325, 0.325, 8)
    along_x = np.linspace(0.40, -0.40, 8)
    for k, i in enumerate(HILARE2_SONAR_SIDES["front"]):
        poses[i] = (0.45, along_y[k], 0.0)
    for k, i in enumerate(HILARE2_SONAR_SIDES["left"]):
        poses[i] = (along_x[k], 0.375, math.pi / 2)
    for k, i in enumerate(HILARE2_SONAR_SIDES["rear"]):
        poses[i] = (-0.45, -along_y[k], math.pi)
    for k, i in enumerate(HILARE2_SONAR_SIDES["right"]):
        poses[i] = (-along_x[k], -0.375, -math.pi / 2)
    return poses


POSES = hilare2_sonar_poses()
FRONT = list(HILARE2_SONAR_SIDES["front"])
LEFT = list(HILARE2_SONAR_SIDES["left"])
FRONT_SPACING = 0.65 / 7


def wall_ranges(normal: np.ndarray, offset: float) -> np.ndarray:
    """Axis ranges to the wall line ``normal · p = offset`` (inf where it is behind a sensor)."""
    axes = np.column_stack((np.cos(POSES[:, 2]), np.sin(POSES[:, 2])))
    along = axes @ normal
    with np.errstate(divide="ignore"):
        r = (offset - POSES[:, :2] @ normal) / along
    return np.where((along > 1e-9) & (r > 0), r, np.inf)


def unit(angle_deg: float) -> np.ndarray:
    a = math.radians(angle_deg)
    return np.array([math.cos(a), math.sin(a)])


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    return abs(math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))


def test_sonar_wall_parallel_to_the_front() -> None:
    rng = np.random.default_rng(21)
    ranges = wall_ranges(unit(0.0), 1.2) + rng.normal(0.0, 0.005, 32)

    sides = segment_sonar_sides(ranges, POSES)

    front = sides["front"]
    assert front is not None
    assert sides["left"] is None and sides["rear"] is None and sides["right"] is None
    assert angle_between(front.normal, unit(0.0)) < 2.0
    assert front.sensor_indices == tuple(FRONT)
    assert not front.rebound_corrected
    assert front.n_missing == 0
    assert abs(front.offset - 1.2) < 0.02
    assert front.start[1] == pytest.approx(-0.325, abs=0.03)
    assert front.end[1] == pytest.approx(0.325, abs=0.03)


def test_sonar_wall_oblique_to_the_front() -> None:
    normal = unit(30.0)
    ranges = wall_ranges(normal, 1.2 * math.cos(math.radians(30.0)))

    front = segment_sonar_sides(ranges, POSES)["front"]

    assert front is not None
    assert angle_between(front.normal, normal) < 0.5
    assert not front.rebound_corrected  # outside the rebound window: no correction
    # noise-free wall: the conservative line is the wall itself
    assert front.offset == pytest.approx(1.2 * math.cos(math.radians(30.0)), abs=1e-9)


def test_sonar_oblique_wall_on_the_left_side() -> None:
    normal = unit(90.0 + 20.0)
    ranges = wall_ranges(normal, 1.0)
    ranges[FRONT] = np.inf  # the wall also crosses the front axes
    left = segment_sonar_sides(ranges, POSES)["left"]
    assert left is not None
    assert angle_between(left.normal, normal) < 0.5


def test_sonar_no_segment_when_too_many_echoes_are_missing() -> None:
    ranges = wall_ranges(unit(0.0), 1.2)
    ranges[FRONT[:4]] = [np.nan, np.inf, -1.0, 9.0]  # 4 of 8 silent: ratio 0.5, still allowed
    four_missing = segment_sonar_sides(ranges, POSES)["front"]
    assert four_missing is not None
    assert four_missing.n_missing == 4
    assert four_missing.sensor_indices == tuple(FRONT[4:])

    ranges[FRONT[4]] = np.nan  # 5 of 8
    assert segment_sonar_sides(ranges, POSES)["front"] is None

    few = wall_ranges(unit(0.0), 1.2)
    few[FRONT[:4]] = np.nan
    assert (
        segment_sonar_sides(ranges, POSES, params=SonarSegmentationParams(min_points=5))["front"]
        is None
    )
    assert (
        segment_sonar_sides(few, POSES, params=SonarSegmentationParams(min_points=5))["front"]
        is None
    )


def test_sonar_gradient_filter_keeps_the_longest_smooth_run() -> None:
    ranges = wall_ranges(unit(0.0), 1.8)
    ranges[FRONT[:3]] = 0.5  # a box in front of three sensors: a 0.85 m jump
    front = segment_sonar_sides(ranges, POSES)["front"]
    assert front is not None
    assert front.sensor_indices == tuple(FRONT[3:])
    assert front.offset == pytest.approx(1.8)


def test_sonar_segment_is_placed_at_the_nearest_measure() -> None:
    rng = np.random.default_rng(5)
    normal = unit(-15.0)
    ranges = wall_ranges(normal, 1.0) + rng.normal(0.0, 0.02, 32)

    front = segment_sonar_sides(ranges, POSES)["front"]

    assert front is not None
    used = list(front.sensor_indices)
    points = sonar_echo_points(ranges[used], POSES[used])
    offsets = points @ front.normal
    assert np.all(offsets >= front.offset - 1e-12)  # no echo between the segment and the robot
    nearest = used[int(np.argmin(ranges[used]))]
    nearest_point = sonar_echo_points(ranges[[nearest]], POSES[[nearest]])[0]
    assert nearest_point @ front.normal == pytest.approx(front.offset, abs=1e-12)
    assert front.nearest_range == pytest.approx(ranges[nearest])
    for end in (front.start, front.end):
        assert end @ front.normal == pytest.approx(front.offset, abs=1e-12)


def test_sonar_inputs_are_validated() -> None:
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        segment_sonar_sides(np.ones(32), np.ones((31, 3)))
    with pytest.raises(ValueError, match="outside"):
        segment_sonar_sides(np.ones(32), POSES, {"front": [0, 32]})
    with pytest.raises(ValueError, match="max_missing_ratio"):
        SonarSegmentationParams(max_missing_ratio=1.5)


# ------------------------------------------------------------------------------------------
# Rebound correction
# ------------------------------------------------------------------------------------------


def test_rebound_formula_inverts_the_forward_model() -> None:
    theta = np.radians(np.linspace(0.5, 40.0, 40))
    for l1 in (0.3, 1.0, 2.5):
        t1 = 2.0 * l1 / SOUND_SPEED
        t2p = (l1 / SOUND_SPEED) * (1.0 + 1.0 / np.cos(2.0 * theta))
        np.testing.assert_allclose(rebound_corrected_angle(t1, t2p), theta, atol=1e-9)
        # the same from ranges (only the ratio matters) and through the forward helper
        np.testing.assert_allclose(
            rebound_corrected_angle(l1, SOUND_SPEED * t2p / 2.0), theta, atol=1e-9
        )
        assert rebound_echo_time(l1, float(theta[7])) == pytest.approx(t2p[7])
        # range form: the naive two-sensor angle θ' and cos 2θ = 1/(1 + 2d tan θ'/l1)
        d = FRONT_SPACING
        naive = np.arctan(l1 / (2.0 * d) * (1.0 / np.cos(2.0 * theta) - 1.0))
        np.testing.assert_allclose(rebound_corrected_angle_from_naive(naive, l1, d), theta)
        assert np.all(naive != pytest.approx(theta))  # the rebound does bias the naive angle


def test_rebound_formula_rejects_impossible_times() -> None:
    assert math.isnan(rebound_corrected_angle(2.0, 1.0))  # t'2 < t1
    assert math.isnan(rebound_corrected_angle(0.0, 1.0))
    assert rebound_corrected_angle(1.0, 1.0) == 0.0
    assert isinstance(rebound_corrected_angle(1.0, 1.2), float)


def simult_rebound_ranges(theta_deg: float, l_first: float) -> tuple[np.ndarray, np.ndarray]:
    """A wall tilted by θ from the front axis, every front sensor hearing its neighbour's rebound.

    The wall recedes from the first front sensor to the last; sensor k >= 1 reports the
    rebound of sensor k-1, ``l_{k-1}(1 + 1/cos 2θ)/2``, which arrives before its own echo.
    """
    theta = math.radians(theta_deg)
    normal = np.array([math.cos(theta), -math.sin(theta)])
    first = POSES[FRONT[0], :2]
    offset = float(first @ normal) + l_first * math.cos(theta)
    genuine = wall_ranges(normal, offset)
    ranges = genuine.copy()
    rebound = genuine[FRONT[:-1]] * (1.0 + 1.0 / math.cos(2.0 * theta)) / 2.0
    assert np.all(rebound < genuine[FRONT[1:]])  # the rebound is heard first
    ranges[FRONT[1:]] = rebound
    ranges[[i for i in range(32) if i not in FRONT]] = np.inf
    return ranges, normal


def test_suspected_rebound_is_corrected_for_walls() -> None:
    ranges, normal = simult_rebound_ranges(10.0, 0.35)

    front = segment_sonar_sides(ranges, POSES)["front"]

    assert front is not None
    assert front.rebound_corrected
    assert angle_between(front.normal, normal) < 0.05
    assert angle_between(front.uncorrected_normal, normal) > angle_between(front.normal, normal)
    # placed at the nearest measure along the corrected normal: the rebound echoes, a few mm
    # short of the wall, put the line slightly in front of it, never behind
    used = list(front.sensor_indices)
    offsets = sonar_echo_points(ranges[used], POSES[used]) @ front.normal
    assert front.offset == pytest.approx(offsets.min(), abs=1e-12)
    wall_offset = float(sonar_echo_points(ranges[[FRONT[0]]], POSES[[FRONT[0]]])[0] @ normal)
    assert wall_offset - 0.01 < front.offset <= wall_offset + 1e-12

    off = segment_sonar_sides(ranges, POSES, params=SonarSegmentationParams(assume_walls=False))
    assert off["front"] is not None and not off["front"].rebound_corrected


@pytest.mark.parametrize(("tip_x", "seed"), [(0.03, 1), (0.06, 2), (0.12, 3), (0.25, 4)])
def test_a_jamb_tip_near_the_edge_of_the_field_stays_a_segment_end_or_a_point(
    tip_x: float, seed: int
) -> None:
    # Sweep seed 26: a door jamb 0.6 m to the right, a few cm to 0.25 m ahead of the laser,
    # seen by the last beams of the scan at grazing incidence; its tip must stay in the output
    # (a segment end or a leftover point) as near as the nearest beam hit, not pulled back.
    tip = np.array([tip_x, -0.6])
    jamb = (tip[None], np.array([[tip_x, -2.6]]))
    far_wall = (np.array([[4.0, -3.0]]), np.array([[4.0, 3.0]]))
    starts, ends = np.vstack((jamb[0], far_wall[0])), np.vstack((jamb[1], far_wall[1]))
    exact, hit = exact_cast(np.zeros(2), LASER_ANGLES, starts, ends)
    jamb_beams = np.flatnonzero(hit == 0)
    assert len(jamb_beams) >= 2
    noisy = exact + np.random.default_rng(seed).normal(0.0, SIGMA, exact.shape)

    result = segment_scan(LASER_ANGLES, noisy)

    hits = exact[jamb_beams, None] * np.column_stack(
        (np.cos(LASER_ANGLES[jamb_beams]), np.sin(LASER_ANGLES[jamb_beams])))
    nearest_hit = float(np.min(np.hypot(*(hits - tip).T)))
    kept = np.vstack((result.segments.reshape(-1, 2), result.points))
    assert float(np.min(np.hypot(*(kept - tip).T))) <= nearest_hit + 3 * SIGMA
    # no jamb beam is lost: each is in a segment or a point obstacle
    in_segments = np.zeros(len(LASER_ANGLES), dtype=bool)
    for first, last in result.beam_indices:
        in_segments[first : last + 1] = True
    assert np.all(in_segments[jamb_beams] | np.isin(jamb_beams, result.point_indices))
