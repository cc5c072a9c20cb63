"""Training: a short PPO run explores measurably more than random actions (slow); the frontier
action mode trains MaskablePPO and replays with masks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frontier_gym.evaluation.evaluate import evaluate_model as evaluate
from frontier_gym.training.train import train

# Small worlds and observations so that a CPU run of a few minutes learns something.
SMALL = {
    "world": {"width": 10.0, "height": 10.0},
    "episode": {"max_steps": 200},
    "observation": {"crop_size": 36, "global_size": 36, "crop_resolution": 0.3},
}


@pytest.mark.slow
def test_ppo_explores_more_than_random(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    path = train(
        scenario="office",
        timesteps=12_000,
        envs=4,
        out=str(tmp_path / "run"),
        seed=0,
        checkpoint_every=6_000,
        progress=False,
        **SMALL,
    )
    assert path.exists()
    assert list((tmp_path / "run" / "checkpoints").glob("ppo_*.zip")), "checkpoints were written"
    seeds = [900, 901, 902, 903]
    trained = [r["explored_fraction"] for r in evaluate(str(path), "office", seeds, 150, **SMALL)]
    random = [r["explored_fraction"] for r in evaluate(None, "office", seeds, 150, **SMALL)]
    assert np.mean(trained) > np.mean(random) + 0.05, f"trained {trained} vs random {random}"

    # The evaluation command takes the model file like any baseline, on the same seeds.
    from frontier_gym.evaluation.evaluate import run_episode

    run = run_episode("office", 1, f"model:{path}", 900, 150, **SMALL)
    assert run["explored_fraction"] == pytest.approx(trained[0]), "eval replays the model deterministically"


def test_frontier_mode_trains_maskable_ppo_and_replays_with_masks(tmp_path: Path) -> None:
    """The train command's frontier path, briefly: MaskablePPO, train.json, masked replay."""
    pytest.importorskip("sb3_contrib")
    small = {**SMALL, "action": {"mode": "frontier"}, "observation": {**SMALL["observation"], "max_frontiers": 8}}
    path = train(scenario="office", timesteps=256, envs=2, out=str(tmp_path / "run"), seed=0, progress=False, **small)
    import json

    meta = json.loads((tmp_path / "run" / "train.json").read_text())
    assert meta["algo"] == "maskable_ppo" and meta["overrides"]["action"] == {"mode": "frontier"}
    from frontier_gym.evaluation.evaluate import run_episode
    from frontier_gym.training.train import load_model

    # Rebuilt from train.json and the weights-only policy.pt: SB3's pickle-bearing zip is not read.
    path.unlink()
    model, trained_with = load_model(path)
    assert type(model).__name__ == "MaskablePPO" and trained_with["action"]["mode"] == "frontier"
    # No overrides given: the environment is rebuilt from train.json (frontier mode, 8 rows).
    first = evaluate(str(path), "office", [5], 60)[0]
    again = run_episode("office", 1, f"model:{path}", 5, 60)
    assert again["explored_fraction"] == pytest.approx(first["explored_fraction"])
    assert first["explored_fraction"] > 0.05


def test_maskable_ppo_needs_the_frontier_mode(tmp_path: Path) -> None:
    pytest.importorskip("sb3_contrib")
    with pytest.raises(ValueError, match="frontier"):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "x"), algo="maskable_ppo", progress=False, **SMALL)
    with pytest.raises(ValueError, match="algo"):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "y"), algo="dqn", progress=False, **SMALL)


def test_views_too_small_for_the_cnn_are_rejected_by_name(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")  # the check sits with the policy it protects
    from stable_baselines3.common.torch_layers import CombinedExtractor

    # SB3's own extractor (NatureCNN per image) needs 36 pixels; the default one does not.
    nature = {"policy_kwargs": {"features_extractor_class": CombinedExtractor}}
    small = {**SMALL, "observation": {"crop_size": 24, "global_size": 36}}
    with pytest.raises(ValueError, match=r"observation\.crop_size = 24.*at least 36"):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "z"), progress=False, ppo_kwargs=nature, **small)


def test_train_rejects_a_budget_below_one_step(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    for timesteps in (0, -5):
        with pytest.raises(ValueError, match="timesteps must be at least 1"):
            train(scenario="office", timesteps=timesteps, envs=1, out=str(tmp_path / "t"), progress=False, **SMALL)
    assert not (tmp_path / "t").exists(), "nothing trained, nothing written"


def test_a_trained_model_evaluates_without_unpickling_anything(tmp_path: Path) -> None:
    """eval --model reads train.json and policy.pt (weights only): model.zip, SB3's pickle-bearing
    file, is not opened, so replacing it with a crafted payload changes nothing."""
    pytest.importorskip("stable_baselines3")
    import json
    import pickle
    import subprocess
    import sys

    path = train(scenario="office", timesteps=128, envs=1, out=str(tmp_path / "run"), seed=0, progress=False, **SMALL)
    meta = json.loads((tmp_path / "run" / "train.json").read_text())
    assert meta["policy_file"] == "policy.pt" and meta["model_file"] == "model.zip" and meta["algo"] == "ppo"
    assert meta["algo_kwargs"]["n_steps"] == 128 and meta["overrides"] == SMALL
    expected = evaluate(str(path), "office", [3], 40)[0]["explored_fraction"]

    class CreatesMarker:
        def __reduce__(self) -> tuple[object, tuple[str, str]]:
            return (open, (str(tmp_path / "marker"), "w"))

    path.write_bytes(pickle.dumps(CreatesMarker()))
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "eval", "--model", str(path), "--agent", "nearest", "--seeds", "3",
         "--steps", "40", "--out", str(tmp_path / "eval"), "--quiet"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert not (tmp_path / "marker").exists()
    runs = {r["agent"]: r for r in json.loads((tmp_path / "eval" / "runs.json").read_text())}
    assert runs[f"model:{path}"]["explored_fraction"] == pytest.approx(expected), "the same deterministic policy"


def test_policy_arguments_train_json_cannot_hold_are_refused_before_training(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    import torch

    with pytest.raises(ValueError, match=r"policy_kwargs\['features_extractor_class'\]"):
        train(scenario="office", timesteps=64, envs=1, out=str(tmp_path / "p"), progress=False,
              ppo_kwargs={"policy_kwargs": {"features_extractor_class": torch.nn.Module}}, **SMALL)


def test_no_learning_curve_without_a_finished_episode_is_a_notice(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    from frontier_gym.training.train import _plot_learning_curve

    monitor = tmp_path / "monitor.monitor.csv"
    monitor.write_text('#{"t_start": 0}\nr,l,t,explored_fraction\n')  # SB3's header, no episode row
    with caplog.at_level("WARNING", logger="frontier_gym"):
        _plot_learning_curve(monitor, tmp_path / "learning_curve.png")
    assert not (tmp_path / "learning_curve.png").exists()
    assert [r.getMessage() for r in caplog.records] == [
        "learning_curve.png not written: no episode finished during training (more timesteps, or a smaller episode.max_steps)"
    ]


def test_random_actions_is_an_agent_of_the_one_episode_runner() -> None:
    """``evaluate_model(None, ...)`` (train's floor) is the ``random_actions`` agent of
    ``run_episode``: the same episode, its return the sum of the step rewards."""
    import frontier_gym
    from frontier_gym.evaluation.evaluate import parse_agent, run_episode
    from frontier_gym.models.files import random_policy

    assert parse_agent("random_actions:seed=4") == ("random_actions", {"seed": 4})
    run = run_episode("office", 1, "random_actions", 7, 40, **SMALL)
    env = frontier_gym.make("office", episode={"max_steps": 40}, world=SMALL["world"], observation=SMALL["observation"])
    obs, _ = env.reset(seed=7)
    act, total, done = random_policy(env, 7), 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += float(reward)
        done = terminated or truncated
    assert run["return"] == total and run["explored_fraction"] == info["explored_fraction"]
    assert run["given_up_goals"] is None
    assert evaluate(None, "office", [7], 40, **SMALL) == [{"seed": 7, "return": total, "explored_fraction": run["explored_fraction"]}]
    with pytest.raises(ValueError, match="random_actions drives one robot"):
        run_episode("hotel", 2, "random_actions", 0, 5)
