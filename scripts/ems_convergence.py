"""The thesis's ideal-actuator assumption, tested: cascade on HyperloopEMS-v0 -> PID on
Hyperloop-v0.

Run: ``python scripts/ems_convergence.py [--seeds 1000-1004] [--spans 8]``. The cascade
(Table 4.1 PID -> closed-form inverse force law -> PI current loop) and the same PID on the
ideal force actuator of ``Hyperloop-v0`` cross the same irregular guideways. Three paths:

* ``joint``: V_max and the inner bandwidth scaled together from the baseline (330 V, 100 Hz);
* ``voltage``: V_max grows, the inner loop at 3 kHz;
* ``bandwidth``: the bandwidth grows, V_max at 10 kV.

Writes ``docs/figures/ems_convergence.csv`` and ``.png`` and prints the table (relative
difference of each scorecard metric to the ideal actuator).
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")


from baselines.ems_studies import COMPARED, cascade_vs_ideal, write_rows_csv  # noqa: E402
from hyperloop_cli.benchmark import parse_seeds  # noqa: E402
from hyperloop_env.io import save_figure  # noqa: E402

FACTORS = (1.0, 2.0, 4.0, 10.0, 30.0)
PATHS = {
    "joint": [(330.0 * f, 100.0 * f) for f in FACTORS],
    "voltage": [(330.0 * f, 3000.0) for f in FACTORS],
    "bandwidth": [(10000.0, 100.0 * f) for f in FACTORS],
}


def plot(path, rows) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, name in zip(axes, PATHS, strict=True):
        sel = [r for r in rows if r["path"] == name]
        f = [r["factor"] for r in sel]
        for k, lab in (("cost", "episode cost"), ("airgap_rms_mm", "airgap RMS"),
                       ("body_acc_rms", "body acc. RMS")):
            ax.loglog(f, [max(abs(r[f"rel_{k}"]), 1e-6) for r in sel], "o-", label=lab)
        ax.set_xlabel({"joint": "factor on V_max (330 V) and bandwidth (100 Hz)",
                       "voltage": "factor on V_max (330 V); inner loop 3 kHz",
                       "bandwidth": "factor on bandwidth (100 Hz); V_max 10 kV"}[name],
                      fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.set_title(name)
    axes[0].set_ylabel("|cascade / ideal actuator - 1|")
    axes[0].legend(fontsize=8)
    fig.suptitle("HyperloopEMS-v0 cascade vs the same PID on the ideal force actuator", fontsize=10)
    save_figure(fig, path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=parse_seeds, default=list(range(1000, 1005)))
    ap.add_argument("--spans", type=int, default=8)
    ap.add_argument("--out", default="docs/figures")
    args = ap.parse_args()
    rows = []
    t0 = time.perf_counter()
    for name, levels in PATHS.items():
        base, res = cascade_vs_ideal(levels, args.seeds, {"n_spans": args.spans})
        for f, r in zip(FACTORS, res, strict=True):
            rows.append({"path": name, "factor": f, **r})
        print(f"[{time.perf_counter() - t0:6.1f} s] {name} done")
    print(f"\nideal actuator (pid-retuned on Hyperloop-v0), {len(args.seeds)} seeds, "
          f"{args.spans} spans: " + ", ".join(f"{k} {base[k]:.4g}" for k in COMPARED))
    head = (f"{'path':10s} {'V_max V':>8s} {'bw Hz':>7s} " + " ".join(f"{k:>14s}" for k in COMPARED)
            + f" {'at V_max':>9s} {'R i^2 W/t':>10s}")
    print(head + "\n" + "-" * len(head))
    for r in rows:
        print(f"{r['path']:10s} {r['voltage_max_v']:8.0f} {r['bandwidth_hz']:7.0f} "
              + " ".join(f"{100 * r[f'rel_{k}']:+13.3f}%" for k in COMPARED)
              + f" {r['voltage_limit_share']:9.3f} {r['coil_power_w_per_t']:10.0f}")
    out = os.path.join(args.out, "ems_convergence")
    print("written", write_rows_csv(out + ".csv", rows))
    plot(out + ".png", rows)
    print("written", out + ".png")


if __name__ == "__main__":
    main()
