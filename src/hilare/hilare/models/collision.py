"""Footprint against obstacles: footprint polygon at a pose, clearance, collision test.

Static obstacles are searched through the world's cached shapely ``STRtree``; moving ones are
placed at time ``t`` and checked directly. Solid obstacles (polygons, boxes) contain their
inside, so a footprint inside one collides; segments and polylines are thin walls.
"""

from __future__ import annotations

import math

import shapely
from shapely.geometry import Polygon

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare.models.world import World


def footprint_at(profile: RobotProfile, pose: Pose2D) -> Polygon:
    """The robot's footprint polygon with ``base_link`` at ``pose`` (world frame)."""
    return Polygon(pose.transform_points(profile.footprint))


def clearance(
    profile: RobotProfile,
    pose: Pose2D,
    world: World,
    t: float = 0.0,
    known_only: bool = False,
) -> float:
    """Smallest distance from the footprint at ``pose`` to an obstacle at time ``t`` [m].

    0 when touching or overlapping; ``math.inf`` in a world without (known) obstacles.
    """
    fp = footprint_at(profile, pose)
    best = math.inf
    tree, _ = world.static_index(known_only)
    if tree is not None:
        _, dist = tree.query_nearest(fp, return_distance=True, all_matches=False)
        if len(dist):
            best = float(dist[0])
    moving = world.moving_geometries(t, known_only)
    if moving:
        best = min(best, float(shapely.distance(fp, moving).min()))
    return best


def collides(
    profile: RobotProfile,
    pose: Pose2D,
    world: World,
    t: float = 0.0,
    margin: float = 0.0,
    known_only: bool = False,
) -> bool:
    """True when the footprint at ``pose`` touches an obstacle or comes within ``margin`` [m]."""
    if margin < 0.0:
        raise ValueError(f"margin must be >= 0, got {margin!r}")
    fp = footprint_at(profile, pose)
    tree, _ = world.static_index(known_only)
    if tree is not None:
        if margin > 0.0:
            found = tree.query(fp, predicate="dwithin", distance=margin)
        else:
            found = tree.query(fp, predicate="intersects")
        if len(found):
            return True
    moving = world.moving_geometries(t, known_only)
    if moving:
        return bool(shapely.distance(fp, moving).min() <= margin)
    return False
