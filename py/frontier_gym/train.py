"""Training with stable-baselines3 on the native batch: ``frontier-gym train``."""

from __future__ import annotations

import contextlib
import csv
import json
from pathlib import Path
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym.imitation import DISCRETE_MODES, mode_error, pretrain_settings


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
MODEL_FILE = "model.zip"
POLICY_FILE = "policy.pt"
META_FILE = "train.json"
#: Version of ``train.json``'s layout; 1 is the first to name a weights-only policy file.
META_FORMAT = 1
#: Hyperparameters of (Maskable)PPO that ``train.json`` records when their value is a plain
#: number, string, bool or None (a schedule, i.e. a callable, is not recorded).
ALGO_KWARGS = (
    "n_steps", "batch_size", "n_epochs", "learning_rate", "gamma", "gae_lambda", "clip_range",
    "clip_range_vf", "normalize_advantage", "ent_coef", "vf_coef", "max_grad_norm", "use_sde",
    "sde_sample_freq", "target_kl",
)
#: Policy arguments ``train.json`` can record: they decide the shapes of the weights.
POLICY_KWARGS = (
    "net_arch", "activation_fn", "ortho_init", "share_features_extractor", "normalize_images", "log_std_init",
    "features_extractor_class", "features_extractor_kwargs",
)
#: Features extractors a policy may name in ``train.json``: this package's, SB3's default.
EXTRACTORS = ("ExplorationExtractor", "FrontierRowExtractor", "CombinedExtractor")
#: Policies ``train.json`` may name: SB3's for ``Dict`` observations (with a features extractor),
#: and :class:`~frontier_gym.row_policy.FrontierRowPolicy` (MaskablePPO, the ``frontier`` mode).
POLICIES = ("MultiInputPolicy", "FrontierRowPolicy")
#: Activation functions a policy may name in ``train.json`` (``torch.nn`` classes).
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")


class UntrustedModelError(ValueError):
    """A model file that only a pickle-based loader reads, given without ``trust=True``."""


def _is_plain(value: Any) -> bool:
    """JSON scalars and nested lists/dicts of them (what ``train.json`` may hold)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    if isinstance(value, (list, tuple)):
        return all(_is_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_plain(v) for k, v in value.items())
    return False


def _recordable_kwargs(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The hyperparameters and policy arguments of ``kwargs`` as ``train.json`` records them.
    Policy arguments that cannot be recorded are refused before training: the weights could
    not be loaded back without them."""
    algo_kwargs = {k: v for k, v in kwargs.items() if k in ALGO_KWARGS and _is_plain(v)}
    policy_kwargs: dict[str, Any] = {}
    for k, v in dict(kwargs.get("policy_kwargs") or {}).items():
        if k == "activation_fn" and isinstance(v, type) and v.__name__ in ACTIVATIONS:
            v = v.__name__
        if k == "features_extractor_class" and isinstance(v, type) and v is _extractor_class(v.__name__):
            v = v.__name__
        if k not in POLICY_KWARGS or not _is_plain(v):
            raise ValueError(
                f"policy_kwargs[{k!r}] = {v!r} cannot be recorded in {META_FILE}; allowed: "
                f"{', '.join(POLICY_KWARGS)} with plain values (activation_fn one of {', '.join(ACTIVATIONS)}, "
                f"features_extractor_class one of {', '.join(EXTRACTORS)})"
            )
        policy_kwargs[k] = v
    return algo_kwargs, policy_kwargs
@contextlib.contextmanager
def _closed_on_error(env: Any) -> Iterator[None]:
    """Close ``env`` (its worlds, a monitor file) when the block raises, before the error
    reaches the caller."""
    try:
        yield
    except BaseException:
        env.close()
        raise


#: Smallest image side SB3's NatureCNN accepts (its three convolutions need 36 pixels).
MIN_CNN_SIDE = 36


def _extractor_class(name: str) -> Any:
    """The features extractor ``train.json`` names (one of :data:`EXTRACTORS`), or None."""
    if name == "ExplorationExtractor":
        from frontier_gym.extractor import ExplorationExtractor

        return ExplorationExtractor
    if name == "FrontierRowExtractor":
        from frontier_gym.row_policy import FrontierRowExtractor

        return FrontierRowExtractor
    if name == "CombinedExtractor":
        from stable_baselines3.common.torch_layers import CombinedExtractor

        return CombinedExtractor
    return None


def _policy_class(name: str) -> Any:
    """What SB3 is given for the policy ``train.json`` names (one of :data:`POLICIES`)."""
    if name == "FrontierRowPolicy":
        from frontier_gym.row_policy import FrontierRowPolicy

        return FrontierRowPolicy
    return name


def pooled_maps_kwargs(algo: str, policy: str, policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``rollout_buffer_class`` handing the updates the map images as the block means the
    policy's :class:`~frontier_gym.extractor.MapEncoder` reads (``ExplorationExtractor``,
    ``FrontierRowPolicy``), for ``algo`` (``"ppo"``, ``"maskable_ppo"``); ``{}`` for other
    extractors, which read the images themselves."""
    extractor = policy_kwargs.get("features_extractor_class")
    if policy == "FrontierRowPolicy" or extractor is _extractor_class("ExplorationExtractor"):
        if algo == "maskable_ppo":
            from frontier_gym.row_policy import MaskablePooledMapsRolloutBuffer

            return {"rollout_buffer_class": MaskablePooledMapsRolloutBuffer}
        from frontier_gym.extractor import PooledMapsRolloutBuffer

        return {"rollout_buffer_class": PooledMapsRolloutBuffer}
    return {}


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
    team: bool = False,
    pretrain: dict[str, Any] | None = None,
    policy: str = "MultiInputPolicy",
    **overrides: Any,
) -> Path:
    """Train PPO (``MultiInputPolicy`` with :class:`~frontier_gym.extractor.ExplorationExtractor`
    unless ``ppo_kwargs["policy_kwargs"]`` names another extractor) on ``envs`` native worlds;
    returns the model file.

    ``policy``: ``"MultiInputPolicy"`` (SB3's, with the extractor above) or
    ``"FrontierRowPolicy"`` (:class:`~frontier_gym.row_policy.FrontierRowPolicy`: one score per
    frontier row as the logits; MaskablePPO in the ``frontier`` mode only).

    ``algo``: ``"ppo"``, ``"maskable_ppo"`` (sb3-contrib's MaskablePPO, reading the
    environment's ``action_masks``: the ``frontier`` action mode only) or ``"auto"``
    (MaskablePPO in the ``frontier`` mode, PPO otherwise).

    ``team``: every robot of the scenario's team (``hotel``, ``warehouse``) acts with one shared
    policy from its own observation (:class:`~frontier_gym.sb3.TeamVecEnv`, ``envs`` worlds of
    ``robots`` slots each); ``train.json`` records it, and evaluation drives the whole team.

    ``pretrain``: behaviour cloning before PPO (:mod:`frontier_gym.imitation`):
    ``{"expert": "utility:n=2", "episodes": 10, "epochs": 8, "learning_rate": 1e-3,
    "dagger_rounds": 0, "dagger_episodes": 10}`` (the defaults but the expert, a baseline agent
    spec): the expert plays ``episodes`` episodes of the scenario (one robot, the ``frontier``
    or ``discrete`` mode), the policy is fitted to its actions, then for each DAgger round it
    drives ``dagger_episodes`` episodes itself, the expert labels the states it reached and the
    policy is fitted to all labels so far; the result is kept as checkpoint 0 before PPO goes
    on from it; ``train.json`` records the settings and the fits.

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

    from frontier_gym.sb3 import ExploreVecEnv

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if int(timesteps) < 1:
        raise ValueError(f"timesteps must be at least 1, got {timesteps}")
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}, got {policy!r}")
    if pretrain is not None:
        pretrain = pretrain_settings(pretrain)
        if team:
            raise ValueError("pretraining records one robot's demonstrations: not with team=True (--multi-agent)")
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    kwargs = {"n_steps": 128, "batch_size": 128, "learning_rate": 3e-4, "ent_coef": 0.01, **(ppo_kwargs or {})}
    # The extractor made for this observation, unless the caller chose one (the row policy has its own).
    policy_kwargs_given = dict(kwargs.get("policy_kwargs") or {})
    if "features_extractor_class" not in policy_kwargs_given and policy == "MultiInputPolicy":
        from frontier_gym.extractor import default_policy_kwargs

        policy_kwargs_given = {**default_policy_kwargs(), **policy_kwargs_given}
    kwargs["policy_kwargs"] = policy_kwargs_given
    nature_cnn = policy_kwargs_given.get("features_extractor_class") is _extractor_class("CombinedExtractor")
    if team:
        from frontier_gym.sb3 import TeamVecEnv

        venv = TeamVecEnv(envs, scenario, **overrides)
    else:
        venv = ExploreVecEnv(envs, scenario, threads=threads, **overrides)
    for key, field in (("map", "observation.crop_size"), ("global_map", "observation.global_size")):
        side = venv.observation_space[key].shape[-1]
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
        raise ValueError(f"maskable_ppo masks frontier actions: use action mode 'frontier', not {mode!r}")
    if policy == "FrontierRowPolicy" and algo != "maskable_ppo":
        venv.close()
        raise ValueError(
            f"FrontierRowPolicy scores frontier rows for MaskablePPO: use action mode 'frontier' and algo "
            f"maskable_ppo or auto, not mode {mode!r} with algo {algo!r}"
        )
    if pretrain is not None and mode not in DISCRETE_MODES:
        venv.close()
        raise mode_error(mode)
    algo_class = _algo_class(algo)
    venv.seed(seed)
    venv = VecMonitor(venv, str(out_dir / "monitor"), info_keywords=("explored_fraction",))
    try:
        import tensorboard  # noqa: F401

        tb: str | None = str(out_dir / "tensorboard")
    except ImportError:
        tb = None
    with _closed_on_error(venv):
        algo_kwargs, policy_kwargs = _recordable_kwargs(kwargs)
        kwargs = {**pooled_maps_kwargs(algo, policy, kwargs["policy_kwargs"]), **kwargs}
        model = algo_class(_policy_class(policy), venv, seed=seed, device="cpu", tensorboard_log=tb, verbose=0, **kwargs)
    pretrained: dict[str, Any] | None = None
    if pretrain is not None:
        pretrained = _pretrain(model, scenario, pretrain, float(kwargs.get("gamma", 0.99)), out_dir, algo, overrides)
    from frontier_gym.extractor import training_callbacks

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
                **({"pretrain": pretrained} if pretrained is not None else {}),
            },
            indent=2,
        )
    )
    _plot_learning_curve(out_dir / "monitor.monitor.csv", out_dir / "learning_curve.png")
    venv.close()
    return path


def _pretrain(
    model: Any, scenario: str, settings: dict[str, Any], gamma: float, out_dir: Path, algo: str, overrides: dict[str, Any]
) -> dict[str, Any]:
    """Behaviour cloning of ``settings["expert"]`` into ``model`` (see :func:`train`); saves the
    result as checkpoint 0 and returns what ``train.json`` records of it."""
    from frontier_gym.imitation import clone

    record = clone(model, scenario, settings, gamma, **overrides)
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
        return
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        import sys

        print(f"frontier-gym: note: {png.name} not written: the plot needs matplotlib", file=sys.stderr)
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


def _meta_naming(path: Path) -> dict[str, Any] | None:
    """``train.json`` beside ``path`` when it names ``path`` as its model or policy file."""
    meta_file = path.with_name(META_FILE)
    if not meta_file.is_file():
        return None
    try:
        meta = json.loads(meta_file.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        raise ValueError(f"{meta_file}: not valid JSON ({e})") from e
    if not isinstance(meta, dict) or path.name not in (meta.get("model_file"), meta.get("policy_file"), "model.zip"):
        return None
    return meta


def _field(meta: dict[str, Any], key: str, kind: type | tuple[type, ...], source: Path) -> Any:
    value = meta.get(key)
    if not isinstance(value, kind):
        raise ValueError(f"{source}: field {key!r} is missing or has the wrong type ({value!r})")
    return value


def _load_weights_only(path: Path, meta: dict[str, Any]) -> Any:
    """The model of a ``train.json`` rebuilt from its fields and ``policy.pt`` (tensors only)."""
    import warnings

    import torch

    import frontier_gym

    source = path.with_name(META_FILE)
    algo = _field(meta, "algo", str, source)
    if algo not in ("ppo", "maskable_ppo"):
        raise ValueError(f"{source}: algo {algo!r} is not one of ppo, maskable_ppo")
    policy_name = _field(meta, "policy_file", str, source)
    if Path(policy_name).name != policy_name or policy_name in ("", ".", ".."):
        raise ValueError(f"{source}: policy_file {policy_name!r} must be a file name beside it")
    policy_file = path.with_name(policy_name)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # remarks on pickle protocols: the error says enough
            # weights_only: tensors and plain containers; anything else is refused, not run.
            state = torch.load(policy_file, map_location="cpu", weights_only=True)
    except FileNotFoundError as e:
        raise FileNotFoundError(f"{policy_file}: the policy weights {source} names do not exist") from e
    except Exception as e:  # noqa: BLE001 - torch raises UnpicklingError, RuntimeError, EOFError...
        # torch's own advice (retry with weights_only=False) is the unsafe path: give its reason only.
        lines = [line.strip() for line in str(e).splitlines() if line.strip()]
        reason = next((line for line in lines if "Unsupported" in line or "error:" in line), type(e).__name__)
        raise ValueError(f"{policy_file}: not a file of tensors only, refused unread ({reason})") from e
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()):
        raise ValueError(f"{policy_file}: not a policy state_dict (names to tensors)")
    algo_kwargs = {k: v for k, v in dict(_field(meta, "algo_kwargs", dict, source)).items() if k in ALGO_KWARGS and _is_plain(v)}
    policy_kwargs = dict(meta.get("policy_kwargs") or {})
    for k, v in policy_kwargs.items():
        if k not in POLICY_KWARGS or not _is_plain(v):
            raise ValueError(f"{source}: policy_kwargs[{k!r}] is not allowed; allowed: {', '.join(POLICY_KWARGS)}")
    if "activation_fn" in policy_kwargs:
        if policy_kwargs["activation_fn"] not in ACTIVATIONS:
            raise ValueError(f"{source}: activation_fn must be one of {', '.join(ACTIVATIONS)}")
        policy_kwargs["activation_fn"] = getattr(torch.nn, policy_kwargs["activation_fn"])
    if "features_extractor_class" in policy_kwargs:
        extractor = _extractor_class(str(policy_kwargs["features_extractor_class"]))
        if extractor is None:
            raise ValueError(f"{source}: features_extractor_class must be one of {', '.join(EXTRACTORS)}")
        policy_kwargs["features_extractor_class"] = extractor
    policy = meta.get("policy", "MultiInputPolicy")
    if policy not in POLICIES:
        raise ValueError(f"{source}: policy {policy!r} is not one of {', '.join(POLICIES)}")
    if policy == "FrontierRowPolicy" and algo != "maskable_ppo":
        raise ValueError(f"{source}: policy FrontierRowPolicy is MaskablePPO's, not {algo}'s")
    overrides = dict(_field(meta, "overrides", dict, source))
    team = meta.get("team", False)
    if not isinstance(team, bool):
        raise ValueError(f"{source}: field 'team' must be true or false, got {team!r}")
    # The spaces the weights were trained on: the training environment, rebuilt.
    scenario = _field(meta, "scenario", str, source)
    env: Any = _SpacesOf(frontier_gym.parallel_env(scenario, **overrides)) if team else frontier_gym.make(scenario, **overrides)
    with _closed_on_error(env), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's remarks on batch sizes concern training only
        model = _algo_class(algo)(
            _policy_class(policy), env, device="cpu", verbose=0, policy_kwargs=policy_kwargs or None, **algo_kwargs
        )
    try:
        model.policy.load_state_dict(state)
    except RuntimeError as e:
        first = (str(e).strip().splitlines() or [""])[0]
        raise ValueError(f"{policy_file}: the weights do not fit the policy {source} describes ({first})") from e
    # A shared team policy drives every robot of the team (as RLlib's multi-agent policies do).
    model.multi_agent = team
    return model


class _SpacesOf(gym.Env):  # type: ignore[misc]
    """One agent's spaces of a parallel env: what a shared team policy is rebuilt on."""

    def __init__(self, parallel: Any) -> None:
        agent = parallel.possible_agents[0]
        self.observation_space = parallel.observation_space(agent)
        self.action_space = parallel.action_space(agent)
        parallel.close()


def load_model(path: str | Path, trust: bool = False) -> tuple[Any, dict[str, Any]]:
    """A model and the environment overrides it was trained with.

    A model written by :func:`train` (``model.zip`` or ``policy.pt``, with the ``train.json``
    beside it naming that file) is rebuilt from ``train.json`` and ``policy.pt``, read with
    ``torch.load(weights_only=True)``: nothing is unpickled, so a crafted file cannot run
    code. Any other file is a stable-baselines3 zip whose loader unpickles parts of it (and
    so runs whatever code they hold): it is loaded only with ``trust=True``, as PPO, or as
    MaskablePPO when its policy comes from sb3-contrib; otherwise
    :class:`UntrustedModelError` is raised before the file is opened. A run of ``--engine
    rllib`` (its ``policy.pt`` or a checkpoint folder): see :func:`frontier_gym.train_rllib.load_policy`.
    """
    path = Path(path)
    if path.is_dir() and (path / "rllib_checkpoint.json").is_file():
        from frontier_gym.train_rllib import load_policy  # an RLlib checkpoint: its policy.pt, weights only

        return load_policy(path)
    if path.is_dir():
        raise IsADirectoryError(f"model {path}: is a directory; allowed: the model.zip or policy.pt written by frontier-gym train")
    meta = _meta_naming(path)
    if meta is not None and meta.get("engine") == "rllib":
        from frontier_gym.train_rllib import load_policy

        return load_policy(path, meta)
    if meta is not None and "policy_file" in meta:  # model.zip itself need not even exist
        return _load_weights_only(path, meta), dict(meta.get("overrides") or {})
    if not path.is_file():
        raise FileNotFoundError(f"model {path}: no such file")
    if not trust:
        raise UntrustedModelError(
            f"model {path}: not written by frontier-gym train (no {META_FILE} naming a weights-only "
            f"{POLICY_FILE} beside it); loading it unpickles its contents, which can run arbitrary code: "
            "pass --trust-model (trust=True) only for a file from a source you trust"
        )
    import zipfile

    if not zipfile.is_zipfile(path):
        raise ValueError(f"model {path}: not a zip file; allowed: a stable-baselines3 model .zip")
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        policy_class = data.get("policy_class", {})
        module = policy_class.get("__module__", "") if isinstance(policy_class, dict) else ""
    except (KeyError, ValueError, zipfile.BadZipFile) as e:
        raise ValueError(f"model {path}: not a stable-baselines3 model (no readable 'data' entry: {e})") from e
    # sb3-contrib's policies and this package's row policy (a MaskablePPO policy) are MaskablePPO's.
    maskable = module.startswith("sb3_contrib") or module == "frontier_gym.row_policy"
    algo = (meta or {}).get("algo") or ("maskable_ppo" if maskable else "ppo")
    try:
        model = _algo_class(algo).load(str(path), device="cpu")
    except Exception as e:  # noqa: BLE001 - SB3 raises anything its unpickled contents raise
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise ValueError(f"model {path}: stable-baselines3 could not load it ({type(e).__name__}: {first})") from e
    return model, dict((meta or {}).get("overrides") or {})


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


def evaluate(
    model_path: str | None, scenario: str, seeds: list[int], steps: int, trust_model: bool = False, **overrides: Any
) -> list[dict[str, Any]]:
    """Explored fraction and return of a saved model (or uniform random actions when
    ``model_path`` is None) on fixed seeds, single env, deterministic actions. A model is run
    with the overrides it was trained with, then ``overrides``; ``trust_model``: see
    :func:`load_model`."""
    import frontier_gym

    model = None
    overrides = dict(overrides)
    if model_path is not None:
        model, trained_with = load_model(model_path, trust=trust_model)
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
