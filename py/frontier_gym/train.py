"""Training with stable-baselines3 on the native batch: ``frontier-gym train``."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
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


ALGOS = ("auto", "ppo", "maskable_ppo")
#: Smallest image side SB3's NatureCNN accepts (its three convolutions need 36 pixels).
MIN_CNN_SIDE = 36


def _algo_class(algo: str) -> Any:
    if algo == "maskable_ppo":
        try:
            from sb3_contrib import MaskablePPO
        except ImportError as e:
            raise RuntimeError("maskable_ppo needs sb3-contrib: pip install 'frontier-gym[sb3]'") from e
        return MaskablePPO
    from stable_baselines3 import PPO

    return PPO


def train(
    scenario: str = "office",
    timesteps: int = 50_000,
    envs: int = 4,
    threads: int = 0,
    out: str = "runs/ppo_office",
    seed: int = 0,
    checkpoint_every: int = 10_000,
    progress: bool = True,
    algo: str = "auto",
    ppo_kwargs: dict[str, Any] | None = None,
    **overrides: Any,
) -> Path:
    """Train PPO (``MultiInputPolicy``) on ``envs`` native worlds; returns the model file.

    ``algo``: ``"ppo"``, ``"maskable_ppo"`` (sb3-contrib's MaskablePPO, reading the
    environment's ``action_masks``: the ``frontier`` action mode only) or ``"auto"``
    (MaskablePPO in the ``frontier`` mode, PPO otherwise).

    Writes into ``out``: ``model.zip`` (the final model), ``train.json`` (scenario, algorithm,
    overrides: what ``evaluate`` and ``frontier-gym eval --model`` rebuild the environment
    from), ``checkpoints/``, ``monitor.csv`` (one row per finished episode: steps, return,
    explored fraction), ``tensorboard/`` when the ``tensorboard`` package is installed, and
    ``learning_curve.png`` when matplotlib is.
    """
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from frontier_gym.sb3 import ExploreVecEnv

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    venv = ExploreVecEnv(envs, scenario, threads=threads, **overrides)
    for key, field in (("map", "observation.crop_size"), ("global_map", "observation.global_size")):
        side = venv.observation_space[key].shape[-1]
        if side < MIN_CNN_SIDE:
            venv.close()
            raise ValueError(
                f"{field} = {side} is too small for stable-baselines3's NatureCNN (MultiInputPolicy's "
                f"image extractor): use at least {MIN_CNN_SIDE}"
            )
    mode = venv._venv.action_mode
    if algo == "auto":
        algo = "maskable_ppo" if mode == "frontier" else "ppo"
    if algo == "maskable_ppo" and mode != "frontier":
        raise ValueError(f"maskable_ppo masks frontier actions: use action mode 'frontier', not {mode!r}")
    algo_class = _algo_class(algo)
    venv.seed(seed)
    venv = VecMonitor(venv, str(out_dir / "monitor"), info_keywords=("explored_fraction",))
    try:
        import tensorboard  # noqa: F401

        tb: str | None = str(out_dir / "tensorboard")
    except ImportError:
        tb = None
    kwargs = {"n_steps": 128, "batch_size": 128, "learning_rate": 3e-4, "ent_coef": 0.01, **(ppo_kwargs or {})}
    model = algo_class("MultiInputPolicy", venv, seed=seed, device="cpu", tensorboard_log=tb, verbose=0, **kwargs)
    callbacks = [CheckpointCallback(max(checkpoint_every // envs, 1), str(out_dir / "checkpoints"), name_prefix=algo)]
    if progress:
        callbacks.append(_progress_callback(timesteps))
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks))
    path = out_dir / "model.zip"
    model.save(path)
    (out_dir / "train.json").write_text(
        json.dumps(
            {"scenario": scenario, "algo": algo, "timesteps": timesteps, "envs": envs, "seed": seed, "overrides": overrides},
            indent=2,
        )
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


def merged(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """Nested override dicts merged, ``extra`` winning."""
    out = dict(base)
    for k, v in extra.items():
        out[k] = merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_model(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """A model saved by :func:`train` and the environment overrides it was trained with (from
    the ``train.json`` beside it; none for a model file from elsewhere, which is loaded as
    PPO, or as MaskablePPO when its policy comes from sb3-contrib)."""
    path = Path(path)
    meta_file = path.with_name("train.json")
    meta = json.loads(meta_file.read_text()) if meta_file.exists() else {}
    algo = meta.get("algo")
    if algo is None:
        import zipfile

        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        module = data.get("policy_class", {}).get("__module__", "")
        algo = "maskable_ppo" if module.startswith("sb3_contrib") else "ppo"
    return _algo_class(algo).load(str(path), device="cpu"), dict(meta.get("overrides", {}))


def model_policy(model: Any, env: Any) -> Any:
    """``obs → action`` of a loaded model on ``env``, passing the action masks to MaskablePPO."""
    if type(model).__name__ == "MaskablePPO":
        return lambda obs: model.predict(obs, action_masks=env.action_masks(), deterministic=True)[0]
    return lambda obs: model.predict(obs, deterministic=True)[0]


def random_policy(env: Any, seed: int) -> Any:
    """Uniform random actions of ``env``'s action space (random valid rows in the ``frontier``
    mode): the floor a trained policy must beat."""
    rng = np.random.default_rng(seed)
    space = env.action_space
    if getattr(env, "action_mode", None) == "frontier":
        return lambda obs: int(rng.choice(np.flatnonzero(env.action_masks())))
    if isinstance(space, gym.spaces.Discrete):
        return lambda obs: int(rng.integers(0, space.n))
    return lambda obs: rng.uniform(-1, 1, size=2).astype(np.float32)


def evaluate(model_path: str | None, scenario: str, seeds: list[int], steps: int, **overrides: Any) -> list[dict[str, Any]]:
    """Explored fraction and return of a saved model (or uniform random actions when
    ``model_path`` is None) on fixed seeds, single env, deterministic actions. A model is run
    with the overrides it was trained with, then ``overrides``."""
    import frontier_gym

    model = None
    overrides = dict(overrides)
    if model_path is not None:
        model, trained_with = load_model(model_path)
        overrides = merged(trained_with, overrides)
    results = []
    episode = {**overrides.pop("episode", {}), "max_steps": steps}
    for seed in seeds:
        env = frontier_gym.make(scenario, episode=episode, **overrides)
        obs, _ = env.reset(seed=seed)
        act = random_policy(env, seed) if model is None else model_policy(model, env)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += reward
            done = terminated or truncated
        results.append({"seed": seed, "return": total, "explored_fraction": info["explored_fraction"]})
    return results
