"""PPO configurations for the exploration envs (single robot, native vector batches, parameter-shared
teams) and the callback that shows which Ray node sampled."""

from __future__ import annotations

from typing import Any

import ray
from ray.rllib.callbacks.callbacks import RLlibCallback

from frontier_gym.core.spec import shown
from frontier_gym.rllib.envs import ENV, MULTI_AGENT_ENV, SHARED_POLICY, register_envs
from frontier_gym.rllib.module import ExploreRLModule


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
        raise ValueError(f"vectorize must be 'native' or 'sync', got {shown(vectorize)}")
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
