r"""The rig chain's thrust ratio by Ide's method: the primary force of zero shift rate.

What Ide et al. (1995) do on a rig, on the multibody chain: both sheaves clamped by
forces, the secondary with ``F_s`` and the primary with ``F_p = k F_s``, the driven speed
imposed, the input torque applied; :func:`shift_rate_trial` is one run at ``k`` and its
running ratio's rate, :func:`chain_zero_shift_thrust` the ``k`` at which the ratio holds
(the thrust ratio ``kappa`` of :class:`cvt_fmu.characterize.DetailedChainSource`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from .params import ChainCVTParameters
from .rig import chain_rig_layout
from .stepper import ChainStepper

if TYPE_CHECKING:
    from ..variator import VariatorParameters

__all__ = ["shift_rate_trial", "chain_zero_shift_thrust"]


def shift_rate_trial(cfg: ChainCVTParameters, ratio_start: float, tau_in_Nm: float,
                     F_s_N: float, k: float, *, w_out_rad_s: float, settle_s: float,
                     window_s: float, n_sub: int) -> dict:
    """One run at ``F_p = k F_s``: settle, then the ratio's rate over the window.

    The rate is the least-squares slope of the running ratio ``r_s / r_p`` over ``n_sub``
    equal sub-windows of ``window_s`` (each a mean over its interval); the other outputs
    are means over the whole window. Where the chain leaves a groove (no link in contact
    on it in a sub-window, settling included) the run stops there and the rate is
    infinite: ``+inf`` if it left the primary (the ratio ran up), ``-inf`` if the
    secondary.
    """
    stepper = ChainStepper(cfg, groove="clamped",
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
    base: ChainCVTParameters | None = None,
) -> dict:
    """The primary force that holds ``ratio_geom`` at ``tau_in_Nm``: zero shift rate.

    What Ide et al. do on a rig: both sheaves force-controlled (``groove="clamped"``),
    the secondary with ``F_s``, the primary with ``F_p = k F_s``, the driven speed imposed,
    the input torque applied. Each evaluation lays the rig's chain afresh
    (:func:`chain_rig_layout`, the driver's inertia 0.02 kg m2: it only sets how fast the
    driver's speed settles), runs ``settle_s`` and measures the running ratio's rate
    over the next ``window_s`` (:func:`shift_rate_trial`); it rises (the secondary wins,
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
    cfg, _ = chain_rig_layout(params, ratio_geom, F_s_N, base=base)
    cfg = replace(cfg, driver_inertia_kgm2=0.02)
    kw = dict(w_out_rad_s=w_out_rad_s, settle_s=settle_s, window_s=window_s, n_sub=n_sub)

    def run(k):
        return shift_rate_trial(cfg, ratio_geom, tau_in_Nm, F_s_N, k, **kw)

    (lo, r_lo), (hi, r_hi), trace = _bracket(run, k_bracket, k_max)
    f_lo, f_hi = r_lo["rate_per_s"], r_hi["rate_per_s"]
    result = {"ratio_geom": ratio_geom, "tau_in_Nm": tau_in_Nm, "F_s_N": F_s_N,
              "bracket_rates": (f_lo, f_hi), "evaluations": len(trace), "trace": trace}
    if not f_lo > 0.0 > f_hi:  # (nan fails too)
        best = min((r_lo, r_hi), key=lambda r: abs(r["rate_per_s"]))
        return {**result, **best, "kappa": None, "converged": False,
                "reason": f"no bracket: rate {f_lo:+.3f} /s at k = {lo:g}, "
                          f"{f_hi:+.3f} /s at k = {hi:g}"}
    r = _zero_rate(run, (lo, r_lo), (hi, r_hi), trace, rate_tolerance_per_s,
                   k_resolution, max_iterations)
    result["evaluations"] = len(trace)
    converged = abs(r["rate_per_s"]) < rate_tolerance_per_s
    reason = "" if converged else _jump_reason(trace)
    return {**result, **r, "kappa": r["k"] if converged else None, "converged": converged,
            "reason": reason}


def _bracket(run: Callable[[float], dict], k_bracket: tuple[float, float], k_max: float
             ) -> tuple[tuple[float, dict], tuple[float, dict], list]:
    """The runs at the bracket's ends, ``((lo, run), (hi, run), trace)``: widened once,
    from the upper end to ``k_max``, if the ratio still rises at the upper end."""
    lo, hi = k_bracket
    r_lo, r_hi = run(lo), run(hi)
    trace = [(lo, r_lo["rate_per_s"]), (hi, r_hi["rate_per_s"])]
    if r_hi["rate_per_s"] > 0.0 and k_max > hi:  # the ratio still rises: widen once
        lo, r_lo = hi, r_hi
        hi = k_max
        r_hi = run(hi)
        trace.append((hi, r_hi["rate_per_s"]))
    return (lo, r_lo), (hi, r_hi), trace


class _RateHeld(Exception):
    """A run held the ratio within the tolerance: the search stops there."""


def _zero_rate(run: Callable[[float], dict], low: tuple[float, dict],
               high: tuple[float, dict], trace: list, rate_tolerance_per_s: float,
               k_resolution: float, max_iterations: int) -> dict:
    """Brent's method (``scipy.optimize.brentq``) on the shift rate in ``k`` between a
    bracket's ends ``(k, run)``, stopped by the first run within the tolerance; every
    new ``(k, rate)`` is appended to ``trace``. Returns that run, else the run of the
    smallest ``|rate|``."""
    (lo, r_lo), (hi, r_hi) = low, high
    runs = [r_lo, r_hi]
    known = {lo: r_lo["rate_per_s"], hi: r_hi["rate_per_s"]}  # brentq asks for the ends first

    def rate(k):
        if k in known:
            return float(np.clip(known[k], -1e3, 1e3))
        r = run(k)
        runs.append(r)
        trace.append((k, r["rate_per_s"]))
        if abs(r["rate_per_s"]) < rate_tolerance_per_s:
            raise _RateHeld
        # a lost chain (infinite rate) as a large finite one, for the root finder
        return float(np.clip(r["rate_per_s"], -1e3, 1e3))

    try:
        brentq(rate, lo, hi, xtol=k_resolution, maxiter=max_iterations)
    except _RateHeld:
        pass
    except RuntimeError:  # brentq's "failed to converge after maxiter"
        pass
    if abs(runs[-1]["rate_per_s"]) < rate_tolerance_per_s:
        return runs[-1]
    return min(runs, key=lambda r: abs(r["rate_per_s"]))


def _jump_reason(trace: list) -> str:
    """Why a search with a bracket found no zero: the rate jumps across it."""
    up = max((t for t in trace if t[1] > 0.0), key=lambda t: t[0])
    down = min((t for t in trace if t[1] < 0.0), key=lambda t: t[0])
    return (f"no zero shift rate in {len(trace)} runs: the rate jumps from "
            f"{up[1]:+.3f} /s at k = {up[0]:.4f} to {down[1]:+.3f} /s at "
            f"k = {down[0]:.4f}")
