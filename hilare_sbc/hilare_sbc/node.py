"""The SBC module: sensor-based actions and plans of them (thesis ch. 3-4, annex A; digest §6).

SBC reads the robot position (``/loco/position``), the sonar ring (``/us/echos``), the sonar
and laser segments (``/us/segments``, ``/laser/segments``, points included) and runs the
actions of the ROS-free core (:mod:`hilare_sbc.plan` and the action modules) once per period.
The speed set-point of the core, already saturated by the robot's limits, goes out as
``/sbc/ref``, a ``hilare_msgs/Reference`` with ``pose_valid`` false that SBC asks Loco to
track (like Avoid); ``/sbc/state`` tells what the sequencer is doing.

Requests (ARCHITECTURE §4):

* execution requests ``turn``, ``move``, ``arc``, ``move_to_contact``, ``parallelize``,
  ``wall_follow``, ``follow_corridor``: one action each, its parameters validated by the
  core's request dataclasses (refused with ``INVALID_PARAMETER`` and the core's message);
* ``plan``: the SBCM sequencer (§4.2) over a list of ``hilare_msgs/SbcAction``, with a
  feedback per cycle (index, action, phase); an error reply suspends the plan and is the
  final reply; ``resume`` continues a suspended plan after its failed action;
* ``stop``: interrupts the running action, which stops by damping only;
* control requests ``append`` (concatenate actions to the running plan, no gap) and
  ``abandon`` (the running action stops by damping, then replies ``ABORTED``).

Every motion request interrupts the others (the newest wins); an interrupted or abandoned
action first brakes by damping (§3.3.1, "only damping is left"), then Loco is told to stop.
A stale (or malformed) position poster stops the robot at once: the action ends with
``STALE_POSTER``. Sensor measures older than ``sensor_brake_age`` make SBC brake the robot
while the action waits for fresh ones; older than ``sensor_timeout``, the action ends with
``STALE_POSTER``.

This file only wires ROS to the core; the conversions between messages and core types are
the functions at its top.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, fields, replace
from typing import Any, Optional

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter

from hilare.genom.activity import Activity
from hilare.genom.config import ModuleConfig, param
from hilare.genom.conversions import report_to_msg, seconds_to_time_msg
from hilare.genom.module import ConfigError, GenomModule
from hilare.genom.poster import PosterReader, stamp_seconds
from hilare.genom.reports import Report, ReportCatalog, numbered
from hilare.genom.runtime import run_node
from hilare.genom.states import ActivityState
from hilare.loco.driver import LocoDriver
from hilare.models.geometry import Pose2D
from hilare.models.kinematics import arc_pose
from hilare.models.robot import load_profile
from hilare_msgs.action import (
    SbcArc,
    SbcFollowCorridor,
    SbcMove,
    SbcMoveToContact,
    SbcParallelize,
    SbcPlan,
    SbcTurn,
    SbcWallFollow,
    Stop,
)
from hilare_msgs.msg import (
    RobotPosition,
    SbcAction,
    SbcActionReport,
    SbcState,
    SbcValue,
    SbcWall,
    Segments,
    UsEchos,
)
from hilare_msgs.srv import SbcAbandon, SbcAppend
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact
from hilare_sbc.corridor import FollowCorridor
from hilare_sbc.free_space import Arc, Move, MoveLeg, Turn
from hilare_sbc.lose_obstacles import LoseObstacles
from hilare_sbc.maintain import MaintainPosition
from hilare_sbc.observation import Observation, PerceivedSegments, SonarEchoes
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.plan import ActionReport, Plan, PlanOutput, PlanStatus
from hilare_sbc.status import (
    ActionStatus,
    Direction,
    InfoValue,
    Side,
    VertexAction,
    VertexType,
)
from hilare_sbc.tunables import Tunables
from hilare_sbc.wall_follow import DwReference, OneWall, Vertex, VertexDetection, WallFollow

S = ActivityState
ACTION_REQUESTS: dict[str, type] = {
    "turn": SbcTurn,
    "move": SbcMove,
    "arc": SbcArc,
    "move_to_contact": SbcMoveToContact,
    "parallelize": SbcParallelize,
    "wall_follow": SbcWallFollow,
    "follow_corridor": SbcFollowCorridor,
}
"""Single-action execution requests and their action types (the kinds of ``SbcAction``)."""
PLAN_ONLY_KINDS = ("maintain_position", "lose_obstacles")
"""Kinds of ``SbcAction`` with no single-action request yet (no .action type of their own):
they run as plan actions. Their fields (proposal, reusing ``SbcAction``'s): maintain_position
reads ``tolerance`` (0: 0.05 m) and ``max_travel`` as its maximum displacement (0: 1.0 m) and
holds the control point where it is until abandoned (no duration field); lose_obstacles reads
``min_clearance`` as the clearance to reach and ``max_travel`` (0: 1.0 m)."""
MOTIONS = frozenset({*ACTION_REQUESTS, "plan", "stop"})
"""Every request that drives the robot: each one interrupts the others."""
RUNNING_STATES = frozenset({S.START, S.EXEC})


class SbcReports(ReportCatalog, module_number=8):
    """Reports of SBC (module number 8): the failure replies of the actions (their names are
    those of :class:`hilare_sbc.status.ActionStatus`) and of the sequencer."""

    CONTACT_NOT_FOUND = numbered(1)
    MAX_DISTANCE = numbered(2)
    CONTACT_OUT_OF_TOLERANCE = numbered(3)
    NO_WALL = numbered(4)
    WALL_LOST = numbered(5)
    BAD_APPROACH = numbered(6)
    VERTEX_NOT_FOUND = numbered(7)
    AMBIGUOUS_OBJECT = numbered(8)
    NOT_A_CORRIDOR = numbered(9)
    LOCAL_MINIMUM = numbered(10)
    ABORTED = numbered(11)
    NO_PLAN = numbered(12)
    POSITION_LOST = numbered(13)


@dataclass
class SbcConfig(ModuleConfig):
    """Parameters of SBC (``config/sbc.yaml``); the action gains are the ``<section>.<name>``
    parameters of :class:`hilare_sbc.tunables.Tunables`, declared beside these."""

    period: float = param(0.05, "control period [s] (that of the US poster, [K] p. 143)",
                          min=0.01, max=0.5, read_only=True)
    profile: str = param("hilare2", "robot profile (name or YAML path)", read_only=True)
    position_timeout: float = param(0.2, "older /loco/position stops the robot [s]",
                                    min=0.01, max=5.0)
    sensor_brake_age: float = param(0.3, "older measures on /us/* or /laser/segments make the "
                                    "robot brake while the action waits for fresh ones [s]",
                                    min=0.05, max=5.0)
    sensor_timeout: float = param(1.0, "older measures on /us/* or /laser/segments end the "
                                  "action with STALE_POSTER [s]", min=0.05, max=10.0)
    use_laser: bool = param(True, "read /laser/segments (stale: STALE_POSTER)")
    use_us: bool = param(True, "read /us/echos and /us/segments (stale: STALE_POSTER)")
    reference_max_age: float = param(0.3, "Loco stops when /sbc/ref is older [s]",
                                     min=0.05, max=5.0)
    latency: float = param(0.025, "delay from /sbc/ref to the wheels [s] (Loco's period, the "
                           "simulator step): the actions see the pose predicted over it",
                           min=0.0, max=0.5)
    halt_timeout: float = param(3.0, "wait this long for Loco to brake at the end [s]",
                                min=0.1, max=30.0)


class PlanRun:
    """A core :class:`Plan` and the task label of each of its entries (for the feedback)."""

    def __init__(self, plan: Plan, tasks: Iterable[str]) -> None:
        self.plan = plan
        self.tasks = list(tasks)

    @classmethod
    def of(cls, robot: RobotModel, tunables: Tunables, requests: list[Any], task: str
           ) -> PlanRun:
        """A new plan of ``requests`` labelled ``task``."""
        return cls(Plan(robot, tunables, requests, task), [task] * len(requests))

    def append(self, requests: list[Any], task: str) -> None:
        """C: concatenate (ValueError from the core when the plan was abandoned)."""
        self.plan.append(requests, task)
        self.tasks += [task] * len(requests)

    @property
    def task(self) -> str:
        """Label of the current (or last) action."""
        index = self.plan.index
        return self.tasks[index] if 0 <= index < len(self.tasks) else ""


# ------------------------------------------------------------------------------------------
# conversions: the only place that knows both hilare_msgs and the core's types
# ------------------------------------------------------------------------------------------


def _enum(kind: type, value: str, what: str) -> Any:
    """The member of enumeration ``kind`` named ``value`` (any case), or ValueError."""
    name = str(value).strip().upper()
    names = [m.name for m in kind]  # type: ignore[attr-defined]
    if name not in names:
        raise ValueError(f"{what} must be {', '.join(names[:-1])} or {names[-1]}, "
                         f"got {value!r}")
    return kind[name]  # type: ignore[index]


def _optional(value: float) -> Optional[float]:
    """0 in a message field means "the module's default" (None in the core)."""
    return None if value == 0.0 else float(value)


def _wall_from_msg(msg: SbcWall, index: int) -> OneWall:
    where = f"wall {index}"
    vertex = Vertex(_enum(VertexType, msg.vertex_type or "NONE", f"{where} vertex_type"),
                    msg.vertex_angle,
                    _enum(VertexAction, msg.vertex_action or "END_FOLLOW",
                          f"{where} vertex_action"))
    return OneWall(_enum(Side, msg.side, f"{where} side"), msg.follow_distance,
                   msg.blind_length, msg.search_length, vertex)


def request_from_msg(kind: str, msg: Any) -> Any:
    """The core request of action ``kind`` from a message holding its fields (an
    ``SbcAction`` or the goal of the single-action request of that kind).

    Raises:
        ValueError: unknown kind, or parameters the core refuses (its message, naming the
            parameter).
    """
    if kind == "turn":
        return Turn(msg.dtheta)
    if kind == "move":
        return Move(tuple(MoveLeg(leg.dtheta, leg.length) for leg in msg.legs))
    if kind == "arc":
        return Arc(msg.dtheta, msg.radius, _enum(Direction, msg.direction or "FORWARD",
                                                 "Arc direction"))
    if kind == "move_to_contact":
        return MoveToContact(msg.max_travel, msg.contact_distance, msg.tolerance,
                             _enum(Direction, msg.direction or "FORWARD",
                                   "MoveToContact direction"),
                             _optional(msg.blind_travel), _optional(msg.sector_half_angle))
    if kind == "parallelize":
        return Parallelize(msg.theta_min, _enum(Side, msg.side, "Parallelize side"))
    if kind == "wall_follow":
        walls = tuple(_wall_from_msg(w, k) for k, w in enumerate(msg.walls))
        detection = _enum(VertexDetection, msg.vertex_detection or "AUTO", "vertex_detection")
        if detection is VertexDetection.SERVOED:
            raise ValueError("vertex_detection SERVOED needs the Laser module's servoed shot "
                             "mode (azimuth and shot posters), which has no interface yet")
        return WallFollow(walls, msg.max_opening,
                          _enum(DwReference, msg.dw_reference or "BODY", "dw_reference"),
                          detection, _optional(msg.max_approach_angle))
    if kind == "follow_corridor":
        return FollowCorridor(msg.length, msg.offset, msg.min_clearance, msg.max_opening,
                              msg.one_wall_time)
    if kind == "maintain_position":
        return MaintainPosition(msg.tolerance or 0.05, msg.max_travel or 1.0)
    if kind == "lose_obstacles":
        return LoseObstacles(msg.min_clearance, msg.max_travel or 1.0)
    kinds = ", ".join([*ACTION_REQUESTS, *PLAN_ONLY_KINDS])
    raise ValueError(f"unknown action kind {kind!r}; kinds: {kinds}")


def requests_from_msgs(actions: Iterable[SbcAction]) -> list[Any]:
    """The core requests of a list of ``SbcAction``; ValueError naming the bad action."""
    out = []
    for k, action in enumerate(actions):
        kind = str(action.kind).strip().lower()
        try:
            out.append(request_from_msg(kind, action))
        except ValueError as exc:
            raise ValueError(f"action {k} ({action.kind or 'no kind'}): {exc}") from exc
    return out


def info_to_msgs(info: Mapping[str, InfoValue]) -> list[SbcValue]:
    """Progress numbers as ``SbcValue`` messages (strings in ``text``, the value NaN)."""
    out = []
    for name, value in info.items():
        if isinstance(value, str):
            out.append(SbcValue(name=name, value=math.nan, text=value))
        else:
            out.append(SbcValue(name=name, value=float(value)))
    return out


def _position(pose: Pose2D, stamp: float) -> RobotPosition:
    msg = RobotPosition(x=pose.x, y=pose.y, theta=pose.theta)
    msg.header.frame_id = "odom"
    msg.header.stamp = seconds_to_time_msg(stamp)
    return msg


def status_report(status: ActionStatus, reason: str = "") -> Report:
    """The module report of an action's final status (DONE is OK)."""
    if status is ActionStatus.DONE:
        return ReportCatalog.OK
    report = SbcReports.by_name(status.value)
    assert report is not None, f"no SBC report for {status.value}"
    return report.with_message(reason) if reason else report


def action_report(report: ActionReport, override: Optional[Report] = None) -> Report:
    """The module report of one action's final reply, naming the action."""
    if override is not None:
        return override
    reason = report.info.get("reason", "")
    what = f"action {report.index} {report.name}"
    return status_report(report.status, f"{what}: {reason}" if reason else what)


def action_report_to_msg(report: ActionReport, override: Optional[Report] = None
                         ) -> SbcActionReport:
    """A core :class:`ActionReport` as ``SbcActionReport`` (``override``: another report,
    e.g. STALE_POSTER for an action cut short)."""
    return SbcActionReport(
        index=report.index, action=report.name, task=report.task,
        report=report_to_msg(action_report(report, override)), phase=report.phase,
        started=seconds_to_time_msg(report.start_time),
        ended=seconds_to_time_msg(report.end_time),
        start_pose=_position(report.start_pose, report.start_time),
        end_pose=_position(report.end_pose, report.end_time),
        info=info_to_msgs(report.info))


def _finite_rows(rows: np.ndarray) -> tuple[np.ndarray, int]:
    keep = np.all(np.isfinite(rows), axis=1) if rows.size else np.ones(len(rows), dtype=bool)
    return rows[keep], int(np.count_nonzero(~keep))


def _pose_of(robot: RobotPosition) -> Optional[Pose2D]:
    """The pose a poster's geometry is expressed at; None when it carries none."""
    if stamp_seconds(robot) is None:
        return None
    pose = Pose2D(robot.x, robot.y, robot.theta)
    return pose if pose.is_finite else None


def _motion(then: Optional[Pose2D], now: Pose2D) -> Pose2D:
    """The robot frame at ``then`` expressed in the robot frame at ``now`` (odometry)."""
    return Pose2D() if then is None else now.inverse().compose(then)


def segments_from_msg(msg: Segments, now: Pose2D) -> tuple[PerceivedSegments, int]:
    """The segments and points of a ``Segments`` poster in the current robot frame, and how
    many non-finite rows were dropped."""
    seg = np.array([[s.x1, s.y1, s.x2, s.y2] for s in msg.segments],
                   dtype=np.float64).reshape(-1, 4)
    pts = np.column_stack([np.asarray(msg.point_x, dtype=np.float64),
                           np.asarray(msg.point_y, dtype=np.float64)]).reshape(-1, 2)
    seg, bad_seg = _finite_rows(seg)
    pts, bad_pts = _finite_rows(pts)
    motion = _motion(_pose_of(msg.robot), now)
    if seg.size:
        seg = motion.transform_points(seg.reshape(-1, 2)).reshape(-1, 4)
    if pts.size:
        pts = motion.transform_points(pts)
    return PerceivedSegments(seg.reshape(-1, 2, 2), pts), bad_seg + bad_pts


def echoes_from_msg(msg: UsEchos, now: Pose2D) -> SonarEchoes:
    """The sonar acquisition of a ``UsEchos`` poster; the sensor poses are moved into the
    current robot frame, so each echo point is where odometry puts it now.

    Raises:
        ValueError: mis-sized arrays, non-finite sensor poses, a bad range limit.
    """
    ranges = np.asarray(msg.ranges, dtype=np.float64)
    k = ranges.shape[0]
    poses = np.column_stack([np.asarray(a, dtype=np.float64).reshape(-1)
                             for a in (msg.sensor_x, msg.sensor_y, msg.sensor_theta)]) \
        if len(msg.sensor_x) == len(msg.sensor_y) == len(msg.sensor_theta) else None
    if poses is None or poses.shape[0] != k:
        raise ValueError(f"{k} ranges but sensor poses of sizes {len(msg.sensor_x)}, "
                         f"{len(msg.sensor_y)}, {len(msg.sensor_theta)}")
    motion = _motion(_pose_of(msg.robot), now)
    if k and np.all(np.isfinite(poses)):
        poses = np.column_stack([motion.transform_points(poses[:, :2]),
                                 poses[:, 2] + motion.theta])
    return SonarEchoes(ranges, np.asarray(msg.valid, dtype=bool), poses,
                       range_max=float(msg.range_max),
                       cone_half_angle=float(msg.cone_half_angle))


def tunable_names(tunables: Tunables) -> dict[str, Any]:
    """``<section>.<field>`` → value of every gain and threshold."""
    out: dict[str, Any] = {}
    for section in fields(tunables):
        group = getattr(tunables, section.name)
        for item in fields(group):
            out[f"{section.name}.{item.name}"] = getattr(group, item.name)
    return out


def tunables_with(tunables: Tunables, changes: Mapping[str, Any]) -> Tunables:
    """``tunables`` with ``<section>.<field>`` changes, validated by the core's dataclasses.

    Raises:
        ValueError: unknown name, or a value the core refuses (its message).
    """
    by_section: dict[str, dict[str, Any]] = {}
    for name, given in changes.items():
        section, _, item = name.partition(".")
        group = getattr(tunables, section, None)
        if group is None or item not in {f.name for f in fields(group)}:
            raise ValueError(f"unknown SBC tunable {name!r}")
        current = getattr(group, item)
        value = given
        if isinstance(current, float) and isinstance(given, int) and not isinstance(given, bool):
            value = float(given)
        if type(value) is not type(current):
            raise ValueError(f"{name} must be {type(current).__name__}, got {given!r}")
        by_section.setdefault(section, {})[item] = value
    return replace(tunables, **{s: replace(getattr(tunables, s), **v)
                                for s, v in by_section.items()})


# ------------------------------------------------------------------------------------------
# the module
# ------------------------------------------------------------------------------------------


class SbcModule(GenomModule[SbcConfig]):
    """Sensor-based control: SBC actions and the SBCM plan sequencer, driving Loco."""

    reports = SbcReports
    config_type = SbcConfig

    def check_config(self, config: SbcConfig) -> Optional[str]:
        if config.sensor_timeout < config.sensor_brake_age:
            return "sensor_timeout must be >= sensor_brake_age"
        return None

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("sbc", **node_kwargs)
        self.robot = RobotModel.from_profile(load_profile(self.config.profile))
        self.tunables = self._declare_tunables()
        self.add_on_set_parameters_callback(self._on_set_tunables)
        self.rejected_measures = 0
        self.sensors_late = False  # set by observe()
        self.position: PosterReader[RobotPosition] = self.add_reader("/loco/position",
                                                                     RobotPosition)
        self.echos: PosterReader[UsEchos] = self.add_reader("/us/echos", UsEchos)
        self.us_segments: PosterReader[Segments] = self.add_reader("/us/segments", Segments)
        self.laser_segments: PosterReader[Segments] = self.add_reader("/laser/segments",
                                                                      Segments)
        self.driver = LocoDriver(self, self.config.reference_max_age)
        self.state_poster = self.add_poster("state", SbcState)
        self.suspended: Optional[PlanRun] = None
        """The last plan suspended on an error reply (``plan`` with ``resume`` goes on)."""
        self.add_task("control", self.config.period, permanent=self._permanent)
        for kind, action_type in ACTION_REQUESTS.items():
            self.add_execution_request(
                kind, action_type, "control", self._main, start=self._single_start(kind),
                end=self._halt, inter=self._interrupted, incompatible=MOTIONS,
                validate=self._single_validator(kind),
                description=f"SBC action {kind} (thesis §4.3)")
        self.add_execution_request(
            "plan", SbcPlan, "control", self._main, start=self._plan_start, end=self._halt,
            inter=self._interrupted, incompatible=MOTIONS, validate=self._validate_plan,
            description="SBCM sequencer: run SBC actions one after the other (§4.2)")
        self.add_execution_request(
            "stop", Stop, "control", self._stop_main, incompatible=MOTIONS,
            description="stop: the running action brakes by damping, the plan is abandoned")
        self.add_control_request("append", SbcAppend, self._append)
        self.add_control_request("abandon", SbcAbandon, self._abandon)

    # ----------------------------------------------------------------- tunables
    def _declare_tunables(self) -> Tunables:
        defaults = Tunables()
        values: dict[str, Any] = {}
        for name, default in tunable_names(defaults).items():
            descriptor = ParameterDescriptor(
                description=f"SBC gain {name} (hilare_sbc/tunables.py, validated there)")
            try:
                values[name] = self.declare_parameter(name, default, descriptor).value
            except ParameterException as exc:
                raise ConfigError(f"sbc: parameter {name}: {exc}") from exc
        try:
            return tunables_with(defaults, values)
        except ValueError as exc:
            raise ConfigError(f"sbc: {exc}") from exc

    def _on_set_tunables(self, params: list[Parameter]) -> SetParametersResult:
        names = tunable_names(self.tunables)
        changes = {p.name: p.value for p in params if p.name in names}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            candidate = tunables_with(self.tunables, changes)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.tunables = candidate  # new actions use them; running ones keep theirs
        return SetParametersResult(successful=True)

    # ----------------------------------------------------------------- perception
    def _stale(self, reader: PosterReader[Any], max_age: float, now: float) -> Report:
        age = reader.measures_age(now)
        what = "never received" if math.isinf(age) else f"measured {age:.2f} s ago"
        return ReportCatalog.STALE_POSTER.with_message(
            f"{reader.topic} {what} (max {max_age} s): robot stopped")

    def _reject(self, what: str, count: int = 1) -> None:
        self.rejected_measures += count
        self.get_logger().warning(f"{what} ({self.rejected_measures} rejected so far)",
                                  throttle_duration_sec=5.0)

    def observe(self, now: float) -> tuple[Optional[Observation], Optional[Report]]:
        """What an action step reads now, or the STALE_POSTER report that stops the robot
        (``sensors_late`` then tells whether it is the sensors' measures, older than
        ``sensor_brake_age`` but not ``sensor_timeout``: brake and wait)."""
        cfg = self.config
        robot = self.position.fresh(cfg.position_timeout, now)
        if robot is None:
            return None, self._stale(self.position, cfg.position_timeout, now)
        measured = Pose2D(robot.x, robot.y, robot.theta)
        if not (measured.is_finite and math.isfinite(robot.v) and math.isfinite(robot.w)):
            return None, ReportCatalog.STALE_POSTER.with_message(
                f"{self.position.topic} is not finite ({measured}, v={robot.v}, w={robot.w}): "
                f"robot stopped")
        pose = self.predicted(measured, robot.v, robot.w, self.position.age(now))
        readers: list[tuple[str, PosterReader[Any]]] = []
        if cfg.use_us:
            readers += [("sonar", self.echos), ("sonar_segments", self.us_segments)]
        if cfg.use_laser:
            readers.append(("laser", self.laser_segments))
        seen: dict[str, Any] = {}
        self.sensors_late = False
        for key, reader in readers:
            msg = reader.fresh_measures(cfg.sensor_brake_age, now)
            if msg is None:
                self.sensors_late = reader.measures_age(now) <= cfg.sensor_timeout
                return None, self._stale(reader, cfg.sensor_timeout, now)
            try:
                if key == "sonar":
                    seen[key] = echoes_from_msg(msg, pose)
                else:
                    seen[key], dropped = segments_from_msg(msg, pose)
                    if dropped:
                        self._reject(f"{reader.topic}: {dropped} non-finite rows dropped",
                                     dropped)
            except ValueError as exc:  # malformed: this cycle goes without it
                self._reject(f"{reader.topic} rejected: {exc}")
        return Observation(pose, robot.v, robot.w, seen.get("sonar"), seen.get("laser"),
                           seen.get("sonar_segments")), None

    def predicted(self, measured: Pose2D, v: float, w: float, age: float) -> Pose2D:
        """Where the robot is when the set-point computed now reaches the wheels.

        The actions' braking laws assume their command acts at once on the pose they read
        (the harness's loop); through ROS the position is ``age`` old and the set-point acts
        ``latency`` later, a loop delay near one period that makes a free-space turn cycle
        around its goal. The pose is advanced along the kinematics (eq. 3.7) at the measured
        speeds over ``age``, then at the last set-point over ``latency`` (a Smith predictor).
        """
        age = min(max(age, 0.0), self.config.position_timeout)
        return arc_pose(arc_pose(measured, v, w, age), self.driver.v_sent, self.driver.w_sent,
                        self.config.latency)

    # ----------------------------------------------------------------- validation
    def _single_validator(self, kind: str) -> Callable[[Any], Optional[str]]:
        def validate(goal: Any) -> Optional[str]:
            try:
                request_from_msg(kind, goal)
            except ValueError as exc:
                return str(exc)
            return None
        return validate

    def _validate_plan(self, goal: Any) -> Optional[str]:
        if not goal.actions and not goal.resume:
            return "a plan needs at least one action"
        try:
            requests_from_msgs(goal.actions)
        except ValueError as exc:
            return str(exc)
        return None

    # ----------------------------------------------------------------- start codels
    def _single_start(self, kind: str) -> Callable[[Activity], ActivityState]:
        def start(act: Activity) -> ActivityState:
            run = PlanRun.of(self.robot, self.tunables, [request_from_msg(kind, act.goal)],
                             kind)
            return self._begin(act, run)
        return start

    def _plan_start(self, act: Activity) -> ActivityState:
        requests = requests_from_msgs(act.goal.actions)
        if not act.goal.resume:
            return self._begin(act, PlanRun.of(self.robot, self.tunables, requests,
                                               act.goal.task))
        run = self.suspended
        if run is None or run.plan.status is not PlanStatus.SUSPENDED:
            return act.finish(SbcReports.NO_PLAN.with_message("resume: no suspended plan"))
        run.append(requests, act.goal.task)
        run.plan.resume()
        self.suspended = None
        act.data.run = run
        act.data.first = len(run.plan.reports)  # replies before this request are not ours
        act.data.abandoning = False
        return self._main(act)

    def _begin(self, act: Activity, run: PlanRun) -> ActivityState:
        act.data.run = None
        act.data.first = 0
        act.data.abandoning = False
        observation, failure = self.observe(act.now)
        if observation is None:
            self._send_ref(0.0, 0.0, last=True)
            return act.finish(failure or ReportCatalog.STALE_POSTER)
        self.suspended = None  # a new plan replaces a suspended one
        run.plan.start(observation.pose, act.now)
        act.data.run = run
        return self._main(act, observation)

    # ----------------------------------------------------------------- main codel
    def _main(self, act: Activity, observation: Optional[Observation] = None) -> ActivityState:
        run: PlanRun = act.data.run
        failure: Optional[Report] = None
        if observation is None:
            observation, failure = self.observe(act.now)
        if observation is None:
            if self.sensors_late:
                return self._wait_for_sensors(act)
            return self._cut_short(act, failure or ReportCatalog.STALE_POSTER)
        self.driver.sensors_back(act)
        loco_failed = self._drive(act)
        if loco_failed is not None:
            return self._cut_short(act, loco_failed)
        out = run.plan.step(observation, self.config.period, act.now)
        self._account(act, out)
        if run.plan.status is PlanStatus.RUNNING:
            self._send_ref(out.v, out.w)
            return S.EXEC
        self._send_ref(0.0, 0.0)
        act.report = self._final_report(act, run.plan)
        if run.plan.status is PlanStatus.SUSPENDED:
            self.suspended = run
        return S.END

    def _account(self, act: Activity, out: PlanOutput) -> None:
        """Feedback, outputs and the state poster after one sequencer cycle."""
        run: PlanRun = act.data.run
        replies = [action_report_to_msg(r) for r in out.finished]
        feedback = act.feedback
        feedback.phase = out.phase
        feedback.info = info_to_msgs(out.info)
        if act.request.name == "plan":
            feedback.index = max(0, out.index)
            feedback.action = out.name
            feedback.task = run.task
            feedback.plan_length = len(run.plan)
            act.output.actions = [*act.output.actions, *replies]
            act.output.plan_length = len(run.plan)
        elif replies:
            act.output.action = replies[-1]
        act.progress()
        self._write_state(act.request.name, run, out)

    @staticmethod
    def _final_report(act: Activity, plan: Plan) -> Report:
        """OK listing every reply, the failed action's report (suspended), or ABORTED."""
        mine = plan.reports[act.data.first:]
        summary = ", ".join(f"{r.index} {r.name} {status_report(r.status).name}"
                            for r in mine)
        if plan.status is PlanStatus.DONE:
            return ReportCatalog.OK.with_message(f"{len(mine)} action(s) done: {summary}")
        last = mine[-1] if mine else None
        if plan.status is PlanStatus.ABANDONED or last is None:
            where = f" at action {last.index} {last.name}" if last is not None else ""
            return SbcReports.ABORTED.with_message(
                f"abandoned{where}; the robot stopped by damping ({summary})")
        report = action_report(last)
        return report.with_message(f"{report.message}; plan suspended ({summary})")

    def _wait_for_sensors(self, act: Activity) -> ActivityState:
        """Late measures: brake at Loco's limits, keep the action where it is."""
        loco_failed = self.driver.wait_for_sensors(
            act, f"sensor measures older than {self.config.sensor_brake_age} s (the action ends "
                 f"at {self.config.sensor_timeout} s)")
        if loco_failed is not None:
            return self._cut_short(act, loco_failed)
        return S.EXEC

    def _cut_short(self, act: Activity, report: Report) -> ActivityState:
        """A stale poster or Loco's failure: stop the robot now, reply ``report``."""
        self._send_ref(0.0, 0.0, last=True)
        run: PlanRun = act.data.run
        action = run.plan.current
        if action is not None and not action.status.final and action.start_pose is not None:
            robot = self.position.value
            pose = action.start_pose
            if robot is not None and Pose2D(robot.x, robot.y, robot.theta).is_finite:
                pose = Pose2D(robot.x, robot.y, robot.theta)
            cut = ActionReport(run.plan.index, action.name, run.task, action.status,
                               action.phase, action.start_time, act.now, action.start_pose,
                               pose, dict(action.info))
            reply = action_report_to_msg(cut, override=report)
            if act.request.name == "plan":
                act.output.actions = [*act.output.actions, reply]
            else:
                act.output.action = reply
        act.report = report
        return S.END

    # ----------------------------------------------------------------- end and interruption
    def _interrupted(self, act: Activity) -> ActivityState:
        """INTER: the running action brakes by damping only (its abort), then Loco stops."""
        run: Optional[PlanRun] = getattr(act.data, "run", None)
        if run is not None and run.plan.status is PlanStatus.RUNNING:
            if not act.data.abandoning:
                run.plan.abandon()
                act.data.abandoning = True
            observation, _ = self.observe(act.now)
            if observation is not None:  # stale: Loco brakes at its limits instead
                out = run.plan.step(observation, self.config.period, act.now)
                self._account(act, out)
                if run.plan.status is PlanStatus.RUNNING:
                    self._send_ref(out.v, out.w)
                    return S.INTER
        return self._halt(act)

    def _halt(self, act: Activity) -> ActivityState:
        """END and INTER: a last zero reference makes Loco brake to rest; wait for its reply."""
        done = self.driver.stopped(act)
        if getattr(act.data, "halt_started", None) is None:
            act.data.halt_started = act.now
        if done or act.now - act.data.halt_started > self.config.halt_timeout:
            act.output.final_position = self.position.value or RobotPosition()
            self._write_state("", getattr(act.data, "run", None), None)
            return S.ETHER
        return act.state

    def _stop_main(self, act: Activity) -> ActivityState:
        """stop: the interrupted action has braked (its INTER ran first); drop the plan."""
        if self.suspended is not None:
            self.suspended.plan.abandon()
            self.suspended = None
        self._send_ref(0.0, 0.0, last=True)
        return act.finish(ReportCatalog.OK)

    # ----------------------------------------------------------------- control requests
    def _running(self) -> Optional[Activity]:
        """The activity whose plan runs (START or EXEC), if any."""
        return next((a for a in self.core.task_activities("control")
                     if a.state in RUNNING_STATES and getattr(a.data, "run", None) is not None),
                    None)

    def _append(self, request: Any, response: Any) -> Report:
        try:
            requests = requests_from_msgs(request.actions)
        except ValueError as exc:
            return ReportCatalog.INVALID_PARAMETER.with_message(str(exc))
        act = self._running()
        run: Optional[PlanRun] = None
        if act is not None and act.request.name == "plan":
            run = act.data.run
        if run is None or run.plan.status is not PlanStatus.RUNNING:
            run = self.suspended
        if run is None:
            return SbcReports.NO_PLAN.with_message("no running or suspended plan to append to")
        try:
            run.append(requests, request.task)
        except ValueError as exc:
            return ReportCatalog.INVALID_PARAMETER.with_message(str(exc))
        response.plan_length = len(run.plan)
        return ReportCatalog.OK

    def _abandon(self, request: Any, response: Any) -> Report:
        act = self._running()
        if act is not None:
            act.data.run.plan.abandon()  # the main codel steps the damping stop, then ABORTED
            response.abandoned = True
            return ReportCatalog.OK
        if self.suspended is not None:
            self.suspended.plan.abandon()
            self.suspended = None
            response.abandoned = True
            return ReportCatalog.OK
        response.abandoned = False
        return SbcReports.NO_PLAN.with_message("no running or suspended plan to abandon")

    # ----------------------------------------------------------------- posters and Loco
    def _permanent(self, now: float) -> None:
        if not any(a.state in (S.START, S.EXEC, S.END, S.INTER)
                   for a in self.core.task_activities("control")):
            self._write_state("", self.suspended, None)

    def _write_state(self, request: str, run: Optional[PlanRun], out: Optional[PlanOutput]
                     ) -> None:
        msg = SbcState(request=request, v=float(self.driver.v_sent), w=float(self.driver.w_sent))
        msg.header.frame_id = "odom"
        if run is None:
            msg.plan_status = PlanStatus.IDLE.value
        else:
            index, name, phase = run.plan.progress()
            msg.plan_status = run.plan.status.value
            msg.index = max(0, index)
            msg.plan_length = len(run.plan)
            msg.action = name
            msg.phase = phase
            msg.task = run.task
        if out is not None:
            msg.info = info_to_msgs(out.info)
        self.state_poster.write(msg)

    def _send_ref(self, v: float, w: float, last: bool = False) -> None:
        """Write ``/sbc/ref``: a speed command (``pose_valid`` false) for Loco to track."""
        self.driver.command(v, w, last)

    def _drive(self, act: Activity) -> Optional[Report]:
        """Have Loco track /sbc/ref (once per activity); Loco's failure report, if any."""
        return self.driver.drive(act)


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare_sbc sbc``."""
    return run_node(SbcModule, args)
