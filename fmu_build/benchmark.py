"""Per-call cost of one built FMU under FMPy: fmi2SetReal, fmi2DoStep, fmi2GetReal.

Run ``python -m fmu_build.benchmark [NAME] [--calls N]`` (default Vehicle, 20000 calls;
NAME ``trivial`` is a one-input, one-output pythonfmu slave without the adapter: the
cost of pythonfmu's C wrapper and FMPy alone).
It builds the FMU into a temporary directory, steps it like the demo's master does
(one setReal of all inputs, one doStep, one getReal of all outputs per step) and
prints the mean wall time per call, next to the model's own ``advance`` in process so
that the FMI overhead shows. Timings are noisy on a shared machine: run it twice.
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from pathlib import Path

#: a plain FMPy host, run as ``python -c PLAIN_HOST_SCRIPT UNZIPPED_DIR [EXIT_STATUS]``:
#: instantiate the unpacked FMU, 10 steps of 10 ms, terminate, free, print "freed" and
#: exit with EXIT_STATUS (default 0), as a master does (the exit tests and valgrind runs)
PLAIN_HOST_SCRIPT = r"""
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

unzipped = sys.argv[1]
md = read_model_description(unzipped)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="host")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
for k in range(10):
    fmu.doStep(k * 0.01, 0.01)
fmu.terminate()
fmu.freeInstance()
print("freed", flush=True)
sys.exit(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
"""


def _per_call_us(fn, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls * 1e6


#: the cheapest possible pythonfmu slave: what pythonfmu's C wrapper costs by itself
TRIVIAL_SLAVE = """
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class CvtFmuBenchTrivial(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = "Trivial"
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, start=0.0))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y += self.u * step_size
        return True
"""


def measure(name: str, calls: int) -> dict[str, float]:
    """Mean microseconds per call of setReal, doStep, getReal and model.advance."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from .build import FMU_SCRIPTS, SLAVE_DIR, build_fmu, bundle

    with tempfile.TemporaryDirectory() as tmp:
        if name == "trivial":
            script = Path(tmp) / "cvtfmu_bench_trivial.py"
            script.write_text(TRIVIAL_SLAVE)
        else:
            script = SLAVE_DIR / FMU_SCRIPTS[name]
        path = build_fmu(script, Path(tmp), code=bundle())
        md = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        inputs = [v for v in md.modelVariables if v.causality == "input"]
        outputs = [vr[v.name] for v in md.modelVariables if v.causality == "output"]
        in_vrs = [v.valueReference for v in inputs]
        in_values = [float(v.start) for v in inputs]
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=tmp + "/u"),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        clock = {"t": 0.0}
        dt = 0.01

        def do_step():
            fmu.doStep(clock["t"], dt)
            clock["t"] += dt

        # FMPy's convenience methods build ctypes arrays on every call; a lean master
        # builds them once and calls the raw fmi2* functions (both are measured)
        c_in_vrs = (ctypes.c_uint * len(in_vrs))(*in_vrs)
        c_in = (ctypes.c_double * len(in_vrs))(*in_values)
        c_out_vrs = (ctypes.c_uint * len(outputs))(*outputs)
        c_out = (ctypes.c_double * len(outputs))()
        comp = fmu.component
        figures = {
            "setReal": _per_call_us(lambda: fmu.setReal(in_vrs, in_values), calls),
            "doStep": _per_call_us(do_step, calls),
            "getReal": _per_call_us(lambda: fmu.getReal(outputs), calls),
            "raw fmi2SetReal": _per_call_us(
                lambda: fmu.fmi2SetReal(comp, c_in_vrs, len(in_vrs), c_in), calls),
            "raw fmi2GetReal": _per_call_us(
                lambda: fmu.fmi2GetReal(comp, c_out_vrs, len(outputs), c_out), calls),
        }
        fmu.terminate()
        fmu.freeInstance()
    if name != "trivial":
        figures["model.advance"] = _model_advance_us(name, calls, dt)
    return figures


def _model_advance_us(name: str, calls: int, dt: float) -> float:
    import importlib.util

    from .build import FMU_SCRIPTS, SLAVE_DIR

    spec = importlib.util.spec_from_file_location("bench_slave", SLAVE_DIR / FMU_SCRIPTS[name])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    cls = next(v for v in vars(module).values()
               if isinstance(v, type) and v.__module__ == "bench_slave")
    model = cls.build_model(cls.parameters)
    u = {p.name: p.start for p in cls.model_class.INPUTS}
    clock = {"t": 0.0}

    def advance():
        model.advance(clock["t"], dt, u)
        clock["t"] += dt

    return _per_call_us(advance, calls)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", nargs="?", default="Vehicle")
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args(argv)
    figures = measure(args.name, args.calls)
    for call, us in figures.items():
        print(f"{args.name:10s} {call:16s} {us:8.2f} us/call  ({args.calls} calls)")
    per_step = figures["setReal"] + figures["doStep"] + figures["getReal"]
    raw = figures["raw fmi2SetReal"] + figures["doStep"] + figures["raw fmi2GetReal"]
    print(f"{args.name:10s} {'one step':14s} {per_step:8.2f} us (setReal + doStep + getReal)")
    print(f"{args.name:10s} {'one step, raw':14s} {raw:8.2f} us (cached ctypes arrays)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
