"""The CVT controller: engine on its efficient line, clamping with a safety factor.

A production CVT control unit does two things, and so does this model:

1. **Ratio.** The demanded engine power is ``P_dem = throttle x P_max`` (a
   power-based pedal map, ``P_max`` the engine's maximum full-load power). The target
   engine speed is the speed of least fuel flow for that power, the engine's
   minimum-BSFC line (:func:`cvt_fmu.engine.min_bsfc_speed_rad_s`). With the launch
   device locked the primary turns at engine speed, so the ratio target is

   .. math:: i^* = \\mathrm{clip}(\\omega_e^* / \\omega_s,\\ i_{min},\\ i_{max})

   (``w_e^*`` through a first-order filter, ``target_filter_s``) and below
   ``launch_speed_m_s`` (vehicle speed) it is the underdrive stop ``i_max``, ready for
   the next launch. The command follows ``i^*`` at a limited rate
   (``ratio_rate_max_per_s``): a step in ``i^*`` would otherwise ask the engine and
   primary inertia for a torque spike that slips the belt. The primary force is the
   thrust-ratio force that holds the *present* ratio (evaluating it at the target
   instead makes the loop unstable: the hold force grows with the ratio in
   underdrive) minus a PI correction scheduled with Ide's shift law
   ``di/dt = -k |w_p| (F_p - F_hold)``:

   .. math:: F_p = F_{hold}(i_{pred}, \\hat\\tau_p, F_s)
             - \\frac{i_{cmd} - i_{pred}}{T_{shift}\\, k\\, \\max(|\\omega_p|,
             \\omega_{floor})} - I

   so the ratio approaches its command with the time constant ``T_shift`` whatever the
   speed. ``i_pred`` is the measured ratio advanced over one step under the previous
   forces (the new forces act one communication step late, and at high load in
   underdrive the ratio at fixed forces is unstable within tens of milliseconds). The
   integral ``I`` [N] learns the error of the hold-force estimate: it integrates only
   errors below ``integral_band`` (and decays beyond it), and is frozen while the force
   is at a limit in the error's direction, while the command sits on an end stop the
   ratio has reached, and at rest (the variator cannot shift without speed). With the
   command on an end stop the force is kept ``end_stop_margin`` below (underdrive) or
   above (overdrive) the hold force, so estimate errors cannot lift the ratio off the
   stop. ``F_p`` is kept above the force at which the primary itself would slip (the
   variator transmits through the weaker pulley).

2. **Clamping.** The secondary force is a safety factor (default 1.3) times the force
   at which the estimated belt torque on the primary is at the slip limit
   (:func:`cvt_fmu.variator.clamping_force_for_torque_N`), never below a minimum:

   .. math:: F_s = \\max(F_{s,min},\\ S_f\\, F_{slip}(\\hat\\tau_p, i)),
             \\qquad \\hat\\tau_p = |TR(\\hat{SR})\\, \\tau_e| + J_p |\\dot i_{cmd}| |\\omega_s|

   with the torque converter's torque ratio at the estimated speed ratio (1 with the
   lock-up closed or a start clutch; the turbine speed is taken as the lesser of the
   primary speed and ``ratio x w_secondary``, so a slipping belt cannot hide the
   multiplication), plus the inertia torque the commanded shift asks of the primary
   side, ``J_p |di_cmd/dt| |w_s|`` (primary pulley, plus crankshaft and converter once
   locked). That term is a feed-forward from the command: a measured speed derivative
   closes a loop through the clamping force and, in trials with the belt variator, made
   the shift oscillate.

The step is one numba-compiled kernel (:func:`controller_step`) over a flat buffer
packed at construction (the state, the constants, the variator's kernel constants and
its shipped thrust-ratio map, the min-BSFC line and the converter curve); it calls the
compiled forms of the variator helpers (:mod:`cvt_fmu.variator_kernels`) and solves the
belt geometry once per ratio.

Inputs: ``throttle`` [1], ``v`` [m/s], ``w_primary``, ``w_secondary``, ``w_engine``
[rad/s], ``tau_engine`` [N.m], ``ratio`` [1]; outputs ``F_p``, ``F_s`` [N],
``ratio_target`` [1] (the rate-limited command), ``w_primary_target`` [rad/s] (the
engine-speed target on the min-BSFC line, the primary speed wanted once the launch
device is locked) plus ``tau_primary_estimate`` [N.m].
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numba import njit

from . import geometry as _geo
from . import variator_kernels as _k
from .dynamic import DynamicModel, Port
from .engine import (
    ENGINE_1P8L_SI,
    EngineParams,
    _min_bsfc_table,
    full_load_power_W,
    min_bsfc_speed_rad_s,
)
from .errors import ParameterError, check_range
from .variator import (
    COMPACT_CAR_PUSH_BELT,
    VariatorParameters,
    _helper_arrays,
)

__all__ = [
    "ControllerParams",
    "CVTController",
    "COMPACT_CAR_CONTROLLER",
    "demanded_power_W",
    "target_engine_speed_rad_s",
    "converter_torque_ratio_estimate",
]


@dataclass(frozen=True)
class ControllerParams:
    """Tunable parameters of the CVT controller.

    Parameters
    ----------
    engine
        The engine's parameters (its efficient line, full-load curve, launch device).
    variator
        The variator's parameters (ratio limits, geometry, friction, thrust ratio).
    safety_factor
        Secondary clamping force over the force at the slip limit [1].
    F_s_min_N, F_s_max_N
        Secondary force limits (minimum line pressure, maximum pressure x area).
    F_p_min_N, F_p_max_N
        Primary force limits.
    shift_time_constant_s
        Closed-loop time constant of the ratio (via Ide's shift coefficient).
    shift_speed_floor_rad_s
        Primary speed below which the shift gain stops growing.
    integral_time_s
        Integral time of the ratio PI.
    integral_limit_N
        Clamp of the integral term.
    ratio_rate_max_per_s
        Largest rate of the ratio command [1/s].
    target_filter_s
        Time constant of the first-order filter on the engine-speed target: the pedal
        moves the target engine speed smoothly (drivability; without it the ratio and
        the driver's pedal feed each other).
    launch_speed_m_s
        Below this vehicle speed the ratio target is the underdrive stop.
    integral_band
        The integral only integrates ratio errors smaller than this (conditional
        integration: it is there for the hold-force estimate's steady error); beyond
        it, it decays with ``integral_time_s``.
    end_stop_margin
        With the command on an end stop, the primary force stays this fraction below
        (underdrive) or above (overdrive) the hold force, pressing the ratio on the stop.
    """

    engine: EngineParams = field(default_factory=lambda: ENGINE_1P8L_SI)
    variator: VariatorParameters = field(default_factory=lambda: COMPACT_CAR_PUSH_BELT)
    safety_factor: float = 1.3
    F_s_min_N: float = 3000.0
    F_s_max_N: float = 42000.0
    F_p_min_N: float = 1000.0
    F_p_max_N: float = 75000.0
    shift_time_constant_s: float = 0.15
    shift_speed_floor_rad_s: float = 50.0
    integral_time_s: float = 0.5
    integral_limit_N: float = 20000.0
    ratio_rate_max_per_s: float = 1.5
    target_filter_s: float = 1.0
    launch_speed_m_s: float = 1.0
    end_stop_margin: float = 0.1
    integral_band: float = 0.1

    def __post_init__(self) -> None:
        check_range("safety_factor", self.safety_factor, low=1.0, high=5.0)
        check_range("F_s_min_N", self.F_s_min_N, low=0.0, high=self.F_s_max_N, unit="N")
        check_range("F_s_max_N", self.F_s_max_N, low=0.0, high=1e6, low_inclusive=False,
                    unit="N")
        check_range("F_p_min_N", self.F_p_min_N, low=0.0, high=self.F_p_max_N, unit="N")
        check_range("F_p_max_N", self.F_p_max_N, low=0.0, high=1e6, low_inclusive=False,
                    unit="N")
        check_range("shift_time_constant_s", self.shift_time_constant_s, low=1e-3, high=10.0,
                    unit="s")
        check_range("shift_speed_floor_rad_s", self.shift_speed_floor_rad_s, low=1.0,
                    high=1000.0, unit="rad/s")
        check_range("integral_time_s", self.integral_time_s, low=1e-3, high=1e3, unit="s")
        check_range("integral_limit_N", self.integral_limit_N, low=0.0, high=1e6, unit="N")
        check_range("ratio_rate_max_per_s", self.ratio_rate_max_per_s, low=1e-3, high=100.0)
        check_range("target_filter_s", self.target_filter_s, low=0.0, high=10.0, unit="s")
        check_range("integral_band", self.integral_band, low=0.0, high=10.0)
        check_range("end_stop_margin", self.end_stop_margin, low=0.0, high=0.9)
        check_range("launch_speed_m_s", self.launch_speed_m_s, low=0.0, high=20.0, unit="m/s")


COMPACT_CAR_CONTROLLER = ControllerParams()
"""1.8 L engine (:data:`cvt_fmu.engine.ENGINE_1P8L_SI`) with the compact push-belt
variator (:data:`cvt_fmu.variator.COMPACT_CAR_PUSH_BELT`): force limits from 6 MPa on
the variator's piston areas (70 cm2 secondary, 125 cm2 primary), a 3 kN minimum
secondary clamping (line pressure ~0.4 MPa), safety factor 1.3 (production CVTs use
1.2-1.5)."""


@lru_cache(maxsize=16)
def _max_power_W(engine: EngineParams) -> float:
    speeds = np.linspace(engine.idle_speed_rad_s, engine.max_speed_rad_s, 600)
    return float(np.max(full_load_power_W(speeds, engine)))


def demanded_power_W(throttle: float, engine: EngineParams) -> float:
    """Engine power the pedal asks for: ``throttle x P_max`` [W]."""
    return throttle * _max_power_W(engine)


def target_engine_speed_rad_s(throttle: float, engine: EngineParams) -> float:
    """Engine speed on the minimum-BSFC line for the demanded power [rad/s]."""
    return min_bsfc_speed_rad_s(demanded_power_W(throttle, engine), engine)


def converter_torque_ratio_estimate(w_turbine_rad_s: float, w_engine_rad_s: float,
                                    engine: EngineParams) -> float:
    """Torque multiplication of the launch device at the measured speeds [1].

    The torque converter's ``torque_ratio`` curve at the speed ratio
    ``w_turbine / w_engine``; 1 for a start clutch or no launch device.
    """
    if engine.launch_device != "torque_converter":
        return 1.0
    conv = engine.converter
    return float(_torque_ratio_at(float(w_turbine_rad_s), float(w_engine_rad_s),
                                  np.asarray(conv.speed_ratio, dtype=np.float64),
                                  np.asarray(conv.torque_ratio, dtype=np.float64)))


# -- the step as numba-compiled scalar code ---------------------------------------------
# One flat buffer per controller (one array crosses the Python-numba boundary per step):
# state (8) | constants (N_K) | the variator's kernel constants | map axes (9) | use-map
# flag | thrust-ratio table | capacity table | min-BSFC line powers, speeds | converter
# speed ratios, torque ratios (empty without a converter).
S_INTEGRAL, S_RATIO_CMD, S_W_TARGET, S_F_P, S_F_S, S_RATIO_TARGET, S_W_TARGET_OUT, S_TAU = \
    range(8)
"""State layout, as :meth:`CVTController.get_state`: integral [N], ratio command,
filtered engine-speed target, then the five outputs in OUTPUTS order."""
N_STATE = 8
(K_I_MIN, K_I_MAX, K_P_MAX, K_J_ENGINE_SIDE, K_J_PRIMARY, K_LAUNCH_SPEED, K_RATE_MAX,
 K_FILTER, K_SAFETY, K_FS_MIN, K_FS_MAX, K_FP_MIN, K_FP_MAX, K_T_SHIFT, K_W_FLOOR,
 K_T_INTEGRAL, K_INTEGRAL_LIMIT, K_BAND, K_MARGIN, K_N_LINE, K_N_CONV, K_N_I, K_N_L,
 K_N_F) = range(24)
N_K = 24
B_K = N_STATE
B_C = B_K + N_K
B_AXES = B_C + _k.N_CONSTS
B_USE_MAP = B_AXES + 9
B_TABLES = B_USE_MAP + 1


@njit(cache=True)
def _torque_ratio_at(w_turbine, w_engine, speed_ratio, torque_ratio):
    """The converter's torque ratio at the speed ratio ``w_turbine / w_engine`` (0 with
    the engine below 1 rad/s), the curve clamped to [0, 1]."""
    sr = w_turbine / w_engine if w_engine > 1.0 else 0.0
    return np.interp(min(max(sr, 0.0), 1.0), speed_ratio, torque_ratio)


@njit(cache=True)
def _views(buf):
    """The buffer's parts: ``(state, k, c, use_map, axes, kap, cap, line powers, line
    speeds, converter speed ratios, converter torque ratios)``."""
    k = buf[B_K:B_C]
    ni, nl, nf = int(k[K_N_I]), int(k[K_N_L]), int(k[K_N_F])
    n_line, n_conv = int(k[K_N_LINE]), int(k[K_N_CONV])
    o_cap = B_TABLES + ni * nl * nf
    o_line = o_cap + ni * nf
    o_conv = o_line + 2 * n_line
    return (buf[:N_STATE], k, buf[B_C:B_AXES], buf[B_USE_MAP] != 0.0, buf[B_AXES:B_USE_MAP],
            buf[B_TABLES:o_cap].reshape((ni, nl, nf)), buf[o_cap:o_line].reshape((ni, nf)),
            buf[o_line:o_line + n_line], buf[o_line + n_line:o_conv],
            buf[o_conv:o_conv + n_conv], buf[o_conv + n_conv:o_conv + 2 * n_conv])


@njit(cache=True)
def _ratio_target(k, w_target, v, w_s):
    """Ratio target for an engine-speed target, within the limits (before the rate limit)."""
    if v < k[K_LAUNCH_SPEED] or w_s <= 0.0:
        return k[K_I_MAX]
    return min(max(w_target / w_s, k[K_I_MIN]), k[K_I_MAX])


@njit(cache=True)
def _torque_estimates(k, sr, tr, w_p, w_e, w_s, tau_e, ratio, ratio_rate):
    """``(shaft torque, belt torque bound)`` on the primary [N.m] (see
    :meth:`CVTController.primary_torque_estimates_Nm`)."""
    w_turbine_low = min(abs(w_p), ratio * abs(w_s))
    if sr.size == 0:  # start clutch or none: no torque multiplication
        tau_shaft, tau_bound = tau_e, abs(tau_e)
    else:
        tau_shaft = tau_e * _torque_ratio_at(abs(w_p), w_e, sr, tr)
        tau_bound = abs(tau_e) * _torque_ratio_at(w_turbine_low, w_e, sr, tr)
    locked = w_e > 1.0 and w_turbine_low >= 0.98 * w_e
    j_side = k[K_J_PRIMARY] + (k[K_J_ENGINE_SIDE] if locked else 0.0)
    return tau_shaft, tau_bound + j_side * abs(ratio_rate * w_s)


@njit(cache=True)
def _secondary_force(k, c, use_map, axes, kap, cap, tau, ratio, r_p):
    """Safety factor x slip-limit force for the torque, within the force limits [N]
    (``r_p`` the primary radius at ``ratio``)."""
    f_slip = _k.clamping_force_for_torque(abs(tau), ratio, r_p, c, use_map, axes, kap, cap)
    return min(max(k[K_FS_MIN], k[K_SAFETY] * f_slip), k[K_FS_MAX])


@njit(cache=True)
def _primary_slip_force(c, tau, r_p):
    """Primary clamping at which the primary pulley itself, on radius ``r_p``, is at the
    slip limit [N]."""
    return abs(tau) / _k.torque_capacity(1.0, r_p, c[_k.C_MU_CAP], c[_k.C_BETA])


@njit(cache=True)
def _predicted_ratio(st, k, c, use_map, axes, kap, cap, ratio, r_p, tau_shaft, w_p_abs,
                     dt):
    """The ratio at the start of the step the new forces act in (see
    :meth:`CVTController.advance`): Ide's law under the previous forces, flow-limited."""
    f_p_prev, f_s_prev = st[S_F_P], st[S_F_S]
    hold = _k.primary_force_to_hold(ratio, r_p, tau_shaft, f_s_prev, c, use_map, axes, kap,
                                    cap)
    shift = -c[_k.C_K_SHIFT] * w_p_abs * dt * (f_p_prev - hold)
    flow = _k.shift_flow_available(c, w_p_abs, f_p_prev, f_s_prev)
    up, down = _k.shift_rate_limits(ratio, r_p, flow, c)
    shift = min(max(shift, -up * dt), down * dt)
    return min(max(ratio + shift, k[K_I_MIN]), k[K_I_MAX])


@njit(cache=True)
def _wind_up(k, cmd, f_p_raw, f_p, error, ratio):
    """True where integrating the error would only wind the integral up."""
    # error > 0 asks for less primary force: frozen at the lower force limit,
    # or when the command is the underdrive stop and the ratio is already there.
    if error > 0.0:
        return f_p_raw < f_p or (cmd >= k[K_I_MAX] and ratio >= k[K_I_MAX] - 1e-3)
    if error < 0.0:
        return f_p_raw > f_p or (cmd <= k[K_I_MIN] and ratio <= k[K_I_MIN] + 1e-3)
    return False


@njit("UniTuple(float64, 5)(float64[::1], float64, float64, float64, float64, float64, "
      "float64, float64, float64)", cache=True)
def controller_step(buf, throttle, v, w_p, w_s, w_e, tau_e, ratio_meas, dt):
    """One :meth:`CVTController.advance` (``dt > 0``) on a packed buffer: updates the state
    (outputs included) and returns the outputs. Compiled for its one signature."""
    st, k, c, use_map, axes, kap, cap, line_p, line_w, sr, tr = _views(buf)
    i_min, i_max = k[K_I_MIN], k[K_I_MAX]
    # the engine-speed target on the min-BSFC line, through the first-order filter
    w_line = np.interp(throttle * k[K_P_MAX], line_p, line_w)
    st[S_W_TARGET] += dt / (k[K_FILTER] + dt) * (w_line - st[S_W_TARGET])
    w_target = st[S_W_TARGET]
    target = _ratio_target(k, w_target, v, w_s)
    cmd_prev = st[S_RATIO_CMD]
    step = k[K_RATE_MAX] * dt
    cmd = cmd_prev + min(step, max(-step, target - cmd_prev))
    st[S_RATIO_CMD] = cmd
    ratio = min(max(ratio_meas, i_min), i_max)
    tau_shaft, tau_est = _torque_estimates(k, sr, tr, w_p, w_e, w_s, tau_e, ratio,
                                           (cmd - cmd_prev) / dt)
    length, centre = c[_k.C_LENGTH], c[_k.C_CENTRE]
    r_p = _geo.primary_radius_m(ratio, length, centre)  # one radius per ratio and step
    f_s = _secondary_force(k, c, use_map, axes, kap, cap, tau_est, ratio, r_p)
    # primary force: the hold force at the predicted ratio minus the PI correction
    ratio = _predicted_ratio(st, k, c, use_map, axes, kap, cap, ratio, r_p, tau_shaft,
                             abs(w_p), dt)
    r_p = _geo.primary_radius_m(ratio, length, centre)
    f_hold = _k.primary_force_to_hold(ratio, r_p, tau_shaft, f_s, c, use_map, axes, kap, cap)
    error = cmd - ratio
    gain = 1.0 / (k[K_T_SHIFT] * c[_k.C_K_SHIFT] * max(abs(w_p), k[K_W_FLOOR]))
    f_p_raw = f_hold - gain * error - st[S_INTEGRAL]
    # on an end stop, press the ratio against it with a margin over the hold force
    if cmd >= i_max:
        f_p_raw = min(f_p_raw, (1.0 - k[K_MARGIN]) * f_hold)
    elif cmd <= i_min:
        f_p_raw = max(f_p_raw, (1.0 + k[K_MARGIN]) * f_hold)
    # the primary must not be the pulley that slips (best torque estimate, no margin:
    # the conservative bound here would lift the ratio off the underdrive stop)
    f_p_low = min(max(k[K_FP_MIN], _primary_slip_force(c, tau_shaft, r_p)), k[K_FP_MAX])
    f_p = min(max(f_p_raw, f_p_low), k[K_FP_MAX])
    at_rest = v < k[K_LAUNCH_SPEED]
    near = abs(error) < k[K_BAND]  # integrate small, steady errors only
    if near and not at_rest and not _wind_up(k, cmd, f_p_raw, f_p, error, ratio):
        lim = k[K_INTEGRAL_LIMIT]
        st[S_INTEGRAL] = min(lim, max(-lim, st[S_INTEGRAL]
                                      + gain * error * dt / k[K_T_INTEGRAL]))
    elif not near:  # a stale integral must not hold the ratio through a large shift
        st[S_INTEGRAL] -= st[S_INTEGRAL] * dt / (k[K_T_INTEGRAL] + dt)
    st[S_F_P], st[S_F_S], st[S_RATIO_TARGET] = f_p, f_s, cmd
    st[S_W_TARGET_OUT], st[S_TAU] = w_target, tau_est
    return f_p, f_s, cmd, w_target, tau_est


def pack_controller(params: ControllerParams) -> np.ndarray:
    """The controller's buffer (state zero) for :func:`controller_step`."""
    p, var, eng = params, params.variator, params.engine
    c, use_map, axes, kap, cap = _helper_arrays(var)
    line_p, line_w = _min_bsfc_table(eng)
    has_conv = eng.launch_device == "torque_converter"
    conv = (np.asarray(eng.converter.speed_ratio, dtype=np.float64),
            np.asarray(eng.converter.torque_ratio, dtype=np.float64)) if has_conv else ((), ())
    k = np.zeros(N_K)
    k[K_I_MIN], k[K_I_MAX] = var.ratio_geom_min, var.ratio_geom_max
    k[K_P_MAX] = _max_power_W(eng)
    k[K_J_ENGINE_SIDE] = eng.crank_inertia_kgm2 + (
        eng.converter.pump_inertia_kgm2 + eng.converter.turbine_inertia_kgm2
        if has_conv else 0.0)
    k[K_J_PRIMARY] = var.J_primary_kgm2
    k[K_LAUNCH_SPEED], k[K_RATE_MAX] = p.launch_speed_m_s, p.ratio_rate_max_per_s
    k[K_FILTER], k[K_SAFETY] = p.target_filter_s, p.safety_factor
    k[K_FS_MIN], k[K_FS_MAX], k[K_FP_MIN], k[K_FP_MAX] = (p.F_s_min_N, p.F_s_max_N,
                                                          p.F_p_min_N, p.F_p_max_N)
    k[K_T_SHIFT], k[K_W_FLOOR] = p.shift_time_constant_s, p.shift_speed_floor_rad_s
    k[K_T_INTEGRAL], k[K_INTEGRAL_LIMIT] = p.integral_time_s, p.integral_limit_N
    k[K_BAND], k[K_MARGIN] = p.integral_band, p.end_stop_margin
    k[K_N_LINE], k[K_N_CONV] = len(line_p), len(conv[0])
    k[K_N_I], k[K_N_L], k[K_N_F] = kap.shape
    return np.concatenate([
        np.zeros(N_STATE), k, c, axes, [1.0 if use_map else 0.0], np.ravel(kap),
        np.ravel(cap), line_p, line_w, conv[0], conv[1],
    ]).astype(np.float64)


_OUTPUT_NAMES = ("F_p", "F_s", "ratio_target", "w_primary_target", "tau_primary_estimate")


class CVTController(DynamicModel):
    """Ratio and clamping control of a belt or chain CVT (see the module docstring).

    State: the ratio integral [N], the rate-limited ratio command, the filtered engine
    speed target, and the outputs.
    """

    INPUTS = (
        Port("throttle", "1", "accelerator pedal 0..1", 0.0, 0.0, 1.0),
        Port("v", "m/s", "vehicle speed", 0.0, -50.0, 100.0),
        Port("w_primary", "rad/s", "primary pulley speed", 0.0, -200.0, 1500.0),
        Port("w_secondary", "rad/s", "secondary pulley speed", 0.0, -1000.0, 2000.0),
        Port("w_engine", "rad/s", "crankshaft speed", 0.0, -100.0, 1500.0),
        Port("tau_engine", "N.m", "engine brake torque", 0.0, -1000.0, 2000.0),
        Port("ratio", "1", "measured variator ratio r_s / r_p, from the sheave position "
             "(clipped to the variator limits inside)", 2.0, -100.0, 100.0),
    )
    OUTPUTS = (
        Port("F_p", "N", "primary pulley clamping force command"),
        Port("F_s", "N", "secondary pulley clamping force command"),
        Port("ratio_target", "1", "ratio command (min-BSFC target, rate-limited)"),
        Port("w_primary_target", "rad/s", "engine (primary) speed target, min-BSFC line"),
        Port("tau_primary_estimate", "N.m", "estimated belt torque on the primary pulley"),
    )

    def __init__(self, params: ControllerParams = COMPACT_CAR_CONTROLLER) -> None:
        self.params = params
        # every constant of the step, packed once (parameters are frozen)
        self._buffer = pack_controller(params)
        self._parts = _views(self._buffer)
        self.reset()

    def reset(self) -> None:
        p = self.params
        c, use_map, axes, kap, cap = self._parts[2:7]
        ratio_max = p.variator.ratio_geom_max
        f_s = p.F_s_min_N
        r_p = _geo.primary_radius_m(ratio_max, c[_k.C_LENGTH], c[_k.C_CENTRE])
        f_p = _k.primary_force_to_hold(ratio_max, r_p, 0.0, f_s, c, use_map, axes, kap, cap)
        w_target = p.engine.min_line_speed_rad_s
        self._buffer[:N_STATE] = (0.0, ratio_max, w_target,
                                  min(max(f_p, p.F_p_min_N), p.F_p_max_N), f_s, ratio_max,
                                  w_target, 0.0)

    def get_state(self) -> np.ndarray:
        return self._buffer[:N_STATE].copy()

    def set_state(self, state: np.ndarray) -> None:
        s = np.asarray(state, dtype=np.float64)
        if s.shape != (N_STATE,):
            raise ParameterError(f"controller state has shape {s.shape}, expected (8,)")
        self._buffer[:N_STATE] = s

    def outputs(self) -> dict[str, float]:
        return dict(zip(_OUTPUT_NAMES, self._buffer[S_F_P:N_STATE].tolist()))  # noqa: B905

    # -- the pieces (the step's kernels, callable one by one) ---------------------------
    def ratio_target(self, w_target_rad_s: float, v_m_s: float,
                     w_secondary_rad_s: float) -> float:
        """Ratio target for an engine speed target, within the limits (before the rate
        limit)."""
        return float(_ratio_target(self._parts[1], float(w_target_rad_s), float(v_m_s),
                                   float(w_secondary_rad_s)))

    def secondary_force_N(self, tau_primary_Nm: float, ratio: float) -> float:
        """Safety factor x slip-limit force for the torque, within the force limits."""
        c = self._parts[2]
        r_p = _geo.primary_radius_m(float(ratio), c[_k.C_LENGTH], c[_k.C_CENTRE])
        return float(_secondary_force(*self._parts[1:7], float(tau_primary_Nm), float(ratio),
                                      r_p))

    def primary_slip_force_N(self, tau_primary_Nm: float, ratio: float) -> float:
        """Primary clamping at which the primary pulley itself is at the slip limit [N]."""
        c = self._parts[2]
        r_p = _geo.primary_radius_m(float(ratio), c[_k.C_LENGTH], c[_k.C_CENTRE])
        return float(_primary_slip_force(c, float(tau_primary_Nm), r_p))

    def primary_torque_estimates_Nm(self, u: Mapping[str, float], ratio: float,
                                    ratio_rate_per_s: float) -> tuple[float, float]:
        """``(shaft torque, belt torque bound)`` on the primary [N.m].

        The shaft torque is the engine torque times the converter's torque ratio at the
        measured speed ratio ``w_primary / w_engine``: the best estimate of the variator's
        ``tau_in``, used for the hold force. The belt torque bound, used for clamping,
        is conservative: the converter's ratio at the lesser of that speed ratio and
        ``ratio x w_secondary / w_engine`` (a slipping belt cannot hide the
        multiplication), plus the inertia torque the commanded shift asks of the primary
        side, ``J |di/dt| |w_s|`` (the pulley, plus crankshaft and converter once the
        lock-up is closed: the engine's ``J_coupled``). That term is a feed-forward from
        the command, not a measured derivative, which would close a loop through the
        clamping.
        """
        sr, tr = self._parts[9:11]
        shaft, bound = _torque_estimates(
            self._parts[1], sr, tr, float(u["w_primary"]), float(u["w_engine"]),
            float(u["w_secondary"]), float(u["tau_engine"]), float(ratio),
            float(ratio_rate_per_s))
        return float(shaft), float(bound)

    # -- the step -------------------------------------------------------------------
    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        """Compute the force commands from the step's inputs; integrate the ratio error.

        One call of :func:`controller_step`. The ratio the hold force is evaluated at is
        the measured one advanced over one step under the previous forces: the forces
        commanded now act one communication step late; meanwhile the variator shifts
        under the previous forces (Ide's law), no faster than its oil flow allows
        (:func:`cvt_fmu.variator.shift_rate_limits_per_s`). At high load in underdrive
        the hold force grows with the ratio, so the ratio at fixed forces is unstable
        with a time constant of a few tens of milliseconds. In US06 trials at 10 ms steps
        the ratio ran away within 15 s without this prediction; without the flow limit in
        it, at 20 ms the ratio hunted between the stops (in-process US06: 60 % of the
        time beyond 2 km/h, 2 % with it).
        """
        if not dt_s > 0.0:
            if dt_s == 0.0:
                return self.outputs()
            raise ParameterError(f"dt_s = {dt_s!r} s is outside the accepted range [0, inf) s")
        f_p, f_s, ratio_target, w_target, tau_est = _controller_step(
            self._buffer, u["throttle"], u["v"], u["w_primary"], u["w_secondary"],
            u["w_engine"], u["tau_engine"], u["ratio"], dt_s)
        return {"F_p": f_p, "F_s": f_s, "ratio_target": ratio_target,
                "w_primary_target": w_target, "tau_primary_estimate": tau_est}


_controller_step = controller_step
