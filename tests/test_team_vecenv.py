"""``TeamVecEnv``: one SB3 slot per robot of several team worlds, for a policy shared by the
team; trained with MaskablePPO through ``frontier-gym train --multi-agent`` and evaluated
driving the whole team."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")
pytest.importorskip("pettingzoo")

import frontier_gym  # noqa: E402
from frontier_gym.sb3.vec_env import TeamVecEnv  # noqa: E402

SMALL = {
    "observation": {"crop_size": 16, "global_size": 16, "crop_resolution": 1.0, "max_frontiers": 6},
    "action": {"mode": "frontier"},
}


def rollout(venv: TeamVecEnv, steps: int, seed: int) -> list[np.ndarray]:
    venv.seed(seed)
    obs = venv.reset()
    seen = [obs["state"].copy()]
    for _ in range(steps):
        masks = np.stack(venv.env_method("action_masks"))
        actions = np.array([int(np.flatnonzero(m)[0]) if m.any() else 0 for m in masks])
        obs, *_ = venv.step(actions)
        seen.append(obs["state"].copy())
    return seen


def test_slots_are_the_robots_of_every_world() -> None:
    venv = TeamVecEnv(3, "hotel", episode={"max_steps": 10}, **SMALL)
    assert venv.robots == 2 and venv.num_envs == 6
    obs = venv.reset()
    assert obs["map"].shape == (6, 5, 16, 16) and obs["frontiers"].shape == (6, 6, 8)
    masks = np.stack(venv.env_method("action_masks"))
    assert masks.shape == (6, 6) and masks.dtype == bool
    # Slot w * 2 + i is robot i of world w: its mask is that robot's.
    world = venv._envs[1]
    np.testing.assert_array_equal(masks[3], world.action_mask("robot_1"))
    assert venv.has_attr("action_masks") and venv.get_attr("action_mode") == ["frontier"] * 6
    venv.close()


def test_a_world_ends_and_resets_for_all_its_robots_at_once() -> None:
    venv = TeamVecEnv(2, "hotel", episode={"max_steps": 5}, **SMALL)
    venv.seed(3)
    venv.reset()
    for step in range(1, 6):
        obs, rewards, dones, infos = venv.step(np.zeros(4, dtype=np.int64))
        assert rewards.shape == (4,)
        # Team reward: both robots of a world get the same gain.
        assert rewards[0] == rewards[1] and rewards[2] == rewards[3], f"step {step}"
    assert dones.all(), "max_steps = 5: every world ends at step 5"
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all("terminal_observation" in info for info in infos)
    assert obs["state"][0, 7] == 0.0, "the new episode's elapsed fraction starts at 0"
    venv.close()


def test_same_seed_same_team_episodes() -> None:
    a = rollout(TeamVecEnv(2, "hotel", episode={"max_steps": 8}, **SMALL), 12, seed=7)
    b = rollout(TeamVecEnv(2, "hotel", episode={"max_steps": 8}, **SMALL), 12, seed=7)
    for step, (x, y) in enumerate(zip(a, b)):
        np.testing.assert_array_equal(x, y, err_msg=f"step {step}")
    c = rollout(TeamVecEnv(2, "hotel", episode={"max_steps": 8}, **SMALL), 12, seed=8)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_unknown_arguments_and_attributes_are_clear_errors() -> None:
    with pytest.raises(frontier_gym.UnexpectedArgumentError):
        TeamVecEnv(1, "hotel", lidarr={})
    with pytest.raises(ValueError, match="worlds must be at least 1"):
        TeamVecEnv(0, "hotel")
    venv = TeamVecEnv(1, "hotel", **SMALL)
    with pytest.raises(AttributeError, match="env_method"):
        venv.env_method("render")
    venv.close()


def test_train_multi_agent_shares_one_policy_and_eval_drives_the_team(tmp_path) -> None:
    from frontier_gym.cli import main

    out = tmp_path / "team"
    code = main(["train", "--scenario", "hotel", "--multi-agent", "--action-mode", "frontier", "--timesteps", "64",
                 "--envs", "2", "--out", str(out), "--eval-seeds", "1", "--eval-steps", "10", "--quiet"])
    assert code == 0
    meta = json.loads((out / "train.json").read_text())
    assert meta["team"] is True and meta["algo"] == "maskable_ppo"
    from frontier_gym.evaluation.evaluate import run_episode
    from frontier_gym.training.train import load_model

    loaded = load_model(out / "policy.pt")
    assert loaded[0].multi_agent is True
    runs = [run_episode("hotel", 2, f"model:{out / 'policy.pt'}", 2**63, 15, loaded_model=loaded) for _ in range(2)]
    assert runs[0]["coverage"] == runs[1]["coverage"], "a shared policy's team episode must replay exactly"
    assert runs[0]["steps"] == 15
