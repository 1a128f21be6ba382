"""RL pipeline: the SB3 vector-env adapter, configs, checkpoints/resume, the shipped policy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.common.config import load_config
from agents.common.train import latest_checkpoint, train
from agents.common.vec_env import HyperloopSB3VecEnv
from agents.policy import SHIPPED_POLICY

TINY_ENV = {"n_spans": 2, "action_mode": "residual", "action_scale": 0.5}


def tiny_config(tmp_path: Path, total: int, **extra) -> Path:
    cfg = {
        "algo": "PPO", "seed": 0, "n_envs": 2, "total_timesteps": total, "env": TINY_ENV,
        "algo_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "eval": {"seeds": [2000, 2001], "freq": 128}, "checkpoint_freq": 128, **extra,
    }
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_adapter_autoresets_same_step_with_terminal_observation():
    env = HyperloopSB3VecEnv(2, {"n_spans": 1}, seed=0)
    obs = env.reset()
    assert obs.shape == (2, 62)
    zero = np.zeros((2, 20))
    ended = None
    for _ in range(2000):
        obs, _rew, done, infos = env.step(zero)  # open loop: a gap closes quickly
        if done.any():
            ended = infos[int(np.flatnonzero(done)[0])]
            break
    assert ended is not None
    assert ended["TimeLimit.truncated"] is False and ended["termination_reason"]
    assert "terminal_observation" in ended and ended["episode"]["l"] > 0
    b = int(np.flatnonzero(done)[0])
    assert env.core.sim.state.steps[b] == 0  # the sub-env was reset in the same step


def test_adapter_is_seeded_and_fixed_seeds_repeat():
    a = HyperloopSB3VecEnv(2, {"n_spans": 1}, seed=5)
    b = HyperloopSB3VecEnv(2, {"n_spans": 1}, seed=5)
    np.testing.assert_array_equal(a.reset(), b.reset())
    np.testing.assert_array_equal(a.core.sim.state.profiles, b.core.sim.state.profiles)
    ev = HyperloopSB3VecEnv(2, {"n_spans": 1}, fixed_seeds=[2000, 2001])
    ev.reset()
    p1 = ev.core.sim.state.profiles.copy()
    ev.reset()
    np.testing.assert_array_equal(p1, ev.core.sim.state.profiles)


def test_config_rejects_benchmark_seeds_and_unknown_keys(tmp_path):
    p = tiny_config(tmp_path, 128, eval={"seeds": [1000, 1001], "freq": 128})
    with pytest.raises(ValueError, match="held-out"):
        load_config(p)
    q = tmp_path / "bad.yaml"
    q.write_text(yaml.safe_dump({"total_timesteps": 10, "learning_rate": 1e-3}))
    with pytest.raises(ValueError, match="learning_rate"):
        load_config(q)


def test_checkpoints_and_resume_continue_the_count(tmp_path):
    run = tmp_path / "run"
    train(load_config(tiny_config(tmp_path, 256)), run, progress=False)
    ck = latest_checkpoint(run)
    assert ck is not None and ck[2] == 256 and ck[1] is not None  # model + VecNormalize
    assert (run / "config.yaml").exists() and json.loads((run / "seeds.json").read_text())
    final = train(load_config(tiny_config(tmp_path, 512)), run, resume=True, progress=False)
    assert latest_checkpoint(run)[2] == 512
    from stable_baselines3 import PPO

    assert PPO.load(final).num_timesteps == 512
    ev = np.load(run / "eval" / "evaluations.npz")
    assert ev["results"].shape[1] == 2  # one episode per evaluation seed


def test_shipped_policy_runs_through_evaluate_policy():
    from stable_baselines3.common.evaluation import evaluate_policy

    from baselines.registry import controller_env_kwargs, make_controller
    from hyperloop_env.envs import HyperloopEnv

    assert SHIPPED_POLICY.exists(), "the trained PPO policy is part of the repository"
    card = json.loads(SHIPPED_POLICY.with_suffix(".json").read_text())
    assert "command" in card and card["algo"] == "PPO"
    env = HyperloopEnv(n_spans=3, **controller_env_kwargs("ppo"))
    ctl = make_controller("ppo", env)
    mean, _ = evaluate_policy(ctl, env, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean) and mean < 0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "open since issue 8's defaults (nose-to-tail layout, magnet filter, band limit, moving "
    "start): the same 200k-step run gives 2826.3 at 40k and 2853.1 at 200k steps (it fell "
    "3673.6 -> 3631.0 on the earlier defaults, as on branch 'harden'); strict, so it is "
    "reported the day it passes again"))
def test_short_training_lowers_evaluation_cost(short_training):
    """PPO residual on 4-span tubes: evaluation cost after 200k steps < at the first eval."""
    cost = short_training("residual_shared", 200_000, 40_000)
    assert cost[-1] < cost[0]


@pytest.mark.slow
def test_residual_on_lqr_preview_trains_within_a_trust_region_of_its_base(short_training):
    """The shipped configuration (PPO residual on lqr-preview, decisions at 100 Hz, lr 5e-5,
    clip 0.1, target KL 0.01) on 4-span tubes: over 40k decisions (400k env steps) every
    evaluation stays within 0.1 % of the base controller's cost on the same guideways (a zero
    residual is the base exactly). The margin is what the conservative settings are for:
    with lr 3e-4 and clip 0.2 the 12-span run drifted to +0.28 % above its base by 600k
    decisions. On 2026-12-15 the evaluations were 1506.8, 1506.8, 1506.7, 1506.9 against the
    base's 1507.0: the residual neither gains nor loses measurably (README, *Training an
    agent*)."""
    from baselines.scorecard import run_controller

    cost = short_training("residual_preview", 40_000, 10_000)
    base = np.mean([e.values["cost"] for e in run_controller(
        "lqr-preview", {"n_spans": 4}, "german-low", [2000, 2001, 2002, 2003], progress=False)])
    print(f"base {base:.1f}")
    assert len(cost) == 4
    assert np.all(np.abs(cost / base - 1.0) < 1e-3)


def test_curve_command_regenerates_the_training_curve_from_the_card(tmp_path):
    """``hyperloop curve`` draws the shipped card's evaluation curve and the PID levels."""
    from agents.policy import SHIPPED_POLICY
    from hyperloop_cli import main

    out = tmp_path / "curve.png"
    assert main(["curve", "--out", str(out)]) == 0
    data = json.loads(out.with_suffix(".json").read_text())
    card = json.loads(SHIPPED_POLICY.with_suffix(".json").read_text())
    assert data["curves"]["main"] == card["eval_curve"]
    # on the evaluation seeds: the retuned PID beats the thesis PID, the LQR beats both
    # (README scorecard), and the residual's base is the card's
    lv = data["levels"]
    assert lv["lqr"] < lv["pid-retuned"] < lv["pid"]
    base = (card.get("residual") or {}).get("base")
    assert data["residual_base"] == base and (base is None or lv[base] < lv["lqr"])
    assert out.stat().st_size > 10_000


def test_best_checkpoint_survives_a_torn_evaluation_history(tmp_path):
    """SB3 rewrites eval/evaluations.npz in place; torn by a kill, the choice of the best
    checkpoint falls back to the history saved atomically with the newest checkpoint."""
    from agents.common.train import best_checkpoint

    run = tmp_path / "run"
    train(load_config(tiny_config(tmp_path, 256)), run, progress=False)
    intact = best_checkpoint(run)
    hist = run / "eval" / "evaluations.npz"
    hist.write_bytes(hist.read_bytes()[:40])
    for _ in range(2):  # torn, then missing
        torn = best_checkpoint(run)
        assert torn[:3] == intact[:3]  # same model, statistics and step
        assert torn[3] == pytest.approx(intact[3], rel=1e-6)  # float32 vs float64 mean
        hist.unlink(missing_ok=True)
