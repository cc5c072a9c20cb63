"""Training with stable-baselines3 on the native batch: ``frontier-gym train``."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from frontier_gym.core.notices import notice, progress_bar, pyplot
from frontier_gym.core.spec import shown
from frontier_gym.models.files import (
    ACTIVATIONS,
    ALGO_KWARGS,
    EXTRACTORS,
    POLICIES,
    POLICY_KWARGS,
    algo_class,
    closed_on_error,
    extractor_class,
    is_plain,
    load_model,
    model_policy,
    policy_class,
)
from frontier_gym.models.folder import META_FILE, META_FORMAT, MODEL_FILE, POLICY_FILE
from frontier_gym.training.imitation import DISCRETE_MODES, mode_error, pretrain_settings
from frontier_gym.training.worlds import TrainingWorlds

if TYPE_CHECKING:
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecEnv

# Loading lives in `frontier_gym.models.files`; re-exported here, where training writes the files.
__all__ = ["ALGOS", "POLICIES", "load_model", "model_policy", "pooled_maps_kwargs", "train"]


def _progress_callback(total: int) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback
    class Progress(BaseCallback):
        """A tqdm bar over timesteps, with the running mean episode return."""

        def _on_training_start(self) -> None:
            self.bar = progress_bar(total, unit="step", desc="train")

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



def _recordable_kwargs(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The hyperparameters and policy arguments of ``kwargs`` as ``train.json`` records them.
    Policy arguments that cannot be recorded are refused before training: the weights could
    not be loaded back without them."""
    algo_kwargs = {k: v for k, v in kwargs.items() if k in ALGO_KWARGS and is_plain(v)}
    policy_kwargs: dict[str, Any] = {}
    for k, v in dict(kwargs.get("policy_kwargs") or {}).items():
        if k == "activation_fn" and isinstance(v, type) and v.__name__ in ACTIVATIONS:
            v = v.__name__
        if k == "features_extractor_class" and isinstance(v, type) and v is extractor_class(v.__name__):
            v = v.__name__
        if k not in POLICY_KWARGS or not is_plain(v):
            raise ValueError(
                f"policy_kwargs[{shown(k)}] = {shown(v)} cannot be recorded in {META_FILE}; allowed: "
                f"{', '.join(POLICY_KWARGS)} with plain values (activation_fn one of {', '.join(ACTIVATIONS)}, "
                f"features_extractor_class one of {', '.join(EXTRACTORS)})"
            )
        policy_kwargs[k] = v
    return algo_kwargs, policy_kwargs
#: Smallest image side SB3's NatureCNN accepts (its three convolutions need 36 pixels).
MIN_CNN_SIDE = 36


def pooled_maps_kwargs(algo: str, policy: str, policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``rollout_buffer_class`` handing the updates the map images as the block means the
    policy's :class:`~frontier_gym.training.extractor.MapEncoder` reads (``ExplorationExtractor``,
    ``FrontierRowPolicy``), for ``algo`` (``"ppo"``, ``"maskable_ppo"``); ``{}`` for other
    extractors, which read the images themselves."""
    extractor = policy_kwargs.get("features_extractor_class")
    if policy == "FrontierRowPolicy" or extractor is extractor_class("ExplorationExtractor"):
        if algo == "maskable_ppo":
            from frontier_gym.training.row_policy import MaskablePooledMapsRolloutBuffer

            return {"rollout_buffer_class": MaskablePooledMapsRolloutBuffer}
        from frontier_gym.training.extractor import PooledMapsRolloutBuffer

        return {"rollout_buffer_class": PooledMapsRolloutBuffer}
    return {}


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
    team: bool = False,
    pretrain: dict[str, Any] | None = None,
    policy: str = "MultiInputPolicy",
    worlds: list[dict[str, Any]] | None = None,
    learned_gain: str | Path | None = None,
    path_distance: bool = False,
    **overrides: Any,
) -> Path:
    """Train PPO (``MultiInputPolicy`` with :class:`~frontier_gym.training.extractor.ExplorationExtractor`
    unless ``ppo_kwargs["policy_kwargs"]`` names another extractor) on ``envs`` native worlds;
    returns the model file.

    ``policy``: ``"MultiInputPolicy"`` (SB3's, with the extractor above) or
    ``"FrontierRowPolicy"`` (:class:`~frontier_gym.training.row_policy.FrontierRowPolicy`: one score per
    frontier row as the logits; MaskablePPO in the ``frontier`` mode only).

    ``algo``: ``"ppo"``, ``"maskable_ppo"`` (sb3-contrib's MaskablePPO, reading the
    environment's ``action_masks``: the ``frontier`` action mode only) or ``"auto"``
    (MaskablePPO in the ``frontier`` mode, PPO otherwise).

    ``team``: every robot of the scenario's team (``hotel``, ``warehouse``) acts with one shared
    policy from its own observation (:class:`~frontier_gym.sb3.vec_env.TeamVecEnv`, ``envs`` worlds of
    ``robots`` slots each); ``train.json`` records it, and evaluation drives the whole team.

    ``pretrain``: behaviour cloning before PPO (:mod:`frontier_gym.training.imitation`):
    ``{"expert": "utility:n=2", "episodes": 10, "epochs": 8, "learning_rate": 1e-3,
    "dagger_rounds": 0, "dagger_episodes": 10}`` (the defaults but the expert, a baseline agent
    spec): the expert plays ``episodes`` episodes of the scenario (one robot, the ``frontier``
    or ``discrete`` mode; with ``team``, the whole team in the ``frontier`` mode, every robot's
    choice a label), the policy is fitted to its actions, then for each DAgger round it
    drives ``dagger_episodes`` episodes itself, the expert labels the states it reached and the
    policy is fitted to all labels so far; the result is kept as checkpoint 0 before PPO goes
    on from it; ``train.json`` records the settings and the fits.

    ``worlds``: per-world overrides (dicts, merged over ``overrides``), world ``i`` of the batch
    and demonstration episode ``i`` taking ``worlds[i % len(worlds)]``: a mix, e.g. ``[{},
    {"world": {"generator": "dataset", "map_dir": DIR, "split": "train"}}]`` for the scenario's
    own worlds beside a map dataset's train split (see
    :class:`~frontier_gym.training.worlds.TrainingWorlds`). ``learned_gain``: a gain model
    folder (:func:`frontier_gym.training.gain.fit`'s output, ``gain.SHIPPED`` for the shipped
    one) whose prediction for each frontier row joins the table as one more column
    (:class:`~frontier_gym.training.gain.LearnedGainObservation`); it is copied into ``out``
    and the model reads it from there when loaded. ``path_distance``: the planned route to each
    row's goal, the distance the utility baselines rank by, joins the table before it
    (:class:`~frontier_gym.training.columns.PathDistanceObservation`). With any of these, the
    worlds are stepped in this process (``threads`` is not used) and ``team`` is refused.

    Writes into ``out``: ``policy.pt`` (the final policy's weights: tensors only),
    ``train.json`` (scenario, algorithm, its JSON-representable hyperparameters, policy
    arguments, environment overrides: what :func:`load_model` rebuilds the model and its
    environment from, so that ``frontier-gym eval --model`` unpickles nothing), ``model.zip``
    (stable-baselines3's own file of the final model, to resume training with SB3; its loader
    unpickles, see :func:`load_model`), ``checkpoints/`` (SB3 files too), ``monitor.csv`` (one
    row per finished episode: steps, return, explored fraction), ``tensorboard/`` when the
    ``tensorboard`` package is installed, and ``learning_curve.png`` when matplotlib is.
    """
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.vec_env import VecMonitor

    from frontier_gym.sb3.vec_env import ExploreVecEnv

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {shown(algo)}")
    if int(timesteps) < 1:
        raise ValueError(f"timesteps must be at least 1, got {timesteps}")
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}, got {shown(policy)}")
    if pretrain is not None:
        pretrain = pretrain_settings(pretrain)
    mix = TrainingWorlds(tuple(worlds or ()), None if learned_gain is None else str(learned_gain), bool(path_distance))
    if team and not mix.native:
        raise ValueError("team training steps the scenario's own worlds: worlds, learned_gain and path_distance are "
                         "single-robot options")
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    mix = mix.install_gain(out_dir)
    kwargs = {"n_steps": 128, "batch_size": 128, "learning_rate": 3e-4, "ent_coef": 0.01, **(ppo_kwargs or {})}
    # The extractor made for this observation, unless the caller chose one (the row policy has its own).
    policy_kwargs_given = dict(kwargs.get("policy_kwargs") or {})
    if "features_extractor_class" not in policy_kwargs_given and policy == "MultiInputPolicy":
        from frontier_gym.training.extractor import default_policy_kwargs

        policy_kwargs_given = {**default_policy_kwargs(), **policy_kwargs_given}
    kwargs["policy_kwargs"] = policy_kwargs_given
    nature_cnn = policy_kwargs_given.get("features_extractor_class") is extractor_class("CombinedExtractor")
    if team:
        from frontier_gym.sb3.vec_env import TeamVecEnv

        venv: VecEnv = TeamVecEnv(envs, scenario, **overrides)
    elif mix.native:
        venv = ExploreVecEnv(envs, scenario, threads=threads, **overrides)
    else:
        venv = mix.vec_env(envs, scenario, **overrides)
    for key, field in (("map", "observation.crop_size"), ("global_map", "observation.global_size")):
        side = cast("spaces.Box", cast("spaces.Dict", venv.observation_space)[key]).shape[-1]
        if nature_cnn and side < MIN_CNN_SIDE:
            venv.close()
            raise ValueError(
                f"{field} = {side} is too small for stable-baselines3's NatureCNN (MultiInputPolicy's "
                f"image extractor): use at least {MIN_CNN_SIDE}"
            )
    mode = venv.get_attr("action_mode", [0])[0]
    if algo == "auto":
        algo = "maskable_ppo" if mode == "frontier" else "ppo"
    if algo == "maskable_ppo" and mode != "frontier":
        venv.close()
        raise ValueError(f"maskable_ppo masks frontier actions: use action mode 'frontier', not {shown(mode)}")
    if policy == "FrontierRowPolicy" and algo != "maskable_ppo":
        venv.close()
        raise ValueError(
            f"FrontierRowPolicy scores frontier rows for MaskablePPO: use action mode 'frontier' and algo "
            f"maskable_ppo or auto, not mode {shown(mode)} with algo {shown(algo)}"
        )
    if pretrain is not None and mode not in DISCRETE_MODES:
        venv.close()
        raise mode_error(mode)
    algo_cls = algo_class(algo)
    venv.seed(seed)
    venv = VecMonitor(venv, str(out_dir / "monitor"), info_keywords=("explored_fraction",))
    try:
        import tensorboard  # noqa: F401

        tb: str | None = str(out_dir / "tensorboard")
    except ImportError:
        tb = None
    with closed_on_error(venv):
        algo_kwargs, policy_kwargs = _recordable_kwargs(kwargs)
        kwargs = {**pooled_maps_kwargs(algo, policy, kwargs["policy_kwargs"]), **kwargs}
        model = algo_cls(policy_class(policy), venv, seed=seed, device="cpu", tensorboard_log=tb, verbose=0, **kwargs)
    pretrained: dict[str, Any] | None = None
    if pretrain is not None:
        pretrained = _pretrain(model, scenario, pretrain, float(kwargs.get("gamma", 0.99)), out_dir, algo, overrides,
                               team, mix)
    from frontier_gym.training.extractor import training_callbacks

    callbacks = [
        CheckpointCallback(max(checkpoint_every // envs, 1), str(out_dir / "checkpoints"), name_prefix=algo),
        *training_callbacks(),
    ]
    if progress:
        callbacks.append(_progress_callback(timesteps))
    model.learn(total_timesteps=timesteps, callback=CallbackList(callbacks))
    import torch

    path = out_dir / MODEL_FILE
    # SB3's own file, to resume training with SB3 (its load unpickles, so eval does not use it).
    model.save(path)
    # What eval loads: tensors only, read back with torch.load(weights_only=True).
    torch.save(model.policy.state_dict(), out_dir / POLICY_FILE)
    (out_dir / META_FILE).write_text(
        json.dumps(
            {
                "format": META_FORMAT,
                "scenario": scenario,
                "algo": algo,
                "policy": policy,
                "model_file": MODEL_FILE,
                "policy_file": POLICY_FILE,
                "algo_kwargs": algo_kwargs,
                "policy_kwargs": policy_kwargs,
                "timesteps": timesteps,
                "envs": envs,
                "seed": seed,
                "team": bool(team),
                "overrides": overrides,
                **mix.record(),
                **({"pretrain": pretrained} if pretrained is not None else {}),
            },
            indent=2,
        )
    )
    _plot_learning_curve(out_dir / "monitor.monitor.csv", out_dir / "learning_curve.png")
    venv.close()
    return path


def _pretrain(
    model: Any, scenario: str, settings: dict[str, Any], gamma: float, out_dir: Path, algo: str, overrides: dict[str, Any],
    team: bool = False, mix: TrainingWorlds | None = None,
) -> dict[str, Any]:
    """Behaviour cloning of ``settings["expert"]`` into ``model`` (see :func:`train`); saves the
    result as checkpoint 0 and returns what ``train.json`` records of it."""
    from frontier_gym.training.imitation import clone

    record = clone(model, scenario, settings, gamma, team=team, mix=mix, **overrides)
    (out_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
    model.save(out_dir / "checkpoints" / f"{algo}_0_steps")
    return record


def _plot_learning_curve(monitor_csv: Path, png: Path) -> None:
    if not monitor_csv.exists():
        return
    with monitor_csv.open() as f:
        lines = [line for line in f if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    if not rows:
        notice(f"{png.name} not written: no episode finished during training (more timesteps, or a smaller episode.max_steps)")
        return
    plt = pyplot(png.name)
    if plt is None:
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


