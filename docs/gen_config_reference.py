"""Writes the configuration reference: every key a scenario file accepts, one section per table.

The page is generated from ``frontier_gym._core.config_schema()``, whose ranges are the ones the
loader checks. The docs build calls :func:`render`; ``python docs/gen_config_reference.py >
configuration.md`` writes the same Markdown.
"""

from __future__ import annotations

import json
import sys
from typing import Any

from frontier_gym import _core

INTRO = """\
# Configuration reference

A scenario is one TOML file (or a shipped scenario, `office`, `cave`, ...) whose tables are
listed below; overrides (`frontier_gym.make("office", lidar={"beams": 180})`, or a nested dict
in `validate_config`) obey the same rules. Every table rejects unknown keys, and every error
names the dotted key and its allowed range.

`[world]` holds the chosen `generator` and only that generator's table (`[world.rooms]` for
`generator = "rooms"`), or the map file keys for `generator = "file"` and `"dataset"`; a table
or key of another source is an error naming it.

Ranges are intervals (`[a, b]` includes its ends, `(a, b]` excludes `a`); a bound written as a
key is that key's value, and rules across keys follow the interval after a `;`. A default of
`-` means the key is unset unless given.
"""


def _toml(value: Any) -> str:
    """`value` as TOML writes it."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _cell(text: str) -> str:
    """`text` safe inside a Markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


def _code(text: str) -> str:
    return f"`{text}`" if text else ""


def _range(key: Any) -> str:
    parts = []
    if key.get("choices"):
        parts.append("one of " + ", ".join(_code(json.dumps(c)) for c in key["choices"]))
    if key["range"]:
        parts.append(key["range"])
    return "; ".join(parts)


def _table_of(path: str) -> str:
    return path.rpartition(".")[0]


def render() -> str:
    """The Markdown of the configuration reference page."""
    sections: dict[str, list[Any]] = {}
    for key in _core.config_schema():
        sections.setdefault(_table_of(key["path"]), []).append(key)
    out = [INTRO]
    for table, keys in sections.items():
        out.append(f"## `[{table}]`\n" if table else "## Top level\n")
        out.append("| Key | Type | Default | Range | Unit | Description |")
        out.append("|---|---|---|---|---|---|")
        for key in keys:
            row = [
                _code(key["path"]),
                key["type"],
                _code(_toml(key["default"])) if key["default"] is not None else "-",
                _range(key),
                key["unit"],
                key["doc"],
            ]
            out.append("| " + " | ".join(_cell(c) for c in row) + " |")
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    sys.stdout.write(render())
