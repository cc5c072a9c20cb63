"""The ``frontier-gym`` command line, run as a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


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


def test_demo_unknown_scenario_exits_2(tmp_path: Path) -> None:
    r = _run("demo", "--scenario", "ofice", "--steps", "5", "--quiet", "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert "office" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_no_command_is_a_usage_error() -> None:
    r = _run()
    assert r.returncode == 2
    assert "usage" in r.stderr.lower()
