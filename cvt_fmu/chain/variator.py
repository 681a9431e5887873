r"""The multibody chain behind the variator ports: fidelity 1 of ChainCVT.fmu.

:class:`ChainCVT` steps a :class:`~cvt_fmu.chain.stepper.ChainStepper` with clamped
grooves and the driven speed imposed, behind the ports of
:mod:`cvt_fmu.variator_ports` (docs/chain.md, "Inputs and outputs";
docs/fidelity.md, "Chain: the multibody rig").
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamic import DynamicModel
from ..errors import InputError
from ..friction import gross_slip_mu
from ..variator_ports import VARIATOR_INPUTS, VARIATOR_OUTPUTS
from .params import APPENDIX_C_CONFIGURATION, ChainCVTParameters
from .stepper import ChainStepper

__all__ = ["ChainCVT"]


class ChainCVT(DynamicModel):
    """The chain CVT behind the variator ports of the FMU contract (fmu-interface.md).

    The same ports as :mod:`cvt_fmu.variator`'s reduced models: inputs ``tau_in``,
    ``w_out``, ``F_p``, ``F_s``, ``J_in_extra``; the driven speed is imposed, the sheaves
    are clamped (``groove="clamped"``). Outputs are means over the step. ``P_slip`` is
    the power dissipated by sliding at the bolt contacts, ``P_mech_loss`` the power of
    the link and sheave dampers, ``P_pump`` is 0 (the model has no hydraulics), ``P_loss`` their
    sum; ``efficiency = P_out / (P_in + kinetic energy released per second)``, 0 unless
    power flows out. ``torque_capacity`` is ``mu(1 m/s) * sum(2 N rho)`` over the driver
    contacts, an estimate.
    """

    INPUTS = VARIATOR_INPUTS  # the FMU's ports at every fidelity (variator_ports)
    OUTPUTS = VARIATOR_OUTPUTS
    #: the largest clamping force the multibody chain takes [N]: the range its own port
    #: table declared before the ports became one table; it has not been run beyond it
    MAX_CLAMPING_FORCE_N = 2.0e5

    def __init__(self, params: ChainCVTParameters = APPENDIX_C_CONFIGURATION, *,
                 time_step_s: float = 1e-5, initial_driver_speed_rad_s: float = 0.0) -> None:
        self.stepper = ChainStepper(params, time_step_s=time_step_s, groove="clamped",
                                    initial_driver_speed_rad_s=initial_driver_speed_rad_s)
        self._mu_sat = gross_slip_mu(params.friction)
        self.reset()

    def reset(self) -> None:
        self.stepper.reset()
        p = self.stepper.params
        r_p, r_s = p.driver_radius_m, p.driven_radius_m
        w_in, w_out = self.stepper.config.pulley_speed_rad_s
        ratio_geom = r_s / r_p
        self._y = dict.fromkeys(self.output_names(), 0.0)
        self._y.update(w_in=w_in, ratio_geom=ratio_geom, r_p=r_p, r_s=r_s,
                       ratio=w_in / w_out if abs(w_out) > 1e-6 else ratio_geom,
                       E_kin=self.stepper.kinetic_energy_J())

    def advance(self, t_s: float, dt_s: float, u) -> dict[str, float]:
        x = self.check_inputs(u)
        for name in ("F_p", "F_s"):
            if x[name] > self.MAX_CLAMPING_FORCE_N:
                raise InputError(
                    f"{name} = {x[name]!r} N is above what the multibody chain takes: "
                    f"[0, {self.MAX_CLAMPING_FORCE_N:g}] N")
        e0 = self.stepper.kinetic_energy_J(x["J_in_extra"])
        out = self.stepper.advance(dt_s, x["tau_in"], w_out_rad_s=x["w_out"], F_p_N=x["F_p"],
                                   F_s_N=x["F_s"], J_in_extra_kgm2=x["J_in_extra"])
        e1 = self.stepper.kinetic_energy_J(x["J_in_extra"])
        w_in, w_out, r_p, r_s = out.w_in_mean_rad_s, x["w_out"], out.r_p_m, out.r_s_m
        ratio_geom = r_s / r_p if r_p > 0 else math.nan
        p_in, p_out = x["tau_in"] * w_in, out.tau_out_Nm * out.w_out_mean_rad_s
        supplied = p_in - (e1 - e0) / dt_s
        self._y = {
            "w_in": w_in,
            "tau_out": out.tau_out_Nm,
            "ratio": w_in / w_out if abs(w_out) > 1e-6 else ratio_geom,
            "ratio_geom": ratio_geom,
            "r_p": r_p,
            "r_s": r_s,
            "slip": 1.0 - (w_out * r_s) / (w_in * r_p) if abs(w_in * r_p) > 1e-9 else 0.0,
            "torque_capacity": self._mu_sat * out.normal_moment_p_Nm,
            "P_loss": out.P_slip_W + out.P_damp_W + out.P_sheave_damp_W,
            "efficiency": p_out / supplied if p_out > 0.0 and supplied > 0.0 else 0.0,
            "P_slip": out.P_slip_W,
            "P_mech_loss": out.P_damp_W + out.P_sheave_damp_W,
            "P_pump": 0.0,
            "P_in": p_in,
            "P_out": p_out,
            "E_kin": e1,
        }
        return dict(self._y)

    def outputs(self) -> dict[str, float]:
        return dict(self._y)

    def get_state(self) -> np.ndarray:
        return np.concatenate([self.stepper.get_state(),
                               [self._y[k] for k in self.output_names()]])

    def set_state(self, state: np.ndarray) -> None:
        n_out = len(self.OUTPUTS)
        s = np.asarray(state, dtype=float)
        self.stepper.set_state(s[:-n_out])
        self._y = dict(zip(self.output_names(), s[-n_out:].tolist(), strict=True))
