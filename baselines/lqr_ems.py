r"""LQR with a Kalman filter for ``HyperloopEMS-v0``, the coil current as a state (``lqr-ems``).

Design model
------------
The pod and surface model of :mod:`baselines.lqg` (``xe = [q_r, p, eta, d']``, the pod
relative to the surface-following static pose, surface rates from the German spectrum;
:func:`~baselines.lqg.surface_model_continuous`) with its force input replaced by the
magnets linearised at the nominal point (:func:`hyperloop_env.electromagnet.linear_model`,
``docs/EMS.md``):

.. math::

    \delta F_i = k_{i,i}\,\delta i_i - k_{s,i}\,e_i,\qquad
    L_0\,\delta\dot i_i = \delta u_i - R\,\delta i_i + \frac{i_{0,i} L_0}{g_0}\,\dot e_i,

:math:`k_s = 2F_0/g_0`, :math:`k_i = 2F_0/i_0` per bogie, :math:`e = q_r[:n]` the gap error.
State ``x = [xe, delta i]`` (``ne + n``), input the coil-voltage deviation
``delta u = u - R i0`` [V]. The model is discretised with a zero-order hold over one control
period (``control.c2d``; the env holds the voltage over the step).

Exact linearisation of the magnet (in the controller)
-----------------------------------------------------
The LQR and the filter work on that linear model, but the controller talks to the magnet
in coordinates in which the magnet *is* that model at any gap. The measured current ``i``
enters the filter as the design current that makes the true force,
``delta i = (k (i/g)^2 - F0 + k_s e) / k_i`` (:meth:`EMSLQGController.linear_current`), so
``delta F = k_i delta i - k_s e`` holds exactly. The force obeys, exactly,
``F' = b(i, g) (u - R i)`` with ``b = 2 k i / (g^2 L(g))`` (:func:`force_rate_gain`;
``i/g`` without leakage: the force at constant flux does not depend on the gap), while the
design model has ``F' = b0 (delta u - R delta i)`` with ``b0 = b(i0, g0)``. The controller
therefore applies ``u = R i + (b0 / b) (delta u - R delta i)`` and feeds the filter the
design voltage of what the supply applied (the inverse map of the clipped voltage). With
no leakage the map is exact to first order in the step (the motional term of the model is
then matched too); with leakage a term ``(2F/g)(1 - L_m/L) g'`` is left out.

Why: with the design model applied directly (voltage ``u = R i0 + delta u``) the loop was
linear only near the nominal gap. The irregular guideway drives the gap 4-6 mm from
nominal (the ideal-force ``lqr`` reaches 5.7-6.9 mm on the same guideways), where
``k_s = 2F/g`` and ``k_i`` are up to 2x their nominal values, and the pod drifted into
contact (seeds 2000-2009, 45 spans: 1 of 10 at 330 V, 2 at 660 V; with a 3x gap weight
none at 330 V but 3 at 1.3 kV and, at 10x, all 10 at 1.3 kV). That is why it got worse
as V_max rose: the clipping at +-V_max was what kept the mismatched high-gain law in
check, and a larger supply removed it. With the exact linearisation: none of 10 at 330 V
or 1.3 kV, for both gap weights.

LQR (``control.dlqr``)
----------------------
State ``X = [x, int e]``; stage cost the scorecard's terms on the linear model (gap
``q_gap mean (e / gap_cost_scale)^2``, body acceleration ``q_acc (a_B / acc_cost_scale)^2``,
effort ``r mean (delta F / F_static)^2``), an integral term
``q_int mean (int e dt / (gap_cost_scale 1 s))^2`` and a voltage term
``r_u mean (delta u / u_scale)^2`` (the input weight: it keeps the commands mostly inside
the supply's +-V_max). ``u_scale`` is the env's V_max: the weight is on the normalised
action, so a larger supply buys a higher-gain design. Before the exact linearisation above
that design lost the pod (2 of 5 episodes at 660 V, 5 of 5 at 1.3 kV, 8 spans), and the
scale was held at 330 V; with it (seeds 2000-2009, 45 spans) the mean cost falls with the
supply, 44.2k (220 V) > 41.0k (330 V) > 36.9k (660 V) > 34.0k (1.3 kV), none lost, while
the fixed 330 V scale stays at 41k above 330 V and loses 2 of 10 pods at 220 V.

Kalman filter (``control.dlqe``)
--------------------------------
Stationary filter on ``x`` from the sensor channels (gap errors, bogie accelerations, body
heave acceleration, pitch rate) and the coil currents (in the design coordinates above);
process noise: the surface noise of the spectrum and a voltage uncertainty per bogie; driven
by the voltages the supply actually applies (commands clipped to +-V_max, mapped back).
Saturated sensor channels get zero innovation. The
first steps of each episode use the time-varying gains of the Kalman recursion from a wide
prior (:data:`START_PRIOR_FACTOR` x the stationary covariance) until they are within 1 % of
the stationary gain: the bogies start moving with the surface (``Hyperloop-v0``'s starting
state), which a stationary filter started from rest does not absorb with voltage-limited
coils.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hyperloop_env.envs.core import (
    BODY_ACC_SCALE,
    BOGIE_ACC_SCALE,
    GAP_SCALE,
    OBS_CLIP,
    PITCH_RATE_SCALE,
)
from hyperloop_env.envs.ems_core import CURRENT_SCALE
from hyperloop_env.params import ParameterError

from .base import Controller
from .lqg import TUNED_Q_INT, surface_model_continuous, tuned_weights

__all__ = ["EMSLQGController", "EMSLQGDesign", "design_lqr_ems", "force_rate_gain", "lqr_ems"]

#: measurement-noise floors [SI]: gap [m], bogie acc [m/s^2], body acc [m/s^2],
#: pitch rate [rad/s], coil current [A]
DEFAULT_MEAS_NOISE = (1e-5, 1e-2, 1e-3, 1e-5, 1e-2)

#: Voltage weight ``r_u`` and voltage process noise [V] of the default design, tuned on the
#: env (seeds 0-3, 8 spans, baseline magnet; not the scorecard seeds): mean cost 7.50k with
#: 6.5 % of coil substeps at +-V_max. r_u = 1 saturates the supply (35 %) and loses the pod
#: on one of two guideways; r_u = 3 gives 7.05k at 23 % saturation; r_u = 30 / 100 cost
#: 8.07k / 8.85k. The margin against saturation (an unstable plant behind a saturating
#: input) is worth more than the last 6 %.
TUNED_R_U = 10.0
TUNED_VOLTAGE_NOISE = 10.0
#: Prior covariance of the estimate at an episode start, in units of the stationary one: the
#: filter has seen nothing of the surface the bogies already move with (issue 8's start,
#: slope x speed). With the stationary gain from rest the pod was lost within 40-110 steps on
#: most irregular guideways (training seeds 0-3: 2 of 4 at 10x, none at 100x or 1000x).
#: Reviewed with the exact linearisation (seeds 2000-2009, 45 spans, 330 V): 1x (no start
#: gains) lost 1 of 10, 10x and 100x none, costs 40,970 and 40,958.
START_PRIOR_FACTOR = 100.0
#: The start gains run until they are within this relative distance (1 %, in the filter's
#: scaled coordinates) of the stationary gain: 106 steps at the baseline.
START_GAIN_TOL = 1e-2
#: ... or for at most this many control steps.
START_GAIN_MAX_STEPS = 400
#: Floors of the exact linearisation: gap [x g0] and current [A] (the force-rate gain
#: ``b = 2 k i / (g^2 L)`` vanishes with the current; 0.1 A is 0.4 % of i0).
MIN_GAP_FRACTION = 0.05
MIN_CURRENT = 0.1


@dataclass(frozen=True)
class EMSLQGDesign:
    """Matrices of one ``lqr-ems`` design (discrete, one control period ``dt``).

    ``x+ = Ad x + Bd du`` (``x = [xe, delta i]``), LQR gain ``du = -K [x, int e]``
    (closed-loop ``poles``), measurement ``y = Cy x``, stationary filter gain ``Mf``
    (nx, ny) and the time-varying gains ``Mf_start`` (k, nx, ny) of the first k steps of an
    episode (Kalman recursion from the prior ``START_PRIOR_FACTOR`` x the stationary
    covariance, until within ``START_GAIN_TOL`` of ``Mf``).
    """

    n: int
    dt: float
    Ad: np.ndarray
    Bd: np.ndarray
    K: np.ndarray
    poles: np.ndarray
    Cy: np.ndarray
    Mf: np.ndarray
    est_poles: np.ndarray
    open_loop_poles: np.ndarray
    Mf_start: np.ndarray


def magnet_model(config):
    """Continuous model ``x' = A x + B du + G w`` of pod, surface and coils (module docstring).

    Returns ``(A, B, G, C_acc, qc, n_e)``: ``G`` maps the surface noise ``w`` (n,) of intensity
    ``qc`` [m^2/s^3]; ``C_acc`` (n + 2, ne + n) the absolute accelerations; ``n_e`` = len(xe).
    """
    cfg = config
    n = cfg.pod.n_bogies
    em = cfg.magnet_params
    Ac, Bc, Gc, Cacc, Dacc, qc = surface_model_continuous(cfg.pod, float(cfg.speed))
    ne = Ac.shape[0]
    fst = np.asarray(cfg.static_forces, float)
    i0 = np.asarray(cfg.nominal_currents, float)
    g0 = float(cfg.nominal_gap)
    ks, ki = 2.0 * fst / g0, 2.0 * fst / i0
    l0, lm = em.nominal_inductance, em.nominal_inductance - em.leakage_inductance
    # delta F = Fx x with x = [xe, delta i]
    Fx = np.zeros((n, ne + n))
    Fx[:, :n] = -np.diag(ks)
    Fx[:, ne:] = np.diag(ki)
    A = np.zeros((ne + n, ne + n))
    A[:ne, :ne] = Ac
    A[:ne] += Bc @ Fx
    A[ne:, :ne] = np.diag(i0 * lm / (g0 * l0)) @ Ac[:n]  # motional voltage, e' = rows :n
    A[ne:, ne:] = -em.resistance / l0 * np.eye(n)
    B = np.zeros((ne + n, n))
    B[ne:] = np.eye(n) / l0
    G = np.zeros((ne + n, n))
    G[:ne] = Gc[:, n:]
    C_acc = np.hstack([Cacc, np.zeros((n + 2, n))]) + Dacc @ Fx
    return A, B, G, C_acc, Fx, qc, ne


def design_lqr_ems(config, q_gap: float | None = None, q_acc: float | None = None,
                   r: float | None = None, r_u: float = TUNED_R_U, q_int: float = TUNED_Q_INT,
                   voltage_noise: float = TUNED_VOLTAGE_NOISE, u_scale: float | None = None,
                   meas_noise: tuple = DEFAULT_MEAS_NOISE) -> EMSLQGDesign:
    """Solve the LQR (``control.dlqr``) and Kalman (``control.dlqe``) problems.

    Parameters
    ----------
    config : EMSConfig
    q_gap, q_acc, r : float
        Gap, body-acceleration and effort weights (defaults as :func:`baselines.lqg.lqg`:
        ``2 w_gap``, ``w_acc``, ``w_effort + 1``).
    r_u : float
        Weight of ``mean (delta u / u_scale)^2`` (> 0).
    u_scale : float or None
        Voltage scale of that weight [V] (default the env's ``voltage_max``).
    q_int : float
        Integral weight.
    voltage_noise : float
        Process-noise std of each coil voltage [V].
    meas_noise : (5,) float
        Measurement-noise floors (gap, bogie acc, body acc, pitch rate, current) [SI].
    """
    import control

    cfg = config
    n = cfg.pod.n_bogies
    dt = float(cfg.dt * cfg.frame_skip)
    q_gap, q_acc, r = tuned_weights(cfg, q_gap, q_acc, r)
    if not r_u > 0:
        raise ParameterError(f"r_u={r_u} is invalid: allowed range is > 0 (R must be positive "
                             "definite)")
    for name, val in (("q_gap", q_gap), ("q_acc", q_acc), ("r", r), ("q_int", q_int)):
        if not val >= 0:
            raise ParameterError(f"{name}={val} is invalid: allowed range is >= 0")
    A, B, G, C_acc, Fx, qc, ne = magnet_model(cfg)
    nxm = A.shape[0]
    sysd = control.c2d(control.ss(A, np.hstack([B, G]), np.eye(nxm), 0.0), dt, method="zoh")
    Ad, BG = np.asarray(sysd.A), np.asarray(sysd.B)
    Bd, Gd = BG[:, :n], BG[:, n:]
    fst = np.asarray(cfg.static_forces, float)
    vmax = cfg.magnet_params.voltage_max
    # stage cost on X = [x, int e]
    nX = nxm + n
    sel_e = np.zeros((n, nxm))
    sel_e[:, :n] = np.eye(n)
    Cz = np.vstack([
        math.sqrt(q_gap / n) / cfg.gap_cost_scale * sel_e,
        math.sqrt(q_acc) / cfg.acc_cost_scale * C_acc[n:n + 1],
        math.sqrt(r / n) * (Fx / fst[:, None]),
    ])
    Q = np.zeros((nX, nX))
    Q[:nxm, :nxm] = Cz.T @ Cz
    Q[nxm:, nxm:] = (q_int / n) / cfg.gap_cost_scale ** 2 * np.eye(n)
    u_scale = vmax if u_scale is None else float(u_scale)
    if not u_scale > 0:
        raise ParameterError(f"u_scale={u_scale} is invalid: allowed range is > 0 V")
    R = (r_u / n) / u_scale ** 2 * np.eye(n)
    AX = np.zeros((nX, nX))
    AX[:nxm, :nxm] = Ad
    AX[nxm:, :nxm] = dt * sel_e
    AX[nxm:, nxm:] = np.eye(n)
    BX = np.vstack([Bd, np.zeros((n, n))])
    # conditioning: mm, 50 mm/s, 1 A, 1 mm s; volts
    lmax = float(np.max(np.abs(cfg.pod.offsets)))
    nq = n + 2
    pos = np.r_[np.full(n + 1, 1e-3), 1e-3 / lmax]
    m = ne - 2 * nq - n
    te = np.r_[pos, 50.0 * pos, np.full(m, 1e-3), np.full(n, 5e-2)]
    tx = np.r_[te, np.ones(n), np.full(n, 1e-3)]
    Tx, Txi, Tu = np.diag(tx), np.diag(1.0 / tx), vmax * np.eye(n)
    Qs, Rs = Tx @ Q @ Tx, Tu @ R @ Tu
    Ks, _, _ = control.dlqr(Txi @ AX @ Tx, Txi @ BX @ Tu, 0.5 * (Qs + Qs.T), 0.5 * (Rs + Rs.T))
    K = Tu @ np.asarray(Ks) @ Txi
    poles = np.linalg.eigvals(AX - BX @ K)
    # Kalman filter on x from gaps, accelerations, pitch rate and currents
    sn = float(cfg.sensor_noise)
    sig = np.sqrt(np.asarray(meas_noise, float) ** 2 + (sn * np.array(
        [GAP_SCALE, BOGIE_ACC_SCALE, BODY_ACC_SCALE, PITCH_RATE_SCALE, CURRENT_SCALE])) ** 2)
    Cy = np.vstack([sel_e, C_acc[:n + 1], np.eye(1, nxm, nq + n + 1),
                    np.hstack([np.zeros((n, ne)), np.eye(n)])])
    RN = np.diag(np.r_[np.full(n, sig[0] ** 2), np.full(n, sig[1] ** 2), sig[2] ** 2,
                       sig[3] ** 2, np.full(n, sig[4] ** 2)])
    QN = Gd @ (qc / dt * np.eye(n)) @ Gd.T + Bd @ (voltage_noise ** 2 * np.eye(n)) @ Bd.T
    tx1 = np.r_[te, np.ones(n)]
    ty = np.r_[np.full(n, 1e-3), np.ones(n + 1), 1e-3, np.ones(n)]
    Ti, Tyi = np.diag(1.0 / tx1), np.diag(1.0 / ty)
    As, Cs = Ti @ Ad @ np.diag(tx1), Tyi @ Cy @ np.diag(tx1)
    QNs, RNs = Ti @ QN @ Ti, Tyi @ RN @ Tyi
    _, Ps, _ = control.dlqe(As, np.eye(nxm), Cs, 0.5 * (QNs + QNs.T), RNs)
    Ps = np.asarray(Ps)
    Ms = Ps @ Cs.T @ np.linalg.inv(Cs @ Ps @ Cs.T + RNs)
    Mf = np.diag(tx1) @ Ms @ Tyi
    est_poles = np.linalg.eigvals(Ad - Ad @ Mf @ Cy)
    Mf_start = _start_gains(As, Cs, 0.5 * (QNs + QNs.T), RNs, START_PRIOR_FACTOR * Ps, Ms)
    Mf_start = np.diag(tx1) @ Mf_start @ Tyi
    return EMSLQGDesign(n=n, dt=dt, Ad=Ad, Bd=Bd, K=K, poles=poles, Cy=Cy, Mf=Mf,
                        est_poles=est_poles, open_loop_poles=np.linalg.eigvals(A),
                        Mf_start=Mf_start)


def _start_gains(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray, P0: np.ndarray,
                 M_inf: np.ndarray) -> np.ndarray:
    """Kalman measurement-update gains (k, nx, ny) from the prior ``P0`` (nx, nx) until within
    :data:`START_GAIN_TOL` of the stationary ``M_inf`` (Frobenius, relative), at most
    :data:`START_GAIN_MAX_STEPS`; ``x+ = A x + w`` (cov ``Q``), ``y = C x + v`` (cov ``R``)."""
    out = []
    P = P0
    eye = np.eye(A.shape[0])
    ref = np.linalg.norm(M_inf)
    for _ in range(START_GAIN_MAX_STEPS):
        M = np.linalg.solve(C @ P @ C.T + R, C @ P).T
        if np.linalg.norm(M - M_inf) <= START_GAIN_TOL * ref:
            break
        out.append(M)
        P = A @ ((eye - M @ C) @ P) @ A.T + Q
        P = 0.5 * (P + P.T)
    return np.array(out).reshape(len(out), *M_inf.shape)


class EMSLQGController(Controller):
    """LQR on a Kalman estimate with the coil currents as states; coil voltages out.

    Requires ``HyperloopEMS-v0`` with ``action_mode="voltage"``. Parameters: those of
    :func:`design_lqr_ems`, ``int_limit`` (clamp of each integral [m s]) and ``name``.
    """

    name = "lqr-ems"

    def __init__(self, config, int_limit: float = 0.05, name: str = "lqr-ems",
                 **design_kwargs) -> None:
        super().__init__(config)
        if getattr(config, "ENV_ID", None) != "HyperloopEMS-v0" or config.action_mode != "voltage":
            raise ParameterError(f"action_mode={config.action_mode!r} is invalid for the lqr-ems "
                                 "controller: allowed is 'voltage' on HyperloopEMS-v0")
        self.name = name
        self.design = d = design_lqr_ems(config, **design_kwargs)
        n = self.n
        nxm = d.Ad.shape[0]
        self.int_limit = float(int_limit)
        em = self.magnet = config.magnet_params
        self.vmax = em.voltage_max
        self.u0 = em.resistance * config.nominal_currents
        # exact linearisation of the magnet (module docstring): per bogie F0, i0, k_s, k_i
        self._f0 = np.asarray(config.static_forces, float)
        self._i0 = np.asarray(config.nominal_currents, float)
        self._g0 = float(config.nominal_gap)
        self._ks, self._ki = 2.0 * self._f0 / self._g0, 2.0 * self._f0 / self._i0
        self._b0 = force_rate_gain(em, self._i0, self._g0)
        self._Kx, self._Ki = d.K[:, :nxm].T.copy(), d.K[:, nxm:].T.copy()
        self._AdT, self._BdT, self._CyT, self._MfT = d.Ad.T.copy(), d.Bd.T.copy(), \
            d.Cy.T.copy(), d.Mf.T.copy()
        self._Mstart = d.Mf_start
        d_obs = 3 * n + 2 + (n if config.preview else 0) + n
        self._ycols = np.r_[np.arange(n), np.arange(2 * n, 3 * n + 2), np.arange(d_obs - n, d_obs)]
        self._yscale = np.r_[np.full(n, GAP_SCALE), np.full(n, BOGIE_ACC_SCALE), BODY_ACC_SCALE,
                             PITCH_RATE_SCALE, np.full(n, CURRENT_SCALE)]
        self.reset(1)

    def _reset_rows(self, rows: np.ndarray) -> None:
        B, nx = self._batch, self.design.Ad.shape[0]
        if not hasattr(self, "_xp") or self._xp.shape[0] != B:
            self._xp = np.zeros((B, nx))
            self._integ = np.zeros((B, self.n))
            self._age = np.zeros(B, dtype=np.int64)
            rows = np.ones(B, dtype=bool)
        self._xp[rows] = 0.0
        self._integ[rows] = 0.0
        self._age[rows] = 0

    def linear_current(self, gap_error: np.ndarray, current: np.ndarray) -> np.ndarray:
        """The design model's current deviation [A] (B, n) that makes the magnet's true force.

        ``(k (i/g)^2 - F0 + k_s e) / k_i``: with it ``delta F = k_i delta i - k_s e`` holds
        exactly at any gap ``g = g0 + e`` [m] and current ``i`` [A].
        """
        g = np.maximum(self._g0 + gap_error, MIN_GAP_FRACTION * self._g0)
        f = self.magnet.force_constant * (current / g) ** 2
        return (f - self._f0 + self._ks * gap_error) / self._ki

    def _act(self, obs: np.ndarray) -> np.ndarray:
        n = self.n
        raw = obs[:, self._ycols].astype(float)
        y = raw * self._yscale
        e = y[:, :n]
        current = np.maximum(self._i0 + y[:, -n:], 0.0)
        y[:, -n:] = self.linear_current(e, current)  # measured in the design coordinates
        # the voltage changes the force at b(i, g) (u - R i), designed at b0 (u - R i0 - ...)
        b = force_rate_gain(self.magnet, np.maximum(current, MIN_CURRENT),
                            np.maximum(self._g0 + e, MIN_GAP_FRACTION * self._g0))
        innov = y - self._xp @ self._CyT
        innov[np.abs(raw) >= OBS_CLIP] = 0.0
        xpost = self._xp + innov @ self._MfT
        young = np.flatnonzero(self._age < len(self._Mstart))
        if young.size:  # the start of an episode: time-varying gains from the start prior
            xpost[young] = self._xp[young] + np.einsum(
                "bij,bj->bi", self._Mstart[self._age[young]], innov[young])
        self._age += 1
        du = -(xpost @ self._Kx + self._integ @ self._Ki)  # on the design model [V]
        r = self.magnet.resistance
        di = y[:, -n:]
        u = r * current + self._b0 / b * (du - r * di)
        act = np.clip((u - self.u0) / self.vmax, -1.0, 1.0).astype(np.float32)
        u_app = np.clip(self.u0 + act.astype(float) * self.vmax, -self.vmax, self.vmax)
        # what the supply gave, in design terms
        applied = r * di + b / self._b0 * (u_app - r * current)
        self._integ = np.clip(self._integ + self.dt * y[:, :self.n], -self.int_limit,
                              self.int_limit)
        self._xp = xpost @ self._AdT + applied @ self._BdT
        return act


def force_rate_gain(magnet, current, gap):
    r"""Gain ``b`` [N/(V s)] of the force rate on the coil voltage, :math:`\dot F = b\,(u - R i)`.

    From :math:`F = k (i/g)^2` and :math:`\dot\lambda = u - R i`:
    :math:`b = 2F/(i L(g)) = 2 k i / (g^2 L(g))`, which is :math:`i/g` without leakage (the
    force at constant flux does not depend on the gap). Arrays broadcast; ``current`` > 0.
    """
    return 2.0 * magnet.force_constant * current / (gap ** 2 * magnet.inductance(gap))


def lqr_ems(env) -> EMSLQGController:
    """The default ``lqr-ems`` controller for a ``HyperloopEMS-v0`` (voltage mode)."""
    return EMSLQGController.from_env(env)
