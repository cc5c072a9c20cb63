"""A native Gymnasium vector environment: every world stepped in Rust, in parallel."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, cast

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from frontier_gym._core import StateError, VectorSimulator
from frontier_gym.core.actions import action_space_for, check_action_types
from frontier_gym.core.formats import ObservationFormat
from frontier_gym.core.notices import report_skipped_maps
from frontier_gym.core.spec import (
    SEED_LIMIT,
    check_flag,
    check_int,
    check_overrides,
    check_render_mode,
    check_seed,
    observation_space_for,
    parameters_of,
    shown,
    spec_with_max_steps,
    with_max_steps,
)

__all__ = ["ExploreVectorEnv"]

#: Largest batch (worlds) the constructor takes, and the core's largest thread count.
MAX_WORLDS = 4096
MAX_THREADS = 256


class ExploreVectorEnv(VectorEnv):
    """``num_envs`` single-robot exploration worlds stepped together in Rust.

    One call steps every world on ``threads`` threads with the GIL released, writing into
    numpy buffers allocated once. Each world behaves exactly like an :class:`ExploreEnv` built
    from the same scenario and seeded the same way (``reset(seed=s)`` seeds world ``i`` with
    ``s + i``; every seed, and so ``s + num_envs - 1``, must be in [0, 2**64); autoresets draw
    their seeds from each world's own generator, as a ``SyncVectorEnv`` of ``ExploreEnv``
    does), whatever the thread count.

    ## Action Space

    The single env's action space batched: ``Box(-1, 1, (num_envs, 2))`` or
    ``MultiDiscrete``. Booleans, complex numbers, strings, ``None`` and masked arrays raise
    :class:`~frontier_gym.ActionError` (as shapes, NaN and out-of-range indices do), and a
    rejected step changes nothing, not even the seed a world waiting to reset will draw.

    ## Observation Space

    The single env's observation space (in its ``observation_format``) batched.

    ## Info

    One array per info field of ``VectorSimulator.layout()``, a row per world (per-robot
    fields such as ``robot_gains`` are ``(num_envs, 1)``), each with its ``_name`` mask.

    ## Autoreset

    ``autoreset_mode`` is ``AutoresetMode.NEXT_STEP`` (default: the step after an episode ends
    resets that world, ignoring its action, and returns its first observation with reward 0),
    ``AutoresetMode.SAME_STEP`` (the world is reset in the step that ended it; as in
    Gymnasium's ``SyncVectorEnv``, ``infos["final_obs"]`` is an object array with the last
    observation of each ended world and None elsewhere, and ``infos["final_info"]`` a dict of
    arrays with the last info, each field with its ``_name`` mask of the ended worlds) or
    ``AutoresetMode.DISABLED`` (nothing resets by itself: ``reset(options={"reset_mask":
    mask})`` restarts the ended worlds; stepping a world whose episode ended is a
    :class:`~frontier_gym.StateError`).

    ## Arguments

    ``ExploreVectorEnv(num_envs, config="office", threads=0, autoreset_mode=NEXT_STEP,
    copy=True, render_mode=None, observation_format="dict", max_episode_steps=None,
    **overrides)``: ``threads=0`` uses one thread per core; with ``copy=False`` the returned
    arrays are the batch's own buffers, overwritten by the next call (``"dict"`` format only);
    ``max_episode_steps`` is ``episode.max_steps`` (what ``gymnasium.make_vec(...,
    max_episode_steps=N)`` passes); other keywords are scenario tables, anything else an
    :class:`~frontier_gym.errors.UnexpectedArgumentError` (a ``TypeError``).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        num_envs: int = 1,
        config: str = "office",
        threads: int = 0,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        copy: bool = True,
        render_mode: str | None = None,
        observation_format: str = "dict",
        max_episode_steps: int | None = None,
        **overrides: Any,
    ) -> None:
        check_overrides("ExploreVectorEnv", overrides, parameters_of(ExploreVectorEnv.__init__))
        overrides = with_max_steps(dict(overrides), max_episode_steps)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in AutoresetMode]} (an AutoresetMode), "
                f"got {shown(autoreset_mode)}"
            ) from None
        render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        num_envs = check_int(num_envs, "num_envs", 1, MAX_WORLDS)
        threads = check_int(threads, "threads", 0, MAX_THREADS)
        copy = check_flag(copy, "copy")
        self._batch = VectorSimulator(str(config), num_envs, threads, overrides or None)
        self.num_envs = num_envs
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.copy = bool(copy)
        layout = self._batch.layout()
        self._format = ObservationFormat(observation_format, observation_space_for(layout))
        self.observation_format = self._format.name
        self.single_observation_space = self._format.space
        self._obs_keys = [f["name"] for f in layout if f["kind"] == "observation"]
        self.action_mode = self._batch.action_mode
        self.single_action_space = action_space_for(self._batch.layout())
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._buffers = self._batch.buffers()
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._started = False
        self._config = (str(config), overrides)
        self._init_args = {
            "num_envs": self.num_envs, "config": str(config), "threads": int(threads), "autoreset_mode": mode,
            "copy": self.copy, "render_mode": render_mode, "observation_format": self.observation_format,
            **overrides,
        }

    # -- pickling: a copy is a fresh batch of the same worlds (reset it) ---------------------

    def __getstate__(self) -> dict[str, Any]:
        return {"args": self._init_args, "spec": getattr(self, "_spec", None)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        type(self).__init__(self, **state["args"])
        if state.get("spec") is not None:
            self._spec = state["spec"]

    @property
    def spec(self) -> Any:
        """The Gymnasium ``EnvSpec`` (set by ``gymnasium.make_vec``); its ``max_episode_steps``
        is ``episode.max_steps`` unless the registration set one."""
        return getattr(self, "_spec", None)

    @spec.setter
    def spec(self, value: Any) -> None:
        if value is not None and value.max_episode_steps is None:
            from frontier_gym._core import Simulator

            value = spec_with_max_steps(value, Simulator(self._config[0], self._config[1] or None).max_steps)
        self._spec = value

    # -- helpers ---------------------------------------------------------------------------

    def _draw_seed(self, i: int | np.integer) -> int:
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

    def _obs(self) -> Any:
        buffers: Mapping[str, Any] = self._buffers
        obs = {k: buffers[k] for k in self._obs_keys}
        if self.copy:
            obs = {k: v.copy() for k, v in obs.items()}
        return self._format(obs)

    def _row(self, obs: Any, i: int | np.integer) -> Any:
        if isinstance(obs, dict):
            return {k: v[i].copy() for k, v in obs.items()}
        return obs[i].copy()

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
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            first = check_seed(seed)
            if first + self.num_envs > SEED_LIMIT:
                raise ValueError(
                    f"seed must be in [0, 2**64 - num_envs] (world i gets seed + i), got {seed} for {self.num_envs} worlds"
                )
            seeds = [first + i for i in range(self.num_envs)]
        else:
            try:
                seeds = list(cast("Iterable[int | None]", seed))  # a bool raises the TypeError
            except TypeError:
                raise ValueError(f"seed must be an integer in [0, 2**64), a list of them (one per world) or None, got {shown(seed)}") from None
            if len(seeds) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seeds)}")
            if isinstance(seed, (set, frozenset, dict)) or not isinstance(seed, (list, tuple, np.ndarray)):
                raise ValueError(f"seed must be an integer in [0, 2**64), a list of them (one per world) or None, got {shown(seed)}")
            seeds = [None if s is None else check_seed(s, f"seed of world {i}") for i, s in enumerate(seeds)]
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"reset options must be a dict, got {type(options).__name__} {shown(options)}")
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
            world_seed = seeds[i]
            if world_seed is not None:
                self._rngs[i], _ = seeding.np_random(int(world_seed))
                chosen[i] = int(world_seed)
            else:
                chosen[i] = self._draw_seed(i)
        self._batch.reset(chosen, mask)
        report_skipped_maps(self._batch.skipped_maps())
        self._needs_reset[mask] = False
        self._ended[mask] = False
        self._started = True
        return self._obs(), self._infos(mask)

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise StateError("step() called before reset()")
        per = f", one per world: shape ({self.num_envs}{'' if self.action_mode in ('discrete', 'frontier') else ', 2'})"
        check_action_types(actions, self.action_mode, int(getattr(self.single_action_space, "n", 0)), per)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            raise StateError(
                f"worlds {np.flatnonzero(self._ended).tolist()} ended their episodes; with autoreset_mode "
                "DISABLED reset them first: reset(options={'reset_mask': mask})"
            )
        # NEXT_STEP: the worlds that ended last step reset instead of stepping.
        resets = self._needs_reset.copy()
        saved = {i: cast(np.random.Generator, self._rngs[i]).bit_generator.state for i in np.flatnonzero(resets) if self._rngs[i] is not None}
        try:
            self._batch.step(actions, reset_seeds=self._draw_seeds(resets), reset_mask=resets)
        except BaseException:
            # A rejected step changes nothing: the worlds waiting to reset draw the same seeds next time.
            for i in np.flatnonzero(resets):
                if i in saved:
                    cast(np.random.Generator, self._rngs[i]).bit_generator.state = saved[i]  # saved: not None
                else:
                    self._rngs[i] = None
            raise
        b = self._buffers
        terminated = b["terminated"].copy()
        truncated = b["truncated"].copy()
        reward = b["reward"].copy()
        ended = terminated | truncated
        all_envs = np.ones(self.num_envs, dtype=bool)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._needs_reset = ended
            return self._obs(), reward, terminated, truncated, self._infos(all_envs)
        if self.autoreset_mode == AutoresetMode.DISABLED:
            self._ended = ended
            return self._obs(), reward, terminated, truncated, self._infos(all_envs)
        # SAME_STEP: keep what the ended worlds saw, then reset them in place.
        infos = self._infos(all_envs)
        if ended.any():
            last_obs = self._obs()
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = self._row(last_obs, i)
            final_info: dict[str, Any] = {}
            for k, v in infos.items():
                if not k.startswith("_"):
                    rows = ended.reshape((-1,) + (1,) * (v.ndim - 1))
                    final_info[k] = np.where(rows, v, np.zeros_like(v))
                    final_info["_" + k] = ended.copy()
            self._batch.reset(self._draw_seeds(ended), ended)
            report_skipped_maps(self._batch.skipped_maps())
            fresh = self._infos(all_envs)
            for k in fresh:
                if not k.startswith("_"):
                    # Per-robot fields have a robot axis: broadcast the world mask over it.
                    rows = ended.reshape((-1,) + (1,) * (fresh[k].ndim - 1))
                    infos[k] = np.where(rows, fresh[k], infos[k])
            infos["final_obs"] = final_obs
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = final_info
            infos["_final_info"] = ended.copy()
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        return self._obs(), reward, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode == "rgb_array":
            return tuple(self._batch.render(i) for i in range(self.num_envs))
        return None

    def close_extras(self, **kwargs: Any) -> None:
        pass
