"""Engine.fmu: :class:`cvt_fmu.engine.Engine` (1.8 L SI engine with its launch device)."""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.engine import ENGINE_1P8L_SI, Engine
from fmu_build.adapter import ModelAdapter


class CvtFmuEngine(ModelAdapter):
    fmu_name = "Engine"
    fmu_description = "Spark-ignition engine with idle control, fuel cut-off and launch device"
    model_class = Engine
    parameters = ENGINE_1P8L_SI
    fixed_parameters = ("launch_device",)  # selects which launch-device state exists
