"""Several robots in one world: a PettingZoo ``ParallelEnv`` (and its AEC form)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from frontier_gym.core.extras import missing_extra

try:
    from pettingzoo import ParallelEnv
    from pettingzoo.utils.conversions import parallel_to_aec_wrapper
    from pettingzoo.utils.wrappers import OrderEnforcingWrapper
except ImportError as e:
    raise missing_extra("frontier_gym.parallel_env (several robots, PettingZoo)", e) from e

from frontier_gym._core import ActionError, ConfigError, Simulator, StateError
from frontier_gym.core.actions import action_space_for, check_action_types
from frontier_gym.core.formats import ObservationFormat
from frontier_gym.core.notices import report_skipped_maps
from frontier_gym.core.rendering import render_env, window_for
from frontier_gym.core.spec import (
    check_overrides,
    check_render_mode,
    check_seed,
    observation_space_for,
    parameters_of,
    per_robot_arrays,
    reset_map_file,
    shown,
    with_max_steps,
    with_robots,
)

if TYPE_CHECKING:
    from frontier_gym._core import _Observation

__all__ = ["ExploreParallelEnv", "env", "parallel_env"]

#: The credit modes of ``reward=``.
CREDITS = ("team", "individual")


class ExploreParallelEnv(ParallelEnv):
    """Several robots exploring one world: one shared (team) belief map, or with
    ``map={"sharing": "individual"}`` / ``"comm_range"`` one map per robot (merged when robots
    are within ``map.comm_range`` metres), each robot observing and deciding on its own map.

    ``robots`` (default: the scenario's ``robot.count``) sets the team size; a size other than
    the scenario's spawns the robots at random free poses unless ``robot={"spawn": ...}`` says
    otherwise.

    Agents are ``robot_0`` … ``robot_{n-1}``; each observes the same ``Dict`` as
    :class:`ExploreEnv`, ego-centric to itself (the robots channel shows the others). Actions are
    those of the action mode, one per agent. ``reward="team"`` (default) gives every agent the
    team's information gain minus penalties; ``reward="individual"`` credits each robot with the
    entropy its own scan removed (scans applied in robot order; with a map per robot, the entropy
    the step removed from its own map) minus its own penalties. The
    episode ends for all agents at once (no frontier left, explored threshold, or
    ``max_cycles`` = ``episode.max_steps``).

    ## Action Space

    Per agent, the action space of the action mode (``Box(-1, 1, (2,))`` or ``Discrete``).
    ``step`` takes one action per live agent; a missing agent, an agent that is not live
    (unknown, or the episode is over) and ``None``, booleans, complex numbers, strings or
    masked arrays raise :class:`~frontier_gym.ActionError` naming what is allowed.

    ## Observation Space

    Per agent the observation of :class:`~frontier_gym.ExploreEnv` (in ``observation_format``),
    ego-centric to that robot.

    ## State

    ``state()`` (space ``state_space``), for centralised critics (MAPPO, QMIX): a float32
    ``Box`` of ``C·G·G + 8·n`` values, whatever the ``observation_format``: the whole belief
    map as robot 0 sees it (``global_map``, channels first, flattened; the team map with
    ``map.sharing = "team"``), then every robot's ``state`` row (robot order), i.e.
    ``gymnasium.spaces.flatten`` of ``Dict(global_map, robots)``.

    ## Info

    Every agent's info is the step's info dict (per-robot fields as float64 arrays, and
    ``robot_rewards``, zeros at reset, in every info), with the overlap between the robots'
    scans (``overlap_area`` in m², ``overlap_fraction``); in the ``frontier`` action mode also
    ``action_mask``: int8 ``(K,)``, 1 for the actions of that agent that select a cluster
    (PettingZoo's convention for action masks: ``action_space.sample(mask)`` takes it).

    ## Arguments

    ``ExploreParallelEnv(config="office", robots=None, reward="team", render_mode=None,
    max_cycles=None, observation_format="dict", **overrides)``: ``reward`` is the credit,
    ``"team"`` or ``"individual"``, or a dict of the scenario's ``[reward]`` table (penalties)
    with the credit, if not team, under ``"credit"``; ``overrides`` are scenario tables.
    Seeds are integers in [0, 2**64).
    """

    metadata: dict[str, Any] = {
        "render_modes": ["rgb_array", "human"],
        "name": "frontier_gym_explore_v0",
        "is_parallelizable": True,
        "render_fps": 10,
    }

    def __init__(
        self,
        config: str = "office",
        robots: int | None = None,
        reward: str | Mapping[str, Any] = "team",
        render_mode: str | None = None,
        max_cycles: int | None = None,
        observation_format: str = "dict",
        **overrides: Any,
    ) -> None:
        check_overrides("ExploreParallelEnv", overrides, parameters_of(ExploreParallelEnv.__init__))
        if isinstance(reward, Mapping):
            table = dict(reward)
            credit = table.pop("credit", "team")
            if table:
                overrides = {**overrides, "reward": {**dict(overrides.get("reward", {})), **table}}
        else:
            credit = reward
        if credit not in CREDITS:
            raise ConfigError(
                f"reward must be 'team' or 'individual' (the credit), or a dict of the [reward] table "
                f"(collision_penalty, time_penalty, ...; optional 'credit'), got {shown(reward)}"
            )
        render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        overrides = with_robots(str(config), robots, overrides)
        robot = dict(overrides.pop("robot", {}))
        overrides = with_max_steps(overrides, max_cycles)
        episode = dict(overrides.pop("episode", {}))
        self._sim = Simulator(str(config), {"robot": robot, "episode": episode, **overrides})
        self.reward_mode = credit
        self.render_mode = render_mode
        self._window = window_for(render_mode, self._sim, self.metadata["render_fps"])
        self.possible_agents = [f"robot_{i}" for i in range(self._sim.num_robots)]
        self.agents: list[str] = []
        native = observation_space_for(self._sim.layout())
        self._format = ObservationFormat(observation_format, native)
        self.observation_format = self._format.name
        obs_space = self._format.space
        self.action_mode = self._sim.action_mode
        act_space = action_space_for(self._sim.layout())
        # One object per agent, returned every call (PettingZoo's API test checks identity).
        self._observation_spaces = {a: obs_space for a in self.possible_agents}
        self._action_spaces = {a: act_space for a in self.possible_agents}
        state_native = spaces.Dict(
            {
                "global_map": native["global_map"],
                "robots": spaces.Box(
                    np.repeat(cast(spaces.Box, native["state"]).low[None], len(self.possible_agents), axis=0),
                    np.repeat(cast(spaces.Box, native["state"]).high[None], len(self.possible_agents), axis=0),
                    dtype=np.float32,
                ),
            }
        )
        self._state_format = ObservationFormat("flat", state_native)
        self.state_space = self._state_format.space
        self._np_random, _ = seeding.np_random(None)
        self._last_obs: list[_Observation] = []
        self._started = False

    def observation_space(self, agent: str):
        return self._observation_spaces[agent]

    def action_space(self, agent: str):
        return self._action_spaces[agent]

    @property
    def sim(self) -> Simulator:
        """The Rust simulator (maps, frontiers, poses, scans)."""
        return self._sim

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (``seed`` as ``ExploreEnv.reset``). ``options={"map_file": path}``
        plays that map file; other options are ignored with a ``UserWarning`` naming them
        (PettingZoo's API test passes arbitrary options, so they cannot be an error here)."""
        if seed is not None:
            seed = check_seed(seed)
            self._np_random, _ = seeding.np_random(seed)
            episode_seed = seed
        else:
            episode_seed = int(self._np_random.integers(0, 2**63))
        self._sim.reset(episode_seed, reset_map_file(options, strict=False))
        report_skipped_maps(self._sim.skipped_maps())
        self._started = True
        self.agents = self.possible_agents[:]
        info = self._info(self._sim.info())
        observations = self._observe(self.agents)
        return observations, {a: self._agent_info(info, i) for i, a in enumerate(self.agents)}

    def step(self, actions: dict[str, Any]):
        if not self._started:
            raise StateError("no episode yet: call reset() first")
        if not self.agents:
            raise StateError("the episode is over (no live agents): call reset() to start a new one")
        allowed = f"a dict of one action per live agent ({', '.join(self.agents)})"
        if not isinstance(actions, Mapping):
            raise ActionError(f"actions must be {allowed}, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in self.agents]
        if unknown:
            raise ActionError(f"actions for agents that are not live: {unknown}; expected {allowed}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ActionError(f"every live agent must act; missing actions for {missing}")
        n = int(getattr(self._action_spaces[self.agents[0]], "n", 0))
        for a in self.agents:
            try:
                check_action_types(actions[a], self.action_mode, n)
            except ActionError as e:
                raise ActionError(f"{a}: {e}") from None
        # Row i is robot_i's action; the simulator checks them all (messages name "robot i").
        reward, terminated, truncated, step_info = self._sim.step([actions[a] for a in self.agents])
        info = self._info(step_info)
        agents = self.agents
        if self.reward_mode == "team":
            rewards = {a: float(reward) for a in agents}
        else:
            rewards = {a: float(r) for a, r in zip(agents, info["robot_rewards"])}
        observations = self._observe(agents)
        terminations = {a: bool(terminated) for a in agents}
        truncations = {a: bool(truncated) for a in agents}
        infos = {a: self._agent_info(info, i) for i, a in enumerate(agents)}
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _observe(self, agents: list[str]) -> dict[str, Any]:
        self._last_obs = [self._sim.observe(i) for i in range(len(self.possible_agents))]
        return {a: self._format(self._last_obs[i]) for i, a in enumerate(agents)}

    def _info(self, info: Mapping[str, Any]) -> dict[str, Any]:
        """Per-robot fields as float64 arrays; ``robot_rewards`` zeros at reset."""
        out = dict(info)
        out.setdefault("robot_rewards", [0.0] * len(self.possible_agents))
        return per_robot_arrays(out)

    def _agent_info(self, info: dict[str, Any], robot: int) -> dict[str, Any]:
        out = {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in info.items()}
        if self.action_mode == "frontier":
            out["action_mask"] = self._sim.action_mask(robot).astype(np.int8)
        return out

    def state(self) -> Any:
        """The global state for centralised critics (see ``state_space``): robot 0's whole-map
        view and every robot's ``state`` row."""
        if not self._started:
            raise StateError("no episode yet: call reset() first")
        if not self._last_obs:
            self._last_obs = [self._sim.observe(i) for i in range(len(self.possible_agents))]
        native = {
            "global_map": self._last_obs[0]["global_map"].copy(),
            "robots": np.stack([o["state"] for o in self._last_obs]).astype(np.float32),
        }
        return self._state_format(native)

    def action_mask(self, agent: str) -> np.ndarray:
        """bool ``(K,)``: which ``frontier`` actions of ``agent`` select a frontier cluster."""
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {shown(agent)}: agents are {', '.join(self.possible_agents)}")
        return self._sim.action_mask(self.possible_agents.index(agent))

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the map with every robot in its colour, a title and a legend;
        ``human``: the same in a window."""
        return render_env(self.render_mode, self._sim, self._window)

    def close(self) -> None:
        window = getattr(self, "_window", None)
        if window is not None:
            window.close()

    # -- pickling: a copy continues the episode exactly (the simulator replays its log) -----

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_window"] = None  # a window is not data; the copy opens its own
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._window = window_for(self.render_mode, self._sim, self.metadata["render_fps"])


def parallel_env(**kwargs: Any) -> ExploreParallelEnv:
    """``frontier_gym.parallel_env(config="office", robots=2, reward="team", ...)``."""
    return ExploreParallelEnv(**kwargs)


class ExploreAECEnv(parallel_to_aec_wrapper):
    """PettingZoo's AEC form of :class:`ExploreParallelEnv`, whose live agents' actions are
    checked when each is given, as the step will check them (``None`` is only the action of an
    agent whose episode is over): PettingZoo's converter would store a bad action and fail at
    the last agent's turn, and at every turn after it until ``reset()``."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            n = int(getattr(self.action_space(agent), "n", 0))
            try:
                check_action_types(action, self.env.action_mode, n)
                # Shape, finiteness and range, as the step of every agent's actions will check.
                self.env.sim.check_action(action)
            except ActionError as e:
                raise ActionError(f"{agent}: {e}") from None
        super().step(action)


def env(**kwargs: Any) -> Any:
    """The AEC form (:class:`ExploreAECEnv`, with PettingZoo's order enforcing)."""
    return OrderEnforcingWrapper(ExploreAECEnv(ExploreParallelEnv(**kwargs)))


raw_env = ExploreParallelEnv
