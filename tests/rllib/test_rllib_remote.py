"""Remote env runners build the environments by name, with no user code on their side."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

from frontier_gym import rllib


def test_a_remote_env_runner_builds_the_native_batch_from_a_gymnasium_id(local_ray):
    # (The name rllib.ENV on remote runners: see test_rllib_cluster.py.)
    config = rllib.ppo_config("office", env_runners=1, envs_per_runner=3)
    config = config.environment("frontier_gym/Office-v0", env_config={"overrides": {"action": {"mode": "frontier"}}})
    algo = config.build_algo()
    try:
        # The runner is another process, which never imported frontier_gym itself.
        (found,) = algo.env_runner_group.foreach_env_runner(
            lambda r: (type(r.env.unwrapped).__name__, r.env.unwrapped.num_envs, r.env.unwrapped.action_mode, r.worker_index),
            local_env_runner=False,
        )
        assert found == ("ExploreVectorEnv", 3, "frontier", 1)
    finally:
        algo.stop()


def test_a_gymnasium_id_takes_gymnasium_makes_keywords_as_env_config():
    # What PPOConfig().environment("frontier_gym/Office-v0", env_config={...}) hands the creator.
    from ray.tune.registry import ENV_CREATOR, _global_registry

    creator = _global_registry.get(ENV_CREATOR, "frontier_gym/Office-v0")
    env = creator({"episode": {"max_steps": 7}, "observation_format": "flat"})
    assert type(env).__name__ == "ExploreEnv" and env.sim.max_steps == 7 and env.observation_space.shape is not None
    batch = creator({"episode": {"max_steps": 7}, "num_envs": 2})
    assert type(batch).__name__ == "ExploreVectorEnv" and batch.num_envs == 2
    explore = _global_registry.get(ENV_CREATOR, "frontier_gym/Explore-v0")({"config": "cave", "lidar": {"beams": 30}})
    assert explore.sim.name == "cave"
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        creator({"bogus": 1})
    # This module's own keys still read as before.
    assert creator({"overrides": {"action": {"mode": "frontier"}}}).action_mode == "frontier"
