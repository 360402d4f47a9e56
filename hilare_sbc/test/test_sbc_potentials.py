"""The primitive potentials and switching functions of the task potential (§3.2-3.6, §1.6)."""

import itertools
import math

import numpy as np
import pytest

from hilare_sbc import potentials as pot

D_CX, D_M, K_C, ETA = 0.3, 1.0, 0.5, 0.002


def test_contact_potential_is_continuous_convex_and_zero_only_at_contact() -> None:
    xs = np.linspace(0.05, 2.5, 2000)
    p = np.array([pot.contact_potential(x, D_CX, D_M, K_C, ETA) for x in xs])
    assert np.all(p >= 0.0)
    assert pot.contact_potential(D_CX, D_CX, D_M, K_C, ETA) == 0.0
    for joint in (D_CX, D_M):  # P and P' continuous where the branches meet
        left = pot.contact_potential(joint - 1e-7, D_CX, D_M, K_C, ETA)
        right = pot.contact_potential(joint + 1e-7, D_CX, D_M, K_C, ETA)
        assert left == pytest.approx(right, abs=1e-6)
        f_left = pot.contact_force(joint - 1e-7, D_CX, D_M, K_C, ETA)
        f_right = pot.contact_force(joint + 1e-7, D_CX, D_M, K_C, ETA)
        assert f_left == pytest.approx(f_right, abs=1e-5)
    second = np.diff(p, 2)
    assert np.all(second > -1e-9)  # convex (eq. 3.2)
    assert pot.contact_potential(0.0, D_CX, D_M, K_C, ETA) == math.inf


def test_contact_force_is_minus_the_gradient_and_saturates_beyond_d_m() -> None:
    h = 1e-6
    for x in (0.1, 0.25, 0.5, 0.9, 1.5, 3.0):
        numeric = -(pot.contact_potential(x + h, D_CX, D_M, K_C, ETA)
                    - pot.contact_potential(x - h, D_CX, D_M, K_C, ETA)) / (2 * h)
        assert pot.contact_force(x, D_CX, D_M, K_C, ETA) == pytest.approx(numeric, rel=1e-4)
    saturated = -K_C * (D_M - D_CX)
    assert pot.contact_force(5.0, D_CX, D_M, K_C, ETA) == pytest.approx(saturated)
    assert pot.contact_force(math.inf, D_CX, D_M, K_C, ETA) == pytest.approx(saturated)
    assert pot.contact_force(0.2, D_CX, D_M, K_C, ETA) > 0.0  # closer than d_cx: pushes away


def test_contact_rejects_an_inconsistent_contact_distance() -> None:
    with pytest.raises(ValueError, match="d_cx < d_m"):
        pot.contact_force(0.5, 1.2, 1.0, K_C, ETA)


def test_distance_budget_falls_from_one_to_zero_when_the_budget_is_used() -> None:
    assert pot.distance_budget(2.0, 0.0, 10.0) == pytest.approx(1.0, abs=1e-8)
    assert pot.distance_budget(2.0, 2.0, 10.0) == 0.0
    assert pot.distance_budget(2.0, 3.0, 10.0) == 0.0
    values = [pot.distance_budget(2.0, s, 10.0) for s in np.linspace(0, 2.0, 50)]
    assert all(a >= b for a, b in itertools.pairwise(values))
    # fig. 3.3: a larger λ keeps the function near 1 until closer to the budget
    assert pot.distance_budget(2.0, 1.8, 10.0) > pot.distance_budget(2.0, 1.8, 1.0)


def test_rotation_switch_is_one_once_the_forced_rotation_is_done() -> None:
    assert pot.rotation_switch(0.0, 10.0) == 1.0
    assert pot.rotation_switch(0.6, 10.0) < 0.01
    assert pot.rotation_switch(-0.6, 10.0) == pot.rotation_switch(0.6, 10.0)


def test_approach_and_turn_switches_are_continuous_and_monotonic() -> None:
    assert pot.approach_switch(0.0, 10.0) == 1.0
    assert pot.approach_switch(-0.5, 10.0) == 1.0
    assert pot.approach_switch(1e-9, 10.0) == pytest.approx(1.0)
    assert pot.approach_switch(0.5, 10.0) < pot.approach_switch(0.1, 10.0)
    assert pot.turn_switch(0.0, 2.0) == 0.0
    assert pot.turn_switch(math.pi / 2, 3.0 / (math.pi / 2)) == pytest.approx(1 - math.exp(-3))


def test_saturated_spring_and_barrier() -> None:
    assert pot.saturated_spring(0.1, 2.0, 0.2) == pytest.approx(-0.2)
    assert pot.saturated_spring(5.0, 2.0, 0.2) == pytest.approx(-0.4)
    assert pot.saturated_spring(-5.0, 2.0, 0.2) == pytest.approx(0.4)
    assert pot.barrier_force(0.6, 0.5, 0.01) == 0.0
    assert pot.barrier_force(0.25, 0.5, 0.01) > pot.barrier_force(0.4, 0.5, 0.01) > 0.0
    assert pot.barrier_force(0.0, 0.5, 0.01) == math.inf


def test_ring_potential_has_its_minimum_on_the_circle_and_force_is_its_gradient() -> None:
    radius, eps = 0.64, 0.05
    rhos = np.linspace(0.05, 2.0, 400)
    p = [pot.ring_potential(r, radius, eps) for r in rhos]
    assert rhos[int(np.argmin(p))] == pytest.approx(radius, abs=0.01)
    assert pot.ring_potential(radius, radius, eps) == 0.0
    h = 1e-6
    for rho in (0.2, 0.5, 0.64, 0.9, 1.5):
        numeric = -(pot.ring_potential(rho + h, radius, eps)
                    - pot.ring_potential(rho - h, radius, eps)) / (2 * h)
        assert pot.ring_force(rho, radius, eps) == pytest.approx(numeric, rel=1e-5, abs=1e-9)
    assert pot.ring_force(0.3, radius, eps) > 0.0  # inside: pushed out
    assert pot.ring_force(1.0, radius, eps) < 0.0  # outside: pulled in


def test_rotational_repulsion_pushes_away_and_steers_parallel() -> None:
    normals = np.array([[0.0, 1.0]])
    d0, k1, k2 = 0.5, 0.005, 1.0
    far, _ = pot.rotational_repulsion(np.array([0.6]), normals, np.array([0.3]), d0, k1, k2)
    assert np.all(far == 0.0)
    f_parallel, t_parallel = pot.rotational_repulsion(np.array([0.3]), normals,
                                                      np.array([0.0]), d0, k1, k2)
    f_facing, t_facing = pot.rotational_repulsion(np.array([0.3]), normals,
                                                  np.array([1.2]), d0, k1, k2)
    assert f_parallel[1] > 0.0 and f_parallel[0] == 0.0
    assert f_facing[1] > f_parallel[1]  # eq. 1.18: α² k2 (d0 − d) adds when heading at it
    assert t_parallel == 0.0
    assert t_facing < 0.0  # Γ = −α k2 (d0 − d)²: turns α back toward 0
    points = pot.point_repulsion(np.array([0.3]), normals, d0, k1, k2)
    expected = k1 * (1 / 0.3 - 1 / d0) / 0.09 + k2 * (d0 - 0.3)
    assert points[1] == pytest.approx(expected)
