"""``HyperloopEMS-v0``: API checkers, start state, vector env, bad input, v0 untouched."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import hyperloop_env  # noqa: F401  (registers the envs)
from hyperloop_env.electromagnet import BASELINE_ELECTROMAGNET
from hyperloop_env.envs import HyperloopEMSEnv, HyperloopEMSVectorEnv

FAST = {"n_spans": 3}


def test_registered_spaces():
    env = gym.make("HyperloopEMS-v0")
    assert env.observation_space.shape == (82,) and env.action_space.shape == (20,)
    assert gym.make("HyperloopEMS-v0", preview=True).observation_space.shape == (102,)


def test_gymnasium_check_env():
    from gymnasium.utils.env_checker import check_env

    for mode in ("voltage", "current", "residual"):
        check_env(HyperloopEMSEnv(action_mode=mode, **FAST), skip_render_check=True)


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env

    check_env(HyperloopEMSEnv(**FAST), warn=True)


def test_start_is_the_nominal_equilibrium():
    """Smooth guideway, a = 0 (holding voltage): after one step force = static share, gap 0.

    At the start every coil carries i0 = g0 sqrt(F_st / k) and the voltage R i0 keeps the
    flux constant, so the force equals the static force to rounding (1e-12 relative; the
    flux does not move and, without leakage, the force at fixed flux ignores the gap). The
    current i = lambda g / c follows the gap the tube's yield opens (up to 1e-7 m of the
    10 mm), so the loss is R i0^2 to within 2 max|e| / g0 relative.
    """
    env = HyperloopEMSEnv(guideway="smooth", **FAST)
    _, info = env.reset(seed=0)
    f_st = env.config.static_forces
    np.testing.assert_allclose(info["coil_current_a"], env.config.nominal_currents, rtol=1e-12)
    assert abs(env.config.nominal_currents[0] - BASELINE_ELECTROMAGNET.nominal_current) < 0.3
    _, _, term, _, info = env.step(np.zeros(20, np.float32))
    np.testing.assert_allclose(info["forces_n"], f_st, rtol=1e-12)
    # the tube yields under the lead bogie as it does in Hyperloop-v0 (6 nm in the first step)
    assert np.max(np.abs(info["gap_error_m"])) < 1e-7 and not term
    # the power is the nominal loss: sum R i0^2 over the bogies, per tonne of pod
    r = BASELINE_ELECTROMAGNET.resistance
    expect = r * np.sum(env.config.nominal_currents ** 2) / (env.config.pod.total_mass / 1e3)
    rel = 2.0 * np.max(np.abs(info["gap_error_m"])) / env.config.nominal_gap
    assert info["coil_power_w_per_t"] == pytest.approx(expect, rel=rel)
    assert info["voltage_limit_share"] == 0.0


def test_open_loop_is_unstable_and_ends_with_a_reason():
    """Holding the nominal current (no feedback) the negative stiffness wins within 0.2 s."""
    env = HyperloopEMSEnv(action_mode="current", **FAST)
    env.reset(seed=1)
    for _ in range(200):
        obs, r, term, _, info = env.step(np.zeros(20, np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        if term:
            break
    assert term and info["termination_reason"] in ("magnet_contact", "loss_of_lift")


def test_residual_zero_action_holds_the_pod():
    """The in-kernel cascade (base PID -> inverse force law -> PI loop) crosses the tube."""
    env = HyperloopEMSEnv(action_mode="residual", **FAST)
    env.reset(seed=2)
    steps = 0
    while True:
        _, _, term, trunc, info = env.step(np.zeros(20, np.float32))
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and info["truncation_reason"] == "left_tube"
    assert 0.0 < info["coil_power_w_per_t"] < 5e3


def _zero_residual_episode(seed, **kwargs):
    env = HyperloopEMSEnv(action_mode="residual", **kwargs)
    env.reset(seed=seed)
    steps = 0
    while True:
        _, _, term, trunc, info = env.step(np.zeros(20, np.float32))
        steps += 1
        if term or trunc:
            return steps, term, info


def test_residual_mode_base_pid_is_slew_limited():
    """The residual mode's default base PID is the cascade's: Table 4.1, kd capped by the coil.

    Per bogie kd = force_slew_rate / 60 m/s^2 = 11,739 N s/m (Table 4.1: 24,248), kp and ki
    unchanged; with a stiff supply (1 kV) no cap. With zero residual it crosses the
    benchmark's 45 spans on seed 2075, which the uncapped Table 4.1 PID loses (loss of lift
    after 2,105 steps; docs/EMS.md section 7.1).
    """
    from hyperloop_env.electromagnet import DESIGN_BOGIE_ACC
    from hyperloop_env.params import TABLE_4_1

    cfg = HyperloopEMSEnv(action_mode="residual", n_spans=2).config
    kp, ki, kd = cfg.base_pid_gains.per_bogie(20)
    assert kd == pytest.approx(BASELINE_ELECTROMAGNET.force_slew_rate / DESIGN_BOGIE_ACC)
    assert kd < 0.5 * TABLE_4_1.per_bogie(20)[2]
    assert (kp, ki) == TABLE_4_1.per_bogie(20)[:2]
    stiff = HyperloopEMSEnv(n_spans=2, voltage_max=1000.0).config
    assert stiff.base_pid_gains == TABLE_4_1
    # resolved from the config as it is: replacing the magnet re-derives the cap
    em = dataclasses.replace(cfg.electromagnet, voltage_max=1000.0)
    assert dataclasses.replace(cfg, electromagnet=em).base_pid_gains == TABLE_4_1
    assert dataclasses.replace(stiff, electromagnet=BASELINE_ELECTROMAGNET).base_pid_gains \
        == cfg.base_pid_gains
    steps, term, info = _zero_residual_episode(2075)
    assert not term and info["truncation_reason"] == "left_tube" and steps > 5000
    steps, term, info = _zero_residual_episode(2075, base_gains=TABLE_4_1)
    assert term and info["termination_reason"] == "loss_of_lift"


def test_vector_env_matches_single_envs_step_for_step():
    seeds = [10, 11, 12]
    venv = HyperloopEMSVectorEnv(num_envs=3, action_mode="residual", **FAST)
    singles = [HyperloopEMSEnv(action_mode="residual", **FAST) for _ in seeds]
    obs_v, _ = venv.reset(seed=seeds)
    obs_s = [e.reset(seed=s)[0] for e, s in zip(singles, seeds, strict=True)]
    np.testing.assert_array_equal(obs_v, np.stack(obs_s))
    rng = np.random.default_rng(0)
    for _ in range(150):
        a = rng.uniform(-0.05, 0.05, (3, 20)).astype(np.float32)
        obs_v, rew_v, _, _, info_v = venv.step(a)
        for b, e in enumerate(singles):
            o, r, *_, info = e.step(a[b])
            np.testing.assert_array_equal(obs_v[b], o)
            assert rew_v[b] == r
            assert info_v["coil_power_w_per_t"][b] == info["coil_power_w_per_t"]


def test_same_seed_same_episode_bit_for_bit():
    a, b = HyperloopEMSEnv(**FAST), HyperloopEMSEnv(**FAST)
    oa, _ = a.reset(seed=5)
    ob, _ = b.reset(seed=5)
    act = np.full(20, 0.01, np.float32)
    for _ in range(30):
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb


@pytest.mark.parametrize("kwargs, name", [
    ({"turns": 0.0}, "turns"), ({"turns": -5.0}, "turns"), ({"pole_area": 0.0}, "pole_area"),
    ({"resistance": -1.0}, "resistance"), ({"voltage_max": 0.0}, "voltage_max"),
    ({"current_max": 20.0}, "current_max"),  # the nominal point needs 24.8 A
    ({"voltage_max": 40.0}, "voltage_max"),  # the nominal point needs R i0 = 46 V
    ({"current_bandwidth_hz": 0.0}, "current_bandwidth_hz"),
    ({"coil_substeps": 0}, "coil_substeps"),
    ({"action_mode": "direct"}, "action_mode"), ({"force_max": 3e4}, "force_max"),
    ({"obs_mode": "full"}, "obs_mode"),
])
def test_bad_parameters_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError) as err:
        HyperloopEMSEnv(**FAST, **kwargs)
    msg = str(err.value)
    assert msg.startswith(f"{name}=") and "\n" not in msg


def test_unknown_keyword_names_the_env():
    with pytest.raises(TypeError, match="HyperloopEMS-v0"):
        HyperloopEMSEnv(coil_turns=3)


def test_pickle_roundtrip_continues_identically():
    """The compiled entry points are resolved again on unpickling (coils included)."""
    import pickle

    env = HyperloopEMSEnv(action_mode="residual", **FAST)
    env.reset(seed=4)
    act = np.full(20, 0.02, np.float32)
    for _ in range(10):
        env.step(act)
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        oa, ra, *_, ia = env.step(act)
        ob, rb, *_, ib = twin.step(act)
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb and ia["coil_power_w_per_t"] == ib["coil_power_w_per_t"]
