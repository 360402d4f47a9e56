"""GenoM modules as ROS 2 nodes: the thin layer between rclpy and :class:`ModuleCore`.

Mapping (ARCHITECTURE §4): execution task = timer in its own callback group; execution
request = action ``~/<request>`` (goal accepted = activity created, status EXECUTING plus a
first feedback = intermediate reply, result = final reply with its report, cancel =
interruption); control request = service ``~/<request>`` whose response carries a report;
poster = latched topic ``~/<poster>``; control poster = ``~/control``; ``~/abort`` service;
tunables = ROS parameters declared from the module's config dataclass.

Invalid execution requests are accepted and aborted at once with their report, so the client
learns why (a rejected goal carries no result).
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, Optional, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from hilare.genom.activity import Activity, Codel, ExecRequest, Validator
from hilare.genom.config import ModuleConfig, ParamInfo, check_value, coerce, param_infos
from hilare.genom.conversions import activity_to_msg, report_to_msg, task_to_msg
from hilare.genom.core import ModuleCore, TaskSpec
from hilare.genom.poster import CONTROL_POSTER_QOS, PosterReader, PosterWriter
from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.states import ActivityState
from hilare.genom.timing import TaskTiming
from hilare_msgs.msg import ControlPoster
from hilare_msgs.srv import Abort

ConfigT = TypeVar("ConfigT", bound=ModuleConfig)
ControlHandler = Callable[[Any, Any], Report]
"""A control request's codel: fills the response's outputs and returns the report."""


class ConfigError(ValueError):
    """The module's parameters (from YAML or overrides) are invalid; the message says which."""


@dataclass
class _GoalLink:
    """What ties an activity to its action goal."""

    goal_handle: ServerGoalHandle
    done: Future
    executing: bool = False


class GenomModule(Node, Generic[ConfigT]):
    """Base class of every Hilare2 module node.

    A subclass sets :attr:`reports` and :attr:`config_type`, then in its constructor declares
    tasks (:meth:`add_task`), posters (:meth:`add_poster`, :meth:`add_reader`), control
    requests (:meth:`add_control_request`) and execution requests
    (:meth:`add_execution_request`). Codels are plain functions of the activity.

    Args:
        module: module (and node) name; entities live under ``/<module>/``.
        **node_kwargs: passed to :class:`rclpy.node.Node` (``context``, ``cli_args``,
            ``parameter_overrides``, ``namespace``...).
    """

    reports: type[ReportCatalog] = ReportCatalog
    config_type: type = ModuleConfig

    def __init__(self, module: str, **node_kwargs: Any) -> None:
        super().__init__(module, **node_kwargs)
        self.module = module
        self._lock = threading.RLock()
        self.core = ModuleCore(
            module, self.reports, listener=self, log_error=self.get_logger().error
        )
        self._control_group = MutuallyExclusiveCallbackGroup()
        self._timings: dict[str, TaskTiming] = {}
        self._action_types: dict[str, Any] = {}
        self._servers: list[ActionServer] = []
        self._links: dict[bytes, _GoalLink] = {}
        self._service_types: dict[str, Any] = {}
        self._control_dirty = True
        self._param_infos: dict[str, ParamInfo] = {}
        self.config: ConfigT = self._declare_config()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._control_writer = PosterWriter(self, "~/control", ControlPoster,
                                            CONTROL_POSTER_QOS)
        self.create_service(Abort, "~/abort", self._on_abort, callback_group=self._control_group)
        self._control_timer = self.create_timer(
            self.config.control_poster_period,
            self._publish_control,
            callback_group=self._control_group,
        )

    # ------------------------------------------------------------------ clock
    def now_seconds(self) -> float:
        """The node clock (sim time when ``use_sim_time``) in seconds."""
        return self.get_clock().now().nanoseconds * 1e-9

    # ------------------------------------------------------------------ parameters
    def _declare_config(self) -> ConfigT:
        values: dict[str, Any] = {}
        for info in param_infos(self.config_type):
            self._param_infos[info.name] = info
            descriptor = ParameterDescriptor(
                description=info.description, read_only=info.read_only
            )
            if info.type is float and (info.min is not None or info.max is not None):
                descriptor.floating_point_range = [
                    FloatingPointRange(
                        from_value=float(info.min if info.min is not None else -sys.float_info.max),
                        to_value=float(info.max if info.max is not None else sys.float_info.max),
                        step=0.0,
                    )
                ]
            elif info.type is int and (info.min is not None or info.max is not None):
                descriptor.integer_range = [
                    IntegerRange(
                        from_value=int(info.min if info.min is not None else -(2**63)),
                        to_value=int(info.max if info.max is not None else 2**63 - 1),
                        step=1,
                    )
                ]
            try:
                value = self.declare_parameter(info.name, info.default, descriptor).value
            except ParameterException as exc:
                raise ConfigError(f"{self.module}: parameter {info.name}: {exc}") from exc
            problem = check_value(info, value)
            if problem is not None:
                raise ConfigError(f"{self.module}: {problem}")
            values[info.name] = coerce(info, value)
        config = self.config_type(**values)
        problem = self.check_config(config)
        if problem is not None:
            raise ConfigError(f"{self.module}: {problem}")
        return config

    def check_config(self, config: ConfigT) -> Optional[str]:
        """Cross-field validation of a whole configuration; override in modules."""
        return None

    def on_config_changed(self, old: ConfigT, new: ConfigT) -> None:
        """Called after a parameter change was accepted; override in modules."""

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, Any] = {}
        for prm in params:
            info = self._param_infos.get(prm.name)
            if info is None:
                continue  # parameters the framework does not own (use_sim_time...)
            problem = check_value(info, prm.value)
            if problem is not None:
                return SetParametersResult(successful=False, reason=problem)
            changes[prm.name] = coerce(info, prm.value)
        if not changes:
            return SetParametersResult(successful=True)
        candidate = dataclasses.replace(self.config, **changes)
        problem = self.check_config(candidate)
        if problem is not None:
            return SetParametersResult(successful=False, reason=problem)
        old, self.config = self.config, candidate
        if "control_poster_period" in changes and hasattr(self, "_control_timer"):
            self._control_timer.cancel()
            self.destroy_timer(self._control_timer)
            self._control_timer = self.create_timer(
                candidate.control_poster_period,
                self._publish_control,
                callback_group=self._control_group,
            )
        self.on_config_changed(old, candidate)
        self._control_dirty = True
        return SetParametersResult(successful=True)

    def update_config(self, **changes: Any) -> Report:
        """Change parameters through the same validation as ``ros2 param set``."""
        unknown = [name for name in changes if name not in self._param_infos]
        if unknown:
            return ReportCatalog.INVALID_PARAMETER.with_message(
                f"unknown parameter(s): {', '.join(unknown)}"
            )
        try:
            result = self.set_parameters_atomically(
                [Parameter(name, value=value) for name, value in changes.items()]
            )
        except ParameterException as exc:
            return ReportCatalog.INVALID_PARAMETER.with_message(str(exc))
        if not result.successful:
            return ReportCatalog.INVALID_PARAMETER.with_message(result.reason)
        return ReportCatalog.OK

    # ------------------------------------------------------------------ declarations
    def add_task(
        self,
        name: str,
        period: float,
        permanent: Optional[Callable[[float], None]] = None,
        description: str = "",
    ) -> TaskSpec:
        """Declare an execution task: a timer at ``period`` (clock seconds) in its own group."""
        spec = self.core.add_task(TaskSpec(name, period, permanent, description))
        self._timings[name] = TaskTiming(name, period)
        group = MutuallyExclusiveCallbackGroup()
        self.create_timer(period, lambda: self._run_task(name), callback_group=group)
        return spec

    def add_poster(self, name: str, msg_type: type) -> PosterWriter[Any]:
        """Declare a poster ``/<module>/<name>`` written by this module."""
        return PosterWriter(self, f"~/{name}", msg_type)

    def add_reader(
        self,
        topic: str,
        msg_type: type,
        on_update: Optional[Callable[[Any], None]] = None,
    ) -> PosterReader[Any]:
        """Read another module's poster (also for "track the poster named X" at run time)."""
        return PosterReader(self, topic, msg_type, on_update, callback_group=self._control_group)

    def add_control_request(
        self,
        name: str,
        srv_type: type,
        handler: ControlHandler,
        allowed_when_frozen: bool = False,
    ) -> None:
        """Declare a control request: service ``~/<name>``; ``handler(request, response)``
        fills the outputs and returns the report put in ``response.report``."""
        self._service_types[name] = srv_type

        def serve(request: Any, response: Any) -> Any:
            with self._lock:
                self.core.requests_received += 1
                if self.core.frozen and not allowed_when_frozen:
                    report = ReportCatalog.WAIT_ABORT_ZOMBIE_ACTIVITY.with_message(
                        f"{self.module} is frozen by zombie activity "
                        f"{self.core.zombie.name if self.core.zombie else '?'}; "
                        f"call /{self.module}/abort"
                    )
                else:
                    try:
                        report = handler(request, response)
                    except Exception as exc:
                        self.get_logger().error(f"control request {name} raised {exc!r}")
                        report = ReportCatalog.CODEL_EXCEPTION.with_message(
                            f"{name} raised {exc!r}"
                        )
                if not report.ok:
                    self.core.requests_rejected += 1
                self.core.last_report = report
                response.report = report_to_msg(report)
                self._control_dirty = True
                self._flush_control()
                return response

        self.create_service(srv_type, f"~/{name}", serve, callback_group=self._control_group)

    def add_execution_request(
        self,
        name: str,
        action_type: type,
        task: str,
        main: Codel,
        *,
        start: Optional[Codel] = None,
        end: Optional[Codel] = None,
        inter: Optional[Codel] = None,
        fail: Optional[Codel] = None,
        incompatible: frozenset[str] | set[str] = frozenset(),
        max_activities: int = 1,
        validate: Optional[Validator] = None,
        description: str = "",
    ) -> ExecRequest:
        """Declare an execution request: action ``~/<name>`` stepped by task ``task``."""
        for section, fieldname in (("Result", "report"), ("Feedback", "activity")):
            if fieldname not in getattr(action_type, section).get_fields_and_field_types():
                raise TypeError(f"{action_type.__name__}.{section} needs a field {fieldname!r}")
        spec = self.core.add_request(
            ExecRequest(
                name=name,
                task=task,
                main=main,
                start=start,
                end=end,
                inter=inter,
                fail=fail,
                incompatible=frozenset(incompatible),
                max_activities=max_activities,
                validate=validate,
                description=description,
            )
        )
        self._action_types[name] = action_type
        server = ActionServer(
            self,
            action_type,
            f"~/{name}",
            execute_callback=self._execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            handle_accepted_callback=lambda handle: self._accepted(name, handle),
            cancel_callback=self._cancel,
            callback_group=self._control_group,
            result_timeout=round(self.config.result_timeout),
        )
        self._servers.append(server)
        return spec

    def request_type(self, name: str) -> tuple[str, Any]:
        """``("execution", action type)`` or ``("control", service type)`` of request ``name``.

        Raises:
            KeyError: the module has no such request (the message lists those it has).
        """
        if name in self._action_types:
            return "execution", self._action_types[name]
        if name in self._service_types:
            return "control", self._service_types[name]
        known = sorted([*self._action_types, *self._service_types, "abort"])
        raise KeyError(f"{self.module} has no request {name!r}; it has {', '.join(known)}")

    # ------------------------------------------------------------------ actions
    def _accepted(self, request: str, goal_handle: ServerGoalHandle) -> None:
        action_type = self._action_types[request]
        with self._lock:
            link = _GoalLink(goal_handle, Future())
            self._links[bytes(goal_handle.goal_id.uuid)] = link
            self.core.submit(
                request,
                goal_handle.request,
                output=action_type.Result(),
                feedback=action_type.Feedback(),
                now=self.now_seconds(),
                handle=link,
            )
            self._control_dirty = True
            self._flush_control()

    @staticmethod
    def _link_of(act: Activity) -> Optional[_GoalLink]:
        return act.handle if isinstance(act.handle, _GoalLink) else None

    async def _execute(self, goal_handle: ServerGoalHandle) -> Any:
        link = self._links[bytes(goal_handle.goal_id.uuid)]
        act: Activity = await link.done
        del self._links[bytes(goal_handle.goal_id.uuid)]
        result = act.output
        result.report = report_to_msg(act.report)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif act.report.ok:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _cancel(self, goal_handle: ServerGoalHandle) -> CancelResponse:
        link = self._links.get(bytes(goal_handle.goal_id.uuid))
        if link is None:
            return CancelResponse.REJECT
        with self._lock:
            act = next((a for a in self.core.activities.values() if a.handle is link), None)
            if act is None:
                return CancelResponse.REJECT
            _report, acted = self.core.abort(act.id, now=self.now_seconds(), by="cancel")
            self._control_dirty = True
            self._flush_control()
        return CancelResponse.ACCEPT if acted else CancelResponse.REJECT

    def _on_abort(self, request: Abort.Request, response: Abort.Response) -> Abort.Response:
        with self._lock:
            report, acted = self.core.abort(
                int(request.activity_id), now=self.now_seconds(), by="abort"
            )
            self.core.requests_received += 1
            self.core.last_report = report
            response.report = report_to_msg(report)
            response.aborted = acted
            self._control_dirty = True
            self._flush_control()
        return response

    # ------------------------------------------------------------------ listener
    def activity_started(self, activity: Activity) -> None:
        """Intermediate reply: the goal goes EXECUTING and a first feedback is sent."""
        link = self._link_of(activity)
        if link is None:
            return
        link.executing = True
        link.goal_handle.execute()
        self._send_feedback(activity, link)
        self._control_dirty = True

    def activity_changed(self, activity: Activity, previous: ActivityState) -> None:
        """State change or progress: publish the feedback."""
        link = self._link_of(activity)
        if link is not None and link.executing:
            self._send_feedback(activity, link)
        if activity.state != previous:
            self._control_dirty = True

    def activity_finished(self, activity: Activity) -> None:
        """Final reply: resolve the goal with the activity's report and outputs."""
        link = self._link_of(activity)
        self._control_dirty = True
        if link is None:
            return
        if not link.executing:
            link.executing = True
            link.goal_handle.execute()
        if not link.done.done():
            link.done.set_result(activity)

    def module_frozen(self, zombie: Activity) -> None:
        """Log the freeze; modules override to put their hardware in a safe state."""
        self.get_logger().error(
            f"{self.module} frozen: activity {zombie.name} turned ZOMBIE ({zombie.report}); "
            f"requests are refused until /{self.module}/abort"
        )

    def module_unfrozen(self) -> None:
        """Log the recovery."""
        self.get_logger().info(f"{self.module}: zombie activity aborted, serving again")

    def _send_feedback(self, activity: Activity, link: _GoalLink) -> None:
        feedback = activity.feedback
        feedback.activity = activity_to_msg(activity)
        if link.goal_handle.is_active:
            link.goal_handle.publish_feedback(feedback)

    # ------------------------------------------------------------------ tasks
    def _run_task(self, name: str) -> None:
        with self._lock:
            wake = self.now_seconds()
            began = time.perf_counter()
            self.core.tick(name, wake)
            self._timings[name].record(wake, time.perf_counter() - began)
            self._flush_control()

    def task_timing(self, name: str) -> TaskTiming:
        """Timing figures of task ``name``."""
        return self._timings[name]

    # ------------------------------------------------------------------ control poster
    def control_poster(self) -> ControlPoster:
        """The control poster as it stands now."""
        msg = ControlPoster()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.module = self.module
        msg.module_state = ControlPoster.ZOMBIE if self.core.frozen else ControlPoster.RUNNING
        msg.last_report = report_to_msg(self.core.last_report)
        msg.tasks = [
            task_to_msg(timing, len(self.core.task_activities(name)))
            for name, timing in self._timings.items()
        ]
        msg.activities = [
            activity_to_msg(act)
            for act in sorted(self.core.activities.values(), key=lambda a: a.id)
        ]
        msg.requests_received = self.core.requests_received
        msg.requests_rejected = self.core.requests_rejected
        return msg

    def _publish_control(self) -> None:
        with self._lock:
            self._control_writer.write(self.control_poster())
            self._control_dirty = False

    def _flush_control(self) -> None:
        if self._control_dirty:
            self._publish_control()

    # ------------------------------------------------------------------ shutdown
    def destroy_node(self) -> None:
        """End every activity with ``SHUTDOWN`` and destroy the ROS entities."""
        with self._lock:
            self.core.shutdown(self.now_seconds())
        for server in self._servers:
            server.destroy()
        self._servers.clear()
        super().destroy_node()
