"""Figures of the chain CVT runs, after Figs. 5.1-5.8 of Srivastava (2006).

Each function takes :class:`~cvt_fmu.results.SimulationResult` objects from
:func:`cvt_fmu.chain.simulate_chain` and writes one small PNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..chain import driven_torque_spectrum
from ..results import SimulationResult
from . import save_figure

_DPI = 80


def _masked(result: SimulationResult, name: str, pulley: int | None) -> np.ndarray:
    """The signal where the tracked link touches ``pulley`` (NaN elsewhere)."""
    x = np.asarray(result[name], dtype=float).copy()
    if pulley is not None:
        x[np.asarray(result["link_contact"]) != pulley] = np.nan
    return x


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=_DPI)


def plot_cases(
    runs: Mapping[str, SimulationResult],
    name: str,
    ylabel: str,
    path: str | Path,
    *,
    title: str,
    by_pulley: bool = False,
    scale: float = 1.0,
) -> Path:
    """One panel per run of the tracked link's ``name``; driver/driven split if asked."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(7, 2.2 * len(runs)), sharex=True,
                             squeeze=False)
    for ax, (label, r) in zip(axes[:, 0], runs.items(), strict=True):
        if by_pulley:
            ax.plot(r.time_s, scale * _masked(r, name, 0), lw=0.8, label="driver")
            ax.plot(r.time_s, scale * _masked(r, name, 1), lw=0.8, label="driven")
            ax.legend(loc="upper right", fontsize=7)
        else:
            ax.plot(r.time_s, scale * np.asarray(r[name]), lw=0.8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))


def plot_pulley_pair(
    runs: Mapping[str, SimulationResult], names: tuple[str, str], ylabel: str, path,
    *, title: str, scale: float = 1.0,
) -> Path:
    """Driver and driven traces (speeds, axial forces) of every run in one panel each."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(7, 2.2 * len(runs)), sharex=True,
                             squeeze=False)
    for ax, (label, r) in zip(axes[:, 0], runs.items(), strict=True):
        for name, lab in zip(names, ("driver", "driven"), strict=True):
            ax.plot(r.time_s, scale * np.asarray(r[name]), lw=0.8, label=lab)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.legend(loc="upper left", fontsize=7)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))


def plot_comparison(
    runs: Mapping[str, SimulationResult], panels, path, *, title: str
) -> Path:
    """One panel per (signal, label, scale) of ``panels``, one line per run."""
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.2 * len(panels)), sharex=True,
                             squeeze=False)
    for ax, (name, ylabel, scale) in zip(axes[:, 0], panels, strict=True):
        for label, r in runs.items():
            ax.plot(r.time_s, scale * np.asarray(r[name]), lw=0.8, label=label)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.legend(loc="upper left", fontsize=7)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))


def plot_snapshot(result: SimulationResult, path, *, index: int = -1) -> Path:
    """Every link's position at one record, with the two reference circles."""
    xy = np.asarray(result["link_xy"][index], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 3))
    for (cx, cy), r_ref in ((result.meta["driver_center_m"], result.meta["driver_radius_m"]),
                            (result.meta["driven_center_m"], result.meta["driven_radius_m"])):
        ax.add_patch(plt.Circle((cx, cy), r_ref, fill=False, ls="--", lw=0.7, color="grey"))
    ax.plot(np.r_[xy[:, 0], xy[0, 0]], np.r_[xy[:, 1], xy[0, 1]], "-o", ms=3, lw=0.8)
    k = result.meta["tracked_link"]
    ax.plot(xy[k, 0], xy[k, 1], "o", color="C3", ms=6, label="tracked link")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax.set_title(f"links at t = {result.time_s[index]:.3f} s", fontsize=9)
    return _save(fig, Path(path))


def plot_torque_spectrum(result: SimulationResult, path, *, after_s: float,
                         link_passing_Hz: float) -> Path:
    """Amplitude spectrum of the driven pulley's chain torque after ``after_s``."""
    freq, amp, _ = driven_torque_spectrum(result, after_s=after_s)
    fig, ax = plt.subplots(figsize=(7, 2.6))
    ax.plot(freq, amp, lw=0.8)
    for k in (1, 2, 3):
        ax.axvline(k * link_passing_Hz, color="C3", ls="--", lw=0.7,
                   label="link passing x1, x2, x3" if k == 1 else None)
    ax.set_xlim(0, min(freq[-1], 8 * link_passing_Hz))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (N m)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax.set_title("driven-pulley chain torque: polygonal action", fontsize=9)
    return _save(fig, Path(path))


def write_figures(runs: Mapping[str, SimulationResult], out_dir: str | Path,
                  *, high_clearance: SimulationResult | None = None,
                  case_2_full_load: SimulationResult | None = None) -> list[Path]:
    """Figs. 5.1 and 5.3-5.7 for ``runs`` (label -> result); 5.8 and 5.2 if given."""
    out = Path(out_dir)
    files = [
        plot_cases(runs, "link_distance_driver", "distance (mm)", out / "fig_5_1_link_distance.png",
                   title="Fig. 5.1: tracked link's distance from the driver centre", scale=1e3),
        plot_cases(runs, "normal_force", "N (N)", out / "fig_5_3_normal_force.png",
                   title="Fig. 5.3: normal force per sheave face", by_pulley=True),
        plot_cases(runs, "friction_radial", "F_r (N)", out / "fig_5_4_friction_radial.png",
                   title="Fig. 5.4: radial friction per face", by_pulley=True),
        plot_cases(runs, "friction_tangential", "F_t (N)",
                   out / "fig_5_4_friction_tangential.png",
                   title="Fig. 5.4: tangential friction per face", by_pulley=True),
        plot_cases(runs, "tension", "tension (N)", out / "fig_5_5_tension.png",
                   title="Fig. 5.5: tracked link's tension"),
        plot_pulley_pair(runs, ("w_driver", "w_driven"), "speed (rpm)",
                         out / "fig_5_6_pulley_speed.png", title="Fig. 5.6: pulley speeds",
                         scale=30.0 / np.pi),
        plot_pulley_pair(runs, ("axial_force_driver", "axial_force_driven"), "axial (kN)",
                         out / "fig_5_7_axial_force.png", title="Fig. 5.7: pulley axial force",
                         scale=1e-3),
        plot_snapshot(next(iter(runs.values())), out / "chain_snapshot.png"),
    ]
    if high_clearance is not None:
        pair = {"Clearance-I": next(iter(runs.values())), "high clearance": high_clearance}
        files.append(plot_comparison(
            pair,
            (("tension", "tension (N)", 1.0), ("w_driven", "driven (rpm)", 30.0 / np.pi),
             ("axial_force_driver", "driver axial (kN)", 1e-3)),
            out / "fig_5_8_high_clearance.png",
            title="Fig. 5.8: case 1 under high clearance (eps_min 2.5 mm, low slopes)",
        ))
    if case_2_full_load is not None:
        files.append(plot_comparison(
            {"case 2, load 100 N m": case_2_full_load},
            (("tension", "tension (N)", 1.0), ("w_driver", "driver (rpm)", 30.0 / np.pi),
             ("w_driven", "driven (rpm)", 30.0 / np.pi)),
            out / "fig_5_2_case_2_full_load.png",
            title="Fig. 5.2: case 2 (boundary lubrication) under the 100 N m load",
        ))
    return files
