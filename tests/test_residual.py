"""Residual policies on a registry controller (agents/common/residual.py).

* a zero residual reproduces the base controller's episode bit for bit, through the SB3
  wrapper used in training;
* a residual reaches the env as ``clip(base + s r, -1, 1)``, and telling the base controller
  what was applied changes its next action (its Kalman prediction uses the applied force);
* a residual policy trained, shipped and loaded through the registry acts exactly as in the
  training wrapper (same composition, same normalisation);
* configuration errors name the key: an unknown base, sensors the base lacks, a bad scale;
* the shared-bogie actor takes the measured preview's ``P + 1`` channels per bogie.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import yaml

import agents  # noqa: F401  (registers the policy loader)
from agents.common.bogie_policy import SharedBogieExtractor, preview_channels_of
from agents.common.config import load_config
from agents.common.residual import ResidualAction, ResidualVecEnv
from agents.common.vec_env import HyperloopSB3VecEnv
from baselines.registry import make_controller

PREVIEW_ENV = {"n_spans": 1, "preview": "measured", "lookahead": 3.0}
SEEDS = [2000, 2001]


def _venv(env=PREVIEW_ENV):
    return HyperloopSB3VecEnv(len(SEEDS), env, fixed_seeds=SEEDS)


def test_zero_residual_reproduces_the_base_controller_bit_for_bit():
    wrapped = ResidualVecEnv(_venv(), "lqr-preview", 0.25)
    plain = _venv()
    ctl = make_controller("lqr-preview", plain)
    obs_w, obs_p = wrapped.reset(), plain.reset()
    ctl.reset(len(SEEDS))
    zero = np.zeros((len(SEEDS), 20), dtype=np.float32)
    starts = np.zeros(len(SEEDS), dtype=bool)
    n_done = 0
    for _ in range(400):  # 1-span episodes: through an autoreset of both rows
        act, _ = ctl.predict(obs_p, episode_start=starts)
        obs_p, r_p, starts, _ = plain.step(act)
        obs_w, r_w, d_w, _ = wrapped.step(zero)
        np.testing.assert_array_equal(obs_w, obs_p)
        np.testing.assert_array_equal(r_w, r_p)
        np.testing.assert_array_equal(d_w, starts)
        n_done += int(starts.sum())
    assert n_done >= len(SEEDS)


@pytest.mark.parametrize("base_name", ["lqr", "lqr-preview"])
def test_residual_is_added_and_the_base_is_told_what_was_applied(base_name):
    env = PREVIEW_ENV if base_name == "lqr-preview" else {"n_spans": 1}
    venv = _venv(env)
    obs = venv.reset()
    told, twin, untold = (make_controller(base_name, venv) for _ in range(3))
    res = ResidualAction(told, 0.5)
    rng = np.random.default_rng(0)
    n_moved = 0
    for _ in range(50):
        r = rng.normal(0.0, 0.5, (len(SEEDS), 20)).astype(np.float32)
        a_twin, _ = twin.predict(obs)
        a_untold, _ = untold.predict(obs)
        act = res(obs, r)
        np.testing.assert_array_equal(act, np.clip(a_twin + np.float32(0.5) * r, -1, 1))
        twin.applied(act)
        n_moved += int(not np.array_equal(a_untold, a_twin))
        obs, *_ = venv.step(act)
    # the uninformed twin predicts with its own forces, so its actions drift off
    assert n_moved >= 45


@pytest.mark.parametrize("hold", [1, 10])
def test_shipped_residual_policy_acts_as_in_training(tmp_path, hold):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.common.train import ship, train

    cfg = {"algo": "PPO", "policy": "BogieSharedPolicy", "seed": 0, "n_envs": 2,
           "total_timesteps": 256, "env": {**PREVIEW_ENV, "n_spans": 2},
           "residual": {"base": "lqr-preview", "scale": 0.25, "hold": hold},
           "algo_kwargs": {"n_steps": 64, "batch_size": 64, "n_epochs": 1,
                           "policy_kwargs": {"actor_hidden": [16], "critic_hidden": [16]}},
           "eval": {"seeds": SEEDS, "freq": 128}, "checkpoint_freq": 128}
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    train(load_config(p), run, progress=False)
    dest = ship(run, tmp_path / "res.zip", "test", "final")
    assert json.loads(dest.with_suffix(".json").read_text())["residual"] == cfg["residual"]

    # training side: the wrapper, the run's statistics, the SB3 model
    venv = _venv({**PREVIEW_ENV, "n_spans": 2})
    train_side = VecNormalize.load(str(run / "final_model_vecnormalize.pkl"),
                                   ResidualVecEnv(venv, "lqr-preview", 0.25, hold))
    train_side.training = False
    model = PPO.load(run / "final_model.zip", device="cpu")
    # evaluation side: the registry's loader on its own env
    other = _venv({**PREVIEW_ENV, "n_spans": 2})
    policy = make_controller(str(dest), other)
    z = train_side.reset()
    obs = other.reset()
    policy.reset(len(SEEDS))
    for _ in range(200 // hold):  # one training step = hold env steps of the scorecard
        r_sum = np.zeros(len(SEEDS), dtype=np.float32)
        for _ in range(hold):
            a, _ = policy.predict(obs)
            obs, r_eval, *_ = other.step(a)
            r_sum += r_eval
        res, _ = model.predict(z, deterministic=True)
        z, _, _, _ = train_side.step(res)
        np.testing.assert_array_equal(train_side.get_original_obs(), obs)
        np.testing.assert_array_equal(train_side.get_original_reward(), r_sum)


@pytest.mark.parametrize(("residual", "env", "match"), [
    ({"base": "nonesuch"}, PREVIEW_ENV, "residual.base='nonesuch' is invalid"),
    ({"base": "ppo"}, PREVIEW_ENV, "residual.base='ppo' is invalid"),
    ({"base": "lqr-preview"}, {"n_spans": 1}, "env.preview=None is invalid"),
    ({"base": "lqr-preview", "scale": 0}, PREVIEW_ENV, r"residual.scale=0 is invalid"),
    ({"base": "lqr-preview", "hold": 0}, PREVIEW_ENV, r"residual.hold=0 is invalid"),
    ({"base": "lqr-preview", "hold": 2.5}, PREVIEW_ENV, r"residual.hold=2.5 is invalid"),
    ({"base": "lqr", "scale": 0.2}, {"action_mode": "residual"}, "env.action_mode='residual'"),
    ("lqr", PREVIEW_ENV, "residual='lqr' is invalid"),
])
def test_config_errors_name_the_key(tmp_path, residual, env, match):
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump({"total_timesteps": 10, "env": env, "residual": residual}))
    with pytest.raises(ValueError, match=match):
        load_config(p)


def test_shared_actor_reads_each_bogies_measured_preview():
    n, P = 20, 77
    k = preview_channels_of("measured", P)
    assert k == P + 1 and preview_channels_of(True, P) == 1 and preview_channels_of(False, P) == 0
    ext = SharedBogieExtractor(3 * n + 2 + n * k, n, k, np.linspace(9.5, -9.5, n), (8,), (8,))
    obs = torch.zeros(1, 3 * n + 2 + n * k)
    base = ext.forward_actor(obs).reshape(n, 8)
    bumped = obs.clone()
    bumped[0, 3 * n + 2 + 4 * k + 10] = 1.0  # one preview channel of bogie 4
    out = ext.forward_actor(bumped).reshape(n, 8)
    moved = (out - base).abs().sum(dim=1)
    # bogie 4 sees it in its local channels; the others only through the pod mean (1/n)
    assert moved[4] > 3 * moved[np.r_[0:4, 5:n]].max()
    with pytest.raises(ValueError, match="allowed is"):
        SharedBogieExtractor(3 * n + 2 + n, n, k, np.zeros(n))
