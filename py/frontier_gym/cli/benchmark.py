"""``frontier-gym benchmark``: the benchmark protocol's tracks."""

from __future__ import annotations

import argparse
from typing import Any

from frontier_gym.cli.args import STEPS_MAX, agent_arg, in_dir, int_in, model_arg, out_dir


def add_parser(sub: Any) -> None:
    """Add the ``benchmark`` subcommand to ``sub``."""
    from frontier_gym.evaluation.benchmark import BASELINES, DEFAULT_EPISODES, TRACKS

    bm = sub.add_parser(
        "benchmark", help="the benchmark protocol: fixed tracks, test splits, budgets and metrics; tables, CSV/JSON, plots",
        description="Every agent on every test episode of each track (fixed seeds or test-split maps, fixed step "
        "budgets): explored fraction at fixed steps, steps to 90/95/99 %, path length, collisions, overlap, as mean "
        "± standard error. Writes episodes.csv, summary.csv, benchmark.json, results.md and coverage_<track>.png "
        "into --out. Tracks: " + "; ".join(f"{t.name} ({t.description}, {t.budget} steps)" for t in TRACKS.values()),
    )
    bm.add_argument("--track", choices=list(TRACKS), action="append", help="track(s) to run (repeatable; default: all)")
    bm.add_argument("--agent", type=agent_arg, action="append",
                    help=f"agent spec as for eval (repeatable; default: {', '.join(BASELINES)})")
    bm.add_argument("--model", type=model_arg, action="append", metavar="NAME|FILE",
                    help="a shipped model's name or a model written by frontier-gym train, added to the agents; it runs "
                    "on the tracks given with --track")
    bm.add_argument("--episodes", type=int_in(1, 100_000), default=DEFAULT_EPISODES,
                    help=f"test episodes per track (default: {DEFAULT_EPISODES}, the protocol; fewer marks the results as not the protocol)")
    bm.add_argument("--budget", type=int_in(1, STEPS_MAX), default=None,
                    help="replace every track's step budget (quick checks; marks the results as not the protocol)")
    bm.add_argument("--maps", type=in_dir, default=None, metavar="DIR",
                    help="the buildings track's maps (default: generated into OUT/maps by frontier-gym maps --count 50 --seed 0)")
    bm.add_argument("--jobs", type=int_in(1, 256), default=1, help="episodes run in parallel processes (default: 1)")
    bm.add_argument("--out", type=out_dir, default="benchmark", metavar="DIR", help="results folder (default: benchmark)")
    bm.add_argument("--quiet", action="store_true", help="no progress bar")
    bm.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from frontier_gym.evaluation.benchmark import BASELINES, benchmark

    agents = list(args.agent or BASELINES)
    agents += [f"model:{m}" for m in args.model or []]
    benchmark(tracks=args.track, agents=agents, episodes=args.episodes, budget=args.budget, out=args.out,
              maps=args.maps, jobs=args.jobs, progress=not args.quiet)
    print(f"\nresults in {args.out}: results.md, summary.csv, episodes.csv, benchmark.json, coverage_<track>.png")
    return 0
