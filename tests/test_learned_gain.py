"""The learned gain: pooled belief windows around each cluster's goal, labels from the truth, a
small network fitted to them, and utility A/dⁿ with the prediction as A(f)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import frontier_gym

pytest.importorskip("torch")

from frontier_gym.evaluation.evaluate import parse_agent, run_episode  # noqa: E402
from frontier_gym.training import gain  # noqa: E402


def test_windows_pool_cell_states_into_block_fractions() -> None:
    # 0.25 m cells: a block of a 16 m window of 32 blocks is 2 × 2 cells.
    states = np.ones((64, 64), dtype=np.uint8)  # free
    states[:, 40:] = 2  # occupied from x = 10 m on
    states[10:12, 10:12] = 3  # one uncertain block
    w = gain.window_features(states, 0.25, (0.0, 0.0), [(8.0, 8.0)])
    assert w.shape == (1, gain.CHANNELS, gain.SIDE, gain.SIDE)
    np.testing.assert_allclose(w[0].sum(axis=0), 1.0, err_msg="the fractions of a block sum to 1")
    # The goal cell (32, 32) is the window's centre: block (16, 16); x = 10 m is block 16 + 4.
    assert (w[0, 2, :, 20:] == 1.0).all() and (w[0, 2, :, :20] == 0.0).all(), "occupied right of x = 10 m"
    assert w[0, 3, 16 - 11, 16 - 11] == 1.0, "the uncertain block, 11 blocks below-left of the centre"
    # Beyond the map is unknown: a goal at the corner sees three quarters of unknown.
    corner = gain.window_features(states, 0.25, (0.0, 0.0), [(0.0, 0.0)])
    assert corner[0, 0].mean() == pytest.approx(0.75)


def test_errors_score_a_perfect_and_a_mean_prediction() -> None:
    truth = np.array([1.0, 2.0, 3.0, 6.0])
    assert gain.errors(truth, truth) == {"mae_m2": 0.0, "relative_mae": 0.0, "r2": 1.0}
    assert gain.errors(np.full(4, truth.mean()), truth)["r2"] == pytest.approx(0.0)


@pytest.fixture(scope="module")
def data() -> tuple[gain.GainData, gain.GainData]:
    small = {"lidar": {"beams": 60}}
    return (gain.collect("office", episodes=2, steps=60, every=6, **small),
            gain.collect("office", episodes=1, seed_base=gain.VALIDATION_SEED_BASE, steps=60, every=6, **small))


def test_collected_clusters_are_labelled_by_the_truth(data: tuple[gain.GainData, gain.GainData]) -> None:
    train, _ = data
    k = len(train)
    assert k > 10, "two episodes of 60 steps hold clusters"
    assert train.windows.shape == (k, gain.CHANNELS, gain.SIDE, gain.SIDE) and train.scalars.shape == (k, gain.SCALARS)
    assert (train.revealed >= 0).all() and (train.estimate > 0).all()
    np.testing.assert_allclose(train.scalars[:, 0], np.log1p(train.estimate), rtol=1e-5)
    # A visit reveals what the lidar sees behind walls' limits, far less than the unknown disc.
    assert train.revealed.mean() < train.estimate.mean()


def test_fit_writes_a_model_that_loads_and_predicts(data: tuple[gain.GainData, gain.GainData], tmp_path: Path) -> None:
    train, validation = data
    record = gain.fit(train, validation, tmp_path, epochs=2)
    saved = json.loads((tmp_path / "gain.json").read_text())
    assert saved == record and saved["train_clusters"] == len(train)
    for key in ("learned", "estimate_fitted"):
        assert set(saved[key]) == {"mae_m2", "relative_mae", "r2"}
    net = gain.load(tmp_path)
    predicted = gain.predict(net, validation.windows, validation.scalars)
    assert predicted.shape == (len(validation),) and (predicted >= 0).all()
    assert record["learned"]["mae_m2"] == pytest.approx(float(np.mean(np.abs(predicted - validation.revealed))), rel=1e-5)


def test_the_learned_gain_agent_explores_deterministically() -> None:
    assert parse_agent("utility_learned:n=3") == ("utility_learned", {"n": 3.0})
    runs = [run_episode("office", 1, "utility_learned:n=2", seed=4, steps=40) for _ in range(2)]
    assert runs[0]["explored_fraction"] > 0.05
    assert runs[0]["explored_fraction"] == runs[1]["explored_fraction"], "same seed, same episode"


def test_the_learned_gain_replaces_each_clusters_area() -> None:
    env = frontier_gym.make("office", episode={"max_steps": 50})
    env.reset(seed=2)
    agent = gain.LearnedGainUtility(env, n=2.0)
    clusters = env.unwrapped.sim.frontier_clusters()
    predicted = agent.gains()
    assert len(predicted) == len(clusters) > 0
    assert not np.allclose(predicted, [c["gain"] for c in clusters]), "the prediction is not A(f) itself"
    action = np.asarray(agent.act(), dtype=np.float32)  # the baselines' velocity commands are float64
    assert env.action_space.contains(action), action


def test_the_simulators_windows_are_the_arrays_windows() -> None:
    # cluster_features reads windows from the simulator; window_features cuts them from an
    # array: the same cells, at a goal inside the map, near its edge and beyond it.
    env = frontier_gym.make("office", lidar={"beams": 60}, episode={"max_steps": 80})
    env.reset(seed=3)
    agent = gain.LearnedGainUtility(env, n=2.0)
    for _ in range(80):
        env.step(agent.act())
    sim = env.unwrapped.sim
    goals = [tuple(c["goal"]) for c in sim.frontier_clusters()] + [(0.1, 0.1), (19.9, 5.0), (-3.0, 50.0)]
    side = gain.SIDE * gain.block_cells(sim.resolution)
    windows = sim.cell_state_windows(goals, side)
    assert windows.shape == (len(goals), side, side) and windows.dtype == np.uint8
    np.testing.assert_array_equal(gain.pool(windows), gain.window_features(sim.cell_states(), sim.resolution, sim.origin, goals))
    assert (windows[-1] == 0).mean() > 0.5, "a point beyond the map sees mostly unknown"
    with pytest.raises(ValueError, match="side must be an integer in \\[1, 4096\\]"):
        sim.cell_state_windows(goals, 0)
    with pytest.raises(ValueError, match="finite"):
        sim.cell_state_windows([(float("nan"), 0.0)], 8)


@pytest.mark.parametrize(("scenario", "steps"), [("office", 80), ("cave", 40)])
def test_the_cores_block_fractions_are_the_pooled_windows(scenario: str, steps: int) -> None:
    # cluster_features pools in the core; its fractions must be numpy's, bit for bit (the
    # shipped gain was trained on numpy's), at goals inside the map, at its edges and beyond.
    env = frontier_gym.make(scenario, lidar={"beams": 60}, episode={"max_steps": steps}, action={"mode": "frontier"})
    env.reset(seed=7)
    for _ in range(steps - 1):
        env.step(int(np.flatnonzero(env.action_masks())[0]) if env.action_masks().any() else 0)
    sim = env.unwrapped.sim
    height, width = sim.shape
    far = (sim.origin[0] + width * sim.resolution, sim.origin[1] + height * sim.resolution)
    goals = [tuple(c["goal"]) for c in sim.frontier_clusters()] + [sim.origin, far, (-40.0, 3.0), (1e6, -1e6)]
    for block in (1, 3, gain.block_cells(sim.resolution)):
        windows = sim.cell_state_windows(goals, gain.SIDE * block)
        fractions = sim.cell_state_fractions(goals, gain.SIDE, block)
        assert fractions.dtype == np.float32 and fractions.shape == (len(goals), gain.CHANNELS, gain.SIDE, gain.SIDE)
        np.testing.assert_array_equal(fractions, gain.pool(windows), err_msg=f"block {block}")
        np.testing.assert_allclose(fractions.sum(axis=1), 1.0, rtol=1e-6)
    assert fractions[-1, 0].min() == 1.0, "a window beyond the map is all unknown"
    with pytest.raises(ValueError, match="block must be an integer in \\[1, 256\\], got 0"):
        sim.cell_state_fractions(goals, gain.SIDE, 0)
    with pytest.raises(ValueError, match="blocks × block must be at most 4096 cells, got 1024 × 8"):
        sim.cell_state_fractions(goals, 1024, 8)
    with pytest.raises(ValueError, match="finite"):
        sim.cell_state_fractions([(0.0, float("inf"))], 4, 2)


def test_utility_learned_takes_a_shipped_gain_by_name() -> None:
    from frontier_gym import models
    from frontier_gym.evaluation.evaluate import agent_label

    name = models.gains()[0]
    assert parse_agent(f"utility_learned:n=2,gain={name}") == ("utility_learned", {"n": 2.0, "gain": name})
    assert agent_label(f"utility_learned:gain={name}") == f"utility A/d^n, learned gain, n = 2, gain {name}"
    named = run_episode("office", 1, f"utility_learned:n=2,gain={name}", seed=4, steps=30)
    default = run_episode("office", 1, "utility_learned:n=2", seed=4, steps=30)
    if name == gain.SHIPPED.name:
        assert named["explored_fraction"] == default["explored_fraction"], "the default gain is the shipped one"
    with pytest.raises(ValueError, match="names a shipped learned gain: one of .*office-buildings.*, got 'nope'"):
        parse_agent("utility_learned:gain=nope")
    with pytest.raises(ValueError, match="unknown learned gain 'nope'"):
        models.gain_folder("nope")


def test_the_frontier_table_gets_the_learned_gain_as_a_column() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gain.LearnedGainObservation(frontier_gym.make("office", episode={"max_steps": 40}))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    sim = env.unwrapped.sim
    for _ in range(30):
        obs, *_ = env.step(env.action_space.sample())
    table = obs["frontiers"]
    assert table.shape == (16, 9) and env.observation_space.contains(obs)
    rows, clusters = sim.frontier_rows(), sim.frontier_clusters()
    assert 0 < len(rows) <= 16 and sorted(set(rows)) == sorted(rows)
    scale = 1.0 / (np.pi * 8.0**2)
    # Row k is cluster rows[k]: the table's own gain column says so.
    np.testing.assert_allclose(table[:len(rows), gain.GAIN_COLUMN], [clusters[j]["gain"] * scale for j in rows], rtol=1e-5)
    windows, scalars, _ = gain.cluster_features(sim)
    predicted = gain.predict(gain.load(), windows, scalars)[rows]
    np.testing.assert_allclose(table[:len(rows), 8], predicted * scale, rtol=1e-5)
    assert (table[len(rows):, 8] == 0).all() and (table[:len(rows), 8] > 0).any()


class _TableOnly(gymnasium.Env):  # type: ignore[type-arg]
    observation_space = gymnasium.spaces.Dict({"frontiers": gymnasium.spaces.Box(-1.0, 1.0, (4, 8))})
    action_space = gymnasium.spaces.Discrete(4)


@pytest.mark.parametrize(("make", "message"), [
    (lambda: frontier_gym.make("office", observation_format="flat"), "observation Dict with 'frontiers'"),
    (lambda: frontier_gym.make("office", observation_format="image"), "observation Dict with 'frontiers'"),
    (_TableOnly, "wraps a frontier_gym ExploreEnv, got _TableOnly"),
])
def test_the_learned_gain_column_refuses_what_it_cannot_extend(make, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gain.LearnedGainObservation(make())


def test_the_gain_without_caves_never_trained_on_the_generalisation_tracks_style() -> None:
    from frontier_gym import models
    from frontier_gym.evaluation import benchmark as bm

    record = json.loads((models.gain_folder("office-buildings-no-cave") / "gain.json").read_text())
    assert record["held_out_styles"] == [bm.HELD_OUT_STYLE], "the generalisation track's caves would not be unseen"
    assert record["learned"]["r2"] > record["estimate_fitted"]["r2"] + 0.3
    assert "/" not in record["map_dir"], "gain.json names the dataset by its folder, no path of the machine"
