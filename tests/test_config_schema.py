"""``_core.config_schema()`` against ``validate_config``: every key of every shipped scenario is
listed, every default round-trips, every enum choice is accepted, and a value just outside a
constant bound is refused naming its key."""

from __future__ import annotations

import math
from typing import Any

import pytest

import frontier_gym
from conftest import tomllib
from frontier_gym import ConfigError, _core

SCHEMA = _core.config_schema()
BY_PATH = {key["path"]: key for key in SCHEMA}
GENERATORS = BY_PATH["world.generator"]["choices"]


def _nested(path: str, value: Any) -> dict[str, Any]:
    """``{"a": {"b": value}}`` for ``"a.b"``."""
    *tables, last = path.split(".")
    out: dict[str, Any] = {last: value}
    for table in reversed(tables):
        out = {table: out}
    return out


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _world(generator: str) -> dict[str, Any]:
    """Overrides choosing `generator`, with the key its source requires."""
    world: dict[str, Any] = {"generator": generator}
    if generator == "file":
        world["map_file"] = "m.pgm"
    if generator == "dataset":
        world["map_dir"] = "maps"
    return {"world": world}


def _base(path: str) -> dict[str, Any]:
    """Overrides of `office` under which `path` is read (its generator or map source)."""
    parts = path.split(".")
    if parts[:2] in (["world", "map_file"], ["world", "map_resolution"]):
        return _world("file")
    if parts[:2] in (["world", "map_dir"], ["world", "split"], ["world", "test_fraction"], ["world", "skip_bad_maps"]):
        return _world("dataset")
    if len(parts) == 3 and parts[0] == "world":
        return _world(parts[1])
    return {}


def _at(table: dict[str, Any], path: str) -> Any:
    for key in path.split("."):
        table = table[key]
    return table


def _flat(table: dict[str, Any], prefix: str = "") -> list[str]:
    out = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        out += _flat(v, f"{path}.") if isinstance(v, dict) else [path]
    return out


def test_every_key_has_the_documented_fields() -> None:
    assert len(SCHEMA) == len(BY_PATH), "each path once"
    for key in SCHEMA:
        expected = {"path", "type", "default", "range", "unit", "doc"} | ({"choices"} if key["type"] == "enum" else set())
        assert set(key) == expected, key
        assert key["type"] in {"integer", "float", "bool", "string", "path", "list", "enum"}, key
        assert key["doc"] and "\n" not in key["doc"], key["path"]
    assert BY_PATH["lidar.beams"]["range"] == "[1, 8192]"
    assert BY_PATH["map.p_min"]["range"] == "[0.001, map.p_miss]"
    assert BY_PATH["frontier.detector"]["choices"] == frontier_gym.frontier_detectors()
    assert {p.split(".")[1] for p in BY_PATH if p.count(".") == 2 and p.startswith("world.")} == (
        set(GENERATORS) - {"file", "dataset"}
    )


@pytest.mark.parametrize("scenario", frontier_gym.builtin_scenarios())
def test_every_key_of_a_shipped_scenario_is_listed(scenario: str) -> None:
    effective = tomllib.loads(frontier_gym.validate_config(scenario))
    assert set(_flat(effective)) <= set(BY_PATH)


@pytest.fixture(scope="module")
def empty_scenario(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A scenario file without keys: every key takes its default."""
    path = tmp_path_factory.mktemp("schema") / "empty.toml"
    path.write_text("# No keys: every key takes its default.\n")
    return str(path)


@pytest.mark.parametrize("path", [k["path"] for k in SCHEMA if k["default"] is not None])
def test_every_default_round_trips(path: str, empty_scenario: str) -> None:
    default = BY_PATH[path]["default"]
    base = _base(path)
    # The default is what the loader uses when the key is not given (a scenario without a
    # name is named after its file)...
    loaded = default if path != "name" else "empty"
    effective = tomllib.loads(frontier_gym.validate_config(empty_scenario, base))
    assert _at(effective, path) == loaded
    # ...and giving it explicitly is accepted and kept.
    text = frontier_gym.validate_config(empty_scenario, _merge(base, _nested(path, default)))
    assert _at(tomllib.loads(text), path) == loaded


@pytest.mark.parametrize("path", [k["path"] for k in SCHEMA if k["default"] is None])
def test_a_key_without_default_is_unset_by_default(path: str, empty_scenario: str) -> None:
    effective = tomllib.loads(frontier_gym.validate_config(empty_scenario, _base(path)))
    if path in ("world.map_file", "world.map_dir"):
        assert "required" in BY_PATH[path]["range"]  # the base sets it: its source needs it
    else:
        with pytest.raises(KeyError):
            _at(effective, path)


@pytest.mark.parametrize("path", [k["path"] for k in SCHEMA if k["type"] == "enum"])
def test_every_enum_choice_is_accepted(path: str) -> None:
    for choice in BY_PATH[path]["choices"]:
        overrides = _world(choice) if path == "world.generator" else _merge(_base(path), _nested(path, choice))
        effective = tomllib.loads(frontier_gym.validate_config("office", overrides))
        assert _at(effective, path) == choice
    with pytest.raises(ConfigError, match=path.replace(".", r"\.")):
        frontier_gym.validate_config("office", _merge(_base(path), _nested(path, "made_up")))


def _ends(inner: str) -> tuple[str, str]:
    """The two ends of an interval's text, split at its comma outside parentheses."""
    depth = 0
    for i, c in enumerate(inner):
        depth += (c == "(") - (c == ")")
        if c == "," and depth == 0:
            return inner[:i].strip(), inner[i + 1 :].strip()
    raise ValueError(inner)


def _constant_bounds() -> list[tuple[str, str, float, bool]]:
    """(path, side, bound, inclusive) of every bound that is a number in the schema's range."""
    out = []
    for key in SCHEMA:
        if key["type"] not in ("integer", "float") or not key["range"].startswith(("[", "(")):
            continue
        interval = key["range"].split("; ")[0]
        lo, hi = _ends(interval[1:-1])
        for side, text, inclusive in (("min", lo, interval[0] == "["), ("max", hi, interval[-1] == "]")):
            try:
                out.append((key["path"], side, float(text), inclusive))
            except ValueError:
                pass  # a bound named by other keys, or infinite
    return [b for b in out if math.isfinite(b[2])]


@pytest.mark.parametrize(("path", "side", "bound", "inclusive"), _constant_bounds())
def test_a_value_just_outside_a_bound_is_refused_naming_the_key(path: str, side: str, bound: float, inclusive: bool) -> None:
    integer = BY_PATH[path]["type"] == "integer"
    if inclusive:
        outside: float = (bound - 1 if side == "min" else bound + 1) if integer else math.nextafter(bound, -math.inf if side == "min" else math.inf)
    else:
        outside = bound
    value = int(outside) if integer else outside
    with pytest.raises(ConfigError, match=rf"`{path.replace('.', '[.]')}`"):
        frontier_gym.validate_config("office", _merge(_base(path), _nested(path, value)))


def test_every_numeric_key_with_a_range_has_a_constant_bound() -> None:
    numeric = {k["path"] for k in SCHEMA if k["type"] in ("integer", "float") and k["range"]}
    assert {b[0] for b in _constant_bounds()} == numeric


def test_the_reference_page_has_a_section_per_table_and_a_row_per_key() -> None:
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "docs" / "gen_config_reference.py"
    spec = importlib.util.spec_from_file_location("gen_config_reference", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = module.render()
    assert isinstance(page, str) and page.startswith("# Configuration reference")
    for table in {p.rpartition(".")[0] for p in BY_PATH} - {""}:
        assert f"## `[{table}]`" in page, table
    rows = [line for line in page.splitlines() if line.startswith("| `")]
    assert [line.split("`")[1] for line in rows] == [k["path"] for k in SCHEMA]
