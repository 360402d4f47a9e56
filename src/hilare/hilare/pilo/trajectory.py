"""A trajectory: a start pose and a chain of primitives, with its exact geometry ([K] §2.2.1).

Each piece starts where the previous one ends, with the same heading, so position and heading
are continuous by construction. Curvature is not: a line meeting an arc jumps from 0 to 1/R,
which asks for an infinite angular acceleration at non-zero speed (the reason [K] §7.1, digest
``seed-part3-band.md`` §3.1, says such paths force a stop at each junction).
:meth:`Trajectory.curvature_jumps` reports them; the speed profile slows down there.

The path parameter ``s`` is the travelled distance (see :mod:`hilare.pilo.primitives`). Turns
on the spot travel no distance: several poses share their ``s``. :meth:`Trajectory.pose_at`
is right-continuous: at such an ``s`` it gives the pose once the turns there are done.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray, Pose2D
from hilare.pilo.primitives import PathPiece, Primitive, Turn

CURVATURE_JUMP_TOLERANCE = 1e-9
"""Curvature differences [rad/m] below this are continuity, not jumps."""
END_TOLERANCE = 1e-9
"""Distances [m] this close to the end count as the end."""


@dataclass(frozen=True)
class CurvatureJump:
    """A junction where the curvature jumps while the robot keeps moving.

    Attributes:
        s: travelled distance of the junction [m].
        index: index of the piece that starts there.
        before, after: curvature at the end of the previous piece and at the start of this
            one [rad/m].
    """

    s: float
    index: int
    before: float
    after: float

    @property
    def size(self) -> float:
        """|after − before| [rad/m]."""
        return abs(self.after - self.before)


def compose_local(start: Pose2D, local: FloatArray) -> FloatArray:
    """Local poses (n, 3) of a piece expressed in the world, the piece starting at ``start``."""
    c, s = math.cos(start.theta), math.sin(start.theta)
    out = np.empty_like(local)
    out[:, 0] = start.x + c * local[:, 0] - s * local[:, 1]
    out[:, 1] = start.y + s * local[:, 0] + c * local[:, 1]
    out[:, 2] = start.theta + local[:, 2]
    return out


class Trajectory:
    """A start pose and a sequence of primitives.

    Args:
        start: pose at the start of the first piece (world frame).
        pieces: primitives (:class:`Line`, :class:`Arc`, :class:`Clothoid`,
            :class:`Anticlothoid`, :class:`Turn`), at least one.

    Raises:
        ValueError: no piece, a piece of another type, or a non-finite start pose.
    """

    def __init__(self, start: Pose2D, pieces: Sequence[Primitive]) -> None:
        if not isinstance(start, Pose2D) or not start.is_finite:
            raise ValueError(f"Trajectory: start must be a finite Pose2D, got {start!r}")
        pieces = tuple(pieces)
        if not pieces:
            raise ValueError("Trajectory: needs at least one piece")
        for index, piece in enumerate(pieces):
            if not isinstance(piece, (PathPiece, Turn)):
                raise ValueError(
                    f"Trajectory: piece {index} is a {type(piece).__name__}, not a primitive"
                )
        self.start = start
        self.pieces: tuple[Primitive, ...] = pieces
        starts: list[Pose2D] = []
        distances: list[float] = []
        pose, s = Pose2D(float(start.x), float(start.y), float(start.theta)), 0.0
        for piece in pieces:
            starts.append(pose)
            distances.append(s)
            if isinstance(piece, Turn):
                pose = Pose2D(pose.x, pose.y, pose.theta + piece.angle)
            else:
                end = compose_local(pose, piece.local_poses([piece.length]))[0]
                pose = Pose2D(float(end[0]), float(end[1]), float(end[2]))
                s += piece.length
        self.piece_starts: tuple[Pose2D, ...] = tuple(starts)
        """Pose at the start of each piece (θ not wrapped: it accumulates)."""
        self.piece_distances: FloatArray = np.array(distances)
        """Travelled distance at the start of each piece [m]."""
        self.piece_distances.setflags(write=False)
        self.length = s
        """Total travelled distance [m] (turns count 0)."""
        self.end_pose = pose.wrapped()
        """Pose at the end of the last piece (θ wrapped)."""
        self._path_indices = np.array(
            [i for i, p in enumerate(pieces) if isinstance(p, PathPiece)], dtype=np.int64
        )

    def __repr__(self) -> str:
        return f"Trajectory(start={self.start!r}, pieces={list(self.pieces)!r})"

    # --- geometry --------------------------------------------------------------------------
    def _locate(self, s: ArrayLike) -> tuple[FloatArray, np.ndarray]:
        """Distances (checked) and the index of the path piece holding each (right-continuous)."""
        dist = np.atleast_1d(np.asarray(s, dtype=np.float64))
        if not np.all(np.isfinite(dist)):
            raise ValueError("Trajectory: s must be finite")
        if np.any(dist < -END_TOLERANCE) or np.any(dist > self.length + END_TOLERANCE):
            raise ValueError(
                f"Trajectory: s must be in [0, {self.length:.6g}] m, got "
                f"[{dist.min():.6g}, {dist.max():.6g}]"
            )
        dist = np.clip(dist, 0.0, self.length)
        if self._path_indices.size == 0:
            return dist, np.full(dist.shape, -1, dtype=np.int64)
        starts = self.piece_distances[self._path_indices]
        slot = np.clip(np.searchsorted(starts, dist, side="right") - 1, 0, starts.size - 1)
        return dist, self._path_indices[slot]

    def piece_poses(self, index: int, u: ArrayLike) -> FloatArray:
        """World poses (n, 3) at distances ``u`` into path piece ``index`` (θ not wrapped)."""
        piece = self.pieces[index]
        if not isinstance(piece, PathPiece):
            raise ValueError(f"Trajectory: piece {index} is a Turn, it has no path")
        return compose_local(self.piece_starts[index], piece.local_poses(u))

    def poses_at(self, s: ArrayLike) -> FloatArray:
        """Poses (n, 3) ``[x, y, θ]`` (θ wrapped) at travelled distances ``s`` [m].

        Raises:
            ValueError: ``s`` not finite or outside [0, length].
        """
        dist, owner = self._locate(s)
        out = np.empty((dist.size, 3))
        for index in np.unique(owner):
            mask = owner == index
            if index < 0:
                out[mask] = self.end_pose.as_array()
                continue
            local = dist[mask] - self.piece_distances[index]
            out[mask] = self.piece_poses(int(index), local)
        at_end = dist >= self.length - END_TOLERANCE
        out[at_end] = self.end_pose.as_array()  # after any final turns (right-continuous)
        out[:, 2] = np.mod(out[:, 2] + math.pi, 2.0 * math.pi) - math.pi
        return out

    def pose_at(self, s: float) -> Pose2D:
        """The pose at travelled distance ``s`` [m], after the turns located there."""
        return Pose2D.from_array(self.poses_at(s)[0])

    def curvatures_at(self, s: ArrayLike) -> FloatArray:
        """Curvatures [rad/m] at travelled distances ``s`` (right-continuous; 0 if no path)."""
        dist, owner = self._locate(s)
        out = np.zeros(dist.size)
        for index in np.unique(owner):
            if index < 0:
                continue
            mask = owner == index
            piece = self.pieces[int(index)]
            assert isinstance(piece, PathPiece)
            local = np.minimum(dist[mask] - self.piece_distances[index], piece.length)
            out[mask] = piece.curvature(local)
        return out

    def curvature_at(self, s: float) -> float:
        """Curvature [rad/m] at travelled distance ``s`` (the piece starting there, if any)."""
        return float(self.curvatures_at(s)[0])

    # --- continuity ------------------------------------------------------------------------
    def moving_junction(self, index: int) -> bool:
        """True when the robot may pass the start of piece ``index`` without stopping.

        It must stop at a cusp (direction change) and around a turn on the spot.
        """
        if index <= 0 or index >= len(self.pieces):
            return False
        before, after = self.pieces[index - 1], self.pieces[index]
        return (
            isinstance(before, PathPiece)
            and isinstance(after, PathPiece)
            and before.reverse == after.reverse
        )

    def curvature_jumps(self, tolerance: float = CURVATURE_JUMP_TOLERANCE) -> list[CurvatureJump]:
        """The junctions passed without stopping where the curvature jumps by > ``tolerance``."""
        jumps = []
        for index in range(1, len(self.pieces)):
            if not self.moving_junction(index):
                continue
            before, after = self.pieces[index - 1], self.pieces[index]
            assert isinstance(before, PathPiece) and isinstance(after, PathPiece)
            if abs(after.curvature_start - before.curvature_end) > tolerance:
                jumps.append(
                    CurvatureJump(
                        float(self.piece_distances[index]),
                        index,
                        before.curvature_end,
                        after.curvature_start,
                    )
                )
        return jumps

    @property
    def is_curvature_continuous(self) -> bool:
        """True when no curvature jump is passed at speed (stops at cusps and turns excluded)."""
        return not self.curvature_jumps()

    def cusps(self) -> list[float]:
        """Travelled distances where the direction of travel reverses [m]."""
        out = []
        previous: PathPiece | None = None
        for index, piece in enumerate(self.pieces):
            if isinstance(piece, PathPiece):
                if previous is not None and previous.reverse != piece.reverse:
                    out.append(float(self.piece_distances[index]))
                previous = piece
        return out

    def heading_change(self) -> float:
        """Total heading change along the trajectory, unwrapped [rad]."""
        return float(sum(p.heading_change for p in self.pieces))

    def end_heading_unwrapped(self) -> float:
        """θ at the end without wrapping (start θ plus every heading change) [rad]."""
        return self.start.theta + self.heading_change()

