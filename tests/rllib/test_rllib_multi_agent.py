"""Multi-agent PPO with one shared policy on the hotel (two robots), frontier actions, masks."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

from typing import Any

import numpy as np
from ray.tune.registry import register_env

from frontier_gym import rllib

CHECKED_ENV = "frontier_gym_multi_agent_checked"


class CheckedTeam(rllib.ExploreMultiAgentEnv):
    """The multi-agent env, recording for every action it receives whether its row was valid."""

    actions: list[tuple[str, int, bool]] = []  # (agent, row, valid); the env runs in this process

    def step(self, action_dict: dict[str, Any]):
        for agent, row in action_dict.items():
            mask = self.action_mask(agent)
            # A robot with no cluster left has no valid row: any row is then as good (it turns).
            CheckedTeam.actions.append((agent, int(row), bool(mask[int(row)]) or not mask.any()))
        return super().step(action_dict)



def test_one_iteration_of_shared_policy_ppo_on_the_hotel_never_sends_a_masked_action(local_ray):
    overrides = {"action": {"mode": "frontier"}, "episode": {"max_steps": 40}}
    config = rllib.ppo_config("hotel", overrides, env_runners=0, envs_per_runner=1, multi_agent=True, rollout_length=48)
    register_env(CHECKED_ENV, CheckedTeam)  # in this test's Ray: the registry lives in the cluster
    config = config.environment(CHECKED_ENV, env_config={"scenario": "hotel", "overrides": overrides})
    algo = config.build_algo()
    try:
        CheckedTeam.actions.clear()
        result = algo.train()
        assert set(algo.config.policies) == {rllib.SHARED_POLICY}
        shared = result["learners"][rllib.SHARED_POLICY]
        assert shared["num_module_steps_trained"] > 0 and np.isfinite(shared["total_loss"])
        # Both robots acted, through the one shared module.
        agent_steps = result["env_runners"]["num_agent_steps_sampled"]
        assert set(agent_steps) == {"robot_0", "robot_1"} and min(agent_steps.values()) >= 40
        module = algo.get_module(rllib.SHARED_POLICY)
        assert isinstance(module, rllib.ExploreRLModule) and module.action_mode == "frontier"
    finally:
        algo.stop()
    assert {a for a, _, _ in CheckedTeam.actions} == {"robot_0", "robot_1"}
    assert len(CheckedTeam.actions) >= 80
    masked = [(a, row) for a, row, valid in CheckedTeam.actions if not valid]
    assert masked == [], f"masked rows sent to the env: {masked[:5]}"
    # The policy did choose among several rows, not only the first valid one.
    assert len({row for _, row, _ in CheckedTeam.actions}) > 1
