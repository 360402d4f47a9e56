"""Reports, configuration fields and task timing, without ROS."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from hilare.genom.config import ModuleConfig, check_value, param, param_infos
from hilare.genom.reports import MODULE_SHIFT, ReportCatalog, numbered
from hilare.genom.timing import TaskTiming


class LocoLike(ReportCatalog, module_number=7):
    STALE_REFERENCE = numbered(1)
    BLOCKED = numbered(2)


def test_module_reports_carry_the_module_number_and_keep_the_shared_ones() -> None:
    assert LocoLike.BLOCKED.code == (7 << MODULE_SHIFT) | 2
    assert LocoLike.BLOCKED.name == "BLOCKED"
    assert LocoLike.INVALID_PARAMETER.code == 1
    assert LocoLike.by_code((7 << MODULE_SHIFT) | 1) == LocoLike.STALE_REFERENCE
    assert LocoLike.by_name("OK") == ReportCatalog.OK
    assert LocoLike.by_name("NOPE") is None
    names = {r.name for r in LocoLike.all()}
    assert {"OK", "INTERRUPTED", "STALE_POSTER", "BLOCKED"} <= names
    assert str(LocoLike.BLOCKED.with_message("wall")) == "BLOCKED: wall"


def test_bad_catalogs_are_refused() -> None:
    with pytest.raises(ValueError):
        class NoNumber(ReportCatalog):
            X = numbered(1)
    with pytest.raises(ValueError):
        class TooBig(ReportCatalog, module_number=3):
            X = numbered(1 << 16)


@dataclass
class SampleConfig(ModuleConfig):
    gain: float = param(1.0, "gain [-]", min=0.0, max=10.0)
    count: int = param(3, "count", min=1)
    mode: str = param("rotational", "mode", choices=("classical", "rotational"))
    enabled: bool = param(True, "on/off")


def test_param_infos_and_value_checks() -> None:
    infos = {info.name: info for info in param_infos(SampleConfig)}
    assert set(infos) == {"control_poster_period", "result_timeout", "gain", "count", "mode",
                          "enabled"}
    gain = infos["gain"]
    assert (gain.type, gain.min, gain.max) == (float, 0.0, 10.0)
    assert check_value(gain, 2) is None  # an int is accepted for a float
    assert "<= 10.0" in (check_value(gain, 11.0) or "")
    assert "finite" in (check_value(gain, float("nan")) or "")
    assert "must be float" in (check_value(gain, "x") or "")
    assert "must be int" in (check_value(infos["count"], 2.5) or "")
    assert "must be int" in (check_value(infos["count"], True) or "")
    assert ">= 1" in (check_value(infos["count"], 0) or "")
    assert "one of" in (check_value(infos["mode"], "magic") or "")
    assert check_value(infos["enabled"], False) is None


def test_task_timing_counts_overruns_and_missed_periods() -> None:
    timing = TaskTiming("main", 0.05)
    timing.record(0.00, 0.001)
    timing.record(0.05, 0.060)  # overrun
    timing.record(0.20, 0.002)  # 0.15 s gap: two periods missed
    assert timing.steps == 3 and timing.overruns == 1 and timing.missed_periods == 2
    assert timing.max_duration == 0.060
    assert timing.mean_duration == pytest.approx(0.021)
    timing.record(0.10, 0.001)  # the clock went back: no bogus count
    timing.record(0.15, 0.001)
    assert timing.missed_periods == 2
