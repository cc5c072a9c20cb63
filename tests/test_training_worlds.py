"""Training on a mix of worlds (the scenario's and a map dataset's train split) and with the
learned gain as a frontier-table column: the batch, the demonstrations, ``train.json``, and a
model that reads the column wherever it is evaluated."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

from frontier_gym.datasets import generate_maps  # noqa: E402
from frontier_gym.evaluation.evaluate import run_episode  # noqa: E402
from frontier_gym.models.files import load_model  # noqa: E402
from frontier_gym.training import gain  # noqa: E402
from frontier_gym.training.imitation import collect  # noqa: E402
from frontier_gym.training.train import train  # noqa: E402
from frontier_gym.training.worlds import TrainingWorlds  # noqa: E402

FRONTIER = {"action": {"mode": "frontier"}, "lidar": {"beams": 60}, "episode": {"max_steps": 40}}


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("maps")
    generate_maps(folder, count=6, seed=3, styles=["open_field", "floorplan"])
    return folder


def _dataset(folder: Path) -> dict:
    return {"world": {"generator": "dataset", "map_dir": str(folder), "split": "train"}}


def test_world_i_of_the_batch_plays_the_ith_world_of_the_mix(maps: Path) -> None:
    mix = TrainingWorlds(({}, _dataset(maps)))
    venv = mix.vec_env(4, "office", **FRONTIER)
    venv.seed(5)
    venv.reset()
    played = [env.unwrapped.sim.map_file for env in venv.envs]
    venv.close()
    assert played[0] is None and played[2] is None, "worlds 0 and 2 are the office's own"
    assert all(p is not None and Path(p).parent == maps for p in played[1::2]), played
    assert mix.overrides_of(3, {"lidar": {"beams": 60}}) == {"lidar": {"beams": 60}, **_dataset(maps)}


def test_demonstrations_cycle_through_the_mix_and_read_the_column(maps: Path) -> None:
    mix = TrainingWorlds(({}, _dataset(maps)), str(gain.SHIPPED))
    demos = collect("office", "utility_learned:n=2", 2, steps=10, mix=mix, **FRONTIER)
    plain = collect("office", "utility_learned:n=2", 1, steps=10, **FRONTIER)
    assert demos.observations["frontiers"].shape[1:] == (16, 9), "one more column: the learned gain"
    assert plain.observations["frontiers"].shape[1:] == (16, 8)
    # Episode 0 is the office's, episode 1 a dataset map's: the same seeds otherwise.
    np.testing.assert_array_equal(demos.actions[:10], plain.actions)
    assert demos.explored[0] == plain.explored[0] and demos.explored[1] != demos.explored[0]
    assert (demos.observations["frontiers"][:, :, 8] > 0).any()
    in_two = collect("office", "utility_learned:n=2", 2, steps=10, mix=mix, jobs=2, **FRONTIER)
    np.testing.assert_array_equal(in_two.actions, demos.actions, err_msg="two processes play the same worlds")


def test_a_model_trained_on_the_mix_reads_its_own_gain_when_evaluated(maps: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    path = train("office", timesteps=64, envs=2, out=str(out), progress=False, policy="FrontierRowPolicy",
                 ppo_kwargs={"n_steps": 32, "batch_size": 32}, worlds=[{}, _dataset(maps)],
                 learned_gain=gain.SHIPPED, path_distance=True, pretrain={"expert": "utility_learned:n=2", "episodes": 2, "steps": 10,
                                                      "epochs": 1}, **FRONTIER)
    meta = json.loads((out / "train.json").read_text())
    assert meta["learned_gain"] is True and meta["path_distance"] is True
    # The dataset is named by its folder only: train.json holds no path of this machine.
    assert meta["worlds"] == [{}, {"world": {"generator": "dataset", "map_dir": maps.name, "split": "train"}}]
    assert "world" not in meta["overrides"], "evaluation keeps its own world"
    assert (out / "gain.pt").read_bytes() == (gain.SHIPPED / "gain.pt").read_bytes()
    model, _ = load_model(path.with_name("policy.pt"))
    assert model.observation_wrapper is not None
    # The table's 8 columns, the route to each goal, the learned gain.
    assert model.observation_space["frontiers"].shape == (16, 10)
    runs = [run_episode("office", 1, f"model:{path.with_name('policy.pt')}", seed=9, steps=30, **FRONTIER) for _ in range(2)]
    assert runs[0]["steps"] == 30 and runs[0]["explored_fraction"] > 0.0
    assert runs[0]["explored_fraction"] == runs[1]["explored_fraction"], "same seed, same episode"
    # A model folder that lost its gain is refused by name, not evaluated without its column.
    (out / "gain.pt").unlink()
    with pytest.raises(FileNotFoundError, match="learned_gain is true but .* holds no gain.pt"):
        load_model(path.with_name("policy.pt"))


def test_what_the_mix_cannot_do_is_refused_before_training(maps: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="worlds, learned_gain and path_distance are single-robot options"):
        train("hotel", timesteps=8, envs=1, out=str(tmp_path / "team"), team=True, worlds=[{}], progress=False)
    with pytest.raises(FileNotFoundError, match="no gain.pt in that folder"):
        train("office", timesteps=8, envs=1, out=str(tmp_path / "nogain"), learned_gain=tmp_path, progress=False)
    with pytest.raises(ValueError, match=r"worlds\[1\] must be a dict of config overrides, got 'office'"):
        TrainingWorlds(({}, "office"))  # type: ignore[arg-type]
    assert not (tmp_path / "team").exists() and not (tmp_path / "nogain").exists()


def test_a_train_json_whose_learned_gain_is_not_a_flag_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    path = train("office", timesteps=32, envs=1, out=str(out), progress=False, policy="FrontierRowPolicy",
                 ppo_kwargs={"n_steps": 32, "batch_size": 32}, learned_gain=gain.SHIPPED, **FRONTIER)
    meta = json.loads((out / "train.json").read_text())
    (out / "train.json").write_text(json.dumps({**meta, "learned_gain": "yes"}))
    with pytest.raises(ValueError, match="field 'learned_gain' must be true or false"):
        load_model(path.with_name("policy.pt"))


def test_the_cli_trains_on_the_mix_with_the_column(maps: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from frontier_gym import models
    from frontier_gym.cli import main

    out = tmp_path / "cli"
    code = main(["train", "--scenario", "office", "--timesteps", "32", "--envs", "2", "--action-mode", "frontier",
                 "--policy", "frontier-rows", "--map-dir", str(maps), "--mix-scenario-worlds",
                 "--learned-gain", models.gains()[0], "--out", str(out), "--eval-seeds", "1", "--eval-steps", "5",
                 "--quiet"])
    meta = json.loads((out / "train.json").read_text())
    assert code == 0 and meta["learned_gain"] is True and meta["worlds"][1]["world"]["map_dir"] == maps.name
    assert "world" not in meta["overrides"], "the maps are the mix's second world, not every world's"
    capsys.readouterr()
    for argv, message in (
        (["--mix-scenario-worlds"], "--mix-scenario-worlds mixes the scenario's worlds with the maps of --map-dir DIR"),
        (["--learned-gain", "nope"], "--learned-gain nope: neither a shipped gain"),
        (["--learned-gain", "--multi-agent", "--scenario", "hotel"], "train one robot: not with --multi-agent"),
        (["--path-distance", "--multi-agent", "--scenario", "hotel"], "train one robot: not with --multi-agent"),
        (["--learned-gain", "--engine", "rllib"], "are stable-baselines3's: not"),
    ):
        assert main(["train", *argv, "--out", str(tmp_path / "refused")]) == 2, argv
        assert message in capsys.readouterr().err, argv
