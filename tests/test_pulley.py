"""Sferra pulley deformation, eqs. 18-23: limits, consistency of eqs. 19/22, rates."""

import math

import numba
import pytest

from cvt_fmu import pulley

BETA0 = math.radians(15.0)


def test_no_deformation_gives_rigid_sheave_exactly():
    for theta in (0.0, 0.7, 2.5):
        assert pulley.half_sheave_angle_rad(theta, 1.0, 0.0, BETA0) == BETA0
        assert pulley.deformed_pitch_radius_m(0.0762, theta, 1.0, 0.0, BETA0) == 0.0762
        assert pulley.deformed_pitch_radius_exact_m(0.0762, theta, 1.0, 0.0, BETA0) == 0.0762
        assert pulley.axial_opening_m(0.0762, theta, 1.0, 0.0) == 0.0


def test_groove_angle_peaks_at_wedge_centre_with_half_amplitude():
    delta = 0.01
    at_centre = pulley.sheave_deflection(1.2, 1.2, delta)
    assert at_centre == pytest.approx(delta / 2)
    assert pulley.sheave_deflection(1.2 + math.pi, 1.2, delta) == pytest.approx(-delta / 2)
    # the pitch radius is smallest where the groove is widest
    radii = [pulley.deformed_pitch_radius_m(0.1, 1.2 + d, 1.2, delta, BETA0)
             for d in (-0.3, 0.0, 0.3)]
    assert radii[1] < radii[0] and radii[1] < radii[2]


@pytest.mark.parametrize("delta", [1e-4, 1e-3, 5e-3])
def test_linearised_eq22_matches_exact_eq19_to_second_order(delta):
    r = 0.0762
    for theta in (0.0, 0.5, 1.5, 3.0):
        exact = pulley.deformed_pitch_radius_exact_m(r, theta, 0.9, delta, BETA0)
        linear = pulley.deformed_pitch_radius_m(r, theta, 0.9, delta, BETA0)
        # error of the Taylor expansion scales with Delta^2 (K ~ 7.7 at 15 deg)
        assert abs(exact - linear) / r < 50.0 * delta**2


def test_torque_capacity_is_2_mu_F_r_over_cos_beta():
    assert pulley.torque_capacity_Nm(10e3, 0.05, 0.1, 0.0) == pytest.approx(100.0)
    assert pulley.torque_capacity_Nm(10e3, 0.05, 0.1, math.radians(60)) == pytest.approx(200.0)
    # linear in the clamping force: doubling it doubles the capacity
    c1 = pulley.torque_capacity_Nm(10000.0, 0.08, 0.25, BETA0)
    assert c1 == pytest.approx(2 * 0.25 * 10000.0 * 0.08 / math.cos(BETA0))
    assert pulley.torque_capacity_Nm(20000.0, 0.08, 0.25, BETA0) == pytest.approx(2 * c1)


def test_compiled_capacity_is_the_readable_one_to_the_last_bit():
    # the variator kernels compile it with beta from their constants
    f = numba.njit(pulley.torque_capacity_Nm)
    for beta in (math.radians(11.0), BETA0, 0.3, 0.61):
        for force, r in ((1.0, 0.03), (2.5e4, 0.0762), (7.5e3, 0.1143)):
            assert f(force, r, 0.09, beta) == pulley.torque_capacity_Nm(force, r, 0.09, beta)


def test_appendix_a_const1_is_twice_k():
    const1 = (1 + math.cos(BETA0) ** 2) / (math.sin(BETA0) * math.cos(BETA0))
    assert pulley.radius_sensitivity(BETA0) == pytest.approx(const1 / 2)


def test_eq20_values_at_appendix_a_geometry():
    r, r2 = 3 * 0.0254, 4.5 * 0.0254
    # Delta = 4.5e-5 * 200 / (2/3)^0.55, theta_c = pi/3 * 2/3 + 23 deg
    assert pulley.deformation_amplitude_rad(200.0, r, r2) == pytest.approx(
        9e-3 / (2 / 3) ** 0.55, rel=1e-12)
    assert pulley.wedge_centre_rad(r, r2) == pytest.approx(
        math.radians(40.0) + math.radians(23.0), rel=1e-12)


def test_rates_match_finite_differences_of_positions():
    # a path with r, theta, Delta and theta_c all moving
    def state(t):
        r, r2 = 0.07 + 0.01 * t, 0.11 - 0.005 * t
        theta = 0.2 + 190.0 * t
        return r, r2, theta

    t, h = 0.003, 1e-7
    r, r2, th = state(t)
    rdot, r2dot, thdot = 0.01, -0.005, 190.0
    dlt = pulley.deformation_amplitude_rad(200.0, r, r2)
    thc = pulley.wedge_centre_rad(r, r2)
    ddot = pulley.deformation_amplitude_rate_rad_s(200.0, r, r2, rdot, r2dot)
    thcdot = pulley.wedge_centre_rate_rad_s(r, r2, rdot, r2dot)

    def big_r(tt):
        a, b, c = state(tt)
        return pulley.deformed_pitch_radius_m(
            a, c, pulley.wedge_centre_rad(a, b), pulley.deformation_amplitude_rad(200.0, a, b),
            BETA0)

    def beta(tt):
        a, b, c = state(tt)
        return pulley.sheave_deflection(
            c, pulley.wedge_centre_rad(a, b), pulley.deformation_amplitude_rad(200.0, a, b))

    fd_r = (big_r(t + h) - big_r(t - h)) / (2 * h)
    fd_b = (beta(t + h) - beta(t - h)) / (2 * h)
    rate = pulley.deformed_pitch_radius_rate_m_s(r, rdot, th, thdot, thc, dlt, BETA0,
                                                 theta_c_dot_rad_s=thcdot,
                                                 delta_dot_rad_s=ddot)
    brate = pulley.sheave_deflection_rate(th, thdot, thc, dlt, thcdot, ddot)
    assert rate == pytest.approx(fd_r, rel=1e-6)
    assert brate == pytest.approx(fd_b, rel=1e-6)


def test_eq23_agrees_with_exact_rate_when_element_moves_with_pulley():
    r, delta, thc = 0.0762, 0.005, 1.1
    big_r = pulley.deformed_pitch_radius_m(r, 0.4, thc, delta, BETA0)
    exact = pulley.deformed_pitch_radius_rate_m_s(r, -0.001, 0.4, 209.0, thc, delta, BETA0)
    printed = pulley.eq23_pitch_radius_rate_m_s(big_r, r, -0.001, 209.0, 0.4, thc, delta, BETA0)
    # they differ only by the factor R/r = 1 + O(Delta K) on the deformation term
    assert printed == pytest.approx(exact, rel=0.05)


def test_functions_compile_with_numba():
    f = numba.njit(pulley.deformed_pitch_radius_m)
    g = numba.njit(pulley.sheave_deflection)
    assert f(0.1, 0.3, 1.0, 0.004, BETA0) == pytest.approx(
        pulley.deformed_pitch_radius_m(0.1, 0.3, 1.0, 0.004, BETA0), rel=1e-14)
    assert g(0.3, 1.0, 0.004) == pytest.approx(pulley.sheave_deflection(0.3, 1.0, 0.004))


@pytest.mark.parametrize("name", [n for n in pulley.__all__ if callable(getattr(pulley, n))])
def test_every_function_compiles_with_numba(name):
    fn = getattr(pulley, name)
    nargs = fn.__code__.co_argcount
    args = (0.07, 0.1, 0.3, 0.004, 0.26, 0.01, 0.02, 0.03, 0.04)[:nargs]
    assert numba.njit(fn)(*args) == pytest.approx(fn(*args), rel=1e-12)
