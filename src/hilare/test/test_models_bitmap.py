"""US_VIR bitmap mode [K §2.3.1]: rasterisation once, ray marching against exact ranges.

Exact ranges come from a ray/segment intersection written here (independent of
``hilare.models.raycast``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hilare.models.bitmap import LABEL_LAYERS, Raster

RES = 0.05
MAX_RANGE = 8.0


Room = tuple[Raster, np.ndarray, np.ndarray]


def exact_cast(
    origin: np.ndarray, angles: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> np.ndarray:
    u = np.column_stack((np.cos(angles), np.sin(angles)))
    v = ends - starts
    w = starts - origin
    den = u[:, None, 0] * v[None, :, 1] - u[:, None, 1] * v[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * v[None, :, 1] - w[None, :, 1] * v[None, :, 0]) / den
        s = (w[None, :, 0] * u[:, None, 1] - w[None, :, 1] * u[:, None, 0]) / den
    ok = (den != 0) & (t >= 0) & (s >= 0) & (s <= 1) & (t <= MAX_RANGE)
    return np.where(ok, t, np.inf).min(axis=1)


def box(cx: float, cy: float, w: float, h: float, yaw: float = 0.0) -> np.ndarray:
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
    c, s = math.cos(yaw), math.sin(yaw)
    return corners @ np.array([[c, s], [-s, c]]) + (cx, cy)


BOXES = [box(1.5, 1.0, 0.6, 0.4), box(4.2, 2.7, 0.5, 0.9), box(2.8, 1.2, 0.6, 0.4, yaw=0.5)]
ROOM = box(3.0, 2.0, 6.0, 4.0)


def world_segments() -> tuple[np.ndarray, np.ndarray]:
    polys = [ROOM, *BOXES]
    return (
        np.vstack(polys),
        np.vstack([np.roll(p, -1, axis=0) for p in polys]),
    )


def random_free_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    poses: list[np.ndarray] = []
    while len(poses) < n:
        p = rng.uniform([0.3, 0.3], [5.7, 3.7])
        if all(np.min(np.hypot(*(b - p).T)) > 0.6 for b in BOXES):
            poses.append(p)
    return np.array(poses)


@pytest.fixture(scope="module")
def room() -> Room:
    starts, ends = world_segments()
    # bounds not aligned with the walls: no wall falls on a cell boundary
    raster = Raster.from_segments(starts, ends, RES, bounds=(-0.523, -0.511, 6.6, 4.6))
    return raster, starts, ends


def bitmap_errors(room: Room, refine: bool, seed: int = 3) -> np.ndarray:
    raster, starts, ends = room
    rng = np.random.default_rng(seed)
    errors = []
    for origin in random_free_poses(rng, 25):
        angles = rng.uniform(-math.pi, math.pi) + np.linspace(-math.pi / 2, math.pi / 2, 361)
        exact = exact_cast(origin, angles, starts, ends)
        assert np.all(np.isfinite(exact))  # closed room
        errors.append(raster.cast(origin, angles, MAX_RANGE, refine=refine) - exact)
    return np.concatenate(errors)


def test_bitmap_ranges_match_exact_ranges(room: Room) -> None:
    errors = bitmap_errors(room, refine=True)
    assert np.mean(np.abs(errors) <= 1.5 * RES) >= 0.95
    assert np.mean(np.abs(errors) <= 1e-6) >= 0.99  # refined hits are exact


def test_plain_bitmap_is_within_its_resolution(room: Room) -> None:
    errors = bitmap_errors(room, refine=False)
    assert np.all(np.isfinite(errors))
    assert np.mean(np.abs(errors) <= 1.5 * RES) >= 0.90
    assert np.median(np.abs(errors)) <= 0.5 * RES
    # the cell middle is never far beyond the true surface: at most half a cell at normal
    # incidence, a little more at grazing incidence through a corner of the cell
    assert np.max(errors) <= RES


def test_supercover_marks_exactly_the_cells_a_segment_touches() -> None:
    starts = np.array([[0.013, 0.021], [1.234, 0.101], [0.3, 1.9]])
    ends = np.array([[1.871, 1.337], [1.251, 1.777], [1.95, 1.9]])
    raster = Raster.from_segments(starts, ends, 0.1, bounds=(0.0, 0.0, 2.0, 2.0))
    brute = np.zeros_like(raster.occupied)
    t = np.linspace(0.0, 1.0, 200_001)
    for a, b in zip(starts, ends, strict=True):
        ix, iy = raster.cell_of(a + t[:, None] * (b - a))
        brute[iy, ix] = True
    np.testing.assert_array_equal(raster.occupied, brute)


def test_rays_cannot_slip_through_a_diagonal_wall() -> None:
    raster = Raster.from_segments([[0.0, 0.0]], [[3.0, 3.0]], 0.1, bounds=(-1, -1, 4, 4))
    offsets = np.linspace(0.2, 2.8, 4001)
    origins = np.column_stack((offsets + 0.5, offsets - 0.5))  # below the wall, 0.71 m away
    angles = np.full(len(offsets), 3 * math.pi / 4)  # straight at the wall
    for refine in (True, False):
        ranges = raster.cast(origins, angles, 3.0, refine=refine)
        assert np.all(np.isfinite(ranges))
        assert np.all(np.abs(ranges - math.sqrt(0.5)) <= 1.5 * 0.1)


def test_nothing_within_max_range_gives_inf() -> None:
    raster = Raster.from_segments([[5.0, -1.0]], [[5.0, 1.0]], RES)
    origin, angle = np.array([[1.0, 0.0]]), np.array([0.0])
    assert raster.cast(origin, angle, 3.9)[0] == math.inf
    assert raster.cast(origin, angle, 4.1)[0] == pytest.approx(4.0)
    assert raster.cast(origin, np.array([math.pi]), 4.1)[0] == math.inf  # leaves the grid
    assert raster.cast(origin, angle, 4.1, refine=False)[0] == pytest.approx(4.0, abs=RES)


def test_rays_from_outside_the_grid_enter_it() -> None:
    raster = Raster.from_segments([[2.0, -1.0]], [[2.0, 1.0]], RES, margin=0.1)
    ranges = raster.cast(np.array([-3.0, 0.0]), np.array([0.0, 0.1]), 10.0)
    np.testing.assert_allclose(ranges, [5.0, 5.0 / math.cos(0.1)], atol=1e-9)


def test_add_segments_places_virtual_obstacles() -> None:
    starts, ends = world_segments()
    raster = Raster.from_segments(starts, ends, RES)
    corridor = raster.copy()
    origin = np.array([0.5, 2.0])
    angles = np.array([math.pi / 2, -math.pi / 2])
    before = corridor.cast(origin, angles, MAX_RANGE)
    corridor.add_segments([[0.0, 2.4], [0.0, 1.6]], [[6.0, 2.4], [6.0, 1.6]])
    after = corridor.cast(origin, angles, MAX_RANGE)
    np.testing.assert_allclose(before, [2.0, 2.0])
    np.testing.assert_allclose(after, [0.4, 0.4])
    np.testing.assert_allclose(raster.cast(origin, angles, MAX_RANGE), before)  # copy untouched
    assert corridor.n_segments == raster.n_segments + 2


def test_crowded_cells_fall_back_to_the_plain_bitmap() -> None:
    # more segments through one cell than labels kept: that cell still stops rays
    n = LABEL_LAYERS + 3
    phi = np.linspace(0.0, math.pi, n, endpoint=False)
    centre = np.array([2.0, 0.0])
    d = 0.3 * np.column_stack((np.cos(phi), np.sin(phi)))
    raster = Raster.from_segments(centre - d, centre + d, RES, bounds=(-1, -1, 3, 1))
    r = raster.cast(np.array([0.0, 0.0]), np.array([0.0]), 5.0)
    assert np.isfinite(r[0])
    assert abs(r[0] - 1.7) <= 0.3 + 1.5 * RES  # the star's near tips are 1.7 m away or more


def test_bad_inputs_raise_clear_errors() -> None:
    raster = Raster.from_segments([[0.0, 0.0]], [[1.0, 0.0]], RES)
    with pytest.raises(ValueError, match="origins"):
        raster.cast(np.zeros((3, 2)), np.zeros(2), 1.0)
    with pytest.raises(ValueError, match="max_range"):
        raster.cast(np.zeros(2), np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="finite"):
        raster.cast(np.zeros(2), np.array([np.nan]), 1.0)
    with pytest.raises(ValueError, match="bounds are required"):
        Raster.from_segments(np.empty((0, 2)), np.empty((0, 2)), RES)
    with pytest.raises(ValueError, match="differ in shape"):
        Raster.from_segments(np.zeros((2, 2)), np.zeros((3, 2)), RES)
    with pytest.raises(ValueError, match="resolution"):
        Raster.from_segments([[0.0, 0.0]], [[1.0, 0.0]], -1.0)
    empty = Raster.from_segments(np.empty((0, 2)), np.empty((0, 2)), RES, bounds=(0, 0, 1, 1))
    assert not empty.occupied.any()
    assert np.all(np.isinf(empty.cast(np.array([0.5, 0.5]), np.linspace(0, 6, 7), 5.0)))
