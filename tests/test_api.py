"""Gymnasium / SB3 API conformance, registration, spaces, pickling and rendering (the SB3 tests
skip without stable-baselines3, which needs torch; the rest does not)."""

from __future__ import annotations

import dataclasses
import pickle
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import frontier_gym
from conftest import ACTION_MODES, SCENARIOS, mode_overrides, small_env
from frontier_gym.envs.explore import ExploreEnv

ALL_IDS = [*frontier_gym.SCENARIO_IDS.values(), "frontier_gym/Explore-v0"]

# SB3's checker recommends flattening any observation that is neither an image nor a vector;
# the (K, F) frontier table is such a deliberate design choice (MultiInputPolicy flattens it).
SB3_ALLOWED = ("Your observation frontiers has an unconventional shape",)


def _spec_for(name: str, mode: str) -> gymnasium.envs.registration.EnvSpec:
    spec = gymnasium.spec(frontier_gym.SCENARIO_IDS[name])
    return dataclasses.replace(spec, kwargs={**spec.kwargs, **mode_overrides(mode)})


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("name", SCENARIOS)
def test_gymnasium_check_env(name: str, mode: str) -> None:
    """Everything gymnasium's checker tests, with a spec (so render modes are checked too), and
    no warning at all."""
    env = ExploreEnv(name, **mode_overrides(mode))
    env.spec = _spec_for(name, mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env)
    # The checker renders the human mode too: on a machine without a display that frame is not
    # shown, and the window says so once (test_render.py); any other warning is a failure.
    messages = [str(w.message) for w in caught]
    assert [m for m in messages if not m.endswith("frames are not shown")] == []


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("name", SCENARIOS)
def test_gymnasium_check_env_unwrapped(name: str, mode: str) -> None:
    env = gymnasium.make(frontier_gym.SCENARIO_IDS[name], **mode_overrides(mode)).unwrapped
    gym_check_env(env)


def test_info_timings_are_opt_in() -> None:
    """Wall-clock stage times only when asked for: the rest of info replays bit for bit."""
    env = frontier_gym.make("office")
    _, info = env.reset(seed=0)
    assert "timings" not in info
    _, _, _, _, info = env.step(env.action_space.sample())
    assert "timings" not in info
    env = frontier_gym.make("office", info_timings=True)
    _, info = env.reset(seed=0)
    assert set(info["timings"]) == {"navigation", "physics", "lidar", "coverage", "frontier", "clusters", "total"}
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    t = info["timings"]
    assert t["total"] > 0.0
    parts = sum(t[k] for k in ("navigation", "physics", "lidar", "coverage", "frontier", "clusters"))
    assert parts <= t["total"] * 1.0001, f"stages {parts} exceed the step {t['total']}"
    clone = pickle.loads(pickle.dumps(env))
    assert clone.info_timings


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("name", SCENARIOS)
def test_sb3_check_env(name: str, mode: str) -> None:
    sb3_check_env = pytest.importorskip("stable_baselines3.common.env_checker").check_env
    env = frontier_gym.make(name, **mode_overrides(mode))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env, warn=True)
    unexpected = [str(w.message) for w in caught if not str(w.message).startswith(SB3_ALLOWED)]
    assert unexpected == []


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_registered_ids_make(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the passive env checker must not complain
        env = gymnasium.make(env_id)
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert isinstance(env.unwrapped, ExploreEnv)
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert info["step"] == 1
    env.close()


def test_scenario_ids_cover_every_builtin_scenario() -> None:
    assert set(frontier_gym.SCENARIO_IDS) == set(SCENARIOS)
    assert SCENARIOS[0] == "office"  # the default first
    for name, env_id in frontier_gym.SCENARIO_IDS.items():
        assert gymnasium.make(env_id).unwrapped.sim.name == name


def test_explore_id_takes_config_and_overrides() -> None:
    env = gymnasium.make("frontier_gym/Explore-v0", config="cave", lidar={"beams": 90})
    assert env.unwrapped.sim.name == "cave"
    env.reset(seed=1)
    ranges, angles, _ = env.unwrapped.sim.scan()
    assert ranges.shape == angles.shape == (90,)


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("name", SCENARIOS)
def test_spaces_contain_observations(name: str, mode: str) -> None:
    env = small_env(name, mode)
    env.action_space.seed(3)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs), {k: (v.dtype, v.shape) for k, v in obs.items()}
    for _ in range(50):
        action = env.action_space.sample()
        assert env.action_space.contains(action)
        obs, reward, terminated, truncated, info = env.step(action)
        bad = {k: (float(v.min()), float(v.max())) for k, v in obs.items() if not env.observation_space[k].contains(v)}
        assert not bad, bad
        assert np.isfinite(reward)
        if terminated or truncated:
            obs, info = env.reset()
            assert env.observation_space.contains(obs)


@pytest.mark.parametrize("name", SCENARIOS)
def test_pickle_round_trip(name: str) -> None:
    env = frontier_gym.make(name, render_mode="rgb_array", lidar={"beams": 90})
    env.reset(seed=0)
    env.step(env.action_space.sample())  # state differs from a fresh env; the copy is rebuilt
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, ExploreEnv)
    assert clone.render_mode == "rgb_array"
    assert clone.sim.config_toml == env.sim.config_toml
    a, info_a = env.reset(seed=42)
    b, info_b = clone.reset(seed=42)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    np.testing.assert_array_equal(env.sim.ground_truth(), clone.sim.ground_truth())
    for _ in range(5):
        act = env.action_space.sample()
        ra = env.step(act)
        rb = clone.step(act)
        assert ra[1:4] == rb[1:4]
        np.testing.assert_array_equal(ra[0]["map"], rb[0]["map"])


def test_pickle_wrapped_env_from_gymnasium_make() -> None:
    env = gymnasium.make("frontier_gym/Office-v0", lidar={"beams": 60})
    clone = pickle.loads(pickle.dumps(env))
    a, _ = env.reset(seed=7)
    b, _ = clone.reset(seed=7)
    np.testing.assert_array_equal(a["global_map"], b["global_map"])
    assert clone.unwrapped.sim.config_toml == env.unwrapped.sim.config_toml


@pytest.mark.parametrize("name", SCENARIOS)
def test_render_rgb_array(name: str) -> None:
    env = frontier_gym.make(name, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    img = env.render()
    assert isinstance(img, np.ndarray)
    assert img.dtype == np.uint8
    assert img.ndim == 3 and img.shape[2] == 3 and img.shape[0] > 0 and img.shape[1] > 0
    # The map fits 800 pixels; the title bar and legend add rows, not columns.
    assert max(env.unwrapped.sim.render().shape[:2]) <= 800 and img.shape[1] <= 800
    assert img.std() > 0  # not a blank image
    # a fresh array each call, not a view of internal state
    img2 = env.render()
    assert not np.shares_memory(img, img2)
    np.testing.assert_array_equal(img, img2)


def test_render_through_gymnasium_make_and_none_mode() -> None:
    env = gymnasium.make("frontier_gym/Cave-v0", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    plain = frontier_gym.make("cave")
    plain.reset(seed=0)
    assert plain.render_mode is None
    assert plain.render() is None


def test_render_show_truth_draws_unseen_walls() -> None:
    seen = frontier_gym.make("office", render_mode="rgb_array", world={"seed": 1})
    truth = frontier_gym.make("office", render_mode="rgb_array", show_truth=True, world={"seed": 1})
    seen.reset(seed=0)
    truth.reset(seed=0)
    a, b = seen.render(), truth.render()
    assert a.shape == b.shape
    assert (a != b).any()


def test_render_max_side_and_orientation() -> None:
    env = frontier_gym.make("office", world={"width": 20.0, "height": 10.0})
    env.reset(seed=0)
    img = env.sim.render(max_side=100)
    assert img.shape[1] <= 100 and img.shape[0] <= 100
    assert img.shape[1] > img.shape[0]  # wider than tall, like the world
    with pytest.raises(ValueError, match="max_side"):
        env.sim.render(max_side=4)


def test_observations_are_fresh_arrays() -> None:
    env = frontier_gym.make("office")
    o1, _ = env.reset(seed=0)
    o2, *_ = env.step(np.zeros(2, np.float32))
    for k in o1:
        assert not np.shares_memory(o1[k], o2[k]), k
        assert o1[k].flags.writeable


def test_action_spaces_per_mode() -> None:
    v = frontier_gym.make("office")
    assert v.action_space == gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    d = frontier_gym.make("office", action={"mode": "discrete"})
    assert isinstance(d.action_space, gymnasium.spaces.Discrete)
    assert d.action_space.n == len(d.sim.discrete_actions) == 5
    assert d.sim.action_mode == "discrete" and v.sim.action_mode == "velocity"


def test_make_and_env_constructor_agree() -> None:
    a = frontier_gym.make("cave", lidar={"beams": 45})
    b = ExploreEnv("cave", lidar={"beams": 45})
    assert a.sim.config_toml == b.sim.config_toml
    assert frontier_gym.validate_config("cave", {"lidar": {"beams": 45}}) == a.sim.config_toml


def test_builtin_scenario_texts_load() -> None:
    for name in SCENARIOS:
        text = frontier_gym.scenario_text(name)
        assert "[world]" in text
        assert frontier_gym.make(name).sim.name == name


@pytest.mark.parametrize("mode", ACTION_MODES)
def test_sb3_multi_input_policy_trains(mode: str) -> None:
    """DESIGN §7: the observation Dict is accepted by SB3's MultiInputPolicy."""
    ppo = pytest.importorskip("stable_baselines3").PPO
    env = small_env("office", mode, lidar={"beams": 60})
    model = ppo("MultiInputPolicy", env, n_steps=32, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action) if mode in ("discrete", "frontier") else action)


def test_the_detector_list_matches_what_configs_accept() -> None:
    import re

    try:
        frontier_gym.validate_config("office", {"frontier": {"detector": "no-such-detector"}})
    except frontier_gym.ConfigError as e:
        names = re.findall(r"`([a-z_]+)`", str(e).split("expected", 1)[-1])
        assert sorted(names) == sorted(frontier_gym.frontier_detectors())
    else:
        raise AssertionError("an unknown detector name was accepted")
    exact = frontier_gym.frontier_detectors(exact_only=True)
    assert "naive" in exact and set(exact) < set(frontier_gym.frontier_detectors())
