"""``frontier-gym bench``: the speed and memory benchmarks of :mod:`frontier_gym.speed`."""

from __future__ import annotations

import argparse
from typing import Any

from frontier_gym.cli.args import (
    RUNTIME_ERROR,
    STEPS_MAX,
    add_json,
    detector_arg,
    float_in,
    int_in,
    out_file,
    scenario_arg,
)

#: ``bench`` subcommands (``bench`` alone is ``bench step``).
BENCH_COMMANDS = ("step", "detectors", "vector", "ppo", "soak", "rllib")


def add_parser(sub: Any) -> None:
    """Add the ``bench`` subcommand to ``sub``."""
    bench = sub.add_parser(
        "bench", help="speed: `step` (default), `detectors`, `vector`, `ppo`; `soak`: memory over a long run",
        description="Benchmarks. Without a subcommand: `step`. \"frontier-gym bench WHAT --help\" describes each.",
    )
    bsub = bench.add_subparsers(dest="what", required=True, metavar="WHAT")
    step = bsub.add_parser("step", help="env.step against the Rust step and each of its stages",
                           description="Python env.step against the Rust step and each stage, medians over repeats.")
    step.add_argument("--scenario", type=scenario_arg, action="append", help="scenario(s) to measure (repeatable; default: office)")
    step.add_argument("--steps", type=int_in(1, STEPS_MAX), default=300, help="steps per run (default: 300)")
    step.add_argument("--repeats", type=int_in(1, 1000), default=5, help="runs; medians are reported (default: 5)")
    step.add_argument("--safe-region", action="store_true",
                      help="each scenario also with frontier.model = \"safe_region\", and its step's ratio to the standard one")
    add_json(step)

    det = bsub.add_parser("detectors", help="every frontier detector on the same trajectories, by map size",
                          description="One nearest-frontier trajectory per map size replayed through every "
                          "frontier detector: agreement, time per step, speed-up over naive.")
    det.add_argument("--size", type=int_in(40, 8192), action="append", metavar="CELLS",
                     help="map side in cells, in [40, 8192] (repeatable; default 256, 512, 1024, 2048, 4096)")
    det.add_argument("--detector", type=detector_arg, action="append", help="backend(s) to run (repeatable; default: all)")
    det.add_argument("--large", action="store_true", help="add the L case, 4000^2 cells (200 x 200 m)")
    det.add_argument("--steps", type=int_in(1, 1_000_000), default=150, help="steps per trajectory (default: 150)")
    det.add_argument("--plot", type=out_file(".png"), default=None, metavar="FILE.png",
                     help="write a log-log PNG of time vs map size (needs matplotlib)")
    add_json(det)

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
        p.add_argument("--scenario", type=scenario_arg, default="office", help="scenario (default: office)")
        p.add_argument("--worlds", type=int_in(1, 1024), action="append", metavar="N",
                       help=f"number of worlds, in [1, 1024] (repeatable; default {default_worlds})")
        p.add_argument("--steps", type=int_in(1, 10**9), default=50 if p is vec else 4096, help=steps_help)
        p.add_argument("--repeats", type=int_in(1, 1000), default=repeats, help=f"runs; medians are reported (default: {repeats})")
        add_json(p)
    ppo.add_argument("--frontier", action="store_true",
                     help="also MaskablePPO in the frontier action mode: NatureCNN against the per-row scoring policy")

    from frontier_gym.speed.soak import CALLS, STEPS, THRESHOLD, WARMUP, WORLDS

    soak = bsub.add_parser(
        "soak", help="memory over a long run: RSS growth after warm-up of single-env steps and vector calls",
        description=f"Steps one env {STEPS} times and a vector env {CALLS} times (resetting as episodes end) and "
        f"reports the resident memory (RSS) growth after the warm-up; exit 1 when it reaches {THRESHOLD:.0%}.",
    )
    soak.add_argument("--scenario", type=scenario_arg, default="office", help="scenario (default: office)")
    soak.add_argument("--steps", type=int_in(1, 10**9), default=STEPS, help=f"single-env steps (default: {STEPS})")
    soak.add_argument("--calls", type=int_in(1, 10**9), default=CALLS, help=f"vector env calls (default: {CALLS})")
    soak.add_argument("--worlds", dest="worlds_count", type=int_in(1, 1024), default=WORLDS,
                      help=f"worlds of the vector env (default: {WORLDS})")
    soak.add_argument("--warmup", type=float_in(0.0, 0.9), default=WARMUP,
                      help=f"share of each run before the baseline RSS is taken, in [0, 0.9] (default: {WARMUP})")
    add_json(soak)
    rl = bsub.add_parser("rllib", help="RLlib sampling: the native batch against RLlib's sync vectorization; PPO steps/s",
                         description="Env steps per second sampled by 1 and 2 RLlib env runners with the native batch and "
                         "with RLlib's default sync vectorization, then end-to-end PPO (needs frontier-gym[rllib]).")
    rl.add_argument("--scenario", type=scenario_arg, default="office", help="single-robot scenario (default: office)")
    rl.add_argument("--env-runners", type=int_in(1, 64), action="append", metavar="N",
                    help="remote env runners, one CPU each (repeatable; default 1, 2)")
    rl.add_argument("--worlds", type=int_in(1, 1024), default=4, metavar="M", help="worlds per env runner (default: 4)")
    rl.add_argument("--steps", type=int_in(1, 10**9), default=512, help="env steps per runner per measurement (default: 512)")
    rl.add_argument("--repeats", type=int_in(1, 1000), default=3, help="measurements; medians are reported (default: 3)")
    rl.add_argument("--iterations", type=int_in(1, 1000), default=3, help="PPO iterations timed after one warm-up (default: 3)")
    add_json(rl)
    for p in (bench, step, det, vec, ppo, soak, rl):
        p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.what == "vector":
        from frontier_gym.speed.vector import DEFAULT_WORLDS, run_vector_benchmark

        run_vector_benchmark(
            worlds=tuple(args.worlds or DEFAULT_WORLDS),
            config=args.scenario,
            calls=args.steps,
            repeats=args.repeats,
            json_path=args.json,
        )
    elif args.what == "ppo":
        from frontier_gym.speed.vector import run_ppo_benchmark

        run_ppo_benchmark(
            worlds=tuple(args.worlds or (8,)),
            config=args.scenario,
            timesteps=args.steps,
            repeats=args.repeats,
            json_path=args.json,
            frontier=args.frontier,
        )
    elif args.what == "detectors":
        from frontier_gym.speed.detectors import DEFAULT_SIZES, run_detector_benchmark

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
        from frontier_gym.speed.rllib import run_rllib_benchmark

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
        from frontier_gym.speed.soak import run_soak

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
        from frontier_gym.speed.step import run_step_benchmark

        run_step_benchmark(
            scenarios=args.scenario or ["office"],
            steps=args.steps,
            repeats=args.repeats,
            json_path=args.json,
            safe_region=args.safe_region,
        )
    return 0
