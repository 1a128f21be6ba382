"""Studies of ``HyperloopEMS-v0`` on the scorecard: how much does the ideal actuator flatter?

* :func:`cascade_vs_ideal`: the cascade (same outer PID) as the supply voltage and the inner
  current loop's bandwidth grow, against that PID driving ``Hyperloop-v0``'s ideal force
  (the thesis's assumption, section 2.3.3).
* :func:`magnet_sweep`: scorecard metrics of EMS controllers at points of the magnet's
  parameters (``voltage_max``; the coil inductance through ``turns``).

Both run the scorecard's own episode loop (:func:`baselines.scorecard.run_controller`) and
return tidy rows (one per point and controller, means over the seeds). As on the scorecard, a
row with a terminated episode has no summed cost (``cost`` and its ratios are NaN; its
``terminations`` count the lost pods) and every row has ``cost_per_step``.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .scorecard import EMS_METRICS, complete_mean, cost_per_step, run_controller

__all__ = ["COMPARED", "EMS_ID", "cascade_vs_ideal", "inner_loop_substeps", "magnet_sweep",
           "write_rows_csv"]

EMS_ID = "HyperloopEMS-v0"
#: Scorecard metrics compared between the cascade and the ideal actuator.
COMPARED = ("cost", "airgap_rms_mm", "body_acc_rms", "force_rms_over_static_n")


def inner_loop_substeps(bandwidth_hz: float, dt: float = 1e-3, resolution: float = 0.16) -> int:
    """Coil substeps per physics step that resolve the inner loop: ``2 pi f h <= resolution``.

    The discrete PI loop is the designed first-order loop advanced by h/2 (``docs/EMS.md``
    section 4: t63 = 1/omega_c - h/2), so ``omega_c h <= 0.16`` keeps its 63 % time within
    8 %; 4 (the env's default) at the baseline 100 Hz.
    """
    return max(4, math.ceil(2.0 * math.pi * bandwidth_hz * dt / resolution - 1e-9))


def _means(episodes, keys) -> dict:
    """Means over the seeds by the scorecard's rule (:func:`~baselines.scorecard.complete_mean`:
    a summed cost of a set with a terminated episode is NaN) and ``cost_per_step``."""
    out = {k: complete_mean(episodes, k) for k in keys}
    out["cost_per_step"] = float(np.mean(cost_per_step(episodes)))
    return out


def cascade_vs_ideal(levels: Iterable[tuple[float, float]], seeds: list[int], env_kwargs: dict,
                     ideal: str = "pid-retuned", cascade: str = "cascade",
                     guideway: str = "german-low") -> tuple[dict, list[dict]]:
    """Cascade metrics at each ``(voltage_max [V], bandwidth [Hz])`` vs the ideal actuator.

    Returns ``(ideal_means, rows)``; each row holds the level, the cascade's means of
    :data:`COMPARED` and the EMS metrics, and ``rel_<metric>`` = cascade / ideal - 1.
    """
    ideal_eps = run_controller(ideal, env_kwargs, guideway, seeds, progress=False)
    base = _means(ideal_eps, COMPARED)
    rows = []
    for vmax, bw in levels:
        kw = {**env_kwargs, "voltage_max": float(vmax), "current_bandwidth_hz": float(bw),
              "coil_substeps": inner_loop_substeps(bw)}
        eps = run_controller(cascade, kw, guideway, seeds, progress=False, env_id=EMS_ID)
        m = _means(eps, COMPARED + EMS_METRICS)
        row = {"voltage_max_v": float(vmax), "bandwidth_hz": float(bw),
               "terminations": int(sum(e.values["terminated"] for e in eps)), **m}
        row.update({f"rel_{k}": m[k] / base[k] - 1.0 for k in COMPARED})
        rows.append(row)
    return base, rows


def magnet_sweep(controllers: list[str], points: Iterable[dict], seeds: list[int],
                 env_kwargs: dict, guideway: str = "german-low", progress=None) -> list[dict]:
    """Scorecard means of ``controllers`` on ``HyperloopEMS-v0`` at each magnet point.

    Each point is a dict of flat magnet keywords of the env (``{"voltage_max": 200.0}``,
    ``{"turns": 960.0, "current_max": 40.0}``); its items are copied into the row. A
    ``progress`` callable, if given, is called with each finished row.
    """
    rows = []
    for point in points:
        for name in controllers:
            kw = {**env_kwargs, **point}
            eps = run_controller(name, kw, guideway, seeds, progress=False, env_id=EMS_ID)
            row = {"controller": name, **{k: float(v) for k, v in point.items()},
                   "terminations": int(sum(e.values["terminated"] for e in eps)),
                   **_means(eps, COMPARED + EMS_METRICS)}
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def write_rows_csv(path: str | Path, rows: list[dict]) -> Path:
    """Tidy CSV of ``rows`` (one per point and controller; union of keys as columns), atomic."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    tmp = p.with_name(p.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(k, "")) for k in cols])
    os.replace(tmp, p)
    return p


def _cell(v):
    return f"{v:.6g}" if isinstance(v, float) else v
