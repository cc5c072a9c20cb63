"""The four action modes: their spaces, and turning agents' actions into the arrays the
simulator steps with (one place for the checks and their messages, shared by every env)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from frontier_gym._core import ActionError

#: Modes whose action is one integer per robot; the others take two numbers in [-1, 1].
INDEX_MODES = ("discrete", "frontier")
MODES = ("velocity", "discrete", "frontier", "waypoint")

_PAIR_MEANING = {
    "velocity": "forward speed and turn rate as fractions of the limits",
    "waypoint": "a point in the robot's frame as fractions of the lidar range",
}


def action_space_for(mode: str, discrete_actions: int, max_frontiers: int) -> spaces.Space:
    """One robot's action space: ``Box(-1, 1, (2,))`` for ``velocity`` and ``waypoint``,
    ``Discrete(5)`` for ``discrete``, ``Discrete(K)`` (a frontier table row) for ``frontier``."""
    if mode == "discrete":
        return spaces.Discrete(discrete_actions)
    if mode == "frontier":
        return spaces.Discrete(max_frontiers)
    if mode in _PAIR_MEANING:
        return spaces.Box(-1.0, 1.0, (2,), np.float32)
    raise ValueError(f"action mode must be one of {MODES}, got {mode!r}")


def robot_action(mode: str, action: Any, n: int, who: str = "action") -> np.ndarray:
    """One robot's action as int64 ``()`` (index modes, ``n`` choices) or float64 ``(2,)``,
    raising :class:`ActionError` that names what was wrong and what is allowed."""
    if mode in INDEX_MODES:
        a = np.asarray(action)
        if a.shape != () or not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_):
            raise ActionError(f"{mode} {who} must be an integer in [0, {n}), got {action!r}")
        return a.astype(np.int64)
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ActionError(f"{mode} {who} must be two numbers in [-1, 1] ({_PAIR_MEANING[mode]}), got {action!r}") from e
    if a.shape != (2,):
        raise ActionError(f"{mode} {who} must have shape (2,), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ActionError(f"{mode} {who} must be finite, got {a.tolist()}")
    return a


def batch_actions(mode: str, actions: Any, num: int, n: int) -> np.ndarray:
    """Actions of ``num`` worlds or robots: int64 ``(num,)`` or float64 ``(num, 2)``."""
    if mode in INDEX_MODES:
        a = np.asarray(actions)
        if a.shape != (num,) or not np.issubdtype(a.dtype, np.integer):
            raise ActionError(
                f"{mode} actions must be integers in [0, {n}) of shape ({num},), got {a.dtype} {a.shape}"
            )
        return a.astype(np.int64)
    a = np.asarray(actions, dtype=np.float64)
    if a.shape != (num, 2):
        raise ActionError(f"{mode} actions must have shape ({num}, 2), got {a.shape}")
    return a


def dummy_actions(mode: str, num: int) -> np.ndarray:
    """Placeholder actions for calls that only reset worlds."""
    if mode in INDEX_MODES:
        return np.zeros(num, dtype=np.int64)
    return np.zeros((num, 2), dtype=np.float64)


def step_method(sim: Any, mode: str) -> Any:
    """The simulator's step for ``mode``: ``step_velocity``, ``step_discrete``, ..."""
    if mode not in MODES:
        raise ValueError(f"action mode must be one of {MODES}, got {mode!r}")
    return getattr(sim, f"step_{mode}")
