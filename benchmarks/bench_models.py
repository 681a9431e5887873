"""Per-step cost of each system model in process, without any FMI layer.

Run: ``.venv/bin/python benchmarks/bench_models.py [--cycle wltc_3b] [--duration 1800]
[--repeats 5]``. Prints; asserts nothing.

The five models of the demo's CVT car (Driver, Engine, BeltVariator, Vehicle,
CVTController, with the presets the FMUs use) are first run closed-loop in process over
the drive cycle at the demo's 10 ms communication step, in the demo's Gauss-Seidel order
and wiring (``powertrain_demo/data/layouts/cvt_powertrain.ssd``), recording every
model's inputs at every step. Then each model alone replays its own recorded inputs
from its reset state (the models are deterministic, so each replay takes the closed
loop's path) and the wall time per ``advance`` call is printed: the median over
``--repeats`` replays, and the best. The sum is what the physics costs per
co-simulation step before any FMI overhead (pythonfmu's ``setReal``/``doStep``/
``getReal``, measured by ``python -m fmu_build.benchmark``).

The machine may be shared: the figures are as measured and noisy; the load average is
printed with them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from cvt_fmu.controller import COMPACT_CAR_CONTROLLER, CVTController
from cvt_fmu.driver import COMPACT_CAR_DRIVER, Driver
from cvt_fmu.engine import ENGINE_1P8L_SI, Engine
from cvt_fmu.variator import COMPACT_CAR_PUSH_BELT, BeltVariator
from cvt_fmu.vehicle import COROLLA_2016_LE_CVT, Vehicle
from powertrain_demo.cycles import load_cycle

DT_S = 0.01

#: (model, input) <- (model, output): the demo layout's connections ("cycle" = v_ref)
WIRING = {
    "driver": {"v_ref": ("cycle", "v_ref"), "v": ("vehicle", "v")},
    "engine": {"throttle": ("driver", "throttle"), "w_out": ("cvt", "w_in")},
    "cvt": {"tau_in": ("engine", "tau_out"), "w_out": ("vehicle", "w_in"),
            "F_p": ("controller", "F_p"), "F_s": ("controller", "F_s"),
            "J_in_extra": ("engine", "J_coupled")},
    "vehicle": {"tau_in": ("cvt", "tau_out"), "brake": ("driver", "brake"),
                "grade": ("cycle", "grade")},
    "controller": {"throttle": ("driver", "throttle"), "v": ("vehicle", "v"),
                   "w_primary": ("cvt", "w_in"), "w_secondary": ("vehicle", "w_in"),
                   "w_engine": ("engine", "w_engine"), "tau_engine": ("engine", "tau_engine"),
                   "ratio": ("cvt", "ratio_geom")},
}


def build_models() -> dict:
    """The five models in the demo's order, with the presets of their FMUs."""
    return {
        "driver": Driver(COMPACT_CAR_DRIVER),
        "engine": Engine(ENGINE_1P8L_SI),
        "cvt": BeltVariator(COMPACT_CAR_PUSH_BELT),
        "vehicle": Vehicle(COROLLA_2016_LE_CVT),
        "controller": CVTController(COMPACT_CAR_CONTROLLER),
    }


def cycle_inputs(name: str, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Speed and grade every DT_S (linear between the cycle's points; repeated if short)."""
    cycle = load_cycle(name)
    t = np.arange(0.0, duration_s, DT_S) % cycle.time_s[-1]
    return np.interp(t, cycle.time_s, cycle.speed_m_s), np.interp(t, cycle.time_s, cycle.grade)


def closed_loop(models: dict, v_ref: np.ndarray, grade: np.ndarray) -> dict[str, list]:
    """Run the models coupled (Gauss-Seidel, the demo's order); each one's inputs per step.

    Returns ``{model: [inputs at step 0, ...]}``, with ``"outputs"`` holding every
    model's outputs after each step (for comparisons).
    """
    values = {name: dict(m.outputs()) for name, m in models.items()}
    values["cycle"] = {}
    record: dict[str, list] = {name: [] for name in models}
    record["outputs"] = []
    for k in range(v_ref.size):
        values["cycle"] = {"v_ref": float(v_ref[k]), "grade": float(grade[k])}
        for name, model in models.items():
            u = {port: float(values[src][out]) for port, (src, out) in WIRING[name].items()}
            record[name].append(u)
            values[name] = dict(model.advance(k * DT_S, DT_S, u))
        record["outputs"].append({name: values[name] for name in models})
    return record


def replay_us(model, inputs: list[dict]) -> tuple[float, float]:
    """Mean CPU and wall time [us] of one ``advance`` over the recorded inputs, from reset.

    CPU time (``time.process_time``) is the steadier figure on a shared machine: it
    leaves out the time the process waits for a core.
    """
    model.reset()
    advance = model.advance
    c0, t0 = time.process_time(), time.perf_counter()
    for k, u in enumerate(inputs):
        advance(k * DT_S, DT_S, u)
    n = len(inputs)
    return (time.process_time() - c0) / n * 1e6, (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycle", default="wltc3b", help="udds|hwfet|us06|wltc3b or FILE.csv")
    parser.add_argument("--duration", type=float, default=1800.0, help="run length [s]")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    v_ref, grade = cycle_inputs(args.cycle, args.duration)
    models = build_models()
    t0 = time.perf_counter()
    record = closed_loop(models, v_ref, grade)
    loop_s = time.perf_counter() - t0
    print(f"machine: load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"closed loop in process, {args.cycle}, {args.duration:.0f} s at {DT_S * 1e3:g} ms "
          f"({v_ref.size} steps): {loop_s:.2f} s wall incl. recording, "
          f"{args.duration / loop_s:.0f}x real time")
    total_cpu = total_wall = 0.0
    print(f"per advance call, median of {args.repeats} replays (best in brackets):")
    for name, model in models.items():
        cpu, wall = zip(*(replay_us(model, record[name]) for _ in range(args.repeats)),
                        strict=True)
        total_cpu += statistics.median(cpu)
        total_wall += statistics.median(wall)
        print(f"{name:>10}: CPU {statistics.median(cpu):7.2f} us ({min(cpu):.2f}), wall "
              f"{statistics.median(wall):7.2f} us ({min(wall):.2f}) - {type(model).__name__}")
    print(f"{'sum':>10}: CPU {total_cpu:7.2f} us, wall {total_wall:7.2f} us per step = "
          f"{1e6 * DT_S / total_cpu:.0f}x real time in CPU time for the physics alone")


if __name__ == "__main__":
    main()
