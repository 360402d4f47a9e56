"""Shared scenario helpers of the SBC tests (imported by the test modules by name)."""

from collections.abc import Sequence
from typing import Any

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.harness import HarnessConfig, HarnessResult, run_plan, world_of
from hilare_sbc.tunables import Tunables


def run(profile: RobotProfile, obstacles: Sequence[dict[str, Any]], requests: Sequence[Any],
        start: Pose2D, tunables: Tunables | None = None, **config: Any) -> HarnessResult:
    """One closed-loop run of ``requests`` in a world of ``obstacles``."""
    return run_plan(world_of(obstacles), profile, requests, start, HarnessConfig(**config),
                    tunables)


def segment(x1: float, y1: float, x2: float, y2: float, **flags: Any) -> dict[str, Any]:
    """A thin wall."""
    return {"type": "segment", "points": [[x1, y1], [x2, y2]], **flags}


def box(cx: float, cy: float, sx: float, sy: float) -> dict[str, Any]:
    """A solid box."""
    return {"type": "box", "center": [cx, cy], "size": [sx, sy]}
