r"""Time stepping of the levitation coil, consistent with the staggered Newmark step (Numba).

The coupled simulator computes the forces for :math:`t + \Delta t` from the state at
:math:`t` and then advances the pod and the tube with them (:mod:`hyperloop_env.timestep`,
thesis fig. 2.5). The magnet's electrical state slots into that order:

1. From the mechanical state at :math:`t_k` predict the gap at :math:`t_{k+1}`, :math:`g^*`
   (the rig: :func:`predict_gap`, the Taylor predictor of the Newmark state; the env:
   :func:`hyperloop_env.timestep.predict_gap_errors`, which also takes the guideway surface
   at :math:`t_{k+1}`; local error :math:`O(\Delta t^3)` for both).
2. Advance the flux linkage over :math:`(t_k, t_{k+1}]` with the command held
   (:func:`coil_advance_rows` for the n coils of a pod in ``n_sub`` substeps;
   :func:`coil_advance` for one coil; :func:`coil_step`, :func:`current_loop_step` its
   one-substep forms), the coil's resistive term at the step's mean gap
   :math:`\bar g = (g_k + g^*)/2`.
3. The force for the Newmark step is :math:`F_{k+1} = F(\lambda_{k+1}, g^*)`; the current
   reported after the mechanical step is :math:`\lambda_{k+1} / L(g_{k+1})` with the gap
   the mechanics actually reached.

Scheme: trapezoidal rule on the flux linkage, the gap at its step mean
----------------------------------------------------------------------
:math:`\dot\lambda = u - R\,\lambda / L(g)` is integrated with the trapezoidal rule, the
gap in the resistive term held at its mean over the step (each substep of length h):

.. math::

    \lambda_{j+1}\Bigl(1 + \frac{hR}{2L(\bar g)}\Bigr)
    = \lambda_j\Bigl(1 - \frac{hR}{2L(\bar g)}\Bigr) + h\,u_j .

Second order: against the trapezoid with :math:`L(g)` at each end the local difference is
:math:`\tfrac{hR}{4c}\,\Delta g\,\Delta\lambda = O(h^3)` (without leakage
:math:`1/L = g/c`, :math:`c = \mu_0 N^2 A/2`). A-stable (a small L at a large gap cannot
make it blow up), linear in :math:`\lambda_{j+1}`, so solved in closed form.

Why the mean gap: it books the magnet's work exactly as the Newmark step does. The
average-acceleration rule pays the mechanics :math:`-\tfrac12(F_k + F_{k+1})(g_{k+1} - g_k)`
(the trapezoid of the end forces). Multiplying the flux update by the mean current
:math:`\bar\imath = (\lambda_j + \lambda_{j+1})/(2L(\bar g))` gives exactly
:math:`u_j \bar\imath h = R\bar\imath^2 h + W(\lambda_{j+1}, \bar g) - W(\lambda_j, \bar g)`,
:math:`W = \lambda^2/(2L)`: energy drawn = loss + change of magnetic energy at the fixed
mean gap. Without leakage :math:`W` is linear in g at fixed flux,
:math:`\partial W/\partial g = F`, so moving the gap from :math:`g_k` to :math:`\bar g` at
the start (flux :math:`\lambda_k`) and from :math:`\bar g` to :math:`g_{k+1}` at the end
costs exactly the Newmark trapezoid. Over a run, with ``energy`` and ``loss`` summed as
:func:`coil_advance` returns them,

.. math::

    E_{in} - E_{R} - \Delta W + \sum_k \tfrac12 (F_k + F_{k+1})(g_{k+1} - g_k)
    = -\sum_k \tfrac12 (F_{k+1} - F_k)(g_{k+1} - g^*_{k+1})

to rounding: the residual of the energy balance is the force change times the error of the
gap prediction, third order in dt (:func:`hyperloop_env.ems_rig.energy_balance`,
``docs/EMS.md`` section 3). With the gap moving linearly inside the step instead (the first
version), the coil booked the work of its within-step force history, which the Newmark
step does not see: a second-order residual, 0.2 % of the input with the cascade's current
loop at dt = 1 ms. With leakage (:math:`L_\sigma > 0`) W is not linear in g and the
identity holds to second order only.

The current the electronics measure (the PI loop's input, the chopper's limits) is taken
at the gap moving linearly from :math:`g_k` to :math:`g^*` across the substeps.

The flux linkage, not the current, is the state because it is continuous when the gap
moves, and because the force at fixed flux does not depend on the gap (without leakage,
:math:`F = \lambda^2/(\mu_0 N^2 A)`), so the gap prediction of step 1 enters the force
only through the resistive term :math:`R\,i` (about 14 % of the voltage range at the
baseline) and, in the current modes, through the current the PI loop measures. An exact
exponential integrator was not chosen: it is exact only for a fixed gap and would lose
that exactness, and its order advantage, as soon as the gap moves.

Vectorised over the coils
-------------------------
:func:`coil_advance_rows` runs the substeps outermost and the coils innermost, with
selects in place of branches, and this module (with :mod:`hyperloop_env.envs.ems_step`) is
compiled with NumPy's error model (:data:`hyperloop_env.banded.VECTOR_NJIT_OPTIONS`), so
that LLVM vectorises the loop over the coils. Each coil's arithmetic is the scalar
scheme's, operation for operation (no reassociation, no fused multiply-add), so a pod's
coils give bit for bit what one coil at a time gives (``tests/test_electromagnet.py``); the
single-coil forms are the same function on arrays of one.

Voltage, chopper and current limit
----------------------------------
The modelled supply is a two-quadrant (asymmetric half-bridge) chopper, as used for
levitation magnets: the voltage may take either sign, :math:`|u| \le V_{max}` (clipped),
but the current flows one way only, :math:`0 \le i \le i_{max}`. A step that would drive
the current below zero ends at zero current (the diodes block: the magnet cannot repel);
one that would exceed the limit ends at :math:`i_{max}` (the chopper's current limiter).
In both cases the voltage the coil actually saw is recovered from the same trapezoidal
relation and returned, so that the electrical energy drawn is always the one consistent
with the state. ``u`` is the step-average voltage of the chopper (the average of its PWM
over one step); the PWM ripple is not modelled.

Inner current loop (Hardt's scheme, thesis fig. 2.4)
----------------------------------------------------
:func:`current_loop_step` is a discrete PI on the current error,
:math:`u = k_p e + k_i \int e\,dt`, clipped to :math:`\pm V_{max}`, with conditional
integration as anti-windup (the integrator holds while the output is saturated and the
error would drive it further into saturation). For the coil
:math:`L_0\,di/dt + R i = u` the closed loop is
:math:`L_0 s^2 + (R + k_p) s + k_i = 0`; with the zero placed on the coil pole,
:math:`k_i / k_p = R / L_0`, it becomes first order,

.. math::

    \frac{i}{i_{ref}} = \frac{\omega_c}{s + \omega_c}, \qquad \omega_c = \frac{k_p}{L_0},

so the bandwidth (-3 dB, and the inverse of the 63 % step-response time) is
:math:`\omega_c = k_p / L_0` rad/s; :func:`current_loop_gains` returns
:math:`k_p = \omega_c L_0`, :math:`k_i = \omega_c R` for a requested bandwidth. For the
baseline (L0/R = 0.18 s) a 100 Hz loop has k_p = 210 V/A, k_i = 1,169 V/(A s). The loop is
designed at the nominal gap; at other gaps L differs and the bandwidth scales as
:math:`L_0 / L(g)`. The step must resolve it: :math:`\omega_c h \ll 1` (the tests use
:math:`\omega_c h \le 0.063`).

Examples
--------
>>> from hyperloop_env.electromagnet import BASELINE_ELECTROMAGNET as em
>>> from hyperloop_env.electromagnet_step import coil_operator, coil_step, CoilState
>>> op = coil_operator(em, 1e-3)
>>> s = CoilState(em.nominal_flux_linkage, 0.0)
>>> s1, u = coil_step(op, s, em.nominal_gap, em.nominal_gap, em.nominal_voltage)
>>> abs(s1.flux - s.flux) < 1e-12
True
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .banded import VECTOR_NJIT_OPTIONS
from .electromagnet import ElectromagnetParams
from .validation import positive_float

__all__ = [
    "COIL_WORK_ROWS",
    "CoilOperator",
    "CoilRows",
    "CoilState",
    "CurrentLoopGains",
    "coil_advance",
    "coil_advance_rows",
    "coil_current",
    "coil_force",
    "coil_operator",
    "coil_step",
    "current_loop_bandwidth_hz",
    "current_loop_gains",
    "current_loop_step",
    "predict_gap",
]

@njit(**VECTOR_NJIT_OPTIONS)
def _inverse_inductance(c, leakage, gap):
    """1 / L(g) = g / (c + L_sigma g) [1/H], one division."""
    return gap / (c + leakage * gap)


class CoilOperator(NamedTuple):
    """Constants of one magnet's coil for steps of length ``dt`` (build with :func:`coil_operator`).

    Attributes
    ----------
    force_constant : float
        k [N m^2/A^2].
    inductance_coefficient : float
        c = mu0 N^2 A / 2 [H m].
    leakage : float
        L_sigma [H].
    resistance : float
        R [ohm].
    voltage_max : float
        V_max [V].
    current_max : float
        i_max [A].
    dt : float
        Electrical step h [s].
    """

    force_constant: float
    inductance_coefficient: float
    leakage: float
    resistance: float
    voltage_max: float
    current_max: float
    dt: float


class CoilState(NamedTuple):
    """Electrical state of one magnet.

    Attributes
    ----------
    flux : float
        Flux linkage lambda [Wb] (V s).
    integral : float
        Integral of the current error of the inner PI loop [A s] (unused in voltage mode).
    """

    flux: float
    integral: float


class CoilRows(NamedTuple):
    """State and step records of n coils, all arrays (n,) (:func:`coil_advance_rows`).

    Attributes
    ----------
    flux : flux linkage lambda [Wb].
    integral : integral of the inner PI loop's current error [A s].
    voltage : mean applied coil voltage over the step [V] (added to).
    energy : electrical energy drawn [J] (added to).
    loss : resistive loss [J] (added to).
    at_limit : share of the substeps at the voltage limit [-] (added to).
    """

    flux: np.ndarray
    integral: np.ndarray
    voltage: np.ndarray
    energy: np.ndarray
    loss: np.ndarray
    at_limit: np.ndarray


#: rows of the ``work`` array of :func:`coil_advance_rows`
COIL_WORK_ROWS = 9


class CurrentLoopGains(NamedTuple):
    """Gains of the inner PI current loop.

    Attributes
    ----------
    kp : float
        Proportional gain [V/A].
    ki : float
        Integral gain [V/(A s)].
    """

    kp: float
    ki: float


def coil_operator(params: ElectromagnetParams, dt: float) -> CoilOperator:
    """The typed operator of ``params`` for electrical steps of ``dt`` [s]."""
    positive_float("dt", dt, "s")
    return CoilOperator(params.force_constant, params.inductance_coefficient,
                        params.leakage_inductance, params.resistance, params.voltage_max,
                        params.current_max, float(dt))


def current_loop_gains(params: ElectromagnetParams, bandwidth_hz: float) -> CurrentLoopGains:
    """PI gains for a first-order current loop of bandwidth ``bandwidth_hz`` at the nominal gap.

    ``kp = omega_c L0`` and ``ki = omega_c R`` (zero on the coil pole R / L0), so that
    ``i / i_ref = omega_c / (s + omega_c)``, ``omega_c = 2 pi bandwidth_hz``.
    """
    positive_float("bandwidth_hz", bandwidth_hz, "Hz")
    w = 2.0 * math.pi * bandwidth_hz
    return CurrentLoopGains(w * params.nominal_inductance, w * params.resistance)


def current_loop_bandwidth_hz(params: ElectromagnetParams, gains: CurrentLoopGains) -> float:
    """-3 dB bandwidth [Hz] of the continuous current loop at the nominal gap.

    Exact for any PI gains: the magnitude of the closed loop
    ``(kp s + ki) / (L0 s^2 + (R + kp) s + ki)`` is found where it falls to 1/sqrt(2);
    for the pole-cancelling gains of :func:`current_loop_gains` it is ``kp / (2 pi L0)``.
    """
    l0, r = params.nominal_inductance, params.resistance
    kp, ki = gains.kp, gains.ki

    def mag2(w: float) -> float:
        num = kp**2 * w**2 + ki**2
        den = (ki - l0 * w**2) ** 2 + ((r + kp) * w) ** 2
        return num / den

    lo, hi = 1e-9, 1.0
    while mag2(hi) > 0.5:
        hi *= 2.0
        if hi > 1e12:
            raise ValueError(f"gains={gains!r} is invalid: allowed are gains with a finite "
                             "bandwidth (kp, ki >= 0, not both zero)")
    for _ in range(200):  # bisection on |T(jw)|^2 = 1/2 (monotone above the peak)
        mid = 0.5 * (lo + hi)
        if mag2(mid) > 0.5:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) / (2.0 * math.pi)


@njit(**VECTOR_NJIT_OPTIONS)
def predict_gap(gap, gap_rate, gap_acc, dt):
    """Gap [m] at ``t + dt`` from the gap, its rate and acceleration at ``t`` (Taylor)."""
    return gap + dt * gap_rate + 0.5 * dt * dt * gap_acc


@njit(**VECTOR_NJIT_OPTIONS)
def coil_current(op, state, gap):
    """Coil current i = lambda / L(g) [A]."""
    return state.flux * _inverse_inductance(op.inductance_coefficient, op.leakage, gap)


@njit(**VECTOR_NJIT_OPTIONS)
def coil_force(op, state, gap):
    """Magnet attraction [N] at the state's flux linkage and ``gap`` [m].

    ``k (i / g)^2`` with ``i / g = lambda / (c + L_sigma g)`` (one division; without
    leakage the force at fixed flux does not depend on the gap).
    """
    r = state.flux / (op.inductance_coefficient + op.leakage * gap)
    return op.force_constant * r * r


@njit(**VECTOR_NJIT_OPTIONS)
def coil_step(op, state, gap, gap_next, voltage):
    """One trapezoidal step of the coil with the voltage held; returns ``(state, applied)``.

    :func:`coil_advance` with one substep, in voltage mode.

    Parameters
    ----------
    op : CoilOperator
    state : CoilState
        At the start of the step.
    gap, gap_next : float
        Gap [m] at the start and at the end of the step; the resistive term takes their
        mean (module docstring).
    voltage : float
        Commanded step-average coil voltage [V]; clipped to +-V_max.

    Returns
    -------
    state : CoilState
        Flux linkage at the end of the step (integral unchanged).
    applied : float
        The step-average voltage the coil actually saw [V]: the clipped command, or less
        where the chopper's current limits (0 <= i <= i_max at ``gap_next``) cut in.
    """
    st, u, _, _, _ = coil_advance(op, CurrentLoopGains(0.0, 0.0), state, gap, gap_next,
                                  voltage, 1, False)
    return st, u


@njit(**VECTOR_NJIT_OPTIONS)
def current_loop_step(op, gains, state, gap, gap_next, current_ref):
    """One step of the inner PI current loop and the coil; returns ``(state, applied, saturated)``.

    :func:`coil_advance` with one substep, in current mode: the current is measured at the
    start of the step, ``e = i_ref - lambda / L(g)``; the integral advances ``I += h e`` and
    ``u = kp e + ki I`` is clipped to +-V_max, except that while the output is saturated and
    ``e`` would drive it further, ``I`` holds (conditional integration, the anti-windup).
    ``saturated`` is True when the command hit the voltage limit.
    """
    st, u, _, _, sat = coil_advance(op, gains, state, gap, gap_next, current_ref, 1, True)
    return st, u, sat > 0.0


@njit(**VECTOR_NJIT_OPTIONS)
def coil_advance(op, gains, state, gap, gap_next, command, n_sub, current_mode):
    r"""Advance one coil over one mechanical step in ``n_sub`` electrical steps of ``op.dt``.

    :func:`coil_advance_rows` for a single coil (same arithmetic, bit for bit): the same
    arguments with floats for its arrays, ``state`` (a :class:`CoilState` at the start of
    the step) for ``rows`` and no ``work``.

    Returns
    -------
    state : CoilState
    voltage : float
        Mean applied coil voltage over the step [V].
    energy : float
        Electrical energy drawn [J].
    loss : float
        Resistive loss [J].
    at_limit : float
        Fraction of the substeps whose voltage command hit +-V_max [-].
    """
    rows = CoilRows(np.array([state.flux]), np.array([state.integral]), np.zeros(1),
                    np.zeros(1), np.zeros(1), np.zeros(1))
    coil_advance_rows(op, gains, rows, np.array([gap]), np.array([gap_next]),
                      np.array([command]), n_sub, current_mode, np.empty((COIL_WORK_ROWS, 1)))
    return (CoilState(rows.flux[0], rows.integral[0]), rows.voltage[0], rows.energy[0],
            rows.loss[0], rows.at_limit[0])


@njit(**VECTOR_NJIT_OPTIONS)
def coil_advance_rows(op, gains, rows, gap, gap_next, command, n_sub, current_mode, work):
    r"""Advance n coils over one mechanical step in ``n_sub`` electrical steps of ``op.dt``.

    The coil's resistive term, and with it the power and loss sums, take the gap at its
    mean over the step, :math:`\bar g = (g_k + g_{k+1})/2` (module docstring: this books
    the magnet's work exactly as the Newmark step does). The current the electronics
    measure, for the PI loop and the chopper's limits, is taken at the gap moving linearly
    from ``gap`` to ``gap_next`` across the substeps. Each substep:

    * current mode: the PI loop on ``e = i_ref - i`` (:func:`current_loop_step`), with
      conditional integration; voltage mode: the command as given;
    * the voltage clipped to +-V_max, the trapezoidal flux update, and the chopper's
      limits ``0 <= i <= i_max`` at the substep's end gap, the voltage the coil then saw
      recovered from the same trapezoidal relation (:func:`coil_step`).

    The loop over the coils runs innermost and without branches (selects), so that it
    vectorises; the module is compiled with NumPy's error model (no Python zero-division
    checks, which would stop that). Every coil's arithmetic is the scalar scheme's, operation
    for operation.

    Parameters
    ----------
    op : CoilOperator
    gains : CurrentLoopGains
        Inner PI loop (unused in voltage mode).
    rows : CoilRows
        Arrays (n,): ``flux`` [Wb] and ``integral`` [A s] are advanced in place; the step's
        mean applied ``voltage`` [V], drawn ``energy`` [J] (the sum of ``u h (i_a + i_b)/2``),
        resistive ``loss`` [J] (the sum of ``R h ((i_a + i_b)/2)^2``, the dissipation the
        trapezoidal rule books; both with ``i = lambda / L(g_bar)``) and the share of
        substeps at the voltage limit ``at_limit`` [-] are **added** to the other four.
    gap, gap_next : ndarray, shape (n,)
        Gap [m] at the start and at the end of the step.
    command : ndarray, shape (n,)
        Coil voltage [V] (``current_mode`` False) or current reference [A] (True).
    n_sub : int
        Substeps (``op.dt`` is the substep length).
    current_mode : bool
    work : ndarray, shape (COIL_WORK_ROWS, n)
        Scratch.
    """
    c, leak, h, res = op.inductance_coefficient, op.leakage, op.dt, op.resistance
    vmax, imax = op.voltage_max, op.current_max
    kp, ki = gains.kp, gains.ki
    flux, integral = rows.flux, rows.integral
    n = flux.shape[0]
    inv_lm, qs, damps, half_loss, i_meas = work[0], work[1], work[2], work[3], work[4]
    u_sum, e_sum, l_sum, n_sat = work[5], work[6], work[7], work[8]
    for i in range(n):
        il = _inverse_inductance(c, leak, 0.5 * (gap[i] + gap_next[i]))
        inv_lm[i] = il
        q = 0.5 * h * res * il
        qs[i] = q
        damps[i] = 1.0 / (1.0 + q)
        half_loss[i] = 0.25 * res * h * il * il  # R h (inv_lm / 2)^2
        i_meas[i] = flux[i] * _inverse_inductance(c, leak, gap[i])
        u_sum[i] = 0.0
        e_sum[i] = 0.0
        l_sum[i] = 0.0
        n_sat[i] = 0.0
    for j in range(n_sub):
        frac = (j + 1) / n_sub
        for i in range(n):
            g_start = gap[i]
            inv_l = _inverse_inductance(c, leak, g_start + (gap_next[i] - g_start) * frac)
            # current mode: PI with conditional integration (anti-windup); both modes are
            # computed and one selected, so that the loop has no branch
            cmd = command[i]
            e = cmd - i_meas[i]
            held = integral[i]
            moved = held + h * e
            u = kp * e + ki * moved
            high = u > vmax
            low = u < -vmax
            wind = (high & (e > 0.0)) | (low & (e < 0.0))
            integ = held if wind else moved
            integral[i] = integ if current_mode else held
            u = kp * e + ki * integ if current_mode else cmd
            sat = (high | low) if current_mode else ((cmd >= vmax) | (cmd <= -vmax))
            n_sat[i] += 1.0 if sat else 0.0
            u = vmax if u > vmax else u
            u = -vmax if u < -vmax else u
            f = flux[i]
            q = qs[i]
            carry = f * (1.0 - q)
            new = (carry + h * u) * damps[i]
            below = new < 0.0
            above = new * inv_l > imax
            cap = imax / inv_l
            limited = below | above
            new = 0.0 if below else (cap if above else new)
            seen = (new * (1.0 + q) - carry) / h  # the voltage the limited coil saw
            u = seen if limited else u
            s2 = f + new  # 2 lambda_bar
            u_sum[i] += u
            e_sum[i] += u * h * 0.5 * inv_lm[i] * s2
            l_sum[i] += half_loss[i] * s2 * s2
            flux[i] = new
            i_meas[i] = new * inv_l
    for i in range(n):
        rows.voltage[i] += u_sum[i] / n_sub
        rows.energy[i] += e_sum[i]
        rows.loss[i] += l_sum[i]
        rows.at_limit[i] += n_sat[i] / n_sub
