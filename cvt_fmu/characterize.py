"""Characterisation: the maps the reduced variator reads, from a grid of operating points.

Over a grid of (ratio, torque ratio ``lambda = T / T_max(F_s)``, secondary clamping force)
an :class:`OperatingPointSource` answers two questions:

* the thrust ratio ``kappa = F_p / F_s`` that holds the ratio at that torque, and
* the torque capacity relative to ``2 mu F r_p / cos(beta)`` (the capacity factor).

A source may decline a point (return None): then the literature relation fills it and
the map's mask records which entries came from where. Sources:

:class:`LiteratureRelations`
    ``thrust_ratio_literature`` (after Ide et al. 1995 and Bonsen et al. 2005) and the
    capstan-free capacity, factor 1.
:class:`DetailedBeltSource`
    ``cvt_fmu.belt_steady`` (the steady wrap equilibrium of the belt: radial balance,
    capstan build-up over the active arcs, axial load integrated over each wrap); past
    the torque ratio a steady wrap holds (underdrive) it keeps the limit value.
:class:`DetailedChainSource`
    the multibody chain (``cvt_fmu.chain.ChainCVT``, section 3.4) clamped with
    ``F_p = F_s = F`` at rest: its torque capacity ``mu_sat sum(2 N rho)`` over the
    formula gives the capacity factor; thrust ratios come from Ide's rig method, both
    sheaves force-controlled and the primary force searched for zero shift rate
    (:func:`chain_zero_shift_thrust`), with the torque the chain loses on the way
    (:meth:`DetailedChainSource.torque_loss`).

The physics here is free of progress bars: :func:`characterize` takes a ``progress``
callback, which the CLI connects to tqdm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal, Protocol

import numpy as np
from scipy.optimize import brentq

from .errors import ParameterError, check_range
from .variator import (
    COMPACT_CAR_CHAIN,
    COMPACT_CAR_PUSH_BELT,
    TABLE_5_1_CHAIN,
    TABLE_5_4_BELT,
    ThrustRatioMap,
    VariatorParameters,
    radii_from_ratio,
    thrust_ratio_literature,
    torque_capacity_Nm,
)

__all__ = [
    "Grid",
    "OperatingPointSource",
    "LiteratureRelations",
    "DetailedBeltSource",
    "DetailedChainSource",
    "CharacterizationResult",
    "characterize",
    "default_grid",
    "chain_zero_shift_thrust",
    "SOURCES",
    "shipped_map_path",
    "ShippedMap",
    "SHIPPED_MAPS",
]


@dataclass(frozen=True)
class Grid:
    """Operating points of a characterisation (axes as :class:`ThrustRatioMap` needs them).

    Parameters
    ----------
    ratio_geom
        Ratios, uniform in ``ln(ratio)``.
    torque_ratio
        ``lambda`` values, uniform over [0, 1].
    clamping_force_N
        Secondary clamping forces [N], uniform.
    """

    ratio_geom: tuple[float, ...]
    torque_ratio: tuple[float, ...]
    clamping_force_N: tuple[float, ...]

    def __post_init__(self) -> None:
        for name in ("ratio_geom", "torque_ratio", "clamping_force_N"):
            if len(getattr(self, name)) < 2:
                raise ParameterError(f"grid axis {name} needs at least 2 points")


def default_grid(params: VariatorParameters, *, n_ratio: int = 7, n_lambda: int = 6,
                 n_force: int = 4, force_max_N: float = 40e3) -> Grid:
    """A grid spanning the preset's ratio range, lambda 0-1 and forces to ``force_max_N``."""
    check_range("force_max_N", force_max_N, low=1e3, high=5e5, unit="N")
    ln_i = np.linspace(math.log(params.ratio_geom_min), math.log(params.ratio_geom_max), n_ratio)
    return Grid(
        ratio_geom=tuple(np.exp(ln_i).tolist()),
        torque_ratio=tuple(np.linspace(0.0, 1.0, n_lambda).tolist()),
        clamping_force_N=tuple(np.linspace(force_max_N / n_force, force_max_N, n_force).tolist()),
    )


class OperatingPointSource(Protocol):
    """What a characterisation asks of a model at one operating point."""

    name: str

    def thrust_ratio(self, ratio_geom: float, torque_ratio: float,
                     F_s_N: float) -> float | None: ...

    def capacity_factor(self, ratio_geom: float, F_s_N: float) -> float | None: ...


@dataclass(frozen=True)
class LiteratureRelations:
    """Thrust ratio after Ide / Bonsen (``thrust_ratio_literature``), capacity factor 1."""

    params: VariatorParameters
    name: str = "literature"

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        return thrust_ratio_literature(ratio_geom, torque_ratio)

    def capacity_factor(self, ratio_geom, F_s_N):
        return 1.0


@dataclass
class DetailedBeltSource:
    """Thrust ratios from the steady wrap equilibrium of the belt (``belt_steady``).

    :func:`cvt_fmu.belt_steady.thrust_ratio_steady` on the map's own preset: radial,
    tangential and axial balance of a belt element on rigid sheaves, capstan build-up
    over the active arc at each outlet (module docstring). Beyond the torque ratio a
    steady wrap holds (underdrive, ``lambda > max_torque_ratio``: the primary wrap slides
    throughout) there is no holding force; the entry keeps the value at the limit,
    ``kappa = lambda_max`` (the saturated primary, ``F_p = lambda_max F_s``), so that the
    map is continuous there and the clamping helper sees the primary as the weaker
    pulley; those points are listed in ``saturated``. The capacity factor is 1: a fully
    active wrap holds exactly ``2 mu F r / cos beta`` (tests/test_belt_steady.py).

    With ``sheave_deflection=True`` the source is
    :func:`cvt_fmu.belt_steady.steady_wrap_deflected` instead (deflected sheaves, spiral
    running, friction split by the sliding direction, amplitudes by load); past its
    ``lambda_max`` the entry is its thrust ratio at the limit. The shipped map uses
    neither (docs/system-model.md: both contradict the measured trends).
    """

    params: VariatorParameters
    name: str = "belt_steady"
    sheave_deflection: bool = False
    declined: list[tuple[float, float, float, str]] = field(default_factory=list)
    saturated: list[tuple[float, float, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.sheave_deflection and self.name == "belt_steady":
            self.name = "belt_steady_deflected"

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        from . import belt_steady

        if self.sheave_deflection:
            kappa = belt_steady.thrust_ratio_deflected(ratio_geom, torque_ratio, F_s_N,
                                                       self.params)
            if kappa is None:
                self.saturated.append((ratio_geom, torque_ratio, F_s_N))
                lam_max = belt_steady.max_torque_ratio_deflected(ratio_geom, F_s_N, self.params)
                # the limit is found at the primary amplitude of F_p = F_s: back off a little
                for back_off in (1e-6, 1e-3, 1e-2):
                    kappa = belt_steady.thrust_ratio_deflected(
                        ratio_geom, lam_max * (1.0 - back_off), F_s_N, self.params)
                    if kappa is not None:
                        break
            return None if kappa is None else float(kappa)
        lam_max = belt_steady.max_torque_ratio(ratio_geom, self.params)
        if torque_ratio > lam_max:
            self.saturated.append((ratio_geom, torque_ratio, F_s_N))
            return float(lam_max)
        return float(belt_steady.thrust_ratio_steady(ratio_geom, torque_ratio, self.params))

    def capacity_factor(self, ratio_geom, F_s_N):
        if self.sheave_deflection:
            return None  # left to the formula (the fallback's factor 1)
        # a fully sliding steady wrap holds exactly 2 mu F r / cos(beta) (tested in
        # tests/test_belt_steady.py), whatever the ratio and force: factor 1
        return 1.0


@dataclass
class DetailedChainSource:
    """Thrust ratios, torque losses and capacity factors from the multibody chain.

    **Thrust ratio** (:meth:`thrust_ratio`, :func:`chain_zero_shift_thrust`): Ide's rig
    method. The rig's links and bolts (Appendix C) laid on the preset's running radii at
    the grid's ratio and its centre distance, both sheaves force-controlled, the driven
    speed imposed (``w_out_rad_s``), ``tau_in = lambda T_max`` with
    ``T_max = c(i, F_s) 2 mu_sat F_s r_p / cos(beta)`` (the reduced model's capacity at
    that point: ``c`` the factor :meth:`capacity_factor` returned for this ``(i, F_s)``,
    cached in ``capacity_factors``; 1, the fallback's, where it declined or was not
    asked). ``kappa`` is the ``F_p / F_s`` at which the running ratio does not move
    (``|rate| < rate_tolerance_per_s`` after ``thrust_settle_s``, measured over
    ``thrust_window_s``). A point is declined (None, reason in ``declined``) without a
    bracket in ``k_bracket``, without convergence, or where the chain does not carry the
    input torque (``-tau_chain_in < carried_fraction tau_in``: the driver runs away).
    Every search is kept in ``measured``, keyed by ``(ratio, lambda, F_s)``.

    **Torque loss** (:meth:`torque_loss`): for a point :meth:`thrust_ratio` accepted,
    the torque the chain loses on the primary over ``T_max``,
    ``(tau_in - tau_out r_p_run / r_s_run) / T_max`` with the converged run's radii.

    **Capacity factor** (:meth:`capacity_factor`): the rig clamped with ``F_p = F_s = F``
    at rest at the preset's radii (0.5 m centre distance, as before): its torque capacity
    ``mu_sat sum(2 N rho)`` over ``2 mu_sat F r_p / cos beta``. A geometry the multibody
    set-up refuses is declined.
    """

    params: VariatorParameters
    settle_s: float = 0.3
    hold_torque_Nm: float = 10.0
    w_out_rad_s: float = 20.0
    thrust_settle_s: float = 0.3
    thrust_window_s: float = 0.2
    rate_tolerance_per_s: float = 0.003
    k_bracket: tuple[float, float] = (0.2, 3.0)
    k_max: float = 5.0
    carried_fraction: float = 0.9
    name: str = "chain.ChainCVT"
    declined: list[tuple[float, float, float, str]] = field(default_factory=list)
    measured: dict[tuple[float, float, float], dict] = field(default_factory=dict)
    capacity_factors: dict[tuple[float, float], float | None] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # keep what capacity_factor returns per (ratio, F_s): the thrust points at that
        # (ratio, F_s) apply lambda times the capacity the reduced model will see
        measure = self.capacity_factor

        def capacity_factor(ratio_geom, F_s_N):
            factor = measure(ratio_geom, F_s_N)
            self.capacity_factors[(ratio_geom, F_s_N)] = factor
            return factor

        capacity_factor.__doc__ = measure.__doc__
        self.capacity_factor = capacity_factor

    def torque_capacity_Nm(self, ratio_geom: float, F_s_N: float) -> float:
        """``T_max``: the reduced model's capacity at ``(ratio, F_s)`` with this factor."""
        from . import chain

        key = (ratio_geom, F_s_N)
        if key not in self.capacity_factors:
            self.capacity_factor(ratio_geom, F_s_N)
        factor = self.capacity_factors[key]
        base = chain.APPENDIX_C_CONFIGURATION
        r_p, _ = radii_from_ratio(ratio_geom, self.params)
        return (1.0 if factor is None else factor) * torque_capacity_Nm(
            F_s_N, r_p, float(base.friction.mu(1.0)), base.beta0_rad)

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        key = (ratio_geom, torque_ratio, F_s_N)
        t_max = self.torque_capacity_Nm(ratio_geom, F_s_N)
        tau = torque_ratio * t_max
        try:
            m = chain_zero_shift_thrust(
                self.params, ratio_geom, tau, F_s_N, w_out_rad_s=self.w_out_rad_s,
                settle_s=self.thrust_settle_s, window_s=self.thrust_window_s,
                rate_tolerance_per_s=self.rate_tolerance_per_s, k_bracket=self.k_bracket,
                k_max=self.k_max)
        except Exception as exc:  # the multibody set-up refuses some geometries
            m = {"kappa": None, "converged": False, "reason": f"{type(exc).__name__}: {exc}"}
        m = {**m, "torque_ratio": torque_ratio, "T_max_Nm": t_max}
        reason = m["reason"]
        if not reason and tau > 0.0 and -m["tau_chain_in_Nm"] < self.carried_fraction * tau:
            reason = (f"the chain does not carry: {-m['tau_chain_in_Nm']:.1f} of "
                      f"{tau:.1f} N.m (driver at {m['w_in_rad_s']:.1f} rad/s)")
        m["accepted"] = not reason
        m["reason"] = reason
        self.measured[key] = m
        if reason:
            self.declined.append((ratio_geom, torque_ratio, F_s_N, reason))
            return None
        return float(m["kappa"])

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        """Torque lost on the primary over ``T_max`` at a point :meth:`thrust_ratio` took.

        ``(tau_in - tau_out r_p_run / r_s_run) / T_max`` from the converged run (its
        running radii); None where the point was declined or not measured.
        """
        m = self.measured.get((ratio_geom, torque_ratio, F_s_N))
        if m is None or not m["accepted"]:
            return None
        lost = m["tau_in_Nm"] - m["tau_out_Nm"] * m["r_p_run_m"] / m["r_s_run_m"]
        return float(lost / m["T_max_Nm"])

    def capacity_factor(self, ratio_geom, F_s_N):
        from . import chain

        base = chain.APPENDIX_C_CONFIGURATION
        r_p, r_s = radii_from_ratio(ratio_geom, self.params)
        try:
            cfg = replace(base, driver_radius_m=r_p, driven_radius_m=r_s)
            model = chain.ChainCVT(cfg)
            y = None
            for k in range(max(1, round(self.settle_s / 0.01))):
                y = model.advance(k * 0.01, 0.01, dict(tau_in=self.hold_torque_Nm, w_out=0.0,
                                                       F_p=F_s_N, F_s=F_s_N, J_in_extra=0.0))
        except Exception as exc:  # the multibody set-up refuses some geometries
            self.declined.append((ratio_geom, math.nan, F_s_N, f"{type(exc).__name__}: {exc}"))
            return None
        mu_sat = float(cfg.friction.mu(1.0))
        beta = math.radians(cfg.half_sheave_angle_deg)
        formula = torque_capacity_Nm(F_s_N, y["r_p"], mu_sat, beta)
        factor = y["torque_capacity"] / formula
        if not (math.isfinite(factor) and 0.2 < factor < 5.0):
            self.declined.append((ratio_geom, math.nan, F_s_N, f"factor {factor!r}"))
            return None
        return float(factor)


def _rig_chain_layout(params: VariatorParameters, ratio_geom: float, F_s_N: float, *,
                      base=None) -> dict:
    """The rig's chain laid on the preset's running radii at ``ratio_geom``.

    The chain (``base``, default Appendix C's links, bolts, friction and sheave angle) is
    laid on ``radii_from_ratio(ratio_geom, params)`` at the preset's centre distance, with
    as many of its links as fit and its force elements stretched so that the chain's
    tension ``T0 = 2 F_s tan(beta) / wrap_s`` (the frictionless wedge balance of the
    secondary) is the pretension. The driver's inertia is 0.02 kg m2 (it only sets how
    fast the driver's speed settles). Raises ValueError where the elements would have to
    stretch more than half a pitch (the rig's links cannot carry that force).

    Returns
    -------
    dict
        ``cfg`` (the :class:`cvt_fmu.chain.ChainCVTParameters`), ``r_p``, ``r_s`` [m],
        ``n_links``, ``pitch_m`` (laid pitch), ``wrap_p``, ``wrap_s`` [rad],
        ``tension_N``, ``mu_sat``.
    """
    from . import chain

    base = chain.APPENDIX_C_CONFIGURATION if base is None else base
    r_p, r_s = radii_from_ratio(ratio_geom, params)
    geo = replace(base, driver_radius_m=r_p, driven_radius_m=r_s,
                  center_distance_m=params.centre_distance_m, n_links=4)
    path = chain._path_length_m(geo)
    n = int(path // base.link_length_m)
    _, _, wrap_p, wrap_s = chain._wrap_geometry(geo)
    tension = 2.0 * F_s_N * math.tan(geo.beta0_rad) / wrap_s
    stretch = base.clearance.stretch_m(tension)
    if stretch > 0.5 * path / n:
        raise ValueError(f"the chain's pretension {tension:.0f} N would stretch each link "
                         f"element {stretch * 1e3:.1f} mm, more than half its pitch")
    cfg = replace(geo, n_links=n, link_length_m=path / n - stretch, driver_inertia_kgm2=0.02)
    return {"cfg": cfg, "r_p": r_p, "r_s": r_s, "n_links": n, "pitch_m": path / n,
            "wrap_p": wrap_p, "wrap_s": wrap_s, "tension_N": tension,
            "mu_sat": float(cfg.friction.mu(1.0))}


def _chain_shift_rate(cfg, ratio_start: float, tau_in_Nm: float, F_s_N: float, k: float, *,
                      w_out_rad_s: float, settle_s: float, window_s: float,
                      n_sub: int) -> dict:
    """One run at ``F_p = k F_s``: settle, then the ratio's rate over the window.

    The rate is the least-squares slope of the running ratio ``r_s / r_p`` over ``n_sub``
    equal sub-windows of ``window_s`` (each a mean over its interval); the other outputs
    are means over the whole window. Where the chain leaves a groove (no link in contact
    on it in a sub-window, settling included) the run stops there and the rate is
    infinite: ``+inf`` if it left the primary (the ratio ran up), ``-inf`` if the
    secondary.
    """
    from . import chain

    stepper = chain.ChainStepper(cfg, groove="clamped",
                                 initial_driver_speed_rad_s=w_out_rad_s * ratio_start)
    F_p_N = k * F_s_N
    dt = window_s / n_sub
    n_settle = max(1, round(settle_s / dt))
    # settle and window in steps of dt, watching for a groove without a link in contact
    # (the chain fell through it; what follows is no running state)
    lost = 0.0
    outs = []
    for j in range(n_settle + n_sub):
        o = stepper.advance(settle_s / n_settle if j < n_settle else dt, tau_in_Nm,
                            w_out_rad_s=w_out_rad_s, F_p_N=F_p_N, F_s_N=F_s_N)
        if j >= n_settle:
            outs.append(o)
        if o.r_p_m <= 0.0 or o.r_s_m <= 0.0:
            lost = math.inf if o.r_p_m <= 0.0 else -math.inf
            break
    if lost:
        # the chain left a groove: the ratio ran away (up if it left the primary)
        outs = [o]
        ratios = np.full(1, math.nan)
        rate = lost
    else:
        ratios = np.array([o.r_s_m / o.r_p_m for o in outs])
        t = (np.arange(n_sub) + 0.5) * dt
        rate = float(np.polyfit(t, ratios, 1)[0])

    def mean(name):
        return float(np.mean([getattr(o, name) for o in outs]))

    r_p, r_s, w_in = mean("r_p_m"), mean("r_s_m"), mean("w_in_mean_rad_s")
    return {
        "k": k, "rate_per_s": rate, "ratio_run": float(np.mean(ratios)),
        "r_p_run_m": r_p, "r_s_run_m": r_s, "w_in_rad_s": w_in,
        "w_out_rad_s": mean("w_out_mean_rad_s"),
        "slip": 1.0 - (w_out_rad_s * r_s) / (w_in * r_p) if w_in > 0.0 and r_p > 0.0 else math.nan,
        "tau_out_Nm": mean("tau_out_Nm"), "tau_chain_in_Nm": mean("tau_chain_in_Nm"),
        "F_axial_p_N": mean("F_axial_p_N"), "F_axial_s_N": mean("F_axial_s_N"),
    }


def chain_zero_shift_thrust(
    params: VariatorParameters,
    ratio_geom: float,
    tau_in_Nm: float,
    F_s_N: float,
    *,
    w_out_rad_s: float = 20.0,
    settle_s: float = 0.3,
    window_s: float = 0.2,
    n_sub: int = 4,
    rate_tolerance_per_s: float = 0.003,
    k_bracket: tuple[float, float] = (0.2, 3.0),
    k_max: float = 5.0,
    k_resolution: float = 1e-4,
    max_iterations: int = 20,
    base=None,
) -> dict:
    """The primary force that holds ``ratio_geom`` at ``tau_in_Nm``: zero shift rate.

    What Ide et al. do on a rig: both sheaves force-controlled (``groove="clamped"``),
    the secondary with ``F_s``, the primary with ``F_p = k F_s``, the driven speed imposed,
    the input torque applied. Each evaluation lays the rig's chain afresh
    (:func:`_rig_chain_layout`), runs ``settle_s`` and measures the running ratio's rate
    over the next ``window_s`` (:func:`_chain_shift_rate`); it rises (the secondary wins,
    ratio up) at small ``k`` and falls at large ``k``. The thrust ratio ``kappa`` is the
    ``k`` of zero rate, found by Brent's method (``scipy.optimize.brentq``) on
    ``k_bracket`` (widened once to ``k_max`` if the ratio still rises at its upper end)
    until ``|rate| < rate_tolerance_per_s``. Where the bracket shrinks below
    ``k_resolution`` (or ``max_iterations`` runs pass) without that, the rate jumps across
    the bracket (e.g. from a chain lost on the primary to a ratio running down): no
    ``k`` holds the ratio, the point is not converged (``kappa`` None, ``reason``).
    Every run starts from the same lay-out, so the search is deterministic.

    Returns
    -------
    dict
        ``kappa`` (None unless converged), ``converged``, ``reason`` (why not, else
        ""), ``rate_per_s`` (of the last evaluation), ``ratio_run``, ``r_p_run_m``,
        ``r_s_run_m``, ``slip``, ``tau_out_Nm``, ``tau_chain_in_Nm``, ``w_in_rad_s``,
        ``w_out_rad_s``, ``F_axial_p_N``, ``F_axial_s_N`` (of the run at ``kappa``),
        ``evaluations``, ``bracket_rates``, ``trace`` (every ``(k, rate)``) and the inputs.
    """
    lay = _rig_chain_layout(params, ratio_geom, F_s_N, base=base)
    kw = dict(w_out_rad_s=w_out_rad_s, settle_s=settle_s, window_s=window_s, n_sub=n_sub)

    def run(k):
        return _chain_shift_rate(lay["cfg"], ratio_geom, tau_in_Nm, F_s_N, k, **kw)

    lo, hi = k_bracket
    r_lo, r_hi = run(lo), run(hi)
    f_lo, f_hi = r_lo["rate_per_s"], r_hi["rate_per_s"]
    trace = [(lo, f_lo), (hi, f_hi)]
    if f_hi > 0.0 and k_max > hi:  # the ratio still rises: widen the bracket once
        lo, r_lo, f_lo = hi, r_hi, f_hi
        hi = k_max
        r_hi = run(hi)
        f_hi = r_hi["rate_per_s"]
        trace.append((hi, f_hi))
    result = {"ratio_geom": ratio_geom, "tau_in_Nm": tau_in_Nm, "F_s_N": F_s_N,
              "bracket_rates": (f_lo, f_hi), "evaluations": len(trace), "trace": trace}
    if not f_lo > 0.0 > f_hi:  # (nan fails too)
        best = min((r_lo, r_hi), key=lambda r: abs(r["rate_per_s"]))
        return {**result, **best, "kappa": None, "converged": False,
                "reason": f"no bracket: rate {f_lo:+.3f} /s at k = {lo:g}, "
                          f"{f_hi:+.3f} /s at k = {hi:g}"}
    runs = [r_lo, r_hi]

    class _Held(Exception):
        pass

    known = {lo: f_lo, hi: f_hi}  # brentq asks for the ends first

    def rate(k):
        if k in known:
            return float(np.clip(known[k], -1e3, 1e3))
        r = run(k)
        runs.append(r)
        trace.append((k, r["rate_per_s"]))
        if abs(r["rate_per_s"]) < rate_tolerance_per_s:
            raise _Held
        # a lost chain (infinite rate) as a large finite one, for the root finder
        return float(np.clip(r["rate_per_s"], -1e3, 1e3))

    try:
        brentq(rate, lo, hi, xtol=k_resolution, maxiter=max_iterations)
    except _Held:
        pass
    except RuntimeError:  # brentq's "failed to converge after maxiter"
        pass
    r = runs[-1] if abs(runs[-1]["rate_per_s"]) < rate_tolerance_per_s else min(
        runs, key=lambda r: abs(r["rate_per_s"]))
    result["evaluations"] = len(trace)
    converged = abs(r["rate_per_s"]) < rate_tolerance_per_s
    reason = ""
    if not converged:
        up = max((t for t in trace if t[1] > 0.0), key=lambda t: t[0])
        down = min((t for t in trace if t[1] < 0.0), key=lambda t: t[0])
        reason = (f"no zero shift rate in {len(trace)} runs: the rate jumps from "
                  f"{up[1]:+.3f} /s at k = {up[0]:.4f} to {down[1]:+.3f} /s at "
                  f"k = {down[0]:.4f}")
    return {**result, **r, "kappa": r["k"] if converged else None, "converged": converged,
            "reason": reason}


@dataclass
class CharacterizationResult:
    """A map and where its entries came from.

    Attributes
    ----------
    map
        The :class:`ThrustRatioMap` (``map.source`` names the sources used).
    thrust_from_source, capacity_from_source
        Boolean masks: True where the named source (not the literature fallback) answered.
    declined
        The source's declined points with the reason.
    wall_s
        Wall time of the characterisation [s].
    """

    map: ThrustRatioMap
    thrust_from_source: np.ndarray
    capacity_from_source: np.ndarray
    declined: list = field(default_factory=list)
    wall_s: float = 0.0


SOURCES = {
    "literature": LiteratureRelations,
    "belt": DetailedBeltSource,
    "chain": DetailedChainSource,
}
"""Source name -> class (each takes the variator parameters)."""


def characterize(
    params: VariatorParameters,
    source: OperatingPointSource,
    grid: Grid,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> CharacterizationResult:
    """Ask ``source`` at every grid point; fill what it declines from the literature.

    Parameters
    ----------
    params
        The variator the map is for (ratio range, geometry, friction law).
    source
        An :class:`OperatingPointSource`.
    grid
        The operating points.
    progress
        Called as ``progress(done, total)`` after each point (the CLI's progress bar).
    """
    t0 = time.perf_counter()
    fallback = LiteratureRelations(params)
    ni, nl, nf = len(grid.ratio_geom), len(grid.torque_ratio), len(grid.clamping_force_N)
    kap = np.empty((ni, nl, nf))
    cap = np.empty((ni, nf))
    kap_mask = np.zeros((ni, nl, nf), dtype=bool)
    cap_mask = np.zeros((ni, nf), dtype=bool)
    total, done = ni * nf * (nl + 1), 0
    for a, ratio in enumerate(grid.ratio_geom):
        for c, force in enumerate(grid.clamping_force_N):
            value = source.capacity_factor(ratio, force)
            cap_mask[a, c] = value is not None
            cap[a, c] = value if value is not None else fallback.capacity_factor(ratio, force)
            done += 1
            for b, lam in enumerate(grid.torque_ratio):
                value = source.thrust_ratio(ratio, lam, force)
                kap_mask[a, b, c] = value is not None
                kap[a, b, c] = value if value is not None else fallback.thrust_ratio(
                    ratio, lam, force)
                done += 1
                if progress is not None:
                    progress(done, total)
    names = [source.name] if (kap_mask.any() or cap_mask.any()) else []
    if not (kap_mask.all() and cap_mask.all()):
        names.append("literature")
    thrust_map = ThrustRatioMap(
        np.array(grid.ratio_geom), np.array(grid.torque_ratio), np.array(grid.clamping_force_N),
        kap, cap, source="+".join(names),
    )
    return CharacterizationResult(thrust_map, kap_mask, cap_mask,
                                  list(getattr(source, "declined", [])),
                                  time.perf_counter() - t0)


@dataclass(frozen=True)
class ShippedMap:
    """How one shipped map (``cvt_fmu/data/maps/<name>.npz``) is made.

    ``cvt-fmu characterize KIND [--preset NAME]`` uses these settings unless told
    otherwise, so the bare command regenerates the shipped map of the preset.

    Attributes
    ----------
    preset
        The variator the map is characterised for (its ``map_name`` is the map's name).
    source
        ``"detailed"`` (the kind's detailed source) or ``"literature"``.
    n_lambda, force_max_N
        Grid settings of :func:`default_grid` (7 ratios and 4 forces in all maps).
    why
        Why this source: the detailed models are the dissertation's rigs, which the
        compact-car units lie outside (docs/system-model.md).
    """

    preset: VariatorParameters
    source: Literal["detailed", "literature"]
    n_lambda: int = 6
    force_max_N: float = 40e3
    why: str = ""

    def grid(self) -> Grid:
        return default_grid(self.preset, n_lambda=self.n_lambda, force_max_N=self.force_max_N)


SHIPPED_MAPS: dict[str, ShippedMap] = {
    "belt": ShippedMap(
        COMPACT_CAR_PUSH_BELT, "literature",
        why="the belt's steady wrap contradicts the thrust ratios measured on push belts"),
    "chain": ShippedMap(
        COMPACT_CAR_CHAIN, "literature",
        why="the dissertation's chain (30 mm links, 93 kN/m elements) cannot carry the "
            "compact unit's 10-40 kN"),
    "table_5_4_belt": ShippedMap(
        TABLE_5_4_BELT, "detailed", n_lambda=21,
        why="the reduced counterpart of the dissertation's belt rig: its steady wrap"),
    "table_5_1_chain": ShippedMap(
        TABLE_5_1_CHAIN, "detailed", force_max_N=8e3,
        why="the reduced counterpart of the dissertation's chain rig: the torque the "
            "multibody chain carries"),
}
"""Map name (``VariatorParameters.map_name``) -> how its shipped map is made."""


def shipped_map_path(map_name: str) -> Path:
    """Where the shipped map ``map_name`` lives in the package (cvt_fmu/data/maps/)."""
    if map_name not in SHIPPED_MAPS:
        raise ParameterError(f"map_name = {map_name!r}; valid: {', '.join(SHIPPED_MAPS)}")
    return Path(__file__).resolve().parent / "data" / "maps" / f"{map_name}.npz"
