"""Shared fixtures and helpers of the Python test suite."""

from __future__ import annotations

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]
import functools
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import frontier_gym
from frontier_gym.core.spec import merged as merge_overrides

# Single-robot scenarios (the Gymnasium Env's); multi-robot ones are tested in test_multi.py.
SCENARIOS: list[str] = [s for s in frontier_gym.builtin_scenarios() if frontier_gym._core.scenario_robots(s) == 1]
# Scenarios of several robots (PettingZoo only, not registered as Gymnasium ids).
MULTI_SCENARIOS: list[str] = [s for s in frontier_gym.builtin_scenarios() if frontier_gym._core.scenario_robots(s) > 1]
ACTION_MODES: list[str] = ["velocity", "discrete", "frontier", "waypoint"]

# Small worlds of each shipped scenario for tests that need many steps (all valid overrides:
# world.width/height in [2, 2000] m; fewer obstacles so a random spawn still has clearance).
SMALL: dict[str, dict[str, Any]] = {
    "office": {"world": {"width": 8.0, "height": 8.0}},
    "cave": {"world": {"width": 10.0, "height": 10.0}},
    "open_field": {"world": {"width": 10.0, "height": 10.0, "open_field": {"obstacles": 5}}},
}


def mode_overrides(mode: str) -> dict[str, Any]:
    return {} if mode == "velocity" else {"action": {"mode": mode}}


def merged(*dicts: dict[str, Any]) -> dict[str, Any]:
    """Deep merge of override dicts (later wins), with the package's own merge."""
    return functools.reduce(merge_overrides, dicts, {})


def small_env(name: str, mode: str = "velocity", **extra: Any) -> frontier_gym.ExploreEnv:
    return frontier_gym.make(name, **merged(SMALL[name], mode_overrides(mode), extra))


def effective_config(env: Any) -> dict[str, Any]:
    """The simulator's effective configuration, parsed."""
    sim = env.unwrapped.sim if hasattr(env, "unwrapped") else env
    return tomllib.loads(sim.config_toml)


def rows_as_set(cells: np.ndarray) -> set[tuple[int, int]]:
    assert cells.ndim == 2 and cells.shape[1] == 2, cells.shape
    return {(int(x), int(y)) for x, y in cells}


# ---------------------------------------------------------------------------------------------
# Map files


def write_pgm(path: Path, img: np.ndarray) -> Path:
    """A binary (P5) 8-bit PGM of ``img`` (row 0 = top of the image)."""
    img = np.asarray(img, dtype=np.uint8)
    h, w = img.shape
    path.write_bytes(b"P5\n%d %d\n255\n" % (w, h) + img.tobytes())
    return path


def write_ros_yaml(
    path: Path,
    image: str,
    *,
    resolution: float | None = 0.05,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> Path:
    lines = [f"image: {image}"]
    if resolution is not None:
        lines.append(f"resolution: {resolution}")
    lines += [
        f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_scenario(path: Path, map_file: str, resolution: float = 0.05, extra: str = "") -> Path:
    path.write_text(
        f'[world]\ngenerator = "file"\nmap_file = "{map_file}"\nresolution = {resolution}\n{extra}'
    )
    return path


def square_room(side_px: int = 120, wall_px: int = 4) -> np.ndarray:
    """uint8 image of a closed square room: 254 free, 0 walls ``wall_px`` thick."""
    img = np.full((side_px, side_px), 254, np.uint8)
    img[:wall_px] = 0
    img[-wall_px:] = 0
    img[:, :wall_px] = 0
    img[:, -wall_px:] = 0
    return img


@pytest.fixture(scope="session", autouse=True)
def sb3_logs_in_a_temporary_folder(tmp_path_factory: pytest.TempPathFactory) -> None:
    """SB3 writes its logger's folder (``SB3-<date>``, empty without tensorboard) into the
    system's temporary directory at every ``learn()``: the suite's go into its own, and
    subprocesses inherit the setting."""
    os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3-logs"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


# Backends held to the exactness contract (after every step, the definition's cell set); the
# `*_paper` modes follow a paper to the letter and report precision and recall instead.
DETECTORS: list[str] = frontier_gym.frontier_detectors(exact_only=True)


