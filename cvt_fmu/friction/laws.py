"""The friction laws, readable: frozen dataclasses evaluated with numpy (sections 3.5, 4.1).

Every law holds its parameters and offers one shared signature:

``law.mu(v_m_s)``
    the friction coefficient (a magnitude, >= 0) at the relative sliding speed
    ``v_m_s`` [m/s], vectorised over numpy arrays; even in ``v``.
``law.dmu_dv(v_m_s)``
    its analytic derivative d(mu)/dv [s/m]. The laws are even in ``v`` and built on
    ``|v|``, so at ``v = 0`` the two one-sided derivatives are opposite; there the
    symmetric value 0 is returned.
``law.with_kinetic_level(mu_level)``
    the same law shape with its kinetic (gross-slip) level set to ``mu_level``.

The force acts against the sliding direction: ``F_T = -mu(v) F_N sgn(v)``, with the
sign smoothed by :func:`smooth_sign` (eq. 2) where an ODE needs a smooth right-hand
side; :func:`signed_mu` composes the two.

The dynamic LuGre law (recommended in 6.2, ``LUGRE_FRICTION_MODEL`` in Appendix C)
carries a bristle state ``z``; :class:`LuGre` gives its state-space right-hand side
and an exact exponential update for a step at constant sliding speed, and its
``mu``/``dmu_dv`` are the steady-state (Stribeck) curve.

These are the reference forms. The compiled kernels evaluate the same formulas in
:mod:`cvt_fmu.friction.kernels`, ``tests/test_friction_kernels.py`` holds the two
together.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Protocol

import numpy as np

from ..errors import check_range

ArrayLike = float | np.ndarray

__all__ = [
    "FrictionLaw",
    "ConstantCoulomb",
    "ContinuousCoulomb",
    "BoundaryLubrication",
    "Stribeck",
    "LuGre",
    "smooth_sign",
    "smooth_sign_derivative",
    "signed_mu",
    "signed_mu_derivative",
    "GROSS_SLIP_SPEED_M_S",
    "gross_slip_mu",
    "KINETIC_LIMIT_SPEED_M_S",
    "kinetic_limit_mu",
]


class FrictionLaw(Protocol):
    """What every law offers: ``mu(v)`` and ``dmu_dv(v)`` over numpy arrays."""

    def mu(self, v_m_s: ArrayLike) -> np.ndarray: ...

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray: ...

    def with_kinetic_level(self, mu_level: float) -> FrictionLaw: ...


def _abs_and_sign(v_m_s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(v_m_s, dtype=float)
    return np.abs(v), np.sign(v)


@dataclass(frozen=True)
class ConstantCoulomb:
    """Classical Coulomb-Amontons friction, ``mu = mu0`` (eq. 1 in slip; chapter 4, case 1).

    Parameters
    ----------
    mu0
        Kinetic friction coefficient [-], in [0, 2].
    """

    mu0: float

    def __post_init__(self) -> None:
        check_range("mu0", self.mu0, low=0.0, high=2.0)

    def mu(self, v_m_s: ArrayLike) -> np.ndarray:
        return np.full_like(np.asarray(v_m_s, dtype=float), self.mu0)

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray:
        return np.zeros_like(np.asarray(v_m_s, dtype=float))

    def with_kinetic_level(self, mu_level: float) -> ConstantCoulomb:
        """The law at the constant level ``mu_level``."""
        return replace(self, mu0=mu_level)


@dataclass(frozen=True)
class ContinuousCoulomb:
    r"""Continuous Coulomb friction, eq. 27 (and Fig. 3.13).

    .. math:: \mu = a + (\mu_0 - a)\,(1 - e^{-|v|/b})

    The coefficient rises from the offset ``a`` at zero slip to the saturation
    ``mu0`` with the velocity scale ``b_m_s``: micro-slip below ``b``, gross slip above.

    Parameters
    ----------
    mu0
        Saturation (gross-slip) coefficient [-], in [0, 2].
    a
        Offset at zero slip [-], in [0, mu0].
    b_m_s
        Velocity scale of the rise [m/s], > 0.
    """

    mu0: float
    a: float
    b_m_s: float

    def __post_init__(self) -> None:
        check_range("mu0", self.mu0, low=0.0, high=2.0)
        check_range("a", self.a, low=0.0, high=self.mu0)
        check_range("b_m_s", self.b_m_s, low=0.0, low_inclusive=False, unit="m/s")

    def mu(self, v_m_s: ArrayLike) -> np.ndarray:
        s, _ = _abs_and_sign(v_m_s)
        return self.a + (self.mu0 - self.a) * (1.0 - np.exp(-s / self.b_m_s))

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray:
        s, sg = _abs_and_sign(v_m_s)
        return sg * (self.mu0 - self.a) / self.b_m_s * np.exp(-s / self.b_m_s)

    def with_kinetic_level(self, mu_level: float) -> ContinuousCoulomb:
        """Saturation ``mu_level``, the offset ``a`` scaled with it, the same ``b``."""
        return replace(self, mu0=mu_level, a=self.a * (mu_level / self.mu0))


@dataclass(frozen=True)
class BoundaryLubrication:
    r"""Boundary-lubrication ("analytical") friction, Fig. 3.17a.

    .. math:: \mu = \mu_0 (1 - e^{-\kappa |v|}) (1 + (f_r - 1) e^{-\bar\lambda |v|})

    Zero at zero slip, a stiction peak of about ``f_r mu0`` near ``|v| ~ 1/kappa``
    when ``kappa >> lambda``, then a Stribeck-like fall to ``mu0``.
    Chapter 4 writes the same law with ``b`` for ``kappa`` and ``a`` for ``lambda``.

    Parameters
    ----------
    mu0
        Kinetic coefficient at high slip [-], in [0, 2].
    f_r
        Static-to-kinetic factor [-], > 0.
    kappa_s_m
        Rising slope [s/m], > 0.
    lambda_s_m
        Stribeck decay rate [s/m], >= 0.
    """

    mu0: float
    f_r: float
    kappa_s_m: float
    lambda_s_m: float

    def __post_init__(self) -> None:
        check_range("mu0", self.mu0, low=0.0, high=2.0)
        check_range("f_r", self.f_r, low=0.0, high=100.0, low_inclusive=False)
        check_range("kappa_s_m", self.kappa_s_m, low=0.0, low_inclusive=False, unit="s/m")
        check_range("lambda_s_m", self.lambda_s_m, low=0.0, unit="s/m")

    def mu(self, v_m_s: ArrayLike) -> np.ndarray:
        s, _ = _abs_and_sign(v_m_s)
        rise = 1.0 - np.exp(-self.kappa_s_m * s)
        peak = 1.0 + (self.f_r - 1.0) * np.exp(-self.lambda_s_m * s)
        return self.mu0 * rise * peak

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray:
        s, sg = _abs_and_sign(v_m_s)
        e_k = np.exp(-self.kappa_s_m * s)
        e_l = np.exp(-self.lambda_s_m * s)
        rise, d_rise = 1.0 - e_k, self.kappa_s_m * e_k
        peak = 1.0 + (self.f_r - 1.0) * e_l
        d_peak = -self.lambda_s_m * (self.f_r - 1.0) * e_l
        return sg * self.mu0 * (d_rise * peak + rise * d_peak)

    def with_kinetic_level(self, mu_level: float) -> BoundaryLubrication:
        """High-slip level ``mu_level``; ``f_r`` is a ratio and the slopes are speeds."""
        return replace(self, mu0=mu_level)


@dataclass(frozen=True)
class Stribeck:
    r"""Stribeck friction, Fig. 3.17b (Table 5.3, case 3).

    .. math:: \mu = \alpha_0 + \alpha_1 e^{-(v/v_0)^2} + \alpha_2 |v|

    The dissertation writes the viscous term as :math:`\alpha_2 v`; as a coefficient
    multiplying ``sgn(v)`` it must be even in ``v``, so ``|v|`` is used (docs/friction.md).

    Parameters
    ----------
    alpha0
        Coulomb level [-], in [0, 2].
    alpha1
        Stiction excess at zero slip [-], in [0, 2].
    alpha2_s_m
        Viscous slope [s/m], >= 0.
    v0_m_s
        Stribeck velocity [m/s], > 0.
    """

    alpha0: float
    alpha1: float
    alpha2_s_m: float
    v0_m_s: float

    def __post_init__(self) -> None:
        check_range("alpha0", self.alpha0, low=0.0, high=2.0)
        check_range("alpha1", self.alpha1, low=0.0, high=2.0)
        check_range("alpha2_s_m", self.alpha2_s_m, low=0.0, unit="s/m")
        check_range("v0_m_s", self.v0_m_s, low=0.0, low_inclusive=False, unit="m/s")

    def mu(self, v_m_s: ArrayLike) -> np.ndarray:
        s, _ = _abs_and_sign(v_m_s)
        return self.alpha0 + self.alpha1 * np.exp(-((s / self.v0_m_s) ** 2)) + self.alpha2_s_m * s

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray:
        v = np.asarray(v_m_s, dtype=float)
        gauss = np.exp(-((v / self.v0_m_s) ** 2))
        return -2.0 * self.alpha1 * v / self.v0_m_s**2 * gauss + self.alpha2_s_m * np.sign(v)

    def with_kinetic_level(self, mu_level: float) -> Stribeck:
        """Coulomb level ``alpha0 = mu_level``, the stiction and viscous terms scaled with
        it, the same Stribeck velocity."""
        s = mu_level / self.alpha0
        return replace(self, alpha0=mu_level, alpha1=self.alpha1 * s,
                       alpha2_s_m=self.alpha2_s_m * s)


@dataclass(frozen=True)
class LuGre:
    r"""LuGre dynamic friction (Canudas de Wit et al. 1995), per unit normal force.

    .. math::
        \dot z = v - \sigma_0 \frac{|v|}{g(v)} z, \qquad
        g(v) = \mu_c + (\mu_s - \mu_c) e^{-(v/v_s)^2}, \qquad
        \mu_{dyn} = \sigma_0 z + \sigma_1 \dot z + \sigma_2 v

    ``z`` [m] is the mean bristle deflection; the friction force on the body is
    ``-mu_dyn F_N``. In steady sliding ``z = g(v) sgn(v) / sigma0`` and
    ``mu_dyn = (g(|v|) + sigma2 |v|) sgn(v)``: that magnitude is :meth:`mu`.

    Parameters
    ----------
    mu_c
        Coulomb level [-], in (0, 2].
    mu_s
        Static level [-], in [mu_c, 2].
    v_s_m_s
        Stribeck velocity [m/s], > 0.
    sigma0_per_m
        Bristle stiffness per unit normal force [1/m], > 0.
    sigma1_s_per_m
        Bristle damping per unit normal force [s/m], >= 0.
    sigma2_s_per_m
        Viscous coefficient per unit normal force [s/m], >= 0.
    """

    mu_c: float
    mu_s: float
    v_s_m_s: float
    sigma0_per_m: float
    sigma1_s_per_m: float
    sigma2_s_per_m: float

    def __post_init__(self) -> None:
        # g(v) >= mu_c divides the bristle rate: a zero Coulomb level is no LuGre law
        check_range("mu_c", self.mu_c, low=0.0, high=2.0, low_inclusive=False)
        check_range("mu_s", self.mu_s, low=self.mu_c, high=2.0)
        check_range("v_s_m_s", self.v_s_m_s, low=0.0, low_inclusive=False, unit="m/s")
        check_range("sigma0_per_m", self.sigma0_per_m, low=0.0, low_inclusive=False, unit="1/m")
        check_range("sigma1_s_per_m", self.sigma1_s_per_m, low=0.0, unit="s/m")
        check_range("sigma2_s_per_m", self.sigma2_s_per_m, low=0.0, unit="s/m")

    def g(self, v_m_s: ArrayLike) -> np.ndarray:
        """The Stribeck curve g(v) [-] that bounds the bristle force."""
        v = np.asarray(v_m_s, dtype=float)
        return self.mu_c + (self.mu_s - self.mu_c) * np.exp(-((v / self.v_s_m_s) ** 2))

    def mu(self, v_m_s: ArrayLike) -> np.ndarray:
        s, _ = _abs_and_sign(v_m_s)
        return self.g(s) + self.sigma2_s_per_m * s

    def dmu_dv(self, v_m_s: ArrayLike) -> np.ndarray:
        v = np.asarray(v_m_s, dtype=float)
        dg = -2.0 * (self.mu_s - self.mu_c) * v / self.v_s_m_s**2 * np.exp(
            -((v / self.v_s_m_s) ** 2)
        )
        return dg + self.sigma2_s_per_m * np.sign(v)

    def with_kinetic_level(self, mu_level: float) -> LuGre:
        """Coulomb level ``mu_c = mu_level``, ``mu_s`` and the damping and viscous
        coefficients (per unit normal force) scaled with it; the bristle stiffness and the
        Stribeck velocity kept."""
        s = mu_level / self.mu_c
        return replace(self, mu_c=mu_level, mu_s=self.mu_s * s,
                       sigma1_s_per_m=self.sigma1_s_per_m * s,
                       sigma2_s_per_m=self.sigma2_s_per_m * s)

    # -- the state-space model ---------------------------------------------------------
    def z_dot(self, z_m: ArrayLike, v_m_s: ArrayLike) -> np.ndarray:
        """Bristle-state rate dz/dt [m/s] at deflection ``z_m`` and sliding speed ``v_m_s``."""
        v = np.asarray(v_m_s, dtype=float)
        return v - self.sigma0_per_m * np.abs(v) / self.g(v) * np.asarray(z_m, dtype=float)

    def dz_dot_dz(self, v_m_s: ArrayLike) -> np.ndarray:
        """Jacobian d(z_dot)/dz [1/s] (<= 0: the bristle state is stable)."""
        v = np.asarray(v_m_s, dtype=float)
        return -self.sigma0_per_m * np.abs(v) / self.g(v)

    def mu_dynamic(self, z_m: ArrayLike, v_m_s: ArrayLike) -> np.ndarray:
        """Signed dynamic coefficient ``sigma0 z + sigma1 z_dot + sigma2 v`` [-]."""
        v = np.asarray(v_m_s, dtype=float)
        z = np.asarray(z_m, dtype=float)
        return self.sigma0_per_m * z + self.sigma1_s_per_m * self.z_dot(z, v) + (
            self.sigma2_s_per_m * v
        )

    def z_steady(self, v_m_s: ArrayLike) -> np.ndarray:
        """Bristle deflection in steady sliding at ``v_m_s`` [m]."""
        v = np.asarray(v_m_s, dtype=float)
        return self.g(v) * np.sign(v) / self.sigma0_per_m

    def advance(self, z_m: ArrayLike, v_m_s: ArrayLike, dt_s: float) -> np.ndarray:
        """Exact bristle state after ``dt_s`` at constant sliding speed ``v_m_s``.

        ``z_dot`` is linear in ``z`` for fixed ``v``, so
        ``z(t+dt) = z + (z_ss - z) (1 - exp(-sigma0 |v| dt / g))`` (or ``z + v dt`` at
        ``v = 0``): unconditionally stable however stiff the bristles are, which lets
        a model with a coarse step carry a LuGre state per contact.
        """
        v = np.asarray(v_m_s, dtype=float)
        z = np.asarray(z_m, dtype=float)
        rate = self.sigma0_per_m * np.abs(v) / self.g(v)
        # the fraction of the way to steady state; expm1 keeps it exact for small
        # rate * dt, so a zero step returns z itself
        approach = -np.expm1(-rate * dt_s)
        z_ss = self.z_steady(v)
        return np.where(rate > 0.0, z + (z_ss - z) * approach, z + v * dt_s)


# -- the smoothed sign of eq. 2 -----------------------------------------------------------
def smooth_sign(v_m_s: ArrayLike, lambda_s_m: float) -> np.ndarray:
    """Smoothed sign, eq. 2: ``(2/pi) atan(lambda v)`` in (-1, 1)."""
    return (2.0 / np.pi) * np.arctan(lambda_s_m * np.asarray(v_m_s, dtype=float))


def smooth_sign_derivative(v_m_s: ArrayLike, lambda_s_m: float) -> np.ndarray:
    """d/dv of :func:`smooth_sign`: ``2 lambda / (pi (1 + lambda^2 v^2))`` [s/m]."""
    v = np.asarray(v_m_s, dtype=float)
    return 2.0 * lambda_s_m / (np.pi * (1.0 + (lambda_s_m * v) ** 2))


def signed_mu(law: FrictionLaw, v_m_s: ArrayLike, lambda_s_m: float) -> np.ndarray:
    """``mu(v) * smooth_sign(v)``: the coefficient with its direction, smooth in ``v``.

    The friction force on the sliding body is ``-signed_mu(law, v, lam) * F_N``.
    """
    return law.mu(v_m_s) * smooth_sign(v_m_s, lambda_s_m)


def signed_mu_derivative(law: FrictionLaw, v_m_s: ArrayLike, lambda_s_m: float) -> np.ndarray:
    """d/dv of :func:`signed_mu` by the product rule (used by linearisations)."""
    return law.dmu_dv(v_m_s) * smooth_sign(v_m_s, lambda_s_m) + law.mu(
        v_m_s
    ) * smooth_sign_derivative(v_m_s, lambda_s_m)


# -- the named friction levels ------------------------------------------------------------
GROSS_SLIP_SPEED_M_S = 1.0
"""Slip speed [m/s] at which a law is read for its gross-slip level (:func:`gross_slip_mu`).

The kinetic level a belt or chain that has broken away sees: past every preset's
micro-slip rise (continuous Coulomb reads ``mu0`` to ``exp(-10)`` or closer) and past the
stiction peaks of boundary lubrication (at ``|v| ~ 1/kappa``, 4-10 mm/s for the CVT
presets), on the falling branch. Laws that fall slowly keep part of their excess here:
Table 5.3 case 2 +0.3 %, Appendix A models 2 and 3 +1.6 % and +4.1 %, Table 5.3 case 3
(Stribeck velocity 0.8 m/s) +8.8 % over ``alpha0``. The reduced variators' clamping and
torque-ratio relations, the multibody chain's ``mu_sat`` and the characterisation's
capacity formula all read the law at this one speed, so that they compare like with
like."""

KINETIC_LIMIT_SPEED_M_S = 10.0
"""Slip speed [m/s] at which a law is read for its kinetic limit (:func:`kinetic_limit_mu`).

Ten times :data:`GROSS_SLIP_SPEED_M_S`, where Appendix A's slowly falling element-pulley
laws have lost their stiction excess as well (decay rates ``lambda = 4`` and ``2 s/m`` in
models 2 and 3): all three read ``mu0 = 0.25`` to 6e-10 here, against 0.2539 and 0.2602
at 1 m/s. Laws with a viscous term do not settle (``alpha2 |v|``: Table 5.3 case 3 reads
0.26 here); the transient belt, the one user, takes Appendix A's laws only."""


@lru_cache(maxsize=64)
def gross_slip_mu(law: FrictionLaw) -> float:
    """The coefficient in established gross slip: the law at :data:`GROSS_SLIP_SPEED_M_S`.

    For continuous Coulomb this is its saturation ``mu0``; for laws with a stiction peak it
    is the kinetic level past the peak. A belt that has broken away keeps slipping unless
    the torque is below this level, so the reduced variators' clamping helper and torque
    ratio ``lambda``, the multibody chain's ``mu_sat`` and the characterisation's capacity
    formula all use it.
    """
    return float(law.mu(GROSS_SLIP_SPEED_M_S))


def kinetic_limit_mu(law: FrictionLaw) -> float:
    """The law's kinetic level with any stiction excess decayed: the law at
    :data:`KINETIC_LIMIT_SPEED_M_S`.

    The transient belt's operating point (``cvt_fmu.belt.operating_point``) has always
    taken its steady gross-slip capacity (eqs. 28-29) with this level: ``mu0`` of Appendix
    A's element-pulley laws, where :func:`gross_slip_mu` would carry 1.6 % (model 2) and
    4.1 % (model 3) of their stiction excess. Kept apart from :func:`gross_slip_mu` so that
    the belt's capacities stay what they were.
    """
    return float(law.mu(KINETIC_LIMIT_SPEED_M_S))
