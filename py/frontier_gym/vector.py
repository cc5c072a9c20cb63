"""A native Gymnasium vector environment: every world stepped in Rust, in parallel."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from frontier_gym._core import StateError, VectorSimulator
from frontier_gym.actions import action_space_for
from frontier_gym.env import observation_space_for

__all__ = ["ExploreVectorEnv"]


class ExploreVectorEnv(VectorEnv):
    """``num_envs`` single-robot exploration worlds stepped together in Rust.

    One call steps every world on ``threads`` threads with the GIL released, writing into
    numpy buffers allocated once. Each world behaves exactly like an :class:`ExploreEnv` built
    from the same scenario and seeded the same way (``reset(seed=s)`` seeds world ``i`` with
    ``s + i``, seeds in [0, 2**64), and autoresets draw their seeds from each world's own
    generator, as a ``SyncVectorEnv`` of ``ExploreEnv`` does), whatever the thread count.

    ## Info

    One array per info field of ``VectorSimulator.layout()``, a row per world (per-robot
    fields such as ``robot_gains`` are ``(num_envs, 1)``), each with its ``_name`` mask.

    ## Autoreset

    ``autoreset_mode`` is ``AutoresetMode.NEXT_STEP`` (default: the step after an episode ends
    resets that world, ignoring its action, and returns its first observation with reward 0) or
    ``AutoresetMode.SAME_STEP`` (the world is reset in the step that ended it; the last
    observation and info are in ``infos["final_obs"]`` / ``infos["final_info"]``).

    ## Arguments

    ``ExploreVectorEnv(num_envs, config="office", threads=0, autoreset_mode=NEXT_STEP,
    copy=True, **overrides)``: ``threads=0`` uses one thread per core; with ``copy=False`` the
    returned arrays are the batch's own buffers, overwritten by the next call.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}

    def __init__(
        self,
        num_envs: int = 1,
        config: str = "office",
        threads: int = 0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        copy: bool = True,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {mode}")
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self._batch = VectorSimulator(str(config), int(num_envs), int(threads), overrides or None)
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.copy = bool(copy)
        layout = self._batch.layout()
        self.single_observation_space = observation_space_for(layout)
        self._obs_keys = [f["name"] for f in layout if f["kind"] == "observation"]
        self.action_mode = self._batch.action_mode
        self.single_action_space = action_space_for(
            self.action_mode, len(self._batch.discrete_actions), self._batch.max_frontiers
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._buffers = self._batch.buffers()
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self._started = False

    # -- helpers ---------------------------------------------------------------------------

    def _draw_seed(self, i: int) -> int:
        rng = self._rngs[i]
        if rng is None:  # never seeded: like ExploreEnv, seed from fresh entropy once
            rng, _ = seeding.np_random(None)
            self._rngs[i] = rng
        return int(rng.integers(0, 2**63))

    def _draw_seeds(self, mask: np.ndarray) -> np.ndarray:
        seeds = np.zeros(self.num_envs, dtype=np.uint64)
        for i in np.flatnonzero(mask):
            seeds[i] = self._draw_seed(i)
        return seeds

    def _obs(self) -> dict[str, np.ndarray]:
        obs = {k: self._buffers[k] for k in self._obs_keys}
        return {k: v.copy() for k, v in obs.items()} if self.copy else obs

    def _infos(self, mask: np.ndarray) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, column in self._buffers["info"].items():
            out[name] = column.copy()
            out["_" + name] = mask.copy()
        return out

    def action_masks(self) -> np.ndarray:
        """bool ``(num_envs, K)``: which ``frontier`` actions of each world select a frontier
        cluster (all false for a world waiting for its next-step reset)."""
        return self._batch.action_masks()

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seeds)}")
        if options is not None:
            unknown = sorted(str(k) for k in options if k != "reset_mask")
            if unknown:
                raise ValueError(
                    f"unknown reset option(s) {', '.join(map(repr, unknown))}: allowed is 'reset_mask' "
                    "(a map per world comes from its seed; ExploreEnv.reset takes 'map_file')"
                )
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
        chosen = np.zeros(self.num_envs, dtype=np.uint64)
        for i in np.flatnonzero(mask):
            if seeds[i] is not None:
                if not 0 <= int(seeds[i]) < 2**64:
                    raise ValueError(f"seeds must be in [0, 2**64), got {seeds[i]}")
                self._rngs[i], _ = seeding.np_random(int(seeds[i]))
                chosen[i] = int(seeds[i])
            else:
                chosen[i] = self._draw_seed(i)
        self._batch.reset(chosen, mask)
        self._needs_reset[mask] = False
        self._started = True
        return self._obs(), self._infos(mask)

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise StateError("step() called before reset()")
        # NEXT_STEP: the worlds that ended last step reset instead of stepping.
        resets = self._needs_reset.copy()
        self._batch.step(actions, reset_seeds=self._draw_seeds(resets), reset_mask=resets)
        b = self._buffers
        terminated = b["terminated"].copy()
        truncated = b["truncated"].copy()
        reward = b["reward"].copy()
        ended = terminated | truncated
        all_envs = np.ones(self.num_envs, dtype=bool)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._needs_reset = ended
            return self._obs(), reward, terminated, truncated, self._infos(all_envs)
        # SAME_STEP: keep what the ended worlds saw, then reset them in place.
        infos = self._infos(all_envs)
        if ended.any():
            final_obs = {k: v.copy() for k, v in self._obs().items()}
            infos["final_obs"] = final_obs
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = {k: v.copy() for k, v in infos.items() if k != "final_obs" and k != "_final_obs"}
            infos["_final_info"] = ended.copy()
            self._batch.reset(self._draw_seeds(ended), ended)
            fresh = self._infos(all_envs)
            for k in fresh:
                if not k.startswith("_"):
                    # Per-robot fields have a robot axis: broadcast the world mask over it.
                    rows = ended.reshape((-1,) + (1,) * (fresh[k].ndim - 1))
                    infos[k] = np.where(rows, fresh[k], infos[k])
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        return self._obs(), reward, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode == "rgb_array":
            return tuple(self._batch.render(i) for i in range(self.num_envs))
        return None

    def close_extras(self, **kwargs: Any) -> None:
        pass
