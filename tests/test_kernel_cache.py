"""The numba kernel cache shipped in the FMUs (fmu_build/kernel_cache.py, docs/fmus.md).

BeltCVT, CVTController and Driver are built once (one warm-up compiles the kernels),
then each run extracts copies into fresh folders and instantiates and steps them under
FMPy in a fresh process (:func:`run_probe`), which reports numba's own dispatcher
statistics: a kernel loaded from the cache counts a hit, a compiled one a miss. The
shipped cache must serve every kernel (no miss, no file of it rewritten) however the
FMU was extracted, and when another FMU of the build was instantiated first in the
process; a cache that does not fit (another CPU, another build id) or a read-only
folder must leave the FMU working with the same outputs.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.fmu

#: inputs of a car moving gently (inside every port's range), set before each step
INPUTS: dict[str, dict[str, float]] = {
    "BeltCVT": {"tau_in": 60.0, "w_out": 80.0, "F_p": 20e3, "F_s": 22e3, "J_in_extra": 0.17},
    "CVTController": {"throttle": 0.3, "v": 8.0, "w_primary": 150.0, "w_secondary": 70.0,
                      "w_engine": 150.0, "tau_engine": 60.0, "ratio": 2.1},
}
INPUTS["ChainCVT"] = INPUTS["BeltCVT"]

_RESULT = "probe-result: "

#: run in a fresh interpreter: argv = JSON list of [unzipdir, inputs], steps. The FMUs
#: are instantiated in that order, then stepped together; the first one's resources
#: supply the code of all of them
PROBE = r"""
import hashlib, json, os, sys, time

def cache_files(cache):
    found = {}
    for folder, _, names in os.walk(cache):
        for name in names:
            path = os.path.join(folder, name)
            with open(path, "rb") as f:
                found[os.path.relpath(path, cache)] = hashlib.sha256(f.read()).hexdigest()
    return found

fmus, steps = json.loads(sys.argv[1]), int(sys.argv[2])
if os.environ.get("PROBE_IMPORT_NUMBA_FIRST"):  # a host that loaded numba itself
    import numba
resources = os.path.realpath(os.path.join(fmus[0][0], "resources"))
cache = os.path.join(resources, "numba_cache")
before = cache_files(cache)
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

load = os.getloadavg()
start = time.perf_counter()
instances = []
for unzipdir, inputs in fmus:
    md = read_model_description(os.path.join(unzipdir, "modelDescription.xml"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    instances.append((md.modelName, fmu, [vr[n] for n in inputs], list(inputs.values()),
                      outputs, [vr[n] for n in outputs]))
for k in range(steps):
    for _, fmu, in_vrs, in_values, _, _ in instances:
        fmu.setReal(in_vrs, in_values)
        fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
    if k == 0:
        first_s = time.perf_counter() - start
values = {name: dict(zip(outputs, fmu.getReal(out_vrs)))
          for name, fmu, _, _, outputs, out_vrs in instances}
numba_loaded = "numba" in sys.modules

from numba.core.registry import CPUDispatcher

kernels, seen = {}, set()
for name, module in sorted(sys.modules.items()):
    path = getattr(module, "__file__", None)
    if not path or not os.path.realpath(path).startswith(resources + os.sep):
        continue
    for _, obj in sorted(vars(module).items()):
        if isinstance(obj, CPUDispatcher) and id(obj) not in seen:
            seen.add(id(obj))
            stats = obj.stats
            if stats.cache_hits or stats.cache_misses:
                func = obj.py_func
                kernels[f"{func.__module__}.{func.__qualname__}"] = {
                    "hits": sum(stats.cache_hits.values()),
                    "misses": sum(stats.cache_misses.values()),
                    "cache_path": os.path.realpath(stats.cache_path)}
kc = sys.modules.get("fmu_build.kernel_cache")
result = {
    "first_s": first_s, "load": load, "outputs": values, "kernels": kernels,
    "numba_loaded": numba_loaded,
    "cvt_fmu": os.path.realpath(sys.modules["cvt_fmu"].__file__),
    "roots": kc.installed_roots() if kc else {}, "resources": resources,
    "writable": os.access(cache if os.path.isdir(cache) else resources, os.W_OK),
    "files_before": before, "files_after": cache_files(cache)}
for _, fmu, *_ in instances:
    fmu.terminate()
    fmu.freeInstance()
print("probe-result: " + json.dumps(result), flush=True)
"""


def run_probe(unzipdirs: Path | list[Path], inputs: dict | list[dict], steps: int = 20,
              env: dict[str, str] | None = None, read_only: bool = False) -> dict:
    """Instantiate and step the FMU(s) extracted in ``unzipdirs`` in a fresh process:
    their outputs (by model name), the time from the first ``FMU2Slave`` to the end of
    the first step, and numba's statistics per kernel (``NUMBA_*`` variables cleared).

    ``read_only``: the process sees the (first) folder through a read-only bind mount
    (root, ``unshare -m``) or with its write permissions removed (other users).
    """
    if isinstance(unzipdirs, Path):
        unzipdirs, inputs = [unzipdirs], [inputs]
    child_env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    child_env.update(env or {})
    fmus = json.dumps([[str(d), i] for d, i in zip(unzipdirs, inputs, strict=True)])
    cmd = [sys.executable, "-c", PROBE, fmus, str(steps)]
    first = unzipdirs[0]
    if read_only and os.geteuid() == 0:
        cmd = ["unshare", "-m", "sh", "-c", 'mount --bind -o ro "$0" "$0" && exec "$@"',
               str(first), *cmd]
    elif read_only:
        subprocess.run(["chmod", "-R", "a-w", str(first)], check=True)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env,
                              cwd=first.parent, timeout=900, check=False)
    finally:
        if read_only and os.geteuid() != 0:
            subprocess.run(["chmod", "-R", "u+w", str(first)], check=True)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(_RESULT)]
    assert proc.returncode == 0 and lines, proc.stdout[-2000:] + proc.stderr[-4000:]
    return json.loads(lines[-1][len(_RESULT):])


def extract(fmu: Path, folder: Path, how: str = "fmpy") -> Path:
    """Extract ``fmu`` into the new ``folder``: with FMPy's ``extract`` (zipfile, fresh
    mtimes) or ``unzip`` (mtimes from the archive)."""
    from fmpy import extract as fmpy_extract

    folder.mkdir(parents=True)
    if how == "fmpy":
        fmpy_extract(str(fmu), unzipdir=str(folder))
    else:
        subprocess.run(["unzip", "-q", str(fmu), "-d", str(folder)], check=True)
    return folder


def read_only_mounts_work() -> bool:
    if os.geteuid() != 0:
        return True  # chmod does it
    if shutil.which("unshare") is None:
        return False
    with tempfile.TemporaryDirectory() as folder:
        probe = subprocess.run(
            ["unshare", "-m", "sh", "-c", 'mount --bind -o ro "$0" "$0" && ! touch "$0/x"',
             folder], capture_output=True, check=False)
    return probe.returncode == 0


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    from fmu_build.build import build_fmus

    return build_fmus(tmp_path_factory.mktemp("kernel_cache_fmus"),
                      ["BeltCVT", "CVTController", "Driver"])


@pytest.fixture(scope="module")
def reference(built, tmp_path_factory) -> dict[str, dict]:
    """One run of BeltCVT and of CVTController from its shipped cache (FMPy's extract)."""
    root = tmp_path_factory.mktemp("reference")
    return {name: run_probe(extract(built[name], root / name), INPUTS[name])
            for name in ("BeltCVT", "CVTController")}


def assert_served_from_shipped_cache(result: dict) -> None:
    kernels = result["kernels"]
    assert kernels, "no numba kernel ran"
    assert result["cvt_fmu"].startswith(result["resources"] + os.sep)
    assert list(result["roots"]) == [result["resources"]]
    misses = {k: v for k, v in kernels.items() if v["misses"]}
    assert not misses, f"compiled instead of loaded: {misses}"
    cache_root = os.path.join(result["resources"], "numba_cache")
    assert all(v["cache_path"].startswith(cache_root + os.sep) for v in kernels.values())
    assert result["files_before"], "no cache shipped"
    assert result["files_after"] == result["files_before"], "the cache was written to"


@pytest.mark.parametrize("name", ["BeltCVT", "CVTController"])
def test_first_instantiation_loads_every_kernel_from_the_shipped_cache(reference, name):
    result = reference[name]
    assert_served_from_shipped_cache(result)
    main = {"BeltCVT": "cvt_fmu.variator_kernels.advance_buffer",
            "CVTController": "cvt_fmu.controller.controller_step"}[name]
    assert result["kernels"][main]["hits"] == 1


@pytest.mark.parametrize("how", ["unzip", "zipfile-old-mtimes", "numba-cache-dir-set",
                                 "numba-loaded-by-the-host"])
def test_the_cache_holds_however_the_fmu_was_extracted(built, reference, tmp_path, how):
    folder = tmp_path / "x"
    env = {}
    if how == "unzip":
        if shutil.which("unzip") is None:
            pytest.skip("no unzip")
        extract(built["BeltCVT"], folder, "unzip")
    else:
        folder.mkdir()
        with zipfile.ZipFile(built["BeltCVT"]) as fmu:
            fmu.extractall(folder)
    if how == "zipfile-old-mtimes":  # mtimes of neither the build nor the extraction
        for path in folder.rglob("*"):
            os.utime(path, (1e9, 1e9))
    if how == "numba-cache-dir-set":  # numba's own first choice points elsewhere
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "user-numba-cache")
    if how == "numba-loaded-by-the-host":  # the locator is inserted at once, not by the hook
        env["PROBE_IMPORT_NUMBA_FIRST"] = "1"
    result = run_probe(folder, INPUTS["BeltCVT"], env=env)
    assert_served_from_shipped_cache(result)
    assert result["outputs"] == reference["BeltCVT"]["outputs"]


def test_fmus_in_one_process_use_the_first_ones_cache(built, reference, tmp_path):
    """Driver first (as the powertrain demo does): its resources supply the code of
    BeltCVT and CVTController, and its shipped cache their kernels."""
    names = ["Driver", "BeltCVT", "CVTController"]
    folders = [extract(built[n], tmp_path / n) for n in names]
    result = run_probe(folders, [{"v_ref": 10.0, "v": 9.0}, INPUTS["BeltCVT"],
                                 INPUTS["CVTController"]])
    assert result["resources"] == os.path.realpath(folders[0] / "resources")
    assert_served_from_shipped_cache(result)
    assert {"cvt_fmu.variator_kernels.advance_buffer",
            "cvt_fmu.controller.controller_step"} <= set(result["kernels"])
    for name in ("BeltCVT", "CVTController"):
        assert result["outputs"][name] == reference[name]["outputs"][name]


def test_an_fmu_without_kernels_does_not_load_numba(built, tmp_path):
    result = run_probe(extract(built["Driver"], tmp_path / "d"), {"v_ref": 10.0, "v": 9.0})
    assert list(result["roots"]) == [result["resources"]]  # installed, waiting for numba
    assert not result["numba_loaded"] and not result["kernels"]


@pytest.mark.skipif(not read_only_mounts_work(), reason="cannot make a read-only folder")
def test_a_read_only_extraction_loads_from_a_private_copy(built, reference, tmp_path):
    folder = extract(built["BeltCVT"], tmp_path / "ro")
    result = run_probe(folder, INPUTS["BeltCVT"], read_only=True)
    assert not result["writable"]
    kernels = result["kernels"]
    assert kernels and not any(v["misses"] for v in kernels.values()), kernels
    assert not any(v["cache_path"].startswith(result["resources"]) for v in kernels.values())
    assert result["outputs"] == reference["BeltCVT"]["outputs"]


@pytest.mark.parametrize("case", ["foreign-cpu", "foreign-build-id-read-only"])
def test_a_cache_that_does_not_fit_is_recompiled_with_the_same_outputs(built, reference,
                                                                       tmp_path, case):
    """Another CPU (numba's key holds the CPU name and features: here NUMBA_CPU_NAME),
    or an index stamped for another build (build_id.txt rewritten), on a read-only
    extraction too: numba compiles, saves where it can, and the outputs are the same."""
    folder = extract(built["BeltCVT"], tmp_path / "x")
    env, read_only = {}, False
    if case == "foreign-cpu":
        env["NUMBA_CPU_NAME"] = "generic"
    else:
        if not read_only_mounts_work():
            pytest.skip("cannot make a read-only folder")
        (folder / "resources" / "build_id.txt").write_text("0.0.0+000000000000")
        read_only = True
    result = run_probe(folder, INPUTS["BeltCVT"], env=env, read_only=read_only)
    kernels = result["kernels"]
    assert kernels["cvt_fmu.variator_kernels.advance_buffer"]["misses"] == 1, kernels
    assert result["outputs"]["BeltCVT"] == pytest.approx(
        reference["BeltCVT"]["outputs"]["BeltCVT"], rel=1e-12, abs=1e-12)
    if read_only:
        assert result["files_after"] == result["files_before"]
    else:  # the new CPU's entries are added beside the shipped ones
        assert set(result["files_after"]) > set(result["files_before"])


def test_the_cache_is_in_every_archive_but_not_in_the_build_id(built, tmp_path):
    from fmu_build import adapter, kernel_cache
    from fmu_build.build import SLAVE_DIR, build_fmu, bundle

    code = bundle()
    assert not any(f"/{kernel_cache.CACHE_DIR}/" in name for name in code.files)
    assert kernel_cache.BUILD_ID_FILE == adapter.BUILD_ID_FILE
    engine = build_fmu(SLAVE_DIR / "cvtfmu_engine.py", tmp_path, code=code)  # compiled: reused
    shipped = {}
    for path in [*built.values(), engine]:
        with zipfile.ZipFile(path) as fmu:
            assert fmu.read("resources/build_id.txt").decode() == code.build_id
            shipped[path.stem] = {n: fmu.read(n) for n in fmu.namelist()
                                  if n.startswith("resources/numba_cache/")}
    names = shipped["BeltCVT"]
    assert any(n.endswith(".nbi") for n in names) and any(n.endswith(".nbc") for n in names)
    assert any("/controller." in n for n in names)
    assert any("/variator_kernels." in n for n in names)
    assert all(files == shipped["BeltCVT"] for files in shipped.values())


def test_outside_an_fmu_numba_keeps_its_own_locators():
    code = ("import fmu_build, fmu_build.build\n"
            "from numba.core import caching\n"
            "print([c.__name__ for c in caching.CacheImpl._locator_classes])\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, cwd=Path(__file__).resolve().parents[1])
    assert "FmuCacheLocator" not in proc.stdout and "InTreeCacheLocator" in proc.stdout
