"""A stepped 6-speed automatic with its own torque converter: the baseline for the CVT.

Ports as the variator's (``F_p``, ``F_s`` accepted and ignored) plus ``throttle`` for the
shift map and ``gear`` among the outputs, so the same powertrain layout runs either
transmission. The car with it runs the engine with ``launch_device = "none"``: the
engine torque arrives at the converter pump, and the pump side (crankshaft via
``J_in_extra`` plus the pump's own inertia) is integrated here.

Per step (equations S1-S6 in docs/engine.md):

1. the shift map picks the gear from the vehicle speed (from ``w_out``, the assumed
   final drive and wheel radius) and the throttle: upshift lines interpolated between
   a light-throttle and a full-throttle line, downshift lines a fixed fraction below
   (hysteresis); one shift at a time, each taking ``shift_time_s`` with the lock-up
   released, during which the ratio moves linearly from the old gear's to the new
   one's (the inertia phase; the torque phase is not modelled);
2. the converter with lock-up (:class:`cvt_fmu.launch.LaunchDevice`) is stepped with
   the turbine speed ``ratio w_out`` held and the pump-side drive torque
   ``tau_in - tau_oil_pump`` held over the step; while locked, the pump-side inertia
   follows the turbine and its kinetic-energy change is taken from the torque path;
3. the gear set passes the turbine torque with the gear's efficiency (divided by it
   when the power flows backwards), ``tau_out = ratio eta tau_t``.

All powers are step means of torques acting on the step's mean speeds, so
``P_in = P_out + P_loss + dE_kin/dt`` closes to round-off.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .dynamic import DynamicModel, Port
from .errors import ParameterError, check_range
from .launch import (
    LOCKED,
    OPEN,
    TORQUE_CONVERTER_U760E_CLASS,
    WET_START_CLUTCH_1P8L,
    LaunchDevice,
    TorqueConverterParams,
)

__all__ = [
    "SteppedParams",
    "U760E_6AT",
    "SteppedAT",
    "upshift_speed_m_s",
    "downshift_speed_m_s",
    "select_gear",
]

_KMH = 1.0 / 3.6


@dataclass(frozen=True)
class SteppedParams:
    """Parameters of the stepped automatic (SI units).

    Parameters
    ----------
    gear_ratios
        Gearbox ratios (input speed / output speed), first gear first; final drive
        not included.
    gear_efficiencies
        Mechanical efficiency of the gear set in each gear (meshes, bearings, drag of
        the open clutches).
    converter
        The torque converter with lock-up (its lock-up speed schedule applies to the
        turbine speed).
    lockup_min_gear
        Lowest gear in which the lock-up may engage.
    shift_time_s
        Duration of a shift: the lock-up is held open and no other shift starts.
    clutch_capacity_Nm
        Input-referred torque capacity of the engaged shift elements.
    oil_pump_torque_Nm
        Constant part of the oil-pump drag on the pump (input) shaft.
    oil_pump_drag_Nm_s_rad
        Speed-proportional part of the oil-pump drag.
    final_drive_ratio
        Final drive assumed by the shift map to turn ``w_out`` into vehicle speed
        (the Vehicle must use the same).
    wheel_radius_m
        Wheel rolling radius assumed by the shift map.
    upshift_light_m_s
        Upshift vehicle speeds 1-2 ... 5-6 at light throttle.
    upshift_full_m_s
        Upshift vehicle speeds at full throttle.
    light_throttle
        Throttle of the light-throttle line (below it the light line applies).
    full_throttle
        Throttle of the full-throttle line (above it the full line applies).
    downshift_fraction
        Downshift n -> n-1 below this fraction of the n-1 -> n upshift speed.
    """

    gear_ratios: tuple[float, ...] = (3.300, 1.900, 1.420, 1.000, 0.713, 0.608)
    gear_efficiencies: tuple[float, ...] = (0.955, 0.962, 0.967, 0.985, 0.975, 0.972)
    converter: TorqueConverterParams = field(
        default_factory=lambda: TORQUE_CONVERTER_U760E_CLASS
    )
    lockup_min_gear: int = 3
    shift_time_s: float = 0.5
    clutch_capacity_Nm: float = 450.0
    oil_pump_torque_Nm: float = 1.0
    oil_pump_drag_Nm_s_rad: float = 0.004
    final_drive_ratio: float = 4.356
    wheel_radius_m: float = 0.330
    upshift_light_m_s: tuple[float, ...] = tuple(
        v * _KMH for v in (15.0, 25.0, 32.0, 52.0, 65.0)
    )
    upshift_full_m_s: tuple[float, ...] = tuple(
        v * _KMH for v in (50.0, 90.0, 125.0, 180.0, 230.0)
    )
    light_throttle: float = 0.06
    full_throttle: float = 0.90
    downshift_fraction: float = 0.65

    def __post_init__(self) -> None:
        n = len(self.gear_ratios)
        if n < 2 or len(self.gear_efficiencies) != n:
            raise ParameterError(
                f"gear_ratios ({n}) and gear_efficiencies ({len(self.gear_efficiencies)}) "
                "need the same length, at least 2"
            )
        if any(b >= a for a, b in zip(self.gear_ratios, self.gear_ratios[1:], strict=False)):
            raise ParameterError(f"gear_ratios must decrease strictly, got {self.gear_ratios}")
        for r in self.gear_ratios:
            check_range("gear_ratios", r, low=0.1, high=10.0)
        for eta in self.gear_efficiencies:
            check_range("gear_efficiencies", eta, low=0.5, high=1.0)
        for name in ("upshift_light_m_s", "upshift_full_m_s"):
            line = getattr(self, name)
            if len(line) != n - 1 or any(b <= a for a, b in zip(line, line[1:], strict=False)):
                raise ParameterError(
                    f"{name} needs {n - 1} strictly increasing speeds, got {line}"
                )
        if any(f < lo for lo, f in zip(self.upshift_light_m_s, self.upshift_full_m_s,
                                       strict=True)):
            raise ParameterError("upshift_full_m_s must not lie below upshift_light_m_s")
        check_range("lockup_min_gear", self.lockup_min_gear, low=1, high=n)
        check_range("shift_time_s", self.shift_time_s, low=0.0, high=5.0, unit="s")
        check_range("clutch_capacity_Nm", self.clutch_capacity_Nm, low=0.0, high=1e4,
                    low_inclusive=False, unit="N.m")
        check_range("oil_pump_torque_Nm", self.oil_pump_torque_Nm, low=0.0, high=100.0)
        check_range("oil_pump_drag_Nm_s_rad", self.oil_pump_drag_Nm_s_rad, low=0.0, high=1.0)
        check_range("final_drive_ratio", self.final_drive_ratio, low=0.5, high=20.0)
        check_range("wheel_radius_m", self.wheel_radius_m, low=0.1, high=1.5, unit="m")
        check_range("light_throttle", self.light_throttle, low=0.0, high=1.0)
        check_range("full_throttle", self.full_throttle, low=self.light_throttle, high=1.0,
                    low_inclusive=False)
        check_range("downshift_fraction", self.downshift_fraction, low=0.1, high=1.0,
                    high_inclusive=False)


U760E_6AT = SteppedParams()
"""Aisin / Toyota U760E 6-speed automatic transaxle (2007-2017 Camry, RAV4 class).

Gear ratios 3.300 / 1.900 / 1.420 / 1.000 / 0.713 / 0.608 and differential ratio 4.356
(counter gear included) from the Toyota repair manual (U760E automatic transaxle
specifications). Shift lines from the U760E service data, D position, normal mode:
full throttle 1-2 45-55, 2-3 85-95, 3-4 120-130, 4-5 175-185 km/h; 6 % throttle 1-2
10-20, 2-3 20-30, 3-4 25-40, 4-5 45-60, 5-6 60-70 km/h (mid-band values used; the
5-6 full-throttle line, above top speed, is set to 230 km/h). Wheel radius 0.33 m
(205/65R16 class). Gear efficiencies, lock-up from 3rd gear, a 0.5 s shift, the
clutch capacity and the oil-pump drag are class-typical choices, not Toyota data.
"""


def _line(throttle: float, shift: int, p: SteppedParams) -> float:
    """Upshift speed [m/s] for ``shift`` (0: 1-2, ...) at ``throttle`` (S1)."""
    s = (throttle - p.light_throttle) / (p.full_throttle - p.light_throttle)
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    lo, hi = p.upshift_light_m_s[shift], p.upshift_full_m_s[shift]
    return lo + (hi - lo) * s


def upshift_speed_m_s(gear: int, throttle: float, p: SteppedParams = U760E_6AT) -> float:
    """Vehicle speed [m/s] above which ``gear`` shifts up to ``gear + 1`` (S1)."""
    return _line(throttle, gear - 1, p)


def downshift_speed_m_s(gear: int, throttle: float, p: SteppedParams = U760E_6AT) -> float:
    """Vehicle speed [m/s] below which ``gear`` shifts down to ``gear - 1`` (S2)."""
    return p.downshift_fraction * _line(throttle, gear - 2, p)


def select_gear(gear: int, v_m_s: float, throttle: float, p: SteppedParams = U760E_6AT) -> int:
    """The gear after one shift decision from ``gear`` (at most one gear up or down)."""
    if gear < len(p.gear_ratios) and v_m_s > upshift_speed_m_s(gear, throttle, p):
        return gear + 1
    if gear > 1 and v_m_s < downshift_speed_m_s(gear, throttle, p):
        return gear - 1
    return gear


_OUTPUTS = (
    Port("w_in", "rad/s", "input (converter pump = engine) speed, end of step"),
    Port("tau_out", "N.m", "torque delivered by the output shaft (mean over the step)"),
    Port("ratio", "1", "speed ratio w_in / w_out (ratio_geom when w_out is near 0)"),
    Port("ratio_geom", "1", "gear ratio of the engaged gear", 3.3),
    Port("slip", "1", "converter slip 1 - w_turbine / w_pump (0 when locked)"),
    Port("torque_capacity", "N.m", "input torque capacity of the engaged shift elements"),
    Port("P_loss", "W", "power lost: converter + lock-up slip + gears + oil pump"),
    Port("efficiency", "1", "P_out / P_in, 0 unless P_in > 1 uW and P_out > 0"),
    Port("P_slip", "W", "power lost in the converter and the slipping lock-up clutch"),
    Port("P_mech_loss", "W", "power lost in the gear set"),
    Port("P_pump", "W", "oil-pump power"),
    Port("P_in", "W", "power in at the input over the step, tau_in x mean input speed"),
    Port("P_out", "W", "power out at the output shaft over the step"),
    Port("E_kin", "J", "kinetic energy of the pump side (with J_in_extra), end of step"),
    Port("gear", "1", "engaged gear 1..6", 1.0, discrete=True),
    Port("lockup", "1", "1 while the converter lock-up clutch is locked, else 0",
         discrete=True),
    Port("shifting", "1", "1 during a shift, else 0", discrete=True),
)
_OUTPUT_NAMES = tuple(p.name for p in _OUTPUTS)


class SteppedAT(DynamicModel):
    """The 6-speed automatic with torque converter and lock-up, as a stepping model.

    State: pump speed, converter lock-up mode and capacity, gear, remaining shift
    time, the last outputs. See the module docstring for the step.

    Parameters
    ----------
    params
        :class:`SteppedParams`, e.g. :data:`U760E_6AT`.
    w_in_start_rad_s
        Initial pump (engine) speed.
    """

    INPUTS = (
        Port("tau_in", "N.m", "torque delivered to the input (converter pump) shaft",
             0.0, -5000.0, 5000.0),
        Port("w_out", "rad/s", "output shaft speed imposed by the driveline",
             0.0, -500.0, 2000.0),
        Port("F_p", "N", "ignored (variator port, kept for a common layout)", 0.0),
        Port("F_s", "N", "ignored (variator port, kept for a common layout)", 0.0),
        Port("J_in_extra", "kg.m2", "inertia rigidly coupled to the input upstream (engine)",
             0.0, 0.0, 100.0),
        Port("throttle", "1", "accelerator pedal 0..1, for the shift map", 0.0, 0.0, 1.0),
    )
    OUTPUTS = _OUTPUTS

    def __init__(self, params: SteppedParams = U760E_6AT, *,
                 w_in_start_rad_s: float = 730 * math.pi / 30) -> None:
        self.params = params
        self.w_in_start_rad_s = check_range("w_in_start_rad_s", w_in_start_rad_s, low=0.0,
                                            high=1500.0, unit="rad/s")
        self._device = LaunchDevice("torque_converter", converter=params.converter,
                                    clutch=WET_START_CLUTCH_1P8L)
        self.reset()

    # -- state -------------------------------------------------------------------
    def reset(self) -> None:
        self._device.reset(self.w_in_start_rad_s)
        self._gear = 1
        self._shift_left = 0.0
        self._ratio_from = self.params.gear_ratios[0]
        self._out = {p.name: p.start for p in _OUTPUTS}
        self._out["w_in"] = self.w_in_start_rad_s
        self._out["ratio"] = self.params.gear_ratios[0]
        self._out["ratio_geom"] = self.params.gear_ratios[0]
        self._out["torque_capacity"] = self.params.clutch_capacity_Nm

    def get_state(self) -> np.ndarray:
        return np.array((*self._device.get_state(), float(self._gear), self._shift_left,
                         self._ratio_from, *(self._out[k] for k in _OUTPUT_NAMES)),
                        dtype=np.float64)

    def set_state(self, state: np.ndarray) -> None:
        s = np.asarray(state, dtype=np.float64)
        n = 6 + len(_OUTPUT_NAMES)
        if s.shape != (n,):
            raise ParameterError(f"stepped AT state has shape {s.shape}, expected ({n},)")
        self._device.set_state(s[0], s[1], s[2])
        self._gear, self._shift_left, self._ratio_from = int(s[3]), float(s[4]), float(s[5])
        self._out = {k: float(v) for k, v in zip(_OUTPUT_NAMES, s[6:], strict=True)}

    def outputs(self) -> dict[str, float]:
        return dict(self._out)

    @property
    def gear(self) -> int:
        return self._gear

    # -- stepping ----------------------------------------------------------------
    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        """Step by ``dt_s`` with the inputs held (inputs unchecked: call
        :meth:`check_inputs` first where they come from outside)."""
        if not dt_s > 0.0:
            return self.outputs()
        p = self.params
        w_out = max(float(u["w_out"]), 0.0)  # no reverse: rolling back is held at 0
        tau_in = float(u["tau_in"])
        inertia = float(u["J_in_extra"]) + p.converter.pump_inertia_kgm2
        self._shift(w_out, float(u["throttle"]), dt_s)
        ratio = self._ratio()
        w_t = ratio * w_out
        dev = self._device
        w_prev = dev.w_pump
        lock = (self._shift_left <= 0.0 and self._gear >= p.lockup_min_gear
                and dev.lock_wanted(w_t, w_prev))
        if dev.mode == LOCKED and not lock:
            dev.set_state(w_prev, OPEN, 0.0)  # released: the pump keeps its own speed
        tau_oil = p.oil_pump_torque_Nm + p.oil_pump_drag_Nm_s_rad * w_prev
        tau_inertia = 0.0
        if dev.mode == LOCKED and w_t > 0.0:
            # Locked: the pump side jumps to the turbine speed; the torque path pays
            # its kinetic-energy change, at the turbine speed the locked step runs at.
            tau_inertia = 0.5 * inertia * (w_t * w_t - w_prev * w_prev) / (w_t * dt_s)
        tau_drive = tau_in - tau_oil - tau_inertia
        step = dev.advance(dt_s, w_t, inertia, lambda w, h: tau_drive, lock_request=lock)
        return self._finish(step, tau_in, tau_oil, tau_inertia, w_out, w_t, ratio, inertia,
                            dt_s)

    def _shift(self, w_out: float, throttle: float, dt_s: float) -> None:
        p = self.params
        if self._shift_left > 0.0:
            self._shift_left = max(0.0, self._shift_left - dt_s)
            return
        v = w_out * p.wheel_radius_m / p.final_drive_ratio
        new = select_gear(self._gear, v, throttle, p)
        if new != self._gear:
            self._ratio_from = p.gear_ratios[self._gear - 1]
            self._gear = new
            self._shift_left = max(0.0, p.shift_time_s - dt_s)

    def _ratio(self) -> float:
        """Gear ratio over this step: during a shift, linear from the old gear's (S3)."""
        p = self.params
        r_new = p.gear_ratios[self._gear - 1]
        if self._shift_left <= 0.0 or p.shift_time_s <= 0.0:
            return r_new
        return r_new + (self._ratio_from - r_new) * self._shift_left / p.shift_time_s

    def _finish(self, step, tau_in: float, tau_oil: float, tau_inertia: float, w_out: float,
                w_t: float, ratio: float, inertia: float, dt_s: float) -> dict[str, float]:
        p = self.params
        dev = self._device
        w_mean = step.w_pump_mean_rad_s
        eta = p.gear_efficiencies[self._gear - 1]
        tau_t = step.tau_turbine_Nm
        tau_out = ratio * (tau_t * eta if tau_t >= 0.0 else tau_t / eta)
        p_turbine = tau_t * w_t
        p_out = tau_out * w_out
        p_in = tau_in * w_mean
        p_pump = tau_oil * w_mean
        p_mech = p_turbine - p_out
        p_slip = step.P_loss_W
        w_end = w_t if dev.mode == LOCKED else dev.w_pump
        p_loss = p_slip + p_mech + p_pump
        self._out = {
            "w_in": w_end,
            "tau_out": tau_out,
            "ratio": w_end / w_out if w_out > 1.0 else ratio,
            "ratio_geom": ratio,
            "slip": 0.0 if dev.mode == LOCKED or w_end <= 1e-6 else 1.0 - w_t / w_end,
            "torque_capacity": p.clutch_capacity_Nm,
            "P_loss": p_loss,
            # below a microwatt in, no meaningful ratio (and no overflow)
            "efficiency": p_out / p_in if p_in > 1e-6 and p_out > 0.0 else 0.0,
            "P_slip": p_slip,
            "P_mech_loss": p_mech,
            "P_pump": p_pump,
            "P_in": p_in,
            "P_out": p_out,
            "E_kin": 0.5 * inertia * w_end * w_end,
            "gear": float(self._gear),
            "lockup": 1.0 if dev.mode == LOCKED else 0.0,
            "shifting": 1.0 if self._shift_left > 0.0 else 0.0,
        }
        return dict(self._out)
