"""The RLModule that reads the exploration ``Dict`` observation: map encoders, a per-row frontier
MLP with masked logits in the ``frontier`` action mode, and the value head."""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.apis.value_function_api import ValueFunctionAPI
from ray.rllib.core.rl_module.torch import TorchRLModule
from torch import nn

from frontier_gym.core.spec import shown

# Logit of a masked row: finite, so that a softmax over a fully masked row stays defined.
MASKED_LOGIT = -1e9

def _conv_encoder(channels: int, out: int) -> nn.Module:
    # Strided convolutions then a fixed 4 x 4 pooling: any map side >= 8 gives the same width.
    return nn.Sequential(
        nn.Conv2d(channels, 16, 5, stride=2, padding=2),
        nn.ReLU(),
        nn.Conv2d(16, 32, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv2d(32, 32, 3, stride=2, padding=1),
        nn.ReLU(),
        nn.AdaptiveAvgPool2d(4),
        nn.Flatten(),
        nn.Linear(32 * 16, out),
        nn.ReLU(),
    )


def _mlp(sizes: list[int]) -> nn.Module:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


OBS_KEYS = ("map", "global_map", "frontiers", "state")


class ExploreRLModule(TorchRLModule, ValueFunctionAPI):
    """PPO's policy and value function for the exploration ``Dict`` observation.

    Encoders: a CNN each over ``map`` and ``global_map`` (uint8, channels first, scaled to
    [0, 1]), an MLP over every row of ``frontiers`` (mean- and max-pooled over the valid rows),
    an MLP over ``state``; their features are joined by a two-layer trunk shared by the policy
    and value heads. In the ``frontier`` action mode (``model_config["action_mode"]``) the
    logit of row k comes from row k's features and the trunk, and rows that hold no cluster
    get the logit :data:`MASKED_LOGIT` (a world with no valid row keeps all rows: its action is
    ignored, it is waiting for its reset). Other modes: a linear head over the trunk.

    ``model_config``: ``action_mode`` (default ``"velocity"``), ``hidden`` (trunk width, 256),
    ``image_features`` (128), ``frontier_features`` (64).
    """

    def setup(self) -> None:
        space = self.observation_space
        if not isinstance(space, gym.spaces.Dict) or any(k not in space.spaces for k in OBS_KEYS):
            raise ValueError(f"ExploreRLModule reads a Dict observation with keys {', '.join(OBS_KEYS)}, got {space}")
        boxes = cast("dict[str, gym.spaces.Box]", space.spaces)  # the four keys are Boxes
        cfg = dict(self.model_config or {})
        self.action_mode = str(cfg.get("action_mode", "velocity"))
        hidden = int(cfg.get("hidden", 256))
        img = int(cfg.get("image_features", 128))
        row = int(cfg.get("frontier_features", 64))
        for key in ("map", "global_map"):
            if min(boxes[key].shape[1:]) < 8:
                raise ValueError(f"observation {shown(key)} of shape {space[key].shape} is too small for the CNN: use a side of at least 8")
        self.map_encoder = _conv_encoder(boxes["map"].shape[0], img)
        self.global_encoder = _conv_encoder(boxes["global_map"].shape[0], img)
        rows, columns = boxes["frontiers"].shape
        self.frontier_encoder = _mlp([columns, row, row])
        self.state_encoder = _mlp([boxes["state"].shape[0], 32])
        self.trunk = _mlp([2 * img + 2 * row + 32, hidden, hidden])
        self.value_head = nn.Linear(hidden, 1)
        if self.action_mode == "frontier":
            if not isinstance(self.action_space, gym.spaces.Discrete) or self.action_space.n != rows:
                raise ValueError(
                    f"frontier action mode: the action space must be Discrete({rows}) (one action per frontier row), "
                    f"got {self.action_space}"
                )
            self.row_head = nn.Sequential(nn.Linear(row + hidden, row), nn.ReLU(), nn.Linear(row, 1))
        else:
            if isinstance(self.action_space, gym.spaces.Discrete):
                outputs = int(self.action_space.n)
            elif isinstance(self.action_space, gym.spaces.Box):
                outputs = 2 * int(np.prod(self.action_space.shape))  # mean and log std
            else:
                raise ValueError(f"ExploreRLModule supports Discrete and Box actions, got {self.action_space}")
            self.action_head = nn.Linear(hidden, outputs)

    # -- encoders ------------------------------------------------------------------------------

    @staticmethod
    def action_mask_of(obs: dict[str, Any]) -> Any:
        """bool ``(B, K)``: the frontier rows that hold a cluster (``obs["action_mask"]`` when a
        wrapper provides it, else the ``valid`` column of the frontier table)."""
        if "action_mask" in obs:
            return torch.as_tensor(obs["action_mask"]) > 0.5
        return torch.as_tensor(obs["frontiers"])[..., 0] > 0.5

    def _features(self, obs: dict[str, Any]) -> tuple[Any, Any, Any]:
        frontiers = torch.as_tensor(obs["frontiers"], dtype=torch.float32)
        valid = self.action_mask_of(obs)
        rows = self.frontier_encoder(frontiers)  # (B, K, row)
        w = valid.unsqueeze(-1).float()
        count = w.sum(1).clamp(min=1.0)
        mean = (rows * w).sum(1) / count
        peak = torch.where(valid.unsqueeze(-1), rows, torch.zeros_like(rows)).amax(1)
        parts = [
            self.map_encoder(torch.as_tensor(obs["map"]).float() / 255.0),
            self.global_encoder(torch.as_tensor(obs["global_map"]).float() / 255.0),
            mean,
            peak,
            self.state_encoder(torch.as_tensor(obs["state"], dtype=torch.float32)),
        ]
        return self.trunk(torch.cat(parts, dim=-1)), rows, valid

    def _logits(self, obs: dict[str, Any]) -> tuple[Any, Any]:
        embedding, rows, valid = self._features(obs)
        if self.action_mode != "frontier":
            return self.action_head(embedding), embedding
        context = embedding.unsqueeze(1).expand(-1, rows.shape[1], -1)
        logits = self.row_head(torch.cat([rows, context], dim=-1)).squeeze(-1)
        # A world with no valid row (episode over, reset next step) keeps all rows.
        keep = valid | ~valid.any(-1, keepdim=True)
        return torch.where(keep, logits, torch.full_like(logits, MASKED_LOGIT)), embedding

    # -- RLModule API --------------------------------------------------------------------------

    def _forward(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        logits, _ = self._logits(batch[Columns.OBS])
        return {Columns.ACTION_DIST_INPUTS: logits}

    def _forward_train(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        logits, embedding = self._logits(batch[Columns.OBS])
        return {Columns.ACTION_DIST_INPUTS: logits, Columns.EMBEDDINGS: embedding}

    def compute_values(self, batch: dict[str, Any], embeddings: Any = None) -> Any:
        if embeddings is None:
            embeddings, _, _ = self._features(batch[Columns.OBS])
        return self.value_head(embeddings).squeeze(-1)
