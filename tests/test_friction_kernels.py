"""The compiled friction laws (cvt_fmu.friction.kernels) are the readable ones (laws.py).

Both write each formula in the same order of operations, so they can differ only where
numba's ``exp``/``atan`` round differently from numpy's: by an ulp on some platforms
(numpy's SIMD loops), not at all on others. An ulp of an ``exp`` term moves ``mu`` by at
most ``eps`` times the law's level, so values are held to ``RTOL = 1e-14`` (about 45
``eps``) plus ``RTOL`` times the law's largest value on the grid (near a zero of ``mu``,
boundary lubrication at rest, a relative error means nothing). Slopes are sums of terms
of both signs (the falling branches): they are held to ``RTOL`` times the sum of their
terms' magnitudes.

Also here: the packing follows the id table, the contract's ``friction_model`` numbers
are the kernel ids, and the named friction levels.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvt_fmu import friction as fr
from cvt_fmu.errors import ParameterError
from cvt_fmu.friction import kernels as fk

RTOL = 1e-14
ALL_PRESETS = sorted(fr.PRESETS.items())
IDS = [name for name, _ in ALL_PRESETS]

_SPEEDS = np.concatenate([
    [0.0, -0.0, 5e-324, 1e-300, 1e-200, 1e-16],  # zero, subnormal, tiny
    np.geomspace(1e-12, 1e-4, 60),
    np.geomspace(1e-4, 10.0, 400),  # micro-slip, stiction peaks, gross slip
    [30.0, 100.0, 1e3, 1e6, 1e300],  # large
])
V = np.concatenate([_SPEEDS, -_SPEEDS, np.linspace(-3.0, 3.0, 601)])
"""Slip speeds [m/s]: 0, negative, tiny and large values, and a uniform grid."""
PHYSICAL = np.abs(V) <= 10.0
"""Where a law's level is read for the absolute tolerance (the viscous terms would make
it as large as ``alpha2 * 1e300`` otherwise)."""

LAMBDAS = (50.0, 1e3, 1e4)
"""Slopes of eq. 2's smoothed sign [s/m]: the belt band's, the variators', the oscillator's."""


def readable(law, v):
    """``(mu, dmu/dv)`` of the law object (overflow to inf at 1e300 is the law's answer)."""
    with np.errstate(over="ignore"):
        return law.mu(v), law.dmu_dv(v)


def assert_close(got, want, scale):
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=RTOL * scale)


@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_compiled_mu_and_slope_are_the_readable_law(name, law):
    law_id, fp = fr.kernel_args(law)
    got = fk.mu_and_slope_array(law_id, fp, V)
    mu, dmu = readable(law, V)
    assert_close(got[:, 0], mu, np.max(np.abs(mu[PHYSICAL])))
    # the kernel's slope is d mu / ds at s = |v|; the law's d mu / dv is odd in v, and
    # 0 (the symmetric value) at v = 0, where the kernel gives the one-sided slope
    moving = V != 0.0
    assert_close(got[moving, 1] * np.sign(V[moving]), dmu[moving], np.max(np.abs(dmu[PHYSICAL])))


@pytest.mark.parametrize("lam", LAMBDAS)
@pytest.mark.parametrize(("name", "law"), ALL_PRESETS, ids=IDS)
def test_compiled_signed_mu_is_the_readable_one(name, law, lam):
    law_id, fp = fr.kernel_args(law)
    got = fk.signed_mu_and_slope_array(law_id, fp, V, lam)
    with np.errstate(over="ignore"):
        value = fr.signed_mu(law, V, lam)
        slope = fr.signed_mu_derivative(law, V, lam)
        terms = np.abs(law.dmu_dv(V) * fr.smooth_sign(V, lam)) + np.abs(
            law.mu(V) * fr.smooth_sign_derivative(V, lam))
    assert_close(got[:, 0], value, np.max(np.abs(value[PHYSICAL])))
    error = np.abs(got[:, 1] - slope)
    worst = np.argmax(error - RTOL * terms)
    assert np.all(error <= RTOL * terms), (
        f"v = {V[worst]!r}: {got[worst, 1]!r} against {slope[worst]!r}")


def test_compiled_lugre_curve_is_the_readable_one():
    law = fr.LUGRE_DEFAULT
    _, fp = fr.kernel_args(law)
    s = np.abs(V[np.abs(V) < 1e6])
    got = np.array([fk.lugre_g(fp, x) for x in s])
    assert_close(got, law.g(s), law.mu_s)


def test_the_kernel_reads_the_flat_layout_as_the_pair():
    for _, law in ALL_PRESETS:
        law_id, fp = fr.kernel_args(law)
        flat_id, flat_fp = fk.unpack(fr.law_array(law))
        assert flat_id == law_id
        np.testing.assert_array_equal(flat_fp[: fp.size], fp)
        assert np.all(flat_fp[fp.size:] == 0.0)


# -- the same over the laws' whole parameter space ---------------------------------------
@st.composite
def any_law(draw):
    level = st.floats(min_value=0.0, max_value=2.0)
    positive = st.floats(min_value=1e-6, max_value=1e6)
    kind = draw(st.sampled_from(fr.LAW_KINDS))
    if kind.law_class is fr.ConstantCoulomb:
        return fr.ConstantCoulomb(mu0=draw(level))
    if kind.law_class is fr.ContinuousCoulomb:
        mu0 = draw(level)
        return fr.ContinuousCoulomb(mu0=mu0, a=draw(st.floats(0.0, mu0)), b_m_s=draw(positive))
    if kind.law_class is fr.BoundaryLubrication:
        return fr.BoundaryLubrication(mu0=draw(level), f_r=draw(st.floats(1e-3, 100.0)),
                                      kappa_s_m=draw(positive), lambda_s_m=draw(positive))
    if kind.law_class is fr.Stribeck:
        return fr.Stribeck(alpha0=draw(level), alpha1=draw(level),
                           alpha2_s_m=draw(st.floats(0.0, 10.0)), v0_m_s=draw(positive))
    mu_c = draw(st.floats(min_value=1e-3, max_value=2.0))
    return fr.LuGre(mu_c=mu_c, mu_s=draw(st.floats(mu_c, 2.0)), v_s_m_s=draw(positive),
                    sigma0_per_m=draw(positive), sigma1_s_per_m=draw(st.floats(0.0, 1e3)),
                    sigma2_s_per_m=draw(st.floats(0.0, 10.0)))


@settings(max_examples=200, deadline=None)
@given(law=any_law(), v=st.floats(min_value=-1e6, max_value=1e6))
def test_compiled_mu_is_the_readable_law_for_any_parameters(law, v):
    law_id, fp = fr.kernel_args(law)
    mu, _ = fk.mu_and_slope(law_id, fp, abs(v))
    level = max(float(np.max(law.mu(np.array([0.0, 1e-3, 1.0])))), 1e-300)
    assert abs(mu - float(law.mu(v))) <= RTOL * (abs(mu) + level)


# -- the id table and the packing -----------------------------------------------------------
@pytest.mark.parametrize("kind", fr.LAW_KINDS, ids=lambda k: k.name)
def test_the_packing_follows_the_id_table(kind):
    law = next(law for _, law in ALL_PRESETS if type(law) is kind.law_class)
    law_id, fp = fr.kernel_args(law)
    assert law_id == kind.law_id
    assert fp.dtype == np.float64
    np.testing.assert_array_equal(fp, [getattr(law, f) for f in kind.parameter_fields])
    assert fr.law_array(law).shape == (fr.LAW_ARRAY_SIZE,)
    assert fr.law_array(law)[0] == law_id


def test_every_law_class_has_one_id_and_all_its_fields_packed():
    ids = [kind.law_id for kind in fr.LAW_KINDS]
    assert sorted(ids) == list(range(len(ids)))
    for kind in fr.LAW_KINDS:
        fields = tuple(kind.law_class.__dataclass_fields__)
        assert kind.parameter_fields == fields
    with pytest.raises(ParameterError, match="no kernel id"):
        fr.kernel_args(object())


def test_the_contracts_friction_model_number_is_the_kernel_id():
    for number, name in fr.FRICTION_MODEL_IDS.items():
        assert next(kind.law_id for kind in fr.LAW_KINDS if kind.name == name) == number
        for rig in fr.FRICTION_MODEL_LAWS:
            law = fr.law_for_friction_model(number, rig)
            assert isinstance(law, fr.FRICTION_LAWS[name])
            assert fr.kernel_args(law)[0] == number
    assert sorted(fr.FRICTION_MODEL_IDS) == [1, 2, 3, 4]
    with pytest.raises(ParameterError, match="friction_model"):
        fr.law_for_friction_model(5)
    with pytest.raises(ParameterError, match="rig"):
        fr.law_for_friction_model(1, "bicycle")
