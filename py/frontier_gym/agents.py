"""Baseline exploration policies, acting through the same actions an RL policy uses."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from frontier_gym._core import NearestFrontierPolicy
from frontier_gym.env import ExploreEnv

__all__ = ["NearestFrontier"]


class NearestFrontier:
    """Yamauchi's nearest-frontier exploration, re-planned every step.

    Plans an 8-connected shortest path over a coarse grid of traversable blocks of the belief map
    (free, no occupied cell within the robot radius) to the nearest frontier cluster goal and
    follows it (pure pursuit). Works in the ``velocity`` and the ``discrete`` action mode.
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
