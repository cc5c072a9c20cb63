"""stable-baselines3's VecEnv contract on the native batch."""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO

from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.sb3.vec_env import ExploreVecEnv

SMALL = {"world": {"width": 8.0, "height": 8.0}, "episode": {"max_steps": 10}}


def test_terminal_observation_is_the_true_last_observation() -> None:
    venv = ExploreVecEnv(2, "office", **SMALL)
    venv.seed(4)
    obs = venv.reset()
    single = ExploreEnv("office", **SMALL)
    ref_obs, _ = single.reset(seed=4)
    np.testing.assert_array_equal(obs["map"][0], ref_obs["map"])
    actions = np.array([[0.8, 0.3], [0.5, -0.2]], dtype=np.float32)
    for t in range(10):
        obs, rewards, dones, infos = venv.step(actions)
        ref_obs, ref_reward, term, trunc, _ = single.step(actions[0])
        assert rewards[0] == np.float32(ref_reward), f"reward at step {t}"
        if t < 9:
            assert not dones.any()
            np.testing.assert_array_equal(obs["map"][0], ref_obs["map"], err_msg=f"obs at step {t}")
    assert dones.all() and trunc and not term
    assert infos[0]["TimeLimit.truncated"] is True
    for k, v in ref_obs.items():
        np.testing.assert_array_equal(infos[0]["terminal_observation"][k], v, err_msg=f"terminal_observation[{k}]")
    assert infos[0]["step"] == 10, "the info of an ended world is its last step's"
    assert obs["state"][0][7] == 0.0, "the returned observation is the first of the next episode"


def test_ppo_learns_on_it_without_errors() -> None:
    venv = ExploreVecEnv(2, "office", **SMALL)
    model = PPO("MultiInputPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    assert model.num_timesteps >= 64
    assert venv.get_attr("render_mode") == [None, None]
    image = venv.env_method("render", indices=[1])[0]
    assert image.ndim == 3 and image.shape[2] == 3
