"""Every exception frontier-gym raises, in one place.

The core's errors come from the compiled module, one class per kind of problem:
:class:`ConfigError` (a scenario field or argument, named in the message; a ``ValueError``),
:class:`MapFileError` (a map file that cannot be read; a ``ValueError``), :class:`ActionError`
(an action the mode does not allow; a ``ValueError``), :class:`StateError` (a call the episode's
state does not allow, such as ``step`` before ``reset``; a ``RuntimeError``) and
:class:`InternalError` (a bug: a Rust panic caught at the boundary). The Python layers add the
errors of their own arguments below.
"""

from __future__ import annotations

import gymnasium as gym

from frontier_gym._core import ActionError, ConfigError, InternalError, MapFileError, StateError

__all__ = [
    "ActionError",
    "ConfigError",
    "InternalError",
    "MapFileError",
    "MissingExtraError",
    "SeedError",
    "StateError",
    "UnexpectedArgumentError",
    "UntrustedModelError",
]


class UnexpectedArgumentError(ConfigError, TypeError):
    """A keyword argument that is neither a parameter of the environment nor a scenario table.

    Both a :class:`~frontier_gym.ConfigError` and a ``TypeError``, as Python raises for an
    unexpected keyword argument (what libraries such as TorchRL probe for)."""


class SeedError(ValueError, gym.error.Error):
    """A seed that is not an integer in [0, 2**64): a ``ValueError`` and, as Gymnasium's own
    seeding raises for negative seeds, a ``gymnasium.error.Error``."""


class UntrustedModelError(ValueError):
    """A model file that only a pickle-based loader reads, given without ``trust=True``."""


class MissingExtraError(ImportError):
    """An optional package that the feature asked for needs is not installed. The message names
    the feature, the package and the extra that installs it (``pip install
    'frontier-gym[multi]'``); an ``ImportError``, as a missing package raises."""
