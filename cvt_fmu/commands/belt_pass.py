"""``cvt-fmu belt-pass``: one element's pass through the transient V-belt CVT (3.2, 3.3).

``--json`` prints one JSON object (``completed``, ``exit_pulley``, ``duration_s``,
``max_axial_force_N`` {"driver", "driven"}, ...); ``--plots DIR`` writes the figures
of 5.3 (Figs. 5.10-5.24) as PNG; ``--solve-inlet`` first solves the inlet forces
(``solve_inlet_forces``) instead of taking design_variables.m.
"""

from __future__ import annotations

import argparse
import json
import math


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "belt-pass",
        help="one belt element's pass through the transient metal V-belt CVT (models 1-3)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--model", type=int, choices=(1, 2, 3), default=1,
                   help="1 continuous Coulomb, 2 boundary lubrication, 3 band-pack slip")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plots", metavar="DIR", help="write the figures of 5.3 to DIR")
    p.add_argument("--solve-inlet", action="store_true",
                   help="solve the inlet forces T, Q, T', Q' before the pass")
    p.add_argument("--method", choices=("least_squares", "differential_evolution"),
                   default="least_squares", help="inlet solver (with --solve-inlet)")
    p.add_argument("--time-budget", type=float, default=100.0, metavar="S",
                   help="wall-time budget of the inlet solve [s] (default 100)")
    p.add_argument("--deformation", choices=("sferra_rate", "sferra", "off"),
                   default="sferra_rate", help="pulley deformation (eqs. 18-23)")
    p.add_argument("--unilateral", action="store_true",
                   help="bands cannot push, elements cannot pull: T, Q stop at zero "
                        "(3.3.1's assumption; default: eqs. 32-52 as printed)")
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses

    from ..belt import run_belt_pass, solve_inlet_forces
    from ..belt_params import APPENDIX_A_INPUT_DATA, DESIGN_VARIABLES_M
    from ..errors import InputError, check_range
    from .safeguards import output_folder

    check_range("--time-budget", args.time_budget, low=0.0, low_inclusive=False,
                high=math.inf, high_inclusive=False, unit="s", error=InputError)
    if args.plots:
        output_folder(args.plots, "--plots")
    params = dataclasses.replace(APPENDIX_A_INPUT_DATA, deformation=args.deformation,
                                 unilateral_forces=args.unilateral)
    inlet, solve_info = DESIGN_VARIABLES_M, None
    if args.solve_inlet:
        sol = solve_inlet_forces(model=args.model, params=params, method=args.method,
                                 time_budget_s=args.time_budget)
        inlet = sol.inlet
        solve_info = {"method": sol.method, "objective": sol.objective.total,
                      "n_passes": sol.n_passes, "wall_time_s": sol.wall_time_s}
    passed = run_belt_pass(model=args.model, params=params, inlet=inlet)
    summary = passed.summary()
    summary["deformation"] = args.deformation
    summary["unilateral_forces"] = args.unilateral
    if solve_info is not None:
        summary["inlet_solve"] = solve_info
    if args.plots:
        from ..plots.belt import write_figures

        summary["figures"] = [str(f) for f in write_figures(passed, args.plots)]
    if args.json:
        print(json.dumps(summary))
    else:
        _print_human(summary)
    return 0


def _print_human(s: dict) -> None:
    state = f"completed at the {s['exit_pulley']} exit" if s["completed"] else (
        f"not completed ({s['end_reason']})")
    print(f"belt model {s['model']}: {state} after {s['duration_s'] * 1e3:.2f} ms "
          f"(wall {s['wall_time_s']:.2f} s)")
    f = s["max_axial_force_N"]
    print(f"max axial force: driver {f['driver']:.0f} N, driven {f['driven']:.0f} N")
    forces = ", ".join(f"{k} = {v:.0f} N" for k, v in s["inlet_forces_N"].items())
    print(f"inlet forces: {forces}")
    for name in s.get("figures", []):
        print(f"wrote {name}")
