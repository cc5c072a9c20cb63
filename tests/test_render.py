"""Pictures: robots in their own colours with paths and goals, a title and a legend, a window."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from frontier_gym import _core
from frontier_gym.core.rendering import (
    LEGEND,
    ROBOT_COLOURS,
    annotate,
    annotated_frame,
    legend_entries,
    robot_colour,
    title_of,
)


def pixels_of(image: np.ndarray, colour: tuple[int, int, int]) -> int:
    return int(np.all(image == np.array(colour, dtype=np.uint8), axis=-1).sum())


def lighter(colour: tuple[int, int, int]) -> tuple[int, int, int]:
    return tuple((c + 255) // 2 for c in colour)  # type: ignore[return-value]


def test_robot_colours_are_distinct_from_each_other_and_the_map() -> None:
    assert len(set(ROBOT_COLOURS)) == len(ROBOT_COLOURS) >= 4
    assert not set(ROBOT_COLOURS) & set(LEGEND.values())
    assert {"unknown", "free", "occupied", "frontier", "lidar return"} <= set(LEGEND)


def team(mode: str = "velocity", steps: int = 40) -> _core.Simulator:
    sim = _core.Simulator("hotel", {"action": {"mode": mode}})
    sim.reset(3)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        if mode == "velocity":
            sim.step(np.column_stack([np.ones(sim.num_robots), rng.uniform(-0.3, 0.3, sim.num_robots)]))
        else:
            sim.step(np.zeros(sim.num_robots, dtype=np.int64))
    return sim


def test_each_robot_is_drawn_in_its_colour_with_its_path() -> None:
    sim = team()
    image = sim.render()
    for i in range(sim.num_robots):
        assert pixels_of(image, robot_colour(i)) > 10, f"robot {i}'s disc"
        assert pixels_of(image, lighter(robot_colour(i))) > 10, f"robot {i}'s path"
    fresh = _core.Simulator("hotel")
    fresh.reset(3)
    assert pixels_of(fresh.render(), lighter(robot_colour(0))) == 0, "no path right after reset"


def test_goals_are_drawn_for_goal_directed_actions_only() -> None:
    # A cross of the robot's colour beyond its disc: more pixels of that colour in frontier mode.
    with_goals = team("frontier", 5).render()
    without = team("velocity", 5).render()
    disc = pixels_of(without, robot_colour(0))
    assert pixels_of(with_goals, robot_colour(0)) > disc, "the goal cross of robot 0"


def test_annotation_keeps_the_image_and_adds_title_and_legend() -> None:
    sim = team(steps=5)
    raw = sim.render()
    framed = annotated_frame(sim)
    assert framed.dtype == np.uint8 and framed.shape[1] == raw.shape[1]
    assert framed.shape[0] > raw.shape[0] + 30, "a title bar and a legend"
    # The map is pasted unchanged below the title bar.
    offsets = [y for y in range(framed.shape[0] - raw.shape[0] + 1) if np.array_equal(framed[y, :], raw[0, :])]
    assert any(np.array_equal(framed[y : y + raw.shape[0]], raw) for y in offsets), "map pasted unchanged"
    title = title_of(sim)
    assert title == f"hotel | seed 3 | step 5 | explored {100 * sim.info()['explored_fraction']:.1f} %"
    names = [name for name, _ in legend_entries(sim.num_robots)]
    assert names[-2:] == ["robot 0", "robot 1"] and "unseen wall (truth)" not in names
    assert "unseen wall (truth)" in [n for n, _ in legend_entries(1, show_truth=True)]
    # Every legend swatch appears in the picture.
    for name, colour in legend_entries(sim.num_robots):
        assert pixels_of(framed, colour) > 0, f"swatch of {name}"


def test_a_narrow_image_wraps_its_legend() -> None:
    entries = legend_entries(8)
    wide = annotate(np.zeros((50, 900, 3), np.uint8), "t", entries)
    narrow = annotate(np.zeros((50, 120, 3), np.uint8), "t", entries)
    assert narrow.shape[0] > wide.shape[0], "more legend rows when narrow"


WINDOW = """
import numpy as np
from frontier_gym import _core
from frontier_gym.core.rendering import HumanWindow, annotated_frame
sim = _core.Simulator("office")
sim.reset(0)
window = HumanWindow("frontier-gym", fps=1000)
for _ in range(3):
    sim.step(np.zeros((1, 2)))
    window.show(annotated_frame(sim))
window.close()
print("shown")
"""


def run_window(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", WINDOW], capture_output=True, text=True, timeout=120, env=env)


def test_a_window_shows_frames_with_a_video_driver() -> None:
    pytest.importorskip("pygame")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = run_window({**env, "SDL_VIDEODRIVER": "dummy"})
    assert proc.returncode == 0 and "shown" in proc.stdout, proc.stderr[-2000:]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="display detection is Linux's")
def test_without_a_display_the_window_warns_once_and_shows_nothing() -> None:
    pytest.importorskip("pygame")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}
    proc = run_window({**env, "PYTHONWARNINGS": "always"})
    assert proc.returncode == 0 and "shown" in proc.stdout, proc.stderr[-2000:]
    warnings = [line for line in proc.stderr.splitlines() if "UserWarning" in line]
    assert len(warnings) == 1 and "needs a display" in warnings[0] and "frames are not shown" in warnings[0], proc.stderr


def test_env_frames_carry_the_title_and_legend() -> None:
    import frontier_gym

    env = frontier_gym.make("office", render_mode="rgb_array", lidar={"beams": 90})
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    raw = env.unwrapped.sim.render()
    assert frame.shape[1] == raw.shape[1] and frame.shape[0] > raw.shape[0]
    assert frame.dtype == np.uint8 and frame.ndim == 3


HEADLESS = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")}


def _headless(code: str) -> subprocess.CompletedProcess[str]:
    """``code`` in an interpreter with no display and no SDL video driver set (the test
    suite's own conftest sets a dummy driver, which would hide the headless case)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=HEADLESS)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="display detection is Linux's")
def test_pettingzoo_render_test_in_every_mode_headless() -> None:
    pytest.importorskip("pygame")
    proc = _headless(
        "import warnings\n"
        "warnings.simplefilter('ignore')\n"
        "from pettingzoo.test import render_test\n"
        "import frontier_gym.envs.parallel as p\n"
        "assert p.ExploreParallelEnv.metadata['render_modes'] == ['rgb_array', 'human']\n"
        "render_test(lambda render_mode=None: p.env(config='hotel', render_mode=render_mode, lidar={'beams': 60}))\n"
        "print('passed')\n"
    )
    assert proc.returncode == 0 and "passed" in proc.stdout, proc.stderr[-2000:]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="display detection is Linux's")
def test_gymnasium_check_env_of_a_registered_id_headless() -> None:
    # check_env makes the env again in every render mode, human included, resets and renders it.
    proc = _headless(
        "import warnings\n"
        "warnings.simplefilter('ignore')\n"
        "import gymnasium\n"
        "from gymnasium.utils.env_checker import check_env\n"
        "import frontier_gym\n"
        "env = gymnasium.make('frontier_gym/Office-v0', lidar={'beams': 60})\n"
        "check_env(env.unwrapped)\n"
        "check_env(env)\n"
        "human = frontier_gym.make('office', render_mode='human', lidar={'beams': 60})\n"
        "human.reset(seed=0)\n"
        "assert human.render() is None\n"
        "print('passed')\n"
    )
    assert proc.returncode == 0 and "passed" in proc.stdout, proc.stderr[-2000:]


def test_human_mode_draws_into_the_window_and_returns_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pygame")
    import frontier_gym

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # a window nobody sees
    env = frontier_gym.make("office", render_mode="human")
    env.reset(seed=0)
    assert env.render() is None, "human mode draws into the window and returns nothing"
    assert env.unwrapped._window._screen is not None, "the first frame opened the window"
    env.close()
