r"""Signal analysis of a recorded chain run: link passing, the driven torque's spectrum,
the tracked link's wrap passages (docs/chain.md, "Figures")."""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..results import SimulationResult

__all__ = ["link_passing_frequency_Hz", "driven_torque_spectrum", "wrap_passages"]


def link_passing_frequency_Hz(result: SimulationResult, *, last_s: float | None = None) -> float:
    """Rate at which links enter the driven wrap [Hz]: driven speed / angular pitch.

    The angular pitch is the median angle between consecutive links of the driven wrap
    (within 5 % of the running radius), measured from the recorded positions;
    ``last_s`` restricts it to the end of the run (default: the whole run).
    """
    t = result.time_s
    sel = t >= (t[-1] - last_s) if last_s is not None else np.ones_like(t, dtype=bool)
    xy = np.asarray(result["link_xy"][sel], dtype=float)
    cx = result.meta["driven_center_m"][0]
    r_run = np.nanmean(result["running_radius_driven"][sel])
    # links of the wrap: within 5 % of the running radius (strand neighbours lie 9 % out)
    r_wrap = 1.05 * (r_run if np.isfinite(r_run) else result.meta["driven_radius_m"])
    pitches = []
    for frame in xy[:: max(1, len(xy) // 50)]:
        dx, dy = frame[:, 0] - cx, frame[:, 1]
        inside = np.hypot(dx, dy) < r_wrap
        if inside.sum() < 3:
            continue
        steps = np.abs(np.diff(np.unwrap(np.arctan2(dy, dx))))
        both = inside[1:] & inside[:-1]
        if both.any():
            pitches.append(np.median(steps[both]))
    if not pitches:
        return 0.0
    w = np.abs(np.nanmean(result["w_driven"][sel]))
    return float(w / np.mean(pitches))


def driven_torque_spectrum(result: SimulationResult, *, after_s: float
                           ) -> tuple[np.ndarray, np.ndarray, float]:
    """Amplitude spectrum of the driven pulley's chain torque after ``after_s``.

    Returns ``(frequency_Hz, amplitude_Nm, mean_Nm)``: a Hann-windowed FFT of the torque
    less its mean, scaled so that a sinusoid of amplitude ``A`` shows as ``A``.
    """
    t = result.time_s
    x = np.asarray(result["torque_driven"][t > after_s], dtype=float)
    mean = float(x.mean())
    freq = np.fft.rfftfreq(x.size, t[1] - t[0])
    amp = 2.0 * np.abs(np.fft.rfft((x - mean) * np.hanning(x.size))) / (0.5 * x.size)
    return freq, amp, mean


def wrap_passages(
    result: SimulationResult, pulley: Literal["driver", "driven"], *, min_samples: int = 6
) -> list[slice]:
    """Record slices during which the tracked link stays in one wrap of ``pulley``.

    A passage runs from the record where the link's bolt first touches the sheaves
    to the last before it leaves; passages cut by the start or the end of the run and
    shorter than ``min_samples`` records are left out.
    """
    pid = {"driver": 0, "driven": 1}[pulley]
    inside = np.asarray(result["link_contact"]) == pid
    edges = np.flatnonzero(np.diff(inside.astype(np.int8)))
    starts = edges[~inside[edges]] + 1
    passages = []
    for a in starts:
        later = edges[edges >= a]
        if later.size == 0:
            break
        b = later[0] + 1
        if b - a >= min_samples:
            passages.append(slice(int(a), int(b)))
    return passages
