"""Several robots: PettingZoo's API, seed, max-cycles and render tests, and the reward split."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest
from pettingzoo.test import max_cycles_test, parallel_api_test, parallel_seed_test, render_test

import frontier_gym
from conftest import MULTI_SCENARIOS
from frontier_gym import ActionError, ConfigError
from frontier_gym.envs.parallel import ExploreParallelEnv

SMALL = {"world": {"width": 10.0, "height": 10.0}, "episode": {"max_steps": 60}}


def _make(**kw):
    return ExploreParallelEnv("office", robots=2, **{**SMALL, **kw})


def test_parallel_api() -> None:
    parallel_api_test(_make(), num_cycles=60)


@pytest.mark.parametrize("name", MULTI_SCENARIOS)
def test_parallel_api_on_shipped_multi_robot_scenarios(name: str) -> None:
    # Full-size worlds at their own robot count; few cycles, as every check resets the world.
    assert name not in frontier_gym.SCENARIO_IDS
    parallel_api_test(frontier_gym.parallel_env(name, episode={"max_steps": 30}), num_cycles=15)


@pytest.mark.parametrize("name", MULTI_SCENARIOS)
def test_parallel_seed_on_shipped_multi_robot_scenarios(name: str) -> None:
    parallel_seed_test(lambda: frontier_gym.parallel_env(name, episode={"max_steps": 30}), num_cycles=10)


def test_parallel_seed() -> None:
    parallel_seed_test(lambda: _make(), num_cycles=40)


def test_max_cycles() -> None:
    mod = types.ModuleType("frontier_gym_multi_for_test")
    mod.parallel_env = lambda max_cycles: ExploreParallelEnv("office", robots=2, max_cycles=max_cycles, world=SMALL["world"])
    mod.env = lambda max_cycles: frontier_gym.envs.parallel.env(config="office", robots=2, max_cycles=max_cycles, world=SMALL["world"])
    sys.modules[mod.__name__] = mod
    max_cycles_test(mod)


def test_render() -> None:
    # render_test builds a "human" env first only to read the metadata; ours renders rgb_array.
    render_test(
        lambda render_mode=None: frontier_gym.envs.parallel.env(
            config="office", robots=2, render_mode=None if render_mode == "human" else render_mode, **SMALL
        )
    )


def test_agents_and_cached_spaces() -> None:
    env = frontier_gym.parallel_env("office", robots=3, **SMALL)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2"]
    assert env.observation_space("robot_1") is env.observation_space("robot_1")
    obs, infos = env.reset(seed=2)
    poses = env.sim.poses()
    assert len({tuple(np.round(p[:2], 3)) for p in poses}) == 3, "robots spawn apart"
    # Each observation is ego-centric: the crop's robots channel is set at its own centre.
    s = obs["robot_0"]["map"].shape[1]
    for a in env.agents:
        assert obs[a]["map"][4, s // 2, s // 2] == 255


def test_team_and_individual_rewards() -> None:
    team = _make(reward="team")
    ind = _make(reward="individual")
    team.reset(seed=5)
    ind.reset(seed=5)
    rng = np.random.default_rng(0)
    for t in range(20):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in team.agents}
        _, r_team, _, _, infos = team.step(actions)
        _, r_ind, _, _, _ = ind.step(actions)
        info = infos["robot_0"]
        gains = info["robot_gains"]
        assert sum(gains) == pytest.approx(info["information_gain"], rel=1e-9, abs=1e-9), f"step {t}"
        assert len(set(r_team.values())) == 1 and r_team["robot_0"] == pytest.approx(info["information_gain"])
        assert [r_ind[a] for a in ind.agents] == pytest.approx(gains), f"individual rewards at step {t}"


def test_bad_actions_and_reward_mode() -> None:
    env = _make()
    env.reset(seed=0)
    with pytest.raises(ActionError, match="robot_1"):
        env.step({"robot_0": np.zeros(2)})
    with pytest.raises(ActionError, match="shape"):
        env.step({"robot_0": np.zeros(3), "robot_1": np.zeros(2)})
    with pytest.raises(ActionError, match="robot 1: velocity action .* non-finite"):
        env.step({"robot_0": np.zeros(2), "robot_1": np.array([np.nan, 0.0])})
    with pytest.raises(ActionError, match="2 robots"):
        env.sim.step(np.zeros(2), one_robot=True)
    assert env.sim.info()["step"] == 0, "rejected actions move no robot"
    with pytest.raises(ConfigError, match="team"):
        ExploreParallelEnv("office", reward="selfish")


@pytest.mark.parametrize(
    ("choice", "sharing", "n"),
    [("utility", "team", 2.0), ("exponential", "team", 2.0), ("nearest", "team", 2.0), ("random", "team", 2.0),
     ("utility", "individual", 1.0), ("utility", "comm_range", 1.0)],
)
def test_team_baselines_explore(choice: str, sharing: str, n: float) -> None:
    """Also with a map per robot: each robot runs Algorithm 1 on its own map."""
    from frontier_gym.agents import FrontierTeam

    env = _make(episode={"max_steps": 150}, map={"sharing": sharing})
    policy = FrontierTeam(env, choice=choice, n=n)
    env.reset(seed=3)
    start = env.sim.info()["explored_fraction"]
    done = False
    while not done:
        _, _, terms, truncs, infos = env.step(policy.act())
        done = any(terms.values()) or any(truncs.values())
    explored = infos["robot_0"]["explored_fraction"]
    assert explored > start + 0.1, f"{choice}, {sharing}: explored {start:.2f} → {explored:.2f}"
    assignment = policy.last_assignment()
    assert len(assignment) == 2


def test_utility_assigns_different_frontiers() -> None:
    from frontier_gym.agents import FrontierTeam

    env = _make()
    policy = FrontierTeam(env, choice="utility", n=1.0)
    env.reset(seed=1)
    env.step(policy.act())
    a = [x for x in policy.last_assignment() if x is not None]
    assert len(a) == len(set(a)), "Algorithm 1 prunes the column of an assigned frontier"
    with pytest.raises(ValueError, match="choice"):
        FrontierTeam(env, choice="greedy")


def test_hotel_starts_in_the_lobby_and_labels_regions() -> None:
    env = frontier_gym.parallel_env("hotel")
    env.reset(seed=0)
    assert env.possible_agents == ["robot_0", "robot_1"]
    np.testing.assert_allclose(env.sim.poses()[:, :2], [[1.5, 2.0], [2.5, 2.0]], atol=1e-3)
    labels = env.sim.region_labels()
    truth = env.sim.ground_truth()
    assert labels.shape == truth.shape
    assert set(np.unique(labels[~truth])) == {1, 2, 3}, "free cells are lobby, corridor or room"
    assert (labels[truth] == 0).all()
    row, col = env.sim.poses()[0, 1] / env.sim.resolution, env.sim.poses()[0, 0] / env.sim.resolution
    assert labels[int(row), int(col)] == 1, "the robots start in the lobby"
    assert frontier_gym.Simulator("office").region_labels() is None
    three = frontier_gym.parallel_env("hotel", robots=3)
    three.reset(seed=0)
    assert len(three.agents) == 3


def test_warehouse_starts_four_robots_on_the_dock_among_racks() -> None:
    env = frontier_gym.parallel_env("warehouse")
    env.reset(seed=0)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    poses = env.sim.poses()
    np.testing.assert_allclose(poses[:, :2], [[27.0, 3.0], [29.0, 3.0], [31.0, 3.0], [33.0, 3.0]], atol=1e-3)
    labels, truth, res = env.sim.region_labels(), env.sim.ground_truth(), env.sim.resolution
    assert truth.shape == (400, 600) and res == pytest.approx(0.1)
    assert set(np.unique(labels[~truth])) == {1, 2, 3}, "free cells are dock, aisles or office rooms"
    assert (labels[truth] == 0).all()
    for x, y, _ in poses:
        assert labels[int(y / res), int(x / res)] == 1, "the robots start on the dock (lobby)"
    assert (env.sim.explorable() == ~truth).all(), "all free space is reachable from the dock"
    # 2 m north of the dock every rack row stands: runs of wall between the two outer walls.
    row = truth[int(7.5 / res)].astype(np.int8)
    rows_of_racks = np.count_nonzero(np.diff(row) == 1) - 1
    assert 10 <= rows_of_racks <= 13, rows_of_racks


def test_team_baseline_and_eval_run_on_the_warehouse() -> None:
    from frontier_gym.agents import FrontierTeam
    from frontier_gym.evaluation.evaluate import run_episode

    env = frontier_gym.parallel_env("warehouse", episode={"max_steps": 40})
    policy = FrontierTeam(env, choice="utility", n=1.0)
    env.reset(seed=1)
    start, spawn = env.sim.info()["explored_fraction"], env.sim.poses().copy()
    for _ in range(25):
        _, _, _, _, infos = env.step(policy.act())
    assigned = [a for a in policy.last_assignment() if a is not None]
    assert len(policy.last_assignment()) == 4 and len(assigned) == len(set(assigned)) > 0
    assert infos["robot_0"]["explored_fraction"] > start
    moved = np.hypot(*(env.sim.poses()[:, :2] - spawn[:, :2]).T)
    assert (moved > 0.5).all(), moved
    run = run_episode("warehouse", 4, "utility:n=1", seed=0, steps=5)
    assert len(run["coverage"]) == 6
    assert run["room_share"] == 0.0, "the office rooms are beyond the lidar from the dock"


def test_on_arrival_keeps_targets_between_steps() -> None:
    from frontier_gym.agents import FrontierTeam

    def stability(reassign: str, hysteresis: float = 0.0) -> float:
        env = _make()
        policy = FrontierTeam(env, choice="utility", n=1.0, reassign=reassign, hysteresis=hysteresis)
        env.reset(seed=4)
        goals = []
        for _ in range(30):
            actions = policy.act()  # decided on the clusters of this moment
            clusters = env.sim.frontier_clusters()
            goals.append([None if j is None else clusters[j]["goal"] for j in policy.last_assignment()])
            env.step(actions)
        # Steps at which a robot heads for (within a metre) the goal it headed for the step before.
        kept = [
            np.hypot(a[0] - b[0], a[1] - b[1]) < 1.0
            for prev, cur in zip(goals, goals[1:])
            for a, b in zip(prev, cur)
            if a is not None and b is not None
        ]
        assert kept, reassign
        return sum(kept) / len(kept)

    on_arrival, every_step = stability("on_arrival"), stability("every_step")
    assert on_arrival >= every_step, f"on_arrival {on_arrival:.2f} vs every_step {every_step:.2f}"
    assert on_arrival > 0.6
    # Hysteresis: re-assigned every step, but kept unless another frontier is much better.
    sticky = stability("every_step", hysteresis=1.0)
    assert sticky >= every_step, f"hysteresis 1.0 kept {sticky:.2f} vs {every_step:.2f} without"
    with pytest.raises(ValueError, match="reassign"):
        FrontierTeam(_make(), reassign="sometimes")
    with pytest.raises(ValueError, match="hysteresis"):
        FrontierTeam(_make(), hysteresis=-0.5)


def test_infos_report_the_overlap_between_robots() -> None:
    env = frontier_gym.parallel_env("hotel")
    _, infos = env.reset(seed=0)
    known = np.count_nonzero(env.sim.cell_states() != 0) * env.sim.resolution**2
    first = infos["robot_0"]
    # Both robots start a metre apart in the lobby: much of what they see, both see.
    assert 0.0 < first["overlap_area"] < known
    assert first["overlap_fraction"] == pytest.approx(first["overlap_area"] / known, rel=1e-9)
    assert infos["robot_1"]["overlap_area"] == first["overlap_area"]
    overlap = first["overlap_area"]
    for _ in range(10):
        _, _, _, _, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        assert infos["robot_0"]["overlap_area"] >= overlap, "observed twice stays observed twice"
        overlap = infos["robot_0"]["overlap_area"]
    single = frontier_gym.make("office")
    _, info = single.reset(seed=0)
    _, _, _, _, info = single.step(single.action_space.sample())
    assert info["overlap_area"] == 0.0 and info["overlap_fraction"] == 0.0
