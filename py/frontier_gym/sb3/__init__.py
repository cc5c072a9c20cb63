"""stable-baselines3 ``VecEnv`` adapters over the native batch (needs the ``sb3`` extra):
:class:`ExploreVecEnv` (one robot per world) and :class:`TeamVecEnv` (every robot of a team as
one slot, for a shared policy)."""

from __future__ import annotations

from frontier_gym.sb3.vec_env import ExploreVecEnv, TeamVecEnv

__all__ = ["ExploreVecEnv", "TeamVecEnv"]
