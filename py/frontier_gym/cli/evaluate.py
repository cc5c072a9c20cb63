"""``frontier-gym eval``: baselines and models on the same scenarios and seeds."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from frontier_gym._core import dataset_maps
from frontier_gym.cli.args import (
    AUTO_SPLIT,
    SEED_MAX,
    STEPS_MAX,
    add_dataset_flags,
    add_frontier_flags,
    agent_arg,
    dataset_overrides,
    float_in,
    frontier_overrides,
    int_in,
    model_arg,
    out_dir,
    scenario_arg,
    scenario_folders,
)
from frontier_gym.core.notices import notice


def add_parser(sub: Any) -> None:
    """Add the ``eval`` subcommand to ``sub``."""
    ev = sub.add_parser("eval", help="baselines (and SB3 models) on the same scenario and seeds: table, CSV/JSON, PNG",
                        description="Every agent on every seed of each scenario: a table, runs.csv, runs.json and "
                        "coverage.png in --out, optionally GIFs.")
    ev.add_argument("--scenario", type=scenario_arg, action="append", help="scenario name or TOML path (repeatable; default: office)")
    ev.add_argument("--robots", type=int_in(1), default=None, help="team size (default: the scenario's robot count)")
    ev.add_argument("--agent", type=agent_arg, action="append",
                    help="utility[:n=N] | exponential[:lam=L] | nearest | random | oracle[:n=N] (privileged: the true gain) | "
                         "lookahead[:n=N,candidates=K,horizon=H,learned_gain=1] (privileged: rollouts in the true world; one robot; "
                         "learned_gain=1 ranks its candidates with the learned gain) | "
                         "random_actions (uniform random actions; one robot) | utility_learned[:n=N] (utility with the "
                         "learned gain; needs the sb3 extra) | learned_lookahead[:n=N,candidates=K,margin=M] (the lookahead "
                         "teacher's student: a network chooses among the K best goals; one robot; needs the sb3 extra) | "
                         "model:FILE (repeatable; "
                    "default: utility:n=1, utility:n=2, nearest, random)")
    ev.add_argument("--model", type=model_arg, action="append", metavar="NAME|FILE",
                    help="a model written by frontier-gym train (its model.zip or policy.pt, or the checkpoint folder of a "
                    "train --engine rllib run; a multi-agent policy drives the whole team) to evaluate too")
    ev.add_argument("--trust-model", action="store_true",
                    help="also load model files not written by frontier-gym train with stable-baselines3's loader, "
                    "which unpickles them: a crafted file runs arbitrary code, so only for files you trust")
    ev.add_argument("--seeds", type=int_in(0, SEED_MAX), nargs="+", default=[0, 1, 2], metavar="SEED",
                    help="episode seeds (default: 0 1 2)")
    ev.add_argument("--steps", type=int_in(1, STEPS_MAX), default=1000, help="step budget per episode (default: 1000)")
    ev.add_argument("--out", type=out_dir, default="eval", metavar="DIR",
                    help="folder for runs.csv, runs.json, coverage.png (default: eval)")
    ev.add_argument("--gif", type=out_dir, default=None, metavar="DIR",
                    help="also write each agent's first-seed episode as DIR/<agent>.gif (needs Pillow)")
    ev.add_argument(
        "--gif-every", type=int_in(0, STEPS_MAX), default=0, metavar="K",
        help="GIF frame every K steps (default 0: enough steps per frame for at most 300 frames over --steps)",
    )
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    add_dataset_flags(ev, AUTO_SPLIT)
    ev.add_argument("--explored-threshold", type=float_in(0.0, 1.0), default=None, metavar="F",
                    help="end an episode when this fraction of the explorable area is known, in [0, 1]; 0: off, "
                    "only 'no frontier left' and --steps end it (episode.explored_threshold; default: the scenario's)")
    add_frontier_flags(ev)
    ev.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from frontier_gym.evaluation.evaluate import evaluate

    agents = list(args.agent or ["utility:n=1", "utility:n=2", "nearest", "random"])
    agents += [f"model:{m}" for m in args.model or []]
    scenarios = list(args.scenario or ["office"])
    world = dataset_overrides(args, AUTO_SPLIT)
    if world and args.split is None and world["world"]["split"] == "all":
        # A folder without maps is an error, before any note.
        dataset_maps(world["world"]["map_dir"], skip_bad_maps=bool(world["world"].get("skip_bad_maps")))
        notice(f"--map-dir {args.map_dir}: every map is played (no manifest.json of frontier-gym maps, so no split was "
               "recorded); --split test plays the test split by file name")
    episode = {"explored_threshold": args.explored_threshold} if args.explored_threshold is not None else {}
    folders = scenario_folders(scenarios)
    for scenario, folder in zip(scenarios, folders):
        # Several scenarios: one sub-folder of --out (and of --gif) each.
        sub = (lambda d: str(Path(d) / folder)) if len(scenarios) > 1 else (lambda d: d)
        evaluate(
            scenario=scenario,
            agents=agents,
            seeds=args.seeds,
            steps=args.steps,
            robots=args.robots,
            out=sub(args.out) if args.out else None,
            progress=not args.quiet,
            gif=sub(args.gif) if args.gif else None,
            gif_every=args.gif_every,
            trust_model=args.trust_model,
            **world,
            **frontier_overrides(args),
            **({"episode": episode} if episode else {}),
        )
    return 0
