"""The reduced variator's step as numba-compiled scalar code (one call per ``advance``),
and the variator relations the CVT controller's step needs (hold force, clamping force,
shift-rate limits), which ``cvt_fmu.variator``'s helpers wrap.

``cvt_fmu.variator`` packs the parameters into flat float arrays (the layouts below)
and calls :func:`advance_kernel` once per step: the step costs a few microseconds,
most of it the call itself. Every function here is plain scalar Python that numba
compiles unchanged, so it can be read (and tested) as ordinary Python.

Array layouts
-------------
state (6): w_in at the end of the last step, ratio_geom, previous w_out, last belt torque,
    started flag, r_p.
consts (24): see ``C_*`` below.
law (7): the friction law as ``cvt_fmu.friction.law_array`` packs it (kernel id, then its
    parameters), evaluated by ``cvt_fmu.friction.kernels``.
axes (9): for ln(ratio), torque ratio, clamping force: first value, spacing, count.
out (16): the outputs in ``cvt_fmu.variator`` OUTPUTS order (``O_*``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import geometry as _geo
from . import pulley
from .friction import kernels as _fk
from .friction.packing import LAW_ARRAY_SIZE

# consts layout
C_J_P, C_J_S, C_COS_BETA, C_TWO_TAN_BETA, C_K_SHIFT, C_I_MIN, C_I_MAX = range(7)
C_LENGTH, C_CENTRE, C_A_P, C_A_S, C_LEAK, C_PUMP_PER_RAD, C_ETA = range(7, 14)
C_DRAG, C_DRAG_W, C_TORQUE_LOSS, C_SIGN_LAMBDA, C_MU_CAP, C_SUBSTEPS = range(14, 20)
C_MU_GROSS, C_Q_VALVE, C_LUBE, C_BETA = 20, 21, 22, 23
N_CONSTS = 24

# outputs layout
(O_W_IN, O_TAU_OUT, O_RATIO, O_RATIO_GEOM, O_R_P, O_R_S, O_SLIP, O_CAPACITY, O_P_LOSS,
 O_EFFICIENCY, O_P_SLIP, O_P_MECH, O_P_PUMP, O_P_IN, O_P_OUT, O_E_KIN) = range(16)
N_OUTPUTS = 16

W_REG_RAD_S = 0.1
"""Speed below which drag and pump torques fade linearly to zero [rad/s] (a regularised
sign: a shaft at rest under no torque stays at rest, without chatter)."""
V_REF_M_S = 0.01
"""Pitch speed below which ``slip`` is referred to this speed instead of ``w_in r_p``."""
W_RATIO_MIN_RAD_S = 0.1
"""Secondary speed below which ``ratio`` (w_in / w_out) reports ``ratio_geom``."""


torque_capacity = njit(cache=True)(pulley.torque_capacity_Nm)
"""``pulley.torque_capacity_Nm`` compiled, for the kernels (here and the controller's)."""


@njit(cache=True)
def thrust_ratio_literature(ratio_geom, torque_ratio):
    """``kappa = k0 + (k1 - k0) lambda``, ``k0 = 1 - 0.15 ln i``, ``k1 = 1.45 + 0.45 ln i``
    (see ``cvt_fmu.variator.thrust_ratio_literature`` for the sources)."""
    lam = min(max(torque_ratio, 0.0), 1.0)
    ln_i = math.log(ratio_geom)
    k0 = 1.0 - 0.15 * ln_i
    return k0 + (1.45 + 0.45 * ln_i - k0) * lam


@njit(cache=True)
def _cell(x, x0, dx, n):
    q = (x - x0) / dx
    if q <= 0.0:
        return 0, 0.0
    if q >= n - 1:
        return int(n) - 2, 1.0
    k = int(q)
    return k, q - k


@njit(cache=True)
def map_kappa(ratio_geom, torque_ratio, force_N, axes, kap):
    """Trilinear lookup of a (ratio, torque ratio, force) table of the map (the thrust
    ratio, the torque loss), clamped to the grid."""
    i, wi = _cell(math.log(ratio_geom), axes[0], axes[1], axes[2])
    j, wl = _cell(torque_ratio, axes[3], axes[4], axes[5])
    k, wf = _cell(force_N, axes[6], axes[7], axes[8])
    out = 0.0
    for di in range(2):
        ci = wi if di == 1 else 1.0 - wi
        for dj in range(2):
            cj = wl if dj == 1 else 1.0 - wl
            out += ci * cj * (kap[i + di, j + dj, k] * (1.0 - wf) + kap[i + di, j + dj, k + 1] * wf)
    return out


@njit(cache=True)
def map_capacity(ratio_geom, force_N, axes, cap):
    """Bilinear lookup of the capacity-factor map, clamped to the grid."""
    i, wi = _cell(math.log(ratio_geom), axes[0], axes[1], axes[2])
    k, wf = _cell(force_N, axes[6], axes[7], axes[8])
    lo = cap[i, k] * (1.0 - wf) + cap[i, k + 1] * wf
    hi = cap[i + 1, k] * (1.0 - wf) + cap[i + 1, k + 1] * wf
    return lo * (1.0 - wi) + hi * wi


@njit(cache=True)
def solve_primary_speed(w0, j_h, tau_in, c_belt, r_p, v_off, c_sgn, c_w, law, lam):
    """Root of the backward-Euler residual of the primary shaft,

    ``f(x) = J/h (x - w0) - tau_in + c_belt m(r_p x - v_off) + c_sgn x/(|x| + w_reg) + c_w x``,

    by Newton's method kept inside a bracket (bisection when a step leaves it or fails to
    halve the residual). ``f`` grows
    without bound both ways, so a root exists; the slope is floored at J/(2h) where the
    friction law falls (Stribeck branch), which keeps the steps pointing downhill.
    """
    law_id, fp = _fk.unpack(law)
    lo, hi = -math.inf, math.inf
    x = w0
    floor = 0.5 * j_h
    f_last = math.inf
    for _ in range(100):
        m, dm = _fk.signed_mu_and_slope(law_id, fp, r_p * x - v_off, lam)
        d = abs(x) + W_REG_RAD_S
        f = j_h * (x - w0) - tau_in + c_belt * m + c_sgn * x / d + c_w * x
        if f == 0.0:
            return x
        if f > 0.0:
            if x > lo:
                hi = min(hi, x)
        elif x < hi:
            lo = max(lo, x)
        bracketed = lo > -math.inf and hi < math.inf
        if bracketed and abs(f) > 0.5 * f_last:
            # Newton is not halving the residual (it can cycle across the kink of the
            # regularised sign at x = 0): bisect instead
            x_new = 0.5 * (lo + hi)
        else:
            df = j_h + c_belt * dm * r_p + c_sgn * W_REG_RAD_S / (d * d) + c_w
            x_new = x - f / (df if df > floor else floor)
            if bracketed and not (lo < x_new < hi):
                x_new = 0.5 * (lo + hi)
        if abs(x_new - x) <= 1e-12 * (1.0 + abs(x)):
            return x_new
        f_last = abs(f)
        x = x_new
    return x


@njit(cache=True)
def shift_flow_available(c, w_pump, F_p, F_s):
    """Oil flow the filling cylinder can take [m3/s]: the pump's delivery at ``w_pump``
    less the leakage at the present pressures, at most the valve's capacity."""
    leak = c[C_LEAK] * (F_p / c[C_A_P] + F_s / c[C_A_S])
    return min(c[C_Q_VALVE], max(c[C_PUMP_PER_RAD] * abs(w_pump) - leak, 0.0))


# -- the relations the controller needs (cvt_fmu.variator's helpers wrap these) -------------
@njit(cache=True)
def thrust_ratio(ratio_geom, lam, F_s, use_map, axes, kap):
    """``kappa`` at an operating point: the map's (:func:`map_kappa`) if ``use_map``, else
    :func:`thrust_ratio_literature`."""
    if use_map:
        return map_kappa(ratio_geom, lam, F_s, axes, kap)
    return thrust_ratio_literature(ratio_geom, lam)


@njit(cache=True)
def torque_ratio(tau, r_p, F_s, mu, c):
    """``lambda = |tau| / T_max`` (at most 1; 1 without clamping), with
    ``T_max = 2 mu F_s r_p / cos(beta)`` the primary torque the secondary holds."""
    t_max = torque_capacity(F_s, r_p, mu, c[C_BETA])
    return min(abs(tau) / t_max, 1.0) if t_max > 0.0 else 1.0


@njit(cache=True)
def clamping_force_for_torque(tau, ratio_geom, r_p, c, use_map, axes, kap, cap):
    """Secondary force at which ``tau`` is at the slip limit, ``r_p`` the primary radius at
    ``ratio_geom`` (see ``cvt_fmu.variator.clamping_force_for_torque_N``) [N]."""
    mu = c[C_MU_GROSS]
    f_s = 0.0
    factor = 1.0
    for _ in range(3):  # the map's capacity factor depends (weakly) on the force itself
        # pulley.torque_capacity_Nm solved for the force (in this order of operations)
        f_s = abs(tau) * c[C_COS_BETA] / (2.0 * mu * factor * r_p)
        f_s /= min(1.0, thrust_ratio(ratio_geom, 1.0, f_s, use_map, axes, kap))
        if not use_map:
            break
        factor = map_capacity(ratio_geom, f_s, axes, cap)
    return f_s


@njit(cache=True)
def primary_force_to_hold(ratio_geom, r_p, tau, F_s, c, use_map, axes, kap, cap):
    """``kappa(i, lambda) F_s``, the primary force that holds the ratio, ``r_p`` the primary
    radius at ``ratio_geom`` (see ``cvt_fmu.variator.primary_force_to_hold_N``) [N]."""
    mu = c[C_MU_GROSS]
    if use_map:
        mu *= map_capacity(ratio_geom, F_s, axes, cap)
    lam = torque_ratio(tau, r_p, F_s, mu, c)
    return thrust_ratio(ratio_geom, lam, F_s, use_map, axes, kap) * F_s


@njit(cache=True)
def shift_rate_limits(ratio_geom, r_p, flow, c):
    """``(upshift, downshift)`` largest ``|d i / dt|`` the oil flow allows, ``r_p`` the
    primary radius at ``ratio_geom`` (see ``cvt_fmu.variator.shift_rate_limits_per_s``)
    [1/s]."""
    r_s = ratio_geom * r_p
    wrap_p, wrap_s = _geo.wrap_angles_rad(r_p, r_s, c[C_CENTRE])
    drs_drp = -wrap_p / wrap_s  # along the length, eq. 31
    di_drp = abs((r_p * drs_drp - r_s) / r_p**2)
    drp_up = flow / (c[C_TWO_TAN_BETA] * c[C_A_P])
    drp_down = flow / (c[C_TWO_TAN_BETA] * c[C_A_S]) / abs(drs_drp)
    return di_drp * drp_up, di_drp * drp_down


@njit(cache=True)
def ide_rate(state, c, tau_in, F_p, F_s, mu_gross, use_map, axes, kap):
    """Ide's shift rate ``di/dt = -k |w_in| (F_p - kappa(i, lambda) F_s)`` [1/s]."""
    i, r_p = state[1], state[5]
    kappa = thrust_ratio(i, torque_ratio(tau_in, r_p, F_s, mu_gross, c), F_s, use_map, axes,
                         kap)
    return -c[C_K_SHIFT] * abs(state[0]) * (F_p - kappa * F_s)


@njit(cache=True)
def shift_once(state, c, h, rate, q_max):
    """Move the ratio by ``rate h``, clamped to the end stops and to the radius change
    the oil flow ``q_max`` allows over ``h``; return the filling flow taken [m3/s]."""
    i, r_p = state[1], state[5]
    r_s = i * r_p
    i_new = min(max(i + rate * h, c[C_I_MIN]), c[C_I_MAX])
    if i_new == i:
        return 0.0
    r_p_new = _geo.primary_radius_newton_m(i_new, c[C_LENGTH], c[C_CENTRE], r_p)
    r_s_new = i_new * r_p_new
    # a sheave moves 2 tan(beta) per unit radius: the filling piston takes that volume
    # (the primary on an upshift, the secondary on a downshift; the other one drains)
    dx_max = q_max * h / c[C_TWO_TAN_BETA]
    if r_p_new > r_p and (r_p_new - r_p) * c[C_A_P] > dx_max:
        r_p_new = r_p + dx_max / c[C_A_P]
        r_s_new = _geo.other_radius_m(r_p_new, c[C_LENGTH], c[C_CENTRE], r_s_new, True)
    elif r_s_new > r_s and (r_s_new - r_s) * c[C_A_S] > dx_max:
        r_s_new = r_s + dx_max / c[C_A_S]
        r_p_new = _geo.other_radius_m(r_s_new, c[C_LENGTH], c[C_CENTRE], r_p_new, False)
    # the limited move lies between the old ratio and a clamped one: rounding only
    state[1] = min(max(r_s_new / r_p_new, c[C_I_MIN]), c[C_I_MAX])
    state[5] = r_p_new
    fill = max(r_p_new - r_p, 0.0) * c[C_A_P] + max(r_s_new - r_s, 0.0) * c[C_A_S]
    return c[C_TWO_TAN_BETA] * fill / h


SHIFT_STEP_GROWTH = 0.5
"""Largest change of Ide's rate per shift sub-step, relative to the rate's scale
(``k |w| F_s``): explicit Euler on the ratio stays well inside its stability limit."""


@njit(cache=True)
def shift(state, c, h, tau_in, F_p, F_s, mu_gross, use_map, axes, kap):
    """Move the ratio over ``h``: Ide's law below the flow limit, the flow limit above it,
    clamped to the end stops; return the mean oil flow the filling piston took [m3/s].

    The thrust ratio depends on the ratio itself, so Ide's law is a stiff (or, at high
    load in underdrive, unstable) ODE in ``i``: it is integrated by explicit Euler with
    as many sub-steps as keep ``h_j k |w| F_s |d kappa / d i|`` below
    :data:`SHIFT_STEP_GROWTH` (the slope estimated by a difference over 1 % of ``i``).
    """
    q_max = shift_flow_available(c, state[0], F_p, F_s)
    rate = ide_rate(state, c, tau_in, F_p, F_s, mu_gross, use_map, axes, kap)
    i0, r_p0 = state[1], state[5]
    di = 0.01 * i0
    state[1] = i0 + di if i0 + di <= c[C_I_MAX] else i0 - di
    state[5] = _geo.primary_radius_newton_m(state[1], c[C_LENGTH], c[C_CENTRE], r_p0)
    slope = abs(ide_rate(state, c, tau_in, F_p, F_s, mu_gross, use_map, axes, kap) - rate) / di
    state[1], state[5] = i0, r_p0
    n = min(int(slope * h / SHIFT_STEP_GROWTH) + 1, 64)
    h_j = h / n
    flow = 0.0
    for j in range(n):
        if j > 0:
            rate = ide_rate(state, c, tau_in, F_p, F_s, mu_gross, use_map, axes, kap)
        flow += shift_once(state, c, h_j, rate, q_max) / n
    return flow


@njit(cache=True)
def pump_torque(c, w_pump, F_p, F_s, q_act):
    """Magnitude of the pump's drive torque on the primary shaft [N.m].

    The pump delivers at line pressure ``max(p_p, p_s)`` (``p = F / A``) the flow the
    circuit takes: the leakage ``G (p_p + p_s)``, the filling piston's ``q_act`` and the
    lubrication and cooling flow, which leaves the line through the regulator and so
    costs line pressure too; at most its displacement flow ``D |w| / 2 pi``. Torque =
    ``p_line Q / (eta |w|)``, bounded as ``w -> 0`` by the displacement.
    """
    p_p, p_s = F_p / c[C_A_P], F_s / c[C_A_S]
    flow = c[C_LEAK] * (p_p + p_s) + q_act + c[C_LUBE]
    aw = abs(w_pump)
    per_rad = c[C_PUMP_PER_RAD] if flow >= aw * c[C_PUMP_PER_RAD] else flow / aw
    return max(p_p, p_s) * per_rad / c[C_ETA]


@njit(cache=True)
def substep(state, c, law, h, J, tau_in, u_a, u_b, F_p, F_s, q_act, mu_factor, tau_loss_map,
            sums):
    """One backward-Euler sub-step of the primary; adds its energies to ``sums``
    (w_end, u_end, tau_out, E_in, E_out, E_slip, E_mech, E_pump).

    ``mu_factor`` scales the friction law (the map's capacity factor, 1 without a map),
    so that the transmitted torque and ``torque_capacity`` come from the same friction.
    ``tau_loss_map`` is the map's torque loss [N.m] (0 without one), booked with the
    mechanical loss: a drag on the primary like ``c0``.

    Energies are booked with the sub-step's end speeds, at which backward Euler takes
    the torques: every dissipative torque times its own end speed is >= 0 (a drag torque
    has the sign of ``w_end``, the belt torque that of the end slip speed), so no loss
    can come out negative when a speed reverses within a sub-step. Multiplying the
    momentum balance ``J (w1 - w0) = h (tau_in - T - tau_mech - tau_pump)`` by ``w1``
    leaves ``J (w1 - w0)^2 / 2`` (and the same on the secondary), the integrator's own
    dissipation; it is booked with the mechanical loss, and it vanishes with the step.
    The balance ``E_in = E_out + E_slip + E_mech + E_pump + dE_kin`` then holds exactly.
    """
    r_p = state[5]
    r_s = state[1] * r_p
    w0 = state[0]
    tau_pump_mag = pump_torque(c, w0, F_p, F_s, q_act)
    c_drag = c[C_DRAG] + c[C_TORQUE_LOSS] * abs(state[3]) + tau_loss_map
    # the belt force's scale: the capacity at mu = 1 (the law's coefficient multiplies it)
    c_belt = torque_capacity(min(F_p, F_s), r_p, 1.0, c[C_BETA]) * mu_factor
    lam = c[C_SIGN_LAMBDA]
    x = solve_primary_speed(
        w0, J / h, tau_in, c_belt, r_p, r_s * u_b, c_drag + tau_pump_mag, c[C_DRAG_W], law, lam
    )
    law_id, fp = _fk.unpack(law)
    m, _ = _fk.signed_mu_and_slope(law_id, fp, r_p * x - r_s * u_b, lam)
    torque = c_belt * m
    sgn = x / (abs(x) + W_REG_RAD_S)
    tau_mech = c_drag * sgn + c[C_DRAG_W] * x
    tau_pump = tau_pump_mag * sgn
    # the momentum balance holds exactly with the torques actually applied
    w1 = w0 + h / J * (tau_in - torque - tau_mech - tau_pump)
    torque_s = torque * r_s / r_p
    tau_out = torque_s - c[C_J_S] * (u_b - u_a) / h
    numerical = 0.5 * J * (w1 - w0) ** 2 + 0.5 * c[C_J_S] * (u_b - u_a) ** 2
    sums[0] += w1
    sums[1] += u_b
    sums[2] += tau_out
    sums[3] += tau_in * w1 * h
    sums[4] += tau_out * u_b * h
    sums[5] += torque * (w1 - u_b * r_s / r_p) * h
    sums[6] += tau_mech * w1 * h + numerical
    sums[7] += tau_pump * w1 * h
    state[0], state[3] = w1, torque


@njit(cache=True)
def advance_kernel(state, c, law, axes, kap, cap, loss, use_map, tau_in, w_out, F_p, F_s, J_x,
                   dt, out):
    """One ``advance``: sub-steps, then the step-mean outputs written into ``out``.

    With a map, its torque loss ``loss(i, lambda, F_s) T_max`` (``lambda`` of ``tau_in`` as
    in Ide's rate, ``T_max = 2 mu c F_s r_p / cos(beta)``) drags the primary through the
    step: the loss the detailed model showed at that point.
    """
    n = int(c[C_SUBSTEPS])
    h = dt / n
    J = c[C_J_P] + J_x
    u_prev = state[2] if state[4] != 0.0 else w_out
    e_kin_0 = 0.5 * J * state[0] ** 2 + 0.5 * c[C_J_S] * u_prev**2
    mu_cap, mu_gross = c[C_MU_CAP], c[C_MU_GROSS]
    mu_factor = 1.0
    tau_loss_map = 0.0
    if use_map:
        mu_factor = map_capacity(state[1], F_s, axes, cap)
        mu_cap *= mu_factor
        mu_gross *= mu_factor
        lam = torque_ratio(tau_in, state[5], F_s, mu_gross, c)
        t_max = torque_capacity(F_s, state[5], mu_gross, c[C_BETA])
        tau_loss_map = map_kappa(state[1], lam, F_s, axes, loss) * t_max
    sums = np.zeros(8)
    for j in range(n):
        u_a = u_prev + (w_out - u_prev) * (j / n)
        u_b = u_prev + (w_out - u_prev) * ((j + 1) / n)
        q_act = shift(state, c, h, tau_in, F_p, F_s, mu_gross, use_map, axes, kap)
        substep(state, c, law, h, J, tau_in, u_a, u_b, F_p, F_s, q_act, mu_factor,
                tau_loss_map, sums)
    state[2], state[4] = w_out, 1.0
    i, r_p = state[1], state[5]
    r_s = i * r_p
    w_in, u_mean = sums[0] / n, sums[1] / n
    p_in, p_out = sums[3] / dt, sums[4] / dt
    v_p = w_in * r_p
    ref = v_p if abs(v_p) >= V_REF_M_S else math.copysign(V_REF_M_S, v_p)
    out[O_W_IN] = w_in
    out[O_TAU_OUT] = sums[2] / n
    out[O_RATIO] = w_in / u_mean if abs(u_mean) >= W_RATIO_MIN_RAD_S else i
    out[O_RATIO_GEOM] = i
    out[O_R_P] = r_p
    out[O_R_S] = r_s
    out[O_SLIP] = (v_p - u_mean * r_s) / ref
    out[O_CAPACITY] = torque_capacity(min(F_p, F_s), r_p, mu_cap, c[C_BETA])
    out[O_P_SLIP] = sums[5] / dt
    out[O_P_MECH] = sums[6] / dt
    out[O_P_PUMP] = sums[7] / dt
    out[O_P_LOSS] = out[O_P_SLIP] + out[O_P_MECH] + out[O_P_PUMP]
    e_kin_1 = 0.5 * J * state[0] ** 2 + 0.5 * c[C_J_S] * w_out**2
    # power into the variator counts the kinetic energy its inertias give back
    p_supplied = p_in + max(0.0, (e_kin_0 - e_kin_1) / dt)
    out[O_EFFICIENCY] = p_out / p_supplied if p_out > 0.0 and p_supplied > 0.0 else 0.0
    out[O_P_IN] = p_in
    out[O_P_OUT] = p_out
    out[O_E_KIN] = e_kin_1


# -- one flat buffer per model: a single array crosses the Python-numba boundary ----------
B_STATE, B_CONSTS = 0, 6
B_LAW = B_CONSTS + N_CONSTS
B_AXES = B_LAW + LAW_ARRAY_SIZE
B_USE_MAP = B_AXES + 9
B_TABLES = B_USE_MAP + 1
"""Buffer layout: state (6), consts, law (7), axes (9), use-map flag (1), then the
thrust-ratio table (n_i n_l n_f), the capacity table (n_i n_f), the torque-loss table
(n_i n_l n_f) and the outputs (16)."""


def pack_buffer(state, consts, law, axes, kap, cap, loss, use_map: bool) -> np.ndarray:
    """Concatenate a model's arrays into the buffer :func:`advance_buffer` reads."""
    return np.concatenate([
        np.asarray(state, dtype=np.float64), consts, law, axes, [1.0 if use_map else 0.0],
        np.ravel(kap), np.ravel(cap), np.ravel(loss), np.zeros(N_OUTPUTS),
    ])


@njit("void(float64[::1], float64, float64, float64, float64, float64, float64)", cache=True)
def advance_buffer(buf, tau_in, w_out, F_p, F_s, J_x, dt):
    """:func:`advance_kernel` on the views of a packed buffer (outputs in its last 16).

    Compiled for its one signature: integer inputs are converted, never recompiled.
    """
    ni, nl, nf = int(buf[B_AXES + 2]), int(buf[B_AXES + 5]), int(buf[B_AXES + 8])
    o_cap = B_TABLES + ni * nl * nf
    o_loss = o_cap + ni * nf
    kap = buf[B_TABLES:o_cap].reshape((ni, nl, nf))
    cap = buf[o_cap:o_loss].reshape((ni, nf))
    loss = buf[o_loss:o_loss + ni * nl * nf].reshape((ni, nl, nf))
    advance_kernel(
        buf[B_STATE:B_CONSTS], buf[B_CONSTS:B_LAW], buf[B_LAW:B_AXES], buf[B_AXES:B_USE_MAP],
        kap, cap, loss, buf[B_USE_MAP] != 0.0, tau_in, w_out, F_p, F_s, J_x, dt,
        buf[buf.size - N_OUTPUTS:],
    )
