"""The fast paths of the band's hot loop give the plain computations' results bit for bit."""

import math

import numpy as np
import pytest
from shapely.geometry import box

from hilare.models.robot import load_profile
from hilare_band.metrics import FD_STEP, DiffDriveMetric
from hilare_band.obstacles import ObstacleSet, PolygonShape, point_segment_distances


def _obstacle_sets() -> list[ObstacleSet]:
    rng = np.random.default_rng(11)
    crates = [box(x, y, x + 0.3, y + 0.3) for x, y in rng.uniform(0.0, 8.0, (12, 2))]
    walls = ObstacleSet.from_segments([[0.0, 0.0], [0.0, 3.0]], [[8.0, 0.0], [8.0, 3.0]])
    return [
        walls.merged(ObstacleSet.from_polygons(crates)),  # pruned
        ObstacleSet.from_points(rng.uniform(0.0, 8.0, (20, 2))),  # zero-length segments
        walls,  # dense (few segments)
    ]


def test_reach_screen_of_the_collision_tests_changes_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Crossing and inside-body tests run only within the body's reach of a segment; with
    the screen off (every configuration tested) the clearance is the same, ties included."""
    import hilare_band.obstacles as obstacles_module

    shape = PolygonShape.from_profile(load_profile("hilare2"))
    rng = np.random.default_rng(12)
    configs = np.column_stack([rng.uniform(-0.5, 8.5, 2000), rng.uniform(-0.5, 3.5, 2000),
                               rng.uniform(-math.pi, math.pi, 2000)])
    configs[:40, 1] = 1.5  # midway between the walls
    configs[:40, 2] = 0.0
    for obstacles in _obstacle_sets():
        screened = shape.clearance(configs, obstacles)
        with monkeypatch.context() as patch:
            patch.setattr(obstacles_module, "REACH_MARGIN", math.inf)
            full = shape.clearance(configs, obstacles)
        assert 0 < int(full.colliding.sum()) < len(configs)
        for name in ("distance", "gradient", "colliding", "witness"):
            assert np.array_equal(getattr(screened, name), getattr(full, name)), name


def test_point_segment_distances_match_the_paired_form() -> None:
    """The split-coordinate form does the (..., 2) form's arithmetic."""
    rng = np.random.default_rng(13)
    pts = rng.uniform(-2.0, 2.0, (30, 2))
    starts = rng.uniform(-2.0, 2.0, (9, 2))
    ends = starts + rng.uniform(-1.0, 1.0, (9, 2))
    ends[0] = starts[0]  # a point obstacle
    p = pts[:, None, :]
    e = ends - starts
    ee = np.sum(e * e, axis=-1)
    lam = np.sum((p - starts) * e, axis=-1) / np.where(ee > 0.0, ee, 1.0)
    lam = np.clip(np.where(ee > 0.0, lam, 0.0), 0.0, 1.0)
    closest = starts + lam[..., None] * e
    diff = p - closest
    dist = np.sqrt(np.sum(diff * diff, axis=-1))
    got_d, got_c = point_segment_distances(pts, starts, ends)
    assert np.array_equal(got_d, dist)
    assert np.array_equal(got_c, closest)


@pytest.mark.parametrize("reverse", [True, False])
def test_diff_drive_distance_and_gradients_match_the_full_terms(reverse: bool) -> None:
    """The cost-only path and the one-batch differences agree with ``_terms`` exactly,
    turns on the spot (no translation) included."""
    metric = DiffDriveMetric(PolygonShape.from_profile(load_profile("hilare2")),
                             reverse=reverse)
    rng = np.random.default_rng(14)
    p = rng.uniform([-1.0, -1.0, -math.pi], [1.0, 1.0, math.pi], (200, 3))
    q = rng.uniform([-1.0, -1.0, -math.pi], [1.0, 1.0, math.pi], (200, 3))
    q[:20, :2] = p[:20, :2]  # rotations only
    d = metric._terms(p, q)[0]
    assert np.array_equal(metric.distance(p, q), d)
    step = np.array([1.0, 1.0, 1.0 / metric.angular_scale]) * FD_STEP * max(
        1.0, metric.angular_scale
    )
    dist, gp, gq = metric.distance_gradients(p, q)
    assert np.array_equal(dist, d)
    for k in range(3):
        dp = p.copy()
        dp[:, k] += step[k]
        dq = q.copy()
        dq[:, k] += step[k]
        assert np.array_equal(gp[:, k], (metric._terms(dp, q)[0] - d) / step[k])
        assert np.array_equal(gq[:, k], (metric._terms(p, dq)[0] - d) / step[k])
