"""The learned lookahead: the lookahead teacher's decisions recorded with belief-only features of
their candidates, a network fitted to the rollout scores, and the student that takes the same
decisions with the network instead of rollouts."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import frontier_gym
from frontier_gym.agents import CommittedUtility, LookaheadTeacher

pytest.importorskip("torch")

from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent, run_episode  # noqa: E402
from frontier_gym.training import gain, lookahead  # noqa: E402

SMALL = {"world": {"width": 8.0, "height": 8.0}, "lidar": {"beams": 90}, "episode": {"max_steps": 300}}


def _actions(agent_of: Any, steps: int = 120, seed: int = 3) -> list[Any]:
    env = frontier_gym.make("office", action={"mode": "frontier"}, **SMALL)
    env.reset(seed=seed)
    agent = agent_of(env)
    actions = []
    for _ in range(steps):
        a = agent.act()
        actions.append(int(a))
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            break
    return actions


def test_the_committed_utility_is_the_teacher_with_one_candidate() -> None:
    # One candidate: the rollouts can only confirm the utility's own choice.
    committed = _actions(lambda env: CommittedUtility(env, n=2))
    teacher = _actions(lambda env: LookaheadTeacher(env, n=2, candidates=1, horizon=10))
    assert committed == teacher


def test_choices_keep_the_own_choice_unless_another_is_ahead_by_the_margin() -> None:
    predicted = np.array([[0.0, 0.5, 2.0, 9.0], [1.0, 0.5, 0.2, 0.0], [0.0, 1.5, 0.0, 0.0]])
    valid = np.array([[True, True, True, False], [True, True, True, True], [True, True, False, False]])
    np.testing.assert_array_equal(lookahead.choices(predicted, valid), [2, 0, 1], "the padding row 3 is never chosen")
    np.testing.assert_array_equal(lookahead.choices(predicted, valid, margin=1.8), [2, 0, 0])


@pytest.fixture(scope="module")
def data() -> lookahead.DecisionData:
    return lookahead.collect("office", episodes=2, steps=200, candidates=3, horizon=30, **SMALL)


def test_recorded_decisions_score_the_candidates_against_the_own_choice(data: lookahead.DecisionData) -> None:
    k = len(data)
    assert k >= 4, f"two episodes of 200 steps take several decisions, got {k}"
    assert data.features.shape == (k, 3, lookahead.FEATURES) and data.advantage.shape == data.valid.shape == (k, 3)
    assert np.isfinite(data.features).all()
    assert data.valid[:, 0].all() and (data.advantage[:, 0] == 0).all(), "candidate 0 is the utility's own choice"
    assert (data.features[:, 0, -1] == 1).all() and (data.features[:, 1:, -1] == 0).all(), "the own-choice flag"
    assert (data.advantage[~data.valid] == 0).all() and (data.features[~data.valid] == 0).all(), "padding is zero"
    # Advantages are mean explored-fraction differences over the horizon, in points: small.
    assert np.abs(data.advantage).max() < 50


def test_features_are_those_of_the_belief_and_clusters_a_copy_replays() -> None:
    env = frontier_gym.make("office", **SMALL)
    env.reset(seed=5)
    for _ in range(20):
        env.step(np.zeros(2))
    sim = env.unwrapped.sim  # type: ignore[attr-defined]
    clusters = sim.frontier_clusters()
    assert len(clusters) >= 2, "20 steps leave several clusters"
    order = list(range(min(3, len(clusters))))
    gains = [float(c["gain"]) for c in clusters]
    f = lookahead.candidate_features(sim, clusters, order, gains, 2.0)
    assert f.shape == (len(order), lookahead.FEATURES) and np.isfinite(f).all()
    np.testing.assert_array_equal(f[:, 0], np.linspace(0.0, 1.0, len(order)), "rank, own choice first")
    np.testing.assert_allclose(f[:, 1], np.log1p(gains[: len(order)]), rtol=1e-6, err_msg="the gains given, not A(f)'s copy")
    copy = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(lookahead.candidate_features(copy, copy.frontier_clusters(), order, gains, 2.0), f)
    doubled = lookahead.candidate_features(sim, clusters, order, [2 * g for g in gains], 2.0)
    assert (doubled[:, 1] > f[:, 1]).all(), "the gain columns follow the gains given"


def test_fit_learns_which_candidate_the_rollouts_prefer(tmp_path: Path) -> None:
    # Synthetic decisions whose best candidate is the one of largest feature 1 (log gain).
    rng = np.random.default_rng(0)
    features = rng.normal(size=(600, 4, lookahead.FEATURES)).astype(np.float32)
    advantage = (3.0 * (features[:, :, 1] - features[:, :1, 1])).astype(np.float32)
    data = lookahead.DecisionData(features, advantage, np.ones((600, 4), bool))
    train, validation = (lookahead.DecisionData(features[s], advantage[s], data.valid[s]) for s in (slice(0, 500), slice(500, 600)))
    record = lookahead.fit(train, validation, tmp_path, epochs=30)
    scores = record["validation"]
    assert scores["regret_learned"] < 0.25 * scores["regret_utility"], scores
    assert scores["agreement_with_teacher"] > 0.8, scores
    assert json.loads((tmp_path / "lookahead.json").read_text()) == record
    net = lookahead.load(tmp_path)
    np.testing.assert_allclose(lookahead.predict(net, validation.features[:3]).shape, (3, 4))


@pytest.fixture(scope="module")
def model(data: lookahead.DecisionData, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("lookahead")
    lookahead.fit(data, data, folder, epochs=5)
    return folder


def test_the_student_names_valid_rows_and_replays_its_episode(model: Path) -> None:
    env = frontier_gym.make("office", action={"mode": "frontier"}, **SMALL)
    env.reset(seed=2)
    student = lookahead.LearnedLookahead(env, candidates=3, folder=model)
    for step in range(80):
        a = student.act()
        assert env.action_space.contains(a), f"step {step}: {a!r} is not an action"
        assert env.unwrapped.action_masks()[a] or not env.unwrapped.action_masks().any(), f"step {step}: row {a} is empty"  # type: ignore[attr-defined]
        env.step(a)
    assert student.decisions >= 2, "the student decided again when its frontiers went away"
    first = _actions(lambda e: lookahead.LearnedLookahead(e, candidates=3, folder=model))
    second = _actions(lambda e: lookahead.LearnedLookahead(e, candidates=3, folder=model))
    assert first == second, "same seed, same choices"
    assert len(set(first)) > 1, "the student drives to more than one row"


def test_a_margin_nothing_reaches_leaves_the_utilitys_own_choices(model: Path) -> None:
    student = _actions(lambda e: lookahead.LearnedLookahead(e, candidates=3, margin=1e9, folder=model))
    gain_utility = lookahead.learned_gains(lookahead.gain_model.load())
    committed = _actions(lambda e: CommittedUtility(e, n=2, candidates=3, gains=gain_utility))
    assert student == committed


def test_the_agent_spec_and_its_refusals() -> None:
    assert parse_agent("learned_lookahead:n=2,candidates=3,margin=0.5") == (
        "learned_lookahead", {"n": 2.0, "candidates": 3.0, "margin": 0.5})
    assert parse_agent("lookahead:learned_gain=1") == ("lookahead", {"learned_gain": 1.0})
    with pytest.raises(ValueError, match="parameter learned_gain of agent 'lookahead' is 1"):
        parse_agent("lookahead:learned_gain=2")
    with pytest.raises(ValueError, match="unknown parameter 'horizon' of agent 'learned_lookahead'"):
        parse_agent("learned_lookahead:horizon=3")
    env = frontier_gym.make("office", **SMALL)
    with pytest.raises(ValueError, match="margin must be a finite number ≥ 0"):
        lookahead.LearnedLookahead(env, margin=-1.0)
    with pytest.raises(ValueError, match="the learned lookahead drives one robot"):
        baseline_agent(frontier_gym.parallel_env("hotel", robots=2), "learned_lookahead", {})


@pytest.mark.skipif(not (lookahead.SHIPPED / "lookahead.pt").exists(), reason="the shipped model is not installed")
def test_the_shipped_student_explores_through_eval() -> None:
    record = json.loads((lookahead.SHIPPED / "lookahead.json").read_text())
    assert record["validation"]["regret_learned"] < record["validation"]["regret_utility"], record
    runs = [run_episode("office", 1, "learned_lookahead", seed=1, steps=150, **SMALL) for _ in range(2)]
    keys = ("explored_fraction", "return", "path_length_m", "steps")
    assert [runs[0][k] for k in keys] == [runs[1][k] for k in keys], "same seed, same episode"
    assert runs[0]["explored_fraction"] > 0.3, runs[0]


@pytest.mark.skipif(not (lookahead.SHIPPED / "gain.pt").exists(), reason="the shipped model is not installed")
def test_the_shipped_student_reads_the_gain_it_was_trained_with(tmp_path: Path) -> None:
    env = frontier_gym.make("office", **SMALL)
    env.reset(seed=3)
    sim = env.unwrapped.sim
    student = lookahead.LearnedLookahead(env)
    trained_with = lookahead.learned_gains(gain.load(lookahead.SHIPPED))(sim)
    assert student._gains is not None and student._gains(sim) == trained_with
    # A folder without its own gain falls back to the shipped learned gain.
    shutil.copy(lookahead.SHIPPED / "lookahead.pt", tmp_path / "lookahead.pt")
    bare = lookahead.LearnedLookahead(env, folder=tmp_path)
    assert bare._gains is not None and bare._gains(sim) == lookahead.learned_gains(gain.load())(sim)
