"""RLlib benchmark: sampling with the native batch against RLlib's default sync vectorization,
and end-to-end PPO, all in one run.

Run as ``frontier-gym bench rllib``. For 1 and 2 remote env runners of ``worlds`` worlds each,
it measures the env steps per second the runners sample together (``EnvRunner.sample`` on every
runner at once, the ExploreRLModule choosing the actions, resets included; median over
repeats) with each runner's worlds as one native :class:`ExploreVectorEnv`
(``gym_env_vectorize_mode="vector_entry_point"``) and as RLlib's default ``SyncVectorEnv`` of
single :class:`ExploreEnv` (``"sync"``); then PPO training iterations with the native batch
(env steps per second of sampling and learning together).
"""

from __future__ import annotations

import json
import statistics
import time
from typing import Any

DEFAULT_RUNNERS = (1, 2)


def _sampling_rate(algo: Any, steps: int, repeats: int) -> float:
    group = algo.env_runner_group

    def sample(runner: Any) -> int:
        return sum(len(e) for e in runner.sample(num_timesteps=steps, random_actions=False))

    group.foreach_env_runner(sample, local_env_runner=False)  # warm-up: first resets, module build
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        total = sum(group.foreach_env_runner(sample, local_env_runner=False))
        rates.append(total / (time.perf_counter() - start))
    return statistics.median(rates)


def run_rllib_benchmark(
    runners: tuple[int, ...] = DEFAULT_RUNNERS,
    worlds: int = 4,
    config: str = "office",
    steps: int = 512,
    repeats: int = 3,
    iterations: int = 3,
    action_mode: str = "frontier",
    json_path: str | None = None,
) -> list[dict[str, Any]]:
    """One row per number of env runners; prints a table (and writes ``json_path``)."""
    import ray

    from frontier_gym import rllib

    overrides = {"action": {"mode": action_mode}}
    ray.init(num_cpus=max(runners), include_dashboard=False, log_to_driver=False)
    rows = []
    try:
        for n in runners:
            row: dict[str, Any] = {"config": config, "action_mode": action_mode, "env_runners": n, "worlds_per_runner": worlds}
            for vectorize in ("native", "sync"):
                algo = rllib.ppo_config(config, overrides, env_runners=n, envs_per_runner=worlds, vectorize=vectorize).build_algo()
                try:
                    # Steps per runner and call: `steps` env steps over all of its worlds.
                    row[f"sample_{vectorize}"] = _sampling_rate(algo, steps, repeats)
                    if vectorize == "native":
                        warm = algo.train()  # warm-up iteration
                        start = time.perf_counter()
                        for _ in range(iterations):
                            result = algo.train()
                        sampled = result["num_env_steps_sampled_lifetime"] - warm["num_env_steps_sampled_lifetime"]
                        row["ppo_native"] = float(sampled) / (time.perf_counter() - start)
                finally:
                    algo.stop()
            row["speedup"] = row["sample_native"] / row["sample_sync"]
            rows.append(row)
    finally:
        ray.shutdown()
    print(f"{config}, {action_mode} actions, {worlds} worlds per env runner; env steps/s (median of {repeats})")
    print(f"{'env runners':>12}{'native batch':>16}{'RLlib sync':>14}{'speed-up':>10}{'PPO (native)':>16}")
    for r in rows:
        print(f"{r['env_runners']:>12}{r['sample_native']:>16.0f}{r['sample_sync']:>14.0f}{r['speedup']:>9.2f}x{r['ppo_native']:>16.0f}")
    if json_path:
        with open(json_path, "w") as f:
            json.dump(rows, f, indent=2)
    return rows
