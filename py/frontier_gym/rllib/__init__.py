"""Ray RLlib (new API stack): env creators, an RLModule for the ``Dict`` observation, PPO configs.

Importing this module registers two env names with Ray's registry, so remote env runners on any
node of a cluster build the environments with no user code (``frontier-gym`` must be installed
on every node):

- :data:`ENV` (``"frontier_gym"``): the single-robot env. In vector mode
  (``gym_env_vectorize_mode="vector_entry_point"``, what :func:`ppo_config` sets) each env runner
  steps its ``num_envs_per_env_runner`` worlds as one native :class:`ExploreVectorEnv` (Rust
  threads, no Python loop of single envs).
- :data:`MULTI_AGENT_ENV` (``"frontier_gym_multi_agent"``): several robots in one world, an
  RLlib ``MultiAgentEnv`` over :class:`~frontier_gym.envs.parallel.ExploreParallelEnv`.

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

from frontier_gym.core.extras import missing_extra

try:
    import ray  # noqa: F401
    import torch  # noqa: F401
    from ray.rllib.core.rl_module.torch import TorchRLModule  # noqa: F401
except ImportError as e:  # one line, naming the extra
    raise missing_extra("frontier_gym.rllib (Ray RLlib)", e) from e

from frontier_gym.rllib.config import NodeSteps, node_steps, ppo_config, scenario_action_mode, shared_policy
from frontier_gym.rllib.envs import (
    ENV,
    ENV_CONFIG_KEYS,
    MULTI_AGENT_CONFIG_KEYS,
    MULTI_AGENT_ENV,
    SHARED_POLICY,
    ExploreMultiAgentEnv,
    env_creator,
    multi_agent_env_creator,
    register_envs,
    scenario_env_creator,
)
from frontier_gym.rllib.module import MASKED_LOGIT, OBS_KEYS, ExploreRLModule

__all__ = [
    "ENV",
    "ENV_CONFIG_KEYS",
    "MASKED_LOGIT",
    "MULTI_AGENT_CONFIG_KEYS",
    "MULTI_AGENT_ENV",
    "OBS_KEYS",
    "SHARED_POLICY",
    "ExploreMultiAgentEnv",
    "ExploreRLModule",
    "NodeSteps",
    "env_creator",
    "multi_agent_env_creator",
    "node_steps",
    "ppo_config",
    "register_envs",
    "scenario_action_mode",
    "scenario_env_creator",
    "shared_policy",
]
