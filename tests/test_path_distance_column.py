"""The planned path distance as a frontier-table column: the route the utility baselines rank
by, so a policy reading the table can take the choice they take."""

from __future__ import annotations

import numpy as np
import pytest

import frontier_gym
from frontier_gym._core import TeamPolicy
from frontier_gym.evaluation.evaluate import baseline_agent
from frontier_gym.training.columns import UNREACHABLE, PathDistanceObservation

FRONTIER = {"action": {"mode": "frontier"}, "lidar": {"beams": 90}}


def test_recording_the_route_costs_changes_no_decision() -> None:
    runs = []
    for record in (False, True):
        env = frontier_gym.make("office", episode={"max_steps": 150}, **FRONTIER)
        env.reset(seed=11)
        policy = TeamPolicy("utility", 2.0, record_costs=record)
        actions, explored, clusters = [], 0.0, []
        for _ in range(150):
            clusters = env.unwrapped.sim.frontier_clusters()  # what the decision sees
            a = int(policy.act(env.unwrapped.sim)[0])
            actions.append(a)
            explored = env.step(a)[4]["explored_fraction"]
        runs.append((actions, explored))
        costs = policy.path_costs(0)
        if record:
            assert len(costs) == len(clusters) > 0, "one cost per cluster of the last decision"
        else:
            assert costs == [], "nothing recorded unless asked"
    assert runs[0] == runs[1]


def test_the_column_is_the_route_the_utility_ranks_by() -> None:
    env = PathDistanceObservation(frontier_gym.make("office", episode={"max_steps": 400}, **FRONTIER))
    obs, _ = env.reset(seed=4)
    assert env.observation_space["frontiers"].shape == (16, 9)
    agent = baseline_agent(env.unwrapped, "utility", {"n": 1.0}, 4)
    agree = decisions = 0
    longer = []
    for step in range(400):
        action = int(agent.act())
        table = obs["frontiers"]
        valid = table[:, 0] > 0
        assert env.observation_space.contains(obs), f"step {step}"
        assert (table[~valid, 8] == 0).all(), f"empty rows stay 0 (step {step})"
        if valid.sum() > 1:
            # Utility n = 1 takes the row of largest A(f) / route: that is the table's own gain over the column.
            score = np.where(valid, table[:, 5] / np.maximum(table[:, 8], 1e-6), -np.inf)
            decisions += 1
            agree += int(np.argmax(score) == action)
            reachable = valid & (table[:, 8] < UNREACHABLE)
            longer.extend(table[reachable, 8] - table[reachable, 3])
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert decisions > 100
    assert agree / decisions > 0.95, f"the utility's choice is the table's argmax in {agree}/{decisions} decisions"
    # A route around walls is never much shorter than the straight line (the planner's blocks
    # round it by a block or so), and often longer.
    assert min(longer) > -0.1 and np.mean(np.array(longer) > 0.05) > 0.3


def test_the_column_refuses_what_it_cannot_plan_for() -> None:
    with pytest.raises(ValueError, match="observation Dict with 'frontiers'"):
        PathDistanceObservation(frontier_gym.make("office", observation_format="flat"))
    with pytest.raises(ValueError, match="observation Dict with 'frontiers'"):
        PathDistanceObservation(frontier_gym.make("office", observation_format="image"))
