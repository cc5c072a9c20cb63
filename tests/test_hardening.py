"""Hostile inputs, one named regression test each, every one in its own interpreter.

Each case once crashed the interpreter (segfault, abort), hung it, read what it should not,
or silently did the wrong thing. A case runs in a subprocess so that a crash shows up as a
failed test, not as a dead test runner; the subprocess reports the exception it got (type,
whether it is an ``Exception``, message) as one JSON line.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest

import frontier_gym
from frontier_gym import InternalError

PRELUDE = """
import json, os, sys
import numpy as np
import frontier_gym as fg
from frontier_gym import _core
"""

REPORT = """
try:
{body}
except BaseException as e:
    print(json.dumps({{"type": type(e).__name__, "exception": isinstance(e, Exception),
                      "message": str(e)}}))
else:
    print(json.dumps({{"type": None, "result": globals().get("result")}}))
"""


def run_case(code: str, *, timeout: float = 60, cwd: Path | None = None) -> dict:
    """Runs `code` in a fresh interpreter; its outcome: the exception or the `result`."""
    body = textwrap.indent(textwrap.dedent(code).strip(), "    ")
    src = PRELUDE + REPORT.format(body=body)
    proc = subprocess.run(
        [sys.executable, "-c", src],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )
    assert proc.returncode == 0, (
        f"the interpreter died with code {proc.returncode}: {proc.stderr[-2000:]}"
    )
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    assert lines, f"no report; stdout {proc.stdout!r} stderr {proc.stderr[-2000:]!r}"
    return json.loads(lines[-1])


def assert_raises(outcome: dict, exc: str, *needles: str) -> str:
    """`outcome` is the exception `exc` (an ``Exception``, one line) whose message holds
    every needle."""
    assert outcome["type"] == exc, f"expected {exc}, got {outcome}"
    assert outcome["exception"], f"{exc} escapes `except Exception`"
    message = outcome["message"]
    assert "\n" not in message, f"message is not one line: {message!r}"
    assert len(message) < 400, f"message of {len(message)} characters: {message[:200]}…"
    for needle in needles:
        assert needle in message, f"{needle!r} not in {message!r}"
    return message


# --- crashes and panics --------------------------------------------------------------------


@pytest.mark.parametrize(
    "build",
    [
        'd = {}; d["x"] = d; fg.make("office", lidar=d)',
        'l = []; l.append(l); fg.make("office", lidar={"beams": l})',
        'd = cur = {}\nfor _ in range(7000):\n    cur["a"] = {}; cur = cur["a"]\nfg.make("office", lidar=d)',
        'l = cur = []\nfor _ in range(7000):\n    cur.append([]); cur = cur[0]\nfg.make("office", robot={"spawn": l})',
    ],
    ids=["self_referencing_dict", "self_referencing_list", "dict_nested_7000_deep", "list_nested_7000_deep"],
)
def test_recursive_overrides_are_a_config_error(build: str) -> None:
    assert_raises(run_case(build), "ConfigError", "nest more than 16 levels")


@pytest.mark.parametrize("side", [10**6, 2**40, 2**64 - 1])
def test_render_of_a_huge_side_is_a_value_error(side: int) -> None:
    code = f"s = _core.Simulator('office'); s.reset(0); s.render(max_side={side})"
    assert_raises(run_case(code), "ValueError", "max_side", "[16, 8192]")


def test_a_world_beyond_the_memory_limit_is_a_memory_error() -> None:
    # 2000 m × 2000 m at 0.25 m: 64 M cells, the largest grid allowed, under a 1.5 GiB
    # address-space limit.
    code = """
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (3 << 29, 3 << 29))
    fg.make("office", world={"width": 2000.0, "height": 2000.0, "resolution": 0.25},
            robot={"radius": 0.3})
    """
    assert_raises(run_case(code), "MemoryError", "64000000 cells", "bytes")


def test_internal_errors_are_exceptions() -> None:
    # A Rust panic at the boundary becomes InternalError: `except Exception` catches it
    # (pyo3's PanicException is a BaseException).
    assert issubclass(InternalError, RuntimeError)
    assert frontier_gym.InternalError is frontier_gym._core.InternalError


# --- hangs ---------------------------------------------------------------------------------


def test_thousands_of_threads_are_refused() -> None:
    code = "from frontier_gym.envs.vector import ExploreVectorEnv\nExploreVectorEnv(2, 'office', threads=10000)"
    assert_raises(run_case(code, timeout=30), "ConfigError", "threads", "256")


def test_a_fifo_as_scenario_does_not_block(tmp_path: Path) -> None:
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    message = assert_raises(run_case(f"fg.make({str(fifo)!r})", timeout=30), "ConfigError")
    assert "not a regular file" in message


def test_dev_zero_as_scenario_is_not_read() -> None:
    assert_raises(run_case("fg.make('/dev/zero')", timeout=30), "ConfigError", "not a regular file")


def test_a_huge_scenario_file_is_not_read_whole(tmp_path: Path) -> None:
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(3 << 30)  # sparse: 3 GiB without the disk space
    message = assert_raises(run_case(f"fg.make({str(big)!r})", timeout=30), "ConfigError")
    assert "over the limit of 1048576 bytes" in message


def test_a_folder_as_scenario_is_named(tmp_path: Path) -> None:
    folder = tmp_path / "scenarios.toml"
    folder.mkdir()
    assert_raises(run_case(f"fg.make({str(folder)!r})"), "ConfigError", "a folder")


# --- security: map files name only files in their folder, errors echo no content -------------


def ros_yaml(folder: Path, image: str, origin: str = "[0.0, 0.0, 0.0]") -> Path:
    path = folder / "map.yaml"
    path.write_text(
        f"image: {image}\nresolution: 0.05\norigin: {origin}\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return path


def load_code(path: Path) -> str:
    return f"fg.make('office', world={{'generator': 'file', 'map_file': {str(path)!r}}})"


@pytest.fixture
def secret(tmp_path: Path) -> Path:
    outside = tmp_path / "outside"
    outside.mkdir()
    path = outside / "secret.pgm"
    path.write_bytes(b"root:SECRETCONTENT:0:0\n")
    return path


def test_yaml_image_with_an_absolute_path_is_refused(tmp_path: Path, secret: Path) -> None:
    folder = tmp_path / "maps"
    folder.mkdir()
    message = assert_raises(run_case(load_code(ros_yaml(folder, str(secret)))), "MapFileError")
    assert "absolute path" in message and "SECRET" not in message


def test_yaml_image_leaving_the_folder_is_refused(tmp_path: Path, secret: Path) -> None:
    folder = tmp_path / "maps"
    folder.mkdir()
    yaml = ros_yaml(folder, "../outside/secret.pgm")
    assert_raises(run_case(load_code(yaml)), "MapFileError", "leaves the YAML's folder")


def test_yaml_image_linking_out_of_the_folder_is_refused(tmp_path: Path, secret: Path) -> None:
    folder = tmp_path / "maps"
    folder.mkdir()
    (folder / "map.pgm").symlink_to(secret)
    assert_raises(run_case(load_code(ros_yaml(folder, "map.pgm"))), "MapFileError", "outside the YAML's folder")


def test_map_errors_echo_no_file_content(tmp_path: Path) -> None:
    path = tmp_path / "notes.pgm"
    path.write_bytes(b"root:SECRETCONTENT:0:0\n")
    message = assert_raises(run_case(load_code(path)), "MapFileError", "not a PGM")
    # Neither the text nor its bytes in hex ("72 6f 6f 74" is "root").
    assert "root:" not in message and "72 6f" not in message and "SECRET" not in message


# --- silent wrong behaviour ------------------------------------------------------------------


def room_image(folder: Path, side: int = 400) -> None:
    grey = np.full((side, side), 254, np.uint8)
    grey[0, :] = grey[-1, :] = grey[:, 0] = grey[:, -1] = 0
    header = f"P5\n{side} {side}\n255\n".encode()
    (folder / "room.pgm").write_bytes(header + grey.tobytes())


@pytest.mark.parametrize("origin", [0.0, 1e6, 1e8])
def test_robots_move_the_same_far_from_the_origin(tmp_path: Path, origin: float) -> None:
    room_image(tmp_path)
    yaml = ros_yaml(tmp_path, "room.pgm", f"[{origin}, {origin}, 0.0]")
    code = f"""
    env = fg.make('office', world={{'generator': 'file', 'map_file': {str(yaml)!r}}},
                  robot={{'spawn': [[{origin} + 2.5, {origin} + 2.5, 0.0]]}})
    env.reset(seed=0)
    start = env.unwrapped.robot_pose().copy()
    for _ in range(20):
        env.step(np.array([1.0, 0.0]))
    result = (env.unwrapped.robot_pose() - start).tolist()
    """
    outcome = run_case(code)
    assert outcome["type"] is None, outcome
    dx, dy, _ = outcome["result"]
    # 20 steps of 0.1 s at 0.6 m/s; physics runs in map-local coordinates.
    assert dx == pytest.approx(1.2, abs=1e-3) and abs(dy) < 1e-6, f"origin {origin}: moved {dx}, {dy}"


def test_an_origin_beyond_the_limit_is_refused(tmp_path: Path) -> None:
    room_image(tmp_path)
    yaml = ros_yaml(tmp_path, "room.pgm", "[1e12, 0.0, 0.0]")
    assert_raises(run_case(load_code(yaml)), "MapFileError", "origin", "1e9")


def test_a_tiny_lidar_range_is_refused() -> None:
    code = "fg.make('office', lidar={'max_range': 1e-200})"
    assert_raises(run_case(code), "ConfigError", "lidar.max_range", "[0.01, 100]")


def test_a_list_for_a_table_is_refused() -> None:
    code = "fg.make('office', lidar=[1, 2])"
    assert_raises(run_case(code), "ConfigError", "`lidar`", "must be a table")
    code = "fg.make('office', world={'rooms': [1, 2]})"
    assert_raises(run_case(code), "ConfigError", "`world.rooms`", "must be a table")


def test_a_list_for_a_table_in_toml_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "positional.toml"
    path.write_text('lidar = [1, 2]\n')
    assert_raises(run_case(f"fg.make({str(path)!r})"), "ConfigError", "`lidar`", "must be a table")


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"p_miss": 0.3, "p_min": 0.3, "free_threshold": 0.3}, "map.free_threshold"),
        ({"p_miss": 0.4999, "p_min": 0.4999, "free_threshold": 0.4999}, "map.free_threshold"),
        ({"p_hit": 0.5001, "p_max": 0.5001, "occupied_threshold": 0.5001}, "map.occupied_threshold"),
        ({"p_hit": 0.8, "p_max": 0.8, "occupied_threshold": 0.8}, "map.occupied_threshold"),
    ],
    ids=["free_at_p_min", "free_near_half", "occupied_near_half", "occupied_at_p_max"],
)
def test_a_sensor_model_where_no_cell_changes_state_is_refused(table: dict, field: str) -> None:
    assert_raises(run_case(f"fg.make('office', map={table!r})"), "ConfigError", field, "can ever be")


def png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def grey_png(side: int = 64) -> tuple[bytes, bytes, bytes]:
    """(header, IDAT chunk, IEND chunk) of a grey image: walls around free space."""
    grey = np.full((side, side), 254, np.uint8)
    grey[0, :] = grey[-1, :] = grey[:, 0] = grey[:, -1] = 0
    raw = b"".join(b"\x00" + row.tobytes() for row in grey)
    ihdr = png_chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0))
    return b"\x89PNG\r\n\x1a\n" + ihdr, png_chunk(b"IDAT", zlib.compress(raw)), png_chunk(b"IEND", b"")


def load_png_code(path: Path) -> str:
    return (
        "fg.make('office', world={'generator': 'file', 'map_file': "
        f"{str(path)!r}, 'map_resolution': 0.05}})"
    )


def test_a_sound_png_loads(tmp_path: Path) -> None:
    head, idat, iend = grey_png()
    (tmp_path / "ok.png").write_bytes(head + idat + iend)
    assert run_case(load_png_code(tmp_path / "ok.png"))["type"] is None


def test_a_png_with_a_bad_crc_is_refused(tmp_path: Path) -> None:
    head, idat, iend = grey_png()
    bad = idat[:-1] + bytes([idat[-1] ^ 0xFF])
    (tmp_path / "crc.png").write_bytes(head + bad + iend)
    assert_raises(run_case(load_png_code(tmp_path / "crc.png")), "MapFileError", "CRC")


def test_a_png_without_iend_is_refused(tmp_path: Path) -> None:
    head, idat, _ = grey_png()
    (tmp_path / "cut.png").write_bytes(head + idat)
    assert_raises(run_case(load_png_code(tmp_path / "cut.png")), "MapFileError", "PNG")


def test_two_robots_at_the_same_pose_are_refused() -> None:
    code = "_core.Simulator('office', {'robot': {'count': 2, 'spawn': [[3, 3, 0], [3.1, 3, 0]]}})"
    assert_raises(run_case(code), "ConfigError", "robot.spawn[1]", "two robot radii")


def test_a_map_file_without_the_file_generator_is_refused() -> None:
    code = "fg.make('office', world={'map_file': 'elsewhere.yaml'})"
    assert_raises(run_case(code), "ConfigError", "world.map_file", "generator")


@pytest.mark.parametrize(
    ("action", "dtype"),
    [
        ("np.array(['a', 'b'])", "<U1"),
        ("np.array([True, False])", "bool"),
        ("np.array([1j, 0])", "complex128"),
        ("np.ma.masked_array([0.5, 0.5], [True, False])", "masked"),
    ],
    ids=["strings", "bools", "complex", "masked"],
)
def test_non_numeric_velocity_actions_are_refused(action: str, dtype: str) -> None:
    code = f"env = fg.make('office'); env.reset(seed=0); env.step({action})"
    assert_raises(run_case(code), "ActionError", dtype, "two numbers in [-1, 1]")


def test_bool_discrete_actions_are_refused() -> None:
    code = "env = fg.make('office', action={'mode': 'discrete'}); env.reset(seed=0); env.step(np.bool_(True))"
    assert_raises(run_case(code), "ActionError", "bool", "integers in [0, 5)")


def test_a_fractional_robot_count_is_refused() -> None:
    assert_raises(run_case("fg.make('office', robot={'count': 2.7})"), "ConfigError", "robot.count", "2.7")


# --- unclear errors ----------------------------------------------------------------------------


def test_integers_beyond_int64_name_the_field() -> None:
    message = assert_raises(
        run_case("fg.make('office', lidar={'beams': 2**63})"), "ConfigError", "lidar.beams", "[-2**63, 2**63)"
    )
    assert "9223372036854775808" in message
    message = assert_raises(run_case("fg.make('office', lidar={'beams': 10**369})"), "ConfigError", "lidar.beams")
    assert "370 characters" in message


def test_huge_numbers_are_printed_short() -> None:
    message = assert_raises(run_case("fg.make('office', lidar={'max_range': 1e300})"), "ConfigError", "lidar.max_range")
    assert "1e300" in message


def test_an_unknown_key_is_not_called_a_field() -> None:
    message = assert_raises(run_case("fg.make('office', world={'upsample': 2})"), "ConfigError")
    assert message.startswith("unknown config field `world.upsample`"), message
    assert "`resolution`" in message


def test_a_huge_discrete_action_is_shown_as_given() -> None:
    code = "env = fg.make('office', action={'mode': 'discrete'}); env.reset(seed=0); env.step(2**63)"
    message = assert_raises(run_case(code), "ActionError", "9223372036854775808")
    assert "-9223372036854775808" not in message


def test_robot_pose_before_reset_is_a_state_error() -> None:
    assert_raises(run_case("fg.make('office').unwrapped.robot_pose()"), "StateError", "reset()")


@pytest.mark.parametrize("robot", [5, -1])
@pytest.mark.parametrize("call", ["observe", "belief_logodds", "cell_states", "frontier_cells", "scan", "action_mask"])
def test_a_bad_robot_index_is_an_index_error(call: str, robot: int) -> None:
    code = f"s = _core.Simulator('office'); s.reset(0); s.{call}({robot})"
    message = assert_raises(run_case(code), "IndexError", f"robot index {robot}", "1 robot(s)")
    assert "invalid action" not in message


def test_a_short_spawn_pose_says_what_a_pose_is() -> None:
    message = assert_raises(run_case("fg.make('office', robot={'spawn': [[1, 1]]})"), "ConfigError", "robot.spawn[0]")
    assert "three numbers" in message and "untagged" not in message



def test_a_typed_newline_is_escaped_in_the_message() -> None:
    # Found by tests/test_fuzz.py: serde quoted the value, newline and all.
    message = assert_raises(run_case("fg.make('office', action={'mode': 'velo\\ncity'})"), "ConfigError", "action.mode")
    assert "velo\\ncity" in message
