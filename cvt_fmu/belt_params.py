"""Parameters, inlet conditions and presets of the transient metal V-belt CVT (3.2, 3.3).

Three frozen dataclasses keep apart what the dissertation's ``input_data.m`` and
``design_variables.m`` mix. The dissertation's driver and driven pulleys are the primary
and the secondary here (suffixes ``_p`` and ``_s``, as in the reduced variators and the
FMU ports); its primed quantities (``r'``, ``T'``) are the secondary's.

:class:`BeltCvtParameters`
    geometry, masses, loading (scenario (b) of 3.2.5) and the deformation setting;
:class:`BeltInitialConditions`
    the element's (and band pack's) kinematic state at the two inlets, plus the
    starting values of the integrated normal forces ``N`` and ``F``;
:class:`InletForces`
    the four inlet forces the genetic algorithm of Appendix B chose (``T``, ``Q`` on
    the primary, ``T'``, ``Q'`` on the secondary): the unknowns of the inlet problem.

Presets are named after their source (Appendix A, Table 5.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .errors import check_range

__all__ = [
    "INCH_M",
    "BeltCvtParameters",
    "BeltInitialConditions",
    "InletForces",
    "APPENDIX_A_INPUT_DATA",
    "APPENDIX_A_INITIAL_CONDITIONS",
    "DESIGN_VARIABLES_M",
    "TABLE_5_4_BELT",
]

INCH_M = 0.0254
"""One inch in metres (input_data.m's ``in2m``)."""

Deformation = Literal["sferra_rate", "sferra", "off"]


@dataclass(frozen=True)
class BeltCvtParameters:
    """Belt CVT geometry, masses and loading.

    Parameters
    ----------
    primary_speed_rad_s
        Constant speed of the primary (driver) pulley [rad/s] (loading scenario (b)),
        > 0.
    input_torque_Nm
        Torque on the primary pulley [N.m], >= 0.
    load_torque_Nm
        Resisting torque on the secondary (driven) pulley [N.m], >= 0.
    centre_distance_m
        Pulley centre distance ``d`` [m], > 0.
    half_sheave_angle_rad
        Half-sheave angle ``beta0`` of the undeformed groove [rad], in (0, pi/4].
    band_density_kg_m, element_density_kg_m
        Linear mass densities ``sigma_b``, ``sigma_e`` [kg/m], > 0.
    J_primary_kgm2, J_secondary_kgm2
        Pulley inertias [kg m^2], > 0. The primary's is unused in scenario (b): its
        speed is held.
    deformation
        ``"sferra_rate"``: ``Delta`` starts at ``delta_init_rad`` and follows the time
        rate of eq. 20 (Appendix A's "time-rates of bending-model parameters");
        ``"sferra"``: ``Delta`` from eq. 20 itself; ``"off"``: rigid sheaves.
    delta_init_rad
        Starting groove-angle amplitude (``del_sheave_init``) [rad], in [0, 0.05].
    min_radius_m, max_radius_m
        The groove's usable radii [m]: an element leaving them ends the run as failed.
    unilateral_forces
        False (default): eqs. 32-38 and 50-52 as printed, in which nothing keeps the band
        tension ``T`` and the element compression ``Q`` from changing sign. True: the
        assumption of 3.2.2 / 3.3.1 that "the band pack can only sustain tensile forces,
        whereas a belt element can only undergo compression" is enforced: a falling
        ``T`` or ``Q`` stops at zero (gaps open: the inactive arc), docs/belt.md.
    tangential_rates
        ``"printed"`` (default): ``T_dot``, ``Q_dot`` as eqs. 32a, 33a, 35a, 36a, 50, 52
        print them. ``"material"``: their negatives, the rates an element moving forward
        sees if the differentials ``dT``, ``dQ`` of eqs. 12 and 14 are taken from the
        front to the rear of the segment, as the signs of the net forces there require
        (docs/belt.md, "the sign of the tangential rates"). An experiment, not a fix:
        with Appendix A's inputs the secondary radius then leaves the groove.
    """

    primary_speed_rad_s: float = 2000.0 * math.pi / 30.0
    input_torque_Nm: float = 200.0
    load_torque_Nm: float = 100.0
    centre_distance_m: float = 0.5
    half_sheave_angle_rad: float = math.radians(15.0)
    band_density_kg_m: float = 1.5
    element_density_kg_m: float = 2.0
    J_primary_kgm2: float = 0.01452
    J_secondary_kgm2: float = 0.03275
    deformation: Deformation = "sferra_rate"
    delta_init_rad: float = 0.001
    min_radius_m: float = 0.02
    max_radius_m: float = 0.2
    unilateral_forces: bool = False
    tangential_rates: Literal["printed", "material"] = "printed"

    def __post_init__(self) -> None:
        check_range("primary_speed_rad_s", self.primary_speed_rad_s, low=0.0,
                    low_inclusive=False, high=2000.0, unit="rad/s")
        check_range("input_torque_Nm", self.input_torque_Nm, low=0.0, high=5000.0, unit="N.m")
        check_range("load_torque_Nm", self.load_torque_Nm, low=0.0, high=5000.0, unit="N.m")
        check_range("centre_distance_m", self.centre_distance_m, low=0.0,
                    low_inclusive=False, high=5.0, unit="m")
        check_range("half_sheave_angle_rad", self.half_sheave_angle_rad, low=0.0,
                    low_inclusive=False, high=math.pi / 4, unit="rad")
        for name in ("band_density_kg_m", "element_density_kg_m"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, high=100.0,
                        unit="kg/m")
        for name in ("J_primary_kgm2", "J_secondary_kgm2"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, high=100.0,
                        unit="kg m^2")
        if self.deformation not in ("sferra_rate", "sferra", "off"):
            from .errors import ParameterError

            raise ParameterError(
                f"deformation = {self.deformation!r}; valid: 'sferra_rate', 'sferra', 'off'"
            )
        if self.tangential_rates not in ("printed", "material"):
            from .errors import ParameterError

            raise ParameterError(
                f"tangential_rates = {self.tangential_rates!r}; valid: 'printed', 'material'"
            )
        check_range("delta_init_rad", self.delta_init_rad, low=0.0, high=0.05, unit="rad")
        check_range("min_radius_m", self.min_radius_m, low=0.0, low_inclusive=False,
                    high=self.max_radius_m, high_inclusive=False, unit="m")
        check_range("max_radius_m", self.max_radius_m, low=0.0, low_inclusive=False,
                    high=self.centre_distance_m, unit="m")


@dataclass(frozen=True)
class BeltInitialConditions:
    """Kinematic state of the tracked element and band pack at the two inlets.

    Angular speeds are given as fractions of the pulley speed, as input_data.m does
    (``theta_dot_init = 0.99 * pulley_dot_init``). The secondary starts at
    ``omega r / r'`` (no slip). The secondary's radial rate and the band radial rates
    are not free: the belt-length constraint (eq. 31) and the holonomic constraint
    (eq. 47) set them, so input_data.m's ``r_dot2_init`` and ``r1_dot_init`` are not
    fields here (docs/belt.md).

    Parameters
    ----------
    r_p_m, r_s_m
        Element pitch radii ``r``, ``r'`` on the rigid primary and secondary sheaves [m],
        > 0.
    r_p_dot_m_s
        Radial speed of the element on the primary [m/s].
    band_r_p_m, band_r_s_m
        Band-pack radii (model 3) [m], > 0.
    theta_p_rad, theta_s_rad, gamma_p_rad, gamma_s_rad
        Element and band angular positions from the inlets [rad], >= 0.
    theta_dot_ratio, gamma_dot_ratio
        Element and band angular speed over pulley speed at both inlets [-], (0, 2).
    normal_force_p_N, band_normal_force_p_N
        Starting ``N``, ``F`` on the primary [N], >= 0.
    normal_force_s_N, band_normal_force_s_N
        Starting ``N'``, ``F'`` on the secondary [N], >= 0.
    """

    r_p_m: float = 3.0 * INCH_M
    r_s_m: float = 4.5 * INCH_M
    r_p_dot_m_s: float = -0.001
    band_r_p_m: float = 3.05 * INCH_M
    band_r_s_m: float = 4.55 * INCH_M
    theta_p_rad: float = 0.0001
    theta_s_rad: float = 0.0001
    gamma_p_rad: float = 0.00005
    gamma_s_rad: float = 0.00005
    theta_dot_ratio: float = 0.99
    gamma_dot_ratio: float = 0.985
    normal_force_p_N: float = 1000.0
    band_normal_force_p_N: float = 1000.0
    normal_force_s_N: float = 2750.0
    band_normal_force_s_N: float = 2250.0

    def __post_init__(self) -> None:
        for name in ("r_p_m", "r_s_m", "band_r_p_m", "band_r_s_m"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, high=1.0,
                        unit="m")
        check_range("r_p_dot_m_s", self.r_p_dot_m_s, low=-10.0, high=10.0, unit="m/s")
        for name in ("theta_p_rad", "theta_s_rad", "gamma_p_rad", "gamma_s_rad"):
            check_range(name, getattr(self, name), low=0.0, high=0.5, unit="rad")
        for name in ("theta_dot_ratio", "gamma_dot_ratio"):
            check_range(name, getattr(self, name), low=0.0, low_inclusive=False, high=2.0)
        for name in ("normal_force_p_N", "band_normal_force_p_N", "normal_force_s_N",
                     "band_normal_force_s_N"):
            check_range(name, getattr(self, name), low=0.0, high=1e6, unit="N")


@dataclass(frozen=True)
class InletForces:
    """Band tension and element compression at the primary and secondary inlets [N].

    Parameters
    ----------
    tension_p_N, compression_p_N
        ``T`` and ``Q`` at the primary inlet [N], in [0, 1e5].
    tension_s_N, compression_s_N
        ``T'`` and ``Q'`` at the secondary inlet [N], in [0, 1e5].
    """

    tension_p_N: float
    compression_p_N: float
    tension_s_N: float
    compression_s_N: float

    def __post_init__(self) -> None:
        for name in ("tension_p_N", "compression_p_N", "tension_s_N", "compression_s_N"):
            check_range(name, getattr(self, name), low=0.0, high=1e5, unit="N")

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.tension_p_N, self.compression_p_N, self.tension_s_N, self.compression_s_N)


APPENDIX_A_INPUT_DATA = BeltCvtParameters()
"""Appendix A, input_data.m: 2000 rpm, 200 N.m in, 100 N.m load, d = 0.5 m,
half sheave 15 deg, sigma_b = 1.5 kg/m, sigma_e = 2.0 kg/m, inertias 0.01452 and
0.03275 kg m^2, del_sheave_init = 0.001."""

APPENDIX_A_INITIAL_CONDITIONS = BeltInitialConditions()
"""Appendix A, input_data.m: r = 3 in, r' = 4.5 in, band radii 3.05 in and 4.55 in,
r_dot = -0.001 m/s, theta = 1e-4, gamma = 5e-5 rad, theta_dot = 0.99 omega,
gamma_dot = 0.985 omega, N = F = 1000 N (driver), N' = 2750 N, F' = 2250 N (driven)."""

DESIGN_VARIABLES_M = InletForces(
    tension_p_N=2019.0, compression_p_N=1461.0, tension_s_N=578.0, compression_s_N=802.0
)
"""Appendix A, design_variables.m (found by the GA of Appendix B): T = 2019 N,
Q = 1461 N, Q' = 802 N, T' = 578 N."""

TABLE_5_4_BELT = APPENDIX_A_INPUT_DATA
"""Table 5.4: beta0 = 15 deg, sigma_b = 1.5, sigma_e = 2 kg/m, d = 0.5 m, mu = 0.25.
Its starting radii 0.0118 / 0.0177 m have input_data.m's ratio 2/3 but are not its
3 in / 4.5 in: the run uses input_data.m's radii (docs/belt.md)."""
