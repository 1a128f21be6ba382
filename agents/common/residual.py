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


def check_residual(spec: Any, env_kwargs: dict[str, Any], where: str = "residual") -> dict:
    """Validate a ``residual:`` specification ``{base: name, scale: s}`` against the env
    keywords it will run with; returns it normalised (``base`` str, ``scale`` float).

    Raises
    ------
    ValueError
        Naming the key, the value and what is allowed: an unknown or unavailable base
        controller, a scale outside (0, 2], or env keywords that differ from those the base
        controller needs (:func:`baselines.registry.controller_env_kwargs`).
    """
    from baselines import registry

    if not isinstance(spec, dict) or set(spec) - {"base", "scale"} or "base" not in spec:
        raise ValueError(f"{where}={spec!r} is invalid: allowed is a mapping with keys base "
                         "(a controller name) and scale (a number in (0, 2])")
    base = spec["base"]
    names = registry.available()
    if base not in names or base in ("bound", "bound-replay", "ppo"):
        allowed = [n for n in names if n not in ("bound", "bound-replay", "ppo")]
        raise ValueError(f"{where}.base={base!r} is invalid: allowed is a causal registry "
                         f"controller, one of {allowed}")
    scale = spec.get("scale", 0.25)
    if (isinstance(scale, bool) or not isinstance(scale, (int, float))
            or not math.isfinite(scale) or not 0.0 < scale <= 2.0):
        raise ValueError(f"{where}.scale={scale!r} is invalid: allowed range is (0, 2]")
    if env_kwargs.get("action_mode", "direct") != "direct":
        raise ValueError(f"env.action_mode={env_kwargs['action_mode']!r} is invalid with "
                         f"{where}: allowed is 'direct' (the base controller commands forces)")
    for key, val in registry.controller_env_kwargs(base).items():
        if env_kwargs.get(key) != val:
            raise ValueError(f"env.{key}={env_kwargs.get(key)!r} is invalid with {where}.base="
                             f"{base!r}: allowed is {val!r} (the sensors the base controller "
                             "needs)")
    return {"base": str(base), "scale": float(scale)}


class ResidualAction:
    """``clip(base(obs) + scale * residual, -1, 1)``, telling ``base`` what was applied.

    Parameters
    ----------
    base : Controller
        A direct-mode controller built for the env (``make_controller(name, env)``).
    scale : float
        Residual scale ``s`` (module docstring), in units of the direct action.
    """

    def __init__(self, base: Controller, scale: float) -> None:
        self.base = base
        self.scale = float(scale)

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
    """

    def __init__(self, venv: VecEnv, base: str, scale: float) -> None:
        from baselines.registry import make_controller

        super().__init__(venv)
        self.residual = ResidualAction(make_controller(base, venv), scale)
        self._obs: np.ndarray | None = None
        self._starts = np.ones(self.num_envs, dtype=bool)

    @property
    def config(self) -> Any:
        """The wrapped env's configuration (what :func:`baselines.base.env_config` reads)."""
        return self.venv.config

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self.residual.reset(self.num_envs)
        self._obs = obs
        self._starts = np.zeros(self.num_envs, dtype=bool)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        if self._obs is None:
            raise ValueError("ResidualVecEnv.step_async before reset: allowed is reset() first")
        act = self.residual(self._obs, actions, self._starts)
        self.venv.step_async(act)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        obs, rewards, dones, infos = self.venv.step_wait()
        self._obs = obs
        self._starts = np.asarray(dones, dtype=bool).copy()
        return obs, rewards, dones, infos
