"""The friction laws of sections 3.5 and 4.1, as specifications.

Each law must be continuous at zero slip from both sides, even in the sliding speed,
bounded, saturate where the dissertation says it does, and carry an analytic
derivative that agrees with a finite difference.
"""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cvt_fmu import friction as fr
from cvt_fmu.errors import ParameterError

ALL_PRESETS = sorted(fr.PRESETS.items())
IDS = [name for name, _ in ALL_PRESETS]


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_continuous_at_zero_from_both_sides(name, law):
    eps = np.array([1e-9, 1e-7])
    at_zero = law.mu(0.0)
    assert np.allclose(law.mu(eps), at_zero, atol=1e-4)
    assert np.allclose(law.mu(-eps), at_zero, atol=1e-4)


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_even_in_sliding_speed(name, law):
    v = np.linspace(0.0, 20.0, 201)
    assert np.array_equal(law.mu(v), law.mu(-v))


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_bounded_and_non_negative(name, law):
    v = np.concatenate([-np.logspace(-8, 2, 400), np.logspace(-8, 2, 400)])
    mu = law.mu(v)
    assert np.all(np.isfinite(mu))
    assert np.all(mu >= 0.0)
    # the stiction peak of the boundary-lubrication law is at most f_r times mu0, and
    # the Stribeck law's viscous term adds alpha2 |v| on top of alpha0 + alpha1
    assert np.all(mu <= 2.0 + 0.001 * 100.0)


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_derivative_matches_central_difference(name, law):
    # stay clear of v = 0, where the laws have a kink in |v|
    v = np.concatenate([-np.logspace(-3, 1, 60), np.logspace(-3, 1, 60)])
    h = 1e-7
    numeric = (law.mu(v + h) - law.mu(v - h)) / (2 * h)
    scale = np.maximum(1.0, np.abs(numeric))
    assert np.all(np.abs(law.dmu_dv(v) - numeric) <= 1e-5 * scale)


def test_continuous_coulomb_limits_eq_27():
    law = fr.TABLE_5_3_CASE_1
    assert law.mu(0.0) == pytest.approx(law.a)
    assert law.mu(100 * law.b_m_s) == pytest.approx(law.mu0, rel=1e-12)
    # at v = b the rise has covered 1 - 1/e of the way from a to mu0
    assert law.mu(law.b_m_s) == pytest.approx(law.a + (law.mu0 - law.a) * (1 - np.exp(-1)))


def test_boundary_lubrication_stiction_peak_and_kinetic_limit():
    law = fr.TABLE_5_3_CASE_2
    assert law.mu(0.0) == 0.0
    v = np.linspace(0.0, 5.0, 50001)
    mu = law.mu(v)
    # kappa = 100 >> lambda = 5: the peak comes close to f_r mu0 near |v| of a few 1/kappa
    assert 1.3 * law.mu0 < mu.max() <= law.f_r * law.mu0
    assert v[np.argmax(mu)] < 5.0 / law.kappa_s_m
    assert law.mu(50.0) == pytest.approx(law.mu0, rel=1e-9)


def test_chapter_4_case_2_friction_at_belt_speed_gives_the_published_equilibrium():
    # the oscillator's static balance k x = mu(v) m g with k = 25, m = 1, v = 3.5 (4.5)
    x = fr.CHAPTER_4_CASE_2.mu(3.5) * 9.81 / 25.0
    assert round(float(x), 3) == 0.114
    x1 = fr.CHAPTER_4_CASE_1.mu(3.5) * 9.81 / 25.0
    assert round(float(x1), 3) == 0.098


def test_stribeck_limits():
    law = fr.TABLE_5_3_CASE_3
    assert law.mu(0.0) == pytest.approx(law.alpha0 + law.alpha1)
    assert law.mu(10.0) == pytest.approx(law.alpha0 + law.alpha2_s_m * 10.0, rel=1e-9)


def test_smooth_sign_eq_2():
    lam = 1e4
    assert fr.smooth_sign(0.0, lam) == 0.0
    assert fr.smooth_sign(1.0, lam) == pytest.approx(1.0, abs=1e-4)
    assert fr.smooth_sign(-1.0, lam) == pytest.approx(-1.0, abs=1e-4)
    v = np.linspace(-1e-3, 1e-3, 11)
    h = 1e-9
    numeric = (fr.smooth_sign(v + h, lam) - fr.smooth_sign(v - h, lam)) / (2 * h)
    assert np.allclose(fr.smooth_sign_derivative(v, lam), numeric, rtol=1e-5)


def test_signed_mu_is_odd_and_its_derivative_matches():
    law = fr.TABLE_5_3_CASE_1
    v = np.linspace(-0.05, 0.05, 101)
    assert np.allclose(fr.signed_mu(law, v, 1e3), -fr.signed_mu(law, -v, 1e3))
    v = v[np.abs(v) > 1e-3]
    h = 1e-8
    numeric = (fr.signed_mu(law, v + h, 1e3) - fr.signed_mu(law, v - h, 1e3)) / (2 * h)
    assert np.allclose(fr.signed_mu_derivative(law, v, 1e3), numeric, rtol=1e-5, atol=1e-6)


# -- LuGre ------------------------------------------------------------------------------
def test_lugre_steady_state_is_the_stribeck_curve():
    law = fr.LUGRE_DEFAULT
    v = np.array([-2.0, -0.05, -0.003, 0.003, 0.05, 2.0])
    z_ss = law.z_steady(v)
    assert np.allclose(law.z_dot(z_ss, v), 0.0, atol=1e-12)
    assert np.allclose(law.mu_dynamic(z_ss, v), np.sign(v) * law.mu(v), rtol=1e-12)


def test_lugre_exact_step_matches_fine_integration():
    law = fr.LUGRE_DEFAULT
    v, dt = 0.002, 2e-3
    # reference: a stiff integrator at tight tolerance on dz/dt = z_dot(z, v)
    ref = solve_ivp(
        lambda t, z: law.z_dot(z, v), (0.0, dt), [0.0], method="Radau", rtol=1e-11, atol=1e-15
    )
    assert float(law.advance(0.0, v, dt)) == pytest.approx(ref.y[0, -1], rel=1e-8)


def test_lugre_exact_step_is_stable_for_huge_steps_and_reaches_steady_state():
    law = fr.LUGRE_DEFAULT
    z = law.advance(-1.0, 1.0, 10.0)  # far from steady state, step >> time constant
    assert float(z) == pytest.approx(float(law.z_steady(1.0)), rel=1e-12)
    assert float(law.advance(1e-5, 0.0, 1.0)) == 1e-5  # no sliding, no bristle change


def test_lugre_presliding_is_elastic():
    # at small displacement the force grows like sigma0 * displacement (stick, no slip)
    law = fr.LUGRE_DEFAULT
    z = law.advance(0.0, 1e-6, 1e-3)  # 1 nm of travel
    assert float(law.sigma0_per_m * z) == pytest.approx(law.sigma0_per_m * 1e-9, rel=1e-3)


# -- validation and registry ------------------------------------------------------------
@pytest.mark.parametrize(
    ("law", "field", "bad"),
    [
        (fr.TABLE_5_3_CASE_1, "mu0", -0.1),
        (fr.TABLE_5_3_CASE_1, "b_m_s", 0.0),
        (fr.TABLE_5_3_CASE_1, "a", 0.5),  # above mu0
        (fr.TABLE_5_3_CASE_2, "kappa_s_m", -1.0),
        (fr.TABLE_5_3_CASE_2, "f_r", 0.0),
        (fr.TABLE_5_3_CASE_3, "v0_m_s", 0.0),
        (fr.TABLE_5_3_CASE_3, "alpha0", float("nan")),
        (fr.LUGRE_DEFAULT, "sigma0_per_m", 0.0),
        (fr.LUGRE_DEFAULT, "mu_s", 0.1),  # below mu_c
    ],
)
def test_invalid_parameters_name_the_parameter_and_range(law, field, bad):
    with pytest.raises(ParameterError, match=rf"^{field} = .* accepted range"):
        dataclasses.replace(law, **{field: bad})


def test_registry_lists_valid_names():
    assert fr.friction_law("stribeck") is fr.Stribeck
    with pytest.raises(ParameterError, match="valid names: boundary_lubrication"):
        fr.friction_law("coulomb")
    with pytest.raises(ParameterError, match="TABLE_5_3_CASE_1"):
        fr.preset("TABLE_5_4")


def test_contract_friction_model_numbers():
    # fmu-interface.md: 1 continuous Coulomb, 2 boundary lubrication, 3 Stribeck, 4 LuGre
    assert [fr.FRICTION_LAWS[fr.FRICTION_MODEL_IDS[i]] for i in (1, 2, 3, 4)] == [
        fr.ContinuousCoulomb,
        fr.BoundaryLubrication,
        fr.Stribeck,
        fr.LuGre,
    ]


# -- the named friction levels --------------------------------------------------------------
@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_named_levels_are_the_law_at_their_speeds(name, law):
    assert fr.gross_slip_mu(law) == float(law.mu(fr.GROSS_SLIP_SPEED_M_S))
    assert fr.kinetic_limit_mu(law) == float(law.mu(fr.KINETIC_LIMIT_SPEED_M_S))


def test_kinetic_limit_is_mu0_where_the_belts_laws_still_carry_stiction_at_1_m_s():
    belt_laws = (fr.APPENDIX_A_BELT_MODEL_1, fr.APPENDIX_A_BELT_MODEL_2,
                 fr.APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY)
    for law in belt_laws:
        assert fr.kinetic_limit_mu(law) == pytest.approx(law.mu0, rel=1e-9)
    assert fr.gross_slip_mu(fr.APPENDIX_A_BELT_MODEL_2) == pytest.approx(0.2539, abs=1e-4)
    assert fr.gross_slip_mu(fr.APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY) == pytest.approx(
        0.2602, abs=1e-4)


_KINETIC_LEVEL = {fr.ConstantCoulomb: "mu0", fr.ContinuousCoulomb: "mu0",
                  fr.BoundaryLubrication: "mu0", fr.Stribeck: "alpha0", fr.LuGre: "mu_c"}


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_with_kinetic_level_scales_the_whole_curve(name, law):
    level = getattr(law, _KINETIC_LEVEL[type(law)])
    scaled = law.with_kinetic_level(0.09)
    assert getattr(scaled, _KINETIC_LEVEL[type(law)]) == 0.09
    v = np.concatenate([[0.0], np.geomspace(1e-6, 10.0, 200)])
    np.testing.assert_allclose(scaled.mu(v), law.mu(v) * (0.09 / level), rtol=1e-14)
    if isinstance(law, fr.LuGre):  # the bristles: same pre-sliding stiffness per unit load
        assert scaled.sigma0_per_m == law.sigma0_per_m
