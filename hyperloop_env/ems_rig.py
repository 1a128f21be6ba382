r"""Reference rig: one electromagnet carrying a point mass under a rigid guideway.

The smallest coupled system in which the magnet's electrical dynamics matter, stepped the
way the coupled simulator steps (:mod:`hyperloop_env.timestep`): forces for
:math:`t + \Delta t` from the state at :math:`t`, the coil advanced with
:mod:`hyperloop_env.electromagnet_step`, the mass with the average-acceleration Newmark rule
(Table 2.1). It is the test bench of the magnet model and of the scheme before the
``HyperloopEMS-v0`` env exists; it knows nothing of the tube.

The mass m (a bogie) hangs from the magnet and is tied to a fixed body by a spring k and a
damper c (its secondary suspension, the body held still; both may be zero). Down is
positive (:mod:`hyperloop_env.conventions`); on a rigid, level guideway the gap deviation is
the displacement, :math:`g = g_0 + z`, and

.. math::

    m\ddot z + c\dot z + k z = F_0 - F(\lambda, g),

the suspension preload carrying the rest of the static share so that :math:`z = 0` at
:math:`F = F_0`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .electromagnet import ElectromagnetParams, magnetic_energy
from .electromagnet_step import (
    CoilState,
    CurrentLoopGains,
    coil_advance,
    coil_current,
    coil_force,
    coil_operator,
    predict_gap,
)
from .newmark import NewmarkConstants
from .validation import ParameterError, non_negative_float, positive_float, positive_int

__all__ = ["RigResult", "energy_balance", "log_growth_rate", "run_rig"]

#: ``controller(t, gap, gap_rate, current) -> command`` (voltage [V] or current reference [A]).
Controller = Callable[[float, float, float, float], float]


@dataclass(frozen=True)
class RigResult:
    """Histories of a rig run; row ``k`` is after ``k`` steps (row 0: initial state).

    Attributes
    ----------
    t : ndarray, shape (K,)
        Time [s].
    gap, gap_rate : ndarray, shape (K,)
        Gap [m] and its rate [m/s].
    flux : ndarray, shape (K,)
        Flux linkage [Wb].
    current : ndarray, shape (K,)
        Coil current [A], ``flux / L(gap)``.
    force : ndarray, shape (K,)
        The Newmark magnet force at ``t_k`` [N] (row ``k + 1`` is the force the step from
        ``t_k`` used); row 0 is the force of the initial state.
    gap_predicted : ndarray, shape (K,)
        Row ``k + 1``: the gap :math:`g^*` predicted for ``t_{k+1}`` that the coil step from
        ``t_k`` took (row 0: the initial gap) [m].
    energy_in, loss : ndarray, shape (K - 1,)
        Electrical energy drawn and resistive loss in each step [J].
    at_limit : ndarray, shape (K - 1,)
        Fraction of each step's substeps at the voltage limit [-].
    magnet : ElectromagnetParams
    status : str
        ``"ok"``, or why the run stopped early (the gap closed or the state diverged).
    """

    t: np.ndarray
    gap: np.ndarray
    gap_rate: np.ndarray
    flux: np.ndarray
    current: np.ndarray
    force: np.ndarray
    gap_predicted: np.ndarray
    energy_in: np.ndarray
    loss: np.ndarray
    at_limit: np.ndarray
    magnet: ElectromagnetParams
    status: str = "ok"


def run_rig(magnet: ElectromagnetParams, mass: float, stiffness: float, damping: float,
            dt: float, n_steps: int, controller: Controller, *, n_sub: int = 1,
            gains: CurrentLoopGains | None = None, gap0: float | None = None,
            flux0: float | None = None) -> RigResult:
    """Run the rig for ``n_steps`` steps of ``dt`` [s].

    Parameters
    ----------
    magnet : ElectromagnetParams
    mass, stiffness, damping : float
        m [kg], k [N/m], c [N s/m] of the point mass and its suspension to the fixed body.
    dt : float
        Mechanical step [s]; the coil takes ``n_sub`` steps of ``dt / n_sub`` in each.
    controller : callable
        ``controller(t, gap, gap_rate, current) -> command`` evaluated at the start of each
        step on the state there; the command is held over the step. A coil voltage [V]
        if ``gains`` is None, else the current reference [A] of the inner PI loop.
    gains : CurrentLoopGains or None
        Inner current loop; None drives the coil voltage directly.
    gap0 : float, optional
        Initial gap [m] (the mass at rest there); default the nominal gap.
    flux0 : float, optional
        Initial flux linkage [Wb]; default the nominal one, ``L0 i0``.
    """
    positive_float("mass", mass, "kg")
    non_negative_float("stiffness", stiffness, "N/m")
    non_negative_float("damping", damping, "N s/m")
    n_steps = positive_int("n_steps", n_steps)
    n_sub = positive_int("n_sub", n_sub)
    g0 = magnet.nominal_gap
    gap = g0 if gap0 is None else positive_float("gap0", gap0, "m")
    flux = magnet.nominal_flux_linkage if flux0 is None else float(flux0)
    if flux < 0:
        raise ParameterError(f"flux0={flux0!r} is invalid: allowed range is >= 0 Wb")
    op = coil_operator(magnet, dt / n_sub)
    loop = gains if gains is not None else CurrentLoopGains(0.0, 0.0)
    current_mode = gains is not None
    a = NewmarkConstants(dt).a
    keff = stiffness + a[0] * mass + a[1] * damping
    f0 = magnet.nominal_force
    state = CoilState(flux, 0.0)
    if current_mode:  # preload the integrator with the voltage that holds the initial current
        i_start = coil_current(op, state, gap)
        state = CoilState(flux, magnet.resistance * i_start / loop.ki if loop.ki > 0 else 0.0)

    z, v = gap - g0, 0.0
    f_mag = coil_force(op, state, gap)
    acc = (f0 - f_mag - damping * v - stiffness * z) / mass
    k_rows = n_steps + 1
    out = {name: np.zeros(k_rows) for name in ("gap", "rate", "flux", "current", "force", "pred")}
    e_in, e_loss, lim = np.zeros(n_steps), np.zeros(n_steps), np.zeros(n_steps)
    out["gap"][0], out["flux"][0], out["force"][0], out["pred"][0] = gap, flux, f_mag, gap
    out["current"][0] = coil_current(op, state, gap)
    for k in range(n_steps):
        g = g0 + z
        command = float(controller(k * dt, g, v, coil_current(op, state, g)))
        g_pred = predict_gap(g, v, acc, dt)
        state, _, e_in[k], e_loss[k], lim[k] = coil_advance(op, loop, state, g, g_pred,
                                                             command, n_sub, current_mode)
        f_mag = coil_force(op, state, g_pred)
        rhs = (f0 - f_mag + mass * (a[0] * z + a[2] * v + a[3] * acc)
               + damping * (a[1] * z + a[4] * v + a[5] * acc))
        z_new = rhs / keff
        acc_new = a[0] * (z_new - z) - a[2] * v - a[3] * acc
        v = v + a[6] * acc + a[7] * acc_new
        z, acc = z_new, acc_new
        g = g0 + z
        out["gap"][k + 1], out["rate"][k + 1] = g, v
        out["flux"][k + 1], out["force"][k + 1] = state.flux, f_mag
        out["pred"][k + 1] = g_pred
        out["current"][k + 1] = coil_current(op, state, g)
        if not (np.isfinite(z) and g > 0):
            k_rows = k + 1  # keep the last sane row
            status = f"stopped: the gap closed or the state diverged at step {k + 1}"
            break
    else:
        status = "ok"
    n = k_rows - 1
    return RigResult(np.arange(k_rows) * dt, out["gap"][:k_rows], out["rate"][:k_rows],
                     out["flux"][:k_rows], out["current"][:k_rows], out["force"][:k_rows],
                     out["pred"][:k_rows], e_in[:n], e_loss[:n], lim[:n], magnet, status)


def log_growth_rate(t: np.ndarray, x: np.ndarray, lo: float, hi: float) -> float:
    """Least-squares slope of ``ln|x|`` [1/s] over the samples with ``lo <= |x| <= hi``.

    Raises :class:`ParameterError` if fewer than 10 samples fall in the band.
    """
    sel = (np.abs(x) >= lo) & (np.abs(x) <= hi)
    if sel.sum() < 10:
        raise ParameterError(f"lo, hi=({lo}, {hi}) is invalid: allowed is a band holding "
                             f">= 10 samples (it holds {int(sel.sum())})")
    return float(np.polyfit(t[sel], np.log(np.abs(x[sel])), 1)[0])


def energy_balance(res: RigResult) -> dict[str, float]:
    r"""Energy terms of a run [J] and the residual of the balance.

    ``energy_in = loss + delta_magnetic + mechanical_work + residual``, with the mechanical
    work of the magnet force ``sum (F_k + F_{k+1}) / 2 * (-(g_{k+1} - g_k))`` (the work the
    average-acceleration Newmark rule books exactly) and the magnetic energy
    ``lambda^2 / (2 L(g))`` at the ends. ``prediction`` is what the scheme leaves by
    construction (``docs/EMS.md`` section 3): without leakage the residual equals
    :math:`-\sum_k \tfrac12 (F_{k+1} - F_k)(g_{k+1} - g^*_{k+1})` to rounding, the force
    change times the error of the gap prediction.
    """
    dg = np.diff(res.gap)
    work = float(np.sum(0.5 * (res.force[:-1] + res.force[1:]) * (-dg)))
    w = magnetic_energy(res.magnet, res.flux, res.gap)
    terms = {
        "energy_in": float(res.energy_in.sum()),
        "loss": float(res.loss.sum()),
        "delta_magnetic": float(w[-1] - w[0]),
        "mechanical_work": work,
        "mechanical_work_abs": float(np.sum(np.abs(0.5 * (res.force[:-1] + res.force[1:]) * dg))),
        "prediction": float(np.sum(-0.5 * np.diff(res.force) * (res.gap[1:]
                                                                 - res.gap_predicted[1:]))),
    }
    terms["residual"] = (terms["energy_in"] - terms["loss"] - terms["delta_magnetic"]
                         - terms["mechanical_work"])
    return terms
