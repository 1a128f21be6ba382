"""Algorithm-independent training loop: vector envs, normalisation, callbacks, resume.

A run folder holds everything needed to reproduce and continue a run:

* ``config.yaml`` - the configuration actually used; ``seeds.json`` - training base seed
  and evaluation seeds;
* ``checkpoints/`` - per checkpoint ``model_<steps>_steps.zip``, its normalisation statistics
  (``model_vecnormalize_<steps>_steps.pkl`` and, pickle-free, ``model_obs_rms_<steps>_steps.npz``),
  the evaluation history so far (``evaluations_<steps>_steps.npz``) and, written last, the
  manifest ``model_<steps>_steps.json``; every file is written to a temporary name and renamed,
  so a kill leaves at worst an incomplete newest checkpoint, which ``--resume`` skips (and says
  so) in favour of the newest complete one;
* ``eval/evaluations.npz`` - EvalCallback results on the fixed evaluation seeds;
* ``wall_time.jsonl`` - wall time per training segment, with a heartbeat at every checkpoint
  so a killed segment is accounted for up to its last checkpoint;
* ``tb/`` - TensorBoard logs; ``final_model.zip`` + ``final_model_vecnormalize.pkl``.

Training guideways come from generators seeded ``seed + train_seed_offset + i`` per sub-env;
evaluation uses the fixed ``eval.seeds`` (every evaluation sees the same guideways). Neither
may touch the benchmark's held-out seeds 1000-1009 (checked in :mod:`.config`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .config import env_config


def _atomic(path: Path, write) -> Path:
    """Run ``write(tmp_path)`` then rename onto ``path`` (atomic on POSIX)."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    write(tmp)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def checkpoint_files(run_dir: Path, steps: int) -> dict[str, Path]:
    """The files of the checkpoint at ``steps``; the manifest is written last."""
    d = Path(run_dir) / "checkpoints"
    return {"model": d / f"model_{steps}_steps.zip",
            "vecnormalize": d / f"model_vecnormalize_{steps}_steps.pkl",
            "obs_rms": d / f"model_obs_rms_{steps}_steps.npz",
            "evaluations": d / f"evaluations_{steps}_steps.npz",
            "manifest": d / f"model_{steps}_steps.json"}


def _problem(files: dict[str, Path], legacy: bool) -> str | None:
    """Why a checkpoint cannot be resumed from, or ``None`` if it is complete."""
    need = ("model", "vecnormalize") if legacy else ("model", "vecnormalize", "evaluations")
    for key in need:
        if not files[key].exists():
            return f"{files[key].name} is missing"
    if not legacy:
        try:
            sizes = json.loads(files["manifest"].read_text())["sizes"]
        except (OSError, ValueError, KeyError, TypeError):
            return f"{files['manifest'].name} is unreadable"
        for key, size in sizes.items():
            if key in files and files[key].exists() and files[key].stat().st_size != size:
                return f"{files[key].name} has {files[key].stat().st_size} bytes, not {size}"
    try:  # SB3 zips nest torch zips: check the outer entries, not just any central directory
        with zipfile.ZipFile(files["model"]) as zf:
            names = set(zf.namelist())
            bad = zf.testzip()
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        return f"{files['model'].name} is not a complete zip ({exc})"
    if not {"data", "policy.pth"} <= names:
        return f"{files['model'].name} is not a complete SB3 save (no data/policy.pth entry)"
    return f"{files['model'].name} has a corrupt entry {bad}" if bad else None


def latest_checkpoint(run_dir: Path, log=None) -> tuple[Path, Path, int] | None:
    """(model, vecnormalize, steps) of the newest *complete* checkpoint in ``run_dir``.

    A checkpoint is complete when its manifest ``model_<steps>_steps.json`` (written last)
    exists and every file it lists is there and readable; checkpoints of older runs without
    a manifest count when the model zip is whole and its statistics are present. Newer
    incomplete checkpoints (a kill during a save) are skipped and reported through ``log``.
    ``None`` when the folder has no checkpoint at all.

    Raises
    ------
    ValueError
        When checkpoints exist but none is complete (never a silent fresh start).
    """
    log = log or (lambda s: print(s, file=sys.stderr))
    found: dict[int, bool] = {}
    for p in (Path(run_dir) / "checkpoints").glob("model_*_steps.*"):
        m = re.fullmatch(r"model_(\d+)_steps\.(zip|json)", p.name)
        if m:
            found[int(m.group(1))] = found.get(int(m.group(1)), False) or m.group(2) == "json"
    skipped = []
    for steps in sorted(found, reverse=True):
        files = checkpoint_files(run_dir, steps)
        why = _problem(files, legacy=not found[steps])
        if why is None:
            if skipped:
                log(f"hyperloop train: checkpoint(s) {', '.join(skipped)} incomplete: falling "
                    f"back to the newest complete one, {files['model'].name}")
            return files["model"], files["vecnormalize"], steps
        skipped.append(f"{steps} steps ({why})")
    if skipped:
        raise ValueError(f"run_dir={str(run_dir)!r} is invalid for --resume: no complete "
                         f"checkpoint ({'; '.join(skipped)}); allowed is a run folder with a "
                         "complete checkpoint, or start afresh without --resume")
    return None


def make_checkpoint_callback(run: Path, save_freq: int, evalcb, segment: dict):
    """SB3 callback: :func:`save_checkpoint` every ``save_freq`` calls (``n_envs`` steps each)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Checkpoint(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % save_freq == 0:
                save_checkpoint(run, self.model, evalcb, segment)
            return True

    return _Checkpoint()


def save_checkpoint(run: Path, model, evalcb, segment: dict) -> dict[str, Path]:
    """Save model, normalisation statistics and evaluation history; returns the files.

    Each file goes to a temporary name and is renamed into place; the manifest (the mark of
    a complete checkpoint) comes last. Appends a heartbeat to ``wall_time.jsonl`` so a killed
    segment's wall time is accounted for.
    """
    from .safe_load import save_vecnormalize_stats

    steps = int(model.num_timesteps)
    files = checkpoint_files(run, steps)
    files["model"].parent.mkdir(parents=True, exist_ok=True)
    _atomic(files["model"], lambda t: model.save(str(t)))
    venv = model.get_vec_normalize_env()
    if venv is None:
        raise ValueError("training without VecNormalize is not supported: allowed is a "
                         "vecnormalize: section (norm_obs/norm_reward may be false)")
    _atomic(files["vecnormalize"], lambda t: venv.save(str(t)))
    save_vecnormalize_stats(files["obs_rms"], venv)
    _atomic(files["evaluations"], lambda t: np.savez(
        t, timesteps=np.asarray(evalcb.evaluations_timesteps, dtype=np.int64),
        results=np.asarray(evalcb.evaluations_results, dtype=float).reshape(
            len(evalcb.evaluations_timesteps), -1),
        ep_lengths=np.asarray(evalcb.evaluations_length, dtype=np.int64).reshape(
            len(evalcb.evaluations_timesteps), -1)))
    parts = {k: v for k, v in files.items() if k != "manifest"}
    _atomic(files["manifest"], lambda t: t.write_text(json.dumps(
        {"steps": steps, "files": {k: v.name for k, v in parts.items()},
         "sizes": {k: v.stat().st_size for k, v in parts.items()}})))
    record_wall_time(run, segment, steps, complete=False)
    return files


def record_wall_time(run: Path, segment: dict, to_steps: int, complete: bool) -> None:
    """Append the segment's progress to ``wall_time.jsonl`` (last line per segment wins)."""
    line = {"segment": segment["id"], "from_steps": segment["from_steps"],
            "to_steps": int(to_steps), "wall_s": time.time() - segment["started"],
            "started": segment["started"], "complete": bool(complete)}
    with (run / "wall_time.jsonl").open("a") as fh:
        fh.write(json.dumps(line) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def read_wall_time(run: Path) -> list[dict[str, Any]]:
    """One record per training segment (the last heartbeat of a killed one, marked
    ``complete: false``); torn lines from a kill are skipped."""
    path = Path(run) / "wall_time.jsonl"
    if not path.exists():
        return []
    segments: dict[Any, dict] = {}
    for i, text in enumerate(path.read_text().splitlines()):
        try:
            rec = json.loads(text)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict):
            segments[rec.get("segment", f"line{i}")] = rec
    return list(segments.values())


def make_progress_callback(total: int, enabled: bool):
    """SB3 callback: a tqdm bar on stderr, off when stderr is not a terminal (SB3's own
    ``progress_bar=True`` draws with rich on stdout)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class _Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, unit="step", desc="train", file=sys.stderr,
                            disable=None if enabled else True, dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return _Progress()


def residual_env(cfg: dict[str, Any], venv: Any) -> Any:
    """``venv`` behind a :class:`~.residual.ResidualVecEnv` when the config has a
    ``residual:`` base controller, else ``venv`` itself."""
    if "residual" not in cfg:
        return venv
    from .residual import ResidualVecEnv

    spec = cfg["residual"]
    return ResidualVecEnv(venv, spec["base"], spec["scale"], spec.get("hold", 1))


def make_envs(cfg: dict[str, Any]) -> tuple[Any, Any]:
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from .vec_env import HyperloopSB3VecEnv

    vn_kwargs = dict(cfg["vecnormalize"])
    env_id = cfg.get("env_id", "Hyperloop-v0")
    train = residual_env(cfg, HyperloopSB3VecEnv(
        int(cfg["n_envs"]), cfg["env"], seed=int(cfg["seed"]) + int(cfg["train_seed_offset"]),
        env_id=env_id))
    train = VecNormalize(VecMonitor(train), **vn_kwargs)
    seeds = list(cfg["eval"]["seeds"])
    ev = residual_env(cfg, HyperloopSB3VecEnv(len(seeds), cfg["env"], fixed_seeds=seeds,
                                              env_id=env_id))
    ev = VecNormalize(VecMonitor(ev), training=False, norm_obs=vn_kwargs.get("norm_obs", True),
                      norm_reward=False, clip_obs=vn_kwargs.get("clip_obs", 10.0))
    return train, ev


def train(cfg: dict[str, Any], run_dir: str | Path, resume: bool = False,
          progress: bool = True) -> Path:
    """Train (or resume) and return the path of the final model."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import CallbackList, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from .safe_load import policy_class_and_kwargs, save_vecnormalize_stats

    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    set_random_seed(int(cfg["seed"]))
    ck = latest_checkpoint(run) if resume else None  # before building envs: fail fast
    train_env, eval_env = make_envs(cfg)
    algo_cls = getattr(sb3, cfg["algo"])
    if ck is not None:
        model_path, vn_path, done_steps = ck
        train_env = VecNormalize.load(str(vn_path), train_env.venv)
        model = algo_cls.load(str(model_path), env=train_env, device="cpu",
                              tensorboard_log=str(run / "tb"))
        print(f"resuming from {model_path.name} ({done_steps} steps)", file=sys.stderr)
    else:
        if resume:
            print("hyperloop train: no checkpoint found: starting a new run", file=sys.stderr)
        (run / "seeds.json").write_text(json.dumps({
            "seed": cfg["seed"], "train_seed_base": cfg["seed"] + cfg["train_seed_offset"],
            "eval_seeds": cfg["eval"]["seeds"]}, indent=2))
        kwargs = dict(cfg["algo_kwargs"])
        lr = kwargs.get("learning_rate")
        if isinstance(lr, dict):  # {"linear": 3e-4}: decays linearly to 0 over the run
            if set(lr) != {"linear"}:
                raise ValueError(f"learning_rate={lr!r} is invalid: allowed is a number or "
                                 "{'linear': initial_value}")
            from stable_baselines3.common.utils import LinearSchedule

            kwargs["learning_rate"] = LinearSchedule(float(lr["linear"]), 0.0, 1.0)
        policy, kwargs["policy_kwargs"] = policy_class_and_kwargs(
            cfg["algo"], cfg.get("policy", "MlpPolicy"), kwargs.get("policy_kwargs", {}),
            env_config(cfg.get("env_id", "Hyperloop-v0"), cfg["env"]))
        model = algo_cls(policy, train_env, seed=int(cfg["seed"]), device="cpu",
                         tensorboard_log=str(run / "tb"), verbose=0, **kwargs)
    (run / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))  # incl. a new total
    n_envs = int(cfg["n_envs"])
    ev_seeds = list(cfg["eval"]["seeds"])
    evalcb = EvalCallback(eval_env, n_eval_episodes=len(ev_seeds),
                          eval_freq=max(1, int(cfg["eval"]["freq"]) // n_envs),
                          log_path=str(run / "eval"), best_model_save_path=str(run / "best"),
                          deterministic=True, verbose=0)
    if ck is not None:  # the earlier segments' evaluations, as saved with the checkpoint
        hist = checkpoint_files(run, ck[2])["evaluations"]
        if hist.exists():
            with np.load(hist) as d:
                evalcb.evaluations_timesteps = d["timesteps"].tolist()
                evalcb.evaluations_results = d["results"].tolist()
                evalcb.evaluations_length = d["ep_lengths"].tolist()
    total = int(cfg["total_timesteps"])
    start_steps = int(model.num_timesteps)
    segment = {"id": f"{start_steps}@{time.time():.3f}", "from_steps": start_steps,
               "started": time.time()}
    remaining = total - start_steps
    if remaining > 0:
        ckpt = make_checkpoint_callback(run, max(1, int(cfg["checkpoint_freq"]) // n_envs),
                                        evalcb, segment)
        # the evaluation first, so a checkpoint at the same step includes it
        model.learn(total_timesteps=remaining,
                    callback=CallbackList([evalcb, ckpt,
                                           make_progress_callback(remaining, progress)]),
                    reset_num_timesteps=ck is None, tb_log_name="run")
        record_wall_time(run, segment, model.num_timesteps, complete=True)
    final = run / "final_model.zip"
    _atomic(final, lambda t: model.save(str(t)))
    vn = model.get_vec_normalize_env()
    _atomic(run / "final_model_vecnormalize.pkl", lambda t: vn.save(str(t)))
    save_vecnormalize_stats(run / "final_model_obs_rms.npz", vn)
    return final


def _evaluation_costs(run: Path) -> dict[int, float]:
    """Mean evaluation cost by step: SB3's history, else the newest checkpoint's copy."""
    sources = [run / "eval" / "evaluations.npz"]
    ck = latest_checkpoint(run, log=lambda _s: None) if (run / "checkpoints").is_dir() else None
    if ck is not None:
        sources.append(checkpoint_files(run, ck[2])["evaluations"])
    for src in sources:
        try:
            with np.load(src) as d:
                return {int(t): float(-np.mean(r))
                        for t, r in zip(d["timesteps"], d["results"], strict=True)}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            continue
    raise ValueError(f"run_dir={str(run)!r} is invalid: no readable evaluation history "
                     f"({', '.join(str(s) for s in sources)})")


def best_checkpoint(run_dir: str | Path) -> tuple[Path, Path, int, float]:
    """The checkpoint (with its normalisation statistics) of lowest evaluation cost.

    Only steps with both a checkpoint pair and an evaluation on the fixed evaluation seeds
    count; the benchmark's held-out seeds play no part in the choice. The history is SB3's
    ``eval/evaluations.npz``; SB3 writes it in place, so if a kill left it unreadable, the
    copy saved atomically with the newest complete checkpoint is used instead.
    """
    run = Path(run_dir)
    cost = _evaluation_costs(run)
    best = None
    for p in (run / "checkpoints").glob("model_*_steps.zip"):
        m = re.match(r"model_(\d+)_steps\.zip", p.name)
        vn = p.with_name(f"model_vecnormalize_{m.group(1)}_steps.pkl") if m else None
        k = int(m.group(1)) if m else -1
        if vn is not None and vn.exists() and k in cost and (best is None or cost[k] < best[3]):
            best = (p, vn, k, cost[k])
    if best is None:
        raise ValueError(f"run_dir={str(run)!r} is invalid: no checkpoint with an evaluation")
    return best


def ship(run_dir: str | Path, dest_zip: str | Path, command: str,
         checkpoint: str = "final") -> Path:
    """Copy a run's model to ``dest_zip`` with its card and pickle-free statistics.

    Writes ``NAME.zip`` (the SB3 save; loaders read only its ``policy.pth``), ``NAME.json``
    (algorithm, policy class and ``policy_kwargs``, env keywords, provenance) and
    ``NAME_obs_rms.npz`` (plain arrays), the format :mod:`agents.policy` loads without
    unpickling. ``checkpoint="final"`` ships the model at the end of training; ``"best"`` the
    checkpoint with the lowest cost on the run's evaluation seeds (:func:`best_checkpoint`).
    """
    from .safe_load import obs_rms_path, save_obs_rms

    run = Path(run_dir)
    dest = Path(dest_zip)
    dest.parent.mkdir(parents=True, exist_ok=True)
    if checkpoint == "final":
        src, src_vn, steps, ev_cost = (run / "final_model.zip",
                                       run / "final_model_vecnormalize.pkl", None, None)
    elif checkpoint == "best":
        src, src_vn, steps, ev_cost = best_checkpoint(run)
    else:
        raise ValueError(f"checkpoint={checkpoint!r} is invalid: allowed are 'final', 'best'")
    shutil.copyfile(src, dest)
    stats = src_vn.with_name(src_vn.name.replace("_vecnormalize", "_obs_rms")).with_suffix(".npz")
    if stats.exists():
        shutil.copyfile(stats, obs_rms_path(dest))
    else:  # a run from before the pickle-free statistics: convert this run's own file
        import pickle

        with open(src_vn, "rb") as fh:
            vn = pickle.load(fh)
        save_obs_rms(obs_rms_path(dest), vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs,
                     vn.epsilon)
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    from .curves import eval_history

    hist_steps, hist_cost = eval_history(run)
    wall = read_wall_time(run)
    card = {"algo": cfg["algo"], "policy": cfg.get("policy", "MlpPolicy"),
            "policy_kwargs": dict(cfg["algo_kwargs"].get("policy_kwargs", {})),
            "obs_normalized": bool(cfg["vecnormalize"].get("norm_obs", True)),
            "env_kwargs": cfg["env"], "residual": cfg.get("residual"), "command": command,
            "total_timesteps": cfg["total_timesteps"], "seed": cfg["seed"],
            "shipped_checkpoint": checkpoint, "shipped_steps": steps,
            "shipped_eval_cost": ev_cost, "eval_seeds": cfg["eval"]["seeds"],
            "training_wall_s": wall,
            "eval_curve": {"timesteps": hist_steps.tolist(), "mean_cost": hist_cost.tolist()}}
    dest.with_suffix(".json").write_text(json.dumps(card, indent=2))
    return dest
