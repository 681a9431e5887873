"""Wall time of an FMU's first instantiation in a fresh unpacking, with and without the
numba kernel cache the FMU ships (fmu_build/kernel_cache.py, docs/fmus.md).

Run: ``.venv/bin/python benchmarks/bench_first_instantiation.py [NAME ...] [--repeats 2]
[--fmu-dir DIR]`` (default BeltCVT, ChainCVT, CVTController). Builds the FMUs into a
temporary folder (or takes them from ``--fmu-dir``), then for each FMU and each run:
extracts it with FMPy's ``extract`` into a fresh folder (fresh mtimes), deletes
``resources/numba_cache`` for the runs "without", and in a fresh process instantiates,
initialises and steps it once under FMPy (``tests/test_kernel_cache.py::run_probe``).
Prints the time from ``FMU2Slave`` to the end of the first step, the whole process's
wall time (interpreter and FMPy start included), numba's count of kernels loaded from
the cache and compiled, and the load average (1 and 5 min) when the FMU started: the
machine is shared, so the figures are only comparable at similar loads. Asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_kernel_cache import INPUTS, run_probe  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from fmpy import extract

    import fmu_build

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=["BeltCVT", "ChainCVT", "CVTController"])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--fmu-dir", type=Path, help="take the FMUs from here, do not build")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_first_") as folder:
        if args.fmu_dir:
            built = {name: args.fmu_dir / f"{name}.fmu" for name in args.names}
        else:
            load = os.getloadavg()
            start = time.perf_counter()
            built = fmu_build.build_fmus(Path(folder) / "fmus", args.names)
            print(f"build of {', '.join(args.names)}: {time.perf_counter() - start:.1f} s "
                  f"(load average {load[0]:.2f} {load[1]:.2f})", flush=True)
        figures: dict[tuple[str, str], list[float]] = {}
        for name in args.names:
            for mode in ("with shipped cache", "without cache"):
                for run in range(args.repeats):
                    unzipdir = Path(folder) / f"{name}-{mode[:4]}-{run}"
                    extract(str(built[name]), unzipdir=str(unzipdir))
                    if mode == "without cache":
                        shutil.rmtree(unzipdir / "resources" / "numba_cache", ignore_errors=True)
                    start = time.perf_counter()
                    result = run_probe(unzipdir, INPUTS[name], steps=1)
                    process_s = time.perf_counter() - start
                    kernels = result["kernels"].values()
                    hits = sum(k["hits"] for k in kernels)
                    misses = sum(k["misses"] for k in kernels)
                    figures.setdefault((name, mode), []).append(result["first_s"])
                    print(f"{name:13s} {mode:18s} run {run + 1}: first instantiation + 1 step "
                          f"{result['first_s']:6.2f} s (process {process_s:5.2f} s), kernels "
                          f"loaded {hits:2d} compiled {misses:2d}; load average "
                          f"{result['load'][0]:.2f} {result['load'][1]:.2f}", flush=True)
                    shutil.rmtree(unzipdir, ignore_errors=True)
        print("median first instantiation + 1 step [s]:")
        for (name, mode), values in figures.items():
            print(f"  {name:13s} {mode:18s} {statistics.median(values):6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
