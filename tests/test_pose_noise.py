"""The pose-noise model (``pose_noise``) through the public API: off by default (the estimate is
the true pose), and on, deterministic per seed, different between seeds, the true poses those of
the noise-free episode while the belief differs, the error growing with the distance driven, and
copies continuing the same episode."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import frontier_gym
from frontier_gym import ConfigError, _core

NOISY = {"translation": 0.05, "rotation": 0.05, "heading_drift": 0.02, "jitter_xy": 0.01, "jitter_theta": 0.005}
WORLD = {"width": 12.0, "height": 12.0}


def _actions(steps: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    return rng.uniform(-1.0, 1.0, size=(steps, 2)).astype(np.float32)


def _episode(seed: int, pose_noise: dict[str, float] | None, steps: int = 60) -> dict[str, list[np.ndarray]]:
    extra = {} if pose_noise is None else {"pose_noise": pose_noise}
    env = frontier_gym.make("office", world=WORLD, **extra)
    env.reset(seed=seed)
    sim = env.unwrapped.sim
    out: dict[str, list[np.ndarray]] = {"rewards": [], "poses": [], "estimates": [], "ranges": []}
    for a in _actions(steps):
        _, reward, terminated, truncated, _ = env.step(a)
        out["rewards"].append(np.float64(reward))
        out["poses"].append(sim.poses())
        out["estimates"].append(sim.estimated_poses())
        out["ranges"].append(sim.scan(0)[0])
        if terminated or truncated:
            break
    out["logodds"] = [sim.belief_logodds()]
    env.close()
    return out


def _same(a: dict[str, list[np.ndarray]], b: dict[str, list[np.ndarray]], key: str) -> bool:
    return len(a[key]) == len(b[key]) and all(np.array_equal(x, y) for x, y in zip(a[key], b[key]))


def test_the_keys_are_in_the_schema_with_units_and_zero_defaults() -> None:
    rows = {k["path"]: k for k in _core.config_schema() if k["path"].startswith("pose_noise.")}
    assert set(rows) == {f"pose_noise.{k}" for k in NOISY}
    assert all(r["default"] == 0.0 and r["unit"] for r in rows.values())
    assert rows["pose_noise.translation"]["unit"] == "m/√m"
    with pytest.raises(ConfigError, match="pose_noise.rotation"):
        frontier_gym.validate_config("office", {"pose_noise": {"rotation": -1.0}})


def test_off_by_default_the_estimate_is_the_true_pose() -> None:
    ep = _episode(0, None, steps=20)
    assert _same(ep, {**ep, "estimates": ep["poses"]}, "estimates")


def test_noisy_episodes_repeat_for_a_seed_and_differ_between_seeds() -> None:
    a, b, c = _episode(4, NOISY), _episode(4, NOISY), _episode(5, NOISY)
    for key in ("rewards", "poses", "estimates", "ranges", "logodds"):
        assert _same(a, b, key), key
    assert not _same(a, c, "estimates")
    assert not _same(a, c, "logodds")


def test_the_noisy_belief_differs_while_the_true_poses_do_not() -> None:
    clean, noisy = _episode(7, None), _episode(7, NOISY)
    assert _same(clean, noisy, "poses")
    assert _same(clean, noisy, "ranges")
    assert not _same(clean, noisy, "logodds")
    assert not _same(noisy, {**noisy, "estimates": noisy["poses"]}, "estimates")


def test_the_error_grows_with_the_distance_driven() -> None:
    def mean_squared_error(steps: int) -> float:
        errors = []
        for seed in range(16):
            env = frontier_gym.make("office", world=WORLD, pose_noise={"translation": 0.1})
            env.reset(seed=seed)
            for _ in range(steps):
                env.step(np.array([1.0, 0.7], dtype=np.float32))
            sim = env.unwrapped.sim
            d = sim.estimated_poses()[0, :2] - sim.poses()[0, :2]
            errors.append(float(d @ d))
            env.close()
        return float(np.mean(errors))

    short, long = mean_squared_error(10), mean_squared_error(80)
    assert long > 2.0 * short, (short, long)


def test_a_copy_continues_the_noisy_episode() -> None:
    env = frontier_gym.make("office", world=WORLD, pose_noise=NOISY)
    env.reset(seed=2)
    for a in _actions(30):
        env.step(a)
    sim = env.unwrapped.sim
    clone = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(clone.estimated_poses(), sim.estimated_poses())
    np.testing.assert_array_equal(clone.belief_logodds(), sim.belief_logodds())
