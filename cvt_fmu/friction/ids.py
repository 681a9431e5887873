"""The one id table of the friction laws: names, kernel ids, parameter slots, contract numbers.

Inside numba a law cannot be a dataclass: it travels as an integer id and a float
parameter array (:func:`cvt_fmu.friction.packing.kernel_args`), which
:mod:`cvt_fmu.friction.kernels` evaluates. This module defines, once:

- the kernel id of every law kind (``LAW_*``), the same in every model's kernels;
- the fields of each law packed into its parameter array, in slot order
  (:data:`LAW_KINDS`);
- the FMU contract's ``friction_model`` number. It *is* the kernel id of the law kind it
  picks (1 continuous Coulomb, 2 boundary lubrication, 3 Stribeck, 4 LuGre); constant
  Coulomb, id 0, is the oscillator's and the belt band's law and has no contract number
  (:data:`FRICTION_MODEL_IDS`);
- the parameter set each number picks on the dissertation's two rigs
  (:data:`FRICTION_MODEL_LAWS`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError
from .laws import BoundaryLubrication, ConstantCoulomb, ContinuousCoulomb, LuGre, Stribeck
from .presets import (
    APPENDIX_A_BELT_MODEL_1,
    APPENDIX_A_BELT_MODEL_2,
    LUGRE_DEFAULT,
    TABLE_5_3_CASE_1,
    TABLE_5_3_CASE_2,
    TABLE_5_3_CASE_3,
)

__all__ = [
    "LAW_CONSTANT_COULOMB",
    "LAW_CONTINUOUS_COULOMB",
    "LAW_BOUNDARY_LUBRICATION",
    "LAW_STRIBECK",
    "LAW_LUGRE",
    "LUGRE_SIGMA0",
    "LUGRE_SIGMA1",
    "LUGRE_SIGMA2",
    "LawKind",
    "LAW_KINDS",
    "N_PARAMETERS_MAX",
    "FRICTION_LAWS",
    "FRICTION_MODEL_IDS",
    "FRICTION_MODEL_LAWS",
    "law_kind",
    "friction_law",
    "law_for_friction_model",
]

# -- kernel ids: plain module integers, which numba compiles in as constants -------------
LAW_CONSTANT_COULOMB = 0
LAW_CONTINUOUS_COULOMB = 1  # eq. 27
LAW_BOUNDARY_LUBRICATION = 2  # Fig. 3.17a
LAW_STRIBECK = 3  # Fig. 3.17b
LAW_LUGRE = 4  # Canudas de Wit et al. 1995

# the LuGre slots the chain's bristle update reads beside the steady curve
LUGRE_SIGMA0, LUGRE_SIGMA1, LUGRE_SIGMA2 = 3, 4, 5


@dataclass(frozen=True)
class LawKind:
    """One row of the id table.

    Attributes
    ----------
    name
        The law's name (``FRICTION_LAWS`` key, ``friction_law(name)``).
    law_class
        Its parameter class in :mod:`cvt_fmu.friction.laws`.
    law_id
        Its kernel id (and, for 1-4, the contract's ``friction_model`` number).
    parameter_fields
        The class's fields in the order of the kernel's parameter array.
    """

    name: str
    law_class: type
    law_id: int
    parameter_fields: tuple[str, ...]


LAW_KINDS: tuple[LawKind, ...] = (
    LawKind("constant_coulomb", ConstantCoulomb, LAW_CONSTANT_COULOMB, ("mu0",)),
    LawKind("continuous_coulomb", ContinuousCoulomb, LAW_CONTINUOUS_COULOMB,
            ("mu0", "a", "b_m_s")),
    LawKind("boundary_lubrication", BoundaryLubrication, LAW_BOUNDARY_LUBRICATION,
            ("mu0", "f_r", "kappa_s_m", "lambda_s_m")),
    LawKind("stribeck", Stribeck, LAW_STRIBECK, ("alpha0", "alpha1", "alpha2_s_m", "v0_m_s")),
    LawKind("lugre", LuGre, LAW_LUGRE,
            ("mu_c", "mu_s", "v_s_m_s", "sigma0_per_m", "sigma1_s_per_m", "sigma2_s_per_m")),
)
"""Every law kind: name, class, kernel id, parameter slots."""

N_PARAMETERS_MAX = max(len(kind.parameter_fields) for kind in LAW_KINDS)
"""Length of the longest parameter array (LuGre's six)."""

FRICTION_LAWS: dict[str, type] = {kind.name: kind.law_class for kind in LAW_KINDS}
"""Law name -> parameter class."""

FRICTION_MODEL_IDS: dict[int, str] = {
    kind.law_id: kind.name for kind in LAW_KINDS if kind.law_id != LAW_CONSTANT_COULOMB
}
"""The FMU contract's ``friction_model`` number -> law name (the number is the kernel id)."""

FRICTION_MODEL_LAWS: dict[str, tuple] = {
    "chain_rig": (TABLE_5_3_CASE_1, TABLE_5_3_CASE_2, TABLE_5_3_CASE_3, LUGRE_DEFAULT),
    "belt_rig": (APPENDIX_A_BELT_MODEL_1, APPENDIX_A_BELT_MODEL_2, TABLE_5_3_CASE_3,
                 LUGRE_DEFAULT),
}
"""Rig -> the laws ``friction_model`` 1-4 pick, in contract order.

``chain_rig``: the link-pulley laws, Table 5.3 cases 1-3, then the project's LuGre preset
(the dissertation gives no LuGre numbers). ``belt_rig``: the element-pulley laws,
Appendix A models 1 and 2 (continuous Coulomb, boundary lubrication); the belt chapter
has no Stribeck or LuGre case, so 3 and 4 take Table 5.3 case 3 and the LuGre preset."""

_BY_CLASS = {kind.law_class: kind for kind in LAW_KINDS}


def law_kind(law) -> LawKind:
    """The id-table row of ``law`` (an instance of one of the law classes)."""
    try:
        return _BY_CLASS[type(law)]
    except KeyError:
        raise ParameterError(
            f"friction law {type(law).__name__} has no kernel id; valid laws: "
            + ", ".join(kind.law_class.__name__ for kind in LAW_KINDS)
        ) from None


def friction_law(name: str) -> type:
    """The parameter class of the law called ``name``; lists the valid names if unknown."""
    try:
        return FRICTION_LAWS[name]
    except KeyError:
        valid = ", ".join(sorted(FRICTION_LAWS))
        raise ParameterError(f"unknown friction law {name!r}; valid names: {valid}") from None


def law_for_friction_model(friction_model: int, rig: str = "chain_rig"):
    """The law the contract's ``friction_model`` number (1-4) picks on ``rig``."""
    if rig not in FRICTION_MODEL_LAWS:
        valid = ", ".join(sorted(FRICTION_MODEL_LAWS))
        raise ParameterError(f"rig = {rig!r} is not one of {valid}")
    if friction_model not in FRICTION_MODEL_IDS:
        raise ParameterError(
            f"friction_model = {friction_model!r} is not one of 1, 2, 3, 4 "
            "(continuous Coulomb, boundary lubrication, Stribeck, LuGre)"
        )
    return FRICTION_MODEL_LAWS[rig][int(friction_model) - 1]
