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
    the multibody chain (``cvt_fmu.chain``, section 3.4): the torque it carries at the
    clamping (:func:`chain_carried_torque_Nm`) over the formula gives the capacity
    factor; thrust ratios come from the axial reaction on a
    held primary sheave with the secondary clamped (:func:`chain_holding_force`), where
    the chain settles in micro-slip (with the dissertation's chain it rarely does:
    docs/system-model.md).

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
    "chain_holding_force",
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
                 n_force: int = 4, force_max_N: float = 40e3,
                 force_min_N: float | None = None) -> Grid:
    """A grid spanning the preset's ratio range, lambda 0-1 and forces to ``force_max_N``
    (from ``force_min_N``, default ``force_max_N / n_force``)."""
    check_range("force_max_N", force_max_N, low=1e3, high=5e5, unit="N")
    force_min_N = force_max_N / n_force if force_min_N is None else force_min_N
    check_range("force_min_N", force_min_N, low=0.0, high=force_max_N, low_inclusive=False,
                unit="N")
    ln_i = np.linspace(math.log(params.ratio_geom_min), math.log(params.ratio_geom_max), n_ratio)
    return Grid(
        ratio_geom=tuple(np.exp(ln_i).tolist()),
        torque_ratio=tuple(np.linspace(0.0, 1.0, n_lambda).tolist()),
        clamping_force_N=tuple(np.linspace(force_min_N, force_max_N, n_force).tolist()),
    )


class OperatingPointSource(Protocol):
    """What a characterisation asks of a model at one operating point."""

    name: str

    def thrust_ratio(self, ratio_geom: float, torque_ratio: float,
                     F_s_N: float) -> float | None: ...

    def capacity_factor(self, ratio_geom: float, F_s_N: float) -> float | None: ...

    def torque_loss(self, ratio_geom: float, torque_ratio: float,
                    F_s_N: float) -> float | None: ...


@dataclass(frozen=True)
class LiteratureRelations:
    """Thrust ratio after Ide / Bonsen (``thrust_ratio_literature``), capacity factor 1."""

    params: VariatorParameters
    name: str = "literature"

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        return thrust_ratio_literature(ratio_geom, torque_ratio)

    def capacity_factor(self, ratio_geom, F_s_N):
        return 1.0

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return 0.0  # the preset's own mechanical losses alone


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

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return None  # the steady wrap is statics: no speeds, so no losses of its own


@dataclass
class DetailedChainSource:
    """Thrust ratios and capacity factors from the multibody chain (``chain.ChainCVT``).

    **Thrust ratio** (:meth:`thrust_ratio`, :func:`chain_holding_force`): the rig's links
    and bolts (Appendix C) laid on the preset's running radii at the grid's ratio and its
    centre distance, the secondary clamped with ``F_s``, the primary's movable sheave held
    (``groove="primary_held"``), the driven speed imposed, ``tau_in = lambda T_max(F_s)``
    with the chain's own ``mu_sat`` and sheave angle. Once settled, the axial reaction on
    the held sheave is the force that holds this ratio at this torque: ``kappa = F_p / F_s``.
    A point is accepted only if it settled (two successive windows agree within
    ``tolerance``) with the running ratio within ``ratio_tolerance`` of the grid's and
    moving less than ``max_ratio_drift_per_s``, the slip below ``max_slip``, and at
    least ``min_links_in_wrap`` links on the primary arc (with fewer, the rig's 30 mm
    links make a polygon, not a wrap); every run is kept in ``measured``.

    **Capacity factor** (:meth:`capacity_factor`): the largest input torque the rig
    carries at ``F_s`` (:func:`chain_carried_torque_Nm`, both sheaves clamped, the driven
    speed imposed) over ``torque_capacity_Nm(F_s, r_p, mu_sat, beta)`` with the chain's
    ``mu_sat`` and sheave angle. A point the set-up refuses or where nothing sensible is
    carried is declined (``declined``, lambda NaN); each answer is kept in
    ``capacity_measured`` with the running ratio of the last carried trial.
    ``capacity_iterations`` is the bisection's (fewer: coarser, faster).
    """

    params: VariatorParameters
    w_out_rad_s: float = 20.0
    window_s: float = 0.05
    max_s: float = 0.4
    tolerance: float = 0.02
    ratio_tolerance: float = 0.05
    max_slip: float = 0.05
    min_links_in_wrap: float = 5.0
    max_ratio_drift_per_s: float = 0.05
    name: str = "chain.ChainCVT"
    declined: list[tuple[float, float, float, str]] = field(default_factory=list)
    measured: list[dict] = field(default_factory=list)
    capacity_measured: list[dict] = field(default_factory=list)
    capacity_iterations: int = 7

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        try:
            m = chain_holding_force(self.params, ratio_geom, torque_ratio, F_s_N,
                                    w_out_rad_s=self.w_out_rad_s, window_s=self.window_s,
                                    max_s=self.max_s, tolerance=self.tolerance)
        except Exception as exc:  # the multibody set-up refuses some geometries
            self.declined.append((ratio_geom, torque_ratio, F_s_N,
                                  f"{type(exc).__name__}: {exc}"))
            return None
        self.measured.append(m)
        why = []
        if not m["settled"]:
            why.append(f"not settled in {m['t_s']:.2f} s (windows {m['kappa_windows']})")
        if abs(m["ratio_drift_per_s"]) > self.max_ratio_drift_per_s:
            why.append(f"ratio drifting {m['ratio_drift_per_s']:+.3f} /s")
        if abs(m["ratio_run"] / ratio_geom - 1.0) > self.ratio_tolerance:
            why.append(f"running ratio {m['ratio_run']:.3f}")
        if abs(m["slip"]) > self.max_slip:
            why.append(f"slip {m['slip']:.3f}")
        if m["links_in_primary_wrap"] < self.min_links_in_wrap:
            why.append(f"{m['links_in_primary_wrap']:.1f} links in the primary wrap")
        if not 0.2 < m["kappa"] < 5.0:
            why.append(f"kappa {m['kappa']:.3f}")
        if why:
            self.declined.append((ratio_geom, torque_ratio, F_s_N, "; ".join(why)))
            return None
        return float(m["kappa"])

    def capacity_factor(self, ratio_geom, F_s_N):
        from . import chain

        trials: list = []
        t0 = time.perf_counter()
        try:
            carried = chain_carried_torque_Nm(self.params, ratio_geom, F_s_N, record=trials,
                                              iterations=self.capacity_iterations)
        except Exception as exc:  # the multibody set-up refuses, or nothing is carried
            self.declined.append((ratio_geom, math.nan, F_s_N, f"{type(exc).__name__}: {exc}"))
            return None
        cfg = chain.APPENDIX_C_CONFIGURATION
        r_p = radii_from_ratio(ratio_geom, self.params)[0]
        formula = torque_capacity_Nm(F_s_N, r_p, float(cfg.friction.mu(1.0)), cfg.beta0_rad)
        factor = carried / formula
        held = [o for tau, _, o in trials if -o.tau_chain_in_Nm >= 0.9 * tau and tau > 0]
        self.capacity_measured.append({
            "ratio_geom": ratio_geom, "F_s_N": F_s_N, "carried_Nm": carried,
            "factor": factor, "trials": len(trials), "wall_s": time.perf_counter() - t0,
            "ratio_run": held[-1].r_s_m / held[-1].r_p_m if held else math.nan,
        })
        if not (math.isfinite(factor) and factor > 0.0):
            self.declined.append((ratio_geom, math.nan, F_s_N, f"factor {factor!r}"))
            return None
        return float(factor)

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return None  # not measured by the held-groove runs


def chain_rig_layout(
    params: VariatorParameters, ratio_geom: float, F_s_N: float, *, base=None,
) -> tuple:
    """The multibody rig laid on the preset's running radii, pretensioned for ``F_s_N``.

    The chain ``base`` (default Appendix C's links, bolts, friction and sheave angle,
    ``chain.APPENDIX_C_CONFIGURATION``) on the radii ``radii_from_ratio(ratio_geom,
    params)`` at the preset's centre distance, with as many of its links as fit the path
    and its force elements stretched so that the chain's tension ``T0 = 2 F_s tan(beta) /
    wrap_s`` (the frictionless wedge balance of the secondary) is the pretension. (The
    rig's own 34 links on this 1.60 m path would start with a 17 mm gap in every element,
    ~1.6 kN of pretension whatever the clamping.)

    Returns
    -------
    tuple
        ``(config, layout)``; ``layout`` holds ``path_m``, ``wrap_p_rad``, ``wrap_s_rad``,
        ``tension_N``, ``thrust_ratio`` (``wrap_s / wrap_p``: the ``F_s / F_p`` at which
        both wedges balance the same tension at zero torque) and ``closure_m`` (the bolt
        compression of that tension, ``F_s / K_b`` per link of the secondary wrap).

    Raises
    ------
    ValueError
        When the pretension would stretch each element more than half its pitch.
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
    cfg = replace(geo, n_links=n, link_length_m=path / n - stretch)
    links_in_wrap = wrap_s * r_s / (path / n)
    return cfg, {
        "path_m": path, "wrap_p_rad": wrap_p, "wrap_s_rad": wrap_s, "tension_N": tension,
        "thrust_ratio": wrap_s / wrap_p,
        "closure_m": F_s_N / links_in_wrap / cfg.bolt_stiffness_N_m,
    }


def chain_holding_force(
    params: VariatorParameters,
    ratio_geom: float,
    torque_ratio: float,
    F_s_N: float,
    *,
    w_out_rad_s: float = 20.0,
    window_s: float = 0.05,
    max_s: float = 0.4,
    tolerance: float = 0.02,
    base=None,
) -> dict:
    """The primary force that holds ``ratio_geom`` at ``lambda`` in the multibody chain.

    The chain (``base``, default Appendix C's links, bolts, friction and sheave angle) is
    laid on the running radii ``radii_from_ratio(ratio_geom, params)`` at the preset's
    centre distance, with as many of its links as fit and its force elements stretched
    so that the chain's tension ``T0 = 2 F_s tan(beta) / wrap_s`` (the frictionless
    wedge balance of the secondary) is the pretension; the held primary groove is closed
    by the bolt compression this tension gives (``F_s / K_b`` per link of the secondary
    wrap), so that the links run near the reference radii. The secondary is clamped with
    ``F_s``, the driven speed imposed, the driver's inertia 0.02 kg m2 (it only sets how
    fast the speed settles), ``tau_in = lambda 2 mu_sat F_s r_p / cos(beta)``. Windows of
    ``window_s`` run until the mean thrust ratio of two successive windows agrees within
    ``tolerance`` (at least three windows), or ``max_s``.

    Returns
    -------
    dict
        ``kappa`` (last window's ``F_axial_p / F_s``), ``settled``, ``kappa_windows``,
        ``ratio_run`` (running ``r_s / r_p``), ``ratio_windows``, ``ratio_drift_per_s``
        (between the last two windows), ``slip``, ``tau_in_Nm``, ``tau_out_Nm``,
        ``F_axial_s_N``, ``t_s`` and the inputs.
    """
    from . import chain

    cfg, lay = chain_rig_layout(params, ratio_geom, F_s_N, base=base)
    cfg = replace(cfg, driver_inertia_kgm2=0.02)
    r_p, r_s = cfg.driver_radius_m, cfg.driven_radius_m
    path, n, wrap_p = lay["path_m"], cfg.n_links, lay["wrap_p_rad"]
    closure = lay["closure_m"]
    mu_sat = float(cfg.friction.mu(1.0))
    tau = torque_ratio * torque_capacity_Nm(F_s_N, r_p, mu_sat, cfg.beta0_rad)
    stepper = chain.ChainStepper(cfg, groove="primary_held", primary_opening_m=-closure,
                                 initial_driver_speed_rad_s=w_out_rad_s * r_s / r_p)
    stepper.pulleys[1, chain.ck.S_OPEN] = -closure  # the secondary starts near its balance
    windows: list = []
    settled = False
    t = 0.0
    while t < max_s - 1e-9:
        out = stepper.advance(window_s, tau, w_out_rad_s=w_out_rad_s, F_s_N=F_s_N)
        t += window_s
        windows.append(out)
        if len(windows) >= 3:
            k1 = windows[-1].F_axial_p_N / F_s_N
            k0 = windows[-2].F_axial_p_N / F_s_N
            if abs(k1 - k0) <= tolerance * abs(k1):
                settled = True
                break
    last = windows[-1]
    if not (last.r_p_m > 0.0 and last.r_s_m > 0.0):
        raise ValueError("the chain left a groove (no link in contact)")
    ratio_run = last.r_s_m / last.r_p_m
    w_in = last.w_in_mean_rad_s
    slip = 1.0 - (w_out_rad_s * last.r_s_m) / (w_in * last.r_p_m) if w_in > 0 else math.nan
    return {
        "ratio_geom": ratio_geom, "torque_ratio": torque_ratio, "F_s_N": F_s_N,
        "kappa": last.F_axial_p_N / F_s_N, "settled": settled,
        "kappa_windows": [round(o.F_axial_p_N / F_s_N, 4) for o in windows[-3:]],
        "ratio_windows": [round(o.r_s_m / o.r_p_m, 4) for o in windows[-3:]],
        "ratio_drift_per_s": (ratio_run - windows[-2].r_s_m / windows[-2].r_p_m) / window_s,
        "ratio_run": ratio_run, "slip": slip, "tau_in_Nm": tau,
        "tau_out_Nm": last.tau_out_Nm, "F_axial_s_N": last.F_axial_s_N, "t_s": t,
        "n_links": n, "links_in_primary_wrap": wrap_p * r_p / (path / n),
    }


def chain_carried_torque_Nm(
    params: VariatorParameters,
    ratio_geom: float,
    F_s_N: float,
    *,
    fraction: float = 0.9,
    iterations: int = 7,
    duration_s: float = 1.0,
    window_s: float = 0.5,
    base=None,
    record: list | None = None,
) -> float:
    """The largest input torque [N m] the multibody chain carries at clamping ``F_s_N``.

    The rig (:func:`chain_rig_layout`: ``base``'s links, bolts, friction and sheave angle
    on the running radii ``radii_from_ratio(ratio_geom, params)`` at the preset's centre
    distance, pretensioned for ``F_s_N``; the base's own driver inertia) in
    :func:`cvt_fmu.chain.clamped_trial`: both sheaves clamped, ``F_s = F_s_N`` and
    ``F_p = F_s_N / thrust`` with ``thrust = wrap_s / wrap_p`` (clamped_trial's
    ``thrust_ratio``: the force ratio at which both wedges balance the same tension at
    zero torque, 1.10 at the rig's ratio 1.5, clamped_trial's default), the driven speed
    imposed (20 rad/s), a constant input torque. The chain carries ``tau`` when its mean
    torque on the driver over the window reaches ``fraction * tau``
    (:func:`cvt_fmu.chain.carried_excess_Nm`, the criterion of
    :func:`cvt_fmu.chain.clamping_to_carry_N`). The torque is bisected
    (:func:`cvt_fmu.chain.bisect_carrying`) between 0 and ``formula / fraction``, with
    ``formula = 2 mu_sat F_s r_p / cos(beta)`` (the secondary's capacity referred to the
    primary: there the criterion asks the chain for the whole formula, which it cannot
    give), ``iterations`` halvings; the result is the zero of the excess interpolated
    linearly in the last bracket (the excess is smooth in the torque: the carried share
    falls gradually, there is no sudden runaway).

    Settings (docs/system-model.md, measured at ratio 1.5, 6 kN): the trial is a
    transient (the carried torque builds in ~0.2 s, overshoots, then oscillates slowly
    while the ratio drifts at fixed clamping), so the default 0.4 s trial with a 0.15 s
    window catches the overshoot: 0.42 of the formula, against 0.36 at 0.7 s / 0.3 s.
    One second with the mean over the last 0.5 s gives 0.388, and 1.4 s / 0.7 s 0.391:
    settled within 1 %. The result depends on ``fraction`` (0.85: 0.448, 0.95: 0.340),
    which keeps clamping_to_carry_N's 0.9. A trial is deterministic: the same call gives
    the same torque to the last bit. 8 trials, ~6 s wall per point. ``record``, if
    given, gets every trial's ``(tau, F_p, ChainOutputs)`` (the running ratio drifts at
    fixed clamping: the outputs say how far).

    Raises
    ------
    ValueError
        When the layout refuses (:func:`chain_rig_layout`'s element-stretch limit),
        when ``formula / fraction`` counts as carried (the chain gives more than the
        formula: a collapsed run, not a limit) or when nothing is carried
        above ``formula / fraction / 2**iterations``.
    """
    from . import chain

    cfg, lay = chain_rig_layout(params, ratio_geom, F_s_N, base=base)
    thrust = lay["thrust_ratio"]
    mu_sat = float(cfg.friction.mu(1.0))
    tau_high = torque_capacity_Nm(F_s_N, cfg.driver_radius_m, mu_sat, cfg.beta0_rad) / fraction

    def excess(tau: float) -> float:
        return chain.carried_excess_Nm(cfg, tau, F_s_N / thrust, fraction=fraction,
                                       thrust_ratio=thrust, duration_s=duration_s,
                                       window_s=window_s, record=record)

    e_high = excess(tau_high)
    if e_high >= 0.0:
        raise ValueError(f"the chain counts as carrying {tau_high:.1f} N m, the formula over "
                         f"{fraction:g} (excess {e_high:+.1f} N m): a collapsed run, not a limit")
    (lo, e_lo), (hi, e_hi) = chain.bisect_carrying(excess, 0.0, tau_high, iterations)
    if e_lo is None:
        raise ValueError(f"nothing carried above {hi:.2f} N m")
    e_hi = e_high if e_hi is None else e_hi
    return lo + (hi - lo) * e_lo / (e_lo - e_hi)


@dataclass
class CharacterizationResult:
    """A map and where its entries came from.

    Attributes
    ----------
    map
        The :class:`ThrustRatioMap` (``map.source`` names the sources used).
    thrust_from_source, capacity_from_source, loss_from_source
        Boolean masks: True where the named source (not the literature fallback) answered.
    declined
        The source's declined points with the reason.
    wall_s
        Wall time of the characterisation [s].
    """

    map: ThrustRatioMap
    thrust_from_source: np.ndarray
    capacity_from_source: np.ndarray
    loss_from_source: np.ndarray
    declined: list = field(default_factory=list)
    wall_s: float = 0.0


SOURCES = {
    "literature": LiteratureRelations,
    "belt": DetailedBeltSource,
    "chain": DetailedChainSource,
}
"""Source name -> class (each takes the variator parameters)."""


_SOURCE_RECORDS = ("declined", "saturated", "measured")
"""List attributes a source may keep of what it did (the CLI reports them)."""


def _ask_at(source: OperatingPointSource, ratio: float, force: float,
            lambdas: tuple[float, ...]) -> tuple:
    """One (ratio, force) of the grid: the capacity factor, then the thrust ratio and the
    loss at each lambda (asked in this order, so that a source may answer the loss from
    the thrust ratio's run and the thrust ratio from the capacity it just measured), and
    what the source recorded meanwhile."""
    before = {n: len(getattr(source, n)) for n in _SOURCE_RECORDS if hasattr(source, n)}
    cap = source.capacity_factor(ratio, force)
    rows = [(source.thrust_ratio(ratio, lam, force), source.torque_loss(ratio, lam, force))
            for lam in lambdas]
    return cap, rows, {n: getattr(source, n)[k:] for n, k in before.items()}


def characterize(
    params: VariatorParameters,
    source: OperatingPointSource,
    grid: Grid,
    *,
    progress: Callable[[int, int], None] | None = None,
    workers: int = 1,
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
    workers
        Processes to spread the (ratio, force) pairs over (each pair's points run in one
        process, in order, on a copy of ``source``; its records come back into
        ``source``). 1 runs in this process.
    """
    check_range("workers", workers, low=1, high=64)
    t0 = time.perf_counter()
    fallback = LiteratureRelations(params)
    lambdas = tuple(grid.torque_ratio)
    ni, nl, nf = len(grid.ratio_geom), len(lambdas), len(grid.clamping_force_N)
    kap = np.empty((ni, nl, nf))
    cap = np.empty((ni, nf))
    kap_mask = np.zeros((ni, nl, nf), dtype=bool)
    cap_mask = np.zeros((ni, nf), dtype=bool)
    loss = np.zeros((ni, nl, nf))
    loss_mask = np.zeros((ni, nl, nf), dtype=bool)
    pairs = [(a, c) for a in range(ni) for c in range(nf)]
    total, done = ni * nf * (nl + 1), 0

    def fill(a: int, c: int, answer: tuple) -> None:
        nonlocal done
        ratio, force = grid.ratio_geom[a], grid.clamping_force_N[c]
        value, rows, _ = answer
        cap_mask[a, c] = value is not None
        cap[a, c] = value if value is not None else fallback.capacity_factor(ratio, force)
        for b, (k, l_) in enumerate(rows):
            kap_mask[a, b, c] = k is not None
            kap[a, b, c] = k if k is not None else fallback.thrust_ratio(ratio, lambdas[b],
                                                                          force)
            loss_mask[a, b, c] = l_ is not None
            loss[a, b, c] = l_ if l_ is not None else fallback.torque_loss(ratio, lambdas[b],
                                                                            force)
        done += nl + 1
        if progress is not None:
            progress(done, total)

    if workers == 1:
        for a, c in pairs:
            fill(a, c, _ask_at(source, grid.ratio_geom[a], grid.clamping_force_N[c], lambdas))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # spawn: fresh interpreters (numba loads its cache), no forked threads
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            futures = [ex.submit(_ask_at, source, grid.ratio_geom[a],
                                 grid.clamping_force_N[c], lambdas) for a, c in pairs]
            for (a, c), future in zip(pairs, futures, strict=True):
                answer = future.result()
                for name, records in answer[2].items():
                    getattr(source, name).extend(records)
                fill(a, c, answer)
    names = [source.name] if (kap_mask.any() or cap_mask.any()) else []
    if not (kap_mask.all() and cap_mask.all()):
        names.append("literature")
    thrust_map = ThrustRatioMap(
        np.array(grid.ratio_geom), np.array(grid.torque_ratio), np.array(grid.clamping_force_N),
        kap, cap, source="+".join(names), torque_loss=loss,
    )
    return CharacterizationResult(thrust_map, kap_mask, cap_mask, loss_mask,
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
    n_ratio, n_lambda, n_force, force_min_N, force_max_N
        Grid settings of :func:`default_grid`.
    why
        Why this source: the detailed models are the dissertation's rigs, which the
        compact-car units lie outside (docs/system-model.md).
    """

    preset: VariatorParameters
    source: Literal["detailed", "literature"]
    n_ratio: int = 7
    n_lambda: int = 6
    n_force: int = 4
    force_min_N: float | None = None
    force_max_N: float = 40e3
    why: str = ""

    def grid(self) -> Grid:
        return default_grid(self.preset, n_ratio=self.n_ratio, n_lambda=self.n_lambda,
                            n_force=self.n_force, force_min_N=self.force_min_N,
                            force_max_N=self.force_max_N)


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
        # 13 ratios: the carried torque has structure narrower than 7 resolve; 4.5-7.5 kN:
        # the rig's elements refuse 8 kN in overdrive, below 4 kN its answers are erratic
        TABLE_5_1_CHAIN, "detailed", n_ratio=13, force_min_N=4.5e3, force_max_N=7.5e3,
        why="the reduced counterpart of the dissertation's chain rig: the torque the "
            "multibody chain carries, its holding force and its loss"),
}
"""Map name (``VariatorParameters.map_name``) -> how its shipped map is made."""


def shipped_map_path(map_name: str) -> Path:
    """Where the shipped map ``map_name`` lives in the package (cvt_fmu/data/maps/)."""
    if map_name not in SHIPPED_MAPS:
        raise ParameterError(f"map_name = {map_name!r}; valid: {', '.join(SHIPPED_MAPS)}")
    return Path(__file__).resolve().parent / "data" / "maps" / f"{map_name}.npz"
