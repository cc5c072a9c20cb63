"""A stable-baselines3 features extractor made for this observation.

``MultiInputPolicy`` gives each image key a NatureCNN (three convolutions sized for 84-pixel
Atari frames, a 512-unit linear layer) and flattens the frontier table: most of PPO's time goes
into those two CNNs, and the table's rows are read position by position, although they are a
set. :class:`ExplorationExtractor` instead has

- one small CNN per map (``map``, ``global_map``, :class:`MapEncoder`): block means down to
  16 × 16 cells (at the default 64-pixel crop of 0.25 m, 1 m blocks), a convolution over 4 × 4
  patches of them and a linear layer;
- a permutation-invariant encoder of the frontier table (Deep Sets): the same MLP on every row,
  then the masked mean and max over the valid rows (column 0 of a row says whether it is one),
  so a cluster means the same in any row and empty rows count for nothing;
- that MLP's encoding of each row, projected to ``row_features`` numbers, in row order (zeros
  for empty rows): in the ``frontier`` action mode an action names a row, and a policy can only
  score row ``i`` from features that still say which row is which (pooling alone forgets it);
- a linear layer over ``state`` (or, with ``state_features=0``, the state itself).

Use it with ``policy_kwargs=default_policy_kwargs()``; ``frontier-gym train`` does by default,
with :class:`PooledMapsRolloutBuffer` (the maps stored as the block means the encoders read) and
:class:`SingleThreadRollouts`.
"""

from __future__ import annotations

import math
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.buffers import DictRolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.nn import functional as F


def pooling_matrix(side: int, cells: int) -> torch.Tensor:
    """``(side, cells)``: column ``i`` averages the pixels ``[⌊i·side/cells⌋, ⌈(i+1)·side/cells⌉)``,
    the bins of adaptive average pooling (exact block means when ``cells`` divides ``side``)."""
    m = torch.zeros(side, cells)
    for i in range(cells):
        lo, hi = (i * side) // cells, -(-((i + 1) * side) // cells)
        m[lo:hi, i] = 1.0 / (hi - lo)
    return m


def block_means(images: torch.Tensor, pool: torch.Tensor) -> torch.Tensor:
    """Images ``(..., S, S)`` → their block means ``(..., cells, cells)`` by the two products with
    ``pool`` (:func:`pooling_matrix`, ``(S, cells)``)."""
    return torch.matmul(pool.T, torch.matmul(images, pool))


class MapEncoder(nn.Module):
    """One map image ``(batch, C, S, S)``, times ``scale``, → ``out`` features: block means down to
    ``POOLED × POOLED`` cells, a convolution of 4 × 4-cell patches (64 channels, stride 4: a 4 × 4
    grid of patch features) and a linear layer.

    The channels are fractions of each pixel's cells (free, occupied, unknown, frontier,
    robots), so a block mean is exactly what a coarser crop would hold: a wall or a frontier
    thinner than a block stays visible as a partial fraction. The pooling is two matrix
    products with a fixed matrix, the cheapest way to shrink an image on a CPU (pooling kernels
    and the weight gradients of a convolution over 64 × 64 pixels cost far more); one layer
    over the patches keeps the number of operations per call, which dominates the small
    batches of rollouts, low."""

    POOLED = 16
    PATCH = POOLED // 4

    def __init__(self, channels: int, side: int, out: int, scale: float = 1.0) -> None:
        super().__init__()
        if side < 8:
            raise ValueError(f"map images must be at least 8 pixels wide for the extractor's CNN, got {side}")
        self.scale = float(scale)
        # The pixel scale (1/255 for raw uint8 values) rides in the pooling matrix: free.
        self.register_buffer("pool", pooling_matrix(side, self.POOLED) * math.sqrt(scale), persistent=False)
        # The layers as a Sequential (their parameter names are those of saved weights); forward
        # computes the convolution as a matrix product with the same weights.
        self.net = nn.Sequential(
            nn.Conv2d(channels, 64, kernel_size=self.PATCH, stride=self.PATCH),
            nn.ReLU(),
            nn.Flatten(),
            nn.Linear(64 * 4 * 4, out),
            nn.ReLU(),
        )

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        conv, linear = cast(nn.Conv2d, self.net[0]), cast(nn.Linear, self.net[3])
        weight = conv.weight.flatten(start_dim=1)
        pool = cast(torch.Tensor, self.pool)
        if image.shape[-1] == self.POOLED:
            # Block means already (a PooledMapsRolloutBuffer's, or a 16-pixel crop): only the scale.
            pooled, weight = image, weight * self.scale
        else:
            pooled = block_means(image, pool)
        b, c = pooled.shape[:2]
        # The convolution (kernel = stride: disjoint patches) as one matrix product over the
        # patches, cheaper than a convolution call on these small batches; same weights.
        patches = pooled.reshape(b, c, 4, self.PATCH, 4, self.PATCH).permute(0, 2, 4, 1, 3, 5)
        features = torch.relu(F.linear(patches.reshape(b, 16, -1), weight, conv.bias))
        return torch.relu(linear(features.transpose(1, 2).reshape(b, -1)))


def encode_rows(row: nn.Module, table: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """The frontier table ``(batch, K, F)`` through the row MLP ``row`` (ReLU outputs): each
    row's encoding (zero for rows whose column 0, ``valid``, is not set), the ``valid`` column
    ``(batch, K, 1)``, and the mean and the max over the valid rows (zeros without any)."""
    valid = (table[..., :1] > 0.5).to(table.dtype)
    rows = row(table) * valid
    mean = rows.sum(dim=1) / valid.sum(dim=1).clamp(min=1.0)
    # Row encodings are ReLU outputs, >= 0: the zeroed invalid rows never raise the max, and a
    # table without valid rows gives 0.
    return rows, valid, mean, rows.amax(dim=1)


class FrontierSetEncoder(nn.Module):
    """Deep Sets over the frontier table ``(batch, K, F)``: a shared row MLP, then the mean and
    the max over the rows whose column 0 (``valid``) is set (a table without valid rows gives
    zeros), followed by each row's encoding projected to ``row_features`` in row order (0: none)."""

    def __init__(self, columns: int, rows: int, hidden: int = 64, row_features: int = 16) -> None:
        super().__init__()
        self.row = nn.Sequential(nn.Linear(columns, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.per_row = nn.Linear(hidden, row_features) if row_features > 0 else None
        self.out_dim = 2 * hidden + rows * row_features

    def forward(self, table: torch.Tensor) -> torch.Tensor:
        rows, valid, mean, top = encode_rows(self.row, table)
        parts = [mean, top]
        if self.per_row is not None:
            parts.append((self.per_row(rows) * valid).flatten(start_dim=1))
        return torch.cat(parts, dim=1)


class ExplorationExtractor(BaseFeaturesExtractor):
    """Features of the ``Dict`` observation (``map``, ``global_map``, ``frontiers``, ``state``,
    channels first) for SB3 policies: small CNNs, a set encoder, a state layer (see the module
    docstring). ``map_features`` per image, ``row_features`` per frontier row in row order,
    ``state_features`` for the state (0: the state itself), ``features_dim`` in total. Map
    images may also come as their 16 × 16 block means (:class:`PooledMapsRolloutBuffer`).
    ``image_scale`` multiplies the map pixels: 1 for images SB3 has already divided by 255 (its
    default, ``normalize_images=True``), 1/255 with ``normalize_images=False``, which saves
    SB3's division of every batch (what :func:`default_policy_kwargs` gives)."""

    def __init__(
        self,
        observation_space: gym.spaces.Dict,
        map_features: int = 128,
        features_dim: int = 256,
        row_features: int = 16,
        image_scale: float = 1.0,
        state_features: int = 32,
    ) -> None:
        super().__init__(observation_space, features_dim)
        spaces = cast("dict[str, gym.spaces.Box]", observation_space.spaces)  # the keys read are Boxes
        missing = {"map", "global_map", "frontiers", "state"} - set(spaces)
        if missing:
            raise ValueError(
                f"ExplorationExtractor reads map, global_map, frontiers and state (channels first); "
                f"the observation lacks {sorted(missing)}"
            )
        self.maps = nn.ModuleDict(
            {
                key: MapEncoder(spaces[key].shape[0], spaces[key].shape[-1], map_features, image_scale)
                for key in ("map", "global_map")
            }
        )
        k, columns = spaces["frontiers"].shape
        self.frontiers = FrontierSetEncoder(int(columns), int(k), row_features=row_features)
        state_dim = int(spaces["state"].shape[0])
        if int(state_features) < 0:
            raise ValueError(f"state_features must be at least 0 (0: the state as it is), got {state_features}")
        # state_features = 0: the few state numbers go to the head as they are.
        self.state = nn.Sequential(nn.Linear(state_dim, state_features), nn.ReLU()) if state_features else nn.Identity()
        total = 2 * map_features + self.frontiers.out_dim + (int(state_features) or state_dim)
        self.head = nn.Sequential(nn.Linear(total, features_dim), nn.ReLU())

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = [self.maps[key](observations[key].float()) for key in ("map", "global_map")]
        parts.append(self.frontiers(observations["frontiers"].float()))
        parts.append(self.state(observations["state"].float()))
        return self.head(torch.cat(parts, dim=1))


def default_policy_kwargs() -> dict[str, Any]:
    """What ``frontier-gym train`` gives ``MultiInputPolicy``: this extractor with 64 features
    per map, the state as it is and 256 features, scaling the raw pixels itself
    (``normalize_images=False``, ``image_scale=1/255``), and the policy and value heads straight
    on those features (``net_arch=[]``, SB3's default over its own image extractor)."""
    return {
        "features_extractor_class": ExplorationExtractor,
        "features_extractor_kwargs": {"image_scale": 1.0 / 255.0, "map_features": 64, "state_features": 0},
        "normalize_images": False,
        "net_arch": [],
    }


class PooledMapsMixin:
    """Rollout-buffer mixin: the ``map`` and ``global_map`` images are handed to the updates as
    their 16 × 16 block means, what :class:`MapEncoder` computes first and would otherwise
    recompute for every minibatch of every epoch (the pooling is fixed: no gradient flows
    through it). The rollout stores the raw images as SB3 does; once it is complete, they are
    pooled in a few large batches (one pass, on all of PyTorch's threads), and each update
    reads 1/16 of the pixels."""

    MAP_KEYS = ("map", "global_map")
    #: Rollout steps pooled per batch (times the number of worlds).
    POOL_STEPS = 16
    observation_space: gym.spaces.Dict
    observations: dict[str, np.ndarray]
    generator_ready: bool

    def reset(self) -> None:
        super().reset()  # type: ignore[misc]
        self._pools = {
            key: pooling_matrix(int(space.shape[-1]), MapEncoder.POOLED)
            for key in self.MAP_KEYS
            if (space := cast("gym.spaces.Box | None", self.observation_space.spaces.get(key))) is not None and len(space.shape) == 3
        }

    def get(self, *args: Any, **kwargs: Any) -> Any:
        if not self.generator_ready:
            for key, pool in self._pools.items():
                raw = self.observations[key]
                pooled = np.empty((*raw.shape[:-2], MapEncoder.POOLED, MapEncoder.POOLED), dtype=np.float32)
                for i in range(0, raw.shape[0], self.POOL_STEPS):
                    images = torch.from_numpy(raw[i : i + self.POOL_STEPS]).float()
                    pooled[i : i + self.POOL_STEPS] = block_means(images, pool).numpy()
                self.observations[key] = pooled
        yield from super().get(*args, **kwargs)  # type: ignore[misc]


class PooledMapsRolloutBuffer(PooledMapsMixin, DictRolloutBuffer):  # type: ignore[misc]  # SB3 narrows its buffers' attribute types
    """SB3's ``DictRolloutBuffer`` handing the updates the map images as 16 × 16 block means
    (:class:`PooledMapsMixin`; what :class:`ExplorationExtractor` and
    :class:`~frontier_gym.training.row_policy.FrontierRowExtractor` read from them); ``PPO(..., rollout_buffer_class=PooledMapsRolloutBuffer)``, which
    ``frontier-gym train`` passes with these extractors."""


class SingleThreadRollouts(BaseCallback):
    """Runs the policy on one PyTorch thread while collecting rollouts, on the configured
    number again for the updates. A rollout step is a batch of one observation per world:
    small operations, each of which would otherwise wake the thread pool, just left idle by
    the environment's own step; the minibatches of an update are large enough to share."""

    def __init__(self) -> None:
        super().__init__()
        self._threads = torch.get_num_threads()

    def _on_rollout_start(self) -> None:
        self._threads = torch.get_num_threads()
        torch.set_num_threads(1)

    def _on_rollout_end(self) -> None:
        torch.set_num_threads(self._threads)

    def _on_training_end(self) -> None:
        torch.set_num_threads(self._threads)

    def _on_step(self) -> bool:
        return True


class WithoutDistributionChecks(BaseCallback):
    """Turns off PyTorch's argument checks of probability distributions while training (SB3
    builds one distribution per rollout step and per minibatch; the checks cost a few small
    operations each), and restores the previous setting at the end."""

    def __init__(self) -> None:
        super().__init__()
        self._validate = True

    def _on_training_start(self) -> None:
        self._validate = torch.distributions.Distribution._validate_args
        torch.distributions.Distribution.set_default_validate_args(False)

    def _on_training_end(self) -> None:
        torch.distributions.Distribution.set_default_validate_args(self._validate)

    def _on_step(self) -> bool:
        return True


def training_callbacks() -> list[BaseCallback]:
    """The callbacks of ``frontier-gym train``'s pipeline: :class:`SingleThreadRollouts` and
    :class:`WithoutDistributionChecks`."""
    return [SingleThreadRollouts(), WithoutDistributionChecks()]
