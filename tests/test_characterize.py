"""Specification of the characterisation (cvt_fmu.characterize) and its CLI."""

import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from cvt_fmu import belt_steady
from cvt_fmu import characterize as ch
from cvt_fmu.cli import main
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    COMPACT_CAR_PUSH_BELT,
    TABLE_5_1_CHAIN,
    TABLE_5_4_BELT,
    BeltVariator,
    ChainVariator,
    ThrustRatioMap,
    gross_slip_mu,
    radii_from_ratio,
    shipped_map,
    thrust_ratio_literature,
)

BELT = COMPACT_CAR_PUSH_BELT


def test_a_literature_map_reproduces_the_relation_between_grid_points():
    grid = ch.default_grid(BELT, n_ratio=4, n_lambda=3, n_force=2)
    result = ch.characterize(BELT, ch.LiteratureRelations(BELT), grid)
    m = result.map
    # kappa is linear in ln(ratio) and in lambda: trilinear interpolation is exact off-grid
    for ratio, lam, force in [(0.57, 0.33, 12e3), (1.9, 0.81, 31e3), (1.0, 0.0, 5e3)]:
        assert m.kappa(ratio, lam, force) == pytest.approx(thrust_ratio_literature(ratio, lam))
    assert m.capacity(1.3, 2e4) == 1.0
    assert m.source == "literature"
    assert result.thrust_from_source.all()  # the literature source answers everywhere


@dataclass
class HalfDeclining:
    """A source that knows the thrust ratio and the loss only at low ratios, and a
    capacity factor."""

    name: str = "fake"

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        return 2.0 if ratio_geom < 1.0 else None

    def capacity_factor(self, ratio_geom, F_s_N):
        return 0.9

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return 0.25 * torque_ratio if ratio_geom < 1.0 else None


def test_declined_points_are_filled_from_the_literature_and_masked():
    grid = ch.default_grid(BELT, n_ratio=5, n_lambda=2, n_force=2)
    calls = []
    result = ch.characterize(BELT, HalfDeclining(), grid,
                             progress=lambda done, total: calls.append((done, total)))
    low = np.array(grid.ratio_geom) < 1.0
    assert result.thrust_from_source[low].all() and not result.thrust_from_source[~low].any()
    assert np.all(result.map.thrust_ratio[low] == 2.0)
    i_hi = int(np.argmax(~low))
    expected = thrust_ratio_literature(grid.ratio_geom[i_hi], grid.torque_ratio[1])
    assert result.map.thrust_ratio[i_hi, 1, 0] == pytest.approx(expected)
    assert result.capacity_from_source.all()
    assert np.array_equal(result.loss_from_source, result.thrust_from_source)
    assert np.all(result.map.torque_loss[~low] == 0.0)  # the preset's own losses alone
    assert result.map.torque_loss[0, 1, 0] == pytest.approx(0.25 * grid.torque_ratio[1])
    assert result.map.source == "fake+literature"
    assert calls[-1][0] == calls[-1][1]  # the progress reached the total


@pytest.mark.parametrize("name", sorted(ch.SHIPPED_MAPS))
def test_each_shipped_map_loads_and_covers_its_presets_ratio_range(name):
    m = shipped_map(name)
    assert isinstance(m, ThrustRatioMap)
    preset = ch.SHIPPED_MAPS[name].preset
    assert preset.map_name == name  # the preset reads the map made for it
    assert m.ratio_geom[0] == pytest.approx(preset.ratio_geom_min)
    assert m.ratio_geom[-1] == pytest.approx(preset.ratio_geom_max)
    grid = ch.SHIPPED_MAPS[name].grid()  # made on the grid its settings say
    for axis in ("ratio_geom", "torque_ratio", "clamping_force_N"):
        assert np.allclose(getattr(m, axis), getattr(grid, axis), rtol=1e-12), axis
    # (the rig chain needs up to 4.3 times F_s on the primary in overdrive)
    assert np.all(m.thrust_ratio > 0.3) and np.all(m.thrust_ratio < 5.0)
    assert np.all(m.capacity_factor > 0.1) and np.all(m.capacity_factor <= 1.2)


def test_a_map_of_the_wrong_kind_is_refused():
    from dataclasses import replace

    from cvt_fmu.errors import ParameterError

    with pytest.raises(ParameterError, match="map_name = 'table_5_1_chain' is not a belt map"):
        replace(BELT, map_name="table_5_1_chain")
    with pytest.raises(ParameterError, match="map_name"):
        shipped_map("no_such_map")


@pytest.mark.parametrize("command", [["belt"], ["chain"], ["belt", "--preset", "TABLE_5_4_BELT"]])
def test_the_bare_command_regenerates_the_shipped_map(tmp_path, command):
    out = tmp_path / "map.npz"
    assert main(["characterize", *command, "--out", str(out), "--no-progress"]) == 0
    name = "table_5_4_belt" if "--preset" in command else command[0]
    made, shipped = np.load(out), np.load(ch.shipped_map_path(name))
    assert set(made.files) == set(shipped.files)
    for key in shipped.files:
        assert np.array_equal(made[key], shipped[key]), key


def test_cli_writes_a_map_the_model_reads(tmp_path, capsys):
    out = tmp_path / "belt.npz"
    code = main(["characterize", "belt", "--source", "literature", "--out", str(out),
                 "--ratios", "3", "--lambdas", "2", "--forces", "2", "--json",
                 "--no-progress"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["grid"] == [3, 2, 2] and summary["source"] == "literature"
    m = ThrustRatioMap.from_npz(out)
    assert m.thrust_ratio.shape == (3, 2, 2)


def test_cli_refuses_a_bad_grid_with_one_line(tmp_path, capsys):
    code = main(["characterize", "chain", "--ratios", "1", "--out", str(tmp_path / "x.npz"),
                 "--no-progress"])
    assert code == 2
    assert "--ratios" in capsys.readouterr().err


def test_a_held_primary_sheave_reacts_with_the_force_that_held_it():
    from dataclasses import replace

    from cvt_fmu import chain

    # equal radii, no torque, at rest: the two clamped sheaves are mirror images
    cfg = replace(chain.APPENDIX_C_CONFIGURATION, driver_radius_m=0.09, driven_radius_m=0.09)
    force = 8000.0
    clamped = chain.ChainStepper(cfg, groove="clamped")
    clamped.advance(0.3, 0.0, w_out_rad_s=0.0, F_p_N=force, F_s_N=force)
    c = clamped.advance(0.05, 0.0, w_out_rad_s=0.0, F_p_N=force, F_s_N=force)
    assert c.F_axial_p_N == pytest.approx(c.F_axial_s_N, rel=1e-3)
    assert c.opening_p_m == pytest.approx(c.opening_s_m, rel=1e-2)
    # hold the primary sheave where the clamping put it: the bolts' reaction on it is the
    # clamping force that held it there (F_p is then ignored), the sheave does not move
    held = chain.ChainStepper(cfg, groove="primary_held", primary_opening_m=c.opening_p_m)
    held.set_state(clamped.get_state())
    held.advance(0.3, 0.0, w_out_rad_s=0.0, F_p_N=5e4, F_s_N=force)
    h = held.advance(0.05, 0.0, w_out_rad_s=0.0, F_p_N=5e4, F_s_N=force)
    assert h.opening_p_m == c.opening_p_m
    assert h.F_axial_p_N == pytest.approx(force, rel=0.03)  # measured 1.4 % above
    assert h.F_axial_s_N == pytest.approx(force, rel=0.01)  # the clamped one balances F_s


def test_the_belt_map_off_grid_matches_the_steady_wrap_within_5_percent():
    grid = ch.default_grid(BELT, n_ratio=5, n_lambda=11, n_force=2)
    source = ch.DetailedBeltSource(BELT)
    result = ch.characterize(BELT, source, grid)
    m = result.map
    assert result.thrust_from_source.all() and result.capacity_from_source.all()
    assert m.source == "belt_steady"
    assert source.saturated  # underdrive points past lambda_max hold the limit value
    for ratio, lam, force in [(0.55, 0.33, 17e3), (1.13, 0.71, 31e3), (1.9, 0.47, 12e3),
                              (2.2, 0.15, 26e3)]:
        fresh = belt_steady.thrust_ratio_steady(ratio, lam, BELT)
        assert m.kappa(ratio, lam, force) == pytest.approx(fresh, rel=0.05)


def test_a_map_of_the_deflected_wrap_matches_it_off_the_grid_within_5_percent():
    grid = ch.default_grid(BELT, n_ratio=4, n_lambda=6, n_force=2)
    source = ch.DetailedBeltSource(BELT, sheave_deflection=True)
    result = ch.characterize(BELT, source, grid)
    assert result.thrust_from_source.all()
    assert result.map.source == "belt_steady_deflected+literature"
    for ratio, lam, force in [(0.55, 0.33, 17e3), (1.13, 0.71, 31e3), (1.9, 0.47, 12e3)]:
        fresh = belt_steady.thrust_ratio_deflected(ratio, lam, force, BELT)
        # the force axis matters here (the amplitudes follow the load), unlike rigid sheaves
        assert result.map.kappa(ratio, lam, force) == pytest.approx(fresh, rel=0.05)


def test_the_reduced_belt_at_the_maps_holding_force_carries_the_steady_wraps_torque():
    # the limit lambda_max moves with the ratio: the kink needs the shipped density
    grid = ch.default_grid(BELT, n_ratio=7, n_lambda=21, n_force=2)
    m = ch.characterize(BELT, ch.DetailedBeltSource(BELT), grid).map
    F_s = 18e3
    for ratio in (0.8, 1.9):  # off the ratio grid; the primary saturates first at 1.9
        lam_max = belt_steady.max_torque_ratio(ratio, BELT)
        r_p, _ = radii_from_ratio(ratio, BELT)
        detailed = lam_max * torque_capacity_Nm(F_s, r_p, gross_slip_mu(BELT.friction_law),
                                                BELT.half_sheave_angle_rad)
        assert (lam_max < 1.0) == (ratio > 1.0)
        reduced = BeltVariator(BELT, thrust_map=m, ratio_geom_start=ratio)
        F_p = m.kappa(ratio, lam_max, F_s) * F_s  # the map's holding force at the limit
        y = reduced.advance(0.0, 0.01, dict(tau_in=0.0, w_out=100.0, F_p=F_p, F_s=F_s,
                                            J_in_extra=0.0))
        assert y["torque_capacity"] == pytest.approx(detailed, rel=0.05)


RIG_BELT = TABLE_5_4_BELT


def test_the_rig_belts_shipped_map_is_its_steady_wrap_off_the_grid_within_5_percent():
    m = shipped_map("table_5_4_belt")
    assert m.source == "belt_steady"  # every entry from the detailed model
    reduced = BeltVariator(RIG_BELT)  # reads the preset's shipped map
    assert reduced.thrust_map is not None and reduced.thrust_map.source == m.source
    for ratio, lam, force in [(0.55, 0.33, 17e3), (0.9, 0.62, 23e3), (1.13, 0.71, 31e3),
                              (1.45, 0.47, 12e3), (1.85, 0.15, 26e3)]:
        lam_max = belt_steady.max_torque_ratio(ratio, RIG_BELT)
        assert lam < lam_max  # a holding force exists there
        fresh = belt_steady.thrust_ratio_steady(ratio, lam, RIG_BELT)
        assert reduced.thrust_ratio(ratio, lam, force) == pytest.approx(fresh, rel=0.05)


def test_the_rig_belt_at_its_maps_holding_force_carries_the_steady_wraps_torque():
    m = shipped_map("table_5_4_belt")
    F_s = 18e3
    for ratio in (0.7, 1.6):  # off the ratio grid; the primary saturates first at 1.6
        lam_max = belt_steady.max_torque_ratio(ratio, RIG_BELT)
        r_p, _ = radii_from_ratio(ratio, RIG_BELT)
        detailed = lam_max * torque_capacity_Nm(
            F_s, r_p, gross_slip_mu(RIG_BELT.friction_law), RIG_BELT.half_sheave_angle_rad)
        reduced = BeltVariator(RIG_BELT, ratio_geom_start=ratio)
        F_p = m.kappa(ratio, lam_max, F_s) * F_s  # the map's holding force at the limit
        y = reduced.advance(0.0, 0.01, dict(tau_in=0.0, w_out=100.0, F_p=F_p, F_s=F_s,
                                            J_in_extra=0.0))
        assert y["torque_capacity"] == pytest.approx(detailed, rel=0.05)


def test_spreading_the_grid_over_processes_gives_the_same_map_and_records():
    grid = ch.default_grid(BELT, n_ratio=4, n_lambda=11, n_force=2)
    serial, spread = ch.DetailedBeltSource(BELT), ch.DetailedBeltSource(BELT)
    one = ch.characterize(BELT, serial, grid)
    two = ch.characterize(BELT, spread, grid, workers=2)
    assert np.array_equal(one.map.thrust_ratio, two.map.thrust_ratio)
    assert np.array_equal(one.map.capacity_factor, two.map.capacity_factor)
    assert np.array_equal(one.thrust_from_source, two.thrust_from_source)
    assert serial.saturated and sorted(serial.saturated) == sorted(spread.saturated)


def test_cli_refuses_a_bad_worker_count_with_one_line(capsys, tmp_path):
    assert main(["characterize", "belt", "--workers", "0", "--no-progress",
                 "--out", str(tmp_path / "never.npz")]) == 2
    assert not (tmp_path / "never.npz").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "workers" in err[0]


@dataclass
class RunsOffTheAskedRatio:
    """A rig that settles 3 % above the ratio it was asked for, where its thrust ratio is
    the power law 2 i^-1.5 of the ratio it runs at; it declines lambda = 0.5 at ratio 1."""

    name: str = "shifted"
    declined: list = None

    def __post_init__(self):
        self.declined = []

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        if ratio_geom == 1.0 and torque_ratio == 0.5:
            self.declined.append((ratio_geom, torque_ratio, F_s_N, "no bracket"))
            return None
        return 2.0 * (1.03 * ratio_geom) ** -1.5 * (1.0 + torque_ratio)

    def answered_ratio(self, ratio_geom, torque_ratio, F_s_N):
        return 1.03 * ratio_geom

    def capacity_factor(self, ratio_geom, F_s_N):
        return None if F_s_N > 20e3 else 0.5

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return 0.1


def test_answers_at_a_shifted_ratio_are_moved_onto_the_grid_and_gaps_filled_from_neighbours():
    grid = ch.Grid(ratio_geom=(0.5, 1.0, 2.0), torque_ratio=(0.0, 0.5, 1.0),
                   clamping_force_N=(10e3, 30e3))
    result = ch.characterize(BELT, RunsOffTheAskedRatio(), grid, fill="neighbours")
    m = result.map
    for a, ratio in enumerate(grid.ratio_geom):
        for b, lam in enumerate(grid.torque_ratio):
            if (ratio, lam) == (1.0, 0.5):
                continue
            # a power law in ratio is moved exactly, the top end by extrapolation
            assert m.thrust_ratio[a, b, 0] == pytest.approx(2.0 * ratio**-1.5 * (1 + lam),
                                                            rel=1e-9)
    # the declined entry: between its neighbours in lambda, not the literature's value
    assert not result.thrust_from_source[1, 1, 0]
    assert m.thrust_ratio[1, 1, 0] == pytest.approx(0.5 * (m.thrust_ratio[1, 0, 0]
                                                           + m.thrust_ratio[1, 2, 0]))
    # the capacity declined at 30 kN: held from 10 kN
    assert np.all(m.capacity_factor[:, 1] == 0.5) and not result.capacity_from_source[:, 1].any()
    assert np.allclose(m.torque_loss, 0.1)


def test_an_odd_answer_at_the_end_of_a_row_is_not_extrapolated_far():
    ratios = (0.5, 0.561, 0.63, 0.707)
    ran = np.array([0.577, 0.592, 0.652, 0.727]).reshape(4, 1, 1)
    values = np.array([2.155, 2.821, 2.405, 1.979]).reshape(4, 1, 1)  # measured at the rig
    moved = ch._onto_grid_ratios(ratios, ran, values, np.ones_like(values, dtype=bool))
    # the grid's 0.5 lies 14 % below the first answer: at most half a step (5.8 %) of
    # extrapolation, on the slope to an answer a step away, then held
    assert 1.9 < moved[0, 0, 0] < 2.155 and np.all(moved > 0)


# -- the rig chain's shipped map against the multibody chain, off the grid -------------------
RIG_CHAIN = dataclasses.replace(TABLE_5_1_CHAIN, lubrication_flow_m3_s=0.0,
                                leakage_conductance_m3_s_Pa=0.0)  # the rig has no pump


def _rig_chain_formula_Nm(ratio, force):
    r_p, _ = radii_from_ratio(ratio, RIG_CHAIN)
    return torque_capacity_Nm(force, r_p, 0.25, math.radians(15.0))


@pytest.mark.parametrize("ratio, lam, force", [(1.19, 0.7, 7.0e3), (0.6, 0.5, 6.0e3)])
def test_the_rig_chain_holds_its_ratio_and_delivers_the_torque_of_the_multibody_chain(
        ratio, lam, force):
    m = shipped_map("table_5_1_chain")
    assert m.source.startswith("chain.ChainCVT")
    tau = lam * m.capacity(ratio, force) * _rig_chain_formula_Nm(ratio, force)
    detailed = ch.chain_zero_shift_thrust(RIG_CHAIN, ratio, tau, force)
    assert detailed["converged"]
    # compared where the chain settled (it runs a few per cent off where it was laid)
    ratio_run = detailed["ratio_run"]
    lam_run = tau / (m.capacity(ratio_run, force) * _rig_chain_formula_Nm(ratio_run, force))
    reduced = ChainVariator(RIG_CHAIN, ratio_geom_start=ratio_run)  # reads the shipped map
    kappa = reduced.thrust_ratio(ratio_run, lam_run, force)
    # measured +0.0 % / +1.2 % (kappa 1.018 / 2.456 against 1.018 / 2.426)
    assert kappa == pytest.approx(detailed["kappa"], rel=0.05)
    u = dict(tau_in=tau, w_out=20.0, F_p=kappa * force, F_s=force, J_in_extra=0.0)
    y = [reduced.advance(0.01 * k, 0.01, u) for k in range(300)][-1]
    assert y["ratio_geom"] == pytest.approx(ratio_run, rel=1e-3)  # held
    # the torque delivered, the chain's loss included (measured +0.1 % / +1.5 %)
    assert y["tau_out"] == pytest.approx(detailed["tau_out_Nm"], rel=0.05)


def test_the_rig_chains_capacity_is_the_torque_the_multibody_chain_carries():
    ratio, force = 1.5, 5.2e3  # off the grid
    reduced = ChainVariator(RIG_CHAIN, ratio_geom_start=ratio)
    y = reduced.advance(0.0, 0.01, dict(tau_in=0.0, w_out=20.0, F_p=force, F_s=force,
                                        J_in_extra=0.0))
    carried = ch.chain_carried_torque_Nm(RIG_CHAIN, ratio, force)
    # measured 76.3 against 77.1 N.m (-1.0 %); the formula would say 199 N.m
    assert y["torque_capacity"] == pytest.approx(carried, rel=0.05)
    assert carried < 0.6 * _rig_chain_formula_Nm(ratio, force)
