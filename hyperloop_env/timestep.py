"""Compiled time step (Numba): the staggered coupled step, its batched form, the run loops.

The kernels take the typed containers of :mod:`hyperloop_env.operators` (operators built
once per configuration, states updated in place) and plain arrays; signs and DOF order follow
:mod:`hyperloop_env.conventions`; the linear solves are in :mod:`hyperloop_env.banded`.

Batched arrays carry a leading batch axis ``B``: tube state ``(B, n_free)``, pod state
``(B, n + 2)``, forces ``(B, n)``. All pods of a batch share the tube and pod operators.

Newmark constants ``a`` are the eight values of Table 2.1
(:class:`~hyperloop_env.newmark.NewmarkConstants`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba import njit

from .banded import NJIT_OPTIONS, band_ldl_solve, band_matvec2, dense_cho_solve
from .operators import (
    BatchOperator,
    BatchState,
    PIDState,
    PodOperator,
    RunRecord,
    Scratch,
    StepOperator,
    TubeGeometry,
    TubeOperator,
)

__all__ = ["NJIT_OPTIONS", "batch_step", "batch_step_one", "bogie_gaps", "coupled_step",
           "interp_uniform", "moving_force_loop", "pid_update", "pod_step", "predict_gap_errors",
           "run_pid_loop", "shape_at", "specialize", "surface_ahead", "tube_step"]


@njit(**NJIT_OPTIONS)
def shape_at(geom: TubeGeometry, x: float, dofs_out: np.ndarray, w_out: np.ndarray) -> None:
    """Element DOFs and Timoshenko shape functions at ``x`` [m] of ``geom`` (TubeGeometry).

    Writes ``dofs_out`` (4,) int64 and ``w_out`` (4,); zero weights off the tube.
    """
    length = geom.length
    le = geom.element_length
    n_el = geom.n_elements
    phi = geom.shear_parameter
    elem_dofs = geom.element_dofs
    if x < 0.0 or x > length:
        for k in range(4):
            dofs_out[k] = 0
            w_out[k] = 0.0
        return
    e = int(x / le)
    if e > n_el - 1:
        e = n_el - 1
    s = x / le - e
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    s2 = s * s
    s3 = s2 * s
    inv = 1.0 / (1.0 + phi)
    n0 = (2 * s3 - 3 * s2 - phi * s + 1 + phi) * inv
    n1 = le * (s3 - (2 + phi / 2) * s2 + (1 + phi / 2) * s) * inv
    n2 = (-2 * s3 + 3 * s2 + phi * s) * inv
    n3 = le * (s3 - (1 - phi / 2) * s2 - (phi / 2) * s) * inv
    w_out[0] = n0
    w_out[1] = n1
    w_out[2] = n2
    w_out[3] = n3
    for k in range(4):
        d = elem_dofs[e, k]
        if d < 0:
            dofs_out[k] = 0
            w_out[k] = 0.0
        else:
            dofs_out[k] = d


@njit(**NJIT_OPTIONS)
def interp_uniform(x0: float, dx: float, values: np.ndarray, x: float) -> float:
    """Linear interpolation on a uniform grid, constant beyond its ends (eq. 2.28)."""
    n = values.shape[0]
    if n == 0:
        return 0.0
    r = (x - x0) / dx
    if r <= 0.0:
        return values[0]
    if r >= n - 1:
        return values[n - 1]
    i = int(r)
    f = r - i
    return values[i] * (1.0 - f) + values[i + 1] * f


@njit(**NJIT_OPTIONS)
def newmark_update(
    a: np.ndarray, u_new: np.ndarray, u: np.ndarray, v: np.ndarray, acc: np.ndarray
) -> None:
    """Eq. 2.13 and 2.14 in place: ``acc``, ``v`` at t + dt from the solved ``u_new``; u = u_new."""
    for i in range(u.shape[0]):
        a_new = a[0] * (u_new[i] - u[i]) - a[2] * v[i] - a[3] * acc[i]
        v[i] = v[i] + a[6] * acc[i] + a[7] * a_new
        acc[i] = a_new
        u[i] = u_new[i]


@njit(**NJIT_OPTIONS)
def tube_step(
    op: TubeOperator,
    u: np.ndarray,
    v: np.ndarray,
    acc: np.ndarray,
    load_dofs: np.ndarray,
    load_w: np.ndarray,
    forces: np.ndarray,
    work: np.ndarray,
) -> None:
    """One Newmark step of the tube with Rayleigh damping, in place (``op``: TubeOperator).

    ``rhs = f + M (a0 u + a2 v + a3 acc + mu c) + (lambda K) c`` with
    ``c = a1 u + a4 v + a5 acc``, i.e. eq. 2.11 with ``C = mu M + lambda K``.
    ``load_dofs``/``load_w`` (k, 4) place the ``forces`` (k,) [N, downward] (eq. 2.21).
    ``work`` is a scratch array of shape (3, n_free).
    """
    a = op.a
    mu = op.mass_damping
    n = u.shape[0]
    w1 = work[0]
    w2 = work[1]
    w3 = work[2]
    for i in range(n):
        c = a[1] * u[i] + a[4] * v[i] + a[5] * acc[i]
        w1[i] = a[0] * u[i] + a[2] * v[i] + a[3] * acc[i] + mu * c
        w3[i] = c
    band_matvec2(op.mass_band, w1, op.stiffness_damping_band, w3, w2)
    for k in range(forces.shape[0]):
        fk = forces[k]
        for q in range(4):
            w2[load_dofs[k, q]] += fk * load_w[k, q]
    band_ldl_solve(op.factor, w2)  # w2 = u(t + dt)
    newmark_update(a, w2, u, v, acc)


@njit(**NJIT_OPTIONS)
def pod_step(
    op: PodOperator,
    z: np.ndarray,
    zd: np.ndarray,
    zdd: np.ndarray,
    forces: np.ndarray,
    work: np.ndarray,
) -> None:
    """One Newmark step of the pod (``op``: PodOperator), in place; ``forces`` (n,) lift."""
    a = op.a
    m = op.mass
    c = op.damping
    fg = op.gravity
    n = z.shape[0]
    nb = forces.shape[0]
    for i in range(n):
        acc = fg[i]
        if i < nb:
            acc -= forces[i]
        for j in range(n):
            acc += m[i, j] * (a[0] * z[j] + a[2] * zd[j] + a[3] * zdd[j])
            acc += c[i, j] * (a[1] * z[j] + a[4] * zd[j] + a[5] * zdd[j])
        work[i] = acc
    dense_cho_solve(op.factor, work)
    newmark_update(a, work, z, zd, zdd)


@njit(**NJIT_OPTIONS)
def clip_forces(f: np.ndarray, fmax: float, out: np.ndarray) -> None:
    """Attraction only: ``out = clip(f, 0, fmax)``."""
    for i in range(f.shape[0]):
        x = f[i]
        if x < 0.0:
            x = 0.0
        elif x > fmax:
            x = fmax
        out[i] = x


@njit(**NJIT_OPTIONS)
def bogie_gaps(
    geom: TubeGeometry,
    u: np.ndarray,
    z: np.ndarray,
    x_bogies: np.ndarray,
    profile: tuple[float, float, np.ndarray],
    scratch: Scratch,
    w_out: np.ndarray,
    e_out: np.ndarray,
) -> None:
    """Tube deflection under each bogie and the gap errors ``e = z - w - r`` (conventions).

    ``x_bogies`` (n,) positions on ``geom`` [m]; ``profile`` is ``(x0, dx, values)``, the
    irregularity on a uniform grid, looked up at the same positions.
    """
    x0, dx, values = profile
    dofs = scratch.dofs
    wts = scratch.weights
    for i in range(x_bogies.shape[0]):
        shape_at(geom, x_bogies[i], dofs, wts)
        w = 0.0
        for q in range(4):
            w += wts[q] * u[dofs[q]]
        w_out[i] = w
        e_out[i] = z[i] - w - interp_uniform(x0, dx, values, x_bogies[i])


@njit(**NJIT_OPTIONS)
def coupled_step(
    op: StepOperator,
    tube_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    pod_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    x_centre_next: float,
    forces: np.ndarray,
    applied: np.ndarray,
    scratch: Scratch,
) -> None:
    """Staggered step of figure 2.5 for one pod (``op``: StepOperator), in place.

    ``forces`` (n,) [N] at ``t + dt`` are clipped into ``applied`` (attraction only,
    ``<= force_max``), then the pod (``pod_state`` = (z, zd, zdd)) and the tube
    (``tube_state`` = (u, v, acc)) are each advanced one Newmark step with those forces, the
    tube load sitting at the bogie positions ``x_centre_next + offsets`` [m].
    """
    u, v, acc = tube_state
    z, zd, zdd = pod_state
    clip_forces(forces, op.force_max, applied)
    pod_step(op.pod, z, zd, zdd, applied, scratch.pod_work)
    offsets = op.pod.offsets
    geom = op.geometry
    load_dofs = scratch.load_dofs
    load_w = scratch.load_w
    for i in range(offsets.shape[0]):
        shape_at(geom, x_centre_next + offsets[i], load_dofs[i], load_w[i])
    tube_step(op.tube, u, v, acc, load_dofs, load_w, applied, scratch.work)


@njit(**NJIT_OPTIONS)
def pid_update(
    e: np.ndarray,
    e_prev: np.ndarray,
    integ: np.ndarray,
    kp: np.ndarray,
    ki: np.ndarray,
    kd: np.ndarray,
    dt: float,
    out: np.ndarray,
) -> None:
    """Discrete PID of eq. 2.23 for each loop, in place; ``out`` is the force at ``t + dt``.

    ``integ += dt (e_prev + e) / 2`` (trapezoid), then
    ``out = kp e + ki integ + kd (e - e_prev) / dt``, then ``e_prev = e``. All arrays (n,).
    """
    for i in range(e.shape[0]):
        integ[i] += 0.5 * dt * (e_prev[i] + e[i])
        out[i] = kp[i] * e[i] + ki[i] * integ[i] + kd[i] * (e[i] - e_prev[i]) / dt
        e_prev[i] = e[i]


@njit(**NJIT_OPTIONS)
def _finite_all(x: float) -> bool:
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(**NJIT_OPTIONS)
def _probe(
    k: int, u: np.ndarray, probes: tuple[np.ndarray, np.ndarray], rec_wprobe: np.ndarray
) -> None:
    probe_dofs, probe_w = probes
    for p in range(probe_dofs.shape[0]):
        s = 0.0
        for q in range(4):
            s += probe_w[p, q] * u[probe_dofs[p, q]]
        rec_wprobe[k, p] = s


@njit(**NJIT_OPTIONS)
def _record(
    k: int,
    z: np.ndarray,
    zdd: np.ndarray,
    u: np.ndarray,
    probes: tuple[np.ndarray, np.ndarray],
    rec: RunRecord,
) -> None:
    for i in range(z.shape[0]):
        rec.z[k, i] = z[i]
        rec.zdd[k, i] = zdd[i]
    _probe(k, u, probes, rec.w_probe)


@njit(**NJIT_OPTIONS)
def run_pid_loop(
    op: StepOperator,
    tube_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    pod_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    profile: tuple[float, float, np.ndarray],
    pid: PIDState,
    probes: tuple[np.ndarray, np.ndarray],
    gap_limit: float,
    rec: RunRecord,
    k_range: tuple[int, int],
    scratch: Scratch,
) -> int:
    """Run the thesis PID (eq. 2.23, 2.24, 2.28) over steps ``k_range = (k_begin, k_end)``.

    ``op`` is a StepOperator, ``tube_state`` (u, v, acc), ``pod_state`` (z, zd, zdd),
    ``profile`` (x0, dx, values), ``pid`` a PIDState of shape (n,), ``probes`` the tube
    points recorded (dofs (p, 4), weights (p, 4)), ``rec`` a RunRecord, ``scratch`` a
    Scratch. The force at
    ``t + dt`` comes from the state at ``t``: ``F = kp e + ki I + kd (e - e_prev) / dt`` with
    ``I += dt (e_prev + e) / 2`` (trapezoid). Row 0 of every record is the initial state
    (written when ``k_begin == 0``); row ``k`` is after step ``k``. The states and ``pid``
    are updated in place, so consecutive calls continue one run (progress reporting).

    Returns the index of the last step completed; less than ``k_end`` means the state became
    non-finite or a gap error exceeded ``gap_limit`` [m] (the last row recorded is then the
    last sane one).
    """
    k_begin, k_end = k_range
    u = tube_state[0]
    z, _zd, zdd = pod_state
    offsets = op.pod.offsets
    nb = offsets.shape[0]
    forces = np.zeros(nb)
    applied = np.zeros(nb)
    xb = np.zeros(nb)
    wb = np.zeros(nb)
    e = np.zeros(nb)
    x_start, speed, dt = op.x_start, op.speed, op.dt

    for i in range(nb):
        xb[i] = x_start + speed * dt * k_begin + offsets[i]
    bogie_gaps(op.geometry, u, z, xb, profile, scratch, wb, e)
    if k_begin == 0:
        _record(0, z, zdd, u, probes, rec)
        for i in range(nb):
            rec.gap_error[0, i] = e[i]
            rec.w_bogie[0, i] = wb[i]
            rec.forces[0, i] = pid.kp[i] * e[i] + pid.ki[i] * pid.integ[i]
    for k in range(k_begin, k_end):
        pid_update(e, pid.e_prev, pid.integ, pid.kp, pid.ki, pid.kd, dt, forces)
        x_next = x_start + speed * dt * (k + 1)
        coupled_step(op, tube_state, pod_state, x_next, forces, applied, scratch)
        for i in range(nb):
            xb[i] = x_next + offsets[i]
        bogie_gaps(op.geometry, u, z, xb, profile, scratch, wb, e)
        ok = _finite_all(z) and _finite_all(zdd) and _finite_all(e)
        for i in range(nb):
            if abs(e[i]) > gap_limit:
                ok = False
        if not ok:
            return k
        _record(k + 1, z, zdd, u, probes, rec)
        for i in range(nb):
            rec.forces[k + 1, i] = applied[i]
            rec.gap_error[k + 1, i] = e[i]
            rec.w_bogie[k + 1, i] = wb[i]
    return k_end


@njit(**NJIT_OPTIONS)
def moving_force_loop(
    op: TubeOperator,
    geom: TubeGeometry,
    tube_state: tuple[np.ndarray, np.ndarray, np.ndarray],
    motion: tuple[float, float, float],
    n_steps: int,
    offsets: np.ndarray,
    magnitudes: np.ndarray,
    probes: tuple[np.ndarray, np.ndarray],
    rec_wprobe: np.ndarray,
) -> None:
    """Moving constant forces (load class 1): ``magnitudes`` (k,) [N] at ``x(t) + offsets``.

    ``op`` a TubeOperator, ``tube_state`` (u, v, acc), ``motion`` (x_start, speed, dt).
    """
    u, v, acc = tube_state
    x_start, speed, dt = motion
    nl = offsets.shape[0]
    load_dofs = np.zeros((nl, 4), dtype=np.int64)
    load_w = np.zeros((nl, 4))
    work = np.zeros((3, u.shape[0]))
    for k in range(n_steps):
        xn = x_start + speed * dt * (k + 1)
        for i in range(nl):
            shape_at(geom, xn + offsets[i], load_dofs[i], load_w[i])
        tube_step(op, u, v, acc, load_dofs, load_w, magnitudes, work)
        _probe(k + 1, u, probes, rec_wprobe)


@njit(**NJIT_OPTIONS)
def surface_ahead(op: BatchOperator, state: BatchState, b: int, out: np.ndarray) -> None:
    """Guideway irregularity [m] under pod ``b``'s bogies at t + dt into ``out`` (n,).

    The pod's speed is fixed, so where its bogies will be is known before the step: the EMS
    step looks the surface up once, for its gap prediction (:func:`predict_gap_errors`) and
    for :func:`batch_step_one` (``surface_known=True``), which otherwise looks it up itself.
    """
    step = op.step
    offsets = step.pod.offsets
    xc = step.x_start + step.speed * step.dt * (state.steps[b] + 1)
    profile = state.profiles[b]
    for i in range(offsets.shape[0]):
        out[i] = interp_uniform(op.profile_x0, op.profile_dx, profile, xc + offsets[i])


@njit(**NJIT_OPTIONS)
def batch_step_one(
    op: BatchOperator, state: BatchState, scratch: Scratch, b: int, forces_b: np.ndarray,
    surface_known: bool = False
) -> None:
    """Advance pod ``b`` of a batch one step with magnet forces ``forces_b`` (n,), in place.

    ``surface_known``: ``scratch.surface`` already holds the irregularity under the bogies
    at t + dt (:func:`surface_ahead`, which the EMS step calls for its gap prediction);
    otherwise it is looked up here.

    ``op`` is a BatchOperator, ``state`` a BatchState. Pod ``b`` is at step ``steps[b]``
    (incremented here); its body centre is at ``x_start + speed dt steps[b]`` (global) and
    its tube window starts at span ``window_start[b]`` (0 and ``window_spans ==
    n_spans_total`` for the full tube). After the step the window moves one span forward
    when the last bogie is more than ``window_behind + 1`` spans into it (dropping the first
    span's ``shift_dofs`` DOFs, a span at rest enters ahead). The applied forces, the tube
    deflection under each bogie and the gap errors at the new time go to ``state.forces``,
    ``state.tube_under_bogie`` and ``state.gap_error``.
    """
    step = op.step
    offsets = step.pod.offsets
    span_length = op.span_length
    u = state.u
    steps = state.steps
    s0 = state.window_start
    nb = offsets.shape[0]
    n = u.shape[1]
    steps[b] += 1
    xc = step.x_start + step.speed * step.dt * steps[b]
    origin = s0[b] * span_length
    coupled_step(step, (u[b], state.v[b], state.a[b]), (state.z[b], state.zd[b], state.zdd[b]),
                 xc - origin, forces_b, state.forces[b], scratch)
    x_last = xc + offsets[nb - 1] - origin
    shift = op.shift_dofs
    if (op.window_spans < op.n_spans_total and x_last > (op.window_behind + 1) * span_length
            and s0[b] + op.window_spans < op.n_spans_total):
        for arr in (u, state.v, state.a):
            for i in range(n - shift):
                arr[b, i] = arr[b, i + shift]
            for i in range(n - shift, n):
                arr[b, i] = 0.0
        s0[b] += 1
        origin = s0[b] * span_length
    dofs = scratch.dofs
    wts = scratch.weights
    geom = step.geometry
    w_out = state.tube_under_bogie
    e_out = state.gap_error
    z = state.z
    profile = state.profiles[b]
    surface = scratch.surface
    for i in range(nb):
        xg = xc + offsets[i]
        shape_at(geom, xg - origin, dofs, wts)
        w = 0.0
        for q in range(4):
            w += wts[q] * u[b, dofs[q]]
        w_out[b, i] = w
        r = (surface[i] if surface_known
             else interp_uniform(op.profile_x0, op.profile_dx, profile, xg))
        e_out[b, i] = z[b, i] - w - r


@njit(**NJIT_OPTIONS)
def predict_gap_errors(
    op: BatchOperator, state: BatchState, b: int, w_prev: np.ndarray, surface: np.ndarray,
    e_out: np.ndarray
) -> None:
    r"""Gap errors [m] of pod ``b``'s bogies at ``t + dt``, predicted before its step (n,).

    ``e = z - w - r`` (as :func:`batch_step_one` computes it after the step), each term
    predicted by what is known at ``t``:

    * the bogie: its Newmark state advanced with the acceleration held,
      :math:`z^* = z + \Delta t\,\dot z + \tfrac12 \Delta t^2 \ddot z` (the
      average-acceleration step with :math:`\ddot z_{k+1} = \ddot z_k`; local error
      :math:`\tfrac14 \Delta t^2 (\ddot z_{k+1} - \ddot z_k)`);
    * the tube's deflection under the moving bogie, smooth in time: extrapolated linearly,
      :math:`w^* = 2 w_k - w_{k-1}`;
    * the surface irregularity: exact, ``surface`` (n,) from :func:`surface_ahead` (the
      pod's speed is fixed). The profile is linear between grid points 0.1 m apart (0.3 m
      per step at 300 m/s), so it is the term that must not be extrapolated.

    ``w_prev`` (n,) holds :math:`w_{k-1}` and is overwritten with :math:`w_k`
    (``state.tube_under_bogie[b]``); nothing else is changed.
    """
    h = op.step.dt
    hh = 0.5 * h * h
    for i in range(e_out.shape[0]):
        w = state.tube_under_bogie[b, i]
        z = state.z[b, i] + h * state.zd[b, i] + hh * state.zdd[b, i]
        e_out[i] = z - (2.0 * w - w_prev[i]) - surface[i]
        w_prev[i] = w


@njit(**NJIT_OPTIONS)
def batch_step(
    op: BatchOperator, state: BatchState, scratch: Scratch, forces: np.ndarray, active: np.ndarray
) -> None:
    """:func:`batch_step_one` for every pod with ``active[b]``; ``forces`` (B, n) [N]."""
    for b in range(state.u.shape[0]):
        if active[b]:
            batch_step_one(op, state, scratch, b, forces[b])


def specialize(kernel: Any, *args: Any) -> Callable[..., Any]:
    """The compiled entry point of ``kernel`` for the types of ``args``, resolved once.

    Numba's dispatcher works out the argument types on every call, which for the nested
    ``NamedTuple`` containers of :mod:`hyperloop_env.operators` costs microseconds per call;
    the env calls its kernels with containers whose types never change, so it resolves them
    once here (from the disk cache when compiled before). Every later call must pass
    arguments of exactly these types (dtype, ndim, C layout): the entry point does not check.
    """
    sig = tuple(numba.typeof(a) for a in args)
    return kernel.compile(sig)

