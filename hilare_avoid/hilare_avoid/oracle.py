"""A pure closed-loop harness for RtCam and RtPtCam with oracle perception (no ROS).

Each cycle (dt = 0.05 s by default): the world segments within a sensing radius of the robot,
clipped to that disc and expressed in the robot frame, are the obstacles, flagged known or
unknown by the world's ``known`` flag (an ideal matcher); the Avoid core steps; the ideal
differential drive of :mod:`hilare.models.kinematics` integrates the command; the footprint is
checked against the world with :mod:`hilare.models.collision`. In NOMINAL the RtPtCam reference
is tracked by Loco's law (:func:`hilare.loco.core.tracking_command`), as on the robot where Loco
servoes on ``avoidRef``.

This is the deterministic "oracle segments" run of digest §5; the scenario tests and
``scripts/avoid_compare.py`` use it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from hilare.loco.core import TrackingGains, tracking_command
from hilare.models import kinematics
from hilare.models.collision import clearance
from hilare.models.geometry import FloatArray, Pose2D, wrap_angle
from hilare.models.robot import RobotProfile
from hilare.models.world import Obstacle, World
from hilare_avoid.matching import classify
from hilare_avoid.obstacles import ObstacleSet, as_rows
from hilare_avoid.params import AvoidParams
from hilare_avoid.rtcam import GOAL, TERMINAL, AvoidOutput, RtCam
from hilare_avoid.rtptcam import RtPtCam, SetPoint

TIMEOUT = "TIMEOUT"
COLLISION = "COLLISION"
SENSING_RADIUS = 3.0
"""[m] default oracle sensing radius."""


@dataclass
class RunResult:
    """Outcome of one closed-loop run.

    Attributes:
        status: the core's final status, or ``TIMEOUT`` / ``COLLISION`` from the harness.
        time: simulated time at the end [s].
        path: (N, 3) poses ``[x, y, θ]``, the start included.
        min_clearance: smallest true footprint-to-world distance along the run [m].
        max_lateral_deviation: largest distance of the axle from the straight start → goal
            line (RtCam) or from the planned path (RtPtCam) [m].
        max_heading_change: largest |θ − θ_start| (RtCam) or |θ − θ_path| (RtPtCam) [rad].
        collided: the footprint touched an obstacle.
        states: RtPtCam state sequence with repeats collapsed (empty for RtCam).
        outputs: every AvoidOutput when recording.
        final_pose: pose at the end.
    """

    status: str
    time: float
    path: FloatArray
    min_clearance: float
    max_lateral_deviation: float
    max_heading_change: float
    collided: bool
    states: list[str] = field(default_factory=list)
    outputs: list[AvoidOutput] = field(default_factory=list)
    final_pose: Pose2D = field(default_factory=Pose2D)


WorldLike = Union[World, ArrayLike]


def as_world(world: WorldLike, known: bool = False) -> World:
    """A :class:`World` from a World or plain (n, 4) segments (thin walls, all ``known``)."""
    if isinstance(world, World):
        return world
    seg = as_rows(world, 4, "segments")
    obstacles = [
        Obstacle(f"segment_{i}", "segment", row.reshape(2, 2), known=known)
        for i, row in enumerate(seg)
    ]
    return World(obstacles, name="segments")


def clip_to_disc(starts: FloatArray, ends: FloatArray, centre: FloatArray, radius: float) -> tuple[
    FloatArray, FloatArray, np.ndarray
]:
    """The parts of the segments inside the disc; returns (starts, ends, kept mask)."""
    e = ends - starts
    f = starts - centre
    a = (e * e).sum(axis=1)
    b = 2.0 * (f * e).sum(axis=1)
    c = (f * f).sum(axis=1) - radius * radius
    disc = b * b - 4.0 * a * c
    hit = (disc > 0.0) & (a > 0.0)
    root = np.sqrt(np.where(hit, disc, 0.0))
    safe_a = np.where(a > 0.0, a, 1.0)
    t0 = np.clip((-b - root) / (2.0 * safe_a), 0.0, 1.0)
    t1 = np.clip((-b + root) / (2.0 * safe_a), 0.0, 1.0)
    keep = hit & (t1 > t0)
    s = starts + t0[:, None] * e
    en = starts + t1[:, None] * e
    return s[keep], en[keep], keep


def perceive(
    world: World,
    pose: Pose2D,
    t: float = 0.0,
    radius: float = SENSING_RADIUS,
    phantoms: Optional[FloatArray] = None,
    known_only: bool = False,
) -> ObstacleSet:
    """Oracle perception: world segments (and phantom segments) within ``radius``, robot frame.

    Known flags come from the world (phantoms are unknown). ``known_only``: the known map
    only, which is what US_VIR would measure (the virtual perception of §2.3.1).
    """
    segs = world.segments(t, known_only=known_only)
    starts, ends, known = segs.starts, segs.ends, segs.known
    if phantoms is not None and len(phantoms):
        starts = np.concatenate([starts, phantoms[:, :2]])
        ends = np.concatenate([ends, phantoms[:, 2:]])
        known = np.concatenate([known, np.zeros(len(phantoms), dtype=bool)])
    s, e, keep = clip_to_disc(starts, ends, pose.position, radius)
    rows = np.hstack([s, e]) if len(s) else np.empty((0, 4))
    return ObstacleSet.from_world_frame(pose, rows, None, known[keep], None)


MATCHING_MODES = ("oracle", "none", "model")
"""How the harness sets known flags: the world's flags, everything unknown, or real matching
(:func:`hilare_avoid.matching.classify`) against a model world perceived at the believed pose."""


def classify_perception(
    obstacles: ObstacleSet,
    matching: str,
    params: AvoidParams,
    model: Optional[World],
    believed: Pose2D,
    t: float,
    radius: float,
) -> ObstacleSet:
    """Known flags per ``matching`` (see :data:`MATCHING_MODES`).

    Raises:
        ValueError: unknown mode, or ``model`` matching without a model.
    """
    if matching == "oracle":
        return obstacles
    if matching == "none":
        return obstacles.with_known(
            np.zeros(obstacles.segments.shape[0], bool), np.zeros(obstacles.points.shape[0], bool)
        )
    if matching == "model":
        if model is None:
            raise ValueError("matching='model' needs a model world")
        virtual = perceive(model, believed, t, radius, known_only=True)
        return classify(obstacles, virtual.segments, virtual.points, params)
    raise ValueError(f"matching must be one of {MATCHING_MODES}, got {matching!r}")


def _line_deviation(xy: FloatArray, start: FloatArray, goal: FloatArray) -> float:
    e = goal - start
    length = math.hypot(*e)
    if length == 0.0:
        return float(np.hypot(*(xy - start).T).max())
    rel = xy - start
    return float(np.abs(rel[:, 0] * e[1] - rel[:, 1] * e[0]).max() / length)


def run_rtcam(
    world: WorldLike,
    profile: RobotProfile,
    params: AvoidParams,
    start: Pose2D,
    goal: tuple[float, float],
    t_max: float = 60.0,
    dt: float = 0.05,
    sensing_radius: float = SENSING_RADIUS,
    phantoms: Optional[ArrayLike] = None,
    record: bool = False,
) -> RunResult:
    """Drive RtCam from ``start`` to ``goal`` in ``world`` until a terminal status or ``t_max``.

    ``phantoms``: (k, 4) segments perceived but not physical (T8's ghost echoes).
    """
    w = as_world(world)
    ghost = None if phantoms is None else as_rows(phantoms, 4, "phantoms")
    core = RtCam(params, profile)
    state = kinematics.DiffDriveState(start, 0.0, 0.0)
    limits = profile.limits
    poses = [start.as_array()]
    outputs: list[AvoidOutput] = []
    min_clear = clearance(profile, start, w)
    collided = min_clear <= 0.0
    status = "RUNNING"
    t = 0.0
    while t < t_max - 1e-9 and not collided:
        obstacles = perceive(w, state.pose, t, sensing_radius, ghost)
        out = core.step(state.pose, state.v, state.w, obstacles, goal, dt, t + dt)
        if record:
            outputs.append(out)
        status = out.status
        if status in TERMINAL:
            break
        state = kinematics.step(state, out.v, out.w, dt, limits)
        t += dt
        poses.append(state.pose.as_array())
        clear = clearance(profile, state.pose, w, t)
        min_clear = min(min_clear, clear)
        collided = clear <= 0.0
    if collided:
        status = COLLISION
    elif status not in TERMINAL:
        status = TIMEOUT
    path = np.array(poses)
    heading = np.abs(np.mod(path[:, 2] - start.theta + math.pi, 2.0 * math.pi) - math.pi)
    return RunResult(
        status=status,
        time=t,
        path=path,
        min_clearance=min_clear,
        max_lateral_deviation=_line_deviation(
            path[:, :2], start.position, np.asarray(goal, dtype=np.float64)
        ),
        max_heading_change=float(heading.max()),
        collided=collided,
        outputs=outputs,
        final_pose=state.pose,
    )


# --------------------------------------------------------------------------------------------
# RtPtCam
# --------------------------------------------------------------------------------------------


def polyline_setpoints(
    waypoints: ArrayLike,
    speed: float,
    dt: float = 0.05,
    accel: float = 0.3,
    turn_acceleration: float = 0.3,
    max_turn_rate: float = 0.6,
    t0: float = 0.0,
) -> list[SetPoint]:
    """A pilot's set-point stream along a polyline, corners cut by clothoids (Pilo stand-in).

    [K] §2.2.1: the pilot parameterises segments, arcs, clothoids and anticlothoids with the
    robot's limits. Here each corner becomes a symmetric clothoid/anticlothoid pair (with an
    arc in the middle when the curvature would exceed ``max_turn_rate/speed``) whose sharpness
    ``dκ/ds = turn_acceleration/speed²`` keeps dω/dt at ``turn_acceleration``; the speed profile
    is trapezoidal (``accel`` from and to rest). One set-point every ``dt``, the last flagged.

    Raises:
        ValueError: fewer than two waypoints, a non-positive number, or legs too short for
            the corners.
    """
    pts = as_rows(waypoints, 2, "waypoints")
    if pts.shape[0] < 2:
        raise ValueError("a trajectory needs at least two waypoints")
    if not min(speed, dt, accel, turn_acceleration, max_turn_rate) > 0.0:
        raise ValueError(
            "speed, dt, accel, turn_acceleration and max_turn_rate must be > 0, got "
            f"{speed}, {dt}, {accel}, {turn_acceleration}, {max_turn_rate}"
        )
    xs, ys, hs, ks = _clothoid_path(
        pts, turn_acceleration / speed**2, max_turn_rate / speed, step=0.005
    )
    ds = np.hypot(np.diff(xs), np.diff(ys))
    cum = np.concatenate([[0.0], np.cumsum(ds)])
    total = float(cum[-1])
    ramp = speed / accel
    ramp_len = 0.5 * accel * ramp * ramp
    if 2.0 * ramp_len > total:
        v_peak = math.sqrt(accel * total)
        ramp, ramp_len, cruise = v_peak / accel, 0.5 * total, 0.0
    else:
        v_peak = speed
        cruise = (total - 2.0 * ramp_len) / speed
    duration = 2.0 * ramp + cruise
    n = math.ceil(duration / dt)
    out: list[SetPoint] = []
    for i in range(n + 1):
        t = min(i * dt, duration)
        if t < ramp:
            s, v = 0.5 * accel * t * t, accel * t
        elif t < ramp + cruise:
            s, v = ramp_len + v_peak * (t - ramp), v_peak
        else:
            tau = max(0.0, duration - t)
            s, v = total - 0.5 * accel * tau * tau, accel * tau
        s = min(max(s, 0.0), total)
        x = float(np.interp(s, cum, xs))
        y = float(np.interp(s, cum, ys))
        theta = float(np.interp(s, cum, hs))
        kappa = float(np.interp(s, cum, ks))
        out.append(SetPoint(t0 + t, x, y, wrap_angle(theta), v, v * kappa, i == n))
    return out


def stop_and_turn_setpoints(
    waypoints: ArrayLike,
    speed: float,
    dt: float = 0.05,
    accel: float = 0.3,
    turn_rate: float = 0.5,
    turn_acceleration: float = 0.5,
    t0: float = 0.0,
) -> list[SetPoint]:
    """A pilot's stream that stops at each corner and turns in place (arcs of radius 0).

    Each leg is a trapezoidal speed profile from rest to rest (``speed``, ``accel``), each
    corner a trapezoidal rotation (``turn_rate``, ``turn_acceleration``). The path is the
    polyline itself, so no corner is cut.

    Raises:
        ValueError: fewer than two waypoints or a non-positive number.
    """
    pts = as_rows(waypoints, 2, "waypoints")
    if pts.shape[0] < 2:
        raise ValueError("a trajectory needs at least two waypoints")
    if not min(speed, dt, accel, turn_rate, turn_acceleration) > 0.0:
        raise ValueError("speed, dt, accel, turn_rate and turn_acceleration must be > 0")
    headings = np.arctan2(np.diff(pts[:, 1]), np.diff(pts[:, 0]))
    rows: list[tuple[float, float, float, float, float, float]] = []
    t = t0
    theta = float(headings[0])
    for k in range(len(pts) - 1):
        if k > 0:
            turn = wrap_angle(float(headings[k]) - theta)
            for tau, a, rate in _trapezoid(abs(turn), turn_rate, turn_acceleration, dt):
                sign = 1.0 if turn >= 0.0 else -1.0
                rows.append((t + tau, pts[k, 0], pts[k, 1], theta + sign * a, 0.0, sign * rate))
            t = rows[-1][0]
            theta = float(headings[k])
        a_pt, b_pt = pts[k], pts[k + 1]
        length = float(np.hypot(*(b_pt - a_pt)))
        unit = (b_pt - a_pt) / length
        for tau, dist, v in _trapezoid(length, speed, accel, dt):
            x, y = a_pt + dist * unit
            rows.append((t + tau, float(x), float(y), theta, v, 0.0))
        t = rows[-1][0]
    out: list[SetPoint] = []
    for tj, x, y, th, v, w in rows:
        if out and tj <= out[-1].t + 1e-9:
            continue   # the joint between two phases is one set-point
        out.append(SetPoint(tj, x, y, wrap_angle(th), v, w, False))
    last = out[-1]
    out[-1] = SetPoint(last.t, last.x, last.y, last.theta, 0.0, 0.0, True)
    return out


def _trapezoid(
    distance: float, v_max: float, accel: float, dt: float
) -> list[tuple[float, float, float]]:
    """(time, travelled, speed) samples every ``dt`` of a rest-to-rest trapezoidal profile."""
    ramp = v_max / accel
    if accel * ramp * ramp > distance:
        v_peak = math.sqrt(accel * distance)
        ramp, cruise = v_peak / accel, 0.0
    else:
        v_peak = v_max
        cruise = (distance - accel * ramp * ramp) / v_max
    duration = 2.0 * ramp + cruise
    out = []
    for i in range(math.ceil(duration / dt) + 1):
        t = min(i * dt, duration)
        if t < ramp:
            s, v = 0.5 * accel * t * t, accel * t
        elif t < ramp + cruise:
            s, v = 0.5 * accel * ramp * ramp + v_peak * (t - ramp), v_peak
        else:
            tau = max(0.0, duration - t)
            s, v = distance - 0.5 * accel * tau * tau, accel * tau
        out.append((t, min(max(s, 0.0), distance), v))
    return out


def _turn_profile(turn: float, sharpness: float, kappa_max: float, step: float) -> FloatArray:
    """Curvature samples of a symmetric clothoid-(arc)-anticlothoid turning by ``turn``."""
    sign = 1.0 if turn > 0.0 else -1.0
    half = math.sqrt(abs(turn) / sharpness)          # clothoid length without an arc
    if sharpness * half <= kappa_max:
        ramp, arc = half, 0.0
    else:
        ramp = kappa_max / sharpness
        arc = (abs(turn) - kappa_max * ramp) / kappa_max
    length = 2.0 * ramp + arc
    m = max(4, math.ceil(length / step))
    s = (np.arange(m) + 0.5) * (length / m)
    kappa = np.minimum(np.minimum(s, length - s) * sharpness, sharpness * ramp)
    # scale so that the samples turn by exactly ``turn``
    kappa *= abs(turn) / (kappa.sum() * (length / m))
    return np.asarray(sign * kappa)


def _clothoid_path(
    pts: FloatArray, sharpness: float, kappa_max: float, step: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Dense (x, y, heading, curvature) samples of the polyline with clothoid corners."""
    headings = np.arctan2(np.diff(pts[:, 1]), np.diff(pts[:, 0]))
    legs = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
    turns = [wrap_angle(float(h1 - h0)) for h0, h1 in itertools.pairwise(headings)]
    profiles: list[FloatArray] = []
    cuts: list[float] = []
    for turn in turns:
        if abs(turn) < 1e-9:
            profiles.append(np.empty(0))
            cuts.append(0.0)
            continue
        kappa = _turn_profile(turn, sharpness, kappa_max, step)
        step_len = _profile_step(kappa, turn)
        turned = np.cumsum(kappa * step_len) - 0.5 * kappa * step_len
        chord = step_len * math.hypot(float(np.cos(turned).sum()), float(np.sin(turned).sum()))
        profiles.append(kappa)
        cuts.append(chord / (2.0 * math.cos(abs(turn) / 2.0)))
    curvature: list[FloatArray] = []
    lengths: list[FloatArray] = []
    for k in range(len(legs)):
        straight = legs[k] - (cuts[k - 1] if k > 0 else 0.0) - (cuts[k] if k < len(turns) else 0.0)
        if straight < -1e-9:
            raise ValueError(f"leg {k} ({legs[k]:.2f} m) is too short for its corners")
        if straight > 0.0:
            m = max(1, math.ceil(straight / step))
            curvature.append(np.zeros(m))
            lengths.append(np.full(m, straight / m))
        if k < len(turns) and profiles[k].size:
            curvature.append(profiles[k])
            lengths.append(np.full(profiles[k].size, _profile_step(profiles[k], turns[k])))
    kappa = np.concatenate(curvature)
    ds = np.concatenate(lengths)
    heading = headings[0] + np.cumsum(kappa * ds)
    mid = heading - 0.5 * kappa * ds
    xs = pts[0, 0] + np.concatenate([[0.0], np.cumsum(np.cos(mid) * ds)])
    ys = pts[0, 1] + np.concatenate([[0.0], np.cumsum(np.sin(mid) * ds)])
    hs = np.concatenate([[headings[0]], heading])
    ks = np.concatenate([kappa[:1], kappa])
    return xs, ys, hs, ks


def _profile_step(kappa: FloatArray, turn: float) -> float:
    """Sample length of a turn profile (its samples integrate to ``turn``)."""
    return abs(turn) / float(np.abs(kappa).sum())


def path_deviation(xy: FloatArray, plan: FloatArray) -> FloatArray:
    """Distance of each point of ``xy`` (N, 2) to the polyline ``plan`` (K, 2)."""
    a = plan[:-1][None, :, :]
    e = (plan[1:] - plan[:-1])[None, :, :]
    rel = xy[:, None, :] - a
    length2 = np.maximum((e * e).sum(axis=2), 1e-300)
    t = np.clip((rel * e).sum(axis=2) / length2, 0.0, 1.0)
    diff = rel - t[..., None] * e
    return np.asarray(np.sqrt((diff * diff).sum(axis=2)).min(axis=1))


def run_rtptcam(
    world: WorldLike,
    profile: RobotProfile,
    params: AvoidParams,
    setpoints: Sequence[SetPoint],
    start: Optional[Pose2D] = None,
    t_max: float = 120.0,
    dt: float = 0.05,
    sensing_radius: float = SENSING_RADIUS,
    pilot_lead: Optional[float] = None,
    pose_offset: Optional[Pose2D] = None,
    record: bool = False,
    tracking: Optional[TrackingGains] = None,
    matching: str = "oracle",
    model: Optional[World] = None,
) -> RunResult:
    """Run RtPtCam on a pilot stream until a terminal status or ``t_max``.

    Args:
        setpoints: the pilot's stream (time-indexed); the first one is the start if ``start``
            is None.
        pilot_lead: the pilot emits set-point ``t_i`` at time ``t_i − lead`` (default: the time
            to run ``l_m`` at the set-points' peak speed, so execution starts at once; 0 makes
            the robot wait until ``l_m`` is buffered, as in [K] §2.2.3).
        pose_offset: error of the robot's pose estimate (world frame translation and rotation
            added to the true pose before Avoid sees it; P6). Perception stays true.
        tracking: gains of Loco's tracking law in NOMINAL.
        matching: known flags from the world (``oracle``), none (``none``: no adaptation), or
            real matching against ``model`` (``model``: the map the robot believes in).
    """
    w = as_world(world)
    offset = pose_offset if pose_offset is not None else Pose2D()
    gains = tracking if tracking is not None else TrackingGains()
    sps = list(setpoints)
    if not sps:
        raise ValueError("no set-point")
    core = RtPtCam(params, profile)
    first = sps[0]
    true_start = start if start is not None else Pose2D(first.x, first.y, first.theta)
    if pilot_lead is None:
        peak = max(*(abs(sp.v) for sp in sps), 1e-3)
        pilot_lead = params.l_m / peak + 1.0
    state = kinematics.DiffDriveState(true_start, 0.0, 0.0)
    limits = profile.limits
    plan = np.array([[sp.x, sp.y] for sp in sps])
    plan_heading = np.array([sp.theta for sp in sps])
    poses = [true_start.as_array()]
    outputs: list[AvoidOutput] = []
    states: list[str] = []
    min_clear = clearance(profile, true_start, w)
    collided = min_clear <= 0.0
    status = "RUNNING"
    t = 0.0
    next_sp = 0
    while t < t_max - 1e-9 and not collided:
        now = t + dt
        while next_sp < len(sps) and sps[next_sp].t - pilot_lead <= now + 1e-9:
            core.push(sps[next_sp])
            next_sp += 1
        believed = Pose2D(
            state.pose.x + offset.x, state.pose.y + offset.y,
            wrap_angle(state.pose.theta + offset.theta),
        )
        obstacles = classify_perception(
            perceive(w, state.pose, t, sensing_radius), matching, params, model, believed, t,
            sensing_radius,
        )
        out = core.step(believed, state.v, state.w, obstacles, dt, now)
        if record:
            outputs.append(out)
        if out.state and (not states or states[-1] != out.state):
            states.append(out.state)
        status = out.status
        if status in TERMINAL:
            break
        if out.reference is not None and out.state == "NOMINAL":
            ref = out.reference
            v_cmd, w_cmd = tracking_command(
                believed, Pose2D(ref.x, ref.y, ref.theta), ref.v, ref.w, gains
            )
        else:
            v_cmd, w_cmd = out.v, out.w
        state = kinematics.step(state, v_cmd, w_cmd, dt, limits)
        t = now
        poses.append(state.pose.as_array())
        clear = clearance(profile, state.pose, w, t)
        min_clear = min(min_clear, clear)
        collided = clear <= 0.0
    if collided:
        status = COLLISION
    elif status not in TERMINAL:
        status = TIMEOUT
    path = np.array(poses)
    dev = path_deviation(path[:, :2], plan)
    nearest = np.argmin(
        ((path[:, None, :2] - plan[None, ::10, :]) ** 2).sum(axis=2), axis=1
    )
    heading_err = np.abs(
        np.mod(path[:, 2] - plan_heading[::10][nearest] + math.pi, 2.0 * math.pi) - math.pi
    )
    return RunResult(
        status=status,
        time=t,
        path=path,
        min_clearance=min_clear,
        max_lateral_deviation=float(dev.max()),
        max_heading_change=float(heading_err.max()),
        collided=collided,
        states=states,
        outputs=outputs,
        final_pose=state.pose,
    )


__all__ = [
    "COLLISION",
    "GOAL",
    "MATCHING_MODES",
    "SENSING_RADIUS",
    "TIMEOUT",
    "RunResult",
    "as_world",
    "classify_perception",
    "clip_to_disc",
    "path_deviation",
    "perceive",
    "polyline_setpoints",
    "run_rtcam",
    "run_rtptcam",
    "stop_and_turn_setpoints",
]
