"""Exploration ends right on maps drawn the way real maps are (slow).

The maps of ``tests/realistic_maps.py`` (a room with a thick slanted wall and boxes turned
against the walls, a pocket behind a slit one or two cells wide, shelf rows with aisles 0.25 m
wider than the robot, a SLAM-style building with ragged walls and unknown specks), read at
0.025 to 0.1 m per cell, played by every baseline (the nearest frontier, utility A/dⁿ with
n = 1 and 2, the exponential utility) alone and in teams of two and four, with the standard and
the safe-region frontiers and the explored threshold off: every episode ends because no
frontier a robot can still learn from is left (``end_reason`` 1) within the budget, knowing at
least 99 % of the explorable area, with collisions in at most 1 % of the robot-steps; in a team
no robot stands still (neither moving nor turning) for more than 10 % of the episode.

Regression of episodes that ran to the budget with one cluster deep in a wedge between a box
and a wall (the robot parked beside it), of robots pressed against shelves in narrow aisles,
of regions behind slits that counted as explorable and ended episodes early, of robots of a
team standing still while they gave way (up to 19 % of an episode), and of safe-region teams
left with an empty frontier table while the belief kept a frontier (to the budget at 0.995).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import realistic_maps


def _cases() -> list[Any]:
    out = []
    for name, res in realistic_maps.MAPS:
        for robots, agent, model in realistic_maps.AGENTS:
            out.append(pytest.param(name, res, robots, agent, model, marks=pytest.mark.slow,
                                    id=f"{name}-{res}-{agent}-x{robots}-{model}"))
    return out


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("realistic_maps")


@pytest.mark.parametrize(("name", "res", "robots", "agent", "model"), _cases())
def test_exploration_ends_right(folder: Path, name: str, res: float, robots: int, agent: str, model: str) -> None:
    r = realistic_maps.play(realistic_maps.write(folder, name, res), res, robots, agent, model)
    where = f"{name} at {res} m, {agent}, {robots} robot(s), {model}"
    steps = r["steps"]
    assert r["terminated"], f"{where}: not terminated in {steps} steps (explored {r['explored']:.4f})"
    assert r["end_reason"] == "no_frontier_left", f"{where}: ended by {r['end_reason']} at step {steps}"
    assert r["explored"] >= 0.99, f"{where}: ended at step {steps} with {r['explored']:.4f} known"
    assert r["collision_steps"] <= 0.01 * steps * robots, f"{where}: {r['collision_steps']} collision steps in {steps} × {robots}"
    if robots > 1:
        assert r["idle_max"] <= 0.1 * steps, f"{where}: a robot stood still {r['idle_max']} of {steps} steps"
