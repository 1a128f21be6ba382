"""An actor-critic policy whose actor is one small network shared by every bogie.

Each bogie's action comes from the same MLP applied to that bogie's local sensor channels
(gap error, its rate, its acceleration, and its preview channels when the env has them: one
with ``preview=True``, ``preview_steps + 1`` with ``preview="measured"``) together with
the pod terms every bogie shares (body heave acceleration, pitch rate, the pod means of the
local channels) and the bogie's longitudinal position ``l_i / (L/2)`` (so front and rear can
act differently, e.g. against pitch). The critic is an ordinary MLP on the whole observation.

Sharing the actor makes the number of actor weights independent of the number of bogies and
lets every bogie's experience train the same map (n times the samples per update). The
observation layout is the sensor layout of ``Hyperloop-v0`` (see its docstring): ``n`` gaps,
``n`` rates, ``n`` accelerations, the 2 body channels, then ``n * k`` preview channels
(bogie-major, ``k`` per bogie).
"""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn


def preview_channels_of(preview: bool | str, preview_steps: int) -> int:
    """Preview channels per bogie in a sensor observation: 0 (``preview=False``), 1 (``True``:
    the surface under the bogie one step ahead) or ``preview_steps + 1`` (``"measured"``)."""
    if preview == "measured":
        return int(preview_steps) + 1
    return 1 if preview else 0


class SharedBogieExtractor(nn.Module):
    """Latent features: per-bogie actor latents (B, n * h) and a critic latent (B, hv)."""

    def __init__(
        self,
        obs_dim: int,
        n_bogies: int,
        preview_channels: int,
        offsets: np.ndarray,
        actor_hidden: tuple[int, ...] = (64, 64),
        critic_hidden: tuple[int, ...] = (128, 128),
    ):
        super().__init__()
        self.n = int(n_bogies)
        self.k = int(preview_channels)
        expected = 3 * self.n + 2 + self.n * self.k
        if obs_dim != expected:
            raise ValueError(f"obs_dim={obs_dim} is invalid for {self.n} bogies with "
                             f"{self.k} preview channels each: allowed is {expected} (sensor "
                             "observation)")
        self.n_local = 3 + self.k
        half = max(float(np.max(np.abs(offsets))), 1e-9)
        self.register_buffer(
            "pos", torch.as_tensor(np.asarray(offsets) / half, dtype=torch.float32)
        )
        in_dim = self.n_local + 1 + 2 + self.n_local  # local, position, body terms, pod means
        layers: list[nn.Module] = []
        d = in_dim
        for h in actor_hidden:
            layers += [nn.Linear(d, h), nn.Tanh()]
            d = h
        self.actor = nn.Sequential(*layers)
        self.h = d
        layers = []
        d = obs_dim
        for h in critic_hidden:
            layers += [nn.Linear(d, h), nn.Tanh()]
            d = h
        self.critic = nn.Sequential(*layers)
        self.latent_dim_pi = self.n * self.h
        self.latent_dim_vf = d

    def _local(self, obs: torch.Tensor) -> torch.Tensor:
        n = self.n
        sensors = obs[:, :3 * n].reshape(-1, 3, n).transpose(1, 2)  # (B, n, 3)
        preview = obs[:, 3 * n + 2:].reshape(-1, n, self.k)         # (B, n, k)
        local = torch.cat([sensors, preview], dim=-1)               # (B, n, n_local)
        body = obs[:, 3 * n:3 * n + 2].unsqueeze(1).expand(-1, n, -1)  # (B, n, 2)
        means = local.mean(dim=1, keepdim=True).expand(-1, n, -1)
        pos = self.pos.view(1, n, 1).expand(obs.shape[0], -1, -1)
        return torch.cat([local, pos, body, means], dim=-1)

    def forward_actor(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(self._local(obs)).reshape(obs.shape[0], self.n * self.h)

    def forward_critic(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(obs), self.forward_critic(obs)


class PerBogieHead(nn.Module):
    """The shared last layer: (B, n * h) -> (B, n), one linear map applied to each bogie."""

    def __init__(self, h: int, n: int):
        super().__init__()
        self.h, self.n = h, n
        self.lin = nn.Linear(h, 1)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.lin(latent.view(latent.shape[0], self.n, self.h)).squeeze(-1)


class BogieSharedPolicy(ActorCriticPolicy):
    """SB3 actor-critic with the bogie-shared actor (use as ``policy`` in PPO/A2C).

    Extra ``policy_kwargs``: ``n_bogies`` (int), ``preview_channels`` (int, per bogie:
    :func:`preview_channels_of`), ``offsets`` (list of the bogie offsets [m]), ``actor_hidden``,
    ``critic_hidden`` (layer sizes). ``preview`` (bool) is what saves from before the
    measured preview stored in place of ``preview_channels`` (``True``: one channel).
    """

    def __init__(self, observation_space, action_space, lr_schedule, n_bogies: int = 20,
                 preview_channels: int = 0, offsets=None, actor_hidden=(64, 64),
                 critic_hidden=(128, 128), preview: bool | None = None, **kwargs):
        if preview is not None and not preview_channels:
            preview_channels = preview_channels_of(bool(preview), 0)
        self._bogie_cfg = {
            "n_bogies": n_bogies,
            "preview_channels": preview_channels,
            "offsets": np.zeros(n_bogies) if offsets is None else np.asarray(offsets),
            "actor_hidden": tuple(actor_hidden),
            "critic_hidden": tuple(critic_hidden),
        }
        kwargs.setdefault("ortho_init", True)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        c = self._bogie_cfg
        self.mlp_extractor = SharedBogieExtractor(
            int(self.features_dim), c["n_bogies"], c["preview_channels"], c["offsets"],
            c["actor_hidden"], c["critic_hidden"])

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        n = self._bogie_cfg["n_bogies"]
        if self.action_space.shape != (n,):
            raise ValueError(
                f"action shape {self.action_space.shape} is invalid: allowed is ({n},)"
            )
        self.action_net = PerBogieHead(self.mlp_extractor.h, n)
        if self.ortho_init:
            self.action_net.apply(lambda m: self.init_weights(m, gain=0.01))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)
