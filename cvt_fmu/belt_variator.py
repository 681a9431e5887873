r"""Detailed push-belt variator: the wrap resolved along its angle (fidelity 1 of BeltCVT).

The dissertation's belt models (:mod:`cvt_fmu.belt`) follow one element through one
pass (~0.5 s of computing each): they cannot step a drive cycle. This model keeps what
they resolve along the wrap and drops the element-pass transient: a continuum belt on
each pulley, discretised along the wrap angle into ``n_segments`` segments, in
quasi-static equilibrium at every sub-step (the CMM model's steady belt of Carbone,
Mangialardi & Mantriota 2005, with the uniform axial load per unit wrap of Kim & Lee
1994 / Sattler 1999 that makes the capacity ``2 mu F r / cos beta``).

Per segment ``k`` at angle ``theta_k`` from the inlet of a pulley turning at ``omega``:

* running radius and sheave angle of the deformed pulley after Sferra, eqs. 18 and 22
  (:mod:`cvt_fmu.pulley`), with the amplitude of eq. 20 from the last sub-step's torque;
* sliding of the pulley surface against the belt (Gerbert 1999's creep):
  tangential ``s_t = R_k omega - V (1 + F_k / EA)`` (``V`` the unstrained belt speed,
  ``F`` the net belt force, band tension less element compression, ``EA`` the band
  pack's stiffness) and radial ``v_r = (dR/dtheta) V / R_k`` (the element follows the
  deformed groove);
* friction of the law ``friction_model`` selects (:mod:`cvt_fmu.friction` via the
  reduced kernel's scalar forms) at ``|s| = sqrt(s_t^2 + v_r^2)``, eq. 2's smoothed sign,
  split into its tangential ``mu_t`` and radial ``mu_b`` parts along the sliding
  direction;
* the wedge, eqs. 28 and 37: the axial load per radian ``q = F_ax / phi`` fixes the
  normal load per radian on each sheave, ``N' = q / (cos beta + mu_b sin beta)``;
* the capstan-type build-up of the belt force (eqs. 12-15 / 32-33 without the inertia
  terms): ``dF/dtheta = -2 N' mu_t``, integrated from the outlet against the direction of
  travel (the stable direction: the idle arc, where ``s_t`` dies out, lies at the inlet
  and the active arc, where the belt slides, at the outlet - Grashof's and Gerbert's
  picture), one linearly implicit step per segment.

The belt speed ``V`` closes the loop: the force leaving the driven wrap is the one
entering the driver and vice versa. The primary speed follows from backward Euler on
``(J_primary + J_in_extra) dw/dt = tau_in - T_belt - tau_mech - tau_pump`` with the
belt torque from the wrap integrals; the ratio moves after Ide (the reduced model's
:func:`cvt_fmu.variator_kernels.shift`), and the pump and mechanical losses are those
of the reduced model (same parameters, same formulas). docs/fidelity.md compares the
two fidelities.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from . import geometry as _geo
from . import pulley
from . import variator_kernels as _k
from .dynamic import DynamicModel, Port
from .errors import ParameterError, check_range
from .friction import gross_slip_mu, law_array
from .friction import kernels as _fk
from .variator import (
    BeltVariator,
    VariatorParameters,
    capacity_mu,
    fitted_ratio_and_radius,
    initial_outputs,
    kernel_constants,
    radii_from_ratio,
    shipped_map,
)

__all__ = [
    "BeltWrapParameters",
    "PUSH_BELT_2X12_RINGS",
    "DetailedBeltVariator",
    "WrapProfile",
]

_deformed_radius = njit(cache=True)(pulley.deformed_pitch_radius_m)
_sheave_angle = njit(cache=True)(pulley.half_sheave_angle_rad)
_amplitude = njit(cache=True)(pulley.deformation_amplitude_rad)
_wedge_centre = njit(cache=True)(pulley.wedge_centre_rad)
_radius_sensitivity = njit(cache=True)(pulley.radius_sensitivity)


@dataclass(frozen=True)
class BeltWrapParameters:
    """Resolution and belt properties of the detailed belt variator.

    Parameters
    ----------
    n_segments
        Segments per wrap [-], 4..400.
    band_stiffness_N
        Longitudinal stiffness ``EA`` of the band pack [N]: the belt's strain is
        ``F / EA``.
    pulley_deformation
        Whether the sheaves open after Sferra (eqs. 18-22); False keeps rigid sheaves.
    max_substep_s
        Longest internal sub-step [s]; a communication step is cut into equal sub-steps
        no longer than this.
    """

    n_segments: int = 16
    band_stiffness_N: float = 8.0e6
    pulley_deformation: bool = True
    max_substep_s: float = 2.5e-3

    def __post_init__(self) -> None:
        check_range("n_segments", self.n_segments, low=4, high=400)
        if int(self.n_segments) != self.n_segments:
            raise ParameterError(f"n_segments = {self.n_segments!r} is not an integer")
        check_range("band_stiffness_N", self.band_stiffness_N, low=1e3, high=1e10, unit="N")
        check_range("max_substep_s", self.max_substep_s, low=1e-6, high=0.1, unit="s")


PUSH_BELT_2X12_RINGS = BeltWrapParameters()
"""A push belt of the compact-car class: two packs of 12 maraging-steel rings, 0.185 mm x
9 mm each (Bosch/VDT belts carry 9-12 rings per pack; Fujii et al. 1993 give the ring
dimensions), ``EA = 24 x 0.185e-3 x 9e-3 m2 x 200 GPa = 8.0e6 N``. 16 segments per wrap
and 2.5 ms sub-steps are the project's choice (docs/fidelity.md: convergence)."""


MAX_RADIUS_VARIATION = 0.1
"""Largest relative running-radius variation ``Delta K`` the deformation may reach [-]
(Sferra's eq. 20 is a linear fit; at 10 % it is far outside the torques it was fitted at)."""


# ------------------------------------------------------------------ numba kernels
# geometry table layout per pulley: R, dR/dtheta, cos beta, sin beta (4 x n)


@njit(cache=True)
def _fill_geometry(geo, r, r_other, torque, phi, beta0, deform):
    n = geo.shape[1]
    dth = phi / n
    delta = _amplitude(torque, r, r_other) if deform else 0.0
    theta_c = _wedge_centre(r, r_other)
    k_sens = _radius_sensitivity(beta0)
    # eq. 20 is linear in the torque; past a 10 % radius variation (a torque many times
    # a car's) it would fold the groove shut: clamp it there
    delta = min(delta, MAX_RADIUS_VARIATION / k_sens)
    for k in range(n):
        th = (k + 0.5) * dth
        geo[0, k] = _deformed_radius(r, th, theta_c, delta, beta0)
        geo[1, k] = r * delta * k_sens * math.sin(th - theta_c)
        beta = _sheave_angle(th, theta_c, delta, beta0)
        geo[2, k] = math.cos(beta)
        geo[3, k] = math.sin(beta)
    return dth


@njit(cache=True)
def _friction_parts(law, lam, s_t, v_r):
    """``(mu_t, mu_b, d mu_t / d s_t)`` of the law along the sliding direction.

    ``law`` as ``cvt_fmu.friction.law_array`` packs it; the coefficient at the sliding
    speed is eq. 2's smoothed sign times the law (``friction.kernels``).
    """
    law_id, fp = _fk.unpack(law)
    speed = math.sqrt(s_t * s_t + v_r * v_r)
    if speed < 1e-14:
        mu, _ = _fk.mu_and_slope(law_id, fp, speed)
        return 0.0, 0.0, mu * _fk.TWO_OVER_PI * lam
    m, dm = _fk.signed_mu_and_slope(law_id, fp, speed, lam)
    c = s_t / speed
    return m * c, m * v_r / speed, dm * c * c + m * (1.0 - c * c) / speed


@njit(cache=True)
def _wrap_pass(law, lam, inv_ea, geo, dth, omega, V, F_exit, q, prof):
    """Belt force from the outlet back to the inlet of one wrap.

    Returns (F_inlet, torque of friction on the belt about the axis, dF_inlet/dV,
    sliding power, traction stiffness sum 2 N' mu_t' dtheta). When ``prof`` has rows,
    it receives per segment: s_t, v_r, mu_t, N', F.
    """
    n = geo.shape[1]
    F = F_exit
    torque = 0.0
    dF_dV = 0.0
    p_slide = 0.0
    stiff = 0.0
    for k in range(n - 1, -1, -1):
        R = geo[0, k]
        strain = 1.0 + F * inv_ea
        s_t = R * omega - V * strain
        v_r = geo[1, k] * V / R
        mu_t, mu_b, dmu_t = _friction_parts(law, lam, s_t, v_r)
        denom = geo[2, k] + mu_b * geo[3, k]
        gain = 2.0 * q / denom * dth
        jac = 1.0 + gain * dmu_t * V * inv_ea  # implicit in F through the strain
        if jac < 1.0:
            jac = 1.0
        dF = gain * mu_t / jac
        torque += R * dF
        dF_dV -= gain * dmu_t * strain
        p_slide += dF * s_t
        stiff += gain * dmu_t
        if prof.shape[0] > 0:
            prof[0, k], prof[1, k], prof[2, k], prof[3, k] = s_t, v_r, mu_t, gain / (2 * dth)
            prof[4, k] = F + 0.5 * dF
        F += dF
    return F, torque, dF_dV, p_slide, stiff


@njit(cache=True)
def _belt_speed(law, lam, inv_ea, geo_p, dth_p, geo_s, dth_s, w_p, w_s, q_p, q_s, V0,
                prof_p, prof_s):
    """Belt speed ``V`` that closes the loop, and the wrap results at it.

    Returns (V, T_p on the belt, T_s on the belt, F_tight, sliding power, k_p, k_s).
    """
    v_a, v_b = geo_p[0, 0] * w_p, geo_s[0, 0] * w_s
    width = 0.1 * max(abs(v_a), abs(v_b)) + 1e-3
    lo, hi = min(v_a, v_b) - width, max(v_a, v_b) + width
    V = min(max(V0, lo), hi)
    empty = np.zeros((0, 0))
    for _ in range(80):
        f1, t_p, d1, p1, k_p = _wrap_pass(law, lam, inv_ea, geo_p, dth_p, w_p, V, 0.0, q_p,
                                          empty)
        g, t_s, d2, p2, k_s = _wrap_pass(law, lam, inv_ea, geo_s, dth_s, w_s, V, f1, q_s,
                                         empty)
        if g > 0.0:
            lo = V
        else:
            hi = V
        slope = d1 + d2
        V_new = V - g / slope if slope < 0.0 else 0.5 * (lo + hi)
        if not (lo < V_new < hi):
            V_new = 0.5 * (lo + hi)
        if abs(V_new - V) <= 1e-13 * (1.0 + abs(V)) or hi - lo <= 1e-14 * (1.0 + abs(V)):
            V = V_new
            break
        V = V_new
    f1, t_p, d1, p1, k_p = _wrap_pass(law, lam, inv_ea, geo_p, dth_p, w_p, V, 0.0, q_p, prof_p)
    g, t_s, d2, p2, k_s = _wrap_pass(law, lam, inv_ea, geo_s, dth_s, w_s, V, f1, q_s, prof_s)
    return V, t_p, t_s, f1, p1 + p2, k_p, k_s


@njit(cache=True)
def _solve_primary(w0, j_h, tau_in, c_sgn, c_w, law, lam, inv_ea, geo_p, dth_p, geo_s, dth_s,
                   w_s, q_p, q_s, V0):
    """Backward-Euler primary speed: root of
    ``J/h (x - w0) - tau_in + T_belt(x) + c_sgn x/(|x| + w_reg) + c_w x``, by Newton's
    method with the series traction stiffness as slope, kept inside a bracket."""
    empty = np.zeros((0, 0))
    lo, hi = -math.inf, math.inf
    x, V = w0, V0
    for _ in range(80):
        V, t_p, t_s, f1, p, k_p, k_s = _belt_speed(law, lam, inv_ea, geo_p, dth_p, geo_s,
                                                   dth_s, x, w_s, q_p, q_s, V, empty, empty)
        d = abs(x) + _k.W_REG_RAD_S
        f = j_h * (x - w0) - tau_in + t_p + c_sgn * x / d + c_w * x
        if f > 0.0:
            hi = min(hi, x)
        else:
            lo = max(lo, x)
        r_p = geo_p[0, 0]
        series = k_p * k_s / (k_p + k_s) if k_p + k_s > 0.0 else 0.0
        df = j_h + r_p * r_p * series + c_sgn * _k.W_REG_RAD_S / (d * d) + c_w
        x_new = x - f / max(df, 0.5 * j_h)
        if not (lo < x_new < hi) and lo > -math.inf and hi < math.inf:
            x_new = 0.5 * (lo + hi)
        if abs(x_new - x) <= 1e-11 * (1.0 + abs(x)):
            return x_new, V
        x = x_new
    return x, V


# state layout: w_in (end of step), ratio_geom, previous w_out, last belt torque,
# started flag, r_p, belt speed V
_N_STATE = 7


@njit(cache=True)
def _advance(state, c, law, wrap, axes, kap, use_map, mu_shift, geo_p, geo_s, tau_in, w_out,
             F_p, F_s, J_x, dt, n_sub, out):
    """One communication step of ``n_sub`` sub-steps; step-mean outputs into ``out``."""
    h = dt / n_sub
    J = c[_k.C_J_P] + J_x
    lam, inv_ea, beta0, deform = c[_k.C_SIGN_LAMBDA], 1.0 / wrap[0], wrap[1], wrap[2] != 0.0
    a_dist = c[_k.C_CENTRE]
    u_prev = state[2] if state[4] != 0.0 else w_out
    e_kin_0 = 0.5 * J * state[0] ** 2 + 0.5 * c[_k.C_J_S] * u_prev**2
    empty = np.zeros((0, 0))
    sums = np.zeros(9)
    cap = 0.0
    for j in range(n_sub):
        u_a = u_prev + (w_out - u_prev) * (j / n_sub)
        u_b = u_prev + (w_out - u_prev) * ((j + 1) / n_sub)
        q_act = _k.shift(state, c, h, tau_in, F_p, F_s, mu_shift, use_map, axes, kap)
        r_p = state[5]
        r_s = state[1] * r_p
        phi_p, phi_s = _geo.wrap_angles_rad(r_p, r_s, a_dist)
        torque_p = state[3]
        dth_p = _fill_geometry(geo_p, r_p, r_s, torque_p, phi_p, beta0, deform)
        dth_s = _fill_geometry(geo_s, r_s, r_p, torque_p * r_s / r_p, phi_s, beta0, deform)
        q_p, q_s = F_p / phi_p, F_s / phi_s
        # pump and mechanical loss torques: the reduced model's (variator_kernels.substep)
        w0 = state[0]
        tau_pump_mag = _k.pump_torque(c, w0, F_p, F_s, q_act)
        c_drag = c[_k.C_DRAG] + c[_k.C_TORQUE_LOSS] * abs(torque_p)
        x, V = _solve_primary(w0, J / h, tau_in, c_drag + tau_pump_mag, c[_k.C_DRAG_W], law,
                              lam, inv_ea, geo_p, dth_p, geo_s, dth_s, u_b, q_p, q_s, state[6])
        V, t_p, t_s, f1, p_slide, k_p, k_s = _belt_speed(
            law, lam, inv_ea, geo_p, dth_p, geo_s, dth_s, x, u_b, q_p, q_s, V, empty, empty)
        sgn = x / (abs(x) + _k.W_REG_RAD_S)
        tau_mech = c_drag * sgn + c[_k.C_DRAG_W] * x
        tau_pump = tau_pump_mag * sgn
        w1 = w0 + h / J * (tau_in - t_p - tau_mech - tau_pump)  # exact momentum balance
        w_mean, u_mean = 0.5 * (w0 + w1), 0.5 * (u_a + u_b)
        torque_s = -t_s  # the belt drives the secondary
        tau_out = torque_s - c[_k.C_J_S] * (u_b - u_a) / h
        sums[0] += w_mean
        sums[1] += u_mean
        sums[2] += tau_out
        sums[3] += tau_in * w_mean * h
        sums[4] += tau_out * u_mean * h
        sums[5] += (t_p * w_mean - torque_s * u_mean) * h
        sums[6] += tau_mech * w_mean * h
        sums[7] += tau_pump * w_mean * h
        sums[8] += p_slide * h
        state[0], state[3], state[6] = w1, t_p, V
        cap = _capacity(c[_k.C_MU_CAP], geo_p, dth_p, q_p, geo_s, dth_s, q_s)
    state[2], state[4] = w_out, 1.0
    i, r_p = state[1], state[5]
    r_s = i * r_p
    w_in, u_mean = sums[0] / n_sub, sums[1] / n_sub
    v_p = w_in * r_p
    ref = v_p if abs(v_p) >= _k.V_REF_M_S else math.copysign(_k.V_REF_M_S, v_p)
    out[_k.O_W_IN] = w_in
    out[_k.O_TAU_OUT] = sums[2] / n_sub
    out[_k.O_RATIO] = w_in / u_mean if abs(u_mean) >= _k.W_RATIO_MIN_RAD_S else i
    out[_k.O_RATIO_GEOM] = i
    out[_k.O_R_P] = r_p
    out[_k.O_R_S] = r_s
    out[_k.O_SLIP] = (v_p - u_mean * r_s) / ref
    out[_k.O_CAPACITY] = cap
    out[_k.O_P_SLIP] = sums[5] / dt
    out[_k.O_P_MECH] = sums[6] / dt
    out[_k.O_P_PUMP] = sums[7] / dt
    out[_k.O_P_LOSS] = out[_k.O_P_SLIP] + out[_k.O_P_MECH] + out[_k.O_P_PUMP]
    e_kin_1 = 0.5 * J * state[0] ** 2 + 0.5 * c[_k.C_J_S] * w_out**2
    p_in, p_out = sums[3] / dt, sums[4] / dt
    p_supplied = p_in + max(0.0, (e_kin_0 - e_kin_1) / dt)
    out[_k.O_EFFICIENCY] = p_out / p_supplied if p_out > 0.0 and p_supplied > 0.0 else 0.0
    out[_k.O_P_IN] = p_in
    out[_k.O_P_OUT] = p_out
    out[_k.O_E_KIN] = e_kin_1
    return sums[8] / dt


@njit(cache=True)
def _capacity(mu_cap, geo_p, dth_p, q_p, geo_s, dth_s, q_s):
    """Primary torque at which the weaker wrap slides throughout: the integrated bound
    ``sum 2 mu_cap q R / sqrt(cos^2 beta - mu_cap^2 sin^2 beta) dtheta``, the largest
    tangential friction any sliding direction gives under eq. 28's wedge."""
    t_p = 0.0
    for k in range(geo_p.shape[1]):
        c, s = geo_p[2, k], geo_p[3, k]
        t_p += 2.0 * mu_cap * q_p * geo_p[0, k] * dth_p / math.sqrt(c * c - (mu_cap * s) ** 2)
    f_s = 0.0
    for k in range(geo_s.shape[1]):
        c, s = geo_s[2, k], geo_s[3, k]
        f_s += 2.0 * mu_cap * q_s * dth_s / math.sqrt(c * c - (mu_cap * s) ** 2)
    # the secondary caps the belt force; on the primary it acts at radii up to max R
    return min(t_p, f_s * np.max(geo_p[0]))


# ------------------------------------------------------------------ the model

_OUTPUT_NAMES = tuple(p.name for p in BeltVariator.OUTPUTS)


@dataclass(frozen=True)
class WrapProfile:
    """The belt on both wraps at the present state (arrays per segment, inlet first).

    ``theta_*`` [rad] from the inlet, ``s_t_*``/``v_r_*`` tangential and radial sliding
    speeds [m/s], ``mu_t_*`` the tangential friction coefficient [-], ``normal_*`` the
    normal load per radian on one sheave [N/rad], ``force_*`` the net belt force [N];
    ``belt_speed_m_s`` the unstrained belt speed; ``torque_p_Nm`` the belt torque on the
    primary and ``torque_s_Nm`` the one the belt delivers to the secondary.
    """

    theta_p: np.ndarray
    theta_s: np.ndarray
    s_t_p: np.ndarray
    s_t_s: np.ndarray
    v_r_p: np.ndarray
    v_r_s: np.ndarray
    mu_t_p: np.ndarray
    mu_t_s: np.ndarray
    normal_p: np.ndarray
    normal_s: np.ndarray
    force_p: np.ndarray
    force_s: np.ndarray
    belt_speed_m_s: float
    torque_p_Nm: float
    torque_s_Nm: float
    sliding_power_W: float

    def active_arc_fraction(self, mu_level: float) -> tuple[float, float]:
        """Share of each wrap where ``|mu_t| >= mu_level / 2`` (the belt slides there)."""
        half = 0.5 * mu_level
        return (float(np.mean(np.abs(self.mu_t_p) >= half)),
                float(np.mean(np.abs(self.mu_t_s) >= half)))


class DetailedBeltVariator(DynamicModel):
    """Push-belt variator with the wrap resolved (fidelity 1 of BeltCVT.fmu).

    ``DetailedBeltVariator(COMPACT_CAR_PUSH_BELT)``: the ports of
    :class:`cvt_fmu.variator.BeltVariator`, its parameters (geometry, inertias,
    hydraulics, losses, ``friction_model``), plus :class:`BeltWrapParameters` for the
    wrap. The module docstring gives the equations. ``torque_capacity`` is the
    integrated bound of :func:`_capacity`; ``P_slip = T_p w_in - T_s w_out`` (so the
    power balance closes), of which the local sliding powers summed along the wraps are
    :attr:`last_sliding_power_W`.

    Inputs are not range-checked here (the FMU layer calls :meth:`check_inputs`).
    """

    INPUTS: ClassVar[tuple[Port, ...]] = BeltVariator.INPUTS
    OUTPUTS: ClassVar[tuple[Port, ...]] = BeltVariator.OUTPUTS

    def __init__(
        self,
        params: VariatorParameters,
        wrap: BeltWrapParameters = PUSH_BELT_2X12_RINGS,
        *,
        ratio_geom_start: float | None = None,
        w_in_start_rad_s: float = 0.0,
    ) -> None:
        if params.kind != "belt":
            raise ParameterError(
                f"kind = {params.kind!r}: DetailedBeltVariator needs belt parameters"
            )
        self.params, self.wrap = params, wrap
        start = params.ratio_geom_max if ratio_geom_start is None else ratio_geom_start
        self._ratio_start = check_range(
            "ratio_geom_start", start, low=params.ratio_geom_min, high=params.ratio_geom_max
        )
        self._w_start = check_range("w_in_start_rad_s", w_in_start_rad_s, low=-500, high=2000)
        consts = kernel_constants(params)
        consts[_k.C_MU_CAP] = capacity_mu(params.friction_law)
        consts[_k.C_MU_GROSS] = gross_slip_mu(params.friction_law)
        self._consts = consts
        self._law = law_array(params.friction_law)
        self._wrap_vec = np.array([wrap.band_stiffness_N, params.half_sheave_angle_rad,
                                   1.0 if wrap.pulley_deformation else 0.0])
        thrust_map = shipped_map(params.map_name)
        self._thrust_map = thrust_map
        self._use_map = thrust_map is not None
        if thrust_map is None:
            self._axes, self._kap = np.array([0, 1, 2, 0, 1, 2, 0, 1, 2.0]), np.ones((2, 2, 2))
        else:
            self._axes, self._kap = thrust_map.axes, thrust_map.thrust_ratio
        n = wrap.n_segments
        self._geo_p, self._geo_s = np.zeros((4, n)), np.zeros((4, n))
        self._out = np.zeros(len(_OUTPUT_NAMES))
        self.last_sliding_power_W = 0.0
        self.reset()

    # -- DynamicModel -----------------------------------------------------------------
    def reset(self) -> None:
        r_p, _ = radii_from_ratio(self._ratio_start, self.params)
        self._state = np.array([self._w_start, self._ratio_start, 0.0, 0.0, 0.0, r_p,
                                self._w_start * r_p])
        self._y = initial_outputs(self.params, self._w_start, self._ratio_start, r_p)

    def get_state(self) -> np.ndarray:
        return self._state.copy()

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (_N_STATE,):
            raise ParameterError(
                f"detailed belt state has {_N_STATE} entries, got shape {state.shape}"
            )
        self._state = state.copy()
        fitted = fitted_ratio_and_radius(state[1], state[5], self.params)
        if fitted is not None:
            self._state[1], self._state[5] = fitted

    def outputs(self) -> dict[str, float]:
        return dict(self._y)

    def substeps_for(self, dt_s: float) -> int:
        """Sub-steps a communication step of ``dt_s`` is cut into: enough that none is
        longer than ``wrap.max_substep_s``, and at least the parameters' ``substeps``."""
        return max(int(self.params.substeps), math.ceil(dt_s / self.wrap.max_substep_s - 1e-9))

    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        check_range("dt_s", dt_s, low=0.0, low_inclusive=False)
        # the torque ratio of Ide's law as the reduced model forms it (with the map's
        # capacity factor): the same ratio dynamics at both fidelities
        mu_shift = self._consts[_k.C_MU_GROSS]
        if self._thrust_map is not None:
            mu_shift *= self._thrust_map.capacity(float(self._state[1]), float(u["F_s"]))
        self.last_sliding_power_W = _advance(
            self._state, self._consts, self._law, self._wrap_vec, self._axes, self._kap,
            self._use_map, mu_shift, self._geo_p, self._geo_s, float(u["tau_in"]),
            float(u["w_out"]),
            float(u["F_p"]), float(u["F_s"]), float(u["J_in_extra"]), float(dt_s),
            self.substeps_for(dt_s), self._out,
        )
        y = dict(zip(_OUTPUT_NAMES, self._out.tolist(), strict=True))
        self._y = y
        return dict(y)

    # -- diagnostics ----------------------------------------------------------------------
    def wrap_profile(self, w_out_rad_s: float, F_p_N: float, F_s_N: float) -> WrapProfile:
        """The belt along both wraps at the present primary speed, ratio and last torque,
        for a secondary speed and clamping forces (the quasi-static solve of one sub-step)."""
        st = self._state
        r_p = st[5]
        r_s = st[1] * r_p
        phi_p, phi_s = _geo.wrap_angles_rad(r_p, r_s, self.params.centre_distance_m)
        beta0, deform = self.params.half_sheave_angle_rad, self.wrap.pulley_deformation
        dth_p = _fill_geometry(self._geo_p, r_p, r_s, st[3], phi_p, beta0, deform)
        dth_s = _fill_geometry(self._geo_s, r_s, r_p, st[3] * r_s / r_p, phi_s, beta0, deform)
        n = self.wrap.n_segments
        prof_p, prof_s = np.zeros((5, n)), np.zeros((5, n))
        V, t_p, t_s, _, p_slide, _, _ = _belt_speed(
            self._law, self._consts[_k.C_SIGN_LAMBDA], 1.0 / self.wrap.band_stiffness_N,
            self._geo_p, dth_p, self._geo_s, dth_s, st[0], float(w_out_rad_s),
            F_p_N / phi_p, F_s_N / phi_s, st[6], prof_p, prof_s,
        )
        return WrapProfile(
            theta_p=(np.arange(n) + 0.5) * dth_p, theta_s=(np.arange(n) + 0.5) * dth_s,
            s_t_p=prof_p[0], s_t_s=prof_s[0], v_r_p=prof_p[1], v_r_s=prof_s[1],
            mu_t_p=prof_p[2], mu_t_s=prof_s[2], normal_p=prof_p[3], normal_s=prof_s[3],
            force_p=prof_p[4], force_s=prof_s[4], belt_speed_m_s=float(V),
            torque_p_Nm=float(t_p), torque_s_Nm=float(-t_s), sliding_power_W=float(p_slide),
        )
