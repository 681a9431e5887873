"""The FMU layer without an FMI host: units, the generic adapter in process, the build.

A toy model (a damped flywheel, stepped exactly) stands for the project's models so
that the adapter is specified independently of them: its slave script is written to a
temporary directory, imported by path like the build does, and driven through the
same calls pythonfmu's C wrapper makes (``set_real``, ``exit_initialization_mode``,
``do_step``, ``get_real``). FMPy runs of built FMUs are in ``test_fmus.py``.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from fmu_build import FMU_NAMES
from fmu_build.adapter import parameter_slots
from fmu_build.build import BuildError, build_fmu, build_fmus, bundle
from fmu_build.units import BASE_UNITS, base_unit, unit_from_field_name

REPO = Path(__file__).resolve().parents[1]

#: a complete slave script: a DynamicModel, its parameters and a ModelAdapter subclass
TOY_SLAVE_SOURCE = '''
"""ToySpin.fmu: a damped flywheel, the toy model the FMU layer is tested with."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from cvt_fmu.dynamic import DynamicModel, Port
from cvt_fmu.errors import check_range
from fmu_build.adapter import ModelAdapter


@dataclass(frozen=True)
class SpinParams:
    """Flywheel with viscous damping.

    Parameters
    ----------
    inertia_kgm2
        Polar moment of inertia, > 0.
    damping_Nms_rad
        Viscous damping coefficient, > 0.
    mode
        1: plain, 2: doubles the torque.
    """

    inertia_kgm2: float = 0.5
    damping_Nms_rad: float = 0.1
    mode: Literal[1, 2] = 1

    def __post_init__(self):
        check_range("inertia_kgm2", self.inertia_kgm2, low=0, low_inclusive=False)
        check_range("damping_Nms_rad", self.damping_Nms_rad, low=0, low_inclusive=False)
        check_range("mode", self.mode, low=1, high=2)


class Spin(DynamicModel):
    """Damped flywheel J dw/dt = mode tau - c w, stepped exactly."""

    INPUTS = (Port("tau", "N.m", "applied torque", 0.0, -100.0, 100.0),)
    OUTPUTS = (Port("w", "rad/s", "speed", 0.0), Port("P", "W", "power in", 0.0))

    def __init__(self, params: SpinParams = SpinParams()):
        self.params = params
        self.reset()

    def reset(self):
        self._w, self._P = 0.0, 0.0

    def advance(self, t_s, dt_s, u):
        p = self.params
        tau = u["tau"] * p.mode
        decay = math.exp(-p.damping_Nms_rad * dt_s / p.inertia_kgm2)
        self._w = self._w * decay + tau / p.damping_Nms_rad * (1.0 - decay)
        self._P = tau * self._w
        return self.outputs()

    def outputs(self):
        return {"w": self._w, "P": self._P}

    def get_state(self):
        return np.array([self._w, self._P])

    def set_state(self, state):
        self._w, self._P = float(state[0]), float(state[1])


class CvtFmuToySpin(ModelAdapter):
    fmu_name = "ToySpin"
    model_class = Spin
    parameters = SpinParams()
    fixed_parameters = ("mode",)
'''


@pytest.fixture(scope="session")
def toy_script(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("toy") / "cvtfmu_toyspin.py"
    path.write_text(TOY_SLAVE_SOURCE)
    return path


@pytest.fixture(scope="session")
def toy(toy_script):
    """The toy script imported by path (as pythonfmu's C wrapper imports it)."""
    spec = importlib.util.spec_from_file_location("cvtfmu_toyspin_inproc", toy_script)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def vr_of(slave) -> dict[str, int]:
    return {v.name: v.value_reference for v in slave.vars.values()}


def run_slave(slave, steps, dt_s=0.01, tau_of=lambda t: 1.0):
    """Drive a slave like a master: set input, step, read outputs; return w, P rows."""
    vr = vr_of(slave)
    rows = []
    for k in range(steps):
        t = k * dt_s
        slave.set_real([vr["tau"]], [tau_of(t)])
        assert slave.do_step(t, dt_s)
        rows.append(slave.get_real([vr["w"], vr["P"]]))
    return np.array(rows)


def run_model(model, steps, dt_s=0.01, tau_of=lambda t: 1.0):
    return np.array(
        [list(model.advance(k * dt_s, dt_s, {"tau": tau_of(k * dt_s)}).values())
         for k in range(steps)]
    )


def new_slave(toy, **params):
    slave = toy.CvtFmuToySpin(instance_name="test", resources=None)
    vr = vr_of(slave)
    for name, value in params.items():
        setter = slave.set_integer if isinstance(value, int) else slave.set_real
        setter([vr[name]], [value])
    slave.exit_initialization_mode()
    return slave


def logged(slave) -> list[str]:
    return [m.msg for m in slave.log_queue]


# ----------------------------------------------------------------------------- units


def exponents(unit: str) -> dict[str, int]:
    return dict(zip(BASE_UNITS, base_unit(unit).exponents, strict=True))


def test_torque_is_kg_m2_per_s2():
    assert exponents("N.m") == dict(kg=1, m=2, s=-2, A=0, K=0, mol=0, cd=0, rad=0)


def test_derived_units_agree_with_their_definitions():
    assert base_unit("W") == base_unit("N.m/s")
    assert base_unit("J") == base_unit("N.m")
    assert base_unit("Pa") == base_unit("N/m2")
    assert base_unit("kg/J").exponents == tuple(-e for e in base_unit("J/kg").exponents)


def test_angular_speed_keeps_the_radian():
    assert exponents("rad/s")["rad"] == 1 and exponents("rad/s")["s"] == -1


def test_dimensionless_has_no_exponents():
    assert base_unit("1").exponents == (0,) * len(BASE_UNITS)
    assert base_unit("1").attributes() == {}


def test_scaled_units_carry_their_factor():
    assert base_unit("mm").factor == pytest.approx(1e-3)
    assert base_unit("mm").attributes()["factor"] == "0.001"


def test_unknown_unit_is_refused_with_the_known_symbols():
    with pytest.raises(ValueError, match="unknown factor 'furlong'.*known: .*rad"):
        base_unit("furlong/s")


@pytest.mark.parametrize(
    "field, unit",
    [("radius_m", "m"), ("inertia_kgm2", "kg.m2"), ("max_speed_rad_s", "rad/s"),
     ("mass_kg", "kg"), ("clamping_force_N", "N"), ("torque_Nm", "N.m"),
     ("piston_area_m2", "m2"), ("mu0", "1"), ("safety_factor", "1"),
     ("pump_efficiency", "1"), ("bsfc_kg_J", "kg/J"), ("time_constant_s", "s")],
)
def test_field_suffix_gives_the_unit(field, unit):
    assert unit_from_field_name(field) == unit


# ------------------------------------------------------------------- parameter slots


def test_parameter_slots_take_units_descriptions_and_literal_ranges(toy):
    slots = {s.name: s for s in parameter_slots(toy.SpinParams())}
    assert slots["inertia_kgm2"].unit == "kg.m2"
    assert slots["inertia_kgm2"].description == "Polar moment of inertia, > 0."
    assert slots["mode"].kind == "integer"
    assert (slots["mode"].low, slots["mode"].high) == (1, 2)


def test_nested_parameter_dataclasses_are_flattened_with_dots(toy):
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Outer:
        spin: toy.SpinParams = toy.SpinParams()
        gain: float = 2.0
        table: tuple = (1.0, 2.0)  # not a scalar: stays as the preset has it

    names = [s.name for s in parameter_slots(Outer())]
    assert names == ["spin.inertia_kgm2", "spin.damping_Nms_rad", "spin.mode", "gain"]


def test_tuples_of_dataclasses_are_indexed_from_one_and_replaced_in_place(toy):
    from dataclasses import dataclass

    from fmu_build.adapter import _replaced

    @dataclass(frozen=True)
    class Laws:
        laws: tuple = (toy.SpinParams(), toy.SpinParams(inertia_kgm2=2.0))

    slots = {s.name: s for s in parameter_slots(Laws())}
    assert slots["laws[2].inertia_kgm2"].start == 2.0
    changed = _replaced(Laws(), {slots["laws[2].inertia_kgm2"].path: 3.0})
    assert changed.laws[1].inertia_kgm2 == 3.0 and changed.laws[0] == Laws().laws[0]


def test_a_unit_in_the_docstring_wins_over_a_misleading_suffix():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Law:
        """A law.

        Parameters
        ----------
        mu_s
            Static level [-], in [mu_c, 2].
        tau_s
            Time constant, in [0, 1].
        """

        mu_s: float = 0.1
        tau_s: float = 0.2

    units = {s.name: s.unit for s in parameter_slots(Law())}
    assert units == {"mu_s": "1", "tau_s": "s"}


# --------------------------------------------------------------- adapter in process


def test_adapter_steps_exactly_like_the_model(toy):
    tau_of = lambda t: 1.0 if t < 0.3 else -2.0 + t  # noqa: E731
    through_slave = run_slave(new_slave(toy), 60, tau_of=tau_of)
    in_process = run_model(toy.Spin(), 60, tau_of=tau_of)
    np.testing.assert_array_equal(through_slave, in_process)


def test_outputs_before_the_first_step_are_the_models_initial_outputs(toy):
    slave = new_slave(toy)
    vr = vr_of(slave)
    assert slave.get_real([vr["w"], vr["P"]]) == [0.0, 0.0]


def test_parameter_set_before_initialisation_takes_effect(toy):
    slave = new_slave(toy, inertia_kgm2=2.0)
    expected = run_model(toy.Spin(toy.SpinParams(inertia_kgm2=2.0)), 10)
    np.testing.assert_array_equal(run_slave(slave, 10), expected)


def test_out_of_range_input_is_refused_with_its_name_and_range(toy):
    slave = new_slave(toy)
    vr = vr_of(slave)
    slave.set_real([vr["tau"]], [1e3])
    assert slave.do_step(0.0, 0.01) is False
    assert any("tau = 1000.0 N.m" in m and "[-100, 100]" in m for m in logged(slave))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused(toy, bad):
    slave = new_slave(toy)
    slave.set_real([vr_of(slave)["tau"]], [bad])
    assert slave.do_step(0.0, 0.01) is False
    assert any("tau" in m for m in logged(slave))


def test_refused_step_leaves_the_state_alone_so_a_good_retry_continues(toy):
    slave = new_slave(toy)
    vr = vr_of(slave)
    run_slave(slave, 5)
    before = slave.get_real([vr["w"]])
    slave.set_real([vr["tau"]], [math.nan])
    assert not slave.do_step(0.05, 0.01)
    assert slave.get_real([vr["w"]]) == before
    model = toy.Spin()
    run_model(model, 5)
    np.testing.assert_array_equal(run_slave(slave, 3), run_model(model, 3))


def test_out_of_range_parameter_at_initialisation_is_refused_at_the_step(toy):
    slave = new_slave(toy, inertia_kgm2=-1.0)
    assert slave.do_step(0.0, 0.01) is False
    assert any("inertia_kgm2 = -1.0" in m and "(0, inf)" in m for m in logged(slave))


def test_tunable_parameter_changes_between_steps_and_keeps_the_state(toy):
    slave = new_slave(toy)
    first = run_slave(slave, 10)
    slave.set_real([vr_of(slave)["damping_Nms_rad"]], [0.4])
    second = run_slave(slave, 10)
    model = toy.Spin()
    np.testing.assert_array_equal(first, run_model(model, 10))
    model.params = toy.SpinParams(damping_Nms_rad=0.4)  # same state, new damping
    np.testing.assert_array_equal(second, run_model(model, 10))


def test_bad_tunable_change_is_refused_at_the_set_call_and_not_kept(toy):
    slave = new_slave(toy)
    vr = vr_of(slave)
    run_slave(slave, 3)
    slave.set_real([vr["damping_Nms_rad"]], [0.0])
    assert any("damping_Nms_rad = 0.0" in m and "(0, inf)" in m for m in logged(slave))
    assert slave.get_real([vr["damping_Nms_rad"]]) == [0.1]  # nothing of the call kept
    model = toy.Spin()
    run_model(model, 3)
    np.testing.assert_array_equal(run_slave(slave, 4), run_model(model, 4))


def test_bad_parameter_before_initialisation_is_refused_when_it_ends(toy):
    """Set one by one before initialisation, parameters are judged together at its end."""
    slave = toy.CvtFmuToySpin(instance_name="test", resources=None)
    slave.set_real([vr_of(slave)["inertia_kgm2"]], [-1.0])
    assert logged(slave) == []
    slave.exit_initialization_mode()
    assert any("inertia_kgm2 = -1.0" in m for m in logged(slave))


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_a_non_finite_parameter_is_refused_even_where_the_range_is_open(toy, bad):
    slave = new_slave(toy)
    slave.set_real([vr_of(slave)["damping_Nms_rad"]], [bad])
    assert any(f"damping_Nms_rad = {bad!r}" in m for m in logged(slave)), logged(slave)
    assert slave.get_real([vr_of(slave)["damping_Nms_rad"]]) == [0.1]


def test_fixed_parameter_cannot_change_after_initialisation(toy):
    slave = new_slave(toy)
    slave.set_integer([vr_of(slave)["mode"]], [2])
    assert any("mode is fixed after initialisation" in m for m in logged(slave))
    assert slave.get_integer([vr_of(slave)["mode"]]) == [1]
    np.testing.assert_array_equal(run_slave(slave, 3), run_model(toy.Spin(), 3))


def test_an_output_cannot_be_set(toy):
    slave = new_slave(toy)
    slave.set_real([vr_of(slave)["w"]], [5.0])
    assert any("w is an output" in m for m in logged(slave))
    assert slave.get_real([vr_of(slave)["w"]]) == [0.0]


@pytest.mark.parametrize(("call", "vr", "expected"), [
    ("get_real", 999, "no variable has value reference 999"),
    ("get_real", -1, "no variable has value reference -1"),
    ("get_string", 0, "tau is of type real, not string"),
    ("get_integer", 0, "tau is of type real, not integer"),
])
def test_a_wrong_reference_is_refused_with_a_value_of_the_right_type(toy, call, vr, expected):
    """pythonfmu reads whatever comes back as the C type: a wrong type would be fatal."""
    slave = new_slave(toy)
    values = getattr(slave, call)([vr])
    assert values == [{"get_real": 0.0, "get_string": "", "get_integer": 0}[call]]
    assert any(expected in m for m in logged(slave)), logged(slave)


def test_fmu_state_round_trips_through_json_bytes(toy):
    slave = new_slave(toy)
    run_slave(slave, 7)
    blob = slave._fmu_state_to_bytes(slave._get_fmu_state())
    json.loads(blob)  # plain JSON, never pickle
    after = run_slave(slave, 5)
    other = new_slave(toy)
    other._set_fmu_state(slave._fmu_state_from_bytes(blob))
    np.testing.assert_array_equal(run_slave(other, 5), after)


def test_a_model_output_that_is_not_finite_is_refused_not_passed_on(toy):
    slave = new_slave(toy)
    slave._model.advance = lambda t, dt, u: {"w": 5.0, "P": math.inf}  # a broken model
    assert slave.do_step(0.0, 0.01) is False
    assert any("output P = inf" in m for m in logged(slave))
    assert slave.get_real([vr_of(slave)["w"], vr_of(slave)["P"]]) == [0.0, 0.0]  # all or none


def test_a_model_that_lacks_the_fmus_ports_is_refused(toy):
    class Partial(toy.Spin):
        OUTPUTS = toy.Spin.OUTPUTS[:1]  # no "P"

    class PartialSlave(toy.CvtFmuToySpin):
        @classmethod
        def build_model(cls, params):
            return Partial(params)

    slave = PartialSlave(instance_name="partial", resources=None)
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, 0.01) is False
    assert any("output P missing" in m for m in logged(slave))


@pytest.mark.parametrize(("change", "expected"), [
    ({"unit": "rpm"}, "input tau in rpm, declared N.m"),
    ({"high": 50.0}, "input tau accepts [-100, 50], declared [-100, 100]"),
])
def test_a_model_whose_ports_differ_in_unit_or_range_is_refused(toy, change, expected):
    """The FMU declares one port table; a model behind it at another fidelity must
    serve exactly that table, not names alone."""
    import dataclasses as dc

    class Retyped(toy.Spin):
        INPUTS = (dc.replace(toy.Spin.INPUTS[0], **change),)

    class RetypedSlave(toy.CvtFmuToySpin):
        @classmethod
        def build_model(cls, params):
            return Retyped(params)

    slave = RetypedSlave(instance_name="retyped", resources=None)
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, 0.01) is False
    assert any(expected in m for m in logged(slave)), logged(slave)


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf, 1e300, 10.5])
def test_a_step_size_outside_the_models_bound_is_refused_before_any_work(toy, dt):
    slave = new_slave(toy)
    run_slave(slave, 2)
    assert slave.do_step(0.02, dt) is False
    assert any(f"step size = {dt!r} s is outside the accepted range (0, 10] s" in m
               for m in logged(slave)), logged(slave)
    model = toy.Spin()
    run_model(model, 2)
    np.testing.assert_array_equal(run_slave(slave, 3), run_model(model, 3))


@pytest.mark.parametrize("time", [math.nan, math.inf])
def test_a_non_finite_communication_point_is_refused(toy, time):
    slave = new_slave(toy)
    assert slave.do_step(time, 0.01) is False
    assert any("must be finite" in m for m in logged(slave))


def test_a_step_refused_after_the_model_advanced_leaves_no_trace(toy):
    """The model moved its state, then gave a non-finite output: the state is put back."""
    slave = new_slave(toy)
    run_slave(slave, 4)
    real_advance = slave._model.advance

    def overflowing(t, dt, u):
        real_advance(t, dt, u)  # the state moves on ...
        return {"w": 1.0, "P": math.nan}  # ... and the step is refused

    slave._model.advance = overflowing
    assert slave.do_step(0.04, 0.01) is False
    slave._model.advance = real_advance
    model = toy.Spin()
    run_model(model, 4)
    np.testing.assert_array_equal(run_slave(slave, 3), run_model(model, 3))


def test_an_unexpected_exception_is_an_error_never_fatal(toy):
    """pythonfmu 0.7 turns a raised exception into fmi2Fatal; the adapter never raises."""
    slave = new_slave(toy)
    run_slave(slave, 2)
    real_advance = slave._model.advance

    def broken(t, dt, u):
        real_advance(t, dt, u)
        raise ZeroDivisionError("a bug")

    slave._model.advance = broken
    assert slave.do_step(0.02, 0.01) is False
    assert any("do_step at t = 0.02 s failed (ZeroDivisionError: a bug)" in m
               for m in logged(slave)), logged(slave)
    slave._model.advance = real_advance
    model = toy.Spin()
    run_model(model, 2)
    np.testing.assert_array_equal(run_slave(slave, 2), run_model(model, 2))


def test_a_foreign_fmu_state_is_refused_and_the_instance_goes_on(toy):
    slave = new_slave(toy)
    run_slave(slave, 3)
    slave._set_fmu_state({"values": [1, 2]})
    assert any("FMU state refused" in m for m in logged(slave))
    model = toy.Spin()
    run_model(model, 3)
    np.testing.assert_array_equal(run_slave(slave, 2), run_model(model, 2))


def test_two_instances_share_no_state(toy):
    a, b = new_slave(toy), new_slave(toy, inertia_kgm2=3.0)
    rows_a, rows_b = [], []
    for _ in range(10):  # interleaved, as a master steps them
        rows_a.append(run_slave(a, 1, tau_of=lambda t: 1.0)[0])
        rows_b.append(run_slave(b, 1, tau_of=lambda t: -1.0)[0])
    np.testing.assert_array_equal(rows_a, run_model(toy.Spin(), 10))
    np.testing.assert_array_equal(
        rows_b, run_model(toy.Spin(toy.SpinParams(inertia_kgm2=3.0)), 10, tau_of=lambda t: -1.0)
    )


# ---------------------------------------------------------------- model description


@pytest.fixture(scope="session")
def toy_xml(toy):
    slave = toy.CvtFmuToySpin(instance_name="xml", resources=None)
    return ElementTree.fromstring(ElementTree.tostring(slave.to_xml()))


def test_every_variable_has_a_description_and_every_real_a_declared_unit(toy_xml):
    declared = {u.get("name") for u in toy_xml.iter("Unit")}
    for var in toy_xml.iter("ScalarVariable"):
        assert var.get("description"), var.get("name")
        real = var.find("Real")
        if real is not None:
            assert real.get("unit") in declared, var.get("name")


def test_unit_definitions_come_right_after_cosimulation(toy_xml):
    tags = [child.tag for child in toy_xml]
    assert tags[:3] == ["CoSimulation", "UnitDefinitions", "LogCategories"]


def test_causality_variability_and_initial_follow_fmi2(toy_xml):
    by_name = {v.get("name"): v for v in toy_xml.iter("ScalarVariable")}
    assert by_name["tau"].get("causality") == "input"
    assert by_name["tau"].find("Real").get("start") == "0"
    assert by_name["w"].get("initial") == "calculated"
    assert by_name["w"].find("Real").get("start") is None
    assert by_name["inertia_kgm2"].get("variability") == "tunable"
    assert by_name["mode"].get("variability") == "fixed"
    assert by_name["mode"].find("Integer").get("max") == "2"


def test_no_output_depends_directly_on_an_input(toy_xml):
    """Outputs change only in doStep: dependencies="" (absent means every input)."""
    variables = list(toy_xml.find("ModelVariables"))
    index = {v.get("name"): str(i) for i, v in enumerate(variables, start=1)}
    structure = toy_xml.find("ModelStructure")
    outputs = {u.get("index"): u.get("dependencies") for u in structure.find("Outputs")}
    assert outputs == {index["w"]: "", index["P"]: ""}
    parameters = {index[n] for n in ("inertia_kgm2", "damping_Nms_rad", "mode")}
    for unknown in structure.find("InitialUnknowns"):
        assert set(unknown.get("dependencies").split()) == parameters


@pytest.fixture(scope="session")
def built_fmus_xml() -> dict[str, ElementTree.Element]:
    """modelDescription.xml of the project's FMUs, as the build writes it."""
    from fmu_build.build import FMU_SCRIPTS, SLAVE_DIR, _model_description

    return {name: ElementTree.fromstring(_model_description(SLAVE_DIR / script, "test")[1])
            for name, script in FMU_SCRIPTS.items() if name in ("Engine", "SteppedAT")}


def test_a_discrete_port_is_declared_discrete(built_fmus_xml):
    engine = {v.get("name"): v for v in built_fmus_xml["Engine"].iter("ScalarVariable")}
    stepped = {v.get("name"): v for v in built_fmus_xml["SteppedAT"].iter("ScalarVariable")}
    for var in (engine["lockup"], engine["fuel_cut"], stepped["gear"], stepped["lockup"],
                stepped["shifting"]):
        assert var.get("variability") == "discrete", var.get("name")
    assert engine["tau_out"].get("variability") == "continuous"


# ----------------------------------------------------------------------------- build


def source_tree_files() -> set[Path]:
    # __pycache__ (bytecode, numba's kernel cache) is left out: other test workers fill it
    # while this test runs, and it is no output of the build
    return {p for d in ("cvt_fmu", "fmu_build", "tests") for p in (REPO / d).rglob("*")
            if "__pycache__" not in p.parts}


def test_build_writes_only_the_fmu_and_it_has_pythonfmus_layout(toy_script, tmp_path):
    before = source_tree_files()
    path = build_fmu(toy_script, tmp_path)
    assert source_tree_files() == before
    assert [p.name for p in tmp_path.iterdir()] == ["ToySpin.fmu"]
    names = set(zipfile.ZipFile(path).namelist())
    assert {"modelDescription.xml", "binaries/linux64/ToySpin.so",
            "resources/slavemodule.txt", "resources/cvtfmu_toyspin.py",
            "resources/build_id.txt", "resources/cvt_fmu/dynamic.py",
            "resources/fmu_build/adapter.py", "resources/pythonfmu/fmi2slave.py"} <= names
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)


def test_built_toy_passes_fmpy_validation(toy_script, tmp_path):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(build_fmu(toy_script, tmp_path))) == []


def test_one_build_carries_one_version_everywhere(toy_script, tmp_path):
    code = bundle()
    with zipfile.ZipFile(build_fmu(toy_script, tmp_path, code=code)) as fmu:
        root = ElementTree.fromstring(fmu.read("modelDescription.xml"))
        assert fmu.read("resources/build_id.txt").decode() == code.build_id
    assert root.get("version") == code.build_id
    assert code.build_id in root.get("generationTool")


def test_unknown_fmu_name_lists_the_valid_ones(tmp_path):
    from cvt_fmu.errors import ParameterError

    with pytest.raises(ParameterError, match="valid names: BeltCVT, ChainCVT"):
        build_fmus(tmp_path, ["Gearbox"])


def test_script_whose_model_is_missing_gives_a_build_error(tmp_path):
    script = tmp_path / "cvtfmu_missing.py"
    script.write_text("from cvt_fmu.no_such_model import Thing\n")
    with pytest.raises(BuildError, match="cannot import its model"):
        build_fmu(script, tmp_path / "out")


def test_fmu_names_are_the_contracts_plus_the_baseline():
    from fmu_build import build

    assert set(FMU_NAMES) == {"BeltCVT", "ChainCVT", "Engine", "Vehicle", "Driver",
                              "CVTController", "SteppedAT"}
    assert build.FMU_NAMES == FMU_NAMES  # the light package namespace and the builder agree
    assert all((build.SLAVE_DIR / script).is_file() for script in build.FMU_SCRIPTS.values())


def test_cli_registers_build_with_its_default_output_dir():
    from cvt_fmu.cli import build_parser

    args = build_parser().parse_args(["build"])
    assert args.out == Path("dist") / "fmu" and args.names is None
    args = build_parser().parse_args(["build", "--out", "x", "--fmu", "Engine"])
    assert args.out == Path("x") and args.names == ["Engine"]
