"""A MaskablePPO policy for the ``frontier`` action mode whose logits are scores of the rows.

In the ``frontier`` mode an action names a row of the frontier table. ``MultiInputPolicy``
maps the features of the whole observation to the K logits through a linear layer, so "take
the row marked as chosen last", "take the row of largest gain for its distance" or "take the
row of the shortest path" must be learned once for every row position, from the states where
that position happened to hold the row to take. :class:`FrontierRowPolicy` scores every row with the same weights instead, the way the
baselines score clusters: row ``i``'s logit is an MLP of row ``i``'s encoding and a context
shared by all rows (the mean and max of the valid rows' encodings and the robot's state). A
cluster gets the same score in whichever row it sits, and what is learned about one row holds
for all of them. The value head reads the same context and, by default, a small CNN of each
map (:class:`~frontier_gym.training.extractor.MapEncoder`): the return to come depends on what is still
unknown, which the table alone does not show.

Use it with ``MaskablePPO(FrontierRowPolicy, env)``, or ``frontier-gym train --policy
frontier-rows``; ``train.json`` records it by name and ``eval`` rebuilds it from there. It pairs
well with ``observation.previous_goal = true``: the column marking the row chosen last is one
more number per row, scored like the others.
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import torch

from frontier_gym.core.extras import missing_extra
from frontier_gym.core.spec import shown

try:
    from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer
    from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy
except ImportError as e:
    raise missing_extra("FrontierRowPolicy (MaskablePPO)", e) from e
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from frontier_gym.training.extractor import MapEncoder, PooledMapsMixin, encode_rows

__all__ = ["FrontierRowExtractor", "FrontierRowPolicy", "MaskablePooledMapsRolloutBuffer", "RowScoringHead"]


class FrontierRowExtractor(BaseFeaturesExtractor):
    """The ``Dict`` observation → one flat tensor laid out as ``[row encodings (K × row_dim) |
    context (context_dim) | maps (maps_dim)]``.

    Row encodings: one MLP on every row of ``frontiers``, zero for rows whose ``valid`` column
    is 0. Context: the mean and the max of the valid rows' encodings and a linear layer of
    ``state``. Maps: with ``value_maps``, a :class:`~frontier_gym.training.extractor.MapEncoder` of
    ``map`` and of ``global_map`` (``map_features`` each), read by the value head only.
    ``image_scale`` multiplies the pixels (1/255 for the raw uint8 maps, with
    ``normalize_images=False``, what :class:`FrontierRowPolicy` sets)."""

    def __init__(
        self,
        observation_space: gym.spaces.Dict,
        row_hidden: int = 64,
        map_features: int = 64,
        value_maps: bool = True,
        image_scale: float = 1.0 / 255.0,
    ) -> None:
        spaces = cast("dict[str, gym.spaces.Box]", observation_space.spaces)  # the keys read are Boxes
        needed = {"frontiers", "state"} | ({"map", "global_map"} if value_maps else set())
        missing = needed - set(spaces)
        if missing:
            raise ValueError(
                f"FrontierRowExtractor reads {', '.join(sorted(needed))} (channels first); the observation lacks "
                f"{sorted(missing)}"
            )
        if int(row_hidden) < 1 or int(map_features) < 1:
            raise ValueError(f"row_hidden and map_features must be at least 1, got {row_hidden} and {map_features}")
        rows, columns = (int(n) for n in spaces["frontiers"].shape)
        state_dim = int(spaces["state"].shape[0])
        self.rows, self.row_dim = rows, int(row_hidden)
        self.context_dim = 2 * self.row_dim + 32
        self.maps_dim = 2 * int(map_features) if value_maps else 0
        super().__init__(observation_space, rows * self.row_dim + self.context_dim + self.maps_dim)
        self.row = nn.Sequential(
            nn.Linear(columns, self.row_dim), nn.ReLU(), nn.Linear(self.row_dim, self.row_dim), nn.ReLU()
        )
        self.state = nn.Sequential(nn.Linear(state_dim, 32), nn.ReLU())
        self.maps = nn.ModuleDict(
            {
                key: MapEncoder(spaces[key].shape[0], spaces[key].shape[-1], int(map_features), image_scale)
                for key in (("map", "global_map") if value_maps else ())
            }
        )

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        rows, _, mean, top = encode_rows(self.row, observations["frontiers"].float())
        parts = [rows.flatten(start_dim=1), mean, top, self.state(observations["state"].float())]
        parts += [self.maps[key](observations[key].float()) for key in self.maps]
        return torch.cat(parts, dim=1)


class RowScoringHead(nn.Module):
    """The policy's ``mlp_extractor``: the features of :class:`FrontierRowExtractor` → (one
    score per row, the value head's latent). The scores are the action logits themselves."""

    def __init__(self, extractor: FrontierRowExtractor, hidden: int = 64) -> None:
        super().__init__()
        self.rows, self.row_dim, self.context_dim = extractor.rows, extractor.row_dim, extractor.context_dim
        self.latent_dim_pi = self.rows
        self.latent_dim_vf = int(hidden)
        self.score_hidden = nn.Sequential(nn.Linear(self.row_dim + self.context_dim, hidden), nn.ReLU())
        self.score_out = nn.Linear(hidden, 1)
        self.value = nn.Sequential(nn.Linear(self.context_dim + extractor.maps_dim, hidden), nn.ReLU())

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        split = self.rows * self.row_dim
        rows = features[:, :split].reshape(-1, self.rows, self.row_dim)
        context = features[:, split : split + self.context_dim]
        both = torch.cat([rows, context.unsqueeze(1).expand(-1, self.rows, -1)], dim=2)
        return self.score_out(self.score_hidden(both)).squeeze(-1)

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.value(features[:, self.rows * self.row_dim :])


class FrontierRowPolicy(MaskableMultiInputActorCriticPolicy):
    """MaskablePPO's actor-critic with per-row action scores (see the module docstring).

    Takes MaskablePPO's policy arguments; ``features_extractor_kwargs`` go to
    :class:`FrontierRowExtractor` (``row_hidden``, ``map_features``, ``value_maps``,
    ``image_scale``, which scales the pixels: SB3's own division, ``normalize_images=True``, is
    refused). The head is :class:`RowScoringHead` with ReLU layers, so ``net_arch`` and
    ``activation_fn`` are refused rather than ignored. The action space must be ``Discrete(K)``
    with K the rows of ``frontiers``: the ``frontier`` action mode."""

    def __init__(self, observation_space: gym.spaces.Dict, action_space: gym.spaces.Space, lr_schedule: Any,
                 **kwargs: Any) -> None:
        table = cast("gym.spaces.Box | None", observation_space.spaces.get("frontiers")) if isinstance(observation_space, gym.spaces.Dict) else None
        if table is None or not isinstance(action_space, gym.spaces.Discrete) or int(action_space.n) != table.shape[0]:
            raise ValueError(
                "FrontierRowPolicy scores the rows of the frontier table: it needs a Dict observation with "
                f"'frontiers' and a Discrete action naming one of its rows (the 'frontier' action mode), got "
                f"{action_space} for {observation_space}"
            )
        extractor = kwargs.pop("features_extractor_class", FrontierRowExtractor)
        if extractor is not FrontierRowExtractor:
            raise ValueError(f"FrontierRowPolicy's features extractor is FrontierRowExtractor, got {shown(extractor)}")
        given = sorted(k for k in ("net_arch", "activation_fn") if kwargs.get(k) is not None)
        if given:
            raise ValueError(f"FrontierRowPolicy has its own head (RowScoringHead, ReLU): {', '.join(given)} cannot be set")
        if kwargs.get("normalize_images"):
            raise ValueError(
                "FrontierRowPolicy scales the pixels itself (features_extractor_kwargs image_scale, default 1/255): "
                "normalize_images must be False"
            )
        kwargs["normalize_images"] = False
        super().__init__(observation_space, action_space, lr_schedule, features_extractor_class=extractor, **kwargs)

    def _build_mlp_extractor(self) -> None:
        extractor = self.features_extractor
        assert isinstance(extractor, FrontierRowExtractor)  # __init__ allows no other
        self.mlp_extractor = RowScoringHead(extractor)  # type: ignore[assignment]

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        # The head's scores are the logits: no linear map from the latent to the actions.
        self.action_net = nn.Identity()
        # Near-equal scores at the start (as SB3's gain of 0.01 on action_net gives).
        head = self.mlp_extractor
        assert isinstance(head, RowScoringHead)
        if self.ortho_init:
            nn.init.orthogonal_(head.score_out.weight, gain=0.01)
            nn.init.zeros_(head.score_out.bias)
        # SB3 types optimizer_class as type[Optimizer], whose __init__ has no lr (the optimizers' have).
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]


class MaskablePooledMapsRolloutBuffer(PooledMapsMixin, MaskableDictRolloutBuffer):  # type: ignore[misc]  # SB3 narrows its buffers' attribute types
    """sb3-contrib's ``MaskableDictRolloutBuffer`` handing the updates the map images as
    16 × 16 block means (:class:`~frontier_gym.training.extractor.PooledMapsMixin`), for MaskablePPO."""
