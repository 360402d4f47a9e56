"""The damped displacement law (5.4) and the Annex C.2 stability bounds (digest TC.2)."""

import numpy as np
import pytest

from hilare_band.dynamics import damped_step, saturate_norm, step_bounds


def _simulate(
    dt: float, steps: int, stiffness: float = 0.0, force: float = 0.0, mass: float = 1.0,
    damping: float = 2.0, x0: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    x = np.array([[x0]])
    v = np.zeros((1, 1))
    xs, vs = [x0], [0.0]
    for _ in range(steps):
        x, v = damped_step(x, v, force - stiffness * x, dt, mass, damping)
        xs.append(float(x[0, 0]))
        vs.append(float(v[0, 0]))
    return np.array(xs), np.array(vs)


def test_terminal_speed_and_time_constant_under_a_constant_force() -> None:
    # TC.2: F = 1, m = 1, k_v = 2: speed → F/k_v = 0.5, 63 % reached at t = m/k_v = 0.5 s
    dt = 0.001
    _, v = _simulate(dt, 10000, force=1.0, x0=0.0)
    assert v[-1] == pytest.approx(0.5, rel=1e-7)
    at_tau = v[round(0.5 / dt)]
    assert at_tau == pytest.approx(0.5 * (1 - np.exp(-1.0)), rel=5e-3)
    assert np.all(np.diff(v) >= 0)


def test_bounds_separate_monotone_oscillating_and_divergent_steps() -> None:
    bounds = step_bounds(mass=1.0, damping=2.0)
    assert bounds.time_constant == pytest.approx(0.5)
    assert bounds.stable == pytest.approx(1.0)
    # a released particle with velocity: below the time constant its speed never changes sign
    def speeds(dt: float) -> np.ndarray:
        v = np.ones((1, 1))
        x = np.zeros((1, 1))
        out = []
        for _ in range(40):
            x, v = damped_step(x, v, np.zeros((1, 1)), dt, 1.0, 2.0)
            out.append(float(v[0, 0]))
        return np.array(out)
    assert np.all(speeds(0.9 * bounds.time_constant) > 0)
    oscillating = speeds(1.5 * bounds.time_constant)
    assert np.any(oscillating < 0) and abs(oscillating[-1]) < 1e-3
    assert abs(speeds(1.1 * bounds.stable)[-1]) > 10


def test_stiffness_bound_with_critical_damping() -> None:
    # k_v² >= 4kμ (over-damped): below the bound, no overshoot of the equilibrium
    k = 0.5
    bounds = step_bounds(1.0, 2.0, k)
    assert 0 < bounds.non_oscillating <= bounds.time_constant
    xs, _ = _simulate(0.95 * bounds.non_oscillating, 400, stiffness=k)
    assert np.all(xs >= -1e-12) and xs[-1] < 1e-3
    xs, _ = _simulate(0.97 * bounds.stable, 400, stiffness=k)
    assert np.any(xs < 0.0)  # just below the stability limit: it overshoots
    # under-damped: no period is free of oscillation
    assert step_bounds(1.0, 2.0, 10.0).non_oscillating == 0.0
    xs, _ = _simulate(0.05, 400, stiffness=10.0)
    assert np.any(xs < 0.0)
    assert step_bounds(1.0, 2.0, 10.0).stable == pytest.approx(0.4)
    assert abs(_simulate(0.41, 400, stiffness=10.0)[0][-1]) > 1.0


def test_force_is_bounded_and_bad_values_refused() -> None:
    f = saturate_norm(np.array([[3.0, 4.0], [0.3, 0.4]]), 1.0)
    assert np.linalg.norm(f, axis=1) == pytest.approx([1.0, 0.5])
    with pytest.raises(ValueError, match="dt"):
        damped_step(np.zeros(2), np.zeros(2), np.zeros(2), 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="mass"):
        step_bounds(0.0, 1.0)
    with pytest.raises(ValueError, match="stiffness"):
        step_bounds(1.0, 1.0, -1.0)
