"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest


@pytest.fixture
def short_training(tmp_path):
    """Train a shipped config briefly on 4-span tubes; returns the mean evaluation cost per
    evaluation (seeds 2000-2003), printed with the step counts.

    Call as ``short_training(config_name, total_timesteps, eval_freq)``.
    """
    from agents.common.config import load_config
    from agents.common.train import train

    def run(name: str, total: int, freq: int) -> np.ndarray:
        cfg = load_config(Path(__file__).parents[1] / f"agents/ppo/configs/{name}.yaml",
                          {"total_timesteps": total})
        cfg["env"] = {**cfg["env"], "n_spans": 4}
        cfg["eval"] = {"seeds": [2000, 2001, 2002, 2003], "freq": freq}
        train(cfg, tmp_path / "run", progress=False)
        ev = np.load(tmp_path / "run" / "eval" / "evaluations.npz")
        cost = -ev["results"].mean(axis=1)
        print(f"{name}: evaluation cost by step:",
              dict(zip(ev["timesteps"].tolist(), cost.round(1).tolist(), strict=True)))
        return cost

    return run
