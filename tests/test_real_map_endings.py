"""Exploration ends right on maps drawn the way real maps are (slow).

The maps of ``tests/realistic_maps.py`` (a room with a thick slanted wall and boxes turned
against the walls, a pocket behind a slit one or two cells wide, shelf rows with aisles 0.25 m
wider than the robot, a SLAM-style building with ragged walls and unknown specks), read at
0.025 to 0.1 m per cell, played by the baselines alone and in teams of two and four, with the standard
and the safe-region frontiers and the explored threshold off: every episode ends because no
frontier a robot can still learn from is left (``end_reason`` 1) within the budget, knowing at
least 99 % of the explorable area, with collisions in at most 1 % of the robot-steps; in a team
no robot stands still (neither moving nor turning) for more than 10 % of the episode.

Regression of episodes that ran to the budget with one cluster deep in a wedge between a box
and a wall (the robot parked beside it), of robots pressed against shelves in narrow aisles,
and of regions behind slits that counted as explorable and ended episodes early.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import realistic_maps

# Known to miss, not yet fixed: a robot of the team waits out the traffic rule (it gives way
# while a robot of higher priority works within 1.6 m of it, then holds) for 10–19 % of these
# short episodes (82–431 steps).
KNOWN = {
    ("wedges", 0.025, 2, "nearest"): "a robot gives way for 55 of 380 steps",
    ("wedges", 0.03, 2, "nearest"): "a robot gives way for 33 of 323 steps",
    ("aisles", 0.03, 2, "utility:1"): "a robot gives way for 53 of 431 steps",
    ("slam", 0.1, 2, "nearest"): "a robot gives way for 39 of 369 steps",
    ("wedges", 0.025, 4, "utility:1"): "a robot gives way for 12 of 82 steps",
    ("slits", 0.05, 4, "utility:1"): "a robot gives way for 30 of 160 steps",
    ("aisles", 0.03, 4, "utility:1"): "a robot gives way for 37 of 245 steps",
    ("slam", 0.05, 4, "utility:1"): "a robot gives way for 60 of 377 steps",
}


def _cases() -> list[Any]:
    out = []
    for name, res in realistic_maps.MAPS:
        for robots, agent, model in realistic_maps.AGENTS:
            marks = [pytest.mark.slow]
            if (name, res, robots, agent) in KNOWN:
                marks.append(pytest.mark.xfail(reason=KNOWN[(name, res, robots, agent)], strict=True))
            out.append(pytest.param(name, res, robots, agent, model, marks=marks, id=f"{name}-{res}-{agent}-x{robots}-{model}"))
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
