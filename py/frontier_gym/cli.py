"""The ``frontier-gym`` command line: ``demo``, ``bench``, ``eval``, ``benchmark``, ``train`` and ``maps``.

Every argument is checked before anything runs. Errors are one line on stderr,
``frontier-gym[ COMMAND]: error: ...``, never a traceback; exit codes: 0 success, 2 a usage
error (an argument, scenario, configuration, map or model file was rejected), 1 a failure while
running (an output that could not be written, a missing optional package, an unexpected
error). ``FRONTIER_GYM_TRACEBACK=1`` shows the traceback of an error as well.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

DESCRIPTION = """Multi-robot frontier exploration environments: run one baseline episode (demo), measure speed
(bench), compare baselines and trained models (eval), run the benchmark protocol (benchmark), train
PPO (train), or write a dataset of generated maps (maps). "frontier-gym COMMAND --help" describes a command's options."""

EPILOG = """exit status:
  0  success
  1  the command was valid but failed while running (an output could not be written,
     a missing optional package, an unexpected error)
  2  usage error: an argument, scenario, configuration, map or model file was rejected
Errors are one line on stderr; FRONTIER_GYM_TRACEBACK=1 also prints the traceback.
Model files: eval loads what "frontier-gym train" wrote without unpickling anything; any
other model file needs --trust-model (see README, Safety)."""

USAGE_ERROR = 2
RUNTIME_ERROR = 1
SEED_MAX = 2**64 - 1
#: Largest step budget (episode.max_steps is a 32-bit count).
STEPS_MAX = 2**32 - 1


def one_line(text: str) -> str:
    """``text`` with its line breaks and runs of spaces folded into single spaces."""
    return " ".join(str(text).split())


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (no usage block), exit code 2."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        self.exit(USAGE_ERROR, f"{self.prog}: error: {one_line(message)} (usage: {self.prog} --help)\n")


# ---------------------------------------------------------------------------------------------
# Argument types: each rejects a bad value with "got X; allowed: Y" (argparse names the option).


def _int_in(lo: int, hi: int | None = None) -> Callable[[str], int]:
    # Bounds one past a power of two read better as 2^k: [0, 2^64) rather than its digits.
    top = f"2^{(hi + 1).bit_length() - 1})" if hi is not None and hi > 10**6 and (hi + 1) & hi == 0 else f"{hi}]"
    allowed = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {top}"

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}") from None
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}")
        return value

    return parse


def _float_in(lo: float, hi: float | None = None, lo_open: bool = False) -> Callable[[str], float]:
    low = f"> {lo:g}" if lo_open else f">= {lo:g}"
    allowed = f"a number {low}" if hi is None else f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}") from None
        if not math.isfinite(value) or value < lo or (lo_open and value == lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}")
        return value

    return parse


def _check_writable(path: Path, text: str) -> None:
    """``path`` can be created: its nearest existing ancestor is a writable directory."""
    ancestor = path.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: {ancestor} is a file, not a folder; allowed: a writable path")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"got {text!r}: {ancestor} is not writable; allowed: a writable path")


def _out_file(suffix: str) -> Callable[[str], str]:
    """A file to write, named ``*<suffix>`` (the format written is the suffix's)."""

    def parse(text: str) -> str:
        path = Path(text)
        if path.suffix.lower() != suffix:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: a file name ending in {suffix} (that format is written)")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"got {text!r}: a folder; allowed: a {suffix} file")
        _check_writable(path, text)
        return text

    return parse


def _out_dir(text: str) -> str:
    """A folder to write into (created if missing)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: an existing file; allowed: a folder (created if missing)")
    if not path.exists():
        _check_writable(path, text)
    elif not os.access(path, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"got {text!r}: the folder is not writable")
    return text


def _in_dir(text: str) -> str:
    if not Path(text).is_dir():
        what = "a file" if Path(text).exists() else "no such folder"
        raise argparse.ArgumentTypeError(f"got {text!r}: {what}; allowed: an existing folder")
    return text


def _model_file(text: str) -> str:
    """A model file written by ``frontier-gym train`` (or its RLlib checkpoint), or the name of a
    shipped model (:mod:`frontier_gym.models`), which becomes the path of its ``policy.pt``."""
    from frontier_gym import models

    try:
        text = models.resolve(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"got {text!r}: neither a model file nor a shipped model name ({e})") from None
    path = Path(text)
    if path.is_dir() and (path / "rllib_checkpoint.json").is_file():
        return text  # a checkpoint of frontier-gym train --engine rllib
    if path.is_dir():
        raise argparse.ArgumentTypeError(
            f"got {text!r}: a folder; allowed: the model.zip or policy.pt written by frontier-gym train, its RLlib checkpoint (or a "
            "stable-baselines3 .zip with --trust-model)"
        )
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"got {text!r}: no such file; allowed: a model file")
    return text


def _model_arg(text: str) -> str:
    """``--model``: checked as :func:`_model_file`, kept as given (a shipped name labels tables)."""
    _model_file(text)
    return text


def _scenario(text: str) -> str:
    """A shipped scenario name or a TOML file (the core names the allowed scenarios)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"got {text!r}: a folder; allowed: a scenario name or a .toml file")
    if path.suffix.lower() == ".toml" and not path.is_file():
        raise argparse.ArgumentTypeError(f"got {text!r}: no such file; allowed: a scenario name or a .toml file")
    return text


def _agent(text: str) -> str:
    from frontier_gym.evaluate import parse_agent

    try:
        name, params = parse_agent(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"got {text!r}: {e}") from None
    if name == "model":
        _model_file(str(params["path"]))  # a shipped name stays a name: it labels the tables
    return text


def _detector(text: str) -> str:
    from frontier_gym import frontier_detectors

    names = frontier_detectors()
    if text not in names:
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {', '.join(names)}")
    return text


def _demo(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    import frontier_gym
    from frontier_gym._core import save_png
    from frontier_gym.agents import NearestFrontier

    overrides: dict[str, Any] = {"episode": {"max_steps": args.steps}} if args.steps else {}
    overrides.update(frontier_overrides(args))
    env = frontier_gym.make(
        args.scenario, render_mode="rgb_array", show_truth=args.show_truth, info_timings=True, **overrides
    )
    policy = NearestFrontier(env)
    obs, info = env.reset(seed=args.seed)
    h0 = info["entropy"]
    total_reward = 0.0
    steps = 0
    detector_time = 0.0
    start = time.perf_counter()
    with tqdm(total=env.sim.max_steps, unit="step", desc=f"{env.sim.name} seed {args.seed}", disable=args.quiet) as bar:
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            total_reward += reward
            steps += 1
            detector_time += info["timings"]["frontier"]
            bar.update(1)
            bar.set_postfix(explored=f"{info['explored_fraction']:.1%}", frontiers=info["frontier_clusters"])
    wall = time.perf_counter() - start
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_png(out, env.render())
    cell_area = env.sim.resolution**2
    summary = {
        "scenario": env.sim.name,
        "seed": args.seed,
        "steps": steps,
        "end": "terminated" if terminated else "truncated",
        "explored_fraction": round(info["explored_fraction"], 4),
        "information_gain_m2": round(total_reward, 3),
        "entropy_drop_m2": round((h0 - info["entropy"]) * cell_area, 3),
        "path_length_m": round(info["path_length"], 2),
        "collisions": info["total_collisions"],
        "frontier_clusters_left": info["frontier_clusters"],
        "detector": env.sim.detector,
        "frontier_model": env.sim.frontier_model,
        "mean_detector_ms": round(1e3 * detector_time / max(steps, 1), 3),
        "steps_per_second": round(steps / wall, 1),
        "map_png": str(out),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        width = max(len(k) for k in summary)
        for k, v in summary.items():
            print(f"{k:<{width}}  {v}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    if args.what == "vector":
        from frontier_gym.bench_vector import DEFAULT_WORLDS, run_vector_benchmark

        run_vector_benchmark(
            worlds=tuple(args.worlds or DEFAULT_WORLDS),
            config=args.scenario,
            calls=args.steps,
            repeats=args.repeats,
            json_path=args.json,
        )
    elif args.what == "ppo":
        from frontier_gym.bench_vector import run_ppo_benchmark

        run_ppo_benchmark(
            worlds=tuple(args.worlds or (8,)),
            config=args.scenario,
            timesteps=args.steps,
            repeats=args.repeats,
            json_path=args.json,
            frontier=args.frontier,
        )
    elif args.what == "detectors":
        from frontier_gym.bench_detectors import DEFAULT_SIZES, run_detector_benchmark

        if args.plot:
            try:
                import matplotlib  # noqa: F401
            except ImportError as e:  # say so before the benchmark runs, not after
                raise RuntimeError("--plot needs matplotlib: pip install 'frontier-gym[plot]'") from e

        run_detector_benchmark(
            sizes=tuple(args.size or DEFAULT_SIZES),
            steps=args.steps,
            detectors=args.detector,
            large=args.large,
            json_path=args.json,
            plot_path=args.plot,
        )
    elif args.what == "rllib":
        from frontier_gym.bench_rllib import run_rllib_benchmark

        run_rllib_benchmark(
            runners=tuple(args.env_runners or (1, 2)),
            worlds=args.worlds,
            config=args.scenario,
            steps=args.steps,
            repeats=args.repeats,
            iterations=args.iterations,
            json_path=args.json,
        )
    elif args.what == "soak":
        from frontier_gym.bench_soak import run_soak

        result = run_soak(
            config=args.scenario,
            steps=args.steps,
            calls=args.calls,
            worlds=args.worlds_count,
            warmup=args.warmup,
            json_path=args.json,
        )
        return 0 if result["passed"] else RUNTIME_ERROR
    else:
        from frontier_gym.bench import run_step_benchmark

        run_step_benchmark(
            scenarios=args.scenario or ["office"],
            steps=args.steps,
            repeats=args.repeats,
            json_path=args.json,
            safe_region=args.safe_region,
        )
    return 0


def dataset_overrides(args: argparse.Namespace, default_split: str) -> dict[str, Any]:
    """The ``[world]`` overrides of ``--map-dir`` (absolute), ``--split`` (``default_split``
    when not given), ``--test-fraction`` and ``--map-resolution``; none without ``--map-dir``."""
    if args.map_dir is None:
        for flag in ("split", "test_fraction", "map_resolution"):
            if getattr(args, flag) is not None:
                raise ValueError(f"--{flag.replace('_', '-')} needs --map-dir")
        return {}
    world: dict[str, Any] = {
        "generator": "dataset",
        "map_dir": os.path.abspath(args.map_dir),
        "split": args.split or default_split,
    }
    if args.test_fraction is not None:
        world["test_fraction"] = float(args.test_fraction)
    if args.map_resolution is not None:
        world["map_resolution"] = float(args.map_resolution)
    return {"world": world}


def frontier_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The ``[frontier]`` overrides of ``--frontier-model`` and ``--safe-range``."""
    if args.frontier_model is None:
        if args.safe_range is not None:
            raise ValueError("--safe-range needs --frontier-model safe_region")
        return {}
    frontier: dict[str, Any] = {"model": args.frontier_model}
    if args.safe_range is not None:
        if args.frontier_model != "safe_region":
            raise ValueError("--safe-range needs --frontier-model safe_region")
        frontier["safe_range"] = float(args.safe_range)
    return {"frontier": frontier}


def _maps(args: argparse.Namespace) -> int:
    from frontier_gym.maps import generate_maps

    manifest = generate_maps(args.out, args.count, args.seed, args.test_fraction, progress=not args.quiet)
    test = sum(m["split"] == "test" for m in manifest["maps"])
    print(f"wrote {manifest['count']} maps ({test} in the test split) and manifest.json to {args.out}")
    return 0


#: ``train --policy`` choices → the policy ``frontier_gym.train.train`` is given.
_POLICY_NAMES = {"multi-input": "MultiInputPolicy", "frontier-rows": "FrontierRowPolicy"}


def _train(args: argparse.Namespace) -> int:
    from frontier_gym.train import train

    overrides: dict[str, Any] = {"action": {"mode": args.action_mode}} if args.action_mode else {}
    overrides.update(dataset_overrides(args, "train"))
    overrides.update(frontier_overrides(args))
    # Models are compared on the test maps of a dataset (overrides win over train.json's).
    eval_overrides = {**overrides, **dataset_overrides(args, "test")}
    pretrain = _pretrain_settings(args)
    if args.engine == "rllib":
        if pretrain is not None:
            raise ValueError("--pretrain-from is stable-baselines3's: not with --engine rllib")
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
    from frontier_gym.train_rllib import train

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
        from frontier_gym.evaluate import run_episode

        robots = _robots_of(args.scenario)
        trained = [run_episode(args.scenario, robots, f"model:{path}", s, args.eval_steps, **trained_overrides) for s in seeds]
        random = [run_episode(args.scenario, robots, "random", s, args.eval_steps, **eval_overrides) for s in seeds]
        return trained, random
    from frontier_gym.train import evaluate

    trained = evaluate(str(path), args.scenario, seeds, args.eval_steps, **trained_overrides)
    random = evaluate(None, args.scenario, seeds, args.eval_steps, **eval_overrides)
    return trained, random


def _robots_of(scenario: str) -> int:
    from frontier_gym._core import scenario_robots

    return int(scenario_robots(scenario))


def scenario_folders(scenarios: list[str]) -> list[str]:
    """One distinct sub-folder name per scenario: its file stem, numbered ``_2``, ``_3``, …
    when stems repeat (``a/office.toml`` and ``b/office.toml`` must not share a folder)."""
    taken: set[str] = set()
    names = []
    for scenario in scenarios:
        stem = Path(scenario).stem or "scenario"
        name, k = stem, 1
        while name in taken:
            k += 1
            name = f"{stem}_{k}"
        taken.add(name)
        names.append(name)
    return names


def _eval(args: argparse.Namespace) -> int:
    from frontier_gym.evaluate import evaluate

    agents = list(args.agent or ["utility:n=1", "utility:n=2", "nearest", "random"])
    agents += [f"model:{m}" for m in args.model or []]
    scenarios = list(args.scenario or ["office"])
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
            **dataset_overrides(args, "test"),
            **frontier_overrides(args),
        )
    return 0


def _benchmark(args: argparse.Namespace) -> int:
    from frontier_gym.benchmark import BASELINES, benchmark

    agents = list(args.agent or BASELINES)
    agents += [f"model:{m}" for m in args.model or []]
    benchmark(tracks=args.track, agents=agents, episodes=args.episodes, budget=args.budget, out=args.out,
              maps=args.maps, jobs=args.jobs, progress=not args.quiet)
    print(f"\nresults in {args.out}: results.md, summary.csv, episodes.csv, benchmark.json, coverage_<track>.png")
    return 0


def _add_dataset_flags(p: argparse.ArgumentParser, default_split: str) -> None:
    p.add_argument("--map-dir", type=_in_dir, default=None, metavar="DIR",
                   help="play on the maps of this folder (world.generator = \"dataset\")")
    p.add_argument("--split", choices=["all", "train", "test"], default=None,
                   help=f"with --map-dir: which maps (default: {default_split})")
    p.add_argument("--test-fraction", type=_float_in(0.0, 1.0), default=None, metavar="F",
                   help="with --map-dir: share of file names in the test split, in [0, 1] (default: 0.2)")
    p.add_argument("--map-resolution", type=_float_in(0.0, lo_open=True), default=None, metavar="M",
                   help="with --map-dir: metres per pixel of bare PGM/PNG maps")


def _add_frontier_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frontier-model", choices=["standard", "safe_region"], default=None,
                   help="frontiers the agents see: standard, or Visser & Slamet's safe regions (default: the scenario's)")
    p.add_argument("--safe-range", type=_float_in(0.0, lo_open=True), default=None, metavar="M",
                   help="with --frontier-model safe_region: r_safe in metres, at most the lidar range (default: 3)")


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", type=_out_file(".json"), default=None, metavar="FILE.json",
                   help="also write the results to this JSON file")


BENCH_COMMANDS = ("step", "detectors", "vector", "ppo", "soak", "rllib")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``frontier-gym`` (every subcommand and option)."""
    from frontier_gym import __version__

    parser = _Parser(
        prog="frontier-gym", description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"frontier-gym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", help="run one episode with the nearest-frontier baseline and save the map",
                          description="One episode with the nearest-frontier baseline: a progress bar, a summary, a PNG of the map.")
    demo.add_argument("--scenario", type=_scenario, default="office", help="shipped scenario name or path to a TOML file (default: office)")
    demo.add_argument("--seed", type=_int_in(0, SEED_MAX), default=0, help="episode seed, in [0, 2^64) (default: 0)")
    demo.add_argument("--steps", type=_int_in(0, STEPS_MAX), default=0, help="step budget (default 0: the scenario's episode.max_steps)")
    demo.add_argument("--out", type=_out_file(".png"), default="frontier_gym_demo.png", metavar="FILE.png",
                      help="PNG of the final map (default: frontier_gym_demo.png)")
    demo.add_argument("--show-truth", action="store_true", help="draw unseen walls too")
    _add_frontier_flags(demo)
    demo.add_argument("--json", action="store_true", help="print the summary as JSON")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=_demo)

    bench = sub.add_parser(
        "bench", help="speed: `step` (default), `detectors`, `vector`, `ppo`; `soak`: memory over a long run",
        description="Benchmarks. Without a subcommand: `step`. \"frontier-gym bench WHAT --help\" describes each.",
    )
    bsub = bench.add_subparsers(dest="what", required=True, metavar="WHAT")
    step = bsub.add_parser("step", help="env.step against the Rust step and each of its stages",
                           description="Python env.step against the Rust step and each stage, medians over repeats.")
    step.add_argument("--scenario", type=_scenario, action="append", help="scenario(s) to measure (repeatable; default: office)")
    step.add_argument("--steps", type=_int_in(1, STEPS_MAX), default=300, help="steps per run (default: 300)")
    step.add_argument("--repeats", type=_int_in(1, 1000), default=5, help="runs; medians are reported (default: 5)")
    step.add_argument("--safe-region", action="store_true",
                      help="each scenario also with frontier.model = \"safe_region\", and its step's ratio to the standard one")
    _add_json(step)

    det = bsub.add_parser("detectors", help="every frontier detector on the same trajectories, by map size",
                          description="One nearest-frontier trajectory per map size replayed through every "
                          "frontier detector: agreement, time per step, speed-up over naive.")
    det.add_argument("--size", type=_int_in(40, 8192), action="append", metavar="CELLS",
                     help="map side in cells, in [40, 8192] (repeatable; default 256, 512, 1024, 2048, 4096)")
    det.add_argument("--detector", type=_detector, action="append", help="backend(s) to run (repeatable; default: all)")
    det.add_argument("--large", action="store_true", help="add the L case, 4000^2 cells (200 x 200 m)")
    det.add_argument("--steps", type=_int_in(1, 1_000_000), default=150, help="steps per trajectory (default: 150)")
    det.add_argument("--plot", type=_out_file(".png"), default=None, metavar="FILE.png",
                     help="write a log-log PNG of time vs map size (needs matplotlib)")
    _add_json(det)

    vec = bsub.add_parser("vector", help="the native vector env against SB3's DummyVecEnv and SubprocVecEnv",
                          description="Environment steps per second of the native batch on 1 and 2 threads against "
                          "stable-baselines3's DummyVecEnv and SubprocVecEnv.")
    ppo = bsub.add_parser("ppo", help="PPO training steps/s: NatureCNN vs the exploration extractor; native batch, "
                          "DummyVecEnv and SubprocVecEnv",
                          description="End-to-end PPO training steps per second on the native batch with SB3's "
                          "NatureCNN and with the exploration extractor (frontier-gym train's default), and with "
                          "the latter on DummyVecEnv and SubprocVecEnv; runs interleaved.")
    for p, default_worlds, steps_help, repeats in (
        (vec, "1, 2, 4, 8, 16, 32, 64", "vector calls per run (default: 50)", 5),
        (ppo, "8", "training timesteps per run (default: 4096)", 3),
    ):
        p.add_argument("--scenario", type=_scenario, default="office", help="scenario (default: office)")
        p.add_argument("--worlds", type=_int_in(1, 1024), action="append", metavar="N",
                       help=f"number of worlds, in [1, 1024] (repeatable; default {default_worlds})")
        p.add_argument("--steps", type=_int_in(1, 10**9), default=50 if p is vec else 4096, help=steps_help)
        p.add_argument("--repeats", type=_int_in(1, 1000), default=repeats, help=f"runs; medians are reported (default: {repeats})")
        _add_json(p)
    ppo.add_argument("--frontier", action="store_true",
                     help="also MaskablePPO in the frontier action mode: NatureCNN against the per-row scoring policy")

    from frontier_gym.bench_soak import CALLS, STEPS, THRESHOLD, WARMUP, WORLDS

    soak = bsub.add_parser(
        "soak", help="memory over a long run: RSS growth after warm-up of single-env steps and vector calls",
        description=f"Steps one env {STEPS} times and a vector env {CALLS} times (resetting as episodes end) and "
        f"reports the resident memory (RSS) growth after the warm-up; exit 1 when it reaches {THRESHOLD:.0%}.",
    )
    soak.add_argument("--scenario", type=_scenario, default="office", help="scenario (default: office)")
    soak.add_argument("--steps", type=_int_in(1, 10**9), default=STEPS, help=f"single-env steps (default: {STEPS})")
    soak.add_argument("--calls", type=_int_in(1, 10**9), default=CALLS, help=f"vector env calls (default: {CALLS})")
    soak.add_argument("--worlds", dest="worlds_count", type=_int_in(1, 1024), default=WORLDS,
                      help=f"worlds of the vector env (default: {WORLDS})")
    soak.add_argument("--warmup", type=_float_in(0.0, 0.9), default=WARMUP,
                      help=f"share of each run before the baseline RSS is taken, in [0, 0.9] (default: {WARMUP})")
    _add_json(soak)
    rl = bsub.add_parser("rllib", help="RLlib sampling: the native batch against RLlib's sync vectorization; PPO steps/s",
                         description="Env steps per second sampled by 1 and 2 RLlib env runners with the native batch and "
                         "with RLlib's default sync vectorization, then end-to-end PPO (needs frontier-gym[rllib]).")
    rl.add_argument("--scenario", type=_scenario, default="office", help="single-robot scenario (default: office)")
    rl.add_argument("--env-runners", type=_int_in(1, 64), action="append", metavar="N",
                    help="remote env runners, one CPU each (repeatable; default 1, 2)")
    rl.add_argument("--worlds", type=_int_in(1, 1024), default=4, metavar="M", help="worlds per env runner (default: 4)")
    rl.add_argument("--steps", type=_int_in(1, 10**9), default=512, help="env steps per runner per measurement (default: 512)")
    rl.add_argument("--repeats", type=_int_in(1, 1000), default=3, help="measurements; medians are reported (default: 3)")
    rl.add_argument("--iterations", type=_int_in(1, 1000), default=3, help="PPO iterations timed after one warm-up (default: 3)")
    _add_json(rl)
    for p in (bench, step, det, vec, ppo, soak, rl):
        p.set_defaults(func=_bench)

    ev = sub.add_parser("eval", help="baselines (and SB3 models) on the same scenario and seeds: table, CSV/JSON, PNG",
                        description="Every agent on every seed of each scenario: a table, runs.csv, runs.json and "
                        "coverage.png in --out, optionally GIFs.")
    ev.add_argument("--scenario", type=_scenario, action="append", help="scenario name or TOML path (repeatable; default: office)")
    ev.add_argument("--robots", type=_int_in(1), default=None, help="team size (default: the scenario's robot count)")
    ev.add_argument("--agent", type=_agent, action="append",
                    help="utility[:n=N] | exponential[:lam=L] | nearest | random | model:FILE (repeatable; "
                    "default: utility:n=1, utility:n=2, nearest, random)")
    ev.add_argument("--model", type=_model_arg, action="append", metavar="NAME|FILE",
                    help="a model written by frontier-gym train (its model.zip or policy.pt, or with --engine rllib its checkpoint "
                    "folder; a multi-agent policy drives the whole team) to evaluate too")
    ev.add_argument("--trust-model", action="store_true",
                    help="also load model files not written by frontier-gym train with stable-baselines3's loader, "
                    "which unpickles them: a crafted file runs arbitrary code, so only for files you trust")
    ev.add_argument("--seeds", type=_int_in(0, SEED_MAX), nargs="+", default=[0, 1, 2], metavar="SEED",
                    help="episode seeds (default: 0 1 2)")
    ev.add_argument("--steps", type=_int_in(1, STEPS_MAX), default=1000, help="step budget per episode (default: 1000)")
    ev.add_argument("--out", type=_out_dir, default="eval", metavar="DIR",
                    help="folder for runs.csv, runs.json, coverage.png (default: eval)")
    ev.add_argument("--gif", type=_out_dir, default=None, metavar="DIR",
                    help="also write each agent's first-seed episode as DIR/<agent>.gif (needs Pillow)")
    ev.add_argument(
        "--gif-every", type=_int_in(0, STEPS_MAX), default=0, metavar="K",
        help="GIF frame every K steps (default 0: enough steps per frame for at most 300 frames over --steps)",
    )
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_dataset_flags(ev, "test")
    _add_frontier_flags(ev)
    ev.set_defaults(func=_eval)

    from frontier_gym.benchmark import BASELINES, DEFAULT_EPISODES, TRACKS

    bm = sub.add_parser(
        "benchmark", help="the benchmark protocol: fixed tracks, test splits, budgets and metrics; tables, CSV/JSON, plots",
        description="Every agent on every test episode of each track (fixed seeds or test-split maps, fixed step "
        "budgets): explored fraction at fixed steps, steps to 90/95/99 %, path length, collisions, overlap, as mean "
        "± standard error. Writes episodes.csv, summary.csv, benchmark.json, results.md and coverage_<track>.png "
        "into --out. Tracks: " + "; ".join(f"{t.name} ({t.description}, {t.budget} steps)" for t in TRACKS.values()),
    )
    bm.add_argument("--track", choices=list(TRACKS), action="append", help="track(s) to run (repeatable; default: all)")
    bm.add_argument("--agent", type=_agent, action="append",
                    help=f"agent spec as for eval (repeatable; default: {', '.join(BASELINES)})")
    bm.add_argument("--model", type=_model_arg, action="append", metavar="NAME|FILE",
                    help="a shipped model's name or a model written by frontier-gym train, added to the agents; it runs "
                    "on the tracks given with --track")
    bm.add_argument("--episodes", type=_int_in(1, 100_000), default=DEFAULT_EPISODES,
                    help=f"test episodes per track (default: {DEFAULT_EPISODES}, the protocol; fewer marks the results as not the protocol)")
    bm.add_argument("--budget", type=_int_in(1, STEPS_MAX), default=None,
                    help="replace every track's step budget (quick checks; marks the results as not the protocol)")
    bm.add_argument("--maps", type=_in_dir, default=None, metavar="DIR",
                    help="the buildings track's maps (default: generated into OUT/maps by frontier-gym maps --count 50 --seed 0)")
    bm.add_argument("--jobs", type=_int_in(1, 256), default=1, help="episodes run in parallel processes (default: 1)")
    bm.add_argument("--out", type=_out_dir, default="benchmark", metavar="DIR", help="results folder (default: benchmark)")
    bm.add_argument("--quiet", action="store_true", help="no progress bar")
    bm.set_defaults(func=_benchmark)

    tr = sub.add_parser(
        "train", help="train PPO (MaskablePPO in the frontier action mode) on the native vector env, then compare it with random actions",
        description="PPO (MultiInputPolicy) on the native vector env, then the model against random actions on "
        "fixed seeds. Writes policy.pt and train.json (what eval loads, without unpickling), model.zip (SB3's "
        "file, to resume training), checkpoints, a monitor CSV and a learning curve into --out.",
    )
    tr.add_argument("--scenario", type=_scenario, default="office", help="scenario name or TOML path (default: office)")
    tr.add_argument("--timesteps", type=_int_in(1, 10**12), default=50_000, help="environment steps to train for (default: 50000)")
    tr.add_argument("--envs", type=_int_in(1, 1024), default=4, help="worlds stepped together, in [1, 1024] (default: 4)")
    tr.add_argument("--threads", type=_int_in(0, 256), default=0, help="threads stepping the worlds, in [0, 256] (default 0: one per core)")
    tr.add_argument("--seed", type=_int_in(0, 2**32 - 1), default=0, help="seed of the worlds and of PPO, in [0, 2^32) (default: 0)")
    tr.add_argument("--out", type=_out_dir, default="runs/ppo", metavar="DIR",
                    help="folder for policy.pt, train.json, model.zip, checkpoints, logs, curve (default: runs/ppo)")
    tr.add_argument("--action-mode", choices=["velocity", "discrete", "frontier", "waypoint"], default=None,
                    help="override the scenario's action.mode")
    tr.add_argument("--algo", choices=["auto", "ppo", "maskable_ppo"], default="auto",
                    help="auto: MaskablePPO (sb3-contrib) in the frontier mode, PPO otherwise")
    tr.add_argument("--policy", choices=sorted(_POLICY_NAMES), default="multi-input",
                    help="multi-input: SB3's MultiInputPolicy with frontier_gym's extractor (default); frontier-rows: "
                    "one score per frontier row as the action logits (MaskablePPO, frontier mode)")
    tr.add_argument("--eval-seeds", type=_int_in(1, 10_000), default=5,
                    help="seeds of the comparison with random actions (1000, 1001, ...; default: 5)")
    tr.add_argument("--eval-steps", type=_int_in(1, STEPS_MAX), default=300, help="step budget of each comparison episode (default: 300)")
    tr.add_argument("--engine", choices=["sb3", "rllib"], default="sb3",
                    help="sb3: stable-baselines3 on one machine (default); rllib: Ray RLlib PPO, locally or on a Ray cluster")
    tr.add_argument("--address", default=None, metavar="ADDRESS",
                    help="with --engine rllib: the Ray cluster to run on (HOST:PORT of `ray start --head`, or auto; default: a local Ray)")
    tr.add_argument("--env-runners", type=_int_in(0, 1024), default=None, metavar="N",
                    help="with --engine rllib: remote env runners, one CPU each (0: sample in this process; default: 2)")
    tr.add_argument("--envs-per-runner", type=_int_in(1, 1024), default=None, metavar="M",
                    help="with --engine rllib: worlds per env runner, stepped as one native batch (default: --envs)")
    tr.add_argument("--multi-agent", action="store_true",
                    help="every robot of the scenario (hotel, warehouse) acts with one shared policy (sb3: TeamVecEnv slots; rllib: a multi-agent env)")
    tr.add_argument("--pretrain-from", default=None, metavar="AGENT",
                    help="behaviour cloning first: this baseline (an eval agent spec, e.g. utility:n=2) plays episodes "
                    "and the policy is fitted to its choices before PPO (frontier or discrete mode, one robot)")
    tr.add_argument("--pretrain-episodes", type=_int_in(1, 100_000), default=None, metavar="N",
                    help="with --pretrain-from: demonstration episodes (default: 10)")
    tr.add_argument("--pretrain-epochs", type=_int_in(1, 10_000), default=None, metavar="N",
                    help="with --pretrain-from: passes over the demonstrations (default: 8)")
    tr.add_argument("--dagger-rounds", type=_int_in(0, 1000), default=None, metavar="N",
                    help="with --pretrain-from: DAgger rounds after the cloning, each the policy driving episodes the "
                    "expert labels, then a fit to all labels so far (default: 0)")
    tr.add_argument("--dagger-episodes", type=_int_in(1, 100_000), default=None, metavar="N",
                    help="with --pretrain-from: episodes the policy drives per DAgger round (default: 10)")
    tr.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_dataset_flags(tr, "train")
    _add_frontier_flags(tr)
    tr.set_defaults(func=_train)

    mp = sub.add_parser("maps", help="write a dataset of procedural buildings as ROS maps (YAML + PGM) with a manifest",
                        description="A dataset of generated buildings as ROS map_server maps with manifest.json.")
    mp.add_argument("--out", type=_out_dir, required=True, metavar="DIR", help="folder to write NNN_<style>.yaml/.pgm and manifest.json into")
    mp.add_argument("--count", type=_int_in(1, 100_000), default=50, help="number of maps, in [1, 100000] (default: 50)")
    mp.add_argument("--seed", type=_int_in(0, 2**63 - 1), default=0, help="dataset seed, in [0, 2^63) (default: 0)")
    mp.add_argument("--test-fraction", type=_float_in(0.0, 1.0), default=0.2, metavar="F",
                    help="the split the manifest records, in [0, 1] (default: 0.2)")
    mp.add_argument("--quiet", action="store_true", help="no progress")
    mp.set_defaults(func=_maps)
    return parser


def _error_exit(e: BaseException) -> int:
    """Print ``e`` as one line; the exit code of its kind (2 rejected input, 1 runtime)."""
    from frontier_gym import ConfigError, MapFileError

    usage = isinstance(e, (ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError, ConfigError, MapFileError))
    message = one_line(str(e))
    if not usage and not isinstance(e, (OSError, RuntimeError, ImportError)):
        message = f"{type(e).__name__}: {message}" if message else type(e).__name__
    print(f"frontier-gym: error: {message or type(e).__name__}", file=sys.stderr)
    if os.environ.get("FRONTIER_GYM_TRACEBACK"):
        import traceback

        traceback.print_exception(e)
    return USAGE_ERROR if usage else RUNTIME_ERROR


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``frontier-gym``; returns the exit code (see the module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # `bench` without a subcommand is `bench step` (its options follow `bench` directly).
    if argv[:1] == ["bench"] and (len(argv) == 1 or argv[1] not in (*BENCH_COMMANDS, "-h", "--help")):
        argv.insert(1, "step")
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except SystemExit as e:  # usage errors, --help, --version: argparse has printed them
        return e.code if isinstance(e.code, int) else USAGE_ERROR
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("frontier-gym: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # noqa: BLE001 - nothing reaches the user as a traceback
        return _error_exit(e)


if __name__ == "__main__":
    sys.exit(main())
