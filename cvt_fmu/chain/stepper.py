r"""The chain CVT's state and its stepper: what a co-simulation calls every 1-10 ms.

:class:`ChainStepper` holds the links' and pulleys' state, cuts an interval into equal
steps of at most ``time_step_s``, runs the compiled step (:mod:`cvt_fmu.chain.kernels`)
and returns means over the interval (:class:`ChainOutputs`); its state round-trips
bit-identically through :meth:`~ChainStepper.get_state` / :meth:`~ChainStepper.set_state`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CosimulationError, InputError, ParameterError, check_range
from ..friction import kernel_args
from . import kernels as ck
from .layout import arrange_initial_position
from .packing import input_vector, parameter_vector, wedge_centres_rad
from .params import GROOVES, ChainCVTParameters, Groove, max_time_step_s

__all__ = ["ChainOutputs", "ChainStepper", "check_inputs"]


@dataclass(frozen=True)
class ChainOutputs:
    """What one :meth:`ChainStepper.advance` returns (means over the interval).

    Attributes
    ----------
    w_in_rad_s, w_out_rad_s
        Pulley speeds at the end of the interval [rad/s].
    tau_chain_in_Nm
        Chain friction torque on the driver (negative: it resists the input) [N m].
    tau_out_Nm
        Chain friction torque on the driven pulley, the torque delivered [N m].
    r_p_m, r_s_m
        Running radii: mean distance of the links in contact from each centre [m].
    F_axial_p_N, F_axial_s_N
        Axial force of the bolts on each movable sheave [N].
    opening_p_m, opening_s_m
        Axial opening of each groove from the reference [m] (end of interval).
    w_in_mean_rad_s, w_out_mean_rad_s
        Pulley speeds, means over the interval [rad/s].
    normal_moment_p_Nm
        ``sum(2 N rho)`` over the driver contacts [N m]; times mu, a torque capacity.
    P_slip_W, P_damp_W, P_sheave_damp_W
        Power dissipated by sliding at the contacts, in the link dampers, in the sheave
        dampers [W].
    P_clamp_W
        Power the clamping forces deliver to the movable sheaves [W].
    """

    w_in_rad_s: float
    w_out_rad_s: float
    tau_chain_in_Nm: float
    tau_out_Nm: float
    r_p_m: float
    r_s_m: float
    F_axial_p_N: float
    F_axial_s_N: float
    opening_p_m: float
    opening_s_m: float
    w_in_mean_rad_s: float = math.nan
    w_out_mean_rad_s: float = math.nan
    normal_moment_p_Nm: float = math.nan
    P_slip_W: float = math.nan
    P_damp_W: float = math.nan
    P_sheave_damp_W: float = math.nan
    P_clamp_W: float = math.nan


class ChainStepper:
    """The chain CVT's state and a stepper a co-simulation can call every 1-10 ms.

    Parameters
    ----------
    params
        The design.
    time_step_s
        Largest integration step [s]; an interval is cut into equal steps no longer.
    groove
        ``"fixed"``: sheaves held at the reference groove (5.2's constant-radius
        pulleys); ``"clamped"``: each movable sheave has an axial degree of freedom
        loaded by the clamping force and the bolt forces; ``"primary_held"``: the
        driver's movable sheave held at ``primary_opening_m`` (its axial force
        ``F_axial_p_N`` is then the reaction that holds it, ``F_p_N`` is ignored), the
        driven one clamped by ``F_s_N``.
    primary_opening_m
        Axial opening of the held driver groove from the reference [m] (``"primary_held"``
        only; negative closes it, raising the running radius).
    tracked_link
        Link whose CVTStat record is kept.
    initial_driver_speed_rad_s
        Start moving at this driver speed (0: from rest, as 5.2).
    """

    def __init__(
        self,
        params: ChainCVTParameters,
        *,
        time_step_s: float = 1e-5,
        groove: Groove = "fixed",
        tracked_link: int = 0,
        initial_driver_speed_rad_s: float = 0.0,
        primary_opening_m: float = 0.0,
    ) -> None:
        check_range("time_step_s", time_step_s, low=1e-8, high=max_time_step_s(params),
                    unit="s")
        if groove not in GROOVES:
            raise ParameterError(
                f"groove = {groove!r} is not one of 'fixed', 'clamped', 'primary_held'")
        check_range("primary_opening_m", primary_opening_m, low=-0.05, high=0.05, unit="m")
        if primary_opening_m != 0.0 and groove != "primary_held":
            raise ParameterError("primary_opening_m needs groove='primary_held'")
        check_range("tracked_link", tracked_link, low=0, high=params.n_links - 1)
        self.params = params
        self.time_step_s = float(time_step_s)
        self.groove = groove
        self.tracked_link = int(tracked_link)
        self.initial_driver_speed_rad_s = float(initial_driver_speed_rad_s)
        self.primary_opening_m = float(primary_opening_m)
        self.config = arrange_initial_position(
            params, driver_speed_rad_s=initial_driver_speed_rad_s
        )
        self._model = ck.ChainModel(parameter_vector(params, self.config, groove),
                                    *kernel_args(params.friction))
        self._theta_c = wedge_centres_rad(params)
        self.reset()

    # -- state ------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial configuration (Appendix C's ArrangeCVTInitialPosition)."""
        n = self.params.n_links
        self.q = self.config.q.copy()
        self.v = self.config.v.copy()
        self.pulleys = np.zeros((2, 4))
        self.pulleys[:, ck.S_OMEGA] = self.config.pulley_speed_rad_s
        self.pulleys[0, ck.S_OPEN] = self.primary_opening_m
        self.z = np.zeros((n, 2))
        self.fr_prev = np.zeros(n)
        self.contact = np.full(n, -1, dtype=np.int64)
        self.time_s = 0.0
        self._last_tau_out = 0.0

    def get_state(self) -> np.ndarray:
        """The complete state as one float64 vector."""
        return np.concatenate(
            [self.q.ravel(), self.v.ravel(), self.pulleys.ravel(), self.z.ravel(),
             self.fr_prev, self.contact.astype(float), [self.time_s, self._last_tau_out]]
        )

    def set_state(self, state: np.ndarray) -> None:
        n = self.params.n_links
        s = np.asarray(state, dtype=float)
        sizes = [3 * n, 3 * n, 8, 2 * n, n, n, 2]
        if s.shape != (sum(sizes),):
            raise InputError(f"state has shape {s.shape}, expected ({sum(sizes)},)")
        parts = np.split(s, np.cumsum(sizes)[:-1])
        self.q = parts[0].reshape(n, 3).copy()
        self.v = parts[1].reshape(n, 3).copy()
        self.pulleys = parts[2].reshape(2, 4).copy()
        self.z = parts[3].reshape(n, 2).copy()
        self.fr_prev = parts[4].copy()
        self.contact = parts[5].astype(np.int64)
        self.time_s, self._last_tau_out = float(parts[6][0]), float(parts[6][1])

    def energy_J(self, tau_in_Nm: float = 0.0) -> float:
        """Mechanical energy of links and pulleys [J] (kinetic, element and bolt potential).

        ``tau_in_Nm`` has no effect: the torque enters only through Sferra's widening,
        a prescribed geometry and no potential (kept so that old calls still work).
        """
        return float(ck.chain_energy(self._state(), self._model.prm))

    def _state(self) -> ck.ChainState:
        # the arrays themselves (set_state replaces them), for the kernels to update
        return ck.ChainState(self.q, self.v, self.pulleys, self.z, self.fr_prev, self.contact)

    def kinetic_energy_J(self, J_in_extra_kgm2: float = 0.0) -> float:
        """Kinetic energy of the links, the pulleys and an inertia on the driver shaft [J]."""
        p = self.params
        links = 0.5 * p.link_mass_kg * np.sum(self.v[:, :2] ** 2) + 0.5 * (
            p.link_inertia_kgm2 * np.sum(self.v[:, 2] ** 2)
        )
        w1, w2 = self.pulleys[:, ck.S_OMEGA]
        return float(links + 0.5 * (p.driver_inertia_kgm2 + J_in_extra_kgm2) * w1 * w1
                     + 0.5 * p.driven_inertia_kgm2 * w2 * w2)

    # -- stepping ---------------------------------------------------------------------
    def input_vector(self, tau_in: float, tau_load: float, w_out: float | None, f_p: float,
                     f_s: float, j_extra: float = 0.0) -> np.ndarray:
        """The compiled step's inputs (:func:`~cvt_fmu.chain.packing.input_vector`), Sferra's
        driven amplitude from the last interval's chain torque when the speed is imposed."""
        return input_vector(self.params, self._theta_c, tau_in, tau_load, w_out, f_p, f_s,
                            j_extra, tau_out_last=self._last_tau_out)

    def run_steps(
        self, n_steps: int, dt: float, u: np.ndarray, *, rec_every: int = 0,
        rec: np.ndarray | None = None, link_xy: np.ndarray | None = None, rec_start: int = 0,
    ) -> tuple[int, np.ndarray]:
        """Run the compiled loop; return (records written, accumulators)."""
        if rec is None:
            rec = np.zeros((0, ck.N_RECORD))
            link_xy = np.zeros((0, self.params.n_links, 2), dtype=np.float32)
        acc = np.zeros(ck.N_ACC)
        recording = ck.Recording(rec_every, self.tracked_link, rec, link_xy, rec_start)
        n_rec = ck.step_chain(self._state(), self._model, u, dt, n_steps, recording, acc)
        self.time_s += n_steps * dt
        if not (np.isfinite(self.q).all() and np.isfinite(self.pulleys).all()):
            raise CosimulationError(
                f"the chain integration diverged before t = {self.time_s:.6g} s "
                f"(time step {dt:.3g} s); inputs or parameters are outside what it handles"
            )
        if acc[ck.A_STEPS] > 0:
            self._last_tau_out = acc[ck.A_TQ2] / acc[ck.A_STEPS]
        return n_rec, acc

    def advance(
        self,
        dt_s: float,
        tau_in_Nm: float,
        *,
        tau_load_Nm: float = 0.0,
        w_out_rad_s: float | None = None,
        F_p_N: float = 0.0,
        F_s_N: float = 0.0,
        J_in_extra_kgm2: float = 0.0,
    ) -> ChainOutputs:
        """Step ``dt_s`` with the inputs held; return speeds, torques, radii, axial forces.

        The driven pulley takes ``tau_load_Nm`` unless ``w_out_rad_s`` imposes its speed
        (the FMU contract's ``w_out``). ``F_p_N`` / ``F_s_N`` act with ``groove="clamped"``.
        ``J_in_extra_kgm2`` is inertia coupled to the driver shaft (an engine, locked).
        """
        check_inputs(dt_s, tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N)
        check_range("J_in_extra_kgm2", J_in_extra_kgm2, low=0.0, high=100.0, unit="kg m^2",
                    error=InputError)
        n_steps = max(1, math.ceil(dt_s / self.time_step_s - 1e-9))
        u = self.input_vector(tau_in_Nm, tau_load_Nm, w_out_rad_s, F_p_N, F_s_N,
                              J_in_extra_kgm2)
        _, acc = self.run_steps(n_steps, dt_s / n_steps, u)
        k = acc[ck.A_STEPS]
        return ChainOutputs(
            w_in_rad_s=float(self.pulleys[0, ck.S_OMEGA]),
            w_out_rad_s=float(self.pulleys[1, ck.S_OMEGA]),
            tau_chain_in_Nm=float(acc[ck.A_TQ1] / k),
            tau_out_Nm=float(acc[ck.A_TQ2] / k),
            r_p_m=float(acc[ck.A_RUN1] / k),
            r_s_m=float(acc[ck.A_RUN2] / k),
            F_axial_p_N=float(acc[ck.A_AX1] / k),
            F_axial_s_N=float(acc[ck.A_AX2] / k),
            opening_p_m=float(self.pulleys[0, ck.S_OPEN]),
            opening_s_m=float(self.pulleys[1, ck.S_OPEN]),
            w_in_mean_rad_s=float(acc[ck.A_W1] / k),
            w_out_mean_rad_s=float(acc[ck.A_W2] / k),
            normal_moment_p_Nm=float(acc[ck.A_NRHO1] / k),
            P_slip_W=float(acc[ck.A_P_SLIP] / k),
            P_damp_W=float(acc[ck.A_P_DAMP] / k),
            P_sheave_damp_W=float(acc[ck.A_P_SHEAVE] / k),
            P_clamp_W=float(acc[ck.A_P_CLAMP] / k),
        )


def check_inputs(dt_s: float, tau_in: float, tau_load: float, w_out: float | None, f_p: float,
                 f_s: float) -> None:
    """Refuse an interval or inputs outside what the chain handles (:class:`InputError`)."""
    check_range("dt_s", dt_s, low=0.0, low_inclusive=False, high=10.0, unit="s",
                error=InputError)
    check_range("tau_in_Nm", tau_in, low=-5e3, high=5e3, unit="N.m", error=InputError)
    check_range("tau_load_Nm", tau_load, low=-5e3, high=5e3, unit="N.m", error=InputError)
    if w_out is not None:
        check_range("w_out_rad_s", w_out, low=-2e3, high=2e3, unit="rad/s",
                    error=InputError)
    check_range("F_p_N", f_p, low=0.0, high=2e5, unit="N", error=InputError)
    check_range("F_s_N", f_s, low=0.0, high=2e5, unit="N", error=InputError)
