"""The shipped models: found by name, loaded without unpickling, deterministic on test episodes,
and the frontier-mode model explores more than the nearest-frontier heuristic (slow)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import pytest

pytest.importorskip("torch")
pytest.importorskip("sb3_contrib")

from frontier_gym import models  # noqa: E402
from frontier_gym.cli import main  # noqa: E402
from frontier_gym.evaluation.benchmark import TRACKS, explored_at, seeds_of_test_split  # noqa: E402
from frontier_gym.evaluation.evaluate import run_episode  # noqa: E402
from frontier_gym.training.train import load_model  # noqa: E402

SHIPPED = ("office-frontier", "hotel-team-frontier", "office-buildings-frontier")


def test_every_shipped_model_has_a_card_and_weights() -> None:
    cards = models.available()
    assert set(SHIPPED) <= set(cards), f"shipped models missing: {set(SHIPPED) - set(cards)}"
    for name, card in cards.items():
        folder = models.path(name).parent
        assert card["name"] == name and card["track"] in TRACKS
        assert card["command"].startswith("python examples/train_shipped_models.py " + name)
        assert card["training_wall_time_s"] > 0 and card["timesteps"] > 0
        size = sum(f.stat().st_size for f in folder.iterdir())
        assert size < 4 * 2**20, f"{name}: {size} bytes, more than a few MB"
        assert not (folder / "model.zip").exists(), "only weights and train.json are shipped"


def test_the_office_buildings_model_reads_its_columns_and_never_met_a_cave() -> None:
    from frontier_gym.evaluation.benchmark import HELD_OUT_STYLE

    folder = models.path("office-buildings-frontier").parent
    meta = json.loads((folder / "train.json").read_text())
    assert meta["path_distance"] is True and meta["learned_gain"] is True
    # Its gain is the one trained without caves, and its maps had none: the generalisation
    # track's caves are unseen by everything the policy reads.
    assert (folder / "gain.pt").read_bytes() == (models.gain_folder("office-buildings-no-cave") / "gain.pt").read_bytes()
    assert json.loads((folder / "gain.json").read_text())["held_out_styles"] == [HELD_OUT_STYLE]
    assert meta["worlds"][1]["world"]["map_dir"] == f"maps-no-{HELD_OUT_STYLE}"
    model, _ = load_model(models.path("office-buildings-frontier"))
    assert model.observation_wrapper is not None and model.observation_space["frontiers"].shape == (16, 11)


def test_unknown_model_names_are_refused_with_the_shipped_names() -> None:
    with pytest.raises(ValueError, match="unknown model 'nope': shipped models are .*office-frontier"):
        models.path("nope")
    # A path is not a name: passed through unchanged.
    assert models.resolve("runs/ppo/model.zip") == "runs/ppo/model.zip"


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_model_loads_from_weights_and_replays_exactly(name: str) -> None:
    model, overrides = load_model(models.path(name))
    meta = json.loads((models.path(name).parent / "train.json").read_text())
    assert overrides == meta["overrides"]
    loaded = (model, overrides)
    track = TRACKS[models.available()[name]["track"]]
    runs = [
        run_episode(track.scenario, track.robots, f"model:{name}", seed, 60, loaded_model=loaded,
                    **track.episode_overrides(60))
        for seed in seeds_of_test_split(2) * 2
    ]
    assert runs[0]["coverage"] == runs[2]["coverage"] and runs[1]["coverage"] == runs[3]["coverage"]
    assert runs[0]["coverage"][-1] > runs[0]["coverage"][0], "the model must explore something in 60 steps"


def test_eval_takes_a_shipped_model_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["eval", "--model", "office-frontier", "--agent", "nearest", "--seeds", "0", "--steps", "20",
                 "--out", str(tmp_path), "--quiet"])
    assert code == 0
    runs = json.loads((tmp_path / "runs.json").read_text())
    assert [r["agent"] for r in runs] == ["nearest", "model:office-frontier"]
    assert main(["eval", "--model", "no-such-model"]) == 2
    assert "neither a model file nor a shipped model name" in capsys.readouterr().err


@pytest.mark.slow
def test_the_frontier_model_explores_more_than_nearest_frontier() -> None:
    """Five test episodes of the office track at 500 and 1000 steps: the shipped frontier-mode
    policy (per-row scores, taught by the lookahead teacher, then PPO) explores more than the
    nearest-frontier baseline, and far more than a random frontier. Deterministic, so this
    pins the model's behaviour on these five; over the track's 20 test episodes it is ahead in
    the mean at 250, 500, 1000 and 2000 steps (by about three standard errors at 500 only; see
    the docs' Learned policies)."""
    track = TRACKS["office"]
    loaded = load_model(models.path("office-frontier"))
    seeds = seeds_of_test_split(5)

    def mean_explored(agent: str) -> dict[int, float]:
        runs = [run_episode("office", 1, agent, s, 1000, loaded_model=loaded if agent.startswith("model:") else None,
                            **track.episode_overrides(1000)) for s in seeds]
        return {k: statistics.fmean(explored_at(r["coverage"], k) for r in runs) for k in (500, 1000)}

    model, nearest, random = mean_explored("model:office-frontier"), mean_explored("nearest"), mean_explored("random")
    for k in (500, 1000):
        assert model[k] > nearest[k], f"model {model[k]:.3f} vs nearest frontier {nearest[k]:.3f} after {k} steps"
        assert model[k] > random[k] + 0.1, f"model {model[k]:.3f} vs random frontier {random[k]:.3f} after {k} steps"


@pytest.mark.slow
def test_the_team_model_explores_more_than_utility_n2_at_1000_steps() -> None:
    """Three test episodes of the hotel track at 1000 steps: the shipped team policy (cloned from
    utility n = 1's team assignment with the teammates' goals in its table, DAgger, then PPO)
    explores more than utility n = 2 and far more than a random frontier. Deterministic, so this
    pins the model's behaviour on these three; over the track's 20 test episodes it is ahead of
    utility n = 2 by about six standard errors at 1000 steps (see the docs' Learned policies)."""
    track = TRACKS["hotel"]
    loaded = load_model(models.path("hotel-team-frontier"))
    seeds = seeds_of_test_split(3)

    def mean_explored(agent: str) -> float:
        runs = [run_episode("hotel", 2, agent, s, 1000, loaded_model=loaded if agent.startswith("model:") else None,
                            **track.episode_overrides(1000)) for s in seeds]
        return statistics.fmean(explored_at(r["coverage"], 1000) for r in runs)

    model, utility, random = (mean_explored(a) for a in ("model:hotel-team-frontier", "utility:n=2", "random"))
    assert model > utility, f"team model {model:.3f} vs utility n = 2 {utility:.3f} after 1000 steps"
    assert model > random + 0.2, f"team model {model:.3f} vs random frontier {random:.3f} after 1000 steps"


def test_a_bare_shipped_name_beats_a_folder_of_that_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "office-frontier").mkdir()
    assert models.resolve("office-frontier") == str(models.path("office-frontier"))
    assert models.resolve("./office-frontier") == "./office-frontier"


def test_shipped_models_are_labelled_by_name() -> None:
    from frontier_gym.evaluation.evaluate import agent_label

    assert agent_label("model:office-frontier") == "office-frontier (shipped)"
    assert agent_label(f"model:{models.path('office-frontier')}").startswith("model office-frontier/")


def test_the_benchmark_loads_each_model_once_per_track(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import frontier_gym.evaluation.evaluate
    from frontier_gym.evaluation.benchmark import benchmark

    calls = []
    real = frontier_gym.evaluation.evaluate.load_model

    def counting(path, trust=False):  # type: ignore[no-untyped-def]
        calls.append(path)
        return real(path, trust)

    # Where the evaluation loop looks it up (it imports it from frontier_gym.models.files).
    monkeypatch.setattr(frontier_gym.evaluation.evaluate, "load_model", counting)
    benchmark(["office"], agents=["model:office-frontier"], episodes=3, budget=5, out=tmp_path, progress=False)
    assert len(calls) == 1, f"3 episodes loaded the model {len(calls)} times"
