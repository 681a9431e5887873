"""Run one FMU under valgrind in a plain FMPy host and report the errors in its binaries.

The host instantiates the FMU from an unpacked directory, takes 10 steps of 10 ms,
terminates, frees it and exits, as a master does. valgrind (memcheck) watches the whole
process, exit handlers included; the script counts the error blocks whose stack names
one of the FMU's binaries (the front, ``<Name>.so``, and pythonfmu's wrapper behind it,
``<Name>_pythonfmu.so``, or for an FMU built before the front the wrapper itself) and
prints them. Errors elsewhere (the interpreter under ``PYTHONMALLOC=malloc``, glibc's
loader) are counted by kind but not judged.

Usage::

    .venv/bin/python benchmarks/valgrind_fmu.py FMU_FILE [--keep LOG]

Needs valgrind (Debian: ``apt-get install valgrind``); Vehicle.fmu takes about a minute,
the variators much longer (numba's compiler runs under valgrind too).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from fmu_build.benchmark import PLAIN_HOST_SCRIPT


def error_blocks(log: str) -> list[str]:
    """valgrind's error reports, one string each."""
    return [b for b in re.split(r"\n==\d+== \n", log)
            if re.search(r"==\d+== (Invalid|Conditional|Use of uninit|Syscall|Mismatched)", b)]


def kind_of(block: str) -> str:
    m = re.search(r"==\d+== ((Invalid (read|write|free))|Conditional jump|Use of uninitialised"
                  r"|Syscall param|Mismatched)", block)
    return m.group(1) if m else "other"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu", type=Path)
    parser.add_argument("--keep", type=Path, help="also write valgrind's log here")
    args = parser.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("valgrind is not installed (apt-get install valgrind)", file=sys.stderr)
        return 2
    if not zipfile.is_zipfile(args.fmu):
        print(f"{args.fmu}: not an FMU (zip) file", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="valgrind-fmu-") as tmp:
        unzipped = Path(tmp) / "fmu"
        with zipfile.ZipFile(args.fmu) as archive:
            archive.extractall(unzipped)
        log_path = Path(tmp) / "valgrind.log"
        proc = subprocess.run(
            ["valgrind", "--error-limit=no", f"--log-file={log_path}", sys.executable, "-c",
             PLAIN_HOST_SCRIPT, str(unzipped)],
            env={**__import__("os").environ, "PYTHONMALLOC": "malloc"},
            capture_output=True, text=True, check=False)
        log = log_path.read_text()
        binaries = sorted(p.name for p in (unzipped / "binaries" / "linux64").glob("*.so"))
    if args.keep:
        args.keep.write_text(log)
    name = args.fmu.stem
    ours = re.compile(rf"{re.escape(name)}(_pythonfmu)?\.so|finalizePythonInterpreter")
    blocks = error_blocks(log)
    in_fmu = [b for b in blocks if ours.search(b)]
    kinds: dict[str, int] = {}
    for b in blocks:
        kinds[kind_of(b)] = kinds.get(kind_of(b), 0) + 1
    summary = re.search(r"ERROR SUMMARY: .*", log)
    print(f"{args.fmu.name}: host exit status {proc.returncode}, stdout {proc.stdout.strip()!r}")
    print(f"  binaries: {', '.join(binaries)}")
    print(f"  valgrind: {summary.group(0) if summary else 'no summary'}")
    print(f"  error contexts by kind (whole process): {kinds}")
    print(f"  error contexts naming the FMU's binaries: {len(in_fmu)}")
    for b in in_fmu:
        print("\n".join("    " + line for line in b.splitlines()[:14]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
