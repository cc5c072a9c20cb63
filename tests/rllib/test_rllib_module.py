"""ExploreRLModule on the observation as the env emits it: output shapes, masking, values;
the env creators and the native batch inside an env runner."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

import gymnasium as gym
import numpy as np
import torch
from ray.rllib.core.columns import Columns
from ray.rllib.core.distribution.torch.torch_distribution import TorchCategorical

import frontier_gym
from frontier_gym import rllib
from frontier_gym.envs.vector import ExploreVectorEnv

SMALL = {"world": {"width": 8.0, "height": 8.0}}


def module_for(mode: str, **model_config):
    env = frontier_gym.make("office", action={"mode": mode}, **SMALL)
    return rllib.ExploreRLModule(
        observation_space=env.observation_space,
        action_space=env.action_space,
        model_config={"action_mode": mode, **model_config},
    )


def vector_obs(mode: str, worlds: int = 3, steps: int = 5) -> dict[str, np.ndarray]:
    """A batch of observations straight from the native vector env (uint8 images, tables)."""
    venv = ExploreVectorEnv(worlds, "office", action={"mode": mode}, **SMALL)
    obs, _ = venv.reset(seed=0)
    for _ in range(steps):
        obs, *_ = venv.step(venv.action_space.sample())
    return obs


def as_batch(obs: dict[str, np.ndarray]) -> dict:
    return {Columns.OBS: {k: torch.as_tensor(v) for k, v in obs.items()}}


@pytest.mark.parametrize("mode, width", [("frontier", 16), ("discrete", 5), ("velocity", 4), ("waypoint", 4)])
def test_outputs_have_the_shape_of_the_action_distribution(mode, width):
    module = module_for(mode)
    obs = vector_obs(mode)
    assert obs["map"].dtype == np.uint8 and obs["map"].shape == (3, 5, 64, 64)  # as emitted: no flattening
    out = module.forward_exploration(as_batch(obs))
    assert out[Columns.ACTION_DIST_INPUTS].shape == (3, width)
    train = module.forward_train(as_batch(obs))
    assert train[Columns.EMBEDDINGS].shape == (3, 256)
    values = module.compute_values(as_batch(obs))
    assert values.shape == (3,) and torch.isfinite(values).all()
    # The same values from the embeddings of forward_train (PPO's learner passes them).
    assert torch.allclose(module.compute_values(as_batch(obs), train[Columns.EMBEDDINGS]), values)


def test_a_single_env_observation_with_a_batch_axis_is_accepted():
    module = module_for("frontier")
    env = frontier_gym.make("office", action={"mode": "frontier"}, **SMALL)
    obs, _ = env.reset(seed=1)
    out = module.forward_inference({Columns.OBS: {k: torch.as_tensor(v[None]) for k, v in obs.items()}})
    assert out[Columns.ACTION_DIST_INPUTS].shape == (1, 16)


def test_rows_without_a_cluster_are_masked_and_never_sampled():
    module = module_for("frontier")
    obs = vector_obs("frontier", worlds=4)
    valid = obs["frontiers"][..., 0] > 0.5
    assert valid.any(1).all() and not valid.all(), "the test needs worlds with some valid and some empty rows"
    logits = module.forward_exploration(as_batch(obs))[Columns.ACTION_DIST_INPUTS]
    assert (logits[torch.as_tensor(~valid)] == rllib.MASKED_LOGIT).all()
    assert (logits[torch.as_tensor(valid)] > rllib.MASKED_LOGIT / 2).all()
    dist = TorchCategorical(logits=logits)  # what PPO samples exploration actions from
    samples = torch.stack([dist.sample() for _ in range(500)])  # (500, worlds)
    for w in range(4):
        assert set(samples[:, w].tolist()) <= set(np.flatnonzero(valid[w]).tolist())


def test_the_mask_is_the_envs_action_mask():
    venv = ExploreVectorEnv(3, "office", action={"mode": "frontier"}, **SMALL)
    obs, _ = venv.reset(seed=3)
    for _ in range(20):
        masks = venv.action_masks()
        live = masks.any(1)
        module_mask = rllib.ExploreRLModule.action_mask_of({k: torch.as_tensor(v) for k, v in obs.items()}).numpy()
        assert (module_mask[live] == masks[live]).all()
        obs, *_ = venv.step(np.array([int(np.flatnonzero(m)[0]) if m.any() else 0 for m in masks]))


def test_a_world_with_no_valid_row_keeps_every_row():
    # After the last frontier is gone the world waits for its reset: its action is ignored,
    # and a fully masked row would make the distribution undefined.
    module = module_for("frontier")
    obs = vector_obs("frontier", worlds=2)
    obs["frontiers"][1] = 0.0
    logits = module.forward_exploration(as_batch(obs))[Columns.ACTION_DIST_INPUTS]
    assert (logits[1] > rllib.MASKED_LOGIT / 2).all()
    assert torch.isfinite(torch.softmax(logits, -1)).all()


def test_an_action_mask_key_wins_over_the_valid_column():
    module = module_for("frontier")
    obs = vector_obs("frontier", worlds=2)
    obs["action_mask"] = np.zeros((2, 16), dtype=np.float32)
    obs["action_mask"][:, 3] = 1.0
    logits = module.forward_inference(as_batch(obs))[Columns.ACTION_DIST_INPUTS]
    assert (logits.argmax(-1) == 3).all()
    assert (logits[:, [0, 1, 2, 4]] == rllib.MASKED_LOGIT).all()


def test_gradients_reach_every_encoder():
    module = module_for("frontier")
    out = module.forward_train(as_batch(vector_obs("frontier")))
    loss = out[Columns.ACTION_DIST_INPUTS].clamp(min=-10).sum() + module.compute_values(
        {}, out[Columns.EMBEDDINGS]
    ).sum()
    loss.backward()
    for name in ("map_encoder", "global_encoder", "frontier_encoder", "state_encoder", "row_head"):
        grads = [p.grad for p in getattr(module, name).parameters()]
        assert all(g is not None for g in grads) and any(g.abs().sum() > 0 for g in grads), name


def test_bad_spaces_are_refused_with_one_line():
    with pytest.raises(ValueError, match="Dict observation with keys map, global_map, frontiers, state"):
        rllib.ExploreRLModule(observation_space=gym.spaces.Box(0, 1, (4,)), action_space=gym.spaces.Discrete(2))
    env = frontier_gym.make("office", **SMALL)
    with pytest.raises(ValueError, match=r"must be Discrete\(16\)"):
        rllib.ExploreRLModule(
            observation_space=env.observation_space, action_space=gym.spaces.Discrete(5), model_config={"action_mode": "frontier"}
        )
    tiny = gym.spaces.Dict({**env.observation_space.spaces, "map": gym.spaces.Box(0, 255, (5, 4, 4), np.uint8)})
    with pytest.raises(ValueError, match="too small for the CNN"):
        rllib.ExploreRLModule(observation_space=tiny, action_space=env.action_space)


def test_env_creators_build_the_native_batch_in_vector_mode():
    venv = rllib.env_creator({"scenario": "office", "overrides": SMALL, "num_envs": 3})
    assert isinstance(venv, ExploreVectorEnv) and venv.num_envs == 3
    env = rllib.env_creator({"scenario": "office", "overrides": SMALL})
    assert isinstance(env, frontier_gym.ExploreEnv)
    with pytest.raises(ValueError, match=r"unknown single-agent env_config key\(s\) 'scenarios'; allowed: scenario"):
        rllib.env_creator({"scenarios": "office"})
    with pytest.raises(ValueError, match="overrides'] must be a dict"):
        rllib.env_creator({"overrides": "lidar.beams=90"})
    team = rllib.multi_agent_env_creator({"scenario": "hotel", "overrides": {"action": {"mode": "frontier"}}})
    assert team.possible_agents == ["robot_0", "robot_1"]
    obs, _ = team.reset(seed=0)
    actions = {a: int(np.flatnonzero(team.action_mask(a))[0]) for a in obs}
    _, rewards, terms, truncs, _ = team.step(actions)
    assert set(rewards) == {"robot_0", "robot_1"} and terms["__all__"] is False and truncs["__all__"] is False


@pytest.mark.parametrize("vectorize, kind", [("native", ExploreVectorEnv), ("sync", gym.vector.SyncVectorEnv)])
def test_an_env_runner_steps_its_worlds_as_configured(vectorize, kind):
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    config = rllib.ppo_config("office", {"action": {"mode": "frontier"}, **SMALL}, env_runners=0, envs_per_runner=3, vectorize=vectorize)
    runner = SingleAgentEnvRunner(config=config)
    try:
        assert isinstance(runner.env.unwrapped, kind) and runner.env.unwrapped.num_envs == 3
        episodes = runner.sample(num_timesteps=30, random_actions=False)
        assert sum(len(e) for e in episodes) >= 30
    finally:
        runner.stop()


def test_bad_ppo_settings_are_refused():
    with pytest.raises(ValueError, match="vectorize must be 'native' or 'sync'"):
        rllib.ppo_config("office", vectorize="async")
    with pytest.raises(ValueError, match="envs_per_runner must be at least 1, got 0"):
        rllib.ppo_config("office", envs_per_runner=0)
