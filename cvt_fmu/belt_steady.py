r"""Steady wrap equilibrium of a belt variator: the clamping forces that hold a ratio.

The fidelity-1 belt (:mod:`cvt_fmu.belt_variator`) takes the axial forces as inputs and
spreads them uniformly over the wrap; the dissertation's pass (:mod:`cvt_fmu.belt`) is a
transient of one element. Neither says which primary force *holds* a ratio at a torque.
This module does, from the steady equilibrium of a belt element on each pulley (the
classic V-belt analysis of Gerbert 1999 and Kim & Lee 1994, in the limit of rigid
sheaves; a push belt enters through its net force ``F = band tension - element
compression``, which is what presses the elements into the groove).

Per radian of wrap, with ``N'`` the normal load on one sheave and ``beta`` the half
sheave angle, an element on a rigid groove that slides only tangentially obeys

* radial balance: ``F = 2 N' sin(beta)``;
* tangential balance (the capstan build-up where the belt slides, eqs. 12-15 / 32-33
  of the dissertation without inertia terms): ``dF/dtheta = -+ 2 mu N' = -+ e F`` with
  ``e = mu / sin(beta)``;
* the axial load it puts on the sheave: ``dF_ax/dtheta = N' cos(beta) = F cot(beta) / 2``.

Where the belt does not slide (the idle arc) it carries no friction and its force is
constant. Grashof's picture places the idle arc at the inlet and the active arc, of
angle ``alpha``, at the outlet of both wraps: the tight force ``F_t`` enters the driver
and keeps its value over the idle arc, then falls to the slack force ``F_l`` over the
active arc; the slack force enters the driven wrap and rises to ``F_t`` over its active
arc. With ``F_t / F_l = exp(e alpha)`` (the same ``alpha`` on both wraps) and
``F_t - F_l = T / r_p``:

.. math::

    F_p = \tfrac{1}{2}\cot\beta\,\bigl[F_t (\varphi_p - \alpha) + (F_t - F_l)/e\bigr],
    \qquad
    F_s = \tfrac{1}{2}\cot\beta\,\bigl[F_l (\varphi_s - \alpha) + (F_t - F_l)/e\bigr],

with the wrap angles ``phi_p = pi - 2 asin((r_s - r_p)/a)``, ``phi_s = 2 pi - phi_p``
(:func:`cvt_fmu.geometry.wrap_angles_rad`).
Given ``F_s`` and the torque, the second equation fixes ``F_l`` (one root in
``alpha <= phi_s``), the first gives the primary force and ``kappa = F_p / F_s``. The
result depends on the ratio and ``lambda = T / (2 mu F_s r_p / cos beta)`` only: the
equations are homogeneous in the forces.

Limits that check it: at zero torque ``kappa = phi_p / phi_s`` (1 at ratio 1); a fully
active wrap (``alpha = phi``) holds exactly ``2 mu F r_p / cos beta``, the capacity the
reduced model uses, so at ratio 1 ``lambda = 1`` means both wraps slide and ``kappa = 1``;
where the primary wrap is the shorter (underdrive) the primary saturates first, at
``lambda_max < 1``: beyond it no primary force holds the torque (:func:`max_torque_ratio`).
docs/system-model.md compares the result with the measured trends (Ide et al. 1995,
Bonsen et al. 2005) and says where they part.

:func:`steady_wrap_deflected` extends it to deflected sheaves (the CMM model of Carbone,
Mangialardi & Mantriota 2005, with the deflection shape of eqs. 18-22 after Sferra): the
belt runs on a spiral, slides radially as well as tangentially all round the wrap, and
the friction splits along the local sliding direction, which changes the radial balance
to ``F = 2 N' (sin beta -+ mu_r cos beta)`` (:class:`_DeflectedWrap`). Both amplitudes 0
give the rigid result; the limit of a vanishing deflection does not (Coulomb friction
takes the direction of an arbitrarily slow sliding). It does not follow the measured
trends either (docs/system-model.md), so the shipped map stays the literature relation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq, minimize_scalar

from . import pulley
from .errors import check_range
from .friction import gross_slip_mu
from .geometry import wrap_angles_rad
from .variator import VariatorParameters, radii_from_ratio

__all__ = [
    "SteadyWrap", "steady_wrap", "max_torque_ratio", "thrust_ratio_steady",
    "DeflectedSteadyWrap", "steady_wrap_deflected", "max_torque_ratio_deflected",
    "thrust_ratio_deflected", "deflection_amplitude_rad",
]


@dataclass(frozen=True)
class SteadyWrap:
    """The steady belt on both wraps at one operating point (forces per the module docstring).

    Attributes
    ----------
    F_p_N, F_s_N
        Primary and secondary axial forces [N].
    F_tight_N, F_slack_N
        Net belt force in the tight (secondary outlet to primary inlet) and the slack
        strand [N].
    active_arc_rad
        Active arc ``alpha`` at the outlet of each wrap [rad].
    wrap_p_rad, wrap_s_rad
        Wrap angles [rad].
    thrust_ratio
        ``kappa = F_p / F_s``.
    torque_ratio
        ``lambda = T / (2 mu F_s r_p / cos beta)``.
    """

    F_p_N: float
    F_s_N: float
    F_tight_N: float
    F_slack_N: float
    active_arc_rad: float
    wrap_p_rad: float
    wrap_s_rad: float
    thrust_ratio: float
    torque_ratio: float


def _wraps(ratio_geom: float, params: VariatorParameters) -> tuple[float, float, float]:
    """``(r_p, phi_p, phi_s)`` at a ratio: the running radius and the wrap angles."""
    r_p, r_s = radii_from_ratio(ratio_geom, params)
    phi_p, phi_s = wrap_angles_rad(r_p, r_s, params.centre_distance_m)
    return r_p, phi_p, phi_s


def max_torque_ratio(ratio_geom: float, params: VariatorParameters) -> float:
    """Largest ``lambda`` a steady wrap holds at this ratio [-].

    1 where the secondary wrap is the shorter or equal (the secondary saturates first, at
    the capacity formula); below 1 where the primary wrap is the shorter: its full
    active arc ``alpha = phi_p`` then caps ``F_t / F_l`` at ``exp(e phi_p)``, and
    ``lambda_max = (rho - 1) / (rho - 1 + e (phi_s - phi_p))`` with ``rho = exp(e phi_p)``
    (the module's secondary equation at ``alpha = phi_p``).
    """
    _, phi_p, phi_s = _wraps(ratio_geom, params)
    if phi_p >= phi_s:
        return 1.0
    e = gross_slip_mu(params.friction_law) / math.sin(params.half_sheave_angle_rad)
    rho_m1 = math.expm1(e * phi_p)
    return rho_m1 / (rho_m1 + e * (phi_s - phi_p))


def steady_wrap(ratio_geom: float, torque_ratio: float, F_s_N: float,
                params: VariatorParameters) -> SteadyWrap | None:
    """Steady equilibrium at ``ratio_geom``, ``lambda`` and secondary force ``F_s``.

    Returns None where no primary force holds the torque (``lambda >
    max_torque_ratio``: the primary wrap slides throughout and still falls short).

    Parameters
    ----------
    ratio_geom
        ``r_s / r_p`` inside the preset's range.
    torque_ratio
        ``lambda`` in [0, 1]; the primary torque is ``lambda 2 mu F_s r_p / cos beta``
        with ``mu`` the gross-slip level of the preset's law (the sliding active arc).
    F_s_N
        Secondary axial force [N], > 0.
    params
        Geometry (radii, centre distance, sheave angle) and friction law.
    """
    check_range("ratio_geom", ratio_geom, low=params.ratio_geom_min, high=params.ratio_geom_max)
    check_range("torque_ratio", torque_ratio, low=0.0, high=1.0)
    check_range("F_s_N", F_s_N, low=0.0, low_inclusive=False, unit="N")
    beta = params.half_sheave_angle_rad
    mu = gross_slip_mu(params.friction_law)
    e = mu / math.sin(beta)
    a0 = 0.5 / math.tan(beta)  # axial load per unit belt force and radian
    _, phi_p, phi_s = _wraps(ratio_geom, params)
    if torque_ratio > max_torque_ratio(ratio_geom, params) * (1.0 + 1e-12):
        return None
    dF = torque_ratio * 2.0 * mu * F_s_N / math.cos(beta)  # F_t - F_l = T / r_p
    if dF == 0.0:
        f_l, alpha = F_s_N / (a0 * phi_s), 0.0
    else:
        def secondary(f_l: float) -> float:
            return a0 * (f_l * (phi_s - math.log1p(dF / f_l) / e) + dF / e) - F_s_N

        # alpha = phi_s at the smallest slack force; there the residual is F_s (lambda - 1)
        f_lo = dF / math.expm1(e * phi_s)
        if secondary(f_lo) >= 0.0:
            f_l = f_lo
        else:
            f_l = brentq(secondary, f_lo, F_s_N / (a0 * phi_s) + dF, xtol=1e-12 * F_s_N,
                         rtol=1e-14)
        alpha = math.log1p(dF / f_l) / e
    f_t = f_l + dF
    F_p = a0 * (f_t * max(phi_p - alpha, 0.0) + dF / e)
    return SteadyWrap(F_p_N=F_p, F_s_N=F_s_N, F_tight_N=f_t, F_slack_N=f_l,
                      active_arc_rad=alpha, wrap_p_rad=phi_p, wrap_s_rad=phi_s,
                      thrust_ratio=F_p / F_s_N, torque_ratio=torque_ratio)


def thrust_ratio_steady(ratio_geom: float, torque_ratio: float,
                        params: VariatorParameters) -> float | None:
    """``kappa = F_p / F_s`` of :func:`steady_wrap` (independent of ``F_s``), or None."""
    sw = steady_wrap(ratio_geom, torque_ratio, 1.0e4, params)
    return None if sw is None else sw.thrust_ratio


# -- deflected sheaves: spiral running and radial friction --------------------------------
_CHI_EDGE = 0.5 * math.pi - 1e-6
"""Largest ``|chi|`` of the slip parametrisation ``c = 1 + eps tan(chi)``: ``tan`` 1e6, a
sliding direction within about 1e-6 rad of tangential (gross slip)."""


def deflection_amplitude_rad(F_ax_N: float, r_m: float, r_other_m: float,
                             params: VariatorParameters) -> float:
    """Groove-angle amplitude ``Delta`` [rad] a pulley takes under its own axial force.

    Sferra's eq. 20 (:func:`cvt_fmu.pulley.deformation_amplitude_rad`) correlates
    ``Delta`` with the torque; the deformation itself is the sheaves' answer to the axial
    load, and a torque needs a proportional clamping force, so the amplitude is taken as
    eq. 20 at the torque this force holds at the capacity formula,
    ``tau = 2 mu F_ax r / cos(beta)``: a compliance of about ``4.5e-5 * 2 mu r / cos(beta)
    / (r / r')^0.55`` rad/N (4e-7 rad/N on a 50 mm radius at ratio 1, ``Delta`` 8 mrad at
    20 kN, a radius variation ``Delta K`` of 4 %). The thrust ratios hardly depend on the
    amplitude (docs/system-model.md): with Coulomb friction only the sliding *direction*
    matters, and that is set by the shape of the deflection, not its size.
    """
    mu = gross_slip_mu(params.friction_law)
    tau = pulley.torque_capacity_Nm(abs(F_ax_N), r_m, mu, params.half_sheave_angle_rad)
    return pulley.deformation_amplitude_rad(tau, r_m, r_other_m)


class _DeflectedWrap:
    """One wrap on a deflected pulley: geometry on a fixed grid and the element balances.

    ``theta`` runs from the inlet (0) to the outlet (``phi``). The pitch radius is eq. 22,
    ``R = r (1 - Delta K cos(theta - theta_c))`` with ``theta_c`` of eq. 20, the local
    half-sheave angle eq. 18; the belt runs on this spiral, its direction at ``psi =
    atan(R' / R)`` to the circumferential one. Per unit belt speed ``V`` (an inextensible
    band: ``V`` is the same all round) the element slides on the sheave at ``v_t = cos psi -
    c R / r`` tangentially and ``v_g = sin psi / cos beta`` along the sheave's generator
    (the radial speed ``V sin psi`` and, to first order, the sheave's own axial wobble
    through the fixed deformation pattern), with ``c = omega r / V`` the pulley's speed
    factor. Coulomb friction ``mu N'`` per sheave opposes that direction. The element's
    balances per radian, with ``u_t, u_g`` the unit sliding components:

    * radial: ``(F sin psi)' - F cos psi + 2 N' (sin beta - mu u_g cos beta) = 0``;
    * tangential: ``(F cos psi)' + F sin psi - 2 mu u_t N' = 0``;
    * axial load on one sheave: ``N' (cos beta + mu u_g sin beta)``.

    Solved for ``N'`` and ``F'``: ``N' = F (1 - psi') / (2 cos psi (sin beta - mu u_g cos
    beta + mu u_t tan psi))`` and ``F' = F [sin psi (psi' - 1) + 2 mu u_t N'/F] / cos psi``,
    linear in ``F``: ``ln F`` and the axial force per unit inlet force are trapezoidal
    quadratures on ``n_grid`` points. The moment of the belt force, ``F R cos psi``,
    changes by the friction moment ``2 mu u_t N' R`` (an identity of the two balances).
    """

    def __init__(self, r_m, r_other_m, phi_rad, delta_rad, beta0_rad, mu, n_grid, n_chi=241):
        self.r, self.phi, self.delta, self.mu = r_m, phi_rad, delta_rad, mu
        self.n_chi, self._splines, self._branch = n_chi, None, None
        self.theta = np.linspace(0.0, phi_rad, n_grid)
        k = pulley.radius_sensitivity(beta0_rad)
        self.eps = abs(delta_rad) * k
        phase = self.theta - pulley.wedge_centre_rad(r_m, r_other_m)
        dk = delta_rad * k
        big_r = r_m * (1.0 - dk * np.cos(phase))
        r1 = r_m * dk * np.sin(phase)
        r2 = r_m * dk * np.cos(phase)
        self.R = big_r
        self.psi = np.arctan2(r1, big_r)
        self.dpsi = (r2 * big_r - r1 * r1) / (big_r * big_r + r1 * r1)
        self.beta = beta0_rad + 0.5 * delta_rad * np.cos(phase)
        self.moment_in = big_r[0] * math.cos(self.psi[0])
        self.moment_out = big_r[-1] * math.cos(self.psi[-1])
        self._dth = np.diff(self.theta)

    def c_of(self, chi: float) -> float:
        return 1.0 + self.eps * math.tan(chi)

    def profile(self, c):
        """Belt force (per unit inlet force), normal and axial loads along the wrap at ``c``.

        ``c`` a float, or an array of shape ``(m, 1)`` for ``m`` speed factors at once.
        """
        cos_psi, sin_psi = np.cos(self.psi), np.sin(self.psi)
        v_t = cos_psi - c * self.R / self.r
        v_g = sin_psi / np.cos(self.beta)
        speed = np.hypot(v_t, v_g)
        speed = np.where(speed > 0.0, speed, 1.0)  # a point of no sliding carries no friction
        u_t, u_g = v_t / speed, v_g / speed
        mu = self.mu
        n = (1.0 - self.dpsi) / (2.0 * cos_psi * (np.sin(self.beta) - mu * u_g * np.cos(self.beta)
                                                 + mu * u_t * np.tan(self.psi)))
        g = (sin_psi * (self.dpsi - 1.0) + 2.0 * mu * u_t * n) / cos_psi
        steps = 0.5 * (g[..., 1:] + g[..., :-1]) * self._dth
        ln_f = np.concatenate((np.zeros(steps.shape[:-1] + (1,)), np.cumsum(steps, axis=-1)),
                              axis=-1)
        f = np.exp(ln_f)
        axial = n * f * (np.cos(self.beta) + mu * u_g * np.sin(self.beta))
        return dict(ln_gain=ln_f[..., -1], F=f, N=n * f, u_t=u_t, u_g=u_g,
                    axial=np.sum(0.5 * (axial[..., 1:] + axial[..., :-1]) * self._dth, axis=-1))

    def _tables(self):
        """Gain and axial force per unit inlet force against ``chi``, as cubic splines.

        ``n_chi`` speed factors in one vectorised quadrature; the splines make the root
        searches of the closure cheap (their accuracy: tests/test_belt_steady.py).
        """
        if self._splines is None:
            chis = np.linspace(-_CHI_EDGE, _CHI_EDGE, self.n_chi)
            prof = self.profile((1.0 + self.eps * np.tan(chis))[:, None])
            self._splines = (CubicSpline(chis, prof["ln_gain"]), CubicSpline(chis, prof["axial"]))
            gains = prof["ln_gain"]
            ends = []
            for k, sign in ((int(np.argmax(gains)), -1.0), (int(np.argmin(gains)), 1.0)):
                lo, hi = chis[max(k - 1, 0)], chis[min(k + 1, len(chis) - 1)]
                res = minimize_scalar(lambda x, sign=sign: sign * float(self._splines[0](x)),
                                      bounds=(lo, hi), method="bounded",
                                      options=dict(xatol=1e-12))
                ends.append(float(res.x) if sign * res.fun <= sign * gains[k] else chis[k])
            self._branch = (ends[0], ends[1])
        return self._splines

    def ln_gain(self, chi: float) -> float:
        return float(self._tables()[0](chi))

    def axial(self, chi: float) -> float:
        return float(self._tables()[1](chi))

    def branch(self) -> tuple[float, float]:
        """``(chi_max, chi_min)``: the slip parameters of the largest and the smallest gain.

        The gain ``ln(F_out / F_in)`` falls with ``chi`` (a faster pulley) except near the
        ends of the range: where the belt also slides outwards, the radial friction adds
        to the pull of the belt force, the normal load rises and a mixed direction turns
        up to a few per cent more force than tangential sliding (``e phi``). The steady
        states are the branch between the extremes, which the no-load state lies on; past
        an extreme the wrap turns less force at more slip (a falling traction branch).
        """
        self._tables()
        return self._branch

    def chi_for(self, ln_gain: float) -> float | None:
        """The slip parameter on the steady branch whose wrap turns the inlet force by
        ``exp(ln_gain)``, or None if no steady state does."""
        chi_hi_gain, chi_lo_gain = self.branch()
        f_a, f_b = self.ln_gain(chi_hi_gain) - ln_gain, self.ln_gain(chi_lo_gain) - ln_gain
        if f_a < 0.0 or f_b > 0.0:
            return None
        if f_a == 0.0:
            return chi_hi_gain
        return brentq(lambda x: self.ln_gain(x) - ln_gain, chi_hi_gain, chi_lo_gain,
                      xtol=1e-13, rtol=1e-15)


@dataclass(frozen=True)
class DeflectedSteadyWrap:
    """The steady belt on deflected sheaves (:func:`steady_wrap_deflected`).

    Attributes
    ----------
    F_p_N, F_s_N, F_tight_N, F_slack_N, thrust_ratio, torque_ratio
        As in :class:`SteadyWrap`.
    delta_p_rad, delta_s_rad
        Groove-angle amplitudes ``Delta`` used on each pulley [rad].
    speed_factor_p, speed_factor_s
        ``c = omega r / V`` of each pulley (1 when the pulley's pitch speed is the belt's).
    radial_share_p, radial_share_s
        Share of the friction spent radially, ``int |u_g| N' / int N'`` [-].
    torque_p_Nm
        Primary torque from the strand moments [N.m] (per the ``F_s`` asked).
    """

    F_p_N: float
    F_s_N: float
    F_tight_N: float
    F_slack_N: float
    delta_p_rad: float
    delta_s_rad: float
    speed_factor_p: float
    speed_factor_s: float
    radial_share_p: float
    radial_share_s: float
    torque_p_Nm: float
    thrust_ratio: float
    torque_ratio: float


@lru_cache(maxsize=64)
def _deflected_wrap(r_m, r_other_m, phi_rad, delta_rad, beta0_rad, mu, n_grid):
    """A wrap and its tables, kept: the primary's fixed point reuses the secondary's."""
    return _DeflectedWrap(r_m, r_other_m, phi_rad, delta_rad, beta0_rad, mu, n_grid)


def _deflected_solve(ratio_geom, torque_ratio, F_s_N, params, delta_p, delta_s, n_grid,
                     want_limit=False):
    """One solve at fixed amplitudes: (result or None, lambda_max or None if not asked)."""
    beta0 = params.half_sheave_angle_rad
    mu = gross_slip_mu(params.friction_law)
    r_p, phi_p, phi_s = _wraps(ratio_geom, params)
    r_s = ratio_geom * r_p
    wp = _deflected_wrap(r_p, r_s, phi_p, delta_p, beta0, mu, n_grid)
    ws = _deflected_wrap(r_s, r_p, phi_s, delta_s, beta0, mu, n_grid)
    t_unit = pulley.torque_capacity_Nm(F_s_N, r_p, mu, beta0)  # lambda = 1

    def state(ln_rho):
        """F_t / F_l = rho: the driven wrap turns F_l into F_t, the driver F_t into F_l."""
        chi_s, chi_p = ws.chi_for(ln_rho), wp.chi_for(-ln_rho)
        if chi_s is None or chi_p is None:
            return None
        f_l = F_s_N / ws.axial(chi_s)
        f_t = f_l * math.exp(ln_rho)
        torque = f_t * wp.moment_in - f_l * wp.moment_out
        return dict(lam=torque / t_unit, F_p=f_t * wp.axial(chi_p), f_t=f_t, f_l=f_l,
                    chi_p=chi_p, chi_s=chi_s, torque=torque)

    # the largest force ratio either wrap turns on its steady branch; lambda along the
    # force ratio rises to a maximum (the steady limit) at or before it
    ws_hi, _ = ws.branch()
    _, wp_lo = wp.branch()
    ln_max = min(ws.ln_gain(ws_hi), -wp.ln_gain(wp_lo))
    # at F_t = F_l the strand moments differ (R at inlet and outlet), so lambda = 0 may
    # need F_t slightly below F_l: start the search from below
    ln_lo = -0.05
    while (st := state(ln_lo)) is None or st["lam"] > torque_ratio:
        ln_lo *= 2.0
        if ln_lo < -1.0:
            raise RuntimeError("no bracket for the force ratio")  # not met in the tests
    grid = np.linspace(ln_lo, ln_max, 17)
    lams = np.array([state(x)["lam"] for x in grid])
    k = int(np.argmax(lams))
    lam_max = None  # refined only where it is asked for or the torque is not held
    if want_limit or lams[k] < torque_ratio:
        ln_top, lam_max = grid[k], float(lams[k])
        if 0 < k < len(grid) - 1:
            res = minimize_scalar(lambda x: -state(x)["lam"], bounds=(grid[k - 1], grid[k + 1]),
                                  method="bounded", options=dict(xatol=1e-12))
            if -res.fun >= lam_max:
                ln_top, lam_max = float(res.x), -float(res.fun)
        if torque_ratio > lam_max:
            return None, lam_max
    # the root on the rising part: below the first grid point at or above the torque
    j = int(np.nonzero(lams[: k + 1] >= torque_ratio)[0][0]) if lams[k] >= torque_ratio else k
    hi = grid[j] if lams[k] >= torque_ratio else ln_top
    ln_rho = brentq(lambda x: state(x)["lam"] - torque_ratio, grid[max(j - 1, 0)], hi,
                    xtol=1e-13, rtol=1e-14)
    s = state(ln_rho)

    def radial_share(w, chi):
        p = w.profile(w.c_of(chi))
        return float(np.trapezoid(np.abs(p["u_g"]) * p["N"], w.theta)
                     / np.trapezoid(p["N"], w.theta))

    return DeflectedSteadyWrap(
        F_p_N=s["F_p"], F_s_N=F_s_N, F_tight_N=s["f_t"], F_slack_N=s["f_l"],
        delta_p_rad=delta_p, delta_s_rad=delta_s, speed_factor_p=wp.c_of(s["chi_p"]),
        speed_factor_s=ws.c_of(s["chi_s"]), radial_share_p=radial_share(wp, s["chi_p"]),
        radial_share_s=radial_share(ws, s["chi_s"]), torque_p_Nm=float(s["torque"]),
        thrust_ratio=s["F_p"] / F_s_N, torque_ratio=torque_ratio), lam_max


def steady_wrap_deflected(ratio_geom: float, torque_ratio: float, F_s_N: float,
                          params: VariatorParameters, *, delta_p_rad: float | None = None,
                          delta_s_rad: float | None = None, n_grid: int = 361,
                          ) -> DeflectedSteadyWrap | SteadyWrap | None:
    r"""Steady equilibrium on deflected sheaves, with the friction split by the sliding direction.

    The sheave deflection (eqs. 18-22) makes the belt run on a spiral, so it slides
    radially as well as tangentially everywhere on the wrap (no idle arc); the friction,
    of Coulomb magnitude ``mu N'``, splits into ``mu_t = mu u_t`` and ``mu_r = mu u_g``
    along the local sliding direction (:class:`_DeflectedWrap`), and the radial part
    changes the wedge balance: ``F = 2 N' (sin beta -+ mu_r cos beta)``, axial load
    ``N' (cos beta +- mu_r sin beta)``. Each pulley has one unknown, its speed factor
    ``c = omega r / V``, which sets the direction field; the driven wrap's ``c_s`` turns
    ``F_l`` into ``F_t``, the driver's ``c_p`` turns ``F_t`` back into ``F_l``; the
    secondary's axial integral fixes the force level and the strand moments ``F_t R_in
    cos psi_in - F_l R_out cos psi_out`` the torque. A root search on ``ln(F_t / F_l)``
    meets the asked ``lambda``.

    Parameters
    ----------
    ratio_geom, torque_ratio, F_s_N, params
        As :func:`steady_wrap`.
    delta_p_rad, delta_s_rad
        Groove-angle amplitudes; None: :func:`deflection_amplitude_rad` of each pulley's
        own axial force (for the primary a fixed point in ``F_p``, converged to 1e-8 of ``F_s``).
        Both 0: the rigid sheaves, whose kinematics leaves the sliding direction undefined
        (the belt sticks where the speeds match): then the rigid equilibrium
        :func:`steady_wrap` is returned.
    n_grid
        Quadrature points per wrap.

    Returns
    -------
    DeflectedSteadyWrap, or SteadyWrap on rigid sheaves, or None past the largest
    torque ratio a steady wrap holds (:func:`max_torque_ratio_deflected`).
    """
    check_range("ratio_geom", ratio_geom, low=params.ratio_geom_min, high=params.ratio_geom_max)
    check_range("torque_ratio", torque_ratio, low=0.0, high=1.0)
    check_range("F_s_N", F_s_N, low=0.0, low_inclusive=False, unit="N")
    check_range("n_grid", n_grid, low=50)
    if delta_p_rad == 0.0 and delta_s_rad == 0.0:
        return steady_wrap(ratio_geom, torque_ratio, F_s_N, params)
    r_p, _, _ = _wraps(ratio_geom, params)
    r_s = ratio_geom * r_p
    d_s = deflection_amplitude_rad(F_s_N, r_s, r_p, params) if delta_s_rad is None \
        else delta_s_rad
    if delta_p_rad is not None:
        return _deflected_solve(ratio_geom, torque_ratio, F_s_N, params, delta_p_rad, d_s,
                                n_grid)[0]
    F_p = F_s_N
    for _ in range(30):
        d_p = deflection_amplitude_rad(F_p, r_p, r_s, params)
        sw, _lam = _deflected_solve(ratio_geom, torque_ratio, F_s_N, params, d_p, d_s, n_grid)
        if sw is None:
            return None
        if abs(sw.F_p_N - F_p) <= 1e-8 * F_s_N:
            return sw
        F_p = sw.F_p_N
    raise RuntimeError("the primary amplitude did not converge")  # not met in the tests


def max_torque_ratio_deflected(ratio_geom: float, F_s_N: float, params: VariatorParameters,
                               *, n_grid: int = 361) -> float:
    """Largest ``lambda`` a steady wrap on deflected sheaves holds [-].

    The force ratio either wrap can turn at most (the driven wrap sliding tangentially
    backwards all round, or the driver forwards), with the amplitudes of
    :func:`deflection_amplitude_rad` (the primary's at ``F_p = F_s``, a choice: its
    amplitude barely moves the limit).
    """
    r_p, _, _ = _wraps(ratio_geom, params)
    r_s = ratio_geom * r_p
    return _deflected_solve(ratio_geom, 0.0, F_s_N, params,
                            deflection_amplitude_rad(F_s_N, r_p, r_s, params),
                            deflection_amplitude_rad(F_s_N, r_s, r_p, params), n_grid,
                            want_limit=True)[1]


def thrust_ratio_deflected(ratio_geom: float, torque_ratio: float, F_s_N: float,
                           params: VariatorParameters) -> float | None:
    """``kappa = F_p / F_s`` of :func:`steady_wrap_deflected` (amplitudes by load), or None."""
    sw = steady_wrap_deflected(ratio_geom, torque_ratio, F_s_N, params)
    return None if sw is None else sw.thrust_ratio
