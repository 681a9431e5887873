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
    factor; thrust ratios come from Ide's rig method, both sheaves force-controlled and
    the primary force searched for zero shift rate (:func:`chain_zero_shift_thrust`),
    with the torque the chain loses on the way (:meth:`DetailedChainSource.torque_loss`).

The physics here is free of progress bars: :func:`characterize` takes a ``progress``
callback, which the CLI connects to tqdm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

import numpy as np

from .chain.rig import chain_carried_torque_Nm, chain_rig_layout, rig_formula_Nm
from .chain.thrust import chain_zero_shift_thrust
from .errors import ParameterError, check_range
from .variator import (
    COMPACT_CAR_CHAIN,
    COMPACT_CAR_PUSH_BELT,
    TABLE_5_1_CHAIN,
    TABLE_5_4_BELT,
    ThrustRatioMap,
    VariatorParameters,
    thrust_ratio_literature,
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
    "chain_carried_torque_Nm",
    "chain_rig_layout",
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
    Every search is kept in ``measured``, keyed by ``(ratio, lambda, F_s)``. The chain
    settles a few per cent off the ratio it was laid at: :meth:`answered_ratio` says where,
    and :func:`characterize` moves the answers onto the grid's ratios.

    **Torque loss** (:meth:`torque_loss`): for a point :meth:`thrust_ratio` accepted,
    the torque the chain loses on the primary over ``T_max``,
    ``(tau_in - tau_out r_p_run / r_s_run) / T_max`` with the converged run's radii.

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
    thrust_settle_s: float = 0.3
    thrust_window_s: float = 0.2
    rate_tolerance_per_s: float = 0.003
    k_bracket: tuple[float, float] = (0.2, 3.0)
    k_max: float = 5.0
    carried_fraction: float = 0.9
    name: str = "chain.ChainCVT"
    declined: list[tuple[float, float, float, str]] = field(default_factory=list)
    measured: dict[tuple[float, float, float], dict] = field(default_factory=dict)
    capacity_measured: list[dict] = field(default_factory=list)
    capacity_iterations: int = 7
    # what capacity_factor returned per (ratio, F_s): the thrust points at that (ratio,
    # F_s) apply lambda times the capacity the reduced model will see
    capacity_factors: dict[tuple[float, float], float | None] = field(default_factory=dict)

    def torque_capacity_Nm(self, ratio_geom: float, F_s_N: float) -> float:
        """``T_max``: the reduced model's capacity at ``(ratio, F_s)`` with this factor."""
        key = (ratio_geom, F_s_N)
        if key not in self.capacity_factors:  # not asked yet (characterize asks first)
            self.capacity_factors[key] = self.capacity_factor(ratio_geom, F_s_N)
        factor = self.capacity_factors[key]
        return (1.0 if factor is None else factor) * rig_formula_Nm(self.params, ratio_geom,
                                                                    F_s_N)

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

    def answered_ratio(self, ratio_geom, torque_ratio, F_s_N):
        """The running ratio the chain held at a point :meth:`thrust_ratio` took: it
        settles a few per cent off the ratio it was laid at, so that is the ratio its
        thrust ratio and loss belong to (:func:`characterize` moves them onto the grid)."""
        m = self.measured.get((ratio_geom, torque_ratio, F_s_N))
        return None if m is None or not m["accepted"] else float(m["ratio_run"])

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
        trials: list = []
        t0 = time.perf_counter()
        self.capacity_factors[(ratio_geom, F_s_N)] = None  # until answered
        try:
            carried = chain_carried_torque_Nm(self.params, ratio_geom, F_s_N, record=trials,
                                              iterations=self.capacity_iterations)
        except Exception as exc:  # the multibody set-up refuses, or nothing is carried
            self.declined.append((ratio_geom, math.nan, F_s_N, f"{type(exc).__name__}: {exc}"))
            return None
        factor = carried / rig_formula_Nm(self.params, ratio_geom, F_s_N)
        held = [o for tau, _, o in trials if -o.tau_chain_in_Nm >= 0.9 * tau and tau > 0]
        self.capacity_measured.append({
            "ratio_geom": ratio_geom, "F_s_N": F_s_N, "carried_Nm": carried,
            "factor": factor, "trials": len(trials), "wall_s": time.perf_counter() - t0,
            "ratio_run": held[-1].r_s_m / held[-1].r_p_m if held else math.nan,
        })
        if not (math.isfinite(factor) and factor > 0.0):
            self.declined.append((ratio_geom, math.nan, F_s_N, f"factor {factor!r}"))
            return None
        self.capacity_factors[(ratio_geom, F_s_N)] = float(factor)
        return float(factor)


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


_SOURCE_RECORDS = ("declined", "saturated", "measured", "capacity_measured",
                   "capacity_factors")
"""Attributes (lists, dicts) in which a source keeps what it did (the CLI reports them)."""


def _ask_at(source: OperatingPointSource, ratio: float, force: float,
            lambdas: tuple[float, ...]) -> tuple:
    """One (ratio, force) of the grid: the capacity factor, then the thrust ratio and the
    loss at each lambda (asked in this order, so that a source may answer the loss from
    the thrust ratio's run and the thrust ratio from the capacity it just measured), and
    what the source recorded meanwhile (new list items, new dict entries)."""
    names = [n for n in _SOURCE_RECORDS if hasattr(source, n)]
    before = {n: (len(getattr(source, n)) if isinstance(getattr(source, n), list)
                  else set(getattr(source, n))) for n in names}
    cap = source.capacity_factor(ratio, force)
    rows = [(source.thrust_ratio(ratio, lam, force), source.torque_loss(ratio, lam, force))
            for lam in lambdas]
    records = {}
    for n in names:
        now = getattr(source, n)
        records[n] = (now[before[n]:] if isinstance(now, list)
                      else {k: v for k, v in now.items() if k not in before[n]})
    return cap, rows, records


def characterize(
    params: VariatorParameters,
    source: OperatingPointSource,
    grid: Grid,
    *,
    progress: Callable[[int, int], None] | None = None,
    workers: int = 1,
    fill: Literal["literature", "neighbours"] = "literature",
) -> CharacterizationResult:
    """Ask ``source`` at every grid point; fill what it declines from the literature.

    A source whose answers belong to another ratio than the one asked (a rig that
    settles a few per cent off where its chain was laid) says which through
    ``answered_ratio(ratio, lambda, F_s)``; then each (lambda, F_s) row of the thrust
    ratio and the loss is interpolated, linearly in ``ln i`` (extrapolated linearly past
    the outermost answers), from the answered ratios onto the grid's.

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
    fill
        What fills a declined entry: ``"literature"`` (the relations), or
        ``"neighbours"`` (the source's own answers nearest in lambda for the thrust ratio
        and the loss, in force for the capacity, linearly between them and held beyond;
        the literature only where a whole row declined). The masks stay False there.
    """
    check_range("workers", workers, low=1, high=64)
    if fill not in ("literature", "neighbours"):
        raise ParameterError(f"fill = {fill!r}; valid: literature, neighbours")
    t0 = time.perf_counter()
    fallback = LiteratureRelations(params)
    tables = _Tables.empty(grid)
    ni, nl, nf = tables.kap.shape
    total, done = ni * nf * (nl + 1), 0
    for (a, c), answer in _answers(source, grid, workers):
        tables.store(a, c, answer, grid, fallback)
        done += nl + 1
        if progress is not None:
            progress(done, total)
    if hasattr(source, "answered_ratio"):
        tables.onto_grid_ratios(source, grid)
    thrust_map = tables.to_map(grid, source.name, fill)
    return CharacterizationResult(thrust_map, tables.kap_mask, tables.cap_mask,
                                  tables.loss_mask, list(getattr(source, "declined", [])),
                                  time.perf_counter() - t0)


def _answers(source: OperatingPointSource, grid: Grid, workers: int):
    """``((a, c), answer)`` of :func:`_ask_at` for every (ratio, force) pair of the grid, in
    the grid's order: in this process, or spread over ``workers`` spawned processes (each
    pair's points in one of them, on a copy of ``source``), whose records are merged back
    into ``source`` before the pair's answer is yielded."""
    lambdas = tuple(grid.torque_ratio)
    pairs = [(a, c) for a in range(len(grid.ratio_geom))
             for c in range(len(grid.clamping_force_N))]
    if workers == 1:
        for a, c in pairs:
            yield (a, c), _ask_at(source, grid.ratio_geom[a], grid.clamping_force_N[c], lambdas)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn: fresh interpreters (numba loads its cache), no forked threads
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
        futures = [ex.submit(_ask_at, source, grid.ratio_geom[a], grid.clamping_force_N[c],
                             lambdas) for a, c in pairs]
        for (a, c), future in zip(pairs, futures, strict=True):
            answer = future.result()
            for name, records in answer[2].items():
                kept = getattr(source, name)
                if isinstance(kept, list):
                    kept.extend(records)
                else:
                    kept.update(records)
            yield (a, c), answer


@dataclass
class _Tables:
    """The map's tables while a characterisation fills them, and where the source answered."""

    kap: np.ndarray
    cap: np.ndarray
    loss: np.ndarray
    kap_mask: np.ndarray
    cap_mask: np.ndarray
    loss_mask: np.ndarray

    @classmethod
    def empty(cls, grid: Grid) -> _Tables:
        ni, nl, nf = len(grid.ratio_geom), len(grid.torque_ratio), len(grid.clamping_force_N)
        return cls(np.empty((ni, nl, nf)), np.empty((ni, nf)), np.zeros((ni, nl, nf)),
                   np.zeros((ni, nl, nf), dtype=bool), np.zeros((ni, nf), dtype=bool),
                   np.zeros((ni, nl, nf), dtype=bool))

    def store(self, a: int, c: int, answer: tuple, grid: Grid,
              fallback: LiteratureRelations) -> None:
        """One (ratio, force) pair's answers; the fallback's where the source declined."""
        ratio, force = grid.ratio_geom[a], grid.clamping_force_N[c]
        value, rows, _ = answer
        self.cap_mask[a, c] = value is not None
        self.cap[a, c] = value if value is not None else fallback.capacity_factor(ratio, force)
        for b, (k, l_) in enumerate(rows):
            lam = grid.torque_ratio[b]
            self.kap_mask[a, b, c] = k is not None
            self.kap[a, b, c] = k if k is not None else fallback.thrust_ratio(ratio, lam, force)
            self.loss_mask[a, b, c] = l_ is not None
            self.loss[a, b, c] = l_ if l_ is not None else fallback.torque_loss(ratio, lam,
                                                                                 force)

    def onto_grid_ratios(self, source, grid: Grid) -> None:
        """Move the answers of a source that answers at other ratios than it was asked
        (``answered_ratio``) onto the grid's ratios (:func:`_onto_grid_ratios`)."""
        ran = np.full(self.kap.shape, np.nan)
        for a, b, c in zip(*np.nonzero(self.kap_mask), strict=True):
            ran[a, b, c] = source.answered_ratio(grid.ratio_geom[a], grid.torque_ratio[b],
                                                 grid.clamping_force_N[c])
        self.kap = _onto_grid_ratios(grid.ratio_geom, ran, self.kap, self.kap_mask)
        self.loss = _onto_grid_ratios(grid.ratio_geom, ran, self.loss,
                                      self.loss_mask & self.kap_mask)

    def to_map(self, grid: Grid, source_name: str, fill: str) -> ThrustRatioMap:
        """The map, declined entries filled by ``fill``, its ``source`` naming who answered."""
        kap, cap, loss = self.kap, self.cap, self.loss
        kap_filled = np.zeros_like(self.kap_mask)
        cap_filled = np.zeros_like(self.cap_mask)
        if fill == "neighbours":
            kap, kap_filled = _fill_from_neighbours(kap, self.kap_mask, axis=1)
            loss, _ = _fill_from_neighbours(loss, self.loss_mask, axis=1)
            cap, cap_filled = _fill_from_neighbours(cap, self.cap_mask, axis=1)
        names = [source_name] if (self.kap_mask.any() or self.cap_mask.any()) else []
        if kap_filled.any() or cap_filled.any():
            names.append("neighbours")
        if not ((self.kap_mask | kap_filled).all() and (self.cap_mask | cap_filled).all()):
            names.append("literature")
        return ThrustRatioMap(
            np.array(grid.ratio_geom), np.array(grid.torque_ratio),
            np.array(grid.clamping_force_N), kap, cap, source="+".join(names), torque_loss=loss,
        )


def _onto_grid_ratios(ratios, ran: np.ndarray, values: np.ndarray,
                      mask: np.ndarray) -> np.ndarray:
    """``values`` answered at the ratios ``ran`` (per entry), interpolated along the ratio
    axis (axis 0) onto ``ratios`` where ``mask``: linear in ``ln i`` and ``ln value`` (a
    local power law, which stays positive), extrapolated by at most half a grid step in
    ``ln i`` and held beyond, with the slope from the outermost answer to the first one
    a grid step or more inside it (so that one odd answer at an end cannot be
    extrapolated far, nor two close ones give a wild slope); a row with a value <= 0 is
    linear in the value
    and held beyond its answers. Rows with fewer than two answers, and unmasked entries,
    stay."""
    out = values.copy()
    x_grid = np.log(np.asarray(ratios, dtype=float))
    for b in range(values.shape[1]):
        for c in range(values.shape[2]):
            ok = mask[:, b, c] & np.isfinite(ran[:, b, c])
            if ok.sum() < 2:
                continue
            x, y = np.log(ran[ok, b, c]), values[ok, b, c]
            order = np.argsort(x)
            x, y = x[order], y[order]
            positive = bool(np.all(y > 0.0))
            if positive:
                y = np.log(y)
            est = np.interp(x_grid, x, y)
            if positive:
                reach = 0.5 * (x_grid[1] - x_grid[0])
                lo = np.maximum(x_grid, x[0] - reach) < x[0]
                hi = np.minimum(x_grid, x[-1] + reach) > x[-1]
                step = 2.0 * reach
                first = np.nonzero(x >= x[0] + step)[0]
                last = np.nonzero(x <= x[-1] - step)[0]
                j = first[0] if first.size else x.size - 1
                k = last[-1] if last.size else 0
                if x[j] > x[0]:
                    dx = np.maximum(x_grid[lo], x[0] - reach) - x[0]
                    est[lo] = y[0] + dx * (y[j] - y[0]) / (x[j] - x[0])
                if x[-1] > x[k]:
                    dx = np.minimum(x_grid[hi], x[-1] + reach) - x[-1]
                    est[hi] = y[-1] + dx * (y[-1] - y[k]) / (x[-1] - x[k])
                est = np.exp(est)
            out[mask[:, b, c], b, c] = est[mask[:, b, c]]
    return out


def _fill_from_neighbours(values: np.ndarray, mask: np.ndarray,
                          axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Unmasked entries from the masked ones along ``axis`` (linear between, held beyond);
    lines with no masked entry stay. Returns the values and where they were filled."""
    v, m = np.moveaxis(values.copy(), axis, -1), np.moveaxis(mask, axis, -1)
    filled = np.zeros_like(m)
    idx = np.arange(v.shape[-1])
    for pos in np.ndindex(v.shape[:-1]):
        ok = m[pos]
        if ok.any() and not ok.all():
            v[pos][~ok] = np.interp(idx[~ok], idx[ok], v[pos][ok])
            filled[pos][~ok] = True
    return np.moveaxis(v, -1, axis), np.moveaxis(filled, -1, axis)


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
    fill
        What fills the entries the source declines (:func:`characterize`).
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
    fill: Literal["literature", "neighbours"] = "literature"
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
        # 50 torque ratios: the kink at the steady limit moves with the ratio (21 left
        # 0.6 % of random points more than 5 % off next to it, 50 none)
        TABLE_5_4_BELT, "detailed", n_lambda=50,
        why="the reduced counterpart of the dissertation's belt rig: its steady wrap"),
    "table_5_1_chain": ShippedMap(
        # 13 ratios: the carried torque has structure narrower than 7 resolve; 4.5-7.5 kN:
        # the rig's elements refuse 8 kN in overdrive, below 4 kN its answers are erratic
        TABLE_5_1_CHAIN, "detailed", n_ratio=13, force_min_N=4.5e3, force_max_N=7.5e3,
        fill="neighbours",
        why="the reduced counterpart of the dissertation's chain rig: the torque the "
            "multibody chain carries, its holding force and its loss"),
}
"""Map name (``VariatorParameters.map_name``) -> how its shipped map is made."""


def shipped_map_path(map_name: str) -> Path:
    """Where the shipped map ``map_name`` lives in the package (cvt_fmu/data/maps/)."""
    if map_name not in SHIPPED_MAPS:
        raise ParameterError(f"map_name = {map_name!r}; valid: {', '.join(SHIPPED_MAPS)}")
    return Path(__file__).resolve().parent / "data" / "maps" / f"{map_name}.npz"
