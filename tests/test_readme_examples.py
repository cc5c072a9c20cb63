"""Every ```python block of README.md runs as written, each in its own interpreter.

A block that must not run carries the marker comment ``# readme: not run`` on its first line
(the list of such blocks is asserted, so it stays short)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import frontier_gym

README = Path(__file__).resolve().parents[1] / "README.md"
SKIP_MARKER = "# readme: not run"
#: Seconds one block may take (the slowest here trains PPO for a few hundred steps).
TIMEOUT = 240
#: Seconds for a block with Ray: it starts a local cluster and env-runner processes before one
#: PPO iteration, which on two busy cores took longer than TIMEOUT.
RAY_TIMEOUT = 600


def _blocks() -> list[tuple[int, str]]:
    """(line number, code) of each ```python block."""
    text = README.read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"^```python\n(.*?)^```", text, flags=re.S | re.M):
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1)))
    return out


BLOCKS = _blocks()


def _needs_ray(code: str) -> bool:
    """Whether a block needs the ``rllib`` extra, which lives in its own environment (RLlib
    pins its gymnasium): CI runs those blocks there, ``-k rllib``."""
    return "frontier_gym.rllib" in code or re.search(r"^\s*(import|from) ray\b", code, flags=re.M) is not None


IDS = [f"line{line}-rllib" if _needs_ray(code) else f"line{line}" for line, code in BLOCKS]


def test_the_readme_has_python_examples_and_skips_none() -> None:
    assert len(BLOCKS) >= 6
    skipped = [line for line, code in BLOCKS if code.startswith(SKIP_MARKER)]
    assert skipped == [], f"README blocks marked {SKIP_MARKER!r} at lines {skipped}"


@pytest.mark.parametrize(("line", "code"), BLOCKS, ids=IDS)
def test_readme_block_runs(line: int, code: str, tmp_path: Path) -> None:
    if code.startswith(SKIP_MARKER):
        pytest.skip(f"README block at line {line} is marked {SKIP_MARKER!r}")
    if _needs_ray(code) and importlib.util.find_spec("ray") is None:
        if os.environ.get("FRONTIER_GYM_REQUIRE_RAY"):
            pytest.fail(f"README block at line {line} needs Ray, which this environment lacks")
        pytest.skip("needs the rllib extra (pip install 'frontier-gym[rllib]'); CI runs it in its RLlib environment")
    package_root = str(Path(frontier_gym.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([package_root, os.environ.get("PYTHONPATH", "")])}
    script = tmp_path / f"readme_line{line}.py"
    script.write_text(code, encoding="utf-8")
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=RAY_TIMEOUT if _needs_ray(code) else TIMEOUT,
    )
    assert result.returncode == 0, f"README block at line {line} failed:\n{result.stderr[-3000:]}"
