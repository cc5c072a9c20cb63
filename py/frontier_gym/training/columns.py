"""The planned path distance as a frontier-table column, for a policy to read.

The table's ``distance`` column is the straight line from the robot to each row's goal. The
utility baselines rank clusters by the route a robot would drive, planned over the belief (a
wall between robot and goal makes the route long and the straight line short), so a policy
that imitates them, or competes with them, needs that route: :class:`PathDistanceObservation`
appends it, as the planner of the baselines measures it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym._core import TeamPolicy

#: Column of the frontier table holding the straight-line distance (÷ the lidar range R).
DISTANCE_COLUMN = 3
#: The column's value for a row whose goal no route reaches: the table's clipping bound.
UNREACHABLE = 100.0


class FrontierColumnObservation(gym.ObservationWrapper):
    """One more column of the frontier table, appended by a subclass's :meth:`values`.

    Wraps a single-robot frontier_gym env whose observation is a ``Dict`` with ``frontiers``
    (the ``dict`` and ``channels_last`` formats). The new column takes the bounds of the
    table's column ``like`` (its values are clipped to them); rows past the table's clusters
    get 0. Rows are the table's clusters, ``Simulator.frontier_rows``."""

    def __init__(self, env: gym.Env, like: int) -> None:
        super().__init__(env)
        name = type(self).__name__
        space = env.observation_space
        if (not isinstance(space, gym.spaces.Dict) or "frontiers" not in space.spaces
                or not isinstance(space["frontiers"], gym.spaces.Box)):
            raise ValueError(f"{name} needs an observation Dict with 'frontiers' "
                             f"(observation_format 'dict' or 'channels_last'), got {type(space).__name__}")
        sim = getattr(env.unwrapped, "sim", None)
        if sim is None:
            raise ValueError(f"{name} wraps a frontier_gym ExploreEnv, got {type(env.unwrapped).__name__}")
        table = space["frontiers"]
        k = table.shape[0]
        low, high = float(table.low[0, like]), float(table.high[0, like])
        self.observation_space = gym.spaces.Dict({
            **space.spaces,
            "frontiers": gym.spaces.Box(
                low=np.concatenate([table.low, np.full((k, 1), low, table.dtype)], axis=1),
                high=np.concatenate([table.high, np.full((k, 1), high, table.dtype)], axis=1),
                dtype=np.float32),
        })
        import tomllib

        #: The lidar range R, the tables' unit of length.
        self.lidar_range = float(tomllib.loads(sim.config_toml)["lidar"]["max_range"])
        self._bounds = (low, high)

    @property
    def sim(self) -> Any:
        """The wrapped env's :class:`~frontier_gym.Simulator` (what evaluation reads metrics from)."""
        return self.env.unwrapped.sim  # type: ignore[attr-defined]

    def action_masks(self) -> np.ndarray:
        """The wrapped env's mask of the ``frontier`` actions (rows are unchanged), for MaskablePPO."""
        return self.env.unwrapped.action_masks()  # type: ignore[attr-defined]

    def values(self) -> np.ndarray:
        """The new column's value of each row holding a cluster, in row order (before clipping)."""
        raise NotImplementedError

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        table = observation["frontiers"]
        column = np.zeros((table.shape[0], 1), dtype=table.dtype)
        values = self.values()
        column[:len(values), 0] = np.clip(values, *self._bounds)
        return {**observation, "frontiers": np.concatenate([table, column], axis=1)}


class PathDistanceObservation(FrontierColumnObservation):
    """The length of the planned route to each row's goal as one more column of the frontier table.

    Row ``k`` gets, after its columns, the route cost (m) from the robot to its cluster's goal
    over the belief, as the utility baselines plan it (``TeamPolicy.path_costs``), divided by
    the lidar range R as the ``distance`` column is; :data:`UNREACHABLE` where no route
    reaches the goal; 0 for empty rows (see :class:`FrontierColumnObservation`). Reads only the
    belief: a feature, not privileged. Costs one planning pass of the baselines' per step (a
    route to every cluster).
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env, DISTANCE_COLUMN)
        self._planner = _cost_planner()

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        # A fresh planner per episode: its given-up goals are the episode's.
        self._planner = _cost_planner()
        return super().reset(**kwargs)

    def distances(self) -> np.ndarray:
        """The route cost (m) to each row's cluster of the frontier table, in row order (inf
        where none reaches it)."""
        sim = self.sim
        self._planner.act(sim)
        costs = self._planner.path_costs(0)
        return np.array([np.inf if costs[j] is None else costs[j] for j in sim.frontier_rows(0)], dtype=np.float64)

    def values(self) -> np.ndarray:
        d = self.distances() / self.lidar_range
        return np.where(np.isfinite(d), d, UNREACHABLE)


def _cost_planner() -> TeamPolicy:
    return TeamPolicy("utility", 1.0, record_costs=True)
