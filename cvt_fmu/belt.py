r"""Transient metal V-belt CVT: one belt element's pass through both pulleys (3.2, 3.3).

Loading scenario (b) of 3.2.5: the primary (the dissertation's driver) turns at a
constant speed against the input torque, a load torque acts on the secondary (the
driven pulley), whose speed follows eq. 38. The run follows one element from the inlets
and stops at an event: the element passes the exit of either pulley (``completed``), or
it leaves the groove, stops or the integration fails.

Parameters and inlet states name the pulleys ``_p`` and ``_s`` (:mod:`cvt_fmu.belt_params`);
the outputs keep the dissertation's words, which the command line and the figures print:
the signals carry a "2" where it primes a quantity (``r2_m`` is ``r'``, :data:`SIGNAL_UNITS`),
and the events and summaries say "driver" and "driven".

Models (Appendix A):

1. impending band slip, element-pulley friction continuous Coulomb (eq. 27);
2. the same with boundary-lubrication friction;
3. band-pack slip (3.3): the band has its own radius ``R_b`` and angle ``gamma``,
   tied to the element by the holonomic constraint eq. 47, with band-element
   friction by the relative velocity eq. 48.

The friction laws are arguments (any law of :mod:`cvt_fmu.friction`). Two settings
of :class:`BeltCvtParameters` depart from the printed equations, both off by default
(docs/belt.md): ``unilateral_forces`` keeps ``T`` and ``Q`` from changing sign (the
assumption of 3.2.2 and 3.3.1), ``tangential_rates="material"`` negates the printed
tangential rates of ``T`` and ``Q``.

State (per pulley, eqs. 29-38 and 50-52): the element radius ``r`` on the rigid
sheave and (primary only) its rate, the angle ``theta`` and its rate, band tension
``T``, element compression ``Q``, and the integrated band-element and sheave normal
forces ``F`` and ``N``; the secondary's speed ``omega'``; in model 3 also ``R_b``,
``gamma``, ``gamma_dot`` per pulley. The element's true pitch radius ``R`` on the
deformed sheave is ``r`` mapped by Sferra's eq. 22 (:mod:`cvt_fmu.pulley`); the
equations of motion are written for ``R``, and the belt-length coupling (eqs. 10,
31) for the rigid-sheave radii ``r``, ``r'`` (docs/belt.md). With the deformation
off, ``R = r`` exactly.

Regularisation (docs/belt.md): the direction ``psi`` of the relative velocity is
taken from ``(R_dot, R omega_s) / sqrt(R_dot^2 + R^2 omega_s^2 + v_eps^2)``; the true
sliding speed ``v_s = R_dot sqrt(sec^2 psi + tan^2 beta)`` is evaluated in the
equivalent non-singular form ``sqrt(R_dot^2 sec^2 beta + R^2 omega_s^2)``; the
divisions by ``mu cos(beta_s) sin(psi)`` (eq. 29) and by the wedge factor of the
normal equation use ``x / (x^2 + eps^2)``. Where these floors act, the primary's
torque balance is not met exactly; the result carries the residual.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from dataclasses import replace as _replace
from typing import Literal

import numpy as np
from scipy.integrate import solve_ivp

from . import friction as fr
from . import pulley
from .belt_params import (
    APPENDIX_A_INITIAL_CONDITIONS,
    APPENDIX_A_INPUT_DATA,
    DESIGN_VARIABLES_M,
    BeltCvtParameters,
    BeltInitialConditions,
    InletForces,
)
from .errors import ParameterError, check_range
from .geometry import (
    open_belt_length_m,
    primary_radius_m,
    primary_wrap_rate_rad_s,
    wrap_angles_rad,
)
from .results import SimulationResult

__all__ = [
    "BeltModel",
    "Regularisation",
    "BeltPassResult",
    "default_friction",
    "run_belt_pass",
    "InletObjective",
    "InletSolution",
    "inlet_objective",
    "solve_inlet_forces",
    "OperatingPoint",
    "operating_point",
    "SIGNAL_UNITS",
]

BeltModel = Literal[1, 2, 3]

# state indices: primary, secondary, band (model 3)
_R, _RD, _TH, _THD, _T, _Q, _F, _N = range(8)
_R2, _TH2, _THD2, _T2, _Q2, _F2, _N2, _W2 = range(8, 16)
_RB, _GA, _GAD, _RB2, _GA2, _GAD2 = range(16, 22)


@dataclass(frozen=True)
class Regularisation:
    """Floors that keep the equations finite where they are singular (docs/belt.md).

    Parameters
    ----------
    v_eps_m_s
        Speed floor in the direction of the relative velocity (``psi``) [m/s], > 0.
    torque_eps
        Floor of ``mu cos(beta_s) sin(psi)`` in eq. 29 [-], > 0.
    wedge_eps
        Floor of the wedge factor dividing the secondary's normal equation [-], > 0.
    band_sign_lambda_s_m
        Slope of the smoothed sign of the band-element velocity (model 3) [s/m], > 0.
    unilateral_eps_N
        Only with ``BeltCvtParameters.unilateral_forces``: below this force a falling
        ``T`` or ``Q`` has its rate scaled by the smooth step ``x^2 (3 - 2x)``,
        ``x = force / eps``, so that it approaches zero and never crosses it [N], > 0.
    """

    v_eps_m_s: float = 1e-4
    torque_eps: float = 1e-3
    wedge_eps: float = 1e-3
    band_sign_lambda_s_m: float = 1e4
    unilateral_eps_N: float = 10.0

    def __post_init__(self) -> None:
        check_range("v_eps_m_s", self.v_eps_m_s, low=0.0, low_inclusive=False, high=1.0)
        check_range("torque_eps", self.torque_eps, low=0.0, low_inclusive=False, high=0.5)
        check_range("wedge_eps", self.wedge_eps, low=0.0, low_inclusive=False, high=0.5)
        check_range("band_sign_lambda_s_m", self.band_sign_lambda_s_m, low=0.0,
                    low_inclusive=False)
        check_range("unilateral_eps_N", self.unilateral_eps_N, low=0.0, low_inclusive=False,
                    high=1000.0, unit="N")


SIGNAL_UNITS: dict[str, str] = {
    "r_m": "m", "r2_m": "m",
    "R_m": "m", "R2_m": "m", "R_band_m": "m", "R_band2_m": "m",
    "R_dot_m_s": "m/s", "R2_dot_m_s": "m/s",
    "theta_rad": "rad", "theta2_rad": "rad", "gamma_rad": "rad", "gamma2_rad": "rad",
    "theta_dot_rad_s": "rad/s", "theta2_dot_rad_s": "rad/s",
    "gamma_dot_rad_s": "rad/s", "gamma2_dot_rad_s": "rad/s",
    "omega_rad_s": "rad/s", "omega2_rad_s": "rad/s",
    "element_speed_m_s": "m/s", "element2_speed_m_s": "m/s",
    "band_speed_m_s": "m/s", "band2_speed_m_s": "m/s",
    "T_N": "N", "Q_N": "N", "F_N": "N", "N_N": "N",
    "T2_N": "N", "Q2_N": "N", "F2_N": "N", "N2_N": "N",
    "beta_rad": "rad", "beta2_rad": "rad", "delta_rad": "rad", "delta2_rad": "rad",
    "axial_force_N": "N", "axial_force2_N": "N",
    "v_rel_radial_m_s": "m/s", "v_rel_tangential_m_s": "m/s",
    "v_rel2_radial_m_s": "m/s", "v_rel2_tangential_m_s": "m/s",
    "v_slide_m_s": "m/s", "v_slide2_m_s": "m/s",
    "v_band_element_m_s": "m/s", "v_band_element2_m_s": "m/s",
    "mu_b": "1", "mu_b2": "1", "mu_a": "1", "mu_a2": "1",
    "friction_tangential_N_per_rad": "N/rad", "friction_radial_N_per_rad": "N/rad",
    "friction2_tangential_N_per_rad": "N/rad", "friction2_radial_N_per_rad": "N/rad",
    "band_friction_N_per_rad": "N/rad", "band_friction2_N_per_rad": "N/rad",
    "wedge_force_N_per_rad": "N/rad", "wedge_force2_N_per_rad": "N/rad",
    "phi_rad": "rad", "phi2_rad": "rad",
    "accel_m_s2": "m/s^2", "accel2_m_s2": "m/s^2",
    "accel_centripetal_m_s2": "m/s^2", "accel2_centripetal_m_s2": "m/s^2",
    "driven_belt_torque_Nm": "N.m", "driver_torque_residual_Nm": "N.m",
    "belt_length_m": "m",
}
"""Every signal of a pass and its unit (the quantities Appendix D plots)."""

_SECONDARY_NAMES: dict[str, str] = {
    "r_m": "r2_m", "R_m": "R2_m", "R_band_m": "R_band2_m", "R_dot_m_s": "R2_dot_m_s",
    "theta_rad": "theta2_rad", "gamma_rad": "gamma2_rad",
    "theta_dot_rad_s": "theta2_dot_rad_s", "gamma_dot_rad_s": "gamma2_dot_rad_s",
    "omega_rad_s": "omega2_rad_s", "element_speed_m_s": "element2_speed_m_s",
    "band_speed_m_s": "band2_speed_m_s",
    "T_N": "T2_N", "Q_N": "Q2_N", "F_N": "F2_N", "N_N": "N2_N",
    "beta_rad": "beta2_rad", "delta_rad": "delta2_rad", "axial_force_N": "axial_force2_N",
    "v_rel_radial_m_s": "v_rel2_radial_m_s", "v_rel_tangential_m_s": "v_rel2_tangential_m_s",
    "v_slide_m_s": "v_slide2_m_s", "v_band_element_m_s": "v_band_element2_m_s",
    "mu_b": "mu_b2", "mu_a": "mu_a2",
    "friction_tangential_N_per_rad": "friction2_tangential_N_per_rad",
    "friction_radial_N_per_rad": "friction2_radial_N_per_rad",
    "band_friction_N_per_rad": "band_friction2_N_per_rad",
    "wedge_force_N_per_rad": "wedge_force2_N_per_rad",
    "phi_rad": "phi2_rad", "accel_m_s2": "accel2_m_s2",
    "accel_centripetal_m_s2": "accel2_centripetal_m_s2",
}
"""A primary pulley's signal -> the secondary's (the dissertation's prime as a "2")."""
assert set(SIGNAL_UNITS) == (set(_SECONDARY_NAMES) | set(_SECONDARY_NAMES.values())
                             | {"driven_belt_torque_Nm", "driver_torque_residual_Nm",
                                "belt_length_m"})


def default_friction(model: BeltModel) -> tuple[object, object]:
    """Appendix A's (element-pulley, band-element) friction laws of ``model``."""
    if model == 1:
        return fr.APPENDIX_A_BELT_MODEL_1, fr.APPENDIX_A_BAND_ELEMENT_MODELS_1_2
    if model == 2:
        return fr.APPENDIX_A_BELT_MODEL_2, fr.APPENDIX_A_BAND_ELEMENT_MODELS_1_2
    if model == 3:
        return fr.APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY, fr.APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT
    raise ParameterError(f"model = {model!r} is not one of the belt models 1, 2, 3")


def _unilateral_rate(force: float, rate: float, eps: float) -> float:
    """Rate of a force that cannot change sign (a band cannot push, an element pull).

    A rising force, or one above ``eps``, keeps its rate; a falling one below ``eps``
    has it scaled by ``x^2 (3 - 2x)``, ``x = force/eps`` (continuous, and zero at zero
    force), so the force tends to zero and stays >= 0: the gaps between elements open
    instead (the inactive arc of 5.3).
    """
    if rate >= 0.0 or force >= eps:
        return rate
    if force <= 0.0:
        return 0.0
    x = force / eps
    return rate * x * x * (3.0 - 2.0 * x)


def _inv(x: float, eps: float) -> float:
    """Regularised reciprocal ``x / (x^2 + eps^2)``: ``1/x`` for ``|x| >> eps``."""
    return x / (x * x + eps * eps)


@dataclass
class _Sheave:
    """Deformed-sheave kinematics of the element on one pulley at one instant."""

    big_r: float
    big_r_dot: float
    g: float
    g_dot: float
    delta: float
    beta: float
    ddot_factor: float  # Delta K cos(phase), for g_ddot
    sdot_factor: float  # Delta K sin(phase)


@dataclass
class _Contact:
    """Element-pulley contact quantities (eqs. 8, 27, 1, 33)."""

    mu: float
    sin_psi: float
    cos_psi: float
    cos_bs: float
    sin_bs: float
    v_slide: float
    v_tan: float
    phi: float
    b1: float  # tangential wedge factor of eq. 33
    b2: float  # normal wedge factor of eq. 33


@dataclass
class _Side:
    """One pulley at one instant: what the belt torque and the signals need of it."""

    th: float
    th_dot: float
    th_ddot: float
    sh: _Sheave
    ct: _Contact
    big_r_ddot: float
    alpha: float  # wrap angle
    n_dot: float
    f_dot: float
    mu_a: float  # band-element friction (signed in model 3)
    v_be: float  # band-element slip, eq. 48 (0 in models 1, 2)


class _BeltRhs:
    """Right-hand side of the pass; :meth:`evaluate` also returns the derived signals."""

    def __init__(self, model, p, init, element_law, band_law, reg):
        self.model, self.p, self.reg = model, p, reg
        self.element_law, self.band_law = element_law, band_law
        self.sigma = p.band_density_kg_m + p.element_density_kg_m
        self.k_sens = pulley.radius_sensitivity(p.half_sheave_angle_rad)
        self.mu_a_impending = float(band_law.mu(0.0))
        omega2 = p.primary_speed_rad_s * init.r_p_m / init.r_s_m
        self.delta_offset = (0.0, 0.0)
        if p.deformation == "sferra_rate":
            d1 = pulley.deformation_amplitude_rad(p.input_torque_Nm, init.r_p_m, init.r_s_m)
            d2 = pulley.deformation_amplitude_rad(p.load_torque_Nm, init.r_s_m, init.r_p_m)
            self.delta_offset = (p.delta_init_rad - d1, p.delta_init_rad - d2)
        self.omega2_0 = omega2

    # -- pieces -------------------------------------------------------------------------
    def sheave(self, r, r_dot, th, th_dot, torque, r_o, r_o_dot, which) -> _Sheave:
        p = self.p
        if p.deformation == "off":
            return _Sheave(r, r_dot, 1.0, 0.0, 0.0, p.half_sheave_angle_rad, 0.0, 0.0)
        delta = pulley.deformation_amplitude_rad(torque, r, r_o) + self.delta_offset[which]
        d_dot = pulley.deformation_amplitude_rate_rad_s(torque, r, r_o, r_dot, r_o_dot)
        thc = pulley.wedge_centre_rad(r, r_o)
        thc_dot = pulley.wedge_centre_rate_rad_s(r, r_o, r_dot, r_o_dot)
        phase = th - thc
        c, s = math.cos(phase), math.sin(phase)
        k = self.k_sens
        g = 1.0 - delta * k * c
        g_dot = -k * (d_dot * c - delta * s * (th_dot - thc_dot))
        beta = p.half_sheave_angle_rad + 0.5 * delta * c
        return _Sheave(r * g, r_dot * g + r * g_dot, g, g_dot, delta, beta,
                       delta * k * c, delta * k * s)

    def contact(self, big_r, big_r_dot, th_dot, omega, beta) -> _Contact:
        v_tan = big_r * (th_dot - omega)
        v_norm = math.sqrt(big_r_dot**2 + v_tan**2 + self.reg.v_eps_m_s**2)
        sin_psi, cos_psi = v_tan / v_norm, big_r_dot / v_norm
        tan_b = math.tan(beta)
        # v_s = R_dot sqrt(sec^2 psi + tan^2 beta), written without the 1/cos(psi)
        v_slide = math.sqrt((big_r_dot / math.cos(beta)) ** 2 + v_tan**2)
        mu = float(self.element_law.mu(v_slide))
        tan_bs = tan_b * cos_psi
        cos_bs = 1.0 / math.sqrt(1.0 + tan_bs**2)
        sin_bs = tan_bs * cos_bs
        phi = big_r_dot / (big_r * th_dot)
        sb = math.sin(beta)
        b1 = phi * sb - mu * cos_bs * sin_psi - phi * mu * cos_bs * cos_psi
        b2 = sb - mu * cos_bs * cos_psi + phi * mu * cos_bs * sin_psi
        return _Contact(mu, sin_psi, cos_psi, cos_bs, sin_bs, v_slide, v_tan, phi, b1, b2)

    def band_kinematics(self, rb, ga, ga_dot, th, th_dot, big_r, big_r_dot):
        """Band radial rate from eq. 47 and its acceleration as ``c0 + c1 R_ddot``."""
        phi = big_r_dot / (big_r * th_dot)
        xi = ga - th + phi
        rb_dot = rb * ga_dot * xi
        ga_ddot = -rb_dot * ga_dot / rb
        c0 = rb_dot * ga_dot * xi + rb * ga_ddot * xi + rb * ga_dot * (ga_dot - th_dot)
        c1 = rb * ga_dot / (big_r * th_dot)
        v_be = (rb_dot * math.sin(xi) + rb * ga_dot * math.cos(xi)
                - big_r_dot * math.sin(phi) - big_r * th_dot * math.cos(phi))  # eq. 48
        return xi, rb_dot, ga_ddot, c0, c1, v_be

    def band_mu(self, v_be) -> float:
        return float(fr.signed_mu(self.band_law, v_be, self.reg.band_sign_lambda_s_m))

    def kinematics(self, r, r_dot, th, th_dot, torque, r_o, r_o_dot, which, omega):
        """The element on one pulley: its deformed sheave, ``theta_ddot = -R_dot theta_dot
        / R`` (eq. 30 / 34) and its contact with the pulley turning at ``omega``."""
        sh = self.sheave(r, r_dot, th, th_dot, torque, r_o, r_o_dot, which)
        th_ddot = -sh.big_r_dot * th_dot / sh.big_r
        return sh, th_ddot, self.contact(sh.big_r, sh.big_r_dot, th_dot, omega, sh.beta)

    def tangential_rates(self, tension, comp, f_dot, n_dot, mu_a, b1, big_r_dot, big_r_ddot,
                         rb_dot, rb_ddot):
        """``(T_dot, Q_dot)`` of one pulley from ``F_dot`` and ``N_dot``: eqs. 32a, 33a
        (primary) and 35a, 36a (secondary), or eqs. 50, 52 in model 3 (where the band's
        radial rate ``rb_dot`` and acceleration ``rb_ddot`` enter; unused otherwise), with
        the two settings that depart from the printed equations (docs/belt.md)."""
        p, sb_, se_ = self.p, self.p.band_density_kg_m, self.p.element_density_kg_m
        if self.model == 3:
            t_dot = -mu_a * f_dot - sb_ * rb_dot * rb_ddot
            q_dot = se_ * big_r_dot * big_r_ddot - mu_a * f_dot - 2.0 * n_dot * b1
        else:
            t_dot = mu_a * f_dot - sb_ * big_r_dot * big_r_ddot
            q_dot = mu_a * f_dot - 2.0 * n_dot * b1 + se_ * big_r_dot * big_r_ddot
        if p.tangential_rates == "material":  # docs/belt.md: the sign of the rates
            t_dot, q_dot = -t_dot, -q_dot
        if p.unilateral_forces:
            t_dot = _unilateral_rate(tension, t_dot, self.reg.unilateral_eps_N)
            q_dot = _unilateral_rate(comp, q_dot, self.reg.unilateral_eps_N)
        return t_dot, q_dot

    # -- the right-hand side ------------------------------------------------------------
    def evaluate(self, y: np.ndarray, extras: bool = False):
        p = self.p
        dy = np.zeros_like(y)
        r, r_dot, r2 = y[_R], y[_RD], y[_R2]
        d = p.centre_distance_m
        alpha, alpha2 = wrap_angles_rad(r, r2, d)
        r2_dot = -alpha * r_dot / alpha2  # eq. 31
        one = self._primary(y, dy, alpha, r2, r2_dot)
        # secondary radius from the belt length (eq. 31 and its derivative)
        alpha_dot = primary_wrap_rate_rad_s(r, r2, r_dot, r2_dot, d)
        r2_ddot = (-(alpha_dot * r_dot + alpha * dy[_RD]) / alpha2
                   - alpha * r_dot * alpha_dot / alpha2**2)
        two = self._secondary(y, dy, alpha2, r2_dot, r2_ddot)
        ct2 = two.ct
        belt_torque2 = (2.0 * ct2.mu * two.sh.big_r * ct2.cos_bs * ct2.sin_psi * two.n_dot
                        * alpha2 / two.th_dot)
        dy[_W2] = (-p.load_torque_Nm + belt_torque2) / p.J_secondary_kgm2  # eq. 38
        if not extras:
            return dy
        ct, big_r = one.ct, one.sh.big_r
        torque_residual = p.input_torque_Nm + 2.0 * ct.mu * big_r * ct.cos_bs * ct.sin_psi * (
            one.n_dot * alpha / one.th_dot)
        out = {
            **self._signals(y, one, True, p.primary_speed_rad_s),
            **self._signals(y, two, False, self.omega2_0),
            "driven_belt_torque_Nm": belt_torque2,
            "driver_torque_residual_Nm": torque_residual,
            "belt_length_m": open_belt_length_m(r, r2, d),
        }
        return dy, out

    def _primary(self, y, dy, alpha, r2, r2_dot) -> _Side:
        """The primary at its held speed; writes its rates into ``dy``.

        Eq. 29 gives ``N_dot`` from the torque balance; the summed normal equations of
        band and element (32b + 33b, or 50 + 52 with the band on eq. 47) give ``R_ddot``;
        then 32b (50) gives ``F_dot`` (docs/belt.md, "How the equations are solved").
        """
        p, reg, sb_, se_ = self.p, self.reg, self.p.band_density_kg_m, self.p.element_density_kg_m
        r, r_dot, th, th_dot = y[_R], y[_RD], y[_TH], y[_THD]
        tension, comp = y[_T], y[_Q]
        sh, th_ddot, ct = self.kinematics(r, r_dot, th, th_dot, p.input_torque_Nm, r2, r2_dot,
                                          0, p.primary_speed_rad_s)
        big_r, big_r_dot = sh.big_r, sh.big_r_dot
        torque_factor = ct.mu * ct.cos_bs * ct.sin_psi
        n_dot = -p.input_torque_Nm * th_dot / (2.0 * big_r * alpha) * _inv(
            torque_factor, reg.torque_eps)
        bracket_free = big_r**2 * th_dot**3 + big_r_dot**2 * th_dot
        if self.model == 3:
            rb, ga, ga_dot = y[_RB], y[_GA], y[_GAD]
            xi, rb_dot, ga_ddot, c0, c1, v_be = self.band_kinematics(
                rb, ga, ga_dot, th, th_dot, big_r, big_r_dot)
            band_free = rb**2 * ga_dot**3 + rb_dot**2 * ga_dot
            lhs = sb_ * rb * ga_dot * c1 + se_ * big_r * th_dot
            big_r_ddot = (se_ * bracket_free + sb_ * band_free - sb_ * rb * ga_dot * c0
                          - tension * ga_dot + comp * th_dot + 2.0 * n_dot * ct.b2) / lhs
            rb_ddot = c0 + c1 * big_r_ddot
            f_dot = tension * ga_dot - sb_ * (-rb * rb_ddot * ga_dot + band_free)
            mu_a = self.band_mu(v_be)
            dy[_RB], dy[_GA], dy[_GAD] = rb_dot, ga_dot, ga_ddot
        else:
            big_r_ddot = (big_r * th_dot**2 + big_r_dot**2 / big_r
                          - (tension - comp) / (self.sigma * big_r)
                          + 2.0 * n_dot * ct.b2 / (self.sigma * big_r * th_dot))
            f_dot = tension * th_dot - sb_ * (-big_r * big_r_ddot * th_dot + bracket_free)
            mu_a, v_be, rb_dot, rb_ddot = self.mu_a_impending, 0.0, 0.0, 0.0
        t_dot, q_dot = self.tangential_rates(tension, comp, f_dot, n_dot, mu_a, ct.b1,
                                             big_r_dot, big_r_ddot, rb_dot, rb_ddot)
        g_ddot = sh.ddot_factor * th_dot**2 + sh.sdot_factor * th_ddot
        r_ddot = (big_r_ddot - 2.0 * r_dot * sh.g_dot - r * g_ddot) / sh.g
        dy[_R], dy[_RD], dy[_TH], dy[_THD] = r_dot, r_ddot, th_dot, th_ddot
        dy[_T], dy[_Q], dy[_F], dy[_N] = t_dot, q_dot, f_dot, n_dot
        return _Side(th, th_dot, th_ddot, sh, ct, big_r_ddot, alpha, n_dot, f_dot, mu_a, v_be)

    def _secondary(self, y, dy, alpha2, r2_dot, r2_ddot) -> _Side:
        """The secondary, its radius set by the belt length; writes its rates into ``dy``.

        35b (50) gives ``F'_dot``, 36b (52) ``N'_dot`` (docs/belt.md).
        """
        p, reg, sb_, se_ = self.p, self.reg, self.p.band_density_kg_m, self.p.element_density_kg_m
        r, r_dot = y[_R], y[_RD]
        r2, th2, th2_dot, tension2, comp2 = y[_R2], y[_TH2], y[_THD2], y[_T2], y[_Q2]
        sh2, th2_ddot, ct2 = self.kinematics(r2, r2_dot, th2, th2_dot, p.load_torque_Nm, r,
                                             r_dot, 1, y[_W2])
        big_r2, big_r2_dot = sh2.big_r, sh2.big_r_dot
        g2_ddot = sh2.ddot_factor * th2_dot**2 + sh2.sdot_factor * th2_ddot
        big_r2_ddot = r2_ddot * sh2.g + 2.0 * r2_dot * sh2.g_dot + r2 * g2_ddot
        bracket2 = -big_r2 * big_r2_ddot * th2_dot + big_r2**2 * th2_dot**3 + (
            big_r2_dot**2 * th2_dot)
        if self.model == 3:
            rb2, ga2, ga2_dot = y[_RB2], y[_GA2], y[_GAD2]
            xi2, rb2_dot, ga2_ddot, c02, c12, v_be2 = self.band_kinematics(
                rb2, ga2, ga2_dot, th2, th2_dot, big_r2, big_r2_dot)
            rb2_ddot = c02 + c12 * big_r2_ddot
            # eq. 50 as on the primary, its bracket summed left to right (as it always was
            # here: a shared grouping would move the pass in the last bits)
            f2_dot = tension2 * ga2_dot - sb_ * (-rb2 * rb2_ddot * ga2_dot + rb2**2 * ga2_dot**3
                                                 + rb2_dot**2 * ga2_dot)
            mu_a2 = self.band_mu(v_be2)
            dy[_RB2], dy[_GA2], dy[_GAD2] = rb2_dot, ga2_dot, ga2_ddot
        else:
            f2_dot = tension2 * th2_dot - sb_ * bracket2  # eq. 35b
            mu_a2, v_be2, rb2_dot, rb2_ddot = self.mu_a_impending, 0.0, 0.0, 0.0
        n2_dot = (f2_dot - comp2 * th2_dot - se_ * bracket2) * 0.5 * _inv(
            ct2.b2, reg.wedge_eps)  # eq. 36, normal
        t2_dot, q2_dot = self.tangential_rates(tension2, comp2, f2_dot, n2_dot, mu_a2, ct2.b1,
                                               big_r2_dot, big_r2_ddot, rb2_dot, rb2_ddot)
        dy[_R2], dy[_TH2], dy[_THD2] = r2_dot, th2_dot, th2_ddot
        dy[_T2], dy[_Q2], dy[_F2], dy[_N2] = t2_dot, q2_dot, f2_dot, n2_dot
        return _Side(th2, th2_dot, th2_ddot, sh2, ct2, big_r2_ddot, alpha2, n2_dot, f2_dot,
                     mu_a2, v_be2)

    def _signals(self, y, s: _Side, first: bool, centripetal_speed: float) -> dict:
        """The signals of one pulley, the primary's if ``first`` (the secondary's carry a
        "2" where the dissertation primes them, :data:`_SECONDARY_NAMES`)."""
        big_r, big_r_dot, ct = s.sh.big_r, s.sh.big_r_dot, s.ct
        if self.model == 3:
            band = (y[_RB], y[_GAD], y[_GA]) if first else (y[_RB2], y[_GAD2], y[_GA2])
        else:
            band = (big_r, s.th_dot, s.th)
        omega = self.p.primary_speed_rad_s if first else y[_W2]
        radius, tension, comp, f, n = ((y[_R], y[_T], y[_Q], y[_F], y[_N]) if first
                                       else (y[_R2], y[_T2], y[_Q2], y[_F2], y[_N2]))
        sig = {
            "r_m": radius, "R_m": big_r, "R_band_m": band[0], "R_dot_m_s": big_r_dot,
            "theta_rad": s.th, "gamma_rad": band[2], "theta_dot_rad_s": s.th_dot,
            "gamma_dot_rad_s": band[1], "omega_rad_s": omega,
            "element_speed_m_s": math.hypot(big_r_dot, big_r * s.th_dot),
            "band_speed_m_s": band[0] * band[1],
            "T_N": tension, "Q_N": comp, "F_N": f, "N_N": n,
            "beta_rad": s.sh.beta, "delta_rad": s.sh.delta,
            "axial_force_N": s.n_dot * s.alpha / s.th_dot * (math.cos(s.sh.beta)
                                                             + ct.mu * ct.sin_bs),  # 28, 37
            "v_rel_radial_m_s": big_r_dot, "v_rel_tangential_m_s": ct.v_tan,
            "v_slide_m_s": ct.v_slide, "v_band_element_m_s": s.v_be,
            "mu_b": ct.mu, "mu_a": s.mu_a,
            "friction_tangential_N_per_rad": -2.0 * ct.mu * ct.cos_bs * ct.sin_psi * s.n_dot
            / s.th_dot,
            "friction_radial_N_per_rad": -2.0 * ct.mu * ct.cos_bs * ct.cos_psi * s.n_dot
            / s.th_dot,
            "band_friction_N_per_rad": s.mu_a * s.f_dot / s.th_dot,
            "wedge_force_N_per_rad": 2.0 * s.n_dot / s.th_dot,
            "phi_rad": ct.phi,
            "accel_m_s2": math.hypot(s.big_r_ddot - big_r * s.th_dot**2,
                                     big_r * s.th_ddot + 2.0 * big_r_dot * s.th_dot),
            "accel_centripetal_m_s2": big_r * centripetal_speed**2,
        }
        return sig if first else {_SECONDARY_NAMES[k]: v for k, v in sig.items()}


@dataclass
class BeltPassResult:
    """One pass of a belt element through the CVT.

    Attributes
    ----------
    result
        Time histories of :data:`SIGNAL_UNITS`' signals (a :class:`SimulationResult`).
    completed
        True when the element reached the exit of a pulley.
    exit_pulley
        ``"driver"`` or ``"driven"`` when completed, else None.
    end_reason
        Why the run ended (``"driver exit"``, ``"driven radius out of groove"``, ...).
    duration_s
        Simulated time of the pass [s].
    wall_time_s
        Wall-clock time of the integration [s].
    """

    result: SimulationResult
    completed: bool
    exit_pulley: str | None
    end_reason: str
    duration_s: float
    wall_time_s: float
    meta: dict = field(default_factory=dict)

    @property
    def max_axial_force_N(self) -> dict[str, float]:
        """Largest axial force over the pass on each pulley [N]."""
        return {
            "driver": float(np.max(self.result["axial_force_N"])),
            "driven": float(np.max(self.result["axial_force2_N"])),
        }

    def wrap_fraction(self) -> float:
        """Largest fraction of a wrap the element covered on either pulley [-]."""
        res = self.result
        a1 = res.meta["alpha_end_rad"]
        a2 = res.meta["alpha2_end_rad"]
        return max(res["theta_rad"][-1] / a1, res["theta2_rad"][-1] / a2)

    def summary(self) -> dict:
        """JSON-ready summary (what ``cvt-fmu belt-pass --json`` prints)."""
        res = self.result
        return {
            "model": self.meta.get("model"),
            "completed": self.completed,
            "exit_pulley": self.exit_pulley,
            "end_reason": self.end_reason,
            "duration_s": self.duration_s,
            "wall_time_s": self.wall_time_s,
            "max_axial_force_N": self.max_axial_force_N,
            "min_T_N": {"driver": float(res["T_N"].min()), "driven": float(res["T2_N"].min())},
            "min_Q_N": {"driver": float(res["Q_N"].min()), "driven": float(res["Q2_N"].min())},
            "omega2_end_rad_s": float(res["omega2_rad_s"][-1]),
            "inlet_forces_N": self.meta.get("inlet_forces_N"),
        }


def _initial_state(model, p: BeltCvtParameters, ic: BeltInitialConditions,
                   inlet: InletForces) -> np.ndarray:
    w = p.primary_speed_rad_s
    w2 = w * ic.r_p_m / ic.r_s_m
    y = np.zeros(22 if model == 3 else 16)
    y[_R], y[_RD], y[_TH] = ic.r_p_m, ic.r_p_dot_m_s, ic.theta_p_rad
    y[_THD] = ic.theta_dot_ratio * w
    y[_T], y[_Q] = inlet.tension_p_N, inlet.compression_p_N
    y[_F], y[_N] = ic.band_normal_force_p_N, ic.normal_force_p_N
    y[_R2], y[_TH2], y[_THD2] = ic.r_s_m, ic.theta_s_rad, ic.theta_dot_ratio * w2
    y[_T2], y[_Q2] = inlet.tension_s_N, inlet.compression_s_N
    y[_F2], y[_N2], y[_W2] = ic.band_normal_force_s_N, ic.normal_force_s_N, w2
    if model == 3:
        y[_RB], y[_GA], y[_GAD] = ic.band_r_p_m, ic.gamma_p_rad, ic.gamma_dot_ratio * w
        y[_RB2], y[_GA2], y[_GAD2] = ic.band_r_s_m, ic.gamma_s_rad, ic.gamma_dot_ratio * w2
    return y


def _events(rhs: _BeltRhs):
    p = rhs.p
    d = p.centre_distance_m

    def primary_exit(t, y):
        return y[_TH] - wrap_angles_rad(y[_R], y[_R2], d)[0]

    def secondary_exit(t, y):
        return y[_TH2] - wrap_angles_rad(y[_R], y[_R2], d)[1]

    def primary_groove(t, y):
        return min(y[_R] - p.min_radius_m, p.max_radius_m - y[_R])

    def secondary_groove(t, y):
        return min(y[_R2] - p.min_radius_m, p.max_radius_m - y[_R2])

    def element_stopped(t, y):
        return min(y[_THD], y[_THD2])

    names = ["driver exit", "driven exit", "driver radius out of groove",
             "driven radius out of groove", "element stopped"]
    funcs = [primary_exit, secondary_exit, primary_groove, secondary_groove, element_stopped]
    for i, f in enumerate(funcs):
        f.terminal = True
        f.direction = 1.0 if i < 2 else -1.0
    return funcs, names


def run_belt_pass(
    *,
    model: BeltModel = 1,
    params: BeltCvtParameters = APPENDIX_A_INPUT_DATA,
    initial: BeltInitialConditions = APPENDIX_A_INITIAL_CONDITIONS,
    inlet: InletForces = DESIGN_VARIABLES_M,
    element_law: object | None = None,
    band_law: object | None = None,
    regularisation: Regularisation = Regularisation(),
    t_max_s: float = 0.05,
    rtol: float = 1e-8,
    max_step_s: float = 1e-4,
) -> BeltPassResult:
    """Follow one element through the primary and secondary wraps (3.2.5 scenario (b); 3.3).

    Parameters
    ----------
    model
        1 (continuous Coulomb), 2 (boundary lubrication) or 3 (band-pack slip).
    params, initial, inlet
        Parameters, inlet kinematics and inlet forces (Appendix A presets).
    element_law, band_law
        Friction laws between element and pulley and between band and element
        (any law of :mod:`cvt_fmu.friction`); None takes Appendix A's for ``model``.
        Models 1 and 2 use the band law at zero slip (impending slip, mu_a).
    regularisation
        Floors of the singular terms.
    t_max_s
        Longest simulated pass [s], in (0, 1].
    rtol, max_step_s
        Integration tolerance and largest step (RK45).

    Returns
    -------
    BeltPassResult
    """
    if model not in (1, 2, 3):
        raise ParameterError(f"model = {model!r} is not one of the belt models 1, 2, 3")
    check_range("t_max_s", t_max_s, low=0.0, low_inclusive=False, high=1.0, unit="s")
    check_range("rtol", rtol, low=1e-13, high=1e-2)
    default_el, default_band = default_friction(model)
    rhs = _BeltRhs(model, params, initial, element_law or default_el,
                   band_law or default_band, regularisation)
    y0 = _initial_state(model, params, initial, inlet)
    events, names = _events(rhs)
    start = time.perf_counter()
    with np.errstate(all="ignore"):
        sol = solve_ivp(lambda t, y: rhs.evaluate(y), (0.0, t_max_s), y0, method="RK45",
                        rtol=rtol, atol=1e-9 * np.maximum(np.abs(y0), 1e-3),
                        max_step=max_step_s, events=events)
    wall = time.perf_counter() - start
    fired = [i for i, te in enumerate(sol.t_events) if len(te)]
    if sol.status == 1 and fired:
        end_reason = names[fired[0]]
    elif sol.status == 0:
        end_reason = "time limit"
    else:
        end_reason = f"integration failed: {sol.message}"
    completed = end_reason in ("driver exit", "driven exit")
    exit_pulley = end_reason.split()[0] if completed else None
    return _collect(rhs, sol, model, inlet, completed, exit_pulley, end_reason, wall)


def _collect(rhs, sol, model, inlet, completed, exit_pulley, end_reason, wall) -> BeltPassResult:
    rows = [rhs.evaluate(sol.y[:, i], extras=True)[1] for i in range(sol.t.size)]
    signals = {k: np.array([row[k] for row in rows], dtype=float) for k in SIGNAL_UNITS}
    a1, a2 = wrap_angles_rad(sol.y[_R, -1], sol.y[_R2, -1], rhs.p.centre_distance_m)
    meta = {"model": model, "completed": completed, "exit_pulley": exit_pulley,
            "end_reason": end_reason, "alpha_end_rad": a1, "alpha2_end_rad": a2,
            "inlet_forces_N": dict(zip(("T", "Q", "T2", "Q2"), inlet.as_tuple(), strict=True)),
            "n_rhs": int(sol.nfev), "J_secondary_kgm2": rhs.p.J_secondary_kgm2}
    result = SimulationResult(sol.t, signals, dict(SIGNAL_UNITS), meta)
    return BeltPassResult(result, completed, exit_pulley, end_reason, float(sol.t[-1]), wall,
                          meta)


# -- the inlet problem (Appendix B's GA, replaced by scipy) ---------------------------------
@dataclass(frozen=True)
class InletObjective:
    """Terms of the inlet-force objective of one pass (docs/belt.md).

    ``total = incomplete + negative_forces + load_mismatch (+ negative_wedge)``:

    incomplete
        0 when the element reached an exit, else ``10 + 10 (1 - wrap fraction)``.
    negative_forces
        Sum over ``T, Q, T', Q'`` of ``max(0, -min over the pass) / 1000 N``.
    load_mismatch
        ``load_error^2``, with ``load_error = (mean secondary belt torque - load torque) /
        load torque``: the secondary meets the load torque on average over the pass
        (its speed returns to its start). The signed ``load_error`` is the residual the
        least-squares shooting uses.
    negative_wedge
        Only with ``require_positive_wedge``: ``max(0, -min dN/dtheta) / 1000 N/rad``
        over both pulleys (the sheaves can only push).
    """

    incomplete: float
    negative_forces: float
    load_mismatch: float
    negative_wedge: float
    load_error: float = 0.0

    @property
    def total(self) -> float:
        return self.incomplete + self.negative_forces + self.load_mismatch + self.negative_wedge


def _mean_secondary_torque(passed: BeltPassResult, load_torque_Nm: float) -> float:
    """Time-mean torque of the belt on the secondary [N.m], exactly from eq. 38.

    ``I' omega'_dot = -tau_l + tau_belt`` integrates to ``mean(tau_belt) = tau_l +
    I' (omega'_end - omega'_0) / t_end``: smooth in the inlet forces, unlike a
    quadrature over the solver's adaptive samples.
    """
    res = passed.result
    t_end = res.time_s[-1]
    if t_end <= 0.0:
        return float(res["driven_belt_torque_Nm"][0])
    w2 = res["omega2_rad_s"]
    return float(load_torque_Nm + passed.meta["J_secondary_kgm2"] * (w2[-1] - w2[0]) / t_end)


def inlet_objective(passed: BeltPassResult, load_torque_Nm: float, *,
                    require_positive_wedge: bool = False) -> InletObjective:
    """Score one pass against the inlet problem's goals (see :class:`InletObjective`)."""
    res = passed.result
    incomplete = 0.0 if passed.completed else 10.0 + 10.0 * (1.0 - min(passed.wrap_fraction(), 1))
    negative = sum(max(0.0, -float(np.min(res[k]))) / 1000.0
                   for k in ("T_N", "Q_N", "T2_N", "Q2_N"))
    mean_torque = _mean_secondary_torque(passed, load_torque_Nm)
    load = max(load_torque_Nm, 1e-9)
    error = (mean_torque - load_torque_Nm) / load
    wedge = 0.0
    if require_positive_wedge:
        wmin = min(float(np.min(res["wedge_force_N_per_rad"])),
                   float(np.min(res["wedge_force2_N_per_rad"])))
        wedge = max(0.0, -wmin) / 1000.0
    return InletObjective(incomplete, float(negative), float(error**2), wedge, float(error))


@dataclass
class InletSolution:
    """What :func:`solve_inlet_forces` found.

    Attributes
    ----------
    inlet
        The best inlet forces.
    objective
        Its objective terms.
    n_passes
        Passes simulated.
    wall_time_s
        Wall-clock time of the search [s].
    method
        ``"differential_evolution"`` or ``"least_squares"``.
    """

    inlet: InletForces
    objective: InletObjective
    n_passes: int
    wall_time_s: float
    method: str


class _SearchBudgetSpent(Exception):
    pass


InletUnknown = Literal["tension_p_N", "compression_p_N", "tension_s_N", "compression_s_N"]
_INLET_NAMES = ("tension_p_N", "compression_p_N", "tension_s_N", "compression_s_N")


def solve_inlet_forces(
    *,
    model: BeltModel = 1,
    params: BeltCvtParameters = APPENDIX_A_INPUT_DATA,
    initial: BeltInitialConditions = APPENDIX_A_INITIAL_CONDITIONS,
    element_law: object | None = None,
    band_law: object | None = None,
    method: Literal["differential_evolution", "least_squares"] = "least_squares",
    unknowns: tuple[InletUnknown, ...] | None = None,
    bounds_N: tuple[float, float] = (0.0, 5000.0),
    start: InletForces = DESIGN_VARIABLES_M,
    require_positive_wedge: bool = False,
    time_budget_s: float = 100.0,
    seed: int = 0,
) -> InletSolution:
    """Inlet forces ``T, Q, T', Q'`` for a successful pass (replaces Appendix B's GA).

    Minimises :class:`InletObjective` over the forces named in ``unknowns`` (the others
    stay at ``start``), each within ``bounds_N``:

    ``"least_squares"`` (default unknowns: the secondary inlet tension ``T'`` alone;
    ``T, Q, T'`` for model 3)
        shooting from ``start`` with ``scipy.optimize.least_squares`` on the residuals
        ``[incomplete, negative_forces, load_error, negative_wedge]``; the primary's
        motion does not depend on the secondary's, so ``T'`` alone can close the
        load equation; passes at rtol 1e-7 keep the residual smooth.
    ``"differential_evolution"`` (default unknowns: all four)
        seeded global search of the box on the objective's total, passes at rtol 1e-5.

    The search stops when ``time_budget_s`` of wall time is spent and returns the best
    point so far; the returned objective is re-evaluated at the default tolerance.
    """
    check_range("time_budget_s", time_budget_s, low=0.0, low_inclusive=False, high=3600.0,
                unit="s")
    low, high = bounds_N
    check_range("bounds_N[0]", low, low=0.0, high=1e5, unit="N")
    check_range("bounds_N[1]", high, low=low, low_inclusive=False, high=1e5, unit="N")
    index = _unknown_index(method, model, unknowns)
    base = np.array(start.as_tuple())
    rtol_search = 1e-7 if method == "least_squares" else 1e-5
    t0 = time.perf_counter()
    best: dict = {"x": base.copy(), "f": math.inf}
    count = [0]

    def score(x) -> InletObjective:
        if time.perf_counter() - t0 > time_budget_s:
            raise _SearchBudgetSpent
        count[0] += 1
        full = base.copy()
        full[index] = np.clip(x, low, high)
        passed = run_belt_pass(model=model, params=params, initial=initial,
                               inlet=InletForces(*map(float, full)), element_law=element_law,
                               band_law=band_law, rtol=rtol_search, max_step_s=2e-4)
        obj = inlet_objective(passed, params.load_torque_Nm,
                              require_positive_wedge=require_positive_wedge)
        if obj.total < best["f"]:
            best["x"], best["f"] = full, obj.total
        return obj

    try:
        _search(method, score, np.clip(base[index], low, high), (low, high), seed)
    except _SearchBudgetSpent:
        pass
    inlet = InletForces(*map(float, best["x"]))
    final = run_belt_pass(model=model, params=params, initial=initial, inlet=inlet,
                          element_law=element_law, band_law=band_law)
    objective = inlet_objective(final, params.load_torque_Nm,
                                require_positive_wedge=require_positive_wedge)
    return InletSolution(inlet, objective, count[0], time.perf_counter() - t0, method)


def _unknown_index(method: str, model: BeltModel,
                   unknowns: tuple[InletUnknown, ...] | None) -> list[int]:
    """Positions in ``InletForces.as_tuple()`` of the forces :func:`solve_inlet_forces`
    searches (its defaults per method and model), or a ParameterError naming the valid."""
    if method not in ("differential_evolution", "least_squares"):
        raise ParameterError(f"method = {method!r}; valid: 'differential_evolution', "
                             "'least_squares'")
    if unknowns is None and method == "least_squares":
        # model 3's primary compression turns negative at design_variables.m's T, Q
        unknowns = ("tension_s_N",) if model != 3 else ("tension_p_N", "compression_p_N",
                                                        "tension_s_N")
    elif unknowns is None:
        unknowns = _INLET_NAMES
    bad = [u for u in unknowns if u not in _INLET_NAMES]
    if bad or not unknowns:
        raise ParameterError(f"unknowns = {unknowns!r}; valid names: {', '.join(_INLET_NAMES)}")
    return [_INLET_NAMES.index(u) for u in unknowns]


def _search(method: str, score, x0: np.ndarray, bounds: tuple[float, float], seed: int) -> None:
    """Run the search of :func:`solve_inlet_forces` on ``score`` (which keeps the best
    point and raises when the budget is spent) from ``x0`` within ``bounds``."""
    from scipy.optimize import differential_evolution, least_squares

    low, high = bounds
    if method == "differential_evolution":
        differential_evolution(lambda x: score(x).total, [(low, high)] * x0.size,
                               seed=seed, popsize=8, maxiter=200, tol=1e-6, polish=False,
                               init="sobol")
    else:
        def residuals(x):
            o = score(x)
            return [o.incomplete, o.negative_forces, o.load_error, o.negative_wedge]

        least_squares(residuals, x0, bounds=(low, high), x_scale=500.0, diff_step=1e-4,
                      xtol=1e-10, ftol=1e-10)


# -- for the reduced-order variator ----------------------------------------------------------
@dataclass(frozen=True)
class OperatingPoint:
    """Pass averages of the transient model at one ratio and torque (approximate).

    Attributes
    ----------
    ratio
        Geometric ratio ``r'/r`` at the inlets [-].
    torque_in_Nm, load_torque_Nm
        The torques the pass ran with [N.m].
    transmitted_torque_Nm
        Time-mean torque the belt put on the secondary (eq. 38's friction term) [N.m].
    F_p_N, F_s_N
        Time-means of the axial forces on the primary and the secondary, eqs. 28 and 37,
        over the pass [N].
    thrust_ratio
        ``F_p_N / F_s_N`` [-].
    slip
        ``1 - (omega' r') / (omega r)`` from pass-mean speeds and rigid-sheave radii [-].
    torque_capacity_Nm
        :func:`cvt_fmu.pulley.torque_capacity_Nm` of the secondary at ``clamping_force_N``
        (element-pulley ``mu`` at its gross-slip level) [N.m].
    completed
        Whether the pass reached an exit (the averages are over what was simulated).
    """

    ratio: float
    torque_in_Nm: float
    load_torque_Nm: float
    transmitted_torque_Nm: float
    F_p_N: float
    F_s_N: float
    thrust_ratio: float
    slip: float
    torque_capacity_Nm: float
    completed: bool


def operating_point(
    ratio: float,
    torque_in_Nm: float,
    clamping_force_N: float,
    *,
    model: BeltModel = 2,
    load_torque_Nm: float | None = None,
    inlet: InletForces | None = None,
    solve_inlet: bool = True,
    time_budget_s: float = 30.0,
    params: BeltCvtParameters = APPENDIX_A_INPUT_DATA,
) -> OperatingPoint:
    """One transient pass at geometric ratio ``r'/r`` and input torque, pass-averaged.

    What it computes: the belt length of Appendix A's starting geometry fixes ``r`` and
    ``r'`` for ``ratio``; the pass runs scenario (b) with ``torque_in_Nm`` on the
    primary and ``load_torque_Nm`` (default ``ratio * torque_in_Nm``, a lossless demand)
    on the secondary, from ``inlet`` (default design_variables.m scaled by
    ``torque_in_Nm / 200 N.m``); with ``solve_inlet`` the secondary's tension is first shot
    (:func:`solve_inlet_forces`, least squares, ~15 passes) so that the secondary
    meets the load on average. Axial forces are outputs of scenario (b), so
    ``clamping_force_N`` does not drive the pass: it only sets ``torque_capacity_Nm``.
    The averages are over one element's pass, not a steady state; see docs/belt.md.
    """
    check_range("ratio", ratio, low=0.3, high=3.0)
    check_range("torque_in_Nm", torque_in_Nm, low=0.0, high=5000.0, unit="N.m")
    check_range("clamping_force_N", clamping_force_N, low=0.0, high=1e6, unit="N")
    ic = APPENDIX_A_INITIAL_CONDITIONS
    length = open_belt_length_m(ic.r_p_m, ic.r_s_m, params.centre_distance_m)
    r = primary_radius_m(ratio, length, params.centre_distance_m)
    r2 = ratio * r
    band_gap = ic.band_r_p_m - ic.r_p_m
    initial = _replace(ic, r_p_m=r, r_s_m=r2, band_r_p_m=r + band_gap, band_r_s_m=r2 + band_gap)
    load = ratio * torque_in_Nm if load_torque_Nm is None else load_torque_Nm
    p = _replace(params, input_torque_Nm=torque_in_Nm, load_torque_Nm=load)
    if inlet is None:
        scale = max(torque_in_Nm, 1.0) / 200.0
        inlet = InletForces(*(min(scale * f, 1e5) for f in DESIGN_VARIABLES_M.as_tuple()))
    if solve_inlet:
        inlet = solve_inlet_forces(model=model, params=p, initial=initial, start=inlet,
                                   bounds_N=(0.0, 20000.0), time_budget_s=time_budget_s).inlet
    passed = run_belt_pass(model=model, params=p, initial=initial, inlet=inlet,
                           rtol=1e-6, max_step_s=2e-4)
    res = passed.result
    t = res.time_s

    def mean(name):
        return float(np.trapezoid(res[name], t) / t[-1]) if t[-1] > 0 else float(res[name][0])

    fp, fs = mean("axial_force_N"), mean("axial_force2_N")
    slip = 1.0 - mean("omega2_rad_s") * mean("r2_m") / (p.primary_speed_rad_s * mean("r_m"))
    element_law, _ = default_friction(model)
    mu_gross = fr.kinetic_limit_mu(element_law)
    capacity = pulley.torque_capacity_Nm(clamping_force_N, r2, mu_gross, p.half_sheave_angle_rad)
    transmitted = float(_mean_secondary_torque(passed, load))
    return OperatingPoint(ratio, torque_in_Nm, load, transmitted, fp, fs,
                          fp / fs if fs != 0 else math.inf, slip, capacity, passed.completed)
