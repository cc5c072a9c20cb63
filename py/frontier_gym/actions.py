"""The four action modes and their spaces.

Actions are checked once, by the simulator (``Simulator.step`` / ``VectorSimulator.step``):
a wrong shape, dtype, a non-finite value or an index out of range raises
:class:`~frontier_gym.ActionError` with a message naming what was wrong and what is allowed.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

#: Modes whose action is one integer per robot; the others take two numbers in [-1, 1].
INDEX_MODES = ("discrete", "frontier")
MODES = ("velocity", "discrete", "frontier", "waypoint")


def action_space_for(mode: str, discrete_actions: int, max_frontiers: int) -> spaces.Space:
    """One robot's action space: ``Box(-1, 1, (2,))`` for ``velocity`` and ``waypoint``,
    ``Discrete(5)`` for ``discrete``, ``Discrete(K)`` (a frontier table row) for ``frontier``."""
    if mode == "discrete":
        return spaces.Discrete(discrete_actions)
    if mode == "frontier":
        return spaces.Discrete(max_frontiers)
    if mode in ("velocity", "waypoint"):
        return spaces.Box(-1.0, 1.0, (2,), np.float32)
    raise ValueError(f"action mode must be one of {MODES}, got {mode!r}")
