"""What ``pip install frontier-gym`` (no extras) runs, and what it says when an extra is missing.

Two layers: in any environment, each optional package is hidden from a fresh interpreter
(``sys.modules[name] = None`` makes its import fail as if it were not installed) and the
feature that needs it must fail with one line naming the extra; and in the base environment CI
builds (``FRONTIER_GYM_BASE_INSTALL=1``: the wheel alone, no extras), the README's single-robot
commands run for real.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import frontier_gym

PACKAGE_ROOT = str(Path(frontier_gym.__file__).resolve().parents[1])
BASE = bool(os.environ.get("FRONTIER_GYM_BASE_INSTALL"))
OPTIONAL = ("pettingzoo", "stable_baselines3", "sb3_contrib", "torch", "matplotlib", "pygame", "ray", "supersuit")


def _python(code: str, hide: tuple[str, ...] = (), cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """``code`` in a fresh interpreter in which the packages ``hide`` cannot be imported."""
    prelude = "import sys\n" + "".join(f"sys.modules[{name!r}] = None\n" for name in hide)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([PACKAGE_ROOT, os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True, timeout=300, env=env, cwd=cwd)


def _cli(args: list[str], cwd: Path, hide: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    return _python(f"from frontier_gym.cli import main\nsys.exit(main({args!r}))", hide, cwd)


@pytest.mark.parametrize(
    ("code", "hidden", "extra"),
    [
        ("import frontier_gym; frontier_gym.parallel_env('hotel')", ("pettingzoo",), "multi"),
        ("from frontier_gym.envs import hotel_v0", ("pettingzoo",), "multi"),
        ("import frontier_gym.sb3", ("stable_baselines3",), "sb3"),
        ("from frontier_gym.training.train import train", ("stable_baselines3",), "sb3"),
        ("from frontier_gym.training.row_policy import FrontierRowPolicy", ("sb3_contrib",), "sb3"),
        ("import frontier_gym.rllib", ("ray",), "rllib"),
    ],
    ids=["parallel_env", "hotel_v0", "sb3", "train", "row_policy", "rllib"],
)
def test_a_missing_extra_is_one_line_naming_it(code: str, hidden: tuple[str, ...], extra: str) -> None:
    r = _python(
        "from frontier_gym.errors import MissingExtraError\n"
        f"try:\n    {code}\nexcept MissingExtraError as e:\n    print(str(e))\nelse:\n    print('no error')\n",
        hidden,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    message = r.stdout.strip()
    assert f"pip install 'frontier-gym[{extra}]'" in message, f"{code!r} without {hidden}: {message!r}"
    # It names the missing package: the hidden one, or (in the base install, where the extra's
    # other packages are missing too) another package of the same extra.
    from frontier_gym.core.extras import EXTRA_OF

    assert "\n" not in message and any(p in message for p, e in EXTRA_OF.items() if e == extra), message


def test_the_cli_train_without_sb3_exits_1_with_the_extra(tmp_path: Path) -> None:
    r = _cli(["train", "--timesteps", "8", "--out", str(tmp_path / "run"), "--quiet"], tmp_path, ("stable_baselines3",))
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert r.stderr.count("\n") == 1 and "pip install 'frontier-gym[sb3]'" in r.stderr, r.stderr


def _eval_and_benchmark(tmp_path: Path, hide: tuple[str, ...]) -> None:
    out = tmp_path / "eval"
    r = _cli(["eval", "--scenario", "office", "--agent", "nearest", "--agent", "utility:n=2", "--seeds", "0",
              "--steps", "40", "--out", str(out), "--quiet"], tmp_path, hide)
    assert r.returncode == 0, r.stderr[-2000:]
    with (out / "runs.csv").open() as f:
        runs = list(csv.DictReader(f))
    assert [row["agent"] for row in runs] == ["nearest", "utility:n=2"]
    assert all(0.0 < float(row["explored_fraction"]) <= 1.0 for row in runs)
    bm = tmp_path / "bm"
    r = _cli(["benchmark", "--track", "office", "--episodes", "1", "--budget", "30", "--agent", "nearest",
              "--out", str(bm), "--quiet"], tmp_path, hide)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((bm / "benchmark.json").read_text())["tracks"], "benchmark.json has no track"


def test_single_robot_eval_and_benchmark_need_no_optional_package(tmp_path: Path) -> None:
    # Every optional package hidden: what a base install has.
    _eval_and_benchmark(tmp_path, OPTIONAL)


@pytest.mark.skipif(not BASE, reason="the base-install environment only (FRONTIER_GYM_BASE_INSTALL=1, as CI builds it)")
def test_this_environment_is_the_base_install(tmp_path: Path) -> None:
    installed = [name for name in OPTIONAL if importlib.util.find_spec(name) is not None]
    assert installed == [], f"the base environment has optional packages: {installed}"
    _eval_and_benchmark(tmp_path, ())
    r = _cli(["demo", "--steps", "30", "--out", str(tmp_path / "demo.png"), "--quiet"], tmp_path)
    assert r.returncode == 0 and (tmp_path / "demo.png").stat().st_size > 0, r.stderr[-2000:]
