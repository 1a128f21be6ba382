r"""Non-causal optimum of the scorecard cost: a reference for the scorecard, not a controller.

For one episode of ``Hyperloop-v0`` (a configuration and a guideway surface), this module
computes the cost that a pod could reach if it knew the surface under every bogie for the
whole episode in advance and its magnets had no force limits (``bound``), the optimal force
sequence and state trajectory that reach it, and the optimal *law* (time-varying gains and
feed-forward) replayed closed-loop in the env with the force limits on (``bound-replay``,
:class:`NonCausalReplay`). Both are **non-causal references**: they use the future guideway
and the tube's future response, which no sensor gives. They show how much of the cost is
left for any controller, causal or learned, to remove; they are not controllers to ship.

Cost
----
The scorecard's episode cost (:mod:`baselines.scorecard`: the sum over the episode's steps of
minus the env reward, :class:`~hyperloop_env.envs.hyperloop_v0.HyperloopEnv`), per step

.. math::

    \ell_k = \frac{w_{gap}}{n} \sum_i \Big(\frac{e_{i,k}}{g_s}\Big)^2
           + w_{acc} \Big(\frac{a_{B,k}}{a_s}\Big)^2
           + \frac{w_{effort}}{n} \sum_i \Big(\frac{F_{i,k} - F^{st}_i}{F^{st}_i}\Big)^2 ,

``g_s = gap_cost_scale``, ``a_s = acc_cost_scale``, for ``k = 1 .. T`` (``T`` the episode's
steps). Gap error ``e_i = z_i - d_i`` with the surface ``d_i = w(x_i) + r(x_i)`` (tube
deflection plus irregularity; :mod:`hyperloop_env.conventions`).

Pod model (exact)
-----------------
The pod is the simulator's own :class:`~hyperloop_env.pod.PodModel`, in deviations from its
static pose under the static forces (``q = z - z_ref``, ``u = F - F^{st}``), discretised as the
LQG of :mod:`baselines.lqg` does (:func:`~baselines.lqg.surface_model_continuous`, its pod
block, and :func:`~baselines.lqg.newmark_discretisation`): Newmark average acceleration is the
trapezoidal rule, ``x_{k+1} = A_d x_k + B_h (u_k + u_{k+1})`` with ``x = [q, \dot q]``. With
the state ``X_k = [x_k, u_k]`` (``3 n + 4`` states) and the input ``v_k = u_{k+1}`` (the
force of the next step) the model is ``X_{k+1} = A X_k + B v_k``, exactly the simulator's
pod step (``tests/test_bound.py`` checks it to round-off against the simulator), and the cost
of step ``k + 1`` is ``|C_z X_k + D_z v_k - y_k|^2`` with ``y_k`` carrying the surface
``d_{k+1}`` on the gap rows.

LQ problem with the surface fed forward
---------------------------------------
With the surface ``d`` known for the whole episode, the finite-horizon problem
``min_v sum_{k=0}^{T-1} |C_z X_k + D_z v_k - y_k|^2`` (no terminal cost: the episode ends) is
solved by the backward Riccati recursion with its affine term: value
``V_k(X) = X^T P_k X - 2 s_k^T X + c_k``, ``P_T = 0``, ``s_T = 0``,

.. math::

    H = R + B^T P_{k+1} B,\quad K_k = H^{-1}(N^T + B^T P_{k+1} A),\quad
    P_k = Q + A^T P_{k+1} A - (N^T + B^T P_{k+1} A)^T K_k,

    s_k = (A - B K_k)^T s_{k+1} + C_z^T y_k - K_k^T D_z^T y_k,\qquad
    \kappa_k = H^{-1}(D_z^T y_k + B^T s_{k+1}),

and the optimal law ``v_k = -K_k X_k + \kappa_k`` (``Q = C_z^T C_z``, ``N = C_z^T D_z``,
``R = D_z^T D_z``). ``K_k`` depends only on the steps to go, so one gain sequence serves every
episode of a configuration (stored until it has converged to the stationary gain).

Tube response: fixed point
--------------------------
The forces bend the tube, and the tube's deflection is part of the surface. The surface of a
force sequence comes from the project's own coupled simulator
(:class:`~hyperloop_env.batch.BatchSimulator` with the env's tube window, driven by the
prescribed forces and no force limit; the tube is linear in the forces, so negative forces,
which the magnet model clips, are run as the difference of two non-negative sequences).
Starting from the surface under the static forces, the LQ problem and the tube response are
iterated, ``d^{(j)} = w(F^{(j)}) + r`` and ``F^{(j+1)} = LQ(d^{(j)})``, to a fixed point: the
optimal forces for the surface they themselves produce. The iteration contracts by a factor
of about 0.03 to 0.05 per step (the tube's deflection under a force change is small next to
the bogie's own response), so 7 or 8 LQ solves reach a relative force change of 1e-9.

The fixed point treats the tube's response as given: it is not exactly the optimum of the
coupled problem, whose forces would also exploit how they bend the tube. On a small coarse
tube where the coupled problem can be solved exactly (tube in the LQ state,
``tests/test_bound.py``) the fixed point lies 0.06 to 0.11 % above the coupled optimum, and
random force perturbations show a first-order part of at most a few percent of the
second-order rise. So ``bound`` is the non-causal optimum to about 0.1 %, from above.

Limits: ``frame_skip = 1`` (the scorecard's physics step), ``action_mode = "direct"`` for the
replay, and Newmark average acceleration (``newmark_alpha = 1/4``, ``newmark_delta = 1/2``).

See Also
--------
baselines.lqg : the causal LQG whose discretisation this reuses.
baselines.scorecard : the cost that is bounded.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hyperloop_env.batch import BatchSimulator
from hyperloop_env.envs.core import EnvConfig, HyperloopCore
from hyperloop_env.params import ParameterError
from hyperloop_env.pod import PodModel

from .base import Controller, env_config
from .lqg import newmark_discretisation, surface_model_continuous

__all__ = [
    "ForceEvaluation",
    "LQSolution",
    "NonCausalBound",
    "NonCausalLaw",
    "NonCausalReplay",
    "PodStepModel",
    "SurfaceRun",
    "bound_replay",
    "cached_bound",
    "check_config",
    "episode_profile",
    "episode_steps",
    "evaluate_forces",
    "initial_state",
    "noncausal_bound",
    "pod_step_model",
    "run_forces",
    "solve_lq",
]

#: Fixed point stopped when the largest force change of an iteration is below this fraction
#: of the largest force deviation from static (1e-9: far below any cost digit reported).
FIXED_POINT_TOL = 1e-9

#: Gains stored by steps to go until two consecutive ones differ by less than this relative
#: amount (then the stationary gain serves the rest of the horizon).
GAIN_TOL = 1e-13


# ------------------------------------------------------------------------------------------
# exact discrete pod model with the scorecard cost as an output
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Gains:
    """Riccati gains by steps to go ``j = 1 .. J`` (index ``j - 1``), scaled coordinates."""

    K: np.ndarray      # (J, n, nx)
    Hinv: np.ndarray   # (J, n, n)
    converged: bool    # K[J - 1] is the stationary gain (to GAIN_TOL)


@dataclass(frozen=True)
class PodStepModel:
    r"""Exact one-step pod model and scorecard cost of a configuration (module docstring).

    ``X_{k+1} = A X_k + B v_k`` with ``X = [q (n+2), \dot q (n+2), u (n)]`` [m, rad, m/s,
    rad/s, N] (deviations from ``z_ref`` and the static forces) and ``v_k = u_{k+1}`` [N];
    weighted cost outputs ``C_z X_k + D_z v_k - y_k`` whose rows are the gap (n), body
    acceleration (1) and effort (n) terms of step ``k + 1``. Matrices are held in scaled
    coordinates ``X = T_x X_s``, ``v = T_u v_s`` (mm, 50 mm/s, static forces) for the
    Riccati recursion; :meth:`gain` and :class:`NonCausalLaw` give SI.

    Attributes
    ----------
    n : int
        Bogies.
    A, B, Cz, Dz : ndarray
        Scaled model, shapes (nx, nx), (nx, n), (2n+1, nx), (2n+1, n).
    tx, tu : ndarray, shapes (nx,), (n,)
        Scales of state and input [SI].
    z_ref : ndarray, shape (n+2,)
        Static pose under the static forces [m, rad] (:meth:`PodModel.static_state` at 0).
    f_static : ndarray, shape (n,)
        Static forces [N].
    w_gap_row : float
        Weight of a gap row, ``sqrt(w_gap / n) / gap_cost_scale`` [1/m].
    w_acc_row : float
        Weight of the acceleration row, ``sqrt(w_acc) / acc_cost_scale`` [s^2/m].
    """

    n: int
    A: np.ndarray
    B: np.ndarray
    Cz: np.ndarray
    Dz: np.ndarray
    tx: np.ndarray
    tu: np.ndarray
    z_ref: np.ndarray
    f_static: np.ndarray
    w_gap_row: float
    w_acc_row: float
    gains: _Gains = field(repr=False)

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    def state(self, z: np.ndarray, zd: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Model state ``X`` [SI] from a simulator pod state and applied forces, shape (nx,)."""
        return np.r_[np.asarray(z, float) - self.z_ref, zd, np.asarray(forces, float)
                     - self.f_static]

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Next state ``X_{k+1}`` [SI] (nx,) from ``X_k`` and the next force deviation ``u`` [N]."""
        return self.tx * (self.A @ (x / self.tx) + self.B @ (u / self.tu))

    def gain(self, steps_to_go: int) -> np.ndarray:
        """Optimal feedback gain [SI] with ``steps_to_go`` steps left, shape (n, nx)."""
        Ks = self.gains.K[min(steps_to_go, self.gains.K.shape[0]) - 1]
        return Ks * (self.tu[:, None] / self.tx[None, :])

    def targets(self, surface: np.ndarray) -> np.ndarray:
        """Scaled output targets ``y_k`` (T, 2n+1) for the surface ``d`` (T, n) [m] at steps
        ``1 .. T``."""
        n = self.n
        y = np.zeros((surface.shape[0], 2 * n + 1))
        y[:, :n] = self.w_gap_row * (surface - self.z_ref[None, :n])
        return y


_MODELS: dict = {}


def pod_step_model(config: EnvConfig, horizon: int) -> PodStepModel:
    """:class:`PodStepModel` of ``config`` with Riccati gains for up to ``horizon`` steps.

    Cached by the configuration fields it depends on (pod, dt, speed, cost weights); a
    longer horizon than cached extends the gains.
    """
    check_config(config)
    key = (config.pod, float(config.dt), float(config.speed), float(config.w_gap),
           float(config.w_acc), float(config.w_effort), float(config.gap_cost_scale),
           float(config.acc_cost_scale))
    model = _MODELS.get(key)
    if model is None or (model.gains.K.shape[0] < horizon
                         and not model.gains.converged):
        model = _build_model(config, horizon)
        if len(_MODELS) >= 8:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = model
    return model


def check_config(config: EnvConfig) -> None:
    """Raise :class:`~hyperloop_env.params.ParameterError` (one line) for a configuration the
    bound does not cover: ``frame_skip != 1`` or a Newmark scheme other than the trapezoid."""
    if int(config.frame_skip) != 1:
        raise ParameterError(f"frame_skip={config.frame_skip} is invalid for the non-causal "
                             "bound: allowed is 1 (the scorecard's physics step)")
    run = config.run
    if (run.newmark_alpha, run.newmark_delta) != (0.25, 0.5):
        raise ParameterError("newmark (alpha, delta) = "
                             f"({run.newmark_alpha}, {run.newmark_delta}) is invalid for the "
                             "bound: allowed is (0.25, 0.5) (trapezoidal rule)")


def _build_model(cfg: EnvConfig, horizon: int) -> PodStepModel:
    pod = PodModel(cfg.pod)
    n, nq = pod.n_bogies, pod.n_dofs
    nx2 = 2 * nq
    fs = np.asarray(cfg.static_forces, dtype=float)
    z_ref = pod.static_state(np.zeros(n))
    if not np.allclose(pod.equilibrium_forces(z_ref), fs, rtol=1e-9, atol=0.0):
        raise ParameterError("static forces do not hold the pod at its static pose: the "
                             "bound needs the static shares of the weight")
    Ac, Bc, _, Cacc, Dacc, _ = surface_model_continuous(cfg.pod, float(cfg.speed))
    # pod block of the LQG's design model: q_r = q and p on a rigid flat surface
    Ad, Bd = newmark_discretisation(Ac[:nx2, :nx2], Bc[:nx2], float(cfg.dt))
    Bh = 0.5 * Bd
    nx = nx2 + n
    A = np.zeros((nx, nx))
    A[:nx2, :nx2] = Ad
    A[:nx2, nx2:] = Bh
    B = np.zeros((nx, n))
    B[:nx2] = Bh
    B[nx2:] = np.eye(n)
    # outputs of step k+1 in terms of X_k, v_k: x_{k+1} = Phi X_k + Bh v_k
    Phi = A[:nx2]
    ca = Cacc[n:n + 1, :nx2]          # body heave acceleration row
    da = Dacc[n:n + 1]
    wg = math.sqrt(cfg.w_gap / n) / cfg.gap_cost_scale
    wa = math.sqrt(cfg.w_acc) / cfg.acc_cost_scale
    wr = math.sqrt(cfg.w_effort / n) / fs
    Cz = np.vstack([wg * Phi[:n], wa * (ca @ Phi), np.zeros((n, nx))])
    Dz = np.vstack([wg * Bh[:n], wa * (ca @ Bh + da), np.diag(wr)])
    lmax = float(np.max(np.abs(cfg.pod.offsets)))
    pos = np.r_[np.full(n + 1, 1e-3), 1e-3 / lmax]
    tx = np.r_[pos, 50.0 * pos, fs]
    tu = fs.copy()
    As = A * (tx[None, :] / tx[:, None])
    Bs = B * (tu[None, :] / tx[:, None])
    Czs = Cz * tx[None, :]
    Dzs = Dz * tu[None, :]
    gains = _riccati(As, Bs, Czs, Dzs, horizon)
    for arr in (As, Bs, Czs, Dzs, tx, tu, z_ref, fs):
        arr.setflags(write=False)
    return PodStepModel(n=n, A=As, B=Bs, Cz=Czs, Dz=Dzs, tx=tx, tu=tu, z_ref=z_ref,
                        f_static=fs, w_gap_row=wg, w_acc_row=wa, gains=gains)


def _riccati(A, B, Cz, Dz, horizon: int) -> _Gains:
    """Backward Riccati recursion (module docstring) for up to ``horizon`` steps to go."""
    Q, N, R = Cz.T @ Cz, Cz.T @ Dz, Dz.T @ Dz
    nx = B.shape[0]
    P = np.zeros((nx, nx))
    Ks, Hs = [], []
    converged = False
    for _ in range(horizon):
        H = R + B.T @ P @ B
        G = N.T + B.T @ P @ A
        Hinv = np.linalg.inv(0.5 * (H + H.T))
        K = Hinv @ G
        P = Q + A.T @ P @ A - G.T @ K
        P = 0.5 * (P + P.T)
        if Ks and np.max(np.abs(K - Ks[-1])) <= GAIN_TOL * np.max(np.abs(K)):
            converged = True
            break
        Ks.append(K)
        Hs.append(Hinv)
    g = _Gains(K=np.array(Ks), Hinv=np.array(Hs), converged=converged)
    for arr in (g.K, g.Hinv):
        arr.setflags(write=False)
    return g


# ------------------------------------------------------------------------------------------
# the LQ problem for a given surface
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NonCausalLaw:
    r"""The optimal law of one episode, ``v_k = -K_{T-k} X_k + \kappa_k`` (non-causal).

    ``\kappa_k`` feeds the whole future surface forward; it is only known with the episode's
    guideway in hand. See :class:`NonCausalReplay` to run it in the env.

    Attributes
    ----------
    model : PodStepModel
    feedforward : ndarray, shape (T, n)
        ``\kappa_k`` [N].
    x0 : ndarray, shape (nx,)
        Initial state [SI].
    """

    model: PodStepModel
    feedforward: np.ndarray
    x0: np.ndarray

    @property
    def horizon(self) -> int:
        return self.feedforward.shape[0]

    def force_deviation(self, k: int, x: np.ndarray) -> np.ndarray:
        """``u_{k+1} = F_{k+1} - F^{st}`` [N] (n,) from the state ``x`` (nx,) [SI] at step k."""
        return -self.model.gain(self.horizon - k) @ x + self.feedforward[k]


@dataclass(frozen=True)
class LQSolution:
    """Optimal open-loop solution of the LQ problem for one surface (SI).

    ``forces`` (T, n) [N] applied at steps 1..T, ``states`` (T+1, nx) ``X_0 .. X_T``,
    ``costs`` (T, 3) gap, acceleration and effort terms of steps 1..T, ``cost`` their sum,
    ``law`` the feedback law.
    """

    forces: np.ndarray
    states: np.ndarray
    costs: np.ndarray
    cost: float
    law: NonCausalLaw


def solve_lq(model: PodStepModel, surface: np.ndarray, x0: np.ndarray) -> LQSolution:
    """Finite-horizon LQ optimum with the ``surface`` (T, n) [m] (steps 1..T) fed forward.

    Parameters
    ----------
    model : PodStepModel
        From :func:`pod_step_model` with a horizon of at least T.
    surface : ndarray, shape (T, n)
        ``d = w + r`` under each bogie at steps 1..T [m], treated as known and fixed.
    x0 : ndarray, shape (nx,)
        Initial state [SI] (:meth:`PodStepModel.state`).
    """
    d = np.asarray(surface, dtype=float)
    T, n = d.shape
    if n != model.n:
        raise ValueError(f"surface.shape={d.shape} is invalid: allowed is (T, {model.n})")
    g = model.gains
    J = g.K.shape[0]
    if J < T and not g.converged:
        raise ValueError(f"horizon T={T} is invalid: the model has gains for {J} steps")
    A, B, Cz, Dz = model.A, model.B, model.Cz, model.Dz
    y = model.targets(d)
    qv = y @ Cz          # (T, nx): C_z^T y_k
    rv = y @ Dz          # (T, n):  D_z^T y_k
    AT, BT = A.T, B.T
    s = np.zeros(model.nx)
    kff = np.zeros((T, n))
    for k in range(T - 1, -1, -1):
        j = min(T - k, J) - 1
        K, Hinv = g.K[j], g.Hinv[j]
        gk = rv[k] + BT @ s
        kk = Hinv @ gk
        kff[k] = kk
        s = AT @ s - K.T @ (BT @ s) + qv[k] - K.T @ rv[k]
    xs = np.asarray(x0, float) / model.tx
    X = np.zeros((T + 1, model.nx))
    V = np.zeros((T, n))
    X[0] = xs
    for k in range(T):
        j = min(T - k, J) - 1
        V[k] = -g.K[j] @ X[k] + kff[k]
        X[k + 1] = A @ X[k] + B @ V[k]
    costs = _cost_terms(_cost_outputs(model, X, V, y), n)
    law = NonCausalLaw(model=model, feedforward=kff * model.tu[None, :],
                       x0=np.asarray(x0, float).copy())
    return LQSolution(forces=V * model.tu[None, :] + model.f_static[None, :],
                      states=X * model.tx[None, :], costs=costs, cost=float(costs.sum()), law=law)


def _cost_outputs(model: PodStepModel, Xs: np.ndarray, Vs: np.ndarray,
                  y: np.ndarray) -> np.ndarray:
    """Weighted cost outputs (T, 2n+1) of scaled states ``Xs`` (T+1 or T, nx), inputs (T, n)."""
    T = Vs.shape[0]
    return Xs[:T] @ model.Cz.T + Vs @ model.Dz.T - y


def _cost_terms(Z: np.ndarray, n: int) -> np.ndarray:
    """Gap, acceleration and effort terms (T, 3) of the weighted outputs ``Z`` (T, 2n+1)."""
    return np.stack([np.sum(Z[:, :n] ** 2, axis=1), Z[:, n] ** 2,
                     np.sum(Z[:, n + 1:] ** 2, axis=1)], axis=1)


# ------------------------------------------------------------------------------------------
# the project's coupled simulator driven by a prescribed force sequence
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SurfaceRun:
    """The simulator (env's tube and window, no force limit) under prescribed forces.

    Attributes (rows are steps 1..T)
    ----------
    surface : ndarray, shape (T, n)
        ``d = w + r`` under each bogie [m].
    gap_error : ndarray, shape (T, n) or None
        Simulated gap errors [m]; ``None`` when forces were negative (the magnet model clips
        them, so only the tube, which is linear in the forces, was run).
    body_acc : ndarray, shape (T,) or None
        Simulated body heave acceleration [m/s^2] (``None`` as ``gap_error``).
    """

    surface: np.ndarray
    gap_error: np.ndarray | None
    body_acc: np.ndarray | None


_GRIDS: dict = {}


def _profile_grid(config: EnvConfig) -> tuple[float, float, int]:
    """The env's guideway profile grid ``(x0, dx, n_samples)`` [m, m, -] for ``config``,
    read from a one-pod :class:`~hyperloop_env.envs.core.HyperloopCore` (so it is the env's
    own grid, and a profile the env drew fits it); cached by configuration."""
    key = repr(config)
    grid = _GRIDS.get(key)
    if grid is None:
        sim = HyperloopCore(config, 1).sim
        grid = (float(sim.operator.profile_x0), float(sim.operator.profile_dx),
                int(sim.state.profiles.shape[1]))
        if len(_GRIDS) >= 8:
            _GRIDS.pop(next(iter(_GRIDS)))
        _GRIDS[key] = grid
    return grid


def _simulator(config: EnvConfig, n_envs: int) -> BatchSimulator:
    """The env's simulator (same tube, window, grid) without the magnet's force limit."""
    magnet = replace(config.magnet, force_max=math.inf)
    return BatchSimulator(config.tube, config.pod, config.run, magnet, n_envs=n_envs,
                          window_spans=config.tube_window, window_behind=config.window_behind,
                          profile_grid=_profile_grid(config))


def episode_steps(config: EnvConfig) -> int:
    """Steps of one episode: the traverse, or ``max_episode_steps`` if shorter."""
    sim = _simulator(config, 1)
    T = sim.traverse_steps
    return T if config.max_episode_steps is None else min(T, int(config.max_episode_steps))


def run_forces(config: EnvConfig, profile: np.ndarray | None,
               forces: np.ndarray) -> SurfaceRun:
    """Run the coupled simulator with the magnet ``forces`` (T, n) [N] at steps 1..T.

    ``profile`` is the irregularity on the simulator's profile grid (``None``: smooth), as
    the env draws it (:func:`episode_profile`). Negative forces (which a magnet cannot give)
    are run on the tube alone, as ``w(F) = w(F^+) - w(F^-)``.
    """
    f = np.asarray(forces, dtype=float)
    neg = bool(np.any(f < 0.0))
    sim = _simulator(config, 2 if neg else 1)
    sim.reset(0, profile)
    T, n = f.shape
    surf = np.zeros((T, n))
    gap = np.zeros((T, n))
    acc = np.zeros(T)
    req = np.zeros((sim.n_envs, n))
    pos, negf = np.maximum(f, 0.0), np.maximum(-f, 0.0)
    st = sim.state
    for k in range(T):
        req[0] = pos[k]
        if neg:
            req[1] = negf[k]
        sim.step(req)
        surf[k] = st.z[0, :n] - st.gap_error[0]
        if neg:
            surf[k] -= st.tube_under_bogie[1]
        gap[k] = st.gap_error[0]
        acc[k] = st.zdd[0, n]
    return SurfaceRun(surface=surf, gap_error=None if neg else gap,
                      body_acc=None if neg else acc)


def episode_profile(guideway: str, seed: int | None, guideway_profile=None,
                    **env_kwargs) -> tuple[EnvConfig, np.ndarray | None]:
    """The configuration and irregularity of the episode ``Hyperloop-v0`` draws for ``seed``.

    Builds the vector env the scorecard builds (one pod) and resets it with ``seed``, so the
    profile is bit-identical to the scorecard's; ``None`` for ``guideway="smooth"``. With
    ``guideway_profile`` (a :class:`~hyperloop_env.guideway.GuidewayProfile`, e.g. measured)
    the env is reset on that surface (``options={"profile": ...}``) as the scorecard's
    ``--profile`` runs do, and ``guideway`` is only a label.
    """
    from hyperloop_env.envs import HyperloopVectorEnv

    if guideway_profile is not None:
        guideway = "smooth"
    venv = HyperloopVectorEnv(num_envs=1, guideway=guideway, **env_kwargs)
    venv.reset(seed=[0 if seed is None else int(seed)],
               options=None if guideway_profile is None else {"profile": guideway_profile})
    prof = venv.core.sim.state.profiles[0]
    prof = None if not np.any(prof) else prof.copy()
    return venv.config, prof


# ------------------------------------------------------------------------------------------
# the bound: LQ optimum and tube response at a fixed point
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NonCausalBound:
    """Non-causal optimum of one episode's scorecard cost, without force limits.

    Not a controller: it knows the surface under every bogie for the whole episode.

    Attributes (rows are steps 1..T unless noted)
    ----------
    cost : float
        Episode cost of :attr:`forces` with the tube's response to them (the ``bound`` row).
    costs : ndarray, shape (T, 3)
        Its gap, acceleration and effort terms per step.
    forces : ndarray, shape (T, n)
        Optimal magnet forces [N].
    states : ndarray, shape (T+1, nx)
        Model states ``X_0 .. X_T`` [SI] (:class:`PodStepModel`).
    gap_error : ndarray, shape (T, n)
        Gap errors [m]; ``body_acc`` (T,) body heave acceleration [m/s^2].
    surface : ndarray, shape (T, n)
        ``w + r`` under each bogie with the tube loaded by :attr:`forces` [m].
    law : NonCausalLaw
        Gains and feed-forward of the last LQ solve (replay: :class:`NonCausalReplay`).
    iterations : int
        Tube-response iterations (LQ solves) to the fixed point.
    changes : tuple of float
        Largest force change of each iteration over the largest force deviation.
    lq_cost : float
        Cost of the last LQ solve on the surface it was given (equals ``cost`` at the fixed
        point).
    wall_s : float
        Wall time of the computation [s].
    """

    cost: float
    costs: np.ndarray
    forces: np.ndarray
    states: np.ndarray
    gap_error: np.ndarray
    body_acc: np.ndarray
    surface: np.ndarray
    law: NonCausalLaw
    iterations: int
    changes: tuple
    lq_cost: float
    wall_s: float

    @property
    def contraction(self) -> float:
        """Median ratio of consecutive force changes (the fixed point's contraction rate)."""
        c = np.asarray(self.changes)
        if c.size < 3:
            return float("nan")
        return float(np.median(c[2:] / c[1:-1]))


def initial_state(config: EnvConfig, profile: np.ndarray | None,
                  model: PodStepModel) -> np.ndarray:
    """Model state [SI] of the env's pod at ``t = 0`` (static equilibrium over the profile)."""
    sim = _simulator(config, 1)
    sim.reset(0, profile)
    st = sim.state
    return model.state(st.z[0], st.zd[0], st.forces[0])


@dataclass(frozen=True)
class ForceEvaluation:
    """Scorecard cost of a force sequence, no force limits (rows: steps 1..T).

    ``costs`` (T, 3) gap, acceleration and effort terms; ``states`` (T+1, nx) model states
    [SI]; ``gap_error`` (T, n) [m]; ``body_acc`` (T,) [m/s^2]; ``surface`` (T, n) ``w + r``
    with the tube loaded by the forces [m].
    """

    costs: np.ndarray
    states: np.ndarray
    gap_error: np.ndarray
    body_acc: np.ndarray
    surface: np.ndarray

    @property
    def cost(self) -> float:
        return float(self.costs.sum())


def evaluate_forces(config: EnvConfig, profile: np.ndarray | None,
                    forces: np.ndarray, surface: np.ndarray | None = None) -> ForceEvaluation:
    """The scorecard cost of the magnet ``forces`` (T, n) [N] at steps 1..T, unclipped.

    The pod follows the exact model from the env's initial state; the surface is the
    simulator's tube loaded by the forces (:func:`run_forces`) plus the irregularity, or
    the given ``surface`` (T, n) [m] held fixed (the LQ problem's own cost).
    """
    f = np.asarray(forces, dtype=float)
    T = f.shape[0]
    model = pod_step_model(config, T)
    n = model.n
    if surface is None:
        surface = run_forces(config, profile, f).surface
    Vs = (f - model.f_static[None, :]) / model.tu[None, :]
    Xs = np.zeros((T + 1, model.nx))
    Xs[0] = initial_state(config, profile, model) / model.tx
    A, B = model.A, model.B
    for k in range(T):
        Xs[k + 1] = A @ Xs[k] + B @ Vs[k]
    Z = _cost_outputs(model, Xs, Vs, model.targets(surface))
    return ForceEvaluation(costs=_cost_terms(Z, n), states=Xs * model.tx[None, :],
                           gap_error=Z[:, :n] / model.w_gap_row,
                           body_acc=Z[:, n] / model.w_acc_row, surface=surface)


def noncausal_bound(config: EnvConfig, profile: np.ndarray | None = None,
                    max_iter: int = 50, tol: float = FIXED_POINT_TOL) -> NonCausalBound:
    """Non-causal optimum of the scorecard cost of one episode (module docstring).

    Parameters
    ----------
    config : EnvConfig
        The env's configuration (``frame_skip = 1``).
    profile : ndarray or None
        Irregularity on the simulator's profile grid, as the env draws it
        (:func:`episode_profile`); ``None`` for the smooth guideway.
    max_iter : int
        Most tube-response iterations; ``RuntimeError`` if the fixed point is not reached.
    tol : float
        Stop when the largest force change is below ``tol`` times the largest force
        deviation from static.

    Returns
    -------
    NonCausalBound

    Examples
    --------
    >>> cfg, prof = episode_profile("german-low", 1000, n_spans=4)       # doctest: +SKIP
    >>> b = noncausal_bound(cfg, prof)                                   # doctest: +SKIP
    >>> b.cost, b.iterations                                             # doctest: +SKIP
    """
    t0 = time.perf_counter()
    T = episode_steps(config)
    model = pod_step_model(config, T)
    x0 = initial_state(config, profile, model)
    forces = np.tile(model.f_static, (T, 1))
    changes = []
    sol = None
    for _ in range(max_iter):
        surface = run_forces(config, profile, forces).surface
        sol = solve_lq(model, surface, x0)
        dev = float(np.max(np.abs(sol.forces - model.f_static)))
        change = float(np.max(np.abs(sol.forces - forces))) / max(dev, 1e-300)
        changes.append(change)
        forces = sol.forces
        if change < tol:
            break
    else:
        raise RuntimeError(f"non-causal bound: tube-response fixed point not reached in "
                           f"{max_iter} iterations (last change {changes[-1]:.3g})")
    ev = evaluate_forces(config, profile, forces)
    return NonCausalBound(cost=float(ev.costs.sum()), costs=ev.costs, forces=forces,
                          states=ev.states, gap_error=ev.gap_error, body_acc=ev.body_acc,
                          surface=ev.surface, law=sol.law,
                          iterations=len(changes), changes=tuple(changes), lq_cost=sol.cost,
                          wall_s=time.perf_counter() - t0)


#: bounds by (configuration, profile), shared by the ``bound`` row and its replay
_BOUNDS: dict = {}
#: most bounds kept (a 45-span episode's is ~6 MB; the benchmark has 10 seeds + smooth)
BOUND_CACHE_SIZE = 12


def cached_bound(config: EnvConfig, profile: np.ndarray | None = None) -> NonCausalBound:
    """:func:`noncausal_bound` with the default arguments, cached by configuration and
    profile, so the scorecard's ``bound`` row and ``bound-replay`` compute each episode once."""
    digest = None if profile is None else hashlib.sha1(
        np.ascontiguousarray(profile, dtype=float).tobytes()).hexdigest()
    key = (repr(config), digest)
    b = _BOUNDS.get(key)
    if b is None:
        b = noncausal_bound(config, profile)
        if len(_BOUNDS) >= BOUND_CACHE_SIZE:
            _BOUNDS.pop(next(iter(_BOUNDS)))
        _BOUNDS[key] = b
    return b


# ------------------------------------------------------------------------------------------
# replay of the law in the env (force limits on)
# ------------------------------------------------------------------------------------------
class NonCausalReplay(Controller):
    """Replays the non-causal optimal law in ``Hyperloop-v0``: a reference, not a controller.

    Each batch row follows ``u_{k+1} = -K_{T-k} X_k + kappa_k`` of its episode's
    :class:`NonCausalLaw`. ``X_k`` is propagated with the exact pod model from the forces
    the env actually applies (action clipped to [-1, 1], force to [0, force_max]), so the
    feedback acts on the true pod state while the force limits are on; the feed-forward
    ``kappa`` was computed with the tube's response to the *unclipped* optimal forces. The
    observation is not used.

    Parameters
    ----------
    config : EnvConfig
        ``action_mode="direct"``, ``frame_skip=1``.
    laws : sequence of NonCausalLaw, optional
        One per batch row. Without them, ``env`` must be given: each row's law is then
        computed (:func:`cached_bound`) from the episode the env has just drawn, at the
        row's first action after a reset; that reads the env's guideway and is what makes
        this non-causal. A row whose episode is not at step 0 when its law is wanted (the
        autoreset step of a vector env) gets the static forces until it is.
    env : Hyperloop-v0 env or vector env, optional
    name : str
    """

    name = "bound-replay"

    def __init__(self, config: EnvConfig, laws: Sequence[NonCausalLaw] | None = None,
                 env=None, name: str = "bound-replay") -> None:
        super().__init__(config)
        check_config(config)
        if config.action_mode != "direct":
            raise ParameterError(f"action_mode={config.action_mode!r} is invalid for the "
                                 "bound replay: allowed is 'direct'")
        if laws is None and env is None:
            raise ValueError("NonCausalReplay needs laws or env: allowed is one of them")
        self.name = name
        self._fixed = None if laws is None else list(laws)
        self._core = None if env is None else getattr(env, "unwrapped", env).core
        self.reset(1)

    @classmethod
    def from_env(cls, env, **kwargs) -> NonCausalReplay:
        """Replay for ``env``: each episode's law computed from the guideway it draws."""
        return cls(env_config(env), env=env, **kwargs)

    def _law_of_row(self, b: int) -> NonCausalLaw | None:
        """Law of row ``b``'s episode, or ``None`` while the row is not at its step 0 (the
        step of a vector env's autoreset, whose action the env ignores)."""
        st = self._core.sim.state
        if int(st.steps[b]) != 0:
            return None
        prof = None if not np.any(st.profiles[b]) else st.profiles[b].copy()
        return cached_bound(self.config, prof).law

    def _reset_rows(self, rows: np.ndarray) -> None:
        B = self._batch
        if not hasattr(self, "_x") or len(self._laws) != B:
            self._laws: list[NonCausalLaw | None] = [None] * B
            self._x = np.zeros((B, 3 * self.n + 4))
            self._k = np.zeros(B, dtype=np.int64)
            self._pending = np.ones(B, dtype=bool)
            rows = np.ones(B, dtype=bool)
        self._pending[rows] = True
        self._k[rows] = 0

    def _act(self, obs: np.ndarray) -> np.ndarray:
        B = obs.shape[0]
        if self._fixed is not None and len(self._fixed) != B:
            raise ValueError(f"batch of {B} rows is invalid for {len(self._fixed)} laws: "
                             "allowed is one law per row")
        act = np.zeros((B, self.n), dtype=np.float32)
        for b in range(B):
            if self._pending[b]:
                law = self._fixed[b] if self._fixed is not None else self._law_of_row(b)
                if law is None:  # env row not at an episode start yet: static forces
                    continue
                self._laws[b] = law
                self._x[b] = law.x0
                self._pending[b] = False
            law = self._laws[b]
            k = int(self._k[b])
            if k >= law.horizon:  # past the episode the law was computed for: hold static
                u = np.zeros(self.n)
            else:
                u = law.force_deviation(k, self._x[b])
            a = self.action_from_force(self.f_static + u)
            self._x[b] = law.model.step(self._x[b], self.applied_force(a))
            self._k[b] = k + 1
            act[b] = a
        return act


def bound_replay(env) -> NonCausalReplay:
    """``bound-replay`` for a single or vector ``Hyperloop-v0`` (registry factory)."""
    return NonCausalReplay.from_env(env)
