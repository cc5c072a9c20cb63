"""Several robots in one world: a PettingZoo ``ParallelEnv`` (and its AEC form)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from frontier_gym._core import ActionError, ConfigError, Simulator, scenario_robots
from frontier_gym.actions import action_space_for
from frontier_gym.env import observation_space_for, reset_map_file

__all__ = ["ExploreParallelEnv", "env", "parallel_env"]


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
    ``max_cycles`` = ``episode.max_steps``). Every agent's info is the step's info dict, with the
    overlap between the robots' scans (``overlap_area`` in m², ``overlap_fraction``).
    """

    metadata = {"render_modes": ["rgb_array"], "name": "frontier_gym_explore_v0", "is_parallelizable": True}

    def __init__(
        self,
        config: str = "office",
        robots: int | None = None,
        reward: str = "team",
        render_mode: str | None = None,
        max_cycles: int | None = None,
        **overrides: Any,
    ) -> None:
        if reward not in ("team", "individual"):
            raise ConfigError(f"reward must be 'team' or 'individual', got {reward!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        robot = dict(overrides.pop("robot", {}))
        if robots is not None:
            # A robot count other than the scenario's: random spawns unless given.
            if int(robots) != scenario_robots(str(config)):
                robot = {"count": int(robots), "spawn": ["random"], **robot}
        episode = dict(overrides.pop("episode", {}))
        if max_cycles is not None:
            episode["max_steps"] = int(max_cycles)
        self._sim = Simulator(str(config), {"robot": robot, "episode": episode, **overrides})
        self.reward_mode = reward
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(self._sim.num_robots)]
        self.agents: list[str] = []
        obs_space = observation_space_for(self._sim.layout())
        self.action_mode = self._sim.action_mode
        act_space = action_space_for(self.action_mode, len(self._sim.discrete_actions), self._sim.max_frontiers)
        # One object per agent, returned every call (PettingZoo's API test checks identity).
        self._observation_spaces = {a: obs_space for a in self.possible_agents}
        self._action_spaces = {a: act_space for a in self.possible_agents}
        self._np_random, _ = seeding.np_random(None)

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
            self._np_random, _ = seeding.np_random(int(seed))
            episode_seed = int(seed)
        else:
            episode_seed = int(self._np_random.integers(0, 2**63))
        self._sim.reset(episode_seed, reset_map_file(options, strict=False))
        self.agents = self.possible_agents[:]
        info = self._sim.info()
        observations = {a: self._sim.observe(i) for i, a in enumerate(self.agents)}
        return observations, {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, Any]):
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ActionError(f"every live agent must act; missing actions for {missing}")
        # Row i is robot_i's action; the simulator checks them all (messages name "robot i").
        reward, terminated, truncated, info = self._sim.step([actions[a] for a in self.agents])
        agents = self.agents
        if self.reward_mode == "team":
            rewards = {a: float(reward) for a in agents}
        else:
            rewards = {a: float(r) for a, r in zip(agents, info["robot_rewards"])}
        observations = {a: self._sim.observe(i) for i, a in enumerate(agents)}
        terminations = {a: bool(terminated) for a in agents}
        truncations = {a: bool(truncated) for a in agents}
        infos = {a: dict(info) for a in agents}
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def action_mask(self, agent: str) -> np.ndarray:
        """bool ``(K,)``: which ``frontier`` actions of ``agent`` select a frontier cluster."""
        return self._sim.action_mask(self.possible_agents.index(agent))

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self._sim.render()
        return None

    def close(self) -> None:
        pass


def parallel_env(**kwargs: Any) -> ExploreParallelEnv:
    """``frontier_gym.parallel_env(config="office", robots=2, reward="team", ...)``."""
    return ExploreParallelEnv(**kwargs)


def env(**kwargs: Any):
    """The AEC form, through PettingZoo's converter."""
    return parallel_to_aec(ExploreParallelEnv(**kwargs))
