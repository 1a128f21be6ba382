"""The levitation electromagnet (issue 12 groundwork): laws, linearisation, instability,
energy, convergence of the coil scheme, the inner current loop, chopper limits, bad input.

Each test asserts a number that a wrong model or scheme would get wrong; tolerances carry
their reasons. The figures quoted in docs/EMS.md are the ones these tests compute
(``python -m pytest tests/test_electromagnet.py -q -s`` prints them).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hyperloop_env.electromagnet import (
    BASELINE_ELECTROMAGNET as EM,
)
from hyperloop_env.electromagnet import (
    MU0,
    ElectromagnetParams,
    coenergy,
    current_for_force,
    current_from_flux,
    flux_linkage,
    force,
    linear_model,
    magnetic_energy,
)
from hyperloop_env.electromagnet_step import (
    COIL_WORK_ROWS,
    CoilRows,
    CoilState,
    coil_advance,
    coil_advance_rows,
    coil_current,
    coil_operator,
    coil_step,
    current_loop_bandwidth_hz,
    current_loop_gains,
    current_loop_step,
)
from hyperloop_env.ems_rig import energy_balance, log_growth_rate, run_rig
from hyperloop_env.params import BASELINE_POD
from hyperloop_env.validation import ParameterError

M_BOGIE = BASELINE_POD.bogie_mass
K_SUSP = BASELINE_POD.bogie_stiffness
C_SUSP = BASELINE_POD.bogie_damping
G0 = EM.nominal_gap
I0 = EM.nominal_current


# ------------------------------------------------------------------ parameters and laws
def test_baseline_meets_the_issue_constraints():
    """F0 = pod weight / n (10,300.5 N), g0 = 10 mm, B0 within 1 % of 1 T, length = pitch."""
    assert EM.nominal_force == pytest.approx(BASELINE_POD.total_mass * 9.81 / 20, rel=1e-12)
    assert EM.nominal_force == pytest.approx(BASELINE_POD.static_magnet_forces[0], rel=1e-12)
    assert EM.nominal_gap == 0.010
    assert abs(EM.nominal_flux_density - 1.0) < 0.01
    # B0 from the circuit (mu0 N i0 / 2 g0) equals the Maxwell-stress value sqrt(mu0 F0 / A)
    assert EM.nominal_flux_density == pytest.approx(
        math.sqrt(MU0 * EM.nominal_force / EM.pole_area), rel=1e-12)
    assert EM.magnet_length == pytest.approx(BASELINE_POD.length / BASELINE_POD.n_bogies)
    assert EM.nominal_current < EM.current_max and EM.nominal_voltage < EM.voltage_max


def test_closed_forms_of_the_baseline():
    """The numbers quoted in the docstring and docs/EMS.md (rounding there: 4 digits)."""
    assert EM.force_constant == pytest.approx(MU0 * 640**2 * 0.013 / 4, rel=1e-12)
    assert EM.nominal_current == pytest.approx(24.814, rel=1e-4)
    assert EM.nominal_inductance == pytest.approx(0.33457, rel=1e-4)
    assert EM.time_constant == pytest.approx(0.17987, rel=1e-4)
    assert EM.negative_stiffness == pytest.approx(2.0601e6, rel=1e-4)
    assert EM.current_gain == pytest.approx(830.21, rel=1e-4)


def test_force_is_the_gap_derivative_of_the_coenergy_and_the_flux_law_inverts():
    """F = -dW'/dg|_i (central differences, 1e-8 relative) and i(lambda(i)) = i, with leakage.

    The leakage inductance stores energy but must not change the force; W(lambda) = W'(i)
    for a linear circuit.
    """
    em = dataclasses.replace(EM, leakage_inductance=0.05)
    for i, g in [(I0, G0), (40.0, 0.007), (12.0, 0.02)]:
        h = 1e-6 * g
        fd = -(coenergy(em, i, g + h) - coenergy(em, i, g - h)) / (2 * h)
        assert fd == pytest.approx(force(em, i, g), rel=1e-8)
        lam = flux_linkage(em, i, g)
        assert current_from_flux(em, lam, g) == pytest.approx(i, rel=1e-14)
        assert magnetic_energy(em, lam, g) == pytest.approx(coenergy(em, i, g), rel=1e-14)
        assert current_for_force(em, force(em, i, g), g) == pytest.approx(i, rel=1e-14)
    assert current_for_force(EM, -5.0, G0) == 0.0  # a magnet cannot push


def test_linearisation_central_differences_match_closed_forms():
    """k_s = 2 F0 / g0 and k_i = 2 F0 / i0 from central differences, to 1e-6 relative.

    Step size: for F ~ g^-2 the central difference's truncation error is (F'''/F') h^2 / 6
    = 2 (h/g)^2 and its round-off about eps g / (2 h); h = 1e-5 g0 makes both < 1e-10. For
    F ~ i^2 the central difference is exact but for round-off eps i / h, < 1e-10 at
    h = 1e-5 i0. So 1e-6 is met with four orders of margin and only a wrong law fails it.
    """
    hg, hi = 1e-5 * G0, 1e-5 * I0
    ks_fd = -(force(EM, I0, G0 + hg) - force(EM, I0, G0 - hg)) / (2 * hg)
    ki_fd = (force(EM, I0 + hi, G0) - force(EM, I0 - hi, G0)) / (2 * hi)
    err_ks = abs(ks_fd / EM.negative_stiffness - 1)
    err_ki = abs(ki_fd / EM.current_gain - 1)
    print(f"\nFD vs closed form: k_s {err_ks:.2e}, k_i {err_ki:.2e}")
    assert err_ks < 1e-6 and err_ki < 1e-6


# ------------------------------------------------------------------ open-loop instability
@pytest.mark.parametrize("stiffness, damping", [(K_SUSP, C_SUSP), (0.0, 0.0)],
                         ids=["bogie+suspension", "free-bogie"])
def test_open_loop_growth_rate_matches_the_unstable_pole(stiffness, damping):
    """Nominal voltage held, gap 1 nm wide: the gap error grows at the linear model's pole.

    Predicted: the largest real eigenvalue of :func:`linear_model` (bogie mass, k_s,
    suspension, coil L0 and R). Measured: least-squares slope of ln|e| while 1e-7 m <= |e|
    <= 1e-5 m, after the stable modes (>= 25/s) have decayed by e^-4 and before the
    amplitude (<= 0.1 % of g0) makes the nonlinearity felt. Required within 2 % (issue);
    the scheme's own error in a growth rate s is about (s dt)^2 / 12 < 1e-4 at dt = 1 ms.
    """
    a, _ = linear_model(EM, M_BOGIE, stiffness, damping)
    pole = float(np.max(np.linalg.eigvals(a).real))
    res = run_rig(EM, M_BOGIE, stiffness, damping, 1e-3, 800,
                  lambda t, g, gd, i: EM.nominal_voltage, gap0=G0 + 1e-9)
    assert res.status == "ok"
    rate = log_growth_rate(res.t, res.gap - G0, 1e-7, 1e-5)
    print(f"\ngrowth rate measured {rate:.5f} 1/s, predicted {pole:.5f} 1/s, "
          f"error {(rate - pole) / pole:.2e}")
    assert rate == pytest.approx(pole, rel=0.02)
    assert rate == pytest.approx(pole, rel=1e-3)  # what the scheme actually achieves


def test_unstable_pole_has_the_ideal_actuator_and_rigid_coil_limits():
    """As R/L0 -> 0 (flux held) the magnet has no negative stiffness; as R/L0 -> inf
    (current held) the pole tends to sqrt((k_s - k)/m) - a property of the linear model."""
    def pole(resistance):
        em = dataclasses.replace(EM, resistance=resistance, voltage_max=1e9)
        a, _ = linear_model(em, M_BOGIE)
        return float(np.max(np.linalg.eigvals(a).real))
    assert pole(1e6) == pytest.approx(math.sqrt(EM.negative_stiffness / M_BOGIE), rel=1e-3)
    assert pole(1e-12) < 1e-2  # constant flux: force independent of gap, neutrally stable


# ------------------------------------------------------------------ energy
def _cascade_run(dt, n_sub):
    """A 1 s closed-loop run: PD gap loop -> inverse force law -> 100 Hz PI current loop.

    The gap reference swings +-2 mm at 3 Hz, so magnetic energy and mechanical work change
    sign and size through the run. PD gains place the mechanical poles at 10 Hz, zeta 0.7.
    """
    wn, zeta = 2 * math.pi * 10.0, 0.7
    kp = M_BOGIE * wn**2 + EM.negative_stiffness - K_SUSP
    kd = max(2 * zeta * wn * M_BOGIE - C_SUSP, 0.0)

    def controller(t, g, gd, i):
        g_ref = G0 + 0.002 * math.sin(2 * math.pi * 3.0 * t)
        return float(current_for_force(EM, EM.nominal_force + kp * (g - g_ref) + kd * gd, g))

    return run_rig(EM, M_BOGIE, K_SUSP, C_SUSP, dt, round(1.0 / dt), controller,
                   n_sub=n_sub, gains=current_loop_gains(EM, 100.0))


def test_energy_balance_over_a_run():
    """Energy in = R i^2 losses + change of magnetic energy + magnet's mechanical work.

    The scheme books the magnet's work as the Newmark step does (docs/EMS.md section 3), so
    the residual is, to rounding, the force change times the error of the gap prediction,
    -sum (F_k+1 - F_k)/2 (g_k+1 - g*_k+1) (checked to 1e-9 of the input: sums of 1,000
    terms of ~1 J). That is of third order in dt (the Taylor predictor's error is
    O(dt^3) and the force change O(dt)): the residual falls more than 6x when dt halves
    (measured 9.5x). Within 0.5 % of the energy drawn (the issue's criterion) and of the
    energy the magnet exchanges with the mechanics (sum |F dg| + |dW|, about 250 J;
    dropping the net work, 10.5 J, would leave 4 % of it): measured 6e-8 of the input.
    """
    res = [_cascade_run(1e-3, 10), _cascade_run(5e-4, 5)]
    bal = [energy_balance(r) for r in res]
    for r, b in zip(res, bal, strict=True):
        assert r.status == "ok"
        exchange = b["mechanical_work_abs"] + abs(b["delta_magnetic"])
        assert abs(b["residual"] - b["prediction"]) < 1e-9 * b["energy_in"]
        assert abs(b["residual"]) < 0.005 * b["energy_in"]
        assert abs(b["residual"]) < 0.005 * exchange
        assert exchange > 0.1 * b["energy_in"]  # the run really exchanges energy
    ratio = bal[0]["residual"] / bal[1]["residual"]
    b = bal[0]
    print(f"\nenergy (dt 1 ms): in {b['energy_in']:.3f} J, loss {b['loss']:.3f} J, "
          f"dW {b['delta_magnetic']:.3f} J, work {b['mechanical_work']:.3f} J, "
          f"residual {b['residual']:.2e} J = {b['residual'] / b['energy_in']:.2e} of input "
          f"(prediction term {b['prediction']:.2e} J); residual ratio dt -> dt/2: {ratio:.2f}")
    assert ratio > 6.0


# ------------------------------------------------------------------ order of the scheme
def _u(t):
    return EM.nominal_voltage * (1.0 + 0.3 * np.sin(2 * np.pi * 10.0 * t))


def test_coil_step_is_second_order_for_a_prescribed_gap():
    """Coil alone, gap and voltage prescribed: the trapezoidal step's error ratio is 4.

    Reference: DOP853 at rtol 1e-13. Gap g0 (1 + 0.3 sin 2 pi 5 t), voltage u0 (1 + 0.3
    sin 2 pi 10 t) passed as its step midpoint value, 0.1 s. Ratios within 3 % of 4 once
    asymptotic (the next term is O(dt^2) smaller).
    """
    def gap(t):
        return G0 * (1.0 + 0.3 * np.sin(2 * np.pi * 5.0 * t))

    t_end = 0.1
    ref = solve_ivp(lambda t, y: [_u(t) - EM.resistance * current_from_flux(EM, y[0], gap(t))],
                    (0, t_end), [EM.nominal_flux_linkage], method="DOP853", rtol=1e-13,
                    atol=1e-15).y[0, -1]
    errs = []
    for n in (50, 100, 200, 400):
        dt = t_end / n
        op = coil_operator(EM, dt)
        s = CoilState(EM.nominal_flux_linkage, 0.0)
        for j in range(n):
            s, _ = coil_step(op, s, gap(j * dt), gap((j + 1) * dt), _u((j + 0.5) * dt))
        errs.append(abs(s.flux - ref))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    print(f"\ncoil-only errors {np.array(errs)}, ratios {ratios}")
    assert np.all(np.abs(ratios - 4.0) < 0.12)


@pytest.mark.parametrize("n_sub", [1, 4])
def test_coupled_staggered_step_is_second_order(n_sub):
    """Magnet + bogie + suspension, open loop, voltage prescribed: global order 2 in dt.

    Against DOP853 (rtol 1e-12) of the continuous equations over 0.1 s, in which the gap
    moves 6.5 mm (strongly nonlinear). Error ratios on halving dt (n = 100 ... 800 steps)
    within 5 % of 4, for the gap and the flux linkage, with one or four coil substeps.
    """
    t_end = 0.1

    def rhs(t, y):
        z, v, lam = y
        i = current_from_flux(EM, lam, G0 + z)
        return [v, (EM.nominal_force - force(EM, i, G0 + z) - C_SUSP * v - K_SUSP * z) / M_BOGIE,
                _u(t) - EM.resistance * i]

    ref = solve_ivp(rhs, (0, t_end), [0.0, 0.0, EM.nominal_flux_linkage], method="DOP853",
                    rtol=1e-12, atol=1e-15).y[:, -1]
    errs = []
    for n in (100, 200, 400, 800):
        dt = t_end / n
        r = run_rig(EM, M_BOGIE, K_SUSP, C_SUSP, dt, n,
                    lambda t, g, gd, i, dt=dt: float(_u(t + dt / 2)), n_sub=n_sub)
        errs.append([abs(r.gap[-1] - G0 - ref[0]), abs(r.flux[-1] - ref[2])])
    errs = np.array(errs)
    ratios = errs[:-1] / errs[1:]
    print(f"\ncoupled (n_sub={n_sub}) gap errors {errs[:, 0]}, ratios {ratios[:, 0]}; "
          f"flux ratios {ratios[:, 1]}")
    assert abs(ref[0]) > 5e-3  # the run is far from linear
    assert np.all(np.abs(ratios - 4.0) < 0.2)


# ------------------------------------------------------------------ inner current loop
def _step_response(bandwidth_hz, h, delta_i, t_end):
    gains = current_loop_gains(EM, bandwidth_hz)
    op = coil_operator(EM, h)
    s = CoilState(EM.nominal_flux_linkage, EM.resistance * I0 / gains.ki)  # at rest at i0
    n = round(t_end / h)
    cur, n_sat = np.empty(n + 1), 0
    cur[0] = I0
    for j in range(n):
        s, _, sat = current_loop_step(op, gains, s, G0, G0, I0 + delta_i)
        cur[j + 1] = coil_current(op, s, G0)
        n_sat += sat
    return np.arange(n + 1) * h, cur, n_sat


def test_current_loop_bandwidth_matches_the_design():
    """Small step (1 A, unsaturated): 63 % rise time = 1 / omega_c, omega_c = kp / L0.

    The discrete loop (PI on the error at the step start, trapezoidal coil) responds as the
    continuous first-order loop advanced by half a step, t63 = 1/omega_c - h/2, checked to
    0.1 % of 1/omega_c; the error against the continuous design is then -omega_c h / 2,
    3.1 % at 100 Hz and h = 0.1 ms, halving with h. No overshoot (first order).
    """
    for f in (50.0, 100.0):
        gains = current_loop_gains(EM, f)
        assert current_loop_bandwidth_hz(EM, gains) == pytest.approx(f, rel=1e-9)
        tau = 1.0 / (2 * math.pi * f)
        for h in (1e-4, 5e-5):
            t, cur, n_sat = _step_response(f, h, 1.0, 10 * tau)
            y = cur - I0
            j = int(np.argmax(y >= 1 - math.exp(-1)))
            t63 = t[j - 1] + (1 - math.exp(-1) - y[j - 1]) / (y[j] - y[j - 1]) * h
            print(f"\n{f:.0f} Hz, h={h:.0e}: t63 {t63 * 1e3:.5f} ms, 1/omega_c "
                  f"{tau * 1e3:.5f} ms, error {(t63 - tau) / tau:+.4f}")
            assert n_sat == 0
            assert abs(t63 - (tau - h / 2)) < 1e-3 * tau
            assert y.max() < 1.0 + 1e-4


def test_current_loop_bandwidth_formula_for_general_gains():
    """|T(j 2 pi f_bw)| = 1/sqrt(2) for non-cancelling gains too (ki 5x the cancelling one)."""
    g = current_loop_gains(EM, 80.0)
    g = g._replace(ki=5 * g.ki)
    f = current_loop_bandwidth_hz(EM, g)
    s = 2j * math.pi * f
    t = (g.kp * s + g.ki) / (EM.nominal_inductance * s**2 + (EM.resistance + g.kp) * s + g.ki)
    assert abs(t) == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_anti_windup_large_step_settles_without_overshoot():
    """i0 -> 55 A saturates the loop at +V_max; conditional integration keeps overshoot
    below 0.5 % and the 1 % settling within the voltage-limited slew time plus 5/omega_c.

    Slew time at V_max: (L0/R) ln((V_max - R i0) / (V_max - R i_99)). Without anti-windup
    the same step overshoots by about 9 % and takes about 0.45 s to settle.
    """
    f, h, target = 100.0, 1e-4, 55.0
    t, cur, n_sat = _step_response(f, h, target - I0, 0.3)
    d = target - I0
    i99 = target - 0.01 * d
    t_slew = EM.time_constant * math.log((EM.voltage_max - EM.resistance * I0)
                                         / (EM.voltage_max - EM.resistance * i99))
    outside = np.nonzero(np.abs(cur - target) > 0.01 * d)[0]
    t_settle = t[outside[-1] + 1]
    print(f"\nlarge step: saturated {n_sat * h * 1e3:.1f} ms, "
          f"settled (1 %) {t_settle * 1e3:.1f} ms, "
          f"slew bound {t_slew * 1e3:.1f} ms, overshoot {(cur.max() - target) / d:+.4f}")
    assert n_sat * h > 0.02  # the step really saturated
    assert cur.max() < target + 0.005 * d
    assert t_settle < t_slew + 5.0 / (2 * math.pi * f)


# ------------------------------------------------------------------ chopper limits
def test_chopper_current_never_reverses_and_respects_the_limit():
    """-V_max held: the current falls to 0 and stays (cannot reverse), the applied voltage
    is then the one that holds zero current (0 V). +V_max held: it rises to i_max and stays.
    """
    op = coil_operator(EM, 1e-4)
    s = CoilState(EM.nominal_flux_linkage, 0.0)
    applied = []
    for _ in range(5000):
        s, u = coil_step(op, s, G0, G0, -1e4)
        applied.append(u)
        assert s.flux >= 0.0
    applied = np.array(applied)
    assert s.flux == 0.0 and applied.min() >= -EM.voltage_max and abs(applied[-1]) < 1e-12
    for _ in range(20000):
        s, u = coil_step(op, s, G0, G0, 1e4)
        assert coil_current(op, s, G0) <= EM.current_max * (1 + 1e-12)
    assert coil_current(op, s, G0) == pytest.approx(EM.current_max, rel=1e-12)
    assert u == pytest.approx(EM.resistance * EM.current_max, rel=1e-9)


# ------------------------------------------------------------------ a pod's coils at once
@pytest.mark.parametrize("current_mode", [True, False])
def test_a_pods_coils_advance_bit_for_bit_as_each_coil_alone(current_mode):
    """The vectorised advance of 23 coils (a vector body and a remainder) equals 23 calls of
    the single-coil form, to the last bit, in every regime of the step: the voltage limit,
    the anti-windup hold, the chopper's zero-current and current-limit cut-offs, leakage.

    Bit for bit, not to a tolerance: the vector body and the scalar remainder (which the
    single-coil form runs) must be the same sequence of IEEE operations per coil, so that an
    env's pods do not depend on where their bogies fall in the vector lanes.
    """
    em = dataclasses.replace(EM, leakage_inductance=0.02)
    n, n_sub, steps = 23, 4, 60
    op = coil_operator(em, 1e-3 / n_sub)
    gains = current_loop_gains(em, 100.0)
    rng = np.random.default_rng(5)
    gap = G0 * (1.0 + 0.4 * rng.uniform(-1, 1, (steps, n)))
    gap_next = gap * (1.0 + 0.05 * rng.uniform(-1, 1, (steps, n)))
    # each coil holds its own command, with a small ripple: from below zero current to
    # beyond the limit (current mode: windup both ways), or within and beyond +-V_max
    level = rng.uniform(-0.5, 2.5, n) * I0 if current_mode else rng.uniform(-1.6, 1.6, n)
    scale = 1.0 if current_mode else em.voltage_max
    command = (level + 0.05 * I0 * rng.standard_normal((steps, n))) * scale
    flux0 = flux_linkage(em, I0, gap[0])
    integ0 = np.full(n, em.resistance * I0 / gains.ki)
    rows = CoilRows(flux0.copy(), integ0.copy(), *(np.zeros(n) for _ in range(4)))
    work = np.empty((COIL_WORK_ROWS, n))
    records = np.zeros((steps, 4, n))
    fluxes = np.zeros((steps, n))
    for k in range(steps):
        for a in rows[2:]:
            a[:] = 0.0
        coil_advance_rows(op, gains, rows, gap[k], gap_next[k], command[k], n_sub,
                          current_mode, work)
        records[k] = rows[2:]
        fluxes[k] = rows.flux
    one = np.zeros((steps, 4, n))
    for i in range(n):
        st = CoilState(flux0[i], integ0[i])
        for k in range(steps):
            st, *rec = coil_advance(op, gains, st, gap[k, i], gap_next[k, i], command[k, i],
                                    n_sub, current_mode)
            one[k, :, i] = rec
        assert (st.flux, st.integral) == (rows.flux[i], rows.integral[i])
    np.testing.assert_array_equal(records, one)
    # the regimes were reached: the voltage limit, both cut-offs of the chopper
    current = fluxes * gap_next / (em.inductance_coefficient + em.leakage_inductance * gap_next)
    assert records[:, 3].max() == 1.0 and (fluxes == 0.0).any()
    assert np.isclose(current, em.current_max, rtol=1e-12).any()


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("field, value, words", [
    ("turns", 0, ["turns=0", "> 0"]),
    ("turns", -640.0, ["turns=-640.0", "> 0"]),
    ("pole_area", 0.0, ["pole_area=0.0", "> 0 m^2"]),
    ("resistance", -1.0, ["resistance=-1.0", "> 0 ohm"]),
    ("voltage_max", 0.0, ["voltage_max=0.0", "> 0 V"]),
    ("voltage_max", 40.0, ["voltage_max=40.0", "nominal voltage"]),
    ("current_max", 20.0, ["current_max=20.0", ">= 24.8143 A", "nominal current"]),
    ("nominal_gap", float("nan"), ["nominal_gap=nan", "> 0 m"]),
    ("leakage_inductance", -0.1, ["leakage_inductance=-0.1", ">= 0 H"]),
])
def test_bad_parameters_raise_one_clear_error(field, value, words):
    with pytest.raises(ParameterError) as info:
        dataclasses.replace(EM, **{field: value})
    msg = str(info.value)
    assert isinstance(info.value, ValueError) and "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_nominal_point_beyond_the_current_limit_is_refused_for_a_heavier_pod():
    """A nominal force 6x the baseline needs 2.45 x i0 = 60.8 A > 60 A: refused."""
    with pytest.raises(ParameterError, match=r"current_max=60\.0 is invalid"):
        ElectromagnetParams(nominal_force=6 * EM.nominal_force)
    assert ElectromagnetParams(nominal_force=5 * EM.nominal_force).nominal_current < 60.0


def test_bad_step_inputs():
    with pytest.raises(ParameterError, match=r"dt=0\.0 is invalid"):
        coil_operator(EM, 0.0)
    with pytest.raises(ParameterError, match=r"bandwidth_hz=-1\.0 is invalid"):
        current_loop_gains(EM, -1.0)
    with pytest.raises(ParameterError, match=r"mass=0\.0 is invalid"):
        linear_model(EM, 0.0)


def test_rig_run_ends_with_a_reason_when_the_gap_closes():
    """Voltage held, gap 1 um narrow: the magnet pulls the bogie to the rail; the run stops
    at the step the gap closes, with a status, and every recorded row is finite."""
    res = run_rig(EM, M_BOGIE, K_SUSP, C_SUSP, 1e-3, 2000,
                  lambda t, g, gd, i: EM.nominal_voltage, gap0=G0 - 1e-6)
    assert res.status.startswith("stopped: the gap closed")
    assert len(res.t) < 2001 and np.all(np.isfinite(res.gap)) and np.all(res.gap > 0)
    assert res.energy_in.shape == (len(res.t) - 1,)
