"""RLlib's view of the environments: env creators for Ray's registry (single robot, native vector
batches, several robots as a ``MultiAgentEnv``), registered on import."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from ray.rllib.env.multi_agent_env import MultiAgentEnv
from ray.tune.registry import register_env

from frontier_gym import SCENARIO_IDS

ENV = "frontier_gym"
MULTI_AGENT_ENV = "frontier_gym_multi_agent"
SHARED_POLICY = "shared"
"""The policy every robot of a multi-agent run maps to (parameter sharing)."""

ENV_CONFIG_KEYS = ("scenario", "overrides", "threads")
MULTI_AGENT_CONFIG_KEYS = ("scenario", "overrides", "robots", "reward")
# Keys RLlib itself puts into the env context: never the user's.
_RLLIB_KEYS = ("num_envs",)



def _check_keys(config: Any, allowed: tuple[str, ...], what: str) -> dict[str, Any]:
    config = dict(config or {})
    unknown = sorted(str(k) for k in config if k not in allowed and k not in _RLLIB_KEYS)
    if unknown:
        raise ValueError(f"unknown {what} env_config key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(allowed)}")
    overrides = config.get("overrides") or {}
    if not isinstance(overrides, dict):
        raise ValueError(f"env_config['overrides'] must be a dict of TOML tables, got {type(overrides).__name__}")
    return config


def env_creator(config: Any = None) -> Any:
    """The single-robot env of ``config`` (see the module docstring). With ``num_envs`` in the
    config (RLlib adds it in ``vector_entry_point`` mode) a native :class:`ExploreVectorEnv` of that
    many worlds, else one :class:`ExploreEnv`."""
    from frontier_gym.envs.explore import ExploreEnv
    from frontier_gym.envs.vector import ExploreVectorEnv

    config = _check_keys(config, ENV_CONFIG_KEYS, "single-agent")
    scenario = str(config.get("scenario", "office"))
    overrides = dict(config.get("overrides") or {})
    if "num_envs" in config:
        # NEXT_STEP autoreset is what RLlib's single-agent env runner expects of a vector env.
        return ExploreVectorEnv(int(config["num_envs"]), scenario, threads=int(config.get("threads", 1)), **overrides)
    return ExploreEnv(scenario, **overrides)


class ExploreMultiAgentEnv(MultiAgentEnv):
    """RLlib's ``MultiAgentEnv`` over :class:`~frontier_gym.envs.parallel.ExploreParallelEnv`: agents
    ``robot_0`` … ``robot_{n-1}``, each with the single-robot ``Dict`` observation; the episode
    ends for all robots at once (``__all__``)."""

    def __init__(self, config: Any = None) -> None:
        from frontier_gym.envs.parallel import ExploreParallelEnv

        super().__init__()
        config = _check_keys(config, MULTI_AGENT_CONFIG_KEYS, "multi-agent")
        self.env = ExploreParallelEnv(
            str(config.get("scenario", "hotel")),
            robots=config.get("robots"),
            reward=str(config.get("reward", "team")),
            **dict(config.get("overrides") or {}),
        )
        self.possible_agents = list(self.env.possible_agents)
        self.agents = list(self.possible_agents)
        self.observation_spaces = {a: self.env.observation_space(a) for a in self.possible_agents}
        self.action_spaces = {a: self.env.action_space(a) for a in self.possible_agents}
        self.action_mode = self.env.action_mode

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self.agents = list(self.env.agents)
        return obs, infos

    def step(self, action_dict: dict[str, Any]):
        obs, rewards, terms, truncs, infos = self.env.step(action_dict)
        terms["__all__"] = any(terms.values())
        truncs["__all__"] = any(truncs.values()) and not terms["__all__"]
        self.agents = list(self.env.agents)
        return obs, rewards, terms, truncs, infos

    def action_mask(self, agent: str) -> np.ndarray:
        return self.env.action_mask(agent)


def multi_agent_env_creator(config: Any = None) -> ExploreMultiAgentEnv:
    """The multi-agent env of ``config`` (see the module docstring)."""
    return ExploreMultiAgentEnv(config)


def scenario_env_creator(scenario: str | None, config: Any = None) -> Any:
    """The env of a Gymnasium id (``scenario`` is its scenario; ``None`` for
    ``frontier_gym/Explore-v0``), built from ``env_config`` as ``gymnasium.make(id, **env_config)``
    builds it: the keywords of :class:`ExploreEnv` (the scenario tables such as ``episode`` or
    ``lidar``, ``observation_format``, ``max_episode_steps``, …; ``config`` for
    ``Explore-v0``). With ``num_envs`` (RLlib's ``vector_entry_point`` mode) the same as a
    native :class:`ExploreVectorEnv` on one thread, what the id's ``vector_entry_point`` is. An
    ``env_config`` of this module's own keys (``scenario``, ``overrides``, ``threads``) is read
    as :func:`env_creator` reads it."""
    from frontier_gym.envs.explore import ExploreEnv
    from frontier_gym.envs.vector import ExploreVectorEnv

    kwargs = dict(config or {})
    if set(kwargs) <= {*ENV_CONFIG_KEYS, *_RLLIB_KEYS} and set(kwargs) & set(ENV_CONFIG_KEYS):
        return env_creator({"scenario": scenario or "office", **kwargs})
    if scenario is not None:
        kwargs.setdefault("config", scenario)  # the id's own keyword, which gymnasium.make lets one override
    num_envs = kwargs.pop("num_envs", None)
    if num_envs is not None:
        return ExploreVectorEnv(int(num_envs), threads=1, **kwargs)
    return ExploreEnv(**kwargs)


def register_envs() -> None:
    """Register :data:`ENV`, :data:`MULTI_AGENT_ENV` and the Gymnasium ids with Ray's registry.

    Done on import; again by :func:`ppo_config`, because Ray's registry lives in the cluster it
    was flushed to: after ``ray.shutdown()`` a new ``ray.init()`` no longer knows the names."""
    register_env(ENV, env_creator)
    register_env(MULTI_AGENT_ENV, multi_agent_env_creator)
    # The Gymnasium ids too, so that `config.environment("frontier_gym/Office-v0")` works on
    # remote env runners, which never import frontier_gym themselves.
    for name, gym_id in SCENARIO_IDS.items():
        register_env(gym_id, functools.partial(scenario_env_creator, name))
    register_env("frontier_gym/Explore-v0", functools.partial(scenario_env_creator, None))


register_envs()
