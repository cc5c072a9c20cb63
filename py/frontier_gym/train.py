"""Training with stable-baselines3 on the native batch: ``frontier-gym train``."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np


def _progress_callback(total: int) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        """A tqdm bar over timesteps, with the running mean episode return."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, unit="step", desc="train")

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            buf = self.model.ep_info_buffer
            if buf:
                self.bar.set_postfix(ep_return=f"{np.mean([e['r'] for e in buf]):.1f}")
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()


def train(
    scenario: str = "office",
    timesteps: int = 50_000,
    envs: int = 4,
    threads: int = 0,
    out: str = "runs/ppo_office",
    seed: int = 0,
    checkpoint_every: int = 10_000,
    progress: bool = True,
    ppo_kwargs: dict[str, Any] | None = None,
    **overrides: Any,
) -> Path:
    """Train PPO (``MultiInputPolicy``) on ``envs`` native worlds; returns the model file.

    Writes into ``out``: ``model.zip`` (the final model), ``checkpoints/``, ``monitor.csv`` (one
    row per finished episode: steps, return, explored fraction), ``tensorboard/`` when the
    ``tensorboard`` package is installed, and ``learning_curve.png`` when matplotlib is.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from frontier_gym.sb3 import ExploreVecEnv

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    venv = ExploreVecEnv(envs, scenario, threads=threads, **overrides)
    venv.seed(seed)
    venv = VecMonitor(venv, str(out_dir / "monitor"), info_keywords=("explored_fraction",))
    try:
        import tensorboard  # noqa: F401

        tb: str | None = str(out_dir / "tensorboard")
    except ImportError:
        tb = None
    kwargs = {"n_steps": 128, "batch_size": 128, "learning_rate": 3e-4, "ent_coef": 0.01, **(ppo_kwargs or {})}
    model = PPO("MultiInputPolicy", venv, seed=seed, device="cpu", tensorboard_log=tb, verbose=0, **kwargs)
    callbacks = [CheckpointCallback(max(checkpoint_every // envs, 1), str(out_dir / "checkpoints"), name_prefix="ppo")]
    if progress:
        callbacks.append(_progress_callback(timesteps))
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks))
    path = out_dir / "model.zip"
    model.save(path)
    (out_dir / "train.json").write_text(
        json.dumps({"scenario": scenario, "timesteps": timesteps, "envs": envs, "seed": seed, "overrides": overrides}, indent=2)
    )
    _plot_learning_curve(out_dir / "monitor.monitor.csv", out_dir / "learning_curve.png")
    venv.close()
    return path


def _plot_learning_curve(monitor_csv: Path, png: Path) -> None:
    if not monitor_csv.exists():
        return
    with monitor_csv.open() as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    if not rows:
        return
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    steps = np.cumsum([int(r["l"]) for r in rows])
    returns = np.array([float(r["r"]) for r in rows])
    window = max(1, len(returns) // 20)
    smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(steps, returns, alpha=0.3, label="episode return")
    ax.plot(steps[window - 1 :], smooth, label=f"mean of {window}")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("return (m² of information gained)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def evaluate(model_path: str | None, scenario: str, seeds: list[int], steps: int, **overrides: Any) -> list[dict[str, Any]]:
    """Explored fraction and return of a saved model (or uniform random actions when
    ``model_path`` is None) on fixed seeds, single env, deterministic actions."""
    import frontier_gym

    model = None
    if model_path is not None:
        from stable_baselines3 import PPO

        model = PPO.load(model_path, device="cpu")
    results = []
    overrides = dict(overrides)
    episode = {**overrides.pop("episode", {}), "max_steps": steps}
    for seed in seeds:
        env = frontier_gym.make(scenario, episode=episode, **overrides)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        total, done = 0.0, False
        while not done:
            if model is None:
                action = rng.uniform(-1, 1, size=2).astype(np.float32)
            else:
                action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            done = terminated or truncated
        results.append({"seed": seed, "return": total, "explored_fraction": info["explored_fraction"]})
    return results
