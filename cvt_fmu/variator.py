"""Reduced-order belt and chain variators for whole drive cycles (fidelity 0).

The variator is reduced to what a drive cycle needs: the primary speed (with the
primary-side inertia ``J_primary + J_in_extra``), the geometric ratio, and a
quasi-static belt (or chain) that transmits torque through the pulley contact by the
friction law of the detailed model, limited by the torque capacity of the weaker
pulley,

.. math:: T_{max} = \\frac{2 \\mu F r}{\\cos\\beta}

(the steady gross-slip limit of Srivastava's eqs. 28-29: the element slides purely
tangentially, so ``F_z = tau cos(beta) / (2 mu r)``). The ratio
moves when the primary force departs from the force that holds the present ratio at the
present torque (the thrust-ratio map), after Ide et al. (1995, 1996), no faster than the
oil flow into the filling cylinder lets the sheave move. Losses are
reported separately: slip, mechanical (torque and speed dependent) and the hydraulic
pump power for the clamping pressures.

This module is the one place the relations the controller needs live:
:func:`radii_from_ratio` (over :func:`cvt_fmu.geometry.primary_radius_m`),
:func:`clamping_force_for_torque_N`, :func:`primary_force_to_hold_N`,
:func:`shift_flow_available_m3_s` and :func:`shift_rate_limits_per_s` (range-checked
wrappers over their compiled forms in :mod:`cvt_fmu.variator_kernels`, which the
controller's step calls directly); the capacity formula is
:func:`cvt_fmu.pulley.torque_capacity_Nm`.
docs/system-model.md describes the model, its sources and its choices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar, Literal

import numpy as np

from . import friction
from . import geometry as _geo
from . import variator_kernels as _k
from .dynamic import DynamicModel, Port
from .errors import ParameterError, check_range
from .friction import gross_slip_mu
from .friction import kernels as _fk
from .variator_ports import VARIATOR_INPUTS, VARIATOR_OUTPUT_NAMES, VARIATOR_OUTPUTS

__all__ = [
    "BeltVariator",
    "ChainVariator",
    "ThrustRatioMap",
    "shipped_map",
    "MAP_NAMES",
    "traction_coefficient",
    "VariatorParameters",
    "ChainVariatorParameters",
    "COMPACT_CAR_PUSH_BELT",
    "COMPACT_CAR_CHAIN",
    "TABLE_5_4_BELT",
    "TABLE_5_1_CHAIN",
    "PRESETS",
    "preset",
    "radii_from_ratio",
    "capacity_mu",
    "gross_slip_mu",
    "thrust_ratio_literature",
    "clamping_force_for_torque_N",
    "primary_force_to_hold_N",
    "shift_flow_available_m3_s",
    "shift_rate_limits_per_s",
]


# -- friction laws used by the presets ----------------------------------------------------
PRODUCTION_TRACTION_MU = 0.09
"""Gross-slip traction coefficient of a production push belt or chain in CVT fluid.
Measured traction curves of push belts saturate near 0.09-0.10 (van der Meulen et al.
2004; Bonsen et al. 2005); 0.25 (the dissertation's level) would under-state the clamping
forces, and with them the pump losses, by a factor of 2.8."""

PRODUCTION_LAWS = tuple(
    law.with_kinetic_level(PRODUCTION_TRACTION_MU)
    for law in friction.FRICTION_MODEL_LAWS["belt_rig"]
)
"""The belt rig's law shapes for friction_model 1-4 (``friction.FRICTION_MODEL_LAWS``)
scaled to :data:`PRODUCTION_TRACTION_MU`."""


MAP_NAMES: dict[str, str] = {
    "belt": "belt",
    "chain": "chain",
    "table_5_4_belt": "belt",
    "table_5_1_chain": "chain",
}
"""Shipped map name -> the variator kind it is for (``VariatorParameters.map_name``)."""


# -- parameters -----------------------------------------------------------------------------
@dataclass(frozen=True)
class VariatorParameters:
    """Parameters of a reduced-order variator (SI units; angles in rad).

    Parameters
    ----------
    centre_distance_m
        Distance between the pulley axes [m].
    belt_length_m
        Pitch length of the belt or chain [m]; with the centre distance it fixes the
        running radii at each ratio (:func:`radii_from_ratio`).
    ratio_geom_min, ratio_geom_max
        End stops of the geometric ratio ``r_s / r_p`` (overdrive, underdrive).
    half_sheave_angle_rad
        Sheave half angle ``beta`` [rad].
    J_primary_kgm2, J_secondary_kgm2
        Pulley (and shaft) inertias [kg.m2].
    friction_model
        FMU contract number: 1 continuous Coulomb, 2 boundary lubrication, 3 Stribeck,
        4 LuGre (its steady-state curve: at 10 ms steps the bristles are in equilibrium).
    friction_laws
        The four laws the numbers pick, in contract order.
    fidelity
        0 reduced model (this module); 1 the detailed model (``cvt_fmu.belt`` /
        ``cvt_fmu.chain``), chosen by the FMU layer.
    sign_sharpness_s_m
        ``lambda`` of the smoothed sign, eq. 2 [s/m].
    shift_coefficient_per_N_rad
        Ide's constant: ``d(ratio_geom)/dt = -k |w_in| (F_p - F_p_hold)`` [1/(N.rad)].
    piston_area_primary_m2, piston_area_secondary_m2
        Hydraulic piston areas [m2]: pressure = force / area.
    leakage_conductance_m3_s_Pa
        Leakage flow per unit cylinder pressure [m3/(s.Pa)] (valve clearances, seals).
    lubrication_flow_m3_s
        Lubrication and cooling flow of the belt, pulleys and bearings [m3/s]. It leaves
        the line through the pressure regulator, so the pump delivers it at line
        pressure: over-clamping raises its cost. It gives way to the shift flow when the
        pump cannot deliver both (it does not reduce the flow available for shifting).
    pump_displacement_m3_rev
        Pump displacement [m3/rev]: the flow it can deliver is displacement x speed / 2pi.
    pump_efficiency
        Overall pump efficiency (0, 1].
    shift_flow_max_m3_s
        Largest oil flow the ratio valve passes into the filling cylinder [m3/s]. The
        flow for shifting is the pump's delivery at the primary speed less the leakage,
        at most this (:func:`shift_flow_available_m3_s`); it caps the speed at which the
        filling sheave can move, ``|dr/dt| <= Q / (2 tan(beta) A)`` (primary on an
        upshift, secondary on a downshift). Default 15 L/min, inside the 10-20 L/min a
        compact-car CVT pump delivers at speed.
    drag_torque_Nm, drag_per_speed_Nm_s_rad, torque_loss_fraction
        Mechanical loss torque on the primary: ``c0 + c_w |w| + c_T |T|`` (bearings,
        seals and churning; belt-internal losses proportional to torque).
    substeps
        Backward-Euler sub-steps per ``advance`` call (1 is stable; more is more accurate).
    map_name
        Which shipped map (``cvt_fmu/data/maps/<map_name>.npz``, :data:`MAP_NAMES`) the
        model and the controller helpers read: each is characterised for one preset's
        geometry and friction (``belt`` / ``chain`` for the compact-car units, the rig
        presets their own).
    """

    centre_distance_m: float
    belt_length_m: float
    ratio_geom_min: float
    ratio_geom_max: float
    half_sheave_angle_rad: float
    J_primary_kgm2: float
    J_secondary_kgm2: float
    piston_area_primary_m2: float
    piston_area_secondary_m2: float
    friction_model: Literal[1, 2, 3, 4] = 1
    friction_laws: tuple = PRODUCTION_LAWS
    fidelity: Literal[0, 1] = 0
    sign_sharpness_s_m: float = 1000.0
    shift_coefficient_per_N_rad: float = 8.0e-6
    leakage_conductance_m3_s_Pa: float = 1.0e-11
    lubrication_flow_m3_s: float = 3.0e-3 / 60.0
    pump_displacement_m3_rev: float = 12.0e-6
    pump_efficiency: float = 0.85
    shift_flow_max_m3_s: float = 15.0e-3 / 60.0
    drag_torque_Nm: float = 0.5
    drag_per_speed_Nm_s_rad: float = 0.001
    torque_loss_fraction: float = 0.02
    substeps: int = 1
    kind: Literal["belt", "chain"] = field(default="belt")
    map_name: str = "belt"

    def __post_init__(self) -> None:
        check_range("centre_distance_m", self.centre_distance_m, low=0.01, high=5.0, unit="m")
        check_range("ratio_geom_min", self.ratio_geom_min, low=0.05, high=1.0, unit="1")
        check_range("ratio_geom_max", self.ratio_geom_max, low=1.0, high=20.0, unit="1")
        check_range("half_sheave_angle_rad", self.half_sheave_angle_rad, low=0.01, high=0.7)
        low_l = 2.0 * self.centre_distance_m
        check_range("belt_length_m", self.belt_length_m, low=low_l, high=low_l + 10.0,
                    low_inclusive=False, unit="m")
        check_range("J_primary_kgm2", self.J_primary_kgm2, low=1e-4, high=100.0, unit="kg.m2")
        check_range("J_secondary_kgm2", self.J_secondary_kgm2, low=0.0, high=100.0, unit="kg.m2")
        for name in ("piston_area_primary_m2", "piston_area_secondary_m2"):
            check_range(name, getattr(self, name), low=1e-5, high=1.0, unit="m2")
        check_range("friction_model", self.friction_model, low=1, high=4)
        if int(self.friction_model) != self.friction_model:
            raise ParameterError(f"friction_model = {self.friction_model!r} must be 1, 2, 3 or 4")
        if len(self.friction_laws) != 4:
            raise ParameterError("friction_laws must hold four laws (friction_model 1-4)")
        if self.fidelity not in (0, 1):
            raise ParameterError(f"fidelity = {self.fidelity!r} must be 0 or 1")
        check_range("sign_sharpness_s_m", self.sign_sharpness_s_m, low=1.0, high=1e7, unit="s/m")
        check_range("shift_coefficient_per_N_rad", self.shift_coefficient_per_N_rad,
                    low=0.0, high=1e-2)
        check_range("leakage_conductance_m3_s_Pa", self.leakage_conductance_m3_s_Pa,
                    low=0.0, high=1e-8)
        check_range("lubrication_flow_m3_s", self.lubrication_flow_m3_s, low=0.0, high=0.01,
                    unit="m3/s")
        check_range("pump_displacement_m3_rev", self.pump_displacement_m3_rev, low=0.0,
                    high=1e-3, unit="m3/rev")
        check_range("pump_efficiency", self.pump_efficiency, low=0.0, high=1.0,
                    low_inclusive=False)
        check_range("shift_flow_max_m3_s", self.shift_flow_max_m3_s, low=0.0, high=0.01,
                    unit="m3/s")
        check_range("drag_torque_Nm", self.drag_torque_Nm, low=0.0, high=100.0, unit="N.m")
        check_range("drag_per_speed_Nm_s_rad", self.drag_per_speed_Nm_s_rad, low=0.0, high=1.0)
        check_range("torque_loss_fraction", self.torque_loss_fraction, low=0.0, high=0.5)
        check_range("substeps", self.substeps, low=1, high=100)
        if self.kind not in ("belt", "chain"):
            raise ParameterError(f"kind = {self.kind!r} must be 'belt' or 'chain'")
        if MAP_NAMES.get(self.map_name) != self.kind:
            valid = ", ".join(n for n, k in MAP_NAMES.items() if k == self.kind)
            raise ParameterError(f"map_name = {self.map_name!r} is not a {self.kind} map; "
                                 f"valid: {valid}")
        for ratio in (self.ratio_geom_min, self.ratio_geom_max):
            r_p, r_s = radii_from_ratio(ratio, self)
            if r_p + r_s >= self.centre_distance_m:
                raise ParameterError(
                    f"belt_length_m = {self.belt_length_m!r} m: at ratio {ratio:g} the pulleys "
                    f"(r_p = {r_p:.4f} m, r_s = {r_s:.4f} m) overlap at centre distance "
                    f"{self.centre_distance_m:g} m"
                )

    @property
    def friction_law(self):
        """The law ``friction_model`` selects."""
        return self.friction_laws[int(self.friction_model) - 1]


@dataclass(frozen=True)
class ChainVariatorParameters(VariatorParameters):
    """A chain variator: the belt's parameters plus the chain's link pitch.

    Parameters
    ----------
    link_pitch_m
        Length of one chain link [m]; the links enter the pulleys at
        ``f = r_p |w_in| / link_pitch`` (the polygonal, chordal excitation).
    """

    link_pitch_m: float = 0.0085
    kind: Literal["belt", "chain"] = field(default="chain")
    map_name: str = "chain"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("link_pitch_m", self.link_pitch_m, low=1e-3, high=0.1, unit="m")


# -- geometry -----------------------------------------------------------------------------
def radii_from_ratio(ratio_geom: float, params: VariatorParameters) -> tuple[float, float]:
    """Running radii ``(r_p_m, r_s_m)`` at geometric ratio ``r_s / r_p``.

    Solves the constant-length constraint (:func:`cvt_fmu.geometry.open_belt_length_m`)
    for ``r_p`` by Newton's method (:func:`cvt_fmu.geometry.primary_radius_m`, the solve
    the kernels compile: it converges in 3-5 iterations; ``L`` is monotone in ``r_p`` at
    fixed ratio).

    Parameters
    ----------
    ratio_geom
        ``r_s / r_p`` [1], > 0.
    params
        Supplies ``belt_length_m`` and ``centre_distance_m``.
    """
    check_range("ratio_geom", ratio_geom, low=0.0, low_inclusive=False)
    r_p = _geo.primary_radius_m(ratio_geom, params.belt_length_m, params.centre_distance_m)
    return r_p, ratio_geom * r_p


# -- torque capacity and the thrust-ratio map ----------------------------------------------
@lru_cache(maxsize=64)
def capacity_mu(law) -> float:
    """The largest friction coefficient the law reaches: the break-away (capacity) level.

    The peak of the traction curve over slip speeds up to 1 m/s, found on a fine
    logarithmic grid: mu0 for continuous Coulomb, the stiction peak for boundary
    lubrication, Stribeck and LuGre. The viscous terms (``alpha2 |v|``, ``sigma2 |v|``)
    would pass any level at tens of m/s; that rise is not holding capacity.
    """
    v = np.concatenate(([0.0], np.logspace(-7, 0, 4000)))
    return float(np.max(law.mu(v)))


def fitted_ratio_and_radius(
    ratio_geom: float, r_p_m: float, params: VariatorParameters
) -> tuple[float, float] | None:
    """A stored ``(ratio_geom, r_p)`` fitted to ``params``, or None if it already fits.

    A state taken under other parameters (the FMU rebuilds the model when one is tuned)
    keeps its ratio inside the new stops and its radii on the new belt length.
    """
    ratio = min(max(float(ratio_geom), params.ratio_geom_min), params.ratio_geom_max)
    r_p = float(r_p_m)
    length = (_geo.open_belt_length_m(r_p, ratio * r_p, params.centre_distance_m)
              if r_p > 0 else 0.0)
    if ratio != ratio_geom or abs(length - params.belt_length_m) > 1e-12 * params.belt_length_m:
        return ratio, radii_from_ratio(ratio, params)[0]
    return None


def thrust_ratio_literature(ratio_geom: float, torque_ratio: float) -> float:
    """Thrust ratio ``kappa = F_p / F_s`` that holds the ratio, from published trends.

    A relation linear in the torque ratio ``lambda = T / T_max(F_s)`` whose end points
    follow the measured trends of Ide et al. (1995) and Bonsen et al. (2005): at no load
    ``kappa`` is below 1 in underdrive, 1 at ratio 1 and above 1 in overdrive; with
    torque it rises steeply in underdrive (to about 1.8 near slip), moderately at ratio 1
    (1.45) and is nearly flat, slightly falling, in overdrive:

    ``kappa = k0 + (k1 - k0) lambda``, ``k0 = 1 - 0.15 ln(i)``, ``k1 = 1.45 + 0.45 ln(i)``.

    The coefficients are rounded readings of the published curves (within about 0.1);
    the characterisation replaces them by the detailed model where it can.
    """
    return _k.thrust_ratio_literature(ratio_geom, torque_ratio)


def clamping_force_for_torque_N(
    tau_in_Nm: float, ratio_geom: float, params: VariatorParameters
) -> float:
    """Secondary clamping force at which ``tau_in`` is just at the slip limit [N].

    ``mu`` is the gross-slip level (:func:`gross_slip_mu`), not a stiction peak: at this
    force a belt that has started to slip is still held. The secondary holds a primary
    torque ``2 mu F_s r_p / cos(beta)`` (the belt force it
    can carry, times ``r_p``); the primary, held at ``F_p = kappa F_s``, holds
    ``kappa`` times that. Where the thrust ratio at the limit is below 1 the primary is
    the weaker pulley and ``F_s`` rises by ``1 / kappa``. A controller multiplies the
    result by its safety factor. The capacity includes the shipped map's capacity factor.

    Parameters
    ----------
    tau_in_Nm
        Primary torque [N.m] (its magnitude counts).
    ratio_geom
        Present ``r_s / r_p``.
    params
        Geometry, sheave angle and friction law.
    """
    r_p, _ = radii_from_ratio(ratio_geom, params)
    return _k.clamping_force_for_torque(float(tau_in_Nm), float(ratio_geom), r_p,
                                        *_helper_arrays(params))


def primary_force_to_hold_N(
    ratio_geom: float, tau_in_Nm: float, F_s_N: float, params: VariatorParameters
) -> float:
    """Primary force that holds ``ratio_geom`` at torque ``tau_in`` and clamping ``F_s`` [N].

    ``F_p_hold = kappa(ratio, lambda) F_s`` with the thrust-ratio map and
    ``lambda = |tau_in| / T_max(F_s)`` (capped at 1: beyond it the belt slips). Both this
    and :func:`clamping_force_for_torque_N` read the shipped map of the variator's kind
    (as the models do by default), or the literature relations where there is none.
    """
    r_p, _ = radii_from_ratio(ratio_geom, params)
    return _k.primary_force_to_hold(float(ratio_geom), r_p, float(tau_in_Nm), float(F_s_N),
                                    *_helper_arrays(params))


def shift_flow_available_m3_s(
    w_pump_rad_s: float, F_p_N: float, F_s_N: float, params: VariatorParameters
) -> float:
    """Oil flow available to fill the shifting cylinder [m3/s].

    ``Q = min(Q_valve, D |w_pump| / 2 pi - G (p_p + p_s))``, floored at 0: the pump
    (displacement ``D``, driven here at the primary speed) delivers in proportion to its
    speed, the leakage (conductance ``G``) takes its share at the clamping pressures
    ``p = F / A``, and the ratio valve passes at most ``shift_flow_max_m3_s``. With the
    compact belt (12 cm3/rev, 15 L/min valve) that is about 6 L/min at 800 rpm and the
    valve's 15 L/min from about 1500 rpm up at moderate pressures.
    """
    return _k.shift_flow_available(_helper_arrays(params)[0], float(w_pump_rad_s),
                                   float(F_p_N), float(F_s_N))


def shift_rate_limits_per_s(
    ratio_geom: float, flow_m3_s: float, params: VariatorParameters
) -> tuple[float, float]:
    """Largest ``|d ratio_geom / dt|`` the oil flow allows: ``(upshift, downshift)`` [1/s].

    The filling sheave moves ``2 tan(beta)`` per unit radius, so its radius changes at
    most ``Q / (2 tan(beta) A)``: the primary's on an upshift, the secondary's on a
    downshift. Along the belt-length constraint ``dr_s/dr_p = -(pi - 2 phi)/(pi + 2 phi)``
    (``sin(phi) = (r_s - r_p)/a``), and ``di/dr_p = (r_p dr_s/dr_p - r_s) / r_p^2``.

    Parameters
    ----------
    ratio_geom
        Present ``r_s / r_p``.
    flow_m3_s
        Oil flow into the filling cylinder (:func:`shift_flow_available_m3_s`).
    params
        Geometry, sheave angle and piston areas.
    """
    r_p, _ = radii_from_ratio(ratio_geom, params)
    return _k.shift_rate_limits(float(ratio_geom), r_p, float(flow_m3_s),
                                _helper_arrays(params)[0])


@lru_cache(maxsize=8)
def _shipped_map_cached(map_name: str):
    return shipped_map(map_name)


def _map_tables(thrust_map: ThrustRatioMap | None) -> tuple:
    """``(use_map, axes, thrust-ratio table, capacity table)`` as the kernels read them;
    without a map, one-cell placeholder tables the kernels do not read."""
    if thrust_map is None:
        return False, np.array([0, 1, 2, 0, 1, 2, 0, 1, 2.0]), np.ones((2, 2, 2)), np.ones((2, 2))
    return True, thrust_map.axes, thrust_map.thrust_ratio, thrust_map.capacity_factor


@lru_cache(maxsize=16)
def _helper_arrays(params: VariatorParameters) -> tuple:
    """``(consts, use_map, axes, kap, cap)``: the arguments the controller helpers' kernels
    take after their scalars, with the shipped map of the variator's kind (or none)."""
    use_map, axes, kap, cap = _map_tables(_shipped_map_cached(params.map_name))
    return kernel_constants(params), use_map, axes, kap, cap


# -- presets -------------------------------------------------------------------------------
COMPACT_CAR_PUSH_BELT = VariatorParameters(
    centre_distance_m=0.160,
    belt_length_m=_geo.open_belt_length_m(0.0300, 0.0300 * 2.40, 0.160),
    ratio_geom_min=0.41,
    ratio_geom_max=2.40,
    half_sheave_angle_rad=math.radians(11.0),
    J_primary_kgm2=0.0145,
    J_secondary_kgm2=0.0328,
    piston_area_primary_m2=0.0125,
    piston_area_secondary_m2=0.0070,
)
"""Compact-car push-belt CVT of the Toyota K313 / Jatco CVT7-CVT8 class (1.2-1.8 l engines,
up to about 180 N.m). Ratio range 2.40-0.41 (Toyota quotes 2.386-0.411 for the K313); half
sheave angle 11 degrees (Bosch/VDT push belts); centre distance 160 mm inside the 155-170 mm
of these units; the belt length puts the primary on its smallest running radius, 30 mm, at
the underdrive stop (pitch length 652 mm, within Bosch's 600-720 mm range). Pulley
inertias as Appendix A's belt rig (0.01452 and 0.03275 kg.m2), which are those of a
production pulley pair. Piston areas of a single-piston secondary and a double-piston
primary (about 70 and 125 cm2, giving 42 kN at 6 MPa on the secondary). The numbers are
class values from published descriptions, not a drawing of one unit."""

COMPACT_CAR_CHAIN = ChainVariatorParameters(
    centre_distance_m=0.171,
    belt_length_m=_geo.open_belt_length_m(0.0330, 0.0330 * 2.40, 0.171),
    ratio_geom_min=0.40,
    ratio_geom_max=2.40,
    half_sheave_angle_rad=math.radians(11.0),
    J_primary_kgm2=0.0170,
    J_secondary_kgm2=0.0360,
    piston_area_primary_m2=0.0140,
    piston_area_secondary_m2=0.0080,
    link_pitch_m=0.0085,
)
"""Compact-car chain CVT of the Audi multitronic (01J) / Subaru Lineartronic class with a
LuK rocker-pin chain: ratio spread 6 (2.40-0.40, as LuK reports for the multitronic),
11 degree sheaves, centre distance 171 mm, smallest running radius 33 mm, link pitch
8.5 mm (LuK CL chains). Inertias and piston areas are class values (the chain units are
larger than the belt units above). Class values, not a drawing of one unit."""

TABLE_5_4_BELT = VariatorParameters(
    centre_distance_m=0.5,
    belt_length_m=_geo.open_belt_length_m(3.0 * 0.0254, 4.5 * 0.0254, 0.5),
    ratio_geom_min=0.5,
    ratio_geom_max=2.0,
    half_sheave_angle_rad=math.radians(15.0),
    J_primary_kgm2=0.01452,
    J_secondary_kgm2=0.03275,
    piston_area_primary_m2=0.0125,
    piston_area_secondary_m2=0.0070,
    friction_laws=friction.FRICTION_MODEL_LAWS["belt_rig"],
    map_name="table_5_4_belt",
)
"""The dissertation's belt rig: Table 5.4 (half sheave angle 15 degrees, centre distance
0.5 m, starting radii r/r' = 3 in / 4.5 in as Appendix A's input_data.m: the table's
"0.0118 / 0.0177 m" has the right ratio, 2/3, but not the radii), pulley inertias
0.01452 / 0.03275 kg.m2 (Appendix A) and its friction laws (mu0 = 0.25). The belt length
is the one through the starting radii. The ratio range (2.0-0.5) and the hydraulics are
not in the dissertation: project choices."""

TABLE_5_1_CHAIN = ChainVariatorParameters(
    centre_distance_m=0.5,
    belt_length_m=_geo.open_belt_length_m(0.0762, 0.1143, 0.5),
    ratio_geom_min=0.5,
    ratio_geom_max=2.0,
    half_sheave_angle_rad=math.radians(15.0),
    J_primary_kgm2=1.4516,
    J_secondary_kgm2=3.2661,
    piston_area_primary_m2=0.0125,
    piston_area_secondary_m2=0.0070,
    friction_laws=friction.FRICTION_MODEL_LAWS["chain_rig"],
    link_pitch_m=0.030035,
    drag_torque_Nm=0.0,
    drag_per_speed_Nm_s_rad=0.0,
    torque_loss_fraction=0.0,
    map_name="table_5_1_chain",
)
"""The dissertation's chain rig: Table 5.1 (half sheave angle 15 degrees, link length
0.03 m) with Appendix C's configuration (pulley radii 0.0762 / 0.1143 m, pulley inertias
1.4516 / 3.2661 kg.m2, centre distance 0.5 m; Table 5.1's 2.358 kg.m2 is neither) and
Table 5.3's friction laws. Table 5.1's 34 links of 30 mm (1.02 m) cannot wrap these
radii at 0.5 m (that needs 1.60 m): the belt length here is the geometric one, 1.60 m.
Ratio range and hydraulics are project choices. Its mechanical losses are not parameters
(all zero): its map (``table_5_1_chain``) holds the torque the multibody chain loses,
measured with the chain (docs/system-model.md)."""

PRESETS: dict[str, VariatorParameters] = {
    "COMPACT_CAR_PUSH_BELT": COMPACT_CAR_PUSH_BELT,
    "COMPACT_CAR_CHAIN": COMPACT_CAR_CHAIN,
    "TABLE_5_4_BELT": TABLE_5_4_BELT,
    "TABLE_5_1_CHAIN": TABLE_5_1_CHAIN,
}
"""Preset name -> parameters; each preset's docstring cites its source."""


def preset(name: str) -> VariatorParameters:
    """The variator preset called ``name``; lists the valid names if unknown."""
    try:
        return PRESETS[name]
    except KeyError:
        valid = ", ".join(sorted(PRESETS))
        raise ParameterError(f"unknown variator preset {name!r}; valid names: {valid}") from None


# -- the traction curve --------------------------------------------------------------------
def traction_coefficient(law, v_m_s: float, lambda_s_m: float) -> tuple[float, float]:
    """Signed coefficient ``mu(|v|) sgn_s(v)`` (eq. 2's smoothed sign) and its slope d/dv.

    The belt force on the primary is ``F_belt = 2 min(F_p, F_s) / cos(beta) * m(v)`` with
    ``v = r_p w_in - r_s w_out`` the slip speed at the pitch line: the traction curve. Its
    rise over ``|v| < b`` (continuous Coulomb) or ``1/kappa`` (boundary lubrication) is the
    micro-slip; the saturation (or the stiction peak) is gross slip. LuGre enters by its
    steady-state curve: at 10 ms steps the bristle state, with time constants
    ``g / (sigma0 |v|)`` of microseconds to milliseconds, is in equilibrium.
    """
    law_id, fp = friction.kernel_args(law)
    return _fk.signed_mu_and_slope(law_id, fp, float(v_m_s), float(lambda_s_m))


# -- the thrust-ratio map the characterisation writes ---------------------------------------
@dataclass(frozen=True, eq=False)
class ThrustRatioMap:
    """Thrust ratio and capacity factor on a grid of operating points.

    Parameters
    ----------
    ratio_geom
        Geometric ratios, uniformly spaced in ``ln(ratio)``, increasing (n_i,).
    torque_ratio
        ``lambda = |T| / T_max(F_s)``, uniformly spaced from 0 to 1 (n_l,).
    clamping_force_N
        Secondary clamping forces [N], uniformly spaced, increasing (n_f,).
    thrust_ratio
        ``kappa = F_p / F_s`` that holds the ratio, shape (n_i, n_l, n_f).
    capacity_factor
        Detailed-model torque capacity over ``2 mu F_s r_p / cos(beta)``, shape (n_i, n_f).
    source
        Where the entries come from (``"literature"``, ``"belt_steady+literature"``, ...).
    torque_loss
        Torque the variator loses on the primary beyond the preset's own mechanical
        losses, over ``T_max = c 2 mu F_s r_p / cos(beta)`` (``lambda`` units, >= 0), shape
        (n_i, n_l, n_f); None is all zeros (the preset's losses alone).

    Lookups clamp to the grid and interpolate (tri-)linearly.
    """

    ratio_geom: np.ndarray
    torque_ratio: np.ndarray
    clamping_force_N: np.ndarray
    thrust_ratio: np.ndarray
    capacity_factor: np.ndarray
    source: str = "literature"
    torque_loss: np.ndarray | None = None

    def __post_init__(self) -> None:
        ln_i = np.log(np.asarray(self.ratio_geom, dtype=float))
        lam = np.asarray(self.torque_ratio, dtype=float)
        f = np.asarray(self.clamping_force_N, dtype=float)
        kap = np.ascontiguousarray(self.thrust_ratio, dtype=float)
        cap = np.ascontiguousarray(self.capacity_factor, dtype=float)
        for name, x in (("ratio_geom", ln_i), ("torque_ratio", lam), ("clamping_force_N", f)):
            if x.ndim != 1 or x.size < 2 or not np.allclose(np.diff(x), x[1] - x[0], rtol=1e-6):
                raise ParameterError(f"map axis {name} must be uniform with >= 2 points")
        if kap.shape != (ln_i.size, lam.size, f.size) or cap.shape != (ln_i.size, f.size):
            raise ParameterError(
                f"map arrays have shapes {kap.shape}, {cap.shape}; the axes need "
                f"{(ln_i.size, lam.size, f.size)} and {(ln_i.size, f.size)}"
            )
        if not (np.all(np.isfinite(kap)) and np.all(kap > 0) and np.all(cap > 0)):
            raise ParameterError("map thrust_ratio and capacity_factor must be finite and > 0")
        loss = (np.zeros_like(kap) if self.torque_loss is None
                else np.ascontiguousarray(self.torque_loss, dtype=float))
        if loss.shape != kap.shape or not (np.all(np.isfinite(loss)) and np.all(loss >= 0)):
            raise ParameterError(f"map torque_loss must be finite, >= 0 and of shape {kap.shape}")
        object.__setattr__(self, "torque_loss", loss)
        axes = [v for x in (ln_i, lam, f) for v in (x[0], x[1] - x[0], float(x.size))]
        object.__setattr__(self, "axes", np.array(axes, dtype=float))
        object.__setattr__(self, "thrust_ratio", kap)
        object.__setattr__(self, "capacity_factor", cap)

    def kappa(self, ratio_geom: float, torque_ratio: float, F_s_N: float) -> float:
        """Thrust ratio at an operating point (trilinear, clamped to the grid)."""
        return _k.map_kappa(ratio_geom, torque_ratio, F_s_N, self.axes, self.thrust_ratio)

    def capacity(self, ratio_geom: float, F_s_N: float) -> float:
        """Capacity factor at an operating point (bilinear, clamped to the grid)."""
        return _k.map_capacity(ratio_geom, F_s_N, self.axes, self.capacity_factor)

    def loss(self, ratio_geom: float, torque_ratio: float, F_s_N: float) -> float:
        """Torque loss over ``T_max`` at an operating point (trilinear, clamped)."""
        return _k.map_kappa(ratio_geom, torque_ratio, F_s_N, self.axes, self.torque_loss)

    def to_npz(self, path) -> None:
        """Write the map as an .npz of plain arrays (read back with allow_pickle=False)."""
        np.savez(
            path, ratio_geom=self.ratio_geom, torque_ratio=self.torque_ratio,
            clamping_force_N=self.clamping_force_N, thrust_ratio=self.thrust_ratio,
            capacity_factor=self.capacity_factor, source=np.array(self.source),
            torque_loss=self.torque_loss,
        )

    @classmethod
    def from_npz(cls, path) -> ThrustRatioMap:
        """Read a map written by :meth:`to_npz` (no pickles)."""
        with np.load(path, allow_pickle=False) as d:
            return cls(
                ratio_geom=d["ratio_geom"], torque_ratio=d["torque_ratio"],
                clamping_force_N=d["clamping_force_N"], thrust_ratio=d["thrust_ratio"],
                capacity_factor=d["capacity_factor"], source=str(d["source"]),
                torque_loss=d["torque_loss"] if "torque_loss" in d.files else None,
            )


def shipped_map(map_name: str) -> ThrustRatioMap | None:
    """The map shipped as package data under ``map_name`` (a key of :data:`MAP_NAMES`:
    ``cvt_fmu/data/maps/<map_name>.npz``), or None when there is none (then the literature
    relations are used)."""
    from importlib import resources

    if map_name not in MAP_NAMES:
        raise ParameterError(f"map_name = {map_name!r}; valid: {', '.join(MAP_NAMES)}")
    path = resources.files("cvt_fmu") / "data" / "maps" / f"{map_name}.npz"
    if not path.is_file():
        return None
    with resources.as_file(path) as p:
        return ThrustRatioMap.from_npz(p)


# -- the stepping model ----------------------------------------------------------------------
_INPUTS, _OUTPUTS = VARIATOR_INPUTS, VARIATOR_OUTPUTS  # one table, every fidelity
_OUTPUT_NAMES = VARIATOR_OUTPUT_NAMES
assert len(_OUTPUT_NAMES) == _k.N_OUTPUTS


def kernel_constants(params: VariatorParameters) -> np.ndarray:
    """The parameters in the kernel's ``consts`` layout (:mod:`cvt_fmu.variator_kernels`)."""
    p = params
    c = np.zeros(_k.N_CONSTS)
    c[_k.C_J_P], c[_k.C_J_S] = p.J_primary_kgm2, p.J_secondary_kgm2
    c[_k.C_COS_BETA] = math.cos(p.half_sheave_angle_rad)
    c[_k.C_TWO_TAN_BETA] = 2.0 * math.tan(p.half_sheave_angle_rad)
    c[_k.C_K_SHIFT] = p.shift_coefficient_per_N_rad
    c[_k.C_I_MIN], c[_k.C_I_MAX] = p.ratio_geom_min, p.ratio_geom_max
    c[_k.C_LENGTH], c[_k.C_CENTRE] = p.belt_length_m, p.centre_distance_m
    c[_k.C_A_P], c[_k.C_A_S] = p.piston_area_primary_m2, p.piston_area_secondary_m2
    c[_k.C_LEAK] = p.leakage_conductance_m3_s_Pa
    c[_k.C_PUMP_PER_RAD] = p.pump_displacement_m3_rev / (2.0 * math.pi)
    c[_k.C_ETA] = p.pump_efficiency
    c[_k.C_DRAG], c[_k.C_DRAG_W] = p.drag_torque_Nm, p.drag_per_speed_Nm_s_rad
    c[_k.C_TORQUE_LOSS] = p.torque_loss_fraction
    c[_k.C_SIGN_LAMBDA] = p.sign_sharpness_s_m
    c[_k.C_MU_CAP] = capacity_mu(p.friction_law)
    c[_k.C_MU_GROSS] = gross_slip_mu(p.friction_law)
    c[_k.C_Q_VALVE] = p.shift_flow_max_m3_s
    c[_k.C_LUBE] = p.lubrication_flow_m3_s
    c[_k.C_SUBSTEPS] = p.substeps
    c[_k.C_BETA] = p.half_sheave_angle_rad
    return c


def initial_outputs(params: VariatorParameters, w_in_rad_s: float, ratio_geom: float,
                    r_p_m: float) -> dict[str, float]:
    """The outputs before the first step (both fidelities): the start speed and ratio,
    no torque, no losses, the primary's kinetic energy."""
    y = dict.fromkeys(_OUTPUT_NAMES, 0.0)
    y.update(w_in=w_in_rad_s, ratio=ratio_geom, ratio_geom=ratio_geom, r_p=r_p_m,
             r_s=ratio_geom * r_p_m, E_kin=0.5 * params.J_primary_kgm2 * w_in_rad_s**2)
    return y


class _ReducedVariator(DynamicModel):
    """Shared stepper of :class:`BeltVariator` and :class:`ChainVariator`.

    State: primary speed ``w_in`` (end of step), ``ratio_geom``, the previous secondary
    speed, the last belt torque. Each sub-step of length ``h``
    (:func:`cvt_fmu.variator_kernels.advance_kernel`):

    1. the ratio moves after Ide: ``di/dt = -k |w_in| (F_p - kappa(i, lambda) F_s)``,
       as fast as the oil flow lets the filling sheave move (the primary on an upshift,
       the secondary on a downshift: ``|dr/dt| <= Q / (2 tan(beta) A)``, ``Q`` the pump's
       delivery at the primary speed less the leakage, at most the valve's
       ``shift_flow_max_m3_s``), clamped to the end stops (no overshoot); explicit
       Euler, sub-stepped where the thrust ratio's slope in ``i`` makes Ide's law stiff;
    2. the primary speed is advanced by backward Euler (L-stable: the slip mode is
       stiff, micro-slip time constants are tens of microseconds),
       ``J (w1 - w0)/h = tau_in - T(r_p w1 - r_s w_out) - tau_mech(w1) - tau_pump``
       (``tau_mech`` the preset's ``c0 + c_w |w| + c_T |T|`` plus the map's torque loss),
       solved by a safeguarded Newton iteration; the secondary speed runs linearly
       from the previous input to the present one;
    3. the step's powers are those of the torques acting on the mean speeds, so that
       ``P_in = P_out + P_slip + P_mech_loss + P_pump + dE_kin/dt`` holds exactly.

    Inputs are not range-checked here (the FMU layer calls :meth:`check_inputs`).
    """

    INPUTS: ClassVar[tuple[Port, ...]] = _INPUTS
    OUTPUTS: ClassVar[tuple[Port, ...]] = _OUTPUTS
    KIND: ClassVar[str] = "belt"

    def __init__(
        self,
        params: VariatorParameters,
        *,
        ratio_geom_start: float | None = None,
        w_in_start_rad_s: float = 0.0,
        thrust_map: ThrustRatioMap | Literal["shipped", "literature"] = "shipped",
    ) -> None:
        if params.kind != self.KIND:
            raise ParameterError(
                f"{type(self).__name__} needs {self.KIND} parameters, got kind = {params.kind!r}"
            )
        if params.fidelity != 0:
            raise ParameterError(
                f"fidelity = {params.fidelity}: {type(self).__name__} is the reduced model "
                "(fidelity 0); fidelity 1 is the detailed model of cvt_fmu.belt / cvt_fmu.chain"
            )
        self.params = params
        start = params.ratio_geom_max if ratio_geom_start is None else ratio_geom_start
        self._ratio_start = check_range(
            "ratio_geom_start", start, low=params.ratio_geom_min, high=params.ratio_geom_max
        )
        self._w_start = check_range("w_in_start_rad_s", w_in_start_rad_s, low=-500, high=2000)
        if isinstance(thrust_map, str):
            if thrust_map not in ("shipped", "literature"):
                raise ParameterError(
                    f"thrust_map = {thrust_map!r}; valid: 'shipped', 'literature' or a map"
                )
            thrust_map = shipped_map(params.map_name) if thrust_map == "shipped" else None
        self.thrust_map = thrust_map
        use_map, axes, kap, cap = _map_tables(thrust_map)
        loss = np.zeros_like(kap) if thrust_map is None else thrust_map.torque_loss
        self._buffer = _k.pack_buffer(
            np.zeros(6), kernel_constants(params),
            friction.law_array(params.friction_law), axes, kap, cap, loss, use_map,
        )
        self._n_out = self._buffer.size - _k.N_OUTPUTS
        self.reset()

    # -- DynamicModel ------------------------------------------------------------------------
    def reset(self) -> None:
        r_p, _ = radii_from_ratio(self._ratio_start, self.params)
        self._buffer[:6] = (self._w_start, self._ratio_start, 0.0, 0.0, 0.0, r_p)
        self._y = initial_outputs(self.params, self._w_start, self._ratio_start, r_p)

    def get_state(self) -> np.ndarray:
        return self._buffer[:6].copy()

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=np.float64)
        if state.shape != (6,):
            raise ParameterError(f"variator state has 6 entries, got shape {state.shape}")
        self._buffer[:6] = state
        fitted = fitted_ratio_and_radius(state[1], state[5], self.params)
        if fitted is not None:
            self._buffer[1], self._buffer[5] = fitted

    def outputs(self) -> dict[str, float]:
        return dict(self._y)

    @property
    def w_in_end_rad_s(self) -> float:
        """Primary speed at the end of the last step (``w_in`` is the step mean) [rad/s]."""
        return float(self._buffer[0])

    def thrust_ratio(self, ratio_geom: float, torque_ratio: float, F_s_N: float) -> float:
        """``kappa`` the model uses: its map if it has one, else the literature relation."""
        if self.thrust_map is None:
            return thrust_ratio_literature(ratio_geom, torque_ratio)
        return self.thrust_map.kappa(ratio_geom, torque_ratio, F_s_N)

    def advance(self, t_s: float, dt_s: float, u: Mapping[str, float]) -> dict[str, float]:
        buf = self._buffer
        _advance_buffer(buf, u["tau_in"], u["w_out"], u["F_p"], u["F_s"], u["J_in_extra"], dt_s)
        y = dict(zip(_OUTPUT_NAMES, buf[self._n_out:].tolist()))  # noqa: B905 (16 == 16)
        self._y = y
        return y


_advance_buffer = _k.advance_buffer


class BeltVariator(_ReducedVariator):
    """Reduced-order push-belt variator (fidelity 0 of BeltCVT.fmu).

    ``BeltVariator(COMPACT_CAR_PUSH_BELT)``; the step is described in
    :class:`_ReducedVariator` and docs/system-model.md.
    """

    KIND: ClassVar[str] = "belt"


class ChainVariator(_ReducedVariator):
    """Reduced-order chain variator (fidelity 0 of ChainCVT.fmu).

    The chain's polygonal action enters at the link-passing frequency
    ``r_p |w_in| / link_pitch`` (1-3 kHz in a car): far above what a 10 ms step
    resolves, so its torque ripple averages out of the step-mean outputs;
    :meth:`link_passing_frequency_Hz` reports the frequency.
    """

    KIND: ClassVar[str] = "chain"

    def link_passing_frequency_Hz(self) -> float:
        """Frequency at which links enter the primary pulley at the last step [Hz]."""
        return abs(self._y["w_in"]) * self._y["r_p"] / self.params.link_pitch_m
