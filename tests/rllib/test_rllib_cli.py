"""``frontier-gym train --engine rllib`` and ``eval --model`` on RLlib runs: a multi-agent run
end to end, bad input as one line, weights read without unpickling."""

from __future__ import annotations

import pytest

pytest.importorskip("ray", reason="the RLlib tests need pip install 'frontier-gym[rllib]'")

import json
from pathlib import Path

import torch

from frontier_gym import cli
from frontier_gym.rllib.train import load_policy


def test_a_multi_agent_run_writes_its_record_and_its_shared_policy_drives_the_team_in_eval(local_ray, tmp_path: Path, capsys):
    out = tmp_path / "team"
    code = cli.main([
        "train", "--engine", "rllib", "--multi-agent", "--scenario", "hotel", "--action-mode", "frontier",
        "--env-runners", "0", "--envs-per-runner", "1", "--timesteps", "1", "--out", str(out),
        "--eval-seeds", "1", "--eval-steps", "15", "--quiet",
    ])
    assert code == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert 0.0 < summary["trained_explored"] <= 1.0 and 0.0 < summary["random_explored"] <= 1.0
    record = json.loads((out / "train.json").read_text())
    assert record["engine"] == "rllib" and record["multi_agent"] is True and record["scenario"] == "hotel"
    assert record["policy_kwargs"]["action_mode"] == "frontier"
    for name in ("policy.pt", "progress.csv", "checkpoint/policy.pt", "checkpoint/train.json", "checkpoint/rllib_checkpoint.json"):
        assert (out / name).is_file(), name
    policy, _ = load_policy(out / "checkpoint")
    assert policy.multi_agent
    code = cli.main(["eval", "--scenario", "hotel", "--model", str(out / "checkpoint"), "--agent", "nearest",
                     "--seeds", "4", "--steps", "15", "--out", str(tmp_path / "eval"), "--quiet"])
    assert code == 0, capsys.readouterr().err
    runs = json.loads((tmp_path / "eval" / "runs.json").read_text())
    model_run = next(r for r in runs if r["agent"].startswith("model:"))
    # Both robots moved: the path length is the team's.
    assert model_run["steps"] == 15 and model_run["path_length_m"] > 0


@pytest.mark.parametrize("argv, message", [
    (["train", "--address", "127.0.0.1:6379"], "--address needs --engine rllib"),
    (["train", "--envs-per-runner", "2"], "--envs-per-runner needs --engine rllib"),
    (["train", "--engine", "rllib", "--algo", "maskable_ppo"], "with --engine rllib the algorithm is PPO"),
    (["train", "--engine", "rllib", "--scenario", "hotel"], "has 2 robots: train it with --multi-agent"),
    (["train", "--engine", "rllib", "--env-runners", "-1"], "got '-1'; allowed: an integer in [0, 1024]"),
])
def test_bad_train_options_are_one_line_errors(argv, message, tmp_path: Path, capsys):
    assert cli.main([*argv, "--out", str(tmp_path / "run"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def write_run(folder: Path, state: object) -> Path:
    folder.mkdir()
    record = {"engine": "rllib", "scenario": "office", "overrides": {}, "policy_kwargs": {}, "policy_file": "policy.pt"}
    (folder / "train.json").write_text(json.dumps(record))
    torch.save(state, folder / "policy.pt")
    return folder / "policy.pt"


class Payload:
    """Any object beyond tensors: a pickle that would run code when loaded unrestricted."""

    def __reduce__(self):
        return (print, ("unpickled!",))


def test_a_policy_file_beyond_tensors_is_refused_unread(tmp_path: Path, capsys):
    path = write_run(tmp_path / "run", {"w": Payload()})
    with pytest.raises(ValueError, match="not a file of tensors only, refused unread"):
        load_policy(path)
    assert "unpickled!" not in capsys.readouterr().out


def test_weights_of_another_module_are_named(tmp_path: Path):
    path = write_run(tmp_path / "run", {"w": torch.zeros(3)})
    with pytest.raises(ValueError, match="the weights do not fit the module train.json describes"):
        load_policy(path)


def test_a_record_of_another_engine_is_refused(tmp_path: Path):
    path = write_run(tmp_path / "run", {"w": torch.zeros(3)})
    (tmp_path / "run" / "train.json").write_text(json.dumps({"engine": "sb3"}))
    with pytest.raises(ValueError, match="not the record of an RLlib run"):
        load_policy(path)
