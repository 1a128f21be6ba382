r"""Compiled actuator stage of ``HyperloopEMS-v0``: action -> coil -> magnet force -> physics.

Per physics step and bogie (all inside one compiled call, as in :mod:`.env_step`):

1. **Gap prediction.** :math:`g^*` for :math:`t + \Delta t` from the bogie's Newmark state
   (acceleration held), the tube's deflection under the bogie extrapolated linearly and the
   guideway surface at the bogie's position at :math:`t + \Delta t`
   (:func:`~hyperloop_env.timestep.surface_ahead`, looked up once per step and passed on
   to the Newmark step, :func:`~hyperloop_env.timestep.predict_gap_errors`; clamped to at
   least :math:`g_k / 2`).
   Without leakage the force at fixed flux does not depend on the gap, so :math:`g^*`
   enters through the resistive term of the coil step, the current the PI loop measures and
   the inverse force law of the residual mode, and it is all that the energy balance leaves
   open: the residual is :math:`-\sum \tfrac12 \Delta F\,(g_{k+1} - g^*)`
   (:mod:`hyperloop_env.electromagnet_step`). The surface is linear between grid points
   0.1 m apart, three kinks per 0.3 m step: extrapolating the measured gap linearly (the
   first version) left 0.69 % of the input over 45 spans with the default cascade.
2. **Command.** ``"voltage"``: :math:`u = u_0 + a V_{max}`; ``"current"``:
   :math:`i_{ref} = i_0 + a (i_{max} - i_0)`; ``"residual"``: the force demand of the base
   PID plus the residual (:func:`.env_step.request_forces`), turned into a current by the
   closed-form inverse force law :math:`i_{ref} = g^* \sqrt{F/k}` at the predicted gap.
3. **Coil.** :func:`~hyperloop_env.electromagnet_step.coil_advance_rows`, all of a pod's
   coils at once (vectorised over the bogies), over the step in ``n_sub`` trapezoidal
   substeps, the resistive term at the mean gap :math:`(g_k + g^*)/2`, in voltage mode or
   with the inner PI current loop (current and residual modes), chopper limits
   :math:`|u| \le V_{max}`, :math:`0 \le i \le i_{max}`.
4. **Force and physics.** :math:`F = F(\lambda_{k+1}, g^*)` into the batched simulator's own
   staggered Newmark step (:func:`~hyperloop_env.timestep.batch_step_one`); then the cost
   terms and the end of the episode exactly as in ``Hyperloop-v0``
   (:func:`.env_step.substep_costs`, :func:`.env_step.finish_env_step`), and the coil current
   :math:`\lambda_{k+1} / L(g_{k+1})` at the gap the mechanics reached.

The module is compiled with :data:`hyperloop_env.banded.VECTOR_NJIT_OPTIONS` (NumPy's
error model), so that its loops over the bogies vectorise; results are bit for bit those
of the Python error model.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..banded import VECTOR_NJIT_OPTIONS
from ..electromagnet_step import (
    COIL_WORK_ROWS,
    CoilOperator,
    CoilRows,
    CoilState,
    CurrentLoopGains,
    coil_advance_rows,
    coil_current,
    coil_force,
)
from ..timestep import batch_step_one, predict_gap_errors, surface_ahead
from .env_step import (
    EnvOperator,
    finish_env_step,
    pod_operator,
    put_channel,
    request_forces,
    substep_costs,
)

__all__ = ["EMS_WORK_ROWS", "MODE_CURRENT", "MODE_RESIDUAL", "MODE_VOLTAGE", "CoilStage",
           "EMSOperator", "EMSState", "coil_obs", "ems_env_step"]

#: command modes of :class:`EMSOperator`
MODE_VOLTAGE, MODE_CURRENT, MODE_RESIDUAL = 0, 1, 2


class CoilStage(NamedTuple):
    """Scalar constants of the coil stage (small, so passing it per bogie costs nothing).

    Attributes
    ----------
    coil : CoilOperator
        The magnet's coil, ``coil.dt`` = physics ``dt / n_sub``.
    gains : CurrentLoopGains
        Inner PI current loop [V/A, V/(A s)].
    n_sub : int
        Electrical substeps per physics step.
    mode : int
        MODE_VOLTAGE, MODE_CURRENT or MODE_RESIDUAL.
    nominal_gap : float
        g0 [m]; the gap is ``g0 + e``.
    """

    coil: CoilOperator
    gains: CurrentLoopGains
    n_sub: int
    mode: int
    nominal_gap: float


class EMSOperator(NamedTuple):
    """Constants of one ``HyperloopEMS-v0`` step (built once per configuration).

    Attributes
    ----------
    env : EnvOperator
        The ``Hyperloop-v0`` step's constants (physics, costs, gap limits, residual PID).
    stage : CoilStage
        The coil stage's scalar constants.
    u0, i0 : ndarray, shape (B, n)
        Voltage and current holding each bogie's static force at g0 [V, A].
    per_tonne : float
        ``1 / (env step [s] x pod mass [t])``: energy per env step [J] -> power [W/t].
    """

    env: EnvOperator
    stage: CoilStage
    u0: np.ndarray
    i0: np.ndarray
    per_tonne: float


class EMSState(NamedTuple):
    """Electrical state of B pods' magnets, updated in place; arrays (B, n) unless noted.

    Attributes
    ----------
    flux : flux linkage lambda [Wb].
    integral : integral of the inner loop's current error [A s].
    tube_prev : tube deflection under each bogie at the previous physics step [m] (for
        the gap prediction, :func:`~hyperloop_env.timestep.predict_gap_errors`).
    current : coil current after the last step [A].
    voltage : mean applied coil voltage over the last env step [V].
    energy : electrical energy drawn over the last env step [J].
    loss : resistive loss R i^2 over the last env step [J].
    at_limit : share of the last env step's substeps at the voltage limit [-].
    summary : shape (B, 3): per pod over the last env step, the loss sum R i^2 and the power
        drawn sum u i [W per tonne of pod], and the mean of ``at_limit`` [-].
    work : shape (EMS_WORK_ROWS, n): scratch of :func:`ems_env_step` (no allocation per call).
    """

    flux: np.ndarray
    integral: np.ndarray
    tube_prev: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    energy: np.ndarray
    loss: np.ndarray
    at_limit: np.ndarray
    summary: np.ndarray
    work: np.ndarray


#: rows of :attr:`EMSState.work`: the force demand, a zero action, the predicted gap
#: errors, then :func:`_actuate`'s own
EMS_WORK_ROWS = 6 + COIL_WORK_ROWS


@njit(inline="always", **VECTOR_NJIT_OPTIONS)
def _coil_command(stage, u0, i0, a, demand, gap_next):
    """Voltage [V] (voltage mode) or current reference [A] of one bogie (``u0``, ``i0`` its own)."""
    if a > 1.0:
        a = 1.0
    elif a < -1.0:
        a = -1.0
    coil = stage.coil
    if stage.mode == MODE_VOLTAGE:
        return u0 + a * coil.voltage_max
    if stage.mode == MODE_CURRENT:
        ref = i0 + a * (coil.current_max - i0)
    else:  # closed-form inverse force law at the predicted gap
        f = max(0.0, demand)
        ref = gap_next * np.sqrt(f / coil.force_constant)
    if ref < 0.0:
        ref = 0.0
    elif ref > coil.current_max:
        ref = coil.current_max
    return ref


@njit(inline="always", **VECTOR_NJIT_OPTIONS)
def _actuate(stage, levels, e_b, e_pred, ems, b, actions_b, demand, work, forces_out):
    """Advance pod ``b``'s coils over one physics step; magnet forces into ``forces_out``.

    ``work`` (3 + COIL_WORK_ROWS, n) is scratch: the gaps, the predicted gaps and the
    commands, then :func:`~hyperloop_env.electromagnet_step.coil_advance_rows`'s own.
    """
    u0, i0 = levels
    g0 = stage.nominal_gap
    coil = stage.coil
    gaps, gaps_next, commands = work[0], work[1], work[2]
    for i in range(actions_b.shape[0]):
        g = max(g0 + e_b[i], 1e-6 * g0)
        g_next = max(g0 + e_pred[i], 0.5 * g)
        gaps[i] = g
        gaps_next[i] = g_next
        commands[i] = _coil_command(stage, u0[i], i0[i], actions_b[i], demand[i], g_next)
    rows = CoilRows(ems.flux[b], ems.integral[b], ems.voltage[b], ems.energy[b], ems.loss[b],
                    ems.at_limit[b])
    coil_advance_rows(coil, stage.gains, rows, gaps, gaps_next, commands, stage.n_sub,
                      stage.mode != MODE_VOLTAGE, work[3:])
    for i in range(actions_b.shape[0]):
        forces_out[i] = coil_force(coil, CoilState(rows.flux[i], 0.0), gaps_next[i])


@njit(inline="always", **VECTOR_NJIT_OPTIONS)
def _measure_current(stage, e_b, ems, b):
    """Coil currents lambda / L(g) of pod ``b`` at the gaps after the step [A]."""
    g0 = stage.nominal_gap
    for i in range(e_b.shape[0]):
        g = max(g0 + e_b[i], 1e-6 * g0)
        ems.current[b, i] = coil_current(stage.coil, CoilState(ems.flux[b, i], 0.0), g)


@njit(**VECTOR_NJIT_OPTIONS)
def ems_env_step(op, state, scratch, env, ems, actions, active):
    """Advance every active pod one env step through the magnets, in place.

    ``op`` an EMSOperator, ``state`` the simulator's BatchState, ``scratch`` its Scratch,
    ``env`` the EnvState, ``ems`` the EMSState; ``actions`` (B, n) in [-1, 1] (clipped),
    ``active`` (B,) bool. Writes the cost terms and termination codes to ``env`` (as
    :func:`.env_step.env_step`) and the electrical step records to ``ems``.
    """
    eop = op.env
    stage = op.stage
    E = state.gap_error
    forces_req = env.forces_req
    pid = env.base_pid
    dt = eop.physics.step.dt
    frame_skip = eop.frame_skip
    n = actions.shape[1]
    demand, zero, e_pred = ems.work[0], ems.work[1], ems.work[2]
    zero[:] = 0.0
    work = ems.work[3:]
    for b in range(actions.shape[0]):
        if not active[b]:
            continue
        for i in range(n):
            ems.voltage[b, i] = 0.0
            ems.energy[b, i] = 0.0
            ems.loss[b, i] = 0.0
            ems.at_limit[b, i] = 0.0
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        row = (pid.kp[b], pid.ki[b], pid.kd[b], pid.integ[b], pid.e_prev[b])
        levels = (op.u0[b], op.i0[b])
        f_static_b = eop.f_static[b]
        df_b = eop.df[b]
        pod_physics = pod_operator(eop, b)
        for _ in range(frame_skip):
            if stage.mode == MODE_RESIDUAL:
                request_forces(True, f_static_b, df_b, row, E[b], actions[b], dt, demand)
                act = zero
            else:
                act = actions[b]
            surface_ahead(pod_physics, state, b, scratch.surface)
            predict_gap_errors(pod_physics, state, b, ems.tube_prev[b], scratch.surface, e_pred)
            _actuate(stage, levels, E[b], e_pred, ems, b, act, demand, work, forces_req)
            batch_step_one(pod_physics, state, scratch, b, forces_req, True)
            g, ac, ef = substep_costs(eop, pod_physics, state, env, b)
            c0 += g
            c1 += ac
            c2 += ef
        finish_env_step(eop, state, env, b, (c0, c1, c2))
        _measure_current(stage, E[b], ems, b)
        loss = 0.0
        drawn = 0.0
        share = 0.0
        for i in range(n):
            ems.voltage[b, i] /= frame_skip
            ems.at_limit[b, i] /= frame_skip
            loss += ems.loss[b, i]
            drawn += ems.energy[b, i]
            share += ems.at_limit[b, i]
        ems.summary[b, 0] = loss * op.per_tonne
        ems.summary[b, 1] = drawn * op.per_tonne
        ems.summary[b, 2] = share / n


@njit(**VECTOR_NJIT_OPTIONS)
def coil_obs(current, i0, scale, clip, col0, out):
    """Coil-current channels ``(i - i0) / scale`` of every pod into ``out[:, col0:col0 + n]``.

    ``current``, ``i0`` (B, n) [A]: the state's currents and the nominal ones.
    """
    for b in range(out.shape[0]):
        for i in range(i0.shape[1]):
            put_channel(out, b, col0 + i, (current[b, i] - i0[b, i]) / scale, clip)
