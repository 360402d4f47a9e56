"""Simulated range sensors: the horizontal laser scanner and the 32-sonar ring.

Both go through :func:`hilare.models.raycast.cast`, so the simulator and US_VIR see the same
geometry. Randomness comes only from the ``numpy.random.Generator`` passed to each call (None:
noise-free), and every call draws the same number of variates whatever the scene, so the same
seed and the same calls give the same readings.

Range conventions (REP-117, as ``sensor_msgs/LaserScan`` and ``sensor_msgs/Range`` expect):

* ``+inf``: no return within ``range_max`` (nothing there, an echo lost by specular
  reflection, or a measure beyond ``range_max`` after noise);
* ``-inf``: an object closer than ``range_min`` (the measure, noise included, is below it);
* finite values lie in ``[range_min, range_max]``.

Sonar model (digest ``seed-architecture.md`` §3.1-3.3, parameters in
:class:`~hilare.models.robot.SonarModelSpec`):

* **cone**: ``rays_per_cone`` rays spread evenly over ±``cone_half_angle`` around the axis (the
  axis is one of them); the sensor reports the nearest echo of its rays, so the cone range is
  never more than the axis range [K Fig. 2.6, ch. 2.3.1];
* **specular loss**: a ray hitting a ``smooth`` segment with an incidence (angle to the
  normal) above ``specular_critical_angle`` returns nothing; the wall still blocks the ray;
* **noise**: Gaussian, σ = ``noise_sigma`` + ``noise_fraction``·range;
* **rebound (cross-talk)**, Simult mode with ``crosstalk`` on: the axis wave of sensor c1
  reflects off the wall it hits at distance l1 with incidence θ and comes back to the face at
  a lateral offset l1·tan 2θ, spread by the cone; a neighbour c2 on the same face whose offset
  falls inside that spread hears it at time t'2 = (l1/v)(1 + 1/cos 2θ), i.e. at range
  (l1/2)(1 + 1/cos 2θ) [K B.2, Fig. B.4], and reports it when it arrives before its own echo;
* **Select** mode fires one sensor per call, cycling through ``active`` (or the whole ring);
  the others report nothing (``fired`` False, range ``+inf``). **Simult** fires ``active`` (or
  all) together.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.range_kernels import noisy_rep117_float32
from hilare.models.raycast import RayHits, cast, cast_ranges
from hilare.models.robot import LaserSpec, RobotProfile, SonarModelSpec, SonarSpec
from hilare.models.world import SegmentSet

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

SIMULT = "simult"
SELECT = "select"
MODES = (SIMULT, SELECT)

_MAX_REBOUND_ANGLE = math.radians(89.0)
"""Reflected directions are clipped to this angle from the face normal (tan stays finite)."""
_NO_NOISE = np.empty(0)


def apply_range_limits(ranges: ArrayLike, range_min: float, range_max: float) -> FloatArray:
    """REP-117 encoding: ``-inf`` below ``range_min``, ``+inf`` above ``range_max`` or missing."""
    r = np.array(ranges, dtype=np.float64)
    r[np.isnan(r)] = np.inf
    r[r > range_max] = np.inf
    r[r < range_min] = -np.inf
    return r


class LaserModel:
    """A horizontal scanner with Gaussian range noise (:class:`~hilare.models.robot.LaserSpec`)."""

    def __init__(self, spec: LaserSpec) -> None:
        self.spec = spec
        self._angles = spec.angles()
        self._angles.setflags(write=False)
        self._noise_and_limits = (float(spec.sigma), float(spec.range_min),
                                  float(spec.range_max))

    @property
    def angles(self) -> FloatArray:
        """Beam angles in the laser frame [rad] (``angle_min`` + i·``angle_increment``)."""
        return self._angles

    def pose_in(self, robot_pose: Pose2D) -> Pose2D:
        """The laser frame in the world for the robot at ``robot_pose``."""
        return robot_pose.compose(self.spec.mount)

    def cast(self, segments: SegmentSet, robot_pose: Pose2D) -> RayHits:
        """Noise-free beams (ranges ``+inf`` beyond ``range_max``, none clipped below)."""
        lp = self.pose_in(robot_pose)
        return cast(lp.position, self._angles + lp.theta, segments, self.spec.range_max)

    def scan(
        self,
        segments: SegmentSet,
        robot_pose: Pose2D,
        rng: Optional[np.random.Generator],
    ) -> tuple[NDArray[np.float32], FloatArray]:
        """One scan from ``robot_pose``.

        Returns:
            ``(ranges, true_ranges)``: the measured ranges as float32 with REP-117 infinities
            (``beam_count`` values, angle order), and the noise-free float64 distances to the
            first obstacle (``+inf`` when none within ``range_max``; not clipped below
            ``range_min``).
        """
        lp = self.pose_in(robot_pose)
        true_ranges = cast_ranges(lp.position, self._angles + lp.theta, segments,
                                  self.spec.range_max)
        noise = _NO_NOISE
        if rng is not None and self.spec.sigma > 0.0:
            noise = rng.standard_normal(size=(true_ranges.shape[0],))
        # true + σ·noise, then apply_range_limits and float32, in one compiled loop
        ranges = noisy_rep117_float32(true_ranges, noise, *self._noise_and_limits)
        return ranges, true_ranges


@dataclass(frozen=True, eq=False)
class SonarReading:
    """One acquisition of the ring; arrays follow the ring's sensor order.

    Attributes:
        indices: (K,) belt numbers of the sensors (1..32).
        ranges: (K,) measured ranges [m] with REP-117 infinities; ``+inf`` for sensors not
            fired this cycle.
        hit: (K,) an echo was measured within [range_min, range_max].
        fired: (K,) the sensor fired (and listened) this cycle.
        true_ranges: (K,) noise-free range of the echo reported (cone or rebound), ``+inf``
            when none; not clipped by the range limits.
        crosstalk: (K,) the echo reported is a neighbour's rebound.
        ray_ranges: (K, rays_per_cone) per-ray echo ranges, ``+inf`` for misses, specular
            losses and sensors not fired; the middle column is the axis.
        mode: ``simult`` or ``select``.
        robot_pose: the robot pose at acquisition.
    """

    indices: IntArray
    ranges: FloatArray
    hit: BoolArray
    fired: BoolArray
    true_ranges: FloatArray
    crosstalk: BoolArray
    ray_ranges: FloatArray
    mode: str
    robot_pose: Pose2D

    def range_of(self, index: int) -> float:
        """The measured range of the sensor numbered ``index`` on the belt."""
        pos = np.flatnonzero(self.indices == index)
        if pos.size == 0:
            raise KeyError(f"no sonar {index} in this reading")
        return float(self.ranges[pos[0]])


class SonarRing:
    """The sonar ring: cone sampling, specular loss, noise, rebound, Select/Simult firing.

    Args:
        sonars: the sensors, in belt order within each face (neighbours are consecutive
            sensors of the same face).
        model: how every sensor senses.
    """

    def __init__(self, sonars: Sequence[SonarSpec], model: SonarModelSpec) -> None:
        self.sonars = tuple(sonars)
        self.model = model
        self.indices = np.array([s.index for s in self.sonars], dtype=np.int64)
        if len(set(self.indices.tolist())) != len(self.sonars):
            raise ValueError("sonar indices must be unique")
        self._position = {int(i): k for k, i in enumerate(self.indices)}
        self._mx = np.array([s.mount.x for s in self.sonars], dtype=np.float64)
        self._my = np.array([s.mount.y for s in self.sonars], dtype=np.float64)
        self._myaw = np.array([s.mount.theta for s in self.sonars], dtype=np.float64)
        self._offsets = model.ray_offsets()
        pairs = []
        for k in range(len(self.sonars) - 1):
            if self.sonars[k].face == self.sonars[k + 1].face:
                pairs.append((k, k + 1))
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self._cursor = 0

    @classmethod
    def from_profile(cls, profile: RobotProfile) -> SonarRing:
        """The ring of a robot profile."""
        return cls(profile.sonars, profile.sonar_model)

    def __len__(self) -> int:
        return len(self.sonars)

    @property
    def neighbours(self) -> list[tuple[int, int]]:
        """Belt numbers of the neighbouring pairs (same face, consecutive)."""
        return [(int(self.indices[i]), int(self.indices[j])) for i, j in self._pairs]

    def reset(self) -> None:
        """Restart the Select sequence at its first sensor."""
        self._cursor = 0

    def positions_of(self, indices: Sequence[int]) -> IntArray:
        """Ring positions of belt numbers (ValueError for an unknown one)."""
        try:
            return np.array([self._position[int(i)] for i in indices], dtype=np.int64)
        except KeyError as exc:
            raise ValueError(f"unknown sonar index {exc.args[0]}") from None

    def mounts_in(self, robot_pose: Pose2D) -> tuple[FloatArray, FloatArray]:
        """World positions (K, 2) and headings (K,) of the sensors for ``robot_pose``."""
        c, s = math.cos(robot_pose.theta), math.sin(robot_pose.theta)
        pos = np.empty((len(self.sonars), 2))
        pos[:, 0] = robot_pose.x + c * self._mx - s * self._my
        pos[:, 1] = robot_pose.y + s * self._mx + c * self._my
        return pos, self._myaw + robot_pose.theta

    def fire(
        self,
        segments: SegmentSet,
        robot_pose: Pose2D,
        rng: Optional[np.random.Generator],
        mode: str = SIMULT,
        active: Optional[Sequence[int]] = None,
    ) -> SonarReading:
        """One acquisition cycle.

        Args:
            segments: the obstacles, in the frame of ``robot_pose``.
            robot_pose: robot pose at acquisition.
            rng: noise source (None: noise-free).
            mode: ``simult`` (fire ``active`` together) or ``select`` (fire the next sensor of
                the ``active`` sequence, or of the whole ring).
            active: belt numbers of the sensors to use; None for all.

        Raises:
            ValueError: unknown mode or sensor index.
        """
        if mode not in MODES:
            raise ValueError(f"sonar mode must be one of {', '.join(MODES)}, got {mode!r}")
        k_all = len(self.sonars)
        seq = (
            np.arange(k_all, dtype=np.int64) if active is None else self.positions_of(active)
        )
        fired = np.zeros(k_all, dtype=bool)
        if seq.size:
            if mode == SELECT:
                fired[seq[self._cursor % seq.size]] = True
                self._cursor += 1
            else:
                fired[seq] = True
        model = self.model
        n_rays = self._offsets.shape[0]
        ray_ranges = np.full((k_all, n_rays), np.inf)
        cone = np.full(k_all, np.inf)
        crosstalk = np.zeros(k_all, dtype=bool)
        pos, heading = self.mounts_in(robot_pose)
        firing = np.flatnonzero(fired)
        if firing.size and len(segments):
            origins = np.repeat(pos[firing], n_rays, axis=0)
            angles = (heading[firing, None] + self._offsets[None, :]).reshape(-1)
            hits = cast(origins, angles, segments, model.range_max)
            echo = hits.ranges.copy()
            seg = hits.segment
            lost = np.zeros(echo.shape[0], dtype=bool)
            hit = seg >= 0
            lost[hit] = segments.smooth[seg[hit]] & (
                hits.incidence[hit] > model.specular_critical_angle
            )
            echo[lost] = np.inf
            ray_ranges[firing] = echo.reshape(firing.size, n_rays)
            cone[firing] = ray_ranges[firing].min(axis=1)
            if model.crosstalk and mode == SIMULT:
                axis = n_rays // 2
                axis_hits = RayHits(
                    hits.ranges.reshape(firing.size, n_rays)[:, axis],
                    seg.reshape(firing.size, n_rays)[:, axis],
                    hits.incidence.reshape(firing.size, n_rays)[:, axis],
                    pos[firing],
                    heading[firing],
                )
                self._rebounds(segments, axis_hits, firing, pos, heading, cone, crosstalk)
        # noise: one variate per sensor, whatever fired, so that draws do not depend on the scene
        measured = cone.copy()
        if rng is not None and (model.noise_sigma > 0.0 or model.noise_fraction > 0.0):
            z = rng.standard_normal(size=(k_all,))
            finite = np.isfinite(measured)
            sigma = model.noise_sigma + model.noise_fraction * measured[finite]
            measured[finite] += sigma * z[finite]
        ranges = apply_range_limits(measured, model.range_min, model.range_max)
        ranges[~fired] = np.inf
        return SonarReading(
            indices=self.indices.copy(),
            ranges=ranges,
            hit=np.isfinite(ranges),
            fired=fired,
            true_ranges=cone,
            crosstalk=crosstalk,
            ray_ranges=ray_ranges,
            mode=mode,
            robot_pose=robot_pose,
        )

    def _rebounds(
        self,
        segments: SegmentSet,
        axis_hits: RayHits,
        firing: IntArray,
        pos: FloatArray,
        heading: FloatArray,
        cone: FloatArray,
        crosstalk: BoolArray,
    ) -> None:
        """Replace a neighbour's range by the rebound of a sensor's axis wave when earlier."""
        if self._pairs.shape[0] == 0:
            return
        slot = np.full(len(self.sonars), -1, dtype=np.int64)
        slot[firing] = np.arange(firing.size)
        both = (slot[self._pairs[:, 0]] >= 0) & (slot[self._pairs[:, 1]] >= 0)
        pairs = self._pairs[both]
        if pairs.shape[0] == 0:
            return
        # each pair works both ways: emitter c1, listener c2
        c1 = np.concatenate([pairs[:, 0], pairs[:, 1]])
        c2 = np.concatenate([pairs[:, 1], pairs[:, 0]])
        s1 = slot[c1]
        seg = axis_hits.segment[s1]
        ok = seg >= 0
        c1, c2, s1, seg = c1[ok], c2[ok], s1[ok], seg[ok]
        if c1.size == 0:
            return
        l1 = axis_hits.ranges[s1]
        d = np.stack([np.cos(heading[c1]), np.sin(heading[c1])], axis=1)
        lateral = np.stack([-d[:, 1], d[:, 0]], axis=1)
        e = segments.ends[seg] - segments.starts[seg]
        nrm = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]
        dn = np.sum(d * nrm, axis=1)
        refl = d - 2.0 * dn[:, None] * nrm  # specular reflection of the axis
        back = -np.sum(refl * d, axis=1)  # cos 2θ: the reflected axis heads back to the face
        side = np.sum(refl * lateral, axis=1)
        alpha = np.arctan2(side, back)  # signed 2θ, from the face normal toward `lateral`
        beta = self.model.cone_half_angle
        lo = l1 * np.tan(np.clip(alpha - beta, -_MAX_REBOUND_ANGLE, _MAX_REBOUND_ANGLE))
        hi = l1 * np.tan(np.clip(alpha + beta, -_MAX_REBOUND_ANGLE, _MAX_REBOUND_ANGLE))
        offset = np.sum((pos[c2] - pos[c1]) * lateral, axis=1)
        with np.errstate(divide="ignore"):
            rebound = 0.5 * l1 * (1.0 + 1.0 / back)  # v·t'2/2 with t'2 = (l1/v)(1 + 1/cos 2θ)
        heard = (back > 0.0) & (offset >= lo) & (offset <= hi) & (rebound <= self.model.range_max)
        earliest = np.full(cone.shape[0], np.inf)
        np.minimum.at(earliest, c2[heard], rebound[heard])
        earlier = earliest < cone
        cone[earlier] = earliest[earlier]
        crosstalk[earlier] = True

    def echo_points(self, reading: SonarReading) -> FloatArray:
        """(K, 2) echo points in ``base_link`` (NaN rows where there is no finite range)."""
        r = np.where(np.isfinite(reading.ranges), reading.ranges, np.nan)
        x = self._mx + r * np.cos(self._myaw)
        y = self._my + r * np.sin(self._myaw)
        return np.stack([x, y], axis=1)
