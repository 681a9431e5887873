"""``cvt-fmu build [--out DIR] [--fmu NAME ...]``: write the project's FMUs.

By default all of them (BeltCVT, ChainCVT, Engine, Vehicle, Driver, CVTController,
SteppedAT) into ``dist/fmu/``. Each FMU carries the model code it runs; see
docs/fmus.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_OUT_DIR = Path("dist") / "fmu"


def register(subparsers) -> None:
    from fmu_build import FMU_NAMES

    parser = subparsers.add_parser(
        "build",
        help="build the FMI 2.0 co-simulation FMUs (pythonfmu)",
        description="Build the FMI 2.0 co-simulation FMUs into a directory.",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT_DIR, metavar="DIR",
        help=f"output directory (default: {DEFAULT_OUT_DIR})",
    )
    parser.add_argument(
        "--fmu", action="append", choices=FMU_NAMES, metavar="NAME", dest="names",
        help=f"build only this FMU (repeatable; one of {', '.join(FMU_NAMES)})",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import time

    from fmu_build.build import build_fmus

    from .safeguards import output_folder

    output_folder(args.out, "--out")
    start = time.perf_counter()
    paths = build_fmus(args.out, args.names)
    elapsed = time.perf_counter() - start
    for name, path in paths.items():
        print(f"{name:14s} {path}  ({path.stat().st_size / 1e3:.0f} kB)")
    print(f"built {len(paths)} FMU(s) in {elapsed:.2f} s")
    return 0
