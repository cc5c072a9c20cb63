"""Map sharing modes (``map.sharing``) and the per-map WFD-IP detector, through the bindings."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import frontier_gym
from frontier_gym import ConfigError
from frontier_gym.envs.parallel import ExploreParallelEnv

SMALL = {"world": {"width": 10.0, "height": 10.0}, "episode": {"max_steps": 60}}
UNKNOWN = -32768


def _make(sharing: str, robots: int = 2, **kw):
    overrides = {**SMALL, **kw}
    overrides["map"] = {"sharing": sharing, **overrides.get("map", {})}
    return ExploreParallelEnv("office", robots=robots, **overrides)


def test_sharing_is_validated_naming_the_field_and_values() -> None:
    with pytest.raises(ConfigError, match=r"map\.sharing.*individual"):
        frontier_gym.parallel_env("office", map={"sharing": "radio"})
    with pytest.raises(ConfigError, match=r"map\.comm_range"):
        frontier_gym.parallel_env("office", map={"sharing": "comm_range", "comm_range": -1.0})


def test_wfd_ip_is_a_listed_exact_detector() -> None:
    assert "wfd_ip" in frontier_gym.frontier_detectors(exact_only=True)


@pytest.mark.parametrize("sharing", ["individual", "comm_range"])
def test_parallel_api_with_a_map_per_robot(sharing: str) -> None:
    parallel_api_test(_make(sharing), num_cycles=40)


@pytest.mark.parametrize("detector", ["wfd_ip", "local", "ffd"])
@pytest.mark.parametrize("sharing", ["individual", "comm_range"])
def test_every_map_is_exact_after_every_step(sharing: str, detector: str) -> None:
    env = _make(sharing, robots=3, frontier={"detector": detector}, map={"comm_range": 4.0})
    env.reset(seed=4)
    sim = env.sim
    assert sim.map_sharing == sharing
    rng = np.random.default_rng(1)
    met = 0
    for t in range(60):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, terms, truncs, infos = env.step(actions)
        for r in range(3):
            np.testing.assert_array_equal(sim.frontier_cells(r), sim.reference_frontier_cells(r), f"step {t}")
            assert sim.map_entropy(r) == pytest.approx(sim.recompute_entropy(r), abs=1e-6)
        poses = sim.poses()
        if sharing == "comm_range":
            for i in range(3):
                for j in range(i + 1, 3):
                    if np.hypot(*(poses[i, :2] - poses[j, :2])) <= 4.0:
                        met += 1
                        np.testing.assert_array_equal(sim.belief_logodds(i), sim.belief_logodds(j))
        if any(terms.values()) or any(truncs.values()):
            break
    assert sharing != "comm_range" or met > 0


def test_individual_maps_differ_and_robot_arguments_are_checked() -> None:
    env = _make("individual")
    env.reset(seed=2)
    for _ in range(5):
        env.step({a: np.array([0.0, 1.0], np.float32) for a in env.agents})
    sim = env.sim
    a, b = sim.belief_logodds(0), sim.belief_logodds(1)
    assert a.shape == b.shape and not np.array_equal(a, b)
    assert np.array_equal(sim.belief_logodds(), a), "robot 0 is the default"
    assert sim.cell_states(1).shape == a.shape
    # Robot 1's clusters are made of robot 1's frontier cells, which differ from robot 0's.
    ones = {(int(x), int(y)) for c in sim.frontier_clusters(1) for x, y in c["cells"]}
    assert ones and ones <= {(int(x), int(y)) for x, y in sim.frontier_cells(1)}
    assert not np.array_equal(sim.frontier_cells(0), sim.frontier_cells(1))
    with pytest.raises(IndexError, match="robot index 2"):
        sim.belief_logodds(2)
    with pytest.raises(IndexError, match="robot index 5"):
        sim.frontier_cells(5)


def test_team_reward_is_the_sum_of_each_maps_entropy_drop() -> None:
    env = _make("individual", reward="individual")
    env.reset(seed=5)
    sim = env.sim
    area = sim.resolution**2
    rng = np.random.default_rng(0)
    for t in range(20):
        before = [sim.map_entropy(r) for r in range(2)]
        _, rewards, _, _, infos = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
        drops = [(before[r] - sim.map_entropy(r)) * area for r in range(2)]
        assert [rewards[a] for a in env.agents] == pytest.approx(drops, abs=1e-9), f"step {t}"
        assert infos["robot_0"]["information_gain"] == pytest.approx(sum(drops), abs=1e-9)


def test_same_seed_same_episode_with_merging() -> None:
    def run() -> list[np.ndarray]:
        env = _make("comm_range", robots=3, frontier={"detector": "wfd_ip"}, map={"comm_range": 4.0})
        env.reset(seed=8)
        rng = np.random.default_rng(3)
        out = []
        for _ in range(40):
            _, rewards, _, _, _ = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
            out.append(np.array([rewards[a] for a in env.agents]))
        out.extend(env.sim.belief_logodds(r) for r in range(3))
        return out

    for x, y in zip(run(), run()):
        np.testing.assert_array_equal(x, y)


def test_eval_runs_a_scenario_file_with_merged_maps(tmp_path) -> None:
    # `eval` takes no config overrides; a scenario file sets the sharing mode.
    import json
    import subprocess
    import sys

    scenario = tmp_path / "merging.toml"
    scenario.write_text(
        '[world]\ngenerator = "rooms"\nwidth = 10.0\nheight = 10.0\n'
        '[robot]\ncount = 2\n[map]\nsharing = "comm_range"\ncomm_range = 5.0\n'
    )
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "eval", "--scenario", str(scenario), "--agent", "utility:n=1",
         "--seeds", "0", "--steps", "100", "--out", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    runs = json.loads((tmp_path / "out" / "runs.json").read_text())
    assert len(runs) == 1 and runs[0]["explored_fraction"] > 0.3


@pytest.mark.parametrize("sharing", ["team", "individual", "comm_range"])
def test_evaluation_counts_what_any_robot_knows(sharing: str) -> None:
    from frontier_gym.evaluation.evaluate import _regions

    env = _make(sharing, map={"comm_range": 3.0})
    env.reset(seed=6)
    rng = np.random.default_rng(2)
    for _ in range(30):
        _, _, _, _, infos = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
    sim = env.sim
    explorable_m2 = np.count_nonzero(sim.explorable()) * sim.resolution**2
    expected = infos["robot_0"]["explored_fraction"] * explorable_m2
    assert _regions(env)["explored_m2"] == pytest.approx(expected, rel=1e-9)
