r"""The pulley: sheave deformation after Sferra et al. (Srivastava 2006, eqs. 18-23) and
the torque a clamped pulley carries at gross slip (:func:`torque_capacity_Nm`).

The clamping forces bend the conical sheaves open: the half-sheave (groove) angle
varies sinusoidally around the wrap and the belt, axially rigid, sits at a radius
``R`` that differs from the radius ``r`` it would have on rigid sheaves.

.. math::
    \beta = \beta_0 + \frac{\Delta}{2}\sin(\theta - \theta_c + \pi/2)      \qquad (18)

    R \tan\beta = r\,(\tan\beta_0 - \tan(\beta - \beta_0))                  \qquad (19)

    \Delta = \frac{4.5\times10^{-5}\,\tau}{(r/r')^{0.55}}, \quad
    \theta_c = \frac{\pi}{3}\frac{r}{r'} + \frac{23\pi}{180}               \qquad (20)

    R = r\,(1 - \Delta K \sin(\theta - \theta_c + \pi/2)), \quad
    K = \frac{1 + \cos^2\beta_0}{\sin 2\beta_0}                             \qquad (22)

``theta`` is the angular position of the belt element measured from the pulley inlet,
``theta_c`` the centre of the wedge expansion (by eq. 18 the half-sheave angle is
largest and ``R`` smallest there; 5.3's text calls it the minimum of the sheave angle,
docs/belt.md), ``Delta`` the peak-to-peak variation of the half-sheave angle [rad].

Every function is plain float math (``math`` only), so that ``numba.njit`` compiles each
of them unchanged; they are equally valid on numpy arrays where noted. Eq. 22's ``K``
(:func:`radius_sensitivity`) and eq. 20's ``Delta`` (:func:`deformation_amplitude_rad`)
are written once and called by the functions that need them: both are marked with
numba's ``register_jitable``, so a compiled caller compiles them in.
``delta_rad = 0`` switches the deformation off: then ``beta = beta0`` and ``R = r``
exactly.

Choices (docs/belt.md): eq. 23 writes the rate of ``R`` with the pulley speed ``omega``
and ``R`` where the exact derivative of eq. 22 has the element's angular speed
``theta_dot`` and ``r``; :func:`deformed_pitch_radius_rate_m_s` is the exact
derivative of eq. 22 (it also carries the rates of ``Delta`` and ``theta_c`` when the
radii change); :func:`eq23_pitch_radius_rate_m_s` is eq. 23 as printed.
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

__all__ = [
    "SFERRA_DELTA_COEFF_RAD_PER_NM",
    "SFERRA_RATIO_EXPONENT",
    "sheave_deflection",
    "sheave_deflection_rate",
    "half_sheave_angle_rad",
    "axial_opening_m",
    "deformation_amplitude_rad",
    "deformation_amplitude_rate_rad_s",
    "wedge_centre_rad",
    "wedge_centre_rate_rad_s",
    "torque_capacity_Nm",
    "radius_sensitivity",
    "deformed_pitch_radius_m",
    "deformed_pitch_radius_exact_m",
    "deformed_pitch_radius_rate_m_s",
    "eq23_pitch_radius_rate_m_s",
]

SFERRA_DELTA_COEFF_RAD_PER_NM = 0.000045
"""Sferra's torque coefficient of eq. 20 [rad/(N.m)]."""

SFERRA_RATIO_EXPONENT = 0.55
"""Sferra's exponent of the radius ratio in eq. 20 [-]."""


def sheave_deflection(theta_rad: float, theta_c_rad: float, delta_max_rad: float) -> float:
    r"""Variation of the half-sheave angle ``beta - beta0`` [rad], eq. 18.

    .. math:: \beta - \beta_0 = \frac{\Delta}{2}\sin(\theta - \theta_c + \pi/2)
              = \frac{\Delta}{2}\cos(\theta - \theta_c)

    Parameters
    ----------
    theta_rad
        Angular position of the element from the pulley inlet [rad].
    theta_c_rad
        Centre of the wedge expansion, eq. 20 [rad].
    delta_max_rad
        Peak-to-peak amplitude ``Delta`` of the groove-angle variation [rad].
    """
    return 0.5 * delta_max_rad * math.cos(theta_rad - theta_c_rad)


def sheave_deflection_rate(
    theta_rad: float,
    theta_dot_rad_s: float,
    theta_c_rad: float,
    delta_max_rad: float,
    theta_c_dot_rad_s: float = 0.0,
    delta_dot_rad_s: float = 0.0,
) -> float:
    """Time derivative of :func:`sheave_deflection` along the element's path [rad/s]."""
    phase = theta_rad - theta_c_rad
    return 0.5 * (
        delta_dot_rad_s * math.cos(phase)
        - delta_max_rad * math.sin(phase) * (theta_dot_rad_s - theta_c_dot_rad_s)
    )


def half_sheave_angle_rad(
    theta_rad: float, theta_c_rad: float, delta_max_rad: float, beta0_rad: float
) -> float:
    """Local half-sheave angle ``beta`` [rad] on the deformed pulley, eq. 18."""
    return beta0_rad + 0.5 * delta_max_rad * math.cos(theta_rad - theta_c_rad)


def axial_opening_m(
    r_m: float, theta_rad: float, theta_c_rad: float, delta_max_rad: float
) -> float:
    """Local axial opening ``u = 2 r tan(beta - beta0)`` of the groove [m], eq. 18."""
    return 2.0 * r_m * math.tan(0.5 * delta_max_rad * math.cos(theta_rad - theta_c_rad))


@register_jitable
def deformation_amplitude_rad(torque_Nm: float, r_m: float, r_other_m: float) -> float:
    """Sferra's amplitude ``Delta`` [rad] of the groove-angle variation, eq. 20.

    ``Delta = 4.5e-5 tau / (r / r')^0.55`` with ``tau`` in N.m, ``r`` the radius on this
    pulley and ``r'`` on the other. For the driven pulley the project uses the driven
    pulley's torque and ``r' / r`` (docs/belt.md): the correlation is written for the
    driver only.
    """
    return SFERRA_DELTA_COEFF_RAD_PER_NM * abs(torque_Nm) / (r_m / r_other_m) ** (
        SFERRA_RATIO_EXPONENT
    )


def deformation_amplitude_rate_rad_s(
    torque_Nm: float, r_m: float, r_other_m: float, r_dot_m_s: float, r_other_dot_m_s: float
) -> float:
    """Time derivative of :func:`deformation_amplitude_rad` at constant torque [rad/s]."""
    delta = deformation_amplitude_rad(torque_Nm, r_m, r_other_m)
    return -SFERRA_RATIO_EXPONENT * delta * (r_dot_m_s / r_m - r_other_dot_m_s / r_other_m)


def wedge_centre_rad(r_m: float, r_other_m: float) -> float:
    """Centre ``theta_c`` [rad] of the wedge expansion, from the inlet, eq. 20."""
    return math.pi / 3.0 * r_m / r_other_m + 23.0 * math.pi / 180.0


def wedge_centre_rate_rad_s(
    r_m: float, r_other_m: float, r_dot_m_s: float, r_other_dot_m_s: float
) -> float:
    """Time derivative of :func:`wedge_centre_rad` [rad/s]."""
    ratio = r_m / r_other_m
    return math.pi / 3.0 * ratio * (r_dot_m_s / r_m - r_other_dot_m_s / r_other_m)


def torque_capacity_Nm(
    clamping_force_N: float, radius_m: float, mu: float, half_sheave_angle_rad: float
) -> float:
    """Torque a pulley clamped with ``F`` carries at radius ``r`` in gross slip [N.m].

    ``T = 2 mu F r / cos(beta)``: the belt presses on both sheaves with the normal force
    ``F / cos(beta)`` each (no friction in the axial balance at gross slip, where the
    friction is tangential), and each sheave carries ``mu N`` at radius ``r``. It is the
    steady limit of eqs. 28-29: with the element sliding purely tangentially (``psi =
    -pi/2``, so ``beta_s = 0``) and no radial motion, eq. 29 gives ``2 N_dot alpha /
    theta_dot = tau / (mu R)`` and eq. 28 ``F_z = tau cos(beta) / (2 mu R)``.

    Parameters
    ----------
    clamping_force_N
        Axial clamping force ``F`` [N].
    radius_m
        Running radius ``r`` [m].
    mu
        Friction coefficient at gross slip [-].
    half_sheave_angle_rad
        Half sheave angle ``beta`` [rad].
    """
    return 2.0 * mu * clamping_force_N * radius_m / math.cos(half_sheave_angle_rad)


@register_jitable
def radius_sensitivity(beta0_rad: float) -> float:
    """``K = (1 + cos^2 beta0) / sin(2 beta0)`` of eqs. 22-23 [-].

    Appendix A's ``const1 = (1 + cos^2) / (sin cos)`` is ``2 K``: it multiplies
    ``Delta / 2``.
    """
    return (1.0 + math.cos(beta0_rad) ** 2) / math.sin(2.0 * beta0_rad)


def deformed_pitch_radius_m(
    r_m: float, theta_rad: float, theta_c_rad: float, delta_max_rad: float, beta0_rad: float
) -> float:
    """Belt pitch radius ``R`` [m] on the deformed sheave, linearised eq. 22."""
    k = radius_sensitivity(beta0_rad)
    phase = theta_rad - theta_c_rad
    return r_m * (1.0 - delta_max_rad * k * math.cos(phase))


def deformed_pitch_radius_exact_m(
    r_m: float, theta_rad: float, theta_c_rad: float, delta_max_rad: float, beta0_rad: float
) -> float:
    """Belt pitch radius ``R`` [m] from eq. 19 without the small-``Delta`` expansion."""
    eps = 0.5 * delta_max_rad * math.cos(theta_rad - theta_c_rad)
    return r_m * (math.tan(beta0_rad) - math.tan(eps)) / math.tan(beta0_rad + eps)


def deformed_pitch_radius_rate_m_s(
    r_m: float,
    r_dot_m_s: float,
    theta_rad: float,
    theta_dot_rad_s: float,
    theta_c_rad: float,
    delta_max_rad: float,
    beta0_rad: float,
    theta_c_dot_rad_s: float = 0.0,
    delta_dot_rad_s: float = 0.0,
) -> float:
    """Exact time derivative of eq. 22 along the element's path [m/s] (cf. eq. 23).

    ``R_dot = r_dot (1 - Delta K cos(phase)) - r K (Delta_dot cos(phase)
    - Delta sin(phase) (theta_dot - theta_c_dot))`` with ``phase = theta - theta_c``.
    """
    k = radius_sensitivity(beta0_rad)
    phase = theta_rad - theta_c_rad
    c, s = math.cos(phase), math.sin(phase)
    d_shape = delta_dot_rad_s * c - delta_max_rad * s * (theta_dot_rad_s - theta_c_dot_rad_s)
    return r_dot_m_s * (1.0 - delta_max_rad * k * c) - r_m * k * d_shape


def eq23_pitch_radius_rate_m_s(
    big_r_m: float,
    r_m: float,
    r_dot_m_s: float,
    omega_rad_s: float,
    theta_rad: float,
    theta_c_rad: float,
    delta_max_rad: float,
    beta0_rad: float,
) -> float:
    """Eq. 23 as printed: ``R r_dot / r - omega R Delta K cos(theta - theta_c + pi/2)``."""
    k = radius_sensitivity(beta0_rad)
    return big_r_m * r_dot_m_s / r_m - omega_rad_s * big_r_m * delta_max_rad * k * math.cos(
        theta_rad - theta_c_rad + 0.5 * math.pi
    )
