"""ChainCVT.fmu: the chain variator of :mod:`cvt_fmu.variator`.

``fidelity`` 0 is :class:`cvt_fmu.variator.ChainVariator`; fidelity 1 is the detailed
model when ``cvt_fmu.variator`` offers it as a stepper (see docs/fmus.md).
"""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.variator import COMPACT_CAR_CHAIN, ChainVariator
from fmu_build.adapter import ModelAdapter, detailed_variator


class CvtFmuChainCVT(ModelAdapter):
    fmu_name = "ChainCVT"
    fmu_description = "Chain CVT variator (reduced-order or detailed, by fidelity)"
    model_class = ChainVariator
    parameters = COMPACT_CAR_CHAIN
    # these select the model class and its state layout: fixed once initialised
    fixed_parameters = ("fidelity", "kind")
    parameter_ranges = {"friction_model": (1, 4), "fidelity": (0, 1)}

    @classmethod
    def build_model(cls, params):
        return ChainVariator(params) if params.fidelity == 0 else detailed_variator(params)
