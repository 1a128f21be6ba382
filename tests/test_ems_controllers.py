"""``cascade`` and ``lqr-ems`` on ``HyperloopEMS-v0``; the thesis's ideal-actuator assumption."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.cascade import DESIGN_BOGIE_ACC
from baselines.ems_studies import cascade_vs_ideal, inner_loop_substeps
from baselines.registry import available, make_controller
from baselines.scorecard import format_table, run_scorecard
from hyperloop_env.envs import HyperloopEMSEnv, HyperloopEnv

SHORT = {"n_spans": 4}


def test_registry_lists_ems_controllers_for_their_env_only():
    assert available("HyperloopEMS-v0") == ["cascade", "lqr-ems"]
    assert "cascade" not in available() and "pid" in available()
    with pytest.raises(ValueError, match="controller='cascade' is invalid for Hyperloop-v0"):
        make_controller("cascade", HyperloopEnv(n_spans=2))
    with pytest.raises(ValueError, match="controller='pid' is invalid for HyperloopEMS-v0"):
        make_controller("pid", HyperloopEMSEnv(n_spans=2))
    with pytest.raises(ValueError, match="action_mode"):
        make_controller("lqr-ems", HyperloopEMSEnv(n_spans=2, action_mode="current"))


def test_cascade_converges_to_the_ideal_actuator():
    """The thesis's assumption: a stiff supply and a fast inner loop make the magnet ideal.

    Same outer PID (Table 4.1; the cascade's derivative cap, active at 330 V, is off from
    about 620 V) on the same guideways (seeds 1000, 1001, 4 spans). The
    relative distance of the scorecard metrics to the PID on ``Hyperloop-v0`` shrinks as
    V_max and the inner bandwidth grow; at 10 kV / 3 kHz it is below 1 % (what remains is
    the inner loop's 53 us lag and the error of the controller's gap extrapolation, which
    its inverse force law uses, at the profile's kinks; measured 0.11 %).
    """
    levels = [(330.0, 100.0), (1000.0, 300.0), (10000.0, 3000.0)]
    base, rows = cascade_vs_ideal(levels, [1000, 1001], SHORT)
    dist = [max(abs(r[f"rel_{k}"]) for k in ("cost", "airgap_rms_mm", "body_acc_rms"))
            for r in rows]
    print("ideal:", base, "\nmax relative distance by level:", dict(zip(levels, dist, strict=True)))
    assert all(r["terminations"] == 0 for r in rows)
    assert dist[0] > dist[1] > dist[2]
    assert dist[2] < 0.01 and dist[0] > 0.05
    assert rows[-1]["voltage_limit_share"] < rows[0]["voltage_limit_share"]


def test_inner_loop_substeps_resolve_the_bandwidth():
    assert inner_loop_substeps(100.0) == 4  # the env's default
    for f in (300.0, 1000.0, 3000.0):
        n = inner_loop_substeps(f)
        assert 2 * np.pi * f * 1e-3 / n <= 0.16 < 2 * np.pi * f * 1e-3 / (n - 1)


def test_lqr_ems_design_is_stable():
    d = make_controller("lqr-ems", HyperloopEMSEnv(action_mode="voltage", **SHORT)).design
    assert d.open_loop_poles.real.max() > 20.0  # the magnet is open-loop unstable
    assert np.abs(d.poles).max() < 1.0 and np.abs(d.est_poles).max() < 1.0
    # start gains: from the wide prior they begin far from the stationary gain (a fresh
    # filter trusts the measurements more) and approach it (within ~1 % at the end)
    dist = np.linalg.norm(d.Mf_start - d.Mf, axis=(1, 2)) / np.linalg.norm(d.Mf)
    assert 10 < len(d.Mf_start) < 400
    assert dist[0] > 0.2 and dist[-1] < 0.02 and dist[-1] < dist[len(dist) // 2] < dist[0]


def test_lqr_ems_crosses_the_tube():
    """Since issue 8 the bogies start moving with the surface; the stationary filter from rest
    lost the pod here within 66 steps, the start gains (from a wide prior) keep it."""
    env = HyperloopEMSEnv(action_mode="voltage", **SHORT)
    ctl = make_controller("lqr-ems", env)
    obs, _ = env.reset(seed=3)
    ctl.reset(1)
    while True:
        obs, _, term, trunc, _ = env.step(ctl.predict(obs)[0])
        if term or trunc:
            break
    assert trunc and not term


@pytest.mark.parametrize("name", ["cascade", "lqr-ems"])
def test_scorecard_on_the_ems_env_reports_power_and_voltage_limit(name):
    _, summary = run_scorecard([name], [1000], {"n_spans": 2}, None, progress=False,
                               env_id="HyperloopEMS-v0")
    res = summary[name]
    # levitation loss near the nominal 20 x 1,145 W / 21 t = 1.09 kW/t
    assert 0.9e3 < res["smooth_coil_power_w_per_t"] < 1.3e3
    assert 0.0 <= res["voltage_limit_share"] <= 1.0
    assert "at V_max" in format_table(summary)
    assert res["terminations"] == 0


@pytest.mark.slow
def test_short_ems_training_lowers_evaluation_cost(short_training):
    """PPO residual on the in-kernel cascade, 4-span tubes: evaluation cost falls in 200k steps."""
    cost = short_training("ems_residual", 200_000, 40_000)
    assert cost[-1] < cost[0]


def _energy_balance(dt, guideway, controller="cascade", n_spans=2):
    """Over one episode (seed 1000): (energy in, loss, change of W, magnet work) [J].

    ``controller``: ``"cascade"`` (the default, derivative capped), ``"pid-uncapped"`` (the
    cascade with the thesis PID's full derivative) or ``"lqr-ems"`` (voltage mode). The
    work is -sum (F_k + F_k+1)/2 (g_k+1 - g_k) over bogies and steps (Newmark's
    trapezoidal force), with g = g0 + e the gap (so it includes the work against the
    guideway profile that the propulsion supplies).
    """
    from baselines.cascade import CascadeController
    from hyperloop_env.electromagnet import magnetic_energy

    mode = "voltage" if controller == "lqr-ems" else "current"
    env = HyperloopEMSEnv(n_spans=n_spans, action_mode=mode, dt=dt, guideway=guideway)
    obs, _ = env.reset(seed=1000)
    if controller == "lqr-ems":
        ctl = make_controller("lqr-ems", env)
    else:
        ctl = CascadeController.from_env(
            env, design_acc=None if controller == "pid-uncapped" else DESIGN_BOGIE_ACC)
    ctl.reset(1)
    core = env.core
    st, coil = core.sim.state, core.ems_state
    g0 = env.config.nominal_gap

    def now():
        return g0 + st.gap_error[0].copy(), coil.flux[0].copy(), st.forces[0].copy()

    g, lam, f = now()
    w0 = magnetic_energy(core.magnet, lam, g).sum()
    e_in = loss = work = 0.0
    while True:
        obs, _, term, trunc, _ = env.step(ctl.predict(obs)[0])
        g1, lam, f1 = now()
        e_in += coil.energy[0].sum()
        loss += coil.loss[0].sum()
        work += float(np.sum(-0.5 * (f + f1) * (g1 - g)))
        g, f = g1, f1
        if term or trunc:
            break
    assert trunc and not term
    return e_in, loss, magnetic_energy(core.magnet, lam, g).sum() - w0, work


def test_energy_balance_over_an_episode():
    """Energy in = R i^2 loss + change of magnetic energy + the magnets' work, at dt = 1 ms.

    The coil books the magnets' work as the Newmark step does, so what is left is the force
    change times the error of the gap prediction (docs/EMS.md section 3): third order in
    dt, whatever the guideway's kinks (the prediction takes the surface at t + dt).
    Tolerance: the issue's 0.5 % of the input, for every controller. Measured (2026-12-15),
    irregular guideway (seed 1000): over the benchmark's 45 spans the default cascade
    2.96e-4 of the input (the linear gap extrapolation 2 g_k - g_k-1 of the first version
    left 6.9e-3 there), lqr-ems 5.8e-5; over 2 spans the cascade 2.9e-4, the thesis PID
    uncapped 4.2e-4. The cascade's residual over 45 spans falls 8.9x when dt halves,
    required > 6x (third order: 8x; the first version's fell 3.1x). Smooth guideway,
    cascade: 2e-5 of the input, required 5e-4.
    """
    e_in, loss, dw, work = _energy_balance(1e-3, "smooth")
    print(f"smooth: in {e_in:.2f} J = loss {loss:.2f} + dW {dw:.3f} + work {work:.3f} "
          f"+ residual {e_in - loss - dw - work:.4f}")
    assert abs(e_in - loss - dw - work) < 5e-4 * e_in
    residual = {}
    for name, n_spans, dt in (("cascade", 45, 1e-3), ("cascade", 45, 5e-4),
                              ("lqr-ems", 45, 1e-3), ("cascade", 2, 1e-3),
                              ("pid-uncapped", 2, 1e-3)):
        e_in, loss, dw, work = _energy_balance(dt, "german-low", name, n_spans)
        r = residual[name, n_spans, dt] = e_in - loss - dw - work
        print(f"irregular, {name}, {n_spans} spans, dt={dt}: in {e_in:.1f} J = loss {loss:.1f} "
              f"+ dW {dw:.2f} + work {work:.2f} + residual {r:.3f} J ({r / e_in:.2e} of the "
              "input)")
        assert abs(r) < 5e-3 * e_in
    assert abs(residual["cascade", 45, 1e-3]) > 6.0 * abs(residual["cascade", 45, 5e-4])


def test_slew_cap_of_the_cascade_derivative():
    """kd per bogie <= k_i (V_max - R i0) / L0 / a_design: 7.04e5 N/s / 60 m/s^2 at 330 V
    (0.48 x Table 4.1's 24,248 N s/m); no cap at 1 kV, where the cascade is the thesis PID."""
    from dataclasses import replace

    from baselines.cascade import slew_limited_gains
    from hyperloop_env.electromagnet import BASELINE_ELECTROMAGNET as EM
    from hyperloop_env.params import TABLE_4_1

    assert EM.force_slew_rate == pytest.approx(
        EM.current_gain * (330.0 - EM.nominal_voltage) / EM.nominal_inductance)
    assert EM.force_slew_rate == pytest.approx(7.043e5, rel=1e-3)
    g = slew_limited_gains(TABLE_4_1, EM, 20)
    kp, ki, kd = g.per_bogie(20)
    assert kd == pytest.approx(EM.force_slew_rate / 60.0)
    assert (kp, ki) == TABLE_4_1.per_bogie(20)[:2]
    assert slew_limited_gains(TABLE_4_1, replace(EM, voltage_max=1000.0), 20) is TABLE_4_1
    with pytest.raises(ValueError, match="design_acc=0"):
        slew_limited_gains(TABLE_4_1, EM, 20, design_acc=0)


def test_lqr_ems_exact_linearisation_of_the_magnet():
    """The design current makes the true force at any gap, and b(i, g) is dF/dlambda."""
    from baselines.lqr_ems import force_rate_gain
    from hyperloop_env.electromagnet import ElectromagnetParams, flux_linkage, force

    env = HyperloopEMSEnv(action_mode="voltage", **SHORT)
    ctl = make_controller("lqr-ems", env)
    f0, i0 = env.config.static_forces, env.config.nominal_currents
    ks, ki = 2.0 * f0 / 0.01, 2.0 * f0 / i0
    rng = np.random.default_rng(0)
    e = rng.uniform(-6e-3, 6e-3, (3, ctl.n))
    i = rng.uniform(5.0, 55.0, (3, ctl.n))
    di = ctl.linear_current(e, i)
    f = force(ctl.magnet, i, 0.01 + e)
    np.testing.assert_allclose(ki * di - ks * e, f - f0, rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(ctl.linear_current(np.zeros(ctl.n), i0), 0.0, atol=1e-12)
    for em in (ctl.magnet, ElectromagnetParams(leakage_inductance=0.05)):
        g, cur, h = 0.013, 30.0, 1e-4
        lam = flux_linkage(em, cur, g)
        fd = (force(em, (lam + h) / em.inductance(g), g)
              - force(em, (lam - h) / em.inductance(g), g)) / (2 * h)
        assert force_rate_gain(em, cur, g) == pytest.approx(fd, rel=1e-8)
    assert force_rate_gain(ctl.magnet, 30.0, 0.013) == pytest.approx(30.0 / 0.013)


def _episodes(name, seeds, n_spans=45, **kw):
    from baselines.scorecard import run_controller

    return run_controller(name, {"n_spans": n_spans, **kw}, "german-low", seeds,
                          progress=False, env_id="HyperloopEMS-v0")


@pytest.mark.parametrize("name, seeds", [
    ("cascade", [2075, 2124, 3000, 3001]),  # the uncapped PID lost 2075 and 2124
    ("lqr-ems", [2001, 2013, 2019]),  # lost without the exact linearisation
])
def test_ems_controllers_finish_the_full_irregular_tube(name, seeds):
    """Both EMS controllers carry the pod through the whole 45-span benchmark tube at the
    baseline magnet on irregular guideways outside the scorecard's seeds; the guideways are
    ones the controllers lost before their fixes (docs/EMS.md section 7)."""
    eps = _episodes(name, seeds)
    print({e.seed: (e.values["steps"], round(e.values["cost"])) for e in eps})
    assert not any(e.values["terminated"] for e in eps)
    assert all(e.values["steps"] == eps[0].values["steps"] > 5000 for e in eps)


def test_lqr_ems_cost_falls_as_the_supply_grows():
    """A larger V_max never makes lqr-ems worse (its voltage weight is on the normalised
    action; docs/EMS.md section 7): 8 spans, seeds 2000-2002, 330 V -> 660 V -> 1.3 kV, each
    step at least 2 % cheaper and no pod lost."""
    costs = []
    for v in (330.0, 660.0, 1320.0):
        eps = _episodes("lqr-ems", [2000, 2001, 2002], n_spans=8, voltage_max=v)
        assert not any(e.values["terminated"] for e in eps)
        costs.append(float(np.mean([e.values["cost"] for e in eps])))
    print("lqr-ems cost at 330 / 660 / 1320 V:", [round(c) for c in costs])
    assert costs[1] < 0.98 * costs[0] and costs[2] < 0.98 * costs[1]


def test_a_lost_pod_has_no_study_cost():
    """At 100 V (2.2 x the holding voltage) the magnet is too weak: the study row counts the
    terminations and has no summed cost (the scorecard's rule), only a cost per step."""
    from baselines.ems_studies import magnet_sweep

    rows = magnet_sweep(["cascade"], [{"voltage_max": 100.0}], [2000, 2001], {"n_spans": 8})
    assert rows[0]["terminations"] == 2
    assert np.isnan(rows[0]["cost"]) and rows[0]["cost_per_step"] > 0
