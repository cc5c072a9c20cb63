"""Teams where robots outnumber frontiers: with ``share_frontiers`` (the default) the utility
baselines assign the robots left over again among all frontiers, so none stands idle while work
is left; ``share_frontiers=False`` keeps Algorithm 1 as published, where they get no frontier."""

from __future__ import annotations

import frontier_gym
from frontier_gym._core import TeamPolicy


def test_robots_beyond_the_frontiers_share_them_unless_told_not_to() -> None:
    env = frontier_gym.parallel_env("office", robot={"count": 4}, episode={"max_steps": 600, "explored_threshold": 0.0})
    env.reset(seed=3)
    sim = env.sim
    sharing = TeamPolicy("utility", 1.0)
    published = TeamPolicy("utility", 1.0, share_frontiers=False)
    checked = 0
    for _ in range(600):
        actions = sharing.act(sim)
        clusters = len(sim.frontier_clusters())
        if 0 < clusters < 4:
            published.act(sim)
            shared, alone = sharing.last_assignment(), published.last_assignment()
            # Where each cluster went to a robot (all reachable), the others are left out as
            # published, and given one when sharing.
            if sum(a is not None for a in alone) == clusters:
                assert all(a is not None for a in shared), f"{shared} with {clusters} clusters"
                assert sorted(a for a in alone if a is not None) == list(range(clusters)), alone
                checked += 1
        env.step({agent: actions[i] for i, agent in enumerate(env.possible_agents) if agent in env.agents})
        if not env.agents:
            break
    assert checked > 0, "no step had fewer clusters than robots"
