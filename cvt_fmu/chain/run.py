r"""A recorded run of the chain CVT: the tracked link, the pulleys, every link's position.

:func:`simulate_chain` steps a :class:`~cvt_fmu.chain.stepper.ChainStepper` in chunks and
keeps Appendix C's ``CVTStat`` record (:data:`SIGNALS`) every record interval in arrays
allocated once for the run, so memory does not grow with the steps.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..errors import check_range
from ..results import SimulationResult
from . import kernels as ck
from .params import ChainCVTParameters, Groove
from .signals import link_passing_frequency_Hz
from .stepper import ChainStepper, check_inputs

__all__ = ["SIGNALS", "simulate_chain"]

SIGNALS = {
    "link_distance_driver": (ck.R_DIST_DRIVER, "m"),
    "link_distance_driven": (ck.R_DIST_DRIVEN, "m"),
    "link_contact": (ck.R_CONTACT, "1"),
    "normal_force": (ck.R_NORMAL, "N"),
    "friction_radial": (ck.R_FRICTION_RADIAL, "N"),
    "friction_tangential": (ck.R_FRICTION_TANGENTIAL, "N"),
    "rel_velocity_radial": (ck.R_VEL_RADIAL, "m/s"),
    "rel_velocity_tangential": (ck.R_VEL_TANGENTIAL, "m/s"),
    "mu": (ck.R_MU, "1"),
    "slip_angle": (ck.R_SLIP_ANGLE, "rad"),
    "spring_force": (ck.R_SPRING, "N"),
    "tension": (ck.R_TENSION, "N"),
    "bolt_force": (ck.R_BOLT, "N"),
    "w_driver": (ck.R_W1, "rad/s"),
    "w_driven": (ck.R_W2, "rad/s"),
    "torque_driver": (ck.R_TQ1, "N.m"),
    "torque_driven": (ck.R_TQ2, "N.m"),
    "axial_force_driver": (ck.R_AX1, "N"),
    "axial_force_driven": (ck.R_AX2, "N"),
    "groove_opening_driver": (ck.R_OPEN1, "m"),
    "groove_opening_driven": (ck.R_OPEN2, "m"),
    "running_radius_driver": (ck.R_RUN1, "m"),
    "running_radius_driven": (ck.R_RUN2, "m"),
    "n_contact_driver": (ck.R_NCONTACT1, "1"),
    "n_contact_driven": (ck.R_NCONTACT2, "1"),
}
"""Result signal -> (record column, unit): Appendix C's CVTStat, and more."""


def simulate_chain(
    params: ChainCVTParameters,
    *,
    duration_s: float,
    tau_in_Nm: float = 200.0,
    tau_load_Nm: float = 100.0,
    w_out_rad_s: float | None = None,
    time_step_s: float = 1e-5,
    record_interval_s: float = 1e-3,
    groove: Groove = "fixed",
    F_p_N: float = 0.0,
    F_s_N: float = 0.0,
    tracked_link: int = 0,
    initial_driver_speed_rad_s: float = 0.0,
    on_progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run the chain CVT and record the tracked link, the pulleys and every link's position.

    Records are written every ``record_interval_s`` into arrays allocated once, so memory
    does not grow with the steps. Torques and axial forces are means over each record
    interval. ``on_progress(t_s)`` is called after each chunk of simulated time.

    Returns
    -------
    SimulationResult
        Signals of :data:`SIGNALS` plus ``link_xy`` (n_records, n_links, 2) [m];
        ``meta`` holds ``pitch_m``, ``time_step_s``, ``wall_s`` and
        ``link_passing_frequency_Hz`` (over the last 0.1 s).
    """
    check_range("duration_s", duration_s, low=0.0, low_inclusive=False, high=1e4, unit="s")
    check_range("record_interval_s", record_interval_s, low=time_step_s, high=duration_s,
                unit="s")
    stepper = ChainStepper(
        params, time_step_s=time_step_s, groove=groove, tracked_link=tracked_link,
        initial_driver_speed_rad_s=initial_driver_speed_rad_s,
    )
    check_inputs(duration_s, tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
    rec_every = max(1, round(record_interval_s / time_step_s))
    n_rec = int(round(duration_s / record_interval_s))
    wall0 = time.perf_counter()
    rec, link_xy = _record(stepper, n_rec, rec_every, record_interval_s,
                           (tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N), on_progress)
    meta = {
        "pitch_m": stepper.config.pitch_m,
        "time_step_s": record_interval_s / rec_every,
        "wall_s": time.perf_counter() - wall0,
        "duration_s": float(n_rec * record_interval_s),
        "tau_in_Nm": tau_in_Nm,
        "tau_load_Nm": tau_load_Nm,
        "groove": groove,
        "tracked_link": tracked_link,
        "driver_center_m": (0.0, 0.0),
        "driven_center_m": (params.centre_distance_m, 0.0),
        "driver_radius_m": params.driver_radius_m,
        "driven_radius_m": params.driven_radius_m,
    }
    signals = {name: rec[:, col].copy() for name, (col, _) in SIGNALS.items()}
    signals["link_xy"] = link_xy
    units = {name: unit for name, (_, unit) in SIGNALS.items()}
    units["link_xy"] = "m"
    result = SimulationResult(time_s=record_interval_s * np.arange(1, n_rec + 1),
                              signals=signals, units=units, meta=meta)
    result.meta["link_passing_frequency_Hz"] = link_passing_frequency_Hz(
        result, last_s=min(0.1, 0.5 * result.meta["duration_s"])
    )
    return result


def _record(stepper: ChainStepper, n_rec: int, rec_every: int, record_interval_s: float,
            inputs: tuple, on_progress: Callable[[float], None] | None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Step ``n_rec`` record intervals of ``rec_every`` equal steps, in chunks of about
    10 ms; returns the records (n_rec, N_RECORD) and every link's position.

    With the driven speed imposed and Sferra's widening on, the driven pulley's
    amplitude follows the chain torque of the last chunk (``inputs`` are ``(tau_in,
    tau_load, w_out, F_p, F_s)``).
    """
    rec = np.full((n_rec, ck.N_RECORD), np.nan)
    link_xy = np.zeros((n_rec, stepper.params.n_links, 2), dtype=np.float32)
    dt = record_interval_s / rec_every
    records_per_chunk = max(1, int(round(0.01 / record_interval_s)))
    u = stepper.input_vector(*inputs)
    follow_torque = inputs[2] is not None and stepper.params.pulley_deformation
    done = 0
    while done < n_rec:
        k = min(records_per_chunk, n_rec - done)
        written, _ = stepper.run_steps(k * rec_every, dt, u, rec_every=rec_every, rec=rec,
                                       link_xy=link_xy, rec_start=done)
        done += written
        if follow_torque:
            u = stepper.input_vector(*inputs)
        if on_progress is not None:
            on_progress(stepper.time_s)
    return rec, link_xy
