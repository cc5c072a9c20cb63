"""Same seed and actions ⇒ bit-identical episodes; different seeds ⇒ different episodes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import frontier_gym
from conftest import ACTION_MODES, SCENARIOS, small_env

STEPS = 200


def _strip(info: dict[str, Any]) -> dict[str, Any]:
    assert "timings" not in info, "wall-clock timings are opt-in (info_timings=True)"
    return info


def _rollout(env: Any, seed: int, steps: int = STEPS) -> list[tuple[Any, ...]]:
    """(obs, reward, terminated, truncated, info) records of seeded random actions, resetting
    with derived seeds when an episode ends."""
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs, 0.0, False, False, _strip(info))]
    episode = 0
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append((obs, reward, terminated, truncated, _strip(info)))
        if terminated or truncated:
            episode += 1
            obs, info = env.reset(seed=seed + 1000 * episode)
            out.append((obs, 0.0, False, False, _strip(info)))
    return out


def _assert_same(a: list[tuple[Any, ...]], b: list[tuple[Any, ...]]) -> None:
    assert len(a) == len(b)
    for t, (ra, rb) in enumerate(zip(a, b)):
        oa, ob = ra[0], rb[0]
        assert oa.keys() == ob.keys()
        for k in oa:
            assert oa[k].dtype == ob[k].dtype
            np.testing.assert_array_equal(oa[k], ob[k], err_msg=f"t={t} obs[{k}]")
        assert ra[1] == rb[1], f"t={t} reward {ra[1]!r} != {rb[1]!r}"  # bit-identical
        assert ra[2:4] == rb[2:4], f"t={t}"
        assert ra[4] == rb[4], f"t={t} info"


@pytest.mark.parametrize("mode", ACTION_MODES)
@pytest.mark.parametrize("name", SCENARIOS)
def test_same_seed_same_episode(name: str, mode: str) -> None:
    a = _rollout(small_env(name, mode), seed=11)
    b = _rollout(small_env(name, mode), seed=11)
    _assert_same(a, b)
    assert any(r[1] != 0.0 for r in a)  # the episode actually did something


def test_same_env_reset_with_same_seed_repeats() -> None:
    """Reusing one env (dirty state from the first rollout) gives the same episode again."""
    env = small_env("office")
    a = _rollout(env, seed=5, steps=60)
    b = _rollout(env, seed=5, steps=60)
    _assert_same(a, b)


def test_same_seed_same_poses_and_scans() -> None:
    envs = [small_env("cave", lidar={"noise_std": 0.05}) for _ in range(2)]
    for e in envs:
        e.action_space.seed(0)
        e.reset(seed=99)
    for _ in range(30):
        act = envs[0].action_space.sample()
        envs[1].action_space.sample()
        for e in envs:
            e.step(act)
        np.testing.assert_array_equal(envs[0].sim.poses(), envs[1].sim.poses())
        for x, y in zip(envs[0].sim.scan(), envs[1].sim.scan()):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(envs[0].belief_logodds(), envs[1].belief_logodds())


@pytest.mark.parametrize("name", SCENARIOS)
def test_different_seeds_different_first_observation(name: str) -> None:
    env = frontier_gym.make(name)
    obs_a, _ = env.reset(seed=1)
    truth_a = env.ground_truth()
    pose_a = env.robot_pose()
    obs_b, _ = env.reset(seed=2)
    truth_b = env.ground_truth()
    pose_b = env.robot_pose()
    assert not np.array_equal(truth_a, truth_b)
    assert not np.array_equal(pose_a, pose_b)
    assert any(not np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)


def test_unseeded_resets_differ() -> None:
    env = frontier_gym.make("office")
    env.reset(seed=3)
    first, _ = env.reset()
    truth_1, pose_1 = env.ground_truth(), env.robot_pose()
    second, _ = env.reset()
    truth_2, pose_2 = env.ground_truth(), env.robot_pose()
    assert not (np.array_equal(truth_1, truth_2) and np.array_equal(pose_1, pose_2))
    assert not np.array_equal(first["state"], second["state"])


def test_unseeded_resets_follow_the_seeded_stream() -> None:
    """reset(seed=s) followed by unseeded resets is reproducible (Gymnasium's np_random)."""
    poses = []
    for _ in range(2):
        env = frontier_gym.make("office")
        env.reset(seed=8)
        env.reset()
        env.reset()
        poses.append(env.robot_pose())
    np.testing.assert_array_equal(poses[0], poses[1])


def test_fixed_world_seed_fixes_the_ground_truth() -> None:
    env = frontier_gym.make("office", world={"seed": 5})
    env.reset(seed=1)
    truth_1, pose_1 = env.ground_truth(), env.robot_pose()
    env.reset(seed=2)
    truth_2, pose_2 = env.ground_truth(), env.robot_pose()
    np.testing.assert_array_equal(truth_1, truth_2)
    assert not np.array_equal(pose_1, pose_2)  # the spawn still follows the episode seed
    other = frontier_gym.make("office", world={"seed": 6})
    other.reset(seed=1)
    assert not np.array_equal(other.ground_truth(), truth_1)



_DIGEST_SCRIPT = r"""
import hashlib, sys
import numpy as np
import frontier_gym
env = frontier_gym.make("cave", world={"width": 10.0, "height": 10.0}, lidar={"noise_std": 0.05})
env.action_space.seed(21)
obs, info = env.reset(seed=21)
h = hashlib.sha256()
for t in range(120):
    for k in sorted(obs):
        h.update(obs[k].tobytes())
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    h.update(np.float64(reward).tobytes() + bytes([terminated, truncated]))
    if terminated or truncated:
        obs, info = env.reset(seed=t)
h.update(env.sim.belief_logodds().tobytes())
print(h.hexdigest())
"""


def test_bit_identical_across_processes() -> None:
    """Two fresh interpreters (different hash seeds) produce the same episode, byte for byte."""
    import os
    import subprocess
    import sys

    digests = set()
    for hash_seed in ("1", "2"):
        r = subprocess.run(
            [sys.executable, "-c", _DIGEST_SCRIPT],
            capture_output=True, text=True, timeout=120,
            env={**os.environ, "PYTHONHASHSEED": hash_seed},
        )
        assert r.returncode == 0, r.stderr
        digests.add(r.stdout.strip())
    assert len(digests) == 1
    local: dict[str, object] = {}
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(_DIGEST_SCRIPT, "<digest>", "exec"), local)
    assert out.getvalue().strip() in digests


def _rss_bytes() -> int:
    import os

    with open(f"/proc/{os.getpid()}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_long_runs_hold_memory_flat() -> None:
    import os

    if not os.path.exists("/proc/self/statm"):
        pytest.skip("needs /proc")
    env = small_env("office", lidar={"beams": 90}, episode={"max_steps": 400})
    env.action_space.seed(0)
    env.reset(seed=0)

    def run(steps: int) -> None:
        for t in range(steps):
            obs, _, terminated, truncated, info = env.step(env.action_space.sample())
            env.frontier_clusters()
            if terminated or truncated:
                env.reset(seed=t)

    run(500)  # warm-up: buffers reach their working size
    before = _rss_bytes()
    run(3000)
    grown = _rss_bytes() - before
    assert grown < 20 * 2**20, f"RSS grew by {grown / 2**20:.1f} MiB over 3000 steps"
