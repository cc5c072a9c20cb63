"""Behaviour cloning from a baseline: a warm start for PPO.

PPO from random weights spends most of a CPU budget finding what a heuristic already knows (the
shipped frontier-mode model needed 150 k steps to reach the nearest-frontier baseline). Here a
baseline agent (any ``frontier-gym eval`` agent but a model) plays episodes of the training
scenario; the policy is then fitted to its actions by maximum likelihood (masked in the
``frontier`` mode, so only valid rows compete), and its value head to the discounted returns of
those episodes, before PPO starts from there. :func:`frontier_gym.training.train.train` does this with
``pretrain={"expert": "utility:n=2", ...}``; ``frontier-gym train --pretrain-from AGENT``.

A clone trained on the expert's episodes only meets states the expert never drives into (one
wrong choice, and the robot stands where the expert would not): its errors compound. DAgger
(Ross, Gordon & Bagnell, 2011) closes that gap: for ``dagger_rounds`` rounds the current policy
drives ``dagger_episodes`` episodes, the expert labels every state it reaches with its own
choice, the labelled states join the data set, and the policy is fitted again on all of it.

Demonstration episodes are seeded ``DEMO_SEED_BASE + k``: the train split of the benchmark
protocol (below ``2**63``), apart from the validation seeds (``10**6 + k``) and the seeds
training worlds start from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from frontier_gym.core.spec import shown
from frontier_gym.training.worlds import TrainingWorlds

#: First episode seed of the demonstrations.
DEMO_SEED_BASE = 10**7
#: Action modes whose actions are cloned (a choice among finitely many).
DISCRETE_MODES = ("frontier", "discrete")
#: Keys of ``train(pretrain=...)`` and their defaults (``expert`` is required). ``steps``: the
#: steps recorded of each episode (None: to its end; the episode keeps its budget, so the
#: observed elapsed time is the training episodes'); ``jobs``: processes that play the
#: expert's own episodes (a slow teacher's).
PRETRAIN_DEFAULTS: dict[str, Any] = {
    "episodes": 10, "epochs": 8, "learning_rate": 1e-3, "dagger_rounds": 0, "dagger_episodes": 10,
    "steps": None, "jobs": 1,
}


@dataclass
class Demonstrations:
    """What a baseline did: per step its observation, action, action mask and the discounted
    return from there to the end of its episode."""

    observations: dict[str, np.ndarray]
    actions: np.ndarray
    masks: np.ndarray | None
    returns: np.ndarray
    #: Explored fraction at the end of each episode.
    explored: list[float]
    #: The actions taken, where a learner drove (else None: the expert's own actions were).
    taken: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.actions)


class _Records:
    """The demonstrations being recorded, state by state, by :func:`collect`."""

    def __init__(self, learner: Any) -> None:
        self.learner = learner
        self.observations: dict[str, list[np.ndarray]] = {}
        self.actions: list[Any] = []
        self.taken: list[Any] = []
        self.masks: list[np.ndarray] = []
        self.returns: list[float] = []
        self.explored: list[float] = []

    def add(self, obs: dict[str, Any], label: Any, mask: np.ndarray | None, taken: Any) -> None:
        """One state: its observation, the expert's label, its action mask and (DAgger) the action taken."""
        for key, value in obs.items():
            self.observations.setdefault(key, []).append(np.asarray(value))
        if mask is not None:
            self.masks.append(mask)
        self.actions.append(label)
        if self.learner is not None:
            self.taken.append(taken)

    def demonstrations(self) -> Demonstrations:
        """What was recorded, as arrays."""
        return Demonstrations(
            observations={k: np.stack(v) for k, v in self.observations.items()},
            actions=np.asarray(self.actions),
            masks=np.stack(self.masks) if self.masks else None,
            returns=np.asarray(self.returns, dtype=np.float32),
            explored=self.explored,
            taken=np.asarray(self.taken) if self.learner is not None else None,
        )


def check_expert(expert: str) -> None:
    """Refuse an agent spec that is not a baseline (models cannot be demonstrators here)."""
    from frontier_gym.evaluation.evaluate import parse_agent

    name, _ = parse_agent(expert)
    if name == "model":
        raise ValueError("the expert to pretrain from must be a baseline (utility, exponential, nearest, random) or a "
                         f"privileged teacher (oracle, lookahead), got {shown(expert)}")


def mode_error(mode: str) -> ValueError:
    """The refusal of an action mode whose actions are not a choice among finitely many."""
    return ValueError(f"pretraining clones discrete choices: action mode {' or '.join(DISCRETE_MODES)}, not {shown(mode)}")


def pretrain_settings(pretrain: dict[str, Any]) -> dict[str, Any]:
    """``pretrain`` with its defaults, checked: ``expert`` a baseline spec, ``episodes``,
    ``epochs``, ``dagger_episodes`` and ``jobs`` positive integers, ``steps`` one or None,
    ``dagger_rounds`` an integer of at least 0, ``learning_rate`` a positive number."""
    unknown = set(pretrain) - {"expert", *PRETRAIN_DEFAULTS}
    if unknown:
        raise ValueError(f"unknown pretrain setting(s) {sorted(unknown)}; allowed: expert, {', '.join(PRETRAIN_DEFAULTS)}")
    if "expert" not in pretrain:
        raise ValueError("pretrain needs an expert: a baseline agent spec such as 'utility:n=2'")
    settings = {**PRETRAIN_DEFAULTS, **pretrain}
    check_expert(str(settings["expert"]))
    for key, least in (("episodes", 1), ("epochs", 1), ("dagger_rounds", 0), ("dagger_episodes", 1), ("jobs", 1),
                       ("steps", 1)):
        value = settings[key]
        if key == "steps" and value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ValueError(f"pretrain {key} must be an integer of at least {least}, got {shown(value)}")
    rate = settings["learning_rate"]
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"pretrain learning_rate must be a positive number, got {shown(rate)}")
    settings["learning_rate"] = float(rate)
    return settings


def collect(
    scenario: str,
    expert: str,
    episodes: int,
    gamma: float = 0.99,
    seed_base: int = DEMO_SEED_BASE,
    learner: Any = None,
    steps: int | None = None,
    jobs: int = 1,
    team: bool = False,
    mix: TrainingWorlds | None = None,
    first_world: int = 0,
    **overrides: Any,
) -> Demonstrations:
    """``episodes`` episodes of the baseline ``expert`` (an agent spec of ``eval``) on
    ``scenario`` with ``overrides`` (one robot), recorded step by step, seeded ``seed_base + k``;
    with ``steps``, only the first ``steps`` steps of each (``explored``: where they got).

    With ``learner`` (an SB3 model), the learner's deterministic choice is the action taken and
    the expert's choice in the same state only the label (DAgger's data); ``explored`` and the
    returns are then the learner's. Without one, ``jobs`` processes play the episodes (the
    data set is the same, in the same order).

    ``team``: the scenario's whole team plays (the parallel env, team reward, as
    :class:`~frontier_gym.sb3.vec_env.TeamVecEnv` trains a shared policy): the expert assigns
    every robot, and each robot's observation and label is one record (robot 0's, then robot
    1's, … at each step); a ``learner`` drives every robot.

    ``mix``: episode ``k`` plays world ``first_world + k`` of these
    :class:`~frontier_gym.training.worlds.TrainingWorlds` (its overrides, the learned-gain
    column), as the training batch's worlds do."""
    mix = mix or TrainingWorlds()
    if team and not mix.native:
        raise ValueError("team pretraining plays the scenario's own worlds: no worlds mix, no learned_gain")
    if learner is None and jobs > 1 and episodes > 1:
        import multiprocessing

        work = [(scenario, expert, gamma, seed_base + k, steps, team, mix, first_world + k, overrides)
                for k in range(int(episodes))]
        with multiprocessing.get_context("spawn").Pool(min(int(jobs), int(episodes))) as pool:
            return concatenate(pool.map(_collect_one, work))
    from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent
    from frontier_gym.models.files import model_policy

    check_expert(expert)
    if int(episodes) < 1:
        raise ValueError(f"demonstration episodes must be at least 1, got {episodes}")
    if team:
        return _collect_team(scenario, expert, int(episodes), gamma, seed_base, learner, steps, overrides)
    name, params = parse_agent(expert)
    records = _Records(learner)
    for k in range(int(episodes)):
        env = mix.make(scenario, first_world + k, **overrides)
        base: Any = env.unwrapped
        mode = base.sim.action_mode
        if mode not in DISCRETE_MODES:
            env.close()
            raise mode_error(mode)
        frontier_mode = mode == "frontier"
        obs, _ = env.reset(seed=seed_base + k)
        agent = baseline_agent(base, name, params, seed_base + k)
        decide = model_policy(learner, base) if learner is not None else None
        rewards: list[float] = []
        done = False
        recorded = 0
        while not done and (steps is None or recorded < steps):
            recorded += 1
            label = agent.act()
            action = label if decide is None else int(decide(obs))
            records.add(obs, label, np.asarray(base.action_masks(), dtype=bool) if frontier_mode else None, action)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(float(reward))
            done = terminated or truncated
        records.explored.append(float(info["explored_fraction"]))
        records.returns.extend(discounted(rewards, gamma))
        env.close()
    return records.demonstrations()


def discounted(rewards: list[float], gamma: float) -> list[float]:
    """The discounted return from each step of an episode to its end (a truncated end
    bootstraps nothing)."""
    g, back = 0.0, []
    for r in reversed(rewards):
        g = r + gamma * g
        back.append(g)
    return back[::-1]


def _collect_team(scenario: str, expert: str, episodes: int, gamma: float, seed_base: int, learner: Any,
                  steps: int | None, overrides: dict[str, Any]) -> Demonstrations:
    """:func:`collect` with ``team``: every robot of the scenario's team, one record per robot and step."""
    import frontier_gym
    from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent
    from frontier_gym.models.files import team_model_policy

    name, params = parse_agent(expert)
    records = _Records(learner)
    for k in range(episodes):
        env = frontier_gym.parallel_env(scenario, reward="team", **overrides)
        if env.action_mode != "frontier":
            env.close()
            raise ValueError(f"team pretraining clones frontier choices: action mode frontier, not {shown(env.action_mode)}")
        obs, infos = env.reset(seed=seed_base + k)
        agents = list(env.agents)
        agent = baseline_agent(env, name, params, seed_base + k)
        decide = team_model_policy(learner, env) if learner is not None else None
        rewards: dict[str, list[float]] = {a: [] for a in agents}
        # Records of one episode, step-major, until its returns are known.
        episode_rows: list[str] = []
        done, recorded = False, 0
        while not done and (steps is None or recorded < steps):
            recorded += 1
            labels = agent.act(obs)
            action = {a: int(labels[a]) for a in agents} if decide is None else {a: int(v) for a, v in decide(obs).items()}
            for a in agents:
                records.add(obs[a], int(labels[a]), np.asarray(env.action_mask(a), dtype=bool), action[a])
                episode_rows.append(a)
            obs, reward, terms, truncs, infos = env.step(action)
            for a in agents:
                rewards[a].append(float(reward[a]))
            done = any(terms.values()) or any(truncs.values())
        records.explored.append(float(infos[agents[0]]["explored_fraction"]))
        per_robot = {a: iter(discounted(rewards[a], gamma)) for a in agents}
        records.returns.extend(next(per_robot[a]) for a in episode_rows)
        env.close()
    return records.demonstrations()


def _collect_one(job: tuple[str, str, float, int, int | None, bool, TrainingWorlds, int, dict[str, Any]]) -> Demonstrations:
    """One expert episode in a worker process (see :func:`collect`'s ``jobs``)."""
    scenario, expert, gamma, seed, steps, team, mix, world, overrides = job
    return collect(scenario, expert, 1, gamma=gamma, seed_base=seed, steps=steps, team=team, mix=mix,
                   first_world=world, **overrides)


def concatenate(parts: list[Demonstrations]) -> Demonstrations:
    """One data set of several (the aggregate DAgger fits)."""
    keys = parts[0].observations.keys()
    masks = [p.masks for p in parts if p.masks is not None]
    return Demonstrations(
        observations={k: np.concatenate([p.observations[k] for p in parts]) for k in keys},
        actions=np.concatenate([p.actions for p in parts]),
        masks=np.concatenate(masks) if len(masks) == len(parts) else None,
        returns=np.concatenate([p.returns for p in parts]),
        explored=[e for p in parts for e in p.explored],
        taken=None,
    )


def clone(model: Any, scenario: str, settings: dict[str, Any], gamma: float = 0.99, team: bool = False,
          mix: TrainingWorlds | None = None, **overrides: Any) -> dict[str, Any]:
    """Behaviour cloning of ``settings["expert"]`` into ``model`` (settings as checked by
    :func:`pretrain_settings`), then ``dagger_rounds`` rounds of DAgger; returns what
    ``train.json`` records: the settings, the data set's size, the expert's explored fractions
    and per round the fit and (DAgger) the explored fractions of the episodes the policy drove
    and the share of their states where it chose what the expert would have. ``team``: the
    scenario's team plays, every robot recorded (see :func:`collect`); ``mix``: the training
    worlds the episodes cycle through."""
    seed = int(model.seed or 0)
    fit_kwargs = {"epochs": settings["epochs"], "learning_rate": settings["learning_rate"], "seed": seed}
    demos = collect(scenario, settings["expert"], settings["episodes"], gamma=gamma, steps=settings["steps"],
                    jobs=settings["jobs"], team=team, mix=mix, **overrides)
    parts = [demos]
    record: dict[str, Any] = {
        **settings,
        "demonstration_steps": len(demos),
        "expert_explored": [round(e, 4) for e in demos.explored],
        "fit": _rounded(pretrain(model, demos, **fit_kwargs)),
    }
    rounds = []
    for r in range(settings["dagger_rounds"]):
        seed_base = DEMO_SEED_BASE + settings["episodes"] + r * settings["dagger_episodes"]
        driven = collect(scenario, settings["expert"], settings["dagger_episodes"], gamma=gamma, seed_base=seed_base,
                         learner=model, steps=settings["steps"], team=team, mix=mix, **overrides)
        assert driven.taken is not None
        parts.append(driven)
        rounds.append({
            "policy_explored": [round(e, 4) for e in driven.explored],
            "agreement_on_policy": round(float(np.mean(driven.taken == driven.actions)), 4),
            "fit": _rounded(pretrain(model, concatenate(parts), **fit_kwargs)),
        })
    if rounds:
        record["dagger"] = rounds
        record["demonstration_steps"] = sum(len(p) for p in parts)
    return record


def _rounded(fit: list[dict[str, float]]) -> list[dict[str, float]]:
    return [{k: round(v, 4) for k, v in epoch.items()} for epoch in fit]


def pretrain(
    model: Any,
    demos: Demonstrations,
    epochs: int = 8,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    value_weight: float = 1e-3,
    seed: int = 0,
) -> list[dict[str, float]]:
    """Fit ``model.policy`` (an SB3 PPO or MaskablePPO policy) to ``demos``: minimise the
    negative log-likelihood of the expert's actions (under the action masks, if any) plus
    ``value_weight`` × the squared error of the value head against the returns, with Adam.
    Returns per epoch the mean negative log-likelihood and the share of states where the
    policy's most likely action is the expert's."""
    import torch
    from stable_baselines3.common.utils import obs_as_tensor

    if int(epochs) < 1 or int(batch_size) < 1:
        raise ValueError(f"pretraining needs epochs and batch_size of at least 1, got {epochs} and {batch_size}")
    if not (math.isfinite(learning_rate) and learning_rate > 0):
        raise ValueError(f"pretraining learning_rate must be a positive number, got {learning_rate}")
    policy = model.policy
    policy.set_training_mode(True)
    optimizer = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    n = len(demos)
    masks = demos.masks
    log: list[dict[str, float]] = []
    for _ in range(int(epochs)):
        order = rng.permutation(n)
        nll_sum, agree = 0.0, 0
        for start in range(0, n, int(batch_size)):
            idx = order[start : start + int(batch_size)]
            obs = obs_as_tensor({k: v[idx] for k, v in demos.observations.items()}, policy.device)
            actions = torch.as_tensor(demos.actions[idx], device=policy.device)
            if masks is not None:
                values, log_prob, _ = policy.evaluate_actions(obs, actions, action_masks=torch.as_tensor(masks[idx]))
            else:
                values, log_prob, _ = policy.evaluate_actions(obs, actions)
            target = torch.as_tensor(demos.returns[idx], device=policy.device)
            loss = -log_prob.mean() + value_weight * ((values.flatten() - target) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            nll_sum -= float(log_prob.detach().sum())
            with torch.no_grad():
                if masks is not None:
                    dist = policy.get_distribution(obs, action_masks=masks[idx])
                else:
                    dist = policy.get_distribution(obs)
                agree += int((dist.mode() == actions).reshape(len(idx), -1).all(dim=1).sum())
        log.append({"nll": nll_sum / n, "agreement": agree / n})
    policy.set_training_mode(False)
    return log
