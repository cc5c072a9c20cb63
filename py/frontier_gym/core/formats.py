"""Observation formats: the native ``Dict`` (images channels first) and the layouts that
Gymnasium's, SuperSuit's and other libraries' observation wrappers expect.

``observation_format=`` (``ExploreEnv``, ``ExploreVectorEnv``, ``ExploreVecEnv``, the PettingZoo
env) picks one:

- ``"dict"`` (default): ``Dict`` of ``map`` uint8 ``(C, S, S)``, ``global_map`` uint8
  ``(C, G, G)``, ``frontiers`` float32 ``(K, 8)`` (one more column with each of
  ``observation.previous_goal`` and ``observation.teammate_goals``), ``state`` float32 ``(8,)``.
- ``"channels_last"``: the same ``Dict`` with the images ``(S, S, C)`` and ``(G, G, C)``.
- ``"image"``: a ``Box`` uint8 ``(S, S, C)``, the ego-centric crop alone, channels last (for
  image wrappers: ``ResizeObservation``, ``GrayscaleObservation``, frame stacking).
- ``"flat"``: a ``Box`` float32 ``(N,)``, every array of the ``Dict`` flattened and concatenated
  in the ``Dict``'s (sorted) key order, exactly ``gymnasium.spaces.flatten`` of the ``Dict``
  observation (for ``NormalizeObservation``, ``DtypeObservation``, MLP policies).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, cast

import numpy as np
from gymnasium import spaces

from frontier_gym._core import ConfigError
from frontier_gym.core.spec import shown

__all__ = ["OBSERVATION_FORMATS", "ObservationFormat"]

#: The accepted values of ``observation_format``.
OBSERVATION_FORMATS = ("dict", "channels_last", "image", "flat")

#: Observation keys that are images ``(C, H, W)`` in the native format.
IMAGE_KEYS = ("map", "global_map")


def check_format(name: Any) -> str:
    """``name`` if it is one of :data:`OBSERVATION_FORMATS`, else a ``ConfigError`` naming them."""
    if not isinstance(name, str) or name not in OBSERVATION_FORMATS:
        raise ConfigError(
            f"observation_format must be one of {', '.join(map(repr, OBSERVATION_FORMATS))}, got {shown(name)}"
        )
    return name


def _channels_last_box(box: spaces.Box) -> spaces.Box:
    return spaces.Box(np.moveaxis(box.low, 0, -1), np.moveaxis(box.high, 0, -1), dtype=box.dtype)


class ObservationFormat:
    """Converts native observations (a dict of arrays, optionally with leading batch axes) to
    one of :data:`OBSERVATION_FORMATS`; ``space`` is the converted single observation space."""

    def __init__(self, name: str, native: spaces.Dict) -> None:
        self.name = check_format(name)
        self.native = native
        self.keys = list(native.spaces)
        if self.name == "dict":
            self.space: spaces.Space = native
        elif self.name == "channels_last":
            self.space = spaces.Dict(
                {k: _channels_last_box(cast(spaces.Box, s)) if k in IMAGE_KEYS else s for k, s in native.spaces.items()}
            )
        elif self.name == "image":
            self.space = _channels_last_box(cast(spaces.Box, native.spaces["map"]))
        else:
            # A Dict of Boxes flattens to a Box.
            flat = cast(spaces.Box, spaces.flatten_space(native))
            self.space = spaces.Box(flat.low.astype(np.float32), flat.high.astype(np.float32), dtype=np.float32)

    def __call__(self, obs: Mapping[str, Any]) -> Any:
        """The observation in this format; arrays may carry leading (batch) axes."""
        if self.name == "dict":
            return obs
        if self.name == "channels_last":
            return {k: np.ascontiguousarray(np.moveaxis(v, -3, -1)) if k in IMAGE_KEYS else v for k, v in obs.items()}
        if self.name == "image":
            return np.ascontiguousarray(np.moveaxis(obs["map"], -3, -1))
        first = np.asarray(obs[self.keys[0]])
        lead = first.shape[: first.ndim - len(cast(spaces.Box, self.native[self.keys[0]]).shape)]
        return np.concatenate(
            [np.asarray(obs[k], dtype=np.float32).reshape(*lead, -1) for k in self.keys], axis=-1
        )
