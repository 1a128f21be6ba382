"""Speed of ``Hyperloop-v0`` (and ``HyperloopEMS-v0``) and the accuracy of the moving tube window.

Run: ``python scripts/bench_env.py [--repeats 5] [--pairs 11] [--json out/bench_env.json]``.
Prints

* single env steps/s from ``gymnasium.utils.performance.benchmark_step`` (random actions,
  resets included) and with the retuned PID driving (no resets), median over repeats;
* 16 native batched envs: env-steps/s with the PID driving, with random actions (episodes
  end within ~50 steps, so resets dominate) and the env alone (residual mode with a zero
  residual: the base PID runs inside the compiled step, no Python controller);
* ``HyperloopEMS-v0`` in the same run: the env alone (residual mode, zero residual: the base
  PID, the inverse force law and the 100 Hz PI current loop with 4 coil substeps run in the
  compiled step) single and 16 batched, and the ``cascade`` controller driving, each as a
  ratio to the same case of ``Hyperloop-v0`` (target >= 80 %): ``--pairs`` back-to-back
  pairs, the median of their ratios and its interquartile range;
* the scorecard metrics of the PID controllers with the 6-span window and with the full tube,
  and their relative difference (the check that the reduced tube is faithful).

Numba and BLAS run on one thread each.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from gymnasium.utils.performance import benchmark_step  # noqa: E402

import hyperloop_env  # noqa: E402,F401
from baselines import retuned_pid  # noqa: E402
from baselines.cascade import cascade  # noqa: E402
from baselines.scorecard import run_scorecard  # noqa: E402
from hyperloop_env.io import write_json  # noqa: E402


def pid_steps_per_s(env, n_envs: int, steps: int, make=retuned_pid) -> float:
    ctl = make(env)
    obs, _ = env.reset(seed=0)
    ctl.reset(n_envs)
    for _ in range(20):
        obs, *_ = env.step(ctl.predict(obs)[0])
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, *_ = env.step(ctl.predict(obs)[0])
    return n_envs * steps / (time.perf_counter() - t0)


def fixed_action_steps_per_s(venv, steps: int) -> float:
    """Env-only throughput: residual mode, zero residual (the base PID runs in the kernel)."""
    venv.reset(seed=0)
    zero = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(20):
        venv.step(zero)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(zero)
    return getattr(venv, "num_envs", 1) * steps / (time.perf_counter() - t0)


def random_steps_per_s(venv, steps: int) -> float:
    venv.reset(seed=0)
    venv.action_space.seed(0)
    acts = [venv.action_space.sample() for _ in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        venv.step(a)
    return venv.num_envs * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--pairs", type=int, default=11,
                    help="interleaved v0/EMS pairs per HyperloopEMS-v0 case")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--json", default="out/bench_env.json")
    args = ap.parse_args()
    for name in ("repeats", "pairs", "steps", "seeds"):
        if getattr(args, name) < 1:
            ap.error(f"argument --{name}: {getattr(args, name)} is invalid: allowed is an "
                     "integer >= 1")
    med = statistics.median
    res: dict = {}

    single = gym.make("Hyperloop-v0")
    benchmark_step(single, target_duration=1, seed=0)  # warm-up (JIT cache)
    res["single_benchmark_step"] = med(benchmark_step(single, target_duration=2, seed=k)
                                       for k in range(args.repeats))
    res["single_pid_steps_per_s"] = med(pid_steps_per_s(single, 1, args.steps)
                                        for _ in range(args.repeats))
    res["single_full_tube_pid_steps_per_s"] = med(
        pid_steps_per_s(gym.make("Hyperloop-v0", tube_window=None), 1, args.steps)
        for _ in range(max(1, args.repeats // 2)))
    venv = gym.make_vec("Hyperloop-v0", num_envs=16, vectorization_mode="vector_entry_point")
    res["vec16_pid_env_steps_per_s"] = med(pid_steps_per_s(venv, 16, args.steps // 2)
                                           for _ in range(args.repeats))
    res["vec16_random_env_steps_per_s"] = med(random_steps_per_s(venv, args.steps // 2)
                                              for _ in range(args.repeats))
    res_venv = gym.make_vec("Hyperloop-v0", num_envs=16, vectorization_mode="vector_entry_point",
                            action_mode="residual")
    res["vec16_env_only_env_steps_per_s"] = med(fixed_action_steps_per_s(res_venv, args.steps // 2)
                                                for _ in range(args.repeats))
    prev_venv = gym.make_vec("Hyperloop-v0", num_envs=16, vectorization_mode="vector_entry_point",
                             action_mode="residual", preview="measured", lookahead=3.0)
    res["vec16_env_only_measured_preview_env_steps_per_s"] = med(
        fixed_action_steps_per_s(prev_venv, args.steps // 2) for _ in range(args.repeats))
    res["single_env_only_steps_per_s"] = med(
        fixed_action_steps_per_s(gym.make("Hyperloop-v0", action_mode="residual"), args.steps)
        for _ in range(args.repeats))
    print(f"{'case':46s} {'steps/s (median)':>18s}")
    for k, label in [
        ("single_benchmark_step", "single env, benchmark_step (random actions)"),
        ("single_pid_steps_per_s", "single env, retuned PID driving"),
        ("single_full_tube_pid_steps_per_s", "single env, full tube, PID driving"),
        ("vec16_pid_env_steps_per_s", "16 batched envs, PID driving"),
        ("vec16_random_env_steps_per_s", "16 batched envs, random actions"),
        ("single_env_only_steps_per_s", "single env alone (residual, zero action)"),
        ("vec16_env_only_env_steps_per_s", "16 batched envs alone (residual, zero action)"),
        ("vec16_env_only_measured_preview_env_steps_per_s",
         "  the same, preview='measured', lookahead=3"),
    ]:
        print(f"{label:46s} {res[k]:18.0f}")

    # HyperloopEMS-v0 against Hyperloop-v0, same cases, this run, interleaved: on a shared
    # machine the load changes between cases, so each repeat measures v0 then EMS back to back
    def make(env_id, n, mode):
        if n == 1:
            return gym.make(env_id, action_mode=mode)
        return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                            action_mode=mode)

    cases = [("single_env_only", "single env alone (residual, zero action)", 1, "residual",
              "residual", None),
             ("vec16_env_only", "16 batched envs alone (residual, zero)", 16, "residual",
              "residual", None),
             ("single_controller", "single env, cascade vs retuned PID driving", 1, "direct",
              "current", cascade),
             ("vec16_controller", "16 batched envs, cascade vs PID driving", 16, "direct",
              "current", cascade)]
    ems = {}
    print(f"\n{'HyperloopEMS-v0 vs Hyperloop-v0 (this run)':46s} {'EMS':>10s} {'v0':>10s} "
          f"{'ratio':>7s}  {'IQR':>13s}  (medians; the ratio is the median of "
          f"{args.pairs} back-to-back pairs)")
    for key, label, n, mode_v0, mode_ems, ctl in cases:
        envs = (make("Hyperloop-v0", n, mode_v0), make("HyperloopEMS-v0", n, mode_ems))
        steps = args.steps if n == 1 else args.steps // 2
        pairs = []
        # one pair unmeasured first: its first calls still pay one-off costs (the first
        # single-env pair measured 0.61 against a median of 0.83 over nine)
        for _ in range(args.pairs + 1):
            if ctl is None:
                pairs.append(tuple(fixed_action_steps_per_s(e, steps) for e in envs))
            else:
                pairs.append((pid_steps_per_s(envs[0], n, steps),
                              pid_steps_per_s(envs[1], n, steps, ctl)))
        pairs = pairs[1:]
        v0_rate, ems_rate = med(p[0] for p in pairs), med(p[1] for p in pairs)
        ratios = [p[1] / p[0] for p in pairs]
        ratio = med(ratios)
        q1, _, q3 = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else (ratio,) * 3
        ems[key] = {"ems": ems_rate, "v0": v0_rate, "ratio": ratio, "ratio_iqr": [q1, q3],
                    "pairs": len(pairs)}
        print(f"{label:46s} {ems_rate:10.0f} {v0_rate:10.0f} {ratio:7.1%}  {q1:6.1%}-{q3:6.1%}")
    res["ems_vs_v0"] = ems

    seeds = list(range(1000, 1000 + args.seeds))
    ctrls = ["pid", "pid-retuned"]
    t0 = time.perf_counter()
    _, win = run_scorecard(ctrls, seeds, {}, None, progress=False)
    t_win = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, full = run_scorecard(ctrls, seeds, {"tube_window": None}, None, progress=False)
    t_full = time.perf_counter() - t0
    keys = ["cost", "airgap_rms_mm", "airgap_max_mm", "body_acc_rms", "body_acc_wk_rms",
            "body_acc_max", "force_rms_over_static_n", "smooth_cost", "smooth_airgap_rms_mm",
            "smooth_body_acc_rms"]
    print(f"\nmoving window (6 spans) vs full tube, {len(seeds)} seeds + smooth "
          f"(scorecard {t_win:.1f} s vs {t_full:.1f} s)")
    print(f"{'controller':12s} {'metric':26s} {'window':>12s} {'full':>12s} {'diff':>8s}")
    comp = {}
    for c in ctrls:
        for k in keys:
            a, b = win[c][k], full[c][k]
            comp[f"{c}/{k}"] = {"window": a, "full": b, "rel_diff": a / b - 1}
            print(f"{c:12s} {k:26s} {a:12.5g} {b:12.5g} {100 * (a / b - 1):+7.2f}%")
    res["window_vs_full"] = comp
    res["scorecard_wall_s"] = {"window": t_win, "full": t_full}
    if args.json:
        print(f"written {write_json(args.json, res)}")


if __name__ == "__main__":
    main()
