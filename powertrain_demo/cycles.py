"""Drive cycles: the speed traces the demo follows, shipped as package data.

The four regulatory cycles (UDDS, HWFET, US06, WLTC class 3b) come from FASTSim 2.1.5
(NREL, Apache-2.0; see ``data/drive_cycles/README.md``, ``NOTICE.txt`` and the licence
beside them). A cycle is read once, validated completely (before any FMU is built or
instantiated), and sampled by linear interpolation: that interpolation is the demo's
source signal ``v_ref``, the only computation the master does outside the FMUs.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from cvt_fmu.errors import InputError

__all__ = ["CYCLE_FILES", "DriveCycle", "load_cycle", "read_cycle_csv"]

#: cycle name -> file under powertrain_demo/data/drive_cycles
CYCLE_FILES = {
    "udds": "udds.csv",
    "hwfet": "hwfet.csv",
    "us06": "us06.csv",
    "wltc3b": "wltc_3b.csv",
}

TIME_COLUMN = "cycSecs"
SPEED_COLUMN = "cycMps"
GRADE_COLUMN = "cycGrade"

#: fastest speed a trace may ask for [m/s] (US06 peaks at 35.9 m/s); guards against km/h files
MAX_SPEED_M_S = 70.0
#: longest cycle accepted [s] (11.6 days; the regulatory cycles last 596-1800 s): a time
#: column in ms or a typo (1e8) would otherwise ask for terabytes of samples
MAX_DURATION_S = 1e6
#: time stamps lie within +-MAX_TIME_S [s], where a 0.1 ms step is still resolved
MAX_TIME_S = 1e6


@dataclass(frozen=True)
class DriveCycle:
    """A speed trace sampled at ``time_s``.

    Parameters
    ----------
    name
        Cycle name (``udds``, ...) or the file stem of a user CSV.
    time_s
        Strictly increasing sample times [s], starting anywhere (usually 0).
    speed_m_s
        Reference vehicle speed [m/s], finite and >= 0.
    grade
        Road grade [1, rise over run] at each sample.
    """

    name: str
    time_s: np.ndarray
    speed_m_s: np.ndarray
    grade: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance of the trace itself (trapezoidal integral of the reference speed)."""
        dt = np.diff(self.time_s)
        return float(np.sum(0.5 * (self.speed_m_s[1:] + self.speed_m_s[:-1]) * dt))

    def v_ref(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """Reference speed [m/s] at ``t_s`` (linear interpolation, held at the ends)."""
        return np.interp(t_s, self.time_s, self.speed_m_s)

    def grade_at(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """Road grade [1] at ``t_s`` (linear interpolation, held at the ends)."""
        return np.interp(t_s, self.time_s, self.grade)

    def segment(self, stop_s: float) -> DriveCycle:
        """The first ``stop_s`` seconds of the trace (the CLI's ``--stop``).

        The segment ends exactly at ``stop_s``: where that falls between two samples,
        the interpolated sample there is the last one (a sparse cycle, 0 and 100 s,
        cut at 3 s runs 3 s).
        """
        t0, t_end = float(self.time_s[0]), float(self.time_s[-1])
        if not (math.isfinite(stop_s) and t0 < stop_s <= t_end):
            raise InputError(
                f"segment stop (--stop) = {stop_s!r} s is outside the accepted range "
                f"({t0:g}, {t_end:g}] s of cycle {self.name!r}"
            )
        keep = self.time_s < stop_s
        return DriveCycle(
            name=f"{self.name}[0:{stop_s:g}s]",
            time_s=np.append(self.time_s[keep], stop_s),
            speed_m_s=np.append(self.speed_m_s[keep], self.v_ref(stop_s)),
            grade=np.append(self.grade[keep], self.grade_at(stop_s)),
        )


def load_cycle(name_or_path: str | Path) -> DriveCycle:
    """Load a shipped cycle by name, or a user CSV by path.

    Raises
    ------
    InputError
        Unknown name (the message lists the valid ones), unreadable file, missing
        column, non-numeric or NaN value, non-increasing time, negative speed.
    """
    key = str(name_or_path)
    if key.lower() in CYCLE_FILES:
        data = resources.files(__package__) / "data" / "drive_cycles" / CYCLE_FILES[key.lower()]
        with data.open("r", encoding="utf-8-sig", newline="") as stream:
            return read_cycle_csv(stream, name=key.lower(), source=CYCLE_FILES[key.lower()])
    path = Path(key)
    if path.suffix.lower() != ".csv" or not path.is_file():
        valid = ", ".join(CYCLE_FILES)
        raise InputError(
            f"cycle {key!r} is neither a shipped cycle ({valid}) nor an existing .csv file"
        )
    try:
        with path.open("r", encoding="utf-8-sig", newline="") as stream:
            return read_cycle_csv(stream, name=path.stem, source=str(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cycle file {str(path)!r} cannot be read: {exc}") from None


def read_cycle_csv(stream, *, name: str, source: str) -> DriveCycle:
    """Parse and validate a cycle CSV with columns cycSecs, cycMps [, cycGrade]."""
    reader = csv.DictReader(stream)
    columns = [c.strip() for c in (reader.fieldnames or [])]
    for required in (TIME_COLUMN, SPEED_COLUMN):
        if required not in columns:
            raise InputError(
                f"cycle {source}: column {required!r} is missing (found: {', '.join(columns)}); "
                f"a cycle needs {TIME_COLUMN} [s] and {SPEED_COLUMN} [m/s], {GRADE_COLUMN} optional"
            )
    reader.fieldnames = columns
    rows = list(reader)
    if len(rows) < 2:
        raise InputError(f"cycle {source}: needs at least 2 rows, found {len(rows)}")
    time_s = _column(rows, TIME_COLUMN, source)
    speed = _column(rows, SPEED_COLUMN, source)
    has_grade = GRADE_COLUMN in columns
    grade = _column(rows, GRADE_COLUMN, source) if has_grade else np.zeros_like(time_s)
    _check_trace(time_s, speed, grade, source)
    return DriveCycle(name=name, time_s=time_s, speed_m_s=speed, grade=grade)


def _column(rows: list[dict], column: str, source: str) -> np.ndarray:
    values = np.empty(len(rows))
    for i, row in enumerate(rows):
        text = (row.get(column) or "").strip()
        try:
            values[i] = float(text)
        except ValueError:
            raise InputError(
                f"cycle {source}: {column} = {text!r} on data row {i + 1} is not a number"
            ) from None
        if not math.isfinite(values[i]):
            raise InputError(
                f"cycle {source}: {column} = {text!r} on data row {i + 1} is not finite"
            )
    return values


def _check_trace(time_s: np.ndarray, speed: np.ndarray, grade: np.ndarray, source: str) -> None:
    duration = float(time_s[-1] - time_s[0])
    if not duration <= MAX_DURATION_S:
        raise InputError(
            f"cycle {source}: {TIME_COLUMN} spans {duration:g} s ({time_s[0]:g} to "
            f"{time_s[-1]:g} s), longer than the accepted maximum of {MAX_DURATION_S:g} s"
        )
    far = np.abs(time_s) > MAX_TIME_S
    if np.any(far):
        i = int(np.argmax(far))
        raise InputError(
            f"cycle {source}: {TIME_COLUMN} = {time_s[i]:g} s on data row {i + 1} is outside "
            f"the accepted range [{-MAX_TIME_S:g}, {MAX_TIME_S:g}] s"
        )
    steps = np.diff(time_s)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise InputError(
            f"cycle {source}: {TIME_COLUMN} must be strictly increasing; "
            f"row {i + 1} has {time_s[i]:g} s after {time_s[i - 1]:g} s"
        )
    bad = (speed < 0) | (speed > MAX_SPEED_M_S)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise InputError(
            f"cycle {source}: {SPEED_COLUMN} = {speed[i]:g} m/s on data row {i + 1} is outside "
            f"the accepted range [0, {MAX_SPEED_M_S:g}] m/s"
        )
    if np.any(np.abs(grade) > 0.5):
        i = int(np.argmax(np.abs(grade) > 0.5))
        raise InputError(
            f"cycle {source}: {GRADE_COLUMN} = {grade[i]:g} on data row {i + 1} is outside "
            f"the accepted range [-0.5, 0.5]"
        )
