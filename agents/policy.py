"""Load a trained Stable-Baselines3 policy as a ``Hyperloop-v0`` controller, without pickles.

By default nothing in a policy file is unpickled (:mod:`agents.common.safe_load`): the
weights come from the zip's ``policy.pth`` through ``torch.load(weights_only=True)``, the
algorithm and architecture from the JSON card ``NAME.json``, the observation-normalisation
statistics from ``NAME_obs_rms.npz``. The network is built for the algorithm on the card, so
PPO, SAC and TD3 policies trained by ``hyperloop train`` all load.

A card with a ``residual`` entry (``{"base": name, "scale": s, "hold": k}``) marks a residual
policy: its actions correct those of the registry controller ``base``
(:mod:`agents.common.residual`), which :meth:`SB3Policy.from_env` builds for the same env; the
policy decides every ``k`` env steps of an episode and its residual is held in between.

``trust_pickle=True`` (``hyperloop benchmark --trust-pickle``) loads a foreign SB3 zip the
SB3 way (``ALGO.load``) and its ``NAME_vecnormalize.pkl``; both are pickles, which can run
arbitrary code: use it only for files you trust.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import Controller, env_config
from baselines.registry import make_controller, register_controller, register_loader
from hyperloop_env.envs.core import EnvConfig

from .common.residual import ResidualAction
from .common.safe_load import (
    PolicyFileError,
    build_policy,
    card_path,
    load_obs_rms,
    obs_rms_path,
    read_card,
    read_state_dict,
)

#: Where the shipped PPO policy lives (``hyperloop benchmark`` picks it up as ``ppo``): package
#: data of ``agents`` (declared in pyproject.toml), found through importlib.resources, so it
#: is the same file in a checkout and in an installed wheel, whatever the working directory.
SHIPPED_POLICY = Path(str(files("agents").joinpath("policies", "ppo_hyperloop.zip")))

#: Shipped policies by registry name: ``ppo`` (issue 9: a residual on ``lqr-preview`` with
#: the measured preview) and, for one release beside it, ``ppo-v0`` (issue 4: a residual on
#: the retuned PID with the v0 preview, the lead bogie's record handed to the trailing ones).
SHIPPED_POLICIES = {
    "ppo": SHIPPED_POLICY,
    "ppo-v0": SHIPPED_POLICY.with_name("ppo_hyperloop_v0.zip"),
}


class SB3Policy(Controller):
    """A saved SB3 policy plus optional observation-normalisation statistics.

    Parameters
    ----------
    config : EnvConfig
        Configuration of the env the policy acts in (its spaces must match the policy's).
    model_path : path
        The SB3 ``.zip``; its card ``<model>.json`` must sit beside it unless ``trust_pickle``.
    name : str, optional
    trust_pickle : bool
        Load with ``ALGO.load`` and the sibling ``<model>_vecnormalize.pkl`` (pickles: trusted
        files only). ``algo`` then names the SB3 class (default: the card's, else ``"PPO"``).
    algo : str, optional
        Only with ``trust_pickle`` and no card.
    base : Controller, optional
        The base controller of a residual policy (required when the card names one;
        :meth:`from_env` builds it).

    Raises
    ------
    PolicyFileError
        (a ``ValueError``) naming the file that is missing, truncated or does not match.
    """

    def __init__(self, config: EnvConfig, model_path: str | Path, name: str | None = None,
                 trust_pickle: bool = False, algo: str | None = None,
                 base: Controller | None = None) -> None:
        super().__init__(config)
        path = Path(model_path)
        self.name = name or path.stem
        self.path = path
        obs_dim = self._obs_dim(config)
        self._obs_rms: tuple[np.ndarray, np.ndarray, float, float] | None = None
        self._residual: ResidualAction | None = None
        self._starts: np.ndarray | None = None
        self._held: np.ndarray | None = None  # (B, n) residual held between decisions
        self._clock = np.zeros(0, dtype=np.int64)  # (B,) env steps since each episode start
        spec = residual_spec(path)
        if spec is not None:
            if base is None:
                raise PolicyFileError(f"policy card {card_path(path)} names residual base "
                                      f"{spec['base']!r}: allowed is loading it through "
                                      "SB3Policy.from_env, which builds the base controller")
            self._residual = ResidualAction(base, spec["scale"], int(spec.get("hold", 1)))
        if trust_pickle:
            self._policy = self._load_pickled(path, algo, obs_dim)
        else:
            card = read_card(card_path(path))
            state = read_state_dict(path)
            obs_space, act_space = self._spaces(config)
            self._policy = build_policy(card, config, obs_space, act_space, state, path)
            stats = obs_rms_path(path)
            if card.get("obs_normalized", stats.exists()):
                self._obs_rms = load_obs_rms(stats, obs_dim)

    def _load_pickled(self, path: Path, algo: str | None, obs_dim: int):
        import pickle

        import stable_baselines3 as sb3

        if not path.exists():
            raise PolicyFileError(f"policy file {path} is missing: allowed is an existing SB3 .zip")
        if algo is None:
            card = card_path(path)
            algo = read_card(card)["algo"] if card.exists() else "PPO"
        cls = getattr(sb3, algo, None)
        if cls is None:
            raise PolicyFileError(f"algo={algo!r} is invalid: allowed is an SB3 algorithm name")
        try:
            model = cls.load(str(path), device="cpu")
        except Exception as exc:  # unpickling raises anything for a damaged file
            raise PolicyFileError(f"policy file {path} is invalid: {cls.__name__}.load failed "
                                  f"({type(exc).__name__}: {exc})") from None
        want = model.observation_space.shape
        if want != (obs_dim,):
            raise PolicyFileError(f"policy file {path}: observation shape {want} does not match "
                                  f"the env's ({obs_dim},): allowed is a policy trained on the "
                                  "same env configuration")
        vn = path.with_name(path.stem + "_vecnormalize.pkl")
        if vn.exists():
            try:
                with open(vn, "rb") as fh:
                    stats = pickle.load(fh)  # the caller chose trust_pickle
                rms, clip, eps = stats.obs_rms, float(stats.clip_obs), float(stats.epsilon)
            except Exception as exc:  # unpickling raises anything for a damaged file
                raise PolicyFileError(f"normalisation statistics {vn} are invalid: "
                                      f"{type(exc).__name__}: {exc}") from None
            self._obs_rms = (np.asarray(rms.mean, float), np.asarray(rms.var, float), clip, eps)
        return model.policy

    @staticmethod
    def _spaces(config):
        """(observation, action) spaces of the env, as the policy was built for."""
        from hyperloop_env.envs.core import make_spaces

        act, obs = make_spaces(config)
        return obs, act

    @staticmethod
    def _obs_dim(config: EnvConfig) -> int:
        from hyperloop_env.envs.core import obs_size

        return obs_size(config)

    @classmethod
    def from_env(cls, env: Any, model_path: str | Path, **kwargs: Any) -> SB3Policy:
        """The policy for ``env``, with its residual base controller built for ``env`` when
        the card names one."""
        spec = residual_spec(Path(model_path))
        if spec is not None:
            kwargs.setdefault("base", make_controller(spec["base"], env))
        return cls(env_config(env), model_path, **kwargs)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform: clip((obs - mean) / sqrt(var + eps))."""
        if self._obs_rms is None:
            return obs
        mean, var, clip, eps = self._obs_rms
        z = (obs - mean) / np.sqrt(var + eps)
        return np.clip(z, -clip, clip).astype(np.float32)

    def _reset_rows(self, rows: np.ndarray) -> None:
        """Feed-forward policies keep no state; a residual policy's base controller and
        decision clock restart these rows at the next step."""
        self._starts = np.array(rows, dtype=bool)

    def _policy_action(self, obs: np.ndarray) -> np.ndarray:
        act, _ = self._policy.predict(self.normalize(obs), deterministic=True)
        return np.asarray(act, dtype=np.float32).reshape(obs.shape[0], -1)

    def _act(self, obs: np.ndarray) -> np.ndarray:
        if self._residual is None:
            return self._policy_action(obs)
        B = obs.shape[0]
        starts, self._starts = self._starts, None
        if self._held is None or self._held.shape[0] != B:
            self._held = np.zeros((B, self.n), dtype=np.float32)
            self._clock = np.zeros(B, dtype=np.int64)
        if starts is not None:
            self._clock[starts] = 0
        decide = self._clock % self._residual.hold == 0  # a new residual every hold steps
        if decide.any():
            self._held[decide] = self._policy_action(obs)[decide]
        self._clock += 1
        return self._residual(obs, self._held, starts)


def residual_spec(path: Path) -> dict | None:
    """The card's ``residual`` entry (``{"base": name, "scale": s, "hold": k}``), or ``None``."""
    card = card_path(path)
    if not card.exists():
        return None
    spec = read_card(card).get("residual")
    if spec is None:
        return None
    if not (isinstance(spec, dict) and isinstance(spec.get("base"), str)
            and isinstance(spec.get("scale"), (int, float))):
        raise PolicyFileError(f"policy card {card}: residual={spec!r} is invalid: allowed is "
                              '{"base": controller name, "scale": number}')
    return spec


def card_env_kwargs(path: str | Path) -> dict:
    """Env keywords stored in a policy's card (``<policy>.json`` beside it), else empty."""
    card = card_path(path)
    if not card.exists():
        return {}
    return dict(read_card(card).get("env_kwargs", {}))


def _load_zip(env: Any, path: Path, name: str, trust_pickle: bool = False) -> SB3Policy:
    return SB3Policy.from_env(env, path, name=name, trust_pickle=trust_pickle)


def _shipped(name: str, path: Path):
    """Registry factory of the shipped policy ``name`` at ``path``."""
    def factory(env: Any) -> SB3Policy:
        if not path.exists():
            raise ValueError(f"controller={name!r} is invalid: policy file {path} not found")
        return SB3Policy.from_env(env, path, name=name)

    return factory


def register() -> None:
    """Plug the SB3 policies into :mod:`baselines.registry`: the shipped policies
    (:data:`SHIPPED_POLICIES`) and ``*.zip`` paths.

    Called on import of :mod:`agents` and by the ``hyperloop_dynamics.controllers`` entry point.
    """
    for name, path in SHIPPED_POLICIES.items():
        register_controller(name, _shipped(name, path),
                            env_kwargs=lambda p=path: card_env_kwargs(p), available=path.exists)
    register_loader(".zip", _load_zip, env_kwargs=card_env_kwargs)
