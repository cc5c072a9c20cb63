"""Hostile and careless inputs of the Python layer, second round: each case once was coerced
silently, hung, or failed with a builtin error naming nothing. One named regression test each,
in its own interpreter (``run_case`` of test_hardening.py), asserting the exception type, that it
is an ``Exception``, one line under 400 characters, and what the message names."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from test_hardening import assert_raises, run_case

SMALL = "lidar={'beams': 30}"


@pytest.mark.parametrize(
    ("robots", "shown"),
    [("2.9", "2.9"), ("'3'", "'3'"), ("True", "True"), ("float('nan')", "nan"), ("[2]", "[2]"), ("-0.5", "-0.5"), ("0", "0")],
)
def test_parallel_env_robots_must_be_a_positive_integer(robots: str, shown: str) -> None:
    outcome = run_case(f"fg.parallel_env('hotel', robots={robots}, {SMALL})")
    assert_raises(outcome, "ConfigError", "robots must be a positive integer", shown)


def test_parallel_env_robots_and_robot_count_must_agree() -> None:
    outcome = run_case(f"fg.parallel_env('hotel', robots=3, robot={{'count': 2}}, {SMALL})")
    assert_raises(outcome, "ConfigError", "robots=3", "robot.count=2", "disagree")


@pytest.mark.parametrize(
    ("table", "kind"), [("episode=[('max_steps', 7)]", "list"), ("robot=[1, 2]", "list"), ("episode='x'", "str"), ("name=3", "int")]
)
@pytest.mark.parametrize("env", ["fg.parallel_env('hotel', ", "fg.make('office', ", "fg.vector.ExploreVectorEnv(2, 'office', "])
def test_a_table_that_is_not_a_dict_is_named(env: str, table: str, kind: str) -> None:
    key = table.split("=")[0]
    outcome = run_case(f"import frontier_gym.vector\n{env}{table})")
    assert_raises(outcome, "ConfigError", f"`{key}`", kind)


@pytest.mark.parametrize(
    ("kwargs", "needles"),
    [
        ("num_envs=1.7", ["num_envs", "float", "1.7"]),
        ("num_envs='2'", ["num_envs", "str"]),
        ("num_envs=True", ["num_envs", "bool"]),
        ("num_envs=None", ["num_envs", "NoneType"]),
        ("num_envs=2**64", ["num_envs", "[1, 4096]"]),
        ("num_envs=float('nan')", ["num_envs", "nan"]),
        ("num_envs=2, threads=1.9", ["threads", "1.9"]),
        ("num_envs=2, threads=-1", ["threads", "[0, 256]"]),
        ("num_envs=2, copy='no'", ["copy", "True or False", "'no'"]),
    ],
)
def test_vector_env_arguments_are_checked_not_coerced(kwargs: str, needles: list[str]) -> None:
    outcome = run_case(f"from frontier_gym.vector import ExploreVectorEnv\nExploreVectorEnv({kwargs}, {SMALL})")
    assert_raises(outcome, "ConfigError", *needles)


@pytest.mark.parametrize(("call", "needles"), [("reset(seed={1, 2})", ["seed", "{1, 2}"]), ("reset(options=[1])", ["options", "list"])])
def test_vector_reset_arguments_are_checked(call: str, needles: list[str]) -> None:
    outcome = run_case(f"from frontier_gym.vector import ExploreVectorEnv\nExploreVectorEnv(2, {SMALL}).{call}")
    assert_raises(outcome, "ValueError", *needles)


@pytest.mark.parametrize("mode", ["velocity", "waypoint"])
@pytest.mark.parametrize("action", ["bytearray(b'ab')", "memoryview(b'ab')"])
def test_byte_buffers_are_not_actions(mode: str, action: str) -> None:
    outcome = run_case(f"env = fg.make('office', action={{'mode': '{mode}'}}, {SMALL})\nenv.reset(seed=0)\nenv.step({action})")
    assert_raises(outcome, "ActionError", type_name := action.split("(")[0], f"{mode} actions are two numbers")
    assert type_name in outcome["message"]


@pytest.mark.parametrize(
    ("spec", "needles"),
    [
        ("random:seed=9007199254740993", None),
        ("random:seed=1e23", ["seed", "integer"]),
        ("utility:n=1,n=2", ["n", "twice"]),
        ("nearest:n=5", ["'n'", "nearest", "allowed: on_arrival"]),
        ("utility:on_arrival=2", ["on_arrival", "1", "0"]),
        ("utility:seed=3", ["'seed'", "utility"]),
    ],
)
def test_agent_specs_mean_what_they_say(spec: str, needles: list[str] | None) -> None:
    outcome = run_case(f"from frontier_gym.evaluation.evaluate import parse_agent\nresult = parse_agent({spec!r})")
    if needles is None:
        assert outcome["type"] is None and outcome["result"] == ["random", {"seed": 9007199254740993}], outcome
    else:
        assert_raises(outcome, "ValueError", *needles)


def test_the_aec_form_refuses_none_for_a_live_agent_and_goes_on() -> None:
    outcome = run_case(
        f"""
        from frontier_gym.envs import hotel_v0
        env = hotel_v0.env({SMALL})
        env.reset(seed=0)
        try:
            env.step(None)
        except fg.ActionError as e:
            first = str(e)
        env.step(np.zeros(2, np.float32))
        env.step(np.zeros(2, np.float32))  # the last agent: the world steps
        result = [first, env.agent_selection]
        """
    )
    assert outcome["type"] is None, outcome
    first, selection = outcome["result"]
    assert first.startswith("robot_0: action is None") and selection == "robot_0", outcome


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX's")
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["demo", "--out", "{fifo}.png"], "not a regular file"),
        (["bench", "step", "--steps", "1", "--repeats", "1", "--json", "{fifo}.json"], "not a regular file"),
        (["eval", "--agent", "nearest", "--steps", "1", "--seeds", "0", "--out", "{dir}"], "holds 'runs.csv'"),
        (["eval", "--scenario", "{fifo}.toml"], "not a regular file"),
        (["eval", "--model", "{dir}/policy.pt"], "not a regular file"),
    ],
    ids=["demo_out", "bench_json", "eval_out_dir", "scenario", "model"],
)
def test_pipes_are_refused_before_any_work(tmp_path: Path, args: list[str], needle: str) -> None:
    import subprocess

    out = tmp_path / "out"
    out.mkdir()
    fifo = tmp_path / "pipe"
    for suffix in (".png", ".json", ".toml"):
        os.mkfifo(f"{fifo}{suffix}")
    os.mkfifo(out / "runs.csv")
    os.mkfifo(out / "policy.pt")
    argv = [a.format(fifo=fifo, dir=out) for a in args]
    r = subprocess.run([sys.executable, "-m", "frontier_gym", *argv], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and needle in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_a_model_record_nested_too_deeply_or_with_bad_hyperparameters_is_a_usage_error(tmp_path: Path) -> None:
    import json
    import subprocess

    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "policy.pt").write_bytes(b"")
    (folder / "train.json").write_text("[" * 100_000 + "]" * 100_000)
    r = subprocess.run([sys.executable, "-m", "frontier_gym", "eval", "--model", str(folder / "policy.pt"), "--steps", "1",
                        "--seeds", "0", "--agent", "nearest", "--out", str(tmp_path / "e")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "nested too deeply" in r.stderr, r.stderr[-500:]
    pytest.importorskip("stable_baselines3")
    from frontier_gym.models import path as shipped

    shipped_run = Path(shipped("office-frontier")).parent
    meta = json.loads((shipped_run / "train.json").read_text())
    meta["algo_kwargs"]["n_steps"] = -5
    (folder / "train.json").write_text(json.dumps(meta))
    (folder / "policy.pt").write_bytes((shipped_run / "policy.pt").read_bytes())
    r = subprocess.run([sys.executable, "-m", "frontier_gym", "eval", "--model", str(folder / "policy.pt"), "--steps", "1",
                        "--seeds", "0", "--agent", "nearest", "--out", str(tmp_path / "e")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "algo_kwargs" in r.stderr and r.stderr.count("\n") == 1, r.stderr[-800:]


@pytest.mark.parametrize(
    ("call", "kind", "needles"),
    [
        ("sim.render(max_side=-1)", "ValueError", ["max_side", "[16, 8192]", "-1"]),
        ("sim.render(max_side=2**70)", "ValueError", ["max_side", "[16, 8192]", str(2**70)]),
        ("sim.cell_states(2**63)", "IndexError", ["robot index 9223372036854775808", "1 robot(s)"]),
        ("sim.cell_states(-2**200)", "IndexError", ["robot index an integer below -2^127"]),
        ("sim.frontier_clusters(-1)", "IndexError", ["robot index -1"]),
        ("sim.cell_states('a')", "TypeError", ["an integer is required", "'a'"]),
        ("_core.TeamPolicy(seed=-1)", "ValueError", ["seed", "[0, 2^64)", "-1"]),
        ("_core.VectorSimulator('office', 2, -1)", "ConfigError", ["threads must be an integer in [0, 256]", "-1"]),
        ("_core.VectorSimulator('office', 2**70, 0)", "ValueError", ["num_envs", str(2**70)]),
    ],
)
def test_the_bindings_name_an_integer_argument_out_of_range(call: str, kind: str, needles: list[str]) -> None:
    outcome = run_case(f"from frontier_gym import _core\nsim = _core.Simulator('office')\nsim.reset(0)\n{call}")
    assert_raises(outcome, kind, *needles)


def test_a_broadcast_image_too_large_to_save_is_refused_before_it_is_copied(tmp_path: Path) -> None:
    image = "np.broadcast_to(np.zeros((1, 1, 3), np.uint8), (100_000, 100_000, 3))"
    outcome = run_case(f"import numpy as np\nfrom frontier_gym import _core\n_core.save_png({str(tmp_path / 'x.png')!r}, {image})")
    assert_raises(outcome, "ValueError", "at most 8192 × 8192", "[100000, 100000, 3]")
    assert not (tmp_path / "x.png").exists()


def test_a_kernel_file_as_map_file_is_refused_without_blocking() -> None:
    if not (os.path.isfile("/proc/kmsg") and os.path.getsize("/proc/kmsg") == 0):
        pytest.skip("no /proc/kmsg of 0 bytes here")
    outcome = run_case(f"env = fg.make('office', {SMALL})\nenv.reset(seed=0, options={{'map_file': '/proc/kmsg'}})")
    assert_raises(outcome, "MapFileError", "/proc/kmsg", "empty")


@pytest.mark.parametrize(
    ("mode", "actions", "needles"),
    [
        ("velocity", "np.zeros((3, 1))", ["shape (steps, 2)", "(3, 1)"]),
        ("velocity", "np.zeros((3, 0))", ["shape (steps, 2)", "(3, 0)"]),
        ("velocity", "np.zeros((3, 2), np.float32)", ["float64 array of shape (steps, 2)"]),
        ("discrete", "np.array([[1.0, 0.0], [2.7, 0.0]])", ["step 1", "not a discrete index"]),
        ("discrete", "np.array([[float('nan'), 0.0]])", ["step 0", "not a discrete index"]),
        ("frontier", "np.array([[1.0, 5.0]])", ["step 0", "not a frontier index"]),
        ("velocity", "np.zeros((50, 2))", ["50 actions", "episode.max_steps = 40 steps of 1 robot(s)"]),
    ],
)
def test_a_crafted_pickled_episode_log_is_refused_not_replayed(mode: str, actions: str, needles: list[str]) -> None:
    code = (
        "import numpy as np\nfrom frontier_gym import _core\n"
        f"sim = _core.Simulator('office', {{'action': {{'mode': {mode!r}}}, 'episode': {{'max_steps': 40}}}})\n"
        "sim.reset(0)\nstate = sim.__reduce__()[1][0]\n"
        f"state['actions'] = {actions}\n_core.Simulator._from_state(state)"
    )
    assert_raises(run_case(code), "ValueError", *needles)


def test_vector_buffers_that_cannot_be_allocated_are_a_memory_error() -> None:
    # 64 worlds with a 1024-pixel whole-map view: 320 MiB of buffers under an address-space
    # limit 250 MiB above what the process holds (once a PanicException "PyObject pointer is
    # null").
    if not os.path.exists("/proc/self/status"):
        pytest.skip("needs /proc to size the limit")
    code = """
    import resource
    from frontier_gym import _core
    kb = int(next(l for l in open('/proc/self/status') if l.startswith('VmSize')).split()[1])
    limit = (kb << 10) + (250 << 20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    _core.VectorSimulator('office', 64, 1, {'observation': {'global_size': 1024}, 'world': {'width': 6.0, 'height': 6.0}})
    """
    assert_raises(run_case(code), "MemoryError", "(64, 5, 1024, 1024)")


@pytest.mark.parametrize(("robots", "sharing"), [(1, "team"), (4, "individual")])
def test_a_coarse_world_beyond_the_memory_limit_is_a_memory_error(robots: int, sharing: str) -> None:
    # 2000 m × 2000 m at 0.25 m with a robot of one cell radius: every block level is a cell or two
    # wide, about 110 B a cell (370 B with four maps) where the old estimate reserved 48, so the
    # build aborted under a 4 GiB limit instead of raising.
    code = f"""
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
    fg.parallel_env("hotel", robots={robots}, world={{"generator": "rooms", "width": 2000.0, "height": 2000.0,
                    "resolution": 0.25}}, robot={{"radius": 0.25}}, map={{"sharing": {sharing!r}}})
    """
    assert_raises(run_case(code, timeout=120), "MemoryError", "64000000 cells", f"{robots} belief map")


def test_a_team_episode_log_of_the_full_budget_is_not_taken_for_a_crafted_one() -> None:
    # One row per robot and step: two robots make twice as many rows as steps.
    code = (
        "import pickle\nimport numpy as np\nfrom frontier_gym import _core\n"
        "sim = _core.Simulator('hotel', {'robot': {'count': 2}, 'episode': {'max_steps': 10}})\n"
        "sim.reset(0)\nfor _ in range(8):\n    sim.step(np.zeros((2, 2)))\n"
        "copy = pickle.loads(pickle.dumps(sim))\nassert copy.info()['step'] == 8, copy.info()['step']\n"
        "state = sim.__reduce__()[1][0]\nstate['actions'] = np.zeros((21, 2))\n_core.Simulator._from_state(state)"
    )
    assert_raises(run_case(code), "ValueError", "21 actions", "episode.max_steps = 10 steps of 2 robot(s)")


def test_numpy_integers_are_integer_arguments() -> None:
    import numpy as np

    from frontier_gym import _core

    sim = _core.Simulator("office")
    sim.reset(0)
    assert sim.cell_states(np.int64(0)).shape == sim.cell_states(0).shape
    assert sim.render(max_side=np.uint16(64)).shape[0] <= 64
    _core.TeamPolicy(seed=np.uint64(2**63))
    assert _core.VectorSimulator("office", np.int32(2), np.int8(1)).num_envs == 2
    with pytest.raises(TypeError, match="an integer is required, got 1.5"):
        sim.cell_states(1.5)


# --- third round: long values, pickled state keys, one pose for a team, the AEC env, the core's
# integer arguments, parse-time OS errors of the CLI ------------------------------------------

HUGE = "'x' * 50_000_000"


@pytest.mark.parametrize(
    ("call", "exc", "needle"),
    [
        (f"fg.make('office', world={{{HUGE}: 1}})", "ConfigError", "unknown config field `world.xxx"),
        (f"fg.make('office', action={{'mode': {HUGE}}})", "ConfigError", "action.mode"),
        (f"fg.make('office', lidar={{'beams': {HUGE}}})", "ConfigError", "lidar.beams"),
        (f"fg.make('office', render_mode={HUGE})", "ValueError", "render_mode"),
        (f"fg.make('office', observation_format={HUGE})", "ConfigError", "observation_format"),
        ("fg.make('office', world={'generator': 'file', 'map_file': 'x' * 300})", "OSError", "File name too long"),
    ],
    ids=["unknown_key", "enum_value", "wrong_type", "render_mode", "observation_format", "long_path"],
)
def test_a_huge_value_is_cut_in_the_message(call: str, exc: str, needle: str) -> None:
    message = assert_raises(run_case(call), exc, needle)
    assert "…" in message, message


@pytest.mark.parametrize(
    ("key", "value", "what"),
    [("seed", "-1", "an integer in [0, 2^64)"), ("seed", "'0'", "an integer"), ("config", "5", "TOML text"),
     ("base_dir", "5", "a folder path or None"), ("map_file", "3", "a map file path or None")],
)
def test_a_crafted_pickled_state_names_its_bad_key(key: str, value: str, what: str) -> None:
    code = f"""
s = _core.Simulator("office"); s.reset(0); s.step([[0.5, 0.0]])
state = s.__reduce__()[1][0]
state[{key!r}] = {value}
_core.Simulator._from_state(state)
"""
    assert_raises(run_case(code), "ValueError", f"`{key}` must be", what)


def test_a_ragged_pickled_team_log_is_a_value_error() -> None:
    code = """
s = _core.Simulator("hotel", {"lidar": {"beams": 30}}); s.reset(0)
state = s.__reduce__()[1][0]
state["actions"] = np.zeros((3, 2))
_core.Simulator._from_state(state)
"""
    assert_raises(run_case(code), "ValueError", "3 actions", "whole steps of 2 robot(s)")


def test_one_spawn_pose_for_a_team_is_refused() -> None:
    outcome = run_case("fg.parallel_env('warehouse', robots=8, robot={'spawn': [[27.0, 3.0, 1.5708]]})")
    assert_raises(outcome, "ConfigError", "robot.spawn", "one pose for 8 robots", "one pose per robot")


@pytest.mark.parametrize(
    ("action", "needle"),
    [("np.array([np.nan, 0.0])", "non-finite"), ("np.zeros(3)", "shape (2,)")],
)
def test_the_aec_env_refuses_a_bad_action_when_given_and_goes_on(action: str, needle: str) -> None:
    code = f"""
from frontier_gym.envs import parallel
e = parallel.env(config="hotel", lidar={{"beams": 30}}); e.reset(seed=0)
try:
    e.step({action})
except fg.ActionError as err:
    refused = str(err)
else:
    refused = None
e.step(np.zeros(2)); e.step(np.zeros(2)); e.step(np.zeros(2))
result = [refused, e.agent_selection]
"""
    outcome = run_case(code)
    assert outcome["type"] is None, outcome
    refused, selected = outcome["result"]
    assert refused is not None and refused.startswith("robot_0: ") and needle in refused, refused
    assert selected == "robot_1", "the episode did not go on after the refused action"


@pytest.mark.parametrize(
    ("call", "exc", "needle"),
    [("_core.VectorSimulator('office', 0, 1)", "ValueError", "num_envs must be an integer >= 1, got 0"),
     ("s = _core.Simulator('office'); s.reset(-1)", "ValueError", "seed must be an integer in [0, 2^64), got -1")],
)
def test_core_integer_arguments_name_their_range(call: str, exc: str, needle: str) -> None:
    assert_raises(run_case(call), exc, needle)


@pytest.mark.parametrize("call", ["s.render(max_side=True)", "s.cell_states(True)", "s.render(max_side=100.5)"])
def test_core_integer_arguments_refuse_bools_and_floats(call: str) -> None:
    assert_raises(run_case(f"s = _core.Simulator('office'); s.reset(0); {call}"), "TypeError", "an integer is required")


def test_an_agent_seed_in_unicode_digits_says_what_is_allowed() -> None:
    code = "from frontier_gym.evaluation.evaluate import parse_agent\nparse_agent('random:seed=²')"
    assert_raises(run_case(code), "ValueError", "must be an integer in [0, 2^64)", "'²'")


@pytest.mark.parametrize(
    "argv",
    [["eval", "--scenario"], ["eval", "--model"], ["eval", "--out"], ["eval", "--map-dir"], ["train", "--out"],
     ["benchmark", "--out"]],
    ids=lambda a: "_".join(a),
)
def test_a_path_too_long_for_the_os_is_a_usage_error(argv: list[str]) -> None:
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "frontier_gym.cli", *argv, "a" * 5000], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-500:])
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr[-500:]
    assert f"argument {argv[1]}: File name too long" in lines[0] and len(lines[0]) < 400, lines[0]


def test_a_huge_cli_value_is_cut_in_the_error_line() -> None:
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "frontier_gym.cli", "eval", "--agent", "a" * 100_000],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and len(proc.stderr) < 600, (proc.returncode, len(proc.stderr))


@pytest.mark.parametrize("flag", ["show_truth", "info_timings"])
def test_env_flags_are_bools_not_truthy_values(flag: str) -> None:
    assert_raises(run_case(f"fg.make('office', {flag}='no')"), "ConfigError", f"{flag} must be True or False", "'no'")


def test_an_unexpected_keyword_lists_the_signature_of_each_env() -> None:
    import inspect

    from frontier_gym.core.spec import parameters_of
    from frontier_gym.envs.explore import ExploreEnv
    from frontier_gym.envs.vector import ExploreVectorEnv

    for cls, build in ((ExploreEnv, "fg.make('office', colour=1)"),
                       (ExploreVectorEnv, "from frontier_gym.envs.vector import ExploreVectorEnv\nExploreVectorEnv(2, colour=1)")):
        names = parameters_of(cls.__init__)
        assert names == tuple(list(inspect.signature(cls.__init__).parameters)[1:-1]), names
        message = assert_raises(run_case(build), "UnexpectedArgumentError", "'colour'")
        assert f"allowed are the parameters {', '.join(names)} and the scenario tables" in message, message
