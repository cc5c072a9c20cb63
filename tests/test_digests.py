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
from frontier_gym.envs.explore import ExploreEnv
from frontier_gym.envs.parallel import ExploreParallelEnv
from frontier_gym.envs.vector import ExploreVectorEnv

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


def _final_rows(obs: dict[str, np.ndarray], info: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The last observation and info of every world, stacked (Gymnasium's ``final_obs`` is an
    object array, None where a world did not end: there the step's own rows are the last)."""
    ended = info["_final_obs"]
    final_obs = {
        k: np.stack([info["final_obs"][i][k] if ended[i] else obs[k][i] for i in range(len(ended))]) for k in OBS_KEYS
    }
    final_info = {k: np.where(ended, info["final_info"][k], info[k]) for k in VECTOR_INFO_KEYS}
    return final_obs, final_info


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
            final_obs, final_info = _final_rows(obs, info)
            d.obs(final_obs)
            d.info(final_info, VECTOR_INFO_KEYS)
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
        # Reset infos carry robot_rewards as zeros (TorchRL needs the same keys as a step's);
        # the digest was taken without them.
        assert not infos[a]["robot_rewards"].any()
        d.info(infos[a], tuple(k for k in INFO_KEYS if k != "robot_rewards"))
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
    from frontier_gym.sb3.vec_env import ExploreVecEnv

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
    "office-velocity": "ab3c436b7d9c34268f60895b77de5d70034fc0386191eeeb48d5e2b25b6f9fba",
    "office-discrete": "38360a6a5b7181cbea8f13ae7bc71e80fcac5bc5008405930c4853bc0a274fe5",
    "office-frontier": "1e5e341b9d48d89fa085d777eb80854c72e7f53830ec467f424c59954d8cb3bf",
    "office-waypoint": "06a65e3f5fa05baddfb3e7807caa38cd766de8a8ca0ac0496de54d2800fb3666",
    "hotel-frontier": "c117f15daf005500dac2d82b178136168757ccc5ed63c4f3ba2871d702297098",
    "vector-NextStep": "9d614956deed7a565bfa67beec9f1306410b0d14fb8d282e3b1bb9a66980ee3c",
    "vector-SameStep": "1d397568dc894cce341ec997b473d604486f43b2ac598ebd3595d77a21394af5",
    "parallel-hotel": "2cbf7c479deac4132c41b91babee4299d730d147a0f04422ccdf07946a32bf9e",
    "sb3-office": "ddc1ea09ecdff2242ab826eca54f8d2cedd041182918340486ca016962430137",
}
