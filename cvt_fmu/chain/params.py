r"""The chain CVT's design: parameters, the clearance law between links, the presets.

The dissertation's numbers (Table 5.1, Table 5.2, Table 5.3, Appendix C's configuration
file) as frozen dataclasses, each preset citing its source; :func:`chain_case` and
:func:`chain_for_friction_model` pick 5.2's cases and the FMU contract's friction
models; :func:`max_time_step_s` bounds the explicit link dampers' step. Choices where
the dissertation is silent or inconsistent are in ``docs/chain.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from ..errors import ParameterError, check_range
from ..friction import (
    TABLE_5_3_CASE_1,
    TABLE_5_3_CASE_2,
    TABLE_5_3_CASE_3,
    BoundaryLubrication,
    ConstantCoulomb,
    ContinuousCoulomb,
    LuGre,
    Stribeck,
    law_for_friction_model,
)
from .layout import path_length_m

__all__ = [
    "ClearanceLaw",
    "ChainCVTParameters",
    "FrictionLawType",
    "Groove",
    "GROOVES",
    "TABLE_5_2_CLEARANCE_I",
    "TABLE_5_2_CLEARANCE_II",
    "FIG_5_8_HIGH_CLEARANCE",
    "APPENDIX_C_CONFIGURATION",
    "TABLE_5_1_CHAIN",
    "CASE_LOAD_TORQUE_NM",
    "chain_case",
    "chain_for_friction_model",
    "max_time_step_s",
]

Groove = Literal["fixed", "clamped", "primary_held"]
GROOVES = ("fixed", "clamped", "primary_held")
"""How the movable sheaves are held (:class:`~cvt_fmu.chain.stepper.ChainStepper`)."""

@dataclass(frozen=True)
class ClearanceLaw:
    """Force element between neighbouring links, Fig. 3.16b.

    A hardening piecewise-linear spring with a damper: slope ``k1_N_m`` and damping
    ``b1_Ns_m`` while the stretch is below ``eps_min_m``, ``k2``/``b2`` up to ``eps_max_m``,
    ``k3``/``b3`` beyond; the force is continuous. Equal slopes give a linear element.

    Parameters
    ----------
    k1_N_m, k2_N_m, k3_N_m
        Stiffness of the three segments [N/m], > 0.
    b1_Ns_m, b2_Ns_m, b3_Ns_m
        Damping of the three segments [N s/m], >= 0.
    eps_min_m, eps_max_m
        Breakpoints [m], 0 <= eps_min <= eps_max.
    """

    k1_N_m: float
    b1_Ns_m: float
    k2_N_m: float
    b2_Ns_m: float
    k3_N_m: float
    b3_Ns_m: float
    eps_min_m: float
    eps_max_m: float

    def __post_init__(self) -> None:
        for name in ("k1_N_m", "k2_N_m", "k3_N_m"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, unit="N/m")
        for name in ("b1_Ns_m", "b2_Ns_m", "b3_Ns_m"):
            check_range(name, getattr(self, name), low=0.0, unit="N s/m")
        check_range("eps_min_m", self.eps_min_m, low=0.0, high=0.05, unit="m")
        check_range("eps_max_m", self.eps_max_m, low=self.eps_min_m, high=0.05, unit="m")

    @classmethod
    def linear(cls, k_N_m: float, b_Ns_m: float) -> ClearanceLaw:
        """A linear spring-damper (``IsLinear="1"`` in Appendix C's configuration)."""
        return cls(k_N_m, b_Ns_m, k_N_m, b_Ns_m, k_N_m, b_Ns_m, 0.0, 0.0)

    def force_N(self, stretch_m: float | np.ndarray) -> np.ndarray:
        """Spring force [N] at ``stretch_m`` >= 0 (the damper excluded)."""
        d = np.asarray(stretch_m, dtype=float)
        e1, e2 = self.eps_min_m, self.eps_max_m
        f1 = self.k1_N_m * e1
        f2 = f1 + self.k2_N_m * (e2 - e1)
        return np.where(
            d <= e1,
            self.k1_N_m * d,
            np.where(d <= e2, f1 + self.k2_N_m * (d - e1), f2 + self.k3_N_m * (d - e2)),
        )

    def stretch_m(self, force_N: float) -> float:
        """Stretch [m] at which the spring carries ``force_N`` >= 0: the inverse of
        :meth:`force_N` (every slope is positive, so it is one-to-one)."""
        e1, e2 = self.eps_min_m, self.eps_max_m
        f1 = self.k1_N_m * e1
        f2 = f1 + self.k2_N_m * (e2 - e1)
        if force_N <= f1:
            return force_N / self.k1_N_m
        if force_N <= f2:
            return e1 + (force_N - f1) / self.k2_N_m
        return e2 + (force_N - f2) / self.k3_N_m


TABLE_5_2_CLEARANCE_I = ClearanceLaw(
    k1_N_m=35e3, b1_Ns_m=1.2e3, k2_N_m=70e3, b2_Ns_m=2.4e3, k3_N_m=93e3, b3_Ns_m=3.0e3,
    eps_min_m=0.00005, eps_max_m=0.0001,
)
"""Table 5.2, Clearance-I (and Appendix C's ``<Spring>``): k 35/70/93 kN/m,
b 1.2/2.4/3.0 kN s/m, eps_min 0.05 mm, eps_max 0.1 mm."""

TABLE_5_2_CLEARANCE_II = ClearanceLaw(
    k1_N_m=1.0, b1_Ns_m=0.25, k2_N_m=1e3, b2_Ns_m=50.0, k3_N_m=93e3, b3_Ns_m=3.0e3,
    eps_min_m=0.0003, eps_max_m=0.0006,
)
"""Table 5.2, Clearance-II (high clearance, low slope): k 0.001/1/93 kN/m,
b 2.5e-4/0.05/3.0 kN s/m, eps_min 0.3 mm, eps_max 0.6 mm."""

FIG_5_8_HIGH_CLEARANCE = ClearanceLaw(
    k1_N_m=1.0, b1_Ns_m=0.25, k2_N_m=1e3, b2_Ns_m=50.0, k3_N_m=35e3, b3_Ns_m=1.2e3,
    eps_min_m=0.0025, eps_max_m=0.003,
)
"""Fig. 5.8's "high eps, low k, b" clearance, which 5.2.2 describes without numbers
(eps_min "more than two millimeters", lower slopes): a project choice, Clearance-II's
first two segments with eps_min 2.5 mm, eps_max 3 mm and a last slope of 35 kN/m,
1.2 kN s/m (Clearance-I's first segment)."""

FrictionLawType = ConstantCoulomb | ContinuousCoulomb | BoundaryLubrication | Stribeck | LuGre
"""The laws a chain takes (:mod:`cvt_fmu.friction`)."""


@dataclass(frozen=True)
class ChainCVTParameters:
    """Design of the chain CVT (Table 5.1, Appendix C's configuration file).

    Parameters
    ----------
    n_links
        Number of links [-], 4..200 (Appendix C's ``MAX_LINK_NUMBER``).
    link_length_m
        Distance between the two joints of a link [m].
    link_mass_kg, link_inertia_kgm2
        Mass and moment of inertia about the centre of mass of a link.
    bolt_stiffness_N_m
        Bolt spring ``K_b`` of eq. 83 [N/m].
    driver_radius_m, driven_radius_m
        Reference radii [m]: a bolt at this distance from the centre just touches the
        undeformed sheaves at zero groove opening (``Radius`` in Appendix C).
    half_sheave_angle_deg
        ``beta_0`` [deg], the same on both pulleys.
    driver_inertia_kgm2, driven_inertia_kgm2
        Pulley moments of inertia ``J_p``.
    centre_distance_m
        Distance between the pulley axes [m].
    sheave_mass_kg, sheave_damping_Ns_m
        Mass and axial damping of each movable sheave (used with ``groove="clamped"``).
    clearance
        Force element between links (Fig. 3.16, Table 5.2).
    friction
        Link-sheave friction law (any law of :mod:`cvt_fmu.friction`).
    slip_regularisation_m_s
        Slip speed below which the direction ``g/|g|`` of eq. 85 is smoothed [m/s].
    pulley_deformation
        Whether the sheaves widen after Sferra (eqs. 18-20).
    """

    n_links: int = 34
    link_length_m: float = 0.030035
    link_mass_kg: float = 0.1125
    link_inertia_kgm2: float = 1.5026e-5
    bolt_stiffness_N_m: float = 200e3
    driver_radius_m: float = 0.0762
    driven_radius_m: float = 0.1143
    half_sheave_angle_deg: float = 15.0
    driver_inertia_kgm2: float = 1.4516
    driven_inertia_kgm2: float = 3.2661
    centre_distance_m: float = 0.5
    sheave_mass_kg: float = 1.0
    sheave_damping_Ns_m: float = 2.0e3
    clearance: ClearanceLaw = TABLE_5_2_CLEARANCE_I
    friction: FrictionLawType = TABLE_5_3_CASE_1
    slip_regularisation_m_s: float = 1e-6
    pulley_deformation: bool = True

    def __post_init__(self) -> None:
        check_range("n_links", self.n_links, low=4, high=200)
        if int(self.n_links) != self.n_links:
            raise ParameterError(f"n_links = {self.n_links!r} is not an integer")
        check_range("link_length_m", self.link_length_m, low=1e-3, high=0.2, unit="m")
        check_range("link_mass_kg", self.link_mass_kg, low=0.0, low_inclusive=False, unit="kg")
        check_range(
            "link_inertia_kgm2", self.link_inertia_kgm2, low=0.0, low_inclusive=False,
            unit="kg m^2",
        )
        check_range(
            "bolt_stiffness_N_m", self.bolt_stiffness_N_m, low=0.0, low_inclusive=False,
            unit="N/m",
        )
        check_range("driver_radius_m", self.driver_radius_m, low=0.01, high=0.5, unit="m")
        check_range("driven_radius_m", self.driven_radius_m, low=0.01, high=0.5, unit="m")
        check_range(
            "half_sheave_angle_deg", self.half_sheave_angle_deg, low=1.0, high=45.0, unit="deg"
        )
        for name in ("driver_inertia_kgm2", "driven_inertia_kgm2"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, unit="kg m^2")
        check_range(
            "centre_distance_m", self.centre_distance_m,
            low=self.driver_radius_m + self.driven_radius_m, low_inclusive=False, high=5.0,
            unit="m",
        )
        check_range("sheave_mass_kg", self.sheave_mass_kg, low=0.0, low_inclusive=False)
        check_range("sheave_damping_Ns_m", self.sheave_damping_Ns_m, low=0.0, unit="N s/m")
        check_range(
            "slip_regularisation_m_s", self.slip_regularisation_m_s, low=0.0,
            low_inclusive=False, high=0.1, unit="m/s",
        )
        if not isinstance(self.friction, FrictionLawType):
            raise ParameterError(
                f"friction = {self.friction!r} is not a law of cvt_fmu.friction"
            )
        path = path_length_m(self.driver_radius_m, self.driven_radius_m,
                             self.centre_distance_m)
        if path < self.n_links * self.link_length_m:
            raise ParameterError(
                f"centre_distance_m = {self.centre_distance_m!r} m is too short: the path "
                f"({path:.4f} m) must be at least n_links * link_length_m "
                f"({self.n_links * self.link_length_m:.4f} m)"
            )

    @property
    def beta0_rad(self) -> float:
        return math.radians(self.half_sheave_angle_deg)


APPENDIX_C_CONFIGURATION = ChainCVTParameters()
"""Appendix C's example configuration file: 34 links of 0.030035 m, 0.1125 kg,
J 1.5026e-5 kg m^2; Clearance-I spring; pulleys J 1.4516 and 3.2661 kg m^2, radii 0.0762
and 0.1143 m, 15 deg; bolt 200 kN/m; pulley distance 0.5 m; continuous Coulomb
(mu 0.25, a 0.003, b 0.01)."""

TABLE_5_1_CHAIN = replace(
    APPENDIX_C_CONFIGURATION,
    link_length_m=0.03,
    link_mass_kg=0.112,
    driver_inertia_kgm2=2.358,
    driven_inertia_kgm2=2.358,
)
"""Table 5.1: link 0.03 m, 0.112 kg, pulley inertia 2.358 kg m^2 (both), 34 links,
bolt 200 kN/m, beta0 15 deg, mu0 0.25; the rest as Appendix C."""

CASE_LOAD_TORQUE_NM = {1: 100.0, 2: 50.0, 3: 100.0}
"""Load torque on the driven pulley in 5.2's cases [N m] (input torque 200 N m)."""

_CASE_FRICTION = {1: TABLE_5_3_CASE_1, 2: TABLE_5_3_CASE_2, 3: TABLE_5_3_CASE_3}
_CLEARANCES = {"I": TABLE_5_2_CLEARANCE_I, "II": TABLE_5_2_CLEARANCE_II}


def chain_case(
    case: Literal[1, 2, 3],
    clearance: Literal["I", "II"] = "I",
    *,
    base: ChainCVTParameters = APPENDIX_C_CONFIGURATION,
) -> ChainCVTParameters:
    """Parameters of 5.2's friction case (Table 5.3) with a clearance law (Table 5.2)."""
    if case not in _CASE_FRICTION:
        raise ParameterError(f"case = {case!r} is not one of 1, 2, 3 (Table 5.3)")
    if clearance not in _CLEARANCES:
        raise ParameterError(f"clearance = {clearance!r} is not one of 'I', 'II' (Table 5.2)")
    return replace(base, friction=_CASE_FRICTION[case], clearance=_CLEARANCES[clearance])


def chain_for_friction_model(
    friction_model: int,
    clearance: Literal["I", "II"] = "I",
    *,
    base: ChainCVTParameters = APPENDIX_C_CONFIGURATION,
) -> ChainCVTParameters:
    """Parameters for the FMU contract's ``friction_model`` number (1..4).

    The chain rig's laws of :data:`cvt_fmu.friction.FRICTION_MODEL_LAWS`: 1, 2, 3 are
    Table 5.3's cases (continuous Coulomb, boundary lubrication, Stribeck), 4 is LuGre
    (``LUGRE_DEFAULT``, a project choice: the dissertation gives no numbers).
    """
    law = law_for_friction_model(friction_model, "chain_rig")
    if clearance not in _CLEARANCES:
        raise ParameterError(f"clearance = {clearance!r} is not one of 'I', 'II' (Table 5.2)")
    return replace(base, friction=law, clearance=_CLEARANCES[clearance])


def max_time_step_s(p: ChainCVTParameters) -> float:
    """Largest step the explicit link dampers allow, with a margin of 0.8 [s].

    Two neighbouring links moving in opposition see four times a damper ``b`` on a mass
    ``m``: explicit Euler is stable for ``4 b h / m < 2``, i.e. ``h < m / (2 b)``
    (1.9e-5 s for Table 5.2's ``b3`` = 3 kN s/m on 0.1125 kg; measured: 2e-5 s diverges).
    """
    c = p.clearance
    b_max = max(c.b1_Ns_m, c.b2_Ns_m, c.b3_Ns_m)
    return 1e-4 if b_max == 0.0 else min(1e-4, 0.8 * p.link_mass_kg / (2.0 * b_max))


