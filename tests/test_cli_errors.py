"""Bad command lines end in one line on stderr and a non-zero exit, never a traceback.

Exit codes: 2 when an argument, scenario, configuration, map or model file is rejected (before
anything runs), 1 when a valid command fails while running. Each case runs the CLI in a
subprocess, as a user would.
"""

from __future__ import annotations

import base64
import json
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest


def _run(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "frontier_gym.cli", *args], capture_output=True, text=True, timeout=timeout, cwd=cwd
    )


def _assert_one_line_error(r: subprocess.CompletedProcess[str], code: int, *fragments: str) -> str:
    """Exit ``code``, nothing on stdout's behalf of the error, and one stderr line holding each
    fragment (the option's name, the value given, what is allowed)."""
    assert r.returncode == code, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("frontier-gym"), lines[0]
    assert ": error: " in lines[0], lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def paths(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """A folder, a plain file, a path below that file (its parent is not a folder), a scenario
    file with an out-of-range field and one that is not TOML, a text file posing as a model."""
    root = tmp_path_factory.mktemp("cli_errors")
    (root / "dir").mkdir()
    (root / "file.txt").write_text("not a folder\n")
    (root / "bad_field.toml").write_text("[lidar]\nbeams = 0\n")
    (root / "not_toml.toml").write_text("[lidar\nbeams = \n")
    (root / "model.txt").write_text("not a model\n")
    with zipfile.ZipFile(root / "empty.zip", "w") as z:
        z.writestr("readme.txt", "a zip without a stable-baselines3 model in it")
    return {
        "dir": str(root / "dir"),
        "file": str(root / "file.txt"),
        "below_file": str(root / "file.txt" / "sub"),
        "bad_field": str(root / "bad_field.toml"),
        "not_toml": str(root / "not_toml.toml"),
        "text_model": str(root / "model.txt"),
        "empty_zip": str(root / "empty.zip"),
        "root": str(root),
    }


# (id, argv with {placeholders} from `paths`, fragments the one error line must hold)
USAGE_ERRORS: list[tuple[str, list[str], list[str]]] = [
    # top level
    ("no_command", [], ["COMMAND", "usage"]),
    ("unknown_command", ["explore"], ["explore", "demo"]),
    # demo
    ("demo_seed_negative", ["demo", "--seed", "-1"], ["--seed", "'-1'", "[0, 2^64)"]),
    ("demo_seed_above_u64", ["demo", "--seed", str(2**64)], ["--seed", str(2**64)]),
    ("demo_seed_not_a_number", ["demo", "--seed", "abc"], ["--seed", "'abc'", "integer"]),
    ("demo_steps_negative", ["demo", "--steps", "-1"], ["--steps", "'-1'"]),
    ("demo_steps_above_u32", ["demo", "--steps", str(2**32)], ["--steps", "2^32"]),
    ("demo_out_jpg", ["demo", "--out", "{root}/map.jpg"], ["--out", "map.jpg", ".png"]),
    ("demo_out_folder", ["demo", "--out", "{dir}"], ["--out", "dir"]),
    ("demo_out_below_a_file", ["demo", "--out", "{below_file}/map.png"], ["--out", "file.txt", "not a folder"]),
    ("demo_scenario_folder", ["demo", "--scenario", "{dir}"], ["--scenario", "a folder"]),
    ("demo_scenario_missing_toml", ["demo", "--scenario", "{root}/missing.toml"], ["--scenario", "missing.toml", "no such file"]),
    ("demo_scenario_unknown_name", ["demo", "--scenario", "ofice", "--steps", "2"], ["ofice", "office"]),
    ("demo_scenario_field_out_of_range", ["demo", "--scenario", "{bad_field}", "--steps", "2"], ["lidar.beams"]),
    ("demo_scenario_not_toml", ["demo", "--scenario", "{not_toml}", "--steps", "2"], ["not_toml.toml"]),
    # bench step (also without the subcommand)
    ("bench_repeats_zero", ["bench", "--repeats", "0"], ["--repeats", "'0'", "[1, 1000]"]),
    ("bench_steps_negative", ["bench", "step", "--steps", "-1"], ["--steps", "'-1'"]),
    ("bench_steps_zero", ["bench", "--steps", "0"], ["--steps", "'0'"]),
    ("bench_json_wrong_extension", ["bench", "--json", "{root}/out.txt"], ["--json", "out.txt", ".json"]),
    ("bench_json_folder", ["bench", "--json", "{dir}"], ["--json"]),
    ("bench_scenario_folder", ["bench", "--scenario", "{dir}"], ["--scenario", "a folder"]),
    ("bench_unknown_what", ["bench", "magic"], ["magic"]),
    ("bench_step_has_no_size", ["bench", "step", "--size", "64"], ["--size"]),
    # bench detectors
    ("bench_detectors_size_zero", ["bench", "detectors", "--size", "0"], ["--size", "'0'", "[40, 8192]"]),
    ("bench_detectors_size_huge", ["bench", "detectors", "--size", "1000000"], ["--size", "1000000"]),
    ("bench_detectors_unknown_detector", ["bench", "detectors", "--detector", "magic"], ["--detector", "magic", "naive"]),
    ("bench_detectors_steps_zero", ["bench", "detectors", "--steps", "0"], ["--steps"]),
    ("bench_detectors_plot_jpg", ["bench", "detectors", "--plot", "{root}/p.jpg"], ["--plot", "p.jpg", ".png"]),
    ("bench_detectors_plot_below_a_file", ["bench", "detectors", "--plot", "{below_file}/p.png"], ["--plot", "not a folder"]),
    # bench vector / ppo / soak
    ("bench_vector_worlds_zero", ["bench", "vector", "--worlds", "0"], ["--worlds", "'0'", "[1, 1024]"]),
    ("bench_vector_worlds_negative", ["bench", "vector", "--worlds", "-3"], ["--worlds", "'-3'"]),
    ("bench_vector_steps_zero", ["bench", "vector", "--steps", "0"], ["--steps"]),
    ("bench_vector_repeats_zero", ["bench", "vector", "--repeats", "0"], ["--repeats"]),
    ("bench_ppo_worlds_zero", ["bench", "ppo", "--worlds", "0"], ["--worlds"]),
    ("bench_ppo_steps_not_a_number", ["bench", "ppo", "--steps", "many"], ["--steps", "'many'"]),
    ("bench_soak_steps_zero", ["bench", "soak", "--steps", "0"], ["--steps"]),
    ("bench_soak_calls_negative", ["bench", "soak", "--calls", "-1"], ["--calls"]),
    ("bench_soak_worlds_zero", ["bench", "soak", "--worlds", "0"], ["--worlds"]),
    ("bench_soak_warmup_one", ["bench", "soak", "--warmup", "1"], ["--warmup", "[0, 0.9]"]),
    ("bench_soak_warmup_nan", ["bench", "soak", "--warmup", "nan"], ["--warmup", "'nan'"]),
    # eval
    ("eval_seed_negative", ["eval", "--seeds", "0", "-1"], ["--seeds", "'-1'"]),
    ("eval_seed_not_a_number", ["eval", "--seeds", "x"], ["--seeds", "'x'"]),
    ("eval_steps_zero", ["eval", "--steps", "0"], ["--steps", "'0'"]),
    ("eval_steps_negative", ["eval", "--steps", "-1"], ["--steps"]),
    ("eval_robots_zero", ["eval", "--robots", "0"], ["--robots", "'0'"]),
    ("eval_robots_above_the_config_limit", ["eval", "--robots", "100", "--agent", "nearest", "--seeds", "0", "--steps", "2",
                                           "--out", "{root}/e1", "--quiet"], ["robot.count", "100"]),
    ("eval_agent_unknown", ["eval", "--agent", "greedy"], ["--agent", "greedy", "allowed"]),
    ("eval_agent_parameter_not_a_number", ["eval", "--agent", "utility:n=abc"], ["--agent", "'abc'", "number"]),
    ("eval_agent_parameter_unknown", ["eval", "--agent", "utility:k=3"], ["--agent", "'k'"]),
    ("eval_agent_model_without_file", ["eval", "--agent", "model:"], ["--agent", "model:PATH"]),
    ("eval_agent_model_missing_file", ["eval", "--agent", "model:{root}/none.zip"], ["--agent", "none.zip", "no such file"]),
    ("eval_model_missing", ["eval", "--model", "{root}/none.zip"], ["--model", "none.zip", "no such file"]),
    ("eval_model_folder", ["eval", "--model", "{dir}"], ["--model", "a folder", "model.zip"]),
    ("eval_model_not_a_zip", ["eval", "--model", "{text_model}", "--agent", "nearest", "--out", "{root}/e2", "--quiet"],
     ["model.txt", "--trust-model"]),
    ("eval_model_not_a_zip_trusted", ["eval", "--model", "{text_model}", "--trust-model", "--agent", "nearest",
                                     "--out", "{root}/e3", "--quiet"], ["model.txt", "not a zip file"]),
    ("eval_model_foreign_zip_trusted", ["eval", "--model", "{empty_zip}", "--trust-model", "--agent", "nearest",
                                       "--out", "{root}/e4", "--quiet"], ["empty.zip", "not a stable-baselines3 model"]),
    ("eval_out_is_a_file", ["eval", "--out", "{file}"], ["--out", "an existing file"]),
    ("eval_out_below_a_file", ["eval", "--out", "{below_file}"], ["--out", "not a folder"]),
    ("eval_gif_is_a_file", ["eval", "--gif", "{file}"], ["--gif", "an existing file"]),
    ("eval_gif_every_negative", ["eval", "--gif-every", "-1"], ["--gif-every", "'-1'"]),
    ("eval_scenario_folder", ["eval", "--scenario", "{dir}"], ["--scenario", "a folder"]),
    ("eval_map_dir_missing", ["eval", "--map-dir", "{root}/no_maps"], ["--map-dir", "no such folder"]),
    ("eval_map_dir_is_a_file", ["eval", "--map-dir", "{file}"], ["--map-dir", "a file"]),
    ("eval_test_fraction_above_one", ["eval", "--test-fraction", "1.5"], ["--test-fraction", "'1.5'", "[0, 1]"]),
    ("eval_map_resolution_zero", ["eval", "--map-resolution", "0"], ["--map-resolution", "> 0"]),
    ("eval_split_without_map_dir", ["eval", "--split", "test", "--quiet"], ["--split", "--map-dir"]),
    ("eval_map_dir_without_maps", ["eval", "--map-dir", "{dir}", "--agent", "nearest", "--seeds", "0", "--steps", "2",
                                  "--out", "{root}/e5", "--quiet"], ["dir"]),
    # train
    ("train_timesteps_zero", ["train", "--timesteps", "0"], ["--timesteps", "'0'"]),
    ("train_timesteps_negative", ["train", "--timesteps", "-5"], ["--timesteps", "'-5'"]),
    ("train_envs_zero", ["train", "--envs", "0"], ["--envs", "'0'", "[1, 1024]"]),
    ("train_threads_negative", ["train", "--threads", "-1"], ["--threads", "'-1'", "[0, 256]"]),
    ("train_threads_above_limit", ["train", "--threads", "257"], ["--threads", "'257'"]),
    ("train_seed_negative", ["train", "--seed", "-1"], ["--seed"]),
    ("train_seed_above_u32", ["train", "--seed", str(2**32)], ["--seed", "2^32"]),
    ("train_eval_seeds_zero", ["train", "--eval-seeds", "0"], ["--eval-seeds", "'0'"]),
    ("train_eval_steps_zero", ["train", "--eval-steps", "0"], ["--eval-steps"]),
    ("train_out_is_a_file", ["train", "--out", "{file}"], ["--out", "an existing file"]),
    ("train_action_mode_unknown", ["train", "--action-mode", "teleport"], ["--action-mode", "teleport", "frontier"]),
    ("train_algo_unknown", ["train", "--algo", "dqn"], ["--algo", "dqn", "ppo"]),
    ("train_policy_unknown", ["train", "--policy", "rows"], ["--policy", "'rows'", "frontier-rows", "multi-input"]),
    ("train_row_policy_velocity", ["train", "--policy", "frontier-rows", "--action-mode", "velocity", "--timesteps", "1",
                                   "--out", "{root}/rp"], ["FrontierRowPolicy", "'frontier'", "velocity"]),
    ("train_scenario_folder", ["train", "--scenario", "{dir}"], ["--scenario", "a folder"]),
    # maps
    ("maps_without_out", ["maps"], ["--out"]),
    ("maps_count_zero", ["maps", "--out", "{root}/m1", "--count", "0"], ["--count", "'0'", "[1, 100000]"]),
    ("maps_count_not_a_number", ["maps", "--out", "{root}/m1", "--count", "ten"], ["--count", "'ten'"]),
    ("maps_seed_negative", ["maps", "--out", "{root}/m1", "--seed", "-1"], ["--seed"]),
    ("maps_out_is_a_file", ["maps", "--out", "{file}"], ["--out", "an existing file"]),
    ("maps_test_fraction_negative", ["maps", "--out", "{root}/m1", "--test-fraction", "-0.1"], ["--test-fraction"]),
]


@pytest.mark.parametrize(("argv", "fragments"), [c[1:] for c in USAGE_ERRORS], ids=[c[0] for c in USAGE_ERRORS])
def test_bad_invocation_is_one_line_and_exit_2(paths: dict[str, str], argv: list[str], fragments: list[str]) -> None:
    args = [a.format(**paths) for a in argv]
    r = _run(*args, cwd=Path(paths["root"]))
    _assert_one_line_error(r, 2, *(f.format(**paths) for f in fragments))
    # Nothing ran: no output files next to the rejected arguments.
    assert not (Path(paths["root"]) / "frontier_gym_demo.png").exists()
    assert not (Path(paths["root"]) / "m1").exists()


def test_write_failure_while_running_is_one_line_and_exit_1(tmp_path: Path) -> None:
    # /proc accepts the path check (it is a folder) but refuses the file: a runtime failure.
    if not Path("/proc/self").is_dir():
        pytest.skip("needs /proc")
    r = _run("demo", "--steps", "2", "--quiet", "--out", "/proc/frontier_gym_map.png")
    _assert_one_line_error(r, 1, "/proc/frontier_gym_map.png")


def test_gif_without_pillow_is_one_line_and_exit_1(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['PIL'] = None\n"
        "from frontier_gym.cli import main\n"
        f"sys.exit(main(['eval', '--agent', 'nearest', '--seeds', '0', '--steps', '2', '--quiet', "
        f"'--out', {str(tmp_path / 'e')!r}, '--gif', {str(tmp_path / 'g')!r}]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    _assert_one_line_error(r, 1, "Pillow")
    assert not (tmp_path / "e").exists(), "the check comes before any episode"


def test_eval_says_on_stderr_that_coverage_png_needs_matplotlib(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from frontier_gym.cli import main\n"
        f"sys.exit(main(['eval', '--agent', 'nearest', '--seeds', '0', '--steps', '3', '--quiet', '--out', {str(tmp_path)!r}]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "runs.json").is_file() and not (tmp_path / "coverage.png").exists()
    assert "coverage.png" in r.stderr and "matplotlib" in r.stderr


# ---------------------------------------------------------------------------------------------
# Model files: nothing is unpickled without --trust-model.


class _CreatesMarker:
    """Unpickling this object opens (so creates) a marker file: a stand-in for any code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (self.marker, "w"))


def _crafted_sb3_zip(path: Path, marker: Path) -> Path:
    """A zip laid out like a stable-baselines3 model whose ``data`` holds a pickled object
    (as SB3 stores non-JSON values) that creates ``marker`` when unpickled."""
    payload = base64.b64encode(pickle.dumps(_CreatesMarker(marker))).decode()
    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": payload}}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("_stable_baselines3_version", "2.3.0")
    return path


def test_crafted_model_zip_is_not_unpickled_without_trust_model(tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    model = _crafted_sb3_zip(tmp_path / "model.zip", marker)
    r = _run("eval", "--model", str(model), "--agent", "nearest", "--seeds", "0", "--steps", "2", "--quiet",
             "--out", str(tmp_path / "out"))
    _assert_one_line_error(r, 2, "model.zip", "--trust-model", "arbitrary code")
    assert not marker.exists(), "the crafted pickle ran"
    assert not (tmp_path / "out").exists(), "refused before any episode"
    # The same file given as an agent spec is refused the same way.
    r = _run("eval", "--agent", f"model:{model}", "--seeds", "0", "--steps", "2", "--quiet", "--out", str(tmp_path / "out"))
    _assert_one_line_error(r, 2, "--trust-model")
    assert not marker.exists()


def test_trust_model_hands_the_file_to_stable_baselines3(tmp_path: Path) -> None:
    """The payload of the test above is live: with --trust-model SB3's loader runs it (which
    is why the flag exists), and the failure that follows is still one line."""
    pytest.importorskip("stable_baselines3")
    marker = tmp_path / "marker"
    model = _crafted_sb3_zip(tmp_path / "model.zip", marker)
    r = _run("eval", "--model", str(model), "--trust-model", "--agent", "nearest", "--seeds", "0", "--steps", "2",
             "--quiet", "--out", str(tmp_path / "out"))
    assert marker.exists(), "SB3's load unpickled the data"
    _assert_one_line_error(r, 2, "model.zip", "stable-baselines3 could not load it")


def test_crafted_policy_weights_beside_train_json_are_refused_even_when_trusted(tmp_path: Path) -> None:
    """A run folder is read with torch.load(weights_only=True): a pickle of anything but
    tensors is refused, --trust-model or not."""
    pytest.importorskip("torch")
    marker = tmp_path / "marker"
    (tmp_path / "policy.pt").write_bytes(pickle.dumps(_CreatesMarker(marker)))
    (tmp_path / "model.zip").write_bytes(b"unused")
    (tmp_path / "train.json").write_text(json.dumps({
        "format": 1, "scenario": "office", "algo": "ppo", "policy": "MultiInputPolicy", "model_file": "model.zip",
        "policy_file": "policy.pt", "algo_kwargs": {}, "policy_kwargs": {}, "overrides": {},
    }))
    for extra in ([], ["--trust-model"]):
        r = _run("eval", "--model", str(tmp_path / "model.zip"), *extra, "--agent", "nearest", "--seeds", "0",
                 "--steps", "2", "--quiet", "--out", str(tmp_path / "out"))
        _assert_one_line_error(r, 2, "policy.pt", "not a file of tensors only")
        assert not marker.exists(), extra


def test_train_json_naming_a_path_outside_its_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "model.zip").write_bytes(b"unused")
    (tmp_path / "train.json").write_text(json.dumps({
        "algo": "ppo", "model_file": "model.zip", "policy_file": "../elsewhere.pt", "algo_kwargs": {}, "overrides": {},
        "scenario": "office",
    }))
    r = _run("eval", "--model", str(tmp_path / "model.zip"), "--agent", "nearest", "--seeds", "0", "--steps", "2",
             "--quiet", "--out", str(tmp_path / "out"))
    _assert_one_line_error(r, 2, "policy_file", "../elsewhere.pt")


def test_detector_plot_without_matplotlib_fails_before_the_benchmark(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from frontier_gym.cli import main\n"
        f"sys.exit(main(['bench', 'detectors', '--size', '64', '--steps', '2', '--plot', {str(tmp_path / 'p.png')!r}]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    _assert_one_line_error(r, 1, "--plot", "matplotlib")
    assert r.stdout == "", "no benchmark table: it did not run"


def test_frontier_gym_traceback_adds_the_traceback_for_reports(tmp_path: Path) -> None:
    import os

    args = ["-m", "frontier_gym.cli", "demo", "--steps", "2", "--quiet", "--out", "/proc/frontier_gym_map.png"]
    if not Path("/proc/self").is_dir():
        pytest.skip("needs /proc")
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "FRONTIER_GYM_TRACEBACK": "1"})
    assert r.returncode == 1
    assert r.stderr.startswith("frontier-gym: error: ") and "Traceback" in r.stderr
