"""The ports of a variator: one table for BeltCVT and ChainCVT, at every fidelity.

The reduced variators (:mod:`cvt_fmu.variator`), the detailed push belt
(:mod:`cvt_fmu.belt_variator`) and the multibody chain behind the FMU ports
(:class:`cvt_fmu.chain.ChainCVT`) all step behind these ports, so an FMU declares one set
of names, units, start values and accepted ranges whichever model its ``fidelity``
selects (docs/fmus.md, "The contract"). A model that cannot honour part of a declared
range refuses it itself, with its own message (the multibody chain above 2e5 N).
"""

from __future__ import annotations

from .dynamic import Port

__all__ = ["VARIATOR_INPUTS", "VARIATOR_OUTPUTS", "VARIATOR_OUTPUT_NAMES"]

VARIATOR_INPUTS = (
    Port("tau_in", "N.m", "torque delivered to the primary (driver) shaft", 0.0, -5000.0, 5000.0),
    Port("w_out", "rad/s", "secondary (driven) shaft speed imposed by the driveline",
         0.0, -500.0, 2000.0),
    Port("F_p", "N", "primary pulley clamping (axial) force", 0.0, 0.0, 5.0e5),
    Port("F_s", "N", "secondary pulley clamping (axial) force", 0.0, 0.0, 5.0e5),
    Port("J_in_extra", "kg.m2",
         "inertia rigidly coupled to the primary shaft upstream (engine while locked)",
         0.0, 0.0, 100.0),
)
VARIATOR_OUTPUTS = (
    Port("w_in", "rad/s", "primary shaft speed (mean over the step)"),
    Port("tau_out", "N.m", "torque delivered by the secondary shaft (mean over the step)"),
    Port("ratio", "1", "speed ratio w_in / w_out (ratio_geom when w_out is near 0)"),
    Port("ratio_geom", "1", "geometric ratio r_s / r_p"),
    Port("r_p", "m", "running radius on the primary"),
    Port("r_s", "m", "running radius on the secondary"),
    Port("slip", "1", "relative slip 1 - (w_out r_s)/(w_in r_p)"),
    Port("torque_capacity", "N.m", "primary torque before gross slip at the present clamping"),
    Port("P_loss", "W", "power lost in the variator: slip + mechanical + pump"),
    Port("efficiency", "1",
         "P_out / (P_in + kinetic energy released per second); 0 unless power flows out"),
    Port("P_slip", "W", "power lost in slip between the belt or chain and the sheaves"),
    Port("P_mech_loss", "W",
         "mechanical loss: torque- and speed-dependent (reduced), dampers (chain)"),
    Port("P_pump", "W", "hydraulic pump power for the clamping pressures (0 if not modelled)"),
    Port("P_in", "W", "power in at the primary over the step, tau_in w_in"),
    Port("P_out", "W", "power out at the secondary over the step"),
    Port("E_kin", "J", "kinetic energy of the moving parts, J_in_extra included"),
)
VARIATOR_OUTPUT_NAMES = tuple(p.name for p in VARIATOR_OUTPUTS)
