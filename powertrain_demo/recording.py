"""Rerun recordings of a co-simulation (rerun-sdk 0.41), written in columns.

Every port signal ``component.port`` of a run becomes the scalar entity
``component/port`` on the ``sim_time`` timeline (a duration in seconds), logged with one
``send_columns`` call per signal. A blueprint lays out what a powertrain engineer
looks at first: the speed trace against its reference, the engine's operating points
over its BSFC map, ratio, clamping forces, slip, losses and cumulative fuel.

Size: a WLTC run at the 10 ms communication step has 180,000 samples of ~70 signals;
the recording keeps every ``stride``-th communication point (a plain decimation, no
averaging: ``record_step_s`` = 0.1 s by default, 10 Hz, ten samples per second of the
cycle's 1 Hz trace) so that the file stays well under
50 MB. A run that stopped early is written as well, marked partial in its recording
name, in a ``run/status`` text log entry and in the ``run`` text document.

The file is saved to a temporary name and renamed when complete (never half a file);
a command writing it with other outputs stages it with them and renames them together
(``cvt_fmu.commands.safeguards.StagedOutputs``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cvt_fmu.commands.safeguards import StagedOutputs
from cvt_fmu.results import SimulationResult

from .results import FUEL_DENSITY_KG_PER_L

__all__ = ["RecordingInfo", "TIMELINE", "blueprint", "write_recording", "recorded_entities"]

TIMELINE = "sim_time"
APPLICATION_ID = "powertrain_demo"
RPM = math.pi / 30.0
#: engine map drawn in a 2-D view: x = speed [rpm] / MAP_RPM_PER_UNIT, y = -torque [N.m]
MAP_RPM_PER_UNIT = 20.0


@dataclass(frozen=True)
class RecordingInfo:
    """What :func:`write_recording` wrote."""

    path: Path
    samples: int
    stride: int
    signals: int
    bytes: int
    partial: bool


def decimation_stride(time_s: np.ndarray, record_step_s: float) -> int:
    """Keep every ``stride``-th sample so that samples are about ``record_step_s`` apart."""
    if time_s.size < 2:
        return 1
    step = float(np.median(np.diff(time_s)))
    return max(1, int(round(record_step_s / step)))


def write_recording(
    path: str | Path,
    result: SimulationResult,
    *,
    title: str,
    status: str = "complete",
    partial: bool = False,
    record_step_s: float = 0.1,
    summary_text: str = "",
    staged: StagedOutputs | None = None,
) -> RecordingInfo:
    """Write ``result`` as a Rerun ``.rrd`` file (atomically: temporary name, then rename).

    Parameters
    ----------
    path
        Target ``.rrd`` file.
    result
        The run's signals, named ``component.port``.
    title
        Recording name shown by the viewer (``" (PARTIAL)"`` is appended if partial).
    status
        One line saying how the run ended (the error message for a partial run).
    partial
        The run stopped before the end of the cycle.
    record_step_s
        Approximate spacing of the recorded samples [s] (decimation, see module doc).
    summary_text
        Markdown shown in the ``run`` document view (the end-of-run table).
    staged
        Stage the file there and leave the rename to the caller's ``commit()`` (with
        its other outputs); by default it is renamed into place at once.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if staged is None:
        with StagedOutputs() as own:
            info = write_recording(path, result, title=title, status=status, partial=partial,
                                   record_step_s=record_step_s, summary_text=summary_text,
                                   staged=own)
            own.commit()
        return info
    tmp = staged.stage(path)
    try:
        samples, stride = _save(tmp, result, title=title, status=status, partial=partial,
                                record_step_s=record_step_s, summary_text=summary_text)
    except (OSError, RuntimeError) as exc:  # Rerun reports a failed write as RuntimeError
        raise staged.write_error(path, exc) from None
    n_signals = sum(1 for v in result.signals.values() if v.ndim == 1)
    return RecordingInfo(path, samples, stride, n_signals, tmp.stat().st_size, partial)


def _save(tmp: Path, result: SimulationResult, *, title: str, status: str, partial: bool,
          record_step_s: float, summary_text: str) -> tuple[int, int]:
    """Write the recording into ``tmp``; (samples kept, decimation stride)."""
    import rerun as rr

    stride = decimation_stride(result.time_s, record_step_s)
    keep = slice(None, None, stride)
    time_s = result.time_s[keep]
    rec = rr.RecordingStream(APPLICATION_ID, send_properties=True)
    try:
        rec.save(tmp, default_blueprint=blueprint())
        rec.send_recording_name(title + (" (PARTIAL)" if partial else ""))
        times = [rr.TimeColumn(TIMELINE, duration=time_s)]
        for name, values in result.signals.items():
            if values.ndim == 1:
                rec.send_columns(name.replace(".", "/"), indexes=times,
                                 columns=rr.Scalars.columns(scalars=values[keep]))
        _send_derived(rec, result, keep, times)
        _send_engine_map(rec, result, keep, times)
        rec.log("run/status", rr.TextLog(status, level="WARN" if partial else "INFO"),
                static=True)
        rec.log("run/summary", rr.TextDocument(summary_text or status,
                                               media_type=rr.MediaType.MARKDOWN), static=True)
        rec.flush()
    finally:
        rec.disconnect()
    return int(time_s.size), stride


def _send_derived(rec, result: SimulationResult, keep: slice, times) -> None:
    """Bookkeeping series (sums of FMU outputs), under ``derived/``.

    Cumulative fuel sums step means, as the JSON figures do (results.integral).
    """
    import rerun as rr

    t = result.time_s
    if "engine.fuel_rate" in result.signals:
        rate = result["engine.fuel_rate"]
        steps = np.concatenate([[0.0], rate[1:] * np.diff(t)])
        litres = np.cumsum(steps) / FUEL_DENSITY_KG_PER_L
        rec.send_columns("derived/fuel_cumulative_L", indexes=times,
                         columns=rr.Scalars.columns(scalars=litres[keep]))
    if "vehicle.v" in result.signals and "driver.v_ref" in result.signals:
        for name, si in (("vehicle_speed_kmh", result["vehicle.v"]),
                         ("reference_speed_kmh", result["driver.v_ref"])):
            rec.send_columns(f"derived/speed/{name}", indexes=times,
                             columns=rr.Scalars.columns(scalars=3.6 * si[keep]))
        rec.log("derived/speed/reference_speed_kmh",
                rr.SeriesLines(colors=[(128, 128, 128)], names=["reference"]), static=True)
        rec.log("derived/speed/vehicle_speed_kmh",
                rr.SeriesLines(colors=[(220, 60, 40)], names=["vehicle"]), static=True)


def _send_engine_map(rec, result: SimulationResult, keep: slice, times) -> None:
    """Operating points (a moving marker and the whole cloud) over the engine's BSFC map."""
    import rerun as rr

    if "engine.w_engine" not in result.signals or "engine.tau_engine" not in result.signals:
        return
    x = result["engine.w_engine"][keep] / RPM / MAP_RPM_PER_UNIT
    y = -result["engine.tau_engine"][keep]
    points = np.column_stack([x, y])
    rec.send_columns("engine_map/operating_point", indexes=times,
                     columns=rr.Points2D.columns(positions=points, radii=np.full(len(x), 3.0)))
    rec.log("engine_map/all_points",
            rr.Points2D(points, radii=0.8, colors=[(30, 30, 30)]), static=True)
    background = _bsfc_background()
    if background is not None:
        positions, colors, curves = background
        rec.log("engine_map/bsfc", rr.Points2D(positions, radii=2.5, colors=colors,
                                               draw_order=-10.0), static=True)
        rec.log("engine_map/curves", rr.LineStrips2D(curves, colors=[(0, 0, 0), (0, 110, 220)],
                                                     labels=["full load", "min BSFC line"]),
                static=True)


def _bsfc_background():
    """BSFC over speed and torque from the engine model of the Engine FMU (default preset)."""
    try:
        from cvt_fmu import engine
    except ImportError:
        return None
    params = engine.ENGINE_1P8L_SI
    w = np.linspace(1000 * RPM, params.max_speed_rad_s, 48)
    tmax = np.asarray(engine.full_load_torque_Nm(w, params))
    ww, frac = np.meshgrid(w, np.linspace(0.05, 1.0, 30))
    tt = frac * tmax[None, :]
    bsfc_g_kwh = np.asarray(engine.bsfc_kg_J(ww.ravel(), tt.ravel(), params)) * 3.6e9
    lo, hi = 230.0, 450.0
    level = np.clip((bsfc_g_kwh - lo) / (hi - lo), 0.0, 1.0)
    colors = np.column_stack([255 * level, 255 * (1 - level) * 0.8 + 40, 90 + 0 * level])
    positions = np.column_stack([ww.ravel() / RPM / MAP_RPM_PER_UNIT, -tt.ravel()])
    line_w, line_tau = engine.min_bsfc_line(params)
    curves = [np.column_stack([w / RPM / MAP_RPM_PER_UNIT, -tmax]),
              np.column_stack([line_w / RPM / MAP_RPM_PER_UNIT, -line_tau])]
    return positions, colors.astype(np.uint8), curves


def blueprint():
    """The default layout of the viewer for a powertrain run."""
    import rerun.blueprint as rrb

    def plot(name, *paths):
        return rrb.TimeSeriesView(name=name, origin="/", contents=[f"+ /{p}" for p in paths])

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                plot("Speed trace [km/h]", "derived/speed/**"),
                rrb.Spatial2DView(name=f"Engine operating points over BSFC "
                                       f"(x: rpm/{MAP_RPM_PER_UNIT:g}, y: -N.m)",
                                  origin="/engine_map"),
                plot("Cumulative fuel [L]", "derived/fuel_cumulative_L"),
                row_shares=[2, 3, 1],
            ),
            rrb.Vertical(
                plot("Ratio [1]", "cvt/ratio", "cvt/ratio_geom", "controller/ratio_target",
                     "cvt/gear"),
                plot("Clamping forces [N]", "cvt/F_p", "cvt/F_s"),
                plot("Slip [1]", "cvt/slip"),
                plot("Losses [W]", "cvt/P_loss", "cvt/P_slip", "cvt/P_mech_loss",
                     "cvt/P_pump", "engine/P_launch_loss", "vehicle/P_driveline_loss"),
                plot("Engine speed [rad/s]", "engine/w_engine", "controller/w_primary_target",
                     "cvt/w_in"),
            ),
            rrb.Tabs(
                rrb.TextDocumentView(name="Run", origin="/run/summary"),
                rrb.TextLogView(name="Status", origin="/run"),
                plot("All signals", "**"),
            ),
            column_shares=[3, 3, 2],
        ),
        collapse_panels=True,
    )


def recorded_entities(path: str | Path) -> dict[str, int]:
    """Entity path -> number of rows on the ``sim_time`` timeline in an ``.rrd`` file."""
    import rerun.chunk as rc

    counts: dict[str, int] = {}
    for chunk in rc.RrdReader(str(path)).stream().collect().stream():
        if TIMELINE in chunk.timeline_names:
            counts[chunk.entity_path] = counts.get(chunk.entity_path, 0) + chunk.num_rows
    return counts
