"""Transient metal V-belt CVT (3.2, 3.3, 5.3): what the passes must show.

Each statement below is a claim of the dissertation (section 5.3) or of the model's
construction (constraints, limits); docs/belt.md reports the numbers and the claims
that do not come out.
"""

import dataclasses
import math

import numpy as np
import pytest

from cvt_fmu import friction as fr
from cvt_fmu.belt import (
    Regularisation,
    inlet_objective,
    operating_point,
    run_belt_pass,
)
from cvt_fmu.belt_params import (
    APPENDIX_A_INITIAL_CONDITIONS,
    APPENDIX_A_INPUT_DATA,
    DESIGN_VARIABLES_M,
    BeltCvtParameters,
    InletForces,
)
from cvt_fmu.errors import ParameterError
from cvt_fmu.geometry import wrap_angles_rad

BETA0 = APPENDIX_A_INPUT_DATA.half_sheave_angle_rad


@pytest.fixture(scope="module")
def passes():
    return {m: run_belt_pass(model=m) for m in (1, 2, 3)}


# -- the Appendix A case ----------------------------------------------------------------
@pytest.mark.parametrize("model", [1, 2])
def test_models_1_and_2_carry_element_through_the_wrap(passes, model):
    passed = passes[model]
    assert passed.completed
    assert passed.exit_pulley in ("driver", "driven")
    theta_end = passed.result["theta_rad"][-1]
    assert theta_end == pytest.approx(passed.meta["alpha_end_rad"], rel=1e-6)


@pytest.mark.parametrize("model", [1, 2, 3])
def test_belt_length_holds_along_the_run(passes, model):
    length = passes[model].result["belt_length_m"]
    assert np.max(np.abs(length / length[0] - 1.0)) < 1e-6


def test_driver_element_slows_at_onset_then_recovers(passes):
    # 5.3.1, Fig. 5.14: the element's angular speed on the driver drops at the onset
    # and rises again after the wedge centre
    for m in (1, 2):
        res = passes[m].result
        w = res["theta_dot_rad_s"]
        i_min = int(np.argmin(w))
        assert w[i_min] < 0.9 * w[0]
        assert 0 < i_min < len(w) - 1
        assert w[-1] > w[i_min] + 0.1 * (w[0] - w[i_min])


def test_driver_axial_force_is_highest_at_onset(passes):
    # Fig. 5.16: the axial force peaks in the first tenth of the pass
    for m in (1, 2, 3):
        res = passes[m].result
        t_peak = res.time_s[np.argmax(res["axial_force_N"])]
        assert t_peak < 0.1 * res.time_s[-1]


def _bend(passed):
    return np.max(np.abs(passed.result["beta_rad"] - BETA0))


def _radius_excursion(passed):
    r = passed.result["r_m"]
    return np.max(np.abs(r - r[0]))


def test_model_1_needs_more_axial_force_and_bends_sheaves_more(passes):
    # Figs. 5.12, 5.16, with Appendix A's deformation (time rate of eq. 20)
    f1, f2 = passes[1].max_axial_force_N["driver"], passes[2].max_axial_force_N["driver"]
    assert f1 > f2
    assert _bend(passes[1]) > _bend(passes[2])


def test_sheave_bending_follows_the_radii_not_the_axial_force(passes):
    # Eq. 20 makes Delta a function of torque and r/r' only: the friction law can bend
    # the sheaves only by moving r. Model 1's driver radius runs further from its inlet
    # value than model 2's. With the time rate of eq. 20 (Delta - Delta_0 follows the
    # change of eq. 20) the larger excursion bends more; with eq. 20 itself Delta falls
    # as r/r' rises, so the same excursion bends less: the order flips between the
    # readings while the axial-force order stays (docs/belt.md).
    assert _radius_excursion(passes[1]) > _radius_excursion(passes[2])
    sferra = dataclasses.replace(APPENDIX_A_INPUT_DATA, deformation="sferra")
    s1, s2 = (run_belt_pass(model=m, params=sferra) for m in (1, 2))
    assert s1.max_axial_force_N["driver"] > s2.max_axial_force_N["driver"]
    assert _bend(s1) < _bend(s2)


def test_inactive_arc_forms_on_the_driven_wrap(passes):
    # Fig. 5.13: the driven compression falls from the inlet to a negligible level
    for m in (1, 2):
        q2 = passes[m].result["Q2_N"]
        assert q2[-1] < 0.15 * q2[0]
        assert np.all(np.diff(q2[len(q2) // 4:]) < 0)


def test_driver_compression_falls_then_builds_up(passes):
    # Fig. 5.13: Q decreases as the element wedges in, and builds up past the wedge centre
    for m in (1, 2):
        q = passes[m].result["Q_N"]
        i_min = int(np.argmin(q))
        assert q[i_min] < 0.8 * q[0]
        assert q[-1] > q[i_min] * 1.05


def test_model_3_band_runs_faster_than_element(passes):
    res = passes[3].result
    for key in ("v_band_element_m_s", "v_band_element2_m_s"):
        assert np.mean(res[key] > 0) > 0.9


def test_band_slip_raises_the_driver_axial_force_at_equal_element_friction(passes):
    # 5.3.2, Fig. 5.24: "since the losses due to slip are higher ..., the axial forces
    # ... are higher than those observed in the previous model". Model 3 with model 2's
    # element-pulley law isolates the band slip: its peak exceeds model 2's. Appendix A's
    # own model-3 element law (ff 1.3, Stribeck slope 2, against 1.85 and 4) lowers the
    # peak by more, which is why model 3 as listed stays below model 2 (docs/belt.md).
    f2 = passes[2].max_axial_force_N["driver"]
    band_slip_only = run_belt_pass(model=3, element_law=fr.APPENDIX_A_BELT_MODEL_2)
    assert band_slip_only.max_axial_force_N["driver"] > 1.01 * f2
    law_only = run_belt_pass(model=2, element_law=fr.APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY)
    assert law_only.max_axial_force_N["driver"] < 0.95 * f2
    assert passes[3].max_axial_force_N["driver"] < f2


def test_model_3_as_printed_lets_the_compression_change_sign(passes):
    # eqs. 50-52 hold no unilateral limit: Q falls through zero on both pulleys although
    # 3.3.1 assumes an element "can only undergo compression" (docs/belt.md)
    res = passes[3].result
    assert res["Q_N"].min() < 0.0 and res["Q2_N"].min() < 0.0


def test_unilateral_forces_give_inactive_arcs_on_both_pulleys_in_model_3(passes):
    # Fig. 5.21: with the assumption enforced, Q stops at zero and stays there over an
    # inactive arc on the driver and on the driven pulley
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, unilateral_forces=True)
    passed = run_belt_pass(model=3, params=params)
    assert passed.completed
    res = passed.result
    t = res.time_s
    for q_key, t_key in (("Q_N", "T_N"), ("Q2_N", "T2_N")):
        q = res[q_key]
        assert q.min() >= 0.0 and res[t_key].min() >= 0.0
        idle = q < 0.01 * q[0]
        assert np.sum(np.diff(t)[idle[1:]]) > 0.1 * t[-1]  # idle for > 10 % of the pass
    # the belt-length constraint still holds
    lengths = res["belt_length_m"]
    assert np.max(np.abs(lengths / lengths[0] - 1.0)) < 1e-6


def test_printed_tangential_rates_run_the_compression_against_the_pulley_friction():
    # Statics of a compressed element segment pushed forward by the pulley with a force
    # f: Q_front = Q_rear + f, so an element moving forward sees Q rise. Eqs. 33a (and
    # 12, 14, 32a) as printed make Q fall under the same forward friction; their
    # negatives ("material") make it rise. With no band friction the pulley is the only
    # tangential force; the first 3 ms on the driver (docs/belt.md).
    no_band = fr.ConstantCoulomb(mu0=0.0)
    for rates, sign in (("printed", -1.0), ("material", 1.0)):
        params = dataclasses.replace(APPENDIX_A_INPUT_DATA, tangential_rates=rates)
        res = run_belt_pass(model=1, params=params, band_law=no_band, t_max_s=0.003).result
        assert np.all(res["friction_tangential_N_per_rad"][1:] > 0.0)  # forward on it
        assert sign * (res["Q_N"][-1] - res["Q_N"][0]) > 300.0
    # the material reading does not carry Appendix A's case through the wrap
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, tangential_rates="material")
    passed = run_belt_pass(model=1, params=params)
    assert not passed.completed and passed.end_reason == "driven radius out of groove"


@pytest.mark.parametrize("model", [1, 2])
def test_unilateral_forces_leave_models_1_and_2_unchanged(passes, model):
    # their T and Q stay far from zero with design_variables.m
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, unilateral_forces=True)
    res = run_belt_pass(model=model, params=params).result
    for key in ("Q_N", "Q2_N", "T_N", "axial_force_N", "omega2_rad_s"):
        np.testing.assert_array_equal(res[key], passes[model].result[key])


# -- construction limits -----------------------------------------------------------------
@pytest.mark.parametrize("model", [1, 3])
def test_deformation_off_gives_rigid_radius_exactly(model):
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, deformation="off")
    res = run_belt_pass(model=model, params=params, t_max_s=0.004).result
    assert np.array_equal(res["R_m"], res["r_m"])
    assert np.array_equal(res["R2_m"], res["r2_m"])
    assert np.all(res["beta_rad"] == BETA0)


def test_deformation_on_moves_pitch_radius_by_eq22():
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, deformation="sferra")
    res = run_belt_pass(model=1, params=params, t_max_s=0.004).result
    rel = np.abs(res["R_m"] / res["r_m"] - 1.0)
    k = (1 + math.cos(BETA0) ** 2) / math.sin(2 * BETA0)
    # |R/r - 1| = Delta K |cos(theta - theta_c)|, bounded by Delta K
    assert np.all(rel <= res["delta_rad"] * k * (1 + 1e-12))
    assert rel.max() > 0.2 * res["delta_rad"].max() * k


def test_friction_swap_changes_only_the_friction(passes):
    # model 1 with model 2's law is model 2: the models differ by the law alone
    swapped = run_belt_pass(model=1, element_law=fr.APPENDIX_A_BELT_MODEL_2)
    np.testing.assert_array_equal(swapped.result["R_m"], passes[2].result["R_m"])
    # a constant law shows up as a constant mu and nothing else
    const = run_belt_pass(model=1, element_law=fr.ConstantCoulomb(mu0=0.2), t_max_s=0.003)
    assert np.all(const.result["mu_b"] == 0.2)
    assert np.all(const.result["mu_b2"] == 0.2)


def test_regularisation_barely_acts_in_the_appendix_case(passes):
    # the floors of eq. 29 leave the driver torque balance met to 0.1 % of tau_in
    for m in (1, 2, 3):
        residual = passes[m].result["driver_torque_residual_Nm"]
        assert np.max(np.abs(residual)) < 1e-3 * APPENDIX_A_INPUT_DATA.input_torque_Nm


def test_pass_converges_with_tolerance():
    coarse = run_belt_pass(model=2, rtol=1e-6)
    fine = run_belt_pass(model=2, rtol=1e-10, max_step_s=2e-5)
    assert coarse.duration_s == pytest.approx(fine.duration_s, rel=1e-5)
    for key in ("T_N", "Q_N", "omega2_rad_s", "R_m"):
        assert coarse.result[key][-1] == pytest.approx(fine.result[key][-1], rel=1e-4)


def _driven_inlet_tension_bound_N(mu_max):
    """Least driven inlet tension T' that can carry the load (docs/belt.md).

    Summed normal equations of the driven band and element (35b + 36b), R'_ddot and
    R'_dot neglected: ``2 B2' dN'/dtheta = (T' - Q') - sigma v'^2``, B2' ~ sin(beta0).
    The torque of eq. 38 needs ``dN'/dtheta >= tau_l / (2 mu_max R' alpha')``.
    """
    p, ic = APPENDIX_A_INPUT_DATA, APPENDIX_A_INITIAL_CONDITIONS
    sigma = p.band_density_kg_m + p.element_density_kg_m
    v2 = ic.r_s_m * ic.theta_dot_ratio * p.primary_speed_rad_s * ic.r_p_m / ic.r_s_m
    alpha2 = wrap_angles_rad(ic.r_p_m, ic.r_s_m, p.centre_distance_m)[1]
    wedge = p.load_torque_Nm / (mu_max * ic.r_s_m * alpha2)  # 2 dN'/dtheta
    return DESIGN_VARIABLES_M.compression_s_N + sigma * v2**2 + math.sin(BETA0) * wedge


def test_design_variables_cannot_carry_the_load_on_the_driven_pulley(passes):
    # T2_init = 578 N lies > 1 kN below the bound (1830 N with mu_max = 0.45, above the
    # peak of every Appendix A law; 1950 N with model 1's 0.25): with
    # T' - Q' below sigma v'^2 the sheaves would have to pull on the belt
    assert DESIGN_VARIABLES_M.tension_s_N < _driven_inlet_tension_bound_N(0.45) - 1000.0
    for m in (1, 2):
        res = passes[m].result
        sigma = APPENDIX_A_INPUT_DATA.band_density_kg_m + APPENDIX_A_INPUT_DATA.element_density_kg_m
        sigma_v2 = sigma * (res["R2_m"] * res["theta2_dot_rad_s"]) ** 2
        short = res["T2_N"] - res["Q2_N"] < sigma_v2
        assert np.all(short)
        assert np.all(res["wedge_force2_N_per_rad"] < 0.0)
        # so the belt brakes the driven pulley once the element overruns it ...
        obj = inlet_objective(passes[m], APPENDIX_A_INPUT_DATA.load_torque_Nm)
        assert obj.incomplete == 0.0 and obj.negative_forces == 0.0
        assert obj.load_mismatch > 0.5
        # ... and the dissertation's criterion still holds: the driven pulley keeps
        # turning forward while its speed decreases (5.3.1)
        w2 = res["omega2_rad_s"]
        assert 0.0 < w2[-1] < w2[0]


def test_a_failed_pass_is_not_completed():
    # an element with no compression and no tension flies out of the driver groove
    passed = run_belt_pass(model=1, inlet=InletForces(0.0, 0.0, 0.0, 0.0))
    assert not passed.completed
    assert passed.exit_pulley is None
    assert passed.end_reason in ("driver radius out of groove", "driven radius out of groove",
                                 "element stopped") or passed.end_reason.startswith(
        "integration failed")


# -- the reduced-order interface ---------------------------------------------------------
def test_operating_point_meets_the_demanded_torque_after_shooting():
    op = operating_point(1.5, 200.0, 20000.0)
    assert op.ratio == 1.5 and op.load_torque_Nm == pytest.approx(300.0)
    assert op.completed
    # the shot driven tension makes the belt carry the load on average
    assert op.transmitted_torque_Nm == pytest.approx(300.0, rel=1e-3)
    assert op.F_p_N > 0.0 and op.F_s_N > 0.0
    assert op.thrust_ratio == pytest.approx(op.F_p_N / op.F_s_N)


# -- bad input -----------------------------------------------------------------------------
def test_bad_parameters_name_the_parameter_and_range():
    with pytest.raises(ParameterError, match="half_sheave_angle_rad"):
        BeltCvtParameters(half_sheave_angle_rad=1.0)
    with pytest.raises(ParameterError, match="deformation"):
        BeltCvtParameters(deformation="bent")
    with pytest.raises(ParameterError, match="tangential_rates"):
        BeltCvtParameters(tangential_rates="backwards")
    with pytest.raises(ParameterError, match="unilateral_eps_N"):
        Regularisation(unilateral_eps_N=0.0)
    with pytest.raises(ParameterError, match="tension_p_N"):
        InletForces(-1.0, 0.0, 0.0, 0.0)
    with pytest.raises(ParameterError, match="model"):
        run_belt_pass(model=4)
    with pytest.raises(ParameterError, match="v_eps_m_s"):
        Regularisation(v_eps_m_s=0.0)
    with pytest.raises(ParameterError, match="r_p_m"):
        dataclasses.replace(APPENDIX_A_INITIAL_CONDITIONS, r_p_m=-0.1)


def test_presets_carry_appendix_a_numbers():
    p, ic, dv = APPENDIX_A_INPUT_DATA, APPENDIX_A_INITIAL_CONDITIONS, DESIGN_VARIABLES_M
    assert p.primary_speed_rad_s == pytest.approx(2000 * math.pi / 30)
    assert (p.input_torque_Nm, p.load_torque_Nm) == (200.0, 100.0)
    assert ic.r_p_m == pytest.approx(0.0762) and ic.r_s_m == pytest.approx(0.1143)
    assert dv.as_tuple() == (2019.0, 1461.0, 578.0, 802.0)


# -- command line and figures -----------------------------------------------------------
def test_cli_json_reports_the_pass(capsys):
    import json

    from cvt_fmu.cli import main

    assert main(["belt-pass", "--model", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["completed"] is True and out["exit_pulley"] in ("driver", "driven")
    assert out["duration_s"] > 0.0
    assert set(out["max_axial_force_N"]) == {"driver", "driven"}


@pytest.mark.slow
def test_figures_are_written(passes, tmp_path):
    # slow: 15 PNGs take ~2 s each on the shared CI machine
    from cvt_fmu.plots.belt import write_figures

    paths = write_figures(passes[3], tmp_path)
    assert len(paths) == 15
    assert all(p.stat().st_size > 1000 for p in paths)


def test_split_and_balance_figures_are_written(passes, tmp_path):
    from cvt_fmu.plots.belt import write_driven_balance_figure, write_overlay_figure

    paths = [
        write_overlay_figure({"model 2": passes[2], "model 3": passes[3]}, tmp_path, "split",
                             "axial force", [("axial_force{s}_N", "")], "F_z [N]"),
        write_driven_balance_figure({"model 1": passes[1]}, tmp_path, sigma_kg_m=3.5,
                                    load_torque_Nm=100.0),
    ]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_cli_unilateral_flag_keeps_model_3_compression_non_negative(capsys):
    import json

    from cvt_fmu.cli import main

    assert main(["belt-pass", "--model", "3", "--unilateral", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["completed"] is True and out["unilateral_forces"] is True
    assert min(out["min_Q_N"].values()) >= 0.0


def test_model_3_driven_band_element_velocity_passes_near_zero_with_eq20_deformation():
    # 5.3.2, Fig. 5.19: the band mostly runs faster than the element, with a short
    # interval of near-zero relative velocity on the driven pulley. Here it appears
    # with Delta from eq. 20 (deformation="sferra"), not with Appendix A's default.
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, deformation="sferra")
    res = run_belt_pass(model=3, params=params).result
    v_be2 = res["v_band_element2_m_s"]
    assert np.mean(v_be2 > 0) > 0.6
    assert np.min(np.abs(v_be2)) < 0.01


def test_shooting_finds_inlet_forces_that_meet_the_load():
    from cvt_fmu.belt import solve_inlet_forces

    sol = solve_inlet_forces(model=1, time_budget_s=60.0)
    assert sol.objective.total < 1e-6
    passed = run_belt_pass(model=1, inlet=sol.inlet)
    assert passed.completed
    # meeting the load on average means the driven speed returns to its start
    w2 = passed.result["omega2_rad_s"]
    assert w2[-1] == pytest.approx(w2[0], rel=1e-4)
    # only the driven tension moved from design_variables.m, above the analytic bound
    assert sol.inlet.tension_s_N > _driven_inlet_tension_bound_N(0.25)
    assert sol.inlet.tension_p_N == DESIGN_VARIABLES_M.tension_p_N
    assert sol.inlet.compression_s_N == DESIGN_VARIABLES_M.compression_s_N
