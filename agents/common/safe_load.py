"""Policy files without pickles: weights, architecture card and normalisation statistics.

A shipped policy is three files side by side:

* ``NAME.zip`` - the SB3 save; only its ``policy.pth`` entry (a ``state_dict`` of tensors) is
  read, through ``torch.load(weights_only=True)``, which refuses anything but tensors and
  plain containers. The ``data`` entry (base64 pickles of the spaces, schedules, ...) is
  never opened;
* ``NAME.json`` - the card: ``algo`` (SB3 class name), ``policy`` (``"MlpPolicy"`` or
  ``"BogieSharedPolicy"``), ``policy_kwargs`` (JSON) and the ``env_kwargs`` it was trained on;
* ``NAME_obs_rms.npz`` - observation-normalisation statistics as plain arrays (``mean``,
  ``var``, ``clip_obs``, ``epsilon``), loaded with ``np.load(allow_pickle=False)``.

Every malformed file raises :class:`PolicyFileError` (a ``ValueError``) naming the file.
"""

from __future__ import annotations

import io
import json
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

#: SB3 algorithms a card may name (the on- and off-policy ones ``hyperloop train`` runs).
ALGOS = ("PPO", "A2C", "SAC", "TD3", "DDPG")
#: Policy names a card may give (SB3's alias, or the project's shared-bogie actor-critic).
POLICIES = ("MlpPolicy", "BogieSharedPolicy")


class PolicyFileError(ValueError):
    """A policy file (zip, card or statistics) is missing, truncated or malformed."""


def obs_rms_path(model_path: str | Path) -> Path:
    """``NAME_obs_rms.npz`` beside ``NAME.zip``."""
    p = Path(model_path)
    return p.with_name(p.stem + "_obs_rms.npz")


def card_path(model_path: str | Path) -> Path:
    return Path(model_path).with_suffix(".json")


def read_card(path: str | Path) -> dict[str, Any]:
    """The JSON card, checked for ``algo`` and ``policy`` (raises :class:`PolicyFileError`)."""
    p = Path(path)
    try:
        card = json.loads(p.read_text())
    except FileNotFoundError:
        raise PolicyFileError(f"policy card {p} is missing: allowed is a NAME.json card beside "
                              "NAME.zip (write one with 'hyperloop train --ship'), or load a "
                              "foreign SB3 zip with --trust-pickle") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PolicyFileError(f"policy card {p} is invalid: not readable JSON ({exc})") from None
    if not isinstance(card, dict):
        raise PolicyFileError(f"policy card {p} is invalid: allowed is a JSON object")
    algo, policy = card.get("algo"), card.get("policy", "MlpPolicy")
    if algo not in ALGOS:
        raise PolicyFileError(f"policy card {p}: algo={algo!r} is invalid: allowed are "
                              f"{list(ALGOS)}")
    if policy not in POLICIES:
        raise PolicyFileError(f"policy card {p}: policy={policy!r} is invalid: allowed are "
                              f"{list(POLICIES)}")
    for key in ("policy_kwargs", "env_kwargs"):
        if not isinstance(card.get(key, {}), dict):
            raise PolicyFileError(f"policy card {p}: {key}={card[key]!r} is invalid: allowed "
                                  "is a JSON object")
    return card


def read_state_dict(model_path: str | Path) -> dict[str, Any]:
    """The ``policy.pth`` tensors of an SB3 zip, loaded with ``weights_only=True``."""
    import torch

    p = Path(model_path)
    try:
        with zipfile.ZipFile(p) as zf:
            raw = zf.read("policy.pth")
    except FileNotFoundError:
        raise PolicyFileError(f"policy file {p} is missing: allowed is an existing SB3 .zip") \
            from None
    except KeyError:
        raise PolicyFileError(f"policy file {p} is invalid: it has no policy.pth entry "
                              "(allowed is an SB3 save)") from None
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise PolicyFileError(f"policy file {p} is invalid: not a complete zip ({exc})") from None
    try:
        with warnings.catch_warnings():  # torch warns about a foreign pickle protocol first
            warnings.simplefilter("ignore", UserWarning)
            state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a damaged stream
        raise PolicyFileError(f"policy file {p}: policy.pth is invalid: allowed are tensors "
                              f"only, loadable with weights_only=True ({type(exc).__name__})") \
            from None
    if not isinstance(state, dict):
        raise PolicyFileError(f"policy file {p}: policy.pth is invalid: allowed is a state_dict")
    return state


def save_obs_rms(path: str | Path, mean: np.ndarray, var: np.ndarray, clip_obs: float,
                 epsilon: float) -> Path:
    """Write normalisation statistics as plain arrays (atomic: temporary file, then rename)."""
    import os

    p = Path(path)
    tmp = p.with_name(p.name + ".tmp.npz")
    np.savez(tmp, mean=np.asarray(mean, float), var=np.asarray(var, float),
             clip_obs=np.float64(clip_obs), epsilon=np.float64(epsilon))
    os.replace(tmp, p)
    return p


def save_vecnormalize_stats(path: str | Path, vec_normalize) -> Path:
    """:func:`save_obs_rms` from a live ``VecNormalize`` (no pickle involved)."""
    return save_obs_rms(path, vec_normalize.obs_rms.mean, vec_normalize.obs_rms.var,
                        vec_normalize.clip_obs, vec_normalize.epsilon)


def load_obs_rms(path: str | Path, obs_dim: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(mean, var, clip_obs, epsilon) from :func:`save_obs_rms`'s file, checked."""
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            mean, var = np.asarray(z["mean"], float), np.asarray(z["var"], float)
            clip, eps = float(z["clip_obs"]), float(z["epsilon"])
    except FileNotFoundError:
        raise PolicyFileError(f"normalisation statistics {p} are missing") from None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise PolicyFileError(f"normalisation statistics {p} are invalid: allowed is an .npz "
                              f"with mean, var, clip_obs, epsilon ({exc})") from None
    if mean.shape != (obs_dim,) or var.shape != (obs_dim,):
        raise PolicyFileError(f"normalisation statistics {p} are invalid: shapes {mean.shape}, "
                              f"{var.shape}; allowed is ({obs_dim},) for this env")
    if not (np.isfinite(mean).all() and np.isfinite(var).all() and (var >= 0).all()
            and clip > 0 and eps > 0):
        raise PolicyFileError(f"normalisation statistics {p} are invalid: allowed are finite "
                              "means, variances >= 0, clip_obs > 0, epsilon > 0")
    return mean, var, clip, eps


def policy_class_and_kwargs(algo: str, policy: str, policy_kwargs: dict[str, Any],
                            env_config) -> tuple[type, dict[str, Any]]:
    """The torch policy class for ``algo``/``policy`` and its full keyword arguments.

    ``BogieSharedPolicy`` gets the bogie count, preview channels and bogie offsets from the env
    configuration (so training and loading build the same network).
    """
    import stable_baselines3 as sb3

    algo_cls = getattr(sb3, algo)
    kwargs = dict(policy_kwargs)
    if policy == "BogieSharedPolicy":
        from .bogie_policy import BogieSharedPolicy, preview_channels_of

        if env_config.actuator_obs_channels:
            raise ValueError(f"policy={policy!r} is invalid for an env with actuator channels: "
                             "allowed is MlpPolicy")
        kwargs.update(n_bogies=env_config.pod.n_bogies,
                      preview_channels=preview_channels_of(env_config.preview,
                                                        env_config.preview_steps),
                      offsets=[float(x) for x in env_config.pod.offsets])
        return BogieSharedPolicy, kwargs
    return algo_cls.policy_aliases[policy], kwargs


def build_policy(card: dict[str, Any], env_config, observation_space, action_space,
                 state: dict[str, Any], where: Path):
    """An SB3 policy network from the card, with ``state`` loaded (strict)."""
    cls, kwargs = policy_class_and_kwargs(card["algo"], card.get("policy", "MlpPolicy"),
                                          card.get("policy_kwargs", {}), env_config)
    try:
        net = cls(observation_space, action_space, lambda _: 0.0, **kwargs)
    except TypeError as exc:
        raise PolicyFileError(f"policy card {card_path(where)}: policy_kwargs="
                              f"{card.get('policy_kwargs')!r} is invalid ({exc})") from None
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0]
        raise PolicyFileError(f"policy file {where} does not match its card or this env: "
                              f"{first}; allowed is a policy trained on the same env "
                              "configuration") from None
    net.set_training_mode(False)
    return net
