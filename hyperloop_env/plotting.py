"""Figures of a pod run, named after the thesis figures they correspond to (3.1-3.6, 4.1-4.3).

Plotting only reads a :class:`~hyperloop_env.simulator.SimulationResult`; it computes nothing
that is not also available from :mod:`hyperloop_env.analysis`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .analysis import amplitude_spectrum, steady_mask
from .io import save_figure
from .simulator import SimulationResult


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=120)


def _time_plot(path: Path, t, series: dict, ylabel: str, title: str) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, y in series.items():
        ax.plot(t, y, lw=0.8, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if len(series) > 1:
        ax.legend()
    return _save(fig, path)


def _spectrum_plot(path: Path, spectra: dict, ylabel: str, title: str,
                   f_max: float = 60.0, marks: dict | None = None) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, (f, a) in spectra.items():
        band = f <= f_max
        ax.plot(f[band], a[band], lw=0.9, label=label)
    for name, fx in (marks or {}).items():
        ax.axvline(fx, color="k", ls=":", lw=0.8)
        ax.annotate(name, (fx, ax.get_ylim()[1]), rotation=90, va="top", ha="right", fontsize=8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if len(spectra) > 1:
        ax.legend()
    return _save(fig, path)


def plot_run(result: SimulationResult, out_dir: str | Path, *, tube_length: float,
             span_length: float, span_index: int, static_peak: float, dt: float,
             crossing_hz: float, f1_hz: float) -> list[Path]:
    """Write the baseline-run figures into ``out_dir``; returns their paths.

    Parameters
    ----------
    result : SimulationResult
    out_dir : path
    tube_length, span_length : float
        [m], for the steady-state window and the free-vibration part of the spectra.
    span_index : int
        0-based span whose midspan is plotted (9: the tenth span); its midspan must be a
        probe of ``result``.
    static_peak : float
        Static peak deflection of that midspan under the pod [m].
    dt : float
        Time step [s].
    crossing_hz, f1_hz : float
        Span-crossing frequency v/L and first tube frequency [Hz], marked on spectra.
    """
    midspan_x = (span_index + 0.5) * span_length
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    j = int(np.flatnonzero(np.isclose(result.probe_x, midspan_x))[0])
    w_mid = result.probe_w[:, j]
    n = result.n_bogies
    paths = [
        _time_plot(
            out / "fig3_01_bogie_acc.png",
            t,
            {"lead bogie": result.bogie_acc[:, 0], "last bogie": result.bogie_acc[:, n - 1]},
            "bogie acceleration [m/s$^2$] (+ down)",
            "Bogie accelerations (thesis fig. 3.1)",
        ),
        _time_plot(
            out / "fig3_02_body_acc.png",
            t,
            {"body": result.body_acc},
            "body acceleration [m/s$^2$] (+ down)",
            "Body acceleration (thesis fig. 3.2)",
        ),
    ]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t, w_mid * 1e3, lw=0.8, label="dynamic")
    ax.axhline(static_peak * 1e3, color="k", ls="--", lw=0.8, label="static peak")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("deflection [mm] (+ down)")
    ax.set_title(f"Midspan deflection of span {span_index + 1} (thesis fig. 3.3)")
    ax.grid(alpha=0.3)
    ax.legend()
    paths.append(_save(fig, out / "fig3_03_midspan_deflection.png"))
    paths += [
        _time_plot(
            out / "fig3_04_body_pitch.png",
            t,
            {"pitch": result.pitch * 1e3},
            "pitch [mrad] (+ nose down)",
            "Body pitch (thesis fig. 3.4)",
        ),
        _time_plot(
            out / "fig3_05_lead_force.png",
            t,
            {"lead magnet": result.forces[:, 0]},
            "magnet force [N]",
            "Lead magnet force (thesis fig. 3.5)",
        ),
        _time_plot(
            out / "fig3_06_lead_airgap.png",
            t,
            {"lead magnet": result.gap_error[:, 0] * 1e6},
            "airgap deviation [$\\mu$m] (+ wider)",
            "Lead airgap variation (thesis fig. 3.6)",
        ),
    ]
    m = steady_mask(result, tube_length)
    marks = {"v/L": crossing_hz, "f1": f1_hz}
    paths.append(_spectrum_plot(
        out / "fig4_01_bogie_acc_spectrum.png",
        {"lead bogie": amplitude_spectrum(result.bogie_acc[m, 0], dt),
         "last bogie": amplitude_spectrum(result.bogie_acc[m, n - 1], dt)},
        "amplitude [m/s$^2$]", "Bogie acceleration spectrum, steady window (thesis fig. 4.1)",
        marks=marks))
    paths.append(_spectrum_plot(
        out / "fig4_02_body_acc_spectrum.png", {"body": amplitude_spectrum(result.body_acc[m], dt)},
        "amplitude [m/s$^2$]", "Body acceleration spectrum, steady window (thesis fig. 4.2)",
        f_max=30.0, marks=marks))
    # free vibration of the span: after the last bogie has left the span by one span length
    left = result.bogie_x[:, -1] > midspan_x + 1.5 * span_length
    spectra = {"full signal": amplitude_spectrum(w_mid * 1e3, dt)}
    if left.sum() > 16:
        spectra["free vibration (pod gone)"] = amplitude_spectrum(w_mid[left] * 1e3, dt)
    paths.append(_spectrum_plot(
        out / "fig4_03_midspan_spectrum.png", spectra, "amplitude [mm]",
        "Midspan deflection spectrum (thesis fig. 4.3)", f_max=30.0, marks=marks))
    return paths
