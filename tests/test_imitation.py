"""Behaviour cloning before PPO (``frontier_gym.training.imitation``, ``train(pretrain=...)``,
``frontier-gym train --pretrain-from``): demonstrations are the baseline's own episodes, the
fitted policy takes the expert's choices, train.json records the fit, bad settings are refused
by name before any work."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from frontier_gym.evaluation.evaluate import run_episode

pytest.importorskip("sb3_contrib")

SMALL = {
    "world": {"width": 10.0, "height": 10.0},
    "episode": {"max_steps": 60},
    "observation": {"crop_size": 16, "global_size": 16, "crop_resolution": 0.6, "max_frontiers": 8},
    "action": {"mode": "frontier"},
}


def test_demonstrations_are_the_experts_own_episodes() -> None:
    from frontier_gym.training.imitation import DEMO_SEED_BASE, collect

    demos = collect("office", "utility:n=2", 2, **SMALL)
    assert len(demos) == 120 and demos.masks is not None and demos.masks.shape == (120, 8)
    assert all(demos.masks[np.arange(120), demos.actions]), "every demonstrated row was a valid action"
    # The expert's episode, replayed by eval with the same seed, ends where the recording did.
    again = run_episode("office", 1, "utility:n=2", DEMO_SEED_BASE, 60, **{k: v for k, v in SMALL.items() if k != "episode"})
    assert again["explored_fraction"] == pytest.approx(demos.explored[0])
    assert demos.returns[0] > demos.returns[59] > 0, "returns are discounted sums to the episode's end"


def test_a_pretrained_policy_takes_the_experts_choices(tmp_path: Path) -> None:
    from frontier_gym.training.train import load_model, train

    path = train(
        scenario="office", timesteps=64, envs=2, out=str(tmp_path / "run"), seed=0, progress=False,
        ppo_kwargs={"n_steps": 32, "batch_size": 64},
        pretrain={"expert": "utility:n=2", "episodes": 2, "epochs": 150}, **SMALL,
    )
    meta = json.loads((tmp_path / "run" / "train.json").read_text())
    fit = meta["pretrain"]["fit"]
    assert meta["pretrain"]["expert"] == "utility:n=2" and meta["pretrain"]["demonstration_steps"] == 120
    assert fit[-1]["nll"] < fit[0]["nll"], fit
    # The expert's choice is not a function of the observation alone (it plans on the map), so
    # the bar is what the observation can explain: far above always taking its favourite row.
    from frontier_gym.training.imitation import collect

    rows = collect("office", "utility:n=2", 2, **SMALL).actions
    favourite = np.bincount(rows).max() / len(rows)
    agreement = fit[-1]["agreement"]
    assert agreement >= 0.7 and agreement > favourite + 0.1, f"agreement {agreement:.0%}, favourite row {favourite:.0%}"
    assert (tmp_path / "run" / "checkpoints" / "maskable_ppo_0_steps.zip").is_file(), "the pretrained policy is checkpoint 0"
    model, _ = load_model(path)
    assert type(model).__name__ == "MaskablePPO"


@pytest.mark.parametrize(
    ("pretrain", "message"),
    [
        ({"expert": "model:office-frontier"}, "must be a baseline"),
        ({"expert": "utility:n=2", "epochs": 0}, "epochs must be an integer of at least 1"),
        ({"expert": "utility:n=2", "learning_rate": -1.0}, "learning_rate must be a positive number"),
        ({"expert": "utility:n=2", "rounds": 5}, "unknown pretrain setting"),
        ({"episodes": 3}, "needs an expert"),
    ],
)
def test_bad_pretrain_settings_are_refused_before_training(tmp_path: Path, pretrain: dict, message: str) -> None:
    from frontier_gym.training.train import train

    with pytest.raises(ValueError, match=message):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "run"), progress=False, pretrain=pretrain, **SMALL)
    assert not (tmp_path / "run" / "train.json").exists()


def test_pretraining_needs_a_discrete_mode(tmp_path: Path) -> None:
    from frontier_gym.training.imitation import collect
    from frontier_gym.training.train import train

    velocity = {**SMALL, "action": {"mode": "velocity"}}
    with pytest.raises(ValueError, match="frontier or discrete"):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "v"), progress=False,
              pretrain={"expert": "nearest"}, **velocity)
    with pytest.raises(ValueError, match="ExploreEnv drives one robot, got 2"):  # a team needs team=True
        collect("hotel", "nearest", 1, action={"mode": "frontier"}, episode={"max_steps": 5})
    with pytest.raises(ValueError, match="team pretraining clones frontier choices: action mode frontier, not 'discrete'"):
        collect("hotel", "nearest", 1, team=True, action={"mode": "discrete"}, episode={"max_steps": 5})


TEAM = {"episode": {"max_steps": 40}, "action": {"mode": "frontier"},
        "observation": {"crop_size": 16, "global_size": 16, "crop_resolution": 0.5, "max_frontiers": 8,
                        "teammate_goals": True}}


def test_team_demonstrations_record_every_robot_with_the_team_experts_choice() -> None:
    pytest.importorskip("pettingzoo")
    import frontier_gym
    from frontier_gym.evaluation.evaluate import baseline_agent, parse_agent
    from frontier_gym.training.imitation import DEMO_SEED_BASE, collect

    demos = collect("hotel", "utility:n=2", 1, team=True, **TEAM)
    assert len(demos) == 2 * 40 and demos.masks is not None and demos.taken is None
    assert all(demos.masks[np.arange(len(demos)), demos.actions]), "every label is a valid row of its robot"
    # Replayed: the same seed's team episode assigns robot 0 then robot 1 what was recorded.
    env = frontier_gym.parallel_env("hotel", reward="team", **TEAM)
    obs, _ = env.reset(seed=DEMO_SEED_BASE)
    expert = baseline_agent(env, *parse_agent("utility:n=2"), DEMO_SEED_BASE)
    for t in range(5):
        actions = expert.act(obs)
        assert [actions["robot_0"], actions["robot_1"]] == demos.actions[2 * t : 2 * t + 2].tolist(), f"step {t}"
        for i, a in enumerate(env.agents):
            np.testing.assert_array_equal(obs[a]["frontiers"], demos.observations["frontiers"][2 * t + i])
        obs, *_ = env.step(actions)
    assert demos.returns[0] > demos.returns[-2] > 0, "each robot's return is discounted to the episode's end"


def test_a_team_policy_is_pretrained_and_dagger_drives_the_whole_team(tmp_path: Path) -> None:
    pytest.importorskip("pettingzoo")
    from frontier_gym.training.train import train

    train(scenario="hotel", timesteps=64, envs=1, out=str(tmp_path / "run"), seed=0, progress=False, team=True,
          policy="FrontierRowPolicy", ppo_kwargs={"n_steps": 32, "batch_size": 64},
          pretrain={"expert": "utility:n=2", "episodes": 1, "epochs": 30, "dagger_rounds": 1, "dagger_episodes": 1},
          **TEAM)
    record = json.loads((tmp_path / "run" / "train.json").read_text())["pretrain"]
    assert record["demonstration_steps"] == 2 * 2 * 40, "two robots, one expert and one policy-driven episode"
    assert record["fit"][-1]["nll"] < record["fit"][0]["nll"], record["fit"]
    assert 0 < record["dagger"][0]["policy_explored"][0] <= 1


def test_the_cli_flags_need_each_other() -> None:
    from frontier_gym.cli import main

    assert main(["train", "--pretrain-epochs", "3", "--timesteps", "10", "--quiet"]) == 2
    assert main(["train", "--pretrain-from", "nearest", "--engine", "rllib", "--timesteps", "10", "--quiet"]) == 2


def test_dagger_states_are_the_learners_and_their_labels_the_experts(tmp_path: Path) -> None:
    from frontier_gym.training.imitation import DEMO_SEED_BASE, collect
    from frontier_gym.training.train import load_model, train

    path = train(
        scenario="office", timesteps=64, envs=2, out=str(tmp_path / "run"), seed=0, progress=False,
        ppo_kwargs={"n_steps": 32, "batch_size": 64},
        pretrain={"expert": "nearest", "episodes": 1, "epochs": 3}, **SMALL,
    )
    model, trained_with = load_model(path)
    seed = DEMO_SEED_BASE + 5
    driven = collect("office", "utility:n=2", 1, seed_base=seed, learner=model, **SMALL)
    expert = collect("office", "utility:n=2", 1, seed_base=seed, **SMALL)
    assert driven.taken is not None and expert.taken is None and driven.masks is not None
    for k in range(len(driven)):
        obs = {key: v[k] for key, v in driven.observations.items()}
        chosen, _ = model.predict(obs, deterministic=True, action_masks=driven.masks[k])
        assert int(chosen) == driven.taken[k], f"step {k}: the action taken is not the learner's"
    # The episode is the learner's own: eval of the same model on the same seed ends alike.
    again = run_episode("office", 1, f"model:{path}", seed, 60, loaded_model=(model, trained_with))
    assert again["explored_fraction"] == pytest.approx(driven.explored[0])
    # The labels are the expert's: in its first state both recordings hold the same choice.
    assert driven.actions[0] == expert.actions[0]
    assert all(driven.masks[np.arange(len(driven)), driven.actions]), "every label is a valid row"


def test_dagger_rounds_grow_the_data_and_are_recorded(tmp_path: Path) -> None:
    from frontier_gym.training.train import train

    train(
        scenario="office", timesteps=64, envs=2, out=str(tmp_path / "run"), seed=0, progress=False,
        ppo_kwargs={"n_steps": 32, "batch_size": 64},
        pretrain={"expert": "utility:n=2", "episodes": 1, "epochs": 2, "dagger_rounds": 2, "dagger_episodes": 1}, **SMALL,
    )
    record = json.loads((tmp_path / "run" / "train.json").read_text())["pretrain"]
    assert record["demonstration_steps"] == 3 * 60, "one expert episode and two driven by the policy"
    assert len(record["dagger"]) == 2
    for r in record["dagger"]:
        assert len(r["policy_explored"]) == 1 and 0 < r["policy_explored"][0] <= 1
        assert 0 <= r["agreement_on_policy"] <= 1 and len(r["fit"]) == 2


@pytest.mark.parametrize(
    ("pretrain", "message"),
    [
        ({"expert": "nearest", "dagger_rounds": -1}, "dagger_rounds must be an integer of at least 0"),
        ({"expert": "nearest", "dagger_episodes": 0}, "dagger_episodes must be an integer of at least 1"),
        ({"expert": "nearest", "dagger_rounds": 1.5}, "dagger_rounds must be an integer"),
    ],
)
def test_bad_dagger_settings_are_refused(pretrain: dict, message: str) -> None:
    from frontier_gym.training.imitation import pretrain_settings

    with pytest.raises(ValueError, match=message):
        pretrain_settings(pretrain)


def test_the_dagger_flags_need_pretraining() -> None:
    from frontier_gym.cli import main

    assert main(["train", "--dagger-rounds", "2", "--timesteps", "10", "--quiet"]) == 2
