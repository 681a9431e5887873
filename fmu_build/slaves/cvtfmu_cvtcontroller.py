"""CVTController.fmu: :class:`cvt_fmu.controller.CVTController` (ratio and clamping)."""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.controller import COMPACT_CAR_CONTROLLER, CVTController
from fmu_build.adapter import ModelAdapter


class CvtFmuCVTController(ModelAdapter):
    fmu_name = "CVTController"
    fmu_description = "CVT controller: min-BSFC ratio target and clamping with a safety factor"
    model_class = CVTController
    parameters = COMPACT_CAR_CONTROLLER
