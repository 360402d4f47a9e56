"""What the laser saw and can no longer see: a short local memory of its geometry.

Hilare2's laser looks ahead (180°, mounted 0.40 m in front of the axle). Once an obstacle is
behind that line — a door jamb the robot is passing, a box it has just gone round — only the
sonars see it, and not closer than their minimum range: a robot turning in a doorway swept its
rear corner into the jamb (randomised sweep, seeds 1, 26, 44). Avoid therefore keeps the laser's
geometry near the robot as points on a grid in the odometric frame (one per cell) and gives
back those now *behind* the laser's line, which the node hands to the braking constraints only
(``ObstacleSet.safety_points``): as obstacles of the potential field, unmatched with the map,
they held the robot in front of a 1.05 m door. An acquisition clears a remembered cell only
where it *shows free space* there (:func:`seen_free`): the cell, widened by its size and the
range noise, lies inside the laser's field (the half-plane ahead of its line) and no current
geometry in that bearing window is nearer than the cell, so the beams went past it. Cells
beside the laser's line (grazing beams: a jamb tip edge-on, randomised sweep seed 26, was
forgotten one scan after it was seen, then the rear corner swept into it) and cells occluded
by nearer geometry are kept; what moved away is forgotten; a cell not seen again is
forgotten after ``duration``. No rclpy here.
"""

from __future__ import annotations

import math

import numpy as np

from hilare.models.geometry import Pose2D

CELL = 0.05
"""[m] grid of the memory: segments are sampled at this spacing, one point kept per cell."""
FREE_MARGIN = CELL
"""[m] a cell counts as seen free when the beams within this of it, sideways, reach this far
past it: the cell's half-diagonal (0.035 m) plus the laser's range noise (σ = 0.015 m)."""


def _sample(segments: np.ndarray, points: np.ndarray, spacing: float) -> np.ndarray:
    """Points along ``segments`` (K, 4) every ``spacing`` (ends included), and ``points``."""
    out = [points.reshape(-1, 2)]
    for x1, y1, x2, y2 in segments.reshape(-1, 4):
        n = max(1, math.ceil(math.hypot(x2 - x1, y2 - y1) / spacing))
        t = np.linspace(0.0, 1.0, n + 1)
        out.append(np.column_stack([x1 + t * (x2 - x1), y1 + t * (y2 - y1)]))
    return np.concatenate(out)


def _bearing_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| of angles in [0, π]."""
    return np.abs(np.remainder(a - b + math.pi, 2.0 * math.pi) - math.pi)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product, broadcast."""
    return np.asarray(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])


def _rays_cross(rays: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(P,) whether any of ``segments`` (K, 4) crosses each ray from the origin to ``rays``
    (P, 2)."""
    a, d = segments[:, :2], segments[:, 2:] - segments[:, :2]
    den = _cross(rays[:, None, :], d[None, :, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross(a[None, :, :], d[None, :, :]) / den  # along the ray, 0..1
        u = _cross(a[None, :, :], rays[:, None, :]) / den  # along the segment, 0..1
    crossed = (np.abs(den) > 1e-12) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    return np.asarray(crossed.any(axis=1))


def seen_free(cells: np.ndarray, segments: np.ndarray, points: np.ndarray,
              reach: float, margin: float = FREE_MARGIN) -> np.ndarray:
    """Which ``cells`` (P, 2) an acquisition shows free, all in the laser's frame (x ahead).

    A cell at range ``r`` is seen free when its bearing window (half-width ``atan(margin /
    r)``) lies inside the 180° field ahead of the laser, ``r <= reach``, and nothing of the
    acquisition (``segments`` (K, 4), ``points`` (M, 2)) lies in that window nearer than
    ``r + margin``: no point or segment end in it that near, and no segment across its middle
    or edge rays to ``r + margin``. Grazing beams at the field's edge and occluded cells are
    not seen free.
    """
    cells = cells.reshape(-1, 2)
    r = np.hypot(cells[:, 0], cells[:, 1])
    bearing = np.arctan2(cells[:, 1], cells[:, 0])
    window = np.arctan2(margin, r)
    free = (np.abs(bearing) + window <= 0.5 * math.pi) & (r <= reach)
    candidates = np.flatnonzero(free)
    if not len(candidates):
        return free
    r, bearing, window = r[candidates], bearing[candidates], window[candidates]
    reach_out = r + margin
    segments = segments.reshape(-1, 4)
    hits = np.concatenate([points.reshape(-1, 2), segments.reshape(-1, 2)])
    hit_r = np.hypot(hits[:, 0], hits[:, 1])
    hits, hit_r = hits[hit_r < reach_out.max()], hit_r[hit_r < reach_out.max()]
    blocked = np.zeros(len(candidates), dtype=bool)
    if len(hits):
        hit_bearing = np.arctan2(hits[:, 1], hits[:, 0])
        blocked = np.any((_bearing_gap(bearing[:, None], hit_bearing[None, :])
                          <= window[:, None]) & (hit_r[None, :] < reach_out[:, None]), axis=1)
    if len(segments):
        for side in (0.0, -1.0, 1.0):  # a segment across the window, ends outside it
            open_ = ~blocked
            if not open_.any():
                break
            phi = bearing[open_] + side * window[open_]
            rays = reach_out[open_, None] * np.column_stack((np.cos(phi), np.sin(phi)))
            blocked[np.flatnonzero(open_)] = _rays_cross(rays, segments)
    free[candidates] = ~blocked
    return free


class LaserMemory:
    """Laser geometry near the robot, for what is now behind the laser (module docstring).

    Args:
        duration: a cell not seen again is forgotten this long after it was [s] (0: none).
        radius: geometry is kept, and given back, within this distance of the robot [m].
        line_x: robot-frame x of the laser's line (its mount): the laser sees what is ahead.
        reach: how far ahead an acquisition clears the cells it sees [m] (the laser's range).
    """

    def __init__(self, duration: float, radius: float, line_x: float, reach: float) -> None:
        for name, value in (("duration", duration), ("radius", radius), ("reach", reach)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        self.duration, self.radius, self.line_x, self.reach = duration, radius, line_x, reach
        self._cells: dict[tuple[int, int], tuple[float, float, float]] = {}
        """cell -> (x, y, time seen) in the odometric frame."""
        self._last = -math.inf

    def __len__(self) -> int:
        return len(self._cells)

    def remember(self, acquired: float, pose: Pose2D, segments: np.ndarray,
                 points: np.ndarray) -> None:
        """A new acquisition (robot frame at ``pose``, its odometric pose then)."""
        if self.duration <= 0.0 or acquired == self._last:
            return
        if acquired < self._last:
            self._cells.clear()  # the clock went back (a replay loop): start again
        self._last = acquired
        if self._cells:  # forget what this scan shows free (moved away), keep the rest
            keys = list(self._cells)
            xy = np.array([self._cells[k][:2] for k in keys])
            mount = np.array([self.line_x, 0.0])  # the laser, on the robot's axis
            seen = seen_free(pose.inverse().transform_points(xy) - mount,
                             segments.reshape(-1, 4) - np.tile(mount, 2),
                             points.reshape(-1, 2) - mount, self.reach)
            for k in np.flatnonzero(seen).tolist():
                del self._cells[keys[k]]
        near = _sample(segments, points, CELL)
        near = near[np.hypot(near[:, 0], near[:, 1]) <= self.radius + 2.0]  # room to move
        if near.size:
            for x, y in pose.transform_points(near).tolist():
                self._cells[(math.floor(x / CELL), math.floor(y / CELL))] = (x, y, acquired)

    def behind(self, pose: Pose2D, now: float) -> np.ndarray:
        """(P, 2) remembered points behind the laser's line at ``pose`` and within ``radius``,
        in the robot frame at ``pose``, ordered by bearing; cells older than ``duration`` are
        dropped first."""
        old = [k for k, (_, _, t) in self._cells.items() if now - t > self.duration]
        for k in old:
            del self._cells[k]
        if not self._cells:
            return np.zeros((0, 2))
        local = pose.inverse().transform_points(
            np.array([(x, y) for x, y, _ in self._cells.values()]))
        kept = local[(local[:, 0] < self.line_x) & (np.hypot(*local.T) <= self.radius)]
        # in the order a scan round the robot would give them, so that the points of one wall
        # are neighbours (Avoid keeps one point per run of close points)
        return kept[np.argsort(np.arctan2(kept[:, 1], kept[:, 0]), kind="stable")]
