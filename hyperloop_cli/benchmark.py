"""``hyperloop benchmark``: the controllers side by side on the same guideways.

Scores every registered controller (:mod:`baselines.registry`; importing :mod:`agents` adds
the learned policies) on the smooth guideway and on held-out irregular guideways
(:mod:`baselines.scorecard`), beside the non-causal references ``bound`` and
``bound-replay`` and a ``cost / bound`` column (``--no-bound`` skips them). On
``--env HyperloopEMS-v0`` it scores that env's controllers (``cascade``, ``lqr-ems``) with
the coil power and voltage-limit columns and no bound (the bound is of ``Hyperloop-v0``'s
ideal force).
"""

from __future__ import annotations

import argparse
import sys
import time

import agents  # noqa: F401  (registers the SB3 policies: ``ppo`` and ``*.zip`` paths)
from baselines.registry import available, check_controllers, unavailable
from baselines.scorecard import format_table, run_scorecard, write_outputs
from hyperloop_env.guideway import GuidewayProfile
from hyperloop_env.io import dumps_strict
from hyperloop_env.params import BASELINE_RUN, BASELINE_TUBE

from .options import number, psd_name, writable_dir

#: Most seeds one ``--seeds`` list may expand to (a guard on the list itself; the practical
#: bound is the memory limit of :mod:`hyperloop_env.limits`, checked before the run).
MAX_SEEDS = 1_000_000


def parse_seeds(text: str) -> list[int]:
    """``"1000-1009"``, ``"1,2,5"`` or a mix: a list of distinct integer seeds >= 0."""
    out: list[int] = []
    for raw in text.split(","):
        part = raw.strip()
        if not part:
            continue
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                lo, hi = int(a), int(b)
            else:
                lo = hi = None
                int(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"seeds={text!r} is invalid: allowed is a list "
                                             "such as 1000-1009 or 1,2,5") from None
        if lo is not None:
            if hi < lo:
                raise argparse.ArgumentTypeError(
                    f"seeds={text!r} is invalid: range {part} is empty")
            if hi - lo >= MAX_SEEDS:
                raise argparse.ArgumentTypeError(
                    f"seeds={text!r} is invalid: {hi - lo + 1} seeds; allowed are at most "
                    f"{MAX_SEEDS} per call (split the range over several calls)")
            out.extend(range(lo, hi + 1))
        else:
            out.append(int(part))
        if len(out) > MAX_SEEDS:
            raise argparse.ArgumentTypeError(f"seeds={text!r} is invalid: more than {MAX_SEEDS} "
                                             "seeds; allowed are at most that many per run")
    if any(x < 0 for x in out):
        raise argparse.ArgumentTypeError(f"seeds={text!r} is invalid: allowed are integers >= 0")
    if len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"seeds={text!r} is invalid: repeated seeds; allowed "
                                         "are distinct seeds (a repeat would count twice)")
    if not out:
        raise argparse.ArgumentTypeError(
            f"seeds={text!r} is invalid: allowed is a list such as 1000-1009"
        )
    return out


def cmd_benchmark(args: argparse.Namespace) -> int:
    if args.controllers:
        names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    else:
        names = available(args.env)
        for name, why in unavailable(args.env).items():
            print(f"hyperloop benchmark: note: {name} is not scored: {why}", file=sys.stderr)
    if args.no_bound:
        if args.controllers and "bound-replay" in names:
            raise ValueError("--controllers=bound-replay is invalid with --no-bound: allowed is "
                             "one of them (--no-bound skips both non-causal rows)")
        names = [n for n in names if n != "bound-replay"]
    check_controllers(names, args.env)
    bound = not args.no_bound and args.env == "Hyperloop-v0"
    env_kwargs: dict = {"n_spans": args.spans, "speed": args.speed}
    if args.full_tube:
        env_kwargs["tube_window"] = None
    out_dir = writable_dir(args.out, "--out")
    t0 = time.perf_counter()
    profile = GuidewayProfile.from_csv(args.profile) if args.profile else None
    episodes, summary = run_scorecard(names, args.seeds, env_kwargs, out_dir, irregular=args.psd,
                                      progress=not (args.json or args.no_progress),
                                      profile=profile, trust_pickle=args.trust_pickle,
                                      bound=bound,
                                      env_id=args.env)
    wall = time.perf_counter() - t0
    write_outputs(out_dir, episodes, summary, args.seeds, env_kwargs)
    if args.json:
        print(dumps_strict({"controllers": summary, "seeds": args.seeds}))
    else:
        where = (f"the measured profile {args.profile}" if args.profile else
                 f"{len(args.seeds)} irregular '{args.psd}' guideways")
        print(f"hyperloop benchmark: {len(names)} controllers x (smooth + {where}), "
              f"{args.spans} spans at {args.speed:g} m/s\n")
        print(format_table(summary))
        print("\nirregular rows: mean ± 95 % CI half-width over seeds; cost = sum of -reward over"
              " the episode; a row with a lost pod (term. > 0) has no summed cost (nan: a "
              "shorter episode sums fewer steps), compare it by cost/step")
        if bound:
            print("non-causal references (not controllers): bound = optimum of the same cost "
                  "knowing the whole guideway, no force limits; bound-replay = its law run in "
                  "the env with the limits on; cost/bound = mean of the per-seed ratios "
                  "(--no-bound skips them)")
        print(f"results in {out_dir}/ (scorecard.json, scorecard_episodes.csv, scorecard.png); "
              f"{wall:.1f} s")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``benchmark`` subcommand and its options."""
    b = sub.add_parser("benchmark", help="score controllers side by side on the same guideways")
    b.add_argument("--controllers", default=None,
                   help="comma list: pid, pid-retuned, lqr, bound-replay, ppo or a policy .zip "
                        "with its .json card (default: all available; a missing one is "
                        "reported)")
    b.add_argument("--trust-pickle", action="store_true",
                   help="load policy .zip files the SB3 way (ALGO.load and a sibling "
                        "_vecnormalize.pkl): needed for foreign SB3 zips without a card; "
                        "pickles can run arbitrary code, so only for files you trust. Without "
                        "it nothing is unpickled (weights via torch.load(weights_only=True), "
                        "architecture from the card, statistics from NAME_obs_rms.npz)")
    b.add_argument("--seeds", type=parse_seeds, default=list(range(1000, 1010)),
                   help="irregular-guideway seeds, distinct integers >= 0, e.g. 1000-1009 "
                        "(held out from training)")
    b.add_argument("--env", default="Hyperloop-v0", choices=("Hyperloop-v0", "HyperloopEMS-v0"),
                   help="env (HyperloopEMS-v0: the electromagnet behind the force; its "
                        "controllers are cascade and lqr-ems)")
    b.add_argument("--psd", type=psd_name, default="german-low", help="irregularity spectrum")
    b.add_argument("--profile", metavar="FILE.csv", default=None,
                   help="score on this measured guideway (columns position [m], height [m]) "
                        "instead of the seeded irregular ones")
    b.add_argument("--spans", type=number(int, 1, 1000), default=BASELINE_TUBE.n_spans,
                   help="number of spans, 1-1000")
    b.add_argument("--speed", type=number(float, 0.0, 1500.0, lo_open=True),
                   default=BASELINE_RUN.speed, help="pod speed [m/s], (0, 1500]")
    b.add_argument("--full-tube", action="store_true",
                   help="simulate the whole tube instead of the 6-span moving window")
    b.add_argument("--no-bound", action="store_true",
                   help="skip the non-causal references (the bound and bound-replay rows and "
                        "the cost/bound column; about 10 s per seed at 45 spans); always off "
                        "on HyperloopEMS-v0")
    b.add_argument("--out", default="out/benchmark", help="output folder (resumes if present)")
    b.add_argument("--json", action="store_true", help="print the summary as JSON to stdout")
    b.add_argument("--no-progress", action="store_true")
    b.set_defaults(func=cmd_benchmark)
