"""One interface for every controller of ``Hyperloop-v0``.

A controller maps observations to actions like a Stable-Baselines3 policy:
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``, for a
single observation (shape (d,)) or a batch (shape (B, d)), so SB3's ``evaluate_policy`` runs
any of them. Classical controllers keep their internal states (integrators, estimators)
per batch row and reset a row when ``episode_start`` is true for it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from hyperloop_env.envs.core import GAP_SCALE, EnvConfig


def env_config(env: gym.Env | VectorEnv) -> EnvConfig:
    """The :class:`EnvConfig` behind a single or vector ``Hyperloop-v0`` (wrappers allowed)."""
    e = getattr(env, "unwrapped", env)
    cfg = getattr(e, "config", None)
    if cfg is None:
        raise ValueError(f"env={env!r} is invalid: allowed is a Hyperloop-v0 env or vector env")
    return cfg


class Controller(ABC):
    """Base class: batching, episode starts and the force-to-action map of the env.

    Parameters
    ----------
    config : EnvConfig
        The env's configuration (``env_config(env)``); must use ``action_mode="direct"``
        for controllers that output whole forces.
    """

    name: str = "controller"

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.n = config.pod.n_bogies
        self.f_static = config.static_forces
        self.df = config.action_scale * self.f_static
        self.dt = config.dt * config.frame_skip
        self.fmax = float(config.magnet.force_max)
        self._batch = 0

    @classmethod
    def from_env(cls, env: gym.Env | VectorEnv, *args: Any, **kwargs: Any) -> Controller:
        """The controller for ``env`` (single or vector, wrappers allowed): ``cls(env_config(env),
        *args, **kwargs)``."""
        return cls(env_config(env), *args, **kwargs)

    # -- mapping between the env's observation/action and physical quantities ----------
    def gap_errors(self, obs: np.ndarray) -> np.ndarray:
        """Airgap deviations [m] (B, n) from sensor observations (B, d)."""
        return obs[:, : self.n].astype(float) * GAP_SCALE

    def action_from_force(self, force: np.ndarray) -> np.ndarray:
        """Action in [-1, 1] (float32) that commands ``force`` [N] in direct mode."""
        return np.clip((force - self.f_static) / self.df, -1.0, 1.0).astype(np.float32)

    def applied_force(self, action: np.ndarray) -> np.ndarray:
        """Force deviation from static [N] (B, n) that the env applies for ``action`` in
        direct mode: the action clipped to [-1, 1], the force to ``[0, force_max]``."""
        act = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0).astype(float)
        return np.clip(self.f_static + act * self.df, 0.0, self.fmax) - self.f_static

    def applied(self, action: np.ndarray) -> None:
        """Tell the controller that the env received ``action`` (B, n) in place of the one it
        returned last, e.g. with a learned residual added on top.

        Controllers that model their own past forces (``lqr``, ``lqr-preview``) correct their
        state prediction; the default, for controllers whose state does not depend on their
        own actions (the PIDs), does nothing.
        """
        return None

    # -- SB3-style API -------------------------------------------------------------------
    def reset(self, n_envs: int = 1) -> None:
        """Clear internal state for ``n_envs`` batch rows."""
        self._batch = int(n_envs)
        self._reset_rows(np.ones(self._batch, dtype=bool))

    def predict(self, observation: np.ndarray, state: object = None,
                episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, object]:
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        obs2 = obs[None, :] if single else obs
        if obs2.shape[0] != self._batch:
            self.reset(obs2.shape[0])
        elif episode_start is not None:
            starts = np.atleast_1d(np.asarray(episode_start, dtype=bool))
            if starts.any():
                self._reset_rows(starts)
        act = self._act(obs2)
        return (act[0] if single else act), state

    @abstractmethod
    def _reset_rows(self, rows: np.ndarray) -> None:
        """Reset the internal state of the batch rows where ``rows`` is true."""

    @abstractmethod
    def _act(self, obs: np.ndarray) -> np.ndarray:
        """Actions (B, n) for observations (B, d)."""
