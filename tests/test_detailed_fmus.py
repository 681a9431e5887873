"""BeltCVT and ChainCVT built and run under FMPy with fidelity = 1: the detailed models
of cvt_fmu.detailed, number for number as in process."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cvt_fmu.detailed import detailed_variator
from cvt_fmu.variator import COMPACT_CAR_CHAIN, COMPACT_CAR_PUSH_BELT, BeltVariator

pytestmark = pytest.mark.fmu

PORTS_IN = [p.name for p in BeltVariator.INPUTS]
PORTS_OUT = [p.name for p in BeltVariator.OUTPUTS]
PRESETS = {"BeltCVT": COMPACT_CAR_PUSH_BELT, "ChainCVT": COMPACT_CAR_CHAIN}
# the chain steps at 10 us: a short run keeps the test fast
RUNS = {"BeltCVT": (0.01, 100), "ChainCVT": (0.005, 12)}


def _inputs(t: float) -> dict[str, float]:
    return {
        "tau_in": 0.0 if t < 0.02 else 60.0,
        "w_out": 40.0 + 50.0 * t,
        "F_p": 18e3 if t < 0.5 else 22e3,
        "F_s": 16e3,
        "J_in_extra": 0.15,
    }


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from fmu_build import build_fmus

    return build_fmus(tmp_path_factory.mktemp("detailed_fmus"), names=["BeltCVT", "ChainCVT"])


def _table(dt_s: float, steps: int) -> np.ndarray:
    times = [k * dt_s for k in range(steps + 1)]
    dtype = [("time", float)] + [(n, float) for n in PORTS_IN]
    return np.array([(t, *(_inputs(t)[n] for n in PORTS_IN)) for t in times], dtype=dtype)


def _simulate(path, dt_s, steps, start_values, **kwargs):
    import fmpy

    return fmpy.simulate_fmu(
        str(path), stop_time=steps * dt_s, output_interval=dt_s, input=_table(dt_s, steps),
        output=PORTS_OUT, start_values=start_values, **kwargs,
    )


@pytest.mark.parametrize("name", ["BeltCVT", "ChainCVT"])
def test_fidelity_1_under_fmpy_is_the_detailed_model_in_process(fmus, name):
    dt_s, steps = RUNS[name]
    result = _simulate(fmus[name], dt_s, steps, {"fidelity": 1})
    model = detailed_variator(dataclasses.replace(PRESETS[name], fidelity=1))
    rows = [model.outputs()]
    for k in range(steps):
        t = k * dt_s
        rows.append(model.advance(t, (k + 1) * dt_s - t, _inputs(t)))
    assert len(result) == steps + 1
    for out in PORTS_OUT:
        np.testing.assert_allclose(result[out], [r[out] for r in rows], rtol=1e-9, atol=1e-9,
                                   err_msg=out)


def test_belt_fidelity_1_differs_from_fidelity_0(fmus):
    dt_s, steps = RUNS["BeltCVT"]
    detailed = _simulate(fmus["BeltCVT"], dt_s, steps, {"fidelity": 1})
    reduced = _simulate(fmus["BeltCVT"], dt_s, steps, {"fidelity": 0})
    assert not np.allclose(detailed["slip"], reduced["slip"])
    # same ratio law and losses: the two agree on the ratio within a few per cent
    assert np.max(np.abs(detailed["ratio_geom"] - reduced["ratio_geom"])) < 0.05


def test_chain_fidelity_1_refuses_what_the_rig_cannot_honour(fmus):
    messages = []

    def logger(_env, _instance, status, _category, message):
        messages.append((status, message.decode()))

    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as info:  # refused as initialisation ends
        _simulate(fmus["ChainCVT"], 0.005, 2, {"fidelity": 1, "ratio_geom_max": 1.3},
                  logger=logger, debug_logging=True)
    assert "fmi2ExitInitializationMode" in str(info.value) and info.value.status == 3
    assert any(s == 3 and "ratio_geom_max" in m and "1.5" in m for s, m in messages), messages
    # the same FMU runs the reduced model with that range
    assert len(_simulate(fmus["ChainCVT"], 0.005, 2, {"fidelity": 0, "ratio_geom_max": 1.3})) == 3
