"""Residual policies: a learned correction on top of a registry controller.

A residual policy acts through a *base* controller of :mod:`baselines.registry` (for example
``lqr-preview``) in ``action_mode="direct"``. Per step, with ``a_b`` the base controller's
action for the observation and ``r`` the policy's action (both normalised, (B, n)):

.. math::

    a = \\operatorname{clip}(a_b + s\\, r,\\ -1,\\ 1),

``s`` the residual scale (``residual.scale`` of a training config; in units of the direct
action, so ``s * action_scale * F_static`` newtons per unit of ``r``). The base controller is
told the action the env actually received (:meth:`baselines.base.Controller.applied`), so an
estimator inside it (the Kalman filters of ``lqr`` and ``lqr-preview``) predicts with the
force that was applied, not with the one it proposed. A zero residual reproduces the base
controller exactly.

**Decision interval.** The base controller acts every env step (1 ms); the policy decides a
new residual every ``hold`` env steps of an episode, counted from its first step, and the
residual is held in between (``residual.hold`` of a training config, default 1). A residual
changes the cost mostly through its low-frequency content (the pod filters a 1 kHz white
residual almost entirely: on the evaluation guideways, exploration noise of 0.14 in ``r``
moved the episode cost by under 0.01 %), so deciding at 100 Hz (``hold=10``) loses little
authority and gives the policy-gradient estimate ten times fewer, more consequential
decisions per episode. In training, :class:`ResidualVecEnv` makes one SB3 step of ``hold``
env steps: its reward is the sum over them, and a row whose episode ends inside it reports
the end there (its ``terminal_observation`` from that env step) and runs its next episode on
the base controller alone (zero residual) up to the next decision.

The same :class:`ResidualAction` serves training (:class:`ResidualVecEnv`, between the
native vector env and SB3's monitor/normalisation wrappers) and evaluation
(:class:`agents.policy.SB3Policy` of a policy whose card names a ``residual`` base), so the
policy meets the same composition in both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from baselines.base import Controller

#: Registry names that cannot be a residual's base: the non-causal reference and the shipped
#: learned policies.
NOT_A_BASE = ("bound", "bound-replay", "ppo", "ppo-v0")

#: Longest decision interval [env steps] (100 ms at the 1 ms step: well below an episode).
MAX_HOLD = 100


def check_residual(spec: Any, env_kwargs: dict[str, Any], where: str = "residual") -> dict:
    """Validate a ``residual:`` specification ``{base: name, scale: s, hold: k}`` against the env
    keywords it will run with; returns it normalised (``base`` str, ``scale`` float).

    Raises
    ------
    ValueError
        Naming the key, the value and what is allowed: an unknown or unavailable base
        controller, a scale outside (0, 2], or env keywords that differ from those the base
        controller needs (:func:`baselines.registry.controller_env_kwargs`).
    """
    from baselines import registry

    if not isinstance(spec, dict) or set(spec) - {"base", "scale", "hold"} or "base" not in spec:
        raise ValueError(f"{where}={spec!r} is invalid: allowed is a mapping with keys base "
                         "(a controller name), scale (a number in (0, 2]) and hold (env steps "
                         "per decision)")
    base = spec["base"]
    allowed = [n for n in registry.available() if n not in NOT_A_BASE]
    if base not in allowed:
        raise ValueError(f"{where}.base={base!r} is invalid: allowed is a causal registry "
                         f"controller, one of {allowed}")
    scale = spec.get("scale", 0.25)
    if (isinstance(scale, bool) or not isinstance(scale, (int, float))
            or not math.isfinite(scale) or not 0.0 < scale <= 2.0):
        raise ValueError(f"{where}.scale={scale!r} is invalid: allowed range is (0, 2]")
    hold = spec.get("hold", 1)
    if isinstance(hold, bool) or not isinstance(hold, int) or not 1 <= hold <= MAX_HOLD:
        raise ValueError(f"{where}.hold={hold!r} is invalid: allowed is an integer in "
                         f"[1, {MAX_HOLD}] (env steps per policy decision)")
    if env_kwargs.get("action_mode", "direct") != "direct":
        raise ValueError(f"env.action_mode={env_kwargs['action_mode']!r} is invalid with "
                         f"{where}: allowed is 'direct' (the base controller commands forces)")
    for key, val in registry.controller_env_kwargs(base).items():
        if env_kwargs.get(key) != val:
            raise ValueError(f"env.{key}={env_kwargs.get(key)!r} is invalid with {where}.base="
                             f"{base!r}: allowed is {val!r} (the sensors the base controller "
                             "needs)")
    return {"base": str(base), "scale": float(scale), "hold": int(hold)}


class ResidualAction:
    """``clip(base(obs) + scale * residual, -1, 1)``, telling ``base`` what was applied.

    Parameters
    ----------
    base : Controller
        A direct-mode controller built for the env (``make_controller(name, env)``).
    scale : float
        Residual scale ``s`` (module docstring), in units of the direct action.
    hold : int
        Env steps per policy decision (module docstring); the caller holds the residual.
    """

    def __init__(self, base: Controller, scale: float, hold: int = 1) -> None:
        self.base = base
        self.scale = float(scale)
        self.hold = int(hold)

    def reset(self, n_envs: int) -> None:
        """Clear the base controller for ``n_envs`` rows."""
        self.base.reset(n_envs)

    def __call__(self, obs: np.ndarray, residual: np.ndarray,
                 episode_start: np.ndarray | None = None) -> np.ndarray:
        """Actions (B, n) float32 for raw observations (B, d) and residuals (B, n); rows with
        ``episode_start`` true restart the base controller first."""
        base, _ = self.base.predict(obs, episode_start=episode_start)
        res = np.asarray(residual, dtype=np.float32).reshape(base.shape)
        act = np.clip(base + np.float32(self.scale) * res, -1.0, 1.0).astype(np.float32)
        self.base.applied(act)
        return act


class ResidualVecEnv(VecEnvWrapper):
    """An SB3 ``VecEnv`` whose actions are residuals on a base controller.

    Wraps the raw (un-normalised) vector env: the base controller sees the env's own
    observations; put ``VecMonitor``/``VecNormalize`` outside. Observations, rewards and
    autoreset are the wrapped env's.

    Parameters
    ----------
    venv : VecEnv
        A ``Hyperloop-v0`` vector env in ``action_mode="direct"``
        (:class:`~agents.common.vec_env.HyperloopSB3VecEnv`).
    base : str
        Registry name of the base controller.
    scale : float
        Residual scale (module docstring).
    hold : int
        Env steps per SB3 step (policy decision), module docstring.
    """

    def __init__(self, venv: VecEnv, base: str, scale: float, hold: int = 1) -> None:
        from baselines.registry import make_controller

        super().__init__(venv)
        self.residual = ResidualAction(make_controller(base, venv), scale, hold)
        self._obs: np.ndarray | None = None
        self._starts = np.ones(self.num_envs, dtype=bool)
        self._held = np.zeros((self.num_envs, venv.action_space.shape[0]), dtype=np.float32)

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self.residual.reset(self.num_envs)
        self._obs = obs
        self._starts = np.zeros(self.num_envs, dtype=bool)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._obs is None:
            raise ValueError("ResidualVecEnv.step_async before reset: allowed is reset() first")
        self._held = np.asarray(actions, dtype=np.float32).reshape(self._held.shape)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        B = self.num_envs
        total = np.zeros(B, dtype=np.float32)
        ended = np.zeros(B, dtype=bool)
        infos: list[dict] = [{} for _ in range(B)]
        held = self._held.copy()
        obs = self._obs
        for _ in range(self.residual.hold):
            act = self.residual(obs, held, self._starts)
            obs, rewards, dones, step_infos = self.venv.step(act)
            dones = np.asarray(dones, dtype=bool)
            total += np.where(ended, np.float32(0.0), rewards)
            for b in np.flatnonzero(dones & ~ended):
                infos[b] = step_infos[b]
            held[dones] = 0.0  # the next episode: the base alone until the next decision
            ended |= dones
            self._starts = dones
        self._obs = obs
        return obs, total, ended, infos
