"""Specification of the CVT controller: efficient line, limits, clamping safety factor."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvt_fmu.controller import (
    COMPACT_CAR_CONTROLLER,
    CVTController,
    converter_torque_ratio_estimate,
    demanded_power_W,
)
from cvt_fmu.engine import (
    ENGINE_1P8L_SI,
    bsfc_kg_J,
    full_load_power_W,
    full_load_torque_Nm,
    min_bsfc_speed_rad_s,
)
from cvt_fmu.errors import InputError, ParameterError
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    capacity_mu,
    clamping_force_for_torque_N,
    primary_force_to_hold_N,
    radii_from_ratio,
)

P = COMPACT_CAR_CONTROLLER
VAR = P.variator
LAUNCH_RATIO = VAR.ratio_geom_max


def inputs(**changes) -> dict[str, float]:
    """Lock-up closed, primary at 250 rad/s, ratio 0.9; override with keywords.

    The vehicle speed 0.5 m/s is below the launch speed: the ratio target is the
    underdrive stop, where the command starts, so the command does not move and no
    shift inertia enters the clamping. Ratio tests pass ``v=20``.
    """
    u = {"throttle": 0.3, "v": 0.5, "w_primary": 250.0, "w_secondary": 250.0 / 0.9,
         "w_engine": 250.0, "tau_engine": 80.0, "ratio": 0.9}
    u.update(changes)
    return u


def step(controller: CVTController, **changes) -> dict[str, float]:
    return controller.advance(0.0, 0.01, inputs(**changes))


def settle(controller: CVTController, seconds: float = 10.0, **changes) -> dict[str, float]:
    """Step with the measured ratio equal to the command (an ideal variator)."""
    y = controller.outputs()
    for _ in range(round(seconds / 0.01)):
        y = controller.advance(0.0, 0.01, inputs(**{"ratio": y["ratio_target"], **changes}))
    return y


# -- clamping ------------------------------------------------------------------------
def test_secondary_force_is_safety_factor_times_slip_limit_force():
    y = step(CVTController(), tau_engine=120.0)
    f_slip = clamping_force_for_torque_N(120.0, 0.9, VAR)
    assert y["F_s"] == pytest.approx(1.3 * f_slip, rel=1e-12)
    # and that force really carries 1.3 x the torque before gross slip
    r_p, _ = radii_from_ratio(0.9, VAR)
    capacity = torque_capacity_Nm(y["F_s"], r_p, capacity_mu(VAR.friction_law),
                                  VAR.half_sheave_angle_rad)
    assert capacity >= 1.3 * 120.0 * (1 - 1e-9)


def test_secondary_force_is_proportional_to_the_estimated_torque():
    c = CVTController()
    f = [step(c, tau_engine=t)["F_s"] for t in (60.0, 120.0, 150.0)]
    assert f[1] == pytest.approx(2 * f[0], rel=1e-12)
    assert f[2] == pytest.approx(2.5 * f[0], rel=1e-12)
    c2 = CVTController(replace(P, safety_factor=1.5))
    assert step(c2, tau_engine=120.0)["F_s"] == pytest.approx(f[1] * 1.5 / 1.3, rel=1e-12)


def test_secondary_force_respects_its_minimum_and_maximum():
    c = CVTController()
    for tau in (0.0, 5.0, -5.0):
        assert step(c, tau_engine=tau)["F_s"] == P.F_s_min_N
    assert step(c, tau_engine=2000.0, ratio=2.4)["F_s"] == P.F_s_max_N


def test_engine_braking_torque_is_clamped_like_drive_torque():
    c = CVTController()
    assert step(c, tau_engine=-100.0)["F_s"] == pytest.approx(step(c, tau_engine=100.0)["F_s"])


def test_converter_multiplication_raises_the_clamping_while_unlocked():
    conv = ENGINE_1P8L_SI.converter
    tr = float(np.interp(0.3, conv.speed_ratio, conv.torque_ratio))
    assert tr > 1.3
    assert converter_torque_ratio_estimate(60.0, 200.0, ENGINE_1P8L_SI) == pytest.approx(tr)
    # turbine (primary) at 0.3 x engine speed, belt not slipping (ratio x w_s = w_p)
    y = step(CVTController(), tau_engine=100.0, w_engine=200.0, w_primary=60.0,
             w_secondary=60.0 / 0.9)
    assert y["tau_primary_estimate"] == pytest.approx(100.0 * tr)
    assert y["F_s"] == pytest.approx(1.3 * clamping_force_for_torque_N(100.0 * tr, 0.9, VAR))
    # stall multiplies by the stall torque ratio, locked by 1, a start clutch by 1
    assert converter_torque_ratio_estimate(0.0, 200.0, ENGINE_1P8L_SI) == conv.torque_ratio[0]
    assert converter_torque_ratio_estimate(200.0, 200.0, ENGINE_1P8L_SI) == 1.0
    clutch = replace(ENGINE_1P8L_SI, launch_device="clutch")
    assert converter_torque_ratio_estimate(0.0, 200.0, clutch) == 1.0


def test_a_slipping_belt_does_not_hide_the_converter_multiplication():
    # primary spinning with the engine (belt slipping) while the car stands still:
    # the turbine speed is taken as ratio x w_secondary = 0, i.e. stall
    conv = ENGINE_1P8L_SI.converter
    y = step(CVTController(), tau_engine=20.0, w_engine=80.0, w_primary=78.0,
             w_secondary=0.0, v=0.0, ratio=2.4)
    assert y["tau_primary_estimate"] == pytest.approx(20.0 * conv.torque_ratio[0])


def test_clamping_covers_the_inertia_torque_of_a_commanded_shift():
    c = CVTController()
    w_s = 300.0
    y = step(c, w_secondary=w_s, throttle=0.0, tau_engine=50.0, v=20.0)  # target far below 2.4
    rate = P.ratio_rate_max_per_s
    assert y["ratio_target"] == pytest.approx(LAUNCH_RATIO - rate * 0.01)
    j_side = (VAR.J_primary_kgm2 + ENGINE_1P8L_SI.crank_inertia_kgm2
              + ENGINE_1P8L_SI.converter.pump_inertia_kgm2
              + ENGINE_1P8L_SI.converter.turbine_inertia_kgm2)
    assert y["tau_primary_estimate"] == pytest.approx(50.0 + j_side * rate * w_s)


# -- ratio ---------------------------------------------------------------------------
def test_ratio_target_puts_the_engine_on_the_min_bsfc_line():
    for throttle in (0.2, 0.35, 0.5):
        y = settle(CVTController(), throttle=throttle, w_secondary=200.0, v=20.0)
        power = demanded_power_W(throttle, ENGINE_1P8L_SI)
        w_line = min_bsfc_speed_rad_s(power, ENGINE_1P8L_SI)
        assert y["w_primary_target"] == pytest.approx(w_line, rel=1e-4)  # filter settled
        assert y["ratio_target"] * 200.0 == pytest.approx(w_line, rel=1e-4)
        # the physics of the line: at the same power, +-15 % speed burns more fuel
        bsfc = {k: float(bsfc_kg_J(w_line * k, power / (w_line * k), ENGINE_1P8L_SI))
                for k in (0.85, 1.0, 1.15)}
        assert bsfc[1.0] <= bsfc[0.85] and bsfc[1.0] <= bsfc[1.15]


def test_engine_speed_target_follows_the_pedal_through_a_first_order_filter():
    c = CVTController()
    w0 = ENGINE_1P8L_SI.min_line_speed_rad_s
    w_line = min_bsfc_speed_rad_s(demanded_power_W(0.5, ENGINE_1P8L_SI), ENGINE_1P8L_SI)
    n = round(P.target_filter_s / 0.01)
    for _ in range(n):
        y = step(c, throttle=0.5)
    expected = w_line + (w0 - w_line) * (1 - 0.01 / (P.target_filter_s + 0.01)) ** n
    assert y["w_primary_target"] == pytest.approx(expected, rel=1e-9)
    assert (y["w_primary_target"] - w0) / (w_line - w0) == pytest.approx(1 - math.exp(-1),
                                                                        abs=0.01)


def test_demanded_power_spans_the_engine_map():
    w = np.linspace(ENGINE_1P8L_SI.idle_speed_rad_s, ENGINE_1P8L_SI.max_speed_rad_s, 2000)
    p_max = float(np.max(full_load_power_W(w, ENGINE_1P8L_SI)))
    assert demanded_power_W(1.0, ENGINE_1P8L_SI) == pytest.approx(p_max, rel=1e-3)
    assert demanded_power_W(0.0, ENGINE_1P8L_SI) == 0.0
    y = settle(CVTController(), throttle=1.0, w_secondary=400.0, v=20.0)
    w = y["w_primary_target"]  # full throttle: the speed of maximum power
    assert full_load_torque_Nm(w, ENGINE_1P8L_SI) * w == pytest.approx(p_max, rel=0.01)


def test_ratio_target_stays_within_the_variator_limits_and_rate():
    assert settle(CVTController(), w_secondary=5.0, v=20.0)["ratio_target"] == VAR.ratio_geom_max
    assert settle(CVTController(), throttle=0.0, w_secondary=1500.0,
                  v=20.0)["ratio_target"] == VAR.ratio_geom_min
    c = CVTController()
    settle(c, throttle=0.0, w_secondary=1500.0, v=20.0)
    assert settle(c, v=0.5, seconds=3.0)["ratio_target"] == VAR.ratio_geom_max  # launch
    c = CVTController()
    targets = [step(c, throttle=0.0, w_secondary=1500.0, v=20.0)["ratio_target"]
               for _ in range(100)]
    assert np.max(np.abs(np.diff(targets))) <= P.ratio_rate_max_per_s * 0.01 * (1 + 1e-9)


def test_primary_force_is_the_hold_force_when_on_target():
    c = CVTController()
    y = settle(c, w_secondary=250.0, v=20.0)
    hold = primary_force_to_hold_N(y["ratio_target"], 80.0, y["F_s"], VAR)
    integral = c.get_state()[0]
    # the hold force, corrected only by what the integral learned while settling
    assert abs(integral) < 0.01 * hold
    assert y["F_p"] - hold == pytest.approx(-integral, rel=0.2)


def test_primary_force_falls_to_downshift_and_rises_to_upshift():
    c = CVTController()
    y = settle(c, w_secondary=250.0, v=20.0)
    target, state = y["ratio_target"], c.get_state()
    forces = {}
    for offset in (-0.05, 0.0, 0.05):
        c.set_state(state)
        forces[offset] = step(c, w_secondary=250.0, v=20.0, ratio=target + offset)["F_p"]
        hold = primary_force_to_hold_N(target + offset, 80.0, c.outputs()["F_s"], VAR)
        forces[offset] -= hold  # relative to the hold force at the measured ratio
    assert forces[-0.05] < forces[0.0] < forces[0.05]  # ratio low: less force, downshift


def test_integral_removes_only_small_steady_ratio_errors():
    c = CVTController()
    settle(c, w_secondary=250.0, v=20.0)
    base = c.get_state()[0]
    y = c.outputs()
    for _ in range(100):  # 1 s with a 0.05 error: the integral moves
        y = step(c, w_secondary=250.0, v=20.0, ratio=y["ratio_target"] - 0.05)
    assert c.get_state()[0] - base > 0.0
    c = CVTController()
    settle(c, w_secondary=250.0, v=20.0)
    for _ in range(100):  # a large error (a shift in progress) decays the integral
        y = step(c, w_secondary=250.0, v=20.0, ratio=y["ratio_target"] - 0.5)
    assert abs(c.get_state()[0]) <= abs(base) + 1e-9


def test_on_the_underdrive_stop_the_primary_presses_below_the_hold_force():
    c = CVTController()
    y = step(c, ratio=LAUNCH_RATIO)
    hold = primary_force_to_hold_N(LAUNCH_RATIO, 80.0, y["F_s"], VAR)
    assert y["ratio_target"] == LAUNCH_RATIO
    assert y["F_p"] <= (1 - P.end_stop_margin) * hold + 1e-9


def test_standstill_gives_finite_commands_ready_for_launch():
    c = CVTController()
    zeros = {k: 0.0 for k in inputs()}
    y0 = c.outputs()
    y = c.advance(0.0, 0.01, zeros)
    for out in (y0, y):
        assert all(math.isfinite(x) for x in out.values())
        assert out["ratio_target"] == VAR.ratio_geom_max
        assert out["F_s"] == P.F_s_min_N
    for _ in range(1000):
        y = c.advance(0.0, 0.01, zeros)
    assert c.get_state()[0] == 0.0  # no integration at rest


@settings(max_examples=200, deadline=None)
@given(
    throttle=st.floats(0.0, 1.0), v=st.floats(-1.0, 60.0), w_p=st.floats(0.0, 700.0),
    w_s=st.floats(0.0, 1500.0), w_e=st.floats(0.0, 700.0), tau=st.floats(-100.0, 400.0),
    ratio=st.floats(-5.0, 5.0),
)
def test_commands_are_finite_and_within_limits_for_any_input(throttle, v, w_p, w_s, w_e,
                                                             tau, ratio):
    u = {"throttle": throttle, "v": v, "w_primary": w_p, "w_secondary": w_s,
         "w_engine": w_e, "tau_engine": tau, "ratio": ratio}
    y = CVTController().advance(0.0, 0.01, CVTController.check_inputs(u))
    assert all(math.isfinite(x) for x in y.values())
    assert VAR.ratio_geom_min <= y["ratio_target"] <= VAR.ratio_geom_max
    assert P.F_s_min_N <= y["F_s"] <= P.F_s_max_N
    assert P.F_p_min_N <= y["F_p"] <= P.F_p_max_N


def test_state_round_trip_is_deterministic():
    c = CVTController()
    for _ in range(30):
        step(c, ratio=0.8, w_secondary=250.0, v=20.0)
    s = c.get_state()
    a = step(c, ratio=0.85, w_secondary=250.0, v=20.0)
    c.set_state(s)
    assert step(c, ratio=0.85, w_secondary=250.0, v=20.0) == a


def test_bad_inputs_and_parameters_name_themselves():
    with pytest.raises(InputError, match=r"throttle = 1\.2 1 is outside.*\[0, 1\]"):
        CVTController.check_inputs(inputs(throttle=1.2))
    with pytest.raises(InputError, match="tau_engine"):
        CVTController.check_inputs(inputs(tau_engine=float("inf")))
    with pytest.raises(ParameterError, match=r"safety_factor = 0\.9"):
        replace(P, safety_factor=0.9)
    with pytest.raises(ParameterError, match="F_s_min_N"):
        replace(P, F_s_min_N=50000.0)


# -- closed loop: driver, engine, controller, belt variator, vehicle ------------------
def closed_loop_ramp(dt: float = 0.01) -> dict[str, np.ndarray]:
    """The demo's connections in process (Jacobi, one-step delay), ramp-and-hold trace."""
    from cvt_fmu.driver import Driver
    from cvt_fmu.engine import Engine
    from cvt_fmu.variator import COMPACT_CAR_PUSH_BELT, BeltVariator
    from cvt_fmu.vehicle import COROLLA_2016_LE_CVT, Vehicle

    def trace(t):
        return float(np.interp(t, [0, 2, 12, 32, 40, 45], [0, 0, 50 / 3.6, 50 / 3.6, 0, 0]))

    eng, cvt = Engine(ENGINE_1P8L_SI), BeltVariator(COMPACT_CAR_PUSH_BELT)
    veh, drv, ctl = Vehicle(COROLLA_2016_LE_CVT), Driver(), CVTController()
    ye, yc, yv, yd, yk = eng.outputs(), cvt.outputs(), veh.outputs(), drv.outputs(), ctl.outputs()
    rows = []
    for k in range(round(45.0 / dt)):
        t = k * dt
        ud = {"v_ref": trace(t), "v": yv["v"]}
        ue = {"throttle": yd["throttle"], "w_out": yc["w_in"]}
        uk = {"throttle": yd["throttle"], "v": yv["v"], "w_primary": yc["w_in"],
              "w_secondary": yv["w_in"], "w_engine": ye["w_engine"],
              "tau_engine": ye["tau_engine"], "ratio": yc["ratio"]}
        uc = {"tau_in": ye["tau_out"], "w_out": yv["w_in"], "F_p": yk["F_p"],
              "F_s": yk["F_s"], "J_in_extra": ye["J_coupled"]}
        uv = {"tau_in": yc["tau_out"], "brake": yd["brake"], "grade": 0.0}
        for model, u in ((drv, ud), (eng, ue), (ctl, uk), (cvt, uc), (veh, uv)):
            model.check_inputs(u)
        yd, ye = drv.advance(t, dt, ud), eng.advance(t, dt, ue)
        yk, yc, yv = ctl.advance(t, dt, uk), cvt.advance(t, dt, uc), veh.advance(t, dt, uv)
        rows.append((t + dt, trace(t + dt), yv["v"], yc["slip"], yc["ratio"],
                     yk["ratio_target"], yk["F_s"], ye["w_engine"]))
    r = np.array(rows)
    return {k: r[:, i] for i, k in enumerate(
        ("t", "v_ref", "v", "slip", "ratio", "ratio_target", "F_s", "w_engine"))}


def test_closed_loop_follows_the_trace_without_gross_slip():
    r = closed_loop_ramp()
    assert np.abs(r["v"] - r["v_ref"]).max() * 3.6 < 2.0
    moving = r["v"] > 1.0
    assert np.abs(r["slip"][moving]).max() < 0.25  # no gross slip (1 = belt spinning)
    cruise = (r["t"] > 20) & (r["t"] < 32)
    # on the hold the ratio sits on its command and the engine on the efficient line
    assert np.abs(r["ratio"][cruise] - r["ratio_target"][cruise]).max() < 0.02
    assert np.all(r["w_engine"][cruise] < 2000 * math.pi / 30)
    assert all(np.all(np.isfinite(v)) for v in r.values())


# -- the compiled step against the controller's definition in Python --------------------
def reference_step(p, state, u, dt):
    """The step of the module docstring, written with the public helpers of
    cvt_fmu.variator and cvt_fmu.engine; returns the new state (as get_state)."""
    from cvt_fmu.variator import shift_flow_available_m3_s, shift_rate_limits_per_s

    var, eng = p.variator, p.engine
    integral, cmd_prev, w_target, f_p_prev, f_s_prev = state[:5]
    i_min, i_max = var.ratio_geom_min, var.ratio_geom_max
    w_line = min_bsfc_speed_rad_s(demanded_power_W(u["throttle"], eng), eng)
    w_target += dt / (p.target_filter_s + dt) * (w_line - w_target)
    target = (i_max if u["v"] < p.launch_speed_m_s or u["w_secondary"] <= 0.0
              else min(max(w_target / u["w_secondary"], i_min), i_max))
    rate = p.ratio_rate_max_per_s * dt
    cmd = cmd_prev + min(rate, max(-rate, target - cmd_prev))
    ratio = min(max(u["ratio"], i_min), i_max)
    # torque estimates: converter multiplication, and the commanded shift's inertia torque
    w_p, w_e, w_s, tau_e = u["w_primary"], u["w_engine"], u["w_secondary"], u["tau_engine"]
    w_turbine_low = min(abs(w_p), ratio * abs(w_s))
    tau_shaft = tau_e * converter_torque_ratio_estimate(abs(w_p), w_e, eng)
    tau_bound = abs(tau_e) * converter_torque_ratio_estimate(w_turbine_low, w_e, eng)
    j_side = var.J_primary_kgm2
    if w_e > 1.0 and w_turbine_low >= 0.98 * w_e:
        j_side += eng.crank_inertia_kgm2 + (
            eng.converter.pump_inertia_kgm2 + eng.converter.turbine_inertia_kgm2
            if eng.launch_device == "torque_converter" else 0.0)
    tau_est = tau_bound + j_side * abs((cmd - cmd_prev) / dt * w_s)
    f_s = min(max(p.F_s_min_N, p.safety_factor * clamping_force_for_torque_N(
        abs(tau_est), ratio, var)), p.F_s_max_N)
    # the ratio one step ahead under the previous forces, within the flow's rate limits
    k = var.shift_coefficient_per_N_rad
    hold = primary_force_to_hold_N(ratio, tau_shaft, f_s_prev, var)
    shift = -k * abs(w_p) * dt * (f_p_prev - hold)
    up, down = shift_rate_limits_per_s(
        ratio, shift_flow_available_m3_s(abs(w_p), f_p_prev, f_s_prev, var), var)
    ratio = min(max(ratio + min(max(shift, -up * dt), down * dt), i_min), i_max)
    f_hold = primary_force_to_hold_N(ratio, tau_shaft, f_s, var)
    error = cmd - ratio
    gain = 1.0 / (p.shift_time_constant_s * k * max(abs(w_p), p.shift_speed_floor_rad_s))
    f_p_raw = f_hold - gain * error - integral
    if cmd >= i_max:
        f_p_raw = min(f_p_raw, (1.0 - p.end_stop_margin) * f_hold)
    elif cmd <= i_min:
        f_p_raw = max(f_p_raw, (1.0 + p.end_stop_margin) * f_hold)
    r_p, _ = radii_from_ratio(ratio, var)
    f_slip_p = abs(tau_shaft) / torque_capacity_Nm(1.0, r_p, capacity_mu(var.friction_law),
                                                   var.half_sheave_angle_rad)
    f_p = min(max(f_p_raw, min(max(p.F_p_min_N, f_slip_p), p.F_p_max_N)), p.F_p_max_N)
    wind_up = ((error > 0.0 and (f_p_raw < f_p or (cmd >= i_max and ratio >= i_max - 1e-3)))
               or (error < 0.0 and (f_p_raw > f_p or (cmd <= i_min and ratio <= i_min + 1e-3))))
    near = abs(error) < p.integral_band
    if near and u["v"] >= p.launch_speed_m_s and not wind_up:
        lim = p.integral_limit_N
        integral = min(lim, max(-lim, integral + gain * error * dt / p.integral_time_s))
    elif not near:
        integral -= integral * dt / (p.integral_time_s + dt)
    return np.array([integral, cmd, w_target, f_p, f_s, cmd, w_target, tau_est])


def random_inputs(rng):
    w_s = rng.uniform(0.0, 900.0)
    ratio = rng.uniform(0.3, 2.6)
    w_e = rng.uniform(0.0, 650.0)
    w_p = min(ratio * w_s, 650.0) if rng.random() < 0.7 else rng.uniform(0.0, w_e + 1.0)
    tau = rng.uniform(-60.0, 180.0) if rng.random() < 0.8 else rng.uniform(-5.0, 5.0)
    return {"throttle": rng.uniform(0.0, 1.0), "v": rng.choice([0.3, 1.05, 5.0, 25.0]),
            "w_primary": w_p, "w_secondary": w_s, "w_engine": max(w_e, w_p),
            "tau_engine": tau, "ratio": ratio}


def assert_step_matches_reference(params, n_states=6, n_inputs=25, seed=3):
    rng = np.random.default_rng(seed)
    c = CVTController(params)
    to_overdrive = {"throttle": 0.0, "v": 25.0, "w_primary": 300.0, "w_secondary": 900.0,
                    "w_engine": 300.0, "tau_engine": 20.0, "ratio": 0.5}
    for n in range(n_states):  # states a run reaches: the underdrive stop (reset), the
        # overdrive stop, and states after random steps
        for _ in range(150 if n == 1 else rng.integers(0, 40)):
            c.advance(0.0, 0.01, to_overdrive if n == 1 else random_inputs(rng))
        state = c.get_state()
        for j in range(n_inputs):
            u, dt = random_inputs(rng), rng.choice([0.005, 0.01, 0.02])
            if j % 2:  # the ratio near its command: end stops, integral, wind-up cases
                u["ratio"] = state[1] + rng.normal(0.0, 0.02)
            c.set_state(state)
            c.advance(0.0, dt, u)
            np.testing.assert_allclose(c.get_state(), reference_step(params, state, u, dt),
                                       rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("case", ["belt", "chain", "start clutch"])
def test_compiled_step_is_the_step_of_the_definition(case):
    from cvt_fmu.variator import COMPACT_CAR_CHAIN

    params = {"belt": P, "chain": replace(P, variator=COMPACT_CAR_CHAIN),
              "start clutch": replace(P, engine=replace(ENGINE_1P8L_SI,
                                                        launch_device="clutch"))}[case]
    assert_step_matches_reference(params)


def test_compiled_step_is_the_step_of_the_definition_without_a_map(monkeypatch):
    import cvt_fmu.variator as variator

    params = replace(P, variator=replace(VAR, drag_torque_Nm=0.234))  # not yet cached
    monkeypatch.setattr(variator, "_shipped_map_cached", lambda kind: None)
    try:
        assert_step_matches_reference(params, n_states=3)
    finally:
        variator._helper_arrays.cache_clear()
