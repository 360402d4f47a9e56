"""Planar rigid transforms and array helpers (REP-103: x forward, y left, θ counter-clockwise).

A :class:`Pose2D` is the pose of a child frame in its parent frame (``base_link`` in ``map``,
``laser`` in ``base_link``...). ``parent_T_child.compose(child_T_grandchild)`` is the pose of the
grandchild in the parent, and ``pose.transform_points`` maps points expressed in the child frame
into the parent frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
"""Arrays of float64, the type of every geometric array in :mod:`hilare.models`."""

TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """``angle`` brought into [-π, π) [rad]."""
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_angles(angles: ArrayLike) -> FloatArray:
    """Element-wise :func:`wrap_angle`, into [-π, π) [rad]."""
    a = np.asarray(angles, dtype=np.float64)
    return np.mod(a + math.pi, TWO_PI) - math.pi


def rotation_matrix(theta: float) -> FloatArray:
    """The 2×2 matrix rotating vectors by ``theta`` [rad]."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]], dtype=np.float64)


def as_points(points: ArrayLike, what: str = "points") -> FloatArray:
    """``points`` as a float64 (N, 2) array; a single (2,) point becomes (1, 2).

    Raises:
        ValueError: the shape is not (N, 2) or (2,), or a coordinate is not finite.
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.shape == (2,):
        arr = arr.reshape(1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{what} must have shape (N, 2), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite")
    return arr


@dataclass(frozen=True)
class Pose2D:
    """Pose of a frame in its parent: position [m] and heading [rad].

    ``theta`` is stored as given; :meth:`compose` and :meth:`inverse` return wrapped headings.
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    wrap_angle = staticmethod(wrap_angle)

    @classmethod
    def from_array(cls, values: ArrayLike) -> Pose2D:
        """A pose from ``[x, y, theta]``."""
        arr = np.asarray(values, dtype=np.float64).reshape(-1)
        if arr.shape != (3,):
            raise ValueError(f"a pose needs 3 values [x, y, theta], got {arr.shape[0]}")
        return cls(float(arr[0]), float(arr[1]), float(arr[2]))

    def as_array(self) -> FloatArray:
        """``[x, y, theta]`` as a float64 array."""
        return np.array([self.x, self.y, self.theta], dtype=np.float64)

    @property
    def position(self) -> FloatArray:
        """``[x, y]`` as a float64 array."""
        return np.array([self.x, self.y], dtype=np.float64)

    @property
    def is_finite(self) -> bool:
        """True when x, y and θ are all finite."""
        return math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.theta)

    def wrapped(self) -> Pose2D:
        """The same pose with θ in [-π, π)."""
        return Pose2D(self.x, self.y, wrap_angle(self.theta))

    def compose(self, other: Pose2D) -> Pose2D:
        """``self ⊕ other``: ``other`` (given in this frame) expressed in this frame's parent."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.theta + other.theta),
        )

    def inverse(self) -> Pose2D:
        """The parent's pose in this frame, so that ``p.compose(p.inverse())`` is the identity."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            -c * self.x - s * self.y,
            s * self.x - c * self.y,
            wrap_angle(-self.theta),
        )

    def relative_to(self, reference: Pose2D) -> Pose2D:
        """This pose expressed in the frame of ``reference`` (both given in the same parent)."""
        return reference.inverse().compose(self)

    def transform_points(self, points: ArrayLike) -> FloatArray:
        """Points (N, 2) given in this frame, expressed in the parent frame (N, 2)."""
        pts = np.asarray(points, dtype=np.float64)
        single = pts.shape == (2,)
        pts = pts.reshape(-1, 2)
        c, s = math.cos(self.theta), math.sin(self.theta)
        out = np.empty_like(pts)
        out[:, 0] = self.x + c * pts[:, 0] - s * pts[:, 1]
        out[:, 1] = self.y + s * pts[:, 0] + c * pts[:, 1]
        return out.reshape(2) if single else out

    def inverse_transform_points(self, points: ArrayLike) -> FloatArray:
        """Points (N, 2) given in the parent frame, expressed in this frame (N, 2)."""
        pts = np.asarray(points, dtype=np.float64)
        single = pts.shape == (2,)
        pts = pts.reshape(-1, 2)
        c, s = math.cos(self.theta), math.sin(self.theta)
        dx = pts[:, 0] - self.x
        dy = pts[:, 1] - self.y
        out = np.empty_like(pts)
        out[:, 0] = c * dx + s * dy
        out[:, 1] = -s * dx + c * dy
        return out.reshape(2) if single else out

    def distance_to(self, other: Pose2D) -> float:
        """Euclidean distance between the two positions [m]."""
        return math.hypot(other.x - self.x, other.y - self.y)


IDENTITY = Pose2D()
"""The identity pose."""


def polar_to_points(ranges: ArrayLike, angles: ArrayLike) -> FloatArray:
    """Points (N, 2) at ``ranges`` [m] along ``angles`` [rad] from the origin of a frame.

    Non-finite ranges give non-finite points; filter them first when that matters.
    """
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
