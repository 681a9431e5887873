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

One step of :func:`step_chain`, a compiled helper each: the link force elements
(:func:`_element_forces`), the bolt contacts (:func:`_contact_forces`: the contact search
and eqs. 83-85, with Sferra's widening and LuGre's bristles in helpers of their own), the
velocities with the implicit friction (:func:`_velocities`), the positions, the pulleys
and movable sheaves (:func:`_pulleys`), the step's sums (:func:`_close_step`) and, every
record interval, the record (:func:`_record`). The arguments travel as a few named
tuples of arrays (:data:`ChainState`, :data:`ChainModel`, :data:`Recording`,
:data:`LinkWork`, :data:`PulleySums`). The contact search stays in the loop of the
contact forces: as a pass of its own (or a per-link function) the step ran 15-25 %
slower; as it is, the step costs about 5 % more than the single 229-line loop it replaces.
"""

from __future__ import annotations

import math
from collections import namedtuple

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

_axial_opening_m = njit(cache=True)(_pulley.axial_opening_m)

# -- the arguments of the compiled step, grouped (numba takes named tuples of arrays) -----
ChainState = namedtuple("ChainState", ["q", "v", "pulleys", "bristle", "fr_prev", "contact"])
ChainState.__doc__ = """The chain's state, updated in place by :func:`step_chain`.

``q``, ``v``: link positions ``(x, y, theta)`` and velocities, (n, 3); ``pulleys``: per
pulley the columns ``S_*`` (angle, speed, groove opening, its rate), (2, 4); ``bristle``:
LuGre's bristle deflection per link in the sheave plane (radial, tangential), (n, 2);
``fr_prev``: radial friction per face of the last step (it enters eq. 84), (n,);
``contact``: the pulley each link touches (-1 none), (n,) int64."""

ChainModel = namedtuple("ChainModel", ["prm", "law_id", "law_params"])
ChainModel.__doc__ = """The compiled step's parameters: the vector of slots ``P_*`` and
the friction law as its kernel id and parameter array (:func:`cvt_fmu.friction.kernel_args`)."""

Recording = namedtuple("Recording", ["every", "track", "rows", "link_xy", "start"])
Recording.__doc__ = """Where :func:`step_chain` records: every ``every`` steps (0: never)
the CVTStat row of link ``track`` into ``rows[start + k]`` (columns ``R_*``) and every
link's position into ``link_xy[start + k]``, while rows remain."""

LinkWork = namedtuple("LinkWork", [
    "force", "spring", "bolt", "normal", "mu", "c_face", "ft_face", "rho", "cos_t", "sin_t",
])
LinkWork.__doc__ = """Per-link scratch of one step: the force (n, 3) on each link, its
leading element's force ``spring``, its bolt force, normal force and friction
coefficient, the frozen friction coefficient ``c_face`` and the explicit tangential
friction ``ft_face`` per face, its distance ``rho`` from the pulley it touches, its axis
direction."""

PulleySums = namedtuple("PulleySums", [
    "torque", "axial", "run", "n_contact", "torque_mean", "axial_mean",
])
PulleySums.__doc__ = """Per-pulley sums of one step, (2,) each: the chain torque, the
axial force, the running radius (a sum over the links in contact, then their mean), the
contacts; and the torque and axial force summed over the record interval (recorded as
means over it, so that decimation does not alias them)."""


@njit(cache=True)
def _links_work(n):
    """A zeroed :data:`LinkWork` for ``n`` links."""
    return LinkWork(np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                    np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))


@njit(cache=True)
def _pulley_sums():
    """Zeroed :data:`PulleySums`."""
    return PulleySums(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2),
                      np.zeros(2))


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
def _element_forces(q, v, prm, links, acc):
    """Link force elements: forces and torques on every link, and each element's force.

    Element ``i`` joins the leading joint of link ``i`` to the trailing joint of link
    ``i + 1`` (a zero-length force element: the joints coincide when it is unloaded).
    Fills ``links.force``, ``links.spring`` and the axis directions ``links.cos_t``,
    ``links.sin_t``; the
    damper dissipation is added to ``acc[A_P_DAMP]``.
    """
    n = q.shape[0]
    hl = prm[P_HALF_LEN]
    force, spring, cos_t, sin_t = links.force, links.spring, links.cos_t, links.sin_t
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


@njit(cache=True, inline="always")
def _widening_m(dx, dy, rho, p, prm, u):
    """Sferra's axial widening ``u`` (eq. 18) of pulley ``p`` at a bolt at ``(dx, dy)``
    from its centre, at its angle from the wrap entrance (0 with the deformation off)."""
    delta = u[U_DELTA1 + 2 * p]
    if delta == 0.0:
        return 0.0
    theta = _wrap_angle(math.atan2(dy, dx) - prm[P_PULLEY0 + p * P_PULLEY_STRIDE + PP_ENTRY])
    return _axial_opening_m(rho, theta, u[U_THETAC1 + 2 * p], delta)


@njit(cache=True, inline="always")
def _lugre_friction(z, i, fp, g_r, g_t, g, n_face, dt):
    """LuGre at link ``i``: the bristle step and the friction per face split in two.

    The bristle deflection ``z[i]`` (in the sheave plane) takes the exact exponential
    step of ``LuGre.advance`` with ``|g|``; of ``sigma0 z + sigma1 (g - rate z) +
    sigma2 g`` the ``z`` terms are explicit and the ``g`` terms go into the implicit
    coefficient. Returns ``(F_r explicit, F_t explicit, c_face, mu)``.
    """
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
    fr_exp = -n_face * (sigma0 - sigma1 * rate) * z[i, 0]
    ft_exp = -n_face * (sigma0 - sigma1 * rate) * z[i, 1]
    c_face = n_face * (sigma1 + sigma2)
    mr = (sigma0 - sigma1 * rate) * z[i, 0] + (sigma1 + sigma2) * g_r
    mt = (sigma0 - sigma1 * rate) * z[i, 1] + (sigma1 + sigma2) * g_t
    return fr_exp, ft_exp, c_face, math.sqrt(mr * mr + mt * mt)


@njit(cache=True, inline="always")
def _contact_forces(st, model, u, dt, links, sums, acc):
    """Bolt contact of every link, eqs. 83-85, on the first pulley whose sheaves
    compress its bolt: the explicit part of the forces on the link, the rest as the
    frozen friction coefficient ``links.c_face`` of the implicit velocity step
    (:func:`_velocities`); per pulley the axial force, running radius and contacts. A
    link off the sheaves carries none."""
    # the arrays as locals: read from the tuples inside the loop they cost ~10 % of a step
    q, v, pul, z, fr_prev, contact = st.q, st.v, st.pulleys, st.bristle, st.fr_prev, st.contact
    prm, law_id, fp = model.prm, model.law_id, model.law_params
    force, bolt, normal, mu_a, c_face, ft_face, rho_a = (
        links.force, links.bolt, links.normal, links.mu, links.c_face, links.ft_face, links.rho)
    axial, run, n_contact = sums.axial, sums.run, sums.n_contact
    kb = prm[P_KB]
    v_reg2 = prm[P_V_REG] ** 2
    lugre = law_id == LAW_LUGRE
    for i in range(q.shape[0]):
        contact_p = -1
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
            compression = 2.0 * (rg - rho) * tanb - pul[p, S_OPEN] - _widening_m(
                dx, dy, rho, p, prm, u)
            if compression <= 0.0:
                continue
            contact_p = p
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
                if contact[i] != p:  # entering a wrap: the bristles start relaxed
                    z[i, 0] = 0.0
                    z[i, 1] = 0.0
                fr_exp, ft_exp, c, mu = _lugre_friction(z, i, fp, g_r, g_t, g, n_face, dt)
                c_face[i] = c
                mu_a[i] = mu
            else:
                mu, _ = _fk.mu_and_slope(law_id, fp, g)
                mu_a[i] = mu
                c_face[i] = n_face * mu / math.sqrt(g * g + v_reg2)
            # in-plane radial: 2 (N sin b + F_r cos b) = 2 F_b tan b + 2 F_r / cos b
            f_rad = 2.0 * f_bolt * tanb + 2.0 * fr_exp / cosb
            f_tan = 2.0 * ft_exp
            force[i, 0] += f_rad * erx - f_tan * ery
            force[i, 1] += f_rad * ery + f_tan * erx
            fr_prev[i] = fr_exp
            ft_face[i] = ft_exp
            bolt[i] = f_bolt
            normal[i] = n_face
            rho_a[i] = rho
            axial[p] += f_bolt
            if p == 0:
                acc[A_NRHO1] += 2.0 * n_face * rho
            run[p] += rho
            n_contact[p] += 1.0
            break
        contact[i] = contact_p
        if contact_p < 0:
            fr_prev[i] = 0.0
            bolt[i] = 0.0
            normal[i] = 0.0
            mu_a[i] = 0.0
            ft_face[i] = 0.0


@njit(cache=True)
def _velocities(st, prm, dt, links, torque, acc):
    """Symplectic Euler's velocity step: the explicit forces, then per link in contact
    the friction implicit in the new sliding velocity (``F = -c g_new``), which is
    unconditionally stable however steep ``mu(v)`` is at zero slip; the reaction torque
    on the pulley into ``torque``, the sliding power into ``acc[A_P_SLIP]``."""
    m = prm[P_MASS]
    jl = prm[P_J]
    q, v, pul, contact, fr_prev = st.q, st.v, st.pulleys, st.contact, st.fr_prev
    force, rho_a, c_face, ft_face = links.force, links.rho, links.c_face, links.ft_face
    for i in range(q.shape[0]):
        vx = v[i, 0] + dt * force[i, 0] / m
        vy = v[i, 1] + dt * force[i, 1] / m
        v[i, 2] += dt * force[i, 2] / jl
        p = contact[i]
        if p >= 0:
            base = P_PULLEY0 + p * P_PULLEY_STRIDE
            cosb = prm[base + PP_COSB]
            rho = rho_a[i]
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
            torque[p] -= 2.0 * ft * rho
            acc[A_P_SLIP] -= 2.0 * (fr_face * vr_new / cosb + ft * (vt_new - w_surface))
            vx = vr_new * erx - vt_new * ery
            vy = vr_new * ery + vt_new * erx
        v[i, 0] = vx
        v[i, 1] = vy


@njit(cache=True)
def _positions(q, v, dt):
    """Symplectic Euler's position step, with the new velocities."""
    for i in range(q.shape[0]):
        q[i, 0] += dt * v[i, 0]
        q[i, 1] += dt * v[i, 1]
        q[i, 2] += dt * v[i, 2]


@njit(cache=True)
def _pulleys(pul, prm, u, dt, tq, ax, acc):
    """The pulleys (eq. 82: input torque on the driver; a load torque or an imposed speed
    on the driven pulley) and, clamped, each movable sheave ``m_s s'' = sum(F_b) -
    F_clamp - c_s s'`` with its damper implicit; dissipation and clamping work into
    ``acc``."""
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


@njit(cache=True)
def _close_step(pul, torque, axial, run, ncont, torque_mean, axial_mean, acc):
    """Running radii as means over the links in contact (NaN with none); the step's
    torques, axial forces, radii and speeds into the accumulators and the record
    interval's sums (torques and axial forces are recorded as means over the interval,
    so that decimation does not alias them)."""
    for p in range(2):
        run[p] = run[p] / ncont[p] if ncont[p] > 0 else math.nan
    acc[A_TQ1] += torque[0]
    acc[A_TQ2] += torque[1]
    acc[A_AX1] += axial[0]
    acc[A_AX2] += axial[1]
    acc[A_RUN1] += run[0] if ncont[0] > 0 else 0.0
    acc[A_RUN2] += run[1] if ncont[1] > 0 else 0.0
    acc[A_STEPS] += 1.0
    acc[A_W1] += pul[0, S_OMEGA]
    acc[A_W2] += pul[1, S_OMEGA]
    for p in range(2):
        torque_mean[p] += torque[p]
        axial_mean[p] += axial[p]


@njit(cache=True)
def step_chain(st, model, u, dt, n_steps, rec, acc):
    """Advance the chain CVT by ``n_steps`` steps of ``dt``; return the records written.

    Parameters
    ----------
    st
        :data:`ChainState`, updated in place.
    model
        :data:`ChainModel`: the parameter vector (``P_*``) and the friction law.
    u
        Inputs (``U_*``), held over the steps.
    rec
        :data:`Recording`: where and how often to record.
    acc
        Accumulators (``A_*``) summed over the steps.
    """
    links = _links_work(st.q.shape[0])
    sums = _pulley_sums()
    force = links.force
    torque, axial, run, n_contact = sums.torque, sums.axial, sums.run, sums.n_contact
    torque_mean, axial_mean = sums.torque_mean, sums.axial_mean
    q, v, pul, prm = st.q, st.v, st.pulleys, model.prm
    rows, link_xy = rec.rows, rec.link_xy
    n_int = 0  # steps in the present record interval
    n_rec = 0
    for step in range(n_steps):
        force[:, :] = 0.0
        _element_forces(q, v, prm, links, acc)
        torque[:] = 0.0
        axial[:] = 0.0
        run[:] = 0.0
        n_contact[:] = 0.0
        _contact_forces(st, model, u, dt, links, sums, acc)
        _velocities(st, prm, dt, links, torque, acc)
        _positions(q, v, dt)
        _pulleys(pul, prm, u, dt, torque, axial, acc)
        _close_step(pul, torque, axial, run, n_contact, torque_mean, axial_mean, acc)
        n_int += 1
        if rec.every > 0 and (step + 1) % rec.every == 0:
            k = rec.start + n_rec
            if k < rows.shape[0]:
                for p in range(2):
                    torque_mean[p] /= n_int
                    axial_mean[p] /= n_int
                _record(rows[k], st, prm, links, sums, rec.track)
                for i in range(q.shape[0]):
                    link_xy[k, i, 0] = q[i, 0]
                    link_xy[k, i, 1] = q[i, 1]
                n_rec += 1
            torque_mean[:] = 0.0
            axial_mean[:] = 0.0
            n_int = 0
    return n_rec


@njit(cache=True)
def _record(row, st, prm, links, sums, i):
    """Fill one CVTStat record (Appendix C) for link ``i``."""
    q, v, pul = st.q, st.v, st.pulleys
    n = q.shape[0]
    for p in range(2):
        base = P_PULLEY0 + p * P_PULLEY_STRIDE
        dx = q[i, 0] - prm[base + PP_CX]
        dy = q[i, 1] - prm[base + PP_CY]
        row[R_DIST_DRIVER + p] = math.sqrt(dx * dx + dy * dy)
    p = st.contact[i]
    row[R_CONTACT] = p
    row[R_NORMAL] = links.normal[i]
    row[R_FRICTION_RADIAL] = st.fr_prev[i]
    row[R_FRICTION_TANGENTIAL] = links.ft_face[i]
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
    row[R_MU] = links.mu[i]
    row[R_SPRING] = links.spring[i]
    row[R_TENSION] = 0.5 * (links.spring[i] + links.spring[i - 1 if i > 0 else n - 1])
    row[R_BOLT] = links.bolt[i]
    row[R_W1] = pul[0, S_OMEGA]
    row[R_W2] = pul[1, S_OMEGA]
    row[R_TQ1] = sums.torque_mean[0]
    row[R_TQ2] = sums.torque_mean[1]
    row[R_AX1] = sums.axial_mean[0]
    row[R_AX2] = sums.axial_mean[1]
    row[R_OPEN1] = pul[0, S_OPEN]
    row[R_OPEN2] = pul[1, S_OPEN]
    row[R_RUN1] = sums.run[0]
    row[R_RUN2] = sums.run[1]
    row[R_NCONTACT1] = sums.n_contact[0]
    row[R_NCONTACT2] = sums.n_contact[1]


@njit(cache=True)
def chain_energy(st, prm):
    """Mechanical energy [J]: kinetic energy of links, pulleys (and movable sheaves when
    clamped), potential energy of the link elements and the bolts.

    The potential of the bolts is ``K_b c^2 / 2`` with ``c`` the compression of eq. 83
    (without the Sferra widening, which is a prescribed geometry, not a potential).
    """
    q, v, pul = st.q, st.v, st.pulleys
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
