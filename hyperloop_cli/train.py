"""``hyperloop train``: train an SB3 agent on ``Hyperloop-v0`` and ship the policy."""

from __future__ import annotations

import argparse
from pathlib import Path

from agents.common.config import load_config, resolve_config
from agents.common.train import ship, train

from .options import number, writable_dir


def cmd_train(args: argparse.Namespace) -> int:
    if args.ship_only and not args.ship:
        raise ValueError("--ship-only is invalid without --ship ZIP: allowed is --ship-only "
                         "--ship agents/policies/NAME.zip")
    given = args.config  # as the user wrote it: the card's command stays machine-independent
    args.config = str(resolve_config(args.config))
    cfg = load_config(args.config, {"total_timesteps": args.total_timesteps, "seed": args.seed})
    writable_dir(args.run_dir, "--run-dir")
    if args.ship:
        writable_dir(Path(args.ship).parent, "--ship")
    if not args.ship_only:
        final = train(cfg, args.run_dir, resume=args.resume, progress=not args.no_progress)
        print(f"final model: {final}")
    if args.ship:
        cmd = (f"hyperloop train --config {given} --run-dir {args.run_dir}"
               + (f" --total-timesteps {args.total_timesteps}" if args.total_timesteps else "")
               + (f" --seed {args.seed}" if args.seed is not None else "")
               + f" --ship {args.ship} --ship-checkpoint {args.ship_checkpoint}")
        print(f"shipped: {ship(args.run_dir, args.ship, cmd, args.ship_checkpoint)}")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``train`` subcommand and its options."""
    t = sub.add_parser("train", help="train an SB3 agent (PPO, SAC, TD3, ...) on Hyperloop-v0 or "
                       "HyperloopEMS-v0 (the config's env_id)")
    t.add_argument("--config", default="residual_preview",
                   help="YAML config: a file, or the name of a shipped one (residual_preview: "
                        "the shipped ppo, a residual on lqr-preview; residual, residual_shared, "
                        "residual_shared_preview, residual_randomized: residuals on the "
                        "retuned PID; ems_residual; default residual_preview)")
    t.add_argument("--run-dir", default="runs/ppo_preview", help="run folder (checkpoints, logs)")
    t.add_argument("--resume", action="store_true",
                   help="continue from the newest complete checkpoint (an incomplete newer "
                        "one, from a kill during a save, is skipped and reported)")
    t.add_argument("--total-timesteps", type=number(int, 1), default=None,
                   help="override the config (>= 1)")
    t.add_argument("--seed", type=number(int, 0), default=None, help="override the config (>= 0)")
    t.add_argument("--ship", metavar="ZIP", default=None,
                   help="copy the final model to ZIP (+ .json card and pickle-free "
                        "_obs_rms.npz statistics), e.g. "
                        "agents/policies/ppo_hyperloop.zip")
    t.add_argument("--ship-checkpoint", choices=("final", "best"), default="final",
                   help="ship the final model or the checkpoint best on the evaluation seeds")
    t.add_argument("--ship-only", action="store_true",
                   help="do not train: ship from an existing run folder")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=cmd_train)
