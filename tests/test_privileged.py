"""The privileged gain: the area a visit would truly reveal (``Simulator.revealed_area``), and
the teacher that uses it (``TeamPolicy(gain="revealed")``, the ``oracle`` agent), with gains
given to the utility from outside (``TeamPolicy.act(sim, gains)``)."""

from __future__ import annotations

import numpy as np
import pytest

import frontier_gym
from frontier_gym import ConfigError
from frontier_gym._core import TeamPolicy
from frontier_gym.agents import FrontierTeam
from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent


def _env(**overrides: object) -> frontier_gym.ExploreEnv:
    env = frontier_gym.make("office", lidar={"noise_std": 0.0}, **overrides)
    env.reset(seed=5)
    return env


def test_where_the_robot_stands_little_is_left_to_reveal_and_far_away_much() -> None:
    env = _env()
    sim = env.unwrapped.sim
    x, y = sim.poses()[0][:2]
    here = sim.revealed_area([(x, y)])[0]
    states, truth = sim.cell_states(), sim.ground_truth()
    # The free cell farthest from the robot: unknown after the first scan, with free space around.
    iy, ix = np.nonzero(~truth & (states == 0))
    far = np.argmax((ix - x / sim.resolution) ** 2 + (iy - y / sim.resolution) ** 2)
    there = sim.revealed_area([((ix[far] + 0.5) * sim.resolution, (iy[far] + 0.5) * sim.resolution)])[0]
    # (Not 0: the turn's beams are not the scan's, and graze other cells at long range.)
    assert here < 0.25 * there, f"at the robot {here} m², far away {there} m²"
    assert there > 1.0


def test_the_revealed_area_is_unknown_area_within_the_lidar_range() -> None:
    env = _env()
    sim = env.unwrapped.sim
    goals = [c["goal"] for c in sim.frontier_clusters()]
    assert goals, "a fresh office episode has frontiers"
    revealed = sim.revealed_area(goals)
    unknown = sim.cell_states() == 0
    res, reach = sim.resolution, 8.0 + 2 * sim.resolution  # office: an 8 m lidar
    h, w = unknown.shape
    cy, cx = (np.mgrid[0:h, 0:w] + 0.5) * res
    for g, area in zip(goals, revealed):
        disc = (cx - g[0]) ** 2 + (cy - g[1]) ** 2 <= reach**2
        assert 0.0 < area <= np.count_nonzero(unknown & disc) * res**2 + 1e-9, (g, area)
    np.testing.assert_array_equal(revealed, sim.revealed_area(np.asarray(goals)))


def test_walls_the_outside_and_bad_points() -> None:
    env = _env()
    sim = env.unwrapped.sim
    iy, ix = np.argwhere(sim.ground_truth())[0]
    wall = ((ix + 0.5) * sim.resolution, (iy + 0.5) * sim.resolution)
    assert list(sim.revealed_area([wall, (-100.0, -100.0)])) == [0.0, 0.0]
    assert sim.revealed_area([]).shape == (0,)
    with pytest.raises(ConfigError, match="points"):
        sim.revealed_area([(float("nan"), 1.0)])


def test_gains_from_outside_decide_the_assignment() -> None:
    env = _env()
    sim = env.unwrapped.sim
    clusters = sim.frontier_clusters()
    assert len(clusters) >= 2
    for chosen in (0, len(clusters) - 1):
        policy = TeamPolicy("utility", n=1.0)
        gains = [1e-3] * len(clusters)
        gains[chosen] = 1e6
        policy.act(sim, gains)
        assert policy.last_assignment() == [chosen]
    with pytest.raises(ValueError, match="one value per frontier cluster"):
        TeamPolicy().act(sim, [1.0])
    with pytest.raises(ValueError, match="finite areas"):
        TeamPolicy().act(sim, [float("nan")] * len(clusters))


def test_the_oracle_agent_is_utility_with_the_revealed_gain_and_replays() -> None:
    assert parse_agent("oracle:n=2") == ("oracle", {"n": 2.0})

    def run() -> list[float]:
        env = frontier_gym.make("office", episode={"max_steps": 150})
        env.reset(seed=2)
        agent = baseline_agent(env, "oracle", {"n": 2.0})
        out = []
        for _ in range(150):
            _, _, terminated, truncated, info = env.step(agent.act())
            out.append(info["explored_fraction"])
            if terminated or truncated:
                break
        return out

    first = run()
    assert first == run() and first[-1] > first[0]
    with pytest.raises(ValueError, match="gain must be"):
        TeamPolicy(gain="truth")
    team = frontier_gym.parallel_env("hotel", map={"sharing": "individual"}, lidar={"beams": 30})
    team.reset(seed=0)
    with pytest.raises(ValueError, match="one team map"):
        FrontierTeam(team, gain="revealed").act()
