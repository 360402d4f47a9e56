"""Typed module configuration: one dataclass per module, each field a ROS parameter.

Fields are declared with :func:`param`, which records the description, the range and whether
the value may change at run time; the node layer declares the parameters with matching
descriptors, loads ``config/<module>.yaml`` and runs every change (from ``ros2 param set`` or a
control request) through :func:`check_value` and the module's own cross-field check.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional, get_type_hints

SUPPORTED_TYPES = (bool, int, float, str)


def param(
    default: Any,
    description: str,
    *,
    min: Optional[float] = None,
    max: Optional[float] = None,
    read_only: bool = False,
    choices: Optional[Sequence[str]] = None,
) -> Any:
    """A configuration field: default value, description with units, optional range."""
    meta = {
        "description": description,
        "min": min,
        "max": max,
        "read_only": read_only,
        "choices": tuple(choices) if choices is not None else None,
    }
    return dataclasses.field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """Everything the node layer needs to declare and check one parameter."""

    name: str
    type: type
    default: Any
    description: str
    min: Optional[float]
    max: Optional[float]
    read_only: bool
    choices: Optional[tuple[str, ...]]


@dataclass
class ModuleConfig:
    """Parameters every module has; module configs subclass it."""

    control_poster_period: float = param(
        1.0, "period of the unsolicited control poster publication [s]", min=0.05, max=60.0
    )
    result_timeout: float = param(
        30.0,
        "how long a finished activity's final reply stays available to clients [s]; rclpy "
        "keeps 900 s by default, which slows every action round trip as goals accumulate",
        min=1.0, max=3600.0, read_only=True,
    )


def param_infos(config_type: type) -> list[ParamInfo]:
    """The :class:`ParamInfo` of every field of a config dataclass."""
    hints = get_type_hints(config_type)
    infos = []
    for fld in dataclasses.fields(config_type):
        kind = hints[fld.name]
        if kind not in SUPPORTED_TYPES:
            raise TypeError(f"{config_type.__name__}.{fld.name}: unsupported type {kind!r}")
        meta = fld.metadata
        infos.append(
            ParamInfo(
                name=fld.name,
                type=kind,
                default=fld.default,
                description=meta.get("description", ""),
                min=meta.get("min"),
                max=meta.get("max"),
                read_only=bool(meta.get("read_only", False)),
                choices=meta.get("choices"),
            )
        )
    return infos


def check_value(info: ParamInfo, value: Any) -> Optional[str]:
    """None when ``value`` suits ``info``, else a message saying what is wrong."""
    if info.type is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if info.type is bool:
        ok_type = isinstance(value, bool)
    elif info.type is int:
        ok_type = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok_type = isinstance(value, info.type)
    if not ok_type:
        return f"{info.name} must be {info.type.__name__}, got {type(value).__name__} {value!r}"
    if info.type is float and not math.isfinite(value):
        return f"{info.name} must be finite, got {value!r}"
    if info.min is not None and value < info.min:
        return f"{info.name} must be >= {info.min}, got {value!r}"
    if info.max is not None and value > info.max:
        return f"{info.name} must be <= {info.max}, got {value!r}"
    if info.choices is not None and value not in info.choices:
        return f"{info.name} must be one of {', '.join(info.choices)}, got {value!r}"
    return None


def coerce(info: ParamInfo, value: Any) -> Any:
    """``value`` as the field's type (an int given for a float field becomes a float)."""
    if info.type is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value
