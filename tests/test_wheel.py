"""The wheel is the product: build it, install it away from the checkout, use it elsewhere.

Builds the wheel from a copy of the sources, installs it with ``pip --no-deps --target``
into a temporary folder (on top of the test environment's dependencies), and runs the
installed ``hyperloop`` from another temporary folder with only that install on
``PYTHONPATH``: the modules must come from the install (``__file__`` checked), the shipped
policy and configurations must be package data, and nothing may depend on the working
directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.wheel  # selected by .ci/run (make test-wheel), not the default run

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hyperloop_env", "baselines", "agents", "hyperloop_cli")
SKIP = {".git", ".venv", "build", "out", "runs", "__pycache__", ".pytest_cache", "docs"}


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The wheel's contents installed into a temporary folder (its path)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=lambda d, names: [
        n for n in names if n in SKIP or n.endswith(".egg-info")])
    wheels = tmp / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps",
                    "-q", "-w", str(wheels), str(src)], check=True, capture_output=True)
    (whl,) = wheels.glob("hyperloop_dynamics-*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    for need in ("agents/policies/ppo_hyperloop.zip", "agents/policies/ppo_hyperloop.json",
                 "agents/policies/ppo_hyperloop_obs_rms.npz",
                 "agents/policies/ppo_hyperloop_v0.zip", "agents/policies/ppo_hyperloop_v0.json",
                 "agents/policies/ppo_hyperloop_v0_obs_rms.npz",
                 "agents/ppo/configs/residual_preview.yaml"):
        assert need in names, f"{need} missing from the wheel"
    assert not any(n.endswith(".pkl") for n in names)  # nothing to unpickle is shipped
    assert any(n.endswith("licenses/LICENSE") for n in names)
    site = tmp / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
                    "--target", str(site), str(whl)], check=True, capture_output=True)
    return site


def _run(site: Path, cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PYTHONPATH": str(site)}
    return subprocess.run(list(args), cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


def test_installed_wheel_benchmarks_and_trains_from_another_folder(installed, tmp_path):
    """Imports, --version, simulate, a plain benchmark with ppo, train's default config, a missing
    policy."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = ("import json, " + ", ".join(PACKAGES) + "; print(json.dumps({m.__name__: m.__file__ "
            "for m in (" + ", ".join(PACKAGES) + ")}))")
    where = json.loads(_run(installed, elsewhere, sys.executable, "-c", code).stdout)
    for name, path in where.items():
        assert Path(path).is_relative_to(installed), f"{name} imported from {path}"
    exe = installed / "bin" / "hyperloop"
    version = _run(installed, elsewhere, str(exe), "--version")
    assert version.returncode == 0 and version.stdout.startswith("hyperloop-dynamics ")
    # the other half of the main job: the thesis model with its figures (short tube)
    res = _run(installed, elsewhere, str(exe), "simulate", "--spans", "4", "--json",
               "--no-progress", "--plots", "figs")
    assert res.returncode == 0, res.stderr[-2000:]
    sim = json.loads(res.stdout)
    assert sim["status"] == "ok" and sim["steps"] > 0
    assert sorted((elsewhere / "figs").glob("*.png")), "simulate --plots wrote no figure"
    # a plain benchmark (one seed, short tube) scores every Hyperloop-v0 controller, the
    # shipped ppo too, and the two non-causal reference rows
    res = _run(installed, elsewhere, str(exe), "benchmark", "--seeds", "1000", "--spans", "2",
               "--json", "--no-progress")
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads(res.stdout)["controllers"]
    assert set(summary) == {"pid", "pid-retuned", "lqr", "lqr-preview", "lqr-preview-own",
                            "ppo", "ppo-v0", "bound", "bound-replay"}
    assert summary["ppo"]["n_seeds"] == 1 and summary["ppo"]["cost"] > 0
    assert (elsewhere / "out" / "benchmark" / "scorecard.json").exists()
    # train finds its default configuration inside the install (here: a one-rollout run)
    res = _run(installed, elsewhere, str(exe), "train", "--total-timesteps", "1", "--run-dir",
               "run", "--no-progress")
    assert res.returncode == 0, res.stderr[-2000:]
    cfg = (elsewhere / "run" / "config.yaml").read_text()
    assert "base: lqr-preview" in cfg and (elsewhere / "run" / "final_model.zip").exists()

    # without the shipped policy a plain benchmark says so; asking for ppo is an error
    for p in (installed / "agents" / "policies").glob("ppo_hyperloop*"):
        p.unlink()
    res = _run(installed, elsewhere, str(exe), "benchmark", "--seeds", "1000", "--spans", "2",
               "--controllers", "ppo", "--no-progress")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines() == [res.stderr.strip()]
    assert "controller='ppo' is invalid" in res.stderr
    res = _run(installed, elsewhere, str(exe), "benchmark", "--seeds", "1000", "--spans", "2",
               "--controllers", "pid", "--no-progress", "--json", "--out", "b2")
    assert res.returncode == 0, res.stderr[-2000:]
    res = _run(installed, elsewhere, str(exe), "benchmark", "--seeds", "1000", "--spans", "2",
               "--no-progress", "--json", "--out", "b2")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "note: ppo is not scored" in res.stderr
    assert "ppo" not in json.loads(res.stdout)["controllers"]
