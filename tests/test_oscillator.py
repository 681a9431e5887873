"""The 2-DOF stick-slip oscillator of section 4.5: equilibria, linearisation, modes,
stability bands, integration and the Lyapunov spectrum, checked against analytic
limits, an independent integrator and the dissertation's numbers."""

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from cvt_fmu import oscillator as osc
from cvt_fmu.errors import InputError, ParameterError
from cvt_fmu.friction import (
    ConstantCoulomb,
    LuGre,
    law_array,
    signed_mu_derivative,
)

CASE_1, CASE_2 = osc.CASE_1, osc.CASE_2


def at_speed(p, v):
    return dataclasses.replace(p, belt_speed_m_s=v)


# -- presets and data ---------------------------------------------------------------------
def test_appendix_f_initial_conditions_are_four_column_rows_with_the_cited_ones():
    ics = osc.APPENDIX_F_INITIAL_CONDITIONS
    assert ics.shape == (32, 4)
    assert [0, 3, 0, 6] in ics.tolist()  # Fig. 4.14's orbit
    assert [0, 3.5, 0, 0] in ics.tolist()  # "0 vb 0 0" with vb = 3.5


def test_presets_hold_the_parameters_of_section_4_5():
    for p in (CASE_1, CASE_2):
        assert (p.k1_N_m, p.k2_N_m, p.c1_Ns_m, p.c2_Ns_m, p.m1_kg, p.m2_kg) == (25, 25, 1, 1, 1, 1)
        assert (p.belt_speed_m_s, p.smoothing_lambda_s_m, p.g_m_s2) == (3.5, 1e4, 9.81)
    assert CASE_1.friction == ConstantCoulomb(0.25)
    assert (CASE_2.friction.f_r, CASE_2.friction.kappa_s_m, CASE_2.friction.lambda_s_m) == (
        6.5, 5.0, 1.0)


@pytest.mark.parametrize(
    "field, value", [("c1_Ns_m", -1.0), ("k2_N_m", 0.0), ("m1_kg", -2.0),
                     ("smoothing_lambda_s_m", 0.0), ("belt_speed_m_s", math.nan)]
)
def test_bad_parameters_raise_an_error_naming_them(field, value):
    with pytest.raises(ParameterError, match=field):
        dataclasses.replace(CASE_1, **{field: value})


def test_a_dynamic_friction_law_is_refused():
    lugre = LuGre(0.25, 0.3, 0.01, 1e4, 30.0, 0.0)
    with pytest.raises(ParameterError, match="static law"):
        dataclasses.replace(CASE_1, friction=lugre)


def test_bad_initial_condition_is_an_input_error():
    with pytest.raises(InputError, match="4"):
        osc.simulate(CASE_1, [0, 1, 2])
    with pytest.raises(InputError, match="initial v2"):
        osc.simulate(CASE_1, [0, 0, 0, math.inf])


# -- the vector field (its compiled friction laws: tests/test_friction_kernels.py) -----------
@pytest.mark.parametrize("p", [CASE_1, CASE_2], ids=["case1", "case2"])
def test_analytic_jacobian_matches_finite_differences_and_the_compiled_one(p):
    rng = np.random.default_rng(1)
    p = dataclasses.replace(p, smoothing_lambda_s_m=50.0)  # resolvable by differences
    for y in rng.uniform(-4, 4, size=(5, 4)):
        jac = osc.jacobian(y, p)
        h = 1e-6
        fd = np.column_stack(
            [(osc.rhs(y + h * e, p) - osc.rhs(y - h * e, p)) / (2 * h) for e in np.eye(4)])
        np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6)
        f_nb, j_nb = osc._f_and_jac_nb(y, osc._pack(p), law_array(p.friction))
        np.testing.assert_allclose(f_nb, osc.rhs(y, p), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(j_nb, jac, rtol=1e-13, atol=1e-13)


# -- equilibria and linearisation ---------------------------------------------------------
def test_equilibria_are_those_of_section_4_5():
    np.testing.assert_allclose(osc.equilibrium(CASE_1), [0.098, 0.098], atol=5e-4)
    np.testing.assert_allclose(osc.equilibrium(CASE_2), [0.114, 0.114], atol=5e-4)


@pytest.mark.parametrize("p", [CASE_1, CASE_2], ids=["case1", "case2"])
def test_equilibrium_balances_spring_and_friction_so_the_field_vanishes(p):
    np.testing.assert_allclose(osc.rhs(osc.equilibrium_state(p), p), 0.0, atol=1e-14)
    # symmetric system: both masses rest at mu(v) m g / k1 (up to the smoothed sign)
    expected = float(p.friction.mu(p.belt_speed_m_s)) * p.m1_kg * p.g_m_s2 / p.k1_N_m
    np.testing.assert_allclose(osc.equilibrium(p), expected, rtol=1e-4)


def test_case_1_linearisation_is_eq_15():
    p, lam, v = CASE_1, CASE_1.smoothing_lambda_s_m, CASE_1.belt_speed_m_s
    friction_damping = 2 * 0.25 * p.m1_kg * p.g_m_s2 * lam / (math.pi * (1 + (lam * v) ** 2))
    c11 = p.c1_Ns_m + p.c2_Ns_m + friction_damping
    jac = osc.linearisation(p)
    assert jac[1, 1] == pytest.approx(-c11 / p.m1_kg, rel=1e-12)
    assert jac[3, 3] == pytest.approx(-c11 / p.m2_kg, rel=1e-12)


def test_eq_16_agrees_with_the_derived_damping_away_from_zero_belt_speed_only():
    for v in (-3.5, -0.5, 0.01, 0.26, 1.0, 2.0, 3.5, 8.0):
        p = at_speed(CASE_2, v)
        ours = -(osc.linearisation(p)[1, 1] + (p.c1_Ns_m + p.c2_Ns_m) / p.m1_kg)
        assert osc.eq16_friction_damping(p) == pytest.approx(ours, rel=1e-6)
    p = at_speed(CASE_2, 1e-4)  # lambda v = 1: eq. 16's atan factor is wrong here
    ours = -(osc.linearisation(p)[1, 1] + 2.0)
    assert abs(osc.eq16_friction_damping(p) / ours - 1) > 0.05


def test_divergence_is_eq_13_once_its_friction_terms_are_divided_by_the_mass():
    # eq. 13 multiplies the friction terms Y by m_i; the acceleration is F_i / m_i, so
    # they carry no mass. Equal masses of 2 kg tell the two apart.
    p = dataclasses.replace(CASE_2, m1_kg=2.0, m2_kg=2.0, smoothing_lambda_s_m=30.0)
    y = np.array([0.1, 1.0, -0.2, 3.4])
    law, lam, g = p.friction, p.smoothing_lambda_s_m, p.g_m_s2
    y_terms = [g * float(signed_mu_derivative(law, v - p.belt_speed_m_s, lam))
               for v in (y[1], y[3])]  # per unit mass
    linear = -(p.c1_Ns_m + p.c2_Ns_m) * (p.m1_kg + p.m2_kg) / (p.m1_kg * p.m2_kg)
    trace = np.trace(osc.jacobian(y, p))
    assert trace == pytest.approx(linear - sum(y_terms), rel=1e-12)
    as_printed = linear - p.m1_kg * y_terms[0] - p.m2_kg * y_terms[1]
    assert abs(as_printed - trace) > 0.1 * abs(sum(y_terms))


@settings(max_examples=60, deadline=None)
@given(
    k1=st.floats(1.0, 200.0), k2=st.floats(1.0, 200.0), c1=st.floats(0.0, 20.0),
    c2=st.floats(0.0, 20.0), m=st.floats(0.1, 10.0), v=st.floats(-10.0, 10.0),
    mu0=st.floats(0.01, 1.0),
)
def test_equal_masses_decouple_into_in_phase_and_anti_phase_modes(k1, k2, c1, c2, m, v, mu0):
    law = dataclasses.replace(CASE_2.friction, mu0=mu0)
    p = osc.OscillatorParameters(k1_N_m=k1, k2_N_m=k2, c1_Ns_m=c1, c2_Ns_m=c2, m1_kg=m,
                                 m2_kg=m, belt_speed_m_s=v, friction=law)
    np.testing.assert_allclose(osc.rhs(osc.equilibrium_state(p), p), 0.0, atol=1e-9)
    mp = m * p.g_m_s2 * float(signed_mu_derivative(law, -v, p.smoothing_lambda_s_m))
    in_phase = np.roots([m, c1 + mp, k1])
    anti_phase = np.roots([m, c1 + 2 * c2 + mp, k1 + 2 * k2])
    roots = np.concatenate([in_phase, anti_phase])
    got = osc.eigenvalues(p)
    scale = 1.0 + np.abs(roots).max()
    for r in roots:
        assert np.abs(got - r).min() < 1e-6 * scale


def test_eigenvalues_are_even_in_belt_speed():
    for v in (0.3, 1.5, 3.5):
        np.testing.assert_allclose(
            osc.eigenvalues(at_speed(CASE_2, v)), osc.eigenvalues(at_speed(CASE_2, -v)),
            atol=1e-9)


# -- modes and stability ---------------------------------------------------------------------
def _friction_damping_per_mass(p):
    return -(osc.linearisation(p)[1, 1] + (p.c1_Ns_m + p.c2_Ns_m) / p.m1_kg)


def test_case_1_critical_damping_is_5_77_and_10_as_the_two_modes_predict():
    p = CASE_1
    found = osc.critical_damping(p)
    assert [round(c, 2) for c in found] == [5.77, 10.00]
    # in-phase mode: m s^2 + (c + m p) s + k1; anti-phase: m s^2 + (3 c + m p) s + k1 + 2 k2
    mp = p.m1_kg * _friction_damping_per_mass(p)
    anti = (2 * math.sqrt((p.k1_N_m + 2 * p.k2_N_m) * p.m1_kg) - mp) / 3
    in_phase = 2 * math.sqrt(p.k1_N_m * p.m1_kg) - mp
    np.testing.assert_allclose(found, [anti, in_phase], atol=1e-7)


def test_case_1_modes_go_from_underdamped_through_mixed_to_overdamped_and_stay_stable():
    counts = {}
    for c in (1.0, 5.0, 7.0, 9.9, 10.1, 50.0):
        m = osc.classify_modes(osc.eigenvalues(osc.with_parameter(CASE_1, "c", c)))
        assert m.stable
        counts[c] = (m.n_underdamped, m.n_overdamped)
    assert counts == {1.0: (2, 0), 5.0: (2, 0), 7.0: (1, 1), 9.9: (1, 1), 10.1: (0, 2),
                      50.0: (0, 2)}


def test_case_1_is_stable_for_every_belt_speed_and_mu0_of_section_4_5():
    assert osc.unstable_intervals(CASE_1, "v", -10, 10, n_scan=101) == []
    assert osc.unstable_intervals(CASE_1, "mu0", 0.01, 0.75, n_scan=51) == []


def test_case_2_is_stable_at_3_5_and_unstable_at_2_0():
    assert osc.classify_modes(osc.eigenvalues(at_speed(CASE_2, 3.5))).stable
    assert not osc.classify_modes(osc.eigenvalues(at_speed(CASE_2, 2.0))).stable


def test_case_2_unstable_band_of_belt_speed_ends_at_2_6():
    bands = osc.unstable_intervals(CASE_2, "v", 0.01, 10)
    assert len(bands) == 1
    low, high = bands[0]
    assert high == pytest.approx(2.6, abs=0.05)
    # the in-phase mode loses stability where the friction slope cancels c1:
    # g mu0 (f_r - 1) a exp(-a v) = c1 / m, i.e. v = ln(g mu0 (f_r-1) a m / c1) / a (b v >> 1)
    assert high == pytest.approx(math.log(9.81 * 0.25 * 5.5 / 1.0), rel=1e-4)
    assert 0.40 < low < 0.45  # the dissertation's 0.81 is not borne out (docs/oscillator.md)


def test_case_2_growth_and_decay_near_equilibrium_confirm_the_band_by_simulation():
    def growth(v):
        p = at_speed(CASE_2, v)
        y0 = osc.equilibrium_state(p) + np.array([0, 1e-4, 0, 0])
        r = osc.simulate(p, y0, t_end_s=8.0, dt_s=0.005)
        return np.abs(r["v1"][-200:]).max() / 1e-4

    assert growth(0.6) > 100  # inside our band, below the dissertation's 0.81
    assert growth(2.0) > 5
    assert growth(2.8) < 1
    assert growth(0.3) < 1


def test_case_2_mu0_band_starts_near_0_62():
    bands = osc.unstable_intervals(CASE_2, "mu0", 0.01, 0.75)
    assert len(bands) == 1
    assert bands[0][0] == pytest.approx(0.62, abs=0.01)
    assert bands[0][1] == 0.75


def test_case_2_both_modes_overdamped_only_near_zero_belt_speed():
    changes = osc.mode_transitions(CASE_2, "v", 0.001, 1.0)
    assert changes[0][1:] == (0, 1)  # first change: one mode turns underdamped
    assert 0.15 < changes[0][0] < 0.3
    assert osc.classify_modes(osc.eigenvalues(at_speed(CASE_2, 0.05))).n_overdamped == 2


def test_eigenvalue_path_varies_only_the_named_parameter():
    path = osc.eigenvalue_path(CASE_2, "v", [1.0, 3.5])
    assert path.eigenvalues.shape == (2, 4)
    np.testing.assert_allclose(path.eigenvalues[1], osc.eigenvalues(CASE_2))
    with pytest.raises(ParameterError, match="parameter"):
        osc.eigenvalue_path(CASE_2, "mass", [1.0])


# -- integration ------------------------------------------------------------------------------
def test_without_friction_the_integrator_reproduces_the_linear_solution():
    p = dataclasses.replace(CASE_1, friction=ConstantCoulomb(0.0))
    y0 = np.array([0.5, -1.0, -0.2, 2.0])
    r = osc.simulate(p, y0, t_end_s=5.0, dt_s=0.01)
    exact = expm(osc.jacobian(y0, p) * 5.0) @ y0
    got = np.array([r[n][-1] for n in osc.STATE_NAMES])
    np.testing.assert_allclose(got, exact, atol=1e-9)


@pytest.mark.parametrize("p", [CASE_1, CASE_2], ids=["case1", "case2"])
def test_simulation_does_not_depend_on_step_and_agrees_with_scipy_radau(p):
    ic = [0, 5, 0, 0]  # starts faster than the belt: crosses the friction's switch
    coarse = osc.simulate(p, ic, t_end_s=2.0, dt_s=0.005)
    fine = osc.simulate(p, ic, t_end_s=2.0, dt_s=0.0025, rtol=1e-10, atol=1e-12)
    ref = osc.simulate(p, ic, t_end_s=2.0, dt_s=0.005, integrator="scipy_radau", rtol=1e-10,
                       atol=1e-12)
    for name in osc.STATE_NAMES:
        np.testing.assert_allclose(coarse[name], fine[name][::2], atol=1e-5)
        np.testing.assert_allclose(coarse[name], ref[name], atol=1e-5)


def test_case_1_every_appendix_f_orbit_ends_at_the_equilibrium():
    x_star = osc.equilibrium(CASE_1)
    for ic in osc.APPENDIX_F_INITIAL_CONDITIONS[::7]:
        r = osc.simulate(CASE_1, ic, t_end_s=30.0, dt_s=0.005)
        np.testing.assert_allclose([r["x1"][-1], r["x2"][-1]], x_star, atol=1e-3)


def test_case_2_has_a_limit_cycle_beside_the_stable_equilibrium():
    rest = osc.simulate(CASE_2, [0, 0, 0, 0], t_end_s=40.0)
    cycle = osc.simulate(CASE_2, [0, 3, 0, 6], t_end_s=40.0)
    np.testing.assert_allclose(rest["x1"][-1], osc.equilibrium(CASE_2)[0], atol=1e-3)
    tail = cycle["v1"][-1000:]
    assert np.ptp(tail) > 3.0
    # mu(0) = 0 in case 2: no stiction, the masses approach but never reach the belt
    assert tail.max() < CASE_2.belt_speed_m_s


def test_divergence_along_an_orbit_is_the_sum_of_lyapunov_exponents():
    # log|det(tangent)| = integral of trace(J): the phase volume of eq. 13
    lyap = osc.lyapunov_spectrum(CASE_2, [0, 3, 0, 6], t_end_s=20.0, dt_s=0.002,
                                 record_every_s=0.002)  # a fine record for the quadrature
    traces = np.array([np.trace(osc.jacobian(y, CASE_2)) for y in lyap.state])
    mean_trace = np.trapezoid(traces, lyap.time_s) / (lyap.time_s[-1] - lyap.time_s[0])
    assert lyap.exponents_per_s.sum() == pytest.approx(mean_trace, abs=0.02)


# -- Lyapunov spectrum ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def case_2_cycle():
    """Fig. 4.14's run: case 2 from [0 3 0 6], 100 s."""
    return osc.lyapunov_spectrum(CASE_2, [0, 3, 0, 6], t_end_s=100.0)


@pytest.mark.parametrize("ic", [[0, 3, 0, 6], [5, 0, 0, 0], [10, 10, 15, 15]])
def test_case_1_lyapunov_exponents_are_all_negative(ic):
    lyap = osc.lyapunov_spectrum(CASE_1, ic, t_end_s=60.0)
    assert lyap.completed
    assert np.all(lyap.exponents_per_s < -0.3)


def test_case_1_lyapunov_exponents_are_the_real_parts_of_the_eigenvalues():
    lyap = osc.lyapunov_spectrum(CASE_1, [0, 3, 0, 6], t_end_s=100.0, transient_s=20.0)
    expected = np.sort(osc.eigenvalues(CASE_1).real)[::-1]  # -0.5, -0.5, -1.5, -1.5
    np.testing.assert_allclose(lyap.exponents_per_s, expected, atol=0.05)
    np.testing.assert_allclose(lyap.exponents_per_s.sum(), expected.sum(), atol=0.01)


def test_case_2_limit_cycle_has_one_zero_exponent_and_rest_is_attracted(case_2_cycle):
    assert abs(case_2_cycle.exponents_per_s[0]) < 0.01
    assert np.all(case_2_cycle.exponents_per_s[1:] < -1.0)
    rest = osc.lyapunov_spectrum(CASE_2, [0, 0, 0, 0], t_end_s=60.0)
    assert np.all(rest.exponents_per_s < -0.2)


def test_lyapunov_estimates_converge_in_time_and_tolerance(case_2_cycle):
    a = case_2_cycle
    last = a.running_exponents_per_s[int(0.8 * a.time_s.size):]
    assert np.abs(last - a.exponents_per_s).max() < 0.05
    zero = np.abs(a.running_exponents_per_s[:, 0])
    assert zero[-1] < zero[a.time_s.searchsorted(20.0)]  # the zero exponent approaches 0
    short = osc.lyapunov_spectrum(CASE_2, [0, 3, 0, 6], t_end_s=30.0)
    tight = osc.lyapunov_spectrum(CASE_2, [0, 3, 0, 6], t_end_s=30.0, dt_s=0.0025,
                                  rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(short.exponents_per_s, tight.exponents_per_s, atol=1e-4)
    at_30_s = np.sort(a.running_exponents_per_s[299])[::-1]  # same orbit, same 30 s
    np.testing.assert_allclose(short.exponents_per_s, at_30_s, atol=1e-6)


def test_lyapunov_result_converts_and_reports_progress():
    seen = []
    lyap = osc.lyapunov_spectrum(CASE_1, [0, 0, 0, 0], t_end_s=5.0, progress=seen.append)
    assert seen[-1] == pytest.approx(5.0)
    res = lyap.to_result()
    assert res.unit("lyap1") == "1/s"
    assert res.to_structured()["lyap4"].shape == lyap.time_s.shape


# -- command line -----------------------------------------------------------------------------
def test_cli_json_reports_equilibrium_eigenvalues_and_exponents(capsys):
    from cvt_fmu.cli import main

    code = main(["oscillator", "--case", "2", "--t-end", "20", "--ic", "0", "3", "0", "6",
                 "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["equilibrium"], osc.equilibrium(CASE_2))
    assert len(out["eigenvalues"]) == 4 and len(out["eigenvalues"][0]) == 2
    assert len(out["lyapunov_exponents"]) == 4
    assert out["t_end"] == 20.0


def test_cli_bad_damping_is_one_line_and_exit_2(capsys):
    from cvt_fmu.cli import main

    assert main(["oscillator", "--case", "1", "--c", "-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "c1_Ns_m" in err


def test_cli_summary_names_the_equilibrium_and_stability(capsys):
    from cvt_fmu.cli import main

    assert main(["oscillator", "--case", "2", "--v", "2.0", "--t-end", "5"]) == 0
    out = capsys.readouterr().out
    assert "UNSTABLE" in out and "equilibrium" in out and "Lyapunov" in out


def test_figures_are_written_as_png(tmp_path):
    from cvt_fmu.plots.oscillator import write_figures

    lyap = osc.lyapunov_spectrum(CASE_2, [0, 3, 0, 6], t_end_s=2.0)
    paths = write_figures(tmp_path, CASE_2, lyap, name="case2", t_end_s=2.0,
                          ics=osc.APPENDIX_F_INITIAL_CONDITIONS[:3])
    assert sorted(p.name for p in paths) == [
        "case2_eigenvalue_paths.png", "case2_lyapunov.png", "case2_phase_portraits.png",
        "case2_time_histories.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
