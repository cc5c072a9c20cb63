"""The four action modes and their spaces.

Actions are checked once, by the simulator (``Simulator.step`` / ``VectorSimulator.step``):
a wrong shape, dtype, a non-finite value or an index out of range raises
:class:`~frontier_gym.ActionError` with a message naming what was wrong and what is allowed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from frontier_gym.core.spec import shown

#: Modes whose action is one integer per robot; the others take two numbers in [-1, 1].
INDEX_MODES = ("discrete", "frontier")
MODES = ("velocity", "discrete", "frontier", "waypoint")


def action_space_for(layout: list[Any]) -> spaces.Space:
    """One robot's action space, from the ``"action"`` entry of a simulator's ``layout()``:
    ``Box(-1, 1, (2,), float32)`` for ``velocity`` and ``waypoint``, ``Discrete(high + 1)``
    (5 motion primitives for ``discrete``, K frontier table rows for ``frontier``)."""
    action = next(f for f in layout if f["kind"] == "action")
    if action["dtype"] == "int64":
        return spaces.Discrete(int(action["high"]) + 1)
    return spaces.Box(float(action["low"]), float(action["high"]), tuple(action["shape"]), np.dtype(action["dtype"]))


def allowed_actions(mode: str, max_index: int, per: str = "") -> str:
    """What an action of ``mode`` may be, for error messages (``per``: ", one per world")."""
    if mode in INDEX_MODES:
        return f"{mode} actions are integers in [0, {max_index}){per}"
    return f"{mode} actions are two numbers in [-1, 1] (ints or floats, not booleans){per}"


def check_action_types(actions: object, mode: str, max_index: int, per: str = "") -> None:
    """Reject, with :class:`~frontier_gym.ActionError` naming what is allowed, the action
    values that numpy would silently convert: ``None``, booleans, complex numbers, strings,
    bytes and masked arrays. Everything else (shape, range, NaN) is checked by the simulator."""
    from frontier_gym._core import ActionError

    allowed = allowed_actions(mode, max_index, per)
    if actions is None:
        raise ActionError(f"action is None: {allowed}")
    if isinstance(actions, np.ma.MaskedArray):
        raise ActionError(f"masked arrays are not accepted as actions: {allowed}")
    if isinstance(actions, (str, bytes, bytearray, memoryview)):
        kind = "string" if isinstance(actions, str) else type(actions).__name__
        raise ActionError(f"got the {kind} {shown(actions, 40)} as an action: {allowed}")
    try:
        array = np.asarray(actions)
    except (ValueError, TypeError):  # ragged or odd input: the simulator names the problem
        return
    kind = array.dtype.kind
    names = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "M": "dates", "m": "time deltas"}
    if kind in names:
        raise ActionError(f"got {names[kind]} ({array.dtype} array) as actions: {allowed}")
    if kind == "O":
        for value in array.ravel():
            if value is None or isinstance(value, (bool, np.bool_, complex, str, bytes)):
                raise ActionError(f"got {shown(value)} ({type(value).__name__}) in the actions: {allowed}")
