"""Vehicle.fmu: :class:`cvt_fmu.vehicle.Vehicle` (longitudinal car after the CVT secondary)."""

import fmu_build  # noqa: F401 - first: installs the FMU's numba cache before the kernels load
from cvt_fmu.vehicle import COROLLA_2016_LE_CVT, Vehicle
from fmu_build.adapter import ModelAdapter


class CvtFmuVehicle(ModelAdapter):
    fmu_name = "Vehicle"
    fmu_description = "Longitudinal vehicle: final drive, wheels, road load and brakes"
    model_class = Vehicle
    parameters = COROLLA_2016_LE_CVT
