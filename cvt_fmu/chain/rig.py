r"""The chain on the rig: clamped trials and the torque the chain carries at a clamping.

:func:`clamped_trial` is one run with both sheaves clamped and the driven speed imposed;
:func:`carried_excess_Nm` says whether it carried its input torque,
:func:`bisect_carrying` halves a bracket on that, and :func:`clamping_to_carry_N` finds
the smallest clamping that carries a torque (docs/chain.md, "Case 3 and the axial force").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields

import numpy as np

from ..errors import ParameterError, check_range
from .params import ChainCVTParameters
from .stepper import ChainOutputs, ChainStepper

__all__ = ["clamped_trial", "carried_excess_Nm", "bisect_carrying", "clamping_to_carry_N"]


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
