"""frontier-gym: fast exploration environments with probabilistic maps and real-time frontiers.

The whole step (rapier2d robots, 2D lidar, log-odds mapping, frontier detection, information-gain
reward) runs in Rust; this package exposes it as Gymnasium environments::

    import frontier_gym
    env = frontier_gym.make("office", lidar={"beams": 180})
    obs, info = env.reset(seed=0)

Registered ids (after ``import frontier_gym``): ``frontier_gym/Explore-v0`` (any scenario via
``config=``) and one id per shipped scenario, e.g. ``frontier_gym/Office-v0``.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from frontier_gym import _core, _moved
from frontier_gym._core import (
    ActionError,
    ConfigError,
    InternalError,
    MapFileError,
    Simulator,
    StateError,
    builtin_scenarios,
    frontier_detectors,
    scenario_text,
    validate_config,
)
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.errors import SeedError, UnexpectedArgumentError, UntrustedModelError

__version__: str = _core.__version__

END_REASONS: tuple[str, ...] = tuple(_core.end_reasons())
"""The names of ``info["end_reason"]``, indexed by its code: ``"running"`` (0, also after a
reset), ``"no_frontier_left"`` (1), ``"explored_threshold"`` (2), ``"budget"`` (3: the step
budget, ``truncated``). When no frontier is left in the step that also reaches the explored
threshold, the reason is ``"no_frontier_left"``; a termination in the last step of the budget
is that termination."""

__all__ = [
    "END_REASONS",
    "ActionError",
    "ConfigError",
    "ExploreEnv",
    "InternalError",
    "MapFileError",
    "SeedError",
    "Simulator",
    "StateError",
    "UnexpectedArgumentError",
    "UntrustedModelError",
    "builtin_scenarios",
    "frontier_detectors",
    "make",
    "parallel_env",
    "scenario_text",
    "validate_config",
]


def make(
    config: str = "office",
    *,
    render_mode: str | None = None,
    show_truth: bool = False,
    info_timings: bool = False,
    observation_format: str = "dict",
    max_episode_steps: int | None = None,
    **overrides: Any,
) -> ExploreEnv:
    """An :class:`ExploreEnv` for a shipped scenario name or a path to a TOML file.

    ``overrides`` are nested dicts named after the scenario's TOML tables, validated like the
    file: ``make("office", lidar={"beams": 180}, episode={"max_steps": 500})``; any other
    keyword is a ``TypeError`` (:class:`~frontier_gym.errors.UnexpectedArgumentError`).
    ``observation_format``: ``"dict"``, ``"channels_last"``, ``"image"`` or ``"flat"`` (see
    :mod:`frontier_gym.core.formats`).
    """
    return ExploreEnv(
        config,
        render_mode=render_mode,
        show_truth=show_truth,
        info_timings=info_timings,
        observation_format=observation_format,
        max_episode_steps=max_episode_steps,
        **overrides,
    )


def parallel_env(config: str = "office", **kwargs: Any):
    """A PettingZoo ``ParallelEnv`` of several robots in one world (needs ``pettingzoo``):
    see :class:`frontier_gym.envs.parallel.ExploreParallelEnv`."""
    from frontier_gym.envs.parallel import parallel_env as _parallel_env

    return _parallel_env(config=config, **kwargs)


def _scenario_id(name: str) -> str:
    return "frontier_gym/" + "".join(part.capitalize() for part in name.split("_")) + "-v0"


SCENARIO_IDS: dict[str, str] = {
    name: _scenario_id(name) for name in builtin_scenarios() if _core.scenario_robots(name) == 1
}
"""Registered Gymnasium id of each shipped single-robot scenario (the multi-robot ones, ``hotel``
and ``warehouse``, are PettingZoo environments: ``frontier_gym.parallel_env("hotel")`` or
``frontier_gym.envs.hotel_v0.parallel_env()``)."""

_moved.install()

_VECTOR = "frontier_gym.envs.vector:ExploreVectorEnv"
gymnasium.register(id="frontier_gym/Explore-v0", entry_point="frontier_gym.envs.explore:ExploreEnv", vector_entry_point=_VECTOR)
for _name, _id in SCENARIO_IDS.items():
    gymnasium.register(
        id=_id, entry_point="frontier_gym.envs.explore:ExploreEnv", vector_entry_point=_VECTOR, kwargs={"config": _name}
    )
