"""The friction parameter sets of the dissertation (and the project's LuGre choice).

Each preset's docstring cites its source table; docs/friction.md tabulates them.
"""

from __future__ import annotations

from ..errors import ParameterError
from .laws import BoundaryLubrication, ConstantCoulomb, ContinuousCoulomb, LuGre, Stribeck

__all__ = [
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
    "PRESETS",
    "preset",
]


TABLE_5_3_CASE_1 = ContinuousCoulomb(mu0=0.25, a=0.003, b_m_s=0.01)
"""Chain CVT, Table 5.3 case 1: continuous Coulomb, a = 0.003, b = 0.01 m/s, mu0 = 0.25."""

TABLE_5_3_CASE_2 = BoundaryLubrication(mu0=0.25, f_r=1.5, kappa_s_m=100.0, lambda_s_m=5.0)
"""Chain CVT, Table 5.3 case 2: boundary lubrication, mu0 = 0.25, f_r = 1.5, kappa = 100,
lambda = 5."""

TABLE_5_3_CASE_3 = Stribeck(alpha0=0.25, alpha1=0.1, alpha2_s_m=0.001, v0_m_s=0.8)
"""Chain CVT, Table 5.3 case 3: Stribeck, alpha0 = 0.25, alpha1 = 0.1, alpha2 = 0.001,
v0 = 0.8 m/s."""

FIG_3_13_EXAMPLE = ContinuousCoulomb(mu0=0.4, a=0.003, b_m_s=0.1)
"""Fig. 3.13's example of the continuous Coulomb law: a = 0.003, b = 0.1, mu_b0 = 0.4."""

APPENDIX_A_BELT_MODEL_1 = ContinuousCoulomb(mu0=0.25, a=0.0003, b_m_s=0.05)
"""Belt model 1, element-pulley (Appendix A, input_data.m): a = 0.0003, b = 0.05,
mu_b_sat = 0.25."""

APPENDIX_A_BELT_MODEL_2 = BoundaryLubrication(
    mu0=0.25, f_r=1.85, kappa_s_m=250.0, lambda_s_m=4.0
)
"""Belt model 2, element-pulley (Appendix A, input_data.m): mu_b_sat = 0.25,
Stribeck slope a = 4, rising slope b = 250, ff = 1.85."""

APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY = BoundaryLubrication(
    mu0=0.25, f_r=1.3, kappa_s_m=250.0, lambda_s_m=2.0
)
"""Belt model 3, element-pulley (Appendix A, input_data.m): mu_b_sat = 0.25, a = 2,
b = 250, ff = 1.3."""

APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT = BoundaryLubrication(
    mu0=0.25, f_r=1.15, kappa_s_m=250.0, lambda_s_m=10.0
)
"""Belt model 3, band-element (Appendix A, input_data.m): mu_a_sat = 0.25, a_bp = 10,
b_bp = 250, ff_bp = 1.15."""

APPENDIX_A_BAND_ELEMENT_MODELS_1_2 = ConstantCoulomb(mu0=0.25)
"""Belt models 1 and 2, band-element (Appendix A, input_data.m): mu_a_bp = 0.25."""

CHAPTER_4_CASE_1 = ConstantCoulomb(mu0=0.25)
"""Stick-slip oscillator, section 4.5 case 1: mu = mu0 = 0.25."""

CHAPTER_4_CASE_2 = BoundaryLubrication(mu0=0.25, f_r=6.5, kappa_s_m=5.0, lambda_s_m=1.0)
"""Stick-slip oscillator, section 4.5 case 2: mu0 = 0.25, f_r = 6.5, b = 5 (rising slope,
our kappa), a = 1 (Stribeck decay, our lambda)."""

LUGRE_DEFAULT = LuGre(
    mu_c=0.25,
    mu_s=0.30,
    v_s_m_s=0.01,
    sigma0_per_m=1.0e4,
    sigma1_s_per_m=30.0,
    sigma2_s_per_m=0.001,
)
"""LuGre law for steel-on-steel in traction fluid: a project choice, the dissertation gives
no LuGre numbers. mu_c = 0.25 matches the other presets' kinetic level, mu_s = 0.30 and
v_s = 0.01 m/s the stiction excess of Table 5.3 case 3 at a lubricated contact's Stribeck
speed; sigma0 = 1e4 /m gives a pre-sliding deflection mu_s/sigma0 = 30 um (Canudas de Wit
et al. 1995 used 1e5 N/m for a 1 N load); sigma2 = 0.001 s/m as Table 5.3 case 3."""

PRESETS: dict[str, object] = {
    "TABLE_5_3_CASE_1": TABLE_5_3_CASE_1,
    "TABLE_5_3_CASE_2": TABLE_5_3_CASE_2,
    "TABLE_5_3_CASE_3": TABLE_5_3_CASE_3,
    "FIG_3_13_EXAMPLE": FIG_3_13_EXAMPLE,
    "APPENDIX_A_BELT_MODEL_1": APPENDIX_A_BELT_MODEL_1,
    "APPENDIX_A_BELT_MODEL_2": APPENDIX_A_BELT_MODEL_2,
    "APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY": APPENDIX_A_BELT_MODEL_3_ELEMENT_PULLEY,
    "APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT": APPENDIX_A_BELT_MODEL_3_BAND_ELEMENT,
    "APPENDIX_A_BAND_ELEMENT_MODELS_1_2": APPENDIX_A_BAND_ELEMENT_MODELS_1_2,
    "CHAPTER_4_CASE_1": CHAPTER_4_CASE_1,
    "CHAPTER_4_CASE_2": CHAPTER_4_CASE_2,
    "LUGRE_DEFAULT": LUGRE_DEFAULT,
}
"""Preset name -> parameter set; each preset's docstring cites its source table."""


def preset(name: str):
    """The friction preset called ``name``; lists the valid names if unknown."""
    try:
        return PRESETS[name]
    except KeyError:
        valid = ", ".join(sorted(PRESETS))
        raise ParameterError(f"unknown friction preset {name!r}; valid names: {valid}") from None
