"""Env logic of ``HyperloopEMS-v0``: the ``Hyperloop-v0`` core with the electromagnet stage.

:class:`EMSConfig` adds the magnet's keywords to :class:`~.core.EnvConfig`; :class:`EMSCore`
adds the coils' operator and state to :class:`~.core.HyperloopCore` and replaces only its
compiled step (:func:`.ems_step.ems_env_step`) and the extra sensor channels (the coil
currents). Everything else (reset of the mechanics, costs, episode end, observations of the
mechanics) is the ``Hyperloop-v0`` core's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from ..electromagnet import (
    BASELINE_ELECTROMAGNET,
    ElectromagnetParams,
    current_for_force,
    slew_limited_gains,
)
from ..electromagnet_step import coil_operator, current_loop_gains
from ..guideway import GuidewayProfile
from ..params import TABLE_4_1, MagnetParams, ParameterError, PIDGains
from ..timestep import specialize
from ..validation import check, positive_float, positive_int
from .core import OBS_CLIP, EnvConfig, HyperloopCore
from .ems_step import (
    EMS_WORK_ROWS,
    MODE_CURRENT,
    MODE_RESIDUAL,
    MODE_VOLTAGE,
    CoilStage,
    EMSOperator,
    EMSState,
    coil_obs,
    ems_env_step,
)

__all__ = ["CURRENT_SCALE", "EMSConfig", "EMSCore"]

#: Observation scale of the coil-current channels: (i - i0) / 10 A.
CURRENT_SCALE = 10.0  # A

#: Fields of :class:`ElectromagnetParams` that may be given as flat keywords (the nominal gap
#: is the env's ``nominal_gap``; the nominal force is each bogie's static share). Not
#: ``magnet_length``: that keyword is the env's own guideway filter length on both envs; the
#: coil's (documentation and pole width only) comes with ``electromagnet=``.
MAGNET_FIELDS = ("turns", "pole_area", "resistance", "voltage_max", "current_max",
                 "leakage_inductance")

_MODES = {"voltage": MODE_VOLTAGE, "current": MODE_CURRENT, "residual": MODE_RESIDUAL}


@dataclass(frozen=True)
class EMSConfig(EnvConfig):
    """All keyword arguments of ``HyperloopEMS-v0`` (see its docstring for the meaning).

    Those of ``Hyperloop-v0``, plus ``electromagnet`` (an :class:`ElectromagnetParams`) and
    flat overrides of its fields (:data:`MAGNET_FIELDS`), ``current_bandwidth_hz`` and
    ``coil_substeps``. ``base_gains`` (the residual mode's base PID) defaults to ``None``:
    Table 4.1 with the derivative capped by this magnet's force slew rate
    (:func:`~hyperloop_env.electromagnet.slew_limited_gains`, the ``cascade`` controller's
    outer loop; :attr:`base_pid_gains` resolves it); gains given are used as they are.
    """

    base_gains: PIDGains | None = None
    action_mode: str = "voltage"
    electromagnet: ElectromagnetParams = BASELINE_ELECTROMAGNET
    current_bandwidth_hz: float = 100.0
    coil_substeps: int = 4

    ACTION_MODES: ClassVar[tuple[str, ...]] = tuple(_MODES)
    ENV_ID: ClassVar[str] = "HyperloopEMS-v0"

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EMSConfig:
        over = {k: kwargs.pop(k) for k in MAGNET_FIELDS if k in kwargs}
        em = kwargs.pop("electromagnet", BASELINE_ELECTROMAGNET)
        if not isinstance(em, ElectromagnetParams):
            raise ParameterError(f"electromagnet={em!r} is invalid: allowed is an "
                                 "ElectromagnetParams")
        if over:
            em = replace(em, **over)
        return super().from_kwargs(electromagnet=em, **kwargs)

    def __post_init__(self) -> None:
        super().__post_init__()
        check("force_max", self.force_max, self.force_max is None,
              "None for HyperloopEMS-v0 (the current limit current_max bounds the force)")
        check("obs_mode", self.obs_mode, self.obs_mode == "sensors",
              "'sensors' for HyperloopEMS-v0")
        check("randomize", self.randomize, self.randomize is None,
              "None for HyperloopEMS-v0 (its coils' nominal currents, holding voltages and "
              "power per tonne are fixed per env from the nominal pod, not redrawn per pod)")
        positive_float("current_bandwidth_hz", self.current_bandwidth_hz, "Hz")
        positive_int("coil_substeps", self.coil_substeps)
        self.magnet_params  # noqa: B018 (validates the nominal point of the heaviest bogie)

    @property
    def base_pid_gains(self) -> PIDGains:
        """``base_gains``, or for ``None`` Table 4.1 with the derivative capped by this
        magnet's force slew rate (resolved from the config as it is, so a
        ``dataclasses.replace`` that changes the magnet changes the gains too)."""
        if self.base_gains is not None:
            return self.base_gains
        return slew_limited_gains(TABLE_4_1, self.magnet_params, self.pod.n_bogies)

    @property
    def magnet_params(self) -> ElectromagnetParams:
        """The magnet at this env's nominal gap, holding the largest static share of the pod.

        Raises :class:`ParameterError` naming ``current_max`` (or ``voltage_max``) when that
        nominal point needs more current (voltage) than the limit.
        """
        return replace(self.electromagnet, nominal_gap=float(self.nominal_gap),
                       nominal_force=float(np.max(self.static_forces)))

    @property
    def magnet(self) -> MagnetParams:
        """No force clipping: the chopper's current limit bounds the force."""
        return MagnetParams(nominal_gap=self.nominal_gap, force_max=math.inf)

    @property
    def actuator_obs_channels(self) -> int:
        return self.pod.n_bogies

    @property
    def nominal_currents(self) -> np.ndarray:
        """i0 of each bogie [A], shape (n,): its static force at the nominal gap."""
        return np.asarray(current_for_force(self.magnet_params, self.static_forces,
                                            self.nominal_gap), dtype=float)



class EMSCore(HyperloopCore):
    """``Hyperloop-v0``'s core with the coils in its compiled step (see ``HyperloopEMS-v0``).

    Attributes
    ----------
    magnet : ElectromagnetParams
        :attr:`EMSConfig.magnet_params`.
    ems_operator : EMSOperator
    ems_state : EMSState
    """

    def __init__(self, cfg: EMSConfig, n_envs: int) -> None:
        super().__init__(cfg, n_envs)
        em = cfg.magnet_params
        self.magnet = em
        B, n = n_envs, self.n
        self.i0 = np.tile(cfg.nominal_currents, (B, 1))
        n_sub = int(cfg.coil_substeps)
        self.coil = coil_operator(em, cfg.dt / n_sub)
        self.gains = current_loop_gains(em, cfg.current_bandwidth_hz)
        stage = CoilStage(self.coil, self.gains, n_sub, _MODES[cfg.action_mode],
                          float(cfg.nominal_gap))
        per_tonne = 1.0 / (cfg.dt * cfg.frame_skip * cfg.pod.total_mass / 1000.0)
        self.ems_operator = EMSOperator(self.operator, stage, em.resistance * self.i0, self.i0,
                                        per_tonne)
        self.ems_state = EMSState(*(np.zeros((B, n)) for _ in EMSState._fields[:-2]),
                                  np.zeros((B, 3)), np.zeros((EMS_WORK_ROWS, n)))
        self._kernels = self._specialize()

    def _specialize(self) -> tuple:
        """The core's entry points plus the EMS step's and the current channels' (once)."""
        base = super()._specialize()
        if "ems_state" not in self.__dict__:  # called by HyperloopCore.__init__
            return base
        sim = self.sim
        step = specialize(ems_env_step, self.ems_operator, sim.state, sim.scratch, self.state,
                          self.ems_state, np.zeros((self.B, self.n)), self._all)
        obs = specialize(coil_obs, self.ems_state.current, self.i0, CURRENT_SCALE, OBS_CLIP,
                         self._obs.shape[1] - self.n, self._obs)
        return (*base, step, obs)

    def reset(self, index: int, rng: np.random.Generator, guideway: str | None = None,
              profile: GuidewayProfile | None = None) -> None:
        """As ``Hyperloop-v0`` (a drawn guideway or the surface ``profile``), and each coil at
        the current holding its bogie's start force."""
        super().reset(index, rng, guideway, profile)
        st = self.sim.state
        em = self.magnet
        gap = self.cfg.nominal_gap + st.gap_error[index]
        cur = current_for_force(em, st.forces[index], gap)
        s = self.ems_state
        s.flux[index] = em.inductance(gap) * cur
        s.integral[index] = em.resistance * cur / self.gains.ki  # PI output R i at zero error
        s.tube_prev[index] = st.tube_under_bogie[index]
        s.current[index] = cur
        s.voltage[index] = em.resistance * cur
        for arr in (s.energy, s.loss, s.at_limit, s.summary):
            arr[index] = 0.0

    def _advance(self, actions: np.ndarray, active: np.ndarray) -> None:
        self._kernels[2](self.ems_operator, self.sim.state, self.sim.scratch, self.state,
                         self.ems_state, actions, active)

    def _actuator_obs(self, obs: np.ndarray) -> None:
        self._kernels[3](self.ems_state.current, self.i0, CURRENT_SCALE, OBS_CLIP,
                         obs.shape[1] - self.n, obs)

    def _coil_info(self, info: dict, rows: int | slice) -> dict:
        """Add the coil entries of pod ``rows`` (an index: floats; all: (B,) arrays) to
        ``info`` in place (the single env calls it every step, so no intermediate dict)."""
        s = self.ems_state
        info["coil_current_a"] = s.current[rows].copy()
        info["coil_voltage_v"] = s.voltage[rows].copy()
        summary = s.summary[rows].T.copy() if isinstance(rows, slice) else s.summary[rows].tolist()
        (info["coil_power_w_per_t"], info["electrical_power_w_per_t"],
         info["voltage_limit_share"]) = summary
        return info

    def batch_info(self, term_reasons, trunc_reasons) -> dict:
        """``Hyperloop-v0``'s info plus ``coil_current_a``, ``coil_voltage_v`` (B, n) and
        ``coil_power_w_per_t`` (R i^2), ``electrical_power_w_per_t`` (u i) [W per tonne of
        pod] and ``voltage_limit_share`` [-] (B,) over the last env step."""
        return self._coil_info(super().batch_info(term_reasons, trunc_reasons), slice(None))

    def info(self, b: int, term_reason, trunc_reason) -> dict:
        return self._coil_info(super().info(b, term_reason, trunc_reason), b)
