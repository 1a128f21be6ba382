"""The report's figures, named after the thesis's (3.1-3.14, 4.1-4.8) plus our own."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ...analysis import amplitude_spectrum
from ...io import save_figure
from ...params import BASELINE_POD, BASELINE_RUN, BASELINE_TUBE
from .data import Data, as_float


# ===================================================================================== figures
def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=110)


class Figures:
    def __init__(self, fig_dir: Path) -> None:
        self.dir = fig_dir
        self.dir.mkdir(parents=True, exist_ok=True)
        self.made: dict[str, str] = {}  # file name -> caption

    def add(self, name: str, fig, caption: str) -> None:
        _save(fig, self.dir / name)
        self.made[name] = caption

    def sweep(self, name: str, caption: str, x: np.ndarray, series: dict, xlabel: str,
              ylabel: str, logy: bool = False, logx: bool = False,
              vlines: dict | None = None) -> None:
        fig, ax = plt.subplots(figsize=(7.5, 3.6))
        for label, spec in series.items():
            xx, yy, style = (spec if len(spec) == 3 else (x, *spec)) if isinstance(spec, tuple) \
                else (x, spec, {})
            ax.plot(xx, yy, **({"marker": ".", "lw": 1.0} | style), label=label)
        for lab, xv in (vlines or {}).items():
            ax.axvline(xv, color="k", ls=":", lw=0.8)
            ax.annotate(lab, (xv, 1.0), xycoords=("data", "axes fraction"), rotation=90,
                        va="top", ha="right", fontsize=7)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if logy:
            ax.set_yscale("log")
        if logx:
            ax.set_xscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.set_title(caption, fontsize=9)
        if len(series) > 1:
            ax.legend(fontsize=7)
        self.add(name, fig, caption)

    def time(self, name: str, caption: str, panels: list[tuple[str, np.ndarray, dict]],
             ylabel: str) -> None:
        fig, axes = plt.subplots(len(panels), 1, figsize=(7.5, 2.6 * len(panels) + 0.4),
                                 squeeze=False, sharex=True)
        for ax, (title, t, series) in zip(axes[:, 0], panels, strict=True):
            for label, y in series.items():
                ax.plot(t, y, lw=0.6, label=label)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.set_title(title, fontsize=8)
            if len(series) > 1:
                ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(caption, fontsize=9)
        self.add(name, fig, caption)

    def spectra(self, name: str, caption: str, spectra: dict, ylabel: str, f_max: float = 40.0,
                marks: dict | None = None, logy: bool = False) -> None:
        fig, ax = plt.subplots(figsize=(7.5, 3.6))
        for label, (f, a) in spectra.items():
            band = (f > 0) & (f <= f_max)
            ax.plot(f[band], a[band], lw=0.9, label=label)
        for lab, fx in (marks or {}).items():
            ax.axvline(fx, color="k", ls=":", lw=0.7)
            ax.annotate(lab, (fx, 1.0), xycoords=("data", "axes fraction"), rotation=90,
                        va="top", ha="right", fontsize=7)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(ylabel)
        if logy:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.set_title(caption, fontsize=9)
        if len(spectra) > 1:
            ax.legend(fontsize=7)
        self.add(name, fig, caption)


def spectrum(x: np.ndarray, dt: float = BASELINE_RUN.dt) -> tuple[np.ndarray, np.ndarray]:
    return amplitude_spectrum(np.asarray(x, float), dt)


def bloch_resonance_hz(tube_freqs: np.ndarray, speed: float, span: float) -> float:
    """Frequency of the first-band wave of the multi-span tube that moves with the pod.

    The N lowest modes of N equal pinned spans sample the first pass band; mode j (1-based)
    has a phase change per span of about ``mu_j = pi (N - j + 1) / N`` (alternating half-sines
    at the bottom of the band, mu = pi). A load moving at v excites resonantly the wave whose
    first space harmonic, wavenumber (2 pi + mu) / L ... written per span, travels at v:
    ``f(mu) = (v / L) (1 + mu / (2 pi))``. Returns the crossing of the two (linear
    interpolation), or NaN.
    """
    n = tube_freqs.size
    j = np.arange(1, n + 1)
    mu = np.pi * (n - j + 1) / n
    g = tube_freqs - (speed / span) * (1 + mu / (2 * np.pi))
    k = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    if not k.size:
        return float("nan")
    i = int(k[0])
    w = g[i] / (g[i] - g[i + 1])
    return float(tube_freqs[i] + w * (tube_freqs[i + 1] - tube_freqs[i]))


def make_figures(data: Data, figs: Figures) -> None:
    d = data
    lw = {"lw": 0.8, "ls": "--", "marker": None}
    # ------------------------------------------------------------------ baseline
    a = d.arrays("baseline", "baseline")
    if a is not None:
        t, m = a["t"], a["steady"].astype(bool)
        figs.time("fig3_01_bogie_acc.png", "Fig. 3.1: bogie accelerations, baseline",
                  [("smooth guideway, Table 2.4 gains", t,
                    {"lead bogie": a["bogie_acc_lead"], "last bogie": a["bogie_acc_last"]})],
                  "acc. [m/s$^2$] (+down)")
        figs.time("fig3_02_body_acc.png", "Fig. 3.2: body heave acceleration, baseline",
                  [("", t, {"body": a["body_acc"]})], "acc. [m/s$^2$] (+down)")
        fig, ax = plt.subplots(figsize=(7.5, 3.6))
        ax.plot(t, a["w_mid"] * 1e3, lw=0.8, label="dynamic")
        ax.plot(t, a["w_static_mid"] * 1e3, lw=0.8, ls="--", label="quasi-static (static forces, moving)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("deflection [mm] (+down)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title("Fig. 3.3: midspan deflection of the tenth span, dynamic and static", fontsize=9)
        figs.add("fig3_03_midspan_deflection.png", fig,
                 "Fig. 3.3: tenth-span midspan deflection, dynamic and quasi-static curves")
        figs.time("fig3_04_body_pitch.png", "Fig. 3.4: body pitch (+ nose down)",
                  [("", t, {"pitch [mrad]": a["pitch"] * 1e3})], "pitch [mrad]")
        figs.time("fig3_05_lead_force.png", "Fig. 3.5: lead magnet force",
                  [("", t, {"lead": a["force_lead"]})], "force [N]")
        figs.time("fig3_06_lead_airgap.png", "Fig. 3.6: lead airgap deviation (+ wider)",
                  [("", t, {"lead": a["gap_lead"] * 1e6})], "deviation [$\\mu$m]")
        fc = BASELINE_RUN.speed / BASELINE_TUBE.span_length
        f1 = float(a["tube_freqs_hz"][0])
        fb = bloch_resonance_hz(a["tube_freqs_hz"], BASELINE_RUN.speed, BASELINE_TUBE.span_length)
        figs.spectra("fig4_01_bogie_acc_spectrum.png",
                     "Fig. 4.1: bogie acceleration spectrum (whole run and steady window)",
                     {"lead bogie, whole run": spectrum(a["bogie_acc_lead"]),
                      "last bogie, whole run": spectrum(a["bogie_acc_last"]),
                      "lead bogie, steady window": spectrum(a["bogie_acc_lead"][m])}, "amplitude [m/s$^2$]",
                     f_max=60, marks={"v/L": fc, "2v/L": 2 * fc, "3v/L": 3 * fc, "10.36": 10.36})
        figs.spectra("fig4_02_body_acc_spectrum.png",
                     "Fig. 4.2: body acceleration spectrum (steady window and whole run)",
                     {"steady window": spectrum(a["body_acc"][m]), "whole run": spectrum(a["body_acc"])},
                     "amplitude [m/s$^2$]", f_max=30, marks={"v/L": fc, "1.8": 1.8})
        free = t >= 4.0
        figs.spectra("fig4_03_midspan_spectrum.png",
                     "Fig. 4.3: tenth-span midspan spectrum, full signal and free vibration (t >= 4 s)",
                     {"full signal": spectrum(a["w_mid"] * 1e3), "t >= 4 s": spectrum(a["w_mid"][free] * 1e3)},
                     "amplitude [mm]", f_max=30,
                     marks={"f1": f1, "Bloch v-wave": fb, "v/(2L)": fc / 2})
    a = d.arrays("baseline", "total_force_2_38")
    if a is not None:
        fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.2), sharex=True)
        for ax, layout, title in zip(axes, ("pitch", "ends"),
                                     ("bogies at even pitch (end bogies half a pitch in)",
                                      "bogies from nose to tail (wheelbase = pod length)"), strict=True):
            for n in (2, 38):
                tt, tot = a[f"t_{layout}_{n}"], a[f"total_{layout}_{n}"]
                ax.plot(tt, tot - tot.mean(), lw=0.8, label=f"{n} bogies")
            ax.set_title(title, fontsize=8)
            ax.set_ylabel("total force - mean [N]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        axes[-1].set_xlabel("time [s]")
        fig.suptitle("Fig. 4.4: total magnet force over one second, 2 and 38 bogies", fontsize=9)
        figs.add("fig4_04_total_magnet_force.png", fig,
                 "Fig. 4.4: total magnet force, 2 and 38 bogies (both layouts)")
    # ------------------------------------------------------------------ speed
    if d.has("speed"):
        x, bl, bt, by, bly, mid, st, blr = d.col("speed", "speed", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "body_acc_max_run",
            "midspan_max_mm", "midspan_static_max_mm", "bogie_acc_max_lead_run"])
        figs.sweep("fig3_07_speed_bogie_acc.png", "Fig. 3.7: max bogie acceleration vs speed", x,
                   {"lead (steady window)": bl, "last (steady window)": bt,
                    "lead, whole run (entry)": (blr, lw)}, "speed [m/s]", "max |acc| [m/s$^2$]",
                   logy=True)
        figs.sweep("fig3_08_speed_body_acc.png", "Fig. 3.8: max body acceleration vs speed", x,
                   {"steady window": by, "whole run": (bly, lw)}, "speed [m/s]",
                   "max |acc| [m/s$^2$]", logy=True)
        figs.sweep("fig3_09_speed_midspan.png", "Fig. 3.9: max tenth-span midspan deflection vs speed",
                   x, {"dynamic": mid, "static": (st, lw)}, "speed [m/s]", "deflection [mm]")
    # ------------------------------------------------------------------ mass
    if d.has("mass"):
        x, bl, bt, by, mid, st = d.col("mass", "mass_factor", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm",
            "midspan_static_max_mm"])
        xm = x * BASELINE_POD.total_mass
        figs.sweep("fig3_10_mass_bogie_acc.png", "Fig. 3.10: bogie acceleration vs vehicle mass", xm,
                   {"lead": bl, "last": bt}, "total mass [kg]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_11_mass_body_acc.png", "Fig. 3.11: body acceleration vs vehicle mass", xm,
                   {"body": by}, "total mass [kg]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_12_mass_midspan.png", "Fig. 3.12: midspan deflection vs vehicle mass", xm,
                   {"dynamic": mid, "static": (st, lw)}, "total mass [kg]", "deflection [mm]")
    # ------------------------------------------------------------------ axles
    if d.has("axles"):
        ser = {}
        for layout, tag in (("pitch", "even pitch"), ("ends", "nose to tail")):
            x, bl, bt, by, mid, tf = d.col("axles", "n_bogies", [
                "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm",
                "total_force_amplitude_n"], layout=layout)
            ser[layout] = (x, bl, bt, by, mid, tf, tag)
        figs.sweep("fig3_13_axles_bogie_acc.png", "Fig. 3.13: bogie acceleration vs number of axles",
                   None, {f"{v[6]}: {w}": (v[0], v[i], {"marker": ".", "lw": 1.0,
                                                      "ls": "-" if k == "pitch" else "--"})
                          for k, v in ser.items() for w, i in (("lead", 1), ("last", 2))},
                   "number of bogies", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_14_axles_body_acc.png", "Fig. 3.14: body acceleration vs number of axles",
                   None, {v[6]: (v[0], v[3], {}) for v in ser.values()}, "number of bogies",
                   "max |acc| [m/s$^2$]")
        figs.sweep("fig3_15_axles_midspan.png", "Fig. 3.15: midspan deflection vs number of axles",
                   None, {v[6]: (v[0], v[4], {}) for v in ser.values()}, "number of bogies",
                   "deflection [mm]")
    # ------------------------------------------------------------------ length
    if d.has("length"):
        ser = {}
        for layout, tag in (("pitch", "even pitch"), ("ends", "nose to tail")):
            ser[layout] = (*d.col("length", "pod_length", [
                "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm",
                "midspan_static_max_mm", "daf"], layout=layout), tag)
        marks = {"48 m": 48.0, "60 m": 60.0}
        figs.sweep("fig3_16_length_bogie_acc.png", "Fig. 3.16: bogie acceleration vs pod length",
                   None, {f"{v[7]}: {w}": (v[0], v[i], {"marker": ".", "lw": 1.0,
                                                      "ls": "-" if k == "pitch" else "--"})
                          for k, v in ser.items() for w, i in (("lead", 1), ("last", 2))},
                   "pod length [m]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_17_length_body_acc.png", "Fig. 3.17: body acceleration vs pod length",
                   None, {v[7]: (v[0], v[3], {}) for v in ser.values()}, "pod length [m]",
                   "max |acc| [m/s$^2$]", vlines=marks)
        fig, axes = plt.subplots(2, 1, figsize=(7.5, 5.4), sharex=True)
        for k, v in ser.items():
            ls = "-" if k == "pitch" else "--"
            axes[0].plot(v[0], v[4], ls=ls, marker=".", label=f"{v[7]}: dynamic")
            axes[0].plot(v[0], v[5], ls=ls, lw=0.8, label=f"{v[7]}: static")
            axes[1].plot(v[0], v[6], ls=ls, marker=".", label=v[7])
        axes[1].axvline(55.0, color="k", ls=":", lw=0.8)
        axes[1].annotate("thesis DAF min 1.12 at 55 m", (55.0, 1.0), xycoords=("data", "axes fraction"),
                         rotation=90, va="top", ha="right", fontsize=7)
        axes[0].set_ylabel("deflection [mm]")
        axes[1].set_ylabel("DAF [-]")
        axes[1].set_xlabel("pod length [m]")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("Fig. 3.18: tenth-span midspan deflection and DAF vs pod length", fontsize=9)
        figs.add("fig3_18_length_midspan.png", fig, "Fig. 3.18: midspan deflection and DAF vs pod length")
    a = d.arrays("length", "spectra_48_60")
    if a is not None:
        fc = BASELINE_RUN.speed / BASELINE_TUBE.span_length
        figs.spectra("fig4_07_length_48_60_bogie_spectrum.png",
                     "Fig. 4.7: lead bogie acceleration spectrum, 48 m and 60 m pods",
                     {f"{L} m, {lay}": spectrum(a[f"lead_{k}_{L}"])
                      for k, lay in (("ends", "nose to tail"), ("pitch", "even pitch"))
                      for L in (48, 60)}, "amplitude [m/s$^2$]", f_max=40, marks={"v/L": fc})
        figs.spectra("fig4_08_length_48_60_body_spectrum.png",
                     "Fig. 4.8: body acceleration spectrum, 48 m and 60 m pods",
                     {f"{L} m, {lay}": spectrum(a[f"body_{k}_{L}"])
                      for k, lay in (("ends", "nose to tail"), ("pitch", "even pitch"))
                      for L in (48, 60)}, "amplitude [m/s$^2$]", f_max=30, marks={"v/L": fc})
    _cancellation_figure(d, figs)
    # ------------------------------------------------------------------ spring, damping
    if d.has("spring"):
        x, bl, bt, by, mid = d.col("spring", "spring_factor", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm"])
        figs.sweep("fig3_19_spring_bogie_acc.png", "Fig. 3.19: bogie acceleration vs spring rate", x,
                   {"lead": bl, "last": bt}, "spring rate / baseline [-]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_20_spring_body_acc.png", "Fig. 3.20: body acceleration vs spring rate", x,
                   {"body": by}, "spring rate / baseline [-]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_21_spring_midspan.png", "Fig. 3.21: midspan deflection vs spring rate", x,
                   {"dynamic": mid}, "spring rate / baseline [-]", "deflection [mm]")
    if d.has("damping"):
        x, bl, bt, by, mid = d.col("damping", "damping_ratio", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm"])
        figs.sweep("fig3_22_damping_bogie_acc.png", "Fig. 3.22: bogie acceleration vs damping ratio",
                   x, {"lead": bl, "last": bt}, "damping ratio [-]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_23_damping_body_acc.png", "Fig. 3.23: body acceleration vs damping ratio",
                   x, {"body": by}, "damping ratio [-]", "max |acc| [m/s$^2$]")
        figs.sweep("fig3_24_damping_midspan.png", "Fig. 3.24: midspan deflection vs damping ratio",
                   x, {"dynamic": mid}, "damping ratio [-]", "deflection [mm]")
    a = d.arrays("damping", "forces_two_ratios")
    if a is not None:
        for name, key, cap in (("fig4_09_spring_force.png", "spring", "Fig. 4.9: lead bogie spring force about its mean"),
                               ("fig4_10_damper_force.png", "damper", "Fig. 4.10: lead bogie damper force")):
            figs.time(name, cap, [("", a["t_1"], {f"zeta = {z}": a[f"{key}_{z}"] for z in ("0.025", "1")})],
                      "force [N]")
    # ------------------------------------------------------------------ gains
    if d.has("gains"):
        x, bl, bt, by, mid = d.col("gains", "gain_factor", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm"])
        v = {"thesis limit 0.18": 0.18}
        figs.sweep("fig3_25_gains_bogie_acc.png", "Fig. 3.25: bogie acceleration vs gain factor", x,
                   {"lead": bl, "last": bt}, "gain factor [-]", "max |acc| [m/s$^2$]", logy=True,
                   logx=True, vlines=v)
        figs.sweep("fig3_26_gains_body_acc.png", "Fig. 3.26: body acceleration vs gain factor", x,
                   {"body": by}, "gain factor [-]", "max |acc| [m/s$^2$]", logy=True, logx=True,
                   vlines=v)
        figs.sweep("fig3_27_gains_midspan.png", "Fig. 3.27: midspan deflection vs gain factor", x,
                   {"dynamic": mid}, "gain factor [-]", "deflection [mm]", logx=True, vlines=v)
    a, b = d.arrays("gains", "boundary"), d.special("gains", "boundary")
    if a is not None:
        vl = {"thesis 0.18": 0.18}
        for k, lab in (("lower_rigid", "ours"), ("upper_rigid", "ours (upper)"),
                       ("lower_rigid_undamped_suspension", "ours, c = 0")):
            if math.isfinite(as_float(b.get(k))):
                vl[f"{lab} {b[k]:.3f}"] = b[k]
        figs.sweep("figX_gains_stability.png",
                   "Rigid-guideway closed loop: largest |eigenvalue| - 1 per step vs gain factor",
                   a["factor"], {"suspension damper as baseline": a["rho"] - 1.0,
                                 "suspension damper removed": (a["rho_undamped"] - 1.0, lw)},
                   "gain factor [-]", "|lambda|max - 1", logx=True, vlines=vl)
    # ------------------------------------------------------------------ span, stiffness
    if d.has("span"):
        x, bl, bt, by, mid, st, f1 = d.col("span", "span_length", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm",
            "midspan_static_max_mm", "tube_f1_hz"])
        v = {}
        alpha = BASELINE_RUN.speed / (2 * f1 * x)
        k = np.flatnonzero(np.diff(np.sign(alpha - 1.0)))
        if k.size:
            v["alpha = 1"] = float(x[k[0]])
        figs.sweep("fig3_28_span_bogie_acc.png", "Fig. 3.28: bogie acceleration vs span length", x,
                   {"lead": bl, "last": bt}, "span length [m]", "max |acc| [m/s$^2$]", logy=True,
                   vlines=v)
        figs.sweep("fig3_29_span_body_acc.png", "Fig. 3.29: body acceleration vs span length", x,
                   {"body": by}, "span length [m]", "max |acc| [m/s$^2$]", logy=True, vlines=v)
        ref = mid[np.argmin(abs(x - 35))] * (x / 35.0) ** 4
        figs.sweep("fig3_30_span_midspan.png", "Fig. 3.30: midspan deflection vs span length, static and dynamic",
                   x, {"dynamic": mid, "static": st, "L^4 through 35 m": (ref, lw)},
                   "span length [m]", "deflection [mm]", logy=True, logx=True, vlines=v)
    if d.has("stiffness"):
        x, bl, bt, by, mid, st = d.col("stiffness", "ei_factor", [
            "bogie_acc_max_lead", "bogie_acc_max_last", "body_acc_max", "midspan_max_mm",
            "midspan_static_max_mm"])
        v = {"0.5x": 0.5}
        figs.sweep("fig3_31_stiffness_bogie_acc.png", "Fig. 3.31: bogie acceleration vs tube stiffness",
                   x, {"lead": bl, "last": bt}, "EI / baseline [-]", "max |acc| [m/s$^2$]",
                   logy=True, logx=True, vlines=v)
        figs.sweep("fig3_32_stiffness_body_acc.png", "Fig. 3.32: body acceleration vs tube stiffness",
                   x, {"body": by}, "EI / baseline [-]", "max |acc| [m/s$^2$]", logy=True, logx=True,
                   vlines=v)
        figs.sweep("fig3_33_stiffness_midspan.png", "Fig. 3.33: midspan deflection vs tube stiffness, static and dynamic",
                   x, {"dynamic": mid, "static": st}, "EI / baseline [-]", "deflection [mm]",
                   logy=True, logx=True, vlines=v)
    a = d.arrays("stiffness", "spectra_05_1")
    if a is not None:
        figs.spectra("fig4_11_stiffness_midspan_spectrum.png",
                     "Fig. 4.11: tenth-span midspan spectra, 0.5x and 1x EI",
                     {f"{x}x EI": spectrum(a[f"w_mid_{x}"] * 1e3) for x in ("0.5", "1")},
                     "amplitude [mm]", f_max=30)
        figs.spectra("fig4_12_stiffness_body_spectrum.png",
                     "Fig. 4.12: body acceleration spectra, 0.5x and 1x EI",
                     {f"{x}x EI": spectrum(a[f"body_{x}"]) for x in ("0.5", "1")},
                     "amplitude [m/s$^2$]", f_max=30)
    _irregular_figures(d, figs)
    _map_figure(d, figs)


VARIANT_LABEL = {"german-low": "German low, as specified (sigma 4.9 mm)",
                 "german-low-percycle": "German low read per cycle/m (sigma 2.0 mm, thesis-like)"}


def _irregular_figures(d: Data, figs: Figures) -> None:
    a = d.arrays("irregular", "histories_s0")
    if a is None:
        return
    gws = ("german-low", "german-low-percycle")
    for gains, names in (("table_2_4", [("fig3_34_irregular_bogie_acc.png", "Fig. 3.34"),
                                         ("fig3_35_irregular_body_acc.png", "Fig. 3.35"),
                                         ("fig3_36_irregular_midspan.png", "Fig. 3.36"),
                                         ("fig3_37_irregular_pitch.png", "Fig. 3.37"),
                                         ("fig3_38_irregular_lead_force.png", "Fig. 3.38"),
                                         ("fig3_39_irregular_airgap.png", "Fig. 3.39")]),
                         ("table_4_1", [("fig4_16_retuned_bogie_acc.png", "Fig. 4.16"),
                                        ("fig4_17_retuned_body_acc.png", "Fig. 4.17"),
                                        (None, None), (None, None), (None, None),
                                        ("fig4_18_retuned_airgap.png", "Fig. 4.18")])):
        gl = "Table 2.4" if gains == "table_2_4" else "Table 4.1"
        sig = [("bogie accelerations", "acc. [m/s$^2$]",
                lambda tag: {"lead": a[f"lead_{tag}"], "last": a[f"last_{tag}"]}),
               ("body acceleration", "acc. [m/s$^2$]", lambda tag: {"body": a[f"body_{tag}"]}),
               ("tenth-span midspan deflection", "[mm]", lambda tag: {"midspan": a[f"w_mid_{tag}"] * 1e3}),
               ("body pitch", "[mrad]", lambda tag: {"pitch": a[f"pitch_{tag}"] * 1e3}),
               ("lead magnet force", "[N]", lambda tag: {"lead": a[f"force_{tag}"]}),
               ("lead airgap deviation", "[mm]", lambda tag: {"lead": a[f"gap_{tag}"] * 1e3})]
        for (name, num), (what, unit, fn) in zip(names, sig, strict=True):
            if name is None:
                continue
            panels = [(VARIANT_LABEL[g], a[f"t_{g}_{gains}"], fn(f"{g}_{gains}")) for g in gws]
            figs.time(name, f"{num}: {what}, irregular guideway (seed 0), {gl} gains", panels, unit)
    for gains, gl in (("table_2_4", "Table 2.4"),):
        specs_b, specs_y = {}, {}
        for g in gws:
            tag = f"{g}_{gains}"
            m = a[f"steady_{tag}"].astype(bool)
            specs_b[f"lead, {g}"] = spectrum(a[f"lead_{tag}"][m])
            specs_b[f"last, {g}"] = spectrum(a[f"last_{tag}"][m])
            specs_y[g] = spectrum(a[f"body_{tag}"][m])
        fc = BASELINE_RUN.speed / BASELINE_TUBE.span_length
        figs.spectra("fig4_13_irregular_bogie_spectrum.png",
                     f"Fig. 4.13: bogie acceleration spectra, irregular guideway, {gl} gains",
                     specs_b, "amplitude [m/s$^2$]", f_max=150, marks={"v/L": fc}, logy=True)
        figs.spectra("fig4_14_irregular_body_spectrum.png",
                     f"Fig. 4.14: body acceleration spectrum, irregular guideway, {gl} gains",
                     specs_y, "amplitude [m/s$^2$]", f_max=40, marks={"v/L": fc})
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    for g in gws:
        x, r = a[f"profile_x_{g}"], a[f"profile_r_{g}"]
        ax.plot(x, r * 1e3, lw=0.6, label=VARIANT_LABEL[g])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("r [mm] (+ down)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Fig. 2.7: guideway irregularity profiles (seed 0, 0.001-2 cycle/m)", fontsize=9)
    figs.add("fig2_07_guideway_profile.png", fig, "Fig. 2.7: guideway irregularity profiles")


def _cancellation_figure(d: Data, figs: Figures) -> None:
    a = d.arrays("length", "cancellation")
    if a is None:
        return
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    span = BASELINE_TUBE.span_length
    base_ratio = BASELINE_POD.wheelbase / span
    for k in sorted((k for k in a if k.startswith("heave_")), key=lambda s: float(s.split("_")[1])):
        L = k.split("_")[1]
        h = a[k]
        h0 = np.interp(base_ratio, a["ratio"], h)
        axes[0].plot(a["ratio"], h / h0, lw=1.0, label=f"quasi-static, {L} m spans")
    for layout, tag, mk in (("pitch", "simulated, even pitch", "o"), ("ends", "simulated, nose to tail", "s")):
        rows = sorted(d.runs("length", layout=layout), key=lambda rm: rm[1]["wheelbase_m"])
        if not rows:
            continue
        wb = np.array([m["wheelbase_m"] for _, m in rows]) / span
        z = np.array([m["mean_bogie_z_fc_mm"] for _, m in rows])
        acc = np.array([m["body_heave_acc_fc"] for _, m in rows])
        z0, acc0 = np.interp(base_ratio, wb, z), np.interp(base_ratio, wb, acc)
        axes[0].plot(wb, z / z0, mk, ms=3, mfc="none", label=f"{tag}: mean bogie displacement")
        axes[0].plot(wb, acc / acc0, "x", ms=3, label=f"{tag}: body heave acceleration")
        axes[1].plot(wb, [m["body_acc_max"] for _, m in rows], marker=mk, ms=3, lw=0.8,
                     label=f"{tag}: body acc. max")
        axes[1].plot(wb, [m["pitch_acc_max"] * 10 for _, m in rows], lw=0.6, ls="--",
                     label=f"{tag}: pitch acc. max x 10 [rad/s$^2$]")
    axes[0].set_ylabel("amplitude at v/L / baseline [-]")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("max |acc| [m/s$^2$]")
    axes[1].set_xlabel("wheelbase / span length [-]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
        ax.axvline(48.0 / span, color="k", ls=":", lw=0.8)
    fig.suptitle("Body heave at the crossing frequency vs wheelbase: quasi-static excitation and simulation",
                 fontsize=9)
    figs.add("figX_cancellation.png", fig, "The 48 m cancellation: heave excitation vs wheelbase")


def _map_figure(d: Data, figs: Figures) -> None:
    rows = d.runs("map")
    if len(rows) < 4:
        return
    v = np.array(sorted({r["speed"] for r, _ in rows}))
    L = np.array(sorted({r["span_length"] for r, _ in rows}))
    grid = {k: np.full((L.size, v.size), np.nan) for k in ("body_acc_max", "daf", "tube_f1_hz")}
    for r, m in rows:
        i, j = int(np.searchsorted(L, r["span_length"])), int(np.searchsorted(v, r["speed"]))
        for k, g in grid.items():
            g[i, j] = as_float(m.get(k))
    f1 = np.nanmean(grid["tube_f1_hz"], axis=1)
    al = []
    for i in range(L.size):
        if np.all(np.isnan(grid["daf"][i])):
            continue
        j = int(np.nanargmax(grid["daf"][i]))
        if 0 < j < v.size - 1:
            al.append(v[j] / (2 * f1[i] * L[i]))
    ridge = float(np.median(al)) if al else None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    for ax, k, lab in ((axes[0], "body_acc_max", "log10 body acc. max [m/s$^2$]"),
                       (axes[1], "daf", "log10 DAF, tenth-span midspan")):
        pc = ax.pcolormesh(v, L, np.log10(grid[k]), shading="nearest", cmap="viridis")
        fig.colorbar(pc, ax=ax, label=lab)
        for alpha, ls in ((1.0, "-"), (0.5, "--"), (1 / 3, ":")):
            ax.plot(2 * alpha * f1 * L, L, color="w", ls=ls, lw=1.0,
                    label=f"v = 2 alpha f1 L, alpha = {alpha:.2g}")
        if ridge is not None:
            ax.plot(2 * ridge * f1 * L, L, color="r", ls="-.", lw=1.0,
                    label=f"DAF ridge, alpha = {ridge:.2f} (median)")
        ax.plot([BASELINE_RUN.speed], [BASELINE_TUBE.span_length], "r*", ms=9, label="baseline")
        ax.set_xlim(v[0], v[-1])
        ax.set_ylim(L[0], L[-1])
        ax.set_xlabel("speed [m/s]")
        ax.legend(fontsize=6, loc="lower left")
    axes[0].set_ylabel("span length [m]")
    fig.suptitle("Speed x span length (45 spans, baseline pod): alpha = v / (2 f1 L)", fontsize=9)
    figs.add("figX_speed_span_map.png", fig, "Speed x span-length map of body acceleration and DAF")
