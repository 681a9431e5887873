"""SteppedAT.fmu: :class:`cvt_fmu.stepped.SteppedAT` (6-speed automatic, the baseline)."""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.stepped import U760E_6AT, SteppedAT
from fmu_build.adapter import ModelAdapter


class CvtFmuSteppedAT(ModelAdapter):
    fmu_name = "SteppedAT"
    fmu_description = "Stepped 6-speed automatic with torque converter and lock-up"
    model_class = SteppedAT
    parameters = U760E_6AT
