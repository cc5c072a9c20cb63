"""RLlib benchmark: sampling with the native batch against RLlib's default sync vectorization,
and end-to-end PPO, all in one run.

Run as ``frontier-gym bench rllib``. For 1 and 2 remote env runners of ``worlds`` worlds each,
it measures the env steps per second the runners sample together (``EnvRunner.sample`` on every
runner at once, the ExploreRLModule choosing the actions, resets included; median over
repeats), with the mean milliseconds of one vector-env step and of one module forward pass, with each runner's worlds as one native :class:`ExploreVectorEnv`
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


def _timer(runner: Any, name: str) -> float:
    """Seconds of one vector-env step or one module forward pass: the runner's moving mean."""
    stat = runner.get_metrics().get(name)
    return float(stat.peek()) if hasattr(stat, "peek") else float(stat or 0.0)


def _sampling_rate(algo: Any, steps: int, repeats: int) -> tuple[float, float, float]:
    """Env steps/s of all remote runners sampling at once (median), and the mean ms per
    vector-env step and per module forward pass (where a runner's time goes)."""
    group = algo.env_runner_group

    def sample(runner: Any) -> int:
        return sum(len(e) for e in runner.sample(num_timesteps=steps, random_actions=False))

    group.foreach_env_runner(sample, local_env_runner=False)  # warm-up: first resets, module build
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        total = sum(group.foreach_env_runner(sample, local_env_runner=False))
        rates.append(total / (time.perf_counter() - start))
    env = statistics.fmean(group.foreach_env_runner(lambda r: _timer(r, "env_step_timer"), local_env_runner=False))
    module = statistics.fmean(group.foreach_env_runner(lambda r: _timer(r, "rlmodule_inference_timer"), local_env_runner=False))
    return statistics.median(rates), 1e3 * env, 1e3 * module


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

    from frontier_gym import rllib  # first: without Ray, its error names the extra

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
                    rate, env_ms, module_ms = _sampling_rate(algo, steps, repeats)
                    row[f"sample_{vectorize}"] = rate
                    row[f"env_step_ms_{vectorize}"] = env_ms
                    row[f"module_ms_{vectorize}"] = module_ms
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
    print(f"{'env runners':>12}{'native batch':>14}{'RLlib sync':>12}{'speed-up':>10}{'PPO (native)':>14}"
          f"{'env ms native/sync':>20}{'module ms':>11}")
    for r in rows:
        print(f"{r['env_runners']:>12}{r['sample_native']:>14.0f}{r['sample_sync']:>12.0f}{r['speedup']:>9.2f}x{r['ppo_native']:>14.0f}"
              f"{r['env_step_ms_native']:>11.2f} / {r['env_step_ms_sync']:<6.2f}{r['module_ms_native']:>11.2f}")
    if json_path:
        with open(json_path, "w") as f:
            json.dump(rows, f, indent=2)
    return rows
