"""Property-based fuzzing of the Python surface: configs, map bytes and call sequences.

Whatever a user passes, the package answers with a result or one of the exceptions it
documents, in one line; it never crashes, hangs or returns an observation outside its space.

CI runs a bounded, derandomized budget (the same examples every run). A longer run with fresh
random examples:

    FRONTIER_GYM_FUZZ_EXAMPLES=2000 python -m pytest tests/test_fuzz.py
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

import frontier_gym
from frontier_gym import ActionError, ConfigError, MapFileError, StateError

LONG_RUN = int(os.environ.get("FRONTIER_GYM_FUZZ_EXAMPLES", "0"))

# What a bad input may raise: the package's errors and the built-ins a Python user expects.
DOCUMENTED = (
    ConfigError,
    MapFileError,
    ActionError,
    StateError,
    TypeError,
    ValueError,
    IndexError,
    FileNotFoundError,
)


def fuzz_settings(examples: int, **kw: Any) -> settings:
    if LONG_RUN:
        return settings(max_examples=LONG_RUN, deadline=None, derandomize=False, database=None, **kw)
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None, **kw)


def check_error(e: BaseException) -> None:
    assert isinstance(e, DOCUMENTED), f"undocumented {type(e).__name__}: {e}"
    message = str(e)
    assert message and "\n" not in message, f"{type(e).__name__} message not one line: {message!r}"
    assert len(message) < 1000, f"{type(e).__name__} message of {len(message)} characters"


# --- values users type ---------------------------------------------------------------------

numbers = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.5, 1e-200, 1e300, 2**63, 2**64]),
)
junk = st.one_of(numbers, st.booleans(), st.text(max_size=8), st.none(), st.lists(numbers, max_size=3))

fields = {
    "lidar": {"beams": st.integers(-5, 2000), "max_range": numbers, "fov_deg": numbers, "noise_std": numbers},
    "map": {
        "p_hit": st.floats(0.0, 1.0),
        "p_miss": st.floats(0.0, 1.0),
        "p_min": st.floats(0.0, 1.0),
        "p_max": st.floats(0.0, 1.0),
        "free_threshold": st.floats(0.0, 1.0),
        "occupied_threshold": st.floats(0.0, 1.0),
    },
    "robot": {"radius": numbers, "max_linear_speed": numbers, "spawn": st.lists(st.lists(numbers, max_size=4), max_size=2)},
    "episode": {"max_steps": st.integers(-3, 50), "explored_threshold": numbers, "dt": numbers},
    "action": {"mode": st.sampled_from(["velocity", "discrete", "frontier", "waypoint", "teleport"])},
    "frontier": {"detector": st.sampled_from(["naive", "wfd", "wfd_inc", "wfd_ip", "ffd", "local", "magic"])},
    "observation": {"crop_size": st.integers(-1, 80), "max_frontiers": st.integers(-1, 300)},
}


@st.composite
def overrides(draw: st.DrawFn) -> dict[str, Any]:
    # A small world keeps each example fast; the fields below vary around it.
    out: dict[str, Any] = {"world": {"width": 8.0, "height": 8.0}, "episode": {"max_steps": 30}}
    for table in draw(st.lists(st.sampled_from(sorted(fields)), max_size=3, unique=True)):
        keys = draw(st.lists(st.sampled_from(sorted(fields[table])), min_size=1, max_size=2, unique=True))
        chosen = out.setdefault(table, {})
        for key in keys:
            chosen[key] = draw(st.one_of(fields[table][key], junk))
    if draw(st.booleans()):
        out[draw(st.sampled_from(["lidar", "map", "robot"]))] = draw(junk)  # not a table
    return out


actions = st.one_of(
    st.lists(numbers, min_size=0, max_size=3).map(np.array),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)).map(np.array),
    st.integers(-3, 40),
    st.sampled_from([None, "forward", 2**63, np.array([True, False]), np.array([1j, 0]), {"a": 1}]),
)
seeds = st.one_of(st.none(), st.integers(-5, 2**65), st.floats(), st.text(max_size=3))


class EnvMachine(RuleBasedStateMachine):
    """Build an environment from fuzzed overrides, then reset, step and read in any order."""

    def __init__(self) -> None:
        super().__init__()
        self.env: Any = None
        self.running = False

    @initialize(config=overrides())
    def build(self, config: dict[str, Any]) -> None:
        try:
            self.env = frontier_gym.make("office", **config)
        except Exception as e:  # noqa: BLE001 - the property is which exceptions
            check_error(e)
            self.env = frontier_gym.make("office", world={"width": 8.0, "height": 8.0}, episode={"max_steps": 30})

    @rule(seed=seeds)
    def reset(self, seed: Any) -> None:
        try:
            obs, info = self.env.reset(seed=seed)
        except Exception as e:  # noqa: BLE001
            # gymnasium's own seed check raises its Error for non-integers.
            if type(e).__module__.startswith("gymnasium"):
                return
            check_error(e)
            return
        assert self.env.observation_space.contains(obs), "reset observation outside its space"
        self.running = True

    @precondition(lambda self: self.running)
    @rule(action=actions)
    def step(self, action: Any) -> None:
        try:
            obs, reward, terminated, truncated, info = self.env.step(action)
        except Exception as e:  # noqa: BLE001
            check_error(e)
            if isinstance(e, StateError):
                self.running = False
            return
        assert self.env.observation_space.contains(obs), f"step observation outside its space after {action!r}"
        assert np.isfinite(reward), f"reward {reward}"
        if terminated or truncated:
            self.running = False

    @rule(robot=st.integers(-3, 3))
    def read(self, robot: int) -> None:
        sim = self.env.unwrapped.sim
        for call in (sim.cell_states, sim.frontier_cells, sim.frontier_clusters):
            try:
                call(robot)
            except Exception as e:  # noqa: BLE001
                check_error(e)

    @invariant()
    def done_matches(self) -> None:
        if self.env is not None and self.running:
            assert not self.env.unwrapped.sim.done, "running but the simulator says done"


EnvMachine.TestCase.settings = fuzz_settings(
    1500, stateful_step_count=20, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
test_env_call_sequences = EnvMachine.TestCase


# --- map bytes -------------------------------------------------------------------------------


def png(side: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    grey = np.full((side, side), 254, np.uint8)
    grey[0, :] = grey[-1, :] = grey[:, 0] = grey[:, -1] = 0
    raw = b"".join(b"\x00" + row.tobytes() for row in grey)
    ihdr = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def pgm(side: int) -> bytes:
    grey = np.full((side, side), 254, np.uint8)
    grey[0, :] = grey[-1, :] = grey[:, 0] = grey[:, -1] = 0
    return f"P5\n{side} {side}\n255\n".encode() + grey.tobytes()


@st.composite
def map_bytes(draw: st.DrawFn) -> tuple[str, bytes]:
    suffix, data = draw(st.sampled_from([(".png", png(48)), (".pgm", pgm(48))]))
    data = bytearray(data)
    for _ in range(draw(st.integers(0, 4))):
        op = draw(st.sampled_from(["flip", "cut", "insert"]))
        if not data:
            break
        at = draw(st.integers(0, len(data) - 1))
        if op == "flip":
            data[at] ^= draw(st.integers(1, 255))
        elif op == "cut":
            del data[at:]
        else:
            data[at:at] = draw(st.binary(min_size=1, max_size=8))
    return suffix, bytes(data)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fuzzed_maps")
    (path / "room.pgm").write_bytes(pgm(48))
    return path


@given(case=map_bytes())
@fuzz_settings(1500)
def test_map_bytes_load_or_raise_a_map_file_error(folder: Path, case: tuple[str, bytes]) -> None:
    suffix, data = case
    path = folder / f"fuzzed{suffix}"
    path.write_bytes(data)
    try:
        env = frontier_gym.make("office", world={"generator": "file", "map_file": str(path), "map_resolution": 0.1})
    except Exception as e:  # noqa: BLE001 - the property is which exceptions
        check_error(e)
        return
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


YAML_KEYS = ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"]
GOOD_YAML = {
    "image": "room.pgm",
    "resolution": "0.1",
    "origin": "[0.0, 0.0, 0.0]",
    "negate": "0",
    "occupied_thresh": "0.65",
    "free_thresh": "0.196",
}
yaml_values = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["[1e12, 0, 0]", "[nan, 0, 0]", "/etc/passwd", "../room.pgm", "-1", "2", "[0, 0, 1]"]),
)


@given(
    drop=st.lists(st.sampled_from(YAML_KEYS), max_size=2),
    change=st.dictionaries(st.sampled_from(YAML_KEYS), yaml_values, max_size=2),
)
@fuzz_settings(1500)
def test_yaml_text_loads_or_raises_a_map_file_error(folder: Path, drop: list[str], change: dict[str, str]) -> None:
    doc = {**GOOD_YAML, **change}
    for key in drop:
        doc.pop(key, None)
    lines = [f"{k}: {v}" for k, v in doc.items()]
    assume(all("\n" not in line and "\r" not in line for line in lines))
    path = folder / "map.yaml"
    path.write_text("\n".join(lines) + "\n")
    try:
        frontier_gym.make("office", world={"generator": "file", "map_file": str(path)})
    except Exception as e:  # noqa: BLE001
        check_error(e)


# --- pickled states ----------------------------------------------------------------------------

def _filled(shape: tuple[int, int], fill: float, dtype: type) -> np.ndarray:
    with np.errstate(invalid="ignore", over="ignore"):  # NaN and 1e300 cast to integers and bools
        return np.full(shape, fill).astype(dtype)


state_values = st.one_of(
    junk,
    st.sampled_from(["", "[robot]\ncount = 0", "name = 3", "not toml ["]),
    st.builds(lambda shape, fill, dtype: _filled(shape, fill, dtype),
              st.tuples(st.integers(0, 40), st.integers(0, 4)),
              st.sampled_from([0.0, 1.0, -1.0, 0.5, 2.7, 1e300, float("nan"), float("inf")]),
              st.sampled_from([np.float64, np.float32, np.int64, np.bool_])),
)


@pytest.fixture(scope="module")
def pickled_state() -> dict[str, Any]:
    from frontier_gym import _core

    sim = _core.Simulator("office", {"lidar": {"beams": 30}, "episode": {"max_steps": 30}})
    sim.reset(0)
    for _ in range(5):
        sim.step([[0.5, 0.2]])
    return dict(sim.__reduce__()[1][0])


@given(
    drop=st.lists(st.sampled_from(["config", "base_dir", "seed", "map_file", "actions"]), max_size=2),
    change=st.dictionaries(st.sampled_from(["config", "base_dir", "seed", "map_file", "actions", "extra"]),
                           state_values, max_size=2),
)
@fuzz_settings(300)
def test_a_crafted_pickled_state_builds_a_simulator_or_raises(
    pickled_state: dict[str, Any], drop: list[str], change: dict[str, Any]
) -> None:
    from frontier_gym import _core

    state = {**pickled_state, **change}
    for key in drop:
        state.pop(key, None)
    try:
        sim = _core.Simulator._from_state(state)
    except Exception as e:  # noqa: BLE001 - the property is which exceptions
        check_error(e)
        return
    assert sim.info()["step"] <= 30, "a replay ran past the episode's budget"


# --- dataset folders ---------------------------------------------------------------------------


@st.composite
def dataset_entries(draw: st.DrawFn) -> list[tuple[str, str, bytes]]:
    """Files of a map folder: (name, kind, content) with kind "file", "link_in", "link_out",
    "folder" or "fifo"."""
    names = st.sampled_from(["a.pgm", "b.png", "c.yaml", "d.json", "manifest.json", "e.txt", "f.PGM", ".hidden.pgm"])
    kinds = st.sampled_from(["file", "file", "file", "link_in", "link_out", "folder", "fifo"])
    entries = draw(st.lists(st.tuples(names, kinds), max_size=5, unique_by=lambda e: e[0]))
    contents = st.one_of(st.just(pgm(40)), st.just(png(40)), st.binary(max_size=64),
                         st.just(b"image: a.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
                                 b"occupied_thresh: 0.65\nfree_thresh: 0.196\n"))
    return [(name, kind, draw(contents)) for name, kind in entries]


@given(entries=dataset_entries(), skip=st.booleans())
@fuzz_settings(200)
def test_a_dataset_folder_plays_its_maps_or_raises(
    tmp_path_factory: pytest.TempPathFactory, entries: list[tuple[str, str, bytes]], skip: bool
) -> None:
    root = tmp_path_factory.mktemp("dataset")
    outside = root / "outside.pgm"
    outside.write_bytes(pgm(40))
    folder = root / "maps"
    folder.mkdir()
    (folder / "inside.pgm").write_bytes(pgm(40))
    for name, kind, content in entries:
        path = folder / name
        if kind == "file":
            path.write_bytes(content)
        elif kind == "link_in":
            path.symlink_to(folder / "inside.pgm")
        elif kind == "link_out":
            path.symlink_to(outside)
        elif kind == "folder":
            path.mkdir()
        elif hasattr(os, "mkfifo"):
            os.mkfifo(path)
    world = {"generator": "dataset", "map_dir": str(folder), "split": "all", "map_resolution": 0.1,
             "skip_bad_maps": skip}
    try:
        env = frontier_gym.make("office", world=world, episode={"max_steps": 3})
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            assert env.observation_space.contains(obs)
            played = Path(env.unwrapped.sim.map_file).resolve()
            assert played != outside.resolve(), "a map outside the folder was played"
    except Exception as e:  # noqa: BLE001
        check_error(e)


# --- agent specs -------------------------------------------------------------------------------

spec_parts = st.sampled_from(["utility", "exponential", "nearest", "random", "oracle", "lookahead", "random_actions",
                              "model", "n", "lam", "seed", "on_arrival", "hysteresis", "candidates", "horizon", ":", ",",
                              "=", "1", "-1", "0.5", "1e23", "nan", "²", "9007199254740993", " ", ""])


@given(spec=st.lists(spec_parts, max_size=8).map("".join))
@fuzz_settings(1000)
def test_an_agent_spec_parses_or_raises_a_value_error(spec: str) -> None:
    from frontier_gym.evaluation.evaluate import parse_agent

    try:
        name, params = parse_agent(spec)
    except ValueError as e:
        check_error(e)
        assert len(str(e)) < 400, str(e)
        return
    assert name in spec and all(key in spec for key in params), (spec, name, params)


# --- threads -----------------------------------------------------------------------------------

thread_calls = st.sampled_from(["info()", "poses()", "frontier_cells()", "frontier_clusters()", "render(max_side=32)",
                                "layout()", "observe()", "action_mask()", "cell_states()", "step([[0.1, 0.1]])",
                                "check_action([0.0, 0.0])", "revealed_area([(1.0, 1.0)])"])


@given(calls=st.lists(thread_calls, min_size=1, max_size=12))
@fuzz_settings(40)
def test_calls_from_a_second_thread_succeed_or_say_the_simulator_is_in_use(calls: list[str]) -> None:
    import threading

    from frontier_gym import _core

    sim = _core.Simulator("office", {"lidar": {"beams": 30}, "episode": {"max_steps": 100_000,
                                     "explored_threshold": 0, "end_without_frontiers": False}})
    sim.reset(0)
    stop = threading.Event()

    def drive() -> None:
        while not stop.is_set():
            try:
                sim.step([[0.4, 0.3]])
            except StateError:
                pass

    worker = threading.Thread(target=drive)
    worker.start()
    try:
        for _ in range(20):
            for call in calls:
                try:
                    eval(f"sim.{call}")  # noqa: S307 - calls drawn from the list above
                except StateError as e:
                    assert "in use by another thread" in str(e), str(e)
    finally:
        stop.set()
        worker.join()
