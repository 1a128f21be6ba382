r"""Hardt's cascade (thesis fig. 2.4) for ``HyperloopEMS-v0``: PID -> inverse force law -> PI.

Three stages per bogie:

1. **Outer loop**: the thesis PID on the airgap deviation (eq. 2.23; Table 4.1 gains by
   default, ``gains=TABLE_2_4`` for the thesis's first set), the same
   :class:`~hyperloop_env.pid.DiscretePID` as the ``pid-retuned`` controller of
   ``Hyperloop-v0``, giving a force demand :math:`F` for :math:`t + \Delta t`, with its
   derivative gain capped by the supply
   (:func:`~hyperloop_env.electromagnet.slew_limited_gains`, re-exported here; also the
   default base PID of the env's residual mode): the derivative term asks for a force rate
   :math:`k_d\,\ddot e`, and the coil can raise the force at most at
   :math:`\dot F_{max} = k_i (V_{max} - R i_0)/L_0` (7.0e5 N/s at the baseline), so the
   per-bogie :math:`k_d` is at most :math:`\dot F_{max}/a_{design}`,
   :data:`DESIGN_BOGIE_ACC` = 60 m/s^2 (0.48 x Table 4.1's at 330 V; no cap above
   about 620 V, where the cascade is the thesis PID exactly).
2. **Inverse force law, in closed form** (no table): :math:`i_{ref} = g^*\sqrt{F/k}` from
   :math:`F = k (i/g)^2`, exact for the model, at the gap predicted for
   :math:`t + \Delta t`, :math:`g^* = g_0 + e + \Delta t\,\dot e` (the observed gap and its
   backward-difference rate; the env's coil step predicts from the bogie's Newmark state
   and the surface at :math:`t + \Delta t`, which the controller does not see). Negative
   demands give 0 (the magnet only attracts); references are cut to :math:`[0, i_{max}]`.
3. **Inner loop**: the env's PI current loop (``action_mode="current"``), which runs in the
   compiled step at ``coil_substeps`` per physics step, with anti-windup by conditional
   integration. Its bandwidth is the env's ``current_bandwidth_hz`` (default 100 Hz):
   the PI zero cancels the coil pole :math:`R/L_0`, so that
   :math:`i/i_{ref} = \omega_c/(s+\omega_c)` at the nominal gap,
   :math:`k_p = \omega_c L_0` = 210 V/A, :math:`k_i = \omega_c R` = 1,169 V/(A s) at 100 Hz
   (:func:`~hyperloop_env.electromagnet_step.current_loop_gains`; the -3 dB bandwidth is
   :func:`~hyperloop_env.electromagnet_step.current_loop_bandwidth_hz`). The loop
   saturates at :math:`\pm V_{max}`, so large, fast force demands are slew-limited.

As ``voltage_max`` and ``current_bandwidth_hz`` grow, the magnet's force tends to the demand
and the cascade tends to the same PID on ``Hyperloop-v0`` (``tests/test_cascade.py``,
``scripts/ems_convergence.py``).

Why the cap (``docs/EMS.md`` section 7): with Table 4.1's full derivative gain at 330 V the
derivative term alone asks for force rates of several 1e5 N/s at the bogie accelerations of
the irregular guideway (the ideal-actuator PID's bogie acceleration is 31 m/s^2 RMS, 80 m/s^2
at the 99th percentile), beyond the coil's 7.0e5 N/s. The inner loop then sits at +-V_max
about 67 % of the time, the current lags the inverse law's gap compensation and the
magnet's own negative stiffness (k_s = 2.06e6 N/m, 2.4 x the PID's per-bogie k_p) returns:
the bogie loop limit-cycles at 40-50 Hz, the slew asymmetry (284 V up, 376 V down) lets the
pod sag, and the episode ends in a loss of lift (2 of 100 irregular guideways, seeds
2040-2139, and 2 of 10 of the scorecard's seeds). Retiming the reference to the slew
(a rate limit on ``i_ref``, with or without outer anti-windup) or low-passing the
derivative does not help (both add lag); capping the derivative does.
:data:`DESIGN_BOGIE_ACC` was chosen on seeds 2000-2009 and 2040-2139 (45 spans): 40 m/s^2
lost one of 12 pods, 58-80 m/s^2 none of 112.
"""

from __future__ import annotations

import numpy as np

from hyperloop_env.electromagnet import DESIGN_BOGIE_ACC, slew_limited_gains
from hyperloop_env.envs.core import GAP_RATE_SCALE
from hyperloop_env.params import TABLE_4_1, ParameterError, PIDGains
from hyperloop_env.pid import DiscretePID

from .base import Controller

__all__ = ["DESIGN_BOGIE_ACC", "CascadeController", "cascade", "slew_limited_gains"]

class CascadeController(Controller):
    """PID force demand, closed-form inverse force law, current reference for the env's PI loop.

    Parameters
    ----------
    config : EMSConfig
        Of a ``HyperloopEMS-v0`` with ``action_mode="current"``.
    gains : PIDGains
        Outer-loop vehicle gains (divided by the number of bogies).
    name : str
    design_acc : float or None
        Design bogie acceleration of the derivative cap [m/s^2]
        (:func:`slew_limited_gains`); ``None`` runs ``gains`` uncapped.
    """

    def __init__(self, config, gains: PIDGains = TABLE_4_1, name: str = "cascade",
                 design_acc: float | None = DESIGN_BOGIE_ACC) -> None:
        super().__init__(config)
        if getattr(config, "ENV_ID", None) != "HyperloopEMS-v0" or config.action_mode != "current":
            raise ParameterError(f"action_mode={config.action_mode!r} is invalid for the cascade "
                                 "controller: allowed is 'current' on HyperloopEMS-v0")
        em = config.magnet_params
        self.gains = gains if design_acc is None else slew_limited_gains(
            gains, em, config.pod.n_bogies, design_acc)
        self.name = name
        self.k = em.force_constant
        self.g0 = float(config.nominal_gap)
        self.i_max = em.current_max
        self.i0 = config.nominal_currents
        self._pid: DiscretePID | None = None
        self.reset(1)

    def _reset_rows(self, rows: np.ndarray) -> None:
        if self._pid is None or self._pid.shape != (self._batch, self.n):
            self._pid = DiscretePID(self.gains, self.n, self.dt, preload=self.f_static,
                                    batch=self._batch)
        else:
            self._pid.reset(rows)

    def current_reference(self, obs: np.ndarray) -> np.ndarray:
        """Current references [A] (B, n) for observations (B, d); advances the PID."""
        e = self.gap_errors(obs)
        rate = obs[:, self.n:2 * self.n].astype(float) * GAP_RATE_SCALE
        force = self._pid(e)
        gap = np.maximum(self.g0 + e + self.dt * rate, 1e-3 * self.g0)
        return np.clip(gap * np.sqrt(np.maximum(force, 0.0) / self.k), 0.0, self.i_max)

    def _act(self, obs: np.ndarray) -> np.ndarray:
        i_ref = self.current_reference(obs)
        return np.clip((i_ref - self.i0) / (self.i_max - self.i0), -1.0, 1.0).astype(np.float32)


def cascade(env) -> CascadeController:
    """The ``cascade`` controller (Table 4.1 outer loop) for a ``HyperloopEMS-v0``."""
    return CascadeController.from_env(env)
