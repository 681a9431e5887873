r"""The compiled hot loop of the planar multibody chain CVT (section 3.4, eqs. 78-85).

Everything here is plain float math over numpy arrays, compiled with
``numba.njit(cache=True)`` so that a second process loads the machine code from the
cache instead of compiling it again. :mod:`cvt_fmu.chain.packing` packs the parameter
dataclasses into the flat arrays these functions take; the index constants below
name the slots.

The integrator is symplectic (semi-implicit) Euler with the link-pulley friction
treated implicitly per link: the friction of eq. 85 is written as a frozen viscous
coefficient times the new relative velocity, ``F_f = -c(g_old) g_new`` with
``c = 2 mu(|g|) N / sqrt(|g|^2 + v_reg^2)`` (two sheave faces per bolt), which is
unconditionally stable however steep the friction characteristic is at zero slip
(case 1: ``(mu0 - a) / b = 24.7 s/m``, times a normal force of kN, on a 0.11 kg link).
The rest (link springs and dampers of Fig. 3.16, bolt springs of eq. 83, sheave and
pulley dynamics) is explicit.

Friction laws cannot be dataclasses inside numba: a law is its kernel id and float
parameter array (:func:`cvt_fmu.friction.kernel_args`), evaluated by the compiled laws of
:mod:`cvt_fmu.friction.kernels`; only LuGre's per-link bristle state is handled here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import pulley as _pulley
from ..friction import kernels as _fk
from ..friction.ids import LAW_LUGRE, LUGRE_SIGMA0, LUGRE_SIGMA1, LUGRE_SIGMA2

# -- parameter vector slots --------------------------------------------------------------
P_MASS = 0  # link mass [kg]
P_J = 1  # link moment of inertia [kg m^2]
P_HALF_LEN = 2  # half the link length: joint points at +-P_HALF_LEN on the link axis [m]
P_KB = 3  # bolt stiffness K_b [N/m], eq. 83
P_SHEAVE_MASS = 4  # movable sheave mass [kg]
P_SHEAVE_DAMP = 5  # movable sheave axial damping [N s/m]
P_K1, P_K2, P_K3 = 6, 7, 8  # clearance law stiffnesses [N/m], Fig. 3.16 / Table 5.2
P_B1, P_B2, P_B3 = 9, 10, 11  # clearance law damping [N s/m]
P_EPS_MIN, P_EPS_MAX = 12, 13  # clearance breakpoints [m]
P_V_REG = 14  # slip speed regularising the direction g/|g| of eq. 85 [m/s]
P_FIXED_GROOVE = 15  # 1: sheaves held at the reference groove (chapter 5), 0: clamped
P_PULLEY0 = 16  # first slot of the pulley blocks, P_PULLEY_STRIDE each
P_PULLEY_STRIDE = 8
PP_CX, PP_CY, PP_RG, PP_TANB, PP_COSB, PP_JP, PP_ENTRY = 0, 1, 2, 3, 4, 5, 6
PP_HELD = 7  # 1: this movable sheave is held at its present opening (its axial force a reaction)
N_PARAMS = P_PULLEY0 + 2 * P_PULLEY_STRIDE

# -- input vector slots ------------------------------------------------------------------
U_TAU_IN = 0  # torque on the driver [N m]
U_TAU_LOAD = 1  # load torque on the driven pulley [N m] (torque mode)
U_W_OUT = 2  # imposed driven speed [rad/s] (speed mode)
U_SPEED_MODE = 3  # 1: driven speed imposed, 0: load torque imposed
U_F_P, U_F_S = 4, 5  # clamping forces on the driver and driven movable sheaves [N]
U_DELTA1, U_THETAC1, U_DELTA2, U_THETAC2 = 6, 7, 8, 9  # Sferra eq. 20, per pulley
U_J_EXTRA = 10  # inertia coupled to the driver shaft upstream [kg m^2]
N_INPUTS = 11

# -- pulley state columns: angle, speed, axial opening of the groove, its rate -----------
S_PHI, S_OMEGA, S_OPEN, S_OPEN_DOT = 0, 1, 2, 3

# -- record columns (the CVTStat record of Appendix C for the tracked link, and more) -----
R_TIME = 0
R_DIST_DRIVER = 1  # distance of the tracked link to the driver centre [m]
R_DIST_DRIVEN = 2
R_CONTACT = 3  # -1 free strand, 0 driver, 1 driven
R_NORMAL = 4  # normal force per sheave face N, eq. 84 [N]
R_FRICTION_RADIAL = 5  # radial friction per face, in the sheave plane [N]
R_FRICTION_TANGENTIAL = 6  # tangential friction per face [N]
R_VEL_RADIAL = 7  # relative sliding speed along the face, radial [m/s]
R_VEL_TANGENTIAL = 8  # relative tangential speed link - pulley surface [m/s]
R_MU = 9
R_SLIP_ANGLE = 10  # angle of the relative velocity from the tangential direction [rad]
R_SPRING = 11  # force in the tracked link's leading force element [N]
R_TENSION = 12  # mean of its leading and trailing force elements [N]
R_BOLT = 13  # bolt force F_b, eq. 83 [N]
R_W1, R_W2 = 14, 15  # pulley speeds [rad/s]
R_TQ1, R_TQ2 = 16, 17  # chain friction torque on each pulley [N m]
R_AX1, R_AX2 = 18, 19  # axial force on each movable sheave, sum of F_b [N]
R_OPEN1, R_OPEN2 = 20, 21  # axial opening of each groove [m]
R_RUN1, R_RUN2 = 22, 23  # running radius: mean distance of the links in contact [m]
R_NCONTACT1, R_NCONTACT2 = 24, 25
N_RECORD = 26

# -- accumulator slots (means over one call) ---------------------------------------------
A_TQ1, A_TQ2, A_AX1, A_AX2, A_RUN1, A_RUN2, A_STEPS = 0, 1, 2, 3, 4, 5, 6
A_NRHO1 = 7  # sum over driver contacts of 2 N rho: the torque capacity is mu times this
A_W1, A_W2 = 8, 9  # pulley speeds
A_P_SLIP = 10  # power dissipated by sliding at the bolt contacts [W]
A_P_DAMP = 11  # power dissipated in the link dampers [W]
A_P_SHEAVE = 12  # power dissipated in the movable sheaves' axial dampers [W]
A_P_CLAMP = 13  # power the clamping forces deliver to the sheaves [W]
N_ACC = 14

_axial_opening_m = njit(cache=True)(_pulley.axial_opening_m)


@njit(cache=True)
def clearance_force(prm, d):
    """Force [N] and damping [N s/m] of a link force element stretched by ``d >= 0``.

    Fig. 3.16b: a hardening piecewise-linear law, slope ``k1`` up to ``eps_min``, ``k2``
    up to ``eps_max``, ``k3`` beyond, continuous in force; the damping of the active
    segment (Table 5.2's ``b1..b3``).
    """
    e1 = prm[P_EPS_MIN]
    e2 = prm[P_EPS_MAX]
    if d <= e1:
        return prm[P_K1] * d, prm[P_B1]
    f1 = prm[P_K1] * e1
    if d <= e2:
        return f1 + prm[P_K2] * (d - e1), prm[P_B2]
    return f1 + prm[P_K2] * (e2 - e1) + prm[P_K3] * (d - e2), prm[P_B3]


@njit(cache=True)
def clearance_energy(prm, d):
    """Potential energy [J] stored in a force element stretched by ``d >= 0``."""
    e1 = prm[P_EPS_MIN]
    e2 = prm[P_EPS_MAX]
    if d <= e1:
        return 0.5 * prm[P_K1] * d * d
    energy = 0.5 * prm[P_K1] * e1 * e1
    f1 = prm[P_K1] * e1
    if d <= e2:
        x = d - e1
        return energy + f1 * x + 0.5 * prm[P_K2] * x * x
    x = e2 - e1
    energy += f1 * x + 0.5 * prm[P_K2] * x * x
    f2 = f1 + prm[P_K2] * x
    y = d - e2
    return energy + f2 * y + 0.5 * prm[P_K3] * y * y


@njit(cache=True)
def _element_forces(q, v, prm, force, spring, cos_t, sin_t, acc):
    """Link force elements: forces and torques on every link, and each element's force.

    Element ``i`` joins the leading joint of link ``i`` to the trailing joint of link
    ``i + 1`` (a zero-length force element: the joints coincide when it is unloaded).
    ``cos_t``, ``sin_t`` are scratch arrays for the links' axis directions; the damper
    dissipation is added to ``acc[A_P_DAMP]``.
    """
    n = q.shape[0]
    hl = prm[P_HALF_LEN]
    for i in range(n):
        cos_t[i] = math.cos(q[i, 2])
        sin_t[i] = math.sin(q[i, 2])
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ci, si = cos_t[i], sin_t[i]
        cj, sj = cos_t[j], sin_t[j]
        dx = (q[j, 0] - hl * cj) - (q[i, 0] + hl * ci)
        dy = (q[j, 1] - hl * sj) - (q[i, 1] + hl * si)
        dist = math.sqrt(dx * dx + dy * dy)
        if dist < 1e-15:
            spring[i] = 0.0
            continue
        nx, ny = dx / dist, dy / dist
        dvx = (v[j, 0] + v[j, 2] * hl * sj) - (v[i, 0] - v[i, 2] * hl * si)
        dvy = (v[j, 1] - v[j, 2] * hl * cj) - (v[i, 1] + v[i, 2] * hl * ci)
        f_spring, damping = clearance_force(prm, dist)
        rate = dvx * nx + dvy * ny
        f = f_spring + damping * rate
        acc[A_P_DAMP] += damping * rate * rate
        spring[i] = f
        fx, fy = f * nx, f * ny
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += hl * (ci * fy - si * fx)
        force[j, 0] -= fx
        force[j, 1] -= fy
        force[j, 2] += hl * (cj * fy - sj * fx)


@njit(cache=True)
def _wrap_angle(a):
    two_pi = 2.0 * math.pi
    a = a % two_pi
    return a + two_pi if a < 0.0 else a


@njit(cache=True)
def step_chain(
    q, v, pul, z, fr_prev, contact, prm, law_id, fp, u, dt, n_steps, rec_every, track,
    rec, link_xy, rec_start, acc,
):
    """Advance the chain CVT by ``n_steps`` steps of ``dt``; return the records written.

    Parameters
    ----------
    q, v
        Link positions ``(x, y, theta)`` and velocities, shape (n, 3), updated in place.
    pul
        Pulley states (angle, speed, groove opening, its rate), shape (2, 4), in place.
    z
        LuGre bristle deflection per link in the sheave plane (radial, tangential), (n, 2).
    fr_prev
        Radial friction per face of the previous step (enters eq. 84), shape (n,).
    contact
        Pulley each link touches (-1 none), shape (n,), int64.
    prm, law_id, fp, u
        Parameter vector (``P_*``), friction law id and parameters, inputs (``U_*``).
    rec_every, track, rec, link_xy, rec_start
        Write a record every ``rec_every`` steps (0: never) for link ``track`` into
        ``rec[rec_start + k]`` and every link's position into ``link_xy[rec_start + k]``.
    acc
        Accumulators (``A_*``) summed over the steps.
    """
    n = q.shape[0]
    m = prm[P_MASS]
    jl = prm[P_J]
    kb = prm[P_KB]
    v_reg2 = prm[P_V_REG] ** 2
    lugre = law_id == LAW_LUGRE
    force = np.zeros((n, 3))
    spring = np.zeros(n)
    fb = np.zeros(n)
    normal = np.zeros(n)
    mu_now = np.zeros(n)
    c_face = np.zeros(n)
    ft_face = np.zeros(n)
    rho_arr = np.zeros(n)
    cos_t = np.zeros(n)
    sin_t = np.zeros(n)
    tq = np.zeros(2)
    ax = np.zeros(2)
    run = np.zeros(2)
    ncont = np.zeros(2)
    tq_mean = np.zeros(2)  # torques and axial forces are recorded as means over the
    ax_mean = np.zeros(2)  # record interval, so that decimation does not alias them
    n_int = 0
    n_rec = 0
    for step in range(n_steps):
        force[:, :] = 0.0
        _element_forces(q, v, prm, force, spring, cos_t, sin_t, acc)
        tq[:] = 0.0
        ax[:] = 0.0
        run[:] = 0.0
        ncont[:] = 0.0
        # -- bolt contact, eqs. 83-85: explicit part, implicit friction coefficient ------
        for i in range(n):
            cp = -1
            for p in range(2):
                base = P_PULLEY0 + p * P_PULLEY_STRIDE
                dx = q[i, 0] - prm[base + PP_CX]
                dy = q[i, 1] - prm[base + PP_CY]
                rg = prm[base + PP_RG]
                tanb = prm[base + PP_TANB]
                # a closed groove (opening < 0) reaches out beyond rg; 5 % for Sferra's u
                r_screen = 1.05 * (rg + max(0.0, -pul[p, S_OPEN]) / (2.0 * tanb))
                rho2 = dx * dx + dy * dy
                if rho2 > r_screen * r_screen:
                    continue
                rho = math.sqrt(rho2)
                delta = u[U_DELTA1 + 2 * p]
                widening = 0.0
                if delta != 0.0:
                    theta = _wrap_angle(math.atan2(dy, dx) - prm[base + PP_ENTRY])
                    widening = _axial_opening_m(rho, theta, u[U_THETAC1 + 2 * p], delta)
                compression = 2.0 * (rg - rho) * tanb - pul[p, S_OPEN] - widening
                if compression <= 0.0:
                    continue
                cp = p
                cosb = prm[base + PP_COSB]
                f_bolt = kb * compression
                erx, ery = dx / rho, dy / rho
                g_r = (v[i, 0] * erx + v[i, 1] * ery) / cosb
                g_t = -v[i, 0] * ery + v[i, 1] * erx - pul[p, S_OMEGA] * rho
                g = math.sqrt(g_r * g_r + g_t * g_t)
                n_face = f_bolt / cosb + fr_prev[i] * tanb  # eq. 84, F_r lagged one step
                if n_face < 0.0:
                    n_face = 0.0
                fr_exp, ft_exp = 0.0, 0.0
                if lugre:
                    if contact[i] != p:
                        z[i, 0] = 0.0
                        z[i, 1] = 0.0
                    sigma0, sigma1 = fp[LUGRE_SIGMA0], fp[LUGRE_SIGMA1]
                    sigma2 = fp[LUGRE_SIGMA2]
                    gs = _fk.lugre_g(fp, g)
                    rate = sigma0 * g / gs
                    if rate > 0.0:
                        decay = math.exp(-rate * dt)
                        zs_r, zs_t = gs * g_r / (sigma0 * g), gs * g_t / (sigma0 * g)
                        z[i, 0] = zs_r + (z[i, 0] - zs_r) * decay
                        z[i, 1] = zs_t + (z[i, 1] - zs_t) * decay
                    else:
                        z[i, 0] += g_r * dt
                        z[i, 1] += g_t * dt
                    # sigma0 z + sigma1 (g - rate z) + sigma2 g: the g terms go implicit
                    fr_exp = -n_face * (sigma0 - sigma1 * rate) * z[i, 0]
                    ft_exp = -n_face * (sigma0 - sigma1 * rate) * z[i, 1]
                    c_face[i] = n_face * (sigma1 + sigma2)
                    mr = (sigma0 - sigma1 * rate) * z[i, 0] + (sigma1 + sigma2) * g_r
                    mt = (sigma0 - sigma1 * rate) * z[i, 1] + (sigma1 + sigma2) * g_t
                    mu_now[i] = math.sqrt(mr * mr + mt * mt)
                else:
                    mu, _ = _fk.mu_and_slope(law_id, fp, g)
                    mu_now[i] = mu
                    c_face[i] = n_face * mu / math.sqrt(g * g + v_reg2)
                # in-plane radial: 2 (N sin b + F_r cos b) = 2 F_b tan b + 2 F_r / cos b
                f_rad = 2.0 * f_bolt * tanb + 2.0 * fr_exp / cosb
                f_tan = 2.0 * ft_exp
                force[i, 0] += f_rad * erx - f_tan * ery
                force[i, 1] += f_rad * ery + f_tan * erx
                fr_prev[i] = fr_exp
                ft_face[i] = ft_exp
                fb[i] = f_bolt
                normal[i] = n_face
                rho_arr[i] = rho
                ax[p] += f_bolt
                if p == 0:
                    acc[A_NRHO1] += 2.0 * n_face * rho
                run[p] += rho
                ncont[p] += 1.0
                break
            contact[i] = cp
            if cp < 0:
                fr_prev[i] = 0.0
                fb[i] = 0.0
                normal[i] = 0.0
                mu_now[i] = 0.0
                ft_face[i] = 0.0
        # -- velocities: explicit forces, then the implicit friction per link ------------
        for i in range(n):
            vx = v[i, 0] + dt * force[i, 0] / m
            vy = v[i, 1] + dt * force[i, 1] / m
            v[i, 2] += dt * force[i, 2] / jl
            p = contact[i]
            if p >= 0:
                base = P_PULLEY0 + p * P_PULLEY_STRIDE
                cosb = prm[base + PP_COSB]
                rho = rho_arr[i]
                erx = (q[i, 0] - prm[base + PP_CX]) / rho
                ery = (q[i, 1] - prm[base + PP_CY]) / rho
                vr = vx * erx + vy * ery
                vt = -vx * ery + vy * erx
                c_t = 2.0 * c_face[i]
                c_r = c_t / (cosb * cosb)
                w_surface = pul[p, S_OMEGA] * rho
                vr_new = m * vr / (m + dt * c_r)
                vt_new = (m * vt + dt * c_t * w_surface) / (m + dt * c_t)
                # friction per face: radial along the face, tangential
                fr_face = fr_prev[i] - 0.5 * c_t * vr_new / cosb
                ft = ft_face[i] - 0.5 * c_t * (vt_new - w_surface)
                fr_prev[i] = fr_face
                ft_face[i] = ft
                tq[p] -= 2.0 * ft * rho
                acc[A_P_SLIP] -= 2.0 * (fr_face * vr_new / cosb + ft * (vt_new - w_surface))
                vx = vr_new * erx - vt_new * ery
                vy = vr_new * ery + vt_new * erx
            v[i, 0] = vx
            v[i, 1] = vy
        # -- positions ----------------------------------------------------------------
        for i in range(n):
            q[i, 0] += dt * v[i, 0]
            q[i, 1] += dt * v[i, 1]
            q[i, 2] += dt * v[i, 2]
        # -- pulleys and movable sheaves --------------------------------------------------
        jp1 = prm[P_PULLEY0 + PP_JP] + u[U_J_EXTRA]
        jp2 = prm[P_PULLEY0 + P_PULLEY_STRIDE + PP_JP]
        pul[0, S_OMEGA] += dt * (u[U_TAU_IN] + tq[0]) / jp1
        if u[U_SPEED_MODE] > 0.5:
            pul[1, S_OMEGA] = u[U_W_OUT]
        else:
            pul[1, S_OMEGA] += dt * (tq[1] - u[U_TAU_LOAD]) / jp2
        for p in range(2):
            pul[p, S_PHI] += dt * pul[p, S_OMEGA]
            held = prm[P_PULLEY0 + p * P_PULLEY_STRIDE + PP_HELD] > 0.5
            if prm[P_FIXED_GROOVE] < 0.5 and not held:
                ms = prm[P_SHEAVE_MASS]
                h_c = dt * prm[P_SHEAVE_DAMP] / ms
                f_clamp = u[U_F_P] if p == 0 else u[U_F_S]
                pul[p, S_OPEN_DOT] = (pul[p, S_OPEN_DOT] + dt * (ax[p] - f_clamp) / ms) / (
                    1.0 + h_c
                )
                pul[p, S_OPEN] += dt * pul[p, S_OPEN_DOT]
                acc[A_P_SHEAVE] += prm[P_SHEAVE_DAMP] * pul[p, S_OPEN_DOT] ** 2
                acc[A_P_CLAMP] -= f_clamp * pul[p, S_OPEN_DOT]
        for p in range(2):
            run[p] = run[p] / ncont[p] if ncont[p] > 0 else math.nan
        acc[A_TQ1] += tq[0]
        acc[A_TQ2] += tq[1]
        acc[A_AX1] += ax[0]
        acc[A_AX2] += ax[1]
        acc[A_RUN1] += run[0] if ncont[0] > 0 else 0.0
        acc[A_RUN2] += run[1] if ncont[1] > 0 else 0.0
        acc[A_STEPS] += 1.0
        acc[A_W1] += pul[0, S_OMEGA]
        acc[A_W2] += pul[1, S_OMEGA]
        for p in range(2):
            tq_mean[p] += tq[p]
            ax_mean[p] += ax[p]
        n_int += 1
        # -- record ---------------------------------------------------------------------
        if rec_every > 0 and (step + 1) % rec_every == 0:
            k = rec_start + n_rec
            if k < rec.shape[0]:
                for p in range(2):
                    tq_mean[p] /= n_int
                    ax_mean[p] /= n_int
                _record(rec[k], q, v, pul, prm, contact, spring, fb, normal, fr_prev,
                        ft_face, mu_now, track, tq_mean, ax_mean, run, ncont)
                for i in range(n):
                    link_xy[k, i, 0] = q[i, 0]
                    link_xy[k, i, 1] = q[i, 1]
                n_rec += 1
            tq_mean[:] = 0.0
            ax_mean[:] = 0.0
            n_int = 0
    return n_rec


@njit(cache=True)
def _record(row, q, v, pul, prm, contact, spring, fb, normal, fr_face, ft_face, mu_now,
            track, tq, ax, run, ncont):
    """Fill one CVTStat record (Appendix C) for link ``track``."""
    n = q.shape[0]
    i = track
    for p in range(2):
        base = P_PULLEY0 + p * P_PULLEY_STRIDE
        dx = q[i, 0] - prm[base + PP_CX]
        dy = q[i, 1] - prm[base + PP_CY]
        row[R_DIST_DRIVER + p] = math.sqrt(dx * dx + dy * dy)
    p = contact[i]
    row[R_CONTACT] = p
    row[R_NORMAL] = normal[i]
    row[R_FRICTION_RADIAL] = fr_face[i]
    row[R_FRICTION_TANGENTIAL] = ft_face[i]
    row[R_VEL_RADIAL] = 0.0
    row[R_VEL_TANGENTIAL] = 0.0
    row[R_SLIP_ANGLE] = 0.0
    if p >= 0:
        base = P_PULLEY0 + p * P_PULLEY_STRIDE
        dx = q[i, 0] - prm[base + PP_CX]
        dy = q[i, 1] - prm[base + PP_CY]
        rho = math.sqrt(dx * dx + dy * dy)
        erx, ery = dx / rho, dy / rho
        g_r = (v[i, 0] * erx + v[i, 1] * ery) / prm[base + PP_COSB]
        g_t = -v[i, 0] * ery + v[i, 1] * erx - pul[p, S_OMEGA] * rho
        row[R_VEL_RADIAL] = g_r
        row[R_VEL_TANGENTIAL] = g_t
        row[R_SLIP_ANGLE] = math.atan2(g_r, g_t)
    row[R_MU] = mu_now[i]
    row[R_SPRING] = spring[i]
    row[R_TENSION] = 0.5 * (spring[i] + spring[i - 1 if i > 0 else n - 1])
    row[R_BOLT] = fb[i]
    row[R_W1] = pul[0, S_OMEGA]
    row[R_W2] = pul[1, S_OMEGA]
    row[R_TQ1] = tq[0]
    row[R_TQ2] = tq[1]
    row[R_AX1] = ax[0]
    row[R_AX2] = ax[1]
    row[R_OPEN1] = pul[0, S_OPEN]
    row[R_OPEN2] = pul[1, S_OPEN]
    row[R_RUN1] = run[0]
    row[R_RUN2] = run[1]
    row[R_NCONTACT1] = ncont[0]
    row[R_NCONTACT2] = ncont[1]


@njit(cache=True)
def chain_energy(q, v, pul, prm, u):
    """Mechanical energy [J]: kinetic energy of links, pulleys (and movable sheaves when
    clamped), potential energy of the link elements and the bolts.

    The potential of the bolts is ``K_b c^2 / 2`` with ``c`` the compression of eq. 83
    (without the Sferra widening, which is a prescribed geometry, not a potential).
    """
    n = q.shape[0]
    m = prm[P_MASS]
    jl = prm[P_J]
    hl = prm[P_HALF_LEN]
    energy = 0.0
    for i in range(n):
        energy += 0.5 * m * (v[i, 0] ** 2 + v[i, 1] ** 2) + 0.5 * jl * v[i, 2] ** 2
        j = i + 1 if i + 1 < n else 0
        dx = (q[j, 0] - hl * math.cos(q[j, 2])) - (q[i, 0] + hl * math.cos(q[i, 2]))
        dy = (q[j, 1] - hl * math.sin(q[j, 2])) - (q[i, 1] + hl * math.sin(q[i, 2]))
        energy += clearance_energy(prm, math.sqrt(dx * dx + dy * dy))
        for p in range(2):
            base = P_PULLEY0 + p * P_PULLEY_STRIDE
            rho = math.hypot(q[i, 0] - prm[base + PP_CX], q[i, 1] - prm[base + PP_CY])
            c = 2.0 * (prm[base + PP_RG] - rho) * prm[base + PP_TANB] - pul[p, S_OPEN]
            if c > 0.0:
                energy += 0.5 * prm[P_KB] * c * c
    for p in range(2):
        energy += 0.5 * prm[P_PULLEY0 + p * P_PULLEY_STRIDE + PP_JP] * pul[p, S_OMEGA] ** 2
        if prm[P_FIXED_GROOVE] < 0.5:
            energy += 0.5 * prm[P_SHEAVE_MASS] * pul[p, S_OPEN_DOT] ** 2
    return energy
