"""Recorded digests of seeded episodes through the public Python API.

Each test plays a seeded episode with actions from a seeded numpy generator and hashes what the
API returns: the observation arrays (dtype, shape and bytes), rewards, ``terminated`` /
``truncated`` and the info values of the keys listed in ``INFO_KEYS`` (in that order). Keys
added to ``info`` later are left out, so the digests pin the behaviour, not the info layout; a
change of any digest means an episode changed.

To re-record after an intended change of behaviour, run with ``FRONTIER_GYM_PRINT_DIGESTS=1``
and ``-s``: every test prints its digest.
"""

from __future__ import annotations

import hashlib
import os
from typing import Any

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import frontier_gym
from frontier_gym.env import ExploreEnv
from frontier_gym.multi import ExploreParallelEnv
from frontier_gym.vector import ExploreVectorEnv

#: The info keys of a step, in hashing order (``robot_gains``, ``robot_rewards`` are per robot).
INFO_KEYS = (
    "explored_fraction",
    "entropy",
    "information_gain",
    "robot_gains",
    "robot_rewards",
    "collisions",
    "total_collisions",
    "path_length",
    "overlap_area",
    "overlap_fraction",
    "frontier_cells",
    "frontier_clusters",
    "changed_cells",
    "step",
)
#: The columns of the vector env's infos that it has had from the start.
VECTOR_INFO_KEYS = (
    "explored_fraction",
    "entropy",
    "information_gain",
    "collisions",
    "total_collisions",
    "path_length",
    "frontier_cells",
    "frontier_clusters",
    "changed_cells",
    "step",
)
OBS_KEYS = ("map", "global_map", "frontiers", "state")


class Digest:
    def __init__(self) -> None:
        self._h = hashlib.sha256()

    def tag(self, s: str) -> None:
        self._h.update(s.encode() + b"\0")

    def array(self, a: Any) -> None:
        a = np.ascontiguousarray(a)
        self.tag(f"{a.dtype.str}{a.shape}")
        self._h.update(a.tobytes())

    def numbers(self, v: Any) -> None:
        # Values, not their Python/numpy types: an int stored as int64 or float64 hashes alike.
        self.array(np.asarray(v, dtype=np.float64))

    def obs(self, obs: dict[str, np.ndarray]) -> None:
        for k in OBS_KEYS:
            self.tag(k)
            self.array(obs[k])

    def info(self, info: dict[str, Any], keys: tuple[str, ...]) -> None:
        for k in keys:
            if k in info:
                self.tag(k)
                self.numbers(info[k])

    def hexdigest(self) -> str:
        return self._h.hexdigest()


def _check(name: str, got: str) -> None:
    if os.environ.get("FRONTIER_GYM_PRINT_DIGESTS"):
        print(f'    "{name}": "{got}",')
    assert got == DIGESTS.get(name), f"episode {name} changed: digest {got}"


def _random_action(mode: str, rng: np.random.Generator, n: int) -> Any:
    if mode in ("discrete", "frontier"):
        return int(rng.integers(0, n))
    return rng.uniform(-1.0, 1.0, size=2).astype(np.float32)


SINGLE_CASES = [("office", m) for m in ("velocity", "discrete", "frontier", "waypoint")] + [("hotel", "frontier")]


@pytest.mark.parametrize(("scenario", "mode"), SINGLE_CASES)
def test_single_env_episode(scenario: str, mode: str) -> None:
    # The hotel is a two-robot scenario; its first spawn pose keeps one robot.
    robot = {"count": 1, "spawn": [[1.5, 2.0, 0.0]]} if scenario == "hotel" else {}
    env = ExploreEnv(scenario, action={"mode": mode}, episode={"max_steps": 60}, robot=robot)
    rng = np.random.default_rng(7)
    d = Digest()
    obs, info = env.reset(seed=2024)
    d.obs(obs)
    d.info(info, INFO_KEYS)
    n = int(getattr(env.action_space, "n", 0))
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(_random_action(mode, rng, n))
        steps += 1
        d.obs(obs)
        d.numbers([reward, terminated, truncated])
        d.info(info, INFO_KEYS)
        if terminated or truncated:
            break
    assert steps <= 60
    _check(f"{scenario}-{mode}", d.hexdigest())


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_episodes(mode: AutoresetMode) -> None:
    n = 3
    vec = ExploreVectorEnv(n, "office", threads=2, autoreset_mode=mode, episode={"max_steps": 9})
    rng = np.random.default_rng(11)
    d = Digest()
    obs, info = vec.reset(seed=5)
    d.obs(obs)
    d.info(info, VECTOR_INFO_KEYS)
    ended = 0
    for _ in range(22):  # two episode ends per world
        actions = rng.uniform(-1.0, 1.0, size=(n, 2)).astype(np.float32)
        obs, reward, terminated, truncated, info = vec.step(actions)
        d.obs(obs)
        d.numbers(reward)
        d.numbers(terminated)
        d.numbers(truncated)
        d.info(info, VECTOR_INFO_KEYS + tuple("_" + k for k in VECTOR_INFO_KEYS))
        if "final_obs" in info:
            d.tag("final")
            d.numbers(info["_final_obs"])
            d.obs(info["final_obs"])
            d.info(info["final_info"], VECTOR_INFO_KEYS)
        ended += int((terminated | truncated).sum())
    assert ended == 2 * n
    _check(f"vector-{mode.value}", d.hexdigest())


def test_parallel_env_episode() -> None:
    env = ExploreParallelEnv("hotel", action={"mode": "frontier"}, episode={"max_steps": 40})
    rng = np.random.default_rng(3)
    d = Digest()
    obs, infos = env.reset(seed=99)
    for a in env.possible_agents:
        d.obs(obs[a])
        d.info(infos[a], INFO_KEYS)
    n = int(env.action_space(env.possible_agents[0]).n)
    while env.agents:
        actions = {a: int(rng.integers(0, n)) for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for a in env.possible_agents:
            d.obs(obs[a])
            d.numbers([rewards[a], terms[a], truncs[a]])
            d.info(infos[a], INFO_KEYS)
    _check("parallel-hotel", d.hexdigest())


def test_sb3_vec_env_episodes() -> None:
    pytest.importorskip("stable_baselines3")
    from frontier_gym.sb3 import ExploreVecEnv

    n = 2
    venv = ExploreVecEnv(n, "office", action={"mode": "discrete"}, episode={"max_steps": 8})
    venv.seed(17)
    rng = np.random.default_rng(5)
    d = Digest()
    d.obs(venv.reset())
    for i in range(n):
        d.info(venv.reset_infos[i], VECTOR_INFO_KEYS)
    dones_seen = 0
    for _ in range(18):
        obs, reward, dones, infos = venv.step(rng.integers(0, 5, size=n))
        d.obs(obs)
        d.numbers(reward)
        d.numbers(dones)
        for i in range(n):
            d.info(infos[i], VECTOR_INFO_KEYS + ("TimeLimit.truncated",))
            if "terminal_observation" in infos[i]:
                d.tag(f"terminal {i}")
                d.obs(infos[i]["terminal_observation"])
        dones_seen += int(dones.sum())
    assert dones_seen == 2 * n
    _check("sb3-office", d.hexdigest())


def test_digests_cover_every_action_mode() -> None:
    assert {m for _, m in SINGLE_CASES} == {"velocity", "discrete", "frontier", "waypoint"}
    assert "hotel" in frontier_gym.builtin_scenarios()


DIGESTS = {
    "office-velocity": "140bde5b14073bd9c0ace89f0842ad9e063088b02b5db2756da2bda2986eb22d",
    "office-discrete": "cbc12df694a58bd687c738503d12dedced32332de76ba8298f21e96be13c9657",
    "office-frontier": "e27542d083d819e7a1b93563de9281b6a77cc549b6668e078ad82c41923ebc59",
    "office-waypoint": "4d1037e93846596ff3d6f1b109ce482373d9d94383b0317bd2504b9e60ae196c",
    "hotel-frontier": "d1404500ec14d143c96cb61f5f2bee1a223ec6fcbf0a22e3fbe234e67ced4aa5",
    "vector-NextStep": "120614221e83a5f97a342a868f831cbd3293d1835442fee4bb60714a5ba26746",
    "vector-SameStep": "7e28fd478ccd0d697d34a96e0dbf21604ed3f8be34f00e4584ac0aa4ad616daa",
    "parallel-hotel": "af49fd7dd293522e5e9741ebc7d4e03ee57fa81f152c3fc4510c92cfdd54fe55",
    "sb3-office": "ca075b1465def6748667872b9de02ecfd0e184391fb1b7d9da50a4b6183ccc7e",
}
