"""Invariants that must hold after every step of long random episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frontier_gym
from conftest import DETECTORS, SCENARIOS, effective_config, rows_as_set, small_env

STEPS = 300


def _check_step_invariants(env, state: dict) -> None:
    sim = env.sim
    info = state["info"]
    # Entropy: incremental value == from-scratch recomputation (both exact fixed-point sums).
    assert sim.recompute_entropy() == pytest.approx(info["entropy"], rel=1e-12, abs=0.0)
    # Rewards (m², no penalties by default) telescope to the entropy removed since reset.
    expected = (sim.entropy_at_reset - info["entropy"]) * sim.resolution**2
    assert state["reward_sum"] == pytest.approx(expected, rel=1e-9, abs=1e-6)
    # Explored fraction: monotone, in [0, 1], and the known share of the explorable cells.
    f = info["explored_fraction"]
    assert 0.0 <= f <= 1.0
    assert f >= state["explored"]
    state["explored"] = f
    explorable = sim.explorable()
    known = sim.cell_states() != 0
    assert f == pytest.approx((known & explorable).sum() / explorable.sum(), abs=1e-12)
    # Frontier cells: the maintained set equals the brute-force definition.
    cells = sim.frontier_cells()
    ref = sim.reference_frontier_cells()
    assert rows_as_set(cells) == rows_as_set(ref)
    assert len(cells) == len(ref) == info["frontier_cells"]
    width = sim.shape[1]
    flat = cells[:, 1] * width + cells[:, 0]
    assert np.all(np.diff(flat) > 0), "frontier_cells must be ascending by flat index"
    assert info["frontier_clusters"] == len(sim.frontier_clusters())
    # Bookkeeping.
    assert info["path_length"] >= state["path"] - 1e-12
    state["path"] = info["path_length"]
    state["collisions"] += info["collisions"]
    assert info["total_collisions"] == state["collisions"]


def _run_invariant_episodes(env, steps: int, seed: int = 0) -> int:
    """Random actions for `steps` steps with every invariant checked after each; returns the
    number of rewarded steps."""
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    state = {"info": info, "reward_sum": 0.0, "explored": 0.0, "path": 0.0, "collisions": 0}
    _check_step_invariants(env, state)
    rewarded = 0
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        state["info"] = info
        state["reward_sum"] += reward
        rewarded += reward != 0.0
        _check_step_invariants(env, state)
        if terminated or truncated:
            seed += 1
            obs, info = env.reset(seed=seed)
            state = {"info": info, "reward_sum": 0.0, "explored": 0.0, "path": 0.0, "collisions": 0}
            _check_step_invariants(env, state)
    return rewarded


@pytest.mark.parametrize("detector", DETECTORS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_every_detector_matches_the_definition_full_size(name: str, detector: str) -> None:
    """Each backend's frontier set equals the brute-force definition after every step, on the
    full-size shipped worlds."""
    env = frontier_gym.make(name, frontier={"detector": detector})
    assert env.sim.detector == detector
    assert _run_invariant_episodes(env, 150, seed=7) > 10


@pytest.mark.parametrize("detector", DETECTORS)
def test_detector_invariants_with_flickering_cells(detector: str) -> None:
    """A weak sensor model and heavy noise make cells flip between free, uncertain and occupied
    (frontiers appear and vanish everywhere along the scan)."""
    env = small_env(
        "office",
        frontier={"detector": detector, "min_cluster_cells": 1},
        lidar={"noise_std": 0.3, "beams": 240},
        # one miss leaves a cell uncertain, two make it free: states change over many steps
        map={"p_hit": 0.53, "p_miss": 0.47, "p_min": 0.2, "p_max": 0.8,
             "free_threshold": 0.47, "occupied_threshold": 0.53},
    )
    _run_invariant_episodes(env, 200, seed=3)
    states = env.cell_states()
    assert (states == 3).any(), "the stress setting should produce uncertain cells"


def test_detectors_give_identical_episodes() -> None:
    """Observations must be bit-identical whichever detector produced the cells."""
    runs = []
    for detector in DETECTORS:
        env = small_env("cave", frontier={"detector": detector})
        env.action_space.seed(9)
        obs, _ = env.reset(seed=9)
        frames = [obs]
        for _ in range(80):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            frames.append({**obs, "reward": np.array(reward)})
            if terminated or truncated:
                break
        runs.append(frames)
    for other in runs[1:]:
        assert len(other) == len(runs[0])
        for a, b in zip(runs[0], other):
            for k in a:
                np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("name", SCENARIOS)
def test_invariants_over_random_episodes(name: str) -> None:
    env = small_env(name, lidar={"beams": 180})
    env.action_space.seed(1)
    seed = 0
    episodes = 0
    obs, info = env.reset(seed=seed)
    state = {"info": info, "reward_sum": 0.0, "explored": 0.0, "path": 0.0, "collisions": 0}
    assert env.sim.entropy_at_reset == info["entropy"]
    assert info["step"] == 0 and info["information_gain"] == 0.0
    _check_step_invariants(env, state)
    rewarded = 0
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert info["information_gain"] == reward  # default penalties are 0
        assert info["step"] == state["info"]["step"] + 1
        state["info"] = info
        state["reward_sum"] += reward
        rewarded += reward != 0.0
        _check_step_invariants(env, state)
        reason = frontier_gym.END_REASONS[info["end_reason"]]
        assert reason in {"no_frontier_left", "explored_threshold"} if terminated else reason in {"budget", "running"}
        assert truncated == (reason == "budget")
        if reason == "no_frontier_left":
            assert info["frontier_clusters"] == 0
        if reason == "explored_threshold":
            assert info["explored_fraction"] >= effective_config(env)["episode"]["explored_threshold"]
        if terminated or truncated:
            assert env.sim.done
            episodes += 1
            seed += 1
            obs, info = env.reset(seed=seed)
            state = {"info": info, "reward_sum": 0.0, "explored": 0.0, "path": 0.0, "collisions": 0}
            _check_step_invariants(env, state)
    assert rewarded > 10


def test_invariants_discrete_mode_full_size_office() -> None:
    env = frontier_gym.make("office", action={"mode": "discrete"}, lidar={"beams": 120})
    env.action_space.seed(4)
    _, info = env.reset(seed=4)
    state = {"info": info, "reward_sum": 0.0, "explored": 0.0, "path": 0.0, "collisions": 0}
    for _ in range(150):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        state["info"] = info
        state["reward_sum"] += reward
        _check_step_invariants(env, state)
        if terminated or truncated:
            break


def _min_wall_distance(truth: np.ndarray, origin, res: float, x: float, y: float, radius: float):
    """(pose cell occupied?, distance from (x, y) to the nearest occupied cell centre within a
    window of radius + 2 cells, inf if none). Off-map cells count as walls."""
    h, w = truth.shape
    ix = math.floor((x - origin[0]) / res)
    iy = math.floor((y - origin[1]) / res)
    inside = 0 <= ix < w and 0 <= iy < h
    in_wall = (not inside) or bool(truth[iy, ix])
    k = int(math.ceil(radius / res)) + 2
    xs = np.arange(ix - k, ix + k + 1)
    ys = np.arange(iy - k, iy + k + 1)
    gx, gy = np.meshgrid(xs, ys)
    on_map = (gx >= 0) & (gx < w) & (gy >= 0) & (gy < h)
    occ = np.ones(gx.shape, bool)
    occ[on_map] = truth[gy[on_map], gx[on_map]]
    cx = origin[0] + (gx + 0.5) * res
    cy = origin[1] + (gy + 0.5) * res
    d = np.hypot(cx - x, cy - y)[occ]
    return in_wall, (float(d.min()) if d.size else math.inf)


@pytest.mark.parametrize(
    ("name", "steps", "overrides"),
    [
        ("office", 3000, {}),
        ("cave", 1000, {}),
    ],
)
def test_robot_never_passes_through_walls(name: str, steps: int, overrides: dict) -> None:
    env = frontier_gym.make(
        name,
        lidar={"beams": 36},
        episode={"max_steps": steps + 1, "explored_threshold": 1.0, "end_without_frontiers": False},
        **overrides,
    )
    radius = effective_config(env)["robot"]["radius"]
    rng = np.random.default_rng(2024)
    env.reset(seed=2024)
    truth = env.ground_truth()
    res, origin = env.sim.resolution, env.sim.origin
    closest = math.inf
    collided_steps = 0
    action = np.zeros(2)
    for t in range(steps):
        if t % 20 == 0:  # persistent random commands, mostly forward: the robot meets walls
            action = np.array([rng.uniform(0.3, 1.0), rng.uniform(-1.0, 1.0)])
        _, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
        collided_steps += info["collisions"] > 0
        x, y, theta = env.robot_pose()
        assert math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)
        in_wall, dist = _min_wall_distance(truth, origin, res, x, y, radius)
        assert not in_wall, f"step {t}: pose ({x:.3f}, {y:.3f}) lies in an occupied cell"
        assert dist >= radius - 0.02, (
            f"step {t}: pose ({x:.3f}, {y:.3f}) is {dist:.3f} m from a wall cell centre "
            f"(radius {radius})"
        )
        closest = min(closest, dist)
    assert collided_steps > 0, "the test never drove the robot into a wall"
    assert closest < radius + res, "the robot never came close to a wall"
    assert info["path_length"] > 5.0


def test_collision_and_time_penalties_subtract() -> None:
    cp, tp = 2.5, 0.125
    env = small_env("office", reward={"collision_penalty": cp, "time_penalty": tp}, lidar={"beams": 60})
    env.reset(seed=6)
    rng = np.random.default_rng(6)
    hits = clear = 0
    total = 0.0
    penalties = 0.0
    action = np.array([1.0, 0.0])
    for t in range(250):
        if t % 25 == 0:
            action = np.array([1.0, rng.uniform(-0.3, 0.3)])
        _, reward, terminated, truncated, info = env.step(action)
        penalty = tp + (cp if info["collisions"] > 0 else 0.0)
        assert reward == pytest.approx(info["information_gain"] - penalty, abs=1e-9)
        hits += info["collisions"] > 0
        clear += info["collisions"] == 0
        total += reward
        penalties += penalty
        if terminated or truncated:
            break
    assert hits > 0 and clear > 0, (hits, clear)
    gain = (env.sim.entropy_at_reset - env.sim.info()["entropy"]) * env.sim.resolution**2
    assert total == pytest.approx(gain - penalties, rel=1e-9, abs=1e-6)


def test_time_penalty_alone() -> None:
    env = small_env("cave", reward={"time_penalty": 1.0})
    env.reset(seed=2)
    _, reward, *_, info = env.step(np.zeros(2))
    assert reward == pytest.approx(info["information_gain"] - 1.0, abs=1e-12)


# --- episode end ---------------------------------------------------------------------------


def test_terminates_when_no_frontier_is_left(tmp_path) -> None:
    from conftest import square_room, write_pgm, write_ros_yaml, write_scenario

    write_pgm(tmp_path / "room.pgm", square_room(80, 4))
    write_ros_yaml(tmp_path / "room.yaml", "room.pgm")
    toml = write_scenario(tmp_path / "room.toml", "room.yaml")
    env = frontier_gym.make(
        str(toml),
        robot={"spawn": [[2.0, 2.0, 0.0]]},
        lidar={"noise_std": 0.0, "beams": 720, "max_range": 10.0},
        episode={"explored_threshold": 1.0},
    )
    _, info = env.reset(seed=0)
    assert info["frontier_clusters"] == 0  # the whole closed room is seen from its centre
    assert info["explored_fraction"] > 0.99
    assert frontier_gym.END_REASONS[info["end_reason"]] == "running"
    _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert terminated and not truncated
    # The room may be all known too (explored_threshold = 1.0): no frontier left wins.
    assert frontier_gym.END_REASONS[info["end_reason"]] == "no_frontier_left"
    with pytest.raises(frontier_gym.StateError):
        env.step(np.zeros(2))


def test_terminates_at_the_explored_threshold() -> None:
    env = small_env("office", episode={"explored_threshold": 0.01})
    _, info = env.reset(seed=0)
    assert info["explored_fraction"] > 0.01
    _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert terminated and not truncated
    assert frontier_gym.END_REASONS[info["end_reason"]] == "explored_threshold"


def test_truncates_at_max_steps_and_sets_done() -> None:
    env = small_env("office", episode={"max_steps": 7, "explored_threshold": 1.0})
    env.reset(seed=0)
    for t in range(1, 8):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        assert info["step"] == t
        assert truncated == (t == 7) and not terminated
        assert env.sim.done == (t == 7)
        assert frontier_gym.END_REASONS[info["end_reason"]] == ("budget" if t == 7 else "running")


# --- several robots (Simulator level) ------------------------------------------------------


def test_several_robots_keep_apart_and_invariants_hold() -> None:
    from frontier_gym import Simulator

    n = 3
    sim = Simulator("office", {"robot": {"count": n}, "world": {"width": 8.0, "height": 8.0}, "lidar": {"beams": 120}})
    sim.reset(0)
    assert sim.num_robots == n and sim.poses().shape == (n, 3)
    radius = effective_config(sim)["robot"]["radius"]
    rng = np.random.default_rng(0)
    closest = math.inf
    for t in range(600):
        if t % 15 == 0:
            actions = np.column_stack([rng.uniform(0.3, 1.0, n), rng.uniform(-1.0, 1.0, n)])
        _, terminated, truncated, info = sim.step(actions)
        p = sim.poses()
        for i in range(n):
            for j in range(i + 1, n):
                closest = min(closest, math.hypot(p[i, 0] - p[j, 0], p[i, 1] - p[j, 1]))
        assert sim.recompute_entropy() == pytest.approx(info["entropy"], rel=1e-12)
        assert rows_as_set(sim.frontier_cells()) == rows_as_set(sim.reference_frontier_cells())
        assert info["collisions"] <= n
        if terminated or truncated:
            sim.reset(t + 1)
    assert closest >= 2 * radius - 0.02, closest
    for i in range(n):
        obs = sim.observe(i)
        assert obs["map"][4].max() == 255
        ranges, _, _ = sim.scan(i)
        assert len(ranges) == 120
    with pytest.raises(frontier_gym.ActionError):
        sim.step(np.zeros((1, 2)))
