"""``cvt-fmu oscillator``: equilibrium, eigenvalues and Lyapunov spectrum of section 4.5."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "oscillator",
        help="2-DOF stick-slip oscillator (section 4.5): stability and Lyapunov spectrum",
        description="Equilibrium, linearised eigenvalues, mode classification and the "
        "Lyapunov spectrum of the smoothed 2-DOF stick-slip oscillator (eq. 11).",
    )
    parser.add_argument("--case", type=int, choices=(1, 2), default=1,
                        help="1: constant mu = mu0; 2: Stribeck-like law (default 1)")
    parser.add_argument("--v", type=float, default=None, help="belt speed [m/s] (3.5)")
    parser.add_argument("--mu0", type=float, default=None, help="friction level mu0 (0.25)")
    parser.add_argument("--c", type=float, default=None, help="damping c1 = c2 [N.s/m] (1)")
    parser.add_argument("--ic", type=float, nargs=4, metavar=("X1", "V1", "X2", "V2"),
                        default=[0.0, 3.0, 0.0, 6.0],
                        help="initial state [m, m/s, m, m/s] (default 0 3 0 6)")
    parser.add_argument("--t-end", type=float, default=100.0,
                        help="length of the Lyapunov run [s] (100)")
    parser.add_argument("--dt", type=float, default=0.005,
                        help="largest integration step [s] (0.005)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plots", metavar="DIR", default=None,
                        help="write the figures (PNG) to DIR")
    parser.set_defaults(func=run)


def _parameters(args: argparse.Namespace):
    from .. import oscillator as osc

    p = osc.CASE_1 if args.case == 1 else osc.CASE_2
    if args.v is not None:
        p = osc.with_parameter(p, "v", args.v)
    if args.mu0 is not None:
        p = osc.with_parameter(p, "mu0", args.mu0)
    if args.c is not None:
        p = osc.with_parameter(p, "c", args.c)
    return p


def run(args: argparse.Namespace) -> int:
    import json

    from tqdm import tqdm

    from .. import oscillator as osc
    from .safeguards import output_folder

    if args.plots:
        output_folder(args.plots, "--plots")
    p = _parameters(args)
    eigs = osc.eigenvalues(p)
    modes = osc.classify_modes(eigs)
    with tqdm(total=args.t_end, unit="s", desc="Lyapunov", disable=None, leave=False) as bar:
        def progress(t_s: float) -> None:
            bar.update(t_s - bar.n)

        lyap = osc.lyapunov_spectrum(p, args.ic, t_end_s=args.t_end, dt_s=args.dt,
                                     record_every_s=min(0.1, args.t_end), progress=progress)
    figures = []
    if args.plots:
        from ..plots.oscillator import write_figures

        figures = [str(f) for f in write_figures(args.plots, p, lyap, name=f"case{args.case}")]
    summary = {
        "case": args.case,
        "belt_speed_m_s": p.belt_speed_m_s,
        "mu0": p.friction.mu0,
        "c_ns_m": p.c1_Ns_m,
        "ic": list(args.ic),
        "equilibrium": osc.equilibrium(p).tolist(),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eigs],
        "n_underdamped": modes.n_underdamped,
        "n_overdamped": modes.n_overdamped,
        "stable": modes.stable,
        "lyapunov_exponents": lyap.exponents_per_s.tolist(),
        "t_end": float(lyap.time_s[-1]),
        "completed": lyap.completed,
        "wall_s": lyap.wall_s,
        "figures": figures,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary)
    return 0


def _print_summary(s: dict) -> None:
    eq = ", ".join(f"{x:.4f}" for x in s["equilibrium"])
    print(f"case {s['case']}: v = {s['belt_speed_m_s']:g} m/s, mu0 = {s['mu0']:g}, "
          f"c = {s['c_ns_m']:g} N.s/m")
    print(f"equilibrium (x1, x2) = ({eq}) m; "
          f"{'stable' if s['stable'] else 'UNSTABLE'}, {s['n_underdamped']} underdamped and "
          f"{s['n_overdamped']} overdamped modes")
    print("eigenvalues [1/s]: " + ", ".join(f"{re:.4f}{im:+.4f}j" for re, im in s["eigenvalues"]))
    ic = " ".join(f"{x:g}" for x in s["ic"])
    print(f"Lyapunov exponents from [{ic}] over {s['t_end']:g} s [1/s]: "
          + " ".join(f"{x:.5f}" for x in s["lyapunov_exponents"])
          + f" ({s['wall_s']:.2f} s wall)")
    for f in s["figures"]:
        print(f"wrote {f}")
