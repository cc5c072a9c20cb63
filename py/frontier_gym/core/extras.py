"""The optional packages and the extras that install them, and the one error raised when a
feature needs one that is missing."""

from __future__ import annotations

from frontier_gym.errors import MissingExtraError

#: Optional top-level package → the extra of ``pip install "frontier-gym[EXTRA]"`` that brings it.
EXTRA_OF: dict[str, str] = {
    "pettingzoo": "multi",
    "supersuit": "multi",
    "stable_baselines3": "sb3",
    "sb3_contrib": "sb3",
    "torch": "sb3",
    "matplotlib": "plot",
    "pygame": "human",
    "ray": "rllib",
}


def missing_extra(feature: str, error: ImportError) -> MissingExtraError:
    """The error for ``feature`` failing to import an optional package (``error``): one line
    naming the feature, the package and the extra to install."""
    package = (error.name or "").split(".")[0]
    extra = EXTRA_OF.get(package)
    if extra is None:  # not one of ours: say what failed as it is
        return MissingExtraError(f"{feature} could not import {error.name or 'a module'}: {error}")
    return MissingExtraError(f"{feature} needs {package}, which is not installed: pip install 'frontier-gym[{extra}]'")
