"""One generic FMI 2.0 co-simulation slave over any :class:`cvt_fmu.dynamic.DynamicModel`.

An FMU script subclasses :class:`ModelAdapter` and names the model class, its
parameter preset and the FMU (STYLE.md, item 8)::

    class CvtFmuEngine(ModelAdapter):
        fmu_name = "Engine"
        model_class = Engine
        parameters = ENGINE_1P8L_SI

The adapter registers

* every ``model_class.INPUTS`` port as a continuous ``input`` Real and every
  ``OUTPUTS`` port as a continuous ``output`` Real (``initial="calculated"``), with the
  port's unit, description, start value and accepted range;
* every scalar field of the parameter dataclass (nested dataclasses flattened with
  ``.``) as a ``parameter``: ``tunable`` unless listed in ``fixed_parameters``, with the
  unit its name declares (``radius_m`` -> ``m``) and the description the dataclass
  docstring gives it.

It builds the model when initialisation ends, and rebuilds it (carrying the state over
with ``get_state``/``set_state``) when a tunable parameter changes between steps. Bad
inputs and out-of-range parameters are logged with ``fmi2Error`` and the step returns
``fmi2Discard``; nothing raised on purpose reaches pythonfmu's C wrapper (which would
turn it into ``fmi2Fatal``).

Values live in one list indexed by value reference, so ``fmi2GetReal``/``fmi2SetReal``
are a list comprehension and ``do_step`` allocates nothing but what the model returns.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu._version import __version__ as PYTHONFMU_VERSION
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, String

import cvt_fmu
from cvt_fmu.dynamic import DynamicModel
from cvt_fmu.errors import CvtFmuError, ParameterError, check_range

from .units import base_unit, unit_definitions_xml, unit_from_field_name
from .variables import RangedInteger, UnitReal

__all__ = ["ModelAdapter", "ParameterSlot", "parameter_slots", "detailed_variator", "BUILD_ID_FILE"]

#: file at the root of an FMU's resources naming the build (a hash of the bundled code)
BUILD_ID_FILE = "build_id.txt"

_INPUT, _OUTPUT, _PARAMETER = 0, 1, 2

# pythonfmu 0.7's C wrapper (findClass in PySlaveInstance.cpp) re-executes the slave
# script in its module's dict, then releases one reference to that dict which it only
# borrowed (PyModule_GetDict), once per fmi2Instantiate. A script without functions has
# no other reference to its dict than its module's, so the next fmi2Instantiate of that
# FMU in the process crashes on a freed dict. Each execution of the script's class
# statement (on import, and again inside every findClass) keeps one reference here.
_BORROWED_BY_PYTHONFMU: list[dict] = []


@dataclasses.dataclass(frozen=True)
class ParameterSlot:
    """One scalar field of a (possibly nested) parameter dataclass, as an FMU parameter."""

    path: tuple[str | int, ...]  # field names; ints index a tuple of dataclasses
    kind: str  # "real" | "integer" | "boolean" | "string"
    start: Any
    unit: str
    description: str
    low: float = -math.inf
    high: float = math.inf

    @property
    def name(self) -> str:
        return _dotted(self.path)


def _dotted(path: tuple[str | int, ...]) -> str:
    """FMI structured name: fields joined by dots, tuple entries as 1-based ``[i]``."""
    name = ""
    for part in path:
        name += f"[{part + 1}]" if isinstance(part, int) else (f".{part}" if name else part)
    return name


def _is_dataclass_tuple(value: Any) -> bool:
    return (isinstance(value, tuple) and len(value) > 0 and all(
        dataclasses.is_dataclass(v) and not isinstance(v, type) for v in value))


# ---------------------------------------------------------------- parameter dataclasses


def _docstring_fields(cls: type) -> dict[str, str]:
    """Field descriptions from the numpydoc ``Parameters`` sections along the MRO.

    A header line may name several fields (``road_load_A_N, road_load_B_N_s_m``); they
    share the description.
    """
    found: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        found.update(_docstring_section(klass.__dict__.get("__doc__") or ""))
    return found


def _docstring_section(doc: str) -> dict[str, str]:
    found: dict[str, str] = {}
    names: list[str] = []
    indent = 0
    for line in doc.expandtabs().splitlines():
        stripped = line.strip()
        depth = len(line) - len(line.lstrip())
        head = re.match(r"^\s*([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*(?::.*)?$", line)
        if head and (not names or depth <= indent):
            names = [n.strip() for n in head.group(1).split(",")]
            indent = depth
        elif names and stripped and depth > indent:
            for name in names:
                found[name] = (found.get(name, "") + " " + stripped).strip()
        elif stripped:
            names = []
    return found


def _field_kind(field: dataclasses.Field, value: Any) -> str | None:
    annotation = field.type if isinstance(field.type, str) else repr(field.type)
    if isinstance(value, bool | np.bool_):
        return "boolean"
    if isinstance(value, str):
        return "string"
    if isinstance(value, int | np.integer) and not re.search(r"\bfloat\b", annotation):
        return "integer"
    if isinstance(value, int | float | np.integer | np.floating):
        return "real"
    return None


def _literal_range(field: dataclasses.Field) -> tuple[float, float]:
    annotation = field.type if isinstance(field.type, str) else repr(field.type)
    literal = re.search(r"Literal\[([-\d,\s]+)\]", annotation)
    if literal is None:
        return -math.inf, math.inf
    options = [int(x) for x in literal.group(1).split(",") if x.strip()]
    return min(options), max(options)


def parameter_slots(
    preset: Any,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    _prefix: tuple[str | int, ...] = (),
) -> list[ParameterSlot]:
    """The scalar fields of ``preset`` (a frozen dataclass), nested ones flattened.

    Nested dataclasses become ``outer.inner``; a tuple of dataclasses (the variator's
    four friction laws) becomes ``friction_laws[1].mu0``, ... Other non-scalar fields
    (arrays, tables, tuples of numbers) stay as the preset has them and are not FMU
    parameters.
    """
    ranges = ranges or {}
    described = _docstring_fields(type(preset))
    slots: list[ParameterSlot] = []
    for field in dataclasses.fields(preset):
        value = getattr(preset, field.name)
        path = (*_prefix, field.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            slots.extend(parameter_slots(value, ranges, path))
            continue
        if _is_dataclass_tuple(value):
            for i, item in enumerate(value):
                slots.extend(parameter_slots(item, ranges, (*path, i)))
            continue
        kind = _field_kind(field, value)
        if kind is None:
            continue
        low, high = ranges.get(_dotted(path), _literal_range(field))
        description = field.metadata.get("description") or described.get(field.name)
        slots.append(
            ParameterSlot(
                path=path,
                kind=kind,
                start=value.item() if isinstance(value, np.generic) else value,
                unit=_unit(field.name, description) if kind == "real" else "",
                description=description or f"{type(preset).__name__}.{field.name}",
                low=low,
                high=high,
            )
        )
    return slots


def _unit(field_name: str, description: str | None) -> str:
    """The unit a docstring gives in brackets (``[m/s]``, ``[-]``), else the name's suffix.

    The docstring wins because a suffix can mislead (``mu_s`` is the static friction
    level, not seconds); brackets that are not a unit (``in [0, 2]``) are skipped.
    """
    for candidate in re.findall(r"\[([^\]]+)\]", description or ""):
        unit = "1" if candidate.strip() in ("-", "1") else candidate.strip()
        try:
            base_unit(unit)
        except ValueError:
            continue
        return unit
    return unit_from_field_name(field_name)


def _replaced(preset: Any, changes: Mapping[tuple[str | int, ...], Any]) -> Any:
    """``preset`` with the values at the given paths replaced (dataclasses validated anew)."""
    direct: dict[str, Any] = {}
    nested: dict[str | int, dict[tuple[str | int, ...], Any]] = {}
    for path, value in changes.items():
        if len(path) == 1:
            direct[path[0]] = value
        else:
            nested.setdefault(path[0], {})[path[1:]] = value
    for key, sub in nested.items():
        direct[key] = _replaced(_child(preset, key), sub)
    if isinstance(preset, tuple):
        return tuple(direct.get(i, item) for i, item in enumerate(preset))
    return dataclasses.replace(preset, **direct)


def _child(obj: Any, key: str | int) -> Any:
    return obj[key] if isinstance(key, int) else getattr(obj, key)


# ---------------------------------------------------------------------------- the slave


#: key of a deserialised state that could not be decoded (never a key of ours)
_INVALID_STATE = "__refused__"


class ModelAdapter(Fmi2Slave):
    """Generic slave: ports of ``model_class``, parameters of the ``parameters`` preset."""

    #: modelName and modelIdentifier (the FMU's file name without ``.fmu``)
    fmu_name: ClassVar[str]
    #: the DynamicModel subclass; built as ``model_factory(params)``
    model_class: ClassVar[type[DynamicModel]]
    #: the frozen parameter dataclass the FMU starts from (a preset)
    parameters: ClassVar[Any]
    #: dotted names of parameters that may change only before initialisation ends
    fixed_parameters: ClassVar[tuple[str, ...]] = ()
    #: accepted ranges to declare as min/max (the dataclass still does the checking)
    parameter_ranges: ClassVar[Mapping[str, tuple[float, float]]] = {}
    #: one line for the modelDescription
    fmu_description: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        module = sys.modules.get(cls.__module__)
        if module is not None:
            _BORROWED_BY_PYTHONFMU.append(vars(module))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = self.fmu_name
        self.description = self.fmu_description or self.model_class.__doc__.splitlines()[0]
        self.version = cvt_fmu.__version__
        self.author = "cvt-fmu"
        self._values: list[Any] = []
        self._role: list[int] = []
        self._kind: list[str] = []  # "real" | "integer" | "boolean" | "string"
        self._names: list[str] = []
        self._u: dict[str, float] = {}
        self._model: DynamicModel | None = None
        self._params = self.parameters
        self._param_slots: list[tuple[ParameterSlot, int]] = []
        self._params_changed = False
        self._failure: str | None = None
        self._initialized = False
        self._register_ports()
        self._register_parameters()
        self._output_slots = tuple(
            (name, vr) for vr, (name, role) in enumerate(zip(self._names, self._role, strict=True))
            if role == _OUTPUT
        )
        self._input_bounds = tuple((p.name, p.low, p.high) for p in self.model_class.INPUTS)
        self._fixed_vrs = tuple(
            vr for slot, vr in self._param_slots if slot.name in self.fixed_parameters
        )
        self._fixed_at_init: dict[int, Any] = {}
        self._slot_of = {vr: slot for slot, vr in self._param_slots}
        self._vrs_of_kind = {
            kind: frozenset(vr for vr, k in enumerate(self._kind) if k == kind)
            for kind in ("real", "integer", "boolean", "string")
        }
        self._input_vrs = frozenset(vr for vr, r in enumerate(self._role) if r == _INPUT)
        self._warn_if_foreign_code()

    # ------------------------------------------------------------------ registration

    def _add(self, var, role: int, start: Any, kind: str = "real") -> int:
        vr = len(self._values)
        self._values.append(start)
        self._role.append(role)
        self._kind.append(kind)
        self._names.append(var.name)
        values = self._values
        var.getter = lambda: values[vr]
        var.setter = lambda x: self.set_real([vr], [x])
        self.register_variable(var)
        return vr

    def _register_ports(self) -> None:
        for port in self.model_class.INPUTS:
            var = UnitReal(
                port.name, unit=port.unit, low=port.low, high=port.high, start=port.start,
                description=port.description, causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous,
            )
            self._add(var, _INPUT, float(port.start))
            self._u[port.name] = float(port.start)
        for port in self.model_class.OUTPUTS:
            var = UnitReal(
                port.name, unit=port.unit, description=port.description,
                causality=Fmi2Causality.output,
                variability=(Fmi2Variability.discrete if port.discrete
                             else Fmi2Variability.continuous),
                initial=Fmi2Initial.calculated,
            )
            self._add(var, _OUTPUT, float(port.start))

    def _register_parameters(self) -> None:
        taken = set(self._names)
        for slot in parameter_slots(self.parameters, self.parameter_ranges):
            if slot.name in taken:
                raise ValueError(f"{self.fmu_name}: parameter {slot.name!r} shadows a port")
            variability = (
                Fmi2Variability.fixed if slot.name in self.fixed_parameters
                else Fmi2Variability.tunable
            )
            common = dict(
                description=slot.description, causality=Fmi2Causality.parameter,
                variability=variability, initial=Fmi2Initial.exact, start=slot.start,
            )
            if slot.kind == "real":
                var = UnitReal(slot.name, unit=slot.unit, low=slot.low, high=slot.high, **common)
            elif slot.kind == "integer":
                var = RangedInteger(slot.name, low=slot.low, high=slot.high, **common)
            elif slot.kind == "boolean":
                var = Boolean(slot.name, **common)
            else:
                var = String(slot.name, **common)
            self._param_slots.append((slot, self._add(var, _PARAMETER, slot.start, slot.kind)))

    def _warn_if_foreign_code(self) -> None:
        """Warn when this FMU runs another build's ``cvt_fmu`` (first loaded copy wins)."""
        if not self.resources:
            return
        own = Path(self.resources) / BUILD_ID_FILE
        if not own.is_file():
            return
        loaded_root = Path(cvt_fmu.__file__).resolve().parent.parent
        loaded = loaded_root / BUILD_ID_FILE
        own_id = own.read_text().strip()
        loaded_id = loaded.read_text().strip() if loaded.is_file() else "unbundled"
        if loaded_id != own_id:
            self.log(
                f"{self.fmu_name} (build {own_id}) runs the cvt_fmu package already loaded "
                f"in this Python process from {loaded_root} (build {loaded_id}): all "
                "pythonfmu FMUs of one process share one interpreter",
                Fmi2Status.warning,
            )

    # --------------------------------------------------------------- FMI life cycle

    def exit_initialization_mode(self):
        try:
            self._fixed_at_init = {vr: self._values[vr] for vr in self._fixed_vrs}
            self._initialized = True
            if self._apply_parameters():
                self._copy_outputs(self._model.outputs())
        except Exception as exc:  # noqa: BLE001 - pythonfmu would make it fmi2Fatal
            self._internal_error("exit_initialization_mode", exc)

    def do_step(self, current_time: float, step_size: float) -> bool:
        """One communication step; refused (fmi2Discard) with the FMU left as it was."""
        try:
            return self._do_step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - pythonfmu would make it fmi2Fatal
            return self._internal_error(f"do_step at t = {current_time!r} s", exc)

    def _do_step(self, current_time: float, step_size: float) -> bool:
        max_step_s = (self.model_class if self._model is None else type(self._model)).MAX_STEP_S
        if not 0.0 < step_size <= max_step_s:  # False for NaN
            return self._refuse_message(
                f"{self.fmu_name}: communication step size = {step_size!r} s is outside "
                f"the accepted range (0, {max_step_s:g}] s")
        if current_time - current_time != 0.0:  # NaN or inf
            return self._refuse_message(
                f"{self.fmu_name}: current communication point = {current_time!r} s "
                "must be finite")
        if self._params_changed or self._failure is not None:
            if not self._apply_parameters():
                return False
        u = self._u
        for name, low, high in self._input_bounds:
            x = u[name]
            if not (low <= x <= high and x - x == 0.0):  # x - x is NaN for inf and NaN
                return self._refuse(self.model_class.check_inputs, u)
        model = self._model
        before = model.get_state()
        try:
            y = model.advance(current_time, step_size, u)
        except CvtFmuError as exc:  # a model's own check (step size, combination of inputs)
            model.set_state(before)
            return self._refuse_message(f"{self.fmu_name} at t = {current_time:g} s: {exc}")
        except Exception:
            model.set_state(before)
            raise
        if not self._copy_outputs(y):
            model.set_state(before)  # the step is refused: nothing of it stays
            return False
        return True

    def _internal_error(self, where: str, exc: BaseException) -> bool:
        """An exception the adapter did not expect: logged as fmi2Error, never fatal."""
        return self._refuse_message(
            f"{self.fmu_name}: {where} failed ({type(exc).__name__}: {exc}); "
            "the call was refused")

    def _copy_outputs(self, y: Mapping[str, float]) -> bool:
        """Copy the outputs, all or none: a non-finite one refuses the step."""
        for name, _ in self._output_slots:
            x = y[name]
            if x - x != 0.0:  # NaN or inf
                return self._refuse_message(f"{self.fmu_name}: output {name} = {x!r}")
        values = self._values
        for name, vr in self._output_slots:
            values[vr] = y[name]
        return True

    def _refuse(self, check: Callable[[Mapping[str, float]], Any], u) -> bool:
        try:
            check(u)
        except CvtFmuError as exc:
            return self._refuse_message(f"{self.fmu_name}: {exc}")
        return self._refuse_message(f"{self.fmu_name}: inputs refused")

    def _refuse_message(self, message: str) -> bool:
        self.log(message, Fmi2Status.error)
        return False

    def _apply_parameters(self) -> bool:
        """Rebuild parameters (and the model, keeping its state); log and refuse if bad."""
        self._params_changed = False
        for vr, value in self._fixed_at_init.items():
            if self._values[vr] != value:
                self._failure = (
                    f"{self.fmu_name}: parameter {self._names[vr]} is fixed after "
                    f"initialisation (set to {self._values[vr]!r}, initialised with {value!r})"
                )
                self.log(self._failure, Fmi2Status.error)
                return False
        try:
            params = self._pending_parameters()
            model = type(self).build_model(params)
            self._check_ports(model)
        except (CvtFmuError, ValueError, TypeError) as exc:
            self._failure = f"{self.fmu_name}: {exc}"
            self.log(self._failure, Fmi2Status.error)
            return False
        if self._model is not None:
            model.set_state(self._model.get_state())
        self._params, self._model, self._failure = params, model, None
        return True

    def _check_ports(self, model: DynamicModel) -> None:
        """A model built for other parameters (fidelity 1) must serve this FMU's ports:
        the same names, units and accepted input ranges as declared."""
        if type(model) is self.model_class:
            return
        problems = []
        for kind, declared, served in (("input", self.model_class.INPUTS, model.INPUTS),
                                       ("output", self.model_class.OUTPUTS, model.OUTPUTS)):
            have = {p.name: p for p in served}
            for port in declared:
                other = have.get(port.name)
                if other is None:
                    problems.append(f"{kind} {port.name} missing")
                elif other.unit != port.unit:
                    problems.append(f"{kind} {port.name} in {other.unit}, declared {port.unit}")
                elif kind == "input" and (other.low, other.high) != (port.low, port.high):
                    problems.append(f"input {port.name} accepts [{other.low:g}, {other.high:g}]"
                                    f", declared [{port.low:g}, {port.high:g}]")
            extra = sorted(set(have) - {p.name for p in declared})
            if kind == "input" and extra:
                problems.append(f"inputs unknown {extra}")
        if problems:
            raise CvtFmuError(
                f"{type(model).__name__} does not serve this FMU's ports: {'; '.join(problems)}")

    @classmethod
    def build_model(cls, params: Any) -> DynamicModel:
        """The model for these parameters (override when the constructor differs)."""
        return cls.model_class(params)

    # ------------------------------------------------------------- get / set values

    def get_real(self, vrs):
        return self._get(vrs, "real", 0.0)

    def set_real(self, vrs, values):
        self._set(vrs, values, "real")

    def get_integer(self, vrs):
        return self._get(vrs, "integer", 0)

    def set_integer(self, vrs, values):
        self._set(vrs, values, "integer")

    def get_boolean(self, vrs):
        return self._get(vrs, "boolean", False)

    def set_boolean(self, vrs, values):
        self._set(vrs, values, "boolean")

    def get_string(self, vrs):
        return self._get(vrs, "string", "")

    def set_string(self, vrs, values):
        self._set(vrs, values, "string")

    def _get(self, vrs, kind: str, blank):
        """The values, or (refused, logged as fmi2Error) one ``blank`` per reference."""
        try:
            if self._vrs_of_kind[kind].issuperset(vrs):
                values = self._values
                return [values[vr] for vr in vrs]
            self._refuse_message(self._reference_problem(vrs, kind))
        except Exception as exc:  # noqa: BLE001 - pythonfmu would make it fmi2Fatal
            self._internal_error("get", exc)
        return [blank] * len(vrs)

    def _reference_problem(self, vrs, kind: str) -> str:
        """What is wrong with the first reference of ``vrs`` that is not a ``kind``."""
        vr = next(vr for vr in vrs if vr not in self._vrs_of_kind[kind])
        if not 0 <= vr < len(self._values):
            return (f"{self.fmu_name}: no variable has value reference {vr} "
                    f"(0..{len(self._values) - 1})")
        return f"{self.fmu_name}: {self._names[vr]} is of type {self._kind[vr]}, not {kind}"

    def _set(self, vrs, values, kind: str) -> None:
        """Store the values, all or none: a refused call is logged (fmi2Error) and
        nothing of it is kept."""
        try:
            inputs_only = self._input_vrs.issuperset(vrs)
            problem = None if inputs_only else self._set_problem(vrs, values, kind)
            if problem is not None:
                self._refuse_message(problem)
                return
            store, role, names, u = self._values, self._role, self._names, self._u
            for vr, x in zip(vrs, values, strict=True):
                store[vr] = x
                r = role[vr]
                if r == _INPUT:
                    u[names[vr]] = x
                elif r == _PARAMETER:
                    self._params_changed = True
        except Exception as exc:  # noqa: BLE001 - pythonfmu would make it fmi2Fatal
            self._internal_error("set", exc)

    def _set_problem(self, vrs, values, kind: str) -> str | None:
        """Why this set call is refused, or None: an unknown reference or another type,
        an output, a fixed parameter after initialisation, a parameter out of its range."""
        if len(vrs) != len(values):
            return f"{self.fmu_name}: {len(vrs)} value references for {len(values)} values"
        if not self._vrs_of_kind[kind].issuperset(vrs):
            return self._reference_problem(vrs, kind)
        for vr, x in zip(vrs, values, strict=True):
            role, name = self._role[vr], self._names[vr]
            if role == _INPUT:
                continue  # an input is checked by the step that uses it (fmi2Discard)
            if role == _OUTPUT:
                return f"{self.fmu_name}: {name} is an output; only inputs and parameters are set"
            if self._initialized and vr in self._fixed_at_init and x != self._fixed_at_init[vr]:
                return (f"{self.fmu_name}: parameter {name} is fixed after initialisation "
                        f"(set to {x!r}, initialised with {self._fixed_at_init[vr]!r})")
            slot = self._slot_of[vr]
            if slot.kind in ("real", "integer"):
                try:
                    check_range(name, x, low=slot.low, high=slot.high, unit=slot.unit)
                except ParameterError as exc:
                    return f"{self.fmu_name}: parameter {exc}"
        if self._initialized:
            # between steps a tunable parameter is checked whole at the set call (before
            # initialisation ends, parameters are set one by one and checked together
            # when it ends, so a combination is never judged half-set)
            return self._parameters_problem(dict(zip(vrs, values, strict=True)))
        return None

    def _pending_parameters(self, overrides: Mapping[int, Any] | None = None) -> Any:
        """The parameter dataclass the present values (and ``overrides``) make."""
        overrides = overrides or {}
        changes = {
            slot.path: overrides.get(vr, self._values[vr])
            for slot, vr in self._param_slots
            if overrides.get(vr, self._values[vr]) != _start_of(self._params, slot.path)
        }
        return _replaced(self._params, changes) if changes else self._params

    def _parameters_problem(self, overrides: Mapping[int, Any]) -> str | None:
        if not any(self._role[vr] == _PARAMETER for vr in overrides):
            return None
        try:
            self._pending_parameters(overrides)
        except (CvtFmuError, ValueError, TypeError) as exc:
            return f"{self.fmu_name}: {exc}"
        return None

    # ------------------------------------------------------------------ FMU state

    def _fmu_state(self) -> dict[str, Any]:
        """Every value, the applied parameters' status and the model state (JSON-safe)."""
        state = None if self._model is None else [float(x) for x in self._model.get_state()]
        return {"values": list(self._values), "model_state": state,
                "initialized": self._initialized,
                "fixed_at_init": [[vr, v] for vr, v in self._fixed_at_init.items()]}

    def _get_fmu_state(self) -> dict[str, Any]:
        try:
            return self._fmu_state()
        except Exception as exc:  # noqa: BLE001 - pythonfmu would make it fmi2Fatal
            self._internal_error("get FMU state", exc)
            return {_INVALID_STATE: f"taken after an error: {type(exc).__name__}"}

    def _set_fmu_state(self, state: Mapping[str, Any]) -> None:
        """Restore a state of ours, or refuse it whole and keep the present one.

        A refusal is logged with status error, which the FMU's front binary returns as
        ``fmi2Error`` from ``fmi2SetFMUstate``; the instance goes on from where it was.
        """
        try:
            problem = self._state_problem(state)
            if problem is None:
                before = self._fmu_state()
                try:
                    self._restore(state)
                except Exception as exc:  # noqa: BLE001 - a foreign state must never be fatal
                    self._restore(before)
                    problem = f"{type(exc).__name__}: {exc}"
        except Exception as exc:  # noqa: BLE001
            problem = f"{type(exc).__name__}: {exc}"
        if problem is not None:
            self._refuse_message(f"{self.fmu_name}: FMU state refused ({problem}); "
                                 "the instance keeps its present state")

    def _state_problem(self, state: Any) -> str | None:
        """What makes ``state`` something no instance of this FMU wrote, or None."""
        if not isinstance(state, Mapping) or _INVALID_STATE in state:
            return state.get(_INVALID_STATE) if isinstance(state, Mapping) else "not an object"
        keys = {"values", "model_state", "initialized", "fixed_at_init"}
        if set(state) != keys:
            return f"keys {sorted(state)}, expected {sorted(keys)}"
        values = state["values"]
        if not isinstance(values, list) or len(values) != len(self._values):
            return f"values must be a list of {len(self._values)} numbers"
        if not all(isinstance(v, int | float | str) for v in values):
            return "values must be numbers"
        model_state = state["model_state"]
        if model_state is not None and not (
            isinstance(model_state, list)
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in model_state)
        ):
            return "model_state must be null or a list of numbers"
        if not isinstance(state["initialized"], bool):
            return "initialized must be true or false"
        fixed = state["fixed_at_init"]
        if not isinstance(fixed, list) or not all(
            isinstance(p, list) and len(p) == 2 and isinstance(p[0], int)
            and 0 <= p[0] < len(self._values) for p in fixed
        ):
            return "fixed_at_init must be a list of [value reference, value] pairs"
        return None

    def _restore(self, state: Mapping[str, Any]) -> None:
        self._values[:] = state["values"]
        for vr, name in enumerate(self._names):
            if self._role[vr] == _INPUT:
                self._u[name] = self._values[vr]
        self._initialized = state["initialized"]
        self._fixed_at_init = {int(vr): v for vr, v in state["fixed_at_init"]}
        self._params, self._model = self.parameters, None
        if state["model_state"] is None:  # taken before initialisation ended
            self._params_changed = True
        elif self._apply_parameters():
            self._model.set_state(np.asarray(state["model_state"], dtype=np.float64))

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        """Bytes from a host are data: decoded as JSON only, never unpickled or evaluated.

        Anything that does not decode becomes a marked state that ``_set_fmu_state``
        refuses (raising here would be fmi2Fatal in pythonfmu 0.7).
        """
        try:
            decoded = json.loads(bytes(state).decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            return {_INVALID_STATE: f"serialized state is not JSON: {exc}"}
        if not isinstance(decoded, dict):
            return {_INVALID_STATE: "serialized state is not a JSON object"}
        return decoded

    # ----------------------------------------------------------- model description

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:  # noqa: B006
        root = super().to_xml(model_options)
        root.set("generationTool", f"cvt-fmu {cvt_fmu.__version__} (PythonFMU {PYTHONFMU_VERSION})")
        units = [v.unit for v in self.vars.values() if isinstance(v, UnitReal)]
        root.insert(1, unit_definitions_xml(units))
        # Every output changes only in doStep (none feeds an input straight through), so
        # no output depends directly on an input: dependencies="" (without the attribute
        # FMI 2.0 means "on every input", and loop-analysing importers would see
        # algebraic loops through Driver -> Engine -> CVT -> Vehicle). After
        # initialisation the outputs follow from the parameters only.
        variables = root.find("ModelVariables")
        parameters = " ".join(
            str(index) for index, var in enumerate(variables, start=1)
            if var.get("causality") == "parameter")
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                unknown.set("dependencies", "")
                SubElement(initial, "Unknown", {**unknown.attrib, "dependencies": parameters})
        return root


def _start_of(preset: Any, path: tuple[str | int, ...]) -> Any:
    value = preset
    for key in path:
        value = _child(value, key)
    return value


def detailed_variator(params: Any) -> DynamicModel:
    """``fidelity = 1`` of BeltCVT/ChainCVT: ``cvt_fmu.detailed.detailed_variator(params)``.

    The FMU layer only maps ports; the detailed belt or chain model with the variator's
    ports is the physics modules' to offer. When this build's ``cvt_fmu`` has none for
    ``params.kind``, the parameter is refused (fmi2Discard with the model's message)
    rather than run something else.
    """
    from cvt_fmu.errors import ParameterError

    try:
        from cvt_fmu.detailed import detailed_variator as factory
    except ModuleNotFoundError:
        raise ParameterError(
            f"fidelity = {params.fidelity}: this build's cvt_fmu has no detailed "
            f"{params.kind} model with the variator's ports; accepted: 0"
        ) from None
    return factory(params)
