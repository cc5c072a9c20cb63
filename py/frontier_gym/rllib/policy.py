"""A trained RLlib policy loaded for evaluation: the :class:`~frontier_gym.rllib.ExploreRLModule`
rebuilt from ``train.json``, its weights read tensors-only (nothing unpickled)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from frontier_gym.models.folder import MAX_POLICY_BYTES, META_FILE, POLICY_FILE, check_regular_file, read_record


class RLlibPolicy:
    """A trained :class:`~frontier_gym.rllib.ExploreRLModule` acting on one robot's observation,
    with ``predict`` like stable-baselines3's (``deterministic``: the most likely action)."""

    def __init__(self, module: Any, multi_agent: bool) -> None:
        self.module = module
        self.multi_agent = multi_agent

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True, **kwargs: Any) -> tuple[Any, None]:
        import gymnasium as gym
        import torch
        from ray.rllib.core.columns import Columns

        batch = {k: torch.as_tensor(np.asarray(v)[None]) for k, v in obs.items()}
        with torch.no_grad():
            logits = self.module.forward_inference({Columns.OBS: batch})[Columns.ACTION_DIST_INPUTS][0]
        space = self.module.action_space
        if isinstance(space, gym.spaces.Discrete):
            if deterministic:
                return int(torch.argmax(logits)), None
            return int(torch.distributions.Categorical(logits=logits).sample()), None
        mean, log_std = logits.chunk(2)
        action = mean if deterministic else mean + torch.randn_like(mean) * log_std.exp()
        return np.clip(action.numpy(), space.low, space.high).astype(space.dtype), None


def is_checkpoint(path: str | Path) -> bool:
    """A folder written by :func:`save` (an RLlib checkpoint with ``train.json`` and ``policy.pt``)."""
    path = Path(path)
    return path.is_dir() and (path / "rllib_checkpoint.json").is_file()


def load_policy(path: str | Path, meta: dict[str, Any] | None = None) -> tuple[RLlibPolicy, dict[str, Any]]:
    """The policy of an RLlib run: ``path`` is its ``policy.pt`` or a checkpoint folder of it.
    The module is rebuilt from ``train.json`` and the environment it names, the weights read
    with ``torch.load(weights_only=True)``: nothing is unpickled. Returns it with the
    environment overrides it was trained with."""
    import warnings

    import torch

    from frontier_gym import rllib

    path = Path(path)
    folder = path if path.is_dir() else path.parent
    policy_file = folder / POLICY_FILE if path.is_dir() else path
    if meta is None:
        meta_file = folder / META_FILE
        if not meta_file.is_file():
            raise FileNotFoundError(f"{folder}: no {META_FILE}; allowed: a checkpoint or policy.pt written by frontier-gym train --engine rllib")
        meta = read_record(meta_file)
    if not isinstance(meta, dict) or meta.get("engine") != "rllib":
        raise ValueError(f"{folder / META_FILE}: not the record of an RLlib run (engine is not 'rllib')")
    scenario = meta.get("scenario")
    overrides = meta.get("overrides")
    model_config = meta.get("policy_kwargs")
    if not isinstance(scenario, str) or not isinstance(overrides, dict) or not isinstance(model_config, dict):
        raise ValueError(f"{folder / META_FILE}: scenario, overrides or policy_kwargs missing or of the wrong type")
    multi_agent = bool(meta.get("multi_agent", False))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_regular_file(policy_file, "policy weights", MAX_POLICY_BYTES)
            state = torch.load(policy_file, map_location="cpu", weights_only=True)
    except ValueError:
        raise
    except FileNotFoundError as e:
        raise FileNotFoundError(f"{policy_file}: the policy weights of this run do not exist") from e
    except Exception as e:  # noqa: BLE001 - torch raises UnpicklingError, RuntimeError, EOFError...
        raise ValueError(f"{policy_file}: not a file of tensors only, refused unread ({type(e).__name__})") from e
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"{policy_file}: not a module state_dict (names to tensors)")
    # The spaces the weights were trained on: the training environment, rebuilt.
    if multi_agent:
        env_config: dict[str, Any] = {"scenario": scenario, "overrides": overrides}
        if meta.get("robots") is not None:
            env_config["robots"] = int(meta["robots"])
        env: Any = rllib.ExploreMultiAgentEnv(env_config)
        obs_space, act_space = env.observation_spaces["robot_0"], env.action_spaces["robot_0"]
    else:
        env = rllib.env_creator({"scenario": scenario, "overrides": overrides})
        obs_space, act_space = env.observation_space, env.action_space
    module = rllib.ExploreRLModule(observation_space=obs_space, action_space=act_space, model_config=model_config)
    try:
        module.load_state_dict(state)
    except RuntimeError as e:
        first = (str(e).strip().splitlines() or [""])[0]
        raise ValueError(f"{policy_file}: the weights do not fit the module {META_FILE} describes ({first})") from e
    module.eval()
    return RLlibPolicy(module, multi_agent), dict(overrides)
