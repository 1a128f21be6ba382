r"""LQG controller for ``Hyperloop-v0``: discrete LQR with integral action and a Kalman filter.

Design model
------------
Deviations from the static equilibrium of :mod:`hyperloop_env.conventions` (downward positive,
pitch nose-down): pod displacements ``q = [z_0..z_{n-1}, z_B, theta]`` with the simulator's own
:class:`~hyperloop_env.pod.PodModel` matrices and input ``u = F - F_static`` (n,) [N],

.. math:: M \ddot q + C \dot q + K q = -S u, \qquad S = [I_n; 0; 0].

The guideway surface under each bogie, ``d_i = w(x_i) + r(x_i)`` (tube deflection plus
irregularity), is an unknown disturbance; the gap error is ``e_i = z_i - d_i``. The pod is
written *relative to the surface-following static pose* ``T d`` (bogies on the surface, body
hanging in equilibrium on them: ``T = [I; -K_BB^{-1} K_Bb]``):

.. math::

    q_r = q - T d, \qquad \dot q_r = p - T \dot d, \qquad
    M \dot p + C p + K q_r + S K_s d = -S u,

with ``p = \dot q`` the absolute rates and ``K_s = K_bb - K_bB K_BB^{-1} K_Bb`` (the suspension
stiffness seen by a surface that bends under the pod; its null space is the rigid heave and
pitch of the surface). So ``e = q_r[:n]``, and the absolute level and slope of the surface do
not enter: only its rates ``\dot d`` and its bending part ``eta = V^T d`` (V: the range of
``K_s``, n - 2 columns). On a rigid flat guideway the model is the pod model itself (exact).
Surface model, from the German high-speed spectrum at the run speed v (white noise through
``1 / ((s + v Omega_r)(s + v Omega_c))``): ``\ddot d_i = -v Omega_c \dot d_i + w_i``
(independent per bogie) and ``\dot eta = V^T \dot d - v Omega_r eta``.

Discretisation (control period ``dt * frame_skip``)
---------------------------------------------------
The env turns the observation at step k into the force that the implicit Newmark scheme
(alpha = 1/4, delta = 1/2) uses *at* ``t_{k+1}``; Newmark average acceleration is the
trapezoidal rule, ``x_{k+1} = A_d x_k + B_d (f_k + f_{k+1}) / 2`` with
``(A_d, B_d) = control.c2d(..., method="bilinear")``. The force of the previous period ``f_k``
is a state (the one-step structure of the thesis's PID) and the new force ``u_k = f_{k+1}``
the input; ``frame_skip`` substeps are composed exactly.

LQR (``control.dlqr``)
----------------------
``X = [q_r, p, eta, \dot d, f_prev, \int e]`` (``6 n + 2`` states), input ``u``. The stage
cost is the scorecard, averaged over the physics substeps of one period, as an output
``z = C_z X + D_z u``: ``q_gap mean_i (e_i / gap_cost_scale)^2``,
``q_acc (a_B / acc_cost_scale)^2`` with ``a_B = C_a X + D_a u`` (it depends on the input
directly, hence the cross weight), ``r mean_i (u_i / F_static_i)^2`` (``r = w_effort`` is the
scorecard) and ``q_int mean_i (\int e_i dt / (gap_cost_scale * 1 s))^2``; ``Q = C_z^T C_z``,
``R = D_z^T D_z``, ``N = C_z^T D_z``. The surface states are uncontrollable but stable: the
Riccati solution contains the optimal feed-forward from the estimated surface rates.

Estimator (``control.dlqe``)
----------------------------
Stationary Kalman filter on ``[q_r, p, eta, \dot d]`` driven by the forces this controller
applied (clipped as the env clips them). Measurements, all from the sensor observation: gap
errors (``q_r[:n]``), bogie accelerations, body heave acceleration (rows of
``M^{-1}(-S u - C p - K q_r - S K_s V eta)``) and pitch rate (``p[n+1]``). The gap-error rates
of the observation are backward differences of the gap errors the filter already uses, so they
are not fed in twice. Process noise: the surface noise ``w`` (its intensity from the spectrum)
and a force uncertainty per bogie; measurement noise: floors plus the env's ``sensor_noise``.
The filtered estimate ``x_{k|k} = x_{k|k-1} + M_f (y_k - y_{k|k-1})``,
``M_f = P C^T (C P C^T + R)^{-1}`` with ``P`` from ``dlqe``, is fed back; channels the env
clipped at +-10 (saturated sensors) get zero innovation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from hyperloop_env.envs.core import (
    BODY_ACC_SCALE,
    BOGIE_ACC_SCALE,
    GAP_SCALE,
    OBS_CLIP,
    PITCH_RATE_SCALE,
    EnvConfig,
)
from hyperloop_env.guideway import get_psd
from hyperloop_env.params import ParameterError, PodParams
from hyperloop_env.pod import PodModel

from .base import Controller

__all__ = ["LQGController", "LQGDesign", "design_lqg", "kalman_gains", "lqg",
           "newmark_discretisation", "scaled_dlqr", "sensor_model", "surface_coordinates",
           "surface_model_continuous"]

#: default measurement-noise floors [SI]: gap error [m], bogie acceleration [m/s^2], body
#: acceleration [m/s^2], pitch rate [rad/s]
DEFAULT_MEAS_NOISE = (1e-5, 1e-2, 1e-3, 1e-5)

#: Tuned defaults (on the env, seeds 0-3, 12 spans; see :func:`lqg`): the gap weight is
#: ``TUNED_GAP_FACTOR * w_gap`` and the effort weight ``w_effort + TUNED_R_MARGIN``.
TUNED_GAP_FACTOR = 2.0
TUNED_R_MARGIN = 1.0


def tuned_weights(config: EnvConfig, q_gap: float | None, q_acc: float | None,
                  r: float | None) -> tuple[float, float, float]:
    """Design weights ``(q_gap, q_acc, r)``: those given, else the tuned defaults from the
    env's cost weights (``TUNED_GAP_FACTOR * w_gap``, ``w_acc``, ``w_effort +
    TUNED_R_MARGIN``)."""
    return (TUNED_GAP_FACTOR * config.w_gap if q_gap is None else float(q_gap),
            config.w_acc if q_acc is None else float(q_acc),
            config.w_effort + TUNED_R_MARGIN if r is None else float(r))
TUNED_Q_INT = 0.1


@dataclass(frozen=True)
class LQGDesign:
    """Matrices of one LQG design (discrete, one control period ``dt``).

    LQR system ``X+ = A X + B u`` with ``X = [xe, f_prev, int e]``, ``xe = [q_r, p, eta, d']``
    (``n_est`` states), gain ``u = -K X``, weights ``Q, R, N``, ``poles = eig(A - B K)``.
    Estimator: ``xe+ = Ae xe + Be0 f_prev + Be1 u + w``, ``y = Ce xe + De f_prev + v``;
    predictor gain ``L`` (``est_poles = eig(Ae - L Ce)``), filter gain ``Mf``.
    """

    n: int
    dt: float
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray
    K: np.ndarray
    poles: np.ndarray
    Ae: np.ndarray
    Be0: np.ndarray
    Be1: np.ndarray
    Ce: np.ndarray
    De: np.ndarray
    L: np.ndarray
    Mf: np.ndarray
    est_poles: np.ndarray
    continuous: tuple  # (A_c, B_c, G_c, C_acc, D_acc) of xe

    @property
    def n_est(self) -> int:
        return self.Ae.shape[0]

    def closed_loop(self) -> np.ndarray:
        """Closed loop of design model + Kalman filter + LQR, state ``[X, xe_prior]``.

        Its spectral radius is ``max(|poles|, |est_poles|)`` (separation principle); < 1 iff
        the LQG loop is stable on the design model.
        """
        ne, nx, n = self.n_est, self.A.shape[0], self.n
        Kx, Kr = self.K[:, :ne], self.K[:, ne:]
        Mx = self.Mf @ self.Ce            # posterior = (I - Mf Ce) prior + Mf Ce xe_true
        Ipost = np.eye(ne) - Mx
        Ux = np.zeros((n, nx))
        Ux[:, :ne] = -Kx @ Mx
        Ux[:, ne:] = -Kr
        Up = -Kx @ Ipost
        fsel = np.zeros((n, nx))
        fsel[:, ne:ne + n] = np.eye(n)
        Mfull = np.zeros((ne, nx))
        Mfull[:, :ne] = Mx
        top = np.hstack([self.A + self.B @ Ux, self.B @ Up])
        bot = np.hstack([self.Ae @ Mfull + self.Be0 @ fsel + self.Be1 @ Ux,
                         self.Ae @ Ipost + self.Be1 @ Up])
        return np.vstack([top, bot])


def surface_coordinates(model: PodModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T, V, K_s)`` of the surface-relative coordinates (module docstring).

    ``T`` (n + 2, n): the static pose on a surface ``d`` is ``T d``; ``K_s`` (n, n): the
    suspension stiffness a bending surface meets; ``V`` (n, n - 2): orthonormal range of
    ``K_s`` (the bending part ``eta = V^T d``; its complement, rigid heave and pitch of the
    surface, does not load the pod).
    """
    n = model.n_bogies
    Km = model.stiffness
    TB = -np.linalg.solve(Km[n:, n:], Km[n:, :n])
    T = np.vstack([np.eye(n), TB])
    Ks = Km[:n, :n] + Km[:n, n:] @ TB
    Ks = 0.5 * (Ks + Ks.T)
    lam, vec = np.linalg.eigh(Ks)
    V = vec[:, lam > 1e-9 * float(np.abs(np.diag(Km)[:n]).max())]
    return T, V, Ks


def surface_model_continuous(pod: PodParams, speed: float, surface_psd: str = "german-low",
                             corner_scale: tuple[float, float] = (1.0, 1.0)):
    """Continuous design model of ``xe = [q_r, p, eta, d']`` (module docstring).

    Returns ``(A_c, B_c, G_c, C_acc, D_acc, qc)``: ``xe' = A_c xe + B_c u + G_c [f_noise; w]``,
    absolute accelerations ``q'' = C_acc xe + D_acc u`` and the intensity ``qc`` [m^2/s^3] of
    the surface noise ``w``.
    """
    model = PodModel(pod)
    n = model.n_bogies
    nq = n + 2
    Mm, Cm, Km = model.mass, model.damping, model.stiffness
    Minv = np.linalg.inv(Mm)
    T, V, Ks = surface_coordinates(model)
    m = V.shape[1]
    S = np.zeros((nq, n))
    S[:n] = np.eye(n)
    psd = get_psd(surface_psd)
    if not all(hasattr(psd, a) for a in ("a_v", "omega_c", "omega_r")):
        raise ParameterError(f"surface_psd={surface_psd!r} is invalid: allowed is a German "
                             "high-speed spectrum ('german-low', 'german-high')")
    wr, wc = psd.omega_r * speed * corner_scale[0], psd.omega_c * speed * corner_scale[1]
    qc = math.pi * psd.a_v * psd.omega_c ** 2 * speed ** 3
    ne = 2 * nq + m + n
    iq, ip, ie, idd = 0, nq, 2 * nq, 2 * nq + m
    Cacc = np.zeros((nq, ne))
    Cacc[:, iq:ip] = -Minv @ Km
    Cacc[:, ip:ie] = -Minv @ Cm
    Cacc[:, ie:idd] = -Minv @ S @ Ks @ V
    Dacc = -Minv @ S
    A = np.zeros((ne, ne))
    A[iq:ip, ip:ie] = np.eye(nq)
    A[iq:ip, idd:] = -T
    A[ip:ie] = Cacc
    A[ie:idd, idd:] = V.T
    A[ie:idd, ie:idd] = -wr * np.eye(m)
    A[idd:, idd:] = -wc * np.eye(n)
    Bc = np.zeros((ne, n))
    Bc[ip:ie] = Dacc
    Gc = np.zeros((ne, 2 * n))
    Gc[ip:ie, :n] = Dacc
    Gc[idd:, n:] = np.eye(n)
    return A, Bc, Gc, Cacc, Dacc, qc


def newmark_discretisation(Ac: np.ndarray, Bc: np.ndarray, h: float
                           ) -> tuple[np.ndarray, np.ndarray]:
    r"""One physics substep of ``x' = A_c x + B_c u``: Newmark = trapezoidal = bilinear (Tustin).

    Newmark average acceleration (alpha = 1/4, delta = 1/2) on a linear system with a
    consistent acceleration is the trapezoidal rule, so
    ``x_{k+1} = A_d x_k + B_d (u_k + u_{k+1}) / 2`` with ``(A_d, B_d)`` the bilinear transform
    (``control.c2d(..., method="bilinear")``; ``B_d`` is the input held over the step).

    Parameters
    ----------
    Ac : (nx, nx), Bc : (nx, nu)
        Continuous system.
    h : float
        Step [s].

    Returns
    -------
    Ad : (nx, nx), Bd : (nx, nu)
    """
    import control  # python-control, imported here: ``import baselines`` stays light

    nx, nu = Bc.shape
    sysd = control.c2d(control.ss(Ac, Bc, np.eye(nx), np.zeros((nx, nu))), h, method="bilinear")
    return np.asarray(sysd.A), np.asarray(sysd.B)


def design_lqg(config: EnvConfig, *, q_gap: float | None = None, q_acc: float | None = None,
               r: float | None = None, q_int: float = TUNED_Q_INT,
               surface_psd: str = "german-low",
               surface_scale: float = 1.0, force_noise: float = 1e-3,
               meas_noise: tuple[float, float, float, float] = DEFAULT_MEAS_NOISE,
               corner_scale: tuple[float, float] = (1.0, 1.0), r_rate: float = 0.0,
               ) -> LQGDesign:
    """Build the design model and solve the LQR (``control.dlqr``) and Kalman
    (``control.dlqe``) problems.

    Parameters
    ----------
    config : EnvConfig
    q_gap, q_acc, r : float
        Weights of the gap, body-acceleration and effort terms. ``q_acc`` defaults to the
        env's ``w_acc``; ``q_gap`` to ``TUNED_GAP_FACTOR * w_gap`` and ``r`` to
        ``w_effort + TUNED_R_MARGIN`` (the scorecard's effort weight alone lets the LQR ask for
        forces beyond the magnet's range ``[0, force_max]``, i.e. saturate; see :func:`lqg`).
        ``q_gap=w_gap, q_acc=w_acc, r=w_effort`` is the scorecard itself.
    q_int : float
        Weight of ``mean((int e dt / (gap_cost_scale * 1 s))^2)`` (integral action; 0.1
        puts the integrator poles at a time constant of about 3 s).
    surface_psd : str
        Spectrum of the surface model: a German high-speed name of
        :data:`hyperloop_env.guideway.PSD_NAMES`; ``surface_scale`` multiplies its intensity.
    force_noise : float
        Process-noise std of each bogie force per control period, fraction of its static force.
    meas_noise : (4,) float
        Measurement-noise std floors [SI]: gap error [m], bogie acceleration [m/s^2], body
        acceleration [m/s^2], pitch rate [rad/s]; the env's ``sensor_noise`` (in scaled
        units) is added in quadrature.
    corner_scale : (2,) float
        Factors on the surface model's corner frequencies ``v Omega_r`` and ``v Omega_c``.
    r_rate : float
        Weight of a force-rate term ``mean(((u - f_prev) / F_static)^2)`` (0: none).

    Designs are cached by the configuration fields they depend on and the arguments, and
    their arrays are read-only.
    """
    key = (config.pod, float(config.dt), int(config.frame_skip), float(config.speed),
           float(config.w_gap), float(config.w_acc), float(config.w_effort),
           float(config.gap_cost_scale), float(config.acc_cost_scale), float(config.sensor_noise),
           q_gap, q_acc, r, q_int, surface_psd, surface_scale, force_noise,
           tuple(float(x) for x in meas_noise), tuple(float(x) for x in corner_scale), r_rate)
    design = _DESIGNS.get(key)
    if design is None:
        design = _design_lqg(
            config,
            q_gap=q_gap,
            q_acc=q_acc,
            r=r,
            q_int=q_int,
            surface_psd=surface_psd,
            surface_scale=surface_scale,
            force_noise=force_noise,
            meas_noise=meas_noise,
            corner_scale=corner_scale,
            r_rate=r_rate,
        )
        if len(_DESIGNS) >= 32:
            _DESIGNS.pop(next(iter(_DESIGNS)))
        _DESIGNS[key] = design
    return design


#: designs by (config fields they depend on, arguments): a Riccati solve for n = 20 takes
#: seconds, and every ``lqg(env)`` of the same configuration shares one (read-only) design
_DESIGNS: dict = {}


def _design_lqg(config, *, q_gap, q_acc, r, q_int, surface_psd, surface_scale, force_noise,
                meas_noise, corner_scale, r_rate) -> LQGDesign:
    """:func:`design_lqg` without the cache."""

    cfg = config
    n = cfg.pod.n_bogies
    nq = n + 2
    h = float(cfg.dt)
    fs = int(cfg.frame_skip)
    dtc = h * fs
    fstat = np.asarray(cfg.static_forces, dtype=float)
    q_gap, q_acc, r = tuned_weights(cfg, q_gap, q_acc, r)
    if not r > 0:
        raise ParameterError(f"r={r} is invalid: allowed range is > 0 (R must be positive "
                             "definite)")
    for name, val in (("q_gap", q_gap), ("q_acc", q_acc), ("q_int", q_int)):
        if not val >= 0:
            raise ParameterError(f"{name}={val} is invalid: allowed range is >= 0")

    Ac, Bc, Gc, Cacc, Dacc, qc = surface_model_continuous(cfg.pod, float(cfg.speed),
                                                          surface_psd, corner_scale)
    qc *= surface_scale
    ne = Ac.shape[0]
    m = ne - 2 * nq - n
    Ad, Bd = newmark_discretisation(Ac, np.hstack([Bc, Gc]), h)
    Bh = 0.5 * Bd[:, :n]     # x+ = Ad x + Bh (f_old + f_new)
    Gh = Bd[:, n:]           # noise held over the substep
    In = np.eye(n)

    # ---- X = [xe, f_prev, int e] -------------------------------------------------------------
    i_f, i_i = ne, ne + n
    nx = ne + 2 * n
    wg = math.sqrt(q_gap / n) / cfg.gap_cost_scale
    wa = math.sqrt(q_acc) / cfg.acc_cost_scale
    Q = np.zeros((nx, nx))
    N = np.zeros((nx, n))
    R = np.zeros((n, n))
    Px, Pf, Pu = np.eye(ne), np.zeros((ne, n)), np.zeros((ne, n))   # x_j = Px x + Pf f + Pu u
    Qw = np.zeros((ne, ne))                                          # substep noise, surface
    qw_sub = np.diag(np.r_[np.zeros(n), np.full(n, qc / h)])
    for j in range(1, fs + 1):
        Px, Pf, Pu = (Ad @ Px, Ad @ Pf + (Bh if j == 1 else 0.0),
                      Ad @ Pu + (Bh if j == 1 else 2.0 * Bh))
        Qw = Ad @ Qw @ Ad.T + Gh @ qw_sub @ Gh.T
        Xmap = np.zeros((ne, nx))
        Xmap[:, :ne] = Px
        Xmap[:, i_f:i_f + n] = Pf
        Cz = np.vstack([wg * Xmap[:n], wa * (Cacc[n:n + 1] @ Xmap)])
        Dz = np.vstack([wg * Pu[:n], wa * (Cacc[n:n + 1] @ Pu + Dacc[n:n + 1])])
        Q += Cz.T @ Cz / fs
        N += Cz.T @ Dz / fs
        R += Dz.T @ Dz / fs
    R += np.diag(r / n / fstat ** 2)
    if r_rate > 0:  # force-rate penalty r_rate * mean(((u - f_prev) / F_static)^2)
        wr_ = np.sqrt(r_rate / n) / fstat
        Cz = np.zeros((n, nx))
        Cz[:, i_f:i_f + n] = -np.diag(wr_)
        Dz = np.diag(wr_)
        Q += Cz.T @ Cz
        N += Cz.T @ Dz
        R += Dz.T @ Dz
    Q[i_i:, i_i:] += (q_int / n) / (cfg.gap_cost_scale * 1.0) ** 2 * In
    Phi, G0, G1 = Px, Pf, Pu

    A = np.zeros((nx, nx))
    B = np.zeros((nx, n))
    A[:ne, :ne] = Phi
    A[:ne, i_f:i_f + n] = G0
    B[:ne] = G1
    B[i_f:i_f + n] = In
    A[i_i:, :n] = dtc * In          # int e += dt e (e = q_r[:n], measured)
    A[i_i:, i_i:] = In

    # conditioning: mm, 50 mm/s, F_static; solved in scaled coordinates
    lmax = float(np.max(np.abs(cfg.pod.offsets)))
    pos = np.r_[np.full(n + 1, 1e-3), 1e-3 / lmax]
    te = np.r_[pos, 50.0 * pos, np.full(m, 1e-3), np.full(n, 5e-2)]
    K, _ = scaled_dlqr(A, B, Q, R, N, np.r_[te, fstat, np.full(n, 1e-3)], fstat)
    poles = np.linalg.eigvals(A - B @ K)

    # ---- Kalman filter on xe -----------------------------------------------------------------
    Ae, Be0, Be1 = Phi, G0, G1
    Ce, De, RN = sensor_model(cfg, Cacc, Dacc, meas_noise)
    Gf = G0 + G1
    QN = Qw + Gf @ np.diag((force_noise * fstat) ** 2) @ Gf.T
    L, Mf = kalman_gains(Ae, Ce, QN, RN, te)
    est_poles = np.linalg.eigvals(Ae - L @ Ce)
    for arr in (A, B, Q, R, N, K, poles, Ae, Be0, Be1, Ce, De, L, Mf, est_poles, Ac, Bc, Gc,
                Cacc, Dacc):
        arr.setflags(write=False)
    return LQGDesign(n=n, dt=dtc, A=A, B=B, Q=Q, R=R, N=N, K=K, poles=poles, Ae=Ae, Be0=Be0,
                     Be1=Be1, Ce=Ce, De=De, L=L, Mf=Mf, est_poles=est_poles,
                     continuous=(Ac, Bc, Gc, Cacc, Dacc))


def sensor_model(config: EnvConfig, Cacc: np.ndarray, Dacc: np.ndarray,
                 meas_noise: tuple[float, float, float, float] = DEFAULT_MEAS_NOISE
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measurements of the sensor observation as rows on a state ``[q_r, p, ...]``.

    ``y = [e (n), bogie accelerations (n), body heave acceleration, pitch rate] [SI] =
    C x + D f`` with ``f`` the force now; ``Cacc``, ``Dacc``: the absolute accelerations of
    :func:`surface_model_continuous` (their columns are the state's). Returns ``(C, D, R)``,
    ``R`` the measurement-noise covariance: the floors ``meas_noise`` [SI] and the env's
    ``sensor_noise`` (scaled units) in quadrature.
    """
    n = config.pod.n_bogies
    nq = n + 2
    nx = Cacc.shape[1]
    sig = np.sqrt(np.asarray(meas_noise, dtype=float) ** 2 + (float(config.sensor_noise) * np.array(
        [GAP_SCALE, BOGIE_ACC_SCALE, BODY_ACC_SCALE, PITCH_RATE_SCALE])) ** 2)
    ny = 2 * n + 2
    C = np.zeros((ny, nx))
    D = np.zeros((ny, n))
    C[:n, :n] = np.eye(n)
    C[n:2 * n + 1] = Cacc[:n + 1]
    D[n:2 * n + 1] = Dacc[:n + 1]
    C[2 * n + 1, nq + n + 1] = 1.0
    R = np.diag(np.r_[np.full(n, sig[0] ** 2), np.full(n, sig[1] ** 2), sig[2] ** 2,
                      sig[3] ** 2])
    return C, D, R


def scaled_dlqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray,
                tx: np.ndarray, tu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``control.dlqr`` of ``x+ = A x + B u``, cost ``x'Qx + u'Ru + 2 x'N u``, solved in the
    coordinates ``x = diag(tx) x_s``, ``u = diag(tu) u_s`` (conditioning: states in mm,
    forces in static shares). Returns ``(K, P)`` in the original units, ``u = -K x``."""
    import control  # python-control, imported here: ``import baselines`` stays light

    Tx, Txi, Tu = np.diag(tx), np.diag(1.0 / tx), np.diag(tu)
    Qs, Rs = Tx @ Q @ Tx, Tu @ R @ Tu
    Ks, Ss, _ = control.dlqr(Txi @ A @ Tx, Txi @ B @ Tu, 0.5 * (Qs + Qs.T), 0.5 * (Rs + Rs.T),
                             Tx @ N @ Tu)
    return Tu @ np.asarray(Ks) @ Txi, Txi @ np.asarray(Ss) @ Txi


def kalman_gains(A: np.ndarray, C: np.ndarray, QN: np.ndarray, RN: np.ndarray,
                 te: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stationary Kalman predictor and filter gains ``(L, M_f)`` (``control.dlqe``).

    ``x+ = A x + w``, ``y = C x + v``, ``cov w = QN``, ``cov v = RN``; rows of ``y`` as in
    :func:`sensor_model` (scaled to mm, m/s^2, mrad/s), states scaled by ``te`` for
    conditioning. ``M_f = P C^T (C P C^T + RN)^{-1}`` updates the prior to the posterior.
    """
    import control  # python-control, imported here: ``import baselines`` stays light

    n = (C.shape[0] - 2) // 2
    ne = A.shape[0]
    ty = np.r_[np.full(n, 1e-3), np.ones(n + 1), 1e-3]
    Tei, Tyi = np.diag(1.0 / te), np.diag(1.0 / ty)
    As, Cs = Tei @ A @ np.diag(te), Tyi @ C @ np.diag(te)
    QNs, RNs = Tei @ QN @ Tei, Tyi @ RN @ Tyi
    Ls, Ps, _ = control.dlqe(As, np.eye(ne), Cs, 0.5 * (QNs + QNs.T), RNs)
    Ls, Ps = np.asarray(Ls), np.asarray(Ps)
    Ms = Ps @ Cs.T @ np.linalg.inv(Cs @ Ps @ Cs.T + RNs)
    return np.diag(te) @ Ls @ Tyi, np.diag(te) @ Ms @ Tyi


class KalmanFeedback(Controller):
    """Shared machinery of the estimator-based controllers (``lqr``, ``lqr-preview``).

    Per row: the prior estimate ``_xp`` (B, n_est), the force deviation applied last
    ``_fprev`` (B, n) [N] and the integral states ``_integ`` (B, n) [m s]. A subclass sets the
    sensor model ``_CeT``, ``_DeT``, the update gain ``_MfT``, the sensor columns ``_ycols``
    and scales ``_yscale``, and the prediction ``x_{k+1} = x_post A^T + f_k B_0^T +
    f_{k+1} B_1^T`` as ``_AT``, ``_B0T``, ``_B1T``; its ``_act`` calls :meth:`_update` and
    ends with :meth:`_commit`.
    """

    n_est: int

    def _reset_rows(self, rows: np.ndarray) -> None:
        B, n = self._batch, self.n
        if not hasattr(self, "_xp") or self._xp.shape[0] != B:
            self._xp = np.zeros((B, self.n_est))
            self._fprev = np.zeros((B, n))
            self._integ = np.zeros((B, n))
            rows = np.ones(B, dtype=bool)
        for arr in (self._xp, self._fprev, self._integ):
            arr[rows] = 0.0

    def _update(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(posterior estimate (B, n_est), scaled measurements (B, n + n + 2)) for the
        observations (B, d); a saturated sensor channel carries no information."""
        raw = obs[:, self._ycols].astype(float)
        y = raw * self._yscale
        innov = y - self._xp @ self._CeT - self._fprev @ self._DeT
        innov[np.abs(raw) >= OBS_CLIP] = 0.0
        return self._xp + innov @ self._MfT, y

    def _commit(self, xpost: np.ndarray, act: np.ndarray, gap: np.ndarray) -> np.ndarray:
        """Integrate the gap errors ``gap`` (B, n) [m], predict with ``act``; returns ``act``."""
        self._integ = np.clip(self._integ + self.dt * gap, -self.int_limit, self.int_limit)
        self._last = (xpost, self._fprev)
        self.applied(act)
        return act

    def applied(self, action: np.ndarray) -> None:
        """Predict the next state with the force the env applies for ``action``."""
        xpost, fprev = self._last
        applied = self.applied_force(action)
        self._xp = xpost @ self._AT + fprev @ self._B0T + applied @ self._B1T
        self._fprev = applied


class LQGController(KalmanFeedback):
    """LQR state feedback with integral action on a Kalman estimate (LQG), one pod per row.

    See the module docstring for the design. Only the sensor observation and the controller's
    own past actions are used. Works for any ``n_bogies >= 2`` and ``frame_skip``; requires
    ``action_mode="direct"`` and ``obs_mode="sensors"`` (a preview block is ignored).

    Parameters
    ----------
    config : EnvConfig
    int_limit : float
        Anti-windup clamp of each integral state [m s].
    name : str
    **design_options
        Design weights, surface model and noise levels, the keywords of :func:`design_lqg`
        (``q_gap``, ``q_acc``, ``r``, ``q_int``, ``surface_psd``, ...); default the tuned
        design of :func:`lqg`.
    """

    name = "lqr"

    def __init__(self, config: EnvConfig, *, int_limit: float = 0.05, name: str = "lqr",
                 **design_options: Any) -> None:
        super().__init__(config)
        if config.action_mode != "direct":
            raise ParameterError(f"action_mode={config.action_mode!r} is invalid for the LQR "
                                 "controller: allowed is 'direct'")
        if config.obs_mode != "sensors":
            raise ParameterError(f"obs_mode={config.obs_mode!r} is invalid for the LQR "
                                 "controller: allowed is 'sensors'")
        self.name = name
        self.design = design_lqg(config, **design_options)
        d = self.design
        self.int_limit = float(int_limit)
        n = self.n
        ne = d.n_est
        self._Kx = np.ascontiguousarray(d.K[:, :ne].T)
        self._Kf = np.ascontiguousarray(d.K[:, ne:ne + n].T)
        self._Ki = np.ascontiguousarray(d.K[:, ne + n:].T)
        self.n_est = ne
        self._AT, self._B0T, self._B1T = d.Ae.T.copy(), d.Be0.T.copy(), d.Be1.T.copy()
        self._CeT, self._DeT, self._MfT = d.Ce.T.copy(), d.De.T.copy(), d.Mf.T.copy()
        self._yscale = np.r_[np.full(n, GAP_SCALE), np.full(n, BOGIE_ACC_SCALE),
                             BODY_ACC_SCALE, PITCH_RATE_SCALE]
        self._ycols = np.r_[np.arange(n), np.arange(2 * n, 3 * n + 2)]
        self.reset(1)

    def _act(self, obs: np.ndarray) -> np.ndarray:
        xpost, y = self._update(obs)
        u = -(xpost @ self._Kx + self._fprev @ self._Kf + self._integ @ self._Ki)
        act = self.action_from_force(self.f_static + u)
        return self._commit(xpost, act, y[:, :self.n])


def lqg(env: gym.Env | VectorEnv) -> LQGController:
    """The tuned default LQG controller (``lqr``) for a single or vector ``Hyperloop-v0``.

    Weights: ``q_acc = w_acc``, ``q_gap = 2 w_gap``, ``r = w_effort + 1``, ``q_int = 0.1``,
    gap-measurement noise 10 um. Tuned on the env (German low-disturbance guideway, seeds 0-3,
    12 spans, windowed tube) for the mean episode cost. The scorecard weights themselves
    (``q_gap = w_gap``, ``r = w_effort``) ask for forces far outside the magnet's range
    ``[0, 3 F_static]`` on the irregular guideway (47 % of bogie-steps clipped at zero force;
    mean cost 14.5k against 9.8k for the retuned PID); ``r = w_effort + 1`` keeps the commands
    mostly inside (5 %; 9.05k). Doubling the gap weight lowers the irregular cost by a further
    6 % (8.49k) at the price of the smooth-guideway cost (396 -> 494, retuned PID 758): the
    design model's surface (independent random walks per bogie, no tube-deflection pattern, no
    bogie-to-bogie preview) is only a stand-in for the real one, so the model-optimal weights
    are not the env-optimal ones.

    These weights were tuned on the defaults before issue 8 (even-pitch bogies, the thesis's
    guideway input) and kept. The design model's surface is the German spectrum as a shaping
    filter, without the magnet filter of the env's input: at 300 m/s the two agree within 9 %
    up to 50 Hz (``sinc^2(f L_m) = 0.91`` at 0.167 cycle/m for 1 m magnets), above the loop's
    bandwidth the model overstates the surface (x1.5 at 100 Hz; the env's band ends at the
    step's Nyquist frequency, 500 Hz, as the discrete design model does).
    """
    return LQGController.from_env(env)
