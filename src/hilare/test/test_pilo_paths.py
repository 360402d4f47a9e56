"""Pilo trajectories from polylines and from YAML/JSON lists (no ROS)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import yaml

from hilare.models.geometry import Pose2D, wrap_angle
from hilare.pilo.core import (
    Anticlothoid,
    Arc,
    Clothoid,
    Line,
    Trajectory,
    Turn,
    corner_blends,
    trajectory_from_dicts,
    trajectory_from_poses,
    trajectory_to_dicts,
)

P1 = np.array([(0.0, 0.0), (6.0, 0.0), (9.0, 3.0), (13.0, 3.0)])
"""The T-shaped polyline of Avoid scenario P1 (digest ``seed-part1-avoid.md`` §5)."""


def dense(traj: Trajectory, step: float = 0.002) -> np.ndarray:
    return traj.poses_at(np.linspace(0.0, traj.length, int(traj.length / step) + 2))


def nearest_distance(traj: Trajectory, point: tuple[float, float], step: float = 0.002) -> float:
    """Distance from ``point`` to the trajectory: dense samples, then refined around the best."""
    s = np.linspace(0.0, traj.length, int(traj.length / step) + 2)
    for _ in range(3):
        poses = traj.poses_at(s)
        d = np.hypot(poses[:, 0] - point[0], poses[:, 1] - point[1])
        best = int(np.argmin(d))
        s = np.linspace(s[max(best - 1, 0)], s[min(best + 1, s.size - 1)], 201)
    return float(d.min())


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) to the polyline (m, 2)."""
    best = np.full(points.shape[0], np.inf)
    for a, b in itertools.pairwise(polyline):
        ab = b - a
        t = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(points - (a + t[:, None] * ab)).T))
    return best


@pytest.mark.parametrize("use_clothoids", [True, False])
def test_p1_polyline_becomes_a_trajectory_within_the_stated_corner_cut(
        use_clothoids: bool) -> None:
    traj = trajectory_from_poses(P1, corner_radius=0.5, use_clothoids=use_clothoids)
    blends = corner_blends(P1, 0.5, use_clothoids)
    assert [b.index for b in blends] == [1, 2]
    assert [b.deflection for b in blends] == pytest.approx([math.pi / 4, -math.pi / 4])
    assert (traj.start.x, traj.start.y, traj.start.theta) == (0.0, 0.0, 0.0)
    end = traj.end_pose
    assert (end.x, end.y) == pytest.approx((13.0, 3.0), abs=1e-9)
    assert end.theta == pytest.approx(0.0, abs=1e-9)
    # smooth when blended with clothoids; plain arcs jump (0 -> 1/R) at all four junctions
    assert len(traj.curvature_jumps()) == (0 if use_clothoids else 4)
    assert np.max(np.abs(traj.curvatures_at(np.linspace(0, traj.length, 3001)))) <= 2.0 + 1e-9
    for blend in blends:
        nearest = nearest_distance(traj, blend.vertex)
        assert nearest <= blend.corner_cut + 1e-9  # the stated bound holds
        assert nearest >= blend.corner_cut - 1e-9  # and is the real distance, not a loose one
        assert blend.radius == 0.5
    poses = dense(traj)
    # nowhere farther from the polyline than the largest corner cut
    assert distance_to_polyline(poses[:, :2], P1).max() <= max(b.corner_cut for b in blends) + 1e-6


def test_plain_arc_corner_cut_is_the_circle_formula() -> None:
    radius, phi = 0.5, math.pi / 4
    (blend, _) = corner_blends(P1, radius, use_clothoids=False)
    assert blend.corner_cut == pytest.approx(radius * (1 / math.cos(phi / 2) - 1), abs=1e-12)
    assert blend.tangent_distance == pytest.approx(radius * math.tan(phi / 2), abs=1e-12)
    # clothoids push the arc inward: a slightly larger cut and tangent distance
    (spiral, _) = corner_blends(P1, radius, use_clothoids=True)
    assert blend.corner_cut < spiral.corner_cut < 1.2 * blend.corner_cut
    assert spiral.tangent_distance > blend.tangent_distance


def test_max_corner_cut_lowers_the_radius() -> None:
    traj = trajectory_from_poses(P1, corner_radius=2.0, max_corner_cut=0.03)
    blends = corner_blends(P1, 2.0, max_corner_cut=0.03)
    assert all(b.corner_cut == pytest.approx(0.03) and b.radius < 2.0 for b in blends)
    for blend in blends:
        assert nearest_distance(traj, blend.vertex) <= 0.03 + 1e-9


def test_short_legs_shrink_the_blend_and_reversals_turn_on_the_spot() -> None:
    zigzag = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 0.2), (3.0, 0.2), (0.0, 0.2)])
    traj = trajectory_from_poses(zigzag, corner_radius=1.0)
    blends = corner_blends(zigzag, 1.0)
    assert [b.index for b in blends] == [1, 2, 3]
    first, second, reversal = blends
    # the 0.2 m leg is shared by two blends: each uses at most half of it
    assert first.tangent_distance <= 0.1 + 1e-12 and second.tangent_distance <= 0.1 + 1e-12
    assert first.radius < 1.0
    assert reversal.radius == 0.0 and reversal.pieces == (Turn(math.pi),)
    end = traj.end_pose
    assert (end.x, end.y) == pytest.approx((0.0, 0.2), abs=1e-9)
    assert abs(wrap_angle(end.theta - math.pi)) < 1e-9
    assert np.max(distance_to_polyline(dense(traj)[:, :2], zigzag)) <= max(
        b.corner_cut for b in blends) + 1e-6


def test_headings_add_turns_at_the_ends_only_when_given() -> None:
    with_headings = trajectory_from_poses([(0, 0, math.pi / 2), (2, 0, 0.3), (2, 2, math.pi)])
    assert isinstance(with_headings.pieces[0], Turn)
    assert with_headings.pieces[0].angle == pytest.approx(-math.pi / 2)
    assert isinstance(with_headings.pieces[-1], Turn)
    assert with_headings.pieces[-1].angle == pytest.approx(math.pi / 2)
    assert with_headings.start.theta == pytest.approx(math.pi / 2)
    assert with_headings.end_pose.theta == pytest.approx(wrap_angle(math.pi))
    as_poses = trajectory_from_poses([Pose2D(0, 0, math.pi / 2), Pose2D(2, 0), Pose2D(2, 2,
                                                                                     math.pi)])
    assert as_poses.pieces == with_headings.pieces
    points_only = trajectory_from_poses(np.array([(0, 0), (2, 0), (2, 2)]))
    assert not any(isinstance(p, Turn) for p in points_only.pieces)
    assert points_only.start.theta == 0.0
    ignored = trajectory_from_poses([(0, 0, 1.0), (2, 0, 0.0)], turn_to_headings=False)
    assert ignored.pieces == (Line(2.0),)


def test_repeated_points_are_dropped() -> None:
    repeated = np.array([(0, 0), (0, 0), (6, 0), (6, 0), (6, 0), (9, 3), (13, 3), (13, 3)])
    assert trajectory_from_poses(repeated).pieces == trajectory_from_poses(P1).pieces
    collinear = trajectory_from_poses(np.array([(0, 0), (1, 0), (2, 0), (5, 0)]))
    assert collinear.length == pytest.approx(5.0)
    assert all(isinstance(p, Line) for p in collinear.pieces)


@pytest.mark.parametrize("poses,match", [
    (np.array([(1.0, 2.0)]), "at least 2 points"),
    (np.array([(1.0, 2.0), (1.0, 2.0), (1.0, 2.0)]), "all points coincide"),
    (np.array([(0.0, 0.0), (math.nan, 1.0)]), "pose 1 is not finite"),
    (np.array([(0.0, 0.0), (1.0, math.inf)]), "pose 1 is not finite"),
    (np.zeros((3, 4)), r"shape \(n, 2\) or \(n, 3\)"),
    ([("a", "b"), (1, 2)], "not numbers"),
    ("0,0 1,1", "expected a sequence"),
])
def test_degenerate_polylines_are_refused(poses: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        trajectory_from_poses(poses)  # type: ignore[arg-type]


@pytest.mark.parametrize("kwargs,match", [
    ({"corner_radius": 0.0}, "corner_radius must be"),
    ({"corner_radius": math.nan}, "corner_radius must be"),
    ({"max_corner_cut": -1.0}, "max_corner_cut must be"),
    ({"clothoid_fraction": 1.5}, "clothoid_fraction must be in"),
])
def test_bad_blend_options_are_refused(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        trajectory_from_poses(P1, **kwargs)  # type: ignore[arg-type]


# --- dictionaries ----------------------------------------------------------------------------
def test_yaml_list_builds_the_pieces_and_round_trips() -> None:
    text = """
    - line: 6.0
    - arc: {radius: 1.0, angle: 0.785}
    - clothoid: {length: 1, k0: 0, k1: 0.5}
    - anticlothoid: {length: 1, k0: 0.5}
    - line: {length: 2, reverse: true}
    - turn: -1.57
    """
    traj = trajectory_from_dicts(yaml.safe_load(text), start=Pose2D(1.0, 0.0, 0.0))
    assert traj.pieces == (Line(6.0), Arc(1.0, 0.785), Clothoid(1.0, 0.0, 0.5),
                           Anticlothoid(1.0, 0.5), Line(2.0, reverse=True), Turn(-1.57))
    assert traj.start == Pose2D(1.0, 0.0, 0.0)
    again = trajectory_from_dicts(trajectory_to_dicts(traj), start=traj.start)
    assert again.pieces == traj.pieces
    assert type(again.pieces[3]) is Anticlothoid


@pytest.mark.parametrize("items,match", [
    ([{"line": 1.0}, {"arc": {"radius": -1.0, "angle": 1.0}}],
     r"entry 1 \(\{'arc'.*Arc: radius must be > 0"),
    ([{"spiral": 1.0}], "entry 0.*unknown primitive 'spiral'"),
    ([{"line": 1.0, "arc": {}}], "entry 0.*one key"),
    ([{"arc": {"radius": 1.0}}], "entry 0.*arc: missing angle"),
    ([{"arc": 1.0}], "entry 0.*arc needs a mapping"),
    ([{"clothoid": {"length": 1, "k0": 0, "k1": 1, "colour": 2}}], "unknown keys.*colour"),
    ([{"line": {"length": 1, "reverse": "no"}}], "Line: reverse must be true or false"),
    ([{"turn": {"angle": 1.0, "reverse": True}}], "turn: unknown keys.*reverse"),
    (["line"], "entry 0.*mapping"),
    ([], "empty"),
    ({"line": 1.0}, "expected a list"),
])
def test_bad_dict_entries_are_refused_by_index(items: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        trajectory_from_dicts(items)  # type: ignore[arg-type]
