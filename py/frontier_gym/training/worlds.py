"""Training worlds that one native batch cannot hold: a mix of worlds, and the planned path
distance and the learned gain as frontier-table columns.

The native batch (:class:`~frontier_gym.sb3.vec_env.ExploreVecEnv`) steps worlds of one
configuration. A policy meant for offices and for the generated buildings alike trains better on
both: :class:`TrainingWorlds` gives world ``i`` of the batch (and demonstration episode ``i``)
the overrides ``worlds[i % len(worlds)]`` on top of the scenario's (``{}`` keeps the scenario's
own world, ``{"world": {"generator": "dataset", "map_dir": DIR, "split": "train"}}`` plays the
train split of a map dataset). With ``path_distance``, every world's observation carries
:class:`~frontier_gym.training.columns.PathDistanceObservation`'s column (the route to each
row's goal); with ``learned_gain`` (a gain model folder),
:class:`~frontier_gym.training.gain.LearnedGainObservation`'s after it.

Such worlds are stepped one after another in this process (stable-baselines3's
``DummyVecEnv``), not by the native threads: slower per step, the same episodes for the same
seeds.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from frontier_gym.core.spec import merged, shown

#: File stem of the learned gain a model folder holds beside its ``policy.pt``.
GAIN_STEM = "gain"


@dataclass(frozen=True)
class TrainingWorlds:
    """Which worlds a run trains on (see the module): ``worlds``, per-world overrides cycled over
    the worlds of the batch and over the demonstration episodes (empty: every world is the
    scenario's); ``path_distance``, whether the planned route to each row's goal joins the
    frontier table; ``learned_gain``, a gain model folder whose predictions join it after that
    (None: no column)."""

    worlds: tuple[dict[str, Any], ...] = ()
    learned_gain: str | None = None
    path_distance: bool = False

    def __post_init__(self) -> None:
        for i, w in enumerate(self.worlds):
            if not isinstance(w, dict):
                raise ValueError(f"worlds[{i}] must be a dict of config overrides, got {shown(w)}")
        if self.learned_gain is not None and not (Path(self.learned_gain) / f"{GAIN_STEM}.pt").is_file():
            raise FileNotFoundError(f"learned_gain {self.learned_gain}: no {GAIN_STEM}.pt in that folder "
                                    "(a folder written by frontier_gym.training.gain.fit)")

    @property
    def native(self) -> bool:
        """Whether the native batch can step these worlds (one configuration, no column)."""
        return not self.worlds and self.learned_gain is None and not self.path_distance

    def overrides_of(self, i: int, overrides: dict[str, Any]) -> dict[str, Any]:
        """The overrides of world (or demonstration episode) ``i``."""
        return merged(overrides, self.worlds[i % len(self.worlds)]) if self.worlds else dict(overrides)

    def make(self, scenario: str, i: int, **overrides: Any) -> Any:
        """World ``i``: a single-robot env of ``scenario``, its overrides, the gain column."""
        import frontier_gym

        env = frontier_gym.make(scenario, **self.overrides_of(i, overrides))
        return self.wrap(env)

    def wrap(self, env: Any) -> Any:
        """``env`` with this mix's columns: the path distance, then the learned gain."""
        try:
            if self.path_distance:
                from frontier_gym.training.columns import PathDistanceObservation

                env = PathDistanceObservation(env)
            if self.learned_gain is not None:
                from frontier_gym.training.gain import LearnedGainObservation

                env = LearnedGainObservation(env, self.learned_gain)
        except BaseException:
            env.close()
            raise
        return env

    def vec_env(self, envs: int, scenario: str, **overrides: Any) -> Any:
        """``envs`` worlds (world ``i`` as :meth:`make` builds it) as a stable-baselines3 ``VecEnv``."""
        from stable_baselines3.common.vec_env import DummyVecEnv

        return DummyVecEnv([partial(self.make, scenario, i, **overrides) for i in range(int(envs))])

    def record(self) -> dict[str, Any]:
        """What ``train.json`` records: the worlds (a dataset's ``map_dir`` as its folder name only,
        so that the file names no path of the machine it was trained on) and whether the model
        reads the path distance and the learned gain (its weights then lie beside the policy, see
        :meth:`install_gain`)."""
        out: dict[str, Any] = {}
        if self.worlds:
            out["worlds"] = [_named(w) for w in self.worlds]
        if self.path_distance:
            out["path_distance"] = True
        if self.learned_gain is not None:
            out["learned_gain"] = True
        return out

    @staticmethod
    def read_by(meta: dict[str, Any], folder: Path) -> TrainingWorlds:
        """The columns a model of ``train.json`` ``meta`` in ``folder`` reads (its gain lies in
        ``folder``); :attr:`native` when it reads none."""
        return TrainingWorlds(learned_gain=str(folder) if meta.get("learned_gain") else None,
                              path_distance=bool(meta.get("path_distance")))

    def install_gain(self, out_dir: Path) -> TrainingWorlds:
        """Copy the gain model into ``out_dir`` (``gain.pt``, ``gain.json``) and return this mix
        reading it from there: the model folder then holds everything its policy reads."""
        if self.learned_gain is None:
            return self
        source = Path(self.learned_gain)
        for suffix in (".pt", ".json"):
            file = source / f"{GAIN_STEM}{suffix}"
            target = out_dir / file.name
            if file.is_file() and file.resolve() != target.resolve():
                shutil.copyfile(file, target)
        return TrainingWorlds(self.worlds, str(out_dir), self.path_distance)


def _named(world: dict[str, Any]) -> dict[str, Any]:
    inner = world.get("world")
    if isinstance(inner, dict) and "map_dir" in inner:
        return {**world, "world": {**inner, "map_dir": Path(str(inner["map_dir"])).name}}
    return world
