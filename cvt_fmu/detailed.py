"""Fidelity 1 of BeltCVT and ChainCVT: the detailed variator for the FMU's parameters.

:func:`detailed_variator` is what the FMU layer calls (``fmu_build.adapter``) when
``fidelity = 1``; it returns a :class:`cvt_fmu.dynamic.DynamicModel` with the variator
ports of :mod:`cvt_fmu.variator`.

* belt: :class:`cvt_fmu.belt_variator.DetailedBeltVariator`, the wrap resolved along its
  angle; every field of :class:`~cvt_fmu.variator.VariatorParameters` reaches it.
* chain: :class:`cvt_fmu.chain.ChainCVT`, the dissertation's multibody chain (Appendix C's
  rig). Its link count and pitch fix its geometry, so the FMU's geometry does not reach it;
  :data:`CHAIN_PARAMETERS_USED` and :data:`CHAIN_PARAMETERS_NOT_USED` say which fields do
  and which do not, and :func:`detailed_chain_parameters` refuses the combinations the rig
  cannot honour. docs/fidelity.md gives the reasons and the measured costs.
"""

from __future__ import annotations

import math
from dataclasses import replace

from .belt_variator import DetailedBeltVariator
from .chain import APPENDIX_C_CONFIGURATION, ChainCVT, ChainCVTParameters, chain_for_friction_model
from .dynamic import DynamicModel
from .errors import ParameterError
from .variator import VariatorParameters

__all__ = [
    "detailed_variator",
    "detailed_chain_parameters",
    "CHAIN_PARAMETERS_USED",
    "CHAIN_PARAMETERS_NOT_USED",
]

CHAIN_PARAMETERS_USED = (
    "friction_model",
    "friction_laws",
    "half_sheave_angle_rad",
    "J_primary_kgm2",
    "J_secondary_kgm2",
)
"""ChainCVT FMU parameters that reach the multibody chain: the friction law the FMU
selects (``friction_laws[friction_model]``, Table 5.3's laws in the TABLE_5_1_CHAIN
preset, as :func:`cvt_fmu.chain.chain_for_friction_model`), the sheave half angle and the
pulley inertias."""

CHAIN_PARAMETERS_NOT_USED = (
    "centre_distance_m",
    "belt_length_m",
    "link_pitch_m",
    "ratio_geom_min",
    "ratio_geom_max",
    "shift_coefficient_per_N_rad",
    "shift_flow_max_m3_s",
    "sign_sharpness_s_m",
    "piston_area_primary_m2",
    "piston_area_secondary_m2",
    "leakage_conductance_m3_s_Pa",
    "lubrication_flow_m3_s",
    "pump_displacement_m3_rev",
    "pump_efficiency",
    "drag_torque_Nm",
    "drag_per_speed_Nm_s_rad",
    "torque_loss_fraction",
    "substeps",
    "map_name",
)
"""Fields the multibody chain does not take: its geometry is Appendix C's (34 links of
30.035 mm on 76.2 / 114.3 mm reference radii at 0.5 m; the ratio follows from the link
positions, not from Ide's law and the valve's flow), it has no hydraulics (``P_pump`` =
0) and its mechanical losses are its own link and sheave dampers; it steps at 10 us
whatever ``substeps`` is; it reads no map (it is what the maps are made from)."""


def _rig_ratio(base: ChainCVTParameters) -> float:
    return base.driven_radius_m / base.driver_radius_m


def detailed_chain_parameters(
    params: VariatorParameters, *, base: ChainCVTParameters = APPENDIX_C_CONFIGURATION
) -> ChainCVTParameters:
    """The multibody chain's parameters for a ChainCVT FMU's parameters.

    Parameters
    ----------
    params
        The FMU's chain parameters (``kind = "chain"``).
    base
        The rig whose geometry, links and clearance law are kept (Appendix C).

    Raises
    ------
    ParameterError
        Naming the FMU parameter, when the ratio range excludes the rig's reference
        ratio (the chain would run outside the FMU's declared end stops) or when
        ``J_secondary_kgm2`` is 0 (the multibody driven pulley needs an inertia).
    """
    if params.kind != "chain":
        raise ParameterError(f"kind = {params.kind!r}: the detailed chain needs chain parameters")
    ratio = _rig_ratio(base)
    if not params.ratio_geom_min <= ratio <= params.ratio_geom_max:
        raise ParameterError(
            f"ratio_geom_min, ratio_geom_max = {params.ratio_geom_min:g}, "
            f"{params.ratio_geom_max:g}: the detailed chain (fidelity 1) runs Appendix C's rig "
            f"at ratio {ratio:g} (its link count fixes the geometry); accepted: a range "
            f"containing {ratio:g}"
        )
    if params.J_secondary_kgm2 <= 0.0:
        raise ParameterError(
            f"J_secondary_kgm2 = {params.J_secondary_kgm2!r}: the detailed chain's driven "
            "pulley needs an inertia; accepted: > 0 kg.m2"
        )
    rig = chain_for_friction_model(int(params.friction_model), base=base)
    return replace(
        rig,
        friction=params.friction_law,
        half_sheave_angle_deg=math.degrees(params.half_sheave_angle_rad),
        driver_inertia_kgm2=params.J_primary_kgm2,
        driven_inertia_kgm2=params.J_secondary_kgm2,
    )


def detailed_variator(params: VariatorParameters) -> DynamicModel:
    """The detailed (fidelity 1) variator for a BeltCVT or ChainCVT FMU's parameters.

    Parameters
    ----------
    params
        :class:`~cvt_fmu.variator.VariatorParameters` (``kind = "belt"``) or
        :class:`~cvt_fmu.variator.ChainVariatorParameters` (``kind = "chain"``) with
        ``fidelity = 1``.

    Returns
    -------
    DynamicModel
        :class:`~cvt_fmu.belt_variator.DetailedBeltVariator` or
        :class:`~cvt_fmu.chain.ChainCVT`, with the variator's ports.
    """
    if params.fidelity != 1:
        raise ParameterError(
            f"fidelity = {params.fidelity!r}: detailed_variator builds fidelity 1 only "
            "(fidelity 0 is cvt_fmu.variator.BeltVariator / ChainVariator)"
        )
    if params.kind == "belt":
        return DetailedBeltVariator(params)
    if params.kind == "chain":
        return ChainCVT(detailed_chain_parameters(params))
    raise ParameterError(f"kind = {params.kind!r} must be 'belt' or 'chain'")
