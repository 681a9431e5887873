"""The co-simulation master: the layout's FMUs under FMPy, stepped together over a cycle.

FMPy does the FMI work (``read_model_description`` with validation, ``extract``,
``fmi2.FMU2Slave``, its status checks raising ``FMICallException``); this module only
wires values. Each communication step is, like ``fmpy/ssp/simulation.py``'s ``do_step``
applied to one FMU after another, Gauss-Seidel in the layout's component order: every
FMU gets its inputs (one ``setReal``), steps from ``t`` to ``t + h`` (``doStep``), and
returns its outputs (one ``getReal``), so FMUs later in the order see this step's
outputs of the earlier ones (Jacobi coupling, every input one step old, let the
controller-variator loop go unstable at 10 ms on US06; see docs/demo.md). The
connections copy outputs to inputs through one value vector with index lists computed
once. The only values not produced by an FMU are the cycle's ``v_ref`` and ``grade``.

Before any FMU is instantiated, every start value is checked against its FMU's
modelDescription.xml: the variable exists with causality ``parameter`` (an input is fed
by a connection, never set by ``--param``), the value has its type, lies within its
declared ``min``/``max`` and, for an Enumeration, is one of its items; and the samples
of the run must fit in memory. An FMU that refuses its start values while initialising
or at its first step (a range only its model knows: ``mass_kg = 1e300``) raises
CosimulationError: such a run has produced nothing, and nothing is returned to write.

A refused step later on, an FMI error or a non-finite output stops the run with the
FMU's name, the time and the FMU's last log line (captured through the logger
callback); Ctrl-C stops it too. Either way the samples up to that time come back,
marked incomplete, and every instance is terminated and freed (try/finally).
"""

from __future__ import annotations

import math
import os
import shutil
import time
from collections import deque
from collections.abc import Callable, Mapping
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from cvt_fmu.commands.safeguards import SignalFlag
from cvt_fmu.errors import CosimulationError, InputError, check_range
from cvt_fmu.results import SimulationResult

from .cycles import DriveCycle
from .layout import SYSTEM, Layout

__all__ = ["CosimOutcome", "co_simulate", "FmuInstance"]

#: layout system input -> function of the cycle giving its value at t
SOURCES: dict[str, Callable[[DriveCycle, np.ndarray], np.ndarray]] = {
    "v_ref": lambda cycle, t: cycle.v_ref(t),
    "grade": lambda cycle, t: cycle.grade_at(t),
}

#: how many steps between two progress callbacks
PROGRESS_EVERY = 200


@dataclass
class CosimOutcome:
    """What a co-simulation returns, complete or not.

    ``stop_reason`` is ``"completed"``, ``"fmu_error"`` (``error`` names the FMU, the
    time and its log line) or ``"interrupted"`` (SIGINT / Ctrl-C or SIGTERM, whose number
    is ``signal_number``). ``result`` holds every sample up to ``result.time_s[-1]`` in
    either case, names ``component.port``.
    """

    result: SimulationResult
    stop_reason: Literal["completed", "fmu_error", "interrupted"]
    error: str = ""
    wall_s: float = 0.0
    signal_number: int = 0

    @property
    def completed(self) -> bool:
        return self.stop_reason == "completed"


@dataclass
class FmuInstance:
    """One component's FMU under FMPy with its precomputed value-reference lists."""

    name: str
    path: Path
    model_description: object
    fmu: object = None
    unzipdir: str | None = None
    owns_unzipdir: bool = True  # a private extraction, removed when the instance is freed
    initialized: bool = False
    input_names: list[str] = field(default_factory=list)
    input_vrs: list[int] = field(default_factory=list)
    input_sources: np.ndarray | list = field(default_factory=list)  # into the value vector
    output_names: list[str] = field(default_factory=list)
    output_vrs: list[int] = field(default_factory=list)
    output_slots: slice = field(default_factory=lambda: slice(0, 0))
    log: deque = field(default_factory=lambda: deque(maxlen=20))
    io: _Exchange | None = None

    def last_log(self) -> str:
        return self.log[-1] if self.log else "(the FMU logged nothing)"


def co_simulate(
    layout: Layout,
    fmu_paths: Mapping[str, Path],
    cycle: DriveCycle,
    *,
    step_s: float = 0.01,
    stop_s: float | None = None,
    parameters: Mapping[tuple[str, str], str] | None = None,
    progress: Callable[[float], None] | None = None,
) -> CosimOutcome:
    """Co-simulate ``layout`` over ``cycle`` with a fixed communication step.

    Parameters
    ----------
    layout
        Validated layout (components, connections, parameter start values).
    fmu_paths
        Component name -> FMU file.
    cycle
        Drive cycle giving ``v_ref`` and ``grade``.
    step_s
        Communication step [s].
    stop_s
        End time [s] (default: the end of the cycle).
    parameters
        Extra start values ``(component, variable) -> value text``, applied after the
        layout's own (the CLI's ``--param``).
    progress
        Called now and then with the simulated time.
    """
    stop_s = float(cycle.time_s[-1] if stop_s is None else stop_s)
    if not (math.isfinite(step_s) and 0 < step_s <= 1.0):
        raise InputError(f"step = {step_s!r} s is outside the accepted range (0, 1] s")
    n_steps = max(1, int(round((stop_s - cycle.time_s[0]) / step_s)))
    instances = [_describe(name, Path(fmu_paths[name])) for name in layout.components]
    names = _wire(layout, instances)
    starts = _start_values(layout, instances, parameters or {})
    _check_memory(cycle, step_s, n_steps + 1, len(names))
    history = np.full((n_steps + 1, len(names)), np.nan)
    t0 = float(cycle.time_s[0])
    sources = _source_signals(layout, cycle, t0 + step_s * np.arange(n_steps + 1))
    wall0 = time.perf_counter()
    k, reason, error = 0, "completed", ""
    stop = SignalFlag()  # see its docstring: why Ctrl-C only sets a flag here
    try:
        stop.install()
        callbacks = _callbacks(instances)  # kept alive until the instances are freed
        for inst in instances:  # a failure here raises: there is nothing to keep yet
            _instantiate(inst, t0, starts[inst.name], callbacks)
        for inst in instances:
            inst.io = _Exchange.for_instance(inst)
            history[0, inst.output_slots] = inst.fmu.getReal(inst.output_vrs)
        history[:, len(names) - sources.shape[1]:] = sources
        for k in range(1, n_steps + 1):  # noqa: B007 - k is read after the loop
            if stop.signal_number:
                k -= 1
                break
            _step(instances, history[k - 1], history[k], t0 + (k - 1) * step_s, step_s)
            if progress is not None and k % PROGRESS_EVERY == 0:
                progress(t0 + k * step_s)
        if stop.signal_number:
            reason, error = "interrupted", f"interrupted ({stop.name})"
    except CosimulationError as exc:
        if k <= 1:  # refused while initialising or at the first step: nothing was run
            raise
        reason, error, k = "fmu_error", str(exc), k - 1
    except KeyboardInterrupt:
        if k == 0:
            raise
        reason, error, k = "interrupted", "interrupted (Ctrl-C)", k - 1
    finally:
        wall_s = time.perf_counter() - wall0
        _free_all(instances)
        stop.uninstall()
    return CosimOutcome(
        result=_result(history[: k + 1], t0 + step_s * np.arange(k + 1), names, instances),
        stop_reason=reason, error=error, wall_s=wall_s, signal_number=stop.signal_number,
    )


def _step(instances: list[FmuInstance], prev: np.ndarray, row: np.ndarray, t_s: float,
          h_s: float) -> None:
    """One Gauss-Seidel communication step, the FMUs in the layout's order.

    Each FMU in turn gets its inputs (one ``setReal``), steps from ``t_s`` to
    ``t_s + h_s`` and returns its outputs (one ``getReal``); an FMU later in the order
    sees the outputs an earlier one has just produced, an earlier one those of the
    previous communication point. ``prev`` holds the values at ``t_s``; ``row`` (whose
    system-input slots the caller has filled) receives those at ``t_s + h_s``.
    """
    from fmpy.fmi1 import FMICallException

    n_outputs = instances[-1].output_slots.stop  # outputs first, system inputs after them
    row[:n_outputs] = prev[:n_outputs]  # what the FMUs later in the order have not renewed yet
    inst = None
    try:
        for inst in instances:
            row.take(inst.input_sources, out=inst.io.input_values)
            inst.fmu.fmi2SetReal(inst.fmu.component, *inst.io.set_args)
            inst.fmu.doStep(t_s, h_s)
            inst.fmu.fmi2GetReal(inst.fmu.component, *inst.io.get_args)
            row[inst.output_slots] = inst.io.output_values
    except FMICallException as exc:
        raise CosimulationError(
            f"{inst.name} ({inst.path.name}) stopped the run at t = {t_s:g} s: {exc} "
            f"FMU log: {inst.last_log()}"
        ) from None
    if not math.isfinite(float(np.sum(row))):
        _raise_non_finite(instances, row, t_s + h_s)


@dataclass
class _Exchange:
    """Preallocated value-reference and value arrays for an instance's two calls a step.

    ``set_args``/``get_args`` are the (vr array, count, value pointer) arguments of
    FMPy's ``fmi2SetReal``/``fmi2GetReal`` wrappers (which check the returned status),
    built once so that a step converts nothing.
    """

    input_values: np.ndarray
    output_values: np.ndarray
    set_args: tuple
    get_args: tuple

    @classmethod
    def for_instance(cls, inst: FmuInstance) -> _Exchange:
        from ctypes import POINTER, c_double, c_uint

        def vr_array(vrs):
            return (c_uint * len(vrs))(*vrs)

        inputs = np.zeros(len(inst.input_vrs))
        outputs = np.zeros(len(inst.output_vrs))
        as_ptr = POINTER(c_double)
        return cls(
            inputs, outputs,
            (vr_array(inst.input_vrs), len(inst.input_vrs), inputs.ctypes.data_as(as_ptr)),
            (vr_array(inst.output_vrs), len(inst.output_vrs), outputs.ctypes.data_as(as_ptr)),
        )


def _raise_non_finite(instances, values, t_s):
    for inst in instances:
        out = values[inst.output_slots]
        if not np.all(np.isfinite(out)):
            i = int(np.argmin(np.isfinite(out)))
            raise CosimulationError(
                f"{inst.name} ({inst.path.name}) returned {inst.output_names[i]} = {out[i]} "
                f"at t = {t_s:g} s. FMU log: {inst.last_log()}"
            )


def read_model(name: str, path: Path, *, validate: bool = True):
    """FMPy's model description of ``path``, or CosimulationError naming the file.

    A missing file, a file that is not a zip (``BadZipFile``), a zip without a valid
    modelDescription.xml: one line naming the component and the file, not a traceback.
    """
    from fmpy import read_model_description

    if not path.is_file():
        raise CosimulationError(f"{name}: FMU file {str(path)!r} does not exist")
    try:
        return read_model_description(str(path), validate=validate)
    except Exception as exc:  # noqa: BLE001 - zipfile, lxml and FMPy raise what they like
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise CosimulationError(f"{name}: {str(path)!r} is not a readable FMU "
                                f"({type(exc).__name__}: {detail})") from None


def _describe(name: str, path: Path) -> FmuInstance:
    md = read_model(name, path)
    if md.coSimulation is None or md.fmiVersion != "2.0":
        raise CosimulationError(f"{name}: {path.name} is not an FMI 2.0 co-simulation FMU")
    return FmuInstance(name=name, path=path, model_description=md)


def _variables(inst: FmuInstance) -> dict:
    return {v.name: v for v in inst.model_description.modelVariables}


def _wire(layout: Layout, instances: list[FmuInstance]) -> list[str]:
    """Fix the value vector (every FMU output, then the system inputs) and the index lists."""
    names: list[str] = []
    for inst in instances:
        outputs = [v for v in inst.model_description.modelVariables
                   if v.causality == "output" and v.type == "Real"]
        inst.output_names = [v.name for v in outputs]
        inst.output_vrs = [v.valueReference for v in outputs]
        inst.output_slots = slice(len(names), len(names) + len(outputs))
        names += [f"{inst.name}.{v.name}" for v in outputs]
    names += [f"{SYSTEM}.{s}" for s in layout.system_inputs]
    index = {n: i for i, n in enumerate(names)}
    for inst in instances:
        variables = _variables(inst)
        for conn in layout.connections:
            if conn.end_element != inst.name:
                continue
            var = variables.get(conn.end_connector)
            if var is None or var.causality != "input":
                raise CosimulationError(
                    f"layout connection {conn}: {inst.path.name} has no input "
                    f"{conn.end_connector!r}; its inputs: "
                    + ", ".join(v.name for v in variables.values() if v.causality == "input"))
            source = f"{conn.start_element}.{conn.start_connector}"
            if source not in index:
                raise CosimulationError(
                    f"layout connection {conn}: no output {source!r} in the FMUs")
            inst.input_names.append(conn.end_connector)
            inst.input_vrs.append(var.valueReference)
            inst.input_sources.append(index[source])
        inst.input_sources = np.asarray(inst.input_sources, dtype=np.intp)
    return names


def _start_values(layout, instances, overrides) -> dict[str, list[tuple[object, object]]]:
    """Per instance: (variable, typed value) for the layout's parameters and ``--param``s."""
    by_name = {inst.name: inst for inst in instances}
    for component, _ in overrides:
        if component not in by_name:
            raise InputError(f"--param {component}.*: no component {component!r}; "
                             f"valid: {', '.join(by_name)}")
    starts: dict[str, list] = {inst.name: [] for inst in instances}
    for inst in instances:
        texts = {k: v for k, (_, v) in layout.components[inst.name].parameters.items()}
        texts.update({n: v for (c, n), v in overrides.items() if c == inst.name})
        variables = _variables(inst)
        for name, text in texts.items():
            var = variables.get(name)
            label = f"{inst.name}.{name}"
            if var is not None and var.causality != "parameter":
                article = "an" if var.causality[0] in "aeiou" else "a"
                raise InputError(f"{label} is {article} {var.causality} of {inst.path.name}, not a "
                                 f"parameter: start values (--param) are set only on "
                                 f"variables with causality 'parameter'")
            if var is None:
                valid = ", ".join(v.name for v in variables.values()
                                  if v.causality == "parameter")
                raise InputError(f"{label} is not a parameter of {inst.path.name}; "
                                 f"valid: {valid}")
            value = _typed(var, text, label)
            _check_declared_range(var, value, label, inst.path.name)
            starts[inst.name].append((var, value))
    return starts


def _check_declared_range(var, value, label: str, fmu: str) -> None:
    """Refuse a value outside the variable's declared ``min``/``max`` or Enumeration items.

    The variable's own bounds win over its declared type's (FMI 2.0, 2.2.7). A String
    declares no set of values in FMI 2.0: an FMU refusing one refuses it while
    initialising, which stops the run before anything is written.
    """
    declared = getattr(var, "declaredType", None)
    if var.type == "Enumeration" and declared is not None and declared.items:
        values = {int(item.value): item.name for item in declared.items}
        if value not in values:
            raise InputError(f"{label} = {value!r} is not an item of its Enumeration in "
                             f"{fmu}; valid: "
                             + ", ".join(f"{v} ({n})" for v, n in sorted(values.items())))
        return
    if var.type not in ("Real", "Integer"):
        return
    low = var.min if var.min is not None else getattr(declared, "min", None)
    high = var.max if var.max is not None else getattr(declared, "max", None)
    if low is None and high is None:
        return
    unit = var.unit or getattr(declared, "unit", None) or ""
    try:
        check_range(label, value, low=-math.inf if low is None else float(low),
                    high=math.inf if high is None else float(high),
                    unit="" if unit == "1" else unit, error=InputError)
    except InputError as exc:
        raise InputError(f"{exc} (declared by {fmu})") from None


def _check_memory(cycle: DriveCycle, step_s: float, rows: int, columns: int) -> None:
    """Refuse a run whose samples (rows x columns doubles) need over half the memory left.

    Why half: the summary, the JSON and the recording take copies of some columns.
    """
    need = 8.0 * rows * columns
    available = _available_memory_bytes()
    if available is not None and need > 0.5 * available:
        raise InputError(
            f"cycle {cycle.name!r} ({cycle.duration_s:g} s) at step {step_s:g} s is "
            f"{rows - 1} steps of {columns} signals, {need / 1e9:.3g} GB of samples: more "
            f"than half the {available / 1e9:.3g} GB of memory available; shorten it "
            f"(--stop) or lengthen the step (--step)")


def _available_memory_bytes() -> float | None:
    """MemAvailable from /proc/meminfo (Linux), else free physical pages, else None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _typed(var, text: str, label: str):
    """Parse ``text`` as the variable's FMI type, refusing what the type cannot hold."""
    try:
        if var.type == "Real":
            value = float(text)
            if not math.isfinite(value):
                raise ValueError
            return value
        if var.type in ("Integer", "Enumeration"):
            return int(text)
        if var.type == "Boolean":
            flag = {"true": True, "1": True, "false": False, "0": False}[str(text).lower()]
            return flag
        return str(text)
    except (ValueError, KeyError):
        raise InputError(f"{label} = {text!r} is not a valid {var.type} value") from None


def _instantiate(inst: FmuInstance, t0: float, starts, callbacks) -> None:
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = inst.model_description
    inst.unzipdir = _shared_extraction(inst.path)
    inst.owns_unzipdir = inst.unzipdir is None
    if inst.unzipdir is None:
        inst.unzipdir = extract(str(inst.path))
    inst.fmu = FMU2Slave(guid=md.guid, unzipDirectory=inst.unzipdir,
                         modelIdentifier=md.coSimulation.modelIdentifier,
                         instanceName=inst.name)
    try:
        inst.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        inst.fmu.setupExperiment(startTime=t0)
        for var, value in starts:
            _set_typed(inst.fmu, var, value)
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
        inst.initialized = True
    except FMICallException as exc:
        raise CosimulationError(
            f"{inst.name} ({inst.path.name}) failed to initialise: {exc} "
            f"FMU log: {inst.last_log()}") from None


def _set_typed(fmu, var, value) -> None:
    vr = [var.valueReference]
    if var.type == "Real":
        fmu.setReal(vr, [value])
    elif var.type in ("Integer", "Enumeration"):
        fmu.setInteger(vr, [value])
    elif var.type == "Boolean":
        fmu.setBoolean(vr, [value])
    else:
        fmu.setString(vr, [value])


def _callbacks(instances: list[FmuInstance]):
    """FMI callbacks whose logger keeps each instance's recent messages (for error reports).

    FMPy's native logger proxy (which formats the variadic message) holds one Python
    logger for the whole process, so one logger serves every instance and routes each
    message by the instance name the FMU passes back.
    """
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )
    from fmpy.logging import addLoggerProxy

    by_name = {inst.name: inst for inst in instances}

    def logger(_env, instance, status, category, message):
        name = instance.decode("utf-8", "replace") if instance else ""
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else str(status)
        if name in by_name:
            by_name[name].log.append(f"[{cat}] {text}")

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    return callbacks


def _source_signals(layout: Layout, cycle: DriveCycle, time_s: np.ndarray) -> np.ndarray:
    """The system inputs (cycle ``v_ref``, ``grade``) at every communication point."""
    return np.column_stack([SOURCES[name](cycle, time_s) for name in layout.system_inputs])


def _free_all(instances: list[FmuInstance]) -> None:
    """Terminate and free every instance that exists, whatever state it is in."""
    for inst in instances:
        if inst.fmu is not None and inst.fmu.component is not None:
            try:
                if inst.initialized:
                    inst.fmu.terminate()
            except Exception:  # noqa: BLE001 - a failing FMU may refuse terminate; free anyway
                pass
            try:
                inst.fmu.freeInstance()
            except Exception:  # noqa: BLE001
                pass
        if inst.unzipdir and inst.owns_unzipdir:
            shutil.rmtree(inst.unzipdir, ignore_errors=True)


def _shared_extraction(path: Path) -> str | None:
    """The FMU unpacked once per file content into ``$CVT_FMU_UNZIP_DIR`` (default
    ``~/.cache/cvt-fmu/unzipped``), or None where that folder cannot be written.

    Why: the variator kernels are numba functions cached beside their source; a fresh
    extraction per run gives fresh source paths and stamps, so every run (and every sweep
    point) would compile again, 15-25 s each. One folder per build GUID stays valid for
    exactly that file: it is named by the SHA-256 of the FMU's bytes (not its GUID, which
    a modified copy keeps), filled in a temporary sibling and renamed into place, so
    concurrent runs (a Dask sweep) never see a half-written folder.
    """
    import hashlib
    import os
    import tempfile

    from fmpy import extract

    root = Path(os.environ.get("CVT_FMU_UNZIP_DIR")
                or Path.home() / ".cache" / "cvt-fmu" / "unzipped")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:24]
    target = root / f"{path.stem}-{digest}"
    if (target / "modelDescription.xml").is_file():
        return str(target)
    try:
        root.mkdir(parents=True, exist_ok=True)
        staging = tempfile.mkdtemp(prefix=f".{path.stem}-", dir=root)
        extract(str(path), unzipdir=staging)
        try:
            os.rename(staging, target)
        except OSError:  # another run put the same build in place first
            shutil.rmtree(staging, ignore_errors=True)
    except OSError:
        return None
    return str(target) if (target / "modelDescription.xml").is_file() else None


def _result(history, time_s, names, instances) -> SimulationResult:
    """Outputs as ``component.port``, plus every connected input as the value it received.

    Row ``k`` of an output is what the FMU returned at ``t[k]`` (a step mean or an end
    value over the step ending there); row ``k`` of an input is the value the FMU held
    over that same step: this step's output of an FMU earlier in the order (or the
    cycle), the previous communication point's of one later in the order.
    """
    signals = {name.lstrip("."): history[:, i] for i, name in enumerate(names)}
    units = {}
    n_outputs = instances[-1].output_slots.stop
    for inst in instances:
        variables = _variables(inst)
        for out in inst.output_names:
            units[f"{inst.name}.{out}"] = _unit(variables[out])
        for name, src in zip(inst.input_names, inst.input_sources, strict=True):
            received = history[:, src]
            if inst.output_slots.start <= src < n_outputs:  # from an FMU later in the order
                received = np.concatenate([received[:1], received[:-1]])
            signals[f"{inst.name}.{name}"] = received
            units[f"{inst.name}.{name}"] = _unit(variables[name])
    for key in [k for k in signals if "." not in k]:  # system inputs: kept under their sink
        del signals[key]
    return SimulationResult(time_s=time_s, signals=signals, units=units)


def _unit(var) -> str:
    return var.declaredType.unit if getattr(var, "declaredType", None) is not None and \
        getattr(var.declaredType, "unit", None) else (getattr(var, "unit", None) or "")
