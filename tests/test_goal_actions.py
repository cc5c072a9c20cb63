"""The goal-directed action modes: ``frontier`` (a row of the frontier table, with action masks)
and ``waypoint`` (a point in the robot's frame), executed by the built-in navigator."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import frontier_gym
from frontier_gym import ActionError
from frontier_gym.agents import FrontierTeam, NearestFrontier
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.envs.parallel import ExploreParallelEnv
from frontier_gym.envs.vector import ExploreVectorEnv

SMALL = {"world": {"width": 10.0, "height": 10.0}}


def _env(mode: str, **extra) -> ExploreEnv:
    return frontier_gym.make("office", action={"mode": mode}, **{**SMALL, **extra})


def test_frontier_space_and_masks_follow_the_frontier_table() -> None:
    env = _env("frontier", observation={"max_frontiers": 6})
    assert env.action_space.n == 6
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    seen_partial = False
    for t in range(80):
        mask = env.action_masks()
        assert mask.dtype == np.bool_ and mask.shape == (6,)
        np.testing.assert_array_equal(mask, obs["frontiers"][:, 0] > 0.5, err_msg=f"step {t}")
        assert mask.any(), f"a running episode has a frontier (step {t})"
        seen_partial |= not mask.all()
        obs, _, terminated, truncated, _ = env.step(int(rng.choice(np.flatnonzero(mask))))
        if terminated or truncated:
            break
    assert seen_partial, "the run should see fewer clusters than rows at some step"


def test_nearest_row_explores_faster_than_random_rows() -> None:
    def steps_to_finish(choose, seed: int) -> int:
        """Steps until the episode ends (800 when the budget runs out first)."""
        env = _env("frontier", episode={"max_steps": 800})
        env.reset(seed=seed)
        rng = np.random.default_rng(1)
        for t in range(1, 801):  # noqa: B007 - read after the loop
            _, _, terminated, truncated, info = env.step(choose(env.action_masks(), rng))
            if terminated or truncated:
                break
        assert not terminated or info["explored_fraction"] >= 0.95
        return t

    seeds = [0, 1, 2]
    nearest = [steps_to_finish(lambda mask, rng: 0, s) for s in seeds]
    random = [steps_to_finish(lambda mask, rng: int(rng.choice(np.flatnonzero(mask))), s) for s in seeds]
    assert max(nearest) < 800, f"always the nearest cluster did not finish every seed: {nearest}"
    assert sum(nearest) < sum(random), f"steps to finish: nearest {nearest} vs random rows {random}"


@pytest.mark.parametrize("mode", ["frontier", "waypoint"])
def test_same_seed_same_actions_same_episodes(mode: str) -> None:
    """Also across a reset: the navigator's planning grid follows each episode."""
    a, b = _env(mode, episode={"max_steps": 40}), _env(mode, episode={"max_steps": 40})
    rng = np.random.default_rng(2)
    for seed in (7, 8):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        for t in range(40):
            act = a.action_space.sample() if mode == "waypoint" else int(rng.integers(0, a.action_space.n))
            ra, rb = a.step(act), b.step(act)
            for k in ra[0]:
                np.testing.assert_array_equal(ra[0][k], rb[0][k], err_msg=f"{mode} seed {seed} obs[{k}] step {t}")
            assert ra[1:4] == rb[1:4], f"{mode} seed {seed} step {t}"
            if ra[2] or ra[3]:
                break


def test_waypoint_ahead_drives_forward_and_zero_stays() -> None:
    env = _env("waypoint")
    env.reset(seed=4)
    start = env.robot_pose().copy()
    for _ in range(5):
        env.step(np.zeros(2))
    assert np.hypot(*(env.robot_pose()[:2] - start[:2])) < 0.02, "a waypoint at the robot keeps it in place"
    far = 0.0
    for _ in range(30):
        env.step(np.array([0.3, 0.0]))
        far = max(far, float(np.hypot(*(env.robot_pose()[:2] - start[:2]))))
    assert far > 0.5, f"a waypoint 2.4 m ahead moved the robot only {far:.2f} m"


@pytest.mark.parametrize(
    ("mode", "action", "words"),
    [
        ("frontier", 16, r"out of range.*\[0, 16\)"),
        ("frontier", -1, "out of range"),
        ("frontier", 1.5, "integer"),
        ("frontier", np.array([1]), "integer"),
        ("waypoint", [np.nan, 0.0], "finite"),
        ("waypoint", [1.0], "shape"),
        ("waypoint", "ahead", "two numbers"),
    ],
)
def test_bad_goal_actions(mode: str, action, words: str) -> None:
    env = _env(mode)
    env.reset(seed=0)
    with pytest.raises(ActionError, match=words):
        env.step(action)
    env.step(env.action_space.sample())  # still usable


@pytest.mark.parametrize("mode", ["frontier", "waypoint"])
def test_vector_env_matches_single_envs(mode: str) -> None:
    n = 2
    kw = {"action": {"mode": mode}, **SMALL, "episode": {"max_steps": 15}}
    ref = SyncVectorEnv([lambda: ExploreEnv("office", **kw) for _ in range(n)], autoreset_mode=AutoresetMode.NEXT_STEP)
    vec = ExploreVectorEnv(n, "office", threads=2, **kw)
    ref.reset(seed=21)
    vec.reset(seed=21)
    rng = np.random.default_rng(3)
    for t in range(35):
        masks = vec.action_masks()
        ref_masks = np.stack([e.action_masks() for e in ref.envs])
        if t == 0 or not vec._needs_reset.any():
            np.testing.assert_array_equal(masks, ref_masks, err_msg=f"masks at step {t}")
        if mode == "frontier":
            actions = rng.integers(0, 4, size=n)
        else:
            actions = rng.uniform(-1, 1, size=(n, 2))
        ro, rr, rte, rtr, _ = ref.step(actions)
        o, r, te, tr, _ = vec.step(actions)
        for k in ro:
            np.testing.assert_array_equal(o[k], ro[k], err_msg=f"{mode} obs[{k}] step {t}")
        np.testing.assert_array_equal(r, rr, err_msg=f"{mode} reward step {t}")
        np.testing.assert_array_equal(te | tr, rte | rtr, err_msg=f"{mode} ends step {t}")


def test_maskable_ppo_trains_on_the_native_vector_env() -> None:
    contrib = pytest.importorskip("sb3_contrib")
    from frontier_gym.sb3.vec_env import ExploreVecEnv

    venv = ExploreVecEnv(2, "office", **SMALL, action={"mode": "frontier"}, observation={"crop_size": 36, "global_size": 36, "max_frontiers": 8})
    assert venv.has_attr("action_masks")
    model = contrib.MaskablePPO("MultiInputPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    obs = venv.reset()
    for _ in range(20):
        masks = np.stack(venv.env_method("action_masks"))
        actions, _ = model.predict(obs, action_masks=masks, deterministic=False)
        assert all(masks[i, a] for i, a in enumerate(actions)), f"masked action chosen: {actions} {masks}"
        obs, _, _, _ = venv.step(actions)


def test_parallel_env_in_frontier_mode() -> None:
    from pettingzoo.test import parallel_api_test

    env = ExploreParallelEnv("office", robots=2, action={"mode": "frontier"}, **SMALL, episode={"max_steps": 40})
    parallel_api_test(env, num_cycles=40)
    env.reset(seed=1)
    for a in env.agents:
        mask = env.action_mask(a)
        assert mask.shape == (env.action_space(a).n,) and mask.any()


@pytest.mark.parametrize("mode", ["frontier", "waypoint"])
def test_baselines_act_through_goal_actions(mode: str) -> None:
    env = _env(mode, episode={"max_steps": 300})
    env.reset(seed=2)
    agent = NearestFrontier(env)
    info = {}
    for _ in range(300):
        a = agent.act()
        assert env.action_space.contains(np.asarray(a, dtype=np.float32) if mode == "waypoint" else int(a))
        if mode == "frontier":
            assert env.action_masks()[int(a)], "the baseline chose an empty row"
        _, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            break
    assert info["explored_fraction"] > 0.6, f"{mode}: {info['explored_fraction']:.3f}"

    team_env = ExploreParallelEnv("office", robots=2, action={"mode": mode}, **SMALL, episode={"max_steps": 200})
    team_env.reset(seed=3)
    team = FrontierTeam(team_env, choice="utility")
    for _ in range(200):
        _, _, term, trunc, infos = team_env.step(team.act())
        if any(term.values()) or any(trunc.values()):
            break
    assert next(iter(infos.values()))["explored_fraction"] > 0.5
