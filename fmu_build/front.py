"""The FMU's own Linux binary: a thin front over pythonfmu's C wrapper.

``data/fmi2_front.c`` forwards every FMI 2.0 function to pythonfmu's wrapper, which the
FMU carries beside it as ``binaries/linux64/<id>_pythonfmu.so``, and keeps three of
that wrapper's defects from the host (the file's header says how):

* the use-after-free in the wrapper's exit clean-up that aborted hosts at exit
  (``corrupted double-linked list``, exit 134);
* setter, mode and state calls that the slave refused but the wrapper answered with
  ``fmi2OK``: the front answers ``fmi2Error``; strings that are not UTF-8 and
  serialized states that are not JSON object text, which the wrapper would turn into
  ``fmi2Fatal``, are refused before they reach it;
* the second release of the slave's Python objects in ``fmi2FreeInstance`` after an
  ``fmi2Fatal``.

``cvt-fmu build`` compiles it with the machine's C compiler (``$CC``, else ``cc`` or
``gcc``): about 0.2 s. Windows binaries stay pythonfmu's own (no front; the defects
above remain there).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from functools import cache
from pathlib import Path

from cvt_fmu.errors import CvtFmuError

__all__ = ["FRONT_SOURCE", "WRAPPER_SUFFIX", "FrontBuildError", "add_front", "front_binary"]

FRONT_SOURCE = Path(__file__).resolve().parent / "data" / "fmi2_front.c"
#: pythonfmu's wrapper sits beside the front as ``<modelIdentifier><WRAPPER_SUFFIX>``
WRAPPER_SUFFIX = "_pythonfmu.so"

_FLAGS = ("-O2", "-std=c11", "-Wall", "-shared", "-fPIC", "-fvisibility=hidden",
          # never unloaded: its exit handler must stay valid until exit()
          "-Wl,-z,nodelete")


class FrontBuildError(CvtFmuError):
    """The front binary could not be compiled (no C compiler, or it failed)."""


def _compiler() -> str:
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and (found := shutil.which(name)):
            return found
    raise FrontBuildError(
        "cvt-fmu build needs a C compiler for the FMUs' Linux binary (fmu_build/data/"
        "fmi2_front.c): set CC, or install one (Debian: apt-get install gcc)")


@cache
def front_binary() -> bytes:
    """The compiled front (linux64), once per process."""
    compiler = _compiler()
    with tempfile.TemporaryDirectory(prefix="cvt-fmu-front-") as tmp:
        out = Path(tmp) / "front.so"
        proc = subprocess.run(
            [compiler, *_FLAGS, "-o", str(out), str(FRONT_SOURCE), "-ldl", "-lpthread"],
            capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.is_file():
            first = (proc.stderr.strip().splitlines() or ["no output"])[0]
            raise FrontBuildError(f"{compiler} failed on {FRONT_SOURCE.name}: {first}")
        return out.read_bytes()


def add_front(fmu: Path) -> Path:
    """Put the front over the Linux binary of an FMU that pythonfmu's own builder wrote.

    ``binaries/linux64/<id>.so`` becomes ``<id>_pythonfmu.so`` and the front takes its
    name; the archive is rewritten whole and replaces the old one only when complete.
    An FMU that already has its front is left as it is.
    """
    fmu = Path(fmu)
    with zipfile.ZipFile(fmu) as archive:
        entries = [(info, archive.read(info)) for info in archive.infolist()]
    names = {info.filename for info, _ in entries}
    partial = fmu.with_name(fmu.name + ".part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as out:
        for info, data in entries:
            name = info.filename
            wrapped = name[: -len(".so")] + WRAPPER_SUFFIX
            if (name.startswith("binaries/linux64/") and name.endswith(".so")
                    and not name.endswith(WRAPPER_SUFFIX) and wrapped not in names):
                out.writestr(wrapped, data)
                out.writestr(name, front_binary())
            else:
                out.writestr(info, data)
    partial.replace(fmu)
    return fmu
