r"""``lqr-preview``: LQ tracking with the measured preview fed forward, on a Kalman estimate.

A causal controller for ``Hyperloop-v0`` with ``preview="measured"``: it uses the sensor
observation (gaps, accelerations, pitch rate), the preview channels (the surface ahead of
each bogie as the frontmost gap sensor read it) and its own past forces, nothing else.

Design model (exact for the simulator's pod step)
-------------------------------------------------
The pod in the surface-relative coordinates of :mod:`baselines.lqg`,
``xi = [q_r, p, eta]`` (``q_r = q - T d``, absolute rates ``p``, bending ``eta = V^T d`` of
the surface ``d`` under the bogies; :func:`~baselines.lqg.surface_coordinates`), is stepped
with the pod's own Newmark rule (the trapezoidal rule,
:func:`~baselines.lqg.newmark_discretisation`) and the surface's *increment over the step*
``delta_k = d_{k+1} - d_k`` as an exogenous input:

.. math::

    \xi_{k+1} = \Phi \xi_k + G (f_k + f_{k+1}) + E \delta_k, \qquad
    E = [-T;\ 0;\ V^T],

with ``Phi``, ``G`` from the absolute step ``x_{k+1} = A_d x_k + B_h (f_k + f_{k+1})``
through ``x = [q_r + T V eta, p]`` (the rigid part of the surface does not load the pod, so
the map is exact). In the LQ model only, ``eta`` relaxes with time constant ``eta_time``
(its modes must lie inside the unit circle for the Riccati equation). No surface model is
needed between known increments: the increments come from the preview.

LQ tracking with preview (stationary Riccati preview gains)
-----------------------------------------------------------
State ``X = [xi, f_prev, \int e]``, input ``u = f_{k+1} - F_static``; stage cost the
scorecard's (as the LQG: gap, body acceleration with its direct feed-through, effort,
integral), written ``|C_z X + D_z u + F_z delta_k|^2``. With the stationary Riccati solution
``P`` and gain ``K`` of ``(A, B, Q, R, N)`` (``control.dlqr``), the optimal law for a known
future ``delta`` is (the affine value term ``s_k = A_{cl}^T s_{k+1} + \Gamma \delta_k``)

.. math::

    u_k = -K X_k - \sum_{j \ge 0} K^\delta_j \delta_{k+j}, \quad
    K^\delta_0 = H^{-1}(D_z^T F_z + B^T P E_X), \quad
    K^\delta_j = H^{-1} B^T (A_{cl}^T)^{j-1} \Gamma,

``H = R + B^T P B``, ``A_cl = A - B K``, ``\Gamma = (C_z - D_z K)^T F_z + A_{cl}^T P E_X``.
Bogie ``i`` knows ``delta_i(k + j)`` for ``j < P_i = floor(lambda_i)`` (its natural horizon
in steps, capped by the env's ``preview_steps`` and the controller's ``horizon_steps``);
beyond it the increments are predicted by the AR(1) ``delta(k + j + 1) = a delta(k + j)``
from the newest known one (the lead bogie without a forward sensor: from its last measured
increment), ``a = tail_ar``. The gains on the tail are summed once.

Estimator
---------
Stationary Kalman filter (:func:`~baselines.lqg.kalman_gains`) on ``xi`` with the measured
increments as known inputs: the increment of step ``k - 1`` under bogie ``i``
(``-channel_0``: the frontmost sensor's record at bogie ``i``'s last two points) is added
to the prior at step ``k``, then the sensor update (:func:`~baselines.lqg.sensor_model`).
Its process noise is ``delta_noise`` per bogie and step (the tube's change of deflection
between the reading and the bogie's arrival, which the reading cannot see) and the force
uncertainty of the LQG.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from hyperloop_env.envs.core import GAP_SCALE, EnvConfig
from hyperloop_env.params import ParameterError
from hyperloop_env.pod import PodModel

from .lqg import (
    DEFAULT_MEAS_NOISE,
    TUNED_Q_INT,
    KalmanFeedback,
    kalman_gains,
    newmark_discretisation,
    scaled_dlqr,
    sensor_model,
    surface_coordinates,
    surface_model_continuous,
)

__all__ = ["NOSE_LOOKAHEAD", "PreviewController", "PreviewDesign", "design_preview",
           "lqr_preview"]

#: Forward gap sensor of the scorecard's ``lqr-preview`` [m]: a sensor in the pod's nose,
#: 3 m ahead of the lead bogie (the baseline pod's lead bogie sits at its front end; a nose
#: cone of about 3 m carries the sensor). A hardware assumption, not a thesis number.
NOSE_LOOKAHEAD = 3.0

#: Tuned defaults (seeds 2000-2009, 45 spans, 300 m/s; never on the benchmark seeds).
TUNED = {"q_gap": 0.7, "r": 0.1, "tail_ar": 0.75, "delta_noise": 3e-5}


@dataclass(frozen=True)
class PreviewDesign:
    """Matrices of one ``lqr-preview`` design (one physics step ``dt``).

    LQ: ``X = [xi, f_prev, int e]``, ``u = -K X - sum_j Kd[j] delta_{k+j}``, ``Kd`` shape
    (J, n, n) (``Kd[j][:, i]``: gain on bogie i's increment j steps ahead). Estimator:
    ``xi+ = Phi xi + G (f_prev + u) + E delta``, ``y = Ce xi + De f_prev``, filter gain
    ``Mf``.
    """

    n: int
    K: np.ndarray
    Kd: np.ndarray
    Phi: np.ndarray
    G: np.ndarray
    E: np.ndarray
    Ce: np.ndarray
    De: np.ndarray
    Mf: np.ndarray
    poles: np.ndarray

    @property
    def n_xi(self) -> int:
        return self.Phi.shape[0]


def design_preview(config: EnvConfig, *, q_gap: float = TUNED["q_gap"],
                   q_acc: float | None = None, r: float = TUNED["r"],
                   q_int: float = TUNED_Q_INT, delta_noise: float = TUNED["delta_noise"],
                   force_noise: float = 1e-3,
                   meas_noise: tuple[float, float, float, float] = DEFAULT_MEAS_NOISE,
                   horizon: int = 600, eta_time: float = 1.0) -> PreviewDesign:
    """Solve the preview LQ and Kalman problems (module docstring).

    Parameters
    ----------
    config : EnvConfig
        ``frame_skip`` must be 1.
    q_gap, q_acc, r, q_int : float
        Gap, body-acceleration, effort and integral weights, as in
        :func:`~baselines.lqg.design_lqg` but ``q_gap`` and ``r`` in multiples of the env's
        ``w_gap`` and in addition to its ``w_effort``; ``q_acc`` default ``w_acc``.
    delta_noise : float
        Std of the error of a measured surface increment per step [m] (Kalman process noise).
    force_noise, meas_noise
        As in :func:`~baselines.lqg.design_lqg`.
    horizon : int
        Preview gains computed for ``j < horizon`` steps ahead (they decay with ``A_cl``).
    eta_time : float
        Relaxation time [s] of the surface's bending ``eta`` in the LQ model (in truth it
        changes only by the increments; the Riccati equation needs its modes inside the unit
        circle). 1 s is long next to the preview horizon (<= 0.2 s).
    """
    cfg = config
    if int(cfg.frame_skip) != 1:
        raise ParameterError(f"frame_skip={cfg.frame_skip} is invalid for lqr-preview: "
                             "allowed is 1 (the preview is per physics step)")
    key = (cfg.pod, float(cfg.dt), float(cfg.speed), float(cfg.w_gap), float(cfg.w_acc),
           float(cfg.w_effort), float(cfg.gap_cost_scale), float(cfg.acc_cost_scale),
           float(cfg.sensor_noise), q_gap, q_acc, r, q_int, delta_noise, force_noise,
           tuple(meas_noise), int(horizon), float(eta_time))
    if key in _DESIGNS:
        return _DESIGNS[key]
    model = PodModel(cfg.pod)
    n, nq = model.n_bogies, model.n_dofs
    h = float(cfg.dt)
    fstat = np.asarray(cfg.static_forces, dtype=float)
    T, V, _ = surface_coordinates(model)
    m = V.shape[1]
    Ac, Bc, _, Cacc, Dacc, _ = surface_model_continuous(cfg.pod, float(cfg.speed))
    nxi = 2 * nq + m
    Cacc = Cacc[:, :nxi]                    # accelerations on xi = [q_r, p, eta]
    Ad, Bd = newmark_discretisation(Ac[:2 * nq, :2 * nq], Bc[:2 * nq], h)
    Bh = 0.5 * Bd
    J = np.zeros((2 * nq, nxi))             # absolute x = J xi (surface taken as V eta)
    J[:, :2 * nq] = np.eye(2 * nq)
    J[:nq, 2 * nq:] = T @ V
    Phi = np.zeros((nxi, nxi))
    Phi[:2 * nq] = Ad @ J
    Phi[:nq, 2 * nq:] -= T @ V
    Phi[2 * nq:, 2 * nq:] = np.eye(m)
    G = np.zeros((nxi, n))
    G[:2 * nq] = Bh
    E = np.zeros((nxi, n))
    E[:nq] = -T
    E[2 * nq:] = V.T

    # ---- LQ: X = [xi, f_prev, int e] ----------------------------------------------------
    nx = nxi + 2 * n
    i_f, i_i = nxi, nxi + n
    A = np.zeros((nx, nx))
    A[:nxi, :nxi] = Phi
    # the bending eta is driven by the increments only (uncontrollable, eigenvalue 1): the LQ
    # model lets it relax over ``eta_time`` so that the Riccati equation has a solution
    A[2 * nq:nxi, 2 * nq:nxi] *= math.exp(-h / eta_time)
    A[:nxi, i_f:i_i] = G
    A[i_f:i_i] = 0.0
    A[i_i:, :n] = h * np.eye(n)
    A[i_i:, i_i:] = np.eye(n)
    B = np.zeros((nx, n))
    B[:nxi] = G
    B[i_f:i_i] = np.eye(n)
    Ex = np.zeros((nx, n))
    Ex[:nxi] = E
    qa = cfg.w_acc if q_acc is None else float(q_acc)
    wg = math.sqrt(q_gap * cfg.w_gap / n) / cfg.gap_cost_scale
    wa = math.sqrt(qa) / cfg.acc_cost_scale
    wr = np.sqrt((cfg.w_effort + r) / n) / fstat
    wi = math.sqrt(q_int / n) / cfg.gap_cost_scale
    Phix = A[:nxi]                          # xi_{k+1} = Phix X + G u + E delta
    ca, da = Cacc[n:n + 1], Dacc[n:n + 1]
    Cz = np.vstack([wg * Phix[:n], wa * ca @ Phix, np.zeros((n, nx)), np.zeros((n, nx))])
    Cz[2 * n + 1:, i_i:] = wi * np.eye(n)
    Dz = np.vstack([wg * G[:n], wa * (ca @ G + da), np.diag(wr), np.zeros((n, n))])
    Fz = np.vstack([wg * E[:n], wa * ca @ E, np.zeros((2 * n, n))])
    Q, R, N = Cz.T @ Cz, Dz.T @ Dz, Cz.T @ Dz
    lmax = float(np.max(np.abs(cfg.pod.offsets)))
    pos = np.r_[np.full(n + 1, 1e-3), 1e-3 / lmax]
    te = np.r_[pos, 50.0 * pos, np.full(m, 1e-3)]
    K, P = scaled_dlqr(A, B, Q, R, N, np.r_[te, fstat, np.full(n, 1e-3)], fstat)
    Acl = A - B @ K
    H = R + B.T @ P @ B
    Hinv = np.linalg.inv(0.5 * (H + H.T))
    Gamma = (Cz - Dz @ K).T @ Fz + Acl.T @ P @ Ex
    Kd = np.zeros((int(horizon), n, n))
    Kd[0] = Hinv @ (Dz.T @ Fz + B.T @ P @ Ex)
    M = Gamma
    HB = Hinv @ B.T
    for j in range(1, int(horizon)):
        Kd[j] = HB @ M
        M = Acl.T @ M

    # ---- Kalman filter on xi, measured increments as inputs ------------------------------
    Ce, De, RN = sensor_model(cfg, Cacc, Dacc, meas_noise)
    Gf = 2.0 * G
    QN = (E @ E.T) * delta_noise ** 2 + Gf @ np.diag((force_noise * fstat) ** 2) @ Gf.T
    _, Mf = kalman_gains(Phi, Ce, QN, RN, te)
    design = PreviewDesign(n=n, K=K, Kd=Kd, Phi=Phi, G=G, E=E, Ce=Ce, De=De, Mf=Mf,
                           poles=np.linalg.eigvals(Acl))
    for arr in (K, Kd, Phi, G, E, Ce, De, Mf):
        arr.setflags(write=False)
    if len(_DESIGNS) >= 16:
        _DESIGNS.pop(next(iter(_DESIGNS)))
    _DESIGNS[key] = design
    return design


_DESIGNS: dict = {}


class PreviewController(KalmanFeedback):
    """``lqr-preview``: preview LQ tracking on a Kalman estimate (module docstring).

    Requires ``action_mode="direct"``, ``obs_mode="sensors"``, ``preview="measured"`` and
    ``frame_skip=1``. Uses only the observation and its own past forces.

    Parameters
    ----------
    config : EnvConfig
    horizon_steps : int or None
        Cap on every bogie's known increments (``None``: what the env's sensors give,
        ``min(floor(lambda_i), preview_steps)``); ``0`` uses no preview beyond the last
        measured increment.
    tail_ar : float
        AR(1) factor predicting increments beyond the known ones, in [0, 1).
    int_limit : float
        Anti-windup clamp of each integral state [m s].
    name : str
    **design_options
        Keywords of :func:`design_preview`.
    """

    name = "lqr-preview"

    def __init__(self, config: EnvConfig, *, horizon_steps: int | None = None,
                 tail_ar: float = TUNED["tail_ar"], int_limit: float = 0.05,
                 name: str = "lqr-preview", **design_options: Any) -> None:
        super().__init__(config)
        for key, val, allowed in (("action_mode", config.action_mode, "direct"),
                                  ("obs_mode", config.obs_mode, "sensors"),
                                  ("preview", config.preview, "measured")):
            if val != allowed:
                raise ParameterError(f"{key}={val!r} is invalid for lqr-preview: allowed is "
                                     f"{allowed!r}")
        if not 0.0 <= tail_ar < 1.0:
            raise ParameterError(f"tail_ar={tail_ar} is invalid: allowed range is [0, 1)")
        self.name = name
        d = design_preview(config, **design_options)
        self.design = d
        n, nxi = self.n, d.n_xi
        self.int_limit = float(int_limit)
        self.P = int(config.preview_steps)
        off = np.asarray(config.pod.offsets, dtype=float)
        lam = (off[0] - off + float(config.lookahead)) / (float(config.speed) * config.dt)
        known = np.minimum(np.floor(lam + 1e-6).astype(int), self.P)
        if horizon_steps is not None:
            known = np.minimum(known, int(horizon_steps))
        self.known = known
        self._Kx = np.ascontiguousarray(d.K[:, :nxi].T)
        self._Kf = np.ascontiguousarray(d.K[:, nxi:nxi + n].T)
        self._Ki = np.ascontiguousarray(d.K[:, nxi + n:].T)
        self.n_est = nxi
        self._AT, self._ET = d.Phi.T.copy(), d.E.T.copy()
        self._B0T = self._B1T = d.G.T.copy()  # f_k and f_{k+1} enter alike: G (f_k + f_{k+1})
        self._CeT, self._DeT, self._MfT = d.Ce.T.copy(), d.De.T.copy(), d.Mf.T.copy()
        self._Wd, self._Wpast = self._feedforward(d.Kd, known, float(tail_ar))
        from hyperloop_env.envs.core import BODY_ACC_SCALE, BOGIE_ACC_SCALE, PITCH_RATE_SCALE

        self._yscale = np.r_[np.full(n, GAP_SCALE), np.full(n, BOGIE_ACC_SCALE),
                             BODY_ACC_SCALE, PITCH_RATE_SCALE]
        self._ycols = np.r_[np.arange(n), np.arange(2 * n, 3 * n + 2)]
        self.reset(1)

    def _feedforward(self, Kd: np.ndarray, known: np.ndarray, a: float
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Gains (n P, n) on the known increments and (n, n) on the last measured one."""
        n, P, J = self.n, self.P, Kd.shape[0]
        if known.max(initial=0) + 1 >= J:
            raise ParameterError(f"horizon={J} is invalid: allowed is > {known.max() + 1} "
                                 "(the longest known preview)")
        Wd = np.zeros((n, max(P, 1), n))
        Wpast = np.zeros((n, n))
        powers = a ** np.arange(1, J + 1)
        for i in range(n):
            Pi = int(known[i])
            Wd[i, :Pi] = Kd[:Pi, :, i]
            tail = np.einsum("j,jo->o", powers[:J - Pi], Kd[Pi:, :, i])
            if Pi > 0:
                Wd[i, Pi - 1] += tail
            else:
                Wpast[i] = tail
        return Wd.reshape(n * max(P, 1), n), Wpast

    def _act(self, obs: np.ndarray) -> np.ndarray:
        n, P = self.n, self.P
        Bn = obs.shape[0]
        ch = obs[:, 3 * n + 2:].astype(float).reshape(Bn, n, P + 1) * GAP_SCALE
        delta_past = -ch[:, :, 0]                       # d_i(k) - d_i(k-1), measured
        rel = ch.copy()
        rel[:, :, 0] = 0.0                              # s_i(k + j) - s_i(k), j = 0..P
        delta = np.diff(rel, axis=2) if P > 0 else np.zeros((Bn, n, 1))
        self._xp += delta_past @ self._ET               # the step's increment, now measured
        xpost, y = self._update(obs)
        u = -(xpost @ self._Kx + self._fprev @ self._Kf + self._integ @ self._Ki
              + delta.reshape(Bn, -1) @ self._Wd + delta_past @ self._Wpast)
        act = self.action_from_force(self.f_static + u)
        return self._commit(xpost, act, y[:, :n])


def preview_env_kwargs(lookahead: float = NOSE_LOOKAHEAD) -> dict:
    """Env keywords ``lqr-preview`` needs: the measured preview with a forward sensor."""
    return {"preview": "measured", "lookahead": float(lookahead)}


def lqr_preview(env: gym.Env | VectorEnv, **kwargs: Any) -> PreviewController:
    """The tuned ``lqr-preview`` for a single or vector ``Hyperloop-v0`` with
    ``preview="measured"`` (the sensors the env was built with: ``lookahead`` of the env)."""
    return PreviewController.from_env(env, **kwargs)
