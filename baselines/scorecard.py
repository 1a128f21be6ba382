"""The ``hyperloop benchmark`` scorecard: every controller on the same guideways.

Each controller drives ``Hyperloop-v0`` over the smooth guideway and over a fixed list of
irregular guideways (one per seed; the env draws the profile from its seeded ``np_random``),
all in one native vector env. Per episode it records the metrics of :func:`episode_metrics`;
per controller it reports the smooth-guideway values and the mean with a 95 % confidence
half-width (Student t) over the irregular seeds.

Results are written as they come (``episodes.jsonl``, one line per episode) and a rerun with
the same output folder skips what is already there, so an interrupted benchmark resumes.

Terminated episodes
-------------------
The episode cost is a sum over the steps, so an episode that ends early (magnet contact,
loss of lift, non-finite state) sums fewer steps and looks cheaper than one that carried the
pod to the end of the tube. The scorecard therefore never averages, ranks or ratios summed
costs over episodes that did not all finish: in a row with a terminated episode the summed
metrics (:data:`SUMMED_METRICS`: ``cost``, ``cost_gap``, ``cost_acc``, ``cost_effort``), their
CIs and ``cost_over_bound`` are NaN (``null`` in JSON, ``nan`` in the table), the
``terminations`` column counts the lost pods, and every row also gets ``cost_per_step``,
the mean over its episodes of ``cost / steps``, the one cost figure that compares an
episode cut short with a complete one (the steps it had). A row without terminations is
unchanged. :func:`complete_mean` is the rule, used by the EMS studies as well.

Non-causal references
---------------------
With ``bound=True`` the scorecard adds the row ``bound``: per episode, the optimum of the same
cost for a pod that knows the whole guideway in advance and has no force limits
(:func:`baselines.bound.cached_bound`), and for every row the column ``cost_over_bound``:
the mean over seeds of the per-seed ratio ``cost / bound`` with its 95 % CI half-width (on
the smooth guideway the one ratio). The registry's ``bound-replay`` (the optimal law run
in the env with the force limits on) is scored like any controller. Both are references,
not controllers: ``non_causal_reference`` is true in their summary, CSV rows carry
``reference = non-causal``, the table and figure mark them.
"""

from __future__ import annotations

import json
import math
import os
import sys
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from hyperloop_env import metrics
from hyperloop_env.envs import ENV_CLASSES
from hyperloop_env.io import atomic_path, save_figure, strict_json, write_json

from .registry import controller_env_kwargs, make_controller

#: Held-out evaluation seeds: never used for training (agents use seeds below 1000).
DEFAULT_SEEDS = tuple(range(1000, 1010))

#: Row of the non-causal optimum (:mod:`baselines.bound`); not a registry controller.
BOUND = "bound"

#: Rows that are non-causal references, not controllers (marked in every output).
NON_CAUSAL = (BOUND, "bound-replay")

#: Metrics of one episode (units in the names); the scorecard reports each.
METRICS = (
    "cost", "cost_gap", "cost_acc", "cost_effort", "steps", "terminated",
    "airgap_rms_mm", "airgap_max_mm", "body_acc_rms", "body_acc_max", "body_acc_wk_rms",
    "sperling_wz", "force_rms_over_static_n", "force_peak_over_static", "force_limit_fraction",
)
#: Extra metrics of envs with an electromagnet stage (``HyperloopEMS-v0``): mean levitation
#: loss R i^2 [W per tonne of pod] and share of coil substeps at the voltage limit [-].
EMS_METRICS = ("coil_power_w_per_t", "voltage_limit_share")


#: Metrics summed over an episode's steps: not comparable between episodes of different
#: length, so never averaged over a set with a terminated episode (module docstring).
SUMMED_METRICS = ("cost", "cost_gap", "cost_acc", "cost_effort")


def complete_mean(episodes: list[Episode], key: str) -> float:
    """Mean of ``values[key]`` over ``episodes``; NaN for a summed metric
    (:data:`SUMMED_METRICS`) when any episode terminated (module docstring)."""
    if key in SUMMED_METRICS and any(e.values["terminated"] for e in episodes):
        return math.nan
    return float(np.mean([e.values[key] for e in episodes]))


def cost_per_step(episodes: list[Episode]) -> np.ndarray:
    """``cost / steps`` of each episode, comparable between complete and terminated ones."""
    return np.array([float(e.values["cost"]) / max(int(e.values["steps"]), 1) for e in episodes])


def metric_names(values: dict) -> tuple[str, ...]:
    """The metrics an episode's ``values`` hold: :data:`METRICS` (+ :data:`EMS_METRICS`)."""
    return METRICS + tuple(m for m in EMS_METRICS if m in values)


@dataclass
class Episode:
    """One controller on one guideway."""

    controller: str
    guideway: str
    seed: int | None
    values: dict[str, Any]

    def key(self) -> tuple:
        return (self.controller, self.guideway, self.seed)


def episode_metrics(gap: np.ndarray, forces: np.ndarray, body_acc: np.ndarray,
                    costs: np.ndarray, dt: float, f_static: np.ndarray, force_max: float,
                    terminated: bool, reason: str | None) -> dict[str, Any]:
    """Scorecard metrics of one episode.

    Parameters
    ----------
    gap : (T, n)
        Airgap deviations [m] after each step.
    forces : (T, n)
        Applied magnet forces [N].
    body_acc : (T,)
        Body heave acceleration [m/s^2].
    costs : (T, 3)
        Per-step cost terms (gap, acceleration, effort), minus the reward terms.
    dt : float
        Env step [s].
    f_static : (n,)
        Static forces [N]; ``force_max`` the upper limit [N].
    """
    a_w = metrics.weighted_rms(body_acc, dt) if body_acc.size > 8 else float("nan")
    over = forces - f_static[None, :]
    return {
        "cost": float(costs.sum()),
        "cost_gap": float(costs[:, 0].sum()),
        "cost_acc": float(costs[:, 1].sum()),
        "cost_effort": float(costs[:, 2].sum()),
        "steps": int(gap.shape[0]),
        "terminated": bool(terminated),
        "termination_reason": reason,
        "airgap_rms_mm": float(metrics.rms(gap)) * 1e3,
        "airgap_max_mm": float(metrics.peak(gap)) * 1e3,
        "body_acc_rms": float(metrics.rms(body_acc)),
        "body_acc_max": float(metrics.peak(body_acc)),
        "body_acc_wk_rms": float(a_w),
        "comfort_class": metrics.comfort_class(a_w) if math.isfinite(a_w) else "n/a",
        "sperling_wz": float(metrics.sperling_wz(body_acc, dt))
        if body_acc.size > 64
        else float("nan"),
        "force_rms_over_static_n": float(metrics.rms(over)),
        "force_peak_over_static": float(np.max(forces / f_static[None, :])),
        "force_limit_fraction": float(metrics.fraction_at_limit(forces, 0.0, force_max)),
    }


def run_controller(name: str, env_kwargs: dict, guideway: str, seeds: list[int],
                   progress: bool = True, profile=None, trust_pickle: bool = False,
                   env_id: str = "Hyperloop-v0") -> list[Episode]:
    """Run controller ``name`` for one episode per seed on ``guideway`` (batched) in ``env_id``.

    With ``profile`` (a :class:`~hyperloop_env.guideway.GuidewayProfile`) every episode runs
    on that surface (``reset(options={"profile": ...})``) and ``guideway`` is its label.
    ``trust_pickle`` lets policy files load through pickle (see :mod:`agents.policy`).
    """
    check_env_id(env_id)
    kwargs = {**env_kwargs, **controller_env_kwargs(name)}
    if kwargs.get("frame_skip", 1) != 1:
        raise ValueError(f"controller {name!r} needs frame_skip={kwargs['frame_skip']}: the "
                         "scorecard compares controllers at the 1 ms physics step only")
    check_batch_size(kwargs, len(seeds), env_id)
    venv = ENV_CLASSES[env_id][1](num_envs=len(seeds),
                                  guideway="smooth" if profile is not None else guideway,
                                  **kwargs)
    ctl = make_controller(name, venv, trust_pickle=trust_pickle)
    ctl.reset(len(seeds))
    obs, _ = venv.reset(seed=list(seeds),
                        options=None if profile is None else {"profile": profile})
    B, n = len(seeds), venv.core.n
    T = venv.core.episode_steps
    gap = np.zeros((T, B, n))
    forces = np.zeros((T, B, n))
    acc = np.zeros((T, B))
    costs = np.zeros((T, B, 3))
    ems = {m: np.zeros((T, B)) for m in EMS_METRICS} if env_id != "Hyperloop-v0" else {}
    length = np.full(B, T)
    done = np.zeros(B, dtype=bool)
    term_flag = np.zeros(B, dtype=bool)
    reasons: list[str | None] = [None] * B
    with tqdm(total=T, desc=f"{name} ({guideway})", unit="step", disable=None if progress else True,
              leave=False) as bar:
        for k in range(T):
            act, _ = ctl.predict(obs, deterministic=True)
            obs, _, term, trunc, info = venv.step(act)
            live = ~done
            gap[k, live] = info["gap_error_m"][live]
            forces[k, live] = info["forces_n"][live]
            acc[k, live] = info["body_acc_mps2"][live]
            costs[k, live] = -np.stack([info["reward_gap"], info["reward_acc"],
                                        info["reward_effort"]], axis=1)[live]
            for m, arr in ems.items():
                arr[k, live] = info[m][live]
            ended = live & (term | trunc)
            for b in np.flatnonzero(ended):
                length[b] = k + 1
                term_flag[b] = bool(term[b])
                reasons[b] = info["termination_reason"][b] if term[b] else None
            done |= ended
            bar.update(1)
            if done.all():
                break
    cfg = venv.config
    dt = cfg.dt * cfg.frame_skip
    out = []
    for b, seed in enumerate(seeds):
        L = int(length[b])
        vals = episode_metrics(gap[:L, b], forces[:L, b], acc[:L, b], costs[:L, b], dt,
                               cfg.static_forces, venv.core.sim.magnet.force_max,
                               bool(term_flag[b]), reasons[b])
        vals.update({m: float(arr[:L, b].mean()) for m, arr in ems.items()})
        out.append(Episode(name, guideway, None if guideway == "smooth" else int(seed), vals))
    return out


def check_env_id(env_id: str) -> None:
    """Raise ``ValueError`` unless ``env_id`` names a registered env."""
    if env_id not in ENV_CLASSES:
        raise ValueError(f"env_id={env_id!r} is invalid: allowed are {sorted(ENV_CLASSES)}")


def check_batch_size(env_kwargs: dict, n_seeds: int, env_id: str = "Hyperloop-v0") -> None:
    """Refuse a batch whose episode buffers (gap, force: steps x seeds x bogies; acceleration,
    three costs and, on an EMS env, the :data:`EMS_METRICS`: steps x seeds; float64) exceed
    the memory limit (:mod:`hyperloop_env.limits`)."""
    from hyperloop_env.envs.core import episode_steps_estimate
    from hyperloop_env.limits import check_size

    cfg = ENV_CLASSES[env_id][0].config_class.from_kwargs(**env_kwargs)
    steps = episode_steps_estimate(cfg) / cfg.frame_skip
    extra = len(EMS_METRICS) if env_id != "Hyperloop-v0" else 0
    per_seed = 8.0 * steps * (2 * cfg.pod.n_bogies + 4 + extra)
    check_size("speed", cfg.speed, per_seed, steps)
    check_size("seeds", f"<{n_seeds} seeds>", per_seed * n_seeds, steps * n_seeds)


def aggregate(episodes: list[Episode], controllers: list[str]) -> dict[str, dict[str, Any]]:
    """Per controller: ``smooth_<metric>`` and irregular ``<metric>`` means, ``<metric>_ci95``,
    ``non_causal_reference``; with ``bound`` episodes also ``[smooth_]cost_over_bound[_ci95]``
    (:func:`cost_over_bound`)."""
    out: dict[str, dict[str, Any]] = {}
    ratios = cost_over_bound(episodes)
    for name in controllers:
        res: dict[str, Any] = {"non_causal_reference": name in NON_CAUSAL}
        smooth = [e for e in episodes if e.controller == name and e.guideway == "smooth"]
        irr = [e for e in episodes if e.controller == name and e.guideway != "smooth"]
        if smooth:
            for m in metric_names(smooth[0].values):
                res[f"smooth_{m}"] = _num(smooth[0].values[m])  # None: not defined (NaN)
                if m in SUMMED_METRICS and smooth[0].values["terminated"]:
                    res[f"smooth_{m}"] = math.nan  # cut short: not comparable
            res["smooth_cost_per_step"] = float(cost_per_step(smooth)[0])
            res["smooth_comfort_class"] = smooth[0].values["comfort_class"]
        if irr:
            for m in metric_names(irr[0].values):
                vals = np.array([math.nan if e.values[m] is None else float(e.values[m])
                                 for e in irr])
                # a metric not defined for some episode (e.g. one cut short by a termination)
                # has no mean: NaN, written as null
                mean, half = metrics.mean_ci(vals) if np.isfinite(vals).all() else (math.nan,
                                                                                    math.nan)
                if m in SUMMED_METRICS and math.isnan(complete_mean(irr, m)):
                    mean, half = math.nan, math.nan  # a pod lost: the sums are not comparable
                res[m] = float(mean)
                res[f"{m}_ci95"] = float(half)
            res["cost_per_step"], res["cost_per_step_ci95"] = (
                float(v) for v in metrics.mean_ci(cost_per_step(irr)))
            res["terminations"] = int(sum(e.values["terminated"] for e in irr))
            res["comfort_class"] = metrics.comfort_class(res["body_acc_wk_rms"])
            res["n_seeds"] = len(irr)
        smooth_r = [r for e, r in ratios if e.controller == name and e.guideway == "smooth"]
        irr_r = np.array([r for e, r in ratios if e.controller == name
                          and e.guideway != "smooth"])
        if smooth_r:
            res["smooth_cost_over_bound"] = (math.nan if smooth and smooth[0].values["terminated"]
                                             else smooth_r[0])
        if irr_r.size:
            mean, half = metrics.mean_ci(irr_r)
            if res.get("terminations"):
                mean, half = math.nan, math.nan
            res["cost_over_bound"] = float(mean)
            res["cost_over_bound_ci95"] = float(half)
        out[name] = res
    return out


def cost_over_bound(episodes: list[Episode]) -> list[tuple[Episode, float]]:
    """Each episode that has a ``bound`` episode on the same (guideway, seed), with its
    ``cost / bound`` ratio (the bound's own episodes included, ratio 1)."""
    bounds = {(e.guideway, e.seed): float(e.values["cost"]) for e in episodes
              if e.controller == BOUND}
    return [(e, float(e.values["cost"]) / bounds[(e.guideway, e.seed)]) for e in episodes
            if (e.guideway, e.seed) in bounds]


def run_bound(env_kwargs: dict, guideway: str, seeds: list[int], progress: bool = True,
              profile=None) -> list[Episode]:
    """The ``bound`` row: the non-causal optimum of each episode (:mod:`baselines.bound`).

    Same episodes as :func:`run_controller` (``guideway`` and ``seeds``, or ``profile`` with
    ``guideway`` its label). Metrics as for a controller; ``force_limit_fraction`` is the
    fraction of the optimal forces at or beyond the magnet's limits, which the bound does
    not enforce (its replay clips them).
    """
    from .bound import cached_bound, episode_profile

    out = []
    for seed in tqdm(seeds, desc=f"{BOUND} ({guideway})", unit="episode", leave=False,
                     disable=None if progress else True):
        cfg, prof = episode_profile(guideway, seed, guideway_profile=profile, **env_kwargs)
        b = cached_bound(cfg, prof)
        vals = episode_metrics(b.gap_error, b.forces, b.body_acc, b.costs, cfg.dt,
                               cfg.static_forces, float(cfg.magnet.force_max), False, None)
        out.append(Episode(BOUND, guideway, None if guideway == "smooth" else int(seed), vals))
    return out


def _num(v):
    if v is None:  # stored as null: not defined for this episode
        return math.nan
    return float(v) if isinstance(v, (bool, int, float, np.floating, np.integer)) else v


@contextmanager
def _locked(out_dir: Path):
    """Exclusive lock on ``out_dir/.episodes.lock`` (POSIX ``flock``; released on exit or
    when the process dies), so concurrent runs into one folder append and read whole lines."""
    import fcntl

    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / ".episodes.lock", "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def load_done(path: Path, log=None) -> list[Episode]:
    """The episodes stored in ``path`` (``episodes.jsonl``), one per key.

    A line that is not a whole episode record (a run killed while writing it) is reported
    through ``log`` with the file and line number, dropped from the file and recomputed by
    the caller. Repeated keys (two runs that wrote the same episode) count once.
    """
    log = log or (lambda s: print(s, file=sys.stderr))
    if not path.exists():
        return []
    eps: dict[tuple, Episode] = {}
    good, torn = [], []
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
            e = Episode(d["controller"], d["guideway"], d["seed"], dict(d["values"]))
            if not set(METRICS) <= set(e.values):
                raise KeyError("values")
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            torn.append(i)
            log(f"hyperloop benchmark: {path} line {i} is not a complete episode record "
                f"({type(exc).__name__}): dropped, it will be recomputed")
            continue
        good.append(line)
        eps.setdefault(e.key(), e)
    if torn:
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        tmp.write_text("".join(x + "\n" for x in good))
        os.replace(tmp, path)
    return list(eps.values())


def check_seeds(seeds: list[int]) -> None:
    """Seeds must be distinct non-negative integers (a repeat would be counted twice)."""
    seen, dup = set(), []
    for s in seeds:
        if s in seen and s not in dup:
            dup.append(s)
        seen.add(s)
    if dup:
        raise ValueError(f"seeds={_short(seeds)} is invalid: {dup[:5]} repeated; allowed are "
                         "distinct seeds")
    neg = [s for s in seeds if not (isinstance(s, (int, np.integer)) and s >= 0)]
    if neg:
        raise ValueError(f"seeds={_short(seeds)} is invalid: {neg[:5]}; allowed range is "
                         "integers >= 0")


def _short(seeds: list[int]) -> str:
    return str(list(seeds)) if len(seeds) <= 6 else f"[{seeds[0]}, {seeds[1]}, ..., {seeds[-1]}]"


def run_scorecard(controllers: list[str], seeds: list[int], env_kwargs: dict,
                  out_dir: Path | None, irregular: str = "german-low", smooth: bool = True,
                  progress: bool = True, *, profile=None, trust_pickle: bool = False,
                  bound: bool = False, env_id: str = "Hyperloop-v0",
                  ) -> tuple[list[Episode], dict]:
    """Run (or resume) the scorecard in ``env_id``; returns the episodes and the aggregate.

    Episodes already in ``out_dir/episodes.jsonl`` are reused; new ones are appended under a
    file lock, one whole line each, and the file is read back by key, so two runs writing to
    the same folder at once never double-count an episode.

    ``profile`` (a :class:`~hyperloop_env.guideway.GuidewayProfile`, e.g. measured) replaces
    the seeded irregular guideways by one episode on that surface, labelled
    ``profile:<file name>``; its rows then have no confidence interval.

    ``bound`` adds the non-causal ``bound`` row and the ``cost_over_bound`` column (module
    docstring; about 10 s per episode at 45 spans). Reference rows come last in the
    aggregate.
    """
    check_env_id(env_id)
    if profile is not None:
        irregular = f"profile:{Path(profile.source or 'profile').name}"
        seeds = [0]
    check_seeds(list(seeds))
    if BOUND in controllers:
        raise ValueError(f"controllers={controllers} is invalid: {BOUND!r} is the scorecard's "
                         "non-causal row; allowed is bound=True")
    for name in controllers:
        check_batch_size({**env_kwargs, **controller_env_kwargs(name)}, max(1, len(seeds)),
                         env_id)
    if bound:
        if env_id != "Hyperloop-v0":
            raise ValueError(f"bound=True is invalid for {env_id}: the bound is that of "
                             "Hyperloop-v0's ideal force; allowed is bound=False")
        from hyperloop_env.envs.core import EnvConfig

        from .bound import check_config

        check_config(EnvConfig.from_kwargs(**env_kwargs))
    rows = sorted([*controllers, *([BOUND] if bound else [])], key=lambda n: n in NON_CAUSAL)
    log = out_dir / "episodes.jsonl" if out_dir is not None else None
    if log is not None:
        with _locked(out_dir):
            episodes = load_done(log)
    else:
        episodes = []
    have = {e.key() for e in episodes}
    jobs = []
    # the bound first: bound-replay then finds each episode's law in the bound's cache
    for name in sorted(rows, key=lambda n: n != BOUND):
        if smooth and (name, "smooth", None) not in have:
            jobs.append((name, "smooth", [0]))
        todo = [s for s in seeds if (name, irregular, s) not in have]
        if todo:
            jobs.append((name, irregular, todo))
    for name, guideway, ss in tqdm(jobs, desc="scorecard", unit="batch",
                                   disable=None if progress else True, file=sys.stderr):
        prof = profile if guideway == irregular else None
        if name == BOUND:
            new = run_bound(env_kwargs, guideway, ss, progress=progress, profile=prof)
        else:
            new = run_controller(name, env_kwargs, guideway, ss, progress=progress,
                                 profile=prof, trust_pickle=trust_pickle, env_id=env_id)
        episodes += new
        if log is not None:
            with _locked(out_dir), log.open("a") as fh:
                fh.write("".join(json.dumps(strict_json(asdict(e)), allow_nan=False) + "\n"
                                 for e in new))
                fh.flush()
                os.fsync(fh.fileno())
    if log is not None:  # what every run (this one and any concurrent one) has stored
        with _locked(out_dir):
            episodes = load_done(log)
    wanted = set(seeds)
    episodes = [e for e in episodes if e.controller in rows
                and (e.guideway == "smooth" or (e.guideway == irregular and e.seed in wanted))]
    return episodes, aggregate(episodes, rows)


def write_outputs(out_dir: Path, episodes: list[Episode], summary: dict, seeds: list[int],
                  env_kwargs: dict) -> list[Path]:
    """Tidy CSV (one row per episode), JSON summary and bar-chart figures."""
    import csv

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    csv_path = out_dir / "scorecard_episodes.csv"
    ratio = {id(e): r for e, r in cost_over_bound(episodes)}
    names = metric_names(episodes[0].values) if episodes else METRICS
    cols = ["controller", "guideway", "seed", *names, "termination_reason", "comfort_class",
            "cost_over_bound", "reference"]
    with atomic_path(csv_path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for e in episodes:
            w.writerow([e.controller, e.guideway, "" if e.seed is None else e.seed,
                        *[e.values.get(m, "") for m in names],
                        e.values["termination_reason"] or "",
                        e.values["comfort_class"], ratio.get(id(e), ""),
                        "non-causal" if e.controller in NON_CAUSAL else ""])
    paths.append(csv_path)
    paths.append(write_json(out_dir / "scorecard.json", {
        "controllers": summary, "seeds": list(seeds),
        "env": {k: str(v) for k, v in env_kwargs.items()}}))
    paths.append(plot_scorecard(out_dir / "scorecard.png", summary))
    return paths


def plot_scorecard(path: Path, summary: dict) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    names = list(summary)
    # a policy given by its file path is named by it: the axis shows its last 24 characters
    labels = [n if len(n) <= 24 else "\u2026" + n[-23:] for n in names]
    if len(set(labels)) < len(labels):  # a categorical axis would merge equal labels
        labels = names
    panels = [("cost", "episode cost (irregular)"), ("airgap_rms_mm", "airgap RMS [mm]"),
              ("body_acc_wk_rms", "body acc. Wk RMS [m/s$^2$]"),
              ("force_rms_over_static_n", "force RMS over static [N]")]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.6))
    for ax, (key, title) in zip(axes, panels, strict=True):
        vals = [summary[n].get(key, np.nan) for n in names]
        errs = [summary[n].get(f"{key}_ci95", 0.0) for n in names]
        errs = [0.0 if not np.isfinite(e) else e for e in errs]
        ref = [bool(summary[n].get("non_causal_reference")) for n in names]
        bars = ax.bar(labels, vals, yerr=errs, capsize=4, alpha=0.8,
                      color=["0.75" if r else "tab:blue" for r in ref])
        for bar, r in zip(bars, ref, strict=True):
            if r:
                bar.set_hatch("//")
        sm = [summary[n].get(f"smooth_{key}", np.nan) for n in names]
        ax.plot(labels, sm, "kD", label="smooth guideway")
        ax.set_title(title, fontsize=10)
        ax.tick_params(axis="x", rotation=30)
        ax.grid(alpha=0.3, axis="y")
    handles, _ = axes[0].get_legend_handles_labels()
    if any(summary[n].get("non_causal_reference") for n in names):
        handles.append(Patch(facecolor="0.75", hatch="//", label="non-causal reference"))
    axes[0].legend(handles=handles, fontsize=8)
    return save_figure(fig, path, dpi=110)


def format_table(summary: dict) -> str:
    rows = [
        ("cost", "cost", 1), ("cost_per_step", "cost/step", 3),
        ("airgap_rms_mm", "gap RMS mm", 3), ("airgap_max_mm", "gap max mm", 2),
        ("body_acc_rms", "acc RMS", 3), ("body_acc_wk_rms", "acc Wk RMS", 3),
        ("body_acc_max", "acc max", 2), ("sperling_wz", "Wz", 2),
        ("force_rms_over_static_n", "dF RMS N", 0), ("force_peak_over_static", "F peak/st", 2),
        ("force_limit_fraction", "at limit", 4),
    ]
    if all("coil_power_w_per_t" in res or "smooth_coil_power_w_per_t" in res
           for res in summary.values()) and summary:
        rows += [("coil_power_w_per_t", "R i^2 W/t", 0), ("voltage_limit_share", "at V_max", 3)]
    if any("cost_over_bound" in r or "smooth_cost_over_bound" in r for r in summary.values()):
        rows.insert(1, ("cost_over_bound", "cost/bound", 3))
    head = f"{'controller':12s} {'guideway':9s}" + "".join(f" {lab:>17s}" for _, lab, _ in rows) \
        + f" {'term.':>6s}  comfort (ISO 2631)"
    lines = [head, "-" * len(head)]
    for name, res in summary.items():
        mark = "  [non-causal reference]" if res.get("non_causal_reference") else ""
        if "smooth_cost" in res:
            cells = "".join(f" {res.get(f'smooth_{k}', math.nan):17.{d}f}" for k, _, d in rows)
            lines.append(f"{name:12s} {'smooth':9s}{cells} {int(res['smooth_terminated']):6d}  "
                         f"{res['smooth_comfort_class']}{mark}")
        if "cost" in res:
            cells = "".join(
                f" {res.get(k, math.nan):>8.{d}f} ±{_ci(res.get(f'{k}_ci95', math.nan), d):>7s}"
                for k, _, d in rows
            )
            lines.append(f"{name:12s} {'irregular':9s}{cells} {res['terminations']:6d}  "
                         f"{res['comfort_class']}{mark}")
    return "\n".join(lines)


def _ci(v: float, d: int) -> str:
    return "n/a" if not np.isfinite(v) else f"{v:.{d}f}"
