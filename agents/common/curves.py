"""Training-curve figure: evaluation cost against steps, with reference controllers' levels.

The levels are the classical controllers' mean costs on the run's own evaluation guideways:
the two thesis PIDs and the LQR and, for a residual policy, its base controller, which the
policy starts from (a zero residual is the base controller exactly); a second panel then
shows the cost relative to that base, where the learning happens.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def reference_levels(env_kwargs: dict, seeds: list[int],
                     names: tuple[str, ...] = ("pid", "pid-retuned", "lqr")) -> dict[str, float]:
    """Mean episode cost of controllers ``names`` (each with the sensors it needs) on the
    evaluation guideways of a run: its tube, speed and guideway, seeds ``seeds``."""
    from baselines.registry import CONTROLLER_ENV_KEYS
    from baselines.scorecard import run_controller

    kw = {k: v for k, v in env_kwargs.items() if k not in CONTROLLER_ENV_KEYS}
    out = {}
    for name in names:
        eps = run_controller(name, kw, kw.get("guideway", "german-low"), seeds, progress=False)
        out[name] = float(np.mean([e.values["cost"] for e in eps]))
    return out


def eval_history(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(steps, mean evaluation cost) of a run, all segments included.

    Read from the TensorBoard scalar ``eval/mean_reward`` (which survives resumes), or from
    ``eval/evaluations.npz`` when there are no TensorBoard logs.
    """
    run = Path(run_dir)
    points: dict[int, float] = {}
    try:
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    except ImportError:  # pragma: no cover - tensorboard is a dependency
        EventAccumulator = None
    if EventAccumulator is not None:
        for d in sorted((run / "tb").glob("*")):
            ea = EventAccumulator(str(d))
            ea.Reload()
            if "eval/mean_reward" in ea.Tags().get("scalars", []):
                for e in ea.Scalars("eval/mean_reward"):
                    points[int(e.step)] = -float(e.value)
    if not points:
        d = np.load(run / "eval" / "evaluations.npz")
        points = {
            int(t): float(-r.mean()) for t, r in zip(d["timesteps"], d["results"], strict=True)
        }
    steps = np.array(sorted(points))
    return steps, np.array([points[k] for k in steps])


def plot_training_curve(run_dir: str | Path, out_png: str | Path | None = None,
                        others: dict[str, str | Path] | None = None,
                        mark_steps: int | None = None) -> Path:
    """Figure of the EvalCallback cost (mean over the evaluation seeds) against steps.

    ``others`` maps labels to further run folders drawn on the same axes (runs with the same
    evaluation seeds and tube), e.g. to compare policy architectures. Written to ``out_png``
    (default ``<run_dir>/training_curve.png``) with the plotted numbers beside it as JSON.
    """
    import yaml

    run = Path(run_dir)
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    steps, cost = eval_history(run)
    extra = {label: eval_history(other) for label, other in (others or {}).items()}
    out = Path(out_png) if out_png else run / "training_curve.png"
    return _draw(cfg, list(cfg["eval"]["seeds"]), (steps, cost), extra, mark_steps, out)


def plot_card_curve(card_path: str | Path, out_png: str | Path) -> Path:
    """The training-curve figure of a shipped policy, from its card alone (no run folder).

    The card (``<policy>.json``, written by :func:`agents.common.train.ship`) holds the
    evaluation curve, the env keywords and the evaluation seeds; the PID levels are recomputed
    on those seeds.
    """
    card = json.loads(Path(card_path).read_text())
    curve = card["eval_curve"]
    return _draw({"algo": card["algo"], "policy": card.get("policy", "MlpPolicy"),
                  "env": card["env_kwargs"], "residual": card.get("residual")},
                 list(card["eval_seeds"]),
                 (np.asarray(curve["timesteps"]), np.asarray(curve["mean_cost"])), {},
                 card.get("shipped_steps") if card.get("shipped_checkpoint") == "best" else None,
                 Path(out_png))


def _draw(run: dict, seeds: list[int], main: tuple[np.ndarray, np.ndarray],
          others: dict[str, tuple[np.ndarray, np.ndarray]], mark_steps: int | None,
          out: Path) -> Path:
    """The figure and its JSON; ``run`` holds ``algo``, ``policy``, ``env`` and ``residual``
    (``None`` or ``{"base": name, "scale": s}``) of the run or card."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hyperloop_env.io import save_figure

    env, residual = run["env"], run.get("residual")
    base = residual["base"] if residual else None
    hold = int(residual.get("hold", 1)) if residual else 1
    unit = "steps" if hold == 1 else "decisions"
    xlabel = "training steps" if hold == 1 else f"training decisions ({hold} env steps each)"
    levels = reference_levels(env, seeds, ("pid", "pid-retuned", "lqr")
                              + ((base,) if base and base not in ("pid", "pid-retuned", "lqr")
                                 else ()))
    steps, cost = main
    fig, axes = plt.subplots(1, 2 if base else 1, figsize=(12 if base else 7, 4), squeeze=False)
    ax = axes[0, 0]
    what = f" on {base}" if base else (" + preview" if env.get("preview") else "")
    ax.plot(steps, cost, "o-", ms=3,
            label=f"{run['algo']} {run.get('policy', 'MlpPolicy')}{what} "
                  f"(mean of {len(seeds)} eval seeds)")
    curves = {"main": {"timesteps": np.asarray(steps).tolist(),
                       "mean_cost": np.asarray(cost).tolist()}}
    for label, (os_, oc) in others.items():
        ax.plot(os_, oc, "-", lw=1, label=label)
        curves[label] = {"timesteps": os_.tolist(), "mean_cost": oc.tolist()}
    for (name, lvl), ls in zip(levels.items(), ("--", ":", "-.", (0, (5, 1))), strict=False):
        ax.axhline(lvl, color="k", ls=ls, lw=0.8, label=f"{name} ({lvl:.0f})")
    if mark_steps is not None:
        for a in axes[0]:
            a.axvline(mark_steps, color="tab:red", lw=0.8, ls="--",
                      label=f"shipped checkpoint ({mark_steps / 1e6:.2f} M {unit})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("episode cost (sum of -reward)")
    ax.set_title(f"Evaluation cost during training (evaluation seeds {seeds[0]}-{seeds[-1]}, "
                 f"{env.get('n_spans', 45)} spans)", fontsize=10)
    if base:
        rel = 100.0 * (np.asarray(cost) / levels[base] - 1.0)
        axes[0, 1].plot(steps, rel, "o-", ms=3, color="tab:blue")
        axes[0, 1].axhline(0.0, color="k", lw=0.8, label=f"{base} (zero residual)")
        axes[0, 1].set_xlabel(xlabel)
        axes[0, 1].set_ylabel(f"cost relative to {base} [%]")
        axes[0, 1].set_title("The residual's gain over its base controller", fontsize=10)
    for a in axes[0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    save_figure(fig, out, dpi=110)
    (out.with_suffix(".json")).write_text(json.dumps(
        {"curves": curves, "levels": levels, "residual_base": base}, indent=2))
    return out
