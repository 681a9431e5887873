"""The stepping interface every system-level model offers (STYLE.md, item 4).

A :class:`DynamicModel` has named inputs and outputs described by :class:`Port`
(name, unit, description, accepted range, start value), a state vector, and a stepper
``advance(t_s, dt_s, u) -> y``. FMU slaves (``fmu_build``) are generic adapters over
this interface: they register the ports with their units, check inputs against the
declared ranges, and call ``advance``; tests drive the same models without any FMU.

Names follow the FMU contract (docs/fmus.md): ``tau_in``, ``w_out``,
``F_p``, ...
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .errors import InputError

__all__ = ["Port", "DynamicModel"]


@dataclass(frozen=True)
class Port:
    """One input, output or parameter of a model.

    Parameters
    ----------
    name
        Variable name as in the FMU contract.
    unit
        SI unit string (``"N.m"``, ``"rad/s"``, ``"1"`` for dimensionless).
    description
        One line for modelDescription.xml.
    start
        Start value (initial input, or initial output before the first step).
    low, high
        Accepted range; an input outside it (or non-finite) is refused.
    discrete
        The value changes only at events (a flag, a gear number): FMI variability
        ``discrete`` instead of ``continuous``.
    """

    name: str
    unit: str
    description: str
    start: float = 0.0
    low: float = -math.inf
    high: float = math.inf
    discrete: bool = False

    def check(self, value: float) -> float:
        """Return ``value`` or raise :class:`InputError` naming the port and its range."""
        x = float(value)
        if not math.isfinite(x) or x < self.low or x > self.high:
            raise InputError(
                f"{self.name} = {value!r} {self.unit} is outside the accepted range "
                f"[{self.low:g}, {self.high:g}] {self.unit}"
            )
        return x


class DynamicModel(ABC):
    """Base class of the steppable models (variators, engine, vehicle, driver, controller).

    Subclasses declare ``INPUTS`` and ``OUTPUTS`` (tuples of :class:`Port`), keep their
    state in a float vector, and implement :meth:`advance`. They are deterministic: the
    same inputs from the same state give bit-identical outputs.
    """

    INPUTS: ClassVar[tuple[Port, ...]] = ()
    OUTPUTS: ClassVar[tuple[Port, ...]] = ()
    #: the longest step :meth:`advance` accepts [s]; a longer one is refused before any
    #: work (the substep loops are linear in the step size)
    MAX_STEP_S: ClassVar[float] = 10.0

    @classmethod
    def input_names(cls) -> tuple[str, ...]:
        return tuple(p.name for p in cls.INPUTS)

    @classmethod
    def output_names(cls) -> tuple[str, ...]:
        return tuple(p.name for p in cls.OUTPUTS)

    @classmethod
    def check_inputs(cls, u: Mapping[str, float]) -> dict[str, float]:
        """Validate every declared input; raise :class:`InputError` on the first bad one."""
        checked = {}
        for port in cls.INPUTS:
            if port.name not in u:
                raise InputError(f"input {port.name!r} is missing")
            checked[port.name] = port.check(u[port.name])
        return checked

    @abstractmethod
    def reset(self) -> None:
        """Return to the initial state."""

    @abstractmethod
    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        """Step from ``t_s`` to ``t_s + dt_s`` with inputs ``u`` held; return the outputs."""

    @abstractmethod
    def outputs(self) -> dict[str, float]:
        """The outputs at the present state (before the first step: the initial outputs)."""

    @abstractmethod
    def get_state(self) -> np.ndarray:
        """A copy of the complete state as a float64 vector (for FMU get/set state)."""

    @abstractmethod
    def set_state(self, state: np.ndarray) -> None:
        """Restore a state returned by :meth:`get_state`."""
