"""GenoM on ROS 2: modules, activities, codels, posters, reports.

The pure part (no rclpy): :mod:`states`, :mod:`reports`, :mod:`activity`, :mod:`core`,
:mod:`timing`, :mod:`config`. The ROS part: :mod:`poster`, :mod:`module`, :mod:`client`,
:mod:`runtime`, :mod:`conversions`.
"""

from hilare.genom.activity import ALL_REQUESTS, Activity, ExecRequest
from hilare.genom.config import ModuleConfig, param
from hilare.genom.core import ABORT_ALL, ModuleCore, TaskSpec
from hilare.genom.reports import Report, ReportCatalog, invalid
from hilare.genom.states import ActivityState

__all__ = [
    "ABORT_ALL",
    "ALL_REQUESTS",
    "Activity",
    "ActivityState",
    "ExecRequest",
    "ModuleConfig",
    "ModuleCore",
    "Report",
    "ReportCatalog",
    "TaskSpec",
    "invalid",
    "param",
]
