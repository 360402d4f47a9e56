"""AvoidParams: §8 defaults, derived quantities (eq. 1.17 inverse, §2.3.3) and refusals."""

import math
import re
from dataclasses import replace

import pytest

from hilare_avoid.params import AvoidParams


def test_defaults_follow_section_8(params: AvoidParams) -> None:
    assert (params.K_g, params.d_m, params.zeta) == (2.0, 1.0, 0.9)
    assert params.R_h == pytest.approx(0.4843, abs=1e-4)
    assert params.k1_for(0.8) == pytest.approx(0.0316, abs=1e-4)
    assert params.mode == "rotational" and params.point_potential == "p1_plus_p2"


def test_unknown_clearance_is_braking_distance_plus_margin(params: AvoidParams, profile) -> None:
    # T_s = max(0.4/0.3, 0.8/0.6) = 1.333 s; ½·0.3·1.333² + 0.2 = 0.467 m (§8)
    assert params.d0i(profile.limits) == pytest.approx(0.4667, abs=1e-4)


def test_known_clearance_grows_with_s_and_is_clamped() -> None:
    p = AvoidParams(eps_oc_rate=0.01)
    assert p.d0c(0.0) == pytest.approx(0.20)
    assert p.d0c(5.0) == pytest.approx(0.25)
    assert p.d0c(100.0) == pytest.approx(0.30)     # ε_oc,max


def test_known_clearance_profile_is_interpolated_and_clamped() -> None:
    p = AvoidParams(eps_oc_profile=((0.0, 0.15), (2.0, 0.15), (4.0, 0.05)))
    assert p.d0c(1.0) == pytest.approx(0.30)
    assert p.d0c(3.0) == pytest.approx(0.25)
    assert p.d0c(10.0) == pytest.approx(0.20)
    clamped = AvoidParams(eps_oc_profile=((0.0, 0.5), (1.0, 0.01)))
    assert clamped.d0c(0.0) == pytest.approx(0.30) and clamped.d0c(1.0) == pytest.approx(0.20)


def test_replace_gives_a_validated_variant(params: AvoidParams) -> None:
    classical = replace(params, mode="classical")
    assert classical.mode == "classical" and params.mode == "rotational"
    with pytest.raises(ValueError, match="mode"):
        replace(params, mode="vortex")


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("K_g", 0.0), ("d0", -1.0), ("k2", math.nan), ("kappa_v", math.inf), ("zeta", 1.0),
        ("zeta", 0.0), ("eps_oc_min", 0.2), ("d_nc", 0.9), ("point_potential", "eq_9"),
        ("well_test", "maybe"), ("well_cycles", 1), ("l_i", -0.1), ("eps_theta", 0.0),
        ("eps_oc_profile", ((1.0, 0.1), (0.5, 0.1))), ("d_floor", 0.2),
    ],
)
def test_impossible_values_are_refused_with_the_field_named(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=re.escape(f"AvoidParams.{field}")):
        AvoidParams(**{field: value})


def test_k1_for_refuses_a_non_positive_d0(params: AvoidParams) -> None:
    with pytest.raises(ValueError, match="d0"):
        params.k1_for(0.0)
