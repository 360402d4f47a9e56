"""Client side of modules: execution and control requests, poster reads.

Every call returns at once with rclpy futures, so the same API serves scripts, tests and
other modules' callbacks without blocking an executor (GenoM's non-blocking
``csClientRqstSend``/``ReplyRcv``). Scripts and tests wait with :func:`spin_until`.

A request made before DDS has matched the client with its server is held, not sent: a
service request or an action's goal, cancel or result request written before the match is
lost silently, and its future never completes (across processes, discovery takes tens of
milliseconds to seconds). Held requests go out when the server is matched, polled on a steady
clock; after ``server_timeout_sec`` they end with a TIMEOUT report (actions) or a
:class:`ServerUnavailableError` error (services).

An execution request whose module dies while it runs would never get its final reply (a
killed process sends none). The client watches the liveliness of the module's ``~/control``
poster, whose writer DDS keeps asserting while the process lives: when it lapses for
``liveliness_lease_sec``, every request in flight ends with a ``MODULE_LOST`` report, and its
cancel is sent in case the module is only stalled, so that it does not carry on unwatched.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Optional

from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from rclpy.client import Client
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import QoSLivelinessChangedInfo, SubscriptionEventCallbacks
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.task import Future

from hilare.genom.conversions import report_from_msg
from hilare.genom.poster import CONTROL_LEASE_SEC, CONTROL_POSTER_QOS, PosterReader
from hilare.genom.reports import Report, ReportCatalog
from hilare_msgs.msg import Activity as ActivityMsg
from hilare_msgs.msg import ControlPoster
from hilare_msgs.srv import Abort

SERVER_POLL_SEC = 0.02
SERVER_TIMEOUT_SEC = 10.0
GUID_PREFIX_BYTES = 12
"""An endpoint's gid begins with the GUID prefix of its DDS participant (one per context)."""
LIVELINESS_LEASE_SEC = 2.0
"""[s] silence of a module's process after which its requests in flight end MODULE_LOST:
four of the control poster's 0.5 s leases, so that a process stalled by a loaded machine
is not taken for dead."""


class ServerUnavailableError(RuntimeError):
    """No server matched a held control request within the client's timeout."""


@dataclass
class _HeldRequest:
    is_ready: Callable[[], bool]
    dispatch: Callable[[], None]
    give_up: Callable[[str], None]
    what: str
    deadline: float


@dataclass
class FinalReply:
    """The final reply of an execution request."""

    status: int
    result: Any
    report: Report

    @property
    def ok(self) -> bool:
        """True when the activity ended with the OK report."""
        return self.status == GoalStatus.STATUS_SUCCEEDED and self.report.ok


class ExecHandle:
    """One execution request in flight.

    Attributes:
        intermediate: resolves with the ``hilare_msgs/Activity`` of the first feedback, sent
            when the activity starts (after incompatible activities ended); with None when the
            request ended without starting (refused, or interrupted while waiting).
        final: resolves with a :class:`FinalReply`.
        feedback: every feedback message received, oldest first.
    """

    def __init__(self, request: str, on_feedback: Optional[Callable[[Any], None]] = None) -> None:
        self.request = request
        self.intermediate: Future = Future()
        self.final: Future = Future()
        self.feedback: list[Any] = []
        self.goal_handle: Any = None
        self._on_feedback = on_feedback

    @property
    def activity_id(self) -> Optional[int]:
        """The activity id, known from the first feedback on."""
        return self.feedback[0].activity.id if self.feedback else None

    def _feedback(self, message: Any) -> None:
        feedback = message.feedback
        self.feedback.append(feedback)
        activity: ActivityMsg = feedback.activity
        if not self.intermediate.done() and activity.state.state != activity.state.INIT:
            self.intermediate.set_result(activity)
        if self._on_feedback is not None:
            self._on_feedback(feedback)

    def _finish(self, reply: FinalReply) -> None:
        if not self.intermediate.done():
            self.intermediate.set_result(None)
        if not self.final.done():
            self.final.set_result(reply)

    def cancel(self) -> Future:
        """Ask the module to interrupt the activity (action cancel)."""
        if self.goal_handle is None:
            raise RuntimeError(f"{self.request}: the goal was not accepted yet")
        return self.goal_handle.cancel_goal_async()


class ModuleClient:
    """Requests to one module ``name``, from any node."""

    def __init__(self, node: Node, module: str,
                 server_timeout_sec: float = SERVER_TIMEOUT_SEC,
                 liveliness_lease_sec: float = LIVELINESS_LEASE_SEC) -> None:
        self.node = node
        self.module = module
        self.server_timeout_sec = server_timeout_sec
        if not liveliness_lease_sec >= 2.0 * CONTROL_LEASE_SEC:
            # at the writer's own lease, a live module was taken for lost within a second
            raise ValueError(f"liveliness_lease_sec must be >= {2.0 * CONTROL_LEASE_SEC:g} s "
                             f"(twice the control poster's lease), got {liveliness_lease_sec}")
        self.liveliness_lease_sec = liveliness_lease_sec
        self._in_flight: list[ExecHandle] = []
        self._liveliness: Any = None  # subscription to ~/control, made by the first send
        self.lost_total = 0  # requests ended MODULE_LOST (diagnostics)
        self._actions: dict[str, ActionClient] = {}
        self._services: dict[str, Client] = {}
        self._held: list[_HeldRequest] = []
        self._poll: Any = None  # steady timer, alive while requests are held
        self.held_total = 0  # requests that had to wait for their server (diagnostics)

    def _when_ready(self, what: str, is_ready: Callable[[], bool],
                    dispatch: Callable[[], None], give_up: Callable[[str], None]) -> None:
        """Run ``dispatch`` now if the server is matched, else once it is (or ``give_up``).
        Behind held requests it waits its turn: a module's requests go out in order."""
        if not self._held and is_ready():
            dispatch()
            return
        self.held_total += 1
        self._held.append(_HeldRequest(is_ready, dispatch, give_up, what,
                                       time.monotonic() + self.server_timeout_sec))
        if self._poll is None:
            # steady time: a held request must not wait for a paused or stepped /clock
            self._poll = self.node.create_timer(SERVER_POLL_SEC, self._release_held,
                                                clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _release_held(self) -> None:
        now = time.monotonic()
        held, self._held = self._held, []
        for request in held:
            if request.is_ready():
                request.dispatch()
            elif now >= request.deadline:
                request.give_up(f"no server for {request.what} matched within "
                                f"{self.server_timeout_sec:g} s")
            else:
                self._held.append(request)
        if not self._held and self._poll is not None:
            self._poll.cancel()
            self.node.destroy_timer(self._poll)
            self._poll = None

    def _name(self, entity: str) -> str:
        return f"/{self.module}/{entity}"

    def _watch_liveliness(self) -> None:
        if self._liveliness is not None:
            return
        qos = copy.copy(CONTROL_POSTER_QOS)
        qos.liveliness_lease_duration = Duration(seconds=self.liveliness_lease_sec)
        self._liveliness = self.node.create_subscription(
            ControlPoster, self._name("control"), lambda _msg: None, qos,
            event_callbacks=SubscriptionEventCallbacks(liveliness=self._on_liveliness))

    def _module_is_local(self) -> bool:
        """True when the module's control writer is in this client's DDS participant: Fast
        DDS does not assert automatic liveliness to readers of the same participant, which
        saw such a module as lost whenever it wrote nothing for a lease (and it cannot die
        without this process)."""
        topic = self._name("control")
        ours = [bytes(info.endpoint_gid[:GUID_PREFIX_BYTES])
                for info in self.node.get_subscriptions_info_by_topic(topic)
                if info.node_name == self.node.get_name()
                and info.node_namespace == self.node.get_namespace()]
        return any(bytes(info.endpoint_gid[:GUID_PREFIX_BYTES]) in ours
                   for info in self.node.get_publishers_info_by_topic(topic))

    def _on_liveliness(self, info: QoSLivelinessChangedInfo) -> None:
        self._in_flight = [h for h in self._in_flight if not h.final.done()]
        if info.alive_count > 0 or info.not_alive_count_change <= 0 or self._module_is_local():
            return
        why = (f"/{self.module} gave no sign of life for {self.liveliness_lease_sec:g} s "
               "(its process is gone or stalled)")
        for handle in self._in_flight:
            if handle.goal_handle is not None:  # a stalled module must not carry on unwatched
                handle.goal_handle.cancel_goal_async()
            handle._finish(FinalReply(GoalStatus.STATUS_ABORTED, None,
                                      ReportCatalog.MODULE_LOST.with_message(why)))
            self.lost_total += 1
        self._in_flight = []

    def action_client(self, request: str, action_type: type) -> ActionClient:
        """The (cached) action client of an execution request."""
        client = self._actions.get(request)
        if client is None:
            client = ActionClient(self.node, action_type, self._name(request))
            self._actions[request] = client
        return client

    def service_client(self, request: str, srv_type: type) -> Client:
        """The (cached) service client of a control request."""
        client = self._services.get(request)
        if client is None:
            client = self.node.create_client(srv_type, self._name(request))
            self._services[request] = client
        return client

    def send(
        self,
        request: str,
        action_type: Any,
        goal: Any = None,
        on_feedback: Optional[Callable[[Any], None]] = None,
        **fields: Any,
    ) -> ExecHandle:
        """Send an execution request; ``goal`` or keyword fields of the goal message."""
        if goal is None:
            goal = action_type.Goal(**fields)
        handle = ExecHandle(request, on_feedback)
        client = self.action_client(request, action_type)
        self._watch_liveliness()
        self._in_flight = [h for h in self._in_flight if not h.final.done()]
        self._in_flight.append(handle)

        def dispatch() -> None:
            client.send_goal_async(goal, feedback_callback=handle._feedback).add_done_callback(
                on_goal_response)

        def give_up(why: str) -> None:
            handle._finish(FinalReply(GoalStatus.STATUS_ABORTED, None,
                                      ReportCatalog.TIMEOUT.with_message(why)))

        def on_goal_response(future: Future) -> None:
            goal_handle = future.result()
            if goal_handle is None or not goal_handle.accepted:
                handle._finish(
                    FinalReply(
                        GoalStatus.STATUS_ABORTED,
                        None,
                        ReportCatalog.INVALID_PARAMETER.with_message("goal rejected"),
                    )
                )
                return
            handle.goal_handle = goal_handle
            goal_handle.get_result_async().add_done_callback(on_result)

        def on_result(future: Future) -> None:
            response = future.result()
            result = response.result
            handle._finish(FinalReply(response.status, result, report_from_msg(result.report)))

        self._when_ready(self._name(request), client.server_is_ready, dispatch, give_up)
        return handle

    def call(self, request: str, srv_type: Any, req: Any = None, **fields: Any) -> Future:
        """Call a control request; the future resolves with the response (``.report``)."""
        if req is None:
            req = srv_type.Request(**fields)
        client = self.service_client(request, srv_type)
        if not self._held and client.service_is_ready():
            return client.call_async(req)
        reply = Future()

        def dispatch() -> None:
            client.call_async(req).add_done_callback(lambda done: reply.set_result(done.result()))

        self._when_ready(self._name(request), client.service_is_ready, dispatch,
                         lambda why: reply.set_exception(ServerUnavailableError(why)))
        return reply

    def abort(self, activity_id: int = Abort.Request.ALL) -> Future:
        """Call ``/<module>/abort`` for one activity or all."""
        return self.call("abort", Abort, activity_id=activity_id)

    def reader(self, poster: str, msg_type: type) -> PosterReader[Any]:
        """Read the module's poster ``/<module>/<poster>``."""
        return PosterReader(self.node, self._name(poster), msg_type)

    def servers_ready(self) -> bool:
        """True when every client made so far sees its server (non-blocking)."""
        return all(a.server_is_ready() for a in self._actions.values()) and all(
            s.service_is_ready() for s in self._services.values())

    def wait_for_servers(self, timeout_sec: float = 10.0) -> bool:
        """Wait (outside callbacks) until every client made so far sees its server."""
        deadline = time.monotonic() + timeout_sec
        for action in self._actions.values():
            if not action.wait_for_server(timeout_sec=max(0.0, deadline - time.monotonic())):
                return False
        for service in self._services.values():
            if not service.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
                return False
        return True


def spin_until(
    executor: Executor,
    condition: Future | Callable[[], bool],
    timeout_sec: float,
    step_sec: float = 0.01,
) -> bool:
    """Spin ``executor`` until the future is done or the predicate holds, or the timeout
    passes (wall time). Returns whether the condition was met. For scripts and tests only:
    never call it from a callback."""
    def is_met() -> bool:
        return condition.done() if isinstance(condition, Future) else bool(condition())

    deadline = time.monotonic() + timeout_sec
    while not is_met():
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return is_met()
        executor.spin_once(timeout_sec=min(step_sec, remaining))
    return True
