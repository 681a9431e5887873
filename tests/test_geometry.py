"""The drive's geometry (cvt_fmu.geometry): analytic limits, eq. 31, Python against numba."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.optimize import brentq

from cvt_fmu import geometry as geo

A_M = 0.16
LENGTH_M = geo.open_belt_length_m(0.0300, 0.0300 * 2.40, A_M)  # COMPACT_CAR_PUSH_BELT's


def test_ratio_one_gives_equal_radii_and_half_turn_wraps():
    r_p = geo.primary_radius_m(1.0, LENGTH_M, A_M)
    assert r_p == (LENGTH_M - 2.0 * A_M) / (2.0 * math.pi)  # L = 2 a + 2 pi r
    assert geo.wrap_angles_rad(r_p, 1.0 * r_p, A_M) == (math.pi, math.pi)
    assert geo.strand_angle_rad(0.09, 0.09, 0.5) == 0.0
    assert geo.strand_length_m(0.09, 0.09, 0.5) == 0.5


def test_open_belt_length_at_a_thirty_degree_strand():
    # (r_s - r_p) / a = 1/2: eps = pi/6, wraps 2 pi/3 and 4 pi/3, strands a cos(pi/6)
    r_p, r_s, a = 0.05, 0.15, 0.2
    assert geo.strand_angle_rad(r_p, r_s, a) == pytest.approx(math.pi / 6, rel=1e-15)
    wrap_p, wrap_s = geo.wrap_angles_rad(r_p, r_s, a)
    assert (wrap_p, wrap_s) == pytest.approx((2 * math.pi / 3, 4 * math.pi / 3), rel=1e-15)
    expected = 2 * math.pi / 3 * r_p + 4 * math.pi / 3 * r_s + 2 * a * math.sqrt(3) / 2
    assert geo.open_belt_length_m(r_p, r_s, a) == pytest.approx(expected, rel=1e-15)
    assert geo.strand_length_m(r_p, r_s, a) == pytest.approx(a * math.sqrt(3) / 2, rel=1e-15)


def test_wraps_sum_to_a_full_turn_and_swap_with_the_pulleys():
    for r_p, r_s in ((0.03, 0.072), (0.07, 0.11), (0.08, 0.04)):
        wrap_p, wrap_s = geo.wrap_angles_rad(r_p, r_s, A_M)
        assert wrap_p + wrap_s == pytest.approx(2 * math.pi, rel=1e-15)
        assert geo.wrap_angles_rad(r_s, r_p, A_M) == pytest.approx((wrap_s, wrap_p), rel=1e-15)
        assert (wrap_p < wrap_s) == (r_p < r_s)


def test_length_rate_is_eq_31():
    """dL/dt = alpha_p r_p_dot + alpha_s r_s_dot: the wrap-angle terms cancel."""
    r_p, r_s, rd_p, rd_s, h = 0.07, 0.11, 0.3, -0.2, 1e-6
    fd = (geo.open_belt_length_m(r_p + rd_p * h, r_s + rd_s * h, 0.5)
          - geo.open_belt_length_m(r_p - rd_p * h, r_s - rd_s * h, 0.5)) / (2 * h)
    wrap_p, wrap_s = geo.wrap_angles_rad(r_p, r_s, 0.5)
    assert fd == pytest.approx(wrap_p * rd_p + wrap_s * rd_s, rel=1e-7)
    fd_wrap = (geo.wrap_angles_rad(r_p + rd_p * h, r_s + rd_s * h, 0.5)[0]
               - geo.wrap_angles_rad(r_p - rd_p * h, r_s - rd_s * h, 0.5)[0]) / (2 * h)
    assert geo.primary_wrap_rate_rad_s(r_p, r_s, rd_p, rd_s, 0.5) == pytest.approx(fd_wrap,
                                                                                   rel=1e-7)


@pytest.mark.parametrize("ratio", [0.41, 0.8, 1.0, 1.7, 2.4])
def test_radii_from_the_ratio_keep_the_length(ratio):
    r_p = geo.primary_radius_m(ratio, LENGTH_M, A_M)
    assert geo.open_belt_length_m(r_p, ratio * r_p, A_M) == pytest.approx(LENGTH_M, rel=1e-14)
    # the secondary's radius found from the primary's, and back
    r_s = geo.other_radius_m(r_p, LENGTH_M, A_M, 1.05 * ratio * r_p, True)
    assert r_s == pytest.approx(ratio * r_p, rel=1e-13)
    assert geo.other_radius_m(r_s, LENGTH_M, A_M, 0.95 * r_p, False) == pytest.approx(
        r_p, rel=1e-13)
    # from a warm start (the shift kernels') the same root
    assert geo.primary_radius_newton_m(ratio, LENGTH_M, A_M, 1.08 * r_p) == pytest.approx(
        r_p, rel=1e-14)


def test_newton_agrees_with_brent_on_the_length():
    """The belt pass's operating point once found its radii by Brent's method on the
    length of Appendix A's rig (3 in / 4.5 in at 0.5 m): the roots differ by Brent's
    tolerance (2e-12 m) at most."""
    length = geo.open_belt_length_m(3.0 * 0.0254, 4.5 * 0.0254, 0.5)
    for ratio in np.linspace(0.5, 2.0, 7):
        r_brent = brentq(lambda x, i=ratio: geo.open_belt_length_m(x, i * x, 0.5) - length,
                         1e-3, length / 4)
        assert abs(geo.primary_radius_m(ratio, length, 0.5) - r_brent) < 2e-12


def test_the_belt_rig_has_radii_over_the_operating_point_range():
    # operating_point accepts ratios 0.3-3; Brent's old bracket [1 mm, L/4] left the
    # geometry (asin of more than 1) from ratio 2.25 up
    length = geo.open_belt_length_m(3.0 * 0.0254, 4.5 * 0.0254, 0.5)
    for ratio in (0.3, 2.25, 3.0):
        r_p = geo.primary_radius_m(ratio, length, 0.5)
        assert r_p + ratio * r_p < 0.5
        assert geo.open_belt_length_m(r_p, ratio * r_p, 0.5) == pytest.approx(length, rel=1e-15)


# -- Python against numba: the same source, the same bits -------------------------------------
@njit
def _compiled(ratios, starts, r_ps, r_ss, length, a):
    out = np.empty((ratios.size, 9))
    for k in range(ratios.size):
        out[k, 0] = geo.primary_radius_m(ratios[k], length, a)
        out[k, 1] = geo.primary_radius_newton_m(ratios[k], length, a, starts[k])
        out[k, 2] = geo.other_radius_m(r_ps[k], length, a, r_ss[k] * 1.02, True)
        out[k, 3] = geo.other_radius_m(r_ss[k], length, a, r_ps[k] * 0.98, False)
        out[k, 4], out[k, 5] = geo.wrap_angles_rad(r_ps[k], r_ss[k], a)
        out[k, 6] = geo.open_belt_length_m(r_ps[k], r_ss[k], a)
        out[k, 7] = geo.strand_length_m(r_ps[k], r_ss[k], a)
        out[k, 8] = geo.primary_wrap_rate_rad_s(r_ps[k], r_ss[k], 0.1, -0.2, a)
    return out


def _python(ratios, starts, r_ps, r_ss, length, a):
    out = np.empty((ratios.size, 9))
    for k in range(ratios.size):
        i, s, r_p, r_s = (float(x[k]) for x in (ratios, starts, r_ps, r_ss))
        out[k] = (geo.primary_radius_m(i, length, a),
                  geo.primary_radius_newton_m(i, length, a, s),
                  geo.other_radius_m(r_p, length, a, r_s * 1.02, True),
                  geo.other_radius_m(r_s, length, a, r_p * 0.98, False),
                  *geo.wrap_angles_rad(r_p, r_s, a),
                  geo.open_belt_length_m(r_p, r_s, a),
                  geo.strand_length_m(r_p, r_s, a),
                  geo.primary_wrap_rate_rad_s(r_p, r_s, 0.1, -0.2, a))
    return out


@pytest.mark.parametrize("length_m, a_m", [(LENGTH_M, A_M), (1.6013, 0.5)])
def test_python_and_compiled_agree_to_the_last_bit(length_m, a_m):
    rng = np.random.default_rng(7)
    ratios = np.exp(rng.uniform(math.log(0.4), math.log(2.5), 2000))
    starts = (length_m - 2 * a_m) / (math.pi * (1 + ratios)) * rng.uniform(0.9, 1.1, 2000)
    r_ps = np.array([geo.primary_radius_m(float(i), length_m, a_m) for i in ratios])
    r_ss = ratios * r_ps
    args = (ratios, starts, r_ps, r_ss, length_m, a_m)
    np.testing.assert_array_equal(_compiled(*args), _python(*args))


def test_newton_residual_is_the_open_belt_length():
    """The solver's grouping of eq. 10 at ``r_s = i r_p`` is the same length to rounding."""
    for ratio in (0.41, 0.9, 1.3, 2.4):
        r_p = 0.04
        d = (ratio - 1.0) * r_p
        eps = math.asin(d / A_M)
        grouped = 2.0 * A_M * math.cos(eps) + math.pi * (1.0 + ratio) * r_p + 2.0 * eps * d
        assert grouped == pytest.approx(geo.open_belt_length_m(r_p, ratio * r_p, A_M),
                                        rel=4e-16)
