"""stable-baselines3's VecEnv wrappers on ``ExploreVecEnv``: video recording, frame stacking,
normalisation, and what they read from it (``render_mode``, ``metadata``, ``get_attr``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize, VecVideoRecorder

from frontier_gym.sb3.vec_env import ExploreVecEnv

SMALL = {
    "world": {"width": 8.0, "height": 8.0},
    "lidar": {"beams": 90},
    "observation": {"crop_size": 16, "global_size": 16, "max_frontiers": 4},
    "episode": {"max_steps": 20},
}


def test_render_mode_render_and_attributes() -> None:
    venv = ExploreVecEnv(2, "office", render_mode="rgb_array", **SMALL)
    assert venv.render_mode == "rgb_array" and venv.metadata["render_fps"] == 10
    venv.reset()
    image = venv.render()
    assert image is not None and image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
    single = venv.env_method("render", indices=0)[0]
    assert image.shape[0] * image.shape[1] >= 2 * single.shape[0] * single.shape[1], "both worlds tiled"
    spec = venv.get_attr("spec")[0]
    assert spec.max_episode_steps == 20
    rebuilt = gym.make(spec)
    assert rebuilt.observation_space == venv.observation_space
    assert venv.get_attr("render_mode") == ["rgb_array", "rgb_array"]
    assert ExploreVecEnv(1, "office", **SMALL).render_mode is None
    with pytest.raises(ValueError, match=r"render_mode must be one of \['rgb_array'\] or None, got 'human'"):
        ExploreVecEnv(1, "office", render_mode="human", **SMALL)


def test_vec_video_recorder_writes_a_video(tmp_path) -> None:
    pytest.importorskip("moviepy")
    venv = VecVideoRecorder(
        ExploreVecEnv(2, "office", render_mode="rgb_array", **SMALL),
        str(tmp_path),
        record_video_trigger=lambda step: step == 0,
        video_length=8,
        name_prefix="explore",
    )
    venv.reset()
    for _ in range(10):
        venv.step(np.zeros((2, 2), np.float32))
    venv.close()
    videos = list(tmp_path.glob("explore*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 0


@pytest.mark.parametrize("fmt", ["dict", "image"])
def test_vec_frame_stack(fmt: str) -> None:
    venv = VecFrameStack(ExploreVecEnv(2, "office", observation_format=fmt, **SMALL), n_stack=3)
    obs = venv.reset()
    if fmt == "dict":
        # SB3 stacks along the channel axis it detects: channels first here.
        assert obs["map"].shape == (2, 15, 16, 16) and obs["state"].shape == (2, 24)
    else:
        assert obs.shape == (2, 16, 16, 15)
    obs, *_ = venv.step(np.zeros((2, 2), np.float32))
    assert venv.observation_space.contains(obs[0] if fmt == "image" else {k: v[0] for k, v in obs.items()})


@pytest.mark.parametrize("fmt", ["dict", "flat"])
def test_vec_normalize_and_ppo(fmt: str) -> None:
    venv = VecNormalize(ExploreVecEnv(2, "office", observation_format=fmt, **SMALL))
    obs = venv.reset()
    policy = "MultiInputPolicy" if fmt == "dict" else "MlpPolicy"
    model = PPO(policy, venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    assert venv.ret_rms.count > 1
    if fmt == "flat":
        assert obs.dtype == np.float32 and np.abs(obs).max() <= venv.clip_obs
