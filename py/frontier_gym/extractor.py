"""A stable-baselines3 features extractor made for this observation.

``MultiInputPolicy`` gives each image key a NatureCNN (three convolutions sized for 84-pixel
Atari frames, a 512-unit linear layer) and flattens the frontier table: most of PPO's time goes
into those two CNNs, and the table's rows are read position by position, although they are a
set. :class:`ExplorationExtractor` instead has

- one small strided CNN per map (``map``, ``global_map``): 16 and 32 channels, three
  stride-2 convolutions and an average pool to 4 × 4 cells, so its cost is a small fraction of
  NatureCNN's at 64 pixels;
- a permutation-invariant encoder of the frontier table (Deep Sets): the same MLP on every row,
  then the masked mean and max over the valid rows (column 0 of a row says whether it is one),
  so a cluster means the same in any row and empty rows count for nothing;
- a linear layer over ``state``.

Use it with ``policy_kwargs=dict(features_extractor_class=ExplorationExtractor)``; ``frontier-gym
train`` does by default.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


def _map_encoder(channels: int, side: int, out: int) -> nn.Module:
    if side < 8:
        raise ValueError(f"map images must be at least 8 pixels wide for the extractor's CNN, got {side}")
    return nn.Sequential(
        nn.Conv2d(channels, 16, kernel_size=5, stride=2, padding=2),
        nn.ReLU(),
        nn.Conv2d(16, 32, kernel_size=3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv2d(32, 32, kernel_size=3, stride=2, padding=1),
        nn.ReLU(),
        nn.AdaptiveAvgPool2d(4),
        nn.Flatten(),
        nn.Linear(32 * 4 * 4, out),
        nn.ReLU(),
    )


class FrontierSetEncoder(nn.Module):
    """Deep Sets over the frontier table ``(batch, K, F)``: a shared row MLP, then the mean and
    the max over the rows whose column 0 (``valid``) is set; a table without valid rows gives
    zeros."""

    def __init__(self, columns: int, hidden: int = 64) -> None:
        super().__init__()
        self.row = nn.Sequential(nn.Linear(columns, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.out_dim = 2 * hidden

    def forward(self, table: torch.Tensor) -> torch.Tensor:
        valid = (table[..., :1] > 0.5).to(table.dtype)  # (B, K, 1)
        rows = self.row(table) * valid
        count = valid.sum(dim=1).clamp(min=1.0)
        mean = rows.sum(dim=1) / count
        # Invalid rows get -inf before the max; a table with no valid row takes 0.
        masked = rows.masked_fill(valid == 0, float("-inf")).amax(dim=1)
        maximum = torch.where(torch.isfinite(masked), masked, torch.zeros_like(masked))
        return torch.cat([mean, maximum], dim=1)


class ExplorationExtractor(BaseFeaturesExtractor):
    """Features of the ``Dict`` observation (``map``, ``global_map``, ``frontiers``, ``state``,
    channels first) for SB3 policies: small CNNs, a set encoder, a state layer (see the module
    docstring). ``map_features`` per image, ``features_dim`` in total."""

    def __init__(self, observation_space: gym.spaces.Dict, map_features: int = 128, features_dim: int = 256) -> None:
        super().__init__(observation_space, features_dim)
        spaces = observation_space.spaces
        missing = {"map", "global_map", "frontiers", "state"} - set(spaces)
        if missing:
            raise ValueError(
                f"ExplorationExtractor reads map, global_map, frontiers and state (channels first); "
                f"the observation lacks {sorted(missing)}"
            )
        self.maps = nn.ModuleDict(
            {key: _map_encoder(spaces[key].shape[0], spaces[key].shape[-1], map_features) for key in ("map", "global_map")}
        )
        self.frontiers = FrontierSetEncoder(spaces["frontiers"].shape[-1])
        state_dim = int(spaces["state"].shape[0])
        self.state = nn.Sequential(nn.Linear(state_dim, 32), nn.ReLU())
        total = 2 * map_features + self.frontiers.out_dim + 32
        self.head = nn.Sequential(nn.Linear(total, features_dim), nn.ReLU())

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        # SB3 has already scaled uint8 images to [0, 1] (normalize_images).
        parts = [self.maps[key](observations[key].float()) for key in ("map", "global_map")]
        parts.append(self.frontiers(observations["frontiers"].float()))
        parts.append(self.state(observations["state"].float()))
        return self.head(torch.cat(parts, dim=1))


def default_policy_kwargs() -> dict[str, Any]:
    """What ``frontier-gym train`` gives the policy: this extractor."""
    return {"features_extractor_class": ExplorationExtractor}
