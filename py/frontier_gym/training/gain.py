"""A learned gain: the area a visit to a frontier would reveal, predicted from the belief around it.

The utility A/dⁿ (Visser & Slamet) ranks frontiers by A(f), the information a visit would gain.
The clusters' own A(f) is the unknown area within ``frontier.gain_radius`` of the goal: it
counts unknown space behind walls as if a lidar saw through them. What a visit truly reveals is
what a full turn of the lidar at the goal observes of the unknown part of the true world
(``Simulator.revealed_area``, privileged). That truth is cheap to label in a simulator, so a
small network can learn it from what the belief shows: :class:`GainNet` reads, around each
cluster's goal, a :data:`WINDOW_M` m window of the belief pooled to :data:`SIDE` × :data:`SIDE`
blocks (the fraction of unknown, free, occupied and uncertain cells in each) and the cluster's
A(f), length and size, and predicts ``log(1 + revealed m²)``.

- :func:`collect` plays baseline episodes and labels every cluster of every ``every``-th step;
- :func:`fit` trains a :class:`GainNet` and reports its error next to the A(f) it replaces (a
  least-squares line of A(f) onto the truth, so the comparison is fair to the estimate);
- :class:`LearnedGainUtility` is utility A/dⁿ with the learned gain as A(f), the
  ``utility_learned[:n=N]`` agent of ``frontier-gym eval`` (the shipped model of
  :data:`SHIPPED`, trained on the office scenario and the ``buildings`` maps' train split);
- :class:`LearnedGainObservation` adds the learned gain to the observation's frontier table, one
  more column, for a policy to read.

Features read only the belief map and the cluster table: the learned gain is an observation-side
quantity, usable wherever the belief is (a baseline, a feature for a policy). Needs PyTorch
(``pip install 'frontier-gym[sb3]'``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym.agents import FrontierTeam
from frontier_gym.training.columns import FrontierColumnObservation

#: Column of the observation's frontier table that holds the cluster's own A(f) (÷ πR²).
GAIN_COLUMN = 5
#: Side of the pooled window, in blocks.
SIDE = 32
#: Width of the window around a goal, in metres: twice a lidar range of 8 m.
WINDOW_M = 16.0
#: Channels of the window: the fraction of unknown, free, occupied and uncertain cells of a block.
CHANNELS = 4
#: Per-cluster numbers beside the window: log(1 + A(f)), log(1 + length m), log(1 + cells).
SCALARS = 3
#: The shipped gain model, trained on office episodes and on the train split of the ``buildings``
#: track's maps (``frontier-gym maps --count 50 --seed 0``).
SHIPPED = Path(__file__).resolve().parent.parent / "models" / "gains" / "office-buildings"
#: Episode seeds of the data: training from ``TRAIN_SEED_BASE``, validation from
#: ``VALIDATION_SEED_BASE`` (the benchmark's test seeds, 2**63 and up, are never used).
TRAIN_SEED_BASE = 2 * 10**7
VALIDATION_SEED_BASE = 3 * 10**7


def block_cells(resolution: float) -> int:
    """Cells per side of a window block at ``resolution`` m per cell: ``WINDOW_M / SIDE`` metres,
    at least one cell."""
    return max(1, round(WINDOW_M / SIDE / resolution))


def pool(cells: np.ndarray) -> np.ndarray:
    """Cell-state windows (uint8 ``(k, SIDE·b, SIDE·b)``) pooled to float32
    ``(k, CHANNELS, SIDE, SIDE)``: the fraction of each state in each b × b block."""
    k, side = len(cells), cells.shape[-1]
    block = side // SIDE
    blocks = cells.reshape(k, SIDE, block, SIDE, block)
    return np.stack([(blocks == c).mean(axis=(2, 4)) for c in range(CHANNELS)], axis=1).astype(np.float32)


def window_features(states: np.ndarray, resolution: float, origin: tuple[float, float],
                    goals: list[tuple[float, float]]) -> np.ndarray:
    """The pooled windows (float32 ``(k, CHANNELS, SIDE, SIDE)``) of cell states ``states``
    (``Simulator.cell_states``: 0 unknown, 1 free, 2 occupied, 3 uncertain) around each goal,
    for a belief held as an array (a simulator's own is read by :func:`cluster_features`,
    window by window, as ``Simulator.cell_state_windows`` cuts them).

    A block is :func:`block_cells` cells wide; cells beyond the map count as unknown, as a robot
    would see them."""
    side = SIDE * block_cells(resolution)
    half = side // 2
    h, w = states.shape
    cells = np.zeros((len(goals), side, side), dtype=np.uint8)  # 0: unknown
    for k, (x, y) in enumerate(goals):
        ix = min(max(int(math.floor((x - origin[0]) / resolution)), 0), w - 1)
        iy = min(max(int(math.floor((y - origin[1]) / resolution)), 0), h - 1)
        y0, x0 = iy - half, ix - half
        ys, xs = slice(max(y0, 0), min(y0 + side, h)), slice(max(x0, 0), min(x0 + side, w))
        cells[k, ys.start - y0:ys.stop - y0, xs.start - x0:xs.stop - x0] = states[ys, xs]
    return pool(cells)


def cluster_features(sim: Any, robot: int = 0, rows: list[int] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """Windows and per-cluster numbers of every frontier cluster of ``robot``'s map (the team
    map when robots share one), in ``sim.frontier_clusters`` order, and the clusters; of the
    clusters ``rows`` only (indices into that list) when given. Reads only the windows around
    the goals, pooled in the core (``Simulator.cell_state_fractions``: what :func:`pool` makes
    of ``Simulator.cell_state_windows``, without the cells crossing into Python), not the
    whole map."""
    clusters = sim.frontier_clusters(robot)
    if rows is not None:
        clusters = [clusters[j] for j in rows]
    goals = [tuple(c["goal"]) for c in clusters]
    windows = sim.cell_state_fractions(goals, SIDE, block_cells(sim.resolution), robot)
    scalars = np.array([[math.log1p(c["gain"]), math.log1p(c["length"]), math.log1p(len(c["cells"]))]
                        for c in clusters], dtype=np.float32).reshape(len(clusters), SCALARS)
    return windows, scalars, clusters


def concatenated(parts: list[Any]) -> Any:
    """One data set of ``parts`` (instances of one dataclass whose fields are arrays), each field
    the fields of the parts end to end, in order."""
    kind = type(parts[0])
    return kind(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(kind)})


@dataclass
class GainData:
    """Labelled clusters: windows, per-cluster numbers, the revealed area (m², the truth) and
    the clusters' own A(f) (m²)."""

    windows: np.ndarray
    scalars: np.ndarray
    revealed: np.ndarray
    estimate: np.ndarray

    def __len__(self) -> int:
        return len(self.revealed)

    @staticmethod
    def concat(parts: list[GainData]) -> GainData:
        """One data set of the clusters of ``parts``, in order."""
        return concatenated(parts)


def collect(scenario: str = "office", episodes: int = 100, seed_base: int = TRAIN_SEED_BASE, steps: int = 1000,
            every: int = 5, n: float = 2.0, **overrides: Any) -> GainData:
    """Play ``episodes`` episodes of utility A/dⁿ on ``scenario`` (seeds ``seed_base + k``, at most
    ``steps`` steps) and label every cluster of every ``every``-th step with the area a visit to
    its goal would reveal."""
    import frontier_gym

    parts: dict[str, list[np.ndarray]] = {"windows": [], "scalars": [], "revealed": [], "estimate": []}
    env = frontier_gym.make(scenario, **{**overrides, "episode": {**overrides.get("episode", {}), "max_steps": steps}})
    for k in range(episodes):
        env.reset(seed=seed_base + k)
        sim = env.unwrapped.sim  # type: ignore[attr-defined]
        agent = FrontierTeam(env, n=n)
        for t in range(steps):
            if t % every == 0:
                windows, scalars, clusters = cluster_features(sim)
                if clusters:
                    parts["windows"].append(windows)
                    parts["scalars"].append(scalars)
                    parts["revealed"].append(np.asarray(sim.revealed_area([c["goal"] for c in clusters]), dtype=np.float32))
                    parts["estimate"].append(np.array([c["gain"] for c in clusters], dtype=np.float32))
            _, _, terminated, truncated, _ = env.step(agent.act())
            if terminated or truncated:
                break
    env.close()
    if not parts["revealed"]:
        raise ValueError(f"no frontier cluster in {episodes} episode(s) of {scenario!r}")
    return GainData(**{key: np.concatenate(value) for key, value in parts.items()})


def _net() -> Any:
    import torch
    from torch import nn

    class GainNet(nn.Module):
        """Three strided convolutions over the window, its features beside the cluster's
        numbers, two linear layers: ``log(1 + revealed m²)``."""

        def __init__(self) -> None:
            super().__init__()
            self.conv = nn.Sequential(
                nn.Conv2d(CHANNELS, 16, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(32, 32, 3, stride=2, padding=1), nn.ReLU(),
                nn.Flatten(),
            )
            self.head = nn.Sequential(nn.Linear(32 * (SIDE // 8) ** 2 + SCALARS, 64), nn.ReLU(), nn.Linear(64, 1))

        def forward(self, windows: torch.Tensor, scalars: torch.Tensor) -> torch.Tensor:
            return self.head(torch.cat([self.conv(windows), scalars], dim=1)).squeeze(1)

    return GainNet()


def errors(predicted: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Mean absolute error (m²), its share of the mean truth, and R² of ``predicted`` against
    ``truth``."""
    mae = float(np.mean(np.abs(predicted - truth)))
    residual = float(np.sum((predicted - truth) ** 2))
    total = float(np.sum((truth - truth.mean()) ** 2))
    return {"mae_m2": mae, "relative_mae": mae / float(truth.mean()), "r2": 1.0 - residual / total if total else 0.0}


def fit(train: GainData, validation: GainData, out: str | Path, epochs: int = 12, batch_size: int = 256,
        learning_rate: float = 1e-3, seed: int = 0) -> dict[str, Any]:
    """Train a :class:`GainNet` on ``train``; write ``gain.pt`` (weights) and ``gain.json`` (what
    it was trained on and its errors on ``validation``, beside those of the A(f) estimate fitted
    by least squares onto the truth of ``train``) into ``out``; returns the ``gain.json`` record."""
    import torch

    torch.manual_seed(seed)
    net = _net()
    opt = torch.optim.Adam(net.parameters(), lr=learning_rate)
    w, s = torch.from_numpy(train.windows), torch.from_numpy(train.scalars)
    y = torch.from_numpy(np.log1p(train.revealed))
    generator = torch.Generator().manual_seed(seed)
    started = time.perf_counter()
    for _ in range(epochs):
        order = torch.randperm(len(y), generator=generator)
        for i in range(0, len(y), batch_size):
            idx = order[i:i + batch_size]
            loss = torch.nn.functional.mse_loss(net(w[idx], s[idx]), y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    seconds = time.perf_counter() - started
    predicted = predict(net, validation.windows, validation.scalars)
    slope, intercept = np.polyfit(train.estimate, train.revealed, 1)
    record = {
        "format": 1,
        "window_m": WINDOW_M,
        "side": SIDE,
        "train_clusters": len(train),
        "validation_clusters": len(validation),
        "epochs": epochs,
        "training_seconds": round(seconds, 1),
        "learned": errors(predicted, validation.revealed),
        "estimate_fitted": errors(slope * validation.estimate + intercept, validation.revealed),
        "estimate_fit": {"slope": float(slope), "intercept": float(intercept)},
        "mean_revealed_m2": float(validation.revealed.mean()),
    }
    save(net, record, out, "gain")
    return record


def predict(net: Any, windows: np.ndarray, scalars: np.ndarray) -> np.ndarray:
    """Predicted revealed areas (m², ≥ 0) of the clusters whose features are given."""
    import torch

    if len(windows) == 0:
        return np.zeros(0)
    with torch.no_grad():
        out = net(torch.from_numpy(windows), torch.from_numpy(scalars)).numpy()
    return np.maximum(np.expm1(out.astype(np.float64)), 0.0)


def load(folder: str | Path = SHIPPED) -> Any:
    """The :class:`GainNet` of ``folder``'s ``gain.pt`` (weights only: nothing is unpickled)."""
    return load_weights(_net(), folder, "gain")


def save(net: Any, record: dict[str, Any], out: str | Path, stem: str) -> None:
    """Write ``net``'s weights to ``out/STEM.pt`` and ``record`` to ``out/STEM.json``."""
    import torch

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), folder / f"{stem}.pt")
    (folder / f"{stem}.json").write_text(json.dumps(record, indent=2) + "\n")


def load_weights(net: Any, folder: str | Path, stem: str) -> Any:
    """``net`` with the weights of ``folder/STEM.pt`` (weights only: nothing is unpickled), in eval mode."""
    import torch

    net.load_state_dict(torch.load(Path(folder) / f"{stem}.pt", weights_only=True))
    net.eval()
    return net


class LearnedGainUtility(FrontierTeam):
    """Utility A/dⁿ (:class:`~frontier_gym.agents.FrontierTeam`, re-assigned every step) whose
    A(f) is the learned gain of each cluster of the team map (``folder``: a :func:`fit` output;
    default the shipped model). Reads only the belief."""

    def __init__(self, env: Any, n: float = 2.0, folder: str | Path = SHIPPED) -> None:
        super().__init__(env, n=n)
        self._net = load(folder)

    def gains(self) -> np.ndarray:
        """The learned gain (m²) of each cluster of the team map, in ``sim.frontier_clusters()``
        order."""
        windows, scalars, _ = cluster_features(self._env.sim)
        return predict(self._net, windows, scalars)

    def act(self, observation: Any = None) -> Any:
        return self._actions(self.gains().tolist())


class LearnedGainObservation(FrontierColumnObservation):
    """The learned gain as one more column of the frontier table, for a policy to read.

    Wraps a single-robot frontier_gym env whose observation is a ``Dict`` with ``frontiers``
    (the ``dict`` and ``channels_last`` formats): row ``k`` of ``frontiers`` gets, after its
    columns, the predicted area a visit to its cluster reveals, scaled as the table's own
    ``gain`` column is (÷ πR², R the lidar range) and clipped to that column's bounds; empty
    rows get 0. Rows are the table's clusters (``Simulator.frontier_rows``), so the column
    reads only the belief: a feature, not privileged. ``folder``: a :func:`fit` output
    (default the shipped model). Costs one forward pass over the table's rows per step.
    """

    def __init__(self, env: gym.Env, folder: str | Path = SHIPPED) -> None:
        super().__init__(env, GAIN_COLUMN)
        self._scale = 1.0 / (math.pi * self.lidar_range * self.lidar_range)
        self._net = load(folder)

    def gains(self) -> np.ndarray:
        """The learned gain (m²) of each row's cluster of the frontier table, in row order."""
        sim = self.sim
        rows = sim.frontier_rows(0)
        windows, scalars, _ = cluster_features(sim, 0, rows)
        return predict(self._net, windows, scalars)

    def values(self) -> np.ndarray:
        return self.gains() * self._scale
