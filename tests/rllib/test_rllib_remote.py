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
