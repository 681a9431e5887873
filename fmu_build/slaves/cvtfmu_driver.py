"""Driver.fmu: :class:`cvt_fmu.driver.Driver` (speed-trace follower)."""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.driver import COMPACT_CAR_DRIVER, Driver
from fmu_build.adapter import ModelAdapter


class CvtFmuDriver(ModelAdapter):
    fmu_name = "Driver"
    fmu_description = "Driver following a speed trace with throttle and brake"
    model_class = Driver
    parameters = COMPACT_CAR_DRIVER
