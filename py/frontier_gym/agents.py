"""Baseline exploration policies, acting through the same actions an RL policy uses."""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym

from frontier_gym._core import NearestFrontierPolicy, TeamPolicy
from frontier_gym.core.spec import shown
from frontier_gym.envs.explore import ExploreEnv

__all__ = ["CommittedUtility", "FrontierTeam", "LookaheadTeacher", "NearestFrontier"]


class NearestFrontier:
    """Yamauchi's nearest-frontier exploration for one robot, re-planned every step.

    The same decision as ``FrontierTeam(env, choice="nearest")`` (the ``nearest`` agent of
    ``frontier-gym eval`` and ``benchmark``): the frontier cluster nearest by path over the
    planning grid of robot-sized blocks of the belief map, driven to along the fine planning
    grid (pure pursuit), facing the frontier at its goal, goals without progress given up.
    Works in every action mode: the decision becomes a velocity command, its nearest motion
    primitive, the frontier table row of the chosen cluster, or a waypoint on the path.
    """

    def __init__(self, env: gym.Env) -> None:
        base = env.unwrapped
        if not isinstance(base, ExploreEnv):
            raise TypeError(f"NearestFrontier needs a frontier_gym ExploreEnv, got {type(base).__name__}")
        self._env = base
        self._policy = NearestFrontierPolicy()

    def act(self, observation: Any = None) -> Any:
        """The next action (the observation is not needed: the policy reads the belief map)."""
        return self._policy.act(self._env.sim, 0)

    def last_path(self) -> Any:
        """float64 ``(n, 2)`` waypoints of the last decision, metres."""
        return self._policy.last_path()

    def given_up(self) -> int:
        """Goals given up in this episode (reached without the frontier going away, or no
        progress towards them for a bounded number of steps)."""
        return int(self._policy.given_up)


class FrontierTeam:
    """Frontier assignment for one robot or a team, re-assigned on every step.

    ``choice="utility"`` is Visser & Slamet's Algorithm 1: the utility matrix
    ``U = A(f) / d(r, f)ⁿ`` with Euclidean distances, its maximum re-checked with the planned
    path distance, assign and prune, repeat. ``"exponential"`` uses ``A·e^(−λd)``
    (González-Baños & Latombe), ``"nearest"`` each robot's nearest frontier, ``"random"`` a
    seeded random reachable one. Each robot then follows its planned path for one step.
    ``hysteresis=h`` (re-assigning every step) keeps a robot's frontier unless another one's
    utility is more than ``h`` (a fraction) higher; 0, the default, is Algorithm 1 as published.
    ``reassign="on_arrival"`` is the classic comparison: a robot keeps its frontier until it
    reaches it or the frontier disappears. ``gain="revealed"`` replaces each cluster's A(f) by
    the area a visit to its goal would truly reveal (``sim.revealed_area``, read from the
    ground truth): a privileged teacher for imitation, an upper reference, not a baseline.
    ``share_frontiers=False`` leaves robots beyond the number of frontiers idle, as Algorithm 1
    is published; by default they are assigned again among all frontiers, so that no robot of
    a team stands still while work is left.
    Works with :class:`ExploreEnv` (returns one action) and with the PettingZoo
    :class:`~frontier_gym.envs.parallel.ExploreParallelEnv` (returns a dict of actions).
    """

    def __init__(
        self,
        env: Any,
        choice: str = "utility",
        n: float = 1.0,
        lam: float = 0.5,
        seed: int = 0,
        reassign: str = "every_step",
        hysteresis: float = 0.0,
        gain: str = "estimate",
        share_frontiers: bool = True,
    ) -> None:
        self._env: Any = env.unwrapped if isinstance(env, gym.Env) else env  # ExploreEnv or ExploreParallelEnv
        self._policy = TeamPolicy(choice, n, lam, seed, reassign, hysteresis, gain, share_frontiers)

    def act(self, observation: Any = None) -> Any:
        return self._actions()

    def _actions(self, gains: list[float] | None = None) -> Any:
        """The team's actions, with ``gains`` (one per cluster of the team map) replacing the
        clusters' A(f) when given: one action for :class:`ExploreEnv`, a dict of them for the
        PettingZoo env."""
        actions = self._policy.act(self._env.sim, gains)
        agents = getattr(self._env, "agents", None)
        if agents is None:
            return actions[0]
        return {a: actions[i] for i, a in enumerate(self._env.possible_agents) if a in agents}

    def last_assignment(self) -> list[int | None]:
        """Cluster index per robot at the last decision (into that robot's
        ``sim.frontier_clusters(robot)``: the team's clusters, or its own map's)."""
        return self._policy.last_assignment()

    def given_up(self) -> int:
        """Goals the team gave up in this episode: no progress towards them for a bounded
        number of steps (as ROS explore_lite's ``progress_timeout``); reset with the episode."""
        return int(self._policy.given_up)


class CommittedUtility:
    """Utility A/dⁿ that commits to a goal until its frontier goes away (one robot).

    At a decision point (no goal yet, or the goal's frontier gone) it ranks its ``candidates``
    clusters: the utility's own choice first, then the next ones by ``A/dⁿ`` with straight-line
    distances from the robot's estimated pose, A being each cluster's A(f) or, with ``gains``
    (a function of the simulator giving one value per cluster of ``sim.frontier_clusters()``,
    a learned gain for instance), those values. :meth:`choose` picks one of them (here: the
    utility's own) and the robot drives there along the utility's planned path, each step,
    until that frontier goes away. Subclasses choose otherwise: :class:`LookaheadTeacher` by
    rollouts in the true world, the learned lookahead
    (:class:`~frontier_gym.training.lookahead.LearnedLookahead`) by a network reading the belief.
    Works in every action mode.
    """

    def __init__(self, env: gym.Env, n: float = 2.0, candidates: int = 4, commit_radius: float = 1.0,
                 gains: Callable[[Any], Sequence[float]] | None = None) -> None:
        base = env.unwrapped
        if not isinstance(base, ExploreEnv):
            raise TypeError(f"{type(self).__name__} needs a frontier_gym ExploreEnv (one robot), got {type(base).__name__}")
        if isinstance(candidates, bool) or not isinstance(candidates, int) or candidates < 1:
            raise ValueError(f"candidates must be an integer ≥ 1, got {shown(candidates)}")
        if not (math.isfinite(n) and n >= 0):
            raise ValueError(f"n must be a finite number ≥ 0, got {shown(n)}")
        if not (math.isfinite(commit_radius) and commit_radius > 0):
            raise ValueError(f"commit_radius must be a finite number > 0 (m), got {shown(commit_radius)}")
        self._env = base
        self.n, self.candidates, self.commit_radius = float(n), candidates, float(commit_radius)
        self._gains = gains
        self._policy = TeamPolicy("utility", self.n)
        self._goal: tuple[float, float] | None = None
        self._episode: tuple[int | None, int] | None = None
        #: Decisions taken in this episode, and how many differed from the utility's own choice.
        self.decisions = 0
        self.overruled = 0

    def act(self, observation: Any = None) -> Any:
        """The next action in the env's action mode (the observation is not needed)."""
        sim = self._env.sim
        episode = (sim.episode_seed, id(self._env))
        if sim.info()["step"] == 0 or episode != self._episode:
            self._policy, self._goal, self._episode = TeamPolicy("utility", self.n), None, episode
            self.decisions = self.overruled = 0
        clusters = sim.frontier_clusters()
        if not clusters:
            self._goal = None
            return self._policy.act(sim)[0]
        gains, self._goal = _follow(clusters, self._goal, self.commit_radius)
        if gains is None:
            order, values = self.candidate_order(sim, clusters)
            j = self.choose(sim, clusters, order, values)
            self.decisions += 1
            self.overruled += int(j != order[0])
            gains, self._goal = _forced(clusters, j), _point(clusters[j]["goal"])
        return self._policy.act(sim, gains=gains)[0]

    def candidate_order(self, sim: Any, clusters: list[Any]) -> tuple[list[int], list[float]]:
        """The candidates of a decision (indices into ``clusters``, the utility's own choice
        first) and every cluster's gain A (the ``gains`` function's, or the clusters' A(f))."""
        values = [float(c["gain"]) for c in clusters] if self._gains is None else [float(v) for v in self._gains(sim)]
        probe = TeamPolicy("utility", self.n)
        probe.act(sim, gains=None if self._gains is None else values)
        own = probe.last_assignment()[0]
        pose = sim.estimated_poses()[0]
        ranked = sorted(range(len(clusters)), key=lambda j: -_utility(values[j], clusters[j], pose, self.n))
        order = ([own] if own is not None else []) + [j for j in ranked if j != own]
        return order[: self.candidates], values

    def choose(self, sim: Any, clusters: list[Any], order: list[int], gains: list[float]) -> int:
        """The cluster to commit to, one of ``order`` (here the utility's own choice)."""
        return order[0]

    def given_up(self) -> int:
        """Goals the utility it follows gave up in this episode (no progress towards them)."""
        return int(self._policy.given_up)


class LookaheadTeacher(CommittedUtility):
    """A privileged teacher that looks one goal ahead in the true world (one robot).

    Visser & Slamet's utility ``A/dⁿ`` decides where each step drives, but at every decision
    point (no goal yet, or the goal's frontier gone) the teacher tries its ``candidates`` best
    clusters (the utility's own choice and the next ones by ``A/dⁿ`` with straight-line
    distances, see :class:`CommittedUtility`) in copies of the simulator: in each copy it
    drives to that cluster, then lets the utility (with the clusters' own A(f)) choose for the
    rest of ``horizon`` steps, and it scores the copy by the area under its explored-fraction
    curve. It commits to the best (ties to the utility's choice) until that frontier goes away.
    A rollout of the base policy (Bertsekas' rollout algorithm): the simulator is
    deterministic, so the rollout of the chosen goal explores at least as much over the horizon
    as the rollout of the utility's own choice (the episode then goes on with the teacher
    deciding again, not as either rollout did).

    The copies step the ground truth, so this reads what no observation holds: a teacher for
    imitation and a reference on the benchmark (the ``lookahead`` agent), never a baseline.
    Each decision costs ``candidates`` copies (a copy replays the episode so far) and
    ``candidates × horizon`` steps. ``on_decision``, when set, is called at every decision
    with ``(sim, clusters, order, gains, scores)``: the candidates and their rollout scores,
    labels for a student (:mod:`frontier_gym.training.lookahead`).
    """

    def __init__(self, env: gym.Env, n: float = 2.0, candidates: int = 4, horizon: int = 200, commit_radius: float = 1.0,
                 gains: Callable[[Any], Sequence[float]] | None = None) -> None:
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise ValueError(f"horizon must be an integer ≥ 1, got {shown(horizon)}")
        super().__init__(env, n=n, candidates=candidates, commit_radius=commit_radius, gains=gains)
        self.horizon = horizon
        self.on_decision: Callable[[Any, list[Any], list[int], list[float], list[float]], None] | None = None

    def choose(self, sim: Any, clusters: list[Any], order: list[int], gains: list[float]) -> int:
        scores = [self._rollout(sim, clusters[j]["goal"]) for j in order]
        best = order[max(range(len(order)), key=lambda i: (scores[i], -i))]
        if self.on_decision is not None:
            self.on_decision(sim, clusters, order, gains, scores)
        return best

    def _rollout(self, sim: Any, goal: Any) -> float:
        copy = pickle.loads(pickle.dumps(sim))
        policy = TeamPolicy("utility", self.n)
        target: tuple[float, float] | None = _point(goal)
        area = 0.0
        for t in range(self.horizon):
            gains = None
            if target is not None:
                gains, target = _follow(copy.frontier_clusters(), target, self.commit_radius)
            _, terminated, truncated, info = copy.step(policy.act(copy, gains=gains))
            area += info["explored_fraction"]
            if terminated or truncated:  # the fraction stays where it ended
                area += info["explored_fraction"] * (self.horizon - 1 - t)
                break
        return area


def _point(p: Any) -> tuple[float, float]:
    return (float(p[0]), float(p[1]))


def _utility(gain: float, cluster: Any, pose: Any, n: float) -> float:
    d = math.hypot(cluster["goal"][0] - pose[0], cluster["goal"][1] - pose[1])
    return gain / max(d, 1e-3) ** n


def _cluster_near(clusters: list[Any], goal: tuple[float, float] | None, radius: float) -> int | None:
    """The cluster whose goal is nearest ``goal`` within ``radius`` (clusters move as they shrink)."""
    if goal is None:
        return None
    best, best_d = None, radius
    for j, c in enumerate(clusters):
        d = math.hypot(c["goal"][0] - goal[0], c["goal"][1] - goal[1])
        if d <= best_d:
            best, best_d = j, d
    return best


def _follow(
    clusters: list[Any], goal: tuple[float, float] | None, radius: float
) -> tuple[list[float] | None, tuple[float, float] | None]:
    """The gains that keep the utility on the cluster of ``goal`` (the one nearest it within
    ``radius``) and that cluster's goal now; ``(None, None)`` when it is gone."""
    k = _cluster_near(clusters, goal, radius)
    if k is None:
        return None, None
    return _forced(clusters, k), _point(clusters[k]["goal"])


def _forced(clusters: list[Any], j: int) -> list[float]:
    """Gains that make the utility choose cluster ``j`` wherever it is reachable, the others
    keeping their order if it is not."""
    return [1e9 if k == j else 1e-9 * float(c["gain"]) for k, c in enumerate(clusters)]
