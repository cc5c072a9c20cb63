"""Read access to the belief map, ground truth, frontiers, poses and scans, checked with numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frontier_gym
from conftest import SCENARIOS, effective_config, rows_as_set

UNKNOWN = -32768
SCALE = 128.0  # log-odds units per nat


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@pytest.fixture(params=SCENARIOS)
def explored_env(request):
    """An env of each scenario after some steps, so every cell state occurs."""
    env = frontier_gym.make(request.param)
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(40):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    return env


def _free_edge_neighbour(states: np.ndarray) -> np.ndarray:
    """bool (H, W): some edge-neighbour (4-neighbourhood, on the map) is free."""
    free = np.pad(states == 1, 1, constant_values=False)
    h, w = states.shape
    out = np.zeros((h, w), bool)
    for dx, dy in ((0, -1), (-1, 0), (1, 0), (0, 1)):
        out |= free[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
    return out


def test_belief_logodds(explored_env) -> None:
    sim = explored_env.sim
    lo = explored_env.belief_logodds()
    assert lo.dtype == np.int16 and lo.shape == sim.shape
    np.testing.assert_array_equal(lo, sim.belief_logodds())
    assert (lo == UNKNOWN).any() and (lo != UNKNOWN).any()
    m = effective_config(explored_env)["map"]
    known = lo[lo != UNKNOWN]
    assert known.min() >= round(_logit(m["p_min"]) * SCALE)
    assert known.max() <= round(_logit(m["p_max"]) * SCALE)
    # fresh arrays, writable by the user without touching the simulator
    lo[:] = 0
    assert (sim.belief_logodds() == UNKNOWN).any()


def test_cell_states_consistent_with_logodds(explored_env) -> None:
    sim = explored_env.sim
    states = explored_env.cell_states()
    lo = sim.belief_logodds()
    assert states.dtype == np.uint8 and states.shape == sim.shape
    assert set(np.unique(states)) <= {0, 1, 2, 3}
    assert {0, 1, 2} <= set(np.unique(states))  # unknown, free and occupied all occur
    m = effective_config(explored_env)["map"]
    free_below = round(_logit(m["free_threshold"]) * SCALE)
    occupied_above = round(_logit(m["occupied_threshold"]) * SCALE)
    expected = np.full(lo.shape, 3, np.uint8)
    expected[lo < free_below] = 1
    expected[lo > occupied_above] = 2
    expected[lo == UNKNOWN] = 0
    np.testing.assert_array_equal(states, expected)


def test_belief_probability(explored_env) -> None:
    sim = explored_env.sim
    p = explored_env.belief_probability()
    lo = sim.belief_logodds()
    states = sim.cell_states()
    assert p.dtype == np.float32 and p.shape == sim.shape
    assert np.all((p > 0) & (p < 1))
    assert np.all(p[lo == UNKNOWN] == 0.5)
    known = lo != UNKNOWN
    np.testing.assert_allclose(p[known], 1.0 / (1.0 + np.exp(-lo[known] / SCALE)), rtol=1e-6)
    m = effective_config(explored_env)["map"]
    assert np.all(p[states == 1] < m["free_threshold"] + 1e-3)
    assert np.all(p[states == 2] > m["occupied_threshold"] - 1e-3)


def test_ground_truth_and_explorable(explored_env) -> None:
    sim = explored_env.sim
    truth = explored_env.ground_truth()
    assert truth.dtype == np.bool_ and truth.shape == sim.shape
    assert truth.any() and not truth.all()
    explorable = sim.explorable()
    assert explorable.dtype == np.bool_ and explorable.shape == sim.shape
    assert not (explorable & truth).any()  # explorable cells are free
    x, y, _ = explored_env.robot_pose()
    ox, oy = sim.origin
    ix, iy = int((x - ox) // sim.resolution), int((y - oy) // sim.resolution)
    assert explorable[iy, ix]  # axis 0 is y


@pytest.mark.parametrize("name", SCENARIOS)
def test_noise_free_belief_agrees_with_ground_truth(name: str) -> None:
    """Without range noise every occupied belief cell is a wall and every free one is free."""
    env = frontier_gym.make(name, lidar={"noise_std": 0.0})
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(40):
        env.step(env.action_space.sample())
    states, truth = env.cell_states(), env.ground_truth()
    assert (states == 2).any() and (states == 1).any()
    assert truth[states == 2].all()
    assert not truth[states == 1].any()


def test_frontier_cells_match_the_definition(explored_env) -> None:
    sim = explored_env.sim
    cells = explored_env.frontier_cells()
    assert cells.dtype == np.int64 and cells.ndim == 2 and cells.shape[1] == 2
    assert len(cells) > 0
    states = sim.cell_states()
    h, w = states.shape
    assert np.all((cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h))
    expected = (states == 0) & _free_edge_neighbour(states)
    ys, xs = np.nonzero(expected)
    assert rows_as_set(cells) == set(zip(xs.tolist(), ys.tolist()))
    assert rows_as_set(sim.reference_frontier_cells()) == rows_as_set(cells)


def test_frontier_clusters(explored_env) -> None:
    sim = explored_env.sim
    clusters = explored_env.frontier_clusters()
    assert len(clusters) == sim.info()["frontier_clusters"] > 0
    frontier = rows_as_set(sim.frontier_cells())
    states = sim.cell_states()
    min_cells = effective_config(explored_env)["frontier"]["min_cluster_cells"]
    res, (ox, oy) = sim.resolution, sim.origin
    seen: set[tuple[int, int]] = set()
    firsts = []
    for c in clusters:
        cells = c["cells"]
        assert cells.dtype == np.int64 and cells.shape[1] == 2
        s = rows_as_set(cells)
        assert len(s) == len(cells) >= min_cells
        assert s <= frontier
        assert not (s & seen), "clusters overlap"
        seen |= s
        gx, gy = c["goal_cell"]
        assert states[gy, gx] == 1, "goal_cell must be a free cell"
        assert c["goal"] == pytest.approx((ox + (gx + 0.5) * res, oy + (gy + 0.5) * res), abs=res)
        # the goal is next to the cluster (8-neighbour of one of its cells)
        d = np.abs(cells - np.array([gx, gy])).max(axis=1)
        assert d.min() == 1
        cx, cy = c["centroid"]
        mean = (cells + 0.5).mean(axis=0) * res + np.array([ox, oy])
        assert (cx, cy) == pytest.approx(tuple(mean), abs=res)
        assert c["length"] == pytest.approx(len(cells) * res), "length: one cell side per cell"
        # A(f) counts unknown area near the goal: the cluster's own unknown cells at least, and
        # never more than the map's unknown area.
        assert 0 < c["gain"] <= np.count_nonzero(states == 0) * res**2, c["gain"]
        flat = cells[:, 1] * sim.shape[1] + cells[:, 0]
        firsts.append(int(flat.min()))
    assert firsts == sorted(firsts), "clusters are ordered by smallest cell index"


def test_clusters_are_8_connected_components() -> None:
    env = frontier_gym.make("office", frontier={"min_cluster_cells": 1})
    env.reset(seed=3)
    for _ in range(10):
        env.step(env.action_space.sample())
    clusters = env.frontier_clusters()
    frontier = rows_as_set(env.frontier_cells())
    union = set().union(*(rows_as_set(c["cells"]) for c in clusters))
    assert union == frontier  # with min_cluster_cells = 1 every frontier cell is in a cluster
    for c in clusters:
        s = rows_as_set(c["cells"])
        start = next(iter(s))
        todo, comp = [start], {start}
        while todo:
            x, y = todo.pop()
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    n = (x + dx, y + dy)
                    if n in frontier and n not in comp:
                        comp.add(n)
                        todo.append(n)
        assert comp == s


def test_scan(explored_env) -> None:
    sim = explored_env.sim
    lidar = effective_config(explored_env)["lidar"]
    ranges, angles, returned = sim.scan()
    assert ranges.dtype == np.float32 and angles.dtype == np.float64 and returned.dtype == np.bool_
    assert ranges.shape == angles.shape == returned.shape == (lidar["beams"],)
    assert np.all((ranges >= 0) & (ranges <= lidar["max_range"]))
    assert np.all(ranges[~returned] == np.float32(lidar["max_range"]))
    assert returned.any()
    fov = math.radians(lidar["fov_deg"])
    assert np.all(np.diff(angles) > 0)
    assert angles[0] == pytest.approx(-fov / 2 if lidar["fov_deg"] < 360 else -math.pi)
    span = angles[-1] - angles[0]
    expected_span = fov if lidar["fov_deg"] < 360 else fov * (1 - 1 / lidar["beams"])
    assert span == pytest.approx(expected_span)


@pytest.mark.parametrize("beams", [1, 7, 90])
def test_scan_length_follows_lidar_beams(beams: int) -> None:
    env = frontier_gym.make("cave", lidar={"beams": beams})
    env.reset(seed=0)
    ranges, angles, returned = env.sim.scan()
    assert len(ranges) == len(angles) == len(returned) == beams


def test_poses_and_state(explored_env) -> None:
    sim = explored_env.sim
    poses = sim.poses()
    assert poses.dtype == np.float64 and poses.shape == (1, 3)
    np.testing.assert_array_equal(explored_env.robot_pose(), poses[0])
    obs = sim.observe(0)
    theta = poses[0, 2]
    assert obs["state"][0] == pytest.approx(math.cos(theta), abs=1e-6)
    assert obs["state"][1] == pytest.approx(math.sin(theta), abs=1e-6)


def test_properties(explored_env) -> None:
    sim = explored_env.sim
    cfg = effective_config(explored_env)
    h, w = sim.shape
    assert sim.resolution == pytest.approx(cfg["world"]["resolution"])
    assert (w * sim.resolution, h * sim.resolution) == pytest.approx((cfg["world"]["width"], cfg["world"]["height"]))
    assert sim.origin == (0.0, 0.0)
    assert sim.num_robots == 1
    assert sim.max_steps == cfg["episode"]["max_steps"]
    assert sim.detector == cfg["frontier"]["detector"]
    assert sim.name == cfg["name"]
    assert sim.discrete_actions[0] == "forward" and len(sim.discrete_actions) == 5
    shapes = sim.observation_shape()
    obs = sim.observe()
    assert {k: v.shape for k, v in obs.items()} == shapes
    assert sim.info()["step"] >= 1
