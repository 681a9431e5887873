r"""Planar multibody chain CVT: links, bolts, clearance and pulley deformation (section 3.4).

Each of the ``n`` links is a rigid body in the plane with three degrees of freedom
``(x_c, y_c, theta)`` (eq. 78). Neighbouring links are joined by force elements, linear
or the piecewise clearance law of Fig. 3.16 (Table 5.2). A link touches a pulley through
its bolt, a massless linear spring compressed by the local sheave distance (eq. 83);
the normal force follows from the axial balance of the bolt (eq. 84) and the friction
acts in the sheave plane against the relative velocity (eq. 85) with any law of
:mod:`cvt_fmu.friction`. Each pulley has a rotational degree of freedom (eq. 82), driven
by an input torque on the driver and a load torque (or an imposed speed) on the driven
pulley; the sheaves deform after Sferra (eqs. 18-20, :mod:`cvt_fmu.pulley`), and each
movable sheave either stays at the reference groove (chapter 5) or carries an axial
degree of freedom balancing the clamping force ``F_p`` / ``F_s`` against the bolt forces.

The hot loop is compiled (:mod:`cvt_fmu.chain_kernels`); this module holds the
parameters, the presets, the initial configuration (Appendix C's
``ArrangeCVTInitialPosition``), a stepper for co-simulation and the recorded run.
Choices where the dissertation is silent or inconsistent are in ``docs/chain.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Literal

import numpy as np

from . import chain_kernels as ck
from . import pulley as sferra
from .dynamic import DynamicModel
from .errors import CosimulationError, InputError, ParameterError, check_range
from .friction import (
    TABLE_5_3_CASE_1,
    TABLE_5_3_CASE_2,
    TABLE_5_3_CASE_3,
    BoundaryLubrication,
    ConstantCoulomb,
    ContinuousCoulomb,
    LuGre,
    Stribeck,
    gross_slip_mu,
    kernel_args,
    law_for_friction_model,
)
from .results import SimulationResult
from .variator_ports import VARIATOR_INPUTS, VARIATOR_OUTPUTS

__all__ = [
    "ClearanceLaw",
    "ChainCVTParameters",
    "ChainConfiguration",
    "ChainOutputs",
    "ChainStepper",
    "ChainCVT",
    "TABLE_5_2_CLEARANCE_I",
    "TABLE_5_2_CLEARANCE_II",
    "FIG_5_8_HIGH_CLEARANCE",
    "APPENDIX_C_CONFIGURATION",
    "TABLE_5_1_CHAIN",
    "CASE_LOAD_TORQUE_NM",
    "chain_case",
    "chain_for_friction_model",
    "max_time_step_s",
    "arrange_initial_position",
    "simulate_chain",
    "link_passing_frequency_Hz",
    "wrap_passages",
    "clamped_trial",
    "clamping_to_carry_N",
    "carried_excess_Nm",
    "bisect_carrying",
]

Groove = Literal["fixed", "clamped", "primary_held"]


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


# -- geometry: Appendix C's ArrangeCVTInitialPosition -------------------------------------
def _wrap_geometry(p: ChainCVTParameters) -> tuple[float, float, float, float]:
    """Strand inclination psi, strand length and the two wrap angles [rad, m, rad, rad]."""
    r1, r2, d = p.driver_radius_m, p.driven_radius_m, p.center_distance_m
    psi = math.asin((r2 - r1) / d)
    return psi, math.sqrt(d * d - (r2 - r1) ** 2), math.pi - 2 * psi, math.pi + 2 * psi


def _path_length_m(p: ChainCVTParameters) -> float:
    _, strand, wrap1, wrap2 = _wrap_geometry(p)
    return p.driver_radius_m * wrap1 + p.driven_radius_m * wrap2 + 2 * strand


FrictionLawType = ConstantCoulomb | ContinuousCoulomb | BoundaryLubrication | Stribeck | LuGre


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
    center_distance_m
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
    center_distance_m: float = 0.5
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
            "center_distance_m", self.center_distance_m,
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
        path = _path_length_m(self)
        if path < self.n_links * self.link_length_m:
            raise ParameterError(
                f"center_distance_m = {self.center_distance_m!r} m is too short: the path "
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


@dataclass(frozen=True)
class ChainConfiguration:
    """The initial configuration: links laid on the two arcs and the two free strands.

    Attributes
    ----------
    q
        Link centres and axis angles ``(x, y, theta)``, shape (n, 3) [m, m, rad].
    v
        Link velocities, shape (n, 3) [m/s, m/s, rad/s].
    pitch_m
        Path length per link (the "calculated link length"): the force elements start
        stretched by ``pitch - link_length`` (the pretension).
    entry_angle_rad
        Polar angle of each wrap's entrance, about each pulley's centre (driver, driven).
    pulley_speed_rad_s
        Initial pulley speeds (driver, driven).
    """

    q: np.ndarray
    v: np.ndarray
    pitch_m: float
    entry_angle_rad: tuple[float, float]
    pulley_speed_rad_s: tuple[float, float]


def arrange_initial_position(
    p: ChainCVTParameters, *, driver_speed_rad_s: float = 0.0
) -> ChainConfiguration:
    """Lay the links evenly along the belt path, link 0 at the driver's entrance.

    The driver turns counter-clockwise; the chain enters it from the upper strand
    (the tight side under drive torque) and leaves into the lower strand. Link centres
    sit at the reference radii (the bolts just touch), each link's axis along the path.
    With ``driver_speed_rad_s`` the links move along the path at the driver's surface
    speed and the driven pulley turns at the matching speed (no slip).
    """
    r1, r2, d = p.driver_radius_m, p.driven_radius_m, p.center_distance_m
    psi, strand, wrap1, wrap2 = _wrap_geometry(p)
    n = int(p.n_links)
    pitch = _path_length_m(p) / n
    a_in1 = 0.5 * math.pi + psi
    a_in2 = -0.5 * math.pi - psi
    exit1 = np.array([r1 * math.cos(a_in1 + wrap1), r1 * math.sin(a_in1 + wrap1)])
    exit2 = np.array([d + r2 * math.cos(a_in2 + wrap2), r2 * math.sin(a_in2 + wrap2)])
    entry1 = np.array([r1 * math.cos(a_in1), r1 * math.sin(a_in1)])
    entry2 = np.array([d + r2 * math.cos(a_in2), r2 * math.sin(a_in2)])
    lower_dir = math.atan2(*(entry2 - exit1)[::-1])
    upper_dir = math.atan2(*(entry1 - exit2)[::-1])
    seg = np.cumsum([0.0, r1 * wrap1, strand, r2 * wrap2])
    speed = driver_speed_rad_s * r1
    q = np.empty((n, 3))
    v = np.zeros((n, 3))
    for k in range(n):
        s = k * pitch
        if s < seg[1]:
            a = a_in1 + s / r1
            q[k] = (r1 * math.cos(a), r1 * math.sin(a), a + 0.5 * math.pi)
            v[k, 2] = speed / r1
        elif s < seg[2]:
            t = s - seg[1]
            q[k] = (exit1[0] + t * math.cos(lower_dir), exit1[1] + t * math.sin(lower_dir),
                    lower_dir)
        elif s < seg[3]:
            a = a_in2 + (s - seg[2]) / r2
            q[k] = (d + r2 * math.cos(a), r2 * math.sin(a), a + 0.5 * math.pi)
            v[k, 2] = speed / r2
        else:
            t = s - seg[3]
            q[k] = (exit2[0] + t * math.cos(upper_dir), exit2[1] + t * math.sin(upper_dir),
                    upper_dir)
        v[k, 0] = speed * math.cos(q[k, 2])
        v[k, 1] = speed * math.sin(q[k, 2])
    return ChainConfiguration(
        q=q, v=v, pitch_m=pitch, entry_angle_rad=(a_in1, a_in2),
        pulley_speed_rad_s=(driver_speed_rad_s, speed / r2),
    )


def _parameter_vector(p: ChainCVTParameters, cfg: ChainConfiguration, groove: Groove):
    prm = np.zeros(ck.N_PARAMS)
    prm[ck.P_MASS] = p.link_mass_kg
    prm[ck.P_J] = p.link_inertia_kgm2
    prm[ck.P_HALF_LEN] = 0.5 * p.link_length_m
    prm[ck.P_KB] = p.bolt_stiffness_N_m
    prm[ck.P_SHEAVE_MASS] = p.sheave_mass_kg
    prm[ck.P_SHEAVE_DAMP] = p.sheave_damping_Ns_m
    c = p.clearance
    prm[[ck.P_K1, ck.P_K2, ck.P_K3]] = c.k1_N_m, c.k2_N_m, c.k3_N_m
    prm[[ck.P_B1, ck.P_B2, ck.P_B3]] = c.b1_Ns_m, c.b2_Ns_m, c.b3_Ns_m
    prm[ck.P_EPS_MIN], prm[ck.P_EPS_MAX] = c.eps_min_m, c.eps_max_m
    prm[ck.P_V_REG] = p.slip_regularisation_m_s
    prm[ck.P_FIXED_GROOVE] = 1.0 if groove == "fixed" else 0.0
    pulleys = (
        (0.0, p.driver_radius_m, p.driver_inertia_kgm2),
        (p.center_distance_m, p.driven_radius_m, p.driven_inertia_kgm2),
    )
    for k, (cx, rg, jp) in enumerate(pulleys):
        base = ck.P_PULLEY0 + k * ck.P_PULLEY_STRIDE
        prm[base + ck.PP_CX] = cx
        prm[base + ck.PP_CY] = 0.0
        prm[base + ck.PP_RG] = rg
        prm[base + ck.PP_TANB] = math.tan(p.beta0_rad)
        prm[base + ck.PP_COSB] = math.cos(p.beta0_rad)
        prm[base + ck.PP_JP] = jp
        prm[base + ck.PP_ENTRY] = cfg.entry_angle_rad[k]
        prm[base + ck.PP_HELD] = 1.0 if (groove == "primary_held" and k == 0) else 0.0
    return prm


@dataclass(frozen=True)
class ChainOutputs:
    """What one :meth:`ChainStepper.advance` returns (means over the interval).

    Attributes
    ----------
    w_in_rad_s, w_out_rad_s
        Pulley speeds at the end of the interval [rad/s].
    tau_chain_in_Nm
        Chain friction torque on the driver (negative: it resists the input) [N m].
    tau_out_Nm
        Chain friction torque on the driven pulley, the torque delivered [N m].
    r_p_m, r_s_m
        Running radii: mean distance of the links in contact from each centre [m].
    F_axial_p_N, F_axial_s_N
        Axial force of the bolts on each movable sheave [N].
    opening_p_m, opening_s_m
        Axial opening of each groove from the reference [m] (end of interval).
    w_in_mean_rad_s, w_out_mean_rad_s
        Pulley speeds, means over the interval [rad/s].
    normal_moment_p_Nm
        ``sum(2 N rho)`` over the driver contacts [N m]; times mu, a torque capacity.
    P_slip_W, P_damp_W, P_sheave_damp_W
        Power dissipated by sliding at the contacts, in the link dampers, in the sheave
        dampers [W].
    P_clamp_W
        Power the clamping forces deliver to the movable sheaves [W].
    """

    w_in_rad_s: float
    w_out_rad_s: float
    tau_chain_in_Nm: float
    tau_out_Nm: float
    r_p_m: float
    r_s_m: float
    F_axial_p_N: float
    F_axial_s_N: float
    opening_p_m: float
    opening_s_m: float
    w_in_mean_rad_s: float = math.nan
    w_out_mean_rad_s: float = math.nan
    normal_moment_p_Nm: float = math.nan
    P_slip_W: float = math.nan
    P_damp_W: float = math.nan
    P_sheave_damp_W: float = math.nan
    P_clamp_W: float = math.nan


class ChainStepper:
    """The chain CVT's state and a stepper a co-simulation can call every 1-10 ms.

    Parameters
    ----------
    params
        The design.
    time_step_s
        Largest integration step [s]; an interval is cut into equal steps no longer.
    groove
        ``"fixed"``: sheaves held at the reference groove (5.2's constant-radius
        pulleys); ``"clamped"``: each movable sheave has an axial degree of freedom
        loaded by the clamping force and the bolt forces; ``"primary_held"``: the
        driver's movable sheave held at ``primary_opening_m`` (its axial force
        ``F_axial_p_N`` is then the reaction that holds it, ``F_p_N`` is ignored), the
        driven one clamped by ``F_s_N``.
    primary_opening_m
        Axial opening of the held driver groove from the reference [m] (``"primary_held"``
        only; negative closes it, raising the running radius).
    tracked_link
        Link whose CVTStat record is kept.
    initial_driver_speed_rad_s
        Start moving at this driver speed (0: from rest, as 5.2).
    """

    def __init__(
        self,
        params: ChainCVTParameters,
        *,
        time_step_s: float = 1e-5,
        groove: Groove = "fixed",
        tracked_link: int = 0,
        initial_driver_speed_rad_s: float = 0.0,
        primary_opening_m: float = 0.0,
    ) -> None:
        check_range("time_step_s", time_step_s, low=1e-8, high=max_time_step_s(params),
                    unit="s")
        if groove not in ("fixed", "clamped", "primary_held"):
            raise ParameterError(
                f"groove = {groove!r} is not one of 'fixed', 'clamped', 'primary_held'")
        check_range("primary_opening_m", primary_opening_m, low=-0.05, high=0.05, unit="m")
        if primary_opening_m != 0.0 and groove != "primary_held":
            raise ParameterError("primary_opening_m needs groove='primary_held'")
        check_range("tracked_link", tracked_link, low=0, high=params.n_links - 1)
        self.params = params
        self.time_step_s = float(time_step_s)
        self.groove = groove
        self.tracked_link = int(tracked_link)
        self.initial_driver_speed_rad_s = float(initial_driver_speed_rad_s)
        self.primary_opening_m = float(primary_opening_m)
        self.config = arrange_initial_position(
            params, driver_speed_rad_s=initial_driver_speed_rad_s
        )
        self._prm = _parameter_vector(params, self.config, groove)
        self._law_id, self._fp = kernel_args(params.friction)
        self._theta_c = (
            sferra.wedge_centre_rad(params.driver_radius_m, params.driven_radius_m),
            sferra.wedge_centre_rad(params.driven_radius_m, params.driver_radius_m),
        )
        self.reset()

    # -- state ------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial configuration (Appendix C's ArrangeCVTInitialPosition)."""
        n = self.params.n_links
        self.q = self.config.q.copy()
        self.v = self.config.v.copy()
        self.pulleys = np.zeros((2, 4))
        self.pulleys[:, ck.S_OMEGA] = self.config.pulley_speed_rad_s
        self.pulleys[0, ck.S_OPEN] = self.primary_opening_m
        self.z = np.zeros((n, 2))
        self.fr_prev = np.zeros(n)
        self.contact = np.full(n, -1, dtype=np.int64)
        self.time_s = 0.0
        self._last_tau_out = 0.0

    def get_state(self) -> np.ndarray:
        """The complete state as one float64 vector."""
        return np.concatenate(
            [self.q.ravel(), self.v.ravel(), self.pulleys.ravel(), self.z.ravel(),
             self.fr_prev, self.contact.astype(float), [self.time_s, self._last_tau_out]]
        )

    def set_state(self, state: np.ndarray) -> None:
        n = self.params.n_links
        s = np.asarray(state, dtype=float)
        sizes = [3 * n, 3 * n, 8, 2 * n, n, n, 2]
        if s.shape != (sum(sizes),):
            raise InputError(f"state has shape {s.shape}, expected ({sum(sizes)},)")
        parts = np.split(s, np.cumsum(sizes)[:-1])
        self.q = parts[0].reshape(n, 3).copy()
        self.v = parts[1].reshape(n, 3).copy()
        self.pulleys = parts[2].reshape(2, 4).copy()
        self.z = parts[3].reshape(n, 2).copy()
        self.fr_prev = parts[4].copy()
        self.contact = parts[5].astype(np.int64)
        self.time_s, self._last_tau_out = float(parts[6][0]), float(parts[6][1])

    def energy_J(self, tau_in_Nm: float = 0.0) -> float:
        """Mechanical energy of links and pulleys [J] (kinetic, element and bolt potential)."""
        return float(ck.chain_energy(self.q, self.v, self.pulleys, self._prm,
                                     self._inputs(tau_in_Nm, 0.0, None, 0.0, 0.0)))

    def kinetic_energy_J(self, J_in_extra_kgm2: float = 0.0) -> float:
        """Kinetic energy of the links, the pulleys and an inertia on the driver shaft [J]."""
        p = self.params
        links = 0.5 * p.link_mass_kg * np.sum(self.v[:, :2] ** 2) + 0.5 * (
            p.link_inertia_kgm2 * np.sum(self.v[:, 2] ** 2)
        )
        w1, w2 = self.pulleys[:, ck.S_OMEGA]
        return float(links + 0.5 * (p.driver_inertia_kgm2 + J_in_extra_kgm2) * w1 * w1
                     + 0.5 * p.driven_inertia_kgm2 * w2 * w2)

    # -- stepping ---------------------------------------------------------------------
    def _inputs(self, tau_in, tau_load, w_out, f_p, f_s, j_extra=0.0) -> np.ndarray:
        p = self.params
        u = np.zeros(ck.N_INPUTS)
        u[ck.U_J_EXTRA] = j_extra
        u[ck.U_TAU_IN] = tau_in
        u[ck.U_TAU_LOAD] = tau_load
        u[ck.U_SPEED_MODE] = 0.0 if w_out is None else 1.0
        u[ck.U_W_OUT] = 0.0 if w_out is None else w_out
        u[ck.U_F_P], u[ck.U_F_S] = f_p, f_s
        if p.pulley_deformation:
            tau_driven = tau_load if w_out is None else self._last_tau_out
            r1, r2 = p.driver_radius_m, p.driven_radius_m
            u[ck.U_DELTA1] = sferra.deformation_amplitude_rad(tau_in, r1, r2)
            u[ck.U_DELTA2] = sferra.deformation_amplitude_rad(tau_driven, r2, r1)
            u[ck.U_THETAC1], u[ck.U_THETAC2] = self._theta_c
        return u

    def _check_inputs(self, dt_s, tau_in, tau_load, w_out, f_p, f_s) -> None:
        check_range("dt_s", dt_s, low=0.0, low_inclusive=False, high=10.0, unit="s",
                    error=InputError)
        check_range("tau_in_Nm", tau_in, low=-5e3, high=5e3, unit="N.m", error=InputError)
        check_range("tau_load_Nm", tau_load, low=-5e3, high=5e3, unit="N.m", error=InputError)
        if w_out is not None:
            check_range("w_out_rad_s", w_out, low=-2e3, high=2e3, unit="rad/s",
                        error=InputError)
        check_range("F_p_N", f_p, low=0.0, high=2e5, unit="N", error=InputError)
        check_range("F_s_N", f_s, low=0.0, high=2e5, unit="N", error=InputError)

    def run_steps(
        self, n_steps: int, dt: float, u: np.ndarray, *, rec_every: int = 0,
        rec: np.ndarray | None = None, link_xy: np.ndarray | None = None, rec_start: int = 0,
    ) -> tuple[int, np.ndarray]:
        """Run the compiled loop; return (records written, accumulators)."""
        if rec is None:
            rec = np.zeros((0, ck.N_RECORD))
            link_xy = np.zeros((0, self.params.n_links, 2), dtype=np.float32)
        acc = np.zeros(ck.N_ACC)
        n_rec = ck.step_chain(
            self.q, self.v, self.pulleys, self.z, self.fr_prev, self.contact, self._prm,
            self._law_id, self._fp, u, dt, n_steps, rec_every, self.tracked_link, rec,
            link_xy, rec_start, acc,
        )
        self.time_s += n_steps * dt
        if not (np.isfinite(self.q).all() and np.isfinite(self.pulleys).all()):
            raise CosimulationError(
                f"the chain integration diverged before t = {self.time_s:.6g} s "
                f"(time step {dt:.3g} s); inputs or parameters are outside what it handles"
            )
        if acc[ck.A_STEPS] > 0:
            self._last_tau_out = acc[ck.A_TQ2] / acc[ck.A_STEPS]
        return n_rec, acc

    def advance(
        self,
        dt_s: float,
        tau_in_Nm: float,
        *,
        tau_load_Nm: float = 0.0,
        w_out_rad_s: float | None = None,
        F_p_N: float = 0.0,
        F_s_N: float = 0.0,
        J_in_extra_kgm2: float = 0.0,
    ) -> ChainOutputs:
        """Step ``dt_s`` with the inputs held; return speeds, torques, radii, axial forces.

        The driven pulley takes ``tau_load_Nm`` unless ``w_out_rad_s`` imposes its speed
        (the FMU contract's ``w_out``). ``F_p_N`` / ``F_s_N`` act with ``groove="clamped"``.
        ``J_in_extra_kgm2`` is inertia coupled to the driver shaft (an engine, locked).
        """
        self._check_inputs(dt_s, tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
        check_range("J_in_extra_kgm2", J_in_extra_kgm2, low=0.0, high=100.0, unit="kg m^2",
                    error=InputError)
        n_steps = max(1, math.ceil(dt_s / self.time_step_s - 1e-9))
        u = self._inputs(tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N, J_in_extra_kgm2)
        _, acc = self.run_steps(n_steps, dt_s / n_steps, u)
        k = acc[ck.A_STEPS]
        return ChainOutputs(
            w_in_rad_s=float(self.pulleys[0, ck.S_OMEGA]),
            w_out_rad_s=float(self.pulleys[1, ck.S_OMEGA]),
            tau_chain_in_Nm=float(acc[ck.A_TQ1] / k),
            tau_out_Nm=float(acc[ck.A_TQ2] / k),
            r_p_m=float(acc[ck.A_RUN1] / k),
            r_s_m=float(acc[ck.A_RUN2] / k),
            F_axial_p_N=float(acc[ck.A_AX1] / k),
            F_axial_s_N=float(acc[ck.A_AX2] / k),
            opening_p_m=float(self.pulleys[0, ck.S_OPEN]),
            opening_s_m=float(self.pulleys[1, ck.S_OPEN]),
            w_in_mean_rad_s=float(acc[ck.A_W1] / k),
            w_out_mean_rad_s=float(acc[ck.A_W2] / k),
            normal_moment_p_Nm=float(acc[ck.A_NRHO1] / k),
            P_slip_W=float(acc[ck.A_P_SLIP] / k),
            P_damp_W=float(acc[ck.A_P_DAMP] / k),
            P_sheave_damp_W=float(acc[ck.A_P_SHEAVE] / k),
            P_clamp_W=float(acc[ck.A_P_CLAMP] / k),
        )


# -- a recorded run -----------------------------------------------------------------------
_SIGNALS = {
    "link_distance_driver": (ck.R_DIST_DRIVER, "m"),
    "link_distance_driven": (ck.R_DIST_DRIVEN, "m"),
    "link_contact": (ck.R_CONTACT, "1"),
    "normal_force": (ck.R_NORMAL, "N"),
    "friction_radial": (ck.R_FRICTION_RADIAL, "N"),
    "friction_tangential": (ck.R_FRICTION_TANGENTIAL, "N"),
    "rel_velocity_radial": (ck.R_VEL_RADIAL, "m/s"),
    "rel_velocity_tangential": (ck.R_VEL_TANGENTIAL, "m/s"),
    "mu": (ck.R_MU, "1"),
    "slip_angle": (ck.R_SLIP_ANGLE, "rad"),
    "spring_force": (ck.R_SPRING, "N"),
    "tension": (ck.R_TENSION, "N"),
    "bolt_force": (ck.R_BOLT, "N"),
    "w_driver": (ck.R_W1, "rad/s"),
    "w_driven": (ck.R_W2, "rad/s"),
    "torque_driver": (ck.R_TQ1, "N.m"),
    "torque_driven": (ck.R_TQ2, "N.m"),
    "axial_force_driver": (ck.R_AX1, "N"),
    "axial_force_driven": (ck.R_AX2, "N"),
    "groove_opening_driver": (ck.R_OPEN1, "m"),
    "groove_opening_driven": (ck.R_OPEN2, "m"),
    "running_radius_driver": (ck.R_RUN1, "m"),
    "running_radius_driven": (ck.R_RUN2, "m"),
    "n_contact_driver": (ck.R_NCONTACT1, "1"),
    "n_contact_driven": (ck.R_NCONTACT2, "1"),
}
"""Result signal -> (record column, unit): Appendix C's CVTStat, and more."""


def simulate_chain(
    params: ChainCVTParameters,
    *,
    duration_s: float,
    tau_in_Nm: float = 200.0,
    tau_load_Nm: float = 100.0,
    w_out_rad_s: float | None = None,
    time_step_s: float = 1e-5,
    record_interval_s: float = 1e-3,
    groove: Groove = "fixed",
    F_p_N: float = 0.0,
    F_s_N: float = 0.0,
    tracked_link: int = 0,
    initial_driver_speed_rad_s: float = 0.0,
    on_progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run the chain CVT and record the tracked link, the pulleys and every link's position.

    Records are written every ``record_interval_s`` into arrays allocated once, so memory
    does not grow with the steps. Torques and axial forces are means over each record
    interval. ``on_progress(t_s)`` is called after each chunk of simulated time.

    Returns
    -------
    SimulationResult
        Signals of :data:`_SIGNALS` plus ``link_xy`` (n_records, n_links, 2) [m];
        ``meta`` holds ``pitch_m``, ``time_step_s``, ``wall_s`` and
        ``link_passing_frequency_Hz`` (over the last 0.1 s).
    """
    check_range("duration_s", duration_s, low=0.0, low_inclusive=False, high=1e4, unit="s")
    check_range("record_interval_s", record_interval_s, low=time_step_s, high=duration_s,
                unit="s")
    stepper = ChainStepper(
        params, time_step_s=time_step_s, groove=groove, tracked_link=tracked_link,
        initial_driver_speed_rad_s=initial_driver_speed_rad_s,
    )
    stepper._check_inputs(duration_s, tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
    rec_every = max(1, round(record_interval_s / time_step_s))
    dt = record_interval_s / rec_every
    n_rec = int(round(duration_s / record_interval_s))
    rec = np.full((n_rec, ck.N_RECORD), np.nan)
    link_xy = np.zeros((n_rec, params.n_links, 2), dtype=np.float32)
    records_per_chunk = max(1, int(round(0.01 / record_interval_s)))
    u = stepper._inputs(tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
    wall0 = time.perf_counter()
    done = 0
    while done < n_rec:
        k = min(records_per_chunk, n_rec - done)
        written, _ = stepper.run_steps(k * rec_every, dt, u, rec_every=rec_every, rec=rec,
                                       link_xy=link_xy, rec_start=done)
        done += written
        if w_out_rad_s is not None and params.pulley_deformation:
            u = stepper._inputs(tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
        if on_progress is not None:
            on_progress(stepper.time_s)
    wall = time.perf_counter() - wall0
    t = record_interval_s * np.arange(1, n_rec + 1)
    signals = {name: rec[:, col].copy() for name, (col, _) in _SIGNALS.items()}
    signals["link_xy"] = link_xy
    units = {name: unit for name, (_, unit) in _SIGNALS.items()}
    units["link_xy"] = "m"
    result = SimulationResult(
        time_s=t, signals=signals, units=units,
        meta={
            "pitch_m": stepper.config.pitch_m,
            "time_step_s": dt,
            "wall_s": wall,
            "duration_s": float(n_rec * record_interval_s),
            "tau_in_Nm": tau_in_Nm,
            "tau_load_Nm": tau_load_Nm,
            "groove": groove,
            "tracked_link": tracked_link,
            "driver_center_m": (0.0, 0.0),
            "driven_center_m": (params.center_distance_m, 0.0),
            "driver_radius_m": params.driver_radius_m,
            "driven_radius_m": params.driven_radius_m,
        },
    )
    result.meta["link_passing_frequency_Hz"] = link_passing_frequency_Hz(
        result, last_s=min(0.1, 0.5 * result.meta["duration_s"])
    )
    return result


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


def clamped_trial(
    params: ChainCVTParameters,
    tau_in_Nm: float,
    F_p_N: float,
    *,
    thrust_ratio: float = 1.1,
    w_out_rad_s: float = 20.0,
    duration_s: float = 0.4,
    window_s: float = 0.15,
    time_step_s: float = 1e-5,
) -> ChainOutputs:
    """Clamp both sheaves, drive the driver with ``tau_in_Nm``, impose the driven speed.

    From matching speeds at the reference radii, with ``F_s = thrust_ratio * F_p``
    (1.1 is the ratio of the two wrap angles, 3.29 / 2.99 rad: by the frictionless
    balance ``T phi = 2 F tan(beta)`` of a wrap at uniform tension, the thrust ratio that
    holds the reference ratio at zero torque), in steps of 10 ms (the driven pulley's
    Sferra widening follows the torque it delivers). Returns the means over the last
    ``window_s`` of the run: the chain carries the input torque when
    ``-tau_chain_in_Nm`` reaches ``tau_in_Nm``.
    """
    check_range("window_s", window_s, low=0.01, high=duration_s, unit="s")
    stepper = ChainStepper(
        params, time_step_s=time_step_s, groove="clamped",
        initial_driver_speed_rad_s=w_out_rad_s * params.driven_radius_m
        / params.driver_radius_m,
    )
    n_steps = max(1, round(duration_s / 0.01))
    n_window = max(1, round(window_s / 0.01))
    outs = [stepper.advance(0.01, tau_in_Nm, w_out_rad_s=w_out_rad_s, F_p_N=F_p_N,
                            F_s_N=thrust_ratio * F_p_N) for _ in range(n_steps)]
    window = outs[-n_window:]
    return ChainOutputs(**{f.name: float(np.mean([getattr(o, f.name) for o in window]))
                           for f in fields(ChainOutputs)})


def carried_excess_Nm(
    params: ChainCVTParameters, tau_in_Nm: float, F_p_N: float, *,
    fraction: float = 0.9, record: list | None = None, **trial,
) -> float:
    """How far the chain's torque on the driver exceeds ``fraction * tau_in_Nm`` [N m].

    One :func:`clamped_trial` (``trial`` passes its keywords): ``-tau_chain_in_Nm -
    fraction * tau_in_Nm`` over the trial's window; the chain carries ``tau_in_Nm`` at
    ``F_p_N`` when it is >= 0. The fraction is below 1 because the ratio is still
    drifting at the end of a short trial, which keeps the driver accelerating a little
    even when the chain holds. ``record``, if given, gets ``(tau_in_Nm, F_p_N, outputs)``
    appended.
    """
    check_range("fraction", fraction, low=0.0, high=1.0, low_inclusive=False)
    out = clamped_trial(params, tau_in_Nm, F_p_N, **trial)
    if record is not None:
        record.append((tau_in_Nm, F_p_N, out))
    return -out.tau_chain_in_Nm - fraction * tau_in_Nm


def bisect_carrying(
    excess: Callable[[float], float], x_carried: float, x_slipping: float, iterations: int,
) -> tuple[tuple[float, float | None], tuple[float, float | None]]:
    """Halve the bracket between a value that carries and one that does not.

    ``excess(x) >= 0`` means carried (:func:`carried_excess_Nm`); the ends are taken as
    given, not evaluated. Returns ``((x_carried, excess), (x_slipping, excess))`` of the
    last bracket, an excess None where that end was never evaluated.
    """
    check_range("iterations", iterations, low=0, high=60)
    carried, slipping = (x_carried, None), (x_slipping, None)
    for _ in range(int(iterations)):
        mid = 0.5 * (carried[0] + slipping[0])
        e = excess(mid)
        if e >= 0.0:
            carried = (mid, e)
        else:
            slipping = (mid, e)
    return carried, slipping


def clamping_to_carry_N(
    params: ChainCVTParameters,
    tau_in_Nm: float,
    *,
    fraction: float = 0.9,
    F_low_N: float = 1000.0,
    F_high_N: float = 16000.0,
    iterations: int = 7,
    **trial,
) -> float:
    """The smallest driver clamping force [N] at which the chain carries ``tau_in_Nm``.

    Bisects ``F_p`` between ``F_low_N`` and ``F_high_N`` (:func:`bisect_carrying`) on
    :func:`carried_excess_Nm` (``trial`` passes :func:`clamped_trial`'s keywords):
    carried when the chain's mean torque on the driver over the trial's window reaches
    ``fraction * tau_in_Nm``. Returns the upper end of the last bracket (within
    ``(F_high - F_low) / 2**iterations``).
    """
    check_range("F_low_N", F_low_N, low=0.0, high=F_high_N, unit="N")

    def excess(f_p: float) -> float:
        return carried_excess_Nm(params, tau_in_Nm, f_p, fraction=fraction, **trial)

    if excess(F_high_N) < 0.0:
        raise ParameterError(
            f"F_high_N = {F_high_N!r} N does not carry tau_in_Nm = {tau_in_Nm!r} N m"
        )
    (hi, _), _ = bisect_carrying(excess, F_high_N, F_low_N, iterations)
    return hi


class ChainCVT(DynamicModel):
    """The chain CVT behind the variator ports of the FMU contract (fmu-interface.md).

    The same ports as :mod:`cvt_fmu.variator`'s reduced models: inputs ``tau_in``,
    ``w_out``, ``F_p``, ``F_s``, ``J_in_extra``; the driven speed is imposed, the sheaves
    are clamped (``groove="clamped"``). Outputs are means over the step. ``P_slip`` is
    the power dissipated by sliding at the bolt contacts, ``P_mech_loss`` the power of
    the link and sheave dampers, ``P_pump`` is 0 (the model has no hydraulics), ``P_loss`` their
    sum; ``efficiency = P_out / (P_in + kinetic energy released per second)``, 0 unless
    power flows out. ``torque_capacity`` is ``mu(1 m/s) * sum(2 N rho)`` over the driver
    contacts, an estimate.
    """

    INPUTS = VARIATOR_INPUTS  # the FMU's ports at every fidelity (variator_ports)
    OUTPUTS = VARIATOR_OUTPUTS
    #: the largest clamping force the multibody chain takes [N]: the range its own port
    #: table declared before the ports became one table; it has not been run beyond it
    MAX_CLAMPING_FORCE_N = 2.0e5

    def __init__(self, params: ChainCVTParameters = APPENDIX_C_CONFIGURATION, *,
                 time_step_s: float = 1e-5, initial_driver_speed_rad_s: float = 0.0) -> None:
        self.stepper = ChainStepper(params, time_step_s=time_step_s, groove="clamped",
                                    initial_driver_speed_rad_s=initial_driver_speed_rad_s)
        self._mu_sat = gross_slip_mu(params.friction)
        self.reset()

    def reset(self) -> None:
        self.stepper.reset()
        p = self.stepper.params
        r_p, r_s = p.driver_radius_m, p.driven_radius_m
        w_in, w_out = self.stepper.config.pulley_speed_rad_s
        ratio_geom = r_s / r_p
        self._y = dict.fromkeys(self.output_names(), 0.0)
        self._y.update(w_in=w_in, ratio_geom=ratio_geom, r_p=r_p, r_s=r_s,
                       ratio=w_in / w_out if abs(w_out) > 1e-6 else ratio_geom,
                       E_kin=self.stepper.kinetic_energy_J())

    def advance(self, t_s: float, dt_s: float, u) -> dict[str, float]:
        x = self.check_inputs(u)
        for name in ("F_p", "F_s"):
            if x[name] > self.MAX_CLAMPING_FORCE_N:
                raise InputError(
                    f"{name} = {x[name]!r} N is above what the multibody chain takes: "
                    f"[0, {self.MAX_CLAMPING_FORCE_N:g}] N")
        e0 = self.stepper.kinetic_energy_J(x["J_in_extra"])
        out = self.stepper.advance(dt_s, x["tau_in"], w_out_rad_s=x["w_out"], F_p_N=x["F_p"],
                                   F_s_N=x["F_s"], J_in_extra_kgm2=x["J_in_extra"])
        e1 = self.stepper.kinetic_energy_J(x["J_in_extra"])
        w_in, w_out, r_p, r_s = out.w_in_mean_rad_s, x["w_out"], out.r_p_m, out.r_s_m
        ratio_geom = r_s / r_p if r_p > 0 else math.nan
        p_in, p_out = x["tau_in"] * w_in, out.tau_out_Nm * out.w_out_mean_rad_s
        supplied = p_in - (e1 - e0) / dt_s
        self._y = {
            "w_in": w_in,
            "tau_out": out.tau_out_Nm,
            "ratio": w_in / w_out if abs(w_out) > 1e-6 else ratio_geom,
            "ratio_geom": ratio_geom,
            "r_p": r_p,
            "r_s": r_s,
            "slip": 1.0 - (w_out * r_s) / (w_in * r_p) if abs(w_in * r_p) > 1e-9 else 0.0,
            "torque_capacity": self._mu_sat * out.normal_moment_p_Nm,
            "P_loss": out.P_slip_W + out.P_damp_W + out.P_sheave_damp_W,
            "efficiency": p_out / supplied if p_out > 0.0 and supplied > 0.0 else 0.0,
            "P_slip": out.P_slip_W,
            "P_mech_loss": out.P_damp_W + out.P_sheave_damp_W,
            "P_pump": 0.0,
            "P_in": p_in,
            "P_out": p_out,
            "E_kin": e1,
        }
        return dict(self._y)

    def outputs(self) -> dict[str, float]:
        return dict(self._y)

    def get_state(self) -> np.ndarray:
        return np.concatenate([self.stepper.get_state(),
                               [self._y[k] for k in self.output_names()]])

    def set_state(self, state: np.ndarray) -> None:
        n_out = len(self.OUTPUTS)
        s = np.asarray(state, dtype=float)
        self.stepper.set_state(s[:-n_out])
        self._y = dict(zip(self.output_names(), s[-n_out:].tolist(), strict=True))
