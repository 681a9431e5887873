"""Specification of the chain's carried torque as the capacity entry of the map.

``cvt_fmu.characterize.chain_carried_torque_Nm``: the largest input torque the multibody
chain carries in a clamped trial (both sheaves clamped, the driven speed imposed) at a
secondary clamping force; ``DetailedChainSource.capacity_factor`` is that torque over
``2 mu F_s r_p / cos(beta)``, and the reduced model's ``torque_capacity`` reads it back
through the map.
"""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from cvt_fmu import chain
from cvt_fmu import characterize as ch
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    TABLE_5_1_CHAIN,
    ChainVariator,
    radii_from_ratio,
)

P = TABLE_5_1_CHAIN
RIG = chain.APPENDIX_C_CONFIGURATION
ITERATIONS = 3  # coarser than the map's 7, to keep this file near 30 s on one core


def formula_Nm(ratio, force):
    return torque_capacity_Nm(force, radii_from_ratio(ratio, P)[0], float(RIG.friction.mu(1.0)),
                              RIG.beta0_rad)


@pytest.fixture(scope="module")
def carried_at_rig_ratio():
    return {f: ch.chain_carried_torque_Nm(P, 1.5, f, iterations=ITERATIONS)
            for f in (4000.0, 7000.0)}


def test_the_carried_torque_rises_with_the_clamping_force(carried_at_rig_ratio):
    low, high = carried_at_rig_ratio[4000.0], carried_at_rig_ratio[7000.0]
    assert 0.0 < low < formula_Nm(1.5, 4000.0)
    assert high > 1.75 * low  # more than in proportion: the share carried rises too


def test_below_the_carried_torque_the_chain_carries_and_above_it_does_not(
        carried_at_rig_ratio):
    force = 7000.0
    tau = carried_at_rig_ratio[force]
    cfg, lay = ch.chain_rig_layout(P, 1.5, force)
    f_p = force / lay["thrust_ratio"]

    def excess(t):
        return chain.carried_excess_Nm(cfg, t, f_p, thrust_ratio=lay["thrust_ratio"],
                                       duration_s=1.0, window_s=0.5)

    assert excess(0.9 * tau) >= 0.0
    assert excess(1.1 * tau) < 0.0


@dataclass
class CapacityOnly:
    """The detailed chain's capacity; thrust ratios left to the literature (not tested)."""

    chain_source: ch.DetailedChainSource
    name: str = "chain capacity"

    def thrust_ratio(self, ratio_geom, torque_ratio, F_s_N):
        return None

    def capacity_factor(self, ratio_geom, F_s_N):
        return self.chain_source.capacity_factor(ratio_geom, F_s_N)

    def torque_loss(self, ratio_geom, torque_ratio, F_s_N):
        return None


def test_off_grid_the_map_gives_the_multibody_chains_torque_within_5_percent():
    # twice as coarse as the TABLE_5_1_CHAIN map's grid (13 ratios, 1.125 kN apart)
    ratios = tuple(np.exp(np.linspace(math.log(1.26), math.log(2.0), 3)).tolist())
    grid = ch.Grid(ratio_geom=ratios, torque_ratio=(0.0, 1.0), clamping_force_N=(4.5e3, 6.5e3))
    source = ch.DetailedChainSource(P, capacity_iterations=ITERATIONS)
    result = ch.characterize(P, CapacityOnly(source), grid)
    assert result.capacity_from_source.all()
    m = result.map
    for ratio, force in [(1.4, 5.5e3), (1.8, 5e3)]:
        fresh = ch.chain_carried_torque_Nm(P, ratio, force, iterations=ITERATIONS)
        from_map = m.capacity(ratio, force) * formula_Nm(ratio, force)
        assert from_map == pytest.approx(fresh, rel=0.05)
        # what the reduced model reports with this map (F_p >= F_s: F_s limits)
        reduced = ChainVariator(P, thrust_map=m, ratio_geom_start=ratio)
        y = reduced.advance(0.0, 1e-3, dict(tau_in=0.0, w_out=0.0, F_p=force, F_s=force,
                                            J_in_extra=0.0))
        assert y["torque_capacity"] == pytest.approx(from_map, rel=1e-3)
