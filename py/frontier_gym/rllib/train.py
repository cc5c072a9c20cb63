"""Training with Ray RLlib (PPO, new API stack): ``frontier-gym train --engine rllib``.

A run folder gets what the stable-baselines3 path writes, in RLlib's terms: ``train.json`` (the
same record: scenario, algorithm, hyperparameters, module arguments, overrides), ``policy.pt``
(the final RLModule's weights, tensors only), ``checkpoint/`` (RLlib's checkpoint of the final
algorithm, to resume training; ``checkpoints/iter_NNNN/`` every ``checkpoint_every``
iterations), ``progress.csv`` (one row per iteration) and ``learning_curve.png``. Every checkpoint
folder also holds its own ``policy.pt`` and ``train.json``, so ``frontier-gym eval --model
CHECKPOINT`` loads the weights without unpickling anything (RLlib's own files are pickles).
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym.core.notices import progress_bar, pyplot
from frontier_gym.core.spec import shown
from frontier_gym.models.folder import META_FILE, META_FORMAT, POLICY_FILE
from frontier_gym.rllib.policy import RLlibPolicy, is_checkpoint, load_policy

# The loader lives in `frontier_gym.rllib.policy`; re-exported beside the writer.
__all__ = ["RLlibPolicy", "is_checkpoint", "load_policy", "save", "train"]

CHECKPOINT_DIR = "checkpoint"
PROGRESS_FILE = "progress.csv"
#: PPO settings ``train.json`` records (the arguments of :func:`frontier_gym.rllib.ppo_config`).
ALGO_KWARGS = ("rollout_length", "minibatch_size", "epochs")


def init_ray(address: str | None, env_runners: int) -> None:
    """Connect to the cluster at ``address`` (``"auto"``: the one this machine belongs to), or
    start a local Ray with one CPU per env runner; a Ray already initialized is kept."""
    import logging

    import ray

    if ray.is_initialized():
        return
    # Ray's and RLlib's notices (API stack, deprecations) would bury the progress bar.
    logging.getLogger("ray").setLevel(logging.ERROR)
    if address and address != "auto":
        check_reachable(address)
    try:
        if address:
            ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
        else:
            ray.init(num_cpus=max(1, int(env_runners)), include_dashboard=False, log_to_driver=False,
                     logging_level=logging.ERROR)
    except ConnectionError as e:
        raise RuntimeError(f"no Ray cluster at {address}: start one with `ray start --head` ({e})") from e


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """``HOST:PORT`` accepts connections; otherwise a one-line error now (Ray itself retries for
    minutes before it gives up)."""
    import socket

    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address {shown(address)}: allowed: HOST:PORT of the head node (as `ray start --head` prints it) or auto")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as e:
        raise RuntimeError(
            f"no Ray cluster at {address} ({e.strerror or type(e).__name__}): start one with `ray start --head --port {port}` "
            "on that machine, or check the address and the firewall"
        ) from None


def _record(
    scenario: str, overrides: dict[str, Any], model_config: dict[str, Any], algo_kwargs: dict[str, Any],
    timesteps: int, env_runners: int, envs_per_runner: int, multi_agent: bool, seed: int, robots: int | None,
) -> dict[str, Any]:
    return {
        "format": META_FORMAT,
        "engine": "rllib",
        "scenario": scenario,
        "algo": "ppo",
        "policy": "ExploreRLModule",
        "model_file": CHECKPOINT_DIR,
        "policy_file": POLICY_FILE,
        "algo_kwargs": algo_kwargs,
        "policy_kwargs": model_config,
        "timesteps": timesteps,
        "envs": max(env_runners, 1) * envs_per_runner,
        "env_runners": env_runners,
        "envs_per_runner": envs_per_runner,
        "multi_agent": multi_agent,
        "robots": robots,
        "seed": seed,
        "overrides": overrides,
    }


def save(algo: Any, folder: Path, record: dict[str, Any]) -> Path:
    """RLlib's checkpoint of ``algo`` in ``folder``, with ``policy.pt`` (the policy's weights,
    tensors only) and ``train.json`` beside it."""
    import torch

    from frontier_gym.rllib import SHARED_POLICY

    folder.mkdir(parents=True, exist_ok=True)
    algo.save_to_path(str(folder.absolute()))
    module = algo.get_module(SHARED_POLICY if record["multi_agent"] else None)
    torch.save(module.state_dict(), folder / POLICY_FILE)
    (folder / META_FILE).write_text(json.dumps({**record, "model_file": "."}, indent=2))
    return folder


def _progress(total: int, quiet: bool) -> Any:
    return progress_bar(total, unit="step", desc="train (rllib)", enabled=not quiet)


def train(
    scenario: str = "office",
    timesteps: int = 20_000,
    env_runners: int = 2,
    envs_per_runner: int = 4,
    out: str = "runs/rllib",
    seed: int = 0,
    address: str | None = None,
    multi_agent: bool = False,
    robots: int | None = None,
    checkpoint_every: int = 10,
    progress: bool = True,
    rollout_length: int = 64,
    minibatch_size: int = 128,
    epochs: int = 2,
    model_config: dict[str, Any] | None = None,
    **overrides: Any,
) -> Path:
    """PPO with :class:`~frontier_gym.rllib.ExploreRLModule` until ``timesteps`` env steps are
    sampled; returns ``policy.pt`` of the run folder ``out`` (see the module docstring).

    ``multi_agent``: every robot of ``scenario`` (``hotel``, ``warehouse``; ``robots`` sets the
    team size) acts with one shared policy. ``address``: the Ray cluster to run on (None: a
    local Ray); the learner runs in this process, the env runners on the cluster's nodes, and
    every file is written here.
    """
    from frontier_gym import rllib

    if int(timesteps) < 1:
        raise ValueError(f"timesteps must be at least 1, got {timesteps}")
    if int(checkpoint_every) < 1:
        raise ValueError(f"checkpoint_every must be at least 1, got {checkpoint_every}")
    from frontier_gym._core import scenario_robots

    if not multi_agent and scenario_robots(scenario) != 1:
        raise ValueError(f"scenario {shown(scenario)} has {scenario_robots(scenario)} robots: train it with --multi-agent")
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    algo_kwargs: dict[str, Any] = {"rollout_length": int(rollout_length), "minibatch_size": int(minibatch_size), "epochs": int(epochs)}
    config = rllib.ppo_config(
        scenario, overrides, env_runners=env_runners, envs_per_runner=envs_per_runner, multi_agent=multi_agent,
        seed=seed, model_config=model_config, callbacks=rllib.NodeSteps, robots=robots, **algo_kwargs,
    )
    module_config = dict(config.rl_module_spec.rl_module_specs[rllib.SHARED_POLICY].model_config) if multi_agent else dict(
        config.rl_module_spec.model_config
    )
    record = _record(scenario, overrides, module_config, algo_kwargs, int(timesteps), int(env_runners),
                     int(envs_per_runner), bool(multi_agent), int(seed), robots)
    init_ray(address, env_runners)
    import ray

    cpus = int(ray.cluster_resources().get("CPU", 0))
    if int(env_runners) > cpus:
        # RLlib would wait forever for the CPUs of env runners that cannot be placed.
        raise ValueError(f"{env_runners} env runners need {env_runners} CPUs (one each); the Ray cluster has {cpus}")
    algo = config.build_algo()
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    steps = 0
    try:
        with _progress(int(timesteps), not progress) as bar:
            while steps < timesteps:
                result = algo.train()
                runners = result.get("env_runners", {})
                new_steps = int(result.get("num_env_steps_sampled_lifetime", 0))
                bar.update(min(new_steps, int(timesteps)) - min(steps, int(timesteps)))
                steps = new_steps
                row: dict[str, Any] = {
                    "iteration": int(result["training_iteration"]),
                    "env_steps": steps,
                    "episodes": int(runners.get("num_episodes_lifetime", 0)),
                    "episode_return_mean": float(runners.get("episode_return_mean", np.nan)),
                    "episode_len_mean": float(runners.get("episode_len_mean", np.nan)),
                    "seconds": round(time.perf_counter() - start, 3),
                    "sampling_nodes": " ".join(sorted(rllib.node_steps(result))),
                }
                rows.append(row)
                ret = row["episode_return_mean"]  # NaN until an episode has finished
                bar.set_postfix(ep_return="-" if math.isnan(ret) else f"{ret:.1f}", it=row["iteration"])
                if row["iteration"] % int(checkpoint_every) == 0:
                    save(algo, out_dir / "checkpoints" / f"iter_{row['iteration']:04d}", record)
        final = out_dir / CHECKPOINT_DIR
        if final.exists():
            shutil.rmtree(final)
        save(algo, final, record)
    finally:
        algo.stop()
    shutil.copyfile(final / POLICY_FILE, out_dir / POLICY_FILE)
    (out_dir / META_FILE).write_text(json.dumps(record, indent=2))
    with (out_dir / PROGRESS_FILE).open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot_learning_curve(rows, out_dir / "learning_curve.png")
    return out_dir / POLICY_FILE


def plot_learning_curve(rows: list[dict[str, Any]], png: Path) -> None:
    """Mean episode return of each iteration against env steps (matplotlib; a note without it)."""
    plt = pyplot(png.name)
    if plt is None:
        return
    steps = [r["env_steps"] for r in rows]
    returns = [r["episode_return_mean"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(steps, returns, marker="o", label="mean episode return (per iteration)")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("return (m² of information gained)")
    ax.set_title("PPO (RLlib)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)
