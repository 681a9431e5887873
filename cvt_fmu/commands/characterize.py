"""``cvt-fmu characterize belt|chain``: the maps the reduced variator reads.

Runs the detailed model (``--source detailed``: the belt's steady wrap equilibrium,
``cvt_fmu.belt_steady``; the multibody chain, the torque it carries for the capacity,
Ide's zero-shift search for the thrust ratio and the torque it loses) over a grid of
ratio x torque ratio x clamping force, fills what it cannot answer (from the literature
relations, or for the chain rig's map from the chain's own neighbouring answers), and writes
the map as .npz (default: the preset's shipped map, ``cvt_fmu/data/maps/<map_name>.npz``;
the compact-car unit of KIND unless ``--preset`` names another). Source and grid default
to the shipped map's settings (``characterize.SHIPPED_MAPS``), so the bare command
regenerates it. ``--json`` prints a
summary: grid size, how many entries came from the detailed model, the declined points
and why (and for the belt the points past the steady torque limit, which hold the limit
value) and the wall time. docs/system-model.md says which command made each shipped map.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "characterize",
        help="maps (thrust ratio, capacity) for the reduced variators",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("kind", choices=("belt", "chain"), help="which variator")
    p.add_argument("--out", metavar="FILE", help="output .npz (default: the shipped map)")
    p.add_argument("--source", choices=("detailed", "literature"), default=None,
                   help="detailed model or the literature relations only (default: the "
                        "source of the preset's shipped map, so the bare command "
                        "regenerates it: literature for the compact-car units, detailed "
                        "for the dissertation's rigs)")
    p.add_argument("--preset", metavar="NAME",
                   help="variator preset (default: the compact-car unit of KIND)")
    p.add_argument("--ratios", type=int, default=None,
                   help="grid points in ratio (default: the shipped map's, 7 or 13)")
    p.add_argument("--lambdas", type=int, default=None,
                   help="grid points in torque ratio (default: the shipped map's, 6 or 50)")
    p.add_argument("--forces", type=int, default=None,
                   help="grid points in clamping force (default: the shipped map's, 4)")
    p.add_argument("--force-max", type=float, default=None, metavar="N",
                   help="largest secondary clamping force [N] (default: the shipped map's, "
                        "40000, or 7500 for the chain rig)")
    p.add_argument("--force-min", type=float, default=None, metavar="N",
                   help="smallest secondary clamping force [N] (default: the shipped map's, "
                        "force-max / forces, or 4500 for the chain rig)")
    p.add_argument("--workers", type=int, default=1,
                   help="processes to spread the grid over (default 1)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from .. import characterize as ch
    from ..errors import ParameterError
    from ..variator import preset
    from .safeguards import output_file

    output_file(args.out, "--out")
    params = preset(args.preset) if args.preset else ch.SHIPPED_MAPS[args.kind].preset
    if params.kind != args.kind:
        raise ParameterError(f"--preset {args.preset} is a {params.kind}, not a {args.kind}")
    shipped = ch.SHIPPED_MAPS[params.map_name]
    for name, default in (("ratios", shipped.n_ratio), ("lambdas", shipped.n_lambda),
                          ("forces", shipped.n_force)):
        if getattr(args, name) is None:
            setattr(args, name, default)
    force_max = shipped.force_max_N if args.force_max is None else args.force_max
    force_min = shipped.force_min_N if args.force_min is None else args.force_min
    for name in ("ratios", "lambdas", "forces"):
        if not 2 <= getattr(args, name) <= 50:
            raise ParameterError(f"--{name} = {getattr(args, name)} is outside [2, 50]")
    grid = ch.default_grid(params, n_ratio=args.ratios, n_lambda=args.lambdas,
                           n_force=args.forces, force_max_N=force_max, force_min_N=force_min)
    source_choice = args.source or shipped.source
    source_name = args.kind if source_choice == "detailed" else "literature"
    source = ch.SOURCES[source_name](params)
    with tqdm(total=1, file=sys.stderr, leave=False, disable=args.no_progress,
              desc=f"characterize {args.kind} ({source.name})") as bar:

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        result = ch.characterize(params, source, grid, progress=progress,
                                 workers=args.workers, fill=shipped.fill)
    out = Path(args.out) if args.out else ch.shipped_map_path(params.map_name)
    out.parent.mkdir(parents=True, exist_ok=True)
    result.map.to_npz(out)
    summary = {
        "kind": args.kind,
        "map_name": params.map_name,
        "out": str(out),
        "source": result.map.source,
        "grid": [len(grid.ratio_geom), len(grid.torque_ratio), len(grid.clamping_force_N)],
        "thrust_entries_from_source": int(result.thrust_from_source.sum()),
        "thrust_entries": int(result.thrust_from_source.size),
        "capacity_entries_from_source": int(result.capacity_from_source.sum()),
        "capacity_entries": int(result.capacity_from_source.size),
        "loss_entries_from_source": int(result.loss_from_source.sum()),
        "declined": len(result.declined),
        "declined_examples": [list(map(str, d)) for d in result.declined[:3]],
        "declined_reasons": _reason_counts(result.declined),
        # points past the steady limit that hold the limit value (the belt's source)
        "saturated": len(getattr(source, "saturated", [])),
        "wall_s": round(result.wall_s, 2),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0


def _reason_counts(declined) -> dict[str, int]:
    """How many points were declined for each reason (its first clause, numbers dropped)."""
    import re

    counts: dict[str, int] = {}
    for d in declined:
        for clause in str(d[3]).split("; "):
            key = re.sub(r"[-+]?\d[\d.]*", "#", clause.split(" (")[0]).strip()
            counts[key] = counts.get(key, 0) + 1
    return counts
