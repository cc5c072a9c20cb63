"""Baseline exploration policies, acting through the same actions an RL policy uses."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from frontier_gym._core import NearestFrontierPolicy, TeamPolicy
from frontier_gym.envs.explore import ExploreEnv

__all__ = ["FrontierTeam", "NearestFrontier"]


class NearestFrontier:
    """Yamauchi's nearest-frontier exploration for one robot, re-planned every step.

    The same decision as ``FrontierTeam(env, choice="nearest")`` (the ``nearest`` agent of
    ``frontier-gym eval`` and ``benchmark``): the frontier cluster nearest by path over the
    planning grid of robot-sized blocks of the belief map, driven to along the fine planning
    grid (pure pursuit), facing the frontier at its goal, goals without progress given up.
    Works in every action mode: the decision becomes a velocity command, its nearest motion
    primitive, the frontier table row of the chosen cluster, or a waypoint on the path.
    """

    def __init__(self, env: gym.Env) -> None:
        base = env.unwrapped
        if not isinstance(base, ExploreEnv):
            raise TypeError(f"NearestFrontier needs a frontier_gym ExploreEnv, got {type(base).__name__}")
        self._env = base
        self._policy = NearestFrontierPolicy()

    def act(self, observation: Any = None) -> Any:
        """The next action (the observation is not needed: the policy reads the belief map)."""
        return self._policy.act(self._env.sim, 0)

    def last_path(self) -> Any:
        """float64 ``(n, 2)`` waypoints of the last decision, metres."""
        return self._policy.last_path()

    def given_up(self) -> int:
        """Goals given up in this episode (reached without the frontier going away, or no
        progress towards them for a bounded number of steps)."""
        return int(self._policy.given_up())


class FrontierTeam:
    """Frontier assignment for one robot or a team, re-assigned on every step.

    ``choice="utility"`` is Visser & Slamet's Algorithm 1: the utility matrix
    ``U = A(f) / d(r, f)ⁿ`` with Euclidean distances, its maximum re-checked with the planned
    path distance, assign and prune, repeat. ``"exponential"`` uses ``A·e^(−λd)``
    (González-Baños & Latombe), ``"nearest"`` each robot's nearest frontier, ``"random"`` a
    seeded random reachable one. Each robot then follows its planned path for one step.
    ``hysteresis=h`` (re-assigning every step) keeps a robot's frontier unless another one's
    utility is more than ``h`` (a fraction) higher; 0, the default, is Algorithm 1 as published.
    ``reassign="on_arrival"`` is the classic comparison: a robot keeps its frontier until it
    reaches it or the frontier disappears. ``gain="revealed"`` replaces each cluster's A(f) by
    the area a visit to its goal would truly reveal (``sim.revealed_area``, read from the
    ground truth): a privileged teacher for imitation, an upper reference, not a baseline.
    ``share_frontiers=False`` leaves robots beyond the number of frontiers idle, as Algorithm 1
    is published; by default they are assigned again among all frontiers, so that no robot of
    a team stands still while work is left.
    Works with :class:`ExploreEnv` (returns one action) and with the PettingZoo
    :class:`~frontier_gym.envs.parallel.ExploreParallelEnv` (returns a dict of actions).
    """

    def __init__(
        self,
        env: Any,
        choice: str = "utility",
        n: float = 1.0,
        lam: float = 0.5,
        seed: int = 0,
        reassign: str = "every_step",
        hysteresis: float = 0.0,
        gain: str = "estimate",
        share_frontiers: bool = True,
    ) -> None:
        self._env: Any = env.unwrapped if isinstance(env, gym.Env) else env  # ExploreEnv or ExploreParallelEnv
        self._policy = TeamPolicy(choice, n, lam, seed, reassign, hysteresis, gain, share_frontiers)

    def act(self, observation: Any = None) -> Any:
        actions = self._policy.act(self._env.sim)
        agents = getattr(self._env, "agents", None)
        if agents is None:
            return actions[0]
        return {a: actions[i] for i, a in enumerate(self._env.possible_agents) if a in agents}

    def last_assignment(self) -> list[int | None]:
        """Cluster index per robot at the last decision (into that robot's
        ``sim.frontier_clusters(robot)``: the team's clusters, or its own map's)."""
        return self._policy.last_assignment()

    def given_up(self) -> int:
        """Goals the team gave up in this episode: no progress towards them for a bounded
        number of steps (as ROS explore_lite's ``progress_timeout``); reset with the episode."""
        return int(self._policy.given_up())
