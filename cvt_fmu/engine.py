"""A 1.8 L spark-ignition engine with its fuel map, idle control, fuel cut-off and launch device.

The engine is a mean-value model built on the Willans line: at a given speed the fuel
power is a straight line in the brake power,

.. math::

    P_\\mathrm{fuel} = \\frac{P_b + P_f + P_p}{\\eta_i(\\omega, x)},

with :math:`P_f` the friction power (friction mean effective pressure rising with the
mean piston speed, after Heywood 1988 eq. 13.19 / Chen and Flynn 1965), :math:`P_p` the
pumping loss at part load (zero at wide-open throttle, largest at closed throttle) and
:math:`\\eta_i` the gross indicated efficiency, which loses a heat-transfer share at low
speed and an enrichment share near full load. The doc ``docs/engine.md`` gives the
equations (E1-E9 there), the calibration and the sources.

The effective throttle ``x`` (0..1) sets the gross indicated mean effective pressure
as a fraction of its full-load value, so the brake torque is linear in ``x`` between
the motoring torque (``x = 0``, no fuel) and the full-load curve (``x = 1``). With fuel
on, the pedal maps to ``x = x0 + (1 - x0) max(pedal, idle PI)``, ``x0`` the closed-
throttle (idle air) charge, which gives zero brake torque at idle speed and falls as
``1/w`` above it (choked flow past the closed throttle); fuel cut-off sets ``x = 0``.

The data of the preset: Toyota 2ZR-FAE (2016 Corolla, 1.798 L, bore 80.5 mm, stroke
88.3 mm, 98 kW at 6100 rpm, 173 N.m at 4000 rpm; Toyota Corolla 2016 specifications).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np

from .dynamic import DynamicModel, Port
from .errors import ParameterError, check_range
from .launch import (
    LOCKED,
    TORQUE_CONVERTER_U760E_CLASS,
    WET_START_CLUTCH_1P8L,
    LaunchDevice,
    StartClutchParams,
    TorqueConverterParams,
    converter_torques,
)

__all__ = [
    "EngineParams",
    "ENGINE_1P8L_SI",
    "RPM",
    "full_load_torque_Nm",
    "full_load_power_W",
    "friction_mep_Pa",
    "motoring_torque_Nm",
    "throttle_for_torque",
    "effective_throttle",
    "brake_torque_Nm",
    "fuel_rate_kg_s",
    "bsfc_kg_J",
    "brake_efficiency",
    "min_bsfc_speed_rad_s",
    "min_bsfc_line",
    "Engine",
]

RPM = math.pi / 30.0
"""One revolution per minute in rad/s."""

LaunchDeviceName = Literal["torque_converter", "clutch", "none"]


@dataclass(frozen=True)
class EngineParams:
    """Parameters of the spark-ignition engine (SI units).

    Parameters
    ----------
    displacement_m3
        Swept volume of all cylinders.
    stroke_m
        Piston stroke (sets the mean piston speed of the friction law).
    full_load_speed_rad_s, full_load_curve_torque_Nm
        Full-load (wide-open throttle) brake torque curve, linear between the points.
    max_speed_rad_s
        Rev limiter: fuel is cut above it.
    crank_inertia_kgm2
        Crankshaft, flywheel (drive plate) and accessories.
    fuel_lhv_J_kg
        Lower heating value of the fuel [J/kg].
    indicated_efficiency_max
        Gross indicated efficiency without heat-transfer or enrichment penalties.
    heat_loss_speed_rad_s
        Speed at which heat transfer halves the indicated efficiency: the heat lost per
        cycle scales with the time per cycle, ``eta_i = eta_max w / (w + w_hl)`` (E4).
    fmep_0_Pa
        Constant part of the friction mean effective pressure ``fmep = f0 + f1 s + f2
        s^2``, ``s = c_m / c_ref``, over the mean piston speed ``c_m = 2 stroke n``
        (Chen-Flynn form, Heywood eq. 13.19) (E2).
    fmep_1_Pa
        Linear part of the fmep at the reference piston speed.
    fmep_2_Pa
        Quadratic part of the fmep at the reference piston speed.
    piston_speed_ref_m_s
        Reference mean piston speed of the fmep coefficients.
    pmep_closed_Pa
        Pumping mean effective pressure at closed throttle; it falls linearly to zero
        at wide-open throttle (E3).
    enrichment_throttle
        Throttle above which the mixture is enriched (component protection).
    enrichment_efficiency_loss
        Relative loss of indicated efficiency at full load from enrichment (E5).
    idle_speed_rad_s
        Set point of the idle-speed controller.
    idle_gain
        Proportional gain of the idle PI: throttle per relative speed error
        ``(w_idle - w) / w_idle``.
    idle_integral_time_s
        Integral time of the idle PI.
    idle_throttle_max
        Authority of the idle controller.
    fuel_cut_speed_rad_s
        Overrun fuel cut-off: with the pedal released, fuel is cut above this speed.
    fuel_resume_speed_rad_s
        ... and resumed below this one (or when the pedal is pressed).
    pedal_off_throttle
        Pedal position below which the driver is considered off the pedal.
    min_line_speed_rad_s
        Lowest speed the efficient operating line uses (lugging / NVH limit).
    launch_device
        ``"torque_converter"``, ``"clutch"`` (wet start clutch) or ``"none"`` (the
        engine drives ``w_out`` directly: a stepped AT with its own converter).
    converter, clutch
        Parameters of the launch devices (:mod:`cvt_fmu.launch`).
    """

    displacement_m3: float = 1.798e-3
    stroke_m: float = 0.0883
    full_load_speed_rad_s: tuple[float, ...] = tuple(
        n * RPM for n in (0, 700, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500, 5000,
                          5500, 6100, 6600)
    )
    full_load_curve_torque_Nm: tuple[float, ...] = (
        90.0, 118.0, 128.0, 142.0, 152.0, 158.0, 164.0, 169.0, 173.0, 172.0, 168.0,
        162.0, 153.42, 138.0,
    )
    max_speed_rad_s: float = 6600 * RPM
    crank_inertia_kgm2: float = 0.17
    fuel_lhv_J_kg: float = 42.5e6
    indicated_efficiency_max: float = 0.4275
    heat_loss_speed_rad_s: float = 20.0
    fmep_0_Pa: float = 0.60e5
    fmep_1_Pa: float = 0.20e5
    fmep_2_Pa: float = 0.35e5
    piston_speed_ref_m_s: float = 10.0
    pmep_closed_Pa: float = 0.55e5
    enrichment_throttle: float = 0.85
    enrichment_efficiency_loss: float = 0.10
    idle_speed_rad_s: float = 730 * RPM
    idle_gain: float = 2.0
    idle_integral_time_s: float = 0.25
    idle_throttle_max: float = 0.35
    fuel_cut_speed_rad_s: float = 1300 * RPM
    fuel_resume_speed_rad_s: float = 1000 * RPM
    pedal_off_throttle: float = 0.005
    min_line_speed_rad_s: float = 1100 * RPM
    launch_device: LaunchDeviceName = "torque_converter"
    converter: TorqueConverterParams = field(default_factory=lambda: TORQUE_CONVERTER_U760E_CLASS)
    clutch: StartClutchParams = field(default_factory=lambda: WET_START_CLUTCH_1P8L)

    def __post_init__(self) -> None:
        pos = dict(low=0.0, low_inclusive=False)
        check_range("displacement_m3", self.displacement_m3, high=0.02, unit="m3", **pos)
        check_range("stroke_m", self.stroke_m, high=0.5, unit="m", **pos)
        self._check_curve()
        check_range("max_speed_rad_s", self.max_speed_rad_s, low=self.idle_speed_rad_s,
                    high=self.full_load_speed_rad_s[-1], unit="rad/s")
        check_range("crank_inertia_kgm2", self.crank_inertia_kgm2, high=10.0, unit="kg.m2",
                    **pos)
        check_range("fuel_lhv_J_kg", self.fuel_lhv_J_kg, low=1e6, high=1.5e8,
                    unit="J/kg")
        check_range("indicated_efficiency_max", self.indicated_efficiency_max, high=0.7, **pos)
        check_range("heat_loss_speed_rad_s", self.heat_loss_speed_rad_s, low=0.0, high=500.0,
                    unit="rad/s")
        for name in ("fmep_0_Pa", "fmep_1_Pa", "fmep_2_Pa", "pmep_closed_Pa"):
            check_range(name, getattr(self, name), low=0.0, high=1e6, unit="Pa")
        check_range("piston_speed_ref_m_s", self.piston_speed_ref_m_s, high=100.0,
                    unit="m/s", **pos)
        check_range("enrichment_throttle", self.enrichment_throttle, low=0.0, high=1.0,
                    high_inclusive=False)
        check_range("enrichment_efficiency_loss", self.enrichment_efficiency_loss, low=0.0,
                    high=0.5)
        check_range("idle_speed_rad_s", self.idle_speed_rad_s, low=20.0, high=200.0,
                    unit="rad/s")
        check_range("idle_gain", self.idle_gain, low=0.0, high=100.0)
        check_range("idle_integral_time_s", self.idle_integral_time_s, low=1e-3, high=100.0,
                    unit="s")
        check_range("idle_throttle_max", self.idle_throttle_max, high=1.0, **pos)
        check_range("fuel_resume_speed_rad_s", self.fuel_resume_speed_rad_s,
                    low=self.idle_speed_rad_s, high=self.fuel_cut_speed_rad_s, unit="rad/s")
        check_range("fuel_cut_speed_rad_s", self.fuel_cut_speed_rad_s,
                    high=self.max_speed_rad_s, unit="rad/s")
        check_range("pedal_off_throttle", self.pedal_off_throttle, low=0.0, high=0.1)
        check_range("min_line_speed_rad_s", self.min_line_speed_rad_s,
                    low=self.idle_speed_rad_s, high=self.max_speed_rad_s, unit="rad/s")
        if self.launch_device not in ("torque_converter", "clutch", "none"):
            raise ParameterError(
                f"launch_device = {self.launch_device!r} is not one of "
                "'torque_converter', 'clutch', 'none'"
            )

    def _check_curve(self) -> None:
        ws, ts = self.full_load_speed_rad_s, self.full_load_curve_torque_Nm
        if len(ws) != len(ts) or len(ws) < 2:
            raise ParameterError(
                f"full_load_speed_rad_s ({len(ws)} points) and full_load_curve_torque_Nm "
                f"({len(ts)} points) must have the same length, at least 2"
            )
        if ws[0] != 0.0 or any(b <= a for a, b in zip(ws, ws[1:], strict=False)):
            raise ParameterError(
                "full_load_speed_rad_s must start at 0 and increase strictly, got "
                f"{[round(w, 2) for w in ws]}"
            )
        for t in ts:
            check_range("full_load_curve_torque_Nm", t, low=0.0, high=5000.0,
                        low_inclusive=False, unit="N.m")


ENGINE_1P8L_SI = EngineParams()
"""Toyota 2ZR-FAE class, 1.8 L Dual VVT-i / Valvematic SI engine (2016 Corolla).

Published figures used: 1.798 L, bore x stroke 80.5 x 88.3 mm, 98 kW (132 hp) at
6100 rpm, 173 N.m (128 lb.ft) at 4000 rpm, red line 6600 rpm (Toyota 2016 Corolla
specifications). Between those points the full-load curve is a typical Dual VVT-i
shape (an estimate, see docs/engine.md). The fuel map is calibrated to a peak brake
efficiency of 36 % (BSFC 235 g/kWh with LHV 42.5 MJ/kg), the class of the engine.
Idle speed 730 rpm (U760E service data: 610-710 rpm in N, slightly higher in D
with load is typical); overrun fuel cut above 1300 rpm, resumed below 1000 rpm.
"""


# ---------------------------------------------------------------- static map (E1-E9)


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Linear interpolation, clamped at the ends (pure Python, for the hot path)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect_right(xs, x)
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def interp_as_numpy(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """``float(np.interp(x, xs, ys))`` for a float ``x`` in pure Python (same rounding).

    NumPy's formula, ``slope (x - x0) + y0`` with ``slope = (y1 - y0) / (x1 - x0)``, so the
    hot paths that use it give bit-identical numbers to the array code, at a tenth of
    the cost of calling ``np.interp`` on a scalar.
    """
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect_right(xs, x)
    x0, y0 = xs[i - 1], ys[i - 1]
    return (ys[i] - y0) / (xs[i] - x0) * (x - x0) + y0


def _full_load_torque(w: float, p: EngineParams) -> float:
    return _interp(w, p.full_load_speed_rad_s, p.full_load_curve_torque_Nm)


def _mep_to_torque(p: EngineParams) -> float:
    """Torque per mean effective pressure of a four-stroke engine, V_d / (4 pi) (E1)."""
    return p.displacement_m3 / (4.0 * math.pi)


def _fmep(w: float, p: EngineParams) -> float:
    s = p.stroke_m * w / (math.pi * p.piston_speed_ref_m_s)  # c_m = 2 stroke w / (2 pi)
    return p.fmep_0_Pa + s * (p.fmep_1_Pa + s * p.fmep_2_Pa)


def _enrichment_factor(x: float, p: EngineParams) -> float:
    """Share of the indicated efficiency left after full-load enrichment (E5)."""
    if x <= p.enrichment_throttle:
        return 1.0
    s = (x - p.enrichment_throttle) / (1.0 - p.enrichment_throttle)
    return 1.0 - p.enrichment_efficiency_loss * s * s


def _indicated_efficiency(w: float, x: float, p: EngineParams) -> float:
    """Gross indicated efficiency: heat transfer at low speed, enrichment near WOT (E4, E5)."""
    return (p.indicated_efficiency_max * w / (w + p.heat_loss_speed_rad_s)
            * _enrichment_factor(x, p))


def _imep_max(w: float, p: EngineParams) -> float:
    """Gross indicated mep at wide-open throttle: full-load bmep plus friction (E6)."""
    return _full_load_torque(w, p) / _mep_to_torque(p) + _fmep(w, p)


def _brake_torque(w: float, x: float, p: EngineParams) -> float:
    """Brake torque at throttle ``x``: ``bmep = x imep_max - fmep - (1 - x) pmep_0`` (E7)."""
    bmep = x * _imep_max(w, p) - _fmep(w, p) - (1.0 - x) * p.pmep_closed_Pa
    return bmep * _mep_to_torque(p)


def _throttle_for_torque(w: float, tau: float, p: EngineParams) -> float:
    """Inverse of (E7) in ``x`` (unclipped)."""
    k = _mep_to_torque(p)
    return (tau / k + _fmep(w, p) + p.pmep_closed_Pa) / (_imep_max(w, p) + p.pmep_closed_Pa)


def _closed_throttle(p: EngineParams) -> float:
    """Effective throttle with the pedal released and fuel on: zero torque at idle."""
    return _throttle_for_torque(p.idle_speed_rad_s, 0.0, p)


def effective_throttle(pedal: float, w_rad_s: float,
                       params: EngineParams = ENGINE_1P8L_SI) -> float:
    """Effective throttle ``x`` of (E7) for a pedal position with fuel on (idle PI off)."""
    x0 = _closed_throttle(params)
    if w_rad_s > params.idle_speed_rad_s:
        x0 *= params.idle_speed_rad_s / w_rad_s
    return x0 + (1.0 - x0) * min(1.0, max(0.0, float(pedal)))


def _fuel_rate(w: float, x: float, p: EngineParams) -> float:
    """Fuel mass flow at throttle ``x``: gross indicated power / (eta_i LHV) (E8).

    With (E4) the speed cancels from ``imep k w / eta_i``, which stays finite at w = 0.
    """
    if x <= 0.0:
        return 0.0
    imep = x * _imep_max(w, p)
    p_fuel = (imep * _mep_to_torque(p) * (w + p.heat_loss_speed_rad_s)
              / (p.indicated_efficiency_max * _enrichment_factor(x, p)))
    return p_fuel / p.fuel_lhv_J_kg


class _MapKernel:
    """(E1)-(E8) fused for the hot path: one table look-up, no attribute chains.

    Gives the same numbers as :func:`_brake_torque` and :func:`_fuel_rate` (a test
    checks it); those stay the readable statement of the model.
    """

    __slots__ = ("ws", "ts", "k", "f0", "a1", "a2", "pm", "whl", "fuel_per_imep",
                 "x_enr", "enr_loss")

    def __init__(self, p: EngineParams) -> None:
        self.ws, self.ts = p.full_load_speed_rad_s, p.full_load_curve_torque_Nm
        self.k = _mep_to_torque(p)
        s_per_w = p.stroke_m / (math.pi * p.piston_speed_ref_m_s)
        self.f0, self.a1, self.a2 = p.fmep_0_Pa, p.fmep_1_Pa * s_per_w, \
            p.fmep_2_Pa * s_per_w * s_per_w
        self.pm = p.pmep_closed_Pa
        self.whl = p.heat_loss_speed_rad_s
        self.fuel_per_imep = self.k / (p.indicated_efficiency_max * p.fuel_lhv_J_kg)
        self.x_enr, self.enr_loss = p.enrichment_throttle, p.enrichment_efficiency_loss

    def torque_fuel(self, w: float, x: float) -> tuple[float, float]:
        """Brake torque [N.m] and fuel flow [kg/s] at speed ``w`` and throttle ``x``."""
        ws, ts = self.ws, self.ts
        if w >= ws[-1]:
            t_fl = ts[-1]
        else:
            i = bisect_right(ws, w)
            t_fl = ts[i - 1] + (ts[i] - ts[i - 1]) * (w - ws[i - 1]) / (ws[i] - ws[i - 1])
        fm = self.f0 + w * (self.a1 + w * self.a2)
        imep = x * (t_fl / self.k + fm)
        tau = (imep - fm - (1.0 - x) * self.pm) * self.k
        if x <= 0.0:
            return tau, 0.0
        enr = 1.0
        if x > self.x_enr:
            s = (x - self.x_enr) / (1.0 - self.x_enr)
            enr = 1.0 - self.enr_loss * s * s
        return tau, imep * (w + self.whl) * self.fuel_per_imep / enr


def _vectorize(fun):
    vec = np.vectorize(fun, otypes=[float], excluded={"p"})

    def wrapper(*args, p):
        if all(np.ndim(a) == 0 for a in args):
            return fun(*(float(a) for a in args), p=p)
        return vec(*args, p=p)

    return wrapper


def full_load_torque_Nm(w_rad_s, params: EngineParams = ENGINE_1P8L_SI):
    """Full-load (wide-open throttle) brake torque [N.m] at crankshaft speed ``w_rad_s``.

    Linear between the points of the curve, held constant beyond its ends. Scalars
    give a float, arrays an array.
    """
    if np.ndim(w_rad_s) == 0:
        return _full_load_torque(float(w_rad_s), params)
    return np.interp(w_rad_s, params.full_load_speed_rad_s, params.full_load_curve_torque_Nm)


def full_load_power_W(w_rad_s, params: EngineParams = ENGINE_1P8L_SI):
    """Full-load brake power [W] = full-load torque x speed."""
    return full_load_torque_Nm(w_rad_s, params) * w_rad_s


def friction_mep_Pa(w_rad_s, params: EngineParams = ENGINE_1P8L_SI):
    """Friction mean effective pressure [Pa] at crankshaft speed ``w_rad_s`` (E2)."""
    return _vectorize(lambda w, p: _fmep(w, p))(w_rad_s, p=params)


def motoring_torque_Nm(w_rad_s, params: EngineParams = ENGINE_1P8L_SI):
    """Brake torque [N.m] with fuel cut and throttle closed: friction plus pumping (< 0)."""
    return _vectorize(lambda w, p: _brake_torque(w, 0.0, p))(w_rad_s, p=params)


def brake_torque_Nm(w_rad_s, throttle, params: EngineParams = ENGINE_1P8L_SI):
    """Brake torque [N.m] at speed ``w_rad_s`` and effective throttle 0..1 (E7)."""
    return _vectorize(lambda w, x, p: _brake_torque(w, x, p))(w_rad_s, throttle, p=params)


def throttle_for_torque(w_rad_s, tau_Nm, params: EngineParams = ENGINE_1P8L_SI):
    """Effective throttle giving brake torque ``tau_Nm`` at ``w_rad_s``, clipped to 0..1."""
    return _vectorize(
        lambda w, t, p: min(1.0, max(0.0, _throttle_for_torque(w, t, p)))
    )(w_rad_s, tau_Nm, p=params)


def fuel_rate_kg_s(w_rad_s, tau_Nm, params: EngineParams = ENGINE_1P8L_SI):
    """Steady-state fuel mass flow [kg/s] at brake torque ``tau_Nm`` (E8).

    Torques below the motoring torque are reached with fuel cut (0); torques above
    the full-load curve are clipped to it.
    """
    def one(w, t, p):
        return _fuel_rate(w, min(1.0, max(0.0, _throttle_for_torque(w, t, p))), p)

    return _vectorize(one)(w_rad_s, tau_Nm, p=params)


def bsfc_kg_J(w_rad_s, tau_Nm, params: EngineParams = ENGINE_1P8L_SI):
    """Brake-specific fuel consumption [kg/J] (x 3.6e9 for g/kWh); inf at zero power (E9)."""
    def one(w, t, p):
        power = w * t
        if power <= 0.0:
            return math.inf
        return _fuel_rate(w, min(1.0, max(0.0, _throttle_for_torque(w, t, p))), p) / power

    return _vectorize(one)(w_rad_s, tau_Nm, p=params)


def brake_efficiency(w_rad_s, tau_Nm, params: EngineParams = ENGINE_1P8L_SI):
    """Brake efficiency [1] = brake power / fuel power (0 where the power is not positive)."""
    def one(w, t, p):
        power = w * t
        if power <= 0.0:
            return 0.0
        x = min(1.0, max(0.0, _throttle_for_torque(w, t, p)))
        return power / (_fuel_rate(w, x, p) * p.fuel_lhv_J_kg)

    return _vectorize(one)(w_rad_s, tau_Nm, p=params)


def _fuel_at_power(w: float, power: float, p: EngineParams) -> float:
    """Fuel flow [kg/s] delivering ``power`` at speed ``w``; inf beyond full load."""
    tau = power / w
    if tau > _full_load_torque(w, p) * (1.0 + 1e-12):
        return math.inf
    return _fuel_rate(w, min(1.0, max(0.0, _throttle_for_torque(w, tau, p))), p)


def _golden_min(f, a: float, b: float, tol: float) -> float:
    """Minimiser of a unimodal ``f`` on [a, b] by golden-section search."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


@lru_cache(maxsize=16)
def _min_bsfc_table(p: EngineParams) -> tuple[np.ndarray, np.ndarray]:
    """Powers [W] and the speeds [rad/s] of least fuel flow that deliver them.

    A 121-point grid over speed brackets the optimum, golden-section search refines it to
    0.01 rad/s (so the line is continuous in power, not stepped by the grid).
    """
    speeds = np.linspace(p.min_line_speed_rad_s, p.max_speed_rad_s, 121)
    p_max = float(np.max(full_load_power_W(speeds, p)))
    powers = np.linspace(0.0, p_max, 241)
    best = np.empty_like(powers)
    for i, power in enumerate(powers):
        fuel = [_fuel_at_power(w, power, p) for w in speeds]
        j = int(np.argmin(fuel))
        lo, hi = speeds[max(j - 1, 0)], speeds[min(j + 1, len(speeds) - 1)]
        w = _golden_min(lambda w, power=power: _fuel_at_power(w, power, p), lo, hi, 0.01)
        best[i] = w if _fuel_at_power(w, power, p) <= fuel[j] else speeds[j]
    # Enforce a monotone line so that a controller following it never asks for a
    # lower speed at a higher power.
    best = np.maximum.accumulate(best)
    return powers, best


def min_bsfc_speed_rad_s(power_W, params: EngineParams = ENGINE_1P8L_SI):
    """Crankshaft speed [rad/s] that delivers ``power_W`` with the least fuel flow.

    The efficient operating line a CVT controller follows: for each brake power the
    speed where the fuel flow (equivalently BSFC) is least, searched over
    ``[min_line_speed_rad_s, max_speed_rad_s]`` with the torque at most the full-load
    torque. Powers at or below 0 give ``min_line_speed_rad_s``; powers above the
    maximum give the speed of maximum power. Scalars give a float, arrays an array.
    """
    if isinstance(power_W, float | int):  # the controller's per-step call
        powers, speeds = _min_bsfc_line_tuples(params)
        return interp_as_numpy(float(power_W), powers, speeds)
    powers, speeds = _min_bsfc_table(params)
    out = np.interp(power_W, powers, speeds)
    return float(out) if np.ndim(power_W) == 0 else out


@lru_cache(maxsize=16)
def _min_bsfc_line_tuples(p: EngineParams) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`_min_bsfc_table` as tuples of floats, for :func:`interp_as_numpy`."""
    powers, speeds = _min_bsfc_table(p)
    return tuple(powers.tolist()), tuple(speeds.tolist())


def min_bsfc_line(params: EngineParams = ENGINE_1P8L_SI) -> tuple[np.ndarray, np.ndarray]:
    """The efficient operating line as (speed [rad/s], torque [N.m]) arrays, for plots."""
    powers, speeds = _min_bsfc_table(params)
    return speeds.copy(), powers / speeds


# ---------------------------------------------------------------- dynamic model


_OUTPUT_NAMES = ("tau_out", "w_engine", "tau_engine", "fuel_rate", "J_coupled", "bsfc",
                 "efficiency", "P_launch_loss", "lockup", "fuel_cut")


class Engine(DynamicModel):
    """The engine with idle control, overrun fuel cut-off and its launch device.

    While the launch device is locked (or with ``launch_device = "none"``) the engine
    has no speed state of its own: ``w_engine = w_out``, ``tau_out = tau_engine``, and
    the crankshaft inertia is reported in ``J_coupled`` so that the driven model
    integrates it. While the device slips, the crankshaft speed is integrated here
    (sub-steps of at most 5 ms) and ``J_coupled`` is the driven-side inertia.

    Outputs are step means (``tau_out``, ``tau_engine``, ``fuel_rate``,
    ``P_launch_loss``, ``bsfc``, ``efficiency``) or end-of-step values (``w_engine``,
    ``J_coupled``, ``lockup``, ``fuel_cut``).

    Parameters
    ----------
    params
        :class:`EngineParams`, e.g. :data:`ENGINE_1P8L_SI`.
    """

    INPUTS = (
        Port("throttle", "1", "accelerator pedal 0..1", 0.0, 0.0, 1.0),
        Port("w_out", "rad/s", "speed of the shaft the launch device drives (CVT primary)",
             0.0, -100.0, 1500.0),
    )
    OUTPUTS = (
        Port("tau_out", "N.m", "torque delivered to the driven shaft (after the launch device)"),
        Port("w_engine", "rad/s", "crankshaft speed", 730 * RPM),
        Port("tau_engine", "N.m", "brake torque of the engine"),
        Port("fuel_rate", "kg/s", "fuel mass flow (zero in fuel cut-off)"),
        Port("J_coupled", "kg.m2", "engine-side inertia rigidly coupled to the driven shaft now"),
        Port("bsfc", "kg/J", "brake-specific fuel consumption (0 when brake power <= 0)"),
        Port("efficiency", "1", "brake power / fuel power (0 when either is <= 0)"),
        Port("P_launch_loss", "W", "power lost in the converter / clutch (step mean)"),
        Port("lockup", "1", "1 while the lock-up / start clutch is locked, else 0",
             discrete=True),
        Port("fuel_cut", "1", "1 while fuel is cut (overrun or rev limiter), else 0",
             discrete=True),
    )

    def __init__(self, params: EngineParams = ENGINE_1P8L_SI) -> None:
        self.params = params
        self._x0 = _closed_throttle(params)
        self._kernel = _MapKernel(params)
        self._device = None
        if params.launch_device != "none":
            self._device = LaunchDevice(params.launch_device, converter=params.converter,
                                        clutch=params.clutch)
        self._read_constants(params)
        self.reset()

    def _read_constants(self, p: EngineParams) -> None:
        """Constants of the per-step code, read once (the parameters are frozen)."""
        self._pedal_off = p.pedal_off_throttle
        self._w_resume, self._w_cut = p.fuel_resume_speed_rad_s, p.fuel_cut_speed_rad_s
        self._idle_gain, self._w_idle = p.idle_gain, p.idle_speed_rad_s
        self._idle_ti, self._idle_cap = p.idle_integral_time_s, p.idle_throttle_max
        self._w_max, self._lhv = p.max_speed_rad_s, p.fuel_lhv_J_kg
        self._j_crank = p.crank_inertia_kgm2
        dev = self._device
        if dev is not None:
            self._j_pump_side = p.crank_inertia_kgm2 + dev.pump_inertia_kgm2()
            self._j_locked = self._j_pump_side + dev.driven_inertia_kgm2()
            self._j_open = dev.driven_inertia_kgm2()

    # -- state -------------------------------------------------------------------
    def reset(self) -> None:
        p = self.params
        w0 = p.idle_speed_rad_s
        load = 0.0
        if p.launch_device == "torque_converter":
            load = converter_torques(w0, 0.0, p.converter)[0]
        x0 = _closed_throttle(p)
        self._idle_integral = min(p.idle_throttle_max,
                                  (_throttle_for_torque(w0, load, p) - x0) / (1.0 - x0))
        self._cut = False
        self._pedal = 0.0
        if self._device is not None:
            self._device.reset(w0)
        x = _closed_throttle(p) + (1.0 - _closed_throttle(p)) * self._idle_integral
        tau = _brake_torque(w0, x, p)
        fuel = _fuel_rate(w0, x, p)
        self._out = self._pack(tau_out=load if self._device is not None else tau, w=w0,
                               tau_engine=tau, fuel=fuel, p_brake=tau * w0, p_loss=0.0)

    def get_state(self) -> np.ndarray:
        dev = self._device.get_state() if self._device is not None else (0.0, 0.0, 0.0)
        outs = tuple(self._out[k] for k in _OUTPUT_NAMES)
        return np.array((*dev, self._idle_integral, float(self._cut), self._pedal, *outs),
                        dtype=np.float64)

    def set_state(self, state: np.ndarray) -> None:
        s = np.asarray(state, dtype=np.float64)
        n = 6 + len(_OUTPUT_NAMES)
        if s.shape != (n,):
            raise ParameterError(f"engine state has shape {s.shape}, expected ({n},)")
        if self._device is not None:
            self._device.set_state(s[0], s[1], s[2])
        self._idle_integral, self._cut, self._pedal = float(s[3]), bool(s[4]), float(s[5])
        self._out = {k: float(v) for k, v in zip(_OUTPUT_NAMES, s[6:], strict=True)}

    def outputs(self) -> dict[str, float]:
        return dict(self._out)

    # -- stepping ----------------------------------------------------------------
    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        """Step by ``dt_s`` with ``throttle`` and ``w_out`` held (inputs unchecked: call
        :meth:`check_inputs` first where they come from outside)."""
        if not dt_s > 0.0:
            return self.outputs()
        self._pedal = float(u["throttle"])
        w_out = float(u["w_out"])
        self._fuel_acc = self._p_brake_acc = 0.0
        dev = self._device
        if dev is None:
            w = max(w_out, 0.0)
            tau = self._drive(w, dt_s)
            self._out = self._pack(tau_out=tau, w=w, tau_engine=tau,
                                   fuel=self._fuel_acc / dt_s,
                                   p_brake=self._p_brake_acc / dt_s, p_loss=0.0)
            return dict(self._out)
        lock = dev.lock_wanted(max(w_out, 0.0), dev.w_pump)
        step = dev.advance(dt_s, w_out, self._j_pump_side, self._drive, lock_request=lock)
        w_end = max(w_out, 0.0) if dev.mode == LOCKED else dev.w_pump
        self._out = self._pack(tau_out=step.tau_turbine_Nm, w=w_end,
                               tau_engine=step.tau_drive_Nm, fuel=self._fuel_acc / dt_s,
                               p_brake=self._p_brake_acc / dt_s, p_loss=step.P_loss_W)
        return dict(self._out)

    def _drive(self, w: float, h: float) -> float:
        """Brake torque at crank speed ``w`` over a sub-step ``h``; updates idle PI and cut."""
        if w < 0.0:
            w = 0.0
        off = self._pedal <= self._pedal_off
        if self._cut:
            self._cut = off and w >= self._w_resume
        else:
            self._cut = off and w >= self._w_cut
        w_idle = self._w_idle
        err = self._idle_gain * (w_idle - w) / w_idle
        integral = self._idle_integral + err * h / self._idle_ti
        cap = self._idle_cap
        integral = 0.0 if integral < 0.0 else (cap if integral > cap else integral)
        self._idle_integral = integral  # clamped: anti-windup
        demand = err + integral
        demand = 0.0 if demand < 0.0 else (cap if demand > cap else demand)
        if self._pedal > demand:
            demand = self._pedal
        if self._cut or w > self._w_max:
            x = 0.0
        else:
            # Closed throttle passes a (choked) constant air mass flow: the charge per
            # cycle, so x0, falls as 1/w above idle speed.
            x0 = self._x0 if w <= w_idle else self._x0 * w_idle / w
            x = x0 + (1.0 - x0) * demand
        tau, fuel = self._kernel.torque_fuel(w, x)
        self._fuel_acc += fuel * h
        self._p_brake_acc += tau * w * h
        return tau

    def _pack(self, *, tau_out: float, w: float, tau_engine: float, fuel: float,
              p_brake: float, p_loss: float) -> dict[str, float]:
        dev = self._device
        if dev is None:
            j, locked = self._j_crank, True
        elif dev.mode == LOCKED:
            j, locked = self._j_locked, True
        else:
            j, locked = self._j_open, False
        positive = p_brake > 1e-6 and fuel > 0.0  # no ratio below a microwatt
        return {
            "tau_out": tau_out,
            "w_engine": w,
            "tau_engine": tau_engine,
            "fuel_rate": fuel,
            "J_coupled": j,
            "bsfc": fuel / p_brake if positive else 0.0,
            "efficiency": p_brake / (fuel * self._lhv) if positive else 0.0,
            "P_launch_loss": p_loss,
            "lockup": 1.0 if locked else 0.0,
            "fuel_cut": 1.0 if self._cut else 0.0,
        }
