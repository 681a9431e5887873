"""Zip the FMUs: modelDescription.xml, pythonfmu's binary, the slave script and the code.

pythonfmu's own ``FmuBuilder`` imports the script from the source tree and copies
only the files it is given; this builder does the same few steps itself so that it
can bundle whole packages, write the build id, and leave the source tree untouched
(no ``__pycache__``): the only files it writes are the ``.fmu`` archives.

An FMU's layout::

    modelDescription.xml
    binaries/linux64/<Name>.so       the front (fmu_build/front.py) over pythonfmu's wrapper
    binaries/linux64/<Name>_pythonfmu.so, binaries/win64/<Name>.dll   (pythonfmu's C wrapper)
    resources/slavemodule.txt        name of the slave script (one per FMU, unique)
    resources/cvtfmu_<name>.py       the slave script: one ModelAdapter subclass
    resources/build_id.txt           hash of the bundled code, the same for one build
    resources/cvt_fmu/...            the model package and its data
    resources/fmu_build/...          the adapter (this package, without the scripts)
    resources/pythonfmu/...          pythonfmu's Python side
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import tostring

import pythonfmu
from pythonfmu import Fmi2Slave

import cvt_fmu
from cvt_fmu.errors import CvtFmuError, ParameterError

from . import kernel_cache
from .adapter import BUILD_ID_FILE
from .front import WRAPPER_SUFFIX, front_binary

__all__ = ["FMU_NAMES", "SLAVE_DIR", "BuildError", "Bundle", "build_fmu", "build_fmus", "bundle"]

SLAVE_DIR = Path(__file__).resolve().parent / "slaves"

#: FMU name -> slave script in ``fmu_build/slaves`` (script and class names are unique)
FMU_SCRIPTS: dict[str, str] = {
    "BeltCVT": "cvtfmu_beltcvt.py",
    "ChainCVT": "cvtfmu_chaincvt.py",
    "Engine": "cvtfmu_engine.py",
    "Vehicle": "cvtfmu_vehicle.py",
    "Driver": "cvtfmu_driver.py",
    "CVTController": "cvtfmu_cvtcontroller.py",
    "SteppedAT": "cvtfmu_steppedat.py",
}
FMU_NAMES: tuple[str, ...] = tuple(FMU_SCRIPTS)

#: FMI model options the adapter honours (pythonfmu writes them into <CoSimulation>)
MODEL_OPTIONS = {
    "canHandleVariableCommunicationStepSize": True,
    "canGetAndSetFMUstate": True,
    "canSerializeFMUstate": True,
}

_BINARY_SUFFIXES = (".so", ".dll", ".dylib")


class BuildError(CvtFmuError):
    """An FMU could not be built (its model is missing, its script is malformed)."""


@dataclass(frozen=True)
class Bundle:
    """The code every FMU of one build carries: archive name -> bytes, and its hash."""

    files: dict[str, bytes]
    build_id: str


def _package_files(package_dir: Path, arc_root: str, skip: Sequence[str] = ()) -> Iterator:
    for path in sorted(package_dir.rglob("*")):
        rel = path.relative_to(package_dir)
        if not path.is_file() or "__pycache__" in rel.parts or path.suffix == ".pyc":
            continue
        if rel.parts[0] in skip:
            continue
        yield f"{arc_root}/{rel.as_posix()}", path.read_bytes()


def bundle() -> Bundle:
    """Read the packages an FMU needs at run time and hash them into a build id."""
    files: dict[str, bytes] = {}
    cvt_dir = Path(cvt_fmu.__file__).resolve().parent
    files.update(_package_files(cvt_dir, "resources/cvt_fmu"))
    here = Path(__file__).resolve().parent
    files.update(_package_files(here, "resources/fmu_build", skip=("slaves",)))
    pfmu_dir = Path(pythonfmu.__file__).resolve().parent
    for path in sorted(pfmu_dir.glob("*.py")):  # the Python side only, as pythonfmu does
        files[f"resources/pythonfmu/{path.name}"] = path.read_bytes()
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode())
        digest.update(files[name])
    return Bundle(files, f"{cvt_fmu.__version__}+{digest.hexdigest()[:12]}")


@contextmanager
def _script_module(script: Path):
    """Import a slave script by path without writing bytecode; forget it afterwards."""
    name = script.stem
    previous = sys.modules.pop(name, None)
    dont_write = sys.dont_write_bytecode
    sys.dont_write_bytecode = True
    try:
        spec = importlib.util.spec_from_file_location(name, script)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.dont_write_bytecode = dont_write
        sys.modules.pop(name, None)
        if previous is not None:
            sys.modules[name] = previous


def _slave_class(module) -> type[Fmi2Slave]:
    classes = [
        obj for obj in vars(module).values()
        if isinstance(obj, type) and issubclass(obj, Fmi2Slave)
        and obj.__module__ == module.__name__
    ]
    if len(classes) != 1:
        raise BuildError(f"{module.__file__}: expected one Fmi2Slave subclass, found {classes}")
    return classes[0]


def _model_description(script: Path, build_id: str) -> tuple[str, bytes]:
    try:
        with _script_module(script) as module:
            slave = _slave_class(module)(instance_name="build", resources=None)
            xml = slave.to_xml(MODEL_OPTIONS)
    except ImportError as exc:  # the model module has not landed, or misses a name
        raise BuildError(f"{script.name}: cannot import its model: {exc}") from exc
    xml.set("generationTool", f"{xml.get('generationTool')} build {build_id}")
    xml.set("version", build_id)
    pretty = parseString(tostring(xml, "UTF-8")).toprettyxml(encoding="UTF-8")
    return slave.modelName, pretty


def _binaries(model_identifier: str) -> list[tuple[str, bytes]]:
    """pythonfmu's wrappers; on linux64 under the front's name for them, the front as the
    FMU's binary (:mod:`fmu_build.front`)."""
    src = Path(pythonfmu.__file__).resolve().parent / "resources" / "binaries"
    found = []
    for path in sorted(src.rglob("*")):
        if path.suffix not in _BINARY_SUFFIXES:
            continue
        platform = path.parent.relative_to(src).as_posix()
        if platform == "linux64":
            found.append((f"binaries/linux64/{model_identifier}{WRAPPER_SUFFIX}",
                          path.read_bytes()))
            found.append((f"binaries/linux64/{model_identifier}.so", front_binary()))
        else:
            found.append((f"binaries/{platform}/{model_identifier}{path.suffix}",
                          path.read_bytes()))
    if not found:
        # e.g. a process that has loaded a pythonfmu FMU imports pythonfmu from that FMU's
        # resources, which carry its Python files only: never write an FMU without binary
        raise BuildError(
            f"no pythonfmu binaries under {src}: this pythonfmu is not an installed copy "
            "(build the FMUs in a process that has not loaded any pythonfmu FMU)")
    return found


def build_fmu(script: Path, out_dir: Path, *, code: Bundle | None = None) -> Path:
    """Build one FMU from a slave script into ``out_dir``; return the ``.fmu`` path.

    Parameters
    ----------
    script
        A Python file defining exactly one :class:`pythonfmu.Fmi2Slave` subclass (in
        this project a :class:`fmu_build.adapter.ModelAdapter`); its file name is the
        module name the FMU imports, so it must be unique among the FMUs a host loads.
    out_dir
        Created if missing; ``<modelName>.fmu`` is (over)written there.
    code
        The bundled packages (from :func:`bundle`); read afresh when omitted.
    """
    script = Path(script).resolve()
    if not script.is_file():
        raise BuildError(f"no slave script {script}")
    code = code or bundle()
    model_identifier, description = _model_description(script, code.build_id)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{model_identifier}.fmu"
    partial = target.with_suffix(".fmu.part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
        fmu.writestr("modelDescription.xml", description)
        for arcname, data in _binaries(model_identifier):
            fmu.writestr(arcname, data)
        fmu.writestr(f"resources/{script.name}", script.read_bytes())
        fmu.writestr("resources/slavemodule.txt", script.stem)
        fmu.writestr(f"resources/{BUILD_ID_FILE}", code.build_id)
        for arcname, data in code.files.items():
            fmu.writestr(arcname, data)
        for arcname, data in kernel_cache.cache_files(script, code).items():  # not in build id
            fmu.writestr(arcname, data)
    partial.replace(target)
    return target


def build_fmus(out_dir: Path, names: Sequence[str] | None = None) -> dict[str, Path]:
    """Build the project's FMUs (all of :data:`FMU_NAMES` by default) into ``out_dir``.

    Returns FMU name -> path of the ``.fmu``. All FMUs of one call carry the same
    bundled code and build id (``version`` and ``generationTool`` in each
    modelDescription.xml).
    """
    names = FMU_NAMES if names is None else tuple(names)
    unknown = [n for n in names if n not in FMU_SCRIPTS]
    if unknown:
        raise ParameterError(f"unknown FMU name(s) {unknown}; valid names: {', '.join(FMU_NAMES)}")
    code = bundle()
    return {name: build_fmu(SLAVE_DIR / FMU_SCRIPTS[name], out_dir, code=code) for name in names}
