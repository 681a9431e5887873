"""The ``cvt-fmu`` command line: one sub-command per model, each in ``cvt_fmu.commands``.

Each command module defines ``register(subparsers)``, which adds its parser and sets
``func`` to a function ``run(args) -> int``. Heavy imports happen inside ``run`` so that
``cvt-fmu --help`` stays fast. Errors the project raises on purpose (bad parameters,
bad inputs) print as one line on stderr and exit with code 2; output paths are checked
before the work (``commands.safeguards``). Ctrl-C or SIGTERM exits with 130 or 143 and
leaves no temporary file.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .commands.safeguards import error_line, interrupts_raise, signal_name
from .errors import CvtFmuError

#: command modules under cvt_fmu.commands, in the order ``--help`` lists them
COMMAND_MODULES = ("oscillator", "belt_pass", "chain", "characterize", "build")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cvt-fmu",
        description="Belt and chain CVT models after Srivastava (2006), and their FMUs.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"{__package__}.commands.{name}")
        except ModuleNotFoundError as exc:  # a command a later issue adds
            if exc.name != f"{__package__}.commands.{name}":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    command = "cvt-fmu"
    try:
        with interrupts_raise():  # SIGTERM too: a command's temporary files are removed
            args = build_parser().parse_args(argv)
            command = f"cvt-fmu {args.command}"
            try:
                return int(args.func(args) or 0)
            except CvtFmuError as exc:
                print(error_line(command, exc), file=sys.stderr)
                return 2
    except KeyboardInterrupt as exc:
        number, name = signal_name(exc)
        print(f"{command}: interrupted ({name})", file=sys.stderr)
        return 128 + number


if __name__ == "__main__":
    sys.exit(main())
