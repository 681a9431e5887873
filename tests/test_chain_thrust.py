"""The rig chain's thrust ratio by Ide's method (zero shift rate) and its torque loss.

``characterize.chain_zero_shift_thrust`` (``cvt_fmu.chain.thrust``): both sheaves of the
multibody chain clamped by forces, ``F_p = k F_s`` searched until the running ratio stops
moving;
``DetailedChainSource.thrust_ratio`` / ``torque_loss`` at ``tau_in = lambda T_max``.
"""

import math
from dataclasses import replace

import pytest

from cvt_fmu import characterize as ch
from cvt_fmu.chain.thrust import shift_rate_trial
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import TABLE_5_1_CHAIN, radii_from_ratio

RATIO, FORCE = 1.0, 4e3  # the rig at unit ratio, 4 kN on the secondary


def _formula_Nm(ratio, force):
    r_p, _ = radii_from_ratio(ratio, TABLE_5_1_CHAIN)
    return torque_capacity_Nm(force, r_p, 0.25, math.radians(15.0))


@pytest.fixture(scope="module")
def searches():
    """Zero-shift searches at no torque and at 0.15 of the formula's capacity."""
    tau = 0.15 * _formula_Nm(RATIO, FORCE)
    return [ch.chain_zero_shift_thrust(TABLE_5_1_CHAIN, RATIO, t, FORCE) for t in (0.0, tau)]


def test_the_holding_force_rises_with_torque_at_a_ratio(searches):
    idle, loaded = searches
    assert idle["converged"] and loaded["converged"]
    # Ide: more torque needs more primary force to hold the ratio (measured 1.007 -> 1.129)
    assert loaded["kappa"] > idle["kappa"] + 0.05
    # the chain runs at the grid's ratio, and the search is deterministic
    assert loaded["ratio_run"] == pytest.approx(RATIO, abs=0.03)
    again = ch.chain_zero_shift_thrust(TABLE_5_1_CHAIN, RATIO, loaded["tau_in_Nm"], FORCE)
    assert again["kappa"] == loaded["kappa"]


def test_at_the_found_kappa_the_ratio_holds_and_20_percent_off_it_shifts(searches):
    loaded = searches[1]
    tol = 0.003  # the search's default tolerance [1/s]
    assert abs(loaded["rate_per_s"]) < tol
    cfg, _ = ch.chain_rig_layout(TABLE_5_1_CHAIN, RATIO, FORCE)
    cfg = replace(cfg, driver_inertia_kgm2=0.02)  # as chain_zero_shift_thrust lays it

    def rate(k):
        return shift_rate_trial(cfg, RATIO, loaded["tau_in_Nm"], FORCE, k, w_out_rad_s=20.0,
                                settle_s=0.3, window_s=0.2, n_sub=4)["rate_per_s"]

    # more primary force closes the primary groove: the ratio r_s / r_p falls (measured
    # -0.074 /s at 1.2 kappa, +0.113 /s at 0.8 kappa)
    assert rate(1.2 * loaded["kappa"]) < -tol
    assert rate(0.8 * loaded["kappa"]) > tol


def test_the_loss_is_positive_and_the_power_books(monkeypatch):
    monkeypatch.setattr(ch.DetailedChainSource, "capacity_factor", lambda self, i, F: 0.4)
    src = ch.DetailedChainSource(TABLE_5_1_CHAIN)
    kappa = src.thrust_ratio(RATIO, 0.4, FORCE)
    assert kappa is not None
    assert src.capacity_factors[(RATIO, FORCE)] == 0.4  # kept for the thrust points
    m = src.measured[(RATIO, 0.4, FORCE)]
    assert m["tau_in_Nm"] == pytest.approx(0.4 * 0.4 * _formula_Nm(RATIO, FORCE))
    loss = src.torque_loss(RATIO, 0.4, FORCE)
    assert loss is not None and loss >= 0.0
    # what goes in on the primary covers what comes out on the secondary
    assert m["tau_in_Nm"] * m["w_in_rad_s"] >= m["tau_out_Nm"] * m["w_out_rad_s"]
    # the chain carries the input (the driver does not run away)
    assert -m["tau_chain_in_Nm"] >= 0.9 * m["tau_in_Nm"]


def test_a_declined_point_says_why(monkeypatch):
    monkeypatch.setattr(ch.DetailedChainSource, "capacity_factor", lambda self, i, F: 0.4)
    src = ch.DetailedChainSource(TABLE_5_1_CHAIN)
    # the rig's links cannot be laid with the pretension of 40 kN on the secondary
    assert src.thrust_ratio(RATIO, 0.2, 40e3) is None
    assert src.torque_loss(RATIO, 0.2, 40e3) is None
    assert "pretension" in src.declined[-1][3]
    # a bracket too narrow to hold the ratio: no zero shift rate in it
    narrow = ch.DetailedChainSource(TABLE_5_1_CHAIN, k_bracket=(2.0, 3.0), k_max=3.0)
    assert narrow.thrust_ratio(RATIO, 0.0, FORCE) is None
    assert narrow.declined[-1][3].startswith("no bracket")
    assert src.torque_loss(RATIO, 0.0, FORCE) is None  # never measured
