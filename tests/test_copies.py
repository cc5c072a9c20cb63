"""Copies of running episodes: pickle, deepcopy and cloudpickle continue exactly.

A `Simulator` pickles its configuration and the log of its episode (seed, map file, every
action); unpickling replays the log, so the copy and the original step on bit for bit. A
`VectorSimulator` copy is a fresh batch of the same worlds.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import frontier_gym
from conftest import ACTION_MODES
from frontier_gym import StateError, _core


def rollout(sim: _core.Simulator, actions: list, robots: int) -> list:
    """(reward, terminated, truncated, every observation array and info value) per step."""
    out = []
    for a in actions:
        reward, terminated, truncated, info = sim.step(a)
        obs = [sim.observe(r) for r in range(robots)]
        out.append((reward, terminated, truncated, obs, sim.poses().copy(), info))
        if terminated or truncated:
            break
    return out


def assert_same(a: list, b: list, what: str) -> None:
    assert len(a) == len(b), f"{what}: {len(a)} vs {len(b)} steps"
    for step, (x, y) in enumerate(zip(a, b)):
        assert x[:3] == y[:3], f"{what}, step {step}: reward/terminated/truncated differ"
        for ox, oy in zip(x[3], y[3]):
            for key in ox:
                np.testing.assert_array_equal(ox[key], oy[key], err_msg=f"{what}, step {step}, {key}")
        np.testing.assert_array_equal(x[4], y[4], err_msg=f"{what}, step {step}, poses")
        assert x[5].keys() == y[5].keys()
        for key in x[5]:
            np.testing.assert_array_equal(x[5][key], y[5][key], err_msg=f"{what}, step {step}, info {key}")


def actions_for(sim: _core.Simulator, rng: np.random.Generator, n: int) -> list:
    robots = sim.num_robots
    mode = sim.action_mode
    if mode in ("velocity", "waypoint"):
        return [rng.uniform(-1, 1, size=(robots, 2)) for _ in range(n)]
    k = len(sim.discrete_actions) if mode == "discrete" else 1
    return [rng.integers(0, k, size=robots) for _ in range(n)]


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("copier", ["pickle", "deepcopy"])
def test_a_copied_simulator_continues_exactly(mode: str, copier: str) -> None:
    sim = _core.Simulator("office", {"action": {"mode": mode}, "lidar": {"beams": 120}})
    sim.reset(11)
    rng = np.random.default_rng(5)
    rollout(sim, actions_for(sim, rng, 25), 1)
    clone = pickle.loads(pickle.dumps(sim)) if copier == "pickle" else copy.deepcopy(sim)
    for r in range(1):
        for key, value in sim.observe(r).items():
            np.testing.assert_array_equal(clone.observe(r)[key], value, err_msg=f"{mode}: {key} at the copy")
    later = actions_for(sim, rng, 25)
    assert_same(rollout(sim, later, 1), rollout(clone, later, 1), f"{mode} via {copier}")


def test_a_copied_team_continues_exactly() -> None:
    sim = _core.Simulator("hotel", {"map": {"sharing": "comm_range"}, "action": {"mode": "frontier"}})
    sim.reset(3)
    rng = np.random.default_rng(9)
    rollout(sim, actions_for(sim, rng, 15), sim.num_robots)
    clone = pickle.loads(pickle.dumps(sim))
    later = actions_for(sim, rng, 15)
    assert_same(rollout(sim, later, sim.num_robots), rollout(clone, later, sim.num_robots), "hotel team")


def test_a_copy_on_a_map_file_replays_on_that_map(tmp_path) -> None:
    sim = _core.Simulator("office")
    sim.reset(0)
    sim.save_world(tmp_path / "saved.yaml")
    other = _core.Simulator("office")
    other.reset(1, tmp_path / "saved.yaml")
    rng = np.random.default_rng(2)
    rollout(other, actions_for(other, rng, 10), 1)
    clone = pickle.loads(pickle.dumps(other))
    assert clone.map_file == other.map_file
    np.testing.assert_array_equal(clone.ground_truth(), other.ground_truth())
    later = actions_for(other, rng, 10)
    assert_same(rollout(other, later, 1), rollout(clone, later, 1), "map file")


def test_a_copy_before_reset_is_fresh() -> None:
    clone = pickle.loads(pickle.dumps(_core.Simulator("office", {"lidar": {"beams": 30}})))
    assert "beams = 30" in clone.config_toml
    with pytest.raises(StateError, match="before reset"):
        clone.step(np.zeros((1, 2)))


def test_a_copy_after_the_end_is_ended() -> None:
    sim = _core.Simulator("office", {"episode": {"max_steps": 3}})
    sim.reset(0)
    for _ in range(3):
        sim.step(np.zeros((1, 2)))
    clone = pickle.loads(pickle.dumps(sim))
    assert clone.done
    with pytest.raises(StateError, match="after the episode ended"):
        clone.step(np.zeros((1, 2)))


def test_a_copied_env_continues_exactly() -> None:
    env = frontier_gym.make("office", lidar={"beams": 90})
    env.reset(seed=4)
    env.action_space.seed(4)
    for _ in range(10):
        env.step(env.action_space.sample())
    clone = copy.deepcopy(env)
    assert clone.np_random.bit_generator.state == env.np_random.bit_generator.state
    for step in range(10):
        action = env.action_space.sample()
        a, b = env.step(action), clone.step(action)
        assert a[1:4] == b[1:4], f"step {step} after the copy"
        for key in a[0]:
            np.testing.assert_array_equal(a[0][key], b[0][key], err_msg=f"step {step}: {key}")
    # Seedless resets draw from the copied generator too.
    np.testing.assert_array_equal(env.reset()[0]["map"], clone.reset()[0]["map"])


def test_cloudpickle_ships_a_running_env() -> None:
    cloudpickle = pytest.importorskip("cloudpickle")
    env = frontier_gym.make("office", action={"mode": "frontier"})
    env.reset(seed=8)
    env.step(0)
    clone = cloudpickle.loads(cloudpickle.dumps(env))
    a, b = env.step(1), clone.step(1)
    np.testing.assert_array_equal(a[0]["frontiers"], b[0]["frontiers"])


def test_a_copied_vector_simulator_is_fresh_with_the_same_worlds() -> None:
    batch = _core.VectorSimulator("office", 3, 1, {"lidar": {"beams": 45}})
    clone = pickle.loads(pickle.dumps(batch))
    assert clone.num_envs == 3 and clone.threads == batch.threads
    seeds = np.array([1, 2, 3], dtype=np.uint64)
    batch.reset(seeds)
    clone.reset(seeds)
    for key in ("map", "global_map", "frontiers", "state"):
        np.testing.assert_array_equal(clone.buffers()[key], batch.buffers()[key], err_msg=key)


def test_a_copied_parallel_env_continues_exactly() -> None:
    env = frontier_gym.parallel_env(config="hotel", action={"mode": "frontier"})
    env.reset(seed=2)
    for _ in range(5):
        env.step({agent: 0 for agent in env.agents})
    clone = pickle.loads(pickle.dumps(env))
    assert clone.agents == env.agents
    for step in range(5):
        actions = {agent: step % 2 for agent in env.agents}
        a, b = env.step(actions), clone.step(actions)
        for agent in env.possible_agents:
            assert a[1][agent] == b[1][agent], f"step {step}: reward of {agent}"
            for key in a[0][agent]:
                np.testing.assert_array_equal(a[0][agent][key], b[0][agent][key], err_msg=f"step {step}: {agent} {key}")


def test_a_copied_vector_env_is_a_fresh_batch() -> None:
    from frontier_gym.envs.vector import ExploreVectorEnv

    venv = ExploreVectorEnv(2, "office", lidar={"beams": 60})
    venv.reset(seed=5)
    venv.step(venv.action_space.sample())
    clone = pickle.loads(pickle.dumps(venv))
    assert clone.num_envs == 2 and clone.autoreset_mode == venv.autoreset_mode
    a, _ = venv.reset(seed=9)
    b, _ = clone.reset(seed=9)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_a_copied_sb3_vec_env_steps() -> None:
    pytest.importorskip("stable_baselines3")
    cloudpickle = pytest.importorskip("cloudpickle")
    from frontier_gym.sb3.vec_env import ExploreVecEnv

    venv = ExploreVecEnv(2, "office", lidar={"beams": 60})
    clone = cloudpickle.loads(cloudpickle.dumps(venv))
    clone.seed(3)
    venv.seed(3)
    np.testing.assert_array_equal(clone.reset()["map"], venv.reset()["map"])
    actions = np.zeros((2, 2), dtype=np.float32)
    np.testing.assert_array_equal(clone.step(actions)[1], venv.step(actions)[1])
