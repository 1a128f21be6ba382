"""How much does the ideal actuator flatter the controllers? Scorecard cost vs V_max and vs L0.

Run: ``python scripts/ems_study.py [--seeds 1000-1009] [--spans 45]``. ``cascade`` and
``lqr-ems`` on ``HyperloopEMS-v0`` over irregular German-low guideways (the scorecard's
held-out seeds 1000-1009 on its 45-span tube, about a minute), against their ideal-actuator
counterparts on ``Hyperloop-v0`` (``pid-retuned``, ``lqr``) on the same guideways:

* ``voltage_max`` from 100 V (2.2x the holding voltage R i0 = 46 V) to 1.3 kV;
* the coil inductance L0 = mu0 N^2 A / (2 g0) through the turns N at fixed geometry, R,
  V_max and ampere-turn limit (``current_max = 60 A x 640 / N``): L0 scales as N^2, the
  nominal current as 1/N, the force slew rate k_i (V_max - R i0) / L0 about as 1/N.

A point where a pod was lost has no cost and no ratio (``nan``: the scorecard's rule, a
shortened episode sums fewer steps) and counts its terminations; ``cost/step`` is given for
every point. Rows are saved as they finish (``out/ems_study/rows.json``, atomic) and a
rerun resumes.
Writes ``docs/figures/ems_study_{voltage,inductance}.csv`` and ``ems_study.png``; prints
the tables.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

from tqdm.auto import tqdm  # noqa: E402

from baselines.ems_studies import COMPARED, magnet_sweep, write_rows_csv  # noqa: E402
from baselines.scorecard import complete_mean, run_controller  # noqa: E402
from hyperloop_cli.benchmark import parse_seeds  # noqa: E402
from hyperloop_env.electromagnet import BASELINE_ELECTROMAGNET as EM  # noqa: E402
from hyperloop_env.io import save_figure, write_json  # noqa: E402

CONTROLLERS = ("cascade", "lqr-ems")
IDEAL = {"cascade": "pid-retuned", "lqr-ems": "lqr"}
VOLTAGES = (100.0, 150.0, 220.0, 330.0, 660.0, 1320.0)
TURNS = (400.0, 480.0, 640.0, 800.0, 960.0, 1280.0)


def turns_point(n: float) -> dict:
    return {"turns": n, "current_max": EM.current_max * EM.turns / n}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=parse_seeds, default=list(range(1000, 1010)))
    ap.add_argument("--spans", type=int, default=45)
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--cache", default="out/ems_study/rows.json")
    args = ap.parse_args()
    env = {"n_spans": args.spans}
    cache = Path(args.cache)
    # a cost that is not defined (a lost pod) is stored as null: read back as NaN
    done = json.loads(cache.read_text(), object_hook=lambda d: {
        k: math.nan if v is None else v for k, v in d.items()}) if cache.exists() else {}
    want = {"seeds": args.seeds, "spans": args.spans}
    if done.get("config") != want:
        done = {"config": want, "ideal": {}, "voltage": [], "inductance": []}
    t0 = time.perf_counter()
    for name in CONTROLLERS:
        ideal = IDEAL[name]
        if ideal not in done["ideal"]:
            eps = run_controller(ideal, env, "german-low", args.seeds, progress=False)
            done["ideal"][ideal] = {k: complete_mean(eps, k) for k in COMPARED}
            write_json(cache, done)
    jobs = [("voltage", {"voltage_max": v}) for v in VOLTAGES] + \
           [("inductance", turns_point(n)) for n in TURNS]
    bar = tqdm(total=len(jobs) * len(CONTROLLERS), desc="ems study", unit="point", disable=None)
    for study, point in jobs:
        for name in CONTROLLERS:
            if any(r["controller"] == name and all(r[k] == v for k, v in point.items())
                   for r in done[study]):
                bar.update(1)
                continue
            row = magnet_sweep([name], [point], args.seeds, env)[0]
            row["cost_over_ideal"] = row["cost"] / done["ideal"][IDEAL[name]]["cost"]
            if study == "inductance":
                row["inductance_h"] = (EM.inductance(EM.nominal_gap)
                                       * (point["turns"] / EM.turns) ** 2)
            done[study].append(row)
            write_json(cache, done)
            bar.update(1)
    bar.close()
    print(f"{time.perf_counter() - t0:.0f} s; {len(args.seeds)} seeds, {args.spans} spans")
    print("ideal actuator (Hyperloop-v0): " + "; ".join(
        f"{k}: cost {v['cost']:.0f}, gap RMS {v['airgap_rms_mm']:.3f} mm, acc RMS "
        f"{v['body_acc_rms']:.3f} m/s^2" for k, v in done["ideal"].items()))
    for study, key, unit in (("voltage", "voltage_max", "V"), ("inductance", "turns", "")):
        rows = sorted(done[study], key=lambda r: (r["controller"], r[key]))
        extra = " L0 [H]" if study == "inductance" else ""
        head = (f"{'controller':10s} {key + (' [' + unit + ']' if unit else ''):>14s}{extra:>8s} "
                f"{'cost':>9s} {'/ideal':>7s} {'cost/step':>9s} {'gap RMS mm':>11s} "
                f"{'acc RMS':>8s} "
                f"{'R i^2 W/t':>10s} {'at V_max':>9s} {'term.':>6s}")
        print(f"\n{study}\n{head}\n" + "-" * len(head))
        for r in rows:
            lx = f" {r['inductance_h']:7.3f}" if study == "inductance" else ""
            print(f"{r['controller']:10s} {r[key]:14.0f}{lx} {r['cost']:9.0f} "
                  f"{r['cost_over_ideal']:7.3f} {r['cost_per_step']:9.3f} "
                  f"{r['airgap_rms_mm']:11.3f} "
                  f"{r['body_acc_rms']:8.3f} "
                  f"{r['coil_power_w_per_t']:10.0f} {r['voltage_limit_share']:9.3f} "
                  f"{r['terminations']:6d}")
        print("written", write_rows_csv(Path(args.out) / f"ems_study_{study}.csv", rows))
    plot(Path(args.out) / "ems_study.png", done)


def plot(path: Path, done: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, (study, key, lab) in zip(axes, (("voltage", "voltage_max", "V_max [V]"),
                                           ("inductance", "inductance_h",
                                            "coil inductance L0 [H] (N scaled)")),
                                           strict=True):
        for name in CONTROLLERS:
            rows = sorted((r for r in done[study] if r["controller"] == name),
                          key=lambda r: r[key])
            ok = [r for r in rows if not r["terminations"]]  # a shortened episode costs less
            line, = ax.semilogx([r[key] for r in ok], [r["cost_over_ideal"] for r in ok], "o-",
                                label=f"{name} / {IDEAL[name]} (ideal)")
            for r in rows:
                if r["terminations"]:
                    ax.axvline(r[key], color="r", lw=0.8, alpha=0.5)
                    ax.annotate(f"{name}: {r['terminations']}/{len(done['config']['seeds'])} "
                                "lost", (r[key], 0.98), xycoords=("data", "axes fraction"),
                                xytext=(-2 - 9 * CONTROLLERS.index(name), 0),
                                textcoords="offset points", rotation=90, ha="right",
                                va="top", fontsize=7, color=line.get_color())
        if study == "voltage":
            ax.axvline(EM.voltage_max, color="k", lw=0.8, ls=":")
        else:
            ax.axvline(EM.nominal_inductance, color="k", lw=0.8, ls=":")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xmargin(0.12)  # room for the labels of lost pods at the ends
        ax.set_xlabel(lab)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("episode cost / ideal-actuator cost")
    axes[0].legend(fontsize=8)
    fig.suptitle("HyperloopEMS-v0: cost of the real magnet (dotted: baseline; red: episodes "
                 "terminated there, not plotted)", fontsize=10)
    save_figure(fig, path, dpi=110)
    print("written", path)


if __name__ == "__main__":
    main()
