"""Launch devices: a torque converter with lock-up clutch, and a wet start clutch.

Shared by the engine (:mod:`cvt_fmu.engine`, between crankshaft and CVT primary) and
the stepped automatic (:mod:`cvt_fmu.stepped`, between engine and gearbox).

Torque converter (quasi-static, the K-factor model of Kotwicki 1982, SAE 820393):
with speed ratio ``SR = w_t / w_p`` the pump absorbs

.. math::

    \\tau_p = \\left(\\frac{\\omega_p}{K(SR)}\\right)^2, \\qquad \\tau_t = TR(SR)\\,\\tau_p,

(L1, L2 in docs/engine.md) with the capacity (K-factor) and torque-ratio curves as
tables. Above the last K-factor point the pump torque falls linearly to zero at
``SR = 1``; in overrun (``SR > 1``, the turbine drives) the converter acts as a fluid
coupling driven from the turbine side with a reduced capacity (L3).

Friction clutches (the lock-up clutch, the start clutch) transmit their capacity
``tau_c = C sgn(w_p - w_t)`` while slipping and lock when the slip crosses zero with
a holding torque within the capacity (L4).

:class:`LaunchDevice` integrates the pump-side speed over one communication step
with fixed sub-steps (explicit Euler for the speed, works evaluated at the mid-point
speed so that the energy books close exactly: work in = kinetic-energy change +
losses + work out, each sub-step).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, NamedTuple

from .errors import ParameterError, check_range

__all__ = [
    "TorqueConverterParams",
    "StartClutchParams",
    "TORQUE_CONVERTER_U760E_CLASS",
    "WET_START_CLUTCH_1P8L",
    "converter_torques",
    "converter_efficiency",
    "start_clutch_capacity_Nm",
    "LaunchDevice",
    "LaunchStep",
    "OPEN",
    "SLIPPING",
    "LOCKED",
]

_RPM = math.pi / 30.0
OPEN, SLIPPING, LOCKED = 0, 1, 2
"""Modes of the device's friction clutch."""


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect_right(xs, x)
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def _check_increasing(name: str, xs: tuple[float, ...]) -> None:
    if len(xs) < 2 or any(b <= a for a, b in zip(xs, xs[1:], strict=False)):
        raise ParameterError(f"{name} must increase strictly (at least 2 points), got {xs}")


@dataclass(frozen=True)
class TorqueConverterParams:
    """A three-element torque converter with a lock-up clutch.

    Parameters
    ----------
    speed_ratio
        Breakpoints of the curves, from 0 (stall) up to below 1.
    torque_ratio
        Turbine torque / pump torque at each speed ratio (stall torque ratio first).
    k_factor_rad_s_per_sqrt_Nm
        Capacity (K-factor) ``w_p / sqrt(tau_p)`` at each speed ratio, SI units
        (1 rpm/sqrt(N.m) = pi/30 rad/s/sqrt(N.m)).
    overrun_capacity_ratio
        Capacity in overrun relative to the drive capacity at the mirrored ratio.
    pump_inertia_kgm2
        Pump (impeller) and cover inertia, on the engine side.
    turbine_inertia_kgm2
        Turbine inertia, on the driven side.
    lockup_capacity_Nm
        Torque capacity of the fully applied lock-up clutch.
    lockup_ramp_s
        Time for the lock-up capacity to rise from 0 to full (controlled apply).
    lockup_on_speed_rad_s
        Lock-up is requested above this turbine speed ...
    lockup_off_speed_rad_s
        ... and released below this one (hysteresis).
    lockup_min_speed_ratio
        Lock-up is only requested in the coupling range, above this speed ratio.
    """

    speed_ratio: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85,
                                      0.9, 0.95)
    torque_ratio: tuple[float, ...] = (2.00, 1.89, 1.78, 1.67, 1.56, 1.45, 1.34, 1.22,
                                       1.10, 1.00, 1.00, 1.00)
    k_factor_rad_s_per_sqrt_Nm: tuple[float, ...] = tuple(
        k * _RPM for k in (205.0, 205.0, 206.0, 208.0, 211.0, 216.0, 223.0, 235.0, 258.0,
                           280.0, 330.0, 460.0)
    )
    overrun_capacity_ratio: float = 0.6
    pump_inertia_kgm2: float = 0.05
    turbine_inertia_kgm2: float = 0.03
    lockup_capacity_Nm: float = 350.0
    lockup_ramp_s: float = 1.5
    lockup_on_speed_rad_s: float = 1300 * _RPM
    lockup_off_speed_rad_s: float = 1000 * _RPM
    lockup_min_speed_ratio: float = 0.85

    def __post_init__(self) -> None:
        _check_increasing("speed_ratio", self.speed_ratio)
        if self.speed_ratio[0] != 0.0 or self.speed_ratio[-1] >= 1.0:
            raise ParameterError(
                f"speed_ratio must start at 0 and end below 1, got {self.speed_ratio}"
            )
        n = len(self.speed_ratio)
        if len(self.torque_ratio) != n or len(self.k_factor_rad_s_per_sqrt_Nm) != n:
            raise ParameterError(
                f"torque_ratio ({len(self.torque_ratio)}) and k_factor_rad_s_per_sqrt_Nm "
                f"({len(self.k_factor_rad_s_per_sqrt_Nm)}) need one value per speed_ratio ({n})"
            )
        for tr in self.torque_ratio:
            check_range("torque_ratio", tr, low=0.5, high=5.0)
        for k in self.k_factor_rad_s_per_sqrt_Nm:
            check_range("k_factor_rad_s_per_sqrt_Nm", k, low=1.0, high=1000.0)
        check_range("overrun_capacity_ratio", self.overrun_capacity_ratio, low=0.0, high=2.0)
        # > 0: the stepped AT integrates the pump side with J_in_extra + this, and
        # J_in_extra may be 0
        check_range("pump_inertia_kgm2", self.pump_inertia_kgm2, low=0.0, high=2.0,
                    low_inclusive=False, unit="kg.m2")
        check_range("turbine_inertia_kgm2", self.turbine_inertia_kgm2, low=0.0, high=2.0)
        check_range("lockup_capacity_Nm", self.lockup_capacity_Nm, low=0.0, high=1e4,
                    low_inclusive=False, unit="N.m")
        check_range("lockup_ramp_s", self.lockup_ramp_s, low=1e-3, high=10.0, unit="s")
        check_range("lockup_off_speed_rad_s", self.lockup_off_speed_rad_s, low=0.0,
                    high=self.lockup_on_speed_rad_s, unit="rad/s")
        check_range("lockup_on_speed_rad_s", self.lockup_on_speed_rad_s, low=0.0, high=1000.0,
                    unit="rad/s")
        check_range("lockup_min_speed_ratio", self.lockup_min_speed_ratio, low=0.0, high=1.0)


TORQUE_CONVERTER_U760E_CLASS = TorqueConverterParams()
"""A 3-element converter for a 1.8 L engine with a 6-speed AT (Aisin U760E class).

The stall point is set by the U760E service data: engine stall speed 2330-2930 rpm
in D at full throttle (Toyota repair manual, U760E service data). With K(0) = 205
rpm/sqrt(N.m) the 1.8 L engine of :data:`cvt_fmu.engine.ENGINE_1P8L_SI` stalls the
converter near 2600 rpm. Stall torque ratio 2.0 (1.9-2.1 for converters of this size,
e.g. Suzuki 1.3 L AT specifications). The shapes of the torque-ratio curve (linear to
the coupling point at SR 0.85) and of the K-factor curve (flat to SR 0.5, rising
steeply towards coupling) are those of a typical automotive converter (Kotwicki 1982,
Fig. 3): an estimate, not the manufacturer's curves, which are not published.
"""


@dataclass(frozen=True)
class StartClutchParams:
    """A wet multi-plate start clutch with a speed-governed apply.

    The capacity rises with the engine speed between ``engage_speed_rad_s`` and
    ``full_speed_rad_s`` (quadratically, as a centrifugal apply or a launch-control
    map does), so the engine settles at a launch speed that grows with throttle;
    once locked the clutch is fully applied until the driven speed drops below
    ``disengage_speed_rad_s``.

    Parameters
    ----------
    capacity_Nm
        Capacity at ``full_speed_rad_s`` and when locked.
    engage_speed_rad_s
        Engine speed at which the slipping clutch starts to carry torque.
    full_speed_rad_s
        Engine speed of full capacity while slipping.
    disengage_speed_rad_s
        Driven-side speed below which the locked clutch opens (to keep the engine
        above idle).
    driven_inertia_kgm2
        Driven plates and hub (the engine's ``J_coupled`` while slipping).
    """

    capacity_Nm: float = 300.0
    engage_speed_rad_s: float = 900 * _RPM
    full_speed_rad_s: float = 3000 * _RPM
    disengage_speed_rad_s: float = 850 * _RPM
    driven_inertia_kgm2: float = 0.01

    def __post_init__(self) -> None:
        check_range("capacity_Nm", self.capacity_Nm, low=0.0, high=1e4, low_inclusive=False,
                    unit="N.m")
        check_range("engage_speed_rad_s", self.engage_speed_rad_s, low=0.0, high=500.0,
                    unit="rad/s")
        check_range("full_speed_rad_s", self.full_speed_rad_s, low=self.engage_speed_rad_s,
                    high=1000.0, low_inclusive=False, unit="rad/s")
        check_range("disengage_speed_rad_s", self.disengage_speed_rad_s, low=0.0,
                    high=self.full_speed_rad_s, unit="rad/s")
        check_range("driven_inertia_kgm2", self.driven_inertia_kgm2, low=0.0, high=2.0)


WET_START_CLUTCH_1P8L = StartClutchParams()
"""A wet start clutch sized for a 1.8 L engine (173 N.m): capacity 300 N.m (safety
factor 1.7), engaging from 900 rpm, full at 3000 rpm. Chosen, not from a data sheet."""


# ------------------------------------------------------------------ converter (L1-L3)


def _pump_torque_drive(w_p: float, sr: float, p: TorqueConverterParams) -> float:
    """Pump torque for ``0 <= sr <= 1`` (L1), with the linear fade to 0 at SR = 1."""
    sr_last = p.speed_ratio[-1]
    if sr <= sr_last:
        k = _interp(sr, p.speed_ratio, p.k_factor_rad_s_per_sqrt_Nm)
        return (w_p / k) ** 2
    k = p.k_factor_rad_s_per_sqrt_Nm[-1]
    return (w_p / k) ** 2 * (1.0 - sr) / (1.0 - sr_last)


def converter_torques(w_pump_rad_s: float, w_turbine_rad_s: float,
                      p: TorqueConverterParams) -> tuple[float, float]:
    """Torque absorbed by the pump and torque delivered to the turbine [N.m] (L1-L3).

    Parameters
    ----------
    w_pump_rad_s, w_turbine_rad_s
        Pump (engine side) and turbine speeds; negative speeds are treated as 0
        (the models here never reverse).
    p
        Converter parameters.

    Returns
    -------
    tau_pump_Nm, tau_turbine_Nm
        Positive in drive (the pump absorbs, the turbine receives); both negative in
        overrun, where the turbine drives the pump through a fluid coupling.
    """
    w_p = w_pump_rad_s if w_pump_rad_s > 0.0 else 0.0
    w_t = w_turbine_rad_s if w_turbine_rad_s > 0.0 else 0.0
    if w_t <= w_p:
        if w_p == 0.0:
            return 0.0, 0.0
        sr = w_t / w_p
        srs = p.speed_ratio
        if sr >= srs[-1]:  # fade to zero torque at SR = 1, fluid coupling (TR = 1)
            k = p.k_factor_rad_s_per_sqrt_Nm[-1]
            tau_p = (w_p / k) ** 2 * (1.0 - sr) / (1.0 - srs[-1])
            return tau_p, p.torque_ratio[-1] * tau_p
        # one look-up for both curves (the hot path of the launch)
        i = bisect_right(srs, sr)
        f = (sr - srs[i - 1]) / (srs[i] - srs[i - 1])
        ks, trs = p.k_factor_rad_s_per_sqrt_Nm, p.torque_ratio
        k = ks[i - 1] + (ks[i] - ks[i - 1]) * f
        tau_p = (w_p / k) ** 2
        return tau_p, (trs[i - 1] + (trs[i] - trs[i - 1]) * f) * tau_p
    # Overrun: a coupling driven from the turbine, mirrored ratio w_p / w_t (L3).
    tau = p.overrun_capacity_ratio * _pump_torque_drive(w_t, w_p / w_t, p)
    return -tau, -tau


def converter_efficiency(speed_ratio: float, p: TorqueConverterParams) -> float:
    """Steady drive efficiency ``TR(SR) SR`` of the converter [1]."""
    return _interp(speed_ratio, p.speed_ratio, p.torque_ratio) * speed_ratio


def start_clutch_capacity_Nm(w_engine_rad_s: float, p: StartClutchParams) -> float:
    """Capacity of the slipping start clutch at engine speed ``w_engine_rad_s`` (L5)."""
    s = (w_engine_rad_s - p.engage_speed_rad_s) / (p.full_speed_rad_s - p.engage_speed_rad_s)
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return p.capacity_Nm
    return p.capacity_Nm * s * s


# ------------------------------------------------------------------ the stepper


class LaunchStep(NamedTuple):
    """What one :meth:`LaunchDevice.advance` did, as step averages (energy / dt)."""

    tau_turbine_Nm: float
    """Mean torque delivered to the driven (turbine) shaft."""
    tau_drive_Nm: float
    """Mean drive torque on the pump side (engine brake torque)."""
    w_pump_mean_rad_s: float
    """Pump-side angle travelled / dt."""
    P_in_W: float
    """Mean power delivered by the drive torque."""
    P_out_W: float
    """Mean power delivered to the turbine shaft (at its held speed)."""
    P_loss_W: float
    """Mean power lost in the converter and the clutch."""
    dE_kin_W: float
    """Change of the pump-side kinetic energy / dt."""


DriveTorque = Callable[[float, float], float]
"""``drive(w_pump_rad_s, h_s) -> tau_Nm``: the pump-side torque over a sub-step of h_s."""


class LaunchDevice:
    """The state and stepper of a torque converter + lock-up clutch or of a start clutch.

    The driven (turbine) speed is an input, held over a step; the pump-side speed is
    the device's state while it slips and equals the driven speed while locked.

    Parameters
    ----------
    kind
        ``"torque_converter"`` or ``"clutch"``.
    converter, clutch
        Parameters of the device of that kind.
    max_substep_s
        Longest internal sub-step.
    """

    def __init__(self, kind: Literal["torque_converter", "clutch"], *,
                 converter: TorqueConverterParams, clutch: StartClutchParams,
                 max_substep_s: float = 5e-3) -> None:
        if kind not in ("torque_converter", "clutch"):
            raise ParameterError(f"kind = {kind!r} is not 'torque_converter' or 'clutch'")
        self.kind = kind
        self.converter = converter
        self.clutch = clutch
        self.max_substep_s = check_range("max_substep_s", max_substep_s, low=1e-5, high=0.1)
        # constants of the per-step code, read once (the parameters are frozen)
        self._is_converter = kind == "torque_converter"
        if self._is_converter:
            self._lock_capacity_Nm = converter.lockup_capacity_Nm
            self._lock_on = (converter.lockup_off_speed_rad_s, converter.lockup_on_speed_rad_s,
                             converter.lockup_min_speed_ratio)
        else:
            self._lock_capacity_Nm = clutch.capacity_Nm
            self._lock_on = (clutch.disengage_speed_rad_s, 0.0, 0.0)
        self.w_pump = 0.0
        self.mode = OPEN
        self.capacity = 0.0

    # state as a plain tuple for get_state/set_state of the owning model
    def get_state(self) -> tuple[float, float, float]:
        return (self.w_pump, float(self.mode), self.capacity)

    def set_state(self, w_pump: float, mode: float, capacity: float) -> None:
        self.w_pump, self.mode, self.capacity = float(w_pump), int(mode), float(capacity)

    def reset(self, w_pump_rad_s: float) -> None:
        self.w_pump, self.mode, self.capacity = float(w_pump_rad_s), OPEN, 0.0

    @property
    def locked(self) -> bool:
        return self.mode == LOCKED

    def driven_inertia_kgm2(self) -> float:
        """Inertia on the driven side of the slipping device (turbine or driven plates)."""
        if self.kind == "torque_converter":
            return self.converter.turbine_inertia_kgm2
        return self.clutch.driven_inertia_kgm2

    def pump_inertia_kgm2(self) -> float:
        """Inertia on the pump side that belongs to the device (converter pump, cover)."""
        return self.converter.pump_inertia_kgm2 if self.kind == "torque_converter" else 0.0

    def lock_wanted(self, w_turbine_rad_s: float, w_pump_rad_s: float) -> bool:
        """Schedule: engage the lock-up (or keep the start clutch locked) at this speed."""
        w_off, w_on, sr_min = self._lock_on
        if self._is_converter:
            if self.mode != OPEN:
                return w_turbine_rad_s >= w_off
            sr = w_turbine_rad_s / w_pump_rad_s if w_pump_rad_s > 0.0 else 0.0
            return w_turbine_rad_s >= w_on and sr >= sr_min
        return w_turbine_rad_s >= w_off or self.mode != LOCKED

    def advance(self, dt_s: float, w_turbine_rad_s: float, inertia_kgm2: float,
                drive: DriveTorque, *, lock_request: bool) -> LaunchStep:
        """Integrate the pump side over ``dt_s`` with the turbine speed held.

        ``inertia_kgm2`` is everything rigidly on the pump side (crankshaft and the
        device's pump). ``lock_request`` engages (ramps) the friction clutch when true
        and opens it when false (the start clutch ignores it while slipping: its
        capacity follows the engine speed).
        """
        w_t = max(w_turbine_rad_s, 0.0)
        if not lock_request and self.mode != OPEN and self._is_converter:
            self._open(w_t)
        if not lock_request and self.mode == LOCKED and not self._is_converter:
            self._open(w_t)
        if self.mode == LOCKED:
            # Nothing to integrate: one evaluation (the clutch may break away for the
            # next step).
            tau_d = self._locked_step(dt_s, w_t, drive)
            power = tau_d * w_t
            return LaunchStep(tau_d, tau_d, w_t, power, power, 0.0, 0.0)
        n = max(1, math.ceil(dt_s / self.max_substep_s - 1e-9))
        h = dt_s / n
        acc = [0.0] * 7  # tau_t*h, tau_d*h, angle, E_in, E_out, E_loss, dE_kin
        for _ in range(n):
            if self.mode == LOCKED:
                self._substep_locked(h, w_t, drive, acc)
            else:
                self._substep_slipping(h, w_t, inertia_kgm2, drive, lock_request, acc)
        inv = 1.0 / dt_s
        return LaunchStep(acc[0] * inv, acc[1] * inv, acc[2] * inv, acc[3] * inv,
                          acc[4] * inv, acc[5] * inv, acc[6] * inv)

    def _locked_step(self, h: float, w_t: float, drive: DriveTorque) -> float:
        tau_d = drive(w_t, h)
        cap = self._lock_capacity_Nm
        if tau_d > cap or -tau_d > cap:  # breaks away: slip starts with the pump at w_t
            self.mode, self.capacity = SLIPPING, cap
        self.w_pump = w_t
        return tau_d

    def _open(self, w_t: float) -> None:
        if self.mode == LOCKED:
            self.w_pump = w_t
        self.mode, self.capacity = OPEN, 0.0

    def _substep_locked(self, h: float, w_t: float, drive: DriveTorque, acc: list) -> None:
        tau_d = self._locked_step(h, w_t, drive)
        acc[0] += tau_d * h
        acc[1] += tau_d * h
        acc[2] += w_t * h
        acc[3] += tau_d * w_t * h
        acc[4] += tau_d * w_t * h

    def _locked_capacity(self) -> float:
        return self._lock_capacity_Nm

    def _clutch_capacity(self, h: float, w_p: float, lock_request: bool) -> float:
        if not self._is_converter:
            return start_clutch_capacity_Nm(w_p, self.clutch)
        if not lock_request:
            return 0.0
        c = self.converter
        self.capacity = min(c.lockup_capacity_Nm,
                            self.capacity + c.lockup_capacity_Nm * h / c.lockup_ramp_s)
        return self.capacity

    def _substep_slipping(self, h: float, w_t: float, inertia: float, drive: DriveTorque,
                          lock_request: bool, acc: list) -> None:
        w0 = self.w_pump
        tau_d = drive(w0, h)
        if self._is_converter:
            tau_p, tau_t = converter_torques(w0, w_t, self.converter)
        else:
            tau_p = tau_t = 0.0
        cap = self._clutch_capacity(h, w0, lock_request)
        slip0 = w0 - w_t
        tau_c = cap if slip0 > 0.0 else (-cap if slip0 < 0.0 else 0.0)
        self.mode = SLIPPING if cap > 0.0 else OPEN
        w1 = w0 + h * (tau_d - tau_p - tau_c) / inertia
        if w1 < 0.0:
            # A stalled engine stops at zero: its own friction held it there.
            w1 = 0.0
            tau_d = tau_p + tau_c + inertia * (w1 - w0) / h
        # Slipping part of the sub-step: all of it, or up to where the slip reaches zero.
        # (compared by sign: the product of two tiny slips can underflow to zero, and
        # then w1 == w0 would divide by zero below)
        crossed = cap > 0.0 and slip0 != 0.0 and (w1 - w_t) * math.copysign(1.0, slip0) <= 0.0
        theta = (w_t - w0) / (w1 - w0) if crossed else 1.0
        if crossed:
            w1 = w_t
        h_a = theta * h
        w_mid = 0.5 * (w0 + w1)
        # Works at the mid-point speed: with the (linear) Euler update they add up to
        # the kinetic-energy change exactly, so the books close sub-step by sub-step.
        acc[0] += (tau_t + tau_c) * h_a
        acc[1] += tau_d * h
        acc[2] += w_mid * h_a
        acc[3] += tau_d * w_mid * h_a
        acc[4] += (tau_t + tau_c) * w_t * h_a
        acc[5] += (tau_p * w_mid - tau_t * w_t + tau_c * (w_mid - w_t)) * h_a
        acc[6] += 0.5 * inertia * (w1 * w1 - w0 * w0)
        self.w_pump = w1
        if crossed:
            # The rest of the sub-step with the clutch stuck: it carries the drive torque
            # (the converter transmits nothing at equal speeds).
            h_b = h - h_a
            acc[0] += tau_d * h_b
            acc[2] += w_t * h_b
            acc[3] += tau_d * w_t * h_b
            acc[4] += tau_d * w_t * h_b
            if abs(tau_d) <= self._locked_capacity():
                self.mode, self.capacity = LOCKED, self._locked_capacity()
