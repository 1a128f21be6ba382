"""Training configurations: YAML files validated into a plain dict with known keys.

Every problem (unreadable YAML, a key that is not known, a value of the wrong type or out of
range) raises ``ValueError`` naming the file, the key, the value and what is allowed.
"""

from __future__ import annotations

import math
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml

TOP_KEYS = {
    "algo",
    "policy",
    "seed",
    "n_envs",
    "total_timesteps",
    "env",
    "vecnormalize",
    "algo_kwargs",
    "eval",
    "checkpoint_freq",
    "train_seed_offset",
    "env_id",
    "residual",
}
#: SB3 algorithms ``hyperloop train`` runs (continuous actions).
ALGOS = ("PPO", "A2C", "SAC", "TD3", "DDPG")
#: Keys of the ``vecnormalize:`` section (``VecNormalize`` arguments).
VECNORMALIZE_KEYS = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
EVAL_KEYS = {"seeds", "freq"}


def config_dir() -> Path:
    """The shipped configurations (package data of ``agents.ppo``)."""
    return Path(str(files("agents.ppo").joinpath("configs")))


def resolve_config(name_or_path: str | Path) -> Path:
    """An existing file as given, else the shipped config of that name (``residual``,
    ``residual.yaml``, ``agents/ppo/configs/residual.yaml``): independent of the working
    directory, the same in a checkout and an installed wheel."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    stem = p.name.removesuffix(".yaml")
    shipped = config_dir() / f"{stem}.yaml"
    by_name = p.parent == Path(".") or p.parent.as_posix().endswith("agents/ppo/configs")
    if shipped.is_file() and by_name:
        return shipped
    names = sorted(q.stem for q in config_dir().glob("*.yaml"))
    raise ValueError(f"config={str(name_or_path)!r} is invalid: no such file; allowed is a YAML "
                     f"file or a shipped config name {names}")


def _type_error(src: str, key: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"{src}: {key}={value!r} is invalid: allowed is {allowed}")


def _int(src: str, key: str, value: Any, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise _type_error(src, key, value, f"an integer >= {lo}")
    return value


def load_config(path: str | Path, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Read and validate a training YAML (raises ``ValueError`` naming the file and key)."""
    src = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ValueError(f"config={src!r} is invalid: {exc.strerror or exc}") from None
    try:
        cfg = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise ValueError(f"config={src!r} is invalid: malformed YAML{where} ({problem})") from None
    cfg = {} if cfg is None else cfg
    if not isinstance(cfg, dict):
        raise ValueError(f"config={src!r} is invalid: allowed is a mapping of keys "
                         f"{sorted(TOP_KEYS)}, got a {type(cfg).__name__}")
    unknown = sorted(str(k) for k in set(cfg) - TOP_KEYS)
    if unknown:
        raise ValueError(f"{src}: config keys {unknown} are invalid: allowed are "
                         f"{sorted(TOP_KEYS)}")
    for k, v in (overrides or {}).items():
        if v is not None:
            cfg[k] = v
    cfg.setdefault("algo", "PPO")
    cfg.setdefault("policy", "MlpPolicy")
    cfg.setdefault("seed", 0)
    cfg.setdefault("n_envs", 16)
    cfg.setdefault("env", {})
    cfg.setdefault("env_id", "Hyperloop-v0")
    cfg.setdefault("vecnormalize", {"norm_obs": True, "norm_reward": True})
    cfg.setdefault("algo_kwargs", {})
    cfg.setdefault("eval", {"seeds": [2000, 2001, 2002, 2003], "freq": 100_000})
    cfg.setdefault("checkpoint_freq", 200_000)
    cfg.setdefault("train_seed_offset", 0)
    if cfg["algo"] not in ALGOS:
        raise _type_error(src, "algo", cfg["algo"], f"one of {list(ALGOS)}")
    from .safe_load import POLICIES

    if cfg["policy"] not in POLICIES:
        raise _type_error(src, "policy", cfg["policy"], f"one of {list(POLICIES)}")
    if cfg["policy"] == "BogieSharedPolicy" and cfg["algo"] not in ("PPO", "A2C"):
        raise _type_error(src, "policy", cfg["policy"], "MlpPolicy for off-policy algorithms "
                          "(BogieSharedPolicy is an actor-critic for PPO/A2C)")
    _int(src, "seed", cfg["seed"], 0)
    _int(src, "n_envs", cfg["n_envs"], 1)
    if "total_timesteps" not in cfg:
        raise _type_error(src, "total_timesteps", None, "an integer >= 1")
    _int(src, "total_timesteps", cfg["total_timesteps"], 1)
    _int(src, "checkpoint_freq", cfg["checkpoint_freq"], 1)
    _int(src, "train_seed_offset", cfg["train_seed_offset"], 0)
    for key in ("env", "vecnormalize", "algo_kwargs", "eval"):
        if not isinstance(cfg[key], dict):
            raise _type_error(src, key, cfg[key], "a mapping (key: value lines indented under "
                              f"{key}:)")
    _check_env(src, cfg["env"], cfg["env_id"])
    if "residual" in cfg:
        from .residual import check_residual

        if cfg["env_id"] != "Hyperloop-v0":
            raise _type_error(src, "residual", cfg["residual"], "absent for "
                              f"{cfg['env_id']} (its residual mode is env.action_mode: residual)")
        try:
            cfg["residual"] = check_residual(cfg["residual"], cfg["env"])
        except ValueError as exc:
            raise ValueError(f"{src}: {exc}") from None
    bad = sorted(set(cfg["vecnormalize"]) - VECNORMALIZE_KEYS)
    if bad:
        raise _type_error(src, "vecnormalize", bad, f"keys among {sorted(VECNORMALIZE_KEYS)}")
    for k, v in cfg["vecnormalize"].items():
        ok = isinstance(v, bool) if k.startswith("norm_") else (
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0)
        if not ok:
            raise _type_error(src, f"vecnormalize.{k}", v,
                              "true/false" if k.startswith("norm_") else "a number > 0")
    bad = sorted(set(cfg["eval"]) - EVAL_KEYS)
    if bad:
        raise _type_error(src, "eval", bad, f"keys among {sorted(EVAL_KEYS)}")
    cfg["eval"].setdefault("seeds", [2000, 2001, 2002, 2003])
    cfg["eval"].setdefault("freq", 100_000)
    seeds = cfg["eval"]["seeds"]
    if not (isinstance(seeds, list) and seeds and all(
            isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)):
        raise _type_error(src, "eval.seeds", seeds, "a non-empty list of integers >= 0")
    _int(src, "eval.freq", cfg["eval"]["freq"], 1)
    if any(1000 <= s < 1010 for s in seeds):
        raise ValueError(f"eval.seeds={seeds} is invalid: 1000-1009 are the benchmark's held-out "
                         "seeds and may not be used during training")
    pk = cfg["algo_kwargs"].get("policy_kwargs", {})
    if not isinstance(pk, dict):
        raise _type_error(src, "algo_kwargs.policy_kwargs", pk, "a mapping")
    _check_algo_kwargs(src, cfg["algo"], cfg["algo_kwargs"])
    return cfg


def env_config(env_id: str, env: dict[str, Any]) -> Any:
    """The configuration (:class:`~hyperloop_env.envs.core.EnvConfig` or the EMS env's) that
    env ``env_id`` builds from the ``env:`` section; ``ValueError`` for an unknown id."""
    from hyperloop_env.envs import ENV_CLASSES

    if env_id not in ENV_CLASSES:
        raise ValueError(f"env_id={env_id!r} is invalid: allowed are {sorted(ENV_CLASSES)}")
    return ENV_CLASSES[env_id][0].config_class.from_kwargs(**{str(k): v for k, v in env.items()})


def _check_env(src: str, env: dict[str, Any], env_id: str) -> None:
    """The ``env:`` section must build a configuration of ``env_id`` (names and values)."""
    try:
        env_config(env_id, env)
    except TypeError as exc:
        raise ValueError(f"{src}: env: {exc}") from None
    except ValueError as exc:
        raise ValueError(f"{src}: env: {exc}") from None


def _check_algo_kwargs(src: str, algo: str, kwargs: dict[str, Any]) -> None:
    """Keys of ``algo_kwargs:`` must be arguments of the SB3 class (checked by signature)."""
    import inspect

    import stable_baselines3 as sb3

    params = inspect.signature(getattr(sb3, algo).__init__).parameters
    fixed = {"self", "policy", "env", "seed", "device", "tensorboard_log", "verbose"}
    allowed = sorted(k for k in set(params) - fixed if not k.startswith("_"))
    bad = sorted(str(k) for k in kwargs if k not in allowed)
    if bad:
        raise _type_error(src, "algo_kwargs", bad, f"arguments of {algo}: {allowed}")
    for k, v in kwargs.items():
        if k == "learning_rate":
            ok = (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0) or (
                isinstance(v, dict) and set(v) == {"linear"}
                and isinstance(v["linear"], (int, float)) and v["linear"] > 0)
            if not ok:
                raise _type_error(src, "algo_kwargs.learning_rate", v,
                                  "a number > 0 or {linear: initial_value}")
        elif k in ("n_steps", "batch_size", "n_epochs", "buffer_size", "learning_starts"):
            _int(src, f"algo_kwargs.{k}", v, 0 if k == "learning_starts" else 1)
        elif k in ("gamma", "gae_lambda", "tau"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1:
                raise _type_error(src, f"algo_kwargs.{k}", v, "a number in [0, 1]")
