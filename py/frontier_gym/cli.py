"""The ``frontier-gym`` command line: ``demo``, ``bench``, ``eval``, ``train`` and ``maps``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def _demo(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    import frontier_gym
    from frontier_gym._core import save_png
    from frontier_gym.agents import NearestFrontier

    overrides = {"episode": {"max_steps": args.steps}} if args.steps else {}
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
            config=(args.scenario or ["office"])[0],
            calls=args.steps or 50,
            repeats=args.repeats,
            json_path=args.json,
        )
        return 0
    if args.what == "ppo":
        from frontier_gym.bench_vector import run_ppo_benchmark

        run_ppo_benchmark(
            worlds=tuple(args.worlds or (8,)),
            config=(args.scenario or ["office"])[0],
            timesteps=args.steps or 4096,
            repeats=min(args.repeats, 3),
            json_path=args.json,
        )
        return 0
    if args.what == "detectors":
        from frontier_gym.bench_detectors import DEFAULT_SIZES, run_detector_benchmark

        run_detector_benchmark(
            sizes=tuple(args.size or DEFAULT_SIZES),
            steps=args.steps or 150,
            detectors=args.detector,
            large=args.large,
            json_path=args.json,
            plot_path=args.plot,
        )
        return 0
    from frontier_gym.bench import run_step_benchmark

    run_step_benchmark(
        scenarios=args.scenario or ["office"],
        steps=args.steps or 300,
        repeats=args.repeats,
        json_path=args.json,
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


def _add_dataset_flags(p: argparse.ArgumentParser, default_split: str) -> None:
    p.add_argument("--map-dir", default=None, metavar="DIR",
                   help="play on the maps of this folder (world.generator = \"dataset\")")
    p.add_argument("--split", choices=["all", "train", "test"], default=None,
                   help=f"with --map-dir: which maps (default: {default_split})")
    p.add_argument("--test-fraction", type=float, default=None,
                   help="with --map-dir: share of file names in the test split (default: 0.2)")
    p.add_argument("--map-resolution", type=float, default=None,
                   help="with --map-dir: metres per pixel of bare PGM/PNG maps")


def _maps(args: argparse.Namespace) -> int:
    from frontier_gym.maps import generate_maps

    manifest = generate_maps(args.out, args.count, args.seed, args.test_fraction, progress=not args.quiet)
    test = sum(m["split"] == "test" for m in manifest["maps"])
    print(f"wrote {manifest['count']} maps ({test} in the test split) and manifest.json to {args.out}")
    return 0


def _train(args: argparse.Namespace) -> int:
    from frontier_gym.train import evaluate, train

    overrides: dict[str, Any] = {"action": {"mode": args.action_mode}} if args.action_mode else {}
    overrides.update(dataset_overrides(args, "train"))
    # Models are compared on the test maps of a dataset (overrides win over train.json's).
    eval_overrides = {**overrides, **dataset_overrides(args, "test")}
    path = train(
        scenario=args.scenario,
        timesteps=args.timesteps,
        envs=args.envs,
        threads=args.threads,
        out=args.out,
        seed=args.seed,
        progress=not args.quiet,
        algo=args.algo,
        **overrides,
    )
    seeds = list(range(1000, 1000 + args.eval_seeds))
    trained_overrides = {k: v for k, v in eval_overrides.items() if k == "world"}
    trained = evaluate(str(path), args.scenario, seeds, args.eval_steps, **trained_overrides)
    random = evaluate(None, args.scenario, seeds, args.eval_steps, **eval_overrides)
    summary = {
        "model": str(path),
        "eval_seeds": seeds,
        "trained_explored": float(np.mean([r["explored_fraction"] for r in trained])),
        "random_explored": float(np.mean([r["explored_fraction"] for r in random])),
    }
    print(json.dumps(summary, indent=2))
    return 0


def _eval(args: argparse.Namespace) -> int:
    from pathlib import Path

    from frontier_gym.evaluate import evaluate

    agents = list(args.agent or ["utility:n=1", "utility:n=2", "nearest", "random"])
    agents += [f"model:{m}" for m in args.model or []]
    scenarios = list(args.scenario or ["office"])
    for scenario in scenarios:
        # Several scenarios: one sub-folder of --out (and of --gif) each.
        sub = (lambda d: str(Path(d) / Path(scenario).stem)) if len(scenarios) > 1 else (lambda d: d)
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
            **dataset_overrides(args, "test"),
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``frontier-gym``."""
    parser = argparse.ArgumentParser(prog="frontier-gym", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="run one episode with the nearest-frontier baseline and save the map")
    demo.add_argument("--scenario", default="office", help="shipped scenario name or path to a TOML file (default: office)")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--steps", type=int, default=0, help="step budget (default: the scenario's episode.max_steps)")
    demo.add_argument("--out", default="frontier_gym_demo.png", help="PNG of the final map")
    demo.add_argument("--show-truth", action="store_true", help="draw unseen walls too")
    demo.add_argument("--json", action="store_true", help="print the summary as JSON")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=_demo)

    bench = sub.add_parser(
        "bench", help="`step`: env.step vs the Rust step and its stages; `detectors`: every frontier detector; "
        "`vector`: the native vector env vs SB3's DummyVecEnv/SubprocVecEnv; `ppo`: PPO training steps/s on each"
    )
    bench.add_argument("what", nargs="?", choices=["step", "detectors", "vector", "ppo"], default="step")
    bench.add_argument("--scenario", action="append", help="step: scenario(s) to measure (default: office)")
    bench.add_argument("--steps", type=int, default=0, help="steps per run (default: step 300, detectors 150; ppo: timesteps, 4096)")
    bench.add_argument("--repeats", type=int, default=5, help="step: repetitions; medians are reported")
    bench.add_argument("--size", type=int, action="append", help="detectors: map side in cells (repeatable; default 256..4096)")
    bench.add_argument("--detector", action="append", help="detectors: backend(s) to run (default: all)")
    bench.add_argument("--large", action="store_true", help="detectors: add the L case, 4000² cells (200 × 200 m)")
    bench.add_argument("--plot", default=None, help="detectors: write a log-log PNG of time vs map size (needs matplotlib)")
    bench.add_argument("--worlds", type=int, action="append", help="vector, ppo: numbers of worlds (repeatable; default 1..64, ppo 8)")
    bench.add_argument("--json", default=None, help="also write the results to this JSON file")
    bench.set_defaults(func=_bench)

    ev = sub.add_parser("eval", help="baselines (and SB3 models) on the same scenario and seeds: table, CSV/JSON, PNG")
    ev.add_argument("--scenario", action="append", help="scenario name or TOML path (repeatable; default: office)")
    ev.add_argument("--robots", type=int, default=None, help="team size (default: the scenario's robot count)")
    ev.add_argument("--agent", action="append", help="utility[:n=N] | exponential[:lam=L] | nearest | random (repeatable)")
    ev.add_argument("--model", action="append", help="an SB3 PPO model file (single robot) to evaluate too")
    ev.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ev.add_argument("--steps", type=int, default=1000)
    ev.add_argument("--out", default="eval", help="folder for runs.csv, runs.json, coverage.png")
    ev.add_argument("--gif", default=None, metavar="DIR", help="also write each agent's first-seed episode as DIR/<agent>.gif (needs Pillow)")
    ev.add_argument(
        "--gif-every", type=int, default=0, metavar="K",
        help="GIF frame every K steps (default: enough steps per frame for at most 300 frames over --steps)",
    )
    ev.add_argument("--quiet", action="store_true")
    _add_dataset_flags(ev, "test")
    ev.set_defaults(func=_eval)

    tr = sub.add_parser(
        "train", help="train PPO (MaskablePPO in the frontier action mode) on the native vector env, then compare it with random actions"
    )
    tr.add_argument("--scenario", default="office")
    tr.add_argument("--timesteps", type=int, default=50_000)
    tr.add_argument("--envs", type=int, default=4)
    tr.add_argument("--threads", type=int, default=0, help="0: one per core")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--out", default="runs/ppo", help="folder for model.zip, checkpoints, logs, curve")
    tr.add_argument("--action-mode", choices=["velocity", "discrete", "frontier", "waypoint"], default=None,
                    help="override the scenario's action.mode")
    tr.add_argument("--algo", choices=["auto", "ppo", "maskable_ppo"], default="auto",
                    help="auto: MaskablePPO (sb3-contrib) in the frontier mode, PPO otherwise")
    tr.add_argument("--eval-seeds", type=int, default=5)
    tr.add_argument("--eval-steps", type=int, default=300)
    tr.add_argument("--quiet", action="store_true")
    _add_dataset_flags(tr, "train")
    tr.set_defaults(func=_train)

    mp = sub.add_parser("maps", help="write a dataset of procedural buildings as ROS maps (YAML + PGM) with a manifest")
    mp.add_argument("--out", required=True, metavar="DIR", help="folder to write NNN_<style>.yaml/.pgm and manifest.json into")
    mp.add_argument("--count", type=int, default=50)
    mp.add_argument("--seed", type=int, default=0)
    mp.add_argument("--test-fraction", type=float, default=0.2, help="the split the manifest records (default: 0.2)")
    mp.add_argument("--quiet", action="store_true")
    mp.set_defaults(func=_maps)

    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, FileNotFoundError, RuntimeError) as e:
        print(f"frontier-gym: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
