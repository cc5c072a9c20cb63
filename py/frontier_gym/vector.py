"""The native vector environment's public path, as ``gymnasium.vector`` is Gymnasium's:
``frontier_gym.vector.ExploreVectorEnv`` (defined in :mod:`frontier_gym.envs.vector`)."""

from __future__ import annotations

from frontier_gym.envs.vector import ExploreVectorEnv

__all__ = ["ExploreVectorEnv"]
