"""Vector benchmark: the native batch against stable-baselines3's DummyVecEnv and SubprocVecEnv.

Run as ``frontier-gym bench vector``. For each number of worlds it measures environment steps
per second (worlds × calls per second, median over repeats, random actions, resets included) of
:class:`ExploreVectorEnv` on 1 and 2 threads, and of SB3's ``DummyVecEnv`` and
``SubprocVecEnv`` over the single :class:`ExploreEnv`, all in the same run.
"""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from frontier_gym.core.notices import progress_bar

DEFAULT_WORLDS = (1, 2, 4, 8, 16, 32, 64)


def _rate(step: Callable[[np.ndarray], Any], n: int, calls: int, repeats: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(repeats):
        actions = rng.uniform(-1, 1, size=(calls, n, 2)).astype(np.float32)
        start = time.perf_counter()
        for a in actions:
            step(a)
        samples.append(n * calls / (time.perf_counter() - start))
    return statistics.median(samples)


def run_vector_benchmark(
    worlds: tuple[int, ...] = DEFAULT_WORLDS,
    config: str = "office",
    calls: int = 50,
    repeats: int = 3,
    subproc_max: int = 16,
    json_path: str | None = None,
) -> list[dict[str, Any]]:
    """Steps per second of each vectorization per number of worlds; prints one table."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from frontier_gym.envs.explore import ExploreEnv
    from frontier_gym.envs.vector import ExploreVectorEnv

    rows = []
    for n in worlds:
        row: dict[str, Any] = {"worlds": n, "config": config}
        for threads in (1, 2):
            venv = ExploreVectorEnv(n, config, threads=threads)
            venv.reset(seed=0)
            row[f"native_{threads}t"] = _rate(lambda a: venv.step(a), n, calls, repeats)
        dummy = DummyVecEnv([lambda: ExploreEnv(config) for _ in range(n)])
        dummy.seed(0)
        dummy.reset()
        row["dummy"] = _rate(lambda a: dummy.step(a), n, calls, repeats)
        dummy.close()
        if n <= subproc_max:
            sub = SubprocVecEnv([lambda: ExploreEnv(config) for _ in range(n)])
            sub.seed(0)
            sub.reset()
            row["subproc"] = _rate(lambda a: sub.step(a), n, calls, repeats)
            sub.close()
        else:
            row["subproc"] = None
        row["native_vs_subproc"] = row["native_2t"] / row["subproc"] if row["subproc"] else None
        row["threads_2_vs_1"] = row["native_2t"] / row["native_1t"]
        rows.append(row)
    print(f"environment steps per second ({config}; median of {repeats} × {calls} calls, random actions)")
    print(f"{'worlds':>7}{'native 1t':>11}{'native 2t':>11}{'Dummy':>9}{'Subproc':>9}{'2t/1t':>7}{'2t/Subproc':>11}")
    for r in rows:
        subproc = f"{r['subproc']:.0f}" if r["subproc"] else "-"
        ratio = f"{r['native_vs_subproc']:.2f}" if r["native_vs_subproc"] else "-"
        print(
            f"{r['worlds']:>7}{r['native_1t']:>11.0f}{r['native_2t']:>11.0f}{r['dummy']:>9.0f}{subproc:>9}"
            f"{r['threads_2_vs_1']:>7.2f}{ratio:>11}"
        )
    if json_path:
        with open(json_path, "w") as f:
            json.dump(rows, f, indent=2)
    return rows


def run_ppo_benchmark(
    worlds: tuple[int, ...] = (8,),
    config: str = "office",
    timesteps: int = 4096,
    repeats: int = 3,
    json_path: str | None = None,
    frontier: bool = False,
    **overrides: Any,
) -> list[dict[str, Any]]:
    """End-to-end PPO training steps per second (rollouts and updates), same PPO settings, same
    run, runs interleaved: on the native batch with SB3's default extractor (a NatureCNN per
    image) and with :class:`~frontier_gym.training.extractor.ExplorationExtractor` (the default of
    ``frontier-gym train``), and, with the latter, on SB3's ``DummyVecEnv`` and
    ``SubprocVecEnv`` over the single env. With ``frontier``, also MaskablePPO in the
    ``frontier`` action mode on the native batch: ``MultiInputPolicy`` with NatureCNN against
    :class:`~frontier_gym.training.row_policy.FrontierRowPolicy` (a second table). The base columns are
    PPO's: use a scenario whose action mode is not ``frontier``. Medians of ``repeats`` runs."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.torch_layers import CombinedExtractor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from frontier_gym.core.spec import merged
    from frontier_gym.envs.explore import ExploreEnv
    from frontier_gym.sb3.vec_env import ExploreVecEnv
    from frontier_gym.training.extractor import ExplorationExtractor, default_policy_kwargs, training_callbacks
    from frontier_gym.training.train import pooled_maps_kwargs

    def one_run(make: Callable[[], Any], extractor: type | None, seed: int, pipeline: bool) -> float:
        venv = make()
        venv.seed(seed)
        algo: Any = PPO
        algo_name, policy_name = "ppo", "MultiInputPolicy"
        policy: Any = policy_name
        # Each extractor as its users get it: SB3's default, or frontier-gym train's.
        policy_kwargs = default_policy_kwargs() if extractor is ExplorationExtractor else {"features_extractor_class": extractor}
        if venv.get_attr("action_mode", [0])[0] == "frontier":
            from sb3_contrib import MaskablePPO

            algo, algo_name = MaskablePPO, "maskable_ppo"
            if extractor is None:
                from frontier_gym.training.row_policy import FrontierRowPolicy

                policy, policy_name, policy_kwargs = FrontierRowPolicy, "FrontierRowPolicy", {}
        # frontier-gym train's pipeline: block means in the rollout buffer, its callbacks.
        buffer = pooled_maps_kwargs(algo_name, policy_name, policy_kwargs) if pipeline else {}
        model = algo(
            policy, venv, n_steps=128, batch_size=256, n_epochs=2, seed=seed, device="cpu", verbose=0,
            policy_kwargs=policy_kwargs, **buffer,
        )
        start = time.perf_counter()
        model.learn(total_timesteps=timesteps, callback=training_callbacks() if pipeline else None)
        rate = model.num_timesteps / (time.perf_counter() - start)
        venv.close()
        return rate

    import torch

    rows = []
    for n in worlds:
        single: list[Callable[[], Any]] = [lambda: ExploreEnv(config, **overrides) for _ in range(n)]
        def native() -> Any:
            return ExploreVecEnv(n, config, threads=0, **overrides)

        # The extractor of each run (None: FrontierRowPolicy, which brings its own) and whether
        # it runs in frontier-gym train's pipeline (pooled-maps buffer, training_callbacks).
        runs: dict[str, tuple[Callable[[], Any], type | None, bool]] = {
            "native_nature_cnn": (native, CombinedExtractor, False),
            "native": (native, ExplorationExtractor, True),
            "native_extractor_only": (native, ExplorationExtractor, False),
            "dummy": (lambda: DummyVecEnv(single), ExplorationExtractor, True),
            "subproc": (lambda: SubprocVecEnv(single), ExplorationExtractor, True),
        }
        if frontier:
            framed = merged(overrides, {"action": {"mode": "frontier"}})
            runs["frontier_nature_cnn"] = (lambda: ExploreVecEnv(n, config, threads=0, **framed), CombinedExtractor, False)
            runs["frontier_rows"] = (lambda: ExploreVecEnv(n, config, threads=0, **framed), None, True)
        samples: dict[str, list[float]] = {k: [] for k in runs}
        # Minutes of training: a bar on a terminal, so the run is not silent.
        with progress_bar(repeats * len(runs), unit="run", desc=f"bench ppo, {n} worlds") as bar:
            for rep in range(repeats):  # interleaved, so that load on the machine hits every column alike
                for key, (make, extractor, pipeline) in runs.items():
                    bar.set_postfix_str(key)
                    samples[key].append(one_run(make, extractor, rep, pipeline))
                    bar.update(1)
        row: dict[str, Any] = {"worlds": n, "config": config, "timesteps": timesteps, "torch_threads": torch.get_num_threads()}
        row.update({k: statistics.median(v) for k, v in samples.items()})
        row["extractor_vs_nature_cnn"] = row["native"] / row["native_nature_cnn"]
        row["extractor_only_vs_nature_cnn"] = row["native_extractor_only"] / row["native_nature_cnn"]
        row["native_vs_dummy"] = row["native"] / row["dummy"]
        row["native_vs_subproc"] = row["native"] / row["subproc"]
        if frontier:
            row["rows_vs_nature_cnn"] = row["frontier_rows"] / row["frontier_nature_cnn"]
        rows.append(row)
    print(f"PPO training steps per second ({config}; MultiInputPolicy, n_steps 128, batch 256, 2 epochs; "
          f"median of {repeats} interleaved runs of {timesteps} steps)")
    print("NatureCNN: SB3's default; train: frontier-gym train's pipeline (extractor, pooled-maps buffer, "
          "training_callbacks); extractor: the extractor alone")
    print(f"{'worlds':>7}{'NatureCNN':>11}{'train':>8}{'ratio':>7}{'extractor':>11}{'ratio':>7}"
          f"{'Dummy':>9}{'Subproc':>9}{'/Dummy':>8}{'/Subproc':>10}")
    for r in rows:
        print(f"{r['worlds']:>7}{r['native_nature_cnn']:>11.0f}{r['native']:>8.0f}{r['extractor_vs_nature_cnn']:>7.2f}"
              f"{r['native_extractor_only']:>11.0f}{r['extractor_only_vs_nature_cnn']:>7.2f}"
              f"{r['dummy']:>9.0f}{r['subproc']:>9.0f}{r['native_vs_dummy']:>8.2f}{r['native_vs_subproc']:>10.2f}")
    if frontier:
        print("MaskablePPO, frontier action mode, native batch")
        print(f"{'worlds':>7}{'NatureCNN':>11}{'row policy':>12}{'ratio':>7}")
        for r in rows:
            print(f"{r['worlds']:>7}{r['frontier_nature_cnn']:>11.0f}{r['frontier_rows']:>12.0f}{r['rows_vs_nature_cnn']:>7.2f}")
    if json_path:
        with open(json_path, "w") as f:
            json.dump(rows, f, indent=2)
    return rows
