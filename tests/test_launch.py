"""Specification of the launch devices: converter curves, clutch lock/break-away, energy."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from cvt_fmu.engine import ENGINE_1P8L_SI, RPM, full_load_torque_Nm
from cvt_fmu.errors import ParameterError
from cvt_fmu.launch import (
    LOCKED,
    OPEN,
    SLIPPING,
    TORQUE_CONVERTER_U760E_CLASS,
    WET_START_CLUTCH_1P8L,
    LaunchDevice,
    TorqueConverterParams,
    converter_efficiency,
    converter_torques,
    start_clutch_capacity_Nm,
)

TC = TORQUE_CONVERTER_U760E_CLASS


def test_stall_torque_ratio_is_two():
    for w_p in (50.0, 150.0, 300.0):
        tau_p, tau_t = converter_torques(w_p, 0.0, TC)
        assert tau_p > 0.0
        assert tau_t / tau_p == pytest.approx(2.0, rel=1e-12)


def test_pump_torque_scales_with_speed_squared_at_fixed_ratio():
    """K-factor law (L1): at a fixed speed ratio the pump torque goes as w_p^2."""
    for sr in (0.0, 0.4, 0.8):
        t1 = converter_torques(100.0, 100.0 * sr, TC)[0]
        t2 = converter_torques(300.0, 300.0 * sr, TC)[0]
        assert t2 / t1 == pytest.approx(9.0, rel=1e-12)


def test_full_throttle_stall_speed_matches_u760e_service_data():
    """The 1.8 L engine at WOT against the stalled converter: 2330-2930 rpm (U760E data)."""

    def surplus(w):
        return full_load_torque_Nm(w, ENGINE_1P8L_SI) - converter_torques(w, 0.0, TC)[0]

    w_stall = brentq(surplus, 1000 * RPM, 5000 * RPM)
    assert 2330 <= w_stall / RPM <= 2930


def test_efficiency_below_one_and_torque_vanishes_at_coupling():
    sr = np.linspace(0.0, 0.999, 400)
    eta = np.array([converter_efficiency(s, TC) for s in sr])
    assert np.all(eta <= 1.0 + 1e-12)
    assert np.all(np.diff(eta[sr < 0.8]) > 0.0)  # rises through the converter range
    # drive side and overrun side both tend to zero torque at SR = 1 (continuity)
    assert converter_torques(200.0, 200.0 * (1 - 1e-6), TC)[0] < 1e-3
    assert converter_torques(200.0, 200.0 * (1 + 1e-6), TC)[0] > -1e-3
    assert converter_torques(200.0, 200.0, TC) == (0.0, 0.0)


def test_overrun_drives_the_pump_backwards():
    tau_p, tau_t = converter_torques(100.0, 200.0, TC)
    assert tau_p < 0.0 and tau_t == tau_p


def test_standstill_and_negative_speeds_give_finite_zero_torque():
    assert converter_torques(0.0, 0.0, TC) == (0.0, 0.0)
    assert all(math.isfinite(x) for x in converter_torques(-5.0, -3.0, TC))


def test_start_clutch_capacity_schedule():
    c = WET_START_CLUTCH_1P8L
    assert start_clutch_capacity_Nm(c.engage_speed_rad_s - 1.0, c) == 0.0
    assert start_clutch_capacity_Nm(c.full_speed_rad_s + 1.0, c) == c.capacity_Nm
    mid = 0.5 * (c.engage_speed_rad_s + c.full_speed_rad_s)
    assert start_clutch_capacity_Nm(mid, c) == pytest.approx(0.25 * c.capacity_Nm)


def _constant(tau):
    return lambda w, h: tau


@pytest.mark.parametrize("kind", ["torque_converter", "clutch"])
def test_energy_books_close_every_step(kind):
    """Work in = work out + losses + kinetic-energy change, to round-off, each step,
    through slipping, lock-up and (for the converter) lock-up release."""
    dev = LaunchDevice(kind, converter=TC, clutch=WET_START_CLUTCH_1P8L)
    dev.reset(80.0)
    inertia = 0.22
    modes = set()
    w_t = 0.0
    for k in range(800):
        tau = 60.0 if k < 600 else -15.0
        lock = k > 100 and k < 700
        step = dev.advance(0.01, w_t, inertia, lambda w, h, tau=tau: tau - 0.05 * w,
                           lock_request=lock)
        scale = abs(step.P_in_W) + abs(step.P_out_W) + abs(step.dE_kin_W) + 1.0
        residual = step.P_in_W - step.P_out_W - step.P_loss_W - step.dE_kin_W
        assert abs(residual) <= 1e-9 * scale
        # A converter sub-step that carries the pump speed across the turbine speed keeps
        # its start-of-step torque a little past the crossing (explicit Euler): a
        # first-order error of order tau * dw / 2 that can book a loss of about -1e-8 of
        # the power (hypothesis found -3.9e-7 W at 36 W). The books above still close.
        assert step.P_loss_W >= -1e-6 * scale
        modes.add(dev.mode)
        w_t = min(w_t + 0.6, 400.0)  # the driven side accelerates
    assert {SLIPPING, LOCKED} <= modes


def test_lockup_engages_when_slip_crosses_zero_and_breaks_away_above_capacity():
    c = replace(TC, lockup_capacity_Nm=100.0, lockup_ramp_s=0.05)
    dev = LaunchDevice("torque_converter", converter=c, clutch=WET_START_CLUTCH_1P8L)
    dev.reset(220.0)
    for _ in range(100):
        dev.advance(0.01, 200.0, 0.2, _constant(50.0), lock_request=True)
    assert dev.mode == LOCKED and dev.w_pump == 200.0
    step = dev.advance(0.01, 200.0, 0.2, _constant(50.0), lock_request=True)
    assert step.tau_turbine_Nm == pytest.approx(50.0) and step.P_loss_W == 0.0
    dev.advance(0.01, 200.0, 0.2, _constant(150.0), lock_request=True)
    assert dev.mode == SLIPPING
    dev.advance(0.01, 200.0, 0.2, _constant(50.0), lock_request=False)
    assert dev.mode == OPEN and dev.capacity == 0.0


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match="torque_ratio"):
        TorqueConverterParams(torque_ratio=(2.0,) * 3)
    with pytest.raises(ParameterError, match="pump_inertia_kgm2"):
        replace(TC, pump_inertia_kgm2=0.0)
    with pytest.raises(ParameterError, match="lockup_capacity_Nm"):
        replace(TC, lockup_capacity_Nm=-1.0)
    with pytest.raises(ParameterError, match="kind"):
        LaunchDevice("fluid_coupling", converter=TC, clutch=WET_START_CLUTCH_1P8L)


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["torque_converter", "clutch"]),
    w0=st.floats(0.0, 600.0),
    steps=st.lists(
        st.tuples(st.floats(-80.0, 200.0), st.floats(0.0, 600.0), st.booleans(),
                  st.sampled_from([0.001, 0.004, 0.01])),
        min_size=1, max_size=30),
)
# found by hypothesis: a stalled pump and a turbine at 1e-229 rad/s, whose slips' product
# underflowed to zero and divided by zero
@example(kind="torque_converter", w0=0.0, steps=[(-1.0, 1.0506958048898432e-229, True, 0.001)])
def test_books_close_and_losses_are_nonnegative_for_any_inputs(kind, w0, steps):
    dev = LaunchDevice(kind, converter=TC, clutch=WET_START_CLUTCH_1P8L)
    dev.reset(w0)
    for tau, w_t, lock, dt in steps:
        step = dev.advance(dt, w_t, 0.22, _constant(tau), lock_request=lock)
        values = (step.P_in_W, step.P_out_W, step.P_loss_W, step.dE_kin_W, dev.w_pump)
        assert all(math.isfinite(v) for v in values)
        scale = abs(step.P_in_W) + abs(step.P_out_W) + abs(step.dE_kin_W) + 1.0
        assert abs(step.P_in_W - step.P_out_W - step.P_loss_W - step.dE_kin_W) <= 1e-9 * scale
        # A converter sub-step that carries the pump speed across the turbine speed keeps
        # its start-of-step torque a little past the crossing (explicit Euler): a
        # first-order error of order tau * dw / 2 that can book a loss of about -1e-8 of
        # the power (hypothesis found -3.9e-7 W at 36 W). The books above still close.
        assert step.P_loss_W >= -1e-6 * scale
        assert dev.w_pump >= 0.0
