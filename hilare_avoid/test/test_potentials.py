"""T9 (eq. 1.21 attraction) and T10 (eq. 1.16-1.18 rotational potential) unit tests."""

import math

import numpy as np
import pytest

from hilare_avoid import potentials
from hilare_avoid.params import AvoidParams

P = AvoidParams()
D0 = 0.8
K1 = P.k1_for(D0)


# -- T9 --------------------------------------------------------------------------------------


def test_T9_attraction_is_K_g_zeta_at_d_m() -> None:
    force = potentials.hyperbolic_attraction([P.d_m, 0.0], [0.0, 0.0], P.K_g, P.R_h)
    assert np.hypot(*force) == pytest.approx(P.K_g * P.zeta, rel=1e-12)
    assert force[0] < 0.0 and force[1] == 0.0          # toward the goal


def test_T9_attraction_is_nearly_constant_beyond_d_m_and_vanishes_at_the_goal() -> None:
    far = np.linspace(P.d_m * 1.0001, 100.0, 500)
    magnitude = potentials.attraction_magnitude(far, P.K_g, P.R_h)
    assert np.all(magnitude >= P.K_g * P.zeta) and np.all(magnitude < P.K_g)
    assert np.all(np.diff(magnitude) > 0.0)
    assert potentials.attraction_magnitude(0.0, P.K_g, P.R_h) == 0.0
    # linear near the goal with slope K_g / R_h
    assert potentials.attraction_magnitude(1e-4, P.K_g, P.R_h) == pytest.approx(
        1e-4 * P.K_g / P.R_h, rel=1e-6
    )


def test_T9_hyperbola_parameter() -> None:
    assert P.R_h == pytest.approx(P.d_m * math.sqrt(1.0 / P.zeta**2 - 1.0))
    assert P.R_h == pytest.approx(0.484, abs=1e-3)


# -- T10 -------------------------------------------------------------------------------------


def test_T10_potential_and_force_vanish_at_d0_and_beyond() -> None:
    phi = np.linspace(-1.5, 1.5, 31)
    d = np.full_like(phi, D0)
    assert np.all(potentials.rotational_potential(d, phi, D0, K1, P.k2) == 0.0)
    f_y, torque = potentials.rotational_segment_forces(d, phi, D0, K1, P.k2)
    assert np.all(f_y == 0.0) and np.all(torque == 0.0)
    f_y, torque = potentials.rotational_segment_forces(d + 0.5, phi, D0, K1, P.k2)
    assert np.all(f_y == 0.0) and np.all(torque == 0.0)


def test_T10_force_is_tiny_near_d0_when_parallel_and_unbounded_at_the_surface() -> None:
    d = np.array([D0 - 1e-3])
    parallel, _ = potentials.rotational_segment_forces(d, np.zeros(1), D0, K1, P.k2)
    facing, _ = potentials.rotational_segment_forces(d, np.array([math.pi / 2]), D0, K1, P.k2)
    assert parallel[0] < 1e-4 < facing[0]
    near, _ = potentials.rotational_segment_forces(
        np.array([1e-3, 1e-2, 1e-1]), np.zeros(3), D0, K1, P.k2, d_floor=1e-4
    )
    assert near[0] > near[1] > near[2] and near[0] > 1e4


def test_T10_the_potential_grows_toward_the_surface_on_a_grid() -> None:
    d = np.linspace(0.01, D0, 200)
    for phi in np.linspace(-1.5, 1.5, 13):
        u = potentials.rotational_potential(d, np.full_like(d, phi), D0, K1, P.k2)
        assert np.all(np.diff(u) < 0.0)
        assert np.all(u >= 0.0)


def test_T10_d_nc_formula_matches_the_numerical_crossing() -> None:
    d = np.linspace(1e-3, D0 - 1e-3, 200001)
    p1 = potentials.barrier_potential(d, D0, K1)
    p2 = potentials.steering_potential(d, D0, P.k2)
    diff = p1 - (math.pi / 2) ** 2 * p2      # both vanish at d0: take the sign change
    change = np.flatnonzero(np.diff(np.sign(diff)) != 0)
    assert change.size == 1
    crossing = d[change[0]]
    assert crossing == pytest.approx(P.d_nc, abs=1e-4)
    assert float(potentials.non_collision_distance(K1, P.k2, D0)) == pytest.approx(P.d_nc)
    # below d_nc the barrier dominates every heading
    below = d < P.d_nc * 0.99
    assert np.all(p1[below] > (math.pi / 2) ** 2 * p2[below])


def test_T10_torque_drives_phi_to_zero_and_ignores_the_segment_orientation() -> None:
    # robot frame: the robot heads along +x; a segment turned by +30° gives φ = −30°
    seg = np.array([[1.0, -1.0, 1.0 + 2 * math.cos(math.pi / 6), -1.0 + 2 * math.sin(math.pi / 6)]])
    reversed_seg = seg[:, [2, 3, 0, 1]]
    phi = potentials.segment_angles(seg)
    assert phi[0] == pytest.approx(-math.pi / 6)
    assert potentials.segment_angles(reversed_seg)[0] == pytest.approx(phi[0])
    _, torque = potentials.rotational_segment_forces(np.array([0.3]), phi, D0, K1, P.k2)
    assert torque[0] > 0.0      # turn left: the heading goes to the segment's +30°
    _, torque_neg = potentials.rotational_segment_forces(np.array([0.3]), -phi, D0, K1, P.k2)
    assert torque_neg[0] == pytest.approx(-torque[0])


def test_T10_squarely_faced_segments_turn_the_robot_away_from_their_bulk() -> None:
    below = np.array([[2.0, -1.5, 2.0, -0.2]])     # mostly on the right
    above = np.array([[2.0, 1.5, 2.0, 0.2]])
    assert potentials.segment_angles(below)[0] == pytest.approx(-math.pi / 2)   # torque > 0
    assert potentials.segment_angles(above)[0] == pytest.approx(math.pi / 2)    # torque < 0
    tilted = np.array([[2.0, -1.5, 2.0 + 1.3 * math.tan(0.05), -0.2]])          # 2.9° off square
    assert potentials.segment_angles(tilted, tie_band=0.1)[0] == pytest.approx(-math.pi / 2)
    assert abs(potentials.segment_angles(tilted, tie_band=0.0)[0]) < math.pi / 2


def test_T10_classical_variant_has_phi_squared_one_and_no_torque() -> None:
    d = np.array([0.3, 0.5])
    phi = np.array([0.0, 0.2])
    classical, torque = potentials.rotational_segment_forces(d, phi, D0, K1, P.k2, classical=True)
    rotational_square, _ = potentials.rotational_segment_forces(d, np.ones(2), D0, K1, P.k2)
    np.testing.assert_allclose(classical, rotational_square)
    assert np.all(torque == 0.0)


def test_point_forces_both_options() -> None:
    d = np.array([0.2, 0.5, 0.9])
    both = potentials.point_forces(d, D0, K1, P.k2, "p1_plus_p2")
    barrier = potentials.point_forces(d, D0, K1, P.k2, "classical_1_8")
    np.testing.assert_allclose(both - barrier, [P.k2 * 0.6, P.k2 * 0.3, 0.0])
    assert barrier[2] == 0.0 and barrier[0] > barrier[1] > 0.0
    with pytest.raises(ValueError, match="unknown point potential"):
        potentials.point_forces(d, D0, K1, P.k2, "vortex")


def test_effective_clearance_shrinks_as_the_robot_turns_parallel() -> None:
    phi = np.array([math.pi / 2, 1.0, 0.5, 0.0])
    clearance = potentials.effective_clearance(phi, D0, K1, P.k2, 0.1 * P.K_g)
    assert np.all(np.diff(clearance) < 0.0)
    f_y, _ = potentials.rotational_segment_forces(clearance, phi, D0, K1, P.k2)
    np.testing.assert_allclose(f_y, 0.1 * P.K_g, rtol=1e-6)


def test_the_float_segment_angle_equals_the_vectorised_one() -> None:
    rng = np.random.default_rng(12)
    segments = rng.uniform(-2.0, 2.0, (2000, 4))
    segments[:200, 2] = segments[:200, 0]          # squarely faced: the tie rule applies
    for tie_band in (0.0, 0.05):
        expected = potentials.segment_angles(segments, tie_band)
        got = [potentials.segment_angle(*row, tie_band) for row in segments.tolist()]
        np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("classical", [False, True])
def test_the_float_segment_force_equals_the_vectorised_one(classical: bool) -> None:
    rng = np.random.default_rng(13)
    d = np.concatenate([rng.uniform(0.0, 1.2, 2000), [0.0, 1e-4, P.d_floor, D0]])
    phi = rng.uniform(-0.5 * math.pi, 0.5 * math.pi, d.size)
    d0 = rng.choice([D0, 0.25, 0.47], d.size)
    k1 = np.asarray([P.k1_for(x) for x in d0])
    f_ref, tau_ref = potentials.rotational_segment_forces(
        d, phi, d0, k1, P.k2, classical, P.d_floor
    )
    got = [
        potentials.rotational_segment_force(*args, P.k2, classical, P.d_floor)
        for args in zip(d.tolist(), phi.tolist(), d0.tolist(), k1.tolist(), strict=True)
    ]
    f_got, tau_got = np.array(got).T
    np.testing.assert_allclose(f_got, f_ref, rtol=1e-15, atol=0.0)
    np.testing.assert_allclose(tau_got, tau_ref, rtol=1e-15, atol=0.0)
    assert (f_ref > 0.0).any() and (f_ref == 0.0).any()   # both sides of d0 sampled


def test_the_float_attraction_equals_the_array_one() -> None:
    rng = np.random.default_rng(16)
    for x, y, gx, gy in rng.uniform(-5.0, 5.0, (200, 4)).tolist():
        got = potentials.hyperbolic_attraction_xy(x, y, gx, gy, P.K_g, P.R_h)
        delta = np.array([x - gx, y - gy])
        expected = -P.K_g * delta / math.sqrt(float(delta @ delta) + P.R_h**2)
        np.testing.assert_allclose(got, expected, rtol=1e-15, atol=1e-300)
