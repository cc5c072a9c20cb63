"""The ``hotel`` scenario as a PettingZoo environment (see :mod:`frontier_gym.envs`)."""

from __future__ import annotations

from typing import Any

from frontier_gym.envs.parallel import ExploreParallelEnv
from frontier_gym.envs.parallel import env as _env

__all__ = ["env", "parallel_env", "raw_env"]

CONFIG = "hotel"

raw_env = ExploreParallelEnv


def parallel_env(**kwargs: Any) -> ExploreParallelEnv:
    """``ExploreParallelEnv("hotel", **kwargs)``."""
    return ExploreParallelEnv(config=CONFIG, **kwargs)


def env(**kwargs: Any):
    """The AEC form of :func:`parallel_env`."""
    return _env(config=CONFIG, **kwargs)
