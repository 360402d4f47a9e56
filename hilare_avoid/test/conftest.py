"""Shared fixtures of the Avoid core tests (pure numpy: no ROS context is created)."""

import pytest

from hilare.models.robot import RobotProfile, load_profile
from hilare_avoid.params import AvoidParams


@pytest.fixture(scope="session")
def profile() -> RobotProfile:
    """The shipped Hilare2 profile (0.90 × 0.75 m, v_max 0.4 m/s, a_max 0.3 m/s²...)."""
    return load_profile("hilare2")


@pytest.fixture()
def params() -> AvoidParams:
    """The §8 defaults."""
    return AvoidParams()
