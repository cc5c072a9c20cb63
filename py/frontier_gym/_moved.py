"""Modules that moved when the package was grouped into subpackages, still importable by their
first paths (``frontier_gym.train``, ``frontier_gym.multi``, …): a user's script, a pickled
object or a saved SB3 policy that names an old path finds the same module object."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType
from typing import Any

#: First path → where the module lives now.
MOVED: dict[str, str] = {
    "frontier_gym.actions": "frontier_gym.core.actions",
    "frontier_gym.bench": "frontier_gym.speed.step",
    "frontier_gym.bench_detectors": "frontier_gym.speed.detectors",
    "frontier_gym.bench_rllib": "frontier_gym.speed.rllib",
    "frontier_gym.bench_soak": "frontier_gym.speed.soak",
    "frontier_gym.bench_vector": "frontier_gym.speed.vector",
    "frontier_gym.benchmark": "frontier_gym.evaluation.benchmark",
    "frontier_gym.env": "frontier_gym.envs.explore",
    "frontier_gym.evaluate": "frontier_gym.evaluation.evaluate",
    "frontier_gym.extractor": "frontier_gym.training.extractor",
    "frontier_gym.formats": "frontier_gym.core.formats",
    "frontier_gym.imitation": "frontier_gym.training.imitation",
    "frontier_gym.maps": "frontier_gym.datasets",
    "frontier_gym.multi": "frontier_gym.envs.parallel",
    "frontier_gym.render": "frontier_gym.core.rendering",
    "frontier_gym.row_policy": "frontier_gym.training.row_policy",
    "frontier_gym.train": "frontier_gym.training.train",
    "frontier_gym.train_rllib": "frontier_gym.rllib.train",
}


class _Loader(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self.target = target
        self.target_spec: importlib.machinery.ModuleSpec | None = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        # The module itself, not a copy: `frontier_gym.train.train is frontier_gym.training.train.train`.
        module = importlib.import_module(self.target)
        self.target_spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # Already executed under its own name. importlib has just set `__spec__` to the old
        # name's: give the module its own back (reload and tools read it).
        module.__spec__ = self.target_spec


class _MovedFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _Loader(new))


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedFinder())
