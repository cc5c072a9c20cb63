"""The benchmark protocol: disjoint, stable splits; the metrics from coverage curves; the
``frontier-gym benchmark`` command end to end on a tiny budget."""

from __future__ import annotations

import csv
import importlib.util
import json
import math

import pytest

from frontier_gym.cli import main
from frontier_gym.evaluation import benchmark as bm


def test_test_seeds_are_outside_everything_training_draws() -> None:
    seeds = bm.seeds_of_test_split(bm.DEFAULT_EPISODES)
    assert seeds == list(range(2**63, 2**63 + 20))
    assert all(bm.is_test_seed(s) for s in seeds)
    # frontier-gym train seeds worlds seed + i (seed < 2^32, i < 1024); autoresets draw below 2^63.
    assert not bm.is_test_seed(2**32 - 1 + 1023)
    assert not bm.is_test_seed(2**63 - 1)
    # Stable: more episodes extend the list, never reorder it.
    assert bm.seeds_of_test_split(30)[:20] == seeds


def test_the_vector_env_never_draws_a_test_seed() -> None:
    from frontier_gym.envs.vector import ExploreVectorEnv

    venv = ExploreVectorEnv(2, "office", world={"width": 8.0, "height": 8.0}, episode={"max_steps": 1})
    venv.reset(seed=0)
    drawn = [venv._draw_seed(i % 2) for i in range(2000)]
    assert not any(bm.is_test_seed(s) for s in drawn)
    venv.close()


def test_dataset_split_is_disjoint_and_stable(tmp_path) -> None:
    from frontier_gym._core import dataset_maps
    from frontier_gym.datasets import generate_maps

    generate_maps(tmp_path / "a", count=12, seed=0)

    def split(folder, which):
        return {p.split("/")[-1] for p in dataset_maps(str(folder), which, bm.DATASET_TEST_FRACTION)}

    train, test = split(tmp_path / "a", "train"), split(tmp_path / "a", "test")
    assert train and test and not (train & test)
    # Adding maps never moves a map from one split to the other.
    generate_maps(tmp_path / "b", count=24, seed=0)
    assert test <= split(tmp_path / "b", "test")
    assert train <= split(tmp_path / "b", "train")


def test_metrics_from_a_coverage_curve() -> None:
    coverage = [0.0, 0.5, 0.91, 0.96, 0.995]
    assert bm.first_step(coverage, 0.9) == 2
    assert bm.first_step(coverage, 0.99) == 4
    assert bm.first_step(coverage, 1.0) is None
    # An episode that ended early keeps its last value at later reporting steps.
    assert bm.explored_at(coverage, 2) == 0.91
    assert bm.explored_at(coverage, 1000) == 0.995
    mean, se = bm.mean_se([1.0, 2.0, 3.0, 4.0])
    assert mean == 2.5 and math.isclose(se, 1.2909944487358056 / 2)
    assert bm.mean_se([]) == (pytest.approx(math.nan, nan_ok=True),) * 2


def test_unknown_tracks_and_bad_counts_are_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match="unknown track 'mars'.*allowed are office"):
        bm.benchmark(["mars"], out=tmp_path)
    with pytest.raises(ValueError, match="episodes must be at least 1"):
        bm.benchmark(["office"], episodes=0, out=tmp_path)


def test_benchmark_command_end_to_end(tmp_path, capsys) -> None:
    out = tmp_path / "bench"
    code = main(["benchmark", "--track", "office", "--track", "hotel", "--agent", "nearest", "--agent", "random",
                 "--episodes", "2", "--budget", "30", "--out", str(out), "--quiet"])
    assert code == 0
    captured = capsys.readouterr()
    text = captured.out
    assert "| nearest frontier |" in text and "| random frontier |" in text
    result = json.loads((out / "benchmark.json").read_text())
    assert result["protocol"] is False, "a changed budget is not the protocol"
    assert result["protocol_version"] == bm.PROTOCOL_VERSION
    office, hotel = result["tracks"]["office"], result["tracks"]["hotel"]
    assert office["budget"] == 30 and office["report_at"] == [30]
    assert [e["seed"] for e in office["episodes"]] == [2**63, 2**63 + 1] * 2
    assert all(len(e["coverage"]) <= 31 for e in office["episodes"])
    assert hotel["robots"] == 2 and "overlap_fraction_mean" in hotel["summary"][0]
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert len(rows) == 8 and {r["track"] for r in rows} == {"office", "hotel"}
    # A 30-step budget: every episode ends by it (or, seldom, with no frontier left).
    assert {r["end_reason"] for r in rows} <= {"budget", "no_frontier_left"}
    assert all((r["end_reason"] == "budget") == (r["steps"] == "30") for r in rows)
    summary = list(csv.DictReader((out / "summary.csv").open()))
    assert [(s["track"], s["agent"]) for s in summary] == [
        ("office", "nearest"), ("office", "random"), ("hotel", "nearest"), ("hotel", "random")]
    assert all(0.0 < float(s["explored_at_30_mean"]) <= 1.0 for s in summary)
    assert all(sum(int(s[f"ended_{k}"]) for k in ("no_frontier_left", "explored_threshold", "budget")) == 2
               for s in summary)
    assert "| ended frontier/threshold/budget |" in text and "| 0/0/2 |" in text
    assert "### office" in (out / "results.md").read_text()
    # The plot needs the plot extra (the test extra has it; the base install does not).
    if importlib.util.find_spec("matplotlib") is not None:
        assert (out / "coverage_office.png").stat().st_size > 1000
    else:
        assert not (out / "coverage_office.png").exists()
        assert "coverage_office.png not written: the plot needs matplotlib" in captured.err


def test_the_same_benchmark_twice_gives_the_same_episodes(tmp_path) -> None:
    a = bm.benchmark(["office"], agents=["utility:n=2"], episodes=2, budget=40, out=tmp_path / "a", progress=False)
    b = bm.benchmark(["office"], agents=["utility:n=2"], episodes=2, budget=40, out=tmp_path / "b", progress=False)
    assert a["tracks"]["office"]["episodes"] == b["tracks"]["office"]["episodes"]


def test_the_buildings_track_plays_test_split_maps(tmp_path) -> None:
    from frontier_gym._core import dataset_maps
    from frontier_gym.datasets import generate_maps

    maps = tmp_path / "maps"
    generate_maps(maps, count=6, seed=0)
    result = bm.benchmark(["buildings"], agents=["nearest"], episodes=2, budget=5, out=tmp_path / "out", maps=maps,
                          progress=False)
    track = result["tracks"]["buildings"]
    assert track["dataset"] and len(track["episodes"]) == 2
    assert dataset_maps(str(maps), "test", bm.DATASET_TEST_FRACTION), "the test split must hold maps"


def test_bad_benchmark_arguments_are_usage_errors(capsys) -> None:
    assert main(["benchmark", "--track", "mars"]) == 2
    assert "invalid choice: 'mars'" in capsys.readouterr().err
    assert main(["benchmark", "--episodes", "0"]) == 2
    assert main(["benchmark", "--model", "no-such-model"]) == 2
    assert "neither a model file nor a shipped model name" in capsys.readouterr().err


def test_agents_beyond_the_baselines_are_paired_against_each_baseline(tmp_path) -> None:
    rows = [
        {"agent": a, "seed": s, "explored_at_10": v}
        for a, s, v in [("nearest", 1, 0.2), ("nearest", 2, 0.4), ("utility:n=2", 1, 0.3), ("utility:n=2", 2, 0.5),
                        ("model:m", 1, 0.5), ("model:m", 2, 0.6), ("model:m", 3, 0.9)]
    ]
    pairs = bm.paired(rows, (10,))
    assert [(p["agent"], p["against"], p["episodes"]) for p in pairs] == [("model:m", "nearest", 2), ("model:m", "utility:n=2", 2)]
    # The seeds both played only: (0.3, 0.2) against nearest, (0.2, 0.1) against utility.
    assert pairs[0]["diff_at_10_mean"] == pytest.approx(0.25) and pairs[0]["diff_at_10_se"] == pytest.approx(0.05)
    assert pairs[1]["diff_at_10_mean"] == pytest.approx(0.15)
    # End to end: a teacher beside a baseline gets its paired row in the table and the JSON.
    out = tmp_path / "bench"
    assert main(["benchmark", "--track", "office", "--agent", "nearest", "--agent", "oracle:n=2", "--episodes", "2",
                 "--budget", "40", "--out", str(out), "--quiet"]) == 0
    office = json.loads((out / "benchmark.json").read_text())["tracks"]["office"]
    (pair,) = office["paired"]
    assert (pair["agent"], pair["against"], pair["episodes"]) == ("oracle:n=2", "nearest", 2)
    by = {(e["agent"], e["seed"]): e["explored_at_40"] for e in office["episodes"]}
    diffs = [by[("oracle:n=2", s)] - by[("nearest", s)] for s in (2**63, 2**63 + 1)]
    assert pair["diff_at_40_mean"] == pytest.approx(sum(diffs) / 2)
    assert "agent minus baseline" in (out / "results.md").read_text()


def test_the_generalisation_track_plays_only_the_held_out_style(tmp_path) -> None:
    import json

    from frontier_gym._core import dataset_maps

    track = bm.TRACKS["generalisation"]
    assert track.maps is not None and track.maps.styles == (bm.HELD_OUT_STYLE,)
    result = bm.benchmark(["generalisation"], agents=["nearest"], episodes=3, budget=5, out=tmp_path, progress=False)
    folder = tmp_path / track.maps.folder
    manifest = json.loads((folder / "manifest.json").read_text())
    assert {m["style"] for m in manifest["maps"]} == {bm.HELD_OUT_STYLE}
    assert len(dataset_maps(str(folder), "test", track.maps.test_fraction)) == track.maps.count, "every map is a test map"
    played = {e["map"] for e in result["tracks"]["generalisation"]["episodes"]}
    assert played and all(name.endswith(f"_{bm.HELD_OUT_STYLE}.yaml") for name in played), played
    # The folder is reused, not regenerated, by a second run.
    stamp = (folder / "000_cave.pgm").stat().st_mtime_ns
    bm.benchmark(["generalisation"], agents=["nearest"], episodes=1, budget=2, out=tmp_path, progress=False)
    assert (folder / "000_cave.pgm").stat().st_mtime_ns == stamp

