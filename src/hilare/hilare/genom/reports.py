"""Reports (GenoM "bilans"): numbered, named outcomes of requests and activities.

A code is 32 bits: the high 16 bits number the module (0 for the reports every module shares),
the low 16 bits number the report within the module, as GenoM's ``S_<module>_<REPORT>``
(digest ``seed-architecture.md`` §1.10). A module declares its own reports as class
attributes of a :class:`ReportCatalog` subclass made with :func:`numbered`; they become named
:class:`Report` constants::

    class CounterReports(ReportCatalog, module_number=1):
        FAULT = numbered(1)     # Report((1 << 16) | 1, "FAULT")
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any, ClassVar

MODULE_SHIFT = 16
MAX_REPORT_NUMBER = (1 << MODULE_SHIFT) - 1


@dataclass(frozen=True)
class Report:
    """One report: ``code`` 0 means success; ``message`` says what happened, for a person."""

    code: int
    name: str
    message: str = ""

    @property
    def ok(self) -> bool:
        """True for the success report."""
        return self.code == 0

    def with_message(self, message: str) -> Report:
        """Return the same report carrying ``message``."""
        return replace(self, message=message)

    def __str__(self) -> str:
        return f"{self.name}: {self.message}" if self.message else self.name


class ReportCatalog:
    """Named report constants of one module; subclasses add their own numbered reports.

    The reports below are shared by every module (module number 0).
    """

    module_number: ClassVar[int] = 0

    OK: ClassVar[Report] = Report(0, "OK")
    INVALID_PARAMETER: ClassVar[Report] = Report(1, "INVALID_PARAMETER")
    INTERRUPTED: ClassVar[Report] = Report(2, "INTERRUPTED")
    WAIT_ABORT_ZOMBIE_ACTIVITY: ClassVar[Report] = Report(3, "WAIT_ABORT_ZOMBIE_ACTIVITY")
    TOO_MANY_ACTIVITIES: ClassVar[Report] = Report(4, "TOO_MANY_ACTIVITIES")
    STALE_POSTER: ClassVar[Report] = Report(5, "STALE_POSTER")
    POSTER_NOT_FOUND: ClassVar[Report] = Report(6, "POSTER_NOT_FOUND")
    CODEL_EXCEPTION: ClassVar[Report] = Report(7, "CODEL_EXCEPTION")
    INVALID_TRANSITION: ClassVar[Report] = Report(8, "INVALID_TRANSITION")
    UNKNOWN_ACTIVITY: ClassVar[Report] = Report(9, "UNKNOWN_ACTIVITY")
    ZOMBIE: ClassVar[Report] = Report(10, "ZOMBIE")
    SHUTDOWN: ClassVar[Report] = Report(11, "SHUTDOWN")
    TIMEOUT: ClassVar[Report] = Report(12, "TIMEOUT")
    MODULE_LOST: ClassVar[Report] = Report(13, "MODULE_LOST")
    """Client side: the module serving a request lost its liveliness (its process died)."""

    def __init_subclass__(cls, module_number: int = 0, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if not 0 < module_number <= MAX_REPORT_NUMBER:
            raise ValueError(f"{cls.__name__}: module_number must be in 1..{MAX_REPORT_NUMBER}")
        cls.module_number = module_number
        for attr, value in list(vars(cls).items()):
            if isinstance(value, Report) and value.name == _UNNAMED:
                if not 0 < value.code <= MAX_REPORT_NUMBER:
                    raise ValueError(f"{cls.__name__}.{attr}: report number out of range")
                setattr(cls, attr, Report((module_number << MODULE_SHIFT) | value.code, attr))
        codes = [report.code for report in cls.all()]
        if len(codes) != len(set(codes)):
            raise ValueError(f"{cls.__name__}: two reports share a code")

    @classmethod
    def all(cls) -> Iterator[Report]:
        """Every report of the catalog, shared ones included."""
        seen: set[str] = set()
        for klass in cls.__mro__:
            for attr, value in vars(klass).items():
                if isinstance(value, Report) and attr not in seen:
                    seen.add(attr)
                    yield getattr(cls, attr)

    @classmethod
    def by_code(cls, code: int) -> Report | None:
        """The report with this code, or None."""
        return next((report for report in cls.all() if report.code == code), None)

    @classmethod
    def by_name(cls, name: str) -> Report | None:
        """The report with this name, or None."""
        value = getattr(cls, name, None)
        return value if isinstance(value, Report) else None


_UNNAMED = "\0unnamed"


def numbered(number: int) -> Report:
    """Declare report ``number`` (1..65535) of a module inside its :class:`ReportCatalog`."""
    return Report(number, _UNNAMED)


def invalid(message: str) -> Report:
    """Shorthand for ``INVALID_PARAMETER`` with a message saying what is wrong."""
    return ReportCatalog.INVALID_PARAMETER.with_message(message)
