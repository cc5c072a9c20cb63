"""Model files: what ``frontier-gym train`` records in ``train.json`` and how a model is rebuilt
from it and its weights-only ``policy.pt`` (nothing unpickled), or, trusted, from SB3's own zip."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym.core.extras import missing_extra
from frontier_gym.core.spec import shown
from frontier_gym.errors import UntrustedModelError
from frontier_gym.models.folder import MAX_POLICY_BYTES, META_FILE, POLICY_FILE, check_regular_file, read_record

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
#: and :class:`~frontier_gym.training.row_policy.FrontierRowPolicy` (MaskablePPO, the ``frontier`` mode).
POLICIES = ("MultiInputPolicy", "FrontierRowPolicy")
#: Activation functions a policy may name in ``train.json`` (``torch.nn`` classes).
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")


def is_plain(value: Any) -> bool:
    """JSON scalars and nested lists/dicts of them (what ``train.json`` may hold)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    if isinstance(value, (list, tuple)):
        return all(is_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and is_plain(v) for k, v in value.items())
    return False


@contextlib.contextmanager
def closed_on_error(env: Any) -> Iterator[None]:
    """Close ``env`` (its worlds, a monitor file) when the block raises, before the error
    reaches the caller."""
    try:
        yield
    except BaseException:
        env.close()
        raise


def extractor_class(name: str) -> Any:
    """The features extractor ``train.json`` names (one of :data:`EXTRACTORS`), or None."""
    if name == "ExplorationExtractor":
        from frontier_gym.training.extractor import ExplorationExtractor

        return ExplorationExtractor
    if name == "FrontierRowExtractor":
        from frontier_gym.training.row_policy import FrontierRowExtractor

        return FrontierRowExtractor
    if name == "CombinedExtractor":
        from stable_baselines3.common.torch_layers import CombinedExtractor

        return CombinedExtractor
    return None


def policy_class(name: str) -> Any:
    """What SB3 is given for the policy ``train.json`` names (one of :data:`POLICIES`)."""
    if name == "FrontierRowPolicy":
        from frontier_gym.training.row_policy import FrontierRowPolicy

        return FrontierRowPolicy
    return name


def algo_class(algo: str) -> Any:
    if algo == "maskable_ppo":
        try:
            from sb3_contrib import MaskablePPO
        except ImportError as e:
            raise missing_extra("maskable_ppo", e) from e
        return MaskablePPO
    try:
        from stable_baselines3 import PPO
    except ImportError as e:
        raise missing_extra("ppo", e) from e

    return PPO


def _meta_naming(path: Path) -> dict[str, Any] | None:
    """``train.json`` beside ``path`` when it names ``path`` as its model or policy file."""
    meta_file = path.with_name(META_FILE)
    if not meta_file.is_file():
        return None
    meta = read_record(meta_file)
    if not isinstance(meta, dict) or path.name not in (meta.get("model_file"), meta.get("policy_file"), "model.zip"):
        return None
    return meta


def _field(meta: dict[str, Any], key: str, kind: type | tuple[type, ...], source: Path) -> Any:
    value = meta.get(key)
    if not isinstance(value, kind):
        raise ValueError(f"{source}: field {shown(key)} is missing or has the wrong type ({shown(value)})")
    return value


def _load_weights_only(path: Path, meta: dict[str, Any]) -> Any:
    """The model of a ``train.json`` rebuilt from its fields and ``policy.pt`` (tensors only)."""
    import warnings

    import torch

    import frontier_gym

    source = path.with_name(META_FILE)
    algo = _field(meta, "algo", str, source)
    if algo not in ("ppo", "maskable_ppo"):
        raise ValueError(f"{source}: algo {shown(algo)} is not one of ppo, maskable_ppo")
    policy_name = _field(meta, "policy_file", str, source)
    if Path(policy_name).name != policy_name or policy_name in ("", ".", ".."):
        raise ValueError(f"{source}: policy_file {shown(policy_name)} must be a file name beside it")
    policy_file = path.with_name(policy_name)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # remarks on pickle protocols: the error says enough
            # weights_only: tensors and plain containers; anything else is refused, not run.
            check_regular_file(policy_file, "policy weights", MAX_POLICY_BYTES)
            state = torch.load(policy_file, map_location="cpu", weights_only=True)
    except FileNotFoundError as e:
        raise FileNotFoundError(f"{policy_file}: the policy weights {source} names do not exist") from e
    except ValueError:
        raise
    except Exception as e:  # noqa: BLE001 - torch raises UnpicklingError, RuntimeError, EOFError...
        # torch's own advice (retry with weights_only=False) is the unsafe path: give its reason only.
        lines = [line.strip() for line in str(e).splitlines() if line.strip()]
        reason = next((line for line in lines if "Unsupported" in line or "error:" in line), type(e).__name__)
        raise ValueError(f"{policy_file}: not a file of tensors only, refused unread ({reason})") from e
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()):
        raise ValueError(f"{policy_file}: not a policy state_dict (names to tensors)")
    algo_kwargs = {k: v for k, v in dict(_field(meta, "algo_kwargs", dict, source)).items() if k in ALGO_KWARGS and is_plain(v)}
    policy_kwargs = dict(meta.get("policy_kwargs") or {})
    for k, v in policy_kwargs.items():
        if k not in POLICY_KWARGS or not is_plain(v):
            raise ValueError(f"{source}: policy_kwargs[{shown(k)}] is not allowed; allowed: {', '.join(POLICY_KWARGS)}")
    if "activation_fn" in policy_kwargs:
        if policy_kwargs["activation_fn"] not in ACTIVATIONS:
            raise ValueError(f"{source}: activation_fn must be one of {', '.join(ACTIVATIONS)}")
        policy_kwargs["activation_fn"] = getattr(torch.nn, policy_kwargs["activation_fn"])
    if "features_extractor_class" in policy_kwargs:
        extractor = extractor_class(str(policy_kwargs["features_extractor_class"]))
        if extractor is None:
            raise ValueError(f"{source}: features_extractor_class must be one of {', '.join(EXTRACTORS)}")
        policy_kwargs["features_extractor_class"] = extractor
    policy = meta.get("policy", "MultiInputPolicy")
    if policy not in POLICIES:
        raise ValueError(f"{source}: policy {shown(policy)} is not one of {', '.join(POLICIES)}")
    if policy == "FrontierRowPolicy" and algo != "maskable_ppo":
        raise ValueError(f"{source}: policy FrontierRowPolicy is MaskablePPO's, not {algo}'s")
    overrides = dict(_field(meta, "overrides", dict, source))
    team = meta.get("team", False)
    if not isinstance(team, bool):
        raise ValueError(f"{source}: field 'team' must be true or false, got {shown(team)}")
    columns = {key: meta.get(key, False) for key in ("path_distance", "learned_gain")}
    for key, on in columns.items():
        if not isinstance(on, bool) or (on and team):
            raise ValueError(f"{source}: field {shown(key)} must be true or false (false for a team model), got {shown(on)}")
    # The spaces the weights were trained on: the training environment, rebuilt.
    scenario = _field(meta, "scenario", str, source)
    env: Any = _SpacesOf(frontier_gym.parallel_env(scenario, **overrides)) if team else frontier_gym.make(scenario, **overrides)
    wrap = None
    if any(columns.values()):  # the columns the policy reads
        from frontier_gym.training.worlds import TrainingWorlds

        try:
            # The gain model the policy reads lies beside it (gain.pt, weights only).
            wrap = TrainingWorlds.read_by(meta, path.parent).wrap
        except FileNotFoundError:
            env.close()
            raise FileNotFoundError(f"{source}: learned_gain is true but {path.parent} holds no gain.pt (the gain "
                                    "model the policy reads, copied there by frontier-gym train)") from None
        env = wrap(env)
    with closed_on_error(env), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's remarks on batch sizes concern training only
        try:
            model = algo_class(algo)(
                policy_class(policy), env, device="cpu", verbose=0, policy_kwargs=policy_kwargs or None, **algo_kwargs
            )
        except (AssertionError, TypeError, ValueError) as e:  # SB3 checks its arguments with asserts
            first = (str(e).strip().splitlines() or [type(e).__name__])[0][:200]
            raise ValueError(f"{source}: the recorded algo_kwargs or policy_kwargs are refused by {algo} ({first})") from None
    try:
        model.policy.load_state_dict(state)
    except RuntimeError as e:
        first = (str(e).strip().splitlines() or [""])[0]
        raise ValueError(f"{policy_file}: the weights do not fit the policy {source} describes ({first})") from e
    # A shared team policy drives every robot of the team (as RLlib's multi-agent policies do).
    model.multi_agent = team
    # What an env needs around it before the model reads its observations (None: nothing).
    model.observation_wrapper = wrap
    return model


class _SpacesOf(gym.Env):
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
    rllib`` (its ``policy.pt`` or a checkpoint folder): see :func:`frontier_gym.rllib.policy.load_policy`.
    """
    path = Path(path)
    if path.is_dir() and (path / "rllib_checkpoint.json").is_file():
        from frontier_gym.rllib.policy import load_policy  # an RLlib checkpoint: its policy.pt, weights only

        return load_policy(path)
    if path.is_dir():
        raise IsADirectoryError(f"model {path}: is a directory; allowed: the model.zip or policy.pt written by frontier-gym train")
    meta = _meta_naming(path)
    if meta is not None and meta.get("engine") == "rllib":
        from frontier_gym.rllib.policy import load_policy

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
    maskable = module.startswith("sb3_contrib") or module == "frontier_gym.training.row_policy"
    algo = (meta or {}).get("algo") or ("maskable_ppo" if maskable else "ppo")
    try:
        model = algo_class(algo).load(str(path), device="cpu")
    except Exception as e:  # noqa: BLE001 - SB3 raises anything its unpickled contents raise
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise ValueError(f"model {path}: stable-baselines3 could not load it ({type(e).__name__}: {first})") from e
    return model, dict((meta or {}).get("overrides") or {})


def model_policy(model: Any, env: Any) -> Any:
    """``obs → action`` of a loaded model on ``env``, passing the action masks to MaskablePPO."""
    if type(model).__name__ == "MaskablePPO":
        return lambda obs: model.predict(obs, action_masks=env.action_masks(), deterministic=True)[0]
    return lambda obs: model.predict(obs, deterministic=True)[0]


def team_model_policy(model: Any, env: Any) -> Any:
    """``observations → actions`` (dicts by agent) of a model shared by the team of the parallel
    ``env``: each robot's action from its own observation, with its own action mask for
    MaskablePPO."""
    if type(model).__name__ == "MaskablePPO":
        return lambda obs: {a: model.predict(x, action_masks=env.action_mask(a), deterministic=True)[0]
                            for a, x in obs.items()}
    return lambda obs: {a: model.predict(x, deterministic=True)[0] for a, x in obs.items()}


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
