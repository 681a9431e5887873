"""The built FMUs under FMPy: same numbers as the models in process, contract, isolation.

Every FMU is built once per session into a temporary directory. Each is run alone
under ``fmpy.simulate_fmu`` with scripted inputs (steps and ramps) and compared with
its model stepped in process with the same times and step sizes FMPy uses; instances
of one FMU and all FMUs in one process are stepped interleaved and must give what
each gives alone; the model descriptions are read against the contract in
docs/fmus.md ("The contract"). An FMU whose model has not landed in ``cvt_fmu`` yet
is skipped with the build error as the reason.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from collections.abc import Callable
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from fmu_build import FMU_NAMES
from fmu_build.build import FMU_SCRIPTS, SLAVE_DIR, BuildError, build_fmu, bundle

pytestmark = pytest.mark.fmu

REPO = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------ scenarios


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Scripted inputs (functions of time) for one FMU, stepped at a fixed dt."""

    inputs: dict[str, Callable[[float], float]]
    dt_s: float = 0.01
    steps: int = 120


def ramp(t0, t1, y0, y1):
    return lambda t: y0 if t <= t0 else y1 if t >= t1 else y0 + (y1 - y0) * (t - t0) / (t1 - t0)


def step(t0, y0, y1):
    return lambda t: y0 if t < t0 else y1


SCENARIOS: dict[str, Scenario] = {
    "Engine": Scenario({
        "throttle": lambda t: ramp(0.2, 0.7, 0.0, 0.6)(t) if t < 1.0 else 0.1,
        "w_out": ramp(0.0, 1.2, 60.0, 160.0),
    }),
    "Vehicle": Scenario({
        "tau_in": lambda t: 0.0 if t < 0.1 else 150.0 if t < 0.8 else -40.0,
        "brake": step(1.0, 0.0, 0.4),
        "grade": step(0.5, 0.0, 0.03),
    }),
    "Driver": Scenario({
        "v_ref": ramp(0.1, 1.0, 0.0, 3.0),
        "v": ramp(0.2, 1.2, 0.0, 2.5),
    }),
    "BeltCVT": Scenario({
        "tau_in": ramp(0.1, 0.6, 0.0, 80.0),
        "w_out": ramp(0.0, 1.2, 50.0, 120.0),
        "F_p": step(0.5, 18e3, 22e3),
        "F_s": lambda t: 20e3,
        "J_in_extra": lambda t: 0.17,
    }),
    "CVTController": Scenario({
        "throttle": ramp(0.1, 0.5, 0.0, 0.5),
        "v": ramp(0.0, 1.2, 0.0, 4.0),
        "w_primary": ramp(0.0, 1.2, 80.0, 150.0),
        "w_secondary": ramp(0.0, 1.2, 30.0, 60.0),
        "w_engine": ramp(0.0, 1.2, 80.0, 150.0),
        "tau_engine": ramp(0.1, 0.5, 10.0, 90.0),
        "ratio": lambda t: 2.3,
    }),
}
SCENARIOS["ChainCVT"] = SCENARIOS["BeltCVT"]
SCENARIOS["SteppedAT"] = Scenario({**SCENARIOS["BeltCVT"].inputs, "throttle": ramp(0, 1, 0, .5)})


def fmpy_times(sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Communication points and step sizes exactly as fmpy.simulate_fmu computes them."""
    t = np.array([k * sc.dt_s for k in range(sc.steps)])
    return t, np.array([(k + 1) * sc.dt_s - k * sc.dt_s for k in range(sc.steps)])


def input_table(sc: Scenario, names) -> np.ndarray:
    """FMPy's structured input, one row per communication point (no interpolation)."""
    t, _ = fmpy_times(sc)
    dtype = [("time", float)] + [(n, float) for n in names]
    rows = [(tk, *(sc.inputs[n](tk) for n in names)) for tk in t]
    rows.append((sc.steps * sc.dt_s, *(sc.inputs[n](sc.steps * sc.dt_s) for n in names)))
    return np.array(rows, dtype=dtype)


# -------------------------------------------------------------------------- the build


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> tuple[Path, dict[str, Path], dict[str, str]]:
    out = tmp_path_factory.mktemp("fmus")
    code = bundle()
    built, missing = {}, {}
    for name in FMU_NAMES:
        try:
            built[name] = build_fmu(SLAVE_DIR / FMU_SCRIPTS[name], out, code=code)
        except BuildError as exc:
            missing[name] = str(exc)
    return out, built, missing


def fmu_path(fmu_dir, name) -> Path:
    _, built, missing = fmu_dir
    if name not in built:
        pytest.skip(f"{name} not built: {missing[name]}")
    return built[name]


def slave_class(name):
    """The slave class of an FMU, imported by path (for its model class and preset)."""
    import importlib.util

    script = SLAVE_DIR / FMU_SCRIPTS[name]
    module_name = f"{script.stem}_reference"
    if module_name not in sys.modules:
        spec = importlib.util.spec_from_file_location(module_name, script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[module_name] = module
    module = sys.modules[module_name]
    return next(v for v in vars(module).values()
                if isinstance(v, type) and v.__module__ == module_name)


def reference(name, sc: Scenario, params=None) -> tuple[dict, list[dict]]:
    """The model stepped in process: initial outputs, then outputs after each step."""
    cls = slave_class(name)
    model = cls.build_model(params or cls.parameters)
    initial = model.outputs()
    t, dt = fmpy_times(sc)
    rows = [dict(model.advance(tk, dk, {n: sc.inputs[n](tk) for n in sc.inputs}))
            for tk, dk in zip(t, dt, strict=True)]
    return initial, rows


def output_names(name) -> list[str]:
    return [p.name for p in slave_class(name).model_class.OUTPUTS]


def input_names(name) -> list[str]:
    return [p.name for p in slave_class(name).model_class.INPUTS]


def assert_matches(result, name, initial, rows):
    for out in output_names(name):
        expected = [initial[out]] + [r[out] for r in rows]
        np.testing.assert_allclose(result[out], expected, rtol=1e-9, atol=1e-9, err_msg=out)


def simulate(path, name, sc: Scenario, **kwargs):
    import fmpy

    return fmpy.simulate_fmu(
        str(path), stop_time=sc.steps * sc.dt_s, output_interval=sc.dt_s,
        input=input_table(sc, input_names(name)), output=output_names(name), **kwargs,
    )


# ------------------------------------------------------------------- runs under FMPy


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_alone_matches_the_model_in_process(fmu_dir, name):
    path = fmu_path(fmu_dir, name)
    sc = SCENARIOS[name]
    result = simulate(path, name, sc)
    assert len(result) == sc.steps + 1
    assert_matches(result, name, *reference(name, sc))


START_VALUES = {
    "Engine": {"crank_inertia_kgm2": 0.25, "launch_device": "none"},
    "Vehicle": {"mass_kg": 1800.0, "final_drive_ratio": 4.5},
    "Driver": {"kp_N_s_m": 1500.0},
    "BeltCVT": {"J_primary_kgm2": 0.02},
    "ChainCVT": {"J_primary_kgm2": 0.02},
}


@pytest.mark.parametrize("name", sorted(START_VALUES))
def test_start_values_take_effect(fmu_dir, name):
    path = fmu_path(fmu_dir, name)
    sc = dataclasses.replace(SCENARIOS[name], steps=60)
    changes = START_VALUES[name]
    result = simulate(path, name, sc, start_values=changes)
    params = dataclasses.replace(slave_class(name).parameters, **changes)
    assert_matches(result, name, *reference(name, sc, params))
    default = simulate(path, name, sc)
    assert any(not np.allclose(result[o], default[o]) for o in output_names(name))


def test_every_fmu_passes_fmpy_validation(fmu_dir):
    from fmpy.validation import validate_fmu

    _, built, _ = fmu_dir
    assert built, "no FMU could be built"
    for name, path in built.items():
        assert validate_fmu(str(path)) == [], name


# ------------------------------------------------- instances and FMUs side by side


class Stepper:
    """One instance under FMPy's FMU2Slave, stepped by hand like a master does."""

    def __init__(self, path: Path, name: str, instance: str, unzip_root: Path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        unzipdir = extract(str(path), unzipdir=str(unzip_root / instance))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.outputs = [self.vr[o] for o in output_names(name)]

    def step(self, t, dt, u: dict[str, float]) -> list[float]:
        self.fmu.setReal([self.vr[n] for n in u], list(u.values()))
        self.fmu.doStep(t, dt)
        return self.fmu.getReal(self.outputs)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def run_interleaved(steppers, scenarios, steps):
    rows = {s: [] for s in steppers}
    for k in range(steps):
        for s, sc in zip(steppers, scenarios, strict=True):
            t, dt = k * sc.dt_s, (k + 1) * sc.dt_s - k * sc.dt_s
            rows[s].append(s.step(t, dt, {n: f(t) for n, f in sc.inputs.items()}))
    return [np.array(rows[s]) for s in steppers]


def reference_array(name, sc):
    _, rows = reference(name, sc)
    return np.array([[r[o] for o in output_names(name)] for r in rows])


def scaled(sc: Scenario, factor: float) -> Scenario:
    def times(f):
        return lambda t: f(t) * factor

    return dataclasses.replace(sc, inputs={n: times(f) for n, f in sc.inputs.items()})


def test_two_instances_of_one_fmu_share_no_state(fmu_dir, tmp_path):
    _, built, _ = fmu_dir
    name = next((n for n in ("Vehicle", "Engine", "Driver") if n in built), None)
    if name is None:
        pytest.skip("no FMU built")
    sc = dataclasses.replace(SCENARIOS[name], steps=60)
    other = scaled(sc, 0.5)
    a = Stepper(built[name], name, "a", tmp_path)
    b = Stepper(built[name], name, "b", tmp_path)
    try:
        rows_a, rows_b = run_interleaved([a, b], [sc, other], sc.steps)
    finally:
        a.close()
        b.close()
    np.testing.assert_allclose(rows_a, reference_array(name, sc), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rows_b, reference_array(name, other), rtol=1e-9, atol=1e-9)


def test_all_fmus_in_one_process_give_what_each_gives_alone(fmu_dir, tmp_path):
    _, built, _ = fmu_dir
    names = sorted(built)
    steps = 40
    scs = [dataclasses.replace(SCENARIOS[n], steps=steps) for n in names]
    steppers = [Stepper(built[n], n, f"all_{n}", tmp_path) for n in names]
    try:
        results = run_interleaved(steppers, scs, steps)
    finally:
        for s in steppers:
            s.close()
    for name, sc, rows in zip(names, scs, results, strict=True):
        np.testing.assert_allclose(rows, reference_array(name, sc), rtol=1e-9, atol=1e-9,
                                   err_msg=name)


TUNED = [  # FMU, variable, new value, path in the parameter dataclass
    ("Vehicle", "mass_kg", 2000.0, ("mass_kg",)),
    ("BeltCVT", "friction_model", 3, ("friction_model",)),
    ("BeltCVT", "friction_laws[1].mu0", 0.07, ("friction_laws", 0, "mu0")),
    ("ChainCVT", "J_primary_kgm2", 0.03, ("J_primary_kgm2",)),
]


@pytest.mark.parametrize("name, variable, value, field_path", TUNED,
                         ids=[f"{n}.{v}" for n, v, _, _ in TUNED])
def test_tunable_parameter_changes_between_steps(fmu_dir, tmp_path, name, variable, value,
                                                 field_path):
    from fmu_build.adapter import _replaced

    path = fmu_path(fmu_dir, name)
    sc = dataclasses.replace(SCENARIOS[name], steps=40)
    s = Stepper(path, name, "tune", tmp_path)
    cls = slave_class(name)
    model = cls.build_model(cls.parameters)
    untuned = cls.build_model(cls.parameters)  # the same run without the change
    differs = False
    try:
        for k in range(sc.steps):
            t, dt = k * sc.dt_s, (k + 1) * sc.dt_s - k * sc.dt_s
            if k == 20:  # from here on: same state, new parameter
                setter = s.fmu.setInteger if isinstance(value, int) else s.fmu.setReal
                setter([s.vr[variable]], [value])
                state = model.get_state()
                model = cls.build_model(_replaced(cls.parameters, {field_path: value}))
                model.set_state(state)
            u = {n: f(t) for n, f in sc.inputs.items()}
            got = s.step(t, dt, u)
            y = model.advance(t, dt, u)
            expected = [y[o] for o in output_names(name)]
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
            y0 = untuned.advance(t, dt, u)
            differs = differs or not np.allclose(expected, [y0[o] for o in output_names(name)])
    finally:
        s.close()
    assert differs, f"{variable} = {value} changed nothing in this scenario"


def test_reset_returns_to_the_start(fmu_dir, tmp_path):
    name = "Vehicle"
    sc = dataclasses.replace(SCENARIOS[name], steps=30)
    s = Stepper(fmu_path(fmu_dir, name), name, "reset", tmp_path)
    try:
        s.fmu.setReal([s.vr["mass_kg"]], [1700.0])
        first = run_interleaved([s], [sc], sc.steps)[0]
        s.fmu.reset()
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        again = run_interleaved([s], [sc], sc.steps)[0]
    finally:
        s.close()
    np.testing.assert_array_equal(again, reference_array(name, sc))  # preset mass again
    assert not np.array_equal(first, again)


def test_bad_input_is_discarded_with_a_message(fmu_dir, tmp_path):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Discard

    name = "Vehicle"
    path = fmu_path(fmu_dir, name)
    s = Stepper(path, name, "bad", tmp_path)
    s.fmu.setReal([s.vr["brake"]], [1.5])
    try:
        with pytest.raises(FMICallException) as info:
            s.fmu.doStep(0.0, 0.01)
        assert info.value.status == fmi2Discard
        s.fmu.setReal([s.vr["brake"]], [0.0])
        s.fmu.doStep(0.0, 0.01)  # the instance goes on once the input is good
    finally:
        s.close()


def test_fmu_state_get_set_and_serialize(fmu_dir, tmp_path):
    name = "Vehicle"
    path = fmu_path(fmu_dir, name)
    sc = SCENARIOS[name]
    s = Stepper(path, name, "state", tmp_path)
    try:
        rows = []
        for k in range(30):
            t, dt = k * sc.dt_s, (k + 1) * sc.dt_s - k * sc.dt_s
            rows.append(s.step(t, dt, {n: f(t) for n, f in sc.inputs.items()}))
            if k == 14:
                blob = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
        json.loads(bytes(blob))  # the serialized state is plain JSON
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
        for k in range(15, 30):
            t, dt = k * sc.dt_s, (k + 1) * sc.dt_s - k * sc.dt_s
            again = s.step(t, dt, {n: f(t) for n, f in sc.inputs.items()})
            np.testing.assert_array_equal(again, rows[k])
    finally:
        s.close()


# ------------------------------------------------------- without the project checked out

ISOLATED_RUN = r"""
import json, sys
sys.path[:] = [p for p in sys.path if p]  # -S: stdlib only, plus what we add
sys.path.append(SITE)
try:
    import cvt_fmu
    raise SystemExit("cvt_fmu importable before the FMU loaded it: " + cvt_fmu.__file__)
except ImportError:
    pass
import numpy as np, fmpy
rows = json.loads(INPUTS)
names = [n for n in rows[0] if n != "time"]
table = np.array([tuple(r[n] for n in ["time"] + names) for r in rows],
                 dtype=[("time", float)] + [(n, float) for n in names])
res = fmpy.simulate_fmu(FMU, stop_time=STOP, output_interval=DT, input=table, output=OUTPUTS)
import cvt_fmu
print(json.dumps({"where": cvt_fmu.__file__,
                  "out": {o: res[o].tolist() for o in OUTPUTS}}), flush=True)
"""


@pytest.mark.parametrize(
    "name",
    ["Vehicle", pytest.param("BeltCVT", marks=pytest.mark.slow)],  # numba compiles afresh
)
def test_fmu_runs_without_the_project_on_the_path(fmu_dir, tmp_path, name):
    path = fmu_path(fmu_dir, name)
    sc = dataclasses.replace(SCENARIOS[name], steps=50)
    copy = tmp_path / "elsewhere" / path.name
    copy.parent.mkdir()
    shutil.copy(path, copy)
    table = input_table(sc, input_names(name))
    rows = [dict(zip(table.dtype.names, map(float, r), strict=True)) for r in table]
    code = (ISOLATED_RUN.replace("SITE", repr(sysconfig.get_paths()["purelib"]))
            .replace("INPUTS", repr(json.dumps(rows))).replace("FMU", repr(str(copy)))
            .replace("STOP", repr(sc.steps * sc.dt_s)).replace("DT", repr(sc.dt_s))
            .replace("OUTPUTS", repr(output_names(name))))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    proc = subprocess.run([sys.executable, "-S", "-c", code], cwd=copy.parent, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not Path(report["where"]).resolve().is_relative_to(REPO)
    initial, ref_rows = reference(name, sc)
    for out in output_names(name):
        expected = [initial[out]] + [r[out] for r in ref_rows]
        np.testing.assert_allclose(report["out"][out], expected, rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------- the contract

# transcribed from docs/fmus.md, "The contract" (and the helpers' agreed extras)
CONTRACT: dict[str, list[tuple[str, str, str]]] = {
    "CVT": [
        ("tau_in", "input", "N.m"), ("w_out", "input", "rad/s"), ("F_p", "input", "N"),
        ("F_s", "input", "N"), ("J_in_extra", "input", "kg.m2"),
        ("w_in", "output", "rad/s"), ("tau_out", "output", "N.m"), ("ratio", "output", "1"),
        ("ratio_geom", "output", "1"), ("r_p", "output", "m"), ("r_s", "output", "m"),
        ("slip", "output", "1"), ("torque_capacity", "output", "N.m"),
        ("P_loss", "output", "W"), ("efficiency", "output", "1"),
        ("P_slip", "output", "W"), ("P_mech_loss", "output", "W"), ("P_pump", "output", "W"),
        ("fidelity", "parameter", "-"), ("friction_model", "parameter", "-"),
    ],
    "Engine": [
        ("throttle", "input", "1"), ("w_out", "input", "rad/s"),
        ("tau_out", "output", "N.m"), ("w_engine", "output", "rad/s"),
        ("tau_engine", "output", "N.m"), ("fuel_rate", "output", "kg/s"),
        ("J_coupled", "output", "kg.m2"), ("bsfc", "output", "kg/J"),
        ("efficiency", "output", "1"), ("P_launch_loss", "output", "W"),
        ("lockup", "output", "1"),
    ],
    "Vehicle": [
        ("tau_in", "input", "N.m"), ("brake", "input", "1"), ("grade", "input", "1"),
        ("w_in", "output", "rad/s"), ("v", "output", "m/s"), ("distance", "output", "m"),
        ("a", "output", "m/s2"), ("P_road", "output", "W"), ("P_brake", "output", "W"),
        ("P_driveline_loss", "output", "W"), ("E_kin", "output", "J"),
    ],
    "Driver": [
        ("v_ref", "input", "m/s"), ("v", "input", "m/s"),
        ("throttle", "output", "1"), ("brake", "output", "1"),
    ],
    "CVTController": [
        ("throttle", "input", "1"), ("v", "input", "m/s"), ("w_primary", "input", "rad/s"),
        ("w_secondary", "input", "rad/s"), ("w_engine", "input", "rad/s"),
        ("tau_engine", "input", "N.m"), ("ratio", "input", "1"),
        ("F_p", "output", "N"), ("F_s", "output", "N"), ("ratio_target", "output", "1"),
        ("w_primary_target", "output", "rad/s"),
    ],
    "SteppedAT": [
        ("tau_in", "input", "N.m"), ("w_out", "input", "rad/s"), ("F_p", "input", "N"),
        ("F_s", "input", "N"), ("throttle", "input", "1"),
        ("w_in", "output", "rad/s"), ("tau_out", "output", "N.m"), ("ratio", "output", "1"),
        ("gear", "output", "1"),
    ],
}
CONTRACT["BeltCVT"] = CONTRACT["ChainCVT"] = CONTRACT["CVT"]


def model_description(path: Path) -> ElementTree.Element:
    with zipfile.ZipFile(path) as fmu:
        return ElementTree.fromstring(fmu.read("modelDescription.xml"))


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_lists_the_contract(fmu_dir, name):
    root = model_description(fmu_path(fmu_dir, name))
    variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
    for var_name, causality, unit in CONTRACT[name]:
        assert var_name in variables, f"{name}.{var_name} missing"
        var = variables[var_name]
        assert var.get("causality") == causality, f"{name}.{var_name}"
        if unit == "-":
            assert var.find("Integer") is not None, f"{name}.{var_name} is not an Integer"
        else:
            assert var.find("Real").get("unit") == unit, f"{name}.{var_name}"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_variable_is_described_and_every_unit_declared(fmu_dir, name):
    root = model_description(fmu_path(fmu_dir, name))
    declared = {u.get("name") for u in root.iter("Unit")}
    for var in root.iter("ScalarVariable"):
        assert var.get("description"), var.get("name")
        real = var.find("Real")
        if real is not None:
            assert real.get("unit") in declared, var.get("name")


def test_fmus_of_one_build_carry_one_version(fmu_dir):
    _, built, _ = fmu_dir
    versions = {model_description(p).get("version") for p in built.values()}
    assert len(versions) == 1 and versions.pop().startswith("0.")


def test_script_and_class_names_are_unique_across_fmus(fmu_dir):
    _, built, _ = fmu_dir
    scripts = set()
    for path in built.values():
        with zipfile.ZipFile(path) as fmu:
            scripts.add(fmu.read("resources/slavemodule.txt").decode())
    assert len(scripts) == len(built)
    classes = {slave_class(n).__name__ for n in built}
    assert len(classes) == len(built)


def test_built_inertias_and_masses_are_tunable_parameters(fmu_dir):
    _, built, _ = fmu_dir
    expect = {"Vehicle": ["mass_kg", "wheel_inertia_kgm2"], "Engine": ["crank_inertia_kgm2"],
              "BeltCVT": ["J_primary_kgm2"], "ChainCVT": ["J_primary_kgm2"]}
    for name, params in expect.items():
        if name not in built:
            continue
        root = model_description(built[name])
        variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
        for p in params:
            assert variables[p].get("causality") == "parameter"
            assert variables[p].get("variability") == "tunable", f"{name}.{p}"



# ------------------------------------------------------------------ the variator FMUs


@pytest.mark.parametrize("name", ["BeltCVT", "ChainCVT"])
@pytest.mark.parametrize("friction_model", [1, 2, 3, 4])
def test_each_friction_model_runs_and_matches_the_model(fmu_dir, name, friction_model):
    path = fmu_path(fmu_dir, name)
    sc = dataclasses.replace(SCENARIOS[name], steps=40)
    result = simulate(path, name, sc, start_values={"friction_model": friction_model})
    params = dataclasses.replace(slave_class(name).parameters, friction_model=friction_model)
    assert_matches(result, name, *reference(name, sc, params))


@pytest.mark.parametrize("name", ["BeltCVT", "ChainCVT"])
def test_ten_millisecond_steps_agree_with_one_millisecond_steps(fmu_dir, name):
    """The model sub-steps internally: a 10 ms communication step stays stable.

    Speeds and ratio agree sample by sample; the torque, whose lock-in transient (the
    primary spinning up against the belt at about 0.25 s) is resolved to within a
    step, agrees in its impulse (the integral that moves the driveline).
    """
    path = fmu_path(fmu_dir, name)
    coarse = dataclasses.replace(SCENARIOS[name], dt_s=0.01, steps=100)
    fine = dataclasses.replace(SCENARIOS[name], dt_s=0.001, steps=1000)
    y10, y1 = simulate(path, name, coarse), simulate(path, name, fine)
    for out in ("w_in", "ratio_geom"):
        scale = max(1.0, float(np.max(np.abs(y1[out]))))
        np.testing.assert_allclose(y10[out], y1[out][::10], atol=0.03 * scale, err_msg=out)
    assert np.all(np.isfinite(y10["tau_out"]))
    assert np.max(np.abs(y10["tau_out"])) <= 1.05 * np.max(np.abs(y1["tau_out"]))
    impulse10 = np.cumsum(y10["tau_out"][1:]) * coarse.dt_s
    impulse1 = np.cumsum(y1["tau_out"][1:])[9::10] * fine.dt_s
    np.testing.assert_allclose(impulse10, impulse1, atol=0.02 * np.max(np.abs(impulse1)))


@pytest.mark.parametrize("name", ["BeltCVT", "ChainCVT"])
def test_out_of_range_friction_model_is_refused_with_its_range(fmu_dir, name):
    import fmpy

    path = fmu_path(fmu_dir, name)
    messages = []

    def logger(_env, _instance, status, _category, message):
        messages.append((status, message.decode()))

    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as info:  # refused at the set call
        fmpy.simulate_fmu(str(path), stop_time=0.05, output_interval=0.01,
                          start_values={"friction_model": 7}, logger=logger,
                          debug_logging=True)
    assert info.value.status == 3 and "fmi2SetInteger" in str(info.value)
    assert any(s == 3 and "friction_model = 7" in m and "[1, 4]" in m
               for s, m in messages), messages


@pytest.mark.parametrize("name", ["BeltCVT", "ChainCVT"])
def test_detailed_fidelity_runs_or_is_refused_with_a_message(fmu_dir, name):
    import fmpy

    path = fmu_path(fmu_dir, name)
    messages = []
    result = fmpy.simulate_fmu(
        str(path), stop_time=0.02, output_interval=0.01, start_values={"fidelity": 1},
        logger=lambda _e, _i, status, _c, m: messages.append((status, m.decode())),
        debug_logging=True,
    )
    if len(result) < 3:  # refused: the message says why and what is accepted
        assert any(s == 3 and "fidelity = 1" in m for s, m in messages), messages
    else:
        assert np.all(np.isfinite(result["w_in"]))


# ------------------------------------------------------------------- a host in plain C

C_HOST_SOURCE = r"""
/* A minimal FMI 2.0 co-simulation master in C: no Python of its own. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, int);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *inst, int status, const char *cat,
                   const char *msg, ...) {
    fprintf(stderr, "[%d] %s: %s\n", status, inst, msg);
}

#define LOAD(name) name##_t name = (name##_t)dlsym(lib, #name); \
    if (!name) { printf("missing %s\n", #name); return 4; }

typedef fmi2Component (*fmi2Instantiate_t)(const char *, int, const char *, const char *,
                                           const fmi2CallbackFunctions *, int, int);
typedef int (*fmi2SetupExperiment_t)(fmi2Component, int, double, double, int, double);
typedef int (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef int (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef int (*fmi2SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef int (*fmi2GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef int (*fmi2DoStep_t)(fmi2Component, double, double, int);
typedef int (*fmi2Terminate_t)(fmi2Component);
typedef void (*fmi2FreeInstance_t)(fmi2Component);

/* usage: host BINARY RESOURCE_URI GUID STEPS DT VR_IN VALUE_IN VR_OUT */
int main(int argc, char **argv) {
    if (argc != 9) { printf("usage\n"); return 2; }
    const char *libpython = getenv("HOST_LIBPYTHON");
    if (libpython) {  /* the host owns the interpreter: pythonfmu then never finalizes it */
        void *py = dlopen(libpython, RTLD_NOW | RTLD_GLOBAL);
        if (!py) { printf("dlopen libpython failed: %s\n", dlerror()); return 3; }
        ((void (*)(int))dlsym(py, "Py_InitializeEx"))(0);
        ((void *(*)(void))dlsym(py, "PyEval_SaveThread"))();
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("dlopen failed: %s\n", dlerror()); return 3; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("c_host", 1, argv[3], argv[2], &cb, 0, 0);
    if (!c) { printf("instantiate failed\n"); return 5; }
    int steps = atoi(argv[4]);
    double dt = atof(argv[5]), u = atof(argv[7]), y;
    fmi2ValueReference vr_in = (fmi2ValueReference)atoi(argv[6]);
    fmi2ValueReference vr_out = (fmi2ValueReference)atoi(argv[8]);
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) || fmi2EnterInitializationMode(c)
        || fmi2ExitInitializationMode(c)) { printf("init failed\n"); return 6; }
    for (int k = 0; k < steps; k++) {
        fmi2SetReal(c, &vr_in, 1, &u);
        if (fmi2DoStep(c, k * dt, dt, 1)) { printf("doStep failed at %d\n", k); return 7; }
        fmi2GetReal(c, &vr_out, 1, &y);
        printf("%.17g\n", y);
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    fflush(stdout);
    return 0;
}
"""


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        pytest.skip("no C compiler")
    src = tmp_path_factory.mktemp("chost") / "host.c"
    src.write_text(C_HOST_SOURCE)
    subprocess.run([gcc, "-O1", "-o", str(src.with_suffix("")), str(src), "-ldl"],
                   check=True, capture_output=True, timeout=120)
    return src.with_suffix("")


def libpython() -> Path:
    lib = Path(sysconfig.get_config_var("LIBDIR")) / str(sysconfig.get_config_var("INSTSONAME"))
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not lib.is_file():
        pytest.skip("this Python has no shared libpython")
    return lib


def run_c_host(c_host, fmu: Path, tmp_path, env_extra, steps=20):
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    md = model_description(fmu)
    vr = {v.get("name"): v.get("valueReference") for v in md.iter("ScalarVariable")}
    binary = unzipped / "binaries" / "linux64" / f"{md.get('modelName')}.so"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(env_extra)
    return subprocess.run(
        [str(c_host), str(binary), (unzipped / "resources").as_uri(), md.get("guid"),
         str(steps), "0.01", vr["tau_in"], "100", vr["v"]],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )


def test_c_host_without_libpython_is_told_at_instantiation(fmu_dir, c_host, tmp_path):
    """The front loads; pythonfmu's wrapper behind it cannot, and the logger says why."""
    proc = run_c_host(c_host, fmu_path(fmu_dir, "Vehicle"), tmp_path, {})
    assert proc.returncode == 5, proc.stdout + proc.stderr
    assert "cannot load pythonfmu's wrapper" in proc.stderr
    assert "undefined symbol: _Py" in proc.stderr


@pytest.mark.parametrize("owner", ["pythonfmu", "host"])
def test_c_host_that_loads_libpython_first_runs_the_fmu(fmu_dir, c_host, tmp_path, owner):
    """What docs/fmus.md tells a C or Simulink host to do, done by a C program; with the
    interpreter created by pythonfmu's wrapper, or by the host itself. Each run ends with
    exit status 0 (before the front binary, 5 of 5 aborted in exit's clean-up)."""
    env = {"LD_PRELOAD": str(libpython()), "PYTHONHOME": sys.base_prefix,
           "PYTHONPATH": sysconfig.get_paths()["purelib"]}
    if owner == "host":
        env["HOST_LIBPYTHON"] = str(libpython())
    sc = Scenario({"tau_in": lambda t: 100.0, "brake": lambda t: 0.0, "grade": lambda t: 0.0},
                  steps=20)
    _, rows = reference("Vehicle", sc)
    for run in range(5):
        folder = tmp_path / f"run{run}"
        folder.mkdir()
        proc = run_c_host(c_host, fmu_path(fmu_dir, "Vehicle"), folder, env)
        assert proc.returncode == 0, f"run {run}: " + proc.stdout + proc.stderr
        got = [float(x) for x in proc.stdout.split()]
        np.testing.assert_allclose(got, [r["v"] for r in rows], rtol=1e-9, atol=1e-12)
