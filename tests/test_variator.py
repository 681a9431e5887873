"""Specification of the reduced-order variators (cvt_fmu.variator)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvt_fmu import friction
from cvt_fmu.errors import InputError, ParameterError
from cvt_fmu.geometry import open_belt_length_m
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    COMPACT_CAR_CHAIN,
    COMPACT_CAR_PUSH_BELT,
    PRESETS,
    TABLE_5_1_CHAIN,
    BeltVariator,
    ChainVariator,
    ThrustRatioMap,
    capacity_mu,
    clamping_force_for_torque_N,
    gross_slip_mu,
    preset,
    primary_force_to_hold_N,
    radii_from_ratio,
    shift_flow_available_m3_s,
    shift_rate_limits_per_s,
    shipped_map,
    thrust_ratio_literature,
    traction_coefficient,
)

BELT = COMPACT_CAR_PUSH_BELT


# -- geometry --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(PRESETS))
@pytest.mark.parametrize("ratio", [0.45, 0.8, 1.0, 1.7, 2.3])
def test_radii_keep_the_belt_length_and_the_ratio(name, ratio):
    p = PRESETS[name]
    r_p, r_s = radii_from_ratio(ratio, p)
    assert r_s / r_p == pytest.approx(ratio, rel=1e-12)
    assert open_belt_length_m(r_p, r_s, p.centre_distance_m) == pytest.approx(
        p.belt_length_m, rel=1e-12
    )


def test_unit_ratio_radius_is_the_analytic_one():
    # at r_p = r_s = r the length is 2 a + 2 pi r
    r_p, r_s = radii_from_ratio(1.0, BELT)
    expected = (BELT.belt_length_m - 2 * BELT.centre_distance_m) / (2 * math.pi)
    assert r_p == r_s == pytest.approx(expected)


def test_compact_belt_geometry_is_that_of_a_production_unit():
    r_p_low, _ = radii_from_ratio(BELT.ratio_geom_max, BELT)
    _, r_s_od = radii_from_ratio(BELT.ratio_geom_min, BELT)
    assert r_p_low == pytest.approx(0.030)
    assert 0.028 < r_s_od < 0.032  # the smallest radius is about the same at both stops
    assert math.degrees(BELT.half_sheave_angle_rad) == pytest.approx(11.0)
    assert 0.155 <= BELT.centre_distance_m <= 0.171


def test_presets_are_found_by_name_and_a_wrong_name_lists_them():
    assert preset("TABLE_5_1_CHAIN") is TABLE_5_1_CHAIN
    with pytest.raises(ParameterError, match="COMPACT_CAR_CHAIN"):
        preset("nope")


@pytest.mark.parametrize(
    "field, value",
    [("half_sheave_angle_rad", -0.1), ("friction_model", 5), ("pump_efficiency", 0.0),
     ("belt_length_m", 0.2), ("ratio_geom_min", 1.5), ("fidelity", 2)],
)
def test_bad_parameters_are_refused_with_their_name(field, value):
    with pytest.raises(ParameterError, match=field):
        dataclasses.replace(BELT, **{field: value})


def test_a_belt_too_long_for_the_centre_distance_is_refused():
    with pytest.raises(ParameterError, match="overlap"):
        dataclasses.replace(BELT, belt_length_m=1.0)


# -- capacity and thrust ratio ----------------------------------------------------------------
def test_capacity_mu_is_the_peak_of_the_law():
    assert capacity_mu(friction.TABLE_5_3_CASE_1) == pytest.approx(0.25)
    law = friction.APPENDIX_A_BELT_MODEL_2
    v = np.linspace(0.0, 1.0, 200001)
    assert capacity_mu(law) == pytest.approx(law.mu(v).max(), rel=1e-4)
    assert capacity_mu(law) > law.mu0  # the stiction peak
    # Stribeck and LuGre peak at zero slip, not where the viscous term has grown
    assert capacity_mu(friction.LUGRE_DEFAULT) == pytest.approx(friction.LUGRE_DEFAULT.mu_s)
    assert capacity_mu(friction.TABLE_5_3_CASE_3) == pytest.approx(0.25 + 0.1, rel=1e-4)


def test_clamping_force_at_the_limit_gives_capacity_equal_to_the_torque():
    for ratio in (0.5, 1.0, 2.0):
        f_s = clamping_force_for_torque_N(150.0, ratio, BELT)
        r_p, _ = radii_from_ratio(ratio, BELT)
        mu = gross_slip_mu(BELT.friction_law)
        t_s = torque_capacity_Nm(f_s, r_p, mu, BELT.half_sheave_angle_rad)
        f_p = primary_force_to_hold_N(ratio, 150.0, f_s, BELT)
        t_p = torque_capacity_Nm(f_p, r_p, mu, BELT.half_sheave_angle_rad)
        assert min(t_s, t_p) == pytest.approx(150.0, rel=1e-9)


def test_production_clamping_forces_are_tens_of_kilonewtons_at_full_torque():
    # a 1.8 l engine's 170 N.m in low needs about 25-35 kN on the secondary (published
    # push-belt clamping levels at a traction coefficient near 0.09)
    f_s = clamping_force_for_torque_N(170.0, BELT.ratio_geom_max, BELT)
    assert 25e3 < f_s < 35e3


def test_thrust_ratio_trends():
    # no load: below 1 in underdrive, 1 at unit ratio, above 1 in overdrive
    assert thrust_ratio_literature(2.4, 0.0) < 1.0
    assert thrust_ratio_literature(1.0, 0.0) == pytest.approx(1.0)
    assert thrust_ratio_literature(0.41, 0.0) > 1.0
    # torque raises it strongly in underdrive, weakly (or not) in overdrive
    rise_low = thrust_ratio_literature(2.4, 1.0) - thrust_ratio_literature(2.4, 0.0)
    rise_od = thrust_ratio_literature(0.41, 1.0) - thrust_ratio_literature(0.41, 0.0)
    assert rise_low > 0.5 > abs(rise_od)


def test_holding_force_is_the_thrust_ratio_times_the_secondary_force():
    f_s = 20e3
    r_p, _ = radii_from_ratio(1.0, BELT)
    t_max = torque_capacity_Nm(f_s, r_p, capacity_mu(BELT.friction_law), BELT.half_sheave_angle_rad)
    f_p = primary_force_to_hold_N(1.0, 0.5 * t_max, f_s, BELT)
    assert f_p == pytest.approx(thrust_ratio_literature(1.0, 0.5) * f_s)


def test_chain_preset_has_its_own_parameters():
    assert COMPACT_CAR_CHAIN.kind == "chain"
    assert COMPACT_CAR_CHAIN.link_pitch_m > 0
    assert COMPACT_CAR_CHAIN != dataclasses.replace(COMPACT_CAR_CHAIN, link_pitch_m=0.01)


# -- the traction curve is the friction module's law --------------------------------------
@pytest.mark.parametrize("law_index", [0, 1, 2, 3])
@pytest.mark.parametrize("laws", [BELT.friction_laws, TABLE_5_1_CHAIN.friction_laws])
def test_reduced_traction_curve_is_the_friction_law(laws, law_index):
    law = laws[law_index]
    lam = 1000.0
    for v in (-0.7, -0.02, -1e-4, 0.0, 3e-4, 0.004, 0.05, 0.3, 2.0):
        m, dm = traction_coefficient(law, v, lam)
        assert m == pytest.approx(float(friction.signed_mu(law, v, lam)), rel=1e-12, abs=1e-15)
        if v != 0.0:
            expected = float(friction.signed_mu_derivative(law, v, lam))
            assert dm == pytest.approx(expected, rel=1e-10, abs=1e-12)


# -- stepping ---------------------------------------------------------------------------------
DT = 0.01


def hold_inputs(ratio, tau, w_out, *, safety=1.3, J_x=0.15, params=BELT):
    """Inputs that hold ``ratio`` with the secondary clamped ``safety`` over the slip limit."""
    f_s = safety * clamping_force_for_torque_N(tau, ratio, params)
    f_p = primary_force_to_hold_N(ratio, tau, f_s, params)
    return dict(tau_in=tau, w_out=w_out, F_p=f_p, F_s=f_s, J_in_extra=J_x)


def run(model, inputs_seq, dt=DT):
    return [model.advance(k * dt, dt, u) for k, u in enumerate(inputs_seq)]


def energy_residuals(model, inputs_seq, dt=DT):
    """Relative residual of P_in = P_out + P_loss + dE_kin/dt at every step."""
    p = model.params
    u0 = inputs_seq[0]
    e_prev = 0.5 * (p.J_primary_kgm2 + u0["J_in_extra"]) * model.w_in_end_rad_s**2 + (
        0.5 * p.J_secondary_kgm2 * u0["w_out"] ** 2
    )
    out = []
    for k, u in enumerate(inputs_seq):
        y = model.advance(k * dt, dt, u)
        d_e = (y["E_kin"] - e_prev) / dt
        scale = max(abs(y["P_in"]), abs(y["P_out"]), abs(d_e), abs(y["P_loss"]), 1e-3)
        out.append(abs(y["P_in"] - y["P_out"] - y["P_loss"] - d_e) / scale)
        e_prev = y["E_kin"]
    return np.array(out)


def launch_and_shift(params=BELT, n=300):
    """Drive-away: the secondary speeds up from rest, the primary force rises at step 150."""
    seq = []
    for k in range(n):
        ratio = params.ratio_geom_max
        u = hold_inputs(ratio, 100.0, min(0.5 * k, 100.0), params=params)
        if k > 150:
            u["F_p"] *= 1.1
        seq.append(u)
    return seq


@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_power_balance_closes_at_every_step(friction_model):
    params = dataclasses.replace(BELT, friction_model=friction_model)
    res = energy_residuals(BeltVariator(params), launch_and_shift(params))
    assert res.max() < 1e-6


def test_power_balance_closes_with_substeps_and_for_the_chain():
    params = dataclasses.replace(COMPACT_CAR_CHAIN, substeps=5)
    res = energy_residuals(ChainVariator(params), launch_and_shift(params))
    assert res.max() < 1e-6


def with_torque_loss(thrust_map, fraction):
    """The same map with a uniform torque loss of ``fraction`` of T_max."""
    return dataclasses.replace(thrust_map, torque_loss=np.full_like(thrust_map.thrust_ratio,
                                                                    fraction))


def test_a_maps_torque_loss_drags_the_primary_and_the_books_still_close():
    shipped = shipped_map(BELT.map_name)
    lossy = with_torque_loss(shipped, 0.1)
    seq = [hold_inputs(1.0, 80.0, 150.0)] * 200
    plain, dragged = (run(BeltVariator(BELT, thrust_map=m, ratio_geom_start=1.0), seq)[-1]
                      for m in (shipped, lossy))
    # the belt carries 0.1 T_max less (less the preset's c_T share of it), so the output
    # loses that times the ratio, and the mechanical loss books it at the primary speed
    u = seq[0]
    r_p, _ = radii_from_ratio(dragged["ratio_geom"], BELT)
    t_max = torque_capacity_Nm(u["F_s"], r_p, gross_slip_mu(BELT.friction_law),
                               BELT.half_sheave_angle_rad) * shipped.capacity(1.0, u["F_s"])
    lam = u["tau_in"] / t_max
    expected_loss = 0.1 * t_max * (1.0 - BELT.torque_loss_fraction) * dragged["ratio_geom"]
    assert plain["tau_out"] - dragged["tau_out"] == pytest.approx(expected_loss, rel=0.005)
    assert dragged["P_mech_loss"] - plain["P_mech_loss"] == pytest.approx(
        0.1 * t_max * dragged["w_in"], rel=0.03)
    assert 0.0 < lam < 1.0
    res = energy_residuals(BeltVariator(BELT, thrust_map=lossy), launch_and_shift())
    assert res.max() < 1e-6


def test_a_map_with_a_negative_torque_loss_is_refused():
    with pytest.raises(ParameterError, match="torque_loss"):
        with_torque_loss(shipped_map(BELT.map_name), -0.01)


def test_the_power_in_is_tau_in_times_w_in_and_losses_add_up():
    model = BeltVariator(BELT)
    for y, u in zip(run(model, launch_and_shift()), launch_and_shift(), strict=True):
        assert y["P_in"] == pytest.approx(u["tau_in"] * y["w_in"], rel=1e-12, abs=1e-9)
        total = y["P_slip"] + y["P_mech_loss"] + y["P_pump"]
        assert y["P_loss"] == pytest.approx(total, rel=1e-12, abs=1e-9)


def test_at_rest_with_nothing_applied_nothing_moves():
    model = BeltVariator(BELT)
    ys = run(model, [dict(tau_in=0.0, w_out=0.0, F_p=0.0, F_s=0.0, J_in_extra=0.0)] * 20)
    for y in ys:
        assert all(math.isfinite(v) for v in y.values())
        assert y["w_in"] == 0.0 and y["tau_out"] == 0.0 and y["P_loss"] == 0.0
        assert y["ratio_geom"] == BELT.ratio_geom_max


@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_standing_still_with_torque_applied_creeps_and_transmits(friction_model):
    # without drag, torque loss and pump the whole torque goes through at the geometric ratio
    params = dataclasses.replace(
        BELT, friction_model=friction_model, drag_torque_Nm=0.0, torque_loss_fraction=0.0,
        pump_displacement_m3_rev=0.0,
    )
    model = BeltVariator(params)
    ys = run(model, [hold_inputs(params.ratio_geom_max, 80.0, 0.0, params=params)] * 200)
    y = ys[-1]
    assert all(math.isfinite(v) for v in y.values())
    assert y["tau_out"] == pytest.approx(80.0 * params.ratio_geom_max, rel=1e-3)
    # micro-slip only: the primary creeps at a pitch speed far below gross slip
    assert 0.0 <= y["w_in"] * y["r_p"] < 0.2
    assert y["efficiency"] == 0.0 or y["efficiency"] < 1e-3


@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_transmitted_torque_never_exceeds_capacity(friction_model):
    params = dataclasses.replace(BELT, friction_model=friction_model)
    model = BeltVariator(params)
    # clamping for 60 N.m, 150 N.m applied: gross slip, the primary runs away
    seq = [dict(hold_inputs(1.0, 60.0, 50.0, safety=1.0, params=params), tau_in=150.0)] * 100
    ys = run(model, seq)
    for y in ys:
        belt_torque = y["tau_out"] * y["r_p"] / y["r_s"]  # w_out constant: no inertia torque
        assert abs(belt_torque) <= y["torque_capacity"] * (1 + 1e-12)
    assert ys[-1]["slip"] > 0.5  # macro-slip: most of what the belt carries is lost
    assert ys[-1]["P_slip"] > ys[-1]["P_out"]


@pytest.mark.parametrize("friction_model", [2, 3, 4])
def test_clamping_at_the_helper_limit_holds_a_belt_that_broke_away(friction_model):
    # laws with a stiction peak: the helper clamps for the kinetic level, so a belt
    # started in gross slip (primary 30 rad/s ahead) comes back to micro-slip
    params = dataclasses.replace(BELT, friction_model=friction_model)
    u = hold_inputs(1.0, 100.0, 150.0, safety=1.05, params=params)
    model = BeltVariator(params, ratio_geom_start=1.0, w_in_start_rad_s=180.0)
    ys = run(model, [u] * 200)
    assert ys[0]["slip"] > 0.1
    assert abs(ys[-1]["slip"]) < 0.01
    assert gross_slip_mu(params.friction_law) < capacity_mu(params.friction_law)


def slip_at_torque_ratio(lam, friction_model=1):
    params = dataclasses.replace(BELT, friction_model=friction_model)
    u = hold_inputs(1.0, 100.0, 150.0, safety=1.0, params=params)
    u["tau_in"] = lam * 100.0
    model = BeltVariator(params, ratio_geom_start=1.0, w_in_start_rad_s=150.0)
    ys = run(model, [u] * 100)
    return ys[-1]["slip"]


def test_micro_slip_grows_with_torque_and_turns_into_macro_slip_at_capacity():
    slips = [slip_at_torque_ratio(lam) for lam in (0.2, 0.5, 0.8, 0.95)]
    assert all(0 < s < 0.03 for s in slips)  # micro-slip: a few per cent at most
    assert np.all(np.diff(slips) > 0)
    assert slip_at_torque_ratio(1.2) > 0.3  # beyond capacity: gross slip


LOSSLESS = dataclasses.replace(BELT, drag_torque_Nm=0.0, drag_per_speed_Nm_s_rad=0.0,
                               torque_loss_fraction=0.0, pump_displacement_m3_rev=0.0,
                               lubrication_flow_m3_s=0.0)


@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_zero_slip_loses_nothing_in_slip(friction_model):
    # no torque, the primary at the kinematic speed w_out * ratio: nothing slides
    params = dataclasses.replace(LOSSLESS, friction_model=friction_model)
    u = hold_inputs(1.0, 0.0, 150.0, params=params)
    model = BeltVariator(params, ratio_geom_start=1.0, w_in_start_rad_s=150.0)
    for y in run(model, [u] * 50):
        assert y["slip"] == 0.0 and y["P_slip"] == 0.0


@pytest.mark.parametrize("lam", [0.05, 0.2, 0.5, 0.8])
def test_slip_loss_is_the_slip_fraction_of_the_power_and_vanishes_with_it(lam):
    """With no other loss and a steady state, P_slip = P_in s: what slides is lost."""
    u = hold_inputs(1.0, 100.0, 150.0, safety=1.0, params=LOSSLESS)
    u["tau_in"] = lam * 100.0
    model = BeltVariator(LOSSLESS, ratio_geom_start=1.0, w_in_start_rad_s=150.0)
    y = run(model, [u] * 300)[-1]
    assert 0.0 < y["slip"] < 0.03
    assert y["P_slip"] == pytest.approx(y["P_in"] * y["slip"], rel=2e-3)


@given(
    st.lists(
        st.tuples(
            st.floats(-400, 400), st.floats(-50, 700), st.floats(0, 1e5), st.floats(0, 1e5),
            st.floats(0, 0.5),
        ),
        min_size=1, max_size=40,
    ),
    st.sampled_from([1, 2, 3, 4]),
)
@settings(max_examples=60, deadline=None)
def test_any_input_sequence_keeps_ratio_in_limits_and_outputs_finite(seq, friction_model):
    params = dataclasses.replace(BELT, friction_model=friction_model)
    model = BeltVariator(params)
    for k, (tau, w_out, f_p, f_s, j_x) in enumerate(seq):
        y = model.advance(k * DT, DT, dict(tau_in=tau, w_out=w_out, F_p=f_p, F_s=f_s,
                                           J_in_extra=j_x))
        assert all(math.isfinite(v) for v in y.values())
        assert params.ratio_geom_min <= y["ratio_geom"] <= params.ratio_geom_max
        assert 0.0 <= y["torque_capacity"]


def shift_time_per_unit_ratio(delta_F_N):
    """Seconds per unit ratio change after a primary-force step at 2000 rpm, ratio 1."""
    model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=209.4)
    u = hold_inputs(1.0, 80.0, 209.4, J_x=0.15)
    run(model, [u] * 20)
    r0 = model.outputs()["ratio_geom"]
    stepped = dict(u, F_p=u["F_p"] + delta_F_N)
    y = run(model, [dict(stepped, w_out=209.4 * r0 / model.outputs()["ratio"])] * 10)[-1]
    return 0.1 / (y["ratio_geom"] - r0), r0


def test_a_primary_force_step_shifts_in_tenths_of_a_second_per_unit_ratio():
    t_up, r0 = shift_time_per_unit_ratio(+2000.0)
    t_down, _ = shift_time_per_unit_ratio(-2000.0)
    assert r0 == pytest.approx(1.0, abs=1e-3)  # the hold force held the ratio
    assert -1.0 < t_up < -0.1  # more primary force: the ratio falls (upshift)
    assert 0.1 < t_down < 1.0  # less: it rises (downshift)


# -- the oil-flow limit of the shift ----------------------------------------------------------
def filling_flow_m3_s(r_p0, r_s0, r_p1, r_s1, dt, params=BELT):
    """Oil into the filling cylinder(s) over a step: the sheave moves 2 tan(beta) dr."""
    two_tan = 2.0 * math.tan(params.half_sheave_angle_rad)
    fill = (max(r_p1 - r_p0, 0.0) * params.piston_area_primary_m2
            + max(r_s1 - r_s0, 0.0) * params.piston_area_secondary_m2)
    return two_tan * fill / dt


def test_available_flow_is_pump_delivery_less_leakage_capped_by_the_valve():
    f_p, f_s = 20e3, 15e3
    leak = BELT.leakage_conductance_m3_s_Pa * (
        f_p / BELT.piston_area_primary_m2 + f_s / BELT.piston_area_secondary_m2)
    for w in (0.0, 40.0, 80.0, 120.0):
        delivery = BELT.pump_displacement_m3_rev * w / (2 * math.pi)
        expected = min(BELT.shift_flow_max_m3_s, max(delivery - leak, 0.0))
        assert shift_flow_available_m3_s(w, f_p, f_s, BELT) == pytest.approx(expected, abs=1e-15)
    assert shift_flow_available_m3_s(600.0, f_p, f_s, BELT) == BELT.shift_flow_max_m3_s
    # a compact-car CVT: a few L/min at idle (800 rpm), the valve's 10-20 L/min at speed
    assert 3.0 < 6e4 * shift_flow_available_m3_s(83.8, f_p, f_s, BELT) < 10.0
    assert 10.0 <= 6e4 * shift_flow_available_m3_s(300.0, f_p, f_s, BELT) <= 20.0


def test_shift_rate_limits_follow_the_sheave_geometry():
    # upshift fills the primary: dr_p/dt = Q/(2 tan(beta) A_p), the ratio along the belt
    q = 1e-4
    for ratio in (0.5, 1.0, 2.0):
        up, down = shift_rate_limits_per_s(ratio, q, BELT)
        r_p, r_s = radii_from_ratio(ratio, BELT)
        drp = q / (2 * math.tan(BELT.half_sheave_angle_rad) * BELT.piston_area_primary_m2)
        h = 1e-4  # numerical derivative of the ratio along the belt-length constraint
        ratio_after = ratio_at_primary_radius(r_p + drp * h)
        assert up == pytest.approx((ratio - ratio_after) / h, rel=2e-3)
        assert down > 0.0
    # at ratio 1 the radii change equally: the rates are in the inverse ratio of the areas
    up, down = shift_rate_limits_per_s(1.0, q, BELT)
    assert down / up == pytest.approx(
        BELT.piston_area_primary_m2 / BELT.piston_area_secondary_m2, rel=1e-9)


def ratio_at_primary_radius(r_p):
    """Ratio at which the primary runs on ``r_p`` (bisection on the belt length)."""
    lo, hi = BELT.ratio_geom_min * 0.5, BELT.ratio_geom_max * 2.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if radii_from_ratio(mid, BELT)[0] > r_p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("delta_F_N", [+20e3, -20e3])
def test_a_large_force_step_shifts_at_the_flow_limit(delta_F_N):
    # 300 rad/s, ratio 1: Ide's law alone would shift at k w dF = 48 /s
    model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=300.0)
    u = hold_inputs(1.0, 80.0, 300.0)
    u["F_p"] += delta_F_N
    q = shift_flow_available_m3_s(300.0, u["F_p"], u["F_s"], BELT)
    up, down = shift_rate_limits_per_s(1.0, q, BELT)
    r_p0, r_s0 = radii_from_ratio(1.0, BELT)
    y = model.advance(0.0, DT, u)
    # the filling cylinder takes all the flow there is
    assert filling_flow_m3_s(r_p0, r_s0, y["r_p"], y["r_s"], DT) == pytest.approx(q, rel=1e-9)
    rate = (y["ratio_geom"] - 1.0) / DT
    ide = BELT.shift_coefficient_per_N_rad * 300.0 * delta_F_N
    # the step's mean rate: the limit at ratio 1, within its change over the 0.04 shifted
    if delta_F_N > 0:  # upshift, the primary fills
        assert rate == pytest.approx(-up, rel=0.05)
    else:
        assert rate == pytest.approx(down, rel=0.05)
    assert abs(rate) < 0.1 * abs(ide)


def test_below_the_flow_limit_the_shift_follows_ides_law():
    model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=300.0)
    u = hold_inputs(1.0, 80.0, 300.0)
    f_hold = u["F_p"]
    u["F_p"] += 200.0
    y = model.advance(0.0, DT, dict(u, w_out=300.0 / 1.0))
    ide = -BELT.shift_coefficient_per_N_rad * 300.0 * (u["F_p"] - f_hold)
    assert (y["ratio_geom"] - 1.0) / DT == pytest.approx(ide, rel=0.05)
    q = shift_flow_available_m3_s(300.0, u["F_p"], u["F_s"], BELT)
    assert abs(ide) < shift_rate_limits_per_s(1.0, q, BELT)[0]


def test_the_flow_limit_scales_with_pump_speed():
    # below the valve's capacity the primary radius moves with the pump's net delivery
    moves = {}
    for w in (50.0, 80.0):
        model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=w)
        u = dict(hold_inputs(1.0, 30.0, w), F_s=5e3)
        u["F_p"] = 40e3
        r_p0 = model.outputs()["r_p"]
        y = model.advance(0.0, DT, u)
        q = shift_flow_available_m3_s(w, u["F_p"], u["F_s"], BELT)
        assert q < BELT.shift_flow_max_m3_s
        moves[w] = (y["r_p"] - r_p0, q)
    (d50, q50), (d80, q80) = moves[50.0], moves[80.0]
    assert d80 / d50 == pytest.approx(q80 / q50, rel=1e-6)
    two_tan = 2 * math.tan(BELT.half_sheave_angle_rad)
    assert d50 == pytest.approx(q50 * DT / (two_tan * BELT.piston_area_primary_m2), rel=1e-9)


@given(
    st.lists(
        st.tuples(st.floats(-200, 200), st.floats(0, 700), st.floats(0, 8e4), st.floats(0, 5e4)),
        min_size=1, max_size=30,
    ),
    st.sampled_from([0.002, 0.01, 0.02]),
)
@settings(max_examples=40, deadline=None)
def test_the_filling_flow_never_exceeds_what_the_pump_and_valve_deliver(seq, dt):
    model = BeltVariator(BELT, ratio_geom_start=1.2, w_in_start_rad_s=150.0)
    for k, (tau, w_out, f_p, f_s) in enumerate(seq):
        before = model.outputs()
        q_max = shift_flow_available_m3_s(model.w_in_end_rad_s, f_p, f_s, BELT)
        y = model.advance(k * dt, dt, dict(tau_in=tau, w_out=w_out, F_p=f_p, F_s=f_s,
                                           J_in_extra=0.15))
        q = filling_flow_m3_s(before["r_p"], before["r_s"], y["r_p"], y["r_s"], dt)
        assert q <= q_max * (1 + 1e-9) + 1e-12


def test_a_stiff_shift_law_settles_on_its_equilibrium_without_oscillating():
    # k 125 x the preset's: Ide's law has a slope k w F_s dkappa/di of about 1800 /s at
    # no load (kappa = 1 - 0.15 ln i), 18 times over one 10 ms step; explicit Euler
    # without sub-steps would overshoot the equilibrium i = 1 (F_p = F_s) by 17 times
    # the remaining error at every step
    stiff = dataclasses.replace(BELT, shift_coefficient_per_N_rad=1e-3)
    model = BeltVariator(stiff, ratio_geom_start=0.8, w_in_start_rad_s=300.0,
                         thrust_map="literature")
    ratios = []
    for k in range(60):
        u = dict(tau_in=0.0, w_out=300.0 / model.outputs()["ratio_geom"], F_p=40e3, F_s=40e3,
                 J_in_extra=0.15)
        ratios.append(model.advance(k * DT, DT, u)["ratio_geom"])
    assert np.all(np.diff(ratios) >= -1e-12)  # monotone: at the flow limit, then settling
    assert ratios[-1] == pytest.approx(1.0, abs=1e-9)


def test_the_ratio_stops_at_the_end_stops_without_overshoot():
    model = BeltVariator(BELT, ratio_geom_start=0.5, w_in_start_rad_s=300.0)
    u = dict(tau_in=50.0, w_out=300.0, F_p=1e5, F_s=1e3, J_in_extra=0.15)
    ys = run(model, [u] * 100)
    assert min(y["ratio_geom"] for y in ys) == BELT.ratio_geom_min
    assert ys[-1]["ratio_geom"] == BELT.ratio_geom_min


def test_over_clamping_costs_pump_power():
    pumps = []
    for safety in (1.2, 2.0, 3.0):
        model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=200.0)
        ys = run(model, [hold_inputs(1.0, 80.0, 200.0, safety=safety)] * 20)
        pumps.append(ys[-1]["P_pump"])
        assert ys[-1]["P_slip"] >= 0 and ys[-1]["P_mech_loss"] >= 0
    assert pumps[0] < pumps[1] < pumps[2]
    assert pumps[2] > 2.0 * pumps[0]  # leakage grows with pressure: more than linear


def test_pump_power_follows_pressure_times_flow():
    model = BeltVariator(BELT, ratio_geom_start=1.0, w_in_start_rad_s=200.0)
    u = hold_inputs(1.0, 80.0, 200.0)
    y = run(model, [u] * 20)[-1]
    p_p, p_s = u["F_p"] / BELT.piston_area_primary_m2, u["F_s"] / BELT.piston_area_secondary_m2
    # ratio held: no actuation flow; leakage and lubrication, both at line pressure
    flow = BELT.leakage_conductance_m3_s_Pa * (p_p + p_s) + BELT.lubrication_flow_m3_s
    assert flow < BELT.pump_displacement_m3_rev * 200.0 / (2.0 * math.pi)  # not capped here
    expected = max(p_p, p_s) * flow / BELT.pump_efficiency
    assert y["P_pump"] == pytest.approx(expected, rel=1e-3)  # the sign fade at 0.1 rad/s


def test_substeps_converge():
    seq = launch_and_shift(n=200)

    def final_w(n):
        model = BeltVariator(dataclasses.replace(BELT, substeps=n))
        return run(model, seq)[-1]["w_in"]

    ref = final_w(64)
    errors = [abs(final_w(n) - ref) for n in (1, 4, 16)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] < 0.05 * abs(ref)  # a single backward-Euler step is already close


def test_state_round_trip_is_deterministic():
    seq = launch_and_shift(n=120)
    a = BeltVariator(BELT)
    run(a, seq[:60])
    state = a.get_state()
    tail_a = run(a, seq[60:])
    b = BeltVariator(BELT)
    b.set_state(state)
    tail_b = run(b, seq[60:])
    assert tail_a == tail_b
    a.reset()
    assert a.outputs()["w_in"] == 0.0 and a.outputs()["ratio_geom"] == BELT.ratio_geom_max


def test_a_state_from_other_parameters_is_made_consistent():
    a = BeltVariator(BELT, ratio_geom_start=2.3)
    narrow = dataclasses.replace(BELT, ratio_geom_max=2.0)
    b = BeltVariator(narrow)
    b.set_state(a.get_state())
    state = b.get_state()
    assert state[1] == 2.0
    r_p, r_s = radii_from_ratio(2.0, narrow)
    assert state[5] == pytest.approx(r_p, rel=1e-12)


def test_bad_inputs_are_refused_naming_the_port():
    with pytest.raises(InputError, match="F_s"):
        BeltVariator.check_inputs(dict(tau_in=0, w_out=0, F_p=0, F_s=-5.0, J_in_extra=0))
    with pytest.raises(InputError, match="tau_in"):
        BeltVariator.check_inputs(dict(tau_in=math.nan, w_out=0, F_p=0, F_s=0, J_in_extra=0))


def test_wrong_kind_or_fidelity_is_refused():
    with pytest.raises(ParameterError, match="chain"):
        ChainVariator(BELT)
    with pytest.raises(ParameterError, match="fidelity"):
        BeltVariator(dataclasses.replace(BELT, fidelity=1))


def test_chain_link_passing_frequency():
    model = ChainVariator(COMPACT_CAR_CHAIN, ratio_geom_start=1.0, w_in_start_rad_s=300.0)
    run(model, [hold_inputs(1.0, 100.0, 300.0, params=COMPACT_CAR_CHAIN)] * 5)
    y = model.outputs()
    expected = y["w_in"] * y["r_p"] / COMPACT_CAR_CHAIN.link_pitch_m
    assert model.link_passing_frequency_Hz() == pytest.approx(expected)
    assert 1000 < expected < 3000


def test_a_thrust_map_is_read_back_from_npz_without_pickles(tmp_path):
    ratio = np.exp(np.linspace(math.log(0.4), math.log(2.5), 5))
    lam = np.linspace(0, 1, 3)
    force = np.linspace(5e3, 4e4, 4)
    kap = np.array([[[thrust_ratio_literature(i, x) for _ in force] for x in lam] for i in ratio])
    m = ThrustRatioMap(ratio, lam, force, kap, np.ones((5, 4)), source="literature")
    m.to_npz(tmp_path / "m.npz")
    back = ThrustRatioMap.from_npz(tmp_path / "m.npz")
    assert back.source == "literature"
    assert back.kappa(1.3, 0.4, 1e4) == pytest.approx(m.kappa(1.3, 0.4, 1e4))
    # linear in lambda, so the trilinear lookup is exact along lambda at grid ratios
    assert m.kappa(ratio[2], 0.3, 2e4) == pytest.approx(thrust_ratio_literature(ratio[2], 0.3))
    with pytest.raises(ParameterError, match="shapes"):
        ThrustRatioMap(ratio, lam, force, kap[:, :, :2], np.ones((5, 4)))


# -- the controller helpers: compiled kernels against their definitions ----------------------
def reference_hold_force(ratio, tau, f_s, params, thrust_map):
    """``kappa(i, lambda) F_s``, ``lambda = |tau| / T_max(F_s)`` from the public pieces."""
    r_p, _ = radii_from_ratio(ratio, params)
    mu = gross_slip_mu(params.friction_law)
    if thrust_map is not None:
        mu *= thrust_map.capacity(ratio, f_s)
    t_max = torque_capacity_Nm(f_s, r_p, mu, params.half_sheave_angle_rad)
    lam = min(abs(tau) / t_max, 1.0) if t_max > 0.0 else 1.0
    kappa = (thrust_ratio_literature(ratio, lam) if thrust_map is None
             else thrust_map.kappa(ratio, lam, f_s))
    return kappa * f_s


def reference_clamping_force(tau, ratio, params, thrust_map):
    """The torque at the slip limit of the weaker pulley, iterated three times on the
    map's capacity factor (which depends on the force)."""
    r_p, _ = radii_from_ratio(ratio, params)
    mu = gross_slip_mu(params.friction_law)
    f_s, factor = 0.0, 1.0
    for _ in range(3):
        f_s = abs(tau) / torque_capacity_Nm(1.0, r_p, mu * factor, params.half_sheave_angle_rad)
        kappa = (thrust_ratio_literature(ratio, 1.0) if thrust_map is None
                 else thrust_map.kappa(ratio, 1.0, f_s))
        f_s /= min(1.0, kappa)
        if thrust_map is None:
            break
        factor = thrust_map.capacity(ratio, f_s)
    return f_s


def reference_shift_rate_limits(ratio, flow, params):
    """``di/dr_p`` along the belt (``dr_s/dr_p = -(pi - 2 phi)/(pi + 2 phi)``) times the
    filling sheave's radius rate ``Q / (2 tan(beta) A)``."""
    r_p, r_s = radii_from_ratio(ratio, params)
    phi = math.asin((r_s - r_p) / params.centre_distance_m)
    drs_drp = -(math.pi - 2 * phi) / (math.pi + 2 * phi)
    di_drp = abs((r_p * drs_drp - r_s) / r_p**2)
    two_tan = 2 * math.tan(params.half_sheave_angle_rad)
    return (di_drp * flow / (two_tan * params.piston_area_primary_m2),
            di_drp * flow / (two_tan * params.piston_area_secondary_m2) / abs(drs_drp))


OPERATING_POINTS = [  # (ratio, tau [N.m], F_s [N]): stops, unit ratio, light to slipping
    (0.41, 0.0, 3000.0), (0.41, 150.0, 25e3), (0.7, -90.0, 8e3), (1.0, 60.0, 12e3),
    (1.0, 400.0, 5e3), (1.6, 120.0, 30e3), (2.0, 10.0, 0.0), (2.4, 170.0, 42e3),
]


def assert_helpers_match_their_definitions(params, thrust_map, flows=()):
    """The compiled helpers against the step-by-step references, at every operating point."""
    for ratio, tau, f_s in OPERATING_POINTS:
        ratio = min(max(ratio, params.ratio_geom_min), params.ratio_geom_max)
        assert primary_force_to_hold_N(ratio, tau, f_s, params) == pytest.approx(
            reference_hold_force(ratio, tau, f_s, params, thrust_map), rel=1e-12, abs=1e-9)
        assert clamping_force_for_torque_N(tau, ratio, params) == pytest.approx(
            reference_clamping_force(tau, ratio, params, thrust_map), rel=1e-12, abs=1e-9)
        for flow in flows:
            assert shift_rate_limits_per_s(ratio, flow, params) == pytest.approx(
                reference_shift_rate_limits(ratio, flow, params), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("params", [COMPACT_CAR_PUSH_BELT, COMPACT_CAR_CHAIN],
                         ids=["belt map", "chain map"])
def test_helper_kernels_match_their_definitions_with_the_shipped_map(params):
    from cvt_fmu.variator import shipped_map

    thrust_map = shipped_map(params.kind)
    assert thrust_map is not None
    assert_helpers_match_their_definitions(params, thrust_map,
                                           flows=(0.0, 1e-4, params.shift_flow_max_m3_s))


def test_helper_kernels_match_their_definitions_without_a_map(monkeypatch):
    import cvt_fmu.variator as variator

    # parameters no earlier call cached, so the helpers read the patched (missing) map
    params = dataclasses.replace(TABLE_5_1_CHAIN, drag_torque_Nm=0.123)
    monkeypatch.setattr(variator, "_shipped_map_cached", lambda kind: None)
    try:
        assert_helpers_match_their_definitions(params, None, flows=(2e-4,))
    finally:
        variator._helper_arrays.cache_clear()  # forget the map-less entry


def test_helper_kernels_match_their_definitions_with_a_map_unlike_the_literature(monkeypatch):
    import cvt_fmu.variator as variator

    # a thrust ratio that is not the literature relation's, and a capacity factor that
    # varies with ratio and force (the shipped maps are close to the literature)
    ratios = np.exp(np.linspace(math.log(0.5), math.log(2.0), 5))
    lams, forces = np.linspace(0.0, 1.0, 4), np.linspace(5e3, 35e3, 3)
    i, lam, f = np.meshgrid(np.log(ratios), lams, forces, indexing="ij")
    kap = 0.8 + 0.3 * lam + 0.1 * i + 2e-6 * f
    cap = 0.9 + 0.05 * np.log(ratios)[:, None] + 4e-6 * forces[None, :]
    thrust_map = ThrustRatioMap(ratios, lams, forces, kap, cap, source="test")
    params = dataclasses.replace(TABLE_5_1_CHAIN, drag_torque_Nm=0.321)  # not yet cached
    monkeypatch.setattr(variator, "_shipped_map_cached", lambda kind: thrust_map)
    try:
        assert_helpers_match_their_definitions(params, thrust_map)
        # the map is really read: at 2 x 10 kN, kappa = 0.8 + 0.3 lambda + 0.1 ln 2 + 0.02
        f_hold = primary_force_to_hold_N(2.0, 0.0, 10e3, params)
        assert f_hold == pytest.approx((0.82 + 0.1 * math.log(2.0)) * 10e3, rel=1e-12)
        assert f_hold != pytest.approx(thrust_ratio_literature(2.0, 0.0) * 10e3, rel=1e-3)
    finally:
        variator._helper_arrays.cache_clear()  # forget the patched entry


def test_helpers_keep_their_range_checks():
    for helper in (lambda r: clamping_force_for_torque_N(100.0, r, BELT),
                   lambda r: primary_force_to_hold_N(r, 100.0, 1e4, BELT),
                   lambda r: shift_rate_limits_per_s(r, 1e-4, BELT),
                   lambda r: radii_from_ratio(r, BELT)):
        with pytest.raises(ParameterError, match="ratio_geom"):
            helper(-1.0)
