"""``powertrain-demo sweep``: every combination of a parameter grid as its own co-simulation.

Each ``--grid NAME=v1,v2,...`` is a start value (``controller.safety_factor``,
``cvt.friction_model``, ...) or one of the run options ``cvt``, ``fidelity``, ``step``,
``vehicle``. All combinations are checked first (a bad one fails before anything runs),
the FMUs are built once, then every combination runs as an independent task on Dask: a
``LocalCluster`` of worker processes by default, or the scheduler at ``--scheduler``.
The results land in ``OUT/sweep.csv`` (one row per run: the grid values, then the JSON
figures) and ``OUT/sweep.png`` (fuel consumption against the first grid variable, one
line per value of the second).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import itertools
import sys
from pathlib import Path

from cvt_fmu.commands.safeguards import error_line
from cvt_fmu.errors import CvtFmuError, InputError

from .run import RunOptions

PROG = "powertrain-demo sweep"
#: grid names that are run options rather than FMU start values
OPTION_NAMES = {"cvt": ("cvt", str), "fidelity": ("fidelity", int), "step": ("step_s", float),
                "vehicle": ("vehicle", str)}


def parse_grid(texts: list[str]) -> dict[str, list[str]]:
    """``["a.b=1,2", "cvt=belt,chain"]`` -> ``{"a.b": ["1", "2"], "cvt": ["belt", "chain"]}``."""
    grid: dict[str, list[str]] = {}
    for text in texts:
        name, sep, values = text.partition("=")
        name = name.strip()
        items = [v.strip() for v in values.split(",")]
        if not sep or not name or not all(items):
            raise InputError(f"--grid {text!r} is not of the form NAME=v1,v2,... "
                             f"(e.g. controller.safety_factor=1.2,1.5)")
        if name not in OPTION_NAMES and "." not in name:
            raise InputError(f"--grid {name!r} is neither COMPONENT.NAME nor one of "
                             f"{', '.join(OPTION_NAMES)}")
        if name in grid:
            raise InputError(f"--grid {name!r} is given twice")
        grid[name] = items
    if not grid:
        raise InputError("sweep needs at least one --grid NAME=v1,v2,...")
    return grid


def combinations(base: RunOptions, grid: dict[str, list[str]]) -> list[tuple[dict, RunOptions]]:
    """Every combination of the grid as (grid values, run options)."""
    runs = []
    for values in itertools.product(*grid.values()):
        point = dict(zip(grid, values, strict=True))
        changes, params = {}, list(base.params)
        for name, value in point.items():
            if name in OPTION_NAMES:
                field, kind = OPTION_NAMES[name]
                try:
                    changes[field] = kind(value)
                except ValueError:
                    raise InputError(f"--grid {name}: {value!r} is not a {kind.__name__}") from None
            else:
                params.append(f"{name}={value}")
        runs.append((point, dataclasses.replace(base, params=tuple(params), **changes)))
    return runs


def run_one(options: RunOptions, fmu_dir: str) -> dict:
    """A sweep task (runs in a Dask worker): one co-simulation, its JSON figures."""
    from .fmus import fmu_paths
    from .run import prepare, run_cycle

    prepared = prepare(options)
    _, summary = run_cycle(prepared, fmu_paths(prepared.layout, Path(fmu_dir)))
    return summary.to_dict()


def build_parser() -> argparse.ArgumentParser:
    from .cli import add_run_options

    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    add_run_options(parser)
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=v1,v2,...",
                        help="values of one start value or option (repeatable)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler to use (default: a LocalCluster of processes)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the LocalCluster (default 2)")
    parser.add_argument("--out", default="sweep_out", metavar="DIR",
                        help="folder for sweep.csv and sweep.png (default sweep_out)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except CvtFmuError as exc:
        print(error_line(PROG, exc), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; sweep.csv not written", file=sys.stderr)
        return 130


def run(args: argparse.Namespace) -> int:
    from cvt_fmu.commands.safeguards import output_folder

    from .cli import options_from_args
    from .fmus import default_fmu_dir, ensure_fmus
    from .run import prepare

    out_dir = output_folder(args.out, "--out")
    grid = parse_grid(args.grid)
    runs = combinations(options_from_args(args), grid)
    prepared = [prepare(options) for _, options in runs]  # every combination checked first
    fmu_dir = Path(args.fmu_dir) if args.fmu_dir else default_fmu_dir()
    for layout in {p.options.cvt: p.layout for p in prepared}.values():
        if not args.no_build:
            ensure_fmus(layout, fmu_dir, log=lambda m: print(f"{PROG}: {m}", file=sys.stderr))
    rows = _run_on_dask(runs, str(fmu_dir), scheduler=args.scheduler, workers=args.workers)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = write_csv(out_dir / "sweep.csv", grid, rows)
    png_path = plot_sweep(out_dir / "sweep.png", grid, rows)
    failed = [r for _, r in rows if not r["completed"]]
    print(f"{PROG}: {len(rows)} runs ({len(failed)} incomplete): {csv_path}, {png_path}")
    return 2 if failed else 0


def _run_on_dask(runs, fmu_dir: str, *, scheduler: str | None, workers: int):
    """Submit every run; collect (grid values, figures) in the grid's order."""
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    try:
        with Client(scheduler or cluster) as client:
            futures = [client.submit(run_one, options, fmu_dir, pure=False)
                       for _, options in runs]
            for _ in tqdm(as_completed(futures), total=len(futures), file=sys.stderr,
                          desc="runs"):
                pass
            return [(point, future.result()) for (point, _), future in zip(runs, futures,
                                                                            strict=True)]
    finally:
        if cluster is not None:
            cluster.close()


def write_csv(path: Path, grid: dict, rows) -> Path:
    """One row per run: the grid values, then the run's figures (written atomically)."""
    from .results import replace_atomically

    figure_keys = [k for k in rows[0][1] if k != "parameters"]
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(list(grid) + figure_keys)
    for point, figures in rows:
        writer.writerow([point[k] for k in grid] + [figures[k] for k in figure_keys])
    return replace_atomically(path, buffer.getvalue().encode("utf-8"))


def plot_sweep(path: Path, grid: dict, rows) -> Path:
    """Fuel consumption against the first grid variable, a line per value of the second."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(grid)
    x_name, series_name = names[0], (names[1] if len(names) > 1 else None)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=100)
    groups = grid[series_name] if series_name else [None]
    for group in groups:
        pts = [(point[x_name], f["fuel_l_per_100km"]) for point, f in rows
               if series_name is None or point[series_name] == group]
        xs = [_as_number(x) for x, _ in pts]
        ys = [y if y is not None else float("nan") for _, y in pts]
        ax.plot(xs, ys, marker="o", label=f"{series_name} = {group}" if series_name else None)
    ax.set_xlabel(x_name)
    ax.set_ylabel("fuel consumption [L/100 km]")
    cycle = rows[0][1]["cycle"]
    ax.set_title(f"{cycle}: fuel against {x_name}")
    if series_name:
        ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _as_number(text: str):
    try:
        return float(text)
    except ValueError:
        return text
