"""``hyperloop benchmark``: JSON shape, resume, tidy CSV, and policies through the registry."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pytest

from baselines.registry import make_controller
from baselines.scorecard import episode_metrics, run_scorecard
from hyperloop_cli import main
from hyperloop_cli.benchmark import parse_seeds

SHORT = ["--spans", "6", "--no-progress"]


def test_seed_parser():
    assert parse_seeds("1000-1003,7") == [1000, 1001, 1002, 1003, 7]
    with pytest.raises(argparse.ArgumentTypeError, match="range 5-1 is empty"):
        parse_seeds("5-1")


def test_benchmark_json_shape_and_outputs(tmp_path, capsys):
    rc = main(["benchmark", "--controllers", "pid,pid-retuned", "--seeds", "1000-1002",
               "--out", str(tmp_path), "--json", "--no-bound", *SHORT])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"controllers", "seeds"} and out["seeds"] == [1000, 1001, 1002]
    for name in ("pid", "pid-retuned"):
        m = out["controllers"][name]
        for key in ("airgap_rms_mm", "airgap_max_mm", "body_acc_rms", "body_acc_max",
                    "body_acc_wk_rms", "comfort_class", "sperling_wz", "force_rms_over_static_n",
                    "force_peak_over_static", "force_limit_fraction", "terminations", "cost",
                    "cost_ci95", "smooth_cost"):
            assert key in m, key
        assert m["terminations"] == 0 and m["n_seeds"] == 3
    # the Table 2.4 PID holds the gap tighter than the retuned one (thesis 4.3.3)
    assert (
        out["controllers"]["pid"]["airgap_rms_mm"]
        < out["controllers"]["pid-retuned"]["airgap_rms_mm"]
    )
    rows = list(csv.DictReader((tmp_path / "scorecard_episodes.csv").open()))
    assert len(rows) == 2 * (1 + 3)  # (smooth + 3 seeds) per controller, one row each
    # (the bound rows: tests/test_scorecard_bound.py)
    assert (tmp_path / "scorecard.png").stat().st_size > 10_000


def test_benchmark_resumes_without_recomputing(tmp_path):
    env_kwargs = {"n_spans": 4}
    eps1, _s1 = run_scorecard(["pid-retuned"], [1000, 1001], env_kwargs, tmp_path, progress=False)
    log = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(log) == 3
    # a second run with one more seed computes only that seed, and agrees on the others
    eps2, _s2 = run_scorecard(["pid-retuned"], [1000, 1001, 1002], env_kwargs, tmp_path,
                             progress=False)
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 4
    v1 = {e.seed: e.values["cost"] for e in eps1}
    v2 = {e.seed: e.values["cost"] for e in eps2}
    assert v1[1000] == v2[1000] and v1[1001] == v2[1001] and 1002 in v2


def test_episode_metrics_on_known_signals():
    T, n = 2000, 4
    dt = 1e-3
    gap = np.full((T, n), 1e-3)
    fs = np.full(n, 1e4)
    forces = np.tile(fs, (T, 1))
    forces[:100, 0] = 0.0  # 100 of 8000 entries at the lower limit
    t = np.arange(T) * dt
    acc = 0.5 * np.sin(2 * np.pi * 4.0 * t)
    costs = np.ones((T, 3))
    m = episode_metrics(gap, forces, acc, costs, dt, fs, 3e4, False, None)
    assert m["airgap_rms_mm"] == pytest.approx(1.0)
    assert m["body_acc_rms"] == pytest.approx(0.5 / np.sqrt(2), rel=1e-3)
    assert m["force_limit_fraction"] == pytest.approx(100 / 8000)
    assert m["cost"] == pytest.approx(3 * T)
    assert m["force_peak_over_static"] == pytest.approx(1.0)


def test_sb3_policy_file_plugs_in(tmp_path):
    """A saved SB3 PPO (untrained) loads by path and drives the env through the registry."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy

    from agents.common.vec_env import HyperloopSB3VecEnv
    from hyperloop_env.envs import HyperloopEnv

    venv = HyperloopSB3VecEnv(2, {"n_spans": 3, "action_mode": "residual", "action_scale": 0.5})
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, seed=0,
                policy_kwargs={"log_std_init": -3.0})
    path = tmp_path / "tiny.zip"
    model.save(path)
    (tmp_path / "tiny.json").write_text(json.dumps(
        {"algo": "PPO", "policy": "MlpPolicy", "policy_kwargs": {"log_std_init": -3.0},
         "obs_normalized": False, "env_kwargs": {"action_mode": "residual", "action_scale": 0.5}}))
    env = HyperloopEnv(n_spans=3, action_mode="residual", action_scale=0.5)
    ctl = make_controller(str(path), env)
    mean, _std = evaluate_policy(ctl, env, n_eval_episodes=1, deterministic=True)
    assert np.isfinite(mean) and mean < 0
    _, summary = run_scorecard([str(path)], [1000], {"n_spans": 3}, None, progress=False)
    assert summary[str(path)]["terminations"] == 0


def _episode(seed, cost, steps, terminated):
    from baselines.scorecard import Episode

    T, n = steps, 2
    vals = episode_metrics(np.full((T, n), 1e-3), np.full((T, n), 1e4), np.zeros(T),
                           np.full((T, 3), cost / (3 * T)), 1e-3, np.full(n, 1e4), 3e4,
                           terminated, "magnet_contact" if terminated else None)
    return Episode("x", "german-low", seed, vals)


def test_terminated_episodes_are_not_averaged_as_complete():
    """The termination rule (scorecard docstring): a summed cost over a set with a lost pod
    is NaN, never a mean that the shorter episode makes cheaper; cost per step is given."""
    from baselines.scorecard import aggregate, complete_mean, cost_per_step

    full = [_episode(1, 3000.0, 1000, False), _episode(2, 4000.0, 1000, False)]
    lost = [_episode(1, 3000.0, 1000, False), _episode(2, 500.0, 100, True)]  # cheap: cut short
    a_full, a_lost = aggregate(full, ["x"])["x"], aggregate(lost, ["x"])["x"]
    assert a_full["cost"] == pytest.approx(3500.0) and a_full["terminations"] == 0
    assert a_full["cost_per_step"] == pytest.approx(3.5)
    assert a_lost["terminations"] == 1
    for m in ("cost", "cost_ci95", "cost_gap", "cost_acc", "cost_effort"):
        assert np.isnan(a_lost[m]), m
    # per step the lost episode is no cheaper than it was: 5.0 per step vs 3.0
    assert a_lost["cost_per_step"] == pytest.approx(4.0)
    np.testing.assert_allclose(cost_per_step(lost), [3.0, 5.0])
    assert np.isnan(complete_mean(lost, "cost"))
    assert complete_mean(lost, "airgap_rms_mm") == pytest.approx(1.0)  # not a sum: kept
