"""BeltCVT.fmu: the push-belt variator of :mod:`cvt_fmu.variator`.

``fidelity`` 0 is :class:`cvt_fmu.variator.BeltVariator`; fidelity 1 is the detailed
model when ``cvt_fmu.variator`` offers it as a stepper (see docs/fmus.md).
"""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.variator import COMPACT_CAR_PUSH_BELT, BeltVariator
from fmu_build.adapter import ModelAdapter, detailed_variator


class CvtFmuBeltCVT(ModelAdapter):
    fmu_name = "BeltCVT"
    fmu_description = "Belt CVT variator (reduced-order or detailed, by fidelity)"
    model_class = BeltVariator
    parameters = COMPACT_CAR_PUSH_BELT
    # these select the model class and its state layout: fixed once initialised
    fixed_parameters = ("fidelity", "kind")
    parameter_ranges = {"friction_model": (1, 4), "fidelity": (0, 1)}

    @classmethod
    def build_model(cls, params):
        return BeltVariator(params) if params.fidelity == 0 else detailed_variator(params)
