"""The body-distance fast paths give the same bits as the plain numpy formulation.

``segments_to_body`` / ``points_to_body`` do their per-obstacle choices in plain Python and the
x/y passes in one stacked numpy call; the perception's far-obstacle shortcut computes the
centre distances in plain Python. These tests compare them, bit for bit, with straightforward
numpy references (the code before that rewrite), on random obstacles around a disc and a
square footprint, including segments crossing and inside the body.
"""

from __future__ import annotations

import numpy as np
import pytest

from hilare_sbc.body import (
    FootprintEdges,
    RobotModel,
    _closest,
    _inverse_length2,
    closest_on_segments,
    points_in_polygon,
    points_to_body,
    segments_to_body,
    segments_touch_outline,
)
from hilare_sbc.harness import circular_profile
from hilare_sbc.perception import _points_to_body_near, _segments_to_body_near


def _pairs(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.column_stack((x, y))


def ref_points_to_body(points: np.ndarray, edges: FootprintEdges) -> tuple[np.ndarray, ...]:
    d2, fx, fy = _closest(points, edges.starts, edges.deltas, edges.inv_length2)
    k = np.argmin(d2, axis=1)
    rows = np.arange(points.shape[0])
    best = np.sqrt(d2[rows, k])
    body = _pairs(fx[rows, k], fy[rows, k])
    near = points[:, 0] * points[:, 0] + points[:, 1] * points[:, 1] <= edges.radius ** 2
    if near.any():
        inside = np.zeros(points.shape[0], dtype=bool)
        inside[near] = points_in_polygon(points[near], edges)
        best = np.where(inside, 0.0, best)
        body = np.where(inside[:, None], points, body)
    return best, body


def ref_segments_to_body(segments: np.ndarray, edges: FootprintEdges) -> tuple[np.ndarray, ...]:
    k_count = segments.shape[0]
    a, b = segments[:, 0], segments[:, 1]
    ends = np.concatenate([a, b])
    d2_end, fx, fy = _closest(ends, edges.starts, edges.deltas, edges.inv_length2)
    j = np.argmin(d2_end, axis=1)
    rows = np.arange(2 * k_count)
    d2_end_best = d2_end[rows, j].reshape(2, k_count)
    body_end = _pairs(fx[rows, j], fy[rows, j]).reshape(2, k_count, 2)
    seg_d = b - a
    d2_vert, gx, gy = _closest(edges.vertices, a, seg_d, _inverse_length2(seg_d))
    i = np.argmin(d2_vert, axis=0)
    cols = np.arange(k_count)
    d2_vert_best = d2_vert[i, cols]
    obs_vert = _pairs(gx[i, cols], gy[i, cols])
    body_vert = edges.vertices[i]
    use_a = d2_end_best[0] <= d2_end_best[1]
    d2_e = np.where(use_a, d2_end_best[0], d2_end_best[1])
    obs_e = np.where(use_a[:, None], a, b)
    body_e = np.where(use_a[:, None], body_end[0], body_end[1])
    use_vert = d2_vert_best < d2_e
    dist = np.sqrt(np.where(use_vert, d2_vert_best, d2_e))
    obstacle = np.where(use_vert[:, None], obs_vert, obs_e)
    body = np.where(use_vert[:, None], body_vert, body_e)
    a2 = a[:, 0] * a[:, 0] + a[:, 1] * a[:, 1]
    suspect = np.flatnonzero((dist <= edges.longest_edge) | (a2 <= edges.radius ** 2))
    if suspect.size:  # the crossing test itself is unchanged: shared with the code
        crossing = segments_touch_outline(a[suspect], seg_d[suspect], edges)
        dist[suspect[crossing]] = 0.0
    return dist, obstacle, body


def ref_segments_near(segments: np.ndarray, robot: RobotModel, body_range: float):
    centre, foot = closest_on_segments(np.zeros((1, 2)), segments[:, 0], segments[:, 1])
    centre, foot = centre[0], foot[0]
    near = centre <= robot.edges.radius + body_range
    if near.all():
        return ref_segments_to_body(segments, robot.edges)
    dist = centre - robot.edges.radius
    obstacle = foot.copy()
    body = foot * (robot.edges.radius / np.maximum(centre, 1e-12))[:, None]
    if near.any():
        d, o, b = ref_segments_to_body(segments[near], robot.edges)
        dist[near], obstacle[near], body[near] = d, o, b
    return dist, obstacle, body


def ref_points_near(points: np.ndarray, robot: RobotModel, body_range: float):
    centre = np.sqrt(points[:, 0] * points[:, 0] + points[:, 1] * points[:, 1])
    near = centre <= robot.edges.radius + body_range
    if near.all():
        return ref_points_to_body(points, robot.edges)
    dist = centre - robot.edges.radius
    body = points * (robot.edges.radius / np.maximum(centre, 1e-12))[:, None]
    if near.any():
        d, b = ref_points_to_body(points[near], robot.edges)
        dist[near], body[near] = d, b
    return dist, body


SQUARE = np.array([[0.3, -0.25], [0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25]])
ROBOTS = {
    "disc": RobotModel.from_profile(circular_profile()),
    "square": RobotModel(SQUARE, RobotModel.from_profile(circular_profile()).limits, 0.3),
}


def _same(got: tuple[np.ndarray, ...], want: tuple[np.ndarray, ...]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape
        assert g.tobytes() == w.tobytes()  # bit for bit (signed zeros included)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_segments_and_points_to_body_match_the_reference_bit_for_bit(name: str) -> None:
    robot = ROBOTS[name]
    rng = np.random.default_rng(7)
    for trial in range(300):
        k = int(rng.integers(1, 12))
        scale = [0.4, 1.0, 3.0][trial % 3]  # touching/inside, near, mostly far
        segs = rng.normal(scale=scale, size=(k, 2, 2))
        if trial % 7 == 0:
            segs[0, 1] = segs[0, 0]  # a degenerate segment
        _same(segments_to_body(segs, robot.edges), ref_segments_to_body(segs, robot.edges))
        _same(_segments_to_body_near(segs, robot, 1.0), ref_segments_near(segs, robot, 1.0))
        pts = rng.normal(scale=scale, size=(k, 2))
        _same(points_to_body(pts, robot.edges), ref_points_to_body(pts, robot.edges))
        _same(_points_to_body_near(pts, robot, 1.0), ref_points_near(pts, robot, 1.0))
