r"""Time stepping of the levitation coil, consistent with the staggered Newmark step (Numba).

The coupled simulator computes the forces for :math:`t + \Delta t` from the state at
:math:`t` and then advances the pod and the tube with them (:mod:`hyperloop_env.timestep`,
thesis fig. 2.5). The magnet's electrical state slots into that order:

1. From the mechanical state at :math:`t_k` predict the gap at :math:`t_{k+1}`, :math:`g^*`
   (the rig: :func:`predict_gap`, the Taylor predictor of the Newmark state; the env:
   :func:`hyperloop_env.timestep.predict_gap_errors`, which also takes the guideway surface
   at :math:`t_{k+1}`; local error :math:`O(\Delta t^3)` for both).
2. Advance the flux linkage over :math:`(t_k, t_{k+1}]` with the command held
   (:func:`coil_advance` in ``n_sub`` substeps; :func:`coil_step`, :func:`current_loop_step`
   are its one-substep forms), the coil's resistive term at the step's mean gap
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

from numba import njit

from .electromagnet import ElectromagnetParams, inductance_law
from .validation import positive_float

__all__ = [
    "CoilOperator",
    "CoilState",
    "CurrentLoopGains",
    "coil_advance",
    "coil_current",
    "coil_force",
    "coil_operator",
    "coil_step",
    "current_loop_bandwidth_hz",
    "current_loop_gains",
    "current_loop_step",
    "predict_gap",
]

_NJIT = {"cache": True, "fastmath": False, "nogil": True}

_inductance = njit(**_NJIT)(inductance_law)


@njit(**_NJIT)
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


@njit(**_NJIT)
def _trapezoid(op, flux, q, damp, inv_l_b, voltage):
    """The trapezoidal coil step on numbers: ``q = R h / (2 L(g_m))``, ``damp = 1 / (1 + q)``.

    ``inv_l_b`` is 1/L at the step's end gap, for the chopper's current limits. Returns
    ``(flux, applied)``: see :func:`coil_step`. Only multiplications depend on ``flux``.
    """
    vmax = op.voltage_max
    u = voltage
    if u > vmax:
        u = vmax
    elif u < -vmax:
        u = -vmax
    h = op.dt
    carry = flux * (1.0 - q)
    new = (carry + h * u) * damp
    applied = u
    if new < 0.0 or new * inv_l_b > op.current_max:
        new = 0.0 if new < 0.0 else op.current_max / inv_l_b
        applied = (new * (1.0 + q) - carry) / h
    return new, applied


@njit(**_NJIT)
def _pi_command(op, gains, integral, e):
    """PI output on the current error ``e`` with conditional integration: ``(u, integral, sat)``."""
    new = integral + op.dt * e
    u = gains.kp * e + gains.ki * new
    vmax = op.voltage_max
    saturated = u > vmax or u < -vmax
    if (u > vmax and e > 0.0) or (u < -vmax and e < 0.0):
        new = integral
        u = gains.kp * e + gains.ki * new
    return u, new, saturated


@njit(**_NJIT)
def predict_gap(gap, gap_rate, gap_acc, dt):
    """Gap [m] at ``t + dt`` from the gap, its rate and acceleration at ``t`` (Taylor)."""
    return gap + dt * gap_rate + 0.5 * dt * dt * gap_acc


@njit(**_NJIT)
def coil_current(op, state, gap):
    """Coil current i = lambda / L(g) [A]."""
    return state.flux * _inverse_inductance(op.inductance_coefficient, op.leakage, gap)


@njit(**_NJIT)
def coil_force(op, state, gap):
    """Magnet attraction [N] at the state's flux linkage and ``gap`` [m].

    ``k (i / g)^2`` with ``i / g = lambda / (c + L_sigma g)`` (one division; without
    leakage the force at fixed flux does not depend on the gap).
    """
    r = state.flux / (op.inductance_coefficient + op.leakage * gap)
    return op.force_constant * r * r


@njit(**_NJIT)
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


@njit(**_NJIT)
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


@njit(**_NJIT)
def coil_advance(op, gains, state, gap, gap_next, command, n_sub, current_mode):
    r"""Advance the coil over one mechanical step in ``n_sub`` electrical steps of ``op.dt``.

    The coil's resistive term, and with it the power and loss sums, take the gap at its
    mean over the step, :math:`\bar g = (g_k + g_{k+1})/2` (module docstring: this books
    the magnet's work exactly as the Newmark step does). The current the electronics
    measure, for the PI loop and the chopper's limits, is taken at the gap moving linearly
    from ``gap`` to ``gap_next`` across the substeps. ``command`` is the coil voltage [V]
    (``current_mode`` False) or the current reference [A] of the PI loop (True).

    Returns
    -------
    state : CoilState
    voltage : float
        Mean applied coil voltage over the step [V].
    energy : float
        Electrical energy drawn [J], the sum of ``u h (i_a + i_b)/2`` over the substeps.
    loss : float
        Resistive loss [J], the sum of ``R h ((i_a + i_b)/2)^2``, the dissipation the
        trapezoidal rule books (both with ``i = lambda / L(g_bar)``).
    at_limit : float
        Fraction of the substeps whose voltage command hit +-V_max [-].
    """
    u_sum = 0.0
    energy = 0.0
    loss = 0.0
    n_sat = 0
    c, leak, h = op.inductance_coefficient, op.leakage, op.dt
    inv_lm = _inverse_inductance(c, leak, 0.5 * (gap + gap_next))
    q = 0.5 * h * op.resistance * inv_lm
    damp = 1.0 / (1.0 + q)
    half_loss = 0.25 * op.resistance * h * inv_lm * inv_lm  # R h (inv_lm / 2)^2
    flux, integral = state.flux, state.integral
    i_meas = flux * _inverse_inductance(c, leak, gap)
    for j in range(n_sub):
        inv_l = _inverse_inductance(c, leak, gap + (gap_next - gap) * ((j + 1) / n_sub))
        if current_mode:
            cmd, integral, sat = _pi_command(op, gains, integral, command - i_meas)
        else:
            cmd = command
            sat = command >= op.voltage_max or command <= -op.voltage_max
        if sat:
            n_sat += 1
        new, u = _trapezoid(op, flux, q, damp, inv_l, cmd)
        s2 = flux + new  # 2 lambda_bar
        u_sum += u
        energy += u * h * 0.5 * inv_lm * s2
        loss += half_loss * s2 * s2
        flux = new
        i_meas = flux * inv_l
    state = CoilState(flux, integral)
    return state, u_sum / n_sub, energy, loss, n_sat / n_sub
