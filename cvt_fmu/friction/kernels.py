r"""The friction laws compiled: the one numba evaluator every model's kernels call.

The formulas of :mod:`cvt_fmu.friction.laws` in scalar code, for a law packed as
``(law_id, fp)`` by :func:`cvt_fmu.friction.packing.kernel_args` (ids and slots in
:mod:`cvt_fmu.friction.ids`), at a slip speed ``s = |v| >= 0``. Each expression keeps
the order of operations of the readable form, so the two differ only by the rounding of
``exp`` and ``atan`` between numba's libm and numpy; ``tests/test_friction_kernels.py``
holds them together to 1e-14 relative for every law and preset.

Who calls what:

- :func:`mu_and_slope`: the multibody chain's friction coefficient (``chain_kernels``),
  the detailed belt variator's traction along the sliding direction (``belt_variator``);
- :func:`signed_mu_and_slope`, eq. 2's smoothed sign times the law: the reduced
  variator's belt torque and its Newton slope (``variator_kernels``), the oscillator's
  friction force and its Jacobian (``oscillator``);
- :func:`lugre_g`: the bound of LuGre's bristle force, which the chain's per-link
  bristle update needs beside the steady curve.

numba caches a caller's machine code with these functions compiled into it, and checks
only the caller's own source file: after a change here, delete the cached ``*.nbi`` /
``*.nbc`` files of the callers (``__pycache__``), or they keep the old formulas.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .ids import (
    LAW_BOUNDARY_LUBRICATION,
    LAW_CONSTANT_COULOMB,
    LAW_CONTINUOUS_COULOMB,
    LAW_STRIBECK,
)

__all__ = [
    "TWO_OVER_PI",
    "unpack",
    "lugre_g_and_slope",
    "lugre_g",
    "mu_and_slope",
    "smooth_sign",
    "signed_mu_and_slope",
    "mu_and_slope_array",
    "signed_mu_and_slope_array",
]

TWO_OVER_PI = 2.0 / math.pi


@njit(cache=True)
def unpack(law):
    """``(law_id, fp)`` of a law packed by :func:`cvt_fmu.friction.packing.law_array`."""
    return int(law[0]), law[1:]


@njit(cache=True)
def lugre_g_and_slope(fp, s):
    """LuGre's Stribeck curve ``g(s) = mu_c + (mu_s - mu_c) exp(-(s/v_s)^2)`` [-] and
    ``dg/ds`` [s/m] at slip speed ``s >= 0``."""
    mu_c, mu_s, v_s = fp[0], fp[1], fp[2]
    gauss = math.exp(-((s / v_s) ** 2))
    return mu_c + (mu_s - mu_c) * gauss, -2.0 * (mu_s - mu_c) * s / v_s**2 * gauss


@njit(cache=True)
def lugre_g(fp, s):
    """LuGre's Stribeck curve ``g(s)`` [-] that bounds the bristle force."""
    return lugre_g_and_slope(fp, s)[0]


@njit(cache=True)
def mu_and_slope(law_id, fp, s):
    """``(mu(s), dmu/ds)`` at slip speed ``s >= 0`` [m/s]: the laws of ``friction.laws``.

    LuGre gives its steady-state curve ``g(s) + sigma2 s``.
    """
    if law_id == LAW_CONSTANT_COULOMB:
        return fp[0], 0.0
    if law_id == LAW_CONTINUOUS_COULOMB:  # eq. 27
        mu0, a, b = fp[0], fp[1], fp[2]
        e = math.exp(-s / b)
        return a + (mu0 - a) * (1.0 - e), (mu0 - a) / b * e
    if law_id == LAW_BOUNDARY_LUBRICATION:  # Fig. 3.17a
        mu0, f_r, kappa, lam = fp[0], fp[1], fp[2], fp[3]
        e_k = math.exp(-kappa * s)
        e_l = math.exp(-lam * s)
        rise = 1.0 - e_k
        peak = 1.0 + (f_r - 1.0) * e_l
        return mu0 * rise * peak, mu0 * (kappa * e_k * peak - rise * lam * (f_r - 1.0) * e_l)
    if law_id == LAW_STRIBECK:  # Fig. 3.17b, with alpha2 |v|
        alpha0, alpha1, alpha2, v0 = fp[0], fp[1], fp[2], fp[3]
        gauss = math.exp(-((s / v0) ** 2))
        return alpha0 + alpha1 * gauss + alpha2 * s, -2.0 * alpha1 * s / v0**2 * gauss + alpha2
    g, dg = lugre_g_and_slope(fp, s)  # LAW_LUGRE
    sigma2 = fp[5]
    return g + sigma2 * s, dg + sigma2


@njit(cache=True)
def smooth_sign(v, lam):
    """Eq. 2's smoothed sign ``(2/pi) atan(lam v)`` in (-1, 1)."""
    return TWO_OVER_PI * math.atan(lam * v)


@njit(cache=True)
def signed_mu_and_slope(law_id, fp, v, lam):
    """``mu(|v|) sgn_s(v)`` with eq. 2's smoothed sign, and its derivative d/dv [s/m].

    The product rule, with ``d mu(|v|)/dv sgn_s(v) = mu'(|v|) |sgn_s(v)|``.
    """
    m, dm = mu_and_slope(law_id, fp, abs(v))
    sg = smooth_sign(v, lam)
    # the smoothed sign's slope in the reduced variators' order, not laws.py's
    # 2 lam / (pi (1 + (lam v)^2)), which the oscillator used: one of the two callers had
    # to move by rounding, and this way the powertrain demo stays bit-identical while the
    # oscillator's orbit does too (only its tangent map, its Lyapunov exponents, moves
    # by <= 2e-14 /s); laws.py's order would move the demo's UDDS figures by ~1e-14
    return m * sg, dm * abs(sg) + m * TWO_OVER_PI * lam / (1.0 + lam * lam * v * v)


@njit(cache=True)
def mu_and_slope_array(law_id, fp, v):
    """:func:`mu_and_slope` at ``|v|`` over an array, shape (n, 2) (for the tests)."""
    out = np.empty((v.shape[0], 2))
    for k in range(v.shape[0]):
        out[k, 0], out[k, 1] = mu_and_slope(law_id, fp, abs(v[k]))
    return out


@njit(cache=True)
def signed_mu_and_slope_array(law_id, fp, v, lam):
    """:func:`signed_mu_and_slope` over an array, shape (n, 2) (for the tests)."""
    out = np.empty((v.shape[0], 2))
    for k in range(v.shape[0]):
        out[k, 0], out[k, 1] = signed_mu_and_slope(law_id, fp, v[k], lam)
    return out
