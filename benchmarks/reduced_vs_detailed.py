"""The reduced rig variators on their shipped maps against the detailed models, off the grid.

Prints, at operating points that are not grid points of the maps:

* **chain rig** (``TABLE_5_1_CHAIN``, the map ``table_5_1_chain``): the multibody chain
  laid at the ratio with ``tau_in = lambda c(i, F_s) 2 mu F_s r_p / cos(beta)``, its
  zero-shift thrust ratio (``characterize.chain_zero_shift_thrust``); the reduced model
  where the chain settled, its thrust ratio there, then 3 s at that primary force with
  the driven speed imposed (20 rad/s): the ratio it holds and the torque it delivers
  against the chain's; and the reduced ``torque_capacity`` at ``F_p = F_s`` against the
  torque the chain carries (``characterize.chain_carried_torque_Nm``), afresh. The rig has
  no hydraulics, so the reduced model's pump flows are set to zero here.
* **belt rig** (``TABLE_5_4_BELT``, the map ``table_5_4_belt``): the map's thrust ratio
  against the steady wrap's (``belt_steady.thrust_ratio_steady``) at fixed points and over
  random ones, and the reduced ``torque_capacity`` at the map's holding force at the
  steady limit against the steady wrap's largest torque.
* **belt rig, the transient pass** (``belt.operating_point``, model 2, the pass of
  docs/belt.md): why it cannot supply the map. At each ratio and input torque the pass's
  own pass-mean axial forces give its thrust ratio and, with its driven force as ``F_s``,
  the torque ratio at which the map and the steady wrap are read.
* **chain rig, polygonal action**: the multibody chain's driven torque at its
  link-passing frequency (amplitude of the spectrum's peak there, and of its second
  harmonic) against its mean; the reduced model reports the frequency only, its step
  means carry no ripple.

Usage: ``.venv/bin/python benchmarks/reduced_vs_detailed.py [--chain-only | --belt-only]``
(the chain part takes about 2 minutes on one core: each point runs the chain's searches).
docs/system-model.md ("Reduced against detailed") quotes its output.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from cvt_fmu import belt, belt_steady
from cvt_fmu import characterize as ch
from cvt_fmu.chain import (
    chain_case,
    driven_torque_spectrum,
    link_passing_frequency_Hz,
    simulate_chain,
)
from cvt_fmu.pulley import torque_capacity_Nm
from cvt_fmu.variator import (
    TABLE_5_1_CHAIN,
    TABLE_5_4_BELT,
    BeltVariator,
    ChainVariator,
    gross_slip_mu,
    radii_from_ratio,
    shipped_map,
)

CHAIN_POINTS = [(0.75, 0.3, 5.0e3), (0.95, 0.5, 6.0e3), (1.19, 0.7, 7.0e3), (1.5, 0.3, 5.2e3),
                (1.85, 0.5, 6.8e3), (0.6, 0.5, 6.0e3), (1.3, 0.9, 4.8e3), (0.85, 0.1, 7.2e3)]
# (ratio, input torque [N.m]); at (1.8, 200 N.m) the pass had not returned after 4 minutes
TRANSIENT_POINTS = [(0.9, 50.0), (0.9, 100.0), (0.9, 200.0), (1.2, 50.0), (1.2, 100.0),
                    (1.2, 200.0), (1.5, 50.0), (1.5, 100.0), (1.5, 200.0), (1.8, 50.0),
                    (1.8, 100.0)]
BELT_POINTS = [(0.55, 0.33, 17e3), (0.9, 0.62, 23e3), (1.13, 0.71, 31e3), (1.45, 0.47, 12e3),
               (1.85, 0.15, 26e3)]


def pct(a: float, b: float) -> str:
    return f"{100.0 * (a / b - 1.0):+.2f} %"


def chain_rig() -> None:
    params = replace(TABLE_5_1_CHAIN, lubrication_flow_m3_s=0.0, leakage_conductance_m3_s_Pa=0.0)
    m = shipped_map(params.map_name)
    mu, beta = 0.25, math.radians(15.0)  # the multibody chain's mu_sat and sheave angle

    def formula(ratio, force):
        return torque_capacity_Nm(force, radii_from_ratio(ratio, params)[0], mu, beta)

    print(f"chain rig, map {params.map_name} ({m.source}); reduced / chain")
    for ratio, lam, force in CHAIN_POINTS:
        t0 = time.perf_counter()
        tau = lam * m.capacity(ratio, force) * formula(ratio, force)
        detailed = ch.chain_zero_shift_thrust(params, ratio, tau, force)
        if not detailed["converged"]:
            print(f"  ({ratio}, {lam}, {force / 1e3:.1f} kN): {detailed['reason']}")
            continue
        i_run = detailed["ratio_run"]
        lam_run = tau / (m.capacity(i_run, force) * formula(i_run, force))
        reduced = ChainVariator(params, ratio_geom_start=i_run)
        kappa = reduced.thrust_ratio(i_run, lam_run, force)
        u = dict(tau_in=tau, w_out=20.0, F_p=kappa * force, F_s=force, J_in_extra=0.0)
        y = [reduced.advance(0.01 * k, 0.01, u) for k in range(300)][-1]
        carried = ch.chain_carried_torque_Nm(params, ratio, force)
        capacity = ChainVariator(params, ratio_geom_start=ratio).advance(
            0.0, 0.01, dict(tau_in=0.0, w_out=20.0, F_p=force, F_s=force, J_in_extra=0.0)
        )["torque_capacity"]
        print(f"  ({ratio}, {lam}, {force / 1e3:.1f} kN) tau_in {tau:.1f} N.m, runs at "
              f"{i_run:.4f}: kappa {kappa:.4f} / {detailed['kappa']:.4f} "
              f"{pct(kappa, detailed['kappa'])}; tau_out {y['tau_out']:.2f} / "
              f"{detailed['tau_out_Nm']:.2f} N.m {pct(y['tau_out'], detailed['tau_out_Nm'])}"
              f" (ratio held at {y['ratio_geom']:.4f}); capacity {capacity:.1f} / "
              f"{carried:.1f} N.m {pct(capacity, carried)}; slip {y['slip']:.4f} / "
              f"{detailed['slip']:.3f} [{time.perf_counter() - t0:.0f} s]", flush=True)


def chain_ripple() -> None:
    p = chain_case(1)
    dt = 5e-4
    print("chain rig, polygonal action (0.6 s runs from matching speeds, spectrum after 0.2 s)")
    for tau, w_out in ((25.0, 20.0), (50.0, 20.0), (100.0, 20.0), (50.0, 40.0)):
        r = simulate_chain(p, duration_s=0.6, tau_in_Nm=tau, w_out_rad_s=w_out,
                           record_interval_s=dt,
                           initial_driver_speed_rad_s=w_out * p.driven_radius_m / p.driver_radius_m)
        freq, amp, mean = driven_torque_spectrum(r, after_s=0.2)
        f_link = link_passing_frequency_Hz(r, last_s=0.4)

        def peak(f, amp=amp, freq=freq):
            k = int(np.argmin(np.abs(freq - f)))
            return float(amp[max(k - 2, 0):k + 3].max())

        print(f"  {tau:.0f} N.m in, driven {w_out:.0f} rad/s: mean driven torque {mean:.1f} N.m, "
              f"link passing {f_link:.1f} Hz, amplitude there {peak(f_link):.2f} N.m "
              f"({peak(f_link) / abs(mean):.3f} of the mean), at twice it {peak(2 * f_link):.2f} "
              f"N.m, peak to peak {np.ptp(r['torque_driven'][r.time_s > 0.2]):.1f} N.m", flush=True)


def belt_rig() -> None:
    params = TABLE_5_4_BELT
    m = shipped_map(params.map_name)
    reduced = BeltVariator(params)
    steady = ch.DetailedBeltSource(params)  # the source the map was made from
    print(f"belt rig, map {params.map_name} ({m.source}); map / steady wrap")
    for ratio, lam, force in BELT_POINTS:
        fresh = belt_steady.thrust_ratio_steady(ratio, lam, params)
        kappa = reduced.thrust_ratio(ratio, lam, force)
        print(f"  kappa ({ratio}, {lam}, {force / 1e3:.0f} kN): {kappa:.4f} / {fresh:.4f} "
              f"{pct(kappa, fresh)}")
    rng = np.random.default_rng(1)
    errors = []
    for _ in range(2000):
        ratio = float(np.exp(rng.uniform(math.log(params.ratio_geom_min),
                                          math.log(params.ratio_geom_max))))
        lam, force = float(rng.uniform(0.0, 1.0)), float(rng.uniform(10e3, 40e3))
        # past the steady limit the source (and the map) holds the limit value
        fresh = steady.thrust_ratio(ratio, lam, force)
        errors.append(abs(reduced.thrust_ratio(ratio, lam, force) / fresh - 1.0))
    errors = np.array(errors)
    print(f"  2000 random points (seed 1): largest {100 * errors.max():.2f} %, 95th "
          f"percentile {100 * np.percentile(errors, 95):.2f} %, above 5 %: "
          f"{100 * (errors > 0.05).mean():.2f} %")
    F_s = 18e3
    for ratio in (0.7, 1.6):
        lam_max = belt_steady.max_torque_ratio(ratio, params)
        r_p, _ = radii_from_ratio(ratio, params)
        steady = lam_max * torque_capacity_Nm(F_s, r_p, gross_slip_mu(params.friction_law),
                                              params.half_sheave_angle_rad)
        F_p = m.kappa(ratio, lam_max, F_s) * F_s
        y = BeltVariator(params, ratio_geom_start=ratio).advance(
            0.0, 0.01, dict(tau_in=0.0, w_out=100.0, F_p=F_p, F_s=F_s, J_in_extra=0.0))
        print(f"  capacity at ratio {ratio} (lambda_max {lam_max:.3f}, 18 kN): "
              f"{y['torque_capacity']:.1f} / {steady:.1f} N.m {pct(y['torque_capacity'], steady)}")


def belt_transient() -> None:
    params = TABLE_5_4_BELT
    reduced = BeltVariator(params)
    mu, beta = gross_slip_mu(params.friction_law), params.half_sheave_angle_rad
    print("belt rig, transient pass (model 2) / map / steady wrap, at the pass's own F_s")
    for ratio, tau in TRANSIENT_POINTS:
        t0 = time.perf_counter()
        op = belt.operating_point(ratio, tau, 20e3, model=2)
        F_s = op.F_s_N
        r_p, _ = radii_from_ratio(ratio, params)
        lam = tau / torque_capacity_Nm(F_s, r_p, mu, beta)
        fresh = ch.DetailedBeltSource(params).thrust_ratio(ratio, lam, F_s)
        print(f"  ratio {ratio}, {tau:.0f} N.m: F_p / F_s {op.F_p_N / 1e3:.2f} / "
              f"{F_s / 1e3:.2f} kN, lambda {lam:.3f}; kappa {op.thrust_ratio:.3f} / "
              f"{reduced.thrust_ratio(ratio, lam, F_s):.3f} / {fresh:.3f}; slip {op.slip:.3f}, "
              f"exit reached: {op.completed}; tau_out {op.transmitted_torque_Nm:.1f} / load "
              f"{op.load_torque_Nm:.1f} N.m [{time.perf_counter() - t0:.1f} s]", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--chain-only", action="store_true")
    group.add_argument("--belt-only", action="store_true")
    args = parser.parse_args()
    if not args.chain_only:
        belt_rig()
        belt_transient()
    if not args.belt_only:
        chain_ripple()
        chain_rig()


if __name__ == "__main__":
    main()
