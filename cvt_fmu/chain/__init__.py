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

One job per module:

* :mod:`~cvt_fmu.chain.params`: the design, the clearance law, the presets and 5.2's cases;
* :mod:`~cvt_fmu.chain.layout`: the open path and the initial layout (Appendix C's
  ``ArrangeCVTInitialPosition``);
* :mod:`~cvt_fmu.chain.packing`: parameters and inputs into the compiled step's arrays;
* :mod:`~cvt_fmu.chain.kernels`: the compiled step (``numba.njit(cache=True)``);
* :mod:`~cvt_fmu.chain.stepper`: the state and a stepper for co-simulation;
* :mod:`~cvt_fmu.chain.run`: the recorded run;
* :mod:`~cvt_fmu.chain.signals`: link passing, spectra, wrap passages of a recorded run;
* :mod:`~cvt_fmu.chain.rig`: clamped trials and the torque the chain carries, also on a
  variator preset's radii (the capacity entries of :mod:`cvt_fmu.characterize`'s maps);
* :mod:`~cvt_fmu.chain.thrust`: the thrust ratio by Ide's method (zero shift rate; not
  imported with the package, which then needs no SciPy: ``cvt_fmu.chain.thrust``);
* :mod:`~cvt_fmu.chain.variator`: :class:`ChainCVT`, the chain behind the variator ports.

The public names of every module but ``thrust`` are re-exported here (``from
cvt_fmu.chain import X``). Choices where the dissertation is silent or inconsistent are
in ``docs/chain.md``.
"""

from .layout import ChainConfiguration, arrange_initial_position
from .params import (
    APPENDIX_C_CONFIGURATION,
    CASE_LOAD_TORQUE_NM,
    FIG_5_8_HIGH_CLEARANCE,
    TABLE_5_1_CHAIN,
    TABLE_5_2_CLEARANCE_I,
    TABLE_5_2_CLEARANCE_II,
    ChainCVTParameters,
    ClearanceLaw,
    FrictionLawType,
    Groove,
    chain_case,
    chain_for_friction_model,
    max_time_step_s,
)
from .rig import (
    bisect_carrying,
    carried_excess_Nm,
    chain_carried_torque_Nm,
    chain_rig_layout,
    clamped_trial,
    clamping_to_carry_N,
    rig_formula_Nm,
)
from .run import simulate_chain
from .signals import driven_torque_spectrum, link_passing_frequency_Hz, wrap_passages
from .stepper import ChainOutputs, ChainStepper
from .variator import ChainCVT

__all__ = [
    "ClearanceLaw",
    "ChainCVTParameters",
    "ChainConfiguration",
    "ChainOutputs",
    "ChainStepper",
    "ChainCVT",
    "FrictionLawType",
    "Groove",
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
    "driven_torque_spectrum",
    "wrap_passages",
    "clamped_trial",
    "clamping_to_carry_N",
    "carried_excess_Nm",
    "bisect_carrying",
    "chain_rig_layout",
    "rig_formula_Nm",
    "chain_carried_torque_Nm",
]
