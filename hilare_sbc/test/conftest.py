"""Shared set-up of the SBC tests: the digest §5 disc robot."""

import pytest

from hilare.models.robot import RobotProfile
from hilare_sbc.harness import circular_profile


@pytest.fixture(scope="session")
def disc() -> RobotProfile:
    """Radius 0.3 m, 0.4 m/s, 0.6 rad/s, 0.3 m/s², 0.8 rad/s², l_c 0.3 m (digest §5)."""
    return circular_profile()
