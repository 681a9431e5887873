"""One demo run, from options to a summary: what the CLI and every sweep worker call.

:func:`prepare` checks everything that can be checked without FMUs (cycle file, layout,
``--param`` syntax, vehicle preset, step) so that a bad option fails in a second;
:func:`run_cycle` then co-simulates and summarizes; the CLI writes the files.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from cvt_fmu.errors import InputError

from .cycles import DriveCycle, load_cycle
from .layout import Layout, layout_for, parse_param_override
from .master import CosimOutcome, co_simulate, read_model
from .results import RunSummary, summarize

__all__ = ["VEHICLE_PRESETS", "RunOptions", "PreparedRun", "prepare", "run_cycle"]

CvtChoice = Literal["belt", "chain", "stepped"]


def _vehicle_presets() -> dict:
    from cvt_fmu.vehicle import CAMRY_2016_LE, COROLLA_2016_LE_CVT

    return {"compact": COROLLA_2016_LE_CVT, "midsize": CAMRY_2016_LE}


#: --vehicle names -> cvt_fmu.vehicle presets (their fields become Vehicle.fmu start values)
VEHICLE_PRESETS = ("compact", "midsize")


@dataclass(frozen=True)
class RunOptions:
    """Everything a run needs, as the CLI takes it."""

    cycle: str = "wltc3b"
    cvt: CvtChoice = "belt"
    fidelity: int = 0
    vehicle: str = "compact"
    step_s: float = 0.01
    params: tuple[str, ...] = ()  # "component.name=value"
    stop_s: float | None = None
    fmu_dir: str | None = None


@dataclass(frozen=True)
class PreparedRun:
    """Checked options: the cycle read, the layout chosen, the start values gathered."""

    options: RunOptions
    cycle: DriveCycle
    layout: Layout
    start_values: dict[tuple[str, str], str] = field(default_factory=dict)


def prepare(options: RunOptions) -> PreparedRun:
    """Check the options and read the cycle; raise InputError naming the bad option.

    ``stop_s`` must lie within the cycle (finite, after its start, at most its end);
    the run then ends at ``stop_s`` even between two samples of the trace.
    """
    cycle = load_cycle(options.cycle)
    if options.stop_s is not None:
        cycle = cycle.segment(options.stop_s)
    layout = layout_for(options.cvt)
    if options.fidelity not in (0, 1):
        raise InputError(f"fidelity = {options.fidelity!r} is not 0 (reduced order) or 1")
    if not (math.isfinite(options.step_s) and 1e-4 <= options.step_s <= 0.1):
        raise InputError(f"step = {options.step_s!r} s is outside the accepted range "
                         f"[0.0001, 0.1] s")
    if cycle.duration_s < options.step_s:
        raise InputError(f"cycle {cycle.name!r} lasts {cycle.duration_s:g} s, less than one "
                         f"communication step ({options.step_s:g} s): nothing to run")
    starts = _vehicle_start_values(options.vehicle)
    if options.cvt != "stepped":
        starts[("cvt", "fidelity")] = str(options.fidelity)
    for text in options.params:
        component, name, value = parse_param_override(text)
        if component not in layout.components:
            raise InputError(f"--param {text!r}: no component {component!r} in the "
                             f"{options.cvt} layout; valid: {', '.join(layout.components)}")
        starts[(component, name)] = value
    return PreparedRun(options, cycle, layout, starts)


def _vehicle_start_values(name: str) -> dict[tuple[str, str], str]:
    presets = _vehicle_presets()
    if name not in presets:
        raise InputError(f"vehicle = {name!r} is not a preset; valid: {', '.join(presets)}")
    return {("vehicle", f.name): repr(float(getattr(presets[name], f.name)))
            for f in dataclasses.fields(presets[name])}


def mirrored_variator_values(prepared: PreparedRun,
                             fmu_paths: dict[str, Path]) -> dict[tuple[str, str], str]:
    """The controller's copy of the variator parameters, made equal to the CVT FMU's.

    The CVT controller carries the variator's parameters (``variator.<name>``) to compute
    radii, torque capacity and the thrust ratio. Whatever the CVT FMU runs with (its
    defaults, the chain's, ``--param cvt.friction_model=3``) is copied to those
    ``controller.variator.*`` start values, unless the user set one explicitly (their
    ``--param`` is applied after these). Only names both FMUs have are copied.
    """
    if "controller" not in prepared.layout.components or "cvt" not in fmu_paths:
        return {}

    def parameters(name):
        md = read_model(name, Path(fmu_paths[name]), validate=False)
        return {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}

    cvt = parameters("cvt")
    cvt.update({n: v for (c, n), v in prepared.start_values.items() if c == "cvt"})
    controller = parameters("controller")
    return {("controller", f"variator.{name}"): str(value) for name, value in cvt.items()
            if f"variator.{name}" in controller and value is not None}


def run_cycle(
    prepared: PreparedRun,
    fmu_paths: dict[str, Path],
    *,
    progress: Callable[[float], None] | None = None,
) -> tuple[CosimOutcome, RunSummary]:
    """Co-simulate a prepared run and summarize it (complete or not)."""
    opts = prepared.options
    starts = {**mirrored_variator_values(prepared, fmu_paths), **prepared.start_values}
    outcome = co_simulate(prepared.layout, fmu_paths, prepared.cycle, step_s=opts.step_s,
                          parameters=starts, progress=progress)
    summary = summarize(
        outcome.result, cycle=prepared.cycle.name, cvt=opts.cvt, fidelity=opts.fidelity,
        step_s=opts.step_s, wall_s=outcome.wall_s, completed=outcome.completed,
        error=outcome.error, parameters=opts.params,
    )
    return outcome, summary
