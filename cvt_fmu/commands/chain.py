"""``cvt-fmu chain``: the planar multibody chain CVT of 3.4 under 5.2's loads.

Runs one friction case (Table 5.3) with a clearance law (Table 5.2) from rest, input
torque 200 N m, load 100 N m (50 N m in case 2), and reports the transmitted torque.
``--json`` prints one object (``duration_s``, ``wall_s``, ``mean_torque_out_Nm`` over
the last 0.1 s (the last half of shorter runs), ``max_axial_force_N`` {"driver",
"driven"}, ``link_passing_frequency_Hz``, ...); ``--plots DIR`` writes Figs. 5.1 and
5.3-5.7 as PNG; ``--rrd FILE`` writes a Rerun recording with the links moving around
the pulleys beside the traces.
"""

from __future__ import annotations

import argparse
import json
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "chain",
        help="planar multibody chain CVT (section 3.4) under 5.2's loads",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--case", type=int, choices=(1, 2, 3), default=1,
                   help="friction: 1 continuous Coulomb, 2 boundary lubrication, 3 Stribeck")
    p.add_argument("--clearance", choices=("I", "II"), default="I",
                   help="link clearance law of Table 5.2")
    p.add_argument("--duration", type=float, default=1.0, metavar="SECONDS",
                   help="simulated time [s] (default 1)")
    p.add_argument("--dt", type=float, default=1e-5, metavar="S",
                   help="integration step [s] (default 1e-5)")
    p.add_argument("--record-interval", type=float, default=1e-3, metavar="S",
                   help="record interval [s] (default 1e-3)")
    p.add_argument("--groove", choices=("fixed", "clamped"), default="fixed",
                   help="sheaves at the reference groove (5.2) or clamped by --F-p/--F-s")
    p.add_argument("--F-p", dest="F_p", type=float, default=8000.0, metavar="N",
                   help="driver clamping force with --groove clamped [N]")
    p.add_argument("--F-s", dest="F_s", type=float, default=6000.0, metavar="N",
                   help="driven clamping force with --groove clamped [N]")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plots", metavar="DIR", help="write the figures of 5.2 to DIR")
    p.add_argument("--rrd", metavar="FILE", help="write a Rerun recording to FILE")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np
    from tqdm import tqdm

    from ..chain import CASE_LOAD_TORQUE_NM, chain_case, simulate_chain
    from ..errors import ParameterError
    from .safeguards import StagedOutputs, output_file, output_folder

    if not args.duration > 0:
        raise ParameterError(f"--duration = {args.duration!r} s must be > 0")
    rrd_path = output_file(args.rrd, "--rrd")
    if args.plots:
        output_folder(args.plots, "--plots")
    params = chain_case(args.case, args.clearance)
    load = CASE_LOAD_TORQUE_NM[args.case]
    with tqdm(total=round(args.duration, 6), unit="s", file=sys.stderr, leave=False,
              disable=args.no_progress, desc=f"chain case {args.case}") as bar:

        def progress(t_s: float) -> None:
            bar.update(round(t_s, 6) - bar.n)

        result = simulate_chain(
            params, duration_s=args.duration, tau_in_Nm=200.0, tau_load_Nm=load,
            time_step_s=args.dt, record_interval_s=args.record_interval,
            groove=args.groove, F_p_N=args.F_p, F_s_N=args.F_s, on_progress=progress,
        )
    t = result.time_s
    last = t > t[-1] - min(0.1, 0.5 * t[-1])
    summary = {
        "case": args.case,
        "clearance": args.clearance,
        "groove": args.groove,
        "duration_s": result.meta["duration_s"],
        "time_step_s": result.meta["time_step_s"],
        "wall_s": result.meta["wall_s"],
        "tau_in_Nm": 200.0,
        "tau_load_Nm": load,
        "mean_torque_out_Nm": float(np.nanmean(result["torque_driven"][last])),
        "mean_torque_in_chain_Nm": float(np.nanmean(result["torque_driver"][last])),
        "max_axial_force_N": {
            "driver": float(np.nanmax(result["axial_force_driver"])),
            "driven": float(np.nanmax(result["axial_force_driven"])),
        },
        "final_speed_rad_s": {
            "driver": float(result["w_driver"][-1]),
            "driven": float(result["w_driven"][-1]),
        },
        "link_passing_frequency_Hz": result.meta["link_passing_frequency_Hz"],
    }
    if args.plots:
        from ..plots.chain import write_figures

        files = write_figures({f"case {args.case}, Clearance-{args.clearance}": result},
                              args.plots)
        summary["figures"] = [str(f) for f in files]
    if rrd_path is not None:
        with StagedOutputs() as staged:  # a previous recording stays until this one is whole
            tmp = staged.stage(rrd_path)
            try:
                write_rrd(result, str(tmp), name=f"case {args.case}")
            except RuntimeError as exc:  # Rerun's failed write
                raise staged.write_error(rrd_path, exc) from None
            staged.commit()
        summary["rrd"] = args.rrd
    if args.json:
        print(json.dumps(summary))
    else:
        _print_human(summary)
    return 0


_TRACES = (
    "w_driver", "w_driven", "torque_driver", "torque_driven", "axial_force_driver",
    "axial_force_driven", "link_distance_driver", "normal_force", "friction_radial",
    "friction_tangential", "tension", "mu",
)


def write_rrd(result, path: str, *, name: str) -> None:
    """A Rerun recording: the links as 2-D points and the chain as a line strip per record,
    the traces as scalar columns, the reference circles as static strips."""
    import numpy as np
    import rerun as rr

    rec = rr.RecordingStream(f"cvt_fmu_chain_{name.replace(' ', '_')}")
    rec.save(path)
    times = [rr.TimeColumn("time", duration=result.time_s)]
    for key in _TRACES:
        values = np.nan_to_num(np.asarray(result[key], dtype=float))
        rec.send_columns(f"traces/{key}", indexes=times,
                         columns=rr.Scalars.columns(scalars=values))
    xy = np.asarray(result["link_xy"], dtype=np.float32)
    n_rec, n_links, _ = xy.shape
    rec.send_columns(
        "chain/links", indexes=times,
        columns=rr.Points2D.columns(positions=xy.reshape(-1, 2)).partition([n_links] * n_rec),
    )
    closed = np.concatenate([xy, xy[:, :1, :]], axis=1)  # the chain as one closed strip
    rec.send_columns(
        "chain/outline", indexes=times,
        columns=rr.LineStrips2D.columns(strips=list(closed)).partition([1] * n_rec),
    )
    k = result.meta["tracked_link"]
    rec.send_columns("chain/tracked_link", indexes=times,
                     columns=rr.Points2D.columns(positions=xy[:, k, :]))
    angles = np.linspace(0.0, 2.0 * np.pi, 73)
    for label in ("driver", "driven"):
        cx, cy = result.meta[f"{label}_center_m"]
        r_ref = result.meta[f"{label}_radius_m"]
        circle = np.column_stack([cx + r_ref * np.cos(angles), cy + r_ref * np.sin(angles)])
        rec.log(f"chain/{label}_pulley", rr.LineStrips2D([circle]), static=True)
    rec.flush()


def _print_human(s: dict) -> None:
    print(f"chain case {s['case']}, Clearance-{s['clearance']}: {s['duration_s']:.3f} s "
          f"simulated in {s['wall_s']:.2f} s wall (step {s['time_step_s']:.1e} s)")
    print(f"mean torque out (end of run): {s['mean_torque_out_Nm']:.1f} N m; "
          f"link passing frequency {s['link_passing_frequency_Hz']:.1f} Hz")
    f = s["max_axial_force_N"]
    print(f"max axial force: driver {f['driver']:.0f} N, driven {f['driven']:.0f} N")
