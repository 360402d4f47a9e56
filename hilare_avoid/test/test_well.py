"""Potential-well detection: relative test (eq. 1.23) and absolute test (eq. 1.22)."""

import math

import pytest

from hilare.models.geometry import Pose2D
from hilare_avoid.well import PotentialWellDetector

DT = 0.05


def run(detector: PotentialWellDetector, speeds: list[float], suppress: bool = False) -> list[bool]:
    out = []
    for i, v in enumerate(speeds):
        out.append(detector.update((i + 1) * DT, v, DT, suppress=suppress))
    return out


def test_relative_test_fires_on_an_oscillation_after_the_first_window() -> None:
    detector = PotentialWellDetector(window=5.0, s_min=0.10)
    speeds = [0.2 * math.sin(2.0 * math.pi * i * DT) for i in range(300)]   # ±, integrates ~0
    fired = run(detector, speeds)
    first = fired.index(True)
    assert (first + 1) * DT == pytest.approx(5.0, abs=DT)      # suppressed during the first T
    assert not any(fired[:first])


def test_relative_test_stays_quiet_while_the_robot_moves() -> None:
    detector = PotentialWellDetector(window=5.0, s_min=0.10)
    assert not any(run(detector, [0.05] * 400))          # 0.25 m per window > S_min
    reverse = PotentialWellDetector(window=5.0, s_min=0.10)
    assert not any(run(reverse, [-0.05] * 400))          # backing up steadily is motion too
    assert reverse.displacement == pytest.approx(-0.25, abs=1e-9)


def test_relative_test_fires_when_creeping_below_s_min() -> None:
    detector = PotentialWellDetector(window=5.0, s_min=0.10)
    fired = run(detector, [0.3] * 100 + [0.01] * 200)
    assert fired.index(True) > 100
    assert detector.displacement < 0.10


def test_suppression_hides_the_signal_and_reset_restarts_the_window() -> None:
    detector = PotentialWellDetector(window=1.0, s_min=0.10)
    assert not any(run(detector, [0.0] * 100, suppress=True))
    detector.reset()
    fired = run(detector, [0.0] * 40)
    assert fired.index(True) == 19          # one full window after the reset


def test_absolute_test_fires_when_the_pose_stays_in_the_circle_and_cone(profile) -> None:
    detector = PotentialWellDetector(test="absolute", cycles=20, limits=profile.limits)
    fired = [detector.update((i + 1) * DT, 0.0, DT, Pose2D(1.0 + 0.001 * (i % 2), 0.0, 0.01))
             for i in range(30)]
    assert fired.index(True) == 19
    moving = PotentialWellDetector(test="absolute", cycles=20, limits=profile.limits)
    assert not any(moving.update((i + 1) * DT, 0.3, DT, Pose2D(0.015 * i, 0.0, 0.0))
                   for i in range(60))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"window": 0.0}, "window"),
        ({"s_min": -1.0}, "s_min"),
        ({"test": "psychic"}, "test must be"),
        ({"cycles": 1}, "cycles"),
        ({"test": "absolute"}, "needs the robot's limits"),
    ],
)
def test_bad_settings_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PotentialWellDetector(**kwargs)
