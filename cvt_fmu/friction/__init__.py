"""Friction laws between belt/chain and pulley (Srivastava 2006, sections 3.5 and 4.1).

Each law exists once readable and once compiled, and is packed for the kernels in one
place:

:mod:`~cvt_fmu.friction.laws`
    the laws as frozen dataclasses evaluated with numpy (``law.mu(v)``,
    ``law.dmu_dv(v)``), eq. 2's smoothed sign, and the two named levels
    :func:`gross_slip_mu` and :func:`kinetic_limit_mu`;
:mod:`~cvt_fmu.friction.presets`
    the dissertation's parameter sets (:data:`PRESETS`);
:mod:`~cvt_fmu.friction.ids`
    the one id table: law names, kernel ids (``LAW_*``), parameter slots, and the FMU
    contract's ``friction_model`` number (1 continuous Coulomb, 2 boundary lubrication,
    3 Stribeck, 4 LuGre: the kernel id) with the law it picks on each rig
    (:data:`FRICTION_MODEL_LAWS`);
:mod:`~cvt_fmu.friction.packing`
    :func:`kernel_args`: a law -> ``(law_id, parameter array)``;
:mod:`~cvt_fmu.friction.kernels`
    the compiled (numba) evaluator every model's kernels call.

Everything public is re-exported here: ``from cvt_fmu.friction import ...``.
"""

from .ids import (
    FRICTION_LAWS,
    FRICTION_MODEL_IDS,
    FRICTION_MODEL_LAWS,
    LAW_BOUNDARY_LUBRICATION,
    LAW_CONSTANT_COULOMB,
    LAW_CONTINUOUS_COULOMB,
    LAW_KINDS,
    LAW_LUGRE,
    LAW_STRIBECK,
    LawKind,
    friction_law,
    law_for_friction_model,
    law_kind,
)
from .laws import (
    GROSS_SLIP_SPEED_M_S,
    KINETIC_LIMIT_SPEED_M_S,
    BoundaryLubrication,
    ConstantCoulomb,
    ContinuousCoulomb,
    FrictionLaw,
    LuGre,
    Stribeck,
    gross_slip_mu,
    kinetic_limit_mu,
    signed_mu,
    signed_mu_derivative,
    smooth_sign,
    smooth_sign_derivative,
)
from .packing import LAW_ARRAY_SIZE, kernel_args, law_array
from .presets import (
    APPENDIX_A_BAND_ELEMENT_MODELS_1_2,
    APPENDIX_A_BELT_MODEL_1,
    APPENDIX_A_BELT_MODEL_2,
    APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT,
    APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY,
    CHAPTER_4_CASE_1,
    CHAPTER_4_CASE_2,
    FIG_3_13_EXAMPLE,
    LUGRE_DEFAULT,
    PRESETS,
    TABLE_5_3_CASE_1,
    TABLE_5_3_CASE_2,
    TABLE_5_3_CASE_3,
    preset,
)

__all__ = [
    "FrictionLaw",
    "ConstantCoulomb",
    "ContinuousCoulomb",
    "BoundaryLubrication",
    "Stribeck",
    "LuGre",
    "smooth_sign",
    "smooth_sign_derivative",
    "signed_mu",
    "signed_mu_derivative",
    "GROSS_SLIP_SPEED_M_S",
    "gross_slip_mu",
    "KINETIC_LIMIT_SPEED_M_S",
    "kinetic_limit_mu",
    "LAW_CONSTANT_COULOMB",
    "LAW_CONTINUOUS_COULOMB",
    "LAW_BOUNDARY_LUBRICATION",
    "LAW_STRIBECK",
    "LAW_LUGRE",
    "LawKind",
    "LAW_KINDS",
    "law_kind",
    "FRICTION_LAWS",
    "FRICTION_MODEL_IDS",
    "FRICTION_MODEL_LAWS",
    "friction_law",
    "law_for_friction_model",
    "LAW_ARRAY_SIZE",
    "kernel_args",
    "law_array",
    "PRESETS",
    "preset",
    "TABLE_5_3_CASE_1",
    "TABLE_5_3_CASE_2",
    "TABLE_5_3_CASE_3",
    "FIG_3_13_EXAMPLE",
    "APPENDIX_A_BELT_MODEL_1",
    "APPENDIX_A_BELT_MODEL_2",
    "APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY",
    "APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT",
    "APPENDIX_A_BAND_ELEMENT_MODELS_1_2",
    "CHAPTER_4_CASE_1",
    "CHAPTER_4_CASE_2",
    "LUGRE_DEFAULT",
]
