"""Policies trained with ``frontier-gym train`` and shipped with the package, by name.

Each model is a folder here holding ``train.json`` and ``policy.pt`` (weights only: loaded with
``torch.load(weights_only=True)``, nothing is unpickled) and ``card.json``: its track of the
benchmark protocol, the exact command that trained it, its training wall time and what it is.
``frontier-gym eval --model NAME`` and ``frontier-gym benchmark --model NAME`` take these names.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

from frontier_gym.core.spec import shown

_HERE = Path(__file__).resolve().parent


@functools.cache
def available() -> dict[str, dict[str, Any]]:
    """Every shipped model's card (``card.json``), by name, sorted by name (read once: the
    package's files do not change while it runs)."""
    cards = {}
    for folder in sorted(p for p in _HERE.iterdir() if p.is_dir() and (p / "card.json").is_file()):
        cards[folder.name] = json.loads((folder / "card.json").read_text())
    return cards


def path(name: str) -> Path:
    """The ``policy.pt`` of the shipped model ``name`` (what :func:`frontier_gym.training.train.load_model` takes)."""
    models = available()
    if name not in models:
        allowed = ", ".join(models) or "none are installed"
        raise ValueError(f"unknown model {shown(name)}: shipped models are {allowed}")
    return _HERE / name / "policy.pt"


def resolve(spec: str) -> str:
    """A shipped model's name → its ``policy.pt``; a path (it exists, or has a folder or a
    suffix) unchanged. A bare name means the shipped model even if a folder of that name exists
    here (write ``./NAME`` for the folder)."""
    if spec in available() and not Path(spec).is_file():
        return str(path(spec))
    if "/" in spec or "\\" in spec or Path(spec).suffix or Path(spec).exists():
        return spec
    return str(path(spec))


#: Folder of the shipped learned gains (:mod:`frontier_gym.training.gain`), one folder each.
GAINS = _HERE / "gains"


def gains() -> list[str]:
    """The names of the shipped learned gains (folders of :data:`GAINS` holding a ``gain.pt``), sorted."""
    return sorted(p.name for p in GAINS.iterdir() if (p / "gain.pt").is_file()) if GAINS.is_dir() else []


def gain_folder(name: str) -> Path:
    """The folder of the shipped learned gain ``name`` (one of :func:`gains`)."""
    if name not in gains():
        raise ValueError(f"unknown learned gain {shown(name)}: shipped gains are {', '.join(gains()) or 'none'}")
    return GAINS / name
