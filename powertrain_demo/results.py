"""Fuel economy, tracking and energy bookkeeping from the FMUs' outputs; atomic JSON files.

Nothing here models physics: every figure is an integral or a ratio of signals the FMUs
returned (``engine.fuel_rate``, ``cvt.P_loss``, ``vehicle.E_kin``, ...), integrated as
the step means the FMUs report (see :func:`integral`).

Fuel constants (see docs/demo.md):

- gasoline density 0.745 kg/L (EPA's certification gasoline, 40 CFR 1065.710 Tier 3
  E10 test fuel is ~0.743 kg/L; 0.745 is the usual round figure for E0/E10 market fuel);
- CO2 per kg of fuel 3.15 kg: EPA's 8,887 g CO2 per US gallon of gasoline
  (EPA-420-F-18-008) divided by 3.785 L x 0.745 kg/L = 2.820 kg per gallon
  (carbon fraction 0.866 x 44.01/12.011 = 3.17 gives the same to 1 %).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cvt_fmu.commands.safeguards import fsync_file, new_file_beside
from cvt_fmu.results import SimulationResult

__all__ = [
    "FUEL_DENSITY_KG_PER_L",
    "CO2_PER_FUEL_KG",
    "RunSummary",
    "summarize",
    "json_bytes",
    "write_json_atomic",
    "summary_table",
    "epa_unadjusted_mpg",
    "COROLLA_2016_LE_LABEL_MPG",
]

FUEL_DENSITY_KG_PER_L = 0.745
CO2_PER_FUEL_KG = 8.887 / (3.785411784 * FUEL_DENSITY_KG_PER_L)  # = 3.151 kg CO2 / kg fuel
METRE_PER_MILE = 1609.344
LITRE_PER_US_GALLON = 3.785411784
TRACKING_BAND_KMH = 2.0


@dataclass(frozen=True)
class RunSummary:
    """The figures of one co-simulation, as written by ``--json`` (units in the names)."""

    cycle: str
    cvt: str
    fidelity: int
    step_s: float
    completed: bool
    stopped_at_s: float
    distance_km: float
    fuel_kg: float
    fuel_l_per_100km: float
    mpg_us: float
    co2_g_per_km: float
    speed_rms_error_kmh: float
    time_outside_2kmh_s: float
    fraction_within_2kmh: float
    cvt_mean_efficiency: float
    energy_balance_residual: float
    engine_work_J: float
    wall_s: float
    realtime_factor: float
    error: str = ""
    parameters: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        out = asdict(self)
        out["parameters"] = list(self.parameters)
        # JSON has no NaN: a figure that cannot be formed (no distance yet) is null
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in out.items()}


def integral(time_s: np.ndarray, values: np.ndarray) -> float:
    """Integral of a signal reported as the mean over each communication step.

    The FMUs report flows (powers, fuel rate) as means over the step that just ended, so
    sample ``k`` holds the mean over ``(t[k-1], t[k])`` and the exact integral is the sum
    of ``values[k] * (t[k] - t[k-1])`` for k >= 1 (a trapezoid would smear every step
    over two).
    """
    if time_s.size < 2:
        return 0.0
    return float(np.sum(values[1:] * np.diff(time_s)))


def energy_terms_J(result: SimulationResult) -> dict[str, float]:
    """The terms of the energy balance, each from FMU outputs only.

    ``engine`` (crankshaft work, int tau_engine w_engine dt) should equal the sum of the
    others: variator, launch-device and final-drive losses, road load, brakes and the
    change of kinetic energy: downstream of the CVT (``vehicle.E_kin``) and of the
    transmission's own shafts with the inertia coupled to them (``cvt.E_kin``). Not
    booked: the crankshaft's kinetic energy while the launch device slips (the Engine
    FMU has no output for it; it is the same at idle at both ends of a cycle).
    """
    t = result.time_s
    terms = {"engine": integral(t, result["engine.tau_engine"] * result["engine.w_engine"])}
    for name in ("cvt.P_loss", "engine.P_launch_loss", "vehicle.P_driveline_loss",
                 "vehicle.P_road", "vehicle.P_brake"):
        terms[name] = integral(t, result[name]) if name in result.signals else 0.0
    for name in ("vehicle.E_kin", "cvt.E_kin"):
        e_kin = result[name] if name in result.signals else np.zeros(1)
        terms[f"{name} change"] = float(e_kin[-1] - e_kin[0])
    return terms


def energy_balance_residual(terms: dict[str, float]) -> float:
    """(engine work - sum of sinks) / engine work; NaN before the engine has done work."""
    sinks = sum(v for k, v in terms.items() if k != "engine")
    work = terms["engine"]
    return (work - sinks) / work if abs(work) > 0 else math.nan


def summarize(
    result: SimulationResult,
    *,
    cycle: str,
    cvt: str,
    fidelity: int,
    step_s: float,
    wall_s: float,
    completed: bool,
    error: str = "",
    parameters: tuple[str, ...] = (),
) -> RunSummary:
    """Fuel economy, speed tracking, CVT efficiency and energy balance of one run."""
    t = result.time_s
    distance_km = float(result["vehicle.distance"][-1]) / 1000.0
    fuel_kg = integral(t, result["engine.fuel_rate"])
    litres = fuel_kg / FUEL_DENSITY_KG_PER_L
    miles = distance_km * 1000.0 / METRE_PER_MILE
    err_kmh = (result["vehicle.v"] - result["driver.v_ref"]) * 3.6
    outside = (np.abs(err_kmh) > TRACKING_BAND_KMH).astype(float)
    simulated_s = float(t[-1] - t[0]) if t.size else 0.0
    time_outside = integral(t, outside)
    terms = energy_terms_J(result)
    return RunSummary(
        cycle=cycle,
        cvt=cvt,
        fidelity=int(fidelity),
        step_s=float(step_s),
        completed=bool(completed),
        stopped_at_s=float(t[-1]) if t.size else 0.0,
        distance_km=distance_km,
        fuel_kg=fuel_kg,
        fuel_l_per_100km=_ratio(100.0 * litres, distance_km),
        mpg_us=_ratio(miles, litres / LITRE_PER_US_GALLON),
        co2_g_per_km=_ratio(1000.0 * CO2_PER_FUEL_KG * fuel_kg, distance_km),
        speed_rms_error_kmh=float(np.sqrt(np.mean(err_kmh**2))),
        time_outside_2kmh_s=time_outside,
        fraction_within_2kmh=_ratio(simulated_s - time_outside, simulated_s),
        cvt_mean_efficiency=cvt_mean_efficiency(result),
        energy_balance_residual=energy_balance_residual(terms),
        engine_work_J=terms["engine"],
        wall_s=float(wall_s),
        realtime_factor=_ratio(simulated_s, wall_s),
        error=error,
        parameters=tuple(parameters),
    )


def cvt_mean_efficiency(result: SimulationResult) -> float:
    """Input-energy-weighted mean of the transmission's ``efficiency`` output while it drives.

    Weighted by the positive input power ``tau_in * w_in`` so that idling and coasting
    (where the FMU reports 0 or an undefined ratio) do not count.
    """
    if not {"cvt.tau_in", "cvt.w_in", "cvt.efficiency"} <= result.signals.keys():
        return math.nan
    p_in = np.maximum(result["cvt.tau_in"] * result["cvt.w_in"], 0.0)
    total = integral(result.time_s, p_in)
    return _ratio(integral(result.time_s, result["cvt.efficiency"] * p_in), total)


def _ratio(num: float, den: float) -> float:
    return float(num / den) if den > 0 else math.nan


def json_bytes(data: dict) -> bytes:
    """The text ``--json`` writes: indented JSON, one trailing newline, UTF-8."""
    return (json.dumps(data, indent=2, sort_keys=False) + "\n").encode("utf-8")


def write_json_atomic(path: str | Path, data: dict) -> Path:
    """Write ``data`` as JSON next to ``path``, then rename it over ``path``.

    A reader (or a Ctrl-C) sees either the previous complete file or the new one,
    never half a file: the rename is atomic on one file system.
    """
    return replace_atomically(Path(path), json_bytes(data))


def replace_atomically(path: Path, payload: bytes) -> Path:
    """Write ``payload`` to a temporary file in ``path``'s folder, fsync, rename.

    One file: one rename is atomic. Several outputs that belong together go through
    ``cvt_fmu.commands.safeguards.StagedOutputs`` (renamed all or none).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = new_file_beside(path)
    try:
        tmp.write_bytes(payload)
        fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


#: 2016 Toyota Corolla LE (1.8 L 2ZR-FE, CVT): EPA label city, highway [mpg] (see docs/demo.md)
COROLLA_2016_LE_LABEL_MPG = (28.0, 36.0)


def epa_unadjusted_mpg(label_city_mpg: float, label_highway_mpg: float) -> tuple[float, float]:
    """Unadjusted UDDS (FTP) and HWFET mpg behind an EPA label, by the derived 5-cycle method.

    Labels of model years 2011 and later that use the derived 5-cycle method
    (40 CFR 600.210-12(a)(2)) are ``city = 1 / (0.003259 + 1.1805 / FTP)`` and
    ``highway = 1 / (0.001376 + 1.3466 / HFET)``, FTP and HFET being the measured
    (unadjusted) test results; this inverts them.
    """
    udds = 1.1805 / (1.0 / label_city_mpg - 0.003259)
    hwfet = 1.3466 / (1.0 / label_highway_mpg - 0.001376)
    return udds, hwfet


SUMMARY_ROWS = (
    ("distance_km", "distance", "km", "{:.2f}"),
    ("fuel_kg", "fuel", "kg", "{:.3f}"),
    ("fuel_l_per_100km", "fuel consumption", "L/100 km", "{:.2f}"),
    ("mpg_us", "fuel economy", "mpg (US)", "{:.1f}"),
    ("co2_g_per_km", "CO2", "g/km", "{:.0f}"),
    ("speed_rms_error_kmh", "speed error (rms)", "km/h", "{:.2f}"),
    ("fraction_within_2kmh", "time within +-2 km/h", "1", "{:.3f}"),
    ("cvt_mean_efficiency", "transmission mean efficiency", "1", "{:.3f}"),
    ("energy_balance_residual", "energy balance residual", "1", "{:+.2e}"),
    ("wall_s", "wall time", "s", "{:.1f}"),
    ("realtime_factor", "real-time factor", "x", "{:.0f}"),
)


def summary_table(summary: RunSummary) -> str:
    """The end-of-run table, one figure a line."""
    state = "complete" if summary.completed else f"PARTIAL (stopped at {summary.stopped_at_s:g} s)"
    kind = "6-speed AT" if summary.cvt == "stepped" else f"{summary.cvt} CVT"
    lines = [f"{summary.cycle} / {kind} / fidelity {summary.fidelity} / "
             f"step {summary.step_s:g} s: {state}"]
    for key, label, unit, fmt in SUMMARY_ROWS:
        value = getattr(summary, key)
        text = "n/a" if not math.isfinite(value) else fmt.format(value)
        lines.append(f"  {label:<30} {text:>10}  {unit}")
    return "\n".join(lines)
