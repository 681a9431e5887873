r"""The chain on the rig: clamped trials and the torque the chain carries at a clamping.

:func:`clamped_trial` is one run with both sheaves clamped and the driven speed imposed;
:func:`carried_excess_Nm` says whether it carried its input torque,
:func:`bisect_carrying` halves a bracket on that, and :func:`clamping_to_carry_N` finds
the smallest clamping that carries a torque (docs/chain.md, "Case 3 and the axial force").

For a reduced variator's map (:mod:`cvt_fmu.characterize`): :func:`chain_rig_layout`
lays the rig's links on a variator preset's running radii, and
:func:`chain_carried_torque_Nm` is the largest torque the chain carries there, over
:func:`rig_formula_Nm` the capacity factor (docs/system-model.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import fields, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError, check_range
from ..friction import gross_slip_mu
from ..geometry import wrap_angles_rad
from ..pulley import torque_capacity_Nm
from .layout import path_length_m
from .params import APPENDIX_C_CONFIGURATION, ChainCVTParameters
from .stepper import ChainOutputs, ChainStepper

if TYPE_CHECKING:
    from ..variator import VariatorParameters

__all__ = [
    "clamped_trial",
    "carried_excess_Nm",
    "bisect_carrying",
    "clamping_to_carry_N",
    "chain_rig_layout",
    "rig_formula_Nm",
    "chain_carried_torque_Nm",
]


def clamped_trial(
    params: ChainCVTParameters,
    tau_in_Nm: float,
    F_p_N: float,
    *,
    thrust_ratio: float = 1.1,
    w_out_rad_s: float = 20.0,
    duration_s: float = 0.4,
    window_s: float = 0.15,
    time_step_s: float = 1e-5,
) -> ChainOutputs:
    """Clamp both sheaves, drive the driver with ``tau_in_Nm``, impose the driven speed.

    From matching speeds at the reference radii, with ``F_s = thrust_ratio * F_p``
    (1.1 is the ratio of the two wrap angles, 3.29 / 2.99 rad: by the frictionless
    balance ``T phi = 2 F tan(beta)`` of a wrap at uniform tension, the thrust ratio that
    holds the reference ratio at zero torque), in steps of 10 ms (the driven pulley's
    Sferra widening follows the torque it delivers). Returns the means over the last
    ``window_s`` of the run: the chain carries the input torque when
    ``-tau_chain_in_Nm`` reaches ``tau_in_Nm``.
    """
    check_range("window_s", window_s, low=0.01, high=duration_s, unit="s")
    stepper = ChainStepper(
        params, time_step_s=time_step_s, groove="clamped",
        initial_driver_speed_rad_s=w_out_rad_s * params.driven_radius_m
        / params.driver_radius_m,
    )
    n_steps = max(1, round(duration_s / 0.01))
    n_window = max(1, round(window_s / 0.01))
    outs = [stepper.advance(0.01, tau_in_Nm, w_out_rad_s=w_out_rad_s, F_p_N=F_p_N,
                            F_s_N=thrust_ratio * F_p_N) for _ in range(n_steps)]
    window = outs[-n_window:]
    return ChainOutputs(**{f.name: float(np.mean([getattr(o, f.name) for o in window]))
                           for f in fields(ChainOutputs)})


def carried_excess_Nm(
    params: ChainCVTParameters, tau_in_Nm: float, F_p_N: float, *,
    fraction: float = 0.9, record: list | None = None, **trial,
) -> float:
    """How far the chain's torque on the driver exceeds ``fraction * tau_in_Nm`` [N m].

    One :func:`clamped_trial` (``trial`` passes its keywords): ``-tau_chain_in_Nm -
    fraction * tau_in_Nm`` over the trial's window; the chain carries ``tau_in_Nm`` at
    ``F_p_N`` when it is >= 0. The fraction is below 1 because the ratio is still
    drifting at the end of a short trial, which keeps the driver accelerating a little
    even when the chain holds. ``record``, if given, gets ``(tau_in_Nm, F_p_N, outputs)``
    appended.
    """
    check_range("fraction", fraction, low=0.0, high=1.0, low_inclusive=False)
    out = clamped_trial(params, tau_in_Nm, F_p_N, **trial)
    if record is not None:
        record.append((tau_in_Nm, F_p_N, out))
    return -out.tau_chain_in_Nm - fraction * tau_in_Nm


def bisect_carrying(
    excess: Callable[[float], float], x_carried: float, x_slipping: float, iterations: int,
) -> tuple[tuple[float, float | None], tuple[float, float | None]]:
    """Halve the bracket between a value that carries and one that does not.

    ``excess(x) >= 0`` means carried (:func:`carried_excess_Nm`); the ends are taken as
    given, not evaluated. Returns ``((x_carried, excess), (x_slipping, excess))`` of the
    last bracket, an excess None where that end was never evaluated.
    """
    check_range("iterations", iterations, low=0, high=60)
    carried, slipping = (x_carried, None), (x_slipping, None)
    for _ in range(int(iterations)):
        mid = 0.5 * (carried[0] + slipping[0])
        e = excess(mid)
        if e >= 0.0:
            carried = (mid, e)
        else:
            slipping = (mid, e)
    return carried, slipping


def clamping_to_carry_N(
    params: ChainCVTParameters,
    tau_in_Nm: float,
    *,
    fraction: float = 0.9,
    F_low_N: float = 1000.0,
    F_high_N: float = 16000.0,
    iterations: int = 7,
    **trial,
) -> float:
    """The smallest driver clamping force [N] at which the chain carries ``tau_in_Nm``.

    Bisects ``F_p`` between ``F_low_N`` and ``F_high_N`` (:func:`bisect_carrying`) on
    :func:`carried_excess_Nm` (``trial`` passes :func:`clamped_trial`'s keywords):
    carried when the chain's mean torque on the driver over the trial's window reaches
    ``fraction * tau_in_Nm``. Returns the upper end of the last bracket (within
    ``(F_high - F_low) / 2**iterations``).
    """
    check_range("F_low_N", F_low_N, low=0.0, high=F_high_N, unit="N")

    def excess(f_p: float) -> float:
        return carried_excess_Nm(params, tau_in_Nm, f_p, fraction=fraction, **trial)

    if excess(F_high_N) < 0.0:
        raise ParameterError(
            f"F_high_N = {F_high_N!r} N does not carry tau_in_Nm = {tau_in_Nm!r} N m"
        )
    (hi, _), _ = bisect_carrying(excess, F_high_N, F_low_N, iterations)
    return hi


def chain_rig_layout(
    params: VariatorParameters, ratio_geom: float, F_s_N: float, *,
    base: ChainCVTParameters | None = None,
) -> tuple[ChainCVTParameters, dict]:
    """The multibody rig laid on the preset's running radii, pretensioned for ``F_s_N``.

    The chain ``base`` (default Appendix C's links, bolts, friction and sheave angle,
    ``APPENDIX_C_CONFIGURATION``) on the radii ``radii_from_ratio(ratio_geom, params)``
    at the preset's centre distance, with as many of its links as fit the path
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
    from ..variator import radii_from_ratio  # here: importing the chain compiles no variator

    base = APPENDIX_C_CONFIGURATION if base is None else base
    r_p, r_s = radii_from_ratio(ratio_geom, params)
    geo = replace(base, driver_radius_m=r_p, driven_radius_m=r_s,
                  centre_distance_m=params.centre_distance_m, n_links=4)
    path = path_length_m(r_p, r_s, geo.centre_distance_m)
    n = int(path // base.link_length_m)
    wrap_p, wrap_s = wrap_angles_rad(r_p, r_s, geo.centre_distance_m)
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


def rig_formula_Nm(params: VariatorParameters, ratio_geom: float, F_s_N: float, *,
                   base: ChainCVTParameters | None = None) -> float:
    """``2 mu_sat F_s r_p / cos(beta)`` [N m] on the preset's primary running radius at
    ``ratio_geom``, with the rig chain's ``mu_sat`` and sheave angle (``base``, default
    Appendix C's): the formula the capacity factor divides the carried torque by."""
    from ..variator import radii_from_ratio  # here: importing the chain compiles no variator

    base = APPENDIX_C_CONFIGURATION if base is None else base
    r_p, _ = radii_from_ratio(ratio_geom, params)
    return torque_capacity_Nm(F_s_N, r_p, gross_slip_mu(base.friction), base.beta0_rad)


def chain_carried_torque_Nm(
    params: VariatorParameters,
    ratio_geom: float,
    F_s_N: float,
    *,
    fraction: float = 0.9,
    iterations: int = 7,
    duration_s: float = 1.0,
    window_s: float = 0.5,
    base: ChainCVTParameters | None = None,
    record: list | None = None,
) -> float:
    """The largest input torque [N m] the multibody chain carries at clamping ``F_s_N``.

    The rig (:func:`chain_rig_layout`: ``base``'s links, bolts, friction and sheave angle
    on the running radii ``radii_from_ratio(ratio_geom, params)`` at the preset's centre
    distance, pretensioned for ``F_s_N``; the base's own driver inertia) in
    :func:`clamped_trial`: both sheaves clamped, ``F_s = F_s_N`` and
    ``F_p = F_s_N / thrust`` with ``thrust = wrap_s / wrap_p`` (clamped_trial's
    ``thrust_ratio``: the force ratio at which both wedges balance the same tension at
    zero torque, 1.10 at the rig's ratio 1.5, clamped_trial's default), the driven speed
    imposed (20 rad/s), a constant input torque. The chain carries ``tau`` when its mean
    torque on the driver over the window reaches ``fraction * tau``
    (:func:`carried_excess_Nm`, the criterion of :func:`clamping_to_carry_N`). The
    torque is bisected (:func:`bisect_carrying`) between 0 and ``formula / fraction``, with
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
    cfg, lay = chain_rig_layout(params, ratio_geom, F_s_N, base=base)
    thrust = lay["thrust_ratio"]
    mu_sat = gross_slip_mu(cfg.friction)
    tau_high = torque_capacity_Nm(F_s_N, cfg.driver_radius_m, mu_sat, cfg.beta0_rad) / fraction

    def excess(tau: float) -> float:
        return carried_excess_Nm(cfg, tau, F_s_N / thrust, fraction=fraction,
                                 thrust_ratio=thrust, duration_s=duration_s,
                                 window_s=window_s, record=record)

    e_high = excess(tau_high)
    if e_high >= 0.0:
        raise ValueError(f"the chain counts as carrying {tau_high:.1f} N m, the formula over "
                         f"{fraction:g} (excess {e_high:+.1f} N m): a collapsed run, not a limit")
    (lo, e_lo), (hi, e_hi) = bisect_carrying(excess, 0.0, tau_high, iterations)
    if e_lo is None:
        raise ValueError(f"nothing carried above {hi:.2f} N m")
    e_hi = e_high if e_hi is None else e_hi
    return lo + (hi - lo) * e_lo / (e_lo - e_hi)
