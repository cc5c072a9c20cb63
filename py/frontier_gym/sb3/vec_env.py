"""A stable-baselines3 ``VecEnv`` over the native Rust batch (no Python loop over steps)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from frontier_gym.core.extras import missing_extra

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn
except ImportError as e:
    raise missing_extra("frontier_gym.sb3 (stable-baselines3 VecEnvs)", e) from e

from frontier_gym.core.spec import check_overrides, check_seed, shown
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.envs.vector import ExploreVectorEnv

__all__ = ["ExploreVecEnv", "TeamVecEnv"]


class ExploreVecEnv(VecEnv):
    """stable-baselines3's ``VecEnv`` contract on :class:`ExploreVectorEnv`.

    Worlds reset in the step that ends them; the last observation is in
    ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` tells a
    truncation from a termination, as SB3's own ``DummyVecEnv`` reports. ``seed(s)`` seeds the
    next ``reset()`` (world ``i`` gets ``s + i``). Each world's ``info`` carries the metrics of
    :class:`ExploreEnv` (``explored_fraction``, ``entropy``, …). In the ``frontier`` action
    mode, ``env_method("action_masks")`` gives each world's mask, which is how
    ``sb3_contrib.MaskablePPO`` finds the frontier rows that hold a cluster.

    ``ExploreVecEnv(num_envs, config="office", threads=0, render_mode=None,
    observation_format="dict", **overrides)``: with ``render_mode="rgb_array"``, ``render()``
    tiles the worlds' images and ``VecVideoRecorder`` records them (at
    ``metadata["render_fps"]``); ``observation_format`` as in :class:`ExploreEnv` (``"image"``
    or ``"flat"`` for ``VecFrameStack``, ``VecNormalize``, ``CnnPolicy``, ``MlpPolicy``).
    ``get_attr`` knows ``render_mode``, ``spec`` (a Gymnasium ``EnvSpec`` that rebuilds one
    world with ``gymnasium.make``), ``metadata``, ``observation_space``, ``action_space`` and
    ``action_mode``. Seeds (``seed(s)``: world ``i`` gets ``s + i``) are in [0, 2**64).
    """

    def __init__(
        self,
        num_envs: int = 1,
        config: str = "office",
        threads: int = 0,
        render_mode: str | None = None,
        observation_format: str = "dict",
        **overrides: Any,
    ) -> None:
        check_overrides(
            "ExploreVecEnv", overrides, ("num_envs", "config", "threads", "render_mode", "observation_format")
        )
        self._venv = ExploreVectorEnv(
            num_envs,
            config,
            threads=threads,
            autoreset_mode=AutoresetMode.SAME_STEP,
            copy=True,
            render_mode=render_mode,
            observation_format=observation_format,
            **overrides,
        )
        spec = gym.envs.registration.EnvSpec(
            id="frontier_gym/Explore-v0",
            entry_point="frontier_gym.envs.explore:ExploreEnv",
            vector_entry_point="frontier_gym.envs.vector:ExploreVectorEnv",
            kwargs={"config": str(config), "observation_format": observation_format, **overrides},
        )
        self._venv.spec = spec  # fills in max_episode_steps from the scenario
        metadata = dict(ExploreEnv.metadata)
        self._attrs: list[dict[str, Any]] = [
            {
                "render_mode": render_mode,
                "spec": self._venv.spec,
                "metadata": metadata,
                "observation_space": self._venv.single_observation_space,
                "action_space": self._venv.single_action_space,
                "action_mode": self._venv.action_mode,
            }
            for _ in range(num_envs)
        ]
        super().__init__(num_envs, self._venv.single_observation_space, self._venv.single_action_space)
        self.metadata = {**self.metadata, "render_fps": ExploreEnv.metadata["render_fps"]}
        self._actions: np.ndarray | None = None

    # -- VecEnv API ------------------------------------------------------------------------

    def reset(self) -> dict[str, np.ndarray]:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        obs, info = self._venv.reset(seed=seeds)
        self.reset_infos = self._split(info, np.zeros(self.num_envs, dtype=bool), np.zeros(self.num_envs, dtype=bool))
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions = self._actions
        if isinstance(self.action_space, gym.spaces.Discrete):
            actions = actions.reshape(self.num_envs)
        obs, reward, terminated, truncated, info = self._venv.step(actions)
        self._actions = None
        dones = terminated | truncated
        infos = self._split(info, terminated, truncated)
        if dones.any():
            final = info["final_obs"]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = final[i]
                infos[i].update(
                    {k: _value(v[i]) for k, v in info["final_info"].items() if not k.startswith("_")}
                )
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self._venv.close()

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is not None:
            check_seed(seed)
            if int(seed) + self.num_envs > 2**64:
                raise ValueError(f"seed must be in [0, 2**64 - num_envs] (world i gets seed + i), got {seed}")
        return super().seed(seed)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        out = []
        for i in self._get_indices(indices):
            if attr_name not in self._attrs[i]:
                raise AttributeError(
                    f"ExploreVecEnv worlds live in Rust; known attributes: {sorted(self._attrs[i])}"
                )
            out.append(self._attrs[i][attr_name])
        return out

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            self._attrs[i][attr_name] = value

    def has_attr(self, attr_name: str) -> bool:
        return attr_name in _METHODS or all(attr_name in a for a in self._attrs)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        if method_name == "render":
            return [self._venv._batch.render(i) for i in self._get_indices(indices)]
        if method_name == "action_masks":
            masks = self._venv.action_masks()
            return [masks[i] for i in self._get_indices(indices)]
        raise AttributeError(f"ExploreVecEnv supports env_method of {sorted(_METHODS)} only, got {shown(method_name)}")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [self._venv._batch.render(i) for i in range(self.num_envs)]

    # -- helpers ---------------------------------------------------------------------------

    def _split(self, info: dict[str, Any], terminated: np.ndarray, truncated: np.ndarray) -> list[dict[str, Any]]:
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
        columns = [(k, info[k].tolist()) for k in keys]
        late = (truncated & ~terminated).tolist()
        return [{"TimeLimit.truncated": late[i], **{k: c[i] for k, c in columns}} for i in range(self.num_envs)]


#: What ``env_method`` can call on the Rust worlds.
_METHODS = ("action_masks", "render")


def _scalar(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _value(v: Any) -> Any:
    """A row of an info column as the per-world infos hold it: a scalar, or a list per robot."""
    return v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v



class TeamVecEnv(VecEnv):
    """Parameter sharing for stable-baselines3: every robot of ``worlds`` team worlds
    (:class:`~frontier_gym.envs.parallel.ExploreParallelEnv`) is one slot of the ``VecEnv``, so one
    policy acts for every robot, each from its own ego-centric observation.

    Slot ``w * robots + i`` is robot ``i`` of world ``w``; ``num_envs = worlds * robots``.
    Rewards are per robot (the ``reward`` credit of the parallel env: ``"team"`` gives every
    robot the team's gain). A world's episode ends for all its robots in the same step; it then
    resets at once, with ``infos[slot]["terminal_observation"]`` and
    ``infos[slot]["TimeLimit.truncated"]`` as in SB3's ``DummyVecEnv``. ``seed(s)`` seeds the
    next ``reset()`` (world ``w`` gets ``s + w``); later resets of world ``w`` draw their seeds
    from a generator seeded the same way, in ``[0, 2**63)``. In the ``frontier`` action mode
    ``env_method("action_masks")`` gives every slot's mask, for ``sb3_contrib.MaskablePPO``.

    ``TeamVecEnv(worlds, config="hotel", robots=None, reward="team", **overrides)``.
    """

    def __init__(self, worlds: int = 1, config: str = "hotel", robots: int | None = None, reward: Any = "team",
                 **overrides: Any) -> None:
        from frontier_gym.envs.parallel import ExploreParallelEnv

        check_overrides("TeamVecEnv", overrides, ("worlds", "config", "robots", "reward"))
        if int(worlds) < 1:
            raise ValueError(f"worlds must be at least 1, got {worlds}")
        self._envs = [ExploreParallelEnv(config, robots=robots, reward=reward, **overrides) for _ in range(int(worlds))]
        self._agents = list(self._envs[0].possible_agents)
        first = self._agents[0]
        self.action_mode = self._envs[0].action_mode
        super().__init__(
            len(self._envs) * len(self._agents),
            self._envs[0].observation_space(first),
            self._envs[0].action_space(first),
        )
        self.robots = len(self._agents)
        self._actions: np.ndarray | None = None
        self._rngs: list[np.random.Generator] = [np.random.default_rng() for _ in self._envs]
        self._masks = np.ones((self.num_envs, int(getattr(self.action_space, "n", 1))), dtype=bool)

    def _reset_world(self, w: int, seed: int) -> list[Any]:
        obs, _ = self._envs[w].reset(seed=seed)
        self._update_masks(w)
        return [obs[a] for a in self._agents]

    def _update_masks(self, w: int) -> None:
        if self.action_mode == "frontier":
            for i, a in enumerate(self._agents):
                self._masks[w * self.robots + i] = self._envs[w].action_mask(a)

    def _stack(self, rows: list[Any]) -> Any:
        if isinstance(rows[0], dict):
            return {k: np.stack([r[k] for r in rows]) for k in rows[0]}
        return np.stack(rows)

    def reset(self) -> Any:
        rows: list[Any] = []
        for w in range(len(self._envs)):
            given = self._seeds[w] if w < len(self._seeds) else None
            seed = int(given) if given is not None else int(self._rngs[w].integers(0, 2**63))
            self._rngs[w] = np.random.default_rng(seed)
            rows += self._reset_world(w, seed)
        self._reset_seeds()
        self._reset_options()
        return self._stack(rows)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        rows: list[Any] = []
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = []
        for w, env in enumerate(self._envs):
            base = w * self.robots
            act = {a: actions[base + i] for i, a in enumerate(self._agents)}
            obs, rew, term, trunc, info = env.step(act)
            ended = any(term.values()) or any(trunc.values())
            late = ended and not any(term.values())
            for i, a in enumerate(self._agents):
                rewards[base + i] = rew[a]
                dones[base + i] = ended
                infos.append({"TimeLimit.truncated": late, **{k: _value(v) for k, v in info[a].items() if k != "action_mask"}})
            if ended:
                for i, a in enumerate(self._agents):
                    infos[base + i]["terminal_observation"] = obs[a]
                rows += self._reset_world(w, int(self._rngs[w].integers(0, 2**63)))
            else:
                self._update_masks(w)
                rows += [obs[a] for a in self._agents]
        return self._stack(rows), rewards, dones, infos

    def close(self) -> None:
        for env in self._envs:
            env.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        known = ("observation_space", "action_space", "action_mode", "render_mode", "metadata")
        if attr_name not in known:
            raise AttributeError(f"TeamVecEnv slots know {', '.join(known)}, not {shown(attr_name)}")
        # render_mode is asked for by VecEnv.__init__, before the spaces exist: no rendering here.
        value = None if attr_name == "render_mode" else getattr(self, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"TeamVecEnv slots are robots of shared worlds: cannot set {shown(attr_name)}")

    def has_attr(self, attr_name: str) -> bool:
        return (attr_name == "action_masks" and self.action_mode == "frontier") or attr_name in (
            "observation_space", "action_space", "action_mode", "render_mode", "metadata")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        if method_name == "action_masks":
            return [self._masks[i].copy() for i in self._get_indices(indices)]
        raise AttributeError(f"TeamVecEnv supports env_method('action_masks') only, got {shown(method_name)}")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
