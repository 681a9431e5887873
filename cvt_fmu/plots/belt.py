"""Figures of the transient V-belt CVT after Figs. 5.10-5.24 of the dissertation.

:func:`write_figures` draws one pass (any model); :func:`write_comparison_figures`
draws the dissertation's layout: models 1 and 2 side by side (Figs. 5.10-5.16) and
model 3 alone (Figs. 5.17-5.24). Each returns the PNG paths it wrote.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from . import save_figure

__all__ = ["write_figures", "write_comparison_figures", "write_overlay_figure",
           "write_driven_balance_figure", "write_doc_figures"]

_DRIVER, _DRIVEN = ("driver", ""), ("driven", "2")


def _save(fig, out_dir: Path, name: str) -> Path:
    return save_figure(fig, out_dir / f"{name}.png", dpi=80)


def _time_panels(passes: dict, title: str, keys: list[tuple[str, str]], ylabel: str,
                 scale: float = 1.0):
    """One panel per pulley; ``keys`` are (signal pattern with {s}, legend label)."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, (side, suffix) in zip(axes, (_DRIVER, _DRIVEN), strict=True):
        for label, passed in passes.items():
            res = passed.result
            for pattern, legend in keys:
                name = pattern.format(s=suffix)
                ax.plot(res.time_s * 1e3, res[name] * scale, label=f"{label} {legend}".strip())
        ax.set_title(f"{title}: {side}")
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def _velocity_diagram(passes: dict, title: str):
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, (side, suffix) in zip(axes, (_DRIVER, _DRIVEN), strict=True):
        for label, passed in passes.items():
            res = passed.result
            ax.plot(res[f"v_rel{suffix}_tangential_m_s"], res[f"v_rel{suffix}_radial_m_s"],
                    label=label)
            ax.plot(res[f"v_rel{suffix}_tangential_m_s"][0], res[f"v_rel{suffix}_radial_m_s"][0],
                    "ko", ms=3)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.axvline(0.0, color="k", lw=0.5)
        ax.set_title(f"{title}: {side} (dot: inlet)")
        ax.set_xlabel("tangential relative velocity R omega_s [m/s]")
        ax.set_ylabel("radial relative velocity R_dot [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def _case_figures(passes: dict, out: Path, prefix: str, numbers: dict) -> list[Path]:
    specs = {
        "pitch_radius": ("Belt pitch radius", [("R{s}_m", "R")], "R [mm]", 1e3),
        "half_sheave": ("Half-sheave angle", [("beta{s}_rad", "beta")], "beta [deg]",
                        57.29577951308232),
        "compression": ("Element compressive force", [("Q{s}_N", "Q")], "Q [N]", 1.0),
        "speeds": ("Angular speeds", [("omega{s}_rad_s", "pulley"),
                                      ("theta{s}_dot_rad_s", "element")], "[rad/s]", 1.0),
        "acceleration": ("Element acceleration", [("accel{s}_m_s2", "total"),
                                                  ("accel{s}_centripetal_m_s2", "centripetal")],
                         "[m/s^2]", 1.0),
        "axial_force": ("Pulley axial force", [("axial_force{s}_N", "F_z")], "F_z [N]", 1.0),
    }
    paths = []
    for key, fig_no in numbers.items():
        if key == "velocity_diagram":
            fig = _velocity_diagram(passes, f"Fig. {fig_no} relative velocity")
        else:
            title, keys, ylabel, scale = specs[key]
            fig = _time_panels(passes, f"Fig. {fig_no} {title}", keys, ylabel, scale)
        paths.append(_save(fig, out, f"{prefix}fig_{fig_no.replace('.', '_')}_{key}"))
    return paths


_MODELS_1_2 = {"pitch_radius": "5.10", "velocity_diagram": "5.11", "half_sheave": "5.12",
               "compression": "5.13", "speeds": "5.14", "acceleration": "5.15",
               "axial_force": "5.16"}


def _band_figures(passed, out: Path, prefix: str) -> list[Path]:
    one = {"model 3": passed}
    paths = [
        _save(_time_panels(one, "Fig. 5.17 Element and band radii",
                           [("R{s}_m", "element"), ("R_band{s}_m", "band")], "[mm]", 1e3),
              out, f"{prefix}fig_5_17_band_radius"),
        _save(_velocity_diagram(one, "Fig. 5.18 relative velocity"), out,
              f"{prefix}fig_5_18_velocity_diagram"),
        _save(_time_panels(one, "Fig. 5.19 Band-element relative velocity",
                           [("v_band_element{s}_m_s", "v_be")], "[m/s]"), out,
              f"{prefix}fig_5_19_band_element_velocity"),
        _save(_time_panels(one, "Fig. 5.20 Band tension", [("T{s}_N", "T")], "T [N]"), out,
              f"{prefix}fig_5_20_band_tension"),
        _save(_time_panels(one, "Fig. 5.21 Element compression", [("Q{s}_N", "Q")], "Q [N]"),
              out, f"{prefix}fig_5_21_compression"),
        _save(_time_panels(one, "Fig. 5.22 Element and pulley speeds",
                           [("omega{s}_rad_s", "pulley"), ("theta{s}_dot_rad_s", "element")],
                           "[rad/s]"), out, f"{prefix}fig_5_22_speeds"),
        _save(_time_panels(one, "Fig. 5.23 Element and band speeds",
                           [("theta{s}_dot_rad_s", "element"), ("gamma{s}_dot_rad_s", "band")],
                           "[rad/s]"), out, f"{prefix}fig_5_23_band_speeds"),
        _save(_time_panels(one, "Fig. 5.24 Pulley axial force",
                           [("axial_force{s}_N", "F_z")], "F_z [N]"), out,
              f"{prefix}fig_5_24_axial_force"),
    ]
    return paths


def write_figures(passed, out_dir: str | Path, *, prefix: str = "") -> list[Path]:
    """Figures of one pass in ``out_dir``: Figs. 5.10-5.16's quantities, and 5.17-5.24's
    for model 3. Returns the paths written."""
    out = Path(out_dir)
    model = passed.meta.get("model")
    paths = _case_figures({f"model {model}": passed}, out, prefix, _MODELS_1_2)
    if model == 3:
        paths += _band_figures(passed, out, prefix)
    return paths


def write_comparison_figures(passes: dict, out_dir: str | Path) -> list[Path]:
    """The dissertation's layout: ``passes[1]`` against ``passes[2]`` in Figs. 5.10-5.16,
    ``passes[3]`` alone in Figs. 5.17-5.24 (each optional)."""
    out = Path(out_dir)
    paths = []
    pair = {f"model {m}": passes[m] for m in (1, 2) if m in passes}
    if pair:
        paths += _case_figures(pair, out, "", _MODELS_1_2)
    if 3 in passes:
        paths += _band_figures(passes[3], out, "")
    return paths


def write_overlay_figure(passes: dict, out_dir: str | Path, name: str, title: str,
                         keys: list[tuple[str, str]], ylabel: str, scale: float = 1.0) -> Path:
    """Any signals of several labelled passes, driver and driven panels.

    ``keys`` are ``(signal pattern with {s}, legend label)``, e.g.
    ``[("axial_force{s}_N", "F_z")]``; ``{s}`` is "" on the driver, "2" on the driven.
    """
    return _save(_time_panels(passes, title, keys, ylabel, scale), Path(out_dir), name)


def write_driven_balance_figure(passes: dict, out_dir: str | Path, *, sigma_kg_m: float,
                                load_torque_Nm: float,
                                name: str = "driven_normal_balance") -> Path:
    """The driven pulley's radial balance and torque for labelled passes (docs/belt.md).

    Left: ``T' - Q'`` against ``sigma v'^2`` (the sheaves push only where the first
    exceeds the second, eqs. 35b + 36b); right: the belt's torque on the driven pulley
    (eq. 38) against the load.
    """
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.4))
    for label, passed in passes.items():
        res = passed.result
        t = res.time_s * 1e3
        line, = ax1.plot(t, res["T2_N"] - res["Q2_N"], label=f"{label}: T' - Q'")
        v2 = res["R2_m"] * res["theta2_dot_rad_s"]
        ax1.plot(t, sigma_kg_m * v2**2, "--", color=line.get_color(),
                 label=f"{label}: sigma v'^2")
        ax2.plot(t, res["driven_belt_torque_Nm"], color=line.get_color(), label=label)
    ax2.axhline(load_torque_Nm, color="k", lw=0.8, ls=":", label="load")
    ax1.set_title("driven radial balance")
    ax2.set_title("belt torque on the driven pulley")
    ax1.set_ylabel("[N]")
    ax2.set_ylabel("[N.m]")
    for ax in (ax1, ax2):
        ax.set_xlabel("time [ms]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    ax2.set_ylim(-300, 400)
    return _save(fig, Path(out_dir), name)


def write_doc_figures(out_dir: str | Path, *, solved_driven_tension_N: float = 2698.2
                      ) -> list[Path]:
    """Every figure of docs/belt.md except ``solved_inlet/``, from fresh passes.

    Figs. 5.10-5.24 (models 1, 2, 3 as printed), ``unilateral/`` (model 3 with
    ``unilateral_forces``), the Fig. 5.24 split by band slip and element law, both
    readings of eq. 20's bending, and the driven radial balance for design_variables.m
    and for the driven tension ``solved_driven_tension_N`` (the least-squares inlet of
    model 1).
    """
    import dataclasses

    from .. import friction as fr
    from ..belt import run_belt_pass
    from ..belt_params import APPENDIX_A_INPUT_DATA, DESIGN_VARIABLES_M

    p = APPENDIX_A_INPUT_DATA
    out = Path(out_dir)
    passes = {m: run_belt_pass(model=m) for m in (1, 2, 3)}
    paths = write_comparison_figures(passes, out)
    unilateral = run_belt_pass(model=3, params=dataclasses.replace(p, unilateral_forces=True))
    paths += write_comparison_figures({3: unilateral}, out / "unilateral")
    split = {"model 2": passes[2], "model 3": passes[3],
             "model 3, model 2's element law": run_belt_pass(
                 model=3, element_law=fr.APPENDIX_A_BELT_MODEL_2),
             "model 2, model 3's element law": run_belt_pass(
                 model=2, element_law=fr.APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY)}
    paths.append(write_overlay_figure(split, out, "fig_5_24_axial_force_split",
                                      "Axial force: band slip vs element law",
                                      [("axial_force{s}_N", "")], "F_z [kN]", 1e-3))
    sferra = dataclasses.replace(p, deformation="sferra")
    bending = {f"model {m}, eq. 20": run_belt_pass(model=m, params=sferra) for m in (1, 2)}
    bending.update({f"model {m}, rate of eq. 20": passes[m] for m in (1, 2)})
    paths.append(write_overlay_figure(bending, out, "fig_5_12_half_sheave_both_readings",
                                      "Half-sheave angle", [("beta{s}_rad", "")],
                                      "beta [deg]", 57.29577951308232))
    solved = run_belt_pass(model=1, inlet=dataclasses.replace(
        DESIGN_VARIABLES_M, tension_s_N=solved_driven_tension_N))
    paths.append(write_driven_balance_figure(
        {"design_variables.m": passes[1],
         f"T' = {solved_driven_tension_N:.0f} N (solved)": solved}, out,
        sigma_kg_m=p.band_density_kg_m + p.element_density_kg_m,
        load_torque_Nm=p.load_torque_Nm))
    return paths
