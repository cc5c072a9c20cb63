"""The SB3 features extractor for this observation: shapes, a set encoder of the frontier
table, and training and loading through ``frontier-gym train``'s path."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

import frontier_gym  # noqa: E402
from frontier_gym.training.extractor import ExplorationExtractor, FrontierSetEncoder  # noqa: E402


def batch(env, n: int = 3, seed: int = 0) -> dict[str, torch.Tensor]:
    obs = []
    env.reset(seed=seed)
    for _ in range(n):
        o, *_ = env.step(env.action_space.sample())
        obs.append(o)
    return {k: torch.as_tensor(np.stack([o[k] for o in obs])).float() for k in obs[0]}


@pytest.mark.parametrize("crop", [16, 64])
def test_features_have_the_declared_size(crop: int) -> None:
    env = frontier_gym.make("office", observation={"crop_size": crop, "global_size": crop})
    extractor = ExplorationExtractor(env.observation_space)
    features = extractor(batch(env))
    assert features.shape == (3, extractor.features_dim) == (3, 256)
    assert torch.isfinite(features).all()


def test_the_frontier_encoder_reads_a_set() -> None:
    torch.manual_seed(0)
    encoder = FrontierSetEncoder(8, 6, row_features=0)
    table = torch.zeros(2, 6, 8)
    table[:, :4, 0] = 1.0  # four valid rows, two empty ones
    table[:, :4, 1:] = torch.randn(2, 4, 7)
    base = encoder(table)
    # Any order of the rows: the same features.
    shuffled = table[:, torch.tensor([3, 1, 5, 0, 4, 2])]
    torch.testing.assert_close(encoder(shuffled), base)
    # Whatever an invalid row holds, it counts for nothing.
    noisy = table.clone()
    noisy[:, 4:, 1:] = 50.0
    torch.testing.assert_close(encoder(noisy), base)
    # One more valid row changes the features; no valid row gives zeros.
    more = table.clone()
    more[:, 4, 0] = 1.0
    more[:, 4, 1:] = 2.0
    assert not torch.allclose(encoder(more), base)
    assert torch.equal(encoder(torch.zeros(1, 6, 8)), torch.zeros(1, encoder.out_dim))


def test_the_row_features_say_which_row_is_which() -> None:
    """The frontier action mode names rows: the ordered part must follow the rows, the pooled
    part must not."""
    torch.manual_seed(0)
    encoder = FrontierSetEncoder(8, 6, row_features=4)
    assert encoder.out_dim == 2 * 64 + 6 * 4
    table = torch.zeros(1, 6, 8)
    table[:, :3, 0] = 1.0
    table[:, :3, 1:] = torch.randn(1, 3, 7)
    swapped = table[:, torch.tensor([1, 0, 2, 3, 4, 5])]
    base, other = encoder(table), encoder(swapped)
    torch.testing.assert_close(other[:, :128], base[:, :128])
    ordered, ordered_swapped = base[:, 128:].view(6, 4), other[:, 128:].view(6, 4)
    assert not torch.allclose(ordered, ordered_swapped), "swapping rows 0 and 1 must change the ordered features"
    torch.testing.assert_close(ordered_swapped[0], ordered[1])
    torch.testing.assert_close(ordered_swapped[1], ordered[0])
    assert torch.equal(ordered[3:], torch.zeros(3, 4)), "empty rows must give zeros"


def test_an_observation_without_the_tables_is_a_clear_error() -> None:
    import gymnasium

    space = gymnasium.spaces.Dict({"map": gymnasium.spaces.Box(0, 255, (5, 16, 16), np.uint8)})
    with pytest.raises(ValueError, match="lacks"):
        ExplorationExtractor(space)


def test_train_uses_the_extractor_and_eval_loads_it(tmp_path) -> None:
    from frontier_gym.training.train import load_model, train

    out = tmp_path / "run"
    overrides = {"observation": {"crop_size": 24, "global_size": 24}, "episode": {"max_steps": 50}}
    train("office", timesteps=64, envs=2, out=str(out), progress=False, ppo_kwargs={"n_steps": 32, "batch_size": 32}, **overrides)
    meta = json.loads((out / "train.json").read_text())
    assert meta["policy_kwargs"]["features_extractor_class"] == "ExplorationExtractor"
    # 24-pixel crops: too small for NatureCNN, fine for this extractor.
    (out / "model.zip").unlink()  # nothing is unpickled: the weights and train.json suffice
    model, loaded_overrides = load_model(out / "policy.pt")
    assert isinstance(model.policy.features_extractor, ExplorationExtractor)
    assert loaded_overrides == overrides
    env = frontier_gym.make("office", **overrides)
    obs, _ = env.reset(seed=1)
    a1, _ = model.predict(obs, deterministic=True)
    a2, _ = load_model(out / "policy.pt")[0].predict(obs, deterministic=True)
    np.testing.assert_array_equal(a1, a2)


@pytest.mark.parametrize("crop", [12, 16, 64])
def test_the_patch_product_is_the_convolution(crop: int) -> None:
    """MapEncoder computes its 4 × 4-patch convolution as one matrix product: the same function
    as the Conv2d layer it keeps (and whose weights saved models hold)."""
    from frontier_gym.training.extractor import MapEncoder

    torch.manual_seed(0)
    encoder = MapEncoder(5, crop, 32, scale=1.0 / 255.0)
    images = torch.randint(0, 256, (4, 5, crop, crop)).float()
    pooled = torch.matmul(encoder.pool.T, torch.matmul(images, encoder.pool))
    torch.testing.assert_close(encoder(images), encoder.net(pooled), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("algo", ["ppo", "maskable_ppo"])
def test_the_pooled_maps_buffer_gives_the_features_of_the_raw_maps(algo: str) -> None:
    """frontier-gym train's rollout buffer hands the updates 16 × 16 block means of the maps:
    the policy's features (and so its update) from them equal those from the raw observations
    the rollout stored, sample by sample."""
    from stable_baselines3 import PPO

    from frontier_gym.sb3.vec_env import ExploreVecEnv
    from frontier_gym.training.extractor import default_policy_kwargs
    from frontier_gym.training.train import pooled_maps_kwargs

    policy: object = "MultiInputPolicy"
    algo_class, kwargs = PPO, {"policy_kwargs": default_policy_kwargs()}
    overrides: dict = {"observation": {"crop_size": 48, "global_size": 40}}
    if algo == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        from frontier_gym.training.row_policy import FrontierRowPolicy

        policy, algo_class, kwargs = FrontierRowPolicy, MaskablePPO, {}
        overrides["action"] = {"mode": "frontier"}
    name = "FrontierRowPolicy" if algo == "maskable_ppo" else "MultiInputPolicy"
    buffer_class = pooled_maps_kwargs(algo, name, kwargs.get("policy_kwargs", {}))["rollout_buffer_class"]
    steps, worlds = 5, 2
    venv = ExploreVecEnv(worlds, "office", **overrides)
    model = algo_class(policy, venv, n_steps=steps, batch_size=steps * worlds, seed=0, device="cpu", **kwargs)
    buffer = buffer_class(steps, venv.observation_space, venv.action_space, device="cpu", n_envs=worlds)
    venv.seed(0)
    obs, raw = venv.reset(), []
    for _ in range(steps):
        actions = np.stack([venv.action_space.sample() for _ in range(worlds)])
        raw.append({k: v.copy() for k, v in obs.items()})
        buffer.add(obs, actions.reshape(worlds, -1), np.zeros(worlds), np.zeros(worlds), torch.zeros(worlds), torch.zeros(worlds))
        obs, *_ = venv.step(actions)
    samples = next(buffer.get(steps * worlds))
    assert samples.observations["map"].shape == (steps * worlds, 5, 16, 16)
    assert samples.observations["global_map"].shape == (steps * worlds, 5, 16, 16)
    # The flattened order: world-major (index world · steps + step).
    pooled = {k: torch.as_tensor(v) for k, v in buffer.observations.items()}
    with torch.no_grad():
        from_pooled = model.policy.extract_features(pooled)
        for t in range(steps):
            from_raw = model.policy.extract_features(model.policy.obs_to_tensor(raw[t])[0])
            for w in range(worlds):
                torch.testing.assert_close(from_pooled[w * steps + t], from_raw[w], rtol=1e-5, atol=1e-5)
    venv.close()


def test_one_thread_rollouts_restore_the_thread_count() -> None:
    from stable_baselines3 import PPO

    from frontier_gym.sb3.vec_env import ExploreVecEnv
    from frontier_gym.training.extractor import SingleThreadRollouts, default_policy_kwargs

    class Seen(SingleThreadRollouts):
        counts: list[int] = []

        def _on_step(self) -> bool:
            self.counts.append(torch.get_num_threads())
            return True

    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        venv = ExploreVecEnv(2, "office", observation={"crop_size": 16, "global_size": 16})
        model = PPO("MultiInputPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, device="cpu", policy_kwargs=default_policy_kwargs())
        callback = Seen()
        model.learn(total_timesteps=32, callback=callback)
        assert set(callback.counts) == {1}, "rollout steps run on one thread"
        assert torch.get_num_threads() == 2, "the updates and the caller get their threads back"
        venv.close()
    finally:
        torch.set_num_threads(threads)


def test_distribution_checks_are_off_while_training_and_restored_after() -> None:
    from stable_baselines3 import PPO

    from frontier_gym.sb3.vec_env import ExploreVecEnv
    from frontier_gym.training.extractor import WithoutDistributionChecks, default_policy_kwargs

    class Seen(WithoutDistributionChecks):
        during: list[bool] = []

        def _on_step(self) -> bool:
            self.during.append(torch.distributions.Distribution._validate_args)
            return True

    before = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(True)
    try:
        venv = ExploreVecEnv(2, "office", observation={"crop_size": 16, "global_size": 16})
        model = PPO("MultiInputPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, device="cpu", policy_kwargs=default_policy_kwargs())
        callback = Seen()
        model.learn(total_timesteps=16, callback=callback)
        assert callback.during and not any(callback.during), "no distribution checks while training"
        assert torch.distributions.Distribution._validate_args is True, "the setting is restored"
        venv.close()
    finally:
        torch.distributions.Distribution.set_default_validate_args(before)


def test_the_default_extractor_takes_the_state_as_it_is() -> None:
    """``state_features=0`` (frontier-gym train's default): no state layer, the state numbers
    go to the head; a negative count is an error naming the argument."""
    from frontier_gym.training.extractor import default_policy_kwargs

    env = frontier_gym.make("office")
    kwargs = default_policy_kwargs()["features_extractor_kwargs"]
    extractor = ExplorationExtractor(env.observation_space, **kwargs)
    assert isinstance(extractor.state, torch.nn.Identity)
    state_dim = env.observation_space["state"].shape[0]
    head_in = extractor.head[0].in_features
    assert head_in == 2 * kwargs["map_features"] + extractor.frontiers.out_dim + state_dim
    assert extractor(batch(env)).shape == (3, 256)
    with pytest.raises(ValueError, match="state_features"):
        ExplorationExtractor(env.observation_space, state_features=-1)
