"""Policy files load without running code, follow the algorithm on the card, fail by name.

* a crafted SB3 zip (pickle payloads in ``data`` and in ``policy.pth``) and a crafted
  ``_vecnormalize.pkl`` each try to write a marker file; the default loader writes none (the
  ``--trust-pickle`` path does run them: the payloads are real);
* the shipped PPO gives the same actions through the pickle-free loader as through SB3's
  own ``PPO.load`` + the pickled statistics it was converted from;
* SAC and TD3 policies trained and shipped by ``hyperloop train`` score in the benchmark;
* truncated or malformed files give one ``ValueError`` naming the file.
"""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

import agents  # noqa: F401  (registers the policy loader)
from agents.common.safe_load import PolicyFileError
from agents.policy import SHIPPED_POLICIES, SB3Policy
from baselines.registry import make_controller
from baselines.scorecard import run_scorecard
from hyperloop_cli import main
from hyperloop_env.envs import HyperloopEnv

ENV = {"n_spans": 2, "action_mode": "residual", "action_scale": 0.5}


class _Payload:
    """Unpickling this writes ``path`` (stands for any code an attacker would run)."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return (exec, (f"open({self.path!r}, 'w').write('ran')",))


def _tiny_ppo(tmp_path: Path) -> Path:
    from stable_baselines3 import PPO

    from agents.common.vec_env import HyperloopSB3VecEnv

    venv = HyperloopSB3VecEnv(1, ENV)
    path = tmp_path / "tiny.zip"
    PPO("MlpPolicy", venv, n_steps=32, batch_size=32, seed=0,
        policy_kwargs={"net_arch": [16]}).save(path)
    (tmp_path / "tiny.json").write_text(json.dumps(
        {"algo": "PPO", "policy": "MlpPolicy", "policy_kwargs": {"net_arch": [16]},
         "obs_normalized": False, "env_kwargs": ENV}))
    return path


def _rewrite_zip(path: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    entries.update(replace)
    with zipfile.ZipFile(path, "w") as zf:
        for n, b in entries.items():
            zf.writestr(n, b)


def _poison_data(path: Path, marker: Path) -> None:
    with zipfile.ZipFile(path) as zf:
        data = json.loads(zf.read("data"))
    blob = base64.b64encode(pickle.dumps(_Payload(marker))).decode()
    data["observation_space"][":serialized:"] = blob
    _rewrite_zip(path, {"data": json.dumps(data).encode()})


def test_malicious_zip_and_pkl_run_no_code(tmp_path):
    path = _tiny_ppo(tmp_path)
    m_data, m_pkl, m_pth = (tmp_path / f"ran_{k}" for k in ("data", "pkl", "pth"))
    _poison_data(path, m_data)
    (tmp_path / "tiny_vecnormalize.pkl").write_bytes(pickle.dumps(_Payload(m_pkl)))
    # the safe loader reads policy.pth (tensors) and the card, never data or the pkl
    rc = main(["benchmark", "--controllers", str(path), "--seeds", "1000", "--spans", "2",
               "--out", str(tmp_path / "b"), "--no-progress", "--json"])
    assert rc == 0
    assert not m_data.exists() and not m_pkl.exists()
    # a policy.pth that is a pickle payload is refused by torch's weights_only unpickler
    evil = tmp_path / "evil.zip"
    evil.write_bytes(path.read_bytes())
    (tmp_path / "evil.json").write_text((tmp_path / "tiny.json").read_text())
    _rewrite_zip(evil, {"policy.pth": pickle.dumps(_Payload(m_pth))})
    with pytest.raises(PolicyFileError, match=r"evil\.zip: policy\.pth is invalid"):
        make_controller(str(evil), HyperloopEnv(**ENV))
    assert not m_pth.exists()
    # the explicit opt-in does unpickle: the payloads are real
    with pytest.raises(PolicyFileError):
        make_controller(str(path), HyperloopEnv(**ENV), trust_pickle=True)
    assert m_data.exists()


@pytest.mark.parametrize("name", sorted(SHIPPED_POLICIES))
def test_shipped_policy_acts_as_the_pickled_original(name):
    """Same actions, bit for bit, as SB3's PPO.load with the original pickled statistics
    (those are reconstructed from the .npz here: mean, var, clip, epsilon are all it held);
    a residual policy's on top of its base controller, composed here by hand."""
    from stable_baselines3 import PPO

    from hyperloop_env.envs import HyperloopVectorEnv

    path = SHIPPED_POLICIES[name]
    card = json.loads(path.with_suffix(".json").read_text())
    env = HyperloopVectorEnv(num_envs=2, **(card["env_kwargs"] | {"n_spans": 3}))
    safe = make_controller(name, env)
    model = PPO.load(path, device="cpu")  # trusted: our own file
    with np.load(path.with_name(f"{path.stem}_obs_rms.npz")) as z:
        mean, var, clip, eps = z["mean"], z["var"], float(z["clip_obs"]), float(z["epsilon"])
    residual = card.get("residual")
    base = None if residual is None else make_controller(residual["base"], env)
    hold = 1 if residual is None else residual.get("hold", 1)
    obs, _ = env.reset(seed=[7, 8])
    for k in range(40):
        a_safe, _ = safe.predict(obs)
        z = np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip).astype(np.float32)
        if k % hold == 0:  # a residual policy decides every hold steps and holds in between
            a_pol, _ = model.predict(z, deterministic=True)
        a_ref = a_pol
        if base is not None:
            a_base, _ = base.predict(obs)
            a_ref = np.clip(a_base + np.float32(residual["scale"]) * a_pol, -1, 1)
            base.applied(a_ref)
        np.testing.assert_array_equal(a_safe, a_ref)
        obs, *_ = env.step(a_safe)


@pytest.mark.parametrize("algo", ["SAC", "TD3"])
def test_off_policy_agents_train_ship_and_score(tmp_path, algo):
    from agents.common.config import load_config
    from agents.common.train import ship, train

    cfg = {"algo": algo, "seed": 0, "n_envs": 2, "total_timesteps": 128, "env": ENV,
           "algo_kwargs": {"learning_starts": 32, "batch_size": 32, "buffer_size": 1000,
                           "policy_kwargs": {"net_arch": [32, 32]}},
           "eval": {"seeds": [2000], "freq": 64}, "checkpoint_freq": 64}
    p = tmp_path / "cfg.yaml"
    p.write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    train(load_config(p), run, progress=False)
    dest = ship(run, tmp_path / f"{algo.lower()}.zip", "test", "final")
    assert json.loads(dest.with_suffix(".json").read_text())["algo"] == algo
    _, summary = run_scorecard([str(dest)], [1000], {"n_spans": 2}, None, progress=False)
    assert np.isfinite(summary[str(dest)]["cost"])
    ctl = make_controller(str(dest), HyperloopEnv(**ENV))
    assert type(ctl._policy).__name__ == f"{algo if algo == 'SAC' else 'TD3'}Policy"


def _expect(tmp_path, path: Path, fragment: str, capsys) -> None:
    rc = main(["benchmark", "--controllers", str(path), "--seeds", "1000", "--spans", "2",
               "--out", str(tmp_path / "b"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert fragment in err[0] and "Traceback" not in err[0], err[0]


def test_bad_policy_files_name_the_file(tmp_path, capsys):
    path = _tiny_ppo(tmp_path)
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 3])  # truncated zip
    _expect(tmp_path, path, f"policy file {path}", capsys)
    path.write_bytes(good)
    with zipfile.ZipFile(path) as zf:
        pth = zf.read("policy.pth")
    _rewrite_zip(path, {"policy.pth": pth[: len(pth) // 2]})  # truncated .pth entry
    _expect(tmp_path, path, f"policy file {path}: policy.pth is invalid", capsys)
    path.write_bytes(good)
    card = tmp_path / "tiny.json"
    text = card.read_text()
    card.write_text(text[:-10])  # truncated card
    _expect(tmp_path, path, f"policy card {card} is invalid", capsys)
    card.write_text(json.dumps({**json.loads(text), "algo": "DQN"}))  # unknown algorithm
    _expect(tmp_path, path, "algo='DQN' is invalid", capsys)
    card.write_text(json.dumps({**json.loads(text), "policy_kwargs": {"net_arch": [99]}}))
    _expect(tmp_path, path, "does not match its card", capsys)
    card.write_text(text)
    stats = tmp_path / "tiny_obs_rms.npz"
    np.savez(stats, mean=np.zeros(3), var=np.ones(3), clip_obs=10.0, epsilon=1e-8)
    card.write_text(json.dumps({**json.loads(text), "obs_normalized": True}))
    _expect(tmp_path, path, f"normalisation statistics {stats} are invalid", capsys)
    stats.write_bytes(stats.read_bytes()[:50])  # truncated statistics
    _expect(tmp_path, path, f"normalisation statistics {stats} are invalid", capsys)
    card.unlink()
    _expect(tmp_path, path, f"policy card {card} is missing", capsys)
    # the opt-in path names the file too (truncated pkl, truncated data entry)
    card.write_text(text)
    (tmp_path / "tiny_vecnormalize.pkl").write_bytes(pickle.dumps({"a": 1})[:5])
    rc = main(["benchmark", "--controllers", str(path), "--trust-pickle", "--seeds", "1000",
               "--spans", "2", "--out", str(tmp_path / "b"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "tiny_vecnormalize.pkl are invalid" in err[0]
    with zipfile.ZipFile(path) as zf:
        data = zf.read("data")
    _rewrite_zip(path, {"data": data[: len(data) // 2]})
    (tmp_path / "tiny_vecnormalize.pkl").unlink()
    rc = main(["benchmark", "--controllers", str(path), "--trust-pickle", "--seeds", "1000",
               "--spans", "2", "--out", str(tmp_path / "b"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and f"policy file {path} is invalid" in err[0]
    assert isinstance(PolicyFileError("x"), ValueError)


def test_loader_reads_no_pickle_even_when_pkl_is_present(tmp_path, monkeypatch):
    """The default path never calls pickle at all (any unpickler would be a hole)."""
    path = _tiny_ppo(tmp_path)

    def refuse(*a, **k):
        raise AssertionError("pickle was called")

    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    ctl = SB3Policy.from_env(HyperloopEnv(**ENV), path)
    act, _ = ctl.predict(np.zeros(ctl._obs_dim(ctl.config), dtype=np.float32))
    assert act.shape == (20,)
