"""``frontier-gym train``: PPO with stable-baselines3 or Ray RLlib, then the model against random actions."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym.cli.args import (
    STEPS_MAX,
    add_dataset_flags,
    add_frontier_flags,
    dataset_overrides,
    frontier_overrides,
    int_in,
    out_dir,
    robots_of,
    scenario_arg,
)

#: ``train --policy`` choices → the policy :func:`frontier_gym.training.train.train` is given.
_POLICY_NAMES = {"multi-input": "MultiInputPolicy", "frontier-rows": "FrontierRowPolicy"}


def add_parser(sub: Any) -> None:
    """Add the ``train`` subcommand to ``sub``."""
    tr = sub.add_parser(
        "train", help="train PPO (MaskablePPO in the frontier action mode) on the native vector env, then compare it with random actions",
        description="PPO (MultiInputPolicy) on the native vector env, then the model against random actions on "
        "fixed seeds. Writes policy.pt and train.json (what eval loads, without unpickling), model.zip (SB3's "
        "file, to resume training), checkpoints, a monitor CSV and a learning curve into --out.",
    )
    tr.add_argument("--scenario", type=scenario_arg, default="office", help="scenario name or TOML path (default: office)")
    tr.add_argument("--timesteps", type=int_in(1, 10**12), default=50_000, help="environment steps to train for (default: 50000)")
    tr.add_argument("--envs", type=int_in(1, 1024), default=4, help="worlds stepped together, in [1, 1024] (default: 4)")
    tr.add_argument("--threads", type=int_in(0, 256), default=0, help="threads stepping the worlds, in [0, 256] (default 0: one per core)")
    tr.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="seed of the worlds and of PPO, in [0, 2^32) (default: 0)")
    tr.add_argument("--out", type=out_dir, default="runs/ppo", metavar="DIR",
                    help="folder for policy.pt, train.json, model.zip, checkpoints, logs, curve (default: runs/ppo)")
    tr.add_argument("--action-mode", choices=["velocity", "discrete", "frontier", "waypoint"], default=None,
                    help="override the scenario's action.mode")
    tr.add_argument("--algo", choices=["auto", "ppo", "maskable_ppo"], default="auto",
                    help="auto: MaskablePPO (sb3-contrib) in the frontier mode, PPO otherwise")
    tr.add_argument("--policy", choices=sorted(_POLICY_NAMES), default="multi-input",
                    help="multi-input: SB3's MultiInputPolicy with frontier_gym's extractor (default); frontier-rows: "
                    "one score per frontier row as the action logits (MaskablePPO, frontier mode)")
    tr.add_argument("--eval-seeds", type=int_in(1, 10_000), default=5,
                    help="seeds of the comparison with random actions (1000, 1001, ...; default: 5)")
    tr.add_argument("--eval-steps", type=int_in(1, STEPS_MAX), default=300, help="step budget of each comparison episode (default: 300)")
    tr.add_argument("--engine", choices=["sb3", "rllib"], default="sb3",
                    help="sb3: stable-baselines3 on one machine (default); rllib: Ray RLlib PPO, locally or on a Ray cluster")
    tr.add_argument("--address", default=None, metavar="ADDRESS",
                    help="with --engine rllib: the Ray cluster to run on (HOST:PORT of `ray start --head`, or auto; default: a local Ray)")
    tr.add_argument("--env-runners", type=int_in(0, 1024), default=None, metavar="N",
                    help="with --engine rllib: remote env runners, one CPU each (0: sample in this process; default: 2)")
    tr.add_argument("--envs-per-runner", type=int_in(1, 1024), default=None, metavar="M",
                    help="with --engine rllib: worlds per env runner, stepped as one native batch (default: --envs)")
    tr.add_argument("--multi-agent", action="store_true",
                    help="every robot of the scenario (hotel, warehouse) acts with one shared policy (sb3: TeamVecEnv slots; rllib: a multi-agent env)")
    tr.add_argument("--pretrain-from", default=None, metavar="AGENT",
                    help="behaviour cloning first: this baseline (an eval agent spec, e.g. utility:n=2) plays episodes "
                    "and the policy is fitted to its choices before PPO (frontier or discrete mode, one robot)")
    tr.add_argument("--pretrain-episodes", type=int_in(1, 100_000), default=None, metavar="N",
                    help="with --pretrain-from: demonstration episodes (default: 10)")
    tr.add_argument("--pretrain-epochs", type=int_in(1, 10_000), default=None, metavar="N",
                    help="with --pretrain-from: passes over the demonstrations (default: 8)")
    tr.add_argument("--dagger-rounds", type=int_in(0, 1000), default=None, metavar="N",
                    help="with --pretrain-from: DAgger rounds after the cloning, each the policy driving episodes the "
                    "expert labels, then a fit to all labels so far (default: 0)")
    tr.add_argument("--dagger-episodes", type=int_in(1, 100_000), default=None, metavar="N",
                    help="with --pretrain-from: episodes the policy drives per DAgger round (default: 10)")
    tr.add_argument("--mix-scenario-worlds", action="store_true",
                    help="with --map-dir: every other world (and demonstration episode) plays the scenario's own world, "
                    "the others the maps (one robot)")
    tr.add_argument("--learned-gain", nargs="?", const="shipped", default=None, metavar="GAIN",
                    help="the frontier table gets one more column, each row's learned gain: a shipped gain's name or a "
                    "folder written by the gain's fit (default when given without a value: the shipped gain; one robot)")
    tr.add_argument("--path-distance", action="store_true",
                    help="the frontier table gets one more column, the planned route to each row's goal (the distance the "
                    "utility baselines rank by; one robot)")
    tr.add_argument("--quiet", action="store_true", help="no progress bar")
    add_dataset_flags(tr, "train")
    add_frontier_flags(tr)
    tr.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from frontier_gym.training.train import train

    overrides: dict[str, Any] = {"action": {"mode": args.action_mode}} if args.action_mode else {}
    overrides.update(dataset_overrides(args, "train"))
    overrides.update(frontier_overrides(args))
    # Models are compared on the test maps of a dataset (overrides win over train.json's).
    eval_overrides = {**overrides, **dataset_overrides(args, "test")}
    pretrain = _pretrain_settings(args)
    worlds, learned_gain = _training_worlds(args, overrides)
    if args.engine == "rllib":
        if pretrain is not None:
            raise ValueError("--pretrain-from is stable-baselines3's: not with --engine rllib")
        if worlds is not None or learned_gain is not None or args.path_distance:
            raise ValueError("--mix-scenario-worlds, --learned-gain and --path-distance are stable-baselines3's: not "
                             "with --engine rllib")
        if args.policy != "multi-input":
            raise ValueError(f"--policy {args.policy} is a stable-baselines3 policy: not with --engine rllib")
        return _train_rllib(args, overrides, eval_overrides)
    for flag in ("address", "env_runners", "envs_per_runner"):
        if getattr(args, flag) not in (None, False):
            raise ValueError(f"--{flag.replace('_', '-')} needs --engine rllib")
    path = train(
        scenario=args.scenario,
        timesteps=args.timesteps,
        envs=args.envs,
        threads=args.threads,
        out=args.out,
        seed=args.seed,
        progress=not args.quiet,
        algo=args.algo,
        team=args.multi_agent,
        pretrain=pretrain,
        policy=_POLICY_NAMES[args.policy],
        worlds=worlds,
        learned_gain=learned_gain,
        path_distance=args.path_distance,
        **overrides,
    )
    seeds = list(range(1000, 1000 + args.eval_seeds))
    trained_overrides = {k: v for k, v in eval_overrides.items() if k == "world"}
    trained, random = _compare_with_random(args, path, seeds, trained_overrides, eval_overrides)
    summary = {
        "model": str(path),
        "eval_seeds": seeds,
        "trained_explored": float(np.mean([r["explored_fraction"] for r in trained])),
        "random_explored": float(np.mean([r["explored_fraction"] for r in random])),
    }
    print(json.dumps(summary, indent=2))
    return 0


def _training_worlds(args: argparse.Namespace, overrides: dict[str, Any]) -> tuple[list[dict[str, Any]] | None, str | None]:
    """``train``'s ``worlds`` (``--mix-scenario-worlds``: the scenario's own world beside the
    ``--map-dir`` world, which then leaves ``overrides``) and ``learned_gain`` (``--learned-gain``:
    a shipped gain by name, else a folder)."""
    worlds = None
    if args.mix_scenario_worlds:
        if args.map_dir is None:
            raise ValueError("--mix-scenario-worlds mixes the scenario's worlds with the maps of --map-dir DIR: give --map-dir")
        worlds = [{}, {"world": overrides.pop("world")}]
    learned_gain = args.learned_gain
    if learned_gain is not None:
        from frontier_gym import models

        if learned_gain == "shipped":
            from frontier_gym.training.gain import SHIPPED

            learned_gain = str(SHIPPED)
        elif learned_gain in models.gains():
            learned_gain = str(models.gain_folder(learned_gain))
        elif not Path(learned_gain).is_dir():
            raise ValueError(f"--learned-gain {learned_gain}: neither a shipped gain ({', '.join(models.gains())}) "
                             "nor a folder")
    if (worlds is not None or learned_gain is not None or args.path_distance) and args.multi_agent:
        raise ValueError("--mix-scenario-worlds, --learned-gain and --path-distance train one robot: not with --multi-agent")
    return worlds, learned_gain


def _pretrain_settings(args: argparse.Namespace) -> dict[str, Any] | None:
    """``train``'s ``pretrain`` from ``--pretrain-from``, ``--pretrain-episodes``, ``--pretrain-epochs``,
    ``--dagger-rounds``, ``--dagger-episodes``."""
    flags = {"episodes": "pretrain_episodes", "epochs": "pretrain_epochs",
             "dagger_rounds": "dagger_rounds", "dagger_episodes": "dagger_episodes"}
    if args.pretrain_from is None:
        for flag in flags.values():
            if getattr(args, flag) is not None:
                raise ValueError(f"--{flag.replace('_', '-')} needs --pretrain-from AGENT")
        return None
    given = {"expert": args.pretrain_from, **{key: getattr(args, flag) for key, flag in flags.items()}}
    return {k: v for k, v in given.items() if v is not None}


def _train_rllib(args: argparse.Namespace, overrides: dict[str, Any], eval_overrides: dict[str, Any]) -> int:
    from frontier_gym.rllib.train import train

    if args.algo not in ("auto", "ppo"):
        raise ValueError(f"--algo {args.algo} is stable-baselines3's; with --engine rllib the algorithm is PPO (masked in the frontier mode)")
    path = train(
        scenario=args.scenario,
        timesteps=args.timesteps,
        env_runners=2 if args.env_runners is None else args.env_runners,
        envs_per_runner=args.envs_per_runner or args.envs,
        out=args.out,
        seed=args.seed,
        address=args.address,
        multi_agent=args.multi_agent,
        progress=not args.quiet,
        **overrides,
    )
    seeds = list(range(1000, 1000 + args.eval_seeds))
    trained_overrides = {k: v for k, v in eval_overrides.items() if k == "world"}
    trained, random = _compare_with_random(args, path, seeds, trained_overrides, eval_overrides)
    summary = {
        "model": str(path),
        "checkpoint": str(Path(args.out) / "checkpoint"),
        "eval_seeds": seeds,
        "trained_explored": float(np.mean([r["explored_fraction"] for r in trained])),
        "random_explored": float(np.mean([r["explored_fraction"] for r in random])),
    }
    print(json.dumps(summary, indent=2))
    return 0


def _compare_with_random(
    args: argparse.Namespace, path: Any, seeds: list[int], trained_overrides: dict[str, Any], eval_overrides: dict[str, Any]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The trained model and the random floor on the comparison seeds: single-robot episodes,
    or with ``--multi-agent`` the shared policy driving the whole team against a random
    frontier per robot."""
    if args.multi_agent:
        from frontier_gym.evaluation.evaluate import run_episode

        robots = robots_of(args.scenario)
        trained = [run_episode(args.scenario, robots, f"model:{path}", s, args.eval_steps, **trained_overrides) for s in seeds]
        random = [run_episode(args.scenario, robots, "random", s, args.eval_steps, **eval_overrides) for s in seeds]
        return trained, random
    from frontier_gym.evaluation.evaluate import evaluate_model

    trained = evaluate_model(str(path), args.scenario, seeds, args.eval_steps, **trained_overrides)
    random = evaluate_model(None, args.scenario, seeds, args.eval_steps, **eval_overrides)
    return trained, random
