"""The lookahead teacher (``LookaheadTeacher``, the ``lookahead`` agent): rollouts of the utility
in copies of the simulator choose its goals. Its copies never touch the episode it acts in, it
is deterministic, it works in the goal-directed and the velocity action modes, its arguments
are checked, and it serves as an agent spec and as the expert of pretraining."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import frontier_gym
from frontier_gym.agents import LookaheadTeacher
from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent
from frontier_gym.training.imitation import pretrain_settings

SMALL = {"world": {"width": 8.0, "height": 8.0}, "episode": {"max_steps": 400}}


def _play(mode: str, steps: int, seed: int = 3) -> tuple[list[Any], list[float], LookaheadTeacher]:
    env = frontier_gym.make("office", action={"mode": mode}, **SMALL)
    env.reset(seed=seed)
    teacher = LookaheadTeacher(env, n=2, candidates=3, horizon=25)
    actions, explored = [], []
    for _ in range(steps):
        a = teacher.act()
        actions.append(np.array(a).tolist())
        _, _, terminated, truncated, info = env.step(a)
        explored.append(info["explored_fraction"])
        if terminated or truncated:
            break
    return actions, explored, teacher


def test_its_rollouts_leave_the_episode_as_the_actions_alone_would() -> None:
    actions, explored, teacher = _play("frontier", 50)
    assert teacher.decisions >= 1, "the teacher must have chosen a goal by rollouts"
    assert 0 <= teacher.overruled <= teacher.decisions
    # The same actions without the teacher: the same episode, step for step.
    env = frontier_gym.make("office", action={"mode": "frontier"}, **SMALL)
    env.reset(seed=3)
    for k, a in enumerate(actions):
        _, _, _, _, info = env.step(a)
        assert info["explored_fraction"] == explored[k], f"step {k}: the copies changed the episode"


def test_same_seed_same_choices() -> None:
    first, _, _ = _play("frontier", 40)
    second, _, _ = _play("frontier", 40)
    assert first == second


def test_velocity_mode_actions_are_commands_in_range() -> None:
    actions, explored, _ = _play("velocity", 30)
    arr = np.asarray(actions, dtype=float)
    assert arr.shape[1] == 2 and np.all(np.abs(arr) <= 1.0), arr
    assert explored[-1] > explored[0], "driving to its goals must explore"


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"candidates": 0}, "candidates must be an integer ≥ 1"),
    ({"horizon": 2.5}, "horizon must be an integer ≥ 1"),
    ({"n": float("nan")}, "n must be a finite number ≥ 0"),
    ({"commit_radius": 0.0}, "commit_radius must be a finite number > 0"),
])
def test_arguments_are_checked(kwargs: dict[str, Any], message: str) -> None:
    env = frontier_gym.make("office", **SMALL)
    with pytest.raises(ValueError, match=message):
        LookaheadTeacher(env, **kwargs)


def test_it_drives_one_robot_only() -> None:
    with pytest.raises(TypeError, match="one robot"):
        LookaheadTeacher(frontier_gym.parallel_env("hotel", robots=2))  # type: ignore[arg-type]


def test_the_agent_spec_and_the_pretraining_expert() -> None:
    name, params = parse_agent("lookahead:n=2,candidates=3,horizon=50")
    assert (name, params) == ("lookahead", {"n": 2.0, "candidates": 3.0, "horizon": 50.0})
    env = frontier_gym.make("office", **SMALL)
    agent = baseline_agent(env, name, params)
    assert isinstance(agent, LookaheadTeacher) and (agent.candidates, agent.horizon) == (3, 50)
    with pytest.raises(ValueError, match="candidates of agent 'lookahead' must be an integer"):
        parse_agent("lookahead:candidates=2.5")
    with pytest.raises(ValueError, match="unknown parameter 'lam'"):
        parse_agent("lookahead:lam=1")
    settings = pretrain_settings({"expert": "lookahead:n=2", "steps": 100, "jobs": 2})
    assert (settings["steps"], settings["jobs"]) == (100, 2)
    for bad in ({"steps": 0}, {"jobs": 0}, {"steps": 1.5}):
        with pytest.raises(ValueError, match="must be an integer of at least 1"):
            pretrain_settings({"expert": "lookahead", **bad})
