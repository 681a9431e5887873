"""The planar multibody chain CVT (section 3.4, 5.2) as a specification of its physics.

Runs are short and shared through module-scoped fixtures: one second of each of 5.2's
friction cases from rest (Appendix C configuration, Clearance-I), and the high-clearance
variant of Fig. 5.8.
"""

from dataclasses import replace

import numpy as np
import pytest

from cvt_fmu.chain import (
    APPENDIX_C_CONFIGURATION,
    CASE_LOAD_TORQUE_NM,
    FIG_5_8_HIGH_CLEARANCE,
    TABLE_5_1_CHAIN,
    TABLE_5_2_CLEARANCE_I,
    TABLE_5_2_CLEARANCE_II,
    ChainStepper,
    ClearanceLaw,
    arrange_initial_position,
    chain_case,
    clamped_trial,
    link_passing_frequency_Hz,
    simulate_chain,
    wrap_passages,
)
from cvt_fmu.chain import kernels as ck
from cvt_fmu.errors import InputError, ParameterError
from cvt_fmu.friction import (
    LUGRE_DEFAULT,
    TABLE_5_3_CASE_1,
    TABLE_5_3_CASE_2,
    TABLE_5_3_CASE_3,
    ConstantCoulomb,
)

TRACKED = APPENDIX_C_CONFIGURATION.n_links - 1  # starts on the upper strand, enters the driver


def run_case(case, clearance=TABLE_5_2_CLEARANCE_I, duration_s=1.0):
    params = replace(chain_case(case), clearance=clearance)
    return simulate_chain(
        params, duration_s=duration_s, tau_in_Nm=200.0, tau_load_Nm=CASE_LOAD_TORQUE_NM[case],
        tracked_link=TRACKED,
    )


@pytest.fixture(scope="module")
def case_runs():
    return {case: run_case(case) for case in (1, 2, 3)}


@pytest.fixture(scope="module")
def high_clearance_run():
    return run_case(1, clearance=FIG_5_8_HIGH_CLEARANCE)


def last_mean(result, name, last_s=0.3):
    t = result.time_s
    return float(np.nanmean(result[name][t > t[-1] - last_s]))


def thirds(x):
    k = max(1, len(x) // 3)
    return float(np.mean(x[:k])), float(np.mean(x[-k:]))


# -- the kernel's copies of the physics (its friction laws: tests/test_friction_kernels.py) ---
@pytest.mark.parametrize("law", [TABLE_5_2_CLEARANCE_I, TABLE_5_2_CLEARANCE_II,
                                 FIG_5_8_HIGH_CLEARANCE], ids=["I", "II", "high"])
def test_kernel_clearance_law_and_its_energy(law):
    stepper = ChainStepper(replace(APPENDIX_C_CONFIGURATION, clearance=law))
    prm = stepper._model.prm
    d = np.linspace(0.0, 0.02, 2001)
    kernel = np.array([ck.clearance_force(prm, x)[0] for x in d])
    np.testing.assert_allclose(kernel, law.force_N(d), rtol=1e-12, atol=1e-9)
    # the potential is the integral of the force: its derivative gives the force back
    energy = np.array([ck.clearance_energy(prm, x) for x in d])
    np.testing.assert_allclose(np.gradient(energy, d)[1:-1], law.force_N(d)[1:-1],
                               rtol=2e-3, atol=0.5)
    # hardening: the slope never falls as the clearance closes
    assert np.all(np.diff(law.force_N(d), 2) >= -1e-9)


@pytest.mark.parametrize("law", [TABLE_5_2_CLEARANCE_I, TABLE_5_2_CLEARANCE_II,
                                 FIG_5_8_HIGH_CLEARANCE], ids=["I", "II", "high"])
def test_clearance_stretch_is_the_inverse_of_the_force(law):
    d = np.linspace(0.0, 0.02, 401)
    back = np.array([law.stretch_m(float(f)) for f in law.force_N(d)])
    np.testing.assert_allclose(back, d, rtol=1e-9, atol=1e-12)


# -- the initial configuration (ArrangeCVTInitialPosition) --------------------------------
def test_initial_configuration_lays_links_on_arcs_and_strands_evenly():
    p = APPENDIX_C_CONFIGURATION
    cfg = arrange_initial_position(p)
    xy = cfg.q[:, :2]
    gaps = np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)
    # evenly spaced along the path: chords on the arcs slightly shorter than the pitch
    assert np.all(gaps <= cfg.pitch_m + 1e-12)
    assert np.all(gaps > cfg.pitch_m * 0.95)
    d1 = np.hypot(xy[:, 0], xy[:, 1])
    d2 = np.hypot(xy[:, 0] - p.centre_distance_m, xy[:, 1])
    on_arc = np.isclose(d1, p.driver_radius_m) | np.isclose(d2, p.driven_radius_m)
    # wraps of pi - 2 psi and pi + 2 psi at the pitch: about 5 and 8 links on the arcs
    assert 11 <= on_arc.sum() <= 15
    assert np.all(d1 >= p.driver_radius_m - 1e-12) and np.all(d2 >= p.driven_radius_m - 1e-12)
    # a pitch longer than the link: the elements start stretched (the pretension)
    assert cfg.pitch_m > p.link_length_m
    assert np.all(cfg.v == 0.0)


def test_a_chain_too_long_for_the_centre_distance_is_refused():
    with pytest.raises(ParameterError, match="centre_distance_m"):
        replace(APPENDIX_C_CONFIGURATION, centre_distance_m=0.2)


# -- physics checks -----------------------------------------------------------------------
def test_energy_is_conserved_without_friction_damping_and_torque():
    free = replace(TABLE_5_2_CLEARANCE_I, b1_Ns_m=0.0, b2_Ns_m=0.0, b3_Ns_m=0.0)
    p = replace(APPENDIX_C_CONFIGURATION, friction=ConstantCoulomb(0.0), clearance=free)
    stepper = ChainStepper(p, initial_driver_speed_rad_s=50.0)
    e0 = stepper.energy_J()
    energies = []
    for _ in range(100):  # 0.1 s
        stepper.advance(1e-3, 0.0, tau_load_Nm=0.0)
        energies.append(stepper.energy_J())
    drift = np.max(np.abs(np.array(energies) - e0)) / e0
    assert drift < 1e-3
    # and the links did move: energy went back and forth between kinetic and potential
    assert np.ptp(stepper.contact) >= 1


def test_driven_torque_spectrum_peaks_at_the_link_passing_frequency():
    p = chain_case(1)
    r = simulate_chain(
        p, duration_s=0.6, tau_in_Nm=50.0, w_out_rad_s=20.0, record_interval_s=5e-4,
        initial_driver_speed_rad_s=20.0 * p.driven_radius_m / p.driver_radius_m,
    )
    sel = r.time_s > 0.2
    x = r["torque_driven"][sel] - r["torque_driven"][sel].mean()
    freq = np.fft.rfftfreq(x.size, 5e-4)
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    band = freq > 10.0
    peak = freq[band][np.argmax(spectrum[band])]
    f_link = link_passing_frequency_Hz(r, last_s=0.4)
    assert f_link == pytest.approx(20.0 / (r.meta["pitch_m"] / p.driven_radius_m), rel=0.15)
    assert peak == pytest.approx(f_link, abs=2 * (freq[1] - freq[0]))


def test_halving_the_time_step_changes_the_mean_transmitted_torque_by_under_1_percent():
    means = []
    for dt in (1e-5, 5e-6):
        r = simulate_chain(chain_case(1), duration_s=0.5, time_step_s=dt)
        means.append(last_mean(r, "torque_driven", last_s=0.1))
    assert means[0] > 50.0
    assert abs(means[1] - means[0]) < 0.01 * abs(means[1])


# -- the trends of 5.2 --------------------------------------------------------------------
def test_pitch_radius_drops_as_the_link_wedges_into_the_driver(case_runs):
    r = case_runs[1]
    passage = wrap_passages(r, "driver")[0]
    dist = r["link_distance_driver"][passage]
    assert dist.min() < APPENDIX_C_CONFIGURATION.driver_radius_m - 0.005
    assert dist[0] > dist.min() + 0.003


def test_normal_force_grows_from_entrance_to_exit(case_runs):
    r = case_runs[1]
    for pulley in ("driver", "driven"):
        passage = wrap_passages(r, pulley)[0]
        entrance, exit_ = thirds(r["normal_force"][passage])
        assert exit_ > entrance, pulley


def test_driver_normal_forces_exceed_driven_ones(case_runs):
    for case in (1, 2, 3):
        r = case_runs[case]
        driver = np.mean([r["normal_force"][s].mean() for s in wrap_passages(r, "driver")])
        driven = np.mean([r["normal_force"][s].mean() for s in wrap_passages(r, "driven")])
        assert driver > driven, case


def test_tension_falls_over_the_driver_wrap_and_rises_over_the_driven_wrap(case_runs):
    r = case_runs[1]
    entrance, exit_ = thirds(r["tension"][wrap_passages(r, "driver")[0]])
    assert exit_ < entrance
    entrance, exit_ = thirds(r["tension"][wrap_passages(r, "driven")[0]])
    assert exit_ > entrance


def test_driver_and_driven_tangential_friction_are_in_anti_phase(case_runs):
    r = case_runs[1]
    on_driver = np.mean([r["friction_tangential"][s].mean() for s in wrap_passages(r, "driver")])
    on_driven = np.mean([r["friction_tangential"][s].mean() for s in wrap_passages(r, "driven")])
    assert on_driver * on_driven < 0.0
    # the driver pulls the links forward, the driven pulley holds them back
    assert on_driver > 0.0 > on_driven


def test_boundary_lubrication_transmits_less_torque_than_cases_1_and_3(case_runs):
    torque = {case: last_mean(case_runs[case], "torque_driven") for case in (1, 2, 3)}
    assert torque[2] < torque[1] and torque[2] < torque[3]


def test_high_clearance_low_slope_law_lowers_the_transmitted_torque(case_runs,
                                                                     high_clearance_run):
    low = last_mean(high_clearance_run, "torque_driven")
    assert low < 0.9 * last_mean(case_runs[1], "torque_driven")



# -- "case 3 needs the largest axial force" (5.2, Fig. 5.7): what comes out instead ------
def test_table_5_3_case_3_has_the_highest_friction_coefficient_at_every_slip_speed():
    # the ground of what follows: Stribeck's 0.25 + 0.1 exp(-(v/0.8)^2) + 0.001 v never
    # falls below the saturation 0.25 of case 1 nor below case 2's stiction peak curve
    v = np.concatenate([[0.0], np.geomspace(1e-7, 100.0, 4001)])
    others = np.maximum(TABLE_5_3_CASE_1.mu(v), TABLE_5_3_CASE_2.mu(v))
    assert np.all(TABLE_5_3_CASE_3.mu(v) > others)


def mean_axial_force(result, pulley, after_s=0.5):
    return float(np.nanmean(result[f"axial_force_{pulley}"][result.time_s > after_s]))


def test_fixed_groove_case_3_generates_less_axial_force_than_case_1_at_the_same_torque(
    case_runs,
):
    # 5.2's set-up (fixed grooves, 200 N m in, 100 N m load): the chain carries the same
    # torque in both cases, so the tension pulling the links into the grooves is the same
    torque = {c: last_mean(case_runs[c], "torque_driver", last_s=0.5) for c in (1, 3)}
    assert torque[3] == pytest.approx(torque[1], rel=0.05)
    # but case 3's higher friction at small slip holds the links further out, where the
    # bolts are less compressed: less axial force on both pulleys (5.2 says the most)
    for pulley in ("driver", "driven"):
        assert mean_axial_force(case_runs[3], pulley) < 0.9 * mean_axial_force(
            case_runs[1], pulley), pulley


def test_fixed_groove_stiction_excess_lowers_the_axial_force(case_runs):
    # the cause, isolated: case 3 without its Stribeck excess (alpha1 = 0, a plain
    # mu = 0.25 + 0.001 v) wedges deeper than case 3 itself
    plain = replace(TABLE_5_3_CASE_3, alpha1=0.0)
    r = simulate_chain(replace(chain_case(3), friction=plain), duration_s=1.0,
                       tau_load_Nm=CASE_LOAD_TORQUE_NM[3])
    assert mean_axial_force(case_runs[3], "driver") < 0.95 * mean_axial_force(r, "driver")
    assert np.nanmean(r["running_radius_driver"][r.time_s > 0.5]) < np.nanmean(
        case_runs[3]["running_radius_driver"][case_runs[3].time_s > 0.5])


def test_clamped_case_3_carries_a_torque_at_a_clamping_too_low_for_case_1():
    # "needs" as the clamping force required to carry a torque: with the most friction
    # at every slip speed, case 3 needs the least (Table 5.3's case 1 needs about 1.35x)
    torque = {c: -clamped_trial(chain_case(c), 50.0, 5000.0).tau_chain_in_Nm for c in (1, 3)}
    assert torque[3] >= 0.9 * 50.0 > torque[1]



def test_clamping_to_carry_brackets_the_smallest_clamping_that_carries():
    from cvt_fmu.chain import clamping_to_carry_N

    p = chain_case(3)
    f = clamping_to_carry_N(p, 50.0, F_low_N=4000.0, F_high_N=6000.0, iterations=2)
    assert f in (4500.0, 5000.0, 5500.0, 6000.0)
    assert -clamped_trial(p, 50.0, f).tau_chain_in_Nm >= 0.9 * 50.0
    assert -clamped_trial(p, 50.0, f - 500.0).tau_chain_in_Nm < 0.9 * 50.0
    with pytest.raises(ParameterError, match="F_high_N"):
        clamping_to_carry_N(p, 50.0, F_low_N=500.0, F_high_N=1000.0)


# -- the stepper a co-simulation calls ----------------------------------------------------
def test_clamped_sheave_settles_where_bolt_forces_balance_the_clamping_force():
    stepper = ChainStepper(chain_case(1), groove="clamped", initial_driver_speed_rad_s=20.0)
    for _ in range(30):
        out = stepper.advance(5e-3, 20.0, tau_load_Nm=20.0, F_p_N=6000.0, F_s_N=6000.0)
    means = [stepper.advance(5e-3, 20.0, tau_load_Nm=20.0, F_p_N=6000.0, F_s_N=6000.0)
             for _ in range(10)]
    assert np.mean([m.F_axial_p_N for m in means]) == pytest.approx(6000.0, rel=0.05)
    assert np.mean([m.F_axial_s_N for m in means]) == pytest.approx(6000.0, rel=0.05)
    # the links run where their bolts are compressed: inside the radius at which the
    # (opened or closed) groove just touches them, eq. 83
    p = chain_case(1)
    two_tan = 2.0 * np.tan(p.beta0_rad)
    assert 0.03 < out.r_p_m < p.driver_radius_m - out.opening_p_m / two_tan
    assert 0.05 < out.r_s_m < p.driven_radius_m - out.opening_s_m / two_tan


def test_stronger_clamping_on_the_driver_raises_its_running_radius():
    radii = []
    for f_p in (4000.0, 9000.0):
        stepper = ChainStepper(chain_case(1), groove="clamped", initial_driver_speed_rad_s=20.0)
        outs = [stepper.advance(5e-3, 20.0, tau_load_Nm=20.0, F_p_N=f_p, F_s_N=6000.0)
                for _ in range(40)]
        radii.append(np.mean([o.r_p_m for o in outs[-10:]]))
    assert radii[1] > radii[0]


def test_state_round_trip_is_bit_identical():
    a = ChainStepper(chain_case(1), initial_driver_speed_rad_s=10.0)
    a.advance(2e-3, 200.0, tau_load_Nm=100.0)
    saved = a.get_state()
    first = a.advance(2e-3, 200.0, tau_load_Nm=100.0)
    a.set_state(saved)
    second = a.advance(2e-3, 200.0, tau_load_Nm=100.0)
    assert first == second


def test_imposed_driven_speed_is_held():
    stepper = ChainStepper(chain_case(1), initial_driver_speed_rad_s=30.0)
    out = stepper.advance(0.01, 50.0, w_out_rad_s=20.0)
    assert out.w_out_rad_s == 20.0


def test_bad_inputs_and_parameters_name_themselves():
    stepper = ChainStepper(chain_case(1))
    with pytest.raises(InputError, match="F_p_N"):
        stepper.advance(1e-3, 10.0, F_p_N=-1.0)
    with pytest.raises(InputError, match="tau_in_Nm"):
        stepper.advance(1e-3, float("nan"))
    with pytest.raises(ParameterError, match="case"):
        chain_case(4)
    with pytest.raises(ParameterError, match="clearance"):
        chain_case(1, "III")
    with pytest.raises(ParameterError, match="eps_max_m"):
        ClearanceLaw(1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.002, 0.001)
    with pytest.raises(ParameterError, match="groove"):
        ChainStepper(chain_case(1), groove="loose")


def test_table_5_1_preset_differs_from_appendix_c_where_the_sources_do():
    assert TABLE_5_1_CHAIN.link_mass_kg == 0.112
    assert TABLE_5_1_CHAIN.driver_inertia_kgm2 == TABLE_5_1_CHAIN.driven_inertia_kgm2 == 2.358
    assert APPENDIX_C_CONFIGURATION.link_mass_kg == 0.1125


def test_lugre_contacts_carry_a_bristle_state_and_transmit_like_continuous_coulomb():
    torque = {}
    for label, law in (("coulomb", TABLE_5_3_CASE_1), ("lugre", LUGRE_DEFAULT)):
        stepper = ChainStepper(replace(chain_case(1), friction=law),
                               initial_driver_speed_rad_s=30.0)
        outs = [stepper.advance(0.05, 50.0, w_out_rad_s=20.0) for _ in range(8)]
        torque[label] = np.mean([o.tau_out_Nm for o in outs[-2:]])
        if label == "lugre":
            in_contact = stepper.contact >= 0
            assert np.all(np.abs(stepper.z[in_contact]).max(axis=1) > 0.0)
            # pre-sliding deflection is bounded by g(v) / sigma0 (here 30 um)
            assert np.abs(stepper.z).max() <= LUGRE_DEFAULT.mu_s / LUGRE_DEFAULT.sigma0_per_m
    # both laws slide at about mu = 0.25: the same torque reaches the driven pulley
    assert torque["lugre"] == pytest.approx(torque["coulomb"], rel=0.2)
    assert torque["coulomb"] > 20.0


# -- the FMU contract adapter and the command line ----------------------------------------
def test_contract_adapter_reports_speeds_ratio_and_a_power_balance():
    from cvt_fmu.chain import ChainCVT

    model = ChainCVT(chain_case(1), initial_driver_speed_rad_s=30.0)
    u = {"tau_in": 40.0, "w_out": 20.0, "F_p": 7000.0, "F_s": 7000.0, "J_in_extra": 0.0}
    ys = [model.advance(0.005 * k, 0.005, u) for k in range(40)]
    y = ys[-1]
    assert set(y) == set(ChainCVT.output_names())
    assert y["ratio"] == pytest.approx(y["w_in"] / 20.0)
    assert 0.3 < y["ratio_geom"] < 3.0
    mean_eff = np.mean([v["efficiency"] for v in ys[-10:]])
    assert 0.2 < mean_eff < 1.0 and y["P_loss"] > 0.0
    assert y["torque_capacity"] > 40.0
    with pytest.raises(InputError, match="F_p"):
        model.advance(0.2, 0.005, dict(u, F_p=-5.0))


def test_cli_prints_json_and_writes_a_recording(tmp_path, capsys):
    import json

    from cvt_fmu.cli import main

    rrd = tmp_path / "chain.rrd"
    code = main(["chain", "--case", "2", "--clearance", "II", "--duration", "0.05",
                 "--json", "--rrd", str(rrd), "--no-progress"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("duration_s", "wall_s", "mean_torque_out_Nm", "link_passing_frequency_Hz"):
        assert np.isfinite(out[key])
    assert set(out["max_axial_force_N"]) == {"driver", "driven"}
    assert out["duration_s"] == pytest.approx(0.05)
    assert rrd.stat().st_size > 10_000


def test_cli_refuses_a_bad_duration(capsys):
    from cvt_fmu.cli import main

    assert main(["chain", "--duration", "-1", "--no-progress"]) == 2
    assert "duration" in capsys.readouterr().err


def test_decimation_does_not_touch_the_physics():
    fine = simulate_chain(chain_case(1), duration_s=0.04, record_interval_s=5e-4)
    coarse = simulate_chain(chain_case(1), duration_s=0.04, record_interval_s=1e-3)
    np.testing.assert_array_equal(fine["w_driver"][1::2], coarse["w_driver"])
    np.testing.assert_array_equal(fine["link_xy"][1::2], coarse["link_xy"])


def test_one_long_step_equals_many_short_ones():
    one = ChainStepper(replace(chain_case(1), friction=LUGRE_DEFAULT),
                       initial_driver_speed_rad_s=20.0)
    many = ChainStepper(replace(chain_case(1), friction=LUGRE_DEFAULT),
                        initial_driver_speed_rad_s=20.0)
    one.advance(0.01, 100.0, tau_load_Nm=50.0)
    for _ in range(10):
        many.advance(0.001, 100.0, tau_load_Nm=50.0)
    np.testing.assert_array_equal(one.get_state()[:-2], many.get_state()[:-2])


def test_sferra_widening_acts_only_under_torque():
    def final_state(deformation, tau):
        p = replace(chain_case(1), pulley_deformation=deformation)
        s = ChainStepper(p, initial_driver_speed_rad_s=20.0)
        s.advance(0.02, tau, tau_load_Nm=tau / 2)
        return s.get_state()

    # eq. 20: Delta is proportional to the torque, so nothing changes at zero torque
    np.testing.assert_array_equal(final_state(True, 0.0), final_state(False, 0.0))
    assert np.any(final_state(True, 200.0) != final_state(False, 200.0))


def test_the_contracts_friction_model_numbers_pick_the_laws():
    from cvt_fmu.chain import chain_for_friction_model
    from cvt_fmu.friction import FRICTION_LAWS, FRICTION_MODEL_IDS

    for number, name in FRICTION_MODEL_IDS.items():
        assert isinstance(chain_for_friction_model(number).friction, FRICTION_LAWS[name])
    assert chain_for_friction_model(2).friction == TABLE_5_3_CASE_2
    with pytest.raises(ParameterError, match="friction_model"):
        chain_for_friction_model(5)


def test_a_step_beyond_the_explicit_damper_limit_is_refused():
    from cvt_fmu.chain import max_time_step_s

    p = chain_case(1)
    # 4 b h / m < 2 with b3 = 3 kN s/m, m = 0.1125 kg: h < 1.9e-5 s, kept with a margin
    assert max_time_step_s(p) == pytest.approx(0.8 * 0.1125 / (2 * 3000.0))
    with pytest.raises(ParameterError, match="time_step_s"):
        ChainStepper(p, time_step_s=2e-5)


def _power_balance(stepper, advance, n_steps, dt):
    """Work in, energy stored and energy dissipated over ``n_steps`` calls of ``advance``."""
    e0 = stepper.energy_J() + stepper.kinetic_energy_J(0.5) - stepper.kinetic_energy_J(0.0)
    work = dissipated = 0.0
    for _ in range(n_steps):
        o = advance()
        work += (40.0 * o.w_in_mean_rad_s - o.tau_out_Nm * o.w_out_mean_rad_s
                 + o.P_clamp_W) * dt
        dissipated += (o.P_slip_W + o.P_damp_W + o.P_sheave_damp_W) * dt
    e1 = stepper.energy_J() + stepper.kinetic_energy_J(0.5) - stepper.kinetic_energy_J(0.0)
    return work, e1 - e0, dissipated


@pytest.mark.parametrize("groove", ["fixed", "clamped"])
def test_power_balance_closes_slip_and_damper_losses(groove):
    # no Sferra widening: it is a prescribed geometry, not a potential
    p = replace(chain_case(1), pulley_deformation=False)
    stepper = ChainStepper(p, groove=groove, initial_driver_speed_rad_s=30.0)

    def advance():
        return stepper.advance(0.005, 40.0, w_out_rad_s=20.0, F_p_N=7000.0, F_s_N=7000.0,
                               J_in_extra_kgm2=0.5)

    for _ in range(20):
        advance()
    work, stored, dissipated = _power_balance(stepper, advance, 20, 0.005)
    assert dissipated > 0.2 * work > 0.0
    assert abs(work - stored - dissipated) < 0.01 * work


def test_contract_adapter_losses_add_up():
    from cvt_fmu.chain import ChainCVT

    model = ChainCVT(chain_case(1), initial_driver_speed_rad_s=30.0)
    u = {"tau_in": 40.0, "w_out": 20.0, "F_p": 7000.0, "F_s": 7000.0, "J_in_extra": 0.5}
    y = [model.advance(0.005 * k, 0.005, u) for k in range(10)][-1]
    assert y["P_loss"] == pytest.approx(y["P_slip"] + y["P_mech_loss"] + y["P_pump"])
    assert y["P_pump"] == 0.0 and y["P_slip"] > 0.0 and y["P_mech_loss"] > 0.0
    assert y["P_in"] == pytest.approx(40.0 * y["w_in"])
    assert y["E_kin"] > 0.5 * (1.4516 + 0.5) * y["w_in"] ** 2 * 0.9
