"""Footprint against obstacles: footprint polygon at a pose, clearance, collision test.

Static obstacles are searched through the world's cached shapely ``STRtree``; moving ones are
placed at time ``t`` and checked directly. Solid obstacles (polygons, boxes) contain their
inside, so a footprint inside one collides; segments and polylines are thin walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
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


CERTIFICATE_SLACK = 1e-9
"""[m] kept below a clearance certificate's bound, far above shapely's rounding of it."""


def footprint_reach(profile: RobotProfile) -> float:
    """Largest distance from ``base_link`` to a point of the footprint [m] (a vertex's)."""
    fp = np.asarray(profile.footprint, dtype=np.float64)
    return float(np.hypot(fp[:, 0], fp[:, 1]).max())


@dataclass(frozen=True)
class ClearanceCertificate:
    """The footprint's clearance at one pose, as proof that nearby poses are free.

    A point of the footprint moves by at most ``|Δp| + reach·|Δθ|`` between two poses, so
    the footprint at ``pose`` stays farther than ``clearance`` minus that from every
    obstacle that does not move. :meth:`proves_free` says so only when the difference exceeds
    the margin (by :data:`CERTIFICATE_SLACK`): :func:`collides` would return False there, and
    need not be asked.
    """

    pose: Pose2D
    clearance: float
    reach: float

    def proves_free(self, pose: Pose2D, margin: float = 0.0) -> bool:
        """Whether the footprint at ``pose`` is certainly farther than ``margin`` from
        every static obstacle."""
        turn = abs(math.remainder(pose.theta - self.pose.theta, 2.0 * math.pi))
        shift = math.hypot(pose.x - self.pose.x, pose.y - self.pose.y) + self.reach * turn
        return self.clearance - shift > margin + CERTIFICATE_SLACK
