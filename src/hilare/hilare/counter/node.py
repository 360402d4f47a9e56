"""The ``counter`` node: the demonstration module of the framework."""

from __future__ import annotations

from typing import Any

from hilare.counter.codels import CounterCodels, CounterConfig, CounterData, CounterReports
from hilare.genom.module import GenomModule
from hilare.genom.poster import PosterReader
from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.runtime import run_node
from hilare_msgs.action import CounterCountTo, CounterFollow, CounterInjectFault, CounterWait
from hilare_msgs.msg import CounterState
from hilare_msgs.srv import CounterReset, CounterSetStep

MODULE = "counter"


class CounterModule(GenomModule[CounterConfig]):
    """Counts, waits, follows another counter's poster and injects faults."""

    reports = CounterReports
    config_type = CounterConfig

    def __init__(self, module: str = MODULE, **node_kwargs: Any) -> None:
        super().__init__(module, **node_kwargs)
        self.data = CounterData(step=self.config.step)
        self.codels = CounterCodels(
            self.data,
            config=lambda: self.config,
            track=lambda topic: self.add_reader(topic, CounterState),
            untrack=lambda reader: reader.destroy() if isinstance(reader, PosterReader) else None,
        )
        self.state_poster = self.add_poster("state", CounterState)
        self.add_task("count", self.config.period, permanent=self._permanent)
        self.add_control_request("set_step", CounterSetStep, self._set_step)
        self.add_control_request("reset", CounterReset, self._reset)
        codels = self.codels
        self.add_execution_request(
            "count_to", CounterCountTo, "count", codels.count_to_main,
            start=codels.count_to_start,
            incompatible={"count_to", "follow"},
            validate=codels.validate_count_to,
            description="count toward a target, one step per period",
        )
        self.add_execution_request(
            "wait", CounterWait, "count", codels.wait_main,
            max_activities=self.config.max_waits,
            validate=codels.validate_wait,
            description="end after a duration; several may run at once",
        )
        self.add_execution_request(
            "follow", CounterFollow, "count", codels.follow_main,
            start=codels.follow_start,
            end=codels.follow_release,
            inter=codels.follow_release,
            incompatible={"count_to", "follow"},
            validate=codels.validate_follow,
            description="copy the value of the CounterState poster named in the request",
        )
        self.add_execution_request(
            "inject_fault", CounterInjectFault, "count", codels.fault_main,
            validate=codels.validate_fault,
            max_activities=4,
            description="fail on purpose: report, exception (FAIL then ZOMBIE), or ZOMBIE",
        )

    def _permanent(self, now: float) -> None:
        self.codels.permanent(now)
        self.state_poster.write(CounterState(value=self.data.value, step=self.data.step))

    def _set_step(
        self, request: CounterSetStep.Request, response: CounterSetStep.Response
    ) -> Report:
        response.previous_step = self.data.step
        return self.update_config(step=int(request.step))

    def _reset(self, request: CounterReset.Request, response: CounterReset.Response) -> Report:
        writers = [a.name for a in self.core.alive() if a.request.name in ("count_to", "follow")]
        if writers:
            return CounterReports.BUSY.with_message(f"value written by {', '.join(writers)}")
        self.data.value = int(request.value)
        return ReportCatalog.OK

    def check_config(self, config: CounterConfig) -> str | None:
        """The step must not be zero."""
        return "step must be non-zero" if config.step == 0 else None

    def on_config_changed(self, old: CounterConfig, new: CounterConfig) -> None:
        """Apply the new step."""
        self.data.step = new.step


def main(args: list[str] | None = None) -> int:
    """``ros2 run hilare counter``."""
    return run_node(CounterModule, args)
