"""Compiled per-step env logic: action scaling, physics substeps, costs, end flags, sensors.

One call advances every active pod of a batch by one env step, so that Python does no
per-element work in the hot loop. The formulas are the ones documented in
:class:`~hyperloop_env.envs.hyperloop_v0.HyperloopEnv`; the physics is the batched
simulator's own step, :func:`hyperloop_env.timestep.batch_step_one`, on its public
:class:`~hyperloop_env.operators.BatchOperator` and
:class:`~hyperloop_env.operators.BatchState`. The env adds its own typed operator
(:class:`EnvOperator`, constant per configuration) and state (:class:`EnvState`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..operators import BatchOperator, BatchState, PIDState, PodOperator, Scratch, StepOperator
from ..timestep import NJIT_OPTIONS, batch_step_one, interp_uniform, pid_update, shape_at

__all__ = ["TERM_CONTACT", "TERM_LIFT", "TERM_NONE", "TERM_NONFINITE", "EnvOperator", "EnvState",
           "ObsOperator", "PodBatch", "env_step", "finish_env_step", "front_surface",
           "pod_operator", "put_channel", "request_forces", "sensor_obs", "substep_costs"]

#: termination codes written by :func:`env_step`
TERM_NONE, TERM_CONTACT, TERM_LIFT, TERM_NONFINITE = 0, 1, 2, 3


class PodBatch(NamedTuple):
    """Per-pod parts of the step operator (:class:`~hyperloop_env.operators.PodOperator`
    fields, speed, force limit) of B pods, so that pods with different parameters share one
    batch. Built by the env core; equal rows unless episodes are randomised.

    Attributes
    ----------
    factor, mass, damping : ndarray, shape (B, n + 2, n + 2)
        As in :class:`~hyperloop_env.operators.PodOperator`.
    gravity : ndarray, shape (B, n + 2)
    speed : ndarray, shape (B,)
        [m/s].
    force_max : ndarray, shape (B,)
        [N].
    """

    factor: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    gravity: np.ndarray
    speed: np.ndarray
    force_max: np.ndarray


class EnvOperator(NamedTuple):
    """Constants of one env step (built once per configuration by the env core).

    Attributes
    ----------
    physics : BatchOperator
        The batched simulator's operator (its pod operator, speed and force limit are the
        nominal ones; ``pods`` holds each pod's).
    pods : PodBatch
        Per-pod pod operator, speed and force limit (randomised episodes share one batch,
        :mod:`.randomization`).
    f_static, df : ndarray, shape (B, n)
        Static magnet forces and force per unit action of each pod [N].
    residual : bool
        Reference force is the base PID's (``action_mode="residual"``) instead of static.
    frame_skip : int
        Physics steps per env step.
    weights : ndarray, shape (3,)
        w_gap, w_acc, w_effort.
    gap_scale : float
        Gap-cost scale [m].
    acc_scale : float
        Acceleration-cost scale [m/s^2].
    gap_lo, gap_hi : float
        Allowed gap-error range [m] (contact, loss of lift).
    lookahead : float
        Forward gap sensor this far ahead of the lead bogie [m] (0: none; the lead bogie's
        own gap sensor is the frontmost).
    """

    physics: BatchOperator
    pods: PodBatch
    f_static: np.ndarray
    df: np.ndarray
    residual: bool
    frame_skip: int
    weights: np.ndarray
    gap_scale: float
    acc_scale: float
    gap_lo: float
    gap_hi: float
    lookahead: float


class ObsOperator(NamedTuple):
    """Constants of the sensor observation.

    Attributes
    ----------
    dt_obs : float
        Time between observations [s] (``dt * frame_skip``).
    preview : int
        0: no preview; 1: the lead-bogie change (``preview=True``); 2: the measured preview
        (``preview="measured"``).
    lag : ndarray of int64, shape (B, n)
        Steps each bogie of each pod trails its lead bogie (rounded; mode 1).
    horizon : int
        Preview steps.
    scales : ndarray, shape (5,)
        Gap [m], gap rate [m/s], bogie acc [m/s^2], body acc [m/s^2], pitch rate [rad/s].
    clip : float
        Scaled observations are clipped to +-clip.
    sensor_lag : ndarray, shape (B, n)
        Physics steps (not rounded) from the frontmost sensor's reading of a point to bogie
        i's arrival there (mode 2).
    lookahead : float
        Forward sensor ahead of the lead bogie [m].
    stride : int
        Physics steps per env step (``frame_skip``): preview channel j is j env steps ahead.
    """

    dt_obs: float
    preview: int
    lag: np.ndarray
    horizon: int
    scales: np.ndarray
    clip: float
    sensor_lag: np.ndarray
    lookahead: float
    stride: int


class EnvState(NamedTuple):
    """Env-side state of B pods, updated in place.

    Attributes
    ----------
    base_pid : PIDState
        The base PID of residual mode, gains and states of shape (B, n).
    lead_surface : ndarray, shape (B, H)
        Surface elevation read by the frontmost sensor at each step [m]
        (:func:`front_surface`).
    costs : ndarray, shape (B, 3)
        Mean cost terms of the last env step (positive; the reward is minus their sum).
    term : ndarray of int64, shape (B,)
        Termination code (TERM_*).
    forces_req : ndarray, shape (n,)
        Scratch: requested forces [N].
    obs_e_prev : ndarray, shape (B, n)
        Gap errors at the previous observation [m] (for the rate channels).
    """

    base_pid: PIDState
    lead_surface: np.ndarray
    costs: np.ndarray
    term: np.ndarray
    forces_req: np.ndarray
    obs_e_prev: np.ndarray


@njit(**NJIT_OPTIONS)
def pod_operator(op: EnvOperator, b: int) -> BatchOperator:
    """The batch operator with pod ``b``'s own pod operator, speed and force limit.

    Built once per pod and env step (before the ``frame_skip`` loop), never per substep;
    shared by every env kernel that steps the batch.
    """
    phys = op.physics
    st = phys.step
    pods = op.pods
    pod = PodOperator(pods.factor[b], pods.mass[b], pods.damping[b], pods.gravity[b],
                      st.pod.offsets, st.pod.a)
    step = StepOperator(st.tube, st.geometry, pod, pods.force_max[b], st.x_start,
                        pods.speed[b], st.dt)
    return BatchOperator(step, phys.span_length, phys.n_spans_total, phys.window_spans,
                         phys.window_behind, phys.shift_dofs, phys.profile_x0, phys.profile_dx)


@njit(inline="always", **NJIT_OPTIONS)
def request_forces(residual: bool, f_static: np.ndarray, df: np.ndarray, pid: tuple,
                    e: np.ndarray, actions_b: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Forces [N] (n,) requested by one pod's actions: reference + a df, a clipped to [-1, 1].

    The reference is the static force, or (``residual``) the base PID's force from the gap
    errors ``e``; ``pid`` is that pod's row (kp, ki, kd, integ, e_prev).
    """
    if residual:
        pid_update(e, pid[4], pid[3], pid[0], pid[1], pid[2], dt, out)
    for i in range(actions_b.shape[0]):
        ai = actions_b[i]
        if ai > 1.0:
            ai = 1.0
        elif ai < -1.0:
            ai = -1.0
        ref = out[i] if residual else f_static[i]
        out[i] = ref + ai * df[i]


@njit(inline="always", **NJIT_OPTIONS)
def _termination(state: BatchState, b: int, gap_lo: float, gap_hi: float) -> int:
    """Termination code of pod ``b`` after its step."""
    z = state.z
    zdd = state.zdd
    e = state.gap_error
    code = TERM_NONE
    for i in range(z.shape[1]):
        if not (np.isfinite(z[b, i]) and np.isfinite(zdd[b, i])):
            code = TERM_NONFINITE
    if code == TERM_NONE:
        for i in range(e.shape[1]):  # a later contact or lift overrides a non-finite gap
            if not np.isfinite(e[b, i]):
                code = TERM_NONFINITE
            elif e[b, i] <= gap_lo:
                code = TERM_CONTACT
                break
            elif e[b, i] >= gap_hi:
                code = TERM_LIFT
                break
    return code


@njit(**NJIT_OPTIONS)
def front_surface(op: BatchOperator, state: BatchState, b: int, lookahead: float) -> float:
    """Surface elevation [m] (tube deflection + irregularity) read by pod ``b``'s frontmost
    sensor now.

    ``lookahead == 0``: the lead bogie's own gap sensor, ``z_0 - e_0`` (its displacement
    from its inertial sensor minus its gap reading). ``lookahead > 0``: a forward gap sensor
    on the lead bogie ``lookahead`` metres ahead reads ``g = z_0 - (w + r)(x_0 + lookahead)``,
    so ``z_0 - g`` is the surface there (tube deflection from the tube window, zero beyond
    it or the tube's ends; irregularity from the episode's profile).
    """
    z0 = state.z[b, 0]
    if lookahead == 0.0:
        return z0 - state.gap_error[b, 0]
    step = op.step
    xg = step.x_start + step.speed * step.dt * state.steps[b] + step.pod.offsets[0] + lookahead
    origin = state.window_start[b] * op.span_length
    dofs = np.zeros(4, dtype=np.int64)
    wts = np.zeros(4)
    shape_at(step.geometry, xg - origin, dofs, wts)
    w = 0.0
    for q in range(4):
        w += wts[q] * state.u[b, dofs[q]]
    gap = z0 - w - interp_uniform(op.profile_x0, op.profile_dx, state.profiles[b], xg)
    return z0 - gap


@njit(inline="always", **NJIT_OPTIONS)
def _record_at(rec: np.ndarray, b: int, m: float, newest: int) -> float:
    """Record of pod ``b`` at fractional step ``m``, linear between steps, held at step 0
    before it and at ``newest`` after it (no reading from the future)."""
    if m >= newest:
        return rec[b, newest]
    if m <= 0.0:
        return rec[b, 0]
    i = int(m)
    f = m - i
    return rec[b, i] * (1.0 - f) + rec[b, i + 1] * f


@njit(**NJIT_OPTIONS)
def env_step(
    op: EnvOperator,
    state: BatchState,
    scratch: Scratch,
    env: EnvState,
    actions: np.ndarray,
    active: np.ndarray,
) -> None:
    """Advance every active pod one env step (``frame_skip`` physics steps), in place.

    ``op`` an EnvOperator, ``state`` the simulator's BatchState, ``scratch`` its Scratch,
    ``env`` an EnvState; ``actions`` (B, n) are clipped to [-1, 1]; pods with
    ``active[b] == False`` are not stepped. Writes the mean cost terms over the substeps to
    ``env.costs`` and the termination code to ``env.term``.
    """
    E = state.gap_error
    forces_req = env.forces_req
    pid = env.base_pid
    f_static = op.f_static
    df = op.df
    residual = op.residual
    physics = op.physics
    dt = physics.step.dt
    frame_skip = op.frame_skip
    B = actions.shape[0]
    for b in range(B):
        if not active[b]:
            continue
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        row = (pid.kp[b], pid.ki[b], pid.kd[b], pid.integ[b], pid.e_prev[b])
        pod_physics = pod_operator(op, b)
        for _ in range(frame_skip):
            request_forces(residual, f_static[b], df[b], row, E[b], actions[b], dt, forces_req)
            batch_step_one(pod_physics, state, scratch, b, forces_req)
            g, ac, ef = substep_costs(op, pod_physics, state, env, b)
            c0 += g
            c1 += ac
            c2 += ef
        finish_env_step(op, state, env, b, (c0, c1, c2))


@njit(inline="always", **NJIT_OPTIONS)
def substep_costs(op: EnvOperator, pod: BatchOperator, state: BatchState, env: EnvState,
                  b: int) -> tuple[float, float, float]:
    """Cost terms (gap, acc, effort) of pod ``b`` after one physics step; records what the
    frontmost sensor reads (:func:`front_surface`).

    ``op`` an EnvOperator, ``pod`` pod ``b``'s own batch operator (:func:`pod_operator`),
    ``state`` the BatchState, ``env`` the EnvState. Shared by every env kernel that steps the
    batch (``Hyperloop-v0`` and those with an actuator stage).
    """
    E = state.gap_error
    applied = state.forces
    f_static = op.f_static  # (B, n): each pod its own static shares
    weights = op.weights
    n = E.shape[1]
    H = env.lead_surface.shape[1]
    g = 0.0
    ef = 0.0
    for i in range(n):
        q = E[b, i] / op.gap_scale
        g += q * q
        r = (applied[b, i] - f_static[b, i]) / f_static[b, i]
        ef += r * r
    ab = state.zdd[b, n] / op.acc_scale
    k = state.steps[b] if state.steps[b] < H else H - 1
    env.lead_surface[b, k] = front_surface(pod, state, b, op.lookahead)
    return weights[0] * g / n, weights[1] * ab * ab, weights[2] * ef / n


@njit(inline="always", **NJIT_OPTIONS)
def finish_env_step(op: EnvOperator, state: BatchState, env: EnvState, b: int,
                    sums: tuple[float, float, float]) -> None:
    """Mean cost terms of the env step (``sums`` over the substeps) and the termination code."""
    costs_out = env.costs
    frame_skip = op.frame_skip
    costs_out[b, 0] = sums[0] / frame_skip
    costs_out[b, 1] = sums[1] / frame_skip
    costs_out[b, 2] = sums[2] / frame_skip
    code = _termination(state, b, op.gap_lo, op.gap_hi)
    if code == TERM_NONFINITE:
        for j in range(3):
            if not np.isfinite(costs_out[b, j]):
                costs_out[b, j] = 0.0
    env.term[b] = code


@njit(**NJIT_OPTIONS)
def sensor_obs(op: ObsOperator, state: BatchState, env: EnvState, out: np.ndarray) -> None:
    """Sensor observations (B, d) into ``out`` (float32), updating ``env.obs_e_prev``.

    ``op`` an ObsOperator, ``state`` the simulator's BatchState, ``env`` the EnvState.
    Channels per pod: gap errors, their backward-difference rates, bogie accelerations, body
    heave acceleration, pitch rate, and (``preview``) the lead-bogie surface preview; each
    divided by its scale, non-finite values replaced by 0 and everything clipped to +-clip.
    """
    E = state.gap_error
    ZDD = state.zdd
    ZD = state.zd
    e_prev = env.obs_e_prev
    lead_surface = env.lead_surface
    scales = op.scales
    clip = op.clip
    B = E.shape[0]
    n = E.shape[1]
    H = lead_surface.shape[1]
    for b in range(B):
        for i in range(n):
            put_channel(out, b, i, E[b, i] / scales[0], clip)
            put_channel(out, b, n + i, (E[b, i] - e_prev[b, i]) / op.dt_obs / scales[1], clip)
            put_channel(out, b, 2 * n + i, ZDD[b, i] / scales[2], clip)
            e_prev[b, i] = E[b, i]
        put_channel(out, b, 3 * n, ZDD[b, n] / scales[3], clip)
        put_channel(out, b, 3 * n + 1, ZD[b, n + 1] / scales[4], clip)
        if op.preview == 2:
            newest = state.steps[b]
            if newest > H - 1:
                newest = H - 1
            base = 3 * n + 2
            P = op.horizon
            for i in range(n):
                m0 = newest - op.sensor_lag[b, i]
                now = _record_at(lead_surface, b, m0, newest)
                j0 = base + i * (P + 1)
                past = _record_at(lead_surface, b, m0 - op.stride, newest)
                put_channel(out, b, j0, (past - now) / scales[0], clip)
                for j in range(1, P + 1):
                    ahead = _record_at(lead_surface, b, m0 + j * op.stride, newest)
                    put_channel(out, b, j0 + j, (ahead - now) / scales[0], clip)
        elif op.preview == 1:
            k = state.steps[b]
            for i in range(n):
                now = k - op.lag[b, i]
                later = now + op.horizon
                if later > k:
                    later = k
                if now < 0:
                    now = 0
                if later < 0:
                    later = 0
                if later > H - 1:
                    later = H - 1
                if now > H - 1:
                    now = H - 1
                v = 0.0 if i == 0 else (lead_surface[b, later] - lead_surface[b, now]) / scales[0]
                put_channel(out, b, 3 * n + 2 + i, v, clip)


@njit(**NJIT_OPTIONS)
def put_channel(out: np.ndarray, b: int, j: int, v: float, clip: float) -> None:
    """``out[b, j] = v`` clipped to +-``clip``, 0 for a non-finite ``v`` (every obs channel)."""
    if not np.isfinite(v):
        v = 0.0
    elif v > clip:
        v = clip
    elif v < -clip:
        v = -clip
    out[b, j] = v
