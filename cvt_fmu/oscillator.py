r"""The 2-DOF stick-slip oscillator of section 4.5 (eqs. 9-16, Appendix F).

Two masses ride on a belt moving at the constant speed ``v``. Each is tied to a fixed
support by a spring ``k1`` and a damper ``c1``, and to the other mass by ``k2``, ``c2``
(the symmetric stiffness and damping matrices of eq. 9). Friction drags each mass
towards the belt; smoothed as in eq. 11,

.. math::
    F_i = -\mu(|\dot x_i - v|)\, m_i g\, \tfrac{2}{\pi}\arctan(\lambda(\dot x_i - v)).

The state is ``y = [x1, v1, x2, v2]`` (Appendix F's order of the initial conditions;
eq. 10 orders it ``[x1, x2, v1, v2]``).

What is here:

- :class:`OscillatorParameters` and the presets :data:`CASE_1`, :data:`CASE_2`;
  :data:`APPENDIX_F_INITIAL_CONDITIONS`.
- :func:`rhs`, :func:`jacobian` (derived here; compare eqs. 15 and 16);
  :func:`simulate` (scipy Radau with the analytic Jacobian, or the compiled
  fixed-step Radau IIA) returning a :class:`~cvt_fmu.results.SimulationResult`.
- :func:`equilibrium`, :func:`linearisation`, :func:`eigenvalues`,
  :func:`classify_modes`, :func:`eigenvalue_path`, :func:`critical_damping`,
  :func:`unstable_intervals`, and :func:`eq16_friction_damping` (eq. 16 as printed).
- :func:`lyapunov_spectrum`: Benettin's method, the exact tangent map of each Radau
  IIA step re-orthonormalised by QR after every step.

Friction laws come from :mod:`cvt_fmu.friction`: the static laws (constant, continuous
Coulomb, boundary lubrication, Stribeck) in readable form for :func:`rhs` and
:func:`jacobian`, and compiled (:mod:`cvt_fmu.friction.kernels`) for the integrator.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .errors import InputError, ParameterError, check_range
from .friction import (
    CHAPTER_4_CASE_1,
    CHAPTER_4_CASE_2,
    BoundaryLubrication,
    ConstantCoulomb,
    ContinuousCoulomb,
    Stribeck,
    law_array,
    signed_mu,
    signed_mu_derivative,
)
from .friction import kernels as _fk
from .results import SimulationResult

__all__ = [
    "OscillatorParameters",
    "CASE_1",
    "CASE_2",
    "APPENDIX_F_INITIAL_CONDITIONS",
    "STATE_NAMES",
    "rhs",
    "jacobian",
    "simulate",
    "equilibrium",
    "linearisation",
    "eigenvalues",
    "ModeSummary",
    "classify_modes",
    "EigenvaluePath",
    "with_parameter",
    "equilibrium_state",
    "eigenvalue_path",
    "mode_transitions",
    "critical_damping",
    "unstable_intervals",
    "eq16_friction_damping",
    "LyapunovResult",
    "lyapunov_spectrum",
]

StaticLaw = ConstantCoulomb | ContinuousCoulomb | BoundaryLubrication | Stribeck
STATE_NAMES = ("x1", "v1", "x2", "v2")
STATE_UNITS = {"x1": "m", "v1": "m/s", "x2": "m", "v2": "m/s"}
Parameter = Literal["k", "c", "mu0", "v"]
SWITCH_ZONE_M_S = 0.5
"""Relative speed [m/s] within which the integrator controls its local error (see
``_advance_nb``); farther from the switch it takes the full step."""


@dataclass(frozen=True)
class OscillatorParameters:
    """Parameters of the smoothed oscillator, eq. 11.

    Parameters
    ----------
    k1_N_m, k2_N_m
        Support and coupling spring stiffnesses [N/m], > 0.
    c1_Ns_m, c2_Ns_m
        Support and coupling damping [N.s/m], >= 0.
    m1_kg, m2_kg
        Masses [kg], > 0.
    belt_speed_m_s
        Belt speed ``v`` [m/s], in [-100, 100].
    smoothing_lambda_s_m
        Slope ``lambda`` of the smoothed sign, eq. 2 [s/m], > 0.
    g_m_s2
        Gravity [m/s^2], > 0 (the normal force is ``m g``).
    friction
        A static friction law of :mod:`cvt_fmu.friction` (not LuGre).
    """

    k1_N_m: float = 25.0
    k2_N_m: float = 25.0
    c1_Ns_m: float = 1.0
    c2_Ns_m: float = 1.0
    m1_kg: float = 1.0
    m2_kg: float = 1.0
    belt_speed_m_s: float = 3.5
    smoothing_lambda_s_m: float = 1.0e4
    g_m_s2: float = 9.81
    friction: StaticLaw = CHAPTER_4_CASE_1

    def __post_init__(self) -> None:
        for name in ("k1_N_m", "k2_N_m"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, unit="N/m")
        for name in ("c1_Ns_m", "c2_Ns_m"):
            check_range(name, getattr(self, name), low=0.0, high=1e4, unit="N.s/m")
        for name in ("m1_kg", "m2_kg"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, unit="kg")
        check_range("belt_speed_m_s", self.belt_speed_m_s, low=-100.0, high=100.0, unit="m/s")
        check_range(
            "smoothing_lambda_s_m", self.smoothing_lambda_s_m, low=0.0, low_inclusive=False,
            high=1e8, unit="s/m",
        )
        check_range("g_m_s2", self.g_m_s2, low=0.0, low_inclusive=False, unit="m/s^2")
        if not isinstance(self.friction, StaticLaw):
            raise ParameterError(
                f"friction = {type(self.friction).__name__} is not accepted; the oscillator "
                "takes a static law: ConstantCoulomb, ContinuousCoulomb, "
                "BoundaryLubrication or Stribeck"
            )


CASE_1 = OscillatorParameters(friction=CHAPTER_4_CASE_1)
"""Section 4.5, case 1: k1 = k2 = 25 N/m, c1 = c2 = 1 N.s/m, m1 = m2 = 1 kg, v = 3.5 m/s,
lambda = 1e4, g = 9.81, constant friction mu = mu0 = 0.25."""

CASE_2 = OscillatorParameters(friction=CHAPTER_4_CASE_2)
"""Section 4.5, case 2: the parameters of case 1 with the Stribeck-like (boundary
lubrication) law mu0 = 0.25, f_r = 6.5, b = 5, a = 1."""

APPENDIX_F_INITIAL_CONDITIONS = np.array(
    [
        [0, 0, 0, 0], [5, 0, 0, 0], [0, 5, 0, 0], [0, 0, 5, 0], [0, 3.5, 0, 0],
        [0, 0, 0, 3.5], [0, 0, 0, 5], [3, 0, 6, 0], [0, 3, 0, 6], [3, 4, 0, 0],
        [0, 0, 4, 3], [-3, 0, -6, 0], [0, -3, 0, -6], [3, 0, 0, 6], [0, -3, 6, 0],
        [10, 2, 12, 1], [2, 10, 1, 12], [-10, 2, -12, 1], [-2, 10, -1, 12],
        [-10, -2, -12, -1], [-2, -10, -1, -12], [10, -2, 12, -1], [5, 7, 6, 8],
        [7, 5, 8, 6], [-5, -7, -6, -8], [-7, -5, -8, -6], [-5, 7, -6, 8], [5, -7, 6, -8],
        [10, 10, 15, 15], [-10, -10, -15, -15], [-10, 10, -15, 15], [10, -10, 15, -15],
    ],
    dtype=float,
)
"""The initial conditions ``[x1, v1, x2, v2]`` of Appendix F (``IC_data`` in vibr_two.m),
in [m, m/s, m, m/s], with ``vb`` = 3.5 m/s written out. The listing holds 32 rows."""


# -- the vector field, compiled ----------------------------------------------------------
def _pack(p: OscillatorParameters) -> np.ndarray:
    return np.array(
        [p.k1_N_m, p.k2_N_m, p.c1_Ns_m, p.c2_Ns_m, p.m1_kg, p.m2_kg, p.belt_speed_m_s,
         p.smoothing_lambda_s_m, p.g_m_s2]
    )


@numba.njit(cache=True)
def _f_and_jac_nb(y, q, law):
    """Right-hand side of eq. 11 in state ``[x1, v1, x2, v2]`` and its Jacobian.

    ``q`` holds the parameters (:func:`_pack`), ``law`` the friction law
    (``cvt_fmu.friction.law_array``), evaluated by ``cvt_fmu.friction.kernels``.
    """
    k1, k2, c1, c2, m1, m2, vb, lam, g = q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8]
    law_id, fp = _fk.unpack(law)
    s1, ds1 = _fk.signed_mu_and_slope(law_id, fp, y[1] - vb, lam)
    s2, ds2 = _fk.signed_mu_and_slope(law_id, fp, y[3] - vb, lam)
    f = np.empty(4)
    f[0] = y[1]
    f[1] = (-(k1 + k2) * y[0] + k2 * y[2] - (c1 + c2) * y[1] + c2 * y[3] - m1 * g * s1) / m1
    f[2] = y[3]
    f[3] = (k2 * y[0] - (k1 + k2) * y[2] + c2 * y[1] - (c1 + c2) * y[3] - m2 * g * s2) / m2
    jac = np.zeros((4, 4))
    jac[0, 1] = 1.0
    jac[1, 0] = -(k1 + k2) / m1
    jac[1, 1] = (-(c1 + c2) - m1 * g * ds1) / m1
    jac[1, 2] = k2 / m1
    jac[1, 3] = c2 / m1
    jac[2, 3] = 1.0
    jac[3, 0] = k2 / m2
    jac[3, 1] = c2 / m2
    jac[3, 2] = -(k1 + k2) / m2
    jac[3, 3] = (-(c1 + c2) - m2 * g * ds2) / m2
    return f, jac


# -- Radau IIA (3 stages, order 5), fixed step with halving on Newton failure -------------
_S6 = math.sqrt(6.0)
_RADAU_A = np.array(
    [
        [(88 - 7 * _S6) / 360, (296 - 169 * _S6) / 1800, (-2 + 3 * _S6) / 225],
        [(296 + 169 * _S6) / 1800, (88 + 7 * _S6) / 360, (-2 - 3 * _S6) / 225],
        [(16 - _S6) / 36, (16 + _S6) / 36, 1 / 9],
    ]
)
_RADAU_C = np.array([(4 - _S6) / 10, (4 + _S6) / 10, 1.0])


@numba.njit(cache=True)
def _radau_step_nb(y, h, q, law, newton_tol):
    """One Radau IIA step: ``(y_new, tangent, ok)``; ``tangent`` = d(y_new)/d(y).

    The stage increments ``Z`` solve ``Z = h (A x I) f(y + Z)`` by full Newton. The
    tangent is the exact derivative of the discrete map, from the same 12x12 matrix
    ``I - h (A x I) diag(J(y + Z_j))``: Benettin's variational step for this integrator.
    """
    a = _RADAU_A
    z = np.zeros(12)
    f0, _ = _f_and_jac_nb(y, q, law)
    for i in range(3):
        z[4 * i : 4 * i + 4] = _RADAU_C[i] * h * f0
    fs = np.empty((3, 4))
    js = np.empty((3, 4, 4))
    ok = False
    for _ in range(25):
        for j in range(3):
            fj, jj = _f_and_jac_nb(y + z[4 * j : 4 * j + 4], q, law)
            fs[j] = fj
            js[j] = jj
        res = np.empty(12)
        mat = np.eye(12)
        for i in range(3):
            acc = np.zeros(4)
            for j in range(3):
                acc += a[i, j] * fs[j]
                mat[4 * i : 4 * i + 4, 4 * j : 4 * j + 4] -= h * a[i, j] * js[j]
            res[4 * i : 4 * i + 4] = z[4 * i : 4 * i + 4] - h * acc
        dz = np.linalg.solve(mat, -res)
        z += dz
        scale = 1.0 + np.max(np.abs(y))
        if not np.all(np.isfinite(dz)):
            break
        if np.max(np.abs(dz)) < newton_tol * scale:
            ok = True
            break
    if not ok:
        return y.copy(), np.eye(4), False
    for j in range(3):
        _, js[j] = _f_and_jac_nb(y + z[4 * j : 4 * j + 4], q, law)
    mat = np.eye(12)
    rhs_t = np.zeros((12, 4))
    for i in range(3):
        for j in range(3):
            block = h * a[i, j] * js[j]
            mat[4 * i : 4 * i + 4, 4 * j : 4 * j + 4] -= block
            rhs_t[4 * i : 4 * i + 4, :] += block
    dz_dy = np.linalg.solve(mat, rhs_t)
    return y + z[8:12], np.eye(4) + dz_dy[8:12, :], True


@numba.njit(cache=True)
def _near_switch(y_a, y_b, vb, zone):
    """Is a relative speed within ``zone`` of zero at either end, or does it change sign?"""
    for i in (1, 3):
        ra, rb = y_a[i] - vb, y_b[i] - vb
        if abs(ra) < zone or abs(rb) < zone or ra * rb <= 0.0:
            return True
    return False


@numba.njit(cache=True)
def _advance_nb(y, h, q, law, tol):
    """Advance by ``h`` in adaptive sub-steps; ``(y, tangent, ok)``.

    ``tol = (rtol, atol, newton_tol, zone_m_s)``. Where both relative speeds stay
    farther than ``zone_m_s`` from zero the field is smooth on scales the step resolves
    (the linear part, the friction law's own velocity scales) and the step is taken
    whole. Near the friction's switch (the force changes by up to ``2 mu m g`` within
    ``|v_rel| ~ 1/lambda``, and case 1 turns stiff) each sub-step is taken once whole
    and once as two halves; their difference / 31 (Richardson, order 5) estimates the
    halves' local error, held below ``atol + rtol |y|``; the sub-step shrinks until it
    is. The tangent is the product of the accepted steps' tangents.
    """
    rtol, atol, newton_tol, zone = tol[0], tol[1], tol[2], tol[3]
    vb = q[6]
    t_done = 0.0
    sub = h
    tangent = np.eye(4)
    y_now = y.copy()
    while t_done < h * (1.0 - 1e-12):
        sub = min(sub, h - t_done)
        y_big, t_big, ok = _radau_step_nb(y_now, sub, q, law, newton_tol)
        if ok and not _near_switch(y_now, y_big, vb, zone):
            y_now = y_big
            tangent = t_big @ tangent
            t_done += sub
            sub *= 4.0
            continue
        y_half, t1, ok1 = _radau_step_nb(y_now, 0.5 * sub, q, law, newton_tol)
        y_small, t2, ok2 = _radau_step_nb(y_half, 0.5 * sub, q, law, newton_tol)
        err = np.inf
        if ok and ok1 and ok2:
            scale = atol + rtol * np.maximum(np.abs(y_small), np.abs(y_now))
            err = np.max(np.abs(y_small - y_big) / scale) / 31.0
        if err <= 1.0:
            y_now = y_small
            tangent = t2 @ t1 @ tangent
            t_done += sub
            sub *= min(4.0, 0.9 * max(err, 1e-12) ** (-1.0 / 6.0))
        else:
            sub *= 0.5 if not np.isfinite(err) else max(0.1, 0.9 * err ** (-1.0 / 6.0))
            if sub < h * 1e-9:
                return y_now, tangent, False
    return y_now, tangent, True


@numba.njit(cache=True)
def _run_nb(y0, h, n_steps, record_every, q, law, tol, with_tangent, q_basis, logs):
    """``n_steps`` steps of ``h``; every ``record_every`` steps a row of states and logs.

    With ``with_tangent`` the orthonormal basis ``q_basis`` is carried through each
    step's tangent map and re-orthonormalised by QR; ``logs`` accumulates
    ``log|R_ii|``. Returns ``(states, log_rows, y, q_basis, logs, steps_done)``.
    """
    n_rec = n_steps // record_every
    states = np.empty((n_rec, 4))
    log_rows = np.empty((n_rec, 4))
    y = y0.copy()
    for n in range(n_steps):
        y, tangent, ok = _advance_nb(y, h, q, law, tol)
        if not ok:
            return states[: n // record_every], log_rows[: n // record_every], y, q_basis, logs, n
        if with_tangent:
            qq, rr = np.linalg.qr(tangent @ np.ascontiguousarray(q_basis))
            for i in range(4):
                if rr[i, i] < 0.0:  # keep R's diagonal positive: Q's columns follow
                    qq[:, i] = -qq[:, i]
                    rr[i, :] = -rr[i, :]
                logs[i] += math.log(rr[i, i])
            q_basis = qq
        if (n + 1) % record_every == 0:
            states[(n + 1) // record_every - 1] = y
            log_rows[(n + 1) // record_every - 1] = logs
    return states, log_rows, y, q_basis, logs, n_steps


# -- vector field in Python --------------------------------------------------------------
def rhs(y: np.ndarray, p: OscillatorParameters) -> np.ndarray:
    """Time derivative of ``y = [x1, v1, x2, v2]``, eq. 11 (eq. 10 in first-order form)."""
    x1, v1, x2, v2 = np.asarray(y, dtype=float)
    f1, f2 = _friction_forces(np.array([v1, v2]), p)
    a1 = (-(p.k1_N_m + p.k2_N_m) * x1 + p.k2_N_m * x2 - (p.c1_Ns_m + p.c2_Ns_m) * v1
          + p.c2_Ns_m * v2 + f1) / p.m1_kg
    a2 = (p.k2_N_m * x1 - (p.k1_N_m + p.k2_N_m) * x2 + p.c2_Ns_m * v1
          - (p.c1_Ns_m + p.c2_Ns_m) * v2 + f2) / p.m2_kg
    return np.array([v1, a1, v2, a2])


def _friction_forces(v_m_s: np.ndarray, p: OscillatorParameters) -> np.ndarray:
    """Smoothed friction forces ``F_i`` [N] of eq. 11 at mass speeds ``v_m_s``."""
    masses = np.array([p.m1_kg, p.m2_kg])
    v_rel = np.asarray(v_m_s, dtype=float) - p.belt_speed_m_s
    return -masses * p.g_m_s2 * signed_mu(p.friction, v_rel, p.smoothing_lambda_s_m)


def jacobian(y: np.ndarray, p: OscillatorParameters) -> np.ndarray:
    """Jacobian d(rhs)/dy at ``y`` (4x4), derived from eq. 11.

    Only the damping entries carry the friction: ``dF_i/dv_i = -m_i g d(mu sgn)/dv_rel``,
    which at an equilibrium is eq. 15's extra damping (case 1) and eq. 16's ``m_i p``.
    """
    y = np.asarray(y, dtype=float)
    k1, k2, c1, c2 = p.k1_N_m, p.k2_N_m, p.c1_Ns_m, p.c2_Ns_m
    v_rel = y[[1, 3]] - p.belt_speed_m_s
    d_f = -np.array([p.m1_kg, p.m2_kg]) * p.g_m_s2 * signed_mu_derivative(
        p.friction, v_rel, p.smoothing_lambda_s_m
    )
    return np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-(k1 + k2) / p.m1_kg, (-(c1 + c2) + d_f[0]) / p.m1_kg, k2 / p.m1_kg, c2 / p.m1_kg],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / p.m2_kg, c2 / p.m2_kg, -(k1 + k2) / p.m2_kg, (-(c1 + c2) + d_f[1]) / p.m2_kg],
        ]
    )


# -- simulation --------------------------------------------------------------------------
def _check_initial_condition(ic: Sequence[float]) -> np.ndarray:
    y0 = np.asarray(ic, dtype=float).reshape(-1)
    if y0.shape != (4,):
        raise InputError(f"initial condition has {y0.size} values; it takes 4: x1 v1 x2 v2")
    for name, value in zip(STATE_NAMES, y0, strict=True):
        check_range(f"initial {name}", float(value), low=-1e3, high=1e3,
                    unit=STATE_UNITS[name], error=InputError)
    return y0


def _tol(rtol: float, atol: float) -> np.ndarray:
    check_range("rtol", rtol, low=1e-13, high=1e-2)
    check_range("atol", atol, low=1e-15, high=1e-2)
    return np.array([rtol, atol, 1e-12, SWITCH_ZONE_M_S])


def _check_times(t_end_s: float, dt_s: float) -> int:
    check_range("t_end_s", t_end_s, low=0.0, low_inclusive=False, high=1e5, unit="s")
    check_range("dt_s", dt_s, low=0.0, low_inclusive=False, high=t_end_s, unit="s")
    return max(1, int(round(t_end_s / dt_s)))


def simulate(
    p: OscillatorParameters,
    ic: Sequence[float],
    *,
    t_end_s: float = 20.0,
    dt_s: float = 0.005,
    integrator: Literal["radau_iia", "scipy_radau"] = "radau_iia",
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> SimulationResult:
    """Integrate eq. 11 from ``ic = [x1, v1, x2, v2]``; samples every ``dt_s``.

    Parameters
    ----------
    p
        The oscillator.
    ic
        Initial state [m, m/s, m, m/s].
    t_end_s, dt_s
        End time and output (and, for ``radau_iia``, step) interval [s].
    integrator
        ``"radau_iia"``: compiled 3-stage Radau IIA (order 5, L-stable), at most
        ``dt_s`` a step, sub-stepped by step doubling to the local tolerance
        ``atol + rtol |y|``. ``"scipy_radau"``: scipy's adaptive Radau with the
        analytic Jacobian and the same tolerances (an independent check).
    rtol, atol
        Relative and absolute local error tolerances [-, SI].

    Returns
    -------
    SimulationResult
        Signals ``x1, v1, x2, v2`` and the friction forces ``F1, F2`` [N].
    """
    y0 = _check_initial_condition(ic)
    n = _check_times(t_end_s, dt_s)
    t = np.linspace(0.0, n * dt_s, n + 1)
    start = time.perf_counter()
    if integrator == "radau_iia":
        states, _, _, _, _, done = _run_nb(
            y0, dt_s, n, 1, _pack(p), law_array(p.friction), _tol(rtol, atol), False,
            np.eye(4), np.zeros(4),
        )
        y = np.vstack([y0, states])
        completed, n_steps = done == n, done
        t = t[: y.shape[0]]
    elif integrator == "scipy_radau":
        sol = solve_ivp(
            lambda _t, yy: rhs(yy, p), (0.0, t[-1]), y0, method="Radau", t_eval=t,
            jac=lambda _t, yy: jacobian(yy, p), rtol=rtol, atol=atol,
        )
        y, completed, n_steps = sol.y.T, sol.success, sol.t.size
        t = sol.t
    else:
        raise ParameterError(f"integrator = {integrator!r}; valid: radau_iia, scipy_radau")
    forces = _friction_forces(y[:, [1, 3]], p)
    signals = {name: y[:, i] for i, name in enumerate(STATE_NAMES)}
    signals.update(F1=forces[:, 0], F2=forces[:, 1])
    units = dict(STATE_UNITS, F1="N", F2="N")
    meta = {"integrator": integrator, "dt_s": dt_s, "completed": bool(completed),
            "steps": int(n_steps), "wall_s": time.perf_counter() - start}
    return SimulationResult(t, signals, units, meta)


# -- equilibria and linearisation ----------------------------------------------------------
def equilibrium(p: OscillatorParameters) -> np.ndarray:
    """The rest position ``[x1*, x2*]`` [m]: ``K x* = F(0)`` (eq. 11 with all rates zero).

    At rest both friction forces are the constant ``F_i = -m_i g mu(v) sgn(-v)``, so
    the static balance is linear in ``x`` whatever the friction law, and ``K`` (positive
    definite) makes the equilibrium unique.
    """
    k = np.array([[p.k1_N_m + p.k2_N_m, -p.k2_N_m], [-p.k2_N_m, p.k1_N_m + p.k2_N_m]])
    return np.linalg.solve(k, _friction_forces(np.zeros(2), p))


def equilibrium_state(p: OscillatorParameters) -> np.ndarray:
    """The equilibrium as a state ``[x1*, 0, x2*, 0]``."""
    x = equilibrium(p)
    return np.array([x[0], 0.0, x[1], 0.0])


def linearisation(p: OscillatorParameters) -> np.ndarray:
    """The system matrix of eqs. 14-16: the Jacobian at the equilibrium."""
    return jacobian(equilibrium_state(p), p)


def eigenvalues(p: OscillatorParameters) -> np.ndarray:
    """The four eigenvalues [1/s] of the linearisation, sorted by imaginary part."""
    ev = np.linalg.eigvals(linearisation(p))
    return ev[np.lexsort((ev.real, ev.imag))]


@dataclass(frozen=True)
class ModeSummary:
    """How the linearised motion looks: counts of modes and stability."""

    n_underdamped: int
    n_overdamped: int
    stable: bool
    max_real_part_per_s: float


def classify_modes(eigs: np.ndarray, *, imag_tol: float = 1e-7) -> ModeSummary:
    """Underdamped modes are complex pairs; the remaining real roots pair up as overdamped.

    ``imag_tol`` [1/s] tells a numerically real root (a double root splits by about
    sqrt(machine epsilon)) from a complex one.
    """
    eigs = np.asarray(eigs)
    n_complex = int(np.sum(np.abs(eigs.imag) > imag_tol * (1.0 + np.abs(eigs))))
    max_re = float(np.max(eigs.real))
    return ModeSummary(n_complex // 2, (eigs.size - n_complex) // 2, max_re < 0.0, max_re)


def with_parameter(p: OscillatorParameters, parameter: Parameter, value: float):
    """A copy of ``p`` with ``k`` (= k1 = k2), ``c`` (= c1 = c2), ``mu0`` or ``v`` set."""
    if parameter == "k":
        return dataclasses.replace(p, k1_N_m=value, k2_N_m=value)
    if parameter == "c":
        return dataclasses.replace(p, c1_Ns_m=value, c2_Ns_m=value)
    if parameter == "mu0":
        if isinstance(p.friction, Stribeck):
            raise ParameterError("mu0 of a Stribeck law is alpha0; vary it by friction=")
        return dataclasses.replace(p, friction=dataclasses.replace(p.friction, mu0=value))
    if parameter == "v":
        return dataclasses.replace(p, belt_speed_m_s=value)
    raise ParameterError(f"parameter = {parameter!r}; valid: k, c, mu0, v")


@dataclass(frozen=True)
class EigenvaluePath:
    """Eigenvalues of the linearisation while one parameter varies (Fig. 4.13)."""

    parameter: str
    values: np.ndarray
    eigenvalues: np.ndarray  # (n, 4) complex [1/s]


def eigenvalue_path(
    p: OscillatorParameters, parameter: Parameter, values: Sequence[float]
) -> EigenvaluePath:
    """Eigenvalues at each of ``values`` of ``parameter`` (k, c, mu0 or v), others fixed."""
    values = np.asarray(values, dtype=float)
    eigs = np.array([eigenvalues(with_parameter(p, parameter, x)) for x in values])
    return EigenvaluePath(parameter, values, eigs)


def mode_transitions(
    p: OscillatorParameters, parameter: Parameter, low: float, high: float, *, n_scan: int = 200
) -> list[tuple[float, int, int]]:
    """Where the number of underdamped modes changes as ``parameter`` goes ``low`` -> ``high``.

    Returns ``(value, n_underdamped_below, n_underdamped_above)`` for each change: a
    scan finds it, bisection narrows it to 1e-9 of the parameter's unit.
    """
    def n_under(x: float) -> int:
        return classify_modes(eigenvalues(with_parameter(p, parameter, x))).n_underdamped

    grid = np.linspace(low, high, n_scan)
    counts = [n_under(x) for x in grid]
    found = []
    for lo, hi, n_lo, n_hi in zip(grid[:-1], grid[1:], counts[:-1], counts[1:], strict=True):
        if n_lo == n_hi:
            continue
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if n_under(mid) == n_lo else (lo, mid)
        found.append((0.5 * (lo + hi), n_lo, n_hi))
    return found


def critical_damping(
    p: OscillatorParameters, *, c_low: float = 1.0, c_high: float = 50.0
) -> list[float]:
    """The values of ``c`` (= c1 = c2) in [c_low, c_high] where a mode turns overdamped."""
    return [c for c, _, _ in mode_transitions(p, "c", c_low, c_high)]


def unstable_intervals(
    p: OscillatorParameters, parameter: Parameter, low: float, high: float, *, n_scan: int = 400
) -> list[tuple[float, float]]:
    """Intervals of ``parameter`` in [low, high] where an eigenvalue has a positive real part.

    Ends found by a scan of the largest real part, refined by Brent's method to 1e-10.
    An interval that reaches ``low`` or ``high`` is cut there.
    """
    def max_re(x: float) -> float:
        return float(np.max(eigenvalues(with_parameter(p, parameter, x)).real))

    grid = np.linspace(low, high, n_scan)
    re = np.array([max_re(x) for x in grid])
    edges = [brentq(max_re, a, b, xtol=1e-10) for a, b, ra, rb in
             zip(grid[:-1], grid[1:], re[:-1], re[1:], strict=True) if (ra > 0) != (rb > 0)]
    bounds = ([low] if re[0] > 0 else []) + edges + ([high] if re[-1] > 0 else [])
    return [(bounds[i], bounds[i + 1]) for i in range(0, len(bounds) - 1, 2)]


def eq16_friction_damping(p: OscillatorParameters) -> float:
    """Eq. 16's ``p`` [1/s] as printed: the friction's damping per unit mass at rest.

    Only for a boundary-lubrication law; ``v`` is the belt speed. The exact value is
    ``g d(mu sgn)/dv_rel`` at ``v_rel = -v`` (see :func:`jacobian`); docs/oscillator.md
    compares the two.
    """
    law = p.friction
    if not isinstance(law, BoundaryLubrication):
        raise ParameterError("eq. 16 is written for the boundary-lubrication law (case 2)")
    v, lam, g = p.belt_speed_m_s, p.smoothing_lambda_s_m, p.g_m_s2
    a, b, fr = law.lambda_s_m, law.kappa_s_m, law.f_r
    rise = 1.0 - math.exp(-b * abs(v))
    peak = 1.0 + (fr - 1.0) * math.exp(-a * abs(v))
    at = math.atan(-lam * v)
    w = lam * v / (1.0 + lam**2 * v**2)
    p1 = rise * peak * lam / (1.0 + lam**2 * v**2)
    p2 = 2.0 * b * peak * at / math.pi * math.exp(-b * abs(v)) * (at - w)
    p3 = -2.0 * a * (fr - 1.0) * math.exp(-a * abs(v)) * at / math.pi * (at - w) * rise
    return 2.0 * law.mu0 * g * (p1 + p2 + p3) / math.pi


# -- Lyapunov spectrum ----------------------------------------------------------------------
@dataclass(frozen=True)
class LyapunovResult:
    """Running Lyapunov-exponent estimates (Benettin et al. 1980; Wolf et al. 1985).

    ``running_exponents_per_s[i]`` are the four estimates ``sum(log R_jj) / t`` at
    ``time_s[i]`` in the QR's column order (largest first once the basis has aligned);
    ``exponents_per_s`` are the final ones, sorted largest first.
    """

    time_s: np.ndarray
    running_exponents_per_s: np.ndarray
    state: np.ndarray
    exponents_per_s: np.ndarray
    initial_state: np.ndarray
    dt_s: float
    completed: bool
    wall_s: float
    units: dict[str, str] = dataclasses.field(
        default_factory=lambda: {"time_s": "s", "running_exponents_per_s": "1/s",
                                 "state": "m, m/s, m, m/s", "exponents_per_s": "1/s"}
    )

    def to_result(self) -> SimulationResult:
        """As a :class:`SimulationResult` with signals ``lyap1..lyap4`` and the state."""
        signals = {f"lyap{i + 1}": self.running_exponents_per_s[:, i] for i in range(4)}
        signals.update({n: self.state[:, i] for i, n in enumerate(STATE_NAMES)})
        units = dict({f"lyap{i + 1}": "1/s" for i in range(4)}, **STATE_UNITS)
        meta = {"dt_s": self.dt_s, "completed": self.completed, "wall_s": self.wall_s}
        return SimulationResult(self.time_s, signals, units, meta)


def lyapunov_spectrum(
    p: OscillatorParameters,
    ic: Sequence[float],
    *,
    t_end_s: float = 100.0,
    dt_s: float = 0.005,
    record_every_s: float = 0.1,
    transient_s: float = 0.0,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    progress: Callable[[float], None] | None = None,
) -> LyapunovResult:
    """The four Lyapunov exponents of eq. 11 along the orbit from ``ic``.

    The state and a 4x4 orthonormal basis of tangent vectors advance together: each
    Radau IIA step maps the basis by its exact tangent (the variational equations
    discretised consistently with the state), then QR re-orthonormalises it and the
    logarithms of R's diagonal accumulate (Benettin's algorithm).

    Parameters
    ----------
    p, ic
        The oscillator and the initial state ``[x1, v1, x2, v2]``.
    t_end_s, dt_s
        Length of the run and the largest step [s] (sub-stepped to ``rtol``, ``atol``).
    record_every_s
        Interval of the running estimates [s] (rounded to whole steps).
    transient_s
        Time [s] run first (state and basis) without counting, so that the estimates
        average over the attractor only; ``time_s`` then starts after it.
    rtol, atol
        Local error tolerances of the integrator (see :func:`simulate`).
    progress
        Called with the simulated time [s] after each chunk (e.g. to update a bar).
    """
    y = y0 = _check_initial_condition(ic)
    n = _check_times(t_end_s, dt_s)
    check_range("record_every_s", record_every_s, low=dt_s, high=t_end_s, unit="s")
    every = max(1, int(round(record_every_s / dt_s)))
    n = (n // every) * every
    q, law, tol = _pack(p), law_array(p.friction), _tol(rtol, atol)
    basis, logs = np.eye(4), np.zeros(4)
    start = time.perf_counter()
    if transient_s > 0.0:
        n_tr = _check_times(transient_s, dt_s)
        _, _, y, basis, _, ok_steps = _run_nb(
            y, dt_s, n_tr, n_tr, q, law, tol, True, basis, np.zeros(4)
        )
        if ok_steps < n_tr:
            raise InputError(f"the transient run failed at t = {ok_steps * dt_s:g} s")
    chunk = every * max(1, (n // every) // 50)  # ~50 progress updates
    states, log_rows, done = [], [], 0
    while done < n:
        steps = min(chunk, n - done)
        st, lg, y, basis, logs, ok_steps = _run_nb(
            y, dt_s, steps, every, q, law, tol, True, basis, logs
        )
        states.append(st)
        log_rows.append(lg)
        done += ok_steps
        if progress is not None:
            progress(done * dt_s)
        if ok_steps < steps:
            break
    states_arr, logs_arr = np.vstack(states), np.vstack(log_rows)
    t = dt_s * every * np.arange(1, states_arr.shape[0] + 1)
    running = logs_arr / t[:, None]
    return LyapunovResult(
        time_s=t, running_exponents_per_s=running, state=states_arr,
        exponents_per_s=np.sort(running[-1])[::-1].copy(), initial_state=y0, dt_s=dt_s,
        completed=done == n,
        wall_s=time.perf_counter() - start,
    )
