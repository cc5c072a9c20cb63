"""A learned lookahead: the lookahead teacher's rollout scores, predicted from the belief.

The :class:`~frontier_gym.agents.LookaheadTeacher` beats every heuristic because it chooses the
order of the visits by trying them in copies of the true world, which no observation holds.
Most of what it learns there shows in the belief: a small frontier beside the robot that would
be left behind, a cluster among others that one trip would clear, a goal whose gain is large
but whose region is a dead end. This module distils it:

- :func:`collect` plays the teacher (candidates ranked by utility A/dⁿ with the learned gain of
  :mod:`frontier_gym.training.gain`) and records, at every decision, the :data:`FEATURES`
  numbers of each candidate (:func:`candidate_features`, belief only) and its rollout score;
- :func:`fit` trains a :class:`LookaheadNet` to score the candidates as their advantages over
  the utility's own choice rank them (a rollout's mean explored fraction minus the own
  choice's, in percentage points; listwise, see :func:`fit`) and reports, on validation decisions, how much of the teacher's lead its
  choices keep (``regret``: what a choice loses against the teacher's best);
- :class:`LearnedLookahead` is the student: the same decisions as the teacher
  (:class:`~frontier_gym.agents.CommittedUtility`), each taken by the network instead of
  rollouts; the ``learned_lookahead[:n=N,candidates=K]`` agent of ``frontier-gym eval`` and
  ``benchmark``. It reads only the belief and the frontier clusters.

Needs PyTorch (``pip install 'frontier-gym[sb3]'``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from frontier_gym.agents import CommittedUtility, LookaheadTeacher
from frontier_gym.training import gain as gain_model

#: Numbers per candidate, see :func:`candidate_features`.
FEATURES = 18
#: Temperature (percentage points) of the softmax over a decision's candidates in :func:`fit`.
TEMPERATURE = 0.5
#: Radius (m) within which other clusters count as a candidate's neighbours.
NEIGHBOUR_M = 3.0
#: Distances beyond this (m) count as far (the lidar range's order, twice).
WIDE_M = 16.0
#: The shipped learned lookahead (trained on office episodes and the ``buildings`` maps' train split).
SHIPPED = Path(__file__).resolve().parent.parent / "models" / "lookahead" / "office-buildings"
#: Episode seeds of the data (the gain model's data used the first thousand of each base; the
#: benchmark's test seeds, 2**63 and up, are never used).
TRAIN_SEED_BASE = gain_model.TRAIN_SEED_BASE + 1000
VALIDATION_SEED_BASE = gain_model.VALIDATION_SEED_BASE + 1000


def candidate_features(sim: Any, clusters: list[Any], order: list[int], gains: list[float], n: float) -> np.ndarray:
    """``float32 (len(order), FEATURES)``: what the belief says about each candidate of a
    decision (``order``: indices into ``clusters``, the utility's own choice first; ``gains``: A
    of every cluster). Per candidate: its rank, log gain, log distance, log utility against the
    best, its A(f), length and size, the turn to face it, its neighbours within
    :data:`NEIGHBOUR_M` (count, gain), the distance to its nearest other cluster and to the
    utility's own choice, its distance and gain against the nearest and the largest cluster;
    of the decision: the number of clusters, their total gain, the episode's step."""
    pose = sim.estimated_poses()[0]
    goals = np.array([c["goal"] for c in clusters], dtype=np.float64).reshape(len(clusters), 2)
    g = np.maximum(np.asarray(gains, dtype=np.float64), 0.0)
    d = np.maximum(np.hypot(goals[:, 0] - pose[0], goals[:, 1] - pose[1]), 1e-3)
    u = g / d**n
    u_max, g_max, d_min = float(u.max()), float(g.max()), float(d.min())
    between = np.hypot(goals[:, None, 0] - goals[None, :, 0], goals[:, None, 1] - goals[None, :, 1])
    np.fill_diagonal(between, np.inf)
    own = order[0]
    step = float(sim.info()["step"])
    rows = []
    for rank, j in enumerate(order):
        bearing = math.atan2(goals[j, 1] - pose[1], goals[j, 0] - pose[0]) - float(pose[2])
        turn = abs(math.atan2(math.sin(bearing), math.cos(bearing))) / math.pi
        near = between[j] <= NEIGHBOUR_M
        nearest_other = float(between[j].min()) if len(clusters) > 1 else 2.0 * WIDE_M
        rows.append([
            rank / max(len(order) - 1, 1),
            math.log1p(g[j]),
            math.log(d[j] + 0.1),
            math.log((u[j] + 1e-9) / (u_max + 1e-9)),
            math.log1p(float(clusters[j]["gain"])),
            math.log1p(float(clusters[j]["length"])),
            math.log1p(len(clusters[j]["cells"])),
            turn,
            math.log1p(float(near.sum())),
            math.log1p(float(g[near].sum())),
            math.log(min(nearest_other, WIDE_M) + 0.1),
            math.log(float(between[j, own]) + 0.1) if j != own else math.log(0.1),
            math.log(d[j] / d_min),
            g[j] / max(g_max, 1e-9),
            math.log1p(len(clusters)),
            math.log1p(float(g.sum())),
            math.log1p(step),
            1.0 if j == own else 0.0,
        ])
    return np.asarray(rows, dtype=np.float32).reshape(len(order), FEATURES)


@dataclass
class DecisionData:
    """The teacher's decisions: ``features (D, K, FEATURES)``, ``advantage (D, K)`` (each
    candidate's rollout mean explored fraction minus the own choice's, in percentage points),
    ``valid (D, K)`` (candidates a decision had; the rest are padding)."""

    features: np.ndarray
    advantage: np.ndarray
    valid: np.ndarray

    def __len__(self) -> int:
        return len(self.advantage)

    @staticmethod
    def concat(parts: list[DecisionData]) -> DecisionData:
        """One data set of the decisions of ``parts``, in order."""
        return gain_model.concatenated(parts)


def collect(scenario: str = "office", episodes: int = 20, seed_base: int = TRAIN_SEED_BASE, steps: int = 1000,
            candidates: int = 4, horizon: int = 200, n: float = 2.0, gain_folder: str | Path = gain_model.SHIPPED,
            **overrides: Any) -> DecisionData:
    """Play ``episodes`` episodes of the lookahead teacher on ``scenario`` (seeds ``seed_base +
    k``, at most ``steps`` steps; candidates ranked by utility A/dⁿ with the learned gain of
    ``gain_folder``) and record every decision's candidates and rollout scores."""
    import frontier_gym

    net = gain_model.load(gain_folder)
    features: list[np.ndarray] = []
    advantage: list[np.ndarray] = []
    valid: list[np.ndarray] = []

    def record(sim: Any, clusters: list[Any], order: list[int], gains: list[float], scores: list[float]) -> None:
        f = np.zeros((candidates, FEATURES), np.float32)
        a = np.zeros(candidates, np.float32)
        v = np.zeros(candidates, bool)
        f[: len(order)] = candidate_features(sim, clusters, order, gains, n)
        a[: len(order)] = [100.0 * (s - scores[0]) / horizon for s in scores]
        v[: len(order)] = True
        features.append(f)
        advantage.append(a)
        valid.append(v)

    env = frontier_gym.make(scenario, **{**overrides, "episode": {**overrides.get("episode", {}), "max_steps": steps}})
    for k in range(episodes):
        env.reset(seed=seed_base + k)
        teacher = LookaheadTeacher(env, n=n, candidates=candidates, horizon=horizon, gains=learned_gains(net))
        teacher.on_decision = record
        while True:
            _, _, terminated, truncated, _ = env.step(teacher.act())
            if terminated or truncated:
                break
    env.close()
    if not advantage:
        raise ValueError(f"no decision in {episodes} episode(s) of {scenario!r}")
    return DecisionData(np.stack(features), np.stack(advantage), np.stack(valid))


def learned_gains(net: Any) -> Callable[[Any], list[float]]:
    """The learned gain of every cluster of a simulator's team map, by ``net`` (a
    :func:`frontier_gym.training.gain.load`): the ``gains`` of a
    :class:`~frontier_gym.agents.CommittedUtility`."""

    def gains(sim: Any) -> list[float]:
        windows, scalars, _ = gain_model.cluster_features(sim)
        return [float(v) for v in gain_model.predict(net, windows, scalars)]

    return gains


def _net() -> Any:
    import torch
    from torch import nn

    class LookaheadNet(nn.Module):
        """Two hidden layers over a candidate's numbers: its predicted advantage over the
        utility's own choice (percentage points of mean explored fraction over the teacher's
        horizon), up to a constant of the decision."""

        def __init__(self) -> None:
            super().__init__()
            self.mlp = nn.Sequential(nn.Linear(FEATURES, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, 1))
            # The training features' mean and spread, saved with the weights.
            self.mean: torch.Tensor
            self.scale: torch.Tensor
            self.register_buffer("mean", torch.zeros(FEATURES))
            self.register_buffer("scale", torch.ones(FEATURES))

        def forward(self, features: torch.Tensor) -> torch.Tensor:
            return self.mlp((features - self.mean) / self.scale).squeeze(-1)

    return LookaheadNet()


def predict(net: Any, features: np.ndarray) -> np.ndarray:
    """Predicted advantages of candidates whose features are given (any leading shape)."""
    import torch

    with torch.no_grad():
        return net(torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))).numpy().astype(np.float64)


def choices(predicted: np.ndarray, valid: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Per decision, the candidate chosen from ``predicted`` advantages: the best valid one if it
    is more than ``margin`` points ahead of the own choice (candidate 0), else the own choice."""
    scored = np.where(valid, predicted - predicted[:, :1], -np.inf)
    best = np.argmax(scored, axis=1)
    return np.where(scored[np.arange(len(best)), best] > margin, best, 0)


def regret(data: DecisionData, chosen: np.ndarray) -> float:
    """Mean over decisions of what ``chosen`` loses against the teacher's best candidate
    (percentage points of mean explored fraction over the horizon)."""
    best = np.where(data.valid, data.advantage, -np.inf).max(axis=1)
    return float(np.mean(best - data.advantage[np.arange(len(chosen)), chosen]))


def fit(train: DecisionData, validation: DecisionData, out: str | Path, epochs: int = 60, learning_rate: float = 1e-3,
        weight_decay: float = 1e-2, seed: int = 0) -> dict[str, Any]:
    """Train a :class:`LookaheadNet` on ``train``: per decision, the softmax of the candidates'
    predicted advantages against the softmax of their rollout advantages, both at
    :data:`TEMPERATURE` points (a listwise cross-entropy: the choice among a decision's
    candidates is what counts, not each advantage's value, which the rollouts measure with
    much noise). Writes ``lookahead.pt`` and ``lookahead.json`` (its regret on ``validation``
    beside the utility's own choices' and the teacher's agreement) into ``out``; returns the
    record."""
    import torch

    torch.manual_seed(seed)
    net = _net()
    rows = train.features[train.valid]
    net.mean.copy_(torch.from_numpy(rows.mean(axis=0)))
    net.scale.copy_(torch.from_numpy(np.maximum(rows.std(axis=0), 1e-3)))
    opt = torch.optim.Adam(net.parameters(), lr=learning_rate, weight_decay=weight_decay)
    x, valid = torch.from_numpy(train.features), torch.from_numpy(train.valid)
    padding = torch.tensor(-1e9)
    target = torch.softmax(torch.where(valid, torch.from_numpy(train.advantage) / TEMPERATURE, padding), dim=1)
    generator = torch.Generator().manual_seed(seed)
    started = time.perf_counter()
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=generator)
        for i in range(0, len(x), 64):
            idx = order[i:i + 64]
            logits = torch.where(valid[idx], net(x[idx]) / TEMPERATURE, padding)
            loss = -(target[idx] * torch.log_softmax(logits, dim=1)).sum(dim=1).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    seconds = time.perf_counter() - started
    net.eval()
    predicted = predict(net, validation.features)
    chosen = choices(predicted, validation.valid)
    best = np.argmax(np.where(validation.valid, validation.advantage, -np.inf), axis=1)
    record = {
        "format": 1,
        "features": FEATURES,
        "temperature": TEMPERATURE,
        "train_decisions": len(train),
        "validation_decisions": len(validation),
        "epochs": epochs,
        "training_seconds": round(seconds, 1),
        "validation": {
            "regret_learned": regret(validation, chosen),
            "regret_utility": regret(validation, np.zeros(len(validation), int)),
            "teacher_overrules": float(np.mean(best != 0)),
            "learned_overrules": float(np.mean(chosen != 0)),
            "agreement_with_teacher": float(np.mean(chosen == best)),
        },
    }
    gain_model.save(net, record, out, "lookahead")
    return record


def load(folder: str | Path = SHIPPED) -> Any:
    """The :class:`LookaheadNet` of ``folder``'s ``lookahead.pt`` (weights only: nothing is unpickled)."""
    return gain_model.load_weights(_net(), folder, "lookahead")


class LearnedLookahead(CommittedUtility):
    """The student of the lookahead teacher (one robot): utility A/dⁿ with the learned gain that
    commits to a goal until its frontier goes away (:class:`~frontier_gym.agents.CommittedUtility`),
    choosing at each decision among its ``candidates`` best clusters the one a
    :class:`LookaheadNet` (``folder``: a :func:`fit` output, default the shipped model) predicts
    the teacher's rollouts would score highest; the utility's own choice unless another is
    predicted more than ``margin`` points ahead. Reads only the belief: no rollouts, no truth.
    ``gain_folder``: the learned gain (default the one the student was trained with, the
    ``gain.pt`` of ``folder``, else the shipped learned gain)."""

    def __init__(self, env: gym.Env, n: float = 2.0, candidates: int = 4, margin: float = 0.0,
                 folder: str | Path = SHIPPED, gain_folder: str | Path | None = None) -> None:
        if not (math.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin must be a finite number ≥ 0 (percentage points), got {margin!r}")
        if gain_folder is None:
            # Its features hold the gain it was trained with: a newer gain model would shift them.
            gain_folder = folder if (Path(folder) / "gain.pt").is_file() else gain_model.SHIPPED
        super().__init__(env, n=n, candidates=candidates, gains=learned_gains(gain_model.load(gain_folder)))
        self.margin = float(margin)
        self._net = load(folder)

    def choose(self, sim: Any, clusters: list[Any], order: list[int], gains: list[float]) -> int:
        features = candidate_features(sim, clusters, order, gains, self.n)
        chosen = choices(predict(self._net, features[None]), np.ones((1, len(order)), bool), self.margin)
        return order[int(chosen[0])]
