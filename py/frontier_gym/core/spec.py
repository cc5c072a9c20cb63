"""What every environment class takes and checks the same way: the scenario tables an override may
name, seeds, Gymnasium's ``max_episode_steps``, ``reset`` options, and the observation space read
from the simulator's layout."""

from __future__ import annotations

import dataclasses
import inspect
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any, cast

import numpy as np
from gymnasium import spaces

from frontier_gym._core import ConfigError, config_schema, scenario_robots
from frontier_gym.errors import SeedError, UnexpectedArgumentError

#: The tables (and the ``name`` key) of a scenario file: what ``**overrides`` may name, read
#: from the core's schema (the first part of every key's dotted path), not copied.
CONFIG_TABLES: tuple[str, ...] = tuple(dict.fromkeys(key["path"].split(".")[0] for key in config_schema()))

#: Every seed (``reset(seed=...)`` of each env, the vector env's ``s + i``, SB3's ``seed``) is
#: an integer in [0, SEED_LIMIT).
SEED_LIMIT = 2**64


def check_overrides(owner: str, overrides: Mapping[str, Any], parameters: Sequence[str]) -> None:
    """Raise :class:`UnexpectedArgumentError` for a keyword that is no scenario table, and
    :class:`ConfigError` for a table that is no dict (a list of pairs is not taken as one)."""
    unknown = [k for k in overrides if k not in CONFIG_TABLES]
    if unknown:
        raise UnexpectedArgumentError(
            f"{owner}() got an unexpected keyword argument {shown(unknown[0])}: allowed are the parameters "
            f"{', '.join(parameters)} and the scenario tables {', '.join(CONFIG_TABLES)}"
        )
    for key, value in overrides.items():
        if key == "name":
            if not isinstance(value, str):
                raise ConfigError(f"invalid config field `name`: must be a string, got {type(value).__name__} {shown(value)}")
        elif not isinstance(value, Mapping):
            raise ConfigError(
                f"invalid config field `{key}`: must be a table (`[{key}]` in a scenario file, a dict in Python), "
                f"got {type(value).__name__} {shown(value)}"
            )


def parameters_of(init: Callable[..., Any]) -> tuple[str, ...]:
    """The named parameters of an environment class's ``__init__`` (not ``self`` nor its
    ``**overrides``): the one list of what it takes besides the scenario tables, read from its
    signature so that the error for an unexpected keyword cannot drift from it."""
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(name for name, p in list(inspect.signature(init).parameters.items())[1:] if p.kind in kinds)


def check_render_mode(render_mode: Any, modes: Sequence[str]) -> str | None:
    """``render_mode`` when it is one of ``modes`` or None, else a ``ValueError`` naming them."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be one of {list(modes)} or None, got {shown(render_mode)}")
    return cast("str | None", render_mode)


def check_flag(value: Any, name: str) -> bool:
    """``value`` as a bool when it is one (Python's or numpy's), else a :class:`ConfigError`
    naming ``name`` (``bool("no")`` would be True)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f"{name} must be True or False, got {type(value).__name__} {shown(value)}")
    return bool(value)


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters, for messages that echo what was given."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def check_int(value: Any, name: str, lo: int, hi: int | None = None) -> int:
    """``value`` as an int, or a :class:`ConfigError` (a ``ValueError``) naming ``name``, what
    was given and the allowed range (no bool, no float however whole, no string: Python's
    ``int()`` would coerce them)."""
    allowed = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be {allowed}, got {type(value).__name__} {shown(value)}")
    if value < lo or (hi is not None and value > hi):
        raise ConfigError(f"{name} must be {allowed}, got {shown(value)}")
    return int(value)


def check_seed(seed: Any, what: str = "seed") -> int:
    """``seed`` as an int, or a :class:`SeedError` unless it is an integer in [0, 2**64)."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise SeedError(f"{what} must be an integer in [0, 2**64) or None, got {shown(seed)}")
    if int(seed) < 0:
        raise SeedError(f"{what} must be in [0, 2**64) (greater or equal to zero), got {seed}")
    if int(seed) >= SEED_LIMIT:
        raise SeedError(f"{what} must be in [0, 2**64), got {seed}")
    return int(seed)


def with_max_steps(overrides: dict[str, Any], max_episode_steps: int | None) -> dict[str, Any]:
    """``overrides`` with ``episode.max_steps`` set from Gymnasium's ``max_episode_steps``."""
    if max_episode_steps is None:
        return overrides
    episode = overrides.get("episode", {})
    if not isinstance(episode, Mapping):
        return overrides  # the simulator rejects it with the field's name
    if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)):
        raise ConfigError(f"max_episode_steps must be a positive integer (episode.max_steps), got {shown(max_episode_steps)}")
    return {**overrides, "episode": {**episode, "max_steps": int(max_episode_steps)}}


def per_robot_arrays(info: dict[str, Any]) -> dict[str, Any]:
    """``info`` with its per-robot fields (lists from the simulator) as float64 arrays, so that
    a ``SyncVectorEnv`` stacks them into ``(num_envs, robots)`` as the native vector env does."""
    for k, v in info.items():
        if isinstance(v, list):
            info[k] = np.asarray(v, dtype=np.float64)
    return info


def spec_with_max_steps(spec: Any, max_steps: int) -> Any:
    """A Gymnasium ``EnvSpec`` whose ``max_episode_steps`` says where the episode is truncated
    (the simulator's ``episode.max_steps``, when the registration left it unset)."""
    if spec is not None and spec.max_episode_steps is None:
        spec = dataclasses.replace(spec, max_episode_steps=int(max_steps))
    return spec


RESET_OPTIONS = ("map_file",)


def reset_map_file(
    options: Mapping[str, Any] | None, allowed: Sequence[str] = RESET_OPTIONS, strict: bool = True
) -> str | None:
    """The ``map_file`` of ``reset(options=...)`` (None when absent), after checking that every
    option is one of ``allowed``: an unknown option is a ``ValueError`` naming it (with
    ``strict=False`` a ``UserWarning`` naming it, and it is ignored)."""
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
    unknown = sorted(str(k) for k in options if k not in allowed)
    if unknown:
        message = f"unknown reset option(s) {', '.join(map(repr, unknown))}: allowed are {', '.join(map(repr, allowed))}"
        if strict:
            raise ValueError(message)
        warnings.warn(message + "; ignored", UserWarning, stacklevel=3)
    path = options.get("map_file")
    if path is None:
        return None
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"options['map_file'] must be a path (str or os.PathLike), got {type(path).__name__}")
    return os.fspath(path)


def observation_space_for(layout: Sequence[Mapping[str, Any]]) -> spaces.Dict:
    """The ``Dict`` observation space of one robot, from the simulator's ``layout()``: each
    observation key a ``Box`` of its dtype, shape and bounds."""
    return spaces.Dict(
        {
            f["name"]: spaces.Box(f["low"], f["high"], tuple(f["shape"]), np.dtype(f["dtype"]))
            for f in layout
            if f["kind"] == "observation"
        }
    )


def merged(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """Nested override dicts merged, ``extra`` winning."""
    out = dict(base)
    for k, v in extra.items():
        out[k] = merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def with_robots(config: str, robots: Any, overrides: dict[str, Any]) -> dict[str, Any]:
    """``overrides`` with the team size ``robots`` (None: the scenario's ``robot.count``) as
    ``robot.count``; a size other than the scenario's spawns the robots at random free poses
    unless ``robot.spawn`` is given. ``robots`` and a ``robot.count`` beside it must agree."""
    if robots is None:
        return overrides
    if isinstance(robots, (bool, np.bool_)) or not isinstance(robots, (int, np.integer)) or robots < 1:
        raise ConfigError(f"robots must be a positive integer (the team size, robot.count), got {shown(robots)}")
    robot = overrides.get("robot", {})
    if not isinstance(robot, Mapping):
        return overrides  # the simulator names the field and its allowed type
    robot = dict(robot)
    if "count" in robot and robot["count"] != robots:
        raise ConfigError(f"robots={int(robots)} and robot.count={shown(robot['count'])} disagree: give the team size once")
    if int(robots) != scenario_robots(config):
        robot = {"count": int(robots), "spawn": ["random"], **robot}
    return {**overrides, "robot": robot}
