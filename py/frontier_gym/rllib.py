"""Ray RLlib (new API stack): env creators, an RLModule for the ``Dict`` observation, PPO configs.

Importing this module registers two env names with Ray's registry, so remote env runners on any
node of a cluster build the environments with no user code (``frontier-gym`` must be installed
on every node):

- :data:`ENV` (``"frontier_gym"``): the single-robot env. In vector mode
  (``gym_env_vectorize_mode="vector_entry_point"``, what :func:`ppo_config` sets) each env runner
  steps its ``num_envs_per_env_runner`` worlds as one native :class:`ExploreVectorEnv` (Rust
  threads, no Python loop of single envs).
- :data:`MULTI_AGENT_ENV` (``"frontier_gym_multi_agent"``): several robots in one world, an
  RLlib ``MultiAgentEnv`` over :class:`~frontier_gym.multi.ExploreParallelEnv`.

The Gymnasium ids (``"frontier_gym/Office-v0"``, …) are registered with Ray as well, for
``config.environment(<id>)`` on remote env runners.

``env_config`` of both: ``scenario`` (a shipped name or a TOML path), ``overrides`` (nested dicts
as for ``frontier_gym.make``), ``threads`` (native batch threads, 0 = one per core; default 1,
since each env runner already has its own CPU); the multi-agent env also takes ``robots`` and
``reward`` (as ``parallel_env``).

:class:`ExploreRLModule` reads the observation as the env emits it: a small CNN over ``map`` and
``global_map``, an MLP over each row of the ``frontiers`` table (pooled) and over ``state``. In
the ``frontier`` action mode each row of the table gets its own logit and rows without a cluster
are masked (the mask is the table's ``valid`` column, i.e. ``env.action_masks()``, or an
``action_mask`` key when a wrapper adds one), so a masked row is never sampled.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym import SCENARIO_IDS

try:
    import ray
    import torch
    from ray.rllib.callbacks.callbacks import RLlibCallback
    from ray.rllib.core.columns import Columns
    from ray.rllib.core.rl_module.apis.value_function_api import ValueFunctionAPI
    from ray.rllib.core.rl_module.torch import TorchRLModule
    from ray.rllib.env.multi_agent_env import MultiAgentEnv
    from ray.tune.registry import register_env
    from torch import nn
except ImportError as e:  # one line, naming the extra
    raise ImportError(f"frontier_gym.rllib needs Ray RLlib and torch: pip install 'frontier-gym[rllib]' ({e})") from e

__all__ = [
    "ENV",
    "MULTI_AGENT_ENV",
    "SHARED_POLICY",
    "ExploreMultiAgentEnv",
    "ExploreRLModule",
    "env_creator",
    "multi_agent_env_creator",
    "ppo_config",
]

ENV = "frontier_gym"
MULTI_AGENT_ENV = "frontier_gym_multi_agent"
SHARED_POLICY = "shared"
"""The policy every robot of a multi-agent run maps to (parameter sharing)."""

ENV_CONFIG_KEYS = ("scenario", "overrides", "threads")
MULTI_AGENT_CONFIG_KEYS = ("scenario", "overrides", "robots", "reward")
# Keys RLlib itself puts into the env context: never the user's.
_RLLIB_KEYS = ("num_envs",)

# Logit of a masked row: finite, so that a softmax over a fully masked row stays defined.
MASKED_LOGIT = -1e9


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
    from frontier_gym.env import ExploreEnv
    from frontier_gym.vector import ExploreVectorEnv

    config = _check_keys(config, ENV_CONFIG_KEYS, "single-agent")
    scenario = str(config.get("scenario", "office"))
    overrides = dict(config.get("overrides") or {})
    if "num_envs" in config:
        # NEXT_STEP autoreset is what RLlib's single-agent env runner expects of a vector env.
        return ExploreVectorEnv(int(config["num_envs"]), scenario, threads=int(config.get("threads", 1)), **overrides)
    return ExploreEnv(scenario, **overrides)


class ExploreMultiAgentEnv(MultiAgentEnv):
    """RLlib's ``MultiAgentEnv`` over :class:`~frontier_gym.multi.ExploreParallelEnv`: agents
    ``robot_0`` … ``robot_{n-1}``, each with the single-robot ``Dict`` observation; the episode
    ends for all robots at once (``__all__``)."""

    def __init__(self, config: Any = None) -> None:
        from frontier_gym.multi import ExploreParallelEnv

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


def scenario_env_creator(scenario: str, config: Any = None) -> Any:
    """:func:`env_creator` with ``scenario`` unless ``config`` names another."""
    return env_creator({"scenario": scenario, **dict(config or {})})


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
    register_env("frontier_gym/Explore-v0", env_creator)


register_envs()


# ---------------------------------------------------------------------------------------------
# The RLModule


def _conv_encoder(channels: int, out: int) -> nn.Module:
    # Strided convolutions then a fixed 4 x 4 pooling: any map side >= 8 gives the same width.
    return nn.Sequential(
        nn.Conv2d(channels, 16, 5, stride=2, padding=2),
        nn.ReLU(),
        nn.Conv2d(16, 32, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv2d(32, 32, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.AdaptiveAvgPool2d(4),
        nn.Flatten(),
        nn.Linear(32 * 16, out),
        nn.ReLU(),
    )


def _mlp(sizes: list[int]) -> nn.Module:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


OBS_KEYS = ("map", "global_map", "frontiers", "state")


class ExploreRLModule(TorchRLModule, ValueFunctionAPI):
    """PPO's policy and value function for the exploration ``Dict`` observation.

    Encoders: a CNN each over ``map`` and ``global_map`` (uint8, channels first, scaled to
    [0, 1]), an MLP over every row of ``frontiers`` (mean- and max-pooled over the valid rows),
    an MLP over ``state``; their features are joined by a two-layer trunk shared by the policy
    and value heads. In the ``frontier`` action mode (``model_config["action_mode"]``) the
    logit of row k comes from row k's features and the trunk, and rows that hold no cluster
    get the logit :data:`MASKED_LOGIT` (a world with no valid row keeps all rows: its action is
    ignored, it is waiting for its reset). Other modes: a linear head over the trunk.

    ``model_config``: ``action_mode`` (default ``"velocity"``), ``hidden`` (trunk width, 256),
    ``image_features`` (128), ``frontier_features`` (64).
    """

    def setup(self) -> None:
        space = self.observation_space
        if not isinstance(space, gym.spaces.Dict) or any(k not in space.spaces for k in OBS_KEYS):
            raise ValueError(f"ExploreRLModule reads a Dict observation with keys {', '.join(OBS_KEYS)}, got {space}")
        cfg = dict(self.model_config or {})
        self.action_mode = str(cfg.get("action_mode", "velocity"))
        hidden = int(cfg.get("hidden", 256))
        img = int(cfg.get("image_features", 128))
        row = int(cfg.get("frontier_features", 64))
        for key in ("map", "global_map"):
            if min(space[key].shape[1:]) < 8:
                raise ValueError(f"observation {key!r} of shape {space[key].shape} is too small for the CNN: use a side of at least 8")
        self.map_encoder = _conv_encoder(space["map"].shape[0], img)
        self.global_encoder = _conv_encoder(space["global_map"].shape[0], img)
        rows, columns = space["frontiers"].shape
        self.frontier_encoder = _mlp([columns, row, row])
        self.state_encoder = _mlp([space["state"].shape[0], 32])
        self.trunk = _mlp([2 * img + 2 * row + 32, hidden, hidden])
        self.value_head = nn.Linear(hidden, 1)
        if self.action_mode == "frontier":
            if not isinstance(self.action_space, gym.spaces.Discrete) or self.action_space.n != rows:
                raise ValueError(
                    f"frontier action mode: the action space must be Discrete({rows}) (one action per frontier row), "
                    f"got {self.action_space}"
                )
            self.row_head = nn.Sequential(nn.Linear(row + hidden, row), nn.ReLU(), nn.Linear(row, 1))
        else:
            if isinstance(self.action_space, gym.spaces.Discrete):
                outputs = int(self.action_space.n)
            elif isinstance(self.action_space, gym.spaces.Box):
                outputs = 2 * int(np.prod(self.action_space.shape))  # mean and log std
            else:
                raise ValueError(f"ExploreRLModule supports Discrete and Box actions, got {self.action_space}")
            self.action_head = nn.Linear(hidden, outputs)

    # -- encoders ------------------------------------------------------------------------------

    @staticmethod
    def action_mask_of(obs: dict[str, Any]) -> Any:
        """bool ``(B, K)``: the frontier rows that hold a cluster (``obs["action_mask"]`` when a
        wrapper provides it, else the ``valid`` column of the frontier table)."""
        if "action_mask" in obs:
            return torch.as_tensor(obs["action_mask"]) > 0.5
        return torch.as_tensor(obs["frontiers"])[..., 0] > 0.5

    def _features(self, obs: dict[str, Any]) -> tuple[Any, Any, Any]:
        frontiers = torch.as_tensor(obs["frontiers"], dtype=torch.float32)
        valid = self.action_mask_of(obs)
        rows = self.frontier_encoder(frontiers)  # (B, K, row)
        w = valid.unsqueeze(-1).float()
        count = w.sum(1).clamp(min=1.0)
        mean = (rows * w).sum(1) / count
        peak = torch.where(valid.unsqueeze(-1), rows, torch.zeros_like(rows)).amax(1)
        parts = [
            self.map_encoder(torch.as_tensor(obs["map"]).float() / 255.0),
            self.global_encoder(torch.as_tensor(obs["global_map"]).float() / 255.0),
            mean,
            peak,
            self.state_encoder(torch.as_tensor(obs["state"], dtype=torch.float32)),
        ]
        return self.trunk(torch.cat(parts, dim=-1)), rows, valid

    def _logits(self, obs: dict[str, Any]) -> tuple[Any, Any]:
        embedding, rows, valid = self._features(obs)
        if self.action_mode != "frontier":
            return self.action_head(embedding), embedding
        context = embedding.unsqueeze(1).expand(-1, rows.shape[1], -1)
        logits = self.row_head(torch.cat([rows, context], dim=-1)).squeeze(-1)
        # A world with no valid row (episode over, reset next step) keeps all rows.
        keep = valid | ~valid.any(-1, keepdim=True)
        return torch.where(keep, logits, torch.full_like(logits, MASKED_LOGIT)), embedding

    # -- RLModule API --------------------------------------------------------------------------

    def _forward(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        logits, _ = self._logits(batch[Columns.OBS])
        return {Columns.ACTION_DIST_INPUTS: logits}

    def _forward_train(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        logits, embedding = self._logits(batch[Columns.OBS])
        return {Columns.ACTION_DIST_INPUTS: logits, Columns.EMBEDDINGS: embedding}

    def compute_values(self, batch: dict[str, Any], embeddings: Any = None) -> Any:
        if embeddings is None:
            embeddings, _, _ = self._features(batch[Columns.OBS])
        return self.value_head(embeddings).squeeze(-1)


# ---------------------------------------------------------------------------------------------
# PPO configurations


def shared_policy(agent_id: Any, episode: Any = None, **kwargs: Any) -> str:
    """Every robot acts with one policy (parameter sharing)."""
    return SHARED_POLICY


def scenario_action_mode(scenario: str, overrides: dict[str, Any]) -> str:
    action = overrides.get("action") or {}
    if "mode" in action:
        return str(action["mode"])
    from frontier_gym._core import Simulator

    return Simulator(scenario, overrides or None).action_mode


def ppo_config(
    scenario: str = "office",
    overrides: dict[str, Any] | None = None,
    env_runners: int = 1,
    envs_per_runner: int = 4,
    multi_agent: bool = False,
    seed: int = 0,
    vectorize: str = "native",
    rollout_length: int = 64,
    minibatch_size: int = 128,
    epochs: int = 2,
    model_config: dict[str, Any] | None = None,
    callbacks: Any = None,
    robots: int | None = None,
) -> Any:
    """A ``PPOConfig`` for ``scenario``: the :class:`ExploreRLModule`, ``env_runners`` remote env
    runners (0: sample in the driver) of ``envs_per_runner`` worlds each, one local learner.

    ``vectorize``: ``"native"`` (each env runner steps its worlds as one native
    :class:`ExploreVectorEnv` through the vector entry point) or ``"sync"`` (RLlib's default: a
    Python loop over single :class:`ExploreEnv`); multi-agent runs always use RLlib's sync
    vector of multi-agent envs. ``multi_agent``: every robot of the scenario maps to the
    policy :data:`SHARED_POLICY`. A train batch is ``rollout_length`` steps of every world.
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    register_envs()
    if vectorize not in ("native", "sync"):
        raise ValueError(f"vectorize must be 'native' or 'sync', got {vectorize!r}")
    for name, value, low in (("env_runners", env_runners, 0), ("envs_per_runner", envs_per_runner, 1),
                             ("rollout_length", rollout_length, 1), ("minibatch_size", minibatch_size, 1), ("epochs", epochs, 1)):
        if int(value) < low:
            raise ValueError(f"{name} must be at least {low}, got {value}")
    overrides = dict(overrides or {})
    mode = scenario_action_mode(scenario, overrides)
    module = {"action_mode": mode, **(model_config or {})}
    worlds = max(int(env_runners), 1) * int(envs_per_runner)
    config = PPOConfig()
    if multi_agent:
        env_config: dict[str, Any] = {"scenario": scenario, "overrides": overrides}
        if robots is not None:
            env_config["robots"] = int(robots)
        config = config.environment(MULTI_AGENT_ENV, env_config=env_config).multi_agent(
            policies={SHARED_POLICY}, policy_mapping_fn=shared_policy
        )
        config = config.rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={SHARED_POLICY: RLModuleSpec(module_class=ExploreRLModule, model_config=module)}
            )
        )
        robots_per_world = int(robots) if robots is not None else _scenario_robots(scenario)
        vector_mode = "sync"
    else:
        config = config.environment(ENV, env_config={"scenario": scenario, "overrides": overrides, "threads": 1})
        config = config.rl_module(rl_module_spec=RLModuleSpec(module_class=ExploreRLModule, model_config=module))
        robots_per_world = 1
        vector_mode = "vector_entry_point" if vectorize == "native" else "sync"
    batch = int(rollout_length) * worlds * robots_per_world
    config = (
        config.env_runners(
            num_env_runners=int(env_runners),
            num_envs_per_env_runner=int(envs_per_runner),
            gym_env_vectorize_mode=vector_mode,
            num_cpus_per_env_runner=1,
            rollout_fragment_length=int(rollout_length),
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=batch,
            minibatch_size=min(int(minibatch_size), batch),
            num_epochs=int(epochs),
            lr=3e-4,
            entropy_coeff=0.01,
            gamma=0.99,
        )
        .debugging(seed=int(seed))
    )
    if callbacks is not None:
        config = config.callbacks(callbacks)
    return config


def _scenario_robots(scenario: str) -> int:
    from frontier_gym._core import scenario_robots

    return int(scenario_robots(scenario))


# ---------------------------------------------------------------------------------------------
# Where samples come from


class NodeSteps(RLlibCallback):
    """Logs, per env runner sample, the env steps taken on each Ray node
    (``env_runners/node_steps/<node id>``): how a run shows that every node sampled."""

    def on_sample_end(self, *, env_runner: Any = None, metrics_logger: Any = None, samples: Any = None, **kwargs: Any) -> None:
        if metrics_logger is None or not samples:
            return
        node = ray.get_runtime_context().get_node_id()[:12]
        metrics_logger.log_value(("node_steps", node), sum(len(e) for e in samples), reduce="sum")


def node_steps(result: dict[str, Any]) -> dict[str, float]:
    """``{node id: env steps}`` of a training result (needs :class:`NodeSteps` callbacks)."""
    return {k: float(v) for k, v in (result.get("env_runners", {}).get("node_steps") or {}).items()}
