"""What a preview sensor is worth: ``lqr-preview``'s cost against its preview horizon.

Run: ``python scripts/preview_horizon.py [--seeds 1000-1004] [--spans 45] [--out docs/figures]``;
``--acceptance --seeds 1000-1009`` instead prints (and writes ``lqr_preview_seeds.csv``) the
per-seed costs of ``lqr``, ``lqr-preview`` (3 m nose sensor), ``lqr-preview-own`` (the
pod's own sensors) and the ``bound``.

For each horizon ``H`` in 0, 3, 10, 30, 50, 100, 200 ms, on the scorecard's env (German
low-disturbance guideway, 300 m/s, the given spans) and seeds:

* ``every bogie H``: a forward gap sensor ``lookahead = v H`` ahead of the lead bogie, and
  every bogie's known preview capped at ``H`` (so each bogie sees exactly ``H`` ahead);
* ``own + nose``: the same sensor, no cap (trailing bogies add their own natural preview
  ``(offset_0 - offset_i) / v``); at ``H = 0`` this is the pod's own preview only
  (``lqr-preview-own``).

Beside them: ``lqr`` (no preview) and the non-causal ``bound`` (:mod:`baselines.bound`, the
whole guideway known, no force limits). Each finished (curve, horizon) is appended to
``preview_horizon_runs.jsonl`` in the output folder, so an interrupted run resumes; the CSV
(``preview_horizon.csv``: curve, horizon_ms, lookahead_m, seed, cost and its terms, airgap
RMS, body acceleration RMS) and the figure (``preview_horizon.png``) are written
atomically at the end, and the table is printed.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from baselines.bound import cached_bound, episode_profile  # noqa: E402
from baselines.lqr_preview import PreviewController  # noqa: E402
from baselines.scorecard import run_controller  # noqa: E402
from hyperloop_env.io import atomic_path, save_figure  # noqa: E402

HORIZONS_MS = (0, 3, 10, 30, 50, 100, 200)
SPEED = 300.0


def parse_seeds(text: str) -> list[int]:
    """``1000-1004`` or ``1,2,3`` -> list of seeds (ValueError with one line otherwise)."""
    try:
        if "-" in text:
            lo, hi = (int(t) for t in text.split("-"))
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(t) for t in text.split(",")]
    except ValueError:
        raise ValueError(f"--seeds={text!r} is invalid: allowed is A-B or a comma list of "
                         "integers") from None
    if len(seeds) < 1 or min(seeds) < 0:
        raise ValueError(f"--seeds={text!r} is invalid: allowed is integers >= 0")
    return seeds


def bound_costs(env_kwargs: dict, seeds: list[int]) -> list[float]:
    """Non-causal ``bound`` of each seed's episode (:func:`baselines.bound.episode_profile`,
    :func:`baselines.bound.cached_bound`: the scorecard's configuration and guideway)."""
    out = []
    for s in seeds:
        cfg, prof = episode_profile("german-low", s, **env_kwargs)
        out.append(float(cached_bound(cfg, prof).cost))
    return out


def acceptance(env_kwargs: dict, seeds: list[int], out: Path) -> None:
    """Per seed: lqr, lqr-preview (3 m nose sensor), lqr-preview-own, bound; CSV + table."""
    names = ("lqr", "lqr-preview", "lqr-preview-own")
    eps = {nm: _episodes(nm, env_kwargs, seeds) for nm in names}
    cost = {nm: np.array([e["cost"] for e in eps[nm]]) for nm in names}
    term = {nm: sum(bool(e["terminated"]) for e in eps[nm]) for nm in names}
    cost["bound"] = np.array(bound_costs(env_kwargs, seeds))
    lqr, bnd = cost["lqr"], cost["bound"]
    with atomic_path(out / "lqr_preview_seeds.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["seed", *cost])
        for k, s in enumerate(seeds):
            w.writerow([s, *(f"{cost[c][k]:.3f}" for c in cost)])
    print(f"{'seed':>6} {'lqr':>8} {'lqr-preview':>12} {'x lqr':>6} {'-own':>8} {'x lqr':>6} "
          f"{'bound':>8}")
    for k, s in enumerate(seeds):
        a, b = cost["lqr-preview"][k], cost["lqr-preview-own"][k]
        print(f"{s:>6} {lqr[k]:8.0f} {a:12.0f} {a / lqr[k]:6.3f} {b:8.0f} {b / lqr[k]:6.3f} "
              f"{bnd[k]:8.0f}")
    for nm, c in cost.items():
        print(f"{nm:16s} mean {c.mean():8.0f}  x lqr (mean of ratios) {(c / lqr).mean():.3f}"
              f"  cost / bound {(c / bnd).mean():.3f}" + (f"  terminations {term[nm]}"
                                                            if nm in term else ""))


def _episodes(name: str, env_kwargs: dict, seeds: list[int]) -> list[dict]:
    """Scorecard episodes of a registered controller (its own env keywords)."""
    return [dict(e.values, seed=e.seed)
            for e in run_controller(name, env_kwargs, "german-low", seeds, progress=False)]


def _preview_episodes(env_kwargs: dict, seeds: list[int], horizon_ms: int, capped: bool
                      ) -> list[dict]:
    """Episodes of ``lqr-preview`` with a sensor ``v H`` ahead, capped at ``H`` or not."""
    from baselines import registry

    lookahead = SPEED * horizon_ms * 1e-3
    steps = round(horizon_ms * 1e-3 / env_kwargs.get("dt", 1e-3))
    name = f"_lqr-preview-h{horizon_ms}-{'cap' if capped else 'own'}"
    registry.register_controller(
        name,
        lambda env: PreviewController.from_env(env, horizon_steps=steps if capped else None),
        env_kwargs=lambda: {"preview": "measured", "lookahead": lookahead})
    return _episodes(name, env_kwargs, seeds)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1000-1004")
    ap.add_argument("--spans", type=int, default=45)
    ap.add_argument("--out", type=Path, default=Path("docs/figures"))
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--acceptance", action="store_true",
                    help="instead: lqr, lqr-preview, lqr-preview-own and bound per seed")
    args = ap.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 2
    env_kwargs = {"n_spans": int(args.spans), "speed": SPEED}
    args.out.mkdir(parents=True, exist_ok=True)
    if args.acceptance:
        acceptance(env_kwargs, seeds, args.out)
        return 0
    log = args.out / "preview_horizon_runs.jsonl"
    done: dict[tuple, list[dict]] = {}
    if log.exists():
        for line in log.read_text().splitlines():
            rec = json.loads(line)
            if rec["seeds"] == seeds and rec["spans"] == args.spans:
                done[(rec["curve"], rec["horizon_ms"])] = rec["episodes"]
    jobs = [("lqr", 0), ("bound", 0)] + [(c, h) for c in ("every bogie H", "own + nose")
                                          for h in HORIZONS_MS]
    for curve, h in tqdm(jobs, desc="preview horizon", disable=True if args.no_progress
                         else None, file=sys.stderr):
        if (curve, h) in done:
            continue
        if curve == "lqr":
            eps = _episodes("lqr", env_kwargs, seeds)
        elif curve == "bound":
            eps = []
            eps = [{"seed": s, "cost": c}
                   for s, c in zip(seeds, bound_costs(env_kwargs, seeds), strict=True)]
        else:
            eps = _preview_episodes(env_kwargs, seeds, h, capped=curve == "every bogie H")
        rec = {"curve": curve, "horizon_ms": h, "seeds": seeds, "spans": args.spans,
               "episodes": [{k: (v.item() if isinstance(v, np.generic) else v)
                             for k, v in e.items()} for e in eps]}
        with log.open("a") as fh:
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        done[(curve, h)] = rec["episodes"]
    _write(args.out, done, seeds)
    return 0


COLUMNS = ("curve", "horizon_ms", "lookahead_m", "seed", "cost", "cost_gap", "cost_acc",
           "cost_effort", "airgap_rms_mm", "body_acc_rms", "terminated")


def _write(out: Path, done: dict, seeds: list[int]) -> None:
    rows = []
    for (curve, h), eps in sorted(done.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        for e in eps:
            la = SPEED * h * 1e-3 if curve in ("every bogie H", "own + nose") else ""
            rows.append({"curve": curve, "horizon_ms": h if la != "" else "",
                         "lookahead_m": la, **{k: e.get(k, "") for k in COLUMNS[3:]},
                         "seed": int(e["seed"])})
    with atomic_path(out / "preview_horizon.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    lqr = np.array([e["cost"] for e in done[("lqr", 0)]])
    bound = np.array([e["cost"] for e in done[("bound", 0)]])
    print(f"seeds {seeds[0]}-{seeds[-1]} ({len(seeds)}): mean cost lqr {lqr.mean():.0f}, "
          f"bound {bound.mean():.0f} ({(bound / lqr).mean():.3f} x lqr)")
    print(f"{'horizon ms':>10} {'lookahead m':>11} | {'every bogie H':>22} | {'own + nose':>22}")
    print(f"{'':>10} {'':>11} | {'cost  x lqr  x bound':>22} | {'cost  x lqr  x bound':>22}")
    curves = {}
    for c in ("every bogie H", "own + nose"):
        curves[c] = np.array([[e["cost"] for e in done[(c, h)]] for h in HORIZONS_MS])
    for k, h in enumerate(HORIZONS_MS):
        cells = []
        for c in ("every bogie H", "own + nose"):
            v = curves[c][k]
            cells.append(f"{v.mean():6.0f} {(v / lqr).mean():6.3f} {(v / bound).mean():7.3f}")
        print(f"{h:>10} {SPEED * h * 1e-3:>11.1f} | {cells[0]:>22} | {cells[1]:>22}")
    _figure(out, curves, lqr, bound)


def _figure(out: Path, curves: dict, lqr: np.ndarray, bound: np.ndarray) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.array(HORIZONS_MS, dtype=float)
    xp = np.where(x == 0, 1.0, x)  # log axis: 0 ms drawn at 1 ms
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c, style in (("every bogie H", "o-"), ("own + nose", "s--")):
        rel = curves[c] / lqr[None, :]
        ax.errorbar(xp, rel.mean(axis=1), yerr=rel.std(axis=1), fmt=style, capsize=3,
                    label=f"lqr-preview, {c}")
    ax.axhline(1.0, color="k", lw=1, label="lqr (no preview)")
    ax.axhline((bound / lqr).mean(), color="tab:red", lw=1.5, ls=":",
               label="non-causal bound (whole guideway, no force limit)")
    ax.set_xscale("log")
    ax.set_xticks(xp)
    ax.set_xticklabels([f"{int(h)}" for h in x])
    ax.set_xlabel("preview horizon H [ms]  (forward sensor v H ahead of the lead bogie)")
    ax.set_ylabel("episode cost / lqr's")
    ax.set_title(f"What preview is worth (300 m/s, {len(lqr)} seeds, mean +- std)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(fig, out / "preview_horizon.png", dpi=120)


if __name__ == "__main__":
    sys.exit(main())
