"""The one packing of the chain's parameters and inputs into the compiled step's arrays.

Numba takes no dataclasses: :func:`parameter_vector` lays a
:class:`~cvt_fmu.chain.params.ChainCVTParameters` and the initial layout into the
slots ``P_*`` / ``PP_*`` of :mod:`cvt_fmu.chain.kernels`, :func:`input_vector` one
interval's inputs into the slots ``U_*`` (with Sferra's deformation amplitudes of eq. 20
for the torques of that interval).
"""

from __future__ import annotations

import math

import numpy as np

from .. import pulley as sferra
from . import kernels as ck
from .layout import ChainConfiguration
from .params import ChainCVTParameters, Groove

__all__ = ["parameter_vector", "input_vector", "wedge_centres_rad"]


def parameter_vector(p: ChainCVTParameters, cfg: ChainConfiguration,
                     groove: Groove) -> np.ndarray:
    """The parameter vector (slots ``P_*``, a block of ``PP_*`` per pulley)."""
    prm = np.zeros(ck.N_PARAMS)
    prm[ck.P_MASS] = p.link_mass_kg
    prm[ck.P_J] = p.link_inertia_kgm2
    prm[ck.P_HALF_LEN] = 0.5 * p.link_length_m
    prm[ck.P_KB] = p.bolt_stiffness_N_m
    prm[ck.P_SHEAVE_MASS] = p.sheave_mass_kg
    prm[ck.P_SHEAVE_DAMP] = p.sheave_damping_Ns_m
    c = p.clearance
    prm[[ck.P_K1, ck.P_K2, ck.P_K3]] = c.k1_N_m, c.k2_N_m, c.k3_N_m
    prm[[ck.P_B1, ck.P_B2, ck.P_B3]] = c.b1_Ns_m, c.b2_Ns_m, c.b3_Ns_m
    prm[ck.P_EPS_MIN], prm[ck.P_EPS_MAX] = c.eps_min_m, c.eps_max_m
    prm[ck.P_V_REG] = p.slip_regularisation_m_s
    prm[ck.P_FIXED_GROOVE] = 1.0 if groove == "fixed" else 0.0
    pulleys = (
        (0.0, p.driver_radius_m, p.driver_inertia_kgm2),
        (p.centre_distance_m, p.driven_radius_m, p.driven_inertia_kgm2),
    )
    for k, (cx, rg, jp) in enumerate(pulleys):
        base = ck.P_PULLEY0 + k * ck.P_PULLEY_STRIDE
        prm[base + ck.PP_CX] = cx
        prm[base + ck.PP_CY] = 0.0
        prm[base + ck.PP_RG] = rg
        prm[base + ck.PP_TANB] = math.tan(p.beta0_rad)
        prm[base + ck.PP_COSB] = math.cos(p.beta0_rad)
        prm[base + ck.PP_JP] = jp
        prm[base + ck.PP_ENTRY] = cfg.entry_angle_rad[k]
        prm[base + ck.PP_HELD] = 1.0 if (groove == "primary_held" and k == 0) else 0.0
    return prm


def wedge_centres_rad(p: ChainCVTParameters) -> tuple[float, float]:
    """Sferra's ``theta_c`` of eq. 20 on the driver and on the driven pulley [rad]."""
    return (
        sferra.wedge_centre_rad(p.driver_radius_m, p.driven_radius_m),
        sferra.wedge_centre_rad(p.driven_radius_m, p.driver_radius_m),
    )


def input_vector(
    p: ChainCVTParameters, theta_c: tuple[float, float], tau_in: float, tau_load: float,
    w_out: float | None, f_p: float, f_s: float, j_extra: float = 0.0, *,
    tau_out_last: float = 0.0,
) -> np.ndarray:
    """The input vector (slots ``U_*``) of one interval.

    ``w_out`` None loads the driven pulley with ``tau_load``, else imposes its speed.
    With Sferra's widening on, each pulley's amplitude ``Delta`` (eq. 20) follows the
    torque it carries: the input on the driver, on the driven pulley the load or, with
    the speed imposed, ``tau_out_last`` (the mean chain torque of the last interval).
    ``theta_c`` is :func:`wedge_centres_rad`.
    """
    u = np.zeros(ck.N_INPUTS)
    u[ck.U_J_EXTRA] = j_extra
    u[ck.U_TAU_IN] = tau_in
    u[ck.U_TAU_LOAD] = tau_load
    u[ck.U_SPEED_MODE] = 0.0 if w_out is None else 1.0
    u[ck.U_W_OUT] = 0.0 if w_out is None else w_out
    u[ck.U_F_P], u[ck.U_F_S] = f_p, f_s
    if p.pulley_deformation:
        tau_driven = tau_load if w_out is None else tau_out_last
        r1, r2 = p.driver_radius_m, p.driven_radius_m
        u[ck.U_DELTA1] = sferra.deformation_amplitude_rad(tau_in, r1, r2)
        u[ck.U_DELTA2] = sferra.deformation_amplitude_rad(tau_driven, r2, r1)
        u[ck.U_THETAC1], u[ck.U_THETAC2] = theta_c
    return u
