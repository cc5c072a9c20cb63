"""``frontier-gym demo``: one episode of the nearest-frontier baseline, a summary and a PNG of the map."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from frontier_gym.cli.args import (
    SEED_MAX,
    STEPS_MAX,
    add_frontier_flags,
    frontier_overrides,
    int_in,
    out_file,
    scenario_arg,
)
from frontier_gym.core.notices import progress_bar


def add_parser(sub: Any) -> None:
    """Add the ``demo`` subcommand to ``sub``."""
    demo = sub.add_parser("demo", help="run one episode with the nearest-frontier baseline and save the map",
                          description="One episode with the nearest-frontier baseline: a progress bar, a summary, a PNG of the map.")
    demo.add_argument("--scenario", type=scenario_arg, default="office", help="shipped scenario name or path to a TOML file (default: office)")
    demo.add_argument("--seed", type=int_in(0, SEED_MAX), default=0, help="episode seed, in [0, 2^64) (default: 0)")
    demo.add_argument("--steps", type=int_in(0, STEPS_MAX), default=0, help="step budget (default 0: the scenario's episode.max_steps)")
    demo.add_argument("--out", type=out_file(".png"), default="frontier_gym_demo.png", metavar="FILE.png",
                      help="PNG of the final map (default: frontier_gym_demo.png)")
    demo.add_argument("--show-truth", action="store_true", help="draw unseen walls too")
    add_frontier_flags(demo)
    demo.add_argument("--json", action="store_true", help="print the summary as JSON")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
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
    with progress_bar(env.sim.max_steps, unit="step", desc=f"{env.sim.name} seed {args.seed}", enabled=not args.quiet) as bar:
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
    frame = env.render()
    assert frame is not None  # render_mode="rgb_array"
    save_png(out, frame)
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
