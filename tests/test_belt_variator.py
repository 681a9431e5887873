"""The detailed push-belt variator (cvt_fmu.belt_variator): limits, conservation,
convergence and the trends of the dissertation's 5.3."""

import dataclasses
import math

import numpy as np
import pytest

from cvt_fmu.belt_variator import (
    PUSH_BELT_2X12_RINGS,
    BeltWrapParameters,
    DetailedBeltVariator,
)
from cvt_fmu.controller import COMPACT_CAR_CONTROLLER as CTL
from cvt_fmu.errors import ParameterError
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    COMPACT_CAR_CHAIN,
    COMPACT_CAR_PUSH_BELT,
    BeltVariator,
    clamping_force_for_torque_N,
    primary_force_to_hold_N,
    radii_from_ratio,
)

P = COMPACT_CAR_PUSH_BELT
RIGID = dataclasses.replace(PUSH_BELT_2X12_RINGS, pulley_deformation=False)
LOSSLESS = dataclasses.replace(
    P, drag_torque_Nm=0.0, drag_per_speed_Nm_s_rad=0.0, torque_loss_fraction=0.0,
    leakage_conductance_m3_s_Pa=0.0, lubrication_flow_m3_s=0.0,
)


def _inputs(tau_in=0.0, w_out=0.0, F_p=0.0, F_s=0.0, J_in_extra=0.0):
    return dict(tau_in=tau_in, w_out=w_out, F_p=F_p, F_s=F_s, J_in_extra=J_in_extra)


def _set(model, **entries):
    """Overwrite entries of the state: w_in, ratio, torque (the deformation's)."""
    st = model.get_state()
    for name, index in (("w_in", 0), ("ratio", 1), ("torque", 3)):
        if name in entries:
            st[index] = entries[name]
    model.set_state(st)
    st = model.get_state()
    st[6] = st[0] * st[5]  # belt speed guess at the primary's pitch speed
    model.set_state(st)


def _drive(model, t_end_s=2.0, dt_s=0.01):
    """A launch and a shift: torque in, the secondary ramping up, F_p above F_s."""
    rows = []
    t = 0.0
    while t < t_end_s - 1e-9:
        u = _inputs(tau_in=90.0 if t < 1.2 else -30.0, w_out=min(150.0, 80.0 * t),
                    F_p=24000.0, F_s=16000.0, J_in_extra=0.15)
        y = model.advance(t, dt_s, u)
        rows.append([y[k] for k in ("w_in", "ratio_geom", "tau_out")])
        t += dt_s
    return np.array(rows)


def test_gross_slip_torque_is_the_reduced_capacity_of_the_weaker_pulley():
    # rigid sheaves, the primary spinning far ahead: both wraps slide throughout, the
    # secondary (less clamped) limits the belt force to 2 mu F_s / cos(beta)
    m = DetailedBeltVariator(P, RIGID, ratio_geom_start=1.0)
    _set(m, w_in=400.0)
    prof = m.wrap_profile(100.0, 30000.0, 20000.0)
    r_p, _ = radii_from_ratio(1.0, P)
    v_slide = float(np.min(np.abs(prof.s_t_s)))
    mu = float(P.friction_law.mu(v_slide)) * 2 / math.pi * math.atan(P.sign_sharpness_s_m * v_slide)
    expected = torque_capacity_Nm(20000.0, r_p, mu, P.half_sheave_angle_rad)
    assert v_slide > 1.0
    assert prof.torque_p_Nm == pytest.approx(expected, rel=2e-3)


def test_capacity_output_is_the_reduced_formula_on_rigid_sheaves():
    m = DetailedBeltVariator(P, RIGID, ratio_geom_start=1.0)
    y = m.advance(0.0, 0.01, _inputs(tau_in=10.0, w_out=100.0, F_p=30000.0, F_s=20000.0))
    r_p = y["r_p"]
    mu_cap = float(np.max(P.friction_law.mu(np.logspace(-7, 0, 4000))))
    reduced = torque_capacity_Nm(20000.0, r_p, mu_cap, P.half_sheave_angle_rad)
    # (1 - mu^2 tan^2 beta)^(-1/2): eq. 28's radial friction may tilt the sliding direction
    assert y["torque_capacity"] == pytest.approx(reduced, rel=1e-3)
    assert y["torque_capacity"] >= reduced


def test_zero_torque_at_the_kinematic_speed_loses_nothing_in_slip():
    m = DetailedBeltVariator(LOSSLESS, ratio_geom_start=1.0)
    r_p, r_s = radii_from_ratio(1.0, P)
    _set(m, w_in=200.0 * r_s / r_p)
    for k in range(20):
        y = m.advance(0.01 * k, 0.01, _inputs(w_out=200.0, F_p=20000.0, F_s=20000.0))
    assert abs(y["P_slip"]) < 1e-6
    assert abs(y["slip"]) < 1e-9
    assert abs(m.last_sliding_power_W) < 1e-6


def test_power_balance_closes_every_step():
    m = DetailedBeltVariator(P, ratio_geom_start=2.0)
    e_prev = m.outputs()["E_kin"]
    worst = 0.0
    t = 0.0
    for k in range(150):
        u = _inputs(tau_in=120.0 * math.sin(0.05 * k), w_out=min(150.0, 60.0 * t),
                    F_p=24000.0, F_s=16000.0 + 50.0 * k, J_in_extra=0.15)
        y = m.advance(t, 0.01, u)
        residual = y["P_in"] - y["P_out"] - y["P_loss"] - (y["E_kin"] - e_prev) / 0.01
        worst = max(worst, abs(residual) / (abs(y["P_in"]) + abs(y["P_out"]) + 1.0))
        e_prev = y["E_kin"]
        t += 0.01
    # the secondary's kinetic energy is bookkept with the linearly interpolated speed,
    # exactly like the reduced model: the discrete balance closes to round-off
    assert worst < 1e-6


def test_slip_power_is_the_sum_of_the_local_sliding_powers():
    m = DetailedBeltVariator(P, ratio_geom_start=1.0)
    r_p, r_s = radii_from_ratio(1.0, P)
    _set(m, w_in=150.0 * r_s / r_p * 1.01, torque=60.0)
    prof = m.wrap_profile(150.0, 20000.0, 20000.0)
    w_in = m.get_state()[0]
    p_torques = prof.torque_p_Nm * w_in - prof.torque_s_Nm * 150.0
    assert prof.sliding_power_W > 0.0
    # the strained belt's internal work makes the difference (a discretisation term)
    assert prof.sliding_power_W == pytest.approx(p_torques, rel=0.02)


def test_standstill_is_finite_and_at_rest():
    m = DetailedBeltVariator(P)
    for k in range(5):
        y = m.advance(0.01 * k, 0.01, _inputs())
    assert all(math.isfinite(v) for v in y.values())
    assert y["w_in"] == 0.0 and y["tau_out"] == 0.0 and y["P_loss"] == 0.0
    y = m.advance(0.05, 0.01, _inputs(F_p=20000.0, F_s=20000.0))
    assert all(math.isfinite(v) for v in y.values())
    assert abs(y["w_in"]) < 1e-12


@pytest.mark.parametrize("wrap", [RIGID, PUSH_BELT_2X12_RINGS], ids=["rigid", "deformed"])
def test_never_beyond_the_capacity(wrap):
    # rigid sheaves: a strict bound. Deformed sheaves: the primary's friction may change
    # sign along its wrap at radii that differ by the deformation (eq. 22), so the
    # torque may pass the secondary's belt-force limit times the largest radius by at
    # most that spread (Delta K, about 1 % here)
    rng = np.random.default_rng(5)
    m = DetailedBeltVariator(P, wrap, ratio_geom_start=1.5)
    allowance = 1e-9 if wrap is RIGID else 0.01
    worst = 0.0
    for k in range(300):
        u = _inputs(tau_in=rng.uniform(-400, 400), w_out=rng.uniform(0, 300),
                    F_p=rng.uniform(0, 4e4), F_s=rng.uniform(0, 4e4), J_in_extra=0.1)
        y = m.advance(0.01 * k, 0.01, u)
        belt_torque = m.get_state()[3]
        worst = max(worst, abs(belt_torque) / y["torque_capacity"])
        assert all(math.isfinite(v) for v in y.values())
    assert 0.9 < worst <= 1.0 + allowance  # the sweep does reach the limit


def test_rigid_sheaves_slide_evenly_because_band_creep_is_below_the_micro_slip():
    # the band's strain changes the belt speed by V F / EA ~ 1e-3 m/s along the wrap,
    # far below the 0.05 m/s over which the production law rises: no idle arc forms
    m = DetailedBeltVariator(P, RIGID, ratio_geom_start=1.0)
    r_p, r_s = radii_from_ratio(1.0, P)
    _set(m, w_in=200.0 * r_s / r_p * 1.003)
    prof = m.wrap_profile(200.0, 20000.0, 20000.0)
    assert np.ptp(prof.s_t_p) < 0.1 * np.mean(np.abs(prof.s_t_p))
    assert np.all(prof.mu_t_p > 0.0) and np.all(prof.mu_t_s < 0.0)


def test_active_arc_grows_with_torque_on_deformed_sheaves():
    # the trend of 5.3: the driven wrap's inactive arc shrinks as the torque rises
    m = DetailedBeltVariator(P, ratio_geom_start=1.0)
    r_p, r_s = radii_from_ratio(1.0, P)
    w_out = 200.0
    fractions = []
    for torque in (30.0, 60.0, 90.0, 120.0):
        lo, hi = w_out * r_s / r_p, 1.2 * w_out * r_s / r_p
        for _ in range(50):  # the primary speed that transmits this torque
            mid = 0.5 * (lo + hi)
            _set(m, w_in=mid, torque=torque)
            prof = m.wrap_profile(w_out, 20000.0, 20000.0)
            lo, hi = (lo, mid) if prof.torque_p_Nm > torque else (mid, hi)
        assert prof.torque_p_Nm == pytest.approx(torque, rel=1e-3)
        fractions.append(prof.active_arc_fraction(0.09)[1])
        if torque == 30.0:  # Gerbert's reverse sliding: the friction changes sign
            assert prof.mu_t_s.max() > 0.0 > prof.mu_t_s.min()
    assert np.all(np.diff(fractions) > 0.0)
    assert fractions[0] < 0.5 < fractions[-1]


def test_converges_with_the_number_of_segments():
    torques = []
    for n in (6, 12, 24, 96):
        m = DetailedBeltVariator(P, BeltWrapParameters(n_segments=n), ratio_geom_start=1.0)
        r_p, r_s = radii_from_ratio(1.0, P)
        _set(m, w_in=200.0 * r_s / r_p * 1.01, torque=80.0)
        torques.append(m.wrap_profile(200.0, 20000.0, 20000.0).torque_p_Nm)
    errors = np.abs(np.array(torques[:3]) - torques[3])
    assert errors[2] < errors[1] < errors[0]
    assert errors[1] < 0.01 * abs(torques[3])


def test_converges_with_the_substep_and_is_stable_at_10_ms():
    runs = {}
    for h in (0.01, 0.005, 0.0025, 0.01 / 16):
        wrap = dataclasses.replace(PUSH_BELT_2X12_RINGS, max_substep_s=h)
        runs[h] = _drive(DetailedBeltVariator(P, wrap, ratio_geom_start=2.0))
    ref = runs[0.01 / 16]
    errors = [np.max(np.abs(runs[h] - ref), axis=0) for h in (0.01, 0.005, 0.0025)]
    for col in range(3):
        assert errors[2][col] < errors[1][col] < errors[0][col]
    assert errors[0][0] < 0.02 * np.max(np.abs(ref[:, 0]))  # w_in within 2 % at 10 ms
    assert np.all(np.isfinite(runs[0.01]))


def test_agrees_with_the_reduced_model_when_the_belt_holds():
    # same ports, same ratio law and losses: a drive with the belt far from slip
    detailed = _drive(DetailedBeltVariator(P, ratio_geom_start=2.0))
    reduced = _drive(BeltVariator(P, ratio_geom_start=2.0))
    assert np.max(np.abs(detailed[:, 0] - reduced[:, 0])) < 0.05 * np.max(reduced[:, 0])
    assert np.max(np.abs(detailed[:, 1] - reduced[:, 1])) < 0.05
    late = slice(50, None)
    assert np.mean(np.abs(detailed[late, 2] - reduced[late, 2])) < 5.0


def test_state_round_trip_repeats_the_steps_exactly():
    a = DetailedBeltVariator(P, ratio_geom_start=2.0)
    _drive(a, t_end_s=0.3)
    b = DetailedBeltVariator(P, ratio_geom_start=2.0)
    b.set_state(a.get_state())
    u = _inputs(tau_in=50.0, w_out=30.0, F_p=20000.0, F_s=16000.0, J_in_extra=0.1)
    assert a.advance(0.3, 0.01, u) == b.advance(0.3, 0.01, u)
    with pytest.raises(ParameterError, match="7 entries"):
        b.set_state(np.zeros(6))


def test_bad_parameters_are_named():
    with pytest.raises(ParameterError, match="n_segments"):
        BeltWrapParameters(n_segments=2)
    with pytest.raises(ParameterError, match="band_stiffness_N"):
        BeltWrapParameters(band_stiffness_N=-1.0)
    with pytest.raises(ParameterError, match="kind"):
        DetailedBeltVariator(COMPACT_CAR_CHAIN)


def test_rolling_back_and_torque_reversal_stay_finite_and_balanced():
    m = DetailedBeltVariator(P, ratio_geom_start=2.4)
    e_prev = m.outputs()["E_kin"]
    for k in range(100):
        u = _inputs(tau_in=-40.0 if k < 50 else 60.0, w_out=-20.0 + 0.4 * k, F_p=15000.0,
                    F_s=18000.0, J_in_extra=0.15)
        y = m.advance(0.01 * k, 0.01, u)
        assert all(math.isfinite(v) for v in y.values())
        residual = y["P_in"] - y["P_out"] - y["P_loss"] - (y["E_kin"] - e_prev) / 0.01
        # (the initial E_kin leaves out the secondary, whose speed is not known before
        # the first step: the balance counts from there, as at fidelity 0)
        assert k == 0 or abs(residual) < 1e-6 * (abs(y["P_in"]) + abs(y["P_out"]) + 1.0)
        e_prev = y["E_kin"]
    assert y["w_in"] > 0.0  # driven forward again once the secondary turns forward


@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_port_limits_stay_finite_for_every_law(friction_model):
    # the rig's belt (mu 0.25, 15 degrees) at the ports' extremes: eq. 20's deformation is
    # clamped (MAX_RADIUS_VARIATION) where its linear fit would fold the groove shut
    from cvt_fmu.variator import TABLE_5_4_BELT

    rng = np.random.default_rng(friction_model)
    m = DetailedBeltVariator(dataclasses.replace(TABLE_5_4_BELT, friction_model=friction_model))
    for k in range(40):
        u = _inputs(tau_in=rng.choice([-5000.0, 0.0, 5000.0]), w_out=rng.choice([-500.0, 2000.0]),
                    F_p=rng.choice([0.0, 5e5]), F_s=rng.choice([0.0, 5e5]),
                    J_in_extra=rng.choice([0.0, 100.0]))
        y = m.advance(0.01 * k, float(rng.choice([1e-6, 0.01, 0.05])), u)
        assert all(math.isfinite(v) for v in y.values()), (k, u, y)


# the operating point where fidelity 1 lost the car on UDDS (192.5 s of the closed loop,
# docs/fidelity.md "Closed loop over UDDS"): the ratio, engine torque and clamping the
# controller set there
UDDS_POINT = dict(ratio=1.656, tau_in=85.7, F_s=16.1e3)


def _hold(model, w_out, tau_in, F_s, n=150):
    """The model's outputs after ``n`` 10 ms steps at constant inputs (``model`` built
    with the shift coefficient 0, so its ratio stays at its start)."""
    for k in range(n):
        y = model.advance(0.01 * k, 0.01, _inputs(tau_in=tau_in, w_out=w_out, F_p=1.45 * F_s,
                                                  F_s=F_s, J_in_extra=0.15))
    return y


def test_relative_slip_does_not_fall_or_grow_with_belt_speed():
    # friction of a Coulomb law at sliding speeds far above 1 / lambda (1 mm/s): the
    # tangential creep s_t and the radial sliding v_r = (dR/dtheta) V / R both scale with
    # the belt speed V, so the sliding direction, mu_t and the relative slip do not depend
    # on V; the belt holds the torque (no gross slip) at every speed. The reduced model's
    # relative slip falls as 1 / V instead (its traction curve is in the sliding speed),
    # which is why fidelity 1 slips 8-17 times more than fidelity 0 at the secondary speeds
    # of UDDS's fast stretch, 200-400 rad/s
    frozen = dataclasses.replace(P, shift_coefficient_per_N_rad=0.0)
    i, tau, F_s = UDDS_POINT["ratio"], UDDS_POINT["tau_in"], UDDS_POINT["F_s"]
    slips, reduced = [], []
    for w_out in (105.0, 210.0, 420.0):
        y = _hold(DetailedBeltVariator(frozen, ratio_geom_start=i,
                                       w_in_start_rad_s=i * w_out), w_out, tau, F_s)
        assert y["tau_out"] > 0.9 * tau * i  # the torque goes through
        slips.append(y["slip"])
        reduced.append(_hold(BeltVariator(frozen, ratio_geom_start=i,
                                          w_in_start_rad_s=i * w_out), w_out, tau, F_s)["slip"])
    assert 0.0 < min(slips) and max(slips) < 0.1
    assert max(slips) / min(slips) < 1.1
    assert reduced[2] < 0.6 * reduced[0]


def test_speed_ratio_hides_a_hold_force_error_beyond_the_controllers_integral_band():
    # the UDDS failure mode: the controller (cvt_fmu.controller) computes the primary hold
    # force kappa F_s at the measured *speed* ratio, which exceeds ratio_geom by the slip.
    # With the controller's clamping (safety 1.3 over the reduced slip limit) fidelity 1
    # slips several per cent, and the hold force comes out too high by dF: Ide's law turns
    # that into an upshift at k |w_in| dF that the ratio loop never sees (the slip keeps
    # the speed ratio near its command). Cancelling it needs a steady ratio error
    # T_shift k |w_in| dF; beyond the integral band the integral is switched off. At
    # fidelity 0 the slip is a few tenths of a per cent and the error stays inside the band.
    frozen = dataclasses.replace(P, shift_coefficient_per_N_rad=0.0)
    i, tau, w_out = UDDS_POINT["ratio"], UDDS_POINT["tau_in"], 210.0
    F_s = CTL.safety_factor * clamping_force_for_torque_N(tau, i, P)
    needed = {}
    for name, cls in (("f0", BeltVariator), ("f1", DetailedBeltVariator)):
        y = _hold(cls(frozen, ratio_geom_start=i, w_in_start_rad_s=i * w_out), w_out, tau, F_s)
        assert y["ratio"] > y["ratio_geom"]  # the slip lifts the speed ratio
        dF = (primary_force_to_hold_N(y["ratio"], tau, F_s, P)
              - primary_force_to_hold_N(y["ratio_geom"], tau, F_s, P))
        needed[name] = CTL.shift_time_constant_s * P.shift_coefficient_per_N_rad * y["w_in"] * dF
    assert needed["f0"] < 0.5 * CTL.integral_band
    assert needed["f1"] > 1.5 * CTL.integral_band
