"""The ``frontier-gym`` command line, run as a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_demo_json(tmp_path: Path) -> None:
    out = tmp_path / "m.png"
    r = _run("demo", "--steps", "60", "--quiet", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert {"steps", "explored_fraction", "map_png"} <= summary.keys()
    assert 1 <= summary["steps"] <= 60
    assert 0.0 < summary["explored_fraction"] <= 1.0
    assert Path(summary["map_png"]) == out
    assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert abs(summary["information_gain_m2"] - summary["entropy_drop_m2"]) <= 2e-3  # no penalties
    assert r.stderr == ""  # --quiet: no progress bar


def test_demo_is_deterministic(tmp_path: Path) -> None:
    a = _run("demo", "--steps", "30", "--quiet", "--out", str(tmp_path / "a.png"), "--json", "--seed", "3")
    b = _run("demo", "--steps", "30", "--quiet", "--out", str(tmp_path / "b.png"), "--json", "--seed", "3")
    assert a.returncode == b.returncode == 0
    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    for k in ("steps", "explored_fraction", "information_gain_m2", "path_length_m", "collisions"):
        assert ja[k] == jb[k], k
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_demo_draws_the_safe_region_of_the_safe_region_model(tmp_path: Path) -> None:
    import numpy as np
    from PIL import Image

    from frontier_gym.core.rendering import LEGEND

    colour = np.array(LEGEND["safe region"], dtype=np.uint8)
    pixels = {}
    for model in ("standard", "safe_region"):
        out = tmp_path / f"{model}.png"
        r = _run("demo", "--steps", "40", "--quiet", "--out", str(out), "--json", "--frontier-model", model)
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["frontier_model"] == model
        image = np.asarray(Image.open(out).convert("RGB"))
        pixels[model] = int(np.all(image == colour, axis=-1).sum())
    assert pixels["standard"] == 0 and pixels["safe_region"] > 100, pixels
    r = _run("demo", "--steps", "5", "--quiet", "--out", str(tmp_path / "x.png"), "--safe-range", "2")
    assert r.returncode == 2 and "--safe-range needs --frontier-model safe_region" in r.stderr, r.stderr


def test_demo_unknown_scenario_exits_2(tmp_path: Path) -> None:
    r = _run("demo", "--scenario", "ofice", "--steps", "5", "--quiet", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert "office" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_no_command_is_a_usage_error() -> None:
    r = _run()
    assert r.returncode == 2
    assert "usage" in r.stderr.lower()


def test_bench_detectors_agree_and_write_json(tmp_path: Path) -> None:
    out = tmp_path / "det.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "detectors", "--size", "200", "--steps", "20", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())
    import frontier_gym

    assert {r["detector"] for r in rows} == set(frontier_gym.frontier_detectors())
    assert len({r["steps"] for r in rows}) == 1, "every backend replays the same trajectory"
    naive = next(r for r in rows if r["detector"] == "naive")
    for r in rows:
        assert r["cells"] == 200 * 200 and 1 <= r["steps"] <= 20, r["detector"]
        # Every step moves the robot and changes cells, so each backend spends measurable time.
        assert r["map_events"] == r["steps"], r["detector"]
        assert r["median_ms"] > 0 and r["mean_ms"] > 0, r["detector"]
        assert r["speedup_vs_naive"] == pytest.approx(naive["median_ms"] / r["median_ms"]), r["detector"]
    assert naive["speedup_vs_naive"] == 1.0
    assert "exact backends agree" in proc.stdout
    assert all(r["precision"] == 1.0 and r["recall"] == 1.0 for r in rows if r["exact"])
    # The paper's FFD misses frontiers between sparse beams at long range (README, detectors).
    (paper,) = [r for r in rows if not r["exact"]]
    assert paper["detector"] == "ffd_paper"
    assert 0.0 < paper["recall"] < 1.0 and 0.0 < paper["precision"] <= 1.0, paper


def test_bench_step_prints_the_stage_table(tmp_path: Path) -> None:
    out = tmp_path / "step.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "--steps", "20", "--repeats", "1", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())
    assert [r["case"] for r in rows] == ["office", "office 4x"]
    assert rows[1]["cells"] == 4 * rows[0]["cells"]
    for r in rows:
        assert 0 < r["rust_total"] <= r["python_step"]


def test_bench_step_times_the_safe_region_model_beside_the_standard_one(tmp_path: Path) -> None:
    out = tmp_path / "step.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "step", "--scenario", "cave", "--safe-region",
         "--steps", "20", "--repeats", "2", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rows = {r["case"]: r for r in json.loads(out.read_text())}
    assert list(rows) == ["cave", "cave safe"]
    assert (rows["cave"]["frontier_model"], rows["cave safe"]["frontier_model"]) == ("standard", "safe_region")
    ratio = rows["cave safe"]["ratio_to_standard"]
    assert ratio == rows["cave safe"]["rust_total"] / rows["cave"]["rust_total"] > 0
    assert f"cave: the safe-region model's Rust step is {ratio:.2f}" in proc.stdout


def test_bench_detectors_rejects_unknown_backend() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "detectors", "--detector", "magic", "--size", "64", "--steps", "2"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "magic" in proc.stderr and "naive" in proc.stderr


def test_bench_vector_measures_every_vectorization(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")  # the dummy and subprocess rows are SB3's VecEnvs
    out = tmp_path / "vec.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "vector", "--worlds", "2", "--steps", "3", "--repeats", "1", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(out.read_text())
    assert row["worlds"] == 2
    for key in ("native_1t", "native_2t", "dummy", "subproc"):
        assert row[key] > 0, key
    assert row["threads_2_vs_1"] == row["native_2t"] / row["native_1t"]


def test_bench_ppo_measures_training_on_each_vectorization(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")  # PPO is SB3's
    out = tmp_path / "ppo.json"
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "bench", "ppo", "--worlds", "2", "--steps", "256", "--repeats", "1", "--frontier",
         "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(out.read_text())
    assert row["worlds"] == 2 and row["timesteps"] == 256
    for key in ("native_nature_cnn", "native", "dummy", "subproc"):
        assert row[key] > 0, key
    assert row["native_vs_dummy"] == row["native"] / row["dummy"]
    assert row["extractor_vs_nature_cnn"] == row["native"] / row["native_nature_cnn"]
    assert row["frontier_nature_cnn"] > 0 and row["frontier_rows"] > 0
    assert row["rows_vs_nature_cnn"] == row["frontier_rows"] / row["frontier_nature_cnn"]
    assert "PPO training steps per second" in proc.stdout and "frontier action mode" in proc.stdout


def test_eval_writes_runs_and_ranks_utility_above_random(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", "eval", "--agent", "utility:n=1", "--agent", "random",
         "--seeds", "0", "1", "--steps", "120", "--out", str(tmp_path), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    runs = json.loads((tmp_path / "runs.json").read_text())
    assert {r["agent"] for r in runs} == {"utility:n=1", "random"} and len(runs) == 4
    for r in runs:
        assert len(r["coverage"]) == r["steps"] + 1
        assert all(b >= a for a, b in zip(r["coverage"], r["coverage"][1:])), "coverage never decreases"
    mean = lambda agent: sum(r["explored_fraction"] for r in runs if r["agent"] == agent) / 2  # noqa: E731
    assert mean("utility:n=1") > mean("random")
    assert (tmp_path / "runs.csv").read_text().startswith("agent,seed,steps,end_reason,")
    assert "utility:n=1" in proc.stdout


def test_eval_runs_every_scenario_into_its_own_folder(tmp_path: Path) -> None:
    proc = _run("eval", "--scenario", "office", "--scenario", "hotel", "--agent", "nearest",
                "--seeds", "0", "--steps", "10", "--out", str(tmp_path), "--quiet")
    assert proc.returncode == 0, proc.stderr
    for scenario in ("office", "hotel"):
        (run,) = json.loads((tmp_path / scenario / "runs.json").read_text())
        assert run["agent"] == "nearest" and run["steps"] == 10, scenario
    assert "office, 1 robot(s)" in proc.stdout and "hotel, 2 robot(s)" in proc.stdout


def test_eval_writes_one_gif_per_agent_of_the_first_seed(tmp_path: Path) -> None:
    from PIL import Image

    gifs = tmp_path / "gifs"
    proc = _run(
        "eval", "--scenario", "hotel", "--agent", "nearest", "--agent", "utility:n=2", "--seeds", "0", "1",
        "--steps", "12", "--gif", str(gifs), "--gif-every", "3", "--out", str(tmp_path / "out"), "--quiet",
    )
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in gifs.iterdir()) == ["nearest.gif", "utility_n=2.gif"]
    for name in ("nearest.gif", "utility_n=2.gif"):
        with Image.open(gifs / name) as im:
            assert im.format == "GIF"
            assert im.n_frames == 5, "reset and steps 3, 6, 9, 12"
            assert im.is_animated
    runs = json.loads((tmp_path / "out" / "runs.json").read_text())
    assert {(r["agent"], r["seed"]): r["gif"] for r in runs} == {
        ("nearest", 0): str(gifs / "nearest.gif"),
        ("nearest", 1): None,
        ("utility:n=2", 0): str(gifs / "utility_n=2.gif"),
        ("utility:n=2", 1): None,
    }


def test_eval_rejects_unknown_agents() -> None:
    from frontier_gym.evaluation.evaluate import parse_agent

    assert parse_agent("utility:n=2") == ("utility", {"n": 2.0})
    with pytest.raises(ValueError, match="allowed"):
        parse_agent("greedy")
    with pytest.raises(ValueError, match="parameter"):
        parse_agent("utility:k=3")


# ---------------------------------------------------------------------------------------------
# Help, version, module entry point


def test_top_level_help_is_plain_text_with_the_exit_codes() -> None:
    r = _run("--help")
    assert r.returncode == 0, r.stderr
    assert "``" not in r.stdout, "no reStructuredText markup"
    for command in ("demo", "bench", "eval", "train", "maps"):
        assert command in r.stdout
    assert "exit status" in r.stdout and "usage error" in r.stdout
    assert "--trust-model" in r.stdout


def test_version_and_python_dash_m_frontier_gym() -> None:
    import frontier_gym

    r = subprocess.run([sys.executable, "-m", "frontier_gym", "--version"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == f"frontier-gym {frontier_gym.__version__}"


def test_every_train_option_has_help_text() -> None:
    from frontier_gym.cli import build_parser

    parser = build_parser()
    train = parser._subparsers._group_actions[0].choices["train"]  # type: ignore[union-attr]
    options = [a for a in train._actions if a.option_strings and a.dest != "help"]
    assert len(options) >= 14
    assert [a.option_strings[0] for a in options if not a.help] == []


def test_bench_subcommands_show_only_their_own_options() -> None:
    detectors = _run("bench", "detectors", "--help")
    assert detectors.returncode == 0
    assert "--size" in detectors.stdout and "--plot" in detectors.stdout
    assert "--worlds" not in detectors.stdout and "--repeats" not in detectors.stdout
    vector = _run("bench", "vector", "--help")
    assert "--worlds" in vector.stdout and "--size" not in vector.stdout


# ---------------------------------------------------------------------------------------------
# Outputs that went silently wrong


def test_scenarios_with_the_same_stem_get_distinct_folders(tmp_path: Path) -> None:
    import frontier_gym
    from frontier_gym.cli import scenario_folders

    assert scenario_folders(["office", "a/office.toml", "b/office.toml", "hotel"]) == ["office", "office_2", "office_3", "hotel"]
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "office.toml").write_text(frontier_gym.scenario_text("office"))
    proc = _run("eval", "--scenario", str(tmp_path / "a" / "office.toml"), "--scenario", str(tmp_path / "b" / "office.toml"),
                "--agent", "nearest", "--seeds", "0", "--steps", "5", "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["office", "office_2"]
    for sub in ("office", "office_2"):
        (run,) = json.loads((tmp_path / "out" / sub / "runs.json").read_text())
        assert run["steps"] == 5, sub


def test_coverage_legend_names_policies_readably(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib.figure

    from frontier_gym.evaluation import evaluate as ev

    assert ev.agent_label("utility:n=2") == "utility A/d^n, n = 2"
    assert ev.agent_label("utility") == "utility A/d^n, n = 1"
    assert ev.agent_label("exponential:lam=0.25") == "exponential, λ = 0.25"
    assert ev.agent_label("nearest") == "nearest frontier"
    assert ev.agent_label("utility:n=1,on_arrival=1") == "utility A/d^n, n = 1, reassigned on arrival"
    assert ev.agent_label("model:runs/ppo/model.zip") == "model ppo/model.zip"
    legends: list[list[str]] = []

    def capture(fig: matplotlib.figure.Figure, *args: object, **kwargs: object) -> None:
        legends.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    ev.evaluate("office", ["utility:n=2", "nearest"], [0], steps=3, out=str(tmp_path), progress=False)
    assert legends == [["utility A/d^n, n = 2", "nearest frontier"]]


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path: Path) -> None:
    # A log file or a pipe gets no redrawn bar (thousands of lines for one demo).
    r = _run("demo", "--steps", "300", "--out", str(tmp_path / "m.png"), "--json")
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", f"{len(r.stderr)} bytes on stderr: {r.stderr[:300]!r}"


def test_a_notice_is_one_line_on_stderr_and_a_logging_record(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    from frontier_gym.core.notices import pyplot

    code = "import sys\nsys.modules['matplotlib'] = None\nfrom frontier_gym.cli import main\nsys.exit(main(sys.argv[1:]))"
    r = subprocess.run(
        [sys.executable, "-c", code, "eval", "--agent", "nearest", "--seeds", "0", "--steps", "20", "--out", str(tmp_path), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip().splitlines() == [
        "frontier-gym: note: coverage.png not written: the plot needs matplotlib (pip install 'frontier-gym[plot]')"
    ]
    assert (tmp_path / "runs.csv").is_file()
    with caplog.at_level("WARNING", logger="frontier_gym"):
        assert pyplot("x.png") is not None  # matplotlib is here: no notice
    assert caplog.records == []


def test_an_error_that_is_no_exception_still_exits_with_one_line(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # A Rust panic reaches Python as pyo3's PanicException, a BaseException.
    from frontier_gym import cli
    from frontier_gym.cli import demo

    class Panic(BaseException):
        pass

    def panics(args: object) -> int:
        raise Panic("the core panicked")

    monkeypatch.setattr(demo, "run", panics)
    assert cli.main(["demo", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err == "frontier-gym: error: Panic: the core panicked\n", err
