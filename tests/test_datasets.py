"""Map datasets: a folder of map files, a reproducible split, one map per episode seed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from frontier_gym import ConfigError
from frontier_gym._core import dataset_maps
from frontier_gym.datasets import STYLES, generate_maps
from frontier_gym.envs.vector import ExploreVectorEnv


@pytest.fixture(scope="module")
def maps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("maps")
    generate_maps(out, count=10, seed=3)
    return out


def dataset(map_dir: Path, **world: object) -> dict[str, object]:
    return {"world": {"generator": "dataset", "map_dir": str(map_dir), **world}}


def test_the_generated_set_has_every_style_and_a_manifest(maps: Path) -> None:
    manifest = json.loads((maps / "manifest.json").read_text())
    assert manifest["count"] == 10 and len(manifest["maps"]) == 10
    assert {m["style"] for m in manifest["maps"]} == set(STYLES)
    for m in manifest["maps"]:
        assert (maps / m["file"]).is_file() and (maps / m["image"]).is_file()
        assert m["split"] in ("train", "test")
    assert dataset_maps(str(maps)) == sorted(m["file"] for m in manifest["maps"]), "one map per YAML"
    sizes = {(m["width_cells"], m["height_cells"]) for m in manifest["maps"]}
    assert len(sizes) == 10, "varied sizes"
    test = [m["file"] for m in manifest["maps"] if m["split"] == "test"]
    assert test == (dataset_maps(str(maps), "test") if test else [])


def test_the_same_arguments_write_the_same_maps(maps: Path, tmp_path: Path) -> None:
    generate_maps(tmp_path, count=3, seed=3)
    for name in ("000_office.pgm", "001_hotel.yaml", "002_warehouse.pgm"):
        assert (tmp_path / name).read_bytes() == (maps / name).read_bytes(), name


def test_the_same_seed_picks_the_same_map(maps: Path) -> None:
    env = frontier_gym.make("office", **dataset(maps))
    picked = {}
    for seed in range(12):
        env.reset(seed=seed)
        picked[seed] = (env.map_file, env.ground_truth().copy())
    assert len({p for p, _ in picked.values()}) >= 4, "seeds spread over the maps"
    other = frontier_gym.make("office", **dataset(maps))
    for seed in (5, 0, 11, 5):
        other.reset(seed=seed)
        assert other.map_file == picked[seed][0]
        np.testing.assert_array_equal(other.ground_truth(), picked[seed][1])
    fixed = frontier_gym.make("office", world={**dataset(maps)["world"], "seed": 4})
    files = set()
    for seed in range(4):
        fixed.reset(seed=seed)
        files.add(fixed.map_file)
    assert len(files) == 1, "world.seed fixes the map"


def test_splits_are_disjoint_and_stable_when_files_are_added(maps: Path, tmp_path: Path) -> None:
    for f in maps.iterdir():
        shutil.copy(f, tmp_path / f.name)
    train = dataset_maps(str(tmp_path), "train", 0.3)
    test = dataset_maps(str(tmp_path), "test", 0.3)
    assert not set(train) & set(test)
    assert sorted(train + test) == dataset_maps(str(tmp_path), "all")
    # Add maps under new names (the YAML names its image, so both are copied and renamed).
    for i, name in enumerate(train[:3] + test[:2]):
        new = f"extra_{i}"
        shutil.copy(tmp_path / name.replace(".yaml", ".pgm"), tmp_path / f"{new}.pgm")
        text = (tmp_path / name).read_text().replace(name.replace(".yaml", ".pgm"), f"{new}.pgm")
        (tmp_path / f"{new}.yaml").write_text(text)
    train2 = dataset_maps(str(tmp_path), "train", 0.3)
    test2 = dataset_maps(str(tmp_path), "test", 0.3)
    assert set(train) <= set(train2) and set(test) <= set(test2), "no file changes split"
    assert len(train2) + len(test2) == 15
    env = frontier_gym.make("office", **dataset(tmp_path, split="test", test_fraction=0.3))
    for seed in range(8):
        env.reset(seed=seed)
        assert Path(env.map_file).name in test2


def test_the_vector_env_draws_maps_per_world_like_single_envs(maps: Path) -> None:
    n = 3
    venv = ExploreVectorEnv(n, "office", **dataset(maps))
    envs = [frontier_gym.make("office", **dataset(maps)) for _ in range(n)]
    obs, _ = venv.reset(seed=20)
    singles = [e.reset(seed=20 + i)[0] for i, e in enumerate(envs)]
    assert len({e.map_file for e in envs}) > 1, "the worlds play different maps"
    rng = np.random.default_rng(0)
    for step in range(40):
        for i in range(n):
            for key in obs:
                np.testing.assert_array_equal(obs[key][i], singles[i][key], err_msg=f"{key} world {i} step {step}")
        actions = rng.uniform(-1, 1, size=(n, 2)).astype(np.float32)
        obs, rewards, term, trunc, _ = venv.step(actions)
        for i, e in enumerate(envs):
            o, r, t, tr, _ = e.step(actions[i])
            assert r == rewards[i]
            singles[i] = o
            assert not (t or tr)
    venv.close()


def test_an_episode_runs_on_dataset_worlds_of_different_sizes(maps: Path) -> None:
    env = frontier_gym.make("office", **dataset(maps))
    shapes = set()
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        shapes.add(env.ground_truth().shape)
        total = 0.0
        for _ in range(30):
            assert env.observation_space.contains(obs), "the spaces hold on every map"
            obs, r, terminated, truncated, info = env.step(env.action_space.sample())
            total += r
            if terminated or truncated:
                break
        assert total > 0, "the robot learns something of every map"
    assert len(shapes) > 1, "maps of several sizes"


def test_a_nearest_frontier_episode_explores_a_dataset_map(maps: Path) -> None:
    from frontier_gym.agents import NearestFrontier

    env = frontier_gym.make("office", action={"mode": "frontier"}, episode={"max_steps": 150}, **dataset(maps))
    env.reset(seed=2)
    agent = NearestFrontier(env)
    explored = 0.0
    for _ in range(150):
        _, _, terminated, truncated, info = env.step(agent.act())
        explored = info["explored_fraction"]
        if terminated or truncated:
            break
    assert explored > 0.2, explored


def test_empty_folders_and_empty_splits_name_the_folder(tmp_path: Path, maps: Path) -> None:
    with pytest.raises(ConfigError, match=rf"world\.map_dir.*{tmp_path}.*holds no map file.*\*\.yaml, \*\.yml, \*\.pgm, \*\.png"):
        frontier_gym.make("office", **dataset(tmp_path))
    with pytest.raises(ConfigError, match=r"world\.map_dir.*none of the 10 maps.*test split"):
        frontier_gym.make("office", **dataset(maps, split="test", test_fraction=0.0))
    with pytest.raises(FileNotFoundError, match="absent"):
        frontier_gym.make("office", **dataset(tmp_path / "absent"))
    with pytest.raises(ConfigError, match=r"world\.split.*`all`, `train`, `test`"):
        frontier_gym.make("office", **dataset(maps, split="validation"))
    with pytest.raises(ConfigError, match=r"world\.test_fraction"):
        frontier_gym.make("office", **dataset(maps, test_fraction=2.0))
    with pytest.raises(ConfigError, match=r"world\.map_dir.*must be set"):
        frontier_gym.make("office", world={"generator": "dataset"})
    with pytest.raises(ConfigError, match=r"world\.split.*read only when world\.generator = \"dataset\""):
        frontier_gym.make("office", world={"split": "test"})


def test_unknown_reset_options_are_errors(maps: Path) -> None:
    env = frontier_gym.make("office")
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) 'mapfile'.*allowed are 'map_file'"):
        env.reset(seed=0, options={"mapfile": "x.yaml"})
    par = frontier_gym.parallel_env("office")
    with pytest.warns(UserWarning, match=r"unknown reset option\(s\) 'level'.*ignored"):
        par.reset(seed=0, options={"level": 2})
    par.reset(seed=0, options={"map_file": str(maps / "000_office.yaml")})
    assert par.sim.map_file is not None and Path(par.sim.map_file).name == "000_office.yaml"
    venv = ExploreVectorEnv(2, "office")
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) 'map_file': allowed is 'reset_mask'"):
        venv.reset(seed=0, options={"map_file": "x"})
    venv.close()


def test_the_cli_writes_a_dataset_and_evaluates_on_its_test_split(tmp_path: Path) -> None:
    from frontier_gym.cli import main

    out = tmp_path / "maps"
    assert main(["maps", "--out", str(out), "--count", "5", "--seed", "1", "--quiet"]) == 0
    assert len(dataset_maps(str(out))) == 5
    code = main(
        ["eval", "--map-dir", str(out), "--split", "all", "--agent", "nearest", "--seeds", "0", "1",
         "--steps", "20", "--out", str(tmp_path / "eval"), "--quiet"]
    )
    assert code == 0
    runs = json.loads((tmp_path / "eval" / "runs.json").read_text())
    assert len(runs) == 2
    assert main(["eval", "--split", "test", "--quiet"]) == 2, "--split needs --map-dir"


def test_the_generated_open_fields_keep_their_narrow_gaps(maps: Path) -> None:
    """The open_field scenario closes gaps narrower than world.open_field.min_gap; the set keeps
    them (maps users bring have them, and the published set stays as it was): each open-field
    map is its world with min_gap = 0, not the scenario's."""
    from frontier_gym._core import Simulator

    entries = [m for m in json.loads((maps / "manifest.json").read_text())["maps"] if m["style"] == "open_field"]
    assert entries
    for m in entries:
        world = {**m["world"], "seed": m["world_seed"]}
        env = frontier_gym.make("open_field", world={"generator": "file", "map_file": str(maps / m["file"]),
                                                     "resolution": m["resolution"]})
        env.reset(seed=0)
        saved = env.unwrapped.ground_truth()
        kept = Simulator("open_field", {"world": world}).ground_truth()
        params = {k: v for k, v in world["open_field"].items() if k != "min_gap"}
        closed = Simulator("open_field", {"world": {**world, "open_field": params}}).ground_truth()
        np.testing.assert_array_equal(saved, kept, err_msg=f"{m['file']} is not its world with min_gap = 0")
        assert (closed & ~saved).any(), f"{m['file']}: the scenario's min_gap would change nothing here"


def test_eval_on_a_folder_of_ones_own_maps_plays_them_all_and_names_each_runs_map(
    tmp_path: Path, maps: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from frontier_gym.cli import main

    own = tmp_path / "own"
    own.mkdir()
    for f in sorted(maps.glob("*.pgm"))[:4]:  # the maps without the manifest: a user's folder
        shutil.copy(f, own / f.name)
        shutil.copy(f.with_suffix(".yaml"), own / f.with_suffix(".yaml").name)
    seeds = [str(s) for s in range(8)]
    out = tmp_path / "eval"
    code = main(["eval", "--map-dir", str(own), "--agent", "nearest", "--seeds", *seeds, "--steps", "15",
                 "--explored-threshold", "0.5", "--out", str(out), "--quiet"])
    assert code == 0
    err = capsys.readouterr().err
    assert "every map is played (no manifest.json" in err, err
    runs = json.loads((out / "runs.json").read_text())
    played = {r["map"] for r in runs}
    assert played <= {f.name for f in own.glob("*.yaml")} and len(played) >= 2, played
    # Each run says why it ended: the 15-step budget, or half of the map known.
    for r in runs:
        assert r["end_reason"] in ("budget", "explored_threshold", "no_frontier_left"), r
        if r["end_reason"] == "budget":
            assert r["steps"] == 15
        if r["end_reason"] == "explored_threshold":
            assert r["explored_fraction"] >= 0.5
    with (out / "runs.csv").open() as f:
        assert "map" in f.readline().strip().split(","), "runs.csv names the map"
    # A dataset of frontier-gym maps keeps its test split by default.
    code = main(["eval", "--map-dir", str(maps), "--agent", "nearest", "--seeds", *seeds, "--steps", "5",
                 "--out", str(tmp_path / "eval_test"), "--quiet"])
    assert code == 0
    test_maps = {Path(p).name for p in dataset_maps(str(maps), "test")}
    assert {r["map"] for r in json.loads((tmp_path / "eval_test" / "runs.json").read_text())} <= test_maps


def test_eval_explored_threshold_zero_is_off_and_the_episode_ends_by_its_budget(tmp_path: Path) -> None:
    from frontier_gym.cli import main

    out = tmp_path / "eval"
    assert main(["eval", "--agent", "nearest", "--seeds", "0", "--steps", "25", "--explored-threshold", "0",
                 "--out", str(out), "--quiet"]) == 0
    (run,) = json.loads((out / "runs.json").read_text())
    assert run["steps"] == 25 and run["end_reason"] == "budget", run


def test_chosen_styles_cycle_and_a_bad_style_is_named(tmp_path: Path) -> None:
    manifest = generate_maps(tmp_path / "caves", count=4, seed=1, styles=["cave", "open_field"])
    assert [m["style"] for m in manifest["maps"]] == ["cave", "open_field", "cave", "open_field"]
    assert manifest["styles"] == ["cave", "open_field"]
    assert sorted(p.name for p in (tmp_path / "caves").glob("*.yaml")) == [
        "000_cave.yaml", "001_open_field.yaml", "002_cave.yaml", "003_open_field.yaml"]
    with pytest.raises(ValueError, match="unknown map style 'castle' in styles: allowed are office, hotel"):
        generate_maps(tmp_path / "bad", count=1, styles=["castle"])
    with pytest.raises(ValueError, match="names a style twice"):
        generate_maps(tmp_path / "bad", count=1, styles=["cave", "cave"])
    with pytest.raises(ValueError, match="non-empty list of map styles"):
        generate_maps(tmp_path / "bad", count=1, styles="cave")


def test_a_held_out_style_leaves_the_training_folder_and_the_rest_keep_their_split(maps: Path, tmp_path: Path) -> None:
    from frontier_gym.datasets import without_styles

    subset = without_styles(maps, ["cave"], tmp_path / "train")
    full = json.loads((maps / "manifest.json").read_text())["maps"]
    kept = [m for m in full if m["style"] != "cave"]
    assert len(kept) < len(full), "the fixture holds caves"
    assert subset["held_out_styles"] == ["cave"] and subset["maps"] == kept
    assert dataset_maps(str(tmp_path / "train")) == sorted(m["file"] for m in kept), "no cave left"
    for which in ("train", "test"):
        expected = [m["file"] for m in kept if m["split"] == which]
        if expected:
            assert dataset_maps(str(tmp_path / "train"), which) == expected, f"{which} split moved"
    name = kept[0]["file"]
    assert (tmp_path / "train" / name).read_bytes() == (maps / name).read_bytes()
    with pytest.raises(ValueError, match="every map of .* is of a held-out style"):
        without_styles(maps, list(STYLES), tmp_path / "none")
    with pytest.raises(ValueError, match="has no manifest.json"):
        without_styles(tmp_path / "train" / "nowhere", ["cave"], tmp_path / "x")


def test_maps_styles_on_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from frontier_gym.cli import main

    assert main(["maps", "--out", str(tmp_path / "m"), "--count", "2", "--styles", "cave, warehouse", "--quiet"]) == 0
    assert sorted(p.name for p in (tmp_path / "m").glob("*.yaml")) == ["000_cave.yaml", "001_warehouse.yaml"]
    assert main(["maps", "--out", str(tmp_path / "n"), "--styles", "cave,igloo"]) == 2
    assert "unknown map style 'igloo'" in capsys.readouterr().err
