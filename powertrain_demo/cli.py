"""``powertrain-demo``: co-simulate the FMUs over a drive cycle; ``powertrain-demo sweep``.

Every option is checked (cycle file and its length, ``--stop``, layout, ``--param``
syntax, vehicle preset, step, record step, output paths) before the FMUs are built or
the run starts, and the start values against the FMUs' modelDescription.xml before any
FMU is instantiated; a bad one prints one line on stderr and exits with code 2. An FMU
that refuses its start values (while initialising or at t = 0) does the same and
writes nothing. An FMU that stops the run later prints its name, the time and its log
line, writes the partial recording and JSON marked as partial, and exits with 2.

Outputs are written to temporary files and renamed into place together, all or none
(``cvt_fmu.commands.safeguards.StagedOutputs``). Ctrl-C (SIGINT) or SIGTERM at any
moment writes nothing (a previous file stays as it was) and exits with 130 or 143;
one arriving during the renames takes effect after them (both files are then new, and
the message says so). A SIGINT inherited as ignored (``nohup``, ``cmd &``) stays
ignored.

Only the standard library is imported before :func:`main` starts, and everything else
inside it: a Ctrl-C in the first fraction of a second is caught too (one line, 130).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
from pathlib import Path

PROG = "powertrain-demo"


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The options one co-simulation takes (shared by the run and the sweep)."""
    from .cycles import CYCLE_FILES
    from .run import VEHICLE_PRESETS

    parser.add_argument("--cycle", default="wltc3b", metavar="|".join(CYCLE_FILES) + "|FILE.csv",
                        help="drive cycle: a shipped one or a CSV with cycSecs, cycMps "
                             "(default wltc3b)")
    parser.add_argument("--cvt", choices=("belt", "chain", "stepped"), default="belt",
                        help="transmission: belt or chain CVT, or the 6-speed automatic")
    parser.add_argument("--fidelity", type=int, choices=(0, 1), default=0,
                        help="CVT model: 0 reduced order (drive cycles), 1 detailed")
    parser.add_argument("--vehicle", choices=VEHICLE_PRESETS, default="compact",
                        help="vehicle preset (compact: 2016 Corolla LE class; midsize)")
    parser.add_argument("--step", type=float, default=0.01, metavar="SECONDS",
                        help="communication step [s] (default 0.01)")
    parser.add_argument("--param", action="append", default=[], metavar="COMPONENT.NAME=VALUE",
                        help="FMU start value, e.g. controller.safety_factor=1.5 (repeatable)")
    parser.add_argument("--stop", type=float, default=None, metavar="SECONDS",
                        help="stop after this much of the cycle (default: all of it)")
    parser.add_argument("--fmu-dir", default=None, metavar="DIR",
                        help="where the FMUs are cached (default $CVT_FMU_DIR or "
                             "~/.cache/cvt-fmu/fmus); missing or stale ones are rebuilt")
    parser.add_argument("--no-build", action="store_true",
                        help="use the FMUs in --fmu-dir as they are (e.g. your own), never "
                             "rebuild them")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Co-simulate Driver, Engine, CVT, Vehicle and CVT controller FMUs with "
                    "FMPy over a drive cycle. 'powertrain-demo sweep --help' for sweeps.",
    )
    add_run_options(parser)
    parser.add_argument("--json", default=None, metavar="FILE", help="write the figures as JSON")
    parser.add_argument("--rrd", default=None, metavar="FILE", help="write a Rerun recording")
    parser.add_argument("--record-step", type=float, default=0.1, metavar="SECONDS",
                        help="spacing of the recorded samples in --rrd (default 0.1 s)")
    parser.add_argument("--spawn", action="store_true",
                        help="open the Rerun viewer on the recording when done")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def options_from_args(args: argparse.Namespace):
    from .run import RunOptions

    return RunOptions(cycle=args.cycle, cvt=args.cvt, fidelity=args.fidelity,
                      vehicle=args.vehicle, step_s=args.step, params=tuple(args.param),
                      stop_s=args.stop, fmu_dir=args.fmu_dir)


def main(argv: list[str] | None = None) -> int:
    try:
        return _main(sys.argv[1:] if argv is None else list(argv))
    except KeyboardInterrupt as exc:  # before the run started, or while it was prepared
        number = int(getattr(exc, "signal_number", signal.SIGINT))
        print(f"{PROG}: interrupted ({signal.Signals(number).name}) before the run; nothing "
              f"written", file=sys.stderr)
        return 128 + number


def _main(argv: list[str]) -> int:
    if argv[:1] == ["sweep"]:
        from .sweep import main as sweep_main

        return sweep_main(argv[1:])
    from cvt_fmu.commands.safeguards import error_line, interrupts_raise
    from cvt_fmu.errors import CvtFmuError

    with interrupts_raise():  # SIGTERM too, from here on: temporary files are removed
        args = build_parser().parse_args(argv)
        try:
            return run(args)
        except CvtFmuError as exc:
            print(error_line(PROG, exc), file=sys.stderr)
            return 2


def run(args: argparse.Namespace) -> int:
    from cvt_fmu.commands.safeguards import StagedOutputs, signal_name

    from .results import summary_table
    from .run import prepare, run_cycle

    json_path, rrd_path = check_outputs(args)
    prepared = prepare(options_from_args(args))
    paths = _fmus(prepared.layout, args)
    with _progress_bar(prepared, disable=args.no_progress) as progress:
        outcome, summary = run_cycle(prepared, paths, progress=progress)
    kept = [str(p) for p in (json_path, rrd_path) if p is not None]
    left = f" ({', '.join(kept)} left as they were)" if kept else ""
    if outcome.stop_reason == "interrupted":
        how = outcome.error.removeprefix("interrupted").strip(" ()") or "Ctrl-C"
        print(f"{PROG}: interrupted at t = {outcome.result.time_s[-1]:g} s ({how}); nothing "
              f"written{left}", file=sys.stderr)
        return 128 + (outcome.signal_number or 2)  # 130 for SIGINT, 143 for SIGTERM
    staged = StagedOutputs()
    try:
        with staged:
            _write_outputs(args, outcome, summary, json_path, rrd_path, staged)
    except KeyboardInterrupt as exc:
        number, name = signal_name(exc)
        if staged.committed:  # it arrived during the renames, which went on to the end
            print(f"{PROG}: interrupted ({name}) as the outputs were renamed into place; "
                  f"{', '.join(kept)} complete and new", file=sys.stderr)
        else:
            print(f"{PROG}: interrupted ({name}) while writing; nothing written{left}",
                  file=sys.stderr)
        return 128 + number
    print(summary_table(summary))
    if not outcome.completed:
        print(f"{PROG}: error: {' '.join(outcome.error.split())}", file=sys.stderr)
        return 2
    return 0


def check_outputs(args: argparse.Namespace) -> tuple[Path | None, Path | None]:
    """The --json and --rrd files, checked writable and distinct; --record-step checked."""
    from cvt_fmu.commands.safeguards import distinct_paths, output_file
    from cvt_fmu.errors import InputError

    json_path = output_file(args.json, "--json")
    rrd_path = output_file(args.rrd, "--rrd")
    cycle = Path(args.cycle) if args.cycle.lower().endswith(".csv") else None
    distinct_paths({"--cycle": cycle, "--json": json_path, "--rrd": rrd_path})
    record_s = args.record_step
    if not (math.isfinite(record_s) and record_s >= args.step and record_s > 0):
        raise InputError(
            f"--record-step = {record_s!r} s is outside the accepted range "
            f"[{args.step:g}, inf) s: finite, and no finer than the communication step "
            f"(--step {args.step:g} s; the recording keeps every n-th step)")
    return json_path, rrd_path


def _fmus(layout, args) -> dict[str, Path]:
    from cvt_fmu.errors import InputError

    from .fmus import default_fmu_dir, ensure_fmus, fmu_paths

    fmu_dir = Path(args.fmu_dir) if args.fmu_dir else default_fmu_dir()
    if args.no_build:
        paths = fmu_paths(layout, fmu_dir)
        missing = [str(p) for p in paths.values() if not p.is_file()]
        if missing:
            raise InputError(f"--no-build: no FMU at {', '.join(missing)} "
                             f"(build them with 'cvt-fmu build --out {fmu_dir}')")
        return paths
    return ensure_fmus(layout, fmu_dir, log=lambda m: print(f"{PROG}: {m}", file=sys.stderr))


def _write_outputs(args, outcome, summary, json_path, rrd_path, staged) -> None:
    """Stage the JSON and the recording, rename both into place, then say so."""
    from .results import json_bytes, summary_table

    partial = " (PARTIAL)" if not outcome.completed else ""
    wrote = []
    if json_path is not None:
        staged.write_bytes(json_path, json_bytes(summary.to_dict()))
        wrote.append(f"{PROG}: wrote {json_path}{partial}")
    if rrd_path is None and args.spawn:
        import tempfile

        rrd_path = Path(tempfile.mkdtemp(prefix="powertrain_demo_")) / "run.rrd"
    if rrd_path is not None:
        from .recording import write_recording

        title = f"{summary.cycle} {summary.cvt} fidelity {summary.fidelity}"
        info = write_recording(rrd_path, outcome.result, title=title,
                               partial=not outcome.completed,
                               status=outcome.error or "complete",
                               record_step_s=args.record_step,
                               summary_text="```\n" + summary_table(summary) + "\n```",
                               staged=staged)
        wrote.append(f"{PROG}: wrote {rrd_path} ({info.samples} samples x {info.signals} "
                     f"signals, every {info.stride}th step, {info.bytes / 1e6:.1f} MB)"
                     f"{partial}")
    staged.commit()
    for line in wrote:
        print(line, file=sys.stderr)
    if rrd_path is not None and args.spawn:
        _open_viewer(rrd_path)


def _open_viewer(path: Path) -> None:
    """Start the Rerun viewer on the file, detached (never used by the tests)."""
    import shutil
    import subprocess

    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    subprocess.Popen([viewer, str(path)], start_new_session=True)


class _progress_bar:
    """A tqdm bar over the simulated time, on stderr; a no-op when disabled.

    The bar appears at the first progress report (after the FMUs started stepping), so
    a run refused before that prints its one error line and nothing else.
    """

    def __init__(self, prepared, *, disable: bool):
        self.total = float(prepared.cycle.time_s[-1] - prepared.cycle.time_s[0])
        self.disable = disable
        self.bar = None

    def __enter__(self):
        return None if self.disable else self.update

    def update(self, t_s: float) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=round(self.total, 2), unit="s sim", file=sys.stderr,
                            bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s simulated "
                                       "[{elapsed}<{remaining}]")
        self.bar.update(round(t_s - self.bar.n, 2))

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False


if __name__ == "__main__":
    sys.exit(main())
