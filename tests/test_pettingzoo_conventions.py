"""PettingZoo's conventions, checked with PettingZoo's own tests: the API tests (parallel and
through the AEC conversion), seed tests, ``state()``, action masks in infos, the same info keys
at reset and after a step, the multi-robot scenarios' entry points and input errors."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test, state_test

import frontier_gym
from frontier_gym import ActionError, ConfigError, StateError
from frontier_gym.envs import hotel_v0, warehouse_v0
from frontier_gym.envs.parallel import ExploreParallelEnv
from frontier_gym.envs.parallel import env as aec_env

SMALL = {
    "lidar": {"beams": 90},
    "observation": {"crop_size": 32, "global_size": 32},
    "episode": {"max_steps": 30},
}


def _parallel(**kw) -> ExploreParallelEnv:
    return ExploreParallelEnv("hotel", **{**SMALL, **kw})


@pytest.mark.filterwarnings("ignore:unknown reset option")
def test_api_test_through_the_aec_conversion() -> None:
    api_test(aec_env(config="hotel", **SMALL), num_cycles=20)


@pytest.mark.filterwarnings("ignore:unknown reset option")
@pytest.mark.parametrize("mode", ["velocity", "frontier"])
def test_parallel_api_test(mode: str) -> None:
    parallel_api_test(_parallel(action={"mode": mode}), num_cycles=20)


def test_seed_tests() -> None:
    parallel_seed_test(lambda: _parallel(action={"mode": "discrete"}), num_cycles=15)
    seed_test(lambda: aec_env(config="hotel", **SMALL, action={"mode": "discrete"}), num_cycles=15)


def test_state_for_centralised_critics() -> None:
    env = _parallel()
    assert isinstance(env.state_space, spaces.Box) and env.state_space.dtype == np.float32
    observations, _ = env.reset(seed=1)
    state = env.state()
    assert env.state_space.contains(state)
    assert state.shape == (5 * 32 * 32 + 8 * 2,)
    np.testing.assert_array_equal(state[: 5 * 32 * 32], observations["robot_0"]["global_map"].ravel())
    np.testing.assert_array_equal(
        state[5 * 32 * 32 :].reshape(2, 8), np.stack([observations[a]["state"] for a in env.agents])
    )
    observations, *_ = env.step({a: np.array([1.0, 0.0], np.float32) for a in env.agents})
    np.testing.assert_array_equal(env.state()[-8:], observations["robot_1"]["state"])
    state_test(aec_env(config="hotel", **SMALL), _parallel(), num_cycles=5)
    with pytest.raises(StateError, match="reset"):
        _parallel().state()


def test_action_masks_are_in_the_infos_in_the_frontier_mode() -> None:
    env = _parallel(action={"mode": "frontier"})
    _, infos = env.reset(seed=0)
    for _ in range(3):
        for a in env.agents:
            mask = infos[a]["action_mask"]
            assert mask.dtype == np.int8 and mask.shape == (env.action_space(a).n,)
            np.testing.assert_array_equal(mask, env.action_mask(a).astype(np.int8))
            assert mask.any(), "clusters are in sight after the first scan"
        actions = {a: env.action_space(a).sample(infos[a]["action_mask"]) for a in env.agents}
        assert all(infos[a]["action_mask"][actions[a]] for a in env.agents)
        *_, infos = env.step(actions)
    velocity = _parallel()
    _, infos = velocity.reset(seed=0)
    assert "action_mask" not in infos["robot_0"], "a (K,) mask does not fit a Box action space"


def test_reset_and_step_infos_have_the_same_keys_and_arrays() -> None:
    env = _parallel()
    _, reset_infos = env.reset(seed=0)
    *_, step_infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    for a in env.agents:
        assert set(reset_infos[a]) == set(step_infos[a])
        assert not reset_infos[a]["robot_rewards"].any()
        for k, v in step_infos[a].items():
            assert not isinstance(v, list), f"{k} is a list"
        assert step_infos[a]["robot_gains"].shape == (2,) and step_infos[a]["robot_gains"].dtype == np.float64
    # Each agent's info is its own (changing one does not change another's).
    step_infos["robot_0"]["robot_gains"][0] = -1.0
    assert step_infos["robot_1"]["robot_gains"][0] != -1.0


def test_step_before_reset_after_the_end_and_bad_actions() -> None:
    env = _parallel(episode={"max_steps": 2})
    zeros = {a: np.zeros(2, np.float32) for a in env.possible_agents}
    with pytest.raises(StateError, match="reset"):
        env.step(zeros)
    env.reset(seed=0)
    with pytest.raises(ActionError, match=r"dict of one action per live agent \(robot_0, robot_1\), got NoneType"):
        env.step(None)
    with pytest.raises(ActionError, match=r"not live: \['robot_7'\]"):
        env.step({**zeros, "robot_7": np.zeros(2)})
    with pytest.raises(ActionError, match=r"robot_1: action is None: velocity actions are two numbers"):
        env.step({"robot_0": np.zeros(2), "robot_1": None})
    with pytest.raises(ActionError, match=r"robot_0: got booleans"):
        env.step({"robot_0": np.zeros(2, bool), "robot_1": np.zeros(2)})
    env.step(zeros)
    env.step(zeros)
    assert env.agents == []
    with pytest.raises(StateError, match="episode is over"):
        env.step(zeros)
    with pytest.raises(ValueError, match=r"\[0, 2\*\*64\)"):
        env.reset(seed=2**64)


def test_reward_takes_the_reward_table() -> None:
    env = _parallel(reward={"collision_penalty": 0.5, "time_penalty": 0.01})
    assert env.reward_mode == "team"
    assert "collision_penalty = 0.5" in env.sim.config_toml
    env.reset(seed=0)
    _, rewards, *_, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    assert rewards["robot_0"] == pytest.approx(infos["robot_0"]["information_gain"] - 0.01, abs=1e-9)
    individual = _parallel(reward={"credit": "individual", "time_penalty": 0.01})
    assert individual.reward_mode == "individual" and "time_penalty = 0.01" in individual.sim.config_toml
    with pytest.raises(ConfigError, match=r"reward must be 'team' or 'individual'.*\[reward\] table"):
        _parallel(reward="shared")
    with pytest.raises(ConfigError, match="reward.collision_penaltyy"):
        _parallel(reward={"collision_penaltyy": 1.0})


def test_multi_robot_scenarios_have_pettingzoo_entry_points() -> None:
    hotel = hotel_v0.parallel_env(**SMALL)
    warehouse = warehouse_v0.parallel_env(**SMALL)
    assert hotel.possible_agents == ["robot_0", "robot_1"] and len(warehouse.possible_agents) == 4
    assert hotel.sim.name == "hotel" and warehouse.sim.name == "warehouse"
    aec = hotel_v0.env(**SMALL)
    aec.reset(seed=0)
    assert aec.agent_selection == "robot_0"
    assert hotel_v0.raw_env is ExploreParallelEnv
    assert isinstance(frontier_gym.parallel_env("warehouse"), ExploreParallelEnv)


@pytest.mark.parametrize("fmt", ["channels_last", "image", "flat"])
def test_parallel_env_observation_formats(fmt: str) -> None:
    env = _parallel(observation_format=fmt)
    observations, _ = env.reset(seed=2)
    for a in env.agents:
        assert env.observation_space(a).contains(observations[a])
    native, _ = _parallel().reset(seed=2)
    if fmt == "image":
        np.testing.assert_array_equal(observations["robot_1"], native["robot_1"]["map"].transpose(1, 2, 0))
