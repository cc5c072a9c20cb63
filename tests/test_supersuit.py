"""SuperSuit's wrappers and vector constructors on the PettingZoo env, into SB3's PPO."""

from __future__ import annotations

import numpy as np
import pytest

ss = pytest.importorskip("supersuit")

from stable_baselines3 import PPO  # noqa: E402
from supersuit.vector import ConcatVecEnv  # noqa: E402
from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper  # noqa: E402

import frontier_gym  # noqa: E402

SMALL = {
    "lidar": {"beams": 90},
    "observation": {"crop_size": 16, "global_size": 16, "max_frontiers": 4},
    "episode": {"max_steps": 40},
}


def _parallel(fmt: str):
    return frontier_gym.parallel_env("hotel", observation_format=fmt, **SMALL)


@pytest.mark.parametrize("fmt", ["image", "flat"])
def test_observation_wrappers(fmt: str) -> None:
    stacked = ss.frame_stack_v1(_parallel(fmt), 3)
    observations, _ = stacked.reset(seed=0)
    single = _parallel(fmt).observation_space("robot_0").shape
    expected = single[:-1] + (3 * single[-1],)
    assert observations["robot_0"].shape == expected == stacked.observation_space("robot_0").shape
    typed = ss.dtype_v0(_parallel(fmt), np.float32)
    observations, _ = typed.reset(seed=0)
    assert observations["robot_1"].dtype == np.float32
    # Several episodes through the wrappers, each to its end.
    for wrapped in (stacked, typed):
        for seed in range(3):
            wrapped.reset(seed=seed)
            steps = 0
            while wrapped.agents:
                wrapped.step({a: np.zeros(2, np.float32) for a in wrapped.agents})
                steps += 1
            assert steps == SMALL["episode"]["max_steps"], f"episode {seed} ended after {steps} steps"


@pytest.mark.xfail(
    strict=True,
    reason="SuperSuit's black_death_v3 ends an episode only when every agent is terminated AND truncated, "
    "which an env whose robots end by one of the two never reports; the docs say not to use it here "
    "(every robot ends at once, so there is no dead agent to pad)",
)
def test_black_death_closes_its_episodes() -> None:
    padded = ss.black_death_v3(_parallel("flat"))
    for seed in range(2):
        padded.reset(seed=seed)
        for _ in range(SMALL["episode"]["max_steps"]):
            padded.step({a: np.zeros(2, np.float32) for a in padded.agents})
        assert not padded.agents, "the episode is over: no live agents"


def test_markov_vector_env_into_ppo() -> None:
    """``pettingzoo_env_to_vec_env_v1`` gives one vector env of the robots; SuperSuit's
    ``ConcatVecEnv`` over factories (no copy of a live env) and its SB3 adapter feed PPO
    (no ``seed=``: SuperSuit's ``ConcatVecEnv`` has no ``seed`` method for SB3 to call)."""
    vec = ss.pettingzoo_env_to_vec_env_v1(_parallel("flat"))
    assert vec.num_envs == 2
    venv = SB3VecEnvWrapper(ConcatVecEnv([lambda: ss.pettingzoo_env_to_vec_env_v1(_parallel("flat"))] * 2))
    assert venv.num_envs == 4
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=1, device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    obs = venv.reset()
    actions, _ = model.predict(obs)
    assert actions.shape == (4, 2)


@pytest.mark.parametrize("num_cpus", [0, 2], ids=["in_process", "subprocesses"])
def test_concat_vec_envs_into_ppo(num_cpus: int) -> None:
    # concat_vec_envs_v1 copies the env with cloudpickle (into worker processes with num_cpus).
    vec = ss.pettingzoo_env_to_vec_env_v1(_parallel("flat"))
    venv = ss.concat_vec_envs_v1(vec, 2, num_cpus=num_cpus, base_class="stable_baselines3")
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=1, device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
