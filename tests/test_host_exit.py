"""A process that loads the project's FMUs ends with its own exit status.

pythonfmu 0.7's wrapper freed its interpreter state twice inside ``exit()`` (a
use-after-free between a static destructor and a destructor function; the FMU's
front binary, fmu_build/data/fmi2_front.c, now clears it first). Before that fix,
a plain FMPy script over BeltCVT from a reused unpacked directory aborted in 8 of 8
runs, ChainCVT and CVTController alike, and with ``PYTHONMALLOC=debug`` (which fills
freed memory, so the corruption shows at once) 7 of 12 here. Each loop below runs
enough processes that such a rate cannot pass: at one abort in two runs, 18 clean
runs happen by chance once in 260 000.

The C host of tests/test_fmus.py covers a host that is not Python (both with its own
interpreter and with pythonfmu's). The sweep's Dask worker processes are hosts too:
before the fix, 2 of 3 four-run sweeps over the real FMUs printed glibc's
``corrupted double-linked list`` from a worker that aborted at exit.
"""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from fmu_build.benchmark import PLAIN_HOST_SCRIPT as HOST_SCRIPT

pytestmark = pytest.mark.fmu

#: the FMUs that load scipy and numba (whose exit handlers made the abort show most)
FMUS = ("BeltCVT", "ChainCVT", "CVTController")
RUNS_EACH = 6


SIMULATE_SCRIPT = r"""
import sys
import fmpy
result = fmpy.simulate_fmu(sys.argv[1], stop_time=0.2, output_interval=0.01)
print("rows", len(result), flush=True)
"""


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory) -> dict[str, Path]:
    """Each FMU built and unpacked once, then reused by every run (as the README says)."""
    import zipfile

    import fmu_build

    folder = tmp_path_factory.mktemp("host_exit")
    built = fmu_build.build_fmus(folder / "fmu", (*FMUS, "Vehicle", "Engine", "Driver"))
    dirs = {}
    for name, path in built.items():
        dirs[name] = folder / name
        with zipfile.ZipFile(path) as archive:
            archive.extractall(dirs[name])
    dirs["Vehicle.fmu"] = built["Vehicle"]
    dirs["fmu_dir"] = folder / "fmu"
    # the first run in an unpacking may compile the numba kernels: not what is tested
    for name in FMUS:
        warm = _run([HOST_SCRIPT, str(dirs[name]), "0"], {})
        assert warm.returncode == 0, warm.stderr[-2000:]
    return dirs


def _run(args: list[str], env_extra: dict[str, str]) -> subprocess.CompletedProcess:
    env = {**os.environ, **env_extra}
    return subprocess.run([sys.executable, "-c", *args], env=env, capture_output=True,
                          text=True, timeout=300, check=False)


def _many(jobs: list[list[str]], env_extra: dict[str, str]) -> list[subprocess.CompletedProcess]:
    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(lambda args: _run(args, env_extra), jobs))


@pytest.mark.parametrize("malloc", ["default", "debug"])
def test_a_python_host_exits_with_its_own_status_every_time(unzipped, malloc):
    """Exit status 3 on purpose: the host's own status comes back, not 134 (abort)."""
    env = {"PYTHONMALLOC": "debug"} if malloc == "debug" else {}
    jobs = [[HOST_SCRIPT, str(unzipped[name]), "3"] for name in FMUS for _ in range(RUNS_EACH)]
    procs = _many(jobs, env)
    codes = [p.returncode for p in procs]
    assert codes == [3] * len(jobs), [
        (name, p.returncode, p.stderr[-300:]) for (_, d, _), p in zip(jobs, procs, strict=True)
        for name in [Path(d).name] if p.returncode != 3]
    assert all(p.stdout.strip() == "freed" for p in procs)


def test_simulate_fmu_exits_cleanly_every_time(unzipped):
    jobs = [[SIMULATE_SCRIPT, str(unzipped["Vehicle.fmu"])] for _ in range(6)]
    procs = _many(jobs, {"PYTHONMALLOC": "debug"})
    assert [p.returncode for p in procs] == [0] * len(jobs), [p.stderr[-300:] for p in procs]
    assert all(p.stdout.strip() == "rows 21" for p in procs), [p.stdout for p in procs]


def test_sweep_workers_exit_cleanly(unzipped, tmp_path):
    """Three sweeps of three Dask worker processes each: nine worker exits, each of which
    aborted about one time in three before the fix."""
    for k in range(3):
        proc = subprocess.run(
            [str(Path(sys.executable).parent / "powertrain-demo"), "sweep", "--cycle", "udds",
             "--stop", "2", "--fmu-dir", str(unzipped["fmu_dir"]), "--no-build",
             "--grid", "controller.safety_factor=1.1,1.3,1.6", "--workers", "3",
             "--out", str(tmp_path / f"sweep{k}")],
            capture_output=True, text=True, timeout=600, check=False)
        assert proc.returncode == 0, proc.stderr[-2000:]
        for sign in ("corrupted", "double free", "exited with status", "Aborted"):
            assert sign not in proc.stderr, proc.stderr[-2000:]
        assert "3 runs (0 incomplete)" in proc.stdout, proc.stdout
