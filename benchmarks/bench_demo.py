"""Speed of the powertrain demo, its FMI overhead floor, and the drive-cycle checks.

Run: ``.venv/bin/python benchmarks/bench_demo.py [--cycle wltc3b] [--step 0.01]
[--checks]``. Prints; asserts nothing. The machine is shared: timings are noisy, run it
twice and report them as measured.

1. The real FMUs (built into a temporary folder): the reduced-order belt CVT
   (fidelity 0) over the cycle at the communication step: wall time, real-time factor.
2. The same master loop over stand-in FMUs with the same ports and no physics, built
   with pythonfmu from the tiny slave script below (``SLAVE_TEMPLATE``, written into
   the temporary folder): the FMI overhead of the master, and the ratio of the two.
3. pythonfmu's own floor: five minimal pythonfmu slaves with the real FMUs' input and
   output counts (``get_real``/``set_real`` list look-ups, ``do_step`` one assignment,
   ``LEAN_SLAVE``), stepped by the leanest Gauss-Seidel loop (FMPy's raw ``fmi2SetReal``,
   ``fmi2DoStep``, ``fmi2GetReal`` with preallocated ctypes arrays, every output read
   every step), and the demo's cost per step against it.
4. With ``--checks``: the figures the demo's claims rest on, from complete cycles:
   speed tracking (share of time within +-2 km/h) and energy-balance residual on UDDS,
   HWFET, US06 and WLTC; UDDS and HWFET fuel economy against the 2016 Corolla LE's
   EPA unadjusted figures; CVT against the stepped automatic on UDDS; fuel at 10 ms
   against 5 ms; with ``--safety-factors``, UDDS fuel at other clamping safety factors.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import sys
import tempfile
import time
from pathlib import Path

from powertrain_demo.cycles import load_cycle
from powertrain_demo.fmus import ensure_fmus
from powertrain_demo.layout import layout_for
from powertrain_demo.master import co_simulate
from powertrain_demo.results import COROLLA_2016_LE_LABEL_MPG, epa_unadjusted_mpg
from powertrain_demo.run import RunOptions, prepare, run_cycle
from powertrain_demo.stand_in import SLAVE_TEMPLATE, build_stand_ins

#: 2016 Toyota Corolla LE: the unadjusted UDDS / HWFET mpg behind its EPA label
#: (28 city / 36 highway), by the derived 5-cycle equations; see docs/demo.md
EPA_UNADJUSTED_MPG = dict(zip(("udds", "hwfet"), epa_unadjusted_mpg(*COROLLA_2016_LE_LABEL_MPG),
                              strict=True))


def timed_run(prepared, paths) -> tuple[float, object]:
    t0 = time.perf_counter()
    outcome, summary = run_cycle(prepared, paths)
    return time.perf_counter() - t0, summary


def bench_real(cycle: str, step_s: float, fmu_dir: Path) -> float | None:
    prepared = prepare(RunOptions(cycle=cycle, cvt="belt", fidelity=0, step_s=step_s))
    try:
        paths = ensure_fmus(prepared.layout, fmu_dir)
    except Exception as exc:  # noqa: BLE001 - report and go on to the overhead floor
        print(f"real FMUs: not available ({exc})")
        return None
    wall, s = timed_run(prepared, paths)
    print(f"real FMUs, belt CVT fidelity 0, {cycle}, step {step_s:g} s: wall {wall:.1f} s, "
          f"real-time factor {s.realtime_factor:.0f}x (loop only; {s.wall_s:.1f} s), "
          f"completed={s.completed}, fuel {s.fuel_l_per_100km:.2f} L/100 km")
    if not s.completed:
        print(f"  stopped: {s.error}")
    return s.wall_s


def bench_floor(cycle: str, step_s: float, folder: Path) -> float:
    layout = layout_for("belt")
    paths = build_stand_ins(layout, folder / "stand_ins")
    print(f"stand-in slave script: {len(SLAVE_TEMPLATE.splitlines())} lines "
          f"({folder / 'stand_ins' / 'scripts'})")
    out = co_simulate(layout, paths, load_cycle(cycle), step_s=step_s)
    rtf = out.result.time_s[-1] / out.wall_s
    print(f"stand-in FMUs (same ports, no physics), {cycle}, step {step_s:g} s: "
          f"wall {out.wall_s:.1f} s, real-time factor {rtf:.0f}x")
    return out.wall_s


#: a pythonfmu slave that does nothing but what the FMI calls need (the floor)
LEAN_SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {name}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._v = [0.0] * {n_total}
        for i in range({n_in}):
            self.register_variable(Real(f"u{{i}}", causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous, start=0.0,
                                        getter=lambda: 0.0, setter=lambda x: None))
        for i in range({n_out}):
            self.register_variable(Real(f"y{{i}}", causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        getter=lambda: 0.0))

    def get_real(self, vrs):
        v = self._v
        return [v[i] for i in vrs]

    def set_real(self, vrs, values):
        v = self._v
        for i, x in zip(vrs, values):
            v[i] = x

    def do_step(self, current_time, step_size):
        self._v[{n_in}] = self._v[0]
        return True
'''


def port_counts(fmu_paths) -> list[tuple[str, int, int]]:
    """(name, inputs, outputs) of each FMU, from its modelDescription.xml."""
    from fmpy import read_model_description

    counts = []
    for path in fmu_paths:
        md = read_model_description(str(path))
        n_in = sum(v.causality == "input" for v in md.modelVariables)
        n_out = sum(v.causality == "output" for v in md.modelVariables)
        counts.append((Path(path).stem, n_in, n_out))
    return counts


def bench_pythonfmu_floor(counts, n_steps: int, step_s: float, folder: Path) -> float:
    """Seconds per communication step of the leanest master over the leanest slaves."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from pythonfmu import FmuBuilder

    from fmu_build.front import add_front

    fmus = []
    for name, n_in, n_out in counts:
        script = folder / "lean" / f"lean_{name.lower()}.py"
        script.parent.mkdir(parents=True, exist_ok=True)
        script.write_text(LEAN_SLAVE.format(name=f"Lean{name}", n_in=n_in, n_out=n_out,
                                            n_total=n_in + n_out))
        path = add_front(Path(FmuBuilder.build_FMU(script, dest=folder / "lean")))
        md = read_model_description(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        vr_in = (ctypes.c_uint * n_in)(*range(n_in))
        vr_out = (ctypes.c_uint * n_out)(*range(n_in, n_in + n_out))
        fmus.append((fmu, vr_in, (ctypes.c_double * n_in)(), n_in, vr_out,
                     (ctypes.c_double * n_out)(), n_out))
    t0 = time.perf_counter()
    t = 0.0
    for _ in range(n_steps):
        for fmu, vr_in, u, n_in, vr_out, y, n_out in fmus:
            fmu.fmi2SetReal(fmu.component, vr_in, n_in, u)
            fmu.fmi2DoStep(fmu.component, t, step_s, 1)
            fmu.fmi2GetReal(fmu.component, vr_out, n_out, y)
        t += step_s
    per_step = (time.perf_counter() - t0) / n_steps
    for fmu, *_ in fmus:
        fmu.terminate()
        fmu.freeInstance()
    return per_step


def checks(fmu_dir: Path, safety_factors: tuple[float, ...] = ()) -> None:
    """Complete cycles: the figures behind the demo's claims (printed, not asserted)."""
    def run(**kw):
        prepared = prepare(RunOptions(**kw))
        paths = ensure_fmus(prepared.layout, fmu_dir)
        return run_cycle(prepared, paths)[1]

    results = {}
    for cycle in ("udds", "hwfet", "us06", "wltc3b"):
        s = results[cycle] = run(cycle=cycle)
        print(f"{cycle:7s} belt: within +-2 km/h {100 * s.fraction_within_2kmh:.2f} % "
              f"(outside {s.time_outside_2kmh_s:.1f} s), rms {s.speed_rms_error_kmh:.2f} km/h, "
              f"fuel {s.fuel_l_per_100km:.2f} L/100 km = {s.mpg_us:.1f} mpg, energy residual "
              f"{s.energy_balance_residual:+.2e}, mean CVT efficiency "
              f"{s.cvt_mean_efficiency:.3f}, completed={s.completed}", flush=True)
        if cycle in EPA_UNADJUSTED_MPG:
            label = EPA_UNADJUSTED_MPG[cycle]
            print(f"        EPA unadjusted {label:.1f} mpg: model / EPA = {s.mpg_us / label:.3f}",
                  flush=True)
    belt = results["udds"]
    stepped = run(cycle="udds", cvt="stepped")
    print(f"udds stepped 6AT {stepped.fuel_kg:.4f} kg vs belt CVT {belt.fuel_kg:.4f} kg "
          f"(CVT saves {100 * (1 - belt.fuel_kg / stepped.fuel_kg):.1f} %), stepped within "
          f"+-2 km/h {100 * stepped.fraction_within_2kmh:.2f} %", flush=True)
    fine = run(cycle="udds", step_s=0.005)
    print(f"udds step 5 ms {fine.fuel_kg:.5f} kg vs 10 ms {belt.fuel_kg:.5f} kg: "
          f"difference {100 * (belt.fuel_kg / fine.fuel_kg - 1):+.2f} %", flush=True)
    if safety_factors:
        for sf in safety_factors:
            s = run(cycle="udds", params=(f"controller.safety_factor={sf}",))
            print(f"udds safety factor {sf}: fuel {s.fuel_kg:.4f} kg", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycle", default="wltc3b")
    parser.add_argument("--step", type=float, default=0.01)
    parser.add_argument("--checks", action="store_true", help="also run the cycle checks")
    parser.add_argument("--safety-factors", type=float, nargs="*", default=(),
                        help="with --checks: UDDS fuel at these clamping safety factors "
                             "(or run `powertrain-demo sweep`)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_demo_") as tmp:
        folder = Path(tmp)
        fmu_dir = folder / "fmus"
        print(f"load average {os.getloadavg()[0]:.2f} (quote figures only below 0.5)")
        real = bench_real(args.cycle, args.step, fmu_dir)
        floor = bench_floor(args.cycle, args.step, folder)
        if real is not None:
            print(f"ratio real / stand-ins: {real / floor:.2f} "
                  f"(the master's FMI exchange alone costs {100 * floor / real:.0f} % of the run)")
            prepared = prepare(RunOptions(cycle=args.cycle, step_s=args.step))
            counts = port_counts(ensure_fmus(prepared.layout, fmu_dir).values())
            n_steps = int(round(float(load_cycle(args.cycle).time_s[-1]) / args.step))
            lean = bench_pythonfmu_floor(counts, n_steps, args.step, folder)
            real_step = real / n_steps
            print(f"pythonfmu floor: five minimal slaves with the inputs/outputs "
                  f"{', '.join(f'{n} {i}/{o}' for n, i, o in counts)}: "
                  f"{1e6 * lean:.1f} us per step, {args.step / lean:.0f}x real time")
            print(f"demo {1e6 * real_step:.1f} us per step, {args.step / real_step:.0f}x real "
                  f"time: {real_step / lean:.2f} times the floor "
                  f"(load average {os.getloadavg()[0]:.2f})")
        if args.checks:
            checks(fmu_dir, tuple(args.safety_factors))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
